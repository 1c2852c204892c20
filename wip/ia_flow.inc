/* ========================================================================
 * 6. Images: Gaussian pyramid, Scharr derivatives, bilinear sampling
 *
 * The pyramid is Burt and Adelson's: each level is the 5x5 binomial low-pass
 * ([1 4 6 4 1] / 16 in each direction) of the one below, subsampled by two,
 * exactly as OpenCV's pyrDown (integer, rounded once, borders by
 * reflect-101).  Levels are stored with a reflected border wide enough for a
 * whole LK window plus the bilinear neighbour, so the tracker's inner loops
 * never test bounds.  Derivatives are OpenCV's Scharr pair (3 10 3 smoothing
 * across, central difference along), kept unnormalised in int16.
 * ====================================================================== */

/* Reflect-101 index into [0, n): -1 -> 1, n -> n - 2. */
static int ia__reflect101(int i, int n)
{
    if (n == 1) return 0;
    while (i < 0 || i >= n) {
        if (i < 0) i = -i;
        if (i >= n) i = 2 * n - 2 - i;
    }
    return i;
}

/* Fill the border of a padded level (real pixels already in place). */
static void ia__fill_border(uint8_t *p, int w, int h, int stride, int b)
{
    int x, y;
    for (y = 0; y < h; y++) {
        uint8_t *row = p + (ptrdiff_t)y * stride;
        for (x = 1; x <= b; x++) {
            row[-x] = row[ia__reflect101(-x, w)];
            row[w - 1 + x] = row[ia__reflect101(w - 1 + x, w)];
        }
    }
    for (y = 1; y <= b; y++) {
        memcpy(p - (ptrdiff_t)y * stride - b, p + (ptrdiff_t)ia__reflect101(-y, h) * stride - b,
               (size_t)(w + 2 * b));
        memcpy(p + (ptrdiff_t)(h - 1 + y) * stride - b,
               p + (ptrdiff_t)ia__reflect101(h - 1 + y, h) * stride - b, (size_t)(w + 2 * b));
    }
}

/* Level sizes as OpenCV's buildOpticalFlowPyramid: a level is added only
 * while the next size stays larger than the window in both directions. */
static int ia__pyr_plan(int w, int h, int levels, int win, int *lw, int *lh)
{
    int n = 1;
    lw[0] = w;
    lh[0] = h;
    while (n < levels) {
        int nw = (lw[n - 1] + 1) / 2, nh = (lh[n - 1] + 1) / 2;
        if (nw <= win || nh <= win) break;
        lw[n] = nw;
        lh[n] = nh;
        n++;
    }
    return n;
}

#define IA__ALIGN(n) (((n) + 15u) & ~(size_t)15u)

size_t ia_pyramid_bytes(int width, int height, int levels, int win, unsigned flags)
{
    int lw[INVANIM_MAX_LEVELS], lh[INVANIM_MAX_LEVELS], n, l, b = IA_PYR_BORDER(win);
    size_t total = 0;
    if (width < 1 || height < 1 || width > INVANIM_MAX_IMAGE_DIM || height > INVANIM_MAX_IMAGE_DIM ||
        levels < 1 || levels > INVANIM_MAX_LEVELS || win < 3 || win > INVANIM_LK_MAX_WIN)
        return 0;
    n = ia__pyr_plan(width, height, levels, win, lw, lh);
    for (l = 0; l < n; l++) {
        size_t px = (size_t)(lw[l] + 2 * b) * (size_t)(lh[l] + 2 * b);
        total += IA__ALIGN(px) + IA__ALIGN(px * 2);
        if (flags & IA_PYR_DERIVS) total += 2 * IA__ALIGN(px * 2);
    }
    return total + 16; /* start alignment */
}

/* One output row of pyrDown: src points at the padded source row 2y (rows
 * 2y-2..2y+2 and columns -2..2*dw+1 readable).  The vertical pass goes
 * through a small stack buffer, a chunk of output pixels at a time. */
#define IA__PYR_CHUNK 128
static void ia__pyr_down_row(const uint8_t *src, int sstride, uint8_t *dst, int dw)
{
    const uint8_t *r0 = src - 2 * sstride, *r1 = src - sstride, *r2 = src, *r3 = src + sstride,
                  *r4 = src + 2 * sstride;
    uint16_t col[2 * IA__PYR_CHUNK + 4];
    int x0, x;
    for (x0 = 0; x0 < dw; x0 += IA__PYR_CHUNK) {
        int n = IA__MIN(IA__PYR_CHUNK, dw - x0), s = 2 * x0 - 2, m = 2 * n + 3;
        /* Vertical pass over source columns 2*x0-2 .. 2*(x0+n)  (<= 16 * 255). */
        for (x = 0; x < m; x++)
            col[x] = (uint16_t)(r0[s + x] + r4[s + x] + 4 * (r1[s + x] + r3[s + x]) + 6 * r2[s + x]);
        for (x = 0; x < n; x++) {
            const uint16_t *q = col + 2 * x + 2;
            int v = q[-2] + q[2] + 4 * (q[-1] + q[1]) + 6 * q[0]; /* <= 256 * 255 */
            dst[x0 + x] = (uint8_t)((v + 128) >> 8);
        }
    }
}

