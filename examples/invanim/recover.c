/*
 * invanim recover IN.bvh --database DB.bvh [DB.bvh ...] --hidden JOINT[,JOINT...]
 *                 -o OUT.bvh [--method eigen|match|mean] [--dims K]
 *                 [--ridge R] [--smooth LAMBDA] [--confidence FILE] [--ground]
 *
 * The paper's chapter 5.1: the joints a shot never shows (the legs of an
 * actor filmed from the waist up) recovered from a motion database of
 * other clips of the same skeleton, through the core's ia_db_* API.
 * Every rotation channel of the hidden joints and of the joints below
 * them is recovered; every other value of IN is copied as it stands in
 * the text (the same bytes), with IN's hierarchy and frame count.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define RECOVER_DIMS 12
#define RECOVER_RIDGE 1.0
#define RECOVER_SMOOTH 8.0
#define RECOVER_WINDOW 5
/* --ground: contact where a foot point is at most GROUND_HEIGHT (of the
 * body's height) above its floor height and moves at most GROUND_SPEED
 * (body heights per second) horizontally, for GROUND_MINLEN frames; the
 * floor height of each point the GROUND_QUANTILE quantile of its height
 * over the database's frames; the IK's damping and steps. */
#define GROUND_HEIGHT 0.02
#define GROUND_SPEED 0.5
#define GROUND_MINLEN 3
#define GROUND_QUANTILE 0.1
#define GROUND_LAMBDA 0.2
#define GROUND_ITERS 8

static const char recover_help[] =
    "usage: invanim recover IN.bvh --database DB.bvh [DB.bvh ...] --hidden JOINT[,JOINT...]\n"
    "                       -o OUT.bvh [--method eigen|match|mean] [--dims K] [--ridge R]\n"
    "                       [--smooth LAMBDA] [--window W] [--no-centre] [--confidence FILE]\n"
    "                       [--ground] [--ground-height H] [--ground-speed V]\n"
    "                       [--ground-damping L]\n"
    "\n"
    "Recover the joints a shot does not show from a motion database (the paper's\n"
    "chapter 5.1).  The database is every frame of the DB clips (one skeleton:\n"
    "IN's joints, parents and channels), as pose vectors (each joint's rotation\n"
    "relative to its parent, the pelvis's heading removed, relative to the\n"
    "database's mean rotation) and their KL expansion x = mean + E y.  Every\n"
    "rotation channel of the hidden joints and of every joint below them is\n"
    "recovered frame by frame; every other value of IN is copied unchanged (the\n"
    "same text), and OUT has IN's hierarchy and frame count.\n"
    "\n"
    "  --method eigen   (default) the eigenspace: y from the observed joints by\n"
    "                   least squares regularised by the expansion's Gaussian\n"
    "                   (--ridge), the hidden part mean + E y\n"
    "  --method match   the database frame whose observed joints are nearest\n"
    "                   over W frames either side (--window); its inverse\n"
    "                   distance is the frame's confidence\n"
    "  --method mean    the database's mean pose (a baseline)\n"
    "  --dims K         KL axes, 1..12 (default 12)\n"
    "  --ridge R        weight of the prior on y (default 1: the MAP estimate;\n"
    "                   0: plain least squares)\n"
    "  --smooth LAMBDA  eigen and match: the sequence smoothed, each frame moved\n"
    "                   less the higher its confidence: the weight of the second\n"
    "                   differences against the confidence-weighted distance to\n"
    "                   the per-frame result, 0..4096 (default 8; 0: none)\n"
    "  --window W       match: frames either side compared, 0..100 (default 5;\n"
    "                   0: the frame alone)\n"
    "  --no-centre      keep each clip's mean pose: by default each database clip\n"
    "                   and IN are centred on their own mean pose vector (a\n"
    "                   performer's posture, a style's offset) and the database's\n"
    "                   mean is put back, so the motion about it is matched\n"
    "  --confidence FILE  write `frame confidence` lines: the partial match's\n"
    "                   inverse distance (radians over the observed joints)\n"
    "  --ground         feet on the ground: in each hidden chain (a leg) its\n"
    "                   last joint and that joint's parent (the toes and the\n"
    "                   ankle) are put where the matched database frame has\n"
    "                   them relative to the pelvis, in the pelvis's heading\n"
    "                   frame; a point in contact with the floor is put on it\n"
    "                   and kept still while the contact lasts; the chain's\n"
    "                   rotations reach them by a damped least-squares IK.\n"
    "                   In contact: at most H above the point's floor height\n"
    "                   (the 10th percentile of its height over the database's\n"
    "                   frames) and moving at most V horizontally\n"
    "  --ground-height H  of the body's height, 0..1 (default 0.02)\n"
    "  --ground-speed V   body heights per second, 0..100 (default 0.5)\n"
    "  --ground-damping L the IK's damping, in leg lengths per radian,\n"
    "                   0.001..100 (default 0.2)\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (a hidden name that is not a joint, an empty\n"
    "database, a clip of another skeleton: named; nothing is written), 2 bad\n"
    "usage.\n";

