/* core/lyapunov.c - the k largest Lyapunov exponents of a response
 * (docs/model.md s13) and the regime label they give.
 *
 * Benettin's method: k tangent vectors ride along the response run
 * (rotor_tangents, the exact tangent map of every step); once per
 * revolution they are freed of the modes the step does not resolve
 * (rotor_resolution_deflate), re-orthonormalised by modified Gram-Schmidt
 * in the energy norm dx^T K dx + dv^T M dv (K the run's linearised
 * stiffness with the bearings' static tangents), and the logarithms of the
 * norms (the diagonal of R) are summed.  In that norm an undamped mode
 * keeps its length over an oscillation, so the finite-time exponent of a
 * rotating pair hardly oscillates; in (x, v / speed) a mode of frequency
 * w << speed is an ellipse of aspect w / speed and its block means scatter
 * by ln(speed / w) per block.  When K is not positive definite the scaled
 * coordinates (x, v / speed) stand in.  Exponent i = sum log R_ii / record time.
 * The vectors start one block before the record (warm-up, discarded), so
 * that they have turned into the most expanding directions when counting
 * starts.  Error: the record split into 8 blocks; 3 standard errors of the
 * 8 block means.  Thread-safe: all state is the run's own. */
#include "core/internal.h"

#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* 0 turns the deflation off: a test hook (tests/unit/test_stability.c
 * shows the spurious exponent it removes); not to be changed while runs
 * are going on. */
int rotor_lyapunov_deflate = 1;

typedef struct lyap_run {
    rotor_tangents tg;
    rotor_resolution res;
    int n, k;
    long spr, start, rec0, total, revs;
    double speed;
    double *S;          /* 2n x k scratch */
    double *LK, *LM;    /* Cholesky factors of K and M (n x n, lower, column-major), or
                           NULL: the scaled norm */
    double *R;          /* k: the norms of the last orthonormalisation */
    double *logsum;     /* k */
    double *blocklog;   /* BLOCKS x k */
    long blockrevs[ROTOR_LYAPUNOV_BLOCKS];
} lyap_run;

void rotor_lyapunov_free(rotor_lyapunov *l)
{
    if (!l)
        return;
    free(l->exponents);
    free(l->errors);
    free(l->block);
    memset(l, 0, sizeof *l);
}

/* Deterministic start vectors: a fixed linear congruential sequence, so
 * that a request gives the same exponents every time. */
static double lcg(uint64_t *s)
{
    *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*s >> 11) / 9007199254740992.0 - 0.5;
}

/* Modified Gram-Schmidt, twice ("twice is enough"), on the k columns of
 * the 2n x k S; the norms of the first pass's orthogonalised columns to
 * R (k).  Returns -1 when a column vanished. */
static int orthonormalise(double *S, int N, int k, double *R)
{
    for (int j = 0; j < k; j++) {
        double *c = S + (size_t)j * N;
        for (int pass = 0; pass < 2; pass++)
            for (int i = 0; i < j; i++) {
                const double *q = S + (size_t)i * N;
                double d = 0;
                for (int l = 0; l < N; l++)
                    d += q[l] * c[l];
                for (int l = 0; l < N; l++)
                    c[l] -= d * q[l];
            }
        double nrm = 0;
        for (int l = 0; l < N; l++)
            nrm += c[l] * c[l];
        nrm = sqrt(nrm);
        if (!(nrm > 0) || !isfinite(nrm))
            return -1;
        R[j] = nrm;
        for (int l = 0; l < N; l++)
            c[l] /= nrm;
    }
    return 0;
}

/* (dx, dv) <-> (LK^T dx, LM^T dv) for the k columns of S (2n x k). */
static void energy_coordinates(const lyap_run *L, double *S, int to)
{
    int n = L->n;
    if (to) {
        cblas_dtrmm(CblasColMajor, CblasLeft, CblasLower, CblasTrans, CblasNonUnit, n, L->k, 1.0,
                    L->LK, n, S, 2 * n);
        cblas_dtrmm(CblasColMajor, CblasLeft, CblasLower, CblasTrans, CblasNonUnit, n, L->k, 1.0,
                    L->LM, n, S + n, 2 * n);
    } else {
        cblas_dtrsm(CblasColMajor, CblasLeft, CblasLower, CblasTrans, CblasNonUnit, n, L->k, 1.0,
                    L->LK, n, S, 2 * n);
        cblas_dtrsm(CblasColMajor, CblasLeft, CblasLower, CblasTrans, CblasNonUnit, n, L->k, 1.0,
                    L->LM, n, S + n, 2 * n);
    }
}

