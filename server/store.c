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

#include <openssl/evp.h>

#include "server/log.h"

/* The columns of a job view, in row_view's order. */
#define VIEW_COLS                                                                  \
    "id, seq, status, progress, created, started, finished, analysis, request_hash," \
    " error, result_path, owner, name, tags, params, result_len, result_sha256, crashes"

enum {
    Q_INSERT, Q_GET, Q_IDEM, Q_ACTIVE_HASH, Q_CACHED_OWN, Q_CACHED_ANY, Q_RUNNING,
    Q_REQUEUE, Q_RERUN, Q_CRASH, Q_FINISH, Q_DISMISS, Q_ACTIVE, Q_COUNT, Q_PROBE,
    Q_OLDEST, Q_DELETE, Q_RESULT_BYTES, Q_REQUEST, Q_N
};

static const char *const sql_text[Q_N] = {
    [Q_INSERT] = "INSERT INTO jobs(id, status, progress, created, analysis, request,"
                 " request_hash, owner, idem, name, tags, params, started, finished,"
                 " result_path, result_len, result_sha256, engine)"
                 " VALUES(?1, ?12, ?13, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?11,"
                 " ?14, ?15, ?16, ?17)",
    [Q_GET] = "SELECT " VIEW_COLS " FROM jobs WHERE id = ?1",
    [Q_IDEM] = "SELECT id, request_hash FROM jobs WHERE owner = ?1 AND idem = ?2",
    [Q_ACTIVE_HASH] = "SELECT id FROM jobs WHERE owner = ?1 AND request_hash = ?2"
                      " AND status IN ('accepted', 'running') ORDER BY seq LIMIT 1",
    [Q_CACHED_OWN] = "SELECT id FROM jobs WHERE request_hash = ?1 AND status = 'successful'"
                     " AND engine = ?3 AND owner = ?2 ORDER BY seq DESC LIMIT 1",
    [Q_CACHED_ANY] = "SELECT id FROM jobs WHERE request_hash = ?1 AND status = 'successful'"
                     " AND engine = ?3 ORDER BY seq DESC LIMIT 1",
    [Q_RUNNING] = "UPDATE jobs SET status = 'running', started = ?2"
                  " WHERE id = ?1 AND status IN ('accepted', 'running')",
    [Q_REQUEUE] = "UPDATE jobs SET status = 'accepted', started = NULL, progress = 0"
                  " WHERE id = ?1 AND status IN ('accepted', 'running')",
    [Q_RERUN] = "UPDATE jobs SET status = 'accepted', started = NULL, finished = NULL,"
                " progress = 0, result_path = NULL, result_len = NULL, result_sha256 = NULL,"
                " engine = NULL"
                " WHERE id = ?1 AND status = 'successful'",
    [Q_CRASH] = "UPDATE jobs SET crashes = crashes + 1 WHERE id = ?1 RETURNING crashes",
    [Q_FINISH] = "UPDATE jobs SET status = ?2, finished = ?3, error = ?4, result_path = ?5,"
                 " progress = ?6, result_len = ?7, result_sha256 = ?8, engine = ?9"
                 " WHERE id = ?1 AND status IN ('accepted', 'running')",
    [Q_DISMISS] = "UPDATE jobs SET status = 'dismissed', finished = COALESCE(finished, ?2),"
                  " result_path = NULL WHERE id = ?1 AND status <> 'dismissed'",
    [Q_ACTIVE] = "SELECT " VIEW_COLS ", request FROM jobs"
                 " WHERE status IN ('accepted', 'running') ORDER BY seq",
    [Q_COUNT] = "SELECT status, count(*) FROM jobs GROUP BY status",
    [Q_PROBE] = "INSERT OR REPLACE INTO probe(k, v) VALUES(1, ?1)",
    [Q_OLDEST] = "SELECT id, finished, COALESCE(result_len, 0), result_path IS NOT NULL"
                 " FROM jobs WHERE status IN ('successful', 'failed', 'dismissed')"
                 " ORDER BY finished, seq LIMIT 64",
    [Q_DELETE] = "DELETE FROM jobs WHERE id = ?1 AND status IN"
                 " ('successful', 'failed', 'dismissed')",
    [Q_RESULT_BYTES] = "SELECT COALESCE(sum(result_len), 0) FROM jobs"
                       " WHERE result_path IS NOT NULL",
    [Q_REQUEST] = "SELECT request FROM jobs WHERE id = ?1",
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
    " idem_key TEXT UNIQUE,"   /* before owners: kept, no longer written */
    " error TEXT,"
    " result_path TEXT);"
    "CREATE TABLE IF NOT EXISTS probe (k INTEGER PRIMARY KEY, v INTEGER);";

/* Columns added since the first version: ALTER TABLE adds what an older
 * database lacks. */
static const struct {
    const char *name, *decl;
} added_columns[] = {
    {"owner", "TEXT NOT NULL DEFAULT ''"},
    {"idem", "TEXT"},
    {"name", "TEXT"},
    {"tags", "TEXT"},
    {"params", "TEXT"},
    {"result_len", "INTEGER"},
    {"result_sha256", "TEXT"},
    {"crashes", "INTEGER NOT NULL DEFAULT 0"},
    /* the engine (api_engine_id) that computed a successful job's result:
     * the cache matches it; older rows have none and are never served */
    {"engine", "TEXT"},
};

static const char indexes[] =
    "CREATE INDEX IF NOT EXISTS jobs_hash ON jobs(request_hash, status);"
    "CREATE INDEX IF NOT EXISTS jobs_status ON jobs(status, seq);"
    "CREATE INDEX IF NOT EXISTS jobs_owner ON jobs(owner, seq);"
    "CREATE INDEX IF NOT EXISTS jobs_finished ON jobs(finished);"
    "CREATE UNIQUE INDEX IF NOT EXISTS jobs_owner_idem ON jobs(owner, idem)"
    " WHERE idem IS NOT NULL;";
/* One accepted or running job per owner and request (issue 17: 7): a
 * second identical POST hits this constraint and joins the first. */
static const char active_index[] =
    "CREATE UNIQUE INDEX IF NOT EXISTS jobs_active_hash ON jobs(owner, request_hash)"
    " WHERE status IN ('accepted', 'running');";

struct store {
    pthread_mutex_t lock;
    sqlite3 *db;
    sqlite3_stmt *q[Q_N];
    char *dir;
    char *results_dir;
    _Atomic int unwritable;    /* a write failed for want of space or permission */
    _Atomic int damaged;       /* SQLite said the database is corrupt */
    char *engine;              /* the engine results are computed by (NULL: none) */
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

/* Classifies an SQLite result: marks the store unwritable or damaged. */
static void note_sqlite(store *st, int rc)
{
    int primary = rc & 0xff;
    if (primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB) {
        if (!st->damaged)
            srv_log(SRV_LOG_ERROR, "store: the database is damaged (%s); restore it from a "
                    "backup (docs/operations.md)", sqlite3_errstr(rc));
        st->damaged = 1;
    } else if (primary == SQLITE_FULL || primary == SQLITE_IOERR ||
               primary == SQLITE_READONLY || primary == SQLITE_CANTOPEN) {
        if (!st->unwritable)
            srv_log(SRV_LOG_ERROR, "store: cannot write the database (%s); new jobs are "
                    "refused until it can", sqlite3_errstr(rc));
        st->unwritable = 1;
    }
}

static void note_errno(store *st, int err)
{
    if (err == ENOSPC || err == EDQUOT || err == EROFS || err == EACCES || err == EPERM ||
        err == EIO) {
        if (!st->unwritable)
            srv_log(SRV_LOG_ERROR, "store: cannot write results (%s); new jobs are refused "
                    "and finished ones wait until it can", strerror(err));
        st->unwritable = 1;
    }
}

int store_writable(store *st) { return !st->unwritable && !st->damaged; }
int store_damaged(store *st) { return st->damaged; }

static int has_column(sqlite3 *db, const char *name)
{
    sqlite3_stmt *s;
    int found = 0;
    if (sqlite3_prepare_v2(db, "SELECT name FROM pragma_table_info('jobs')", -1, &s, NULL) !=
        SQLITE_OK)
        return -1;
    while (sqlite3_step(s) == SQLITE_ROW)
        found |= strcmp((const char *)sqlite3_column_text(s, 0), name) == 0;
    sqlite3_finalize(s);
    return found;
}

/* Schema of this version onto any older database. */
static int migrate(sqlite3 *db, char *err, size_t errsz)
{
    char *msg = NULL, sql[256];
    if (sqlite3_exec(db, schema, NULL, NULL, &msg) != SQLITE_OK)
        goto fail;
    for (size_t i = 0; i < sizeof added_columns / sizeof added_columns[0]; i++) {
        int have = has_column(db, added_columns[i].name);
        if (have < 0)
            goto fail;
        if (have)
            continue;
        snprintf(sql, sizeof sql, "ALTER TABLE jobs ADD COLUMN %s %s", added_columns[i].name,
                 added_columns[i].decl);
        if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK)
            goto fail;
        if (strcmp(added_columns[i].name, "idem") == 0 &&
            sqlite3_exec(db, "UPDATE jobs SET idem = idem_key WHERE idem_key IS NOT NULL",
                         NULL, NULL, &msg) != SQLITE_OK)
            goto fail;
    }
    if (sqlite3_exec(db, indexes, NULL, NULL, &msg) != SQLITE_OK)
        goto fail;
    if (sqlite3_exec(db, active_index, NULL, NULL, &msg) != SQLITE_OK) {
        /* an older database may hold the same request active twice: then
         * joining is done by lookup only, without the constraint */
        srv_log(SRV_LOG_WARN, "store: no unique index of active requests (%s)",
                msg ? msg : "?");
        sqlite3_free(msg);
        msg = NULL;
    }
    return 0;
fail:
    snprintf(err, errsz, "cannot initialise the database: %s",
             msg ? msg : sqlite3_errmsg(db));
    sqlite3_free(msg);
    return -1;
}

/* PRAGMA quick_check: 0 when "ok", else its first line in err. */
static int quick_check(sqlite3 *db, char *err, size_t errsz)
{
    sqlite3_stmt *s;
    int rc = sqlite3_prepare_v2(db, "PRAGMA quick_check", -1, &s, NULL);
    if (rc != SQLITE_OK) {
        snprintf(err, errsz, "quick_check: %s", sqlite3_errmsg(db));
        return -1;
    }
    rc = sqlite3_step(s);
    const unsigned char *line = rc == SQLITE_ROW ? sqlite3_column_text(s, 0) : NULL;
    int ok = line != NULL && strcmp((const char *)line, "ok") == 0;
    if (!ok)
        snprintf(err, errsz, "quick_check: %s", line ? (const char *)line : sqlite3_errmsg(db));
    sqlite3_finalize(s);
    return ok ? 0 : -1;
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
    /* created here with the results' mode: SQLite gives its WAL and shm
     * files the database's permissions */
    int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0640);
    if (fd >= 0)
        close(fd);
    if (sqlite3_open_v2(path, &st->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                                           SQLITE_OPEN_NOMUTEX, NULL) != SQLITE_OK) {
        snprintf(err, errsz, "cannot open %s: %s", path,
                 st->db ? sqlite3_errmsg(st->db) : "out of memory");
        goto fail;
    }
    sqlite3_busy_timeout(st->db, 5000);
    if (quick_check(st->db, err, errsz) != 0)
        goto fail;
    /* WAL: readers never block the writer, and a crash at any moment
     * leaves a consistent database.  FULL: a commit (the accepted job) is
     * on disk before the 202 goes out. */
    char *msg = NULL;
    if (sqlite3_exec(st->db, "PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL;", NULL,
                     NULL, &msg) != SQLITE_OK) {
        snprintf(err, errsz, "cannot initialise %s: %s", path, msg ? msg : "?");
        sqlite3_free(msg);
        goto fail;
    }
    if (migrate(st->db, err, errsz) != 0)
        goto fail;
    for (int i = 0; i < Q_N; i++) {
        if (sqlite3_prepare_v2(st->db, sql_text[i], -1, &st->q[i], NULL) != SQLITE_OK) {
            snprintf(err, errsz, "cannot prepare statement %d: %s", i,
                     sqlite3_errmsg(st->db));
            goto fail;
        }
    }
    if (!store_probe(st))
        srv_log(SRV_LOG_ERROR, "store: %s cannot be written: not ready until it can", dir);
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
    free(st->engine);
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

static int dup_col(sqlite3_stmt *s, int col, char **out)
{
    const unsigned char *t = sqlite3_column_text(s, col);
    *out = NULL;
    if (t != NULL && (*out = strdup((const char *)t)) == NULL)
        return -1;
    return 0;
}

/* The VIEW_COLS columns into v. */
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
    v->has_result = sqlite3_column_type(s, 10) != SQLITE_NULL;
    copy_col(s, 11, v->owner, sizeof v->owner);
    v->result_len = sqlite3_column_type(s, 15) == SQLITE_NULL ? -1 : sqlite3_column_int64(s, 15);
    copy_col(s, 16, v->result_sha256, sizeof v->result_sha256);
    v->crashes = sqlite3_column_int(s, 17);
    if (dup_col(s, 9, &v->error) != 0 || dup_col(s, 12, &v->name) != 0 ||
        dup_col(s, 13, &v->tags) != 0 || dup_col(s, 14, &v->params) != 0) {
        srv_job_view_clear(v);
        return STORE_ERROR;
    }
    return STORE_OK;
}

