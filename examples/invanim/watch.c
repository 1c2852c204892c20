/*
 * invanim watch --source SRC --model MODEL [--grammar G.pcfg ...] [--alarm A]
 *               [--roi x,y,w,h] [--picture OUT.ppm] [--frames N] [--timeout MS]
 *
 * The live pipeline: frames from a Y4M file, a V4L2 device or libcamera;
 * per frame the core's ia_watch (a sparse LK grid over the region, a motion
 * descriptor per cell, actions cut by motion energy and recognised on the
 * model's KL axes); with grammars, each recognised action is a lattice
 * segment for the online Earley-Stolcke parsers, and a grammar whose
 * sentence is complete and most probable is the event.  Each event raises
 * the alarm: a line on stdout, or a GPIO line.  Also cli_flow_path, the
 * descriptor path of a training clip, for invanim learn.
 */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "ia_gpio.h"
#include "ia_libcamera.h"
#include "ia_pnm.h"
#include "ia_v4l2.h"
#include "ia_y4m.h"

static const char watch_help[] =
    "usage: invanim watch --source file:CLIP.y4m|v4l2:/dev/videoN|libcamera[:ID]\n"
    "                     --model MODEL [--grammar G.pcfg ...]\n"
    "                     [--alarm stdout|gpio:CHIP:LINE[:pulse=MS|:latch][:active-low][:uapi]]\n"
    "                     [--roi x,y,w,h] [--picture OUT.ppm] [--frames N] [--timeout MS]\n"
    "                     [--size WxH] [--record OUT.y4m] [--check M2] [--quiet] [--verbose]\n"
    "\n"
    "Watch a video for the actions of a flow model (invanim learn on .y4m clips).\n"
    "Per frame: sparse LK on a grid in the region of interest, a motion\n"
    "descriptor per cell; motion energy cuts actions, each recognised on the\n"
    "model's eigenplane when it ends (the model's `hold` quiet frames later).\n"
    "With grammars, recognised actions feed the online parsers, and a grammar\n"
    "whose sentence is complete and has posterior 0.9 or more is the event.\n"
    "\n"
    "  --source S      file:CLIP.y4m (file:- is standard input), v4l2:/dev/videoN,\n"
    "                  libcamera (the first camera) or libcamera:ID\n"
    "  --model M       an invanim-model 1 file of kind flow\n"
    "  --grammar G     a PCFG (NLTK syntax) over the model's labels; repeatable\n"
    "  --alarm A       stdout (default): an `alarm` line; gpio:CHIP:LINE: drive the\n"
    "                  line (pulse of 100 ms by default, :pulse=MS, :latch until\n"
    "                  exit, :active-low; :uapi the kernel's GPIO character device\n"
    "                  directly even in a build with libgpiod)\n"
    "  --roi x,y,w,h   the region watched (default: the whole frame)\n"
    "  --picture P     write a PPM of the first six events: each one's fastest\n"
    "                  frame, its tracked points (green), their flow (red, 4x),\n"
    "                  the region (blue) and the recognised action\n"
    "  --frames N      stop after N frames\n"
    "  --timeout MS    cameras: give up when no frame comes within MS (2000)\n"
    "  --size WxH      cameras: the frame size asked for (default 320x240)\n"
    "  --record OUT    also write the frames read to OUT.y4m (mono; renamed into\n"
    "                  place at the end): footage of your camera to learn from\n"
    "  --check M2      a second flow model of the same descriptor and classes\n"
    "                  (say learned with more --axes and --reject margin:1): a\n"
    "                  match stands only when M2 scores it, for its class, within\n"
    "                  M2's rejection\n"
    "  --quiet         no header line\n"
    "  --verbose       a `try` line for every recognition tried (matched or not):\n"
    "                  try frame=F start=S end=E nearest=LABEL score=X relative=R\n"
    "                  [box=x,y,w,h] (a model with --box: the action's motion box)\n"
    "\n";
/* (C99 caps a string literal at 4095 bytes: the help comes in two) */
static const char watch_help2[] =
    "Lines on stdout (fields in this order; more may be added at the end):\n"
    "  watch source=S size=WxH fps=F roi=x,y,w,h classes=N grammars=N alarm=A\n"
    "  event frame=F time=T action=LABEL start=S end=E score=X latency=L\n"
    "  event frame=F time=T grammar=NAME posterior=P latency=L   (with grammars)\n"
    "  alarm frame=F time=T action=LABEL output=stdout|gpio\n"
    "  summary frames=N seconds=S fps=F events=E alarms=A dropped=D latency_max=L\n"
    "          latency_ms_max=M maxrss_kb=K actions=C grammar_events=G\n"
    "F: the frame (0-based); T: its time in seconds (frame / fps); L: frames from\n"
    "the frame that completed the action to the alarm; M: the same in wall-clock\n"
    "milliseconds.  E: every event line (C action events plus G grammar events).\n"
    "D: stretches of motion that matched no action and were let go (after the\n"
    "model's rest of quiet frames, or longer than the watch holds); not frames\n"
    "lost (a file loses none; a camera's driver drops frames of its own).  A\n"
    "grammar whose words are none of the model's labels is an error (it could\n"
    "never fire); some words that are not labels, a warning.  A model's region\n"
    "learned on frames of another size is scaled to the source's (a note says\n"
    "so); of another shape, an error asking for --roi.  SIGINT, SIGTERM, SIGHUP and SIGQUIT stop the watch cleanly,\n"
    "from any source (a pipe too): the summary line, exit 0, --record commits\n"
    "what it has, the GPIO line is left inactive and released.  When the source\n"
    "ends, a GPIO pulse still running is finished first.\n"
    "\n"
    "Exit status: 0 ok (end of the file, --frames reached, or a signal), 1 bad\n"
    "input or a device error, 2 bad usage.\n";

