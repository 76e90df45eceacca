/* core/unbalance.c - the linear unbalance response over speed, one sweep
 * point of ROTOR_ANALYSIS_UNBALANCE: for each excitation line (a spin ratio
 * of the unbalanced shafts) the steady-state phasors of the output nodes,
 * from rotor_unbalance_response (the system linearised as for the Campbell
 * diagram; docs/model.md s10); the frequency response's point (a unit
 * force's receptances); and the resonance peaks of either sweep.  Pure
 * functions; thread-safe. */
#include "core/internal.h"

#include <complex.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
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

/* The solve's arrays of one speed (the caller frees w). */
static rotor_status work_alloc(const rotor_system *sys, unbalance_work *w, rotor_error *err)
{
    int n = sys->n;
    w->K = dense_alloc(n, n);
    w->D = dense_alloc(n, n);
    w->A = malloc((size_t)n * n * sizeof *w->A);
    w->F = malloc((size_t)n * sizeof *w->F);
    w->ipiv = malloc((size_t)n * sizeof *w->ipiv);
    if (!w->K || !w->D || !w->A || !w->F || !w->ipiv)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_unbalance_response", "out of memory");
    return ROTOR_OK;
}

/* ... and K and D linearised at speed W about what `at` asks for. */
static rotor_status work_make(const rotor_system *sys, const rotor_maneuver *mv,
                              rotor_linearise at, double W, unbalance_work *w, rotor_error *err)
{
    rotor_status st = work_alloc(sys, w, err);
    return st == ROTOR_OK ? system_linearised_at(sys, mv, W, at, w->K, w->D, err) : st;
}

rotor_status rotor_unbalance_response(const rotor_system *sys, const rotor_maneuver *mv,
                                      rotor_linearise at, double W, double ratio,
                                      double *X_re, double *X_im, rotor_error *err)
{
    unbalance_work w = {0};
    rotor_status st = work_make(sys, mv, at, W, &w, err);
    if (st == ROTOR_OK)
        st = unbalance_solve(sys, w.K, w.D, W, ratio, w.A, w.F, w.ipiv, X_re, X_im, err);
    work_free(&w);
    return st;
}

rotor_status unbalance_point(const rotor_system *sys, const rotor_run *run,
                             const rotor_operating_point *op, rotor_point_result *r,
                             rotor_error *err)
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
    if (nl > 0) {
        if ((st = work_alloc(sys, &w, err)) != ROTOR_OK)
            goto done;
        system_linearised(sys, &run->maneuver, run->speed, op, w.K, w.D);
    }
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

/* H of (K - w^2 M + i w D) H = e_in into wk->F, K and D linearised at the
 * run speed about op (NULL: the rest), w = run->excitation (wk made here;
 * the caller frees it). */
static rotor_status frequency_solve(const rotor_system *sys, const rotor_run *run,
                                    const rotor_operating_point *op, unbalance_work *wk,
                                    rotor_error *err)
{
    int n = sys->n, in = run->input_dof;
    double w = run->excitation;
    if (in < 0 || in >= n)
        return rotor_fail(err, ROTOR_EINVAL, "frequency_point", "no input DOF %d", in);
    rotor_status st = work_alloc(sys, wk, err);
    if (st != ROTOR_OK)
        return st;
    system_linearised(sys, &run->maneuver, run->speed, op, wk->K, wk->D);
    for (int i = 0; i < n * n; i++)
        wk->A[i] = (wk->K[i] - w * w * sys->M[i]) + I * (w * wk->D[i]);
    for (int i = 0; i < n; i++)
        wk->F[i] = i == in;
    if (LAPACKE_zgesv(LAPACK_ROW_MAJOR, n, 1, wk->A, n, wk->ipiv, wk->F, 1) != 0)
        return rotor_fail(err, ROTOR_ESINGULAR, "frequency_point",
                          "dynamic stiffness singular at %g rad/s", w);
    return ROTOR_OK;
}

static void frequency_out(const unbalance_work *wk, int o, double *ph)
{
    ph[0] = creal(wk->F[o]);
    ph[1] = cimag(wk->F[o]);
    ph[2] = creal(wk->F[o + 1]);
    ph[3] = cimag(wk->F[o + 1]);
}

