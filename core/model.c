/* core/model.c - model construction (shafts, lookups), the checks a model
 * must pass, status names and the error path.  The presets live in
 * core/presets.c. */
#include "core/internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static rotor_status fail_v(rotor_error *err, rotor_status code, const char *where,
                           const char *field, const char *fmt, va_list ap)
{
    if (!err)
        return code;
    err->code = code;
    snprintf(err->where, sizeof err->where, "%s", where);
    snprintf(err->field, sizeof err->field, "%s", field ? field : "");
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    return code;
}

rotor_status rotor_fail(rotor_error *err, rotor_status code, const char *where, const char *fmt,
                        ...)
{
    va_list ap;
    va_start(ap, fmt);
    rotor_status st = fail_v(err, code, where, NULL, fmt, ap);
    va_end(ap);
    return st;
}

rotor_status rotor_fail_field(rotor_error *err, rotor_status code, const char *where,
                              const char *field, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    rotor_status st = fail_v(err, code, where, field, fmt, ap);
    va_end(ap);
    return st;
}

const char *rotor_status_name(rotor_status s)
{
    switch (s) {
    case ROTOR_OK: return "ok";
    case ROTOR_EINVAL: return "invalid";
    case ROTOR_ENOMEM: return "out-of-memory";
    case ROTOR_ESINGULAR: return "singular";
    case ROTOR_ENOCONV: return "newton-not-converged";
    case ROTOR_EDIVERGED: return "diverged";
    case ROTOR_ECANCELLED: return "cancelled";
    }
    return "unknown";
}

void rotor_model_empty(rotor_model *m)
{
    memset(m, 0, sizeof *m);
    m->damping = ROTOR_DAMPING_ZETA;
    m->zeta1 = 0.02;
    m->zeta2 = 0.02;
    m->g = 10;
}

int rotor_model_add_shaft(rotor_model *m, const char *name, double E, double rho, double z0,
                          double speed_ratio, const rotor_element *els, int n)
{
    if (m->n_shafts >= ROTOR_MAX_SHAFTS || n < 0 || m->n_elements + n > ROTOR_MAX_ELEMENTS)
        return -1;
    rotor_shaft *s = &m->shafts[m->n_shafts];
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "%s", name);
    s->E = E;
    s->rho = rho;
    s->z0 = z0;
    s->speed_ratio = speed_ratio;
    s->beam = ROTOR_BEAM_RAYLEIGH;
    s->nu = 0.3;
    s->first = m->n_elements;
    s->n_elements = n;
    if (n > 0 && els != &m->elements[m->n_elements])
        memcpy(&m->elements[m->n_elements], els, sizeof *els * (size_t)n);
    m->n_elements += n;
    return m->n_shafts++;
}

int rotor_model_shaft(const rotor_model *m, const char *name)
{
    for (int s = 0; s < m->n_shafts; s++)
        if (strcmp(m->shafts[s].name, name) == 0)
            return s;
    return -1;
}

int rotor_model_disk(const rotor_model *m, const char *name)
{
    for (int d = 0; d < m->n_disks; d++)
        if (strcmp(m->disks[d].name, name) == 0)
            return d;
    return -1;
}

int rotor_model_bearing(const rotor_model *m, const char *name)
{
    for (int b = 0; b < m->n_bearings; b++)
        if (strcmp(m->bearings[b].name, name) == 0)
            return b;
    return -1;
}

int rotor_model_casing(const rotor_model *m, const char *name)
{
    for (int c = 0; c < m->n_casings; c++)
        if (strcmp(m->casings[c].name, name) == 0)
            return c;
    return -1;
}

int rotor_model_shaft_nodes(const rotor_model *m, int s)
{
    return s >= 0 && s < m->n_shafts ? m->shafts[s].n_elements + 1 : 0;
}

double rotor_model_node_z(const rotor_model *m, int s, int node)
{
    const rotor_shaft *sh = &m->shafts[s];
    double z = sh->z0;
    for (int e = 0; e < node - 1 && e < sh->n_elements; e++)
        z += m->elements[sh->first + e].L;
    return z;
}

