/* server/auth.h - bearer tokens from --token-file.
 *
 * Tokens are kept only as SHA-256 digests; a presented token is hashed and
 * compared with every digest by CRYPTO_memcmp, with no early exit, so the
 * time taken says nothing about which token or how many bytes matched.
 * Tokens are never logged.
 *
 * Thread safety: srv_auth_load before threads start; srv_auth_check is
 * read-only and thread safe.
 */
#ifndef SRV_AUTH_H
#define SRV_AUTH_H

#include <stddef.h>

typedef struct srv_auth srv_auth;

/* One token per line; blank lines and lines starting with '#' ignored;
 * surrounding white space trimmed.  Allocates *out.  0, or -1 with err. */
int srv_auth_load(const char *path, srv_auth **out, char *err, size_t errsz);
void srv_auth_free(srv_auth *a);
/* 1 when the Authorization header value is "Bearer <a known token>". */
int srv_auth_check(const srv_auth *a, const char *authorization);

#endif
