/*
 * tests/slurp.h - read a whole file (test.h and the benchmark tools).
 */
#ifndef IA_SLURP_H
#define IA_SLURP_H

#include <stdio.h>
#include <stdlib.h>

/* A whole file, malloc'd and NUL-terminated (*len may be NULL); NULL when
 * it cannot be read. */
static inline char *ia_t_slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = n >= 0 ? (char *)malloc((size_t)n + 1) : NULL;
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n) {
        fclose(f);
        free(buf);
        return NULL;
    }
    fclose(f);
    buf[n] = 0;
    if (len) *len = (size_t)n;
    return buf;
}

#endif
