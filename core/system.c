/* core/system.c - assembly of the global matrices (docs/model.md s1-s3,
 * s12), the static equilibrium (s6), the modal problem and Rayleigh damping
 * (s3), and the frequency-domain unbalance response.  The DOF layout comes
 * from rotor_layout_of(); the nonlinear connections from the kind table
 * (core/conn.c). */
#include "core/internal.h"

#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Adds the 8x8 element matrix E at global DOF offset o of the n x n A. */
static void add_element(double *A, int n, int o, const double *E, double scale)
{
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < 8; j++)
            A[(o + i) * n + o + j] += scale * E[8 * i + j];
}

void system_add_pair(double *A, int n, int a, int b, const double k[4])
{
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            A[(a + i) * n + a + j] += k[2 * i + j];
            if (b >= 0) {
                A[(b + i) * n + b + j] += k[2 * i + j];
                A[(a + i) * n + b + j] -= k[2 * i + j];
                A[(b + i) * n + a + j] -= k[2 * i + j];
            }
        }
}

double system_disk_ratio(const rotor_system *sys, int d)
{
    return sys->model.shafts[sys->model.disks[d].shaft].speed_ratio;
}

/* x DOF of a bearing's inner side and of its outer side (the outer ring,
 * the other shaft's node, or -1 for ground). */
static void bearing_dofs(const rotor_system *s, int b, int *a, int *o)
{
    const rotor_bearing *br = &s->model.bearings[b];
    *a = rotor_layout_node(&s->layout, br->shaft, br->node);
    if (br->outer_shaft >= 0)
        *o = rotor_layout_node(&s->layout, br->outer_shaft, br->outer_node);
    else
        *o = s->layout.ring[b];
}

/* The ball bearings' tangents (inter-shaft ones included; the static
 * equilibrium's or an operating point's) in K_lin, as pairs on (inner,
 * outer). */
static void add_ball_tangents(const rotor_system *s, const double tangent[][4], double *K_lin)
{
    for (int b = 0; b < s->model.n_bearings; b++) {
        if (s->model.bearings[b].type != ROTOR_BEARING_BALL)
            continue;
        int a, o;
        bearing_dofs(s, b, &a, &o);
        system_add_pair(K_lin, s->n, a, o, tangent[b]);
    }
}

void system_add_circulatory(const rotor_system *sys, double speed, double *K)
{
    if (!sys->Kc)
        return;
    size_t nn = (size_t)sys->n * (size_t)sys->n;
    for (size_t i = 0; i < nn; i++)
        K[i] -= speed * sys->Kc[i];
}

void system_linearised(const rotor_system *sys, const rotor_maneuver *mv, double speed,
                       const rotor_operating_point *op, double *K_lin, double *D)
{
    int n = sys->n;
    size_t nn = (size_t)n * n;
    if (K_lin) {
        memcpy(K_lin, sys->K, nn * sizeof *K_lin);
        add_ball_tangents(sys, op ? op->tangent : sys->tangent, K_lin);
        system_add_circulatory(sys, speed, K_lin);
    }
    if (D) {
        for (size_t i = 0; i < nn; i++)
            D[i] = sys->C[i] + speed * sys->G[i];
    }
    /* the squeeze-film dampers where the rotor stands (docs/supports.md) */
    conn_sfd_linearised(sys, op ? op->x : sys->x_static, K_lin, D);
    if (mv)
        system_maneuver_loads(sys, mv, speed, NULL, K_lin, D);
}

rotor_status system_linearised_at(const rotor_system *sys, const rotor_maneuver *mv,
                                  double speed, rotor_linearise at, double *K_lin, double *D,
                                  rotor_error *err)
{
    if (at == ROTOR_LINEARISE_REST) {
        system_linearised(sys, mv, speed, NULL, K_lin, D);
        return ROTOR_OK;
    }
    rotor_operating_point op;
    if (!(op.x = dense_alloc(sys->n, 1)))
        return rotor_fail(err, ROTOR_ENOMEM, "system_linearised_at", "out of memory");
    rotor_status st = rotor_operating_point_at(sys, mv, speed, &op, err);
    if (st == ROTOR_OK)
        system_linearised(sys, mv, speed, &op, K_lin, D);
    free(op.x);
    return st;
}

/* x DOF of the housing of bearing b's squeeze-film damper (a casing), or
 * -1 for ground. */
static int sfd_housing_dof(const rotor_system *s, const rotor_bearing *br)
{
    int h = br->sfd.housing[0] ? rotor_model_casing(&s->model, br->sfd.housing) : -1;
    return h >= 0 ? s->layout.casing[h] : -1;
}

/* Casings (docs/supports.md): lumped masses on springs and dampers to
 * ground, loaded by gravity and (as lumped masses) by maneuvers. */
