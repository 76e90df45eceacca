/* core/steady.c - the "auto" steady-state protocol (docs/model.md s9,
 * "The auto protocol"): where the transient of a response run ends, and
 * when its record has seen enough of a periodic response.
 *
 * The fixed protocol discards transient_revs revolutions and records
 * record_revs.  With the mass-proportional damping of the paper preset
 * (alpha = 16.6 1/s) the slowest free motion decays as exp(-alpha t / 2):
 * by e per 46 revolutions at 2400 rad/s, so the fixed 300 revolutions are
 * what the fast speeds need.  The auto protocol looks at the state once
 * per section period (section_revs revolutions, the Poincare period of
 * the labels) and
 *
 *  1. ends the transient at the first section where, for the smallest q
 *     in 1..32, the output node's x and y at each of the last L sections
 *     (4 for q = 1, max(8, 2q) else) repeat their values q sections
 *     earlier to eps = 2e-4 of P, the node's largest peak-to-peak over a
 *     section period among those sections (the samples the regime label
 *     reads; its tolerance is 1e-3 of p2p); for q > 1 the cycle's points
 *     must also be distinct (consecutive sections more than 1e-3 P apart)
 *     and repeat to 2% of their spread, which a decaying transient that
 *     happens to turn a whole number of times in q sections does not.
 *     Otherwise the transient ends at transient_revs, as in the fixed
 *     protocol: a chaotic or quasi-periodic response never repeats, and
 *     without an extrapolation (2) its trajectory is the fixed protocol's
 *     bit for bit;
 *  2. accelerates a transient that converges: when the state (x and
 *     v / speed of every DOF) q sections apart (q <= 4, the period's
 *     differences below 0.3 of every shorter period's) has shrunk over the
 *     last 12 samples of the q-subsampled section sequence (the mean of
 *     the last three differences below 0.85 of the first three), and at
 *     the decay so measured the fixed protocol's own transient would have
 *     reached eps P by the cap (where a response converges more slowly,
 *     by a bifurcation, the fixed protocol records it still converging,
 *     and so does this one), it extrapolates the sequence to its limit by
 *     reduced rank extrapolation (RRE: the combination of the samples with
 *     coefficients summing to 1 that makes the combined differences
 *     smallest, exact for a linear iteration with up to 10 modes; taken
 *     when its residual is below 5% of the last difference and its step
 *     below 20 of them) and restarts the integrator from that state at
 *     the same time.  Where that fit fails and a ball bearing's ball pass
 *     is no whole number of orders per section period, the steady section
 *     sequence turns with the ball-pass phase psi instead of standing
 *     still, and the fit is made again with the turning in it
 *     (steady_rre_drift: the steady state at the latest section).  Once a
 *     rub has touched its stator in the run, only
 *     for period 1 and when every rub that has touched stayed in contact
 *     at every step of the window (full annular rub): the section map has
 *     a kink where a contact begins or ends, a run that moves free of its
 *     stator again may be on its way to a rubbing attractor that coexists
 *     with the orbit it seems to approach, and a chaotic full rub can
 *     nearly repeat every two sections near a period-2 orbit it never
 *     settles on.  The extrapolation is on trial (and a run that has
 *     touched must stay in full contact through it): it must cut the node's
 *     q-difference threefold two periods later, that difference's envelope
 *     must not grow tenfold again (a state near an unstable orbit repeats
 *     for a while, then leaves), it must have helped within 64 sections,
 *     and test 1 must then hold at 4 consecutive sections; otherwise the
 *     caller restores the run as it was at the first extrapolation (an
 *     integrator snapshot: state, forces, predictor history, time) and it
 *     goes on without extrapolating, bit for bit the fixed protocol's run;
 *  3. (sweeps, which keep the section and the p2p only) ends the record
 *     once max(8, 4q) recorded sections all repeat q sections earlier to
 *     8e-4 P: the label then sees the period four times or more, and the
 *     p2p over whole periods of a periodic response is that of any longer
 *     record.  A section that does not repeat keeps the full record.
 *
 * One object per response run; not shared between threads. */
