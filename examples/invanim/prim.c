/*
 * invanim learn-primitives -o PRIM CLIP.bvh:SYMBOL ...
 * invanim segment MOTION.bvh --primitives PRIM [-o LATTICE]
 * invanim recognize MOTION.bvh --primitives PRIM G1.pcfg ... [--online] [--tree]
 *
 * Motion primitives (the paper's chapter 4.1): pose features free of where
 * the actor stands and faces, cuts at maxima of their acceleration, one
 * template per primitive learned from example clips, and each segment's
 * likelihood under every primitive, written as a lattice for the grammar
 * parser (`invanim parse --lattice`) or parsed at once (`recognize`).
 * The core does the features, the cuts and the likelihoods
 * (ia_prim_features, ia_prim_segment, ia_prim_loglik); learning is a mean
 * and a spread (ia_prim_learn) over segments collected here.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

static const char learn_help[] =
    "usage: invanim learn-primitives -o PRIM CLIP.bvh:SYMBOL ... [--samples M]\n"
    "                                [--smooth R] [--min-frames L] [--min-accel A]\n"
    "                                [--temper T] [--outlier L] [--floor F]\n"
    "                                [--clusters K] [--whole]\n"
    "\n"
    "Learn a model of each primitive action from example clips.  Every clip is\n"
    "cut as `invanim segment` cuts (at maxima of the pose acceleration) and each\n"
    "of its segments is an example of SYMBOL; a symbol's examples (from all its\n"
    "clips) are split by k-means into at most K clusters of 3 or more examples,\n"
    "each a template: the features resampled to M frames, their mean and\n"
    "spread, and the mean and spread of ln(duration); the symbol's likelihood\n"
    "is the templates' mixture weighted by their examples.  All clips must share\n"
    "one skeleton.  The model file format is documented in invanim.h (\"Motion\n"
    "primitives\"); the segmentation parameters and temper are stored in it.\n"
    "\n"
    "  -o PRIM         the model file (written to a temporary file, renamed into\n"
    "                  place when complete)\n"
    "  CLIP.bvh:SYMBOL an example clip and its symbol (letters, digits, _-.+;\n"
    "                  the last ':' splits); a symbol may have several clips\n"
    "  --samples M     resampled frames per template, 2..%d (default 8, or the\n"
    "                  build's INVANIM_PRIM_SAMPLES when smaller)\n"
    "  --smooth R      binomial smoothing radius before differentiating, frames,\n"
    "                  0..8 (default 3)\n"
    "  --min-frames L  a cut is the largest acceleration maximum within L frames\n"
    "                  either side; segments are longer than L (default 10)\n"
    "  --min-accel A   maxima below A body sizes per s^2 are no cut (default 2)\n"
    "  --temper T      independent measurements a segment is worth: scales every\n"
    "                  log-likelihood (default 8)\n"
    "  --outlier L     ln of the share of outlier segments: in a lattice every\n"
    "                  symbol's likelihood gets e^L times the best one's, so one\n"
    "                  odd segment costs at most -L (default -10)\n"
    "  --floor F       least spread of a value, body sizes (or ln s) (default 0.05)\n"
    "  --clusters K    templates per symbol at most, 1..64 (default 3)\n"
    "  --whole         each clip is one example (no cutting)\n"
    "\n"
    "Prints one line per symbol: SYMBOL clips=N segments=N per-clip=X templates=N.\n"
    "Exit status: 0 ok, 1 bad input (the message names the file and line), 2 bad\n"
    "usage.\n";

static const char segment_help[] =
    "usage: invanim segment MOTION.bvh --primitives PRIM [-o LATTICE]\n"
    "\n"
    "Cut a motion at maxima of its pose acceleration (the model's segmentation\n"
    "parameters) and score every segment under every primitive of PRIM.  Output,\n"
    "a lattice file for `invanim parse --lattice`: a `#` header, then per segment\n"
    "a comment line `# segment K frames A-B` (0-based, B inclusive) and a line of\n"
    "`symbol:likelihood` pairs separated by spaces, in the model's symbol order.\n"
    "A likelihood is e^ll (ia_prob_exp), ll the symbol's log-likelihood\n"
    "(invanim.h: a mixture of tempered diagonal Gaussians of the resampled\n"
    "features and the duration), printed with 10 significant digits as\n"
    "`invanim parse` prints probabilities (exponents past double's range too).\n"
    "\n"
    "  -o LATTICE   write there (temporary file renamed into place) instead of\n"
    "               standard output\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (the message names the file and line), 2 bad\n"
    "usage.\n";

static const char recognize_help[] =
    "usage: invanim recognize MOTION.bvh --primitives PRIM G1.pcfg [G2.pcfg ...]\n"
    "                         [--online] [--tree]\n"
    "\n"
    "Recognise which interpretation (one grammar each, NLTK's PCFG syntax) a\n"
    "motion is: `invanim segment` (cuts and every segment's likelihood under\n"
    "every primitive), then `invanim parse --lattice` over that lattice, in one\n"
    "run.  Output: per segment K a comment line `# segment K frames A-B` (0-based,\n"
    "B inclusive); with --online it is followed by `k=K FILE prefix=<p>\n"
    "posterior=<p>` for every grammar (the posterior over prefix probabilities\n"
    "after K segments, uniform priors: what a board running the parser online\n"
    "would know then).  Then, as `invanim parse` prints them, per grammar\n"
    "`FILE inside=<p> viterbi=<p> prefix=<p> log10_inside=<l> log10_viterbi=<l>\n"
    "log10_prefix=<l>` (--tree: its Viterbi tree on the next line), and\n"
    "`best=FILE posterior=<p>` (uniform priors over inside; best=none posterior=0\n"
    "when no grammar parses the motion).  The lattice's likelihoods are densities:\n"
    "inside and viterbi are likelihoods, not probabilities (they may pass 1), and\n"
    "the log10_ fields are the values to compare.  A grammar none of whose words\n"
    "is a primitive of the model is warned about.\n"
    "The cuts are those of the whole motion; a cut at frame t depends on frames\n"
    "up to t + MIN_FRAMES + SMOOTH + 1 only, and the core's online segmenter\n"
    "(ia_prim_segmenter) makes the same cuts that many frames later.\n"
    "\n"
    "  --primitives PRIM  the model (invanim learn-primitives)\n"
    "  --online           the per-segment lines above\n"
    "  --tree             each grammar's Viterbi tree (NLTK bracket form)\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (the message names the file and line), 2 bad\n"
    "usage.\n";

/* ---- shared: a motion's features ---- */

