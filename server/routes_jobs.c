/* server/routes_jobs.c - /v1/jobs: submit, list, status (ETag, long
 * poll), result, cancel. */
#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "server/http.h"
#include "server/log.h"

#define WAIT_MAX_S 60
#define RETRY_AFTER_ACTIVE_S 1
#define RETRY_AFTER_BUSY_S 5

/* The job as clients see it: the store row with the in-memory state of an
 * active job on top.  Returns STORE_OK, STORE_NOTFOUND or STORE_ERROR. */
static int job_view(srv_app *app, const char *id, srv_job_view *v, unsigned *version)
{
    int rc = store_get(app->st, id, v);
    if (rc != STORE_OK)
        return rc;
    *version = 0;
    queue_overlay(app->q, id, v, version);
    return STORE_OK;
}

static enum MHD_Result reply_view_error(srv_req *r, int rc)
{
    if (rc == STORE_NOTFOUND)
        return srv_reply_problem(r, 404, "no such job");
    return srv_reply_problem(r, 500, "the job store failed");
}

/* The job of the request's {id} with the queue's live state: 1, or 0 with
 * the request answered (404, or 500 when the store fails). */
static int request_job(srv_req *r, srv_job_view *v, unsigned *version, enum MHD_Result *answered)
{
    if (!r->id_ok) {
        *answered = srv_reply_problem(r, 404, "no such job");
        return 0;
    }
    int rc = job_view(r->app, r->id, v, version);
    if (rc == STORE_OK && !srv_req_owns(r, v->owner)) {
        srv_job_view_clear(v);   /* another token's job: as if there were none */
        rc = STORE_NOTFOUND;
    }
    if (rc != STORE_OK) {
        *answered = reply_view_error(r, rc);
        return 0;
    }
    return 1;
}

/* A successful job whose result file is damaged or gone runs again under
 * its id (docs/operations.md "Data directory").  1 when it is queued. */
static int rerun_damaged(srv_app *app, const char *id)
{
    char *text = NULL, *problem = NULL;
    api_job *job = NULL;
    srv_job_view v;
    int queued = 0;
    if (store_request_text(app->st, id, &text) != STORE_OK ||
        api_job_create(text, strlen(text), &job, &problem) != API_OK)
        goto done;
    if (queue_reserve(app->q) != QUEUE_OK)
        goto done;
    if (store_rerun(app->st, id) <= 0 || store_get(app->st, id, &v) != STORE_OK) {
        queue_unreserve(app->q);
        srv_job_view_clear(&v);
        goto done;
    }
    srv_log(SRV_LOG_WARN, "job %s: its result file is damaged or missing; running it again", id);
    queued = queue_add(app->q, &v, job, 1) == 0;
    job = NULL;
    srv_job_view_clear(&v);
done:
    api_job_free(job);
    free(problem);
    free(text);
    return queued;
}

/* The verified result file of a successful job, streamed (fd closed and the
 * download slot given back when the response is destroyed). */
typedef struct result_stream {
    srv_app *app;
    int fd;
} result_stream;

static ssize_t result_read(void *cls, uint64_t pos, char *buf, size_t max)
{
    result_stream *rs = cls;
    ssize_t n;
    do
        n = pread(rs->fd, buf, max, (off_t)pos);
    while (n < 0 && errno == EINTR);
    if (n == 0)
        return MHD_CONTENT_READER_END_OF_STREAM;
    return n < 0 ? MHD_CONTENT_READER_END_WITH_ERROR : n;
}

static void result_free(void *cls)
{
    result_stream *rs = cls;
    close(rs->fd);
    rs->app->result_fds--;
    free(rs);
}

/* Opens the verified result file of v (store_open_result); on failure
 * answers the request (409 and a rerun for a damaged or missing result,
 * 503 when out of descriptors) and returns -1 with *ret set. */
static int open_result(srv_req *r, const srv_job_view *v, enum MHD_Result *ret)
{
    srv_app *app = r->app;
    int fd = store_open_result(app->st, v);
    if (fd >= 0)
        return fd;
    if ((fd == -ENOENT || fd == -EBADMSG) && rerun_damaged(app, v->id))
        *ret = srv_reply_busy(r, 409, RETRY_AFTER_ACTIVE_S, "the result document was "
                              "damaged or missing; the job runs again");
    else if (fd == -EMFILE || fd == -ENFILE || fd == -ENOMEM)
        *ret = srv_reply_busy(r, 503, RETRY_AFTER_ACTIVE_S, "out of descriptors or "
                              "memory; retry shortly");
    else
        *ret = srv_reply_problem(r, 500, "the result document is damaged or missing");
    return -1;
}

