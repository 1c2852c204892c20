/*
 * invanim track VIDEO.y4m --skeleton S.bvh --camera C --keyframes KF.txt
 *               -o OUT.bvh [--rounds N] [--no-correction] [--ground Y]
 *               [--overlay OUT.y4m] [--shape SHAPE.txt] [--quiet] [--no-key-check]
 *               [--prior DB.bvh [DB.bvh ...] [--prior-weight W] [--prior-mode M]]
 *
 * Motion capture from video (the paper's procedure): the body model is
 * tracked frame to frame between keyframes and its drift corrected against
 * the next keyframe (ia_track_interval); frames before the first keyframe
 * are tracked backward from it, frames after the last forward from it.
 * The video is read sequentially, holding only the current interval's
 * frames; the result is a BVH with one MOTION row per video frame.
 *
 * Also the CLI's keyframe-file reader: cli_read_keyframes.
 */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "ia_y4m.h"

#define TRACK_PRIOR_WEIGHT 4.0
#define TRACK_PRIOR_WEIGHT_S "4"

static const char track_help[] =
    "usage: invanim track VIDEO.y4m --skeleton S.bvh --camera C --keyframes KF.txt -o OUT.bvh\n"
    "                     [--rounds N] [--no-correction] [--ground Y] [--overlay OUT.y4m]\n"
    "                     [--shape SHAPE.txt] [--quiet] [--no-key-check]\n"
    "                     [--prior DB.bvh [DB.bvh ...] [--prior-weight W] [--prior-mode M]]\n"
    "\n"
    "Track the body through a video from keyframes (the paper's procedure).  Between\n"
    "each pair of consecutive keyframes the pose is followed frame to frame from the\n"
    "brightness change over the body model's surface; its drift at the next keyframe\n"
    "is corrected, and tracking and correction alternate for a few rounds.  Frames\n"
    "before the first keyframe are tracked backward from it, frames after the last\n"
    "forward from it; neither has an end keyframe, so neither is corrected.\n"
    "\n"
    "  VIDEO.y4m          the video: YUV4MPEG2, mono or 4:2:0 (the luma is tracked), of\n"
    "                     the camera's size; a file (it is read twice: first to count\n"
    "                     its frames); only one interval's frames are held in memory\n"
    "  --skeleton S.bvh   the skeleton (its HIERARCHY; its MOTION rows are not used)\n"
    "  --camera C         f,cx,cy,W,H:ex,ey,ez:tx,ty,tz (focal length, principal\n"
    "                     point and image size in pixels; eye and target in the\n"
    "                     BVH's world coordinates; up is +Y), as for render and fit;\n"
    "                     auto[:SHOT]: the camera invanim camera gives for the\n"
    "                     skeleton's motion, printed on stderr\n"
    "  --keyframes KF.txt keyframes as invanim fit writes them: one a line, the video\n"
    "                     frame index (from 0) followed by every channel value in the\n"
    "                     BVH's channel order (the numbers of a MOTION row); `#`\n"
    "                     comments.  At least one; indices strictly increasing (no\n"
    "                     repeats) and below the video's frame count; the camera\n"
    "                     must see some joint of every keyframe's pose\n"
    "  -o OUT.bvh         the result: the skeleton's HIERARCHY and one MOTION row per\n"
    "                     video frame.  A keyframe's row is its values as given; the\n"
    "                     other rows' Euler angles continue the previous row's (the\n"
    "                     keyframe's, backward before the first one).  Frame Time: the\n"
    "                     video's frame rate (its F tag), or when the header has no F\n"
    "                     tag (or F0:0) the skeleton's Frame Time (1/25 s if that is 0)\n"
    "  --rounds N         at most N rounds of tracking + correction per interval\n"
    "                     (default: the tracker's, 3); they stop earlier once the\n"
    "                     poses settle\n"
    "  --no-correction    plain frame-to-frame accumulation, no drift correction (the\n"
    "                     drift at the next keyframe is still reported)\n"
    "  --ground Y         a ground plane y = Y (file units): feet on it and at rest\n"
    "                     are held on it\n"
    "  --overlay OUT.y4m  also write the video with the tracked model drawn over it\n"
    "                     as a stick figure (the input's size, rate and chroma)\n"
    "  --shape SHAPE.txt  per-joint capsule radii of the body model, as for invanim\n"
    "                     render: lines `JOINT_NAME RADIUS`, `#` comments\n"
    "  --quiet            no progress bar and no summary\n"
    "  --no-key-check     keep the track even where the images support the keyframes\n"
    "                     alone (slerped) as well (by default an interval whose\n"
    "                     keyframes-alone brightness residual is at most 1.35 times\n"
    "                     the track's keeps the keyframes alone: on slow motion the\n"
    "                     track's noise would make it worse than they are)\n"
    ;
