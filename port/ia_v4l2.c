/*
 * port/ia_v4l2.c - Video4Linux2 capture (see ia_v4l2.h).
 *
 * The sequence is the V4L2 specification's for memory-mapped streaming:
 * QUERYCAP, ENUM_FMT, G_FMT / S_FMT, REQBUFS, QUERYBUF + mmap per buffer,
 * QBUF all, STREAMON; then poll + DQBUF + QBUF per frame; STREAMOFF,
 * munmap, REQBUFS(0), close.  Every call goes through the ia_os table.
 */
#if defined(__linux__) && !defined(_GNU_SOURCE)
#define _GNU_SOURCE 1
#endif
#include "ia_v4l2.h"

#include <errno.h>
#include <string.h>

static const unsigned ia__v4l2_pref[] = {
    IA_V4L2_FOURCC('G', 'R', 'E', 'Y'),
    IA_V4L2_FOURCC('N', 'V', '1', '2'), IA_V4L2_FOURCC('N', 'M', '1', '2'),
    IA_V4L2_FOURCC('N', 'V', '2', '1'), IA_V4L2_FOURCC('N', 'M', '2', '1'),
    IA_V4L2_FOURCC('Y', 'U', '1', '2'), IA_V4L2_FOURCC('Y', 'M', '1', '2'),
    IA_V4L2_FOURCC('Y', 'V', '1', '2'), IA_V4L2_FOURCC('Y', 'M', '2', '1'),
    IA_V4L2_FOURCC('Y', 'U', 'Y', 'V'), IA_V4L2_FOURCC('U', 'Y', 'V', 'Y'),
};
#define IA__V4L2_NPREF ((int)(sizeof ia__v4l2_pref / sizeof ia__v4l2_pref[0]))

/* Rank of a format in the preference list (lower is better), -1 if unusable. */
static int ia__v4l2_rank(unsigned fourcc)
{
    int i;
    for (i = 0; i < IA__V4L2_NPREF; i++)
        if (ia__v4l2_pref[i] == fourcc) return i;
    return -1;
}

int ia_v4l2_format_usable(unsigned fourcc)
{
    return ia__v4l2_rank(fourcc) >= 0;
}

const char *ia_v4l2_fourcc_str(unsigned fourcc, char *buf)
{
    int i;
    for (i = 0; i < 4; i++) {
        unsigned c = (fourcc >> (8 * i)) & 0xffu;
        buf[i] = (c >= 0x20 && c < 0x7f) ? (char)c : '?';
    }
    buf[4] = 0;
    return buf;
}

static void ia__v4l2_name(ia_v4l2 *cam, const char *device)
{
    size_t n = strlen(device);
    if (n >= sizeof cam->device) n = sizeof cam->device - 1;
    memcpy(cam->device, device, n);
    cam->device[n] = 0;
}

#if defined(__linux__)

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

typedef char ia__v4l2_fourcc_same[IA_V4L2_FOURCC('Y', 'U', 'Y', 'V') == V4L2_PIX_FMT_YUYV ? 1 : -1];

#define IA__V4L2_MAX_ENUM 64 /* formats listed in a message, at most */

static int ia__v4l2_xioctl(const ia_v4l2 *cam, unsigned long req, void *arg)
{
    int r;
    do {
        r = cam->os->ioctl(cam->os->ctx, cam->fd, req, arg);
    } while (r == -1 && errno == EINTR);
    return r;
}

static unsigned ia__v4l2_type(const ia_v4l2 *cam)
{
    return cam->multiplanar ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
}

/* Stop, unmap, free and close whatever is there; errors are ignored (a lost
 * device refuses everything, and the mappings must go regardless). */
