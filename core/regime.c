/* core/regime.c - labels for once-per-revolution (Poincare) samples.
 *
 * The rule (docs/model.md, "Regime labels"):
 *  1. tol = max(1e-3 x p2p, 1e-12 m) with p2p the DOF's peak-to-peak over
 *     the whole record; distinct values = 1 + sorted gaps > tol
 *     (MODEL.md s10).  One distinct value: period-1.
 *  2. The smallest q in 2..32 (and <= n/4) with |p[k+q] - p[k]| <= tol for
 *     every k: period-q.
 *  3. Otherwise the samples are embedded as points (p[k], p[k+1]) and two
 *     things are measured: the mean divergence rate of nearest neighbours
 *     over 3 iterates, lambda (a largest-Lyapunov estimate in the manner of
 *     Rosenstein et al.), and whether the points surround their centroid
 *     as a closed curve does (largest angular gap below 90 degrees).
 *     lambda > 0.1 per revolution: chaotic (nearby states separate, as on
 *     the Henon attractor, lambda ~ 0.4); lambda <= 0.1 and a closed
 *     curve: quasi-periodic (a circle rotation keeps neighbours together);
 *     anything else, e.g. a drift that has not settled: unresolved.
 * Pure functions, thread-safe. */
#include "core/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_PERIOD 32
#define LYAP_HORIZON 3
#define LYAP_CHAOS 0.1

const char *rotor_regime_name(rotor_regime r)
{
    switch (r) {
    case ROTOR_REGIME_PERIOD_1: return "period-1";
    case ROTOR_REGIME_PERIOD_N: return "period-n";
    case ROTOR_REGIME_QUASI_PERIODIC: return "quasi-periodic";
    case ROTOR_REGIME_CHAOTIC: return "chaotic";
    case ROTOR_REGIME_UNRESOLVED: return "unresolved";
    }
    return "unresolved";
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y ? 1 : 0;
}

int rotor_distinct_count(const double *p, int n, double tol)
{
    if (n <= 0)
        return 0;
    double *s = malloc(sizeof *s * (size_t)n);
    if (!s)
        return -1;
    memcpy(s, p, sizeof *s * (size_t)n);
    qsort(s, (size_t)n, sizeof *s, cmp_double);
    int c = 1;
    for (int i = 1; i < n; i++)
        if (s[i] - s[i - 1] > tol)
            c++;
    free(s);
    return c;
}

static int recurrence_period(const double *p, int n, double tol)
{
    for (int q = 2; q <= MAX_PERIOD && q <= n / 4; q++) {
        int ok = 1;
        for (int k = 0; k + q < n && ok; k++)
            ok = fabs(p[k + q] - p[k]) <= tol;
        if (ok)
            return q;
    }
    return 0;
}

/* Mean log divergence per iterate of nearest neighbours in the delay
 * embedding (p[k], p[k+1]). */
static double divergence_rate(const double *p, int n)
{
    int m = n - 1 - LYAP_HORIZON;   /* points that have a future of LYAP_HORIZON */
    double sum = 0;
    int cnt = 0;
    for (int k = 0; k < m; k++) {
        int best = -1;
        double bd = INFINITY;
        for (int j = 0; j < m; j++) {
            if (j == k)
                continue;
            double dx = p[j] - p[k], dy = p[j + 1] - p[k + 1];
            double d = dx * dx + dy * dy;
            if (d > 0 && d < bd) {
                bd = d;
                best = j;
            }
        }
        if (best < 0)
            continue;
        double dx = p[best + LYAP_HORIZON] - p[k + LYAP_HORIZON];
        double dy = p[best + LYAP_HORIZON + 1] - p[k + LYAP_HORIZON + 1];
        double dh = dx * dx + dy * dy;
        if (!(dh > 0))
            continue;
        sum += 0.5 * log(dh / bd) / LYAP_HORIZON;
        cnt++;
    }
    return cnt > 0 ? sum / cnt : 0;
}

/* Do the embedded points surround their centroid (largest angular gap
 * below 90 degrees)? */
static int closed_curve(const double *p, int n)
{
    int m = n - 1;
    double cx = 0, cy = 0;
    for (int k = 0; k < m; k++) {
        cx += p[k];
        cy += p[k + 1];
    }
    cx /= m;
    cy /= m;
    double *ang = malloc(sizeof *ang * (size_t)m);
    if (!ang)
        return 0;
    for (int k = 0; k < m; k++)
        ang[k] = atan2(p[k + 1] - cy, p[k] - cx);
    qsort(ang, (size_t)m, sizeof *ang, cmp_double);
    double gap = ang[0] + 2 * M_PI - ang[m - 1];
    for (int k = 1; k < m; k++)
        gap = fmax(gap, ang[k] - ang[k - 1]);
    free(ang);
    return gap < M_PI / 2;
}

rotor_regime rotor_regime_classify(const double *p, int n, double p2p, int *period)
{
    *period = 0;
    if (n < 8)
        return ROTOR_REGIME_UNRESOLVED;
    double tol = fmax(1e-3 * p2p, 1e-12);
    int d = rotor_distinct_count(p, n, tol);
    if (d == 1) {
        *period = 1;
        return ROTOR_REGIME_PERIOD_1;
    }
    int q = recurrence_period(p, n, tol);
    if (q > 0) {
        *period = q;
        return ROTOR_REGIME_PERIOD_N;
    }
    double lambda = divergence_rate(p, n);
    if (lambda > LYAP_CHAOS)
        return ROTOR_REGIME_CHAOTIC;
    if (closed_curve(p, n))
        return ROTOR_REGIME_QUASI_PERIODIC;
    return ROTOR_REGIME_UNRESOLVED;
}
