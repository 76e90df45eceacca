/* Time integration against what cannot lie (issue 2 tests 4, 5, 6c, 8, 9b):
 * the frequency-domain linear response, energy conservation, dt
 * convergence, the varying-compliance order, maneuver offsets, and rest. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "core/internal.h"
#include "tests/unit/fixtures.h"

#include <complex.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>


static void run(const rotor_system *s, const rotor_run *r, const rotor_state *init,
                rotor_response *out)
{
    rotor_error err;
    if (rotor_response_run(s, r, init, out, NULL, NULL, NULL, &err) != ROTOR_OK)
        fail_msg("rotor_response_run: %s", err.msg);
}

/* x(t) = Re(X e^{i W t}) over whole revolutions: X = 2/N sum x_n e^{-i W t_n} */
static double complex phasor(const double *x, int n, double dt, double t0, double W)
{
    double complex s = 0;
    for (int k = 0; k < n; k++)
        s += x[k] * cexp(-I * W * (t0 + k * dt));
    return 2.0 * s / n;
}

/* Bearing loads (docs/model.md s10): the force each bearing puts on the
 * shaft.  At rest they carry the weight: their y sum is the weight of the
 * disks (and of the shaft with shaft_gravity), x nothing, on ball and on
 * linear bearings.  In a run of the linear rotor the mean over the record
 * is the static load and the largest magnitude that of the static load
 * plus the frequency-domain harmonic -k X e^{i W t} at the bearing node;
 * the paper's ball bearings keep their static mean too. */
static void test_bearing_loads(void **state)
{
    (void)state;
    for (int c = 0; c < 3; c++) {
        rotor_model m;
        if (c == 0)
            rotor_model_paper(&m);
        else
            linear_rotor(&m);
        m.shaft_gravity = c == 2;
        rotor_system *s = make(&m);
        double W = m.g * (m.disks[0].m + m.disks[1].m), sum[2] = {0, 0}, F[2];
        if (c == 2)
            W += m.g * 7850 * M_PI * 0.025 * 0.025 * 0.52;   /* the shaft, 0.52 m */
        for (int b = 0; b < m.n_bearings; b++) {
            rotor_system_bearing_static_load(s, b, F);
            sum[0] += F[0];
            sum[1] += F[1];
        }
        print_message("measured: %s: static bearing loads sum to (%.3e, %.9g) N, weight %.9g N\n",
                      c == 0 ? "ball bearings" : c == 1 ? "linear bearings"
                                                        : "linear, shaft weight",
                      sum[0], sum[1], W);
        if (fabs(sum[1] - W) > 1e-8 * W || fabs(sum[0]) > 1e-8 * W)
            fail_msg("the static bearing loads (%.6g, %.6g) N do not carry the weight %.6g N",
                     sum[0], sum[1], W);
        rotor_system_free(s);
    }

    /* the linear rotor at 400 rad/s: mean and largest load of bearing 1 */
    rotor_model m;
    linear_rotor(&m);
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 400, &r);
    rotor_response out;
    run(s, &r, NULL, &out);
    int n = s->n, a = rotor_dof_node(s, 0, 1);
    double *Xr = malloc(sizeof *Xr * n), *Xi = malloc(sizeof *Xi * n), Fs[2];
    rotor_error err;
    assert_int_equal(rotor_unbalance_response(s, NULL, ROTOR_LINEARISE_REST,
                                              400, 1, Xr, Xi, &err), ROTOR_OK);
    rotor_system_bearing_static_load(s, 0, Fs);
    double k = m.bearings[0].kxx, big = 0;
    for (int i = 0; i < 20000; i++) {
        double t = 2 * M_PI * i / 20000;
        double fx = Fs[0] - k * (Xr[a] * cos(t) - Xi[a] * sin(t));
        double fy = Fs[1] - k * (Xr[a + 1] * cos(t) - Xi[a + 1] * sin(t));
        big = fmax(big, hypot(fx, fy));
    }
    const rotor_bearing_stats *bs = &out.bearing[0];
    double em = hypot(bs->mean[0] - Fs[0], bs->mean[1] - Fs[1]) / hypot(Fs[0], Fs[1]);
    double ex = fabs(bs->max - big) / big;
    print_message("measured: linear rotor at 400 rad/s, bearing 1: mean load off the static by "
                  "%.1e, largest %.6g N against %.6g N (%.1e)\n", em, bs->max, big, ex);
    assert_true(bs->active);
    if (em > 1e-4 || ex > 2e-3)
        fail_msg("bearing load: mean off by %.3g, largest off by %.3g", em, ex);
    rotor_response_free(&out);
    rotor_system_free(s);
    free(Xr);
    free(Xi);

    /* the paper's ball bearings, rub-free at 2400 rad/s: the mean load is
     * the static one (the ball-pass modulation averages out over 128
     * revolutions to 1e-3) */
    rotor_model_paper(&m);
    s = make(&m);
    rotor_run_defaults(s, 2400, &r);
    run(s, &r, NULL, &out);
    double sm = 0, ss = 0;
    for (int b = 0; b < 2; b++) {
        rotor_system_bearing_static_load(s, b, Fs);
        sm += out.bearing[b].mean[1];
        ss += Fs[1];
        assert_true(out.bearing[b].max > Fs[1]);
    }
    print_message("measured: paper rotor at 2400 rad/s: mean bearing loads sum to %.6g N, "
                  "static %.6g N\n", sm, ss);
    if (fabs(sm - ss) > 1e-3 * ss)
        fail_msg("the mean ball-bearing loads %.6g N are not the static %.6g N", sm, ss);
    rotor_response_free(&out);
    rotor_system_free(s);
}

