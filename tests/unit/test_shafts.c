/* tests/unit/test_shafts.c - several shafts (docs/model.md s12): one-shaft
 * results unchanged, concentric shafts tied together equal the merged
 * shaft, gyroscopics and whirl per spool, unbalance orders and peak
 * labels, the inter-shaft cage speed, the rub friction sign of a
 * counter-rotating disk, and the forcing period. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fixtures.h"

char *openblas_get_corename(void);
void openblas_set_num_threads(int);

static uint64_t fnv(uint64_t h, const double *v, long n)
{
    const unsigned char *p = (const void *)v;
    for (long i = 0; i < n * 8; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static rotor_status set_speed(void *ctx, double v, rotor_point *p, rotor_error *err)
{
    (void)ctx;
    (void)err;
    p->run.speed = v;
    return ROTOR_OK;
}

/* The paper preset's response (rub on both disks, pitch G = 5, 2400 rad/s)
 * and a three-speed bifurcation hash to the values the one-shaft core
 * computed before the core was opened up for several shafts (commit
 * 9dec31b, measured with its librotorcore.a), updated twice since, each
 * time for a different path of the step's nonlinear solve that ends at
 * the same solution to its tolerance (docs/performance.md compares every
 * make-paper result): the Newton matrix's LU (core/newton.c) was wrong
 * from commit 1c6f5ca on (its solve was off by O(|S J|^2), which Newton's
 * iterations absorbed), and the fixed-point iteration from extrapolated
 * forces replaced Newton where it contracts (issue 14).  The step's other
 * speed-ups keep these hashes.  Bitwise: any change of an
 * operation's order in assembly, static equilibrium or the step changes
 * the hash.  The figures depend on OpenBLAS's kernels (LU, dgemm) and on
 * its thread count (its threaded and one-thread paths round differently),
 * so they are taken with one thread, as the programs run it (main below),
 * on OpenBLAS core "Haswell"; elsewhere the test
 * says so and skips. */
static void test_one_shaft_results_bitwise_unchanged(void **state)
{
    (void)state;
    const char *core = openblas_get_corename();
    if (strcmp(core, "Haswell") != 0) {
        print_message("SKIPPED: golden hashes were taken with OpenBLAS core Haswell, this is %s\n",
                      core);
        skip();
    }
    rotor_model m;
    rotor_model_paper(&m);
    m.disks[0].rub_on = m.disks[1].rub_on = 1;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 2400, &r);
    r.maneuver.attitude = ROTOR_ATTITUDE_PITCH;
    r.maneuver.G = 5;
    r.solver.transient_revs = 60;
    r.solver.record_revs = 16;
    rotor_response out;
    rotor_error err;
    assert_int_equal(rotor_response_run(s, &r, NULL, &out, NULL, NULL, NULL, &err), ROTOR_OK);
    uint64_t h = 1469598103934665603ULL;
    h = fnv(h, out.x[0], out.n_samples);
    h = fnv(h, out.y[0], out.n_samples);
    h = fnv(h, out.poincare, (long)out.n_poincare * out.dof);
    h = fnv(h, out.x_end, out.dof);
    h = fnv(h, out.v_end, out.dof);
    print_message("measured: response hash %016llx, %ld Newton iterations\n",
                  (unsigned long long)h, out.newton_iterations);
    assert_true(h == 0xf537f276451c9de3ULL);
    assert_int_equal(out.newton_iterations, 55719);
    rotor_response_free(&out);

    rotor_point base = {.model = m, .run = r};
    base.run.maneuver.G = 2;
    base.run.solver.record_revs = 32;
    double vals[3] = {900, 1600, 2400};
    rotor_sweep_config cfg = {.analysis = ROTOR_ANALYSIS_BIFURCATION, .dof = 5};
    rotor_sweep *sw;
    assert_int_equal(rotor_sweep_create(&cfg, &base, vals, 3, set_speed, NULL, &sw, &err),
                     ROTOR_OK);
    h = 1469598103934665603ULL;
    for (int i = 0; i < 3; i++) {
        assert_int_equal(rotor_sweep_run_task(sw, i, NULL, &err), ROTOR_OK);
        const rotor_point_result *pr = rotor_sweep_result(sw, i);
        h = fnv(h, pr->poincare, pr->n_poincare);
        h = fnv(h, &pr->p2p, 1);
    }
    print_message("measured: bifurcation hash %016llx\n", (unsigned long long)h);
    assert_true(h == 0x720878285c85d911ULL);
    rotor_sweep_free(sw);
    rotor_system_free(s);
}

