/* core/sweep.c - a sweep split into independent tasks, one per value.
 *
 * Thread safety: distinct tasks may run at once on distinct threads; each
 * writes only its own result slot and reads the shared base system.  A
 * continuation sweep is sequential: task i starts from task i-1's end
 * state, so the caller runs its tasks in order. */
#include "core/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct rotor_sweep {
    rotor_sweep_config cfg;
    rotor_point base;
    rotor_system *base_sys;
    int n;                       /* cells: nx (a line) or nx * ny (a map) */
    int nx, ny;                  /* ny = 0: a line sweep */
    double *values;              /* nx */
    double *values_y;            /* ny */
    rotor_point_apply_fn apply, apply_y;
    void *ctx, *ctx_y;
    rotor_point_result *res;     /* per cell, cell = iy nx + ix */
    double **x_end, **v_end;     /* continuation states per cell */
    double *angle_end;
    double *speeds;              /* critical map: each point's Campbell speeds */
    /* a frequency response's frequencies all run at its one speed, on the
     * base system (its model at that speed) and, with linearisation
     * loaded, about the operating point there, solved once: frf_op (its
     * x allocated only then), or its failure, every frequency's */
    rotor_operating_point frf_op;
    rotor_status frf_status;
    rotor_error frf_err;
};

/* Frees a kept operating point (NULL: none) and sets it to NULL. */
static void op_free(rotor_operating_point **op)
{
    if (*op)
        free((*op)->x);
    free(*op);
    *op = NULL;
}

static void result_free(rotor_point_result *r)
{
    free(r->lyapunov);
    free(r->lyapunov_error);
    free(r->poincare);
    free(r->amp);
    free(r->modes);
    free(r->vecs);
    free(r->phasors);
    free(r->critical);
    free(r->other);
    op_free(&r->op);
}

void rotor_sweep_free(rotor_sweep *sw)
{
    if (!sw)
        return;
    for (int i = 0; i < sw->n; i++) {
        if (sw->res)
            result_free(&sw->res[i]);
        if (sw->x_end) {
            free(sw->x_end[i]);
            free(sw->v_end[i]);
        }
    }
    free(sw->res);
    free(sw->x_end);
    free(sw->v_end);
    free(sw->angle_end);
    free(sw->values);
    free(sw->values_y);
    free(sw->speeds);
    free(sw->frf_op.x);
    rotor_system_free(sw->base_sys);
    free(sw);
}

/* The frequency response's operating point (struct rotor_sweep).  Fails
 * only on allocation; a failed operating point is kept as each
 * frequency's failure. */
static rotor_status frf_prepare(rotor_sweep *sw, rotor_error *err)
{
    if (sw->base.run.linearise != ROTOR_LINEARISE_LOADED)
        return ROTOR_OK;
    if (!(sw->frf_op.x = dense_alloc(sw->base_sys->n, 1)))
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_create", "out of memory");
    sw->frf_status = rotor_operating_point_at(sw->base_sys, &sw->base.run.maneuver,
                                              sw->base.run.speed, &sw->frf_op, &sw->frf_err);
    return ROTOR_OK;
}

