"""eom.compile(): the numeric methods backed by the generated C, compiled once and cached.

The C of ``generate_c(eom, ..., batch=True)`` is compiled into a shared library in a per-user
cache, in a directory named by a hash of the code, the compiler and its flags, so another
process finds it and compiles nothing. A build happens in a private directory that is then
renamed into place in one step (os.replace), so processes building the same model at once
never see half a library; an entry is loaded only after its sidecar ``meta.json`` confirms
the key and the SHA-256 of the library's bytes, and rebuilt otherwise.

Every call goes through the _batch functions (one state is a batch of one). A small CPython
extension, built and cached the same way, checks the arrays (float64, C order, shapes,
finite values, no overlap) and calls the C in one step; anything it does not accept takes the
validating path, which converts the inputs with numeric.as_states / as_params or raises
SerialdynError, and calls again. Without Python's headers the C is called through ctypes
instead (slower per call); without a C compiler the methods are CasADi's, with a warning.
"""

import ctypes
import hashlib
import importlib.machinery
import importlib.util
import json
import os
import platform
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import uuid
import warnings
from functools import partial
from pathlib import Path

import numpy as np

from .codegen import FUNCTIONS, generate_c
from .errors import SerialdynError, describe
from .numeric import MATRICES, SCALARS, TERMS, as_params, as_states

NAME = "model"
LIBRARY = "library.so"
LAYOUT = "serialdyn-cache-1"    # changes when what an entry holds changes
DEFAULT_FLAGS = ("-O2",)
SUFFIX = {term: suffix for suffix, (term, _, _) in FUNCTIONS.items()}
_WARNED = set()
_CALLERS = {}   # library path -> the loaded caller extension module


class CompileError(RuntimeError):
    """The C compiler failed on code serialdyn generated (a bug, or a broken compiler)."""


