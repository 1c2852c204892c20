/*
 * tests/eval_track.c - how well a tracked motion matches the true one
 * (issue 4, item 7: make bench-track).
 *
 *   eval_track TRUTH.bvh TRACKED.bvh --keyframes KF.txt [--label NAME]
 *              [--ground Y] [--units-per-cm U] [--plain PLAIN.bvh]
 *              [--fps F] [--targets LIST] [--per-frame]
 *              [--write-baseline OUT.bvh] [--camera C]
 *
 * Prints one line of key=value fields for TRACKED against TRUTH over the
 * frames both files have, the keyframe-only baseline beside every figure,
 * then one PASS/FAIL line per checked target.  `eval_track --help` defines
 * every figure.  Everything here is double precision: the files are read
 * with the library (ia_bvh_parse, ia_pose_from_channels), the forward
 * kinematics, the slerp and the metrics are computed locally, so the
 * yardstick does not share the tracker's fixed-point arithmetic.
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"

static const char help[] =
    "usage: eval_track TRUTH.bvh TRACKED.bvh --keyframes KF.txt [--label NAME]\n"
    "                  [--ground Y] [--units-per-cm U] [--plain PLAIN.bvh] [--fps F]\n"
    "                  [--targets LIST] [--per-frame] [--write-baseline OUT.bvh]\n"
    "                  [--camera C]\n"
    "\n"
    "Compares TRACKED with TRUTH (same hierarchy, node for node) over frames\n"
    "0..N-1, N the frames both files have; every frame counts, keyframes included.\n"
    "\n"
    "  height   H: the vertical (Y) extent of TRUTH's frame-0 nodes, all joints\n"
    "           and End Sites; position errors are percentages of H\n"
    "  mean     mean over all nodes (joints and End Sites) and frames of the\n"
    "           Euclidean distance between tracked and true world positions\n"
    "  max      the largest such distance (max_at: node@frame)\n"
    "  angle    mean over frames and rotating joints (rotation channels; the\n"
    "           root's orientation included) of |log(R_true^T R_tracked)| of the\n"
    "           joint's local rotation, degrees\n"
    "  end      interval-end error: for each pair of consecutive keyframes\n"
    "           k0 < k1 with k1 - k0 >= 2, the mean node error at frame k1 - 1\n"
    "           (the last frame tracked before the next keyframe), averaged over\n"
    "           the intervals; endmax: the largest node error at those frames.\n"
    "           With drift correction the tracked pose is pulled onto the next\n"
    "           keyframe, so this measures what correction fixes\n"
    "  pen      foot penetration: the deepest tracked foot node below the\n"
    "           ground plane y = Y over all frames, cm (0 when none)\n"
    "  slide    foot sliding: for every contact run (consecutive frames, at\n"
    "           least 2, in which a foot node is in contact in TRUTH), the\n"
    "           largest horizontal (XZ) distance of the tracked node from its\n"
    "           position at the run's first frame, cm; slide = mean over runs,\n"
    "           slidemax = max; contacts = runs.  Contact (from TRUTH only):\n"
    "           the node within 2% of H above its own lowest height in the clip\n"
    "           and its speed (central difference) below 0.15 H per second\n"
    "  feet     foot nodes: those whose names contain foot, toe or ankle (any\n"
    "           case), joints and End Sites\n"
    "  baseline the keyframes alone: every node's local rotation slerped and\n"
    "           its translation interpolated linearly between consecutive\n"
    "           keyframes of KF.txt (held before the first and after the last),\n"
    "           with the same figures\n"
    "  truth    TRUTH's own pen and slide (what the contact rule lets through)\n"
    "  depth    (with --camera) the mean of each node error's part along the\n"
    "           viewing ray (the line from the camera's eye to the true node),\n"
    "           % of H; across: the mean of the part across it (what the image\n"
    "           shows), % of H.  Each is at most mean, and their squares sum to\n"
    "           each error's square\n"
    "\n";
static const char help_options[] =
    "  --keyframes KF.txt  keyframes: one per line, the frame index then every\n"
    "                      channel value in the BVH's channel order (a MOTION\n"
    "                      row); ascending frames; `#` comments\n"
    "  --label NAME        clip= field (default: TRACKED's file name)\n"
    "  --ground Y          the ground plane (file units) the run was told of; it\n"
    "                      then also checks the ground targets.  Default plane:\n"
    "                      TRUTH's lowest foot node over the frames\n"
    "  --units-per-cm U    file units per centimetre (Bandai: 1; CMU cgspeed\n"
    "                      BVH: 0.177165, a unit being 1/0.45 inch = 5.644 cm).\n"
    "                      Default: 1 when H is 100..250 units, else the scale\n"
    "                      that makes H 170 cm (said in the output: units=assumed)\n"
    "  --plain PLAIN.bvh   the same clip tracked without drift correction: its\n"
    "                      end error is printed (plain_end) and the drift\n"
    "                      target checked\n"
    "  --fps F             frames per second of the tracking run (printed only)\n"
    "  --targets LIST      comma list of accuracy, drift, ground, none: which\n"
    "                      PASS/FAIL lines to print (default accuracy, plus drift\n"
    "                      with --plain, plus ground with --ground)\n"
    "  --per-frame         also print one line per frame\n"
    "  --write-baseline F  write the baseline motion as a BVH file\n"
    "  --camera C          the camera the video was rendered with, as invanim's\n"
    "                      --camera f,cx,cy,W,H:ex,ey,ez:tx,ty,tz: adds depth=\n"
    "                      and across= after slidemax= (tracked and baseline),\n"
    "                      then max_depth= and max_across=: the max's own error\n"
    "                      split the same way\n"
    "\n"
    "Targets (issue 4): accuracy: mean <= baseline mean / 2, mean <= 2%, max <=\n"
    "6%; drift: end <= plain_end / 5; ground: pen <= 1 cm, slide <= 2 cm.\n"
    "Exit status 0 (whatever the targets say), 1 bad input, 2 bad usage.\n";

#define MAXJ INVANIM_MAX_JOINTS

typedef struct node_pose {
    double r[3][3]; /* local rotation */
    double t[3];    /* local translation */
} node_pose;