static enum MHD_Result reply_result_file(srv_req *r, const srv_job_view *v)
{
    srv_app *app = r->app;
    if (app->result_fds++ >= app->result_fds_max) {
        app->result_fds--;
        return srv_reply_busy(r, 503, RETRY_AFTER_ACTIVE_S, "too many result downloads at "
                              "once; retry shortly");
    }
    result_stream *rs = malloc(sizeof *rs);
    enum MHD_Result ret = MHD_NO;
    int fd = rs != NULL ? open_result(r, v, &ret)
                        : (ret = srv_reply_busy(r, 503, RETRY_AFTER_ACTIVE_S,
                                                "out of memory; retry shortly"), -1);
    if (fd < 0) {
        free(rs);
        app->result_fds--;
        return ret;
    }
    rs->app = app;
    rs->fd = fd;
    struct stat sb;
    uint64_t size = fstat(fd, &sb) == 0 ? (uint64_t)sb.st_size : MHD_SIZE_UNKNOWN;
    struct MHD_Response *resp =
        MHD_create_response_from_callback(size, 64 * 1024, result_read, rs, result_free);
    if (resp == NULL) {
        result_free(rs);
        return MHD_NO;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    return srv_reply_response(r, 200, resp);
}

/* 200/202 with the job document, Location, and Retry-After while active. */
static enum MHD_Result reply_job(srv_req *r, unsigned status, const srv_job_view *v,
                                 int cached, int location)
{
    char *body = srv_job_json(v, cached);
    if (body == NULL)
        return srv_reply_problem(r, 500, "out of memory");
    size_t len = strlen(body);
    char etag[24];
    srv_etag(body, len, etag, sizeof etag);
    struct MHD_Response *resp = srv_response_take(body, len, "application/json");
    if (resp == NULL)
        return MHD_NO;
    char href[64];
    snprintf(href, sizeof href, "/v1/jobs/%s", v->id);
    if (location)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_LOCATION, href);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
    if (srv_job_status_active(v->status))
        MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, "1");
    return srv_reply_response(r, status, resp);
}

static enum MHD_Result reply_job_by_id(srv_req *r, unsigned status, const char *id,
                                       int cached, int location)
{
    srv_job_view v;
    unsigned version;
    int rc = job_view(r->app, id, &v, &version);
    if (rc != STORE_OK)
        return reply_view_error(r, rc);
    enum MHD_Result ret = reply_job(r, status, &v, cached, location);
    srv_job_view_clear(&v);
    return ret;
}

static int idem_key_ok(const char *k)
{
    size_t n = strlen(k);
    if (n == 0 || n > 255)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!isprint((unsigned char)k[i]))
            return 0;
    return 1;
}

/* The owner's job with this idempotency key: answered (202 with it, or
 * 422 when the key was used for another request) and 1, else 0. */
static int answer_idem(srv_req *r, const char *idem, const char *hash, enum MHD_Result *ret)
{
    char id[SRV_ID_LEN + 1], other_hash[65];
    int rc = store_find_idem(r->app->st, r->who.name, idem, id, other_hash);
    if (rc == STORE_ERROR) {
        *ret = srv_reply_busy(r, 503, RETRY_AFTER_BUSY_S, "the job store failed; retry");
        return 1;
    }
    if (rc != STORE_OK)
        return 0;
    if (strcmp(other_hash, hash) != 0)
        *ret = srv_reply_problem(r, 422, "Idempotency-Key was used for another request");
    else
        *ret = reply_job_by_id(r, 202, id, 0, 1);
    return 1;
}

/* The owner's accepted or running job of the same request: joined (202
 * with its id) and 1, else 0. */
static int answer_active(srv_req *r, const char *hash, enum MHD_Result *ret)
{
    char id[SRV_ID_LEN + 1];
    if (store_find_active(r->app->st, r->who.name, hash, id) != STORE_OK)
        return 0;
    *ret = reply_job_by_id(r, 202, id, 0, 1);
    return 1;
}

