/* string.h for the studio's wasm32 build (no C library): what the core and
 * the wrappers use, defined in examples/studio/libc.c. */
#ifndef STUDIO_STRING_H
#define STUDIO_STRING_H
#include <stddef.h>
void *memcpy(void *d, const void *s, size_t n);
void *memmove(void *d, const void *s, size_t n);
void *memset(void *d, int c, size_t n);
int memcmp(const void *a, const void *b, size_t n);
void *memchr(const void *s, int c, size_t n);
size_t strlen(const char *s);
#endif