/* The paper's linear rotor as two identical shafts at ratio 1 (each with
 * half of E and of rho, each disk split into two halves, one on each
 * shaft, the same eccentricity), tied node by node by stiff linear
 * inter-shaft bearings, against the one merged shaft.  The tied pair is
 * symmetric: its in-phase modes load no tie and are the merged shaft's
 * modes exactly, and the unbalance (split alike) excites only them.  So
 * the natural frequencies must be found in the pair's list and the
 * unbalance response must agree to rounding (1e-9).  A wrong sign or
 * index of the inter-shaft pair, a per-shaft gyroscopic or offset error
 * breaks it. */
static double tie_k = 1e12;
static void build_halves(rotor_model *m, int tied)
{
    rotor_model p;
    linear_rotor(&p);
    rotor_model_empty(m);
    m->g = p.g;
    m->damping = ROTOR_DAMPING_ALPHA_BETA;
    m->alpha = 0;
    m->beta = 1e-5;
    double k = tied ? 0.5 : 1;
    rotor_model_add_shaft(m, "a", k * p.shafts[0].E, k * p.shafts[0].rho, 0, 1, p.elements, 4);
    if (tied)
        rotor_model_add_shaft(m, "b", k * p.shafts[0].E, k * p.shafts[0].rho, 0, 1, p.elements,
                              4);
    for (int s = 0; s < (tied ? 2 : 1); s++)
        for (int d = 0; d < 2; d++) {
            rotor_disk *x = &m->disks[m->n_disks++];
            *x = p.disks[d];
            snprintf(x->name, sizeof x->name, "%c%d", 'a' + s, d + 1);
            x->shaft = s;
            x->m *= k;
            x->Id *= k;
            x->Ip *= k;
        }
    for (int b = 0; b < 2; b++) {
        rotor_bearing *x = &m->bearings[m->n_bearings++];
        *x = p.bearings[b];
    }
    for (int node = 1; tied && node <= 5; node++) {
        rotor_bearing *t = &m->bearings[m->n_bearings++];
        memset(t, 0, sizeof *t);
        snprintf(t->name, sizeof t->name, "tie%d", node);
        t->type = ROTOR_BEARING_LINEAR;
        t->shaft = 0;
        t->node = node;
        t->outer_shaft = 1;
        t->outer_node = node;
        t->kxx = t->kyy = tie_k;
        t->cxx = t->cyy = 10;
    }
}

/* The largest relative gap, over the merged shaft's first six natural
 * frequencies and its unbalance response at every node and five speeds,
 * between it and the tied pair with ties of stiffness k. */
static void tied_gap(double k, double *freq_gap, double *resp_gap)
{
    tie_k = k;
    rotor_model merged, tied;
    build_halves(&merged, 0);
    build_halves(&tied, 1);
    rotor_system *a = make(&merged), *b = make(&tied);
    const double *fa, *fb;
    int na = rotor_system_natural_frequencies(a, &fa);
    int nb = rotor_system_natural_frequencies(b, &fb);
    *freq_gap = 0;
    for (int i = 0; i < na && i < 6; i++) {
        double best = INFINITY;
        for (int j = 0; j < nb; j++)
            best = fmin(best, fabs(fb[j] - fa[i]) / fa[i]);
        *freq_gap = fmax(*freq_gap, best);
    }
    int n1 = rotor_system_dof(a), n2 = rotor_system_dof(b);
    double *r1 = calloc((size_t)n1, sizeof *r1), *i1 = calloc((size_t)n1, sizeof *i1);
    double *r2 = calloc((size_t)n2, sizeof *r2), *i2 = calloc((size_t)n2, sizeof *i2);
    rotor_error err;
    *resp_gap = 0;
    for (double W = 400; W <= 3000; W += 650) {
        assert_int_equal(rotor_unbalance_response(a, NULL, ROTOR_LINEARISE_REST,
                                                  W, 1, r1, i1, &err), ROTOR_OK);
        assert_int_equal(rotor_unbalance_response(b, NULL, ROTOR_LINEARISE_REST,
                                                  W, 1, r2, i2, &err), ROTOR_OK);
        for (int node = 1; node <= 5; node++) {
            int d1 = rotor_dof_node(a, 0, node), da = rotor_dof_node(b, 0, node),
                db = rotor_dof_node(b, 1, node);
            double ref = hypot(r1[d1], i1[d1]);
            *resp_gap = fmax(*resp_gap, hypot(r2[da] - r1[d1], i2[da] - i1[d1]) / ref);
            *resp_gap = fmax(*resp_gap, hypot(r2[db] - r1[d1], i2[db] - i1[d1]) / ref);
        }
    }
    free(r1);
    free(i1);
    free(r2);
    free(i2);
    rotor_system_free(a);
    rotor_system_free(b);
}

