/*
 * invanim learn-sound -o MODEL CLIP.bvh:SOUND.wav ... [--sound-order M]
 *                     [--motion-order N] [--beat] [--harmonics H] [--no-onset]
 *                     [--drive] [--no-wrap]
 *
 * The paper's 5.3: learn eq. (10) per channel of a body's motion from
 * clips with their sound (the core's ia_sam_learn), into a model file
 * (invanim-sound-model 1) that invanim dance generates from.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char learn_sound_help[] =
    "usage: invanim learn-sound -o MODEL CLIP.bvh:SOUND.wav ... [--sound-order M]\n"
    "                           [--motion-order N] [--beat] [--harmonics H] [--no-onset]\n"
    "                           [--drive] [--no-wrap]\n"
    "\n"
    "Learn how a body moves with sound: for every channel y of the clips' BVH\n"
    "motion (joint angles and the root's height; the root's horizontal position\n"
    "is held at its mean) the paper's eq. (10),\n"
    "\n"
    "  y_t = a0 + a1 x_t + ... + aM x_t^M + b1 y_{t-1} + ... + bN y_{t-N}\n"
    "\n"
    "with x_t the sound's power over video frame t (the sum of its squared\n"
    "samples, full scale 1), by least squares over every frame of every clip.\n"
    "Each SOUND.wav starts with its clip (sample 0 is frame 0); the frames\n"
    "both cover are used.  --beat adds three inputs of the sound to every\n"
    "channel: its onset strength and the cosine and sine of its beat phase\n"
    "(ia_sound), so a motion can follow the beat and not only the loudness.\n"
    "--harmonics H adds the cosine and sine of 2, .., H times the beat phase\n"
    "(the beat's harmonics: a motion twice or three times per beat); it and\n"
    "--no-onset (the beat phase's inputs without the onset) imply --beat.\n"
    "\n"
    "--drive fits for generation rather than for the next frame: the inputs'\n"
    "part alone first (its free-running error), then the motion terms on what\n"
    "it leaves, so the motion terms colour the motion around the drive and do\n"
    "not wash it out (eq. (10)'s one-step fit lets the past values explain\n"
    "almost everything).  The model file is then invanim-sound-model 2.\n"
    "\n"
    "Rotations are taken within half a turn of their circular mean over the\n"
    "clips (the same joint rotations: positions solved frame to frame, as by\n"
    "invanim ik, can drift whole turns about a bone), and the equations that\n"
    "span a frame where a channel passes the half turn are left out; --no-wrap\n"
    "models the values as they are.\n"
    "\n"
    "A channel whose motion terms would diverge (roots past 0.995) is damped\n"
    "until they do not, and counted in damped= (and the model's damped line).\n"
    "Every clip must have the first one's channels (the same skeleton).\n"
    "\n"
    "  --sound-order M   powers of x, 0..4 (default 2, the paper's)\n"
    "  --motion-order N  past values, 0..8 (default 0, the paper's)\n"
    "  --beat            the onset and beat-phase inputs\n"
    "  --harmonics H     beat-phase harmonics 1..3 (default 1)\n"
    "  --no-onset        the beat phase's inputs without the onset\n"
    "  --drive           the drive form (fitted for free-running generation)\n"
    "  --no-wrap         rotations as they are, not within half a turn of their mean\n"
    "\n"
    "Prints `clips=K frames=F channels=C damped=D`.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (FILE:LINE named), 2 bad usage.\n";

int ia_cmd_learn_sound(int argc, char **argv)
{
    const char *opath = NULL, *v;
    int m = 2, n = 0, beat = 0, i, nclips = 0, c, rc = 1, total = 0, harm = 1, onset = 1, drive = 0, wrap = 1;
    unsigned char **skips = NULL;
    ia_fix **uall = NULL;
    char **bvhp = NULL, **wavp = NULL;
    ia_sam_clip *clips = NULL;
    ia_fix **ys = NULL, **xs = NULL, **us = NULL;
    static cli_sound_model md;
    memset(&md, 0, sizeof md);
    if (cli_wants_help(argc, argv)) {
        fputs(learn_sound_help, stdout);
        return 0;
    }
    bvhp = (char **)calloc((size_t)argc, sizeof *bvhp);
    wavp = (char **)calloc((size_t)argc, sizeof *wavp);
    if (!bvhp || !wavp) goto done;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (!(opath = cli_value("learn-sound", argc, argv, &i))) { rc = 2; goto done; }
        } else if (!strcmp(argv[i], "--sound-order")) {
            if (!(v = cli_value("learn-sound", argc, argv, &i)) ||
                !cli_int("learn-sound", "--sound-order", v, 0, IA_SAM_MAX_M, &m)) { rc = 2; goto done; }
        } else if (!strcmp(argv[i], "--motion-order")) {
            if (!(v = cli_value("learn-sound", argc, argv, &i)) ||
                !cli_int("learn-sound", "--motion-order", v, 0, IA_SAM_MAX_N, &n)) { rc = 2; goto done; }
        } else if (!strcmp(argv[i], "--beat")) {
            beat = 1;
        } else if (!strcmp(argv[i], "--harmonics")) {
            if (!(v = cli_value("learn-sound", argc, argv, &i)) ||
                !cli_int("learn-sound", "--harmonics", v, 1, CLI_SOUND_HARM, &harm)) { rc = 2; goto done; }
            beat = 1;
        } else if (!strcmp(argv[i], "--no-onset")) {
            onset = 0;
            beat = 1;
        } else if (!strcmp(argv[i], "--drive")) {
            drive = 1;
        } else if (!strcmp(argv[i], "--no-wrap")) {
            wrap = 0;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim learn-sound: unknown option '%s' (see invanim learn-sound --help)\n", argv[i]);
            rc = 2;
            goto done;
        } else {
            char *colon = strrchr(argv[i], ':');
            if (!colon || colon == argv[i] || !colon[1]) {
                fprintf(stderr, "invanim learn-sound: '%s': expected CLIP.bvh:SOUND.wav\n", argv[i]);
                rc = 2;
                goto done;
            }
            bvhp[nclips] = (char *)malloc((size_t)(colon - argv[i]) + 1);
            if (!bvhp[nclips]) goto done;
            memcpy(bvhp[nclips], argv[i], (size_t)(colon - argv[i]));
            bvhp[nclips][colon - argv[i]] = 0;
            wavp[nclips++] = colon + 1;
        }
    }
    if (!opath || !nclips) {
        fprintf(stderr, "invanim learn-sound: need -o MODEL and at least one CLIP.bvh:SOUND.wav (see invanim learn-sound --help)\n");
        rc = 2;
        goto done;
    }
    {
        const char *outs[1] = {opath};
        const char **ins = (const char **)calloc((size_t)nclips * 2, sizeof *ins);
        int ok;
        if (!ins) goto done;
        for (i = 0; i < nclips; i++) ins[2 * i] = bvhp[i], ins[2 * i + 1] = wavp[i];
        ok = cli_outputs_distinct("learn-sound", outs, 1, ins, 2 * nclips);
        free(ins);
        if (!ok) goto done;
    }
    clips = (ia_sam_clip *)calloc((size_t)nclips, sizeof *clips);
    ys = (ia_fix **)calloc((size_t)nclips, sizeof *ys);
    xs = (ia_fix **)calloc((size_t)nclips, sizeof *xs);
    us = (ia_fix **)calloc((size_t)nclips, sizeof *us);
    uall = (ia_fix **)calloc((size_t)nclips, sizeof *uall);
    skips = (unsigned char **)calloc((size_t)nclips, sizeof *skips);
    if (!clips || !ys || !xs || !us || !uall || !skips) goto done;
    md.onset = beat ? onset : 0;
    md.harm = beat ? harm : 0;
    for (i = 0; i < nclips; i++) {
        static ia_skeleton s;
        char *text;
        size_t len, at;
        int line, f, nf, cap;
        ia_bvh_reader rd;
        ia_bvh_error be;
        ia_status st;
        double fps;
        if (!cli_read_bvh("learn-sound", bvhp[i], &s, &text, &len, &at, &line)) goto done;
        if (i == 0) {
            md.skel = s;
            md.sam.nch = s.nchannels;
            md.fps = s.frame_ns > 0 ? 1e9 / (double)s.frame_ns : 25;
        } else if (s.nchannels != md.skel.nchannels || s.njoints != md.skel.njoints) {
            fprintf(stderr, "invanim learn-sound: %s: %d nodes and %d channels, %s has %d and %d (one skeleton for all clips)\n",
                    bvhp[i], s.njoints, s.nchannels, bvhp[0], md.skel.njoints, md.skel.nchannels);
            free(text);
            goto done;
        }
        fps = s.frame_ns > 0 ? 1e9 / (double)s.frame_ns : 25;
        if (fps < md.fps * 0.999 || fps > md.fps * 1.001) {
            fprintf(stderr, "invanim learn-sound: %s: %.3f frames per second, %s has %.3f\n", bvhp[i], fps, bvhp[0], md.fps);
            free(text);
            goto done;
        }
        cap = s.nframes > 0 ? s.nframes : 1;
        ys[i] = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)cap * (size_t)s.nchannels);
        if (!ys[i]) {
            free(text);
            goto done;
        }
        ia_bvh_reader_init(&rd, text, len, at, line);
        for (f = 0; f < cap; f++) {
            st = ia_bvh_next_frame(&rd, &s, ys[i] + (size_t)f * s.nchannels, &be);
            if (st == IA_ERR_EOF) break;
            if (st != IA_OK) {
                fprintf(stderr, "invanim learn-sound: %s:%d: %s\n", bvhp[i], be.line, be.msg);
                free(text);
                goto done;
            }
        }
        free(text);
        if (!cli_sound_inputs("learn-sound", wavp[i], md.fps, beat, &xs[i], beat ? &uall[i] : NULL, &nf, NULL)) goto done;
        clips[i].nframes = f < nf ? f : nf;
        if (beat) {
            /* the model's inputs out of all */
            int t;
            us[i] = (ia_fix *)malloc(sizeof(ia_fix) * ((size_t)clips[i].nframes * (size_t)(md.onset + 2 * md.harm) + 1));
            if (!us[i]) goto done;
            for (t = 0; t < clips[i].nframes; t++)
                cli_sound_pick(&md, uall[i] + (size_t)t * CLI_SOUND_NU, us[i] + (size_t)t * (md.onset + 2 * md.harm));
        }
        clips[i].x = xs[i];
        clips[i].u = beat ? us[i] : NULL;
        clips[i].y = ys[i];
        total += clips[i].nframes;
    }
    md.sam.m = m;
    md.sam.n = n;
    md.sam.nu = beat ? md.onset + 2 * md.harm : 0;
    md.sam.form = drive ? IA_SAM_DRIVE : IA_SAM_EQ10;
    md.ch = (ia_sam_channel *)calloc((size_t)md.sam.nch, sizeof *md.ch);
    md.hold = (int *)calloc((size_t)md.sam.nch, sizeof *md.hold);
    md.lo = (ia_fix *)calloc((size_t)md.sam.nch, sizeof *md.lo);
    md.hi = (ia_fix *)calloc((size_t)md.sam.nch, sizeof *md.hi);
    if (!md.ch || !md.hold || !md.lo || !md.hi) goto done;
    md.sam.ch = md.ch;
    /* the root's horizontal position is held */
    for (c = 0; c < md.skel.j[0].nchannels; c++)
        if (md.skel.j[0].channel[c] == IA_CH_XPOS || md.skel.j[0].channel[c] == IA_CH_ZPOS)
            md.hold[md.skel.j[0].first_channel + c] = 1;
    if (wrap) {
        /* rotations within half a turn of their circular mean; a frame
         * where one passes the half turn is marked (its equations left out) */
        int j, k, q, t;
        for (q = 0; q < nclips; q++) {
            skips[q] = (unsigned char *)calloc((size_t)clips[q].nframes * (size_t)md.sam.nch + 1, 1);
            if (!skips[q]) goto done;
            clips[q].skip = skips[q];
        }
        for (j = 0; j < md.skel.njoints; j++)
            for (k = 0; k < md.skel.j[j].nchannels; k++) {
                double sc = 0, cc = 0, mu;
                c = md.skel.j[j].first_channel + k;
                if (md.skel.j[j].channel[k] < IA_CH_XROT) continue;
                for (q = 0; q < nclips; q++)
                    for (t = 0; t < clips[q].nframes; t++) {
                        double a = ia_fix_to_double(ys[q][(size_t)t * md.sam.nch + c]) * (3.14159265358979323846 / 180);
                        sc += sin(a), cc += cos(a);
                    }
                mu = (sc == 0 && cc == 0) ? 0 : atan2(sc, cc) * (180 / 3.14159265358979323846);
                for (q = 0; q < nclips; q++) {
                    double prevturn = 0;
                    for (t = 0; t < clips[q].nframes; t++) {
                        ia_fix *yv = &ys[q][(size_t)t * md.sam.nch + c];
                        double a = ia_fix_to_double(*yv), turn = floor((a - mu + 180) / 360);
                        *yv = ia_fix_from_double(a - 360 * turn);
                        if (t > 0 && turn != prevturn) skips[q][(size_t)t * md.sam.nch + c] = 1;
                        prevturn = turn;
                    }
                }
            }
    }
    for (c = 0; c < md.sam.nch; c++) {
        int q, t, first = 1;
        for (q = 0; q < nclips; q++)
            for (t = 0; t < clips[q].nframes; t++) {
                ia_fix yv = clips[q].y[(size_t)t * md.sam.nch + c];
                if (first || yv < md.lo[c]) md.lo[c] = yv;
                if (first || yv > md.hi[c]) md.hi[c] = yv;
                first = 0;
            }
    }
    {
        ia_status st = ia_sam_learn(&md.sam, clips, nclips);
        if (st != IA_OK) {
            fprintf(stderr, "invanim learn-sound: %s (%d frames in %d clips for %d coefficients a channel)\n",
                    st == IA_ERR_ARG ? "too few frames to learn from" : ia_strerror(st), total, nclips,
                    1 + m + n + md.sam.nu);
            goto done;
        }
    }
    md.clips = nclips;
    md.frames = total;
    if (!cli_write_sound_model("learn-sound", opath, &md)) goto done;
    printf("clips=%d frames=%d channels=%d damped=%d\n", nclips, total, md.sam.nch, md.sam.damped);
    rc = 0;
done:
    for (i = 0; i < nclips; i++) {
        free(bvhp[i]);
        if (ys) free(ys[i]);
        if (xs) free(xs[i]);
        if (us) free(us[i]);
        if (uall) free(uall[i]);
        if (skips) free(skips[i]);
    }
    free(uall);
    free(skips);
    free(bvhp);
    free(wavp);
    free(clips);
    free(ys);
    free(xs);
    free(us);
    free(md.ch);
    free(md.hold);
    free(md.lo);
    free(md.hi);
    return rc;
}
