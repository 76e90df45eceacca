/* tests/fake/fake_job.c - a fake engine behind api/job.h for rotord's
 * tests: tasks sleep instead of integrating, so queue, fairness, cancel
 * and restart behaviour can be tested without physics.
 *
 * Request: {"analysis": "response"|"bifurcation"|"waterfall"|"campbell",
 *           "fake": {"tasks": N (1..2000, default 1), "ms": per task
 *                    (0..60000, default 50), "sequential": bool,
 *                    "fail": bool, "pad": bytes of padding in the result
 *                    (0..16 MiB), "result_ms": time to build the result
 *                    (0..60000), "crash": bool (the task aborts the
 *                    daemon after its ms)},
 *           "name": string, "tags": [strings]}   (labels: not hashed, as
 *           in api/request.c) any other member: 400 with a pointer.
 * Result: {"schema": "rotor-result/1", "request": ..., "request_hash": ...,
 *          "fake": {"tasks": N, "order": [task indices in finishing order]},
 *          "stats": {"wall_s": ...}}.
 *
 * Thread safety: as api/job.h (tasks of one job on many threads).
 */
#include <jansson.h>
#include <openssl/sha.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api/job.h"

struct api_job {
    char *canonical;
    char hash[65];
    char analysis[32];
    int tasks, ms, sequential, fail, pad, result_ms, crash;
    char *name, *tags;
    pthread_mutex_t lock;
    int *order, norder;
};

char *api_problem(int status, const char *title, const char *detail)
{
    json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", "about:blank", "title", title,
                          "status", status, "detail", detail ? detail : "");
    char *t = o ? json_dumps(o, JSON_COMPACT) : NULL;
    json_decref(o);
    return t;
}

static char *invalid(json_t *errors)
{
    json_t *o = json_pack("{s:s, s:s, s:i, s:s, s:o}", "type",
                          "https://rotord.invalid/problems/invalid-request", "title",
                          "Invalid request", "status", 400, "detail",
                          "the request document is invalid", "errors", errors);
    char *t = o ? json_dumps(o, JSON_COMPACT) : NULL;
    json_decref(o);
    return t;
}

static void add_error(json_t *errors, const char *pointer, const char *message)
{
    json_array_append_new(errors, json_pack("{s:s, s:s}", "pointer", pointer, "message",
                                            message));
}

static int get_int(json_t *fake, const char *key, int lo, int hi, int def, json_t *errors)
{
    json_t *v = json_object_get(fake, key);
    char ptr[64];
    snprintf(ptr, sizeof ptr, "/fake/%s", key);
    if (v == NULL)
        return def;
    if (!json_is_integer(v) || json_integer_value(v) < lo || json_integer_value(v) > hi) {
        add_error(errors, ptr, "out of range");
        return def;
    }
    return (int)json_integer_value(v);
}

api_status api_job_create(const char *text, size_t len, api_job **out, char **problem)
{
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    json_t *errors = json_array();
    api_job *job = NULL;
    *out = NULL;
    *problem = NULL;
    if (root == NULL || !json_is_object(root)) {
        add_error(errors, "", root == NULL ? jerr.text : "must be an object");
        goto invalid;
    }
    const char *key;
    json_t *value;
    json_object_foreach(root, key, value) {
        if (strcmp(key, "analysis") != 0 && strcmp(key, "fake") != 0 &&
            strcmp(key, "name") != 0 && strcmp(key, "tags") != 0) {
            char ptr[300];
            snprintf(ptr, sizeof ptr, "/%s", key);
            add_error(errors, ptr, "unknown member");
        }
    }
    const char *analysis = json_string_value(json_object_get(root, "analysis"));
    if (analysis == NULL)
        add_error(errors, "/analysis", "required: response, bifurcation, waterfall or campbell");
    else if (strcmp(analysis, "response") && strcmp(analysis, "bifurcation") &&
             strcmp(analysis, "waterfall") && strcmp(analysis, "campbell"))
        add_error(errors, "/analysis", "must be response, bifurcation, waterfall or campbell");
    json_t *fake = json_object_get(root, "fake");
    if (fake != NULL && !json_is_object(fake))
        add_error(errors, "/fake", "must be an object");
    job = calloc(1, sizeof *job);
    if (job == NULL)
        goto nomem;
    pthread_mutex_init(&job->lock, NULL);
    job->tasks = get_int(fake, "tasks", 1, 2000, 1, errors);
    job->ms = get_int(fake, "ms", 0, 60000, 50, errors);
    job->sequential = json_is_true(json_object_get(fake, "sequential"));
    job->fail = json_is_true(json_object_get(fake, "fail"));
    job->crash = json_is_true(json_object_get(fake, "crash"));
    job->pad = get_int(fake, "pad", 0, 16 * 1024 * 1024, 0, errors);
    job->result_ms = get_int(fake, "result_ms", 0, 60000, 0, errors);
    json_t *name = json_object_get(root, "name"), *tags = json_object_get(root, "tags");
    if (name != NULL && (!json_is_string(name) || json_string_length(name) == 0 ||
                         json_string_length(name) > 128))
        add_error(errors, "/name", "must be 1..128 characters");
    if (tags != NULL && (!json_is_array(tags) || json_array_size(tags) > 16))
        add_error(errors, "/tags", "must be an array of at most 16 tags");
    for (size_t i = 0; json_is_array(tags) && i < json_array_size(tags); i++)
        if (!json_is_string(json_array_get(tags, i)))
            add_error(errors, "/tags", "must hold strings");
    if (json_array_size(errors) > 0)
        goto invalid;
    if (json_is_string(name))
        job->name = strdup(json_string_value(name));
    if (json_is_array(tags))
        job->tags = json_dumps(tags, JSON_COMPACT);
    json_object_del(root, "name");
    json_object_del(root, "tags");
    /* Normalise: defaults filled, as the real api does. */
    json_t *nf = json_pack("{s:i, s:i, s:b, s:b}", "tasks", job->tasks, "ms", job->ms,
                           "sequential", job->sequential, "fail", job->fail);
    if (job->pad > 0)
        json_object_set_new(nf, "pad", json_integer(job->pad));
    if (job->result_ms > 0)
        json_object_set_new(nf, "result_ms", json_integer(job->result_ms));
    if (job->crash)
        json_object_set_new(nf, "crash", json_true());
    json_object_set_new(root, "fake", nf);
    job->canonical = json_dumps(root, JSON_COMPACT | JSON_SORT_KEYS);
    job->order = calloc((size_t)job->tasks, sizeof *job->order);
    if (job->canonical == NULL || job->order == NULL)
        goto nomem;
    snprintf(job->analysis, sizeof job->analysis, "%s", analysis);
    unsigned char d[SHA256_DIGEST_LENGTH];
    SHA256((const unsigned char *)job->canonical, strlen(job->canonical), d);
    for (int i = 0; i < SHA256_DIGEST_LENGTH; i++)
        snprintf(job->hash + 2 * i, 3, "%02x", d[i]);
    json_decref(root);
    json_decref(errors);
    *out = job;
    return API_OK;
invalid:
    *problem = invalid(errors);
    errors = NULL;
    json_decref(root);
    api_job_free(job);
    return API_EINVALID;
nomem:
    json_decref(root);
    json_decref(errors);
    api_job_free(job);
    return API_ENOMEM;
}