/* Scharr of the padded level p (columns -1..w and rows -1..h readable). */
static void ia__scharr_padded(const uint8_t *p, int stride, int w, int h, int16_t *ix, int16_t *iy,
                              int dstride)
{
    int x, y;
    for (y = 0; y < h; y++) {
        const uint8_t *s0 = p + (ptrdiff_t)(y - 1) * stride, *s1 = s0 + stride, *s2 = s1 + stride;
        int16_t *dx = ix + (ptrdiff_t)y * dstride, *dy = iy + (ptrdiff_t)y * dstride;
        for (x = 0; x < w; x++) {
            dx[x] = (int16_t)(3 * (s0[x + 1] + s2[x + 1] - s0[x - 1] - s2[x - 1]) +
                              10 * (s1[x + 1] - s1[x - 1]));
            dy[x] = (int16_t)(3 * (s2[x - 1] + s2[x + 1] - s0[x - 1] - s0[x + 1]) +
                              10 * (s2[x] - s0[x]));
        }
    }
}

ia_status ia_pyramid_build(ia_pyramid *pyr, const ia_image *src, int levels, int win,
                           unsigned flags, void *mem, size_t mem_bytes)
{
    int lw[INVANIM_MAX_LEVELS], lh[INVANIM_MAX_LEVELS], n, l, y, b;
    size_t need;
    uint8_t *m;
    if (!pyr || !src || !src->data || !mem) return IA_ERR_ARG;
    if (src->stride < src->width || (win & 1) == 0) return IA_ERR_ARG;
    need = ia_pyramid_bytes(src->width, src->height, levels, win, flags);
    if (need == 0) return IA_ERR_ARG;
    if (mem_bytes < need) return IA_ERR_NOMEM;
    b = IA_PYR_BORDER(win);
    n = ia__pyr_plan(src->width, src->height, levels, win, lw, lh);
    m = (uint8_t *)mem;
    m += (16 - ((uintptr_t)m & 15)) & 15;
    memset(pyr, 0, sizeof *pyr);
    pyr->levels = n;
    pyr->border = b;
    for (l = 0; l < n; l++) {
        int st = lw[l] + 2 * b;
        size_t px = (size_t)st * (size_t)(lh[l] + 2 * b);
        ia_image *im = &pyr->img[l];
        im->width = lw[l];
        im->height = lh[l];
        im->stride = st;
        im->data = m + (size_t)b * st + b;
        m += IA__ALIGN(px);
        if (l == 0) {
            for (y = 0; y < lh[0]; y++)
                memcpy(im->data + (ptrdiff_t)y * st, src->data + (ptrdiff_t)y * src->stride,
                       (size_t)lw[0]);
        } else {
            const ia_image *up = &pyr->img[l - 1];
            for (y = 0; y < lh[l]; y++)
                ia__pyr_down_row(up->data + (ptrdiff_t)(2 * y) * up->stride, up->stride,
                                 im->data + (ptrdiff_t)y * st, lw[l]);
        }
        ia__fill_border(im->data, lw[l], lh[l], st, b);
        {
            /* The whole padded level, times 64, as int16. */
            const uint8_t *q = im->data - (size_t)b * st - b;
            int16_t *wv = (int16_t *)(void *)m;
            size_t k;
            for (k = 0; k < px; k++) wv[k] = (int16_t)(q[k] * 64);
            pyr->wide[l] = wv + (size_t)b * st + b;
            pyr->stride16[l] = st;
            m += IA__ALIGN(px * 2);
        }
        if (flags & IA_PYR_DERIVS) {
            int16_t *dx = (int16_t *)(void *)m, *dy = (int16_t *)(void *)(m + IA__ALIGN(px * 2));
            memset(m, 0, 2 * IA__ALIGN(px * 2));
            m += 2 * IA__ALIGN(px * 2);
            pyr->ix[l] = dx + (size_t)b * st + b;
            pyr->iy[l] = dy + (size_t)b * st + b;
            ia__scharr_padded(im->data, st, lw[l], lh[l], pyr->ix[l], pyr->iy[l], st);
        }
    }
    return IA_OK;
}

void ia_scharr(const ia_image *src, int16_t *ix, int16_t *iy, int stride)
{
    int x, y, w = src->width, h = src->height;
    for (y = 0; y < h; y++) {
        const uint8_t *s0 = src->data + (ptrdiff_t)ia__reflect101(y - 1, h) * src->stride;
        const uint8_t *s1 = src->data + (ptrdiff_t)y * src->stride;
        const uint8_t *s2 = src->data + (ptrdiff_t)ia__reflect101(y + 1, h) * src->stride;
        for (x = 0; x < w; x++) {
            int xm = ia__reflect101(x - 1, w), xp = ia__reflect101(x + 1, w);
            ix[(ptrdiff_t)y * stride + x] =
                (int16_t)(3 * (s0[xp] + s2[xp] - s0[xm] - s2[xm]) + 10 * (s1[xp] - s1[xm]));
            iy[(ptrdiff_t)y * stride + x] =
                (int16_t)(3 * (s2[xm] + s2[xp] - s0[xm] - s0[xp]) + 10 * (s2[x] - s0[x]));
        }
    }
}

/* ------------------------------------------------------------------------
 * Sub-pixel positions.  The tracker works on 14-bit bilinear weights (as
 * OpenCV's W_BITS) derived from the point's fractional part; in the fixed
 * build that part is exact (Q16.16), in the float build it is rounded.
 * ---------------------------------------------------------------------- */
#define IA__WBITS 14

