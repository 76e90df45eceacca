/* api/result.c - core results -> the result document (docs/api.md).
 *
 * Single-threaded: runs after every task.  Numbers go through a builder
 * that refuses NaN and Infinity and remembers where the first one was, so
 * a bad number fails the job loudly instead of turning into null.
 */
#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"

typedef struct builder {
    int bad;          /* a non-finite number or an allocation failed */
    char where[96];   /* the member of the first non-finite number */
} builder;

static json_t *num(builder *b, double v, const char *where)
{
    int bad = 0;
    json_t *r = api_real(v, &bad);
    if (bad && !b->bad)
        snprintf(b->where, sizeof b->where, "%s", where);
    b->bad |= bad;
    return r;
}

static void set(builder *b, json_t *o, const char *key, json_t *v)
{
    if (!v || json_object_set_new(o, key, v) != 0)
        b->bad = 1;
}

static void append(builder *b, json_t *a, json_t *v)
{
    if (!v || json_array_append_new(a, v) != 0)
        b->bad = 1;
}

static json_t *new_object(builder *b)
{
    json_t *o = json_object();
    if (!o)
        b->bad = 1;
    return o;
}

static json_t *new_array(builder *b)
{
    json_t *a = json_array();
    if (!a)
        b->bad = 1;
    return a;
}

/* n numbers v[0], v[stride], ... */
static json_t *num_array(builder *b, const double *v, int n, int stride, const char *where)
{
    json_t *a = new_array(b);
    for (int i = 0; a && i < n; i++)
        append(b, a, num(b, v[(size_t)i * (size_t)stride], where));
    return a;
}

static json_t *xy(builder *b, double x, double y, const char *where)
{
    json_t *o = new_object(b);
    if (o) {
        set(b, o, "x", num(b, x, where));
        set(b, o, "y", num(b, y, where));
    }
    return o;
}

/* ---- model --------------------------------------------------------------- */

/* The members "static", "bearing_loads" and (with dampers) "sfd" of a
 * state the linear analyses linearise about, into o: the static
 * equilibrium at rest (the model's, prefix "model") or an operating point
 * (docs/model.md s6).  static: {x, y} of every disk, every bearing's inner
 * shaft node, every ring as <bearing>.ring and every casing;
 * bearing_loads: the force each bearing puts on the shaft at its inner
 * race; sfd: each damper's eccentricity ratio and the 2x2 damping it adds
 * to the linearised system. */
static void state_members(builder *b, json_t *o, const rotor_system *sys,
                          const rotor_operating_point *op, const char *prefix)
{
    const rotor_model *m = rotor_system_model(sys);
    const double *x = op->x;
    char ws[96], wl[96], wd[96];
    snprintf(ws, sizeof ws, "%s.static", prefix);
    snprintf(wl, sizeof wl, "%s.bearing_loads", prefix);
    snprintf(wd, sizeof wd, "%s.sfd", prefix);
    json_t *st = new_object(b);
    set(b, o, "static", st);
    for (int d = 0; st && d < m->n_disks; d++) {
        int k = rotor_dof_node(sys, m->disks[d].shaft, m->disks[d].node);
        set(b, st, m->disks[d].name, xy(b, x[k], x[k + 1], ws));
    }
    for (int i = 0; st && i < m->n_bearings; i++) {
        char name[API_NAME_LEN];
        int k = rotor_dof_node(sys, m->bearings[i].shaft, m->bearings[i].node);
        set(b, st, m->bearings[i].name, xy(b, x[k], x[k + 1], ws));
        k = rotor_dof_ring(sys, i);
        if (k < 0)
            continue;
        snprintf(name, sizeof name, "%s.ring", m->bearings[i].name);
        set(b, st, name, xy(b, x[k], x[k + 1], ws));
    }
    for (int c = 0; st && c < m->n_casings; c++) {
        int k = rotor_dof_casing(sys, c);
        set(b, st, m->casings[c].name, xy(b, x[k], x[k + 1], ws));
    }
    json_t *loads = new_object(b);
    set(b, o, "bearing_loads", loads);
    for (int i = 0; loads && i < m->n_bearings; i++)
        set(b, loads, m->bearings[i].name, xy(b, op->load[i][0], op->load[i][1], wl));
    json_t *sfd = NULL;
    for (int i = 0; i < m->n_bearings; i++) {
        if (!op->sfd[i])
            continue;
        if (!sfd && !(sfd = new_object(b)))
            break;
        json_t *d = new_object(b), *cm = new_array(b);
        if (!d || !cm) {
            json_decref(d);
            json_decref(cm);
            b->bad = 1;
            break;
        }
        set(b, d, "eps", num(b, op->sfd_eps[i], wd));
        append(b, cm, num_array(b, op->sfd_C[i], 2, 1, wd));
        append(b, cm, num_array(b, op->sfd_C[i] + 2, 2, 1, wd));
        set(b, d, "damping", cm);
        set(b, sfd, m->bearings[i].name, d);
    }
    if (sfd)
        set(b, o, "sfd", sfd);
}

static json_t *model_section(builder *b, const rotor_system *sys)
{
    const rotor_model *m = rotor_system_model(sys);
    const double *freqs = NULL;
    int n = rotor_system_natural_frequencies(sys, &freqs);
    double alpha = 0, beta = 0;
    rotor_system_rayleigh(sys, &alpha, &beta);
    json_t *o = new_object(b), *ray = new_object(b);
    if (!o || !ray) {
        json_decref(o);
        json_decref(ray);
        return NULL;
    }
    set(b, o, "dof", json_integer(rotor_system_dof(sys)));
    set(b, o, "natural_frequencies", num_array(b, freqs, n, 1, "model.natural_frequencies"));
    set(b, ray, "alpha", num(b, alpha, "model.rayleigh"));
    set(b, ray, "beta", num(b, beta, "model.rayleigh"));
    set(b, o, "rayleigh", ray);
    rotor_operating_point rest;
    if (!(rest.x = malloc(sizeof(double) * (size_t)rotor_system_dof(sys)))) {
        b->bad = 1;
    } else {
        rotor_system_rest_point(sys, &rest);
        state_members(b, o, sys, &rest, "model");
        free(rest.x);
    }
    /* where each shaft's nodes are and how fast it turns */
    json_t *shafts = new_object(b);
    for (int sh = 0; shafts && sh < m->n_shafts; sh++) {
        json_t *so = new_object(b), *z = new_array(b);
        if (!so || !z) {
            json_decref(so);
            json_decref(z);
            break;
        }
        int nodes = rotor_model_shaft_nodes(m, sh);
        set(b, so, "speed_ratio", num(b, m->shafts[sh].speed_ratio, "model.shafts"));
        set(b, so, "nodes", json_integer(nodes));
        for (int k = 1; k <= nodes; k++)
            append(b, z, num(b, rotor_model_node_z(m, sh, k), "model.shafts"));
        set(b, so, "z", z);
        set(b, so, "dof", json_integer(rotor_dof_node(sys, sh, 1)));
        set(b, shafts, m->shafts[sh].name, so);
    }
    set(b, o, "shafts", shafts);
    return o;
}

/* The location of an output entry: its shaft and node, its ring, or its
 * casing. */
static void put_location(builder *b, json_t *o, const api_job *job, api_node_ref ref)
{
    const rotor_model *m = &job->req.base.model;
    if (ref.casing) {
        set(b, o, "casing", json_string(m->casings[ref.index].name));
        return;
    }
    if (ref.ring) {
        set(b, o, "ring", json_string(m->bearings[ref.index].name));
        return;
    }
    set(b, o, "shaft", json_string(m->shafts[ref.shaft].name));
    set(b, o, "shaft_node", json_integer(ref.index));
}

/* Output node k's Poincare points: n_sec states of stride doubles each in
 * sec (NULL: none), its x and y columns. */
static json_t *poincare_entry(builder *b, const api_job *job, int k, const double *sec, int n_sec,
                              int stride, const char *where)
{
    api_node_ref ref = job->req.out_ref[k];
    int dof = api_dof_in(job->sys, ref);
    json_t *q = new_object(b);
    if (!q)
        return NULL;
    set(b, q, "node", json_string(job->req.out_name[k]));
    put_location(b, q, job, ref);
    set(b, q, "x", num_array(b, sec ? sec + dof : NULL, sec ? n_sec : 0, stride, where));
    set(b, q, "y", num_array(b, sec ? sec + dof + 1 : NULL, sec ? n_sec : 0, stride, where));
    return q;
}

/* The forcing of the run (docs/model.md s12): its orders with their
 * sources, whether it is periodic, its period and the section period of
 * regime labels, in reference revolutions. */
static json_t *forcing_section(builder *b, const rotor_system *sys, const rotor_forcing *fo)
{
    json_t *o = new_object(b), *orders = new_array(b);
    if (!o || !orders) {
        json_decref(o);
        json_decref(orders);
        return NULL;
    }
    set(b, o, "periodic", json_boolean(fo->periodic));
    set(b, o, "period_revs", json_integer(fo->period_revs));
    set(b, o, "section_revs", json_integer(fo->section_revs));
    set(b, o, "section_periodic", json_boolean(fo->section_periodic));
    for (int k = 0; k < fo->n; k++) {
        json_t *f = new_object(b);
        if (!f)
            break;
        char src[96];
        set(b, f, "order", num(b, fo->f[k].order, "forcing.orders"));
        set(b, f, "source", json_string(rotor_forcing_source(sys, &fo->f[k], src, sizeof src)));
        if (fo->f[k].rational) {
            char frac[48];
            snprintf(frac, sizeof frac, "%ld/%ld", fo->f[k].p, fo->f[k].q);
            set(b, f, "fraction", json_string(frac));
        }
        append(b, orders, f);
    }
    set(b, o, "orders", orders);
    return o;
}

/* ---- stability (docs/model.md s13) ------------------------------------------- */

static json_t *lyapunov_section(builder *b, const rotor_lyapunov *l)
{
    json_t *o = new_object(b), *blocks = new_array(b);
    if (!o || !blocks) {
        json_decref(o);
        json_decref(blocks);
        return NULL;
    }
    set(b, o, "k", json_integer(l->k));
    set(b, o, "exponents", num_array(b, l->exponents, l->k, 1, "lyapunov.exponents"));
    set(b, o, "errors", num_array(b, l->errors, l->k, 1, "lyapunov.errors"));
    set(b, o, "unit", json_string("1/s"));
    set(b, o, "method", json_string("QR once per revolution, unresolved modes deflated "
                                    "(docs/model.md s13)"));
    set(b, o, "error_rule", json_string("3 standard errors of the means of 8 blocks"));
    for (int k = 0; k < ROTOR_LYAPUNOV_BLOCKS; k++)
        append(b, blocks, num_array(b, l->block + (size_t)k * l->k, l->k, 1, "lyapunov.blocks"));
    set(b, o, "block_means", blocks);
    set(b, o, "warmup_revs", json_integer(l->warmup_revs));
    set(b, o, "record_revs", json_integer(l->revs));
    set(b, o, "unresolved_modes", json_integer(l->n_numerical));
    return o;
}

