/*
 * invanim keyframes KF.txt --skeleton S.bvh -o OUT.bvh [--only]
 *
 * A keyframe file (what fit writes and track reads) as a BVH motion to look
 * at: one MOTION row per frame from 0 to the last keyframe's index, each
 * keyframe's row its values as given, the frames between two keyframes the
 * interpolated pose (ia_pose_interpolate: rotations slerped, positions
 * linear), frames before the first keyframe holding it.  --only writes the
 * keyframes alone, one row each, in file order.
 */
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char keyframes_help[] =
    "usage: invanim keyframes KF.txt --skeleton S.bvh -o OUT.bvh [--only]\n"
    "\n"
    "Turn a keyframe file (as invanim fit writes it and invanim track reads it) into a\n"
    "BVH motion: the skeleton's HIERARCHY and one MOTION row per frame 0..L, L the\n"
    "last keyframe's index, so BVH frame i is video frame i.  A keyframe's row is its\n"
    "values as given; the frames between two keyframes are the poses interpolated\n"
    "between them (every joint's rotation slerped, positions linear; Euler angles\n"
    "continuing the previous row's); frames before the first keyframe hold it.\n"
    "\n"
    "  KF.txt          keyframes: one a line, the frame index followed by every\n"
    "                  channel value in the BVH's channel order; `#` comments;\n"
    "                  indices strictly increasing\n"
    "  --skeleton S.bvh the skeleton (its HIERARCHY and Frame Time; its MOTION rows\n"
    "                  are not used)\n"
    "  -o OUT.bvh      the output (a temporary renamed into place; - for stdout)\n"
    "  --only          just the keyframes, one row each in file order (indices may\n"
    "                  then be in any order)\n"
    "\n"
    "Frame Time: the skeleton's (1/30 s when it has none).\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (messages name FILE:LINE; no output file is\n"
    "left), 2 bad usage.\n";

int ia_cmd_keyframes(int argc, char **argv)
{
    static ia_skeleton s;
    static ia_pose pa, pb, pi;
    const char *kfp = NULL, *skel = NULL, *out = NULL;
    char *text = NULL, *buf = NULL;
    size_t len, motion_at, n = 0, cap, row;
    int motion_line, i, k, rc = 1, only = 0, nrows;
    ia_fix *values = NULL, *prev = NULL;
    cli_keyframes kf;

    memset(&kf, 0, sizeof kf);
    if (cli_wants_help(argc, argv)) {
        fputs(keyframes_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--skeleton")) {
            if (!(skel = cli_value("keyframes", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "-o")) {
            if (!(out = cli_value("keyframes", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--only")) {
            only = 1;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim keyframes: unknown option '%s' (see invanim keyframes --help)\n",
                    argv[i]);
            return 2;
        } else if (!kfp) {
            kfp = argv[i];
        } else {
            fprintf(stderr, "invanim keyframes: one keyframe file only (see invanim keyframes --help)\n");
            return 2;
        }
    }
    if (!kfp || !skel || !out) {
        fprintf(stderr, "invanim keyframes: %s needed (see invanim keyframes --help)\n",
                !kfp ? "a keyframe file is" : !skel ? "--skeleton is" : "-o OUT.bvh is");
        return 2;
    }
    {
        const char *ins[2];
        ins[0] = kfp; ins[1] = skel;
        if (!cli_outputs_distinct("keyframes", &out, 1, ins, 2)) return 2;
    }
    if (!cli_read_bvh("keyframes", skel, &s, &text, &len, &motion_at, &motion_line)) return 1;
    if (!cli_read_keyframes("keyframes", kfp, &s, &kf)) goto done;
    if (!only)
        for (k = 1; k < kf.n; k++)
            if (kf.frame[k] <= kf.frame[k - 1]) {
                fprintf(stderr, "invanim keyframes: %s:%d: frame index %ld after %ld (line %d): indices "
                                "must increase (or use --only)\n",
                        kfp, kf.line[k], kf.frame[k], kf.frame[k - 1], kf.line[k - 1]);
                goto done;
            }
    if (!only && kf.frame[kf.n - 1] >= 1000000) {
        fprintf(stderr, "invanim keyframes: %s:%d: frame index %ld: more than 1000000 rows to write "
                        "(use --only)\n", kfp, kf.line[kf.n - 1], kf.frame[kf.n - 1]);
        goto done;
    }
    nrows = only ? kf.n : (int)kf.frame[kf.n - 1] + 1;
    s.nframes = nrows;
    if (s.frame_ns <= 0) s.frame_ns = 33333333;
    values = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *values);
    prev = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *prev);
    row = (size_t)s.nchannels * 16 + 2; /* a row's bytes at most: "-32767.999985 " each */
    cap = ia_bvh_write_hierarchy(&s, nrows, NULL, 0) + 1 + row * (size_t)nrows;
    buf = (char *)malloc(cap);
    if (!values || !prev || !buf) {
        fprintf(stderr, "invanim keyframes: out of memory\n");
        goto done;
    }
    n = ia_bvh_write_hierarchy(&s, nrows, buf, cap);
    for (i = 0, k = 0; i < nrows; i++) {
        const ia_fix *kv;
        size_t w;
        if (only) {
            kv = kf.values + (size_t)i * (size_t)s.nchannels;
            memcpy(values, kv, (size_t)s.nchannels * sizeof *values);
        } else {
            while (k < kf.n && kf.frame[k] < i) k++;
            /* k: the first keyframe at or after frame i */
            if (kf.frame[k] == i || k == 0) {
                kv = kf.values + (size_t)k * (size_t)s.nchannels;
                memcpy(values, kv, (size_t)s.nchannels * sizeof *values);
            } else {
                long f0 = kf.frame[k - 1], f1 = kf.frame[k];
                ia_fix t = ia_fix_from_double((double)(i - f0) / (double)(f1 - f0));
                ia_pose_from_channels(&s, kf.values + (size_t)(k - 1) * (size_t)s.nchannels, &pa);
                ia_pose_from_channels(&s, kf.values + (size_t)k * (size_t)s.nchannels, &pb);
                ia_pose_interpolate(&s, &pa, &pb, t, &pi);
                ia_pose_to_channels(&s, &pi, prev, values);
            }
        }
        w = ia_bvh_write_frame(&s, values, buf + n, cap - n);
        if (w >= cap - n) {
            fprintf(stderr, "invanim keyframes: internal error: row %d does not fit\n", i);
            goto done;
        }
        n += w;
        memcpy(prev, values, (size_t)s.nchannels * sizeof *values);
    }
    if (!cli_write_atomic("keyframes", out, buf, n)) goto done;
    rc = 0;
done:
    cli_keyframes_free(&kf);
    free(buf);
    free(values);
    free(prev);
    free(text);
    return rc;
}