rotor_status frequency_point(const rotor_system *sys, const rotor_run *run,
                             const rotor_operating_point *op, rotor_point_result *r,
                             rotor_error *err)
{
    int nn = run->n_out;
    r->n_lines = 1;
    r->n_nodes = nn;
    r->line_ratio[0] = 1;
    r->phasors = malloc(sizeof(double) * 4 * (size_t)(nn > 0 ? nn : 1));
    if (!r->phasors)
        return rotor_fail(err, ROTOR_ENOMEM, "frequency_point", "out of memory");
    unbalance_work wk = {0};
    rotor_status st = frequency_solve(sys, run, op, &wk, err);
    for (int k = 0; k < nn && st == ROTOR_OK; k++)
        frequency_out(&wk, run->out_dof[k], r->phasors + 4 * (size_t)k);
    work_free(&wk);
    return st;
}

rotor_status frequency_phasor(const rotor_system *sys, const rotor_run *run,
                              const rotor_operating_point *op, int node, double ph[4],
                              rotor_error *err)
{
    unbalance_work wk = {0};
    rotor_status st = frequency_solve(sys, run, op, &wk, err);
    if (st == ROTOR_OK)
        frequency_out(&wk, run->out_dof[node], ph);
    work_free(&wk);
    return st;
}

rotor_status unbalance_phasor(const rotor_system *sys, const rotor_run *run, double ratio,
                              int node, double ph[4], rotor_error *err)
{
    int n = sys->n;
    double *Xr = malloc(sizeof(double) * (size_t)n), *Xi = malloc(sizeof(double) * (size_t)n);
    unbalance_work w = {0};
    rotor_status st = ROTOR_OK;
    if (!Xr || !Xi)
        st = rotor_fail(err, ROTOR_ENOMEM, "unbalance_phasor", "out of memory");
    if (st == ROTOR_OK)
        st = work_make(sys, &run->maneuver, run->linearise, run->speed, &w, err);
    if (st == ROTOR_OK)
        st = unbalance_solve(sys, w.K, w.D, run->speed, ratio, w.A, w.F, w.ipiv, Xr, Xi, err);
    if (st == ROTOR_OK) {
        int o = run->out_dof[node];
        ph[0] = Xr[o];
        ph[1] = Xi[o];
        ph[2] = Xr[o + 1];
        ph[3] = Xi[o + 1];
    }
    work_free(&w);
    free(Xr);
    free(Xi);
    return st;
}

double rotor_orbit_ellipse(const double ph[4], double *minor, double *whirl)
{
    double complex X = ph[0] + I * ph[1], Y = ph[2] + I * ph[3];
    /* x + iy = (X + iY)/2 e^{iwt} + conj(X - iY)/2 e^{-iwt} */
    double r1 = cabs(X + I * Y) / 2, r2 = cabs(X - I * Y) / 2, sum = r1 * r1 + r2 * r2;
    if (minor)
        *minor = fabs(r1 - r2);
    if (whirl)
        *whirl = sum > 0 ? (r1 * r1 - r2 * r2) / sum : 0;
    return r1 + r2;
}

/* ---- resonance peaks (docs/model.md s10) ------------------------------------
 * A node's curve A(W) on one line (its orbit's major semi-axis, or |X| or
 * |Y|), at the sweep's values from its results and at any other value by
 * one more solve (sweep_phasor_at) while the budget of solves lasts. */

typedef struct peak_curve {
    const rotor_sweep *sw;
    int line, node;
    rotor_peak_of of;
    int *left;             /* solves left to the caller, shared by all curves */
    int failed;            /* a solve failed or the budget ran out */
} peak_curve;

static double curve_of(const double ph[4], rotor_peak_of of)
{
    if (of == ROTOR_PEAK_X)
        return hypot(ph[0], ph[1]);
    if (of == ROTOR_PEAK_Y)
        return hypot(ph[2], ph[3]);
    return rotor_orbit_ellipse(ph, NULL, NULL);
}

static double grid_value(const rotor_sweep *sw, int i, int line, int node, rotor_peak_of of)
{
    const rotor_point_result *r = rotor_sweep_result(sw, i);
    if (r->status != ROTOR_OK || line >= r->n_lines || node >= r->n_nodes)
        return NAN;
    return curve_of(r->phasors + 4 * ((size_t)line * r->n_nodes + node), of);
}

