/*
 * tests/test_v4l2.c - the V4L2 capture port (port/ia_v4l2) against a fake
 * driver behind the ia_os table, and, with --device, against a real one.
 *
 * The fake models one device: its capabilities (single- or multi-planar
 * capture, or not capture at all), the formats it enumerates (ENUM_FMT) and
 * accepts (S_FMT, G_FMT, TRY_FMT; it substitutes as drivers do), rows padded
 * past the width, buffers in test memory handed out by its mmap, failures
 * injected at each step of opening (REQBUFS, QUERYBUF, mmap, QBUF,
 * STREAMON), and a script of events met by poll and DQBUF: a good frame,
 * EAGAIN, EINTR, an error-flagged or short buffer, ENODEV, EIO, POLLERR,
 * POLLHUP, a timeout.  Its layouts are written here from the V4L2
 * specification's format pages, not from the port: frames carry luma
 * values below 128 computed from (x, y, sequence), everything else (chroma,
 * padding, data_offset) is 128 or above, so the extracted luma is checked
 * pixel for pixel.  After every scenario the fake checks that every open
 * was closed, every mmap unmapped, the buffers freed, streaming stopped,
 * and that no call used a closed descriptor or a buffer it did not own.
 *
 *   test_v4l2                      the fake-driver tests
 *   test_v4l2 --device /dev/video0 [--frames N] [--size WxH]
 *                                  capture N frames (default 10) from a real
 *                                  device and report; exit 0 ok, 1 failed,
 *                                  77 not a usable capture device (a skip)
 */
#include "test.h"

#include <errno.h>
#include <stdint.h>

#include "ia_v4l2.h"

/* ---- a real device (--device) ------------------------------------------ */

static int device_mode(const char *dev, int frames, int w, int h)
{
    ia_v4l2 cam;
    char err[IA_ERRMSG], fc[5];
    uint8_t *luma;
    ia_status st;
    int i, ok = 1;
    unsigned long long sum = 0;

    st = ia_v4l2_open(&cam, dev, w, h, NULL, err, sizeof err);
    if (st != IA_OK) {
        printf("%s\n", err);
        return st == IA_ERR_UNSUPPORTED ? 77 : 1;
    }
    printf("%s: %dx%d %s (%s API), bytesperline %u, %d buffers\n", dev, cam.width, cam.height,
           ia_v4l2_fourcc_str(cam.fourcc, fc), cam.multiplanar ? "multi-planar" : "single-planar",
           cam.bytesperline[0], cam.nbuffers);
    luma = (uint8_t *)malloc((size_t)cam.width * (size_t)cam.height);
    if (!luma) {
        ia_v4l2_close(&cam);
        printf("%s: out of memory\n", dev);
        return 1;
    }
    for (i = 0; i < frames; i++) {
        size_t k;
        st = ia_v4l2_read(&cam, luma, cam.width, 2000, err, sizeof err);
        if (st != IA_OK) {
            printf("%s (after %d frames)\n", err, i);
            ok = 0;
            break;
        }
        for (k = 0; k < (size_t)cam.width * (size_t)cam.height; k++) sum += luma[k];
    }
    if (ok)
        printf("%s: %lu frames, %lu dropped (error-flagged), mean luma %.1f\n", dev, cam.frames,
               cam.dropped,
               (double)sum / ((double)frames * cam.width * cam.height + (frames == 0)));
    ia_v4l2_close(&cam);
    ia_v4l2_close(&cam);
    free(luma);
    return ok ? 0 : 1;
}

#if defined(__linux__)

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#define FOURCC(s) IA_V4L2_FOURCC((s)[0], (s)[1], (s)[2], (s)[3])

/* ---- the fake driver ------------------------------------------------------ */

#define FK_FD 42
#define FK_MAX_BUF 16
#define FK_MAX_EV 64
#define FK_MAX_POLLS 64

enum {
    EV_FRAME,        /* poll ready, DQBUF a good frame */
    EV_EAGAIN,       /* poll ready, DQBUF EAGAIN (someone else took it) */
    EV_EINTR,        /* poll -1 EINTR after ms */
    EV_ERRFLAG,      /* DQBUF a buffer with V4L2_BUF_FLAG_ERROR */
    EV_SHORT,        /* DQBUF a buffer with bytesused below one luma plane */
    EV_ENODEV,       /* DQBUF ENODEV: unplugged (every later call ENODEV) */
    EV_EIO,          /* DQBUF EIO */
    EV_DQ_EINVAL,    /* DQBUF EINVAL */
    EV_POLLERR,      /* poll revents POLLERR */
    EV_POLLHUP,      /* poll revents POLLHUP */
    EV_POLL_ENOMEM,  /* poll -1 ENOMEM */
    EV_TIMEOUT,      /* poll 0 after the whole timeout */
    EV_FRAME_LOST    /* DQBUF a good frame, then unplugged (QBUF ENODEV) */
};

typedef struct fake_ev {
    int kind;
    int ms; /* EV_EINTR: the clock advances this much */
} fake_ev;

typedef struct fake {
    /* the device */
    const char *path;
    int open_errno;
    int not_v4l2;               /* QUERYCAP: ENOTTY */
    unsigned caps;              /* device_caps */
    unsigned formats[16];
    int nformats;
    int no_enum;                /* ENUM_FMT always EINVAL */
    unsigned sub_from, sub_to;  /* S_FMT(sub_from) sets sub_to */
    unsigned reject;            /* S_FMT(reject): EINVAL */
    int sfmt_errno;             /* S_FMT fails with it */
    unsigned cur_fmt;           /* G_FMT before any S_FMT */
    int cur_w, cur_h;
    int max_w, max_h;           /* sizes are clamped to these */
    int pad;                    /* bytesperline = minimum + pad */
    unsigned bpl_override;      /* plane 0 bytesperline reported (0: computed) */
    unsigned data_offset;       /* multi-planar: luma starts this far into plane 0 */
    unsigned grant;             /* REQBUFS grants this many (0: as asked) */
    int reqbufs_errno;
    int querybuf_fail_at;       /* index whose QUERYBUF fails (-1 none) */
    int mmap_fail_at;           /* the n-th mmap call (from 0) fails (-1 none) */
    int qbuf_fail_at;           /* the n-th QBUF call fails (-1 none) */
    int streamon_errno;
    size_t short_len;           /* plane 0 buffers this much shorter than sizeimage */
    /* the script */
    fake_ev ev[FK_MAX_EV];
    int nev, at;
    long long now;
    int polls[FK_MAX_POLLS];    /* timeouts poll was called with */
    int npolls;
    /* state */
    int fd_open, opens, closes, open_flags;
    int lost;
    unsigned fmt;               /* current format */
    int w, h, nplanes;
    unsigned bpl[3], size[3];
    int streaming, streamons, streamoffs, reqbufs_free;
    unsigned nbuf;
    uint8_t *mem[FK_MAX_BUF][3];
    size_t len[FK_MAX_BUF][3];
    int mapped[FK_MAX_BUF][3];
    int mmaps, munmaps, qbufs;
    int queued[FK_MAX_BUF];
    unsigned fifo[FK_MAX_BUF];
    int qn;
    unsigned seq;
    int violations;
    char violation[256];
} fake;

static void fk_violate(fake *f, const char *what)
{
    if (!f->violations) snprintf(f->violation, sizeof f->violation, "%s", what);
    f->violations++;
}

static int fk_mplane(const fake *f)
{
    return (f->caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) && !(f->caps & V4L2_CAP_VIDEO_CAPTURE);
}

static unsigned fk_type(const fake *f)
{
    return fk_mplane(f) ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
}

/* A fresh device: single-planar capture, 40x30 GREY current, 8 buffers at most. */
static void fk_init(fake *f, const char *path)
{
    memset(f, 0, sizeof *f);
    f->path = path;
    f->caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
    f->formats[0] = V4L2_PIX_FMT_GREY;
    f->nformats = 1;
    f->cur_fmt = V4L2_PIX_FMT_GREY;
    f->cur_w = 40;
    f->cur_h = 30;
    f->max_w = 640;
    f->max_h = 480;
    f->querybuf_fail_at = -1;
    f->mmap_fail_at = -1;
    f->qbuf_fail_at = -1;
    f->now = 1000000;
}

