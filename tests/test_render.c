/*
 * tests/test_render.c - body shape and renderer (issue 3, items 5-6).
 *
 * Independent truths: an exact ray-capsule intersection computed here in
 * double (coverage and depth of a single capsule), geometry (occlusion
 * order, the projected shift of a translated body), the projection of the
 * joints (stick figure), and the float build (ORACLE).
 */
#include "test.h"

#define W 320
#define H 240

static uint8_t img[W * H], img2[W * H];
static int32_t zb[W * H], zb2[W * H];

static ia_fix fx(double d) { return ia_fix_from_double(d); }

/* A chain of n nodes (node 0 the root, node i child of i-1, the last an
 * End Site) with world transforms set by hand at the given positions. */
static void chain(ia_skeleton *s, ia_xform *world, int n, const double *pos)
{
    int i;
    memset(s, 0, sizeof *s);
    s->njoints = n;
    for (i = 0; i < n; i++) {
        snprintf(s->j[i].name, sizeof s->j[i].name, "n%d", i);
        s->j[i].parent = (int16_t)(i - 1);
        s->j[i].end_site = (uint8_t)(i == n - 1);
        ia_xform_identity(&world[i]);
        world[i].t = ia_vec3_make(fx(pos[3 * i]), fx(pos[3 * i + 1]), fx(pos[3 * i + 2]));
        if (i) s->j[i].offset = ia_vec3_sub(world[i].t, world[i - 1].t);
    }
}

static void camera(ia_camera *c, double f)
{
    c->f = fx(f);
    c->cx = fx(160);
    c->cy = fx(120);
    c->width = W;
    c->height = H;
    ia_xform_identity(&c->world_to_cam);
}

/* Nearest ray parameter (= depth, the ray's z is 1) of the ray t*d hitting
 * a capsule A-B of radius r; -1 when it misses. */
static double ray_capsule(const double d[3], const double a[3], const double b[3], double r)
{
    double u[3], len = 0, best = -1, du = 0, au = 0, dp[3], ap[3], qa = 0, qb = 0, qc = 0, disc;
    int i, e;
    for (i = 0; i < 3; i++) { u[i] = b[i] - a[i]; len += u[i] * u[i]; }
    len = sqrt(len);
    for (i = 0; i < 3; i++) { u[i] /= len; du += d[i] * u[i]; au += a[i] * u[i]; }
    for (i = 0; i < 3; i++) {
        dp[i] = d[i] - du * u[i];
        ap[i] = au * u[i] - a[i];
        qa += dp[i] * dp[i]; qb += 2 * dp[i] * ap[i]; qc += ap[i] * ap[i];
    }
    qc -= r * r;
    disc = qb * qb - 4 * qa * qc;
    if (disc >= 0 && qa > 0) {
        double t = (-qb - sqrt(disc)) / (2 * qa), s = t * du - au;
        if (t > 0 && s >= 0 && s <= len) best = t;
    }
    for (e = 0; e < 2; e++) {
        const double *c = e ? b : a;
        double dc = 0, dd = 0, cc = 0, t;
        for (i = 0; i < 3; i++) { dc += d[i] * c[i]; dd += d[i] * d[i]; cc += c[i] * c[i]; }
        disc = dc * dc - dd * (cc - r * r);
        if (disc < 0) continue;
        t = (dc - sqrt(disc)) / dd;
        if (t > 0 && (best < 0 || t < best)) best = t;
    }
    return best;
}

static double zdepth(int32_t z) { return IA_RENDER_ZSCALE / (double)z; }