static double curve_at(peak_curve *c, double W)
{
    if (c->failed || *c->left <= 0) {
        c->failed = 1;
        return NAN;
    }
    --*c->left;
    double ph[4];
    if (sweep_phasor_at(c->sw, W, c->line, c->node, ph, NULL) != ROTOR_OK) {
        c->failed = 1;
        return NAN;
    }
    return curve_of(ph, c->of);
}

/* The largest A in [a, b] by Brent's method (golden section and parabolic
 * steps, R. P. Brent, Algorithms for Minimization without Derivatives,
 * 1973, ch. 5), to sqrt(eps) of the value: a peak is flat to second order,
 * so A there is exact to rounding.  0 with *W, *A; -1 when a solve failed. */
static int brent_max(peak_curve *c, double a, double b, double *W, double *A)
{
    const double g = 0.5 * (3 - sqrt(5.0)), eps = sqrt(DBL_EPSILON);
    double x = a + g * (b - a), w = x, v = x, d = 0, e = 0;
    double fx = -curve_at(c, x), fw = fx, fv = fx;
    for (int it = 0; it < 100 && !c->failed; it++) {
        double m = 0.5 * (a + b), tol = eps * fabs(x) + 1e-300, t2 = 2 * tol;
        if (fabs(x - m) <= t2 - 0.5 * (b - a))
            break;
        double p = 0, q = 0, r = 0;
        if (fabs(e) > tol) {
            r = (x - w) * (fx - fv);
            q = (x - v) * (fx - fw);
            p = (x - v) * q - (x - w) * r;
            q = 2 * (q - r);
            if (q > 0)
                p = -p;
            else
                q = -q;
            r = e;
            e = d;
        }
        if (fabs(p) < fabs(0.5 * q * r) && p > q * (a - x) && p < q * (b - x)) {
            d = p / q;                       /* a parabolic step */
            double u = x + d;
            if (u - a < t2 || b - u < t2)
                d = x < m ? tol : -tol;
        } else {
            e = x < m ? b - x : a - x;       /* a golden-section step */
            d = g * e;
        }
        double u = x + (fabs(d) >= tol ? d : d > 0 ? tol : -tol);
        double fu = -curve_at(c, u);
        if (c->failed)
            break;
        if (fu <= fx) {
            if (u < x)
                b = x;
            else
                a = x;
            v = w, fv = fw, w = x, fw = fx, x = u, fx = fu;
        } else {
            if (u < x)
                a = u;
            else
                b = u;
            if (fu <= fw || w == x)
                v = w, fv = fw, w = u, fw = fu;
            else if (fu <= fv || v == x || v == w)
                v = u, fv = fu;
        }
    }
    if (c->failed)
        return -1;
    *W = x;
    *A = -fx;
    return 0;
}

/* The speed in [lo, hi] where A = T, with A(lo) - T and A(hi) - T of
 * opposite signs (given as glo, ghi): regula falsi, Illinois. */
static int half_power_root(peak_curve *c, double lo, double glo, double hi, double ghi,
                           double T, double *W)
{
    for (int it = 0; it < 100; it++) {
        double x = hi - ghi * (hi - lo) / (ghi - glo);
        if (!(x > fmin(lo, hi) && x < fmax(lo, hi)))
            x = 0.5 * (lo + hi);
        double gx = curve_at(c, x) - T;
        if (c->failed)
            return -1;
        if (fabs(gx) <= 1e-13 * T || fabs(hi - lo) <= 4 * DBL_EPSILON * fabs(x)) {
            *W = x;
            return 0;
        }
        if ((gx < 0) != (ghi < 0)) {
            lo = hi;
            glo = ghi;
        } else {
            glo /= 2;
        }
        hi = x;
        ghi = gx;
    }
    *W = hi;
    return 0;
}

/* One side of peak i (step -1: below in index, +1: above): the grid index
 * j nearest i where A falls under T, or -1 when the sweep ends, a speed
 * failed or A rises above the peak's A first (the band merges into a
 * larger peak). */
static int half_power_bracket(const double *A, int n, int i, int step, double T, double Apk)
{
    for (int j = i + step; j >= 0 && j < n; j += step) {
        if (isnan(A[j]) || A[j] > Apk)
            return -1;
        if (A[j] < T)
            return j;
    }
    return -1;
}

