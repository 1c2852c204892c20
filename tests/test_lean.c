/*
 * tests/test_lean.c - the lean sparse LK path for small boards (core
 * section 18): ia_pyramid_u8_build, ia_lk_track_u8 and ia_watch on lean
 * pyramids.
 *
 * Truths:
 *   - pyramid levels: ia_pyramid_build's levels of the same image (every
 *     pixel equal), on sizes odd and even, small and large, a view with a
 *     stride wider than its width;
 *   - the tracker: ia_lk_track on full pyramids of the same two images,
 *     the same points (a grid reaching the image edges and beyond, so the
 *     reflected and zero-derivative borders are exercised): statuses,
 *     positions and errors must agree EXACTLY (tolerance 0; the lean path
 *     feeds the same integer kernels the same numbers), for translations
 *     and rotations of an analytic texture, weighted and uniform windows,
 *     with and without initial guesses;
 *   - the motion: for the translations, the closed-form endpoint (median
 *     endpoint error of the interior points under 0.05 px); the float
 *     build's positions (the oracle, 0.01 px);
 *   - ia_watch: the default (fast) path on the same clip: every frame's
 *     descriptor, energy and tracked count, and every event, equal, for
 *     IA_WATCH_LEAN (one frame buffer reused for every frame) and
 *     IA_WATCH_LEAN_KEEP; on a synthetic clip always, and on a CMU clip
 *     rendered textured with noise at 160 x 120 when ../shared/data is
 *     present; the work area sizes against the closed forms.
 */
#include "test.h"

#include <stdint.h>

#define PI 3.14159265358979323846

static uint32_t rng_s = 12345u;
static uint32_t rng_u32(void)
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 17;
    rng_s ^= rng_s << 5;
    return rng_s;
}
static double rng_unit(void) { return (rng_u32() >> 8) * (1.0 / 16777216.0); }

#define TEX_N 24
typedef struct texture { double kx[TEX_N], ky[TEX_N], ph[TEX_N], amp; } texture;

static void tex_init(texture *t, uint32_t seed)
{
    int i;
    rng_s = seed;
    for (i = 0; i < TEX_N; i++) {
        double lambda = 5.0 * pow(12.0, rng_unit()), dir = 2 * PI * rng_unit(), k = 2 * PI / lambda;
        t->kx[i] = k * cos(dir);
        t->ky[i] = k * sin(dir);
        t->ph[i] = 2 * PI * rng_unit();
    }
    t->amp = 35.0 / sqrt(TEX_N / 2.0);
}

static double tex_eval(const texture *t, double u, double v)
{
    double s = 128;
    int i;
    for (i = 0; i < TEX_N; i++) s += t->amp * sin(t->kx[i] * u + t->ky[i] * v + t->ph[i]);
    return s;
}

static uint8_t to_u8(double v)
{
    double r = floor(v + 0.5);
    return (uint8_t)(r < 0 ? 0 : r > 255 ? 255 : r);
}

/* Pixel q shows texture point R^-1 (q - c - t) + c: the texture moved by
 * rotation deg about the centre c, then translation t. */
static void render(const texture *t, double tx, double ty, double deg, uint8_t *img, int w, int h, int stride)
{
    double th = deg * PI / 180, cs = cos(th), sn = sin(th), cx = (w - 1) * 0.5, cy = (h - 1) * 0.5;
    int x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double dx = x - cx - tx, dy = y - cy - ty;
            img[y * stride + x] = to_u8(tex_eval(t, cs * dx + sn * dy + cx, -sn * dx + cs * dy + cy));
        }
}

static void motion_truth(double tx, double ty, double deg, int w, int h, double x, double y, double *qx, double *qy)
{
    double th = deg * PI / 180, cx = (w - 1) * 0.5, cy = (h - 1) * 0.5;
    *qx = cos(th) * (x - cx) - sin(th) * (y - cy) + cx + tx;
    *qy = sin(th) * (x - cx) + cos(th) * (y - cy) + cy + ty;
}

