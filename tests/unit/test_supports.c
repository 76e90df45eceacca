/* Aero-engine supports (issue 16, docs/supports.md): the squeeze-film
 * damper against the closed-form short-bearing forces and a brute-force
 * film, its tangent against central differences, the integrator's
 * velocity path against the same damper in the linear C matrix, a ring at
 * its clearance, flexible casings (stiff limit, action = reaction,
 * gravity and maneuver loads), the layout and band order, Campbell with
 * the damper linearised, and the damping of the first critical speed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "core/internal.h"
#include "tests/unit/fixtures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The damper of the study (docs/supports.md): ROSS's SqueezeFilmDamper
 * example, R = 2.55 in, L = 0.9 in, c = 0.003 in, ISO VG32 at 40 C. */
#define SFD_R 0.06477
#define SFD_L 0.02286
#define SFD_C 7.62e-5
#define SFD_MU 0.02797

static double coef_of(double mu, double R, double L, double c)
{
    return mu * R * L * L * L / (c * c * c);
}

/* The paper's rings held by SFDs with the paper's ring stiffness as the
 * centring spring and no ring damper. */
static void paper_on_sfds(rotor_model *m, rotor_cavitation cav)
{
    rotor_model_paper(m);
    for (int b = 0; b < 2; b++) {
        rotor_bearing *br = &m->bearings[b];
        br->sfd = (rotor_sfd){.on = 1, .R = SFD_R, .L = SFD_L, .c = SFD_C, .mu = SFD_MU,
                              .cavitation = cav, .k = br->ring_k, .p_cav = 101325};
        br->ring_k = 0;
        br->ring_c = 0;
    }
}

static void run(const rotor_system *s, const rotor_run *r, rotor_response *out)
{
    rotor_error err;
    if (rotor_response_run(s, r, NULL, out, NULL, NULL, NULL, &err) != ROTOR_OK)
        fail_msg("rotor_response_run: %s", err.msg);
}

/* ---- the film forces -------------------------------------------------------- */

/* A circular centred orbit of radius eps c whirling at w, at orbit angle
 * phi: z = eps c (cos, sin), zd = eps c w (-sin, cos).  The internal force
 * F is minus the film force on the journal, so in the orbit's (r, t)
 * frame the closed forms read F_r = +(mu R L^3/c^2) 2 eps^2 w /
 * (1 - eps^2)^2, F_t = +(mu R L^3/c^2) pi eps w / (2 (1 - eps^2)^1.5) for
 * the pi film; F_r = 0 and twice F_t for the 2 pi film.  Tolerance 1e-11
 * relative: the forces are closed-form, so only rounding remains (the
 * largest amplification, 1/(1 - eps^2)^2.5 at eps = 0.95, is 340). */
static void test_sfd_circular_orbit_closed_form(void **state)
{
    (void)state;
    const double eps_list[] = {0.05, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95};
    const double w = 1500, c = SFD_C, k = SFD_MU * SFD_R * pow(SFD_L, 3) / (c * c);
    double coef = coef_of(SFD_MU, SFD_R, SFD_L, c), worst = 0;
    for (size_t i = 0; i < sizeof eps_list / sizeof *eps_list; i++) {
        double e = eps_list[i], s2 = 1 - e * e;
        double Fr_pi = k * 2 * e * e * w / (s2 * s2), Ft_pi = k * M_PI * e * w / (2 * pow(s2, 1.5));
        for (int q = 0; q < 5; q++) {
            double phi = -2.0 + 1.3 * q;
            double z[2] = {e * c * cos(phi), e * c * sin(phi)};
            double zd[2] = {-e * c * w * sin(phi), e * c * w * cos(phi)};
            for (int full = 0; full <= 1; full++) {
                double F[2];
                assert_int_equal(conn_sfd_force(c, coef, full, z, zd, F, NULL, NULL), 1);
                double Fr = F[0] * cos(phi) + F[1] * sin(phi);
                double Ft = -F[0] * sin(phi) + F[1] * cos(phi);
                double er = full ? fabs(Fr) / Ft_pi : fabs(Fr - Fr_pi) / Fr_pi;
                double et = fabs(Ft - (full ? 2 : 1) * Ft_pi) / Ft_pi;
                worst = fmax(worst, fmax(er, et));
                if (er > 1e-11 || et > 1e-11)
                    fail_msg("eps %g phi %g %s film: F_r %.15g F_t %.15g against %.15g %.15g",
                             e, phi, full ? "full" : "pi", Fr, Ft, full ? 0.0 : Fr_pi,
                             (full ? 2 : 1) * Ft_pi);
            }
        }
    }
    print_message("measured: circular orbits, eps 0.05..0.95, both films: largest relative "
                  "error %.2e (tolerance 1e-11)\n", worst);
    /* the figures of docs/supports.md: eps = 0.5, w = 1000 rad/s */
    double e = 0.5, z[2] = {e * c, 0}, zd[2] = {0, e * c * 1000}, F[2];
    conn_sfd_force(c, coef, 0, z, zd, F, NULL, NULL);
    print_message("measured: eps 0.5, 1000 rad/s, pi film: F_r %.6g N (closed form %.6g), "
                  "F_t %.6g N (closed form %.6g)\n",
                  F[0], k * 2 * e * e * 1000 / pow(1 - e * e, 2), F[1],
                  k * M_PI * e * 1000 / (2 * pow(1 - e * e, 1.5)));
    conn_sfd_force(c, coef, 1, z, zd, F, NULL, NULL);
    print_message("measured: eps 0.5, 1000 rad/s, full film: F_r %.3g N, F_t %.6g N\n", F[0],
                  F[1]);
}

/* The pi film by its definition, independently of the closed form: the
 * short-bearing pressure p = (6 mu/h^3)(zd.n)(L^2/4 - x^2) kept only where
 * positive, integrated over a fine theta grid (midpoint rule, 400000
 * points; the kink at the film's edge makes it second order, ~1e-11).
 * Arbitrary positions and velocities, not only circular orbits.
 * Tolerance 1e-8 of |F|.  The lowest film pressure (the cavitation
 * statistic) against the same grid. */
static void brute_force(double c, double R, double L, double mu, int full, const double z[2],
                        const double zd[2], double F[2])
{
    enum { N = 400000 };
    double fx = 0, fy = 0, h = 2 * M_PI / N;
    for (int k = 0; k < N; k++) {
        double th = (k + 0.5) * h, cn = cos(th), sn = sin(th);
        double hh = c - z[0] * cn - z[1] * sn, v = zd[0] * cn + zd[1] * sn;
        double P = mu * L * L * L * v / (hh * hh * hh);   /* int p over the land */
        if (!full && P < 0)
            P = 0;
        fx += P * cn * R * h;   /* the film pushes the journal with -P n R dtheta */
        fy += P * sn * R * h;
    }
    F[0] = fx;   /* the internal force: minus the film's */
    F[1] = fy;
}

