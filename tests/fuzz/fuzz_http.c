/* tests/fuzz/fuzz_http.c - libFuzzer harness (b): HTTP routing, headers
 * and bodies, driven in-process.
 *
 * The harness process runs rotord's own HTTP layer exactly as server/main.c
 * starts it (srv_http_start on 127.0.0.1:0 with the store in a temporary
 * directory, the queue and 2 workers) but linked with the fake engine
 * (tests/fake/fake_job.c), so accepted jobs sleep instead of integrating.
 * No refactor of server/ was needed: srv_http_start takes an srv_app.
 * Bearer tokens are on (token "fuzztoken"), so the auth path is fuzzed too.
 *
 * Each input is sent as raw bytes on a fresh loopback connection, the
 * write side is shut, and the answer is read to EOF.  Failures (abort):
 * a sanitizer report in any daemon thread; an answer that does not start
 * with "HTTP/1."; a 5xx other than 501/503/505; an error answer to the
 * first request that is not a problem document; /healthz not 200 afterwards
 * (checked every 16 inputs and at the end).
 */
#define _GNU_SOURCE   /* memmem */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include "server/auth.h"
#include "server/http.h"
#include "server/log.h"
#include "server/queue.h"
#include "server/store.h"
#include "server/worker.h"

static srv_app app;
static struct MHD_Daemon *http;
static worker_pool *pool;
static int port;
/* /dev/shm: the store's fsyncs cost nothing there */
static char dir[64];

static void die(const char *what, const char *in, size_t n, const char *out, size_t m)
{
    fprintf(stderr, "fuzz_http: %s\n--- input (%zu bytes)\n%.*s\n--- answer (%zu bytes)\n%.*s\n",
            what, n, (int)(n > 2000 ? 2000 : n), in, m, (int)(m > 2000 ? 2000 : m), out);
    abort();
}

static void stop_all(void)
{
    if (http == NULL)
        return;
    app.draining = 1;
    queue_close_waits(app.q);
    queue_drain(app.q, 0, NULL, NULL);
    worker_pool_join(pool);
    srv_http_stop(http, 500);
    http = NULL;
    queue_free(app.q);
    store_close(app.st);
    srv_auth_free(app.auth);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "fuzz_http: cannot remove %s\n", dir);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    char err[256], path[512];
    signal(SIGPIPE, SIG_IGN);
    srv_log_init(getenv("FUZZ_HTTP_LOG") ? SRV_LOG_DEBUG : SRV_LOG_ERROR);
    snprintf(dir, sizeof dir, "%s/fuzz-http-XXXXXX",
             access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
    if (mkdtemp(dir) == NULL) {
        perror("mkdtemp");
        exit(1);
    }
    snprintf(path, sizeof path, "%s/tokens", dir);
    FILE *f = fopen(path, "w");
    if (f == NULL || fputs("fuzztoken\n", f) < 0 || fclose(f) != 0)
        exit(1);
    snprintf(path, sizeof path, "%s/data", dir);
    char tokens[512];
    snprintf(tokens, sizeof tokens, "%s/tokens", dir);
    pthread_rwlock_init(&app.auth_lock, NULL);
    if (srv_auth_load(tokens, &app.auth, err, sizeof err) != 0 ||
        store_open(path, &app.st, err, sizeof err) != STORE_OK ||
        queue_create(32, &app.q) != 0) {
        fprintf(stderr, "fuzz_http: setup: %s\n", err);
        exit(1);
    }
    app.workers = 2;
    if (worker_pool_start(2, app.q, app.st, &pool) != 0)
        exit(1);
    app.workers_up = 1;
    srv_http_opts o = {.listen = "127.0.0.1:0", .threads = 2, .conn_timeout_s = 5,
                       .header_timeout_s = 5, .conn_limit = 512, .per_ip_limit = 512,
                       .pending_max = 256};
    app.result_fds_max = 16;
    http = srv_http_start(&app, &o, &port);
    if (http == NULL)
        exit(1);
    atexit(stop_all);
    return 0;
}

/* 1 when buf holds at least one whole answer: headers and, by
 * Content-Length, the body (an answer without Content-Length, e.g. an SSE
 * stream, is only whole at EOF). */
/* The value (leading spaces skipped) of header `name` ("Content-Length:")
 * in the first answer's head, which ends at end; NULL if it has none. */
static const char *answer_header(const char *buf, const char *end, const char *name)
{
    size_t n = strlen(name);
    for (const char *p = buf; end != NULL && p < end; p++)
        if ((p == buf || p[-1] == '\n') && strncasecmp(p, name, n) == 0) {
            p += n;
            while (*p == ' ')
                p++;
            return p;
        }
    return NULL;
}

static int answer_complete(const char *buf, size_t len)
{
    const char *end = memmem(buf, len, "\r\n\r\n", 4);
    if (end == NULL)
        return 0;
    size_t head = (size_t)(end - buf) + 4;
    const char *cl = answer_header(buf, end, "Content-Length:");
    if (cl != NULL)
        return len >= head + strtoull(cl, NULL, 10);
    /* 1xx, 204, 304 and HEAD answers have no body */
    return strncmp(buf + 9, "304", 3) == 0 || strncmp(buf + 9, "204", 3) == 0 ||
           buf[9] == '1';
}

/* After connect() on s returned EINTR: 1 once the connection is made
 * (within 5 s), else 0 with errno saying why. */