/* Test 4: Newmark steady state = (K - W^2 M + i W (C + W G)) X = F within
 * 0.5% in amplitude and phase (as one complex relative error) at three
 * speeds, one at the resonance peak.  The 256 steps/rev period error,
 * (W dt)^2/12 = 5e-5, is far inside that. */
static void test_linear_response_matches_frequency_domain(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    m.g = 0;
    m.disks[1].phase = 1.0;   /* a second phase, so phases are tested too */
    rotor_system *s = make(&m);
    int n = s->n, d1 = rotor_dof_node(s, 0, 2);
    double *Xr = malloc(sizeof *Xr * n), *Xi = malloc(sizeof *Xi * n);
    /* the peak of disk 1's response: fine frequency-domain sweep */
    double peak = 0, amp = 0;
    rotor_error err;
    for (double W = 300; W <= 1200; W += 0.5) {
        assert_int_equal(rotor_unbalance_response(s, NULL, ROTOR_LINEARISE_REST,
                                                  W, 1, Xr, Xi, &err), ROTOR_OK);
        double a = hypot(Xr[d1], Xi[d1]);
        if (a > amp) {
            amp = a;
            peak = W;
        }
    }
    double speeds[3] = {300, peak, 2400};
    for (int k = 0; k < 3; k++) {
        rotor_run r;
        rotor_run_defaults(s, speeds[k], &r);
        r.n_out = 2;
        r.out_dof[0] = d1;
        r.out_dof[1] = rotor_dof_node(s, 0, 4);
        rotor_response out;
        run(s, &r, NULL, &out);
        assert_int_equal(rotor_unbalance_response(s, NULL, ROTOR_LINEARISE_REST,
                                                  speeds[k], 1, Xr, Xi, &err), ROTOR_OK);
        for (int o = 0; o < 2; o++) {
            int dof = r.out_dof[o];
            double complex xn = phasor(out.x[o], out.n_samples, out.dt, out.t0, speeds[k]);
            double complex yn = phasor(out.y[o], out.n_samples, out.dt, out.t0, speeds[k]);
            double complex xf = Xr[dof] + I * Xi[dof], yf = Xr[dof + 1] + I * Xi[dof + 1];
            double ex = cabs(xn - xf) / cabs(xf), ey = cabs(yn - yf) / cabs(yf);
            print_message("measured: speed %.1f rad/s node %d phasor error x %.2e y %.2e\n",
                          speeds[k], o, ex, ey);
            if (ex > 5e-3 || ey > 5e-3)
                fail_msg("speed %g node %d: relative phasor error x %.3g y %.3g", speeds[k],
                         o, ex, ey);
        }
        rotor_response_free(&out);
    }
    free(Xr);
    free(Xi);
    rotor_system_free(s);
}

