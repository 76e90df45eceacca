/* tests/unit/test_stability.c - the tangent map, periodic orbits, Floquet
 * multipliers, Lyapunov exponents and continuation (docs/model.md s13,
 * docs/stability.md).  Each test states its tolerance and why. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "tests/unit/fixtures.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The paper rotor with each element split into `split` (disks and bearings
 * at the same places). */
static void meshed_paper(rotor_model *m, int split)
{
    rotor_model p;
    rotor_model_paper(&p);
    *m = p;
    m->n_elements = m->shafts[0].n_elements = 4 * split;
    for (int e = 0; e < 4; e++)
        for (int q = 0; q < split; q++)
            m->elements[e * split + q] = (rotor_element){.L = p.elements[e].L / split, .R = 0.025};
    m->disks[0].node = split + 1;
    m->disks[1].node = 3 * split + 1;
    m->bearings[1].node = 4 * split + 1;
}

static void pitch(rotor_run *r, double G)
{
    r->maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    r->maneuver.G = G;
    r->maneuver.v = 200;
    r->maneuver.sense = 1;
}

static rotor_integrator *integrator(const rotor_system *s, const rotor_run *r)
{
    rotor_integrator *it = NULL;
    rotor_error err;
    if (rotor_integrator_create(s, r, &it, &err) != ROTOR_OK)
        fail_msg("rotor_integrator_create: %s", err.msg);
    return it;
}

/* ---- the tangent map ---------------------------------------------------------- */

/* The step map from (x0, v0) at angle, `steps` steps: (x, v) into out (2n). */
static void step_map(rotor_integrator *it, int n, const double *x0, const double *v0, double angle,
                     int steps, double *out)
{
    rotor_error err;
    assert_int_equal(rotor_integrator_reset(it, x0, v0, angle, &err), ROTOR_OK);
    for (int k = 0; k < steps; k++)
        if (rotor_integrator_step(it, &err) != ROTOR_OK)
            fail_msg("step: %s", err.msg);
    memcpy(out, rotor_integrator_x(it), sizeof(double) * (size_t)n);
    memcpy(out + n, rotor_integrator_v(it), sizeof(double) * (size_t)n);
}

/* The tangent map of `steps` steps (lift, then the tangent of every step)
 * against central differences of the step map, column by column, on a
 * state in rub contact with the balls loaded.  The error of a column is
 * measured in scaled coordinates (x, v / speed) against the largest column
 * (a wrong term anywhere in a column that matters shows at order one).
 * Perturbation h = 2e-5 of the amplitude: the central difference's
 * truncation is O(h^2) (measured 5e-7 at this h, 100 times less at h / 10),
 * and the Newton tolerance 1e-13 leaves noise ~ 1e-13 / 2e-5 = 5e-9.
 * Tolerance 1e-5.  With fd = 0 only the tangent is made (into *Jout). */
/* With sfd_film >= 0 the rings sit on squeeze-film dampers of that film
 * (docs/supports.md's damper: ROSS's SqueezeFilmDamper example, the ring's
 * k as centring spring): forces that depend on the velocity, through the
 * exact tangent's a1 dF/dzd part. */
static int sfd_film = -1;