static const char track_help_prior[] =
    "  --prior DB.bvh ... keep every tracked pose near a motion database, as fit\n"
    "                     --prior does: every frame of the clips (the skeleton's\n"
    "                     joints, parents and channels); each part's rotation pulled\n"
    "                     toward the database's pose, W gray levels of mean residual\n"
    "                     per radian (the tracker's damping units: it has 24), times\n"
    "                     the part's share of the samples as the damping is\n"
    "  --prior-weight W   0.01..1000 (default " TRACK_PRIOR_WEIGHT_S ")\n"
    "  --prior-mode M     eigen (default; the pose projected on the database's 12 KL\n"
    "                     axes) or nearest (the database frame nearest the pose)\n"
    "\n"
    "Outputs are written to temporary files renamed into place when complete.\n"
    "stderr shows a progress bar when it is a terminal, and at the end a summary:\n"
    "a line per interval (frames, rounds, the end drift before correction and the\n"
    "last round's largest change in file units, the mean brightness residual in\n"
    "gray levels, the hidden part-frames filled in, the ground contacts), then a\n"
    "total.  Nothing is written to stdout.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input or a failed track (messages name FILE:LINE; no\n"
    "output file is left), 2 bad usage.\n";

/* ---- keyframe files (shared: cli.h) ------------------------------------- */

/* The next whitespace-separated field of [*p, end), or 0 at the end. */
static int kf_field(const char **p, const char *end, const char **f, size_t *n)
{
    const char *s = *p;
    while (s < end && (*s == ' ' || *s == '\t' || *s == '\r')) s++;
    if (s >= end) return 0;
    *f = s;
    while (s < end && *s != ' ' && *s != '\t' && *s != '\r') s++;
    *n = (size_t)(s - *f);
    *p = s;
    return 1;
}

int cli_read_keyframes(const char *sub, const char *path, const ia_skeleton *s,
                       cli_keyframes *kf)
{
    size_t len;
    char *text = cli_read_text(sub, path, &len);
    const char *t, *next;
    int line = 0, cap = 0, nch = s->nchannels;
    memset(kf, 0, sizeof *kf);
    if (!text) return 0;
    for (t = text; *t; t = next) {
        const char *e = strchr(t, '\n'), *h, *p = t, *f;
        size_t fn;
        long index;
        int k = 0;
        if (!e) e = t + strlen(t);
        next = *e ? e + 1 : e;
        h = (const char *)memchr(t, '#', (size_t)(e - t));
        if (h) e = h;
        line++;
        if (!kf_field(&p, e, &f, &fn)) continue;
        {
            int r = cli_long_text(f, fn, 0, INT_MAX, &index);
            if (r != CLI_NUM_OK) {
                fprintf(stderr, "invanim %s: %s:%d: not a frame index: '%.*s' (a whole number 0..2147483647)\n", sub,
                        path, line, (int)(fn > 40 ? 40 : fn), f);
                (void)r;
                goto fail;
            }
        }
        if (kf->n == cap) {
            int ncap = cap ? 2 * cap : 16;
            long *nf = (long *)realloc(kf->frame, (size_t)ncap * sizeof *nf);
            int *nl;
            ia_fix *nv;
            if (nf) kf->frame = nf;
            nl = nf ? (int *)realloc(kf->line, (size_t)ncap * sizeof *nl) : NULL;
            if (nl) kf->line = nl;
            nv = nl ? (ia_fix *)realloc(kf->values, (size_t)ncap * (size_t)(nch + 1) * sizeof *nv)
                    : NULL;
            if (!nv) {
                fprintf(stderr, "invanim %s: %s: out of memory\n", sub, path);
                goto fail;
            }
            kf->values = nv;
            cap = ncap;
        }
        while (kf_field(&p, e, &f, &fn)) {
            double v = 0;
            int r = cli_double_text(f, fn, -CLI_FIX_LIMIT, CLI_FIX_LIMIT, &v);
            if (r != CLI_NUM_OK) {
                fprintf(stderr, "invanim %s: %s:%d: %s: '%.*s'%s\n", sub, path, line,
                        r == CLI_NUM_RANGE ? "channel value out of range" : "not a number", (int)(fn > 40 ? 40 : fn),
                        f, r == CLI_NUM_RANGE ? " (-32767.99998..32767.99998)" : "");
                goto fail;
            }
            if (k < nch) kf->values[(size_t)kf->n * (size_t)nch + (size_t)k] = ia_fix_from_double(v);
            k++;
        }
        if (k != nch) {
            fprintf(stderr, "invanim %s: %s:%d: %d channel values, the skeleton has %d\n", sub, path,
                    line, k, nch);
            goto fail;
        }
        kf->frame[kf->n] = index;
        kf->line[kf->n] = line;
        kf->n++;
    }
    free(text);
    if (kf->n == 0) {
        fprintf(stderr, "invanim %s: %s: no keyframe line\n", sub, path);
        cli_keyframes_free(kf);
        return 0;
    }
    return 1;
fail:
    free(text);
    cli_keyframes_free(kf);
    return 0;
}

