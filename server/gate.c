/* server/gate.c - see gate.h. */
#define _GNU_SOURCE   /* accept4, pipe2, POLLRDHUP */
#include "server/gate.h"

#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "server/head.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/util.h"

/* Connections waiting for their first head: the listening socket is not
 * polled while this many wait (the kernel's backlog holds the next). */
#define GATE_PENDING_MAX 1024
/* How long an answered connection is read and discarded before closing. */
#define GATE_LINGER_MS 2000

/* The metrics label of the answers the gate gives (metrics.h compares
 * labels by address). */
static const char gate_metrics_label[] = "head";

enum { GATE_HEAD, GATE_LINGER };

typedef struct gate_conn {
    int fd;
    int state;
    int64_t deadline_ms;        /* srv_mono_ms() */
    size_t seen;                /* bytes of head peeked so far */
    struct sockaddr_storage addr;
    socklen_t addr_len;
} gate_conn;

struct gate {
    int listen_fd;
    int wake[2];                /* a byte on wake[1] stops the thread */
    pthread_t thread;
    int started;
    struct MHD_Daemon *mhd;
    int deadline_ms;
    unsigned conn_limit;
    gate_conn conns[GATE_PENDING_MAX];
    size_t nconns;
    int64_t accept_paused_until_ms;   /* out of descriptors: srv_mono_ms() */
    struct pollfd fds[GATE_PENDING_MAX + 2];
    char buf[SRV_HEAD_MAX + 1];
};

gate *gate_open(const struct sockaddr *sa, socklen_t sa_len, int *port)
{
    gate *g = calloc(1, sizeof *g);
    if (g == NULL)
        return NULL;
    g->wake[0] = g->wake[1] = -1;
    g->listen_fd = socket(sa->sa_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (g->listen_fd < 0)
        goto fail;
    int one = 1;
    if (setsockopt(g->listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0)
        goto fail;
    if (sa->sa_family == AF_INET6 &&
        setsockopt(g->listen_fd, IPPROTO_IPV6, IPV6_V6ONLY, &one, sizeof one) != 0)
        goto fail;
    if (bind(g->listen_fd, sa, sa_len) != 0 || listen(g->listen_fd, SOMAXCONN) != 0)
        goto fail;
    struct sockaddr_storage bound;
    socklen_t bound_len = sizeof bound;
    if (getsockname(g->listen_fd, (struct sockaddr *)&bound, &bound_len) != 0)
        goto fail;
    *port = bound.ss_family == AF_INET6 ? ntohs(((struct sockaddr_in6 *)&bound)->sin6_port)
                                        : ntohs(((struct sockaddr_in *)&bound)->sin_port);
    if (pipe2(g->wake, O_CLOEXEC | O_NONBLOCK) != 0)
        goto fail;
    return g;
fail:;
    int saved = errno;
    gate_close(g);
    errno = saved;
    return NULL;
}

static void set_rcvlowat(int fd, int bytes)
{
    /* poll then reports the socket readable only once `bytes` are queued,
     * so a head that arrives a byte at a time does not spin the loop */
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVLOWAT, &bytes, sizeof bytes);
}

static void conn_drop(gate *g, size_t i)
{
    close(g->conns[i].fd);
    g->conns[i] = g->conns[--g->nconns];
}

/* Answers a problem document, shuts the write side and lingers. */
static void conn_answer(gate *g, size_t i, unsigned status, const char *detail)
{
    gate_conn *c = &g->conns[i];
    char body[512], msg[1024], date[64];
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    strftime(date, sizeof date, "%a, %d %b %Y %H:%M:%S GMT", &tm);
    int blen = snprintf(body, sizeof body,
                        "{\"type\":\"about:blank\",\"title\":\"%s\",\"status\":%u,"
                        "\"detail\":\"%s\"}",
                        srv_status_reason(status), status, detail);
    int mlen = snprintf(msg, sizeof msg,
                        "HTTP/1.1 %u %s\r\nDate: %s\r\nContent-Type: application/problem+json"
                        "\r\nContent-Length: %d\r\nConnection: close\r\n%s\r\n%s",
                        status, srv_status_reason(status), date, blen,
                        status == 503 ? "Retry-After: 1\r\n" : "", body);
    /* a fresh connection's send buffer takes a kilobyte: one send suffices */
    (void)send(c->fd, msg, (size_t)mlen, MSG_NOSIGNAL | MSG_DONTWAIT);
    shutdown(c->fd, SHUT_WR);
    set_rcvlowat(c->fd, 1);
    c->state = GATE_LINGER;
    c->deadline_ms = srv_mono_ms() + GATE_LINGER_MS;
    metrics_http(gate_metrics_label, status);
    srv_log(SRV_LOG_WARN, "answered %u to a request head: %s", status, detail);
}

static int mhd_full(gate *g)
{
    const union MHD_DaemonInfo *info =
        MHD_get_daemon_info(g->mhd, MHD_DAEMON_INFO_CURRENT_CONNECTIONS);
    return g->conn_limit > 0 && info != NULL && info->num_connections >= g->conn_limit;
}

/* Good head: the socket goes to libmicrohttpd, which closes it in any case. */
static void conn_hand_over(gate *g, size_t i)
{
    gate_conn c = g->conns[i];
    if (mhd_full(g)) {
        conn_answer(g, i, 503, "too many open connections; retry shortly");
        return;
    }
    g->conns[i] = g->conns[--g->nconns];
    set_rcvlowat(c.fd, 1);
    if (MHD_add_connection(g->mhd, c.fd, (const struct sockaddr *)&c.addr, c.addr_len) !=
        MHD_YES)
        srv_log(SRV_LOG_WARN, "http: a connection could not be added (%s)", strerror(errno));
}

static void conn_readable(gate *g, size_t i, short revents)
{
    gate_conn *c = &g->conns[i];
    if (c->state == GATE_LINGER) {
        ssize_t n = recv(c->fd, g->buf, sizeof g->buf, MSG_DONTWAIT);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR))
            conn_drop(g, i);
        return;
    }
    ssize_t n = recv(c->fd, g->buf, sizeof g->buf, MSG_PEEK | MSG_DONTWAIT);
    if (n < 0) {
        if (errno != EAGAIN && errno != EINTR)
            conn_drop(g, i);
        return;
    }
    if (n == 0) {   /* closed before a byte: nothing to answer */
        conn_drop(g, i);
        return;
    }
    srv_head_verdict v;
    int ended = (revents & (POLLRDHUP | POLLHUP)) != 0;
    if (!srv_head_check(g->buf, (size_t)n, ended, &v)) {
        c->seen = (size_t)n;
        set_rcvlowat(c->fd, (int)n + 1);
        return;
    }
    if (v.status != 0)
        conn_answer(g, i, v.status, v.detail);
    else
        conn_hand_over(g, i);
}

