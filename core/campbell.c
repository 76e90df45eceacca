/* core/campbell.c - damped natural frequencies of the linearised spinning
 * system (state-space eigenproblem, docs/model.md s10) and their tracking across
 * speeds.  Pure functions; thread-safe. */
#include "core/internal.h"

#include <complex.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct mode_tmp {
    rotor_campbell_mode mode;
    int col;   /* eigenvector column (real part; imaginary part in col + 1) */
} mode_tmp;

static int mode_cmp(const void *a, const void *b)
{
    double x = ((const mode_tmp *)a)->mode.freq, y = ((const mode_tmp *)b)->mode.freq;
    return x < y ? -1 : x > y ? 1 : 0;
}

static int translational(const rotor_system *sys, int i)
{
    return rotor_layout_translational(&sys->layout, i);
}

rotor_status rotor_campbell_point(const rotor_system *sys, double speed,
                                  const rotor_maneuver *mv, rotor_linearise at, int max_modes,
                                  double max_zeta,
                                  rotor_campbell_mode *modes, double *vecs, int *n_modes,
                                  rotor_error *err)
{
    *n_modes = 0;
    if (at == ROTOR_LINEARISE_REST)
        return campbell_point_about(sys, speed, mv, NULL, max_modes, max_zeta, modes, vecs,
                                    n_modes, err);
    rotor_operating_point op;
    if (!(op.x = dense_alloc(sys->n, 1)))
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_point", "out of memory");
    rotor_status st = rotor_operating_point_at(sys, mv, speed, &op, err);
    if (st == ROTOR_OK)
        st = campbell_point_about(sys, speed, mv, &op, max_modes, max_zeta, modes, vecs, n_modes,
                                  err);
    free(op.x);
    return st;
}

rotor_status campbell_point_about(const rotor_system *sys, double speed,
                                  const rotor_maneuver *mv, const rotor_operating_point *op,
                                  int max_modes, double max_zeta, rotor_campbell_mode *modes,
                                  double *vecs, int *n_modes, rotor_error *err)
{
    int n = sys->n, N = 2 * n;
    *n_modes = 0;
    rotor_status st = ROTOR_OK;
    double *K = dense_alloc(n, n), *D = dense_alloc(n, n), *Mc = dense_alloc(n, n);
    double *RHS = dense_alloc(n, 2 * n), *A = dense_alloc(N, N), *wr = dense_alloc(N, 1),
           *wi = dense_alloc(N, 1), *vr = dense_alloc(N, N);
    mode_tmp *tmp = malloc(sizeof *tmp * (size_t)N);
    if (!K || !D || !Mc || !RHS || !A || !wr || !wi || !vr || !tmp) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_point", "out of memory");
        goto done;
    }
    system_linearised(sys, mv, speed, op, K, D);
    /* M^-1 [K D] */
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            RHS[i * 2 * n + j] = K[i * n + j];
            RHS[i * 2 * n + n + j] = D[i * n + j];
        }
    memcpy(Mc, sys->M, sizeof(double) * (size_t)n * n);
    if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', n, 2 * n, Mc, n, RHS, 2 * n) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "rotor_campbell_point", "mass matrix singular");
        goto done;
    }
    /* A = [0 I; -M^-1 K  -M^-1 D] */
    for (int i = 0; i < n; i++) {
        A[i * N + n + i] = 1;
        for (int j = 0; j < n; j++) {
            A[(n + i) * N + j] = -RHS[i * 2 * n + j];
            A[(n + i) * N + n + j] = -RHS[i * 2 * n + n + j];
        }
    }
    if (LAPACKE_dgeev(LAPACK_ROW_MAJOR, 'N', 'V', N, A, N, wr, wi, NULL, 1, vr, N) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "rotor_campbell_point",
                        "eigenproblem failed at %g rad/s", speed);
        goto done;
    }
    int cnt = 0;
    for (int j = 0; j < N; j++) {
        if (!(wi[j] > 0))
            continue;
        double mag = hypot(wr[j], wi[j]);
        double zeta = -wr[j] / mag;
        if (zeta > max_zeta)
            continue;   /* by default: overdamped by beta K, not a vibration */
        double num = 0, den = 0;
        for (int i = 0; i + 1 < n; i++) {
            if (!translational(sys, i) || !translational(sys, i + 1))
                continue;
            if (i < sys->n_shaft ? i % 4 != 0 : (i - sys->n_shaft) % 2 != 0)
                continue;
            double a = vr[i * N + j], b = vr[i * N + j + 1];            /* X */
            double c = vr[(i + 1) * N + j], d = vr[(i + 1) * N + j + 1]; /* Y */
            num += b * c - a * d;                                       /* Im(X conj Y) */
            den += 0.5 * (a * a + b * b + c * c + d * d);
        }
        tmp[cnt].mode = (rotor_campbell_mode){.freq = wi[j], .zeta = zeta,
                                              .whirl = den > 0 ? num / den : 0};
        tmp[cnt].col = j;
        cnt++;
    }
    qsort(tmp, (size_t)cnt, sizeof *tmp, mode_cmp);
    if (cnt > max_modes)
        cnt = max_modes;
    for (int k = 0; k < cnt; k++) {
        modes[k] = tmp[k].mode;
        if (vecs)
            for (int i = 0; i < n; i++) {
                vecs[(size_t)k * 2 * n + 2 * i] = vr[i * N + tmp[k].col];
                vecs[(size_t)k * 2 * n + 2 * i + 1] = vr[i * N + tmp[k].col + 1];
            }
    }
    *n_modes = cnt;
