/* The damped least-squares step of planner.ik's fast attempt, compiled, and
 * the cheap checks of its target (rigid) and of a closed-form branch (gaps).
 *
 * step(J, e, lam2, q, lo, hi, max_step2, out) -> status
 *
 * Computes the step of planner.ik.damping.solve_damped,
 *
 *     dq = J^T (J J^T + lam2 I)^-1 e = (J^T J + lam2 I)^-1 J^T e,
 *
 * on the smaller damped Gram matrix (J^T J when n <= m), by Cholesky, and
 * writes out = q + dq. It stands in for the dsyrk + dposv + matrix-vector calls
 * of the Python kernel (planner/ik/kernel.py), whose per-call overhead costs
 * more than the arithmetic for these sizes; the Python code remains the
 * reference (tests/planner/test_ik_cstep.py checks that both agree).
 *
 * Arguments: J (m, n) float64 with any strides; e (m,), q, lo, hi, out (n,)
 * C-contiguous float64; lam2 > 0 and max_step2 Python floats.
 *
 * Status (the caller takes the Python path for anything but 0):
 *   0  out = q + dq, |dq|^2 <= max_step2 and lo <= out <= hi;
 *   1  the Gram matrix is not numerically positive definite (as dposv's info > 0);
 *   2  |dq|^2 > max_step2 or not finite (out not written);
 *   3  out leaves [lo, hi] (out written);
 *   4  m or n above MAX_DIM: nothing computed.
 * Wrong types or shapes raise TypeError / ValueError.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define MAX_DIM 16
#define N_BUF 6

static int get_buffer(PyObject *obj, Py_buffer *view, int flags, const char *name) {
    if (PyObject_GetBuffer(obj, view, flags | PyBUF_FORMAT) < 0) {
        return -1;
    }
    if (view->itemsize != 8 || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_TypeError, "step: %s must be a float64 array", name);
        return -1;
    }
    return 0;
}

/* dq (n) of the damped system; returns 0, or 1 when Cholesky fails. */
static int damped(const double *Jbuf, Py_ssize_t s0, Py_ssize_t s1, Py_ssize_t m,
                  Py_ssize_t n, const double *e, double lam2, double *dq) {
    double J[MAX_DIM][MAX_DIM], L[MAX_DIM][MAX_DIM], x[MAX_DIM];
    const char *base = (const char *)Jbuf;
    const int joint = n <= m;
    const Py_ssize_t k = joint ? n : m;
    for (Py_ssize_t i = 0; i < m; i++) {
        for (Py_ssize_t j = 0; j < n; j++) {
            J[i][j] = *(const double *)(base + i * s0 + j * s1);
        }
    }
    /* lower triangle of the Gram matrix and the right-hand side */
    for (Py_ssize_t a = 0; a < k; a++) {
        for (Py_ssize_t b = 0; b <= a; b++) {
            double s = 0.0;
            if (joint) {
                for (Py_ssize_t i = 0; i < m; i++) s += J[i][a] * J[i][b];
            } else {
                for (Py_ssize_t j = 0; j < n; j++) s += J[a][j] * J[b][j];
            }
            L[a][b] = a == b ? s + lam2 : s;
        }
        if (joint) {
            double s = 0.0;
            for (Py_ssize_t i = 0; i < m; i++) s += J[i][a] * e[i];
            x[a] = s;
        } else {
            x[a] = e[a];
        }
    }
    /* Cholesky L L^T, in place */
    for (Py_ssize_t a = 0; a < k; a++) {
        double d = L[a][a];
        for (Py_ssize_t c = 0; c < a; c++) d -= L[a][c] * L[a][c];
        if (!(d > 0.0) || !isfinite(d)) {
            return 1;
        }
        d = sqrt(d);
        L[a][a] = d;
        for (Py_ssize_t b = a + 1; b < k; b++) {
            double s = L[b][a];
            for (Py_ssize_t c = 0; c < a; c++) s -= L[b][c] * L[a][c];
            L[b][a] = s / d;
        }
    }
    /* forward and back substitution */
    for (Py_ssize_t a = 0; a < k; a++) {
        double s = x[a];
        for (Py_ssize_t c = 0; c < a; c++) s -= L[a][c] * x[c];
        x[a] = s / L[a][a];
    }
    for (Py_ssize_t a = k - 1; a >= 0; a--) {
        double s = x[a];
        for (Py_ssize_t c = a + 1; c < k; c++) s -= L[c][a] * x[c];
        x[a] = s / L[a][a];
    }
    if (joint) {
        for (Py_ssize_t j = 0; j < n; j++) dq[j] = x[j];
    } else {
        for (Py_ssize_t j = 0; j < n; j++) {
            double s = 0.0;
            for (Py_ssize_t i = 0; i < m; i++) s += J[i][j] * x[i];
            dq[j] = s;
        }
    }
    return 0;
}

