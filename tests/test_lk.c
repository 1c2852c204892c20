/*
 * tests/test_lk.c - sparse pyramidal Lucas-Kanade (ia_lk_track) and the
 * pyramid work-area contract it rests on.
 *
 * Truth: the synthetic images are an analytic texture (a sum of 48
 * sinusoids with random directions, phases and wavelengths 5..80 px, std
 * about 35 gray levels around 128) sampled at pixel centres and rounded to
 * 8 bits.  The second frame of a case samples the same texture through the
 * inverse of an exactly known affine motion q = A (p - c) + c + t, so the
 * truth endpoint of every point is known in closed form (no resampling of
 * an image is involved, nothing but the 8-bit rounding separates the
 * frames from the ideal signal).
 *
 * Tolerances were measured with OpenCV 4.6 calcOpticalFlowPyrLK (21x21,
 * maxLevel 3, 30 iterations, eps 0.01) on these very images (dumped with
 * IA_LK_DUMP=dir) and are stated where they are checked.  Also checked:
 * lost points (flat patch, rank-1 texture, constant image, truth outside
 * the image, starts far outside), err == 0 when lost, err may be NULL,
 * points independent of each other, IA_LK_USE_INITIAL honoured and
 * ignored when off, argument errors, and the pyramid work-area contract.
 *
 * Middlebury (when ../shared/data/middlebury or IA_DATA is present): the 8
 * training pairs, a 10-pixel grid at x, y = 5, 15, 25, ... restricted to
 * known ground truth, default parameters; per-pair median endpoint error
 * bounded by OpenCV's figure on the same points.
 */
#include "test.h"

#include <stdint.h>

#include "ia_pnm.h"

#define PI 3.14159265358979323846

/* ---------------------------------------------------------------------
 * Deterministic texture
 * ------------------------------------------------------------------- */
static uint32_t rng_s = 0x9E3779B9u;
static uint32_t rng_u32(void)
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 17;
    rng_s ^= rng_s << 5;
    return rng_s;
}
static double rng_unit(void) { return (rng_u32() >> 8) * (1.0 / 16777216.0); }

#define TEX_N 48
typedef struct texture {
    int n;
    double kx[TEX_N], ky[TEX_N], ph[TEX_N], amp[TEX_N];
    int stripes; /* 1: depends on x only (aperture problem everywhere) */
    /* a constant (128) rectangle in texture coordinates; x0 >= x1: none */
    double fx0, fy0, fx1, fy1;
} texture;

static void tex_init(texture *t, uint32_t seed, double std, int stripes)
{
    int i;
    rng_s = seed ? seed : 1u;
    t->n = TEX_N;
    t->stripes = stripes;
    t->fx0 = t->fy0 = t->fx1 = t->fy1 = 0;
    for (i = 0; i < TEX_N; i++) {
        double lambda = 5.0 * pow(16.0, rng_unit()); /* 5 .. 80 px, log-uniform */
        double dir = stripes ? 0.0 : 2.0 * PI * rng_unit();
        double k = 2.0 * PI / lambda;
        t->kx[i] = k * cos(dir);
        t->ky[i] = k * sin(dir);
        t->ph[i] = 2.0 * PI * rng_unit();
        t->amp[i] = std / sqrt(TEX_N / 2.0);
    }
}

static double tex_eval(const texture *t, double u, double v)
{
    double s = 128.0;
    int i;
    if (u >= t->fx0 && u < t->fx1 && v >= t->fy0 && v < t->fy1) return 128.0;
    for (i = 0; i < t->n; i++) s += t->amp[i] * sin(t->kx[i] * u + t->ky[i] * v + t->ph[i]);
    return s;
}

static uint8_t to_u8(double v)
{
    double r = floor(v + 0.5);
    return (uint8_t)(r < 0 ? 0 : r > 255 ? 255 : r);
}

/* An affine motion q = A (p - c) + c + t. */
typedef struct motion { double a[2][2], t[2], c[2]; } motion;

static motion motion_make(double tx, double ty, double deg, double scale, int w, int h)
{
    motion m;
    double th = deg * PI / 180.0;
    m.a[0][0] = scale * cos(th);
    m.a[0][1] = -scale * sin(th);
    m.a[1][0] = scale * sin(th);
    m.a[1][1] = scale * cos(th);
    m.t[0] = tx;
    m.t[1] = ty;
    m.c[0] = (w - 1) * 0.5;
    m.c[1] = (h - 1) * 0.5;
    return m;
}

static void motion_apply(const motion *m, double x, double y, double *qx, double *qy)
{
    double dx = x - m->c[0], dy = y - m->c[1];
    *qx = m->a[0][0] * dx + m->a[0][1] * dy + m->c[0] + m->t[0];
    *qy = m->a[1][0] * dx + m->a[1][1] * dy + m->c[1] + m->t[1];
}

/* Render the texture seen through the inverse of m (m NULL: identity):
 * pixel q shows texture point m^-1(q).  Along a row the texture
 * coordinates are linear in x, so each sinusoid advances by a constant
 * phase step (complex rotation), resynchronised every 32 pixels (the
 * drift is below 1e-12 gray levels: the same 8-bit values as tex_eval). */
static void render(const texture *t, const motion *m, uint8_t *img, int w, int h, int stride)
{
    double ia[2][2], det, off[2] = {0, 0}, c[2] = {0, 0};
    double re[TEX_N], im[TEX_N], cs[TEX_N], sn[TEX_N];
    int x, y, k;
    ia[0][0] = ia[1][1] = 1.0;
    ia[0][1] = ia[1][0] = 0.0;
    if (m) {
        det = m->a[0][0] * m->a[1][1] - m->a[0][1] * m->a[1][0];
        ia[0][0] = m->a[1][1] / det;
        ia[0][1] = -m->a[0][1] / det;
        ia[1][0] = -m->a[1][0] / det;
        ia[1][1] = m->a[0][0] / det;
        off[0] = m->c[0] + m->t[0];
        off[1] = m->c[1] + m->t[1];
        c[0] = m->c[0];
        c[1] = m->c[1];
    }
    for (y = 0; y < h; y++) {
        /* texture coordinates of (x, y): (u0 + du x, v0 + dv x) */
        double u0 = ia[0][0] * (0 - off[0]) + ia[0][1] * (y - off[1]) + c[0];
        double v0 = ia[1][0] * (0 - off[0]) + ia[1][1] * (y - off[1]) + c[1];
        double du = ia[0][0], dv = ia[1][0];
        for (k = 0; k < t->n; k++) {
            double d = t->kx[k] * du + t->ky[k] * dv;
            cs[k] = cos(d);
            sn[k] = sin(d);
        }
        for (x = 0; x < w; x++) {
            double u = u0 + du * x, v = v0 + dv * x, sum = 128.0;
            if (x % 32 == 0)
                for (k = 0; k < t->n; k++) {
                    double ph = t->kx[k] * u + t->ky[k] * v + t->ph[k];
                    re[k] = cos(ph);
                    im[k] = sin(ph);
                }
            for (k = 0; k < t->n; k++) {
                double r = re[k];
                sum += t->amp[k] * im[k];
                re[k] = r * cs[k] - im[k] * sn[k];
                im[k] = r * sn[k] + im[k] * cs[k];
            }
            if (u >= t->fx0 && u < t->fx1 && v >= t->fy0 && v < t->fy1) sum = 128.0;
            img[(size_t)y * stride + x] = to_u8(sum);
        }
    }
}

