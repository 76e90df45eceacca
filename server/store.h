/* server/store.h - the durable job store: one SQLite database (WAL,
 * synchronous=FULL) in the data directory, result documents as files in
 * DIR/results/<id>.json.
 *
 * Thread safety: every function may be called from any thread.  The store
 * holds ONE SQLite connection behind one mutex: SQLite serialises writers
 * anyway, our reads are single-row lookups or short pages that take
 * microseconds, and one connection keeps the prepared statements simple to
 * own (created in store_open, finalised in store_close).  Result files are
 * written outside the mutex.  The mutex is never held while calling out of
 * the store.
 */
#ifndef SRV_STORE_H
#define SRV_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "server/util.h"

typedef struct store store;

enum {
    STORE_OK = 0,
    STORE_NOTFOUND = 1,
    STORE_EXISTS = 2,   /* the idempotency key is taken */
    STORE_ERROR = -1
};

/* Creates dir and dir/results when missing, opens dir/rotord.db.
 * Allocates *out (store_close).  On failure, err says why. */
int store_open(const char *dir, store **out, char *err, size_t errsz);
/* Finalises the statements and closes the database; NULL is a no-op. */
void store_close(store *st);

typedef struct store_new_job {
    const char *id;
    int64_t created_ms;
    const char *analysis;
    const char *request;       /* canonical request text */
    const char *request_hash;
    const char *idem_key;      /* NULL: none */
} store_new_job;

/* Commits an accepted job (durable when it returns STORE_OK); *seq gets
 * its listing sequence number.  STORE_EXISTS when idem_key is taken. */
int store_insert(store *st, const store_new_job *job, int64_t *seq);

/* Fills v (srv_job_view_clear it afterwards, whatever the outcome). */
int store_get(store *st, const char *id, srv_job_view *v);
/* The job id (33 bytes) and request hash (65 bytes) for an idempotency key. */
int store_find_idem(store *st, const char *key, char *id, char *hash);
/* A successful job with this request hash (newest). */
int store_find_cached(store *st, const char *hash, char *id);

int store_set_running(store *st, const char *id, int64_t started_ms);
/* Back to accepted (restart, drain). */
int store_requeue(store *st, const char *id);
/* Marks an active job successful (result file already durable) or failed
 * with a problem document.  Returns 1 when updated, 0 when the job was no
 * longer active (dismissed meanwhile), STORE_ERROR. */
int store_finish(store *st, const char *id, srv_job_status status, int64_t finished_ms,
                 const char *problem);
/* Marks any job dismissed.  Returns 1 when it changed, 0 when it already
 * was dismissed, STORE_NOTFOUND, STORE_ERROR. */
int store_dismiss(store *st, const char *id, int64_t finished_ms);

/* Calls fn for every accepted or running job in submission order. */
typedef int (*store_active_fn)(void *ctx, const srv_job_view *v, const char *request);
int store_load_active(store *st, store_active_fn fn, void *ctx);

/* Newest first: jobs with seq < before_seq (0: from the newest), of the
 * given status (-1: any), at most limit; fn per job.  *more is set when
 * another page exists. */
typedef int (*store_list_fn)(void *ctx, const srv_job_view *v);
int store_list(store *st, int status, int64_t before_seq, int limit,
               store_list_fn fn, void *ctx, int *more);
int store_count_by_status(store *st, int64_t counts[SRV_JOB_NSTATUS]);

/* Path of a job's result file into buf. */
void store_result_path(const store *st, const char *id, char *buf, size_t size);
/* Writes the result durably: temp file, fsync, rename, fsync(dir). */
int store_write_result(store *st, const char *id, const char *text, size_t len);
void store_remove_result(store *st, const char *id);

#endif
