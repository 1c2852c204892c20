/*
 * tests/test_camera.c - pinhole cameras (invanim.c section 9): look-at
 * frames, projection, and the Jacobian of projected points with respect to
 * the pose parameters (ia_pose_dofs layout).
 *
 * Truths, in both builds:
 *  - closed forms for the look-at frame (a camera on +Z looking at the
 *    origin sees world +X to the right, world +Y up in the image);
 *  - projection against a double-precision pinhole built here from the
 *    same (exact Q16) eye, target, f, cx, cy;
 *  - the Jacobian against central finite differences computed entirely in
 *    double: a hand-built 10-node skeleton (chain plus branches, every
 *    Euler order, End Sites) whose forward kinematics is recomputed here,
 *    each rotation parameter perturbed as rot <- rot * exp(h e_k) (the
 *    moving-frame increment of eq. (2)), the root translation in world.
 * The float build's projections and Jacobian entries are the oracle for the
 * fixed build.  Tolerances are stated where they are used.
 */
#include "tests/test.h"

#define ULP (1.0 / 65536.0)

/* ---- deterministic inputs (same sequence in both builds) ---- */
static uint64_t lcg_s = 0x2545F4914F6CDD1Dull;
static uint32_t rnd32(void)
{
    lcg_s = lcg_s * 6364136223846793005ull + 1442695040888963407ull;
    return (uint32_t)(lcg_s >> 32);
}
static double rndr(double lo, double hi) { return lo + (hi - lo) * (rnd32() / 4294967296.0); }
/* Q16-exact, so both builds and the double reference see the same number. */
static double q16(double d) { return floor(d * 65536.0 + 0.5) / 65536.0; }
static double rq(double lo, double hi) { return q16(rndr(lo, hi)); }
static double F(ia_fix x) { return ia_fix_to_double(x); }
static ia_fix FX(double d) { return ia_fix_from_double(d); }
static ia_vec3 V(const double d[3]) { return ia_vec3_make(FX(d[0]), FX(d[1]), FX(d[2])); }

static char kbuf[64];
static int kcount;
static const char *okey(const char *what)
{
    snprintf(kbuf, sizeof kbuf, "%s_%d", what, kcount++);
    return kbuf;
}

/* ---- double reference camera ---- */
typedef struct dcam { double r[3][3], t[3], f, cx, cy; } dcam;

static void d_cross(const double a[3], const double b[3], double o[3])
{
    double t0 = a[1] * b[2] - a[2] * b[1], t1 = a[2] * b[0] - a[0] * b[2],
           t2 = a[0] * b[1] - a[1] * b[0];
    o[0] = t0; o[1] = t1; o[2] = t2;
}
static void d_unit(double a[3])
{
    double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    a[0] /= n; a[1] /= n; a[2] /= n;
}
/* The documented construction: forward, right = forward x up, down = forward x right. */
static void dcam_look_at(dcam *c, double f, double cx, double cy, const double e[3],
                         const double tg[3])
{
    double fw[3] = {tg[0] - e[0], tg[1] - e[1], tg[2] - e[2]}, up[3] = {0, 1, 0}, rt[3], dn[3];
    int i, k;
    d_unit(fw);
    d_cross(fw, up, rt);
    d_unit(rt);
    d_cross(fw, rt, dn);
    for (i = 0; i < 3; i++) { c->r[0][i] = rt[i]; c->r[1][i] = dn[i]; c->r[2][i] = fw[i]; }
    for (i = 0; i < 3; i++) {
        c->t[i] = 0;
        for (k = 0; k < 3; k++) c->t[i] -= c->r[i][k] * e[k];
    }
    c->f = f; c->cx = cx; c->cy = cy;
}
/* The library camera's own transform in double (to test the Jacobian alone). */
static void dcam_from(dcam *d, const ia_camera *c)
{
    int i, k;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) d->r[i][k] = ia_unit_to_double(c->world_to_cam.r.m[i][k]);
    d->t[0] = F(c->world_to_cam.t.x); d->t[1] = F(c->world_to_cam.t.y); d->t[2] = F(c->world_to_cam.t.z);
    d->f = F(c->f); d->cx = F(c->cx); d->cy = F(c->cy);
}
static void dcam_project(const dcam *c, const double p[3], double *u, double *v, double *z)
{
    double q[3];
    int i;
    for (i = 0; i < 3; i++) q[i] = c->r[i][0] * p[0] + c->r[i][1] * p[1] + c->r[i][2] * p[2] + c->t[i];
    *u = c->cx + c->f * q[0] / q[2];
    *v = c->cy + c->f * q[1] / q[2];
    *z = q[2];
}