/* A successful job of the same request: the caller's own (200 cached), or
 * another token's shared as a new job of the caller's own; a damaged one
 * runs again (202).  1 when answered. */
static int answer_cached(srv_req *r, api_job *job, const store_new_job *nj,
                         enum MHD_Result *ret)
{
    srv_app *app = r->app;
    char id[SRV_ID_LEN + 1];
    srv_job_view v;
    if (store_find_cached(app->st, r->who.name, api_job_hash(job), id) != STORE_OK ||
        store_get(app->st, id, &v) != STORE_OK)
        return 0;
    int fd = store_open_result(app->st, &v);
    if (fd < 0) {
        int mine = srv_req_owns(r, v.owner);
        srv_job_view_clear(&v);
        if ((fd == -ENOENT || fd == -EBADMSG) && rerun_damaged(app, id)) {
            if (!mine)
                return 0;   /* it runs again; the caller gets a job of its own */
            *ret = reply_job_by_id(r, 202, id, 0, 1);
            return 1;
        }
        return 0;
    }
    close(fd);
    if (strcmp(v.owner, r->who.name) == 0) {
        srv_job_view_clear(&v);
        *ret = reply_job_by_id(r, 200, id, 1, 0);
        return 1;
    }
    char new_id[SRV_ID_LEN + 1];
    int shared = srv_random_id(new_id) == 0 &&
                 store_share(app->st, &v, new_id, r->who.name, nj, srv_now_ms()) == STORE_OK;
    srv_job_view_clear(&v);
    if (!shared)
        return 0;
    *ret = reply_job_by_id(r, 200, new_id, 1, 0);
    return 1;
}

enum MHD_Result srv_route_jobs_post(srv_req *r)
{
    srv_app *app = r->app;
    enum MHD_Result ret;
    char *params = NULL;
    if (srv_app_draining(app))
        return srv_reply_busy(r, 503, RETRY_AFTER_BUSY_S, "the daemon is shutting down");
    if (!store_writable(app->st))
        return srv_reply_busy(r, 503, RETRY_AFTER_BUSY_S, "the job store cannot take writes "
                              "now (disk full or read-only); retry later");
    const char *idem = srv_header(r, "Idempotency-Key");
    if (idem != NULL && !idem_key_ok(idem))
        return srv_reply_problem(r, 400, "Idempotency-Key must be 1..255 printable characters");
    api_job *job = srv_job_from_body(r, &ret);
    if (job == NULL)
        return ret;
    const char *hash = api_job_hash(job);
    srv_job_view v;
    memset(&v, 0, sizeof v);
    v.status = SRV_JOB_ACCEPTED;
    v.created_ms = srv_now_ms();
    snprintf(v.request_hash, sizeof v.request_hash, "%s", hash);
    snprintf(v.analysis, sizeof v.analysis, "%s", api_job_analysis(job));
    snprintf(v.owner, sizeof v.owner, "%s", r->who.name);
    params = srv_job_params(api_job_canonical(job), api_job_preset(job));
    store_new_job nj = {.created_ms = v.created_ms, .analysis = v.analysis,
                        .request = api_job_canonical(job), .request_hash = hash,
                        .owner = r->who.name, .idem_key = idem, .name = api_job_name(job),
                        .tags = api_job_tags_json(job), .params = params};
    if ((idem != NULL && answer_idem(r, idem, hash, &ret)) || answer_active(r, hash, &ret) ||
        answer_cached(r, job, &nj, &ret))
        goto done;
    int q = queue_reserve(app->q);
    if (q != QUEUE_OK) {
        if (q == QUEUE_DRAINING)
            ret = srv_reply_busy(r, 503, RETRY_AFTER_BUSY_S, "the daemon is shutting down");
        else
            ret = srv_reply_busy(r, 429, RETRY_AFTER_BUSY_S, "the job queue is full");
        goto done;
    }
    if (srv_random_id(v.id) != 0) {
        queue_unreserve(app->q);
        ret = srv_reply_problem(r, 500, "no randomness for a job id");
        goto done;
    }
    nj.id = v.id;
    int rc = store_insert(app->st, &nj, &v.seq);
    if (rc != STORE_OK) {
        queue_unreserve(app->q);
        /* lost a race: the same key, or the same request, committed first
         * (the unique indexes of store.c decide, not our earlier look) */
        if (rc == STORE_EXISTS && ((idem != NULL && answer_idem(r, idem, hash, &ret)) ||
                                   answer_active(r, hash, &ret)))
            goto done;
        ret = srv_reply_busy(r, 503, RETRY_AFTER_BUSY_S, "the job store cannot take writes "
                             "now; retry later");
        goto done;
    }
    /* the labels for the answer, copied while the job is ours */
    v.name = nj.name != NULL ? strdup(nj.name) : NULL;
    v.tags = nj.tags != NULL ? strdup(nj.tags) : NULL;
    /* Durable now (synchronous=FULL): only then is the job announced. */
    if (queue_add(app->q, &v, job, 1) != 0) {
        job = NULL;
        store_dismiss(app->st, v.id, srv_now_ms());
        srv_job_view_clear(&v);
        ret = srv_reply_problem(r, 500, "out of memory");
        goto done;
    }
    job = NULL;
    srv_log(SRV_LOG_DEBUG, "job %s accepted (%s)", v.id, v.analysis);
    v.params = params;
    params = NULL;
    ret = reply_job(r, 202, &v, 0, 1);
    srv_job_view_clear(&v);
done:
    api_job_free(job);
    free(params);
    return ret;
}