def compile_eom(eom, cache=None, native=False, flags=DEFAULT_FLAGS, compiler=None, formulation="recursive"):
    """The numeric methods of ``eom`` backed by compiled C (see ``Compiled``).

    cache: the cache directory (default $SERIALDYN_CACHE, else $XDG_CACHE_HOME/serialdyn or
    ~/.cache/serialdyn). native: add -march=native (the host's CPU is then part of the key).
    flags: the compiler's optimization flags (-fPIC -shared are always added). compiler: a
    command (default $CC, else cc, gcc or clang on PATH). formulation: as for generate_c.
    """
    command = compiler_command(compiler)
    flags = _flags(flags) + (["-march=native"] if native else [])
    if command is None:
        _warn_once("serialdyn: no C compiler found (cc, gcc, clang or $CC); eom.compile() evaluates "
                   "with CasADi instead, tens of microseconds a call", stacklevel=4)
        return Compiled(eom, None, {}, "casadi")
    directory = cache_directory(cache)
    with tempfile.TemporaryDirectory() as scratch:
        paths = generate_c(eom, scratch, NAME, formulation=formulation, batch=True)
        sources = {Path(p).name: Path(p).read_text() for p in paths}
    path = cached_library(directory, command, flags + ["-fPIC", "-shared"], sources, ["-lm"])
    library = _load(path)
    functions = {s: getattr(library, f"{NAME}_{s}_batch") for s in FUNCTIONS}
    for suffix, function in functions.items():
        function.argtypes = [ctypes.c_int] + [ctypes.c_void_p] * (len(TERMS[FUNCTIONS[suffix][0]]) + 2)
        function.restype = ctypes.c_int
    caller = load_caller(directory, command)
    return Compiled(eom, path, functions, "c" if caller else "ctypes", caller)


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

    def __init__(self, eom, path, functions, backend, caller=None):
        self.eom, self.n, self.param_names = eom, eom.n, eom.param_names
        self.path, self.backend = path, backend     # backend: "c", "ctypes" or "casadi"
        self._functions = functions
        self._sizes = {s: _size(FUNCTIONS[s][0], self.n) for s in FUNCTIONS}
        p = len(eom.param_names)
        self._fast = {s: (partial(caller.call, ctypes.cast(functions[s], ctypes.c_void_p).value, self.n, p,
                                  *self._sizes[s]) if caller else _not_accepted) for s in FUNCTIONS}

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

    def evaluate(self, name, theta=None, dtheta=None, ddtheta=None, tau=None, params=None, out=None):
        """A term by its name in numeric.TERMS ("tau", "I", "C", ...), as eom.evaluate."""
        if name not in SUFFIX:
            raise SerialdynError(f"name: {describe(name)} is not compiled; expected one of {sorted(SUFFIX)}")
        given = {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": tau}
        return self._call(SUFFIX[name], params, out, *(given[x] for x in TERMS[name]))

    def _call(self, suffix, params, out, *inputs):
        result = self._fast[suffix](params, out, *inputs)
        if result is None or result.__class__ is int:   # not accepted as given, or the C failed
            return self._checked(suffix, params, out, inputs)
        return result

    def _checked(self, suffix, params, out, inputs):
        """The validating path: SerialdynError for bad input, else the C on converted arrays."""
        term = FUNCTIONS[suffix][0]
        arrays, count = self._states(term, inputs)
        if self.param_names:
            params = as_params(params, self.param_names)
        elif params is not None and len(np.atleast_1d(params)):
            raise SerialdynError(f"params: {describe(params)} given, but the chain has no symbolic parameters")
        else:
            params = None
        rows, cols, rank = self._sizes[suffix]
        shape = ((count,) if count else ()) + (rows, cols)[:rank]
        target = np.empty(shape) if out is None else _checked_out(out, shape, arrays + [params])
        if self._run(suffix, arrays, count, params, target):
            at = f"one of the {count} states" if count else f"theta={describe(arrays[0].tolist())}"
            raise SerialdynError(f"{suffix}: I(theta) is not positive definite at {at}; expected a chain "
                                 "(and params) with positive masses and inertias")
        return float(target) if out is None and not shape else target

    def _states(self, term, inputs):
        """(C-order float64 arrays, all (N, n) or all (n,), and N or 0), from as_states."""
        checked = [as_states(x, self.n, key) for x, key in zip(inputs, TERMS[term])]
        counts = {batch for _, batch in checked if batch is not None}
        if len(counts) > 1:
            raise SerialdynError(f"{', '.join(TERMS[term])}: {sorted(counts)} states; expected one number of "
                                 "states for all (or single states, shared)")
        count = counts.pop() if counts else 0
        if count > 2 ** 31 - 1:
            raise SerialdynError(f"{TERMS[term][0]}: {count} states; expected at most {2 ** 31 - 1} a call")
        shape = (count, self.n) if count else (self.n,)
        return [np.ascontiguousarray(a if a.shape == shape else np.broadcast_to(a, shape)) for a, _ in checked], count

    def _run(self, suffix, arrays, count, params, out):
        """Fill ``out`` (C order, float64) from prepared inputs; the C's status (only the forward
        dynamics fails: 1 when I is not positive definite)."""
        if self.backend == "c":
            result = self._fast[suffix](params, out, *arrays)
            if result is None:
                raise AssertionError(f"the caller refused checked arrays for {suffix}")
            return 0 if result is out else result
        if self.backend == "ctypes":
            return _ctypes_call(self._functions[suffix], arrays, count, params, out, self._sizes[suffix][1] > 1)
        term = FUNCTIONS[suffix][0]
        value = self.eom.evaluate(term, **dict(zip(TERMS[term], arrays)), params=params)
        out[...] = value
        return int(suffix == "forward_dynamics" and not np.all(np.isfinite(out)))

    def __repr__(self):
        return f"<serialdyn.Compiled ({self.backend}) of {self.eom.chain!r}>"


def _not_accepted(*args):
    return None


def _size(term, n):
    """(rows, cols) of a term's value in C, and the rank of its numpy value."""
    return (1, 1, 0) if term in SCALARS else (n, n, 2) if term in MATRICES else (n, 1, 1)


def _checked_out(out, shape, arrays):
    if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == shape
            and out.flags.c_contiguous and out.flags.writeable):
        got = f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray) else describe(out)
        raise SerialdynError(f"out: {got}; expected a writeable C-order float64 array of shape {shape}")
    if any(a is not None and np.may_share_memory(out, a) for a in arrays):
        raise SerialdynError("out: shares memory with an input; expected a separate array")
    return out