static void test_sfd_matches_brute_force_film(void **state)
{
    (void)state;
    const double c = SFD_C, coef = coef_of(SFD_MU, SFD_R, SFD_L, c);
    const double states[][4] = {
        {0.3, -0.1, 0.4, 0.7}, {-0.55, 0.2, -0.2, -1.0}, {0.0, 0.0, 1.0, 0.3},
        {0.1, 0.78, 0.05, -0.9}, {-0.6, -0.6, 1.0, -1.0}, {0.85, 0.1, -0.3, 0.2},
    };
    double worst = 0;
    for (size_t i = 0; i < sizeof states / sizeof *states; i++) {
        double z[2] = {states[i][0] * c, states[i][1] * c};
        double zd[2] = {states[i][2] * c * 1000, states[i][3] * c * 1000};
        for (int full = 0; full <= 1; full++) {
            double F[2], B[2];
            conn_sfd_force(c, coef, full, z, zd, F, NULL, NULL);
            brute_force(c, SFD_R, SFD_L, SFD_MU, full, z, zd, B);
            double err = hypot(F[0] - B[0], F[1] - B[1]) / hypot(B[0], B[1]);
            worst = fmax(worst, err);
            if (err > 1e-8)
                fail_msg("state %zu %s film: F (%.12g, %.12g) brute force (%.12g, %.12g)", i,
                         full ? "full" : "pi", F[0], F[1], B[0], B[1]);
        }
        /* the lowest mid-land pressure, 1.5 mu L^2 (zd.n)/h^3, against the
         * same grid's smallest value (to 1e-9: the grid's own error) */
        double pmin = INFINITY;
        for (int k = 0; k < 400000; k++) {
            double th = 2 * M_PI * k / 400000, cn = cos(th), sn = sin(th);
            double hh = c - z[0] * cn - z[1] * sn;
            pmin = fmin(pmin, 1.5 * SFD_MU * SFD_L * SFD_L * (zd[0] * cn + zd[1] * sn) /
                                  (hh * hh * hh));
        }
        double pm = conn_sfd_min_pressure(c, SFD_L, SFD_MU, z, zd);
        if (!(fabs(pm - pmin) <= 1e-9 * fabs(pmin) && pm <= pmin))
            fail_msg("state %zu: lowest film pressure %.12g Pa, the grid's %.12g Pa", i, pm, pmin);
        /* pi film identities: F(v) - F(-v) is the full film, F(-v) never
         * pulls along v */
        double Fp[2], Fm[2], Ff[2], mzd[2] = {-zd[0], -zd[1]};
        conn_sfd_force(c, coef, 0, z, zd, Fp, NULL, NULL);
        conn_sfd_force(c, coef, 0, z, mzd, Fm, NULL, NULL);
        conn_sfd_force(c, coef, 1, z, zd, Ff, NULL, NULL);
        assert_true(hypot(Fp[0] - Fm[0] - Ff[0], Fp[1] - Fm[1] - Ff[1]) <=
                    1e-10 * hypot(Ff[0], Ff[1]));
        assert_true(Fp[0] * zd[0] + Fp[1] * zd[1] > 0);   /* a damper dissipates */
    }
    print_message("measured: arbitrary states against the brute-force film: largest relative "
                  "error %.2e (tolerance 1e-8)\n", worst);
}

/* The exact tangent against central differences, in displacement and in
 * velocity, at eps from 0 to 0.95 and at velocity directions that put the
 * pi film's edge (the cavitation boundary, where zd.n = 0) anywhere,
 * including right at the thinnest film (zd nearly perpendicular to z),
 * where a difference step moves the boundary across the film's peak.
 * Step 1e-5 of the scale, so the O(h^2) truncation is ~1e-9 relative on
 * these smooth forces; tolerance 1e-6 of the largest tangent entry. */
static double tangent_error(int full, const double z[2], const double zd[2], double *scale)
{
    const double c = SFD_C, coef = coef_of(SFD_MU, SFD_R, SFD_L, c);
    double F[2], Jz[4], Jv[4];
    conn_sfd_force(c, coef, full, z, zd, F, Jz, Jv);
    double hz = 1e-5 * c, hv = 1e-5 * hypot(zd[0], zd[1]), err = 0;
    double mz = 0, mv = 0;
    for (int q = 0; q < 4; q++) {
        mz = fmax(mz, fabs(Jz[q]));
        mv = fmax(mv, fabs(Jv[q]));
    }
    for (int j = 0; j < 2; j++) {
        double zp[2] = {z[0], z[1]}, zm[2] = {z[0], z[1]}, Fp[2], Fm[2];
        zp[j] += hz;
        zm[j] -= hz;
        conn_sfd_force(c, coef, full, zp, zd, Fp, NULL, NULL);
        conn_sfd_force(c, coef, full, zm, zd, Fm, NULL, NULL);
        for (int i = 0; i < 2; i++)
            err = fmax(err, fabs((Fp[i] - Fm[i]) / (2 * hz) - Jz[2 * i + j]) / mz);
        double vp[2] = {zd[0], zd[1]}, vm[2] = {zd[0], zd[1]};
        vp[j] += hv;
        vm[j] -= hv;
        conn_sfd_force(c, coef, full, z, vp, Fp, NULL, NULL);
        conn_sfd_force(c, coef, full, z, vm, Fm, NULL, NULL);
        for (int i = 0; i < 2; i++)
            err = fmax(err, fabs((Fp[i] - Fm[i]) / (2 * hv) - Jv[2 * i + j]) / mv);
    }
    *scale = fmax(mz, mv);
    return err;
}

static void test_sfd_tangent_matches_central_differences(void **state)
{
    (void)state;
    const double eps_list[] = {0.0, 0.05, 0.3, 0.6, 0.85, 0.95};
    /* velocity direction relative to z: squeeze in, out, whirl both ways,
     * oblique, and within 1e-3 rad of perpendicular (the film's edge at
     * the thinnest film) */
    const double dirs[] = {0.0, M_PI, 0.5 * M_PI, -0.5 * M_PI, 0.7, -2.2,
                           0.5 * M_PI + 1e-3, 0.5 * M_PI - 1e-3, -0.5 * M_PI + 1e-3};
    double worst = 0, scale = 0;
    int cases = 0;
    for (size_t i = 0; i < sizeof eps_list / sizeof *eps_list; i++)
        for (size_t d = 0; d < sizeof dirs / sizeof *dirs; d++)
            for (int full = 0; full <= 1; full++) {
                double phi = 0.4 + 0.9 * i, e = eps_list[i] * SFD_C, v = 0.05;
                double z[2] = {e * cos(phi), e * sin(phi)};
                double zd[2] = {v * cos(phi + dirs[d]), v * sin(phi + dirs[d])};
                double err = tangent_error(full, z, zd, &scale);
                cases++;
                worst = fmax(worst, err);
                if (err > 1e-6)
                    fail_msg("eps %g direction %g %s film: tangent error %.3g of its largest "
                             "entry %.3g", eps_list[i], dirs[d], full ? "full" : "pi", err,
                             scale);
            }
    print_message("measured: SFD tangent vs central differences, %d states: largest error "
                  "%.2e of the largest entry (tolerance 1e-6)\n", cases, worst);
}

