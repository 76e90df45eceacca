/* What is read off runs (issue 3 tests 1-6, issue 2 test 3): spectra,
 * regime labels, Campbell diagrams, and sweeps on several threads. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "core/internal.h"
#include "tests/unit/fixtures.h"

#include <complex.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

/* Test 1: orders 0.8, 1 and 2 on bins (160 revolutions): amplitudes back
 * within 1% and orders within one bin. */
static void test_spectrum_reads_back_synthetic_sines(void **state)
{
    (void)state;
    double W = 2400, spr = 64, revs = 160;
    int n = (int)(spr * revs);
    double dt = 2 * M_PI / (W * spr), A[3] = {3e-6, 1e-5, 2e-6}, ord[3] = {0.8, 1, 2};
    double *x = malloc(sizeof *x * n);
    for (int k = 0; k < n; k++) {
        double t = k * dt;
        x[k] = 5e-5 + A[0] * sin(0.8 * W * t) + A[1] * cos(W * t + 0.3) + A[2] * sin(2 * W * t + 1);
    }
    rotor_spectrum sp;
    rotor_error err;
    assert_int_equal(rotor_spectrum_compute(x, n, dt, W, &sp, &err), ROTOR_OK);
    assert_true(sp.n_peaks >= 3);
    /* peaks come largest first: 1, 0.8, 2 */
    const int want[3] = {1, 0, 2};
    for (int i = 0; i < 3; i++) {
        int j = want[i];
        print_message("measured: order %.3f amplitude error %.2e\n", ord[j],
                      fabs(sp.peaks[i].amp - A[j]) / A[j]);
        if (fabs(sp.peaks[i].order - ord[j]) > 1 / revs ||
            fabs(sp.peaks[i].amp - A[j]) > 0.01 * A[j])
            fail_msg("peak %d: order %.4f amp %.4g, expected %.4f %.4g", i, sp.peaks[i].order,
                     sp.peaks[i].amp, ord[j], A[j]);
        assert_true(fabs(sp.peaks[i].freq_hz - ord[j] * W / (2 * M_PI)) <= sp.df_hz);
    }
    assert_true(sp.peaks[3 < sp.n_peaks ? 3 : 2].amp <= A[2]);
    /* whole orders are whole numbers (the record is 160 revolutions, the
     * bin spacing 1/160 only up to rounding): exactly 1 and 2, 0.8 = 128/160 */
    assert_true(sp.peaks[0].order == 1.0 && sp.peaks[2].order == 2.0);
    assert_true(sp.peaks[1].order == 128.0 / 160.0);
    assert_true(rotor_spectrum_bin_order(1.0 / 160 * (1 + 1e-15), 160) == 1.0);
    assert_true(rotor_spectrum_bin_order(0.3, 2) == 0.6);   /* not 1/R: k bin */
    rotor_spectrum_free(&sp);
    free(x);
}

/* Test 2: a linear unbalance run on isotropic bearings whirls in a circle:
 * one peak at order 1 whose amplitude is the orbit's semi-axis (1%). */
static void test_linear_unbalance_single_peak(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    m.g = 0;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    rotor_response out;
    rotor_error err;
    assert_int_equal(rotor_response_run(s, &r, NULL, &out, NULL, NULL, NULL, &err), ROTOR_OK);
    rotor_spectrum sp;
    assert_int_equal(rotor_spectrum_compute(out.x[0], out.n_samples, out.dt, 2400, &sp, &err),
                     ROTOR_OK);
    double lo = INFINITY, hi = -INFINITY;
    for (int k = 0; k < out.n_samples; k++) {
        lo = fmin(lo, out.x[0][k]);
        hi = fmax(hi, out.x[0][k]);
    }
    double semi = (hi - lo) / 2;
    assert_true(fabs(sp.peaks[0].order - 1) < 1e-9);
    print_message("measured: 1x amplitude vs semi-axis error %.2e\n",
                  fabs(sp.peaks[0].amp - semi) / semi);
    if (fabs(sp.peaks[0].amp - semi) > 0.01 * semi)
        fail_msg("1x amplitude %.6g, semi-axis %.6g", sp.peaks[0].amp, semi);
    for (int i = 1; i < sp.n_peaks; i++)
        assert_true(sp.peaks[i].amp < 0.01 * sp.peaks[0].amp);
    rotor_spectrum_free(&sp);
    rotor_response_free(&out);
    rotor_system_free(s);
}

static double spread(const double *p, int n)
{
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++) {
        lo = fmin(lo, p[i]);
        hi = fmax(hi, p[i]);
    }
    return hi - lo;
}

/* Test 3: synthetic Poincare sets get their labels. */
static void test_regime_labels_synthetic(void **state)
{
    (void)state;
    enum { N = 128 };
    double p[N];
    int period;
    /* a fixed point drifting by nanometres, as the varying compliance
     * makes a period-1 response do; the record's p2p is 20 um */
    for (int k = 0; k < N; k++)
        p[k] = 1e-5 + 2e-9 * sin(5.0125 * k);
    assert_int_equal(rotor_regime_classify(p, N, 2e-5, &period), ROTOR_REGIME_PERIOD_1);
    assert_int_equal(period, 1);
    /* a period-3 cycle */
    const double c3[3] = {1e-5, -4e-6, 7e-6};
    for (int k = 0; k < N; k++)
        p[k] = c3[k % 3];
    assert_int_equal(rotor_regime_classify(p, N, 2e-5, &period), ROTOR_REGIME_PERIOD_N);
    assert_int_equal(period, 3);
    /* points on an ellipse: an irrational rotation */
    double rho = (sqrt(5) - 1) / 2;
    for (int k = 0; k < N; k++)
        p[k] = 1e-5 * cos(2 * M_PI * rho * k + 0.4);
    assert_int_equal(rotor_regime_classify(p, N, 2e-5, &period), ROTOR_REGIME_QUASI_PERIODIC);
    assert_int_equal(period, 0);
    /* the Henon attractor (a = 1.4, b = 0.3), scaled to micrometres */
    double x = 0.1, y = 0.1;
    for (int k = 0; k < 1000 + N; k++) {
        double xn = 1 - 1.4 * x * x + y;
        y = 0.3 * x;
        x = xn;
        if (k >= 1000)
            p[k - 1000] = 1e-5 * x;
    }
    assert_int_equal(rotor_regime_classify(p, N, spread(p, N), &period), ROTOR_REGIME_CHAOTIC);
    /* a torus broken into 5 islands: a period-5 cycle whose points turn on
     * small closed curves of their own size and phase */
    const double c5[5] = {1e-5, -6e-6, 4e-6, -1e-6, 8e-6}, sz[5] = {4e-7, 1e-7, 2e-7, 6e-8, 3e-7};
    for (int k = 0; k < N; k++)
        p[k] = c5[k % 5] + sz[k % 5] * cos(2 * M_PI * rho * k + 0.7 * (k % 5));
    assert_int_equal(rotor_regime_classify(p, N, 2e-5, &period), ROTOR_REGIME_QUASI_PERIODIC);
    /* a drift that has not settled */
    for (int k = 0; k < N; k++)
        p[k] = 1e-7 * k;
    assert_int_equal(rotor_regime_classify(p, N, spread(p, N), &period), ROTOR_REGIME_UNRESOLVED);
}

static void test_distinct_count_rule(void **state)
{
    (void)state;
    double p[6] = {1.0, 1.0005, 3, 3.002, 2, 1.0009};
    assert_int_equal(rotor_distinct_count(p, 6, 1e-3), 4);   /* {1..1.0009}, 2, 3, 3.002 */
    assert_int_equal(rotor_distinct_count(p, 6, 0.01), 3);
}

