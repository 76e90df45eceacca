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
    STORE_EXISTS = 2,   /* the idempotency key is taken, or the same request is active */
    STORE_ERROR = -1
};

/* Creates dir and dir/results when missing (0750), opens dir/rotord.db
 * (created 0640; its WAL and shm inherit that), adds the columns of this
 * version to an older database, and runs PRAGMA quick_check: a damaged
 * database is STORE_ERROR with the check's first line in err.  Allocates
 * *out (store_close).  A store that opens but cannot be written (read-only
 * media, a full disk) opens all the same with store_writable() 0. */
int store_open(const char *dir, store **out, char *err, size_t errsz);
/* Finalises the statements and closes the database; NULL is a no-op. */
void store_close(store *st);

/* Health.  A write that fails for want of space or permission (SQLite's
 * FULL, IOERR, READONLY, CANTOPEN; ENOSPC, EDQUOT, EROFS, EACCES, EPERM,
 * EIO for files) marks the store unwritable until store_probe succeeds; an
 * SQLITE_CORRUPT answer marks it damaged for good (restart to check). */
int store_writable(store *st);
int store_damaged(store *st);
/* Tries a small durable write of each kind (a file in results/, a row);
 * marks the store writable again when both work.  1 writable, 0 not. */
int store_probe(store *st);

typedef struct store_new_job {
    const char *id;
    int64_t created_ms;
    const char *analysis;
    const char *request;       /* canonical request text */
    const char *request_hash;
    const char *owner;         /* token name; "" without tokens */
    const char *idem_key;      /* NULL: none (unique per owner) */
    const char *name;          /* NULL: none */
    const char *tags;          /* JSON array text, NULL: none */
    const char *params;        /* key parameters, JSON object text */
} store_new_job;

/* Commits an accepted job (durable when it returns STORE_OK); *seq gets
 * its listing sequence number.  STORE_EXISTS when the owner's idem_key is
 * taken or the owner has the same request accepted or running. */
int store_insert(store *st, const store_new_job *job, int64_t *seq);

/* A successful job of another owner's, shared: a new job of owner's own
 * (new_id), successful at once, its result file a hard link to the
 * other's (verified length and hash copied).  STORE_OK or STORE_ERROR. */
int store_share(store *st, const srv_job_view *from, const char *new_id, const char *owner,
                const store_new_job *job, int64_t now_ms);

/* Fills v (srv_job_view_clear it afterwards, whatever the outcome). */
int store_get(store *st, const char *id, srv_job_view *v);
/* The job's canonical request text (allocates *text). */
int store_request_text(store *st, const char *id, char **text);
/* The job id (33 bytes) and request hash (65 bytes) for an owner's key. */
int store_find_idem(store *st, const char *owner, const char *key, char *id, char *hash);
/* The owner's accepted or running job with this request hash. */
int store_find_active(store *st, const char *owner, const char *hash, char *id);
/* The engine the jobs finished from now on were computed by (copied; NULL:
 * none, and nothing is found in the cache).  Once, before the store is
 * used by more than one thread (rotord's main, before the workers). */
int store_set_engine(store *st, const char *engine);
/* A successful job with this request hash whose result the engine set
 * with store_set_engine computed: the owner's own first (newest), else
 * anybody's (owner NULL: anybody's). */
int store_find_cached(store *st, const char *owner, const char *hash, char *id);

int store_set_running(store *st, const char *id, int64_t started_ms);
/* Back to accepted (restart, drain). */
int store_requeue(store *st, const char *id);
/* A successful job whose result file is damaged or gone: back to accepted
 * (its result forgotten, the file removed) to run again.  1 when it
 * changed, 0 when it was no longer successful, STORE_ERROR. */
int store_rerun(store *st, const char *id);
/* A daemon start found the job running: counts it; the new count. */
int store_note_crash(store *st, const char *id);
/* Marks an active job successful (result file already durable: its length
 * and SHA-256 recorded) or failed with a problem document.  Returns 1 when
 * updated, 0 when the job was no longer active (dismissed meanwhile),
 * STORE_ERROR. */
int store_finish(store *st, const char *id, srv_job_status status, int64_t finished_ms,
                 const char *problem, int64_t result_len, const char *result_sha256);
/* Marks any job dismissed.  Returns 1 when it changed, 0 when it already
 * was dismissed, STORE_NOTFOUND, STORE_ERROR. */
int store_dismiss(store *st, const char *id, int64_t finished_ms);

/* Calls fn for every accepted or running job in submission order. */
typedef int (*store_active_fn)(void *ctx, const srv_job_view *v, const char *request);
int store_load_active(store *st, store_active_fn fn, void *ctx);

/* What a listing selects; NULL members select anything. */
typedef struct store_filter {
    int status;                /* -1: any */
    const char *owner;
    const char *analysis, *name, *tag;
    const char *id_prefix;     /* lower-case hex digits */
} store_filter;

/* Newest first: jobs with seq < before_seq (0: from the newest) that pass
 * f, at most limit; fn per job.  *more is set when another page exists. */
typedef int (*store_list_fn)(void *ctx, const srv_job_view *v);
int store_list(store *st, const store_filter *f, int64_t before_seq, int limit,
               store_list_fn fn, void *ctx, int *more);
int store_count_by_status(store *st, int64_t counts[SRV_JOB_NSTATUS]);

/* Retention: deletes finished jobs (successful, failed, dismissed; never
 * accepted or running), their rows and result files, oldest first: those
 * finished before cutoff_ms (0: none by age), then more while the store
 * holds more than max_bytes (0: no bound).  *evicted gets the number
 * deleted, *bytes the store's size after (result files + database pages in
 * use).  STORE_OK or STORE_ERROR. */
int store_evict(store *st, int64_t cutoff_ms, int64_t max_bytes, int *evicted, int64_t *bytes);

/* Path of a job's result file into buf. */
void store_result_path(const store *st, const char *id, char *buf, size_t size);
/* Writes the result durably: temp file, fsync, rename, fsync(dir); its
 * SHA-256 into sha256 (65 bytes).  0 or -errno. */
int store_write_result(store *st, const char *id, const char *text, size_t len,
                       char *sha256);
/* Opens a job's result file for reading after checking it against the
 * length and SHA-256 recorded at write: the descriptor (the caller closes
 * it), -ENOENT when it is gone, -EBADMSG when it differs, another -errno. */
int store_open_result(store *st, const srv_job_view *v);
void store_remove_result(store *st, const char *id);

#endif