static void assemble_casings(rotor_system *s, double zc)
{
    const rotor_model *m = &s->model;
    int n = s->n;
    for (int c = 0; c < m->n_casings; c++) {
        const rotor_casing *k = &m->casings[c];
        int o = s->layout.casing[c];
        s->M[o * n + o] += k->m;
        s->M[(o + 1) * n + o + 1] += k->m;
        double kk[4] = {k->kx, 0, 0, k->ky}, cc[4] = {k->cx, 0, 0, k->cy};
        system_add_pair(s->K, n, o, -1, kk);
        system_add_pair(s->C, n, o, -1, cc);
        s->f_g[o + 1] -= k->m * m->g;
        s->lumped[s->n_lumped++] = (rotor_lumped){.dof = o, .m = k->m, .z = k->z - zc,
                                                  .disk = -1};
    }
}

static rotor_status assemble(rotor_system *s)
{
    const rotor_model *m = &s->model;
    const rotor_layout *l = &s->layout;
    int n = s->n;
    double E8[64];
    for (int sh = 0; sh < m->n_shafts; sh++) {
        const rotor_shaft *shaft = &m->shafts[sh];
        int g0 = l->node0[sh] / 4;   /* global index of the shaft's node 1 */
        s->z[g0] = shaft->z0;
        for (int e = 0; e < shaft->n_elements; e++) {
            const rotor_element *el = &m->elements[shaft->first + e];
            double E = el->E > 0 ? el->E : shaft->E, rho = el->rho > 0 ? el->rho : shaft->rho;
            int o = l->node0[sh] + 4 * e;
            s->z[g0 + e + 1] = s->z[g0 + e] + el->L;
            /* M_T, M_R, K and G of the element (conical or uniform) */
            beam_section sec = beam_section_of(el);
            double MR[64], K8[64], G8[64];
            if (shaft->beam == ROTOR_BEAM_TIMOSHENKO)
                beam_timoshenko_section(E, shaft->nu, rho, &sec, el->L, E8, MR, K8, G8);
            else
                beam_rayleigh(E, rho, &sec, el->L, E8, MR, K8, G8);
            add_element(s->M, n, o, E8, 1);
            if (m->shaft_gravity) {
                /* consistent load -g M_T e_y: rows of the y DOFs summed over
                 * the y columns (docs/model.md s7) */
                for (int i = 0; i < 8; i++)
                    s->f_g[o + i] -= m->g * (E8[8 * i + 1] + E8[8 * i + 5]);
            }
            add_element(s->M, n, o, MR, 1);
            add_element(s->K, n, o, K8, 1);
            if (shaft->internal_damping > 0) {
                /* internal damping f = -beta_i K_e (v - W_s J x) in the
                 * fixed frame (docs/model.md s3): beta_i K_e on the
                 * velocities, -W_s beta_i K_e J on the displacements; K_e J
                 * takes column y into x and -x into y of each pair */
                double b = shaft->internal_damping, KJ[64];
                for (int i = 0; i < 8; i++)
                    for (int j = 0; j < 8; j += 2) {
                        KJ[8 * i + j] = K8[8 * i + j + 1];
                        KJ[8 * i + j + 1] = -K8[8 * i + j];
                    }
                add_element(s->C, n, o, K8, b);
                add_element(s->Kc, n, o, KJ, shaft->speed_ratio * b);
            }
            /* each shaft's gyroscopics at its own speed (s12): G holds
             * sum_s r_s G_s, so that (reference speed) G is the matrix */
            add_element(s->G, n, o, G8, shaft->speed_ratio);
        }
    }
    /* axial origin of the maneuver arms: mid-point of the two outermost
     * bearings to ground (docs/model.md s7, s12) */
    double lo = 1e300, hi = -1e300;
    for (int b = 0; b < m->n_bearings; b++) {
        const rotor_bearing *br = &m->bearings[b];
        if (br->outer_shaft >= 0)
            continue;
        double zb = s->z[l->node0[br->shaft] / 4 + br->node - 1];
        lo = fmin(lo, zb);
        hi = fmax(hi, zb);
    }
    double zc = lo <= hi ? 0.5 * (lo + hi) : 0.5 * (s->z[0] + s->z[s->n_shaft / 4 - 1]);
    for (int d = 0; d < m->n_disks; d++) {
        const rotor_disk *k = &m->disks[d];
        int o = rotor_layout_node(l, k->shaft, k->node);
        double r = m->shafts[k->shaft].speed_ratio;
        s->M[o * n + o] += k->m;
        s->M[(o + 1) * n + o + 1] += k->m;
        s->M[(o + 2) * n + o + 2] += k->Id;
        s->M[(o + 3) * n + o + 3] += k->Id;
        /* I_d tx'' + I_p W ty' = M_x, I_d ty'' - I_p W tx' = M_y (docs/model.md
         * s2), W the disk's own spin r_s times the reference speed (s12) */
        s->G[(o + 2) * n + o + 3] += r * k->Ip;
        s->G[(o + 3) * n + o + 2] -= r * k->Ip;
        s->f_g[o + 1] -= k->m * m->g;
        s->lumped[s->n_lumped++] = (rotor_lumped){.dof = o, .m = k->m,
                                                  .z = s->z[o / 4] - zc, .disk = d};
    }
    for (int b = 0; b < m->n_bearings; b++) {
        const rotor_bearing *br = &m->bearings[b];
        int a, o;
        bearing_dofs(s, b, &a, &o);
        if (br->type == ROTOR_BEARING_LINEAR) {
            double k[4] = {br->kxx, br->kxy, br->kyx, br->kyy};
            double c[4] = {br->cxx, br->cxy, br->cyx, br->cyy};
            system_add_pair(s->K, n, a, o, k);
            system_add_pair(s->C, n, a, o, c);
            continue;
        }
        if (br->outer_shaft >= 0)
            continue;   /* an inter-shaft ball bearing has no ring */
        int r = o;
        s->M[r * n + r] += br->ring_m;
        s->M[(r + 1) * n + r + 1] += br->ring_m;
        double k[4] = {br->ring_k, 0, 0, br->ring_k};
        double c[4] = {br->ring_c, 0, 0, br->ring_c};
        system_add_pair(s->K, n, r, -1, k);
        system_add_pair(s->C, n, r, -1, c);
        s->f_g[r + 1] -= br->ring_m * m->g;
        s->lumped[s->n_lumped++] = (rotor_lumped){.dof = r, .m = br->ring_m,
                                                  .z = s->z[a / 4] - zc, .disk = -1};
        if (br->sfd.on) {
            /* the damper's centring spring (squirrel cage), ring - housing */
            double ks[4] = {br->sfd.k, 0, 0, br->sfd.k};
            system_add_pair(s->K, n, r, sfd_housing_dof(s, br), ks);
        }
    }
    assemble_casings(s, zc);
    double w = 0;
    for (int i = 0; i < n; i++)
        if (rotor_layout_translational(l, i))
            w += fabs(s->f_g[i]);
    s->weight = w;
    return ROTOR_OK;
}