/* Test 4: the paper preset without rub and maneuver at 1000 rad/s, well
 * between the first two critical speeds, is period-1. */
static void test_paper_no_rub_is_period_1(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 1000, &r);
    rotor_response out;
    rotor_error err;
    assert_int_equal(rotor_response_run(s, &r, NULL, &out, NULL, NULL, NULL, &err), ROTOR_OK);
    int dof = rotor_dof_node(s, 0, 2) + 1;
    double *p = malloc(sizeof *p * out.n_poincare);
    for (int k = 0; k < out.n_poincare; k++)
        p[k] = out.poincare[(size_t)k * out.dof + dof];
    int period;
    rotor_regime reg = rotor_regime_classify(p, out.n_poincare, spread(out.y[0], out.n_samples),
                                             &period);
    assert_string_equal(rotor_regime_name(reg), "period-1");
    free(p);
    rotor_response_free(&out);
    rotor_system_free(s);
}

static rotor_status set_speed(void *ctx, double v, rotor_point *p, rotor_error *err)
{
    (void)ctx;
    (void)err;
    p->run.speed = v;
    return ROTOR_OK;
}

/* A finished sweep of n speeds from..to of the model's default run. */
static rotor_sweep *speed_sweep(const rotor_model *m, const rotor_sweep_config *cfg, double from,
                                double to, int n)
{
    rotor_point base;
    base.model = *m;
    rotor_system *s = make(m);
    rotor_run_defaults(s, 1000, &base.run);
    rotor_system_free(s);
    double *v = malloc(sizeof *v * n);
    for (int i = 0; i < n; i++)
        v[i] = from + (to - from) * i / (n - 1);
    rotor_sweep *sw;
    rotor_error err;
    assert_int_equal(rotor_sweep_create(cfg, &base, v, n, set_speed, NULL, &sw, &err), ROTOR_OK);
    for (int i = 0; i < n; i++)
        assert_int_equal(rotor_sweep_run_task(sw, i, NULL, &err), ROTOR_OK);
    free(v);
    return sw;
}

static rotor_sweep *campbell_sweep_refined(const rotor_model *m, double from, double to, int n,
                                           int refine_evals)
{
    rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_CAMPBELL, .max_modes = 8,
                              .refine_evals = refine_evals};
    return speed_sweep(m, &cfg, from, to, n);
}

static rotor_sweep *campbell_sweep(const rotor_model *m, double from, double to, int n)
{
    return campbell_sweep_refined(m, from, to, n, 0);
}

/* Test 5a: at zero speed and without damping the Campbell frequencies are
 * the modal ones (isotropic bearings, so the modal problem is the same). */
static void test_campbell_at_rest_equals_modal(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    m.damping = ROTOR_DAMPING_ALPHA_BETA;
    m.alpha = m.beta = 0;
    rotor_system *s = make(&m);
    const double *f;
    int nf = rotor_system_natural_frequencies(s, &f);
    rotor_campbell_mode modes[16];
    int nm;
    rotor_error err;
    assert_int_equal(rotor_campbell_point(s, 0, NULL, ROTOR_LINEARISE_REST,
                                          16, ROTOR_CAMPBELL_MAX_ZETA,
                                          modes, NULL, &nm, &err), ROTOR_OK);
    assert_true(nm >= 8 && nf >= 4);
    for (int i = 0; i < 4; i++) {
        /* each modal frequency is an x/y twin pair in the Campbell list */
        for (int t = 0; t < 2; t++)
            if (fabs(modes[2 * i + t].freq - f[i]) > 1e-6 * f[i])
                fail_msg("mode %d: Campbell %.8g, modal %.8g", i, modes[2 * i + t].freq, f[i]);
    }
    rotor_system_free(s);
}

/* Test 5b and issue 2 test 3: forward branches rise, backward branches
 * fall with speed. */
static void test_campbell_forward_rises_backward_falls(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    rotor_sweep *sw = campbell_sweep(&m, 0, 3000, 31);
    rotor_campbell c;
    rotor_error err;
    assert_int_equal(rotor_campbell_track(sw, &c, &err), ROTOR_OK);
    int nf = 0, nb = 0;
    for (int b = 0; b < c.n_branches; b++) {
        double f0 = c.freq[(size_t)b * c.n_speeds + 1], f1 = c.freq[(size_t)b * c.n_speeds + 30];
        if (isnan(f0) || isnan(f1))
            continue;
        if (c.forward[b]) {
            nf++;
            if (!(f1 > f0))
                fail_msg("forward branch %d falls: %.6g -> %.6g", b, f0, f1);
        } else {
            nb++;
            if (!(f1 < f0))
                fail_msg("backward branch %d rises: %.6g -> %.6g", b, f0, f1);
        }
    }
    assert_true(nf >= 2 && nb >= 2);
    rotor_campbell_free(&c);
    rotor_sweep_free(sw);
}

/* Issue 2 test 3: a disk at mid-span tilts alone in the conical mode, so
 * the forward/backward split is the rigid-disk I_p W / I_d (1%). */
static void test_gyroscopic_split_rigid_disk_limit(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_empty(&m);
    rotor_element els[4];
    for (int i = 0; i < 4; i++)
        els[i] = (rotor_element){.L = 0.1, .R = 0.01};
    /* a nearly massless shaft */
    rotor_model_add_shaft(&m, "shaft", 2.07e11, 1, 0, 1, els, 4);
    m.n_disks = 1;
    m.disks[0] = (rotor_disk){.name = "disk1", .node = 3, .m = 10, .Id = 0.05, .Ip = 0.08};
    m.n_bearings = 2;
    for (int b = 0; b < 2; b++)
        m.bearings[b] = (rotor_bearing){.node = b == 0 ? 1 : 5, .type = ROTOR_BEARING_LINEAR,
                                        .outer_shaft = -1, .kxx = 1e12, .kyy = 1e12};
    m.damping = ROTOR_DAMPING_ALPHA_BETA;
    m.g = 0;
    rotor_system *s = make(&m);
    double W = 500;
    rotor_campbell_mode modes[8];
    int nm;
    rotor_error err;
    assert_int_equal(rotor_campbell_point(s, W, NULL, ROTOR_LINEARISE_REST,
                                          8, ROTOR_CAMPBELL_MAX_ZETA,
                                          modes, NULL, &nm, &err), ROTOR_OK);
    /* modes: translation pair (no gyroscopic effect), then the conical
     * backward and forward modes */
    assert_true(nm >= 4);
    double tr = modes[0].freq;
    assert_true(fabs(modes[1].freq - tr) < 1e-6 * tr);
    double wb = modes[2].freq, wf = modes[3].freq;
    assert_true(modes[2].whirl < 0 && modes[3].whirl > 0);
    double split = wf - wb, expect = 0.08 * W / 0.05;
    print_message("measured: gyroscopic split %.4f rad/s vs rigid disk %.4f (error %.2e)\n", split,
                  expect, fabs(split - expect) / expect);
    if (fabs(split - expect) > 0.01 * expect)
        fail_msg("split %.6g rad/s, rigid-disk limit %.6g rad/s", split, expect);
    rotor_system_free(s);
}