def _ctypes_call(function, arrays, count, params, out, matrix):
    """NAME_f_batch through ctypes, then C's column-major matrices transposed."""
    status = function(max(count, 1), *(a.ctypes.data for a in arrays),
                      None if params is None else params.ctypes.data, out.ctypes.data)
    if matrix:
        out[...] = np.swapaxes(out, -1, -2).copy()
    return status


# The compiler and the cache

def compiler_command(compiler=None):
    """The compiler as an argument list: ``compiler``, else $CC, else cc, gcc or clang; None if absent."""
    if compiler is not None:
        words = shlex.split(compiler) if isinstance(compiler, str) else None
        if not words or shutil.which(words[0]) is None:
            raise SerialdynError(f"compiler: {describe(compiler)} is not a command found on PATH; "
                                 "expected e.g. 'cc', 'gcc' or a path to a C compiler")
        return [shutil.which(words[0])] + words[1:]
    if os.environ.get("CC"):
        words = shlex.split(os.environ["CC"])
        return [shutil.which(words[0])] + words[1:] if shutil.which(words[0]) else None
    found = next((shutil.which(c) for c in ("cc", "gcc", "clang") if shutil.which(c)), None)
    return [found] if found else None


def _flags(flags):
    if isinstance(flags, str) or not all(isinstance(f, str) for f in flags):
        raise SerialdynError(f"flags: {describe(flags)}; expected a list of strings such as ['-O2']")
    return list(flags)


def cache_directory(cache=None):
    """``cache``, else $SERIALDYN_CACHE, else $XDG_CACHE_HOME/serialdyn or ~/.cache/serialdyn."""
    default = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "serialdyn"
    directory = Path(cache if cache is not None else os.environ.get("SERIALDYN_CACHE") or default)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise SerialdynError(f"cache: {str(directory)!r} cannot be created ({error.strerror}); expected a "
                             "writable directory (the cache= argument or $SERIALDYN_CACHE)") from None
    if not os.access(directory, os.W_OK):
        raise SerialdynError(f"cache: {str(directory)!r} is not writable; expected a writable directory "
                             "(the cache= argument or $SERIALDYN_CACHE)")
    return directory


def cache_key(command, flags, sources, identity=()):
    """SHA-256 of what decides the library's bytes: the compiler (its file's identity, not a
    subprocess), the flags, the host CPU under -march=native, and the sources without their
    opening comment (which carries the generation date)."""
    digest = hashlib.sha256(LAYOUT.encode())
    executable = os.stat(os.path.realpath(command[0]))
    parts = [os.path.realpath(command[0]), str(executable.st_size), str(executable.st_mtime_ns), *command[1:],
             "\0", *flags, "\0", platform.machine(), *identity]
    if "-march=native" in flags:
        parts.append(_host_cpu())
    for name, text in sorted(sources.items()):
        body = text.split(" */\n", 1)[1] if text.startswith("/*\n") else text
        parts += ["\0", name, "\0", body]
    for part in parts:
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()


def _host_cpu():
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.processor()
    return "\n".join(sorted({x for x in lines if x.startswith(("model name", "flags"))}))


def cached_library(directory, command, flags, sources, libraries=(), identity=()):
    """The path of the valid library built from ``sources``, compiling only if none is cached;
    ``identity``: what else the library's bytes depend on."""
    key = cache_key(command, flags + list(libraries), sources, identity)
    entry = directory / key
    if not valid_entry(entry, key):
        build(directory, key, command, flags, sources, libraries)
    return entry / LIBRARY


def valid_entry(entry, key):
    """Whether ``entry`` holds a library whose sidecar names ``key`` and the library's SHA-256."""
    try:
        meta = json.loads((entry / "meta.json").read_text())
        return meta["key"] == key and meta["sha256"] == hashlib.sha256((entry / LIBRARY).read_bytes()).hexdigest()
    except (OSError, ValueError, KeyError, TypeError):
        return False


