/* api/task_io.c - a sweep task's result as bytes and back (api/task_io.h).
 *
 * Layout (all integers int64 little-endian, all doubles their binary64 bit
 * pattern as uint64 little-endian, strings as a length then the bytes):
 *   "RTK5" | request hash (64 hex) | analysis | task | status
 *   | error: code, where, msg, field, t, speed, whirl
 *   | n_poincare, poincare[], regime, period, p2p, section_revs, forcing_periodic,
 *     contact_fraction, max_normal_force
 *   | n_bins, amp[], bin_order
 *   | n_modes, modes[] (freq, zeta, whirl), n_vecs, vecs[]
 *   | steps, newton_iterations
 *   | n_lyapunov, lyapunov[], lyapunov_error[], regime_heuristic,
 *     period_heuristic, regime_by_lyapunov
 *   | n_sfd, sfd_eps_max[n_sfd]   (squeeze-film dampers)
 *   | transient_revs, record_revs, steady_jumps   (the time run's protocol,
 *                                    docs/model.md s9)
 *
 * The result slots belong to core's rotor_sweep, which hands them out
 * const (rotor_sweep_result); they are plain heap objects, so writing one
 * through a cast is defined behaviour.  Its arrays are malloc'd as core
 * itself does, so rotor_sweep_free() (or a re-run of the task) frees them.
 *
 * api/job.c makes the sweep with the first task that runs, and records
 * each task's end in job->task_done: an import needs one task of the job
 * to have run in this process first (the sweep exists), and marks its own
 * task done.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"
#include "api/task_io.h"

#define MAGIC "RTK5"   /* RTK4 had no transient protocol, RTK3 no dampers, RTK2 no Lyapunov exponents */
#define MAGIC_LEN 4
#define HASH_LEN 64
/* bounds a malformed blob cannot exceed (far above any real task) */
#define MAX_ARRAY 16777216

int api_job_task_portable(const api_job *job, int i)
{
    /* a continuation map's task is a row of cells: it stays where it runs */
    int rows = job->req.analysis == ROTOR_ANALYSIS_REGIME_MAP && job->req.continuation;
    return (job->req.analysis == ROTOR_ANALYSIS_BIFURCATION ||
            job->req.analysis == ROTOR_ANALYSIS_WATERFALL ||
            job->req.analysis == ROTOR_ANALYSIS_CAMPBELL ||
            job->req.analysis == ROTOR_ANALYSIS_REGIME_MAP) &&
           !api_job_is_sequential(job) && !rows &&
           i >= 0 && i < api_job_task_count(job);
}

/* ---- writing --------------------------------------------------------------- */

typedef struct wbuf {
    unsigned char *p;
    size_t n, cap;
    int oom;
} wbuf;

static void put_bytes(wbuf *w, const void *src, size_t n)
{
    if (w->oom)
        return;
    if (w->n + n > w->cap) {
        size_t cap = w->cap ? w->cap : 1024;
        while (cap < w->n + n)
            cap *= 2;
        unsigned char *p = realloc(w->p, cap);
        if (!p) {
            w->oom = 1;
            return;
        }
        w->p = p;
        w->cap = cap;
    }
    memcpy(w->p + w->n, src, n);
    w->n += n;
}

static void put_u64(wbuf *w, uint64_t v)
{
    unsigned char b[8];
    for (int k = 0; k < 8; k++)
        b[k] = (unsigned char)(v >> (8 * k));
    put_bytes(w, b, 8);
}

static void put_int(wbuf *w, long long v)
{
    put_u64(w, (uint64_t)v);
}

static void put_real(wbuf *w, double v)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    put_u64(w, bits);
}

static void put_reals(wbuf *w, const double *v, size_t n)
{
    for (size_t k = 0; k < n; k++)
        put_real(w, v[k]);
}

/* a NUL-terminated string held in a char[cap] */
static void put_str(wbuf *w, const char *s, size_t cap)
{
    size_t n = strnlen(s, cap);
    put_int(w, (long long)n);
    put_bytes(w, s, n);
}