/* A rigid rotor (a stiff shaft, a disk at mid-span, two equal linear
 * bearings k, c at its ends) translates in its cylindrical mode as one mass
 * M: with the bearings' cross-coupled stiffness kxy = q = -kyx and damping
 * cxy = d = -cyx, z = x + iy obeys M z'' + 2(c - i d) z' + 2(k - i q) z = 0
 * (the force on the shaft is -K x - C v, row x = [kxx kxy]).  Forward
 * whirl is the root with Im > 0, backward the conjugate of the one with
 * Im < 0.  q > 0 feeds the forward mode (zero damping at q = c w,
 * w^2 = 2k/M), d > 0 stiffens it; transposing a cross term swaps the two
 * whirls, and this test fails. */
/* The rigid rotor of the tests below (its bearings left to the caller);
 * returns its mass M. */
static double rigid_rotor(rotor_model *m)
{
    const double rho = 7850, R = 0.03, L = 0.1, md = 20;
    rotor_model_empty(m);
    rotor_element els[4];
    for (int i = 0; i < 4; i++)
        els[i] = (rotor_element){.L = L, .R = R};
    /* 1e4 times steel's E: the shaft is 5e5 times stiffer than the bearings
     * (the frequencies 1e-6 below the rigid limit) */
    rotor_model_add_shaft(m, "shaft", 2.07e15, rho, 0, 1, els, 4);
    m->n_disks = 1;
    m->disks[0] = (rotor_disk){.name = "disk1", .node = 3, .m = md, .Id = 0.1, .Ip = 0.2};
    m->n_bearings = 2;
    m->damping = ROTOR_DAMPING_ALPHA_BETA;
    m->g = 0;
    return md + rho * M_PI * R * R * 4 * L;
}

static void test_cross_coupled_bearing_whirl_and_threshold(void **state)
{
    (void)state;
    const double k = 1e6, c = 200;
    rotor_model m;
    double M = rigid_rotor(&m), w = sqrt(2 * k / M);
    const double qs[] = {0.25, 0.5, 1, 1.5};
    for (int t = 0; t < 5; t++) {
        /* t = 4: cross damping alone, d = 0.25 c */
        double q = t < 4 ? qs[t] * c * w : 0, d = t < 4 ? 0 : 0.25 * c;
        for (int b = 0; b < 2; b++)
            m.bearings[b] = (rotor_bearing){.node = b == 0 ? 1 : 5,
                                            .type = ROTOR_BEARING_LINEAR, .outer_shaft = -1,
                                            .kxx = k, .kyy = k, .kxy = q, .kyx = -q,
                                            .cxx = c, .cyy = c, .cxy = d, .cyx = -d};
        rotor_system *s = make(&m);
        rotor_campbell_mode modes[8];
        int nm;
        rotor_error err;
        assert_int_equal(rotor_campbell_point(s, 0, NULL, ROTOR_LINEARISE_REST,
                                              8, ROTOR_CAMPBELL_MAX_ZETA,
                                              modes, NULL, &nm, &err), ROTOR_OK);
        /* the analytic roots of the forward factor */
        double complex b2 = 2 * (c - I * d), c0 = 2 * (k - I * q);
        double complex disc = csqrt(b2 * b2 - 4 * M * c0);
        double complex r1 = (-b2 + disc) / (2 * M), r2 = (-b2 - disc) / (2 * M);
        double complex lf = cimag(r1) > 0 ? r1 : r2, lb = conj(cimag(r1) > 0 ? r2 : r1);
        const rotor_campbell_mode *fw = NULL, *bw = NULL;
        for (int i = 0; i < nm; i++) {
            if (fabs(modes[i].freq - w) > 0.2 * w)
                continue;   /* the conical pair is at 2.3 w */
            if (modes[i].whirl > 0.5)
                fw = &modes[i];
            else if (modes[i].whirl < -0.5)
                bw = &modes[i];
        }
        if (!fw || !bw)
            fail_msg("case %d: no forward/backward cylindrical pair near %.6g rad/s", t, w);
        double zf = -creal(lf) / cabs(lf), zb = -creal(lb) / cabs(lb);
        print_message("measured: cross-coupled case %d: forward %.6f rad/s zeta %.3e "
                      "(analytic %.6f, %.3e), backward %.6f zeta %.3e (%.6f, %.3e)\n",
                      t, fw->freq, fw->zeta, cimag(lf), zf, bw->freq, bw->zeta, cimag(lb), zb);
        if (fabs(fw->freq - cimag(lf)) > 5e-6 * w || fabs(fw->zeta - zf) > 5e-6 ||
            fabs(bw->freq - cimag(lb)) > 5e-6 * w || fabs(bw->zeta - zb) > 5e-6)
            fail_msg("case %d: forward %.8g rad/s zeta %.6g (analytic %.8g, %.6g), backward "
                     "%.8g zeta %.6g (%.8g, %.6g)", t, fw->freq, fw->zeta, cimag(lf), zf,
                     bw->freq, bw->zeta, cimag(lb), zb);
        /* the threshold: stable below, neutral at, unstable above c w */
        if (t == 1 && !(fw->zeta > 0 && fw->zeta < bw->zeta))
            fail_msg("q = c w / 2: the forward mode should be the less damped, still stable");
        if (t == 2 && fabs(fw->zeta) > 1e-6)
            fail_msg("q = c w: forward zeta %.3g, should be 0", fw->zeta);
        if (t == 3 && !(fw->zeta < 0))
            fail_msg("q = 1.5 c w: the forward mode should be unstable (zeta %.3g)", fw->zeta);
        if (t == 4 && !(fw->freq > bw->freq))
            fail_msg("d > 0 should stiffen the forward whirl");
        rotor_system_free(s);
    }
}

/* The stability thresholds of a Campbell diagram (rotor_campbell_track):
 * the rigid rotor above on bearings whose cross-coupled stiffness q = kxy
 * = -kyx is tabulated over speed, rising linearly from 0 to 1.6 c w at
 * 2000 rad/s and falling back to 0 at 4000.  The forward cylindrical mode
 * is undamped where q = c w: it loses its stability at 1250 rad/s and
 * regains it at 2750 (exactly, whatever the table's scale: w does not
 * depend on the speed).  On a 500 rad/s sweep the refined thresholds are
 * those speeds to 1e-5 (the shaft's flexibility, 1e-6 in w), and roots of
 * zeta = 0 to 1e-10; the linear interpolation is off by more (checked, so
 * the test fails without the root find).  A transposed cross term moves
 * the thresholds to the backward mode, and the test fails.  An undamped
 * rotor (zeta = 0 to rounding on every branch) has none: its rounding,
 * 4e-8 on this stiff shaft, is measured at each sign change (taking every
 * |zeta| above ROTOR_THRESHOLD_ZETA_FLOOR for a sign, it shows 6
 * thresholds, and the test fails). */
static rotor_sweep *threshold_sweep(double c, double q_peak, int refine_evals)
{
    rotor_model m;
    rigid_rotor(&m);
    const double speeds[3] = {0, 2000, 4000}, q[3] = {0, q_peak, 0};
    for (int b = 0; b < 2; b++) {
        rotor_bearing *br = &m.bearings[b];
        *br = (rotor_bearing){.node = b == 0 ? 1 : 5, .type = ROTOR_BEARING_LINEAR,
                              .outer_shaft = -1, .n_table = 3};
        for (int i = 0; i < 3; i++) {
            br->table_speed[i] = speeds[i];
            double v[8] = {1e6, q[i], -q[i], 1e6, c, 0, 0, c};
            for (int j = 0; j < 8; j++)
                br->table[j][i] = v[j];
        }
    }
    rotor_model_at_speed(&m, 0);
    rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_CAMPBELL, .max_modes = 8,
                              .refine_evals = refine_evals};
    return speed_sweep(&m, &cfg, 0, 3000, 7);
}