void cli_keyframes_free(cli_keyframes *kf)
{
    free(kf->frame);
    free(kf->line);
    free(kf->values);
    memset(kf, 0, sizeof *kf);
}

/* ---- the video ---------------------------------------------------------- */

/* 1 when the Y4M header of path has an F tag with a non-zero rate (the
 * reader itself reads a missing F as 25:1). */
static int header_has_rate(const char *path)
{
    char line[IA_Y4M_LINE_MAX + 1];
    const char *p;
    FILE *f = fopen(path, "rb");
    int found = 0;
    if (!f) return 0;
    if (fgets(line, sizeof line, f)) {
        for (p = strchr(line, ' '); p && !found; p = strchr(p + 1, ' '))
            if (p[1] == 'F' && p[2] >= '1' && p[2] <= '9') found = 1;
    }
    fclose(f);
    return found;
}

/* The frames of one interval, in slots: luma (and chroma when the overlay
 * keeps the input's colour), grown as intervals need. */
typedef struct frame_store {
    uint8_t **luma, **chroma;
    int cap;
    size_t luma_bytes, chroma_bytes; /* chroma_bytes 0: none kept */
} frame_store;

static int store_grow(frame_store *fs, int n)
{
    int i;
    if (n <= fs->cap) return 1;
    {
        uint8_t **nl = (uint8_t **)realloc(fs->luma, (size_t)n * sizeof *nl), **nc;
        if (!nl) return 0;
        fs->luma = nl;
        nc = (uint8_t **)realloc(fs->chroma, (size_t)n * sizeof *nc);
        if (!nc) return 0;
        fs->chroma = nc;
    }
    for (i = fs->cap; i < n; i++) {
        fs->luma[i] = (uint8_t *)malloc(fs->luma_bytes);
        fs->chroma[i] = fs->chroma_bytes ? (uint8_t *)malloc(fs->chroma_bytes) : NULL;
        if (!fs->luma[i] || (fs->chroma_bytes && !fs->chroma[i])) {
            free(fs->luma[i]);
            free(fs->chroma[i]);
            return 0;
        }
        fs->cap = i + 1;
    }
    return 1;
}

static void store_free(frame_store *fs)
{
    int i;
    for (i = 0; i < fs->cap; i++) {
        free(fs->luma[i]);
        free(fs->chroma[i]);
    }
    free(fs->luma);
    free(fs->chroma);
    memset(fs, 0, sizeof *fs);
}

/* Slot a <-> slot b (the end keyframe's frame becomes the next start). */
static void store_swap(frame_store *fs, int a, int b)
{
    uint8_t *t = fs->luma[a];
    fs->luma[a] = fs->luma[b];
    fs->luma[b] = t;
    t = fs->chroma[a];
    fs->chroma[a] = fs->chroma[b];
    fs->chroma[b] = t;
}

/* ---- progress ----------------------------------------------------------- */

typedef struct progress {
    int on;          /* stderr is a terminal and not --quiet */
    int total, shown;
    double last_us;
} progress;

static void progress_show(progress *pg, int done, int force)
{
    char bar[41];
    int i, w = (int)(sizeof bar - 1), fill;
    double now;
    if (!pg->on || (done == pg->shown && !force)) return;
    now = cli_now_us();
    if (!force && now - pg->last_us < 100000.0) return;
    pg->last_us = now;
    pg->shown = done;
    fill = pg->total > 0 ? (int)((long long)done * w / pg->total) : w;
    for (i = 0; i < w; i++) bar[i] = i < fill ? '=' : i == fill ? '>' : ' ';
    bar[w] = 0;
    fprintf(stderr, "\rtrack [%s] %d/%d", bar, done, pg->total);
    fflush(stderr);
}

static void progress_clear(progress *pg)
{
    if (!pg->on || pg->shown < 0) return;
    fprintf(stderr, "\r%*s\r", 60 + 2 * 10, "");
    fflush(stderr);
    pg->shown = -1;
}

/* ---- one interval --------------------------------------------------------- */

typedef struct frames_ctx {
    const frame_store *fs;
    int n, reverse, width, height;
    progress *pg;
    int done_before, max_k;
} frames_ctx;

static ia_status serve_frame(void *user, int k, ia_image *img)
{
    frames_ctx *c = (frames_ctx *)user;
    if (k < 0 || k >= c->n) return IA_ERR_ARG;
    img->data = c->fs->luma[c->reverse ? c->n - 1 - k : k];
    img->width = c->width;
    img->height = c->height;
    img->stride = c->width;
    if (k > c->max_k) {
        c->max_k = k;
        progress_show(c->pg, c->done_before + k, 0);
    }
    return IA_OK;
}

