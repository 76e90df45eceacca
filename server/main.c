/* server/main.c - rotord: the HTTP job service.
 *
 * Start-up: settings, store (recovering accepted and running jobs into the
 * queue), workers, HTTP.  Shutdown on SIGTERM/SIGINT: readiness turns 503
 * and POSTs are refused, suspended connections are resumed, running tasks
 * get --drain-timeout seconds to finish and are then cancelled (their jobs
 * go back to accepted and run again after a restart), HTTP stops, the
 * store closes; exit 0.  A second signal exits at once: SQLite's WAL keeps
 * the database consistent, and result files only ever appear by rename.
 *
 * The signal handler sets the draining flag and writes to a pipe; a thread
 * turns that into the drain, so no other code runs in signal context.
 */
#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <limits.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "api/job.h"
#include "server/auth.h"
#include "server/config.h"
#include "server/fdplan.h"
#include "server/http.h"
#include "server/log.h"
#include "server/maint.h"
#include "server/mpi_runner.h"
#include "server/queue.h"
#include "server/store.h"
#include "server/worker.h"

/* OpenBLAS's own threads would fight the workers for the cores. */
void openblas_set_num_threads(int num_threads);

/* The handler only writes a byte to a pipe (async-signal safe); a thread
 * reads it and wakes main.  A handler rather than sigwait because threads
 * that libraries start before main (OpenBLAS) do not block signals. */
static int signal_pipe[2] = {-1, -1};
static volatile sig_atomic_t signals_seen;

static pthread_mutex_t stop_lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t stop_cond = PTHREAD_COND_INITIALIZER;
static int stop_requested;

/* The app's draining flag: set in the handler itself (a lock-free atomic
 * store is async-signal safe) so that a POST right after the signal is
 * already refused. */
static _Atomic int *draining_flag;

static void on_signal(int sig)
{
    if (sig == SIGHUP) {   /* reload: the signal thread does it */
        unsigned char b = (unsigned char)sig;
        ssize_t w = write(signal_pipe[1], &b, 1);
        (void)w;
        return;
    }
    if (draining_flag != NULL)
        *draining_flag = 1;
    if (signals_seen++ > 0) {
        static const char msg[] = "rotord: second signal, exiting now\n";
        ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
        (void)w;
        _exit(1);
    }
    unsigned char b = (unsigned char)sig;
    ssize_t w = write(signal_pipe[1], &b, 1);
    (void)w;
}

/* What SIGHUP reloads: the token file and the log file. */
static struct {
    srv_app *app;
    const char *token_file, *log_file;
} reload;

static void reload_files(void)
{
    char err[512];
    if (reload.log_file[0] != '\0') {
        int rc = srv_log_reopen(reload.log_file);
        if (rc != 0)
            srv_log(SRV_LOG_ERROR, "SIGHUP: cannot reopen %s: %s", reload.log_file,
                    strerror(-rc));
    }
    if (reload.token_file[0] != '\0') {
        srv_auth *a = NULL;
        if (srv_auth_load(reload.token_file, &a, err, sizeof err) != 0) {
            srv_log(SRV_LOG_ERROR, "SIGHUP: %s; the tokens loaded before stay", err);
            return;
        }
        int n = srv_auth_count(a);
        srv_app_set_auth(reload.app, a);
        srv_log(SRV_LOG_INFO, "SIGHUP: %d token(s) loaded from %s", n, reload.token_file);
    } else {
        srv_log(SRV_LOG_INFO, "SIGHUP: log reopened");
    }
}

