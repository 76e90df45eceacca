/* mpi/rotor_sweep.c - a request's sweep points run across MPI ranks.
 *
 *   mpirun -np N rotor-sweep REQ.json [-o OUT.json] [--progress]
 *
 * Rank 0 reads the request and broadcasts its text; every rank makes the
 * same job from it.  A parallel sweep's points are dealt dynamically: each
 * worker rank asks rank 0 for a task index, runs it with api_job_run_task,
 * sends the exported result (api/task_io.h) back with its next request.
 * Rank 0 also computes, on a second thread, taking indices from the same
 * counter; its main thread only talks MPI.  A response (one task) or a
 * continuation sweep (ordered tasks) runs on rank 0 alone.  Rank 0 imports
 * every point and writes the result document that `rotor run` writes
 * (bitwise equal numbers; only stats.wall_s differs).
 *
 * Waiting is done by MPI_Test and a short sleep, never by a blocking call
 * that spins, so that idle ranks leave the cores to the busy ones.
 *
 * Exit codes as rotor run, on every rank: 0 ok, 2 bad request (problem
 * document on rank 0's stderr), 1 run failed.  Progress on rank 0's stderr
 * when it is a terminal; --progress prints "progress DONE TOTAL" lines
 * instead (for a parent process, e.g. rotord).  --tasks-out FILE ("-":
 * stdout, which mpirun forwards from any node) also writes every task's
 * exported result (api/task_io.h) for a parent that imports them into its
 * own job: a line "task I HEX" per task, after the result document.
 */
#include <errno.h>
#include <mpi.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "api/job.h"
#include "cli/textio.h"
#include "api/task_io.h"
#include "core/analysis.h"

void openblas_set_num_threads(int);


#define TAG_READY 1   /* worker -> 0: header (task, status) [+ blob] */
#define TAG_TASK 2    /* 0 -> worker: task index, -1 = stop */
#define HDR 16        /* two int64 */

static int g_rank;

