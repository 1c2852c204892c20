/*
 * invanim learn -o MODEL FILE:LABEL ...      learn the KL axes and templates
 * invanim classify MODEL FILE ...            FILE LABEL score, per file
 * invanim plot MODEL FILE[:LABEL] ... -o OUT.svg   trajectories on the eigenplane
 *
 * The paper's chapter 4.1: poses projected onto the strongest KL axes draw
 * a trajectory per motion, recognised as handwriting is.  FILE is a .bvh
 * pose clip or a .txt 2-D trajectory (`x y` lines); a model holds one kind.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "ia_y4m.h"

/* The default time weight of pose clips and videos (ia_match_params):
 * 0.5, from leave-one-style-out folds on Bandai Namco's four styles (any
 * value from 0.3 to 0.9 gave the same held-out accuracy; 0, pure arc
 * length, lost the small, long waves of the feminine style). */
#define LEARN_TIME_WEIGHT 0.5
/* --reject auto for pose clips and videos: the largest relative score
 * (over the classes' pooled spread) still accepted. */
#define LEARN_REJECT_POSES 5.0
#define LEARN_REJECT_FLOW 10.0
#define LEARN_REJECT_MARGIN 2.0 /* the largest F a fold of bench_styles needs (1.80), rounded up: tuned on all four styles */
/* Videos: the cells over the action's motion box (ia_flow_params.box),
 * and motion that matched nothing kept open for 60 quiet frames (two
 * seconds: arms held overhead for a moment are one action). */
#define LEARN_BOX 0
#define LEARN_BOX_REST 60
/* Box-mode videos: 6 quiet frames end an action (a pause of 4 at the top
 * of a raise is no end), a 24 x 18 grid (a thin arm far away still crosses
 * its points) and 4 KL axes; chosen on renders of Bandai Namco's styles. */
#define LEARN_BOX_HOLD 6
#define LEARN_BOX_GRID_X 24
#define LEARN_BOX_GRID_Y 18
#define LEARN_BOX_AXES 4
/* Box-mode videos: an action is accepted when its duration and motion
 * box lie within its class's training range widened this many times
 * (ia_rec_model.gate). */
#define LEARN_GATE 2.0
#define LEARN_SMOOTH 0

static const char learn_help[] =
    "usage: invanim learn -o MODEL FILE:LABEL ... [--axes K] [--points N] [--band B]\n"
    "                     [--dir-weight W] [--no-motion] [--reject T|rel:T|auto[:F]|loo[:F]|margin[:F]|none]\n"
    "                     [--roi x,y,w,h] [--grid NxM] [--cells NxM] [--magnitude W]\n"
    "                     [--encoding positions|rotations] [--time-weight W]\n"
    "                     [--box] [--gate G] [--smooth N] [--size-band B]\n"
    "\n"
    "Learn a trajectory recogniser.  FILE is a .bvh pose clip (then the KL axes\n"
    "of every clip's pose vectors are learned too, and each clip becomes its\n"
    "trajectory on the first K axes; K = 2, the eigenplane, by default), a .y4m\n"
    "video of one action (a flow model for invanim watch: the clip's longest\n"
    "stretch of motion, its flow descriptors summed over time, on the KL axes of\n"
    "every clip's descriptors) or a 2-D trajectory in a .txt file (`x y` a line,\n"
    "`#` comments).  Every FILE is one template of LABEL; LABEL `none` marks\n"
    "negative examples (footage of no action: what nears them is rejected).\n"
    "\n"
    "  -o MODEL        the model (text, `invanim-model 1`; written to a temporary\n"
    "                  file renamed into place)\n"
    "  --axes K        KL axes a trajectory uses (1..8, default 2, the eigenplane;\n"
    "                  --box videos 4)\n"
    "  --points N      points a trajectory is resampled to (2..64, default 32)\n"
    "  --band B        elastic matching band (default 4; -1: none)\n"
    "  --dir-weight W  weight of the directions in the match (default 0.05)\n"
    "  --roi x,y,w,h   videos: the region watched (kept in the model as watch's\n"
    "                  default, with the first clip's frame size, so watch and\n"
    "                  classify scale it to other frames; default the whole frame)\n"
    "  --grid NxM      videos: LK points across and down the region (10x8;\n"
    "                  --box: 24x18)\n"
    "  --cells NxM     videos: descriptor cells (3x3; 2 values each)\n"
    "  --magnitude W   videos: the K axes again as channels matched unscaled, the\n"
    "                  first axis's spread made W times a shape's (default 1; 0:\n"
    "                  none), so that a small motion does not pass for a larger\n"
    "                  one of the same shape\n"
    "  --size-band B   videos with magnitude channels: score the shape alone and\n"
    "                  take a class only when the clip's size (the magnitude\n"
    "                  channels' RMS) lies within its templates' sizes widened B\n"
    "                  times each way (B >= 1; default 0: off)\n"
    ;
/* (C99 caps a string literal at 4095 bytes: the help comes in two) */
static const char learn_help2[] =
    "  --box           videos: the cells over each action's motion box, the flow\n"
    "                  in the box's height, so the descriptor follows the person\n"
    "                  (where they stand, how large they are); the clip's motion\n"
    "                  from its first moving frame to its last is the template\n"
    "                  (pauses of up to 120 frames included); watch ends an\n"
    "                  action after 6 quiet frames and keeps motion that\n"
    "                  matched nothing open 60\n"
    "  --gate G        --box videos: accept an action only when its duration and\n"
    "                  motion box (width over height, height over the region's)\n"
    "                  lie within its class's training range widened G times\n"
    "                  (default 2; 0: no gate)\n"
    "  --smooth N      --box videos: average the path over 2N+1 frames first\n"
    "                  (default 0)\n"
    "  --encoding E    pose clips: the pose vector is each joint's position\n"
    "                  relative to the pelvis in its heading frame over the\n"
    "                  body's size (positions, the default when a joint hangs\n"
    "                  below the pelvis), or each joint's rotation relative\n"
    "                  to its parent (rotations)\n"
    "  --time-weight W how far the points' spacing moves from arc length\n"
    "                  towards time, 0..1 (default 0.5 for pose clips and\n"
    "                  --box videos, else 0)\n"
    "  --no-motion     pose clips: the KL axes alone, without the two motion\n"
    "                  channels (the heading turned since the clip began, the\n"
    "                  forward speed), which tell walking straight from turning\n"
    "  --reject T      scores above T classify as `none`; rel:T: a score over its\n"
    "                  class's spread (its templates' mean distance to their\n"
    "                  nearest other) above T; `auto` (the default): pose clips\n"
    "                  and --box videos: every class's spread made the mean of\n"
    "                  them (the pooled spread) and T = 5 (--box videos: 10;\n"
    "                  auto:F: F); other\n"
    "                  videos and 2-D trajectories: rel: with T 1.5 (videos) or\n"
    "                  3 times (auto:F: F times) the worst leave-one-out\n"
    "                  template; both when every class has two or more\n"
    "                  templates, else never; loo[:F]: that last rule for any\n"
    "                  kind; margin[:F]: a score over its class's margin (its\n"
    "                  templates' mean distance to the nearest template of\n"
    "                  another class) above F (default 2) is rejected;\n"
    "                  `none`: never\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (the message names FILE:LINE), 2 bad usage.\n";