static void fk_script(fake *f, const fake_ev *ev, int n)
{
    if (n) memcpy(f->ev, ev, sizeof(fake_ev) * (size_t)n);
    f->nev = n;
    f->at = 0;
}

/* The geometry of a format (the V4L2 format pages): planes, bytesperline
 * and sizeimage of each; luma rows are w (GREY, 4:2:0) or 2w (4:2:2) wide. */
static int fk_geometry(const fake *f, unsigned fmt, int w, int h, unsigned *bpl, unsigned *size)
{
    unsigned uw = (unsigned)w, uh = (unsigned)h, ch = (uh + 1) / 2, pad = (unsigned)f->pad;
    int np = 1;
    bpl[1] = bpl[2] = size[1] = size[2] = 0;
    if (fmt == V4L2_PIX_FMT_GREY) {
        bpl[0] = uw + pad;
        size[0] = bpl[0] * uh;
    } else if (fmt == V4L2_PIX_FMT_NV12 || fmt == V4L2_PIX_FMT_NV21) {
        bpl[0] = uw + pad;
        size[0] = bpl[0] * uh + bpl[0] * ch; /* Y, then CbCr rows of the same pitch */
    } else if (fmt == V4L2_PIX_FMT_YUV420 || fmt == V4L2_PIX_FMT_YVU420) {
        bpl[0] = (uw + pad + 1) & ~1u;
        size[0] = bpl[0] * uh + 2 * (bpl[0] / 2) * ch; /* Y, then two half-pitch planes */
    } else if (fmt == V4L2_PIX_FMT_NV12M || fmt == V4L2_PIX_FMT_NV21M) {
        np = 2;
        bpl[0] = bpl[1] = uw + pad;
        size[0] = bpl[0] * uh;
        size[1] = bpl[1] * ch;
    } else if (fmt == V4L2_PIX_FMT_YUV420M || fmt == V4L2_PIX_FMT_YVU420M) {
        np = 3;
        bpl[0] = (uw + pad + 1) & ~1u;
        bpl[1] = bpl[2] = bpl[0] / 2;
        size[0] = bpl[0] * uh;
        size[1] = size[2] = bpl[1] * ch;
    } else if (fmt == V4L2_PIX_FMT_YUYV || fmt == V4L2_PIX_FMT_UYVY) {
        bpl[0] = 2 * uw + pad;
        size[0] = bpl[0] * uh;
    } else { /* RGB3, MJPG ...: 3 bytes a pixel is enough for the fake */
        bpl[0] = 3 * uw + pad;
        size[0] = bpl[0] * uh;
    }
    if (f->bpl_override) bpl[0] = f->bpl_override;
    if (fk_mplane(f)) size[0] += f->data_offset;
    return np;
}

static int fk_luma_value(int x, int y, unsigned seq)
{
    return (int)(((unsigned)x * 7u + (unsigned)y * 31u + seq * 17u) & 0x7fu);
}

/* Lay a frame out in buffer i: everything >= 128, then the luma (< 128)
 * where the format puts it. */
static void fk_fill(fake *f, unsigned i, unsigned seq)
{
    int p, x, y;
    unsigned off = fk_mplane(f) ? f->data_offset : 0;
    for (p = 0; p < f->nplanes; p++) {
        size_t k;
        for (k = 0; k < f->len[i][p]; k++) f->mem[i][p][k] = (uint8_t)(0x80 | ((k * 37 + (size_t)p) & 0x7f));
    }
    for (y = 0; y < f->h; y++)
        for (x = 0; x < f->w; x++) {
            size_t at = off + (size_t)f->bpl[0] * (size_t)y;
            if (f->fmt == V4L2_PIX_FMT_YUYV) at += 2 * (size_t)x;           /* Y0 Cb Y1 Cr */
            else if (f->fmt == V4L2_PIX_FMT_UYVY) at += 2 * (size_t)x + 1;  /* Cb Y0 Cr Y1 */
            else at += (size_t)x;
            if (at < f->len[i][0]) f->mem[i][0][at] = (uint8_t)fk_luma_value(x, y, seq);
        }
}

static void fk_set_pix(const fake *f, struct v4l2_format *fm, unsigned fmt, int w, int h)
{
    unsigned bpl[3], size[3];
    int np = fk_geometry(f, fmt, w, h, bpl, size), p;
    if (fk_mplane(f)) {
        struct v4l2_pix_format_mplane *mp = &fm->fmt.pix_mp;
        memset(mp, 0, sizeof *mp);
        mp->width = (unsigned)w;
        mp->height = (unsigned)h;
        mp->pixelformat = fmt;
        mp->field = V4L2_FIELD_NONE;
        mp->num_planes = (unsigned char)np;
        for (p = 0; p < np; p++) {
            mp->plane_fmt[p].bytesperline = bpl[p];
            mp->plane_fmt[p].sizeimage = size[p];
        }
    } else {
        struct v4l2_pix_format *sp = &fm->fmt.pix;
        memset(sp, 0, sizeof *sp);
        sp->width = (unsigned)w;
        sp->height = (unsigned)h;
        sp->pixelformat = fmt;
        sp->field = V4L2_FIELD_NONE;
        sp->bytesperline = bpl[0];
        sp->sizeimage = size[0];
    }
}

/* S_FMT / TRY_FMT: the asked format if enumerated (else the first), size clamped. */
static int fk_fmt(fake *f, struct v4l2_format *fm, int set)
{
    unsigned want, fmt;
    int w, h, i, ok = 0;
    if (fm->type != fk_type(f)) return errno = EINVAL, -1;
    if (set && f->sfmt_errno) return errno = f->sfmt_errno, -1;
    if (set && (f->streaming || f->nbuf)) return errno = EBUSY, -1;
    want = fk_mplane(f) ? fm->fmt.pix_mp.pixelformat : fm->fmt.pix.pixelformat;
    w = (int)(fk_mplane(f) ? fm->fmt.pix_mp.width : fm->fmt.pix.width);
    h = (int)(fk_mplane(f) ? fm->fmt.pix_mp.height : fm->fmt.pix.height);
    if (want == f->reject) return errno = EINVAL, -1;
    for (i = 0; i < f->nformats; i++) ok |= f->formats[i] == want;
    fmt = ok ? want : f->formats[0];
    if (f->sub_from && want == f->sub_from) fmt = f->sub_to;
    if (w < 2) w = 2;
    if (h < 2) h = 2;
    if (w > f->max_w) w = f->max_w;
    if (h > f->max_h) h = f->max_h;
    fk_set_pix(f, fm, fmt, w, h);
    if (set) {
        f->fmt = fmt;
        f->w = w;
        f->h = h;
        f->nplanes = fk_geometry(f, fmt, w, h, f->bpl, f->size);
    }
    return 0;
}

static void fk_free_bufs(fake *f)
{
    unsigned i;
    int p;
    for (i = 0; i < f->nbuf; i++)
        for (p = 0; p < 3; p++) {
            if (f->mapped[i][p]) fk_violate(f, "buffers freed while mapped");
            free(f->mem[i][p]);
            f->mem[i][p] = NULL;
            f->len[i][p] = 0;
            f->mapped[i][p] = 0;
        }
    f->nbuf = 0;
    f->qn = 0;
    memset(f->queued, 0, sizeof f->queued);
}

static int fk_buf_ok(fake *f, const struct v4l2_buffer *b)
{
    if (b->type != fk_type(f) || b->memory != V4L2_MEMORY_MMAP || b->index >= f->nbuf) return 0;
    if (fk_mplane(f) && (!b->m.planes || (int)b->length < f->nplanes)) return 0;
    return 1;
}

