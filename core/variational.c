/* core/variational.c - the variational machinery of docs/model.md s13:
 * tangent vectors carried by the exact tangent map of the Newmark step, the
 * flow map over many steps with its monodromy matrix, and the step's
 * resolution of the linearised system (which modes the step cannot
 * represent, and the projector that removes them).
 *
 * The tangent map itself is the integrator's (rotor_integrator_tangent,
 * rotor_integrator_lift in core/integrator.c); here it is only applied.
 * Thread safety: every function works on its own arrays and on one
 * integrator, which belongs to the calling thread. */
#include "core/internal.h"

#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- scaled coordinates ------------------------------------------------------ */

void variational_scale(int n, double speed, int k, double *S, int to)
{
    double f = to ? 1 / speed : speed;
    for (int j = 0; j < k; j++)
        for (int i = n; i < 2 * n; i++)
            S[(size_t)j * 2 * n + i] *= f;
}

double variational_residual(int n, const double *r, double speed, double X)
{
    double rx = 0, rv = 0;
    for (int i = 0; i < n; i++) {
        rx = fmax(rx, fabs(r[i]));
        rv = fmax(rv, fabs(r[n + i]));
    }
    return rx / X + rv / (speed * X);
}

/* ---- the linearised system ------------------------------------------------------ */

/* The state matrix of the run's linearisation in scaled coordinates times
 * dt, column-major 2n x 2n:  dt [[0, speed I], [-M^-1 K / speed, -M^-1 D]]
 * (docs/model.md s10's Campbell matrix with v scaled by the speed). */
static rotor_status scaled_state_matrix(const rotor_system *sys, const rotor_run *run, double dt,
                                        double *A, rotor_error *err)
{
    int n = sys->n, N = 2 * n;
    double W = run->speed;
    rotor_status st = ROTOR_OK;
    double *K = dense_alloc(n, n), *D = dense_alloc(n, n), *Mc = dense_alloc(n, n),
           *R = dense_alloc(n, 2 * n);
    if (!K || !D || !Mc || !R) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_resolution_of", "out of memory");
        goto done;
    }
    system_linearised(sys, &run->maneuver, W, NULL, K, D);
    /* ball bearings at their static tangent (system_linearised), as the
     * integrator's linear_bearings floor has them; rub is out of contact
     * at rest */
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            R[i * 2 * n + j] = K[i * n + j];
            R[i * 2 * n + n + j] = D[i * n + j];
        }
    memcpy(Mc, sys->M, sizeof(double) * (size_t)n * n);
    if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', n, 2 * n, Mc, n, R, 2 * n) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "rotor_resolution_of", "mass matrix singular");
        goto done;
    }
    memset(A, 0, sizeof(double) * (size_t)N * N);
    for (int i = 0; i < n; i++) {
        A[(size_t)(n + i) * N + i] = dt * W;   /* (i, n + i) */
        for (int j = 0; j < n; j++) {
            A[(size_t)j * N + n + i] = -dt * R[i * 2 * n + j] / W;
            A[(size_t)(n + j) * N + n + i] = -dt * R[i * 2 * n + n + j];
        }
    }
done:
    free(K);
    free(D);
    free(Mc);
    free(R);
    return st;
}

rotor_status rotor_linearised_eigenvalues(const rotor_system *sys, const rotor_run *run,
                                          double *re, double *im, rotor_error *err)
{
    int n = sys->n, N = 2 * n;
    double *A = dense_alloc(N, N);
    if (!A)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_linearised_eigenvalues", "out of memory");
    rotor_status st = scaled_state_matrix(sys, run, 1.0, A, err);
    if (st == ROTOR_OK && LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', N, A, N, re, im, NULL, 1, NULL,
                                        1) != 0)
        st = rotor_fail(err, ROTOR_ESINGULAR, "rotor_linearised_eigenvalues",
                        "eigenproblem failed");
    free(A);
    if (st != ROTOR_OK)
        return st;
    /* ascending real part (insertion sort: 2n is small) */
    for (int i = 1; i < N; i++) {
        double r = re[i], m = im[i];
        int j = i - 1;
        while (j >= 0 && (re[j] > r || (re[j] == r && im[j] > m))) {
            re[j + 1] = re[j];
            im[j + 1] = im[j];
            j--;
        }
        re[j + 1] = r;
        im[j + 1] = m;
    }
    return ROTOR_OK;
}