/* The truth's own check: every 61st pixel of a rendered image against a
 * direct evaluation of the texture at m^-1(q).  Returns the number of
 * pixels that differ (at most a rounding tie could). */
static int render_check(const texture *t, const motion *m, const uint8_t *img, int w, int h,
                        int stride)
{
    long i;
    int bad = 0;
    double det = m->a[0][0] * m->a[1][1] - m->a[0][1] * m->a[1][0];
    for (i = 0; i < (long)w * h; i += 61) {
        int x = (int)(i % w), y = (int)(i / w);
        double qx = x - m->c[0] - m->t[0], qy = y - m->c[1] - m->t[1];
        double u = (m->a[1][1] * qx - m->a[0][1] * qy) / det + m->c[0];
        double v = (-m->a[1][0] * qx + m->a[0][0] * qy) / det + m->c[1];
        int d = (int)img[(size_t)y * stride + x] - (int)to_u8(tex_eval(t, u, v));
        if (d != 0) bad++;
        if (d > 1 || d < -1) bad += 1000;
    }
    return bad;
}

/* Optional dump for checking against OpenCV (IA_LK_DUMP=dir). */
static void dump_pgm(const char *name, const uint8_t *img, int w, int h, int stride)
{
    const char *dir = getenv("IA_LK_DUMP");
    char path[512];
    FILE *f;
    int y;
    if (!dir) return;
    snprintf(path, sizeof path, "%s/%s.pgm", dir, name);
    f = fopen(path, "wb");
    if (!f) return;
    fprintf(f, "P5\n%d %d\n255\n", w, h);
    for (y = 0; y < h; y++) fwrite(img + (size_t)y * stride, 1, (size_t)w, f);
    fclose(f);
}

/* ---------------------------------------------------------------------
 * Helpers
 * ------------------------------------------------------------------- */