typedef struct ia__bilin {
    int ix, iy;              /* floor of the position */
    int w00, w01, w10, w11;  /* weights summing to 2^14 (ia_image_sample) */
    int16_t ax, ay;          /* fractional parts in Q0.15 (the tracker) */
} ia__bilin;

static void ia__bilin_make(ia__bilin *b, ia_fix x, ia_fix y)
{
#ifdef INVANIM_FLOAT
    float fx = floorf(x), fy = floorf(y), a = x - fx, c = y - fy;
    b->ix = (int)fx;
    b->iy = (int)fy;
    b->ax = (int16_t)IA__MIN(32767, (int)lrintf(a * 32768.f));
    b->ay = (int16_t)IA__MIN(32767, (int)lrintf(c * 32768.f));
    b->w00 = (int)lrintf((1.f - a) * (1.f - c) * (1 << IA__WBITS));
    b->w01 = (int)lrintf(a * (1.f - c) * (1 << IA__WBITS));
    b->w10 = (int)lrintf((1.f - a) * c * (1 << IA__WBITS));
#else
    int32_t a = x & 0xFFFF, c = y & 0xFFFF; /* fractional parts, Q0.16 */
    b->ix = (int)(x >> 16);                 /* arithmetic shift: floor */
    b->iy = (int)(y >> 16);
    b->ax = (int16_t)(a >> 1);
    b->ay = (int16_t)(c >> 1);
    /* (1-a)(1-c) in Q0.32 rounded to Q0.14: shift by 18. */
    b->w00 = (int)(((int64_t)(65536 - a) * (65536 - c) + (1 << 17)) >> 18);
    b->w01 = (int)(((int64_t)a * (65536 - c) + (1 << 17)) >> 18);
    b->w10 = (int)(((int64_t)(65536 - a) * c + (1 << 17)) >> 18);
#endif
    b->w11 = (1 << IA__WBITS) - b->w00 - b->w01 - b->w10;
}

ia_fix ia_image_sample(const ia_image *img, ia_fix x, ia_fix y)
{
    ia__bilin b;
    int x0, x1, y0, y1, v;
    const uint8_t *r0, *r1;
    ia__bilin_make(&b, x, y);
    x0 = IA__MIN(IA__MAX(b.ix, 0), img->width - 1);
    x1 = IA__MIN(IA__MAX(b.ix + 1, 0), img->width - 1);
    y0 = IA__MIN(IA__MAX(b.iy, 0), img->height - 1);
    y1 = IA__MIN(IA__MAX(b.iy + 1, 0), img->height - 1);
    r0 = img->data + (ptrdiff_t)y0 * img->stride;
    r1 = img->data + (ptrdiff_t)y1 * img->stride;
    v = r0[x0] * b.w00 + r0[x1] * b.w01 + r1[x0] * b.w10 + r1[x1] * b.w11; /* <= 255 * 2^14 */
#ifdef INVANIM_FLOAT
    return (ia_fix)v / (1 << IA__WBITS);
#else
    return (ia_fix)(v << (16 - IA__WBITS)); /* exact: 14 fractional bits into 16 */
#endif
}

/* ========================================================================
 * 7. Sparse pyramidal Lucas-Kanade
 *
 * Bouguet's pyramidal implementation of the Lucas-Kanade feature tracker
 * (Intel, 2000), in the form of OpenCV's calcOpticalFlowPyrLK: per level,
 * from coarse to fine, the window around the point in the previous image
 * (intensities and Scharr gradients, bilinearly interpolated) gives the
 * spatial matrix G = sum [Ix^2 IxIy; IxIy Iy^2]; each iteration samples the
 * next image at the current estimate, forms the mismatch vector
 * b = sum dI [Ix; Iy] and steps by G^-1 b, until the step is below eps, the
 * estimate oscillates, or the iteration count runs out.  The estimate at one
 * level, doubled, starts the next.
 *
 * Integer inner loops and their worst-case bound (windows up to 31x31):
 *   I window    i = bilinear(I) * 2^6      |i|  <= 255 * 64   = 16320
 *   gradients   bilinear(Scharr)           |Ix| <= 16 * 255   = 4080
 *   mismatch    d = bilinear(J) * 2^6 - i  |d|  <= 16320
 *   the bilinear steps stay within int16 (see ia__lk_interp_u8)
 *   one window row (31 pixels), int32:
 *     sum Ix^2  <= 31 * 4080^2             = 5.2e8  < 2^31
 *     sum d Ix  <= 31 * 16320 * 4080       = 2.06e9 < 2^31 - 1 = 2.147e9
 *   rows are added into int64 (31 rows: < 2^37, far inside 2^63).
 * The 2x2 solve normalises G and b to 31 bits, so the determinant and the
 * numerators fit in 62 bits, and divides in 64 bits (ia__div64_q16): no
 * 128-bit type, no floating point.
 * ====================================================================== */
#define IA__LK_IBITS 6 /* extra fractional bits of interpolated intensities */
#define IA__LK_WIN_MAX INVANIM_LK_MAX_WIN

void ia_lk_default_params(ia_lk_params *p)
{
    p->win = 21;
    p->max_level = 3;
    p->max_iters = 30;
    p->eps = IA_FIX(0.01);
    p->min_eig = IA_FIX(0.1024);
    p->flags = 0;
}

/* The per-point window: intensities and gradients of the previous image,
 * rows padded to a multiple of IA__LK_LANES with zero gradients, so the
 * inner loops have no scalar tail and the padding adds nothing to G or b. */
