/* api/budget.c - what a request costs, estimated before it is accepted.
 *
 * The step and sample caps of request.c count steps; a step of a big model
 * costs a hundred times one of the paper's, and the result document's size
 * depends on max_points and spectrum_max_order as much as on the steps.
 * So a request is also refused (400, naming the members to shrink and
 * giving the estimate) when its estimated CPU time, result size or memory
 * is over a cap, or when one piece of work that cannot be cancelled (a
 * system build, one Campbell speed) would take too long.
 *
 * The cost model is measured, not guessed (docs/operations.md "Limits",
 * with the runs it was fitted to): build/rotor run on models of 4..256
 * elements with 2..16 disks, rub on and off, at 2 048 and 16 384 steps
 * (single-threaded OpenBLAS), and Campbell sweeps of 2 and 12 speeds:
 *
 *   per time step      1.0 us + 0.03 us x DOF + 0.8 us x channels
 *   system build       0.05 s + 4.5e-9 s x DOF^3   (static equilibrium, modes)
 *   Campbell speed     1e-3 s + 7e-9 s x DOF^3     (the (2n)^3 eigenproblem)
 *   unbalance speed    1e-3 s + 5e-10 s x DOF^3 per excitation line (zgesv;
 *                      measured 2.2e-10 at 1028 DOF)
 *   Campbell crossings as many Campbell speeds as fit in the uncancellable
 *                      cap (at most 512), expected 8 per branch and line
 *   unbalance peaks    as many unbalance solves as fit in the uncancellable
 *                      cap (at most 20000), expected 160 per node and line
 *   result             24 bytes per number written
 *
 * The stability analyses (docs/stability.md) carry tangent columns through
 * each step: 1e-9 s x DOF^2 per column, from make bench's stability_cost
 * (the paper's monodromy, 48 columns of 24 DOF: 12.8 us a step against
 * 0.93 for the step alone, 0.43e-9 s x DOF^2 per column).  A periodic orbit
 * integrates the transient, then up to API_SHOOTING_ITER + 1 periods with
 * the 2 DOF columns of the monodromy; a continuation about 8 such periods a
 * point (the cap of request.c); output.lyapunov k columns over the record.
 * The period is the forcing's (core/forcing.c) unless solver.period_revs
 * gives it.
 *
 * Each coefficient is at or above every measurement (the paper's model
 * measured 0.7..2 us a step against 4.9 estimated), so the estimate errs
 * towards refusing.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "api/internal.h"

#define STEP_US_BASE 1.0
#define STEP_US_PER_DOF 0.03
#define STEP_US_PER_CHANNEL 0.8
#define BUILD_S_BASE 0.05
#define BUILD_S_PER_DOF3 4.5e-9
#define CAMPBELL_S_BASE 1e-3
#define CAMPBELL_S_PER_DOF3 7e-9
#define UNBALANCE_S_PER_DOF3 5e-10      /* a complex LU per speed and line */
/* linearisation "loaded": the operating point's Newton at each speed
 * evaluated (measured 0.37 ms on the paper rotor, 6 ms at 520 DOF) */
#define OPERATING_S_BASE 1e-3
#define OPERATING_S_PER_DOF3 2e-10
#define CAMPBELL_REFINE_MAX 512         /* eigenproblems for refining crossings */
#define PEAK_SOLVES_MAX 20000           /* linear solves for refining peaks */
#define PEAK_SOLVES_PER_CURVE 160.0     /* four peaks of 40 solves */
#define CAMPBELL_REFINE_PER_LINE (8.0 * API_CAMPBELL_MODES)   /* a root find per branch */
#define CRITICAL_TRIALS_MAX 256          /* trial stiffnesses for the intersections */
#define CRITICAL_TRIALS_PER_BEARING 24.0 /* expected: 2 directions x 2-3 modes x 5 */
#define TANGENT_S_PER_DOF2 1e-9         /* a tangent column through one step */
#define CONT_PERIODS_PER_POINT 8.0
#define BYTES_PER_NUMBER 24.0
#define RESULT_BASE_BYTES 65536.0
/* jansson holds a number in about 48 bytes plus its array slot while the
 * document is built; samples are x and y doubles, and the spectrum's FFT
 * works on copies */
#define TREE_BYTES_PER_NUMBER 64.0
#define SAMPLE_BYTES (2 * 8 * 3)