typedef struct motion {
    ia_skeleton s;
    int nframes;
    node_pose *pose;    /* nframes * njoints */
    double *world;      /* nframes * njoints * 3 */
} motion;

typedef struct metrics {
    double mean, max, angle, end, endmax, pen, slide, slidemax;
    double depth, across; /* with an eye: along and across the viewing ray */
    double max_depth, max_across; /* the max's own error split the same way */
    double p95; /* the 95th percentile of the node errors over every frame */
    int max_node, max_frame, contacts, have_eye;
} metrics;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void die_oom(void)
{
    fprintf(stderr, "eval_track: out of memory\n");
    exit(1);
}

static char *read_text(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL, *nb;
    size_t cap = 0, n = 0, got;
    if (!f) {
        fprintf(stderr, "eval_track: %s: %s\n", path, strerror(errno));
        return NULL;
    }
    for (;;) {
        if (cap - n < 65536) {
            cap = cap ? cap * 2 : 1 << 20;
            if (!(nb = (char *)realloc(buf, cap + 1))) die_oom();
            buf = nb;
        }
        got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (!got) break;
    }
    fclose(f);
    buf[n] = 0;
    *len = n;
    return buf;
}

static void pose_to_nodes(const ia_skeleton *s, const ia_pose *p, node_pose *out)
{
    int j, a, b;
    for (j = 0; j < s->njoints; j++) {
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) out[j].r[a][b] = ia_unit_to_double(p->rot[j].m[a][b]);
        out[j].t[0] = ia_fix_to_double(p->pos[j].x);
        out[j].t[1] = ia_fix_to_double(p->pos[j].y);
        out[j].t[2] = ia_fix_to_double(p->pos[j].z);
    }
}

/* world positions of every node: W_j = W_parent (t_j, R_j). */
static void fk(const ia_skeleton *s, const node_pose *p, double *pos)
{
    static double wr[MAXJ][3][3];
    int j, a, b, k, q;
    for (j = 0; j < s->njoints; j++) {
        q = s->j[j].parent;
        if (q < 0) {
            memcpy(wr[j], p[j].r, sizeof wr[j]);
            for (a = 0; a < 3; a++) pos[3 * j + a] = p[j].t[a];
            continue;
        }
        for (a = 0; a < 3; a++) {
            double v = pos[3 * q + a];
            for (k = 0; k < 3; k++) v += wr[q][a][k] * p[j].t[k];
            pos[3 * j + a] = v;
            for (b = 0; b < 3; b++) {
                double m = 0;
                for (k = 0; k < 3; k++) m += wr[q][a][k] * p[j].r[k][b];
                wr[j][a][b] = m;
            }
        }
    }
}

static void motion_fk(motion *m)
{
    int f;
    m->world = (double *)malloc(sizeof(double) * 3 * (size_t)m->s.njoints * (size_t)(m->nframes ? m->nframes : 1));
    if (!m->world) die_oom();
    for (f = 0; f < m->nframes; f++)
        fk(&m->s, m->pose + (size_t)f * (size_t)m->s.njoints, m->world + (size_t)f * 3 * (size_t)m->s.njoints);
}

