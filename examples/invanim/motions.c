/*
 * invanim motions DIR [--seed N] [--fps F]
 *
 * The built-in motions `make demo` watches: a 15-joint body performing three
 * actions (wave: the right arm up and the hand waving; raise: the left arm
 * up sideways and down; squat: knees bent, arms forward), each written as
 * BVH files in DIR:
 *
 *   train_LABEL_K.bvh   takes of each action (K = 1..6, --takes) to learn from:
 *                       rest, the action, rest
 *   sequence.bvh        a longer take of actions in a random order, each
 *                       a take of its own (other durations, amplitudes and
 *                       places than the training takes), rests between
 *   sequence.txt        the order (one label a line): what must be seen
 *   other.bvh           motion that is none of the three: idling, a bow, a
 *                       step to the side, a head turn; it ends as it starts,
 *                       so it loops (the soak test repeats it)
 *
 * Every take varies duration, amplitude, where the body stands and a slow
 * idle sway, from a seeded generator: the same seed gives the same files.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

#define PI 3.14159265358979323846

static const char motions_help[] =
    "usage: invanim motions DIR [--seed N] [--fps F] [--takes K]\n"
    "\n"
    "Write the built-in demo motions as BVH files into DIR (which must exist):\n"
    "train_{wave,raise,squat}_{1..K}.bvh, sequence.bvh with sequence.txt (its\n"
    "actions in order), and other.bvh (motion that is none of them).  Default\n"
    "seed 1, 25 frames per second, K = 6 takes of each action.\n"
    "\n"
    "Exit status: 0 ok, 1 when DIR is not an existing directory or a file cannot be\n"
    "written (each file is a temporary renamed into place: none is left half\n"
    "written), 2 bad usage.\n";

#define NJ 15
static const char skeleton_bvh[] =
    "HIERARCHY\n"
    "ROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Spine\n  {\n    OFFSET 0 12 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT Chest\n    {\n      OFFSET 0 18 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "      JOINT Neck\n      {\n        OFFSET 0 20 0\n        CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "        JOINT Head\n        {\n          OFFSET 0 8 0\n          CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "          End Site\n          {\n            OFFSET 0 18 0\n          }\n        }\n      }\n"
    "      JOINT LeftArm\n      {\n        OFFSET 18 16 0\n        CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "        JOINT LeftForeArm\n        {\n          OFFSET 0 -28 0\n          CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "          End Site\n          {\n            OFFSET 0 -30 0\n          }\n        }\n      }\n"
    "      JOINT RightArm\n      {\n        OFFSET -18 16 0\n        CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "        JOINT RightForeArm\n        {\n          OFFSET 0 -28 0\n          CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "          End Site\n          {\n            OFFSET 0 -30 0\n          }\n        }\n      }\n"
    "    }\n  }\n"
    "  JOINT LeftUpLeg\n  {\n    OFFSET 10 -4 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT LeftLeg\n    {\n      OFFSET 0 -44 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "      JOINT LeftFoot\n      {\n        OFFSET 0 -44 0\n        CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "        End Site\n        {\n          OFFSET 0 -6 14\n        }\n      }\n    }\n  }\n"
    "  JOINT RightUpLeg\n  {\n    OFFSET -10 -4 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT RightLeg\n    {\n      OFFSET 0 -44 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "      JOINT RightFoot\n      {\n        OFFSET 0 -44 0\n        CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "        End Site\n        {\n          OFFSET 0 -6 14\n        }\n      }\n    }\n  }\n"
    "}\n";

/* Joint order in the file (channels: the root's 6, then 3 each as Z X Y). */
enum { HIPS, SPINE, CHEST, NECK, HEAD, LARM, LFORE, RARM, RFORE, LUPLEG, LLEG, LFOOT, RUPLEG, RLEG, RFOOT };

typedef struct frame {
    double root[3];
    double rot[NJ][3]; /* Z X Y degrees */
} frame;

typedef struct take {
    frame *f;
    int n, cap;
} take;

static unsigned rng_state;
static double urand(void) /* [0, 1) */
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return (rng_state >> 8) / 16777216.0;
}
static double between(double a, double b) { return a + (b - a) * urand(); }

static frame *push(take *t)
{
    if (t->n == t->cap) {
        int nc = t->cap ? 2 * t->cap : 256;
        frame *nf = (frame *)realloc(t->f, sizeof(frame) * (size_t)nc);
        if (!nf) return NULL;
        t->f = nf;
        t->cap = nc;
    }
    memset(&t->f[t->n], 0, sizeof(frame));
    return &t->f[t->n++];
}

/* The idle body: standing at x, a slow sway (breathing, weight shifts),
 * periodic over SWAY_PERIOD frames (k: the frame's clock). */