static double max_abs(const double *v, int n)
{
    double m = 0;
    for (int i = 0; i < n; i++)
        m = fmax(m, fabs(v[i]));
    return m;
}

/* The connections that act at rest (ball bearings), balls at their t = 0
 * angles (docs/model.md s6). */
typedef struct static_conns {
    int n;
    rotor_conn c[ROTOR_MAX_CONNS];
} static_conns;

/* The linear part and the load of a static problem: K x + f_b(x) = f
 * (the rest's K and f_g, or an operating point's). */
typedef struct static_problem {
    const double *K, *f;
    const char *where;   /* the error's function */
} static_problem;

/* Residual K x + f_b(x) - f (docs/model.md s6), tangent to J when not NULL. */
static void static_residual(const rotor_system *s, const static_problem *pb,
                            const static_conns *sc, const double *x, double *res, double *J)
{
    int n = s->n;
    dense_matvec(pb->K, n, n, x, res);
    for (int i = 0; i < n; i++)
        res[i] -= pb->f[i];
    if (J)
        memcpy(J, pb->K, (size_t)n * n * sizeof *J);
    for (int k = 0; k < sc->n; k++) {
        const rotor_conn *c = &sc->c[k];
        double z[2], F[2], Jz[4];
        conn_relative(c, x, z);
        c->kind->force(c, z, NULL, F, J ? Jz : NULL, NULL);
        /* the internal force: +F at side a, -F at side b */
        res[c->a] += F[0];
        res[c->a + 1] += F[1];
        if (c->b >= 0) {
            res[c->b] -= F[0];
            res[c->b + 1] -= F[1];
        }
        if (J)
            system_add_pair(J, n, c->a, c->b, Jz);
    }
}

/* The squeeze-film dampers' centres (docs/supports.md): the ring's rest
 * relative to its housing ("rest") or 0 ("axis"); a ring whose rest is at
 * or beyond the clearance fails here, for every analysis alike. */