static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}
/* q-quantile (0..1) of v[0..n), sorting v. */
static double quantile(double *v, int n, double q)
{
    int k;
    if (n <= 0) return NAN;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    k = (int)floor(q * (n - 1) + 0.5);
    return v[k];
}
static double median(double *v, int n)
{
    if (n <= 0) return NAN;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* A pair of pyramids built into malloc'd areas sized by ia_pyramid_bytes. */
typedef struct pyr_pair {
    ia_pyramid a, b;
    void *ma, *mb;
} pyr_pair;

static ia_status pyr_pair_build(pyr_pair *pp, const ia_image *i0, const ia_image *i1,
                                const ia_lk_params *p)
{
    size_t na = ia_pyramid_bytes(i0->width, i0->height, p->max_level + 1, p->win, IA_PYR_DERIVS);
    size_t nb = ia_pyramid_bytes(i1->width, i1->height, p->max_level + 1, p->win, 0);
    ia_status s;
    pp->ma = malloc(na ? na : 1);
    pp->mb = malloc(nb ? nb : 1);
    if (!pp->ma || !pp->mb) return IA_ERR_NOMEM;
    s = ia_pyramid_build(&pp->a, i0, p->max_level + 1, p->win, IA_PYR_DERIVS, pp->ma, na);
    if (s != IA_OK) return s;
    return ia_pyramid_build(&pp->b, i1, p->max_level + 1, p->win, 0, pp->mb, nb);
}
static void pyr_pair_free(pyr_pair *pp)
{
    free(pp->ma);
    free(pp->mb);
    pp->ma = pp->mb = NULL;
}

#define W 320
#define H 240
#define STRIDE (W + 13) /* a stride past the width, to exercise it */

static uint8_t img0[STRIDE * H], img1[STRIDE * H];

static ia_image view(uint8_t *d, int w, int h, int stride)
{
    ia_image im;
    im.data = d;
    im.width = w;
    im.height = h;
    im.stride = stride;
    return im;
}

/* ---------------------------------------------------------------------
 * Synthetic motion cases
 * ------------------------------------------------------------------- */
typedef struct lk_case {
    const char *name;
    double tx, ty, deg, scale;
    double med_tol, p90_tol; /* endpoint error bounds over interior points, px */
    int flat;                /* with a constant 60x60 patch */
} lk_case;

/* Points: an interior grid every 16 px (x, y = 24 .. W-24), offset by a
 * quarter pixel in one of the cases via `frac`, plus an edge ring
 * (coordinates 0.3, 2, w-3, w-1.2 ...), plus the flat patch's interior. */
#define MAXP 512
static ia_point pts0[MAXP], pts1[MAXP], pts1b[MAXP];
static double tru[MAXP][2];
static int kind[MAXP]; /* 0 interior, 1 edge, 2 flat interior, 3 excluded (near flat) */
static uint8_t st[MAXP], stb[MAXP];
static ia_fix errv[MAXP];

/* The flat patch in texture coordinates, and its core where a 21x21
 * window plus the Scharr 3x3 support sees only the constant. */
#define FLAT_X0 40.0
#define FLAT_Y0 40.0
#define FLAT_X1 100.0
#define FLAT_Y1 100.0

static int make_points(const motion *m, int flat, double frac)
{
    int n = 0, i;
    double x, y;
    for (y = 24; y <= H - 24; y += 16)
        for (x = 24; x <= W - 24; x += 16) {
            pts0[n].x = ia_fix_from_double(x + frac);
            pts0[n].y = ia_fix_from_double(y + frac * 0.5);
            kind[n] = 0;
            if (flat && x + frac > FLAT_X0 - 16 && x + frac < FLAT_X1 + 16 &&
                y + frac * 0.5 > FLAT_Y0 - 16 && y + frac * 0.5 < FLAT_Y1 + 16)
                kind[n] = 3;
            n++;
        }
    {
        static const double ex[] = {0.3, 2.0, W - 3.0, W - 1.2};
        static const double ey[] = {0.3, 2.0, H - 3.0, H - 1.2};
        for (i = 0; i < 4; i++)
            for (y = 8; y < H - 8; y += 37) {
                pts0[n].x = ia_fix_from_double(ex[i]);
                pts0[n].y = ia_fix_from_double(y + 0.4);
                kind[n++] = 1;
            }
        for (i = 0; i < 4; i++)
            for (x = 8; x < W - 8; x += 41) {
                pts0[n].x = ia_fix_from_double(x + 0.6);
                pts0[n].y = ia_fix_from_double(ey[i]);
                kind[n++] = 1;
            }
    }
    if (flat)
        for (y = FLAT_Y0 + 16; y <= FLAT_Y1 - 16; y += 7)
            for (x = FLAT_X0 + 16; x <= FLAT_X1 - 16; x += 7) {
                pts0[n].x = ia_fix_from_double(x + 0.5);
                pts0[n].y = ia_fix_from_double(y);
                kind[n++] = 2;
            }
    for (i = 0; i < n; i++)
        motion_apply(m, ia_fix_to_double(pts0[i].x), ia_fix_to_double(pts0[i].y), &tru[i][0],
                     &tru[i][1]);
    return n;
}

/* The image covers [-0.5, W - 0.5) x [-0.5, H - 0.5) (pixel centres at
 * integers): the contract's "inside the image", shrunk by margin. */
static int inside(double x, double y, double margin)
{
    return x >= margin - 0.5 && x < W - 0.5 - margin && y >= margin - 0.5 && y < H - 0.5 - margin;
}

static void run_case(int ci, const lk_case *c, const texture *tex)
{
    ia_lk_params p;
    ia_image i0, i1;
    pyr_pair pp;
    motion m = motion_make(c->tx, c->ty, c->deg, c->scale, W, H);
    texture t = *tex;
    double e[MAXP];
    int n, i, ne = 0, n_int = 0, n_int_ok = 0, n_flat = 0, n_flat_lost = 0, n_out = 0;
    int n_out_bad = 0, n_bad_pos = 0, n_err0 = 0, n_lost = 0, ok_st;
    double med, p90, emax = 0;
    char key[64], name[64];

    if (c->flat) {
        t.fx0 = FLAT_X0; t.fy0 = FLAT_Y0; t.fx1 = FLAT_X1; t.fy1 = FLAT_Y1;
    }
    render(&t, NULL, img0, W, H, STRIDE);
    render(&t, &m, img1, W, H, STRIDE);
    CHECK_MSG(render_check(&t, &m, img1, W, H, STRIDE) <= 1, "%s: rendering against the "
              "texture's closed form", c->name);
    snprintf(name, sizeof name, "case%d_a", ci);
    dump_pgm(name, img0, W, H, STRIDE);
    snprintf(name, sizeof name, "case%d_b", ci);
    dump_pgm(name, img1, W, H, STRIDE);

    n = make_points(&m, c->flat, ci == 1 ? 0.25 : 0.0);
    if (getenv("IA_LK_DUMP")) {
        char path[512];
        FILE *f;
        snprintf(path, sizeof path, "%s/case%d_pts.txt", getenv("IA_LK_DUMP"), ci);
        f = fopen(path, "w");
        if (f) {
            for (i = 0; i < n; i++)
                fprintf(f, "%.6f %.6f %.9f %.9f %d\n", ia_fix_to_double(pts0[i].x),
                        ia_fix_to_double(pts0[i].y), tru[i][0], tru[i][1], kind[i]);
            fclose(f);
        }
    }

    ia_lk_default_params(&p);
    i0 = view(img0, W, H, STRIDE);
    i1 = view(img1, W, H, STRIDE);
    CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &p), IA_OK);
    memset(pts1, 0, sizeof pts1);
    memset(st, 7, sizeof st);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, pts0, pts1, st, errv, n, &p), IA_OK);

    for (i = 0; i < n; i++) {
        double gx = ia_fix_to_double(pts1[i].x), gy = ia_fix_to_double(pts1[i].y);
        double d = hypot(gx - tru[i][0], gy - tru[i][1]);
        if (st[i] != 0 && st[i] != 1) n_bad_pos++; /* status is 0 or 1 */
        if (st[i] == 0) {
            n_lost++;
            if (errv[i] != 0) n_err0++; /* spec: err is 0 when lost */
        }
        /* A tracked point is inside the image (the spec's "left the image"
         * means lost); half a pixel of slack for the pixel-area convention. */
        if (st[i] == 1 && !(gx >= -0.5 && gx <= W - 0.5 && gy >= -0.5 && gy <= H - 0.5))
            n_bad_pos++;
        /* Truth more than a pixel outside the image: must never be tracked. */
        if (!inside(tru[i][0], tru[i][1], -1.0)) {
            n_out++;
            if (st[i] == 1) {
                n_out_bad++;
                fprintf(stderr, "  %s: point %d (%.2f, %.2f) truth (%.2f, %.2f) outside, "
                        "reported tracked at (%.3f, %.3f)\n", c->name, i,
                        ia_fix_to_double(pts0[i].x), ia_fix_to_double(pts0[i].y), tru[i][0],
                        tru[i][1], gx, gy);
            }
        }
        if (kind[i] == 2) {
            n_flat++;
            n_flat_lost += st[i] == 0;
        }
        /* Interior: start and truth at least 12 px (half window + 2) inside. */
        if (kind[i] == 0 && inside(tru[i][0], tru[i][1], 12.0)) {
            n_int++;
            n_int_ok += st[i] == 1;
            if (st[i] == 1) {
                e[ne++] = d;
                if (d > emax) emax = d;
            }
            /* Fixed against float, interior points (tracked in both).  Measured
             * at the time of writing: coordinates within 0.0015 px, err
             * within 0.0015 gray levels; the bounds leave 3x / 13x room. */
            snprintf(key, sizeof key, "lk_c%d_p%d_x", ci, i);
            ORACLE(key, gx, 0.005);
            snprintf(key, sizeof key, "lk_c%d_p%d_y", ci, i);
            ORACLE(key, gy, 0.005);
            snprintf(key, sizeof key, "lk_c%d_p%d_err", ci, i);
            ORACLE(key, ia_fix_to_double(errv[i]), 0.02);
        }
    }
    {
        double tmp[MAXP];
        memcpy(tmp, e, sizeof(double) * (size_t)ne);
        med = median(tmp, ne);
        p90 = quantile(tmp, ne, 0.9);
    }
    fprintf(stderr, "  lk %-16s interior %3d tracked %3d  EPE median %.4f p90 %.4f max %.4f"
                    "  (tol %.3f / %.3f)  lost %d, truth-outside %d\n",
            c->name, n_int, n_int_ok, med, p90, emax, c->med_tol, c->p90_tol, n_lost, n_out);
    CHECK_MSG(n_int > 100, "%s: %d interior points", c->name, n_int);
    CHECK_MSG(n_int_ok == n_int, "%s: %d of %d interior textured points tracked", c->name,
              n_int_ok, n_int);
    CHECK_MSG(ne > 0 && med <= c->med_tol, "%s: median EPE %.4f > %.4f", c->name, med,
              c->med_tol);
    CHECK_MSG(ne > 0 && p90 <= c->p90_tol, "%s: 90th percentile EPE %.4f > %.4f", c->name, p90,
              c->p90_tol);
    CHECK_MSG(n_bad_pos == 0, "%s: %d points with a bad status or tracked outside the image",
              c->name, n_bad_pos);
    CHECK_MSG(n_out_bad == 0, "%s: %d of %d points whose truth is outside reported tracked",
              c->name, n_out_bad, n_out);
    CHECK_MSG(n_err0 == 0, "%s: %d lost points with err != 0", c->name, n_err0);
    if (c->flat)
        CHECK_MSG(n_flat > 0 && n_flat_lost == n_flat,
                  "%s: %d of %d points in the flat patch reported lost", c->name, n_flat_lost,
                  n_flat);
    ORACLE(c->name, med, 0.002);

    /* err may be NULL: same points and status. */
    memset(pts1b, 0, sizeof pts1b);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, pts0, pts1b, stb, NULL, n, &p), IA_OK);
    ok_st = 1;
    for (i = 0; i < n; i++)
        if (stb[i] != st[i] || pts1b[i].x != pts1[i].x || pts1b[i].y != pts1[i].y) ok_st = 0;
    CHECK_MSG(ok_st, "%s: results differ with err == NULL", c->name);

    /* Points are independent: tracking some one at a time gives the same. */
    ok_st = 1;
    for (i = 0; i < n; i += 17) {
        ia_point q;
        uint8_t s1;
        ia_fix e1;
        if (ia_lk_track(&pp.a, &pp.b, &pts0[i], &q, &s1, &e1, 1, &p) != IA_OK || s1 != st[i] ||
            q.x != pts1[i].x || q.y != pts1[i].y || e1 != errv[i])
            ok_st = 0;
    }
    CHECK_MSG(ok_st, "%s: a point tracked alone differs from the batch", c->name);
    pyr_pair_free(&pp);
}

