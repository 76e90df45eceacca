/* api/job.h - a request document turned into runnable tasks and back into a
 * result document.  This is all that server/, cli/ and MPI runners use:
 * they move texts and run tasks, never touching the model.
 *
 * Flow: api_job_create(request text) validates and normalises it (problem
 * document on failure); the job has api_job_task_count() tasks, run with
 * api_job_run_task() (distinct tasks may run concurrently on distinct
 * threads unless api_job_is_sequential()); api_job_result() then writes
 * the result document.  Texts handed out are owned by the job unless the
 * comment says "allocates" (then free() them).
 *
 * Thread safety: one api_job may be shared by the threads running its
 * tasks; everything else on a job is single-threaded.  No jansson tree is
 * shared between threads.
 */
#ifndef API_JOB_H
#define API_JOB_H

#include <stddef.h>

typedef struct api_job api_job;

typedef enum api_status {
    API_OK = 0,
    API_EINVALID,     /* bad request: problem document (400) */
    API_EFAILED,      /* the run failed: problem document (cause, time, speed) */
    API_ECANCELLED,
    API_ENOMEM
} api_status;

/* Parses, validates and normalises a request document (JSON text, len
 * bytes, duplicate keys rejected).  On API_OK *job is set; otherwise
 * *problem receives a problem document (RFC 9457, "errors" with JSON
 * pointers) that the caller frees.  Allocates *job: free with api_job_free.
 * API_EINVALID: a 400 invalid-request problem.  API_ENOMEM: *problem may be
 * NULL.  No physics runs here: validation is cheap. */
api_status api_job_create(const char *text, size_t len, api_job **job, char **problem);
void api_job_free(api_job *job);

/* The normalised request, canonical form (sorted keys, compact): the text
 * whose SHA-256 is the request hash. */
const char *api_job_canonical(const api_job *job);
/* Lower-case hex SHA-256 of the canonical form (64 chars). */
const char *api_job_hash(const api_job *job);
/* The preset the request started from ("paper" by default, "none"): the
 * normalised request itself is self-contained and says "none". */
const char *api_job_preset(const api_job *job);
/* One line listing the model's parts: shafts (nodes, speed ratio), disks
 * (rub on), bearings (type, inter-shaft) and the DOF count.  ASCII (names
 * are [A-Za-z0-9_-]).  Allocates. */
char *api_job_summary(const api_job *job);
/* The engine's identity: a digest of the sources of core/ and api/ (16 hex
 * characters, made by the build), so that a result is served from the
 * cache only to the engine that computed it (docs/operations.md). */
const char *api_engine_id(void);
/* The analysis's name as in the request ("response", ..., "unbalance_response"). */
const char *api_job_analysis(const api_job *job);
/* The analyses' names (docs/api.md), NULL-terminated, in the order of
 * core's rotor_analysis (api/analyses.c). */
extern const char *const api_analysis_names[];
/* 1 when name is one of them, else 0. */
int api_analysis_known(const char *name);
/* The request's optional labels, kept out of the canonical form and the
 * hash: its "name" (NULL when none) and its "tags" as a compact JSON array
 * text (NULL when none). */
const char *api_job_name(const api_job *job);
const char *api_job_tags_json(const api_job *job);

int api_job_task_count(const api_job *job);
int api_job_is_sequential(const api_job *job);

/* Progress of one task, 0..1; called from the thread running it. */
typedef void (*api_progress_fn)(void *ctx, int task, double fraction);

/* Runs task i.  cancel (may be NULL) is polled; returns API_OK,
 * API_ECANCELLED, or API_EFAILED (a response run failed, or a sweep's base
 * system could not be built: the job fails and api_job_result gives the
 * problem; a failed sweep point is data in the result and returns API_OK). */
api_status api_job_run_task(api_job *job, int i, const volatile int *cancel,
                            api_progress_fn progress, void *ctx);

/* After every task ran: the result document (allocates *result) or, for a
 * failed job, its problem document (allocates *problem).  wall_s is the
 * measured wall time written to stats.wall_s. */
api_status api_job_result(api_job *job, double wall_s, char **result, char **problem);

/* Preset name's model as JSON (the object a request's "model" patches);
 * NULL for an unknown name.  Allocates. */
char *api_preset_json(const char *name);
/* {"presets": [{name, title, shafts, disks, bearings, href}]}.  Allocates. */
char *api_preset_list_json(void);

/* A problem document for the caller's own errors (status, title, detail).
 * Allocates. */
char *api_problem(int status, const char *title, const char *detail);

/* One table of a result document (JSON text, len bytes) as CSV text
 * (api/csv.c, docs/api.md "CSV"): table is orbit, spectrum, peaks,
 * poincare, rub, bifurcation, waterfall, campbell or failures; NULL or ""
 * selects the analysis's main table (the sweep's, else orbit).  Allocates
 * the text (free it).  NULL with *problem set (allocated) when the text is
 * not a result document or has no such table (status 400); NULL with
 * *problem NULL when out of memory.  Thread-safe. */
char *api_result_csv(const char *result_json, size_t len, const char *table, char **problem);

#endif