static int parse_int(const char *s, long lo, long hi, long *out)
{
    if (s == NULL || *s == '\0')
        return -1;
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno != 0 || *end != '\0' || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

/* If-None-Match: "*" or a comma-separated list of (possibly weak) tags. */
static int etag_listed(const char *inm, const char *etag)
{
    size_t n = strlen(etag);
    const char *p = inm;
    while (*p != '\0') {
        while (*p == ' ' || *p == ',')
            p++;
        if (strncmp(p, "W/", 2) == 0)
            p += 2;
        size_t len = strcspn(p, ",");
        while (len > 0 && p[len - 1] == ' ')
            len--;
        if ((len == 1 && *p == '*') || (len == n && strncmp(p, etag, n) == 0))
            return 1;
        p += strcspn(p, ",");
    }
    return 0;
}

enum MHD_Result srv_route_job_get(srv_req *r)
{
    srv_app *app = r->app;
    srv_job_view v;
    unsigned version;
    enum MHD_Result answered;
    if (!request_job(r, &v, &version, &answered))
        return answered;
    char *body = srv_job_json(&v, 0);
    if (body == NULL) {
        srv_job_view_clear(&v);
        return srv_reply_problem(r, 500, "out of memory");
    }
    size_t len = strlen(body);
    char etag[24];
    srv_etag(body, len, etag, sizeof etag);
    const char *inm = srv_header(r, MHD_HTTP_HEADER_IF_NONE_MATCH);
    int unchanged = inm != NULL && etag_listed(inm, etag);
    if (r->phase == 0) {
        long wait_s = 0;
        const char *w = srv_query(r, "wait");
        if (w != NULL && parse_int(w, 0, 1000000, &wait_s) != 0) {
            free(body);
            srv_job_view_clear(&v);
            return srv_reply_problem(r, 400, "wait must be a whole number of seconds");
        }
        if (wait_s > WAIT_MAX_S)
            wait_s = WAIT_MAX_S;
        /* Long poll: wait for a change of what the client has (its ETag)
         * or, without If-None-Match, of what it would get now. */
        if (wait_s > 0 && (inm == NULL || unchanged)) {
            r->phase = 1;
            r->deadline_mono_ms = srv_mono_ms() + wait_s * 1000;
            if (queue_wait(app->q, r->id, version, r->deadline_mono_ms, r->conn)) {
                free(body);
                srv_job_view_clear(&v);
                return MHD_YES;   /* resumed on a change or at the deadline */
            }
        }
    }
    struct MHD_Response *resp;
    unsigned status = 200;
    if (unchanged) {
        free(body);
        resp = MHD_create_response_from_buffer(0, NULL, MHD_RESPMEM_PERSISTENT);
        status = 304;
    } else {
        resp = srv_response_take(body, len, "application/json");
    }
    if (resp == NULL) {
        srv_job_view_clear(&v);
        return MHD_NO;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
    if (srv_job_status_active(v.status))
        MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, "1");
    srv_job_view_clear(&v);
    return srv_reply_response(r, status, resp);
}

/* ?format=csv (or json), else Accept naming text/csv: 1 CSV, 0 JSON, -1
 * an unknown format. */
static int wants_csv(srv_req *r)
{
    const char *f = srv_query(r, "format");
    if (f != NULL)
        return strcmp(f, "csv") == 0 ? 1 : strcmp(f, "json") == 0 ? 0 : -1;
    const char *accept = srv_header(r, MHD_HTTP_HEADER_ACCEPT);
    return accept != NULL && strstr(accept, "text/csv") != NULL;
}

/* The stored result, verified, as CSV (api_result_csv; ?table= picks the
 * table). */
static enum MHD_Result reply_result_csv(srv_req *r, const srv_job_view *v)
{
    enum MHD_Result ret;
    int fd = open_result(r, v, &ret);
    if (fd < 0)
        return ret;
    char *text = NULL, *problem = NULL;
    size_t len = 0;
    int rc = srv_read_fd(fd, &text, &len);
    close(fd);
    if (rc != 0)
        return srv_reply_busy(r, 503, RETRY_AFTER_ACTIVE_S, "out of memory; retry shortly");
    char *csv = api_result_csv(text, len, srv_query(r, "table"), &problem);
    free(text);
    if (csv == NULL)
        return problem ? srv_reply_problem_text(r, 400, problem)
                       : srv_reply_problem(r, 500, "out of memory");
    struct MHD_Response *resp = srv_response_take(csv, strlen(csv), "text/csv; charset=utf-8");
    if (resp == NULL)
        return MHD_NO;
    MHD_add_response_header(resp, MHD_HTTP_HEADER_VARY, "Accept");
    return srv_reply_response(r, 200, resp);
}

enum MHD_Result srv_route_job_result(srv_req *r)
{
    srv_job_view v;
    unsigned version;
    enum MHD_Result answered;
    if (!request_job(r, &v, &version, &answered))
        return answered;
    enum MHD_Result ret;
    int csv = wants_csv(r);
    if (csv < 0) {
        ret = srv_reply_problem(r, 400, "format must be json or csv");
    } else if (srv_job_status_active(v.status)) {
        ret = srv_reply_busy(r, 409, RETRY_AFTER_ACTIVE_S, "the job has not finished yet");
    } else if (v.status == SRV_JOB_DISMISSED) {
        ret = srv_reply_problem(r, 404, "the job was dismissed");
    } else if (v.status == SRV_JOB_FAILED) {
        int status = 500;
        json_t *p = v.error ? json_loads(v.error, 0, NULL) : NULL;
        json_t *s = json_object_get(p, "status");
        if (json_is_integer(s) && json_integer_value(s) >= 400 && json_integer_value(s) < 600)
            status = (int)json_integer_value(s);
        json_decref(p);
        char *text = v.error;
        v.error = NULL;
        ret = srv_reply_problem_text(r, (unsigned)status, text);
    } else if (csv) {
        ret = reply_result_csv(r, &v);
    } else {
        ret = reply_result_file(r, &v);
    }
    srv_job_view_clear(&v);
    return ret;
}

enum MHD_Result srv_route_job_delete(srv_req *r)
{
    srv_app *app = r->app;
    if (!r->id_ok)
        return srv_reply_problem(r, 404, "no such job");
    srv_job_view v;
    int rc = store_get(app->st, r->id, &v);
    if (rc == STORE_OK && !srv_req_owns(r, v.owner))
        rc = STORE_NOTFOUND;
    srv_job_view_clear(&v);
    if (rc != STORE_OK)
        return reply_view_error(r, rc);
    queue_dismiss(app->q, r->id);   /* running tasks see the cancel flag */
    rc = store_dismiss(app->st, r->id, srv_now_ms());
    if (rc < 0)
        return srv_reply_busy(r, 503, RETRY_AFTER_BUSY_S, "the job store cannot be written");
    /* always: a worker may have written the result since the row was read
     * (it removes the file itself when it finds the job dismissed) */
    store_remove_result(app->st, r->id);
    return reply_job_by_id(r, 200, r->id, 0, 0);
}

typedef struct list_ctx {
    srv_app *app;
    json_t *jobs;
    int64_t last_seq;
} list_ctx;

static int list_one(void *ctx, const srv_job_view *row)
{
    list_ctx *lc = ctx;
    srv_job_view v = *row;   /* borrowed texts: the store frees them */
    queue_overlay(lc->app->q, v.id, &v, NULL);
    json_t *o = srv_job_json_object(&v);
    lc->last_seq = row->seq;
    return o != NULL ? json_array_append_new(lc->jobs, o) : -1;
}

static const char *const LIST_PARAMS[] = {"status", "limit", "after", "analysis", "tag",
                                          "name", "id_prefix", NULL};

typedef struct param_check {
    const char *unknown;
} param_check;

static enum MHD_Result note_param(void *cls, enum MHD_ValueKind kind, const char *key,
                                  const char *value)
{
    param_check *pc = cls;
    (void)kind;
    (void)value;
    int known = 0;
    for (int i = 0; LIST_PARAMS[i] != NULL; i++)
        known |= strcmp(key, LIST_PARAMS[i]) == 0;
    if (!known && pc->unknown == NULL)
        pc->unknown = key;
    return MHD_YES;
}

enum MHD_Result srv_route_jobs_list(srv_req *r)
{
    srv_app *app = r->app;
    long limit = 20, after = 0;
    store_filter f = {.status = -1};
    param_check pc = {NULL};
    MHD_get_connection_values(r->conn, MHD_GET_ARGUMENT_KIND, note_param, &pc);
    if (pc.unknown != NULL) {
        char detail[160];
        snprintf(detail, sizeof detail, "unknown query parameter %.64s (known: status, limit, "
                 "after, analysis, tag, name, id_prefix)", pc.unknown);
        return srv_reply_problem(r, 400, detail);
    }
    const char *s = srv_query(r, "status");
    const char *l = srv_query(r, "limit");
    const char *a = srv_query(r, "after");
    if (s != NULL && (f.status = srv_job_status_parse(s)) < 0)
        return srv_reply_problem(r, 400, "status must be accepted, running, successful, "
                                         "failed or dismissed");
    if (l != NULL && parse_int(l, 1, 1000, &limit) != 0)
        return srv_reply_problem(r, 400, "limit must be 1..1000");
    /* The cursor is opaque to clients; it is the sequence number of the
     * last job of the previous page, prefixed so it is not mistaken for a
     * count. */
    if (a != NULL && (a[0] != 's' || parse_int(a + 1, 1, 0x7fffffffL, &after) != 0))
        return srv_reply_problem(r, 400, "after must be a cursor from a previous page");
    f.analysis = srv_query(r, "analysis");
    if (f.analysis != NULL && !api_analysis_known(f.analysis))
        return srv_reply_problem(r, 400, "analysis must be response, bifurcation, waterfall, "
                                         "campbell, regime_map, periodic, continuation, "
                                         "unbalance_response, critical_speed_map or "
                                         "frequency_response");
    f.tag = srv_query(r, "tag");
    f.name = srv_query(r, "name");
    f.id_prefix = srv_query(r, "id_prefix");
    if (f.id_prefix != NULL) {
        size_t n = strlen(f.id_prefix);
        if (n < 1 || n > SRV_ID_LEN || strspn(f.id_prefix, "0123456789abcdef") != n)
            return srv_reply_problem(r, 400, "id_prefix must be 1..32 lower-case hex digits");
    }
    if (!r->who.admin)
        f.owner = r->who.name;
    list_ctx lc = {app, json_array(), 0};
    int more = 0;
    if (lc.jobs == NULL)
        return srv_reply_problem(r, 500, "out of memory");
    if (store_list(app->st, &f, after, (int)limit, list_one, &lc, &more) != STORE_OK) {
        json_decref(lc.jobs);
        return srv_reply_problem(r, 500, "the job store failed");
    }
    json_t *doc = json_object();
    json_object_set_new(doc, "jobs", lc.jobs);
    if (more) {
        char cursor[32];
        snprintf(cursor, sizeof cursor, "s%lld", (long long)lc.last_seq);
        json_object_set_new(doc, "next", json_string(cursor));
    } else {
        json_object_set_new(doc, "next", json_null());
    }
    char *text = json_dumps(doc, JSON_COMPACT);
    json_decref(doc);
    return srv_reply_json(r, 200, text);
}
