/*
 * tests/test_track.c - model-based tracking (issue 4): frame-to-frame pose
 * increments from image differences and whole intervals between keyframes.
 *
 *  - Known motion: a built-in 15-node body rendered textured, moved by a
 *    known increment (root translation; a shoulder and a knee turning),
 *    tracked from the first frame: the projected joints must end far
 *    closer to the moved ones than the start was (the 2-D error the
 *    tracker leaves against the motion's own 2-D size), and the fixed
 *    build must agree with the float build.
 *  - Intervals on real motion (../shared/data, CMU 01_01 at 30 frames per
 *    second, 320x240, sensor noise sigma 2): keyframes every 12 frames from
 *    the truth; tracked and drift-corrected, the mean joint error must be
 *    below the keyframes-alone baseline (rotations slerped) and below plain
 *    accumulation, and the correction must cut the interval-end error.
 *  - A foot planted through an interval (Bandai Namco kick): with the
 *    ground plane it stays within 2 cm of its place.
 *  - Errors: NULL arguments, a pyramid of the wrong size, a short work
 *    area, n < 2.
 */
#include "invanim.h"
#include "test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double F(ia_fix x) { return ia_fix_to_double(x); }
static ia_fix X(double d) { return ia_fix_from_double(d); }
static ia_vec3 V(double x, double y, double z) { return ia_vec3_make(X(x), X(y), X(z)); }

/* A 15-node body, about 17 units tall, in a relaxed stance. */
static const char body_bvh[] =
    "HIERARCHY\n"
    "ROOT Hips\n{\n OFFSET 0 9 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    " JOINT Chest\n {\n  OFFSET 0 3 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT Head\n  {\n   OFFSET 0 3.5 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 0 1.8 0\n   }\n  }\n"
    "  JOINT LArm\n  {\n   OFFSET 1.8 3 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   JOINT LFore\n   {\n    OFFSET 2.8 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n     OFFSET 2.6 0 0\n    }\n   }\n  }\n"
    "  JOINT RArm\n  {\n   OFFSET -1.8 3 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   JOINT RFore\n   {\n    OFFSET -2.8 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n     OFFSET -2.6 0 0\n    }\n   }\n  }\n }\n"
    " JOINT LUp\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT LLow\n  {\n   OFFSET 0 -4.3 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 0 -4.2 0\n   }\n  }\n }\n"
    " JOINT RUp\n {\n  OFFSET -1 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT RLow\n  {\n   OFFSET 0 -4.3 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 0 -4.2 0\n   }\n  }\n }\n"
    "}\n"
    "MOTION\nFrames: 1\nFrame Time: 0.0333333\n"
    "0 0 0 0 5 10  0 8 0  0 -10 0  -60 10 0  -20 0 0  60 -10 0  20 0 0  0 -12 0  0 20 0  0 8 0  0 10 0\n";

static uint32_t rng = 2463534242u;
static double gauss(void)
{
    double s = 0;
    int i;
    for (i = 0; i < 12; i++) {
        rng ^= rng << 13; rng ^= rng >> 17; rng ^= rng << 5;
        s += (rng & 0xFFFFFF) / 16777216.0;
    }
    return s - 6;
}

#define W 320
#define H 240
static uint8_t frame_px[2][W * H];
static int32_t zbuf[W * H];

static void render(const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c, const ia_pose *p,
                   uint8_t *px, double noise, uint32_t seed)
{
    static ia_xform w[INVANIM_MAX_JOINTS];
    ia_image im;
    int i;
    im.data = px; im.width = W; im.height = H; im.stride = W;
    ia_fk(s, p, w);
    ia_render_clear(&im, 128, zbuf);
    CHECK(ia_render_body(s, b, w, c, IA_RENDER_TEXTURED, &im, zbuf) == IA_OK);
    if (noise > 0) {
        uint32_t save = rng;
        rng = seed * 2654435761u + 1;
        for (i = 0; i < W * H; i++) {
            double v = px[i] + noise * gauss();
            px[i] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v + 0.5);
        }
        rng = save;
    }
}

/* Mean 2-D distance between the projected nodes of two poses. */
static double err2d(const ia_skeleton *s, const ia_camera *c, const ia_pose *a, const ia_pose *b)
{
    static ia_xform wa[INVANIM_MAX_JOINTS], wb[INVANIM_MAX_JOINTS];
    double e = 0;
    int j;
    ia_fk(s, a, wa);
    ia_fk(s, b, wb);
    for (j = 0; j < s->njoints; j++) {
        ia_fix ua, va, ub, vb;
        CHECK(ia_camera_project(c, wa[j].t, &ua, &va, NULL));
        CHECK(ia_camera_project(c, wb[j].t, &ub, &vb, NULL));
        e += hypot(F(ua) - F(ub), F(va) - F(vb));
    }
    return e / s->njoints;
}

static double err3d(const ia_skeleton *s, const ia_pose *a, const ia_pose *b, double *mx)
{
    static ia_xform wa[INVANIM_MAX_JOINTS], wb[INVANIM_MAX_JOINTS];
    double e = 0;
    int j;
    ia_fk(s, a, wa);
    ia_fk(s, b, wb);
    for (j = 0; j < s->njoints; j++) {
        double d = sqrt(pow(F(wa[j].t.x) - F(wb[j].t.x), 2) + pow(F(wa[j].t.y) - F(wb[j].t.y), 2) +
                        pow(F(wa[j].t.z) - F(wb[j].t.z), 2));
        e += d;
        if (mx && d > *mx) *mx = d;
    }
    return e / s->njoints;
}