static void accept_new(gate *g)
{
    while (g->nconns < GATE_PENDING_MAX) {
        gate_conn *c = &g->conns[g->nconns];
        c->addr_len = sizeof c->addr;
        c->fd = accept4(g->listen_fd, (struct sockaddr *)&c->addr, &c->addr_len,
                        SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (c->fd < 0) {
            if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
                /* the listening socket stays readable: without a pause the
                 * loop would spin until a descriptor is freed */
                srv_log(SRV_LOG_WARN, "http: accept: %s; pausing 100 ms", strerror(errno));
                g->accept_paused_until_ms = srv_mono_ms() + 100;
            }
            return;   /* EAGAIN: none left; the others are the client's */
        }
        c->state = GATE_HEAD;
        c->seen = 0;
        c->deadline_ms = srv_mono_ms() + g->deadline_ms;
        g->nconns++;
    }
}

static void expire(gate *g, int64_t now)
{
    for (size_t i = g->nconns; i-- > 0;) {
        gate_conn *c = &g->conns[i];
        if (now < c->deadline_ms)
            continue;
        if (c->state == GATE_HEAD && c->seen > 0)
            conn_answer(g, i, 408, "the request head did not arrive in time");
        else
            conn_drop(g, i);   /* idle, or done lingering */
    }
}

static void *gate_main(void *arg)
{
    gate *g = arg;
    for (;;) {
        int64_t now = srv_mono_ms(), next = -1;
        int accepting = g->nconns < GATE_PENDING_MAX && now >= g->accept_paused_until_ms;
        if (!accepting && g->nconns < GATE_PENDING_MAX)
            next = g->accept_paused_until_ms;
        nfds_t nfds = 0;
        g->fds[nfds++] = (struct pollfd){.fd = g->wake[0], .events = POLLIN};
        g->fds[nfds++] = (struct pollfd){.fd = accepting ? g->listen_fd : -1,
                                         .events = POLLIN};
        for (size_t i = 0; i < g->nconns; i++) {
            g->fds[nfds++] = (struct pollfd){.fd = g->conns[i].fd,
                                             .events = POLLIN | POLLRDHUP};
            if (next < 0 || g->conns[i].deadline_ms < next)
                next = g->conns[i].deadline_ms;
        }
        int timeout = next < 0 ? -1 : next <= now ? 0 : (int)(next - now);
        int r = poll(g->fds, nfds, timeout);
        if (r < 0 && errno != EINTR) {
            srv_log(SRV_LOG_ERROR, "http: poll: %s", strerror(errno));
            usleep(100 * 1000);
            continue;
        }
        if (g->fds[0].revents != 0)
            break;
        /* back to front: handling entry i only moves the last entry into i */
        for (size_t k = nfds; k-- > 2;) {
            size_t i = k - 2;
            if (g->fds[k].revents != 0 && i < g->nconns && g->conns[i].fd == g->fds[k].fd)
                conn_readable(g, i, g->fds[k].revents);
        }
        expire(g, srv_mono_ms());
        if (g->fds[1].revents != 0)
            accept_new(g);
    }
    return NULL;
}

int gate_start(gate *g, struct MHD_Daemon *d, int deadline_ms, unsigned conn_limit)
{
    g->mhd = d;
    g->deadline_ms = deadline_ms;
    g->conn_limit = conn_limit;
    if (pthread_create(&g->thread, NULL, gate_main, g) != 0)
        return -1;
    g->started = 1;
    return 0;
}

void gate_close(gate *g)
{
    if (g == NULL)
        return;
    if (g->started) {
        char b = 1;
        while (write(g->wake[1], &b, 1) < 0 && errno == EINTR)
            ;
        pthread_join(g->thread, NULL);
    }
    while (g->nconns > 0)
        conn_drop(g, g->nconns - 1);
    if (g->listen_fd >= 0)
        close(g->listen_fd);
    for (int i = 0; i < 2; i++)
        if (g->wake[i] >= 0)
            close(g->wake[i]);
    free(g);
}