static rotor_status sweep_make(const rotor_sweep_config *cfg, const rotor_point *base,
                               const double *xs, int nx, rotor_point_apply_fn apply, void *ctx,
                               const double *ys, int ny, rotor_point_apply_fn apply_y,
                               void *ctx_y, rotor_sweep **out, rotor_error *err)
{
    *out = NULL;
    if (nx < 1 || !apply || (ny > 0 && !apply_y))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_create", "a sweep needs values");
    if (cfg->analysis != ROTOR_ANALYSIS_BIFURCATION && cfg->analysis != ROTOR_ANALYSIS_WATERFALL &&
        cfg->analysis != ROTOR_ANALYSIS_CAMPBELL && cfg->analysis != ROTOR_ANALYSIS_REGIME_MAP &&
        cfg->analysis != ROTOR_ANALYSIS_UNBALANCE && cfg->analysis != ROTOR_ANALYSIS_CRITICAL_MAP &&
        cfg->analysis != ROTOR_ANALYSIS_FREQUENCY_RESPONSE)
        return rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_create",
                          "only bifurcation, waterfall, campbell, regime_map, unbalance "
                          "response, critical speed map and frequency response are sweeps "
                          "of tasks");
    if (cfg->analysis == ROTOR_ANALYSIS_CRITICAL_MAP && (cfg->n_speeds < 2 || !cfg->speeds))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_create",
                          "a critical speed map needs two speeds or more");
    if ((cfg->analysis == ROTOR_ANALYSIS_REGIME_MAP) != (ny > 0))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_create",
                          "a regime map and only a map has a second axis");
    rotor_sweep *sw = calloc(1, sizeof *sw);
    if (!sw)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_create", "out of memory");
    sw->cfg = *cfg;
    if (sw->cfg.max_modes < 1 || sw->cfg.max_modes > 64)
        sw->cfg.max_modes = 64;
    sw->base = *base;
    sw->nx = nx;
    sw->ny = ny;
    sw->n = ny > 0 ? nx * ny : nx;
    sw->apply = apply;
    sw->ctx = ctx;
    sw->apply_y = apply_y;
    sw->ctx_y = ctx_y;
    sw->values = malloc(sizeof(double) * (size_t)nx);
    sw->values_y = malloc(sizeof(double) * (size_t)(ny > 0 ? ny : 1));
    sw->res = calloc((size_t)sw->n, sizeof *sw->res);
    rotor_status st;
    if (!sw->values || !sw->values_y || !sw->res) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_create", "out of memory");
        goto fail;
    }
    sw->cfg.speeds = NULL;
    if (cfg->analysis == ROTOR_ANALYSIS_CRITICAL_MAP) {
        sw->speeds = malloc(sizeof(double) * (size_t)cfg->n_speeds);
        if (!sw->speeds) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_create", "out of memory");
            goto fail;
        }
        memcpy(sw->speeds, cfg->speeds, sizeof(double) * (size_t)cfg->n_speeds);
        sw->cfg.speeds = sw->speeds;
    }
    memcpy(sw->values, xs, sizeof(double) * (size_t)nx);
    if (ny > 0)
        memcpy(sw->values_y, ys, sizeof(double) * (size_t)ny);
    if (cfg->continuation) {
        sw->x_end = calloc((size_t)sw->n, sizeof *sw->x_end);
        sw->v_end = calloc((size_t)sw->n, sizeof *sw->v_end);
        sw->angle_end = calloc((size_t)sw->n, sizeof *sw->angle_end);
        if (!sw->x_end || !sw->v_end || !sw->angle_end) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_create", "out of memory");
            goto fail;
        }
    }
    /* a frequency response's every point is at its one speed */
    int frf = cfg->analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE;
    if (frf)
        rotor_model_at_speed(&sw->base.model, sw->base.run.speed);
    if ((st = rotor_system_create(&sw->base.model, &sw->base_sys, err)) != ROTOR_OK)
        goto fail;
    if (frf && (st = frf_prepare(sw, err)) != ROTOR_OK)
        goto fail;
    int dof = cfg->dof;
    if (cfg->analysis != ROTOR_ANALYSIS_CAMPBELL && cfg->analysis != ROTOR_ANALYSIS_UNBALANCE &&
        cfg->analysis != ROTOR_ANALYSIS_CRITICAL_MAP &&
        cfg->analysis != ROTOR_ANALYSIS_FREQUENCY_RESPONSE && (dof < 0 || dof >= sw->base_sys->n ||
         !rotor_layout_translational(&sw->base_sys->layout, dof))) {
        st = rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_create",
                        "the kept DOF must be a translational DOF");
        goto fail;
    }
    *out = sw;
    return ROTOR_OK;
fail:
    rotor_sweep_free(sw);
    return st;
}

rotor_status rotor_sweep_create(const rotor_sweep_config *cfg, const rotor_point *base,
                                const double *values, int n_values, rotor_point_apply_fn apply,
                                void *ctx, rotor_sweep **out, rotor_error *err)
{
    return sweep_make(cfg, base, values, n_values, apply, ctx, NULL, 0, NULL, NULL, out, err);
}

rotor_status rotor_sweep_create_map(const rotor_sweep_config *cfg, const rotor_point *base,
                                    const double *xs, int nx, rotor_point_apply_fn apply_x,
                                    void *ctx_x, const double *ys, int ny,
                                    rotor_point_apply_fn apply_y, void *ctx_y, rotor_sweep **out,
                                    rotor_error *err)
{
    if (ny < 1)
        return rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_create_map", "a map needs y values");
    return sweep_make(cfg, base, xs, nx, apply_x, ctx_x, ys, ny, apply_y, ctx_y, out, err);
}

/* A continuation map runs a row per task (its cells in order along x,
 * rows in parallel); everything else runs a cell per task. */
