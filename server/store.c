/* server/store.c - see store.h. */
#include "server/store.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

enum {
    Q_INSERT, Q_GET, Q_IDEM, Q_CACHED, Q_RUNNING, Q_REQUEUE, Q_FINISH, Q_DISMISS,
    Q_ACTIVE, Q_LIST, Q_LIST_STATUS, Q_COUNT, Q_N
};

static const char *const sql_text[Q_N] = {
    [Q_INSERT] = "INSERT INTO jobs(id, status, progress, created, analysis, request,"
                 " request_hash, idem_key) VALUES(?1, 'accepted', 0, ?2, ?3, ?4, ?5, ?6)",
    [Q_GET] = "SELECT id, seq, status, progress, created, started, finished, analysis,"
              " request_hash, error, result_path FROM jobs WHERE id = ?1",
    [Q_IDEM] = "SELECT id, request_hash FROM jobs WHERE idem_key = ?1",
    [Q_CACHED] = "SELECT id FROM jobs WHERE request_hash = ?1 AND status = 'successful'"
                 " ORDER BY seq DESC LIMIT 1",
    [Q_RUNNING] = "UPDATE jobs SET status = 'running', started = ?2"
                  " WHERE id = ?1 AND status IN ('accepted', 'running')",
    [Q_REQUEUE] = "UPDATE jobs SET status = 'accepted', started = NULL, progress = 0"
                  " WHERE id = ?1 AND status IN ('accepted', 'running')",
    [Q_FINISH] = "UPDATE jobs SET status = ?2, finished = ?3, error = ?4, result_path = ?5,"
                 " progress = ?6 WHERE id = ?1 AND status IN ('accepted', 'running')",
    [Q_DISMISS] = "UPDATE jobs SET status = 'dismissed', finished = COALESCE(finished, ?2),"
                  " result_path = NULL WHERE id = ?1 AND status <> 'dismissed'",
    [Q_ACTIVE] = "SELECT id, seq, status, progress, created, started, finished, analysis,"
                 " request_hash, error, result_path, request FROM jobs"
                 " WHERE status IN ('accepted', 'running') ORDER BY seq",
    [Q_LIST] = "SELECT id, seq, status, progress, created, started, finished, analysis,"
               " request_hash, error, result_path FROM jobs WHERE seq < ?1"
               " ORDER BY seq DESC LIMIT ?2",
    [Q_LIST_STATUS] = "SELECT id, seq, status, progress, created, started, finished,"
                      " analysis, request_hash, error, result_path FROM jobs"
                      " WHERE seq < ?1 AND status = ?3 ORDER BY seq DESC LIMIT ?2",
    [Q_COUNT] = "SELECT status, count(*) FROM jobs GROUP BY status",
};

static const char schema[] =
    "CREATE TABLE IF NOT EXISTS jobs ("
    " seq INTEGER PRIMARY KEY AUTOINCREMENT,"
    " id TEXT NOT NULL UNIQUE,"
    " status TEXT NOT NULL,"
    " progress INTEGER NOT NULL DEFAULT 0,"
    " created INTEGER NOT NULL,"
    " started INTEGER,"
    " finished INTEGER,"
    " analysis TEXT NOT NULL,"
    " request TEXT NOT NULL,"
    " request_hash TEXT NOT NULL,"
    " idem_key TEXT UNIQUE,"
    " error TEXT,"
    " result_path TEXT);"
    "CREATE INDEX IF NOT EXISTS jobs_hash ON jobs(request_hash, status);"
    "CREATE INDEX IF NOT EXISTS jobs_status ON jobs(status, seq);";

struct store {
    pthread_mutex_t lock;
    sqlite3 *db;
    sqlite3_stmt *q[Q_N];
    char *dir;
    char *results_dir;
};

static int make_dir(const char *path)
{
    if (mkdir(path, 0750) == 0 || errno == EEXIST)
        return 0;
    return -errno;
}

/* Temp files of results whose write a crash interrupted: their jobs are
 * still accepted or running and will write them again. */
static void remove_temp_files(const char *results_dir)
{
    DIR *d = opendir(results_dir);
    if (d == NULL)
        return;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        size_t n = strlen(e->d_name);
        if (e->d_name[0] == '.' && n > 4 && strcmp(e->d_name + n - 4, ".tmp") == 0)
            unlinkat(dirfd(d), e->d_name, 0);
    }
    closedir(d);
}