static double tangent_error(int split, int steps, int with_fd, double **Jout)
{
    rotor_model m;
    meshed_paper(&m, split);
    m.disks[0].rub_on = m.disks[1].rub_on = 1;
    for (int b = 0; sfd_film >= 0 && b < 2; b++) {
        rotor_bearing *br = &m.bearings[b];
        br->sfd = (rotor_sfd){.on = 1, .R = 0.06477, .L = 0.02286, .c = 7.62e-5,
                              .mu = 0.02797, .cavitation = (rotor_cavitation)sfd_film,
                              .k = br->ring_k, .p_cav = 101325};
        br->ring_k = br->ring_c = 0;
    }
    rotor_system *s = make(&m);
    int n = s->n, N = 2 * n;
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    pitch(&r, 5);
    r.solver.tol = 1e-13;
    rotor_integrator *it = integrator(s, &r);
    rotor_error err;
    for (int k = 0; k < 256 * 20 + 37; k++)
        assert_int_equal(rotor_integrator_step(it, &err), ROTOR_OK);
    /* the state is in contact: rub at both disks, balls loaded */
    int rubbing = 0;
    for (int c = 0; c < integrator_conn_count(it); c++) {
        const rotor_conn *cn = integrator_conn(it, c);
        double z[2], F[2];
        conn_relative(cn, rotor_integrator_x(it), z);
        rubbing += cn->kind == &conn_kind_rub && cn->kind->force(cn, z, NULL, F, NULL, NULL);
    }
    assert_int_equal(rubbing, 2);
    double *x0 = malloc(sizeof(double) * (size_t)n), *v0 = malloc(sizeof(double) * (size_t)n);
    memcpy(x0, rotor_integrator_x(it), sizeof(double) * (size_t)n);
    memcpy(v0, rotor_integrator_v(it), sizeof(double) * (size_t)n);
    double angle = rotor_integrator_angle(it), X = 0;
    for (int i = 0; i < n; i++)
        if (rotor_layout_translational(&s->layout, i))
            X = fmax(X, fabs(x0[i]));
    /* the tangent: unit perturbations of every component */
    rotor_tangents tg;
    assert_int_equal(rotor_integrator_reset(it, x0, v0, angle, &err), ROTOR_OK);
    assert_int_equal(rotor_tangents_init(&tg, it, N, NULL, &err), ROTOR_OK);
    for (int k = 0; k < steps; k++) {
        assert_int_equal(rotor_integrator_step(it, &err), ROTOR_OK);
        assert_int_equal(rotor_tangents_step(&tg, &err), ROTOR_OK);
    }
    double *J = malloc(sizeof(double) * (size_t)N * N);
    rotor_tangents_get(&tg, J);
    rotor_tangents_release(&tg);
    if (!with_fd) {
        *Jout = J;
        free(x0);
        free(v0);
        rotor_integrator_free(&it);
        rotor_system_free(s);
        return 0;
    }
    double *sp = malloc(sizeof(double) * (size_t)N), *sm = malloc(sizeof(double) * (size_t)N),
           *xs = malloc(sizeof(double) * (size_t)n), *vs = malloc(sizeof(double) * (size_t)n),
           *E = malloc(sizeof(double) * (size_t)N), *C = malloc(sizeof(double) * (size_t)N);
    double W = r.speed, big = 0;
    for (int j = 0; j < N; j++) {
        double h = 2e-5 * X * (j < n ? 1 : W);
        for (int sg = 0; sg < 2; sg++) {
            memcpy(xs, x0, sizeof(double) * (size_t)n);
            memcpy(vs, v0, sizeof(double) * (size_t)n);
            if (j < n)
                xs[j] += sg ? -h : h;
            else
                vs[j - n] += sg ? -h : h;
            step_map(it, n, xs, vs, angle, steps, sg ? sm : sp);
        }
        /* column j in scaled coordinates: row i of v divided by W, a unit
         * of the v column is W units of x */
        double cs = j < n ? 1 : W, e = 0, c = 0;
        for (int i = 0; i < N; i++) {
            double rs = i < n ? 1 : 1 / W;
            double fd = (sp[i] - sm[i]) / (2 * h), tgv = J[(size_t)j * N + i];
            e = fmax(e, fabs(fd - tgv) * rs * cs);
            c = fmax(c, fabs(tgv) * rs * cs);
        }
        E[j] = e;
        C[j] = c;
        big = fmax(big, c);
    }
    double worst = 0;
    for (int j = 0; j < N; j++)
        worst = fmax(worst, E[j] / fmax(C[j], 1e-3 * big));
    free(x0);
    free(v0);
    if (Jout)
        *Jout = J;
    else
        free(J);
    free(sp);
    free(sm);
    free(xs);
    free(vs);
    free(E);
    free(C);
    rotor_integrator_free(&it);
    rotor_system_free(s);
    return worst;
}

static void test_tangent_matches_finite_differences(void **state)
{
    (void)state;
    /* the dense step on 4 elements over one and four steps (the
     * acceleration rows propagated), and on 16 elements (72 DOF) */
    const int cases[3][2] = {{1, 1}, {1, 4}, {4, 1}};
    int saved = rotor_newmark_banded_min_dof;
    rotor_newmark_banded_min_dof = 1 << 30;
    for (int c = 0; c < 3; c++) {
        double e = tangent_error(cases[c][0], cases[c][1], 1, NULL);
        print_message("measured: %d elements, %d step(s): tangent vs central differences, "
                      "max column error %.2e (tolerance 1e-5)\n",
                      4 * cases[c][0], cases[c][1], e);
        if (!(e <= 1e-5)) {
            rotor_newmark_banded_min_dof = saved;
            fail_msg("tangent and finite differences differ by %.3g", e);
        }
    }
    /* the band step's tangent (meshes of 64 DOF and more) is the dense
     * one's: the two steps agree to rounding (test_banded_step_equals_dense),
     * so their tangents must agree to rounding too, 1e-9 of the largest
     * entry (a wrong band term would be of order one) */
    double *Jd = NULL, *Jb = NULL;
    tangent_error(4, 2, 0, &Jd);
    rotor_newmark_banded_min_dof = 0;
    tangent_error(4, 2, 0, &Jb);
    rotor_newmark_banded_min_dof = saved;
    int N = 2 * 72;
    double d = 0, big = 0;
    for (int i = 0; i < N * N; i++) {
        d = fmax(d, fabs(Jd[i] - Jb[i]));
        big = fmax(big, fabs(Jd[i]));
    }
    print_message("measured: 16 elements, 2 steps: band vs dense tangent %.2e of the largest "
                  "entry (tolerance 1e-9)\n", d / big);
    if (!(d <= 1e-9 * big))
        fail_msg("band and dense tangents differ by %.3g of the largest entry", d / big);
    free(Jd);
    free(Jb);
}