/* ---- resolution ----------------------------------------------------------------- */

/* dgees' selection: the eigenvalues of the dt-scaled matrix the step does
 * not resolve.  Pure (no context), as LAPACK's callback must be. */
static lapack_logical unresolved(const double *wr, const double *wi)
{
    return hypot(*wr, *wi) > ROTOR_RESOLVED_LAMBDA_DT;
}

void rotor_resolution_free(rotor_resolution *r)
{
    if (!r)
        return;
    free(r->P);
    free(r->B);
    free(r->Dt);
    free(r->lambda_re);
    free(r->lambda_im);
    memset(r, 0, sizeof *r);
}

/* Ordered real Schur form Z = Q T Q^T with the unresolved eigenvalues in
 * the leading u x u block T11.  The spectral projector onto their invariant
 * subspace is P = Q [[I, -Y], [0, 0]] Q^T with T11 Y - Y T22 = -T12
 * (dtrsyl); the resolved subspace has the basis B = Q [Y; I] and the dual
 * Dt = Q2 (the trailing columns of Q): Dt^T B = I, Dt^T Q1 = 0. */
rotor_status rotor_resolution_of(const rotor_system *sys, const rotor_run *run,
                                 rotor_resolution *out, rotor_error *err)
{
    memset(out, 0, sizeof *out);
    int n = sys->n, N = 2 * n;
    double dt = 2 * M_PI / (run->speed * run->solver.steps_per_rev);
    out->n2 = N;
    out->speed = run->speed;
    out->dt = dt;
    rotor_status st = ROTOR_OK;
    double *Z = dense_alloc(N, N), *Q = dense_alloc(N, N), *wr = dense_alloc(N, 1),
           *wi = dense_alloc(N, 1), *Y = NULL;
    if (!Z || !Q || !wr || !wi) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_resolution_of", "out of memory");
        goto done;
    }
    if ((st = scaled_state_matrix(sys, run, dt, Z, err)) != ROTOR_OK)
        goto done;
    lapack_int sdim = 0;
    lapack_int info = LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'S', unresolved, N, Z, N, &sdim, wr, wi,
                                    Q, N);
    /* info = N + 2: rounding moved a selected eigenvalue across the line
     * after reordering; the split is still a valid invariant subspace */
    if (info != 0 && info != N + 2) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "rotor_resolution_of",
                        "Schur decomposition failed (info %d)", (int)info);
        goto done;
    }
    int u = (int)sdim, r = N - u;
    out->n_unresolved = u;
    if (u == 0)
        goto done;
    out->lambda_re = dense_alloc(u, 1);
    out->lambda_im = dense_alloc(u, 1);
    out->P = dense_alloc(N, N);
    out->B = dense_alloc(N, r > 0 ? r : 1);
    out->Dt = dense_alloc(N, r > 0 ? r : 1);
    Y = dense_alloc(u, r > 0 ? r : 1);
    if (!out->lambda_re || !out->lambda_im || !out->P || !out->B || !out->Dt || !Y) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_resolution_of", "out of memory");
        goto done;
    }
    for (int i = 0; i < u; i++) {
        out->lambda_re[i] = wr[i] / dt;
        out->lambda_im[i] = wi[i] / dt;
    }
    if (r > 0) {
        /* C = -T12 (u x r, column-major, leading dimension u) */
        for (int j = 0; j < r; j++)
            for (int i = 0; i < u; i++)
                Y[(size_t)j * u + i] = -Z[(size_t)(u + j) * N + i];
        double scale = 1;
        info = LAPACKE_dtrsyl(LAPACK_COL_MAJOR, 'N', 'N', -1, u, r, Z, N, Z + (size_t)u * N + u, N,
                              Y, u, &scale);
        if (info < 0 || !(scale > 0)) {
            st = rotor_fail(err, ROTOR_ESINGULAR, "rotor_resolution_of",
                            "the unresolved and resolved spectra overlap");
            goto done;
        }
        for (size_t q = 0; q < (size_t)u * r; q++)
            Y[q] /= scale;
    }
    /* P = Q1 (Q1^T - Y Q2^T) */
    double *G = dense_alloc(u, N);   /* u x N: Q1^T - Y Q2^T */
    if (!G) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_resolution_of", "out of memory");
        goto done;
    }
    for (int c = 0; c < N; c++)
        for (int i = 0; i < u; i++)
            G[(size_t)c * u + i] = Q[(size_t)i * N + c];   /* Q1^T(i, c) = Q(c, i) */
    if (r > 0)
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasTrans, u, N, r, -1.0, Y, u,
                    Q + (size_t)u * N, N, 1.0, G, u);
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, N, N, u, 1.0, Q, N, G, u, 0.0, out->P,
                N);
    free(G);
    if (r > 0) {
        /* B = Q1 Y + Q2, Dt = Q2 */
        memcpy(out->B, Q + (size_t)u * N, sizeof(double) * (size_t)N * r);
        memcpy(out->Dt, Q + (size_t)u * N, sizeof(double) * (size_t)N * r);
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, N, r, u, 1.0, Q, N, Y, u, 1.0,
                    out->B, N);
    }