static void test_single_capsule(const double pos[2][3], const char *tag)
{
    const double r = 8, f = 200;
    ia_skeleton s;
    ia_xform world[2];
    ia_body_shape b;
    ia_camera c;
    ia_image im = {img, W, H, W};
    int x, y, cov_ref = 0, cov = 0, both = 0, only_ref = 0, only_ren = 0;
    double maxerr = 0, sumerr = 0, sumz = 0, sumg = 0;
    int big = 0;
    char key[64];
    chain(&s, world, 2, &pos[0][0]);
    camera(&c, f);
    memset(&b, 0, sizeof b);
    b.radius[1] = fx(r);
    ia_render_clear(&im, 0, zb);
    CHECK_EQ_INT(ia_render_body(&s, &b, world, &c, 0, &im, zb), IA_OK);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            double d[3] = {(x - 160) / f, (y - 120) / f, 1};
            double t = ray_capsule(d, pos[0], pos[1], r);
            int in = zb[y * W + x] != 0;
            cov_ref += t > 0;
            cov += in;
            if (t > 0 && in) {
                double e = fabs(zdepth(zb[y * W + x]) - t);
                both++;
                sumerr += e;
                big += e > 0.05 * r;
                if (e > maxerr) maxerr = e;
                sumz += zdepth(zb[y * W + x]);
                sumg += img[y * W + x];
            } else if (t > 0) {
                only_ref++;
            } else if (in) {
                only_ren++;
            }
            if (!in) CHECK(img[y * W + x] == 0);
        }
    /* Coverage: the silhouettes agree but for pixels on the boundary
     * (perimeter about 2 * 50 + 2 pi 8 pixels). */
    CHECK_MSG(cov_ref > 500, "cov_ref %d", cov_ref);
    CHECK_MSG(only_ref + only_ren <= 60, "mismatch %d + %d of %d", only_ref, only_ren, cov_ref);
    /* Depth: mean within 2% of the radius, 95% of the pixels within 5%;
     * the worst (grazing pixels at the silhouette, where depth changes by
     * a radius within a pixel) within 50%. */
    CHECK_MSG(sumerr / both < 0.02 * r, "mean depth error %g", sumerr / both);
    CHECK_MSG(big < both / 20, "%d of %d pixels off by more than 5%% of r", big, both);
    CHECK_MSG(maxerr < 0.5 * r, "max depth error %g", maxerr);
    printf("%s capsule: %d px (ref %d), %d/%d boundary mismatches, depth error mean %.4f "
           "max %.4f, %d px > 5%% r\n", tag, cov, cov_ref, only_ref, only_ren, sumerr / both, maxerr, big);
    snprintf(key, sizeof key, "%s_cov", tag);
    ORACLE(key, cov, 0.01 * cov_ref);
    snprintf(key, sizeof key, "%s_meanz", tag);
    ORACLE(key, sumz / both, 0.01);
    snprintf(key, sizeof key, "%s_meangray", tag);
    ORACLE(key, sumg / both, 1.0);
    /* Lambert: the light is above-left, so the upper-left half is brighter. */
    if (!strcmp(tag, "oblique")) {
        int u0 = 160 + (int)(f * (2.0 / 104)), v0 = 120 + (int)(f * (-2.5 / 104));
        CHECK(img[(v0 - 5) * W + u0 - 3] > img[(v0 + 5) * W + u0 + 3]);
    }
    /* Textured: determinism, and the same coverage and depth. */
    ia_render_clear(&im, 0, zb2);
    CHECK_EQ_INT(ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb2), IA_OK);
    CHECK(memcmp(zb, zb2, sizeof zb) == 0);
    memcpy(img2, img, sizeof img);
    ia_render_clear(&im, 0, zb2);
    ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb2);
    CHECK(memcmp(img, img2, sizeof img) == 0);
}

/* Two capsules crossing at different depths: the nearer one wins whatever
 * the drawing order. */