static double fixd(ia_fix v) { return ia_fix_to_double(v); }

/* ---------------------------------------------------------------------
 * Pyramid levels
 * ------------------------------------------------------------------- */
static uint8_t pyr_mem[2][4 << 20];
static uint8_t lean_mem[2][1 << 20];

static void test_levels(void)
{
    static const int sizes[][2] = {{160, 120}, {80, 120}, {37, 23}, {21, 40}, {301, 199}, {64, 64}};
    static uint8_t img[320 * 240];
    texture t;
    size_t k;
    tex_init(&t, 7);
    for (k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        int w = sizes[k][0], h = sizes[k][1], stride = w + 13, l, x, y, bad = 0;
        ia_image src = {img, w, h, stride};
        ia_pyramid full;
        ia_pyramid_u8 lean;
        render(&t, 0, 0, 0, img, w, h, stride);
        CHECK_EQ_INT(ia_pyramid_build(&full, &src, 4, 9, 0, pyr_mem[0], sizeof pyr_mem[0]), IA_OK);
        CHECK_EQ_INT(ia_pyramid_u8_build(&lean, &src, 4, 9, lean_mem[0], sizeof lean_mem[0]), IA_OK);
        CHECK_EQ_INT(lean.levels, full.levels);
        CHECK(lean.img[0].data == img); /* level 0 is the caller's image */
        for (l = 0; l < full.levels && l < lean.levels; l++) {
            CHECK_EQ_INT(lean.img[l].width, full.img[l].width);
            CHECK_EQ_INT(lean.img[l].height, full.img[l].height);
            for (y = 0; y < full.img[l].height; y++)
                for (x = 0; x < full.img[l].width; x++)
                    bad += lean.img[l].data[y * lean.img[l].stride + x] !=
                           full.img[l].data[y * full.img[l].stride + x];
        }
        CHECK_MSG(bad == 0, "%dx%d: %d level pixels differ from ia_pyramid_build's", w, h, bad);
        {
            /* the size: sum of the coarser levels' pixels */
            size_t want = 0;
            for (l = 1; l < lean.levels; l++) want += (size_t)lean.img[l].width * (size_t)lean.img[l].height;
            CHECK_EQ_INT(ia_pyramid_u8_bytes(w, h, 4, 9), want);
            if (want)
                CHECK_EQ_INT(ia_pyramid_u8_build(&lean, &src, 4, 9, lean_mem[0], want - 1), IA_ERR_NOMEM);
        }
    }
    /* 160 x 120, 3 levels: 80 x 60 + 40 x 30 */
    CHECK_EQ_INT(ia_pyramid_u8_bytes(160, 120, 3, 9), 80 * 60 + 40 * 30);
    CHECK_EQ_INT(ia_pyramid_u8_bytes(160, 120, 1, 9), 0);
    {
        ia_image src = {img, 40, 40, 40};
        ia_pyramid_u8 lean;
        CHECK_EQ_INT(ia_pyramid_u8_build(&lean, &src, 1, 9, NULL, 0), IA_OK);
        CHECK_EQ_INT(lean.levels, 1);
        CHECK_EQ_INT(ia_pyramid_u8_build(&lean, &src, 2, 8, lean_mem[0], 1000), IA_ERR_ARG);
        CHECK_EQ_INT(ia_pyramid_u8_build(&lean, &src, 0, 9, lean_mem[0], 1000), IA_ERR_ARG);
        src.stride = 39;
        CHECK_EQ_INT(ia_pyramid_u8_build(&lean, &src, 2, 9, lean_mem[0], 1000), IA_ERR_ARG);
        src.stride = 40;
        src.data = NULL;
        CHECK_EQ_INT(ia_pyramid_u8_build(&lean, &src, 2, 9, lean_mem[0], 1000), IA_ERR_ARG);
    }
}

/* ---------------------------------------------------------------------
 * The tracker against ia_lk_track
 * ------------------------------------------------------------------- */