void rotor_solver_defaults(rotor_solver *s)
{
    s->steps_per_rev = 256;
    s->transient = ROTOR_TRANSIENT_FIXED;
    s->transient_revs = 300;
    s->record_revs = 128;
    s->beta = 0.25;
    s->gamma = 0.5;
    s->tol = 1e-10;
    s->max_iter = 50;
    s->bound = 1e-2;
}

/* ---- checks ---------------------------------------------------------------- */

#define CHECK(cond, field, ...)                                                          \
    do {                                                                                 \
        if (!(cond))                                                                     \
            return rotor_fail_field(err, ROTOR_EINVAL, "rotor_model_check", field,       \
                                    __VA_ARGS__);                                        \
    } while (0)

static int finite_all(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

/* Dotted path of a shaft in the model document: "shaft" in the one-shaft
 * form, "shafts.<name>" otherwise. */
static void shaft_field(const rotor_model *m, int s, const char *member, char *out, size_t n)
{
    int single = m->n_shafts == 1 && strcmp(m->shafts[0].name, "shaft") == 0;
    if (single)
        snprintf(out, n, "shaft%s%s", member ? "." : "", member ? member : "");
    else
        snprintf(out, n, "shafts.%s%s%s", m->shafts[s].name, member ? "." : "",
                 member ? member : "");
}

static rotor_status check_shafts(const rotor_model *m, rotor_error *err)
{
    char f[96];
    CHECK(m->n_shafts >= 1 && m->n_shafts <= ROTOR_MAX_SHAFTS, "shafts",
          "the model needs 1..%d shafts", ROTOR_MAX_SHAFTS);
    CHECK(m->n_elements >= 1 && m->n_elements <= ROTOR_MAX_ELEMENTS, "shafts",
          "the shafts need 1..%d elements in all", ROTOR_MAX_ELEMENTS);
    int next = 0;
    for (int s = 0; s < m->n_shafts; s++) {
        const rotor_shaft *sh = &m->shafts[s];
        shaft_field(m, s, NULL, f, sizeof f);
        CHECK(sh->name[0] != '\0', f, "shaft %d has no name", s + 1);
        for (int t = 0; t < s; t++)
            CHECK(strcmp(m->shafts[t].name, sh->name) != 0, f, "two shafts are called %s",
                  sh->name);
        CHECK(sh->first == next && sh->n_elements >= 1, f, "shaft %s needs 1 or more elements",
              sh->name);
        next += sh->n_elements;
        shaft_field(m, s, "E", f, sizeof f);
        CHECK(isfinite(sh->E) && sh->E > 0, f, "shaft %s: E must be > 0", sh->name);
        shaft_field(m, s, "rho", f, sizeof f);
        CHECK(isfinite(sh->rho) && sh->rho > 0, f, "shaft %s: rho must be > 0", sh->name);
        shaft_field(m, s, "nu", f, sizeof f);
        CHECK(isfinite(sh->nu) && sh->nu > -1 && sh->nu < 0.5, f,
              "shaft %s: Poisson's ratio nu must be in (-1, 0.5)", sh->name);
        shaft_field(m, s, "beam", f, sizeof f);
        CHECK(sh->beam == ROTOR_BEAM_RAYLEIGH || sh->beam == ROTOR_BEAM_TIMOSHENKO, f,
              "shaft %s: unknown beam theory", sh->name);
        shaft_field(m, s, "z0", f, sizeof f);
        CHECK(isfinite(sh->z0), f, "shaft %s: z0 must be finite", sh->name);
        shaft_field(m, s, "speed_ratio", f, sizeof f);
        CHECK(isfinite(sh->speed_ratio) && sh->speed_ratio != 0, f,
              "shaft %s: speed_ratio must be a non-zero number (negative: counter-rotating)",
              sh->name);
        shaft_field(m, s, "internal_damping", f, sizeof f);
        CHECK(isfinite(sh->internal_damping) && sh->internal_damping >= 0, f,
              "shaft %s: internal_damping must be a finite number >= 0 [s]", sh->name);
        for (int i = 0; i < sh->n_elements; i++) {
            const rotor_element *e = &m->elements[sh->first + i];
            char mem[40];
            snprintf(mem, sizeof mem, "elements.%d", i);
            shaft_field(m, s, mem, f, sizeof f);
            CHECK(isfinite(e->L) && e->L > 0, f, "shaft %s element %d: L must be > 0", sh->name,
                  i);
            CHECK(isfinite(e->R) && e->R > 0, f, "shaft %s element %d: R must be > 0", sh->name,
                  i);
            CHECK(isfinite(e->r) && e->r >= 0 && e->r < e->R, f,
                  "shaft %s element %d: need 0 <= r < R", sh->name, i);
            CHECK(!e->conical || (isfinite(e->R_end) && e->R_end > 0 && isfinite(e->r_end) &&
                                  e->r_end >= 0 && e->r_end < e->R_end),
                  f, "shaft %s element %d: need 0 <= r_end < R_end", sh->name, i);
            CHECK(isfinite(e->E) && e->E >= 0 && isfinite(e->rho) && e->rho >= 0, f,
                  "shaft %s element %d: E and rho must be > 0 (or absent)", sh->name, i);
        }
    }
    CHECK(next == m->n_elements, "shafts", "the element list does not match the shafts");
    return ROTOR_OK;
}

static rotor_status check_node(const rotor_model *m, int s, int node, const char *field,
                               const char *what, rotor_error *err)
{
    CHECK(s >= 0 && s < m->n_shafts, field, "%s: no such shaft", what);
    int nodes = rotor_model_shaft_nodes(m, s);
    CHECK(node >= 1 && node <= nodes, field, "%s: node %d outside 1..%d of shaft %s", what, node,
          nodes, m->shafts[s].name);
    return ROTOR_OK;
}

static rotor_status check_disks(const rotor_model *m, rotor_error *err)
{
    char f[96];
    CHECK(m->n_disks >= 0 && m->n_disks <= ROTOR_MAX_DISKS, "disks", "at most %d disks",
          ROTOR_MAX_DISKS);
    for (int d = 0; d < m->n_disks; d++) {
        const rotor_disk *k = &m->disks[d];
        snprintf(f, sizeof f, "disks.%s", k->name);
        double v[] = {k->m, k->Id, k->Ip, k->e, k->phase, k->rub_delta, k->rub_k_o, k->rub_mu,
                      k->stator_x, k->stator_y};
        CHECK(finite_all(v, 10), f, "disk %s: non-finite value", k->name);
        rotor_status st = check_node(m, k->shaft, k->node, f, k->name, err);
        if (st != ROTOR_OK)
            return st;
        CHECK(k->m >= 0 && k->Id >= 0 && k->Ip >= 0 && k->e >= 0, f,
              "disk %s: m, Id, Ip, e must be >= 0", k->name);
        CHECK(k->rub_delta >= 0 && k->rub_k_o >= 0 && k->rub_mu >= 0, f,
              "disk %s: rub delta, k_o, mu must be >= 0", k->name);
        snprintf(f, sizeof f, "disks.%s.rub", k->name);
        CHECK(!k->rub_on || k->rub_k_o > 0, f,
              "disk %s: rub is switched on but its rub has no contact stiffness k_o > 0",
              k->name);
        snprintf(f, sizeof f, "disks.%s.rub.casing", k->name);
        CHECK(!k->stator_casing[0] || rotor_model_casing(m, k->stator_casing) >= 0, f,
              "disk %s: its stator is on casing %s, which the model does not have", k->name,
              k->stator_casing);
    }
    return ROTOR_OK;
}

/* docs/supports.md: a casing is a lumped mass held to ground in x and y. */
static rotor_status check_casings(const rotor_model *m, rotor_error *err)
{
    char f[96];
    CHECK(m->n_casings >= 0 && m->n_casings <= ROTOR_MAX_CASINGS, "casings",
          "at most %d casings", ROTOR_MAX_CASINGS);
    for (int c = 0; c < m->n_casings; c++) {
        const rotor_casing *k = &m->casings[c];
        snprintf(f, sizeof f, "casings.%s", k->name);
        CHECK(k->name[0] != '\0', "casings", "casing %d has no name", c + 1);
        for (int o = 0; o < c; o++)
            CHECK(strcmp(m->casings[o].name, k->name) != 0, f, "two casings are called %s",
                  k->name);
        double v[] = {k->m, k->kx, k->ky, k->cx, k->cy, k->z};
        CHECK(finite_all(v, 6), f, "casing %s: non-finite value", k->name);
        snprintf(f, sizeof f, "casings.%s.m", k->name);
        CHECK(k->m > 0, f, "casing %s: m must be > 0", k->name);
        snprintf(f, sizeof f, "casings.%s", k->name);
        CHECK(k->kx > 0 && k->ky > 0, f,
              "casing %s: kx and ky must be > 0 (a casing is held to ground)", k->name);
        CHECK(k->cx >= 0 && k->cy >= 0, f, "casing %s: cx, cy must be >= 0", k->name);
    }
    return ROTOR_OK;
}

/* docs/supports.md: a squeeze-film damper sits under the ring of a ball
 * bearing to ground. */
static rotor_status check_sfd(const rotor_model *m, const rotor_bearing *k, rotor_error *err)
{
    char f[96];
    const rotor_sfd *d = &k->sfd;
    snprintf(f, sizeof f, "bearings.%s.ring.sfd", k->name);
    CHECK(k->type == ROTOR_BEARING_BALL && k->outer_shaft < 0, f,
          "bearing %s: a squeeze-film damper needs a ball bearing to ground (its ring)",
          k->name);
    double v[] = {d->R, d->L, d->c, d->mu, d->k, d->p_cav};
    CHECK(finite_all(v, 6), f, "bearing %s: non-finite squeeze-film value", k->name);
    CHECK(d->R > 0 && d->L > 0 && d->c > 0 && d->mu > 0, f,
          "bearing %s: squeeze-film R, L, c, mu must be > 0", k->name);
    CHECK(d->k >= 0 && d->p_cav >= 0, f, "bearing %s: squeeze-film k, p_cav must be >= 0",
          k->name);
    CHECK(d->cavitation == ROTOR_CAVITATION_PI || d->cavitation == ROTOR_CAVITATION_FULL, f,
          "bearing %s: unknown cavitation model", k->name);
    CHECK(d->centre == ROTOR_SFD_CENTRE_REST || d->centre == ROTOR_SFD_CENTRE_AXIS, f,
          "bearing %s: unknown damper centre", k->name);
    snprintf(f, sizeof f, "bearings.%s.ring.sfd.housing", k->name);
    CHECK(!d->housing[0] || rotor_model_casing(m, d->housing) >= 0, f,
          "bearing %s: its damper's housing is casing %s, which the model does not have",
          k->name, d->housing);
    return ROTOR_OK;
}

static rotor_status check_bearings(const rotor_model *m, rotor_error *err)
{
    char f[96];
    CHECK(m->n_bearings >= 0 && m->n_bearings <= ROTOR_MAX_BEARINGS, "bearings",
          "at most %d bearings", ROTOR_MAX_BEARINGS);
    for (int b = 0; b < m->n_bearings; b++) {
        const rotor_bearing *k = &m->bearings[b];
        snprintf(f, sizeof f, "bearings.%s", k->name);
        rotor_status st = check_node(m, k->shaft, k->node, f, k->name, err);
        if (st != ROTOR_OK)
            return st;
        int inter = k->outer_shaft >= 0;
        if (inter) {
            snprintf(f, sizeof f, "bearings.%s.between", k->name);
            CHECK(k->outer_shaft != k->shaft, f,
                  "bearing %s: an inter-shaft bearing must join two different shafts", k->name);
            if ((st = check_node(m, k->outer_shaft, k->outer_node, f, k->name, err)) != ROTOR_OK)
                return st;
            snprintf(f, sizeof f, "bearings.%s", k->name);
        }
        if (k->type == ROTOR_BEARING_BALL) {
            double v[] = {k->Kb, k->delta0, k->r_i, k->R_o, k->ring_m, k->ring_k, k->ring_c};
            CHECK(finite_all(v, 7), f, "bearing %s: non-finite value", k->name);
            CHECK(k->Nb >= 1 && k->Nb <= ROTOR_MAX_BALLS, f, "bearing %s: Nb must be 1..%d",
                  k->name, ROTOR_MAX_BALLS);
            CHECK(k->Kb > 0, f, "bearing %s: Kb must be > 0", k->name);
            CHECK(k->r_i > 0 && k->R_o > 0, f, "bearing %s: r_i, R_o must be > 0", k->name);
            if (!inter) {
                char g[96];
                snprintf(g, sizeof g, "bearings.%s.ring.m", k->name);
                CHECK(k->ring_m > 0, g, "bearing %s: ring mass must be > 0", k->name);
                snprintf(g, sizeof g, "bearings.%s.ring", k->name);
                CHECK(k->ring_k >= 0 && k->ring_c >= 0, g, "bearing %s: ring k, c must be >= 0",
                      k->name);
            }
        } else if (k->type == ROTOR_BEARING_LINEAR) {
            double v[] = {k->kxx, k->kxy, k->kyx, k->kyy, k->cxx, k->cxy, k->cyx, k->cyy};
            CHECK(finite_all(v, 8), f, "bearing %s: non-finite value", k->name);
            CHECK(k->kxx >= 0 && k->kyy >= 0 && k->cxx >= 0 && k->cyy >= 0, f,
                  "bearing %s: kxx, kyy, cxx, cyy must be >= 0", k->name);
            CHECK(k->n_table >= 0 && k->n_table <= ROTOR_MAX_TABLE, f,
                  "bearing %s: a table has 1..%d speeds", k->name, ROTOR_MAX_TABLE);
            CHECK(k->table_interp == ROTOR_TABLE_LINEAR || k->table_interp == ROTOR_TABLE_PCHIP,
                  f, "bearing %s: unknown table interpolation", k->name);
            for (int i = 0; i < k->n_table; i++) {
                double sp = k->table_speed[i];
                CHECK(isfinite(sp) && sp >= 0 && (i == 0 || sp > k->table_speed[i - 1]), f,
                      "bearing %s: table speeds must be finite, >= 0 and ascending", k->name);
                for (int c = 0; c < 8; c++)
                    CHECK(isfinite(k->table[c][i]) &&
                              (c == 1 || c == 2 || c == 5 || c == 6 || k->table[c][i] >= 0),
                          f, "bearing %s: table: non-finite value, or a direct coefficient < 0",
                          k->name);
            }
        } else {
            CHECK(0, f, "bearing %s: unknown type", k->name);
        }
        if (k->sfd.on && (st = check_sfd(m, k, err)) != ROTOR_OK)
            return st;
    }
    return ROTOR_OK;
}

/* The shape-preserving derivative at an end of a PCHIP table (h0 the end
 * interval, m0 its slope; h1, m1 the next), as scipy's PchipInterpolator. */
static int sgn(double v) { return (v > 0) - (v < 0); }

static double pchip_end(double h0, double h1, double m0, double m1)
{
    double d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if (sgn(d) != sgn(m0))
        return 0;
    if (sgn(m0) != sgn(m1) && fabs(d) > 3 * fabs(m0))
        return 3 * m0;
    return d;
}

/* PCHIP's derivative at table point k (Fritsch-Carlson, the weighted
 * harmonic mean of the slopes on either side; 0 at an extremum). */
static double pchip_slope(const double *x, const double *y, int n, int k)
{
    if (n == 2)
        return (y[1] - y[0]) / (x[1] - x[0]);
    if (k == 0)
        return pchip_end(x[1] - x[0], x[2] - x[1], (y[1] - y[0]) / (x[1] - x[0]),
                         (y[2] - y[1]) / (x[2] - x[1]));
    if (k == n - 1)
        return pchip_end(x[n - 1] - x[n - 2], x[n - 2] - x[n - 3],
                         (y[n - 1] - y[n - 2]) / (x[n - 1] - x[n - 2]),
                         (y[n - 2] - y[n - 3]) / (x[n - 2] - x[n - 3]));
    double h0 = x[k] - x[k - 1], h1 = x[k + 1] - x[k];
    double m0 = (y[k] - y[k - 1]) / h0, m1 = (y[k + 1] - y[k]) / h1;
    if (m0 == 0 || m1 == 0 || sgn(m0) != sgn(m1))
        return 0;
    double w1 = 2 * h1 + h0, w2 = h1 + 2 * h0;
    return (w1 + w2) / (w1 / m0 + w2 / m1);
}

/* Table t over speeds x (n of them) at speed s, inside [x[0], x[n-1]]
 * between points i and i + 1. */
static double table_value(const rotor_bearing *k, const double *t, int i, double s)
{
    const double *x = k->table_speed;
    int n = k->n_table;
    double h = x[i + 1] - x[i], u = (s - x[i]) / h;
    if (k->table_interp != ROTOR_TABLE_PCHIP || n == 2)
        return t[i] + u * (t[i + 1] - t[i]);
    double d0 = pchip_slope(x, t, n, i), d1 = pchip_slope(x, t, n, i + 1);
    double u2 = u * u, u3 = u2 * u;
    return (2 * u3 - 3 * u2 + 1) * t[i] + (u3 - 2 * u2 + u) * h * d0 + (3 * u2 - 2 * u3) * t[i + 1] +
           (u3 - u2) * h * d1;
}

double *rotor_bearing_coefficient(rotor_bearing *b, int c)
{
    double *const at[8] = {&b->kxx, &b->kxy, &b->kyx, &b->kyy,
                           &b->cxx, &b->cxy, &b->cyx, &b->cyy};
    return at[c];
}

int rotor_model_at_speed(rotor_model *m, double speed)
{
    int tabulated = 0;
    for (int b = 0; b < m->n_bearings; b++) {
        rotor_bearing *k = &m->bearings[b];
        if (k->type != ROTOR_BEARING_LINEAR || k->n_table <= 0)
            continue;
        tabulated++;
        /* the table's own speed axis: the reference speed, or a shaft's */
        int ts = k->table_shaft - 1;
        double w = ts >= 0 && ts < m->n_shafts ? fabs(m->shafts[ts].speed_ratio) * speed : speed;
        int n = k->n_table, i = 0;
        while (i + 2 < n && w >= k->table_speed[i + 1])
            i++;
        /* the end values outside the table */
        int below = n == 1 || w <= k->table_speed[0], above = w >= k->table_speed[n - 1];
        for (int c = 0; c < 8; c++) {
            const double *t = k->table[c];
            *rotor_bearing_coefficient(k, c) = below   ? t[0]
                                               : above ? t[n - 1]
                                                       : table_value(k, t, i, w);
        }
    }
    return tabulated;
}

rotor_status rotor_model_support(rotor_model *m, double k, unsigned swept, rotor_error *err)
{
    if (!(k > 0) || !isfinite(k))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_model_support",
                          "the support stiffness must be positive and finite");
    if (m->n_bearings < 32 && (swept >> m->n_bearings) != 0)
        return rotor_fail(err, ROTOR_EINVAL, "rotor_model_support", "no such bearing");
    for (int b = 0; b < m->n_bearings; b++) {
        rotor_bearing *g = &m->bearings[b];
        if (swept & (1u << b)) {
            /* a spring between the same bodies: inner race and ground, or
             * the other shaft's node */
            rotor_bearing s = {0};
            memcpy(s.name, g->name, sizeof s.name);
            s.type = ROTOR_BEARING_LINEAR;
            s.shaft = g->shaft;
            s.node = g->node;
            s.outer_shaft = g->outer_shaft;
            s.outer_node = g->outer_node;
            s.kxx = s.kyy = k;
            *g = s;
            continue;
        }
        if (g->type == ROTOR_BEARING_BALL && g->sfd.on)
            return rotor_fail(err, ROTOR_EINVAL, "rotor_model_support",
                              "bearing %s has a squeeze-film damper: its film is damping only, "
                              "so an undamped map must sweep it", g->name);
        g->ring_c = 0;
        g->cxx = g->cxy = g->cyx = g->cyy = 0;
        for (int c = 4; c < 8; c++)
            for (int i = 0; i < g->n_table; i++)
                g->table[c][i] = 0;
    }
    for (int c = 0; c < m->n_casings; c++)
        m->casings[c].cx = m->casings[c].cy = 0;
    m->damping = ROTOR_DAMPING_ALPHA_BETA;
    m->alpha = m->beta = 0;
    m->zeta1 = m->zeta2 = 0;
    for (int s = 0; s < m->n_shafts; s++)
        m->shafts[s].internal_damping = 0;
    return ROTOR_OK;
}