static void ia__v4l2_teardown(ia_v4l2 *cam)
{
    int i, p;
    if (!cam->opened) return;
    if (cam->streaming) {
        int type = (int)ia__v4l2_type(cam);
        (void)ia__v4l2_xioctl(cam, VIDIOC_STREAMOFF, &type);
        cam->streaming = 0;
    }
    for (i = 0; i < IA_V4L2_MAX_BUFFERS; i++)
        for (p = 0; p < IA_V4L2_MAX_PLANES; p++)
            if (cam->buf[i].start[p]) {
                (void)cam->os->munmap(cam->os->ctx, cam->buf[i].start[p], cam->buf[i].length[p]);
                cam->buf[i].start[p] = NULL;
                cam->buf[i].length[p] = 0;
            }
    cam->nbuffers = 0;
    if (cam->driver_buffers) {
        struct v4l2_requestbuffers rb;
        memset(&rb, 0, sizeof rb);
        rb.count = 0;
        rb.type = ia__v4l2_type(cam);
        rb.memory = V4L2_MEMORY_MMAP;
        (void)ia__v4l2_xioctl(cam, VIDIOC_REQBUFS, &rb);
        cam->driver_buffers = 0;
    }
    (void)cam->os->close(cam->os->ctx, cam->fd);
    cam->fd = -1;
    cam->opened = 0;
}

/* Fail an open: report (the message may use errno), then release everything. */
#define IA__V4L2_OPEN_FAIL(st, ...)                                 \
    do {                                                            \
        ia_status st_ = (st);                                       \
        (void)ia_port_fail(err, errlen, st_, cam->device, __VA_ARGS__); \
        ia__v4l2_teardown(cam);                                     \
        return st_;                                                 \
    } while (0)

/* The formats the device enumerates for the buffer type (at most max). */
static int ia__v4l2_enum(ia_v4l2 *cam, unsigned *list, int max)
{
    int n = 0;
    unsigned idx;
    for (idx = 0; n < max && idx < 1024; idx++) {
        struct v4l2_fmtdesc d;
        memset(&d, 0, sizeof d);
        d.index = idx;
        d.type = ia__v4l2_type(cam);
        if (ia__v4l2_xioctl(cam, VIDIOC_ENUM_FMT, &d) != 0) break;
        list[n++] = d.pixelformat;
    }
    return n;
}

/* Read back the format the driver set (fmt as returned by S_FMT) into cam;
 * 0 ok, else an ia_status with the message written. */
static ia_status ia__v4l2_take_format(ia_v4l2 *cam, const struct v4l2_format *fmt, char *err,
                                      size_t errlen)
{
    unsigned w, h, bpl0, minbpl;
    int p;
    if (cam->multiplanar) {
        const struct v4l2_pix_format_mplane *mp = &fmt->fmt.pix_mp;
        w = mp->width;
        h = mp->height;
        cam->fourcc = mp->pixelformat;
        if (mp->num_planes < 1 || mp->num_planes > IA_V4L2_MAX_PLANES)
            return ia_port_fail(err, errlen, IA_ERR_FORMAT, cam->device,
                                "driver reports %u planes for one frame (1 to %d expected)",
                                (unsigned)mp->num_planes, IA_V4L2_MAX_PLANES);
        cam->nplanes = mp->num_planes;
        for (p = 0; p < cam->nplanes; p++) {
            cam->bytesperline[p] = mp->plane_fmt[p].bytesperline;
            cam->sizeimage[p] = mp->plane_fmt[p].sizeimage;
        }
    } else {
        w = fmt->fmt.pix.width;
        h = fmt->fmt.pix.height;
        cam->fourcc = fmt->fmt.pix.pixelformat;
        cam->nplanes = 1;
        cam->bytesperline[0] = fmt->fmt.pix.bytesperline;
        cam->sizeimage[0] = fmt->fmt.pix.sizeimage;
    }
    if (w < 1 || h < 1 || w > INVANIM_MAX_IMAGE_DIM || h > INVANIM_MAX_IMAGE_DIM)
        return ia_port_fail(err, errlen, w < 1 || h < 1 ? IA_ERR_FORMAT : IA_ERR_TOO_BIG,
                            cam->device, "driver set a %ux%u frame (1 to %d a side accepted)", w,
                            h, INVANIM_MAX_IMAGE_DIM);
    cam->width = (int)w;
    cam->height = (int)h;
    if (cam->fourcc == V4L2_PIX_FMT_YUYV || cam->fourcc == V4L2_PIX_FMT_UYVY) {
        cam->luma_step = 2;
        cam->luma_first = cam->fourcc == V4L2_PIX_FMT_UYVY;
    } else {
        cam->luma_step = 1;
        cam->luma_first = 0;
    }
    minbpl = w * (unsigned)cam->luma_step;
    bpl0 = cam->bytesperline[0];
    if (bpl0 == 0) bpl0 = cam->bytesperline[0] = minbpl; /* some drivers leave it to us */
    if (bpl0 < minbpl) {
        char fc[5];
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, cam->device,
                            "driver reports bytesperline %u for a %u-pixel-wide %s frame (at "
                            "least %u needed)",
                            bpl0, w, ia_v4l2_fourcc_str(cam->fourcc, fc), minbpl);
    }
    cam->luma_bytes = (size_t)bpl0 * (h - 1) + minbpl;
    return IA_OK;
}