rotor_status rotor_sweep_peaks(const rotor_sweep *sw, int line, int node, rotor_peak_of of,
                               int *solves, rotor_resonance_peak **out, int *n_out,
                               rotor_error *err)
{
    *out = NULL;
    *n_out = 0;
    int n = rotor_sweep_count(sw);
    double *A = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1)), top = 0;
    double *V = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    rotor_resonance_peak *pk = malloc(sizeof *pk * (size_t)(n > 0 ? n : 1));
    if (!A || !V || !pk) {
        free(A);
        free(V);
        free(pk);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_peaks", "out of memory");
    }
    for (int i = 0; i < n; i++) {
        A[i] = grid_value(sw, i, line, node, of);
        V[i] = rotor_sweep_value(sw, i);
        if (A[i] > top)
            top = A[i];
    }
    int np = 0;
    int zero = 0;
    /* peaks need the values in order (a sweep's from/to/step are; listed
     * values need not be) */
    int up = 1, down = 1;
    for (int i = 1; i < n; i++) {
        up &= V[i] > V[i - 1];
        down &= V[i] < V[i - 1];
    }
    for (int i = 1; (up || down) && i + 1 < n; i++) {
        /* a local maximum of the grid (a plateau counts at its first
         * point), at least 1e-3 of the curve's largest */
        if (!(A[i] > A[i - 1] && A[i] >= A[i + 1] && A[i] >= 1e-3 * top))
            continue;
        rotor_resonance_peak *p = &pk[np++];
        peak_curve c = {.sw = sw, .line = line, .node = node, .of = of,
                        .left = solves ? solves : &zero};
        p->value = V[i];
        p->amplitude = A[i];
        p->refined = 0;
        double lo = fmin(V[i - 1], V[i + 1]), hi = fmax(V[i - 1], V[i + 1]), W, Am;
        if (brent_max(&c, lo, hi, &W, &Am) == 0 && Am >= A[i]) {
            p->value = W;
            p->amplitude = Am;
            p->refined = 1;
        } else if (!c.failed) {
            p->refined = 1;   /* the grid point is the largest solve seen */
        }
        double T = p->amplitude / sqrt(2.0);
        for (int side = 0; side < 2; side++) {
            int step = side == 0 ? -1 : 1;
            /* the half-power values are reported low, high */
            int slot = (V[n - 1] >= V[0]) == (side == 1) ? 1 : 0;
            p->half_power[slot] = NAN;
            int j = half_power_bracket(A, n, i, step, T, p->amplitude);
            if (j < 0)
                continue;
            /* between grid point j (below T) and its neighbour towards the
             * peak, or the refined peak itself when that is the peak's */
            double Wa = V[j], Wb = j - step == i ? p->value : V[j - step];
            double Ab = j - step == i ? p->amplitude : A[j - step];
            double Wr;
            if (p->refined && !c.failed &&
                half_power_root(&c, Wa, A[j] - T, Wb, Ab - T, T, &Wr) == 0) {
                p->half_power[slot] = Wr;
            } else {
                p->refined = 0;
                p->half_power[slot] = Wa + (T - A[j]) * (Wb - Wa) / (Ab - A[j]);
            }
        }
        p->af = isnan(p->half_power[0]) || isnan(p->half_power[1])
                    ? NAN
                    : p->value / (p->half_power[1] - p->half_power[0]);
    }
    free(A);
    free(V);
    *out = pk;
    *n_out = np;
    return ROTOR_OK;
}

int rotor_separation_margin(double speed, double af, const double range[2], double *margin,
                            double *required)
{
    double lo = range[0], hi = range[1];
    double below = 100 * (lo - speed) / lo, above = 100 * (speed - hi) / hi;
    *margin = speed < lo ? below : speed > hi ? above : fmax(below, above);
    int low_side = speed < 0.5 * (lo + hi);
    if (isnan(af))
        *required = NAN;
    else if (af < 2.5)
        *required = 0;   /* critically damped: no margin needed, even inside the range */
    else if (low_side)
        *required = fmin(16, 17 * (1 - 1 / (af - 1.5)));
    else
        *required = fmin(26, 10 + 17 * (1 - 1 / (af - 1.5)));
    return isnan(*required) ? -1 : af < 2.5 || *margin >= *required;
}