/* The number of DOF (core's layout) and of nonlinear channels (ball
 * bearings, inter-shaft ones included, and rubbing disks) of a model. */
static void model_size(const rotor_model *m, double *dof, double *channels)
{
    rotor_layout l;
    rotor_layout_of(m, &l);
    int balls = 0, rubs = 0;
    for (int b = 0; b < m->n_bearings; b++)
        balls += m->bearings[b].type == ROTOR_BEARING_BALL;
    for (int d = 0; d < m->n_disks; d++)
        rubs += m->disks[d].rub_on != 0;
    *dof = l.n;
    *channels = balls + rubs;
}

static double min2(double a, double b) { return a < b ? a : b; }

static double campbell_speed_s(double dof)
{
    return CAMPBELL_S_BASE + CAMPBELL_S_PER_DOF3 * dof * dof * dof;
}

/* The operating point a linear analysis solves at each speed it
 * evaluates with linearisation "loaded" (0 at rest). */
static double operating_s(const api_request *req, double dof)
{
    return req->base.run.linearise == ROTOR_LINEARISE_LOADED
               ? OPERATING_S_BASE + OPERATING_S_PER_DOF3 * dof * dof * dof
               : 0;
}

/* Bearings tabulated over speed make a new system at every speed. */
static int tabulated(const rotor_model *m)
{
    for (int b = 0; b < m->n_bearings; b++)
        if (m->bearings[b].type == ROTOR_BEARING_LINEAR && m->bearings[b].n_table > 0)
            return 1;
    return 0;
}

/* Does every point of the sweep build its own system? */
static int builds_per_point(const api_request *req)
{
    int t = tabulated(&req->base.model), map = req->analysis == ROTOR_ANALYSIS_REGIME_MAP;
    return req->param.kind == API_PARAM_MODEL || (map && req->param_y.kind == API_PARAM_MODEL) ||
           (t && (req->param.kind == API_PARAM_SPEED ||
                  (map && req->param_y.kind == API_PARAM_SPEED)));
}

/* The crossings' root finds, then the stability thresholds', run after the
 * sweep, in one piece that cannot be cancelled: they share the
 * eigenproblems that fit in its cap. */
/* A trial speed's system build, where bearing tables change the model with
 * speed (0 otherwise). */
static double trial_build_s(const api_request *req, double dof)
{
    return tabulated(&req->base.model) ? BUILD_S_BASE + BUILD_S_PER_DOF3 * dof * dof * dof : 0;
}

int api_campbell_refine_evals(const api_request *req)
{
    double dof, ch;
    model_size(&req->base.model, &dof, &ch);
    double trial = campbell_speed_s(dof) + operating_s(req, dof) + trial_build_s(req, dof);
    return (int)min2(floor(API_MAX_UNCANCELLABLE_S / trial), CAMPBELL_REFINE_MAX);
}

/* An unbalance or frequency response's peaks are refined after the sweep,
 * in one piece that cannot be cancelled: one linear solve per trial value
 * (with its operating point and, where the model changes with the speed,
 * a system build; a frequency response's speed stays, so its trials reuse
 * the sweep's). */
static double peak_solve_s(const api_request *req, double dof)
{
    int unb = req->analysis == ROTOR_ANALYSIS_UNBALANCE;
    return CAMPBELL_S_BASE + UNBALANCE_S_PER_DOF3 * dof * dof * dof +
           (unb ? operating_s(req, dof) + trial_build_s(req, dof) : 0);
}

int api_peak_solves(const api_request *req)
{
    double dof, ch;
    model_size(&req->base.model, &dof, &ch);
    return (int)min2(floor(API_MAX_UNCANCELLABLE_S / peak_solve_s(req, dof)), PEAK_SOLVES_MAX);
}

/* A critical speed map's point: its system, its Campbell speeds and the
 * crossings' root finds (a system per speed where a bearing the map does
 * not set is tabulated over speed: the swept ones become constant springs). */