/* The bearings hold shaft a only, so the ties carry half of each bearing
 * reaction over to shaft b: their compliance adds to the bearings', a gap
 * of the order k_bearing / k_tie (2e7 / 1e12 = 2e-5).  The test asks for
 * 1e-4 at k_tie = 1e12 and for the gap to shrink about tenfold with a
 * tenfold stiffer tie, which a wrong sign or index of the inter-shaft pair,
 * or a per-shaft gyroscopic or offset error, would not do. */
static void test_tied_shafts_equal_the_merged_shaft(void **state)
{
    (void)state;
    double f11, r11, f12, r12;
    tied_gap(1e11, &f11, &r11);
    tied_gap(1e12, &f12, &r12);
    print_message("measured: tied pair vs merged shaft: natural frequencies %.2e (k_tie 1e11), "
                  "%.2e (1e12); unbalance response %.2e, %.2e\n", f11, f12, r11, r12);
    if (f12 > 1e-4 || r12 > 1e-4)
        fail_msg("the tied shafts differ from the merged one by %.3g / %.3g (limit 1e-4)", f12,
                 r12);
    assert_true(f12 < 0.2 * f11 && r12 < 0.2 * r11);
}

/* A rigid disk at mid-span of a light shaft at speed ratio r: the conical
 * modes split by I_p r W / I_d, so the split doubles with r; at ratio -r
 * the shaft spins about -Z and the mode that rises with speed whirls
 * backward in the reference frame (the labels swap). */
static void disk_shaft(rotor_model *m, double ratio)
{
    rotor_model_empty(m);
    rotor_element els[4];
    for (int i = 0; i < 4; i++)
        els[i] = (rotor_element){.L = 0.1, .R = 0.01};
    rotor_model_add_shaft(m, "s", 2.07e11, 1, 0, ratio, els, 4);
    m->n_disks = 1;
    m->disks[0] = (rotor_disk){.name = "disk1", .node = 3, .m = 10, .Id = 0.05, .Ip = 0.08};
    m->n_bearings = 2;
    for (int b = 0; b < 2; b++)
        m->bearings[b] = (rotor_bearing){.node = b == 0 ? 1 : 5, .type = ROTOR_BEARING_LINEAR,
                                         .outer_shaft = -1, .kxx = 1e12, .kyy = 1e12};
    m->damping = ROTOR_DAMPING_ALPHA_BETA;
    m->g = 0;
}

static void conical(double ratio, double *wb, double *wf, double *whirl_lo, double *whirl_hi)
{
    rotor_model m;
    disk_shaft(&m, ratio);
    rotor_system *s = make(&m);
    rotor_campbell_mode modes[8];
    int nm;
    rotor_error err;
    assert_int_equal(rotor_campbell_point(s, 500, NULL, ROTOR_LINEARISE_REST,
                                          8, ROTOR_CAMPBELL_MAX_ZETA,
                                          modes, NULL, &nm, &err), ROTOR_OK);
    assert_true(nm >= 4);
    *wb = modes[2].freq;
    *wf = modes[3].freq;
    *whirl_lo = modes[2].whirl;
    *whirl_hi = modes[3].whirl;
    rotor_system_free(s);
}

static void test_whirl_split_scales_with_ratio_and_swaps_with_sense(void **state)
{
    (void)state;
    double b1, f1, l1, h1, b2, f2, l2, h2, bm, fm, lm, hm;
    conical(1, &b1, &f1, &l1, &h1);
    conical(2, &b2, &f2, &l2, &h2);
    conical(-2, &bm, &fm, &lm, &hm);
    double s1 = f1 - b1, s2 = f2 - b2, sm = fm - bm;
    print_message("measured: split %.3f (r=1), %.3f (r=2), %.3f (r=-2) rad/s\n", s1, s2, sm);
    /* 1%: the rigid-disk limit of the light shaft (as the one-shaft test) */
    assert_true(fabs(s2 - 2 * s1) < 0.01 * s2);
    assert_true(fabs(sm - s2) < 1e-9 * s2);
    /* forward above backward for r > 0; swapped for r < 0 */
    assert_true(l1 < 0 && h1 > 0 && l2 < 0 && h2 > 0);
    assert_true(lm > 0 && hm < 0);
}