/* Try one format: S_FMT with it (and the size), accept the driver's answer
 * when it is a usable format.  1 taken, 0 refused (try the next), else a
 * negative ia_status with the message written. */
static int ia__v4l2_try_format(ia_v4l2 *cam, unsigned fourcc, unsigned w, unsigned h, char *err,
                               size_t errlen)
{
    struct v4l2_format fmt;
    ia_status st;
    memset(&fmt, 0, sizeof fmt);
    fmt.type = ia__v4l2_type(cam);
    if (cam->multiplanar) {
        fmt.fmt.pix_mp.width = w;
        fmt.fmt.pix_mp.height = h;
        fmt.fmt.pix_mp.pixelformat = fourcc;
        fmt.fmt.pix_mp.field = V4L2_FIELD_ANY;
    } else {
        fmt.fmt.pix.width = w;
        fmt.fmt.pix.height = h;
        fmt.fmt.pix.pixelformat = fourcc;
        fmt.fmt.pix.field = V4L2_FIELD_ANY;
    }
    if (ia__v4l2_xioctl(cam, VIDIOC_S_FMT, &fmt) != 0) {
        if (errno == EINVAL) return 0;
        if (errno == EBUSY)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device,
                                "device busy (another program is capturing from it)");
        if (errno == ENODEV)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "device lost");
        return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "VIDIOC_S_FMT failed: %s",
                            strerror(errno));
    }
    if (ia__v4l2_rank(cam->multiplanar ? fmt.fmt.pix_mp.pixelformat : fmt.fmt.pix.pixelformat) < 0)
        return 0; /* the driver substituted a format we cannot read */
    st = ia__v4l2_take_format(cam, &fmt, err, errlen);
    return st == IA_OK ? 1 : (int)st;
}

static ia_status ia__v4l2_negotiate(ia_v4l2 *cam, int width, int height, char *err, size_t errlen)
{
    unsigned offered[IA__V4L2_MAX_ENUM];
    int n, i, k;
    unsigned w = (unsigned)width, h = (unsigned)height;
    struct v4l2_format cur;

    memset(&cur, 0, sizeof cur);
    cur.type = ia__v4l2_type(cam);
    if (ia__v4l2_xioctl(cam, VIDIOC_G_FMT, &cur) != 0)
        return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "VIDIOC_G_FMT failed: %s",
                            strerror(errno));
    if (w == 0 || h == 0) {
        w = cam->multiplanar ? cur.fmt.pix_mp.width : cur.fmt.pix.width;
        h = cam->multiplanar ? cur.fmt.pix_mp.height : cur.fmt.pix.height;
    }
    n = ia__v4l2_enum(cam, offered, IA__V4L2_MAX_ENUM);
    if (n == 0) /* a driver without ENUM_FMT: its current format is all it offers */
        offered[n++] = cam->multiplanar ? cur.fmt.pix_mp.pixelformat : cur.fmt.pix.pixelformat;
    for (k = 0; k < IA__V4L2_NPREF; k++) {
        for (i = 0; i < n; i++)
            if (offered[i] == ia__v4l2_pref[k]) break;
        if (i == n) continue;
        i = ia__v4l2_try_format(cam, ia__v4l2_pref[k], w, h, err, errlen);
        if (i == 1) return IA_OK;
        if (i < 0) return (ia_status)i;
    }
    {
        char list[IA__V4L2_MAX_ENUM * 5 + 8], fc[5];
        size_t at = 0;
        for (i = 0; i < n; i++) {
            if (at) list[at++] = ' ';
            memcpy(list + at, ia_v4l2_fourcc_str(offered[i], fc), 4);
            at += 4;
        }
        list[at] = 0;
        return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, cam->device,
                            "no usable pixel format (the device offers %s; usable: GREY NV12 NV21 "
                            "YU12 YV12 YUYV UYVY)",
                            list);
    }
}