int store_open(const char *dir, store **out, char *err, size_t errsz)
{
    store *st = calloc(1, sizeof *st);
    char path[4096];
    int rc;
    if (st == NULL) {
        snprintf(err, errsz, "out of memory");
        return STORE_ERROR;
    }
    pthread_mutex_init(&st->lock, NULL);
    st->dir = strdup(dir);
    snprintf(path, sizeof path, "%s/results", dir);
    st->results_dir = strdup(path);
    if (st->dir == NULL || st->results_dir == NULL) {
        snprintf(err, errsz, "out of memory");
        goto fail;
    }
    if ((rc = make_dir(dir)) != 0 || (rc = make_dir(st->results_dir)) != 0) {
        snprintf(err, errsz, "cannot create %s: %s", path, strerror(-rc));
        goto fail;
    }
    remove_temp_files(st->results_dir);
    snprintf(path, sizeof path, "%s/rotord.db", dir);
    if (sqlite3_open_v2(path, &st->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                                           SQLITE_OPEN_NOMUTEX, NULL) != SQLITE_OK) {
        snprintf(err, errsz, "cannot open %s: %s", path,
                 st->db ? sqlite3_errmsg(st->db) : "out of memory");
        goto fail;
    }
    sqlite3_busy_timeout(st->db, 5000);
    /* WAL: readers never block the writer, and a crash at any moment
     * leaves a consistent database.  FULL: a commit (the accepted job) is
     * on disk before the 202 goes out. */
    char *msg = NULL;
    if (sqlite3_exec(st->db, "PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL;", NULL,
                     NULL, &msg) != SQLITE_OK ||
        sqlite3_exec(st->db, schema, NULL, NULL, &msg) != SQLITE_OK) {
        snprintf(err, errsz, "cannot initialise %s: %s", path, msg ? msg : "?");
        sqlite3_free(msg);
        goto fail;
    }
    for (int i = 0; i < Q_N; i++) {
        if (sqlite3_prepare_v2(st->db, sql_text[i], -1, &st->q[i], NULL) != SQLITE_OK) {
            snprintf(err, errsz, "cannot prepare statement %d: %s", i,
                     sqlite3_errmsg(st->db));
            goto fail;
        }
    }
    *out = st;
    return STORE_OK;
fail:
    store_close(st);
    return STORE_ERROR;
}

void store_close(store *st)
{
    if (st == NULL)
        return;
    for (int i = 0; i < Q_N; i++)
        sqlite3_finalize(st->q[i]);
    if (st->db != NULL) {
        /* Fold the WAL back so the data dir is one file at rest. */
        sqlite3_exec(st->db, "PRAGMA wal_checkpoint(TRUNCATE);", NULL, NULL, NULL);
        sqlite3_close(st->db);
    }
    pthread_mutex_destroy(&st->lock);
    free(st->dir);
    free(st->results_dir);
    free(st);
}

static void bind_text(sqlite3_stmt *s, int i, const char *t)
{
    if (t == NULL)
        sqlite3_bind_null(s, i);
    else
        sqlite3_bind_text(s, i, t, -1, SQLITE_TRANSIENT);
}

static void copy_col(sqlite3_stmt *s, int col, char *buf, size_t size)
{
    const unsigned char *t = sqlite3_column_text(s, col);
    snprintf(buf, size, "%s", t ? (const char *)t : "");
}

/* Columns 0..10 of Q_GET / Q_LIST into v. */
static int row_view(sqlite3_stmt *s, srv_job_view *v)
{
    memset(v, 0, sizeof *v);
    copy_col(s, 0, v->id, sizeof v->id);
    v->seq = sqlite3_column_int64(s, 1);
    const unsigned char *status = sqlite3_column_text(s, 2);
    int st = status ? srv_job_status_parse((const char *)status) : -1;
    v->status = st < 0 ? SRV_JOB_FAILED : (srv_job_status)st;
    v->progress = sqlite3_column_int(s, 3);
    v->created_ms = sqlite3_column_int64(s, 4);
    v->started_ms = sqlite3_column_int64(s, 5);
    v->finished_ms = sqlite3_column_int64(s, 6);
    copy_col(s, 7, v->analysis, sizeof v->analysis);
    copy_col(s, 8, v->request_hash, sizeof v->request_hash);
    const unsigned char *error = sqlite3_column_text(s, 9);
    if (error != NULL && (v->error = strdup((const char *)error)) == NULL)
        return STORE_ERROR;
    v->has_result = sqlite3_column_type(s, 10) != SQLITE_NULL;
    return STORE_OK;
}