/* ---- sources --------------------------------------------------------- */
typedef struct source {
    int kind; /* 0 file, 1 v4l2, 2 libcamera */
    ia_y4m_reader y4m;
    ia_v4l2 v4l2;
    ia_libcamera *cam;
    int width, height;
    double fps;
    int timeout_ms;
    char name[256];
} source;

static int source_open(const char *spec, int want_w, int want_h, int timeout_ms, source *s)
{
    char err[IA_ERRMSG];
    memset(s, 0, sizeof *s);
    s->timeout_ms = timeout_ms;
    snprintf(s->name, sizeof s->name, "%s", spec);
    if (!strncmp(spec, "file:", 5)) {
        if (ia_y4m_open(&s->y4m, spec + 5, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            return 0;
        }
        s->width = s->y4m.width;
        s->height = s->y4m.height;
        s->fps = s->y4m.fps_den > 0 ? (double)s->y4m.fps_num / s->y4m.fps_den : 25;
        return 1;
    }
    if (!strncmp(spec, "v4l2:", 5)) {
        s->kind = 1;
        if (ia_v4l2_open(&s->v4l2, spec + 5, want_w, want_h, NULL, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            return 0;
        }
        s->width = s->v4l2.width;
        s->height = s->v4l2.height;
        s->fps = 0;
        return 1;
    }
    if (!strcmp(spec, "libcamera") || !strncmp(spec, "libcamera:", 10)) {
        s->kind = 2;
        if (ia_libcamera_open(&s->cam, spec[9] ? spec + 10 : NULL, want_w, want_h, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            return 0;
        }
        s->width = ia_libcamera_width(s->cam);
        s->height = ia_libcamera_height(s->cam);
        s->fps = 0;
        return 1;
    }
    fprintf(stderr, "invanim watch: --source %s: expected file:CLIP.y4m, v4l2:/dev/videoN or libcamera[:ID]\n", spec);
    return -1;
}

static int stopping(void);

/* 1 a frame, 0 the end, -1 an error (printed), -2 a read cut short by a
 * stop (SIGINT/SIGTERM: a blocked read returns EINTR; not an error). */
static int source_read(source *s, uint8_t *luma)
{
    char err[IA_ERRMSG];
    ia_status st;
    if (s->kind == 0) st = ia_y4m_read_frame(&s->y4m, luma, s->width, NULL, err, sizeof err);
    else if (s->kind == 1) st = ia_v4l2_read(&s->v4l2, luma, s->width, s->timeout_ms, err, sizeof err);
    else st = ia_libcamera_read(s->cam, luma, s->width, s->timeout_ms, err, sizeof err);
    if (st == IA_ERR_EOF) return 0;
    if (st != IA_OK) {
        if (stopping()) return -2;
        fprintf(stderr, "invanim watch: %s\n", err);
        return -1;
    }
    return 1;
}

static void source_close(source *s)
{
    if (s->kind == 0) ia_y4m_close(&s->y4m);
    else if (s->kind == 1) ia_v4l2_close(&s->v4l2);
    else ia_libcamera_close(s->cam);
    s->cam = NULL;
}

/* ---- the model's region on the source's frames (cli.h) ---------------- */
int cli_model_roi(const char *sub, const char *mpath, const ia_flow_params *f, const char *src, int w, int h, int *roi)
{
    const int *rf = f->roi_frame;
    int k;
    if (f->roi[2] <= 0) { /* none: the whole frame */
        roi[0] = roi[1] = 0;
        roi[2] = w;
        roi[3] = h;
        return 1;
    }
    memcpy(roi, f->roi, 4 * sizeof *roi);
    if (rf[0] > 0 && (rf[0] != w || rf[1] != h)) {
        /* a region learned on other frames: the same part of the frame */
        if ((long)rf[0] * h != (long)rf[1] * w) {
            fprintf(stderr, "invanim %s: %s: the model's region %d,%d,%d,%d was learned on %dx%d frames; %s's "
                            "are %dx%d, another shape: give --roi x,y,w,h for them\n",
                    sub, mpath, roi[0], roi[1], roi[2], roi[3], rf[0], rf[1], src, w, h);
            return 0;
        }
        for (k = 0; k < 4; k++) {
            long full = k % 2 ? h : w, was = k % 2 ? rf[1] : rf[0];
            roi[k] = (int)(((long)f->roi[k] * full + was / 2) / was);
        }
        if (roi[2] < 16) roi[2] = 16;
        if (roi[3] < 16) roi[3] = 16;
        if (roi[0] + roi[2] > w) roi[0] = w - roi[2];
        if (roi[1] + roi[3] > h) roi[1] = h - roi[3];
        fprintf(stderr, "invanim %s: note: the model's region %d,%d,%d,%d was learned on %dx%d frames; scaled to "
                        "%d,%d,%d,%d for %s's %dx%d\n",
                sub, f->roi[0], f->roi[1], f->roi[2], f->roi[3], rf[0], rf[1], roi[0], roi[1], roi[2], roi[3], src, w, h);
    } else if (rf[0] == 0 && (f->roi[0] + f->roi[2] < w / 2 || f->roi[1] + f->roi[3] < h / 2)) {
        fprintf(stderr, "invanim %s: warning: %s has no frame size for its region %d,%d,%d,%d (an older model), "
                        "which covers only the top-left part of %s's %dx%d frames: give --roi if it was learned "
                        "on smaller frames\n",
                sub, mpath, roi[0], roi[1], roi[2], roi[3], src, w, h);
    }
    return 1;
}

/* ---- the descriptor path of a training clip (invanim learn) ------------ */
/* The clip's segments (ia_watch without a model): all of them (*nseg rows
 * counts in *lens, the rows one after another), cut where watch tries
 * them (hold quiet frames), or (lens NULL) the longest, its box in
 * box[0..1]; box mode then cuts at pauses of twice the model's max_rest
 * only (a clip of one action from rest to rest). */
static int flow_scan(const char *sub, const char *path, const ia_flow_params *fp, const int *roi, ia_fix **rows, int *n,
                     int *dim, ia_fix *box, int **lens, int *nseg)
{
    ia_y4m_reader r;
    char err[IA_ERRMSG];
    uint8_t *luma = NULL;
    void *work = NULL;
    size_t bytes;
    static ia_watch w;
    ia_watch_event ev;
    ia_image img;
    ia_flow_params lp;
    int best = 0, rc = 0, got, cap = 0;
    *rows = NULL;
    *n = 0;
    if (lens) { *lens = NULL; *nseg = 0; }
    if (ia_y4m_open(&r, path, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim %s: %s\n", sub, err);
        return 0;
    }
    if (roi && roi[2] && (roi[0] + roi[2] > r.width || roi[1] + roi[3] > r.height)) {
        fprintf(stderr, "invanim %s: %s: the region %d,%d,%d,%d is outside its %dx%d frames\n", sub, path, roi[0], roi[1],
                roi[2], roi[3], r.width, r.height);
        ia_y4m_close(&r);
        return 0;
    }
    bytes = ia_watch_work_bytes(roi && roi[2] ? roi[2] : r.width, roi && roi[2] ? roi[3] : r.height, fp);
    luma = (uint8_t *)malloc((size_t)r.width * (size_t)r.height);
    work = malloc(bytes);
    if (!luma || !work) { fprintf(stderr, "invanim %s: out of memory\n", sub); goto out; }
    lp = *fp;
    if (lens) lp.max_rest = lp.hold; /* every stretch watch would try */
    else if (fp->box)
        lp.max_rest = 2 * fp->max_rest < INVANIM_WATCH_MAX_FRAMES / 2 ? 2 * fp->max_rest : INVANIM_WATCH_MAX_FRAMES / 2;
    fp = &lp;
    if (ia_watch_init(&w, fp, NULL, r.width, r.height, roi ? roi[0] : 0, roi ? roi[1] : 0, roi ? roi[2] : 0,
                      roi ? roi[3] : 0, work, bytes) != IA_OK) {
        fprintf(stderr, "invanim %s: %s: frames of %dx%d are too small to watch\n", sub, path, r.width, r.height);
        goto out;
    }
    *dim = w.dim;
    img.data = luma;
    img.width = r.width;
    img.height = r.height;
    img.stride = r.width;
    for (;;) {
        ia_status st = ia_y4m_read_frame(&r, luma, r.width, NULL, err, sizeof err);
        if (st == IA_ERR_EOF) break;
        if (st != IA_OK) { fprintf(stderr, "invanim %s: %s\n", sub, err); goto out; }
        if (ia_watch_frame(&w, &img, &ev) != IA_OK) { fprintf(stderr, "invanim %s: %s: watching failed\n", sub, path); goto out; }
        got = ev.kind == IA_WATCH_SEGMENT;
        if (!got) continue;
    take:
        if (lens || ev.end - ev.start + 1 > best) { /* every segment, or the longest */
            int k, stride, i, at = lens ? *n : 0;
            const ia_fix *p = ia_watch_path(&w, &k, &stride);
            ia_fix *nr = (ia_fix *)realloc(*rows, sizeof(ia_fix) * (size_t)(at + k) * (size_t)w.dim);
            if (!nr) { fprintf(stderr, "invanim %s: out of memory\n", sub); goto out; }
            *rows = nr;
            for (i = 0; i < k; i++) memcpy(nr + (size_t)(at + i) * w.dim, p + (size_t)i * stride, sizeof(ia_fix) * (size_t)w.dim);
            *n = at + k;
            best = ev.end - ev.start + 1;
            if (box) { box[0] = ia_watch_box_aspect(&w); box[1] = ia_watch_box_height(&w); }
            if (lens) {
                if (*nseg == cap) {
                    int *nl = (int *)realloc(*lens, sizeof(int) * (size_t)(cap = cap ? 2 * cap : 16));
                    if (!nl) { fprintf(stderr, "invanim %s: out of memory\n", sub); goto out; }
                    *lens = nl;
                }
                (*lens)[(*nseg)++] = k;
            }
        }
        if (got == 2) break;
    }
    ia_watch_flush(&w, &ev);
    if (ev.kind == IA_WATCH_SEGMENT) { got = 2; goto take; }
    if (!*n) {
        fprintf(stderr, "invanim %s: %s: no motion found (no stretch of %d or more frames above the motion threshold)\n",
                sub, path, w.p.min_frames);
        goto out;
    }
    rc = 1;
out:
    if (!rc) {
        free(*rows); *rows = NULL; *n = 0;
        if (lens) { free(*lens); *lens = NULL; *nseg = 0; }
    }
    free(luma);
    free(work);
    ia_y4m_close(&r);
    return rc;
}

int cli_flow_path(const char *sub, const char *path, const ia_flow_params *fp, const int *roi, ia_fix **rows, int *n,
                  int *dim, ia_fix *box)
{
    return flow_scan(sub, path, fp, roi, rows, n, dim, box, NULL, NULL);
}

int cli_flow_segments(const char *sub, const char *path, const ia_flow_params *fp, const int *roi, ia_fix **rows,
                      int **lens, int *nseg, int *dim)
{
    int n;
    return flow_scan(sub, path, fp, roi, rows, &n, dim, NULL, lens, nseg);
}

/* ---- the picture: frames of the events, points, flow and labels -------- */
/* 5x7 glyphs, columns as bits (LSB on top), for ' ' .. 'z'. */
static const unsigned char font5x7[][5] = {
    {0, 0, 0, 0, 0}, {0, 0, 95, 0, 0}, {0, 7, 0, 7, 0}, {20, 127, 20, 127, 20}, {36, 42, 127, 42, 18},
    {35, 19, 8, 100, 98}, {54, 73, 85, 34, 80}, {0, 5, 3, 0, 0}, {0, 28, 34, 65, 0}, {0, 65, 34, 28, 0},
    {20, 8, 62, 8, 20}, {8, 8, 62, 8, 8}, {0, 80, 48, 0, 0}, {8, 8, 8, 8, 8}, {0, 96, 96, 0, 0},
    {32, 16, 8, 4, 2}, {62, 81, 73, 69, 62}, {0, 66, 127, 64, 0}, {66, 97, 81, 73, 70}, {33, 65, 69, 75, 49},
    {24, 20, 18, 127, 16}, {39, 69, 69, 69, 57}, {60, 74, 73, 73, 48}, {1, 113, 9, 5, 3}, {54, 73, 73, 73, 54},
    {6, 73, 73, 41, 30}, {0, 54, 54, 0, 0}, {0, 86, 54, 0, 0}, {8, 20, 34, 65, 0}, {20, 20, 20, 20, 20},
    {0, 65, 34, 20, 8}, {2, 1, 81, 9, 6}, {50, 73, 121, 65, 62}, {126, 17, 17, 17, 126}, {127, 73, 73, 73, 54},
    {62, 65, 65, 65, 34}, {127, 65, 65, 34, 28}, {127, 73, 73, 73, 65}, {127, 9, 9, 9, 1}, {62, 65, 73, 73, 122},
    {127, 8, 8, 8, 127}, {0, 65, 127, 65, 0}, {32, 64, 65, 63, 1}, {127, 8, 20, 34, 65}, {127, 64, 64, 64, 64},
    {127, 2, 12, 2, 127}, {127, 4, 8, 16, 127}, {62, 65, 65, 65, 62}, {127, 9, 9, 9, 6}, {62, 65, 81, 33, 94},
    {127, 9, 25, 41, 70}, {70, 73, 73, 73, 49}, {1, 1, 127, 1, 1}, {63, 64, 64, 64, 63}, {31, 32, 64, 32, 31},
    {63, 64, 56, 64, 63}, {99, 20, 8, 20, 99}, {7, 8, 112, 8, 7}, {97, 81, 73, 69, 67}, {0, 127, 65, 65, 0},
    {2, 4, 8, 16, 32}, {0, 65, 65, 127, 0}, {4, 2, 1, 2, 4}, {64, 64, 64, 64, 64}, {0, 1, 2, 4, 0},
    {32, 84, 84, 84, 120}, {127, 72, 68, 68, 56}, {56, 68, 68, 68, 32}, {56, 68, 68, 72, 127}, {56, 84, 84, 84, 24},
    {8, 126, 9, 1, 2}, {12, 82, 82, 82, 62}, {127, 8, 4, 4, 120}, {0, 68, 125, 64, 0}, {32, 64, 68, 61, 0},
    {127, 16, 40, 68, 0}, {0, 65, 127, 64, 0}, {124, 4, 24, 4, 120}, {124, 8, 4, 4, 120}, {56, 68, 68, 68, 56},
    {124, 20, 20, 20, 8}, {8, 20, 20, 24, 124}, {124, 8, 4, 4, 8}, {72, 84, 84, 84, 32}, {4, 63, 68, 64, 32},
    {60, 64, 64, 32, 124}, {28, 32, 64, 32, 28}, {60, 64, 48, 64, 60}, {68, 40, 16, 40, 68}, {12, 80, 80, 80, 60},
    {68, 100, 84, 76, 68}};

#define PIC_COLS 3
#define PIC_ROWS 2
typedef struct picture {
    int w, h, n, cap;
    uint8_t *rgb; /* PIC_COLS x PIC_ROWS panels of w x h */
} picture;

static void put_px(picture *p, int x, int y, int r, int g, int b)
{
    uint8_t *q;
    if (x < 0 || y < 0 || x >= p->w * PIC_COLS || y >= p->h * PIC_ROWS) return;
    q = p->rgb + ((size_t)y * (size_t)(p->w * PIC_COLS) + (size_t)x) * 3;
    q[0] = (uint8_t)r; q[1] = (uint8_t)g; q[2] = (uint8_t)b;
}

static void draw_text(picture *p, int x, int y, const char *s, int scale)
{
    for (; *s; s++, x += 6 * scale) {
        int c = (unsigned char)*s, i, j, a, b;
        if (c < 32 || c > 'z') c = '?';
        for (i = 0; i < 5; i++)
            for (j = 0; j < 7; j++)
                if (font5x7[c - 32][i] >> j & 1)
                    for (a = 0; a < scale; a++)
                        for (b = 0; b < scale; b++) put_px(p, x + i * scale + a, y + j * scale + b, 255, 230, 40);
    }
}

static void draw_line(picture *p, double x0, double y0, double x1, double y1, int r, int g, int b)
{
    int k, n = (int)(fmax(fabs(x1 - x0), fabs(y1 - y0)) + 1);
    for (k = 0; k <= n; k++) {
        double t = (double)k / n;
        put_px(p, (int)lround(x0 + (x1 - x0) * t), (int)lround(y0 + (y1 - y0) * t), r, g, b);
    }
}

/* The peak-energy frame of the open action, with its points and flow. */
typedef struct snapshot {
    uint8_t *luma;
    ia_fix energy;
    int frame, npts;
    ia_point from[INVANIM_WATCH_MAX_POINTS], to[INVANIM_WATCH_MAX_POINTS];
    uint8_t ok[INVANIM_WATCH_MAX_POINTS];
} snapshot;

static void picture_add(picture *p, const snapshot *s, const ia_watch *w, const char *label, int frame)
{
    int x, y, i, ox, oy, x0r, y0r, x1r, y1r;
    char txt[96];
    if (p->n >= p->cap) return;
    ox = (p->n % PIC_COLS) * p->w;
    oy = (p->n / PIC_COLS) * p->h;
    for (y = 0; y < p->h; y++)
        for (x = 0; x < p->w; x++) {
            int g = s->luma[(size_t)y * p->w + x];
            put_px(p, ox + x, oy + y, g, g, g);
        }
    x0r = ox + w->rx; y0r = oy + w->ry; x1r = x0r + w->rw - 1; y1r = y0r + w->rh - 1;
    draw_line(p, x0r, y0r, x1r, y0r, 80, 160, 255);
    draw_line(p, x0r, y1r, x1r, y1r, 80, 160, 255);
    draw_line(p, x0r, y0r, x0r, y1r, 80, 160, 255);
    draw_line(p, x1r, y0r, x1r, y1r, 80, 160, 255);
    for (i = 0; i < s->npts; i++) {
        double x0 = x0r + ia_fix_to_double(s->from[i].x), y0 = y0r + ia_fix_to_double(s->from[i].y);
        double x1 = x0r + ia_fix_to_double(s->to[i].x), y1 = y0r + ia_fix_to_double(s->to[i].y);
        if (!s->ok[i]) { put_px(p, (int)x0, (int)y0, 255, 40, 40); continue; }
        draw_line(p, x0, y0, x0 + 4 * (x1 - x0), y0 + 4 * (y1 - y0), 255, 60, 60);
        put_px(p, (int)lround(x0), (int)lround(y0), 40, 255, 40);
        put_px(p, (int)lround(x0) + 1, (int)lround(y0), 40, 255, 40);
        put_px(p, (int)lround(x0), (int)lround(y0) + 1, 40, 255, 40);
        put_px(p, (int)lround(x0) + 1, (int)lround(y0) + 1, 40, 255, 40);
    }
    draw_text(p, ox + 4, oy + 4, label, 2);
    snprintf(txt, sizeof txt, "frame %d (fastest %d)", frame, s->frame);
    draw_text(p, ox + 4, oy + p->h - 12, txt, 1);
    p->n++;
}

/* ---- the watch --------------------------------------------------------- */
static volatile sig_atomic_t stop_flag;
static void on_signal(int sig)
{
    (void)sig;
    stop_flag = 1;
}

/* SIGINT/SIGTERM: no SA_RESTART, so a read blocked on a pipe returns
 * (EINTR) and the loop stops; SA_RESETHAND, so a second signal ends the
 * process as the GPIO port's handler does.  A signal the process was
 * started ignoring stays ignored. */
static void stop_on_signals(int gpio)
{
    static const int sigs[] = {SIGQUIT, SIGINT, SIGTERM, SIGHUP};
    struct sigaction sa, old;
    size_t i;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    for (i = 0; i < (gpio ? 1 : sizeof sigs / sizeof sigs[0]); i++) {
        if (sigaction(sigs[i], NULL, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        sigaction(sigs[i], &sa, NULL);
    }
}

/* A stop asked for by a signal (ours, or the GPIO port's handler). */
static int stopping(void)
{
    return stop_flag || ia_gpio_stop_requested();
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

#define MAX_GRAMMARS 16
#define STAMPS 1024 /* arrival times of the newest frames (ring) */

typedef struct alarm_out {
    int gpio;
    ia_gpio_alarm line;
    int alarms;
} alarm_out;

static int raise_alarm(alarm_out *a, int frame, double t, const char *label)
{
    a->alarms++;
    if (a->gpio) {
        char err[IA_ERRMSG];
        if (ia_gpio_raise(&a->line, (long long)now_ms(), err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            return 0;
        }
    }
    printf("alarm frame=%d time=%.3f action=%s output=%s\n", frame, t, label, a->gpio ? "gpio" : "stdout");
    fflush(stdout);
    return 1;
}

/* A grammar's words (terminals) against the model's labels: none of them
 * a label is an error (the grammar could never complete a sentence); some
 * not labels is a warning naming them. */
static int grammar_words_ok(const char *gpath, const ia_pcfg *g, const char *mpath, const ia_rec_model *m)
{
    char missing[512], labels[512];
    size_t ml = 0, ll = 0;
    int sym, c, nterm = 0, nknown = 0;
    missing[0] = labels[0] = 0;
    for (c = 0; c < m->nclass; c++)
        if (ll < sizeof labels - 1)
            ll += (size_t)snprintf(labels + ll, sizeof labels - ll, "%s%s", c ? " " : "", m->label[c]);
    for (sym = 0; sym < g->nsym; sym++) {
        const char *name;
        if (!g->is_term[sym]) continue;
        name = ia_pcfg_symbol_name(g, sym);
        nterm++;
        for (c = 0; c < m->nclass && strcmp(m->label[c], name); c++) continue;
        if (c < m->nclass) nknown++;
        else if (ml < sizeof missing - 1)
            ml += (size_t)snprintf(missing + ml, sizeof missing - ml, "%s%s", nterm - nknown > 1 ? " " : "", name);
    }
    if (nterm > 0 && nknown == 0) {
        fprintf(stderr, "invanim watch: %s: none of its words (%s) is a label of %s (%s): it could never fire\n", gpath,
                missing, mpath, labels);
        return 0;
    }
    if (nknown < nterm)
        fprintf(stderr, "invanim watch: warning: %s: the words %s are not labels of %s (%s): rules using them never "
                        "apply\n", gpath, missing, mpath, labels);
    return 1;
}

static ia_rec_model model;
static ia_rec_model check_model; /* --check */
static ia_pcfg grammars[MAX_GRAMMARS];
static ia_watch watcher;
static snapshot peak;

int ia_cmd_watch(int argc, char **argv)
{
    const char *src = NULL, *mpath = NULL, *alarm = "stdout", *pic = NULL, *v, *rec_path = NULL, *cpath = NULL;
    ia_y4m_writer rec;
    int recording = 0;
    const char *gpath[MAX_GRAMMARS];
    int ng = 0, i, rc = 1, roi[4] = {0, 0, 0, 0}, have_roi = 0, max_frames = -1, timeout = 2000, quiet = 0;
    int want_w = 320, want_h = 240, frames = 0, events = 0, lat_max = 0, got, k, verbose = 0, tries = 0;
    int actions = 0, gevents = 0;
    double lat_ms_max = 0, t0, secs, stamps[STAMPS];
    source s;
    int src_open = 0;
    alarm_out ao;
    uint8_t *luma = NULL;
    void *work = NULL, *chart[MAX_GRAMMARS];
    size_t bytes, chart_bytes = 256 * 1024;
    ia_earley parser[MAX_GRAMMARS];
    picture pc;
    struct rusage ru;
    memset(&ao, 0, sizeof ao);
    memset(&pc, 0, sizeof pc);
    memset(chart, 0, sizeof chart);
    if (cli_wants_help(argc, argv)) { fputs(watch_help, stdout); fputs(watch_help2, stdout); return 0; }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--source")) {
            if (!(src = cli_value("watch", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--model")) {
            if (!(mpath = cli_value("watch", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--grammar")) {
            if (!(v = cli_value("watch", argc, argv, &i))) return 2;
            if (ng == MAX_GRAMMARS) { fprintf(stderr, "invanim watch: at most %d grammars\n", MAX_GRAMMARS); return 2; }
            gpath[ng++] = v;
        } else if (!strcmp(a, "--alarm")) {
            if (!(alarm = cli_value("watch", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--roi")) {
            if (!(v = cli_value("watch", argc, argv, &i)) || !cli_parse_roi("watch", v, roi)) return 2;
            have_roi = 1;
        } else if (!strcmp(a, "--picture")) {
            if (!(pic = cli_value("watch", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--frames")) {
            if (!(v = cli_value("watch", argc, argv, &i)) || !cli_int("watch", a, v, 1, 2000000000, &max_frames)) return 2;
        } else if (!strcmp(a, "--timeout")) {
            if (!(v = cli_value("watch", argc, argv, &i)) || !cli_int("watch", a, v, 1, 3600000, &timeout)) return 2;
        } else if (!strcmp(a, "--size")) {
            int wh[2];
            if (!(v = cli_value("watch", argc, argv, &i)) || !cli_pair("watch", a, v, 16, 8192, 0, wh)) return 2;
            want_w = wh[0];
            want_h = wh[1];
        } else if (!strcmp(a, "--quiet")) {
            quiet = 1;
        } else if (!strcmp(a, "--verbose")) {
            verbose = 1;
        } else if (!strcmp(a, "--record")) {
            if (!(rec_path = cli_value("watch", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--check")) {
            if (!(cpath = cli_value("watch", argc, argv, &i))) return 2;
        } else {
            fprintf(stderr, "invanim watch: unknown argument %s (see invanim watch --help)\n", a);
            return 2;
        }
    }
    if (!src || !mpath) {
        fprintf(stderr, "usage: invanim watch --source SRC --model MODEL ... (see invanim watch --help)\n");
        return 2;
    }
    {
        const char *outs[2], *ins[2 + MAX_GRAMMARS];
        outs[0] = rec_path; outs[1] = pic;
        ins[0] = !strncmp(src, "file:", 5) ? src + 5 : NULL; ins[1] = mpath;
        for (k = 0; k < ng; k++) ins[2 + k] = gpath[k];
        if (!cli_outputs_distinct("watch", outs, 2, ins, 2 + ng)) return 2;
    }
    if (cpath && !cli_read_rec_model("watch", cpath, &check_model)) return 1;
    if (strcmp(alarm, "stdout")) {
        ia_gpio_spec gs;
        char err[IA_ERRMSG];
        if (strncmp(alarm, "gpio:", 5)) {
            fprintf(stderr, "invanim watch: --alarm %s: expected stdout or gpio:CHIP:LINE[:pulse=MS|:latch][:active-low][:uapi]\n", alarm);
            return 2;
        }
        if (ia_gpio_spec_parse(alarm + 5, &gs, err, sizeof err) != IA_OK) {
            /* the port's message names the spec itself ("gpio:SPEC: ...") */
            if (!strncmp(err, "gpio:", 5)) fprintf(stderr, "invanim watch: --alarm %s\n", err);
            else fprintf(stderr, "invanim watch: --alarm %s: %s\n", alarm, err);
            return 2;
        }
        if (!cli_read_rec_model("watch", mpath, &model)) return 1;
        ia_gpio_install_signal_handlers();
        if (ia_gpio_open(&ao.line, &gs, NULL, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            return 1;
        }
        ao.gpio = 1;
    } else if (!cli_read_rec_model("watch", mpath, &model)) {
        return 1;
    }
    if (model.kind != IA_REC_FLOW) {
        fprintf(stderr, "invanim watch: %s: not a flow model (learn it from .y4m clips)\n", mpath);
        goto out;
    }
    for (k = 0; k < ng; k++) {
        if (!cli_read_pcfg("watch", gpath[k], &grammars[k])) goto out;
        if (!grammar_words_ok(gpath[k], &grammars[k], mpath, &model)) goto out;
        chart[k] = malloc(chart_bytes);
        if (!chart[k]) { fprintf(stderr, "invanim watch: out of memory\n"); goto out; }
        if (ia_earley_init_online(&parser[k], &grammars[k], chart[k], chart_bytes) != IA_OK) {
            fprintf(stderr, "invanim watch: %s: the parser does not start\n", gpath[k]);
            goto out;
        }
    }
    stop_on_signals(ao.gpio); /* with a GPIO alarm its own handlers take SIGINT, SIGTERM, SIGHUP */
    got = source_open(src, want_w, want_h, timeout, &s);
    if (got <= 0) { rc = got < 0 ? 2 : 1; goto out; }
    src_open = 1;
    if (!have_roi && !cli_model_roi("watch", mpath, &model.flow, src, s.width, s.height, roi)) goto out;
    if (roi[0] + roi[2] > s.width || roi[1] + roi[3] > s.height) {
        fprintf(stderr, "invanim watch: --roi %d,%d,%d,%d is outside the %dx%d frames of %s\n", roi[0], roi[1], roi[2],
                roi[3], s.width, s.height, src);
        goto out;
    }
    bytes = ia_watch_work_bytes(roi[2], roi[3], &model.flow);
    luma = (uint8_t *)malloc((size_t)s.width * (size_t)s.height);
    work = malloc(bytes);
    if (!luma || !work) { fprintf(stderr, "invanim watch: out of memory\n"); goto out; }
    if (ia_watch_init(&watcher, NULL, &model, s.width, s.height, roi[0], roi[1], roi[2], roi[3], work, bytes) != IA_OK) {
        fprintf(stderr, "invanim watch: %s: cannot watch %dx%d frames with this model (region %d,%d,%d,%d)\n", mpath,
                s.width, s.height, roi[0], roi[1], roi[2], roi[3]);
        goto out;
    }
    if (cpath && ia_watch_set_check(&watcher, &check_model) != IA_OK) {
        fprintf(stderr, "invanim watch: %s: cannot check %s (a flow model of the same grid, cells, box and smooth, "
                "and of every class, is needed)\n", cpath, mpath);
        goto out;
    }
    if (pic) {
        pc.w = s.width;
        pc.h = s.height;
        pc.cap = PIC_COLS * PIC_ROWS;
        pc.rgb = (uint8_t *)calloc((size_t)pc.w * PIC_COLS * (size_t)pc.h * PIC_ROWS * 3, 1);
        peak.luma = (uint8_t *)malloc((size_t)s.width * (size_t)s.height);
        if (!pc.rgb || !peak.luma) { fprintf(stderr, "invanim watch: out of memory\n"); goto out; }
    }
    if (rec_path) {
        char err[IA_ERRMSG];
        int fn = s.fps > 0 ? (int)lround(s.fps * 1000) : 25000;
        if (ia_y4m_create(&rec, rec_path, s.width, s.height, IA_Y4M_MONO, fn, 1000, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            goto out;
        }
        recording = 1;
    }
    if (!quiet)
        printf("watch source=%s size=%dx%d fps=%.3f roi=%d,%d,%d,%d classes=%d grammars=%d alarm=%s\n", src, s.width,
               s.height, s.fps, roi[0], roi[1], roi[2], roi[3], model.nclass, ng, alarm);
    fflush(stdout);
    t0 = now_ms();
    for (;;) {
        ia_image img;
        ia_watch_event ev;
        int r, final = 0;
        double ft;
        if (stopping()) break;
        if (max_frames >= 0 && frames >= max_frames) r = 0;
        else r = source_read(&s, luma);
        if (r == -2) break;
        if (r < 0) goto out;
        stamps[frames % STAMPS] = now_ms();
        if (recording && r > 0) {
            char err[IA_ERRMSG];
            if (ia_y4m_write_frame(&rec, luma, s.width, NULL, err, sizeof err) != IA_OK) {
                fprintf(stderr, "invanim watch: %s\n", err);
                goto out;
            }
        }
        img.data = luma;
        img.width = s.width;
        img.height = s.height;
        img.stride = s.width;
        if (r == 0 && frames == 0) {
            fprintf(stderr, "invanim watch: %s: no frames\n", src);
            goto out;
        }
        if (r == 0) {
            ia_watch_flush(&watcher, &ev);
            final = 1;
        } else if (ia_watch_frame(&watcher, &img, &ev) != IA_OK) {
            fprintf(stderr, "invanim watch: frame %d: the watch failed\n", frames);
            goto out;
        } else {
            frames++;
        }
        if (verbose && watcher.tries != tries) {
            const ia_watch_event *t = &watcher.last_try;
            tries = watcher.tries;
            printf("try frame=%d start=%d end=%d nearest=%s score=%.6f relative=%.3f", t->frame, t->start, t->end,
                   model.label[t->rec.nearest], ia_fix_to_double(t->rec.score), ia_fix_to_double(t->rec.relative));
            if (watcher.p.box) /* the motion box of the newest try, in frame pixels */
                printf(" box=%.0f,%.0f,%.0f,%.0f", watcher.rx + ia_fix_to_double(watcher.box[0]),
                       watcher.ry + ia_fix_to_double(watcher.box[1]),
                       ia_fix_to_double(watcher.box[2]) - ia_fix_to_double(watcher.box[0]),
                       ia_fix_to_double(watcher.box[3]) - ia_fix_to_double(watcher.box[1]));
            putchar('\n');
        }
        if (pic && !final && watcher.active && watcher.energy > peak.energy) {
            memcpy(peak.luma, luma, (size_t)s.width * (size_t)s.height);
            peak.energy = watcher.energy;
            peak.frame = frames - 1;
            peak.npts = watcher.npts;
            memcpy(peak.from, watcher.grid, sizeof(ia_point) * (size_t)watcher.npts);
            memcpy(peak.to, watcher.next, sizeof(ia_point) * (size_t)watcher.npts);
            memcpy(peak.ok, watcher.status, (size_t)watcher.npts);
        }
        if (ao.gpio) {
            char err[IA_ERRMSG];
            if (ia_gpio_service(&ao.line, (long long)now_ms(), NULL, err, sizeof err) != IA_OK) {
                fprintf(stderr, "invanim watch: %s\n", err);
                goto out;
            }
        }
        if (ev.kind == IA_WATCH_ACTION) {
            const char *label = model.label[ev.rec.cls];
            int lat = (final ? frames - 1 : ev.frame) - ev.end;
            double lms = now_ms() - stamps[ev.end % STAMPS];
            ft = s.fps > 0 ? ev.frame / s.fps : (stamps[ev.frame % STAMPS] - t0) / 1e3;
            events++;
            actions++;
            printf("event frame=%d time=%.3f action=%s start=%d end=%d score=%.6f latency=%d\n", ev.frame, ft, label,
                   ev.start, ev.end, ia_fix_to_double(ev.rec.score), lat);
            if (ng == 0) {
                if (!raise_alarm(&ao, ev.frame, ft, label)) goto out;
                if (lat > lat_max) lat_max = lat;
                if (lms > lat_ms_max) lat_ms_max = lms;
            } else {
                ia_cand cand[INVANIM_REC_MAX_CLASSES];
                ia_prob inside[MAX_GRAMMARS], post[MAX_GRAMMARS];
                int nc = ia_watch_candidates(&watcher, &ev, cand, INVANIM_REC_MAX_CLASSES), alive = 0, best = 0;
                for (k = 0; k < ng; k++) {
                    /* a parser this segment cannot continue starts a new
                     * sentence with it (a sentence may begin at any action) */
                    int again;
                    for (again = 0; again < 2; again++) {
                        if (ia_earley_step(&parser[k], cand, nc) != IA_OK) {
                            fprintf(stderr, "invanim watch: %s: the chart is full; the sentence starts again\n", gpath[k]);
                            ia_earley_init_online(&parser[k], &grammars[k], chart[k], chart_bytes);
                            continue;
                        }
                        if (ia_prob_cmp(parser[k].prefix, ia_prob_from_ratio(0, 1)) > 0 || parser[k].k == 1) break;
                        ia_earley_init_online(&parser[k], &grammars[k], chart[k], chart_bytes);
                    }
                    inside[k] = parser[k].inside;
                    if (ia_prob_cmp(parser[k].prefix, ia_prob_from_ratio(0, 1)) > 0) alive++;
                }
                ia_posteriors(inside, NULL, ng, post);
                for (k = 1; k < ng; k++)
                    if (ia_prob_cmp(post[k], post[best]) > 0) best = k;
                if (ia_prob_cmp(post[best], ia_prob_from_ratio(9, 10)) >= 0) {
                    char pb[64];
                    const char *gn = strrchr(gpath[best], '/');
                    char name[128];
                    size_t nl;
                    gn = gn ? gn + 1 : gpath[best];
                    snprintf(name, sizeof name, "%s", gn);
                    nl = strlen(name);
                    if (nl > 5 && !strcmp(name + nl - 5, ".pcfg")) name[nl - 5] = 0;
                    cli_prob_str(post[best], pb, sizeof pb);
                    printf("event frame=%d time=%.3f grammar=%s posterior=%s latency=%d\n", ev.frame, ft, name, pb, lat);
                    events++;
                    gevents++;
                    if (!raise_alarm(&ao, ev.frame, ft, name)) goto out;
                    if (lat > lat_max) lat_max = lat;
                    if (lms > lat_ms_max) lat_ms_max = lms;
                    alive = 0;
                }
                if (!alive) /* a sentence complete, or none can go on: start again */
                    for (k = 0; k < ng; k++) ia_earley_init_online(&parser[k], &grammars[k], chart[k], chart_bytes);
            }
            fflush(stdout);
            if (pic) picture_add(&pc, &peak, &watcher, label, ev.frame);
        }
        if (ev.kind != IA_WATCH_NONE || !watcher.active) peak.energy = 0;
        if (final) break;
    }
    secs = (now_ms() - t0) / 1e3;
    /* The source has ended: a pulse still running is finished, on time
     * (a stop instead leaves it to the signal handler and close). */
    while (ao.gpio && !stopping()) {
        char err[IA_ERRMSG];
        int wait;
        struct timespec ts;
        if (ia_gpio_service(&ao.line, (long long)now_ms(), &wait, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            goto out;
        }
        if (wait < 0) break;
        ts.tv_sec = wait / 1000;
        ts.tv_nsec = (long)(wait % 1000) * 1000000L;
        nanosleep(&ts, NULL); /* a signal cuts it short: the loop sees the stop */
    }
    getrusage(RUSAGE_SELF, &ru);
    printf("summary frames=%d seconds=%.3f fps=%.1f events=%d alarms=%d dropped=%d latency_max=%d latency_ms_max=%.3f "
           "maxrss_kb=%ld actions=%d grammar_events=%d\n",
           frames, secs, secs > 0 ? frames / secs : 0.0, events, ao.alarms, watcher.dropped, lat_max, lat_ms_max,
           (long)ru.ru_maxrss, actions, gevents);
    if (recording) {
        char err[IA_ERRMSG];
        recording = 0;
        if (ia_y4m_commit(&rec, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            goto out;
        }
    }
    if (pic) {
        char err[IA_ERRMSG];
        if (pc.n == 0) { /* the last frame, its points */
            memcpy(peak.luma, luma, (size_t)s.width * (size_t)s.height);
            peak.frame = frames - 1;
            peak.npts = watcher.npts;
            memcpy(peak.from, watcher.grid, sizeof(ia_point) * (size_t)watcher.npts);
            memcpy(peak.to, watcher.next, sizeof(ia_point) * (size_t)watcher.npts);
            memcpy(peak.ok, watcher.status, (size_t)watcher.npts);
            picture_add(&pc, &peak, &watcher, "no action", frames - 1);
        }
        if (ia_pnm_write(pic, pc.rgb, pc.w * (pc.n < PIC_COLS ? pc.n : PIC_COLS), pc.h * ((pc.n + PIC_COLS - 1) / PIC_COLS),
                         3, pc.w * PIC_COLS * 3, 0, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim watch: %s\n", err);
            goto out;
        }
    }
    rc = 0;
out:
    if (recording) ia_y4m_abort(&rec);
    if (src_open) source_close(&s);
    if (ao.gpio) ia_gpio_close(&ao.line);
    for (k = 0; k < ng; k++) free(chart[k]);
    free(luma);
    free(work);
    free(pc.rgb);
    free(peak.luma);
    peak.luma = NULL;
    return rc;
}
