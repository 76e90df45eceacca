/* Element matrices against the printed eqs. (2)-(4), symmetry, skew G with
 * the paper's pattern, and rigid-body motions (issue 2, test 1). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "core/internal.h"

#include <math.h>

static const double RHO = 7850, E = 2.07e11, R = 0.025, RI = 0.01, L = 0.08;

/* eq. (2) as printed, without the factor rho pi (R^2 - r^2) l / 420 */
static void printed_MT(double l, double P[64])
{
    const double v[64] = {
        156, 0, 0, 22 * l, 54, 0, 0, -13 * l,
        0, 156, -22 * l, 0, 0, 54, 13 * l, 0,
        0, -22 * l, 4 * l * l, 0, 0, -13 * l, -3 * l * l, 0,
        22 * l, 0, 0, 4 * l * l, 13 * l, 0, 0, -3 * l * l,
        54, 0, 0, 13 * l, 156, 0, 0, -22 * l,
        0, 54, -13 * l, 0, 0, 156, 22 * l, 0,
        0, 13 * l, -3 * l * l, 0, 0, 22 * l, 4 * l * l, 0,
        -13 * l, 0, 0, -3 * l * l, -22 * l, 0, 0, 4 * l * l};
    for (int i = 0; i < 64; i++)
        P[i] = v[i];
}

/* eq. (3) as printed, without rho pi (R^4 - r^4) / (120 l) */
static void printed_MR(double l, double P[64])
{
    const double v[64] = {
        36, 0, 0, 3 * l, -36, 0, 0, 3 * l,
        0, 36, -3 * l, 0, 0, -36, -3 * l, 0,
        0, -3 * l, 4 * l * l, 0, 0, 3 * l, -l * l, 0,
        3 * l, 0, 0, 4 * l * l, -3 * l, 0, 0, -l * l,
        -36, 0, 0, -3 * l, 36, 0, 0, -3 * l,
        0, -36, 3 * l, 0, 0, 36, 3 * l, 0,
        0, -3 * l, -l * l, 0, 0, 3 * l, 4 * l * l, 0,
        3 * l, 0, 0, -l * l, -3 * l, 0, 0, 4 * l * l};
    for (int i = 0; i < 64; i++)
        P[i] = v[i];
}

/* eq. (4) as printed, without E pi (R^4 - r^4) / (4 l^3) */
static void printed_K(double l, double P[64])
{
    const double v[64] = {
        12, 0, 0, 6 * l, -12, 0, 0, 6 * l,
        0, 12, -6 * l, 0, 0, -12, -6 * l, 0,
        0, -6 * l, 4 * l * l, 0, 0, 6 * l, 2 * l * l, 0,
        6 * l, 0, 0, 4 * l * l, -6 * l, 0, 0, 2 * l * l,
        -12, 0, 0, -6 * l, 12, 0, 0, -6 * l,
        0, -12, 6 * l, 0, 0, 12, 6 * l, 0,
        0, -6 * l, 2 * l * l, 0, 0, 6 * l, 4 * l * l, 0,
        6 * l, 0, 0, 2 * l * l, -6 * l, 0, 0, 4 * l * l};
    for (int i = 0; i < 64; i++)
        P[i] = v[i];
}

/* Entry by entry, relative to the largest entry: the quadrature is exact,
 * so 1e-12 leaves room for rounding only. */
static void assert_matrix_equal(const double *A, const double *B, double tol_rel)
{
    double big = 0;
    for (int i = 0; i < 64; i++)
        big = fmax(big, fabs(B[i]));
    for (int i = 0; i < 64; i++) {
        if (fabs(A[i] - B[i]) > tol_rel * big)
            fail_msg("entry (%d,%d): %.12g vs printed %.12g", i / 8, i % 8, A[i], B[i]);
    }
}

static void test_mass_translational_matches_eq2(void **state)
{
    (void)state;
    double M[64], P[64];
    beam_mass_translational(RHO, R, RI, L, M);
    printed_MT(L, P);
    double f = RHO * M_PI * (R * R - RI * RI) * L / 420;
    for (int i = 0; i < 64; i++)
        P[i] *= f;
    assert_matrix_equal(M, P, 1e-12);
}

static void test_mass_rotary_matches_eq3(void **state)
{
    (void)state;
    double M[64], P[64];
    beam_mass_rotary(RHO, R, RI, L, M);
    printed_MR(L, P);
    double f = RHO * M_PI * (pow(R, 4) - pow(RI, 4)) / (120 * L);
    for (int i = 0; i < 64; i++)
        P[i] *= f;
    assert_matrix_equal(M, P, 1e-12);
}