static int fk_dqbuf(fake *f, struct v4l2_buffer *b)
{
    fake_ev *e;
    unsigned i;
    int p;
    size_t used;
    if (!f->streaming || b->type != fk_type(f) || b->memory != V4L2_MEMORY_MMAP)
        return errno = EINVAL, -1;
    if (fk_mplane(f) && (!b->m.planes || (int)b->length < f->nplanes)) {
        fk_violate(f, "multi-planar DQBUF without room for the planes");
        return errno = EINVAL, -1;
    }
    if (f->at >= f->nev) return errno = EAGAIN, -1;
    e = &f->ev[f->at];
    switch (e->kind) {
    case EV_EAGAIN: f->at++; return errno = EAGAIN, -1;
    case EV_ENODEV: f->at++; f->lost = 1; return errno = ENODEV, -1;
    case EV_EIO: f->at++; return errno = EIO, -1;
    case EV_DQ_EINVAL: f->at++; return errno = EINVAL, -1;
    case EV_FRAME: case EV_ERRFLAG: case EV_SHORT: case EV_FRAME_LOST: break;
    default: return errno = EAGAIN, -1; /* a poll event: nothing ready */
    }
    f->at++;
    if (f->qn == 0) {
        fk_violate(f, "DQBUF with no buffer queued");
        return errno = EINVAL, -1;
    }
    i = f->fifo[0];
    memmove(f->fifo, f->fifo + 1, sizeof(unsigned) * (size_t)(f->qn - 1));
    f->qn--;
    f->queued[i] = 0;
    fk_fill(f, i, f->seq);
    used = f->size[0];
    if (e->kind == EV_SHORT) used = f->bpl[0] * (size_t)f->h / 2;
    b->index = i;
    b->flags = V4L2_BUF_FLAG_MAPPED | (e->kind == EV_ERRFLAG ? V4L2_BUF_FLAG_ERROR : 0);
    b->sequence = f->seq++;
    b->timestamp.tv_sec = (long)(f->now / 1000);
    b->timestamp.tv_usec = (long)(f->now % 1000) * 1000;
    b->field = V4L2_FIELD_NONE;
    if (fk_mplane(f)) {
        b->length = (unsigned)f->nplanes;
        for (p = 0; p < f->nplanes; p++) {
            b->m.planes[p].length = (unsigned)f->len[i][p];
            b->m.planes[p].bytesused = p == 0 ? (unsigned)used : f->size[p];
            b->m.planes[p].data_offset = p == 0 ? f->data_offset : 0;
        }
    } else {
        b->length = (unsigned)f->len[i][0];
        b->bytesused = (unsigned)used;
    }
    if (e->kind == EV_FRAME_LOST) f->lost = 1;
    return 0;
}

static int fk_ioctl(void *ctx, int fd, unsigned long req, void *arg)
{
    fake *f = (fake *)ctx;
    if (fd != FK_FD || !f->fd_open) {
        fk_violate(f, "ioctl on a descriptor that is not open");
        return errno = EBADF, -1;
    }
    if (f->lost) return errno = ENODEV, -1;
    switch (req) {
    case VIDIOC_QUERYCAP: {
        struct v4l2_capability *c = (struct v4l2_capability *)arg;
        if (f->not_v4l2) return errno = ENOTTY, -1;
        memset(c, 0, sizeof *c);
        memcpy(c->driver, "fake", 5);
        memcpy(c->card, "test_v4l2 fake", 15);
        c->capabilities = f->caps | V4L2_CAP_DEVICE_CAPS;
        c->device_caps = f->caps;
        return 0;
    }
    case VIDIOC_ENUM_FMT: {
        struct v4l2_fmtdesc *d = (struct v4l2_fmtdesc *)arg;
        if (f->no_enum || d->type != fk_type(f) || d->index >= (unsigned)f->nformats)
            return errno = EINVAL, -1;
        d->pixelformat = f->formats[d->index];
        d->flags = 0;
        return 0;
    }
    case VIDIOC_G_FMT: {
        struct v4l2_format *fm = (struct v4l2_format *)arg;
        if (fm->type != fk_type(f)) return errno = EINVAL, -1;
        if (f->fmt) fk_set_pix(f, fm, f->fmt, f->w, f->h);
        else fk_set_pix(f, fm, f->cur_fmt, f->cur_w, f->cur_h);
        return 0;
    }
    case VIDIOC_S_FMT: return fk_fmt(f, (struct v4l2_format *)arg, 1);
    case VIDIOC_TRY_FMT: return fk_fmt(f, (struct v4l2_format *)arg, 0);
    case VIDIOC_REQBUFS: {
        struct v4l2_requestbuffers *rb = (struct v4l2_requestbuffers *)arg;
        unsigned n, i;
        int p;
        if (rb->type != fk_type(f) || rb->memory != V4L2_MEMORY_MMAP) return errno = EINVAL, -1;
        if (f->streaming) return errno = EBUSY, -1;
        if (rb->count == 0) {
            fk_free_bufs(f);
            f->reqbufs_free++;
            return 0;
        }
        if (f->reqbufs_errno) return errno = f->reqbufs_errno, -1;
        if (f->nbuf) fk_violate(f, "REQBUFS twice");
        if (!f->fmt) fk_violate(f, "REQBUFS before S_FMT");
        n = f->grant ? f->grant : rb->count;
        if (n > FK_MAX_BUF) n = FK_MAX_BUF;
        for (i = 0; i < n; i++)
            for (p = 0; p < f->nplanes; p++) {
                f->len[i][p] = f->size[p] - (p == 0 ? f->short_len : 0);
                f->mem[i][p] = (uint8_t *)malloc(f->len[i][p]);
            }
        f->nbuf = n;
        rb->count = n;
        return 0;
    }
    case VIDIOC_QUERYBUF: {
        struct v4l2_buffer *b = (struct v4l2_buffer *)arg;
        int p;
        if (!fk_buf_ok(f, b)) return errno = EINVAL, -1;
        if ((int)b->index == f->querybuf_fail_at) return errno = EIO, -1;
        b->flags = f->queued[b->index] ? V4L2_BUF_FLAG_QUEUED : 0;
        if (fk_mplane(f)) {
            b->length = (unsigned)f->nplanes;
            for (p = 0; p < f->nplanes; p++) {
                b->m.planes[p].length = (unsigned)f->len[b->index][p];
                b->m.planes[p].m.mem_offset = (b->index * 4 + (unsigned)p) * 4096u;
            }
        } else {
            b->length = (unsigned)f->len[b->index][0];
            b->m.offset = b->index * 4 * 4096u;
        }
        return 0;
    }
    case VIDIOC_QBUF: {
        struct v4l2_buffer *b = (struct v4l2_buffer *)arg;
        if (f->qbufs++ == f->qbuf_fail_at) return errno = EIO, -1;
        if (!fk_buf_ok(f, b)) return errno = EINVAL, -1;
        if (f->queued[b->index]) {
            fk_violate(f, "QBUF of a queued buffer");
            return errno = EINVAL, -1;
        }
        if (!f->mapped[b->index][0]) fk_violate(f, "QBUF of an unmapped buffer");
        f->queued[b->index] = 1;
        f->fifo[f->qn++] = b->index;
        return 0;
    }
    case VIDIOC_DQBUF: return fk_dqbuf(f, (struct v4l2_buffer *)arg);
    case VIDIOC_STREAMON: {
        if (*(int *)arg != (int)fk_type(f)) return errno = EINVAL, -1;
        if (f->streamon_errno) return errno = f->streamon_errno, -1;
        if (f->qn < 2) fk_violate(f, "STREAMON with fewer than 2 buffers queued");
        f->streaming = 1;
        f->streamons++;
        return 0;
    }
    case VIDIOC_STREAMOFF: {
        if (*(int *)arg != (int)fk_type(f)) return errno = EINVAL, -1;
        f->streaming = 0;
        f->streamoffs++;
        f->qn = 0;
        memset(f->queued, 0, sizeof f->queued);
        return 0;
    }
    default: return errno = ENOTTY, -1;
    }
}