static void usage(void)
{
    if (g_rank == 0)
        fprintf(stderr, "usage: mpirun -np N rotor-sweep REQ.json [-o OUT.json] [--progress] [-v]\n"
                        "                     [--tasks-out FILE]\n"
                        "REQ.json may be - for stdin (read by rank 0).  -v: tasks per rank\n"
                        "and wall time on stderr at the end.  --tasks-out: the tasks' results\n"
                        "(api/task_io.h blobs) for a parent process.\n");
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void nap(long us)
{
    struct timespec ts = {0, us * 1000L};
    nanosleep(&ts, NULL);
}

/* MPI_Wait without spinning a core. */
static int wait_req(MPI_Request *req)
{
    int done = 0, rc = MPI_SUCCESS;
    while (rc == MPI_SUCCESS && !done) {
        rc = MPI_Test(req, &done, MPI_STATUS_IGNORE);
        if (!done)
            nap(500);
    }
    return rc;
}

static void put_i64(unsigned char *p, int64_t v)
{
    uint64_t u = (uint64_t)v;
    for (int k = 0; k < 8; k++)
        p[k] = (unsigned char)(u >> (8 * k));
}

static int64_t get_i64(const unsigned char *p)
{
    uint64_t u = 0;
    for (int k = 0; k < 8; k++)
        u |= (uint64_t)p[k] << (8 * k);
    int64_t v;
    memcpy(&v, &u, sizeof v);
    return v;
}

/* ---- progress (rank 0) ------------------------------------------------------ */

typedef struct progress {
    int mode;        /* 0 none, 1 terminal, 2 lines */
    int shown;       /* last value shown */
    int shown_done;  /* tasks done when it was shown */
    const char *analysis;
} progress;

static void progress_show(progress *p, int done, int total, double fraction)
{
    if (p->mode == 1) {
        int pct = (int)(100.0 * fraction);
        if (pct == p->shown && done == p->shown_done)
            return;
        p->shown = pct;
        p->shown_done = done;
        fprintf(stderr, "\r%s: %3d%% (%d/%d tasks)", p->analysis, pct, done, total);
    } else if (p->mode == 2) {
        if (done == p->shown)
            return;
        p->shown = done;
        fprintf(stderr, "progress %d %d\n", done, total);
    }
}

static void progress_end(const progress *p)
{
    if (p->mode == 1 && p->shown >= 0)
        fputc('\n', stderr);
}

/* ---- rank 0 alone: response, continuation sweep, or one rank ---------------- */

typedef struct local_run {
    progress *pg;
    int done, total;
} local_run;

static void on_local_progress(void *ctx, int task, double fraction)
{
    local_run *l = ctx;
    (void)task;
    progress_show(l->pg, l->done, l->total, (l->done + fraction) / l->total);
}

static api_status run_alone(api_job *job, progress *pg)
{
    local_run l = {pg, 0, api_job_task_count(job)};
    for (int i = 0; i < l.total; i++) {
        api_status st = api_job_run_task(job, i, NULL, pg->mode ? on_local_progress : NULL, &l);
        l.done++;
        progress_show(pg, l.done, l.total, (double)l.done / l.total);
        if (st != API_OK)
            return st;
    }
    return API_OK;
}

/* ---- rank 0 of a parallel sweep ---------------------------------------------- */

typedef struct shared {
    api_job *job;
    int n_tasks;
    pthread_mutex_t lock;
    int next;                 /* next task index to deal */
    int finished;             /* tasks done here or on a worker */
    api_status status;        /* first failure */
    volatile int cancel;      /* raised on the first failure */
    char **blob;              /* per task: a worker's export (owned) */
    size_t *len;
    int local;                /* tasks run by rank 0 */
} shared;

static int take_task(shared *s)
{
    pthread_mutex_lock(&s->lock);
    int i = s->cancel || s->next >= s->n_tasks ? -1 : s->next++;
    pthread_mutex_unlock(&s->lock);
    return i;
}

static void task_done(shared *s, api_status st)
{
    pthread_mutex_lock(&s->lock);
    s->finished++;
    if (st != API_OK && s->status == API_OK) {
        s->status = st;
        __atomic_store_n(&s->cancel, 1, __ATOMIC_RELAXED);   /* read by running tasks */
    }
    pthread_mutex_unlock(&s->lock);
}

/* rank 0's compute thread: no MPI calls.  Task 0 is kept for it (see
 * run_master), so that this process has run a task of the job before it
 * imports the others. */
static void *local_worker(void *arg)
{
    shared *s = arg;
    int i = 0;
    do {
        task_done(s, api_job_run_task(s->job, i, &s->cancel, NULL, NULL));
        s->local++;
    } while ((i = take_task(s)) >= 0);
    return NULL;
}

static api_status run_master(api_job *job, int size, int compute, progress *pg, int *per_rank)
{
    /* task 0 is rank 0's own, the workers are dealt 1, 2, ... */
    shared s = {.job = job, .n_tasks = api_job_task_count(job), .next = 1, .status = API_OK};
    s.blob = calloc((size_t)s.n_tasks, sizeof *s.blob);
    s.len = calloc((size_t)s.n_tasks, sizeof *s.len);
    if (!s.blob || !s.len) {
        free(s.blob);
        free(s.len);
        s.blob = NULL;
        s.len = NULL;
        s.status = API_ENOMEM;
        __atomic_store_n(&s.cancel, 1, __ATOMIC_RELAXED);   /* deal nothing; stop the workers */
    }
    pthread_mutex_init(&s.lock, NULL);
    pthread_t tid;
    int threaded = compute && !s.cancel && pthread_create(&tid, NULL, local_worker, &s) == 0;
    int active = size - 1;
    unsigned char *buf = NULL;
    size_t cap = 0;
    while (active > 0) {
        int flag = 0, count = 0;
        MPI_Status mst;
        if (MPI_Iprobe(MPI_ANY_SOURCE, TAG_READY, MPI_COMM_WORLD, &flag, &mst) != MPI_SUCCESS)
            break;
        if (!flag) {
            pthread_mutex_lock(&s.lock);
            int fin = s.finished;
            pthread_mutex_unlock(&s.lock);
            progress_show(pg, fin, s.n_tasks, (double)fin / s.n_tasks);
            nap(1000);
            continue;
        }
        MPI_Get_count(&mst, MPI_BYTE, &count);
        if ((size_t)count > cap) {
            unsigned char *nb = realloc(buf, (size_t)count);
            if (!nb) {
                /* cannot take the message: stop everything */
                s.status = API_ENOMEM;
                s.cancel = 1;
                break;
            }
            buf = nb;
            cap = (size_t)count;
        }
        MPI_Recv(buf, count, MPI_BYTE, mst.MPI_SOURCE, TAG_READY, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
        if (count >= HDR) {
            int64_t task = get_i64(buf), st = get_i64(buf + 8);
            if (task >= 0 && task < s.n_tasks) {
                api_status ast = (api_status)st;
                if (ast == API_OK && s.blob) {
                    size_t n = (size_t)count - HDR;
                    char *copy = malloc(n ? n : 1);
                    if (copy) {
                        memcpy(copy, buf + HDR, n);
                        free(s.blob[task]);
                        s.blob[task] = copy;
                        s.len[task] = n;
                    } else {
                        ast = API_ENOMEM;
                    }
                }
                task_done(&s, ast);
                if (per_rank)
                    per_rank[mst.MPI_SOURCE]++;
            }
        }
        int next = take_task(&s);
        MPI_Send(&next, 1, MPI_INT, mst.MPI_SOURCE, TAG_TASK, MPI_COMM_WORLD);
        if (next < 0)
            active--;
    }
    free(buf);
    if (active > 0)   /* MPI broke down: the workers cannot be stopped cleanly */
        MPI_Abort(MPI_COMM_WORLD, EXIT_RUN_FAILED);
    if (threaded)
        pthread_join(tid, NULL);
    else   /* no compute thread: task 0 and what is left run here now */
        local_worker(&s);
    progress_show(pg, s.finished, s.n_tasks, (double)s.finished / s.n_tasks);
    if (per_rank)
        per_rank[0] = s.local;
    for (int i = 0; s.blob && i < s.n_tasks; i++) {
        if (s.blob[i] && s.status == API_OK) {
            api_status st = api_job_task_import(job, i, s.blob[i], s.len[i]);
            if (st != API_OK)
                s.status = st == API_ENOMEM ? API_ENOMEM : API_EFAILED;
        }
        free(s.blob[i]);
    }
    free(s.blob);
    free(s.len);
    pthread_mutex_destroy(&s.lock);
    return s.status;
}

/* ---- a worker rank ------------------------------------------------------------- */

static int run_worker(api_job *job)
{
    unsigned char hdr[HDR];
    unsigned char *msg = hdr;
    int count = HDR;
    put_i64(hdr, -1);
    put_i64(hdr + 8, API_OK);
    for (;;) {
        MPI_Request req;
        int task = -1;
        if (MPI_Isend(msg, count, MPI_BYTE, 0, TAG_READY, MPI_COMM_WORLD, &req) != MPI_SUCCESS ||
            wait_req(&req) != MPI_SUCCESS)
            return -1;
        if (msg != hdr)
            free(msg);
        msg = hdr;
        count = HDR;
        if (MPI_Irecv(&task, 1, MPI_INT, 0, TAG_TASK, MPI_COMM_WORLD, &req) != MPI_SUCCESS ||
            wait_req(&req) != MPI_SUCCESS)
            return -1;
        if (task < 0)
            return 0;
        api_status st = api_job_run_task(job, task, NULL, NULL, NULL);
        char *blob = NULL;
        size_t len = 0;
        if (st == API_OK)
            st = api_job_task_export(job, task, &blob, &len);
        if (st == API_OK && len <= (size_t)INT32_MAX - HDR) {
            msg = malloc(HDR + len);
            if (msg) {
                memcpy(msg + HDR, blob, len);
                count = (int)(HDR + len);
            } else {
                msg = hdr;
                st = API_ENOMEM;
            }
        } else if (st == API_OK) {
            st = API_ENOMEM;
        }
        free(blob);
        put_i64(msg, task);
        put_i64(msg + 8, st);
    }
}

/* ---- main ----------------------------------------------------------------------- */

/* Every task's export into path ("-" = stdout) as text lines
 * "task I HEX" (see the top).  0, or -1 with errno. */
static int write_tasks(const char *path, const api_job *job)
{
    static const char digits[] = "0123456789abcdef";
    FILE *f = strcmp(path, "-") == 0 ? stdout : fopen(path, "wb");
    int bad = !f;
    for (int i = 0; !bad && i < api_job_task_count(job); i++) {
        char *blob = NULL;
        size_t len = 0;
        if (api_job_task_export(job, i, &blob, &len) != API_OK) {
            errno = ENOMEM;
            bad = 1;
            break;
        }
        bad = fprintf(f, "task %d ", i) < 0;
        for (size_t k = 0; !bad && k < len; k++) {
            unsigned char b = (unsigned char)blob[k];
            bad = putc(digits[b >> 4], f) == EOF || putc(digits[b & 15], f) == EOF;
        }
        bad = bad || putc('\n', f) == EOF;
        free(blob);
    }
    if (f && (f == stdout ? fflush(f) : fclose(f)) != 0)
        bad = 1;
    return bad ? -1 : 0;
}

/* Rank 0 reads the request, every rank gets its text.  Allocates; NULL
 * with *code set (rank 0 printed the problem) when it cannot be read. */
static char *share_request(const char *path, size_t *len, int *code)
{
    char *text = NULL;
    long long n = -1;
    if (g_rank == 0) {
        size_t got = 0;
        text = textio_read(path, &got);
        if (text && got <= (size_t)INT32_MAX) {
            n = (long long)got;
        } else {
            char detail[512];
            snprintf(detail, sizeof detail, "cannot read %s: %s", path,
                     text ? "too large" : strerror(errno));
            textio_problem(api_problem(400, "Invalid request", detail), EXIT_BAD_REQUEST);
            free(text);
            text = NULL;
        }
    }
    MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    if (n < 0) {
        *code = EXIT_BAD_REQUEST;
        return NULL;
    }
    if (g_rank != 0 && !(text = malloc((size_t)n + 1)))
        MPI_Abort(MPI_COMM_WORLD, EXIT_RUN_FAILED);
    MPI_Bcast(text, (int)n, MPI_CHAR, 0, MPI_COMM_WORLD);
    text[n] = '\0';
    *len = (size_t)n;
    return text;
}

static int run(int argc, char **argv, int size, int funneled)
{
    const char *in = NULL, *out = NULL, *tasks_out = NULL;
    int show_lines = 0, verbose = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) {
            out = argv[++i];
        } else if (strcmp(argv[i], "--progress") == 0) {
            show_lines = 1;
        } else if (strcmp(argv[i], "-v") == 0) {
            verbose = 1;
        } else if (strcmp(argv[i], "--tasks-out") == 0 && i + 1 < argc) {
            tasks_out = argv[++i];
        } else if (!in) {
            in = argv[i];
        } else {
            usage();
            return EXIT_BAD_REQUEST;
        }
    }
    if (!in) {
        usage();
        return EXIT_BAD_REQUEST;
    }
    int code = 0;
    size_t len = 0;
    char *text = share_request(in, &len, &code);
    if (!text)
        return code;
    api_job *job = NULL;
    char *problem = NULL;
    api_status st = api_job_create(text, len, &job, &problem);
    free(text);
    /* every rank made the same job from the same text; agree anyway */
    int mine = st == API_OK ? 0 : st == API_EINVALID ? EXIT_BAD_REQUEST : EXIT_RUN_FAILED, all = 0;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (all != 0) {
        if (g_rank == 0) {
            if (st == API_OK)
                problem = api_problem(500, "Run failed", "a rank could not set up the job");
            textio_problem(problem, all);
        } else {
            free(problem);
        }
        api_job_free(job);
        return all;
    }
    int parallel = size > 1 && api_job_task_count(job) > 1 && !api_job_is_sequential(job) &&
                   api_job_task_portable(job, 0);
    if (g_rank != 0) {
        code = parallel && run_worker(job) != 0 ? EXIT_RUN_FAILED : 0;
        api_job_free(job);
        return code;
    }
    progress pg = {isatty(2) ? 1 : show_lines ? 2 : 0, -1, -1, api_job_analysis(job)};
    int *per_rank = verbose ? calloc((size_t)size, sizeof *per_rank) : NULL;
    double t0 = now_s();
    st = parallel ? run_master(job, size, funneled, &pg, per_rank) : run_alone(job, &pg);
    double wall = now_s() - t0;
    progress_end(&pg);
    if (verbose) {
        fprintf(stderr, "rotor-sweep: %d tasks, %d rank%s, %s, %.3f s; tasks per rank:",
                api_job_task_count(job), size, size == 1 ? "" : "s",
                parallel ? "dealt dynamically" : "run on rank 0", wall);
        for (int k = 0; per_rank && k < size; k++)
            fprintf(stderr, " %d", parallel ? per_rank[k] : k == 0 ? api_job_task_count(job) : 0);
        fputc('\n', stderr);
    }
    free(per_rank);
    code = textio_job_result("rotor-sweep", job, st, wall, out);
    if (code == 0 && tasks_out && api_job_task_portable(job, 0) && write_tasks(tasks_out, job) != 0) {
        fprintf(stderr, "rotor-sweep: cannot write %s: %s\n", tasks_out, strerror(errno));
        code = EXIT_RUN_FAILED;
    }
    api_job_free(job);
    return code;
}

int main(int argc, char **argv)
{
    /* one task per rank (and rank 0's compute thread); OpenBLAS threads on
     * top of that only oversubscribe the cores */
    openblas_set_num_threads(1);
    int provided = MPI_THREAD_SINGLE, size = 1;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        fprintf(stderr, "rotor-sweep: MPI_Init failed\n");
        return EXIT_RUN_FAILED;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    int code = run(argc, argv, size, provided >= MPI_THREAD_FUNNELED);
    /* every rank exits with rank 0's code; idle ranks wait without spinning */
    MPI_Request req;
    if (MPI_Ibcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD, &req) == MPI_SUCCESS)
        wait_req(&req);
    rotor_spectrum_cleanup();
    MPI_Finalize();
    return code;
}