static void test_stiffness_matches_eq4(void **state)
{
    (void)state;
    double K[64], P[64];
    beam_stiffness(E, R, RI, L, K);
    printed_K(L, P);
    double f = E * M_PI * (pow(R, 4) - pow(RI, 4)) / (4 * pow(L, 3));
    for (int i = 0; i < 64; i++)
        P[i] *= f;
    assert_matrix_equal(K, P, 1e-12);
}

static void test_symmetry_and_skew(void **state)
{
    (void)state;
    double M[64], K[64], G[64];
    beam_mass_translational(RHO, R, RI, L, M);
    beam_stiffness(E, R, RI, L, K);
    beam_gyroscopic(RHO, R, RI, L, G);
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < 8; j++) {
            assert_true(fabs(M[8 * i + j] - M[8 * j + i]) <= 1e-12 * fabs(M[0]));
            assert_true(fabs(K[8 * i + j] - K[8 * j + i]) <= 1e-12 * fabs(K[0]));
            assert_true(fabs(G[8 * i + j] + G[8 * j + i]) <= 1e-12 * fabs(G[1]));
        }
}

/* The corrected eq. (5): derived from G = rho Ip int(N_tx^T N_ty - N_ty^T N_tx)
 * (docs/model.md s2), written out by hand here.  Same 36 / 3l / 4l^2 / l^2
 * pattern and factor rho pi (R^4-r^4)/(60 l) as the paper, skew-symmetric,
 * +4l^2 at (tx_a, ty_a) like the rigid disk's +Ip; the paper's rows are
 * sign-inconsistent (its row 1 is the negative of this one, its row 3 is
 * not). */
static void test_gyroscopic_matches_corrected_eq5(void **state)
{
    (void)state;
    double G[64], P[64], l = L;
    beam_gyroscopic(RHO, R, RI, L, G);
    const double v[64] = {
        0, 36, -3 * l, 0, 0, -36, -3 * l, 0,
        -36, 0, 0, -3 * l, 36, 0, 0, -3 * l,
        3 * l, 0, 0, 4 * l * l, -3 * l, 0, 0, -l * l,
        0, 3 * l, -4 * l * l, 0, 0, -3 * l, l * l, 0,
        0, -36, 3 * l, 0, 0, 36, 3 * l, 0,
        36, 0, 0, 3 * l, -36, 0, 0, 3 * l,
        3 * l, 0, 0, -l * l, -3 * l, 0, 0, 4 * l * l,
        0, 3 * l, l * l, 0, 0, -3 * l, -4 * l * l, 0};
    double f = RHO * M_PI * (pow(R, 4) - pow(RI, 4)) / (60 * L);
    for (int i = 0; i < 64; i++)
        P[i] = v[i] * f;
    assert_matrix_equal(G, P, 1e-12);
}

/* Rigid translation and rigid tilt give no elastic force: K u = 0. */
static void test_rigid_body_no_force(void **state)
{
    (void)state;
    double K[64];
    beam_stiffness(E, R, RI, L, K);
    double tx[8] = {1, 0, 0, 0, 1, 0, 0, 0};
    double ty[8] = {0, 1, 0, 0, 0, 1, 0, 0};
    /* rigid rotation about the origin: x = th z, ty = th; y = -th z, tx = th */
    double rx[8] = {0, 0, 0, 1, L, 0, 0, 1};
    double ry[8] = {0, 0, 1, 0, 0, -L, 1, 0};
    double *us[4] = {tx, ty, rx, ry};
    for (int k = 0; k < 4; k++)
        for (int i = 0; i < 8; i++) {
            double s = 0;
            for (int j = 0; j < 8; j++)
                s += K[8 * i + j] * us[k][j];
            assert_true(fabs(s) <= 1e-9 * fabs(K[0]));
        }
    /* and a bending shape does produce a force (the test can fail) */
    double bend[8] = {0, 0, 0, 1, 0, 0, 0, -1};
    double s = 0;
    for (int j = 0; j < 8; j++)
        s += K[3 * 8 + j] * bend[j];
    assert_true(fabs(s) > 1e-3 * fabs(K[3 * 8 + 3]));
}

/* Rigid translation in x. */
static const double RIGID_X[8] = {1, 0, 0, 0, 1, 0, 0, 0};