/* NaN marks "no value here": null, never a number. */
static json_t *num_or_null(builder *b, double v, const char *where);

static json_t *multiplier(builder *b, const rotor_multiplier *m, int with_section)
{
    json_t *o = new_object(b);
    if (!o)
        return NULL;
    set(b, o, "re", num(b, m->re, "multiplier"));
    set(b, o, "im", num(b, m->im, "multiplier"));
    set(b, o, "modulus", num(b, hypot(m->re, m->im), "multiplier"));
    set(b, o, "argument", num(b, atan2(m->im, m->re), "multiplier"));
    if (with_section) {
        json_t *f = new_object(b);
        set(b, o, "section_factor", f);
        if (f) {
            set(b, f, "re", num_or_null(b, m->sec_re, "multiplier"));
            set(b, f, "im", num_or_null(b, m->sec_im, "multiplier"));
        }
    }
    return o;
}

static json_t *numerical_multipliers(builder *b, const rotor_floquet *f)
{
    json_t *o = new_object(b);
    if (!o)
        return NULL;
    set(b, o, "count", json_integer(f->n_numerical));
    set(b, o, "largest_modulus", num(b, f->numerical_max, "numerical_multipliers"));
    set(b, o, "rule", json_string("modes of the linearised system with |lambda| dt > 2, "
                                  "split off before the eigenvalues are taken "
                                  "(docs/model.md s13)"));
    return o;
}

static void periodic_section(builder *b, json_t *doc, const api_job *job)
{
    const rotor_periodic *p = &job->periodic;
    json_t *o = new_object(b);
    set(b, doc, "periodic", o);
    if (b->bad)
        return;
    set(b, o, "period_revs", json_integer(p->period_revs));
    set(b, o, "period_s", num(b, p->period_s, "periodic.period_s"));
    set(b, o, "section_revs", json_integer(p->section_revs));
    set(b, o, "steps_per_period", json_integer(p->steps_per_period));
    set(b, o, "converged", json_boolean(p->converged));
    set(b, o, "iterations", json_integer(p->iterations));
    set(b, o, "residual", num(b, p->residual, "periodic.residual"));
    set(b, o, "residual_history", num_array(b, p->history, p->n_history, 1, "periodic.residual"));
    set(b, o, "x_scale", num(b, p->x_scale, "periodic.x_scale"));
    /* the orbit once per reference revolution over the period */
    json_t *poinc = new_array(b);
    set(b, o, "poincare", poinc);
    for (int k = 0; poinc && k < job->req.n_out; k++) {
        json_t *q = poincare_entry(b, job, k, p->section, p->n_section, p->n,
                                   "periodic.poincare");
        append(b, poinc, q);
        if (!q)
            break;
    }
    int sections = (int)(p->period_revs / (p->section_revs > 0 ? p->section_revs : 1));
    json_t *mu = new_array(b);
    set(b, o, "multipliers", mu);
    for (int j = 0; mu && j < p->floquet.n; j++)
        append(b, mu, multiplier(b, &p->floquet.mu[j], sections > 1));
    set(b, o, "numerical_multipliers", numerical_multipliers(b, &p->floquet));
    set(b, o, "stable", p->converged ? json_boolean(p->floquet.n_unstable == 0) : json_null());
    set(b, o, "unstable_count", json_integer(p->floquet.n_unstable));
    set(b, o, "lambda1", num(b, p->lambda1, "periodic.lambda1"));
    json_t *cr = new_object(b);
    set(b, o, "critical", cr);
    if (cr && p->floquet.n > 0) {
        const rotor_multiplier *m0 = &p->floquet.mu[0];
        double dist = fabs(hypot(m0->re, m0->im) - 1);
        /* the type of the bifurcation it would be, when it is near */
        set(b, cr, "type", json_string(rotor_critical_name(dist < 0.05 ? p->floquet.critical
                                                                        : ROTOR_CRITICAL_NONE)));
        set(b, cr, "multiplier", multiplier(b, m0, sections > 1));
        set(b, cr, "distance", num(b, dist, "periodic.critical"));
        /* within 5% of the unit circle: a bifurcation is near */
        set(b, cr, "near", json_boolean(dist < 0.05));
    }
    rotor_forcing fo;
    rotor_forcing_of(job->sys, &job->req.base.run, &fo);
    set(b, o, "forcing", forcing_section(b, job->sys, &fo));
    json_t *st = new_object(b);
    set(b, doc, "stats", st);
    if (!st)
        return;
    set(b, st, "steps", json_integer(p->steps));
    set(b, st, "newton_iterations_mean",
        num(b, p->steps > 0 ? (double)p->newton_iterations / (double)p->steps : 0, "stats"));
}

/* Up to this many multipliers (largest first) per continuation point. */
#define CONT_MULTIPLIERS 8

static json_t *branch_object(builder *b, const api_job *job, const rotor_branch *br)
{
    json_t *o = new_object(b);
    if (!o)
        return NULL;
    (void)job;
    json_t *vals = new_array(b), *pt = new_array(b), *nrm = new_array(b), *p2p = new_array(b),
           *sec = new_array(b), *stb = new_array(b), *uns = new_array(b), *l1 = new_array(b),
           *seg = new_array(b), *its = new_array(b), *res = new_array(b), *mus = new_array(b),
           *bif = new_array(b);
    set(b, o, "period_revs", json_integer(br->period_revs));
    set(b, o, "values", vals);
    set(b, o, "point", pt);
    set(b, o, "norm", nrm);
    set(b, o, "p2p", p2p);
    set(b, o, "section", sec);
    set(b, o, "stable", stb);
    set(b, o, "unstable_count", uns);
    set(b, o, "lambda1", l1);
    set(b, o, "segment", seg);
    set(b, o, "iterations", its);
    set(b, o, "residual", res);
    set(b, o, "multipliers", mus);
    set(b, o, "bifurcations", bif);
    set(b, o, "segments", json_integer(br->n_segments));
    set(b, o, "end", json_string(br->end));
    if (b->bad)
        return o;
    for (int i = 0; i < br->n_points; i++) {
        const rotor_branch_point *q = &br->points[i];
        append(b, vals, num(b, q->param, "continuation.values"));
        append(b, pt, num(b, q->value, "continuation.point"));
        append(b, nrm, num(b, q->norm, "continuation.norm"));
        append(b, p2p, num(b, q->p2p, "continuation.p2p"));
        append(b, sec, num_array(b, q->section, q->n_section, 1, "continuation.section"));
        append(b, stb, json_boolean(q->stable));
        append(b, uns, json_integer(q->floquet.n_unstable));
        append(b, l1, num(b, q->lambda1, "continuation.lambda1"));
        append(b, seg, json_integer(q->segment));
        append(b, its, json_integer(q->iterations));
        append(b, res, num(b, q->residual, "continuation.residual"));
        json_t *m = new_array(b);
        append(b, mus, m);
        for (int j = 0; m && j < q->floquet.n && j < CONT_MULTIPLIERS; j++) {
            json_t *mo = new_object(b);
            append(b, m, mo);
            if (!mo)
                break;
            const rotor_multiplier *u = &q->floquet.mu[j];
            set(b, mo, "modulus", num(b, hypot(u->re, u->im), "continuation.multipliers"));
            set(b, mo, "argument", num(b, atan2(u->im, u->re), "continuation.multipliers"));
        }
    }
    for (int k = 0; k < br->n_bif; k++) {
        const rotor_bifurcation *x = &br->bif[k];
        json_t *xo = new_object(b), *between = new_array(b);
        append(b, bif, xo);
        if (!xo || !between) {
            json_decref(between);
            break;
        }
        set(b, xo, "param", num(b, x->param, "continuation.bifurcations"));
        set(b, xo, "type", json_string(rotor_critical_name(x->type)));
        set(b, xo, "multiplier", multiplier(b, &x->mu, 0));
        append(b, between, json_integer(x->after));
        append(b, between, json_integer(x->after + 1));
        set(b, xo, "between", between);
    }
    return o;
}

static void continuation_section(builder *b, json_t *doc, const api_job *job)
{
    const rotor_continuation *c = &job->cont;
    if (c->n_branches < 1) {
        b->bad = 1;
        return;
    }
    /* the primary branch's members at the top, the doubled one inside */
    json_t *o = branch_object(b, job, &c->branch[0]);
    set(b, doc, "continuation", o);
    if (b->bad)
        return;
    set(b, o, "param", json_string(job->req.param_name));
    set(b, o, "dof", json_string(job->req.dof_name));
    set(b, o, "multipliers_per_point", json_integer(CONT_MULTIPLIERS));
    if (c->n_branches > 1) {
        json_t *d = branch_object(b, job, &c->branch[1]);
        set(b, o, "doubled", d);
        if (d)
            set(b, d, "from_bifurcation", json_integer(c->branch[1].parent));
    }
    json_t *st = new_object(b);
    set(b, doc, "stats", st);
    if (!st)
        return;
    set(b, st, "steps", json_integer(c->steps));
    set(b, st, "newton_iterations_mean",
        num(b, c->steps > 0 ? (double)c->newton_iterations / (double)c->steps : 0, "stats"));
}

/* ---- response ---------------------------------------------------------- */

static json_t *channel_stats(builder *b, const double *v, int n)
{
    double sum = 0, lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++) {
        sum += v[i];
        lo = v[i] < lo ? v[i] : lo;
        hi = v[i] > hi ? v[i] : hi;
    }
    if (n == 0)
        lo = hi = 0;
    json_t *o = new_object(b);
    if (o) {
        set(b, o, "mean", num(b, n ? sum / n : 0, "orbit.stats"));
        set(b, o, "min", num(b, lo, "orbit.stats"));
        set(b, o, "max", num(b, hi, "orbit.stats"));
        set(b, o, "p2p", num(b, hi - lo, "orbit.stats"));
    }
    return o;
}