#define LW 160
#define LH 120
#define NPT 221 /* a 17 x 13 grid from -4 to w + 3 */

static uint8_t fa[LH * LW], fb[LH * LW];

static void test_track_case(const char *name, double tx, double ty, double deg, int win, int levels,
                            unsigned flags)
{
    ia_image ia = {fa, LW, LH, LW}, ib = {fb, LW, LH, LW};
    ia_pyramid pa, pb;
    ia_pyramid_u8 la, lb;
    ia_lk_params p;
    ia_point pts[NPT], q_full[NPT], q_lean[NPT];
    uint8_t st_full[NPT], st_lean[NPT];
    ia_fix e_full[NPT], e_lean[NPT];
    double ee[NPT];
    int i, n = 0, same_st = 0, same_pos = 0, same_err = 0, tracked = 0, ne = 0, x, y;
    texture t;
    char key[96];
    tex_init(&t, 11);
    render(&t, 0, 0, 0, fa, LW, LH, LW);
    render(&t, tx, ty, deg, fb, LW, LH, LW);
    for (y = 0; y < 13; y++)
        for (x = 0; x < 17; x++) {
            pts[n].x = ia_fix_from_double(-4.0 + x * (LW + 7) / 16.0 + 0.37);
            pts[n].y = ia_fix_from_double(-4.0 + y * (LH + 7) / 12.0 + 0.61);
            n++;
        }
    ia_lk_default_params(&p);
    p.win = win;
    p.max_level = levels - 1;
    p.flags = flags;
    for (i = 0; i < n; i++) {
        /* a guess off by about a pixel from the truth, for USE_INITIAL */
        double qx, qy;
        motion_truth(tx, ty, deg, LW, LH, fixd(pts[i].x), fixd(pts[i].y), &qx, &qy);
        q_full[i].x = q_lean[i].x = ia_fix_from_double(qx + 0.8);
        q_full[i].y = q_lean[i].y = ia_fix_from_double(qy - 0.6);
    }
    CHECK_EQ_INT(ia_pyramid_build(&pa, &ia, levels, win, IA_PYR_DERIVS, pyr_mem[0], sizeof pyr_mem[0]), IA_OK);
    CHECK_EQ_INT(ia_pyramid_build(&pb, &ib, levels, win, 0, pyr_mem[1], sizeof pyr_mem[1]), IA_OK);
    CHECK_EQ_INT(ia_pyramid_u8_build(&la, &ia, levels, win, lean_mem[0], sizeof lean_mem[0]), IA_OK);
    CHECK_EQ_INT(ia_pyramid_u8_build(&lb, &ib, levels, win, lean_mem[1], sizeof lean_mem[1]), IA_OK);
    CHECK_EQ_INT(ia_lk_track(&pa, &pb, pts, q_full, st_full, e_full, n, &p), IA_OK);
    CHECK_EQ_INT(ia_lk_track_u8(&la, &lb, pts, q_lean, st_lean, e_lean, n, &p), IA_OK);
    for (i = 0; i < n; i++) {
        same_st += st_full[i] == st_lean[i];
        same_pos += q_full[i].x == q_lean[i].x && q_full[i].y == q_lean[i].y;
        same_err += e_full[i] == e_lean[i];
        if (st_lean[i]) {
            double qx, qy, px = fixd(pts[i].x), py = fixd(pts[i].y);
            tracked++;
            motion_truth(tx, ty, deg, LW, LH, px, py, &qx, &qy);
            /* interior: the texture is rendered there in both frames */
            if (px > 12 && px < LW - 13 && py > 12 && py < LH - 13 && qx > 12 && qx < LW - 13 && qy > 12 &&
                qy < LH - 13) {
                ee[ne++] = hypot(fixd(q_lean[i].x) - qx, fixd(q_lean[i].y) - qy);
                /* the float build (the oracle) on the interior points,
                 * which both builds track; at the edges a point one build
                 * barely keeps the other may lose */
                snprintf(key, sizeof key, "%s_%d_x", name, i);
                ORACLE(key, fixd(q_lean[i].x), 0.01);
                snprintf(key, sizeof key, "%s_%d_y", name, i);
                ORACLE(key, fixd(q_lean[i].y), 0.01);
            }
        }
    }
    CHECK_MSG(same_st == n && same_pos == n && same_err == n,
              "%s: of %d points, status %d, position %d, error %d equal to ia_lk_track's", name, n, same_st,
              same_pos, same_err);
    CHECK_MSG(tracked > n / 2, "%s: %d of %d tracked", name, tracked, n);
    if (deg == 0 && !(flags & IA_LK_USE_INITIAL)) {
        /* median endpoint error of the interior points against the truth */
        int a, b;
        for (a = 1; a < ne; a++)
            for (b = a; b > 0 && ee[b - 1] > ee[b]; b--) { double s = ee[b]; ee[b] = ee[b - 1]; ee[b - 1] = s; }
        CHECK_MSG(ne > 50 && ee[ne / 2] < 0.05, "%s: %d interior points, median endpoint error %.4f px", name, ne,
                  ne ? ee[ne / 2] : -1.0);
    }
}

