"""Compiling and calling generated C in the tests.

``Library`` loads a shared object with ctypes (which releases the GIL during a call, so
threads really run the C at once) and calls NAME_<function> with numpy arrays. ``driver``
writes a C program that reads states from stdin, calls every function and prints the
results, for the sanitizer build, which cannot be loaded into Python.
"""

import ctypes
import shutil
import subprocess

import numpy as np

from serialdyn.c.codegen import FUNCTIONS
from serialdyn.mechanics.terms import TERMS

CC = shutil.which("cc") or shutil.which("gcc")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"]
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"]
# libm is all the generated code may call.
LIBM = {"sin", "cos", "sincos", "sqrt", "pow", "fabs", "tan", "exp", "log", "atan2", "copysign"}


def compile_c(sources, output, flags, link=True):
    """cc STRICT flags -o output sources; raises with the compiler's messages on failure."""
    command = [CC, *STRICT, *flags, "-o", str(output), *map(str, sources)] + (["-lm"] if link else [])
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, f"{' '.join(command)}\n{result.stderr}"
    return output


def symbols(object_file):
    """(type letter, name) of every symbol nm lists."""
    out = subprocess.run(["nm", str(object_file)], capture_output=True, text=True, check=True).stdout
    return [(line.split()[-2], line.split()[-1]) for line in out.splitlines() if line.strip()]


def shapes(eom, suffix):
    """The inputs of NAME_<suffix> and the shape of its output."""
    term = FUNCTIONS[suffix][0]
    return TERMS[term], eom.expression(term).shape


SUFFIX = {term: suffix for suffix, (term, _, _) in FUNCTIONS.items()}


class Library:
    """NAME_<function> of a compiled shared object, called with numpy arrays; also with the
    numeric methods of an EquationsOfMotion (so pin_oracle.assert_agrees can check it)."""

    def __init__(self, path, name, eom, params=None):
        self.dll, self.name, self.eom, self.params = ctypes.CDLL(str(path)), name, eom, params
        self.chain = eom.chain

    def evaluate(self, term, theta=None, dtheta=None, ddtheta=None, tau=None):
        given = {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": tau}
        return self(SUFFIX[term], *(given[x] for x in TERMS[term]), params=self.params)

    def mass_matrix(self, theta):
        return self.evaluate("I", theta=theta)

    def inverse_dynamics(self, theta, dtheta, ddtheta):
        return self.evaluate("tau", theta=theta, dtheta=dtheta, ddtheta=ddtheta)

    def forward_dynamics(self, theta, dtheta, tau):
        return self.evaluate("forward_dynamics", theta=theta, dtheta=dtheta, tau=tau)

    def __call__(self, suffix, *values, params=None, batch=None):
        inputs, (rows, cols) = shapes(self.eom, suffix)
        assert len(values) == len(inputs), (suffix, inputs)
        arrays = [np.ascontiguousarray(v, dtype=float) for v in values]
        count = arrays[0].shape[0] if batch else None
        out = np.zeros((count, rows * cols) if batch else rows * cols)
        pointer = ctypes.POINTER(ctypes.c_double)
        args = [a.ctypes.data_as(pointer) for a in arrays]
        p = None if params is None else np.ascontiguousarray(params, dtype=float)
        args.append(None if p is None else p.ctypes.data_as(pointer))
        args.append(out.ctypes.data_as(pointer))
        function = getattr(self.dll, f"{self.name}_{suffix}" + ("_batch" if batch else ""))
        function.restype = ctypes.c_int
        status = function(ctypes.c_int(count), *args) if batch else function(*args)
        assert status == 0, f"{self.name}_{suffix} returned {status}"
        if rows * cols == 1:
            return out.reshape(-1) if batch else float(out[0])
        shape = (rows,) if cols == 1 else (cols, rows)    # C is column-major
        result = out.reshape(((count,) if batch else ()) + shape)
        return result if cols == 1 else np.swapaxes(result, -1, -2)


def driver(name, eom):
    """C source of a program that, for each line of stdin holding theta, dtheta, ddtheta, tau
    (NDOF values each) and params (NPARAM), prints every function's output, one value a line."""
    n, p = eom.n, len(eom.param_names)
    calls = []
    for suffix in FUNCTIONS:
        inputs, (rows, cols) = shapes(eom, suffix)
        args = ", ".join(list(inputs) + ["params", "out"])
        calls.append(f"        if ({name}_{suffix}({args}) != 0) return 2;\n"
                     f"        for (k = 0; k < {rows * cols}; ++k) printf(\"%.17g\\n\", out[k]);\n")
    return (f"#include <stdio.h>\n#include \"{name}.h\"\n\n"
            "static int read_values(double *x, int count)\n{\n    int k;\n"
            "    for (k = 0; k < count; ++k)\n        if (scanf(\"%lf\", &x[k]) != 1) return 0;\n"
            "    return 1;\n}\n\n"
            f"int main(void)\n{{\n    double theta[{n}], dtheta[{n}], ddtheta[{n}], tau[{n}], "
            f"params[{max(p, 1)}], out[{n * n}];\n    int k;\n"
            f"    while (read_values(theta, {n}) && read_values(dtheta, {n}) && read_values(ddtheta, {n}) && read_values(tau, {n})"
            f" && read_values(params, {p})) {{\n"
            + "".join(calls) + "    }\n    return 0;\n}\n")


def run_driver(program, eom, states, params=()):
    """Every function's output at each state, as the driver prints them: a list per state."""
    text = "\n".join(" ".join(repr(float(x)) for x in np.concatenate([*state, params])) for state in states)
    result = subprocess.run([str(program)], input=text + "\n", capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    values = np.array([float(x) for x in result.stdout.split()])
    return values.reshape(len(states), -1)
