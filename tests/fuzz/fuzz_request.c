/* tests/fuzz/fuzz_request.c - libFuzzer harness (a): request parsing,
 * merge patch and validation.  The input is a request document;
 * api_job_create must return a job or a problem document (valid JSON with
 * a 4xx status), never crash, leak or hang, and a created job's canonical
 * form must itself validate to the same hash.  Tasks are never run.
 */
#include <jansson.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/job.h"

void openblas_set_num_threads(int num_threads);

static void die(const char *what, const char *text)
{
    fprintf(stderr, "fuzz_request: %s\n%s\n", what, text ? text : "(null)");
    abort();
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    openblas_set_num_threads(1);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    api_job *job = NULL;
    char *problem = NULL;
    api_status st = api_job_create((const char *)data, size, &job, &problem);
    if (st == API_OK) {
        if (job == NULL)
            die("API_OK without a job", NULL);
        const char *canon = api_job_canonical(job);
        const char *hash = api_job_hash(job);
        if (canon == NULL || hash == NULL || strlen(hash) != 64)
            die("job without canonical form or hash", canon);
        if (api_job_task_count(job) < 1)
            die("job without tasks", canon);
        /* The normalised request is a fixed point: it validates again, to
         * the same canonical text (rotord re-creates unfinished jobs from
         * it; docs/reliability.md R2). */
        api_job *again = NULL;
        char *p2 = NULL;
        api_status st2 = api_job_create(canon, strlen(canon), &again, &p2);
        if (st2 != API_OK)
            die("the canonical request does not validate", p2);
        if (strcmp(api_job_canonical(again), canon) != 0)
            die("canonical form is not a fixed point", api_job_canonical(again));
        api_job_free(again);
        free(p2);
        api_job_free(job);
    } else if (st == API_EINVALID || st == API_EFAILED) {
        if (problem == NULL)
            die("error without a problem document", NULL);
        json_error_t err;
        json_t *doc = json_loads(problem, JSON_REJECT_DUPLICATES, &err);
        if (doc == NULL || !json_is_object(doc))
            die("the problem document is not a JSON object", problem);
        json_int_t status = json_integer_value(json_object_get(doc, "status"));
        if (status < 400 || status > 499 || !json_is_string(json_object_get(doc, "title")))
            die("the problem document has no 4xx status or title", problem);
        json_decref(doc);
        if (job != NULL)
            die("error with a job", problem);
    } else if (st != API_ENOMEM) {
        die("unexpected status", problem);
    }
    free(problem);
    return 0;
}