static int row_tasks(const rotor_sweep *sw) { return sw->ny > 0 && sw->cfg.continuation; }
int rotor_sweep_task_count(const rotor_sweep *sw) { return row_tasks(sw) ? sw->ny : sw->n; }
int rotor_sweep_count(const rotor_sweep *sw) { return sw->n; }
int rotor_sweep_is_sequential(const rotor_sweep *sw)
{
    return sw->cfg.continuation != 0 && !row_tasks(sw);
}
const rotor_point_result *rotor_sweep_result(const rotor_sweep *sw, int i) { return &sw->res[i]; }
double rotor_sweep_value(const rotor_sweep *sw, int i) { return sw->values[i % sw->nx]; }
double rotor_sweep_value_y(const rotor_sweep *sw, int i)
{
    return sw->ny > 0 ? sw->values_y[i / sw->nx] : 0;
}
int rotor_sweep_nx(const rotor_sweep *sw) { return sw->nx; }
int rotor_sweep_ny(const rotor_sweep *sw) { return sw->ny; }
const rotor_system *rotor_sweep_system(const rotor_sweep *sw) { return sw->base_sys; }

static rotor_status run_time_point(rotor_sweep *sw, int i, const rotor_system *sys,
                                   rotor_point *p, rotor_point_result *r, const volatile int *cancel,
                                   rotor_error *err)
{
    int dof = sw->cfg.dof;
    rotor_dof_info info;
    rotor_layout_describe(&sys->layout, dof, &info);
    int comp = info.component;
    p->run.n_out = 1;
    p->run.out_dof[0] = dof - comp;
    /* a bifurcation point or a map's cell keeps the section and the p2p */
    p->run.section_only = sw->cfg.analysis == ROTOR_ANALYSIS_BIFURCATION ||
                          sw->cfg.analysis == ROTOR_ANALYSIS_REGIME_MAP;
    rotor_state init = {0}, *initp = NULL;
    /* the predecessor along the line (along x within a map's row) */
    int first_of_line = sw->ny > 0 ? i % sw->nx == 0 : i == 0;
    if (sw->cfg.continuation && !first_of_line && sw->x_end[i - 1] &&
        sys->n == sw->base_sys->n) {
        init.x = sw->x_end[i - 1];
        init.v = sw->v_end[i - 1];
        init.angle = sw->angle_end[i - 1];
        initp = &init;
    }
    rotor_response resp;
    rotor_lyapunov lyap = {0};
    int n_lyap = sw->cfg.analysis == ROTOR_ANALYSIS_BIFURCATION ||
                         sw->cfg.analysis == ROTOR_ANALYSIS_REGIME_MAP
                     ? sw->cfg.lyapunov
                     : 0;
    rotor_status st = n_lyap > 0 ? rotor_response_lyapunov(sys, &p->run, initp, n_lyap, &resp, &lyap, cancel,
                                                      NULL, NULL, err)
                            : rotor_response_run(sys, &p->run, initp, &resp, cancel, NULL, NULL,
                                                 err);
    if (st != ROTOR_OK)
        return st;
    const double *sig = comp == 0 ? resp.x[0] : resp.y[0];
    double lo = INFINITY, hi = -INFINITY;
    for (int k = 0; k < resp.n_samples; k++) {
        lo = fmin(lo, sig[k]);
        hi = fmax(hi, sig[k]);
    }
    r->p2p = hi - lo;
    for (int d = 0; d < sys->model.n_disks; d++)
        if (resp.rub[d].active) {
            r->contact_fraction = fmax(r->contact_fraction, resp.rub[d].contact_fraction);
            r->max_normal_force = fmax(r->max_normal_force, resp.rub[d].max_normal_force);
        }
    r->steps = resp.steps;
    r->newton_iterations = resp.newton_iterations;
    r->transient_revs = resp.transient_revs_run;
    r->record_revs = resp.record_revs_run;
    r->steady_jumps = resp.steady_jumps;
    for (int b = 0; b < ROTOR_MAX_BEARINGS; b++)
        r->sfd_eps_max[b] = resp.sfd[b].active ? resp.sfd[b].eps_max : 0;
    if (sw->cfg.analysis == ROTOR_ANALYSIS_BIFURCATION ||
        sw->cfg.analysis == ROTOR_ANALYSIS_REGIME_MAP) {
        /* the section samples once per period of the unbalance forcing
         * (docs/model.md s12: 1 revolution for one shaft, 2 for shafts at
         * 1 and 1.5) */
        rotor_forcing fo;
        rotor_forcing_of(sys, &p->run, &fo);
        long q = fo.section_revs > 0 ? fo.section_revs : 1;
        r->section_revs = q;
        r->forcing_periodic = fo.section_periodic;
        r->n_poincare = (int)(resp.n_poincare / q);
        r->poincare = malloc(sizeof(double) * (size_t)(r->n_poincare > 0 ? r->n_poincare : 1));
        if (!r->poincare) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_run_task", "out of memory");
            goto done;
        }
        for (int k = 0; k < r->n_poincare; k++)
            r->poincare[k] = resp.poincare[(size_t)(k * q) * resp.dof + dof];
        r->regime = rotor_regime_classify(r->poincare, r->n_poincare, r->p2p, &r->period);
        if (!fo.section_periodic && r->regime != ROTOR_REGIME_CHAOTIC) {
            r->regime = ROTOR_REGIME_QUASI_PERIODIC_FORCED;
            r->period = 0;
        }
        if (n_lyap > 0) {
            /* lambda1 decides (docs/model.md s13); the heuristic is kept */
            r->regime_heuristic = r->regime;
            r->period_heuristic = r->period;
            r->regime = rotor_regime_lyapunov(lyap.exponents[0], lyap.errors[0], r->regime,
                                              r->period, fo.periodic,
                                              fo.periodic ? fo.period_revs / q : 0, &r->period);
            r->regime_by_lyapunov = 1;
            r->n_lyapunov = n_lyap;
            r->lyapunov = lyap.exponents;
            r->lyapunov_error = lyap.errors;
            lyap.exponents = lyap.errors = NULL;
        }
        if (sw->cfg.analysis == ROTOR_ANALYSIS_REGIME_MAP) {
            /* a map keeps the cell's summary, not its section */
            free(r->poincare);
            r->poincare = NULL;
            r->n_poincare = 0;
        }
    } else {
        rotor_spectrum spec;
        if ((st = rotor_spectrum_compute(sig, resp.n_samples, resp.dt, p->run.speed, &spec, err)) !=
            ROTOR_OK)
            goto done;
        double bin_order = spec.df_hz / spec.f_rot_hz;
        int keep = (int)floor(sw->cfg.max_order / bin_order + 1e-9) + 1;
        if (keep > spec.n_bins)
            keep = spec.n_bins;
        r->bin_order = bin_order;
        r->n_bins = keep;
        r->amp = malloc(sizeof(double) * (size_t)keep);
        if (!r->amp) {
            rotor_spectrum_free(&spec);
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_run_task", "out of memory");
            goto done;
        }
        memcpy(r->amp, spec.amp, sizeof(double) * (size_t)keep);
        rotor_spectrum_free(&spec);
    }
    if (sw->cfg.continuation) {
        sw->x_end[i] = resp.x_end;
        sw->v_end[i] = resp.v_end;
        sw->angle_end[i] = resp.angle_end;
        resp.x_end = resp.v_end = NULL;
    }