#include "core/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define STEADY_QMAX 32          /* periods test 1 looks for */
#define STEADY_QX 4             /* periods extrapolated */
#define STEADY_P 10             /* RRE order: p + 2 samples */
#define STEADY_EPS 2e-4         /* test 1's tolerance, relative to the node's p2p */
#define STEADY_RECORD_EPS 8e-4  /* the record's (the label's tolerance is 1e-3) */
#define STEADY_HIST (STEADY_QX * (STEADY_P + 2 + 2 * STEADY_DRIFT_MAX) + 2 * STEADY_QMAX + 8)
#define STEADY_MAX_JUMPS 6
#define STEADY_HOLD 4           /* sections test 1 must hold after an extrapolation */
#define STEADY_TRIAL 64         /* sections an extrapolation has to help */
#define STEADY_DRIFT_MAX 4      /* drift phases (ball-pass phases and harmonics) */
#define STEADY_DRIFT_H 1        /* harmonics of each ball-pass phase */
_Static_assert(STEADY_RRE_SAMPLES(0) == STEADY_P + 2, "the drift fit's samples");

struct steady_protocol {
    int n, N;                /* DOF; section state size 2n */
    double vscale;           /* 1 / speed: v in metres per radian of the shaft */
    int o;                   /* the output node's x DOF */
    double lo[2], hi[2];     /* its range over the current section period */
    int cap;                 /* sections kept */
    double *X;               /* cap x N: section states, ring buffer */
    double *pp;              /* cap: the node's p2p over each section period */
    long seen;               /* sections pushed since the last restart */
    int q;                   /* the period test 1 found */
    int jumps;               /* extrapolations taken */
    int failed;              /* one did not help: no more */
    double dq_jump;          /* the node's q-difference just before the last jump */
    int q_jump;
    long since_jump;
    int touched;             /* a rub has been in contact since the run began */
    unsigned long long touched_mask;   /* the rub channels that have (bit c, c < 64) */
    int broken;              /* in this section period a rub that had touched was free */
    long in_contact;         /* sections since every rub that touched stayed in contact */
    long done_sections;      /* sections since the run began */
    long cap_sections;       /* the transient's cap, in sections */
    int recorded, record_ok; /* record phase: sections recorded, all repeating */
    /* the undo of the extrapolations: the history at the first one (the
     * caller keeps the integrator's state there) */
    int jumped;              /* an extrapolation is on trial */
    int hold;                /* sections test 1 has held since */
    double dmin;             /* the smallest envelope of the q-difference since */
    double *X0, *pp0;
    long seen0, done0;
    /* the ball-pass phases a section advances by (rad, folded to
     * (-pi, pi]): the steady section sequence is a periodic function of
     * them, not a fixed point (docs/model.md s9) */
    int n_drift;
    double drift[STEADY_DRIFT_MAX];
};

static double *sec_state(steady_protocol *s, long back)   /* back = 0: the latest */
{
    long i = (s->seen - 1 - back) % s->cap;
    return s->X + (size_t)i * s->N;
}

static double sec_p2p(const steady_protocol *s, long back)
{
    return s->pp[(s->seen - 1 - back) % s->cap];
}

void steady_free(steady_protocol *s)
{
    if (!s)
        return;
    free(s->X);
    free(s->pp);
    free(s->X0);
    free(s->pp0);
    free(s);
}

/* The phases (-pi, pi] a section period turns each ball pass by, and
 * their harmonics up to STEADY_DRIFT_H, each once (the two bearings of the
 * paper preset share theirs); none for a ball pass of a whole number of
 * orders per section. */
static void drift_phases(steady_protocol *s, const rotor_system *sys, const rotor_run *run,
                         long section_revs)
{
    rotor_forcing fo;
    rotor_forcing_of(sys, run, &fo);
    for (int k = 0; k < fo.n; k++) {
        if (fo.f[k].kind != ROTOR_FORCING_BALL_PASS)
            continue;
        double a = fo.f[k].order * (double)section_revs, d = a - floor(a + 0.5);
        if (fabs(d) < 1e-6)
            continue;
        for (int h = 1; h <= STEADY_DRIFT_H; h++) {
            double ph = 2 * M_PI * h * d;
            int seen = 0;
            for (int j = 0; j < s->n_drift && !seen; j++)
                seen = fabs(s->drift[j] - ph) < 1e-9 || fabs(s->drift[j] + ph) < 1e-9;
            if (!seen && s->n_drift < STEADY_DRIFT_MAX)
                s->drift[s->n_drift++] = ph;
        }
    }
}