/* The same check with the rings on squeeze-film dampers (2 pi and pi
 * films): the damper's force depends on the ring's velocity, so the step's
 * tangent carries dF/dz + a1 dF/dzd (docs/stability.md s1); a missing or
 * mis-signed velocity part is an error of order one in the v columns. */
static void test_tangent_with_dampers_matches_finite_differences(void **state)
{
    (void)state;
    const rotor_cavitation films[2] = {ROTOR_CAVITATION_FULL, ROTOR_CAVITATION_PI};
    for (int f = 0; f < 2; f++) {
        sfd_film = (int)films[f];
        double e = tangent_error(1, 4, 1, NULL);
        sfd_film = -1;
        print_message("measured: SFDs (%s film), 4 steps: tangent vs central differences, "
                      "max column error %.2e (tolerance 1e-5)\n",
                      f == 0 ? "2 pi" : "pi", e);
        if (!(e <= 1e-5))
            fail_msg("with dampers, tangent and finite differences differ by %.3g", e);
    }
}

/* ---- Floquet multipliers of a linear rotor ------------------------------------- */

/* The largest relative error over the Campbell modes with |lambda| dt <=
 * 0.1 at the coarse step of |mu - exp(lambda T)|, relative to the leading
 * term N |lambda dt|^3 / 12 of the trapezoidal rule; each mode's error
 * into err[] (NAN where the mode is not counted). */
static double floquet_error(const rotor_system *s, double speed, int spr, int nm,
                            const rotor_campbell_mode *modes, double *err_out)
{
    rotor_run r;
    rotor_run_defaults(s, speed, &r);
    r.solver.steps_per_rev = spr;
    r.solver.transient_revs = 4;
    rotor_periodic_config cfg = {.dof = -1};
    rotor_periodic p;
    rotor_error err;
    assert_int_equal(rotor_periodic_solve(s, &r, &cfg, NULL, &p, NULL, NULL, NULL, &err), ROTOR_OK);
    assert_true(p.converged);
    assert_int_equal(p.period_revs, 1);   /* linear bearings: the unbalance alone */
    double worst = 0, dt128 = 2 * M_PI / (speed * 128);
    for (int k = 0; k < nm; k++) {
        double wn = modes[k].freq / sqrt(1 - modes[k].zeta * modes[k].zeta);
        double complex lam = -modes[k].zeta * wn + I * modes[k].freq, mu = cexp(lam * p.period_s);
        err_out[k] = NAN;
        if (cabs(lam) * dt128 > 0.1)
            continue;
        double best = INFINITY;
        for (int j = 0; j < p.floquet.n; j++)
            best = fmin(best, cabs(p.floquet.mu[j].re + I * p.floquet.mu[j].im - mu));
        err_out[k] = best / cabs(mu);
        double z = cabs(lam) * 2 * M_PI / (speed * spr);
        worst = fmax(worst, err_out[k] / (spr * z * z * z / 12));
    }
    rotor_periodic_free(&p);
    return worst;
}

/* Linear rotor (linear bearings, no rub): the monodromy's multipliers are
 * exp(lambda_i T) of the Campbell eigenvalues, with an error that falls as
 * dt^2: the trapezoidal rule's amplification is exp(z - z^3/12 + ...), so
 * over N steps the relative error is N |z|^3 / 12.  Each mode's error
 * ratio between 128 and 256 steps per revolution must be 4 +- 10% (the
 * next term is O(z^2) smaller), and each error at most 1.1 times that
 * leading term (a wrong multiplier would be far off it). */
static void test_floquet_linear_rotor_matches_campbell(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    rotor_system *s = make(&m);
    double speed = 1000;
    rotor_campbell_mode modes[64];
    int nm = 0;
    rotor_error err;
    assert_int_equal(rotor_campbell_point(s, speed, NULL, ROTOR_LINEARISE_REST,
                                          64, ROTOR_CAMPBELL_MAX_ZETA,
                                          modes, NULL, &nm, &err), ROTOR_OK);
    double e128[64], e256[64];
    double w128 = floquet_error(s, speed, 128, nm, modes, e128);
    double w256 = floquet_error(s, speed, 256, nm, modes, e256);
    int counted = 0;
    for (int k = 0; k < nm; k++) {
        if (isnan(e128[k]))
            continue;
        counted++;
        double ratio = e128[k] / e256[k];
        print_message("measured: mode %d (%.1f rad/s): |mu - exp(lambda T)| / |mu| = %.3e (128 "
                      "steps/rev), %.3e (256), ratio %.3f\n",
                      k, modes[k].freq, e128[k], e256[k], ratio);
        if (fabs(ratio - 4) > 0.4)
            fail_msg("mode %d: error ratio %.3f, not the 4 of dt^2", k, ratio);
    }
    assert_true(counted >= 4);
    print_message("measured: largest error / (N |z|^3 / 12): %.3f (128), %.3f (256)\n", w128,
                  w256);
    if (!(w128 <= 1.1 && w256 <= 1.1))
        fail_msg("multipliers differ from exp(lambda T) by %.3g, %.3g of the trapezoidal "
                 "rule's error", w128, w256);
    rotor_system_free(s);
}