static double critical_point_s(const api_request *req, double dof)
{
    const rotor_model *m = &req->base.model;
    int tables = 0;
    for (int b = 0; b < m->n_bearings; b++)
        tables |= m->bearings[b].type == ROTOR_BEARING_LINEAR && m->bearings[b].n_table > 0 &&
                  !((unsigned)req->param.index & (1u << b));
    double per_speed = campbell_speed_s(dof) +
                       (tables ? BUILD_S_BASE + BUILD_S_PER_DOF3 * dof * dof * dof : 0);
    if (!req->cs_synchronous)   /* one eigenproblem at rest */
        return BUILD_S_BASE + BUILD_S_PER_DOF3 * dof * dof * dof + per_speed;
    double trials = min2(api_campbell_refine_evals(req), CAMPBELL_REFINE_PER_LINE);
    return BUILD_S_BASE + BUILD_S_PER_DOF3 * dof * dof * dof +
           (req->n_cs_speeds + trials) * per_speed;
}

int api_critical_intersection_trials(const api_request *req)
{
    double dof, ch;
    model_size(&req->base.model, &dof, &ch);
    return (int)min2(floor(API_MAX_UNCANCELLABLE_S / critical_point_s(req, dof)),
                     CRITICAL_TRIALS_MAX);
}