static const char classify_help[] =
    "usage: invanim classify MODEL FILE ... [--detail] [--check MODEL2]\n"
    "\n"
    "FILE: what the model was learned from: a .bvh pose clip, a .txt 2-D\n"
    "trajectory (`x y` a line) or a .y4m video (a flow model).\n"
    "\n"
    "Prints `FILE LABEL score` per file, in order: the best class and its\n"
    "elastic distance (6 decimals); LABEL is `none` when the score passes the\n"
    "model's rejection threshold.  --detail adds `nearest=LABEL` (the best class\n"
    "even when rejected), `relative=R` (the score over that class's spread),\n"
    "`second=D` (the next class's distance), `frames=N` (the clip's length, or\n"
    "its action's), `box=ASPECT,HEIGHT` (a --box video model: the action's\n"
    "motion box, width over height and height over the region's) and\n"
    "`scores=LABEL:D,...` (every class's distance).\n"
    "\n"
    "--check MODEL2: a second model of the same classes (say learned with more\n"
    "--axes) checks each label: the file's score in MODEL2 for the class MODEL\n"
    "names, over that class's spread when MODEL2's rejection is relative, must\n"
    "be within MODEL2's threshold, or the label is `none`; --detail adds\n"
    "`check=R` (that score).  MODEL names, MODEL2 rejects: the eigenplane\n"
    "tells the classes apart best, more axes tell what is none of them.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input, 2 bad usage.\n";

static const char plot_help[] =
    "usage: invanim plot MODEL FILE[:LABEL] ... -o OUT.svg\n"
    "\n"
    "Draws each file's trajectory on the model's eigenplane (the first two KL\n"
    "axes for pose clips, the plane itself for 2-D trajectories), one colour\n"
    "per label (the one given, else the one classify finds), like the paper's\n"
    "Fig. 7; a dot marks each start.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input, 2 bad usage.\n";

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && !strcmp(s + a - b, suf);
}

/* A .txt trajectory: `x y` lines.  *pts malloc'd (n rows of 2). */
static int read_txt(const char *sub, const char *path, ia_fix **pts, int *n)
{
    size_t len, i = 0;
    int line = 0, cap = 0;
    char *t = cli_read_text(sub, path, &len);
    *pts = NULL;
    *n = 0;
    if (!t) return 0;
    while (i < len) {
        size_t e = i;
        char *end;
        double x, y;
        line++;
        while (e < len && t[e] != '\n') e++;
        t[e] = 0;
        while (t[i] == ' ' || t[i] == '\t' || t[i] == '\r') i++;
        if (t[i] && t[i] != '#') {
            /* two numbers (cli_double_text), then nothing or a comment */
            size_t f0 = i, f1, g0, g1;
            while (t[i] && t[i] != ' ' && t[i] != '\t' && t[i] != '\r' && t[i] != '#') i++;
            f1 = i;
            while (t[i] == ' ' || t[i] == '\t' || t[i] == '\r') i++;
            g0 = i;
            while (t[i] && t[i] != ' ' && t[i] != '\t' && t[i] != '\r' && t[i] != '#') i++;
            g1 = i;
            end = t + i;
            while (*end == ' ' || *end == '\t' || *end == '\r') end++;
            if ((*end && *end != '#') || cli_double_text(t + f0, f1 - f0, -16383.99, 16383.99, &x) != CLI_NUM_OK ||
                cli_double_text(t + g0, g1 - g0, -16383.99, 16383.99, &y) != CLI_NUM_OK)
                goto bad;
            if (*n == cap) {
                ia_fix *np;
                cap = cap ? cap * 2 : 256;
                np = (ia_fix *)realloc(*pts, sizeof(ia_fix) * 2 * (size_t)cap);
                if (!np) { fprintf(stderr, "invanim %s: out of memory\n", sub); goto fail; }
                *pts = np;
            }
            (*pts)[2 * *n] = ia_fix_from_double(x);
            (*pts)[2 * *n + 1] = ia_fix_from_double(y);
            (*n)++;
        }
        i = e + 1;
    }
    free(t);
    if (!*n) {
        fprintf(stderr, "invanim %s: %s: no `x y` line\n", sub, path);
        free(*pts);
        *pts = NULL;
        return 0;
    }
    return 1;
bad:
    fprintf(stderr, "invanim %s: %s:%d: expected `x y` (two numbers below 16384 in magnitude)\n", sub, path, line);
fail:
    free(t);
    free(*pts);
    *pts = NULL;
    return 0;
}

/* A .bvh clip's frames: the rotations its pose vector encodes (before the
 * references: nframes x l->njoints), the pelvis's heading and world
 * position per frame, under layout l (made from this clip with
 * lay_from_clip, else found by the model's joint names).  All malloc'd. */
typedef struct clip_frames {
    int n;
    int vdim;           /* pose vector values a frame */
    ia_rot3 *rot;
    ia_fix *heading;
    ia_vec3 *pos;
    ia_fix *posvec;     /* the position encoding (n rows of vdim), or NULL */
} clip_frames;

static void clip_free(clip_frames *c)
{
    free(c->rot); free(c->heading); free(c->pos); free(c->posvec);
    memset(c, 0, sizeof *c);
}

static int read_bvh_frames(const char *sub, const char *path, ia_rec_model *m, ia_posevec_layout *l,
                           int lay_from_clip, clip_frames *c)
{
    static ia_skeleton s;
    static ia_pose pose;
    static ia_xform world[INVANIM_MAX_JOINTS];
    char *text = NULL;
    size_t len, at;
    int line, f, j;
    ia_bvh_reader rd;
    ia_bvh_error err;
    ia_fix *values = NULL, size = 0;
    memset(c, 0, sizeof *c);
    if (!cli_read_bvh(sub, path, &s, &text, &len, &at, &line)) return 0;
    if (s.nframes < 2) {
        fprintf(stderr, "invanim %s: %s: a clip needs 2 or more frames\n", sub, path);
        free(text);
        return 0;
    }
    if (lay_from_clip) {
        if (ia_posevec_layout_default(&s, INVANIM_KL_MAX_DIM, l) != IA_OK ||
            l->njoints > INVANIM_REC_MAX_POSE_JOINTS) {
            fprintf(stderr, "invanim %s: %s: more than %d joints for a pose vector\n", sub, path,
                    INVANIM_REC_MAX_POSE_JOINTS);
            free(text);
            return 0;
        }
        m->njoints = l->njoints;
        for (j = 0; j < l->njoints; j++) strcpy(m->joint[j], s.j[l->joint[j]].name);
        if (l->njoints < 2) m->encoding = IA_REC_ROTATIONS; /* no joint below the pelvis to place */
    } else if (ia_rec_pose_layout(m, &s, l) != IA_OK) {
        fprintf(stderr, "invanim %s: %s: the skeleton lacks a joint of the model (", sub, path);
        for (j = 0; j < m->njoints; j++) fprintf(stderr, "%s%s", j ? " " : "", m->joint[j]);
        fprintf(stderr, ")\n");
        free(text);
        return 0;
    }
    values = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)(s.nchannels + 1));
    c->rot = (ia_rot3 *)malloc(sizeof(ia_rot3) * (size_t)l->njoints * (size_t)s.nframes);
    c->heading = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)s.nframes);
    c->pos = (ia_vec3 *)malloc(sizeof(ia_vec3) * (size_t)s.nframes);
    c->vdim = m->encoding == IA_REC_POSITIONS ? 3 * (l->njoints - 1) : l->dim;
    if (m->encoding == IA_REC_POSITIONS && l->njoints < 2) {
        fprintf(stderr, "invanim %s: %s: the position encoding needs a joint below the pelvis\n", sub, path);
        goto fail;
    }
    if (m->encoding == IA_REC_POSITIONS)
        c->posvec = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)c->vdim * (size_t)s.nframes);
    if (!values || !c->rot || !c->heading || !c->pos || (m->encoding == IA_REC_POSITIONS && !c->posvec)) {
        fprintf(stderr, "invanim %s: out of memory\n", sub);
        goto fail;
    }
    ia_bvh_reader_init(&rd, text, len, at, line);
    for (f = 0; f < s.nframes; f++) {
        if (ia_bvh_next_frame(&rd, &s, values, &err) != IA_OK) {
            fprintf(stderr, "invanim %s: %s:%d: %s\n", sub, path, err.line, err.msg);
            goto fail;
        }
        ia_pose_from_channels(&s, values, &pose);
        ia_posevec_rotations(&s, l, &pose, c->rot + (size_t)f * l->njoints, &c->heading[f]);
        ia_fk(&s, &pose, world);
        c->pos[f] = world[l->pelvis].t;
        if (f == 0) size = ia_posevec_size(&s, l, world);
        if (c->posvec) ia_posevec_positions(l, world, c->heading[f], size, c->posvec + (size_t)f * c->vdim);
    }
    c->n = s.nframes;
    free(values);
    free(text);
    return 1;
