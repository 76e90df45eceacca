/* core/response.c - the time response run (docs/model.md s9-10): drives
 * the integrator through the transient and records the outputs, the
 * once-per-revolution section and the rub statistics over the record.  An
 * observer (core/lyapunov.c) may watch every state of the run; with
 * solver.transient "auto" core/steady.c says where the transient ends (and
 * the record, for section_only runs). */
#include "core/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void rotor_response_free(rotor_response *r)
{
    if (!r)
        return;
    for (int i = 0; i < ROTOR_MAX_OUTPUT_NODES; i++) {
        free(r->x[i]);
        free(r->y[i]);
    }
    free(r->poincare);
    free(r->x_end);
    free(r->v_end);
    for (int b = 0; b < ROTOR_MAX_BEARINGS; b++)
        free(r->sfd[b].eps);
    memset(r, 0, sizeof *r);
}

static void record_rub(const rotor_integrator *it, const rotor_model *md, rotor_response *out)
{
    const double *x = rotor_integrator_x(it);
    for (int c = 0; c < integrator_conn_count(it); c++) {
        const rotor_conn *ch = integrator_conn(it, c);
        if (ch->kind != &conn_kind_rub)
            continue;
        const rotor_disk *d = &md->disks[ch->index];
        double e[2];
        conn_relative(ch, x, e);
        double r = sqrt(e[0] * e[0] + e[1] * e[1]);
        rotor_rub_stats *st = &out->rub[ch->index];
        if (r > d->rub_delta) {
            st->contact_fraction += 1;
            st->max_normal_force = fmax(st->max_normal_force, d->rub_k_o * (r - d->rub_delta));
        }
    }
}

/* Every bearing's load at a recorded step (docs/model.md s10): the ball
 * bearings' from the step's own connection forces (node a, the shaft,
 * receives -F), the linear ones from their k and c. */
static void record_bearings(const rotor_integrator *it, const rotor_system *sys,
                            rotor_response *out)
{
    const double *F = integrator_conn_forces(it);
    for (int c = 0; c < integrator_conn_count(it); c++) {
        const rotor_conn *ch = integrator_conn(it, c);
        if (ch->kind != &conn_kind_ball)
            continue;
        rotor_bearing_stats *st = &out->bearing[ch->index];
        double fx = -F[2 * c], fy = -F[2 * c + 1];
        st->mean[0] += fx;
        st->mean[1] += fy;
        st->max = fmax(st->max, hypot(fx, fy));
    }
    for (int b = 0; b < sys->model.n_bearings; b++) {
        if (sys->model.bearings[b].type != ROTOR_BEARING_LINEAR)
            continue;
        double L[2];
        system_linear_bearing_load(sys, b, rotor_integrator_x(it), rotor_integrator_v(it), L);
        rotor_bearing_stats *st = &out->bearing[b];
        st->mean[0] += L[0];
        st->mean[1] += L[1];
        st->max = fmax(st->max, hypot(L[0], L[1]));
    }
}

/* The squeeze-film dampers at recorded sample i (docs/supports.md): the
 * eccentricity ratio, and whether the short-bearing film's lowest pressure
 * is below -p_cav (it would cavitate). */
static void record_sfd(const rotor_integrator *it, const rotor_model *md, long i,
                       rotor_response *out)
{
    const double *x = rotor_integrator_x(it), *v = rotor_integrator_v(it);
    for (int c = 0; c < integrator_conn_count(it); c++) {
        const rotor_conn *ch = integrator_conn(it, c);
        if (ch->kind != &conn_kind_sfd)
            continue;
        const rotor_sfd *d = &md->bearings[ch->index].sfd;
        double z[2], zd[2];
        conn_relative(ch, x, z);
        conn_difference(ch, v, zd);
        double eps = sqrt(z[0] * z[0] + z[1] * z[1]) / d->c;
        rotor_sfd_stats *st = &out->sfd[ch->index];
        st->eps[i] = eps;
        st->eps_max = fmax(st->eps_max, eps);
        st->eps_mean += eps;
        if (conn_sfd_min_pressure(d->c, d->L, d->mu, z, zd) < -d->p_cav)
            st->cavitated_fraction += 1;
    }
}

/* A record buffer of n doubles, not zeroed: every sample is written before
 * it is read (readers stop at n_samples and n_poincare), and a record the
 * auto protocol ends early then touches only the pages it wrote.  calloc
 * would clear all of it: a sweep point that records 8 of its 128
 * revolutions paid ~128 page faults for two 256 KB arrays that glibc had
 * trimmed off the heap after the point before (12% of a rub-free auto
 * bifurcation). */
static double *record_alloc(long n)
{
    return malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
}