/* Everything the subcommand holds, so the steps can share it. */
typedef struct track_run {
    ia_skeleton s;
    ia_body_shape shape;
    ia_camera cam;
    ia_track_interval_params ip;
    cli_keyframes kf;
    const char *video, *kf_path;
    int nframes, quiet;
    ia_y4m_reader rd;
    int rd_open;
    frame_store fs;
    ia_pose *poses;
    int poses_cap;
    void *work;
    size_t work_cap;
    ia_fix *rows;          /* channel values, one row per frame of the interval */
    int rows_cap;
    FILE *out;             /* the BVH's temporary */
    char *line;
    size_t line_cap;
    int overlay;
    ia_y4m_writer ow;
    uint8_t *draw_luma, *draw_chroma;
    progress pg;
    /* summary */
    int intervals, rounds, hidden, contacts, noconv;
    double worst_drift, worst_change, rms_sum;
    int rms_frames;
} track_run;

static int oom(void)
{
    fprintf(stderr, "invanim track: out of memory\n");
    return 0;
}

/* Read video frames into slots [from, to). */
static int read_frames(track_run *r, int from, int to)
{
    char err[IA_ERRMSG];
    int i;
    if (!store_grow(&r->fs, to)) return oom();
    for (i = from; i < to; i++) {
        ia_status st = ia_y4m_read_frame(&r->rd, r->fs.luma[i], r->cam.width,
                                         r->fs.chroma_bytes ? r->fs.chroma[i] : NULL, err,
                                         sizeof err);
        if (st == IA_ERR_EOF) {
            fprintf(stderr, "invanim track: %s: frame %ld: the video ended early (it had %d "
                            "frames when counted)\n", r->video, r->rd.frame, r->nframes);
            return 0;
        }
        if (st != IA_OK) {
            fprintf(stderr, "invanim track: %s\n", err);
            return 0;
        }
    }
    return 1;
}

/* Write row values as frame `frame` of the BVH, and the overlay frame from
 * slot `slot` with pose p. */
static int emit(track_run *r, const ia_fix *values, const ia_pose *p, int slot)
{
    size_t need = ia_bvh_write_frame(&r->s, values, NULL, 0) + 1;
    if (need > r->line_cap) {
        char *nl = (char *)realloc(r->line, need);
        if (!nl) return oom();
        r->line = nl;
        r->line_cap = need;
    }
    ia_bvh_write_frame(&r->s, values, r->line, r->line_cap);
    fputs(r->line, r->out);
    if (r->overlay) {
        static ia_xform world[INVANIM_MAX_JOINTS];
        char err[IA_ERRMSG];
        ia_image im;
        ia_status st;
        size_t npix = r->fs.luma_bytes;
        memcpy(r->draw_luma, r->fs.luma[slot], npix);
        im.data = r->draw_luma;
        im.width = r->cam.width;
        im.height = r->cam.height;
        im.stride = r->cam.width;
        ia_fk(&r->s, p, world);
        st = ia_render_body(&r->s, &r->shape, world, &r->cam, IA_RENDER_STICK, &im, NULL);
        if (st != IA_OK) {
            fprintf(stderr, "invanim track: overlay: %s\n", ia_strerror(st));
            return 0;
        }
        if (r->fs.chroma_bytes) {
            /* Neutral colour under the figure, as invanim render does. */
            int cw = IA_Y4M_CHROMA_SIDE(r->cam.width), ch = IA_Y4M_CHROMA_SIDE(r->cam.height);
            int x, y;
            const uint8_t *src = r->fs.luma[slot];
            memcpy(r->draw_chroma, r->fs.chroma[slot], r->fs.chroma_bytes);
            for (y = 0; y < r->cam.height; y++)
                for (x = 0; x < r->cam.width; x++) {
                    size_t q = (size_t)y * (size_t)r->cam.width + (size_t)x;
                    if (r->draw_luma[q] != src[q]) {
                        size_t c = (size_t)(y / 2) * (size_t)cw + (size_t)(x / 2);
                        r->draw_chroma[c] = 128;
                        r->draw_chroma[c + (size_t)cw * (size_t)ch] = 128;
                    }
                }
        }
        if (ia_y4m_write_frame(&r->ow, r->draw_luma, r->cam.width,
                               r->fs.chroma_bytes ? r->draw_chroma : NULL, err,
                               sizeof err) != IA_OK) {
            fprintf(stderr, "invanim track: %s\n", err);
            return 0;
        }
    }
    return 1;
}

static const ia_fix *kf_values(const track_run *r, int i)
{
    return r->kf.values + (size_t)i * (size_t)r->s.nchannels;
}