fail:
    free(values);
    free(text);
    clip_free(c);
    return 0;
}

/* Pose vectors of a clip's frames (n rows of c->vdim): the position
 * encoding, or the rotations under l's references. */
static ia_fix *clip_vectors(const ia_posevec_layout *l, const clip_frames *c)
{
    ia_fix *v = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)c->vdim * (size_t)c->n);
    int f, j;
    if (!v) return NULL;
    if (c->posvec) {
        memcpy(v, c->posvec, sizeof(ia_fix) * (size_t)c->vdim * (size_t)c->n);
        return v;
    }
    for (f = 0; f < c->n; f++)
        for (j = 0; j < l->njoints; j++) {
            ia_rot3 rt, t;
            ia_vec3 r;
            ia_rot3_transpose(&l->ref[j], &rt);
            ia_rot3_mul(&rt, &c->rot[(size_t)f * l->njoints + j], &t);
            r = ia_rot3_to_rotvec(&t);
            v[(size_t)f * l->dim + 3 * j] = r.x;
            v[(size_t)f * l->dim + 3 * j + 1] = r.y;
            v[(size_t)f * l->dim + 3 * j + 2] = r.z;
        }
    return v;
}

/* A clip's trajectory in the model's space (n rows of m->dim): the KL
 * axes, then the motion channels. */
static ia_fix *clip_trajectory(const ia_rec_model *m, const ia_posevec_layout *l, const clip_frames *c)
{
    int axes = m->dim - 2 * m->motion, f;
    ia_fix *v = clip_vectors(l, c), *t = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)m->dim * (size_t)c->n);
    if (!v || !t) { free(v); free(t); return NULL; }
    for (f = 0; f < c->n; f++) ia_kl_project(&m->kl, v + (size_t)f * c->vdim, axes, t + (size_t)f * m->dim);
    if (m->motion) ia_rec_motion_channels(m, c->heading, c->pos, c->n, t + axes, m->dim);
    free(v);
    return t;
}

/* A flow path's trajectory: the KL axes, then (magnitude) the same
 * coordinates scaled, n rows of m->dim (malloc'd). */
static ia_fix *flow_trajectory(const ia_rec_model *m, const ia_fix *rows, int n, int dim)
{
    int k = m->flow.magnitude > 0 ? m->dim / 2 : m->dim, j, a;
    ia_fix *t = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)m->dim * (size_t)n);
    if (!t) return NULL;
    for (j = 0; j < n; j++) {
        ia_fix *y = t + (size_t)j * m->dim;
        ia_kl_project(&m->kl, rows + (size_t)j * dim, k, y);
        if (m->flow.magnitude > 0)
            for (a = 0; a < k; a++) y[k + a] = ia_fix_mul(y[a], m->flow.magnitude);
    }
    return t;
}

/* A file's trajectory in the model's space: n rows of m->dim (malloc'd). */
static int file_trajectory(const char *sub, const char *mpath, const char *path, ia_rec_model *m, ia_fix **traj, int *n,
                           ia_fix *box)
{
    if (m->kind == IA_REC_FLOW) {
        ia_fix *rows;
        int dim;
        if (!ends_with(path, ".y4m")) {
            fprintf(stderr, "invanim %s: %s: the model is of videos (.y4m files)\n", sub, path);
            return 0;
        }
        {
            /* the model's region on this clip's frames (scaled when it was
             * learned on frames of another size) */
            ia_y4m_reader yr;
            char yerr[IA_ERRMSG];
            int roi[4], w, h;
            if (ia_y4m_open(&yr, path, yerr, sizeof yerr) != IA_OK) {
                fprintf(stderr, "invanim %s: %s\n", sub, yerr);
                return 0;
            }
            w = yr.width;
            h = yr.height;
            ia_y4m_close(&yr);
            if (!cli_model_roi(sub, mpath, &m->flow, path, w, h, roi)) return 0;
            if (m->flow.roi[2] <= 0) roi[0] = roi[1] = roi[2] = roi[3] = 0; /* none: the whole frame, as before */
            if (!cli_flow_path(sub, path, &m->flow, roi, &rows, n, &dim, box)) return 0;
        }
        *traj = flow_trajectory(m, rows, *n, dim);
        if (!*traj) { free(rows); fprintf(stderr, "invanim %s: out of memory\n", sub); return 0; }
        free(rows);
        return 1;
    }
    if (m->kind == IA_REC_STROKES) {
        if (!ends_with(path, ".txt")) {
            fprintf(stderr, "invanim %s: %s: the model is of 2-D trajectories (.txt files)\n", sub, path);
            return 0;
        }
        return read_txt(sub, path, traj, n);
    } else {
        static ia_posevec_layout l;
        clip_frames c;
        if (!ends_with(path, ".bvh")) {
            fprintf(stderr, "invanim %s: %s: the model is of pose clips (.bvh files)\n", sub, path);
            return 0;
        }
        if (!read_bvh_frames(sub, path, m, &l, 0, &c)) return 0;
        *traj = clip_trajectory(m, &l, &c);
        *n = c.n;
        clip_free(&c);
        if (!*traj) { fprintf(stderr, "invanim %s: out of memory\n", sub); return 0; }
        return 1;
    }
}

int cli_read_rec_model(const char *sub, const char *path, ia_rec_model *m)
{
    size_t len;
    int line;
    char *t = cli_read_file(sub, path, &len);
    ia_rec_error e;
    ia_status st;
    if (!t) return 0;
    st = ia_rec_model_parse_ex(t, len, m, &e);
    free(t);
    line = e.line;
    if (st != IA_OK) {
        fprintf(stderr, "invanim %s: %s:%d: not a valid invanim-model 1 file (%s)\n", sub, path, line, e.msg);
        return 0;
    }
    return 1;
}

static ia_rec_model model; /* about 60 KB: not on the stack */

