/* core/conn_sfd.c - the squeeze-film damper as a connection kind
 * (docs/supports.md): a ball bearing's outer ring is the journal of a
 * short-bearing (Ocvirk) film in its housing (ground or a casing).  The
 * first kind whose force depends on the relative velocity.  Pure
 * functions, thread-safe.
 *
 * The film.  With the journal at z from the housing centre and moving at
 * zd, the film thickness at angle theta is h = c - z.n, n = (cos, sin),
 * and the short-bearing Reynolds equation d/dx(h^3 dp/dx) = 12 mu dh/dt
 * with p = 0 at the land edges gives p = (6 mu/h^3)(zd.n)(L^2/4 - x^2).
 * Over the land, int p dx = mu L^3 (zd.n)/h^3, so the film pushes the
 * journal with -R int n mu L^3 (zd.n)/h^3 dtheta; the internal force on
 * the left-hand side of the equation of motion is its negative,
 *     F = mu R L^3 A zd,   A = int n n^T / h^3 dtheta,
 * over the whole circle (2 pi film) or, for the pi film, where p > 0:
 * where zd.n > 0, the half circle centred on the direction of zd (found
 * from zd at each call).  At that arc's ends the integrand vanishes, so
 * moving the ends adds nothing to the derivatives:
 *     dF/dzd = mu R L^3 A,   dF/dz = 3 mu R L^3 int (zd.n) n n^T / h^4.
 * The integrals are taken in closed form in the frame of the eccentricity
 * (psi from z's direction) with Sommerfeld's substitution
 * 1 - eps cos psi = (1 - eps^2)/(1 + eps cos g), which turns every
 * integrand into a trigonometric polynomial of degree <= 3 in g. */
#include "core/internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Antiderivatives in g of (cos g + eps)^a sin^b g, a + b = 2 and 3,
 * without their terms linear in g (those enter through the arc's length
 * in g, added by the caller). */
typedef struct film_prims {
    double p20, p11, p02, p30, p21, p12, p03;
} film_prims;

static void prims_at(double cg, double sg, double e, film_prims *p)
{
    double ce = cg + e;
    p->p20 = 0.5 * sg * cg + 2 * e * sg;
    p->p11 = 0.5 * sg * sg - e * cg;
    p->p02 = -0.5 * sg * cg;
    p->p30 = sg - sg * sg * sg / 3 + 1.5 * e * sg * cg + 3 * e * e * sg;
    p->p21 = -ce * ce * ce / 3;
    p->p12 = sg * sg * sg / 3 - 0.5 * e * sg * cg;
    p->p03 = -cg + cg * cg * cg / 3;
}

/* The film integrals in the eccentricity frame (r along z, t at +90 deg),
 * without the 1/c^3 and 1/c^4: a = int n n^T/(1 - eps cos)^3 as (rr, rt,
 * tt); b = int n n n/(1 - eps cos)^4 as (rrr, rrt, rtt, ttt), over psi in
 * [psi1, psi1 + pi] (arc; c1, s1 = cos, sin psi1) or the whole circle
 * (arc = 0).  With Sommerfeld's cos g = (cos psi - eps)/(1 - eps cos psi),
 * sin g = s sin psi/(1 - eps cos psi) the arc's ends need no libm call;
 * its length in g is pi + 2 (d2 - d1), d = atan2(b sin psi, 1 - b cos psi),
 * b = eps/(1 + s) (g = psi + 2 d, the true anomaly of the eccentric
 * anomaly psi), one atan2 for the difference. */