static double energy(const rotor_system *s, const double *x, const double *v)
{
    int n = s->n;
    double *t = malloc(sizeof *t * n), e = 0;
    dense_matvec(s->M, n, n, v, t);
    for (int i = 0; i < n; i++)
        e += 0.5 * v[i] * t[i];
    dense_matvec(s->K, n, n, x, t);
    for (int i = 0; i < n; i++)
        e += 0.5 * x[i] * t[i];
    free(t);
    return e;
}

/* Test 5a: average acceleration conserves the energy of an undamped linear
 * system exactly (gyroscopic forces do no work), so over 1000 periods of
 * the first mode only rounding may show: 1e-9 relative. */
static void test_undamped_energy_conserved(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    m.g = 0;
    m.damping = ROTOR_DAMPING_ALPHA_BETA;
    m.alpha = m.beta = 0;
    rotor_system *s = make(&m);
    int n = s->n;
    const double *f;
    rotor_system_natural_frequencies(s, &f);
    double W = 2400;
    rotor_run r;
    rotor_run_defaults(s, W, &r);
    r.unbalance = 0;
    r.solver.steps_per_rev = 64;
    r.solver.record_revs = 1;
    r.solver.transient_revs = (int)ceil(1000 * W / f[0]);   /* 1000 periods of mode 1 */
    double *x0 = calloc(n, sizeof *x0), *v0 = calloc(n, sizeof *v0);
    x0[rotor_dof_node(s, 0, 2)] = 1e-5;
    x0[rotor_dof_node(s, 0, 4) + 1] = -5e-6;
    v0[rotor_dof_node(s, 0, 3) + 2] = 1e-3;
    rotor_state init = {.x = x0, .v = v0};
    rotor_response out;
    run(s, &r, &init, &out);
    double e0 = energy(s, x0, v0), e1 = energy(s, out.x_end, out.v_end);
    print_message("measured: energy drift %.2e over %ld steps\n", (e1 - e0) / e0, out.steps);
    if (fabs(e1 - e0) > 1e-9 * e0)
        fail_msg("energy drift %.3g relative over %ld steps", (e1 - e0) / e0, out.steps);
    /* and it did move: the test would see a wrong integrator */
    assert_true(fabs(out.x_end[rotor_dof_node(s, 0, 2)] - x0[rotor_dof_node(s, 0, 2)]) > 1e-8);
    rotor_response_free(&out);
    free(x0);
    free(v0);
    rotor_system_free(s);
}

static void p2p(const double *x, int n, double *out)
{
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++) {
        lo = fmin(lo, x[i]);
        hi = fmax(hi, x[i]);
    }
    *out = hi - lo;
}

/* Test 5b: halving dt changes the nonlinear (rub, pitch G = 5) orbit's
 * peak-to-peak by less than 1% at the default 256 steps/rev. */
static void test_halving_dt_converged(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].rub_on = m.disks[1].rub_on = 1;
    rotor_system *s = make(&m);
    double px[2], py[2];
    for (int k = 0; k < 2; k++) {
        rotor_run r;
        rotor_run_defaults(s, 2400, &r);
        r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
        r.maneuver.G = 5;
        r.solver.steps_per_rev = 256 << k;
        rotor_response out;
        run(s, &r, NULL, &out);
        p2p(out.x[0], out.n_samples, &px[k]);
        p2p(out.y[0], out.n_samples, &py[k]);
        rotor_response_free(&out);
    }
    print_message("measured: halving dt changes p2p x by %.2e, y by %.2e\n",
                  fabs(px[1] - px[0]) / px[1], fabs(py[1] - py[0]) / py[1]);
    if (fabs(px[1] - px[0]) > 0.01 * px[1] || fabs(py[1] - py[0]) > 0.01 * py[1])
        fail_msg("p2p x %.6g -> %.6g, y %.6g -> %.6g", px[0], px[1], py[0], py[1]);
    rotor_system_free(s);
}