typedef struct prim_motion {
    ia_skeleton s;
    ia_prim_body body;
    int n;          /* frames */
    ia_fix *feat;   /* n * body.dim */
} prim_motion;

/* Every frame's features of a BVH file; 0 (message printed) on failure. */
static int prim_load(const char *sub, const char *path, prim_motion *m)
{
    static ia_pose pose;
    static ia_xform world[INVANIM_MAX_JOINTS];
    char *text;
    size_t len, motion_at;
    int motion_line, cap = 0;
    ia_fix *values;
    ia_bvh_reader rd;
    ia_bvh_error err;
    ia_prim_stream ps;
    ia_status st;
    m->feat = NULL;
    m->n = 0;
    if (!cli_read_bvh(sub, path, &m->s, &text, &len, &motion_at, &motion_line)) return 0;
    st = ia_prim_body_init(&m->body, &m->s);
    if (st) {
        fprintf(stderr, "invanim %s: %s: %s (3 features per joint below the pelvis + %d; this "
                "build holds %d)\n", sub, path, ia_strerror(st), IA_PRIM_MOTION_DIMS,
                INVANIM_PRIM_MAX_DIM);
        free(text);
        return 0;
    }
    values = (ia_fix *)calloc((size_t)m->s.nchannels + 1, sizeof *values);
    if (!values) goto oom;
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    ia_prim_stream_reset(&ps);
    for (;;) {
        st = ia_bvh_next_frame(&rd, &m->s, values, &err);
        if (st == IA_ERR_EOF) break;
        if (st != IA_OK) {
            fprintf(stderr, "invanim %s: %s:%d: %s\n", sub, path, err.line, err.msg);
            free(values);
            free(text);
            free(m->feat);
            m->feat = NULL;
            return 0;
        }
        if (m->n == cap) {
            ia_fix *nf;
            cap = cap ? cap * 2 : 1024;
            nf = (ia_fix *)realloc(m->feat, (size_t)cap * (size_t)m->body.dim * sizeof *nf);
            if (!nf) { free(values); goto oom; }
            m->feat = nf;
        }
        ia_pose_from_channels(&m->s, values, &pose);
        ia_fk(&m->s, &pose, world);
        ia_prim_features(&m->body, world, &ps, m->feat + (size_t)m->n * (size_t)m->body.dim);
        m->n++;
    }
    free(values);
    free(text);
    if (m->n < 2) {
        fprintf(stderr, "invanim %s: %s: fewer than 2 frames\n", sub, path);
        free(m->feat);
        m->feat = NULL;
        return 0;
    }
    /* The first frame has no motion before it: take the second's. */
    memcpy(m->feat + m->body.pose_dim, m->feat + m->body.dim + m->body.pose_dim,
           IA_PRIM_MOTION_DIMS * sizeof *m->feat);
    return 1;
oom:
    fprintf(stderr, "invanim %s: %s: out of memory\n", sub, path);
    free(text);
    free(m->feat);
    m->feat = NULL;
    return 0;
}

