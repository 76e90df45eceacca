/* tests/fuzz/fuzz_result.c - libFuzzer harness (c): the result serializer.
 * The fuzz bytes pick a small valid request (analysis, attitude, G, speed,
 * rub flags, maneuver sense, a 2-point sweep, tiny solver sizes; the
 * linear analyses about the operating point, the frequency response, the
 * critical speed map and a 2 x 2 regime map from a later byte); every
 * task runs, then api_job_result must give a result document that parses
 * as JSON (jansson, duplicates rejected) with no NaN or Infinity, whose
 * request_hash is the job's, or a 422 problem document for a failed run.
 * Inputs that are not 16+ bytes are padded with zeros, so any input works.
 */
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/job.h"

void openblas_set_num_threads(int num_threads);

static void die(const char *what, const char *text)
{
    fprintf(stderr, "fuzz_result: %s\n%.4000s\n", what, text ? text : "(null)");
    abort();
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    openblas_set_num_threads(1);
    return 0;
}

/* Reads one byte (0 past the end). */
typedef struct bytes {
    const uint8_t *p;
    size_t n, i;
} bytes;

static unsigned next(bytes *b) { return b->i < b->n ? b->p[b->i++] : 0; }

/* A number from 2 bytes in [lo, hi]. */
static double num(bytes *b, double lo, double hi)
{
    unsigned v = next(b) << 8;
    v |= next(b);
    return lo + (hi - lo) * v / 65535.0;
}

/* Rejects NaN/Infinity text anywhere: jansson never parses them, but a
 * serializer printing them would produce "nan", "inf" tokens. */
static void check_finite(json_t *v, const char *text)
{
    size_t i;
    const char *k;
    json_t *x;
    switch (json_typeof(v)) {
    case JSON_REAL:
        if (!isfinite(json_real_value(v)))
            die("a non-finite number", text);
        break;
    case JSON_OBJECT:
        json_object_foreach(v, k, x) check_finite(x, text);
        break;
    case JSON_ARRAY:
        json_array_foreach(v, i, x) check_finite(x, text);
        break;
    default:
        break;
    }
}

