/*
 * tests/test_prim.c - motion primitives (issue 5, item 6): the pose
 * features against closed forms and their invariance to where the body
 * stands and faces, the acceleration norm and the cuts of a synthetic
 * motion whose acceleration extrema are known exactly, template
 * likelihoods against the formula evaluated here in double and against the
 * float build, the model file's round trip, and malformed model files.
 */
#include "test.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* A pelvis with four joint children; the hand has position channels, so
 * its x can follow any trajectory.  Body size: head end to a foot end,
 * 10 + 30 + 50 + |(10, -5)| + 80. */
static const char skel_text[] =
    "HIERARCHY\n"
    "ROOT Pelvis\n{\n  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
    "  JOINT Spine\n  {\n    OFFSET 0 50 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT Head\n    {\n      OFFSET 0 30 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "      End Site\n      {\n        OFFSET 0 10 0\n      }\n    }\n  }\n"
    "  JOINT LegL\n  {\n    OFFSET 10 -5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 0 -80 0\n    }\n  }\n"
    "  JOINT LegR\n  {\n    OFFSET -10 -5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 0 -80 0\n    }\n  }\n"
    "  JOINT Hand\n  {\n    OFFSET 30 40 0\n"
    "    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 5 0 0\n    }\n  }\n"
    "}\nMOTION\nFrames: 0\nFrame Time: 0.0333333333\n";

#define NF 200
#define AMP 6.0 /* hand x slope, units per frame */

static ia_skeleton skel;
static ia_prim_body body;

/* Triangle wave: peaks at t = 10, 30, 50, ... (+10, -10 alternately). */
static double tri(int t)
{
    int ph = ((t - 10) % 40 + 40) % 40;
    return ph <= 20 ? 10.0 - ph : ph - 30.0;
}

/* Frame t's features: hand x = 30 + AMP tri(t) (+ extra); the pelvis
 * moved and turned when moving (else at the origin facing +Z). */
static void frame_features(int t, int moving, double extra, ia_prim_stream *st, ia_fix *out,
                           ia_fix *yaw)
{
    static ia_fix v[64];
    static ia_pose p;
    static ia_xform w[INVANIM_MAX_JOINTS];
    int i;
    ia_fix y;
    for (i = 0; i < skel.nchannels; i++) v[i] = 0;
    if (moving) {
        v[0] = ia_fix_from_double(100 + 5.0 * t);
        v[2] = ia_fix_from_double(-30 + 2.0 * t);
        v[3] = ia_fix_from_double(37 + 0.5 * t);
    }
    /* The hand's channels start after the pelvis (6) and 4 joints (3 each). */
    v[18] = ia_fix_from_double(30 + AMP * tri(t) + extra);
    v[19] = IA_FIX(40.0);
    ia_pose_from_channels(&skel, v, &p);
    ia_fk(&skel, &p, w);
    y = ia_prim_features(&body, w, st, out);
    if (yaw) *yaw = y;
}

static ia_fix feat[NF * INVANIM_PRIM_MAX_DIM], feat2[NF * INVANIM_PRIM_MAX_DIM];
static ia_fix accel[NF];

