/*
 * tests/test_images.c - the image section of the core: Gaussian pyramid,
 * Scharr derivatives, bilinear sampling, and the pyramid's memory layout.
 *
 * Truths: direct evaluation of the definitions here (the 5x5 binomial
 * kernel applied in 2-D with reflect-101 borders, rounded once; the Scharr
 * stencils; bilinear interpolation of a ramp, which is exact), and OpenCV's
 * cv2.pyrDown bit for bit when /usr/bin/python3 has cv2 (skipped otherwise).
 */
#include <stdint.h>
#include <unistd.h>

#include "test.h"
#include "ia_pnm.h"

#define IA__T_MIN(a, b) ((a) < (b) ? (a) : (b))

static int refl(int i, int n)
{
    if (n == 1) return 0;
    while (i < 0 || i >= n) {
        if (i < 0) i = -i;
        if (i >= n) i = 2 * n - 2 - i;
    }
    return i;
}

static uint32_t rng = 2463534242u;
static uint32_t next_u32(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* A textured test image with sharp edges and noise. */
static void make_image(uint8_t *p, int w, int h, int stride)
{
    int x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double v = 128 + 60 * sin(x * 0.37 + y * 0.11) + 40 * cos(x * 0.05 - y * 0.23);
            v += (double)(next_u32() % 41) - 20;
            if ((x / 7 + y / 5) % 3 == 0) v = 255 - v;
            p[y * stride + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
        }
}

/* pyrDown from its definition: 2-D 5x5 kernel, reflect-101, one rounding. */
static void ref_pyr_down(const uint8_t *s, int w, int h, int ss, uint8_t *d, int dw, int dh)
{
    static const int k[5] = {1, 4, 6, 4, 1};
    int x, y, i, j;
    for (y = 0; y < dh; y++)
        for (x = 0; x < dw; x++) {
            int acc = 0;
            for (j = -2; j <= 2; j++)
                for (i = -2; i <= 2; i++)
                    acc += k[j + 2] * k[i + 2] * s[refl(2 * y + j, h) * ss + refl(2 * x + i, w)];
            d[y * dw + x] = (uint8_t)((acc + 128) >> 8);
        }
}

static void check_scharr_at(const uint8_t *p, int w, int h, int stride, int x, int y, int gx, int gy,
                            int *bad)
{
#define P(xx, yy) ((int)p[refl(yy, h) * stride + refl(xx, w)])
    int ex = 3 * (P(x + 1, y - 1) - P(x - 1, y - 1)) + 10 * (P(x + 1, y) - P(x - 1, y)) +
             3 * (P(x + 1, y + 1) - P(x - 1, y + 1));
    int ey = 3 * (P(x - 1, y + 1) - P(x - 1, y - 1)) + 10 * (P(x, y + 1) - P(x, y - 1)) +
             3 * (P(x + 1, y + 1) - P(x + 1, y - 1));
#undef P
    if (ex != gx || ey != gy) {
        if (*bad < 5)
            fprintf(stderr, "  scharr (%d,%d): got (%d,%d), want (%d,%d)\n", x, y, gx, gy, ex, ey);
        (*bad)++;
    }
}

static void test_pyramid_definition(void)
{
    static const int sizes[][2] = {{64, 48}, {65, 49}, {101, 37}, {320, 240}, {33, 33}, {640, 480}};
    static const int wins[] = {3, 9, 21, 31};
    size_t si;
    for (si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
        int w = sizes[si][0], h = sizes[si][1], stride = w + 3, wi;
        uint8_t *img = (uint8_t *)malloc((size_t)stride * h);
        make_image(img, w, h, stride);
        for (wi = 0; wi < 4; wi++) {
            int win = wins[wi], l, x, y, bad = 0, badd = 0, badw = 0, badb = 0;
            const int nl = IA__T_MIN(5, INVANIM_MAX_LEVELS);
            size_t bytes;
            if (win > INVANIM_LK_MAX_WIN) continue; /* a small-board option set */
            bytes = ia_pyramid_bytes(w, h, nl, win, IA_PYR_DERIVS);
            void *mem = malloc(bytes);
            ia_pyramid pyr;
            ia_image src = {img, w, h, stride};
            uint8_t *ref = NULL, *prev_level = NULL;
            int pw = w, ph = h, pstride = stride;
            CHECK(bytes > 0 && bytes <= IA_PYRAMID_DERIV_BYTES(w, h, nl, win));
            CHECK_EQ_INT(ia_pyramid_build(&pyr, &src, nl, win, IA_PYR_DERIVS, mem, bytes), IA_OK);
            CHECK(pyr.levels >= 1 && pyr.border == IA_PYR_BORDER(win));
            prev_level = img;
            for (l = 0; l < pyr.levels; l++) {
                const ia_image *im = &pyr.img[l];
                int lw = l == 0 ? w : (pw + 1) / 2, lh = l == 0 ? h : (ph + 1) / 2, b = pyr.border;
                CHECK_EQ_INT(im->width, lw);
                CHECK_EQ_INT(im->height, lh);
                if (l > 0) {
                    free(ref);
                    ref = (uint8_t *)malloc((size_t)lw * lh);
                    ref_pyr_down(prev_level, pw, ph, pstride, ref, lw, lh);
                }
                for (y = 0; y < lh; y++)
                    for (x = 0; x < lw; x++) {
                        int want = l == 0 ? img[y * stride + x] : ref[y * lw + x];
                        if (im->data[y * im->stride + x] != want) bad++;
                    }
                /* Border: reflect-101 of the level; wide = 64 x pixel over the
                 * whole padded level; derivatives = Scharr inside, 0 outside. */
                for (y = -b; y < lh + b; y++)
                    for (x = -b; x < lw + b; x++) {
                        int pix = im->data[(ptrdiff_t)y * im->stride + x];
                        int want = im->data[refl(y, lh) * im->stride + refl(x, lw)];
                        int16_t gx = pyr.ix[l][(ptrdiff_t)y * pyr.stride16[l] + x];
                        int16_t gy = pyr.iy[l][(ptrdiff_t)y * pyr.stride16[l] + x];
                        if (pix != want) badb++;
                        if (pyr.wide[l][(ptrdiff_t)y * pyr.stride16[l] + x] != 64 * pix) badw++;
                        if (x >= 0 && y >= 0 && x < lw && y < lh)
                            check_scharr_at(im->data, lw, lh, im->stride, x, y, gx, gy, &badd);
                        else if (gx != 0 || gy != 0)
                            badd++;
                    }
                if (prev_level != img) free(prev_level);
                prev_level = (uint8_t *)malloc((size_t)lw * lh);
                for (y = 0; y < lh; y++) memcpy(prev_level + (size_t)y * lw, im->data + (ptrdiff_t)y * im->stride, (size_t)lw);
                pw = lw;
                ph = lh;
                pstride = lw;
            }
            CHECK_MSG(bad == 0, "%dx%d win %d: %d pyramid pixels differ from the 5x5 definition", w, h,
                      win, bad);
            CHECK_MSG(badb == 0, "%dx%d win %d: %d border pixels are not reflect-101", w, h, win, badb);
            CHECK_MSG(badw == 0, "%dx%d win %d: %d wide samples are not 64 x pixel", w, h, win, badw);
            CHECK_MSG(badd == 0, "%dx%d win %d: %d derivative samples wrong", w, h, win, badd);
            /* Levels stop while the next would not exceed the window. */
            if (pyr.levels < nl) {
                int nw = (pyr.img[pyr.levels - 1].width + 1) / 2, nh = (pyr.img[pyr.levels - 1].height + 1) / 2;
                CHECK(nw <= win || nh <= win);
            }
            if (prev_level != img) free(prev_level);
            free(ref);
            free(mem);
        }
        free(img);
    }
    {
        /* Errors: too little memory, bad arguments. */
        uint8_t img[40 * 30];
        ia_image src = {img, 40, 30, 40};
        ia_pyramid pyr;
        size_t bytes = ia_pyramid_bytes(40, 30, 2, 5, 0);
        void *mem = malloc(bytes);
        memset(img, 7, sizeof img);
        CHECK_EQ_INT(ia_pyramid_build(&pyr, &src, 2, 5, 0, mem, bytes - 1), IA_ERR_NOMEM);
        CHECK_EQ_INT(ia_pyramid_build(&pyr, &src, 2, 4, 0, mem, bytes), IA_ERR_ARG);
        CHECK_EQ_INT(ia_pyramid_build(&pyr, &src, 0, 5, 0, mem, bytes), IA_ERR_ARG);
        CHECK_EQ_INT(ia_pyramid_build(&pyr, &src, INVANIM_MAX_LEVELS + 1, 5, 0, mem, bytes), IA_ERR_ARG);
        CHECK_EQ_INT(ia_pyramid_build(&pyr, NULL, 2, 5, 0, mem, bytes), IA_ERR_ARG);
        src.stride = 39;
        CHECK_EQ_INT(ia_pyramid_build(&pyr, &src, 2, 5, 0, mem, bytes), IA_ERR_ARG);
        CHECK_EQ_INT((long)ia_pyramid_bytes(INVANIM_MAX_IMAGE_DIM + 1, 10, 1, 5, 0), 0);
        CHECK_EQ_INT((long)ia_pyramid_bytes(0, 10, 1, 5, 0), 0);
        free(mem);
    }
}

static void test_scharr_public(void)
{
    static const int sizes[][2] = {{1, 1}, {2, 3}, {17, 9}, {64, 64}};
    size_t si;
    for (si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
        int w = sizes[si][0], h = sizes[si][1], x, y, bad = 0, maxabs = 0;
        uint8_t *img = (uint8_t *)malloc((size_t)w * h);
        int16_t *gx = (int16_t *)malloc(sizeof *gx * (size_t)(w + 5) * h);
        int16_t *gy = (int16_t *)malloc(sizeof *gy * (size_t)(w + 5) * h);
        ia_image src = {img, w, h, w};
        make_image(img, w, h, w);
        ia_scharr(&src, gx, gy, w + 5);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                check_scharr_at(img, w, h, w, x, y, gx[y * (w + 5) + x], gy[y * (w + 5) + x], &bad);
                if (abs(gx[y * (w + 5) + x]) > maxabs) maxabs = abs(gx[y * (w + 5) + x]);
            }
        CHECK_MSG(bad == 0, "ia_scharr %dx%d: %d wrong", w, h, bad);
        CHECK(maxabs <= 16 * 255);
        free(img);
        free(gx);
        free(gy);
    }
    {
        /* The documented scale: a ramp of slope g gives Ix = 32 g. */
        uint8_t img[16 * 8];
        int16_t gx[16 * 8], gy[16 * 8];
        ia_image src = {img, 16, 8, 16};
        int x, y;
        for (y = 0; y < 8; y++)
            for (x = 0; x < 16; x++) img[y * 16 + x] = (uint8_t)(10 + 3 * x + 5 * y);
        ia_scharr(&src, gx, gy, 16);
        CHECK_EQ_INT(gx[3 * 16 + 7], 32 * 3);
        CHECK_EQ_INT(gy[3 * 16 + 7], 32 * 5);
        /* Extreme: a 0/255 step gives the bound 16 * 255. */
        for (y = 0; y < 8; y++)
            for (x = 0; x < 16; x++) img[y * 16 + x] = (uint8_t)(x < 8 ? 0 : 255);
        ia_scharr(&src, gx, gy, 16);
        CHECK_EQ_INT(gx[4 * 16 + 7], 16 * 255);
        CHECK_EQ_INT(gx[4 * 16 + 8], 16 * 255);
        CHECK_EQ_INT(gx[4 * 16 + 3], 0);
    }
}

