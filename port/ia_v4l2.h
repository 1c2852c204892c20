/*
 * port/ia_v4l2.h - frames from a Video4Linux2 capture device, as luma.
 *
 * ia_v4l2_open opens a device node ("/dev/video0"), checks that it is a
 * video capture device with streaming I/O, negotiates a format, maps
 * buffers (memory-mapped streaming, at least 2, at most IA_V4L2_MAX_BUFFERS),
 * queues them and starts streaming.  ia_v4l2_read waits for the next good
 * frame and copies its luma into caller memory; ia_v4l2_close stops and
 * releases everything.  The OS is reached through an ia_os table (NULL:
 * the real calls), so every path below is tested with a fake driver.
 *
 * Formats, in order of preference (the first the device enumerates and
 * accepts wins; the luma is read in place, chroma ignored):
 *   GREY; NV12, NV21, YU12 (YUV420), YV12 (YVU420) and, on the
 *   multi-planar API, their separate-plane forms NM12, NM21, YM12, YM21
 *   after each; then the packed 4:2:2 YUYV, UYVY.
 * Both the single-planar (V4L2_BUF_TYPE_VIDEO_CAPTURE) and the multi-planar
 * (..._MPLANE) API are used, single-planar when the device offers both.
 * Rows are bytesperline apart as the driver reports (padding honoured), and
 * a multi-planar plane's data_offset is honoured.  The driver may adjust
 * the requested size; cam->width and cam->height are what it gave.
 *
 * Errors (each message names the device, e.g. "/dev/video0: ..."):
 *   IA_ERR_ARG          NULL camera/device/luma, negative size, stride < width,
 *                       reading a camera that is not open
 *   IA_ERR_IO           "no such device" (open: ENOENT, ENODEV, ENXIO);
 *                       "permission denied", "device busy" and other failed
 *                       calls (REQBUFS, QUERYBUF, mmap, QBUF, STREAMON, poll,
 *                       DQBUF: the call and strerror are named);
 *                       "driver gave only N buffers (at least 2 needed)";
 *                       "device lost while streaming" (ENODEV or EIO from
 *                       DQBUF/QBUF, POLLERR/POLLHUP/POLLNVAL from poll);
 *                       "no frame within N ms" (the timeout)
 *   IA_ERR_UNSUPPORTED  "not a video capture device" (no V4L2 driver, or no
 *                       capture capability: e.g. a UVC metadata node);
 *                       "does not support streaming I/O";
 *                       "no usable pixel format (the device offers RGB3 MJPG)";
 *                       any call on a platform without V4L2 (not Linux)
 *   IA_ERR_TOO_BIG      a frame side above INVANIM_MAX_IMAGE_DIM
 *   IA_ERR_FORMAT       the driver's answer is inconsistent (bytesperline
 *                       below the width, a buffer smaller than one frame's
 *                       luma, an unknown buffer index)
 *
 * A failed open leaves nothing open or mapped (cam->fd is -1).  A timeout is
 * not fatal: the camera keeps streaming and the next read may succeed.  Any
 * other read error is fatal: the camera is stopped, unmapped and closed at
 * once (later reads return IA_ERR_IO "stopped after an earlier error";
 * ia_v4l2_close is still safe).  Buffers the driver flags with
 * V4L2_BUF_FLAG_ERROR, or whose bytesused is shorter than the luma, are
 * requeued and skipped (counted in cam->dropped).  EINTR from poll and
 * EAGAIN from DQBUF are retried within the same timeout.
 */
#ifndef IA_V4L2_H
#define IA_V4L2_H

#include <stddef.h>
#include <stdint.h>

#include "ia_os.h"
#include "ia_port.h"
#include "invanim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define IA_V4L2_MAX_BUFFERS 8 /* buffers mapped at most */
#define IA_V4L2_MIN_BUFFERS 2 /* fewer and open fails */
#define IA_V4L2_WANT_BUFFERS 4 /* asked of the driver */
#define IA_V4L2_MAX_PLANES 3  /* memory planes per buffer (YM12: Y, U, V) */