/* An element's K is symmetric, its G skew (and MT symmetric, when given),
 * and rigid translation and tilt carry no elastic force. */
static void assert_element_is_physical(const double K[64], const double G[64],
                                       const double *MT)
{
    const double TILT_Y[8] = {0, 0, 0, 1, L, 0, 0, 1};   /* rigid tilt about y: x = z, ty = 1 */
    for (int i = 0; i < 8; i++) {
        double f1 = 0, f2 = 0;
        for (int j = 0; j < 8; j++) {
            assert_true(fabs(K[8 * i + j] - K[8 * j + i]) <= 1e-9 * fabs(K[0]));
            if (MT)
                assert_true(fabs(MT[8 * i + j] - MT[8 * j + i]) <= 1e-12 * fabs(MT[0]));
            assert_true(fabs(G[8 * i + j] + G[8 * j + i]) <= 1e-12 * fabs(G[2 * 8 + 3]));
            f1 += K[8 * i + j] * RIGID_X[j];
            f2 += K[8 * i + j] * TILT_Y[j];
        }
        assert_true(fabs(f1) <= 1e-9 * fabs(K[0]) && fabs(f2) <= 1e-9 * fabs(K[0]) * L);
    }
}

/* With no shear (E / G -> 0, i.e. phi -> 0) the Timoshenko element is the
 * Rayleigh one; at finite phi its K, M are symmetric, G skew, and rigid
 * translation and tilt carry no elastic force. */
static void test_timoshenko_element(void **state)
{
    (void)state;
    double MT[64], MR[64], K[64], G[64], rt[64], rr[64], rk[64], rg[64];
    /* a shear stiffness kappa G of 1e30 Pa: phi ~ 1e-20 */
    beam_timoshenko_kg(E, 1e30, RHO, R, RI, L, MT, MR, K, G);
    beam_mass_translational(RHO, R, RI, L, rt);
    beam_mass_rotary(RHO, R, RI, L, rr);
    beam_stiffness(E, R, RI, L, rk);
    beam_gyroscopic(RHO, R, RI, L, rg);
    assert_matrix_equal(MT, rt, 1e-9);
    assert_matrix_equal(MR, rr, 1e-9);
    assert_matrix_equal(K, rk, 1e-9);
    assert_matrix_equal(G, rg, 1e-9);
    beam_timoshenko(E, 0.3, RHO, R, RI, L, MT, MR, K, G);
    assert_element_is_physical(K, G, MT);
    /* shear softens: the Timoshenko K's translational entry is below the
     * Euler-Bernoulli 12 EI / L^3 */
    assert_true(K[0] < rk[0]);
}

/* A conical element (docs/model.md s2): with the taper going to zero its
 * Rayleigh matrices and its Timoshenko ones (whose K is the exact static
 * stiffness from the flexibility, not the interpolation's) tend to the
 * uniform element's, Nelson's K included; its rigid translation carries
 * the frustum's mass rho pi L (Ra^2 + Ra Rb + Rb^2 - the bore's) / 3
 * exactly; K is symmetric, G skew, and rigid motion carries no force. */
static void test_conical_element(void **state)
{
    (void)state;
    double MT[64], MR[64], K[64], G[64], ut[64], ur[64], uk[64], ug[64];
    beam_section near = {R, RI, R * (1 + 1e-9), RI};
    beam_rayleigh(E, RHO, &near, L, MT, MR, K, G);
    beam_mass_translational(RHO, R, RI, L, ut);
    beam_mass_rotary(RHO, R, RI, L, ur);
    beam_stiffness(E, R, RI, L, uk);
    beam_gyroscopic(RHO, R, RI, L, ug);
    assert_matrix_equal(MT, ut, 1e-8);
    assert_matrix_equal(MR, ur, 1e-8);
    assert_matrix_equal(K, uk, 1e-8);
    assert_matrix_equal(G, ug, 1e-8);
    beam_timoshenko_section(E, 0.3, RHO, &near, L, MT, MR, K, G);
    beam_timoshenko(E, 0.3, RHO, R, RI, L, ut, ur, uk, ug);
    assert_matrix_equal(MT, ut, 1e-8);
    assert_matrix_equal(K, uk, 1e-8);
    assert_matrix_equal(G, ug, 1e-8);
    /* a real cone, hollow at one end */
    beam_section cone = {R, RI, 0.5 * R, 0};
    for (int timo = 0; timo < 2; timo++) {
        if (timo)
            beam_timoshenko_section(E, 0.3, RHO, &cone, L, MT, MR, K, G);
        else
            beam_rayleigh(E, RHO, &cone, L, MT, MR, K, G);
        /* the frustum R -> R/2 less the bore RI -> 0 (area integral RI^2 L / 3) */
        double mass = 0, want = RHO * M_PI * L / 3 * (R * R + 0.5 * R * R + 0.25 * R * R - RI * RI);
        for (int i = 0; i < 8; i++)
            for (int j = 0; j < 8; j++)
                mass += RIGID_X[i] * MT[8 * i + j] * RIGID_X[j];
        if (!(fabs(mass / want - 1) <= 1e-14))
            fail_msg("conical mass %.17g, want %.17g", mass, want);
        assert_element_is_physical(K, G, NULL);
    }
}