#define IA__LK_LANES 8
/* The kernels stay out of line: inlined into the tracker's loop nest they
 * compile to code with twice the instructions (register pressure). */
#if defined(__GNUC__) || defined(__clang__)
#define IA__NOINLINE __attribute__((noinline))
#else
#define IA__NOINLINE
#endif
#define IA__LK_PITCH(win) (((win) + IA__LK_LANES - 1) & ~(IA__LK_LANES - 1))
#define IA__LK_PITCH_MAX IA__LK_PITCH(IA__LK_WIN_MAX)
typedef struct ia__lk_win {
    int16_t i[IA__LK_WIN_MAX * IA__LK_PITCH_MAX];
    int16_t gx[IA__LK_WIN_MAX * IA__LK_PITCH_MAX];
    int16_t gy[IA__LK_WIN_MAX * IA__LK_PITCH_MAX];
} ia__lk_win;

/* Bilinear interpolation as two linear interpolations, each a 16x16-bit
 * high-half product (one SIMD multiply on every target the compiler
 * vectorises for), weights in Q0.15, on the pyramid's int16 samples
 * (intensities times 64, or Scharr gradients):
 *   h = r0 + floor((r1 - r0) * 2 * a / 2^16)      |(r1 - r0) 2| <= 32640
 *   v = h0 + floor((h1 - h0) * 2 * c / 2^16)      |(h1 - h0) 2| <= 32640
 * so every intermediate fits int16; intensities keep IBITS = 6 fractional
 * bits, gradients whole units (as OpenCV's). */
static int16_t ia__mulhi(int16_t a, int16_t b) { return (int16_t)(((int32_t)a * b) >> 16); }

/* Horizontal half for one row. */
IA__NOINLINE static void ia__lk_hlerp(const int16_t *r, int16_t ax, int pitch, int16_t *h)
{
    int x;
    for (x = 0; x < pitch; x++) h[x] = (int16_t)(r[x] + ia__mulhi((int16_t)((r[x + 1] - r[x]) * 2), ax));
}

/* The window of the previous image at the point: intensities and Scharr
 * gradients, bilinearly interpolated with each source row interpolated
 * horizontally once, and G = sum [gx gx, gx gy, gy gy] (row sums int32:
 * 31 * 4080^2 < 2^31), both weighted (g[0..2], what the solve uses) and
 * plain (g[3..5], what the texture test uses).  Padding columns get zero
 * gradients through the mask. */