/* The cuts of a motion: segment starts seg[0] = 0, seg[1..k-1], and
 * seg[k] = n; returns k (segments), 0 on failure. */
static int prim_cut(const char *sub, const char *path, const prim_motion *m,
                    const ia_prim_seg_params *sp, int **seg_out)
{
    ia_fix *accel = (ia_fix *)malloc((size_t)m->n * sizeof *accel);
    int *seg = (int *)malloc(((size_t)m->n + 2) * sizeof *seg);
    int nc = 0;
    ia_status st;
    if (!accel || !seg) {
        fprintf(stderr, "invanim %s: %s: out of memory\n", sub, path);
        free(accel);
        free(seg);
        return 0;
    }
    st = ia_prim_segment(&m->body, m->feat, m->n, sp, accel, seg + 1, m->n, &nc);
    free(accel);
    if (st) {
        fprintf(stderr, "invanim %s: %s: segmentation: %s\n", sub, path, ia_strerror(st));
        free(seg);
        return 0;
    }
    seg[0] = 0;
    seg[nc + 1] = m->n;
    *seg_out = seg;
    return nc + 1;
}


/* Load a model file and check it against a motion's body. */
static int prim_load_model(const char *sub, const char *path, ia_prim_model *pm)
{
    ia_prim_error err;
    ia_status st;
    size_t len;
    char *text = cli_read_text(sub, path, &len);
    if (!text) return 0;
    st = ia_prim_parse(text, len, pm, &err);
    free(text);
    if (st) {
        fprintf(stderr, "invanim %s: %s:%d: %s\n", sub, path, err.line, err.msg);
        return 0;
    }
    return 1;
}

static int prim_check_body(const char *sub, const char *mpath, const char *ppath,
                           const ia_prim_model *pm, const prim_motion *m)
{
    if (ia_prim_model_check(pm, &m->body) == IA_OK) return 1;
    fprintf(stderr,
            "invanim %s: %s: another skeleton than %s was learned on (%d nodes, signature "
            "%08lx, %d features; the model: %d, %08lx, %d)\n",
            sub, mpath, ppath, m->body.njoints, (unsigned long)m->body.signature, m->body.dim,
            pm->njoints, (unsigned long)pm->signature, pm->dim);
    return 0;
}

/* Split a symbol's k examples (rows of n values, durations dur) into at
 * most K clusters of at least 3 examples each: k-means on the values and
 * ln duration (the duration counted dim times, as in the likelihood), each
 * coordinate scaled by its spread over the examples; deterministic seeds
 * (the example nearest the mean, then each time the one farthest from the
 * seeds so far).  label[e] gets the cluster; returns the cluster count. */