def build(directory, key, command, flags, sources, libraries):
    """Compile in a private directory, then rename it to ``key`` in one step."""
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=directory))
    try:
        for name, text in sources.items():
            (work / name).write_text(text)
        # Relative names: the library's bytes then do not depend on the private directory's name.
        arguments = [*command, *flags, "-o", LIBRARY, *(n for n in sources if n.endswith(".c")), *libraries]
        result = subprocess.run(arguments, capture_output=True, text=True, cwd=work)
        if result.returncode != 0:
            raise CompileError(f"{shlex.join(arguments)} failed:\n{result.stderr[-4000:]}")
        digest = hashlib.sha256((work / LIBRARY).read_bytes()).hexdigest()
        (work / "meta.json").write_text(json.dumps({"key": key, "sha256": digest, "command": arguments}, indent=1))
        publish(work, directory / key, key)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def publish(work, entry, key):
    """Rename ``work`` to ``entry``; an entry already there is kept if valid (another process
    built it first) or moved aside and deleted if not."""
    for _ in range(5):
        try:
            os.replace(work, entry)
            return
        except OSError:
            if valid_entry(entry, key):
                return
        aside = entry.with_name(f".stale-{uuid.uuid4().hex}")
        try:
            os.replace(entry, aside)
        except FileNotFoundError:
            continue
        if aside.is_dir():
            shutil.rmtree(aside, ignore_errors=True)
        else:
            aside.unlink()
    raise CompileError(f"cache: could not put a library at {str(entry)!r}")


def load_caller(directory, command):
    """The caller extension for this Python and numpy (built and cached), or None with a
    warning when Python's headers are missing or it does not build."""
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").exists():
        _warn_once(f"serialdyn: Python.h not found in {include} (install the Python development "
                   "headers); compiled calls go through ctypes, about 30 us a call instead of 1", stacklevel=5)
        return None
    flags = [*DEFAULT_FLAGS, "-fPIC", "-shared", f"-I{include}", f"-I{np.get_include()}",
             *(["-undefined", "dynamic_lookup"] if sys.platform == "darwin" else [])]
    identity = [sys.version, sysconfig.get_config_var("EXT_SUFFIX") or "", np.__version__]
    try:
        path = cached_library(directory, command, flags, {"caller.c": CALLER_SOURCE}, identity=identity)
    except CompileError as error:
        _warn_once(f"serialdyn: the caller extension did not build; compiled calls go through ctypes\n{error}",
                   stacklevel=5)
        return None
    if str(path) not in _CALLERS:
        loader = importlib.machinery.ExtensionFileLoader("_serialdyn_caller", str(path))
        module = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
        loader.exec_module(module)
        _CALLERS[str(path)] = module
    return _CALLERS[str(path)]


def _warn_once(message, stacklevel):
    """warnings.warn, once per process; stacklevel points at the user's eom.compile()."""
    if message not in _WARNED:
        _WARNED.add(message)
        warnings.warn(message, RuntimeWarning, stacklevel=stacklevel)