/* Points handed in outside the image (or far away): no crash; lost when
 * their truth is outside the image.  A start just outside whose truth is
 * inside may be tracked (OpenCV does: the window only needs the border),
 * but then correctly. */
static void test_outside_inputs(const texture *tex)
{
    static const double xy[][2] = {
        {-3.0, 50.0}, {W + 2.0, 50.0}, {50.0, -1.5}, {50.0, H + 4.0}, {-40.0, -40.0},
        {W + 30.0, H + 30.0}, {1e4, 1e4}, {-30000.0, 5.0}, {5.0, 30000.0}, {-1.01, 100.0},
        {W + 0.01, 100.0}, {-0.9, -0.6}, {-12.0, 100.0}, {100.0, -12.0}};
    int n = (int)(sizeof xy / sizeof xy[0]), i, bad = 0, nout = 0;
    ia_point a[16], b[16];
    uint8_t s[16];
    ia_fix e[16];
    ia_lk_params p;
    ia_image i0, i1;
    pyr_pair pp;
    motion m = motion_make(1.3, 0.4, 0, 1, W, H);
    render(tex, NULL, img0, W, H, STRIDE);
    render(tex, &m, img1, W, H, STRIDE);
    ia_lk_default_params(&p);
    i0 = view(img0, W, H, STRIDE);
    i1 = view(img1, W, H, STRIDE);
    CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &p), IA_OK);
    for (i = 0; i < n; i++) {
        a[i].x = ia_fix_from_double(xy[i][0]);
        a[i].y = ia_fix_from_double(xy[i][1]);
    }
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, n, &p), IA_OK);
    for (i = 0; i < n; i++) {
        double tx, ty, gx = ia_fix_to_double(b[i].x), gy = ia_fix_to_double(b[i].y);
        int out;
        motion_apply(&m, xy[i][0], xy[i][1], &tx, &ty);
        out = !inside(tx, ty, -0.1);
        nout += out;
        if (s[i] == 1 && (out || hypot(gx - tx, gy - ty) > 0.1 || !inside(gx, gy, 0.0))) {
            bad++;
            fprintf(stderr, "  outside input (%.2f, %.2f), truth (%.2f, %.2f): reported "
                    "tracked at (%.3f, %.3f)\n", xy[i][0], xy[i][1], tx, ty, gx, gy);
        }
        if (s[i] != 0 && s[i] != 1) bad++;
    }
    CHECK_MSG(nout >= 10, "%d inputs with truth outside", nout);
    CHECK_MSG(bad == 0, "%d points given outside the image wrongly reported tracked", bad);

    /* With IA_LK_USE_INITIAL, a guess far outside is lost too. */
    for (i = 0; i < 4; i++) {
        a[i].x = ia_fix_from_double(100.0 + 30 * i);
        a[i].y = ia_fix_from_double(120.0);
    }
    b[0].x = ia_fix_from_double(-60.0); b[0].y = ia_fix_from_double(120.0);
    b[1].x = ia_fix_from_double(W + 60.0); b[1].y = ia_fix_from_double(120.0);
    b[2].x = ia_fix_from_double(160.0); b[2].y = ia_fix_from_double(-60.0);
    b[3].x = ia_fix_from_double(160.0); b[3].y = ia_fix_from_double(H + 60.0);
    p.flags = IA_LK_USE_INITIAL;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 4, &p), IA_OK);
    CHECK_MSG(s[0] == 0 && s[1] == 0 && s[2] == 0 && s[3] == 0,
              "guesses outside the image: status %d %d %d %d", s[0], s[1], s[2], s[3]);
    pyr_pair_free(&pp);
}

/* A texture varying along x only: every window has a rank-1 gradient
 * matrix (aperture problem), so every point is lost.  Also a constant
 * image: everything lost. */
