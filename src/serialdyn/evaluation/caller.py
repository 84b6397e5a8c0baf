"""A small CPython extension that calls the generated _batch functions in one step.

ctypes alone costs 1-2 us per array argument; this checks the arrays (float64, C order,
shapes, finite values, no overlap), allocates only the result and calls the C. It is built
and cached like the libraries it calls; without Python's headers there is none, and
compiled calls go through ctypes.
"""

import importlib.machinery
import importlib.util
import sys
import sysconfig
from pathlib import Path

import numpy as np

from ..descriptions.symbols import MAGNITUDE
from .cache import CompileError, cached_library, warn_once

FLAGS = ("-O2",)
_CALLERS = {}   # library path -> the loaded caller extension module


def load_caller(directory, command):
    """The caller extension for this Python and numpy (built and cached), or None with a
    warning when Python's headers are missing or it does not build."""
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").exists():
        warn_once(f"serialdyn: Python.h not found in {include} (install the Python development "
                   "headers); compiled calls go through ctypes, about 30 us a call instead of 1", stacklevel=5)
        return None
    flags = [*FLAGS, "-fPIC", "-shared", f"-I{include}", f"-I{np.get_include()}",
             *(["-undefined", "dynamic_lookup"] if sys.platform == "darwin" else [])]
    identity = [sys.version, sysconfig.get_config_var("EXT_SUFFIX") or "", np.__version__]
    try:
        path = cached_library(directory, command, flags, {"caller.c": CALLER_SOURCE}, identity=identity)
    except CompileError as error:
        warn_once(f"serialdyn: the caller extension did not build; compiled calls go through ctypes\n{error}",
                   stacklevel=5)
        return None
    if str(path) not in _CALLERS:
        loader = importlib.machinery.ExtensionFileLoader("_serialdyn_caller", str(path))
        module = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
        loader.exec_module(module)
        _CALLERS[str(path)] = module
    return _CALLERS[str(path)]