/* Test 6c: without unbalance the only forcing is the bearings' varying
 * compliance, at order N_b r_i / (R_o + r_i) = 401/80; it is the largest
 * peak of the disk's y spectrum, within one bin. */
static void test_varying_compliance_order_in_spectrum(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].e = m.disks[1].e = 0;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    r.solver.transient_revs = 100;
    rotor_response out;
    run(s, &r, NULL, &out);
    rotor_spectrum sp;
    rotor_error err;
    assert_int_equal(rotor_spectrum_compute(out.y[0], out.n_samples, out.dt, 2400, &sp, &err),
                     ROTOR_OK);
    double order = 13 * 0.0401 / (0.0639 + 0.0401), bin = 1.0 / r.solver.record_revs;
    assert_true(sp.n_peaks > 0);
    print_message("measured: largest peak at order %.4f (expected %.4f, bin %.4f)\n",
                  sp.peaks[0].order, order, bin);
    if (fabs(sp.peaks[0].order - order) > bin)
        fail_msg("largest peak at order %.4f, expected %.4f", sp.peaks[0].order, order);
    rotor_spectrum_free(&sp);
    rotor_response_free(&out);
    rotor_system_free(s);
}

/* The loads of docs/model.md s7 by hand for each attitude, on each lumped mass
 * (disks and rings) and each disk's tilt rows. */
static void test_maneuver_load_vector_by_hand(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    rotor_system *s = make(&m);
    int n = s->n;
    double G = 5, g = 10, v = 200, W = 2400, rate = G * g / v;
    double *f = calloc(n, sizeof *f);
    const rotor_attitude att[3] = {ROTOR_ATTITUDE_PITCH, ROTOR_ATTITUDE_YAW, ROTOR_ATTITUDE_ROLL};
    for (int a = 0; a < 3; a++) {
        for (int sense = -1; sense <= 1; sense += 2) {
            memset(f, 0, sizeof *f * n);
            rotor_maneuver mv = {.attitude = att[a], .G = G, .v = v, .sense = sense};
            system_maneuver_loads(s, &mv, W, f, NULL, NULL);
            struct { int dof; double mass, Ip; } lm[4] = {
                {rotor_dof_node(s, 0, 2), 20, 0.07}, {rotor_dof_node(s, 0, 4), 20, 0.07},
                {rotor_dof_ring(s, 0), 4, 0}, {rotor_dof_ring(s, 1), 4, 0}};
            for (int k = 0; k < 4; k++) {
                double fx = 0, fy = 0, mx = 0, my = 0;
                if (att[a] == ROTOR_ATTITUDE_PITCH) {
                    double wx = -sense * rate;          /* pull-up: nose up */
                    fy = lm[k].mass * wx * v;           /* = -m G g for a pull-up */
                    my = lm[k].Ip * W * wx;
                } else if (att[a] == ROTOR_ATTITUDE_YAW) {
                    double wy = sense * rate;
                    fx = -lm[k].mass * wy * v;
                    mx = -lm[k].Ip * W * wy;
                } else {
                    double wz = sense * rate;
                    fx = 2 * lm[k].mass * wz * v;       /* eq. (25) as printed */
                }
                int d = lm[k].dof;
                assert_true(fabs(f[d] - fx) < 1e-9 * (fabs(fx) + 1));
                assert_true(fabs(f[d + 1] - fy) < 1e-9 * (fabs(fy) + 1));
                if (k < 2) {
                    assert_true(fabs(f[d + 2] - mx) < 1e-9 * (fabs(mx) + 1));
                    assert_true(fabs(f[d + 3] - my) < 1e-9 * (fabs(my) + 1));
                }
            }
            if (att[a] == ROTOR_ATTITUDE_PITCH && sense == 1)
                assert_true(f[rotor_dof_node(s, 0, 2) + 1] < 0);   /* adds to gravity */
        }
    }
    free(f);
    rotor_system_free(s);
}