/* Does bearing b carry static load in direction dir (0 x, 1 y)? A ball
 * bearing does (its contacts close under load) when its ring is held; a
 * linear one when its stiffness in that direction is > 0. */
static int bearing_holds(const rotor_bearing *k, int dir)
{
    if (k->type == ROTOR_BEARING_LINEAR)
        return (dir == 0 ? k->kxx : k->kyy) > 0;
    return k->outer_shaft >= 0 || k->ring_k > 0 || (k->sfd.on && k->sfd.k > 0);
}

/* Every shaft must be held against its two rigid-body motions in each
 * plane (translation and tilt): at two distinct axial stations by
 * bearings to ground or to a shaft that is held itself (docs/model.md s6).
 * Checked on the structure before any Newton, so that an unsupported rotor
 * gets a message that says so. */
static rotor_status check_supports(const rotor_model *m, rotor_error *err)
{
    for (int b = 0; b < m->n_bearings; b++) {
        const rotor_bearing *k = &m->bearings[b];
        char f[96];
        snprintf(f, sizeof f, "bearings.%s.ring.k", k->name);
        CHECK(k->type != ROTOR_BEARING_BALL || k->outer_shaft >= 0 || k->ring_k > 0 ||
                  (k->sfd.on && k->sfd.k > 0),
              f,
              "bearing %s: ring.k = 0 leaves its outer ring without support (a free mass): "
              "give the ring a stiffness to ground%s", k->name,
              k->sfd.on ? " or its squeeze-film damper a centring spring sfd.k > 0" : "");
    }
    for (int dir = 0; dir < 2; dir++) {
        int held[ROTOR_MAX_SHAFTS] = {0};
        for (int changed = 1; changed;) {
            changed = 0;
            for (int s = 0; s < m->n_shafts; s++) {
                if (held[s])
                    continue;
                /* distinct stations (z) that hold shaft s */
                double zs[2 * ROTOR_MAX_BEARINGS];
                int nz = 0;
                for (int b = 0; b < m->n_bearings; b++) {
                    const rotor_bearing *k = &m->bearings[b];
                    int node = -1, other = -1;
                    if (k->shaft == s) {
                        node = k->node;
                        other = k->outer_shaft;
                    } else if (k->outer_shaft == s) {
                        node = k->outer_node;
                        other = k->shaft;
                    }
                    if (node < 0 || !bearing_holds(k, dir) || (other >= 0 && !held[other]))
                        continue;
                    double z = rotor_model_node_z(m, s, node);
                    int dup = 0;
                    for (int i = 0; i < nz; i++)
                        dup |= fabs(zs[i] - z) <= 1e-12;
                    if (!dup)
                        zs[nz++] = z;
                }
                if (nz >= 2) {
                    held[s] = 1;
                    changed = 1;
                }
            }
        }
        for (int s = 0; s < m->n_shafts; s++) {
            if (held[s])
                continue;
            char f[96];
            shaft_field(m, s, NULL, f, sizeof f);
            int count = 0;
            for (int b = 0; b < m->n_bearings; b++)
                count += m->bearings[b].shaft == s || m->bearings[b].outer_shaft == s;
            char who[ROTOR_NAME_LEN + 8];
            if (m->n_shafts == 1 && strcmp(m->shafts[0].name, "shaft") == 0)
                snprintf(who, sizeof who, "the shaft");
            else
                snprintf(who, sizeof who, "shaft %s", m->shafts[s].name);
            return rotor_fail_field(
                err, ROTOR_EINVAL, "rotor_model_check", f,
                "%s is not supported in %s: a shaft needs bearings at two or more distinct "
                "nodes, to ground or to a supported shaft (it has %d bearing%s); otherwise the "
                "rotor is a mechanism (free to move as a rigid body)",
                who, dir == 0 ? "x" : "y", count, count == 1 ? "" : "s");
        }
    }
    return ROTOR_OK;
}

