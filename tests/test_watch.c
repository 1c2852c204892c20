/*
 * tests/test_watch.c - core section 17: flow descriptors, action spotting
 * (ia_watch) and flow models.
 *
 * Truth: frames are sampled from a smooth texture formula moved by known
 * offsets, so each frame's true motion is known exactly; a descriptor cell
 * is its points' mean displacement over the region's height, the energy
 * the fastest quarter's mean speed.  Actions are motion paths whose start,
 * end and class are known by construction; the recogniser must name them
 * hold frames after they end, reject a path of another shape and of the
 * same shape but a third the size (the magnitude channels), and keep
 * constant memory over a long quiet stream.  The float build is the oracle
 * of the fixed one.  Flow models round-trip through their text.  Section
 * 25, the size band: sizes, shape-only scores and the band against
 * classes built to differ in size alone.
 */
#include "test.h"

#define W 160
#define H 120

static double tex(double x, double y)
{
    static const double k[8][3] = {{0.31, 0.17, 0.4}, {-0.22, 0.29, 1.3}, {0.41, -0.13, 2.1}, {0.07, 0.45, 0.2},
                                   {-0.38, -0.21, 2.9}, {0.19, 0.36, 1.7}, {0.52, 0.05, 0.9}, {-0.11, -0.49, 2.4}};
    double v = 128;
    int i;
    for (i = 0; i < 8; i++) v += 14 * sin(k[i][0] * x + k[i][1] * y + k[i][2]);
    return v;
}

/* The frame of the texture moved by (ox, oy). */
static void frame_at(uint8_t *img, double ox, double oy)
{
    int x, y;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            double v = tex(x - ox, y - oy);
            img[y * W + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v + 0.5);
        }
}

static uint8_t img[W * H];
static unsigned char work[1 << 20];
static ia_watch wt;

static void test_descriptor(void)
{
    ia_flow_params p;
    ia_image im;
    ia_watch_event ev;
    int c, f;
    static const double mv[4][2] = {{1.0, 0.0}, {0.0, -1.5}, {2.25, 1.75}, {-0.6, 0.3}};
    ia_flow_default_params(&p);
    CHECK(ia_watch_work_bytes(W, H, &p) <= sizeof work);
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
    CHECK_EQ_INT(wt.dim, 18);
    CHECK_EQ_INT(wt.npts, 80);
    im.data = img; im.width = W; im.height = H; im.stride = W;
    frame_at(img, 0, 0);
    CHECK_EQ_INT(ia_watch_frame(&wt, &im, &ev), IA_OK);
    CHECK(wt.energy == 0);
    for (f = 0; f < 4; f++) {
        double ox = 0, oy = 0, sp = sqrt(mv[f][0] * mv[f][0] + mv[f][1] * mv[f][1]);
        int k;
        for (k = 0; k <= f; k++) { ox += mv[k][0]; oy += mv[k][1]; }
        frame_at(img, ox, oy);
        CHECK_EQ_INT(ia_watch_frame(&wt, &im, &ev), IA_OK);
        CHECK(wt.tracked >= 72); /* points near the edges may lose the texture */
        for (c = 0; c < 9; c++) {
            CHECK_NEAR(ia_fix_to_double(wt.desc[2 * c]), mv[f][0] / H, 0.05 / H);
            CHECK_NEAR(ia_fix_to_double(wt.desc[2 * c + 1]), mv[f][1] / H, 0.05 / H);
            ORACLE("watch.desc", ia_fix_to_double(wt.desc[2 * c]) * H, 0.01);
            ORACLE("watch.desc", ia_fix_to_double(wt.desc[2 * c + 1]) * H, 0.01);
        }
        CHECK_NEAR(ia_fix_to_double(wt.energy), sp / H, 0.05 / H);
        ORACLE("watch.energy", ia_fix_to_double(wt.energy) * H, 0.01);
    }
    /* a region: the grid lives in it, the descriptor the same motion */
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 30, 20, 90, 80, work, sizeof work), IA_OK);
    frame_at(img, 0, 0);
    CHECK_EQ_INT(ia_watch_frame(&wt, &im, &ev), IA_OK);
    frame_at(img, 1.5, -0.5);
    CHECK_EQ_INT(ia_watch_frame(&wt, &im, &ev), IA_OK);
    CHECK_NEAR(ia_fix_to_double(wt.desc[0]), 1.5 / 80, 0.03 / 80);
    CHECK_NEAR(ia_fix_to_double(wt.desc[1]), -0.5 / 80, 0.03 / 80);
    /* bad arguments */
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 150, 0, 20, 20, work, sizeof work), IA_ERR_ARG);
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 8, 8, work, sizeof work), IA_ERR_ARG);
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 0, 0, work, 1000), IA_ERR_NOMEM);
    p.cells_x = 5; p.cells_y = 4; /* 20 cells > INVANIM_WATCH_MAX_CELLS (16) */
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 0, 0, work, sizeof work), IA_ERR_ARG);
    ia_flow_default_params(&p);
    p.off = p.on + 1;
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 0, 0, work, sizeof work), IA_ERR_ARG);
    ia_flow_default_params(&p);
    CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
    im.width = W - 2;
    CHECK_EQ_INT(ia_watch_frame(&wt, &im, &ev), IA_ERR_ARG);
}

