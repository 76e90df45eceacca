/* server/routes_misc.c - validate, presets, health, readiness, metrics,
 * the OpenAPI document and the dashboard's files. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/job.h"
#include "server/http.h"
#include "server/metrics.h"

enum MHD_Result srv_route_validate(srv_req *r)
{
    enum MHD_Result ret;
    api_job *job = srv_job_from_body(r, &ret);
    if (job == NULL)
        return ret;
    const char *canon = api_job_canonical(job);
    struct MHD_Response *resp =
        srv_response_copy(canon, strlen(canon), "application/json");
    /* the model's parts in one line, beside the normalised request */
    char *summary = api_job_summary(job);
    if (resp != NULL && summary != NULL)
        MHD_add_response_header(resp, "Model-Summary", summary);
    free(summary);
    api_job_free(job);
    return srv_reply_response(r, 200, resp);
}

/* GET /v1/presets/{name}: the model document a request's "model" patches. */
enum MHD_Result srv_route_preset(srv_req *r)
{
    char *text = api_preset_json(r->id);
    if (text == NULL)
        return srv_reply_problem(r, 404, "no such preset (GET /v1/presets lists them)");
    return srv_reply_json(r, 200, text);
}

/* GET /v1/presets: every preset's name, title, shafts, disks, bearings. */
enum MHD_Result srv_route_presets(srv_req *r)
{
    char *text = api_preset_list_json();
    if (text == NULL)
        return srv_reply_problem(r, 500, "out of memory");
    return srv_reply_json(r, 200, text);
}

enum MHD_Result srv_route_healthz(srv_req *r)
{
    static const char ok[] = "{\"status\":\"ok\"}";
    return srv_reply_response(r, 200, srv_response_copy(ok, sizeof ok - 1,
                                                        "application/json"));
}

enum MHD_Result srv_route_readyz(srv_req *r)
{
    if (srv_app_draining(r->app))
        return srv_reply_problem(r, 503, "draining: the daemon is shutting down");
    if (r->app->st == NULL || !r->app->workers_up)
        return srv_reply_problem(r, 503, "not ready: store or workers not up");
    if (store_damaged(r->app->st))
        return srv_reply_problem(r, 503, "not ready: the database is damaged (see the log)");
    if (!store_writable(r->app->st))
        return srv_reply_busy(r, 503, 5, "not ready: the store cannot take writes (disk full "
                              "or read-only); new jobs are refused until it can");
    static const char ok[] = "{\"status\":\"ready\"}";
    return srv_reply_response(r, 200, srv_response_copy(ok, sizeof ok - 1,
                                                        "application/json"));
}

enum MHD_Result srv_route_metrics(srv_req *r)
{
    srv_app *app = r->app;
    srv_buf b = {0};
    int64_t counts[SRV_JOB_NSTATUS];
    int accepted = 0, running = 0, tasks = 0;
    queue_counts(app->q, &accepted, &running, &tasks);
    srv_buf_printf(&b, "# HELP rotord_jobs Jobs in the store by status.\n"
                       "# TYPE rotord_jobs gauge\n");
    if (store_count_by_status(app->st, counts) == STORE_OK)
        for (int s = 0; s < SRV_JOB_NSTATUS; s++)
            srv_buf_printf(&b, "rotord_jobs{status=\"%s\"} %lld\n",
                           srv_job_status_name((srv_job_status)s), (long long)counts[s]);
    srv_buf_printf(&b,
                   "# HELP rotord_queue_depth Accepted jobs waiting for a worker.\n"
                   "# TYPE rotord_queue_depth gauge\n"
                   "rotord_queue_depth %d\n"
                   "# HELP rotord_jobs_running Jobs with tasks running or pending.\n"
                   "# TYPE rotord_jobs_running gauge\n"
                   "rotord_jobs_running %d\n"
                   "# HELP rotord_workers Worker threads.\n"
                   "# TYPE rotord_workers gauge\n"
                   "rotord_workers %d\n"
                   "# HELP rotord_workers_busy Worker threads running a task.\n"
                   "# TYPE rotord_workers_busy gauge\n"
                   "rotord_workers_busy %d\n"
                   "# HELP rotord_draining 1 while shutting down.\n"
                   "# TYPE rotord_draining gauge\n"
                   "rotord_draining %d\n"
                   "# HELP rotord_engine_info The engine results are computed (and the "
                   "cache matched) by.\n"
                   "# TYPE rotord_engine_info gauge\n"
                   "rotord_engine_info{engine=\"%s\"} 1\n",
                   accepted, running, app->workers, tasks, app->draining ? 1 : 0,
                   api_engine_id());
    metrics_render(&b);
    if (b.failed || b.p == NULL) {
        srv_buf_free(&b);
        return srv_reply_problem(r, 500, "out of memory");
    }
    return srv_reply_response(r, 200, srv_response_take(b.p, b.len,
                                                        "text/plain; version=0.0.4"));
}

enum MHD_Result srv_route_openapi(srv_req *r)
{
    if (r->app->openapi == NULL)
        return srv_reply_problem(r, 404, "api/openapi.json was not installed");
    return srv_reply_response(r, 200, srv_response_copy(r->app->openapi,
                                                        r->app->openapi_len,
                                                        "application/json"));
}

static const char placeholder[] =
    "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
    "<title>rotord</title></head><body>\n<h1>rotord</h1>\n"
    "<p>The rotor dynamics simulation service. The dashboard is not installed "
    "(clients/web/).</p>\n<ul><li><a href=\"/openapi.json\">/openapi.json</a> "
    "the API</li><li><a href=\"/healthz\">/healthz</a></li>"
    "<li><a href=\"/metrics\">/metrics</a></li></ul>\n"
    "<pre>curl -s -X POST -H 'Content-Type: application/json' "
    "-d '{\"analysis\":\"response\",\"speed\":2400,\"attitude\":\"pitch\",\"G\":5}' "
    "http://HOST/v1/jobs</pre>\n</body></html>\n";

/* The dashboard's files in web_dir, by route. */
static const struct {
    const char *route, *file, *ctype;
} web_files[] = {
    {"/", "index.html", "text/html; charset=utf-8"},
    {"/app.js", "app.js", "text/javascript; charset=utf-8"},
    {"/stability.js", "stability.js", "text/javascript; charset=utf-8"},
    {"/style.css", "style.css", "text/css; charset=utf-8"},
};

enum MHD_Result srv_route_web(srv_req *r)
{
    size_t i = 0, n = sizeof web_files / sizeof web_files[0];
    while (i < n && strcmp(web_files[i].route, r->route->pattern) != 0)
        i++;
    if (i < n && r->app->web_dir != NULL) {
        char path[4200], *text = NULL;
        size_t len = 0;
        snprintf(path, sizeof path, "%s/%s", r->app->web_dir, web_files[i].file);
        if (srv_read_file(path, &text, &len) == 0)
            return srv_reply_response(r, 200, srv_response_take(text, len, web_files[i].ctype));
    }
    if (i == 0)
        return srv_reply_response(r, 200, srv_response_copy(placeholder, sizeof placeholder - 1,
                                                            "text/html; charset=utf-8"));
    return srv_reply_problem(r, 404, "the dashboard is not installed (clients/web/)");
}