steady_protocol *steady_create(const rotor_system *sys, const rotor_run *run, long section_revs)
{
    steady_protocol *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->n = sys->n;
    s->N = 2 * sys->n;
    s->vscale = 1 / run->speed;
    s->o = run->n_out > 0 ? run->out_dof[0] : 0;
    s->cap = STEADY_HIST;
    s->cap_sections = run->solver.transient_revs / (section_revs > 0 ? section_revs : 1);
    s->X = malloc(sizeof(double) * (size_t)s->cap * s->N);
    s->pp = malloc(sizeof(double) * (size_t)s->cap);
    s->X0 = malloc(sizeof(double) * (size_t)s->cap * s->N);
    s->pp0 = malloc(sizeof(double) * (size_t)s->cap);
    if (!s->X || !s->pp || !s->X0 || !s->pp0) {
        steady_free(s);
        return NULL;
    }
    s->lo[0] = s->lo[1] = INFINITY;
    s->hi[0] = s->hi[1] = -INFINITY;
    drift_phases(s, sys, run, section_revs);
    return s;
}

void steady_observe(steady_protocol *s, const rotor_integrator *it)
{
    const double *x = rotor_integrator_x(it);
    /* where a rub's contact begins or ends its force has a kink
     * (docs/model.md s5), and a window of sections across it is no smooth
     * iteration; one in which every rub that has ever touched its stator
     * stays in contact at every step (full annular rub) is.  Channels from
     * the 65th on count as never in contact throughout. */
    unsigned long long in = 0;
    int nc = integrator_conn_count(it);
    for (int c = 0; c < nc; c++) {
        const rotor_conn *ch = integrator_conn(it, c);
        if (ch->kind != &conn_kind_rub)
            continue;
        double e[2];
        conn_relative(ch, x, e);
        if (e[0] * e[0] + e[1] * e[1] > ch->u.rub.delta * ch->u.rub.delta) {
            s->touched = 1;
            if (c < 64)
                in |= 1ULL << c;
            else
                s->broken = 1;
        }
    }
    if (in != s->touched_mask)
        s->broken = 1;
    s->touched_mask |= in;
    for (int c = 0; c < 2; c++) {
        double v = x[s->o + c];
        s->lo[c] = v < s->lo[c] ? v : s->lo[c];
        s->hi[c] = v > s->hi[c] ? v : s->hi[c];
    }
}

/* A section: the state x, v and the node's range over the period ending
 * here. */
static void push(steady_protocol *s, const double *x, const double *v)
{
    long i = s->seen % s->cap;
    double *X = s->X + (size_t)i * s->N;
    for (int k = 0; k < s->n; k++) {
        X[k] = x[k];
        X[s->n + k] = v[k] * s->vscale;
    }
    s->pp[i] = fmax(s->hi[0] - s->lo[0], s->hi[1] - s->lo[1]);
    s->in_contact = s->broken ? 0 : s->in_contact + 1;
    s->broken = 0;
    s->lo[0] = s->lo[1] = INFINITY;
    s->hi[0] = s->hi[1] = -INFINITY;
    s->seen++;
}

/* Test 1 for period q at the latest section: the node's x and y over the
 * last L sections (4 for q = 1, max(8, 2q) else) repeat q sections
 * earlier to tol P; and with distinct, for q > 1 the cycle has distinct
 * points (two consecutive sections more than 1e-3 P apart, the label's own
 * tolerance) that repeat to 2% of their spread.  A decaying transient whose
 * free motion turns nearly a whole number of times in q sections also
 * repeats after q, but only to |mu^q - 1| / |mu - 1| of its spread, 3% or
 * more for the slowest multiplier of the paper preset (|mu| = 0.978 per
 * revolution at 2400 rad/s); a cycle it rejects runs on to the cap. */