static void film_integrals(double eps, int arc, double c1, double s1, double a[3], double b[4])
{
    double s2 = 1 - eps * eps, s = sqrt(s2);
    double s3 = s2 * s, s4 = s2 * s2, s5 = s4 * s, s6 = s4 * s2, s7 = s6 * s;
    if (!arc) {
        /* the whole circle: g runs over [0, 2 pi] too */
        a[0] = M_PI * (1 + 2 * eps * eps) / s5;
        a[1] = 0;
        a[2] = M_PI / s3;
        b[0] = M_PI * eps * (3 + 2 * eps * eps) / s7;
        b[1] = 0;
        b[2] = M_PI * eps / s5;
        b[3] = 0;
        return;
    }
    double beta = eps / (1 + s);
    /* the arc's ends: psi1 and psi2 = psi1 + pi */
    double x1 = 1 - beta * c1, y1 = beta * s1, x2 = 1 + beta * c1, y2 = -beta * s1;
    double dg = M_PI + 2 * atan2(y2 * x1 - x2 * y1, x1 * x2 + y1 * y2);
    double h1 = 1 - eps * c1, h2 = 1 + eps * c1;
    film_prims p1, p2;
    prims_at((c1 - eps) / h1, s * s1 / h1, eps, &p1);
    prims_at((-c1 - eps) / h2, -s * s1 / h2, eps, &p2);
    /* int cos^i sin^j psi (1 - eps cos psi)^-k dpsi
     *   = s^(j + 1 - 2k) int (cos g + eps)^i sin^j g (1 + eps cos g)^(k-1-i-j) dg */
    a[0] = ((0.5 + eps * eps) * dg + p2.p20 - p1.p20) / s5;
    a[1] = (p2.p11 - p1.p11) / s4;
    a[2] = (0.5 * dg + p2.p02 - p1.p02) / s3;
    b[0] = ((1.5 * eps + eps * eps * eps) * dg + p2.p30 - p1.p30) / s7;
    b[1] = (p2.p21 - p1.p21) / s6;
    b[2] = (0.5 * eps * dg + p2.p12 - p1.p12) / s5;
    b[3] = (p2.p03 - p1.p03) / s4;
}

int conn_sfd_force(double c, double coef, int full, const double z[2], const double zd[2],
                   double F[2], double Jz[4], double Jv[4])
{
    double r2 = z[0] * z[0] + z[1] * z[1];
    if (!(r2 < c * c)) {
        /* at or beyond the clearance (or not a number): outside the model */
        F[0] = F[1] = 0;
        if (Jz)
            memset(Jz, 0, 4 * sizeof *Jz);
        if (Jv)
            memset(Jv, 0, 4 * sizeof *Jv);
        return -1;
    }
    double r = sqrt(r2), eps = r / c;
    double ex = r > 0 ? z[0] / r : 1, ey = r > 0 ? z[1] / r : 0;   /* e_r; e_t = (-ey, ex) */
    double vx = zd ? zd[0] : 0, vy = zd ? zd[1] : 0;
    double vr = vx * ex + vy * ey, vt = -vx * ey + vy * ex;
    double a[3], b[4];
    int half = 0;
    if (full) {
        film_integrals(eps, 0, 0, 0, a, b);
    } else if (vr == 0 && vt == 0) {
        /* at rest the pi film's arc is undefined (F = 0 whatever it is):
         * the tangent is the mean over arc directions, half the 2 pi film's */
        film_integrals(eps, 0, 0, 0, a, b);
        half = 1;
    } else {
        /* positive pressure where zd.n > 0: psi within pi/2 of zd's
         * direction alpha, from psi1 = alpha - pi/2 (cos psi1 = sin alpha,
         * sin psi1 = -cos alpha) */
        double v = hypot(vr, vt);
        film_integrals(eps, 1, vt / v, -vr / v, a, b);
    }
    double k = half ? 0.5 * coef : coef;
    /* the eccentricity frame: F_rt = k A v_rt, J_rt, then back with Q = [e_r e_t] */
    double Frt[2] = {k * (a[0] * vr + a[1] * vt), k * (a[1] * vr + a[2] * vt)};
    F[0] = ex * Frt[0] - ey * Frt[1];
    F[1] = ey * Frt[0] + ex * Frt[1];
    double Q[4] = {ex, -ey, ey, ex};
    if (Jv) {
        double Av[4] = {k * a[0], k * a[1], k * a[1], k * a[2]};
        double T[4];
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                T[2 * i + j] = Q[2 * i] * Av[j] + Q[2 * i + 1] * Av[2 + j];
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                Jv[2 * i + j] = T[2 * i] * Q[2 * j] + T[2 * i + 1] * Q[2 * j + 1];
    }
    if (Jz) {
        /* 3 mu R L^3 / c^4 (v_r B_r + v_t B_t), B_k = int n_k n n^T / h'^4 */
        double q = 3 * k / c;
        double Bz[4] = {q * (vr * b[0] + vt * b[1]), q * (vr * b[1] + vt * b[2]),
                        q * (vr * b[1] + vt * b[2]), q * (vr * b[2] + vt * b[3])};
        double T[4];
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                T[2 * i + j] = Q[2 * i] * Bz[j] + Q[2 * i + 1] * Bz[2 + j];
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2; j++)
                Jz[2 * i + j] = T[2 * i] * Q[2 * j] + T[2 * i + 1] * Q[2 * j + 1];
    }
    return 1;
}