done:
    free(K);
    free(D);
    free(Mc);
    free(RHS);
    free(A);
    free(wr);
    free(wi);
    free(vr);
    free(tmp);
    return st;
}

rotor_status campbell_roots_cholesky(const rotor_system *sys, double speed,
                                     const rotor_maneuver *mv, rotor_linearise at,
                                     double complex *roots, int *n_roots, rotor_error *err)
{
    int n = sys->n, N = 2 * n;
    *n_roots = 0;
    rotor_status st = ROTOR_OK;
    double *K = dense_alloc(n, n), *D = dense_alloc(n, n), *L = dense_alloc(n, n),
           *A = dense_alloc(N, N), *wr = dense_alloc(N, 1), *wi = dense_alloc(N, 1);
    if (!K || !D || !L || !A || !wr || !wi) {
        st = rotor_fail(err, ROTOR_ENOMEM, "campbell_roots_cholesky", "out of memory");
        goto done;
    }
    if ((st = system_linearised_at(sys, mv, speed, at, K, D, err)) != ROTOR_OK)
        goto done;
    memcpy(L, sys->M, sizeof(double) * (size_t)n * n);
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', n, L, n) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "campbell_roots_cholesky", "mass matrix singular");
        goto done;
    }
    /* K~ = L^-1 K L^-T: L X = K, then K~ L^T = X, i.e. L K~^T = X^T */
    double *mats[2] = {K, D};
    for (int m = 0; m < 2; m++) {
        double *X = mats[m];
        if (LAPACKE_dtrtrs(LAPACK_ROW_MAJOR, 'L', 'N', 'N', n, n, L, n, X, n) != 0)
            goto singular;
        for (int i = 0; i < n; i++)
            for (int j = i + 1; j < n; j++) {
                double t = X[i * n + j];
                X[i * n + j] = X[j * n + i];
                X[j * n + i] = t;
            }
        if (LAPACKE_dtrtrs(LAPACK_ROW_MAJOR, 'L', 'N', 'N', n, n, L, n, X, n) != 0)
            goto singular;
        /* X now holds (L^-1 K L^-T)^T; A takes it transposed back below */
    }
    for (int i = 0; i < n; i++) {
        A[i * N + n + i] = 1;
        for (int j = 0; j < n; j++) {
            A[(n + i) * N + j] = -K[j * n + i];
            A[(n + i) * N + n + j] = -D[j * n + i];
        }
    }
    if (LAPACKE_dgeev(LAPACK_ROW_MAJOR, 'N', 'N', N, A, N, wr, wi, NULL, 1, NULL, 1) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "campbell_roots_cholesky",
                        "eigenproblem failed at %g rad/s", speed);
        goto done;
    }
    for (int j = 0; j < N; j++)
        if (wi[j] > 0)
            roots[(*n_roots)++] = wr[j] + I * wi[j];
    goto done;
