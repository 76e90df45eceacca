/* api/job.c - the job lifecycle: request text -> validated job -> tasks.
 *
 * A response is one task (system, time run, spectra).  A sweep is one task
 * per value, run by core's rotor_sweep; each task writes only its own
 * result slot, so distinct tasks may run on distinct threads.
 */
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"

/* One task, run where the document is written: a response, a periodic
 * orbit, a continuation (each point needs the one before). */
static int single_task(const api_job *job)
{
    return job->req.analysis == ROTOR_ANALYSIS_RESPONSE ||
           job->req.analysis == ROTOR_ANALYSIS_PERIODIC ||
           job->req.analysis == ROTOR_ANALYSIS_CONTINUATION;
}

static char *parse_problem(const json_error_t *jerr)
{
    api_errors e;
    char *text = NULL;
    if (api_errors_init(&e) != 0)
        return NULL;
    api_errors_add(&e, "", "line %d column %d: %s", jerr->line, jerr->column, jerr->text);
    text = api_problem_invalid("the request is not valid JSON", &e);
    api_errors_release(&e);
    return text;
}

api_status api_job_create(const char *text, size_t len, api_job **job, char **problem)
{
    api_status st = API_ENOMEM;
    api_errors e = {NULL, 0};
    json_t *doc = NULL, *norm = NULL;
    api_job *j = NULL;
    json_error_t jerr;
    *job = NULL;
    *problem = NULL;

    doc = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    if (!doc) {
        *problem = parse_problem(&jerr);
        return *problem ? API_EINVALID : API_ENOMEM;
    }
    if (api_errors_init(&e) != 0)
        goto fail;
    j = calloc(1, sizeof *j);
    if (!j)
        goto fail;
    norm = api_request_normalise(doc, &j->req, &e);
    if (!norm) {
        if (e.oom)
            goto fail;
        char detail[64];
        size_t n = api_errors_count(&e);
        snprintf(detail, sizeof detail, "%zu invalid field%s", n, n == 1 ? "" : "s");
        *problem = api_problem_invalid(detail, &e);
        st = *problem ? API_EINVALID : API_ENOMEM;
        goto fail;
    }
    j->canonical = json_dumps(norm, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17));
    if (!j->canonical || api_sha256_hex(j->canonical, strlen(j->canonical), j->hash) != 0)
        goto fail;
    if (!single_task(j)) {
        j->task_done = calloc((size_t)api_job_task_count(j), 1);
        if (!j->task_done)
            goto fail;
    }
    pthread_mutex_init(&j->lock, NULL);
    j->lock_ok = 1;
    json_decref(norm);
    json_decref(doc);
    api_errors_release(&e);
    *job = j;
    return API_OK;
fail:
    json_decref(norm);
    json_decref(doc);
    api_errors_release(&e);
    api_job_free(j);
    return st;
}

void api_job_free(api_job *job)
{
    if (!job)
        return;
    rotor_sweep_free(job->sweep);
    free(job->task_done);
    if (job->lock_ok)
        pthread_mutex_destroy(&job->lock);
    for (int k = 0; k < job->n_spec; k++) {
        rotor_spectrum_free(&job->spec_x[k]);
        rotor_spectrum_free(&job->spec_y[k]);
    }
    rotor_response_free(&job->resp);
    rotor_lyapunov_free(&job->lyap);
    rotor_periodic_free(&job->periodic);
    rotor_continuation_free(&job->cont);
    rotor_system_free(job->sys);
    api_request_release(&job->req);
    free(job->canonical);
    free(job);
}

const char *api_job_canonical(const api_job *job)
{
    return job->canonical;
}

const char *api_job_hash(const api_job *job)
{
    return job->hash;
}

const char *api_job_analysis(const api_job *job)
{
    return api_analysis_names[job->req.analysis];
}

const char *api_job_name(const api_job *job)
{
    return job->req.label_name[0] != '\0' ? job->req.label_name : NULL;
}

const char *api_job_tags_json(const api_job *job)
{
    return job->req.tags_json;
}

int api_job_task_count(const api_job *job)
{
    const api_request *r = &job->req;
    if (single_task(job))
        return 1;
    if (r->analysis == ROTOR_ANALYSIS_REGIME_MAP)   /* cells, or rows with continuation */
        return r->continuation ? r->n_values_y : r->n_values * r->n_values_y;
    return r->n_values;
}

