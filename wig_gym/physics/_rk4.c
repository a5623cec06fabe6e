/*
 * The RK4 step of wig_gym.physics.dynamics in C: the one hot path worth compiling.
 *
 * Why: in CPython one step of the single env costs ~5.5 us in the fused pure-Python
 * step (four evaluations of Eqs. 1-4 with eight cubic table lookups each), which is
 * most of what keeps the env behind Gymnasium's Pendulum-v1; here it is ~0.3 us.
 *
 * The arithmetic is that of _make_rhs / _make_scalar_step in dynamics.py, operation
 * for operation and in the same order, in IEEE double without contraction into FMA
 * (setup.py passes -ffp-contract=off, and -fno-builtin-sin/cos so that they are
 * not merged into sincos) and with the same libm sin/cos that Python's
 * math module calls, so the results are bit-identical to the Python and NumPy paths
 * (tests/test_dynamics.py checks that). If this module cannot be built, dynamics.py
 * falls back to the pure-Python step, which gives the same bits, only slower.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define N_CONST 14
#define N_COEF 32 /* 8 functions x (c3, c2, c1, c0) per interval */

typedef struct {
    double mu, kq, cl0, t_max, t_slope, v_ref, cl_de, cm_de, cl_tail, cm_tail;
    double a_stall, w, d_stall, cmq;
    double w2, inv_w2;
    Py_ssize_t n;
    double *rows; /* n * N_COEF */
} Model;

static const char *CAPSULE = "wig_gym.physics._rk4.Model";

static void model_free(PyObject *cap) {
    Model *m = (Model *)PyCapsule_GetPointer(cap, CAPSULE);
    if (m) {
        PyMem_Free(m->rows);
        PyMem_Free(m);
    }
}

/* new(constants: bytes of 14 doubles, rows: bytes of n*32 doubles) -> capsule */
static PyObject *py_new(PyObject *self, PyObject *args) {
    Py_buffer c, r;
    if (!PyArg_ParseTuple(args, "y*y*", &c, &r)) return NULL;
    if (c.len != (Py_ssize_t)(N_CONST * sizeof(double)) || r.len <= 0 ||
        r.len % (Py_ssize_t)(N_COEF * sizeof(double)) != 0) {
        PyBuffer_Release(&c);
        PyBuffer_Release(&r);
        PyErr_SetString(PyExc_ValueError, "bad constants or table size");
        return NULL;
    }
    Model *m = (Model *)PyMem_Calloc(1, sizeof(Model));
    if (!m) {
        PyBuffer_Release(&c);
        PyBuffer_Release(&r);
        return PyErr_NoMemory();
    }
    const double *k = (const double *)c.buf;
    m->mu = k[0]; m->kq = k[1]; m->cl0 = k[2]; m->t_max = k[3]; m->t_slope = k[4];
    m->v_ref = k[5]; m->cl_de = k[6]; m->cm_de = k[7]; m->cl_tail = k[8]; m->cm_tail = k[9];
    m->a_stall = k[10]; m->w = k[11]; m->d_stall = k[12]; m->cmq = k[13];
    m->n = r.len / (Py_ssize_t)(N_COEF * sizeof(double));
    m->w2 = 2.0 * m->w;
    m->inv_w2 = 1.0 / m->w2;
    m->rows = (double *)PyMem_Malloc((size_t)r.len);
    if (!m->rows) {
        PyMem_Free(m);
        PyBuffer_Release(&c);
        PyBuffer_Release(&r);
        return PyErr_NoMemory();
    }
    memcpy(m->rows, r.buf, (size_t)r.len);
    PyBuffer_Release(&c);
    PyBuffer_Release(&r);
    PyObject *cap = PyCapsule_New(m, CAPSULE, model_free);
    if (!cap) {
        PyMem_Free(m->rows);
        PyMem_Free(m);
    }
    return cap;
}

/* Python's max(a, b) / min(a, b) for floats: the first argument unless the second wins. */
static inline double pmax(double a, double b) { return (b > a) ? b : a; }
static inline double pmin(double a, double b) { return (b < a) ? b : a; }

static inline double ramp_formula(const Model *m, double xs) {
    double u = (pmin(pmax(xs, -m->w), m->w) + m->w) * m->inv_w2;
    double uu = u * u;
    return m->w2 * (uu * u - 0.5 * uu * uu) + pmax(xs, m->w) - m->w;
}