done:
    rotor_lyapunov_free(&lyap);
    rotor_response_free(&resp);
    return st;
}

static double campbell_max_zeta(const rotor_sweep *sw)
{
    return sw->cfg.max_zeta > 0 ? sw->cfg.max_zeta : ROTOR_CAMPBELL_MAX_ZETA;
}

const rotor_sweep_config *sweep_config(const rotor_sweep *sw) { return &sw->cfg; }

/* The point at x (and at *y on a map) with the system it runs on: the
 * base system, or *own, built here when the values change the model (a
 * model parameter, or bearings tabulated over speed at another speed). */
static rotor_status point_at(const rotor_sweep *sw, double x, const double *y, rotor_point *p,
                             rotor_system **own, const rotor_system **sys, rotor_error *err)
{
    *p = sw->base;
    *own = NULL;
    *sys = sw->base_sys;
    rotor_status st = sw->apply(sw->ctx, x, p, err);
    if (st == ROTOR_OK && y)
        st = sw->apply_y(sw->ctx_y, *y, p, err);
    if (st != ROTOR_OK)
        return st;
    rotor_model_at_speed(&p->model, p->run.speed);
    if (memcmp(&p->model, &sw->base.model, sizeof p->model) != 0) {
        st = rotor_system_create(&p->model, own, err);
        *sys = *own;
    }
    return st;
}

rotor_status sweep_campbell_at(const rotor_sweep *sw, double speed, rotor_campbell_mode *modes,
                               double *vecs, int *n_modes, rotor_error *err)
{
    *n_modes = 0;
    rotor_point p;
    rotor_system *own;
    const rotor_system *sys;
    rotor_status st = point_at(sw, speed, NULL, &p, &own, &sys, err);
    if (st == ROTOR_OK)
        st = rotor_campbell_point(sys, p.run.speed, &p.run.maneuver, p.run.linearise,
                                  sw->cfg.max_modes, campbell_max_zeta(sw), modes, vecs, n_modes,
                                  err);
    rotor_system_free(own);
    return st;
}