rotor_status rotor_response_run(const rotor_system *sys, const rotor_run *run,
                                const rotor_state *init, rotor_response *out,
                                const volatile int *cancel, rotor_progress_fn progress,
                                void *progress_ctx, rotor_error *err)
{
    return response_run_observed(sys, run, init, out, cancel, progress, progress_ctx, NULL, err);
}

rotor_status response_run_observed(const rotor_system *sys, const rotor_run *run,
                                   const rotor_state *init, rotor_response *out,
                                   const volatile int *cancel, rotor_progress_fn progress,
                                   void *progress_ctx, const response_observer *obs,
                                   rotor_error *err)
{
    memset(out, 0, sizeof *out);
    if (err)
        memset(err, 0, sizeof *err);
    const rotor_solver *sv = &run->solver;
    int n = sys->n;
    if (run->n_out < 0 || run->n_out > ROTOR_MAX_OUTPUT_NODES)
        return rotor_fail(err, ROTOR_EINVAL, "rotor_response_run", "too many output nodes");
    for (int o = 0; o < run->n_out; o++)
        if (run->out_dof[o] < 0 || run->out_dof[o] + 1 >= n)
            return rotor_fail(err, ROTOR_EINVAL, "rotor_response_run", "output DOF out of range");

    rotor_integrator *it = NULL;
    steady_protocol *sp = NULL;
    integrator_snapshot *snap = NULL;
    double *xs = NULL, *vs = NULL;
    rotor_status st = rotor_integrator_create(sys, run, &it, err);
    if (st != ROTOR_OK)
        goto done;
    double angle0 = init ? init->angle : 0;
    int has_state = init && init->x && init->v;
    if ((st = rotor_integrator_reset(it, has_state ? init->x : NULL, has_state ? init->v : NULL,
                                     angle0, err)) != ROTOR_OK)
        goto done;

    long spr = sv->steps_per_rev;
    long rec0 = (long)sv->transient_revs * spr, total = rec0 + (long)sv->record_revs * spr;
    double dt = rotor_integrator_dt(it);
    out->dof = n;
    out->n_out = run->n_out;
    out->n_samples = (int)(total - rec0);
    out->dt = dt;
    out->t0 = rec0 * dt;
    out->n_poincare = sv->record_revs;
    out->poincare = record_alloc((long)sv->record_revs * n);
    out->x_end = dense_alloc(n, 1);
    out->v_end = dense_alloc(n, 1);
    if (!out->poincare || !out->x_end || !out->v_end) {
        st = rotor_fail(err, ROTOR_ENOMEM, "rotor_response_run", "out of memory");
        goto done;
    }
    for (int o = 0; o < run->n_out; o++) {
        out->x[o] = record_alloc(out->n_samples);
        out->y[o] = record_alloc(out->n_samples);
        if (!out->x[o] || !out->y[o]) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_response_run", "out of memory");
            goto done;
        }
    }
    for (int d = 0; d < sys->model.n_disks; d++)
        out->rub[d].active = sys->model.disks[d].rub_on;
    /* (ball bearings replaced by their static tangents have no contact
     * forces to record) */
    for (int b = 0; !run->section_only && b < sys->model.n_bearings; b++)
        out->bearing[b].active =
            !(run->linear_bearings && sys->model.bearings[b].type == ROTOR_BEARING_BALL);
    int n_sfd = 0;
    for (int c = 0; c < integrator_conn_count(it); c++) {
        const rotor_conn *ch = integrator_conn(it, c);
        if (ch->kind != &conn_kind_sfd)
            continue;
        rotor_sfd_stats *sf = &out->sfd[ch->index];
        sf->active = 1;
        sf->eps = record_alloc(out->n_samples);
        if (!sf->eps) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_response_run", "out of memory");
            goto done;
        }
        n_sfd++;
    }

    /* the auto protocol (core/steady.c): at each section it may end the
     * transient, restart it from an extrapolated state, or (section_only
     * runs) end a periodic record.  Not under an observer: the Lyapunov
     * exponents follow one unbroken trajectory over the fixed protocol's
     * windows (docs/model.md s13), so observed runs are fixed runs. */
    long sec = spr;
    long iter_before = 0;   /* Newton iterations of the integrator before its restarts */
    long k_saved = -1, iter_saved = 0, wasted = 0;   /* the undo's step; steps undone */
    if (sv->transient == ROTOR_TRANSIENT_AUTO && !obs) {
        rotor_forcing fo;
        rotor_forcing_of(sys, run, &fo);
        long q = fo.section_revs > 0 ? fo.section_revs : 1;
        sec = spr * q;
        sp = steady_create(sys, run, q);
        xs = dense_alloc(2 * n, 1);
        vs = dense_alloc(n, 1);
        snap = integrator_snapshot_alloc(it);
        if (!sp || !xs || !vs || !snap) {
            st = rotor_fail(err, ROTOR_ENOMEM, "rotor_response_run", "out of memory");
            goto done;
        }
    }
    long total_cap = total;
    const double *x = rotor_integrator_x(it);
    if (obs && (st = obs->on_state(obs->ctx, it, 0, err)) != ROTOR_OK)
        goto done;
    for (long k = 0; k <= total - 1; k++) {
        if (sp && k > 0 && k % sec == 0) {
            if (k < rec0) {
                steady_action a = steady_transient(sp, it, xs, vs);
                if (a == STEADY_JUMP) {
                    if (k_saved < 0) {
                        /* the undo: the fixed protocol's run as it stands here */
                        integrator_save(it, snap);
                        k_saved = k;
                        iter_saved = rotor_integrator_newton_iterations(it);
                    }
                    iter_before += rotor_integrator_newton_iterations(it);
                    if ((st = rotor_integrator_reset(it, xs, vs, rotor_integrator_angle(it),
                                                     err)) != ROTOR_OK)
                        goto done;
                } else if (a == STEADY_REVERT) {
                    iter_before += rotor_integrator_newton_iterations(it) - iter_saved;
                    wasted += k - k_saved;
                    integrator_restore(it, snap);
                    k = k_saved;
                } else if (a == STEADY_DONE) {
                    rec0 = k;
                    total = rec0 + (long)sv->record_revs * spr;
                }
            } else if (run->section_only && k > rec0 &&
                       steady_record(sp, x, rotor_integrator_v(it))) {
                total = k;
                break;
            }
        }
        if (sp)
            steady_observe(sp, it);
        if (k >= rec0) {
            long i = k - rec0;
            for (int o = 0; o < run->n_out; o++) {
                out->x[o][i] = x[run->out_dof[o]];
                out->y[o][i] = x[run->out_dof[o] + 1];
            }
            if (i % spr == 0)
                memcpy(out->poincare + (size_t)(i / spr) * n, x, (size_t)n * sizeof(double));
            record_rub(it, &sys->model, out);
            if (!run->section_only)
                record_bearings(it, sys, out);
            if (n_sfd)
                record_sfd(it, &sys->model, i, out);
        }
        if ((k & 4095) == 0 && k > 0) {
            /* the flag is set from another thread: an atomic read */
            if (cancel && __atomic_load_n(cancel, __ATOMIC_RELAXED)) {
                st = rotor_fail(err, ROTOR_ECANCELLED, "rotor_response_run", "cancelled");
                goto done;
            }
            if (progress)
                progress(progress_ctx, (double)k / total_cap);
        }
        if ((st = rotor_integrator_step(it, err)) != ROTOR_OK)
            goto done;
        if (obs && (st = obs->on_state(obs->ctx, it, k + 1, err)) != ROTOR_OK)
            goto done;
    }
    out->n_samples = (int)(total - rec0);
    out->t0 = rec0 * dt;
    out->n_poincare = (int)((total - rec0) / spr);
    out->transient_revs_run = rec0 / spr;
    out->record_revs_run = (total - rec0) / spr;
    if (sp) {
        out->steady_period = steady_period(sp);
        out->steady_jumps = steady_jumps(sp);
    }
    memcpy(out->x_end, x, (size_t)n * sizeof(double));
    memcpy(out->v_end, rotor_integrator_v(it), (size_t)n * sizeof(double));
    out->angle_end = angle0 + run->speed * total * dt;
    for (int d = 0; d < sys->model.n_disks; d++)
        if (out->rub[d].active)
            out->rub[d].contact_fraction /= out->n_samples;
    for (int b = 0; b < ROTOR_MAX_BEARINGS; b++)
        if (out->bearing[b].active) {
            out->bearing[b].mean[0] /= out->n_samples;
            out->bearing[b].mean[1] /= out->n_samples;
        }
    for (int b = 0; b < ROTOR_MAX_BEARINGS; b++)
        if (out->sfd[b].active) {
            out->sfd[b].eps_mean /= out->n_samples;
            out->sfd[b].cavitated_fraction /= out->n_samples;
        }
    out->steps = total + wasted;
    out->newton_iterations = iter_before + rotor_integrator_newton_iterations(it);
    if (progress)
        progress(progress_ctx, 1);
done:
    if (st != ROTOR_OK) {
        if (err && err->speed == 0)
            err->speed = run->speed;
        rotor_response_free(out);
    }
    steady_free(sp);
    integrator_snapshot_free(snap);
    free(xs);
    free(vs);
    rotor_integrator_free(&it);
    return st;
}