static void test_degenerate(void)
{
    texture t;
    ia_lk_params p;
    ia_image i0, i1;
    pyr_pair pp;
    motion m = motion_make(1.3, 0.0, 0, 1, 160, 120);
    ia_point a[64], b[64];
    uint8_t s[64];
    ia_fix e[64];
    int n = 0, i, lost = 0;
    double x, y;
    tex_init(&t, 777, 35.0, 1);
    render(&t, NULL, img0, 160, 120, 160);
    render(&t, &m, img1, 160, 120, 160);
    dump_pgm("stripes_a", img0, 160, 120, 160);
    dump_pgm("stripes_b", img1, 160, 120, 160);
    ia_lk_default_params(&p);
    i0 = view(img0, 160, 120, 160);
    i1 = view(img1, 160, 120, 160);
    CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &p), IA_OK);
    for (y = 20; y <= 100; y += 20)
        for (x = 20; x <= 140; x += 20) {
            a[n].x = ia_fix_from_double(x + 0.3);
            a[n].y = ia_fix_from_double(y);
            n++;
        }
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, n, &p), IA_OK);
    for (i = 0; i < n; i++) lost += s[i] == 0 && e[i] == 0;
    CHECK_MSG(lost == n, "stripes (rank-1 gradients): %d of %d lost with err 0", lost, n);
    pyr_pair_free(&pp);

    memset(img0, 77, 160 * 120);
    memset(img1, 77, 160 * 120);
    CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &p), IA_OK);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, n, &p), IA_OK);
    for (i = 0, lost = 0; i < n; i++) lost += s[i] == 0 && e[i] == 0;
    CHECK_MSG(lost == n, "constant image: %d of %d lost with err 0", lost, n);
    pyr_pair_free(&pp);
}

/* IA_LK_USE_INITIAL: a single level (max_level 0) cannot follow (7.5, 4)
 * px (OpenCV follows 15 of these 35 points), a guess 0.5 px off lets it
 * converge (OpenCV: 35/35, median 0.0032, max 0.0072 px).  Without the
 * flag, whatever next_pts holds is ignored. */
static void test_initial_guess(const texture *tex)
{
    ia_lk_params p;
    ia_image i0, i1;
    pyr_pair pp;
    motion m = motion_make(7.5, 4.0, 0, 1, W, H);
    ia_point a[64], b[64];
    uint8_t s[64];
    ia_fix e[64];
    double ev[64], tx, ty;
    int n = 0, i, ok = 0, bad1 = 0;
    double x, y;
    render(tex, NULL, img0, W, H, STRIDE);
    render(tex, &m, img1, W, H, STRIDE);
    dump_pgm("guess_a", img0, W, H, STRIDE);
    dump_pgm("guess_b", img1, W, H, STRIDE);
    ia_lk_default_params(&p);
    p.max_level = 0;
    i0 = view(img0, W, H, STRIDE);
    i1 = view(img1, W, H, STRIDE);
    CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &p), IA_OK);
    for (y = 40; y <= 200; y += 40)
        for (x = 40; x <= 280; x += 40) {
            a[n].x = ia_fix_from_double(x);
            a[n].y = ia_fix_from_double(y);
            n++;
        }
    for (i = 0; i < n; i++) {
        motion_apply(&m, ia_fix_to_double(a[i].x), ia_fix_to_double(a[i].y), &tx, &ty);
        b[i].x = ia_fix_from_double(tx - 0.4);
        b[i].y = ia_fix_from_double(ty + 0.3);
    }
    p.flags = IA_LK_USE_INITIAL;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, n, &p), IA_OK);
    for (i = 0; i < n; i++) {
        motion_apply(&m, ia_fix_to_double(a[i].x), ia_fix_to_double(a[i].y), &tx, &ty);
        ev[i] = hypot(ia_fix_to_double(b[i].x) - tx, ia_fix_to_double(b[i].y) - ty);
        ok += s[i] == 1;
    }
    CHECK_MSG(ok == n, "initial guess: %d of %d tracked", ok, n);
    CHECK_MSG(median(ev, n) < 0.02, "initial guess: median EPE %.4f", median(ev, n));
    CHECK_MSG(quantile(ev, n, 1.0) < 0.05, "initial guess: max EPE %.4f", quantile(ev, n, 1.0));
    p.flags = 0;
    {
        ia_point c1[64], c2[64];
        uint8_t s1[64], s2[64];
        memset(c1, 0, sizeof c1);
        for (i = 0; i < n; i++) { /* garbage "guesses" inside the image */
            c2[i].x = ia_fix_from_double(150.0 + 3 * i);
            c2[i].y = ia_fix_from_double(20.0 + 5 * i);
        }
        CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, c1, s1, NULL, n, &p), IA_OK);
        CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, c2, s2, NULL, n, &p), IA_OK);
        for (i = 0; i < n; i++)
            if (s1[i] != s2[i] || c1[i].x != c2[i].x || c1[i].y != c2[i].y) bad1++;
        CHECK_MSG(bad1 == 0, "without IA_LK_USE_INITIAL next_pts' content changed %d results",
                  bad1);
    }
    pyr_pair_free(&pp);
}

/* ---------------------------------------------------------------------
 * Arguments and work areas
 * ------------------------------------------------------------------- */