int ia_cmd_learn(int argc, char **argv)
{
    const char *out = NULL, *v, *reject = "auto";
    int axes = -1, i, n = 0, rc = 1, kind = -1, total = 0, f, motion = 1, vdim = 0, encoding = IA_REC_POSITIONS;
    double time_weight = -1;
    int loo = 0, margin = 0;
    int box = LEARN_BOX;
    double gate = LEARN_GATE;
    int smooth = LEARN_SMOOTH;
    clip_frames *clips = NULL;
    ia_match_params mp;
    char **file = NULL, **label = NULL;
    ia_fix **vec = NULL;
    int *nf = NULL;
    ia_fix *asp = NULL;
    int **seglen = NULL, *nseg = NULL;
    ia_posevec_layout lay;
    ia_fix *all = NULL;
    static ia_rec_traj tr;
    double rej = -1;
    int flow_roi[4] = {0, 0, 0, 0}, grid[2] = {0, 0}, cells[2] = {0, 0};
    double magnitude = 1.0, auto_factor = 0, size_band = 0;
    if (cli_wants_help(argc, argv)) { fputs(learn_help, stdout); fputs(learn_help2, stdout); return 0; }
    ia_match_default_params(&mp);
    file = (char **)calloc((size_t)argc, sizeof *file);
    label = (char **)calloc((size_t)argc, sizeof *label);
    vec = (ia_fix **)calloc((size_t)argc, sizeof *vec);
    nf = (int *)calloc((size_t)argc, sizeof *nf);
    asp = (ia_fix *)calloc(2 * (size_t)argc, sizeof *asp);
    seglen = (int **)calloc((size_t)argc, sizeof *seglen);
    nseg = (int *)calloc((size_t)argc, sizeof *nseg);
    if (!file || !label || !vec || !nf || !asp || !seglen || !nseg) goto out;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        double d;
        if (!strcmp(a, "-o")) {
            if (!(out = cli_value("learn", argc, argv, &i))) { rc = 2; goto out; }
        } else if (!strcmp(a, "--axes")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_int("learn", a, v, 1, INVANIM_TRAJ_MAX_DIM, &axes)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--points")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_int("learn", a, v, 2, INVANIM_TRAJ_POINTS, &mp.points)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--band")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_int("learn", a, v, -1, INVANIM_TRAJ_POINTS, &mp.band)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--dir-weight")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_double("learn", a, v, 0, 100, &d)) { rc = 2; goto out; }
            mp.dir_weight = ia_fix_from_double(d);
        } else if (!strcmp(a, "--reject")) {
            if (!(reject = cli_value("learn", argc, argv, &i))) { rc = 2; goto out; }
            loo = !strncmp(reject, "loo", 3) && (!reject[3] || reject[3] == ':');
            margin = !strncmp(reject, "margin", 6) && (!reject[6] || reject[6] == ':');
            if (!strncmp(reject, "auto:", 5) || !strncmp(reject, "loo:", 4) || !strncmp(reject, "margin:", 7)) {
                if (!cli_double("learn", a, strchr(reject, ':') + 1, 0.1, 30000, &auto_factor)) { rc = 2; goto out; }
            } else if (loo || margin) { /* 3 (videos 1.5) times the worst leave-one-out */
            } else if (strcmp(reject, "auto") && strcmp(reject, "none") &&
                !cli_double("learn", a, strncmp(reject, "rel:", 4) ? reject : reject + 4, 0, 30000, &rej)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--no-motion")) {
            motion = 0;
        } else if (!strcmp(a, "--box")) {
            box = 1;
        } else if (!strcmp(a, "--smooth")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_int("learn", a, v, 0, IA_WATCH_MAX_SMOOTH, &smooth)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--gate")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_double("learn", a, v, 0, 1000, &gate)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--no-box")) {
            box = 0;
        } else if (!strcmp(a, "--encoding")) {
            if (!(v = cli_value("learn", argc, argv, &i))) { rc = 2; goto out; }
            if (!strcmp(v, "positions")) encoding = IA_REC_POSITIONS;
            else if (!strcmp(v, "rotations")) encoding = IA_REC_ROTATIONS;
            else {
                fprintf(stderr, "invanim learn: --encoding %s: expected positions or rotations\n", v);
                rc = 2;
                goto out;
            }
        } else if (!strcmp(a, "--time-weight")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_double("learn", a, v, 0, 1, &time_weight)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--size-band")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_double("learn", a, v, 0, 1000, &size_band)) { rc = 2; goto out; }
            if (size_band > 0 && size_band < 1) {
                fprintf(stderr, "invanim learn: --size-band %s: expected 0 (off) or a ratio of at least 1\n", v);
                rc = 2;
                goto out;
            }
        } else if (!strcmp(a, "--magnitude")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_double("learn", a, v, 0, 100, &magnitude)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--roi")) {
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_parse_roi("learn", v, flow_roi)) { rc = 2; goto out; }
        } else if (!strcmp(a, "--grid") || !strcmp(a, "--cells")) {
            int *g = a[2] == 'g' ? grid : cells, lim = a[2] == 'g' ? INVANIM_WATCH_MAX_POINTS : INVANIM_WATCH_MAX_CELLS;
            if (!(v = cli_value("learn", argc, argv, &i)) || !cli_pair("learn", a, v, 1, lim, lim, g)) { rc = 2; goto out; }
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "invanim learn: unknown option %s (see invanim learn --help)\n", a);
            rc = 2;
            goto out;
        } else {
            char *c = strrchr(a, ':');
            int k;
            if (!c || c == a || !c[1]) {
                fprintf(stderr, "invanim learn: %s: expected FILE:LABEL\n", a);
                rc = 2;
                goto out;
            }
            if (!cli_label_ok("learn", a, c + 1)) { rc = 2; goto out; }
            k = ends_with(a, ".txt") ? IA_REC_STROKES : -1;
            file[n] = (char *)malloc((size_t)(c - a) + 1);
            if (!file[n]) goto out;
            memcpy(file[n], a, (size_t)(c - a));
            file[n][c - a] = 0;
            label[n] = c + 1;
            k = ends_with(file[n], ".txt") ? IA_REC_STROKES : ends_with(file[n], ".bvh") ? IA_REC_POSES
                : ends_with(file[n], ".y4m") ? IA_REC_FLOW : -1;
            if (k < 0 || (kind >= 0 && k != kind)) {
                fprintf(stderr, "invanim learn: %s: every FILE must be a .bvh clip, every one a .y4m video, or every one a .txt trajectory\n", file[n]);
                rc = 2;
                goto out;
            }
            kind = k;
            n++;
        }
    }
    if (!out || !n) {
        fprintf(stderr, "usage: invanim learn -o MODEL FILE:LABEL ... (see invanim learn --help)\n");
        rc = 2;
        goto out;
    }
    if (!cli_outputs_distinct("learn", &out, 1, (const char *const *)file, n)) { rc = 2; goto out; }
    if (axes < 0) axes = kind == IA_REC_FLOW && box ? LEARN_BOX_AXES : 2; /* the eigenplane */
    if (time_weight < 0) time_weight = kind == IA_REC_POSES || (kind == IA_REC_FLOW && box) ? LEARN_TIME_WEIGHT : 0;
    mp.time_weight = ia_fix_from_double(time_weight);
    if (kind == IA_REC_POSES && motion) mp.shape = axes;
    if (kind == IA_REC_FLOW && magnitude > 0) mp.shape = axes;
    ia_rec_model_init(&model, (ia_rec_kind)kind,
                      kind == IA_REC_STROKES ? 2 : kind == IA_REC_FLOW ? axes * (magnitude > 0 ? 2 : 1) : axes + 2 * motion,
                      &mp);
    model.motion = kind == IA_REC_POSES && motion;
    if (size_band > 0) {
        if (kind != IA_REC_FLOW || magnitude <= 0) {
            fprintf(stderr, "invanim learn: --size-band needs videos and magnitude channels (--magnitude W > 0)\n");
            rc = 2;
            goto out;
        }
        model.size_band = ia_fix_from_double(size_band); /* spreads and scores of the shape alone */
    }
    if (kind == IA_REC_POSES) model.encoding = encoding;
    if (kind == IA_REC_STROKES) {
        for (i = 0; i < n; i++) {
            if (!read_txt("learn", file[i], &vec[i], &nf[i])) goto out;
            total += nf[i];
        }
    } else if (kind == IA_REC_FLOW) {
        /* each clip's longest action as a descriptor path; KL axes of every
         * path's rows; each path projected is a template */
        int dim = 0, j;
        size_t bytes;
        void *work;
        ia_status st;
        ia_fix *rows[1];
        ia_flow_default_params(&model.flow);
        memcpy(model.flow.roi, flow_roi, sizeof flow_roi);
        if (flow_roi[2] > 0) { /* the frame size the region is given in: watch tells other frames */
            ia_y4m_reader yr;
            char yerr[IA_ERRMSG];
            if (ia_y4m_open(&yr, file[0], yerr, sizeof yerr) != IA_OK) {
                fprintf(stderr, "invanim learn: %s\n", yerr);
                goto out;
            }
            model.flow.roi_frame[0] = yr.width;
            model.flow.roi_frame[1] = yr.height;
            ia_y4m_close(&yr);
        }
        if (grid[0]) { model.flow.grid_x = grid[0]; model.flow.grid_y = grid[1]; }
        if (cells[0]) { model.flow.cells_x = cells[0]; model.flow.cells_y = cells[1]; }
        if (box) {
            model.flow.box = 1;
            model.flow.max_rest = LEARN_BOX_REST;
            model.flow.hold = LEARN_BOX_HOLD;
            model.flow.smooth = smooth;
            if (!grid[0]) { model.flow.grid_x = LEARN_BOX_GRID_X; model.flow.grid_y = LEARN_BOX_GRID_Y; }
        }
        for (i = 0; i < n; i++) {
            if (box && !strcmp(label[i], IA_REC_NONE)) {
                /* negative footage: each stretch of its motion, as watch cuts
                 * it, is a template of the negative class */
                if (!cli_flow_segments("learn", file[i], &model.flow, model.flow.roi, &vec[i], &seglen[i], &nseg[i], &dim))
                    goto out;
                for (j = 0, nf[i] = 0; j < nseg[i]; j++) nf[i] += seglen[i][j];
            } else if (!cli_flow_path("learn", file[i], &model.flow, model.flow.roi, &vec[i], &nf[i], &dim, &asp[2 * i])) {
                goto out;
            }
            total += nf[i];
        }
        all = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)dim * (size_t)total);
        if (!all) { fprintf(stderr, "invanim learn: out of memory\n"); goto out; }
        for (i = 0, f = 0; i < n; i++) {
            memcpy(all + (size_t)f * dim, vec[i], sizeof(ia_fix) * (size_t)dim * (size_t)nf[i]);
            f += nf[i];
        }
        bytes = IA_KL_WORK_BYTES(dim);
        work = malloc(bytes);
        if (!work) { fprintf(stderr, "invanim learn: out of memory\n"); goto out; }
        st = ia_kl_train(all, total, dim, axes > INVANIM_KL_MAX_AXES ? INVANIM_KL_MAX_AXES : axes, &model.kl, work, bytes);
        free(work);
        if (st != IA_OK) {
            fprintf(stderr, "invanim learn: the KL expansion failed: %s\n", ia_strerror(st));
            goto out;
        }
        /* the magnitude channels: the first axis's spread over the training
         * rows made MAGNITUDE_WEIGHT of a shape's (RMS 1) */
        if (magnitude) model.flow.magnitude = ia_fix_from_double(magnitude / sqrt(fmax(ia_fix_to_double(model.kl.var[0]), 1e-12)));
        for (i = 0; i < n; i++) {
            rows[0] = flow_trajectory(&model, vec[i], nf[i], dim);
            if (!rows[0]) { fprintf(stderr, "invanim learn: out of memory\n"); goto out; }
            free(vec[i]);
            vec[i] = rows[0];
        }
    } else {
        size_t bytes;
        void *work;
        ia_status st;
        double mean_rot[INVANIM_REC_MAX_POSE_JOINTS][9];
        int j, e;
        clips = (clip_frames *)calloc((size_t)n, sizeof *clips);
        if (!clips) goto out;
        for (i = 0; i < n; i++) {
            if (!read_bvh_frames("learn", file[i], &model, &lay, i == 0, &clips[i])) goto out;
            total += clips[i].n;
        }
        /* each joint's reference: the mean of its rotations, orthonormalised */
        memset(mean_rot, 0, sizeof mean_rot);
        for (i = 0; i < n; i++)
            for (f = 0; f < clips[i].n; f++)
                for (j = 0; j < lay.njoints; j++)
                    for (e = 0; e < 9; e++)
                        mean_rot[j][e] += ia_unit_to_double(clips[i].rot[(size_t)f * lay.njoints + j].m[e / 3][e % 3]);
        for (j = 0; j < lay.njoints; j++) {
            for (e = 0; e < 9; e++) lay.ref[j].m[e / 3][e % 3] = ia_unit_from_double(mean_rot[j][e] / total);
            ia_rot3_orthonormalize(&lay.ref[j]);
            model.ref[j] = ia_rot3_to_rotvec(&lay.ref[j]);
            ia_rot3_from_rotvec(&lay.ref[j], model.ref[j]); /* as a model file gives it back */
        }
        lay.has_ref = 1;
        vdim = clips[0].vdim;
        all = (ia_fix *)malloc(sizeof(ia_fix) * (size_t)vdim * (size_t)total);
        if (!all) { fprintf(stderr, "invanim learn: out of memory\n"); goto out; }
        for (i = 0, f = 0; i < n; i++) {
            ia_fix *v = clip_vectors(&lay, &clips[i]);
            if (!v) goto out;
            memcpy(all + (size_t)f * vdim, v, sizeof(ia_fix) * (size_t)vdim * (size_t)clips[i].n);
            f += clips[i].n;
            free(v);
        }
        bytes = IA_KL_WORK_BYTES(vdim);
        work = malloc(bytes);
        if (!work) { fprintf(stderr, "invanim learn: out of memory\n"); goto out; }
        st = ia_kl_train(all, total, vdim, axes > INVANIM_KL_MAX_AXES ? INVANIM_KL_MAX_AXES : axes, &model.kl, work, bytes);
        free(work);
        if (st != IA_OK) {
            fprintf(stderr, "invanim learn: the KL expansion failed: %s\n", ia_strerror(st));
            goto out;
        }
        if (model.motion) {
            /* the channels' scales: each one's spread over the training frames
             * made half a unit (0.5 / std), as the shape's axes are scaled to
             * about a unit by ia_rec_prepare whatever the encoding's units;
             * the speed centred on its mean */
            double sh = 0, shh = 0, su = 0, suu = 0, sd;
            ia_fix *ch = (ia_fix *)malloc(sizeof(ia_fix) * 2 * (size_t)total), *cp = ch;
            if (!ch) goto out;
            model.motion_scale[0] = model.motion_scale[1] = IA_FIX_ONE;
            model.motion_mean_speed = 0;
            for (i = 0; i < n; i++) {
                ia_rec_motion_channels(&model, clips[i].heading, clips[i].pos, clips[i].n, cp, 2);
                cp += 2 * (size_t)clips[i].n;
            }
            for (f = 0; f < total; f++) {
                double h = ia_fix_to_double(ch[2 * f]), u = ia_fix_to_double(ch[2 * f + 1]);
                sh += h; shh += h * h; su += u; suu += u * u;
            }
            free(ch);
            sd = sqrt(fmax(shh / total - (sh / total) * (sh / total), 0));
            model.motion_scale[0] = ia_fix_from_double(sd > 1e-4 ? 0.5 / sd : 1);
            sd = sqrt(fmax(suu / total - (su / total) * (su / total), 0));
            model.motion_scale[1] = ia_fix_from_double(sd > 1e-4 ? 0.5 / sd : 1);
            model.motion_mean_speed = ia_fix_from_double(su / total);
        }
        for (i = 0; i < n; i++) {
            vec[i] = clip_trajectory(&model, &lay, &clips[i]);
            nf[i] = clips[i].n;
            if (!vec[i]) { fprintf(stderr, "invanim learn: out of memory\n"); goto out; }
        }
    }
    for (i = 0; i < n; i++) {
        int c = ia_rec_class(&model, label[i]);
        ia_status st;
        if (seglen[i]) { /* negative footage: a template a stretch of motion */
            int j, at = 0;
            if (c < 0) goto out;
            for (j = 0; j < nseg[i]; j++) {
                st = ia_rec_prepare(vec[i] + (size_t)at * model.dim, seglen[i][j], model.dim, &mp, &tr);
                if (st == IA_OK) st = ia_rec_add_template(&model, c, &tr);
                if (st != IA_OK) {
                    fprintf(stderr, "invanim learn: %s: %s\n", file[i], st == IA_ERR_CAPACITY ? "too many templates (INVANIM_REC_MAX_TEMPLATES, INVANIM_REC_MAX_VALUES)" : ia_strerror(st));
                    goto out;
                }
                at += seglen[i][j];
            }
            continue;
        }
        if (kind == IA_REC_FLOW && model.flow.box && c >= 0 && strcmp(label[i], IA_REC_NONE)) {
            /* each class's range of durations and boxes, for watching */
            if (!model.min_frames[c] || nf[i] - 1 < model.min_frames[c]) model.min_frames[c] = nf[i] - 1;
            if (nf[i] - 1 > model.max_frames[c]) model.max_frames[c] = nf[i] - 1;
            if (!model.min_aspect[c] || asp[2 * i] < model.min_aspect[c]) model.min_aspect[c] = asp[2 * i];
            if (asp[2 * i] > model.max_aspect[c]) model.max_aspect[c] = asp[2 * i];
            if (!model.min_height[c] || asp[2 * i + 1] < model.min_height[c]) model.min_height[c] = asp[2 * i + 1];
            if (asp[2 * i + 1] > model.max_height[c]) model.max_height[c] = asp[2 * i + 1];
            model.gate = ia_fix_from_double(gate);
        }
        if (c < 0) {
            fprintf(stderr, "invanim learn: %s: label '%s' too long or too many classes (%d)\n", file[i], label[i],
                    INVANIM_REC_MAX_CLASSES);
            goto out;
        }
        st = ia_rec_prepare(vec[i], nf[i], model.dim, &mp, &tr);
        if (st == IA_OK) st = ia_rec_add_template(&model, c, &tr);
        if (st != IA_OK) {
            fprintf(stderr, "invanim learn: %s: %s\n", file[i], st == IA_ERR_CAPACITY ? "too many templates (INVANIM_REC_MAX_TEMPLATES, INVANIM_REC_MAX_VALUES)" : ia_strerror(st));
            goto out;
        }
    }
    if (model.size_band > 0) ia_rec_compute_sizes(&model); /* each class's range of sizes */
    if (margin) {
        /* relative to each class's margin: its templates' mean distance to
         * the nearest template of another class */
        ia_rec_compute_margins(&model);
        model.reject_relative = 1;
        if (auto_factor <= 0) auto_factor = LEARN_REJECT_MARGIN;
        model.reject = ia_fix_from_double(auto_factor);
    } else if (!strncmp(reject, "auto", 4) && (kind == IA_REC_POSES || (kind == IA_REC_FLOW && box)) && !loo) {
        /* pose clips and videos: relative to the classes' pooled spread
         * (the mean over the classes of a template's distance to its
         * class's nearest other), F times it; F from cross-validation */
        int c, every = 1, cnt_cls = 0, none = ia_rec_find_class(&model, "none");
        double pool = 0;
        for (c = 0; c < model.nclass; c++) {
            int cnt = 0;
            for (i = 0; i < model.ntempl; i++) cnt += model.tclass[i] == c;
            if (cnt < 2 && c != none) every = 0;
        }
        if (every) {
            ia_rec_compute_spreads(&model);
            for (c = 0; c < model.nclass; c++)
                if (c != none) { pool += ia_fix_to_double(model.spread[c]); cnt_cls++; }
            pool = cnt_cls ? pool / cnt_cls : 0;
            for (c = 0; c < model.nclass; c++) model.spread[c] = ia_fix_from_double(fmax(pool, 1e-6));
            model.reject_relative = 1;
            if (auto_factor <= 0) auto_factor = kind == IA_REC_FLOW ? LEARN_REJECT_FLOW : LEARN_REJECT_POSES;
            model.reject = ia_fix_from_double(auto_factor);
        }
    } else if (!strncmp(reject, "auto", 4) || loo) {
        /* relative to each class's spread; 3 times the worst leave-one-out
         * score of a template against the rest of its class */
        int c, every = 1;
        for (c = 0; c < model.nclass; c++) {
            int cnt = 0;
            for (i = 0; i < model.ntempl; i++) cnt += model.tclass[i] == c;
            if (cnt < 2) every = 0;
        }
        if (every) {
            double worst = 0;
            ia_rec_compute_spreads(&model);
            model.reject_relative = 1;
            model.reject = IA_FIX_MAX;
            for (i = 0; i < model.ntempl; i++) {
                /* a template's nearest other of its class, over the spread */
                int j, p, d;
                double best = 1e30;
                size_t sz = (size_t)mp.points * (size_t)model.dim * 2;
                static ia_rec_traj a, b;
                const ia_fix *tp = model.tval + (size_t)i * sz;
                a.n = b.n = mp.points; a.dim = b.dim = model.dim;
                for (p = 0; p < mp.points; p++)
                    for (d = 0; d < model.dim; d++) {
                        a.p[p][d] = tp[(size_t)p * model.dim + d];
                        a.d[p][d] = tp[sz / 2 + (size_t)p * model.dim + d];
                    }
                for (j = 0; j < model.ntempl; j++) {
                    const ia_fix *tq = model.tval + (size_t)j * sz;
                    if (j == i || model.tclass[j] != model.tclass[i]) continue;
                    for (p = 0; p < mp.points; p++)
                        for (d = 0; d < model.dim; d++) {
                            b.p[p][d] = tq[(size_t)p * model.dim + d];
                            b.d[p][d] = tq[sz / 2 + (size_t)p * model.dim + d];
                        }
                    best = fmin(best, ia_fix_to_double(ia_rec_match(&a, &b, &mp)));
                }
                best /= fmax(ia_fix_to_double(model.spread[model.tclass[i]]), 1e-6);
                if (best > worst) worst = best;
            }
            if (auto_factor <= 0) auto_factor = kind == IA_REC_FLOW ? 1.5 : 3;
            model.reject = ia_fix_from_double(auto_factor * worst);
        }
    } else if (!strncmp(reject, "rel:", 4)) {
        ia_rec_compute_spreads(&model);
        model.reject_relative = 1;
        model.reject = ia_fix_from_double(rej);
    } else if (rej >= 0) {
        model.reject = ia_fix_from_double(rej);
    }
    {
        size_t need = ia_rec_model_write(&model, NULL, 0);
        char *buf = (char *)malloc(need + 1);
        if (!buf) goto out;
        ia_rec_model_write(&model, buf, need + 1);
        if (!cli_write_atomic("learn", out, buf, need)) { free(buf); goto out; }
        free(buf);
    }
    fprintf(stderr, "invanim learn: %d templates of %d classes (%s, %d dims, %d points)%s\n", model.ntempl,
            model.nclass, kind == IA_REC_POSES ? "pose clips on KL axes" : kind == IA_REC_FLOW ? "video flow paths on KL axes" : "2-D trajectories", model.dim, mp.points,
            model.reject == IA_FIX_MAX ? ", no rejection" : "");
    if (kind == IA_REC_POSES) {
        double tv = ia_fix_to_double(model.kl.total_var), sum = 0;
        int j;
        fprintf(stderr, "invanim learn: KL of %d pose vectors (%d dims, %s):", total, vdim,
                model.encoding == IA_REC_POSITIONS ? "joint positions" : "joint rotations");
        for (j = 0; j < model.kl.k; j++) {
            sum += ia_fix_to_double(model.kl.var[j]);
            fprintf(stderr, " axis %d %.1f%%", j + 1, tv > 0 ? 100 * ia_fix_to_double(model.kl.var[j]) / tv : 0);
        }
        fprintf(stderr, " (together %.1f%% of the variance)\n", tv > 0 ? 100 * sum / tv : 0);
    }
    rc = 0;