# call(address, n, p, rows, cols, rank, params, out, x1[, x2[, x3]]) calls the _batch function at
# address on the states x (all (n,) or all (N, n)) and returns out, a new array of
# rank dimensions after N (0: a float, 1: (rows,), 2: (rows, cols)), so that n = 1 keeps its shape; C's column-major matrices are transposed in place. It returns None when an
# argument is not exactly as the C needs it, and the C's status when that is not 0.
CALLER_SOURCE = r"""
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <Python.h>
#include <limits.h>
#include <math.h>
#include <numpy/arrayobject.h>

typedef int (*one)(int, const double *, const double *, double *);
typedef int (*two)(int, const double *, const double *, const double *, double *);
typedef int (*three)(int, const double *, const double *, const double *, const double *, double *);

/* A finite float64 C-order array of ndim dimensions, of shape (count, n) or (n,). */
static const double *states(PyObject *object, int ndim, npy_intp count, npy_intp n)
{
    PyArrayObject *a = (PyArrayObject *)object;
    const double *x;
    npy_intp k, size = ndim == 2 ? count * n : n;
    if (!PyArray_Check(object) || PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISCARRAY_RO(a)
        || PyArray_NDIM(a) != ndim || PyArray_DIM(a, ndim - 1) != n || PyArray_SIZE(a) != size)
        return NULL;
    x = (const double *)PyArray_DATA(a);
    for (k = 0; k < size; ++k)
        if (!isfinite(x[k])) return NULL;
    return x;
}

static int overlaps(const double *a, npy_intp na, const double *b, npy_intp nb)
{
    return a && b && a < b + nb && b < a + na;
}

static PyObject *call(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    const double *x[3] = {NULL, NULL, NULL}, *params = NULL;
    double *y, scalar;
    npy_intp n, p, rows, cols, rank, count = 0, dims[3], size, i, j, s;
    int inputs = (int)nargs - 8, ndim, nd = 0, k, status;
    void *address;
    PyObject *out;
    (void)self;
    if (inputs < 1 || inputs > 3) {
        PyErr_SetString(PyExc_TypeError, "call: expected 9 to 11 arguments");
        return NULL;
    }
    address = PyLong_AsVoidPtr(args[0]);
    n = PyLong_AsSsize_t(args[1]);
    p = PyLong_AsSsize_t(args[2]);
    rows = PyLong_AsSsize_t(args[3]);
    cols = PyLong_AsSsize_t(args[4]);
    rank = PyLong_AsSsize_t(args[5]);
    if (PyErr_Occurred()) return NULL;
    if (!PyArray_Check(args[8])) Py_RETURN_NONE;
    ndim = PyArray_NDIM((PyArrayObject *)args[8]);
    if (ndim == 2) count = PyArray_DIM((PyArrayObject *)args[8], 0);
    if ((ndim != 1 && ndim != 2) || (ndim == 2 && (count < 1 || count > INT_MAX))) Py_RETURN_NONE;
    for (k = 0; k < inputs; ++k)
        if (!(x[k] = states(args[8 + k], ndim, count, n))) Py_RETURN_NONE;
    if (p) {
        if (!(params = states(args[6], 1, 0, p))) Py_RETURN_NONE;
    } else if (args[6] != Py_None) Py_RETURN_NONE;
    if (count) dims[nd++] = count;
    if (rank >= 1) dims[nd++] = rows;
    if (rank == 2) dims[nd++] = cols;
    size = (count ? count : 1) * rows * cols;
    out = args[7];
    if (out == Py_None && nd == 0) {
        y = &scalar;
    } else if (out == Py_None) {
        if (!(out = PyArray_SimpleNew(nd, dims, NPY_DOUBLE))) return NULL;
        y = (double *)PyArray_DATA((PyArrayObject *)out);
    } else {
        PyArrayObject *o = (PyArrayObject *)out;
        if (!PyArray_Check(out) || PyArray_TYPE(o) != NPY_DOUBLE || !PyArray_ISCARRAY(o)
            || PyArray_NDIM(o) != nd || PyArray_SIZE(o) != size) Py_RETURN_NONE;
        for (k = 0; k < nd; ++k)
            if (PyArray_DIM(o, k) != dims[k]) Py_RETURN_NONE;
        y = (double *)PyArray_DATA(o);
        for (k = 0; k < inputs; ++k)
            if (overlaps(y, size, x[k], ndim == 2 ? count * n : n)) Py_RETURN_NONE;
        if (overlaps(y, size, params, p)) Py_RETURN_NONE;
        Py_INCREF(out);
    }
#define CALL (inputs == 1 ? ((one)address)((int)(count ? count : 1), x[0], params, y) \
              : inputs == 2 ? ((two)address)((int)(count ? count : 1), x[0], x[1], params, y) \
              : ((three)address)((int)(count ? count : 1), x[0], x[1], x[2], params, y))
    if (count > 1) {
        Py_BEGIN_ALLOW_THREADS
        status = CALL;
        Py_END_ALLOW_THREADS
    } else {
        status = CALL;
    }
    if (cols > 1)   /* column-major to row-major, each matrix in place */
        for (s = 0; s < (count ? count : 1); ++s)
            for (j = 0; j < cols; ++j)
                for (i = j + 1; i < rows; ++i) {
                    double t = y[s * rows * cols + j * rows + i];
                    y[s * rows * cols + j * rows + i] = y[s * rows * cols + i * cols + j];
                    y[s * rows * cols + i * cols + j] = t;
                }
    if (y == &scalar)
        return status ? PyLong_FromLong(status) : PyFloat_FromDouble(scalar);
    if (status) {
        Py_DECREF(out);
        return PyLong_FromLong(status);
    }
    return out;
}

static PyMethodDef methods[] = {
    {"call", (PyCFunction)(void (*)(void))call, METH_FASTCALL, NULL},
    {NULL, NULL, 0, NULL}
};
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_serialdyn_caller", NULL, -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__serialdyn_caller(void)
{
    import_array();
    return PyModule_Create(&module);
}
"""