static json_t *orbit_entry(builder *b, const api_job *job, int k)
{
    const rotor_response *r = &job->resp;
    int n = r->n_samples, max = job->req.max_points;
    /* every step-th sample, step = ceil(n / max_points) */
    int step = n > max ? (n + max - 1) / max : 1;
    json_t *o = new_object(b), *t = new_array(b), *st = new_object(b);
    if (!o || !t || !st) {
        json_decref(o);
        json_decref(t);
        json_decref(st);
        return NULL;
    }
    set(b, o, "node", json_string(job->req.out_name[k]));
    put_location(b, o, job, job->req.out_ref[k]);
    for (int i = 0; i < n; i += step)
        append(b, t, num(b, r->t0 + i * r->dt, "orbit.t"));
    set(b, o, "t", t);
    set(b, o, "x", num_array(b, r->x[k], (n + step - 1) / step, step, "orbit.x"));
    set(b, o, "y", num_array(b, r->y[k], (n + step - 1) / step, step, "orbit.y"));
    set(b, st, "x", channel_stats(b, r->x[k], n));
    set(b, st, "y", channel_stats(b, r->y[k], n));
    set(b, o, "stats", st);
    return o;
}

/* Peaks with their forcing label when one matches within a bin
 * (docs/model.md s12). */
static json_t *peaks(builder *b, const rotor_spectrum *s, const api_job *job,
                     const rotor_forcing *fo)
{
    json_t *a = new_array(b);
    double bin = s->f_rot_hz > 0 ? s->df_hz / s->f_rot_hz : 0;
    for (int i = 0; a && i < s->n_peaks; i++) {
        json_t *p = new_object(b);
        if (!p)
            break;
        char label[96];
        set(b, p, "order", num(b, s->peaks[i].order, "spectrum.peaks"));
        set(b, p, "freq_hz", num(b, s->peaks[i].freq_hz, "spectrum.peaks"));
        set(b, p, "amp", num(b, s->peaks[i].amp, "spectrum.peaks"));
        if (rotor_forcing_label(job->sys, fo, s->peaks[i].order, bin * (1 + 1e-9), label,
                                sizeof label))
            set(b, p, "label", json_string(label));
        append(b, a, p);
    }
    return a;
}

static json_t *spectrum_entry(builder *b, const api_job *job, int k, const rotor_forcing *fo)
{
    const rotor_spectrum *sx = &job->spec_x[k], *sy = &job->spec_y[k];
    json_t *o = new_object(b), *f = new_array(b), *ord = new_array(b), *ax = new_array(b),
           *ay = new_array(b);
    if (!o || !f || !ord || !ax || !ay) {
        json_decref(o);
        json_decref(f);
        json_decref(ord);
        json_decref(ax);
        json_decref(ay);
        return NULL;
    }
    set(b, o, "node", json_string(job->req.out_name[k]));
    put_location(b, o, job, job->req.out_ref[k]);
    set(b, o, "f_rot_hz", num(b, sx->f_rot_hz, "spectrum.f_rot_hz"));
    int n = sx->n_bins < sy->n_bins ? sx->n_bins : sy->n_bins;
    for (int i = 0; i < n; i++) {
        double order =
            rotor_spectrum_bin_order(sx->f_rot_hz > 0 ? sx->df_hz / sx->f_rot_hz : 0, i);
        /* 1e-9: an order that is max_order up to rounding is kept */
        if (order > job->req.max_order * (1 + 1e-9))
            break;
        append(b, f, num(b, i * sx->df_hz, "spectrum.freq_hz"));
        append(b, ord, num(b, order, "spectrum.order"));
        append(b, ax, num(b, sx->amp[i], "spectrum.amp_x"));
        append(b, ay, num(b, sy->amp[i], "spectrum.amp_y"));
    }
    set(b, o, "freq_hz", f);
    set(b, o, "order", ord);
    set(b, o, "amp_x", ax);
    set(b, o, "amp_y", ay);
    set(b, o, "peaks_x", peaks(b, sx, job, fo));
    set(b, o, "peaks_y", peaks(b, sy, job, fo));
    return o;
}

/* The squeeze-film dampers over the record (docs/supports.md), only when
 * the model has some: per bearing the eccentricity ratio at the orbit's
 * times (every k-th sample, as the orbit), its peak and mean, and the
 * fraction of the record whose film would cavitate. */
static void sfd_section(builder *b, json_t *doc, const api_job *job)
{
    const rotor_response *r = &job->resp;
    const rotor_model *m = &job->req.base.model;
    int n = r->n_samples, max = job->req.max_points;
    int step = n > max ? (n + max - 1) / max : 1;
    json_t *o = NULL;
    for (int i = 0; i < m->n_bearings && i < ROTOR_MAX_BEARINGS; i++) {
        const rotor_sfd_stats *st = &r->sfd[i];
        if (!st->active || !st->eps)
            continue;
        if (!o) {
            o = new_object(b);
            set(b, doc, "sfd", o);
            if (!o)
                return;
        }
        json_t *d = new_object(b), *t = new_array(b);
        if (!d || !t) {
            json_decref(d);
            json_decref(t);
            return;
        }
        for (int k = 0; k < n; k += step)
            append(b, t, num(b, r->t0 + k * r->dt, "sfd.t"));
        set(b, d, "housing", json_string(m->bearings[i].sfd.housing[0] ? m->bearings[i].sfd.housing
                                                                        : "ground"));
        set(b, d, "t", t);
        set(b, d, "eps", num_array(b, st->eps, (n + step - 1) / step, step, "sfd.eps"));
        set(b, d, "eps_max", num(b, st->eps_max, "sfd.eps_max"));
        set(b, d, "eps_mean", num(b, st->eps_mean, "sfd.eps_mean"));
        set(b, d, "cavitated_fraction", num(b, st->cavitated_fraction, "sfd.cavitated_fraction"));
        set(b, o, m->bearings[i].name, d);
    }
}

static void response_sections(builder *b, json_t *doc, const api_job *job)
{
    const rotor_response *r = &job->resp;
    const rotor_model *m = &job->req.base.model;
    json_t *orbit = new_array(b), *spec = new_array(b), *poinc = new_array(b),
           *rub = new_object(b), *bear = new_object(b), *stats = new_object(b);
    set(b, doc, "orbit", orbit);
    set(b, doc, "spectrum", spec);
    set(b, doc, "poincare", poinc);
    set(b, doc, "rub", rub);
    set(b, doc, "bearings", bear);
    set(b, doc, "stats", stats);
    if (b->bad)
        return;
    rotor_forcing fo;
    rotor_forcing_of(job->sys, &job->req.base.run, &fo);
    set(b, doc, "forcing", forcing_section(b, job->sys, &fo));
    for (int k = 0; k < r->n_out && k < job->n_spec; k++) {
        append(b, orbit, orbit_entry(b, job, k));
        append(b, spec, spectrum_entry(b, job, k, &fo));
        json_t *p = poincare_entry(b, job, k, r->poincare, r->n_poincare, r->dof, "poincare");
        if (!p)
            continue;
        append(b, poinc, p);
    }
    for (int d = 0; d < m->n_disks; d++) {
        if (!m->disks[d].rub_on)
            continue;
        json_t *o = new_object(b);
        if (!o)
            continue;
        set(b, o, "contact_fraction", num(b, r->rub[d].contact_fraction, "rub"));
        set(b, o, "max_normal_force", num(b, r->rub[d].max_normal_force, "rub"));
        set(b, rub, m->disks[d].name, o);
    }
    /* each bearing's load over the record (the force on the shaft) */
    for (int i = 0; i < m->n_bearings; i++) {
        const rotor_bearing_stats *bs = &r->bearing[i];
        json_t *o = bs->active ? new_object(b) : NULL;
        if (!o)
            continue;
        set(b, o, "mean_x", num(b, bs->mean[0], "bearings"));
        set(b, o, "mean_y", num(b, bs->mean[1], "bearings"));
        set(b, o, "max", num(b, bs->max, "bearings"));
        set(b, bear, m->bearings[i].name, o);
    }
    set(b, stats, "steps", json_integer(r->steps));
    set(b, stats, "newton_iterations_mean",
        num(b, r->steps > 0 ? (double)r->newton_iterations / (double)r->steps : 0, "stats"));
    /* where the record began (solver.transient "auto" chooses it) */
    set(b, stats, "transient_revs", json_integer(r->transient_revs_run));
    set(b, stats, "record_revs", json_integer(r->record_revs_run));
    if (job->req.base.run.solver.transient == ROTOR_TRANSIENT_AUTO) {
        set(b, stats, "steady_period", json_integer(r->steady_period));
        set(b, stats, "extrapolations", json_integer(r->steady_jumps));
    }
    sfd_section(b, doc, job);
    if (job->lyap.k > 0)
        set(b, doc, "lyapunov", lyapunov_section(b, &job->lyap));
}

/* ---- sweeps ------------------------------------------------------------------ */

static json_t *failure_entry(builder *b, int i, double v, const rotor_error *err)
{
    json_t *o = new_object(b);
    if (!o)
        return NULL;
    set(b, o, "index", json_integer(i));
    set(b, o, "value", num(b, v, "failures.value"));
    set(b, o, "problem", api_problem_run_failed(err));
    return o;
}

/* Each squeeze-film damper's peak eccentricity ratio per sweep point
 * (docs/supports.md), null at failed points; only when the base model has
 * dampers.  For a regime map, rows of cells like its other grids. */
static void sweep_sfd(builder *b, json_t *o, const api_job *job)
{
    const rotor_sweep *sw = job->sweep;
    const rotor_model *m = rotor_system_model(rotor_sweep_system(sw));
    json_t *all = NULL;
    for (int i = 0; i < m->n_bearings && i < ROTOR_MAX_BEARINGS; i++) {
        if (!m->bearings[i].sfd.on || rotor_dof_ring(rotor_sweep_system(sw), i) < 0)
            continue;
        if (!all) {
            all = new_object(b);
            set(b, o, "sfd_eps_max", all);
            if (!all)
                return;
        }
        json_t *a = new_array(b);
        int nx = rotor_sweep_ny(sw) > 0 ? rotor_sweep_nx(sw) : 0;
        json_t *row = NULL;
        for (int k = 0; a && k < rotor_sweep_count(sw); k++) {
            const rotor_point_result *r = rotor_sweep_result(sw, k);
            if (nx && k % nx == 0) {
                row = new_array(b);
                append(b, a, row);
            }
            append(b, nx ? row : a,
                   r->status == ROTOR_OK ? num(b, r->sfd_eps_max[i], "sfd_eps_max")
                                         : json_null());
        }
        set(b, all, m->bearings[i].name, a);
    }
}

/* Per point: the exponents and their errors, and the heuristic's label
 * that lambda1 replaced (the label-agreement table of docs/stability.md). */