int store_insert(store *st, const store_new_job *job, int64_t *seq)
{
    int ret;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_INSERT];
    bind_text(s, 1, job->id);
    sqlite3_bind_int64(s, 2, job->created_ms);
    bind_text(s, 3, job->analysis);
    bind_text(s, 4, job->request);
    bind_text(s, 5, job->request_hash);
    bind_text(s, 6, job->idem_key);
    int rc = sqlite3_step(s);
    if (rc == SQLITE_DONE) {
        ret = STORE_OK;
        if (seq != NULL)
            *seq = sqlite3_last_insert_rowid(st->db);
    } else if (sqlite3_extended_errcode(st->db) == SQLITE_CONSTRAINT_UNIQUE) {
        ret = STORE_EXISTS;
    } else {
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_get(store *st, const char *id, srv_job_view *v)
{
    int ret = STORE_NOTFOUND;
    memset(v, 0, sizeof *v);   /* clearing is safe whatever the outcome */
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_GET];
    bind_text(s, 1, id);
    int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW)
        ret = row_view(s, v);
    else if (rc != SQLITE_DONE)
        ret = STORE_ERROR;
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_find_idem(store *st, const char *key, char *id, char *hash)
{
    int ret = STORE_NOTFOUND;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_IDEM];
    bind_text(s, 1, key);
    int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        copy_col(s, 0, id, SRV_ID_LEN + 1);
        copy_col(s, 1, hash, 65);
        ret = STORE_OK;
    } else if (rc != SQLITE_DONE) {
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_find_cached(store *st, const char *hash, char *id)
{
    int ret = STORE_NOTFOUND;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_CACHED];
    bind_text(s, 1, hash);
    int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        copy_col(s, 0, id, SRV_ID_LEN + 1);
        ret = STORE_OK;
    } else if (rc != SQLITE_DONE) {
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

/* Runs an UPDATE statement already bound; returns rows changed or -1. */
static int run_update(store *st, sqlite3_stmt *s)
{
    int rc = sqlite3_step(s);
    int ret = rc == SQLITE_DONE ? sqlite3_changes(st->db) : STORE_ERROR;
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    return ret;
}

/* The running mark is the one write that needs no fsync of its own: lost
 * in a crash, the job is still accepted and is queued again at start, as
 * a running one would be.  So it commits with synchronous=NORMAL (in WAL
 * mode: no fsync; the next FULL commit syncs its frame too) and saves one
 * fsync per job on the way to its result (bench/daemon.py). */
int store_set_running(store *st, const char *id, int64_t started_ms)
{
    pthread_mutex_lock(&st->lock);
    sqlite3_exec(st->db, "PRAGMA synchronous=NORMAL;", NULL, NULL, NULL);
    sqlite3_stmt *s = st->q[Q_RUNNING];
    bind_text(s, 1, id);
    sqlite3_bind_int64(s, 2, started_ms);
    int ret = run_update(st, s);
    sqlite3_exec(st->db, "PRAGMA synchronous=FULL;", NULL, NULL, NULL);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_requeue(store *st, const char *id)
{
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_REQUEUE];
    bind_text(s, 1, id);
    int ret = run_update(st, s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_finish(store *st, const char *id, srv_job_status status, int64_t finished_ms,
                 const char *problem)
{
    char rel[64];
    snprintf(rel, sizeof rel, "results/%s.json", id);
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_FINISH];
    bind_text(s, 1, id);
    bind_text(s, 2, srv_job_status_name(status));
    sqlite3_bind_int64(s, 3, finished_ms);
    bind_text(s, 4, problem);
    bind_text(s, 5, status == SRV_JOB_SUCCESSFUL ? rel : NULL);
    sqlite3_bind_int(s, 6, status == SRV_JOB_SUCCESSFUL ? 100 : 0);
    int ret = run_update(st, s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_dismiss(store *st, const char *id, int64_t finished_ms)
{
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_DISMISS];
    bind_text(s, 1, id);
    sqlite3_bind_int64(s, 2, finished_ms);
    int ret = run_update(st, s);
    pthread_mutex_unlock(&st->lock);
    if (ret == 0) {
        srv_job_view v;
        int rc = store_get(st, id, &v);
        srv_job_view_clear(&v);
        if (rc != STORE_OK)
            return rc;
    }
    return ret;
}

int store_load_active(store *st, store_active_fn fn, void *ctx)
{
    int ret = STORE_OK;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_ACTIVE];
    int rc;
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        srv_job_view v;
        if (row_view(s, &v) != STORE_OK) {
            ret = STORE_ERROR;
            break;
        }
        const unsigned char *req = sqlite3_column_text(s, 11);
        int cb = fn(ctx, &v, req ? (const char *)req : "");
        srv_job_view_clear(&v);
        if (cb != 0) {
            ret = STORE_ERROR;
            break;
        }
    }
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        ret = STORE_ERROR;
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_list(store *st, int status, int64_t before_seq, int limit, store_list_fn fn,
               void *ctx, int *more)
{
    int ret = STORE_OK, n = 0, rc;
    *more = 0;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[status < 0 ? Q_LIST : Q_LIST_STATUS];
    sqlite3_bind_int64(s, 1, before_seq > 0 ? before_seq : INT64_MAX);
    sqlite3_bind_int(s, 2, limit + 1);
    if (status >= 0)
        bind_text(s, 3, srv_job_status_name((srv_job_status)status));
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        if (n == limit) {
            *more = 1;
            break;
        }
        srv_job_view v;
        if (row_view(s, &v) != STORE_OK) {
            ret = STORE_ERROR;
            break;
        }
        int cb = fn(ctx, &v);
        srv_job_view_clear(&v);
        n++;
        if (cb != 0) {
            ret = STORE_ERROR;
            break;
        }
    }
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        ret = STORE_ERROR;
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_count_by_status(store *st, int64_t counts[SRV_JOB_NSTATUS])
{
    int ret = STORE_OK, rc;
    memset(counts, 0, sizeof(int64_t) * SRV_JOB_NSTATUS);
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_COUNT];
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
        const unsigned char *name = sqlite3_column_text(s, 0);
        int i = name ? srv_job_status_parse((const char *)name) : -1;
        if (i >= 0)
            counts[i] = sqlite3_column_int64(s, 1);
    }
    if (rc != SQLITE_DONE)
        ret = STORE_ERROR;
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

void store_result_path(const store *st, const char *id, char *buf, size_t size)
{
    snprintf(buf, size, "%s/%s.json", st->results_dir, id);
}

/* The rdbSave sequence: the file is complete on disk before its name
 * appears, and the name is on disk before the row says successful. */
int store_write_result(store *st, const char *id, const char *text, size_t len)
{
    char tmp[4200], path[4200];
    int fd = -1, dfd = -1, err = 0;
    snprintf(tmp, sizeof tmp, "%s/.%s.tmp", st->results_dir, id);
    store_result_path(st, id, path, sizeof path);
    fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
    if (fd < 0)
        return -errno;
    size_t off = 0;
    while (off < len) {
        ssize_t n = write(fd, text + off, len - off);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            err = n < 0 ? -errno : -EIO;
            goto fail;
        }
        off += (size_t)n;
    }
    if (fsync(fd) != 0) {
        err = -errno;
        goto fail;
    }
    if (close(fd) != 0) {
        fd = -1;
        err = -errno;
        goto fail;
    }
    fd = -1;
    if (rename(tmp, path) != 0) {
        err = -errno;
        goto fail;
    }
    dfd = open(st->results_dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd < 0 || fsync(dfd) != 0) {
        err = -errno;
        goto fail;
    }
    close(dfd);
    return 0;
fail:
    if (fd >= 0)
        close(fd);
    if (dfd >= 0)
        close(dfd);
    unlink(tmp);
    return err;
}

void store_remove_result(store *st, const char *id)
{
    char path[4200];
    store_result_path(st, id, path, sizeof path);
    unlink(path);
}