/* Spectrum peak labels (s12): a synthetic case where every rule shows. */
static void test_peak_labels_combinations_and_ties(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_preset("friswell-coaxial", &m);   /* inner 1, outer 1.5 */
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 500, &r);
    rotor_forcing fo;
    rotor_forcing_of(s, &r, &fo);
    assert_int_equal(fo.n_ratio, 1);
    assert_true(fo.ratio[0] == 1.5);
    char buf[96];
    double bin = 1.0 / 128;
    assert_true(rotor_forcing_label(s, &fo, 1.5 + 0.3 * bin, bin, buf, sizeof buf));
    assert_string_equal(buf, "r_outer");
    assert_true(rotor_forcing_label(s, &fo, 1.0, bin, buf, sizeof buf));
    assert_string_equal(buf, "1");
    assert_true(rotor_forcing_label(s, &fo, 0.5, bin, buf, sizeof buf));
    assert_string_equal(buf, "r_outer - 1");
    assert_true(rotor_forcing_label(s, &fo, 2.5, bin, buf, sizeof buf));
    assert_string_equal(buf, "1 + r_outer");
    /* 3 = 3 (|m| 3) = 2 r (sum 2): the smaller coefficient sum wins */
    assert_true(rotor_forcing_label(s, &fo, 3.0, bin, buf, sizeof buf));
    assert_string_equal(buf, "2 r_outer");
    assert_false(rotor_forcing_label(s, &fo, 0.77, bin, buf, sizeof buf));
    rotor_system_free(s);
    /* the paper's ball-pass order 401/80 is labelled, and sets T = 80 */
    rotor_model p;
    rotor_model_paper(&p);
    s = make(&p);
    rotor_run_defaults(s, 2400, &r);
    rotor_forcing_of(s, &r, &fo);
    assert_true(fo.periodic);
    assert_int_equal(fo.period_revs, 80);
    assert_int_equal(fo.section_revs, 1);
    assert_true(rotor_forcing_label(s, &fo, 5.0125, bin, buf, sizeof buf));
    assert_string_equal(buf, "bpf bearing1");
    rotor_system_free(s);
}

/* The forcing period of the Friswell model with a Hertz inter-shaft
 * bearing is 160 revolutions (docs/model.md s12): b3 becomes a ball
 * bearing of the paper's bearing family between the shafts. */
static void test_forcing_period_with_hertz_inter_shaft_bearing(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_preset("friswell-coaxial", &m);
    int b = rotor_model_bearing(&m, "b3");
    rotor_bearing *k = &m.bearings[b];
    k->type = ROTOR_BEARING_BALL;
    k->Nb = 13;
    k->Kb = 7e9;
    k->delta0 = 0;
    k->r_i = 0.0401;
    k->R_o = 0.0639;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 500, &r);
    rotor_forcing fo;
    rotor_forcing_of(s, &r, &fo);
    /* cage (1 x 0.0401 + 1.5 x 0.0639) / 0.104 = 1.3072..., x 13 */
    double cage = (1 * 0.0401 + 1.5 * 0.0639) / (0.0401 + 0.0639);
    assert_true(fabs(conn_ball_cage_ratio(&m, k) - cage) < 1e-15);
    assert_true(fo.periodic);
    print_message("measured: forcing period %ld reference revolutions, section %ld\n",
                  fo.period_revs, fo.section_revs);
    assert_int_equal(fo.period_revs, 160);
    /* only the inner shaft is unbalanced (d1): the section is 1 revolution;
     * with the outer one unbalanced as well it is 2 (orders 1 and 3/2) */
    assert_int_equal(fo.section_revs, 1);
    m.disks[rotor_model_disk(&m, "d2")].e = 1e-5;
    rotor_system_free(s);
    s = make(&m);
    rotor_forcing_of(s, &r, &fo);
    assert_int_equal(fo.section_revs, 2);
    assert_int_equal(fo.period_revs, 160);
    rotor_system_free(s);
}

/* The inter-shaft cage turns at (omega_A r_i + omega_B R_o)/(r_i + R_o)
 * (s12), A the inner race's shaft: the connection's cage after time t
 * stands at that rate times t; the swapped rule (A with R_o) is another
 * number. */