/* QUERYBUF one buffer into b (planes[] for multi-planar). */
static int ia__v4l2_querybuf(ia_v4l2 *cam, unsigned index, struct v4l2_buffer *b,
                             struct v4l2_plane *planes)
{
    memset(b, 0, sizeof *b);
    b->index = index;
    b->type = ia__v4l2_type(cam);
    b->memory = V4L2_MEMORY_MMAP;
    if (cam->multiplanar) {
        memset(planes, 0, sizeof(struct v4l2_plane) * VIDEO_MAX_PLANES);
        b->m.planes = planes;
        b->length = VIDEO_MAX_PLANES;
    }
    return ia__v4l2_xioctl(cam, VIDIOC_QUERYBUF, b);
}

static int ia__v4l2_qbuf(ia_v4l2 *cam, unsigned index)
{
    struct v4l2_buffer b;
    struct v4l2_plane planes[VIDEO_MAX_PLANES];
    memset(&b, 0, sizeof b);
    b.index = index;
    b.type = ia__v4l2_type(cam);
    b.memory = V4L2_MEMORY_MMAP;
    if (cam->multiplanar) {
        memset(planes, 0, sizeof planes);
        b.m.planes = planes;
        b.length = (unsigned)cam->nplanes;
    }
    return ia__v4l2_xioctl(cam, VIDIOC_QBUF, &b);
}

static ia_status ia__v4l2_map(ia_v4l2 *cam, char *err, size_t errlen)
{
    struct v4l2_requestbuffers rb;
    unsigned i;
    int p;

    memset(&rb, 0, sizeof rb);
    rb.count = IA_V4L2_WANT_BUFFERS;
    rb.type = ia__v4l2_type(cam);
    rb.memory = V4L2_MEMORY_MMAP;
    if (ia__v4l2_xioctl(cam, VIDIOC_REQBUFS, &rb) != 0) {
        if (errno == EINVAL)
            return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, cam->device,
                                "does not support memory-mapped streaming (VIDIOC_REQBUFS: %s)",
                                strerror(errno));
        return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "VIDIOC_REQBUFS failed: %s",
                            strerror(errno));
    }
    cam->driver_buffers = rb.count;
    if (rb.count < IA_V4L2_MIN_BUFFERS)
        return ia_port_fail(err, errlen, IA_ERR_IO, cam->device,
                            "driver gave only %u buffer%s (at least %d needed)", rb.count,
                            rb.count == 1 ? "" : "s", IA_V4L2_MIN_BUFFERS);
    cam->nbuffers = rb.count > IA_V4L2_MAX_BUFFERS ? IA_V4L2_MAX_BUFFERS : (int)rb.count;

    for (i = 0; i < (unsigned)cam->nbuffers; i++) {
        struct v4l2_buffer b;
        struct v4l2_plane planes[VIDEO_MAX_PLANES];
        if (ia__v4l2_querybuf(cam, i, &b, planes) != 0)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device,
                                "VIDIOC_QUERYBUF of buffer %u failed: %s", i, strerror(errno));
        if (cam->multiplanar && (int)b.length < cam->nplanes)
            return ia_port_fail(err, errlen, IA_ERR_FORMAT, cam->device,
                                "buffer %u has %u planes, the format %d", i, b.length,
                                cam->nplanes);
        for (p = 0; p < cam->nplanes; p++) {
            size_t len = cam->multiplanar ? planes[p].length : b.length;
            long off = cam->multiplanar ? (long)planes[p].m.mem_offset : (long)b.m.offset;
            void *a;
            if (p == 0 && len < cam->luma_bytes) {
                char fc[5];
                return ia_port_fail(err, errlen, IA_ERR_FORMAT, cam->device,
                                    "buffer %u is %lu bytes, a %dx%d %s frame's luma needs %lu", i,
                                    (unsigned long)len, cam->width, cam->height,
                                    ia_v4l2_fourcc_str(cam->fourcc, fc),
                                    (unsigned long)cam->luma_bytes);
            }
            a = cam->os->mmap(cam->os->ctx, len, PROT_READ | PROT_WRITE, MAP_SHARED, cam->fd, off);
            if (!a)
                return ia_port_fail(err, errlen, IA_ERR_IO, cam->device,
                                    "mmap of buffer %u failed: %s", i, strerror(errno));
            cam->buf[i].start[p] = a;
            cam->buf[i].length[p] = len;
        }
    }
    for (i = 0; i < (unsigned)cam->nbuffers; i++)
        if (ia__v4l2_qbuf(cam, i) != 0)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device,
                                "VIDIOC_QBUF of buffer %u failed: %s", i, strerror(errno));
    return IA_OK;
}

