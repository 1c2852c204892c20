/*
 * invanim warp IN.bvh -o OUT.bvh [--amplitude A] [--speed S]
 *
 * A motion as another performer might do it: larger or smaller, faster or
 * slower.  Amplitude is taken about the clip's own mean pose, joint by
 * joint, in the moving frame: with M_j the mean of joint j's rotation
 * relative to its parent over the clip (the rotation minimising the summed
 * squared geodesic distance, found by a few steps of the Karcher iteration)
 * and d = log(M_j^T R_j(t)) the rotation vector of the frame's deviation,
 * the warped rotation is M_j exp(A d).  A = 1 gives the clip back, A = 0 its
 * mean pose, A = 1.3 the same swings 30% wider about the same centre.  The
 * root's rotation and every position channel are kept (where the actor
 * goes and faces is not what a style changes; and the eigenplane removes
 * both).  Speed resamples time: output frame k is the input at time k S
 * (frames), rotations slerped and positions linear between the two input
 * frames around it (ia_pose_interpolate), so S = 2 plays twice as fast in
 * half the frames.  The Frame Time is kept.
 *
 * warp_clip() is the whole transform on frames in memory, for learn's use.
 */
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char warp_help[] =
    "usage: invanim warp IN.bvh -o OUT.bvh [--amplitude A] [--speed S]\n"
    "\n"
    "Write IN's motion larger or smaller and faster or slower, as another performer\n"
    "might move: a synthesised variation of a take (learn templates from it, render it).\n"
    "\n"
    "  --amplitude A   every joint's rotation relative to its parent (the root's\n"
    "                  excepted) swings A times as far about the joint's mean\n"
    "                  rotation over the clip, in the rotation-vector sense:\n"
    "                  M exp(A log(M^T R)).  0..4, default 1\n"
    "  --window W      the mean taken over W seconds around each frame instead of\n"
    "                  the whole clip: A then scales the quick swings (a wave's\n"
    "                  strokes) and keeps the slow course (raising the arm to wave).\n"
    "                  0 (the whole clip, default)..60\n"
    "  --speed S       time scaled: output frame k is the input at frame k*S, the\n"
    "                  pose slerped between the two frames around it; (N-1)/S + 1\n"
    "                  frames (rounded down).  0.125..8, default 1\n"
    "  -o OUT.bvh      the output: IN's HIERARCHY and Frame Time (a temporary\n"
    "                  renamed into place; - for stdout)\n"
    "\n"
    "The root's rotation and all position channels are kept (resampled with the\n"
    "rest): where the actor goes and faces is not changed.  Euler angles continue\n"
    "the previous row's, in each joint's channel order.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (messages name FILE:LINE; no output file is\n"
    "left), 2 bad usage.\n";

/* The Karcher mean of n rotations (stride between them, in poses): start
 * at the first, step by the mean rotation vector of the deviations. */
static void warp_mean(const ia_pose *p, int n, int j, ia_rot3 *m)
{
    int it, f;
    *m = p[0].rot[j];
    for (it = 0; it < 8; it++) {
        double sx = 0, sy = 0, sz = 0;
        ia_vec3 w;
        ia_rot3 mt, d, e;
        ia_rot3_transpose(m, &mt);
        for (f = 0; f < n; f++) {
            ia_vec3 v;
            ia_rot3_mul(&mt, &p[f].rot[j], &d);
            v = ia_rot3_to_rotvec(&d);
            sx += ia_fix_to_double(v.x);
            sy += ia_fix_to_double(v.y);
            sz += ia_fix_to_double(v.z);
        }
        w = ia_vec3_make(ia_fix_from_double(sx / n), ia_fix_from_double(sy / n),
                         ia_fix_from_double(sz / n));
        ia_rot3_from_rotvec(&e, w);
        ia_rot3_mul(m, &e, m);
        ia_rot3_orthonormalize(m);
        if (sx * sx + sy * sy + sz * sz < 1e-10 * (double)n * n) break;
    }
}

/* The mean of joint j's rotations over frames f-h..f+h (clipped to the
 * clip): two Karcher steps from frame f's own rotation. */