/* p(theta, mid-land) = 1.5 mu L^2 (zd.n)/h^3.  In Sommerfeld's variable
 * (zd.n)/h^3 = q(g)/(c^3 s^6), q = (v_r (cos g + eps) + v_t s sin g)
 * (1 + eps cos g)^2: a smooth trigonometric polynomial of degree 3
 * whatever eps, so a scan of 48 points (cos, sin by rotation) brackets its
 * minimum and Newton on q' = 0 refines it. */
static void mid_q(double cg, double sg, double eps, double s, double vr, double vt, double *q,
                  double *q1, double *q2)
{
    double N = vr * (cg + eps) + vt * s * sg, N1 = -vr * sg + vt * s * cg, N2 = -(N - vr * eps);
    double D = 1 + eps * cg, D1 = -eps * sg, D2 = -eps * cg;
    *q = N * D * D;
    if (q1) {
        *q1 = N1 * D * D + 2 * N * D * D1;
        *q2 = N2 * D * D + 4 * N1 * D * D1 + 2 * N * (D1 * D1 + D * D2);
    }
}

double conn_sfd_min_pressure(double c, double L, double mu, const double z[2],
                             const double zd[2])
{
    double r2 = z[0] * z[0] + z[1] * z[1];
    if (!(r2 < c * c))
        return -INFINITY;
    double r = sqrt(r2), eps = r / c, s = sqrt(1 - eps * eps);
    double ex = r > 0 ? z[0] / r : 1, ey = r > 0 ? z[1] / r : 0;
    double vr = zd[0] * ex + zd[1] * ey, vt = -zd[0] * ey + zd[1] * ex;
    enum { SCAN = 48 };
    const double h = 2 * M_PI / SCAN, ch = cos(h), sh = sin(h);
    double best = INFINITY, gb = 0, cg = 1, sg = 0;
    for (int k = 0; k < SCAN; k++) {
        double q;
        mid_q(cg, sg, eps, s, vr, vt, &q, NULL, NULL);
        if (q < best) {
            best = q;
            gb = k * h;
        }
        double t = cg * ch - sg * sh;
        sg = sg * ch + cg * sh;
        cg = t;
    }
    double g = gb;
    for (int it = 0; it < 6; it++) {
        double q, q1, q2;
        mid_q(cos(g), sin(g), eps, s, vr, vt, &q, &q1, &q2);
        best = fmin(best, q);
        if (!(q2 > 0))
            break;   /* not a minimum's basin: keep the scan's value */
        double step = q1 / q2;
        if (fabs(step) > h)
            break;
        g -= step;
    }
    double q;
    mid_q(cos(g), sin(g), eps, s, vr, vt, &q, NULL, NULL);
    best = fmin(best, q);
    double s2 = s * s;
    return 1.5 * mu * L * L * best / (c * c * c * s2 * s2 * s2);
}

/* The damper of every ball bearing to ground that has one: the ring (side
 * a) against its housing (side b: a casing, or ground), offset by the
 * damper centre of the static problem (ring minus housing at rest for
 * "rest", 0 for "axis"). */