static void test_campbell_stability_thresholds(void **state)
{
    (void)state;
    const double k = 1e6, c = 200;
    rotor_model m;
    double w = sqrt(2 * k / rigid_rotor(&m));
    const double want[2] = {1250, 2750};
    rotor_sweep *fine = threshold_sweep(c, 1.6 * c * w, 512);
    rotor_sweep *lin = threshold_sweep(c, 1.6 * c * w, 0);
    rotor_campbell cf, cl;
    rotor_error err;
    assert_int_equal(rotor_campbell_track(fine, &cf, &err), ROTOR_OK);
    assert_int_equal(rotor_campbell_track(lin, &cl, &err), ROTOR_OK);
    if (cf.n_thresholds != 2 || cl.n_thresholds != 2)
        fail_msg("%d thresholds (%d interpolated), want 2", cf.n_thresholds, cl.n_thresholds);
    double worst = 0, worst_lin = 0, worst_zeta = 0;
    for (int i = 0; i < 2; i++) {
        const rotor_threshold *t = &cf.thresholds[i];
        if (!t->refined || cl.thresholds[i].refined)
            fail_msg("threshold %d: refined %d, interpolated %d", i, t->refined,
                     cl.thresholds[i].refined);
        if (!t->forward || t->unstable_above != (i == 0))
            fail_msg("threshold %d at %.6g: forward %d, unstable above %d", i, t->speed,
                     t->forward, t->unstable_above);
        if (fabs(t->freq - w) > 1e-5 * w)
            fail_msg("threshold %d: frequency %.8g, want w = %.8g", i, t->freq, w);
        worst = fmax(worst, fabs(t->speed - want[i]) / want[i]);
        worst_lin = fmax(worst_lin, fabs(cl.thresholds[i].speed - want[i]) / want[i]);
        /* a root: the eigenproblem at its speed has an undamped mode at w */
        rotor_campbell_mode modes[8];
        int nm;
        assert_int_equal(sweep_campbell_at(fine, t->speed, modes, NULL, &nm, &err), ROTOR_OK);
        double z = INFINITY;
        for (int j = 0; j < nm; j++)
            if (fabs(modes[j].freq - w) < 0.2 * w && modes[j].whirl > 0.5)
                z = fabs(modes[j].zeta);
        worst_zeta = fmax(worst_zeta, z);
    }
    print_message("measured: thresholds %.6f (loses), %.6f (regains) rad/s against 1250, 2750: "
                  "refined %.1e, interpolated %.1e; |zeta| there %.1e\n",
                  cf.thresholds[0].speed, cf.thresholds[1].speed, worst, worst_lin, worst_zeta);
    if (!(worst <= 5e-6) || !(worst_zeta <= 1e-6))
        fail_msg("refined thresholds %.3g off, |zeta| %.3g there", worst, worst_zeta);
    if (!(worst_lin > 2e-5))
        fail_msg("the interpolated thresholds are already within %.3g: the test cannot tell",
                 worst_lin);
    rotor_campbell_free(&cf);
    rotor_campbell_free(&cl);
    rotor_sweep_free(fine);
    rotor_sweep_free(lin);
    /* undamped, no cross-coupling: zeta is rounding only, no thresholds */
    rotor_sweep *und = threshold_sweep(0, 0, 512);
    assert_int_equal(rotor_campbell_track(und, &cf, &err), ROTOR_OK);
    double zmax = 0;
    for (int i = 0; i < cf.n_branches * cf.n_speeds; i++)
        if (!isnan(cf.zeta[i]))
            zmax = fmax(zmax, fabs(cf.zeta[i]));
    print_message("measured: undamped, |zeta| up to %.1e (rounding): %d thresholds\n", zmax,
                  cf.n_thresholds);
    if (cf.n_thresholds != 0)
        fail_msg("undamped rotor: %d thresholds (|zeta| up to %.3g)", cf.n_thresholds, zmax);
    rotor_campbell_free(&cf);
    rotor_sweep_free(und);
}

/* Test 5d: a refined crossing is a root of its definition, whatever the
 * sweep's step: at the crossing's speed W the eigenproblem has a root of
 * frequency W (to 1e-9), on a sweep 500 rad/s coarse where the linear
 * interpolation between speeds is off by more than 1e-5 (checked below, so
 * the test fails if the refinement is not done). */
static double nearest_root_error(const rotor_system *s, double W)
{
    rotor_campbell_mode modes[16];
    int nm;
    rotor_error err;
    assert_int_equal(rotor_campbell_point(s, W, NULL, ROTOR_LINEARISE_REST,
                                          16, ROTOR_CAMPBELL_MAX_ZETA, modes, NULL,
                                          &nm, &err),
                     ROTOR_OK);
    double best = INFINITY;
    for (int k = 0; k < nm; k++)
        best = fmin(best, fabs(modes[k].freq - W) / W);
    return best;
}

static void test_campbell_crossings_are_roots(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    rotor_system *s = make(&m);
    rotor_sweep *fine = campbell_sweep_refined(&m, 0, 3000, 7, 512);
    rotor_sweep *lin = campbell_sweep_refined(&m, 0, 3000, 7, 0);
    rotor_campbell c, l;
    rotor_error err;
    assert_int_equal(rotor_campbell_track(fine, &c, &err), ROTOR_OK);
    assert_int_equal(rotor_campbell_track(lin, &l, &err), ROTOR_OK);
    assert_int_equal(c.n_crossings, l.n_crossings);
    assert_true(c.n_crossings >= 2);
    double worst = 0, worst_lin = 0;
    int fw = 0, bw = 0;
    for (int i = 0; i < c.n_crossings; i++) {
        if (!c.crossings[i].refined)
            fail_msg("crossing %d at %.6g rad/s not refined", i, c.crossings[i].speed);
        if (l.crossings[i].refined)
            fail_msg("refine_evals 0 refined crossing %d", i);
        fw += c.crossings[i].forward;
        bw += !c.crossings[i].forward;
        worst = fmax(worst, nearest_root_error(s, c.crossings[i].speed));
        worst_lin = fmax(worst_lin, nearest_root_error(s, l.crossings[i].speed));
    }
    print_message("measured: %d crossings (%d forward, %d backward) on a 500 rad/s sweep: "
                  "refined within %.1e of a root, interpolated %.1e\n",
                  c.n_crossings, fw, bw, worst, worst_lin);
    assert_true(fw >= 1 && bw >= 1);
    if (!(worst <= 1e-9))
        fail_msg("a refined crossing is %.3g from a root", worst);
    if (!(worst_lin > 1e-5))
        fail_msg("the interpolated crossings are already within %.3g: the test cannot tell",
                 worst_lin);
    rotor_campbell_free(&c);
    rotor_campbell_free(&l);
    rotor_sweep_free(fine);
    rotor_sweep_free(lin);
    rotor_system_free(s);
}

/* Test 5c: the first forward critical speed of a linear-bearing rotor
 * matches the speed where the unbalance response peaks (fine sweep) within
 * 1%. */