static void test_features(void)
{
    size_t ma;
    int ml, t, i, dim;
    ia_bvh_error e;
    ia_prim_stream st, st2;
    double S = 2 * (80 + sqrt(125.0)); /* foot end to foot end */
    CHECK_EQ_INT(ia_bvh_parse(skel_text, sizeof skel_text - 1, &skel, &ma, &ml, &e), IA_OK);
    CHECK_EQ_INT(ia_prim_body_init(&body, &skel), IA_OK);
    CHECK_EQ_INT(body.pelvis, 0);
    CHECK_EQ_INT(body.nnodes, 5);
    CHECK_EQ_INT(body.dim, 5 * 3 + IA_PRIM_MOTION_DIMS);
    CHECK_NEAR(ia_fix_to_double(body.size), S, TOLS(2e-4, 1e-3));
    CHECK_NEAR(ia_fix_to_double(body.fps), 30.0, 1e-3);
    dim = body.dim;
    ia_prim_stream_reset(&st);
    ia_prim_stream_reset(&st2);
    for (t = 0; t < NF; t++) {
        ia_fix yaw;
        frame_features(t, 0, 0, &st, feat + t * dim, NULL);
        frame_features(t, 1, 0, &st2, feat2 + t * dim, &yaw);
        CHECK_NEAR(ia_fix_to_double(yaw), (37 + 0.5 * t) * M_PI / 180, TOLS(1e-4, 1e-5));
    }
    {
        /* Closed forms, frame 7: Spine (0, 50, 0) / S, the hand (30 + x, 40, 0) / S. */
        const ia_fix *f = feat + 7 * dim;
        CHECK_NEAR(ia_fix_to_double(f[0]), 0, 1e-4);
        CHECK_NEAR(ia_fix_to_double(f[1]), 50 / S, TOLS(1e-4, 1e-6));
        CHECK_NEAR(ia_fix_to_double(f[12]), (30 + AMP * tri(7)) / S, TOLS(1e-4, 1e-6));
        CHECK_NEAR(ia_fix_to_double(f[13]), 40 / S, TOLS(1e-4, 1e-6));
        CHECK_NEAR(ia_fix_to_double(f[14]), 0, 1e-4);
        for (i = 15; i < dim; i++) CHECK_NEAR(ia_fix_to_double(f[i]), 0, 1e-4);
    }
    /* Moved and turned: the same pose features; the motion features are the
     * pelvis's velocity in its heading frame and the yaw rate. */
    {
        double maxd = 0;
        for (t = 0; t < NF; t++)
            for (i = 0; i < body.pose_dim; i++) {
                double d = fabs(ia_fix_to_double(feat[t * dim + i]) - ia_fix_to_double(feat2[t * dim + i]));
                if (d > maxd) maxd = d;
            }
        CHECK_MSG(maxd < TOLS(2e-4, 2e-6), "largest pose-feature change under a move %g", maxd);
    }
    for (t = 1; t < NF; t += 37) {
        const ia_fix *f = feat2 + t * dim + body.pose_dim;
        double yaw = (37 + 0.5 * t) * M_PI / 180, dx = 5 * 30.0 / S, dz = 2 * 30.0 / S;
        double fx = cos(yaw) * dx - sin(yaw) * dz, fz = sin(yaw) * dx + cos(yaw) * dz;
        CHECK_NEAR(ia_fix_to_double(f[0]), fx, TOLS(5e-3, 1e-4));
        CHECK_NEAR(ia_fix_to_double(f[1]), 0, 1e-3);
        CHECK_NEAR(ia_fix_to_double(f[2]), fz, TOLS(5e-3, 1e-4));
        CHECK_NEAR(ia_fix_to_double(f[3]), 0.5 * 30 * M_PI / 180, TOLS(5e-3, 1e-4));
    }
    CHECK_NEAR(ia_fix_to_double(feat2[body.pose_dim]), 0, 0); /* first frame: no motion */
}

/* C(2r, j) / 4^r */
static double binom(int r, int j)
{
    double c = 1;
    int i;
    if (j < 0 || j > 2 * r) return 0;
    for (i = 1; i <= j; i++) c = c * (2 * r - j + i) / i;
    return c / pow(4.0, r);
}