/* Track n frames held in slots 0..n-1 (reverse: slot n-1 is the start, the
 * frames served from it down to slot 0) from keyframe k0, corrected against
 * keyframe k1 (-1: none).  Writes the interval's frames but its shared end
 * (slot n-1 for a forward interval with an end keyframe), in file order. */
static int run_interval(track_run *r, int n, int reverse, int k0, int k1, int first_frame)
{
    static ia_pose key0, key1, kbefore, kafter;
    ia_track_interval_report rep;
    frames_ctx fc;
    ia_status st;
    size_t need, nch = (size_t)r->s.nchannels;
    int i, last = k1 >= 0 ? n - 1 : n; /* frames written */
    int a = (int)r->kf.frame[k0], b = reverse ? 0 : first_frame + n - 1;

    if (n > r->poses_cap) {
        ia_pose *np = (ia_pose *)realloc(r->poses, (size_t)n * sizeof *np);
        if (!np) return oom();
        r->poses = np;
        r->poses_cap = n;
    }
    if (n > r->rows_cap) {
        ia_fix *nr = (ia_fix *)realloc(r->rows, (size_t)n * (nch + 1) * sizeof *nr);
        if (!nr) return oom();
        r->rows = nr;
        r->rows_cap = n;
    }
    need = ia_track_interval_work_bytes(&r->s, r->cam.width, r->cam.height, n);
    if (need > r->work_cap) {
        void *nw = realloc(r->work, need);
        if (!nw) return oom();
        r->work = nw;
        r->work_cap = need;
    }
    ia_pose_from_channels(&r->s, kf_values(r, k0), &key0);
    if (k1 >= 0) ia_pose_from_channels(&r->s, kf_values(r, k1), &key1);
    /* The keyframes either side of a forward interval: the slopes of the
     * body's distance from the camera at its ends (depth_from_keys). */
    r->ip.key_before = r->ip.key_after = NULL;
    r->ip.gap_before = r->ip.gap_after = 0;
    if (!reverse && k1 >= 0) {
        if (k0 > 0) {
            ia_pose_from_channels(&r->s, kf_values(r, k0 - 1), &kbefore);
            r->ip.key_before = &kbefore;
            r->ip.gap_before = (int)(r->kf.frame[k0] - r->kf.frame[k0 - 1]);
        }
        if (k1 + 1 < r->kf.n) {
            ia_pose_from_channels(&r->s, kf_values(r, k1 + 1), &kafter);
            r->ip.key_after = &kafter;
            r->ip.gap_after = (int)(r->kf.frame[k1 + 1] - r->kf.frame[k1]);
        }
    }
    fc.fs = &r->fs;
    fc.n = n;
    fc.reverse = reverse;
    fc.width = r->cam.width;
    fc.height = r->cam.height;
    fc.pg = &r->pg;
    fc.done_before = reverse ? 0 : first_frame;
    fc.max_k = 0;
    memset(&rep, 0, sizeof rep);
    st = ia_track_interval(&r->s, &r->shape, &r->cam, serve_frame, &fc, n, &key0,
                           k1 >= 0 ? &key1 : NULL, &r->ip, r->poses, r->work, r->work_cap, &rep);
    if (st != IA_OK && st != IA_ERR_NOCONV) {
        progress_clear(&r->pg);
        fprintf(stderr, "invanim track: frames %d..%d: tracking failed: %s\n", a, b,
                ia_strerror(st));
        return 0;
    }
    if (st == IA_ERR_NOCONV) r->noconv++;

    /* Channel rows: the keyframe's as given, then each continuing the
     * previous one (outward from the keyframe). */
    memcpy(r->rows, kf_values(r, k0), nch * sizeof *r->rows);
    for (i = 1; i < last; i++)
        ia_pose_to_channels(&r->s, &r->poses[i], r->rows + (size_t)(i - 1) * nch,
                            r->rows + (size_t)i * nch);
    if (reverse) {
        /* poses[i] is slot n-1-i; write slots 0..n-2 (slot n-1, the
         * keyframe, starts the next interval). */
        for (i = n - 1; i >= 1; i--)
            if (!emit(r, r->rows + (size_t)i * nch, &r->poses[i], n - 1 - i)) return 0;
    } else {
        for (i = 0; i < last; i++)
            if (!emit(r, r->rows + (size_t)i * nch, i ? &r->poses[i] : &key0, i)) return 0;
    }

    r->intervals++;
    r->rounds += rep.rounds;
    r->hidden += rep.hidden;
    r->contacts += rep.contacts;
    if (k1 >= 0 && ia_fix_to_double(rep.end_drift) > r->worst_drift)
        r->worst_drift = ia_fix_to_double(rep.end_drift);
    if (ia_fix_to_double(rep.last_change) > r->worst_change)
        r->worst_change = ia_fix_to_double(rep.last_change);
    r->rms_sum += ia_fix_to_double(rep.rms) * (n - 1);
    r->rms_frames += n - 1;
    if (!r->quiet) {
        char drift[32];
        progress_clear(&r->pg);
        if (k1 >= 0)
            snprintf(drift, sizeof drift, "%.3f", ia_fix_to_double(rep.end_drift));
        else
            snprintf(drift, sizeof drift, "-");
        fprintf(stderr, "invanim track: frames %d..%d (%d, %s): %d round%s, end drift %s, "
                        "last change %.3f, residual %.2f, hidden %d, contacts %d%s\n",
                a, b, n,
                reverse ? "backward" : k1 < 0 ? "forward" : r->ip.correct ? "corrected" : "uncorrected",
                rep.rounds, rep.rounds == 1 ? "" : "s", drift, ia_fix_to_double(rep.last_change),
                ia_fix_to_double(rep.rms), rep.hidden, rep.contacts,
                st == IA_ERR_NOCONV ? "; warning: the correction did not converge" : "");
    }
    progress_show(&r->pg, reverse ? n - 1 : first_frame + last, 1);
    return 1;
}