rotor_status sweep_campbell_roots_at(const rotor_sweep *sw, double speed, double _Complex *roots,
                                     int *n_roots, rotor_error *err)
{
    *n_roots = 0;
    rotor_point p;
    rotor_system *own;
    const rotor_system *sys;
    rotor_status st = point_at(sw, speed, NULL, &p, &own, &sys, err);
    if (st == ROTOR_OK)
        st = campbell_roots_cholesky(sys, p.run.speed, &p.run.maneuver, p.run.linearise, roots,
                                     n_roots, err);
    rotor_system_free(own);
    return st;
}

/* What a frequency response is linearised about: NULL (the rest) or its
 * one operating point; frf_linearised: that point's failure, if it failed. */
static const rotor_operating_point *frf_op(const rotor_sweep *sw)
{
    return sw->frf_op.x ? &sw->frf_op : NULL;
}

static rotor_status frf_linearised(const rotor_sweep *sw, rotor_error *err)
{
    if (sw->frf_status != ROTOR_OK && err)
        *err = sw->frf_err;
    return sw->frf_status;
}

rotor_status sweep_phasor_at(const rotor_sweep *sw, double value, int line, int node,
                             double ph[4], rotor_error *err)
{
    rotor_point p;
    rotor_system *own;
    const rotor_system *sys;
    rotor_status st = point_at(sw, value, NULL, &p, &own, &sys, err);
    int frf = sw->cfg.analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE;
    double ratios[ROTOR_MAX_SHAFTS];
    if (st == ROTOR_OK && line >= (frf ? 1 : rotor_unbalance_ratios(&sys->model, ratios)))
        st = rotor_fail(err, ROTOR_EINVAL, "sweep_phasor_at", "no line %d", line);
    if (st == ROTOR_OK && (node < 0 || node >= p.run.n_out))
        st = rotor_fail(err, ROTOR_EINVAL, "sweep_phasor_at", "no output node %d", node);
    if (st == ROTOR_OK && frf)
        st = frf_linearised(sw, err);
    if (st == ROTOR_OK)
        st = frf ? frequency_phasor(sys, &p.run, frf_op(sw), node, ph, err)
                 : unbalance_phasor(sys, &p.run, ratios[line], node, ph, err);
    rotor_system_free(own);
    return st;
}

rotor_status rotor_sweep_operating_point(const rotor_sweep *sw, int i, rotor_operating_point *op,
                                         rotor_error *err)
{
    if (i < 0 || i >= sw->nx || sw->ny > 0)
        return rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_operating_point", "no point %d", i);
    /* the one a task kept (the frequency response's, or point i's) */
    const rotor_operating_point *kept = frf_op(sw) ? frf_op(sw) : sw->res[i].op;
    if (kept) {
        double *x = op->x;
        memcpy(x, kept->x, (size_t)sw->base_sys->n * sizeof *x);
        *op = *kept;
        op->x = x;
        return frf_op(sw) ? frf_linearised(sw, err) : ROTOR_OK;
    }
    rotor_point p;
    rotor_system *own;
    const rotor_system *sys;
    rotor_status st = point_at(sw, sw->values[i], NULL, &p, &own, &sys, err);
    if (st == ROTOR_OK && p.run.linearise == ROTOR_LINEARISE_LOADED)
        st = rotor_operating_point_at(sys, &p.run.maneuver, p.run.speed, op, err);
    else if (st == ROTOR_OK)
        rotor_system_rest_point(sys, op);
    rotor_system_free(own);
    return st;
}

static rotor_status set_speed(void *ctx, double v, rotor_point *p, rotor_error *err)
{
    (void)ctx;
    (void)err;
    p->run.speed = v;
    return ROTOR_OK;
}

/* A critical speed map's point at rest (cfg.at_rest): the distinct
 * natural frequencies of the point's model at speed 0, ascending (a pair
 * within 1e-7 of each other, x and y on isotropic supports, counted once),
 * as crossings. */
