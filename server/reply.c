/* server/reply.c - the reply helpers of http.h: JSON and problem+json
 * answers (RFC 9457), every one counted and logged once. */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/job.h"
#include "server/http.h"
#include "server/log.h"
#include "server/metrics.h"

struct MHD_Response *srv_response_copy(const char *body, size_t len, const char *ctype)
{
    struct MHD_Response *resp =
        MHD_create_response_from_buffer(len, (void *)body, MHD_RESPMEM_MUST_COPY);
    if (resp != NULL && ctype != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
    return resp;
}

struct MHD_Response *srv_response_take(char *body, size_t len, const char *ctype)
{
    struct MHD_Response *resp =
        MHD_create_response_from_buffer(len, body, MHD_RESPMEM_MUST_FREE);
    if (resp == NULL) {
        free(body);
        return NULL;
    }
    if (ctype != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
    return resp;
}

enum MHD_Result srv_reply_response(srv_req *r, unsigned status, struct MHD_Response *resp)
{
    if (resp == NULL)
        return MHD_NO;
    MHD_add_response_header(resp, "Cache-Control", "no-store");
    enum MHD_Result ret = MHD_queue_response(r->conn, status, resp);
    MHD_destroy_response(resp);
    if (ret == MHD_YES)
        r->status = status;
    return ret;
}

enum MHD_Result srv_reply_json(srv_req *r, unsigned status, char *json)
{
    if (json == NULL)
        return srv_reply_problem(r, 500, "out of memory");
    return srv_reply_response(r, status, srv_response_take(json, strlen(json),
                                                           "application/json"));
}

static char *problem_json(unsigned status, const char *detail)
{
    const char *title = srv_status_reason(status);
    json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", "about:blank", "title",
                          title ? title : "Error", "status", (int)status, "detail",
                          detail ? detail : "");
    char *text = o != NULL ? json_dumps(o, JSON_COMPACT) : NULL;
    json_decref(o);
    return text;
}

enum MHD_Result srv_reply_problem_text(srv_req *r, unsigned status, char *problem)
{
    if (problem == NULL)
        problem = problem_json(status, NULL);
    if (problem == NULL)
        return MHD_NO;
    return srv_reply_response(r, status, srv_response_take(problem, strlen(problem),
                                                           "application/problem+json"));
}

enum MHD_Result srv_reply_problem(srv_req *r, unsigned status, const char *detail)
{
    return srv_reply_problem_text(r, status, problem_json(status, detail));
}

enum MHD_Result srv_reply_busy(srv_req *r, unsigned status, int retry_after_s,
                               const char *detail)
{
    char *text = problem_json(status, detail);
    if (text == NULL)
        return MHD_NO;
    struct MHD_Response *resp =
        srv_response_take(text, strlen(text), "application/problem+json");
    if (resp == NULL)
        return MHD_NO;
    char ra[16];
    snprintf(ra, sizeof ra, "%d", retry_after_s);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, ra);
    return srv_reply_response(r, status, resp);
}

const char *srv_header(srv_req *r, const char *name)
{
    return MHD_lookup_connection_value(r->conn, MHD_HEADER_KIND, name);
}

const char *srv_query(srv_req *r, const char *name)
{
    return MHD_lookup_connection_value(r->conn, MHD_GET_ARGUMENT_KIND, name);
}

api_job *srv_job_from_body(srv_req *r, enum MHD_Result *answered)
{
    api_job *job = NULL;
    char *problem = NULL;
    const char *text = r->body.p != NULL ? r->body.p : "";
    api_status st = api_job_create(text, r->body.len, &job, &problem);
    if (st == API_OK)
        return job;
    if (st == API_EINVALID)
        *answered = srv_reply_problem_text(r, 400, problem);
    else if (st == API_EFAILED && problem != NULL)   /* api/job.h: a run-failed problem */
        *answered = srv_reply_problem_text(r, 422, problem);
    else {
        free(problem);
        *answered = srv_reply_problem(r, 500, "the request could not be prepared");
    }
    return NULL;
}