/* Check the keyframes against each other and the video. */
static int check_keyframes(const track_run *r)
{
    int i;
    for (i = 1; i < r->kf.n; i++) {
        int j;
        if (r->kf.frame[i] > r->kf.frame[i - 1]) continue;
        for (j = 0; j < i && r->kf.frame[j] != r->kf.frame[i]; j++) continue;
        if (j < i)
            fprintf(stderr, "invanim track: %s:%d: frame %ld has a keyframe already (line %d)\n",
                    r->kf_path, r->kf.line[i], r->kf.frame[i], r->kf.line[j]);
        else
            fprintf(stderr, "invanim track: %s:%d: keyframe %ld is out of order (after keyframe "
                            "%ld on line %d; keyframes go in increasing frame order)\n",
                    r->kf_path, r->kf.line[i], r->kf.frame[i], r->kf.frame[i - 1],
                    r->kf.line[i - 1]);
        return 0;
    }
    for (i = 0; i < r->kf.n; i++)
        if (r->kf.frame[i] >= r->nframes) {
            fprintf(stderr, "invanim track: %s:%d: keyframe %ld is past the video's end "
                            "(%s has %d frame%s, 0..%d)\n",
                    r->kf_path, r->kf.line[i], r->kf.frame[i], r->video, r->nframes,
                    r->nframes == 1 ? "" : "s", r->nframes - 1);
            return 0;
        }
    for (i = 0; i < r->kf.n; i++)
        if (!cli_nodes_in_view(&r->s, r->kf.values + (size_t)i * (size_t)r->s.nchannels, &r->cam)) {
            fprintf(stderr, "invanim track: %s:%d: --camera: the camera sees no joint of keyframe %ld "
                            "(all behind it or outside its %dx%d image)\n",
                    r->kf_path, r->kf.line[i], r->kf.frame[i], r->cam.width, r->cam.height);
            return 0;
        }
    return 1;
}

