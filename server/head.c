/* server/head.c - see head.h. */
#include "server/head.h"

#include <string.h>
#include <strings.h>

/* RFC 9110 s5.6.2 tchar */
static int is_tchar(unsigned char c)
{
    if ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'))
        return 1;
    return c != '\0' && strchr("!#$%&'*+-.^_`|~", c) != NULL;
}

/* field-value bytes: HTAB, SP, VCHAR, obs-text (RFC 9110 s5.5) */
static int is_field_byte(unsigned char c) { return c == '\t' || (c >= 0x20 && c != 0x7f); }

static int decide(srv_head_verdict *v, unsigned status, const char *detail)
{
    v->status = status;
    v->detail = detail;
    v->head_len = 0;
    return 1;
}

/* A line still arriving: reject it now if a byte already makes it invalid
 * (a TLS handshake or binary junk is answered at once). */
static int partial_line_bad(const char *p, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)p[i];
        if (c == '\r' && i + 1 == len)
            break;   /* its LF may follow */
        if (!is_field_byte(c))
            return 1;
    }
    return 0;
}

/* "HTTP/" DIGIT "." DIGIT: 0 for HTTP/1.x, 505 for another major version,
 * 400 for anything else. */
static unsigned check_version(const char *p, size_t len)
{
    if (len != 8 || memcmp(p, "HTTP/", 5) != 0 || p[6] != '.' ||
        p[5] < '0' || p[5] > '9' || p[7] < '0' || p[7] > '9')
        return 400;
    return p[5] == '1' ? 0 : 505;
}

/* request-line = method SP request-target SP HTTP-version (RFC 9112 s3) */
static int check_request_line(const char *p, size_t len, srv_head_verdict *v)
{
    size_t i = 0;
    while (i < len && is_tchar((unsigned char)p[i]))
        i++;
    if (i == 0 || i == len || p[i] != ' ')
        return decide(v, 400, "the request line is not: method, space, target, space, "
                              "HTTP version");
    size_t t0 = ++i;
    while (i < len && (unsigned char)p[i] > 0x20 && p[i] != 0x7f)
        i++;
    if (i == t0 || i == len || p[i] != ' ')
        return decide(v, 400, "the request line is not: method, space, target, space, "
                              "HTTP version");
    i++;
    unsigned st = check_version(p + i, len - i);
    if (st == 505)
        return decide(v, 505, "only HTTP/1.0 and HTTP/1.1 are served");
    if (st != 0)
        return decide(v, 400, "the request line does not end in an HTTP version "
                              "(HTTP/1.1)");
    return 0;
}

typedef struct head_fields {
    int content_length_seen;
    int transfer_encoding_seen;
    int hosts;
} head_fields;

/* Content-Length = 1*DIGIT (RFC 9110 s8.6), once.  Stricter than the RFC
 * where libmicrohttpd 0.9.75 is: it rejects trailing whitespace and the
 * list form "5, 5" with its own page, so they are a 400 here; a repeated
 * Content-Length is refused as the RFC allows. */
static int check_content_length(const char *p, size_t len, head_fields *f, srv_head_verdict *v)
{
    if (f->content_length_seen)
        return decide(v, 400, "more than one Content-Length");
    f->content_length_seen = 1;
    if (len == 0)
        return decide(v, 400, "Content-Length is not a number");
    for (size_t i = 0; i < len; i++) {
        if (p[i] < '0' || p[i] > '9')
            return decide(v, 400, "Content-Length is not a number");
        if (i >= 18)
            return decide(v, 413, "Content-Length is past any body rotord accepts (1 MiB)");
    }
    return 0;
}

/* Transfer-Encoding: rotord reads chunked bodies only (RFC 9112 s6.1:
 * chunked not last is a 400, a coding not understood a 501). */
static int check_transfer_encoding(const char *p, size_t len, head_fields *f,
                                   srv_head_verdict *v)
{
    int again = f->transfer_encoding_seen;
    f->transfer_encoding_seen = 1;
    if (len == 7 && strncasecmp(p, "chunked", 7) == 0 && !again)
        return 0;
    if (len >= 7 && strncasecmp(p + len - 7, "chunked", 7) == 0)
        return decide(v, 501, "only the chunked transfer coding is understood");
    return decide(v, 400, "the last transfer coding is not chunked: the body length "
                          "cannot be known");
}