/* ---- the integrator's velocity path ------------------------------------------ */

/* A linear viscous damper ring - ground written as a velocity kind: the
 * same damper as the ring's c in the C matrix, through the other path. */
static double damper_c = 0;

static int damper_collect(const rotor_system *sys, const rotor_run *run, double angle,
                          rotor_conn *out, int max)
{
    (void)run;
    (void)angle;
    int n = 0;
    for (int b = 0; b < sys->model.n_bearings; b++) {
        if (sys->layout.ring[b] < 0)
            continue;
        if (n >= max)
            return -1;
        memset(&out[n], 0, sizeof out[n]);
        out[n].kind = rotor_conn_extra_kind;
        out[n].index = b;
        out[n].a = sys->layout.ring[b];
        out[n].b = -1;
        n++;
    }
    return n;
}

static int damper_force(const rotor_conn *c, const double z[2], const double zd[2], double F[2],
                        double Jz[4], double Jv[4])
{
    (void)c;
    (void)z;
    F[0] = damper_c * zd[0];
    F[1] = damper_c * zd[1];
    if (Jz)
        memset(Jz, 0, 4 * sizeof *Jz);
    if (Jv) {
        Jv[0] = Jv[3] = damper_c;
        Jv[1] = Jv[2] = 0;
    }
    return 1;
}

static const rotor_conn_kind damper_kind = {
    .name = "test-damper", .at_rest = 0, .velocity = 1, .collect = damper_collect,
    .force = damper_force,
};

/* Pitch G = 5, rub on both disks (so the velocity kind shares the Newton
 * system with the ball bearings and the rubs), 40 revolutions: the orbit
 * and the tangent map (docs/model.md s13) of the two paths agree to 1e-8
 * (the Newton tolerance is 1e-10 relative per step; the rub run
 * amplifies it over 10,000 steps). */
static void test_velocity_kind_equals_linear_damper(void **state)
{
    (void)state;
    rotor_model a, b;
    rotor_model_paper(&a);
    for (int d = 0; d < 2; d++)
        a.disks[d].rub_on = 1;
    b = a;
    damper_c = a.bearings[0].ring_c;
    b.bearings[0].ring_c = b.bearings[1].ring_c = 0;
    rotor_system *sa = make(&a);
    rotor_conn_extra_kind = &damper_kind;
    rotor_system *sb = make(&b);
    rotor_run r;
    rotor_run_defaults(sa, 2400, &r);
    r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    r.maneuver.G = 5;
    r.solver.transient_revs = 32;
    r.solver.record_revs = 8;
    rotor_response ra, rb;
    rotor_conn_extra_kind = NULL;
    run(sa, &r, &ra);
    rotor_conn_extra_kind = &damper_kind;
    run(sb, &r, &rb);
    double worst = 0, amp = 0;
    for (int i = 0; i < ra.n_samples; i++) {
        worst = fmax(worst, fmax(fabs(ra.x[0][i] - rb.x[0][i]), fabs(ra.y[0][i] - rb.y[0][i])));
        amp = fmax(amp, hypot(ra.x[0][i], ra.y[0][i]));
    }
    print_message("measured: damper as velocity kind vs in C: orbit difference %.2e of the "
                  "amplitude (tolerance 1e-8)\n", worst / amp);
    if (worst > 1e-8 * amp)
        fail_msg("the velocity path differs from the linear damper by %.3g m", worst);
    /* the exact tangent (dF/dz + a1 dF/dzd) keeps Newton's count: without
     * the a1 dF/dzd part the damper's a1 c = 4e8 N/m would be missing */
    double na = (double)ra.newton_iterations / ra.steps, nb = (double)rb.newton_iterations / rb.steps;
    print_message("measured: Newton iterations per step %.3f in C, %.3f as velocity kind\n", na, nb);
    assert_true(nb <= na + 0.05);

    /* the tangent map of one step from the same state, 3 perturbations */
    rotor_integrator *ia = NULL, *ib = NULL;
    rotor_error err;
    rotor_conn_extra_kind = NULL;
    assert_int_equal(rotor_integrator_create(sa, &r, &ia, &err), ROTOR_OK);
    rotor_conn_extra_kind = &damper_kind;
    assert_int_equal(rotor_integrator_create(sb, &r, &ib, &err), ROTOR_OK);
    assert_int_equal(rotor_integrator_reset(ia, ra.x_end, ra.v_end, ra.angle_end, &err), ROTOR_OK);
    assert_int_equal(rotor_integrator_reset(ib, ra.x_end, ra.v_end, ra.angle_end, &err), ROTOR_OK);
    for (int k = 0; k < 5; k++) {
        assert_int_equal(rotor_integrator_step(ia, &err), ROTOR_OK);
        assert_int_equal(rotor_integrator_step(ib, &err), ROTOR_OK);
    }
    int n = sa->n, N = 3 * n;
    double *Va = calloc((size_t)N * 3, sizeof *Va), *Vb = calloc((size_t)N * 3, sizeof *Vb);
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 2 * n; i++)
            Va[(size_t)j * N + i] = 1e-6 * sin(1.0 + i * (j + 1));
    assert_int_equal(rotor_integrator_lift(ia, 3, Va, &err), ROTOR_OK);
    memcpy(Vb, Va, sizeof *Va * (size_t)N * 3);
    assert_int_equal(rotor_integrator_tangent(ia, 3, Va, &err), ROTOR_OK);
    assert_int_equal(rotor_integrator_tangent(ib, 3, Vb, &err), ROTOR_OK);
    double dmax = 0, vmax = 0;
    for (int i = 0; i < N * 3; i++) {
        dmax = fmax(dmax, fabs(Va[i] - Vb[i]));
        vmax = fmax(vmax, fabs(Va[i]));
    }
    print_message("measured: tangent map, velocity kind vs C: difference %.2e of its largest "
                  "entry (tolerance 1e-8)\n", dmax / vmax);
    if (dmax > 1e-8 * vmax)
        fail_msg("tangent maps differ by %.3g of %.3g", dmax, vmax);
    rotor_conn_extra_kind = NULL;
    free(Va);
    free(Vb);
    rotor_integrator_free(&ia);
    rotor_integrator_free(&ib);
    rotor_response_free(&ra);
    rotor_response_free(&rb);
    rotor_system_free(sa);
    rotor_system_free(sb);
}