static void test_occlusion(void)
{
    double pos[4][3] = {{-40, 0, 100}, {40, 0, 100}, {0, -40, 150}, {0, 40, 150}};
    ia_skeleton s;
    ia_xform world[4];
    ia_body_shape b;
    ia_camera c;
    ia_image im = {img, W, H, W};
    int pass;
    camera(&c, 200);
    for (pass = 0; pass < 2; pass++) {
        int mid = 120 * W + 160;
        double znear;
        uint8_t g_both;
        if (pass) { /* now the vertical one is nearer */
            pos[0][2] = pos[1][2] = 150;
            pos[2][2] = pos[3][2] = 100;
        }
        chain(&s, world, 4, &pos[0][0]);
        memset(&b, 0, sizeof b);
        b.radius[1] = fx(6);
        b.radius[3] = fx(6);
        ia_render_clear(&im, 0, zb);
        ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb);
        znear = zdepth(zb[mid]);
        g_both = img[mid];
        CHECK_NEAR(znear, 94, 0.1); /* 100 - r, the nearer capsule's front */
        /* The nearer capsule alone gives the same pixel. */
        b.radius[pass ? 1 : 3] = 0;
        ia_render_clear(&im, 0, zb);
        ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb);
        CHECK_EQ_INT(img[mid], g_both);
        /* The farther capsule is visible outside the crossing. */
        b.radius[pass ? 1 : 3] = fx(6);
        b.radius[pass ? 3 : 1] = 0;
        ia_render_clear(&im, 0, zb);
        ia_render_body(&s, &b, world, &c, 0, &im, zb);
        CHECK_NEAR(zdepth(zb[mid]), 144, 0.1);
    }
}

/* A translation parallel to the image plane shifts the textured image by
 * the projected shift; a texture that did not move with the part would
 * not follow. */
static void test_rigid_texture(void)
{
    static const double base[3][3] = {{-30, 10, 120}, {0, -15, 120}, {30, 5, 120}};
    double pos[3][3];
    const double f = 240, z = 120, shift = 7; /* pixels */
    ia_skeleton s;
    ia_xform world[3];
    ia_body_shape b;
    ia_camera c;
    ia_image im = {img, W, H, W};
    int x, y, i, n = 0;
    double diff = 0, diff_unmoved = 0;
    camera(&c, f);
    memcpy(pos, base, sizeof pos);
    chain(&s, world, 3, &pos[0][0]);
    memset(&b, 0, sizeof b);
    b.radius[1] = fx(7);
    b.radius[2] = fx(6);
    ia_render_clear(&im, 0, zb);
    ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb);
    memcpy(img2, img, sizeof img);
    for (i = 0; i < 3; i++) pos[i][0] += shift * z / f;
    chain(&s, world, 3, &pos[0][0]);
    ia_render_clear(&im, 0, zb2);
    ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb2);
    for (y = 0; y < H; y++)
        for (x = 0; x + 7 < W; x++) {
            /* Interior pixels only (both covered, not at the silhouette). */
            if (!zb[y * W + x] || !zb2[y * W + x + 7]) continue;
            if (zdepth(zb[y * W + x]) > z - 3) continue;
            n++;
            diff += abs(img2[y * W + x] - img[y * W + x + 7]);
            diff_unmoved += abs(img2[y * W + x] - img[y * W + x]);
        }
    diff /= n;
    diff_unmoved /= n;
    printf("rigid texture: %d px, mean |shifted - moved| %.2f, |unshifted - moved| %.2f\n", n,
           diff, diff_unmoved);
    CHECK(n > 1000);
    CHECK_MSG(diff < 3.0, "moved texture differs by %g", diff);
    CHECK_MSG(diff_unmoved > 4 * diff + 5, "texture too flat: %g vs %g", diff_unmoved, diff);
    /* Rotating the part's frame about its own bone turns the texture: the
     * silhouette stays, the gray levels change. */
    {
        ia_vec3 ax = ia_vec3_make(fx(30 / 39.05), fx(-25 / 39.05), 0);
        int changed = 0;
        memcpy(pos, base, sizeof pos);
        chain(&s, world, 3, &pos[0][0]);
        ia_render_clear(&im, 0, zb);
        ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb);
        memcpy(img2, img, sizeof img);
        ia_rot3_from_rotvec(&world[0].r, ia_vec3_scale(ax, fx(0.5)));
        ia_render_clear(&im, 0, zb2);
        ia_render_body(&s, &b, world, &c, IA_RENDER_TEXTURED, &im, zb2);
        for (i = 0; i < W * H; i++) changed += img[i] != img2[i];
        CHECK(changed > 500);
    }
}