static int repeats(const steady_protocol *s, int q, double tol, int distinct)
{
    int L = q == 1 ? 4 : q > 4 ? 2 * q : 8;
    if (s->seen < L + q + 1)
        return 0;
    double P = 0;
    for (int j = 0; j < L + q; j++)
        P = fmax(P, sec_p2p(s, j));
    if (!(P > 0))
        return 0;
    steady_protocol *w = (steady_protocol *)s;
    double worst = 0;
    for (int j = 0; j < L; j++) {
        const double *a = sec_state(w, j), *b = sec_state(w, j + q);
        for (int c = 0; c < 2; c++) {
            double d = fabs(a[s->o + c] - b[s->o + c]);
            if (!(d <= tol * P))
                return 0;
            worst = fmax(worst, d);
        }
    }
    if (q == 1 || !distinct)
        return 1;
    double spread = 0;
    for (int j = 0; j < q; j++) {
        const double *a = sec_state(w, j), *b = sec_state(w, j + 1);
        for (int c = 0; c < 2; c++)
            spread = fmax(spread, fabs(a[s->o + c] - b[s->o + c]));
    }
    return spread > 1e-3 * P && worst <= 0.02 * spread;
}

/* The output node's largest difference (x or y) between sections back and
 * back + q: what test 1 measures. */
static double node_qdiff(steady_protocol *s, long back, int q)
{
    const double *a = sec_state(s, back), *b = sec_state(s, back + q);
    return fmax(fabs(a[s->o] - b[s->o]), fabs(a[s->o + 1] - b[s->o + 1]));
}

/* The largest scaled state difference between sections back and back + q. */
static double qdiff(steady_protocol *s, long back, int q)
{
    const double *a = sec_state(s, back), *b = sec_state(s, back + q);
    double d = 0;
    for (int k = 0; k < s->N; k++)
        d = fmax(d, fabs(a[k] - b[k]));
    return d;
}

/* Cholesky of the k x k SPD A in place (lower); -1 when not positive. */
static int chol(double *A, int k)
{
    for (int j = 0; j < k; j++) {
        double a = A[j * k + j];
        for (int m = 0; m < j; m++)
            a -= A[j * k + m] * A[j * k + m];
        if (!(a > 0))
            return -1;
        a = sqrt(a);
        A[j * k + j] = a;
        for (int i = j + 1; i < k; i++) {
            double b = A[i * k + j];
            for (int m = 0; m < j; m++)
                b -= A[i * k + m] * A[j * k + m];
            A[i * k + j] = b / a;
        }
    }
    return 0;
}

/* L L' x = b in place (L from chol). */
static void chol_solve(const double *L, int k, double *x)
{
    for (int i = 0; i < k; i++) {
        for (int m = 0; m < i; m++)
            x[i] -= L[i * k + m] * x[m];
        x[i] /= L[i * k + i];
    }
    for (int i = k - 1; i >= 0; i--) {
        for (int m = i + 1; m < k; m++)
            x[i] -= L[m * k + i] * x[m];
        x[i] /= L[i * k + i];
    }
}

/* The Cholesky factor of the k x k Gram matrix G in place, with the
 * relative ridge 1e-13 trace(G) on its diagonal (the fitted sequences grow
 * collinear as they decay); -1 for a zero or non-positive G. */
static int ridge_chol(double *G, int k)
{
    double tr = 0;
    for (int i = 0; i < k; i++)
        tr += G[i * k + i];
    if (!(tr > 0))
        return -1;
    for (int i = 0; i < k; i++)
        G[i * k + i] += 1e-13 * tr;
    return chol(G, k);
}

/* RRE over the samples Y_i = section (p + 1 - i) q back, i = 0 .. p + 1:
 * U = [Y_1 - Y_0, ..., Y_{p+1} - Y_p], gamma = G^-1 1 / (1' G^-1 1) with
 * G = U'U (the smallest |U gamma| with sum gamma = 1), limit sum gamma_i
 * Y_i.  Returns 0 with the limit in out, or -1 (a singular or wild fit:
 * sum |gamma| > 50, or a fit residual above 5% of the last difference:
 * the differences are not those of a few decaying modes). */