int api_job_is_sequential(const api_job *job)
{
    /* a continuation map's rows are independent of each other */
    return !single_task(job) && job->req.analysis != ROTOR_ANALYSIS_REGIME_MAP &&
           job->req.continuation;
}

typedef struct progress_ctx {
    api_progress_fn fn;
    void *ctx;
    int task;
} progress_ctx;

static void on_progress(void *ctx, double fraction)
{
    const progress_ctx *p = ctx;
    p->fn(p->ctx, p->task, fraction);
}

static api_status status_of(rotor_status s)
{
    switch (s) {
    case ROTOR_OK: return API_OK;
    case ROTOR_ECANCELLED: return API_ECANCELLED;
    case ROTOR_ENOMEM: return API_ENOMEM;
    default: return API_EFAILED;
    }
}

static api_status run_response(api_job *job, const volatile int *cancel, api_progress_fn progress,
                               void *ctx)
{
    progress_ctx pc = {progress, ctx, 0};
    rotor_run run = job->req.base.run;
    rotor_status st;
    /* a task run again (after a cancel, say) starts from nothing */
    for (int k = 0; k < job->n_spec; k++) {
        rotor_spectrum_free(&job->spec_x[k]);
        rotor_spectrum_free(&job->spec_y[k]);
    }
    memset(job->spec_x, 0, sizeof job->spec_x);
    memset(job->spec_y, 0, sizeof job->spec_y);
    job->n_spec = 0;
    rotor_response_free(&job->resp);
    memset(&job->resp, 0, sizeof job->resp);
    rotor_lyapunov_free(&job->lyap);
    rotor_system_free(job->sys);
    job->sys = NULL;
    memset(&job->err, 0, sizeof job->err);
    job->done = 0;
    st = rotor_system_create(&job->req.base.model, &job->sys, &job->err);
    if (st != ROTOR_OK)
        goto out;
    /* core's own DOF map is authoritative once a system exists */
    for (int k = 0; k < job->req.n_out; k++) {
        run.out_dof[k] = api_dof_in(job->sys, job->req.out_ref[k]);
    }
    if (job->req.lyapunov > 0)
        st = rotor_response_lyapunov(job->sys, &run, NULL, job->req.lyapunov, &job->resp,
                                     &job->lyap, cancel, progress ? on_progress : NULL, &pc,
                                     &job->err);
    else
        st = rotor_response_run(job->sys, &run, NULL, &job->resp, cancel,
                                progress ? on_progress : NULL, &pc, &job->err);
    if (st != ROTOR_OK)
        goto out;
    for (int k = 0; k < job->resp.n_out && st == ROTOR_OK; k++) {
        st = rotor_spectrum_compute(job->resp.x[k], job->resp.n_samples, job->resp.dt, run.speed,
                                    &job->spec_x[k], &job->err);
        job->n_spec = k + 1;   /* spec_x[k] may hold memory even on failure */
        if (st == ROTOR_OK)
            st = rotor_spectrum_compute(job->resp.y[k], job->resp.n_samples, job->resp.dt,
                                        run.speed, &job->spec_y[k], &job->err);
    }
out:
    job->status = st;
    job->done = st != ROTOR_ECANCELLED;
    if (st != ROTOR_OK && job->err.code == ROTOR_OK)
        job->err.code = st;
    return status_of(st);
}

