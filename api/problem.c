/* api/problem.c - validation error lists and RFC 9457 problem documents.
 *
 * Every bad field of a request is collected (not just the first) so that a
 * client fixes its request in one round trip.  Thread safety: an api_errors
 * belongs to the one thread validating its request.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"

int api_errors_init(api_errors *e)
{
    e->oom = 0;
    e->list = json_array();
    return e->list ? 0 : -1;
}

void api_errors_release(api_errors *e)
{
    json_decref(e->list);
    e->list = NULL;
}

size_t api_errors_count(const api_errors *e)
{
    return json_array_size(e->list) + (size_t)e->oom;
}

void api_errors_add(api_errors *e, const char *pointer, const char *fmt, ...)
{
    char msg[320];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    json_t *item = json_pack("{s:s, s:s}", "pointer", pointer, "message", msg);
    /* append_new consumes item even when it fails */
    if (!item || json_array_append_new(e->list, item) != 0)
        e->oom = 1;
}

/* RFC 6901: "~" is written "~0" and "/" is written "~1". */
void api_ptr_key(char out[API_PTR_LEN], const char *base, const char *key)
{
    size_t n = (size_t)snprintf(out, API_PTR_LEN, "%s/", base);
    if (n >= API_PTR_LEN)
        n = API_PTR_LEN - 1;
    for (const char *p = key; *p && n + 3 < API_PTR_LEN; p++) {
        if (*p == '~' || *p == '/') {
            out[n++] = '~';
            out[n++] = *p == '~' ? '0' : '1';
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
}

void api_ptr_index(char out[API_PTR_LEN], const char *base, size_t i)
{
    snprintf(out, API_PTR_LEN, "%s/%zu", base, i);
}

char *api_problem_dump(json_t *doc)
{
    if (!doc)
        return NULL;
    char *text = json_dumps(doc, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(doc);
    return text;
}

char *api_problem_invalid(const char *detail, const api_errors *e)
{
    json_t *errors = e->list ? json_deep_copy(e->list) : json_array();
    if (!errors)
        return NULL;
    return api_problem_dump(json_pack("{s:s, s:s, s:i, s:s, s:o}", "type",
                                      "urn:rotord:invalid-request", "title", "Invalid request",
                                      "status", 400, "detail", detail, "errors", errors));
}

json_t *api_problem_run_failed(const rotor_error *err)
{
    /* t and speed come from core and are finite there; guard anyway since a
     * NaN would make the whole document unwritable. */
    double t = isfinite(err->t) ? err->t : 0.0;
    double speed = isfinite(err->speed) ? err->speed : 0.0;
    return json_pack("{s:s, s:s, s:i, s:s, s:s, s:s, s:f, s:f, s:s}", "type",
                     "urn:rotord:run-failed", "title", "Run failed", "status", 422, "detail",
                     err->msg, "cause", rotor_status_name(err->code), "where", err->where, "t",
                     t, "speed", speed, "whirl", err->whirl);
}

char *api_problem(int status, const char *title, const char *detail)
{
    const char *type = status == 400   ? "urn:rotord:invalid-request"
                       : status == 404 ? "urn:rotord:not-found"
                       : status >= 500 ? "urn:rotord:internal"
                                       : "about:blank";
    return api_problem_dump(json_pack("{s:s, s:s, s:i, s:s}", "type", type, "title",
                                      title ? title : "", "status", status, "detail",
                                      detail ? detail : ""));
}