static void test_params_and_args(void)
{
    ia_lk_params p, q;
    ia_image i0, i1;
    pyr_pair pp;
    ia_pyramid pyr;
    ia_point a[2], b[2];
    uint8_t s[2];
    ia_fix e[2];
    size_t nb;
    void *mem;
    int k;

    ia_lk_default_params(&p);
    CHECK_EQ_INT(p.win, 21);
    CHECK_EQ_INT(p.max_level, 3); /* OpenCV maxLevel 3: four levels */
    CHECK_EQ_INT(p.max_iters, 30);
    CHECK_NEAR(ia_fix_to_double(p.eps), 0.01, 2e-5);
    CHECK_NEAR(ia_fix_to_double(p.min_eig), 0.1024, 2e-5);
    CHECK_EQ_INT(p.flags, 0u);

    memset(img0, 0, sizeof img0);
    {
        texture t;
        tex_init(&t, 4242, 35.0, 0);
        render(&t, NULL, img0, 160, 120, 160);
        render(&t, NULL, img1, 160, 120, 160);
    }
    i0 = view(img0, 160, 120, 160);
    i1 = view(img1, 160, 120, 160);
    CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &p), IA_OK);
    a[0].x = a[0].y = ia_fix_from_double(60.0);
    a[1].x = a[1].y = ia_fix_from_double(80.5);

    /* identical frames: zero motion, tracked, err small */
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &p), IA_OK);
    CHECK(s[0] == 1 && s[1] == 1);
    CHECK_NEAR(ia_fix_to_double(b[0].x), 60.0, 0.01);
    CHECK_NEAR(ia_fix_to_double(b[1].y), 80.5, 0.01);
    CHECK(e[0] >= 0 && ia_fix_to_double(e[0]) < 0.5);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 0, &p), IA_OK);

    /* bad windows */
    q = p; q.win = 20;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_ERR_ARG);
    q = p; q.win = INVANIM_LK_MAX_WIN + 2;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_ERR_ARG);
    q = p; q.win = 1;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_ERR_ARG);
    q = p; q.win = -21;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_ERR_ARG);
    /* bad levels / iterations */
    q = p; q.max_level = -1;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_ERR_ARG);
    q = p; q.max_level = INVANIM_MAX_LEVELS;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_ERR_ARG);
    q = p; q.max_iters = 0;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_ERR_ARG);
    /* NULLs and negative counts */
    CHECK_EQ_INT(ia_lk_track(NULL, &pp.b, a, b, s, e, 2, &p), IA_ERR_ARG);
    CHECK_EQ_INT(ia_lk_track(&pp.a, NULL, a, b, s, e, 2, &p), IA_ERR_ARG);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, NULL, b, s, e, 2, &p), IA_ERR_ARG);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, NULL, s, e, 2, &p), IA_ERR_ARG);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, NULL, e, 2, &p), IA_ERR_ARG);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, -1, &p), IA_ERR_ARG);
    /* prev without derivatives (prev must be built with IA_PYR_DERIVS) */
    CHECK_EQ_INT(ia_lk_track(&pp.b, &pp.b, a, b, s, e, 2, &p), IA_ERR_ARG);
    /* a smaller window than the pyramids were built for is fine */
    q = p; q.win = 15;
    CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q), IA_OK);
    CHECK(s[0] == 1 && s[1] == 1);
    pyr_pair_free(&pp);
    /* a window whose border the pyramids lack (built for win 5) is refused;
     * one the border covers works */
    q = p; q.win = 5;
    CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &q), IA_OK);
    CHECK(pp.a.border >= IA_PYR_BORDER(5) && pp.b.border >= IA_PYR_BORDER(5));
    CHECK(IA_PYR_BORDER(31) > pp.a.border);
    for (k = 3; k <= INVANIM_LK_MAX_WIN; k += 2) {
        q.win = k;
        CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, e, 2, &q),
                     IA_PYR_BORDER(k) > pp.a.border ? IA_ERR_ARG : IA_OK);
    }
    pyr_pair_free(&pp);

    /* pyramid work area: exact size works, too small is IA_ERR_NOMEM, the
     * exact figure is within the static-size macros, and the build writes
     * nothing past the size it was given. */
    {
        static const int dims[][2] = {{160, 120}, {161, 121}, {320, 240}, {33, 47},
                                      {640, 480}, {1, 1},     {584, 388}, {421, 379}};
        static const int lv[] = {1, 2, 4, 8};
        static const int wins[] = {3, 9, 21, 31};
        int di, li, wi, ok_bound = 1, ok_build = 1, ok_small = 1, ok_guard = 1;
        for (di = 0; di < (int)(sizeof dims / sizeof dims[0]); di++)
            for (li = 0; li < 4; li++)
                for (wi = 0; wi < 4; wi++) {
                    int w = dims[di][0], h = dims[di][1], l = lv[li], wn = wins[wi], fl, g;
                    for (fl = 0; fl < 2; fl++) {
                        unsigned flags = fl ? IA_PYR_DERIVS : 0u;
                        size_t exact = ia_pyramid_bytes(w, h, l, wn, flags);
                        size_t bound = fl ? IA_PYRAMID_DERIV_BYTES(w, h, l, wn)
                                          : IA_PYRAMID_BYTES(w, h, l, wn);
                        uint8_t *buf;
                        ia_image im;
                        if (!(exact > 0 && exact <= bound)) {
                            ok_bound = 0;
                            fprintf(stderr, "  bytes %dx%d l%d w%d f%d: exact %lu bound %lu\n",
                                    w, h, l, wn, fl, (unsigned long)exact,
                                    (unsigned long)bound);
                        }
                        if (w * h > 160 * 120 && !(di == 2 && wi == 2)) continue;
                        buf = (uint8_t *)malloc(exact + 256);
                        if (!buf) continue;
                        memset(buf, 0xA5, exact + 256);
                        im = view(img0, w, h, w);
                        if (ia_pyramid_build(&pyr, &im, l, wn, flags, buf, exact) != IA_OK)
                            ok_build = 0;
                        for (g = 0; g < 256; g++)
                            if (buf[exact + g] != 0xA5) ok_guard = 0;
                        if (ia_pyramid_build(&pyr, &im, l, wn, flags, buf, exact / 2) !=
                                IA_ERR_NOMEM ||
                            ia_pyramid_build(&pyr, &im, l, wn, flags, buf, 0) != IA_ERR_NOMEM)
                            ok_small = 0;
                        free(buf);
                    }
                }
        CHECK_MSG(ok_bound, "ia_pyramid_bytes exact within the IA_PYRAMID_*BYTES bound");
        CHECK_MSG(ok_build, "build into exactly ia_pyramid_bytes succeeds");
        CHECK_MSG(ok_small, "build into too little memory is IA_ERR_NOMEM");
        CHECK_MSG(ok_guard, "build writes nothing past mem_bytes");
    }
    /* pyramid arguments */
    nb = ia_pyramid_bytes(160, 120, 4, 21, IA_PYR_DERIVS);
    mem = malloc(nb);
    i0 = view(img0, 160, 120, 160);
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &i0, 4, INVANIM_LK_MAX_WIN + 2, IA_PYR_DERIVS, mem, nb),
                 IA_ERR_ARG);
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &i0, 0, 21, IA_PYR_DERIVS, mem, nb), IA_ERR_ARG);
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &i0, INVANIM_MAX_LEVELS + 1, 21, IA_PYR_DERIVS, mem, nb),
                 IA_ERR_ARG);
    CHECK_EQ_INT(ia_pyramid_build(&pyr, NULL, 4, 21, IA_PYR_DERIVS, mem, nb), IA_ERR_ARG);
    CHECK_EQ_INT(ia_pyramid_build(NULL, &i0, 4, 21, IA_PYR_DERIVS, mem, nb), IA_ERR_ARG);
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &i0, 4, 21, IA_PYR_DERIVS, NULL, nb), IA_ERR_ARG);
    i1 = i0; i1.stride = 159;
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &i1, 4, 21, IA_PYR_DERIVS, mem, nb), IA_ERR_ARG);
    i1 = i0; i1.width = 0;
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &i1, 4, 21, IA_PYR_DERIVS, mem, nb), IA_ERR_ARG);
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &i0, 4, 21, IA_PYR_DERIVS, mem, nb), IA_OK);
    CHECK(pyr.levels >= 1 && pyr.levels <= 4);
    CHECK(pyr.ix[0] != NULL && pyr.iy[0] != NULL);
    for (k = 1; k < pyr.levels; k++) {
        CHECK_EQ_INT(pyr.img[k].width, (pyr.img[k - 1].width + 1) / 2);
        CHECK_EQ_INT(pyr.img[k].height, (pyr.img[k - 1].height + 1) / 2);
    }
    free(mem);
}

/* ---------------------------------------------------------------------
 * Middlebury
 * ------------------------------------------------------------------- */