/* The built-in body (body_bvh), its one frame and its default shape. */
static void body_load(ia_skeleton *s, ia_pose *p0, ia_body_shape *b)
{
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    ia_bvh_reader rd;
    ia_bvh_error err;
    size_t at;
    int line;
    CHECK(ia_bvh_parse(body_bvh, strlen(body_bvh), s, &at, &line, &err) == IA_OK);
    ia_bvh_reader_init(&rd, body_bvh, strlen(body_bvh), at, line);
    CHECK(ia_bvh_next_frame(&rd, s, vals, &err) == IA_OK);
    ia_pose_from_channels(s, vals, p0);
    ia_body_shape_default(s, b);
}

/* Two noiseless frames of the body at p0 and p1 through c, as pyramids
 * (py[k] in pm[k], pb bytes each). */
static void two_frames(const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c, const ia_pose *p0,
                       const ia_pose *p1, ia_pyramid *py, void **pm, size_t pb)
{
    ia_image im;
    render(s, b, c, p0, frame_px[0], 0, 0);
    render(s, b, c, p1, frame_px[1], 0, 0);
    im.width = W; im.height = H; im.stride = W;
    im.data = frame_px[0];
    CHECK(ia_pyramid_build(&py[0], &im, 3, 3, IA_PYR_DERIVS, pm[0], pb) == IA_OK);
    im.data = frame_px[1];
    CHECK(ia_pyramid_build(&py[1], &im, 3, 3, IA_PYR_DERIVS, pm[1], pb) == IA_OK);
}

static void test_known_motion(void)
{
    static ia_skeleton s;
    static ia_pose p0, p1, est;
    ia_body_shape b;
    ia_camera cam;
    size_t pb, tw;
    int mode;
    void *pm[2], *work;
    ia_pyramid py[2];
    body_load(&s, &p0, &b);
    /* the whole body in view (its hips at the origin: the position
     * channels put them there) */
    CHECK(ia_camera_look_at(&cam, X(420), X(160), X(120), W, H, V(30, 3.5, 40), V(0, 0, 0)) == IA_OK);
    pb = ia_pyramid_bytes(W, H, 3, 3, IA_PYR_DERIVS);
    pm[0] = malloc(pb);
    pm[1] = malloc(pb);
    tw = ia_track_work_bytes(&s, W, H);
    work = malloc(tw);
    for (mode = 0; mode < 3; mode++) {
        ia_track_report rep;
        ia_status st;
        double before, after;
        char key[64];
        p1 = p0;
        if (mode == 0) ia_pose_apply_increment(&p1, 0, V(0, 0, 0), V(0.15, -0.1, 0));
        if (mode == 1) ia_pose_apply_increment(&p1, 4, V(0, 0, 0.12), V(0, 0, 0)); /* LArm */
        if (mode == 2) ia_pose_apply_increment(&p1, 11, V(0.2, 0, 0.2), V(0, 0, 0)); /* LLow */
        two_frames(&s, &b, &cam, &p0, &p1, py, pm, pb);
        est = p0;
        st = ia_track_frame(&s, &b, &cam, &py[0], &py[1], &p0, &est, NULL, 0, NULL, work, tw, &rep);
        CHECK_MSG(st == IA_OK, "mode %d: %s", mode, ia_strerror(st));
        if (getenv("TRK_DEBUG")) { int jj; for (jj = 0; jj < s.njoints; jj++) printf(" %s:%d%s", s.j[jj].name, rep.part_samples[jj], rep.hidden[jj] ? "H" : ""); printf("\n"); }
        before = err2d(&s, &cam, &p0, &p1);
        after = err2d(&s, &cam, &est, &p1);
        printf("known motion %d: %d samples, residual %.2f -> %.2f gray, 2-D error %.3f -> %.3f px\n",
               mode, rep.samples, F(rep.rms_init), F(rep.rms), before, after);
        CHECK_MSG(before > 0.3, "mode %d: the motion is too small to test (%.3f px)", mode, before);
        /* Measured 0.10-0.35 of the motion (both builds); a tracker that
         * did not follow would stay at 1. */
        CHECK_MSG(after < 0.5 * before, "mode %d: 2-D error %.3f px of a %.3f px motion", mode, after,
                  before);
        CHECK(F(rep.rms) < F(rep.rms_init));
        snprintf(key, sizeof key, "known_%d_after", mode);
        ORACLE(key, after, 0.2 * before);
    }
    /* Errors. */
    {
        ia_track_report rep;
        est = p0;
        CHECK(ia_track_frame(NULL, &b, &cam, &py[0], &py[1], &p0, &est, NULL, 0, NULL, work, tw, &rep) == IA_ERR_ARG);
        CHECK(ia_track_frame(&s, &b, &cam, &py[0], &py[1], &p0, &est, NULL, 1, NULL, work, tw, &rep) == IA_ERR_ARG);
        CHECK(ia_track_frame(&s, &b, &cam, &py[0], &py[1], &p0, &est, NULL, 0, NULL, work, tw - 1, &rep) == IA_ERR_NOMEM);
        {
            ia_camera small = cam;
            small.width = W / 2;
            CHECK(ia_track_frame(&s, &b, &small, &py[0], &py[1], &p0, &est, NULL, 0, NULL, work, tw, &rep) == IA_ERR_ARG);
        }
        CHECK(ia_track_work_bytes(NULL, W, H) == 0);
        CHECK(ia_track_work_bytes(&s, 0, H) == 0);
        CHECK(ia_track_interval_work_bytes(&s, W, H, 1) == 0);
    }
    free(pm[0]);
    free(pm[1]);
    free(work);
}