static void test_inter_shaft_cage_speed(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_preset("twin-spool", &m);
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 200, &r);
    rotor_conn c[ROTOR_MAX_CONNS];
    int n = conn_collect_all(s, &r, 0, c, ROTOR_MAX_CONNS);
    int ib = -1;
    for (int k = 0; k < n; k++)
        if (c[k].kind == &conn_kind_ball)
            ib = k;
    assert_true(ib >= 0);
    const rotor_bearing *b = &m.bearings[c[ib].index];
    double wA = 200 * 1.0, wB = 200 * 1.3;
    double rate = (wA * b->r_i + wB * b->R_o) / (b->r_i + b->R_o);
    double swapped = (wA * b->R_o + wB * b->r_i) / (b->r_i + b->R_o);
    print_message("measured: cage %.6f rad/s (rule %.6f, swapped rule %.6f)\n",
                  c[ib].u.ball.rate, rate, swapped);
    assert_true(fabs(c[ib].u.ball.rate - rate) < 1e-12 * rate);
    assert_true(fabs(swapped - rate) > 1e-3 * rate);
    double t = 0.0123;
    c[ib].kind->phase(&c[ib], t);
    assert_true(fabs(c[ib].u.ball.ccos - cos(rate * t)) < 1e-12);
    assert_true(fabs(c[ib].u.ball.csin - sin(rate * t)) < 1e-12);
    rotor_system_free(s);
}

/* Friction opposes the disk's own surface velocity (s12): a disk spinning
 * about -Z touching at (r, 0) moves its surface in -y there, so friction
 * pushes the disk in +y; a forward disk gets -y. */
static void test_rub_friction_sign_follows_the_spin(void **state)
{
    (void)state;
    for (int sense = -1; sense <= 1; sense += 2) {
        rotor_model m;
        rotor_model_paper(&m);
        m.shafts[0].speed_ratio = sense;
        m.disks[0].rub_on = 1;
        m.disks[0].stator = ROTOR_STATOR_AXIS;
        rotor_system *s = make(&m);
        rotor_run r;
        rotor_run_defaults(s, 1000, &r);
        rotor_conn c[ROTOR_MAX_CONNS];
        int n = conn_collect_all(s, &r, 0, c, ROTOR_MAX_CONNS);
        int k = n - 1;
        assert_true(c[k].kind == &conn_kind_rub);
        double z[2] = {m.disks[0].rub_delta + 1e-5, 0}, F[2], J[4];
        c[k].kind->force(&c[k], z, NULL, F, J, NULL);
        /* F is the internal force (left-hand side): the force on the disk is -F */
        double fy = -F[1], Fn = m.disks[0].rub_k_o * 1e-5;
        print_message("measured: spin %+d: friction on the disk %+.4f N (mu Fn = %.4f N)\n",
                      sense, fy, m.disks[0].rub_mu * Fn);
        assert_true(fabs(fy - sense * -m.disks[0].rub_mu * Fn) < 1e-9 * Fn);
        rotor_system_free(s);
    }
}

/* Unbalance on the outer shaft (ratio 1.5) alone shows at order 1.5 and
 * nowhere at 1; the linear Friswell rotor, 128 revolutions recorded. */
static void test_outer_unbalance_at_its_order(void **state)
{
    (void)state;
    rotor_model m;
    rotor_model_preset("friswell-coaxial", &m);
    m.disks[rotor_model_disk(&m, "d1")].e = 0;
    m.disks[rotor_model_disk(&m, "d2")].e = 1e-4 / 7;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 400, &r);
    r.out_dof[0] = rotor_dof_node(s, 1, 2);
    r.solver.transient_revs = 100;
    r.solver.record_revs = 128;
    rotor_response out;
    rotor_error err;
    assert_int_equal(rotor_response_run(s, &r, NULL, &out, NULL, NULL, NULL, &err), ROTOR_OK);
    rotor_spectrum sp;
    assert_int_equal(rotor_spectrum_compute(out.x[0], out.n_samples, out.dt, 400, &sp, &err),
                     ROTOR_OK);
    assert_true(sp.n_peaks >= 1);
    print_message("measured: largest peak at order %.4f\n", sp.peaks[0].order);
    assert_true(fabs(sp.peaks[0].order - 1.5) < 1.0 / 128);
    /* order 1 is not forced: its bin is far below the 1.5 peak */
    int k1 = (int)lround(1.0 / (sp.df_hz / sp.f_rot_hz));
    assert_true(sp.amp[k1] < 1e-3 * sp.peaks[0].amp);
    rotor_spectrum_free(&sp);
    rotor_response_free(&out);
    rotor_system_free(s);
}