/* The Lyapunov exponents of the linear rotor are the real parts of its
 * state-space eigenvalues.  At 600 rad/s over 512 revolutions, k = 4: the
 * two first pairs (594 and 601 rad/s) have real parts -10.710 (twice) and
 * -10.774 (twice), 0.064 1/s apart, which a 3 s record cannot separate (the
 * mixing decays as exp(-0.064 t)), while the next pair is 6.6 1/s below.
 * So: lambda1 within its error estimate (an error below 1%, so that the
 * check has teeth), the sum of the four (the growth of the 4-dimensional
 * subspace, which converges at the 6.6 1/s gap) within 1% of the sum of
 * the real parts (what remains is the finite-record oscillation of the
 * 4-volume, measured 0.45%), and each exponent within the real parts'
 * range widened by its error. */
static void test_lyapunov_linear_rotor_real_parts(void **state)
{
    (void)state;
    rotor_model m;
    linear_rotor(&m);
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 600, &r);
    r.solver.transient_revs = 20;
    r.solver.record_revs = 512;
    int N = 2 * s->n;
    double *re = malloc(sizeof(double) * (size_t)N), *im = malloc(sizeof(double) * (size_t)N);
    rotor_error err;
    assert_int_equal(rotor_linearised_eigenvalues(s, &r, re, im, &err), ROTOR_OK);
    rotor_response resp;
    rotor_lyapunov ly;
    assert_int_equal(rotor_response_lyapunov(s, &r, NULL, 4, &resp, &ly, NULL, NULL, NULL, &err),
                     ROTOR_OK);
    double sum = 0, sum_re = 0, hi = re[N - 1], lo = re[N - 4];
    for (int i = 0; i < 4; i++) {
        print_message("measured: lambda_%d = %.4f +- %.4f 1/s, Re(eigenvalue) %.4f\n", i + 1,
                      ly.exponents[i], ly.errors[i], re[N - 1 - i]);
        if (ly.exponents[i] > hi + ly.errors[i] || ly.exponents[i] < lo - ly.errors[i])
            fail_msg("lambda_%d = %.4f outside the real parts %.4f..%.4f (error %.3g)", i + 1,
                     ly.exponents[i], lo, hi, ly.errors[i]);
        sum += ly.exponents[i];
        sum_re += re[N - 1 - i];
    }
    if (fabs(ly.exponents[0] - hi) > ly.errors[0] || !(ly.errors[0] < 0.01 * fabs(hi)))
        fail_msg("lambda1 = %.4f +- %.3g, the real part is %.4f", ly.exponents[0], ly.errors[0], hi);
    print_message("measured: sum of 4 exponents %.4f, of the real parts %.4f\n", sum, sum_re);
    if (fabs(sum - sum_re) > 0.01 * fabs(sum_re))
        fail_msg("sum of 4 exponents %.4f, of the real parts %.4f", sum, sum_re);
    rotor_lyapunov_free(&ly);
    rotor_response_free(&resp);
    free(re);
    free(im);
    rotor_system_free(s);
}

/* ---- shooting ------------------------------------------------------------------- */

/* The paper preset at 1000 rad/s without rub (stable; its honest period
 * is 80 revolutions, ball-pass order 401/80) from a 5-revolution transient:
 * every correction made from residual r < 0.1 leaves at most r^1.8, down
 * to the noise level 1e-10 (a
 * linearly converging iteration of rate 0.1 would leave 0.1 r); and the
 * orbit is the state a long integration reaches: 800 revolutions from the
 * static equilibrium (lambda1 = -11.5 1/s: the transient has decayed by
 * e^-58), within 1e-8 in scaled coordinates. */