static int prim_kmeans(const ia_fix *ex, const ia_fix *dur, int k, int n, int dim, int K,
                       int *label)
{
    double *sc = (double *)calloc((size_t)n + 1, sizeof *sc);
    double *cen = NULL, *best = (double *)malloc((size_t)k * sizeof *best);
    int *cnt = NULL, c, e, i, it, nk;
    nk = K < k / 3 ? K : k / 3;
    if (nk < 1) nk = 1;
    if (!sc || !best || nk == 1) {
        for (e = 0; e < k; e++) label[e] = 0;
        free(sc);
        free(best);
        return 1;
    }
    cen = (double *)calloc((size_t)nk * ((size_t)n + 1), sizeof *cen);
    cnt = (int *)calloc((size_t)nk, sizeof *cnt);
    if (!cen || !cnt) {
        for (e = 0; e < k; e++) label[e] = 0;
        free(sc); free(best); free(cen); free(cnt);
        return 1;
    }
#define X(e, i) ((i) < n ? ia_fix_to_double(ex[(size_t)(e) * n + (i)]) : log(ia_fix_to_double(dur[e])))
    for (i = 0; i <= n; i++) {
        double s = 0, s2 = 0;
        for (e = 0; e < k; e++) { double v = X(e, i); s += v; s2 += v * v; }
        s /= k;
        s2 = s2 / k - s * s;
        sc[i] = (i < n ? 1.0 : (double)dim) / (s2 + 0.05 * 0.05);
        cen[i] = s; /* centre 0 starts at the mean */
    }
    {
        int c0 = 0;
        double dm = 1e300;
        for (e = 0; e < k; e++) {
            double d = 0;
            for (i = 0; i <= n; i++) d += sc[i] * (X(e, i) - cen[i]) * (X(e, i) - cen[i]);
            if (d < dm) { dm = d; c0 = e; }
        }
        for (i = 0; i <= n; i++) cen[i] = X(c0, i);
    }
    for (c = 1; c < nk; c++) {
        int far = 0;
        double dfar = -1;
        for (e = 0; e < k; e++) {
            double dmin = 1e300;
            int c2;
            for (c2 = 0; c2 < c; c2++) {
                double d = 0;
                for (i = 0; i <= n; i++) {
                    double dd = X(e, i) - cen[(size_t)c2 * (n + 1) + i];
                    d += sc[i] * dd * dd;
                }
                if (d < dmin) dmin = d;
            }
            if (dmin > dfar) { dfar = dmin; far = e; }
        }
        for (i = 0; i <= n; i++) cen[(size_t)c * (n + 1) + i] = X(far, i);
    }
    for (it = 0; it < 50; it++) {
        int moved = 0;
        for (e = 0; e < k; e++) {
            int bc = 0;
            double bd = 1e300;
            for (c = 0; c < nk; c++) {
                double d = 0;
                for (i = 0; i <= n; i++) {
                    double dd = X(e, i) - cen[(size_t)c * (n + 1) + i];
                    d += sc[i] * dd * dd;
                }
                if (d < bd) { bd = d; bc = c; }
            }
            if (it == 0 || label[e] != bc) moved = 1;
            label[e] = bc;
        }
        if (!moved) break;
        memset(cen, 0, (size_t)nk * ((size_t)n + 1) * sizeof *cen);
        memset(cnt, 0, (size_t)nk * sizeof *cnt);
        for (e = 0; e < k; e++) {
            cnt[label[e]]++;
            for (i = 0; i <= n; i++) cen[(size_t)label[e] * (n + 1) + i] += X(e, i);
        }
        for (c = 0; c < nk; c++)
            for (i = 0; i <= n && cnt[c]; i++) cen[(size_t)c * (n + 1) + i] /= cnt[c];
    }
#undef X
    /* Renumber the non-empty clusters 0.. in order of first appearance. */
    {
        int map[64], m = 0;
        for (c = 0; c < nk; c++) map[c] = -1;
        for (e = 0; e < k; e++) {
            if (map[label[e]] < 0) map[label[e]] = m++;
            label[e] = map[label[e]];
        }
        nk = m;
    }
    free(sc); free(best); free(cen); free(cnt);
    return nk;
}

/* ---- learn-primitives ---- */

typedef struct prim_class {
    char sym[INVANIM_PRIM_MAX_NAME];
    int clips, k, cap, templates;
    ia_fix *ex;     /* k rows of samples * dim */
    ia_fix *dur;    /* k durations, seconds */
} prim_class;

