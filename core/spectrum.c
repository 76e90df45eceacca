/* core/spectrum.c - single-sided amplitude spectra with FFTW3 (docs/model.md s10).
 *
 * Thread safety: FFTW's planner is not thread-safe, fftw_execute_dft_r2c is.
 * Plans are made once per size under a mutex and kept in a small cache;
 * each call brings its own arrays (fftw_malloc'd, so their alignment
 * matches the plan's). */
#include "core/internal.h"

#include <fftw3.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define PLAN_CACHE 16

static pthread_mutex_t plan_lock = PTHREAD_MUTEX_INITIALIZER;
static struct {
    int n;
    fftw_plan plan;
} plans[PLAN_CACHE];
static int n_plans;

/* The cached plan for size n; when the cache is full a plan of the
 * caller's own (*owned = 1) that it destroys with plan_release. */
static fftw_plan plan_for(int n, double *in, fftw_complex *out, int *owned)
{
    *owned = 0;
    fftw_plan p = NULL;
    pthread_mutex_lock(&plan_lock);
    for (int i = 0; i < n_plans; i++)
        if (plans[i].n == n) {
            p = plans[i].plan;
            break;
        }
    if (!p) {
        p = fftw_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
        if (p && n_plans < PLAN_CACHE) {
            plans[n_plans].n = n;
            plans[n_plans].plan = p;
            n_plans++;
        } else if (p) {
            *owned = 1;
        }
    }
    pthread_mutex_unlock(&plan_lock);
    return p;
}

static void plan_release(fftw_plan p)
{
    pthread_mutex_lock(&plan_lock);
    fftw_destroy_plan(p);
    pthread_mutex_unlock(&plan_lock);
}

void rotor_spectrum_cleanup(void)
{
    pthread_mutex_lock(&plan_lock);
    for (int i = 0; i < n_plans; i++)
        fftw_destroy_plan(plans[i].plan);
    n_plans = 0;
    fftw_cleanup();
    pthread_mutex_unlock(&plan_lock);
}

void rotor_spectrum_free(rotor_spectrum *s)
{
    if (!s)
        return;
    free(s->amp);
    s->amp = NULL;
}

static int peak_cmp(const void *a, const void *b)
{
    double x = ((const rotor_peak *)a)->amp, y = ((const rotor_peak *)b)->amp;
    return x < y ? 1 : x > y ? -1 : 0;
}

rotor_status rotor_spectrum_compute(const double *signal, int n, double dt, double speed,
                                    rotor_spectrum *out, rotor_error *err)
{
    memset(out, 0, sizeof *out);
    if (n < 4 || !(dt > 0))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_spectrum_compute", "need n >= 4 samples");
    int nb = n / 2 + 1;
    double *in = fftw_malloc(sizeof(double) * (size_t)n);
    fftw_complex *X = fftw_malloc(sizeof(fftw_complex) * (size_t)nb);
    out->amp = malloc(sizeof(double) * (size_t)nb);
    rotor_status st = ROTOR_OK;
    if (!in || !X || !out->amp) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_spectrum_compute", "out of memory");
        goto done;
    }
    double mean = 0;
    for (int i = 0; i < n; i++)
        mean += signal[i];
    mean /= n;
    double wsum = 0;
    for (int i = 0; i < n; i++) {
        double w = 0.5 * (1 - cos(2 * M_PI * i / n));   /* periodic Hann */
        in[i] = w * (signal[i] - mean);
        wsum += w;
    }
    int owned;
    fftw_plan p = plan_for(n, in, X, &owned);
    if (!p) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_spectrum_compute", "no FFTW plan for n = %d", n);
        goto done;
    }
    fftw_execute_dft_r2c(p, in, X);
    if (owned)
        plan_release(p);
    for (int k = 0; k < nb; k++)
        out->amp[k] = 2 * hypot(X[k][0], X[k][1]) / wsum;
    out->n_bins = nb;
    out->df_hz = 1 / (n * dt);
    out->f_rot_hz = speed / (2 * M_PI);
    /* peaks: k in 1 .. N/2-1 with A[k] > A[k-1], A[k] >= A[k+1], at least
     * 1e-3 of the largest such peak, the 10 largest */
    rotor_peak *all = NULL;
    int n_all = 0;
    double top = 0;
    for (int k = 1; k + 1 < nb && k <= n / 2 - 1; k++)
        if (out->amp[k] > out->amp[k - 1] && out->amp[k] >= out->amp[k + 1]) {
            n_all++;
            top = fmax(top, out->amp[k]);
        }
    if (n_all > 0) {
        all = malloc(sizeof *all * (size_t)n_all);
        if (!all) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_spectrum_compute", "out of memory");
            goto done;
        }
        int j = 0;
        const double bin = out->f_rot_hz > 0 ? out->df_hz / out->f_rot_hz : 0;
        for (int k = 1; k + 1 < nb && k <= n / 2 - 1; k++)
            if (out->amp[k] > out->amp[k - 1] && out->amp[k] >= out->amp[k + 1] &&
                out->amp[k] >= 1e-3 * top) {
                double f = k * out->df_hz;
                all[j++] = (rotor_peak){.order = rotor_spectrum_bin_order(bin, k),
                                        .freq_hz = f, .amp = out->amp[k]};
            }
        qsort(all, (size_t)j, sizeof *all, peak_cmp);
        out->n_peaks = j < ROTOR_MAX_PEAKS ? j : ROTOR_MAX_PEAKS;
        memcpy(out->peaks, all, sizeof *all * (size_t)out->n_peaks);
        free(all);
    }
done:
    fftw_free(in);
    fftw_free(X);
    if (st != ROTOR_OK)
        rotor_spectrum_free(out);
    return st;
}

double rotor_spectrum_bin_order(double bin_order, int k)
{
    if (!(bin_order > 0))
        return 0;
    double R = 1 / bin_order, r = nearbyint(R);
    if (r >= 1 && fabs(R - r) <= 1e-9 * r)
        return k / r;
    return k * bin_order;
}