/* ---- Newton and a kind's domain ------------------------------------------------ */

/* A barrier force F = k z / (1 - |z|^2) with its domain |z| < 1, as a
 * squeeze film behaves near its clearance. */
static int barrier_force(const rotor_conn *c, const double z[2], const double zd[2], double F[2],
                         double Jz[4], double Jv[4])
{
    (void)c;
    (void)zd;
    double r2 = z[0] * z[0] + z[1] * z[1], d = 1 - r2, k = 100;
    F[0] = k * z[0] / d;
    F[1] = k * z[1] / d;
    if (Jz)
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                Jz[2 * i + j] = k * ((i == j) / d + 2 * z[i] * z[j] / (d * d));
    if (Jv)
        memset(Jv, 0, 4 * sizeof *Jv);
    return 1;
}

static int barrier_domain(const rotor_conn *c, const double z[2], char *why, size_t n)
{
    (void)c;
    if (z[0] * z[0] + z[1] * z[1] < 1)
        return 1;
    if (why)
        snprintf(why, n, "outside");
    return 0;
}

static const rotor_conn_kind barrier_kind = {
    .name = "test-barrier", .force = barrier_force, .domain = barrier_domain,
};

/* z - zl + S F(z) = 0 with zl far outside the domain: the predictor (the
 * previous forces, zero) lands outside, Newton restarts from the last
 * step's solution (z on entry) and its overshooting steps are halved back,
 * so it converges inside; without the guard the same iteration converges
 * to the barrier's unphysical root outside (|z| = 5.9).  A domain nothing
 * can reach inside (zgood outside too) is NEWTON_OUT_OF_DOMAIN. */
static void test_newton_pulls_back_into_the_domain(void **state)
{
    (void)state;
    rotor_conn c = {.kind = &barrier_kind, .a = 0, .b = -1};
    double S[4] = {0.05, 0, 0, 0.05}, F[2] = {0, 0}, J[4] = {0}, zd0[2] = {0, 0};
    newton_system ns = {.m = 2, .n_conn = 1, .conns = &c, .S = S, .F = F, .J = J, .zd0 = zd0,
                        .max_iter = 50, .guarded = 1};
    double zl[2] = {3.0, -4.0}, z[2] = {0.1, 0.0};
    int iters = 0;
    double dmax = 0;
    assert_int_equal(newton_iterate(&ns, zl, z, 1e-12, &iters, &dmax), NEWTON_CONVERGED);
    double r = hypot(z[0], z[1]);
    double g0 = z[0] - zl[0] + S[0] * 100 * z[0] / (1 - r * r);
    double g1 = z[1] - zl[1] + S[3] * 100 * z[1] / (1 - r * r);
    print_message("measured: barrier solved inside in %d iterations, |z| = %.6f, residual "
                  "%.1e\n", iters, r, hypot(g0, g1));
    assert_true(r < 1 && hypot(g0, g1) < 1e-9);
    double zu[2] = {0.1, 0.0};
    F[0] = F[1] = 0;
    ns.guarded = 0;
    assert_int_equal(newton_iterate(&ns, zl, zu, 1e-12, &iters, &dmax), NEWTON_CONVERGED);
    assert_true(hypot(zu[0], zu[1]) > 1);
    ns.guarded = 1;
    double zbad[2] = {2.0, 0.0};
    F[0] = F[1] = 0;
    assert_int_equal(newton_iterate(&ns, zl, zbad, 1e-12, &iters, &dmax), NEWTON_OUT_OF_DOMAIN);
    assert_int_equal(ns.bad_conn, 0);
}

/* ---- the damper in a run ---------------------------------------------------- */

/* A ring whose rest is beyond the clearance (damper centred on the
 * housing, a soft centring spring) fails at system creation with that
 * reason; a state with the ring beyond it fails the integrator with that
 * reason, never a NaN. */
static void test_ring_at_clearance_fails_with_reason(void **state)
{
    (void)state;
    rotor_model m;
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    for (int b = 0; b < 2; b++) {
        m.bearings[b].sfd.centre = ROTOR_SFD_CENTRE_AXIS;
        m.bearings[b].sfd.k = 2e6;   /* sag ~ 150 N / 2e6 = 75 um ~ c */
        m.bearings[b].sfd.c = 2e-5;
    }
    rotor_system *s = NULL;
    rotor_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(rotor_system_create(&m, &s, &err), ROTOR_EINVAL);
    assert_non_null(strstr(err.msg, "eccentricity ratio"));
    assert_string_equal(err.field, "bearings.bearing1.ring.sfd");
    print_message("measured: %s\n", err.msg);

    paper_on_sfds(&m, ROTOR_CAVITATION_FULL);
    s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    rotor_integrator *it = NULL;
    assert_int_equal(rotor_integrator_create(s, &r, &it, &err), ROTOR_OK);
    double *x = malloc(sizeof *x * (size_t)s->n);
    memcpy(x, s->x_static, sizeof *x * (size_t)s->n);
    x[s->layout.ring[1] + 1] -= 1.001 * SFD_C;
    memset(&err, 0, sizeof err);
    assert_int_equal(rotor_integrator_reset(it, x, NULL, 0, &err), ROTOR_EDIVERGED);
    assert_non_null(strstr(err.msg, "bearing2: the ring reached its squeeze-film damper's "
                                    "clearance"));
    print_message("measured: %s\n", err.msg);
    free(x);
    rotor_integrator_free(&it);
    rotor_system_free(s);
}

/* Pitch G = 5 with rub on both disks on the SFDs: every step stays inside
 * the clearance and finite, the record names the eccentricity ratio, and
 * the statistics are those of the samples. */
static void test_sfd_run_records_eccentricity(void **state)
{
    (void)state;
    rotor_model m;
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    m.disks[0].rub_on = m.disks[1].rub_on = 1;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    r.maneuver.G = 5;
    r.solver.transient_revs = 60;
    r.solver.record_revs = 16;
    rotor_response out;
    run(s, &r, &out);
    for (int b = 0; b < 2; b++) {
        const rotor_sfd_stats *st = &out.sfd[b];
        assert_true(st->active);
        double mx = 0, mean = 0;
        for (int i = 0; i < out.n_samples; i++) {
            assert_true(isfinite(st->eps[i]) && st->eps[i] >= 0 && st->eps[i] < 1);
            mx = fmax(mx, st->eps[i]);
            mean += st->eps[i] / out.n_samples;
        }
        assert_true(mx == st->eps_max);
        assert_true(fabs(mean - st->eps_mean) <= 1e-12);
        assert_true(st->cavitated_fraction >= 0 && st->cavitated_fraction <= 1);
        print_message("measured: bearing %d on the SFD, pitch G = 5, rub: eps max %.3f mean "
                      "%.3f, cavitated %.2f of the time\n",
                      b + 1, st->eps_max, st->eps_mean, st->cavitated_fraction);
    }
    assert_false(out.sfd[2].active);
    rotor_response_free(&out);
    rotor_system_free(s);
}