static int read_motion(const char *path, motion *m)
{
    size_t len, at;
    int line, f;
    ia_bvh_error err;
    ia_bvh_reader rd;
    ia_status st;
    static ia_fix values[6 * MAXJ];
    static ia_pose p;
    char *text = read_text(path, &len);
    if (!text) return 0;
    if (ia_bvh_parse(text, len, &m->s, &at, &line, &err) != IA_OK) {
        fprintf(stderr, "eval_track: %s:%d: %s\n", path, err.line, err.msg);
        free(text);
        return 0;
    }
    m->pose = (node_pose *)malloc(sizeof(node_pose) * (size_t)m->s.njoints * (size_t)(m->s.nframes ? m->s.nframes : 1));
    if (!m->pose) die_oom();
    ia_bvh_reader_init(&rd, text, len, at, line);
    for (f = 0; f < m->s.nframes; f++) {
        st = ia_bvh_next_frame(&rd, &m->s, values, &err);
        if (st != IA_OK) {
            fprintf(stderr, "eval_track: %s:%d: %s\n", path, err.line,
                    st == IA_ERR_EOF ? "fewer frames than declared" : err.msg);
            free(text);
            return 0;
        }
        ia_pose_from_channels(&m->s, values, &p);
        pose_to_nodes(&m->s, &p, m->pose + (size_t)f * (size_t)m->s.njoints);
    }
    m->nframes = m->s.nframes;
    free(text);
    motion_fk(m);
    return 1;
}

/* ---- rotations ---- */
static void mat_to_quat(const double r[3][3], double q[4])
{
    double tr = r[0][0] + r[1][1] + r[2][2], s, n;
    if (tr > 0) {
        s = sqrt(tr + 1.0) * 2;
        q[0] = 0.25 * s;
        q[1] = (r[2][1] - r[1][2]) / s;
        q[2] = (r[0][2] - r[2][0]) / s;
        q[3] = (r[1][0] - r[0][1]) / s;
    } else if (r[0][0] > r[1][1] && r[0][0] > r[2][2]) {
        s = sqrt(1.0 + r[0][0] - r[1][1] - r[2][2]) * 2;
        q[0] = (r[2][1] - r[1][2]) / s;
        q[1] = 0.25 * s;
        q[2] = (r[0][1] + r[1][0]) / s;
        q[3] = (r[0][2] + r[2][0]) / s;
    } else if (r[1][1] > r[2][2]) {
        s = sqrt(1.0 + r[1][1] - r[0][0] - r[2][2]) * 2;
        q[0] = (r[0][2] - r[2][0]) / s;
        q[1] = (r[0][1] + r[1][0]) / s;
        q[2] = 0.25 * s;
        q[3] = (r[1][2] + r[2][1]) / s;
    } else {
        s = sqrt(1.0 + r[2][2] - r[0][0] - r[1][1]) * 2;
        q[0] = (r[1][0] - r[0][1]) / s;
        q[1] = (r[0][2] + r[2][0]) / s;
        q[2] = (r[1][2] + r[2][1]) / s;
        q[3] = 0.25 * s;
    }
    n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    q[0] /= n;
    q[1] /= n;
    q[2] /= n;
    q[3] /= n;
}

static void quat_to_mat(const double q[4], double r[3][3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    r[0][0] = 1 - 2 * (y * y + z * z);
    r[0][1] = 2 * (x * y - w * z);
    r[0][2] = 2 * (x * z + w * y);
    r[1][0] = 2 * (x * y + w * z);
    r[1][1] = 1 - 2 * (x * x + z * z);
    r[1][2] = 2 * (y * z - w * x);
    r[2][0] = 2 * (x * z - w * y);
    r[2][1] = 2 * (y * z + w * x);
    r[2][2] = 1 - 2 * (x * x + y * y);
}

/* a at t = 0, b at t = 1, along the shorter arc. */
static void slerp(const double a[3][3], const double b[3][3], double t, double out[3][3])
{
    double qa[4], qb[4], q[4], d, th, sa, sb, s;
    int k;
    mat_to_quat(a, qa);
    mat_to_quat(b, qb);
    d = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
    if (d < 0) {
        d = -d;
        for (k = 0; k < 4; k++) qb[k] = -qb[k];
    }
    if (d > 0.9999999) {
        sa = 1 - t;
        sb = t;
    } else {
        th = acos(d);
        s = sin(th);
        sa = sin((1 - t) * th) / s;
        sb = sin(t * th) / s;
    }
    for (k = 0; k < 4; k++) q[k] = sa * qa[k] + sb * qb[k];
    d = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (k = 0; k < 4; k++) q[k] /= d;
    quat_to_mat(q, out);
}

/* |log(a^T b)| in radians. */
static double rot_angle(const double a[3][3], const double b[3][3])
{
    double m[3][3], tr, sx, sy, sz;
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            m[i][j] = 0;
            for (k = 0; k < 3; k++) m[i][j] += a[k][i] * b[k][j];
        }
    tr = m[0][0] + m[1][1] + m[2][2];
    sx = m[2][1] - m[1][2];
    sy = m[0][2] - m[2][0];
    sz = m[1][0] - m[0][1];
    return atan2(0.5 * sqrt(sx * sx + sy * sy + sz * sz), 0.5 * (tr - 1));
}

/* ---- keyframes ---- */
typedef struct keyframes {
    int n;
    int *frame;
    node_pose *pose; /* n * njoints */
} keyframes;