/* ---- parts out of the image are hidden, as occluded ones ---- */
/* The same body through a camera that frames it from the hips up: the
 * thighs' midpoints and everything below them fall under the bottom
 * edge, while the hip joints are still in the image.  Those bones give no
 * samples and their nodes are reported hidden; through the first camera
 * (the whole body in view) hidden is the samples' rule alone. */
static void test_out_of_image(void)
{
    static ia_skeleton s;
    static ia_pose p0, p1, est;
    static const char *const legs[] = {"LUp", "LLow", "RUp", "RLow"};
    static const char *const seen[] = {"Hips", "Chest", "Head"};
    ia_body_shape b;
    ia_camera cam[2];
    size_t pb, tw;
    int k, i, j;
    void *pm[2], *work;
    ia_pyramid py[2];
    body_load(&s, &p0, &b);
    CHECK(ia_camera_look_at(&cam[0], X(420), X(160), X(120), W, H, V(30, 2, 40), V(0, 0, 0)) == IA_OK);
    CHECK(ia_camera_look_at(&cam[1], X(1000), X(160), X(120), W, H, V(30, 4.5, 40), V(0, 4.5, 0)) == IA_OK);
    pb = ia_pyramid_bytes(W, H, 3, 3, IA_PYR_DERIVS);
    pm[0] = malloc(pb);
    pm[1] = malloc(pb);
    tw = ia_track_work_bytes(&s, W, H);
    work = malloc(tw);
    p1 = p0;
    ia_pose_apply_increment(&p1, 0, V(0, 0, 0), V(0.05, 0, 0));
    for (k = 0; k < 2; k++) {
        ia_track_report rep;
        ia_status st;
        int hidden_legs = 0, hidden_seen = 0, lup = -1;
        two_frames(&s, &b, &cam[k], &p0, &p1, py, pm, pb);
        est = p0;
        st = ia_track_frame(&s, &b, &cam[k], &py[0], &py[1], &p0, &est, NULL, 0, NULL, work, tw, &rep);
        CHECK_MSG(st == IA_OK, "camera %d: %s", k, ia_strerror(st));
        for (i = 0; i < 4; i++)
            for (j = 0; j < s.njoints; j++)
                if (!strcmp(s.j[j].name, legs[i])) {
                    hidden_legs += rep.hidden[j];
                    if (i == 0) lup = j;
                }
        for (i = 0; i < 3; i++)
            for (j = 0; j < s.njoints; j++)
                if (!strcmp(s.j[j].name, seen[i])) hidden_seen += rep.hidden[j];
        printf("out of the image, camera %d (%s): %d of 4 leg nodes hidden, %d of hips, chest, head; "
               "the left thigh gave %d samples\n", k, k ? "from the hips up" : "whole body", hidden_legs,
               hidden_seen, lup >= 0 ? rep.part_samples[lup] : -1);
        CHECK_MSG(hidden_seen == 0, "camera %d: %d of hips, chest, head hidden", k, hidden_seen);
        if (k) CHECK_MSG(hidden_legs == 4, "camera %d: %d leg nodes hidden", k, hidden_legs);
        if (!k) {
            /* in view: exactly the samples' rule (a subtree under 12) */
            uint32_t sub[INVANIM_MAX_JOINTS];
            int same = 1;
            for (j = 0; j < s.njoints; j++) sub[j] = rep.part_samples[j];
            for (j = s.njoints - 1; j > 0; j--) sub[s.j[j].parent] += sub[j];
            for (j = 0; j < s.njoints; j++)
                if (rep.hidden[j] != (uint8_t)(s.j[j].has_rot && sub[j] < 12)) {
                    same = 0;
                    printf("  %s: hidden %d, %u samples below\n", s.j[j].name, rep.hidden[j], (unsigned)sub[j]);
                }
            CHECK_MSG(same, "the whole body in view: hidden is not the samples' rule alone");
        }
        if (k) {
            /* the hip joint itself is in the image */
            static ia_xform wk[INVANIM_MAX_JOINTS];
            ia_fix u, v;
            int in = 0;
            ia_fk(&s, &p0, wk);
            if (lup >= 0 && ia_camera_project(&cam[k], wk[lup].t, &u, &v, NULL))
                in = F(u) >= 0 && F(v) >= 0 && F(u) < W && F(v) < H;
            CHECK_MSG(in, "the hip joint is not in the image: no test");
        }
    }
    free(pm[0]);
    free(pm[1]);
    free(work);
}

/* ---- the keyframes' motion as the first round's guess (predict bit 2) ---- */
/* The synthetic body crossing the image fast (about 17 px a frame) while
 * its left shin swings: an interval of 9 frames, one round (so the first
 * round's track itself is measured).  From the last frame's pose the
 * tracker starts too far from where the body went; moved on by the
 * keyframes' own motion (which here is the true one) it starts on it.
 * With it the drift at the end keyframe before correction must come out
 * under half, and the corrected mean error smaller. */
static ia_skeleton ks;
static ia_pose kpose[13];
static ia_body_shape kb;
static ia_camera kcam;
static uint8_t kpx[W * H];