static void bifurcation_lyapunov(builder *b, json_t *o, const api_job *job)
{
    const rotor_sweep *sw = job->sweep;
    json_t *ly = new_object(b), *ex = new_array(b), *er = new_array(b), *hr = new_array(b),
           *hp = new_array(b);
    set(b, o, "lyapunov", ly);
    set(b, o, "regime_heuristic", hr);
    set(b, o, "period_heuristic", hp);
    if (!ly || !ex || !er) {
        json_decref(ex);
        json_decref(er);
        return;
    }
    set(b, ly, "k", json_integer(job->req.lyapunov));
    set(b, ly, "exponents", ex);
    set(b, ly, "errors", er);
    set(b, ly, "unit", json_string("1/s"));
    if (b->bad)
        return;
    for (int i = 0; i < rotor_sweep_task_count(sw); i++) {
        const rotor_point_result *r = rotor_sweep_result(sw, i);
        int ok = r->status == ROTOR_OK && r->lyapunov;
        append(b, ex, num_array(b, r->lyapunov, ok ? r->n_lyapunov : 0, 1, "bifurcation.lyapunov"));
        append(b, er, num_array(b, r->lyapunov_error, ok ? r->n_lyapunov : 0, 1,
                                "bifurcation.lyapunov"));
        append(b, hr, json_string(r->status != ROTOR_OK ? "failed"
                                                        : rotor_regime_name(r->regime_heuristic)));
        append(b, hp, json_integer(r->status != ROTOR_OK ? 0 : r->period_heuristic));
    }
}

static void bifurcation_section(builder *b, json_t *doc, const api_job *job, json_t *failures)
{
    const rotor_sweep *sw = job->sweep;
    int n = rotor_sweep_count(sw);
    json_t *o = new_object(b);
    set(b, doc, "bifurcation", o);
    if (b->bad)
        return;
    set(b, o, "param", json_string(job->req.param_name));
    set(b, o, "dof", json_string(job->req.dof_name));
    json_t *vals = new_array(b), *pts = new_array(b), *reg = new_array(b), *per = new_array(b),
           *p2p = new_array(b), *sec = new_array(b);
    /* o owns them from here on (set marks b bad for a NULL one) */
    set(b, o, "values", vals);
    set(b, o, "points", pts);
    set(b, o, "regime", reg);
    set(b, o, "period", per);
    set(b, o, "p2p", p2p);
    set(b, o, "section_revs", sec);
    if (b->bad)
        return;
    rotor_forcing fo;
    rotor_forcing_of(rotor_sweep_system(sw), &job->req.base.run, &fo);
    set(b, o, "forcing", forcing_section(b, rotor_sweep_system(sw), &fo));
    /* the auto protocol's transient and record of each point [revolutions] */
    json_t *trev = NULL, *rrev = NULL;
    if (job->req.base.run.solver.transient == ROTOR_TRANSIENT_AUTO) {
        trev = new_array(b);
        rrev = new_array(b);
        set(b, o, "transient_revs", trev);
        set(b, o, "record_revs", rrev);
        if (b->bad)
            return;
    }
    for (int i = 0; i < n; i++) {
        const rotor_point_result *r = rotor_sweep_result(sw, i);
        double v = rotor_sweep_value(sw, i);
        append(b, vals, num(b, v, "bifurcation.values"));
        if (r->status != ROTOR_OK) {
            append(b, pts, new_array(b));
            append(b, reg, json_string("failed"));
            append(b, per, json_integer(0));
            append(b, p2p, json_real(0));
            append(b, sec, json_integer(0));
            if (trev) {
                append(b, trev, json_integer(0));
                append(b, rrev, json_integer(0));
            }
            append(b, failures, failure_entry(b, i, v, &r->error));
            continue;
        }
        append(b, sec, json_integer(r->section_revs));
        append(b, pts, num_array(b, r->poincare, r->poincare ? r->n_poincare : 0, 1,
                                 "bifurcation.points"));
        append(b, reg, json_string(rotor_regime_name(r->regime)));
        append(b, per, json_integer(r->period));
        append(b, p2p, num(b, r->p2p, "bifurcation.p2p"));
        if (trev) {
            append(b, trev, json_integer(r->transient_revs));
            append(b, rrev, json_integer(r->record_revs));
        }
    }
    sweep_sfd(b, o, job);
    set(b, o, "failures", json_incref(failures));
    /* the rule behind "regime": lambda1 (docs/model.md s13) when the
     * exponents were asked for, the heuristic of s10 otherwise */
    set(b, o, "regime_rule", json_string(job->req.lyapunov > 0 ? "lyapunov" : "heuristic"));
    if (job->req.lyapunov > 0)
        bifurcation_lyapunov(b, o, job);
}

static void waterfall_section(builder *b, json_t *doc, const api_job *job, json_t *failures)
{
    const rotor_sweep *sw = job->sweep;
    int n = rotor_sweep_count(sw), n_order = -1;
    json_t *o = new_object(b);
    set(b, doc, "waterfall", o);
    if (b->bad)
        return;
    set(b, o, "param", json_string(job->req.param_name));
    set(b, o, "dof", json_string(job->req.dof_name));
    json_t *vals = new_array(b), *ord = new_array(b), *amp = new_array(b);
    set(b, o, "values", vals);   /* o owns them from here on */
    set(b, o, "order", ord);
    set(b, o, job->req.dof_comp ? "amp_y" : "amp_x", amp);
    if (b->bad)
        return;
    for (int i = 0; i < n; i++) {
        const rotor_point_result *r = rotor_sweep_result(sw, i);
        double v = rotor_sweep_value(sw, i);
        append(b, vals, num(b, v, "waterfall.values"));
        if (r->status != ROTOR_OK) {
            append(b, amp, new_array(b));
            append(b, failures, failure_entry(b, i, v, &r->error));
            continue;
        }
        /* the order axis of the first good point; orders per bin do not
         * depend on speed (bin spacing = 1 / record_revs orders) */
        if (n_order < 0) {
            n_order = r->n_bins;
            for (int k = 0; k < r->n_bins; k++)
                append(b, ord, num(b, rotor_spectrum_bin_order(r->bin_order, k), "waterfall.order"));
        }
        append(b, amp, num_array(b, r->amp, r->amp ? r->n_bins : 0, 1, "waterfall.amp"));
    }
    sweep_sfd(b, o, job);
    set(b, o, "failures", json_incref(failures));
}

/* NaN marks "no value here" (a branch without a mode at that speed): null,
 * never a number. */
static json_t *num_or_null(builder *b, double v, const char *where)
{
    return isnan(v) ? json_null() : num(b, v, where);
}

/* An entry in failures for every failed point of the sweep. */
static void append_failures(builder *b, json_t *failures, const rotor_sweep *sw)
{
    for (int i = 0; i < rotor_sweep_count(sw); i++) {
        const rotor_point_result *r = rotor_sweep_result(sw, i);
        if (r->status != ROTOR_OK)
            append(b, failures, failure_entry(b, i, rotor_sweep_value(sw, i), &r->error));
    }
}

/* The x and y phasors {x re, x im, y re, y im} of eigenvector v (interleaved
 * re, im per DOF) at DOF pair d, times scale. */
static void dof_phasors(const double *v, int d, double complex scale, double ph[4])
{
    double complex X = (v[2 * d] + I * v[2 * d + 1]) * scale,
                   Y = (v[2 * d + 2] + I * v[2 * d + 3]) * scale;
    ph[0] = creal(X);
    ph[1] = cimag(X);
    ph[2] = creal(Y);
    ph[3] = cimag(Y);
}

/* ... at node k of shaft s. */
static void node_phasors(const rotor_system *sys, const double *v, int s, int k,
                         double complex scale, double ph[4])
{
    dof_phasors(v, rotor_dof_node(sys, s, k), scale, ph);
}

/* The support bodies a mode shape lists after the shaft nodes, in the
 * order of campbell.support_nodes: each ball bearing's outer ring, then
 * each casing; their x DOF into dof (at most ROTOR_MAX_BEARINGS +
 * ROTOR_MAX_CASINGS), their count returned. */
static int support_dofs(const rotor_system *sys, int *dof)
{
    const rotor_model *md = rotor_system_model(sys);
    int n = 0;
    for (int k = 0; k < md->n_bearings; k++)
        if (rotor_dof_ring(sys, k) >= 0)
            dof[n++] = rotor_dof_ring(sys, k);
    for (int c = 0; c < md->n_casings; c++)
        dof[n++] = rotor_dof_casing(sys, c);
    return n;
}

/* A crossing's mode shape (docs/api.md): at every shaft node (the order of
 * campbell.shape_nodes) the x and y phasors of the eigenvector, scaled so
 * that the largest orbit semi-major axis is 1 and x at the first node of
 * that size (to 1e-6) is real and positive (y, where y is more than twice
 * x there); each node's semi-major axis and whirl index as in the
 * unbalance response; then, in member `supports`, the same at each ring
 * and casing (campbell.support_nodes) in that scale. */
/* An object of a mode shape's six arrays, x_re, x_im, y_re, y_im, major,
 * whirl_index, each also into col (NULL on OOM). */
static json_t *shape_columns(builder *b, json_t *col[6])
{
    static const char *const keys[6] = {"x_re", "x_im", "y_re", "y_im", "major", "whirl_index"};
    json_t *o = new_object(b);
    for (int c = 0; c < 6; c++) {
        col[c] = new_array(b);
        if (o)
            set(b, o, keys[c], col[c]);
        else
            json_decref(col[c]);
    }
    return o;
}

/* The phasors ph (times scale) at DOF pair d as one more entry of each of
 * a shape's six arrays, its semi-major axis and whirl index computed. */
static void shape_append(builder *b, json_t *col[6], const double *v, int d,
                         double complex scale, const char *where)
{
    double val[6];
    dof_phasors(v, d, scale, val);
    val[4] = rotor_orbit_ellipse(val, NULL, &val[5]);
    for (int c = 0; c < 6; c++)
        append(b, col[c], num(b, val[c], where));
}