static rotor_status rest_point(const rotor_sweep *sw, const rotor_point *p, rotor_point_result *r,
                               rotor_error *err)
{
    int mm = sw->cfg.max_modes, nm = 0;
    rotor_system *sys = NULL;
    rotor_campbell_mode *modes = malloc(sizeof *modes * (size_t)mm);
    r->critical = malloc(sizeof *r->critical * (size_t)mm);
    rotor_status st = modes && r->critical ? rotor_system_create(&p->model, &sys, err)
                                           : rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_run_task",
                                                        "out of memory");
    if (st == ROTOR_OK)
        st = rotor_campbell_point(sys, 0, &p->run.maneuver, ROTOR_LINEARISE_REST, mm,
                                  campbell_max_zeta(sw), modes, NULL, &nm, err);
    for (int k = 0; st == ROTOR_OK && k < nm; k++) {
        double f = modes[k].freq;
        if (r->n_critical > 0 && f <= r->critical[r->n_critical - 1].speed * (1 + 1e-7))
            continue;
        r->critical[r->n_critical++] = (rotor_crossing){.speed = f, .branch = k,
                                                        .zeta = modes[k].zeta, .forward = 1,
                                                        .refined = 1, .shape = -1};
    }
    rotor_system_free(sys);
    free(modes);
    return st;
}

/* A critical speed map's point: the Campbell diagram of the point's model
 * (its supports set by apply) over cfg.speeds, tracked, its forward 1x
 * crossings kept (refined while the point's refine_evals last).  The
 * Campbell sweep is this point's own, run here speed by speed (cancel is
 * seen between speeds). */
static rotor_status critical_point(const rotor_sweep *sw, const rotor_point *p,
                                   rotor_point_result *r, const volatile int *cancel,
                                   rotor_error *err)
{
    if (sw->cfg.at_rest)
        return rest_point(sw, p, r, err);
    rotor_sweep_config cc = {
        .analysis = ROTOR_ANALYSIS_CAMPBELL,
        .max_modes = sw->cfg.max_modes,
        .max_zeta = sw->cfg.max_zeta,
        .refine_evals = sw->cfg.refine_evals,
    };
    rotor_sweep *in = NULL;
    rotor_status st = rotor_sweep_create(&cc, p, sw->cfg.speeds, sw->cfg.n_speeds, set_speed,
                                         NULL, &in, err);
    for (int s = 0; st == ROTOR_OK && s < sw->cfg.n_speeds; s++) {
        if (cancel && *cancel)
            st = rotor_fail(err, ROTOR_ECANCELLED, "rotor_sweep_run_task", "cancelled");
        else
            st = rotor_sweep_run_task(in, s, cancel, err);
    }
    rotor_campbell c;
    memset(&c, 0, sizeof c);
    if (st == ROTOR_OK)
        st = rotor_campbell_track(in, &c, err);
    if (st == ROTOR_OK) {
        r->critical = malloc(sizeof *r->critical * (size_t)(c.n_crossings > 0 ? c.n_crossings : 1));
        if (!r->critical)
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_run_task", "out of memory");
        for (int k = 0; r->critical && k < c.n_crossings; k++)
            if (c.crossings[k].forward) {
                r->critical[r->n_critical] = c.crossings[k];
                r->critical[r->n_critical++].shape = -1;
            }
        /* the other spools' lines: their crossings whirling in the line's
         * sense (forward for a positive ratio) */
        int no = 0;
        for (int l = 0; l < c.n_lines; l++)
            no += c.lines[l].ratio != 1 ? c.lines[l].n_crossings : 0;
        r->other = malloc(sizeof *r->other * (size_t)(no > 0 ? no : 1));
        if (!r->other && st == ROTOR_OK)
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_run_task", "out of memory");
        for (int l = 0; r->other && l < c.n_lines; l++) {
            const struct rotor_campbell_line *ln = &c.lines[l];
            if (ln->ratio == 1 || r->n_lines >= ROTOR_MAX_SHAFTS)
                continue;
            int li = r->n_lines++;
            r->line_ratio[li] = ln->ratio;
            for (int k = 0; k < ln->n_crossings; k++)
                if (ln->crossings[k].forward == (ln->ratio > 0)) {
                    rotor_crossing x = ln->crossings[k];
                    x.shape = -1;
                    x.line = li;
                    r->other[r->n_other++] = x;
                }
        }
        /* a speed of the diagram that failed fails the point: its crossings
         * could be missing */
        for (int s = 0; st == ROTOR_OK && s < sw->cfg.n_speeds; s++) {
            const rotor_point_result *q = rotor_sweep_result(in, s);
            if (q->status != ROTOR_OK) {
                st = q->status;
                *err = q->error;
            }
        }
    }
    rotor_campbell_free(&c);
    rotor_sweep_free(in);
    return st;
}

