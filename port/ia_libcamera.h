/*
 * port/ia_libcamera.h - frames from a libcamera camera, as luma planes.
 *
 * C outside, C++17 inside (port/ia_libcamera.cpp).  ia_libcamera_open
 * starts libcamera's camera manager (one per process, shared and counted
 * between open handles: libcamera aborts on a second one), picks a camera
 * (id NULL or "": the first libcamera lists), configures one viewfinder
 * stream of width x height (0, 0: the camera's default; the camera may
 * adjust the size: ia_libcamera_width/height give what was configured)
 * in the first pixel format of
 *     YUV420, NV12, NV21, YVU420, YUYV, UYVY, R8 (GREY)
 * the camera accepts, allocates its buffers, maps the luma plane of each,
 * creates one request per buffer, starts the camera and queues them all.
 *
 * libcamera completes requests on its own thread; the completion handler
 * only pushes the request onto a mutex/condvar queue
 * (port/ia_libcamera_impl.hpp).  ia_libcamera_read pops from it on the
 * caller's thread, copies the luma out (honouring the stream's stride and
 * the caller's), reuses the request with its buffer and queues it again.
 * Cancelled requests and buffers libcamera flags as failed are requeued
 * and skipped.  One handle must not be used from two threads at once.
 *
 * The heap is used here (the C++ objects, libcamera itself); the core
 * never allocates.  Unless LIBCAMERA_LOG_LEVELS is already set, the first
 * open sets it to "*:ERROR" (overwrite off) before libcamera's logger
 * starts, so its INFO/WARN chatter stays off the caller's stderr; set it
 * (e.g. "*:INFO") to see everything.
 *
 * Errors (err gets "libcamera: ..."):
 *   open   IA_ERR_ARG          out NULL, width/height negative or only one 0
 *          IA_ERR_IO           "libcamera: camera manager failed to start: ..."
 *                              "libcamera: no camera found"
 *                              "libcamera: no camera with id X (have: A, B)"
 *                              "libcamera: camera X is busy" (another
 *                              process or handle holds it)
 *                              "libcamera: camera X: cannot generate a
 *                              viewfinder configuration", "... configure
 *                              failed: ...", "... buffer allocation failed",
 *                              "... cannot map buffer: ...", "... start
 *                              failed: ...", "... queueing request failed: ..."
 *          IA_ERR_UNSUPPORTED  "libcamera: camera X: no usable pixel format
 *                              (offers: ...)"
 *                              "libcamera: this build has no libcamera support
 *                              (install libcamera-dev and rebuild)"
 *          IA_ERR_TOO_BIG      configured size past INVANIM_MAX_IMAGE_DIM
 *          IA_ERR_NOMEM        out of memory (a C++ allocation threw)
 *          On any failure everything is released (no thread, no manager
 *          left running) and *out is NULL.
 *   read   IA_ERR_ARG          c or luma NULL, stride < width
 *          IA_ERR_IO           "libcamera: no frame within N ms (camera X)"
 *                              "libcamera: camera X disconnected"
 *                              "libcamera: camera X: requeue failed: ..."
 *                              "libcamera: camera X: frame does not fit its
 *                              buffer (...)"
 *          timeout_ms < 0 waits until a frame comes or the camera goes.
 *   list   IA_ERR_IO / IA_ERR_UNSUPPORTED as for open; no camera is IA_OK
 *          with count 0.
 *
 * Build: with libcamera-dev (pkg-config libcamera) and a C++ compiler the
 * Makefile compiles the .cpp (defining IA_HAVE_LIBCAMERA for every C
 * file); otherwise port/ia_libcamera_stub.c provides every function and
 * open/list return IA_ERR_UNSUPPORTED.  Compiles against libcamera 0.0.3
 * (Debian 12) and the 0.1+ API (generateConfiguration over a Span),
 * chosen with LIBCAMERA_VERSION_MAJOR/MINOR.
 *
 * ia_libcamera_luma (port/ia_libcamera_luma.c, always built, pure) is the
 * copy read uses, for every format above, exposed for tests and for
 * callers that hold a mapped frame of their own.
 */