static void *signal_main(void *arg)
{
    sigset_t *stop_signals = arg;
    unsigned char sig;
    /* The one thread of ours that takes the stop signals (see main).  It
     * waits with a timed poll rather than a blocking read: ThreadSanitizer
     * delivers an asynchronous signal only when the thread next enters an
     * intercepted call, and a read that never returns would keep SIGTERM
     * from ever running its handler there (docs/reliability.md R7). */
    pthread_sigmask(SIG_UNBLOCK, stop_signals, NULL);
    for (;;) {
        struct pollfd pf = {.fd = signal_pipe[0], .events = POLLIN};
        int rc = poll(&pf, 1, 200);
        if (rc == 0 || (rc < 0 && errno == EINTR))
            continue;
        if (rc < 0)
            return NULL;
        ssize_t n = read(signal_pipe[0], &sig, 1);
        if (n == 1 && sig == SIGHUP) {
            reload_files();
            continue;
        }
        if (n == 1)
            break;
        if (n < 0 && errno == EINTR)
            continue;
        return NULL;
    }
    srv_log(SRV_LOG_INFO, "signal %d: draining (a second signal exits at once)", (int)sig);
    pthread_mutex_lock(&stop_lock);
    stop_requested = 1;
    pthread_cond_signal(&stop_cond);
    pthread_mutex_unlock(&stop_lock);
    /* Stay: this thread is the one with the stop signals unblocked, and the
     * handler exits on the second one.  The timed poll again lets
     * ThreadSanitizer deliver it. */
    for (;;) {
        struct pollfd pf = {.fd = signal_pipe[0], .events = POLLIN};
        if (poll(&pf, 1, 200) > 0 && read(signal_pipe[0], &sig, 1) <= 0)
            return NULL;
    }
}

/* A job that was running when the daemon crashed this many times is not
 * run again. */
#define CRASHES_MAX 3

/* Fatal signals (a crash in the engine, an abort): the running jobs' ids
 * go to DIR/crashed before the signal is raised again, so the next start
 * can tell a job that crashes the daemon from one that was running when
 * somebody else killed it (SIGKILL, the soak test, a power cut). */
static char crash_path[4200];

static void on_fatal(int sig)
{
    int saved = errno;
    int fd = open(crash_path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0640);
    if (fd >= 0) {
        worker_note_running(fd);
        close(fd);
    }
    errno = saved;
    signal(sig, SIG_DFL);
    raise(sig);
}

/* Counts the jobs DIR/crashed names, removes it; a job at CRASHES_MAX
 * crashes fails. */
static void count_crashes(store *st)
{
    char *text = NULL;
    if (srv_read_file(crash_path, &text, NULL) != 0)
        return;
    for (char *save = NULL, *line = strtok_r(text, "\n", &save); line != NULL;
         line = strtok_r(NULL, "\n", &save)) {
        if (!srv_id_valid(line))
            continue;
        int crashes = store_note_crash(st, line);
        if (crashes < CRASHES_MAX)
            continue;
        srv_log(SRV_LOG_ERROR, "job %s: the daemon crashed %d times while it ran; failed, "
                "not retried", line, crashes);
        char detail[160];
        snprintf(detail, sizeof detail, "the daemon crashed %d times while this job ran; it "
                 "is not run again", crashes);
        char *problem = api_problem(500, "Job crashed the daemon", detail);
        store_finish(st, line, SRV_JOB_FAILED, srv_now_ms(),
                     problem ? problem : "{\"status\":500}", 0, NULL);
        free(problem);
    }
    free(text);
    unlink(crash_path);
}

/* A path next to the binary: <bindir>/../rel, into buf; 0 if it exists. */
static int beside_binary(const char *rel, char *buf, size_t size)
{
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0)
        return -1;
    exe[n] = '\0';
    snprintf(buf, size, "%s/../%s", dirname(exe), rel);
    return access(buf, R_OK) == 0 ? 0 : -1;
}

typedef struct recovered {
    srv_job_view v;
    char *request;
} recovered;

typedef struct recover_list {
    recovered *items;
    int n, cap;
} recover_list;

static int collect_active(void *ctx, const srv_job_view *v, const char *request)
{
    recover_list *l = ctx;
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 64;
        recovered *p = realloc(l->items, (size_t)cap * sizeof *p);
        if (p == NULL)
            return -1;
        l->items = p;
        l->cap = cap;
    }
    recovered *it = &l->items[l->n];
    it->v = *v;
    it->v.error = NULL;
    it->request = strdup(request);
    if (it->request == NULL)
        return -1;
    l->n++;
    return 0;
}

/* Accepted and running jobs go back into the queue; a running one starts
 * again from its first task. */