static PyObject *step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    static const char *names[N_BUF] = {"J", "e", "q", "lo", "hi", "out"};
    static const int slots[N_BUF] = {0, 1, 3, 4, 5, 7};
    Py_buffer views[N_BUF];
    int got = 0;
    long status = -1;
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "step takes 8 positional arguments");
        return NULL;
    }
    const double lam2 = PyFloat_AsDouble(args[2]);
    const double max_step2 = PyFloat_AsDouble(args[6]);
    if (PyErr_Occurred()) {
        return NULL;
    }
    for (; got < N_BUF; got++) {
        int flags = got == 0 ? PyBUF_STRIDES : PyBUF_C_CONTIGUOUS;
        if (got == N_BUF - 1) flags |= PyBUF_WRITABLE;
        if (get_buffer(args[slots[got]], &views[got], flags, names[got]) < 0) {
            goto done;
        }
    }
    const Py_buffer *vJ = &views[0];
    if (vJ->ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "step: J must be 2-D (m, n)");
        goto done;
    }
    const Py_ssize_t m = vJ->shape[0], n = vJ->shape[1];
    if (views[1].len != 8 * m || views[2].len != 8 * n || views[3].len != 8 * n ||
        views[4].len != 8 * n || views[5].len != 8 * n) {
        PyErr_SetString(PyExc_ValueError,
                        "step: e must have m entries and q, lo, hi, out n (J is m x n)");
        goto done;
    }
    if (m < 1 || n < 1 || m > MAX_DIM || n > MAX_DIM) {
        status = 4;
        goto done;
    }
    double dq[MAX_DIM];
    if (damped(vJ->buf, vJ->strides[0], vJ->strides[1], m, n, views[1].buf, lam2, dq)) {
        status = 1;
        goto done;
    }
    double s2 = 0.0;
    for (Py_ssize_t j = 0; j < n; j++) s2 += dq[j] * dq[j];
    if (!(s2 <= max_step2)) {
        status = 2;
        goto done;
    }
    const double *q = views[2].buf, *lo = views[3].buf, *hi = views[4].buf;
    double *out = views[5].buf;
    status = 0;
    for (Py_ssize_t j = 0; j < n; j++) {
        const double v = q[j] + dq[j];
        out[j] = v;
        if (!(v >= lo[j] && v <= hi[j])) status = 3;
    }
done:
    for (int i = 0; i < got; i++) PyBuffer_Release(&views[i]);
    return status < 0 ? NULL : PyLong_FromLong(status);
}

/* rigid(T) -> bool: T is a float64 4x4 array (any strides) with finite entries,
 * last row (0, 0, 0, 1) and an orthonormal rotation of det +1, each to 1e-6:
 * the conditions of planner.ik.kernel.check_transform's Python form. */
