/* api/fields.c - typed readers of request members with range checks, and
 * number builders that never write NaN or Infinity.
 *
 * Messages name the accepted range ("must be an integer in 16..4096") so a
 * client sees what to send, not only that it was wrong.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/internal.h"

const api_range API_ANY = {-INFINITY, INFINITY, 0, 0};
const api_range API_NONNEG = {0.0, INFINITY, 0, 0};
const api_range API_POS = {0.0, INFINITY, 1, 0};

int api_range_ok(api_range r, double v)
{
    if (!isfinite(v))
        return 0;
    if (r.lo_open ? !(v > r.lo) : !(v >= r.lo))
        return 0;
    if (r.hi_open ? !(v < r.hi) : !(v <= r.hi))
        return 0;
    return 1;
}

void api_range_text(api_range r, char *buf, size_t n)
{
    int lo = isfinite(r.lo), hi = isfinite(r.hi);
    if (!lo && !hi)
        snprintf(buf, n, "a finite number");
    else if (!hi)
        snprintf(buf, n, "a number %s %g", r.lo_open ? ">" : ">=", r.lo);
    else if (!lo)
        snprintf(buf, n, "a number %s %g", r.hi_open ? "<" : "<=", r.hi);
    else
        snprintf(buf, n, "a number in %c%g, %g%c", r.lo_open ? '(' : '[', r.lo, r.hi,
                 r.hi_open ? ')' : ']');
}

/* obj's member key (NULL when absent, recorded as an error when required),
 * its JSON pointer written to ptr. */
static const json_t *member(const json_t *obj, const char *key, const char *base, int required,
                            char ptr[API_PTR_LEN], api_errors *e)
{
    const json_t *v = obj ? json_object_get(obj, key) : NULL;
    api_ptr_key(ptr, base, key);
    if (!v && required)
        api_errors_add(e, ptr, "required");
    return v;
}

int api_get_real(const json_t *obj, const char *key, const char *base, int required, double def,
                 api_range r, double *out, api_errors *e)
{
    char ptr[API_PTR_LEN], text[96];
    const json_t *v = member(obj, key, base, required, ptr, e);
    *out = def;
    if (!v)
        return !required;
    if (!json_is_number(v) || !api_range_ok(r, json_number_value(v))) {
        api_range_text(r, text, sizeof text);
        api_errors_add(e, ptr, "must be %s", text);
        return 0;
    }
    *out = json_number_value(v);
    return 1;
}

int api_get_int(const json_t *obj, const char *key, const char *base, int required, int def,
                int lo, int hi, int *out, api_errors *e)
{
    char ptr[API_PTR_LEN];
    const json_t *v = member(obj, key, base, required, ptr, e);
    *out = def;
    if (!v)
        return !required;
    /* 256.0 is the integer 256: JSON does not distinguish, clients may not */
    double d = json_is_number(v) ? json_number_value(v) : NAN;
    if (!isfinite(d) || d != floor(d) || d < lo || d > hi) {
        if (lo == -1 && hi == 1)
            api_errors_add(e, ptr, "must be 1 or -1");
        else
            api_errors_add(e, ptr, "must be an integer in %d..%d", lo, hi);
        return 0;
    }
    *out = (int)d;
    return 1;
}

int api_get_bool(const json_t *obj, const char *key, const char *base, int def, int *out,
                 api_errors *e)
{
    char ptr[API_PTR_LEN];
    const json_t *v = obj ? json_object_get(obj, key) : NULL;
    *out = def;
    if (!v)
        return 1;
    if (!json_is_boolean(v)) {
        api_ptr_key(ptr, base, key);
        api_errors_add(e, ptr, "must be true or false");
        return 0;
    }
    *out = json_is_true(v);
    return 1;
}

int api_name_in(const char *name, const char *const list[])
{
    for (int i = 0; list[i]; i++)
        if (strcmp(name, list[i]) == 0)
            return i;
    return -1;
}

int api_get_enum(const json_t *obj, const char *key, const char *base, int required, int def,
                 const char *const names[], int *out, api_errors *e)
{
    char ptr[API_PTR_LEN], text[200];
    const json_t *v = member(obj, key, base, required, ptr, e);
    *out = def;
    if (!v)
        return !required;
    int i = json_is_string(v) ? api_name_in(json_string_value(v), names) : -1;
    if (i < 0) {
        size_t n = 0;
        text[0] = '\0';
        for (int k = 0; names[k] && n < sizeof text; k++)
            n += (size_t)snprintf(text + n, sizeof text - n, "%s%s", k ? ", " : "", names[k]);
        api_errors_add(e, ptr, "must be one of: %s", text);
        return 0;
    }
    *out = i;
    return 1;
}

const json_t *api_get_object(const json_t *obj, const char *key, const char *base, int required,
                             api_errors *e)
{
    char ptr[API_PTR_LEN];
    const json_t *v = member(obj, key, base, required, ptr, e);
    if (v && !json_is_object(v)) {
        api_errors_add(e, ptr, "must be an object");
        return NULL;
    }
    return v;
}

void api_check_members(const json_t *obj, const char *base, const char *const allowed[],
                       api_errors *e)
{
    size_t n;
    const char **keys = api_sorted_keys(obj, &n);
    if (!keys && n) {
        e->oom = 1;
        return;
    }
    /* sorted so that the error list does not depend on member order */
    for (size_t i = 0; i < n; i++) {
        if (api_name_in(keys[i], allowed) < 0) {
            char ptr[API_PTR_LEN];
            api_ptr_key(ptr, base, keys[i]);
            api_errors_add(e, ptr, "unknown field");
        }
    }
    free(keys);
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

const char **api_sorted_keys(const json_t *obj, size_t *n)
{
    *n = json_is_object(obj) ? json_object_size(obj) : 0;
    if (*n == 0)
        return NULL;
    const char **keys = malloc(*n * sizeof *keys);
    if (!keys)
        return NULL;
    size_t i = 0;
    const char *k;
    json_t *v;
    json_object_foreach((json_t *)obj, k, v) keys[i++] = k;
    qsort(keys, *n, sizeof *keys, cmp_str);
    return keys;
}

json_t *api_real(double v, int *bad)
{
    if (!isfinite(v)) {
        *bad = 1;
        return json_null();
    }
    json_t *r = json_real(v);
    if (!r)
        *bad = 1;
    return r;
}

int api_set_real(json_t *obj, const char *key, double v, int *bad)
{
    if (json_object_set_new(obj, key, api_real(v, bad)) != 0) {
        *bad = 1;
        return -1;
    }
    return 0;
}