/* (A J - J A) for J the rotation generator about the spin axis, (x, y) ->
 * (-y, x) on each translation pair and with sign `ang` on each rotation
 * pair (theta_x, theta_y); its largest entry over A's. */
static double commutator(const double *A, double ang)
{
    double AJ[64], JA[64], big = 0, worst = 0;
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < 8; j += 2) {
            double sj = j % 4 == 0 ? 1 : ang;
            AJ[8 * i + j] = sj * A[8 * i + j + 1];
            AJ[8 * i + j + 1] = -sj * A[8 * i + j];
        }
    for (int i = 0; i < 8; i += 2)
        for (int j = 0; j < 8; j++) {
            double si = i % 4 == 0 ? 1 : ang;
            JA[8 * i + j] = -si * A[8 * (i + 1) + j];
            JA[8 * (i + 1) + j] = si * A[8 * i + j];
        }
    for (int k = 0; k < 64; k++) {
        big = fmax(big, fabs(A[k]));
        worst = fmax(worst, fabs(AJ[k] - JA[k]));
    }
    return worst / big;
}

/* The shaft's internal damping (docs/model.md s3) turns its rotating-frame
 * force -beta K (v_rot) into -beta K (v - W J x) in the fixed frame, which
 * needs K to commute with the rotation about the spin axis: true for an
 * axisymmetric section when (theta_x, theta_y) turn as (x, y) do, the
 * convention of the gyroscopic matrix (docs/model.md s2).  Every element
 * kind's K and M commute with J to rounding; with the rotations' sense
 * reversed (theta_x = dy/dz) they do not, so the test can tell. */
static void test_matrices_commute_with_the_spin_rotation(void **state)
{
    (void)state;
    double MT[64], MR[64], K[64], G[64];
    beam_section cone = {R, RI, 0.5 * R, 0};
    double worst = 0, wrong = INFINITY;
    for (int kind = 0; kind < 4; kind++) {
        if (kind == 0)
            beam_rayleigh(E, RHO, &(beam_section){R, RI, R, RI}, L, MT, MR, K, G);
        else if (kind == 1)
            beam_timoshenko(E, 0.3, RHO, R, RI, L, MT, MR, K, G);
        else if (kind == 2)
            beam_rayleigh(E, RHO, &cone, L, MT, MR, K, G);
        else
            beam_timoshenko_section(E, 0.3, RHO, &cone, L, MT, MR, K, G);
        const double *A[3] = {K, MT, MR};
        for (int a = 0; a < 3; a++) {
            worst = fmax(worst, commutator(A[a], 1));
            wrong = fmin(wrong, commutator(A[a], -1));
        }
    }
    print_message("measured: |K J - J K| (and M's) up to %.1e of the largest entry; with "
                  "the rotations' sense reversed at least %.2f\n", worst, wrong);
    if (!(worst <= 1e-14) || !(wrong > 1e-3))
        fail_msg("commutator %.3g (reversed %.3g)", worst, wrong);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mass_translational_matches_eq2),
        cmocka_unit_test(test_mass_rotary_matches_eq3),
        cmocka_unit_test(test_stiffness_matches_eq4),
        cmocka_unit_test(test_symmetry_and_skew),
        cmocka_unit_test(test_gyroscopic_matches_corrected_eq5),
        cmocka_unit_test(test_rigid_body_no_force),
        cmocka_unit_test(test_timoshenko_element),
        cmocka_unit_test(test_conical_element),
        cmocka_unit_test(test_matrices_commute_with_the_spin_rotation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