static void test_track(void)
{
    test_track_case("t_small", 0.3, -0.7, 0, 9, 3, 0);
    test_track_case("t_big", 5.6, 3.3, 0, 9, 3, 0);
    test_track_case("t_w21", -2.25, 1.5, 0, 21, 4, 0);
    test_track_case("t_uniform", 1.7, -2.4, 0, 11, 3, IA_LK_UNIFORM);
    test_track_case("rot3", 0.5, 0.2, 3, 9, 3, 0);
    test_track_case("rot8", -1.0, 2.0, 8, 15, 3, 0);
    test_track_case("guess", 3.1, -1.9, 4, 9, 2, IA_LK_USE_INITIAL);
    test_track_case("w3", 0.4, 0.3, 0, 3, 1, 0);
    {
        /* argument errors: level sizes must match, the window be odd */
        ia_image ia = {fa, LW, LH, LW}, ib = {fb, LW - 2, LH, LW};
        ia_pyramid_u8 la, lb;
        ia_lk_params p;
        ia_point q[1] = {{0, 0}}, r[1];
        uint8_t st[1];
        ia_lk_default_params(&p);
        p.win = 9;
        p.max_level = 2;
        ia_pyramid_u8_build(&la, &ia, 3, 9, lean_mem[0], sizeof lean_mem[0]);
        ia_pyramid_u8_build(&lb, &ib, 3, 9, lean_mem[1], sizeof lean_mem[1]);
        CHECK_EQ_INT(ia_lk_track_u8(&la, &lb, q, r, st, NULL, 1, &p), IA_ERR_ARG);
        CHECK_EQ_INT(ia_lk_track_u8(&la, &la, q, r, st, NULL, 1, &p), IA_OK);
        p.win = 10;
        CHECK_EQ_INT(ia_lk_track_u8(&la, &la, q, r, st, NULL, 1, &p), IA_ERR_ARG);
        p.win = 9;
        CHECK_EQ_INT(ia_lk_track_u8(&la, &la, NULL, r, st, NULL, 1, &p), IA_ERR_ARG);
        CHECK_EQ_INT(ia_lk_track_u8(NULL, &la, q, r, st, NULL, 1, &p), IA_ERR_ARG);
    }
}

/* ---------------------------------------------------------------------
 * ia_watch: lean against the fast path
 * ------------------------------------------------------------------- */
#define MAXF 400
static uint8_t clip[MAXF][LH * LW];
static uint8_t reuse[LH * LW];
static unsigned char wmem[3][1 << 20];
static ia_watch watch[3];