int ia_cmd_learn_primitives(int argc, char **argv)
{
    static const char *sub = "learn-primitives";
    static ia_prim_model pm;
    static prim_class cls[INVANIM_PRIM_MAX];
    const char *outp = NULL, *v;
    const char **clip = NULL;
    int nclip = 0, ncls = 0, i, c, samples, whole = 0, rc = 1, have_body = 0, clusters = 3;
    /* 8 resampled frames, or fewer when the build holds fewer */
    samples = INVANIM_PRIM_SAMPLES < 8 ? INVANIM_PRIM_SAMPLES : 8;
    double temper = 8, floor_sd = 0.05, min_accel, outlier = -10;
    ia_prim_seg_params sp;
    ia_prim_body body0;
    char *tmp = NULL, *buf = NULL;
    const char *first_clip = NULL;
    FILE *f;
    size_t need;

    if (cli_wants_help(argc, argv)) {
        printf(learn_help, INVANIM_PRIM_SAMPLES);
        return 0;
    }
    ia_prim_seg_default_params(&sp);
    min_accel = ia_fix_to_double(sp.min_accel);
    clip = (const char **)calloc((size_t)argc + 1, sizeof *clip);
    if (!clip) { fprintf(stderr, "invanim %s: out of memory\n", sub); return 1; }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (!(outp = cli_value(sub, argc, argv, &i))) goto usage;
        } else if (!strcmp(argv[i], "--samples")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_int(sub, "--samples", v, 2, INVANIM_PRIM_SAMPLES, &samples)) goto usage;
        } else if (!strcmp(argv[i], "--smooth")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_int(sub, "--smooth", v, 0, 8, &sp.smooth)) goto usage;
        } else if (!strcmp(argv[i], "--min-frames")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_int(sub, "--min-frames", v, 1, 100000, &sp.min_frames)) goto usage;
        } else if (!strcmp(argv[i], "--min-accel")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_double(sub, "--min-accel", v, 0, 30000, &min_accel)) goto usage;
        } else if (!strcmp(argv[i], "--temper")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_double(sub, "--temper", v, 0.001, 1024, &temper)) goto usage;
        } else if (!strcmp(argv[i], "--floor")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_double(sub, "--floor", v, 1.0 / 256, 100, &floor_sd)) goto usage;
        } else if (!strcmp(argv[i], "--outlier")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_double(sub, "--outlier", v, -1000, 0, &outlier)) goto usage;
        } else if (!strcmp(argv[i], "--clusters")) {
            if (!(v = cli_value(sub, argc, argv, &i)) ||
                !cli_int(sub, "--clusters", v, 1, 64, &clusters)) goto usage;
        } else if (!strcmp(argv[i], "--whole")) {
            whole = 1;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim %s: unknown option '%s' (see invanim %s --help)\n", sub,
                    argv[i], sub);
            goto usage;
        } else {
            clip[nclip++] = argv[i];
        }
    }
    if (!outp) {
        fprintf(stderr, "invanim %s: no -o PRIM given (see invanim %s --help)\n", sub, sub);
        goto usage;
    }
    if (!nclip) {
        fprintf(stderr, "invanim %s: no CLIP.bvh:SYMBOL given (see invanim %s --help)\n", sub, sub);
        goto usage;
    }
    for (c = 0; c < nclip; c++) { /* the output is none of the clips */
        const char *colon = strrchr(clip[c], ':');
        char path[4096];
        size_t pl = colon ? (size_t)(colon - clip[c]) : strlen(clip[c]);
        const char *in = path;
        if (pl >= sizeof path) continue;
        memcpy(path, clip[c], pl);
        path[pl] = 0;
        if (!cli_outputs_distinct(sub, &outp, 1, &in, 1)) goto usage;
    }
    sp.min_accel = ia_fix_from_double(min_accel);

    for (c = 0; c < nclip; c++) {
        const char *colon = strrchr(clip[c], ':');
        char path[4096], sym[INVANIM_PRIM_MAX_NAME];
        size_t pl, sl, k;
        prim_motion m;
        int *seg = NULL, nseg, s, j;
        prim_class *pc;
        if (!colon || colon == clip[c] || !colon[1]) {
            fprintf(stderr, "invanim %s: '%s': not CLIP.bvh:SYMBOL\n", sub, clip[c]);
            goto usage;
        }
        pl = (size_t)(colon - clip[c]);
        sl = strlen(colon + 1);
        if (pl >= sizeof path) { fprintf(stderr, "invanim %s: '%s': path too long\n", sub, clip[c]); goto done; }
        if (sl >= INVANIM_PRIM_MAX_NAME) {
            fprintf(stderr, "invanim %s: '%s': symbol longer than %d bytes\n", sub, clip[c],
                    INVANIM_PRIM_MAX_NAME - 1);
            goto usage;
        }
        for (k = 0; k < sl; k++) {
            char ch = colon[1 + k];
            if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                  ch == '_' || ch == '-' || ch == '.' || ch == '+')) {
                fprintf(stderr, "invanim %s: '%s': bad symbol (letters, digits, _-.+)\n", sub, clip[c]);
                goto usage;
            }
        }
        memcpy(path, clip[c], pl);
        path[pl] = 0;
        memcpy(sym, colon + 1, sl + 1);
        if (!prim_load(sub, path, &m)) goto done;
        if (!have_body) {
            body0 = m.body;
            have_body = 1;
            first_clip = clip[c];
            if (ia_prim_model_init(&pm, &body0, samples, &sp, ia_fix_from_double(temper)) != IA_OK) {
                fprintf(stderr, "invanim %s: bad model parameters\n", sub);
                free(m.feat);
                goto done;
            }
            pm.outlier = ia_fix_from_double(outlier);
        } else if (ia_prim_model_check(&pm, &m.body) != IA_OK) {
            fprintf(stderr, "invanim %s: %s: another skeleton than %s's\n", sub, path, first_clip);
            free(m.feat);
            goto done;
        }
        if (whole) {
            seg = (int *)malloc(2 * sizeof *seg);
            if (!seg) { free(m.feat); fprintf(stderr, "invanim %s: out of memory\n", sub); goto done; }
            seg[0] = 0;
            seg[1] = m.n;
            nseg = 1;
        } else if (!(nseg = prim_cut(sub, path, &m, &sp, &seg))) {
            free(m.feat);
            goto done;
        }
        for (j = 0; j < ncls; j++)
            if (!strcmp(cls[j].sym, sym)) break;
        if (j == ncls) {
            if (ncls == INVANIM_PRIM_MAX) {
                fprintf(stderr, "invanim %s: more than %d symbols (INVANIM_PRIM_MAX)\n", sub,
                        INVANIM_PRIM_MAX);
                free(m.feat);
                free(seg);
                goto done;
            }
            memset(&cls[ncls], 0, sizeof cls[ncls]);
            strcpy(cls[ncls].sym, sym);
            ncls++;
        }
        pc = &cls[j];
        pc->clips++;
        for (s = 0; s < nseg; s++) {
            size_t row = (size_t)samples * (size_t)pm.dim;
            if (pc->k == pc->cap) {
                int nc2 = pc->cap ? pc->cap * 2 : 64;
                ia_fix *ne = (ia_fix *)realloc(pc->ex, (size_t)nc2 * row * sizeof *ne);
                ia_fix *nd = ne ? (ia_fix *)realloc(pc->dur, (size_t)nc2 * sizeof *nd) : NULL;
                if (ne) pc->ex = ne;
                if (!ne || !nd) {
                    fprintf(stderr, "invanim %s: out of memory\n", sub);
                    free(m.feat);
                    free(seg);
                    goto done;
                }
                pc->dur = nd;
                pc->cap = nc2;
            }
            ia_prim_resample(m.feat, pm.dim, seg[s], seg[s + 1], samples, pc->ex + (size_t)pc->k * row);
            pc->dur[pc->k] = ia_fix_div(ia_fix_from_int(seg[s + 1] - seg[s]), m.body.fps);
            pc->k++;
        }
        free(seg);
        free(m.feat);
    }
    for (c = 0; c < ncls; c++) {
        prim_class *pc = &cls[c];
        size_t row = (size_t)samples * (size_t)pm.dim;
        int *label = (int *)malloc((size_t)pc->k * sizeof *label), nk, q, e, kk;
        ia_fix *sub_ex = (ia_fix *)malloc((size_t)pc->k * row * sizeof *sub_ex);
        ia_fix *sub_dur = (ia_fix *)malloc((size_t)pc->k * sizeof *sub_dur);
        if (!label || !sub_ex || !sub_dur) {
            fprintf(stderr, "invanim %s: out of memory\n", sub);
            free(label); free(sub_ex); free(sub_dur);
            goto done;
        }
        if (pc->k > 16384) {
            fprintf(stderr, "invanim %s: %s: more than 16384 segments\n", sub, pc->sym);
            free(label); free(sub_ex); free(sub_dur);
            goto done;
        }
        nk = prim_kmeans(pc->ex, pc->dur, pc->k, (int)row, pm.dim, clusters, label);
        pc->templates = nk;
        for (q = 0; q < nk; q++) {
            ia_status st;
            for (e = 0, kk = 0; e < pc->k; e++)
                if (label[e] == q) {
                    memcpy(sub_ex + (size_t)kk * row, pc->ex + (size_t)e * row, row * sizeof *sub_ex);
                    sub_dur[kk++] = pc->dur[e];
                }
            st = ia_prim_learn(&pm, pc->sym, sub_ex, sub_dur, kk, ia_fix_from_double(floor_sd));
            if (st) {
                fprintf(stderr, "invanim %s: %s: %s%s\n", sub, pc->sym, ia_strerror(st),
                        st == IA_ERR_CAPACITY ? " (more templates than INVANIM_PRIM_MAX)" : "");
                free(label); free(sub_ex); free(sub_dur);
                goto done;
            }
        }
        free(label); free(sub_ex); free(sub_dur);
    }
    need = ia_prim_write(&pm, NULL, 0);
    buf = (char *)malloc(need + 1);
    if (!buf) { fprintf(stderr, "invanim %s: out of memory\n", sub); goto done; }
    ia_prim_write(&pm, buf, need + 1);
    if (!(f = cli_open_tmp(sub, outp, &tmp))) goto done;
    fwrite(buf, 1, need, f);
    if (!cli_commit_tmp(sub, outp, f, tmp)) goto done;
    for (c = 0; c < ncls; c++)
        printf("%s clips=%d segments=%d per-clip=%.3f templates=%d\n", cls[c].sym, cls[c].clips,
               cls[c].k, (double)cls[c].k / cls[c].clips, cls[c].templates);
    rc = 0;