singular:
    st = rotor_fail(err, ROTOR_ESINGULAR, "campbell_roots_cholesky", "mass matrix singular");
done:
    free(K);
    free(D);
    free(L);
    free(A);
    free(wr);
    free(wi);
    return st;
}

void rotor_campbell_free(rotor_campbell *c)
{
    if (!c)
        return;
    for (int l = 0; l < c->n_lines; l++) {
        free(c->lines[l].crossings);
        free(c->lines[l].critical);
    }
    free(c->speeds);
    free(c->freq);
    free(c->zeta);
    free(c->whirl);
    free(c->forward);
    free(c->crossings);
    free(c->critical);
    free(c->thresholds);
    free(c->shapes);
    memset(c, 0, sizeof *c);
}

/* Modal assurance criterion of two complex vectors (interleaved re/im). */
static double mac(const double *a, const double *b, int n)
{
    double complex ab = 0;
    double aa = 0, bb = 0;
    for (int i = 0; i < n; i++) {
        double complex x = a[2 * i] + I * a[2 * i + 1], y = b[2 * i] + I * b[2 * i + 1];
        ab += conj(x) * y;
        aa += creal(conj(x) * x);
        bb += creal(conj(y) * y);
    }
    return aa > 0 && bb > 0 ? creal(conj(ab) * ab) / (aa * bb) : 0;
}

static int crossing_cmp(const void *a, const void *b)
{
    double x = ((const rotor_crossing *)a)->speed, y = ((const rotor_crossing *)b)->speed;
    return x < y ? -1 : x > y ? 1 : 0;
}

/* Refining a crossing (docs/model.md s10): the branch's frequency f(speed)
 * is smooth between two sweep speeds, so g = f - ratio x speed (or, for a
 * stability threshold, g = zeta) is driven to zero by regula falsi (the Illinois variant: superlinear, never leaves the
 * bracket), each evaluation one eigenproblem at the trial speed.  The
 * branch's root there is the mode most like the eigenvector at the nearer
 * bracket end (the tracking's MAC score); a trial whose best match is
 * unclear (MAC < 0.5) or whose frequency leaves the bracket's range keeps
 * the best evaluation so far, or the linear interpolation. */
#define REFINE_MAX_EVALS 8
#define REFINE_MIN_MAC 0.5

typedef struct refiner {
    const rotor_sweep *sw;
    const rotor_campbell *c;
    const int *pick;              /* branch x speed: the sweep result's mode index */
    int n;                        /* DOF */
    int left;                     /* eigenproblems left for refining */
    rotor_campbell_mode *modes;   /* work: one evaluation's roots */
    double *vecs;                 /* work: their vectors */
    double *ref;                  /* work: the two bracket ends' vectors */
    double *best;                 /* work: the vector of the best trial */
} refiner;

static const double *branch_vector(const refiner *rf, int b, int s)
{
    int k = rf->pick[(size_t)b * rf->c->n_speeds + s];
    return rotor_sweep_result(rf->sw, s)->vecs + (size_t)k * 2 * rf->n;
}

/* One trial of a root find on a branch: where, and the mode found there. */
typedef struct root_trial {
    double speed, freq, whirl, zeta;
} root_trial;

/* The function a root find drives to zero on branch mode m at speed x:
 * its frequency minus the line's, ratio x speed (a crossing), or, with
 * ratio NAN, its damping ratio (a stability threshold). */
static double root_g(double ratio, double x, double freq, double zeta)
{
    return isnan(ratio) ? zeta : freq - ratio * x;
}

/* Branch b's root of root_g between sweep speeds s and s_end > s by
 * regula falsi; 1 with the best trial in *out when refined. */