static ia_status key_frames(void *user, int k, ia_image *img)
{
    (void)user;
    render(&ks, &kb, &kcam, &kpose[k], kpx, 2, (uint32_t)k + 7);
    img->data = kpx;
    img->width = W;
    img->height = H;
    img->stride = W;
    return IA_OK;
}

/* The built-in body at its stance in kpose[0], its shape, and the camera
 * looking at it from eye. */
static void key_body(ia_vec3 eye)
{
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    ia_bvh_reader rd;
    ia_bvh_error err;
    size_t at;
    int line;
    CHECK(ia_bvh_parse(body_bvh, strlen(body_bvh), &ks, &at, &line, &err) == IA_OK);
    ia_bvh_reader_init(&rd, body_bvh, strlen(body_bvh), at, line);
    CHECK(ia_bvh_next_frame(&rd, &ks, vals, &err) == IA_OK);
    ia_pose_from_channels(&ks, vals, &kpose[0]);
    ia_body_shape_default(&ks, &kb);
    CHECK(ia_camera_look_at(&kcam, X(420), X(160), X(120), W, H, eye, V(0, 8.5, 0)) == IA_OK);
}

static void test_key_motion(void)
{
    enum { N = 9 };
    static ia_pose out[N];
    size_t wb;
    int mode, k;
    void *work;
    double drift[2], mean[2];
    key_body(V(0, 12, 60));
    /* 2.4 units a frame across the view (about 17 px), the shin 0.15 rad. */
    for (k = 1; k < N; k++) {
        kpose[k] = kpose[k - 1];
        ia_pose_apply_increment(&kpose[k], 0, V(0, 0, 0), V(2.4, 0, 0));
        ia_pose_apply_increment(&kpose[k], 11, V(0.15, 0, 0), V(0, 0, 0));
    }
    for (k = 0; k < N; k++) kpose[k].pos[0] = ia_vec3_sub(kpose[k].pos[0], V(9.6, 0, 0));
    wb = ia_track_interval_work_bytes(&ks, W, H, N);
    work = malloc(wb);
    for (mode = 0; mode < 2; mode++) {
        ia_track_interval_params ip;
        ia_track_interval_report rep;
        ia_status st;
        ia_track_interval_default_params(&ks, &ip);
        CHECK(ip.predict == 6);
        ip.predict = mode ? 4 : 0;
        ip.rounds = 1;
        ip.check_keys = 0; /* the track itself (here the keyframes alone are the truth) */
        st = ia_track_interval(&ks, &kb, &kcam, key_frames, NULL, N, &kpose[0], &kpose[N - 1], &ip, out, work, wb, &rep);
        CHECK_MSG(st == IA_OK, "predict %d: %s", ip.predict, ia_strerror(st));
        drift[mode] = F(rep.end_drift);
        mean[mode] = 0;
        for (k = 1; k + 1 < N; k++) mean[mode] += err3d(&ks, &out[k], &kpose[k], NULL) / (N - 2);
    }
    {
        /* The keyframe check: the motion is the keyframes' own (each frame
         * the slerp of the two), so the images support the keyframes alone
         * and the interval keeps them: every frame within Q16.16 rounding
         * of the truth, below the track's own error. */
        ia_track_interval_params ip;
        ia_track_interval_report rep;
        double m = 0;
        ia_track_interval_default_params(&ks, &ip);
        CHECK(ip.check_keys == 1 && ip.keys_margin == IA_FIX(1.35));
        CHECK(ia_track_interval(&ks, &kb, &kcam, key_frames, NULL, N, &kpose[0], &kpose[N - 1], &ip, out, work, wb,
                                &rep) == IA_OK);
        for (k = 1; k + 1 < N; k++) m += err3d(&ks, &out[k], &kpose[k], NULL) / (N - 2);
        printf("the keyframe check: residuals %.3f (track) and %.3f (keyframes alone) gray levels, kept %d, mean error "
               "%.4f units (the track's %.3f)\n", F(rep.rms_track), F(rep.rms_keys), rep.keys_kept, m, mean[0]);
        CHECK_MSG(rep.keys_kept == 1 && F(rep.rms_keys) <= 1.35 * F(rep.rms_track),
                  "the keyframe check keeps the keyframes alone: kept %d, residuals %.3f and %.3f", rep.keys_kept,
                  F(rep.rms_track), F(rep.rms_keys));
        CHECK_MSG(m < 0.01 && m < mean[0], "the keyframe check: mean error %.4f (the track's %.3f)", m, mean[0]);
    }
    free(work);
    printf("a fast crossing, one round: drift at the end keyframe %.2f units from the last frame's pose, %.2f "
           "moved on by the keyframes' motion; corrected mean error %.3f and %.3f units\n",
           drift[0], drift[1], mean[0], mean[1]);
    CHECK_MSG(drift[1] < 0.5 * drift[0], "the keyframes' motion as the guess: drift %.2f against %.2f", drift[1],
              drift[0]);
    CHECK_MSG(mean[1] < mean[0], "the keyframes' motion as the guess: mean error %.3f against %.3f", mean[1],
              mean[0]);
}

/* ---- intervals on real motion ---- */
static ia_skeleton cs;
static ia_pose clip[128];
static ia_body_shape cb;
static ia_camera ccam;
static int cbase;
static uint8_t cpx[W * H];

static ia_status clip_frames(void *user, int k, ia_image *img)
{
    (void)user;
    render(&cs, &cb, &ccam, &clip[cbase + k], cpx, 2.0, (uint32_t)(cbase + k + 1));
    img->data = cpx;
    img->width = W;
    img->height = H;
    img->stride = W;
    return IA_OK;
}