/* The full (2 pi) film's linearised damping at a ring offset (zx, zy) in
 * its damper of clearance c, zero velocity: in the eccentricity frame pi (1
 * + 2 eps^2)/s^5 radially and pi/s^3 tangentially (s^2 = 1 - eps^2) times
 * coef, turned to x, y into want (2x2 row-major); returns the radial one. */
static double full_film_damping(double coef, double zx, double zy, double c, double want[4])
{
    double rr = hypot(zx, zy), eps = rr / c, ex = zx / rr, ey = zy / rr, s2e = 1 - eps * eps;
    double crr = coef * M_PI * (1 + 2 * eps * eps) / pow(s2e, 2.5);
    double ctt = coef * M_PI / pow(s2e, 1.5);
    want[0] = crr * ex * ex + ctt * ey * ey;
    want[1] = want[2] = (crr - ctt) * ex * ey;
    want[3] = crr * ey * ey + ctt * ex * ex;
    return crr;
}

/* The linearised damper at rest (docs/supports.md): zero velocity, so no
 * displacement tangent; the damping is mu R L^3/c^3 times the 2 pi film's
 * A (half of it for the pi film, the mean over arc directions).  Centred:
 * pi and pi/2 times coef, isotropic; off-centre (eps), in the eccentricity
 * frame pi (1 + 2 eps^2)/s^5 and pi/s^3.  Then Campbell: the first modes
 * are better damped on the SFDs than on bare rings. */
static void test_sfd_linearised_at_rest(void **state)
{
    (void)state;
    rotor_model m;
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    rotor_system *s = make(&m);
    double coef = coef_of(SFD_MU, SFD_R, SFD_L, SFD_C), eps, C[4];
    assert_int_equal(rotor_system_sfd_static(s, 0, &eps, C), 0);
    assert_true(eps == 0);
    assert_true(fabs(C[0] - 0.5 * M_PI * coef) <= 1e-12 * coef && fabs(C[3] - C[0]) <= 1e-12 * coef);
    assert_true(fabs(C[1]) <= 1e-12 * coef && fabs(C[2]) <= 1e-12 * coef);
    assert_int_equal(rotor_system_sfd_static(s, 2, &eps, C), -1);
    /* off-centre: the full film, centred on the housing axis */
    rotor_model m2;
    paper_on_sfds(&m2, ROTOR_CAVITATION_FULL);
    for (int b = 0; b < 2; b++)
        m2.bearings[b].sfd.centre = ROTOR_SFD_CENTRE_AXIS;
    rotor_system *s2 = make(&m2);
    assert_int_equal(rotor_system_sfd_static(s2, 0, &eps, C), 0);
    int r = s2->layout.ring[0];
    double zx = s2->x_static[r], zy = s2->x_static[r + 1], rr = hypot(zx, zy);
    assert_true(fabs(eps - rr / SFD_C) <= 1e-14);
    double want[4], crr = full_film_damping(coef, zx, zy, SFD_C, want);
    for (int q = 0; q < 4; q++)
        assert_true(fabs(C[q] - want[q]) <= 1e-10 * crr);
    print_message("measured: static eps %.4f (sag %.3g m), linearised damping %.6g / %.6g N s/m\n",
                  eps, rr, crr, coef * M_PI / pow(1 - eps * eps, 1.5));
    /* the damper's part of system_linearised: C into D, a zero into K */
    int n = s2->n;
    double *K = dense_alloc(n, n), *D = dense_alloc(n, n);
    conn_sfd_linearised(s2, s2->x_static, K, D);
    for (int i = 0; i < n * n; i++)
        assert_true(K[i] == 0);
    assert_true(fabs(D[r * n + r] - want[0]) <= 1e-10 * crr);
    assert_true(fabs(D[r * n + r + 1] - want[1]) <= 1e-10 * crr);
    assert_true(fabs(D[(r + 1) * n + r + 1] - want[3]) <= 1e-10 * crr);
    system_linearised(s2, NULL, 0, NULL, NULL, D);
    assert_true(fabs(D[r * n + r] - (s2->C[r * n + r] + want[0])) <= 1e-10 * crr);
    free(K);
    free(D);

    /* Campbell at 0 rad/s: the lowest mode's damping ratio, bare rings
     * (ring c = 0) against the SFDs */
    rotor_model bare;
    rotor_model_paper(&bare);
    bare.bearings[0].ring_c = bare.bearings[1].ring_c = 0;
    rotor_system *sb = make(&bare);
    rotor_campbell_mode ma[8], mb[8];
    int na = 0, nb = 0;
    rotor_error err;
    assert_int_equal(rotor_campbell_point(s, 100, NULL, ROTOR_LINEARISE_REST,
                                          8, ROTOR_CAMPBELL_MAX_ZETA,
                                          ma, NULL, &na, &err), ROTOR_OK);
    assert_int_equal(rotor_campbell_point(sb, 100, NULL, ROTOR_LINEARISE_REST,
                                          8, ROTOR_CAMPBELL_MAX_ZETA,
                                          mb, NULL, &nb, &err), ROTOR_OK);
    print_message("measured: Campbell at 100 rad/s, first mode: zeta %.4f on SFDs, %.4f on "
                  "bare rings (%.1f vs %.1f rad/s)\n",
                  ma[0].zeta, mb[0].zeta, ma[0].freq, mb[0].freq);
    assert_true(ma[0].zeta > 2 * mb[0].zeta);
    rotor_system_free(sb);
    rotor_system_free(s2);
    rotor_system_free(s);
}

/* The damper at an operating point (docs/model.md s6, linearisation
 * "loaded"): in a 5 G pull-up the ring moves off its damper's centre
 * (the full film, centred at rest), and the linearised system's damping at
 * the ring is the off-centre closed form there (as at rest above), not the
 * centred film's pi coef. */