static rotor_status sfd_centres(rotor_system *s, const double *x, rotor_error *err)
{
    for (int b = 0; b < s->model.n_bearings; b++) {
        const rotor_bearing *br = &s->model.bearings[b];
        s->sfd_centre[b][0] = s->sfd_centre[b][1] = 0;
        int r = s->layout.ring[b];
        if (!br->sfd.on || r < 0)
            continue;
        int h = sfd_housing_dof(s, br);
        double dx = x[r] - (h >= 0 ? x[h] : 0), dy = x[r + 1] - (h >= 0 ? x[h + 1] : 0);
        if (br->sfd.centre == ROTOR_SFD_CENTRE_REST) {
            s->sfd_centre[b][0] = dx;
            s->sfd_centre[b][1] = dy;
            continue;
        }
        double eps = hypot(dx, dy) / br->sfd.c;
        if (!(eps < 1)) {
            char f[96];
            snprintf(f, sizeof f, "bearings.%s.ring.sfd", br->name);
            return rotor_fail_field(
                err, ROTOR_EINVAL, "static_equilibrium", f,
                "bearing %s: at rest its ring sits at eccentricity ratio %.4g of its "
                "squeeze-film damper (%.3g m off the housing centre, clearance %.3g m): "
                "stiffen the centring spring or centre the damper at rest",
                br->name, eps, hypot(dx, dy), br->sfd.c);
        }
    }
    return ROTOR_OK;
}

/* The rounding floor of the residual at x: 64 ulp of the largest sum of
 * the stiffness terms |K_ij x_j| in a row.  A fine mesh of a stiff shaft
 * on soft supports (256 elements of 4 mm sagging 5e-5 m: row sums of
 * 5e8 N) cannot evaluate its residual
 * closer than that, whatever x. */
static double residual_floor(const rotor_system *s, const double *K, const double *x)
{
    int n = s->n;
    double m = 0;
    for (int i = 0; i < n; i++) {
        double row = 0;
        for (int j = 0; j < n; j++)
            row += fabs(K[(size_t)i * n + j] * x[j]);
        m = fmax(m, row);
    }
    return 64 * DBL_EPSILON * m;
}

/* docs/model.md s6: start from soft linear springs (1e7 N/m) in place of the
 * ball bearings, which puts balls in contact, then Newton with
 * backtracking to a residual below 1e-9 of the weight, or below the
 * residual's rounding floor at the start where that is larger
 * (residual_floor; at most 1e-6 of the weight).  x (n) receives the
 * solution. */
static rotor_status static_newton(const rotor_system *s, const static_problem *pb,
                                  const static_conns *sc, double *x, rotor_error *err)
{
    int n = s->n;
    rotor_status st = ROTOR_OK;
    double *J = dense_alloc(n, n), *res = dense_alloc(n, 1), *dx = dense_alloc(n, 1),
           *xt = dense_alloc(n, 1), *rt = dense_alloc(n, 1), *xp = dense_alloc(n, 1);
    lapack_int *ipiv = malloc((size_t)n * sizeof *ipiv);
    if (!J || !res || !dx || !xt || !rt || !xp || !ipiv) {
        st = rotor_fail(err, ROTOR_ENOMEM, pb->where, "out of memory");
        goto done;
    }
    memcpy(J, pb->K, (size_t)n * n * sizeof *J);
    for (int k = 0; k < sc->n; k++) {
        double soft[4] = {1e7, 0, 0, 1e7};
        system_add_pair(J, n, sc->c[k].a, sc->c[k].b, soft);
    }
    memcpy(x, pb->f, (size_t)n * sizeof *x);
    if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, n, 1, J, n, ipiv, x, 1) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, pb->where,
                        "the rotor is not supported: the stiffness matrix is singular");
        goto done;
    }
    /* the floor at the starting state, whose scale is the equilibrium's
     * for a supported rotor (a floor taken along the way would grow with
     * a Newton that runs away, and accept it), and never above 1e-6 of the
     * weight */
    double wt = fmax(s->weight, 1e-3);
    double tol = fmax(1e-9 * wt, fmin(residual_floor(s, pb->K, x), 1e-6 * wt));
    static_residual(s, pb, sc, x, res, NULL);
    double rn = max_abs(res, n);
    int it = 0;
    while (rn > tol) {
        if (++it > 100) {
            st = rotor_fail(err, ROTOR_ENOCONV, pb->where,
                            "Newton stopped after 100 iterations at residual %.3g N (tolerance %.3g N)",
                            rn, tol);
            goto done;
        }
        /* Newton's step, and where its line search finds no descent (a
         * contact that opens or closes makes the tangent a poor model: a
         * ball bearing with its balls free adds nothing to it) the step of
         * the tangent with soft springs on the connections, stiffer each
         * time (the start's 1e7 N/m, up to 1e11); failing all, the plain
         * step's last trial as before */
        double rnt = 0;
        int descent = 0, plain = 0;
        for (int reg = 0; reg <= 5 && !descent; reg++) {
            double mu = reg == 0 ? 0 : 1e7 * pow(10, reg - 1);
            static_residual(s, pb, sc, x, res, J);
            for (int k = 0; mu > 0 && k < sc->n; k++) {
                double soft[4] = {mu, 0, 0, mu};
                system_add_pair(J, n, sc->c[k].a, sc->c[k].b, soft);
            }
            for (int i = 0; i < n; i++)
                dx[i] = -res[i];
            if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, n, 1, J, n, ipiv, dx, 1) != 0) {
                if (reg < 5 && sc->n > 0)
                    continue;
                st = rotor_fail(err, ROTOR_ESINGULAR, pb->where,
                                "singular tangent stiffness at iteration %d", it);
                goto done;
            }
            double lambda = 1;
            for (int ls = 0; ls < 40; ls++) {
                for (int i = 0; i < n; i++)
                    xt[i] = x[i] + lambda * dx[i];
                static_residual(s, pb, sc, xt, rt, NULL);
                rnt = max_abs(rt, n);
                if (rnt < rn || rnt <= tol) {
                    descent = 1;
                    break;
                }
                lambda *= 0.5;
            }
            if (!descent && reg == 0) {
                memcpy(xp, xt, (size_t)n * sizeof *xp);   /* the plain step's last trial */
                plain = 1;
            }
            if (sc->n == 0)
                break;
        }
        if (!descent && plain) {
            memcpy(xt, xp, (size_t)n * sizeof *xt);
            static_residual(s, pb, sc, xt, rt, NULL);
            rnt = max_abs(rt, n);
        }
        memcpy(x, xt, (size_t)n * sizeof *x);
        rn = rnt;
    }