ia_status ia_v4l2_open(ia_v4l2 *cam, const char *device, int width, int height, const ia_os *os,
                       char *err, size_t errlen)
{
    struct v4l2_capability cap;
    unsigned caps;
    ia_status st;
    int type;

    if (!cam) return ia_port_fail(err, errlen, IA_ERR_ARG, "ia_v4l2_open", "camera is NULL");
    memset(cam, 0, sizeof *cam);
    cam->fd = -1;
    if (!device) return ia_port_fail(err, errlen, IA_ERR_ARG, "ia_v4l2_open", "device is NULL");
    ia__v4l2_name(cam, device);
    if (width < 0 || height < 0 || width > INVANIM_MAX_IMAGE_DIM || height > INVANIM_MAX_IMAGE_DIM)
        return ia_port_fail(err, errlen, IA_ERR_ARG, cam->device,
                            "requested size %dx%d (0 to %d a side; 0,0: the driver's)", width,
                            height, INVANIM_MAX_IMAGE_DIM);
    cam->os = ia_os_or_real(os);

    cam->fd = cam->os->open(cam->os->ctx, device, O_RDWR | O_NONBLOCK);
    if (cam->fd < 0) {
        int e = errno;
        cam->fd = -1;
        if (e == ENOENT || e == ENODEV || e == ENXIO)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "no such device");
        if (e == EACCES || e == EPERM)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device,
                                "permission denied (is the user in the video group?)");
        if (e == EBUSY)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "device busy");
        if (e == ENOSYS)
            return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, cam->device,
                                "V4L2 is not available on this platform");
        return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "cannot open: %s", strerror(e));
    }
    cam->opened = 1;

    memset(&cap, 0, sizeof cap);
    if (ia__v4l2_xioctl(cam, VIDIOC_QUERYCAP, &cap) != 0) {
        if (errno == ENOTTY || errno == EINVAL)
            IA__V4L2_OPEN_FAIL(IA_ERR_UNSUPPORTED, "not a video capture device (not a V4L2 device)");
        IA__V4L2_OPEN_FAIL(IA_ERR_IO, "VIDIOC_QUERYCAP failed: %s", strerror(errno));
    }
    caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (caps & V4L2_CAP_VIDEO_CAPTURE)
        cam->multiplanar = 0;
    else if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
        cam->multiplanar = 1;
    else
        IA__V4L2_OPEN_FAIL(IA_ERR_UNSUPPORTED, "not a video capture device");
    if (!(caps & V4L2_CAP_STREAMING))
        IA__V4L2_OPEN_FAIL(IA_ERR_UNSUPPORTED, "does not support streaming I/O");

    st = ia__v4l2_negotiate(cam, width, height, err, errlen);
    if (st == IA_OK) st = ia__v4l2_map(cam, err, errlen);
    if (st != IA_OK) {
        ia__v4l2_teardown(cam);
        return st;
    }
    type = (int)ia__v4l2_type(cam);
    if (ia__v4l2_xioctl(cam, VIDIOC_STREAMON, &type) != 0)
        IA__V4L2_OPEN_FAIL(IA_ERR_IO, "VIDIOC_STREAMON failed: %s", strerror(errno));
    cam->streaming = 1;
    ia_port_ok(err, errlen);
    return IA_OK;
}

