/* server/head.h - the syntax check of a request head (RFC 9112 s2-s6).
 *
 * libmicrohttpd 0.9.75 answers a request head it cannot parse (no colon
 * in a header line, a non-numeric Content-Length, HTTP/2.0, oversized
 * headers, ...) itself, with an HTML page, before rotord sees a request,
 * and it has no hook for that body.  rotord promises a problem document
 * for every 4xx, so the connection gate (gate.h) checks each connection's
 * first request head with this function and answers the bad ones itself.
 * The check is stricter than libmicrohttpd where RFC 9112 says "MUST
 * reject" (whitespace before a colon, obsolete line folding, Content-Length
 * next to Transfer-Encoding), so a head it accepts is one libmicrohttpd
 * parses too.
 *
 * Pure function, no I/O, no allocation; thread safe. */
#ifndef SRV_HEAD_H
#define SRV_HEAD_H

#include <stddef.h>

/* The largest request head accepted (request line, headers, blank line):
 * past it a request gets 431 (414 while still in the request line). */
#define SRV_HEAD_MAX (16 * 1024)

typedef struct srv_head_verdict {
    unsigned status;      /* 0: well formed; else the HTTP status to answer */
    const char *detail;   /* why, for the problem document (static text) */
    size_t head_len;      /* bytes of the head including the blank line; 0
                           * while the head is incomplete */
} srv_head_verdict;

/* Checks the first n bytes a client sent on a fresh connection.  Returns 1
 * when it is decided (v->status 0 with head_len set, or an error status),
 * 0 when more bytes are needed to decide; `ended` says the client sent no
 * more (then an incomplete head is a 400).  Bytes past the head (a body,
 * pipelined requests) are not looked at. */
int srv_head_check(const char *buf, size_t n, int ended, srv_head_verdict *v);

#endif