static void test_shooting_quadratic_and_matches_long_run(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    rotor_system *s = make(&m);
    int n = s->n, N = 2 * n;
    rotor_run r;
    rotor_run_defaults(s, 1000, &r);
    r.solver.transient_revs = 5;
    rotor_periodic_config cfg = {.dof = -1};
    rotor_periodic p;
    rotor_error err;
    assert_int_equal(rotor_periodic_solve(s, &r, &cfg, NULL, &p, NULL, NULL, NULL, &err), ROTOR_OK);
    assert_true(p.converged);
    assert_int_equal(p.period_revs, 80);
    assert_true(p.floquet.n_unstable == 0);
    int checked = 0;
    for (int k = 0; k + 1 < p.n_history; k++) {
        double a = p.history[k], b = p.history[k + 1];
        print_message("measured: shooting residual %.3e -> %.3e\n", a, b);
        /* below 1e-10 the residual is the integration's own noise (Newton
         * tolerance 1e-10 per step): no rate to read there */
        if (a < 0.1 && b > 1e-10) {
            checked++;
            if (b > pow(a, 1.8))
                fail_msg("residual %.3g -> %.3g: not quadratic", a, b);
        }
    }
    assert_true(checked >= 1);
    double *s_long = malloc(sizeof(double) * (size_t)N);
    assert_int_equal(rotor_periodic_transient(s, &r, 800, s_long, NULL, &err), ROTOR_OK);
    double *d = malloc(sizeof(double) * (size_t)N);
    for (int i = 0; i < N; i++)
        d[i] = s_long[i] - p.s[i];
    double e = variational_residual(n, d, r.speed, p.x_scale);
    print_message("measured: shooting orbit vs 800-revolution integration: %.2e (scaled)\n", e);
    if (!(e < 1e-8))
        fail_msg("the orbit differs from the long run's end state by %.3g", e);
    free(d);
    free(s_long);
    rotor_periodic_free(&p);
    rotor_system_free(s);
}

/* On a stable periodic orbit (the case above), lambda1 from QR over 800
 * revolutions equals ln |mu_max| / T.  Tolerance 2% of |lambda1|: the
 * finite-record bias of a rotating pair is bounded by ln(aspect of its
 * ellipse in the scaled norm, about 2) / record time (5 s) = 0.14 1/s,
 * 1.2% of 11.5; and the difference must lie within the method's own error
 * estimate. */
static void test_lyapunov_equals_floquet_on_stable_orbit(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 1000, &r);
    r.solver.transient_revs = 80;
    rotor_periodic_config cfg = {.dof = -1};
    rotor_periodic p;
    rotor_error err;
    assert_int_equal(rotor_periodic_solve(s, &r, &cfg, NULL, &p, NULL, NULL, NULL, &err), ROTOR_OK);
    assert_true(p.converged);
    r.solver.transient_revs = 300;
    r.solver.record_revs = 800;
    rotor_response resp;
    rotor_lyapunov ly;
    assert_int_equal(rotor_response_lyapunov(s, &r, NULL, 1, &resp, &ly, NULL, NULL, NULL, &err),
                     ROTOR_OK);
    print_message("measured: lambda1 QR %.4f +- %.4f 1/s, Floquet ln|mu|/T %.4f 1/s\n",
                  ly.exponents[0], ly.errors[0], p.lambda1);
    double d = fabs(ly.exponents[0] - p.lambda1);
    if (d > 0.02 * fabs(p.lambda1) || d > ly.errors[0])
        fail_msg("lambda1 %.4f (QR) vs %.4f (Floquet)", ly.exponents[0], p.lambda1);
    rotor_lyapunov_free(&ly);
    rotor_response_free(&resp);
    rotor_periodic_free(&p);
    rotor_system_free(s);
}

/* Lyapunov exponents follow one unbroken trajectory: a run asking for the
 * auto protocol (which would end this converging transient early and
 * extrapolate it) runs the fixed one under the observer, bit for bit. */
static void test_lyapunov_runs_the_fixed_protocol(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 1000, &r);
    r.solver.transient_revs = 120;
    r.solver.record_revs = 64;
    double lam[2];
    long trans[2];
    for (int a = 0; a < 2; a++) {
        r.solver.transient = a ? ROTOR_TRANSIENT_AUTO : ROTOR_TRANSIENT_FIXED;
        rotor_response resp;
        rotor_lyapunov ly;
        rotor_error err;
        assert_int_equal(rotor_response_lyapunov(s, &r, NULL, 1, &resp, &ly, NULL, NULL, NULL,
                                                 &err),
                         ROTOR_OK);
        lam[a] = ly.exponents[0];
        trans[a] = resp.transient_revs_run;
        rotor_lyapunov_free(&ly);
        rotor_response_free(&resp);
    }
    /* without an observer the auto protocol does end this transient early */
    rotor_response resp;
    rotor_error err;
    assert_int_equal(rotor_response_run(s, &r, NULL, &resp, NULL, NULL, NULL, &err), ROTOR_OK);
    print_message("measured: lambda1 %.6f (fixed) %.6f (auto asked), transient %ld / %ld "
                  "revolutions; auto without exponents: %ld\n",
                  lam[0], lam[1], trans[0], trans[1], resp.transient_revs_run);
    assert_true(resp.transient_revs_run < 120);
    rotor_response_free(&resp);
    assert_true(trans[0] == 120 && trans[1] == 120);
    assert_memory_equal(&lam[0], &lam[1], sizeof lam[0]);
    rotor_system_free(s);
}

/* ---- numerical multipliers ------------------------------------------------------- */