done:
    free(Z);
    free(Q);
    free(wr);
    free(wi);
    free(Y);
    if (st != ROTOR_OK)
        rotor_resolution_free(out);
    return st;
}

rotor_status rotor_resolution_deflate(const rotor_resolution *r, int k, double *W,
                                      rotor_error *err)
{
    if (!r || !r->P || r->n_unresolved == 0 || k < 1)
        return ROTOR_OK;
    int N = r->n2;
    double *PW = malloc(sizeof(double) * (size_t)N * k);
    if (!PW)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_resolution_deflate", "out of memory");
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, N, k, N, 1.0, r->P, N, W, N, 0.0, PW,
                N);
    for (size_t q = 0; q < (size_t)N * k; q++)
        W[q] -= PW[q];
    free(PW);
    return ROTOR_OK;
}

/* ---- tangent vectors ------------------------------------------------------------ */

void rotor_tangents_release(rotor_tangents *t)
{
    if (!t)
        return;
    free(t->V);
    t->V = NULL;
}

rotor_status rotor_tangents_set(rotor_tangents *t, const double *S, rotor_error *err)
{
    int n = t->n, N = 3 * n;
    memset(t->V, 0, sizeof(double) * (size_t)N * t->k);
    for (int j = 0; j < t->k; j++) {
        double *col = t->V + (size_t)j * N;
        if (S)
            memcpy(col, S + (size_t)j * 2 * n, sizeof(double) * 2 * (size_t)n);
        else
            col[j < 2 * n ? j : 0] = 1;
    }
    return rotor_integrator_lift(t->it, t->k, t->V, err);
}

rotor_status rotor_tangents_init(rotor_tangents *t, rotor_integrator *it, int k, const double *S,
                                 rotor_error *err)
{
    int n = rotor_system_dof(integrator_system(it));
    t->it = it;
    t->n = n;
    t->k = k;
    t->V = dense_alloc(3 * n, k > 0 ? k : 1);
    if (!t->V)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_tangents_init", "out of memory");
    rotor_status st = rotor_tangents_set(t, S, err);
    if (st != ROTOR_OK)
        rotor_tangents_release(t);
    return st;
}

rotor_status rotor_tangents_step(rotor_tangents *t, rotor_error *err)
{
    return rotor_integrator_tangent(t->it, t->k, t->V, err);
}

void rotor_tangents_get(const rotor_tangents *t, double *S)
{
    int n = t->n;
    for (int j = 0; j < t->k; j++)
        memcpy(S + (size_t)j * 2 * n, t->V + (size_t)j * 3 * n, sizeof(double) * 2 * (size_t)n);
}

/* ---- the flow map --------------------------------------------------------------- */