static int read_keyframes(const char *path, const ia_skeleton *s, keyframes *k)
{
    size_t len, cap = 0;
    char *text = read_text(path, &len), *p, *line, *end;
    int lineno = 0, c;
    static ia_fix values[6 * MAXJ];
    static ia_pose pose;
    if (!text) return 0;
    k->n = 0;
    k->frame = NULL;
    k->pose = NULL;
    for (p = text; *p; p = end) {
        char *nl = strchr(p, '\n'), *q;
        long fr;
        end = nl ? nl + 1 : p + strlen(p);
        if (nl) *nl = 0;
        lineno++;
        line = p;
        if ((q = strchr(line, '#'))) *q = 0;
        while (isspace((unsigned char)*line)) line++;
        if (!*line) continue;
        errno = 0;
        fr = strtol(line, &q, 10);
        if (q == line || errno || fr < 0 || fr > 100000000L) {
            fprintf(stderr, "eval_track: %s:%d: no frame index\n", path, lineno);
            free(text);
            return 0;
        }
        if (k->n && fr <= k->frame[k->n - 1]) {
            fprintf(stderr, "eval_track: %s:%d: frames must ascend\n", path, lineno);
            free(text);
            return 0;
        }
        for (c = 0; c < s->nchannels; c++) {
            char *q2;
            double v = strtod(q, &q2);
            if (q2 == q) {
                fprintf(stderr, "eval_track: %s:%d: %d channel values needed, %d found\n", path,
                        lineno, s->nchannels, c);
                free(text);
                return 0;
            }
            values[c] = ia_fix_from_double(v);
            q = q2;
        }
        while (isspace((unsigned char)*q)) q++;
        if (*q) {
            fprintf(stderr, "eval_track: %s:%d: more than %d channel values\n", path, lineno,
                    s->nchannels);
            free(text);
            return 0;
        }
        if ((size_t)k->n == cap) {
            cap = cap ? 2 * cap : 64;
            k->frame = (int *)realloc(k->frame, cap * sizeof *k->frame);
            k->pose = (node_pose *)realloc(k->pose, cap * (size_t)s->njoints * sizeof *k->pose);
            if (!k->frame || !k->pose) die_oom();
        }
        ia_pose_from_channels(s, values, &pose);
        pose_to_nodes(s, &pose, k->pose + (size_t)k->n * (size_t)s->njoints);
        k->frame[k->n++] = (int)fr;
    }
    free(text);
    if (!k->n) {
        fprintf(stderr, "eval_track: %s: no keyframes\n", path);
        return 0;
    }
    return 1;
}

/* The baseline over n frames: slerp / lerp between consecutive keyframes. */
static void make_baseline(const ia_skeleton *s, const keyframes *k, int n, motion *out)
{
    int f, i = 0, j, a, nj = s->njoints;
    out->s = *s;
    out->nframes = n;
    out->pose = (node_pose *)malloc(sizeof(node_pose) * (size_t)nj * (size_t)(n ? n : 1));
    if (!out->pose) die_oom();
    for (f = 0; f < n; f++) {
        node_pose *o = out->pose + (size_t)f * (size_t)nj;
        const node_pose *p0, *p1;
        double t;
        while (i + 1 < k->n && k->frame[i + 1] <= f) i++;
        if (f <= k->frame[0]) {
            memcpy(o, k->pose, sizeof *o * (size_t)nj);
            continue;
        }
        if (i + 1 >= k->n) {
            memcpy(o, k->pose + (size_t)i * (size_t)nj, sizeof *o * (size_t)nj);
            continue;
        }
        p0 = k->pose + (size_t)i * (size_t)nj;
        p1 = p0 + nj;
        t = (double)(f - k->frame[i]) / (double)(k->frame[i + 1] - k->frame[i]);
        for (j = 0; j < nj; j++) {
            slerp(p0[j].r, p1[j].r, t, o[j].r);
            for (a = 0; a < 3; a++) o[j].t[a] = (1 - t) * p0[j].t[a] + t * p1[j].t[a];
        }
    }
    motion_fk(out);
}

static ia_unit unit_from_double(double d) { return ia_unit_from_double(d); }

static int write_bvh(const char *path, const motion *m)
{
    FILE *f = fopen(path, "wb");
    size_t need;
    char *buf;
    static ia_fix values[6 * MAXJ], prev[6 * MAXJ];
    static ia_pose p;
    int fr, j, a, b;
    if (!f) {
        fprintf(stderr, "eval_track: %s: %s\n", path, strerror(errno));
        return 0;
    }
    need = ia_bvh_write_hierarchy(&m->s, m->nframes, NULL, 0);
    if (need < 65536) need = 65536;
    if (!(buf = (char *)malloc(need + 1))) die_oom();
    ia_bvh_write_hierarchy(&m->s, m->nframes, buf, need + 1);
    fputs(buf, f);
    for (fr = 0; fr < m->nframes; fr++) {
        const node_pose *np = m->pose + (size_t)fr * (size_t)m->s.njoints;
        for (j = 0; j < m->s.njoints; j++) {
            for (a = 0; a < 3; a++)
                for (b = 0; b < 3; b++) p.rot[j].m[a][b] = unit_from_double(np[j].r[a][b]);
            p.pos[j] = ia_vec3_make(ia_fix_from_double(np[j].t[0]), ia_fix_from_double(np[j].t[1]),
                                    ia_fix_from_double(np[j].t[2]));
        }
        ia_pose_to_channels(&m->s, &p, fr ? prev : NULL, values);
        memcpy(prev, values, sizeof values);
        ia_bvh_write_frame(&m->s, values, buf, need + 1);
        fputs(buf, f);
    }
    free(buf);
    if (fclose(f) != 0) {
        fprintf(stderr, "eval_track: %s: write error\n", path);
        return 0;
    }
    return 1;
}