/* Test 8: the steady offset of disk 1 under G equals the linear static
 * solve (K + K_B) x = f_a with the s7 loads written out here; pitch moves
 * y, yaw and roll move x; G = 0 equals attitude none. */
static void test_maneuver_static_offsets(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);          /* G is in units of g: gravity stays on */
    m.zeta1 = m.zeta2 = 0.1;   /* transients gone in the 300 revolutions */
    m.disks[0].e = m.disks[1].e = 0;
    rotor_system *s = make(&m);
    int n = s->n, d1 = rotor_dof_node(s, 0, 2), d2 = rotor_dof_node(s, 0, 4);
    double G = 5, g = 10, v = 200, W = 2400, rate = G * g / v;
    const rotor_attitude att[3] = {ROTOR_ATTITUDE_PITCH, ROTOR_ATTITUDE_YAW, ROTOR_ATTITUDE_ROLL};
    for (int a = 0; a < 3; a++) {
        double *K = malloc(sizeof *K * n * n), *f = calloc(n, sizeof *f);
        lapack_int *ipiv = malloc(sizeof *ipiv * n);
        memcpy(K, s->K, sizeof *K * n * n);
        int dd[2] = {d1, d2};
        for (int k = 0; k < 2; k++) {
            int d = dd[k];
            f[d + 1] -= 20 * g;   /* the disks' weight (eq. 29) */
            if (att[a] == ROTOR_ATTITUDE_PITCH) {
                f[d + 1] += -20 * G * g;
                f[d + 3] = 0.07 * W * (-rate);
                K[(d + 1) * n + d + 1] -= 20 * rate * rate;
            } else if (att[a] == ROTOR_ATTITUDE_YAW) {
                f[d] = -20 * G * g;
                f[d + 2] = -0.07 * W * rate;
                K[d * n + d] -= 20 * rate * rate;
            } else {
                f[d] = 2 * 20 * G * g;
                K[d * n + d] -= 20 * rate * rate;
                K[(d + 1) * n + d + 1] -= 20 * rate * rate;
            }
        }
        assert_int_equal(LAPACKE_dgesv(LAPACK_ROW_MAJOR, n, 1, K, n, ipiv, f, 1), 0);
        rotor_run r;
        rotor_run_defaults(s, W, &r);
        r.maneuver.attitude = att[a];
        r.maneuver.G = G;
        r.solver.record_revs = 8;
        rotor_response out;
        run(s, &r, NULL, &out);
        const double *xs = rotor_system_static(s);
        double dx = out.x_end[d1] - xs[d1], dy = out.x_end[d1 + 1] - xs[d1 + 1];
        double ex = f[d1] - xs[d1], ey = f[d1 + 1] - xs[d1 + 1];
        double err = hypot(dx - ex, dy - ey) / hypot(ex, ey);
        print_message("measured: attitude %d offset (%.3e, %.3e) m, static solve error %.2e\n", a,
                      dx, dy, err);
        if (err > 1e-4)
            fail_msg("attitude %d: offset (%.6g, %.6g), static solve (%.6g, %.6g)", a, dx, dy,
                     ex, ey);
        /* the frame's gyroscopic moment on the disks tilts them a little
         * in the other plane: dominant, not only, direction */
        if (att[a] == ROTOR_ATTITUDE_PITCH)
            assert_true(fabs(dy) > 10 * fabs(dx));
        else
            assert_true(fabs(dx) > 10 * fabs(dy));
        rotor_response_free(&out);
        free(K);
        free(f);
        free(ipiv);
    }
    rotor_system_free(s);
}