/* ---- look-at closed forms ---- */
static void test_look_at(void)
{
    ia_camera c;
    ia_fix u, v, z;
    double R[3][3];
    int i, k;
    /* On +Z, 10 units out, looking at the origin. */
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(500), FX(160), FX(120), 320, 240,
                                   ia_vec3_make(0, 0, FX(10)), ia_vec3_make(0, 0, 0)), IA_OK);
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) R[i][k] = ia_unit_to_double(c.world_to_cam.r.m[i][k]);
    /* rows: right = +X, down = -Y, forward = -Z (exact: axis-aligned) */
    CHECK_NEAR(R[0][0], 1, 1e-9); CHECK_NEAR(R[0][1], 0, 1e-9); CHECK_NEAR(R[0][2], 0, 1e-9);
    CHECK_NEAR(R[1][0], 0, 1e-9); CHECK_NEAR(R[1][1], -1, 1e-9); CHECK_NEAR(R[1][2], 0, 1e-9);
    CHECK_NEAR(R[2][0], 0, 1e-9); CHECK_NEAR(R[2][1], 0, 1e-9); CHECK_NEAR(R[2][2], -1, 1e-9);
    CHECK_NEAR(F(c.world_to_cam.t.z), 10, 1e-9);
    CHECK_EQ_INT(c.width, 320); CHECK_EQ_INT(c.height, 240);
    /* the target lands on the principal point, at depth 10 */
    CHECK(ia_camera_project(&c, ia_vec3_make(0, 0, 0), &u, &v, &z) == 1);
    CHECK_NEAR(F(u), 160, 1e-9); CHECK_NEAR(F(v), 120, 1e-9); CHECK_NEAR(F(z), 10, 1e-9);
    /* world +X appears to the right: u = 160 + 500 * 1 / 10 */
    CHECK(ia_camera_project(&c, ia_vec3_make(FX(1), 0, 0), &u, &v, &z) == 1);
    CHECK_NEAR(F(u), 210, 1e-9); CHECK_NEAR(F(v), 120, 1e-9);
    /* world +Y (up) appears up: v decreases */
    CHECK(ia_camera_project(&c, ia_vec3_make(0, FX(1), 0), &u, &v, &z) == 1);
    CHECK_NEAR(F(u), 160, 1e-9); CHECK_NEAR(F(v), 70, 1e-9);
    /* nearer points spread more: (2, -1, 5) at depth 5 */
    CHECK(ia_camera_project(&c, ia_vec3_make(FX(2), FX(-1), FX(5)), &u, &v, &z) == 1);
    CHECK_NEAR(F(u), 160 + 500 * 2 / 5.0, 1e-9); CHECK_NEAR(F(v), 120 + 500 * 1 / 5.0, 1e-9);
    CHECK_NEAR(F(z), 5, 1e-9);
    /* NULL outputs are allowed */
    CHECK(ia_camera_project(&c, ia_vec3_make(0, 0, 0), NULL, NULL, NULL) == 1);
    /* behind the camera, and in its own plane: not projected */
    CHECK(ia_camera_project(&c, ia_vec3_make(0, 0, FX(20)), &u, &v, &z) == 0);
    CHECK(ia_camera_project(&c, ia_vec3_make(FX(3), FX(1), FX(10)), &u, &v, &z) == 0);
    CHECK(ia_camera_project(&c, ia_vec3_make(0, 0, FX(10 - 1.0 / 512)), &u, &v, &z) == 0);
    CHECK(ia_camera_project(&c, ia_vec3_make(0, 0, FX(10 - 1.0 / 64)), &u, &v, &z) == 1);

    /* On +X looking at the origin: world -Z is to the right, +Y still up. */
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(100), FX(50), FX(40), 100, 80,
                                   ia_vec3_make(FX(4), 0, 0), ia_vec3_make(0, 0, 0)), IA_OK);
    CHECK(ia_camera_project(&c, ia_vec3_make(0, 0, FX(-1)), &u, &v, &z) == 1);
    CHECK_NEAR(F(u), 50 + 100 / 4.0, 1e-9); CHECK_NEAR(F(v), 40, 1e-9); CHECK_NEAR(F(z), 4, 1e-9);
    CHECK(ia_camera_project(&c, ia_vec3_make(0, FX(1), 0), &u, &v, &z) == 1);
    CHECK_NEAR(F(v), 40 - 100 / 4.0, 1e-9);

    /* Looking down at 45 degrees from (0, 10, 10): world up still up, the
     * frame orthonormal and right-handed (x cross y = z), target at (cx, cy). */
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(800), FX(320), FX(240), 640, 480,
                                   ia_vec3_make(0, FX(10), FX(10)), ia_vec3_make(0, 0, 0)), IA_OK);
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) R[i][k] = ia_unit_to_double(c.world_to_cam.r.m[i][k]);
    {
        double x[3], s = sqrt(0.5), dt = 0;
        d_cross(R[0], R[1], x);
        for (i = 0; i < 3; i++) {
            CHECK_NEAR(x[i], R[2][i], TOLS(4e-9, 3e-7));
            dt += R[0][i] * R[0][i];
        }
        CHECK_NEAR(dt, 1, TOLS(4e-9, 3e-7));
        CHECK_NEAR(R[2][1], -s, TOLS(2e-9, 1e-7)); CHECK_NEAR(R[2][2], -s, TOLS(2e-9, 1e-7));
        CHECK_NEAR(R[1][1], -s, TOLS(2e-9, 1e-7)); CHECK_NEAR(R[1][2], s, TOLS(2e-9, 1e-7));
    }
    CHECK(ia_camera_project(&c, ia_vec3_make(0, 0, 0), &u, &v, &z) == 1);
    CHECK_NEAR(F(u), 320, TOLS(ULP, 1e-4)); CHECK_NEAR(F(v), 240, TOLS(ULP, 1e-4));
    CHECK_NEAR(F(z), sqrt(200.0), TOLS(2 * ULP, 1e-5));
    CHECK(ia_camera_project(&c, ia_vec3_make(0, FX(1), 0), &u, &v, &z) == 1);
    CHECK(F(v) < 240);

    /* Argument errors. */
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(500), 0, 0, 10, 10, ia_vec3_make(FX(1), FX(2), FX(3)),
                                   ia_vec3_make(FX(1), FX(2), FX(3))), IA_ERR_ARG);
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(500), 0, 0, 10, 10, ia_vec3_make(FX(1), FX(2), FX(3)),
                                   ia_vec3_make(FX(1), FX(-7), FX(3))), IA_ERR_ARG);
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(500), 0, 0, 10, 10, ia_vec3_make(0, 0, 0),
                                   ia_vec3_make(0, FX(5), 0)), IA_ERR_ARG);
    CHECK_EQ_INT(ia_camera_look_at(&c, 0, 0, 0, 10, 10, ia_vec3_make(0, 0, FX(5)),
                                   ia_vec3_make(0, 0, 0)), IA_ERR_ARG);
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(-1), 0, 0, 10, 10, ia_vec3_make(0, 0, FX(5)),
                                   ia_vec3_make(0, 0, 0)), IA_ERR_ARG);
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(100), 0, 0, 0, 10, ia_vec3_make(0, 0, FX(5)),
                                   ia_vec3_make(0, 0, 0)), IA_ERR_ARG);
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(100), 0, 0, 10, -1, ia_vec3_make(0, 0, FX(5)),
                                   ia_vec3_make(0, 0, 0)), IA_ERR_ARG);
    CHECK_EQ_INT(ia_camera_look_at(NULL, FX(100), 0, 0, 10, 10, ia_vec3_make(0, 0, FX(5)),
                                   ia_vec3_make(0, 0, 0)), IA_ERR_ARG);
    CHECK(ia_camera_project(NULL, ia_vec3_make(0, 0, 0), &u, &v, &z) == 0);
    /* nearly vertical but not exactly: still a valid, orthonormal frame */
    CHECK_EQ_INT(ia_camera_look_at(&c, FX(100), 0, 0, 10, 10, ia_vec3_make(0, FX(100), 0),
                                   ia_vec3_make(FX(0.01), 0, 0)), IA_OK);
    CHECK_NEAR(ia_unit_to_double(c.world_to_cam.r.m[0][2]), 1, TOLS(2e-9, 1e-7));
}