static void warp_local_mean(const ia_pose *p, int n, int j, int f, int h, ia_rot3 *m)
{
    int it, g, a = f - h < 0 ? 0 : f - h, b = f + h > n - 1 ? n - 1 : f + h;
    *m = p[f].rot[j];
    for (it = 0; it < 2; it++) {
        double sx = 0, sy = 0, sz = 0;
        ia_rot3 mt, d, e;
        ia_rot3_transpose(m, &mt);
        for (g = a; g <= b; g++) {
            ia_vec3 v;
            ia_rot3_mul(&mt, &p[g].rot[j], &d);
            v = ia_rot3_to_rotvec(&d);
            sx += ia_fix_to_double(v.x);
            sy += ia_fix_to_double(v.y);
            sz += ia_fix_to_double(v.z);
        }
        ia_rot3_from_rotvec(&e, ia_vec3_make(ia_fix_from_double(sx / (b - a + 1)),
                                             ia_fix_from_double(sy / (b - a + 1)),
                                             ia_fix_from_double(sz / (b - a + 1))));
        ia_rot3_mul(m, &e, m);
        ia_rot3_orthonormalize(m);
    }
}

int warp_clip(const ia_skeleton *s, const ia_fix *in, int n, double amp, double speed, int window,
              ia_fix *out, int *nout)
{
    ia_pose *p = NULL, q;
    ia_fix *prev = NULL;
    ia_fix a = ia_fix_from_double(amp);
    int j, f, k, m;

    if (n < 1) return 0;
    m = (int)((double)(n - 1) / speed + 1e-9) + 1;
    p = (ia_pose *)malloc((size_t)n * sizeof *p);
    if (!p) return 0;
    for (f = 0; f < n; f++) ia_pose_from_channels(s, in + (size_t)f * (size_t)s->nchannels, &p[f]);
    if (amp != 1.0) {
        ia_rot3 *lm = window > 0 ? (ia_rot3 *)malloc((size_t)n * sizeof *lm) : NULL;
        if (window > 0 && !lm) {
            free(p);
            return 0;
        }
        for (j = 0; j < s->njoints; j++) {
            ia_rot3 mj, mt, d;
            if (s->j[j].parent < 0 || !s->j[j].has_rot) continue;
            if (window > 0)
                for (f = 0; f < n; f++) warp_local_mean(p, n, j, f, window / 2, &lm[f]);
            else
                warp_mean(p, n, j, &mj);
            for (f = 0; f < n; f++) {
                ia_vec3 v;
                if (window > 0) mj = lm[f];
                ia_rot3_transpose(&mj, &mt);
                ia_rot3_mul(&mt, &p[f].rot[j], &d);
                v = ia_vec3_scale(ia_rot3_to_rotvec(&d), a);
                ia_rot3_from_rotvec(&d, v);
                ia_rot3_mul(&mj, &d, &p[f].rot[j]);
            }
        }
        free(lm);
    }
    for (k = 0; k < m; k++) {
        double t = (double)k * speed;
        int f0 = (int)t;
        ia_fix *row = out + (size_t)k * (size_t)s->nchannels;
        if (f0 >= n - 1) {
            f0 = n - 1;
            t = f0;
        }
        if (t - f0 < 1e-9)
            q = p[f0];
        else
            ia_pose_interpolate(s, &p[f0], &p[f0 + 1], ia_fix_from_double(t - f0), &q);
        ia_pose_to_channels(s, &q, prev, row);
        /* channels that are not rotations: interpolated from the input values */
        for (j = 0; j < s->njoints; j++) {
            int c;
            for (c = 0; c < s->j[j].nchannels; c++) {
                int ch = s->j[j].channel[c], idx = s->j[j].first_channel + c;
                if (ch <= IA_CH_ZPOS) {
                    const ia_fix *r0 = in + (size_t)f0 * (size_t)s->nchannels;
                    if (t - f0 < 1e-9)
                        row[idx] = r0[idx];
                    else {
                        double v0 = ia_fix_to_double(r0[idx]);
                        double v1 = ia_fix_to_double(r0[idx + s->nchannels]);
                        row[idx] = ia_fix_from_double(v0 + (v1 - v0) * (t - f0));
                    }
                }
            }
        }
        /* a joint left as it was keeps its channels exactly */
        if (amp == 1.0 && t - f0 < 1e-9)
            memcpy(row, in + (size_t)f0 * (size_t)s->nchannels, (size_t)s->nchannels * sizeof *row);
        prev = row;
    }
    *nout = m;
    free(p);
    return 1;
}

