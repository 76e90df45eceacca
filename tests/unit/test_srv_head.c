/* tests/unit/test_srv_head.c - the request head check (server/head.h).
 *
 * Each rule of RFC 9112 the gate enforces gets a head that breaks it and
 * the status it must draw, next to a head that only just keeps it (so a
 * check that rejects too much fails too).  Prefixes: a good head is never
 * decided before its blank line has arrived, and always at it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "server/head.h"

static unsigned status_of(const char *head)
{
    srv_head_verdict v;
    int decided = srv_head_check(head, strlen(head), 1, &v);
    assert_int_equal(decided, 1);
    if (v.status != 0)
        assert_non_null(v.detail);
    return v.status;
}

static void test_good_heads_pass_with_their_length(void **state)
{
    (void)state;
    const char *heads[] = {
        "GET /v1/jobs HTTP/1.1\r\nHost: x\r\n\r\n",
        "GET / HTTP/1.0\r\n\r\n",
        "\r\nGET / HTTP/1.1\r\nHost: x\r\n\r\n",          /* leading empty line */
        "GET / HTTP/1.1\nHost: x\n\n",                     /* bare LF */
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length: 12\r\n\r\n",
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length:\t 12\r\n\r\n",
        "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: Chunked\r\n\r\n",
        "GET / HTTP/1.1\r\nHost: x\r\nX-Empty:\r\nX-Tab:\tv\t\r\n\r\n",
        "GET / HTTP/1.1\r\nHost: x\r\nX-Latin1: caf\xe9\r\n\r\n",   /* obs-text */
        "GET /caf\xc3\xa9?a=%20 HTTP/1.1\r\nHost: x\r\n\r\n",
        "GET / HTTP/1.2\r\nHost: x\r\n\r\n",   /* a later 1.x is served as 1.1 */
        "M-SEARCH * HTTP/1.1\r\nHost: x\r\n\r\n",
    };
    for (size_t i = 0; i < sizeof heads / sizeof heads[0]; i++) {
        srv_head_verdict v;
        size_t n = strlen(heads[i]);
        assert_int_equal(srv_head_check(heads[i], n, 0, &v), 1);
        assert_int_equal(v.status, 0);
        assert_int_equal(v.head_len, n);
    }
}

static void test_body_after_the_head_is_not_read(void **state)
{
    (void)state;
    const char *msg = "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 4\r\n\r\n\x01\x02\r\n";
    srv_head_verdict v;
    assert_int_equal(srv_head_check(msg, strlen(msg), 0, &v), 1);
    assert_int_equal(v.status, 0);
    assert_int_equal(v.head_len, strlen(msg) - 4);
}

static void test_prefixes_of_a_good_head_wait_for_more(void **state)
{
    (void)state;
    const char *head = "POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n"
                       "Content-Length: 10\r\nAuthorization: Bearer abc\r\n\r\n";
    size_t n = strlen(head);
    for (size_t k = 0; k < n; k++) {
        srv_head_verdict v;
        assert_int_equal(srv_head_check(head, k, 0, &v), 0);
        /* the same prefix with the connection ended is an incomplete head */
        if (k > 0) {
            assert_int_equal(srv_head_check(head, k, 1, &v), 1);
            assert_int_equal(v.status, 400);
        }
    }
}

static void test_request_line_errors(void **state)
{
    (void)state;
    assert_int_equal(status_of("GET\r\n\r\n"), 400);
    assert_int_equal(status_of("GET /\r\n\r\n"), 400);                 /* HTTP/0.9 */
    assert_int_equal(status_of("GET  / HTTP/1.1\r\n\r\n"), 400);        /* two spaces */
    assert_int_equal(status_of("GET / HTTP/1.1 \r\n\r\n"), 400);
    assert_int_equal(status_of("G(T / HTTP/1.1\r\n\r\n"), 400);          /* not a token */
    assert_int_equal(status_of("GET / HTTP/1.10\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / http/1.1\r\n\r\n"), 400);
    assert_int_equal(status_of("GET /a\x7f HTTP/1.1\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/2.0\r\nHost: x\r\n\r\n"), 505);
    assert_int_equal(status_of("GET / HTTP/0.9\r\n\r\n"), 505);
}