/* The paper rotor meshed into 32 elements at 500 rad/s: its overdamped
 * beta K modes (|lambda| ~ 3e8 1/s, |lambda| dt ~ 1e4) give numerical
 * exponents -4 / (|lambda| dt^2) ~ -6 1/s, above the physical -14.4.
 * With the unresolved modes deflated, lambda1 (QR, 512 revolutions) is the
 * physical one: the 4-element rotor's Floquet lambda1 within 1% (the two
 * meshes' lowest modes agree to 0.2%) and within the error estimate plus
 * that 1%; without the deflation it is the numerical one, 20% or more
 * away.  And the Floquet multipliers of the 32-element linear rotor keep
 * none of them: the largest is exp(max Re lambda T) of the resolved modes
 * to 1e-3, while the raw monodromy's largest is a numerical one. */
static void test_numerical_multipliers_removed_32_elements(void **state)
{
    (void)state;
    rotor_error err;
    rotor_model m4;
    rotor_model_paper(&m4);
    rotor_system *s4 = make(&m4);
    rotor_run r4;
    rotor_run_defaults(s4, 500, &r4);
    r4.solver.transient_revs = 80;
    rotor_periodic_config cfg = {.dof = -1};
    rotor_periodic p;
    assert_int_equal(rotor_periodic_solve(s4, &r4, &cfg, NULL, &p, NULL, NULL, NULL, &err),
                     ROTOR_OK);
    assert_true(p.converged);
    double ref = p.lambda1;
    rotor_periodic_free(&p);
    rotor_system_free(s4);

    rotor_model m;
    meshed_paper(&m, 8);
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 500, &r);
    r.solver.transient_revs = 100;
    r.solver.record_revs = 512;
    double lam[2], lerr[2];
    int n_num = 0;
    for (int k = 0; k < 2; k++) {
        rotor_lyapunov_deflate = k == 0;
        rotor_response resp;
        rotor_lyapunov ly;
        rotor_status st = rotor_response_lyapunov(s, &r, NULL, 1, &resp, &ly, NULL, NULL, NULL, &err);
        rotor_lyapunov_deflate = 1;
        assert_int_equal(st, ROTOR_OK);
        lam[k] = ly.exponents[0];
        lerr[k] = ly.errors[0];
        n_num = ly.n_numerical;
        rotor_lyapunov_free(&ly);
        rotor_response_free(&resp);
    }
    print_message("measured: 32 elements, %d unresolved modes: lambda1 %.4f +- %.4f deflated, "
                  "%.4f +- %.4f raw; 4-element Floquet %.4f 1/s\n",
                  n_num, lam[0], lerr[0], lam[1], lerr[1], ref);
    assert_true(n_num > 0);
    if (fabs(lam[0] - ref) > 0.01 * fabs(ref) + lerr[0] || fabs(lam[0] - ref) > 0.01 * fabs(ref) * 2)
        fail_msg("deflated lambda1 %.4f, physical %.4f", lam[0], ref);
    if (!(fabs(lam[1] - ref) > 0.2 * fabs(ref)))
        fail_msg("without deflation lambda1 %.4f is not the numerical one (physical %.4f)", lam[1],
                 ref);
    rotor_system_free(s);

    /* Floquet: the linear 32-element rotor over one revolution */
    rotor_model ml;
    meshed_paper(&ml, 8);
    for (int b = 0; b < 2; b++) {
        rotor_bearing *br = &ml.bearings[b];
        br->type = ROTOR_BEARING_LINEAR;
        br->kxx = br->kyy = 2e7;
        br->cxx = br->cyy = 0;
    }
    rotor_system *sl = make(&ml);
    rotor_run rl;
    rotor_run_defaults(sl, 500, &rl);
    rl.solver.transient_revs = 2;
    assert_int_equal(rotor_periodic_solve(sl, &rl, &cfg, NULL, &p, NULL, NULL, NULL, &err),
                     ROTOR_OK);
    int N = 2 * sl->n;
    double *re = malloc(sizeof(double) * (size_t)N), *im = malloc(sizeof(double) * (size_t)N);
    assert_int_equal(rotor_linearised_eigenvalues(sl, &rl, re, im, &err), ROTOR_OK);
    double dt = 2 * M_PI / (500.0 * rl.solver.steps_per_rev), remax = -INFINITY;
    for (int i = 0; i < N; i++)
        if (hypot(re[i], im[i]) * dt <= ROTOR_RESOLVED_LAMBDA_DT)
            remax = fmax(remax, re[i]);
    double want = exp(remax * p.period_s), got = hypot(p.floquet.mu[0].re, p.floquet.mu[0].im);
    print_message("measured: 32-element linear rotor: |mu_max| %.6f, exp(max Re lambda T) %.6f, "
                  "%d numerical multipliers removed (largest %.4f)\n",
                  got, want, p.floquet.n_numerical, p.floquet.numerical_max);
    if (fabs(got - want) > 1e-3 * want)
        fail_msg("largest physical multiplier %.6f, expected %.6f", got, want);
    assert_true(p.floquet.numerical_max > want);   /* they would have been the largest */
    rotor_periodic_free(&p);
    free(re);
    free(im);
    rotor_system_free(sl);
}