/* The frame of an action's state: shape 0 the texture moved right by a
 * pixels, 1 zoomed about the centre by 1 + a / 80, 2 turned about the
 * centre by a / 60 radians (so the cells move differently). */
static void frame_warp(uint8_t *im, int shape, double a)
{
    double c = cos(a / 60), s = sin(a / 60), z = 1 + a / 80;
    int x, y;
    if (shape == 0) { frame_at(im, a, 0); return; }
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            double u = x - W / 2.0, v = y - H / 2.0, px, py, val;
            if (shape == 1) { px = u / z; py = v / z; }
            else { px = c * u + s * v; py = -s * u + c * v; }
            val = tex(px + W / 2.0, py + H / 2.0);
            im[y * W + x] = (uint8_t)(val < 0 ? 0 : val > 255 ? 255 : val + 0.5);
        }
}

/* A take: `rest` still frames, then an action of the shape (out and back,
 * a sine arch of amplitude amp) over n frames, then `after` still frames.
 * Feeds each frame; returns the events seen in evs[] (at most 8), and the
 * first and last frames that moved. */

static int take(int shape, double amp, int n, int rest, int after, ia_watch_event *evs, int *first_moving,
                int *last_moving)
{
    ia_image im;
    ia_watch_event ev;
    int f, k = 0, total = rest + n + after;
    double prev = 0;
    im.data = img; im.width = W; im.height = H; im.stride = W;
    *first_moving = -1;
    for (f = 0; f < total; f++) {
        double a = 0;
        if (f >= rest && f < rest + n) a = amp * sin((f - rest + 1.0) / n * 3.14159265358979);
        if (fabs(a - prev) > 1e-9) {
            if (*first_moving < 0) *first_moving = wt.frame;
            *last_moving = wt.frame;
        }
        prev = a;
        frame_warp(img, shape, a);
        if (ia_watch_frame(&wt, &im, &ev) != IA_OK) return -1;
        if (ev.kind != IA_WATCH_NONE && k < 8) evs[k++] = ev;
    }
    return k;
}

static ia_rec_model model;
static ia_rec_traj tr;