static int fk_open(void *ctx, const char *path, int flags)
{
    fake *f = (fake *)ctx;
    if (strcmp(path, f->path) != 0) return errno = ENOENT, -1;
    if (f->open_errno) return errno = f->open_errno, -1;
    if (f->fd_open) return errno = EBUSY, -1;
    f->fd_open = 1;
    f->opens++;
    f->open_flags = flags;
    f->lost = 0;
    return FK_FD;
}

static int fk_close(void *ctx, int fd)
{
    fake *f = (fake *)ctx;
    if (fd != FK_FD || !f->fd_open) {
        fk_violate(f, "close of a descriptor that is not open");
        return errno = EBADF, -1;
    }
    /* closing the last handle stops streaming and frees the buffers */
    f->streaming = 0;
    if (f->nbuf) {
        int i, p;
        for (i = 0; i < FK_MAX_BUF; i++)
            for (p = 0; p < 3; p++)
                if (f->mapped[i][p]) fk_violate(f, "close with buffers still mapped");
    }
    f->fd_open = 0;
    f->closes++;
    return 0;
}

static void *fk_mmap(void *ctx, size_t length, int prot, int flags, int fd, long offset)
{
    fake *f = (fake *)ctx;
    unsigned i = (unsigned)(offset / 4096) / 4, p = (unsigned)(offset / 4096) % 4;
    if (fd != FK_FD || !f->fd_open) {
        fk_violate(f, "mmap of a descriptor that is not open");
        return errno = EBADF, (void *)NULL;
    }
    if (f->mmaps == f->mmap_fail_at) {
        f->mmaps++;
        return errno = ENOMEM, (void *)NULL;
    }
    if (offset % 4096 || i >= f->nbuf || (int)p >= f->nplanes || length != f->len[i][p] ||
        !(prot & PROT_READ) || !(flags & MAP_SHARED) || f->mapped[i][p]) {
        fk_violate(f, "mmap that does not match a buffer");
        return errno = EINVAL, (void *)NULL;
    }
    f->mmaps++;
    f->mapped[i][p] = 1;
    return f->mem[i][p];
}

static int fk_munmap(void *ctx, void *addr, size_t length)
{
    fake *f = (fake *)ctx;
    unsigned i;
    int p;
    for (i = 0; i < f->nbuf; i++)
        for (p = 0; p < f->nplanes; p++)
            if (f->mem[i][p] == addr && f->mapped[i][p]) {
                if (length != f->len[i][p]) fk_violate(f, "munmap with the wrong length");
                f->mapped[i][p] = 0;
                f->munmaps++;
                return 0;
            }
    fk_violate(f, "munmap of memory that is not mapped");
    return errno = EINVAL, -1;
}

static int fk_poll(void *ctx, ia_pollfd *fds, unsigned long nfds, int timeout_ms)
{
    fake *f = (fake *)ctx;
    fake_ev *e;
    if (nfds != 1 || fds[0].fd != FK_FD || !f->fd_open || !(fds[0].events & POLLIN)) {
        fk_violate(f, "poll of the wrong descriptor or events");
        return errno = EINVAL, -1;
    }
    if (f->npolls < FK_MAX_POLLS) f->polls[f->npolls++] = timeout_ms;
    fds[0].revents = 0;
    if (f->lost) {
        fds[0].revents = POLLERR | POLLHUP;
        return 1;
    }
    if (!f->streaming) {
        fds[0].revents = POLLERR;
        return 1;
    }
    if (f->at >= f->nev) { /* nothing more will come */
        if (timeout_ms > 0) f->now += timeout_ms;
        return 0;
    }
    e = &f->ev[f->at];
    switch (e->kind) {
    case EV_EINTR: f->at++; f->now += e->ms; return errno = EINTR, -1;
    case EV_TIMEOUT: f->at++; if (timeout_ms > 0) f->now += timeout_ms; return 0;
    case EV_POLLERR: f->at++; fds[0].revents = POLLERR; return 1;
    case EV_POLLHUP: f->at++; fds[0].revents = POLLHUP; return 1;
    case EV_POLL_ENOMEM: f->at++; return errno = ENOMEM, -1;
    default: fds[0].revents = POLLIN; return 1;
    }
}

static long long fk_now(void *ctx)
{
    return ((fake *)ctx)->now;
}

static ia_os fk_os(fake *f)
{
    ia_os os;
    os.ctx = f;
    os.open = fk_open;
    os.close = fk_close;
    os.ioctl = fk_ioctl;
    os.mmap = fk_mmap;
    os.munmap = fk_munmap;
    os.poll = fk_poll;
    os.now_ms = fk_now;
    return os;
}

/* Nothing left behind: every open closed, every mapping undone, buffers
 * freed (when any were allocated), streaming stopped, no bad call. */
static void fk_check_clean(fake *f, const char *what)
{
    int i, p, mapped = 0;
    for (i = 0; i < FK_MAX_BUF; i++)
        for (p = 0; p < 3; p++) mapped += f->mapped[i][p];
    CHECK_MSG(!f->fd_open && f->opens == f->closes, "%s: %d opens, %d closes", what, f->opens,
              f->closes);
    CHECK_MSG(mapped == 0 && f->mmaps - (f->mmap_fail_at >= 0 && f->mmaps > f->mmap_fail_at) ==
                                 f->munmaps,
              "%s: %d mmaps, %d munmaps, %d still mapped", what, f->mmaps, f->munmaps, mapped);
    CHECK_MSG(f->nbuf == 0 || f->lost, "%s: %u driver buffers not freed (REQBUFS 0)", what,
              f->nbuf);
    CHECK_MSG(!f->streaming, "%s: still streaming", what);
    CHECK_MSG(f->streamoffs >= f->streamons || f->lost, "%s: %d STREAMON, %d STREAMOFF", what,
              f->streamons, f->streamoffs);
    CHECK_MSG(f->violations == 0, "%s: %d bad calls, first: %s", what, f->violations,
              f->violation);
    fk_free_bufs(f);
}

/* ---- helpers -------------------------------------------------------------- */

static int starts_with(const char *s, const char *prefix)
{
    return strncmp(s, prefix, strlen(prefix)) == 0;
}

/* Read one frame into a stride-padded buffer and check every luma pixel
 * against the pattern of the frame's sequence number, and the padding. */
static int read_and_check(ia_v4l2 *cam, int timeout_ms, const char *what)
{
    char err[IA_ERRMSG];
    int stride = cam->width + 5, x, y, bad = 0, padbad = 0;
    uint8_t *luma = (uint8_t *)malloc((size_t)stride * (size_t)cam->height);
    ia_status st;
    memset(luma, 0xA5, (size_t)stride * (size_t)cam->height);
    st = ia_v4l2_read(cam, luma, stride, timeout_ms, err, sizeof err);
    CHECK_MSG(st == IA_OK, "%s: read: %s", what, err);
    if (st == IA_OK) {
        CHECK_MSG(err[0] == 0, "%s: err not cleared on success", what);
        for (y = 0; y < cam->height; y++) {
            for (x = 0; x < cam->width; x++)
                if (luma[y * stride + x] != fk_luma_value(x, y, (unsigned)cam->sequence)) {
                    if (!bad)
                        fprintf(stderr, "%s: luma (%d,%d) = %d, want %d (frame %lu)\n", what, x,
                                y, luma[y * stride + x],
                                fk_luma_value(x, y, (unsigned)cam->sequence), cam->sequence);
                    bad++;
                }
            for (x = cam->width; x < stride; x++) padbad += luma[y * stride + x] != 0xA5;
        }
        CHECK_MSG(bad == 0, "%s: %d luma pixels wrong", what, bad);
        CHECK_MSG(padbad == 0, "%s: %d bytes written past the width", what, padbad);
    }
    free(luma);
    return st == IA_OK && bad == 0;
}