static int rre(steady_protocol *s, int q, double *out)
{
    enum { P1 = STEADY_P + 1 };
    int N = s->N;
    const double *Y[P1 + 1];
    for (int i = 0; i <= P1; i++)
        Y[i] = sec_state(s, (long)(P1 - i) * q);
    double G[P1 * P1], d[P1];
    for (int i = 0; i < P1; i++)
        for (int j = 0; j <= i; j++) {
            double acc = 0;
            for (int k = 0; k < N; k++)
                acc += (Y[i + 1][k] - Y[i][k]) * (Y[j + 1][k] - Y[j][k]);
            G[i * P1 + j] = G[j * P1 + i] = acc;
        }
    /* G d = 1 */
    if (ridge_chol(G, P1) != 0)
        return -1;
    for (int i = 0; i < P1; i++)
        d[i] = 1;
    chol_solve(G, P1, d);
    double sum = 0, abs_sum = 0;
    for (int i = 0; i < P1; i++)
        sum += d[i];
    if (!(fabs(sum) > 0))
        return -1;
    for (int i = 0; i < P1; i++) {
        d[i] /= sum;
        abs_sum += fabs(d[i]);
    }
    if (abs_sum > 50)
        return -1;
    double res = 0, last = 0;
    for (int k = 0; k < N; k++) {
        double r = 0;
        for (int i = 0; i < P1; i++)
            r += d[i] * (Y[i + 1][k] - Y[i][k]);
        res = fmax(res, fabs(r));
        last = fmax(last, fabs(Y[P1][k] - Y[P1 - 1][k]));
        double x = 0;
        for (int i = 0; i < P1; i++)
            x += d[i] * Y[i][k];
        out[k] = x;
    }
    return res <= 0.05 * last ? 0 : -1;
}

int steady_rre_drift(const double *const *Y, int N, const double *psi, int m, double *out)
{
    enum { K = STEADY_P + 1, CMAX = 1 + 2 * STEADY_DRIFT_MAX };
    if (m < 1 || m > STEADY_DRIFT_MAX)
        return -1;
    /* nc: the filter's degree D and the constraints' count, both 1 + 2 m */
    int nc = 1 + 2 * m, D = nc;
    /* g(E) = (E - 1) prod_j (E^2 - 2 cos psi_j E + 1), g[a] the coefficient of E^a */
    double g[CMAX + 1] = {-1, 1};
    for (int j = 0; j < m; j++) {
        double c = -2 * cos(psi[j]), h[CMAX + 1] = {0};
        for (int a = 0; a <= 1 + 2 * j; a++) {
            h[a] += g[a];
            h[a + 1] += c * g[a];
            h[a + 2] += g[a];
        }
        memcpy(g, h, sizeof g);
    }
    double *W = malloc(sizeof(double) * (size_t)K * (size_t)N);
    if (!W)
        return -1;
    for (int i = 0; i < K; i++)
        for (int k = 0; k < N; k++) {
            double w = 0;
            for (int a = 0; a <= D; a++)
                w += g[a] * Y[i + a][k];
            W[(size_t)i * N + k] = w;
        }
    double G[K * K], Z[K * CMAX], A[CMAX * K], b[CMAX], M[CMAX * CMAX], y[CMAX], d[K];
    int st = -1;
    for (int i = 0; i < K; i++)
        for (int j = 0; j <= i; j++) {
            double acc = 0;
            for (int k = 0; k < N; k++)
                acc += W[(size_t)i * N + k] * W[(size_t)j * N + k];
            G[i * K + j] = G[j * K + i] = acc;
        }
    if (ridge_chol(G, K) != 0)
        goto done;
    /* the constraints A gamma = b: the steady part of sum gamma_i Y_{i+D}
     * is its value at the latest sample, Y_{K-1+D} */
    for (int i = 0; i < K; i++) {
        A[i] = 1;
        for (int j = 0; j < m; j++) {
            A[(1 + 2 * j) * K + i] = cos(psi[j] * i);
            A[(2 + 2 * j) * K + i] = sin(psi[j] * i);
        }
    }
    b[0] = 1;
    for (int j = 0; j < m; j++) {
        b[1 + 2 * j] = cos(psi[j] * (K - 1));
        b[2 + 2 * j] = sin(psi[j] * (K - 1));
    }
    /* gamma = G^-1 A' (A G^-1 A')^-1 b */
    for (int c = 0; c < nc; c++) {
        double col[K];
        for (int i = 0; i < K; i++)
            col[i] = A[c * K + i];
        chol_solve(G, K, col);
        for (int i = 0; i < K; i++)
            Z[i * nc + c] = col[i];
    }
    for (int r = 0; r < nc; r++)
        for (int c = 0; c < nc; c++) {
            double acc = 0;
            for (int i = 0; i < K; i++)
                acc += A[r * K + i] * Z[i * nc + c];
            M[r * nc + c] = acc;
        }
    if (ridge_chol(M, nc) != 0)
        goto done;
    memcpy(y, b, sizeof(double) * (size_t)nc);
    chol_solve(M, nc, y);
    double abs_sum = 0;
    for (int i = 0; i < K; i++) {
        d[i] = 0;
        for (int c = 0; c < nc; c++)
            d[i] += Z[i * nc + c] * y[c];
        abs_sum += fabs(d[i]);
    }
    if (abs_sum > 50)
        goto done;
    double res = 0, last = 0;
    for (int k = 0; k < N; k++) {
        double r = 0, x = 0;
        for (int i = 0; i < K; i++) {
            r += d[i] * W[(size_t)i * N + k];
            x += d[i] * Y[i + D][k];
        }
        res = fmax(res, fabs(r));
        last = fmax(last, fabs(W[(size_t)(K - 1) * N + k]));
        out[k] = x;
    }
    st = res <= 0.05 * last ? 0 : -1;
done:
    free(W);
    return st;
}