static void test_segmentation(void)
{
    ia_prim_seg_params p;
    int cuts[64], nc = 0, t, i, r;
    double S = ia_fix_to_double(body.size), fps2 = pow(ia_fix_to_double(body.fps), 2);
    char key[64];
    ia_prim_seg_default_params(&p);
    CHECK_EQ_INT(p.smooth, 3);
    CHECK_EQ_INT(p.min_frames, 10);
    for (r = 0; r <= 4; r++) {
        p.smooth = r;
        CHECK_EQ_INT(ia_prim_accel(&body, feat, NF, &p, accel), IA_OK);
        /* The triangle's second difference is -+2 AMP at each peak, 0
         * elsewhere: smoothed, 2 AMP C(2r, t - t_k + r) / 4^r around it. */
        for (t = 12; t < NF - 12; t++) {
            double want = 0;
            int tk;
            for (tk = 10; tk < NF; tk += 20) want += 2 * AMP / S * binom(r, t - tk + r) * fps2;
            CHECK_NEAR(ia_fix_to_double(accel[t]), want, TOLS(0.02 + 1e-3 * want, 1e-4 * (1 + want)));
            if (t % 5 == 0) {
                snprintf(key, sizeof key, "accel_r%d_t%d", r, t);
                ORACLE(key, ia_fix_to_double(accel[t]), 0.02 + 1e-3 * want);
            }
        }
    }
    p.smooth = 3;
    CHECK_EQ_INT(ia_prim_segment(&body, feat, NF, &p, accel, cuts, 64, &nc), IA_OK);
    CHECK_EQ_INT(nc, 10);
    for (i = 0; i < nc && i < 10; i++) CHECK_EQ_INT(cuts[i], 10 + 20 * i);
    /* The same cuts for the moved and turned copy. */
    CHECK_EQ_INT(ia_prim_segment(&body, feat2, NF, &p, accel, cuts, 64, &nc), IA_OK);
    CHECK_EQ_INT(nc, 10);
    for (i = 0; i < nc && i < 10; i++) CHECK_EQ_INT(cuts[i], 10 + 20 * i);
    /* A window of 25: kinks of 2, 3, 1, 2, 2 units at 30, 50, 70, 100, 115
     * in one value (piecewise linear, exact in both builds): 50 beats its
     * neighbours, 100 and 115 tie and the earlier wins. */
    {
        static ia_fix f3[150 * INVANIM_PRIM_MAX_DIM];
        static const int kink[5] = {30, 50, 70, 100, 115}, slope[5] = {2, -1, 0, 2, 0};
        double x = 0;
        int sl = 0, kk = 0;
        for (t = 0; t < 150; t++) {
            for (i = 0; i < body.dim; i++) f3[t * body.dim + i] = 0;
            if (t) x += 64.0 * sl;
            if (kk < 5 && t == kink[kk]) sl = slope[kk++]; /* second difference at t */
            f3[t * body.dim] = ia_fix_from_double(x / 65536.0);
        }
        p.min_frames = 25;
        p.min_accel = IA_FIX(0.01);
        CHECK_EQ_INT(ia_prim_segment(&body, f3, 150, &p, accel, cuts, 64, &nc), IA_OK);
        CHECK_EQ_INT(nc, 2);
        CHECK_EQ_INT(cuts[0], 50);
        CHECK_EQ_INT(cuts[1], 100);
        CHECK_EQ_INT(accel[100], accel[115]);
        p.min_accel = IA_FIX(2.0);
    }
    /* A threshold above the peaks: no cut.  Capacity: the first cuts kept. */
    p.min_frames = 10;
    p.min_accel = ia_fix_from_double(2 * AMP / S * binom(3, 3) * fps2 * 1.01);
    CHECK_EQ_INT(ia_prim_segment(&body, feat, NF, &p, accel, cuts, 64, &nc), IA_OK);
    CHECK_EQ_INT(nc, 0);
    p.min_accel = IA_FIX(2.0);
    CHECK_EQ_INT(ia_prim_segment(&body, feat, NF, &p, accel, cuts, 3, &nc), IA_ERR_CAPACITY);
    CHECK_EQ_INT(nc, 3);
    CHECK_EQ_INT(cuts[2], 50);
    p.smooth = 9;
    CHECK_EQ_INT(ia_prim_segment(&body, feat, NF, &p, accel, cuts, 64, &nc), IA_ERR_ARG);
}

/* The online segmenter against the batch cuts of the same n frames; each
 * cut must come out when frame cut + min_frames + smooth + 1 is pushed
 * (or at the end).  Returns the cut count. */