/* Frees the vectors of the unresolved modes, orthonormalises them, and
 * sets them back (their da from the linearised equation of motion). */
static rotor_status renormalise(lyap_run *L, double *R, rotor_error *err)
{
    int n = L->n, N = 2 * n;
    rotor_tangents_get(&L->tg, L->S);
    variational_scale(n, L->speed, L->k, L->S, 1);
    rotor_status st =
        rotor_lyapunov_deflate ? rotor_resolution_deflate(&L->res, L->k, L->S, err) : ROTOR_OK;
    if (st != ROTOR_OK)
        return st;
    if (L->LK) {
        variational_scale(n, L->speed, L->k, L->S, 0);
        energy_coordinates(L, L->S, 1);
    }
    if (orthonormalise(L->S, N, L->k, R) != 0)
        return rotor_fail(err, ROTOR_ESINGULAR, "rotor_response_lyapunov",
                          "a tangent vector vanished (k too large for the resolved modes)");
    if (L->LK)
        energy_coordinates(L, L->S, 0);
    else
        variational_scale(n, L->speed, L->k, L->S, 0);
    return rotor_tangents_set(&L->tg, L->S, err);
}

/* The Cholesky factors of the energy norm, or none (scaled norm). */
static rotor_status energy_norm(lyap_run *L, const rotor_system *sys, const rotor_run *run,
                                rotor_error *err)
{
    int n = sys->n;
    L->LK = dense_alloc(n, n);
    L->LM = dense_alloc(n, n);
    double *K = dense_alloc(n, n);
    if (!L->LK || !L->LM || !K) {
        free(K);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_response_lyapunov", "out of memory");
    }
    system_linearised(sys, &run->maneuver, run->speed, NULL, K, NULL);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            L->LK[(size_t)j * n + i] = 0.5 * (K[(size_t)i * n + j] + K[(size_t)j * n + i]);
            L->LM[(size_t)j * n + i] = sys->M[(size_t)i * n + j];
        }
    free(K);
    if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, L->LK, n) != 0 ||
        LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, L->LM, n) != 0) {
        free(L->LK);
        free(L->LM);
        L->LK = L->LM = NULL;
    }
    return ROTOR_OK;
}

static rotor_status on_state(void *ctx, rotor_integrator *it, long k, rotor_error *err)
{
    lyap_run *L = ctx;
    if (k < L->start)
        return ROTOR_OK;
    int n = L->n, N = 2 * n;
    double *R = L->R;
    if (k == L->start) {
        uint64_t seed = 0x9e3779b97f4a7c15ULL;
        for (int j = 0; j < L->k; j++)
            for (int i = 0; i < N; i++)
                L->S[(size_t)j * N + i] = lcg(&seed);
        variational_scale(n, L->speed, L->k, L->S, 0);
        rotor_status st = rotor_tangents_init(&L->tg, it, L->k, L->S, err);
        if (st != ROTOR_OK)
            return st;
        return renormalise(L, R, err);
    }
    rotor_status st = rotor_tangents_step(&L->tg, err);
    if (st != ROTOR_OK || (k - L->start) % L->spr != 0)
        return st;
    if ((st = renormalise(L, R, err)) != ROTOR_OK)
        return st;
    if (k <= L->rec0)
        return ROTOR_OK;
    long j = (k - L->rec0) / L->spr - 1;   /* revolution of the record */
    int b = (int)(j * ROTOR_LYAPUNOV_BLOCKS / L->revs);
    for (int i = 0; i < L->k; i++) {
        double g = log(R[i]);
        L->logsum[i] += g;
        L->blocklog[(size_t)b * L->k + i] += g;
    }
    L->blockrevs[b]++;
    return ROTOR_OK;
}

