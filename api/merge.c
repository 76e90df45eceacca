/* api/merge.c - JSON Merge Patch (RFC 7386), the semantics of a request's
 * "model" member: objects merge recursively, null removes a member, anything
 * else (arrays included) replaces.
 */
#include "api/internal.h"

json_t *api_merge_patch(const json_t *target, const json_t *patch)
{
    /* RFC 7386 s2: a non-object patch replaces the target wholesale */
    if (!json_is_object(patch))
        return json_deep_copy(patch);
    json_t *out = json_is_object(target) ? json_deep_copy(target) : json_object();
    if (!out)
        return NULL;
    const char *key;
    json_t *value;
    json_object_foreach((json_t *)patch, key, value) {
        if (json_is_null(value)) {
            json_object_del(out, key);
            continue;
        }
        json_t *merged = api_merge_patch(json_object_get(out, key), value);
        if (!merged || json_object_set_new(out, key, merged) != 0) {
            json_decref(out);
            return NULL;
        }
    }
    return out;
}
