/* core/unbalance.c - the linear unbalance response over speed, one sweep
 * point of ROTOR_ANALYSIS_UNBALANCE: for each excitation line (a spin ratio
 * of the unbalanced shafts) the steady-state phasors of the output nodes,
 * from rotor_unbalance_response (the system linearised as for the Campbell
 * diagram; docs/model.md s10).  Pure functions; thread-safe. */
#include "core/internal.h"

#include <complex.h>
#include <lapacke.h>
#include <stdlib.h>

int rotor_unbalance_ratios(const rotor_model *m, double ratios[ROTOR_MAX_SHAFTS])
{
    int n = 0;
    for (int s = 0; s < m->n_shafts; s++) {
        int unbalanced = 0;
        for (int d = 0; d < m->n_disks && !unbalanced; d++)
            unbalanced = m->disks[d].shaft == s && m->disks[d].m * m->disks[d].e > 0;
        if (!unbalanced)
            continue;
        double r = m->shafts[s].speed_ratio;
        int seen = 0;
        for (int k = 0; k < n && !seen; k++)
            seen = ratios[k] == r;
        if (!seen)
            ratios[n++] = r;
    }
    return n;
}

/* The phasors X of (K - w^2 M + i w D) X = F for the linearised K and D at
 * hand (system_linearised), w = ratio W, F the unbalance of eq. (28) on the
 * shafts spinning at ratio: f_x = Re(m e w^2 e^{i phi} e^{iwt}), f_y =
 * Re(-i m e w^2 ...) (a negative ratio, counter-rotating: the same formula).
 * A (n x n), F (n) and ipiv (n) are work arrays. */
static rotor_status unbalance_solve(const rotor_system *sys, const double *K, const double *D,
                                    double W, double ratio, lapack_complex_double *A,
                                    lapack_complex_double *F, lapack_int *ipiv, double *X_re,
                                    double *X_im, rotor_error *err)
{
    int n = sys->n;
    double w = ratio * W;
    for (int i = 0; i < n * n; i++)
        A[i] = (K[i] - w * w * sys->M[i]) + I * (w * D[i]);
    for (int i = 0; i < n; i++)
        F[i] = 0;
    for (int d = 0; d < sys->model.n_disks; d++) {
        const rotor_disk *k = &sys->model.disks[d];
        if (system_disk_ratio(sys, d) != ratio)
            continue;
        int a = rotor_layout_node(&sys->layout, k->shaft, k->node);
        double complex u = k->m * k->e * w * w * cexp(I * k->phase);
        F[a] += u;
        F[a + 1] += -I * u;
    }
    if (LAPACKE_zgesv(LAPACK_ROW_MAJOR, n, 1, A, n, ipiv, F, 1) != 0)
        return rotor_fail(err, ROTOR_ESINGULAR, "rotor_unbalance_response",
                          "dynamic stiffness singular at %g rad/s", W);
    for (int i = 0; i < n; i++) {
        X_re[i] = creal(F[i]);
        X_im[i] = cimag(F[i]);
    }
    return ROTOR_OK;
}

/* The work of one speed: K and D linearised there, and the solve's arrays. */
typedef struct unbalance_work {
    double *K, *D;
    lapack_complex_double *A, *F;
    lapack_int *ipiv;
} unbalance_work;

static void work_free(unbalance_work *w)
{
    free(w->K);
    free(w->D);
    free(w->A);
    free(w->F);
    free(w->ipiv);
}

static rotor_status work_make(const rotor_system *sys, const rotor_maneuver *mv, double W,
                              unbalance_work *w, rotor_error *err)
{
    int n = sys->n;
    w->K = dense_alloc(n, n);
    w->D = dense_alloc(n, n);
    w->A = malloc((size_t)n * n * sizeof *w->A);
    w->F = malloc((size_t)n * sizeof *w->F);
    w->ipiv = malloc((size_t)n * sizeof *w->ipiv);
    if (!w->K || !w->D || !w->A || !w->F || !w->ipiv) {
        work_free(w);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_unbalance_response", "out of memory");
    }
    system_linearised(sys, mv, W, w->K, w->D);
    return ROTOR_OK;
}

rotor_status rotor_unbalance_response(const rotor_system *sys, const rotor_maneuver *mv,
                                      double W, double ratio, double *X_re, double *X_im,
                                      rotor_error *err)
{
    unbalance_work w = {0};
    rotor_status st = work_make(sys, mv, W, &w, err);
    if (st == ROTOR_OK)
        st = unbalance_solve(sys, w.K, w.D, W, ratio, w.A, w.F, w.ipiv, X_re, X_im, err);
    work_free(&w);
    return st;
}

rotor_status unbalance_point(const rotor_system *sys, const rotor_run *run,
                             rotor_point_result *r, rotor_error *err)
{
    int n = sys->n, nl = rotor_unbalance_ratios(&sys->model, r->line_ratio), nn = run->n_out;
    r->n_lines = nl;
    r->n_nodes = nn;
    r->phasors = malloc(sizeof(double) * 4 * (size_t)(nl > 0 ? nl : 1) * (size_t)nn);
    double *Xr = malloc(sizeof(double) * (size_t)n), *Xi = malloc(sizeof(double) * (size_t)n);
    unbalance_work w = {0};
    rotor_status st = ROTOR_OK;
    if (!r->phasors || !Xr || !Xi) {
        st = rotor_fail(err, ROTOR_ENOMEM, "unbalance_point", "out of memory");
        goto done;
    }
    /* K and D once for the speed; one solve per excitation line */
    if (nl > 0 && (st = work_make(sys, &run->maneuver, run->speed, &w, err)) != ROTOR_OK)
        goto done;
    for (int l = 0; l < nl && st == ROTOR_OK; l++) {
        st = unbalance_solve(sys, w.K, w.D, run->speed, r->line_ratio[l], w.A, w.F, w.ipiv, Xr,
                             Xi, err);
        for (int k = 0; k < nn && st == ROTOR_OK; k++) {
            int o = run->out_dof[k];
            double *ph = r->phasors + 4 * ((size_t)l * nn + k);
            ph[0] = Xr[o];
            ph[1] = Xi[o];
            ph[2] = Xr[o + 1];
            ph[3] = Xi[o + 1];
        }
    }
done:
    work_free(&w);
    free(Xr);
    free(Xi);
    return st;
}