/* steady_rre_drift on the q-subsampled sections, the phases q drift_j. */
static int rre_drift(steady_protocol *s, int q, double *out)
{
    int m = s->n_drift, S = STEADY_P + 2 + 2 * m;
    const double *Y[STEADY_P + 2 + 2 * STEADY_DRIFT_MAX];
    double psi[STEADY_DRIFT_MAX];
    for (int i = 0; i < S; i++)
        Y[i] = sec_state(s, (long)(S - 1 - i) * q);
    for (int j = 0; j < m; j++)
        psi[j] = q * s->drift[j];
    return steady_rre_drift(Y, s->N, psi, m, out);
}

/* Are the q-differences shrinking over the window of p + 2 q-subsampled
 * sections (the mean of the last three below 0.85 of the first three)?  A
 * quasi-periodic section turns on a closed curve: its differences do not
 * shrink, and its linear fit's limit (the curve's centre) is no state of
 * the response. */
static int shrinking(steady_protocol *s, int q, double *mu)
{
    enum { M = STEADY_P + 1 };
    double first = 0, last = 0;
    for (int i = 0; i < 3; i++) {
        first += qdiff(s, (long)(M - 1 - i) * q, q);
        last += qdiff(s, (long)i * q, q);
    }
    /* the decay per q sections, from the first three to the last three */
    *mu = first > 0 ? pow(last / first, 1.0 / (M - 3)) : 1;
    return last < 0.85 * first;
}

/* Back to the history at the first extrapolation, for good. */
static steady_action revert(steady_protocol *s)
{
    memcpy(s->X, s->X0, sizeof(double) * (size_t)s->cap * s->N);
    memcpy(s->pp, s->pp0, sizeof(double) * (size_t)s->cap);
    s->seen = s->seen0;
    s->done_sections = s->done0;
    s->jumped = 0;
    s->hold = 0;
    s->failed = 1;
    return STEADY_REVERT;
}