static int refine_root(refiner *rf, int b, int s, int s_end, double ratio, root_trial *out)
{
    const rotor_campbell *c = rf->c;
    int ns = c->n_speeds;
    size_t len = 2 * (size_t)rf->n;
    double a = c->speeds[s], z = c->speeds[s_end];
    double fa = c->freq[(size_t)b * ns + s], fz = c->freq[(size_t)b * ns + s_end];
    double ga = root_g(ratio, a, fa, c->zeta[(size_t)b * ns + s]);
    double gz = root_g(ratio, z, fz, c->zeta[(size_t)b * ns + s_end]);
    double *ref_a = rf->ref, *ref_z = rf->ref + len;
    memcpy(ref_a, branch_vector(rf, b, s), sizeof(double) * len);
    memcpy(ref_z, branch_vector(rf, b, s_end), sizeof(double) * len);
    double best = INFINITY, span = fabs(fz - fa);
    int side = 0;
    for (int it = 0; it < REFINE_MAX_EVALS && rf->left > 0; it++) {
        double x = a - ga * (z - a) / (gz - ga);
        if (!(x > a && x < z))
            break;   /* the bracket has closed to rounding */
        double fpred = fa + (x - a) * (fz - fa) / (z - a);
        int nm = 0;
        rotor_error e;
        rf->left--;
        if (sweep_campbell_at(rf->sw, x, rf->modes, rf->vecs, &nm, &e) != ROTOR_OK)
            break;
        const double *ref = x - a <= z - x ? ref_a : ref_z;
        int k = -1;
        double score = -INFINITY, kmac = 0;
        for (int j = 0; j < nm; j++) {
            double m = mac(ref, rf->vecs + (size_t)j * len, rf->n);
            double v = m - 1e-3 * fabs(rf->modes[j].freq - fpred) / fmax(fpred, 1);
            if (v > score) {
                score = v;
                k = j;
                kmac = m;
            }
        }
        if (k < 0 || kmac < REFINE_MIN_MAC ||
            fabs(rf->modes[k].freq - fpred) > span + 1e-9 * fabs(fpred))
            break;
        double f = rf->modes[k].freq, g = root_g(ratio, x, f, rf->modes[k].zeta);
        if (fabs(g) < best) {
            best = fabs(g);
            *out = (root_trial){.speed = x, .freq = f, .whirl = rf->modes[k].whirl,
                                .zeta = rf->modes[k].zeta};
            memcpy(rf->best, rf->vecs + (size_t)k * len, sizeof(double) * len);
        }
        if (g == 0 || fabs(g) <= 1e-13 * (isnan(ratio) ? 1 : fabs(f)))
            break;
        if ((g > 0) == (ga > 0)) {
            a = x;
            fa = f;
            ga = g;
            memcpy(ref_a, rf->vecs + (size_t)k * len, sizeof(double) * len);
            if (side < 0)
                gz *= 0.5;   /* Illinois: the end kept twice counts half */
            side = -1;
        } else {
            z = x;
            fz = f;
            gz = g;
            memcpy(ref_z, rf->vecs + (size_t)k * len, sizeof(double) * len);
            if (side > 0)
                ga *= 0.5;
            side = 1;
        }
        span = fabs(fz - fa);
    }
    return best < INFINITY;
}

/* A crossing's mode shape into c's pool: its row, or -1 on OOM. */
static int shape_add(rotor_campbell *c, const double *v, int n)
{
    if (c->n_shapes == c->cap_shapes) {
        int cap = c->cap_shapes ? 2 * c->cap_shapes : 8;
        double *p = realloc(c->shapes, sizeof(double) * 2 * (size_t)n * (size_t)cap);
        if (!p)
            return -1;
        c->shapes = p;
        c->cap_shapes = cap;
    }
    memcpy(c->shapes + (size_t)c->n_shapes * 2 * n, v, sizeof(double) * 2 * (size_t)n);
    return c->n_shapes++;
}

/* Where a tracked branch's frequency equals ratio x speed (the line of an
 * excitation at that order): interpolated linearly between speeds, then
 * refined while rf has evaluations left; each with its mode shape (the
 * best trial's vector, or the nearer sweep speed's).  Allocates *out
 * (sorted by speed).  0 or -1 on OOM. */