IA__NOINLINE static void ia__lk_prepare(const int16_t *iw, const int16_t *ix, const int16_t *iy,
                                        int stride, const ia__bilin *bl, int win, const int16_t *wr,
                                        ia__lk_win *wd, int64_t g[6])
{
    const int pitch = IA__LK_PITCH(win);
    const int16_t ax = bl->ax, ay = bl->ay;
    const ptrdiff_t off = (ptrdiff_t)bl->iy * stride + bl->ix;
    int16_t mask[IA__LK_PITCH_MAX]; /* all ones over the window, 0 in the padding */
    /* wr: the window's weights, win rows of pitch, or NULL for uniform. */
    int16_t wrow[IA__LK_PITCH_MAX];
    int16_t hi[2][IA__LK_PITCH_MAX], hx[2][IA__LK_PITCH_MAX], hy[2][IA__LK_PITCH_MAX];
    const int16_t *s = iw + off, *gxr = ix + off, *gyr = iy + off;
    int64_t a11 = 0, a12 = 0, a22 = 0, u11 = 0, u12 = 0, u22 = 0;
    int x, y;
    for (x = 0; x < pitch; x++) mask[x] = (int16_t)(x < win ? -1 : 0);
    if (ax == 0 && ay == 0) {
        /* A whole-pixel position (a detector's corners; level 0 of integer
         * points): the interpolation is the identity, copy the samples. */
        for (y = 0; y < win; y++) {
            int16_t *restrict wi = wd->i + y * pitch, *restrict wx = wd->gx + y * pitch,
                             *restrict wy = wd->gy + y * pitch;
            const int16_t *restrict si = s + (ptrdiff_t)y * stride, *restrict sx = gxr + (ptrdiff_t)y * stride,
                                    *restrict sy = gyr + (ptrdiff_t)y * stride;
            int32_t r11 = 0, r12 = 0, r22 = 0;
            for (x = 0; x < pitch; x++) {
                int16_t vx = (int16_t)(sx[x] & mask[x]), vy = (int16_t)(sy[x] & mask[x]);
                wi[x] = si[x];
                wx[x] = vx;
                wy[x] = vy;
                r11 += vx * vx;
                r12 += vx * vy;
                r22 += vy * vy;
            }
            u11 += r11;
            u12 += r12;
            u22 += r22;
            if (wr) {
                memcpy(wrow, wr + y * pitch, sizeof(int16_t) * (size_t)pitch);
                r11 = r12 = r22 = 0;
                for (x = 0; x < pitch; x++) {
                    int16_t vx = wx[x], vy = wy[x];
                    int16_t ux = ia__mulhi((int16_t)(vx * 2), wrow[x]), uy = ia__mulhi((int16_t)(vy * 2), wrow[x]);
                    wx[x] = ux;
                    wy[x] = uy;
                    r11 += vx * ux;
                    r12 += vx * uy;
                    r22 += vy * uy;
                }
            }
            a11 += r11;
            a12 += r12;
            a22 += r22;
        }
        g[0] = a11;
        g[1] = a12;
        g[2] = a22;
        g[3] = u11;
        g[4] = u12;
        g[5] = u22;
        return;
    }
    ia__lk_hlerp(s, ax, pitch, hi[0]);
    ia__lk_hlerp(gxr, ax, pitch, hx[0]);
    ia__lk_hlerp(gyr, ax, pitch, hy[0]);
    for (y = 0; y < win; y++) {
        const int16_t *restrict i0 = hi[y & 1], *restrict x0 = hx[y & 1], *restrict y0 = hy[y & 1];
        int16_t *restrict i1 = hi[(y + 1) & 1], *restrict x1 = hx[(y + 1) & 1],
                         *restrict y1 = hy[(y + 1) & 1];
        int16_t *restrict wi = wd->i + y * pitch, *restrict wx = wd->gx + y * pitch,
                         *restrict wy = wd->gy + y * pitch;
        const int16_t *restrict sn = s + stride, *restrict xn = gxr + stride, *restrict yn = gyr + stride;
        int32_t r11 = 0, r12 = 0, r22 = 0, q11, q12, q22;
        for (x = 0; x < pitch; x++) {
            int16_t ni = (int16_t)(sn[x] + ia__mulhi((int16_t)((sn[x + 1] - sn[x]) * 2), ax));
            int16_t nx = (int16_t)(xn[x] + ia__mulhi((int16_t)((xn[x + 1] - xn[x]) * 2), ax));
            int16_t ny = (int16_t)(yn[x] + ia__mulhi((int16_t)((yn[x + 1] - yn[x]) * 2), ax));
            int16_t vx = (int16_t)((x0[x] + ia__mulhi((int16_t)((nx - x0[x]) * 2), ay)) & mask[x]);
            int16_t vy = (int16_t)((y0[x] + ia__mulhi((int16_t)((ny - y0[x]) * 2), ay)) & mask[x]);
            wi[x] = (int16_t)(i0[x] + ia__mulhi((int16_t)((ni - i0[x]) * 2), ay));
            wx[x] = vx;
            wy[x] = vy;
            i1[x] = ni;
            x1[x] = nx;
            y1[x] = ny;
            r11 += vx * vx;
            r12 += vx * vy;
            r22 += vy * vy;
        }
        q11 = r11;
        q12 = r12;
        q22 = r22;
        if (wr) {
            /* Weighted gradients (|w g| <= |g|) replace the plain ones: b and
             * G both use them, so the iterations cost nothing more.  A second
             * short pass keeps the first within the registers; the local copy
             * of the weights keeps the vectoriser's alias checks few. */
            memcpy(wrow, wr + y * pitch, sizeof(int16_t) * (size_t)pitch);
            r11 = r12 = r22 = 0;
            for (x = 0; x < pitch; x++) {
                int16_t vx = wx[x], vy = wy[x];
                int16_t ux = ia__mulhi((int16_t)(vx * 2), wrow[x]), uy = ia__mulhi((int16_t)(vy * 2), wrow[x]);
                wx[x] = ux;
                wy[x] = uy;
                r11 += vx * ux;
                r12 += vx * uy;
                r22 += vy * uy;
            }
        }
        a11 += r11;
        a12 += r12;
        a22 += r22;
        u11 += q11;
        u12 += q12;
        u22 += q22;
        s = sn;
        gxr = xn;
        gyr = yn;
    }
    g[0] = a11;
    g[1] = a12;
    g[2] = a22;
    g[3] = u11;
    g[4] = u12;
    g[5] = u22;
}

/* Mismatch vector b at next: b = sum d [Ix; Iy], d = J(next) - I(prev),
 * with the vertical half of the bilinear step between the horizontally
 * interpolated rows h0 and h1.  The next row's horizontal step is computed
 * in the same pass, so every J row is interpolated horizontally once, not
 * twice.  Row sums are int32 (see the bound above), the window's int64. */
IA__NOINLINE static void ia__lk_mismatch(const int16_t *jw, int stride, const ia__bilin *bl, int win,
                                         const ia__lk_win *wd, int64_t b[2])
{
    const int pitch = IA__LK_PITCH(win);
    const int16_t ax = bl->ax, ay = bl->ay;
    int16_t hbuf[2][IA__LK_PITCH_MAX];
    const int16_t *r = jw + (ptrdiff_t)bl->iy * stride + bl->ix;
    int64_t b1 = 0, b2 = 0;
    int x, y;
    ia__lk_hlerp(r, ax, pitch, hbuf[0]);
    for (y = 0; y < win; y++) {
        const int16_t *restrict h0 = hbuf[y & 1];
        int16_t *restrict hn = hbuf[(y + 1) & 1];
        const int16_t *restrict wi = wd->i + y * pitch, *restrict wx = wd->gx + y * pitch,
                                *restrict wy = wd->gy + y * pitch;
        const int16_t *restrict rn = r + stride;
        int32_t s1 = 0, s2 = 0;
        for (x = 0; x < pitch; x++) {
            int16_t h1 = (int16_t)(rn[x] + ia__mulhi((int16_t)((rn[x + 1] - rn[x]) * 2), ax));
            int16_t d = (int16_t)(h0[x] + ia__mulhi((int16_t)((h1 - h0[x]) * 2), ay) - wi[x]);
            hn[x] = h1;
            s1 += d * wx[x];
            s2 += d * wy[x];
        }
        b1 += s1;
        b2 += s2;
        r = rn;
    }
    b[0] = b1;
    b[1] = b2;
}