static void test_sfd_linearised_at_operating_point(void **state)
{
    (void)state;
    rotor_model m;
    paper_on_sfds(&m, ROTOR_CAVITATION_FULL);
    rotor_system *s = make(&m);
    rotor_run run;
    rotor_run_defaults(s, 1000, &run);
    run.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    run.maneuver.G = 5;
    int n = s->n, r = s->layout.ring[0];
    rotor_operating_point op;
    op.x = dense_alloc(n, 1);
    rotor_error err;
    assert_int_equal(rotor_operating_point_at(s, &run.maneuver, 1000, &op, &err), ROTOR_OK);
    assert_true(op.sfd[0] && op.sfd[1] && !op.sfd[2]);   /* the slots past the model's: none */
    double coef = coef_of(SFD_MU, SFD_R, SFD_L, SFD_C);
    double zx = op.x[r] - s->sfd_centre[0][0], zy = op.x[r + 1] - s->sfd_centre[0][1];
    double rr = hypot(zx, zy), eps = rr / SFD_C;
    assert_true(fabs(op.sfd_eps[0] - eps) <= 1e-14 && eps > 0.3 && eps < 1);
    double want[4], crr = full_film_damping(coef, zx, zy, SFD_C, want);
    double *D = dense_alloc(n, n), *D0 = dense_alloc(n, n);
    system_linearised(s, &run.maneuver, 1000, &op, NULL, D);
    system_linearised(s, &run.maneuver, 1000, NULL, NULL, D0);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double got = D[(r + i) * n + r + j] - D0[(r + i) * n + r + j];
            double centred = i == j ? M_PI * coef : 0;
            assert_true(fabs(got - (want[2 * i + j] - centred)) <= 1e-9 * crr);
        }
    print_message("measured: pitch G = 5 at 1000 rad/s: bearing 1's ring at eps %.4f of its "
                  "damper, damping yy %.6g N s/m (centred %.6g)\n",
                  eps, want[3], M_PI * coef);
    free(D);
    free(D0);
    free(op.x);
    rotor_system_free(s);
}

/* The first critical speed (docs/supports.md): disk 1's steady unbalance
 * orbit radius (about its mean) over 400..1000 rad/s in steps of 25, then
 * in steps of 5 around the largest, rub off, no maneuver, on bare rings
 * (ring c = 0), on the paper's ring dampers (c_b = 2e3 N s/m), and on the
 * SFDs (ring c = 0, the film instead).  The damper must lower the peak to
 * below 0.8 of the bare rings'; the figures are in the message. */
static double orbit_radius(const rotor_system *s, double W)
{
    rotor_run r;
    rotor_run_defaults(s, W, &r);
    r.solver.steps_per_rev = 64;
    r.solver.transient_revs = 200;
    r.solver.record_revs = 8;
    rotor_response out;
    run(s, &r, &out);
    double mx = 0, my = 0, peak = 0;
    for (int i = 0; i < out.n_samples; i++) {
        mx += out.x[0][i] / out.n_samples;
        my += out.y[0][i] / out.n_samples;
    }
    for (int i = 0; i < out.n_samples; i++)
        peak = fmax(peak, hypot(out.x[0][i] - mx, out.y[0][i] - my));
    rotor_response_free(&out);
    return peak;
}

static double critical_peak(const rotor_model *m, double *at)
{
    rotor_system *s = make(m);
    double peak = 0;
    for (double W = 400; W <= 1000; W += 25) {
        double rr = orbit_radius(s, W);
        if (rr > peak) {
            peak = rr;
            *at = W;
        }
    }
    double w0 = *at;
    for (double W = w0 - 20; W <= w0 + 20; W += 5) {
        double rr = W == w0 ? 0 : orbit_radius(s, W);
        if (rr > peak) {
            peak = rr;
            *at = W;
        }
    }
    rotor_system_free(s);
    return peak;
}

static void test_sfd_lowers_first_critical_peak(void **state)
{
    (void)state;
    rotor_model bare, paper, sfd;
    rotor_model_paper(&paper);
    bare = paper;
    bare.bearings[0].ring_c = bare.bearings[1].ring_c = 0;
    paper_on_sfds(&sfd, ROTOR_CAVITATION_PI);
    double wb = 0, wp = 0, ws = 0;
    double pb = critical_peak(&bare, &wb), pp = critical_peak(&paper, &wp),
           ps = critical_peak(&sfd, &ws);
    print_message("measured: first critical, disk 1 orbit radius peak: bare rings %.2f um at "
                  "%.0f rad/s, ring dampers c_b %.2f um at %.0f, SFDs %.2f um at %.0f "
                  "(%.0f%% of bare)\n",
                  1e6 * pb, wb, 1e6 * pp, wp, 1e6 * ps, ws, 100 * ps / pb);
    if (!(ps < 0.8 * pb))
        fail_msg("the SFDs do not lower the first-critical peak: %.3g m against %.3g m bare", ps,
                 pb);
}

/* ---- casings -------------------------------------------------------------- */

static void add_casing(rotor_model *m, const char *name, double mass, double k, double c)
{
    rotor_casing *cs = &m->casings[m->n_casings++];
    memset(cs, 0, sizeof *cs);
    snprintf(cs->name, sizeof cs->name, "%s", name);
    cs->m = mass;
    cs->kx = cs->ky = k;
    cs->cx = cs->cy = c;
    cs->z = 0.26;
}

/* The layout names the casing DOF after the rings; gravity sags a casing
 * by m g / k_y; a pitch maneuver loads it as every lumped mass (-m G g on
 * its y, docs/model.md s7). */
static void test_casing_layout_gravity_maneuver(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    add_casing(&m, "casing1", 30, 4e7, 1e3);
    rotor_system *s = make(&m);
    assert_int_equal(s->n, 26);
    int c = rotor_dof_casing(s, 0);
    assert_int_equal(c, 24);
    assert_int_equal(rotor_dof_casing(s, 1), -1);
    rotor_dof_info info;
    assert_int_equal(rotor_layout_describe(&s->layout, 25, &info), 0);
    assert_int_equal(info.kind, ROTOR_DOF_CASING);
    assert_int_equal(info.casing, 0);
    assert_int_equal(info.component, 1);
    assert_true(rotor_layout_translational(&s->layout, 25));
    double sag = -30 * m.g / 4e7;
    assert_true(fabs(s->x_static[c + 1] - sag) <= 1e-12 * fabs(sag));
    assert_true(fabs(s->x_static[c]) <= 1e-18);
    double *f = calloc((size_t)s->n, sizeof *f);
    rotor_maneuver mv = {.attitude = ROTOR_ATTITUDE_PITCH, .G = 3, .v = 200, .sense = 1};
    system_maneuver_loads(s, &mv, 2400, f, NULL, NULL);
    assert_true(fabs(f[c + 1] - (-30 * 3 * m.g)) <= 1e-12 * 30 * 3 * m.g);
    assert_true(f[c] == 0);
    free(f);
    rotor_system_free(s);
}