/* One good frame scripted, read and checked. */
static int read_one(fake *f, ia_v4l2 *cam, const char *what)
{
    static const fake_ev ev[] = {{EV_FRAME, 0}};
    fk_script(f, ev, 1);
    return read_and_check(cam, 100, what);
}

static uint8_t frame_buf[640 * 480];

/* ---- luma extraction: every format, both APIs, padded rows ---------------- */

static void test_formats(void)
{
    static const char *const single[] = {"GREY", "NV12", "NV21", "YU12", "YV12", "YUYV", "UYVY"};
    static const char *const multi[] = {"GREY", "NV12", "NV21", "YU12", "YV12", "YUYV",
                                        "UYVY", "NM12", "NM21", "YM12", "YM21"};
    static const int pads[] = {0, 7, 64};
    int api, k, pi, sz;
    for (api = 0; api < 2; api++) {
        int nf = api ? (int)(sizeof multi / sizeof multi[0]) : (int)(sizeof single / sizeof single[0]);
        for (k = 0; k < nf; k++)
            for (pi = 0; pi < 3; pi++)
                for (sz = 0; sz < 2; sz++) {
                    const char *name = api ? multi[k] : single[k];
                    fake f;
                    ia_os os;
                    ia_v4l2 cam;
                    char err[IA_ERRMSG], what[96], fc[5];
                    unsigned bpl[3], size[3];
                    int i, want_w = sz ? 64 : 40, want_h = sz ? 36 : 30;
                    ia_status st;
                    fk_init(&f, "/dev/video0");
                    if (api) {
                        f.caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
                        f.data_offset = pi == 2 ? 256 : 0;
                    }
                    f.formats[0] = FOURCC(name);
                    f.cur_fmt = FOURCC(name);
                    f.pad = pads[pi];
                    os = fk_os(&f);
                    snprintf(what, sizeof what, "%s %s pad %d%s", api ? "mplane" : "single", name,
                             pads[pi], sz ? " 64x36" : "");
                    /* sz 0: the driver's size; sz 1: asked for */
                    st = ia_v4l2_open(&cam, "/dev/video0", sz ? 64 : 0, sz ? 36 : 0, &os, err,
                                      sizeof err);
                    CHECK_MSG(st == IA_OK, "%s: open: %s", what, err);
                    if (st != IA_OK) {
                        fk_check_clean(&f, what);
                        continue;
                    }
                    CHECK_MSG(cam.fourcc == FOURCC(name), "%s: fourcc %s", what,
                              ia_v4l2_fourcc_str(cam.fourcc, fc));
                    CHECK_EQ_INT(cam.multiplanar, api);
                    CHECK_EQ_INT(cam.width, want_w);
                    CHECK_EQ_INT(cam.height, want_h);
                    fk_geometry(&f, FOURCC(name), want_w, want_h, bpl, size);
                    CHECK_EQ_INT(cam.bytesperline[0], bpl[0]);
                    CHECK_EQ_INT(cam.nbuffers, IA_V4L2_WANT_BUFFERS);
                    CHECK_MSG(f.streaming && f.streamons == 1, "%s: not streaming", what);
                    CHECK_MSG((f.open_flags & O_ACCMODE) == O_RDWR && (f.open_flags & O_NONBLOCK),
                              "%s: open flags 0x%x", what, (unsigned)f.open_flags);
                    /* more frames than buffers: every buffer goes round twice */
                    for (i = 0; i < 2 * IA_V4L2_WANT_BUFFERS + 1; i++) {
                        fake_ev ev = {EV_FRAME, 0};
                        fk_script(&f, &ev, 1);
                        if (!read_and_check(&cam, 1000, what)) break;
                        CHECK_EQ_INT(cam.sequence, i);
                        CHECK_EQ_INT(f.qn, IA_V4L2_WANT_BUFFERS); /* requeued */
                    }
                    CHECK_EQ_INT(cam.frames, 2 * IA_V4L2_WANT_BUFFERS + 1);
                    CHECK_EQ_INT(cam.dropped, 0);
                    ia_v4l2_close(&cam);
                    CHECK_MSG(f.streamoffs == 1, "%s: %d STREAMOFF", what, f.streamoffs);
                    CHECK_MSG(f.reqbufs_free == 1, "%s: REQBUFS(0) %d times", what,
                              f.reqbufs_free);
                    ia_v4l2_close(&cam); /* twice: nothing more happens */
                    CHECK_EQ_INT(f.closes, 1);
                    fk_check_clean(&f, what);
                }
    }
}

/* ---- format preference ---------------------------------------------------- */

static void pref_case(const char *offers, const char *want, int mplane)
{
    fake f;
    ia_os os;
    ia_v4l2 cam;
    char err[IA_ERRMSG], fc[5], what[96];
    const char *p;
    ia_status st;
    fk_init(&f, "/dev/video0");
    if (mplane) f.caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
    f.nformats = 0;
    for (p = offers; *p; p += p[4] ? 5 : 4) f.formats[f.nformats++] = FOURCC(p);
    f.cur_fmt = f.formats[0];
    os = fk_os(&f);
    snprintf(what, sizeof what, "offers %s (%s)", offers, mplane ? "mplane" : "single");
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_MSG(st == IA_OK, "%s: %s", what, err);
    if (st == IA_OK)
        CHECK_MSG(cam.fourcc == FOURCC(want), "%s: got %s, want %s", what,
                  ia_v4l2_fourcc_str(cam.fourcc, fc), want);
    ia_v4l2_close(&cam);
    fk_check_clean(&f, what);
}

static void test_preference(void)
{
    fake f;
    ia_os os;
    ia_v4l2 cam;
    char err[IA_ERRMSG];
    ia_status st;

    pref_case("YUYV NV12", "NV12", 0);
    pref_case("NV12 YUYV", "NV12", 0);
    pref_case("UYVY YUYV", "YUYV", 0);
    pref_case("RGB3 UYVY", "UYVY", 0);
    pref_case("YV12 YU12 NV21", "NV21", 0);
    pref_case("YV12 YU12", "YU12", 0);
    pref_case("YUYV YV12", "YV12", 0);
    pref_case("MJPG YUYV NV21 UYVY GREY RGB3", "GREY", 0);
    pref_case("YUYV NV12", "NV12", 1);
    pref_case("YM21 NM21 YUYV", "NM21", 1);
    pref_case("YM21 YUYV", "YM21", 1);

    /* only RGB3: no usable format, the offer listed, nothing left open */
    fk_init(&f, "/dev/video0");
    f.formats[0] = f.cur_fmt = V4L2_PIX_FMT_RGB24;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_EQ_INT(st, IA_ERR_UNSUPPORTED);
    CHECK_MSG(starts_with(err, "/dev/video0: no usable pixel format (the device offers RGB3;"),
              "message: %s", err);
    CHECK_EQ_INT(cam.fd, -1);
    CHECK_EQ_INT(f.opens, 1);
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "only RGB3");

    fk_init(&f, "/dev/video0");
    f.formats[0] = f.cur_fmt = V4L2_PIX_FMT_MJPEG;
    f.formats[1] = V4L2_PIX_FMT_RGB24;
    f.nformats = 2;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_EQ_INT(st, IA_ERR_UNSUPPORTED);
    CHECK_MSG(strstr(err, "the device offers MJPG RGB3;") != NULL, "message: %s", err);
    fk_check_clean(&f, "MJPG RGB3");

    /* the driver answers S_FMT(GREY) with RGB3: refused, NV12 next */
    fk_init(&f, "/dev/video0");
    f.formats[0] = V4L2_PIX_FMT_GREY;
    f.formats[1] = V4L2_PIX_FMT_NV12;
    f.nformats = 2;
    f.sub_from = V4L2_PIX_FMT_GREY;
    f.sub_to = V4L2_PIX_FMT_RGB24;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_MSG(st == IA_OK && cam.fourcc == V4L2_PIX_FMT_NV12, "substituted RGB3: %s", err);
    if (st == IA_OK) read_one(&f, &cam, "after substitution");
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "substituted RGB3");

    /* ... with UYVY (usable): taken as the driver set it */
    fk_init(&f, "/dev/video0");
    f.formats[0] = V4L2_PIX_FMT_GREY;
    f.formats[1] = V4L2_PIX_FMT_NV12;
    f.nformats = 2;
    f.sub_from = V4L2_PIX_FMT_GREY;
    f.sub_to = V4L2_PIX_FMT_UYVY;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_MSG(st == IA_OK && cam.fourcc == V4L2_PIX_FMT_UYVY, "substituted UYVY: %s", err);
    if (st == IA_OK) read_one(&f, &cam, "substituted UYVY");
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "substituted UYVY");

    /* S_FMT(GREY) refused with EINVAL: YUYV next */
    fk_init(&f, "/dev/video0");
    f.formats[0] = V4L2_PIX_FMT_YUYV;
    f.formats[1] = V4L2_PIX_FMT_GREY;
    f.nformats = 2;
    f.reject = V4L2_PIX_FMT_GREY;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_MSG(st == IA_OK && cam.fourcc == V4L2_PIX_FMT_YUYV, "GREY refused: %s", err);
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "GREY refused");

    /* no ENUM_FMT: the current format is what there is */
    fk_init(&f, "/dev/video0");
    f.formats[0] = f.cur_fmt = V4L2_PIX_FMT_UYVY;
    f.no_enum = 1;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_MSG(st == IA_OK && cam.fourcc == V4L2_PIX_FMT_UYVY, "no ENUM_FMT: %s", err);
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "no ENUM_FMT");

    /* a device that does both APIs: single-planar */
    fk_init(&f, "/dev/video0");
    f.caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
    CHECK_MSG(st == IA_OK && cam.multiplanar == 0, "both APIs: %s", err);
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "both APIs");

    /* the size is clamped by the driver: cam reports what it gave */
    fk_init(&f, "/dev/video0");
    f.max_w = 320;
    f.max_h = 200;
    os = fk_os(&f);
    st = ia_v4l2_open(&cam, "/dev/video0", 1920, 1080, &os, err, sizeof err);
    CHECK_MSG(st == IA_OK && cam.width == 320 && cam.height == 200, "clamped: %s %dx%d", err,
              cam.width, cam.height);
    if (st == IA_OK) read_one(&f, &cam, "clamped");
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "clamped");
}