/* ---- projection against the double pinhole ---- */
static double worst_proj_px, worst_proj_ratio;
static void test_projection(void)
{
    int cam, n, inside = 0;
    for (cam = 0; cam < 60; cam++) {
        /* eye up to 600 units out (BVH centimetres), f 200..2000 px */
        double e[3], tg[3], f = rq(200, 2000), cx = rq(0, 640), cy = rq(0, 480);
        ia_camera c;
        dcam d;
        int i;
        for (i = 0; i < 3; i++) { e[i] = rq(-600, 600); tg[i] = rq(-100, 100); }
        CHECK_EQ_INT(ia_camera_look_at(&c, FX(f), FX(cx), FX(cy), 640, 480, V(e), V(tg)), IA_OK);
        dcam_look_at(&d, f, cx, cy, e, tg);
        for (n = 0; n < 40; n++) {
            double p[3], u, v, z, tol, g;
            ia_fix fu, fv, fz;
            int ok;
            for (i = 0; i < 3; i++) p[i] = tg[i] + rq(-250, 250);
            dcam_project(&d, p, &u, &v, &z);
            ok = ia_camera_project(&c, V(p), &fu, &fv, &fz);
            if (z <= 1.0) { /* behind or in the plane of the camera */
                if (z <= 0) CHECK(ok == 0);
                continue;
            }
            CHECK(ok == 1);
            if (!ok) continue;
            /* Error bound: the camera-frame point carries ~1 ulp (fixed:
             * Q30 rotation, one rounding) or float rounding of values up to
             * |p| + |eye| (float); the pixel error is that times
             * (f/z)(1 + |x|/z + |y|/z). */
            g = f / z * (1 + fabs(u - cx) / f + fabs(v - cy) / f);
            tol = g * TOLS(3 * ULP, 4e-4) + TOLS(ULP, 2e-7 * (fabs(u) + fabs(v)) + 1e-5);
            CHECK_NEAR(F(fu), u, tol);
            CHECK_NEAR(F(fv), v, tol);
            CHECK_NEAR(F(fz), z, TOLS(2 * ULP, 4e-4));
            if (fabs(F(fu) - u) > worst_proj_px) worst_proj_px = fabs(F(fu) - u);
            if (fabs(F(fv) - v) > worst_proj_px) worst_proj_px = fabs(F(fv) - v);
            if (fabs(F(fu) - u) / tol > worst_proj_ratio) worst_proj_ratio = fabs(F(fu) - u) / tol;
            if (fabs(u) < 1e4 && fabs(v) < 1e4) {
                inside++;
                /* fixed vs float: both within their own bounds of the truth */
                ORACLE(okey("u"), F(fu), tol + g * 4e-4 + 2e-7 * (fabs(u) + fabs(v)) + 1e-5);
                ORACLE(okey("v"), F(fv), tol + g * 4e-4 + 2e-7 * (fabs(u) + fabs(v)) + 1e-5);
            }
        }
    }
    CHECK(inside > 1000);
    printf("projection: worst |fixed-or-float - double| = %.3g px (%.2f of the bound)\n",
           worst_proj_px, worst_proj_ratio);
    /* far off the image and very close to the plane z = 0: saturates, no wrap */
    {
        ia_camera c;
        ia_fix u, v, z;
        CHECK_EQ_INT(ia_camera_look_at(&c, FX(2000), FX(320), FX(240), 640, 480,
                                       ia_vec3_make(0, 0, FX(1000)), ia_vec3_make(0, 0, 0)), IA_OK);
        CHECK(ia_camera_project(&c, ia_vec3_make(FX(30000), FX(-30000), FX(999.99)), &u, &v, &z) == 1);
        CHECK(F(u) > 30000 && F(v) > 30000);
        CHECK(ia_camera_project(&c, ia_vec3_make(FX(-30000), FX(30000), FX(-30000)), &u, &v, &z) == 1);
        CHECK_NEAR(F(u), 320 - 2000 * 30000 / 31000.0, TOLS(2e-3, 2e-2));
        CHECK_NEAR(F(v), 240 - 2000 * 30000 / 31000.0, TOLS(2e-3, 2e-2));
    }
}