static json_t *mode_shape(builder *b, const rotor_system *sys, const double *v)
{
    const rotor_model *md = rotor_system_model(sys);
    json_t *col[6], *o = shape_columns(b, col);
    if (!o || b->bad)
        return o;
    /* the reference: the first node (shafts in order, then nodes) whose
     * semi-major axis is the largest to 1e-6, so that a symmetric mode
     * (its ends alike) is not referred to one end or the other by rounding */
    double top = 0, ph[4];
    for (int s = 0; s < md->n_shafts; s++)
        for (int k = 1; k <= md->shafts[s].n_elements + 1; k++) {
            node_phasors(sys, v, s, k, 1, ph);
            top = fmax(top, rotor_orbit_ellipse(ph, NULL, NULL));
        }
    double complex ref = 1;
    int found = 0;
    for (int s = 0; s < md->n_shafts && !found; s++)
        for (int k = 1; k <= md->shafts[s].n_elements + 1 && !found; k++) {
            node_phasors(sys, v, s, k, 1, ph);
            double complex X = ph[0] + I * ph[1], Y = ph[2] + I * ph[3];
            if ((found = rotor_orbit_ellipse(ph, NULL, NULL) >= (1 - 1e-6) * top))
                ref = cabs(X) >= 0.5 * cabs(Y) ? X : Y;
        }
    double complex scale = top > 0 && cabs(ref) > 0 ? conj(ref) / cabs(ref) / top : 1;
    for (int s = 0; s < md->n_shafts; s++)
        for (int k = 1; k <= md->shafts[s].n_elements + 1; k++)
            shape_append(b, col, v, rotor_dof_node(sys, s, k), scale, "campbell.crossings.shape");
    /* the rings and casings, in the shaft nodes' scale (what the
     * supports move in the mode; they do not set the scale) */
    int sd[ROTOR_MAX_BEARINGS + ROTOR_MAX_CASINGS], ns = support_dofs(sys, sd);
    if (ns == 0)
        return o;
    json_t *sc[6], *sup = shape_columns(b, sc);
    set(b, o, "supports", sup);
    for (int i = 0; sup && i < ns; i++)
        shape_append(b, sc, v, sd[i], scale, "campbell.crossings.shape.supports");
    return o;
}

/* The shaft nodes a mode shape lists: shaft, node (1-based), z [m]. */
static json_t *shape_nodes(builder *b, const rotor_model *md)
{
    json_t *arr = new_array(b);
    for (int s = 0; arr && s < md->n_shafts; s++)
        for (int k = 1; k <= md->shafts[s].n_elements + 1; k++) {
            json_t *o = new_object(b);
            append(b, arr, o);
            if (!o)
                return arr;
            set(b, o, "shaft", json_string(md->shafts[s].name));
            set(b, o, "shaft_node", json_integer(k));
            set(b, o, "z", num(b, rotor_model_node_z(md, s, k), "campbell.shape_nodes"));
        }
    return arr;
}

/* The support bodies a mode shape lists (support_dofs' order): node (the
 * output node name: "<bearing>.ring", or the casing's), ring (its bearing)
 * or casing, z [m]; NULL when the model has none. */
static json_t *support_nodes(builder *b, const rotor_system *sys)
{
    const rotor_model *md = rotor_system_model(sys);
    int sd[ROTOR_MAX_BEARINGS + ROTOR_MAX_CASINGS];
    if (support_dofs(sys, sd) == 0)
        return NULL;
    json_t *arr = new_array(b);
    char name[ROTOR_NAME_LEN + 8];
    for (int k = 0; arr && k < md->n_bearings; k++) {
        if (rotor_dof_ring(sys, k) < 0)
            continue;
        const rotor_bearing *br = &md->bearings[k];
        json_t *o = new_object(b);
        append(b, arr, o);
        if (!o)
            return arr;
        snprintf(name, sizeof name, "%s.ring", br->name);
        set(b, o, "node", json_string(name));
        set(b, o, "ring", json_string(br->name));
        set(b, o, "z", num(b, rotor_model_node_z(md, br->shaft, br->node), "campbell.support_nodes"));
    }
    for (int c = 0; arr && c < md->n_casings; c++) {
        json_t *o = new_object(b);
        append(b, arr, o);
        if (!o)
            return arr;
        set(b, o, "node", json_string(md->casings[c].name));
        set(b, o, "casing", json_string(md->casings[c].name));
        set(b, o, "z", num(b, md->casings[c].z, "campbell.support_nodes"));
    }
    return arr;
}

/* The logarithmic decrement of a mode of damping ratio z: the log of the
 * ratio of successive peaks of its free decay, 2 pi z / sqrt(1 - z^2)
 * (negative for a growing mode); NAN (null) for |z| >= 1, no oscillation. */
static double log_dec(double z)
{
    return fabs(z) < 1 ? 2 * M_PI * z / sqrt(1 - z * z) : NAN;
}

/* A resonance's separation margin from the operating range, the margin
 * API 617 requires for its amplification factor af and whether it meets
 * it (rotor_separation_margin; null without af). */
static void put_margin(builder *b, json_t *x, double speed, double af, const double *operating,
                       const char *where)
{
    double sm, need;
    int meets = rotor_separation_margin(speed, af, operating, &sm, &need);
    set(b, x, "separation_margin", num(b, sm, where));
    set(b, x, "required_separation_margin", num_or_null(b, need, where));
    set(b, x, "meets_separation_margin", meets < 0 ? json_null() : json_boolean(meets));
}

static void crossing_list(builder *b, json_t *arr, const rotor_crossing *cr, int n,
                          const rotor_campbell *c, const rotor_system *sys,
                          const double *operating)
{
    int dof = rotor_system_dof(sys);
    for (int i = 0; arr && i < n; i++) {
        json_t *x = new_object(b);
        append(b, arr, x);
        if (!x)
            break;
        set(b, x, "speed", num(b, cr[i].speed, "campbell.crossings"));
        set(b, x, "mode", json_integer(cr[i].branch));
        set(b, x, "whirl_index", num(b, cr[i].whirl, "campbell.crossings"));
        set(b, x, "whirl", json_string(cr[i].forward ? "forward" : "backward"));
        set(b, x, "zeta", num_or_null(b, cr[i].zeta, "campbell.crossings"));
        set(b, x, "log_dec", num_or_null(b, log_dec(cr[i].zeta), "campbell.crossings"));
        set(b, x, "refined", json_boolean(cr[i].refined));
        if (operating) {
            /* the amplification factor its damping implies, 1 / (2 zeta)
             * (pi / log_dec for light damping: API 684's reading of a
             * damped eigenvalue; null for zeta <= 0) */
            double af = cr[i].zeta > 0 ? 1 / (2 * cr[i].zeta) : NAN;
            set(b, x, "amplification_factor", num_or_null(b, af, "campbell.crossings"));
            put_margin(b, x, cr[i].speed, af, operating, "campbell.crossings");
        }
        if (cr[i].shape >= 0 && cr[i].shape < c->n_shapes)
            set(b, x, "shape", mode_shape(b, sys, c->shapes + (size_t)cr[i].shape * 2 * dof));
    }
}

/* The branches' stability thresholds: where a mode's damping ratio
 * changes sign (rotor_campbell_track). */
static json_t *threshold_list(builder *b, const rotor_campbell *c)
{
    json_t *arr = new_array(b);
    for (int i = 0; arr && i < c->n_thresholds; i++) {
        const rotor_threshold *t = &c->thresholds[i];
        json_t *x = new_object(b);
        append(b, arr, x);
        if (!x)
            break;
        set(b, x, "speed", num(b, t->speed, "campbell.stability_thresholds"));
        set(b, x, "mode", json_integer(t->branch));
        set(b, x, "freq", num(b, t->freq, "campbell.stability_thresholds"));
        set(b, x, "whirl_index", num(b, t->whirl, "campbell.stability_thresholds"));
        set(b, x, "whirl", json_string(t->forward ? "forward" : "backward"));
        set(b, x, "onset", json_boolean(t->unstable_above));
        set(b, x, "refined", json_boolean(t->refined));
    }
    return arr;
}

/* With linearisation "loaded" (docs/model.md s6): the state each sweep
 * point linearised about, into o: "operating_points", one entry per speed
 * of the sweep ({speed, static, bearing_loads, sfd}, null where the point
 * failed), or a frequency response's one "operating_point" at its speed. */
static void operating_points(builder *b, json_t *o, const api_job *job, const char *where)
{
    if (job->req.base.run.linearise != ROTOR_LINEARISE_LOADED)
        return;
    const rotor_sweep *sw = job->sweep;
    const rotor_system *sys = rotor_sweep_system(sw);
    int one = job->req.analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE;
    int n = one ? 1 : rotor_sweep_count(sw);
    json_t *a = one ? NULL : new_array(b);
    if (!one)
        set(b, o, "operating_points", a);
    rotor_operating_point op;
    if (!(op.x = malloc(sizeof(double) * (size_t)rotor_system_dof(sys))))
        b->bad = 1;
    for (int i = 0; i < n && !b->bad; i++) {
        rotor_error err;
        memset(&err, 0, sizeof err);
        json_t *e = NULL;
        if (rotor_sweep_operating_point(sw, i, &op, &err) == ROTOR_OK &&
            (e = new_object(b)) != NULL) {
            double speed = one ? job->req.base.run.speed : rotor_sweep_value(sw, i);
            set(b, e, "speed", num(b, speed, where));
            state_members(b, e, sys, &op, where);
        }
        if (one)
            set(b, o, "operating_point", e ? e : json_null());
        else
            append(b, a, e ? e : json_null());
    }
    free(op.x);
}

/* Campbell: core tracks the branches across speeds (rotor_campbell_track:
 * eigenvector MAC), labels them and finds the 1x crossings and the
 * stability thresholds. */