done:
    free(J);
    free(res);
    free(dx);
    free(xt);
    free(rt);
    free(xp);
    free(ipiv);
    return st;
}

/* The bearings at state x: each one's load on the shaft at its inner race,
 * and the ball bearings' tangents (the other rows of tangent untouched). */
static void static_bearings(const rotor_system *s, const static_conns *sc, const double *x,
                            double tangent[][4], double load[][2])
{
    for (int k = 0; k < sc->n; k++) {
        const rotor_conn *c = &sc->c[k];
        double z[2], F[2];
        conn_relative(c, x, z);
        if (c->kind == &conn_kind_ball) {
            c->kind->force(c, z, NULL, F, tangent[c->index], NULL);
            load[c->index][0] = -F[0];   /* node a (the shaft) receives -F */
            load[c->index][1] = -F[1];
        }
    }
    for (int b = 0; b < s->model.n_bearings; b++)
        if (s->model.bearings[b].type == ROTOR_BEARING_LINEAR)
            system_linear_bearing_load(s, b, x, NULL, load[b]);
}

static rotor_status static_equilibrium(rotor_system *s, rotor_error *err)
{
    rotor_status st = ROTOR_OK;
    static_conns *sc = malloc(sizeof *sc);
    if (!sc)
        return rotor_fail(err, ROTOR_ENOMEM, "static_equilibrium", "out of memory");
    sc->n = conn_collect_all(s, NULL, 0, sc->c, ROTOR_MAX_CONNS);
    if (sc->n < 0) {
        st = rotor_fail(err, ROTOR_EINVAL, "static_equilibrium", "too many connections");
        goto done;
    }
    static_problem pb = {.K = s->K, .f = s->f_g, .where = "static_equilibrium"};
    double *x = s->x_static;
    if ((st = static_newton(s, &pb, sc, x, err)) != ROTOR_OK)
        goto done;
    static_bearings(s, sc, x, s->tangent, s->static_load);
    for (int d = 0; d < s->model.n_disks; d++) {
        const rotor_disk *k = &s->model.disks[d];
        int a = rotor_layout_node(&s->layout, k->shaft, k->node);
        s->rest[d][0] = x[a];
        s->rest[d][1] = x[a + 1];
        /* a stator on a casing is centred relative to the casing's rest */
        int cs = k->stator_casing[0] ? rotor_model_casing(&s->model, k->stator_casing) : -1;
        double cx = cs >= 0 ? x[s->layout.casing[cs]] : 0;
        double cy = cs >= 0 ? x[s->layout.casing[cs] + 1] : 0;
        switch (k->stator) {
        case ROTOR_STATOR_REST:
            s->stator[d][0] = x[a] - cx;
            s->stator[d][1] = x[a + 1] - cy;
            break;
        case ROTOR_STATOR_AXIS:
            s->stator[d][0] = s->stator[d][1] = 0;
            break;
        case ROTOR_STATOR_OFFSET:
            s->stator[d][0] = k->stator_x;
            s->stator[d][1] = k->stator_y;
            break;
        }
    }
    st = sfd_centres(s, x, err);
done:
    free(sc);
    return st;
}