/* Mode j's critical speed at map point i (NAN: none, or the point failed). */
static double critical_of(const rotor_point_result *r, int j)
{
    return r->status == ROTOR_OK && j < r->n_critical ? r->critical[j].speed : NAN;
}

/* The support curve K(w) of rotor_critical_intersections. */
static double curve_at(const double *sp, const double *K, int n, double w)
{
    if (w <= sp[0])
        return K[0];
    for (int s = 0; s + 1 < n; s++)
        if (w <= sp[s + 1])
            return K[s] + (w - sp[s]) / (sp[s + 1] - sp[s]) * (K[s + 1] - K[s]);
    return K[n - 1];
}

/* Mode j's critical speed at a trial stiffness k (a map point of its own):
 * NAN when it has none or the point fails. */
static double critical_at(const rotor_sweep *sw, double k, int j)
{
    rotor_point p = sw->base;
    rotor_point_result r;
    memset(&r, 0, sizeof r);
    rotor_error e;
    memset(&e, 0, sizeof e);
    rotor_status st = sw->apply(sw->ctx, k, &p, &e);
    if (st == ROTOR_OK)
        st = critical_point(sw, &p, &r, NULL, &e);
    r.status = st;
    double w = critical_of(&r, j);
    result_free(&r);
    return w;
}

rotor_status rotor_critical_intersections(const rotor_sweep *sw, int mode, const double *K,
                                          int *trials, rotor_support_crossing **out,
                                          int *n_out, rotor_error *err)
{
    const double *sp = sw->cfg.speeds;
    int n = sw->n, ns = sw->cfg.n_speeds;
    *n_out = 0;
    *out = malloc(sizeof **out * (size_t)(n > 1 ? n - 1 : 1));
    if (!*out)
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_critical_intersections", "out of memory");
    if (sw->cfg.analysis != ROTOR_ANALYSIS_CRITICAL_MAP)
        return ROTOR_OK;
    for (int i = 0; i + 1 < n; i++) {
        double k0 = sw->values[i], k1 = sw->values[i + 1];
        double w0 = critical_of(&sw->res[i], mode), w1 = critical_of(&sw->res[i + 1], mode);
        if (isnan(w0) || isnan(w1) || !(k0 > 0) || !(k1 > 0) || k0 == k1)
            continue;
        double a = log(k0), z = log(k1);
        double ga = log(curve_at(sp, K, ns, w0)) - a, gz = log(curve_at(sp, K, ns, w1)) - z;
        if (!(ga * gz <= 0) || (gz == 0 && i + 2 < n))
            continue;   /* no crossing here (or counted at the next start) */
        /* the map's estimate: the root of the log-linear curve, by bisection */
        double lo = a, hi = z, glo = ga;
        for (int it = 0; it < 200 && fabs(hi - lo) > 1e-12; it++) {
            double mid = 0.5 * (lo + hi);
            double w = w0 + (mid - a) / (z - a) * (w1 - w0);
            double g = log(curve_at(sp, K, ns, w)) - mid;
            if ((g > 0) == (glo > 0)) {
                lo = mid;
                glo = g;
            } else {
                hi = mid;
            }
        }
        rotor_support_crossing *x = &(*out)[(*n_out)++];
        double lk = 0.5 * (lo + hi);
        x->stiffness = exp(lk);
        x->speed = w0 + (lk - a) / (z - a) * (w1 - w0);
        x->refined = 0;
        /* then on the map's own critical speeds at trial stiffnesses */
        double best = INFINITY;
        int side = 0;
        double fa = w0, fz = w1;
        for (int it = 0; it < 12 && trials && *trials > 0 && ga != 0 && gz != 0; it++) {
            double t = a - ga * (z - a) / (gz - ga);
            if (!(t > a && t < z))
                break;
            (*trials)--;
            double w = critical_at(sw, exp(t), mode);
            if (isnan(w) || w < fmin(fa, fz) - 1e-9 * fabs(fa) ||
                w > fmax(fa, fz) + 1e-9 * fabs(fz))
                break;   /* another mode there, or none: keep what we have */
            double g = log(curve_at(sp, K, ns, w)) - t;
            if (fabs(g) < best) {
                best = fabs(g);
                x->stiffness = exp(t);
                x->speed = w;
                x->refined = 1;
            }
            if (fabs(g) <= 1e-12)
                break;
            if ((g > 0) == (ga > 0)) {
                a = t;
                ga = g;
                fa = w;
                if (side < 0)
                    gz *= 0.5;   /* Illinois */
                side = -1;
            } else {
                z = t;
                gz = g;
                fz = w;
                if (side > 0)
                    ga *= 0.5;
                side = 1;
            }
        }
    }
    return ROTOR_OK;
}