/* .flo: "PIEH" (float 202021.25), int32 w, h, then w*h (u, v) float32, all
 * little-endian.  Returns w*h*2 floats (malloc'd) or NULL. */
static float le_f32(const uint8_t *b)
{
    uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
    float f;
    memcpy(&f, &u, 4);
    return f;
}
static float *read_flo(const char *path, int *w, int *h)
{
    FILE *f = fopen(path, "rb");
    uint8_t hd[12], *raw;
    float *fl;
    size_t n, i;
    if (!f) return NULL;
    if (fread(hd, 1, 12, f) != 12 || memcmp(hd, "PIEH", 4) != 0 || le_f32(hd) != 202021.25f) {
        fclose(f);
        return NULL;
    }
    *w = (int)((uint32_t)hd[4] | (uint32_t)hd[5] << 8 | (uint32_t)hd[6] << 16 | (uint32_t)hd[7] << 24);
    *h = (int)((uint32_t)hd[8] | (uint32_t)hd[9] << 8 | (uint32_t)hd[10] << 16 | (uint32_t)hd[11] << 24);
    if (*w <= 0 || *h <= 0 || *w > 10000 || *h > 10000) { fclose(f); return NULL; }
    n = (size_t)*w * *h * 2;
    raw = (uint8_t *)malloc(n * 4);
    fl = (float *)malloc(n * sizeof(float));
    if (!raw || !fl || fread(raw, 4, n, f) != n) {
        free(raw); free(fl); fclose(f);
        return NULL;
    }
    for (i = 0; i < n; i++) fl[i] = le_f32(raw + 4 * i);
    free(raw);
    fclose(f);
    return fl;
}

static void test_middlebury(void)
{
    /* OpenCV 4.6 calcOpticalFlowPyrLK (21x21, maxLevel 3, 30 iters, eps
     * 0.01, minEig 1e-4) on the same points: median EPE over its tracked
     * points and its lost fraction.  Bound: median * 1.1 + 0.02 px; lost
     * fraction at most OpenCV's + 0.01.
     * A point counts as tracked when its status is 1 and it is inside the
     * image [-0.5, w-0.5) x [-0.5, h-0.5); OpenCV keeps points up to half a window
     * off the image with status 1 (its raw status-0 fractions are 0, .005,
     * .029, 0, 0, .035, .050, 0), invanim's contract calls them lost. */
    static const struct { const char *name; double cv_med, cv_lost; } pairs[] = {
        {"Dimetrodon", 0.1087, 0.0000}, {"Grove2", 0.0751, 0.0062},
        {"Grove3", 0.2050, 0.0557},     {"Hydrangea", 0.0843, 0.0000},
        {"RubberWhale", 0.0587, 0.0004}, {"Urban2", 0.1225, 0.0443},
        {"Urban3", 0.1046, 0.0641},     {"Venus", 0.2269, 0.0081}};
    const char *dd = ia_t_data_dir();
    char path[1024];
    int pi, better5 = 0;
    if (!dd) {
        SKIP("no ../shared/data (set IA_DATA): Middlebury part");
        return;
    }
    snprintf(path, sizeof path, "%s/middlebury/Venus/flow10.flo", dd);
    {
        FILE *f = fopen(path, "rb");
        if (!f) {
            SKIP("no %s/middlebury: Middlebury part", dd);
            return;
        }
        fclose(f);
    }
    for (pi = 0; pi < 8; pi++) {
        int w0, h0, w1, h1, wf, hf, x, y, n = 0, i, tracked = 0, off = 0;
        if (pi == 0) better5 = 0;
        uint8_t *f0, *f1;
        ia_pnm pa, pb;
        char emsg[IA_ERRMSG];
        float *flo;
        ia_point *a, *b;
        uint8_t *s;
        double *ev, med, lost, bound;
        ia_lk_params p;
        ia_image i0, i1;
        pyr_pair pp;
        char key[64];
        snprintf(path, sizeof path, "%s/middlebury/%s/frame10.pgm", dd, pairs[pi].name);
        CHECK_MSG(ia_pnm_read_gray(path, &pa, emsg, sizeof emsg) == IA_OK, "%s", emsg);
        snprintf(path, sizeof path, "%s/middlebury/%s/frame11.pgm", dd, pairs[pi].name);
        CHECK_MSG(ia_pnm_read_gray(path, &pb, emsg, sizeof emsg) == IA_OK, "%s", emsg);
        f0 = pa.pixels; w0 = pa.width; h0 = pa.height;
        f1 = pb.pixels; w1 = pb.width; h1 = pb.height;
        snprintf(path, sizeof path, "%s/middlebury/%s/flow10.flo", dd, pairs[pi].name);
        flo = read_flo(path, &wf, &hf);
        CHECK_MSG(f0 && f1 && flo, "%s: files read", pairs[pi].name);
        if (f0 && f1 && flo)
            CHECK_MSG(w0 == w1 && h0 == h1 && w0 == wf && h0 == hf, "%s: sizes agree",
                      pairs[pi].name);
        if (!f0 || !f1 || !flo || !(w0 == w1 && h0 == h1 && w0 == wf && h0 == hf)) {
            ia_pnm_free(&pa); ia_pnm_free(&pb); free(flo);
            continue;
        }
        a = (ia_point *)malloc(sizeof *a * (size_t)(w0 / 10 + 1) * (size_t)(h0 / 10 + 1));
        b = (ia_point *)malloc(sizeof *b * (size_t)(w0 / 10 + 1) * (size_t)(h0 / 10 + 1));
        s = (uint8_t *)malloc((size_t)(w0 / 10 + 1) * (size_t)(h0 / 10 + 1));
        ev = (double *)malloc(sizeof *ev * (size_t)(w0 / 10 + 1) * (size_t)(h0 / 10 + 1));
        for (y = 5; y < h0; y += 10)
            for (x = 5; x < w0; x += 10) {
                float u = flo[((size_t)y * w0 + x) * 2], v = flo[((size_t)y * w0 + x) * 2 + 1];
                if (!(fabsf(u) <= 1e9f && fabsf(v) <= 1e9f)) continue; /* unknown (or NaN) */
                a[n].x = ia_fix_from_int(x);
                a[n].y = ia_fix_from_int(y);
                n++;
            }
        ia_lk_default_params(&p);
        i0 = view(f0, w0, h0, w0);
        i1 = view(f1, w1, h1, w1);
        CHECK_EQ_INT(pyr_pair_build(&pp, &i0, &i1, &p), IA_OK);
        CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, b, s, NULL, n, &p), IA_OK);
        for (i = 0; i < n; i++) {
            int xi = ia_fix_to_int(a[i].x), yi = ia_fix_to_int(a[i].y);
            double tx = xi + flo[((size_t)yi * w0 + xi) * 2];
            double ty = yi + flo[((size_t)yi * w0 + xi) * 2 + 1];
            double gx = ia_fix_to_double(b[i].x), gy = ia_fix_to_double(b[i].y);
            if (s[i] != 1) continue;
            if (!(gx >= -0.5 && gx < w0 - 0.5 && gy >= -0.5 && gy < h0 - 0.5)) {
                off++; /* tracked off the image: the contract says lost */
                continue;
            }
            ev[tracked++] = hypot(gx - tx, gy - ty);
        }
        med = median(ev, tracked);
        lost = 1.0 - (double)tracked / n;
        bound = pairs[pi].cv_med * 1.1 + 0.02;
        fprintf(stderr, "  middlebury %-12s %4d points: median EPE %.4f (OpenCV %.4f, bound "
                        "%.4f), lost %.3f (OpenCV %.3f)\n",
                pairs[pi].name, n, med, pairs[pi].cv_med, bound, lost, pairs[pi].cv_lost);
        CHECK_MSG(tracked > 0 && med <= bound, "%s: median EPE %.4f > %.4f", pairs[pi].name,
                  med, bound);
        CHECK_MSG(off == 0, "%s: %d points reported tracked outside the image", pairs[pi].name,
                  off);
        CHECK_MSG(lost <= pairs[pi].cv_lost + 0.01, "%s: lost %.3f > OpenCV %.3f + 0.01",
                  pairs[pi].name, lost, pairs[pi].cv_lost);
        snprintf(key, sizeof key, "mb_%s_median", pairs[pi].name);
        ORACLE(key, med, 0.002);
        {
            /* The uniform window (OpenCV's model): every point it keeps, the
             * default centre-weighted tracker keeps too, and the weighted
             * median error is no larger (the reason it is the default). */
            ia_point *bu = (ia_point *)malloc(sizeof *bu * (size_t)n);
            uint8_t *su = (uint8_t *)malloc((size_t)n);
            double medu;
            int tu = 0, kept_only_uniform = 0;
            p.flags |= IA_LK_UNIFORM;
            CHECK_EQ_INT(ia_lk_track(&pp.a, &pp.b, a, bu, su, NULL, n, &p), IA_OK);
            for (i = 0; i < n; i++) {
                int xi = ia_fix_to_int(a[i].x), yi = ia_fix_to_int(a[i].y);
                double tx = xi + flo[((size_t)yi * w0 + xi) * 2];
                double ty = yi + flo[((size_t)yi * w0 + xi) * 2 + 1];
                if (su[i] != 1) continue;
                if (s[i] != 1) kept_only_uniform++;
                ev[tu++] = hypot(ia_fix_to_double(bu[i].x) - tx, ia_fix_to_double(bu[i].y) - ty);
            }
            medu = median(ev, tu);
            fprintf(stderr, "  middlebury %-12s uniform window: median EPE %.4f, lost %.3f\n",
                    pairs[pi].name, medu, 1.0 - (double)tu / n);
            CHECK_MSG(kept_only_uniform == 0, "%s: %d points kept by the uniform window only",
                      pairs[pi].name, kept_only_uniform);
            CHECK_MSG(tu > 0 && medu <= bound, "%s: uniform median EPE %.4f > %.4f", pairs[pi].name,
                      medu, bound);
            CHECK_MSG(med <= medu * 1.005, "%s: weighted median EPE %.5f > uniform %.5f + 0.5%%",
                      pairs[pi].name, med, medu);
            if (med <= medu * 0.95) better5++;
            free(bu);
            free(su);
        }
        pyr_pair_free(&pp);
        free(a); free(b); free(s); free(ev);
        ia_pnm_free(&pa); ia_pnm_free(&pb); free(flo);
    }
    /* Measured: Grove3 -19%, Urban2 -12%, Urban3 -8%, Dimetrodon -7%. */
    CHECK_MSG(better5 >= 4, "weighting gains >= 5%% on only %d pairs", better5);
}