void api_budget_estimate(const api_request *req, api_budget *out)
{
    const rotor_solver *sv = &req->base.run.solver;
    double dof, ch;
    model_size(&req->base.model, &dof, &ch);
    double step_s = 1e-6 * (STEP_US_BASE + STEP_US_PER_DOF * dof + STEP_US_PER_CHANNEL * ch);
    double build_s = BUILD_S_BASE + BUILD_S_PER_DOF3 * dof * dof * dof;
    double steps = (double)(sv->transient_revs + sv->record_revs) * sv->steps_per_rev;
    double samples = (double)sv->record_revs * sv->steps_per_rev;
    /* spectrum bins up to max_order: the order resolution is 1/record_revs */
    double bins = min2(req->max_order * sv->record_revs + 1, samples / 2 + 1);
    double points = req->analysis == ROTOR_ANALYSIS_RESPONSE    ? 1
                    : req->analysis == ROTOR_ANALYSIS_REGIME_MAP ? (double)req->n_values *
                                                                       req->n_values_y
                                                                 : req->n_values;
    double numbers = 0, held_samples = 0;
    memset(out, 0, sizeof *out);
    out->dof = dof;
    out->channels = ch;
    out->uncancellable_s = build_s;
    switch (req->analysis) {
    case ROTOR_ANALYSIS_PERIODIC:
    case ROTOR_ANALYSIS_CONTINUATION: {
        rotor_forcing fo;
        rotor_forcing_of_model(&req->base.model, &req->base.run, &fo);
        double T = req->period_revs > 0 ? req->period_revs : (double)fo.period_revs;
        double period_steps = (T > 0 ? T : 1) * sv->steps_per_rev;
        double mono_step_s = step_s + 2 * dof * dof * dof * TANGENT_S_PER_DOF2;
        double periods = req->analysis == ROTOR_ANALYSIS_PERIODIC
                             ? API_SHOOTING_ITER + 1
                             : CONT_PERIODS_PER_POINT * req->cont_max_points *
                                   (req->cont_doubled ? 2 : 1);
        double transient = (double)sv->transient_revs * sv->steps_per_rev;
        out->cpu_s = build_s * (req->param.kind == API_PARAM_MODEL ? periods / 4 + 1 : 1) +
                     transient * step_s + periods * period_steps * mono_step_s;
        /* the monodromy (2 DOF)^2, a branch's points with their multipliers */
        numbers = req->analysis == ROTOR_ANALYSIS_PERIODIC
                      ? 4 * dof * 4 + T + 64
                      : req->cont_max_points * (req->cont_doubled ? 2 : 1) * (8.0 + 2 * dof);
        held_samples = 2 * dof * 2 * dof / 6.0;   /* the monodromy's doubles, in samples */
        break;
    }
    case ROTOR_ANALYSIS_RESPONSE:
        out->cpu_s = build_s + steps * step_s +
                     (double)sv->record_revs * sv->steps_per_rev * req->lyapunov * dof * dof *
                         TANGENT_S_PER_DOF2;
        numbers = req->n_out * (3 * min2(samples, req->max_points) + 4 * bins +
                                2.0 * sv->record_revs);
        held_samples = samples * req->n_out;
        break;
    case ROTOR_ANALYSIS_REGIME_MAP:
        /* a cell keeps its summary only: six numbers */
        out->cpu_s = build_s * (builds_per_point(req) ? points + 1 : 1) +
                     points * steps * step_s +
                     points * (double)sv->record_revs * sv->steps_per_rev * req->lyapunov * dof *
                         dof * TANGENT_S_PER_DOF2;
        numbers = points * (req->lyapunov > 0 ? 9.0 : 6.0) + req->n_values + req->n_values_y;
        held_samples = 2 * samples;
        break;
    case ROTOR_ANALYSIS_BIFURCATION:
    case ROTOR_ANALYSIS_WATERFALL:
        /* a model parameter makes a new system at every point */
        out->cpu_s = build_s * (builds_per_point(req) ? points + 1 : 1) +
                     points * steps * step_s +
                     points * (double)sv->record_revs * sv->steps_per_rev * req->lyapunov * dof *
                         dof * TANGENT_S_PER_DOF2;
        numbers = req->analysis == ROTOR_ANALYSIS_BIFURCATION
                      ? points * (sv->record_revs + 4.0)
                      : points * (bins + 1) + bins;
        held_samples = 2 * samples;   /* a point's record, two points at a time */
        break;
    case ROTOR_ANALYSIS_CAMPBELL: {
        double per_speed = campbell_speed_s(dof) + operating_s(req, dof);
        /* the 1x line and one per spool at most */
        double lines = 1 + (req->base.model.n_shafts > 1 ? req->base.model.n_shafts : 0);
        double refine = api_campbell_refine_evals(req);
        double trials = min2(refine, lines * CAMPBELL_REFINE_PER_LINE);
        /* the result solves again each operating point an MPI rank found
         * (the ranks' results do not carry them) */
        out->cpu_s = build_s + (points + trials) * per_speed + points * operating_s(req, dof) +
                     (builds_per_point(req) ? (points + trials) * build_s : 0);
        if (per_speed > out->uncancellable_s)
            out->uncancellable_s = per_speed;
        if (refine * per_speed > out->uncancellable_s)
            out->uncancellable_s = refine * per_speed;
        numbers = points * (4.0 * API_CAMPBELL_MODES + 1);
        break;
    }
    case ROTOR_ANALYSIS_CRITICAL_MAP: {
        /* per stiffness: its own system, a Campbell diagram over the
         * speeds and the 1x crossings' root finds; after the map, the
         * intersections' trial stiffnesses (a few per bearing expected) */
        double per_point = critical_point_s(req, dof);
        double trials = min2(api_critical_intersection_trials(req),
                             CRITICAL_TRIALS_PER_BEARING * req->base.model.n_bearings);
        out->cpu_s = build_s + (points + trials) * per_point;
        double per_speed = campbell_speed_s(dof);
        if (per_speed > out->uncancellable_s)
            out->uncancellable_s = per_speed;
        double refine = api_campbell_refine_evals(req);
        if (refine * per_speed > out->uncancellable_s)
            out->uncancellable_s = refine * per_speed;
        if (trials * per_point > out->uncancellable_s)
            out->uncancellable_s = trials * per_point;
        /* per stiffness: its critical speeds, a few numbers each */
        numbers = points * (1 + 4.0 * API_CAMPBELL_MODES) +
                  req->n_cs_speeds * 4.0 * ROTOR_MAX_BEARINGS;
        break;
    }
    case ROTOR_ANALYSIS_FREQUENCY_RESPONSE: {
        /* one solve per frequency, the system linearised at the run speed
         * (its operating point solved once, with the system); the peaks'
         * solves (x and y of each node) as an unbalance response's */
        double per_point = CAMPBELL_S_BASE + UNBALANCE_S_PER_DOF3 * dof * dof * dof;
        double peaks = min2(api_peak_solves(req), 2.0 * req->n_out * PEAK_SOLVES_PER_CURVE) *
                       peak_solve_s(req, dof);
        double setup = build_s + operating_s(req, dof);
        out->cpu_s = setup + points * per_point + peaks;
        out->uncancellable_s = setup;
        if (per_point > out->uncancellable_s)
            out->uncancellable_s = per_point;
        if (peaks > out->uncancellable_s)
            out->uncancellable_s = peaks;
        numbers = points * (1 + req->n_out * 4.0);
        break;
    }
    case ROTOR_ANALYSIS_UNBALANCE: {
        /* one line per spin ratio: at most one per shaft */
        double lines = req->base.model.n_shafts > 0 ? req->base.model.n_shafts : 1;
        double per_speed = lines * (CAMPBELL_S_BASE + UNBALANCE_S_PER_DOF3 * dof * dof * dof) +
                           operating_s(req, dof);
        /* the peaks' solves: expected PEAK_SOLVES_PER_CURVE per node and
         * line, at most the budget */
        double peaks = min2(api_peak_solves(req), lines * req->n_out * PEAK_SOLVES_PER_CURVE) *
                       peak_solve_s(req, dof);
        out->cpu_s = build_s * (builds_per_point(req) ? points + 1 : 1) + points * per_speed +
                     peaks;
        if (per_speed > out->uncancellable_s)
            out->uncancellable_s = per_speed;
        if (peaks > out->uncancellable_s)
            out->uncancellable_s = peaks;
        /* per node and line: x, y amplitude and phase, the ellipse's axes */
        numbers = points * (1 + lines * req->n_out * 8.0);
        break;
    }
    }
    out->result_bytes = RESULT_BASE_BYTES + BYTES_PER_NUMBER * numbers;
    out->memory_bytes = SAMPLE_BYTES * held_samples + TREE_BYTES_PER_NUMBER * numbers +
                        out->result_bytes;
}