/* d/dtau of (v, gam, th, q, z, x); rhs() of dynamics.py */
static inline void rhs(const Model *m, double v, double gam, double th, double q, double z,
                       double de, double ft, double fl, double fm, double agw, double ug,
                       double *d) {
    double h = m->mu * z;
    if (h < 0.0) h = 0.0;
    double u = 1.0 / (1.0 + h) * (double)m->n;
    /* u is in [0, n] for h >= 0; a NaN state stays NaN here instead of indexing out of
     * the table (the Python step raises on it instead). */
    Py_ssize_t i = (u >= 0.0) ? (Py_ssize_t)u : 0;
    if (i > m->n - 1) i = m->n - 1;
    double t = u - (double)i;
    const double *r = m->rows + i * N_COEF;
    double cla = ((r[0] * t + r[1]) * t + r[2]) * t + r[3];
    double a_t = ((r[4] * t + r[5]) * t + r[6]) * t + r[7];
    double e_t = ((r[8] * t + r[9]) * t + r[10]) * t + r[11];
    double cma = ((r[12] * t + r[13]) * t + r[14]) * t + r[15];
    double cmad = ((r[16] * t + r[17]) * t + r[18]) * t + r[19];
    double d_t = ((r[20] * t + r[21]) * t + r[22]) * t + r[23];
    double cda = ((r[24] * t + r[25]) * t + r[26]) * t + r[27];
    double kd = ((r[28] * t + r[29]) * t + r[30]) * t + r[31];
    double sg = sin(gam);
    double cg = cos(gam);
    double va = v + ug;
    double qbar = va * va;
    double alpha = th - gam + agw;
    double da = alpha - a_t;
    double de_rel = de - e_t;
    double xs = alpha - m->a_stall;
    double c_l, c_d;
    if (xs <= -m->w) {
        c_l = m->cl0 + cla * da + m->cl_de * de_rel + fl;
        c_d = d_t + (cda + kd * da) * da;
    } else {
        double sp = ramp_formula(m, xs);
        c_l = m->cl0 + cla * da + m->cl_de * de_rel + fl - 2.0 * cla * sp;
        c_d = d_t + (cda + kd * da) * da + m->d_stall * sp;
    }
    double thrust = ft;
    if (m->t_slope != 0.0) {
        double f = 1.0 - m->t_slope * (va - m->v_ref);
        thrust = ft * ((f < 0.0) ? 0.0 : f);
    }
    double dv = thrust - (c_d - c_l * agw) * qbar - sg;
    double dgam = ((c_l + c_d * agw) * qbar - cg) / v;
    double c_m = cma * da + m->cm_de * de_rel + fm +
                 (cmad * (q - dgam) + m->cmq * q) / (m->mu * va);
    d[0] = dv;
    d[1] = dgam;
    d[2] = q;
    d[3] = m->kq * c_m * qbar;
    d[4] = v * sg;
    d[5] = v * cg;
}

static void rk4(const Model *m, double *y, double thr, double de, double agw, double agt,
                double ug, double dt, long substeps) {
    double dtail = agt - agw;
    double ft = thr * m->t_max;
    double fl = m->cl_tail * dtail;
    double fm = m->cm_tail * dtail;
    double h2 = 0.5 * dt, h6 = dt / 6.0;
    double a[6], b[6], c[6], d[6];
    for (long s = 0; s < substeps; s++) {
        rhs(m, y[0], y[1], y[2], y[3], y[4], de, ft, fl, fm, agw, ug, a);
        rhs(m, y[0] + h2 * a[0], y[1] + h2 * a[1], y[2] + h2 * a[2], y[3] + h2 * a[3],
            y[4] + h2 * a[4], de, ft, fl, fm, agw, ug, b);
        rhs(m, y[0] + h2 * b[0], y[1] + h2 * b[1], y[2] + h2 * b[2], y[3] + h2 * b[3],
            y[4] + h2 * b[4], de, ft, fl, fm, agw, ug, c);
        rhs(m, y[0] + dt * c[0], y[1] + dt * c[1], y[2] + dt * c[2], y[3] + dt * c[3],
            y[4] + dt * c[4], de, ft, fl, fm, agw, ug, d);
        for (int k = 0; k < 6; k++) y[k] = y[k] + h6 * (a[k] + 2.0 * b[k] + 2.0 * c[k] + d[k]);
    }
}

static Model *get_model(PyObject *cap) {
    return (Model *)PyCapsule_GetPointer(cap, CAPSULE);
}

static int unpack_floats(PyObject *seq, double *out, Py_ssize_t n, const char *name) {
    if (!PyTuple_Check(seq) && !PyList_Check(seq)) {
        PyObject *t = PySequence_Tuple(seq);
        if (!t) return -1;
        int rc = unpack_floats(t, out, n, name);
        Py_DECREF(t);
        return rc;
    }
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        PyErr_Format(PyExc_ValueError, "%s must have %zd elements", name, n);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(seq);
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *o = items[k];
        out[k] = PyFloat_CheckExact(o) ? PyFloat_AS_DOUBLE(o) : PyFloat_AsDouble(o);
        if (out[k] == -1.0 && PyErr_Occurred()) return -1;
    }
    return 0;
}