void api_job_free(api_job *job)
{
    if (job == NULL)
        return;
    pthread_mutex_destroy(&job->lock);
    free(job->name);
    free(job->tags);
    free(job->canonical);
    free(job->order);
    free(job);
}

const char *api_engine_id(void) { return "fake-engine"; }
const char *api_job_canonical(const api_job *job) { return job->canonical; }
const char *api_job_hash(const api_job *job) { return job->hash; }
const char *api_job_analysis(const api_job *job) { return job->analysis; }
const char *api_job_name(const api_job *job) { return job->name; }
const char *api_job_tags_json(const api_job *job) { return job->tags; }
int api_job_task_count(const api_job *job) { return job->tasks; }
int api_job_is_sequential(const api_job *job) { return job->sequential; }

api_status api_job_run_task(api_job *job, int i, const volatile int *cancel,
                            api_progress_fn progress, void *ctx)
{
    const int step_ms = 10;
    int steps = job->ms / step_ms;
    for (int s = 0; s < steps; s++) {
        if (cancel != NULL && __atomic_load_n((const int *)cancel, __ATOMIC_ACQUIRE))
            return API_ECANCELLED;
        struct timespec ts = {0, step_ms * 1000000L};
        nanosleep(&ts, NULL);
        if (progress != NULL)
            progress(ctx, i, (double)(s + 1) / steps);
    }
    if (job->crash)
        abort();   /* a job that takes the daemon down (issue 17, 4) */
    if (job->fail)
        return API_EFAILED;
    pthread_mutex_lock(&job->lock);
    job->order[job->norder++] = i;
    pthread_mutex_unlock(&job->lock);
    return API_OK;
}

api_status api_job_result(api_job *job, double wall_s, char **result, char **problem)
{
    *result = NULL;
    *problem = NULL;
    if (job->fail || job->norder != job->tasks) {
        *problem = api_problem(422, "Run failed", "the fake run was asked to fail");
        return API_EFAILED;
    }
    if (job->result_ms > 0) {
        struct timespec ts = {job->result_ms / 1000, (job->result_ms % 1000) * 1000000L};
        nanosleep(&ts, NULL);
    }
    json_t *order = json_array();
    for (int i = 0; i < job->norder; i++)
        json_array_append_new(order, json_integer(job->order[i]));
    json_t *req = json_loads(job->canonical, 0, NULL);
    json_t *o = json_pack("{s:s, s:o, s:s, s:{s:i, s:o}, s:{s:i, s:f}}", "schema",
                          "rotor-result/1", "request", req, "request_hash", job->hash,
                          "fake", "tasks", job->tasks, "order", order, "stats", "steps",
                          job->tasks, "wall_s", wall_s);
    if (o != NULL && job->pad > 0) {
        char *pad = malloc((size_t)job->pad + 1);
        if (pad != NULL) {
            memset(pad, 'x', (size_t)job->pad);
            pad[job->pad] = '\0';
            json_object_set_new(o, "pad", json_string(pad));
            free(pad);
        }
    }
    *result = o ? json_dumps(o, JSON_COMPACT) : NULL;
    json_decref(o);
    return *result ? API_OK : API_ENOMEM;
}

char *api_preset_json(const char *name)
{
    if (strcmp(name, "paper") != 0)
        return NULL;
    return strdup("{\"fake\":true,\"g\":10}");
}

char *api_preset_list_json(void)
{
    return strdup("{\"presets\":[{\"name\":\"paper\",\"fake\":true}]}");
}

char *api_job_summary(const api_job *job)
{
    (void)job;
    return strdup("fake model");
}

const char *api_job_preset(const api_job *job)
{
    (void)job;
    return "paper";
}