static void test_sample(void)
{
    /* Bilinear interpolation reproduces a ramp exactly (up to the 14-bit
     * weights): I = 3 x + 2 y + 5 on a 64x48 image. */
    uint8_t img[64 * 48];
    ia_image im = {img, 64, 48, 64};
    int x, y, k;
    double maxerr = 0;
    for (y = 0; y < 48; y++)
        for (x = 0; x < 64; x++) img[y * 64 + x] = (uint8_t)(3 * x / 2 + 2 * y + 5);
    for (k = 0; k < 5000; k++) {
        double fx = (next_u32() % 6200) / 100.0, fy = (next_u32() % 4600) / 100.0;
        double x0 = floor(fx), y0 = floor(fy), a = fx - x0, c = fy - y0;
        int ix = (int)x0, iy = (int)y0;
        double want = (1 - a) * (1 - c) * img[iy * 64 + ix] + a * (1 - c) * img[iy * 64 + ix + 1] +
                      (1 - a) * c * img[(iy + 1) * 64 + ix] + a * c * img[(iy + 1) * 64 + ix + 1];
        double got = ia_fix_to_double(ia_image_sample(&im, ia_fix_from_double(fx), ia_fix_from_double(fy)));
        if (fabs(got - want) > maxerr) maxerr = fabs(got - want);
    }
    /* 14-bit weights on values <= 255: error <= 255 * 2 * 2^-15 + rounding. */
    CHECK_MSG(maxerr <= 0.02, "ia_image_sample max error %.4f", maxerr);
    /* Clamped outside the image; exact at pixel centres. */
    CHECK_NEAR(ia_fix_to_double(ia_image_sample(&im, ia_fix_from_int(-5), ia_fix_from_int(-7))), img[0], 1e-9);
    CHECK_NEAR(ia_fix_to_double(ia_image_sample(&im, ia_fix_from_int(100), ia_fix_from_int(3))),
               img[3 * 64 + 63], 1e-9);
    CHECK_NEAR(ia_fix_to_double(ia_image_sample(&im, ia_fix_from_int(10), ia_fix_from_int(20))),
               img[20 * 64 + 10], 1e-9);
    ORACLE("sample_maxerr_small", maxerr < 0.02, 0);
}