static int find_crossings(rotor_campbell *c, refiner *rf, double ratio, rotor_crossing **out,
                          int *n)
{
    int nb = c->n_branches, ns = c->n_speeds;
    int cap = nb * (ns > 1 ? ns - 1 : 1) + 1;
    *n = 0;
    *out = malloc(sizeof **out * (size_t)cap);
    if (!*out)
        return -1;
    for (int b = 0; b < nb; b++) {
        for (int s = 0; s + 1 < ns; s++) {
            double f0 = c->freq[(size_t)b * ns + s], f1 = c->freq[(size_t)b * ns + s + 1];
            if (isnan(f0) || isnan(f1))
                continue;
            double g0 = f0 - ratio * c->speeds[s], g1 = f1 - ratio * c->speeds[s + 1];
            if (!((g0 > 0 && g1 <= 0) || (g0 < 0 && g1 >= 0)))
                continue;
            if (g1 == 0 && s + 2 < ns)
                continue;   /* counted at the next interval's start */
            double u = g0 / (g0 - g1);
            double w0 = c->whirl[(size_t)b * ns + s], w1 = c->whirl[(size_t)b * ns + s + 1];
            double z0 = c->zeta[(size_t)b * ns + s], z1 = c->zeta[(size_t)b * ns + s + 1];
            rotor_crossing *x = &(*out)[(*n)++];
            x->speed = c->speeds[s] + u * (c->speeds[s + 1] - c->speeds[s]);
            x->branch = b;
            x->line = 0;
            x->whirl = w0 + u * (w1 - w0);
            x->zeta = z0 + u * (z1 - z0);
            x->forward = c->forward[b];
            root_trial t = {0};
            x->refined = refine_root(rf, b, s, s + 1, ratio, &t);
            if (x->refined) {
                x->speed = t.speed;
                x->whirl = t.whirl;
                x->zeta = t.zeta;
            }
            const double *v = x->refined ? rf->best : branch_vector(rf, b, u < 0.5 ? s : s + 1);
            x->shape = shape_add(c, v, rf->n);
            if (x->shape < 0)
                return -1;
        }
    }
    qsort(*out, (size_t)*n, sizeof **out, crossing_cmp);
    return 0;
}

static rotor_status campbell_lines(const rotor_sweep *sw, rotor_campbell *out, refiner *rf,
                                   rotor_error *err);
static int find_thresholds(rotor_campbell *c, refiner *rf);