static json_t *build_request(bytes *b)
{
    static const char *analyses[] = {"response", "bifurcation", "waterfall",
                                     "campbell", "periodic",    "continuation"};
    static const char *attitudes[] = {"none", "pitch", "roll", "yaw", "custom"};
    const char *analysis = analyses[next(b) % 6];
    double speed = num(b, 50, 4000);
    const char *att = attitudes[next(b) % 5];
    double G = num(b, 0, 10);
    unsigned flags = next(b);
    /* the linear unbalance response: a campbell input with flag bit 6 (the
     * byte stream, and so what the seeds meant before it, is unchanged) */
    if (strcmp(analysis, "campbell") == 0 && (flags >> 6) & 1)
        analysis = "unbalance_response";
    json_t *r = json_object();
    json_object_set_new(r, "analysis", json_string(analysis));
    json_object_set_new(r, "speed", json_real(speed));
    json_object_set_new(r, "attitude", json_string(att));
    json_object_set_new(r, "G", json_real(G));
    json_object_set_new(r, "rub", json_pack("{s:b, s:b}", "disk1", flags & 1, "disk2",
                                            (flags >> 1) & 1));
    json_t *man = json_pack("{s:f, s:i}", "v", num(b, 50, 400), "sense",
                            (flags >> 2) & 1 ? 1 : -1);
    if (strcmp(att, "custom") == 0)
        json_object_set_new(man, "custom",
                            json_pack("{s:[f,f,f], s:[f,f,f], s:[f,f,f]}", "omega",
                                      num(b, -1, 1), num(b, -1, 1), num(b, -1, 1), "alpha",
                                      num(b, -1, 1), 0.0, 0.0, "accel", 0.0,
                                      num(b, -20, 20), 0.0));
    json_object_set_new(r, "maneuver", man);
    int periodic = strcmp(analysis, "periodic") == 0 || strcmp(analysis, "continuation") == 0;
    json_t *solver = json_pack("{s:i, s:i, s:i}", "transient_revs", (int)(next(b) % 3),
                               "record_revs", 8, "steps_per_rev", 16);
    if (periodic)   /* 0: the forcing's period (80 revolutions with ball bearings) */
        json_object_set_new(solver, "period_revs", json_integer((flags >> 6) & 1));
    json_object_set_new(r, "solver", solver);
    json_t *out = json_pack("{s:[s,s], s:i}", "nodes", "disk1",
                            (flags >> 3) & 1 ? "bearing1" : "disk2", "max_points",
                            16 + (int)(next(b) % 64));
    if ((flags >> 7) & 1 && (strcmp(analysis, "response") == 0 ||
                             strcmp(analysis, "bifurcation") == 0))
        json_object_set_new(out, "lyapunov", json_integer(1 + (int)(next(b) % 3)));
    json_object_set_new(r, "output", out);
    if (strcmp(analysis, "continuation") == 0) {
        double from = num(b, 100, 3000);
        json_object_set_new(r, "sweep", json_pack("{s:s, s:f, s:f, s:f, s:i}", "param", "speed",
                                                  "from", from, "to", from + 20, "step", 10.0,
                                                  "max_points", 3));
    } else if (strcmp(analysis, "response") != 0 && !periodic) {
        json_t *sw;
        if (strcmp(analysis, "waterfall") == 0)
            sw = json_pack("{s:s, s:[f,f]}", "param", "G", "values", num(b, 0, 5),
                           num(b, 0, 5));
        else if (strcmp(analysis, "campbell") == 0 ||
                 strcmp(analysis, "unbalance_response") == 0)
            sw = json_pack("{s:s, s:[f,f]}", "param", "speed", "values", num(b, 0, 3000),
                           num(b, 0, 3000));
        else if ((flags >> 4) & 1)
            sw = json_pack("{s:s, s:[f,f]}", "param", "rub.k_o", "values", num(b, 1e6, 1e8),
                           num(b, 1e6, 1e8));
        else
            sw = json_pack("{s:s, s:f, s:f, s:f, s:b}", "param", "speed", "from",
                           num(b, 100, 3000), "to", num(b, 100, 3000), "step", 1e4,
                           "continuation", (flags >> 5) & 1);
        json_object_set_new(r, "sweep", sw);
    }
    /* later additions, from a byte past the ones above (so the older seeds
     * mean what they did): the linear analyses about the operating point,
     * the frequency response, the critical speed map, the regime map (their
     * numbers read in order, into locals: not as json_pack's arguments,
     * whose order C leaves open) */
    unsigned more = next(b);
    const char *now = analysis;
    if (strcmp(analysis, "campbell") == 0 && (more >> 1) & 1) {
        now = "frequency_response";
        double w0 = num(b, 0, 3000), w1 = num(b, 0, 3000);
        json_object_set_new(r, "sweep", json_pack("{s:[f,f], s:s}", "values", w0, w1, "input",
                                                  (more >> 4) & 1 ? "disk2.y" : "disk1.x"));
    } else if (strcmp(analysis, "campbell") == 0 && (more >> 2) & 1) {
        now = "critical_speed_map";
        double kf = num(b, 1e5, 1e7), kt = num(b, 1e7, 1e10), top = num(b, 500, 4000);
        json_object_set_new(r, "sweep",
                            json_pack("{s:f, s:f, s:i, s:{s:i, s:f, s:f}}", "from", kf, "to", kt,
                                      "points", 2, "speeds", "from", 0, "to", top, "step",
                                      top / 2));
    } else if (strcmp(analysis, "bifurcation") == 0 && (more >> 3) & 1) {
        now = "regime_map";
        double x0 = num(b, 100, 3000), x1 = num(b, 100, 3000), y0 = num(b, 0, 10),
               y1 = num(b, 0, 10);
        json_object_set_new(r, "sweep",
                            json_pack("{s:{s:s, s:[f,f]}, s:{s:s, s:[f,f]}}", "x", "param",
                                      "speed", "values", x0, x1, "y", "param", "G", "values", y0,
                                      y1));
    }
    json_object_set_new(r, "analysis", json_string(now));
    if ((more & 1) && (strcmp(now, "campbell") == 0 || strcmp(now, "unbalance_response") == 0 ||
                       strcmp(now, "frequency_response") == 0))
        json_object_set_new(r, "linearisation", json_string("loaded"));
    return r;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bytes b = {data, size, 0};
    json_t *req = build_request(&b);
    char *text = json_dumps(req, JSON_COMPACT);
    json_decref(req);
    if (text == NULL)
        return 0;
    api_job *job = NULL;
    char *problem = NULL;
    api_status st = api_job_create(text, strlen(text), &job, &problem);
    if (st == API_EINVALID)
        die("a generated request is invalid", problem);
    if (st != API_OK) {
        /* API_EFAILED: the sweep's base system cannot be built: data. */
        free(problem);
        free(text);
        return 0;
    }
    int failed = 0;
    for (int i = 0; i < api_job_task_count(job); i++) {
        api_status rs = api_job_run_task(job, i, NULL, NULL, NULL);
        if (rs == API_EFAILED) {
            failed = 1;
            break;
        }
        if (rs != API_OK)
            die("run_task: unexpected status", text);
    }
    char *result = NULL;
    problem = NULL;
    api_status rs = api_job_result(job, 0.125, &result, &problem);
    const char *out = rs == API_OK ? result : problem;
    if ((rs == API_OK) == (result == NULL) || out == NULL)
        die("api_job_result: status and documents disagree", text);
    if (failed && rs == API_OK)
        die("a failed task gave a result", text);
    json_error_t err;
    json_t *doc = json_loads(out, JSON_REJECT_DUPLICATES, &err);
    if (doc == NULL || !json_is_object(doc)) {
        fprintf(stderr, "jansson: %s at %d\n", err.text, err.position);
        die("the output is not a JSON object", out);
    }
    check_finite(doc, out);
    if (rs == API_OK) {
        const char *h = json_string_value(json_object_get(doc, "request_hash"));
        if (h == NULL || strcmp(h, api_job_hash(job)) != 0)
            die("request_hash differs from the job's", out);
        const char *schema = json_string_value(json_object_get(doc, "schema"));
        if (schema == NULL || strcmp(schema, "rotor-result/1") != 0)
            die("bad schema", out);
    } else if (json_integer_value(json_object_get(doc, "status")) != 422) {
        die("a failed run's problem is not 422", out);
    }
    json_decref(doc);
    free(result);
    free(problem);
    free(text);
    api_job_free(job);
    return 0;
}