/* OpenCV's pyrDown, bit for bit, when python3-opencv is installed. */
static void test_pyr_vs_opencv(void)
{
    const char *b = getenv("IA_BUILD") ? getenv("IA_BUILD") : "build";
    char in[512], out[512], cmd[2048], emsg[IA_ERRMSG];
    int w = 157, h = 93, l, x, y, bad = 0;
    uint8_t *img = (uint8_t *)malloc((size_t)w * h);
    ia_pyramid pyr;
    size_t bytes = ia_pyramid_bytes(w, h, IA__T_MIN(4, INVANIM_MAX_LEVELS), 5, 0);
    void *mem = malloc(bytes);
    ia_image src = {img, w, h, w};
    make_image(img, w, h, w);
    snprintf(in, sizeof in, "%s/test_images_in.%d.pgm", b, (int)getpid());
    if (ia_pnm_write(in, img, w, h, 1, w, 0, emsg, sizeof emsg) != IA_OK) {
        /* Not what is under test here (test_ports is): e.g. semihosting. */
        SKIP("pyrDown comparison with OpenCV: %s", emsg);
        free(mem);
        free(img);
        return;
    }
    CHECK_EQ_INT(ia_pyramid_build(&pyr, &src, IA__T_MIN(4, INVANIM_MAX_LEVELS), 5, 0, mem, bytes), IA_OK);
    for (l = 1; l < pyr.levels; l++) {
        ia_pnm ref;
        snprintf(out, sizeof out, "%s/test_images_cv%d.%d.pgm", b, l, (int)getpid());
        snprintf(cmd, sizeof cmd,
                 "/usr/bin/python3 -c \"import cv2,sys\nimg=cv2.imread(sys.argv[1],0)\n"
                 "for i in range(%d): img=cv2.pyrDown(img)\ncv2.imwrite(sys.argv[2],img)\" %s %s "
                 "2>/dev/null",
                 l, in, out);
        if (system(cmd) != 0) {
            SKIP("no cv2 in /usr/bin/python3: pyrDown comparison with OpenCV");
            break;
        }
        if (ia_pnm_read_gray(out, &ref, emsg, sizeof emsg) != IA_OK) {
            CHECK_MSG(0, "%s", emsg);
            break;
        }
        CHECK_EQ_INT(ref.width, pyr.img[l].width);
        CHECK_EQ_INT(ref.height, pyr.img[l].height);
        if (ref.width == pyr.img[l].width && ref.height == pyr.img[l].height)
            for (y = 0; y < ref.height; y++)
                for (x = 0; x < ref.width; x++)
                    if (ref.pixels[y * ref.width + x] != pyr.img[l].data[y * pyr.img[l].stride + x]) bad++;
        CHECK_MSG(bad == 0, "level %d: %d pixels differ from cv2.pyrDown", l, bad);
        ia_pnm_free(&ref);
        remove(out);
    }
    remove(in);
    free(mem);
    free(img);
}

int main(void)
{
    TEST_BEGIN("test_images");
    test_pyramid_definition();
    test_scharr_public();
    test_sample();
    test_pyr_vs_opencv();
    return TEST_END();
}
