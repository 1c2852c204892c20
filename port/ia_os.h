/*
 * port/ia_os.h - the OS calls the device ports make, as a table a test can
 * replace (TinyUSB's faked driver layer, here for open/ioctl/mmap/poll).
 *
 * Every device port (V4L2, GPIO) takes a `const ia_os *`; NULL means
 * ia_os_real(), the calls themselves.  A test hands in a table of fakes
 * (and its own state through ctx) to drive each path without hardware:
 * format fallback, EINTR, EAGAIN, error-flagged buffers, a device that
 * disappears, a line that is busy.  Fakes set errno as the real call would.
 *
 * On a platform without these calls (newlib, bare metal) ia_os_real()
 * returns a table whose every call fails with ENOSYS, so the ports still
 * build and report "not supported" instead of failing to link.
 */
#ifndef IA_OS_H
#define IA_OS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* One entry of poll(): the same layout as struct pollfd, so the real table
 * passes it straight through (checked at compile time in ia_os.c). */
typedef struct ia_pollfd {
    int fd;
    short events;
    short revents;
} ia_pollfd;

typedef struct ia_os {
    void *ctx; /* the fake's state; unused by the real table */
    int (*open)(void *ctx, const char *path, int flags);
    int (*close)(void *ctx, int fd);
    int (*ioctl)(void *ctx, int fd, unsigned long request, void *arg);
    void *(*mmap)(void *ctx, size_t length, int prot, int flags, int fd, long offset);
    int (*munmap)(void *ctx, void *addr, size_t length);
    int (*poll)(void *ctx, ia_pollfd *fds, unsigned long nfds, int timeout_ms);
    /* Monotonic milliseconds (CLOCK_MONOTONIC), for pulses and timeouts. */
    long long (*now_ms)(void *ctx);
} ia_os;

/* The real calls (ENOSYS stand-ins where the platform lacks them). */
const ia_os *ia_os_real(void);

/* os, or the real table when os is NULL. */
const ia_os *ia_os_or_real(const ia_os *os);

#ifdef __cplusplus
}
#endif
#endif