static void test_header_line_errors(void **state)
{
    (void)state;
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHost: x\r\nnocolon\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHost : x\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\n: x\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHo(st: x\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHost: x\r\n folded\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHost: x\r\nX-A: a\x01" "b\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHost: x\r\nX-A: a\x7f\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHost: x\r\nX-A: a\rb\r\n\r\n"), 400);
    assert_int_equal(status_of("GET / HTTP/1.1\r\nHost: x\r\nHost: y\r\n\r\n"), 400);
}

static void test_framing_errors(void **state)
{
    (void)state;
    const char *pre = "POST / HTTP/1.1\r\nHost: x\r\n";
    char buf[256];
#define WITH(h) (snprintf(buf, sizeof buf, "%s%s\r\n\r\n", pre, h), buf)
    assert_int_equal(status_of(WITH("Content-Length: abc")), 400);
    assert_int_equal(status_of(WITH("Content-Length: -1")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 1.5")), 400);
    assert_int_equal(status_of(WITH("Content-Length:")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 5, 6")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 5\r\nContent-Length: 6")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 5\r\nContent-Length: 5")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 5, 5")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 5 ")), 400);   /* as libmicrohttpd */
    assert_int_equal(status_of(WITH("Content-Length: 5\t")), 400);
    assert_int_equal(status_of(WITH("Content-Length: +5")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 05")), 0);
    assert_int_equal(status_of(WITH("Content-Length: 999999999999999999")), 0);  /* 18 digits */
    assert_int_equal(status_of(WITH("Content-Length: 9999999999999999999")), 413);
    assert_int_equal(status_of(WITH("Content-Length: 99999999999999999999999")), 413);
    assert_int_equal(status_of(WITH("Transfer-Encoding: chunked\r\nContent-Length: 5")), 400);
    assert_int_equal(status_of(WITH("Content-Length: 5\r\nTransfer-Encoding: chunked")), 400);
    assert_int_equal(status_of(WITH("Transfer-Encoding: gzip, chunked")), 501);
    assert_int_equal(status_of(WITH("Transfer-Encoding: chunked, gzip")), 400);
    assert_int_equal(status_of(WITH("Transfer-Encoding: gzip")), 400);
    assert_int_equal(status_of(WITH("Transfer-Encoding: chunked\r\nTransfer-Encoding: chunked")),
                     501);
#undef WITH
}

static void test_size_limits(void **state)
{
    (void)state;
    static char buf[SRV_HEAD_MAX + 64];
    const char *pre = "GET / HTTP/1.1\r\nHost: x\r\nX-Pad: ";
    size_t fixed = strlen(pre) + 4;   /* the value's CRLF and the blank line */
    srv_head_verdict v;
    /* exactly SRV_HEAD_MAX bytes: served */
    memset(buf, 'a', sizeof buf);
    memcpy(buf, pre, strlen(pre));
    memcpy(buf + SRV_HEAD_MAX - 4, "\r\n\r\n", 4);
    assert_int_equal(srv_head_check(buf, SRV_HEAD_MAX, 0, &v), 1);
    assert_int_equal(v.status, 0);
    assert_int_equal(v.head_len, SRV_HEAD_MAX);
    assert_true(fixed < SRV_HEAD_MAX);
    /* one byte more: 431, whether or not its end has arrived */
    memset(buf, 'a', sizeof buf);
    memcpy(buf, pre, strlen(pre));
    memcpy(buf + SRV_HEAD_MAX - 3, "\r\n\r\n", 4);
    assert_int_equal(srv_head_check(buf, SRV_HEAD_MAX + 1, 0, &v), 1);
    assert_int_equal(v.status, 431);
    assert_int_equal(srv_head_check(buf, SRV_HEAD_MAX - 3, 0, &v), 0);
    /* a request line past the limit: 414 */
    memset(buf, 'a', sizeof buf);
    memcpy(buf, "GET /", 5);
    assert_int_equal(srv_head_check(buf, SRV_HEAD_MAX + 1, 0, &v), 1);
    assert_int_equal(v.status, 414);
}

static void test_binary_junk_is_rejected_at_once(void **state)
{
    (void)state;
    /* the first bytes of a TLS ClientHello: https:// sent to http:// */
    const char tls[] = "\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03";
    srv_head_verdict v;
    assert_int_equal(srv_head_check(tls, sizeof tls - 1, 0, &v), 1);
    assert_int_equal(v.status, 400);
    const char nul[] = "GET /\0";
    assert_int_equal(srv_head_check(nul, sizeof nul - 1, 0, &v), 1);
    assert_int_equal(v.status, 400);
    /* a partial line ending in CR waits for its LF */
    assert_int_equal(srv_head_check("GET / HTTP/1.1\r", 15, 0, &v), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good_heads_pass_with_their_length),
        cmocka_unit_test(test_body_after_the_head_is_not_read),
        cmocka_unit_test(test_prefixes_of_a_good_head_wait_for_more),
        cmocka_unit_test(test_request_line_errors),
        cmocka_unit_test(test_header_line_errors),
        cmocka_unit_test(test_framing_errors),
        cmocka_unit_test(test_size_limits),
        cmocka_unit_test(test_binary_junk_is_rejected_at_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