out:
    for (i = 0; i < argc && file && vec; i++) { free(file[i]); free(vec[i]); }
    for (i = 0; i < argc && seglen; i++) free(seglen[i]);
    free(seglen); free(nseg);
    for (i = 0; i < n && clips; i++) clip_free(&clips[i]);
    free(clips);
    free(file); free(label); free(vec); free(nf); free(asp); free(all);
    return rc;
}

/* --check: the score of the class `cls` names in the check model (its
 * class of the same label), over that class's spread when the check model's
 * rejection is relative; *ok 1 when within its threshold. */
static int check_score(const ia_rec_model *cm, const ia_rec_traj *t, const char *label, int frames, const ia_fix *box,
                       ia_fix *score, int *ok)
{
    ia_rec_result r;
    int c = ia_rec_find_class(cm, label);
    int64_t q;
    if (c < 0 || ia_rec_classify(cm, t, &r) != IA_OK) return 0;
    if (cm->kind == IA_REC_FLOW && cm->flow.box && !ia_rec_gate(cm, c, frames, box[0], box[1])) {
        *score = IA_FIX_MAX;
        *ok = 0;
        return 1;
    }
    *score = r.best[c];
    if (cm->reject_relative) {
        if (cm->spread[c] <= 0 || r.best[c] >= IA_FIX_MAX) *score = IA_FIX_MAX;
        else {
            q = ((int64_t)r.best[c] << 16) / cm->spread[c];
            *score = q > IA_FIX_MAX ? IA_FIX_MAX : (ia_fix)q;
        }
    }
    *ok = *score < IA_FIX_MAX && *score <= cm->reject;
    return 1;
}

