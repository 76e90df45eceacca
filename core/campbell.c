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
                                  const rotor_maneuver *mv, int max_modes, double max_zeta,
                                  rotor_campbell_mode *modes, double *vecs, int *n_modes,
                                  rotor_error *err)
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
    system_linearised(sys, mv, speed, K, D);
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

/* Where a tracked branch's frequency equals ratio x speed (the line of an
 * excitation at that order), interpolated linearly between speeds.
 * Allocates *out (sorted by speed).  0 or -1 on OOM. */
static int find_crossings(const rotor_campbell *c, double ratio, rotor_crossing **out, int *n)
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
            rotor_crossing *x = &(*out)[(*n)++];
            x->speed = c->speeds[s] + u * (c->speeds[s + 1] - c->speeds[s]);
            x->branch = b;
            x->whirl = w0 + u * (w1 - w0);
            x->forward = c->forward[b];
        }
    }
    qsort(*out, (size_t)*n, sizeof **out, crossing_cmp);
    return 0;
}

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
    if (!out->speeds || !out->freq || !out->zeta || !out->whirl || !out->forward || !last ||
        !taken || !done) {
        free(last);
        free(taken);
        free(done);
        rotor_campbell_free(out);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_campbell_track", "out of memory");
    }
    for (size_t i = 0; i < cells; i++)
        out->freq[i] = out->zeta[i] = out->whirl[i] = NAN;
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
    /* the 1x line: its critical speeds are the forward crossings */
    if (find_crossings(out, 1.0, &out->crossings, &out->n_crossings) != 0) {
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
        if (find_crossings(out, fabs(ln->ratio), &ln->crossings, &ln->n_crossings) != 0 ||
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