/* Sum of |d| over the real window (the error OpenCV reports, times
 * 2^IBITS win^2); padding columns are masked out. */
static int64_t ia__lk_sad(const int16_t *jw, int stride, const ia__bilin *bl, int win,
                          const ia__lk_win *wd)
{
    const int pitch = IA__LK_PITCH(win);
    const int16_t ay = bl->ay;
    int16_t h[2][IA__LK_PITCH_MAX], mask[IA__LK_PITCH_MAX];
    const int16_t *r = jw + (ptrdiff_t)bl->iy * stride + bl->ix;
    int64_t e = 0;
    int x, y;
    for (x = 0; x < pitch; x++) mask[x] = (int16_t)(x < win ? -1 : 0);
    ia__lk_hlerp(r, bl->ax, pitch, h[0]);
    for (y = 0; y < win; y++) {
        const int16_t *restrict wi = wd->i + y * pitch, *restrict h0 = h[y & 1], *restrict h1 = h[(y + 1) & 1];
        int32_t re = 0; /* <= 32 * 16320 */
        r += stride;
        ia__lk_hlerp(r, bl->ax, pitch, h[(y + 1) & 1]);
        for (x = 0; x < pitch; x++) {
            int16_t v = (int16_t)((h0[x] + ia__mulhi((int16_t)((h1[x] - h0[x]) * 2), ay) - wi[x]) & mask[x]);
            re += v < 0 ? -v : v;
        }
        e += re;
    }
    return e;
}

/* Is the window with top-left (ix, iy) inside the pyramid border?  As
 * OpenCV: the top-left may sit up to a window outside the image. */
static int ia__lk_inside(const ia_image *im, int ix, int iy, int win)
{
    return ix >= -win && ix < im->width && iy >= -win && iy < im->height;
}

/* The 2x2 system of one level, normalised for the integer solve. */
typedef struct ia__lk_sys {
    int64_t a11, a12, a22, det; /* G >> gs */
    int gs;
} ia__lk_sys;

/* Normalise a symmetric 2x2 [a11 a12; a12 a22] to 31 bits; returns the
 * shift and writes the determinant (< 2^62). */
static int ia__lk_norm2(const int64_t *g, int64_t *a11, int64_t *a12, int64_t *a22, int64_t *det)
{
    int64_t m = IA__MAX(IA__MAX(g[0], g[2]), IA__ABS(g[1]));
    int gs = IA__MAX(0, ia__bits64((uint64_t)m) - 31);
    *a11 = g[0] >> gs;
    *a12 = g[1] >> gs;
    *a22 = g[2] >> gs;
    *det = *a11 * *a22 - *a12 * *a12;
    return gs;
}

/* Returns 0 when the (weighted) system is degenerate, or when the window
 * has too little texture: the smallest eigenvalue of its unweighted mean
 * gradient matrix below the threshold (OpenCV's test, so weighting never
 * changes which points are kept). */
static int ia__lk_system(const int64_t g[6], int win, ia_fix min_eig, ia__lk_sys *s)
{
    int64_t a11, a12, a22, det, tr, disc, lam;
    int gs;
    s->gs = ia__lk_norm2(g, &s->a11, &s->a12, &s->a22, &s->det);
    if (s->det <= 0) return 0;
    gs = ia__lk_norm2(g + 3, &a11, &a12, &a22, &det);
    if (det <= 0) return 0;
    /* lambda_min = 2 det / (tr + sqrt((a11 - a22)^2 + 4 a12^2)), the stable
     * form of (tr - sqrt(tr^2 - 4 det)) / 2; all terms < 2^63. */
    tr = a11 + a22;
    disc = (int64_t)ia__isqrt64((uint64_t)((a11 - a22) * (a11 - a22)) + (uint64_t)(4 * a12 * a12));
    lam = (int64_t)(((uint64_t)det * 2) / (uint64_t)(tr + disc + 1));
    /* G = 1024 sum g g^T (Scharr's factor 32 squared); the threshold is on
     * lambda(G) / (1024 win^2) in Q16.16: lam 2^gs 2^16 < min_eig 1024 win^2,
     * i.e. lam 2^gs 64 < min_eig win^2 (both sides < 2^42). */
#ifdef INVANIM_FLOAT
    if ((double)lam * (double)((int64_t)1 << gs) * 64.0 < (double)min_eig * 65536.0 * win * win)
        return 0;
#else
    if ((lam << gs) * 64 < (int64_t)min_eig * win * win) return 0;
#endif
    return 1;
}

/* Step = G^-1 b in pixels.  b is scaled like G times 2^(IBITS - 5) (the
 * window intensities carry IBITS fractional bits, Scharr gradients 5). */
static void ia__lk_step(const ia__lk_sys *s, const int64_t b[2], ia_fix *dx, ia_fix *dy)
{
    int64_t m = IA__MAX(IA__ABS(b[0]), IA__ABS(b[1]));
    int bs = IA__MAX(0, ia__bits64((uint64_t)m) - 31);
    int64_t b1 = b[0] >> bs, b2 = b[1] >> bs;
    int64_t nx = s->a12 * b2 - s->a22 * b1, ny = s->a12 * b1 - s->a11 * b2;
    /* True step = n / det * 2^(bs - gs) / 2^(IBITS - 5). */
    int sh = bs - s->gs - (IA__LK_IBITS - 5);
#ifdef INVANIM_FLOAT
    double k = (sh >= 0 ? (double)((int64_t)1 << sh) : 1.0 / (double)((int64_t)1 << -sh)) / (double)s->det;
    *dx = (ia_fix)((double)nx * k);
    *dy = (ia_fix)((double)ny * k);
#else
    int32_t qx = ia__div64_q16(nx, s->det), qy = ia__div64_q16(ny, s->det);
    if (sh >= 0) {
        *dx = ia__sat32((int64_t)qx << sh);
        *dy = ia__sat32((int64_t)qy << sh);
    } else {
        *dx = (ia_fix)ia__rshift_round(qx, -sh);
        *dy = (ia_fix)ia__rshift_round(qy, -sh);
    }
#endif
}