static void test_zero_G_equals_no_attitude(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].rub_on = 1;
    rotor_system *s = make(&m);
    rotor_response out[2];
    for (int k = 0; k < 2; k++) {
        rotor_run r;
        rotor_run_defaults(s, 1500, &r);
        r.solver.transient_revs = 10;
        r.solver.record_revs = 4;
        r.maneuver.attitude = k == 0 ? ROTOR_ATTITUDE_NONE : ROTOR_ATTITUDE_PITCH;
        r.maneuver.G = 0;
        run(s, &r, NULL, &out[k]);
    }
    assert_memory_equal(out[0].x_end, out[1].x_end, sizeof(double) * s->n);
    assert_memory_equal(out[0].y[0], out[1].y[0], sizeof(double) * out[0].n_samples);
    rotor_response_free(&out[0]);
    rotor_response_free(&out[1]);
    rotor_system_free(s);
}

/* Test 9b: started at the static equilibrium with no unbalance, the rotor
 * stays there.  With the bearings linearised it stays to rounding; with
 * the Hertz contacts the rotating cage's varying compliance shakes it by
 * nanometres, well under 1% of the static sag. */
static void test_rest_stays_at_rest(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].e = m.disks[1].e = 0;
    rotor_system *s = make(&m);
    const double *xs = rotor_system_static(s);
    int d1 = rotor_dof_node(s, 0, 2);
    double sag = fabs(xs[d1 + 1]);
    for (int lin = 1; lin >= 0; lin--) {
        rotor_run r;
        rotor_run_defaults(s, 2400, &r);
        r.unbalance = 0;
        r.linear_bearings = lin;
        r.solver.transient_revs = 0;
        r.solver.record_revs = 32;
        rotor_response out;
        run(s, &r, NULL, &out);
        double worst = 0;
        for (int k = 0; k < out.n_samples; k++)
            worst = fmax(worst, hypot(out.x[0][k] - xs[d1], out.y[0][k] - xs[d1 + 1]));
        double lim = lin ? 1e-9 * sag : 1e-2 * sag;
        print_message("measured: linear_bearings=%d moved %.2e of the sag from rest\n", lin,
                      worst / sag);
        if (worst > lim)
            fail_msg("linear_bearings=%d: moved %.3g m from rest (limit %.3g m)", lin, worst, lim);
        rotor_response_free(&out);
    }
    rotor_system_free(s);
}

/* The band solver (large meshes) and the dense explicit inverse solve the
 * same step: the orbits agree to rounding on the preset and on a
 * 16-element mesh, with rub and pitch active.  The rubbing orbit amplifies
 * rounding (1e-9 of the amplitude after 28 revolutions), so the bound is
 * 1e-7; a wrong band entry would show at order one. */
static void test_banded_step_equals_dense(void **state)
{
    (void)state;
    for (int split = 1; split <= 4; split *= 4) {
        rotor_model m, p;
        rotor_model_paper(&p);
        m = p;
        m.n_elements = m.shafts[0].n_elements = 4 * split;
        for (int e = 0; e < 4; e++)
            for (int q = 0; q < split; q++)
                m.elements[e * split + q] = (rotor_element){.L = p.elements[e].L / split, .R = 0.025};
        m.disks[0].node = split + 1;
        m.disks[1].node = 3 * split + 1;
        m.bearings[1].node = 4 * split + 1;
        m.disks[0].rub_on = m.disks[1].rub_on = 1;
        rotor_system *s = make(&m);
        rotor_response out[2];
        int saved = rotor_newmark_banded_min_dof;
        for (int k = 0; k < 2; k++) {
            rotor_newmark_banded_min_dof = k == 0 ? 1 << 30 : 0;
            rotor_run r;
            rotor_run_defaults(s, 2400, &r);
            r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
            r.maneuver.G = 5;
            r.solver.transient_revs = 20;
            r.solver.record_revs = 8;
            run(s, &r, NULL, &out[k]);
        }
        rotor_newmark_banded_min_dof = saved;
        double worst = 0, amp = 0;
        for (int i = 0; i < out[0].n_samples; i++) {
            worst = fmax(worst, fabs(out[0].y[0][i] - out[1].y[0][i]));
            amp = fmax(amp, fabs(out[0].y[0][i]));
        }
        print_message("measured: %d DOF, band vs dense max difference %.2e of the amplitude\n",
                      s->n, worst / amp);
        if (worst > 1e-7 * amp)
            fail_msg("%d DOF: band and dense differ by %.3g m", s->n, worst);
        rotor_response_free(&out[0]);
        rotor_response_free(&out[1]);
        rotor_system_free(s);
    }
}