static void test_critical_speed_matches_response_peak(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    rotor_sweep *sw = campbell_sweep(&m, 0, 3000, 61);
    rotor_campbell c;
    rotor_error err;
    assert_int_equal(rotor_campbell_track(sw, &c, &err), ROTOR_OK);
    assert_true(c.n_critical >= 1);
    rotor_system *s = make(&m);
    int n = s->n, d1 = rotor_dof_node(s, 0, 2);
    double *Xr = malloc(sizeof *Xr * n), *Xi = malloc(sizeof *Xi * n), peak = 0, amp = 0;
    for (double W = 100; W <= 1500; W += 0.25) {
        assert_int_equal(rotor_unbalance_response(s, NULL, ROTOR_LINEARISE_REST,
                                                  W, 1, Xr, Xi, &err), ROTOR_OK);
        double a = hypot(Xr[d1], Xi[d1]);
        if (a > amp) {
            amp = a;
            peak = W;
        }
    }
    print_message("measured: first critical %.2f rad/s, response peak %.2f rad/s (error %.2e)\n",
                  c.critical[0], peak, fabs(c.critical[0] - peak) / peak);
    if (fabs(c.critical[0] - peak) > 0.01 * peak)
        fail_msg("first critical %.6g rad/s, response peak %.6g rad/s", c.critical[0], peak);
    free(Xr);
    free(Xi);
    rotor_system_free(s);
    rotor_campbell_free(&c);
    rotor_sweep_free(sw);
}

static rotor_sweep *unbalance_sweep(const rotor_model *m, double from, double to, int n)
{
    rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_UNBALANCE};
    return speed_sweep(m, &cfg, from, to, n);
}

/* The first output node's major semi-axis at W, solved on its own. */
static double major_at(const rotor_system *s, double W)
{
    int n = s->n, o = rotor_dof_node(s, 0, 2);
    double *Xr = malloc(sizeof *Xr * n), *Xi = malloc(sizeof *Xi * n);
    rotor_error err;
    assert_int_equal(rotor_unbalance_response(s, NULL, ROTOR_LINEARISE_REST,
                                              W, 1, Xr, Xi, &err), ROTOR_OK);
    double ph[4] = {Xr[o], Xi[o], Xr[o + 1], Xi[o + 1]};
    free(Xr);
    free(Xi);
    return rotor_orbit_ellipse(ph, NULL, NULL);
}

/* Test 5e: API 617's separation margin by hand: below, above and inside
 * an operating range of 1000-1500 rad/s, the two caps (16% below, 26%
 * above), a critically damped resonance (AF < 2.5) passing even inside
 * the range, and no AF. */
static void test_separation_margin_by_hand(void **state)
{
    (void)state;
    const double range[2] = {1000, 1500};
    double sm, req;
    /* below, AF 5: 20% from 1000; 17 (1 - 1/3.5) = 12.142857% needed */
    assert_int_equal(rotor_separation_margin(800, 5, range, &sm, &req), 1);
    assert_true(fabs(sm - 20) < 1e-12 && fabs(req - 17 * (1 - 1 / 3.5)) < 1e-12);
    /* above, AF 5: 6.667% from 1500; 10 + 12.142857% needed */
    assert_int_equal(rotor_separation_margin(1600, 5, range, &sm, &req), 0);
    assert_true(fabs(sm - 100.0 / 15) < 1e-12 && fabs(req - (10 + 17 * (1 - 1 / 3.5))) < 1e-12);
    /* inside (nearer the low end), AF 3: -20% (the nearer edge's), 5.667% */
    assert_int_equal(rotor_separation_margin(1200, 3, range, &sm, &req), 0);
    assert_true(fabs(sm + 20) < 1e-12 && fabs(req - 17 * (1 - 1 / 1.5)) < 1e-12);
    assert_int_equal(rotor_separation_margin(1450, 3, range, &sm, &req), 0);
    assert_true(fabs(sm - 100 * (1450 - 1500) / 1500.0) < 1e-12 &&
                fabs(req - (10 + 17 * (1 - 1 / 1.5))) < 1e-12);
    /* the caps: 17 (1 - 1/28.5) = 16.40 -> 16; 26.40 -> 26 */
    rotor_separation_margin(100, 30, range, &sm, &req);
    assert_true(req == 16);
    rotor_separation_margin(3000, 30, range, &sm, &req);
    assert_true(req == 26);
    /* critically damped: nothing needed, even inside */
    assert_int_equal(rotor_separation_margin(1200, 2.4, range, &sm, &req), 1);
    assert_true(req == 0 && sm < 0);
    assert_int_equal(rotor_separation_margin(1200, NAN, range, &sm, &req), -1);
    assert_true(isnan(req));
}

/* Test 5d: an unbalance response's peaks (rotor_sweep_peaks) on a
 * damped linear-bearing rotor: refined, the peak is above the response
 * 1e-6 to either side and the half-power speeds are where the response is
 * the peak's / sqrt 2 (solved here on their own); without solves the peak
 * is the grid's maximum and the half-power speeds are interpolated; a
 * budget that runs out mid-peak leaves it unrefined and the budget at 0. */
static void test_unbalance_peaks_refined_and_not(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    for (int b = 0; b < 2; b++)
        m.bearings[b].cxx = m.bearings[b].cyy = 2e3;
    m.disks[0].e = 1e-5;
    rotor_system *s = make(&m);
    rotor_sweep *sw = unbalance_sweep(&m, 100, 1500, 29);
    rotor_resonance_peak *pk, *gp, *tp;
    int np, ng, nt, solves = 20000, few = 5;
    rotor_error err;
    assert_int_equal(rotor_sweep_peaks(sw, 0, 0, ROTOR_PEAK_MAJOR, &solves, &pk, &np, &err),
                     ROTOR_OK);
    assert_int_equal(rotor_sweep_peaks(sw, 0, 0, ROTOR_PEAK_MAJOR, NULL, &gp, &ng, &err),
                     ROTOR_OK);
    assert_int_equal(rotor_sweep_peaks(sw, 0, 0, ROTOR_PEAK_MAJOR, &few, &tp, &nt, &err),
                     ROTOR_OK);
    assert_true(np >= 1);
    assert_int_equal(ng, np);
    assert_int_equal(nt, np);
    const rotor_resonance_peak *p = &pk[0];
    assert_true(p->refined);
    double T = p->amplitude / sqrt(2), d = 1e-6 * p->value;
    double hp = fmax(fabs(major_at(s, p->half_power[0]) / T - 1),
                     fabs(major_at(s, p->half_power[1]) / T - 1));
    double lo = major_at(s, p->value - d), hi = major_at(s, p->value + d);
    print_message("measured: peak %.6f rad/s (grid %.1f), AF %.4f (grid %.4f); response at the "
                  "half-power speeds / (peak / sqrt 2) - 1: %.1e; %d solves for %d peaks\n",
                  p->value, gp[0].value, p->af, gp[0].af, hp, 20000 - solves, np);
    if (!(hp <= 1e-12))
        fail_msg("half-power speeds off by %.3g", hp);
    assert_true(p->amplitude > lo && p->amplitude > hi);
    assert_true(p->af > 1 && fabs(p->af - p->value / (p->half_power[1] - p->half_power[0])) == 0);
    /* without solves: the grid's maximum, linear half-power speeds */
    assert_false(gp[0].refined);
    double step = 50, k = (gp[0].value - 100) / step;
    assert_true(fabs(k - round(k)) < 1e-12);
    assert_true(fabs(gp[0].value - p->value) < step);
    assert_true(fabs(gp[0].half_power[0] - p->half_power[0]) > 1e-6 * p->value);
    assert_true(isfinite(gp[0].af));
    /* a budget of 5: the first peak's Brent search runs out */
    assert_false(tp[0].refined);
    assert_int_equal(few, 0);
    assert_true(tp[0].value == gp[0].value && tp[0].half_power[0] == gp[0].half_power[0]);
    free(pk);
    free(gp);
    free(tp);
    rotor_sweep_free(sw);
    rotor_system_free(s);
}