static int online_vs_batch(const ia_fix *f, int n, const ia_prim_seg_params *p, const char *what)
{
    static ia_prim_segmenter sg;
    static int bc[4096], oc[4096];
    static ia_fix acc[4096];
    int nb = 0, no = 0, t, cut, late = 0, i, same;
    if (n > 4096) return 0;
    CHECK_EQ_INT(ia_prim_segment(&body, f, n, p, acc, bc, 4096, &nb), IA_OK);
    CHECK_EQ_INT(ia_prim_segmenter_init(&sg, &body, p), IA_OK);
    for (t = 0; t < n; t++)
        if (ia_prim_segmenter_push(&sg, f + (size_t)t * body.dim, &cut)) {
            if (cut + p->min_frames + p->smooth + 1 != t) late++;
            oc[no++] = cut;
        }
    no += ia_prim_segmenter_finish(&sg, oc + no, 4096 - no);
    same = no == nb;
    for (i = 0; same && i < nb; i++) same = oc[i] == bc[i];
    CHECK_MSG(same, "%s: online %d cuts, batch %d (smooth %d, min_frames %d)", what, no, nb,
              p->smooth, p->min_frames);
    CHECK_MSG(late == 0, "%s: %d cuts not reported at frame cut + min_frames + smooth + 1", what, late);
    return nb;
}

static void test_online(void)
{
    ia_prim_seg_params p;
    static ia_fix rw[600 * INVANIM_PRIM_MAX_DIM];
    static ia_prim_segmenter sg;
    unsigned long long x = 88172645463325252ULL;
    int t, i, r, m, total = 0, cut;
    double v[3 * INVANIM_MAX_JOINTS];
    ia_prim_seg_default_params(&p);
    CHECK_EQ_INT(online_vs_batch(feat, NF, &p, "triangle"), 10);
    /* A random walk in every pose value (xorshift, no libc rand), all radii
     * and windows: the online cuts are the batch's, ends included. */
    for (i = 0; i < body.pose_dim; i++) v[i] = 0;
    for (t = 0; t < 600; t++)
        for (i = 0; i < body.dim; i++) {
            if (i < body.pose_dim) {
                x ^= x << 13; x ^= x >> 7; x ^= x << 17;
                v[i] += ((double)(x % 2001) - 1000) * 1e-5;
                rw[t * body.dim + i] = ia_fix_from_double(v[i]);
            } else {
                rw[t * body.dim + i] = 0;
            }
        }
    for (r = 0; r <= 8; r += 2)
        for (m = 1; m <= INVANIM_PRIM_MAX_WINDOW; m = m * 2 + 1) {
            p.smooth = r;
            p.min_frames = m;
            p.min_accel = IA_FIX(0.01);
            total += online_vs_batch(rw, 600, &p, "random walk");
            total += online_vs_batch(rw, 2 * m + 1, &p, "short");
            total += online_vs_batch(rw, 3, &p, "three frames");
        }
    CHECK_MSG(total > 100, "the random walks made only %d cuts", total);
    /* One frame only: nothing to cut. */
    ia_prim_seg_default_params(&p);
    CHECK_EQ_INT(ia_prim_segmenter_init(&sg, &body, &p), IA_OK);
    CHECK_EQ_INT(ia_prim_segmenter_push(&sg, feat, &cut), 0);
    CHECK_EQ_INT(ia_prim_segmenter_finish(&sg, &cut, 1), 0);
    p.min_frames = INVANIM_PRIM_MAX_WINDOW + 1;
    CHECK_EQ_INT(ia_prim_segmenter_init(&sg, &body, &p), IA_ERR_CAPACITY);
}