rotor_status rotor_campbell_track(const rotor_sweep *sw, rotor_campbell *out, rotor_error *err)
{
    memset(out, 0, sizeof *out);
    int ns = rotor_sweep_count(sw);
    int n = rotor_system_dof(rotor_sweep_system(sw));
    int first = -1;
    for (int s = 0; s < ns && first < 0; s++) {
        const rotor_point_result *r = rotor_sweep_result(sw, s);
        if (r->status == ROTOR_OK && r->n_modes > 0)
            first = s;
    }
    int nb = first >= 0 ? rotor_sweep_result(sw, first)->n_modes : 0;
    size_t cells = (size_t)(nb > 0 ? nb : 1) * (size_t)(ns > 0 ? ns : 1);
    out->n_speeds = ns;
    out->n_branches = nb;
    out->speeds = malloc(sizeof(double) * (size_t)(ns > 0 ? ns : 1));
    out->freq = malloc(sizeof(double) * cells);
    out->zeta = malloc(sizeof(double) * cells);
    out->whirl = malloc(sizeof(double) * cells);
    out->forward = calloc((size_t)(nb > 0 ? nb : 1), sizeof(int));
    double *last = malloc(sizeof(double) * 2 * (size_t)n * (size_t)(nb > 0 ? nb : 1));
    int *taken = malloc(sizeof(int) * (size_t)(n * 2 + 1));
    int *done = malloc(sizeof(int) * (size_t)(nb + 1));
    int *pick = malloc(sizeof(int) * cells);
    if (!out->speeds || !out->freq || !out->zeta || !out->whirl || !out->forward || !last ||
        !taken || !done || !pick) {
        free(last);
        free(taken);
        free(done);
        free(pick);
        rotor_campbell_free(out);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_track", "out of memory");
    }
    for (size_t i = 0; i < cells; i++) {
        out->freq[i] = out->zeta[i] = out->whirl[i] = NAN;
        pick[i] = -1;
    }
    for (int s = 0; s < ns; s++)
        out->speeds[s] = rotor_sweep_value(sw, s);
    if (nb > 0) {
        const rotor_point_result *r0 = rotor_sweep_result(sw, first);
        memcpy(last, r0->vecs, sizeof(double) * 2 * (size_t)n * (size_t)nb);
    }
    for (int s = first < 0 ? ns : first; s < ns; s++) {
        const rotor_point_result *r = rotor_sweep_result(sw, s);
        if (r->status != ROTOR_OK)
            continue;
        int nm = r->n_modes;
        for (int k = 0; k < nm; k++)
            taken[k] = 0;
        for (int b = 0; b < nb; b++)
            done[b] = 0;
        /* greedy: repeatedly take the best (branch, mode) MAC pair */
        for (int round = 0; round < nb && round < nm; round++) {
            int bb = -1, bm = -1;
            double best = -1;
            for (int b = 0; b < nb; b++) {
                if (done[b])
                    continue;
                for (int k = 0; k < nm; k++) {
                    if (taken[k])
                        continue;
                    double v = mac(last + (size_t)b * 2 * n, r->vecs + (size_t)k * 2 * n, n);
                    /* near-equal MACs (degenerate pairs): prefer the closer frequency */
                    double fprev = NAN;
                    for (int q = s - 1; q >= 0 && isnan(fprev); q--)
                        fprev = out->freq[(size_t)b * ns + q];
                    if (!isnan(fprev))
                        v -= 1e-3 * fabs(r->modes[k].freq - fprev) / fmax(fprev, 1);
                    if (v > best) {
                        best = v;
                        bb = b;
                        bm = k;
                    }
                }
            }
            if (bb < 0)
                break;
            done[bb] = 1;
            taken[bm] = 1;
            size_t c = (size_t)bb * ns + s;
            pick[c] = bm;
            out->freq[c] = r->modes[bm].freq;
            out->zeta[c] = r->modes[bm].zeta;
            out->whirl[c] = r->modes[bm].whirl;
            memcpy(last + (size_t)bb * 2 * n, r->vecs + (size_t)bm * 2 * n,
                   sizeof(double) * 2 * (size_t)n);
        }
    }
    free(last);
    free(taken);
    free(done);
    for (int b = 0; b < nb; b++) {
        double sum = 0;
        for (int s = 0; s < ns; s++) {
            double w = out->whirl[(size_t)b * ns + s];
            if (!isnan(w))
                sum += w;
        }
        out->forward[b] = sum > 0;
    }
    /* crossings are refined while the sweep's budget of eigenproblems lasts */
    const rotor_sweep_config *cfg = sweep_config(sw);
    int mm = cfg->max_modes > 0 ? cfg->max_modes : 1;
    refiner rf = {.sw = sw, .c = out, .pick = pick, .n = n, .left = cfg->refine_evals};
    rf.modes = malloc(sizeof *rf.modes * (size_t)mm);
    rf.vecs = malloc(sizeof(double) * (size_t)mm * 2 * (size_t)n);
    rf.ref = malloc(sizeof(double) * 4 * (size_t)n);
    rf.best = malloc(sizeof(double) * 2 * (size_t)n);
    rotor_status st = ROTOR_OK;
    if (!rf.modes || !rf.vecs || !rf.ref || !rf.best) {
        rotor_campbell_free(out);
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_track", "out of memory");
    } else {
        st = campbell_lines(sw, out, &rf, err);
        /* (a critical speed map's points are undamped and keep only their
         * crossings) */
        if (st == ROTOR_OK && cfg->analysis != ROTOR_ANALYSIS_CRITICAL_MAP &&
            find_thresholds(out, &rf) != 0) {
            rotor_campbell_free(out);
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_track", "out of memory");
        }
    }
    free(rf.modes);
    free(rf.vecs);
    free(rf.ref);
    free(rf.best);
    free(pick);
    return st;
}

/* The crossings and critical speeds of the 1x line and of each spool's line
 * (refined while rf has evaluations left).  Frees out on failure. */