static ia_fix ia__fix_scale_pow2(ia_fix v, int e) /* v * 2^e, e in -8..8 */
{
#ifdef INVANIM_FLOAT
    return e >= 0 ? v * (float)(1 << e) : v / (float)(1 << -e);
#else
    return e >= 0 ? ia__sat32((int64_t)v * ((int64_t)1 << e)) : (ia_fix)ia__rshift_round(v, -e);
#endif
}

static ia_fix ia__fix_abs(ia_fix v) { return v < 0 ? -v : v; }

/* What every point of one ia_lk_track call shares. */
typedef struct ia__lk_ctx {
    const ia_pyramid *prev, *next;
    const ia_lk_params *p;
    int levels, win;
    ia_fix half;
#ifdef INVANIM_FLOAT
    double eps2;
#else
    int64_t eps2;
#endif
} ia__lk_ctx;

/* Track one point through the levels, coarse to fine, with the window
 * weights wr at the two finest levels (NULL: uniform).  Returns 1 when
 * tracked; wd then holds the level-0 window and *top the final window
 * top-left (for the error). */
static int ia__lk_point(const ia__lk_ctx *c, ia_point p0, ia_point guess, const int16_t *wr,
                        ia__lk_win *wd, ia_point *out, ia_point *top)
{
    static const ia_fix half_osc = IA_FIX(0.01); /* OpenCV's oscillation test */
    ia_fix nx = 0, ny = 0; /* estimate at the current level, window top-left */
    int ok = 1, l;
        for (l = c->levels - 1; l >= 0; l--) {
        const ia_image *im = &c->prev->img[l], *jm = &c->next->img[l];
        ia_fix px = ia_fix_sub(ia__fix_scale_pow2(p0.x, -l), c->half);
        ia_fix py = ia_fix_sub(ia__fix_scale_pow2(p0.y, -l), c->half);
        ia__bilin bl;
        ia__lk_sys sys;
        int64_t g[6];
        ia_fix pdx = 0, pdy = 0;
        int j;
        if (l == c->levels - 1) {
            if (c->p->flags & IA_LK_USE_INITIAL) {
                nx = ia_fix_sub(ia__fix_scale_pow2(guess.x, -l), c->half);
                ny = ia_fix_sub(ia__fix_scale_pow2(guess.y, -l), c->half);
            } else {
                nx = px;
                ny = py;
            }
        } else {
            /* (n + half) * 2 - half: the c->window top-left at the finer level. */
            nx = ia_fix_sub(ia__fix_scale_pow2(ia_fix_add(nx, c->half), 1), c->half);
            ny = ia_fix_sub(ia__fix_scale_pow2(ia_fix_add(ny, c->half), 1), c->half);
        }
        ia__bilin_make(&bl, px, py);
        if (!ia__lk_inside(im, bl.ix, bl.iy, c->win)) {
            if (l == 0) ok = 0;
            continue;
        }
        ia__lk_prepare(c->prev->wide[l], c->prev->ix[l], c->prev->iy[l], c->prev->stride16[l], &bl, c->win,
                       l > 1 ? NULL : wr, wd, g);
        if (!ia__lk_system(g, c->win, c->p->min_eig, &sys)) {
            if (l == 0) ok = 0;
            continue;
        }
        for (j = 0; j < c->p->max_iters; j++) {
            int64_t b[2];
            ia_fix dx, dy;
            ia__bilin_make(&bl, nx, ny);
            if (!ia__lk_inside(jm, bl.ix, bl.iy, c->win)) {
                if (l == 0) ok = 0;
                break;
            }
            ia__lk_mismatch(c->next->wide[l], c->next->stride16[l], &bl, c->win, wd, b);
            ia__lk_step(&sys, b, &dx, &dy);
            nx = ia_fix_add(nx, dx);
            ny = ia_fix_add(ny, dy);
            /* Above level 0 the estimate is only a start for the finer
             * level, so 4 eps is precise enough there (16 eps^2). */
#ifdef INVANIM_FLOAT
            if ((double)dx * dx + (double)dy * dy <= (l ? 16 * c->eps2 : c->eps2)) break;
#else
            if ((int64_t)dx * dx + (int64_t)dy * dy <= (l ? 16 * c->eps2 : c->eps2)) break;
#endif
            if (j > 0 && ia__fix_abs(ia_fix_add(dx, pdx)) < half_osc &&
                ia__fix_abs(ia_fix_add(dy, pdy)) < half_osc) {
                /* Oscillating around the optimum: settle halfway. */
                nx = ia_fix_sub(nx, ia__fix_scale_pow2(dx, -1));
                ny = ia_fix_sub(ny, ia__fix_scale_pow2(dy, -1));
                break;
            }
            pdx = dx;
            pdy = dy;
        }
        if (!ok) break;
    }
    out->x = ia_fix_add(nx, c->half);
    out->y = ia_fix_add(ny, c->half);
    if (ok) {
        /* The result must lie in the image, whose pixels (centres at
         * integers) cover [-0.5, w - 0.5) x [-0.5, h - 0.5); OpenCV would
         * return points up to a window outside it as tracked. */
        const ia_image *im0 = &c->next->img[0];
#ifdef INVANIM_FLOAT
        if (out->x < -0.5f || out->y < -0.5f ||
            out->x >= (ia_fix)im0->width - 0.5f || out->y >= (ia_fix)im0->height - 0.5f)
            ok = 0;
#else
        if (out->x < -IA_FIX_ONE / 2 || out->y < -IA_FIX_ONE / 2 ||
            out->x >= ia_fix_from_int(im0->width) - IA_FIX_ONE / 2 ||
            out->y >= ia_fix_from_int(im0->height) - IA_FIX_ONE / 2)
            ok = 0;
#endif
    }
    top->x = nx;
    top->y = ny;
    return ok;
}