/* Runs the three watchers over nf frames; returns the events seen. */
static int compare_watch(const char *name, int nf, int rx, int ry, int rw, int rh)
{
    ia_flow_params fp[3];
    int k, f, diff_frames = 0, diff_events = 0, events = 0, moving = 0;
    size_t bytes[3];
    for (k = 0; k < 3; k++) {
        ia_flow_default_params(&fp[k]);
        fp[k].lean = k == 0 ? 0 : k == 1 ? IA_WATCH_LEAN : IA_WATCH_LEAN_KEEP;
        bytes[k] = ia_watch_work_bytes(rw, rh, &fp[k]);
        CHECK_EQ_INT(ia_watch_init(&watch[k], &fp[k], NULL, LW, LH, rx, ry, rw, rh, wmem[k], bytes[k]), IA_OK);
    }
    {
        /* the closed forms: two coarser-level sets (and one region copy) */
        size_t lv = (ia_pyramid_u8_bytes(rw, rh, fp[0].levels, fp[0].win) + 15) & ~(size_t)15;
        CHECK_MSG(bytes[2] >= 2 * lv && bytes[2] <= 2 * lv + 512, "%s: KEEP work %zu, levels 2 x %zu", name,
                  bytes[2], lv);
        CHECK_EQ_INT(bytes[1], bytes[2] + (size_t)rw * rh);
        CHECK(bytes[0] >= 2 * ia_pyramid_bytes(rw, rh, fp[0].levels, fp[0].win, IA_PYR_DERIVS));
        CHECK_EQ_INT(ia_watch_init(&watch[2], &fp[2], NULL, LW, LH, rx, ry, rw, rh, wmem[2], bytes[2] - 1),
                     IA_ERR_NOMEM);
        CHECK_EQ_INT(ia_watch_init(&watch[2], &fp[2], NULL, LW, LH, rx, ry, rw, rh, wmem[2], bytes[2]), IA_OK);
        fprintf(stderr, "%s: work bytes: fast %zu, lean %zu, lean keep %zu\n", name, bytes[0], bytes[1], bytes[2]);
    }
    for (f = 0; f <= nf; f++) {
        ia_watch_event ev[3];
        ia_image im = {clip[f], LW, LH, LW}, ir = {reuse, LW, LH, LW};
        int same;
        if (f < nf) {
            /* IA_WATCH_LEAN reads one buffer overwritten every frame */
            memcpy(reuse, clip[f], sizeof reuse);
            CHECK_EQ_INT(ia_watch_frame(&watch[0], &im, &ev[0]), IA_OK);
            CHECK_EQ_INT(ia_watch_frame(&watch[1], &ir, &ev[1]), IA_OK);
            CHECK_EQ_INT(ia_watch_frame(&watch[2], &im, &ev[2]), IA_OK);
            memset(reuse, 0x55, sizeof reuse); /* scribble: the copy must not need it */
        } else {
            for (k = 0; k < 3; k++) ia_watch_flush(&watch[k], &ev[k]);
        }
        same = 1;
        for (k = 1; k < 3; k++) {
            if (watch[k].energy != watch[0].energy || watch[k].tracked != watch[0].tracked ||
                memcmp(watch[k].desc, watch[0].desc, sizeof watch[0].desc))
                same = 0;
            if (ev[k].kind != ev[0].kind || ev[k].start != ev[0].start || ev[k].end != ev[0].end ||
                ev[k].frame != ev[0].frame)
                diff_events++;
        }
        diff_frames += !same;
        moving += watch[0].energy > fp[0].on;
        if (ev[0].kind != IA_WATCH_NONE) {
            events++;
            fprintf(stderr, "%s: segment %d..%d (frame %d)\n", name, ev[0].start, ev[0].end, ev[0].frame);
        }
    }
    CHECK_MSG(diff_frames == 0, "%s: %d of %d frames differ (descriptor, energy or tracked)", name, diff_frames, nf);
    CHECK_MSG(diff_events == 0, "%s: %d events differ", name, diff_events);
    CHECK_MSG(moving > 5, "%s: %d moving frames (the clip must move)", name, moving);
    return events;
}

/* A textured square moving right, pausing, moving down, over a still
 * textured background, with noise: two segments. */
