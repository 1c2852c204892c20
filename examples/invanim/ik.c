/*
 * invanim ik POSITIONS.txt --skeleton S.bvh [--map MAP.txt] -o OUT.bvh
 *
 * Joint positions to the body model: every frame's pose (the root's
 * translation and every rotation) such that the skeleton's nodes meet the
 * given positions in least squares, warm-started from the previous frame
 * so the motion is continuous.  Levenberg-Marquardt on the ia_pose_dofs
 * parameters (the root's translation, then rotation increments in each
 * part's moving frame, eq. (2)), with the analytic Jacobian: a rotation
 * increment w of node j moves a node k below it by (R_j w) x (p_k - p_j).
 * The solve runs in double on the host; the pose goes out through the
 * core's ia_pose_to_channels (Euler angles continuous from frame to frame)
 * and is checked through the core's ia_fk for the residual report.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char ik_help[] =
    "usage: invanim ik POSITIONS.txt --skeleton S.bvh [--map MAP.txt] -o OUT.bvh\n"
    "                 [--iters N] [--fps F]\n"
    "\n"
    "Solve every frame's pose of the skeleton S.bvh (its root translation and\n"
    "every rotation; bone lengths are S.bvh's OFFSETs) so that its joints meet\n"
    "the positions in least squares, each frame starting from the previous\n"
    "one's pose (the first from S.bvh's rest pose, its root moved onto the\n"
    "root's position or the points' centroid), and write the motion as BVH.\n"
    "\n"
    "POSITIONS.txt is what invanim fk prints: lines `frame joint x y z`, frames\n"
    "0, 1, 2, ... in order (every frame present; a joint may be missing from\n"
    "some frames), `#` comments and blank lines skipped.  MAP.txt, when given,\n"
    "names which position is which node: lines `POSITION_NAME NODE_NAME` (NODE\n"
    "`-` ignores that position); without it, names are the skeleton's node\n"
    "names (End Sites as invanim fk names them).  A position name that is not\n"
    "mapped (or, without a map, not a node) is an error naming its line.\n"
    "\n"
    "Prints, after the motion is written, the residual of every observed node\n"
    "(the distance between its solved and given positions over all frames):\n"
    "\n"
    "  residual NODE rms=R max=M frames=N\n"
    "  residual all rms=R max=M worst=NODE\n"
    "\n"
    "(to standard error when OUT.bvh is `-`).\n"
    "\n"
    "  --iters N  most Levenberg-Marquardt trials per frame (default 30; the\n"
    "             first frame gets 10 times as many)\n"
    "  --fps F    frame rate of the output (default: S.bvh's Frame Time, or 25)\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (FILE:LINE named), 2 bad usage.\n";

typedef struct ik_obs {
    int frame, node;
    double p[3];
} ik_obs;

/* A line's fields: up to max blank-separated words. */
static int ik_words(char *line, char **w, int max)
{
    int n = 0;
    char *p = line;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == '\r') p++;
        if (!*p || *p == '#') break;
        if (n == max) return max + 1;
        w[n++] = p;
        while (*p && *p != ' ' && *p != '\t' && *p != '\r') p++;
        if (*p) *p++ = 0;
    }
    return n;
}

static int ik_node(const ia_skeleton *s, const char *name)
{
    int j;
    for (j = 0; j < s->njoints; j++)
        if (!strcmp(s->j[j].name, name)) return j;
    return -1;
}

/* The map: position names -> node (-2 ignored). */
typedef struct ik_map {
    int n;
    char **name;
    int *node;
} ik_map;