static int recover_jobs(store *st, queue *q)
{
    recover_list l = {0};
    int rc = store_load_active(st, collect_active, &l), requeued = 0;
    for (int i = 0; i < l.n; i++) {
        recovered *it = &l.items[i];
        api_job *job = NULL;
        char *problem = NULL;
        if (it->v.status == SRV_JOB_RUNNING)
            store_requeue(st, it->v.id);
        if (api_job_create(it->request, strlen(it->request), &job, &problem) == API_OK) {
            if (queue_add(q, &it->v, job, 0) == 0)
                requeued++;
        } else {
            srv_log(SRV_LOG_WARN, "job %s: its request no longer validates; failed",
                    it->v.id);
            store_finish(st, it->v.id, SRV_JOB_FAILED, srv_now_ms(),
                         problem ? problem : "{\"status\":500,\"title\":\"Invalid request\"}",
                         0, NULL);
        }
        free(problem);
        free(it->request);
    }
    free(l.items);
    if (requeued > 0)
        srv_log(SRV_LOG_INFO, "recovered %d unfinished job(s)", requeued);
    return rc == STORE_OK ? 0 : -1;
}

static void requeue_job(void *ctx, const char *id)
{
    if (store_requeue(ctx, id) < 0)
        srv_log(SRV_LOG_ERROR, "job %s: cannot put back to accepted", id);
}