/* ---- a hand-built skeleton and its double forward kinematics ---- */
#define NJ 10
static const struct { int parent, rot, end; ia_euler_order order; double off[3]; } sk_def[NJ] = {
    {-1, 1, 0, IA_EULER_ZXY, {0, 90, 0}},     /* 0 hips (root, 6 channels) */
    {0, 1, 0, IA_EULER_XYZ, {0, 12, -1}},     /* 1 spine */
    {1, 1, 0, IA_EULER_YXZ, {0.5, 25, 3}},    /* 2 neck */
    {2, 0, 1, IA_EULER_XYZ, {0, 11, 1}},      /* 3 head End Site */
    {0, 1, 0, IA_EULER_ZYX, {9, -4, 0.5}},    /* 4 left hip */
    {4, 1, 0, IA_EULER_YZX, {0, -42, 1.5}},   /* 5 left knee */
    {5, 0, 1, IA_EULER_XYZ, {0, -41, -2}},    /* 6 left foot End Site */
    {1, 1, 0, IA_EULER_XZY, {-16, 20, 0}},    /* 7 right shoulder */
    {7, 0, 0, IA_EULER_XYZ, {-28, 0, 0}},     /* 8 right elbow: no channels */
    {8, 0, 1, IA_EULER_XYZ, {-25, 0.5, 0}},   /* 9 hand End Site */
};