/* ---- chaos --------------------------------------------------------------------- */

/* The paper's pitch G = 2 rub case at 620 rad/s (in the chaotic window of
 * its bifurcation diagram): lambda1 > 0 beyond its error at 256 and at 512
 * steps per revolution, the two within their combined errors. */
static void test_chaotic_point_positive_lambda1_dt_halving(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].rub_on = m.disks[1].rub_on = 1;
    rotor_system *s = make(&m);
    double lam[2], e[2];
    for (int k = 0; k < 2; k++) {
        rotor_run r;
        rotor_run_defaults(s, 620, &r);
        pitch(&r, 2);
        r.solver.steps_per_rev = 256 << k;
        r.solver.record_revs = 256;
        rotor_response resp;
        rotor_lyapunov ly;
        rotor_error err;
        assert_int_equal(rotor_response_lyapunov(s, &r, NULL, 1, &resp, &ly, NULL, NULL, NULL, &err),
                         ROTOR_OK);
        lam[k] = ly.exponents[0];
        e[k] = ly.errors[0];
        print_message("measured: %d steps/rev: lambda1 = %.2f +- %.2f 1/s\n", 256 << k, lam[k],
                      e[k]);
        if (!(lam[k] - e[k] > 0))
            fail_msg("lambda1 %.3g +- %.3g is not positive beyond its error", lam[k], e[k]);
        rotor_lyapunov_free(&ly);
        rotor_response_free(&resp);
    }
    if (fabs(lam[0] - lam[1]) > e[0] + e[1])
        fail_msg("lambda1 %.3g at dt, %.3g at dt/2", lam[0], lam[1]);
    rotor_system_free(s);
}

/* ---- period doubling ------------------------------------------------------------- */

/* The rub case of docs/stability.md: the paper's shaft and disks on linear
 * bearings (2e7 N/m, 2000 N s/m), frictionless rub at both disks, pitch
 * G = 5, 2500 rad/s; the parameter is the rub clearance delta. */
static rotor_status apply_delta(void *ctx, double v, rotor_point *p, rotor_error *err)
{
    (void)ctx;
    (void)err;
    for (int d = 0; d < p->model.n_disks; d++)
        p->model.disks[d].rub_delta = v;
    return ROTOR_OK;
}

static void pd_case(rotor_point *p)
{
    rotor_model_paper(&p->model);
    for (int b = 0; b < 2; b++) {
        rotor_bearing *br = &p->model.bearings[b];
        br->type = ROTOR_BEARING_LINEAR;
        br->kxx = br->kyy = 2e7;
        br->kxy = br->kyx = 0;
        br->cxx = br->cyy = 2000;
    }
    for (int d = 0; d < 2; d++) {
        p->model.disks[d].rub_on = 1;
        p->model.disks[d].rub_mu = 0;
    }
    rotor_system *s = make(&p->model);
    rotor_run_defaults(s, 2500, &p->run);
    pitch(&p->run, 5);
    rotor_system_free(s);
}

/* A known period doubling: the continuation over the clearance finds it
 * between two points where the multiplier count changes (a real multiplier
 * below -1 after it), located between the last period-1 and the first
 * period-2 value of a brute-force diagram (step 1e-7 m, 300 revolutions of
 * transient) computed here; the doubled branch starts there, period 2 T,
 * stable. */