typedef struct worker_arg {
    rotor_sweep *sw;
    int first, stride;
} worker_arg;

static void *worker(void *p)
{
    worker_arg *a = p;
    rotor_error err;
    for (int i = a->first; i < rotor_sweep_task_count(a->sw); i += a->stride)
        rotor_sweep_run_task(a->sw, i, NULL, &err);
    return NULL;
}

static rotor_sweep *bifurcation(int threads)
{
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].rub_on = m.disks[1].rub_on = 1;
    rotor_point base;
    base.model = m;
    rotor_system *s = make(&m);
    rotor_run_defaults(s, 1000, &base.run);
    rotor_system_free(s);
    base.run.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    base.run.maneuver.G = 2;
    base.run.solver.steps_per_rev = 64;
    base.run.solver.transient_revs = 20;
    base.run.solver.record_revs = 16;
    double v[8];
    for (int i = 0; i < 8; i++)
        v[i] = 800 + 200 * i;
    rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_BIFURCATION, .dof = 5};
    rotor_sweep *sw;
    rotor_error err;
    assert_int_equal(rotor_sweep_create(&cfg, &base, v, 8, set_speed, NULL, &sw, &err), ROTOR_OK);
    pthread_t t[4];
    worker_arg a[4];
    for (int k = 0; k < threads; k++) {
        a[k] = (worker_arg){sw, k, threads};
        pthread_create(&t[k], NULL, worker, &a[k]);
    }
    for (int k = 0; k < threads; k++)
        pthread_join(t[k], NULL);
    return sw;
}

/* Test 6: a bifurcation sweep gives bitwise the same points on one thread
 * and on three. */
static void test_sweep_threads_bitwise_equal(void **state)
{
    (void)state;
    rotor_sweep *a = bifurcation(1), *b = bifurcation(3);
    for (int i = 0; i < 8; i++) {
        const rotor_point_result *ra = rotor_sweep_result(a, i), *rb = rotor_sweep_result(b, i);
        assert_int_equal(ra->status, ROTOR_OK);
        assert_int_equal(ra->n_poincare, rb->n_poincare);
        assert_memory_equal(ra->poincare, rb->poincare, sizeof(double) * ra->n_poincare);
        assert_int_equal(ra->regime, rb->regime);
    }
    rotor_sweep_free(a);
    rotor_sweep_free(b);
}

/* Continuation: a sequential sweep whose point i starts from point i-1's
 * end state (and cage clock).  Without a transient, a point's first
 * Poincare sample is its initial state: the static equilibrium for an
 * independent point, one revolution after the previous point's last sample
 * for a continued one. */
static void test_continuation_carries_the_state(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    rotor_point base;
    base.model = m;
    rotor_system *s = make(&m);
    rotor_run_defaults(s, 1000, &base.run);
    double ystatic = rotor_system_static(s)[5];
    rotor_system_free(s);
    base.run.solver.transient_revs = 0;
    base.run.solver.record_revs = 200;
    double v[2] = {1000, 1000};
    rotor_sweep *sw[2];
    rotor_error err;
    for (int c = 0; c < 2; c++) {
        rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_BIFURCATION, .dof = 5,
                                  .continuation = c};
        assert_int_equal(rotor_sweep_create(&cfg, &base, v, 2, set_speed, NULL, &sw[c], &err),
                         ROTOR_OK);
        assert_int_equal(rotor_sweep_is_sequential(sw[c]), c);
        for (int i = 0; i < 2; i++)
            assert_int_equal(rotor_sweep_run_task(sw[c], i, NULL, &err), ROTOR_OK);
    }
    const rotor_point_result *a1 = rotor_sweep_result(sw[0], 1), *c0 = rotor_sweep_result(sw[1], 0),
                             *c1 = rotor_sweep_result(sw[1], 1);
    /* the first points agree bitwise; the independent second starts at rest */
    assert_memory_equal(rotor_sweep_result(sw[0], 0)->poincare, c0->poincare,
                        sizeof(double) * c0->n_poincare);
    assert_true(a1->poincare[0] == ystatic);
    /* the continued one starts on the settled orbit */
    double last = c0->poincare[c0->n_poincare - 1];
    assert_true(c1->poincare[0] != ystatic);
    if (fabs(c1->poincare[0] - last) > 1e-3 * c0->p2p)
        fail_msg("continued start %.12g, previous orbit %.12g", c1->poincare[0], last);
    rotor_sweep_free(sw[0]);
    rotor_sweep_free(sw[1]);
}

/* ---- the auto steady-state protocol (core/steady.c) ------------------------- */

/* One bifurcation point of the paper case (pitch G, disk1 y), rub on or
 * off, at speed, with the fixed or the auto protocol. */
static rotor_point_result *paper_point_at(int rub, double G, double speed, rotor_transient tr,
                                          rotor_sweep **keep)
{
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].rub_on = m.disks[1].rub_on = rub;
    rotor_point base;
    base.model = m;
    rotor_system *s = make(&m);
    rotor_run_defaults(s, speed, &base.run);
    int dof = rotor_dof_node(s, 0, m.disks[0].node) + 1;
    rotor_system_free(s);
    base.run.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    base.run.maneuver.G = G;
    base.run.solver.transient = tr;
    rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_BIFURCATION, .dof = dof};
    rotor_error err;
    assert_int_equal(rotor_sweep_create(&cfg, &base, &speed, 1, set_speed, NULL, keep, &err),
                     ROTOR_OK);
    assert_int_equal(rotor_sweep_run_task(*keep, 0, NULL, &err), ROTOR_OK);
    rotor_point_result *r = (rotor_point_result *)rotor_sweep_result(*keep, 0);
    assert_int_equal(r->status, ROTOR_OK);
    return r;
}

/* The same at the paper's G = 2. */
static rotor_point_result *paper_point(int rub, double speed, rotor_transient tr,
                                       rotor_sweep **keep)
{
    return paper_point_at(rub, 2, speed, tr, keep);
}

/* A period-1 point, auto against fixed: the auto protocol extrapolates,
 * ends the transient and the record early (within 150 revolutions), and
 * gives the fixed protocol's label and p2p.  Tolerance 2e-3 relative on the
 * p2p: the fixed protocol's own transient, 300 revolutions at the slowest
 * decay (2400 rad/s: e per 46 revolutions), leaves ~1e-3 of the initial
 * motion. */
static void auto_period_1(int rub, double speed)
{
    rotor_sweep *a, *f;
    rotor_point_result *ra = paper_point(rub, speed, ROTOR_TRANSIENT_AUTO, &a);
    rotor_point_result *rf = paper_point(rub, speed, ROTOR_TRANSIENT_FIXED, &f);
    double rel = fabs(ra->p2p - rf->p2p) / rf->p2p;
    print_message("measured: rub %s, %g rad/s: auto %ld + %ld revolutions (%d extrapolations), "
                  "fixed %ld + %ld; labels %s / %s; p2p %.2e relative apart (tolerance 2e-3)\n",
                  rub ? "on" : "off", speed, ra->transient_revs, ra->record_revs,
                  ra->steady_jumps, rf->transient_revs, rf->record_revs,
                  rotor_regime_name(ra->regime), rotor_regime_name(rf->regime), rel);
    assert_int_equal(ra->regime, ROTOR_REGIME_PERIOD_1);
    assert_int_equal(rf->regime, ROTOR_REGIME_PERIOD_1);
    assert_true(rel <= 2e-3);
    assert_int_equal(rf->transient_revs, 300);
    assert_int_equal(rf->record_revs, 128);
    assert_true(ra->steady_jumps >= 1);
    assert_int_equal(ra->record_revs, 8);
    assert_true(ra->transient_revs + ra->record_revs <= 150);
    rotor_sweep_free(a);
    rotor_sweep_free(f);
}