int warp_frames(const ia_skeleton *s, double window_s)
{
    double ft = s->frame_ns > 0 ? (double)s->frame_ns * 1e-9 : 1.0 / 30;
    int w;
    if (window_s <= 0) return 0;
    w = (int)(window_s / ft + 0.5);
    return w < 2 ? 2 : w;
}

int ia_cmd_warp(int argc, char **argv)
{
    static ia_skeleton s;
    const char *inp = NULL, *out = NULL;
    char *text = NULL, *buf = NULL;
    size_t len, motion_at, n = 0, cap, row;
    int motion_line, i, rc = 1, nin = 0, nout = 0, capf = 0;
    double amp = 1.0, speed = 1.0, window = 0.0;
    ia_fix *in = NULL, *outv = NULL;
    ia_bvh_reader rd;
    ia_bvh_error err;

    if (cli_wants_help(argc, argv)) {
        fputs(warp_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (!(out = cli_value("warp", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--amplitude")) {
            const char *v = cli_value("warp", argc, argv, &i);
            if (!v || !cli_double("warp", "--amplitude", v, 0.0, 4.0, &amp)) return 2;
        } else if (!strcmp(argv[i], "--window")) {
            const char *v = cli_value("warp", argc, argv, &i);
            if (!v || !cli_double("warp", "--window", v, 0.0, 60.0, &window)) return 2;
        } else if (!strcmp(argv[i], "--speed")) {
            const char *v = cli_value("warp", argc, argv, &i);
            if (!v || !cli_double("warp", "--speed", v, 0.125, 8.0, &speed)) return 2;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim warp: unknown option '%s' (see invanim warp --help)\n", argv[i]);
            return 2;
        } else if (!inp) {
            inp = argv[i];
        } else {
            fprintf(stderr, "invanim warp: one input BVH only (see invanim warp --help)\n");
            return 2;
        }
    }
    if (!inp || !out) {
        fprintf(stderr, "invanim warp: %s needed (see invanim warp --help)\n",
                !inp ? "an input BVH is" : "-o OUT.bvh is");
        return 2;
    }
    if (!cli_outputs_distinct("warp", &out, 1, &inp, 1)) return 2;
    if (!cli_read_bvh("warp", inp, &s, &text, &len, &motion_at, &motion_line)) return 1;
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    for (;;) {
        ia_status st;
        if (nin == capf) {
            ia_fix *g;
            capf = capf ? capf * 2 : 256;
            g = (ia_fix *)realloc(in, (size_t)capf * ((size_t)s.nchannels + 1) * sizeof *in);
            if (!g) {
                fprintf(stderr, "invanim warp: out of memory\n");
                goto done;
            }
            in = g;
        }
        st = ia_bvh_next_frame(&rd, &s, in + (size_t)nin * (size_t)s.nchannels, &err);
        if (st == IA_ERR_EOF) break;
        if (st != IA_OK) {
            fprintf(stderr, "invanim warp: %s:%d: %s\n", inp, err.line, err.msg);
            goto done;
        }
        nin++;
    }
    if (nin < 1) {
        fprintf(stderr, "invanim warp: %s: no MOTION frame to warp\n", inp);
        goto done;
    }
    outv = (ia_fix *)malloc(((size_t)((double)(nin - 1) / speed) + 2) * ((size_t)s.nchannels + 1) *
                            sizeof *outv);
    if (!outv || !warp_clip(&s, in, nin, amp, speed, warp_frames(&s, window), outv, &nout)) {
        fprintf(stderr, "invanim warp: out of memory\n");
        goto done;
    }
    s.nframes = nout;
    row = (size_t)s.nchannels * 16 + 2;
    cap = ia_bvh_write_hierarchy(&s, nout, NULL, 0) + 1 + row * (size_t)nout;
    if (!(buf = (char *)malloc(cap))) {
        fprintf(stderr, "invanim warp: out of memory\n");
        goto done;
    }
    n = ia_bvh_write_hierarchy(&s, nout, buf, cap);
    for (i = 0; i < nout; i++) {
        size_t w = ia_bvh_write_frame(&s, outv + (size_t)i * (size_t)s.nchannels, buf + n, cap - n);
        if (w >= cap - n) {
            fprintf(stderr, "invanim warp: internal error: row %d does not fit\n", i);
            goto done;
        }
        n += w;
    }
    if (!cli_write_atomic("warp", out, buf, n)) goto done;
    rc = 0;
done:
    free(buf);
    free(outv);
    free(in);
    free(text);
    return rc;
}