/* A linear point's operating point at its speed into r->op (kept with the
 * result for rotor_sweep_operating_point); none kept where it failed. */
static rotor_status point_operating_point(const rotor_system *sys, const rotor_run *run,
                                          rotor_point_result *r, rotor_error *err)
{
    if (!(r->op = calloc(1, sizeof *r->op)) || !(r->op->x = dense_alloc(sys->n, 1))) {
        op_free(&r->op);
        return rotor_fail(err, ROTOR_ENOMEM, "rotor_sweep_run_task", "out of memory");
    }
    rotor_status st = rotor_operating_point_at(sys, &run->maneuver, run->speed, r->op, err);
    if (st != ROTOR_OK)
        op_free(&r->op);
    return st;
}

static rotor_status run_cell(rotor_sweep *sw, int i, const volatile int *cancel, rotor_error *err)
{
    rotor_point_result *r = &sw->res[i];
    result_free(r);
    memset(r, 0, sizeof *r);
    rotor_point p;
    rotor_error perr;
    memset(&perr, 0, sizeof perr);
    rotor_system *own = NULL;
    const rotor_system *sys;
    rotor_status st;
    if (sw->cfg.analysis == ROTOR_ANALYSIS_CRITICAL_MAP) {
        /* the point's own Campbell sweep builds its systems */
        p = sw->base;
        st = sw->apply(sw->ctx, sw->values[i], &p, &perr);
        if (st == ROTOR_OK)
            st = critical_point(sw, &p, r, cancel, &perr);
        goto ran;
    }
    st = point_at(sw, sw->values[i % sw->nx], sw->ny > 0 ? &sw->values_y[i / sw->nx] : NULL, &p,
                  &own, &sys, &perr);
    int linear = sw->cfg.analysis == ROTOR_ANALYSIS_CAMPBELL ||
                 sw->cfg.analysis == ROTOR_ANALYSIS_UNBALANCE;
    if (st == ROTOR_OK && linear && p.run.linearise == ROTOR_LINEARISE_LOADED)
        st = point_operating_point(sys, &p.run, r, &perr);
    if (st == ROTOR_OK) {
        if (sw->cfg.analysis == ROTOR_ANALYSIS_CAMPBELL) {
            int mm = sw->cfg.max_modes;
            r->modes = malloc(sizeof *r->modes * (size_t)mm);
            r->vecs = malloc(sizeof(double) * (size_t)mm * 2 * (size_t)sys->n);
            if (!r->modes || !r->vecs)
                st = rotor_fail(&perr, ROTOR_ENOMEM, "rotor_sweep_run_task", "out of memory");
            else
                st = campbell_point_about(sys, p.run.speed, &p.run.maneuver, r->op, mm,
                                          campbell_max_zeta(sw), r->modes, r->vecs,
                                          &r->n_modes, &perr);
        } else if (sw->cfg.analysis == ROTOR_ANALYSIS_UNBALANCE) {
            st = unbalance_point(sys, &p.run, r->op, r, &perr);
        } else if (sw->cfg.analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE) {
            if ((st = frf_linearised(sw, &perr)) == ROTOR_OK)
                st = frequency_point(sys, &p.run, frf_op(sw), r, &perr);
        } else {
            st = run_time_point(sw, i, sys, &p, r, cancel, &perr);
        }
    }
    rotor_system_free(own);
ran:
    if (st == ROTOR_ECANCELLED || st == ROTOR_ENOMEM) {
        if (err)
            *err = perr;
        return st;
    }
    r->status = st;
    r->error = perr;
    if (st != ROTOR_OK)
        r->regime = ROTOR_REGIME_UNRESOLVED;
    return ROTOR_OK;
}

rotor_status rotor_sweep_run_task(rotor_sweep *sw, int i, const volatile int *cancel,
                                  rotor_error *err)
{
    if (i < 0 || i >= rotor_sweep_task_count(sw))
        return rotor_fail(err, ROTOR_EINVAL, "rotor_sweep_run_task", "no task %d", i);
    if (!row_tasks(sw))
        return run_cell(sw, i, cancel, err);
    for (int ix = 0; ix < sw->nx; ix++) {
        rotor_status st = run_cell(sw, i * sw->nx + ix, cancel, err);
        if (st != ROTOR_OK)
            return st;
    }
    return ROTOR_OK;
}