#define SWAY_PERIOD 200
static void idle(frame *f, double x, double k)
{
    double w = 2 * PI / SWAY_PERIOD;
    f->root[0] = x + 0.6 * sin(w * k + 0.3);
    f->root[1] = 95.5;
    f->root[2] = 0;
    f->rot[SPINE][0] = 1.0 * sin(w * k);
    f->rot[CHEST][1] = 0.8 * sin(2 * w * k + 1.0);
    f->rot[NECK][1] = 0.6 * sin(w * k + 2.0);
    f->rot[LARM][0] = 6 + 0.8 * sin(3 * w * k + 0.5);
    f->rot[RARM][0] = -6 - 0.8 * sin(2 * w * k + 2.5);
    f->rot[LFORE][1] = -6;
    f->rot[RFORE][1] = -6;
}

static double smooth(double t) /* 0..1 -> 0..1, zero slope at the ends */
{
    if (t <= 0) return 0;
    if (t >= 1) return 1;
    return t * t * (3 - 2 * t);
}

/* 0 -> 1 -> 0 over u in 0..1: up in the first `r`, down in the last `r`. */
static double envelope(double u, double r)
{
    if (u < r) return smooth(u / r);
    if (u > 1 - r) return smooth((1 - u) / r);
    return 1;
}

static double clock_t0;

static int rest(take *t, double x, int frames)
{
    int k;
    for (k = 0; k < frames; k++) {
        frame *f = push(t);
        if (!f) return 0;
        idle(f, x, clock_t0++);
    }
    return 1;
}

/* One action (label) at x: duration and amplitude from the generator. */
static int action(take *t, const char *label, double x)
{
    int n, k;
    double amp = between(0.85, 1.12), cycles = between(2.0, 3.0), phase = between(0, 0.6);
    if (!strcmp(label, "wave")) n = (int)between(46, 64);
    else if (!strcmp(label, "raise")) n = (int)between(28, 42);
    else if (!strcmp(label, "squat")) n = (int)between(30, 44);
    else if (!strcmp(label, "bow")) n = (int)between(32, 44);
    else if (!strcmp(label, "step")) n = (int)between(26, 36);
    else n = (int)between(30, 40); /* turn */
    for (k = 0; k < n; k++) {
        double u = (k + 1.0) / n, e;
        frame *f = push(t);
        if (!f) return 0;
        idle(f, x, clock_t0++);
        if (!strcmp(label, "wave")) {
            double w = u < 0.25 || u > 0.8 ? 0 : sin((u - 0.25) / 0.55 * cycles * 2 * PI + phase);
            e = envelope(u, 0.25);
            f->rot[RARM][0] = -6 - e * 140 * amp;
            f->rot[RFORE][0] = -e * 25 + 28 * amp * w * envelope((u - 0.25) / 0.55, 0.15) * (u >= 0.25 && u <= 0.8);
        } else if (!strcmp(label, "raise")) {
            e = envelope(u, 0.5);
            f->rot[LARM][0] = 6 + e * 150 * amp;
            f->rot[LFORE][0] = e * 10;
        } else if (!strcmp(label, "squat")) {
            double bend;
            e = envelope(u, 0.45);
            bend = e * 70 * amp;
            f->rot[LUPLEG][1] = -bend;
            f->rot[RUPLEG][1] = -bend;
            f->rot[LLEG][1] = 2 * bend;
            f->rot[RLEG][1] = 2 * bend;
            f->rot[LFOOT][1] = -bend;
            f->rot[RFOOT][1] = -bend;
            f->root[1] -= 88 * (1 - cos(bend * PI / 180));
            f->rot[SPINE][1] = -0.3 * bend;
            f->rot[LARM][1] = -e * 75 * amp;
            f->rot[RARM][1] = -e * 75 * amp;
        } else if (!strcmp(label, "bow")) {
            e = envelope(u, 0.45);
            f->rot[SPINE][1] = -e * 25 * amp;
            f->rot[CHEST][1] += -e * 20 * amp;
            f->rot[NECK][1] += -e * 10;
        } else if (!strcmp(label, "step")) {
            e = envelope(u, 0.5);
            f->root[0] += 18 * amp * e;
            f->rot[LUPLEG][0] = 12 * sin(u * PI) * amp;
            f->rot[RUPLEG][0] = -4 * sin(u * PI);
        } else {
            e = envelope(u, 0.4);
            f->rot[NECK][2] += 50 * amp * e;
            f->rot[HEAD][2] += 15 * amp * e;
        }
    }
    return 1;
}

static int write_bvh(const char *dir, const char *name, const take *t, int fps)
{
    char path[1024];
    size_t cap = strlen(skeleton_bvh) + 64 + (size_t)t->n * (NJ * 3 + 3) * 12, len;
    char *buf = (char *)malloc(cap);
    int k, j, ok;
    if (!buf) { fprintf(stderr, "invanim motions: out of memory\n"); return 0; }
    len = (size_t)snprintf(buf, cap, "%sMOTION\nFrames: %d\nFrame Time: %.6f\n", skeleton_bvh, t->n, 1.0 / fps);
    for (k = 0; k < t->n; k++) {
        const frame *f = &t->f[k];
        len += (size_t)snprintf(buf + len, cap - len, "%.4f %.4f %.4f", f->root[0], f->root[1], f->root[2]);
        for (j = 0; j < NJ; j++)
            len += (size_t)snprintf(buf + len, cap - len, " %.4f %.4f %.4f", f->rot[j][0], f->rot[j][1], f->rot[j][2]);
        len += (size_t)snprintf(buf + len, cap - len, "\n");
    }
    snprintf(path, sizeof path, "%s/%s", dir, name);
    ok = cli_write_atomic("motions", path, buf, len);
    free(buf);
    return ok;
}

