/*
 * port/ia_port.h - what every port shares: the size of error message
 * buffers and the one way messages are written ("NAME: problem").
 *
 * Ports touch the OS and files; the core never does.  Every fallible port
 * call returns an ia_status and, when its err argument is not NULL, writes
 * a message of at most errlen bytes (IA_ERRMSG is enough) naming the file or
 * device and the problem; on success err is set to "".
 */
#ifndef IA_PORT_H
#define IA_PORT_H

#include <stddef.h>

#include "invanim.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef IA_ERRMSG
#define IA_ERRMSG 256 /* size of error message buffers */
#endif

#if defined(__GNUC__) || defined(__clang__)
#define IA_PORT_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define IA_PORT_PRINTF(f, a)
#endif

/* Write "NAME: " and the formatted problem into err (a name longer than 150
 * characters is shortened in the middle so the problem still shows), and
 * return st.  err may be NULL. */
IA_PORT_PRINTF(5, 6)
ia_status ia_port_fail(char *err, size_t errlen, ia_status st, const char *name, const char *fmt, ...);
/* Clear err (success). */
void ia_port_ok(char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
