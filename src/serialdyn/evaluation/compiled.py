"""eom.compile(): the numeric methods backed by the generated C, compiled once and cached.

The C of ``generate_c(eom, ..., batch=True)`` is compiled into a shared library in the
per-user cache (cache.py), so another process finds it and compiles nothing.

Every call goes through the _batch functions (one state is a batch of one). A small CPython
extension (caller.py), built and cached the same way, checks the arrays (float64, C order, shapes,
finite values, no overlap) and calls the C in one step; anything it does not accept takes the
validating path, which converts the inputs with numeric.as_states / as_params or raises
SerialdynError, and calls again. Without Python's headers the C is called through ctypes
instead (slower per call); without a C compiler the methods are CasADi's, with a warning.
"""

import ctypes
import tempfile
from functools import partial
from pathlib import Path

import casadi as ca
import numpy as np

from ..c.codegen import DERIVATIVES, FRAME_FUNCTIONS, FUNCTIONS, REGRESSORS, frame_identifiers, generate_c
from ..errors import SerialdynError, checked_flag, describe
from ..mechanics.frames import checked_reference
from ..mechanics.regressor import parameter_names
from ..mechanics.terms import GROUPS, MATRICES, SCALARS, TERMS, inputs
from .cache import (DEFAULT_FLAGS, CompileError, accepts, cache_directory, cached_library, compiler_command, flag_list,
                    host_cpu, valid_entry, warn_once)
from .caller import load_caller
from .numeric import as_params, as_states, common_count, not_positive_definite

NAME = "model"
SUFFIX = {term: suffix for suffix, (term, _, _) in FUNCTIONS.items()}
# Every compiled function: one output each, but the derivatives' k matrices, which their
# _planes_batch writes into k row-major arrays (N, n, n).
SUFFIXES = tuple(FUNCTIONS) + tuple(DERIVATIVES)


def compile_eom(eom, cache=None, native=None, flags=DEFAULT_FLAGS, compiler=None, formulation="recursive",
                frames=(), base=None):
    """The numeric methods of ``eom`` backed by compiled C (see ``Compiled``).

    cache: the cache directory (default $SERIALDYN_CACHE, else $XDG_CACHE_HOME/serialdyn or
    ~/.cache/serialdyn). native: add -march=native, the host's own vector instructions (the
    host's CPU is then part of the key); None, the default: when the compiler takes it and
    ``flags`` choose no -march= or -mcpu= of their own; False: code for any CPU of the
    architecture. flags: the compiler's optimization flags (-fPIC -shared are always added).
    compiler: a command (default $CC, else cc, gcc or clang on PATH). formulation: as for
    generate_c. frames: frames of eom.frames whose pose, Jacobian and J̇ θ̇ are compiled too.
    """
    frames = frame_identifiers(eom, frames)
    native = checked_flag(native, "native", none=True)   # None: -march=native where it can
    options = {"native": native, "flags": tuple(flag_list(flags)), "formulation": formulation}
    command = compiler_command(compiler)
    if command is None:
        warn_once("serialdyn: no C compiler found (cc, gcc, clang or $CC); eom.compile() evaluates "
                   "with CasADi instead, tens of microseconds a call", stacklevel=4)
        return Compiled(eom, None, {}, "casadi", frames=frames, base=base, options=options)
    directory = cache_directory(cache)
    with tempfile.TemporaryDirectory() as scratch:
        paths = generate_c(eom, scratch, NAME, formulation=formulation, batch=True, frames=list(frames), base=base)
        sources = {Path(p).name: Path(p).read_text() for p in paths}

    def library(chosen):
        return cached_library(directory, command, chosen + ["-fPIC", "-shared"], sources, ["-lm"])

    portable = list(options["flags"])
    chosen = portable + ["-march=native"] if wants_native(native, portable) else portable
    try:
        path = library(chosen)
    except CompileError:
        # By default, a compiler that refuses -march=native (some do on some architectures)
        # builds the portable code instead; native=True asked for it, so its failure stands.
        if native is not None or chosen is portable or accepts(command, "-march=native"):
            raise
        chosen = portable
        path = library(chosen)
    return _bound(eom, path, directory, command, frames, base, options, chosen)