/* ---- failures while opening ------------------------------------------------ */

typedef struct open_fail {
    const char *what;
    void (*setup)(fake *f);
    ia_status st;
    const char *msg; /* the message starts with this */
} open_fail;

static void of_wrong_path(fake *f) { f->path = "/dev/video0"; }
static void of_eacces(fake *f) { f->open_errno = EACCES; }
static void of_ebusy(fake *f) { f->open_errno = EBUSY; }
static void of_emfile(fake *f) { f->open_errno = EMFILE; }
static void of_not_v4l2(fake *f) { f->not_v4l2 = 1; }
static void of_output(fake *f) { f->caps = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING; }
static void of_meta(fake *f) { f->caps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING; }
static void of_no_streaming(fake *f) { f->caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE; }
static void of_sfmt_busy(fake *f) { f->sfmt_errno = EBUSY; }
static void of_sfmt_eio(fake *f) { f->sfmt_errno = EIO; }
static void of_too_big(fake *f) { f->cur_w = f->max_w = 20000; }
static void of_bpl(fake *f) { f->bpl_override = 39; }
static void of_reqbufs_einval(fake *f) { f->reqbufs_errno = EINVAL; }
static void of_reqbufs_enomem(fake *f) { f->reqbufs_errno = ENOMEM; }
static void of_one_buffer(fake *f) { f->grant = 1; }
static void of_querybuf(fake *f) { f->querybuf_fail_at = 2; }
static void of_mmap_first(fake *f) { f->mmap_fail_at = 0; }
static void of_mmap_mid(fake *f) { f->mmap_fail_at = 3; }
static void of_mmap_plane(fake *f)
{
    f->caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
    f->formats[0] = f->cur_fmt = V4L2_PIX_FMT_YUV420M;
    f->mmap_fail_at = 5; /* buffer 1, plane 2 */
}
static void of_small_buffer(fake *f) { f->short_len = 41; }
static void of_qbuf(fake *f) { f->qbuf_fail_at = 1; }
static void of_streamon(fake *f) { f->streamon_errno = EIO; }

static void test_open_failures(void)
{
    static const open_fail cases[] = {
        {"no such device", of_wrong_path, IA_ERR_IO, "/dev/video9: no such device"},
        {"EACCES", of_eacces, IA_ERR_IO, "/dev/video9: permission denied"},
        {"EBUSY", of_ebusy, IA_ERR_IO, "/dev/video9: device busy"},
        {"EMFILE", of_emfile, IA_ERR_IO, "/dev/video9: cannot open: "},
        {"not V4L2", of_not_v4l2, IA_ERR_UNSUPPORTED, "/dev/video9: not a video capture device"},
        {"output", of_output, IA_ERR_UNSUPPORTED, "/dev/video9: not a video capture device"},
        {"metadata", of_meta, IA_ERR_UNSUPPORTED, "/dev/video9: not a video capture device"},
        {"no streaming", of_no_streaming, IA_ERR_UNSUPPORTED,
         "/dev/video9: does not support streaming I/O"},
        {"S_FMT EBUSY", of_sfmt_busy, IA_ERR_IO, "/dev/video9: device busy"},
        {"S_FMT EIO", of_sfmt_eio, IA_ERR_IO, "/dev/video9: VIDIOC_S_FMT failed: "},
        {"too big", of_too_big, IA_ERR_TOO_BIG, "/dev/video9: driver set a 20000x30 frame"},
        {"bytesperline", of_bpl, IA_ERR_FORMAT, "/dev/video9: driver reports bytesperline 39"},
        {"REQBUFS EINVAL", of_reqbufs_einval, IA_ERR_UNSUPPORTED,
         "/dev/video9: does not support memory-mapped streaming"},
        {"REQBUFS ENOMEM", of_reqbufs_enomem, IA_ERR_IO, "/dev/video9: VIDIOC_REQBUFS failed: "},
        {"one buffer", of_one_buffer, IA_ERR_IO,
         "/dev/video9: driver gave only 1 buffer (at least 2 needed)"},
        {"QUERYBUF", of_querybuf, IA_ERR_IO, "/dev/video9: VIDIOC_QUERYBUF of buffer 2 failed: "},
        {"first mmap", of_mmap_first, IA_ERR_IO, "/dev/video9: mmap of buffer 0 failed: "},
        {"fourth mmap", of_mmap_mid, IA_ERR_IO, "/dev/video9: mmap of buffer 3 failed: "},
        {"mmap of a plane", of_mmap_plane, IA_ERR_IO, "/dev/video9: mmap of buffer 1 failed: "},
        {"small buffer", of_small_buffer, IA_ERR_FORMAT, "/dev/video9: buffer 0 is 1159 bytes"},
        {"QBUF", of_qbuf, IA_ERR_IO, "/dev/video9: VIDIOC_QBUF of buffer 1 failed: "},
        {"STREAMON", of_streamon, IA_ERR_IO, "/dev/video9: VIDIOC_STREAMON failed: "},
    };
    size_t k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        fake f;
        ia_os os;
        ia_v4l2 cam;
        char err[IA_ERRMSG];
        ia_status st;
        uint8_t luma[4];
        fk_init(&f, "/dev/video9");
        cases[k].setup(&f);
        os = fk_os(&f);
        st = ia_v4l2_open(&cam, "/dev/video9", 0, 0, &os, err, sizeof err);
        CHECK_MSG(st == cases[k].st, "%s: status %d (%s), want %d", cases[k].what, (int)st, err,
                  (int)cases[k].st);
        CHECK_MSG(starts_with(err, cases[k].msg), "%s: message \"%s\", want \"%s...\"",
                  cases[k].what, err, cases[k].msg);
        CHECK_EQ_INT(cam.fd, -1);
        CHECK_EQ_INT(cam.opened, 0);
        CHECK_EQ_INT(cam.streaming, 0);
        CHECK_EQ_INT(cam.nbuffers, 0);
        fk_check_clean(&f, cases[k].what);
        /* reading a camera whose open failed, and closing it twice */
        st = ia_v4l2_read(&cam, luma, 4, 10, err, sizeof err);
        CHECK_EQ_INT(st, IA_ERR_ARG);
        CHECK_MSG(strstr(err, "not open") != NULL, "%s: read after failed open: %s",
                  cases[k].what, err);
        ia_v4l2_close(&cam);
        ia_v4l2_close(&cam);
        CHECK_EQ_INT(f.closes, f.opens);
        CHECK_EQ_INT(f.violations, 0);
    }
}