int ia_cmd_classify(int argc, char **argv)
{
    int i, c, detail = 0;
    static ia_rec_traj tr;
    static ia_rec_model check;
    const char *cpath = NULL;
    ia_fix box[2] = {0, 0}, cscore = IA_FIX_MAX;
    if (cli_wants_help(argc, argv)) { fputs(classify_help, stdout); return 0; }
    for (i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--detail") || !strcmp(argv[i], "--check")) {
            int k = 1;
            if (argv[i][2] == 'd') detail = 1;
            else if (i + 1 >= argc) {
                fprintf(stderr, "invanim classify: --check needs a MODEL\n");
                return 2;
            } else {
                cpath = argv[i + 1];
                k = 2;
            }
            memmove(argv + i, argv + i + k, sizeof *argv * (size_t)(argc - i - k));
            argc -= k;
            i--;
        }
    if (argc < 3) {
        fprintf(stderr, "usage: invanim classify MODEL FILE ... [--detail] [--check MODEL2] (see invanim classify --help)\n");
        return 2;
    }
    if (!cli_read_rec_model("classify", argv[1], &model)) return 1;
    if (cpath) {
        if (!cli_read_rec_model("classify", cpath, &check)) return 1;
        if (check.kind != model.kind) {
            fprintf(stderr, "invanim classify: %s: the check model is of another kind than %s\n", cpath, argv[1]);
            return 1;
        }
        for (c = 0; c < model.nclass; c++)
            if (strcmp(model.label[c], IA_REC_NONE) && ia_rec_find_class(&check, model.label[c]) < 0) {
                fprintf(stderr, "invanim classify: %s: no class %s (the check model needs every class of %s)\n", cpath,
                        model.label[c], argv[1]);
                return 1;
            }
    }
    for (i = 2; i < argc; i++) {
        ia_fix *pts;
        int n;
        ia_rec_result r;
        if (!file_trajectory("classify", argv[1], argv[i], &model, &pts, &n, box)) return 1;
        if (ia_rec_prepare(pts, n, model.dim, &model.match, &tr) != IA_OK || ia_rec_classify(&model, &tr, &r) != IA_OK) {
            fprintf(stderr, "invanim classify: %s: cannot classify\n", argv[i]);
            free(pts);
            return 1;
        }
        if (model.kind == IA_REC_FLOW && model.flow.box) /* among the classes of such durations and boxes */
            ia_rec_gate_result(&model, &r, n - 1, box[0], box[1]);
        if (cpath && r.cls >= 0) { /* the check model's trajectory of the same file, its score of the named class */
            ia_fix *cp;
            int cn, ok = 0;
            ia_fix cbox[2] = {0, 0};
            if (!file_trajectory("classify", cpath, argv[i], &check, &cp, &cn, cbox)) { free(pts); return 1; }
            if (ia_rec_prepare(cp, cn, check.dim, &check.match, &tr) != IA_OK ||
                !check_score(&check, &tr, model.label[r.nearest], cn - (check.kind == IA_REC_FLOW), cbox, &cscore, &ok)) {
                fprintf(stderr, "invanim classify: %s: cannot classify with %s\n", argv[i], cpath);
                free(cp);
                free(pts);
                return 1;
            }
            free(cp);
            if (!ok) r.cls = -1;
        }
        free(pts);
        printf("%s %s %.6f", argv[i], r.cls < 0 ? "none" : model.label[r.cls], ia_fix_to_double(r.score));
        if (detail) {
            printf(" nearest=%s relative=", model.label[r.nearest]);
            if (r.relative == IA_FIX_MAX) printf("none"); else printf("%.6f", ia_fix_to_double(r.relative));
            printf(" second=");
            if (r.second == IA_FIX_MAX) printf("none"); else printf("%.6f", ia_fix_to_double(r.second));
            printf(" frames=%d", model.kind == IA_REC_FLOW ? n - 1 : n); /* a path has a row more than frames */
            if (model.kind == IA_REC_FLOW && model.flow.box)
                printf(" box=%.4f,%.4f", ia_fix_to_double(box[0]), ia_fix_to_double(box[1]));
            if (cpath) {
                printf(" check=");
                if (cscore == IA_FIX_MAX) printf("none"); else printf("%.6f", ia_fix_to_double(cscore));
            }
            printf(" scores=");
            for (c = 0; c < model.nclass; c++) {
                printf("%s%s:", c ? "," : "", model.label[c]);
                if (r.best[c] == IA_FIX_MAX) printf("none"); else printf("%.6f", ia_fix_to_double(r.best[c]));
            }
        }
        putchar('\n');
    }
    return 0;
}