/* Loads count poses of ../shared/data/REL into cs and clip[], every step-th
 * frame from frame first: count when read, 0 when the data is absent
 * (skipped, with `what`), -1 on an error (reported). */
static int clip_load(const char *rel, int first, int step, int count, const char *what)
{
    const char *data = ia_t_data_dir();
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    char path[700], *text;
    size_t at;
    int line, f, n = 0;
    ia_bvh_error err;
    ia_bvh_reader rd;
    ia_status st;
    if (!data) { SKIP("../shared/data absent: %s", what); return 0; }
    snprintf(path, sizeof path, "%s/%s", data, rel);
    text = ia_t_slurp(path, NULL);
    if (!text) { SKIP("%s absent", path); return 0; }
    st = ia_bvh_parse(text, strlen(text), &cs, &at, &line, &err);
    CHECK_MSG(st == IA_OK, "%s:%d: %s", path, err.line, err.msg);
    if (st != IA_OK) {
        free(text);
        return -1;
    }
    ia_bvh_reader_init(&rd, text, strlen(text), at, line);
    for (f = 0; n < count; f++) {
        if (ia_bvh_next_frame(&rd, &cs, vals, &err) != IA_OK) break;
        if (f >= first && (f - first) % step == 0) ia_pose_from_channels(&cs, vals, &clip[n++]);
    }
    free(text);
    CHECK_EQ_INT(n, count);
    return n == count ? n : -1;
}

/* The clip's body shape, a camera 2.26 heights away seeing the whole body
 * at frame 0 (cs, clip[0..n-1] loaded), and the floor: the truth's lowest
 * foot node over the n frames.  Returns the body height (frame 0's
 * vertical extent). */
static double clip_setup(int n, double *ground)
{
    static ia_xform w0[INVANIM_MAX_JOINTS];
    double lo = 1e30, hi = -1e30, cx = 0, cy = 0, cz = 0, height;
    int f, j;
    ia_body_shape_default(&cs, &cb);
    ia_fk(&cs, &clip[0], w0);
    for (j = 0; j < cs.njoints; j++) {
        cx += F(w0[j].t.x); cy += F(w0[j].t.y); cz += F(w0[j].t.z);
        lo = fmin(lo, F(w0[j].t.y)); hi = fmax(hi, F(w0[j].t.y));
    }
    cx /= cs.njoints; cy /= cs.njoints; cz /= cs.njoints;
    height = hi - lo;
    CHECK(ia_camera_look_at(&ccam, X(400), X(160), X(120), W, H,
                            V(cx + 2.26 * height, cy + 0.2 * height, cz + 2.26 * height), V(cx, cy, cz)) == IA_OK);
    *ground = 1e30;
    for (f = 0; f < n; f++) {
        ia_fk(&cs, &clip[f], w0);
        for (j = 0; j < cs.njoints; j++)
            if (strstr(cs.j[j].name, "Foot") || strstr(cs.j[j].name, "Toe")) *ground = fmin(*ground, F(w0[j].t.y));
    }
    return height;
}