/* ---- the read loop ---------------------------------------------------------- */

static void open_ok(fake *f, ia_os *os, ia_v4l2 *cam, int mplane)
{
    char err[IA_ERRMSG];
    ia_status st;
    fk_init(f, "/dev/video0");
    if (mplane) {
        f->caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
        f->formats[0] = f->cur_fmt = V4L2_PIX_FMT_NV12M;
    }
    f->pad = 3;
    *os = fk_os(f);
    st = ia_v4l2_open(cam, "/dev/video0", 0, 0, os, err, sizeof err);
    CHECK_MSG(st == IA_OK, "open: %s", err);
}

static void test_read(void)
{
    int mplane;
    for (mplane = 0; mplane < 2; mplane++) {
        fake f;
        ia_os os;
        ia_v4l2 cam;
        char err[IA_ERRMSG];
        ia_status st;

        /* EINTR: retried, the timeout recomputed from the clock */
        {
            static const fake_ev ev[] = {{EV_EINTR, 300}, {EV_EINTR, 200}, {EV_FRAME, 0}};
            open_ok(&f, &os, &cam, mplane);
            fk_script(&f, ev, 3);
            read_and_check(&cam, 1000, "EINTR");
            CHECK_EQ_INT(f.npolls, 3);
            CHECK_EQ_INT(f.polls[0], 1000);
            CHECK_EQ_INT(f.polls[1], 700);
            CHECK_EQ_INT(f.polls[2], 500);
            CHECK_EQ_INT(cam.sequence, 0);
            ia_v4l2_close(&cam);
            fk_check_clean(&f, "EINTR");
        }
        /* EINTR past the deadline: one last poll(0), then the timeout */
        {
            static const fake_ev ev[] = {{EV_EINTR, 2500}, {EV_TIMEOUT, 0}, {EV_FRAME, 0}};
            open_ok(&f, &os, &cam, mplane);
            fk_script(&f, ev, 3);
            st = ia_v4l2_read(&cam, frame_buf, cam.width, 2000, err, sizeof err);
            CHECK_EQ_INT(st, IA_ERR_IO);
            CHECK_MSG(strcmp(err, "/dev/video0: no frame within 2000 ms") == 0, "message: %s",
                      err);
            CHECK_EQ_INT(f.npolls, 2);
            CHECK_EQ_INT(f.polls[1], 0);
            /* a timeout is not fatal: the next frame comes */
            CHECK_EQ_INT(cam.streaming, 1);
            read_and_check(&cam, 2000, "after a timeout");
            ia_v4l2_close(&cam);
            fk_check_clean(&f, "timeout");
        }
        /* nothing at all: the plain timeout */
        {
            open_ok(&f, &os, &cam, mplane);
            fk_script(&f, NULL, 0);
            st = ia_v4l2_read(&cam, frame_buf, cam.width, 150, err, sizeof err);
            CHECK_EQ_INT(st, IA_ERR_IO);
            CHECK_MSG(strcmp(err, "/dev/video0: no frame within 150 ms") == 0, "message: %s",
                      err);
            CHECK_EQ_INT(f.polls[0], 150);
            ia_v4l2_close(&cam);
            fk_check_clean(&f, "no frames");
        }
        /* EAGAIN from DQBUF: polled again */
        {
            static const fake_ev ev[] = {{EV_EAGAIN, 0}, {EV_EAGAIN, 0}, {EV_FRAME, 0}};
            open_ok(&f, &os, &cam, mplane);
            fk_script(&f, ev, 3);
            read_and_check(&cam, 1000, "EAGAIN");
            CHECK_EQ_INT(f.npolls, 3);
            CHECK_EQ_INT(cam.dropped, 0);
            ia_v4l2_close(&cam);
            fk_check_clean(&f, "EAGAIN");
        }
        /* error-flagged and short buffers: requeued and skipped */
        {
            static const fake_ev ev[] = {{EV_ERRFLAG, 0}, {EV_SHORT, 0}, {EV_ERRFLAG, 0},
                                         {EV_FRAME, 0}, {EV_ERRFLAG, 0}, {EV_FRAME, 0}};
            open_ok(&f, &os, &cam, mplane);
            fk_script(&f, ev, 6);
            read_and_check(&cam, 1000, "error flag");
            CHECK_EQ_INT(cam.sequence, 3);
            CHECK_EQ_INT(cam.dropped, 3);
            CHECK_EQ_INT(f.qn, IA_V4L2_WANT_BUFFERS); /* all requeued */
            read_and_check(&cam, 1000, "error flag 2");
            CHECK_EQ_INT(cam.sequence, 5);
            CHECK_EQ_INT(cam.dropped, 4);
            CHECK_EQ_INT(cam.frames, 2);
            CHECK_EQ_INT(f.qn, IA_V4L2_WANT_BUFFERS);
            ia_v4l2_close(&cam);
            fk_check_clean(&f, "error flag");
        }
        /* the device lost, six ways: fatal, stopped and unmapped at once */
        {
            static const struct {
                int kind;
                const char *msg;
            } lost[] = {
                {EV_ENODEV, "/dev/video0: device lost while streaming"},
                {EV_EIO, "/dev/video0: device lost while streaming"},
                {EV_POLLERR, "/dev/video0: device lost while streaming"},
                {EV_POLLHUP, "/dev/video0: device lost while streaming"},
                {EV_FRAME_LOST, "/dev/video0: device lost while streaming"},
                {EV_DQ_EINVAL, "/dev/video0: VIDIOC_DQBUF failed: Invalid argument"},
                {EV_POLL_ENOMEM, "/dev/video0: poll failed: Cannot allocate memory"},
            };
            size_t k;
            for (k = 0; k < sizeof lost / sizeof lost[0]; k++) {
                fake_ev ev[2];
                char what[64];
                ev[0].kind = EV_FRAME;
                ev[0].ms = 0;
                ev[1].kind = lost[k].kind;
                ev[1].ms = 0;
                snprintf(what, sizeof what, "lost %d (%s)", lost[k].kind, mplane ? "mplane" : "single");
                open_ok(&f, &os, &cam, mplane);
                fk_script(&f, ev, 2);
                read_and_check(&cam, 1000, what);
                st = ia_v4l2_read(&cam, frame_buf, cam.width, 1000, err, sizeof err);
                CHECK_EQ_INT(st, IA_ERR_IO);
                CHECK_MSG(strcmp(err, lost[k].msg) == 0, "%s: message \"%s\"", what, err);
                /* stopped, unmapped and closed before close is called */
                CHECK_EQ_INT(cam.fd, -1);
                CHECK_EQ_INT(cam.streaming, 0);
                CHECK_MSG(f.streamoffs == 1 || f.lost, "%s: no STREAMOFF", what);
                CHECK_EQ_INT(f.closes, 1);
                CHECK_EQ_INT(f.munmaps, f.mmaps);
                /* later reads: the same status, no OS call */
                f.npolls = 0;
                st = ia_v4l2_read(&cam, frame_buf, cam.width, 1000, err, sizeof err);
                CHECK_EQ_INT(st, IA_ERR_IO);
                CHECK_MSG(strcmp(err, "/dev/video0: stopped after an earlier error") == 0,
                          "%s: %s", what, err);
                CHECK_EQ_INT(f.npolls, 0);
                ia_v4l2_close(&cam);
                ia_v4l2_close(&cam);
                fk_check_clean(&f, what);
            }
        }
        /* many buffers: 12 granted, 8 mapped, all 12 freed */
        {
            fk_init(&f, "/dev/video0");
            if (mplane) f.caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
            f.grant = 12;
            os = fk_os(&f);
            st = ia_v4l2_open(&cam, "/dev/video0", 0, 0, &os, err, sizeof err);
            CHECK_MSG(st == IA_OK, "12 buffers: %s", err);
            CHECK_EQ_INT(cam.nbuffers, IA_V4L2_MAX_BUFFERS);
            CHECK_EQ_INT(cam.driver_buffers, 12);
            CHECK_EQ_INT(f.mmaps, IA_V4L2_MAX_BUFFERS);
            {
                static const fake_ev ev[] = {{EV_FRAME, 0}, {EV_FRAME, 0}};
                fk_script(&f, ev, 2);
                read_and_check(&cam, 100, "12 buffers");
                read_and_check(&cam, 100, "12 buffers");
            }
            ia_v4l2_close(&cam);
            fk_check_clean(&f, "12 buffers");
        }
        /* no timeout (-1): poll without limit */
        {
            static const fake_ev ev[] = {{EV_EINTR, 5}, {EV_FRAME, 0}};
            open_ok(&f, &os, &cam, mplane);
            fk_script(&f, ev, 2);
            read_and_check(&cam, -1, "no timeout");
            CHECK_EQ_INT(f.polls[0], -1);
            CHECK_EQ_INT(f.polls[1], -1);
            ia_v4l2_close(&cam);
            fk_check_clean(&f, "no timeout");
        }
    }
}