/* Open the video, check its size, count its frames. */
static int count_frames(track_run *r)
{
    char err[IA_ERRMSG];
    ia_y4m_reader rd;
    ia_status st;
    if (ia_y4m_open(&rd, r->video, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim track: %s\n", err);
        return 0;
    }
    if (rd.width != r->cam.width || rd.height != r->cam.height) {
        fprintf(stderr, "invanim track: %s: the video is %dx%d, the camera %dx%d\n", r->video,
                rd.width, rd.height, r->cam.width, r->cam.height);
        ia_y4m_close(&rd);
        return 0;
    }
    while ((st = ia_y4m_read_frame(&rd, NULL, 0, NULL, err, sizeof err)) == IA_OK)
        if (rd.frame > INT_MAX - 1) break;
    r->nframes = (int)rd.frame;
    ia_y4m_close(&rd);
    if (st != IA_ERR_EOF && st != IA_OK) {
        fprintf(stderr, "invanim track: %s\n", err);
        return 0;
    }
    if (r->nframes == 0) {
        fprintf(stderr, "invanim track: %s: no frames\n", r->video);
        return 0;
    }
    return 1;
}

static int track_all(track_run *r)
{
    int nk = r->kf.n, i, k0 = (int)r->kf.frame[0], klast = (int)r->kf.frame[nk - 1];
    /* Before the first keyframe: backward from it. */
    if (!read_frames(r, 0, k0 + 1)) return 0;
    if (k0 > 0) {
        if (!run_interval(r, k0 + 1, 1, 0, -1, 0)) return 0;
        store_swap(&r->fs, 0, k0);
    }
    /* Between keyframes. */
    for (i = 0; i + 1 < nk; i++) {
        int a = (int)r->kf.frame[i], n = (int)r->kf.frame[i + 1] - a + 1;
        if (!read_frames(r, 1, n)) return 0;
        if (!run_interval(r, n, 0, i, i + 1, a)) return 0;
        store_swap(&r->fs, 0, n - 1);
    }
    /* After the last: forward from it. */
    if (klast < r->nframes - 1) {
        int n = r->nframes - klast;
        if (!read_frames(r, 1, n)) return 0;
        if (!run_interval(r, n, 0, nk - 1, -1, klast)) return 0;
    } else {
        static ia_pose key;
        ia_pose_from_channels(&r->s, kf_values(r, nk - 1), &key);
        if (!emit(r, kf_values(r, nk - 1), &key, 0)) return 0;
    }
    return 1;
}

int ia_cmd_track(int argc, char **argv)
{
    static track_run run;
    track_run *r = &run;
    const char *skel = NULL, *camarg = NULL, *outp = NULL, *ovl = NULL, *shape_path = NULL, *v;
    char *text = NULL, *tmp = NULL, *hier = NULL, err[IA_ERRMSG];
    size_t len, motion_at, hl;
    int i, motion_line, rounds = 0, correct = 1, use_ground = 0, rc = 1, failed, key_check = 1;
    double ground = 0, t0 = cli_now_us();
    static cli_prior_opts po;
    static cli_prior prior;

    memset(r, 0, sizeof *r);
    prior.mem = NULL;
    po.n = 0;
    po.mode = IA_PRIOR_EIGEN;
    po.weight = TRACK_PRIOR_WEIGHT;
    if (cli_wants_help(argc, argv)) {
        fputs(track_help, stdout);
        fputs(track_help_prior, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        int pa = cli_prior_arg("track", argc, argv, &i, &po);
        if (pa < 0) return 2;
        if (pa) continue;
        if (!strcmp(a, "--skeleton")) {
            if (!(skel = cli_value("track", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--camera")) {
            if (!(camarg = cli_value("track", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--keyframes")) {
            if (!(r->kf_path = cli_value("track", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "-o")) {
            if (!(outp = cli_value("track", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--overlay")) {
            if (!(ovl = cli_value("track", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--shape")) {
            if (!(shape_path = cli_value("track", argc, argv, &i))) return 2;
        } else if (!strcmp(a, "--rounds")) {
            if (!(v = cli_value("track", argc, argv, &i))) return 2;
            if (!cli_int("track", "--rounds", v, 1, 1000, &rounds)) return 2;
        } else if (!strcmp(a, "--ground")) {
            if (!(v = cli_value("track", argc, argv, &i))) return 2;
            if (!cli_double("track", "--ground", v, -32767, 32767, &ground)) return 2;
            use_ground = 1;
        } else if (!strcmp(a, "--no-correction")) {
            correct = 0;
        } else if (!strcmp(a, "--no-key-check")) {
            key_check = 0;
        } else if (!strcmp(a, "--quiet")) {
            r->quiet = 1;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "invanim track: unknown option '%s' (see invanim track --help)\n", a);
            return 2;
        } else if (!r->video) {
            r->video = a;
        } else {
            fprintf(stderr, "invanim track: one video only (see invanim track --help)\n");
            return 2;
        }
    }
    if (!r->video || !skel || !camarg || !r->kf_path || !outp) {
        fprintf(stderr, "invanim track: VIDEO.y4m, --skeleton, --camera, --keyframes and -o are "
                        "required (see invanim track --help)\n");
        return 2;
    }
    if (!strcmp(r->video, "-")) {
        fprintf(stderr, "invanim track: the video must be a file, not standard input (it is "
                        "read twice)\n");
        return 2;
    }
    if (ovl && !strcmp(ovl, outp)) {
        fprintf(stderr, "invanim track: -o and --overlay name the same file\n");
        return 2;
    }
    {
        int k = cli_camera_for("track", camarg, skel, NULL, &r->cam);
        if (k <= 0) return k ? 1 : 2;
    }
    {
        static const char *ins[4 + CLI_PRIOR_MAX_FILES];
        const char *outs[2];
        outs[0] = outp; outs[1] = ovl;
        ins[0] = r->video; ins[1] = skel; ins[2] = r->kf_path; ins[3] = shape_path;
        for (i = 0; i < po.n; i++) ins[4 + i] = po.paths[i];
        if (!cli_outputs_distinct("track", outs, 2, ins, 4 + po.n)) return 2;
    }
    if (!cli_read_bvh("track", skel, &r->s, &text, &len, &motion_at, &motion_line)) return 1;
    free(text); /* only the hierarchy is used */
    text = NULL;

    ia_body_shape_default(&r->s, &r->shape);
    if (shape_path) {
        size_t sl;
        int line;
        char *st_text = cli_read_text("track", shape_path, &sl);
        ia_status st;
        if (!st_text) goto done;
        st = ia_body_shape_parse(&r->s, st_text, sl, &r->shape, &line);
        free(st_text);
        if (st != IA_OK) {
            fprintf(stderr, "invanim track: %s:%d: unknown joint or bad radius\n", shape_path, line);
            goto done;
        }
    }
    if (!cli_read_keyframes("track", r->kf_path, &r->s, &r->kf)) goto done;
    if (!count_frames(r)) goto done;
    if (!check_keyframes(r)) goto done;

    ia_track_interval_default_params(&r->s, &r->ip);
    if (rounds) r->ip.rounds = rounds;
    r->ip.correct = correct;
    r->ip.check_keys = key_check;
    if (po.n) {
        if (!cli_prior_load("track", skel, &r->s, po.paths, po.n, &prior)) goto done;
        prior.pr.mode = po.mode;
        prior.pr.weight = ia_fix_from_double(po.weight);
        prior.pr.shrink = po.mode == IA_PRIOR_EIGEN ? ia_fix_from_double(IA_PRIOR_SHRINK) : 0;
        r->ip.frame.prior = &prior.pr;
    }
    if (use_ground) {
        r->ip.use_ground = 1;
        r->ip.ground_y = ia_fix_from_double(ground);
    }

    /* Frame Time: the video's rate, else the skeleton's (else 25 fps). */
    if (ia_y4m_open(&r->rd, r->video, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim track: %s\n", err);
        goto done;
    }
    r->rd_open = 1;
    if (header_has_rate(r->video) || r->s.frame_ns <= 0)
        r->s.frame_ns = (int64_t)floor(1e9 * r->rd.fps_den / r->rd.fps_num + 0.5);

    r->fs.luma_bytes = r->rd.luma_bytes;
    r->fs.chroma_bytes = ovl && r->rd.chroma == IA_Y4M_420 ? r->rd.chroma_bytes : 0;
    if (ovl) {
        r->draw_luma = (uint8_t *)malloc(r->fs.luma_bytes);
        r->draw_chroma = r->fs.chroma_bytes ? (uint8_t *)malloc(r->fs.chroma_bytes) : NULL;
        if (!r->draw_luma || (r->fs.chroma_bytes && !r->draw_chroma)) {
            oom();
            goto done;
        }
        if (ia_y4m_create(&r->ow, ovl, r->cam.width, r->cam.height, r->rd.chroma, r->rd.fps_num,
                          r->rd.fps_den, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim track: %s\n", err);
            goto done;
        }
        r->overlay = 1;
    }

    /* The BVH: a temporary beside the target, renamed into place at the end. */
    hl = ia_bvh_write_hierarchy(&r->s, r->nframes, NULL, 0) + 1;
    hier = (char *)malloc(hl);
    if (!hier) {
        oom();
        goto done;
    }
    ia_bvh_write_hierarchy(&r->s, r->nframes, hier, hl);
    if (!(r->out = cli_open_tmp("track", outp, &tmp))) goto done;
    fputs(hier, r->out);

    r->pg.on = !r->quiet && isatty(2);
    r->pg.total = r->nframes;
    r->pg.shown = -1;
    progress_show(&r->pg, 0, 1);
    if (!track_all(r)) goto done;
    progress_clear(&r->pg);

    failed = ferror(r->out) != 0 || fflush(r->out) != 0;
    if (failed) {
        fprintf(stderr, "invanim track: %s: write error\n", outp);
        goto done;
    }
    if (r->overlay && ia_y4m_commit(&r->ow, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim track: %s\n", err);
        goto done;
    }
    failed = !cli_commit_tmp("track", outp, r->out, tmp);
    r->out = NULL;
    tmp = NULL;
    if (failed) goto done;
    if (!r->quiet)
        fprintf(stderr, "invanim track: %d frames, %d keyframe%s, %d interval%s, %d rounds, worst "
                        "end drift %.3f, worst last change %.3f, mean residual %.2f, hidden %d, "
                        "contacts %d, %.1f s%s\n",
                r->nframes, r->kf.n, r->kf.n == 1 ? "" : "s", r->intervals,
                r->intervals == 1 ? "" : "s", r->rounds, r->worst_drift, r->worst_change,
                r->rms_frames ? r->rms_sum / r->rms_frames : 0.0, r->hidden, r->contacts,
                (cli_now_us() - t0) / 1e6,
                r->noconv ? "; warning: some corrections did not converge" : "");
    rc = 0;
done:
    cli_prior_free(&prior);
    progress_clear(&r->pg);
    if (r->out) cli_abort_tmp(r->out, tmp);
    else free(tmp);
    ia_y4m_abort(&r->ow);
    if (r->rd_open) ia_y4m_close(&r->rd);
    store_free(&r->fs);
    cli_keyframes_free(&r->kf);
    free(r->poses);
    free(r->rows);
    free(r->work);
    free(r->line);
    free(r->draw_luma);
    free(r->draw_chroma);
    free(hier);
    free(text);
    return rc;
}