/* A run failure of the job's own (err code EINVAL, "periodic"). */
static rotor_status job_fail(api_job *job, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static rotor_status job_fail(api_job *job, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(job->err.msg, sizeof job->err.msg, fmt, ap);
    va_end(ap);
    job->err.code = ROTOR_EINVAL;
    snprintf(job->err.where, sizeof job->err.where, "periodic");
    return ROTOR_EINVAL;
}

/* The period a periodic orbit or a continuation will use, and whether its
 * work stays under the job cap: the given period, else the forcing's
 * (docs/model.md s12).  Fills job->err and returns an error otherwise. */
static rotor_status check_period(api_job *job, const rotor_system *sys, double integrations)
{
    rotor_forcing fo;
    rotor_forcing_of(sys, &job->req.base.run, &fo);
    long T = job->req.period_revs > 0 ? job->req.period_revs : fo.period_revs;
    if (job->req.period_revs == 0 && !fo.periodic)
        return job_fail(job, "the forcing is not periodic (docs/model.md s12): no periodic orbit; "
                             "give solver.period_revs to look for one of that period");
    const rotor_solver *sv = &job->req.base.run.solver;
    double steps = ((double)sv->transient_revs + integrations * (double)T) * sv->steps_per_rev;
    if (steps > API_MAX_JOB_STEPS)
        return job_fail(job,
                        "the period of %ld revolutions makes %.3g time steps, over the cap of "
                        "%.3g per job",
                        T, steps, API_MAX_JOB_STEPS);
    return ROTOR_OK;
}

static api_status run_periodic(api_job *job, const volatile int *cancel, api_progress_fn progress,
                               void *ctx)
{
    progress_ctx pc = {progress, ctx, 0};
    rotor_periodic_free(&job->periodic);
    rotor_system_free(job->sys);
    job->sys = NULL;
    memset(&job->err, 0, sizeof job->err);
    job->done = 0;
    rotor_status st = rotor_system_create(&job->req.base.model, &job->sys, &job->err);
    if (st == ROTOR_OK)
        st = check_period(job, job->sys, API_SHOOTING_ITER + 1);
    if (st == ROTOR_OK) {
        rotor_periodic_config cfg = {.period_revs = job->req.period_revs,
                                     .max_iter = API_SHOOTING_ITER,
                                     .dof = -1};
        st = rotor_periodic_solve(job->sys, &job->req.base.run, &cfg, NULL, &job->periodic, cancel,
                                  progress ? on_progress : NULL, &pc, &job->err);
    }
    job->status = st;
    job->done = st != ROTOR_ECANCELLED;
    if (st != ROTOR_OK && job->err.code == ROTOR_OK)
        job->err.code = st;
    return status_of(st);
}

static api_status run_continuation(api_job *job, const volatile int *cancel,
                                   api_progress_fn progress, void *ctx)
{
    progress_ctx pc = {progress, ctx, 0};
    rotor_continuation_free(&job->cont);
    rotor_system_free(job->sys);
    job->sys = NULL;
    memset(&job->err, 0, sizeof job->err);
    job->done = 0;
    /* the base system: the model summary of the result, the period check */
    rotor_status st = rotor_system_create(&job->req.base.model, &job->sys, &job->err);
    if (st == ROTOR_OK)
        st = check_period(job, job->sys, 8.0 * job->req.cont_max_points);
    if (st == ROTOR_OK) {
        rotor_continuation_config cfg = {
            .from = job->req.cont_from,
            .to = job->req.cont_to,
            .step = job->req.cont_step,
            .max_points = job->req.cont_max_points,
            .period_revs = job->req.period_revs,
            .dof = job->req.dof,
            .doubled = job->req.cont_doubled,
        };
        /* ctx = the job's own param: it lives as long as the run */
        st = rotor_continuation_run(&job->req.base, api_param_apply, &job->req.param, &cfg,
                                    &job->cont, cancel, progress ? on_progress : NULL, &pc,
                                    &job->err);
    }
    job->status = st;
    job->done = st != ROTOR_ECANCELLED;
    if (st != ROTOR_OK && job->err.code == ROTOR_OK)
        job->err.code = st;
    return status_of(st);
}

/* The sweep is made by the first task, not by api_job_create: building its
 * base system (static equilibrium, modal problem) is work, and its failure
 * is a run failure (422) like a response's, not a bad request.  Under the
 * job lock because the first tasks may start on several threads at once. */
static rotor_status ensure_sweep(api_job *job)
{
    pthread_mutex_lock(&job->lock);
    if (!job->sweep && !job->sweep_failed) {
        rotor_sweep_config cfg = {
            .analysis = job->req.analysis,
            .continuation = job->req.continuation,
            .dof = job->req.dof,
            .max_order = job->req.max_order,
            .max_modes = API_CAMPBELL_MODES,
            .max_zeta = job->req.max_zeta,
            .lyapunov = job->req.lyapunov,
            .refine_evals = job->req.analysis == ROTOR_ANALYSIS_CAMPBELL
                                ? api_campbell_refine_evals(&job->req)
                                : 0,
        };
        memset(&job->err, 0, sizeof job->err);
        /* ctx = the job's own param: it lives as long as the sweep */
        if (job->req.analysis == ROTOR_ANALYSIS_REGIME_MAP)
            job->status = rotor_sweep_create_map(
                &cfg, &job->req.base, job->req.values, job->req.n_values, api_param_apply,
                &job->req.param, job->req.values_y, job->req.n_values_y, api_param_apply,
                &job->req.param_y, &job->sweep, &job->err);
        else
            job->status = rotor_sweep_create(&cfg, &job->req.base, job->req.values,
                                             job->req.n_values, api_param_apply, &job->req.param,
                                             &job->sweep, &job->err);
        if (job->status != ROTOR_OK) {
            job->sweep_failed = 1;
            if (job->err.code == ROTOR_OK)
                job->err.code = job->status;
        }
    }
    rotor_status st = job->sweep_failed ? job->status : ROTOR_OK;
    pthread_mutex_unlock(&job->lock);
    return st;
}

api_status api_job_run_task(api_job *job, int i, const volatile int *cancel,
                            api_progress_fn progress, void *ctx)
{
    if (i < 0 || i >= api_job_task_count(job))
        return API_EFAILED;
    if (job->req.analysis == ROTOR_ANALYSIS_RESPONSE)
        return run_response(job, cancel, progress, ctx);
    if (job->req.analysis == ROTOR_ANALYSIS_PERIODIC)
        return run_periodic(job, cancel, progress, ctx);
    if (job->req.analysis == ROTOR_ANALYSIS_CONTINUATION)
        return run_continuation(job, cancel, progress, ctx);
    rotor_status st = ensure_sweep(job);
    if (st != ROTOR_OK)
        return status_of(st);
    rotor_error err;
    memset(&err, 0, sizeof err);
    if (progress)
        progress(ctx, i, 0.0);
    st = rotor_sweep_run_task(job->sweep, i, cancel, &err);
    if (st == ROTOR_OK) {
        job->task_done[i] = 1;   /* each task writes only its own slot */
        if (progress)
            progress(ctx, i, 1.0);
    }
    return status_of(st);
}

api_status api_job_result(api_job *job, double wall_s, char **result, char **problem)
{
    *result = NULL;
    *problem = NULL;
    return api_result_build(job, wall_s, result, problem);
}

const char *api_job_preset(const api_job *job)
{
    return job->req.preset;
}

/* "2 shafts (inner: 8 nodes, outer: 5 nodes at 1.5x), 4 disks (d1, d2, d3,
 * d4), 4 bearings (b1 linear, b2 linear, b3 linear inter-shaft, b4
 * linear), 52 DOF". */
char *api_job_summary(const api_job *job)
{
    const rotor_model *m = &job->req.base.model;
    rotor_layout l;
    rotor_layout_of(m, &l);
    size_t cap = 4096, n = 0;
    char *out = malloc(cap);
    if (!out)
        return NULL;
#define ADD(...) (n += (size_t)snprintf(out + n, n < cap ? cap - n : 0, __VA_ARGS__))
    ADD("%d shaft%s (", m->n_shafts, m->n_shafts == 1 ? "" : "s");
    for (int s = 0; s < m->n_shafts; s++) {
        const rotor_shaft *sh = &m->shafts[s];
        ADD("%s%s: %d nodes", s ? ", " : "", sh->name, sh->n_elements + 1);
        if (sh->speed_ratio != 1)
            ADD(" at %gx", sh->speed_ratio);
        if (sh->beam == ROTOR_BEAM_TIMOSHENKO)
            ADD(", Timoshenko");
    }
    ADD("), %d disk%s (", m->n_disks, m->n_disks == 1 ? "" : "s");
    for (int d = 0; d < m->n_disks; d++)
        ADD("%s%s%s", d ? ", " : "", m->disks[d].name, m->disks[d].rub_on ? " rub" : "");
    ADD("), %d bearing%s (", m->n_bearings, m->n_bearings == 1 ? "" : "s");
    for (int b = 0; b < m->n_bearings; b++)
        ADD("%s%s %s%s%s", b ? ", " : "", m->bearings[b].name,
            m->bearings[b].type == ROTOR_BEARING_BALL ? "ball" : "linear",
            m->bearings[b].outer_shaft >= 0 ? " inter-shaft" : "",
            m->bearings[b].sfd.on ? " on a squeeze-film damper" : "");
    ADD(")");
    if (m->n_casings > 0) {
        ADD(", %d casing%s (", m->n_casings, m->n_casings == 1 ? "" : "s");
        for (int c = 0; c < m->n_casings; c++)
            ADD("%s%s", c ? ", " : "", m->casings[c].name);
        ADD(")");
    }
    ADD(", %d DOF", l.n);
#undef ADD
    if (n >= cap)
        out[cap - 1] = '\0';
    return out;
}
