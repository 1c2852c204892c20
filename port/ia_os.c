/*
 * port/ia_os.c - the real OS call table of ia_os.h.
 */
#if defined(__linux__) && !defined(_GNU_SOURCE)
#define _GNU_SOURCE 1
#endif
#include "ia_os.h"

#include <errno.h>

#if defined(__linux__)
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

typedef char ia__pollfd_size[sizeof(ia_pollfd) == sizeof(struct pollfd) ? 1 : -1];
typedef char ia__pollfd_off[offsetof(ia_pollfd, revents) == offsetof(struct pollfd, revents) ? 1 : -1];

static int real_open(void *ctx, const char *path, int flags)
{
    (void)ctx;
    return open(path, flags | O_CLOEXEC);
}
static int real_close(void *ctx, int fd)
{
    (void)ctx;
    return close(fd);
}
static int real_ioctl(void *ctx, int fd, unsigned long request, void *arg)
{
    (void)ctx;
    return ioctl(fd, request, arg);
}
static void *real_mmap(void *ctx, size_t length, int prot, int flags, int fd, long offset)
{
    void *p;
    (void)ctx;
    p = mmap(NULL, length, prot, flags, fd, (off_t)offset);
    return p == MAP_FAILED ? NULL : p;
}
static int real_munmap(void *ctx, void *addr, size_t length)
{
    (void)ctx;
    return munmap(addr, length);
}
static int real_poll(void *ctx, ia_pollfd *fds, unsigned long nfds, int timeout_ms)
{
    (void)ctx;
    return poll((struct pollfd *)(void *)fds, (nfds_t)nfds, timeout_ms);
}
static long long real_now_ms(void *ctx)
{
    struct timespec ts;
    (void)ctx;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) return 0;
    return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}
#else
static int real_open(void *ctx, const char *path, int flags)
{
    (void)ctx; (void)path; (void)flags;
    errno = ENOSYS;
    return -1;
}
static int real_close(void *ctx, int fd)
{
    (void)ctx; (void)fd;
    errno = ENOSYS;
    return -1;
}
static int real_ioctl(void *ctx, int fd, unsigned long request, void *arg)
{
    (void)ctx; (void)fd; (void)request; (void)arg;
    errno = ENOSYS;
    return -1;
}
static void *real_mmap(void *ctx, size_t length, int prot, int flags, int fd, long offset)
{
    (void)ctx; (void)length; (void)prot; (void)flags; (void)fd; (void)offset;
    errno = ENOSYS;
    return NULL;
}
static int real_munmap(void *ctx, void *addr, size_t length)
{
    (void)ctx; (void)addr; (void)length;
    errno = ENOSYS;
    return -1;
}
static int real_poll(void *ctx, ia_pollfd *fds, unsigned long nfds, int timeout_ms)
{
    (void)ctx; (void)fds; (void)nfds; (void)timeout_ms;
    errno = ENOSYS;
    return -1;
}
static long long real_now_ms(void *ctx)
{
    (void)ctx;
    return 0;
}
#endif

static const ia_os ia__os_real = {NULL, real_open, real_close, real_ioctl, real_mmap, real_munmap, real_poll, real_now_ms};

const ia_os *ia_os_real(void)
{
    return &ia__os_real;
}

const ia_os *ia_os_or_real(const ia_os *os)
{
    return os ? os : &ia__os_real;
}