static void build_skeleton(ia_skeleton *s)
{
    int j, ch = 0;
    memset(s, 0, sizeof *s);
    s->njoints = NJ;
    for (j = 0; j < NJ; j++) {
        ia_joint *jt = &s->j[j];
        int a;
        snprintf(jt->name, sizeof jt->name, "j%d", j);
        jt->parent = (int16_t)sk_def[j].parent;
        jt->end_site = (uint8_t)sk_def[j].end;
        jt->has_pos = j == 0;
        jt->has_rot = (uint8_t)sk_def[j].rot;
        jt->order = sk_def[j].order;
        jt->first_channel = (int16_t)ch;
        jt->nchannels = (uint8_t)(jt->has_pos * 3 + jt->has_rot * 3);
        if (jt->has_pos) { jt->channel[0] = IA_CH_XPOS; jt->channel[1] = IA_CH_YPOS; jt->channel[2] = IA_CH_ZPOS; }
        for (a = 0; a < 3 && jt->has_rot; a++)
            jt->channel[jt->has_pos * 3 + a] = (uint8_t)(IA_CH_XROT + ia_euler_axis(jt->order, a));
        ch += jt->nchannels;
        jt->offset = V(sk_def[j].off);
    }
    s->nchannels = ch;
}

/* The test's own dof layout (the header's): root translation 0..2, then 3
 * per node with rotation channels; index = first ROTATION column, or -1. */
static int my_dofs(int16_t *index)
{
    int j, n = 3;
    for (j = 0; j < NJ; j++) {
        index[j] = (int16_t)(sk_def[j].rot ? n : -1);
        if (sk_def[j].rot) n += 3;
    }
    return n;
}

typedef struct dpose { double pos[NJ][3], rot[NJ][3][3]; } dpose;
typedef struct dxf { double r[3][3], t[3]; } dxf;