#ifndef IA_LIBCAMERA_H
#define IA_LIBCAMERA_H

#include <stddef.h>
#include <stdint.h>

#include "ia_port.h"
#include "invanim.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The pixel formats taken, in order of preference. */
typedef enum ia_libcamera_format {
    IA_LIBCAMERA_YUV420 = 0, /* I420: Y plane, then U, then V (4:2:0) */
    IA_LIBCAMERA_NV12 = 1,   /* Y plane, then interleaved UV (4:2:0) */
    IA_LIBCAMERA_NV21 = 2,   /* Y plane, then interleaved VU (4:2:0) */
    IA_LIBCAMERA_YVU420 = 3, /* YV12: Y plane, then V, then U */
    IA_LIBCAMERA_YUYV = 4,   /* packed 4:2:2, Y0 U Y1 V */
    IA_LIBCAMERA_UYVY = 5,   /* packed 4:2:2, U Y0 V Y1 */
    IA_LIBCAMERA_GREY = 6,   /* 8-bit luma only (libcamera's R8) */
    IA_LIBCAMERA_NFORMATS = 7
} ia_libcamera_format;

typedef struct ia_libcamera ia_libcamera; /* opaque; the port allocates it */

/* Open, configure and start a camera (see above).  On failure *out is NULL. */
ia_status ia_libcamera_open(ia_libcamera **out, const char *id, int width, int height, char *err,
                            size_t errlen);
/* The configured size (0 for NULL). */
int ia_libcamera_width(const ia_libcamera *c);
int ia_libcamera_height(const ia_libcamera *c);
/* The configured pixel format (IA_LIBCAMERA_NFORMATS for NULL). */
ia_libcamera_format ia_libcamera_pixel_format(const ia_libcamera *c);
/* The camera's libcamera id ("" for NULL). */
const char *ia_libcamera_id(const ia_libcamera *c);
/* Wait up to timeout_ms for the next completed frame and copy its luma
 * (width x height) into luma, rows stride bytes apart. */
ia_status ia_libcamera_read(ia_libcamera *c, uint8_t *luma, int stride, int timeout_ms, char *err,
                            size_t errlen);
/* Stop, free the buffers, release the camera, drop the manager, free.
 * NULL is fine. */
void ia_libcamera_close(ia_libcamera *c);

/* The ids of the cameras libcamera sees, one a line ('\n'-separated, no
 * trailing newline; truncated to idslen - 1 bytes), and their number.
 * ids may be NULL (count only). */
ia_status ia_libcamera_list(char *ids, size_t idslen, int *count, char *err, size_t errlen);

/* 1 when this build has libcamera support, 0 when it is the stub. */
int ia_libcamera_supported(void);

/* The format's name ("YUV420", "NV12", ..., "R8"); "?" out of range. */
const char *ia_libcamera_format_name(ia_libcamera_format fmt);

/* Copy the luma of one width x height frame of format fmt whose first
 * plane starts at src (src_len bytes readable), rows src_stride bytes
 * apart, into luma (rows stride bytes apart).  The first plane is the
 * luma itself for the planar formats and GREY; YUYV and UYVY take every
 * other byte of a row of 2 * width bytes.
 * IA_ERR_ARG: a pointer NULL, width or height < 1 or past
 * INVANIM_MAX_IMAGE_DIM, stride < width, src_stride below the row's bytes
 * (width; 2 * width for YUYV / UYVY), fmt out of range.
 * IA_ERR_TRUNCATED: src_len < src_stride * (height - 1) + row bytes. */
ia_status ia_libcamera_luma(ia_libcamera_format fmt, const uint8_t *src, size_t src_len,
                            int src_stride, int width, int height, uint8_t *luma, int stride);

#ifdef __cplusplus
}
#endif
#endif /* IA_LIBCAMERA_H */