static void campbell_section(builder *b, json_t *doc, const api_job *job, json_t *failures)
{
    const rotor_sweep *sw = job->sweep;
    rotor_campbell c;
    rotor_error err;
    memset(&err, 0, sizeof err);
    if (rotor_campbell_track(sw, &c, &err) != ROTOR_OK) {
        b->bad = 1;
        return;
    }
    int n = c.n_speeds;
    json_t *o = new_object(b);
    set(b, doc, "campbell", o);
    if (b->bad)
        goto done;
    set(b, o, "speeds", num_array(b, c.speeds, n, 1, "campbell.speeds"));
    json_t *modes = new_array(b), *crit = new_array(b), *cross = new_array(b);
    set(b, o, "modes", modes);   /* o owns them from here on */
    set(b, o, "critical_speeds", crit);
    set(b, o, "crossings", cross);
    set(b, o, "failures", json_incref(failures));
    if (b->bad)
        goto done;
    for (int k = 0; k < c.n_branches; k++) {
        json_t *md = new_object(b);
        append(b, modes, md);
        if (!md)
            break;
        json_t *f = new_array(b), *z = new_array(b), *ld = new_array(b), *w = new_array(b);
        set(b, md, "freq", f);
        set(b, md, "zeta", z);
        set(b, md, "log_dec", ld);
        set(b, md, "whirl_index", w);
        set(b, md, "whirl", json_string(c.forward[k] ? "forward" : "backward"));
        for (int i = 0; f && z && ld && w && i < n; i++) {
            size_t cell = (size_t)k * (size_t)n + (size_t)i;
            append(b, f, num_or_null(b, c.freq[cell], "campbell.modes"));
            append(b, z, num_or_null(b, c.zeta[cell], "campbell.modes"));
            append(b, ld, num_or_null(b, log_dec(c.zeta[cell]), "campbell.modes"));
            append(b, w, num_or_null(b, c.whirl[cell], "campbell.modes"));
        }
    }
    const rotor_system *sys = rotor_sweep_system(sw);
    set(b, o, "shape_nodes", shape_nodes(b, rotor_system_model(sys)));
    json_t *sn = support_nodes(b, sys);
    if (sn)
        set(b, o, "support_nodes", sn);
    const double *operating = job->req.has_operating ? job->req.operating : NULL;
    crossing_list(b, cross, c.crossings, c.n_crossings, &c, sys, operating);
    for (int i = 0; i < c.n_critical; i++)
        append(b, crit, num(b, c.critical[i], "campbell.critical_speeds"));
    set(b, o, "stability_thresholds", threshold_list(b, &c));
    operating_points(b, o, job, "campbell.operating_points");
    /* one excitation line per spool (docs/model.md s12) */
    const rotor_model *md = rotor_system_model(rotor_sweep_system(sw));
    json_t *lines = new_array(b);
    set(b, o, "lines", lines);
    for (int l = 0; lines && l < c.n_lines; l++) {
        const struct rotor_campbell_line *ln = &c.lines[l];
        json_t *lo = new_object(b), *sh = new_array(b), *lx = new_array(b), *lc = new_array(b);
        append(b, lines, lo);
        if (!lo || !sh || !lx || !lc) {
            json_decref(sh);
            json_decref(lx);
            json_decref(lc);
            break;
        }
        char label[32];
        snprintf(label, sizeof label, "%gx", fabs(ln->ratio));
        set(b, lo, "ratio", num(b, ln->ratio, "campbell.lines"));
        set(b, lo, "label", json_string(label));
        set(b, lo, "sense", json_string(ln->ratio > 0 ? "forward" : "backward"));
        set(b, lo, "unbalanced", json_boolean(ln->unbalanced));
        for (int k = 0; k < ln->n_shafts; k++)
            append(b, sh, json_string(md->shafts[ln->shafts[k]].name));
        set(b, lo, "shafts", sh);
        crossing_list(b, lx, ln->crossings, ln->n_crossings, &c, sys, operating);
        set(b, lo, "crossings", lx);
        for (int i = 0; i < ln->n_critical; i++)
            append(b, lc, num(b, ln->critical[i], "campbell.lines"));
        set(b, lo, "critical_speeds", lc);
    }
    append_failures(b, failures, sw);
done:
    rotor_campbell_free(&c);
}

/* ---- critical speed map (docs/api.md, docs/model.md s10) ---------------- */

/* Swept bearing b's own stiffness in direction dir (0 x, 1 y) at speed
 * [N/m], what the map's curves are read against: a linear bearing's (its
 * table at that speed), a ball bearing's static tangent, to ground in
 * series with its ring's spring (or its damper's centring spring; the
 * ring's mass left out); NAN where it has none (a ring held by a film
 * only). */
static double support_stiffness(const rotor_system *sys, rotor_model *at, int b, int dir,
                                double speed)
{
    const rotor_bearing *g = &rotor_system_model(sys)->bearings[b];
    if (g->type == ROTOR_BEARING_LINEAR) {
        rotor_model_at_speed(at, speed);
        return dir ? at->bearings[b].kyy : at->bearings[b].kxx;
    }
    double k[4];
    rotor_system_bearing_tangent(sys, b, k);
    double kh = k[dir ? 3 : 0];
    if (g->outer_shaft >= 0)
        return kh;
    double kr = g->ring_k + (g->sfd.on ? g->sfd.k : 0);
    return kr > 0 && kh > 0 ? kh * kr / (kh + kr) : NAN;
}

/* Output node k's entry of a per-node section, appended to nodes: its
 * name and location, and an empty array under each of the n keys (col[c]
 * is keys[c]'s, owned by the entry).  NULL on OOM. */
static json_t *node_entry(builder *b, json_t *nodes, const api_job *job, int k,
                          const char *const *keys, int n, json_t **col)
{
    json_t *no = new_object(b);
    append(b, nodes, no);
    if (!no)
        return NULL;
    set(b, no, "node", json_string(job->req.out_name[k]));
    put_location(b, no, job, job->req.out_ref[k]);
    for (int c = 0; c < n; c++) {
        col[c] = new_array(b);
        set(b, no, keys[c], col[c]);
    }
    return no;
}

/* A node's resonance peaks on line l (rotor_sweep_peaks) of curve `of`,
 * as member `key`: the value (member `at`: speed or frequency), amplitude,
 * the half-power values and the amplification factor, null where the sweep
 * does not reach them; with an operating range (NULL: none) each peak's
 * separation margin from it, the one API 617 requires and whether it
 * meets it (rotor_separation_margin). */
static void put_peaks(builder *b, json_t *node, const char *key, const char *at,
                      const rotor_sweep *sw, int l, int k, rotor_peak_of of, int *solves,
                      const double *operating)
{
    rotor_resonance_peak *pk = NULL;
    int np = 0;
    rotor_error err;
    if (rotor_sweep_peaks(sw, l, k, of, solves, &pk, &np, &err) != ROTOR_OK) {
        b->bad = 1;
        return;
    }
    json_t *arr = new_array(b);
    set(b, node, key, arr);
    for (int i = 0; i < np && !b->bad; i++) {
        json_t *p = new_object(b), *hp = new_array(b);
        append(b, arr, p);
        if (!p || !hp) {
            json_decref(hp);
            break;
        }
        set(b, p, at, num(b, pk[i].value, key));
        set(b, p, "amplitude", num(b, pk[i].amplitude, key));
        append(b, hp, num_or_null(b, pk[i].half_power[0], key));
        append(b, hp, num_or_null(b, pk[i].half_power[1], key));
        set(b, p, "half_power", hp);
        set(b, p, "amplification_factor", num_or_null(b, pk[i].af, key));
        set(b, p, "refined", json_boolean(pk[i].refined));
        if (operating)
            put_margin(b, p, pk[i].value, pk[i].af, operating, key);
    }
    free(pk);
}

/* Frequency response (docs/api.md): per output node the receptances of x
 * and y to the unit force at sweep.input, amplitude [m/N] and phase, and
 * the resonance peaks of each amplitude. */
static void frequency_section(builder *b, json_t *doc, const api_job *job, json_t *failures)
{
    const rotor_sweep *sw = job->sweep;
    int n = rotor_sweep_count(sw), nn = job->req.n_out;
    json_t *o = new_object(b);
    set(b, doc, "frequency_response", o);
    if (b->bad)
        return;
    json_t *fr = new_array(b), *nodes = new_array(b);
    set(b, o, "param", json_string("frequency"));
    set(b, o, "frequencies", fr);
    set(b, o, "speed", num(b, job->req.base.run.speed, "frequency_response.speed"));
    set(b, o, "input", json_string(job->req.input_name));
    set(b, o, "nodes", nodes);
    set(b, o, "failures", json_incref(failures));
    if (b->bad)
        return;
    for (int i = 0; i < n; i++) {
        append(b, fr, num(b, rotor_sweep_value(sw, i), "frequency_response.frequencies"));
        const rotor_point_result *r = rotor_sweep_result(sw, i);
        if (r->status != ROTOR_OK)
            append(b, failures, failure_entry(b, i, rotor_sweep_value(sw, i), &r->error));
    }
    static const char *const keys[4] = {"x_amp", "x_phase", "y_amp", "y_phase"};
    /* the peaks' solves, shared by every node and direction */
    int solves = api_peak_solves(&job->req);
    for (int k = 0; k < nn && !b->bad; k++) {
        json_t *col[4], *no = node_entry(b, nodes, job, k, keys, 4, col);
        if (!no)
            break;
        for (int i = 0; i < n && !b->bad; i++) {
            const rotor_point_result *r = rotor_sweep_result(sw, i);
            double v[4] = {NAN, NAN, NAN, NAN};
            if (r->status == ROTOR_OK && k < r->n_nodes) {
                const double *ph = r->phasors + 4 * (size_t)k;
                double complex X = ph[0] + I * ph[1], Y = ph[2] + I * ph[3];
                v[0] = cabs(X);
                v[1] = v[0] > 0 ? carg(X) + 0.0 : 0;   /* + 0.0: never -0 */
                v[2] = cabs(Y);
                v[3] = v[2] > 0 ? carg(Y) + 0.0 : 0;
            }
            for (int c = 0; c < 4; c++)
                append(b, col[c], num_or_null(b, v[c], "frequency_response.nodes"));
        }
        put_peaks(b, no, "x_peaks", "frequency", sw, 0, k, ROTOR_PEAK_X, &solves, NULL);
        put_peaks(b, no, "y_peaks", "frequency", sw, 0, k, ROTOR_PEAK_Y, &solves, NULL);
    }
    operating_points(b, o, job, "frequency_response.operating_point");
}

/* Mode j's critical speed at point i (NAN: none, or the point failed). */
static double cs_speed(const rotor_sweep *sw, int i, int j)
{
    const rotor_point_result *r = rotor_sweep_result(sw, i);
    return r->status == ROTOR_OK && j < r->n_critical ? r->critical[j].speed : NAN;
}

/* Where each mode's curve meets the support curve K
 * (rotor_critical_intersections, refined while *trials last): at most
 * n_modes x (points - 1) of them, into xs (with their mode); their count,
 * -1 on failure. */
static int curve_intersections(const rotor_sweep *sw, int n_modes, const double *K, int *trials,
                               rotor_support_crossing *xs, int *mode)
{
    int n = 0;
    for (int j = 0; j < n_modes; j++) {
        rotor_support_crossing *one = NULL;
        int m = 0;
        rotor_error err;
        memset(&err, 0, sizeof err);
        if (rotor_critical_intersections(sw, j, K, trials, &one, &m, &err) != ROTOR_OK) {
            free(one);
            return -1;
        }
        for (int i = 0; i < m; i++) {
            mode[n] = j;
            xs[n++] = one[i];
        }
        free(one);
    }
    return n;
}

static void put_intersections(builder *b, json_t *arr, const rotor_support_crossing *xs,
                              const int *mode, int n, const char *bearing, const char *dir)
{
    for (int i = 0; i < n; i++) {
        json_t *x = new_object(b);
        append(b, arr, x);
        if (!x)
            break;
        set(b, x, "bearing", json_string(bearing));
        set(b, x, "direction", json_string(dir));
        set(b, x, "mode", json_integer(mode[i]));
        set(b, x, "stiffness", num(b, xs[i].stiffness, "critical_speed_map.intersections"));
        set(b, x, "speed", num(b, xs[i].speed, "critical_speed_map.intersections"));
        set(b, x, "refined", json_boolean(xs[i].refined));
    }
}

/* An excitation line's ratio and label ("1.3x") into lo, and the names of
 * the shafts turning at that ratio into sh. */