/* Peaks of disk 1's y spectrum of the twin-spool rotor at 300 rad/s (160
 * revolutions recorded, so that 1 and 1.3 fall on bins): the largest
 * amplitude, and the amplitude at an order (its bin). */
static double twin_spool_peaks(int lp_unbalance, double *at, const double *orders, int n,
                               char labels[][96], int *n_labels, int max_labels)
{
    rotor_model m;
    rotor_model_preset("twin-spool", &m);
    if (!lp_unbalance)
        for (int d = 0; d < m.n_disks; d++)
            if (m.disks[d].shaft == rotor_model_shaft(&m, "lp"))
                m.disks[d].e = 0;
    rotor_system *s = make(&m);
    rotor_run r;
    rotor_run_defaults(s, 300, &r);
    r.out_dof[0] = rotor_dof_node(s, 0, 4);
    r.solver.transient_revs = 200;
    r.solver.record_revs = 160;
    rotor_response out;
    rotor_error err;
    assert_int_equal(rotor_response_run(s, &r, NULL, &out, NULL, NULL, NULL, &err), ROTOR_OK);
    rotor_spectrum sp;
    assert_int_equal(rotor_spectrum_compute(out.y[0], out.n_samples, out.dt, 300, &sp, &err),
                     ROTOR_OK);
    double bin = sp.df_hz / sp.f_rot_hz;
    for (int k = 0; k < n; k++)
        at[k] = sp.amp[(int)lround(orders[k] / bin)];
    rotor_forcing fo;
    rotor_forcing_of(s, &r, &fo);
    *n_labels = 0;
    for (int k = 0; k < sp.n_peaks && *n_labels < max_labels; k++)
        if (rotor_forcing_label(s, &fo, sp.peaks[k].order, bin, labels[*n_labels], 96))
            (*n_labels)++;
    double top = sp.peaks[0].amp;
    rotor_spectrum_free(&sp);
    rotor_response_free(&out);
    rotor_system_free(s);
    return top;
}

/* Both spools unbalanced: the Hertz inter-shaft bearing mixes their
 * orders, and peaks at combinations m + n r_hp (m, n != 0) show, labelled;
 * with the LP unbalance removed the combinations with the LP order (1.6 =
 * 2 r_hp - 1, 2.3 = 1 + r_hp, 2.9 = 3 r_hp - 1) vanish (below 1e-4 of the
 * largest peak; with both unbalances they are above 1e-3). */
static void test_combination_peaks_need_both_unbalances(void **state)
{
    (void)state;
    const double orders[3] = {1.6, 2.3, 2.9};
    double both[3], hp_only[3];
    char labels[10][96];
    int nl;
    double top_both = twin_spool_peaks(1, both, orders, 3, labels, &nl, 10);
    int mixed = 0;
    for (int k = 0; k < nl; k++) {
        print_message("  labelled peak: %s\n", labels[k]);
        /* a combination: a constant and r_hp in one label */
        if (strstr(labels[k], "r_hp") && strpbrk(labels[k], "+-"))
            mixed++;
    }
    int nl2;
    double top_hp = twin_spool_peaks(0, hp_only, orders, 3, labels, &nl2, 10);
    for (int k = 0; k < 3; k++)
        print_message("measured: order %.1f at %.2e / %.2e of the largest peak (both / HP "
                      "only)\n", orders[k], both[k] / top_both, hp_only[k] / top_hp);
    assert_true(mixed >= 2);
    for (int k = 0; k < 3; k++) {
        assert_true(both[k] > 1e-3 * top_both);
        assert_true(hp_only[k] < 1e-4 * top_hp);
    }
}

int main(void)
{
    openblas_set_num_threads(1);   /* as the programs: the hashes are theirs */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_one_shaft_results_bitwise_unchanged),
        cmocka_unit_test(test_tied_shafts_equal_the_merged_shaft),
        cmocka_unit_test(test_whirl_split_scales_with_ratio_and_swaps_with_sense),
        cmocka_unit_test(test_peak_labels_combinations_and_ties),
        cmocka_unit_test(test_forcing_period_with_hertz_inter_shaft_bearing),
        cmocka_unit_test(test_inter_shaft_cage_speed),
        cmocka_unit_test(test_rub_friction_sign_follows_the_spin),
        cmocka_unit_test(test_outer_unbalance_at_its_order),
        cmocka_unit_test(test_combination_peaks_need_both_unbalances),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