/* Every bearing slot of op zero, its state array kept (the model's
 * bearings are filled after). */
static void op_clear(rotor_operating_point *op)
{
    double *x = op->x;
    memset(op, 0, sizeof *op);
    op->x = x;
}

void rotor_system_rest_point(const rotor_system *s, rotor_operating_point *op)
{
    memcpy(op->x, s->x_static, (size_t)s->n * sizeof *op->x);
    op_clear(op);
    for (int b = 0; b < s->model.n_bearings; b++) {
        rotor_system_bearing_static_load(s, b, op->load[b]);
        if (s->model.bearings[b].type == ROTOR_BEARING_BALL)
            memcpy(op->tangent[b], s->tangent[b], sizeof op->tangent[b]);
        op->sfd[b] = rotor_system_sfd_static(s, b, &op->sfd_eps[b], op->sfd_C[b]) == 0;
    }
}

rotor_status rotor_operating_point_at(const rotor_system *s, const rotor_maneuver *mv,
                                      double speed, rotor_operating_point *op, rotor_error *err)
{
    int n = s->n;
    rotor_status st = ROTOR_OK;
    static_conns *sc = malloc(sizeof *sc);
    double *K = dense_alloc(n, n), *f = dense_alloc(n, 1);
    if (!sc || !K || !f) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_operating_point_at", "out of memory");
        goto done;
    }
    sc->n = conn_collect_all(s, NULL, 0, sc->c, ROTOR_MAX_CONNS);
    if (sc->n < 0) {
        st = rotor_fail(err, ROTOR_EINVAL, "rotor_operating_point_at", "too many connections");
        goto done;
    }
    /* the rest's problem with the loads that stand still at speed: the
     * circulatory stiffness, the frame's K_B and its steady loads */
    memcpy(K, s->K, (size_t)n * n * sizeof *K);
    memcpy(f, s->f_g, (size_t)n * sizeof *f);
    system_add_circulatory(s, speed, K);
    if (mv)
        system_maneuver_loads(s, mv, speed, f, K, NULL);
    static_problem pb = {.K = K, .f = f, .where = "rotor_operating_point_at"};
    if ((st = static_newton(s, &pb, sc, op->x, err)) != ROTOR_OK)
        goto done;
    op_clear(op);
    static_bearings(s, sc, op->x, op->tangent, op->load);
    for (int b = 0; b < s->model.n_bearings; b++) {
        op->sfd[b] = conn_sfd_at(s, b, op->x, &op->sfd_eps[b], op->sfd_C[b]) == 0;
        if (op->sfd[b] && !(op->sfd_eps[b] < 1)) {
            char fd[96];
            snprintf(fd, sizeof fd, "bearings.%s.ring.sfd", s->model.bearings[b].name);
            st = rotor_fail_field(err, ROTOR_EINVAL, "rotor_operating_point_at", fd,
                                  "bearing %s: under the loads at %g rad/s its ring sits at "
                                  "eccentricity ratio %.4g of its squeeze-film damper",
                                  s->model.bearings[b].name, speed, op->sfd_eps[b]);
            goto done;
        }
    }
done:
    if (st != ROTOR_OK && err)
        err->speed = speed;
    free(sc);
    free(K);
    free(f);
    return st;
}

/* docs/model.md s3: bearings isotropised (k_iso = trace/2 in x and y), solve
 * K phi = w^2 M phi for the full system, x/y twins counted once. */