static int sfd_collect(const rotor_system *sys, const rotor_run *run, double angle,
                       rotor_conn *out, int max)
{
    (void)run;
    (void)angle;
    const rotor_model *md = &sys->model;
    int n = 0;
    for (int b = 0; b < md->n_bearings; b++) {
        const rotor_bearing *br = &md->bearings[b];
        if (!br->sfd.on || br->type != ROTOR_BEARING_BALL || sys->layout.ring[b] < 0)
            continue;
        if (n >= max)
            return -1;
        rotor_conn *c = &out[n++];
        memset(c, 0, sizeof *c);
        c->kind = &conn_kind_sfd;
        c->index = b;
        c->a = sys->layout.ring[b];
        int h = br->sfd.housing[0] ? rotor_model_casing(md, br->sfd.housing) : -1;
        c->b = h >= 0 ? sys->layout.casing[h] : -1;
        c->s[0] = sys->sfd_centre[b][0];
        c->s[1] = sys->sfd_centre[b][1];
        double L = br->sfd.L, cl = br->sfd.c;
        c->u.sfd = (conn_sfd_state){.p = br, .c = cl,
                                    .coef = br->sfd.mu * br->sfd.R * L * L * L / (cl * cl * cl),
                                    .full = br->sfd.cavitation == ROTOR_CAVITATION_FULL};
    }
    return n;
}

static int sfd_force(const rotor_conn *c, const double z[2], const double zd[2], double F[2],
                     double Jz[4], double Jv[4])
{
    const conn_sfd_state *st = &c->u.sfd;
    return conn_sfd_force(st->c, st->coef, st->full, z, zd, F, Jz, Jv);
}

static int sfd_domain(const rotor_conn *c, const double z[2], char *why, size_t n)
{
    const conn_sfd_state *st = &c->u.sfd;
    double r2 = z[0] * z[0] + z[1] * z[1];
    if (r2 < st->c * st->c)
        return 1;
    if (why)
        snprintf(why, n,
                 "bearing %s: the ring reached its squeeze-film damper's clearance "
                 "(eccentricity ratio %.6g >= 1, c = %.4g m)",
                 st->p->name, sqrt(r2) / st->c, st->c);
    return 0;
}

const rotor_conn_kind conn_kind_sfd = {
    .name = "sfd",
    .at_rest = 0,   /* no force at zero velocity; the centring spring is in K */
    .velocity = 1,
    .collect = sfd_collect,
    .start = NULL,
    .phase = NULL,
    .force = sfd_force,
    .domain = sfd_domain,
};

void conn_sfd_linearised(const rotor_system *sys, const double *x, double *K, double *D)
{
    rotor_conn c[ROTOR_MAX_BEARINGS];
    int n = sfd_collect(sys, NULL, 0, c, ROTOR_MAX_BEARINGS);
    for (int k = 0; k < n; k++) {
        double z[2], zd[2] = {0, 0}, F[2], Jz[4], Jv[4];
        conn_relative(&c[k], x, z);
        sfd_force(&c[k], z, zd, F, Jz, Jv);
        if (K)
            system_add_pair(K, sys->n, c[k].a, c[k].b, Jz);
        if (D)
            system_add_pair(D, sys->n, c[k].a, c[k].b, Jv);
    }
}

int conn_sfd_at(const rotor_system *sys, int b, const double *x, double *eps, double C[4])
{
    rotor_conn c[ROTOR_MAX_BEARINGS];
    int n = sfd_collect(sys, NULL, 0, c, ROTOR_MAX_BEARINGS);
    for (int k = 0; k < n; k++) {
        if (c[k].index != b)
            continue;
        double z[2], zd[2] = {0, 0}, F[2], Jz[4];
        conn_relative(&c[k], x, z);
        *eps = sqrt(z[0] * z[0] + z[1] * z[1]) / c[k].u.sfd.c;
        sfd_force(&c[k], z, zd, F, Jz, C);
        return 0;
    }
    return -1;
}

int rotor_system_sfd_static(const rotor_system *sys, int b, double *eps, double C[4])
{
    return conn_sfd_at(sys, b, sys->x_static, eps, C);
}