int ia_cmd_motions(int argc, char **argv)
{
    const char *dir = NULL, *v;
    static const char *labels[3] = {"wave", "raise", "squat"};
    int seed = 1, fps = 25, i, k, rc = 1, takes = 6;
    take t;
    char name[64], order[512];
    size_t olen = 0;
    memset(&t, 0, sizeof t);
    if (cli_wants_help(argc, argv)) { fputs(motions_help, stdout); return 0; }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--seed")) {
            if (!(v = cli_value("motions", argc, argv, &i)) || !cli_int("motions", "--seed", v, 0, 1000000, &seed)) return 2;
        } else if (!strcmp(argv[i], "--takes")) {
            if (!(v = cli_value("motions", argc, argv, &i)) || !cli_int("motions", "--takes", v, 1, 50, &takes)) return 2;
        } else if (!strcmp(argv[i], "--fps")) {
            if (!(v = cli_value("motions", argc, argv, &i)) || !cli_int("motions", "--fps", v, 1, 240, &fps)) return 2;
        } else if (argv[i][0] == '-' || dir) {
            fprintf(stderr, "invanim motions: unknown argument %s (see invanim motions --help)\n", argv[i]);
            return 2;
        } else {
            dir = argv[i];
        }
    }
    if (!dir) { fprintf(stderr, "usage: invanim motions DIR [--seed N] [--fps F] [--takes K]\n"); return 2; }
    {
        struct stat sb;
        if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
            fprintf(stderr, "invanim motions: %s: %s (DIR must be an existing directory: mkdir -p %s)\n", dir,
                    stat(dir, &sb) != 0 ? strerror(errno) : "not a directory", dir);
            return 1;
        }
    }
    rng_state = 2654435761u * (unsigned)(seed + 1);
    clock_t0 = (int)between(0, SWAY_PERIOD);
    for (i = 0; i < 3; i++)
        for (k = 1; k <= takes; k++) {
            double x = between(-12, 12);
            t.n = 0;
            if (!rest(&t, x, (int)between(12, 20)) || !action(&t, labels[i], x) || !rest(&t, x, (int)between(16, 24)))
                goto out;
            snprintf(name, sizeof name, "train_%s_%d.bvh", labels[i], k);
            if (!write_bvh(dir, name, &t, fps)) goto out;
        }
    /* the sequence: each action twice, in a shuffled order, no label twice running */
    {
        int seq[6] = {0, 0, 1, 1, 2, 2}, ok = 0, tries;
        double x = between(-8, 8);
        for (tries = 0; tries < 100 && !ok; tries++) {
            for (i = 5; i > 0; i--) {
                int j = (int)(urand() * (i + 1)), s = seq[i];
                seq[i] = seq[j];
                seq[j] = s;
            }
            ok = 1;
            for (i = 1; i < 6; i++)
                if (seq[i] == seq[i - 1]) ok = 0;
        }
        t.n = 0;
        if (!rest(&t, x, 15)) goto out;
        for (i = 0; i < 6; i++) {
            if (!action(&t, labels[seq[i]], x) || !rest(&t, x, (int)between(14, 24))) goto out;
            olen += (size_t)snprintf(order + olen, sizeof order - olen, "%s\n", labels[seq[i]]);
        }
        if (!write_bvh(dir, "sequence.bvh", &t, fps)) goto out;
        {
            char path[1024];
            snprintf(path, sizeof path, "%s/sequence.txt", dir);
            if (!cli_write_atomic("motions", path, order, olen)) goto out;
        }
    }
    /* other motion: idling, a bow, a step aside, a head turn; it ends where
     * it starts (the sway's clock too: a whole number of its periods), so it
     * loops */
    {
        double x = 0;
        t.n = 0;
        clock_t0 = 0;
        if (!rest(&t, x, 30) || !action(&t, "bow", x) || !rest(&t, x, 25) || !action(&t, "step", x) ||
            !rest(&t, x, 25) || !action(&t, "turn", x) ||
            !rest(&t, x, 30 + (SWAY_PERIOD - (t.n + 30) % SWAY_PERIOD) % SWAY_PERIOD))
            goto out;
        if (!write_bvh(dir, "other.bvh", &t, fps)) goto out;
    }
    printf("motions: %s: train_{wave,raise,squat}_{1..%d}.bvh, sequence.bvh (%s), other.bvh\n", dir, takes, "see sequence.txt");
    rc = 0;
out:
    free(t.f);
    return rc;
}