static rotor_status modal(rotor_system *s, rotor_error *err)
{
    int n = s->n;
    rotor_status st = ROTOR_OK;
    double *K = dense_alloc(n, n), *M = dense_alloc(n, n), *w = dense_alloc(n, 1);
    if (!K || !M || !w) {
        st = rotor_fail(err, ROTOR_ENOMEM, "modal", "out of memory");
        goto done;
    }
    memcpy(K, s->K, (size_t)n * n * sizeof *K);
    memcpy(M, s->M, (size_t)n * n * sizeof *M);
    for (int b = 0; b < s->model.n_bearings; b++) {
        const rotor_bearing *br = &s->model.bearings[b];
        int a, o;
        bearing_dofs(s, b, &a, &o);
        if (br->type == ROTOR_BEARING_BALL) {
            double t = 0.5 * (s->tangent[b][0] + s->tangent[b][3]);
            double k[4] = {t, 0, 0, t};
            system_add_pair(K, n, a, o, k);
        } else {
            /* K holds the bearing as given: swap it for its isotropic part */
            double t = 0.5 * (br->kxx + br->kyy);
            double k[4] = {t - br->kxx, -br->kxy, -br->kyx, t - br->kyy};
            system_add_pair(K, n, a, o, k);
        }
    }
    if (LAPACKE_dsygv(LAPACK_ROW_MAJOR, 1, 'N', 'U', n, K, n, M, n, w) != 0) {
        st = rotor_fail(err, ROTOR_ESINGULAR, "modal", "generalised eigenproblem failed");
        goto done;
    }
    s->n_freq = 0;
    for (int i = 0; i < n; i++) {
        double f = sqrt(fmax(w[i], 0));
        if (f < 1e-3)
            continue;   /* rigid-body motion */
        if (s->n_freq > 0 && fabs(f - s->freq[s->n_freq - 1]) <= 1e-6 * f)
            continue;   /* x/y twin */
        s->freq[s->n_freq++] = f;
    }
    if (s->model.damping == ROTOR_DAMPING_ALPHA_BETA) {
        s->alpha = s->model.alpha;
        s->beta = s->model.beta;
    } else if (s->model.zeta1 == 0 && s->model.zeta2 == 0) {
        s->alpha = s->beta = 0;
    } else if (s->n_freq < 2) {
        st = rotor_fail_field(err, ROTOR_EINVAL, "modal", "damping",
                              "Rayleigh damping from zeta1, zeta2 needs two natural frequencies; the model has %d",
                              s->n_freq);
        goto done;
    } else {
        /* zeta_i = alpha/(2 w_i) + beta w_i / 2 (the paper's alpha is misprinted) */
        double w1 = s->freq[0], w2 = s->freq[1], z1 = s->model.zeta1, z2 = s->model.zeta2;
        s->alpha = 2 * w1 * w2 * (z1 * w2 - z2 * w1) / (w2 * w2 - w1 * w1);
        s->beta = 2 * (z2 * w2 - z1 * w1) / (w2 * w2 - w1 * w1);
        /* a negative coefficient damps some modes negatively (an active
         * rotor): zeta2/zeta1 must lie within [w1/w2, w2/w1] */
        if (s->alpha < 0 || s->beta < 0)
            st = rotor_fail_field(err, ROTOR_EINVAL, "modal", "damping",
                                  "zeta1 = %g at %.6g rad/s and zeta2 = %g at %.6g rad/s give "
                                  "%s = %.6g < 0, negative damping of the %s modes; zeta2/zeta1 "
                                  "must lie within [%.6g, %.6g] (or give alpha, beta)",
                                  z1, w1, z2, w2, s->alpha < 0 ? "alpha" : "beta",
                                  s->alpha < 0 ? s->alpha : s->beta,
                                  s->alpha < 0 ? "lowest" : "highest", w1 / w2, w2 / w1);
    }
done:
    free(K);
    free(M);
    free(w);
    return st;
}

/* C = alpha M + beta K over the shaft DOF, with M, K of the shafts and disks
 * only (eq. 19); the bearing and ring dampers were added by assemble(). */
static void rayleigh(rotor_system *s)
{
    int n = s->n, ns = s->n_shaft;
    double *Ms = s->M, *Ks = s->K;   /* shaft block: linear bearings are added below */
    for (int i = 0; i < ns; i++)
        for (int j = 0; j < ns; j++)
            s->C[i * n + j] += s->alpha * Ms[i * n + j] + s->beta * Ks[i * n + j];
    /* K's shaft block holds the linear bearing springs (to ground and
     * between shafts) too: take them out of the beta K term */
    for (int b = 0; b < s->model.n_bearings; b++) {
        const rotor_bearing *br = &s->model.bearings[b];
        if (br->type != ROTOR_BEARING_LINEAR)
            continue;
        int a, o;
        bearing_dofs(s, b, &a, &o);
        double k[4] = {-s->beta * br->kxx, -s->beta * br->kxy, -s->beta * br->kyx,
                       -s->beta * br->kyy};
        system_add_pair(s->C, n, a, o, k);
    }
}

rotor_status rotor_system_create(const rotor_model *m, rotor_system **out, rotor_error *err)
{
    *out = NULL;
    rotor_status st = rotor_model_check(m, err);
    if (st != ROTOR_OK)
        return st;
    rotor_system *s = calloc(1, sizeof *s);
    if (!s)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_system_create", "out of memory");
    s->model = *m;
    rotor_layout_of(m, &s->layout);
    s->n = s->layout.n;
    s->n_shaft = s->layout.n_shaft_dof;
    int n = s->n;
    s->z = dense_alloc(s->n_shaft / 4, 1);
    s->M = dense_alloc(n, n);
    s->K = dense_alloc(n, n);
    s->C = dense_alloc(n, n);
    s->G = dense_alloc(n, n);
    for (int sh = 0; sh < m->n_shafts; sh++)
        if (m->shafts[sh].internal_damping > 0 && !s->Kc && !(s->Kc = dense_alloc(n, n))) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_system_create", "out of memory");
            goto fail;
        }
    s->f_g = dense_alloc(n, 1);
    s->x_static = dense_alloc(n, 1);
    s->freq = dense_alloc(n, 1);
    if (!s->z || !s->M || !s->K || !s->C || !s->G || !s->f_g || !s->x_static || !s->freq) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_system_create", "out of memory");
        goto fail;
    }
    if ((st = assemble(s)) != ROTOR_OK || (st = static_equilibrium(s, err)) != ROTOR_OK ||
        (st = modal(s, err)) != ROTOR_OK)
        goto fail;
    rayleigh(s);
    *out = s;
    return ROTOR_OK;