/* Without rub at 2400 rad/s, the slowest decay. */
static void test_auto_protocol_period_1_early(void **state)
{
    (void)state;
    auto_period_1(0, 2400);
}

/* A period-2 point with rub (910 rad/s): the record ends after 8 sections
 * (four periods), the label and period are the fixed protocol's. */
static void test_auto_protocol_period_2_record(void **state)
{
    (void)state;
    rotor_sweep *a, *f;
    rotor_point_result *ra = paper_point(1, 910, ROTOR_TRANSIENT_AUTO, &a);
    rotor_point_result *rf = paper_point(1, 910, ROTOR_TRANSIENT_FIXED, &f);
    print_message("measured: auto %ld + %ld revolutions, %s period %d; fixed %s period %d\n",
                  ra->transient_revs, ra->record_revs, rotor_regime_name(ra->regime), ra->period,
                  rotor_regime_name(rf->regime), rf->period);
    assert_int_equal(rf->regime, ROTOR_REGIME_PERIOD_N);
    assert_int_equal(ra->regime, rf->regime);
    assert_int_equal(ra->period, 2);
    assert_int_equal(rf->period, 2);
    assert_int_equal(ra->record_revs, 8);
    assert_true(ra->transient_revs < 300);
    rotor_sweep_free(a);
    rotor_sweep_free(f);
}

/* A chaotic point (rub, 600 rad/s) never repeats: the auto protocol runs
 * the fixed protocol's trajectory and records the same section bit for
 * bit. */
static void test_auto_protocol_chaotic_is_the_fixed_run(void **state)
{
    (void)state;
    rotor_sweep *a, *f;
    rotor_point_result *ra = paper_point(1, 600, ROTOR_TRANSIENT_AUTO, &a);
    rotor_point_result *rf = paper_point(1, 600, ROTOR_TRANSIENT_FIXED, &f);
    print_message("measured: %s, auto %ld + %ld revolutions (%d extrapolations)\n",
                  rotor_regime_name(ra->regime), ra->transient_revs, ra->record_revs,
                  ra->steady_jumps);
    assert_int_equal(rf->regime, ROTOR_REGIME_CHAOTIC);
    assert_int_equal(ra->transient_revs, 300);
    assert_int_equal(ra->n_poincare, rf->n_poincare);
    assert_memory_equal(ra->poincare, rf->poincare, sizeof(double) * (size_t)rf->n_poincare);
    assert_memory_equal(&ra->p2p, &rf->p2p, sizeof ra->p2p);
    rotor_sweep_free(a);
    rotor_sweep_free(f);
}

/* Full annular rub (rub on, 1300 rad/s: both disks in contact at every
 * step, period-1): the section map is smooth, and the auto protocol
 * extrapolates although the rubs have touched.  The rule before, no
 * extrapolation once a rub had touched, ran this point 300 + 128
 * revolutions. */
static void test_auto_protocol_full_rub_extrapolates(void **state)
{
    (void)state;
    auto_period_1(1, 1300);
}

/* Where a rubbing run may not extrapolate, it is the fixed run bit for
 * bit: (G = 0, 1950 rad/s) the rubs touch and separate (partial rub: an
 * extrapolation once landed on a free period-1 orbit while the fixed
 * protocol ends chaotic); (G = 7, 2750 rad/s) full annular rub, chaotic,
 * whose sections nearly repeat every two: an extrapolation for period 2
 * lands on a period-2 orbit the fixed protocol never reaches (regime map
 * of docs/paper.md), so a rubbing run extrapolates period 1 only. */
static void test_auto_protocol_rubbing_chaos_is_the_fixed_run(void **state)
{
    (void)state;
    const double cases[2][2] = {{0, 1950}, {7, 2750}};
    for (int c = 0; c < 2; c++) {
        rotor_sweep *a, *f;
        rotor_point_result *ra = paper_point_at(1, cases[c][0], cases[c][1],
                                                ROTOR_TRANSIENT_AUTO, &a);
        rotor_point_result *rf = paper_point_at(1, cases[c][0], cases[c][1],
                                                ROTOR_TRANSIENT_FIXED, &f);
        print_message("measured: G = %g, %g rad/s: fixed %s, auto %s, %ld + %ld revolutions, "
                      "%d extrapolations\n",
                      cases[c][0], cases[c][1], rotor_regime_name(rf->regime),
                      rotor_regime_name(ra->regime), ra->transient_revs, ra->record_revs,
                      ra->steady_jumps);
        assert_int_equal(rf->regime, ROTOR_REGIME_CHAOTIC);
        assert_int_equal(ra->steady_jumps, 0);
        assert_int_equal(ra->n_poincare, rf->n_poincare);
        assert_memory_equal(ra->poincare, rf->poincare, sizeof(double) * (size_t)rf->n_poincare);
        rotor_sweep_free(a);
        rotor_sweep_free(f);
    }
}

/* The drift-aware extrapolation (docs/model.md s9) on a synthetic
 * sequence: a steady part that turns with the ball-pass phase, a + Re(B
 * e^{i psi n}) with psi = 2 pi 0.0125 (the paper's bearings), plus five
 * decaying modes (three complex pairs and a real one, 0.6..0.9 a sample:
 * the fit's 11 coefficients less its 3 constraints annihilate up to 8), on
 * 12 values.  The fit returns the steady part at the latest sample to 2e-6
 * of the transient there (its ridge; the protocol needs 2e-4); told
 * another phase, it misses by 2e-2. */
static void test_rre_drift_recovers_the_turning_steady_state(void **state)
{
    (void)state;
    enum { N = 12, S = STEADY_RRE_SAMPLES(1), MODES = 4 };
    const double psi = 2 * M_PI * 0.0125;
    const double complex mu[MODES] = {0.9 * cexp(0.7 * I), 0.8 * cexp(2.0 * I),
                                      0.6 * cexp(2.8 * I), 0.7};
    /* fixed pseudo-random mode shapes (each complex mode is a real pair) */
    double complex v[MODES][N];
    unsigned long long rng = 12345;
    for (int j = 0; j < MODES; j++)
        for (int k = 0; k < N; k++) {
            double u[2];
            for (int c = 0; c < 2; c++) {
                rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
                u[c] = (double)(rng >> 11) / 9007199254740992.0 - 0.5;
            }
            v[j][k] = 6 * (u[0] + I * u[1]);
        }
    double Ybuf[S][N], want[N], out[N];
    const double *Y[S];
    for (int n = 0; n < S; n++) {
        for (int k = 0; k < N; k++) {
            double complex B = (1 + 0.3 * k) * cexp(I * 0.5 * k);
            double steady = 2.0 - 0.4 * k + creal(B * cexp(I * psi * n)), tr = 0;
            for (int j = 0; j < MODES; j++)
                tr += creal(v[j][k] * cpow(mu[j], n));
            Ybuf[n][k] = steady + tr;
            if (n == S - 1)
                want[k] = steady;
        }
        Y[n] = Ybuf[n];
    }
    assert_int_equal(steady_rre_drift(Y, N, &psi, 1, out), 0);
    double err = 0, miss = 0, wrong = 0;
    for (int k = 0; k < N; k++) {
        err = fmax(err, fabs(out[k] - want[k]));
        miss = fmax(miss, fabs(Ybuf[S - 1][k] - want[k]));
    }
    double psi2 = 2 * psi, out2[N];
    if (steady_rre_drift(Y, N, &psi2, 1, out2) == 0)
        for (int k = 0; k < N; k++)
            wrong = fmax(wrong, fabs(out2[k] - want[k]));
    else
        wrong = INFINITY;   /* refused: as good as missing */
    print_message("measured: the steady part at the latest sample to %.1e (the sample itself is "
                  "%.2f off); told the phase 2 psi, %.1e\n", err, miss, wrong);
    assert_true(err <= 1e-5 * miss);
    assert_true(wrong >= 1e-3 * miss);
}