rotor_status rotor_model_check(const rotor_model *m, rotor_error *err)
{
    rotor_status st;
    if ((st = check_shafts(m, err)) != ROTOR_OK || (st = check_casings(m, err)) != ROTOR_OK ||
        (st = check_disks(m, err)) != ROTOR_OK || (st = check_bearings(m, err)) != ROTOR_OK)
        return st;
    if (m->damping == ROTOR_DAMPING_ZETA) {
        CHECK(isfinite(m->zeta1) && isfinite(m->zeta2) && m->zeta1 >= 0 && m->zeta2 >= 0,
              "damping", "damping ratios must be >= 0");
    } else {
        CHECK(isfinite(m->alpha) && isfinite(m->beta), "damping", "alpha, beta must be finite");
    }
    CHECK(isfinite(m->g) && m->g >= 0, "g", "g must be >= 0");
    return check_supports(m, err);
}

/* ---- the DOF layout ------------------------------------------------------------- */

void rotor_layout_of(const rotor_model *m, rotor_layout *l)
{
    memset(l, 0, sizeof *l);
    int n = 0;
    l->n_shafts = m->n_shafts;
    for (int s = 0; s < m->n_shafts; s++) {
        l->node0[s] = n;
        l->nodes[s] = m->shafts[s].n_elements + 1;
        n += 4 * l->nodes[s];
    }
    l->n_shaft_dof = n;
    for (int b = 0; b < ROTOR_MAX_BEARINGS; b++)
        l->ring[b] = -1;
    for (int b = 0; b < m->n_bearings; b++)
        if (m->bearings[b].type == ROTOR_BEARING_BALL && m->bearings[b].outer_shaft < 0) {
            l->ring[b] = n;
            n += 2;
        }
    l->n_casings = m->n_casings;
    for (int c = 0; c < ROTOR_MAX_CASINGS; c++)
        l->casing[c] = -1;
    for (int c = 0; c < m->n_casings && c < ROTOR_MAX_CASINGS; c++) {
        l->casing[c] = n;
        n += 2;
    }
    l->n = n;
}

