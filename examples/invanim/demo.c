/*
 * invanim demo [-o OUT.ppm] [--frames N]
 *
 * The README's first command for now: a generated texture moves along a
 * known path (a slow rotation plus a drift, sampled exactly from the
 * texture's formula, so nothing is resampled twice); a grid of points is
 * tracked frame to frame by the fixed-point pyramidal Lucas-Kanade core and
 * the tracks are drawn over the last frame.  It prints how far the tracked
 * points are from the truth, and writes the picture.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "ia_pnm.h"

#define DEMO_W 320
#define DEMO_H 240
#define DEMO_GRID 16

static const char demo_help[] =
    "usage: invanim demo [-o OUT.ppm] [--frames N]\n"
    "\n"
    "Track a grid of points through a generated sequence (a texture rotating and\n"
    "drifting along a known path) with the fixed-point pyramidal Lucas-Kanade\n"
    "tracker, print the error against the known truth, and draw the tracks over\n"
    "the last frame (default OUT: demo_tracks.ppm; N: 24 frames).\n"
    "\n"
    "This is the LK tracker's own demo, not `make demo`: that one runs\n"
    "examples/demo.sh (invanim motions, render, learn and watch: three actions\n"
    "recognised in a rendered clip, alarms on stdout).\n"
    "\n"
    "Exit status: 0 ok, 1 a failure (out of memory, OUT not written: nothing is\n"
    "left half written), 2 bad usage.\n";

/* A smooth deterministic texture: a sum of sinusoids (any point, any scale). */
typedef struct {
    double kx[24], ky[24], ph[24], amp[24];
} texture;

static void texture_init(texture *t)
{
    unsigned s = 12345u;
    int i;
    for (i = 0; i < 24; i++) {
        double ang, f;
        s = s * 1103515245u + 12345u;
        ang = (s >> 8) / 16777216.0 * 6.283185307179586;
        s = s * 1103515245u + 12345u;
        f = 6.283185307179586 / (6.0 + (s >> 8) / 16777216.0 * 60.0);
        t->kx[i] = f * cos(ang);
        t->ky[i] = f * sin(ang);
        s = s * 1103515245u + 12345u;
        t->ph[i] = (s >> 8) / 16777216.0 * 6.283185307179586;
        t->amp[i] = 22.0 / (1.0 + i * 0.15);
    }
}

static double texture_at(const texture *t, double x, double y)
{
    double v = 128.0;
    int i;
    for (i = 0; i < 24; i++) v += t->amp[i] * sin(t->kx[i] * x + t->ky[i] * y + t->ph[i]);
    return v;
}

/* The motion of frame k: scene point p appears at R(k a) (p - c) + c + k d. */
static void motion(int k, double x, double y, double *ox, double *oy)
{
    double a = k * 0.8 * 3.141592653589793 / 180.0, c = cos(a), s = sin(a);
    double cx = DEMO_W / 2.0, cy = DEMO_H / 2.0;
    *ox = c * (x - cx) - s * (y - cy) + cx + k * 0.9;
    *oy = s * (x - cx) + c * (y - cy) + cy + k * 0.35;
}

static void render_frame(const texture *t, int k, uint8_t *img)
{
    double a = k * 0.8 * 3.141592653589793 / 180.0, c = cos(a), s = sin(a);
    double cx = DEMO_W / 2.0, cy = DEMO_H / 2.0;
    int x, y;
    for (y = 0; y < DEMO_H; y++)
        for (x = 0; x < DEMO_W; x++) {
            /* Inverse motion: which scene point lands on this pixel. */
            double u = x - cx - k * 0.9, v = y - cy - k * 0.35;
            double px = c * u + s * v + cx, py = -s * u + c * v + cy;
            double g = texture_at(t, px, py);
            img[y * DEMO_W + x] = (uint8_t)(g < 0 ? 0 : g > 255 ? 255 : g + 0.5);
        }
}

static void put(uint8_t *rgb, int x, int y, const uint8_t c[3])
{
    if (x < 0 || y < 0 || x >= DEMO_W || y >= DEMO_H) return;
    memcpy(rgb + 3 * (y * DEMO_W + x), c, 3);
}

static void line(uint8_t *rgb, double x0, double y0, double x1, double y1, const uint8_t c[3])
{
    int i, n = (int)(fabs(x1 - x0) > fabs(y1 - y0) ? fabs(x1 - x0) : fabs(y1 - y0)) + 1;
    for (i = 0; i <= n; i++)
        put(rgb, (int)floor(x0 + (x1 - x0) * i / n + 0.5), (int)floor(y0 + (y1 - y0) * i / n + 0.5), c);
}