/* field-line = field-name ":" OWS field-value OWS (RFC 9112 s5) */
static int check_field_line(const char *p, size_t len, head_fields *f, srv_head_verdict *v)
{
    if (p[0] == ' ' || p[0] == '\t')
        return decide(v, 400, "obsolete line folding (a header line starts with "
                              "whitespace)");
    size_t i = 0;
    while (i < len && is_tchar((unsigned char)p[i]))
        i++;
    if (i == len || memchr(p, ':', len) == NULL)
        return decide(v, 400, "a header line has no colon");
    if (p[i] == ' ' || p[i] == '\t')
        return decide(v, 400, "whitespace between a header name and its colon");
    if (p[i] != ':' || i == 0)
        return decide(v, 400, "a header name has a character that is not allowed");
    size_t name_len = i++;
    while (i < len && (p[i] == ' ' || p[i] == '\t'))
        i++;
    size_t v0 = i, v1 = len;
    for (size_t k = v0; k < len; k++)
        if (!is_field_byte((unsigned char)p[k]))
            return decide(v, 400, "a header value has a control character");
    while (v1 > v0 && (p[v1 - 1] == ' ' || p[v1 - 1] == '\t'))
        v1--;
    if (name_len == 14 && strncasecmp(p, "Content-Length", 14) == 0)
        return check_content_length(p + v0, len - v0, f, v);   /* untrimmed */
    if (name_len == 17 && strncasecmp(p, "Transfer-Encoding", 17) == 0)
        return check_transfer_encoding(p + v0, v1 - v0, f, v);
    if (name_len == 4 && strncasecmp(p, "Host", 4) == 0 && ++f->hosts > 1)
        return decide(v, 400, "more than one Host header");
    return 0;
}

int srv_head_check(const char *buf, size_t n, int ended, srv_head_verdict *v)
{
    head_fields f = {0};
    size_t pos = 0;
    /* RFC 9112 s2.2: empty lines before the request line are ignored */
    while (pos < n && (buf[pos] == '\n' || (buf[pos] == '\r' && pos + 1 < n &&
                                             buf[pos + 1] == '\n')))
        pos += buf[pos] == '\r' ? 2 : 1;
    for (int line_no = 0;; line_no++) {
        const char *eol = pos < n ? memchr(buf + pos, '\n', n - pos) : NULL;
        if (eol == NULL) {
            if (partial_line_bad(buf + pos, n - pos))
                return decide(v, 400, line_no == 0 ? "the request line has a control "
                                                     "character"
                                                   : "a header value has a control "
                                                     "character");
            if (n > SRV_HEAD_MAX)
                return line_no == 0 ? decide(v, 414, "the request line is longer than "
                                                     "16 KiB")
                                    : decide(v, 431, "the request headers are larger than "
                                                     "16 KiB");
            if (ended)
                return decide(v, 400, "the connection ended inside the request head");
            return 0;
        }
        size_t end = (size_t)(eol - buf), len = end - pos;
        if (len > 0 && buf[end - 1] == '\r')
            len--;   /* CRLF; a bare LF is accepted too (RFC 9112 s2.2) */
        if (memchr(buf + pos, '\r', len) != NULL)
            return decide(v, 400, "a bare carriage return in the request head");
        if (end + 1 > SRV_HEAD_MAX)
            return line_no == 0 ? decide(v, 414, "the request line is longer than 16 KiB")
                                : decide(v, 431, "the request headers are larger than "
                                                 "16 KiB");
        if (line_no == 0) {
            if (check_request_line(buf + pos, len, v))
                return 1;
        } else if (len == 0) {
            if (f.content_length_seen && f.transfer_encoding_seen)
                return decide(v, 400, "both Content-Length and Transfer-Encoding");
            v->status = 0;
            v->detail = NULL;
            v->head_len = end + 1;
            return 1;
        } else if (check_field_line(buf + pos, len, &f, v)) {
            return 1;
        }
        pos = end + 1;
    }
}