static int ik_read_map(const char *path, const ia_skeleton *s, ik_map *m)
{
    size_t len;
    char *text = cli_read_text("ik", path, &len), *line, *next;
    int ln = 0;
    memset(m, 0, sizeof *m);
    if (!text) return 0;
    m->name = (char **)calloc(len / 2 + 2, sizeof *m->name);
    m->node = (int *)calloc(len / 2 + 2, sizeof *m->node);
    for (line = text; line && *line; line = next) {
        char *w[3];
        int nw, k;
        next = strchr(line, '\n');
        if (next) *next++ = 0;
        ln++;
        nw = ik_words(line, w, 2);
        if (nw == 0) continue;
        if (nw != 2) {
            fprintf(stderr, "invanim ik: %s:%d: expected `POSITION_NAME NODE_NAME`\n", path, ln);
            free(text);
            return 0;
        }
        for (k = 0; k < m->n; k++)
            if (!strcmp(m->name[k], w[0])) {
                fprintf(stderr, "invanim ik: %s:%d: position %s mapped twice\n", path, ln, w[0]);
                free(text);
                return 0;
            }
        m->node[m->n] = strcmp(w[1], "-") ? ik_node(s, w[1]) : -2;
        if (m->node[m->n] == -1) {
            fprintf(stderr, "invanim ik: %s:%d: no node %s in the skeleton\n", path, ln, w[1]);
            free(text);
            return 0;
        }
        m->name[m->n] = strdup(w[0]);
        m->n++;
    }
    free(text);
    return 1;
}

/* ---- the solve, in double ---- */
typedef struct ik_model {
    const ia_skeleton *s;
    double off[INVANIM_MAX_JOINTS][3]; /* translation from the parent */
    int dof[INVANIM_MAX_JOINTS];       /* first parameter of a rotating node, -1 */
    int ndof;
} ik_model;

typedef struct ik_pose {
    double root[3];
    double r[INVANIM_MAX_JOINTS][3][3]; /* rotation relative to the parent */
} ik_pose;

static void mat_mul(double a[3][3], double b[3][3], double o[3][3])
{
    double t[3][3];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) t[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    memcpy(o, t, sizeof t);
}

static void rot_exp(const double w[3], double r[3][3])
{
    double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), a, b, k[3];
    int i, j;
    if (th < 1e-12) {
        a = 1, b = 0.5;
    } else {
        a = sin(th) / th;
        b = (1 - cos(th)) / (th * th);
    }
    k[0] = w[0], k[1] = w[1], k[2] = w[2];
    {
        double K[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}}, K2[3][3];
        mat_mul(K, K, K2);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) r[i][j] = (i == j) + a * K[i][j] + b * K2[i][j];
    }
}

/* World rotations and positions of every node. */
static void ik_fk(const ik_model *m, const ik_pose *p, double R[][3][3], double P[][3])
{
    int j, a;
    for (j = 0; j < m->s->njoints; j++) {
        int par = m->s->j[j].parent;
        const double *o = par < 0 ? p->root : m->off[j];
        if (par < 0) {
            memcpy(R[j], p->r[j], sizeof R[j]);
            for (a = 0; a < 3; a++) P[j][a] = o[a];
        } else {
            mat_mul(R[par], (double(*)[3])p->r[j], R[j]);
            for (a = 0; a < 3; a++)
                P[j][a] = P[par][a] + R[par][a][0] * o[0] + R[par][a][1] * o[1] + R[par][a][2] * o[2];
        }
    }
}

static double ik_cost(const ik_model *m, const ik_pose *p, const ik_obs *ob, int n)
{
    static double R[INVANIM_MAX_JOINTS][3][3], P[INVANIM_MAX_JOINTS][3];
    double c = 0;
    int i, a;
    ik_fk(m, p, R, P);
    for (i = 0; i < n; i++)
        for (a = 0; a < 3; a++) {
            double d = ob[i].p[a] - P[ob[i].node][a];
            c += d * d;
        }
    return c;
}