ia_status ia_lk_track(const ia_pyramid *prev, const ia_pyramid *next, const ia_point *prev_pts,
                      ia_point *next_pts, uint8_t *status, ia_fix *err, int n,
                      const ia_lk_params *p)
{
    ia__lk_ctx c;
    ia__lk_win wd;
    int16_t wr[IA__LK_WIN_MAX * IA__LK_PITCH_MAX];
    int levels, i, l, win, uniform;
    ia_fix half;
#ifdef INVANIM_FLOAT
    double eps2;
#else
    int64_t eps2;
#endif
    if (!prev || !next || !p || (n > 0 && (!prev_pts || !next_pts || !status)) || n < 0)
        return IA_ERR_ARG;
    win = p->win;
    if (win < 3 || win > INVANIM_LK_MAX_WIN || (win & 1) == 0 || p->max_level < 0 ||
        p->max_level >= INVANIM_MAX_LEVELS || p->max_iters < 1 || p->eps < 0)
        return IA_ERR_ARG;
    if (prev->border < IA_PYR_BORDER(win) || next->border < IA_PYR_BORDER(win)) return IA_ERR_ARG;
    levels = IA__MIN(IA__MIN(prev->levels, next->levels), p->max_level + 1);
    if (levels < 1) return IA_ERR_ARG;
    for (l = 0; l < levels; l++) {
        if (!prev->ix[l] || !prev->iy[l]) return IA_ERR_ARG;
        if (prev->img[l].width != next->img[l].width || prev->img[l].height != next->img[l].height)
            return IA_ERR_ARG;
    }
    /* Window weights: separable parabolic (Epanechnikov) 1 - u^2, u the
     * distance from the centre over (win + 1) / 2, exact in Q0.15.  They
     * favour the pixels nearest the point, so windows straddling a motion
     * boundary or a change of flow are less biased than with OpenCV's uniform
     * window (IA_LK_UNIFORM keeps that). */
    uniform = (p->flags & IA_LK_UNIFORM) != 0;
    if (!uniform) {
        const int c = (win - 1) / 2, r2 = (c + 1) * (c + 1), pitch = IA__LK_PITCH(win);
        int16_t w1[IA__LK_PITCH_MAX];
        int x, y;
        for (x = 0; x < pitch; x++)
            w1[x] = (int16_t)(x < win ? ((int32_t)(r2 - (x - c) * (x - c)) * 32767 + r2 / 2) / r2 : 0);
        for (y = 0; y < win; y++)
            for (x = 0; x < pitch; x++) wr[y * pitch + x] = (int16_t)((w1[x] * w1[y]) >> 15);
    }
#ifdef INVANIM_FLOAT
    half = (ia_fix)(win - 1) * 0.5f;
    eps2 = (double)p->eps * (double)p->eps;
#else
    half = (ia_fix)((win - 1) << 15);
    eps2 = (int64_t)p->eps * p->eps; /* Q32.32 */
#endif

    c.prev = prev;
    c.next = next;
    c.p = p;
    c.levels = levels;
    c.win = win;
    c.half = half;
    c.eps2 = eps2;
    for (i = 0; i < n; i++) {
        ia_point top, guess = next_pts[i]; /* read before it is overwritten */
        int ok = ia__lk_point(&c, prev_pts[i], guess, uniform ? NULL : wr, &wd, &next_pts[i], &top);
        /* A point the weighted window loses gets a second chance with the
         * uniform one (OpenCV's model), so weighting never loses a point
         * the plain tracker keeps; this costs time only on lost points. */
        if (!ok && !uniform) {
            ia_point out;
            ok = ia__lk_point(&c, prev_pts[i], guess, NULL, &wd, &out, &top);
            if (ok) next_pts[i] = out;
        }
        if (ok && err) {
            ia__bilin bl;
            int64_t sad;
            ia__bilin_make(&bl, top.x, top.y);
            sad = ia__lk_sad(next->wide[0], next->stride16[0], &bl, win, &wd);
            /* Mean |d| in gray levels: sad / (2^IBITS win^2). */
#ifdef INVANIM_FLOAT
            err[i] = (ia_fix)((double)sad / (double)((1 << IA__LK_IBITS) * win * win));
#else
            err[i] = ia__div64_q16(sad, (int64_t)(1 << IA__LK_IBITS) * win * win);
#endif
        } else if (err) {
            err[i] = 0;
        }
        status[i] = (uint8_t)ok;
    }
    return IA_OK;
}