static PyObject *rigid(PyObject *self, PyObject *obj) {
    Py_buffer v;
    (void)self;
    if (PyObject_GetBuffer(obj, &v, PyBUF_STRIDES | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        Py_RETURN_FALSE;
    }
    int ok = v.itemsize == 8 && v.format != NULL && strcmp(v.format, "d") == 0 &&
             v.ndim == 2 && v.shape[0] == 4 && v.shape[1] == 4;
    if (ok) {
        double T[4][4];
        const char *base = v.buf;
        for (int i = 0; i < 4; i++) {
            for (int j = 0; j < 4; j++) {
                T[i][j] = *(const double *)(base + i * v.strides[0] + j * v.strides[1]);
            }
        }
        const double tol = 1e-6;
        double sum = 0.0;
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 4; j++) sum += T[i][j];
        }
        ok = isfinite(sum) && fabs(T[3][0]) <= tol && fabs(T[3][1]) <= tol &&
             fabs(T[3][2]) <= tol && fabs(T[3][3] - 1.0) <= tol;
        for (int a = 0; a < 3 && ok; a++) {
            for (int b = a; b < 3 && ok; b++) {
                const double d = T[0][a] * T[0][b] + T[1][a] * T[1][b] + T[2][a] * T[2][b];
                ok = fabs(d - (a == b ? 1.0 : 0.0)) <= tol;
            }
        }
        ok = ok && T[0][0] * (T[1][1] * T[2][2] - T[1][2] * T[2][1]) -
                           T[0][1] * (T[1][0] * T[2][2] - T[1][2] * T[2][0]) +
                           T[0][2] * (T[1][0] * T[2][1] - T[1][1] * T[2][0]) >
                       0.0;
    }
    PyBuffer_Release(&v);
    return PyBool_FromLong(ok);
}

/* gaps(H, T) -> (dp2, dR2): |p_T - p_H|^2 and the squared Frobenius norm of
 * R_T - R_H for two float64 4x4 poses (any strides): the FK check of a
 * closed-form branch (planner.ik.kernel.pose_gaps is the Python form). */
static int pose_view(PyObject *obj, Py_buffer *v) {
    if (PyObject_GetBuffer(obj, v, PyBUF_STRIDES | PyBUF_FORMAT) < 0) return -1;
    if (v->itemsize != 8 || v->format == NULL || strcmp(v->format, "d") != 0 ||
        v->ndim != 2 || v->shape[0] != 4 || v->shape[1] != 4) {
        PyBuffer_Release(v);
        PyErr_SetString(PyExc_ValueError, "gaps: H and T must be float64 4x4 arrays");
        return -1;
    }
    return 0;
}

static PyObject *gaps(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    Py_buffer a, b;
    (void)self;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "gaps takes 2 positional arguments");
        return NULL;
    }
    if (pose_view(args[0], &a) < 0) return NULL;
    if (pose_view(args[1], &b) < 0) {
        PyBuffer_Release(&a);
        return NULL;
    }
    double dp2 = 0.0, dR2 = 0.0;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 4; j++) {
            const double x = *(const double *)((const char *)b.buf + i * b.strides[0] + j * b.strides[1]) -
                             *(const double *)((const char *)a.buf + i * a.strides[0] + j * a.strides[1]);
            if (j == 3) {
                dp2 += x * x;
            } else {
                dR2 += x * x;
            }
        }
    }
    PyBuffer_Release(&a);
    PyBuffer_Release(&b);
    return Py_BuildValue("(dd)", dp2, dR2);
}

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))step, METH_FASTCALL,
     "step(J, e, lam2, q, lo, hi, max_step2, out) -> status: the damped step."},
    {"gaps", (PyCFunction)(void (*)(void))gaps, METH_FASTCALL,
     "gaps(H, T) -> (dp2, dR2): squared position and rotation-matrix gaps."},
    {"rigid", rigid, METH_O,
     "rigid(T) -> bool: T is a float64 4x4 rigid transform (to 1e-6)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_cstep",
    "The damped least-squares step of planner.ik's fast attempt, compiled.", -1,
    methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__cstep(void) { return PyModule_Create(&module); }
