/* server/mpi_runner.c - see mpi_runner.h.
 *
 * The child is "/bin/sh -c '<launcher> "$@"' sh <rotor-sweep> - -o /dev/null
 * --progress --tasks-out -", spawned in its own process group.  Nothing
 * goes through files, so rank 0 may run on any node: mpirun forwards our
 * pipe to rank 0's stdin (the request) and rank 0's stdout and stderr back
 * (lines "task I HEX" and "progress D N").  The launcher string is the
 * operator's, shell syntax by design (like a hostfile option).
 */
#define _GNU_SOURCE   /* pipe2: close-on-exec from the start */
#include "server/mpi_runner.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "api/task_io.h"
#include "server/log.h"
#include "server/util.h"

extern char **environ;

#define KILL_GRACE_MS 2000
#define TAIL_LEN 1024

static struct {
    int on;
    int threshold;
    char launcher[2048];
    char sweep[PATH_MAX];
} g_mpi;

int mpi_runner_configure(const char *launcher, int threshold, const char *sweep_bin, char *err,
                         size_t errsz)
{
    memset(&g_mpi, 0, sizeof g_mpi);
    if (launcher == NULL || launcher[0] == '\0')
        return 0;
    if (strlen(launcher) >= sizeof g_mpi.launcher) {
        snprintf(err, errsz, "--mpi-launcher: too long");
        return -1;
    }
    if (sweep_bin == NULL) {
        char self[PATH_MAX];
        ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
        if (n <= 0) {
            snprintf(err, errsz, "--mpi-launcher: cannot find rotor-sweep: %s", strerror(errno));
            return -1;
        }
        self[n] = '\0';
        char *slash = strrchr(self, '/');
        if (slash)
            *slash = '\0';
        if ((size_t)snprintf(g_mpi.sweep, sizeof g_mpi.sweep, "%s/rotor-sweep", self) >=
            sizeof g_mpi.sweep) {
            snprintf(err, errsz, "--mpi-launcher: path too long");
            return -1;
        }
    } else if ((size_t)snprintf(g_mpi.sweep, sizeof g_mpi.sweep, "%s", sweep_bin) >=
               sizeof g_mpi.sweep) {
        snprintf(err, errsz, "--mpi-launcher: path too long");
        return -1;
    }
    if (access(g_mpi.sweep, X_OK) != 0) {
        snprintf(err, errsz, "--mpi-launcher: %s: %s (built only where MPI is installed)",
                 g_mpi.sweep, strerror(errno));
        return -1;
    }
    memcpy(g_mpi.launcher, launcher, strlen(launcher) + 1);
    g_mpi.threshold = threshold > 0 ? threshold : 1;
    g_mpi.on = 1;
    return 0;
}

int mpi_runner_wants(const api_job *job)
{
    return g_mpi.on && api_job_task_portable(job, 0) &&
           api_job_task_count(job) >= g_mpi.threshold;
}

/* ---- the child's output --------------------------------------------------- */

typedef struct line_buf {
    char *p;
    size_t n, cap;
} line_buf;

typedef struct child_io {
    api_job *job;
    api_progress_fn progress;
    void *ctx;
    int imported, bad, oom;
    char tail[TAIL_LEN];       /* the last stderr line that was not progress */
} child_io;

static int hex_val(int c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    return -1;
}

/* "task I HEX": decode in place and import */
static void task_line(child_io *io, char *line)
{
    char *end;
    long i = strtol(line + 5, &end, 10);
    if (end == line + 5 || *end != ' ' || i < 0 || i >= api_job_task_count(io->job)) {
        io->bad = 1;
        return;
    }
    char *hex = end + 1;
    size_t n = strlen(hex);
    if (n % 2 != 0) {
        io->bad = 1;
        return;
    }
    for (size_t k = 0; k < n / 2; k++) {
        int hi = hex_val(hex[2 * k]), lo = hex_val(hex[2 * k + 1]);
        if (hi < 0 || lo < 0) {
            io->bad = 1;
            return;
        }
        hex[k] = (char)(hi << 4 | lo);
    }
    api_status st = api_job_task_import(io->job, (int)i, hex, n / 2);
    if (st == API_OK)
        io->imported++;
    else if (st == API_ENOMEM)
        io->oom = 1;
    else
        io->bad = 1;
}

static void stderr_line(child_io *io, const char *line)
{
    int done, total;
    char extra;
    if (sscanf(line, "progress %d %d%c", &done, &total, &extra) == 2 && total > 0) {
        if (io->progress)   /* 1.0 only once every result is imported */
            io->progress(io->ctx, 0, 0.99 * done / total);
        return;
    }
    if (line[0] != '\0')
        snprintf(io->tail, sizeof io->tail, "%s", line);
}