int ia_cmd_plot(int argc, char **argv)
{
    static const char *colour[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                                   "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#000000", "#aec7e8"};
    const char *out = NULL, *mpath = NULL;
    int i, nfile = 0, k, rc = 1, nlab = 0;
    char **fl = NULL, **lab = NULL, *labels[64];
    ia_fix **pts = NULL;
    int *np = NULL;
    double x0 = 1e30, x1 = -1e30, y0 = 1e30, y1 = -1e30;
    char *svg = NULL;
    size_t cap = 0, len = 0;
    static ia_rec_traj tr;
    if (cli_wants_help(argc, argv)) { fputs(plot_help, stdout); return 0; }
    fl = (char **)calloc((size_t)argc, sizeof *fl);
    lab = (char **)calloc((size_t)argc, sizeof *lab);
    pts = (ia_fix **)calloc((size_t)argc, sizeof *pts);
    np = (int *)calloc((size_t)argc, sizeof *np);
    if (!fl || !lab || !pts || !np) goto out;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (!(out = cli_value("plot", argc, argv, &i))) { rc = 2; goto out; }
        } else if (!mpath) {
            mpath = argv[i];
        } else {
            char *c = strrchr(argv[i], ':');
            fl[nfile] = strdup(argv[i]);
            if (!fl[nfile]) goto out;
            if (c && (ends_with(c, ".bvh") == 0 && ends_with(c, ".txt") == 0) && c[1]) {
                fl[nfile][c - argv[i]] = 0;
                lab[nfile] = c + 1;
            }
            nfile++;
        }
    }
    if (!out || !mpath || !nfile) {
        fprintf(stderr, "usage: invanim plot MODEL FILE[:LABEL] ... -o OUT.svg\n");
        rc = 2;
        goto out;
    }
    if (!cli_outputs_distinct("plot", &out, 1, &mpath, 1) ||
        !cli_outputs_distinct("plot", &out, 1, (const char *const *)fl, nfile)) { rc = 2; goto out; }
    if (!cli_read_rec_model("plot", mpath, &model)) goto out;
    if (model.dim < 2) {
        fprintf(stderr, "invanim plot: %s: the model's trajectories have 1 dimension, no plane to draw\n", mpath);
        goto out;
    }
    for (i = 0; i < nfile; i++) {
        int p;
        if (!file_trajectory("plot", mpath, fl[i], &model, &pts[i], &np[i], NULL)) goto out;
        if (!lab[i]) {
            ia_rec_result r;
            if (ia_rec_prepare(pts[i], np[i], model.dim, &model.match, &tr) == IA_OK &&
                ia_rec_classify(&model, &tr, &r) == IA_OK)
                lab[i] = r.cls < 0 ? "none" : model.label[r.cls];
            else
                lab[i] = "none";
        }
        for (k = 0; k < nlab && strcmp(labels[k], lab[i]); k++) {}
        if (k == nlab && nlab < 64) labels[nlab++] = lab[i];
        for (p = 0; p < np[i]; p++) {
            double x = ia_fix_to_double(pts[i][(size_t)p * model.dim]), y = ia_fix_to_double(pts[i][(size_t)p * model.dim + 1]);
            if (x < x0) x0 = x;
            if (x > x1) x1 = x;
            if (y < y0) y0 = y;
            if (y > y1) y1 = y;
        }
    }
    if (x1 <= x0) x1 = x0 + 1;
    if (y1 <= y0) y1 = y0 + 1;