static void test_stick(void)
{
    static const double pos[3][3] = {{-30, 10, 120}, {0, -15, 120}, {30, 5, 100}};
    ia_skeleton s;
    ia_xform world[3];
    ia_camera c;
    ia_image im = {img, W, H, W};
    int i;
    chain(&s, world, 3, &pos[0][0]);
    camera(&c, 200);
    ia_render_clear(&im, 128, NULL);
    CHECK_EQ_INT(ia_render_body(&s, NULL, world, &c, IA_RENDER_STICK, &im, NULL), IA_OK);
    for (i = 0; i < 3; i++) {
        int u = (int)floor(160 + 200 * pos[i][0] / pos[i][2] + 0.5);
        int v = (int)floor(120 + 200 * pos[i][1] / pos[i][2] + 0.5);
        CHECK_EQ_INT(img[v * W + u], 255);
        if (i < 2) CHECK_EQ_INT(img[(v + 3) * W + u], 0); /* the dot's outline */
    }
    /* The line's midpoint, and far from the figure the background is kept. */
    {
        int u = (int)floor(160 + 200 * (-15.0 / 120) + 0.5), v = (int)floor(120 + 200 * (-2.5 / 120) + 0.5);
        CHECK_EQ_INT(img[v * W + u], 255);
        CHECK_EQ_INT(img[5 * W + 5], 128);
        CHECK_EQ_INT(img[230 * W + 310], 128);
    }
    /* Capsules need a depth buffer and a shape. */
    CHECK_EQ_INT(ia_render_body(&s, NULL, world, &c, 0, &im, zb), IA_ERR_ARG);
    CHECK_EQ_INT(ia_render_body(&s, NULL, world, &c, 0, &im, NULL), IA_ERR_ARG);
    c.width = 100;
    CHECK_EQ_INT(ia_render_body(&s, NULL, world, &c, IA_RENDER_STICK, &im, NULL), IA_ERR_ARG);
}

/* A placement root (one child, the body below it branching), left at the
 * world origin while the hips move, as in the Bandai Namco files: the stick
 * figure draws no line to it and no dot on it; the body's bones stay. */
static void test_stick_placement_root(void)
{
    static const double pos[5][3] = {{0, 40, 100}, {30, -20, 100}, {20, 10, 100}, {40, 10, 100}, {30, -40, 100}};
    ia_skeleton s;
    ia_xform world[5];
    ia_camera c;
    ia_image im = {img, W, H, W};
    int j, t, drawn = 0;
    memset(&s, 0, sizeof s);
    s.njoints = 5;
    for (j = 0; j < 5; j++) {
        snprintf(s.j[j].name, sizeof s.j[j].name, "n%d", j);
        s.j[j].parent = (int16_t)(j == 0 ? -1 : j == 1 ? 0 : 1); /* root -> hips -> 3 limbs */
        ia_xform_identity(&world[j]);
        world[j].t = ia_vec3_make(fx(pos[j][0]), fx(pos[j][1]), fx(pos[j][2]));
        if (j) s.j[j].offset = ia_vec3_sub(world[j].t, world[s.j[j].parent].t);
    }
    camera(&c, 200);
    ia_render_clear(&im, 128, NULL);
    CHECK_EQ_INT(ia_render_body(&s, NULL, world, &c, IA_RENDER_STICK, &im, NULL), IA_OK);
    /* the segment from the root (160, 200) to the hips (220, 80): its inner
     * 80% untouched, and the root's pixel too */
    for (t = 10; t <= 90; t++) {
        int u = (int)floor(160 + 60 * t / 100.0 + 0.5), v = (int)floor(200 - 120 * t / 100.0 + 0.5);
        drawn += img[v * W + u] != 128;
    }
    CHECK_EQ_INT(drawn, 0);
    CHECK_EQ_INT(img[200 * W + 160], 128);
    /* the hips' dot and a limb's midpoint are drawn */
    CHECK_EQ_INT(img[80 * W + 220], 255);
    CHECK_EQ_INT(img[110 * W + 210], 255); /* hips (220, 80) to n2 (200, 140) */
    /* a root with two children is a body part: its bones are drawn */
    s.j[4].parent = 0;
    s.j[4].offset = ia_vec3_sub(world[4].t, world[0].t);
    ia_render_clear(&im, 128, NULL);
    CHECK_EQ_INT(ia_render_body(&s, NULL, world, &c, IA_RENDER_STICK, &im, NULL), IA_OK);
    CHECK_EQ_INT(img[(int)floor(200 - 120 * 0.5 + 0.5) * W + (int)floor(160 + 60 * 0.5 + 0.5)], 255);
}