static void test_period_doubling_detected(void **state)
{
    (void)state;
    rotor_point *base = malloc(sizeof *base);
    pd_case(base);
    rotor_system *s = make(&base->model);
    int dof = rotor_dof_node(s, 0, base->model.disks[0].node) + 1;
    rotor_continuation_config cfg = {.from = 1.40e-5, .to = 1.70e-5, .step = 2e-7,
                                     .max_points = 100, .dof = dof, .doubled = 1};
    rotor_continuation c;
    rotor_error err;
    assert_int_equal(rotor_continuation_run(base, apply_delta, NULL, &cfg, &c, NULL, NULL, NULL,
                                            &err),
                     ROTOR_OK);
    const rotor_branch *br = &c.branch[0];
    int found = -1;
    for (int k = 0; k < br->n_bif; k++)
        if (br->bif[k].type == ROTOR_CRITICAL_PERIOD_DOUBLING)
            found = k;
    assert_true(found >= 0);
    const rotor_bifurcation *x = &br->bif[found];
    const rotor_branch_point *a = &br->points[x->after], *b = &br->points[x->after + 1];
    assert_true(a->param <= x->param && x->param <= b->param);
    assert_true(a->stable && !b->stable);
    assert_true(b->floquet.mu[0].im == 0 && b->floquet.mu[0].re < -1);

    /* the brute-force diagram around it */
    double values[21];
    for (int i = 0; i < 21; i++)
        values[i] = 1.50e-5 + 1e-7 * i;
    rotor_sweep_config sc = {.analysis = ROTOR_ANALYSIS_BIFURCATION, .dof = dof};
    base->run.n_out = 1;
    base->run.out_dof[0] = dof - 1;
    base->run.solver.record_revs = 64;
    rotor_sweep *sw = NULL;
    assert_int_equal(rotor_sweep_create(&sc, base, values, 21, apply_delta, NULL, &sw, &err),
                     ROTOR_OK);
    double last1 = NAN, first2 = NAN;
    for (int i = 0; i < 21; i++) {
        assert_int_equal(rotor_sweep_run_task(sw, i, NULL, &err), ROTOR_OK);
        const rotor_point_result *pr = rotor_sweep_result(sw, i);
        if (pr->regime == ROTOR_REGIME_PERIOD_1)
            last1 = values[i];
        if (pr->regime == ROTOR_REGIME_PERIOD_N && pr->period == 2 && isnan(first2) &&
            !isnan(last1))
            first2 = values[i];
    }
    print_message("measured: period doubling at delta = %.5e m (between %.5e and %.5e); "
                  "brute force: period-1 up to %.5e, period-2 from %.5e\n",
                  x->param, a->param, b->param, last1, first2);
    assert_false(isnan(last1) || isnan(first2));
    if (!(x->param >= last1 && x->param <= first2))
        fail_msg("period doubling at %.5e, brute force between %.5e and %.5e", x->param, last1,
                 first2);
    /* the doubled branch */
    assert_int_equal(c.n_branches, 2);
    assert_int_equal(c.branch[1].period_revs, 2 * br->period_revs);
    assert_true(c.branch[1].n_points >= 2 && c.branch[1].points[0].stable);
    rotor_sweep_free(sw);
    rotor_continuation_free(&c);
    rotor_system_free(s);
    free(base);
}

/* ---- the regime rule --------------------------------------------------------------- */

static void test_regime_from_lambda1(void **state)
{
    (void)state;
    int per;
    /* beyond the error: chaotic, whatever the heuristic said */
    assert_int_equal(rotor_regime_lyapunov(5, 1, ROTOR_REGIME_QUASI_PERIODIC, 0, 1, 80, &per),
                     ROTOR_REGIME_CHAOTIC);
    /* within the error of 0: a torus */
    assert_int_equal(rotor_regime_lyapunov(0.5, 1, ROTOR_REGIME_CHAOTIC, 0, 1, 80, &per),
                     ROTOR_REGIME_QUASI_PERIODIC);
    assert_int_equal(rotor_regime_lyapunov(-0.5, 1, ROTOR_REGIME_PERIOD_1, 1, 1, 80, &per),
                     ROTOR_REGIME_QUASI_PERIODIC);
    /* negative: the heuristic's period ... */
    assert_int_equal(rotor_regime_lyapunov(-10, 1, ROTOR_REGIME_PERIOD_N, 2, 1, 80, &per),
                     ROTOR_REGIME_PERIOD_N);
    assert_int_equal(per, 2);
    /* ... or the forcing's when the heuristic found none */
    assert_int_equal(rotor_regime_lyapunov(-10, 1, ROTOR_REGIME_CHAOTIC, 0, 1, 80, &per),
                     ROTOR_REGIME_PERIOD_N);
    assert_int_equal(per, 80);
    /* a quasi-periodic forcing: a stable torus */
    assert_int_equal(rotor_regime_lyapunov(-10, 1, ROTOR_REGIME_PERIOD_1, 1, 0, 0, &per),
                     ROTOR_REGIME_QUASI_PERIODIC_FORCED);
}

void openblas_set_num_threads(int);

int main(void)
{
    /* one OpenBLAS thread, as rotor, rotord and rotor-sweep run: the
     * measured figures printed are then the programs' own */
    openblas_set_num_threads(1);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tangent_matches_finite_differences),
        cmocka_unit_test(test_tangent_with_dampers_matches_finite_differences),
        cmocka_unit_test(test_floquet_linear_rotor_matches_campbell),
        cmocka_unit_test(test_lyapunov_linear_rotor_real_parts),
        cmocka_unit_test(test_shooting_quadratic_and_matches_long_run),
        cmocka_unit_test(test_lyapunov_equals_floquet_on_stable_orbit),
        cmocka_unit_test(test_lyapunov_runs_the_fixed_protocol),
        cmocka_unit_test(test_numerical_multipliers_removed_32_elements),
        cmocka_unit_test(test_chaotic_point_positive_lambda1_dt_halving),
        cmocka_unit_test(test_period_doubling_detected),
        cmocka_unit_test(test_regime_from_lambda1),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