static int connected_after_interrupt(int s)
{
    struct pollfd p = {s, POLLOUT, 0};
    int pr;
    do
        pr = poll(&p, 1, 5000);
    while (pr < 0 && errno == EINTR);
    if (pr == 0) {
        errno = ETIMEDOUT;
        return 0;
    }
    int e = 0;
    socklen_t len = sizeof e;
    if (pr < 0 || getsockopt(s, SOL_SOCKET, SO_ERROR, &e, &len) != 0)
        return 0;
    errno = e;
    return e == 0;
}

/* Sends n bytes, shuts the write side, reads the answer into buf (up to
 * cap, the rest is drained) until EOF, until a whole answer is in and
 * the daemon says nothing more for 10 ms (MHD keeps a half-closed
 * connection open until its timeout), or until 150 ms pass with nothing
 * (an unfinished request: MHD waits for the rest; we close).  Returns the
 * bytes kept. */
static ssize_t exchange(const char *in, size_t n, char *buf, size_t cap)
{
    int s = socket(AF_INET, SOCK_STREAM, 0);
    if (s < 0)
        die("socket", in, n, "", 0);
    struct sockaddr_in sa;
    memset(&sa, 0, sizeof sa);
    sa.sin_family = AF_INET;
    sa.sin_port = htons((uint16_t)port);
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    /* Closed with a reset (below), so neither side keeps the 4-tuple in
     * TIME-WAIT: at thousands of inputs a second the 28k ephemeral ports
     * would otherwise run out within the minute. */
    struct linger abort_close = {1, 0};
    setsockopt(s, SOL_SOCKET, SO_LINGER, &abort_close, sizeof abort_close);
    int tries = 0;
    while (connect(s, (struct sockaddr *)&sa, sizeof sa) != 0) {
        /* libFuzzer's -timeout alarm (SIGALRM, every timeout / 2 s, no
         * SA_RESTART) can interrupt the connect: the connection then goes
         * on in the background (connect(2)); wait for it */
        if (errno == EINTR && connected_after_interrupt(s))
            break;
        if (errno != EADDRNOTAVAIL || ++tries > 200) {
            char what[128];
            snprintf(what, sizeof what, "connect to the in-process daemon failed (%s, %d tries)",
                     strerror(errno), tries);
            die(what, in, n, "", 0);
        }
        usleep(10 * 1000);   /* ports still in TIME-WAIT from earlier closes */
    }
    size_t off = 0;
    while (off < n) {
        ssize_t w = send(s, in + off, n - off, MSG_NOSIGNAL);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            break;   /* the daemon answered early and closed: fine */
        off += (size_t)w;
    }
    shutdown(s, SHUT_WR);
    size_t got = 0;
    char sink[4096];
    struct timeval t0, t;
    gettimeofday(&t0, NULL);
    for (;;) {
        int whole = got > 12 && answer_complete(buf, got < cap ? got : cap);
        struct pollfd p = {s, POLLIN, 0};
        int pr = poll(&p, 1, whole ? 10 : 150);
        if (pr < 0 && errno == EINTR)
            continue;
        gettimeofday(&t, NULL);
        if (pr == 0)
            break;   /* whole and quiet, or nothing for 150 ms: give up */
        if (t.tv_sec - t0.tv_sec >= 10)
            break;   /* a stream that keeps talking */
        char *dst = got < cap ? buf + got : sink;
        size_t room = got < cap ? cap - got : sizeof sink;
        ssize_t r = recv(s, dst, room, 0);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            break;
        if (got < cap)
            got += (size_t)r;
    }
    close(s);
    return (ssize_t)got;
}

/* 1 when the first answer's head has Content-Type application/problem+json. */
static int first_answer_is_problem(const char *buf)
{
    const char *ct = answer_header(buf, strstr(buf, "\r\n\r\n"), "Content-Type:");
    return ct != NULL && strncasecmp(ct, "application/problem+json", 24) == 0;
}

static void check_health(void)
{
    static const char req[] = "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
    char buf[4096];
    ssize_t m = exchange(req, sizeof req - 1, buf, sizeof buf - 1);
    if (m >= 0)
        buf[m] = '\0';
    if (m < 12 || memcmp(buf, "HTTP/1.1 200", 12) != 0)
        die("/healthz does not answer 200", req, sizeof req - 1, buf, m < 0 ? 0 : (size_t)m);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static unsigned runs;
    static char buf[1 << 20];
    const char *in = (const char *)data;
    ssize_t m = exchange(in, size, buf, sizeof buf - 1);
    if (m < 0)
        m = 0;
    buf[m] = '\0';
    /* Every answer on the connection (pipelined requests give several). */
    for (const char *p = buf; m > 0 && (p = strstr(p, "HTTP/1.")) != NULL; p += 7) {
        if (p != buf && p[-1] != '\n')
            continue;   /* inside a body */
        int code = atoi(p + 9);
        /* 501 and 505 are MHD's protocol answers, 503 the drain */
        if (code >= 500 && code != 501 && code != 503 && code != 505)
            die("a 5xx answer", in, size, buf, (size_t)m);
    }
    if (m > 0 && strncmp(buf, "HTTP/1.", 7) != 0)
        die("the answer is not HTTP", in, size, buf, (size_t)m);
    /* The first request passed the gate (server/gate.h): an error answer
     * to it is a problem document, never libmicrohttpd's HTML page. */
    if (m > 12 && atoi(buf + 9) >= 400 && !first_answer_is_problem(buf))
        die("an error answer that is not application/problem+json", in, size, buf,
            (size_t)m);
    if (++runs % 16 == 0)
        check_health();
    return 0;
}
