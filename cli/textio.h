/* cli/textio.h - whole-file text input and output for the programs
 * (build/rotor, build/rotor-sweep). */
#ifndef CLI_TEXTIO_H
#define CLI_TEXTIO_H

#include <stddef.h>

/* Reads a whole file ("-" = stdin), NUL-terminated, its length to *len.
 * Allocates (free() it); NULL with errno set. */
char *textio_read(const char *path, size_t *len);

/* Writes text and a newline to path (NULL = stdout).  0 or -1. */
int textio_write(const char *path, const char *text);

/* Prints a problem document (NULL: out of memory) to stderr, frees it and
 * returns code: the programs' one error exit. */
int textio_problem(char *problem, int code);

#endif