int ia_cmd_demo(int argc, char **argv)
{
    const char *out_path = "demo_tracks.ppm";
    int frames = 24, i, k, n = 0, tracked, rc = 1;
    texture tex;
    uint8_t *img[2] = {NULL, NULL}, *rgb = NULL;
    void *mem[2] = {NULL, NULL};
    size_t bytes;
    ia_pyramid pyr[2];
    ia_lk_params lk;
    ia_point start[DEMO_GRID * DEMO_GRID], cur[DEMO_GRID * DEMO_GRID], nxt[DEMO_GRID * DEMO_GRID];
    ia_point hist[64][DEMO_GRID * DEMO_GRID];
    uint8_t alive[DEMO_GRID * DEMO_GRID], st[DEMO_GRID * DEMO_GRID];
    double sum_err = 0, max_err = 0, t_us = 0;
    char err[IA_ERRMSG];

    if (cli_wants_help(argc, argv)) {
        fputs(demo_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        const char *v;
        if (!strcmp(argv[i], "-o") || !strcmp(argv[i], "--frames")) {
            if (!(v = cli_value("demo", argc, argv, &i))) return 2;
            if (!strcmp(argv[i - 1], "-o")) out_path = v;
            else if (!cli_int("demo", "--frames", v, 2, 64, &frames)) return 2;
        } else {
            fprintf(stderr, "invanim demo: unknown argument '%s' (see invanim demo --help)\n", argv[i]);
            return 2;
        }
    }
    ia_lk_default_params(&lk);
    texture_init(&tex);
    bytes = ia_pyramid_bytes(DEMO_W, DEMO_H, lk.max_level + 1, lk.win, IA_PYR_DERIVS);
    img[0] = (uint8_t *)malloc(DEMO_W * DEMO_H);
    img[1] = (uint8_t *)malloc(DEMO_W * DEMO_H);
    mem[0] = malloc(bytes);
    mem[1] = malloc(bytes);
    rgb = (uint8_t *)malloc(3 * DEMO_W * DEMO_H);
    if (!img[0] || !img[1] || !mem[0] || !mem[1] || !rgb) {
        fprintf(stderr, "invanim demo: out of memory\n");
        goto done;
    }
    for (i = 0; i < DEMO_GRID * DEMO_GRID; i++) {
        double x = 40 + (i % DEMO_GRID) * (DEMO_W - 80) / (DEMO_GRID - 1.0);
        double y = 30 + (i / DEMO_GRID) * (DEMO_H - 60) / (DEMO_GRID - 1.0);
        start[i].x = cur[i].x = ia_fix_from_double(x);
        start[i].y = cur[i].y = ia_fix_from_double(y);
        hist[0][i] = cur[i];
        alive[i] = 1;
    }
    n = DEMO_GRID * DEMO_GRID;
    render_frame(&tex, 0, img[0]);
    for (k = 1; k < frames; k++) {
        ia_image a = {img[(k - 1) & 1], DEMO_W, DEMO_H, DEMO_W}, b = {img[k & 1], DEMO_W, DEMO_H, DEMO_W};
        double t0;
        ia_status s;
        render_frame(&tex, k, img[k & 1]);
        t0 = cli_now_us();
        /* Each frame's pyramid is built once, with derivatives, and serves
         * as "next" now and as "prev" for the following frame. */
        if (k == 1 && (s = ia_pyramid_build(&pyr[0], &a, lk.max_level + 1, lk.win, IA_PYR_DERIVS,
                                            mem[0], bytes)) != IA_OK) {
            fprintf(stderr, "invanim demo: %s\n", ia_strerror(s));
            goto done;
        }
        if ((s = ia_pyramid_build(&pyr[k & 1], &b, lk.max_level + 1, lk.win, IA_PYR_DERIVS,
                                  mem[k & 1], bytes)) != IA_OK ||
            (s = ia_lk_track(&pyr[(k - 1) & 1], &pyr[k & 1], cur, nxt, st, NULL, n, &lk)) != IA_OK) {
            fprintf(stderr, "invanim demo: %s\n", ia_strerror(s));
            goto done;
        }
        t_us += cli_now_us() - t0;
        for (i = 0; i < n; i++) {
            alive[i] = (uint8_t)(alive[i] && st[i]);
            cur[i] = nxt[i];
            hist[k][i] = nxt[i];
        }
    }
    tracked = 0;
    for (i = 0; i < n; i++) {
        double tx, ty, e;
        if (!alive[i]) continue;
        motion(frames - 1, ia_fix_to_double(start[i].x), ia_fix_to_double(start[i].y), &tx, &ty);
        e = hypot(ia_fix_to_double(cur[i].x) - tx, ia_fix_to_double(cur[i].y) - ty);
        sum_err += e;
        if (e > max_err) max_err = e;
        tracked++;
    }
    /* The picture: the last frame in gray, tracks in green, ends in red. */
    for (i = 0; i < DEMO_W * DEMO_H; i++) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = img[(frames - 1) & 1][i];
    for (i = 0; i < n; i++) {
        static const uint8_t green[3] = {40, 230, 60}, red[3] = {240, 30, 30};
        if (!alive[i]) continue;
        for (k = 1; k < frames; k++)
            line(rgb, ia_fix_to_double(hist[k - 1][i].x), ia_fix_to_double(hist[k - 1][i].y),
                 ia_fix_to_double(hist[k][i].x), ia_fix_to_double(hist[k][i].y), green);
        line(rgb, ia_fix_to_double(cur[i].x) - 1, ia_fix_to_double(cur[i].y),
             ia_fix_to_double(cur[i].x) + 1, ia_fix_to_double(cur[i].y), red);
        line(rgb, ia_fix_to_double(cur[i].x), ia_fix_to_double(cur[i].y) - 1,
             ia_fix_to_double(cur[i].x), ia_fix_to_double(cur[i].y) + 1, red);
    }
    if (ia_pnm_write(out_path, rgb, DEMO_W, DEMO_H, 3, 3 * DEMO_W, 0, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim demo: %s\n", err);
        goto done;
    }
    printf("demo: %d frames %dx%d, %d points, %d tracked to the end\n", frames, DEMO_W, DEMO_H, n, tracked);
    printf("demo: error against the true path after %d frames: mean %.3f px, max %.3f px\n", frames - 1,
           tracked ? sum_err / tracked : 0.0, max_err);
    printf("demo: %.0f us per frame (pyramid + %d points, fixed point)\n", t_us / (frames - 1), n);
    printf("demo: wrote %s\n", out_path);
    rc = tracked > 0 ? 0 : 1;
done:
    free(img[0]);
    free(img[1]);
    free(mem[0]);
    free(mem[1]);
    free(rgb);
    return rc;
}