static void d_fk(const dpose *p, dxf *w)
{
    int j, a, b, k;
    for (j = 0; j < NJ; j++) {
        int par = sk_def[j].parent;
        if (par < 0) {
            memcpy(w[j].r, p->rot[j], sizeof w[j].r);
            memcpy(w[j].t, p->pos[j], sizeof w[j].t);
            continue;
        }
        for (a = 0; a < 3; a++) {
            w[j].t[a] = w[par].t[a];
            for (k = 0; k < 3; k++) w[j].t[a] += w[par].r[a][k] * p->pos[j][k];
            for (b = 0; b < 3; b++) {
                w[j].r[a][b] = 0;
                for (k = 0; k < 3; k++) w[j].r[a][b] += w[par].r[a][k] * p->rot[j][k][b];
            }
        }
    }
}
static void d_apply(const dxf *x, const double l[3], double o[3])
{
    int a;
    for (a = 0; a < 3; a++) o[a] = x->r[a][0] * l[0] + x->r[a][1] * l[1] + x->r[a][2] * l[2] + x->t[a];
}
/* rot <- rot * exp(h e_axis) */
static void d_rot_incr(double r[3][3], int axis, double h)
{
    double e[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, o[3][3], c = cos(h), s = sin(h);
    int i0 = (axis + 1) % 3, i1 = (axis + 2) % 3, a, b, k;
    e[i0][i0] = c; e[i0][i1] = -s; e[i1][i0] = s; e[i1][i1] = c;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            o[a][b] = 0;
            for (k = 0; k < 3; k++) o[a][b] += r[a][k] * e[k][b];
        }
    memcpy(r, o, sizeof o);
}

static int is_ancestor(int a, int j)
{
    for (; j >= 0; j = sk_def[j].parent)
        if (j == a) return 1;
    return 0;
}