steady_action steady_transient(steady_protocol *s, const rotor_integrator *it, double *x_out,
                               double *v_out)
{
    push(s, rotor_integrator_x(it), rotor_integrator_v(it));
    s->since_jump++;
    s->done_sections++;
    int found = 0;
    for (int q = 1; q <= STEADY_QMAX && !found; q++)
        if (repeats(s, q, STEADY_EPS, 1))
            found = q;
    if (s->jumped && s->since_jump > s->q_jump) {
        /* the extrapolation on trial: it must cut the q-difference
         * threefold two periods on, and the difference must not grow again
         * (a state near an unstable orbit repeats for a while, then
         * leaves); else the run goes back to where it was */
        int q = s->q_jump;
        double d = node_qdiff(s, 0, q), env = d;
        /* the envelope: the largest over the last four sections */
        for (long j = 1; j < 4 && j + q < s->seen; j++)
            env = fmax(env, node_qdiff(s, j, q));
        if (s->since_jump >= q + 4)
            s->dmin = s->since_jump == q + 4 || env < s->dmin ? env : s->dmin;
        /* and a run that touched must stay in full contact (below) */
        if ((s->touched && s->in_contact == 0) ||
            (s->since_jump == 2L * q + 1 && !(d < 0.3 * s->dq_jump)) ||
            (s->since_jump > 4L * q + 4 && env > 10 * s->dmin &&
             env > STEADY_EPS * sec_p2p(s, 0)) ||
            (s->since_jump > STEADY_TRIAL && !(env < 0.3 * s->dq_jump)))
            return revert(s);
    }
    if (!found)
        s->hold = 0;
    if (found) {
        /* after an extrapolation test 1 must hold at STEADY_HOLD
         * consecutive sections */
        if (!s->jumped || ++s->hold >= STEADY_HOLD) {
            s->q = found;
            s->recorded = 0;
            s->record_ok = 1;
            return STEADY_DONE;
        }
        return STEADY_CONTINUE;
    }
    /* once a rub has touched, only in full contact and for period 1: a
     * window across a contact's beginning or end is no smooth iteration,
     * and a run that has touched its stator and moves free again may be on
     * its way to a rubbing attractor that coexists with the free orbit it
     * seems to approach (pitch G = 0, 1950 rad/s: a free period-1 orbit
     * the extrapolation lands on, and the chaotic rubbing motion the fixed
     * protocol ends on); and a chaotic full rub whose sections nearly
     * repeat every two has a period-2 orbit nearby that the fixed run
     * never settles on (G = 7, 2750 rad/s: an extrapolation for period 2
     * lands on it) */
    if (s->jumps >= STEADY_MAX_JUMPS || s->failed)
        return STEADY_CONTINUE;
    for (int q = 1; q <= STEADY_QX; q++) {
        long need = (long)(STEADY_P + 2) * q + 1;
        if (s->seen < need + 1)
            break;
        if (s->touched && (q > 1 || s->in_contact < need + 1))
            break;   /* the window: the samples and the difference before them */
        /* q must be the response's period: its differences well below
         * those of every shorter period */
        double dq = qdiff(s, 0, q);
        int shorter = 1;
        for (int q2 = 1; q2 < q && shorter; q2++)
            shorter = dq < 0.3 * qdiff(s, 0, q2);
        double mu;
        if (!shorter || !shrinking(s, q, &mu))
            continue;
        /* extrapolate only what the fixed protocol's transient would have
         * decayed by the cap: where a response converges more slowly (a
         * multiplier near the unit circle, by a bifurcation), the fixed
         * protocol records it still converging, and so does this one */
        if (!(dq * pow(mu, (double)(s->cap_sections - s->done_sections) / q) <=
              STEADY_EPS * sec_p2p(s, 0)))
            continue;
        int rr = rre(s, q, x_out);
        if (rr != 0 && s->n_drift > 0 && s->seen >= (long)(STEADY_P + 2 + 2 * s->n_drift) * q + 1 &&
            !(s->touched && s->in_contact < (long)(STEADY_P + 2 + 2 * s->n_drift) * q + 1))
            rr = rre_drift(s, q, x_out);
        if (rr != 0)
            break;
        /* a modest step from where the sequence stands */
        const double *last = sec_state(s, 0);
        double step = 0;
        for (int k = 0; k < s->N; k++)
            step = fmax(step, fabs(x_out[k] - last[k]));
        if (!(step <= 20 * dq))
            break;
        for (int k = 0; k < s->n; k++)
            v_out[k] = x_out[s->n + k] / s->vscale;
        if (!s->jumped) {
            memcpy(s->X0, s->X, sizeof(double) * (size_t)s->cap * s->N);
            memcpy(s->pp0, s->pp, sizeof(double) * (size_t)s->cap);
            s->seen0 = s->seen;
            s->done0 = s->done_sections;
            s->jumped = 1;
        }
        s->jumps++;
        s->dq_jump = node_qdiff(s, 0, q);
        s->q_jump = q;
        s->since_jump = 0;
        s->hold = 0;
        /* a fresh sequence: the samples before the jump are of another
         * trajectory */
        s->seen = 0;
        return STEADY_JUMP;
    }
    return STEADY_CONTINUE;
}

int steady_record(steady_protocol *s, const double *x, const double *v)
{
    push(s, x, v);
    s->recorded++;
    if (s->q < 1 || !repeats(s, s->q, STEADY_RECORD_EPS, 0))
        s->record_ok = 0;
    int R = 4 * s->q > 8 ? 4 * s->q : 8;
    return s->record_ok && s->recorded >= R;
}

int steady_period(const steady_protocol *s) { return s->q; }
int steady_jumps(const steady_protocol *s) { return s->jumps; }