void api_budget_check(const api_request *req, api_errors *e)
{
    api_budget b;
    api_budget_estimate(req, &b);
    int sweep = req->analysis != ROTOR_ANALYSIS_RESPONSE &&
                req->analysis != ROTOR_ANALYSIS_PERIODIC;
    if (b.cpu_s > API_MAX_JOB_CPU_S)
        api_errors_add(e, sweep ? "/sweep" : "/solver",
                       "estimated %.0f CPU-seconds (model of %.0f DOF, %.0f nonlinear "
                       "channels) exceed the cap of %.0f: shrink %s, the model's elements "
                       "or its rubbing disks",
                       b.cpu_s, b.dof, b.channels, API_MAX_JOB_CPU_S,
                       req->analysis == ROTOR_ANALYSIS_CAMPBELL ||
                               req->analysis == ROTOR_ANALYSIS_UNBALANCE
                           ? "/sweep (speeds)"
                       : req->analysis == ROTOR_ANALYSIS_FREQUENCY_RESPONSE
                           ? "/sweep (frequencies)"
                       : req->analysis == ROTOR_ANALYSIS_CRITICAL_MAP
                           ? "/sweep (points) or /sweep/speeds"
                       : req->analysis == ROTOR_ANALYSIS_CONTINUATION
                           ? "/sweep/max_points, /solver/period_revs or /solver/steps_per_rev"
                       : req->analysis == ROTOR_ANALYSIS_PERIODIC
                           ? "/solver/period_revs, /solver/transient_revs or "
                             "/solver/steps_per_rev"
                       : sweep ? "/sweep (points), /solver/transient_revs, "
                                     "/solver/record_revs or /solver/steps_per_rev"
                                   : "/solver/transient_revs, /solver/record_revs or "
                                     "/solver/steps_per_rev");
    if (b.result_bytes > API_MAX_RESULT_BYTES)
        api_errors_add(e, sweep ? "/sweep" : "/output",
                       "the result document would be about %.0f MB, over the cap of %.0f MB: "
                       "shrink %s",
                       b.result_bytes / 1e6, API_MAX_RESULT_BYTES / 1e6,
                       sweep ? "/sweep (points), /solver/record_revs or "
                               "/output/spectrum_max_order"
                             : "/output/max_points, /output/spectrum_max_order, "
                               "/output/nodes or /solver/record_revs");
    if (b.memory_bytes > API_MAX_JOB_MEMORY)
        api_errors_add(e, "/solver",
                       "the run would hold about %.0f MB, over the cap of %.0f MB: shrink "
                       "/solver/record_revs, /solver/steps_per_rev, /output/nodes or "
                       "/output/max_points",
                       b.memory_bytes / 1e6, API_MAX_JOB_MEMORY / 1e6);
    if (b.uncancellable_s > API_MAX_UNCANCELLABLE_S)
        api_errors_add(e, "/model/shaft/elements",
                       "a model of %.0f DOF takes about %.1f s per system build or Campbell "
                       "speed, which cannot be cancelled; the cap is %.0f s: use fewer "
                       "elements",
                       b.dof, b.uncancellable_s, API_MAX_UNCANCELLABLE_S);
}