#define K_MAX 32 /* frames of test_intervals, at most */
static void test_intervals(void)
{
    size_t wb;
    int f, n, j, mode, K = 12, NI = 2;
    static ia_pose out[16];
    static ia_xform w0[INVANIM_MAX_JOINTS];
    void *work;
    double height;
    double mean[3] = {0, 0, 0}, endd[3] = {0, 0, 0}, base_mean = 0, ground, pen = 0;
    static ia_vec3 trk[2][K_MAX][INVANIM_MAX_JOINTS]; /* tracked nodes: corrected, ground */
    /* 120 frames per second taken every 4th: 30 per second, as video. */
    n = clip_load("mocap/cmu/01_01.bvh", 0, 4, K * NI + 1, "tracking real motion");
    if (n <= 0) return;
    height = clip_setup(n, &ground);
    wb = ia_track_interval_work_bytes(&cs, W, H, K + 1);
    work = malloc(wb);
    /* mode 0: corrected (default rounds); 1: plain accumulation; 2:
     * corrected with the ground plane. */
    for (mode = 0; mode < 3; mode++) {
        ia_track_interval_params ip;
        ia_track_interval_default_params(&cs, &ip);
        if (mode == 1) ip.correct = 0;
        if (mode == 2) { ip.use_ground = 1; ip.ground_y = X(ground); }
        for (cbase = 0; cbase + K < n; cbase += K) {
            ia_track_interval_report rep;
            ia_status st = ia_track_interval(&cs, &cb, &ccam, clip_frames, NULL, K + 1, &clip[cbase],
                                             &clip[cbase + K], &ip, out, work, wb, &rep);
            int k;
            CHECK_MSG(st == IA_OK, "interval at %d: %s", cbase, ia_strerror(st));
            if (st) break;
            endd[mode] += err3d(&cs, &out[K - 1], &clip[cbase + K - 1], NULL) / height;
            for (k = 0; k <= K; k++) {
                ia_fk(&cs, &out[k], w0);
                if (mode != 1)
                    for (j = 0; j < cs.njoints; j++) trk[mode / 2][cbase + k][j] = w0[j].t;
            }
            if (mode == 2)
                for (k = 1; k < K; k++) {
                    ia_fk(&cs, &out[k], w0);
                    for (j = 0; j < cs.njoints; j++)
                        if (strstr(cs.j[j].name, "Foot") || strstr(cs.j[j].name, "Toe"))
                            pen = fmax(pen, ground - F(w0[j].t.y));
                }
            for (k = 1; k < K; k++) {
                mean[mode] += err3d(&cs, &out[k], &clip[cbase + k], NULL) / height;
                if (mode == 0) {
                    ia_pose bl;
                    ia_pose_interpolate(&cs, &clip[cbase], &clip[cbase + K], ia_fix_from_ratio(k, K), &bl);
                    base_mean += err3d(&cs, &bl, &clip[cbase + k], NULL) / height;
                }
            }
            if (mode == 0)
                CHECK_MSG(err3d(&cs, &out[K], &clip[cbase + K], NULL) / height < 1e-3,
                          "the corrected interval does not end on its keyframe");
        }
    }
    mean[0] /= NI * (K - 1);
    mean[1] /= NI * (K - 1);
    mean[2] /= NI * (K - 1);
    base_mean /= NI * (K - 1);
    endd[0] /= NI;
    endd[1] /= NI;
    printf("cmu_01_01 (30 fps, keyframes every %d): mean joint error %.3f%% of height tracked and "
           "corrected, %.3f%% accumulated only, %.3f%% keyframes alone; error before the next "
           "keyframe %.3f%% corrected, %.3f%% accumulated\n",
           K, 100 * mean[0], 100 * mean[1], 100 * base_mean, 100 * endd[0], 100 * endd[1]);
    /* Measured 3.8% against 5.1% for the keyframes alone and 9.3%
     * accumulated on these 24 frames (4.7% and 9.4% before the tracker's
     * guesses came from the keyframes and the previous round; make
     * bench-track's 188-frame clip: 1.5% against 4.1%); the issue's
     * targets are reported there. */
    CHECK_MSG(mean[0] < base_mean, "tracked %.3f%% is no better than the keyframes alone %.3f%%",
              100 * mean[0], 100 * base_mean);
    CHECK_MSG(mean[0] < mean[1], "correction did not help: %.3f%% vs %.3f%%", 100 * mean[0], 100 * mean[1]);
    CHECK_MSG(endd[0] < 0.5 * endd[1], "interval-end error %.3f%% corrected vs %.3f%% accumulated",
              100 * endd[0], 100 * endd[1]);
    /* The ground plane: no foot below it by more than 1 cm (CMU units are
     * 5.644 cm; measured 0.0 here, 0.2-0.5 cm on the bench clips), and the
     * motion still better than the keyframes alone. */
    printf("with the ground plane at %.3f: mean %.3f%%, deepest foot %.3f units below it\n", ground,
           100 * mean[2], pen);
    CHECK_MSG(pen <= 1.0 / 5.644, "a foot %.3f units below the ground", pen);
    CHECK_MSG(mean[2] < base_mean, "with the ground %.3f%% is no better than the keyframes alone %.3f%%",
              100 * mean[2], 100 * base_mean);
    /* Foot sliding, the bench's rule: for every run of at least 2 frames in
     * which a foot node of the truth is in contact (within 2% of the height
     * above its own lowest, moving under 0.15 heights a second), the
     * tracked node's largest horizontal distance from its place at the
     * run's first frame, averaged over runs.  The ground pass must hold
     * those runs: measured 0.30 cm here (float build 0.29) against 1.44 cm
     * corrected without the plane (7.44 cm before the tracker's guesses
     * came from the keyframes and the previous round); 6.12 cm before the ground pass found
     * contact from each foot's own lowest height and its motion across the
     * ray, and bent the legs alone. */
    {
        double sl[2] = {0, 0}, low;
        int runs = 0, m2, a, g;
        static ia_xform tw[2][INVANIM_MAX_JOINTS];
        static unsigned char con[K_MAX][INVANIM_MAX_JOINTS];
        for (j = 0; j < cs.njoints; j++) {
            if (!strstr(cs.j[j].name, "Foot") && !strstr(cs.j[j].name, "Toe")) continue;
            low = 1e30;
            for (f = 0; f < n; f++) { ia_fk(&cs, &clip[f], tw[0]); low = fmin(low, F(tw[0][j].t.y)); }
            for (f = 0; f < n; f++) {
                int fa = f ? f - 1 : 0, fb = f + 1 < n ? f + 1 : n - 1;
                double d;
                ia_fk(&cs, &clip[fa], tw[0]);
                ia_fk(&cs, &clip[fb], tw[1]);
                d = sqrt(pow(F(tw[1][j].t.x) - F(tw[0][j].t.x), 2) + pow(F(tw[1][j].t.y) - F(tw[0][j].t.y), 2) +
                         pow(F(tw[1][j].t.z) - F(tw[0][j].t.z), 2)) / ((fb - fa) / 30.0);
                ia_fk(&cs, &clip[f], tw[0]);
                con[f][j] = F(tw[0][j].t.y) - low < 0.02 * height && d < 0.15 * height;
            }
            for (f = 0; f < n;) {
                if (!con[f][j]) { f++; continue; }
                for (a = f; f < n && con[f][j]; f++) {}
                if (f - a < 2) continue;
                for (m2 = 0; m2 < 2; m2++) {
                    double mx = 0;
                    for (g = a + 1; g < f; g++)
                        mx = fmax(mx, hypot(F(trk[m2][g][j].x) - F(trk[m2][a][j].x), F(trk[m2][g][j].z) - F(trk[m2][a][j].z)));
                    sl[m2] += mx;
                }
                runs++;
            }
        }
        if (runs) { sl[0] /= runs; sl[1] /= runs; }
        printf("foot sliding over %d contact runs: %.2f cm with the ground plane, %.2f cm corrected without it\n",
               runs, 5.644 * sl[1], 5.644 * sl[0]);
        CHECK(runs > 0);
        CHECK_MSG(5.644 * sl[1] <= 2.0, "foot sliding %.2f cm with the ground plane (target 2 cm)", 5.644 * sl[1]);
        CHECK_MSG(sl[1] < 0.6 * sl[0], "the ground plane cut sliding only from %.2f to %.2f cm", 5.644 * sl[0],
                  5.644 * sl[1]);
    }
    ORACLE("interval_mean", mean[0], 0.01);
    free(work);
}