/* Copy the luma of a frame starting at src (plane 0, past data_offset). */
static void ia__v4l2_luma(const ia_v4l2 *cam, const uint8_t *src, uint8_t *luma, int stride)
{
    int x, y;
    size_t bpl = cam->bytesperline[0];
    for (y = 0; y < cam->height; y++) {
        const uint8_t *row = src + bpl * (size_t)y;
        uint8_t *out = luma + (size_t)stride * (size_t)y;
        if (cam->luma_step == 1) {
            memcpy(out, row, (size_t)cam->width);
        } else {
            row += cam->luma_first;
            for (x = 0; x < cam->width; x++) out[x] = row[2 * x];
        }
    }
}

/* A fatal read error: stop everything, remember it, report. */
static ia_status ia__v4l2_read_fail(ia_v4l2 *cam, char *err, size_t errlen, ia_status st,
                                    const char *what, int e)
{
    ia__v4l2_teardown(cam);
    cam->failed = st;
    if (!what)
        return ia_port_fail(err, errlen, st, cam->device, "device lost while streaming");
    return ia_port_fail(err, errlen, st, cam->device, "%s failed: %s", what, strerror(e));
}

static int ia__v4l2_lost_errno(int e)
{
    return e == ENODEV || e == EIO || e == ENXIO;
}