static void test_shape(void)
{
    static const double pos[4][3] = {{0, 0, 0}, {0, 0, 0}, {0, -10, 0}, {0, -20, 0}};
    ia_skeleton s;
    ia_xform world[4];
    ia_body_shape b, keep;
    int line = -1;
    const char *ok = "# radii\n\n  n2\t1.5  # upper\r\nLeft Arm 0.25\nn3 0\n";
    chain(&s, world, 4, &pos[0][0]);
    strcpy(s.j[2].name, "Left Arm");
    ia_body_shape_default(&s, &b);
    CHECK(b.radius[0] == 0);            /* the root has no bone */
    CHECK(b.radius[1] == 0);            /* zero length */
    CHECK_NEAR(ia_fix_to_double(b.radius[2]), 0.055 * 20, 1e-3); /* 2 capped at 0.055 H */
    CHECK(b.radius[3] > 0);
    CHECK_EQ_INT(ia_body_shape_parse(&s, ok, strlen(ok), &b, &line), IA_ERR_FORMAT);
    CHECK_EQ_INT(line, 3); /* n2 is now "Left Arm" */
    strcpy(s.j[1].name, "n2");
    CHECK_EQ_INT(ia_body_shape_parse(&s, ok, strlen(ok), &b, &line), IA_OK);
    CHECK_NEAR(ia_fix_to_double(b.radius[1]), 1.5, 1e-4);
    CHECK_NEAR(ia_fix_to_double(b.radius[2]), 0.25, 1e-4);
    CHECK(b.radius[3] == 0);
    keep = b;
    {
        static const struct { const char *text; int line; } bad[] = {
            {"n2 1\nnope 2\n", 2},
            {"n2 x1\n", 1},
            {"n2\n", 1},
            {"\n\n\nn2 -1\n", 4},
            {"n2 1.2.3\n", 1},
            {"n2 99999\n", 1},
            {"# a\nn2 .\n", 2},
        };
        size_t i;
        for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            line = 0;
            CHECK_EQ_INT(ia_body_shape_parse(&s, bad[i].text, strlen(bad[i].text), &b, &line),
                         IA_ERR_FORMAT);
            CHECK_EQ_INT(line, bad[i].line);
        }
    }
    CHECK(memcmp(&b, &keep, sizeof b) == 0); /* unchanged on error */
    CHECK_EQ_INT(ia_body_shape_parse(&s, "n2 3", 4, &b, NULL), IA_OK); /* no final newline */
    CHECK_NEAR(ia_fix_to_double(b.radius[1]), 3, 1e-4);
}

int main(void)
{
    TEST_BEGIN("test_render");
    {
        static const double oblique[2][3] = {{-20, 5, 100}, {25, -10, 108}};
        static const double endon[2][3] = {{10, -5, 100}, {12, -6, 125}}; /* seen end-on: a sphere */
        test_single_capsule(oblique, "oblique");
        test_single_capsule(endon, "endon");
    }
    test_occlusion();
    test_rigid_texture();
    test_stick();
    test_stick_placement_root();
    test_shape();
    return TEST_END();
}