def wants_native(native, flags):
    """native=None: -march=native unless the flags choose a target CPU themselves."""
    return native if native is not None else not any(f.startswith(("-march=", "-mcpu=")) for f in flags)


def _bound(eom, path, directory, command, frames, base=None, options=None, flags=()):
    """A Compiled calling the library at ``path``, through the caller extension if it builds."""
    library = _load(path)
    functions = {s: _batch(library, f"{NAME}_{s}{'_planes' if s in DERIVATIVES else ''}_batch", len(_inputs(s)))
                 for s in SUFFIXES}
    functions.update({(kind, frame): _batch(library, f"{NAME}_{kind}_{identifier}_batch", len(inputs))
                      for frame, identifier in frames.items() for kind, (inputs, _, _) in FRAME_FUNCTIONS.items()})
    functions.update({s: _batch(library, f"{NAME}_{s}_batch", len(inputs)) for s, (inputs, _, _, _) in REGRESSORS.items()
                      if hasattr(library, f"{NAME}_{s}_batch")})   # the base regressor only with base=
    caller = load_caller(directory, command)
    return Compiled(eom, path, functions, "c" if caller else "ctypes", caller, frames, base, options, flags)


def _batch(library, name, inputs):
    """NAME_..._batch(count, inputs..., params, out) from the library, typed for ctypes."""
    function = getattr(library, name)
    function.argtypes = [ctypes.c_int] + [ctypes.c_void_p] * (inputs + 2)
    function.restype = ctypes.c_int
    return function


def _load(path):
    try:
        return ctypes.CDLL(str(path))
    except OSError as error:
        raise SerialdynError(f"cache: {str(path)!r} does not load ({error}); expected a cache directory "
                             "where libraries may be executed (not mounted noexec): cache= or "
                             "$SERIALDYN_CACHE") from None