void rotor_flow_free(rotor_flow *f)
{
    if (!f)
        return;
    free(f->s_end);
    free(f->Phi);
    free(f->Phi_sections);
    free(f->section);
    memset(f, 0, sizeof *f);
}

rotor_status rotor_flow_run(rotor_integrator *it, const double *s0, double angle, long steps,
                            int monodromy, long section_steps, int dof,
                            const volatile int *cancel, rotor_flow *out, rotor_error *err)
{
    memset(out, 0, sizeof *out);
    const double *x = rotor_integrator_x(it), *v = rotor_integrator_v(it);
    const rotor_system *sys = integrator_system(it);
    int n = sys->n, N = 2 * n;
    rotor_tangents tg = {0};
    rotor_status st = rotor_integrator_reset(it, s0, s0 + n, angle, err);
    if (st != ROTOR_OK)
        return st;
    out->n = n;
    out->dof = dof;
    out->dof_min = INFINITY;
    out->dof_max = -INFINITY;
    out->s_end = dense_alloc(N, 1);
    if (!out->s_end)
        goto oom;
    if (monodromy) {
        out->Phi = dense_alloc(N, N);
        if (!out->Phi)
            goto oom;
        if ((st = rotor_tangents_init(&tg, it, N, NULL, err)) != ROTOR_OK)
            goto fail;
    }
    if (section_steps > 0) {
        out->n_section = (int)(steps / section_steps);
        out->section = dense_alloc(out->n_section > 0 ? out->n_section : 1, n);
        if (!out->section)
            goto oom;
        if (out->n_section > 0)
            memcpy(out->section, x, sizeof(double) * (size_t)n);
    }
    long it0 = rotor_integrator_newton_iterations(it);
    for (long k = 0; k <= steps; k++) {
        /* the state k: ranges */
        for (int i = 0; i < n; i++)
            if (rotor_layout_translational(&sys->layout, i))
                out->x_max = fmax(out->x_max, fabs(x[i]));
        if (dof >= 0) {
            out->dof_min = fmin(out->dof_min, x[dof]);
            out->dof_max = fmax(out->dof_max, x[dof]);
        }
        if (section_steps > 0 && k > 0 && k % section_steps == 0) {
            long q = k / section_steps;
            if (q < out->n_section)
                memcpy(out->section + (size_t)q * n, x, sizeof(double) * (size_t)n);
            if (q == 1 && monodromy) {
                long all = steps / section_steps;
                int keep = (double)all * N * N <= (double)ROTOR_MAX_SECTION_DOUBLES ? (int)all : 1;
                out->Phi_sections = dense_alloc(keep, N * N);
                if (!out->Phi_sections)
                    goto oom;
                out->n_phi_sections = keep;
            }
            if (monodromy && q <= out->n_phi_sections)
                rotor_tangents_get(&tg, out->Phi_sections + (size_t)(q - 1) * N * N);
        }
        if (k == steps)
            break;
        if ((k & 255) == 0 && k > 0 && cancel && __atomic_load_n(cancel, __ATOMIC_RELAXED)) {
            st = rotor_fail(err, ROTOR_ECANCELLED, "rotor_flow_run", "cancelled");
            goto fail;
        }
        if ((st = rotor_integrator_step(it, err)) != ROTOR_OK)
            goto fail;
        if (monodromy && (st = rotor_tangents_step(&tg, err)) != ROTOR_OK)
            goto fail;
    }
    memcpy(out->s_end, x, sizeof(double) * (size_t)n);
    memcpy(out->s_end + n, v, sizeof(double) * (size_t)n);
    if (monodromy)
        rotor_tangents_get(&tg, out->Phi);
    out->steps = steps;
    out->newton_iterations = rotor_integrator_newton_iterations(it) - it0;
    rotor_tangents_release(&tg);
    return ROTOR_OK;
oom:
    st = rotor_fail(err, ROTOR_ENOMEM, "rotor_flow_run", "out of memory");
fail:
    rotor_tangents_release(&tg);
    rotor_flow_free(out);
    return st;
}