/* Steps a bound statement that returns no rows; resets it.  SQLite's code. */
static int step_done(store *st, sqlite3_stmt *s)
{
    int rc = sqlite3_step(s);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW)
        rc = sqlite3_extended_errcode(st->db);
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW && (rc & 0xff) != SQLITE_CONSTRAINT)
        note_sqlite(st, rc);
    return rc;
}

static void bind_new_job(sqlite3_stmt *s, const store_new_job *job)
{
    bind_text(s, 1, job->id);
    sqlite3_bind_int64(s, 2, job->created_ms);
    bind_text(s, 3, job->analysis);
    bind_text(s, 4, job->request);
    bind_text(s, 5, job->request_hash);
    bind_text(s, 6, job->owner ? job->owner : "");
    bind_text(s, 7, job->idem_key);
    bind_text(s, 8, job->name);
    bind_text(s, 9, job->tags);
    bind_text(s, 10, job->params);
}

int store_insert(store *st, const store_new_job *job, int64_t *seq)
{
    int ret;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_INSERT];
    bind_new_job(s, job);
    sqlite3_bind_null(s, 11);
    bind_text(s, 12, "accepted");
    sqlite3_bind_int(s, 13, 0);
    sqlite3_bind_null(s, 17);
    int rc = step_done(st, s);
    if (rc == SQLITE_DONE) {
        ret = STORE_OK;
        if (seq != NULL)
            *seq = sqlite3_last_insert_rowid(st->db);
    } else if ((rc & 0xff) == SQLITE_CONSTRAINT) {
        ret = STORE_EXISTS;
    } else {
        ret = STORE_ERROR;
    }
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_share(store *st, const srv_job_view *from, const char *new_id, const char *owner,
                const store_new_job *job, int64_t now_ms)
{
    char src[4200], dst[4200], rel[64];
    store_result_path(st, from->id, src, sizeof src);
    store_result_path(st, new_id, dst, sizeof dst);
    if (link(src, dst) != 0) {
        note_errno(st, errno);
        return STORE_ERROR;
    }
    int dfd = open(st->results_dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    int synced = dfd >= 0 && fsync(dfd) == 0;
    if (dfd >= 0)
        close(dfd);
    if (!synced) {
        note_errno(st, errno);
        unlink(dst);
        return STORE_ERROR;
    }
    snprintf(rel, sizeof rel, "results/%s.json", new_id);
    store_new_job nj = *job;
    nj.id = new_id;
    nj.owner = owner;
    nj.idem_key = NULL;   /* the key, if any, stays free for a job of its own */
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_INSERT];
    bind_new_job(s, &nj);
    sqlite3_bind_int64(s, 11, now_ms);
    bind_text(s, 12, "successful");
    sqlite3_bind_int(s, 13, 100);
    bind_text(s, 14, rel);
    sqlite3_bind_int64(s, 15, from->result_len);
    bind_text(s, 16, from->result_sha256);
    bind_text(s, 17, st->engine);
    int rc = step_done(st, s);
    pthread_mutex_unlock(&st->lock);
    if (rc != SQLITE_DONE) {
        unlink(dst);
        return STORE_ERROR;
    }
    return STORE_OK;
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
    else if (rc != SQLITE_DONE) {
        note_sqlite(st, sqlite3_extended_errcode(st->db));
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

/* A one-row lookup: the row's column 0 (and 1 into second) as text. */
static int find_one(store *st, int q, const char *a, const char *b, const char *c,
                    char *first, size_t n1, char *second, size_t n2)
{
    int ret = STORE_NOTFOUND;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[q];
    bind_text(s, 1, a);
    if (b != NULL)
        bind_text(s, 2, b);
    if (c != NULL)
        bind_text(s, 3, c);
    int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW) {
        copy_col(s, 0, first, n1);
        if (second != NULL)
            copy_col(s, 1, second, n2);
        ret = STORE_OK;
    } else if (rc != SQLITE_DONE) {
        note_sqlite(st, sqlite3_extended_errcode(st->db));
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_request_text(store *st, const char *id, char **text)
{
    int ret = STORE_NOTFOUND;
    *text = NULL;
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_REQUEST];
    bind_text(s, 1, id);
    int rc = sqlite3_step(s);
    if (rc == SQLITE_ROW)
        ret = dup_col(s, 0, text) == 0 && *text != NULL ? STORE_OK : STORE_ERROR;
    else if (rc != SQLITE_DONE) {
        note_sqlite(st, sqlite3_extended_errcode(st->db));
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_find_idem(store *st, const char *owner, const char *key, char *id, char *hash)
{
    return find_one(st, Q_IDEM, owner, key, NULL, id, SRV_ID_LEN + 1, hash, 65);
}

int store_find_active(store *st, const char *owner, const char *hash, char *id)
{
    return find_one(st, Q_ACTIVE_HASH, owner, hash, NULL, id, SRV_ID_LEN + 1, NULL, 0);
}

int store_set_engine(store *st, const char *engine)
{
    char *e = engine != NULL ? strdup(engine) : NULL;
    if (engine != NULL && e == NULL)
        return STORE_ERROR;
    pthread_mutex_lock(&st->lock);
    free(st->engine);
    st->engine = e;
    pthread_mutex_unlock(&st->lock);
    return STORE_OK;
}

int store_find_cached(store *st, const char *owner, const char *hash, char *id)
{
    /* ?3, the engine: set once before the workers start; an unbound
     * parameter is NULL, which matches nothing */
    const char *engine = st->engine;
    int rc = owner != NULL ? find_one(st, Q_CACHED_OWN, hash, owner, engine, id,
                                      SRV_ID_LEN + 1, NULL, 0)
                           : STORE_NOTFOUND;
    if (rc == STORE_NOTFOUND)
        rc = find_one(st, Q_CACHED_ANY, hash, NULL, engine, id, SRV_ID_LEN + 1, NULL, 0);
    return rc;
}

/* Runs an UPDATE statement already bound; returns rows changed or -1. */
static int run_update(store *st, sqlite3_stmt *s)
{
    int rc = step_done(st, s);
    return rc == SQLITE_DONE ? sqlite3_changes(st->db) : STORE_ERROR;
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

static int update_id(store *st, int q, const char *id)
{
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[q];
    bind_text(s, 1, id);
    int ret = run_update(st, s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_requeue(store *st, const char *id) { return update_id(st, Q_REQUEUE, id); }

int store_rerun(store *st, const char *id)
{
    int ret = update_id(st, Q_RERUN, id);
    if (ret > 0)
        store_remove_result(st, id);
    return ret;
}

int store_note_crash(store *st, const char *id)
{
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_CRASH];
    bind_text(s, 1, id);
    int ret = STORE_ERROR;
    if (sqlite3_step(s) == SQLITE_ROW)
        ret = sqlite3_column_int(s, 0);
    else
        note_sqlite(st, sqlite3_extended_errcode(st->db));
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_finish(store *st, const char *id, srv_job_status status, int64_t finished_ms,
                 const char *problem, int64_t result_len, const char *result_sha256)
{
    char rel[64];
    int ok = status == SRV_JOB_SUCCESSFUL;
    snprintf(rel, sizeof rel, "results/%s.json", id);
    pthread_mutex_lock(&st->lock);
    sqlite3_stmt *s = st->q[Q_FINISH];
    bind_text(s, 1, id);
    bind_text(s, 2, srv_job_status_name(status));
    sqlite3_bind_int64(s, 3, finished_ms);
    bind_text(s, 4, problem);
    bind_text(s, 5, ok ? rel : NULL);
    sqlite3_bind_int(s, 6, ok ? 100 : 0);
    if (ok)
        sqlite3_bind_int64(s, 7, result_len);
    else
        sqlite3_bind_null(s, 7);
    bind_text(s, 8, ok ? result_sha256 : NULL);
    bind_text(s, 9, ok ? st->engine : NULL);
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
        const unsigned char *req = sqlite3_column_text(s, 18);
        int cb = fn(ctx, &v, req ? (const char *)req : "");
        srv_job_view_clear(&v);
        if (cb != 0) {
            ret = STORE_ERROR;
            break;
        }
    }
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
        note_sqlite(st, sqlite3_extended_errcode(st->db));
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

int store_list(store *st, const store_filter *f, int64_t before_seq, int limit,
               store_list_fn fn, void *ctx, int *more)
{
    int ret = STORE_OK, n = 0, rc;
    char sql[1024];
    *more = 0;
    /* the filters present, each bound to its own parameter number */
    snprintf(sql, sizeof sql,
             "SELECT " VIEW_COLS " FROM jobs WHERE seq < ?1%s%s%s%s%s%s"
             " ORDER BY seq DESC LIMIT ?2",
             f->status >= 0 ? " AND status = ?3" : "", f->owner ? " AND owner = ?4" : "",
             f->analysis ? " AND analysis = ?5" : "", f->name ? " AND name = ?6" : "",
             f->tag ? " AND EXISTS (SELECT 1 FROM json_each(jobs.tags) WHERE value = ?7)" : "",
             f->id_prefix ? " AND substr(id, 1, length(?8)) = ?8" : "");
    sqlite3_stmt *s = NULL;
    pthread_mutex_lock(&st->lock);
    if (sqlite3_prepare_v2(st->db, sql, -1, &s, NULL) != SQLITE_OK) {
        note_sqlite(st, sqlite3_extended_errcode(st->db));
        pthread_mutex_unlock(&st->lock);
        return STORE_ERROR;
    }
    sqlite3_bind_int64(s, 1, before_seq > 0 ? before_seq : INT64_MAX);
    sqlite3_bind_int(s, 2, limit + 1);
    if (f->status >= 0)
        bind_text(s, 3, srv_job_status_name((srv_job_status)f->status));
    if (f->owner)
        bind_text(s, 4, f->owner);
    if (f->analysis)
        bind_text(s, 5, f->analysis);
    if (f->name)
        bind_text(s, 6, f->name);
    if (f->tag)
        bind_text(s, 7, f->tag);
    if (f->id_prefix)
        bind_text(s, 8, f->id_prefix);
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
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
        note_sqlite(st, sqlite3_extended_errcode(st->db));
        ret = STORE_ERROR;
    }
    sqlite3_finalize(s);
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
    if (rc != SQLITE_DONE) {
        note_sqlite(st, sqlite3_extended_errcode(st->db));
        ret = STORE_ERROR;
    }
    sqlite3_reset(s);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

/* With the lock held: bytes of result files + database pages in use. */
static int64_t store_bytes_locked(store *st)
{
    int64_t results = 0, pages = 0, free_pages = 0, page = 0;
    sqlite3_stmt *s = st->q[Q_RESULT_BYTES];
    if (sqlite3_step(s) == SQLITE_ROW)
        results = sqlite3_column_int64(s, 0);
    sqlite3_reset(s);
    sqlite3_stmt *p;
    if (sqlite3_prepare_v2(st->db, "SELECT * FROM pragma_page_count, pragma_freelist_count,"
                           " pragma_page_size", -1, &p, NULL) == SQLITE_OK) {
        if (sqlite3_step(p) == SQLITE_ROW) {
            pages = sqlite3_column_int64(p, 0);
            free_pages = sqlite3_column_int64(p, 1);
            page = sqlite3_column_int64(p, 2);
        }
        sqlite3_finalize(p);
    }
    return results + (pages - free_pages) * page;
}

int store_evict(store *st, int64_t cutoff_ms, int64_t max_bytes, int *evicted, int64_t *bytes)
{
    int ret = STORE_OK;
    *evicted = 0;
    pthread_mutex_lock(&st->lock);
    int64_t size = store_bytes_locked(st);
    for (;;) {
        /* a page of the oldest finished jobs; each one that is due goes */
        char ids[64][SRV_ID_LEN + 1];
        int64_t lens[64];
        int has[64], n = 0, gone = 0, rc;
        sqlite3_stmt *s = st->q[Q_OLDEST];
        while (n < 64 && (rc = sqlite3_step(s)) == SQLITE_ROW) {
            int64_t finished = sqlite3_column_int64(s, 1);
            if (!((cutoff_ms > 0 && finished < cutoff_ms) || (max_bytes > 0 && size > max_bytes)))
                break;
            copy_col(s, 0, ids[n], sizeof ids[n]);
            lens[n] = sqlite3_column_int64(s, 2);
            has[n] = sqlite3_column_int(s, 3);
            size -= lens[n];
            n++;
        }
        sqlite3_reset(s);
        for (int i = 0; i < n; i++) {
            sqlite3_stmt *d = st->q[Q_DELETE];
            bind_text(d, 1, ids[i]);
            if (step_done(st, d) != SQLITE_DONE) {
                ret = STORE_ERROR;
                break;
            }
            if (sqlite3_changes(st->db) == 1) {
                gone++;
                char path[4200];
                store_result_path(st, ids[i], path, sizeof path);
                if (has[i] || access(path, F_OK) == 0)
                    unlink(path);
            }
        }
        *evicted += gone;
        if (ret != STORE_OK || n < 64 || gone == 0)
            break;
        size = store_bytes_locked(st);
    }
    *bytes = store_bytes_locked(st);
    pthread_mutex_unlock(&st->lock);
    return ret;
}

void store_result_path(const store *st, const char *id, char *buf, size_t size)
{
    snprintf(buf, size, "%s/%s.json", st->results_dir, id);
}

/* The rdbSave sequence: the file is complete on disk before its name
 * appears, and the name is on disk before the row says successful. */
int store_write_result(store *st, const char *id, const char *text, size_t len,
                       char *sha256)
{
    char tmp[4200], path[4200];
    int fd = -1, dfd = -1, err = 0;
    snprintf(tmp, sizeof tmp, "%s/.%s.tmp", st->results_dir, id);
    store_result_path(st, id, path, sizeof path);
    srv_sha256_hex(text, len, sha256);
    fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
    if (fd < 0) {
        err = -errno;
        goto fail;
    }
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
    note_errno(st, -err);
    return err;
}

int store_open_result(store *st, const srv_job_view *v)
{
    char path[4200], hex[65];
    unsigned char buf[65536], d[EVP_MAX_MD_SIZE];
    unsigned dlen = 0;
    struct stat sb;
    store_result_path(st, v->id, path, sizeof path);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return -errno;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        return -EBADMSG;
    }
    /* a job from before lengths were recorded is served as it is */
    if (v->result_len < 0 || v->result_sha256[0] == '\0')
        return fd;
    if (sb.st_size != v->result_len) {
        close(fd);
        return -EBADMSG;
    }
    EVP_MD_CTX *ctx = EVP_MD_CTX_new();
    int ok = ctx != NULL && EVP_DigestInit_ex(ctx, EVP_sha256(), NULL) == 1;
    ssize_t n;
    off_t at = 0;
    while (ok && (n = pread(fd, buf, sizeof buf, at)) != 0) {
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            ok = 0;
            break;
        }
        ok = EVP_DigestUpdate(ctx, buf, (size_t)n) == 1;
        at += n;
    }
    ok = ok && EVP_DigestFinal_ex(ctx, d, &dlen) == 1 && dlen == 32;
    EVP_MD_CTX_free(ctx);
    static const char digits[] = "0123456789abcdef";
    for (unsigned i = 0; ok && i < 32; i++) {
        hex[2 * i] = digits[d[i] >> 4];
        hex[2 * i + 1] = digits[d[i] & 15];
    }
    hex[64] = '\0';
    if (!ok || strcmp(hex, v->result_sha256) != 0) {
        close(fd);
        return ok ? -EBADMSG : -EIO;
    }
    return fd;
}

void store_remove_result(store *st, const char *id)
{
    char path[4200];
    store_result_path(st, id, path, sizeof path);
    unlink(path);
}

/* With the lock held: opens dir/rotord.db and prepares the statements.
 * 0 or -1. */
static int connect_db(store *st)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/rotord.db", st->dir);
    if (sqlite3_open_v2(path, &st->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, NULL) !=
        SQLITE_OK)
        return -1;
    sqlite3_busy_timeout(st->db, 5000);
    if (sqlite3_exec(st->db, "PRAGMA synchronous=FULL;", NULL, NULL, NULL) != SQLITE_OK)
        return -1;
    for (int i = 0; i < Q_N; i++)
        if (sqlite3_prepare_v2(st->db, sql_text[i], -1, &st->q[i], NULL) != SQLITE_OK)
            return -1;
    return 0;
}

/* With the lock held: the database opened again, after it was opened from
 * read-only media that are writable now.  A connection opened there stays
 * read-only, and so does its WAL index, which SQLite shares between the
 * connections of a process: the old one is closed first.  0 when the new
 * one can write. */
static int reopen_db(store *st)
{
    for (int tries = 0; tries < 3; tries++) {
        for (int i = 0; i < Q_N; i++) {
            sqlite3_finalize(st->q[i]);
            st->q[i] = NULL;
        }
        sqlite3_close(st->db);
        st->db = NULL;
        if (connect_db(st) == 0) {
            if (sqlite3_db_readonly(st->db, "main") != 0)
                return -1;
            srv_log(SRV_LOG_INFO, "store: the database was reopened for writing");
            return 0;
        }
    }
    srv_log(SRV_LOG_ERROR, "store: cannot open the database again: %s",
            st->db ? sqlite3_errmsg(st->db) : "out of memory");
    st->damaged = 1;
    return -1;
}

int store_probe(store *st)
{
    char path[4200];
    int ok = 0;
    snprintf(path, sizeof path, "%s/.probe", st->results_dir);
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
    if (fd >= 0) {
        /* a page, as a small result would take */
        char page[4096];
        memset(page, ' ', sizeof page);
        ok = write(fd, page, sizeof page) == (ssize_t)sizeof page && fsync(fd) == 0;
        close(fd);
        unlink(path);
    }
    if (ok) {
        pthread_mutex_lock(&st->lock);
        sqlite3_stmt *s = st->q[Q_PROBE];
        sqlite3_bind_int64(s, 1, srv_now_ms());
        int rc = step_done(st, s);
        /* a connection opened on read-only media stays read-only (its WAL
         * index too): once the files can be written, open it again */
        if ((rc & 0xff) == SQLITE_READONLY && reopen_db(st) == 0) {
            s = st->q[Q_PROBE];
            sqlite3_bind_int64(s, 1, srv_now_ms());
            rc = step_done(st, s);
        }
        ok = rc == SQLITE_DONE;
        pthread_mutex_unlock(&st->lock);
    }
    if (ok && st->unwritable) {
        srv_log(SRV_LOG_INFO, "store: writable again");
        st->unwritable = 0;
    } else if (!ok) {
        st->unwritable = 1;
    }
    return ok && !st->damaged;
}