# call(address, n, p, rows, cols, rank, params, out, x1[, x2[, x3]]) calls the _batch function at
# address on the states x (all (n,) or all (N, n)) and returns out, a new array of
# rank dimensions after N (0: a float, 1: (rows,), 2: (rows, cols)), so that n = 1 keeps its shape; C's
# column-major matrices are transposed in place (rows x cols ones through a copy). It returns None when an
# argument is not exactly as the C needs it, and the C's status when that is not 0.
# call_planes(address, n, p, k, params, out, x1, x2, x3) calls a _planes_batch function, which writes k
# matrices a state into k arrays (N, n, n), or (n, n): new ones or out's (a tuple of k), returned as a tuple;
# None and the status as for call.
CALLER_SOURCE = r"""
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <Python.h>
#include <limits.h>
#include <math.h>
#include <string.h>
#include <numpy/arrayobject.h>

#define MAGNITUDE SD_MAGNITUDE

typedef int (*one)(int, const double *, const double *, double *);
typedef int (*two)(int, const double *, const double *, const double *, double *);
typedef int (*three)(int, const double *, const double *, const double *, const double *, double *);
typedef int (*planar)(int, const double *, const double *, const double *, const double *, double *const *);

/* A float64 C-order array of ndim dimensions, of shape (count, n) or (n,), each value within
 * +-MAGNITUDE (NaN and infinities are not). */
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
        if (!(fabs(x[k]) <= MAGNITUDE)) return NULL;
    return x;
}

static int overlaps(const double *a, npy_intp na, const double *b, npy_intp nb)
{
    return a && b && a < b + nb && b < a + na;
}

/* The states args[0..inputs) (all (n,) or all (count, n)) into x, setting ndim and count, and the
 * params given (p values, or None when p is 0): 0 when an argument is not exactly as the C needs it. */
static int prepared(PyObject *const *args, int inputs, npy_intp n, npy_intp p, PyObject *given,
                    const double **x, const double **params, int *ndim, npy_intp *count)
{
    int k;
    if (!PyArray_Check(args[0])) return 0;
    *ndim = PyArray_NDIM((PyArrayObject *)args[0]);
    *count = *ndim == 2 ? PyArray_DIM((PyArrayObject *)args[0], 0) : 0;
    if ((*ndim != 1 && *ndim != 2) || (*ndim == 2 && (*count < 1 || *count > INT_MAX))) return 0;
    for (k = 0; k < inputs; ++k)
        if (!(x[k] = states(args[k], *ndim, *count, n))) return 0;
    if (p) return (*params = states(given, 1, 0, p)) != NULL;
    return given == Py_None;
}

/* The data of out if it is a writeable float64 C-order array of the nd dims (size values) that
 * overlaps none of the inputs x (xsize values each) and params (p); else NULL. */
static double *writable(PyObject *out, int nd, const npy_intp *dims, npy_intp size, const double *const *x,
                        int inputs, npy_intp xsize, const double *params, npy_intp p)
{
    PyArrayObject *o = (PyArrayObject *)out;
    double *y;
    int k;
    if (!PyArray_Check(out) || PyArray_TYPE(o) != NPY_DOUBLE || !PyArray_ISCARRAY(o)
        || PyArray_NDIM(o) != nd || PyArray_SIZE(o) != size) return NULL;
    for (k = 0; k < nd; ++k)
        if (PyArray_DIM(o, k) != dims[k]) return NULL;
    y = (double *)PyArray_DATA(o);
    for (k = 0; k < inputs; ++k)
        if (overlaps(y, size, x[k], xsize)) return NULL;
    return overlaps(y, size, params, p) ? NULL : y;
}

static PyObject *call(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    const double *x[3] = {NULL, NULL, NULL}, *params = NULL;
    double *y, scalar;
    npy_intp n, p, rows, cols, rank, count = 0, dims[3], size, i, j, s;
    int inputs = (int)nargs - 8, ndim, nd = 0, status;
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
    if (!prepared(args + 8, inputs, n, p, args[6], x, &params, &ndim, &count)) Py_RETURN_NONE;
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
        if (!(y = writable(out, nd, dims, size, x, inputs, ndim == 2 ? count * n : n, params, p))) Py_RETURN_NONE;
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
    if (cols > 1 && rows != cols) {   /* column-major to row-major, each matrix through a copy */
        double *t = (double *)PyMem_Malloc((size_t)(rows * cols) * sizeof(double));
        if (!t) {
            Py_DECREF(out);
            return PyErr_NoMemory();
        }
        for (s = 0; s < (count ? count : 1); ++s) {
            memcpy(t, y + s * rows * cols, (size_t)(rows * cols) * sizeof(double));
            for (j = 0; j < cols; ++j)
                for (i = 0; i < rows; ++i)
                    y[s * rows * cols + i * cols + j] = t[j * rows + i];
        }
        PyMem_Free(t);
    } else if (cols > 1)   /* square: each matrix in place */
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

static PyObject *call_planes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    const double *x[3] = {NULL, NULL, NULL}, *params = NULL;
    double *planes[3];
    npy_intp n, p, k, count = 0, dims[3], size;
    int ndim, nd = 0, i, j, status;
    void *address;
    PyObject *out, *result;
    (void)self;
    if (nargs != 9) {
        PyErr_SetString(PyExc_TypeError, "call_planes: expected 9 arguments");
        return NULL;
    }
    out = args[5];
    address = PyLong_AsVoidPtr(args[0]);
    n = PyLong_AsSsize_t(args[1]);
    p = PyLong_AsSsize_t(args[2]);
    k = PyLong_AsSsize_t(args[3]);
    if (PyErr_Occurred()) return NULL;
    if (k < 1 || k > 3) {
        PyErr_SetString(PyExc_ValueError, "call_planes: expected 1 to 3 planes");
        return NULL;
    }
    if (!prepared(args + 6, 3, n, p, args[4], x, &params, &ndim, &count)) Py_RETURN_NONE;
    if (count) dims[nd++] = count;
    dims[nd++] = n;
    dims[nd++] = n;
    size = (count ? count : 1) * n * n;
    if (out == Py_None) {
        if (!(result = PyTuple_New(k))) return NULL;
        for (j = 0; j < k; ++j) {
            PyObject *plane = PyArray_SimpleNew(nd, dims, NPY_DOUBLE);
            if (!plane) {
                Py_DECREF(result);
                return NULL;
            }
            PyTuple_SET_ITEM(result, j, plane);
            planes[j] = (double *)PyArray_DATA((PyArrayObject *)plane);
        }
    } else {
        if (!PyTuple_Check(out) || PyTuple_GET_SIZE(out) != k) Py_RETURN_NONE;
        for (j = 0; j < k; ++j) {
            planes[j] = writable(PyTuple_GET_ITEM(out, j), nd, dims, size, x, 3, ndim == 2 ? count * n : n, params, p);
            if (!planes[j]) Py_RETURN_NONE;
            for (i = 0; i < j; ++i)
                if (overlaps(planes[i], size, planes[j], size)) Py_RETURN_NONE;
        }
        Py_INCREF(out);
        result = out;
    }
    if (count > 1) {
        Py_BEGIN_ALLOW_THREADS
        status = ((planar)address)((int)(count ? count : 1), x[0], x[1], x[2], params, planes);
        Py_END_ALLOW_THREADS
    } else {
        status = ((planar)address)(1, x[0], x[1], x[2], params, planes);
    }
    if (status) {
        Py_DECREF(result);
        return PyLong_FromLong(status);
    }
    return result;
}

static PyMethodDef methods[] = {
    {"call", (PyCFunction)(void (*)(void))call, METH_FASTCALL, NULL},
    {"call_planes", (PyCFunction)(void (*)(void))call_planes, METH_FASTCALL, NULL},
    {NULL, NULL, 0, NULL}
};
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_serialdyn_caller", NULL, -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__serialdyn_caller(void)
{
    import_array();
    return PyModule_Create(&module);
}
""".replace("SD_MAGNITUDE", repr(MAGNITUDE))