/* A rub run with the stators on a casing, driven step by step: at every
 * step the casing's equation of motion m a + c v + k (x - x_rest) balances
 * minus the rub forces on the disks (action = reaction: the sum of the rub
 * forces on disks and casing is zero), to 1e-6 of the rub force (the
 * Newton tolerance and the Newmark update's rounding). */
static void test_casing_rub_action_equals_reaction(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_paper(&m);
    add_casing(&m, "casing", 20, 5e7, 1.2e3);
    for (int d = 0; d < 2; d++) {
        m.disks[d].rub_on = 1;
        snprintf(m.disks[d].stator_casing, ROTOR_NAME_LEN, "casing");
    }
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    r.maneuver.G = 5;
    rotor_integrator *it = NULL;
    rotor_error err;
    assert_int_equal(rotor_integrator_create(s, &r, &it, &err), ROTOR_OK);
    int c = rotor_dof_casing(s, 0);
    const rotor_casing *cs = &m.casings[0];
    double worst = 0, fmaxrub = 0, cmax = 0;
    long contacts = 0;
    /* pitch G = 5 on the casing mass: the load -m G g and K_B = -m wx^2 */
    double w[3], al[3], acc[3];
    rotor_maneuver_frame(&r.maneuver, m.g, w, al, acc);
    double fa_y = -cs->m * acc[1], kb_y = -cs->m * w[0] * w[0];
    for (int k = 0; k < 256 * 30; k++) {
        assert_int_equal(rotor_integrator_step(it, &err), ROTOR_OK);
        const double *x = rotor_integrator_x(it), *v = rotor_integrator_v(it),
                     *a = rotor_integrator_a(it);
        double fr[2] = {0, 0};   /* rub forces on the disks */
        for (int d = 0; d < 2; d++) {
            int o = rotor_dof_node(s, 0, m.disks[d].node);
            double st[2], f[2];
            rotor_system_stator(s, d, st);
            double ex = x[o] - st[0] - x[c], ey = x[o + 1] - st[1] - x[c + 1];
            contacts += conn_rub_force(m.disks[d].rub_delta, m.disks[d].rub_k_o, m.disks[d].rub_mu,
                                       ex, ey, f, NULL, NULL);
            fr[0] += f[0];
            fr[1] += f[1];
        }
        /* the casing: m a + c v + k x = f_g + f_a + F_casing */
        double Fx = cs->m * a[c] + cs->cx * v[c] + cs->kx * x[c];
        double Fy = cs->m * a[c + 1] + cs->cy * v[c + 1] + (cs->ky + kb_y) * x[c + 1] +
                    cs->m * m.g - fa_y;
        worst = fmax(worst, hypot(Fx + fr[0], Fy + fr[1]));
        fmaxrub = fmax(fmaxrub, hypot(fr[0], fr[1]));
        cmax = fmax(cmax, hypot(x[c], x[c + 1] - s->x_static[c + 1]));
    }
    print_message("measured: rub on a casing, %ld disk-steps in contact, peak rub force %.0f N, "
                  "casing moved %.2f um: |F_casing + F_disks| <= %.2e N (tolerance 1e-6 of the "
                  "peak)\n", contacts, fmaxrub, 1e6 * cmax, worst);
    assert_true(contacts > 1000);
    assert_true(cmax > 1e-6);
    if (worst > 1e-6 * fmaxrub)
        fail_msg("action != reaction: %.3g N against a rub force of %.3g N", worst, fmaxrub);
    rotor_integrator_free(&it);
    rotor_system_free(s);
}

/* A very stiff casing gives the rigid stator's results: pitch G = 5 with
 * rub, the stators on a casing of k = 1e10, 1e12, 1e14 N/m; the orbit's
 * difference from the fixed stator falls as 1/k (the casing's deflection
 * under the rub force, ~1e-10 m at 1e14, amplified by the rub dynamics
 * over the 28 revolutions): by more than 30x per 100x of k, and below
 * 1e-4 of the amplitude at 1e14. */
static void test_stiff_casing_is_rigid_stator(void **state)
{
    (void)state;
    rotor_model base;
    rotor_model_paper(&base);
    base.disks[0].rub_on = base.disks[1].rub_on = 1;
    rotor_system *s0 = make(&base);
    rotor_run r;
    rotor_run_defaults(s0, 2400, &r);
    r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    r.maneuver.G = 5;
    r.solver.transient_revs = 20;
    r.solver.record_revs = 8;
    r.n_out = 2;
    r.out_dof[1] = rotor_dof_node(s0, 0, 4);
    rotor_response ref;
    run(s0, &r, &ref);
    double amp = 0;
    for (int i = 0; i < ref.n_samples; i++)
        amp = fmax(amp, hypot(ref.x[0][i], ref.y[0][i]));
    double diff[3];
    const double ks[3] = {1e10, 1e12, 1e14};
    for (int q = 0; q < 3; q++) {
        rotor_model m = base;
        add_casing(&m, "casing", 20, ks[q], 0);
        for (int d = 0; d < 2; d++)
            snprintf(m.disks[d].stator_casing, ROTOR_NAME_LEN, "casing");
        rotor_system *s = make(&m);
        rotor_response out;
        run(s, &r, &out);
        diff[q] = 0;
        for (int o = 0; o < 2; o++)
            for (int i = 0; i < out.n_samples; i++)
                diff[q] = fmax(diff[q], hypot(out.x[o][i] - ref.x[o][i], out.y[o][i] - ref.y[o][i]));
        rotor_response_free(&out);
        rotor_system_free(s);
    }
    print_message("measured: stiff casing vs rigid stator, orbit difference / amplitude: "
                  "k 1e10 %.2e, 1e12 %.2e, 1e14 %.2e (tolerance 1e-4 at 1e14, 1/k)\n",
                  diff[0] / amp, diff[1] / amp, diff[2] / amp);
    assert_true(diff[2] <= 1e-4 * amp);
    assert_true(diff[2] > 0 && diff[1] > 30 * diff[2] && diff[0] > 30 * diff[1]);
    rotor_response_free(&ref);
    rotor_system_free(s0);
}

/* The band path of large meshes (docs/model.md s9) orders the casing next
 * to the first node attached to it and gives the dense step's result:
 * the paper shaft in 16 elements on SFDs, the stators on a casing that
 * also houses bearing 2's damper. */