static void line_head(builder *b, json_t *lo, json_t *sh, const rotor_model *md, double ratio,
                      const char *where)
{
    char label[32];
    snprintf(label, sizeof label, "%gx", fabs(ratio));
    set(b, lo, "ratio", num(b, ratio, where));
    set(b, lo, "label", json_string(label));
    for (int s = 0; s < md->n_shafts; s++)
        if (md->shafts[s].speed_ratio == ratio)
            append(b, sh, json_string(md->shafts[s].name));
}

/* A two-spool map's other excitation lines (docs/api.md): per line its
 * ratio, label, sense and, per stiffness, its critical speeds (crossings
 * whirling in the line's sense); left out for one shaft. */
static void critical_lines(builder *b, json_t *o, const rotor_sweep *sw, const rotor_model *md)
{
    int n = rotor_sweep_count(sw), first = -1;
    for (int i = 0; i < n && first < 0; i++)
        if (rotor_sweep_result(sw, i)->status == ROTOR_OK)
            first = i;
    const rotor_point_result *f = first >= 0 ? rotor_sweep_result(sw, first) : NULL;
    if (!f || f->n_lines == 0)
        return;
    json_t *lines = new_array(b);
    set(b, o, "lines", lines);
    for (int l = 0; lines && l < f->n_lines && !b->bad; l++) {
        json_t *lo = new_object(b), *sh = new_array(b), *crit = new_array(b);
        append(b, lines, lo);
        if (!lo || !sh || !crit) {
            json_decref(sh);
            json_decref(crit);
            break;
        }
        double ratio = f->line_ratio[l];
        line_head(b, lo, sh, md, ratio, "critical_speed_map.lines");
        set(b, lo, "sense", json_string(ratio > 0 ? "forward" : "backward"));
        set(b, lo, "shafts", sh);
        set(b, lo, "critical", crit);
        for (int i = 0; i < n; i++) {
            const rotor_point_result *r = rotor_sweep_result(sw, i);
            json_t *row = new_array(b);
            append(b, crit, row);
            for (int k = 0; row && r->status == ROTOR_OK && k < r->n_other; k++) {
                const rotor_crossing *x = &r->other[k];
                if (x->line != l)
                    continue;
                json_t *xo = new_object(b);
                append(b, row, xo);
                if (!xo)
                    break;
                set(b, xo, "speed", num(b, x->speed, "critical_speed_map.lines"));
                set(b, xo, "whirl_index", num(b, x->whirl, "critical_speed_map.lines"));
                set(b, xo, "refined", json_boolean(x->refined));
            }
        }
    }
}

static void critical_map_section(builder *b, json_t *doc, const api_job *job, json_t *failures)
{
    const rotor_sweep *sw = job->sweep;
    const rotor_system *sys = rotor_sweep_system(sw);
    const rotor_model *md = rotor_system_model(sys);
    unsigned mask = (unsigned)job->req.param.index;
    const double *sp = job->req.cs_speeds;
    int n = rotor_sweep_count(sw), n_sp = job->req.n_cs_speeds, n_modes = 0;
    json_t *o = new_object(b);
    set(b, doc, "critical_speed_map", o);
    if (b->bad)
        return;
    json_t *ks = new_array(b), *bs = new_array(b), *crit = new_array(b), *modes = new_array(b),
           *sup = new_array(b), *isx = new_array(b);
    set(b, o, "stiffness", ks);   /* o owns them from here on */
    set(b, o, "synchronous", json_boolean(job->req.cs_synchronous));
    set(b, o, "bearings", bs);
    set(b, o, "speeds", num_array(b, sp, n_sp, 1, "critical_speed_map.speeds"));
    set(b, o, "critical", crit);
    set(b, o, "modes", modes);
    set(b, o, "support", sup);
    set(b, o, "intersections", isx);
    if (b->bad)
        return;
    critical_lines(b, o, sw, md);
    for (int g = 0; g < md->n_bearings; g++)
        if (mask & (1u << g))
            append(b, bs, json_string(md->bearings[g].name));
    for (int i = 0; i < n; i++) {
        const rotor_point_result *r = rotor_sweep_result(sw, i);
        append(b, ks, num(b, rotor_sweep_value(sw, i), "critical_speed_map.stiffness"));
        json_t *row = new_array(b);
        append(b, crit, row);
        if (r->status != ROTOR_OK) {
            append(b, failures, failure_entry(b, i, rotor_sweep_value(sw, i), &r->error));
            continue;
        }
        if (r->n_critical > n_modes)
            n_modes = r->n_critical;
        for (int k = 0; row && k < r->n_critical; k++) {
            json_t *x = new_object(b);
            append(b, row, x);
            if (!x)
                break;
            set(b, x, "speed", num(b, r->critical[k].speed, "critical_speed_map.critical"));
            set(b, x, "whirl_index", num(b, r->critical[k].whirl, "critical_speed_map.critical"));
            set(b, x, "refined", json_boolean(r->critical[k].refined));
        }
    }
    for (int j = 0; j < n_modes; j++) {
        json_t *m = new_object(b), *v = new_array(b);
        append(b, modes, m);
        set(b, m, "speed", v);
        for (int i = 0; v && i < n; i++)
            append(b, v, num_or_null(b, cs_speed(sw, i, j), "critical_speed_map.modes"));
    }
    /* the swept bearings' own stiffness over the speeds, and where the
     * modes' curves meet it: root finds at trial stiffnesses from a budget
     * that fits the uncancellable cap */
    int trials = api_critical_intersection_trials(&job->req);
    /* a curve met before (another bearing alike) is not searched again */
    int max_x = n_modes * (n > 1 ? n - 1 : 1) + 1, n_curves = 0;
    rotor_model *at = malloc(sizeof *at);
    double *K = malloc(sizeof(double) * (size_t)(n_sp > 0 ? n_sp : 1) * 2 * ROTOR_MAX_BEARINGS);
    rotor_support_crossing *xs = malloc(sizeof *xs * (size_t)max_x * 2 * ROTOR_MAX_BEARINGS);
    int *mode = malloc(sizeof *mode * (size_t)max_x * 2 * ROTOR_MAX_BEARINGS);
    int cnt[2 * ROTOR_MAX_BEARINGS];
    if (!at || !K || !xs || !mode) {
        b->bad = 1;
        goto out;
    }
    /* the tables are read at each speed into this copy (rotor_model_at_speed
     * sets every tabulated coefficient afresh: one copy serves them all) */
    *at = job->req.base.model;
    for (int g = 0; g < md->n_bearings; g++) {
        if (!(mask & (1u << g)))
            continue;
        json_t *so = new_object(b);
        append(b, sup, so);
        if (!so)
            break;
        set(b, so, "bearing", json_string(md->bearings[g].name));
        for (int dir = 0; dir < 2; dir++) {
            double *k = K + (size_t)n_curves * n_sp;
            int ok = 1;
            for (int s = 0; s < n_sp; s++) {
                k[s] = support_stiffness(sys, at, g, dir, sp[s]);
                ok &= k[s] > 0;
            }
            set(b, so, dir ? "kyy" : "kxx",
                ok ? num_array(b, k, n_sp, 1, "critical_speed_map.support") : json_null());
            if (!ok)
                continue;
            int c = 0;
            while (c < n_curves && memcmp(K + (size_t)c * n_sp, k, sizeof(double) * n_sp) != 0)
                c++;
            if (c == n_curves) {
                cnt[c] = curve_intersections(sw, n_modes, k, &trials, xs + (size_t)c * max_x,
                                             mode + (size_t)c * max_x);
                if (cnt[c] < 0) {
                    b->bad = 1;
                    goto out;
                }
                n_curves++;
            }
            put_intersections(b, isx, xs + (size_t)c * max_x, mode + (size_t)c * max_x, cnt[c],
                              md->bearings[g].name, dir ? "y" : "x");
        }
    }
out:
    free(at);
    free(K);
    free(xs);
    free(mode);
    set(b, o, "failures", json_incref(failures));
}

/* The linear unbalance response: per excitation line (a spin ratio of the
 * unbalanced shafts) and output node, the amplitude and phase of x and y
 * (x(t) = amp cos(w t + phase), w = ratio x speed), the orbit ellipse's
 * semi-axes and its whirl index (+1 a circle turning as the reference
 * spin, -1 against it; docs/model.md s10).  A failed speed is null. */
static void unbalance_section(builder *b, json_t *doc, const api_job *job, json_t *failures)
{
    const rotor_sweep *sw = job->sweep;
    const rotor_system *sys = rotor_sweep_system(sw);
    const rotor_model *md = rotor_system_model(sys);
    int n = rotor_sweep_count(sw), nn = job->req.n_out;
    double ratios[ROTOR_MAX_SHAFTS];
    int nl = rotor_unbalance_ratios(md, ratios);
    json_t *o = new_object(b);
    set(b, doc, "unbalance_response", o);
    if (b->bad)
        return;
    json_t *speeds = new_array(b), *lines = new_array(b);
    set(b, o, "speeds", speeds);
    set(b, o, "lines", lines);
    set(b, o, "failures", json_incref(failures));
    if (b->bad)
        return;
    for (int i = 0; i < n; i++)
        append(b, speeds, num(b, rotor_sweep_value(sw, i), "unbalance_response.speeds"));
    static const char *const keys[7] = {"x_amp", "x_phase", "y_amp", "y_phase",
                                        "major", "minor", "whirl_index"};
    /* the peaks' solves, shared by every node and line */
    int solves = api_peak_solves(&job->req);
    for (int l = 0; l < nl && !b->bad; l++) {
        json_t *lo = new_object(b), *sh = new_array(b), *nodes = new_array(b);
        append(b, lines, lo);
        if (!lo || !sh || !nodes) {
            json_decref(sh);
            json_decref(nodes);
            break;
        }
        line_head(b, lo, sh, md, ratios[l], "unbalance_response.lines");
        set(b, lo, "shafts", sh);
        set(b, lo, "nodes", nodes);
        for (int k = 0; k < nn && !b->bad; k++) {
            json_t *col[7], *no = node_entry(b, nodes, job, k, keys, 7, col);
            if (!no)
                break;
            if (b->bad)
                break;
            for (int i = 0; i < n; i++) {
                const rotor_point_result *r = rotor_sweep_result(sw, i);
                double v[7];
                if (r->status != ROTOR_OK || l >= r->n_lines || k >= r->n_nodes) {
                    for (int c = 0; c < 7; c++)
                        v[c] = NAN;
                } else {
                    const double *ph = r->phasors + 4 * ((size_t)l * r->n_nodes + k);
                    double complex X = ph[0] + I * ph[1], Y = ph[2] + I * ph[3];
                    double w = ratios[l] * rotor_sweep_value(sw, i), whirl;
                    v[0] = cabs(X);
                    v[1] = v[0] > 0 ? carg(X) : 0;
                    v[2] = cabs(Y);
                    v[3] = v[2] > 0 ? carg(Y) : 0;
                    v[4] = rotor_orbit_ellipse(ph, &v[5], &whirl);
                    /* against the reference spin when the line turns backwards
                     * (a node at rest: 0) */
                    v[6] = v[4] == 0 ? 0 : (w < 0 ? -1 : 1) * whirl;
                }
                for (int c = 0; c < 7; c++)
                    append(b, col[c], num_or_null(b, v[c], "unbalance_response.lines"));
            }
            put_peaks(b, no, "peaks", "speed", sw, l, k, ROTOR_PEAK_MAJOR, &solves,
                      job->req.has_operating ? job->req.operating : NULL);
        }
    }
    operating_points(b, o, job, "unbalance_response.operating_points");
    append_failures(b, failures, sw);
}