api_status api_job_task_export(const api_job *job, int i, char **blob, size_t *len)
{
    *blob = NULL;
    *len = 0;
    if (!api_job_task_portable(job, i) || !job->sweep)
        return API_EINVALID;
    const rotor_point_result *r = rotor_sweep_result(job->sweep, i);
    int dof = rotor_system_dof(rotor_sweep_system(job->sweep));
    size_t n_vecs = r->vecs ? (size_t)r->n_modes * 2 * (size_t)dof : 0;
    wbuf w = {0};
    put_bytes(&w, MAGIC, MAGIC_LEN);
    put_bytes(&w, job->hash, HASH_LEN);
    put_int(&w, job->req.analysis);
    put_int(&w, i);
    put_int(&w, r->status);
    put_int(&w, r->error.code);
    put_str(&w, r->error.where, sizeof r->error.where);
    put_str(&w, r->error.msg, sizeof r->error.msg);
    put_str(&w, r->error.field, sizeof r->error.field);
    put_real(&w, r->error.t);
    put_real(&w, r->error.speed);
    put_str(&w, r->error.whirl, sizeof r->error.whirl);
    put_int(&w, r->poincare ? r->n_poincare : 0);
    if (r->poincare)
        put_reals(&w, r->poincare, (size_t)r->n_poincare);
    put_int(&w, r->regime);
    put_int(&w, r->period);
    put_real(&w, r->p2p);
    put_int(&w, r->section_revs);
    put_int(&w, r->forcing_periodic);
    put_real(&w, r->contact_fraction);
    put_real(&w, r->max_normal_force);
    put_int(&w, r->amp ? r->n_bins : 0);
    if (r->amp)
        put_reals(&w, r->amp, (size_t)r->n_bins);
    put_real(&w, r->bin_order);
    put_int(&w, r->modes ? r->n_modes : 0);
    for (int k = 0; r->modes && k < r->n_modes; k++) {
        put_real(&w, r->modes[k].freq);
        put_real(&w, r->modes[k].zeta);
        put_real(&w, r->modes[k].whirl);
    }
    put_int(&w, (long long)n_vecs);
    if (n_vecs)
        put_reals(&w, r->vecs, n_vecs);
    put_int(&w, r->steps);
    put_int(&w, r->newton_iterations);
    put_int(&w, r->lyapunov ? r->n_lyapunov : 0);
    if (r->lyapunov) {
        put_reals(&w, r->lyapunov, (size_t)r->n_lyapunov);
        put_reals(&w, r->lyapunov_error, (size_t)r->n_lyapunov);
    }
    put_int(&w, r->regime_heuristic);
    put_int(&w, r->period_heuristic);
    put_int(&w, r->regime_by_lyapunov);
    int n_sfd = rotor_system_model(rotor_sweep_system(job->sweep))->n_bearings;
    put_int(&w, n_sfd);
    put_reals(&w, r->sfd_eps_max, (size_t)n_sfd);
    put_int(&w, r->transient_revs);
    put_int(&w, r->record_revs);
    put_int(&w, r->steady_jumps);
    if (w.oom) {
        free(w.p);
        return API_ENOMEM;
    }
    *blob = (char *)w.p;
    *len = w.n;
    return API_OK;
}

/* ---- reading --------------------------------------------------------------- */

typedef struct rbuf {
    const unsigned char *p;
    size_t n, at;
    int bad;
} rbuf;

static const unsigned char *take(rbuf *r, size_t n)
{
    if (r->bad || r->n - r->at < n) {
        r->bad = 1;
        return NULL;
    }
    const unsigned char *p = r->p + r->at;
    r->at += n;
    return p;
}

static uint64_t get_u64(rbuf *r)
{
    const unsigned char *b = take(r, 8);
    uint64_t v = 0;
    for (int k = 0; b && k < 8; k++)
        v |= (uint64_t)b[k] << (8 * k);
    return v;
}

static long long get_int(rbuf *r)
{
    uint64_t u = get_u64(r);
    long long v;
    memcpy(&v, &u, sizeof v);   /* two's complement back from the bits */
    return v;
}

/* an int in [lo, hi] */
static int get_bounded(rbuf *r, long long lo, long long hi)
{
    long long v = get_int(r);
    if (v < lo || v > hi) {
        r->bad = 1;
        return 0;
    }
    return (int)v;
}