static int synthetic_clip(void)
{
    texture bg, fg;
    int f, x, y, nf = 60;
    tex_init(&bg, 21);
    tex_init(&fg, 22);
    rng_s = 99;
    for (f = 0; f < nf; f++) {
        double ox, oy;
        if (f < 10) { ox = 40; oy = 30; }
        else if (f < 25) { ox = 40 + (f - 10) * 2.0; oy = 30; }
        else if (f < 40) { ox = 70; oy = 30; }
        else if (f < 52) { ox = 70; oy = 30 + (f - 40) * 1.5; }
        else { ox = 70; oy = 48; }
        for (y = 0; y < LH; y++)
            for (x = 0; x < LW; x++) {
                double v = (x >= ox && x < ox + 40 && y >= oy && y < oy + 40) ? tex_eval(&fg, x - ox, y - oy)
                                                                               : tex_eval(&bg, x, y);
                v += 4.0 * (rng_unit() - 0.5);
                clip[f][y * LW + x] = to_u8(v);
            }
    }
    return nf;
}

/* CMU 131_01 (start, walk, stop) rendered textured at 160 x 120, every
 * 4th frame (30 fps), seen from the side, with noise. */
static int cmu_clip(void)
{
    static ia_skeleton s;
    static ia_body_shape b;
    static ia_xform world[INVANIM_MAX_JOINTS];
    static ia_fix values[6 * INVANIM_MAX_JOINTS];
    static int32_t zb[LW * LH];
    ia_pose pose;
    ia_camera cam;
    ia_bvh_reader r;
    ia_bvh_error err;
    size_t len = 0, at;
    int line, f = 0, row = 0, i;
    char path[600];
    const char *dir = ia_t_data_dir();
    char *text;
    if (!dir) return 0;
    snprintf(path, sizeof path, "%s/mocap/cmu/131_01.bvh", dir);
    text = ia_t_slurp(path, &len);
    if (!text) return 0;
    if (ia_bvh_parse(text, len, &s, &at, &line, &err) != IA_OK) { free(text); return 0; }
    ia_body_shape_default(&s, &b);
    ia_camera_look_at(&cam, IA_FIX(150), IA_FIX(80), IA_FIX(60), LW, LH, ia_vec3_make(IA_FIX(110), IA_FIX(18), IA_FIX(-10)),
                      ia_vec3_make(IA_FIX(0), IA_FIX(15), IA_FIX(-10)));
    ia_bvh_reader_init(&r, text, len, at, line);
    rng_s = 5;
    while (f < MAXF - 1 && ia_bvh_next_frame(&r, &s, values, &err) == IA_OK) {
        ia_image im = {clip[f], LW, LH, LW};
        if (row++ % 4) continue;
        ia_pose_from_channels(&s, values, &pose);
        ia_fk(&s, &pose, world);
        ia_render_clear(&im, 64, zb);
        ia_render_body(&s, &b, world, &cam, IA_RENDER_TEXTURED, &im, zb);
        for (i = 0; i < LW * LH; i++) clip[f][i] = to_u8(clip[f][i] + 6.0 * (rng_unit() - 0.5));
        f++;
    }
    free(text);
    return f;
}

static void test_watch(void)
{
    int nf = synthetic_clip(), ev;
    ev = compare_watch("synthetic", nf, 0, 0, LW, LH);
    CHECK_MSG(ev == 2, "synthetic: %d segments, want 2", ev);
    compare_watch("synthetic_roi", nf, 30, 10, 90, 100);
    nf = cmu_clip();
    if (nf < 50) {
        SKIP("../shared/data/mocap/cmu/131_01.bvh not available: the rendered clip");
        return;
    }
    ev = compare_watch("cmu_131_01", nf, 0, 0, LW, LH);
    CHECK_MSG(ev >= 1, "cmu_131_01: %d segments", ev);
}

int main(void)
{
    TEST_BEGIN("test_lean");
    test_levels();
    test_track();
    test_watch();
    return TEST_END();
}