#define SUB "recover"

/* Append to a growing buffer. */
typedef struct rbuf {
    char *p;
    size_t n, cap;
} rbuf;

static int rb_put(rbuf *b, const char *s, size_t n)
{
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 1 << 16;
        char *q;
        while (b->n + n + 1 > cap) cap *= 2;
        q = (char *)realloc(b->p, cap);
        if (!q) return 0;
        b->p = q;
        b->cap = cap;
    }
    memcpy(b->p + b->n, s, n);
    b->n += n;
    b->p[b->n] = 0;
    return 1;
}

static int rb_fix(rbuf *b, ia_fix v)
{
    char t[48];
    int n = snprintf(t, sizeof t, "%.6f", ia_fix_to_double(v));
    if (!strcmp(t, "-0.000000")) return rb_put(b, t + 1, (size_t)n - 1);
    return rb_put(b, t, (size_t)n);
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v' || c == '\n'; }

typedef struct clip {
    const char *path;
    ia_skeleton s;
    char *text;
    size_t len, motion_at;
    int motion_line;
} clip;

/* Every frame of a clip through fn (pose by pose). */
static int each_pose(const clip *c, const ia_skeleton *s, ia_fix *values, ia_pose *pose,
                     int (*fn)(void *u, const ia_pose *p), void *u)
{
    ia_bvh_reader rd;
    ia_bvh_error err;
    ia_status st;
    ia_bvh_reader_init(&rd, c->text, c->len, c->motion_at, c->motion_line);
    for (;;) {
        st = ia_bvh_next_frame(&rd, &c->s, values, &err);
        if (st == IA_ERR_EOF) return 1;
        if (st != IA_OK) {
            fprintf(stderr, "invanim %s: %s:%d: %s\n", SUB, c->path, err.line, err.msg);
            return 0;
        }
        ia_pose_from_channels(s, values, pose);
        if (!fn(u, pose)) return 0;
    }
}

typedef struct db_ctx {
    ia_db *db;
    const ia_skeleton *s;
} db_ctx;

static int add_ref(void *u, const ia_pose *p)
{
    db_ctx *c = (db_ctx *)u;
    ia_db_ref_add(c->db, c->s, p);
    return 1;
}

static int add_sample(void *u, const ia_pose *p)
{
    db_ctx *c = (db_ctx *)u;
    return ia_db_add(c->db, c->s, p) == IA_OK;
}

/* --ground: the hidden chains and their foot points */
#define GROUND_MAX_LEGS 8
typedef struct ground_ctx {
    const ia_skeleton *s;
    int nlegs, top[GROUND_MAX_LEGS], eff[GROUND_MAX_LEGS][2];
    double *h[GROUND_MAX_LEGS][2]; /* the database's heights of each point */
    double *o[GROUND_MAX_LEGS][2]; /* each sample's point in the pelvis's heading frame: x, y (world), z */
    int n;
    double size; /* the body's height, the database's first frame */
    ia_fix lambda; /* the IK's damping */
    const ia_posevec_layout *lay;
} ground_ctx;

static int add_heights(void *u, const ia_pose *p)
{
    ground_ctx *g = (ground_ctx *)u;
    static ia_xform world[INVANIM_MAX_JOINTS];
    int l, e;
    ia_fix heading;
    double c, sn;
    ia_fk(g->s, p, world);
    if (!g->n) g->size = ia_fix_to_double(ia_posevec_size(g->s, g->lay, world));
    static ia_rot3 rot[INVANIM_MAX_JOINTS];
    ia_posevec_rotations(g->s, g->lay, p, rot, &heading);
    c = cos(ia_fix_to_double(heading));
    sn = sin(ia_fix_to_double(heading));
    for (l = 0; l < g->nlegs; l++)
        for (e = 0; e < 2; e++) {
            const ia_vec3 *q = &world[g->eff[l][e]].t, *pv = &world[g->lay->pelvis].t;
            double dx = ia_fix_to_double(q->x - pv->x), dz = ia_fix_to_double(q->z - pv->z);
            double *o = g->o[l][e] + 3 * (size_t)g->n;
            g->h[l][e][g->n] = ia_fix_to_double(q->y);
            o[0] = c * dx - sn * dz; /* turned by -heading about +Y */
            o[1] = ia_fix_to_double(q->y);
            o[2] = sn * dx + c * dz;
        }
    g->n++;
    return 1;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The pose of frame t: IN's row with the hidden joints' rotations from
 * the recovered pose vector. */
static void build_pose(const ia_skeleton *s, const ia_posevec_layout *lay, const ia_fix *row, const ia_fix *recx,
                       const uint8_t *hidden, ia_pose *pose)
{
    int i, j;
    ia_pose_from_channels(s, row, pose);
    for (i = 0; i < lay->njoints; i++) {
        j = lay->joint[i];
        if (hidden[j]) ia_posevec_joint_rotation(lay, recx, i, &pose->rot[j]);
    }
    for (j = 0; j < s->njoints; j++) { /* hidden joints left out of the vector: no rotation */
        int inl = 0;
        for (i = 0; i < lay->njoints; i++) inl |= lay->joint[i] == j;
        if (hidden[j] && !inl) ia_rot3_identity(&pose->rot[j]);
    }
}

/* --ground, frame t: each leg's IK toward its targets; 0 (named) when a
 * solve fails. */
static int ground_frame(const ground_ctx *g, const ia_skeleton *s, const char *inpath, int t,
                        ia_vec3 *tgt[GROUND_MAX_LEGS][2], ia_pose *pose)
{
    int l, j;
    for (l = 0; l < g->nlegs; l++) {
        ia_vec3 tg[2];
        ia_fix len = 0;
        ia_status st;
        tg[0] = tgt[l][0][t];
        tg[1] = tgt[l][1][t];
        { /* the toe's target at the foot's length from the ankle's, so both can be met */
            ia_vec3 d = ia_vec3_sub(tg[1], tg[0]), u;
            if (ia_vec3_normalize(d, &u) == IA_OK)
                tg[1] = ia_vec3_add(tg[0], ia_vec3_scale(u, ia_vec3_norm(pose->pos[g->eff[l][1]])));
        }
        for (j = g->eff[l][1]; j != g->top[l] && j >= 0; j = s->j[j].parent)
            len = ia_fix_add(len, ia_vec3_norm(pose->pos[j]));
        st = ia_ground_ik(s, pose, g->top[l], g->eff[l], tg, 2, len > 0 ? len : IA_FIX_ONE,
                          g->lambda, GROUND_ITERS);
        if (st) {
            fprintf(stderr, "invanim %s: %s: frame %d: --ground: the IK of %s failed: %s\n", SUB, inpath, t,
                    s->j[g->top[l]].name, ia_strerror(st));
            return 0;
        }
    }
    return 1;
}

int ia_cmd_recover(int argc, char **argv)
{
    static ia_db db;
    static ia_pose pose;
    static clip in;
    clip *dbc = NULL;
    const char *inpath = NULL, *outpath = NULL, *confpath = NULL, *hidden_arg = NULL, *method = "eigen", *v;
    int ndb = 0, i, j, t, k = RECOVER_DIMS, window = RECOVER_WINDOW, ret = 1, nframes = 0, total = 0, nobs, dim;
    double ridge = RECOVER_RIDGE, smooth = RECOVER_SMOOTH;
    uint8_t hidden[INVANIM_MAX_JOINTS], obs[INVANIM_KL_MAX_DIM];
    ia_fix *values = NULL, *rows = NULL, *rec = NULL, *xs = NULL, *conf = NULL, *outv = NULL, *prev = NULL;
    size_t *span = NULL;
    void *mem = NULL, *work = NULL;
    rbuf out = {NULL, 0, 0}, cb = {NULL, 0, 0};
    ia_status st;
    char **dbpaths;
    int *bestv = NULL;
    int centre = 1, ground = 0;
    double ground_height = GROUND_HEIGHT, ground_speed = GROUND_SPEED, ground_damping = GROUND_LAMBDA;
    static ground_ctx gc;
    ia_vec3 *gtgt[GROUND_MAX_LEGS][2] = {{NULL}}; /* --ground: each foot point's target per frame */
    uint8_t *gcontact = NULL;
    ia_vec3 *gq[GROUND_MAX_LEGS][2] = {{NULL}};
    double gsum[INVANIM_KL_MAX_DIM] = {0};
    ia_fix gmean[INVANIM_KL_MAX_DIM];

    if (cli_wants_help(argc, argv)) {
        fputs(recover_help, stdout);
        return 0;
    }
    dbpaths = (char **)calloc((size_t)argc + 1, sizeof *dbpaths);
    if (!dbpaths) { fprintf(stderr, "invanim %s: out of memory\n", SUB); return 1; }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--database")) {
            int before = ndb;
            while (i + 1 < argc && !(argv[i + 1][0] == '-' && argv[i + 1][1])) dbpaths[ndb++] = argv[++i];
            if (ndb == before) {
                fprintf(stderr, "invanim %s: --database: no BVH file after it\n", SUB);
                goto usage;
            }
        } else if (!strcmp(argv[i], "--hidden")) {
            if (!(hidden_arg = cli_value(SUB, argc, argv, &i))) goto usage;
        } else if (!strcmp(argv[i], "-o")) {
            if (!(outpath = cli_value(SUB, argc, argv, &i))) goto usage;
        } else if (!strcmp(argv[i], "--confidence")) {
            if (!(confpath = cli_value(SUB, argc, argv, &i))) goto usage;
        } else if (!strcmp(argv[i], "--method")) {
            if (!(method = cli_value(SUB, argc, argv, &i))) goto usage;
            if (strcmp(method, "eigen") && strcmp(method, "match") && strcmp(method, "mean")) {
                fprintf(stderr, "invanim %s: --method: '%s' is not eigen, match or mean\n", SUB, method);
                goto usage;
            }
        } else if (!strcmp(argv[i], "--dims")) {
            if (!(v = cli_value(SUB, argc, argv, &i)) || !cli_int(SUB, "--dims", v, 1, INVANIM_KL_MAX_AXES, &k))
                goto usage;
        } else if (!strcmp(argv[i], "--ridge")) {
            if (!(v = cli_value(SUB, argc, argv, &i)) || !cli_double(SUB, "--ridge", v, 0, 4096, &ridge)) goto usage;
        } else if (!strcmp(argv[i], "--window")) {
            if (!(v = cli_value(SUB, argc, argv, &i)) || !cli_int(SUB, "--window", v, 0, 100, &window)) goto usage;
        } else if (!strcmp(argv[i], "--ground")) {
            ground = 1;
        } else if (!strcmp(argv[i], "--ground-height")) {
            if (!(v = cli_value(SUB, argc, argv, &i)) || !cli_double(SUB, "--ground-height", v, 0, 1, &ground_height))
                goto usage;
        } else if (!strcmp(argv[i], "--ground-damping")) {
            if (!(v = cli_value(SUB, argc, argv, &i)) ||
                !cli_double(SUB, "--ground-damping", v, 0.001, 100, &ground_damping))
                goto usage;
        } else if (!strcmp(argv[i], "--ground-speed")) {
            if (!(v = cli_value(SUB, argc, argv, &i)) || !cli_double(SUB, "--ground-speed", v, 0, 100, &ground_speed))
                goto usage;
        } else if (!strcmp(argv[i], "--no-centre")) {
            centre = 0;
        } else if (!strcmp(argv[i], "--smooth")) {
            if (!(v = cli_value(SUB, argc, argv, &i)) || !cli_double(SUB, "--smooth", v, 0, 4096, &smooth))
                goto usage;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim %s: unknown option '%s' (see invanim %s --help)\n", SUB, argv[i], SUB);
            goto usage;
        } else if (!inpath) {
            inpath = argv[i];
        } else {
            fprintf(stderr, "invanim %s: one input BVH only ('%s'; see invanim %s --help)\n", SUB, argv[i], SUB);
            goto usage;
        }
    }
    if (!inpath || !ndb || !hidden_arg || !outpath) {
        fprintf(stderr, "invanim %s: %s missing (see invanim %s --help)\n", SUB,
                !inpath ? "IN.bvh" : !ndb ? "--database" : !hidden_arg ? "--hidden" : "-o OUT.bvh", SUB);
        goto usage;
    }
    {
        const char *outs[2];
        const char **ins = (const char **)calloc((size_t)ndb + 1, sizeof *ins);
        int ok;
        if (!ins) { fprintf(stderr, "invanim %s: out of memory\n", SUB); goto done; }
        ins[0] = inpath;
        for (i = 0; i < ndb; i++) ins[i + 1] = dbpaths[i];
        outs[0] = outpath;
        outs[1] = confpath;
        ok = cli_outputs_distinct(SUB, outs, 2, ins, ndb + 1);
        free(ins);
        if (!ok) goto usage;
    }

    /* the input and the database's clips, one skeleton */
    in.path = inpath;
    if (!cli_read_bvh(SUB, inpath, &in.s, &in.text, &in.len, &in.motion_at, &in.motion_line)) goto done;
    dbc = (clip *)calloc((size_t)ndb, sizeof *dbc);
    if (!dbc) { fprintf(stderr, "invanim %s: out of memory\n", SUB); goto done; }
    for (i = 0; i < ndb; i++) {
        int m;
        dbc[i].path = dbpaths[i];
        if (!cli_read_bvh(SUB, dbpaths[i], &dbc[i].s, &dbc[i].text, &dbc[i].len, &dbc[i].motion_at,
                          &dbc[i].motion_line))
            goto done;
        m = ia_skeleton_mismatch(&in.s, &dbc[i].s);
        if (m >= 0) {
            const char *name = m < dbc[i].s.njoints ? dbc[i].s.j[m].name : in.s.j[m].name;
            fprintf(stderr,
                    "invanim %s: %s: joint '%s' is not as in %s (another skeleton: joints, parents and channels "
                    "must match)\n",
                    SUB, dbpaths[i], name, inpath);
            goto done;
        }
        total += dbc[i].s.nframes;
    }
    if (total < 2) {
        fprintf(stderr, "invanim %s: the database has %s (", SUB, total ? "one frame, fewer than 2" : "no frame");
        for (i = 0; i < ndb; i++) fprintf(stderr, "%s%s", i ? ", " : "", dbpaths[i]);
        fprintf(stderr, ")\n");
        goto done;
    }
    if (total > INVANIM_DB_MAX_SAMPLES) {
        fprintf(stderr, "invanim %s: the database has %d frames, more than its capacity (%d)\n", SUB, total,
                INVANIM_DB_MAX_SAMPLES);
        goto done;
    }

    /* the hidden joints and every joint below them */
    memset(hidden, 0, sizeof hidden);
    {
        const char *p = hidden_arg;
        for (;;) {
            const char *e = strchr(p, ',');
            size_t n = e ? (size_t)(e - p) : strlen(p);
            int found = -1;
            for (j = 0; j < in.s.njoints; j++)
                if (!in.s.j[j].end_site && strlen(in.s.j[j].name) == n && !memcmp(in.s.j[j].name, p, n)) found = j;
            if (found < 0) {
                fprintf(stderr, "invanim %s: --hidden: '%.*s' is not a joint of %s\n", SUB, (int)n, p, inpath);
                goto done;
            }
            hidden[found] = 1;
            if (!e) break;
            p = e + 1;
        }
        for (j = 0; j < in.s.njoints; j++)
            if (in.s.j[j].parent >= 0 && hidden[in.s.j[j].parent]) hidden[j] = 1;
    }

    /* the database */
    if (!(values = (ia_fix *)calloc((size_t)in.s.nchannels + 1, sizeof *values))) goto nomem;
    {
        size_t bytes;
        ia_posevec_layout lay;
        st = ia_posevec_layout_default(&in.s, INVANIM_KL_MAX_DIM, &lay);
        if (st) { fprintf(stderr, "invanim %s: %s: no pose vector layout: %s\n", SUB, inpath, ia_strerror(st)); goto done; }
        for (j = lay.pelvis; j >= 0; j = in.s.j[j].parent)
            if (hidden[j]) {
                fprintf(stderr,
                        "invanim %s: --hidden: '%s' hides the pelvis (%s), whose heading every pose needs; hide joints "
                        "below it\n",
                        SUB, in.s.j[j].name, in.s.j[lay.pelvis].name);
                goto done;
            }
        bytes = ia_db_bytes(total, lay.dim);
        if (!(mem = malloc(bytes))) goto nomem;
        st = ia_db_init(&db, &in.s, &lay, total, mem, bytes);
        if (st) { fprintf(stderr, "invanim %s: the database: %s\n", SUB, ia_strerror(st)); goto done; }
    }
    dim = db.dim;
    nobs = ia_db_observed(&db, hidden, obs);
    if (nobs == dim) {
        fprintf(stderr, "invanim %s: --hidden %s: no joint of the pose vector is hidden (nothing to recover)\n", SUB,
                hidden_arg);
        goto done;
    }
    {
        db_ctx c;
        c.db = &db;
        c.s = &in.s;
        for (i = 0; i < ndb; i++)
            if (!each_pose(&dbc[i], &in.s, values, &pose, add_ref, &c)) goto done;
        if (ia_db_ref_done(&db) != IA_OK) { fprintf(stderr, "invanim %s: the database's references failed\n", SUB); goto done; }
        for (i = 0; i < ndb; i++) {
            int first = db.n;
            ia_db_new_clip(&db);
            if (!each_pose(&dbc[i], &in.s, values, &pose, add_sample, &c)) goto done;
            if (centre && db.n > first) {
                ia_fix m[INVANIM_KL_MAX_DIM];
                ia_posevec_recentre(db.x + (size_t)first * db.dim, db.n - first, db.dim, NULL, m);
                for (j = 0; j < db.dim; j++) gsum[j] += ia_fix_to_double(m[j]) * (db.n - first);
            }
        }
        for (j = 0; j < db.dim; j++) gmean[j] = ia_fix_from_double(gsum[j] / db.n);
        if (centre) ia_posevec_recentre(db.x, db.n, db.dim, gmean, NULL);
    }
    if (k > dim) k = dim;
    if (!(work = malloc(IA_KL_WORK_BYTES(dim)))) goto nomem;
    st = ia_db_train(&db, k, work, IA_KL_WORK_BYTES(dim));
    if (st) { fprintf(stderr, "invanim %s: the database's KL expansion failed: %s\n", SUB, ia_strerror(st)); goto done; }

    /* the input's frames: values, pose vectors and where each row's text is */
    nframes = in.s.nframes;
    if (!(rows = (ia_fix *)malloc(sizeof *rows * ((size_t)nframes * in.s.nchannels + 1)))) goto nomem;
    if (!(rec = (ia_fix *)malloc(sizeof *rec * ((size_t)nframes * dim + 1)))) goto nomem;
    if (!(xs = (ia_fix *)malloc(sizeof *xs * ((size_t)nframes * dim + 1)))) goto nomem;
    if (!(conf = (ia_fix *)malloc(sizeof *conf * ((size_t)nframes + 1)))) goto nomem;
    if (!(span = (size_t *)malloc(sizeof *span * (2 * (size_t)nframes + 1)))) goto nomem;
    {
        ia_bvh_reader rd;
        ia_bvh_error err;
        ia_bvh_reader_init(&rd, in.text, in.len, in.motion_at, in.motion_line);
        for (t = 0;; t++) {
            size_t p0 = rd.pos;
            st = ia_bvh_next_frame(&rd, &in.s, rows + (size_t)t * in.s.nchannels, &err);
            if (st == IA_ERR_EOF) break;
            if (st != IA_OK) {
                fprintf(stderr, "invanim %s: %s:%d: %s\n", SUB, inpath, err.line, err.msg);
                goto done;
            }
            span[2 * t] = p0;
            span[2 * t + 1] = rd.pos;
            ia_pose_from_channels(&in.s, rows + (size_t)t * in.s.nchannels, &pose);
            ia_posevec(&in.s, &db.layout, &pose, xs + (size_t)t * dim);
        }
    }
    if (centre && nframes > 0) ia_posevec_recentre(xs, nframes, dim, gmean, NULL);
    if (nframes > 0) {
        size_t mb = IA_DB_MATCH_WORK_BYTES(db.n, window);
        void *mw = malloc(mb);
        if (!mw || !(bestv = (int *)malloc(sizeof *bestv * (size_t)nframes))) { free(mw); goto nomem; }
        st = ia_db_match_all(&db, xs, nframes, window, obs, bestv, conf, mw, mb);
        free(mw);
        if (st) { fprintf(stderr, "invanim %s: the partial match failed: %s\n", SUB, ia_strerror(st)); goto done; }
    }
    for (t = 0; t < nframes; t++) {
        const ia_fix *x = xs + (size_t)t * dim;
        int best = bestv[t];
        conf[t] = ia_db_confidence(conf[t]);
        if (!strcmp(method, "eigen")) {
            st = ia_db_recover(&db, x, obs, k, ia_fix_from_double(ridge), rec + (size_t)t * dim, NULL);
            if (st) {
                fprintf(stderr,
                        "invanim %s: %s: frame %d: the observed joints do not fix the eigenspace coordinates (%s); "
                        "a --ridge above 0 or fewer --dims keeps the solve sane\n",
                        SUB, inpath, t, ia_strerror(st));
                goto done;
            }
        } else if (!strcmp(method, "match")) {
            memcpy(rec + (size_t)t * dim, db.x + (size_t)best * dim, sizeof *rec * (size_t)dim);
        } else {
            memcpy(rec + (size_t)t * dim, db.kl.mean, sizeof *rec * (size_t)dim);
        }
    }
    if (strcmp(method, "mean") && smooth > 0 && nframes >= 3) {
        void *sw = malloc(IA_DB_SMOOTH_WORK_BYTES(nframes));
        if (!sw) goto nomem;
        st = ia_db_smooth(rec, nframes, dim, dim, conf, ia_fix_from_double(smooth), sw, IA_DB_SMOOTH_WORK_BYTES(nframes));
        free(sw);
        if (st) { fprintf(stderr, "invanim %s: the smoothing failed: %s\n", SUB, ia_strerror(st)); goto done; }
    }

    /* --ground: the feet planted where the recovered legs put them */
    if (ground && nframes > 0) {
        int l, e;
        memset(&gc, 0, sizeof gc);
        gc.s = &in.s;
        gc.lay = &db.layout;
        gc.lambda = ia_fix_from_double(ground_damping);
        for (j = 0; j < in.s.njoints; j++) { /* the hidden chains' tops: the named joints */
            int a = in.s.j[j].parent, d = j, depth = 0;
            if (!hidden[j] || in.s.j[j].end_site || (a >= 0 && hidden[a])) continue;
            for (;;) { /* down the chain while it does not branch */
                int c, nch = 0, ch = -1;
                for (c = 0; c < in.s.njoints; c++)
                    if (in.s.j[c].parent == d && !in.s.j[c].end_site) { nch++; ch = c; }
                if (nch != 1) break;
                d = ch;
                depth++;
            }
            if (depth < 2 || gc.nlegs == GROUND_MAX_LEGS) continue; /* top, a middle joint and a foot at least */
            gc.top[gc.nlegs] = j;
            gc.eff[gc.nlegs][0] = in.s.j[d].parent;
            gc.eff[gc.nlegs][1] = d;
            gc.nlegs++;
        }
        if (!gc.nlegs) {
            fprintf(stderr, "invanim %s: --ground: no hidden chain of three joints or more (a leg) in --hidden %s\n",
                    SUB, hidden_arg);
            goto done;
        }
        for (l = 0; l < gc.nlegs; l++)
            for (e = 0; e < 2; e++) {
                if (!(gc.h[l][e] = (double *)malloc(sizeof(double) * ((size_t)total + 1)))) goto nomem;
                if (!(gc.o[l][e] = (double *)malloc(sizeof(double) * (3 * (size_t)total + 1)))) goto nomem;
                if (!(gtgt[l][e] = (ia_vec3 *)malloc(sizeof(ia_vec3) * (size_t)nframes))) goto nomem;
                if (!(gq[l][e] = (ia_vec3 *)malloc(sizeof(ia_vec3) * (size_t)nframes))) goto nomem;
            }
        if (!(gcontact = (uint8_t *)malloc((size_t)nframes))) goto nomem;
        for (i = 0; i < ndb; i++)
            if (!each_pose(&dbc[i], &in.s, values, &pose, add_heights, &gc)) goto done;
        {
            static ia_xform world[INVANIM_MAX_JOINTS];
            double fps = in.s.frame_ns > 0 ? 1e9 / (double)in.s.frame_ns : 30;
            ia_fix hmax = ia_fix_from_double(ground_height * gc.size);
            ia_fix vmax = ia_fix_from_double(ground_speed * gc.size / fps);
            for (t = 0; t < nframes; t++) {
                build_pose(&in.s, &db.layout, rows + (size_t)t * in.s.nchannels, rec + (size_t)t * dim, hidden, &pose);
                ia_fk(&in.s, &pose, world);
                {
                    ia_fix heading;
                    double c, sn;
                    const ia_vec3 *pv = &world[db.layout.pelvis].t;
                    static ia_rot3 rot[INVANIM_MAX_JOINTS];
                    ia_posevec_rotations(&in.s, &db.layout, &pose, rot, &heading);
                    c = cos(ia_fix_to_double(heading));
                    sn = sin(ia_fix_to_double(heading));
                    for (l = 0; l < gc.nlegs; l++)
                        for (e = 0; e < 2; e++) {
                            const double *o = gc.o[l][e] + 3 * (size_t)bestv[t];
                            gq[l][e][t] = ia_vec3_make(pv->x + ia_fix_from_double(c * o[0] + sn * o[2]),
                                                       ia_fix_from_double(o[1]),
                                                       pv->z + ia_fix_from_double(-sn * o[0] + c * o[2]));
                        }
                }
            }
            if (smooth > 0 && nframes >= 3) { /* as the poses are: each frame moved less the better it matched */
                void *sw = malloc(IA_DB_SMOOTH_WORK_BYTES(nframes));
                if (!sw) goto nomem;
                for (l = 0; l < gc.nlegs; l++)
                    for (e = 0; e < 2; e++) {
                        st = ia_db_smooth(&gq[l][e][0].x, nframes, 3, 3, conf, ia_fix_from_double(smooth), sw,
                                          IA_DB_SMOOTH_WORK_BYTES(nframes));
                        if (st) {
                            free(sw);
                            fprintf(stderr, "invanim %s: --ground: the smoothing failed: %s\n", SUB, ia_strerror(st));
                            goto done;
                        }
                    }
                free(sw);
            }
            for (l = 0; l < gc.nlegs; l++)
                for (e = 0; e < 2; e++) { /* planted in contact; the corrections interpolated between */
                    double *h = gc.h[l][e];
                    ia_fix floor;
                    qsort(h, (size_t)gc.n, sizeof *h, cmp_double);
                    floor = ia_fix_from_double(h[(int)(GROUND_QUANTILE * (gc.n - 1) + 0.5)]);
                    ia_ground_contacts(gq[l][e], nframes, floor, hmax, vmax, GROUND_MINLEN, gcontact);
                    ia_ground_offsets(gq[l][e], nframes, gcontact, floor, gtgt[l][e]);
                    for (t = 0; t < nframes; t++) gtgt[l][e][t] = ia_vec3_add(gq[l][e][t], gtgt[l][e][t]);
                }
        }
    }

    /* OUT: IN's text with the hidden rotation channels replaced */
    if (!(outv = (ia_fix *)calloc((size_t)in.s.nchannels + 1, sizeof *outv))) goto nomem;
    if (!(prev = (ia_fix *)calloc((size_t)in.s.nchannels + 1, sizeof *prev))) goto nomem;
    if (!rb_put(&out, in.text, in.motion_at)) goto nomem;
    for (t = 0; t < nframes; t++) {
        const ia_fix *row = rows + (size_t)t * in.s.nchannels;
        size_t p = span[2 * t], e = span[2 * t + 1];
        int ch = 0;
        build_pose(&in.s, &db.layout, row, rec + (size_t)t * dim, hidden, &pose);
        if (ground && !ground_frame(&gc, &in.s, inpath, t, gtgt, &pose)) goto done;
        ia_pose_to_channels(&in.s, &pose, t ? prev : row, outv);
        memcpy(prev, outv, sizeof *prev * (size_t)in.s.nchannels);
        /* the row's text: each token copied, or a hidden rotation replaced */
        while (p < e) {
            size_t b = p;
            while (p < e && is_space(in.text[p])) p++;
            if (!rb_put(&out, in.text + b, p - b)) goto nomem;
            if (p >= e) break;
            b = p;
            while (p < e && !is_space(in.text[p])) p++;
            {
                int jj, rot = 0;
                for (jj = 0; jj < in.s.njoints; jj++) {
                    const ia_joint *jt = &in.s.j[jj];
                    if (ch >= jt->first_channel && ch < jt->first_channel + jt->nchannels && hidden[jj] &&
                        jt->channel[ch - jt->first_channel] >= IA_CH_XROT)
                        rot = 1;
                }
                if (rot ? !rb_fix(&out, outv[ch]) : !rb_put(&out, in.text + b, p - b)) goto nomem;
            }
            ch++;
        }
    }
    if (nframes && !rb_put(&out, in.text + span[2 * nframes - 1], in.len - span[2 * nframes - 1])) goto nomem;
    if (!nframes && !rb_put(&out, in.text + in.motion_at, in.len - in.motion_at)) goto nomem;
    if (confpath) {
        for (t = 0; t < nframes; t++) {
            char line[64];
            int n = snprintf(line, sizeof line, "%d %.6f\n", t, ia_fix_to_double(conf[t]));
            if (!rb_put(&cb, line, (size_t)n)) goto nomem;
        }
    }
    { /* both written to temporaries first, then committed: an error leaves neither */
        char *tmp_o = NULL, *tmp_c = NULL;
        FILE *fo = cli_open_tmp(SUB, outpath, &tmp_o), *fc = NULL;
        if (!fo) goto done;
        if (fwrite(out.p, 1, out.n, fo) != out.n) {
            fprintf(stderr, "invanim %s: %s: write error\n", SUB, outpath);
            cli_abort_tmp(fo, tmp_o);
            goto done;
        }
        if (confpath) {
            if (!(fc = cli_open_tmp(SUB, confpath, &tmp_c))) { cli_abort_tmp(fo, tmp_o); goto done; }
            if (cb.n && fwrite(cb.p, 1, cb.n, fc) != cb.n) {
                fprintf(stderr, "invanim %s: %s: write error\n", SUB, confpath);
                cli_abort_tmp(fc, tmp_c);
                cli_abort_tmp(fo, tmp_o);
                goto done;
            }
            if (!cli_commit_tmp(SUB, confpath, fc, tmp_c)) { cli_abort_tmp(fo, tmp_o); goto done; }
        }
        if (!cli_commit_tmp(SUB, outpath, fo, tmp_o)) goto done;
    }
    ret = 0;
    goto done;
nomem:
    fprintf(stderr, "invanim %s: out of memory\n", SUB);
    ret = 1;
    goto done;
usage:
    ret = 2;
done:
    if (dbc)
        for (i = 0; i < ndb; i++) free(dbc[i].text);
    free(dbc);
    free(dbpaths);
    free(in.text);
    free(values);
    free(rows);
    free(rec);
    free(xs);
    free(bestv);
    free(conf);
    free(span);
    free(mem);
    free(work);
    free(outv);
    free(prev);
    free(out.p);
    free(cb.p);
    {
        int l, e;
        for (l = 0; l < GROUND_MAX_LEGS; l++)
            for (e = 0; e < 2; e++) {
                free(gc.h[l][e]);
                free(gc.o[l][e]);
                gc.o[l][e] = NULL;
                free(gtgt[l][e]);
                free(gq[l][e]);
                gc.h[l][e] = NULL;
            }
    }
    free(gcontact);
    return ret;
}