/* The V4L2 fourcc code (v4l2_fourcc), usable without <linux/videodev2.h>. */
#define IA_V4L2_FOURCC(a, b, c, d) \
    ((unsigned)(a) | ((unsigned)(b) << 8) | ((unsigned)(c) << 16) | ((unsigned)(d) << 24))

typedef struct ia_v4l2_buffer {
    void *start[IA_V4L2_MAX_PLANES];   /* mapping of each plane (NULL: not mapped) */
    size_t length[IA_V4L2_MAX_PLANES]; /* its length */
} ia_v4l2_buffer;

typedef struct ia_v4l2 {
    int width, height;        /* negotiated frame size */
    unsigned fourcc;          /* negotiated pixel format (V4L2_PIX_FMT_*) */
    int multiplanar;          /* 1 when the device uses the _MPLANE API */
    int fd;                   /* -1 when closed */
    int opened;               /* fd is ours to close (0 in a zeroed struct) */
    const ia_os *os;          /* the OS calls (never NULL once opened) */
    int nbuffers;             /* buffers mapped */
    int nplanes;              /* memory planes per buffer */
    ia_v4l2_buffer buf[IA_V4L2_MAX_BUFFERS];
    unsigned driver_buffers;  /* buffers the driver allocated (>= nbuffers) */
    unsigned bytesperline[IA_V4L2_MAX_PLANES]; /* per plane, as the driver reports */
    unsigned sizeimage[IA_V4L2_MAX_PLANES];
    int luma_step;            /* bytes from one luma sample to the next (1, or 2 for YUYV/UYVY) */
    int luma_first;           /* byte of the first luma sample in a row (1 for UYVY) */
    size_t luma_bytes;        /* bytes of plane 0 the luma spans */
    int streaming;            /* STREAMON done and not yet undone */
    ia_status failed;         /* sticky: the fatal read error that stopped the camera */
    char device[IA_ERRMSG];   /* the device path, for messages */
    unsigned long frames;     /* good frames delivered */
    unsigned long dropped;    /* error-flagged or short buffers skipped */
    unsigned long sequence;   /* driver's sequence number of the last frame */
    long long timestamp_us;   /* driver's timestamp of the last frame */
} ia_v4l2;

/* Open device (e.g. "/dev/video0"), request width x height (0,0: the
 * driver's current size), negotiate the format, map >= 2 buffers, queue them
 * and start streaming.  os NULL: real calls.  On failure nothing is left
 * open (and ia_v4l2_close is still safe). */
ia_status ia_v4l2_open(ia_v4l2 *cam, const char *device, int width, int height, const ia_os *os,
                       char *err, size_t errlen);
/* Wait up to timeout_ms (< 0: without limit) for the next good frame, copy
 * its luma (cam->width x cam->height) into luma with row stride `stride`,
 * requeue the buffer.  Buffers flagged V4L2_BUF_FLAG_ERROR are requeued and
 * skipped.  Errors: IA_ERR_IO with "no frame within N ms" (not fatal),
 * "device lost while streaming" (ENODEV/EIO/POLLERR/POLLHUP), etc.  After a
 * fatal error the camera is stopped and unmapped (close still safe). */
ia_status ia_v4l2_read(ia_v4l2 *cam, uint8_t *luma, int stride, int timeout_ms, char *err,
                       size_t errlen);
/* Stream off, unmap, free the driver's buffers, close.  Safe to call twice,
 * after a failed open, and on a zeroed struct. */
void ia_v4l2_close(ia_v4l2 *cam);
/* The fourcc as 4 characters, e.g. "GREY" (buf of >= 5 bytes; characters
 * that are not printable show as '?'). */
const char *ia_v4l2_fourcc_str(unsigned fourcc, char *buf);
/* 1 when fourcc is a format ia_v4l2 reads (see the list above). */
int ia_v4l2_format_usable(unsigned fourcc);

#ifdef __cplusplus
}
#endif
#endif /* IA_V4L2_H */