/* The paper rotor without rub at 2100 rad/s: its bearings' ball pass
 * (5.0125 of the speed) moves the steady section by 0.0125 of a ball
 * spacing a revolution, so the plain extrapolation's second fit fails and
 * the transient ran 133 revolutions; the drift-aware fit takes the second
 * step, and the label and p2p are the fixed protocol's. */
static void test_auto_protocol_fits_the_ball_pass_drift(void **state)
{
    (void)state;
    rotor_sweep *a, *f;
    rotor_point_result *ra = paper_point(0, 2100, ROTOR_TRANSIENT_AUTO, &a);
    rotor_point_result *rf = paper_point(0, 2100, ROTOR_TRANSIENT_FIXED, &f);
    double rel = fabs(ra->p2p - rf->p2p) / rf->p2p;
    print_message("measured: auto %ld + %ld revolutions (%d extrapolations); p2p %.1e from the "
                  "fixed protocol's\n", ra->transient_revs, ra->record_revs, ra->steady_jumps, rel);
    assert_int_equal(ra->regime, rf->regime);
    assert_true(ra->steady_jumps >= 2);
    assert_true(ra->transient_revs <= 60);
    assert_true(rel <= 2e-3);
    rotor_sweep_free(a);
    rotor_sweep_free(f);
}

/* An extrapolation that did not converge is undone: the paper case
 * without rub at 690 rad/s takes two, the second does not hold, and the
 * run goes back to the first.  From there it is the fixed protocol's run,
 * bit for bit: the auto record equals a fixed run's with the transient
 * the auto protocol ended at. */
static void test_auto_protocol_undoes_an_extrapolation(void **state)
{
    (void)state;
    rotor_sweep *a;
    rotor_point_result *ra = paper_point(0, 690, ROTOR_TRANSIENT_AUTO, &a);
    long spr = 256, run = (ra->transient_revs + ra->record_revs) * spr;
    print_message("measured: %ld + %ld revolutions, %d extrapolations, %ld steps (%ld undone)\n",
                  ra->transient_revs, ra->record_revs, ra->steady_jumps, ra->steps,
                  ra->steps - run);
    assert_true(ra->steps > run);
    rotor_model m;
    rotor_model_paper(&m);
    rotor_point base;
    base.model = m;
    rotor_system *s = make(&m);
    rotor_run_defaults(s, 690, &base.run);
    int dof = rotor_dof_node(s, 0, m.disks[0].node) + 1;
    rotor_system_free(s);
    base.run.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    base.run.maneuver.G = 2;
    base.run.solver.transient_revs = (int)ra->transient_revs;
    base.run.solver.record_revs = (int)ra->record_revs;
    rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_BIFURCATION, .dof = dof};
    rotor_sweep *f;
    rotor_error err;
    double v = 690;
    assert_int_equal(rotor_sweep_create(&cfg, &base, &v, 1, set_speed, NULL, &f, &err), ROTOR_OK);
    assert_int_equal(rotor_sweep_run_task(f, 0, NULL, &err), ROTOR_OK);
    const rotor_point_result *rf = rotor_sweep_result(f, 0);
    assert_int_equal(ra->n_poincare, rf->n_poincare);
    assert_memory_equal(ra->poincare, rf->poincare, sizeof(double) * (size_t)rf->n_poincare);
    rotor_sweep_free(a);
    rotor_sweep_free(f);
}

/* integrator_save / integrator_restore: stepping on from a restored
 * snapshot repeats the steps bit for bit (the auto protocol's undo). */
static void test_integrator_snapshot_repeats_bitwise(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].rub_on = m.disks[1].rub_on = 1;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    r.maneuver.G = 5;
    rotor_integrator *it;
    rotor_error err;
    assert_int_equal(rotor_integrator_create(s, &r, &it, &err), ROTOR_OK);
    for (int k = 0; k < 2000; k++)
        assert_int_equal(rotor_integrator_step(it, &err), ROTOR_OK);
    integrator_snapshot *snap = integrator_snapshot_alloc(it);
    assert_non_null(snap);
    integrator_save(it, snap);
    int n = s->n;
    double *x1 = malloc(sizeof(double) * (size_t)n * 2);
    for (int pass = 0; pass < 2; pass++) {
        for (int k = 0; k < 1500; k++)
            assert_int_equal(rotor_integrator_step(it, &err), ROTOR_OK);
        if (pass == 0) {
            memcpy(x1, rotor_integrator_x(it), sizeof(double) * (size_t)n);
            memcpy(x1 + n, rotor_integrator_v(it), sizeof(double) * (size_t)n);
            integrator_restore(it, snap);
        }
    }
    assert_memory_equal(x1, rotor_integrator_x(it), sizeof(double) * (size_t)n);
    assert_memory_equal(x1 + n, rotor_integrator_v(it), sizeof(double) * (size_t)n);
    free(x1);
    integrator_snapshot_free(snap);
    rotor_integrator_free(&it);
    rotor_system_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spectrum_reads_back_synthetic_sines),
        cmocka_unit_test(test_linear_unbalance_single_peak),
        cmocka_unit_test(test_regime_labels_synthetic),
        cmocka_unit_test(test_distinct_count_rule),
        cmocka_unit_test(test_paper_no_rub_is_period_1),
        cmocka_unit_test(test_campbell_at_rest_equals_modal),
        cmocka_unit_test(test_campbell_forward_rises_backward_falls),
        cmocka_unit_test(test_gyroscopic_split_rigid_disk_limit),
        cmocka_unit_test(test_cross_coupled_bearing_whirl_and_threshold),
        cmocka_unit_test(test_critical_speed_matches_response_peak),
        cmocka_unit_test(test_campbell_crossings_are_roots),
        cmocka_unit_test(test_campbell_stability_thresholds),
        cmocka_unit_test(test_unbalance_peaks_refined_and_not),
        cmocka_unit_test(test_separation_margin_by_hand),
        cmocka_unit_test(test_sweep_threads_bitwise_equal),
        cmocka_unit_test(test_continuation_carries_the_state),
        cmocka_unit_test(test_auto_protocol_period_1_early),
        cmocka_unit_test(test_auto_protocol_period_2_record),
        cmocka_unit_test(test_auto_protocol_chaotic_is_the_fixed_run),
        cmocka_unit_test(test_auto_protocol_undoes_an_extrapolation),
        cmocka_unit_test(test_rre_drift_recovers_the_turning_steady_state),
        cmocka_unit_test(test_auto_protocol_fits_the_ball_pass_drift),
        cmocka_unit_test(test_auto_protocol_full_rub_extrapolates),
        cmocka_unit_test(test_auto_protocol_rubbing_chaos_is_the_fixed_run),
        cmocka_unit_test(test_integrator_snapshot_repeats_bitwise),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    rotor_spectrum_cleanup();
    return rc;
}
