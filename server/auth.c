/* server/auth.c - see auth.h. */
#include "server/auth.h"

#include <ctype.h>
#include <openssl/crypto.h>
#include <openssl/sha.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "server/util.h"

struct srv_auth {
    int n;
    unsigned char (*digest)[SHA256_DIGEST_LENGTH];
};

int srv_auth_load(const char *path, srv_auth **out, char *err, size_t errsz)
{
    char *text = NULL;
    srv_auth *a = calloc(1, sizeof *a);
    int rc = srv_read_file(path, &text, NULL);
    if (a == NULL || rc != 0) {
        snprintf(err, errsz, "cannot read token file %s", path);
        goto fail;
    }
    int lines = 1;
    for (const char *c = text; *c; c++)
        lines += *c == '\n';
    a->digest = calloc((size_t)lines, sizeof *a->digest);
    if (a->digest == NULL) {
        snprintf(err, errsz, "out of memory");
        goto fail;
    }
    char *save = NULL;
    for (char *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        while (isspace((unsigned char)*line))
            line++;
        size_t len = strlen(line);
        while (len > 0 && isspace((unsigned char)line[len - 1]))
            line[--len] = '\0';
        if (len == 0 || line[0] == '#')
            continue;
        SHA256((const unsigned char *)line, len, a->digest[a->n++]);
    }
    if (a->n == 0) {
        snprintf(err, errsz, "token file %s holds no token", path);
        goto fail;
    }
    OPENSSL_cleanse(text, strlen(text));
    free(text);
    *out = a;
    return 0;
fail:
    free(text);
    srv_auth_free(a);
    return -1;
}

void srv_auth_free(srv_auth *a)
{
    if (a == NULL)
        return;
    free(a->digest);
    free(a);
}

int srv_auth_check(const srv_auth *a, const char *authorization)
{
    if (authorization == NULL || strncasecmp(authorization, "Bearer ", 7) != 0)
        return 0;
    const char *token = authorization + 7;
    while (*token == ' ')
        token++;
    size_t len = strlen(token);
    while (len > 0 && token[len - 1] == ' ')
        len--;
    if (len == 0)
        return 0;
    unsigned char d[SHA256_DIGEST_LENGTH];
    SHA256((const unsigned char *)token, len, d);
    int ok = 0;
    for (int i = 0; i < a->n; i++)
        ok |= CRYPTO_memcmp(d, a->digest[i], sizeof d) == 0;
    return ok;
}