fail:
    rotor_system_free(s);
    return st;
}

void rotor_system_free(rotor_system *s)
{
    if (!s)
        return;
    free(s->z);
    free(s->M);
    free(s->K);
    free(s->C);
    free(s->G);
    free(s->Kc);
    free(s->f_g);
    free(s->x_static);
    free(s->freq);
    free(s);
}

int rotor_system_dof(const rotor_system *s) { return s->n; }
const rotor_model *rotor_system_model(const rotor_system *s) { return &s->model; }
const rotor_layout *rotor_system_layout(const rotor_system *s) { return &s->layout; }
int rotor_system_natural_frequencies(const rotor_system *s, const double **f)
{
    *f = s->freq;
    return s->n_freq;
}
void rotor_system_rayleigh(const rotor_system *s, double *alpha, double *beta)
{
    *alpha = s->alpha;
    *beta = s->beta;
}
const double *rotor_system_static(const rotor_system *s) { return s->x_static; }

void rotor_system_bearing_static_load(const rotor_system *s, int b, double F[2])
{
    F[0] = s->static_load[b][0];
    F[1] = s->static_load[b][1];
}

void system_linear_bearing_load(const rotor_system *sys, int b, const double *x, const double *v,
                                double F[2])
{
    const rotor_bearing *k = &sys->model.bearings[b];
    int a = rotor_layout_node(&sys->layout, k->shaft, k->node);
    int o = k->outer_shaft >= 0 ? rotor_layout_node(&sys->layout, k->outer_shaft, k->outer_node)
                                : -1;
    double z[2] = {x[a], x[a + 1]}, zd[2] = {v ? v[a] : 0, v ? v[a + 1] : 0};
    if (o >= 0) {
        z[0] -= x[o];
        z[1] -= x[o + 1];
        zd[0] -= v ? v[o] : 0;
        zd[1] -= v ? v[o + 1] : 0;
    }
    F[0] = -(k->kxx * z[0] + k->kxy * z[1] + k->cxx * zd[0] + k->cxy * zd[1]);
    F[1] = -(k->kyx * z[0] + k->kyy * z[1] + k->cyx * zd[0] + k->cyy * zd[1]);
}
int rotor_dof_node(const rotor_system *s, int shaft, int node)
{
    return rotor_layout_node(&s->layout, shaft, node);
}
int rotor_dof_ring(const rotor_system *s, int b)
{
    return b >= 0 && b < s->model.n_bearings ? s->layout.ring[b] : -1;
}
int rotor_dof_casing(const rotor_system *s, int c)
{
    return rotor_layout_casing(&s->layout, c);
}
void rotor_system_bearing_tangent(const rotor_system *s, int b, double k[4])
{
    const rotor_bearing *br = &s->model.bearings[b];
    if (br->type == ROTOR_BEARING_BALL) {
        memcpy(k, s->tangent[b], 4 * sizeof *k);
    } else {
        k[0] = br->kxx; k[1] = br->kxy; k[2] = br->kyx; k[3] = br->kyy;
    }
}
void rotor_system_disk_rest(const rotor_system *s, int d, double *x, double *y)
{
    *x = s->rest[d][0];
    *y = s->rest[d][1];
}
void rotor_system_stator(const rotor_system *s, int d, double st[2])
{
    st[0] = s->stator[d][0];
    st[1] = s->stator[d][1];
}

void rotor_run_defaults(const rotor_system *sys, double speed, rotor_run *run)
{
    memset(run, 0, sizeof *run);
    run->speed = speed;
    run->maneuver.attitude = ROTOR_ATTITUDE_NONE;
    run->maneuver.v = 200;
    run->maneuver.sense = 1;
    rotor_solver_defaults(&run->solver);
    run->unbalance = 1;
    run->n_out = 1;
    const rotor_model *m = &sys->model;
    run->out_dof[0] = m->n_disks > 0 ? rotor_layout_node(&sys->layout, m->disks[0].shaft,
                                                         m->disks[0].node)
                                     : 0;
}