/* ---- a foot planted through a whole interval ---- */
/* Bandai Namco's kick (30 fps), frames 180-192: the left foot stands on one
 * spot at both keyframes (its toe 0.14 cm apart there) while the right leg
 * swings up for the kick.  With the ground plane, the ground pass must hold
 * that foot in every frame between (the keyframes are what is sure): its
 * toe may stray at most 2 cm across the floor from where it stood at the
 * first keyframe.  Measured when written: 0.18 cm (float build 0.21); the
 * ground pass before it, which held only the runs the track itself showed
 * low and slow, let the toe stray 2.49 cm here. */
static void test_planted(void)
{
    size_t wb;
    int n, j, toe = -1, k;
    static ia_pose out[16];
    static ia_xform w0[INVANIM_MAX_JOINTS];
    ia_track_interval_params ip;
    ia_track_interval_report rep;
    ia_status st;
    void *work;
    double ground, x0 = 0, z0 = 0, mx = 0;
    n = clip_load("mocap/bandai/dataset-1/dataset-1_kick_normal_001.bvh", 180, 1, 13, "a planted foot");
    if (n <= 0) return;
    for (j = 0; j < cs.njoints; j++)
        if (!strcmp(cs.j[j].name, "Toes_L")) toe = j;
    CHECK(toe >= 0);
    if (toe < 0) return;
    (void)clip_setup(n, &ground);
    wb = ia_track_interval_work_bytes(&cs, W, H, n);
    work = malloc(wb);
    ia_track_interval_default_params(&cs, &ip);
    ip.use_ground = 1;
    ip.ground_y = X(ground);
    cbase = 0;
    st = ia_track_interval(&cs, &cb, &ccam, clip_frames, NULL, n, &clip[0], &clip[n - 1], &ip, out, work, wb, &rep);
    CHECK_MSG(st == IA_OK, "planted interval: %s", ia_strerror(st));
    free(work);
    if (st) return;
    for (k = 0; k < n; k++) {
        ia_fk(&cs, &out[k], w0);
        if (!k) { x0 = F(w0[toe].t.x); z0 = F(w0[toe].t.z); }
        mx = fmax(mx, hypot(F(w0[toe].t.x) - x0, F(w0[toe].t.z) - z0));
    }
    printf("bandai kick 180-192, the planted left toe with the ground plane: strays %.2f cm\n", mx);
    CHECK_MSG(mx <= 2.0, "the planted toe strays %.2f cm (at most 2)", mx);
}

/* ---- feet dragged on the floor through a whole interval ---- */
/* The synthetic body sliding along the floor 0.05 units a frame (slower
 * than contact_speed, 0.07 here) for 12 frames: the foot on the floor is
 * low and slow in every frame but 0.6 units apart at the two keyframes, so
 * the planted rule (the same place at both) does not hold it.  With the
 * ground plane the ground pass must hold it on the line between its
 * keyframes' places: within 0.02 units across the floor in every frame
 * (the truth here is that line).  Measured when written: 0.000 units;
 * 0.55 before such runs were held on the line (the run was held at the
 * first keyframe's place). */
static void test_dragged(void)
{
    enum { N = 13 };
    static ia_pose out[N];
    static ia_xform w0[INVANIM_MAX_JOINTS], wt[INVANIM_MAX_JOINTS];
    ia_track_interval_params ip;
    ia_track_interval_report rep;
    size_t wb;
    int k, j, nfeet = 0;
    void *work;
    double ground = 1e9, off = 0;
    ia_status st;
    key_body(V(30, 12, 50));
    for (k = 1; k < N; k++) {
        kpose[k] = kpose[k - 1];
        ia_pose_apply_increment(&kpose[k], 0, V(0, 0, 0), V(0.05, 0, 0));
    }
    ia_fk(&ks, &kpose[0], w0);
    for (j = 0; j < ks.njoints; j++) ground = fmin(ground, F(w0[j].t.y));
    wb = ia_track_interval_work_bytes(&ks, W, H, N);
    work = malloc(wb);
    ia_track_interval_default_params(&ks, &ip);
    ip.use_ground = 1;
    ip.ground_y = X(ground);
    st = ia_track_interval(&ks, &kb, &kcam, key_frames, NULL, N, &kpose[0], &kpose[N - 1], &ip, out, work, wb, &rep);
    free(work);
    CHECK_MSG(st == IA_OK, "dragged interval: %s", ia_strerror(st));
    if (st) return;
    /* The nodes within 0.1 units of the floor at the first keyframe (the
     * stance's straight leg's end). */
    for (j = 0; j < ks.njoints; j++) {
        ia_fk(&ks, &kpose[0], w0);
        if (F(w0[j].t.y) > ground + 0.1) continue;
        nfeet++;
        for (k = 0; k < N; k++) {
            ia_fk(&ks, &kpose[k], wt);
            ia_fk(&ks, &out[k], w0);
            off = fmax(off, hypot(F(w0[j].t.x) - F(wt[j].t.x), F(w0[j].t.z) - F(wt[j].t.z)));
        }
    }
    printf("a foot dragged 0.6 units on the floor (%d node), with the ground plane: at most %.3f units off the line "
           "between the keyframes' places (%d contacts)\n", nfeet, off, rep.contacts);
    CHECK(nfeet >= 1);
    CHECK_MSG(off <= 0.02, "a dragged foot is %.3f units off the line between the keyframes' places", off);
}