class Compiled:
    """The numeric methods of an EquationsOfMotion, evaluated by compiled C.

    Each method takes one state (arrays of n values) or N states (arrays of shape (N, n);
    a single state alongside them is shared by all N) and returns a float, (n,) or (n, n),
    with a leading N for N states, as a new C-order float64 array, or fills ``out`` (a
    C-order float64 array of that shape) and returns it. params: the chain's symbols, as an
    array in ``eom.param_names`` order (fastest) or a dict name -> value.
    """

    def __init__(self, eom, path, functions, backend, caller=None, frames=None, base=None, options=None, flags=()):
        self.eom, self.n, self.param_names, self.base = eom, eom.n, eom.param_names, base
        self.path, self.backend = path, backend     # backend: "c", "ctypes" or "casadi"
        self.flags = tuple(flags)                   # the library's compiler flags, -fPIC -shared besides
        # eom.compile's options, to compile again where the library cannot be used (pickles)
        self._options = dict(options or {})
        self._cpu = host_cpu() if "-march=native" in self.flags else None
        self.frames = tuple(frames or ())
        self._functions = functions
        self._sizes = {s: _size(s, self.n) for s in SUFFIXES}
        self._sizes.update({(kind, frame): size for kind, size in _frame_sizes(self.n).items() for frame in self.frames})
        self._sizes.update({s: (self.n, self._columns(s), 2) for s in REGRESSORS if s in functions})
        p = len(eom.param_names)
        self._fast = {s: self._entry(caller, s, p) if caller else _not_accepted for s in self._sizes}

    def _entry(self, caller, suffix, p):
        """The caller extension's call of ``suffix``'s C: call_planes, which takes the number of
        matrices, for the derivatives; call, which takes (rows, cols, rank), for the rest."""
        address = ctypes.cast(self._functions[suffix], ctypes.c_void_p).value
        if suffix in DERIVATIVES:
            return partial(caller.call_planes, address, self.n, p, len(GROUPS[DERIVATIVES[suffix][0]]))
        return partial(caller.call, address, self.n, p, *self._sizes[suffix])

    def inverse_dynamics(self, theta, dtheta, ddtheta, params=None, out=None):
        """τ = I θ̈ + h - ½ γ + ∂V/∂θ + friction."""
        return self._call("inverse_dynamics", params, out, theta, dtheta, ddtheta)

    def mass_matrix(self, theta, params=None, out=None):
        """I(θ)."""
        return self._call("mass_matrix", params, out, theta)

    def forward_dynamics(self, theta, dtheta, tau, params=None, out=None):
        """θ̈ = I⁻¹ (τ - h + ½ γ - ∂V/∂θ - friction)."""
        return self._call("forward_dynamics", params, out, theta, dtheta, tau)

    def gravity(self, theta, params=None, out=None):
        """∂V/∂θ."""
        return self._call("gravity", params, out, theta)

    def coriolis(self, theta, dtheta, params=None, out=None):
        """C θ̇ = h - ½ γ."""
        return self._call("coriolis", params, out, theta, dtheta)

    def bias(self, theta, dtheta, params=None, out=None):
        """h - ½ γ + ∂V/∂θ + friction: τ at θ̈ = 0 (Pinocchio's nonLinearEffects)."""
        return self._call("bias", params, out, theta, dtheta)

    def h(self, theta, dtheta, params=None, out=None):
        """h = İ θ̇."""
        return self._call("h", params, out, theta, dtheta)

    def gamma(self, theta, dtheta, params=None, out=None):
        """γ = [∂(I θ̇)/∂θ]ᵀ θ̇."""
        return self._call("gamma", params, out, theta, dtheta)

    def coriolis_matrix(self, theta, dtheta, params=None, out=None):
        """C, the Coriolis matrix of Christoffel symbols: C θ̇ = h - ½ γ."""
        return self._call("coriolis_matrix", params, out, theta, dtheta)

    def friction(self, dtheta, params=None, out=None):
        """∂D/∂θ̇ = b θ̇ + f sign(θ̇)."""
        return self._call("friction", params, out, dtheta)

    def kinetic_energy(self, theta, dtheta, params=None, out=None):
        """T = ½ Σ t_iᵀ M_i t_i."""
        return self._call("kinetic_energy", params, out, theta, dtheta)

    def potential_energy(self, theta, params=None, out=None):
        """V = -Σ m_i gᵀ c_i."""
        return self._call("potential_energy", params, out, theta)

    def inverse_dynamics_derivatives(self, theta, dtheta, ddtheta, params=None, out=None):
        """(∂τ/∂θ, ∂τ/∂θ̇), each (n, n) or (N, n, n); ``out``: a tuple of two such arrays."""
        return self._call("inverse_dynamics_derivatives", params, out, theta, dtheta, ddtheta)

    def forward_dynamics_derivatives(self, theta, dtheta, tau, params=None, out=None):
        """(∂θ̈/∂θ, ∂θ̈/∂θ̇, ∂θ̈/∂τ = I⁻¹) at θ̈ = FD(θ, θ̇, τ), each (n, n) or (N, n, n);
        ``out``: a tuple of three such arrays."""
        return self._call("forward_dynamics_derivatives", params, out, theta, dtheta, tau)

    def frame_pose(self, frame, theta, params=None):
        """T_0f: (4, 4), or (N, 4, 4), of a frame compiled with compile(frames=[...])."""
        return self._frame("pose", frame, params, theta)

    def frame_jacobian(self, frame, theta, reference="world", params=None):
        """J (6, n), or (N, 6, n): rows [ω; v] at the frame's origin on the world's axes
        ("world", the C's) or the frame's ("local"), as eom.frame_jacobian."""
        local = self._local(reference)
        J = self._frame("jacobian", frame, params, theta)
        if local:      # each column's two halves turned by R_0fᵀ
            halves = J.reshape(J.shape[:-2] + (2, 3, J.shape[-1]))
            J = np.einsum("...ji,...kjc->...kic", self._rotation(frame, theta, params), halves).reshape(J.shape)
        return J

    def frame_jacobian_dot_dtheta(self, frame, theta, dtheta, reference="world", params=None):
        """J̇ θ̇ (6,), or (N, 6): the frame's classical acceleration at θ̈ = 0, on the world's
        axes or the frame's, as eom.frame_jacobian_dot_dtheta."""
        local = self._local(reference)
        a = self._frame("jacobian_dot_dtheta", frame, params, theta, dtheta)
        if local:      # its two halves turned by R_0fᵀ
            halves = a.reshape(a.shape[:-1] + (2, 3))
            a = np.einsum("...ji,...kj->...ki", self._rotation(frame, theta, params), halves).reshape(a.shape)
        return a

    @staticmethod
    def _local(reference):
        return checked_reference(reference) == "local"

    def _rotation(self, frame, theta, params):
        """R_0f, (3, 3) or (N, 3, 3), from the frame's compiled pose."""
        return self.frame_pose(frame, theta, params)[..., :3, :3]

    def _frame(self, kind, frame, params, *inputs):
        if frame not in self.frames:
            raise SerialdynError(f"frame: {describe(frame)} was not compiled; expected one of {list(self.frames)} "
                                 "(eom.compile(frames=[...]) compiles others)")
        if self.backend == "casadi":
            method = {"pose": "frame_pose", "jacobian": "frame_jacobian",
                      "jacobian_dot_dtheta": "frame_jacobian_dot_dtheta"}[kind]
            return getattr(self.eom, method)(frame, *inputs, params=params)
        result = self._fast[kind, frame](params, None, *inputs)
        if result is not None:     # the caller took the arrays as given (frame functions cannot fail)
            return result
        arrays, count = self._states(FRAME_FUNCTIONS[kind][0], inputs)
        params = self._params(params)
        rows, cols, _ = self._sizes[kind, frame]
        raw = np.empty(((count,) if count else ()) + (cols, rows))   # C's column-major, as numpy sees it
        self._functions[kind, frame](max(count, 1), *(a.ctypes.data for a in arrays),
                                     None if params is None else params.ctypes.data, raw.ctypes.data)
        return raw[..., 0, :].copy() if kind == "jacobian_dot_dtheta" else np.swapaxes(raw, -1, -2).copy()

    def _params(self, params):
        """The parameter column for the C, or None for a chain without symbols."""
        if self.param_names:
            return as_params(params, self.param_names)
        if params is not None and len(np.atleast_1d(params)):
            raise SerialdynError(f"params: {describe(params)} given, but the chain has no symbolic parameters")
        return None

    def regressor(self, theta, dtheta, ddtheta, params=None):
        """Y of sd.regressor(eom, friction=True, armature=True) (τ = Y π) at one state, (n, p),
        or at N states stacked, (N·n, p), by NAME_regressor_batch (by CasADi without a C
        compiler)."""
        return self._stacked("regressor", params, theta, dtheta, ddtheta)

    def base_regressor(self, theta, dtheta, ddtheta, params=None):
        """Y_B of the base parameters given to eom.compile(base=...): (n, b) or (N·n, b)."""
        if self.base is None:
            raise SerialdynError("base: not given to eom.compile(); expected eom.compile(base=sd.regressor(eom).base)")
        return self._stacked("base_regressor", params, theta, dtheta, ddtheta)

    def _columns(self, suffix):
        """The columns of a function of REGRESSORS: π's entries, or β's."""
        return len(parameter_names(self.n, True, True)) if suffix == "regressor" else self.base.b

    def _stacked(self, suffix, params, *inputs):
        """An n x columns function of REGRESSORS at one state, or at N stacked into (N·n, columns)."""
        columns = self._sizes[suffix][1] if suffix in self._sizes else self._columns(suffix)
        if suffix in self._fast:
            result = self._fast[suffix](params, None, *inputs)
            if result is not None:
                return result.reshape(-1, columns)
        arrays, count = self._states(TERMS["tau"], inputs)     # τ's inputs: θ, θ̇, θ̈
        params = self._params(params)
        build, states = REGRESSORS[suffix][3], max(count, 1)
        if suffix not in self._functions:      # the "casadi" backend: no C compiler
            eom, given = self.eom, [a.reshape(-1, self.n) for a in arrays]
            f = ca.Function(suffix, [eom.theta, eom.dtheta, eom.ddtheta, eom.params], [build(eom, self.base)])
            Y = np.stack([np.array(f(*(x[k] for x in given), [] if params is None else params)) for k in range(states)])
        else:
            out = np.empty((states, columns, self.n))   # n x columns, column-major, per state
            self._functions[suffix](states, *(a.ctypes.data for a in arrays),
                                    None if params is None else params.ctypes.data, out.ctypes.data)
            Y = out.transpose(0, 2, 1)
        return Y[0].copy() if not count else Y.reshape(count * self.n, -1)

    def evaluate(self, name, theta=None, dtheta=None, ddtheta=None, tau=None, params=None, out=None):
        """A term by its name in numeric.TERMS ("tau", "I", "C", ...), or a derivative's or a group
        of them ("tau_wrt_theta", "inverse_dynamics_derivatives", ...), as eom.evaluate."""
        group = next((g for g, members in GROUPS.items() if name == g or name in members), None)
        if group is None and not (isinstance(name, str) and name in SUFFIX):
            raise SerialdynError(f"name: {describe(name)} is not compiled; expected one of "
                                 f"{sorted(SUFFIX) + sorted(GROUPS) + sorted(sum(GROUPS.values(), ()))}")
        given = {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": tau}
        if group is None:
            return self._call(SUFFIX[name], params, out, *(given[x] for x in TERMS[name]))
        arguments = [given[x] for x in inputs(group)]
        if name == group:
            return self._call(group, params, out, *arguments)
        value = self._call(group, params, None, *arguments)[GROUPS[group].index(name)]
        if out is None:
            return value
        _checked_out(out, value.shape, [])      # the inputs are read already
        out[...] = value
        return out

    def _call(self, suffix, params, out, *inputs):
        result = self._fast[suffix](params, out, *inputs)
        if result is None or result.__class__ is int:   # not accepted as given, or the C failed
            return self._checked(suffix, params, out, inputs)
        return result

    def _checked(self, suffix, params, out, inputs):
        """The validating path: SerialdynError for bad input, else the C on converted arrays."""
        arrays, count = self._states(_inputs(suffix), inputs)
        params = self._params(params)
        rows, cols, rank = self._sizes[suffix]
        shape = ((count,) if count else ()) + (rows, cols)[:rank]
        target = (self._planes_out(suffix, shape, out, arrays + [params]) if suffix in DERIVATIVES else
                  np.empty(shape) if out is None else _checked_out(out, shape, arrays + [params]))
        if self._run(suffix, arrays, count, params, target):
            raise not_positive_definite(arrays[0], count)
        return float(target) if out is None and not shape else target

    @staticmethod
    def _planes_out(suffix, shape, out, arrays):
        """The k arrays a _planes_batch fills: new, or ``out``'s, checked (all of them before
        any is written)."""
        planes = len(GROUPS[DERIVATIVES[suffix][0]])
        if out is None:
            return tuple(np.empty(shape) for _ in range(planes))
        if not (isinstance(out, tuple) and len(out) == planes):
            raise SerialdynError(f"out: {describe(out)}; expected a tuple of {planes} arrays")
        for k, target in enumerate(out):
            _checked_out(target, shape, arrays)
            shared = [j for j in range(k) if np.may_share_memory(target, out[j])]
            if shared:
                raise SerialdynError(f"out: out[{shared[0]}] and out[{k}] share memory; expected a separate "
                                     "array for each output")
        return out

    def _states(self, names, inputs):
        """(C-order float64 arrays, all (N, n) or all (n,), and N or 0), from as_states."""
        checked = [as_states(x, self.n, key) for x, key in zip(inputs, names)]
        count = common_count((key, batch) for key, (_, batch) in zip(names, checked)) or 0
        if count > 2 ** 31 - 1:
            raise SerialdynError(f"{names[0]}: {count} states; expected at most {2 ** 31 - 1} a call")
        shape = (count, self.n) if count else (self.n,)
        return [np.ascontiguousarray(a if a.shape == shape else np.broadcast_to(a, shape)) for a, _ in checked], count

    def _run(self, suffix, arrays, count, params, out):
        """Fill ``out`` (C order, float64) from prepared inputs; the C's status (only the forward
        dynamics fails: 1 when I is not positive definite; CasADi's evaluation raises then)."""
        if self.backend == "c":
            result = self._fast[suffix](params, out, *arrays)
            if result is None:
                raise AssertionError(f"the caller refused checked arrays for {suffix}")
            return 0 if result is out else result
        if self.backend == "ctypes":
            return _ctypes_call(self._functions[suffix], arrays, count, params, out, self._sizes[suffix][1] > 1)
        term = DERIVATIVES[suffix][0] if suffix in DERIVATIVES else FUNCTIONS[suffix][0]
        value = self.eom.evaluate(term, **dict(zip(_inputs(suffix), arrays)), params=params)
        targets, values = (out, value) if suffix in DERIVATIVES else ((out,), (value,))
        for target, v in zip(targets, values):
            target[...] = v
        return int(suffix.startswith("forward_dynamics") and not all(np.all(np.isfinite(t)) for t in targets))

    def __repr__(self):
        return f"<serialdyn.Compiled ({self.backend}) of {self.eom.chain!r}>"

    def __reduce__(self):
        """Pickled as its equations, the path of its library and the options it was compiled
        with; the other side loads that library or, failing that, compiles again."""
        return Compiled._unpickled, (self.eom, self.path, self.backend, self.frames, self.base, self._options,
                                     self.flags, self._cpu)

    @classmethod
    def _unpickled(cls, eom, path, backend, frames=(), base=None, options=None, flags=(), cpu=None):
        """The same library if the cache still holds it intact and, for -march=native code,
        this is the CPU it was built for; else ``eom.compile`` again with the same options, in
        the same cache directory if it is there (on another machine: the default cache)."""
        frames = list(frames)
        if backend == "casadi":
            return cls(eom, None, {}, backend, frames=frame_identifiers(eom, frames), base=base, options=options)
        cache = path.parent.parent
        command = compiler_command()
        if command is not None and valid_entry(path.parent, path.parent.name) and cpu in (None, host_cpu()):
            return _bound(eom, path, cache, command, frame_identifiers(eom, frames), base, options, flags)
        return compile_eom(eom, cache=cache if cache.is_dir() else None, frames=frames, base=base, **(options or {}))


def _not_accepted(*args):
    return None


def _size(suffix, n):
    """(rows, cols) of a function's output in C, and the rank of its numpy value (for the
    derivatives: of each of their matrices)."""
    if suffix in DERIVATIVES:
        return n, n, 2
    term = FUNCTIONS[suffix][0]
    return (1, 1, 0) if term in SCALARS else (n, n, 2) if term in MATRICES else (n, 1, 1)


def _frame_sizes(n):
    """(rows, cols, rank) of each frame function's numpy value, as _size."""
    return {"pose": (4, 4, 2), "jacobian": (6, n, 2), "jacobian_dot_dtheta": (6, 1, 1)}


def _inputs(suffix):
    """The state inputs of a compiled function, params aside."""
    return inputs(DERIVATIVES[suffix][0]) if suffix in DERIVATIVES else TERMS[FUNCTIONS[suffix][0]]


def _checked_out(out, shape, arrays):
    if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == shape
            and out.flags.c_contiguous and out.flags.writeable):
        got = f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray) else describe(out)
        raise SerialdynError(f"out: {got}; expected a writeable C-order float64 array of shape {shape}")
    if any(a is not None and np.may_share_memory(out, a) for a in arrays):
        raise SerialdynError("out: shares memory with an input; expected a separate array")
    return out


def _ctypes_call(function, arrays, count, params, out, matrix):
    """NAME_f_batch through ctypes, then C's column-major matrices transposed; ``out`` a
    tuple: a _planes_batch's arrays, row-major already."""
    planes = isinstance(out, tuple)
    target = (ctypes.c_void_p * len(out))(*(t.ctypes.data for t in out)) if planes else out.ctypes.data
    status = function(max(count, 1), *(a.ctypes.data for a in arrays), None if params is None else params.ctypes.data,
                      target)
    if matrix and not planes:
        out[...] = np.swapaxes(out, -1, -2).copy()
    return status