/* step(model, state[6], control[2], dt, gust[3], substeps) -> tuple of 6 floats */
static PyObject *py_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 5 && nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "step(model, state, control, dt, gust[, substeps])");
        return NULL;
    }
    Model *m = get_model(args[0]);
    if (!m) return NULL;
    double y[6], u[2], g[3];
    if (unpack_floats(args[1], y, 6, "state") < 0) return NULL;
    if (unpack_floats(args[2], u, 2, "control") < 0) return NULL;
    double dt = PyFloat_AsDouble(args[3]);
    if (dt == -1.0 && PyErr_Occurred()) return NULL;
    if (unpack_floats(args[4], g, 3, "gust") < 0) return NULL;
    long substeps = nargs == 6 ? PyLong_AsLong(args[5]) : 1;
    if (substeps == -1 && PyErr_Occurred()) return NULL;
    rk4(m, y, u[0], u[1], g[0], g[1], g[2], dt, substeps);
    PyObject *out = PyTuple_New(6);
    if (!out) return NULL;
    for (int k = 0; k < 6; k++) {
        PyObject *f = PyFloat_FromDouble(y[k]);
        if (!f) {
            Py_DECREF(out);
            return NULL;
        }
        PyTuple_SET_ITEM(out, k, f);
    }
    return out;
}

/* step_rows(model, y, thr, de, agw, agt, ug, dt, substeps): y (6, N) C-contiguous
 * float64, updated in place; the other arrays (N,) float64 contiguous. */
static PyObject *py_step_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 9) {
        PyErr_SetString(PyExc_TypeError,
                        "step_rows(model, y, thr, de, agw, agt, ug, dt, substeps)");
        return NULL;
    }
    Model *m = get_model(args[0]);
    if (!m) return NULL;
    double dt = PyFloat_AsDouble(args[7]);
    if (dt == -1.0 && PyErr_Occurred()) return NULL;
    long substeps = PyLong_AsLong(args[8]);
    if (substeps == -1 && PyErr_Occurred()) return NULL;
    Py_buffer b[6];
    int got = 0;
    PyObject *res = NULL;
    for (; got < 6; got++) {
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (got == 0 ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(args[1 + got], &b[got], flags) < 0) goto done;
        if (b[got].itemsize != (Py_ssize_t)sizeof(double) || !b[got].format ||
            strcmp(b[got].format, "d") != 0) {
            got++;
            PyErr_SetString(PyExc_TypeError, "step_rows needs float64 arrays");
            goto done;
        }
    }
    Py_ssize_t n = b[1].len / (Py_ssize_t)sizeof(double);
    if (b[0].len != 6 * n * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "y must have shape (6, N)");
        goto done;
    }
    for (int k = 2; k < 6; k++) {
        if (b[k].len != b[1].len) {
            PyErr_SetString(PyExc_ValueError, "inputs must all have N elements");
            goto done;
        }
    }
    {
        double *y = (double *)b[0].buf;
        const double *thr = (const double *)b[1].buf, *de = (const double *)b[2].buf;
        const double *agw = (const double *)b[3].buf, *agt = (const double *)b[4].buf;
        const double *ug = (const double *)b[5].buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t j = 0; j < n; j++) {
            double s[6];
            for (int k = 0; k < 6; k++) s[k] = y[k * n + j];
            rk4(m, s, thr[j], de[j], agw[j], agt[j], ug[j], dt, substeps);
            for (int k = 0; k < 6; k++) y[k * n + j] = s[k];
        }
        Py_END_ALLOW_THREADS
    }
    res = Py_None;
    Py_INCREF(res);
done:
    for (int k = 0; k < got; k++) PyBuffer_Release(&b[k]);
    return res;
}

static PyMethodDef methods[] = {
    {"new", py_new, METH_VARARGS, "new(constants, rows) -> model capsule"},
    {"step", (PyCFunction)(void (*)(void))py_step, METH_FASTCALL,
     "step(model, state, control, dt, gust[, substeps]) -> new state (6 floats)"},
    {"step_rows", (PyCFunction)(void (*)(void))py_step_rows, METH_FASTCALL,
     "step_rows(model, y, thr, de, agw, agt, ug, dt, substeps): y (6, N) in place"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_rk4", "Compiled RK4 step of wig_gym.physics.dynamics.", -1,
    methods,
};

PyMODINIT_FUNC PyInit__rk4(void) { return PyModule_Create(&module); }