/* Reads what the (non-blocking) fd has and handles each complete line
 * (\n or \r\n).  0 read some, 2 nothing there now, 1 end of file, -1 error. */
static int drain_fd(int fd, line_buf *b, child_io *io, int is_stdout)
{
    char chunk[65536];
    ssize_t got = read(fd, chunk, sizeof chunk);
    if (got < 0)
        return errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK ? 2 : -1;
    if (got == 0)
        return 1;
    if (b->n + (size_t)got + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 65536;
        while (cap < b->n + (size_t)got + 1)
            cap *= 2;
        char *p = realloc(b->p, cap);
        if (!p) {
            io->oom = 1;
            return -1;
        }
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->n, chunk, (size_t)got);
    b->n += (size_t)got;
    size_t start = 0;
    for (size_t k = 0; k < b->n; k++) {
        if (b->p[k] != '\n')
            continue;
        size_t e = k;
        if (e > start && b->p[e - 1] == '\r')   /* a pty on the way adds \r */
            e--;
        b->p[e] = '\0';
        char *line = b->p + start;
        if (!is_stdout)
            stderr_line(io, line);
        else if (strncmp(line, "task ", 5) == 0)
            task_line(io, line);
        start = k + 1;
    }
    memmove(b->p, b->p + start, b->n - start);
    b->n -= start;
    return 0;
}

/* ---- the run ------------------------------------------------------------------ */

static int set_nonblock(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    return fl < 0 ? -1 : fcntl(fd, F_SETFL, fl | O_NONBLOCK);
}

static void close_fd(int *fd)
{
    if (*fd >= 0)
        close(*fd);
    *fd = -1;
}

/* Spawns the child in its own process group with pipes for its stdin,
 * stdout and stderr.  The child's pid, or -1. */
static pid_t spawn_child(int *in_w, int *out_r, int *err_r)
{
    int pin[2] = {-1, -1}, pout[2] = {-1, -1}, perr[2] = {-1, -1};
    pid_t pid = -1;
    char script[sizeof g_mpi.launcher + 16];
    snprintf(script, sizeof script, "exec %s \"$@\"", g_mpi.launcher);
    char *argv[] = {"sh", "-c", script, "sh", g_mpi.sweep, "-", "-o", "/dev/null", "--progress",
                    "--tasks-out", "-", NULL};
    posix_spawn_file_actions_t fa;
    posix_spawnattr_t attr;
    int fa_ok = 0, attr_ok = 0;
    /* close-on-exec, so that a child started meanwhile by another worker
     * does not hold this child's stdin open (rank 0 reads to its end) */
    if (pipe2(pin, O_CLOEXEC) != 0 || pipe2(pout, O_CLOEXEC) != 0 ||
        pipe2(perr, O_CLOEXEC) != 0)
        goto done;
    if (posix_spawn_file_actions_init(&fa) != 0)
        goto done;
    fa_ok = 1;
    if (posix_spawnattr_init(&attr) != 0)
        goto done;
    attr_ok = 1;
    sigset_t def;
    sigemptyset(&def);
    sigaddset(&def, SIGTERM);
    sigaddset(&def, SIGINT);
    sigaddset(&def, SIGPIPE);
    sigset_t none;
    sigemptyset(&none);
    if (posix_spawn_file_actions_adddup2(&fa, pin[0], 0) != 0 ||
        posix_spawn_file_actions_adddup2(&fa, pout[1], 1) != 0 ||
        posix_spawn_file_actions_adddup2(&fa, perr[1], 2) != 0 ||
        posix_spawnattr_setpgroup(&attr, 0) != 0 || posix_spawnattr_setsigdefault(&attr, &def) != 0 ||
        posix_spawnattr_setsigmask(&attr, &none) != 0 ||
        posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF |
                                            POSIX_SPAWN_SETSIGMASK) != 0)
        goto done;
    if (posix_spawn(&pid, "/bin/sh", &fa, &attr, argv, environ) != 0)
        pid = -1;
done:
    if (fa_ok)
        posix_spawn_file_actions_destroy(&fa);
    if (attr_ok)
        posix_spawnattr_destroy(&attr);
    close_fd(&pin[0]);
    close_fd(&pout[1]);
    close_fd(&perr[1]);
    if (pid < 0) {
        close_fd(&pin[1]);
        close_fd(&pout[0]);
        close_fd(&perr[0]);
    }
    *in_w = pin[1];
    *out_r = pout[0];
    *err_r = perr[0];
    return pid;
}