#define SVG_PUT(...) do { int need_ = snprintf(NULL, 0, __VA_ARGS__); \
        if (len + (size_t)need_ + 1 > cap) { cap = (len + (size_t)need_ + 1) * 2; svg = (char *)realloc(svg, cap); if (!svg) goto out; } \
        snprintf(svg + len, cap - len, __VA_ARGS__); len += (size_t)need_; } while (0)
    SVG_PUT("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"640\" height=\"520\" viewBox=\"0 0 640 520\">\n");
    SVG_PUT("<rect width=\"640\" height=\"520\" fill=\"white\"/>\n");
    SVG_PUT("<text x=\"20\" y=\"24\" font-family=\"sans-serif\" font-size=\"14\">%s</text>\n",
            model.kind == IA_REC_POSES ? "eigenplane: KL axes 1 (right) and 2 (up)" : "trajectories");
    {
        /* axes through the origin when it is in view */
        double sx = 560 / (x1 - x0), sy = 440 / (y1 - y0);
        if (x0 < 0 && x1 > 0) SVG_PUT("<line x1=\"%.1f\" y1=\"40\" x2=\"%.1f\" y2=\"480\" stroke=\"#ccc\"/>\n", 40 - x0 * sx, 40 - x0 * sx);
        if (y0 < 0 && y1 > 0) SVG_PUT("<line x1=\"40\" y1=\"%.1f\" x2=\"600\" y2=\"%.1f\" stroke=\"#ccc\"/>\n", 480 + y0 * sy, 480 + y0 * sy);
        for (i = 0; i < nfile; i++) {
            int p, c;
            for (c = 0; c < nlab && strcmp(labels[c], lab[i]); c++) {}
            SVG_PUT("<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" points=\"", colour[c % 12]);
            for (p = 0; p < np[i]; p++) {
                double x = ia_fix_to_double(pts[i][(size_t)p * model.dim]), y = ia_fix_to_double(pts[i][(size_t)p * model.dim + 1]);
                SVG_PUT("%.1f,%.1f ", 40 + (x - x0) * sx, 480 - (y - y0) * sy);
            }
            SVG_PUT("\"/>\n<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n",
                    40 + (ia_fix_to_double(pts[i][0]) - x0) * sx, 480 - (ia_fix_to_double(pts[i][1]) - y0) * sy, colour[c % 12]);
        }
        for (k = 0; k < nlab; k++) {
            char esc[6 * IA_REC_LABEL + 8];
            cli_xml_escape(labels[k], esc, sizeof esc);
            SVG_PUT("<text x=\"500\" y=\"%d\" font-family=\"sans-serif\" font-size=\"12\" fill=\"%s\">%s</text>\n", 44 + 16 * k,
                    colour[k % 12], esc);
        }
    }
    SVG_PUT("</svg>\n");
#undef SVG_PUT
    if (!cli_write_atomic("plot", out, svg, len)) goto out;
    rc = 0;
out:
    for (i = 0; i < argc && fl && pts; i++) { free(fl[i]); free(pts[i]); }
    free(fl); free(lab); free(pts); free(np); free(svg);
    return rc;
}