static double get_real(rbuf *r)
{
    uint64_t bits = get_u64(r);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

static void get_str(rbuf *r, char *dst, size_t cap)
{
    int n = get_bounded(r, 0, (long long)cap - 1);
    const unsigned char *s = take(r, (size_t)n);
    memset(dst, 0, cap);
    if (s)
        memcpy(dst, s, (size_t)n);
}

/* n doubles into a new array (NULL for n = 0); sets bad or *oom */
static double *get_reals(rbuf *r, size_t n, int *oom)
{
    if (r->bad || n == 0)
        return NULL;
    if ((r->n - r->at) / 8 < n) {
        r->bad = 1;
        return NULL;
    }
    double *v = malloc(sizeof(double) * n);
    if (!v) {
        *oom = 1;
        return NULL;
    }
    for (size_t k = 0; k < n; k++)
        v[k] = get_real(r);
    return v;
}

static void slot_release(rotor_point_result *s)
{
    free(s->lyapunov);
    free(s->lyapunov_error);
    free(s->poincare);
    free(s->amp);
    free(s->modes);
    free(s->vecs);
    if (s->op)   /* a Campbell point's operating point is not carried: solved again */
        free(s->op->x);
    free(s->op);
}

api_status api_job_task_import(api_job *job, int i, const char *blob, size_t len)
{
    if (!api_job_task_portable(job, i) || !job->sweep || !blob)
        return API_EINVALID;
    rbuf r = {(const unsigned char *)blob, len, 0, 0};
    rotor_point_result t;
    memset(&t, 0, sizeof t);
    int oom = 0;
    const unsigned char *magic = take(&r, MAGIC_LEN);
    const unsigned char *hash = take(&r, HASH_LEN);
    if (!magic || memcmp(magic, MAGIC, MAGIC_LEN) != 0 || !hash ||
        memcmp(hash, job->hash, HASH_LEN) != 0)
        return API_EINVALID;
    if (get_int(&r) != (long long)job->req.analysis || get_int(&r) != i)
        return API_EINVALID;
    t.status = (rotor_status)get_bounded(&r, ROTOR_OK, ROTOR_ECANCELLED);
    t.error.code = (rotor_status)get_bounded(&r, ROTOR_OK, ROTOR_ECANCELLED);
    get_str(&r, t.error.where, sizeof t.error.where);
    get_str(&r, t.error.msg, sizeof t.error.msg);
    get_str(&r, t.error.field, sizeof t.error.field);
    t.error.t = get_real(&r);
    t.error.speed = get_real(&r);
    get_str(&r, t.error.whirl, sizeof t.error.whirl);
    t.n_poincare = get_bounded(&r, 0, MAX_ARRAY);
    t.poincare = get_reals(&r, (size_t)t.n_poincare, &oom);
    t.regime = (rotor_regime)get_bounded(&r, ROTOR_REGIME_PERIOD_1,
                                         ROTOR_REGIME_QUASI_PERIODIC_FORCED);
    t.period = get_bounded(&r, 0, MAX_ARRAY);
    t.p2p = get_real(&r);
    t.section_revs = get_bounded(&r, 0, 1 << 30);
    t.forcing_periodic = get_bounded(&r, 0, 1);
    t.contact_fraction = get_real(&r);
    t.max_normal_force = get_real(&r);
    t.n_bins = get_bounded(&r, 0, MAX_ARRAY);
    t.amp = get_reals(&r, (size_t)t.n_bins, &oom);
    t.bin_order = get_real(&r);
    t.n_modes = get_bounded(&r, 0, 64);
    if (t.n_modes > 0 && !r.bad && !oom) {
        t.modes = malloc(sizeof *t.modes * (size_t)t.n_modes);
        if (!t.modes)
            oom = 1;
        for (int k = 0; t.modes && k < t.n_modes; k++) {
            t.modes[k].freq = get_real(&r);
            t.modes[k].zeta = get_real(&r);
            t.modes[k].whirl = get_real(&r);
        }
    }
    int dof = rotor_system_dof(rotor_sweep_system(job->sweep));
    long long n_vecs = get_int(&r);
    if (n_vecs != 0 && n_vecs != (long long)t.n_modes * 2 * dof)
        r.bad = 1;
    t.vecs = get_reals(&r, (size_t)(r.bad ? 0 : n_vecs), &oom);
    t.steps = (long)get_int(&r);
    t.newton_iterations = (long)get_int(&r);
    t.n_lyapunov = get_bounded(&r, 0, 1 << 16);
    t.lyapunov = get_reals(&r, (size_t)t.n_lyapunov, &oom);
    t.lyapunov_error = get_reals(&r, (size_t)t.n_lyapunov, &oom);
    t.regime_heuristic = (rotor_regime)get_bounded(&r, ROTOR_REGIME_PERIOD_1,
                                                   ROTOR_REGIME_QUASI_PERIODIC_FORCED);
    t.period_heuristic = get_bounded(&r, 0, MAX_ARRAY);
    t.regime_by_lyapunov = get_bounded(&r, 0, 1);
    int n_sfd = get_bounded(&r, 0, ROTOR_MAX_BEARINGS);
    for (int k = 0; k < n_sfd && !r.bad; k++)
        t.sfd_eps_max[k] = get_real(&r);
    t.transient_revs = (long)get_int(&r);
    t.record_revs = (long)get_int(&r);
    t.steady_jumps = (int)get_bounded(&r, 0, 1000000);
    if (t.transient_revs < 0 || t.record_revs < 0)
        r.bad = 1;
    if (t.steps < 0 || t.newton_iterations < 0 || r.at != r.n)
        r.bad = 1;
    if (r.bad || oom) {
        slot_release(&t);
        return oom && !r.bad ? API_ENOMEM : API_EINVALID;
    }
    /* the slot is a non-const heap object of the sweep (see the top) */
    rotor_point_result *slot = (rotor_point_result *)rotor_sweep_result(job->sweep, i);
    slot_release(slot);
    *slot = t;
    job->task_done[i] = 1;
    return API_OK;
}