int main(int argc, char **argv)
{
    srv_config cfg;
    char err[1024];
    int status = 1;
    srv_app app;
    struct MHD_Daemon *http = NULL;
    worker_pool *pool = NULL;
    maint *upkeep = NULL;
    pthread_t sig_thread;
    memset(&app, 0, sizeof app);

    int rc = srv_config_parse(&cfg, argc, argv, err, sizeof err);
    if (rc != 0) {
        fputs(err, rc > 0 ? stdout : stderr);
        if (rc < 0)
            fputc('\n', stderr);
        return rc > 0 ? 0 : 2;
    }
    srv_log_init((srv_log_level)cfg.log_level);
    if (cfg.log_file[0] != '\0' && (rc = srv_log_reopen(cfg.log_file)) != 0) {
        fprintf(stderr, "rotord: cannot open --log-file %s: %s\n", cfg.log_file,
                strerror(-rc));
        return 2;
    }
    pthread_rwlock_init(&app.auth_lock, NULL);
    reload.app = &app;
    reload.token_file = cfg.token_file;
    reload.log_file = cfg.log_file;
    openblas_set_num_threads(1);
    if (mpi_runner_configure(cfg.mpi_launcher, cfg.mpi_threshold, NULL, err, sizeof err) != 0) {
        srv_log(SRV_LOG_ERROR, "%s", err);
        return 2;
    }

    if (pipe(signal_pipe) != 0) {
        srv_log(SRV_LOG_ERROR, "cannot create the signal pipe");
        return 1;
    }
    draining_flag = &app.draining;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    /* Every thread of ours but the signal thread blocks the stop signals:
     * a signal sent and not yet handled then shows in sigpending(2), which
     * the HTTP handlers check (srv_app_draining), so a POST right after
     * the signal is refused however late the kernel runs the handler.
     * Threads started by libraries before main keep them unblocked: the
     * handler covers those. */
    static sigset_t stop_signals;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGTERM);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &stop_signals, NULL);
    if (pthread_create(&sig_thread, NULL, signal_main, &stop_signals) != 0) {
        srv_log(SRV_LOG_ERROR, "cannot start the signal thread");
        return 1;
    }
    pthread_detach(sig_thread);

    /* Descriptors first: the store, the workers and the connections are
     * sized from them (server/fdplan.h). */
    srv_fd_plan fds;
    memset(&fds, 0, sizeof fds);
    if (srv_fd_raise(&fds) != 0 ||
        srv_fd_plan_make(&fds, cfg.workers, cfg.http_threads, (unsigned)cfg.max_conns, err,
                         sizeof err) != 0) {
        srv_log(SRV_LOG_ERROR, "%s", fds.soft > 0 ? err : "cannot read RLIMIT_NOFILE");
        goto done;
    }
    srv_fd_plan_text(&fds, err, sizeof err);
    srv_log(SRV_LOG_INFO, "%s", err);

    if (cfg.token_file[0] != '\0' &&
        srv_auth_load(cfg.token_file, &app.auth, err, sizeof err) != 0) {
        srv_log(SRV_LOG_ERROR, "%s", err);
        goto done;
    }
    char path[PATH_MAX + 64];
    if (cfg.openapi[0] != '\0' || beside_binary("api/openapi.json", path, sizeof path) == 0) {
        const char *p = cfg.openapi[0] != '\0' ? cfg.openapi : path;
        if (srv_read_file(p, &app.openapi, &app.openapi_len) != 0)
            srv_log(SRV_LOG_WARN, "cannot read %s: /openapi.json answers 404", p);
    }
    if (cfg.web_dir[0] != '\0')
        app.web_dir = strdup(cfg.web_dir);
    else if (beside_binary("clients/web/index.html", path, sizeof path) == 0)
        app.web_dir = strdup(dirname(path));

    if (store_open(cfg.data, &app.st, err, sizeof err) != STORE_OK) {
        srv_log(SRV_LOG_ERROR, "store: %s", err);
        goto done;
    }
    /* the cache serves only results of this engine (docs/operations.md) */
    if (store_set_engine(app.st, api_engine_id()) != STORE_OK) {
        srv_log(SRV_LOG_ERROR, "store: out of memory");
        goto done;
    }
    if (queue_create(cfg.queue_max, &app.q) != 0) {
        srv_log(SRV_LOG_ERROR, "cannot create the job queue");
        goto done;
    }
    snprintf(crash_path, sizeof crash_path, "%s/crashed", cfg.data);
    count_crashes(app.st);   /* before recovery: a job failed here is not requeued */
    static const int fatal[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
    for (size_t i = 0; i < sizeof fatal / sizeof fatal[0]; i++) {
        struct sigaction fa;
        memset(&fa, 0, sizeof fa);
        fa.sa_handler = on_fatal;
        sigemptyset(&fa.sa_mask);
        fa.sa_flags = SA_RESETHAND;
        sigaction(fatal[i], &fa, NULL);
    }
    if (recover_jobs(app.st, app.q) != 0)
        srv_log(SRV_LOG_ERROR, "store: could not read every unfinished job");
    app.workers = cfg.workers;
    upkeep = maint_start(app.st, cfg.retain_s, cfg.max_store);
    if (upkeep == NULL) {
        srv_log(SRV_LOG_ERROR, "cannot start the store's upkeep thread");
        goto drain;
    }
    if (worker_pool_start(cfg.workers, app.q, app.st, &pool) != 0)
        goto drain;
    app.workers_up = 1;
    int port = 0;
    srv_http_opts hopts = {.listen = cfg.listen, .threads = cfg.http_threads,
                           .conn_timeout_s = cfg.conn_timeout_s,
                           .header_timeout_s = cfg.header_timeout_s,
                           .conn_limit = fds.conn_limit,
                           .per_ip_limit = (unsigned)cfg.max_conns_per_ip,
                           .pending_max = fds.pending_max};
    app.result_fds_max = fds.result_fds;
    http = srv_http_start(&app, &hopts, &port);
    if (http == NULL)
        goto drain;
    char host[128];
    snprintf(host, sizeof host, "%s", cfg.listen);
    char *colon = strrchr(host, ':');
    if (colon != NULL)
        *colon = '\0';
    srv_log_always("listening on http://%s:%d (data %s, %d workers, queue max %d%s)",
            host, port, cfg.data, cfg.workers, cfg.queue_max,
            app.auth ? ", bearer tokens required" : "");

    pthread_mutex_lock(&stop_lock);
    while (!stop_requested)
        pthread_cond_wait(&stop_cond, &stop_lock);
    pthread_mutex_unlock(&stop_lock);
    status = 0;

drain:
    app.draining = 1;
    queue_close_waits(app.q);
    queue_drain(app.q, cfg.drain_s * 1000, requeue_job, app.st);
    worker_pool_join(pool);
    app.workers_up = 0;
    srv_http_stop(http, 2000);
    maint_stop(upkeep);
    srv_log_always("stopped");
done:
    queue_free(app.q);
    store_close(app.st);
    srv_auth_free(app.auth);
    app.auth = NULL;
    free(app.openapi);
    free(app.web_dir);
    return status;
}