static rotor_status campbell_lines(const rotor_sweep *sw, rotor_campbell *out, refiner *rf,
                                   rotor_error *err)
{
    /* the 1x line: its critical speeds are the forward crossings */
    if (find_crossings(out, rf, 1.0, &out->crossings, &out->n_crossings) != 0) {
        rotor_campbell_free(out);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_track", "out of memory");
    }
    out->critical = malloc(sizeof(double) * (size_t)(out->n_crossings + 1));
    if (!out->critical) {
        rotor_campbell_free(out);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_track", "out of memory");
    }
    for (int i = 0; i < out->n_crossings; i++)
        if (out->crossings[i].forward)
            out->critical[out->n_critical++] = out->crossings[i].speed;
    /* one line per distinct signed speed ratio of the shafts: freq =
     * |r| speed, critical where a branch whirling in the sense of the
     * excitation (forward for r > 0) crosses it */
    const rotor_model *md = rotor_system_model(rotor_sweep_system(sw));
    for (int sh = 0; sh < md->n_shafts; sh++) {
        double r = md->shafts[sh].speed_ratio;
        int l = 0;
        while (l < out->n_lines && out->lines[l].ratio != r)
            l++;
        struct rotor_campbell_line *ln = &out->lines[l];
        if (l == out->n_lines) {
            memset(ln, 0, sizeof *ln);
            ln->ratio = r;
            out->n_lines++;
        }
        ln->shafts[ln->n_shafts++] = sh;
        for (int d = 0; d < md->n_disks; d++)
            ln->unbalanced |= md->disks[d].shaft == sh && md->disks[d].m * md->disks[d].e > 0;
    }
    for (int l = 0; l < out->n_lines; l++) {
        struct rotor_campbell_line *ln = &out->lines[l];
        int same = fabs(ln->ratio) == 1.0;   /* the 1x line's crossings, refined once */
        if (same && (ln->crossings = malloc(sizeof *ln->crossings *
                                            (size_t)(out->n_crossings + 1)))) {
            memcpy(ln->crossings, out->crossings, sizeof *ln->crossings * (size_t)out->n_crossings);
            ln->n_crossings = out->n_crossings;
        }
        if ((same ? !ln->crossings
                  : find_crossings(out, rf, fabs(ln->ratio), &ln->crossings,
                                   &ln->n_crossings) != 0) ||
            !(ln->critical = malloc(sizeof(double) * (size_t)(ln->n_crossings + 1)))) {
            rotor_campbell_free(out);
            return rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_track", "out of memory");
        }
        int want = ln->ratio > 0;
        for (int i = 0; i < ln->n_crossings; i++)
            if (ln->crossings[i].forward == want)
                ln->critical[ln->n_critical++] = ln->crossings[i].speed;
    }
    return ROTOR_OK;
}

static int threshold_cmp(const void *a, const void *b)
{
    double x = ((const rotor_threshold *)a)->speed, y = ((const rotor_threshold *)b)->speed;
    return x < y ? -1 : x > y ? 1 : 0;
}

/* The roots in Cholesky coordinates at each sweep speed, computed when
 * first asked for. */
typedef struct rounding_cache {
    int *state;              /* per speed: 0 not yet, 1 computed, -1 failed */
    int *n_roots;
    double complex *roots;   /* speed x DOF */
} rounding_cache;

/* Is branch b's zeta at speed s no more than rounding?  At or under
 * ROTOR_THRESHOLD_ZETA_FLOOR it is.  Above, the same root in Cholesky
 * coordinates at that speed (one more eigenproblem, once per speed, from
 * rf's budget) measures its rounding: rounding within
 * ROTOR_THRESHOLD_ROUNDING times the two's difference; with the budget
 * gone, under ROTOR_THRESHOLD_UNMEASURED. */
static int zeta_is_rounding(const rotor_campbell *c, refiner *rf, rounding_cache *rc, int b,
                            int s)
{
    size_t cell = (size_t)b * (size_t)c->n_speeds + (size_t)s;
    double z = c->zeta[cell], f = c->freq[cell];
    if (fabs(z) <= ROTOR_THRESHOLD_ZETA_FLOOR)
        return 1;
    if (!(fabs(z) < 1))
        return 0;   /* no oscillation: far from any rounding */
    if (rc->state[s] == 0 && rf->left > 0) {
        rotor_error e;
        rf->left--;
        rc->state[s] = sweep_campbell_roots_at(rf->sw, c->speeds[s], rc->roots + (size_t)s * rf->n,
                                               &rc->n_roots[s], &e) == ROTOR_OK &&
                               rc->n_roots[s] > 0
                           ? 1
                           : -1;
    }
    if (rc->state[s] != 1)
        return fabs(z) < ROTOR_THRESHOLD_UNMEASURED;
    double complex lam = -z * f / sqrt(1 - z * z) + I * f, best = 0;
    double dist = INFINITY;
    for (int k = 0; k < rc->n_roots[s]; k++) {
        double complex r = rc->roots[(size_t)s * rf->n + k];
        if (cabs(r - lam) < dist) {
            dist = cabs(r - lam);
            best = r;
        }
    }
    return fabs(z) <= ROTOR_THRESHOLD_ROUNDING * fabs(-creal(best) / cabs(best) - z);
}