/* Cholesky solve of the n x n system a x = b (a destroyed); 0 if not definite. */
static int chol_solve(double *a, int n, double *b)
{
    int i, j, k;
    for (j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (k = 0; k < j; k++) d -= a[j * n + k] * a[j * n + k];
        if (d <= 0) return 0;
        d = sqrt(d);
        a[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double v = a[i * n + j];
            for (k = 0; k < j; k++) v -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = v / d;
        }
    }
    for (i = 0; i < n; i++) {
        double v = b[i];
        for (k = 0; k < i; k++) v -= a[i * n + k] * b[k];
        b[i] = v / a[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) {
        double v = b[i];
        for (k = i + 1; k < n; k++) v -= a[k * n + i] * b[k];
        b[i] = v / a[i * n + i];
    }
    return 1;
}

static void ik_apply(const ik_model *m, const ik_pose *p, const double *dx, ik_pose *o)
{
    int j;
    *o = *p;
    o->root[0] += dx[0], o->root[1] += dx[1], o->root[2] += dx[2];
    for (j = 0; j < m->s->njoints; j++)
        if (m->dof[j] >= 0) {
            double e[3][3];
            rot_exp(dx + m->dof[j], e);
            mat_mul(o->r[j], e, o->r[j]);
        }
}

/* Levenberg-Marquardt from p (updated in place). */
static void ik_solve(const ik_model *m, ik_pose *p, const ik_obs *ob, int n, int iters, double *jac,
                     double *A, double *g)
{
    static double R[INVANIM_MAX_JOINTS][3][3], P[INVANIM_MAX_JOINTS][3];
    int nd = m->ndof, it, i, a, b, k;
    double mu = 1e-3, cost = ik_cost(m, p, ob, n);
    static ik_pose trial;
    for (it = 0; it < iters && cost > 0; it++) {
        double tc, maxstep = 0;
        ik_fk(m, p, R, P);
        memset(jac, 0, sizeof(double) * (size_t)3 * n * nd);
        memset(g, 0, sizeof(double) * nd);
        for (i = 0; i < n; i++) {
            int node = ob[i].node;
            double *row = jac + (size_t)3 * i * nd;
            for (a = 0; a < 3; a++) row[a * nd + a] = 1; /* the root's translation */
            /* every rotating node on the path from the root */
            for (k = node; k >= 0; k = m->s->j[k].parent) {
                int d = m->dof[k];
                double v[3];
                if (d < 0) continue;
                v[0] = P[node][0] - P[k][0], v[1] = P[node][1] - P[k][1], v[2] = P[node][2] - P[k][2];
                for (b = 0; b < 3; b++) {
                    double ax[3] = {R[k][0][b], R[k][1][b], R[k][2][b]};
                    row[0 * nd + d + b] = ax[1] * v[2] - ax[2] * v[1];
                    row[1 * nd + d + b] = ax[2] * v[0] - ax[0] * v[2];
                    row[2 * nd + d + b] = ax[0] * v[1] - ax[1] * v[0];
                }
            }
        }
        /* normal equations */
        memset(A, 0, sizeof(double) * (size_t)nd * nd);
        for (i = 0; i < 3 * n; i++) {
            const double *row = jac + (size_t)i * nd;
            double r = ob[i / 3].p[i % 3] - P[ob[i / 3].node][i % 3];
            for (a = 0; a < nd; a++) {
                if (row[a] == 0) continue;
                g[a] += row[a] * r;
                for (b = 0; b <= a; b++) A[a * nd + b] += row[a] * row[b];
            }
        }
        for (;;) {
            static double Ad[INVANIM_MAX_DOF * INVANIM_MAX_DOF], gd[INVANIM_MAX_DOF];
            for (a = 0; a < nd; a++) {
                for (b = 0; b <= a; b++) Ad[a * nd + b] = A[a * nd + b];
                Ad[a * nd + a] += mu * (A[a * nd + a] + 1e-6) + 1e-9;
                gd[a] = g[a];
            }
            if (!chol_solve(Ad, nd, gd)) {
                mu *= 10;
                if (mu > 1e8) return;
                continue;
            }
            ik_apply(m, p, gd, &trial);
            tc = ik_cost(m, &trial, ob, n);
            if (tc < cost) {
                for (a = 0; a < nd; a++) maxstep = fmax(maxstep, fabs(gd[a]));
                *p = trial;
                cost = tc;
                mu = fmax(mu / 10, 1e-7);
                break;
            }
            mu *= 10;
            if (mu > 1e8) return;
            it++;
            if (it >= iters) return;
        }
        if (maxstep < 1e-7) return;
    }
}

int ia_cmd_ik(int argc, char **argv)
{
    static ia_skeleton s;
    static ia_pose cp;
    static ia_xform world[INVANIM_MAX_JOINTS];
    static ik_model m;
    static ik_pose pose;
    const char *ppath = NULL, *spath = NULL, *mpath = NULL, *opath = NULL, *v;
    char *stext = NULL, *text = NULL, *line, *next;
    size_t slen, len, motion_at, nobs = 0, capobs = 0, i;
    int motion_line, iters = 30, j, ln = 0, nframes = 0, f, rc = 1, a;
    double fps = 0, *jac = NULL, *A = NULL, *g = NULL;
    ik_obs *obs = NULL;
    ik_map map;
    ia_fix *values = NULL, *prev = NULL;
    double *sum2 = NULL, *mx = NULL;
    long *cnt = NULL;
    FILE *out = NULL, *rep;
    char *tmp = NULL;
    size_t *fstart = NULL;

    memset(&map, 0, sizeof map);
    if (cli_wants_help(argc, argv)) {
        fputs(ik_help, stdout);
        return 0;
    }
    for (j = 1; j < argc; j++) {
        if (!strcmp(argv[j], "--skeleton")) {
            if (!(spath = cli_value("ik", argc, argv, &j))) return 2;
        } else if (!strcmp(argv[j], "--map")) {
            if (!(mpath = cli_value("ik", argc, argv, &j))) return 2;
        } else if (!strcmp(argv[j], "-o")) {
            if (!(opath = cli_value("ik", argc, argv, &j))) return 2;
        } else if (!strcmp(argv[j], "--iters")) {
            if (!(v = cli_value("ik", argc, argv, &j))) return 2;
            if (!cli_int("ik", "--iters", v, 1, 100000, &iters)) return 2;
        } else if (!strcmp(argv[j], "--fps")) {
            if (!(v = cli_value("ik", argc, argv, &j))) return 2;
            if (!cli_double("ik", "--fps", v, 0.01, 100000, &fps)) return 2;
        } else if (argv[j][0] == '-' && argv[j][1]) {
            fprintf(stderr, "invanim ik: unknown option '%s' (see invanim ik --help)\n", argv[j]);
            return 2;
        } else if (!ppath) {
            ppath = argv[j];
        } else {
            fprintf(stderr, "invanim ik: one positions file only (see invanim ik --help)\n");
            return 2;
        }
    }
    if (!ppath || !spath || !opath) {
        fprintf(stderr, "invanim ik: need POSITIONS.txt, --skeleton S.bvh and -o OUT.bvh (see invanim ik --help)\n");
        return 2;
    }
    {
        const char *outs[1] = {opath}, *ins[3] = {ppath, spath, mpath};
        if (!cli_outputs_distinct("ik", outs, 1, ins, mpath ? 3 : 2)) return 1;
    }
    if (!cli_read_bvh("ik", spath, &s, &stext, &slen, &motion_at, &motion_line)) return 1;
    if (!s.j[0].has_pos) {
        fprintf(stderr, "invanim ik: %s: the root %s has no position channels (the root's translation is solved)\n",
                spath, s.j[0].name);
        goto done;
    }
    if (mpath && !ik_read_map(mpath, &s, &map)) goto done;
    /* the model */
    m.s = &s;
    m.ndof = 3;
    for (j = 0; j < s.njoints; j++) {
        m.off[j][0] = ia_fix_to_double(s.j[j].offset.x);
        m.off[j][1] = ia_fix_to_double(s.j[j].offset.y);
        m.off[j][2] = ia_fix_to_double(s.j[j].offset.z);
        m.dof[j] = -1;
        if (s.j[j].has_rot) {
            m.dof[j] = m.ndof;
            m.ndof += 3;
        }
    }
    if (m.ndof > INVANIM_MAX_DOF) {
        fprintf(stderr, "invanim ik: %s: %d parameters, more than INVANIM_MAX_DOF (%d)\n", spath, m.ndof,
                INVANIM_MAX_DOF);
        goto done;
    }
    /* the positions */
    if (!(text = cli_read_text("ik", ppath, &len))) goto done;
    for (line = text; line && *line; line = next) {
        char *w[6];
        int nw, node = -1, k;
        long fr;
        double xyz[3];
        next = strchr(line, '\n');
        if (next) *next++ = 0;
        ln++;
        nw = ik_words(line, w, 5);
        if (nw == 0) continue;
        if (nw != 5) {
            fprintf(stderr, "invanim ik: %s:%d: expected `frame joint x y z`\n", ppath, ln);
            goto done;
        }
        if (cli_long_text(w[0], strlen(w[0]), 0, 10000000, &fr) != CLI_NUM_OK) {
            fprintf(stderr, "invanim ik: %s:%d: frame '%s' is not an integer in 0..10000000\n", ppath, ln, w[0]);
            goto done;
        }
        for (k = 0; k < 3; k++)
            if (cli_double_text(w[2 + k], strlen(w[2 + k]), -1e7, 1e7, &xyz[k]) != CLI_NUM_OK) {
                fprintf(stderr, "invanim ik: %s:%d: %c '%s' is not a number in -1e7..1e7\n", ppath, ln, "xyz"[k],
                        w[2 + k]);
                goto done;
            }
        if (mpath) {
            for (k = 0; k < map.n; k++)
                if (!strcmp(map.name[k], w[1])) break;
            if (k == map.n) {
                fprintf(stderr, "invanim ik: %s:%d: position %s is not in the map %s\n", ppath, ln, w[1], mpath);
                goto done;
            }
            node = map.node[k];
            if (node == -2) continue;
        } else {
            node = ik_node(&s, w[1]);
            if (node < 0) {
                fprintf(stderr, "invanim ik: %s:%d: no node %s in the skeleton %s (give --map)\n", ppath, ln, w[1],
                        spath);
                goto done;
            }
        }
        if (fr != nframes - 1 && fr != nframes) {
            fprintf(stderr, "invanim ik: %s:%d: frame %ld after frame %d (frames go 0, 1, 2, ... in order)\n", ppath,
                    ln, fr, nframes - 1);
            goto done;
        }
        if (fr == nframes) nframes++;
        for (i = nobs; i > 0 && obs[i - 1].frame == fr; i--)
            if (obs[i - 1].node == node) {
                fprintf(stderr, "invanim ik: %s:%d: node %s given twice in frame %ld\n", ppath, ln, s.j[node].name, fr);
                goto done;
            }
        if (nobs == capobs) {
            ik_obs *no;
            capobs = capobs ? 2 * capobs : 4096;
            no = (ik_obs *)realloc(obs, capobs * sizeof *obs);
            if (!no) {
                fprintf(stderr, "invanim ik: out of memory\n");
                goto done;
            }
            obs = no;
        }
        obs[nobs].frame = (int)fr;
        obs[nobs].node = node;
        memcpy(obs[nobs].p, xyz, sizeof xyz);
        nobs++;
    }
    if (nframes == 0) {
        fprintf(stderr, "invanim ik: %s: no position line\n", ppath);
        goto done;
    }
    fstart = (size_t *)calloc((size_t)nframes + 1, sizeof *fstart);
    jac = (double *)malloc(sizeof(double) * 3 * (size_t)(s.njoints + 1) * (size_t)m.ndof);
    A = (double *)malloc(sizeof(double) * (size_t)m.ndof * (size_t)m.ndof);
    g = (double *)malloc(sizeof(double) * (size_t)m.ndof);
    values = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *values);
    prev = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *prev);
    sum2 = (double *)calloc((size_t)s.njoints, sizeof *sum2);
    mx = (double *)calloc((size_t)s.njoints, sizeof *mx);
    cnt = (long *)calloc((size_t)s.njoints, sizeof *cnt);
    if (!fstart || !jac || !A || !g || !values || !prev || !sum2 || !mx || !cnt) {
        fprintf(stderr, "invanim ik: out of memory\n");
        goto done;
    }
    for (i = 0, f = 0; f < nframes; f++) {
        fstart[f] = i;
        while (i < nobs && obs[i].frame == f) i++;
    }
    fstart[nframes] = nobs;
    for (f = 0; f < nframes; f++) {
        /* a frame with no observed node of the skeleton cannot be solved */
        if (fstart[f + 1] == fstart[f]) {
            fprintf(stderr, "invanim ik: %s: frame %d has no position of a skeleton node\n", ppath, f);
            goto done;
        }
    }
    if (fps <= 0) fps = s.frame_ns > 0 ? 1e9 / (double)s.frame_ns : 25;
    s.frame_ns = (int64_t)(1e9 / fps + 0.5);
    /* the rest pose, the root on its position or the first frame's centroid */
    memset(&pose, 0, sizeof pose);
    for (j = 0; j < s.njoints; j++)
        for (a = 0; a < 3; a++) pose.r[j][a][a] = 1;
    {
        double c[3] = {0, 0, 0};
        size_t k, n0 = fstart[1];
        int root_seen = 0;
        for (k = 0; k < n0; k++) {
            for (a = 0; a < 3; a++) c[a] += obs[k].p[a] / (double)n0;
            if (obs[k].node == 0) root_seen = 1, memcpy(pose.root, obs[k].p, sizeof pose.root);
        }
        if (!root_seen) memcpy(pose.root, c, sizeof c);
    }
    out = cli_open_tmp("ik", opath, &tmp);
    if (!out) goto done;
    {
        size_t need = ia_bvh_write_hierarchy(&s, nframes, NULL, 0);
        char *h = (char *)malloc(need + 1);
        if (!h) {
            fprintf(stderr, "invanim ik: out of memory\n");
            goto done;
        }
        ia_bvh_write_hierarchy(&s, nframes, h, need + 1);
        fputs(h, out);
        free(h);
    }
    for (f = 0; f < nframes; f++) {
        const ik_obs *ob = obs + fstart[f];
        int n = (int)(fstart[f + 1] - fstart[f]);
        static double R[INVANIM_MAX_JOINTS][3][3], P[INVANIM_MAX_JOINTS][3];
        static char row[1 << 16];
        int k;
        ik_solve(&m, &pose, ob, n, f == 0 ? 10 * iters : iters, jac, A, g);
        ik_fk(&m, &pose, R, P);
        /* to channels through the core */
        for (j = 0; j < s.njoints; j++) {
            int b;
            cp.pos[j] = s.j[j].offset;
            for (a = 0; a < 3; a++)
                for (b = 0; b < 3; b++) cp.rot[j].m[a][b] = ia_unit_from_double(pose.r[j][a][b]);
        }
        cp.pos[0] = ia_vec3_make(ia_fix_from_double(pose.root[0]), ia_fix_from_double(pose.root[1]),
                                 ia_fix_from_double(pose.root[2]));
        ia_pose_to_channels(&s, &cp, f ? prev : NULL, values);
        memcpy(prev, values, sizeof *values * (size_t)s.nchannels);
        if (ia_bvh_write_frame(&s, values, row, sizeof row) >= sizeof row) {
            fprintf(stderr, "invanim ik: a frame's row is too long\n");
            goto done;
        }
        fputs(row, out);
        /* the residual of what is written: the channels read back through the core */
        ia_pose_from_channels(&s, values, &cp);
        ia_fk(&s, &cp, world);
        for (k = 0; k < n; k++) {
            double d2 = 0, dd;
            const ia_vec3 *t = &world[ob[k].node].t;
            dd = ob[k].p[0] - ia_fix_to_double(t->x), d2 += dd * dd;
            dd = ob[k].p[1] - ia_fix_to_double(t->y), d2 += dd * dd;
            dd = ob[k].p[2] - ia_fix_to_double(t->z), d2 += dd * dd;
            sum2[ob[k].node] += d2;
            cnt[ob[k].node]++;
            if (sqrt(d2) > mx[ob[k].node]) mx[ob[k].node] = sqrt(d2);
        }
    }
    if (!cli_commit_tmp("ik", opath, out, tmp)) {
        out = NULL;
        goto done;
    }
    out = NULL;
    rep = strcmp(opath, "-") ? stdout : stderr;
    {
        double all2 = 0, allmx = 0;
        long allc = 0;
        int worst = -1;
        for (j = 0; j < s.njoints; j++) {
            if (!cnt[j]) continue;
            fprintf(rep, "residual %s rms=%.6f max=%.6f frames=%ld\n", s.j[j].name, sqrt(sum2[j] / cnt[j]), mx[j],
                    cnt[j]);
            all2 += sum2[j];
            allc += cnt[j];
            if (mx[j] > allmx) allmx = mx[j], worst = j;
        }
        fprintf(rep, "residual all rms=%.6f max=%.6f worst=%s\n", sqrt(all2 / allc), allmx,
                worst >= 0 ? s.j[worst].name : "-");
    }
    rc = 0;
done:
    if (out) cli_abort_tmp(out, tmp);
    for (j = 0; j < map.n; j++) free(map.name[j]);
    free(map.name);
    free(map.node);
    free(stext);
    free(text);
    free(obs);
    free(fstart);
    free(jac);
    free(A);
    free(g);
    free(values);
    free(prev);
    free(sum2);
    free(mx);
    free(cnt);
    return rc;
}
