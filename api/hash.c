/* api/hash.c - the request hash: SHA-256 (libcrypto EVP) of the canonical
 * normalised request, as lower-case hex. */
#include <openssl/evp.h>

#include "api/internal.h"

int api_sha256_hex(const char *text, size_t len, char out[65])
{
    static const char hex[] = "0123456789abcdef";
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    if (EVP_Digest(text, len, md, &n, EVP_sha256(), NULL) != 1 || n != 32)
        return -1;
    for (unsigned int i = 0; i < n; i++) {
        out[2 * i] = hex[md[i] >> 4];
        out[2 * i + 1] = hex[md[i] & 15];
    }
    out[64] = '\0';
    return 0;
}