/* A threshold of branch b between speeds s0 < s1 (zeta z0, z1 of opposite
 * signs): the linear interpolation of zeta between them, refined by a
 * root find on zeta while rf lasts.  0, or -1 on OOM. */
static int add_threshold(rotor_campbell *c, refiner *rf, int *cap, int b, int s0, int s1)
{
    int ns = c->n_speeds;
    if (c->n_thresholds == *cap) {
        int nc = *cap ? 2 * *cap : 4;
        rotor_threshold *p = realloc(c->thresholds, sizeof *p * (size_t)nc);
        if (!p)
            return -1;
        c->thresholds = p;
        *cap = nc;
    }
    const double *z = c->zeta + (size_t)b * ns, *f = c->freq + (size_t)b * ns,
                 *w = c->whirl + (size_t)b * ns;
    double u = z[s0] / (z[s0] - z[s1]);
    rotor_threshold *t = &c->thresholds[c->n_thresholds++];
    *t = (rotor_threshold){.branch = b, .forward = c->forward[b], .unstable_above = z[s0] > 0,
                           .speed = c->speeds[s0] + u * (c->speeds[s1] - c->speeds[s0]),
                           .freq = f[s0] + u * (f[s1] - f[s0]),
                           .whirl = w[s0] + u * (w[s1] - w[s0])};
    root_trial r = {0};
    if ((t->refined = refine_root(rf, b, s0, s1, NAN, &r))) {
        t->speed = r.speed;
        t->freq = r.freq;
        t->whirl = r.whirl;
    }
    return 0;
}

/* Each branch's stability thresholds: where zeta changes sign between two
 * speeds whose zeta are more than rounding, with only rounding between.
 * The rounding is measured only where a sign change needs it: the scan
 * keeps the run of same-signed values since the last accepted one; a value
 * of the other sign is checked, then the run from its latest end back, and
 * the first of them that is no rounding closes the bracket.  0, or -1 on
 * OOM. */
static int find_thresholds(rotor_campbell *c, refiner *rf)
{
    int nb = c->n_branches, ns = c->n_speeds, cap = 0, st = 0;
    c->n_thresholds = 0;
    c->thresholds = NULL;
    size_t nsp = (size_t)(ns > 0 ? ns : 1);
    rounding_cache rc = {calloc(nsp, sizeof(int)), calloc(nsp, sizeof(int)),
                         malloc(sizeof(double complex) * nsp * (size_t)(rf->n > 0 ? rf->n : 1))};
    int *run = malloc(sizeof(int) * nsp);
    if (!rc.state || !rc.n_roots || !rc.roots || !run) {
        st = -1;
        goto done;
    }
    for (int b = 0; b < nb && st == 0; b++) {
        const double *z = c->zeta + (size_t)b * ns;
        int n_run = 0;   /* same-signed speeds since the last sign change */
        for (int s = 0; s < ns && st == 0; s++) {
            if (isnan(z[s])) {
                n_run = 0;   /* the branch has no mode here */
                continue;
            }
            if (fabs(z[s]) <= ROTOR_THRESHOLD_ZETA_FLOOR)
                continue;
            if (n_run == 0 || (z[s] > 0) == (z[run[0]] > 0)) {
                run[n_run++] = s;
                continue;
            }
            if (zeta_is_rounding(c, rf, &rc, b, s))
                continue;
            int k = n_run - 1;
            while (k >= 0 && zeta_is_rounding(c, rf, &rc, b, run[k]))
                k--;
            if (k >= 0)
                st = add_threshold(c, rf, &cap, b, run[k], s);
            run[0] = s;
            n_run = 1;
        }
    }
    if (c->n_thresholds > 0)
        qsort(c->thresholds, (size_t)c->n_thresholds, sizeof *c->thresholds, threshold_cmp);
done:
    free(rc.state);
    free(rc.n_roots);
    free(rc.roots);
    free(run);
    return st;
}