/* ---- the body's distance from the camera from the keyframes ---- */
/* CMU 01_01 at 30 fps, keyframes every 12 frames (0, 12, ..., 60); the
 * intervals 12-24, 24-36 and 36-48 tracked with their neighbours given.
 * With depth_from_keys (the default) each frame's mean node distance from
 * the eye must follow the cubic Hermite curve through the keyframes'
 * distances with Catmull-Rom slopes, here in double.  The error with and
 * without it is printed, not asserted: over these three intervals the
 * track's own distance did better when written (0.42% against 0.47%), over make
 * bench-track's five clips the keyframes' does (tests/RESULTS.md's numbers), and
 * a few intervals cannot decide which is right. */
static double mean_eye_dist(const ia_pose *p, const double eye[3])
{
    static ia_xform w[INVANIM_MAX_JOINTS];
    double sum = 0;
    int j;
    ia_fk(&cs, p, w);
    for (j = 0; j < cs.njoints; j++)
        sum += sqrt(pow(F(w[j].t.x) - eye[0], 2) + pow(F(w[j].t.y) - eye[1], 2) + pow(F(w[j].t.z) - eye[2], 2));
    return sum / cs.njoints;
}

static void test_depth_keys(void)
{
    enum { K = 12, NI = 3 };
    size_t wb;
    int n, k, mode, iv;
    static ia_pose out[2][K + 1];
    ia_track_interval_params ip;
    ia_track_interval_report rep;
    ia_xform inv;
    ia_status st = IA_OK;
    void *work;
    double height, ground, eye[3], worst = 0, err[2] = {0, 0};
    n = clip_load("mocap/cmu/01_01.bvh", 0, 4, (NI + 2) * K + 1, "the body's depth from the keyframes");
    if (n <= 0) return;
    height = clip_setup(n, &ground);
    ia_xform_inverse(&ccam.world_to_cam, &inv);
    eye[0] = F(inv.t.x); eye[1] = F(inv.t.y); eye[2] = F(inv.t.z);
    wb = ia_track_interval_work_bytes(&cs, W, H, K + 1);
    work = malloc(wb);
    for (iv = 1; iv <= NI && st == IA_OK; iv++) {
        const int a = iv * K;
        double db, d0, d1, da, m0, m1;
        for (mode = 0; mode < 2 && st == IA_OK; mode++) {
            ia_track_interval_default_params(&cs, &ip);
            CHECK(ip.depth_from_keys == 1 && !ip.key_before && !ip.key_after);
            ip.depth_from_keys = !mode;
            ip.key_before = &clip[a - K];
            ip.gap_before = K;
            ip.key_after = &clip[a + 2 * K];
            ip.gap_after = K;
            cbase = a;
            st = ia_track_interval(&cs, &cb, &ccam, clip_frames, NULL, K + 1, &clip[a], &clip[a + K], &ip,
                                   out[mode], work, wb, &rep);
            CHECK_MSG(st == IA_OK, "depth interval %d-%d: %s", a, a + K, ia_strerror(st));
            for (k = 1; k < K && st == IA_OK; k++)
                err[mode] += err3d(&cs, &out[mode][k], &clip[a + k], NULL) / height / (NI * (K - 1));
        }
        if (st) break;
        db = mean_eye_dist(&clip[a - K], eye);
        d0 = mean_eye_dist(&clip[a], eye);
        d1 = mean_eye_dist(&clip[a + K], eye);
        da = mean_eye_dist(&clip[a + 2 * K], eye);
        m0 = (d1 - db) / (2 * K) * K;
        m1 = (da - d0) / (2 * K) * K;
        for (k = 1; k < K; k++) {
            double u = (double)k / K, want;
            want = (2 * u * u * u - 3 * u * u + 1) * d0 + (u * u * u - 2 * u * u + u) * m0 +
                   (-2 * u * u * u + 3 * u * u) * d1 + (u * u * u - u * u) * m1;
            worst = fmax(worst, fabs(mean_eye_dist(&out[0][k], eye) - want) / height);
        }
    }
    free(work);
    if (st) return;
    printf("cmu_01_01 frames 12-48: the body's distance from the eye off the keyframes' cubic by at most "
           "%.4f%% of the height; mean error %.3f%% with it, %.3f%% with the track's own\n",
           100 * worst, 100 * err[0], 100 * err[1]);
    CHECK_MSG(worst <= 1e-3, "the body's distance is %.4f%% of the height off the keyframes' cubic", 100 * worst);
}

int main(void)
{
    TEST_BEGIN("test_track");
    (void)FIXB;
    test_known_motion();
    test_out_of_image();
    test_key_motion();
    test_intervals();
    test_planted();
    test_dragged();
    test_depth_keys();
    return TEST_END();
}