done:
    for (c = 0; c < ncls; c++) { free(cls[c].ex); free(cls[c].dur); }
    free(buf);
    free(clip);
    return rc;
usage:
    for (c = 0; c < ncls; c++) { free(cls[c].ex); free(cls[c].dur); }
    free(clip);
    return 2;
}

/* ---- segment ---- */

int ia_cmd_segment(int argc, char **argv)
{
    static const char *sub = "segment";
    static ia_prim_model pm;
    const char *mpath = NULL, *ppath = NULL, *outp = NULL;
    prim_motion m;
    int i, k, nseg, rc = 1, s;
    int *seg = NULL;
    char *tmp = NULL;
    FILE *f = stdout;
    ia_cand cand[INVANIM_PRIM_MAX];
    char pb[48];

    if (cli_wants_help(argc, argv)) {
        fputs(segment_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--primitives")) {
            if (!(ppath = cli_value(sub, argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "-o")) {
            if (!(outp = cli_value(sub, argc, argv, &i))) return 2;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim %s: unknown option '%s' (see invanim %s --help)\n", sub,
                    argv[i], sub);
            return 2;
        } else if (!mpath) {
            mpath = argv[i];
        } else {
            fprintf(stderr, "invanim %s: one motion only (see invanim %s --help)\n", sub, sub);
            return 2;
        }
    }
    if (!mpath || !ppath) {
        fprintf(stderr, "invanim %s: needs MOTION.bvh and --primitives PRIM (see invanim %s --help)\n",
                sub, sub);
        return 2;
    }
    {
        const char *ins[2];
        ins[0] = mpath; ins[1] = ppath;
        if (!cli_outputs_distinct(sub, &outp, 1, ins, 2)) return 2;
    }
    if (!prim_load_model(sub, ppath, &pm)) return 1;
    if (!prim_load(sub, mpath, &m)) return 1;
    if (!prim_check_body(sub, mpath, ppath, &pm, &m)) goto done;
    if (!(nseg = prim_cut(sub, mpath, &m, &pm.seg, &seg))) goto done;
    if (outp && strcmp(outp, "-") && !(f = cli_open_tmp(sub, outp, &tmp))) goto done;
    fprintf(f, "# invanim segment %s: %d frames, %d segments, primitives %s\n", mpath, m.n, nseg,
            ppath);
    for (k = 0; k < nseg; k++) {
        ia_status st = ia_prim_candidates(&pm, m.feat, seg[k], seg[k + 1], m.body.fps, cand);
        if (st) {
            fprintf(stderr, "invanim %s: %s: segment %d: %s\n", sub, mpath, k + 1, ia_strerror(st));
            if (tmp) cli_abort_tmp(f, tmp);
            goto done;
        }
        fprintf(f, "# segment %d frames %d-%d\n", k + 1, seg[k], seg[k + 1] - 1);
        for (s = 0; s < pm.nsym; s++) {
            cli_prob_str(cand[s].like, pb, sizeof pb);
            fprintf(f, "%s%s:%s", s ? " " : "", cand[s].sym, pb);
        }
        fputc('\n', f);
    }
    if (tmp) {
        if (!cli_commit_tmp(sub, outp, f, tmp)) goto done;
    } else if (fflush(stdout) != 0) {
        fprintf(stderr, "invanim %s: write error\n", sub);
        goto done;
    }
    rc = 0;
done:
    free(seg);
    free(m.feat);
    return rc;
}

/* ---- recognize ---- */

int ia_cmd_recognize(int argc, char **argv)
{
    static const char *sub = "recognize";
    static ia_prim_model pm;
    const char *mpath = NULL, *ppath = NULL;
    const char **gpath;
    int ng = 0, online = 0, tree = 0, i, k, s, nseg = 0, rc = 1;
    int *seg = NULL;
    prim_motion m;
    cli_lattice l;
    ia_pcfg *g = NULL;
    ia_earley *p = NULL;
    void **work = NULL;
    ia_prob **pre = NULL;
    ia_cand cand[INVANIM_PRIM_MAX];

    memset(&l, 0, sizeof l);
    m.feat = NULL;
    if (cli_wants_help(argc, argv)) {
        fputs(recognize_help, stdout);
        return 0;
    }
    gpath = (const char **)calloc((size_t)argc, sizeof *gpath);
    if (!gpath) { fprintf(stderr, "invanim %s: out of memory\n", sub); return 1; }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--primitives")) {
            if (!(ppath = cli_value(sub, argc, argv, &i))) { free(gpath); return 2; }
        } else if (!strcmp(argv[i], "--online")) {
            online = 1;
        } else if (!strcmp(argv[i], "--tree")) {
            tree = 1;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim %s: unknown option '%s' (see invanim %s --help)\n", sub,
                    argv[i], sub);
            free(gpath);
            return 2;
        } else if (!mpath) {
            mpath = argv[i];
        } else {
            gpath[ng++] = argv[i];
        }
    }
    if (!mpath || !ppath || !ng) {
        fprintf(stderr, "invanim %s: needs MOTION.bvh, --primitives PRIM and one or more grammars "
                        "(see invanim %s --help)\n", sub, sub);
        free(gpath);
        return 2;
    }
    if (ng > INVANIM_MAX_INTERPRETATIONS) {
        fprintf(stderr, "invanim %s: at most %d grammars\n", sub, INVANIM_MAX_INTERPRETATIONS);
        free(gpath);
        return 2;
    }
    g = (ia_pcfg *)calloc((size_t)ng, sizeof *g);
    p = (ia_earley *)calloc((size_t)ng, sizeof *p);
    work = (void **)calloc((size_t)ng, sizeof *work);
    pre = (ia_prob **)calloc((size_t)ng, sizeof *pre);
    if (!g || !p || !work || !pre) {
        fprintf(stderr, "invanim %s: out of memory\n", sub);
        goto out;
    }
    /* Every input is read and checked before anything is printed. */
    for (i = 0; i < ng; i++)
        if (!cli_read_pcfg(sub, gpath[i], &g[i])) goto out;
    if (!prim_load_model(sub, ppath, &pm)) goto out;
    if (!prim_load(sub, mpath, &m)) goto out;
    if (!prim_check_body(sub, mpath, ppath, &pm, &m)) goto out;
    if (!(nseg = prim_cut(sub, mpath, &m, &pm.seg, &seg))) goto out;

    /* The lattice: every symbol of the model in every segment. */
    l.cand = (ia_cand **)calloc((size_t)nseg, sizeof *l.cand);
    l.ncand = (int *)calloc((size_t)nseg, sizeof *l.ncand);
    l.line = (int *)calloc((size_t)nseg, sizeof *l.line);
    if (!l.cand || !l.ncand || !l.line) goto oom;
    l.cap = nseg;
    for (k = 0; k < nseg; k++) {
        ia_status st = ia_prim_candidates(&pm, m.feat, seg[k], seg[k + 1], m.body.fps, cand);
        if (st) {
            fprintf(stderr, "invanim %s: %s: segment %d: %s\n", sub, mpath, k + 1, ia_strerror(st));
            goto out;
        }
        l.cand[k] = (ia_cand *)calloc((size_t)pm.nsym, sizeof **l.cand);
        l.nseg = k + 1;
        if (!l.cand[k]) goto oom;
        for (s = 0; s < pm.nsym; s++) {
            char *name = (char *)malloc(strlen(cand[s].sym) + 1);
            if (!name) goto oom;
            strcpy(name, cand[s].sym);
            l.cand[k][s].sym = name;
            l.cand[k][s].like = cand[s].like;
            l.ncand[k] = s + 1;
        }
        l.line[k] = k + 1;
    }
    /* a grammar none of whose words is one of the model's primitives can
     * never parse a motion */
    for (i = 0; i < ng; i++) {
        int known = 0;
        for (s = 0; s < l.ncand[0] && !known; s++)
            known = ia_pcfg_terminal(&g[i], l.cand[0][s].sym, strlen(l.cand[0][s].sym)) >= 0;
        if (!known)
            fprintf(stderr, "invanim %s: warning: %s: none of its words is a primitive of %s: it parses no motion\n", sub,
                    gpath[i], ppath);
    }
    for (i = 0; i < ng; i++) {
        pre[i] = (ia_prob *)calloc((size_t)nseg + 1, sizeof **pre);
        if (!pre[i]) goto oom;
        if (!cli_parse_run(sub, gpath[i], &g[i], &l, pre[i], &p[i], &work[i])) goto out;
    }
    for (k = 1; k <= nseg; k++) {
        printf("# segment %d frames %d-%d\n", k, seg[k - 1], seg[k] - 1);
        if (online) cli_print_online((const char *const *)gpath, ng, pre, k);
    }
    cli_print_results((const char *const *)gpath, ng, p, tree);
    if (cli_parses_none(p, ng))
        fprintf(stderr, "invanim %s: no grammar parses the motion (every inside is 0): best=none\n", sub);
    if (fflush(stdout) != 0) {
        fprintf(stderr, "invanim %s: write error\n", sub);
        goto out;
    }
    rc = 0;
    goto out;
oom:
    fprintf(stderr, "invanim %s: out of memory\n", sub);
out:
    for (i = 0; i < ng && work && pre; i++) { free(work[i]); free(pre[i]); }
    cli_lattice_free(&l);
    free(g); free(p); free(work); free(pre); free(gpath);
    free(seg);
    free(m.feat);
    return rc;
}