/* A regime map: rows of cells (one row per y value, nx cells along x) with
 * each cell's label, period, p2p of the DOF, rub contact fraction and peak
 * normal force, and the counts of each label. */
static json_t *grid_row(builder *b, int n)
{
    json_t *a = new_array(b);
    for (int i = 0; a && i < n; i++)
        append(b, a, new_array(b));
    return a;
}

/* With output.lyapunov: lambda1 and its error per cell (null where a cell
 * failed) and the heuristic's label that lambda1 replaced, rows of cells
 * like the other grids. */
static void map_lyapunov(builder *b, json_t *o, const api_job *job)
{
    const rotor_sweep *sw = job->sweep;
    int nx = rotor_sweep_nx(sw), ny = rotor_sweep_ny(sw);
    json_t *l1 = grid_row(b, ny), *er = grid_row(b, ny), *hr = grid_row(b, ny);
    set(b, o, "lambda1", l1);
    set(b, o, "lambda1_error", er);
    set(b, o, "regime_heuristic", hr);
    if (b->bad)
        return;
    for (int c = 0; c < nx * ny; c++) {
        const rotor_point_result *r = rotor_sweep_result(sw, c);
        size_t iy = (size_t)(c / nx);
        int ok = r->status == ROTOR_OK && r->lyapunov && r->n_lyapunov > 0;
        append(b, json_array_get(l1, iy),
               ok ? num(b, r->lyapunov[0], "regime_map.lambda1") : json_null());
        append(b, json_array_get(er, iy),
               ok ? num(b, r->lyapunov_error[0], "regime_map.lambda1_error") : json_null());
        append(b, json_array_get(hr, iy),
               json_string(r->status != ROTOR_OK ? "failed"
                                                 : rotor_regime_name(r->regime_heuristic)));
    }
}

static void map_section(builder *b, json_t *doc, const api_job *job, json_t *failures)
{
    const rotor_sweep *sw = job->sweep;
    int nx = rotor_sweep_nx(sw), ny = rotor_sweep_ny(sw);
    json_t *o = new_object(b);
    set(b, doc, "regime_map", o);
    if (b->bad)
        return;
    json_t *ax = new_object(b), *ay = new_object(b);
    set(b, o, "x", ax);
    set(b, o, "y", ay);
    if (b->bad)
        return;
    set(b, ax, "param", json_string(job->req.param_name));
    set(b, ax, "values", num_array(b, job->req.values, nx, 1, "regime_map.x"));
    set(b, ay, "param", json_string(job->req.param_y_name));
    set(b, ay, "values", num_array(b, job->req.values_y, ny, 1, "regime_map.y"));
    set(b, o, "dof", json_string(job->req.dof_name));
    static const char *const members[] = {"regime", "period", "p2p", "contact_fraction",
                                          "max_normal_force", "section_revs"};
    json_t *grid[6];
    for (int k = 0; k < 6; k++) {
        grid[k] = grid_row(b, ny);
        set(b, o, members[k], grid[k]);
    }
    json_t *counts = new_object(b);
    set(b, o, "counts", counts);
    if (b->bad)
        return;
    for (int c = 0; c < nx * ny; c++) {
        const rotor_point_result *r = rotor_sweep_result(sw, c);
        int iy = c / nx;
        json_t *row[6];
        for (int k = 0; k < 6; k++)
            row[k] = json_array_get(grid[k], (size_t)iy);
        const char *label = r->status == ROTOR_OK ? rotor_regime_name(r->regime) : "failed";
        append(b, row[0], json_string(label));
        append(b, row[1], json_integer(r->status == ROTOR_OK ? r->period : 0));
        append(b, row[2], num(b, r->status == ROTOR_OK ? r->p2p : 0, "regime_map.p2p"));
        append(b, row[3], num(b, r->contact_fraction, "regime_map.contact_fraction"));
        append(b, row[4], num(b, r->max_normal_force, "regime_map.max_normal_force"));
        append(b, row[5], json_integer(r->status == ROTOR_OK ? r->section_revs : 0));
        json_t *cnt = json_object_get(counts, label);
        set(b, counts, label, json_integer(cnt ? json_integer_value(cnt) + 1 : 1));
        if (r->status != ROTOR_OK) {
            json_t *f = failure_entry(b, c, rotor_sweep_value(sw, c), &r->error);
            if (f)
                set(b, f, "y", num(b, rotor_sweep_value_y(sw, c), "failures.y"));
            append(b, failures, f);
        }
    }
    sweep_sfd(b, o, job);
    set(b, o, "regime_rule", json_string(job->req.lyapunov > 0 ? "lyapunov" : "heuristic"));
    if (job->req.lyapunov > 0)
        map_lyapunov(b, o, job);
    set(b, o, "failures", json_incref(failures));
}

static void sweep_stats(builder *b, json_t *doc, const rotor_sweep *sw)
{
    long steps = 0, iters = 0, revs = 0;
    int timed = 0;
    for (int i = 0; i < rotor_sweep_count(sw); i++) {
        const rotor_point_result *r = rotor_sweep_result(sw, i);
        steps += r->steps;
        iters += r->newton_iterations;
        if (r->transient_revs + r->record_revs > 0) {
            revs += r->transient_revs + r->record_revs;
            timed++;
        }
    }
    json_t *st = new_object(b);
    set(b, doc, "stats", st);
    if (!st)
        return;
    set(b, st, "steps", json_integer(steps));
    set(b, st, "newton_iterations_mean",
        num(b, steps > 0 ? (double)iters / (double)steps : 0, "stats"));
    /* time runs only: transient + record per point [revolutions] */
    if (timed > 0)
        set(b, st, "revs_mean", num(b, (double)revs / timed, "stats"));
}

/* ---- the document -------------------------------------------------------------- */

static api_status failed(const rotor_error *err, char **problem)
{
    *problem = api_problem_dump(api_problem_run_failed(err));
    return *problem ? API_EFAILED : API_ENOMEM;
}

static api_status internal(const char *detail, char **problem)
{
    *problem = api_problem(500, "Internal error", detail);
    return *problem ? API_EFAILED : API_ENOMEM;
}

api_status api_result_build(api_job *job, double wall_s, char **result, char **problem)
{
    builder b = {0, ""};
    json_t *doc = NULL, *failures = NULL;
    api_status st = API_ENOMEM;
    int single = job->req.analysis == ROTOR_ANALYSIS_RESPONSE ||
                 job->req.analysis == ROTOR_ANALYSIS_PERIODIC ||
                 job->req.analysis == ROTOR_ANALYSIS_CONTINUATION;
    if (!single) {
        if (job->sweep_failed)
            return failed(&job->err, problem);
        for (int i = 0; i < api_job_task_count(job); i++)
            if (!job->sweep || !job->task_done[i])
                return internal("a sweep task has not run", problem);
    } else {
        if (!job->done)
            return internal("the task has not run", problem);
        if (job->status != ROTOR_OK)
            return failed(&job->err, problem);
    }
    /* the "model" member describes the base (unswept) model */
    const rotor_system *sys = job->sweep ? rotor_sweep_system(job->sweep) : job->sys;
    if (job->sweep) {
        /* the sweep's DOF came from api_dof_of() before any system existed */
        api_node_ref r = job->req.dof_ref;
        int core_dof = api_dof_in(sys, r);
        if (core_dof != api_dof_of(&job->req.base.model, r))
            return internal("api and core disagree on the DOF layout", problem);
    }
    json_error_t jerr;
    doc = json_object();
    failures = json_array();
    if (!doc || !failures)
        goto done;
    set(&b, doc, "schema", json_string("rotor-result/1"));
    set(&b, doc, "request", json_loads(job->canonical, 0, &jerr));
    set(&b, doc, "request_hash", json_string(job->hash));
    set(&b, doc, "model", model_section(&b, sys));
    switch (job->req.analysis) {
    case ROTOR_ANALYSIS_RESPONSE: response_sections(&b, doc, job); break;
    case ROTOR_ANALYSIS_BIFURCATION: bifurcation_section(&b, doc, job, failures); break;
    case ROTOR_ANALYSIS_WATERFALL: waterfall_section(&b, doc, job, failures); break;
    case ROTOR_ANALYSIS_CAMPBELL: campbell_section(&b, doc, job, failures); break;
    case ROTOR_ANALYSIS_REGIME_MAP: map_section(&b, doc, job, failures); break;
    case ROTOR_ANALYSIS_PERIODIC: periodic_section(&b, doc, job); break;
    case ROTOR_ANALYSIS_CONTINUATION: continuation_section(&b, doc, job); break;
    case ROTOR_ANALYSIS_UNBALANCE: unbalance_section(&b, doc, job, failures); break;
    case ROTOR_ANALYSIS_CRITICAL_MAP: critical_map_section(&b, doc, job, failures); break;
    case ROTOR_ANALYSIS_FREQUENCY_RESPONSE: frequency_section(&b, doc, job, failures); break;
    }
    if (job->sweep)
        sweep_stats(&b, doc, job->sweep);
    json_t *stats = json_object_get(doc, "stats");
    if (stats) {
        set(&b, stats, "wall_s", num(&b, isfinite(wall_s) ? wall_s : 0, "stats.wall_s"));
        set(&b, stats, "engine", json_string(api_engine_id()));   /* the result's provenance */
    }
    if (b.bad && b.where[0]) {
        char detail[160];
        snprintf(detail, sizeof detail, "a number in %s is not finite", b.where);
        st = internal(detail, problem);
        goto done;
    }
    if (b.bad)
        goto done;
    *result = json_dumps(doc, JSON_COMPACT | JSON_REAL_PRECISION(17));
    st = *result ? API_OK : API_ENOMEM;
done:
    json_decref(failures);
    json_decref(doc);
    return st;
}
