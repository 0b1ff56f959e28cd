/*
 * One Gauss-Seidel macro step of the master's FMUs in C (orchestrator/master.py, "compiled
 * step"): per component in step order, its per-step inputs gathered from the output buffers
 * (with the connections' linear conversions), fmi2SetReal, fmi2DoStep, fmi2GetReal, and the
 * NaN/inf check of the outputs read.  The same operations, in the same order, on the same
 * buffers as Master.do_step's Python loop (which stays for the Jacobi master), so
 * the results are the same bits; what goes is the Python around the nine FMI calls of a step
 * (ctypes argument handling, list copies, the loop itself).
 *
 * Plain C99, no Python API: loaded by ctypes.PyDLL, so the caller keeps the GIL and an FMU's
 * Python (pythonfmu, the status shim's fast path) finds it held.  Built by tools/build_ccore.py
 * (make ccore) into orchestrator/_gs_step.so; without it the master runs its Python loop.
 */
#include <math.h>
#include <stddef.h>

typedef unsigned int vr_t;                       /* fmi2ValueReference */
typedef int (*set_real_t)(void *, const vr_t *, size_t, const double *);
typedef int (*do_step_t)(void *, double, double, int);
typedef int (*get_real_t)(void *, const vr_t *, size_t, double *);

/* One component; layout mirrored by orchestrator.master._GsSlave (ctypes.Structure). */
typedef struct {
    void *component;
    set_real_t set_real;
    do_step_t do_step;
    get_real_t get_real;
    size_t n_in, n_out;          /* the per-step inputs and outputs (leading entries) */
    const vr_t *in_vr, *out_vr;
    double *in_buf, *out_buf;
    const int *src_slave;        /* input k <- slaves[src_slave[k]].out_buf[src_index[k]] */
    const int *src_index;
    size_t n_conv;               /* in_buf[conv_index[j]] = conv_factor[j] * it + conv_offset[j] */
    const int *conv_index;
    const double *conv_factor, *conv_offset;
} GsSlave;

enum { GS_SET = 1, GS_DO = 2, GS_GET = 3, GS_NONFINITE = 4 };

/* Returns 0, or the failure: fail[0] the component's position, fail[1] what (GS_*), fail[2] the
   FMI status, fail[3] the index of the non-finite output.  Components before it have stepped. */
int gs_step(const GsSlave *slaves, size_t n, double t, double h, int check_finite, int *fail)
{
    for (size_t s = 0; s < n; s++) {
        const GsSlave *c = &slaves[s];
        int status;
        if (c->n_in) {
            for (size_t k = 0; k < c->n_in; k++)
                c->in_buf[k] = slaves[c->src_slave[k]].out_buf[c->src_index[k]];
            for (size_t j = 0; j < c->n_conv; j++) {
                double *v = &c->in_buf[c->conv_index[j]];
                *v = c->conv_factor[j] * *v + c->conv_offset[j];
            }
            status = c->set_real(c->component, c->in_vr, c->n_in, c->in_buf);
            if (status > 1) { fail[0] = (int)s; fail[1] = GS_SET; fail[2] = status; return 1; }
        }
        status = c->do_step(c->component, t, h, 1);
        if (status > 1) { fail[0] = (int)s; fail[1] = GS_DO; fail[2] = status; return 1; }
        if (c->n_out) {
            status = c->get_real(c->component, c->out_vr, c->n_out, c->out_buf);
            if (status > 1) { fail[0] = (int)s; fail[1] = GS_GET; fail[2] = status; return 1; }
            if (check_finite) {
                for (size_t i = 0; i < c->n_out; i++) {
                    if (!isfinite(c->out_buf[i])) {
                        fail[0] = (int)s; fail[1] = GS_NONFINITE; fail[2] = 0; fail[3] = (int)i;
                        return 1;
                    }
                }
            }
        }
    }
    return 0;
}

/* sizeof(GsSlave): the master checks it against its ctypes mirror before using the library. */
size_t gs_slave_size(void) { return sizeof(GsSlave); }