/* The Newton matrix's solve (core/newton.c, also the tangent map's) against
 * LAPACK's dgesv on A = I + S J: sizes 2..12 (the fixed-size 4 and 8 and
 * the general loop), |S J| from 1e-3 (the paper's bearings: no pivoting)
 * to 10 (velocity kinds: rows swapped), and with one connection out of
 * contact (J = 0: the active block).  Tolerance 1e-11 relative to the
 * largest entry of the solution: these matrices have condition numbers
 * below 1e4, so a backward-stable solve is good to ~1e-12.  The
 * factorisation before this test updated its stored multipliers with each
 * row: errors of 5e-8 (|S J| = 1e-3) to 1.2 (|S J| = 10). */
static void test_newton_solve_matches_lapack(void **state)
{
    (void)state;
    unsigned seed = 7;
    double worst = 0;
    for (int m = 2; m <= 12; m += 2)
        for (double sc = 1e-3; sc < 20; sc *= 10)
            for (int off = 0; off < 2; off++) {
                double S[144], J[48], A[144], g[12], x[12];
                int piv[12];
                for (int i = 0; i < m * m; i++)
                    S[i] = sc * ((seed = seed * 1103515245u + 12345u) / 4294967296.0 - 0.5);
                for (int i = 0; i < 2 * m; i++)
                    J[i] = (seed = seed * 1103515245u + 12345u) / 4294967296.0 - 0.5;
                if (off && m > 2)
                    memset(J + 4, 0, 4 * sizeof *J);   /* connection 1 out of contact */
                for (int i = 0; i < m; i++)
                    for (int j = 0; j < m; j++) {
                        int c = j / 2, q = j % 2;
                        A[i * m + j] = (i == j) + S[i * m + 2 * c] * J[4 * c + q] +
                                       S[i * m + 2 * c + 1] * J[4 * c + 2 + q];
                    }
                for (int i = 0; i < m; i++)
                    g[i] = x[i] = (seed = seed * 1103515245u + 12345u) / 4294967296.0 - 0.5;
                newton_matrix nm;
                assert_int_equal(newton_factor(S, J, m, &nm), 0);
                newton_solve(S, J, m, &nm, g);
                assert_int_equal(LAPACKE_dgesv(LAPACK_ROW_MAJOR, m, 1, A, m, piv, x, 1), 0);
                double e = 0, big = 0;
                for (int i = 0; i < m; i++) {
                    e = fmax(e, fabs(g[i] - x[i]));
                    big = fmax(big, fabs(x[i]));
                }
                worst = fmax(worst, e / big);
                if (e > 1e-11 * big)
                    fail_msg("m = %d, |S J| ~ %g%s: solve differs from dgesv by %.3g of %.3g", m,
                             sc, off ? ", one connection out of contact" : "", e, big);
            }
    print_message("measured: Newton solve vs dgesv, worst %.2e relative (tolerance 1e-11)\n",
                  worst);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_response_matches_frequency_domain),
        cmocka_unit_test(test_bearing_loads),
        cmocka_unit_test(test_undamped_energy_conserved),
        cmocka_unit_test(test_halving_dt_converged),
        cmocka_unit_test(test_varying_compliance_order_in_spectrum),
        cmocka_unit_test(test_maneuver_load_vector_by_hand),
        cmocka_unit_test(test_maneuver_static_offsets),
        cmocka_unit_test(test_zero_G_equals_no_attitude),
        cmocka_unit_test(test_rest_stays_at_rest),
        cmocka_unit_test(test_banded_step_equals_dense),
        cmocka_unit_test(test_newton_solve_matches_lapack),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