int rotor_layout_node(const rotor_layout *l, int s, int node)
{
    if (s < 0 || s >= l->n_shafts || node < 1 || node > l->nodes[s])
        return -1;
    return l->node0[s] + 4 * (node - 1);
}

int rotor_layout_ring(const rotor_layout *l, int b)
{
    return b >= 0 && b < ROTOR_MAX_BEARINGS ? l->ring[b] : -1;
}

int rotor_layout_casing(const rotor_layout *l, int c)
{
    return c >= 0 && c < l->n_casings ? l->casing[c] : -1;
}

int rotor_layout_translational(const rotor_layout *l, int i)
{
    return i < l->n_shaft_dof ? (i % 4) < 2 : 1;
}

int rotor_layout_describe(const rotor_layout *l, int i, rotor_dof_info *info)
{
    memset(info, 0, sizeof *info);
    if (i < 0 || i >= l->n)
        return -1;
    if (i < l->n_shaft_dof) {
        int s = l->n_shafts - 1;
        while (s > 0 && l->node0[s] > i)
            s--;
        info->kind = ROTOR_DOF_NODE;
        info->shaft = s;
        info->node = (i - l->node0[s]) / 4 + 1;
        info->component = (i - l->node0[s]) % 4;
        info->bearing = -1;
        info->casing = -1;
        return 0;
    }
    for (int c = 0; c < l->n_casings; c++)
        if (i == l->casing[c] || i == l->casing[c] + 1) {
            info->kind = ROTOR_DOF_CASING;
            info->casing = c;
            info->bearing = -1;
            info->shaft = -1;
            info->component = i - l->casing[c];
            return 0;
        }
    for (int b = 0; b < ROTOR_MAX_BEARINGS; b++)
        if (l->ring[b] >= 0 && (i == l->ring[b] || i == l->ring[b] + 1)) {
            info->kind = ROTOR_DOF_RING;
            info->bearing = b;
            info->casing = -1;
            info->shaft = -1;
            info->component = i - l->ring[b];
            return 0;
        }
    return -1;
}