rotor_status rotor_response_lyapunov(const rotor_system *sys, const rotor_run *run,
                                     const rotor_state *init, int k, rotor_response *out,
                                     rotor_lyapunov *lyap, const volatile int *cancel,
                                     rotor_progress_fn progress, void *progress_ctx,
                                     rotor_error *err)
{
    memset(lyap, 0, sizeof *lyap);
    memset(out, 0, sizeof *out);
    int n = sys->n, N = 2 * n;
    const rotor_solver *sv = &run->solver;
    if (k < 1 || k > N)
        return rotor_fail(err, ROTOR_EINVAL, "rotor_response_lyapunov",
                          "k = %d: must be 1..%d (2 x DOF)", k, N);
    if (sv->record_revs < ROTOR_LYAPUNOV_BLOCKS)
        return rotor_fail(err, ROTOR_EINVAL, "rotor_response_lyapunov",
                          "record_revs must be >= %d (the error needs %d blocks)",
                          ROTOR_LYAPUNOV_BLOCKS, ROTOR_LYAPUNOV_BLOCKS);
    lyap_run L = {0};
    L.n = n;
    L.k = k;
    L.spr = sv->steps_per_rev;
    L.speed = run->speed;
    L.revs = sv->record_revs;
    long warm = sv->record_revs / ROTOR_LYAPUNOV_BLOCKS;
    if (warm < 8)
        warm = 8;
    if (warm > sv->transient_revs)
        warm = sv->transient_revs;
    L.rec0 = (long)sv->transient_revs * L.spr;
    L.start = L.rec0 - warm * L.spr;
    L.total = L.rec0 + (long)sv->record_revs * L.spr;
    L.S = dense_alloc(N, k);
    L.R = dense_alloc(k, 1);
    L.logsum = dense_alloc(k, 1);
    L.blocklog = dense_alloc(ROTOR_LYAPUNOV_BLOCKS, k);
    lyap->exponents = dense_alloc(k, 1);
    lyap->errors = dense_alloc(k, 1);
    lyap->block = dense_alloc(ROTOR_LYAPUNOV_BLOCKS, k);
    rotor_status st;
    if (!L.S || !L.R || !L.logsum || !L.blocklog || !lyap->exponents || !lyap->errors || !lyap->block) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_response_lyapunov", "out of memory");
        goto done;
    }
    if ((st = rotor_resolution_of(sys, run, &L.res, err)) != ROTOR_OK)
        goto done;
    if ((st = energy_norm(&L, sys, run, err)) != ROTOR_OK)
        goto done;
    response_observer obs = {on_state, &L};
    st = response_run_observed(sys, run, init, out, cancel, progress, progress_ctx, &obs, err);
    if (st != ROTOR_OK)
        goto done;
    /* the record's last revolution ends at state total, one past the last
     * recorded sample: the run stops there, so it is counted */
    double trev = 2 * M_PI / run->speed;
    lyap->k = k;
    lyap->warmup_revs = warm;
    lyap->revs = L.revs;
    lyap->n_numerical = L.res.n_unresolved;
    long counted = 0;
    for (int b = 0; b < ROTOR_LYAPUNOV_BLOCKS; b++)
        counted += L.blockrevs[b];
    for (int i = 0; i < k; i++) {
        lyap->exponents[i] = L.logsum[i] / ((double)counted * trev);
        double mean = 0, var = 0;
        for (int b = 0; b < ROTOR_LYAPUNOV_BLOCKS; b++) {
            double m = L.blockrevs[b] > 0
                           ? L.blocklog[(size_t)b * k + i] / ((double)L.blockrevs[b] * trev)
                           : 0;
            lyap->block[(size_t)b * k + i] = m;
            mean += m / ROTOR_LYAPUNOV_BLOCKS;
        }
        for (int b = 0; b < ROTOR_LYAPUNOV_BLOCKS; b++) {
            double d = lyap->block[(size_t)b * k + i] - mean;
            var += d * d / (ROTOR_LYAPUNOV_BLOCKS - 1);
        }
        lyap->errors[i] = 3 * sqrt(var / ROTOR_LYAPUNOV_BLOCKS);
    }
done:
    rotor_tangents_release(&L.tg);
    rotor_resolution_free(&L.res);
    free(L.S);
    free(L.LK);
    free(L.LM);
    free(L.R);
    free(L.logsum);
    free(L.blocklog);
    if (st != ROTOR_OK) {
        rotor_lyapunov_free(lyap);
        rotor_response_free(out);
    }
    return st;
}

rotor_regime rotor_regime_lyapunov(double lambda1, double error, rotor_regime heuristic,
                                   int heuristic_period, int forcing_periodic,
                                   long forcing_sections, int *period)
{
    *period = 0;
    if (lambda1 - error > 0)
        return ROTOR_REGIME_CHAOTIC;
    if (lambda1 + error >= 0)
        return ROTOR_REGIME_QUASI_PERIODIC;
    /* entrained by the forcing */
    if (!forcing_periodic)
        return ROTOR_REGIME_QUASI_PERIODIC_FORCED;
    if (heuristic == ROTOR_REGIME_PERIOD_1 || heuristic == ROTOR_REGIME_PERIOD_N) {
        *period = heuristic_period;
        return heuristic;
    }
    /* the section did not close within the heuristic's 32 sections: the
     * orbit has the forcing's own period */
    *period = forcing_sections > 1 ? (int)forcing_sections : 1;
    return *period > 1 ? ROTOR_REGIME_PERIOD_N : ROTOR_REGIME_PERIOD_1;
}
