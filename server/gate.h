/* server/gate.h - the connection gate in front of libmicrohttpd.
 *
 * rotord owns its listening socket.  The gate thread accepts each
 * connection, waits (poll, MSG_PEEK: nothing is consumed) for the head of
 * its first request, checks it (head.h) and then hands the socket to
 * libmicrohttpd with MHD_add_connection, which reads the same bytes again.
 * A head that libmicrohttpd would answer itself with an HTML page is
 * answered here with a problem document instead (400, 413, 414, 431, 501,
 * 505), as is one that is not complete when the header deadline passes
 * (408; a connection that sent nothing is just closed).  After answering,
 * the gate shuts its write side and reads what the client still sends for
 * up to 2 s before closing, so the answer is not lost to a reset.
 *
 * Only a connection's first request passes the gate: later requests on a
 * kept-alive connection are parsed by libmicrohttpd alone (docs/operations.md).
 *
 * Thread safety: gate_open/gate_start/gate_close from one thread (main);
 * the gate's own thread does everything else. */
#ifndef SRV_GATE_H
#define SRV_GATE_H

#include <microhttpd.h>
#include <sys/socket.h>

typedef struct gate gate;

/* Binds and listens on sa (port 0: any); *port gets the bound port.
 * Allocates: free with gate_close.  NULL on failure, errno set. */
gate *gate_open(const struct sockaddr *sa, socklen_t sa_len, int *port);

/* Starts the gate thread, which hands good connections to d (started with
 * MHD_USE_NO_LISTEN_SOCKET | MHD_USE_ITC).  deadline_ms bounds the time a
 * first request head may take; conn_limit is d's connection limit (past it
 * a connection is answered 503).  0 on success. */
int gate_start(gate *g, struct MHD_Daemon *d, int deadline_ms, unsigned conn_limit);

/* Stops accepting, closes the connections still in the gate, frees g.
 * Call before MHD_stop_daemon.  NULL is a no-op. */
void gate_close(gate *g);

#endif