int main(void)
{
    /* Tolerances: OpenCV 4.6's figures on the same images and points
     * (interior median / p90 EPE) are in the comments; the bounds leave
     * room for fixed-point rounding but not for a wrong algorithm. */
    static const lk_case cases[] = {
        /* name, tx, ty, deg, scale, median tol, p90 tol, flat */
        /* Translations: OpenCV median .0036-.0151, p90 .0071-.0194 px; the
         * bounds (0.03 / 0.05) are a fixed floor well above that, still
         * far below what a wrong sub-pixel interpolation or gradient scale
         * gives (> 0.1).  Rotations and scalings break the window's
         * translation model, so the error grows with the warp; their bounds
         * are OpenCV's median * 1.2 + 0.01 and p90 * 1.2 + 0.02, rounded
         * up to 0.005. */
        {"trans_0.25", 0.25, 0.0, 0, 1.0, 0.03, 0.05, 0},    /* cv .0086 / .0120 */
        {"trans_1.7_frac", 1.7, -0.6, 0, 1.0, 0.03, 0.05, 1}, /* cv .0151 / .0194 */
        {"trans_3.3", -3.3, 2.1, 0, 1.0, 0.03, 0.05, 0},     /* cv .0116 / .0161 */
        {"trans_7.5", 7.5, 4.0, 0, 1.0, 0.03, 0.05, 0},      /* cv .0036 / .0071 */
        {"rot_1", 0.0, 0.0, 1.0, 1.0, 0.05, 0.09, 0},        /* cv .0316 / .0555 */
        {"rot_3", 0.3, -0.2, -3.0, 1.0, 0.13, 0.21, 0},      /* cv .0976 / .1551 */
        {"rot_5", 0.0, 0.0, 5.0, 1.0, 0.215, 0.35, 0},       /* cv .1700 / .2726 */
        {"scale_0.97", 0.0, 0.0, 0, 0.97, 0.07, 0.125, 0},   /* cv .0482 / .0842 */
        {"scale_1.03", 0.5, 0.5, 0, 1.03, 0.07, 0.12, 0},    /* cv .0475 / .0791 */
        {"scale_1.05", 0.0, 0.0, 0, 1.05, 0.105, 0.185, 0},  /* cv .0793 / .1355 */
    };
    texture tex;
    int ci;
    TEST_BEGIN("test_lk");
    tex_init(&tex, 20240611u, 35.0, 0);
    test_params_and_args();
    for (ci = 0; ci < (int)(sizeof cases / sizeof cases[0]); ci++) run_case(ci, &cases[ci], &tex);
    test_outside_inputs(&tex);
    test_degenerate();
    test_initial_guess(&tex);
    test_middlebury();
    return TEST_END();
}