/* ll by the documented formula, in double, from the template as stored. */
static double ll_double(const ia_prim_model *m, const ia_prim_template *t, const ia_fix *x, int frames)
{
    int n = m->samples * m->dim, i;
    double s = 0, ls = 0, z, N = n + m->dim, ld = log(frames / ia_fix_to_double(body.fps));
    for (i = 0; i < n; i++) {
        z = (ia_fix_to_double(x[i]) - ia_fix_to_double(t->mean[i])) / ia_fix_to_double(t->sd[i]);
        if (fabs(z) > 128) z = z > 0 ? 128 : -128;
        s += z * z / 2;
        ls += log(ia_fix_to_double(t->sd[i]));
    }
    z = (ld - ia_fix_to_double(t->dur_mean)) / ia_fix_to_double(t->dur_sd);
    if (fabs(z) > 128) z = z > 0 ? 128 : -128;
    s += m->dim * z * z / 2;
    ls += m->dim * log(ia_fix_to_double(t->dur_sd));
    return -ia_fix_to_double(m->temper) * (s + ls) / N;
}

static ia_prim_model model, model2;
static char text1[1 << 20], text2[1 << 20];

static void test_model(void)
{
    ia_prim_seg_params p;
    int cuts[64], nc, seg[66], i, k, M = 6;
    static ia_fix ex[64 * INVANIM_PRIM_SAMPLES * INVANIM_PRIM_MAX_DIM], dur[64];
    static ia_fix still[NF * INVANIM_PRIM_MAX_DIM];
    ia_fix ll[INVANIM_PRIM_MAX], sl[INVANIM_PRIM_MAX], ll2[INVANIM_PRIM_MAX];
    ia_prim_error err;
    size_t n1, n2;
    char key[64];
    int row;
    ia_prim_seg_default_params(&p);
    CHECK_EQ_INT(ia_prim_model_init(&model, &body, M, &p, IA_FIX(8.0)), IA_OK);
    row = M * body.dim;
    CHECK_EQ_INT(ia_prim_segment(&body, feat, NF, &p, accel, cuts, 64, &nc), IA_OK);
    seg[0] = 0;
    for (i = 0; i < nc; i++) seg[i + 1] = cuts[i];
    seg[nc + 1] = NF;
    /* "swing": the inner segments of the triangle wave (frames 10..190). */
    for (k = 0; k + 1 < nc; k++) {
        CHECK_EQ_INT(ia_prim_resample(feat, body.dim, seg[k + 1], seg[k + 2], M, ex + k * row), IA_OK);
        dur[k] = ia_fix_div(ia_fix_from_int(seg[k + 2] - seg[k + 1]), body.fps);
    }
    CHECK_EQ_INT(ia_prim_learn(&model, "swing", ex, dur, nc - 1, IA_FIX(0.02)), IA_OK);
    /* Resampling keeps the first and last frames exactly. */
    for (i = 0; i < body.dim; i++) {
        CHECK_EQ_INT(ex[i], feat[10 * body.dim + i]);
        CHECK_EQ_INT(ex[(M - 1) * body.dim + i], feat[29 * body.dim + i]);
    }
    /* "hold": the hand still at x = 30 + 40, two examples of 20 and 30 frames. */
    for (i = 0; i < NF; i++) frame_features(0, 0, 40 - AMP * tri(0), NULL, still + i * body.dim, NULL);
    CHECK_EQ_INT(ia_prim_resample(still, body.dim, 0, 20, M, ex), IA_OK);
    CHECK_EQ_INT(ia_prim_resample(still, body.dim, 0, 30, M, ex + row), IA_OK);
    dur[0] = ia_fix_div(ia_fix_from_int(20), body.fps);
    dur[1] = ia_fix_div(ia_fix_from_int(30), body.fps);
    CHECK_EQ_INT(ia_prim_learn(&model, "hold", ex, dur, 2, IA_FIX(0.02)), IA_OK);
    /* A second, wider "swing" template: the symbol then has two. */
    for (k = 0; k + 1 < nc; k++) {
        CHECK_EQ_INT(ia_prim_resample(feat, body.dim, seg[k + 1], seg[k + 2], M, ex + k * row), IA_OK);
        dur[k] = ia_fix_div(ia_fix_from_int(seg[k + 2] - seg[k + 1]), body.fps);
    }
    CHECK_EQ_INT(ia_prim_learn(&model, "swing", ex, dur, nc - 4, IA_FIX(0.1)), IA_OK);
    CHECK_EQ_INT(model.ntemplates, 3);
    CHECK_EQ_INT(model.nsym, 2);
    CHECK(!strcmp(ia_prim_symbol(&model, 0), "swing"));
    CHECK(!strcmp(ia_prim_symbol(&model, 1), "hold"));
    CHECK_EQ_INT(model.t[2].symbol, 0);
    /* Learned moments against double: the duration of 20 and 30 frames. */
    CHECK_NEAR(ia_fix_to_double(model.t[1].dur_mean), (log(20 / 30.0) + log(1.0)) / 2, TOLS(1e-4, 1e-5));
    CHECK_NEAR(ia_fix_to_double(model.t[1].dur_sd), sqrt(pow(log(1.5) / 2, 2) + 0.0004), TOLS(2e-4, 1e-5));

    /* Likelihoods of several segments of the moving copy and the still clip. */
    {
        static const int segs[][3] = {{0, 10, 30}, {0, 30, 50}, {0, 0, 10}, {0, 40, 75},
                                      {0, 3, 9}, {1, 0, 25}, {1, 50, 120}, {0, 185, 200}};
        for (i = 0; i < (int)(sizeof segs / sizeof segs[0]); i++) {
            const ia_fix *f = segs[i][0] ? still : feat2;
            static ia_fix x[INVANIM_PRIM_SAMPLES * INVANIM_PRIM_MAX_DIM];
            int a = segs[i][1], b = segs[i][2], j;
            double d[3], mx, want;
            CHECK_EQ_INT(ia_prim_loglik(&model, f, a, b, body.fps, ll, sl), IA_OK);
            ia_prim_resample(f, body.dim, a, b, M, x);
            for (j = 0; j < 3; j++) {
                d[j] = ll_double(&model, &model.t[j], x, b - a);
                CHECK_NEAR(ia_fix_to_double(ll[j]), d[j], TOLS(0.02 + 2e-4 * fabs(d[j]), 1e-3 * (1 + fabs(d[j]))));
                /* Against the float build: the spread floor 0.02 is
                 * 0.0200043 in Q16.16, which alone moves ll by up to 4.3e-4
                 * of itself where the floor holds. */
                snprintf(key, sizeof key, "ll_%d_%d", i, j);
                ORACLE(key, ia_fix_to_double(ll[j]), 0.03 + 6e-4 * fabs(d[j]));
            }
            mx = d[0] > d[2] ? d[0] : d[2];
            want = mx + log((model.t[0].examples * exp(d[0] - mx) + model.t[2].examples * exp(d[2] - mx)) /
                            (model.t[0].examples + model.t[2].examples));
            CHECK_NEAR(ia_fix_to_double(sl[0]), want, TOLS(0.03 + 2e-4 * fabs(want), 1e-3 * (1 + fabs(want))));
            CHECK_NEAR(ia_fix_to_double(sl[1]), d[1], TOLS(0.02 + 2e-4 * fabs(d[1]), 1e-3 * (1 + fabs(d[1]))));
            /* The right symbol wins: swing on the wave's inner segments, hold on the still clip. */
            if (i < 2) CHECK(sl[0] > sl[1]);
            if (segs[i][0]) CHECK(sl[1] > sl[0]);
        }
    }

    /* Lattice candidates: e^sl + e^(max sl + outlier), as log2 (the values
     * pass double's range). */
    {
        ia_cand cand[INVANIM_PRIM_MAX];
        double a, bq, mx, want;
        model.outlier = IA_FIX(-7.5);
        CHECK_EQ_INT(ia_prim_loglik(&model, feat2, 3, 9, body.fps, NULL, sl), IA_OK);
        CHECK_EQ_INT(ia_prim_candidates(&model, feat2, 3, 9, body.fps, cand), IA_OK);
        mx = ia_fix_to_double(sl[0] > sl[1] ? sl[0] : sl[1]);
        for (i = 0; i < 2; i++) {
            a = ia_fix_to_double(sl[i]);
            bq = mx - 7.5;
            want = ((a > bq ? a : bq) + log1p(exp(-fabs(a - bq)))) / log(2.0);
            CHECK(!strcmp(cand[i].sym, ia_prim_symbol(&model, i)));
            CHECK_NEAR(ia_fix_to_double(ia_prob_log2(cand[i].like)), want, TOLS(1e-3, 1e-4) * (1 + fabs(want)));
        }
        model.outlier = IA_FIX(-10.0);
    }

    /* Round trip through the file format. */
    n1 = ia_prim_write(&model, text1, sizeof text1);
    CHECK(n1 > 0 && n1 < sizeof text1);
    CHECK_EQ_INT(ia_prim_write(&model, NULL, 0), n1);
    CHECK_EQ_INT(ia_prim_parse(text1, n1, &model2, &err), IA_OK);
    CHECK_EQ_INT(model2.ntemplates, 3);
    CHECK_EQ_INT(model2.nsym, 2);
    CHECK_EQ_INT(model2.samples, M);
    CHECK_EQ_INT(model2.dim, body.dim);
    CHECK_EQ_INT(model2.seg.smooth, p.smooth);
    CHECK_EQ_INT(model2.seg.min_frames, p.min_frames);
    CHECK_EQ_INT(ia_prim_model_check(&model2, &body), IA_OK);
    n2 = ia_prim_write(&model2, text2, sizeof text2);
    if (FIXB) CHECK(n1 == n2 && !memcmp(text1, text2, n1));
    CHECK_EQ_INT(ia_prim_loglik(&model, feat2, 40, 75, body.fps, ll, NULL), IA_OK);
    CHECK_EQ_INT(ia_prim_loglik(&model2, feat2, 40, 75, body.fps, ll2, NULL), IA_OK);
    for (i = 0; i < 3; i++) {
        if (FIXB) CHECK_EQ_INT(ll2[i], ll[i]);
        else CHECK_NEAR(ia_fix_to_double(ll2[i]), ia_fix_to_double(ll[i]), 1e-3 * (1 + fabs(ia_fix_to_double(ll[i]))));
    }
    /* Another skeleton: the check fails. */
    {
        ia_prim_body b2 = body;
        b2.signature ^= 1;
        CHECK_EQ_INT(ia_prim_model_check(&model2, &b2), IA_ERR_FORMAT);
    }
    /* Argument checks. */
    CHECK_EQ_INT(ia_prim_learn(&model, "bad name", ex, dur, 1, IA_FIX(0.02)), IA_ERR_ARG);
    CHECK_EQ_INT(ia_prim_learn(&model, "x", ex, dur, 0, IA_FIX(0.02)), IA_ERR_ARG);
    CHECK_EQ_INT(ia_prim_loglik(&model, feat2, 40, 40, body.fps, ll, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_prim_model_init(&model2, &body, INVANIM_PRIM_SAMPLES + 1, NULL, IA_FIX(8.0)), IA_ERR_ARG);
}

/* Replace the first occurrence of `from` in text1 by `to` into text2; the
 * line the change lands on. */
static int mutate(const char *from, const char *to, size_t *len)
{
    const char *at = strstr(text1, from);
    size_t pre, i;
    int line = 1;
    if (!at) return -1;
    pre = (size_t)(at - text1);
    for (i = 0; i < pre; i++) line += text1[i] == '\n';
    memcpy(text2, text1, pre);
    strcpy(text2 + pre, to);
    strcat(text2 + pre, at + strlen(from));
    *len = strlen(text2);
    return line;
}

static void test_bad_files(void)
{
    static const struct { const char *from, *to; ia_status st; } cases[] = {
        {"invanim-primitives 1", "invanim-primitive 1", IA_ERR_FORMAT},
        {"invanim-primitives 1", "invanim-primitives 2", IA_ERR_UNSUPPORTED},
        {"body ", "bodies ", IA_ERR_FORMAT},
        {"samples 6", "samples 1", IA_ERR_FORMAT},
        {"samples 6", "samples 99", IA_ERR_CAPACITY},
        {"segment 3 10", "segment 9 10", IA_ERR_FORMAT},
        {"temper 8.000000", "temper 0", IA_ERR_FORMAT},
        {"outlier -10.000000", "outlier 1", IA_ERR_FORMAT},
        {"outlier -10.000000", "outliers -10", IA_ERR_FORMAT},
        {"template hold", "template ho:ld", IA_ERR_FORMAT},
        {"template hold 2 ", "template hold 0 ", IA_ERR_FORMAT},
        {"mean 1 ", "mean 2 ", IA_ERR_FORMAT},
        {"mean 0 0.000000", "mean 0 x0.000000", IA_ERR_FORMAT},
        {"sd 0 0.0", "sd 0 0.001", IA_ERR_FORMAT},
        {"sd 0 0.0", "sd 0 1 0.0", IA_ERR_FORMAT},
        {"\nend\n", "\nended\n", IA_ERR_FORMAT},
    };
    ia_prim_error err;
    size_t len;
    int i, line;
    for (i = 0; i < (int)(sizeof cases / sizeof cases[0]); i++) {
        line = mutate(cases[i].from, cases[i].to, &len);
        CHECK_MSG(line > 0, "case %d: '%s' not in the model text", i, cases[i].from);
        if (line <= 0) continue;
        if (cases[i].from[0] == '\n') line++;
        err.line = -1;
        CHECK_MSG(ia_prim_parse(text2, len, &model2, &err) == cases[i].st, "case %d", i);
        CHECK_MSG(err.line == line, "case %d: error at line %d, want %d (%s)", i, err.line, line, err.msg);
        CHECK(err.msg[0] != 0);
    }
    /* Truncated: the last template's end missing; the header alone; empty. */
    len = strlen(text1) - 4;
    CHECK_EQ_INT(ia_prim_parse(text1, len, &model2, &err), IA_ERR_TRUNCATED);
    {
        const char *h = "invanim-primitives 1\nbody 12 0123abcd 19\nsamples 6\n";
        CHECK_EQ_INT(ia_prim_parse(h, strlen(h), &model2, &err), IA_ERR_TRUNCATED);
        h = "invanim-primitives 1\nbody 12 0123abcd 19\nsamples 6\nsegment 3 10 2\ntemper 8\n";
        CHECK_EQ_INT(ia_prim_parse(h, strlen(h), &model2, &err), IA_ERR_TRUNCATED);
        h = "invanim-primitives 1\nbody 12 0123abcd 19\nsamples 6\nsegment 3 10 2\ntemper 8\noutlier -5\n";
        CHECK_EQ_INT(ia_prim_parse(h, strlen(h), &model2, &err), IA_ERR_FORMAT);
        CHECK_EQ_INT(err.line, 6);
        h = "invanim-primitives 1\nbody 12 0123abcdx 19\n";
        CHECK_EQ_INT(ia_prim_parse(h, strlen(h), &model2, &err), IA_ERR_FORMAT);
        CHECK_EQ_INT(err.line, 2);
    }
    CHECK_EQ_INT(ia_prim_parse("", 0, &model2, &err), IA_ERR_TRUNCATED);
    /* Comments and blank lines anywhere are skipped. */
    line = mutate("samples 6\n", "samples 6\n\n# a comment\n   \n", &len);
    CHECK_EQ_INT(ia_prim_parse(text2, len, &model2, &err), IA_OK);
}

int main(void)
{
    TEST_BEGIN("test_prim");
    test_features();
    test_segmentation();
    test_online();
    test_model();
    test_bad_files();
    return TEST_END();
}