/* ---- metrics ---- */
static int is_foot(const char *name)
{
    char low[INVANIM_MAX_NAME];
    size_t i;
    for (i = 0; name[i] && i + 1 < sizeof low; i++) low[i] = (char)tolower((unsigned char)name[i]);
    low[i] = 0;
    return strstr(low, "foot") || strstr(low, "toe") || strstr(low, "ankle");
}

static double dist3(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

typedef struct contact_setup {
    int nfeet;
    int feet[MAXJ];
    unsigned char *contact; /* n * njoints */
    double ground;
} contact_setup;

static void metrics_of(const motion *tr, const motion *est, int n, const keyframes *k, double H,
                       double ucm, const contact_setup *cs, const double *eye, metrics *m)
{
    int nj = tr->s.njoints, f, j, i, nint = 0, nrot = 0, runs = 0;
    double sum = 0, asum = 0, esum = 0, dsum = 0, csum = 0;
    double *all = (double *)malloc(sizeof *all * ((size_t)n * (size_t)nj + 1));
    memset(m, 0, sizeof *m);
    m->max_node = m->max_frame = -1;
    if (!all) die_oom();
    for (f = 0; f < n; f++) {
        const double *a = tr->world + (size_t)f * 3 * (size_t)nj, *b = est->world + (size_t)f * 3 * (size_t)nj;
        const node_pose *pa = tr->pose + (size_t)f * (size_t)nj, *pb = est->pose + (size_t)f * (size_t)nj;
        for (j = 0; j < nj; j++) {
            double d = dist3(a + 3 * j, b + 3 * j), along = 0, across = 0;
            sum += d;
            all[(size_t)f * (size_t)nj + (size_t)j] = d;
            if (eye) {
                /* e = b - a split along the unit ray from the eye to a. */
                double r[3], e[3], rl, c2;
                int q;
                for (q = 0; q < 3; q++) { r[q] = a[3 * j + q] - eye[q]; e[q] = b[3 * j + q] - a[3 * j + q]; }
                rl = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
                along = rl > 0 ? fabs(e[0] * r[0] + e[1] * r[1] + e[2] * r[2]) / rl : 0;
                c2 = d * d - along * along;
                across = c2 > 0 ? sqrt(c2) : 0;
                dsum += along;
                csum += across;
            }
            if (d > m->max || m->max_node < 0) {
                m->max = d;
                m->max_node = j;
                m->max_frame = f;
                m->max_depth = along;
                m->max_across = across;
            }
            if (!tr->s.j[j].end_site && tr->s.j[j].has_rot) {
                asum += rot_angle(pa[j].r, pb[j].r);
                nrot++;
            }
        }
    }
    m->mean = 100 * sum / ((double)n * nj) / H;
    m->have_eye = eye != NULL;
    m->depth = 100 * dsum / ((double)n * nj) / H;
    m->across = 100 * csum / ((double)n * nj) / H;
    m->max = 100 * m->max / H;
    if (n * nj > 0) {
        qsort(all, (size_t)n * (size_t)nj, sizeof *all, cmp_double);
        m->p95 = 100 * all[(size_t)(0.95 * ((double)n * nj - 1) + 0.5)] / H;
    }
    free(all);
    m->max_depth = 100 * m->max_depth / H;
    m->max_across = 100 * m->max_across / H;
    m->angle = nrot ? asum / nrot * 180 / 3.14159265358979323846 : 0;
    for (i = 0; i + 1 < k->n; i++) {
        int fe = k->frame[i + 1] - 1;
        double s = 0;
        if (k->frame[i + 1] - k->frame[i] < 2 || fe >= n) continue;
        for (j = 0; j < nj; j++) {
            double d = dist3(tr->world + ((size_t)fe * (size_t)nj + (size_t)j) * 3,
                             est->world + ((size_t)fe * (size_t)nj + (size_t)j) * 3);
            s += d;
            if (100 * d / H > m->endmax) m->endmax = 100 * d / H;
        }
        esum += 100 * s / nj / H;
        nint++;
    }
    m->end = nint ? esum / nint : 0;
    /* feet */
    for (i = 0; i < cs->nfeet; i++) {
        j = cs->feet[i];
        for (f = 0; f < n; f++) {
            double y = est->world[((size_t)f * (size_t)nj + (size_t)j) * 3 + 1];
            if (cs->ground - y > m->pen) m->pen = cs->ground - y;
        }
        for (f = 0; f < n;) {
            int a = f, g;
            double s0x, s0z, sl = 0;
            if (!cs->contact[(size_t)f * (size_t)nj + (size_t)j]) {
                f++;
                continue;
            }
            while (f < n && cs->contact[(size_t)f * (size_t)nj + (size_t)j]) f++;
            if (f - a < 2) continue;
            s0x = est->world[((size_t)a * (size_t)nj + (size_t)j) * 3];
            s0z = est->world[((size_t)a * (size_t)nj + (size_t)j) * 3 + 2];
            for (g = a + 1; g < f; g++) {
                double dx = est->world[((size_t)g * (size_t)nj + (size_t)j) * 3] - s0x;
                double dz = est->world[((size_t)g * (size_t)nj + (size_t)j) * 3 + 2] - s0z;
                double d = sqrt(dx * dx + dz * dz);
                if (d > sl) sl = d;
            }
            m->slide += sl;
            if (sl > m->slidemax) m->slidemax = sl;
            runs++;
        }
    }
    m->contacts = runs;
    m->slide = runs ? m->slide / runs / ucm : 0;
    m->slidemax /= ucm;
    m->pen /= ucm;
}

static void setup_contacts(const motion *tr, int n, double H, const char *ground_arg,
                           double ground, contact_setup *cs)
{
    int nj = tr->s.njoints, i, j, f;
    double dt = tr->s.frame_ns > 0 ? (double)tr->s.frame_ns * 1e-9 : 1.0 / 30;
    double hthr = 0.02 * H, vthr = 0.15 * H * dt; /* per frame */
    cs->nfeet = 0;
    for (j = 0; j < nj; j++)
        if (is_foot(tr->s.j[j].name)) cs->feet[cs->nfeet++] = j;
    cs->contact = (unsigned char *)calloc((size_t)n * (size_t)nj + 1, 1);
    if (!cs->contact) die_oom();
    cs->ground = ground;
    if (!ground_arg) {
        cs->ground = 0;
        for (i = 0; i < cs->nfeet; i++)
            for (f = 0; f < n; f++) {
                double y = tr->world[((size_t)f * (size_t)nj + (size_t)cs->feet[i]) * 3 + 1];
                if ((i == 0 && f == 0) || y < cs->ground) cs->ground = y;
            }
    }
    for (i = 0; i < cs->nfeet; i++) {
        double lo = 0;
        j = cs->feet[i];
        for (f = 0; f < n; f++) {
            double y = tr->world[((size_t)f * (size_t)nj + (size_t)j) * 3 + 1];
            if (f == 0 || y < lo) lo = y;
        }
        for (f = 0; f < n; f++) {
            const double *p = tr->world + ((size_t)f * (size_t)nj + (size_t)j) * 3;
            const double *pa = tr->world + ((size_t)(f > 0 ? f - 1 : f) * (size_t)nj + (size_t)j) * 3;
            const double *pb = tr->world + ((size_t)(f + 1 < n ? f + 1 : f) * (size_t)nj + (size_t)j) * 3;
            int span = (f > 0) + (f + 1 < n);
            double v = span ? dist3(pa, pb) / span : 0;
            cs->contact[(size_t)f * (size_t)nj + (size_t)j] = p[1] - lo < hthr && v < vthr;
        }
    }
}

static void print_fields(const metrics *m, const motion *tr)
{
    printf("mean=%.3f%% max=%.2f%% max_at=%s@%d angle=%.2fdeg end=%.3f%% endmax=%.2f%% pen=%.2fcm "
           "slide=%.2fcm slidemax=%.2fcm",
           m->mean, m->max, m->max_node >= 0 ? tr->s.j[m->max_node].name : "-", m->max_frame,
           m->angle, m->end, m->endmax, m->pen, m->slide, m->slidemax);
    if (m->have_eye)
        printf(" depth=%.3f%% across=%.3f%% max_depth=%.2f%% max_across=%.2f%%", m->depth, m->across,
               m->max_depth, m->max_across);
    printf(" p95=%.2f%%", m->p95);
}

static void target(const char *label, const char *what, int pass, const char *fmt, double a, double b)
{
    printf("target clip=%s %s: %s (", label, what, pass ? "PASS" : "FAIL");
    printf(fmt, a, b);
    printf(")\n");
}

static int has_word(const char *list, const char *w)
{
    size_t n = strlen(w);
    const char *p = list;
    while ((p = strstr(p, w))) {
        if ((p == list || p[-1] == ',') && (p[n] == 0 || p[n] == ',')) return 1;
        p += n;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static motion tr, est, plain, base;
    keyframes kf;
    contact_setup cs;
    metrics mt, mb, mp, mtruth;
    const char *truth_path = NULL, *est_path = NULL, *kf_path = NULL, *label = NULL;
    const char *ground_arg = NULL, *ucm_arg = NULL, *plain_path = NULL, *fps_arg = NULL;
    const char *targets = NULL, *wb_path = NULL, *cam_arg = NULL;
    double eye[3], *eyep = NULL;
    char tdef[64];
    int i, n, j, per_frame = 0, assumed = 0;
    double H, ucm = 1, ground = 0, ymin = 0, ymax = 0;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char **dst = NULL;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            fputs(help, stdout);
            fputs(help_options, stdout);
            return 0;
        }
        if (!strcmp(a, "--keyframes")) dst = &kf_path;
        else if (!strcmp(a, "--label")) dst = &label;
        else if (!strcmp(a, "--ground")) dst = &ground_arg;
        else if (!strcmp(a, "--units-per-cm")) dst = &ucm_arg;
        else if (!strcmp(a, "--plain")) dst = &plain_path;
        else if (!strcmp(a, "--fps")) dst = &fps_arg;
        else if (!strcmp(a, "--targets")) dst = &targets;
        else if (!strcmp(a, "--write-baseline")) dst = &wb_path;
        else if (!strcmp(a, "--camera")) dst = &cam_arg;
        else if (!strcmp(a, "--per-frame")) {
            per_frame = 1;
            continue;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "eval_track: unknown option '%s' (see eval_track --help)\n", a);
            return 2;
        } else if (!truth_path) {
            truth_path = a;
            continue;
        } else if (!est_path) {
            est_path = a;
            continue;
        } else {
            fprintf(stderr, "eval_track: two BVH files only (see eval_track --help)\n");
            return 2;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "eval_track: %s needs a value\n", a);
            return 2;
        }
        *dst = argv[++i];
    }
    if (!truth_path || !est_path || !kf_path) {
        fprintf(stderr, "eval_track: TRUTH.bvh, TRACKED.bvh and --keyframes are needed (see eval_track --help)\n");
        return 2;
    }
    if (ground_arg) {
        char *e;
        ground = strtod(ground_arg, &e);
        if (e == ground_arg || *e || !isfinite(ground)) {
            fprintf(stderr, "eval_track: --ground: '%s' is not a number\n", ground_arg);
            return 2;
        }
    }
    if (cam_arg) {
        /* f,cx,cy,W,H:ex,ey,ez:tx,ty,tz; only the eye is used. */
        double v[11];
        int k2 = 0, ok = 1;
        const char *p = cam_arg;
        for (k2 = 0; k2 < 11 && ok; k2++) {
            char *e;
            v[k2] = strtod(p, &e);
            if (e == p || !isfinite(v[k2])) ok = 0;
            else if (k2 < 10 && *e != (k2 == 4 || k2 == 7 ? ':' : ',')) ok = 0;
            else if (k2 == 10 && *e) ok = 0;
            p = e + (k2 < 10);
        }
        if (!ok) {
            fprintf(stderr, "eval_track: --camera: '%s' is not f,cx,cy,W,H:ex,ey,ez:tx,ty,tz\n", cam_arg);
            return 2;
        }
        eye[0] = v[5]; eye[1] = v[6]; eye[2] = v[7];
        eyep = eye;
    }
    if (ucm_arg) {
        char *e;
        ucm = strtod(ucm_arg, &e);
        if (e == ucm_arg || *e || !(ucm > 0 && ucm < 1e6)) {
            fprintf(stderr, "eval_track: --units-per-cm: '%s' is not a positive number\n", ucm_arg);
            return 2;
        }
    }
    if (targets) {
        const char *p = targets;
        while (*p) {
            size_t l = strcspn(p, ",");
            if (!((l == 8 && !strncmp(p, "accuracy", 8)) || (l == 5 && !strncmp(p, "drift", 5)) ||
                  (l == 6 && !strncmp(p, "ground", 6)) || (l == 4 && !strncmp(p, "none", 4)))) {
                fprintf(stderr, "eval_track: --targets: '%s': accuracy, drift, ground or none\n", targets);
                return 2;
            }
            p += l;
            if (*p) p++;
        }
    } else {
        snprintf(tdef, sizeof tdef, "accuracy%s%s", plain_path ? ",drift" : "", ground_arg ? ",ground" : "");
        targets = tdef;
    }
    if (!label) {
        const char *sl = strrchr(est_path, '/');
        label = sl ? sl + 1 : est_path;
    }
    if (!read_motion(truth_path, &tr) || !read_motion(est_path, &est)) return 1;
    if (plain_path && !read_motion(plain_path, &plain)) return 1;
    if (est.s.njoints != tr.s.njoints || (plain_path && plain.s.njoints != tr.s.njoints)) {
        fprintf(stderr, "eval_track: the files' hierarchies differ (%d, %d nodes)\n", tr.s.njoints,
                est.s.njoints);
        return 1;
    }
    for (j = 0; j < tr.s.njoints; j++)
        if (strcmp(tr.s.j[j].name, est.s.j[j].name) || tr.s.j[j].parent != est.s.j[j].parent ||
            (plain_path && (strcmp(tr.s.j[j].name, plain.s.j[j].name) || tr.s.j[j].parent != plain.s.j[j].parent))) {
            fprintf(stderr, "eval_track: node %d differs (%s / %s)\n", j, tr.s.j[j].name, est.s.j[j].name);
            return 1;
        }
    n = tr.nframes < est.nframes ? tr.nframes : est.nframes;
    if (plain_path && plain.nframes < n) n = plain.nframes;
    if (n < 1) {
        fprintf(stderr, "eval_track: no frames to compare\n");
        return 1;
    }
    if (!read_keyframes(kf_path, &tr.s, &kf)) return 1;
    for (j = 0; j < tr.s.njoints; j++) {
        double y = tr.world[3 * j + 1];
        if (!j || y < ymin) ymin = y;
        if (!j || y > ymax) ymax = y;
    }
    H = ymax - ymin;
    if (!(H > 0)) {
        fprintf(stderr, "eval_track: %s: frame 0 has no vertical extent\n", truth_path);
        return 1;
    }
    if (!ucm_arg) {
        if (H >= 100 && H <= 250) {
            ucm = 1;
        } else {
            ucm = H / 170;
            assumed = 1;
        }
    }
    make_baseline(&tr.s, &kf, n, &base);
    if (wb_path && !write_bvh(wb_path, &base)) return 1;
    setup_contacts(&tr, n, H, ground_arg, ground, &cs);
    if (!cs.nfeet) fprintf(stderr, "eval_track: no foot nodes (names with foot, toe, ankle): no pen/slide\n");
    metrics_of(&tr, &est, n, &kf, H, ucm, &cs, eyep, &mt);
    metrics_of(&tr, &base, n, &kf, H, ucm, &cs, eyep, &mb);
    metrics_of(&tr, &tr, n, &kf, H, ucm, &cs, NULL, &mtruth);
    if (plain_path) metrics_of(&tr, &plain, n, &kf, H, ucm, &cs, NULL, &mp);

    if (per_frame) {
        int nj = tr.s.njoints, f;
        for (f = 0; f < n; f++) {
            double s = 0, mx = 0, sb = 0, mxb = 0;
            for (j = 0; j < nj; j++) {
                double d = dist3(tr.world + ((size_t)f * nj + j) * 3, est.world + ((size_t)f * nj + j) * 3);
                double db = dist3(tr.world + ((size_t)f * nj + j) * 3, base.world + ((size_t)f * nj + j) * 3);
                s += d;
                sb += db;
                if (d > mx) mx = d;
                if (db > mxb) mxb = db;
            }
            printf("frame=%d mean=%.3f%% max=%.2f%% | baseline mean=%.3f%% max=%.2f%%\n", f,
                   100 * s / nj / H, 100 * mx / H, 100 * sb / nj / H, 100 * mxb / H);
        }
    }
    printf("clip=%s frames=%d keys=%d nodes=%d feet=%d contacts=%d height=%.2f units=%.1fcm%s ground=%.3f ",
           label, n, kf.n, tr.s.njoints, cs.nfeet, mt.contacts, H, H / ucm, assumed ? "(assumed)" : "",
           cs.ground);
    print_fields(&mt, &tr);
    if (plain_path) printf(" plain_end=%.3f%% plain_endmax=%.2f%%", mp.end, mp.endmax);
    if (fps_arg) printf(" fps=%s", fps_arg);
    printf(" | baseline ");
    print_fields(&mb, &tr);
    printf(" | truth pen=%.2fcm slide=%.2fcm slidemax=%.2fcm\n", mtruth.pen, mtruth.slide, mtruth.slidemax);

    if (has_word(targets, "accuracy")) {
        target(label, "mean<=baseline/2", mt.mean <= 0.5 * mb.mean, "%.3f%% vs %.3f%%", mt.mean, 0.5 * mb.mean);
        target(label, "mean<=2%", mt.mean <= 2.0, "%.3f%% vs %.0f%%", mt.mean, 2.0);
        target(label, "max<=6%", mt.max <= 6.0, "%.2f%% vs %.0f%%", mt.max, 6.0);
    }
    if (has_word(targets, "drift")) {
        if (plain_path)
            target(label, "end<=plain_end/5", mt.end * 5 <= mp.end, "%.3f%% vs %.3f%%", mt.end, mp.end / 5);
        else
            printf("target clip=%s end<=plain_end/5: SKIP (no --plain)\n", label);
    }
    if (has_word(targets, "ground")) {
        target(label, "pen<=1cm", mt.pen <= 1.0, "%.2fcm vs %.0fcm", mt.pen, 1.0);
        target(label, "slide<=2cm", mt.slide <= 2.0, "%.2fcm vs %.0fcm", mt.slide, 2.0);
    }
    free(cs.contact);
    free(kf.frame);
    free(kf.pose);
    free(tr.pose);
    free(tr.world);
    free(est.pose);
    free(est.world);
    free(plain.pose);
    free(plain.world);
    free(base.pose);
    free(base.world);
    return 0;
}
