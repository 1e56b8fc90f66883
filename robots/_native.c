/* The input checks of Robot's dynamics calls, compiled.
 *
 * Robot.mass_matrix/coriolis/gravity/inverse_dynamics/forward_dynamics check
 * their inputs (or result) before and after one pinocchio call; in Python the
 * check (``x.dtype is float64``, ``x.ndim == 1``, ``hypot(*x.tolist()) < BIG``)
 * costs a third of the call itself. These two functions make the same
 * decisions in one call each; robots/robot.py keeps the Python form for a build
 * without a C compiler, and tests/robots/test_native.py checks that both agree.
 *
 *   vectors(*arrays) -> bool: every argument is a 1-D float64 buffer (native
 *       byte order, any stride).
 *   small(*arrays) -> bool: vectors(*arrays) and the Euclidean norm of all
 *       their entries together is finite and below MAX_MAGNITUDE (1e50).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define MAX_MAGNITUDE 1e50

/* 1 when obj is a 1-D float64 buffer; then *view is held (release it). */
static int vector_view(PyObject *obj, Py_buffer *view) {
    if (PyObject_GetBuffer(obj, view, PyBUF_STRIDES | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        return 0;
    }
    if (view->ndim == 1 && view->itemsize == 8 && view->format != NULL &&
        strcmp(view->format, "d") == 0) {
        return 1;
    }
    PyBuffer_Release(view);
    return 0;
}

static PyObject *vectors(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    for (Py_ssize_t k = 0; k < nargs; k++) {
        Py_buffer v;
        if (!vector_view(args[k], &v)) {
            Py_RETURN_FALSE;
        }
        PyBuffer_Release(&v);
    }
    Py_RETURN_TRUE;
}

static PyObject *small(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    double sum = 0.0;
    for (Py_ssize_t k = 0; k < nargs; k++) {
        Py_buffer v;
        if (!vector_view(args[k], &v)) {
            Py_RETURN_FALSE;
        }
        const char *p = v.buf;
        int ok = 1;
        for (Py_ssize_t i = 0; i < v.shape[0]; i++) {
            const double x = *(const double *)(p + i * v.strides[0]);
            /* (|x| < MAX_MAGNITUDE is false for NaN; below it, x² cannot overflow) */
            if (!(fabs(x) < MAX_MAGNITUDE)) {
                ok = 0;
                break;
            }
            sum += x * x;
        }
        PyBuffer_Release(&v);
        if (!ok) {
            Py_RETURN_FALSE;
        }
    }
    return PyBool_FromLong(sqrt(sum) < MAX_MAGNITUDE);
}

static PyMethodDef methods[] = {
    {"vectors", (PyCFunction)(void (*)(void))vectors, METH_FASTCALL,
     "vectors(*arrays) -> bool: every argument is a 1-D float64 array."},
    {"small", (PyCFunction)(void (*)(void))small, METH_FASTCALL,
     "small(*arrays) -> bool: 1-D float64 arrays whose joint norm is finite and "
     "below MAX_MAGNITUDE."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_native", "The input checks of Robot's dynamics calls.",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__native(void) {
    PyObject *m = PyModule_Create(&module);
    if (m != NULL && PyModule_AddObject(m, "MAX_MAGNITUDE", PyFloat_FromDouble(MAX_MAGNITUDE)) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