static double worst_jac_rel, worst_jac_abs;
static int jac_points;
static void test_jacobian(void)
{
    ia_skeleton s;
    ia_pose pose;
    ia_xform world[NJ], world2[NJ];
    int16_t idx[NJ], idx2[NJ];
    int ndof = my_dofs(idx), trial, j, k, i, use_lib;
    static ia_fix jac[2 * 64], jac2[2 * 64];
    build_skeleton(&s);
    /* the library's layout: the same columns (its index[0] names the root's
     * translation column 0; the rotation follows at 3) */
    CHECK_EQ_INT(ia_pose_dofs(&s, idx2), ndof);
    for (j = 1; j < NJ; j++) CHECK_EQ_INT(idx2[j], idx[j]);
    CHECK(idx2[0] == 0 || idx2[0] == 3);
    for (trial = 0; trial < 24; trial++) {
        dpose dp;
        dxf dw[NJ];
        dcam dc;
        ia_camera c;
        double e[3], tg[3], f = rq(300, 1500);
        /* random pose: root at ~(0, 90, 0) +- 30, angles up to +-120 degrees
         * (+-90 exactly on some middle axes: gimbal is no problem here) */
        for (j = 0; j < NJ; j++) {
            ia_fix deg[3];
            ia_rot3 r;
            int a, b;
            for (a = 0; a < 3; a++) {
                double d = rq(-120, 120);
                if (trial % 6 == 5 && a == 1) d = (j & 1) ? 90 : -90;
                deg[a] = FX(d);
            }
            if (!sk_def[j].rot) deg[0] = deg[1] = deg[2] = 0;
            ia_rot3_from_euler(&r, sk_def[j].order, deg);
            pose.rot[j] = r;
            for (a = 0; a < 3; a++)
                for (b = 0; b < 3; b++) dp.rot[j][a][b] = ia_unit_to_double(r.m[a][b]);
            for (a = 0; a < 3; a++) dp.pos[j][a] = sk_def[j].off[a];
            if (j == 0)
                for (a = 0; a < 3; a++) dp.pos[0][a] = sk_def[0].off[a] + rq(-30, 30);
            pose.pos[j] = V(dp.pos[j]);
        }
        d_fk(&dp, dw);
        /* the library's FK must agree with this one (positions in units) */
        ia_fk(&s, &pose, world2);
        for (j = 0; j < NJ; j++) {
            CHECK_NEAR(F(world2[j].t.x), dw[j].t[0], TOLS(1e-4, 2e-4));
            CHECK_NEAR(F(world2[j].t.y), dw[j].t[1], TOLS(1e-4, 2e-4));
            CHECK_NEAR(F(world2[j].t.z), dw[j].t[2], TOLS(1e-4, 2e-4));
        }
        /* the world frames handed in: from this test's double FK */
        for (j = 0; j < NJ; j++) {
            int a, b;
            for (a = 0; a < 3; a++)
                for (b = 0; b < 3; b++)
                    world[j].r.m[a][b] =
#ifdef INVANIM_FLOAT
                        (ia_unit)dw[j].r[a][b];
#else
                        (ia_unit)floor(dw[j].r[a][b] * 1073741824.0 + 0.5);
#endif
            world[j].t = V(dw[j].t);
        }
        /* a camera 250..500 units away around the body, looking at its middle */
        {
            double az = rndr(0, 6.283185307179586), el = rndr(-0.6, 0.9), dist = rndr(250, 500);
            tg[0] = rq(-10, 10); tg[1] = rq(70, 110); tg[2] = rq(-10, 10);
            e[0] = q16(tg[0] + dist * cos(el) * sin(az));
            e[1] = q16(tg[1] + dist * sin(el));
            e[2] = q16(tg[2] + dist * cos(el) * cos(az));
        }
        CHECK_EQ_INT(ia_camera_look_at(&c, FX(f), FX(320), FX(240), 640, 480, V(e), V(tg)), IA_OK);
        dcam_from(&dc, &c);
        for (j = 0; j < NJ; j++) {
            /* a point fixed to node j: its origin on every other trial, else an
             * offset of up to 15 units in its frame */
            double l[3], p[3], u0, v0, z0, fd[2][64], rowmax[2] = {0, 0};
            ia_status st;
            for (i = 0; i < 3; i++) l[i] = (trial & 1) ? rndr(-15, 15) : 0;
            d_apply(&dw[j], l, p);
            for (i = 0; i < 3; i++) p[i] = q16(p[i]);
            dcam_project(&dc, p, &u0, &v0, &z0);
            /* finite differences, central, h = 1e-6 (units, radians), in double */
            for (k = 0; k < ndof; k++) {
                double up, vp, um, vm, zz, h = 1e-6, pp[3];
                int sgn;
                for (sgn = -1; sgn <= 1; sgn += 2) {
                    dpose q = dp;
                    dxf qw[NJ];
                    double ll[3], pl[3];
                    int a, node = -1, axis = 0;
                    /* p in node j's frame, at the unperturbed pose */
                    for (a = 0; a < 3; a++) pl[a] = p[a] - dw[j].t[a];
                    for (a = 0; a < 3; a++)
                        ll[a] = dw[j].r[0][a] * pl[0] + dw[j].r[1][a] * pl[1] + dw[j].r[2][a] * pl[2];
                    if (k < 3) {
                        q.pos[0][k] += sgn * h;
                    } else {
                        for (a = 0; a < NJ; a++)
                            if (idx[a] >= 0 && k >= idx[a] && k < idx[a] + 3) { node = a; axis = k - idx[a]; }
                        d_rot_incr(q.rot[node], axis, sgn * h);
                    }
                    d_fk(&q, qw);
                    d_apply(&qw[j], ll, pp);
                    if (sgn < 0) dcam_project(&dc, pp, &um, &vm, &zz);
                    else dcam_project(&dc, pp, &up, &vp, &zz);
                }
                fd[0][k] = (up - um) / (2 * h);
                fd[1][k] = (vp - vm) / (2 * h);
                for (i = 0; i < 2; i++)
                    if (fabs(fd[i][k]) > rowmax[i]) rowmax[i] = fabs(fd[i][k]);
            }
            if (!(z0 > 1)) continue;
            for (use_lib = 0; use_lib < 2; use_lib++) {
                st = ia_camera_point_jacobian(&c, &s, use_lib ? world2 : world, j, V(p),
                                              use_lib ? idx2 : idx, ndof, use_lib ? jac2 : jac);
                CHECK_EQ_INT(st, IA_OK);
            }
            jac_points++;
            for (i = 0; i < 2; i++)
                for (k = 0; k < ndof; k++) {
                    int node = -1, a;
                    double got = F(jac[i * ndof + k]), err, tol;
                    for (a = 0; a < NJ; a++)
                        if (idx[a] >= 0 && k >= idx[a] && k < idx[a] + 3) node = a;
                    /* Tolerance: 2e-5 of the row's largest entry (fixed:
                     * Q16/Q24 intermediates; float: single precision; the
                     * double FD's own error is below 1e-7 of the row) plus
                     * an absolute 2e-4 px/rad (fixed: the Q16 output and
                     * lever rounding) or 1e-5 (float). */
                    tol = rowmax[i] * TOLS(2e-5, 2e-5) + TOLS(2e-4, 1e-5);
                    err = fabs(got - fd[i][k]);
                    CHECK_NEAR(got, fd[i][k], tol);
                    if (rowmax[i] > 1 && err / rowmax[i] > worst_jac_rel) worst_jac_rel = err / rowmax[i];
                    if (err > worst_jac_abs) worst_jac_abs = err;
                    /* non-ancestors: exactly zero (and so is the FD) */
                    if (k >= 3 && !is_ancestor(node, j)) CHECK(jac[i * ndof + k] == 0);
                    /* with the library's FK and dof index: the same columns
                     * (its world frames differ from the double FK's by its
                     * rounding: 1e-4 units on levers of ~100) */
                    CHECK_NEAR(F(jac2[i * ndof + k]), got, rowmax[i] * 2e-5 + 2e-3);
                    ORACLE(okey("jac"), got, rowmax[i] * 4e-5 + 2e-3);
                }
        }
    }
    CHECK(jac_points > 200);
    printf("jacobian: %d points, worst |J - FD| = %.3g px/rad, %.3g of the row's largest entry\n",
           jac_points, worst_jac_abs, worst_jac_rel);

    /* Behind the camera: IA_ERR_ARG, matrix zero; bad arguments. */
    {
        ia_camera c;
        ia_xform w1[NJ];
        ia_pose p1;
        for (j = 0; j < NJ; j++) { ia_rot3_identity(&p1.rot[j]); p1.pos[j] = s.j[j].offset; }
        ia_fk(&s, &p1, w1);
        CHECK_EQ_INT(ia_camera_look_at(&c, FX(500), FX(320), FX(240), 640, 480,
                                       ia_vec3_make(0, FX(100), FX(300)), ia_vec3_make(0, FX(100), 0)), IA_OK);
        for (k = 0; k < 2 * ndof; k++) jac[k] = 77;
        CHECK_EQ_INT(ia_camera_point_jacobian(&c, &s, w1, 2, ia_vec3_make(0, FX(100), FX(400)), idx2,
                                              ndof, jac), IA_ERR_ARG);
        for (k = 0; k < 2 * ndof; k++) CHECK(jac[k] == 0);
        CHECK_EQ_INT(ia_camera_point_jacobian(&c, &s, w1, NJ, w1[2].t, idx2, ndof, jac), IA_ERR_ARG);
        CHECK_EQ_INT(ia_camera_point_jacobian(&c, &s, w1, -1, w1[2].t, idx2, ndof, jac), IA_ERR_ARG);
        CHECK_EQ_INT(ia_camera_point_jacobian(&c, &s, w1, 5, w1[5].t, idx2, 6, jac), IA_ERR_ARG);
        CHECK_EQ_INT(ia_camera_point_jacobian(NULL, &s, w1, 5, w1[5].t, idx2, ndof, jac), IA_ERR_ARG);
        CHECK_EQ_INT(ia_camera_point_jacobian(&c, &s, w1, 5, w1[5].t, NULL, ndof, jac), IA_ERR_ARG);
        /* a node's own origin does not move with its own rotation */
        CHECK_EQ_INT(ia_camera_point_jacobian(&c, &s, w1, 5, w1[5].t, idx2, ndof, jac), IA_OK);
        for (i = 0; i < 2; i++)
            for (k = 0; k < 3; k++) CHECK_NEAR(F(jac[i * ndof + idx2[5] + k]), 0, 2e-3);
        /* root translation columns: d(u, v)/dt for a camera on +Z at distance
         * 300, the knee 2 units in front of the world's z = 0: du/dx = f/z,
         * dv/dy = -f/z, z = 298 */
        CHECK_NEAR(F(jac[0]), 500 / 298.0, TOLS(2 * ULP, 1e-5));
        CHECK_NEAR(F(jac[ndof + 1]), -500 / 298.0, TOLS(2 * ULP, 1e-5));
        CHECK(jac[1] == 0 || fabs(F(jac[1])) < 2 * ULP);
    }
}

int main(void)
{
    TEST_BEGIN("test_camera");
    test_look_at();
    test_projection();
    test_jacobian();
    return TEST_END();
}