/* ---- arguments ---------------------------------------------------------------- */

static void test_args(void)
{
    fake f;
    ia_os os;
    ia_v4l2 cam, zero;
    char err[IA_ERRMSG];
    ia_status st;

    fk_init(&f, "/dev/video0");
    os = fk_os(&f);
    CHECK_EQ_INT(ia_v4l2_open(NULL, "/dev/video0", 0, 0, &os, err, sizeof err), IA_ERR_ARG);
    CHECK_EQ_INT(ia_v4l2_open(&cam, NULL, 0, 0, &os, err, sizeof err), IA_ERR_ARG);
    CHECK_EQ_INT(cam.fd, -1);
    CHECK_EQ_INT(ia_v4l2_open(&cam, "/dev/video0", -1, 0, &os, err, sizeof err), IA_ERR_ARG);
    CHECK_MSG(starts_with(err, "/dev/video0: requested size -1x0"), "message: %s", err);
    CHECK_EQ_INT(f.opens, 0);
    CHECK_EQ_INT(ia_v4l2_read(NULL, frame_buf, 10, 10, err, sizeof err), IA_ERR_ARG);
    ia_v4l2_close(NULL);

    /* a zeroed struct: close does nothing (fd 0 is not ours), read refuses */
    memset(&zero, 0, sizeof zero);
    ia_v4l2_close(&zero);
    CHECK_EQ_INT(ia_v4l2_read(&zero, frame_buf, 10, 10, err, sizeof err), IA_ERR_ARG);

    /* luma NULL or too narrow: refused without touching the device */
    open_ok(&f, &os, &cam, 0);
    st = ia_v4l2_read(&cam, NULL, cam.width, 10, err, sizeof err);
    CHECK_EQ_INT(st, IA_ERR_ARG);
    st = ia_v4l2_read(&cam, frame_buf, cam.width - 1, 10, err, sizeof err);
    CHECK_EQ_INT(st, IA_ERR_ARG);
    CHECK_MSG(strstr(err, "too narrow") != NULL, "message: %s", err);
    CHECK_EQ_INT(f.npolls, 0);
    CHECK_EQ_INT(cam.streaming, 1);
    /* err may be NULL */
    {
        static const fake_ev ev[] = {{EV_FRAME, 0}};
        fk_script(&f, ev, 1);
        CHECK_EQ_INT(ia_v4l2_read(&cam, frame_buf, cam.width, 10, NULL, 0), IA_OK);
    }
    ia_v4l2_close(&cam);
    fk_check_clean(&f, "args");

    /* a long device name is kept whole enough to show both ends */
    {
        char longname[400];
        memset(longname, 'v', sizeof longname - 1);
        longname[sizeof longname - 1] = 0;
        memcpy(longname, "/dev/", 5);
        fk_init(&f, "/dev/video0");
        os = fk_os(&f);
        st = ia_v4l2_open(&cam, longname, 0, 0, &os, err, sizeof err);
        CHECK_EQ_INT(st, IA_ERR_IO);
        CHECK_MSG(starts_with(err, "/dev/vvv") && strstr(err, "...") &&
                      strstr(err, ": no such device"),
                  "message: %s", err);
    }
}

#endif /* __linux__ */

static void test_fourcc(void)
{
    char buf[5];
    CHECK(strcmp(ia_v4l2_fourcc_str(IA_V4L2_FOURCC('G', 'R', 'E', 'Y'), buf), "GREY") == 0);
    CHECK(strcmp(ia_v4l2_fourcc_str(IA_V4L2_FOURCC('Y', 'U', '1', '2'), buf), "YU12") == 0);
    CHECK(strcmp(ia_v4l2_fourcc_str(0x31000000u | 'A' | ('\n' << 8) | ('B' << 16), buf), "A?B1") ==
          0);
    CHECK(strcmp(ia_v4l2_fourcc_str(0x80000000u | IA_V4L2_FOURCC('Y', 'U', 'Y', 0), buf),
                 "YUY?") == 0);
    CHECK(ia_v4l2_format_usable(IA_V4L2_FOURCC('N', 'V', '1', '2')));
    CHECK(ia_v4l2_format_usable(IA_V4L2_FOURCC('U', 'Y', 'V', 'Y')));
    CHECK(!ia_v4l2_format_usable(IA_V4L2_FOURCC('R', 'G', 'B', '3')));
    CHECK(!ia_v4l2_format_usable(IA_V4L2_FOURCC('M', 'J', 'P', 'G')));
    CHECK(!ia_v4l2_format_usable(0));
#if !defined(__linux__)
    {
        ia_v4l2 cam;
        char err[IA_ERRMSG];
        uint8_t luma[4];
        CHECK_EQ_INT(ia_v4l2_open(&cam, "/dev/video0", 0, 0, NULL, err, sizeof err),
                     IA_ERR_UNSUPPORTED);
        CHECK(strcmp(err, "/dev/video0: V4L2 is not available on this platform") == 0);
        CHECK_EQ_INT(ia_v4l2_read(&cam, luma, 4, 10, err, sizeof err), IA_ERR_UNSUPPORTED);
        ia_v4l2_close(&cam);
        ia_v4l2_close(&cam);
    }
#endif
}

int main(int argc, char **argv)
{
    int i;
    for (i = 1; i < argc; i++)
        if (strcmp(argv[i], "--device") == 0 && i + 1 < argc) {
            const char *dev = argv[++i];
            int frames = 10, w = 0, h = 0, j;
            for (j = 1; j < argc; j++) {
                if (strcmp(argv[j], "--frames") == 0 && j + 1 < argc) frames = atoi(argv[++j]);
                else if (strcmp(argv[j], "--size") == 0 && j + 1 < argc &&
                         sscanf(argv[++j], "%dx%d", &w, &h) != 2) {
                    fprintf(stderr, "test_v4l2: --size WxH\n");
                    return 2;
                }
            }
            return device_mode(dev, frames < 0 ? 0 : frames, w, h);
        }
    TEST_BEGIN("test_v4l2");
    test_fourcc();
#if defined(__linux__)
    test_formats();
    test_preference();
    test_open_failures();
    test_read();
    test_args();
#endif
    return TEST_END();
}