static void test_spotting(void)
{
    ia_flow_params p;
    ia_watch_event ev[8];
    static ia_fix rows[3][4][INVANIM_WATCH_MAX_FRAMES * IA_WATCH_MAX_DESC];
    static int nrows[3][4];
    static ia_fix all[12 * INVANIM_WATCH_MAX_FRAMES * IA_WATCH_MAX_DESC];
    static unsigned char klwork[IA_KL_WORK_BYTES(18)];
    ia_match_params mp;
    int s, t, k, fm, lm, total = 0, i, j, n;
    ia_flow_default_params(&p);
    /* learning: each take one segment, ending max_rest quiet frames after
     * the motion, its start and end the true first and last moving frames */
    for (s = 0; s < 3; s++)
        for (t = 0; t < 4; t++) {
            const ia_fix *path;
            int stride;
            CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
            k = take(s, 6.0 + t, 24 + 3 * t, 5, 20, ev, &fm, &lm);
            CHECK_EQ_INT(k, 1);
            if (k != 1) continue;
            CHECK_EQ_INT(ev[0].kind, IA_WATCH_SEGMENT);
            CHECK(abs(ev[0].start - fm) <= 1);
            CHECK(abs(ev[0].end - lm) <= 1);
            CHECK_EQ_INT(ev[0].frame, ev[0].end + p.max_rest);
            path = ia_watch_path(&wt, &n, &stride);
            CHECK(n >= ev[0].end - ev[0].start + 1);
            /* the path ends where the action ends: back at the start (within
             * the tracking error summed over the frames) */
            for (i = 0; i < wt.dim; i++) CHECK_NEAR(ia_fix_to_double(path[(size_t)(n - 1) * stride + i]) * H, 0, 1.0);
            nrows[s][t] = n;
            for (j = 0; j < n; j++)
                for (i = 0; i < wt.dim; i++) {
                    rows[s][t][j * wt.dim + i] = path[(size_t)j * stride + i];
                    all[(size_t)(total + j) * wt.dim + i] = path[(size_t)j * stride + i];
                }
            total += n;
        }
    /* a flow model on two KL axes plus the magnitude channels */
    ia_match_default_params(&mp);
    mp.shape = 2;
    ia_rec_model_init(&model, IA_REC_FLOW, 4, &mp);
    model.flow = p;
    CHECK_EQ_INT(ia_kl_train(all, total, 18, 2, &model.kl, klwork, sizeof klwork), IA_OK);
    model.flow.magnitude = ia_fix_div(IA_FIX_ONE, ia_fix_sqrt(model.kl.var[0]));
    {
        static const char *names[3] = {"slide", "zoom", "turn"};
        for (s = 0; s < 3; s++) CHECK_EQ_INT(ia_rec_class(&model, names[s]), s);
    }
    for (s = 0; s < 3; s++)
        for (t = 0; t < 4; t++) {
            static ia_fix y[INVANIM_WATCH_MAX_FRAMES * 4];
            for (j = 0; j < nrows[s][t]; j++) {
                ia_kl_project(&model.kl, &rows[s][t][j * 18], 2, &y[j * 4]);
                y[j * 4 + 2] = ia_fix_mul(y[j * 4], model.flow.magnitude);
                y[j * 4 + 3] = ia_fix_mul(y[j * 4 + 1], model.flow.magnitude);
            }
            CHECK_EQ_INT(ia_rec_prepare(y, nrows[s][t], 4, &mp, &tr), IA_OK);
            CHECK_EQ_INT(ia_rec_add_template(&model, s, &tr), IA_OK);
        }
    ia_rec_compute_spreads(&model);
    model.reject_relative = 1;
    model.reject = IA_FIX(6.0);
    /* watching: each new take (sizes and durations between the training
     * ones) named hold frames after its last moving frame */
    for (s = 0; s < 3; s++) {
        CHECK_EQ_INT(ia_watch_init(&wt, NULL, &model, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
        k = take(s, 7.5, 29, 4, 6, ev, &fm, &lm);
        CHECK_EQ_INT(k, 1);
        if (k < 1) continue;
        CHECK_EQ_INT(ev[0].kind, IA_WATCH_ACTION);
        CHECK_EQ_INT(ev[0].rec.cls, s);
        CHECK(abs(ev[0].end - lm) <= 1);
        CHECK_EQ_INT(ev[0].frame - ev[0].end, p.hold);
        ORACLE("watch.score", ia_fix_to_double(ev[0].rec.score), 0.02);
        {
            ia_cand cand[4];
            int nc = ia_watch_candidates(&wt, &ev[0], cand, 4), best = 0;
            CHECK(nc >= 1);
            for (i = 1; i < nc; i++)
                if (ia_prob_cmp(cand[i].like, cand[best].like) > 0) best = i;
            CHECK(nc >= 1 && !strcmp(cand[best].sym, model.label[s]));
        }
    }
    /* the same shape a third the size: not the action (magnitude channels) */
    CHECK_EQ_INT(ia_watch_init(&wt, NULL, &model, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
    k = take(0, 2.5, 29, 4, 20, ev, &fm, &lm);
    CHECK_EQ_INT(k, 0);
    /* two actions back to back with a short rest: both, in order */
    CHECK_EQ_INT(ia_watch_init(&wt, NULL, &model, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
    k = take(1, 8.0, 27, 3, 4, ev, &fm, &lm);
    k += take(2, 8.0, 30, 0, 5, ev + k, &fm, &lm);
    CHECK_EQ_INT(k, 2);
    if (k == 2) {
        CHECK_EQ_INT(ev[0].rec.cls, 1);
        CHECK_EQ_INT(ev[1].rec.cls, 2);
    }
    /* a long quiet stream: no event, nothing kept open */
    {
        ia_image im;
        ia_watch_event e;
        int quiet_events = 0;
        im.data = img; im.width = W; im.height = H; im.stride = W;
        frame_at(img, 0, 0);
        for (i = 0; i < 400; i++) {
            CHECK(ia_watch_frame(&wt, &im, &e) == IA_OK);
            quiet_events += e.kind != IA_WATCH_NONE;
        }
        CHECK_EQ_INT(quiet_events, 0);
        CHECK_EQ_INT(wt.active, 0);
        CHECK_EQ_INT(ia_watch_flush(&wt, &e), IA_OK);
        CHECK_EQ_INT(e.kind, IA_WATCH_NONE);
    }
    /* a model of another descriptor size is refused */
    {
        ia_flow_params q = model.flow;
        q.cells_x = 2;
        CHECK_EQ_INT(ia_watch_init(&wt, &q, &model, W, H, 0, 0, 0, 0, work, sizeof work), IA_ERR_ARG);
    }
}

static void test_model_text(void)
{
    static char buf[1 << 18];
    static ia_rec_model back;
    size_t n;
    int line, i;
    model.flow.roi[0] = 10; model.flow.roi[1] = 0; model.flow.roi[2] = 100; model.flow.roi[3] = 120;
    n = ia_rec_model_write(&model, buf, sizeof buf);
    CHECK(n > 0 && n < sizeof buf);
    CHECK(strstr(buf, "kind flow\n") != NULL);
    CHECK(strstr(buf, "\nroi 10 0 100 120\n") != NULL);
    CHECK_EQ_INT(ia_rec_model_parse(buf, n, &back, &line), IA_OK);
    CHECK_EQ_INT(back.kind, IA_REC_FLOW);
    CHECK_EQ_INT(back.flow.grid_x, model.flow.grid_x);
    CHECK_EQ_INT(back.flow.cells_y, model.flow.cells_y);
    CHECK_EQ_INT(back.flow.hold, model.flow.hold);
    CHECK_EQ_INT(back.flow.roi[2], 100);
    CHECK_NEAR(ia_fix_to_double(back.flow.magnitude), ia_fix_to_double(model.flow.magnitude), 1e-5);
    CHECK_NEAR(ia_fix_to_double(back.flow.on), ia_fix_to_double(model.flow.on), 1e-5);
    CHECK_EQ_INT(back.kl.dim, 18);
    CHECK_EQ_INT(back.ntempl, model.ntempl);
    for (i = 0; i < 18; i++) CHECK_NEAR(ia_fix_to_double(back.kl.axis[1][i]), ia_fix_to_double(model.kl.axis[1][i]), 1e-5);
    CHECK_EQ_INT(back.flow.roi_frame[0], 0); /* not given: none written, none read */
    /* the frame size the region was given in: written on the roi line, read back */
    {
        static char b2[1 << 18];
        size_t n2;
        model.flow.roi_frame[0] = 320; model.flow.roi_frame[1] = 240;
        n2 = ia_rec_model_write(&model, b2, sizeof b2);
        model.flow.roi_frame[0] = model.flow.roi_frame[1] = 0;
        CHECK(strstr(b2, "\nroi 10 0 100 120 320 240\n") != NULL);
        CHECK_EQ_INT(ia_rec_model_parse(b2, n2, &back, &line), IA_OK);
        CHECK_EQ_INT(back.flow.roi_frame[0], 320);
        CHECK_EQ_INT(back.flow.roi_frame[1], 240);
        CHECK_EQ_INT(back.flow.roi[2], 100);
        {
            char *at = strstr(b2, "320 240\n");
            at[0] = '9'; at[1] = ' '; at[2] = ' '; /* "9   240": below 16 */
            CHECK_EQ_INT(ia_rec_model_parse(b2, n2, &back, &line), IA_ERR_FORMAT);
        }
    }
    /* malformed: the flow line with a field missing, cells that do not
     * match the KL dimension, an off threshold above on: each names its line */
    {
        static char bad[1 << 18];
        char *at;
        size_t len;
        memcpy(bad, buf, n + 1);
        at = strstr(bad, "\nflow ");
        CHECK(at != NULL);
        if (at) {
            char *eol = strchr(at + 1, '\n'), *sp = eol;
            int want_line = 1;
            const char *q;
            for (q = bad; q <= at; q++) want_line += *q == '\n';
            while (sp > at && *sp != ' ') sp--;  /* drop the last field */
            memmove(sp, eol, strlen(eol) + 1);
            len = strlen(bad);
            CHECK_EQ_INT(ia_rec_model_parse(bad, len, &back, &line), IA_ERR_FORMAT);
            CHECK_EQ_INT(line, want_line);
        }
        memcpy(bad, buf, n + 1);
        at = strstr(bad, "\nflow 10 8 3 3");
        CHECK(at != NULL);
        if (at) {
            at[10] = '2'; /* cells 2 x 3: 12 values, but the KL axes have 18 */
            CHECK_EQ_INT(ia_rec_model_parse(bad, n, &back, &line), IA_ERR_FORMAT);
            CHECK(line > 0);
        }
    }
}

/* ---- box mode: the cells over the motion's box ----
 * A patch of the frame (x0, y0, side s) whose content slides by (ox, oy)
 * while the rest stands still: where the motion is, and how large, is known
 * exactly.  An action: the content moving along one of two directions and
 * back; the same actions performed at another place and twice the size must
 * give the same box-normalised paths, so a model learned on one is right on
 * the other. */
static void frame_patch(uint8_t *im, int x0, int y0, int s, double ox, double oy)
{
    int x, y;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            int in = x >= x0 && x < x0 + s && y >= y0 && y < y0 + s;
            double v = in ? tex(1.7 * (x - ox) + 31, 1.7 * (y - oy) + 17) : tex(x, y);
            im[y * W + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v + 0.5);
        }
}

/* An action of direction dir (0 across, 1 down) and amplitude amp (pixels)
 * over n frames in the patch, rest frames still before it, after still
 * after; the events seen. */
static int patch_take(int dir, double amp, int n, int x0, int y0, int s, int rest, int after, ia_watch_event *evs)
{
    ia_image im;
    ia_watch_event ev;
    int f, k = 0;
    im.data = img; im.width = W; im.height = H; im.stride = W;
    for (f = 0; f < rest + n + after; f++) {
        double a = f >= rest && f < rest + n ? amp * sin((f - rest + 1.0) / n * 3.14159265358979) : 0;
        frame_patch(img, x0, y0, s, dir ? 0 : a, dir ? a : 0);
        if (ia_watch_frame(&wt, &im, &ev) != IA_OK) return -1;
        if (ev.kind != IA_WATCH_NONE && k < 8) evs[k++] = ev;
    }
    ia_watch_flush(&wt, &ev);
    if (ev.kind != IA_WATCH_NONE && k < 8) evs[k++] = ev;
    return k;
}

static void test_box(void)
{
    ia_flow_params p;
    ia_watch_event ev[8];
    static ia_fix rows[2][3][INVANIM_WATCH_MAX_FRAMES * IA_WATCH_MAX_DESC], all[6 * INVANIM_WATCH_MAX_FRAMES * IA_WATCH_MAX_DESC];
    static int nrows[2][3];
    static unsigned char klwork[IA_KL_WORK_BYTES(18)];
    ia_match_params mp;
    int d, t, k, n, i, j, total = 0;
    ia_flow_default_params(&p);
    p.grid_x = 16; p.grid_y = 12; p.box = 1; p.max_rest = 40;
    CHECK(ia_watch_work_bytes(W, H, &p) <= sizeof work);
    CHECK(ia_watch_work_bytes(W, H, &p) > ia_watch_work_bytes(W, H, NULL)); /* room for the history */
    /* learning: the patch at (20, 20), side 50 */
    for (d = 0; d < 2; d++)
        for (t = 0; t < 3; t++) {
            const ia_fix *path;
            int stride;
            CHECK_EQ_INT(ia_watch_init(&wt, &p, NULL, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
            k = patch_take(d, 14.0 + 2 * t, 26 + 2 * t, 20, 20, 50, 4, 50, ev);
            CHECK_EQ_INT(k, 1);
            if (k != 1) continue;
            /* the box: around the patch (its 5-95% quantiles and 10% more
             * each side), nowhere near the still rest of the frame */
            CHECK_MSG(ia_fix_to_double(wt.box[0]) > 5 && ia_fix_to_double(wt.box[0]) < 30 &&
                      ia_fix_to_double(wt.box[2]) > 60 && ia_fix_to_double(wt.box[2]) < 85 &&
                      ia_fix_to_double(wt.box[1]) > 5 && ia_fix_to_double(wt.box[1]) < 30 &&
                      ia_fix_to_double(wt.box[3]) > 60 && ia_fix_to_double(wt.box[3]) < 85,
                      "box %.1f %.1f %.1f %.1f", ia_fix_to_double(wt.box[0]), ia_fix_to_double(wt.box[1]),
                      ia_fix_to_double(wt.box[2]), ia_fix_to_double(wt.box[3]));
            path = ia_watch_path(&wt, &n, &stride);
            nrows[d][t] = n;
            for (j = 0; j < n; j++)
                for (i = 0; i < wt.dim; i++) {
                    rows[d][t][j * wt.dim + i] = path[(size_t)j * stride + i];
                    all[(size_t)(total + j) * wt.dim + i] = path[(size_t)j * stride + i];
                }
            total += n;
            /* the path is in the box's height: the patch's content moved by
             * amp / box height at the top of the stroke, somewhere */
            {
                double peak = 0, bh = ia_fix_to_double(wt.box[3]) - ia_fix_to_double(wt.box[1]);
                for (j = 0; j < n; j++)
                    for (i = d; i < wt.dim; i += 2) {
                        double v = fabs(ia_fix_to_double(path[(size_t)j * stride + i]));
                        if (v > peak) peak = v;
                    }
                CHECK_MSG(peak > 0.5 * (14.0 + 2 * t) / bh && peak < 1.2 * (14.0 + 2 * t) / bh, "peak %.4f, amp/bh %.4f",
                          peak, (14.0 + 2 * t) / bh);
            }
        }
    ia_match_default_params(&mp);
    mp.shape = 2;
    mp.time_weight = IA_FIX(0.5);
    ia_rec_model_init(&model, IA_REC_FLOW, 4, &mp);
    model.flow = p;
    CHECK_EQ_INT(ia_kl_train(all, total, 18, 2, &model.kl, klwork, sizeof klwork), IA_OK);
    model.flow.magnitude = ia_fix_div(IA_FIX_ONE, ia_fix_sqrt(model.kl.var[0]));
    CHECK_EQ_INT(ia_rec_class(&model, "across"), 0);
    CHECK_EQ_INT(ia_rec_class(&model, "down"), 1);
    for (d = 0; d < 2; d++)
        for (t = 0; t < 3; t++) {
            static ia_fix y[INVANIM_WATCH_MAX_FRAMES * 4];
            for (j = 0; j < nrows[d][t]; j++) {
                ia_kl_project(&model.kl, &rows[d][t][j * 18], 2, &y[j * 4]);
                y[j * 4 + 2] = ia_fix_mul(y[j * 4], model.flow.magnitude);
                y[j * 4 + 3] = ia_fix_mul(y[j * 4 + 1], model.flow.magnitude);
            }
            CHECK_EQ_INT(ia_rec_prepare(y, nrows[d][t], 4, &mp, &tr), IA_OK);
            CHECK_EQ_INT(ia_rec_add_template(&model, d, &tr), IA_OK);
            if (!model.min_frames[d] || nrows[d][t] - 1 < model.min_frames[d]) model.min_frames[d] = nrows[d][t] - 1;
            if (nrows[d][t] - 1 > model.max_frames[d]) model.max_frames[d] = nrows[d][t] - 1;
        }
    ia_rec_compute_spreads(&model);
    model.reject_relative = 1;
    model.reject = IA_FIX(30.0); /* the training takes are nearly alike: spreads are small */
    /* watching: the same actions at another place and larger (the patch at
     * (90, 50), side 60, the amplitude about twice), each named */
    for (d = 0; d < 2; d++) {
        CHECK_EQ_INT(ia_watch_init(&wt, NULL, &model, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
        k = patch_take(d, 30.0, 29, 90, 50, 60, 4, 6, ev);
        CHECK_EQ_INT(k, 1);
        if (k < 1) continue;
        CHECK_EQ_INT(ev[0].kind, IA_WATCH_ACTION);
        CHECK_EQ_INT(ev[0].rec.cls, d);
        CHECK(ia_fix_to_double(wt.box[0]) > 70 && ia_fix_to_double(wt.box[2]) < 160);
        ORACLE("box.score", ia_fix_to_double(ev[0].rec.score), 0.03);
    }
    /* the gate: three times the training durations is no such action */
    model.gate = IA_FIX(1.5);
    CHECK_EQ_INT(ia_watch_init(&wt, NULL, &model, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
    k = patch_take(0, 30.0, 90, 90, 50, 60, 4, 6, ev);
    CHECK_EQ_INT(k, 0);
    CHECK(ia_rec_gate(&model, 0, 30, 0, 0));
    CHECK(!ia_rec_gate(&model, 0, 100, 0, 0));
    CHECK(!ia_rec_gate(&model, 0, 10, 0, 0));
    /* within the gate again, and a first part too short for its class
     * waits: half the action, still for max_rest frames, is decided then */
    CHECK_EQ_INT(ia_watch_init(&wt, NULL, &model, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
    k = patch_take(1, 30.0, 29, 90, 50, 60, 4, 6, ev);
    CHECK(k == 1 && ev[0].rec.cls == 1);
    /* the negative class: the same motion labelled none is rejected */
    {
        static ia_rec_model neg;
        neg = model;
        neg.gate = 0;
        memcpy(neg.label[1], "none", 5);
        CHECK_EQ_INT(ia_watch_init(&wt, NULL, &neg, W, H, 0, 0, 0, 0, work, sizeof work), IA_OK);
        k = patch_take(1, 30.0, 29, 90, 50, 60, 4, 60, ev);
        CHECK_EQ_INT(k, 0);
        CHECK_EQ_INT(wt.last_try.rec.nearest, 1);
        CHECK_EQ_INT(wt.last_try.rec.cls, -1);
    }
    /* the model text keeps the box, the smoothing, the ranges and the gate */
    {
        static char buf[1 << 18];
        static ia_rec_model back;
        size_t len;
        int line;
        model.flow.smooth = 3;
        model.min_aspect[0] = IA_FIX(0.5); model.max_aspect[0] = IA_FIX(1.25);
        model.min_height[1] = IA_FIX(0.25); model.max_height[1] = IA_FIX(0.75);
        len = ia_rec_model_write(&model, buf, sizeof buf);
        CHECK(len > 0 && len < sizeof buf);
        CHECK_EQ_INT(ia_rec_model_parse(buf, len, &back, &line), IA_OK);
        CHECK_EQ_INT(back.flow.box, 1);
        CHECK_EQ_INT(back.flow.smooth, 3);
        CHECK_EQ_INT(back.min_frames[1], model.min_frames[1]);
        CHECK_EQ_INT(back.max_frames[0], model.max_frames[0]);
        CHECK_NEAR(ia_fix_to_double(back.max_aspect[0]), 1.25, 1e-5);
        CHECK_NEAR(ia_fix_to_double(back.min_height[1]), 0.25, 1e-5);
        CHECK_NEAR(ia_fix_to_double(back.gate), 1.5, 1e-5);
        CHECK_NEAR(ia_fix_to_double(back.match.time_weight), 0.5, 1e-5);
        model.flow.smooth = 0;
    }
}

/* Core section 25: the size band.  Truth by construction: a size is the
 * RMS of the channels past the shape about their mean; two classes share
 * one shape (a ramp) and differ only in the size of a second channel, so
 * shape-only scores tie and the band alone decides. */
static void test_size_band(void)
{
    static ia_rec_model sm, back;
    static char buf[1 << 18];
    static ia_rec_traj tr;
    ia_match_params mp;
    ia_rec_result r;
    ia_fix p[8];
    double amp[4] = {1.0, 1.2, 3.0, 3.3};
    int i, k, line;
    size_t n;
    /* dim 1 alternating 3, 5: mean 4, RMS 1; dim 0 ignored */
    for (i = 0; i < 4; i++) { p[2 * i] = ia_fix_from_double(100.0 * i); p[2 * i + 1] = ia_fix_from_double(i & 1 ? 5.0 : 3.0); }
    CHECK_NEAR(ia_fix_to_double(ia_rec_size(p, 4, 2, 2, 1)), 1.0, 1e-3);
    CHECK_EQ_INT(ia_rec_size(p, 4, 2, 2, 2), 0);
    ia_match_default_params(&mp);
    mp.shape = 1;
    ia_rec_model_init(&sm, IA_REC_STROKES, 2, &mp);
    ia_rec_class(&sm, "small");
    ia_rec_class(&sm, "large");
    for (k = 0; k < 4; k++) {
        static ia_fix pts[2 * 64];
        for (i = 0; i < 64; i++) { pts[2 * i] = ia_fix_from_int(i); pts[2 * i + 1] = ia_fix_from_double(i & 1 ? amp[k] : -amp[k]); }
        CHECK_EQ_INT(ia_rec_prepare(pts, 64, 2, &mp, &tr), IA_OK);
        CHECK_EQ_INT(ia_rec_add_template(&sm, k / 2, &tr), IA_OK);
    }
    sm.size_band = ia_fix_from_double(1.5);
    CHECK_EQ_INT(ia_rec_score_dim(&sm), 1);
    ia_rec_compute_sizes(&sm);
    CHECK(sm.min_size[0] > 0 && sm.max_size[0] > sm.min_size[0] && sm.min_size[1] > sm.max_size[0]);
    CHECK_NEAR(ia_fix_to_double(sm.max_size[1]) / ia_fix_to_double(sm.min_size[1]), 1.1, 0.02);
    for (k = 0; k < 3; k++) {
        static ia_fix pts[2 * 64];
        double a = k == 0 ? 1.1 : k == 1 ? 2.9 : 10.0; /* small's band 0.67..1.8, large's 2..4.95 */
        for (i = 0; i < 64; i++) { pts[2 * i] = ia_fix_from_int(i); pts[2 * i + 1] = ia_fix_from_double(i & 1 ? a : -a); }
        CHECK_EQ_INT(ia_rec_prepare(pts, 64, 2, &mp, &tr), IA_OK);
        CHECK_EQ_INT(ia_rec_classify(&sm, &tr, &r), IA_OK);
        CHECK_EQ_INT(r.cls, k == 0 ? 0 : k == 1 ? 1 : -1);
        if (k < 2) CHECK(r.score < ia_fix_from_double(0.01)); /* the shape alone: the ramps match */
    }
    /* the band off: both channels scored, nothing filtered */
    sm.size_band = 0;
    CHECK_EQ_INT(ia_rec_score_dim(&sm), 2);
    CHECK_EQ_INT(ia_rec_classify(&sm, &tr, &r), IA_OK);
    CHECK(r.cls == 1 && r.score > ia_fix_from_double(1.0));
    /* a flow model's size line round-trips; without a band none is written */
    n = ia_rec_model_write(&model, buf, sizeof buf);
    CHECK(n > 0 && n < sizeof buf && !strstr(buf, "\nsize "));
    model.size_band = ia_fix_from_double(2.0);
    for (i = 0; i < model.nclass; i++) { model.min_size[i] = ia_fix_from_double(0.5 + i); model.max_size[i] = ia_fix_from_double(0.75 + i); }
    n = ia_rec_model_write(&model, buf, sizeof buf);
    CHECK(n > 0 && n < sizeof buf && strstr(buf, "\nsize 2.000000 0.500000 0.750000 ") != NULL);
    CHECK_EQ_INT(ia_rec_model_parse(buf, n, &back, &line), IA_OK);
    CHECK_NEAR(ia_fix_to_double(back.size_band), 2.0, 1e-5);
    CHECK_NEAR(ia_fix_to_double(back.max_size[model.nclass - 1]), 0.75 + model.nclass - 1, 1e-5);
    model.size_band = 0;
    for (i = 0; i < model.nclass; i++) model.min_size[i] = model.max_size[i] = 0;
}

int main(void)
{
    TEST_BEGIN("test_watch");
    test_descriptor();
    test_spotting();
    test_model_text();
    test_box();
    test_size_band();
    return TEST_END();
}