api_status mpi_runner_run(api_job *job, const volatile int *cancel, api_progress_fn progress,
                          void *ctx)
{
    child_io io = {.job = job, .progress = progress, .ctx = ctx};
    line_buf ob = {0}, eb = {0};
    int in_w, out_r, err_r;
    pid_t pid = spawn_child(&in_w, &out_r, &err_r);
    if (pid < 0) {
        srv_log(SRV_LOG_ERROR, "mpi: cannot start %s: %s", g_mpi.launcher, strerror(errno));
        return API_EFAILED;
    }
    srv_log(SRV_LOG_INFO, "mpi: %d points via '%s' (pid %d)", api_job_task_count(job),
            g_mpi.launcher, (int)pid);
    set_nonblock(in_w);
    set_nonblock(out_r);
    set_nonblock(err_r);
    const char *req = api_job_canonical(job);
    size_t req_len = strlen(req), req_at = 0;
    ssize_t w0 = write(in_w, req, req_len);   /* all of it, as a rule */
    if (w0 > 0)
        req_at = (size_t)w0;
    if (req_at >= req_len)
        close_fd(&in_w);
    /* One task here first: a job makes its sweep with its first task, and
     * imports go into that sweep; its failure (no base system) is the
     * job's.  The child computes meanwhile. */
    api_status local = api_job_run_task(job, 0, cancel, NULL, NULL);
    int status = 0, reaped = 0, killed = 0;
    int64_t kill_at = 0;
    while (!reaped) {
        if (((cancel && __atomic_load_n(cancel, __ATOMIC_RELAXED)) || local != API_OK || io.oom) && !killed) {
            kill(-pid, SIGTERM);
            killed = 1;
            kill_at = srv_mono_ms() + KILL_GRACE_MS;
        } else if (killed == 1 && srv_mono_ms() >= kill_at) {
            kill(-pid, SIGKILL);
            killed = 2;
        }
        struct pollfd fds[3];
        int nf = 0, i_out = -1, i_err = -1, i_in = -1;
        if (out_r >= 0) {
            fds[nf] = (struct pollfd){out_r, POLLIN, 0};
            i_out = nf++;
        }
        if (err_r >= 0) {
            fds[nf] = (struct pollfd){err_r, POLLIN, 0};
            i_err = nf++;
        }
        if (in_w >= 0) {
            fds[nf] = (struct pollfd){in_w, POLLOUT, 0};
            i_in = nf++;
        }
        int rc = nf ? poll(fds, (nfds_t)nf, 100) : 0;
        if (nf == 0)
            usleep(50000);
        if (rc > 0 && i_in >= 0 && fds[i_in].revents) {
            ssize_t w = fds[i_in].revents & POLLOUT ? write(in_w, req + req_at, req_len - req_at)
                                                    : -1;
            if (w > 0)
                req_at += (size_t)w;
            if (w < 0 && errno != EAGAIN && errno != EINTR)
                req_at = req_len;   /* the child went away: its exit says why */
            if (req_at >= req_len)
                close_fd(&in_w);    /* end of file: the request is complete */
        }
        if (rc > 0 && i_out >= 0 && fds[i_out].revents) {
            int d = drain_fd(out_r, &ob, &io, 1);
            if (d == 1 || d == -1)
                close_fd(&out_r);
        }
        if (rc > 0 && i_err >= 0 && fds[i_err].revents) {
            int d = drain_fd(err_r, &eb, &io, 0);
            if (d == 1 || d == -1)
                close_fd(&err_r);
        }
        pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid || (w < 0 && errno == ECHILD))
            reaped = 1;
    }
    /* what the child wrote before it ended */
    while (out_r >= 0 && drain_fd(out_r, &ob, &io, 1) == 0)
        ;
    while (err_r >= 0 && drain_fd(err_r, &eb, &io, 0) == 0)
        ;
    close_fd(&in_w);
    close_fd(&out_r);
    close_fd(&err_r);
    free(ob.p);
    free(eb.p);
    int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (local != API_OK)
        return local;   /* cancelled, or the sweep's base system failed */
    if (cancel && __atomic_load_n(cancel, __ATOMIC_RELAXED))
        return API_ECANCELLED;
    if (io.oom)
        return API_ENOMEM;
    if (code != 0 || io.bad || io.imported != api_job_task_count(job)) {
        srv_log(SRV_LOG_ERROR, "mpi: '%s' rotor-sweep exited %d with %d of %d results%s: %s",
                g_mpi.launcher, code, io.imported, api_job_task_count(job),
                io.bad ? " (bad output)" : "", io.tail[0] ? io.tail : "no message");
        return API_EFAILED;
    }
    if (progress)
        progress(ctx, 0, 1.0);
    return API_OK;
}