ia_status ia_v4l2_read(ia_v4l2 *cam, uint8_t *luma, int stride, int timeout_ms, char *err,
                       size_t errlen)
{
    long long deadline = 0;

    if (!cam) return ia_port_fail(err, errlen, IA_ERR_ARG, "ia_v4l2_read", "camera is NULL");
    if (cam->failed)
        return ia_port_fail(err, errlen, cam->failed, cam->device,
                            "stopped after an earlier error");
    if (!cam->opened || !cam->streaming || !cam->os)
        return ia_port_fail(err, errlen, IA_ERR_ARG, cam->device[0] ? cam->device : "ia_v4l2_read",
                            "camera is not open");
    if (!luma || stride < cam->width)
        return ia_port_fail(err, errlen, IA_ERR_ARG, cam->device,
                            "luma buffer %s (stride %d, width %d)", luma ? "too narrow" : "is NULL",
                            stride, cam->width);
    if (timeout_ms >= 0) deadline = cam->os->now_ms(cam->os->ctx) + timeout_ms;

    for (;;) {
        ia_pollfd pfd;
        struct v4l2_buffer b;
        struct v4l2_plane planes[VIDEO_MAX_PLANES];
        int r, wait = -1;
        size_t used, off = 0, len;

        if (timeout_ms >= 0) {
            long long left = deadline - cam->os->now_ms(cam->os->ctx);
            wait = left < 0 ? 0 : left > 0x7fffffff ? 0x7fffffff : (int)left;
        }
        pfd.fd = cam->fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        r = cam->os->poll(cam->os->ctx, &pfd, 1, wait);
        if (r < 0) {
            if (errno == EINTR) continue;
            return ia__v4l2_read_fail(cam, err, errlen, IA_ERR_IO, "poll", errno);
        }
        if (r == 0)
            return ia_port_fail(err, errlen, IA_ERR_IO, cam->device, "no frame within %d ms",
                                timeout_ms);
        if (pfd.revents & (POLLERR | POLLHUP | POLLNVAL))
            return ia__v4l2_read_fail(cam, err, errlen, IA_ERR_IO, NULL, 0);
        if (!(pfd.revents & POLLIN)) continue;

        memset(&b, 0, sizeof b);
        b.type = ia__v4l2_type(cam);
        b.memory = V4L2_MEMORY_MMAP;
        if (cam->multiplanar) {
            memset(planes, 0, sizeof planes);
            b.m.planes = planes;
            b.length = (unsigned)cam->nplanes;
        }
        if (ia__v4l2_xioctl(cam, VIDIOC_DQBUF, &b) != 0) {
            if (errno == EAGAIN) continue;
            if (ia__v4l2_lost_errno(errno))
                return ia__v4l2_read_fail(cam, err, errlen, IA_ERR_IO, NULL, 0);
            return ia__v4l2_read_fail(cam, err, errlen, IA_ERR_IO, "VIDIOC_DQBUF", errno);
        }
        if (b.index >= (unsigned)cam->nbuffers) {
            ia__v4l2_teardown(cam);
            cam->failed = IA_ERR_FORMAT;
            return ia_port_fail(err, errlen, IA_ERR_FORMAT, cam->device,
                                "driver returned buffer %u of %d", b.index, cam->nbuffers);
        }
        len = cam->buf[b.index].length[0];
        if (cam->multiplanar) {
            used = planes[0].bytesused;
            off = planes[0].data_offset;
        } else {
            used = b.bytesused;
        }
        if (used == 0) used = len; /* drivers that leave it unset */
        if (!(b.flags & V4L2_BUF_FLAG_ERROR) && off <= used && used <= len &&
            used - off >= cam->luma_bytes) {
            ia__v4l2_luma(cam, (const uint8_t *)cam->buf[b.index].start[0] + off, luma, stride);
            cam->frames++;
            cam->sequence = b.sequence;
            cam->timestamp_us = (long long)b.timestamp.tv_sec * 1000000 + b.timestamp.tv_usec;
            r = 1;
        } else {
            cam->dropped++;
            r = 0;
        }
        if (ia__v4l2_qbuf(cam, b.index) != 0) {
            if (ia__v4l2_lost_errno(errno))
                return ia__v4l2_read_fail(cam, err, errlen, IA_ERR_IO, NULL, 0);
            return ia__v4l2_read_fail(cam, err, errlen, IA_ERR_IO, "VIDIOC_QBUF", errno);
        }
        if (r) {
            ia_port_ok(err, errlen);
            return IA_OK;
        }
    }
}

void ia_v4l2_close(ia_v4l2 *cam)
{
    if (!cam) return;
    ia__v4l2_teardown(cam);
}

#else /* no V4L2 on this platform */

ia_status ia_v4l2_open(ia_v4l2 *cam, const char *device, int width, int height, const ia_os *os,
                       char *err, size_t errlen)
{
    (void)width; (void)height; (void)os;
    if (!cam) return ia_port_fail(err, errlen, IA_ERR_ARG, "ia_v4l2_open", "camera is NULL");
    memset(cam, 0, sizeof *cam);
    cam->fd = -1;
    if (!device) return ia_port_fail(err, errlen, IA_ERR_ARG, "ia_v4l2_open", "device is NULL");
    ia__v4l2_name(cam, device);
    return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, cam->device,
                        "V4L2 is not available on this platform");
}

ia_status ia_v4l2_read(ia_v4l2 *cam, uint8_t *luma, int stride, int timeout_ms, char *err,
                       size_t errlen)
{
    (void)luma; (void)stride; (void)timeout_ms;
    return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED,
                        cam && cam->device[0] ? cam->device : "ia_v4l2_read",
                        "V4L2 is not available on this platform");
}

void ia_v4l2_close(ia_v4l2 *cam)
{
    if (cam) {
        cam->fd = -1;
        cam->opened = 0;
        cam->streaming = 0;
    }
}

#endif