static void test_banded_with_casing_and_sfd_equals_dense(void **state)
{
    (void)state;
    rotor_model m, p;
    paper_on_sfds(&p, ROTOR_CAVITATION_PI);
    m = p;
    int split = 4;
    m.n_elements = m.shafts[0].n_elements = 4 * split;
    for (int e = 0; e < 4; e++)
        for (int q = 0; q < split; q++)
            m.elements[e * split + q] = (rotor_element){.L = p.elements[e].L / split, .R = 0.025};
    m.disks[0].node = split + 1;
    m.disks[1].node = 3 * split + 1;
    m.bearings[1].node = 4 * split + 1;
    add_casing(&m, "casing", 20, 5e7, 1e3);
    for (int d = 0; d < 2; d++) {
        m.disks[d].rub_on = 1;
        snprintf(m.disks[d].stator_casing, ROTOR_NAME_LEN, "casing");
    }
    snprintf(m.bearings[1].sfd.housing, ROTOR_NAME_LEN, "casing");
    rotor_system *s = make(&m);
    assert_true(s->n >= rotor_newmark_banded_min_dof);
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
        r.n_out = 2;
        r.out_dof[1] = rotor_dof_casing(s, 0);
        run(s, &r, &out[k]);
    }
    rotor_newmark_banded_min_dof = saved;
    double worst = 0, amp = 0;
    for (int o = 0; o < 2; o++)
        for (int i = 0; i < out[0].n_samples; i++) {
            worst = fmax(worst, fabs(out[0].y[o][i] - out[1].y[o][i]));
            amp = fmax(amp, fabs(out[0].y[o][i]));
        }
    print_message("measured: %d DOF with casing and SFDs, band vs dense %.2e of the amplitude "
                  "(tolerance 1e-7)\n", s->n, worst / amp);
    if (worst > 1e-7 * amp)
        fail_msg("band and dense differ by %.3g m", worst);
    rotor_response_free(&out[0]);
    rotor_response_free(&out[1]);
    rotor_system_free(s);
}

/* Model checks name the member: a damper on an inter-shaft or linear
 * bearing, bad film parameters, an unknown housing or stator casing, a
 * casing without support. */
static void test_model_check_supports(void **state)
{
    (void)state;
    rotor_model m;
    rotor_error err;
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_OK);
    m.bearings[0].sfd.c = 0;
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_EINVAL);
    assert_string_equal(err.field, "bearings.bearing1.ring.sfd");
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    snprintf(m.bearings[1].sfd.housing, ROTOR_NAME_LEN, "nowhere");
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_EINVAL);
    assert_string_equal(err.field, "bearings.bearing2.ring.sfd.housing");
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    m.bearings[0].sfd.k = 0;   /* ring k = 0 too: a free ring */
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_EINVAL);
    assert_string_equal(err.field, "bearings.bearing1.ring.k");
    rotor_model_paper(&m);
    snprintf(m.disks[0].stator_casing, ROTOR_NAME_LEN, "casing");
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_EINVAL);
    assert_string_equal(err.field, "disks.disk1.rub.casing");
    add_casing(&m, "casing", 10, 0, 0);
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_EINVAL);
    assert_string_equal(err.field, "casings.casing");
    m.casings[0].kx = m.casings[0].ky = 1e7;
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_OK);
    linear_rotor(&m);
    m.bearings[0].sfd = (rotor_sfd){.on = 1, .R = 0.05, .L = 0.02, .c = 1e-4, .mu = 0.01};
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_EINVAL);
    assert_string_equal(err.field, "bearings.bearing1.ring.sfd");
}

/* The critical speed map's model (rotor_model_support): the swept bearings
 * become undamped isotropic springs between the same bodies, everything
 * else loses its damping, a damper left as it is is refused. */
static void test_model_support_makes_undamped_springs(void **state)
{
    (void)state;
    rotor_model m;
    rotor_error err;
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    add_casing(&m, "casing", 10, 1e7, 500);
    assert_int_equal(rotor_model_support(&m, 3e7, 0x3u, &err), ROTOR_OK);
    for (int b = 0; b < 2; b++) {
        const rotor_bearing *g = &m.bearings[b];
        assert_int_equal(g->type, ROTOR_BEARING_LINEAR);
        assert_true(g->kxx == 3e7 && g->kyy == 3e7 && g->kxy == 0 && g->kyx == 0);
        assert_true(g->cxx == 0 && g->cyy == 0 && g->cxy == 0 && g->cyx == 0);
        assert_true(g->ring_m == 0 && !g->sfd.on && g->n_table == 0 && g->outer_shaft < 0);
    }
    assert_true(m.casings[0].cx == 0 && m.casings[0].cy == 0 && m.casings[0].kx == 1e7);
    assert_true(m.damping == ROTOR_DAMPING_ALPHA_BETA && m.alpha == 0 && m.beta == 0);
    assert_int_equal(rotor_model_check(&m, &err), ROTOR_OK);
    /* a damper left as it is: refused, naming its bearing */
    paper_on_sfds(&m, ROTOR_CAVITATION_PI);
    assert_int_equal(rotor_model_support(&m, 3e7, 0x1u, &err), ROTOR_EINVAL);
    assert_non_null(strstr(err.msg, "bearing2"));
    /* a ball bearing left as it is keeps its contacts and ring, undamped */
    rotor_model_paper(&m);
    double ring_k = m.bearings[1].ring_k;
    assert_int_equal(rotor_model_support(&m, 1e8, 0x1u, &err), ROTOR_OK);
    assert_int_equal(m.bearings[0].type, ROTOR_BEARING_LINEAR);
    assert_int_equal(m.bearings[1].type, ROTOR_BEARING_BALL);
    assert_true(m.bearings[1].ring_c == 0 && m.bearings[1].ring_k == ring_k &&
                m.bearings[1].Kb > 0);
    /* no stiffness, or a bearing that is not there */
    rotor_model_paper(&m);
    assert_int_equal(rotor_model_support(&m, 0, 0x1u, &err), ROTOR_EINVAL);
    assert_int_equal(rotor_model_support(&m, 1e8, 0x4u, &err), ROTOR_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sfd_circular_orbit_closed_form),
        cmocka_unit_test(test_sfd_matches_brute_force_film),
        cmocka_unit_test(test_sfd_tangent_matches_central_differences),
        cmocka_unit_test(test_velocity_kind_equals_linear_damper),
        cmocka_unit_test(test_newton_pulls_back_into_the_domain),
        cmocka_unit_test(test_ring_at_clearance_fails_with_reason),
        cmocka_unit_test(test_sfd_run_records_eccentricity),
        cmocka_unit_test(test_sfd_linearised_at_rest),
        cmocka_unit_test(test_sfd_linearised_at_operating_point),
        cmocka_unit_test(test_sfd_lowers_first_critical_peak),
        cmocka_unit_test(test_casing_layout_gravity_maneuver),
        cmocka_unit_test(test_casing_rub_action_equals_reaction),
        cmocka_unit_test(test_stiff_casing_is_rigid_stator),
        cmocka_unit_test(test_banded_with_casing_and_sfd_equals_dense),
        cmocka_unit_test(test_model_check_supports),
        cmocka_unit_test(test_model_support_makes_undamped_springs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
