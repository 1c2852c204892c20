/*
 * tests/test_drift.c - pose interpolation and drift correction (the paper's
 * chapter 3; wip/drift.inc): ia_rot3_slerp, ia_pose_interpolate,
 * ia_drift_solve_rotation, ia_drift_correct, ia_pose_fill_hidden, and the
 * paper's Fig. 3 (tracking drift on a moving image, corrected at the next
 * keyframe).
 *
 * Truths, in both builds, computed here in double:
 *  - slerp: rotations about one axis (the angle interpolates linearly) and
 *    quaternion slerp (an independent formula) on random pairs; exact ends;
 *    the near-pi cases;
 *  - the drift solve: a ground-truth per-frame correction X, random T0 and
 *    increments, Tn = T0 R1 X ... Rn X formed in double; X must come back,
 *    and with noisy increments the corrected product must still end on Tn;
 *    iteration counts; singular, non-converged and argument statuses;
 *  - ia_drift_correct on real clips (CMU and Bandai Namco in
 *    ../shared/data/mocap; skipped when absent): the true poses, drifted by
 *    a per-part constant rotation bias plus per-frame noise and a position
 *    drift, corrected against the true end pose; without noise the truth
 *    comes back exactly, with it the mean joint error drops at least 5x;
 *  - ia_pose_fill_hidden on a real clip: hidden runs filled by the slerp of
 *    their neighbours (closed form), the error against the hidden truth;
 *  - Fig. 3: a generated texture moved along a circle, a rectangle's centre
 *    tracked by accumulating LK flow frame to frame, then corrected with
 *    the end frame as keyframe; and the same for the rectangle's
 *    orientation with the image turning about its centre.
 * The float build records the figures the fixed build is compared with.
 */
#include "tests/test.h"

#define PI 3.14159265358979323846

/* ---- deterministic generator (same sequence in both builds) ---- */
static uint64_t lcg_s = 0x9E3779B97F4A7C15ull;
static uint32_t rnd32(void)
{
    lcg_s = lcg_s * 6364136223846793005ull + 1442695040888963407ull;
    return (uint32_t)(lcg_s >> 32);
}
static double rnd01(void) { return (rnd32() + 0.5) / 4294967296.0; }
static double rndr(double lo, double hi) { return lo + (hi - lo) * rnd01(); }
static double gauss(void)
{
    double u = rnd01(), v = rnd01(); /* (one draw per statement) */
    return sqrt(-2.0 * log(u)) * cos(2 * PI * v);
}

static double F(ia_fix x) { return ia_fix_to_double(x); }
static ia_fix X(double d) { return ia_fix_from_double(d); }
static ia_unit UX(double d) { return ia_unit_from_double(d); }

/* ---- double rotations: matrices, exp/log, quaternions ---- */
typedef struct { double m[3][3]; } M3;
static M3 m3_of(const ia_rot3 *r)
{
    M3 o;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) o.m[i][j] = ia_unit_to_double(r->m[i][j]);
    return o;
}
static void rot_of(M3 a, ia_rot3 *r)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) r->m[i][j] = UX(a.m[i][j]);
}
static M3 m3_mul(M3 a, M3 b)
{
    M3 o;
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            o.m[i][j] = 0;
            for (k = 0; k < 3; k++) o.m[i][j] += a.m[i][k] * b.m[k][j];
        }
    return o;
}
static M3 m3_T(M3 a)
{
    M3 o;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) o.m[i][j] = a.m[j][i];
    return o;
}
static M3 m3_exp(double wx, double wy, double wz)
{
    double t = sqrt(wx * wx + wy * wy + wz * wz), n[3], c, s;
    M3 o;
    int i, j;
    if (t == 0) { n[0] = 1; n[1] = n[2] = 0; }
    else { n[0] = wx / t; n[1] = wy / t; n[2] = wz / t; }
    c = cos(t); s = sin(t);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            o.m[i][j] = (1 - c) * n[i] * n[j] +
                        (i == j ? c : (j == (i + 1) % 3 ? -s : s) * n[3 - i - j]);
    return o;
}
static M3 m3_rnd(double maxang) /* random axis, angle in [0, maxang) */
{
    double z = rndr(-1, 1), ph = rndr(0, 2 * PI), r = sqrt(1 - z * z), a = rndr(0, maxang);
    return m3_exp(a * r * cos(ph), a * r * sin(ph), a * z);
}
/* Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd). */
static void q_of(M3 a, double q[4])
{
    double(*m)[3] = a.m;
    double tr = m[0][0] + m[1][1] + m[2][2], s, n;
    int i;
    if (tr > 0) {
        s = 2 * sqrt(1 + tr);
        q[0] = s / 4; q[1] = (m[2][1] - m[1][2]) / s; q[2] = (m[0][2] - m[2][0]) / s;
        q[3] = (m[1][0] - m[0][1]) / s;
    } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
        s = 2 * sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
        q[0] = (m[2][1] - m[1][2]) / s; q[1] = s / 4; q[2] = (m[0][1] + m[1][0]) / s;
        q[3] = (m[0][2] + m[2][0]) / s;
    } else if (m[1][1] > m[2][2]) {
        s = 2 * sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
        q[0] = (m[0][2] - m[2][0]) / s; q[1] = (m[0][1] + m[1][0]) / s; q[2] = s / 4;
        q[3] = (m[1][2] + m[2][1]) / s;
    } else {
        s = 2 * sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
        q[0] = (m[1][0] - m[0][1]) / s; q[1] = (m[0][2] + m[2][0]) / s;
        q[2] = (m[1][2] + m[2][1]) / s; q[3] = s / 4;
    }
    n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (i = 0; i < 4; i++) q[i] /= n;
}
static M3 m3_of_q(const double q[4])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    M3 o = {{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
             {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
             {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
    return o;
}
/* Rotation angle of a (in [0, pi]) and of a^T b. */
static double m3_ang(M3 a)
{
    double q[4];
    q_of(a, q);
    return 2 * atan2(sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), fabs(q[0]));
}
static double m3_dist(M3 a, M3 b) { return m3_ang(m3_mul(m3_T(a), b)); }
static double rot_dist(const ia_rot3 *a, const ia_rot3 *b) { return m3_dist(m3_of(a), m3_of(b)); }
/* Quaternion slerp, the shorter arc. */
static M3 q_slerp(M3 a, M3 b, double t)
{
    double qa[4], qb[4], q[4], d = 0, th, sa, sb;
    int i;
    q_of(a, qa);
    q_of(b, qb);
    for (i = 0; i < 4; i++) d += qa[i] * qb[i];
    if (d < 0) { for (i = 0; i < 4; i++) qb[i] = -qb[i]; d = -d; }
    if (d > 1) d = 1;
    th = acos(d);
    if (th < 1e-12) return a;
    sa = sin((1 - t) * th) / sin(th);
    sb = sin(t * th) / sin(th);
    for (i = 0; i < 4; i++) q[i] = sa * qa[i] + sb * qb[i];
    return m3_of_q(q);
}
static double m3_maxdiff(M3 a, M3 b)
{
    double d = 0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) d = fmax(d, fabs(a.m[i][j] - b.m[i][j]));
    return d;
}

/* ======================================================================
 * Slerp and pose interpolation
 * ==================================================================== */
static void test_slerp(void)
{
    ia_rot3 a, b, o;
    double worst = 0, worst_q = 0, worst_pi = 0;
    int i, k;
    char key[64];
    /* Same axis: the angle interpolates linearly.  t = k/64 is exact in
     * both builds; the inputs are the rounded matrices, the truth is the
     * double exp of the interpolated angle. */
    for (i = 0; i < 40; i++) {
        double z = rndr(-1, 1), ph = rndr(0, 2 * PI), r = sqrt(1 - z * z);
        double n[3] = {r * cos(ph), r * sin(ph), z};
        double al = rndr(-PI, PI), be = al + rndr(-3.1, 3.1);
        if (i < 3) { n[0] = i == 0; n[1] = i == 1; n[2] = i == 2; } /* coordinate axes */
        rot_of(m3_exp(al * n[0], al * n[1], al * n[2]), &a);
        rot_of(m3_exp(be * n[0], be * n[1], be * n[2]), &b);
        for (k = 0; k <= 64; k++) {
            double g = al + (be - al) * k / 64.0;
            ia_rot3_slerp(&a, &b, X(k / 64.0), &o);
            worst = fmax(worst, m3_maxdiff(m3_of(&o), m3_exp(g * n[0], g * n[1], g * n[2])));
        }
        /* the ends are the inputs, bit for bit (t outside [0, 1] clamps) */
        ia_rot3_slerp(&a, &b, 0, &o);
        CHECK(!memcmp(&o, &a, sizeof o));
        ia_rot3_slerp(&a, &b, IA_FIX_ONE, &o);
        CHECK(!memcmp(&o, &b, sizeof o));
        ia_rot3_slerp(&a, &b, X(-0.5), &o);
        CHECK(!memcmp(&o, &a, sizeof o));
        ia_rot3_slerp(&a, &b, X(1.5), &o);
        CHECK(!memcmp(&o, &b, sizeof o));
        if (i == 5) {
            ia_rot3_slerp(&a, &b, X(0.375), &o);
            ORACLE("slerp_axis_m00", ia_unit_to_double(o.m[0][0]), 2e-6);
            ORACLE("slerp_axis_m12", ia_unit_to_double(o.m[1][2]), 2e-6);
        }
    }
    /* fixed: Q30 log/exp throughout, so a few 1e-9; float: its rounding */
    CHECK_MSG(worst < TOLS(2e-8, 1.5e-6), "same-axis slerp: max entry error %.3g", worst);
    /* Random pairs against quaternion slerp. */
    for (i = 0; i < 300; i++) {
        M3 ma = m3_rnd(PI), mb = m3_rnd(PI);
        double t = (rnd32() % 257) / 256.0;
        rot_of(ma, &a);
        rot_of(mb, &b);
        ma = m3_of(&a);
        mb = m3_of(&b);
        ia_rot3_slerp(&a, &b, X(t), &o);
        if (m3_dist(ma, mb) > PI - 1e-3) continue; /* the arc's side is a coin toss there */
        worst_q = fmax(worst_q, m3_maxdiff(m3_of(&o), q_slerp(ma, mb, t)));
        if (i < 3) {
            snprintf(key, sizeof key, "slerp_rand%d_m01", i);
            ORACLE(key, ia_unit_to_double(o.m[0][1]), 2e-6);
        }
    }
    CHECK_MSG(worst_q < TOLS(2e-8, 1.5e-6), "random slerp vs quaternions: max entry error %.3g",
              worst_q);
    /* Near pi: the shorter arc, either side of pi; at exactly pi either
     * arc is shortest, and the middle is a quarter turn about the axis. */
    for (i = 0; i < 6; i++) {
        double z = rndr(-1, 1), ph = rndr(0, 2 * PI), r = sqrt(1 - z * z);
        double n[3] = {r * cos(ph), r * sin(ph), z}, al = rndr(-1, 1);
        double gap = i < 2 ? PI - 1e-3 : i < 4 ? PI - 2e-5 : PI + 2e-5, want = gap > PI ? gap - 2 * PI : gap;
        M3 ma;
        if (i == 0 || i == 5) { n[0] = i == 0; n[1] = 0; n[2] = i == 5; } /* whole angle on one axis */
        ma = m3_exp(al * n[0], al * n[1], al * n[2]);
        rot_of(ma, &a);
        rot_of(m3_mul(ma, m3_exp(gap * n[0], gap * n[1], gap * n[2])), &b);
        for (k = 1; k < 16; k++) {
            double g = want * k / 16.0;
            ia_rot3_slerp(&a, &b, X(k / 16.0), &o);
            worst_pi = fmax(worst_pi, m3_maxdiff(m3_of(&o), m3_mul(ma, m3_exp(g * n[0], g * n[1], g * n[2]))));
        }
    }
    /* near pi the axis comes from the symmetric part (as ia_rot3_to_rotvec),
     * as accurate: the same tolerances */
    CHECK_MSG(worst_pi < TOLS(2e-8, 1.5e-6), "near-pi slerp: max entry error %.3g", worst_pi);
    {
        M3 half;
        double dz;
        rot_of(m3_exp(0, 0, PI), &b);
        ia_rot3_identity(&a);
        ia_rot3_slerp(&a, &b, X(0.5), &o);
        half = m3_of(&o);
        dz = fabs(fabs(half.m[1][0]) - 1) + fabs(half.m[0][0]) + fabs(half.m[2][2] - 1);
        CHECK_MSG(dz < 1e-6, "slerp to a half turn: the middle is no quarter turn about z (%.3g)", dz);
    }
    printf("slerp: same axis %.2g, vs quaternions %.2g, near pi %.2g (max matrix entry error)\n",
           worst, worst_q, worst_pi);
}

static void test_interpolate(void)
{
    static ia_skeleton s;
    static ia_pose a, b, o;
    int j, k, bad = 0;
    memset(&s, 0, sizeof s);
    s.njoints = 5;
    for (j = 0; j < 5; j++) {
        rot_of(m3_rnd(PI), &a.rot[j]);
        rot_of(m3_rnd(PI), &b.rot[j]);
        a.pos[j] = ia_vec3_make(X(rndr(-100, 100)), X(rndr(-100, 100)), X(rndr(-100, 100)));
        b.pos[j] = ia_vec3_make(X(rndr(-100, 100)), X(rndr(-100, 100)), X(rndr(-100, 100)));
    }
    for (k = 0; k <= 16; k++) {
        ia_fix t = X(k / 16.0);
        ia_pose_interpolate(&s, &a, &b, t, &o);
        for (j = 0; j < 5; j++) {
            ia_rot3 r;
            double d = fabs(F(o.pos[j].x) - (F(a.pos[j].x) + (F(b.pos[j].x) - F(a.pos[j].x)) * k / 16.0)) +
                       fabs(F(o.pos[j].z) - (F(a.pos[j].z) + (F(b.pos[j].z) - F(a.pos[j].z)) * k / 16.0));
            ia_rot3_slerp(&a.rot[j], &b.rot[j], t, &r);
            if (memcmp(&r, &o.rot[j], sizeof r) || d > TOLS(2.0 / 65536, 1e-4)) bad++;
        }
    }
    CHECK_EQ_INT(bad, 0);
    ia_pose_interpolate(&s, &a, &b, 0, &o);
    CHECK(!memcmp(o.pos, a.pos, 5 * sizeof a.pos[0]) && !memcmp(o.rot, a.rot, 5 * sizeof a.rot[0]));
    ia_pose_interpolate(&s, &a, &b, IA_FIX_ONE, &o);
    CHECK(!memcmp(o.pos, b.pos, 5 * sizeof b.pos[0]) && !memcmp(o.rot, b.rot, 5 * sizeof b.rot[0]));
}

/* ======================================================================
 * The drift solve
 * ==================================================================== */
#define MAXN 600
static ia_rot3 incs[MAXN], incs_noisy[MAXN];

/* T0 R1 X ... Rn X in double. */
static M3 chain(M3 t0, const ia_rot3 *r, int n, M3 x)
{
    int k;
    for (k = 0; k < n; k++) t0 = m3_mul(m3_mul(t0, m3_of(&r[k])), x);
    return t0;
}

static void test_solve(void)
{
    static const int ns[] = {1, 2, 5, 30, 120, 600};
    int c, k, it, maxit = 0;
    char key[64];
    ia_rot3 t0, tn, x;
    ia_status st;
    for (c = 0; c < (int)(sizeof ns / sizeof ns[0]); c++) {
        int n = ns[c];
        /* a per-frame correction, its total kept below a half turn (a
         * bigger one has other solutions too: X' ending a full turn off) */
        double mag = fmin(0.02, 1.0 / n), err, endr;
        M3 mx, mt0, mtn, mxh;
        mx = m3_rnd(mag);
        mt0 = m3_rnd(PI);
        rot_of(mt0, &t0);
        mt0 = m3_of(&t0);
        for (k = 0; k < n; k++) rot_of(m3_rnd(c == 3 ? 0.5 : 0.1), &incs[k]);
        mtn = chain(mt0, incs, n, mx);
        rot_of(mtn, &tn);
        st = ia_drift_solve_rotation(&t0, incs, n, &tn, &x, 0, &it);
        CHECK_EQ_INT(st, IA_OK);
        mxh = m3_of(&x);
        err = m3_dist(mxh, mx);
        endr = m3_dist(chain(mt0, incs, n, mxh), mtn);
        /* X comes back to the rounding of Tn and of the products over n,
         * the end to about that times n */
        CHECK_MSG(err < TOLS(3e-8, 1.5e-6), "n %d: X off by %.3g rad", n, err);
        CHECK_MSG(endr < TOLS(1e-6, 1e-5), "n %d: the corrected end misses Tn by %.3g rad", n, endr);
        CHECK_MSG(it <= 4, "n %d: %d Newton iterations", n, it);
        maxit = it > maxit ? it : maxit;
        printf("solve n %3d: |X| %.4f rad, X error %.2g rad, end error %.2g rad, %d iterations\n", n,
               m3_ang(mx), err, endr, it);
        snprintf(key, sizeof key, "solve_n%d_iters", n);
        ORACLE(key, it, 1.0);
        snprintf(key, sizeof key, "solve_n%d_x_m01", n);
        ORACLE(key, ia_unit_to_double(x.m[0][1]), 2e-6);
        /* NULL iters is fine, and gives the same X */
        {
            ia_rot3 x2;
            CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, n, &tn, &x2, 0, NULL), IA_OK);
            CHECK(!memcmp(&x, &x2, sizeof x));
        }
    }
    /* Noisy increments: Tn from the true ones, X solved from noisy ones; the
     * corrected product must still end on Tn.  A large drift too: 0.3 rad
     * per frame over 10 frames (3 rad in all). */
    for (c = 0; c < 2; c++) {
        int n = c ? 10 : 120;
        double mag = c ? 0.3 : 0.008, endr, err;
        M3 mx = m3_rnd(mag), mt0 = m3_rnd(PI), mtn;
        if (m3_ang(mx) < mag / 2) mx = m3_exp(mag * 0.7, 0, mag * 0.7);
        rot_of(mt0, &t0);
        mt0 = m3_of(&t0);
        for (k = 0; k < n; k++) {
            rot_of(m3_rnd(0.1), &incs[k]);
            rot_of(m3_mul(m3_of(&incs[k]), m3_rnd(0.003)), &incs_noisy[k]);
        }
        mtn = chain(mt0, incs, n, mx);
        rot_of(mtn, &tn);
        st = ia_drift_solve_rotation(&t0, incs_noisy, n, &tn, &x, 0, &it);
        CHECK_EQ_INT(st, IA_OK);
        endr = m3_dist(chain(mt0, incs_noisy, n, m3_of(&x)), mtn);
        err = m3_dist(m3_of(&x), mx);
        CHECK_MSG(endr < TOLS(1e-6, 1e-5), "noisy n %d: the corrected end misses Tn by %.3g", n, endr);
        CHECK_MSG(err < 0.003, "noisy n %d: X off by %.3g rad", n, err);
        CHECK(it <= 6);
        maxit = it > maxit ? it : maxit;
        printf("solve noisy n %3d: |X| %.3f rad, X error %.2g rad (noise), end error %.2g rad, %d iterations\n",
               n, m3_ang(mx), err, endr, it);
        snprintf(key, sizeof key, "solve_noisy%d_iters", c);
        ORACLE(key, it, 1.0);
    }
    printf("solve: at most %d Newton iterations\n", maxit);

    /* Statuses. */
    ia_rot3_identity(&t0);
    ia_rot3_identity(&tn);
    CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 0, &tn, &x, 0, &it), IA_ERR_ARG);
    CHECK_EQ_INT(ia_drift_solve_rotation(NULL, incs, 3, &tn, &x, 0, &it), IA_ERR_ARG);
    CHECK_EQ_INT(ia_drift_solve_rotation(&t0, NULL, 3, &tn, &x, 0, &it), IA_ERR_ARG);
    CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 3, NULL, &x, 0, &it), IA_ERR_ARG);
    CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 3, &tn, NULL, 0, &it), IA_ERR_ARG);
    /* a pi turn per frame: M = I + R2^T has a zero eigenvalue */
    ia_rot3_identity(&incs[0]);
    rot_of(m3_exp(0, 0, PI), &incs[1]);
    rot_of(m3_exp(0.1, 0, PI), &tn);
    CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 2, &tn, &x, 0, &it), IA_ERR_SINGULAR);
    CHECK_EQ_INT(it, 0);
    /* a full turn about z in the interval: the corrections about x and y
     * average out over it, M's xy block is 0 */
    for (k = 0; k < 36; k++) rot_of(m3_exp(0, 0, 2 * PI / 36), &incs[k]);
    rot_of(m3_exp(0.05, 0, 0), &tn);
    CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 36, &tn, &x, 0, &it), IA_ERR_SINGULAR);
    /* one iteration allowed for a 0.3 rad drift: NOCONV, and x holds that
     * first step (closer than I) */
    {
        M3 mx = m3_exp(0.01, -0.02, 0.015), mtn;
        double d0, d1;
        for (k = 0; k < 20; k++) rot_of(m3_rnd(0.2), &incs[k]);
        mtn = chain(m3_of(&t0), incs, 20, mx);
        rot_of(mtn, &tn);
        CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 20, &tn, &x, 1, &it), IA_ERR_NOCONV);
        CHECK_EQ_INT(it, 1);
        d1 = m3_dist(m3_of(&x), mx);
        d0 = m3_ang(mx);
        CHECK_MSG(d1 < 0.1 * d0, "after one step X is %.3g rad off (from %.3g)", d1, d0);
        CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 20, &tn, &x, 2, &it), IA_ERR_NOCONV);
        CHECK_EQ_INT(ia_drift_solve_rotation(&t0, incs, 20, &tn, &x, 0, &it), IA_OK);
    }
}

/* ======================================================================
 * Real clips
 * ==================================================================== */
typedef struct clip {
    ia_skeleton s;
    ia_pose *p; /* n poses */
    int n;
    double height;
} clip;

/* Frames first .. first + n - 1 of a BVH file; 0 when absent (skipped). */
static int clip_load(clip *c, const char *rel, int first, int n)
{
    char path[600];
    const char *data = ia_t_data_dir();
    char *text;
    size_t at, len;
    int line, f, j;
    ia_bvh_error err;
    ia_bvh_reader rd;
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    static ia_xform w[INVANIM_MAX_JOINTS];
    if (!data) { SKIP("../shared/data absent: %s", rel); return 0; }
    snprintf(path, sizeof path, "%s/%s", data, rel);
    text = ia_t_slurp(path, &len);
    if (!text) { SKIP("%s absent", path); return 0; }
    if (ia_bvh_parse(text, len, &c->s, &at, &line, &err) != IA_OK || c->s.nframes < first + n) {
        CHECK_MSG(0, "%s: cannot read %d frames (line %d: %s)", path, first + n, err.line, err.msg);
        free(text);
        return 0;
    }
    c->p = (ia_pose *)malloc(sizeof(ia_pose) * (size_t)n);
    c->n = n;
    ia_bvh_reader_init(&rd, text, len, at, line);
    for (f = 0; f < first + n; f++) {
        if (ia_bvh_next_frame(&rd, &c->s, vals, &err) != IA_OK) {
            CHECK_MSG(0, "%s: frame %d: %s", path, f, err.msg);
            free(text);
            return 0;
        }
        if (f >= first) ia_pose_from_channels(&c->s, vals, &c->p[f - first]);
    }
    free(text);
    {
        double lo = 1e30, hi = -1e30;
        ia_fk(&c->s, &c->p[0], w);
        for (j = 0; j < c->s.njoints; j++) {
            lo = fmin(lo, F(w[j].t.y));
            hi = fmax(hi, F(w[j].t.y));
        }
        c->height = hi - lo;
    }
    return 1;
}

/* Mean and max world-position error over frames 1..n-1 and all nodes. */
static double pose_err(const ia_skeleton *s, const ia_pose *a, const ia_pose *b, int n, double *mx)
{
    static ia_xform wa[INVANIM_MAX_JOINTS], wb[INVANIM_MAX_JOINTS];
    double sum = 0;
    int k, j;
    if (mx) *mx = 0;
    for (k = 1; k < n; k++) {
        ia_fk(s, &a[k], wa);
        ia_fk(s, &b[k], wb);
        for (j = 0; j < s->njoints; j++) {
            double dx = F(wa[j].t.x) - F(wb[j].t.x), dy = F(wa[j].t.y) - F(wb[j].t.y),
                   dz = F(wa[j].t.z) - F(wb[j].t.z), d = sqrt(dx * dx + dy * dy + dz * dz);
            sum += d;
            if (mx && d > *mx) *mx = d;
        }
    }
    return sum / ((double)(n - 1) * s->njoints);
}

/* Drift the true poses as tracking would: every rotating part's increment
 * times exp(bias_j + noise), every position channel's increment plus
 * (pbias_j + noise) (bias as a fraction of the body height). */
static void drift(const clip *c, ia_pose *d, double rbias, double rnoise, double pbias, double pnoise)
{
    static double b[INVANIM_MAX_JOINTS][3], pb[INVANIM_MAX_JOINTS][3];
    const ia_skeleton *s = &c->s;
    int j, k, i;
    for (j = 0; j < s->njoints; j++) {
        M3 u = m3_rnd(PI); /* a random direction: the first column of a random rotation */
        for (i = 0; i < 3; i++) {
            b[j][i] = rbias * u.m[i][0];
            pb[j][i] = pbias * c->height * u.m[i][1];
        }
    }
    d[0] = c->p[0];
    for (k = 1; k < c->n; k++)
        for (j = 0; j < s->njoints; j++) {
            d[k].rot[j] = c->p[k].rot[j];
            d[k].pos[j] = c->p[k].pos[j];
            if (s->j[j].has_rot) {
                M3 inc = m3_mul(m3_T(m3_of(&c->p[k - 1].rot[j])), m3_of(&c->p[k].rot[j]));
                double n0 = rnoise * gauss(), n1 = rnoise * gauss(), n2 = rnoise * gauss();
                inc = m3_mul(inc, m3_exp(b[j][0] + n0, b[j][1] + n1, b[j][2] + n2));
                rot_of(m3_mul(m3_of(&d[k - 1].rot[j]), inc), &d[k].rot[j]);
                ia_rot3_orthonormalize(&d[k].rot[j]);
            }
            if (s->j[j].has_pos) {
                double e[3], h = c->height;
                e[0] = pb[j][0] + pnoise * h * gauss();
                e[1] = pb[j][1] + pnoise * h * gauss();
                e[2] = pb[j][2] + pnoise * h * gauss();
                d[k].pos[j] = ia_vec3_make(
                    X(F(d[k - 1].pos[j].x) + F(c->p[k].pos[j].x) - F(c->p[k - 1].pos[j].x) + e[0]),
                    X(F(d[k - 1].pos[j].y) + F(c->p[k].pos[j].y) - F(c->p[k - 1].pos[j].y) + e[1]),
                    X(F(d[k - 1].pos[j].z) + F(c->p[k].pos[j].z) - F(c->p[k - 1].pos[j].z) + e[2]));
            }
        }
}

/* The last frame against the keyframe: worst rotation (rad) and position
 * (file units) difference. */
static void end_match(const clip *c, const ia_pose *last, const ia_pose *key, double *rot, double *pos)
{
    int j;
    *rot = *pos = 0;
    for (j = 0; j < c->s.njoints; j++) {
        *rot = fmax(*rot, rot_dist(&last->rot[j], &key->rot[j]));
        *pos = fmax(*pos, fabs(F(last->pos[j].x) - F(key->pos[j].x)) +
                              fabs(F(last->pos[j].y) - F(key->pos[j].y)) +
                              fabs(F(last->pos[j].z) - F(key->pos[j].z)));
    }
}

/* Drift: 0.003 rad a frame per part (a random axis each) and 0.2% of the
 * body height a frame per position channel; noise 0.0005 rad and 0.03% a
 * frame.  Measured when written: CMU 131_01 frames 300-420 (38 nodes),
 * bias only: mean joint error 3.43 -> 1.3e-6 units (fixed; float 1.3e-5);
 * with noise 2.86 -> 0.056 (51x), the end 1.3e-7 rad off the keyframe
 * (float 6e-6).  Bandai walk frames 30-90 (27 nodes, position channels on
 * all): 21.9 -> 2.6e-6; with noise 30.0 -> 0.53 (56x). */
static void test_correct_clip(const char *rel, int first, int n, const char *tag)
{
    clip c;
    ia_pose *d;
    double e_drift, e_corr, m_drift, m_corr, er, ep;
    char key[96];
    ia_status st;
    if (!clip_load(&c, rel, first, n)) return;
    d = (ia_pose *)malloc(sizeof(ia_pose) * (size_t)n);

    /* Constant bias only (the paper's model exactly): the truth returns. */
    drift(&c, d, 0.003, 0, 0.002, 0);
    e_drift = pose_err(&c.s, d, c.p, n, NULL);
    st = ia_drift_correct(&c.s, d, n, &c.p[n - 1]);
    CHECK_EQ_INT(st, IA_OK);
    e_corr = pose_err(&c.s, d, c.p, n, &m_corr);
    CHECK_MSG(e_corr < 1e-4 * c.height, "%s: bias only: corrected mean error %.3g (height %.3g)", tag,
              e_corr, c.height);
    printf("correct %s (%d nodes, %d frames): bias only: mean joint error %.4g -> %.3g (max %.3g), "
           "%.2g%% of height\n",
           tag, c.s.njoints, n, e_drift, e_corr, m_corr, 100 * e_corr / c.height);

    /* Bias plus per-frame noise: a random walk stays behind, which no
     * constant correction removes, but the bias dominates. */
    drift(&c, d, 0.003, 0.0005, 0.002, 0.0003);
    e_drift = pose_err(&c.s, d, c.p, n, &m_drift);
    st = ia_drift_correct(&c.s, d, n, &c.p[n - 1]);
    CHECK_EQ_INT(st, IA_OK);
    e_corr = pose_err(&c.s, d, c.p, n, &m_corr);
    end_match(&c, &d[n - 1], &c.p[n - 1], &er, &ep);
    CHECK_MSG(e_corr * 5 < e_drift, "%s: mean joint error %.3g -> %.3g only", tag, e_drift, e_corr);
    CHECK_MSG(er < TOLS(2e-6, 1e-5), "%s: last frame's rotations %.3g rad off the keyframe", tag, er);
    CHECK_MSG(ep <= TOLS(0, 1e-4 * c.height), "%s: last frame's positions %.3g off the keyframe", tag, ep);
    printf("correct %s: bias + noise: mean joint error %.4g -> %.4g (%.1fx), max %.4g -> %.4g; "
           "end vs key %.2g rad, %.2g units\n",
           tag, e_drift, e_corr, e_drift / e_corr, m_drift, m_corr, er, ep);
    snprintf(key, sizeof key, "correct_%s_err", tag);
    ORACLE(key, e_corr / c.height, 2e-4);

    /* Argument errors. */
    CHECK_EQ_INT(ia_drift_correct(&c.s, d, 1, &c.p[n - 1]), IA_ERR_ARG);
    CHECK_EQ_INT(ia_drift_correct(NULL, d, n, &c.p[n - 1]), IA_ERR_ARG);
    CHECK_EQ_INT(ia_drift_correct(&c.s, NULL, n, &c.p[n - 1]), IA_ERR_ARG);
    CHECK_EQ_INT(ia_drift_correct(&c.s, d, n, NULL), IA_ERR_ARG);
    free(d);
    free(c.p);
}

/* A part spinning a full turn in the interval: no constant correction
 * exists (SINGULAR), the end error is spread by slerp instead, and the
 * interval still ends on the keyframe. */
static void test_correct_singular(void)
{
    static const char *bvh =
        "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
        "Xrotation Yrotation\n JOINT A\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Xrotation "
        "Yrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
    static ia_skeleton s;
    static ia_pose p[37], key;
    size_t at;
    int line, k;
    ia_bvh_error err;
    double er, mid;
    CHECK_EQ_INT(ia_bvh_parse(bvh, strlen(bvh), &s, &at, &line, &err), IA_OK);
    for (k = 0; k < 37; k++) {
        p[k].pos[0] = p[k].pos[1] = p[k].pos[2] = ia_vec3_make(0, 0, 0);
        p[k].pos[1].x = IA_FIX_ONE;
        p[k].pos[2].y = IA_FIX_ONE;
        ia_rot3_identity(&p[k].rot[0]);
        ia_rot3_identity(&p[k].rot[2]);
        /* the truth turns 10 degrees a frame about z; the tracker 10.1 and
         * a little about x */
        rot_of(m3_exp(0.002 * k, 0, (2 * PI / 36) * 1.01 * k), &p[k].rot[1]);
    }
    key = p[36];
    rot_of(m3_exp(0, 0, 0), &key.rot[1]);
    CHECK_EQ_INT(ia_drift_correct(&s, p, 37, &key), IA_ERR_SINGULAR);
    er = rot_dist(&p[36].rot[1], &key.rot[1]);
    CHECK_MSG(er < 1e-5, "singular fallback: the end is %.3g rad off the keyframe", er);
    /* half way the spread error is half the end's */
    mid = fabs(m3_ang(m3_mul(m3_T(m3_exp(0.002 * 18, 0, (2 * PI / 36) * 1.01 * 18)), m3_of(&p[18].rot[1]))) -
               0.5 * m3_ang(m3_exp(0.002 * 36, 0, (2 * PI / 36) * 1.01 * 36)));
    CHECK_MSG(mid < 1e-4, "singular fallback: the middle frame's correction is off by %.3g", mid);
}

/* slow: the clip's first second (the actor starts walking), where the
 * joints barely accelerate over the gap; else mid-walk, where a knee swings
 * through the gap and slerp (which cannot know) misses by up to 10-12
 * degrees: only reported, and loosely bounded. */
static void test_fill_hidden(int first, int slow)
{
    clip c;
    static uint8_t hid[121 * INVANIM_MAX_JOINTS];
    ia_pose *p;
    int nj, j, k, cnt, want = 0, bad_slerp = 0, bad_keep = 0, nrun = 0, runj[6];
    double worst_slerp = 0, sum_err = 0, max_err = 0, sum_motion = 0;
    const int n = 121, k0 = 40, k1 = 52; /* the run: frames 40..51, 0.1 s at 120 fps */
    if (!clip_load(&c, "mocap/cmu/131_01.bvh", first, n)) return;
    nj = c.s.njoints;
    p = (ia_pose *)malloc(sizeof(ia_pose) * (size_t)n);
    memcpy(p, c.p, sizeof(ia_pose) * (size_t)n);
    memset(hid, 0, sizeof hid);
    /* six rotating joints hidden in the middle run */
    for (j = 1; j < nj && nrun < 6; j += 4)
        if (c.s.j[j].has_rot) {
            runj[nrun++] = j;
            for (k = k0; k < k1; k++) hid[k * nj + j] = 1;
            want += k1 - k0;
        }
    /* one hidden at the start, one at the end, one throughout */
    for (k = 0; k < 5; k++) hid[k * nj + 2] = 1;
    for (k = n - 5; k < n; k++) hid[k * nj + 3] = 1;
    for (k = 0; k < n; k++) hid[k * nj + 6] = 1;
    want += 10;
    for (k = 0; k < 5; k++) p[k].rot[2] = p[k].rot[1]; /* garbage where hidden */
    cnt = ia_pose_fill_hidden(&c.s, p, n, hid);
    CHECK_EQ_INT(cnt, want);
    for (j = 0; j < nrun; j++) {
        int jj = runj[j];
        double motion = rot_dist(&c.p[k0 - 1].rot[jj], &c.p[k1].rot[jj]);
        sum_motion += motion;
        for (k = k0; k < k1; k++) {
            double t = (double)(k - (k0 - 1)) / (k1 - (k0 - 1));
            M3 want_m = q_slerp(m3_of(&c.p[k0 - 1].rot[jj]), m3_of(&c.p[k1].rot[jj]), t);
            double e = m3_dist(m3_of(&p[k].rot[jj]), want_m), et = rot_dist(&p[k].rot[jj], &c.p[k].rot[jj]);
            worst_slerp = fmax(worst_slerp, e);
            sum_err += et;
            max_err = fmax(max_err, et);
        }
    }
    /* t = i / 13 is rounded to Q16.16 (fixed): 7.6e-6 of the arc */
    if (worst_slerp > TOLS(1e-5, 2e-6)) bad_slerp++;
    CHECK_MSG(!bad_slerp, "filled rotations %.3g rad off the slerp of their neighbours", worst_slerp);
    for (k = 0; k < 5; k++) if (memcmp(&p[k].rot[2], &c.p[5].rot[2], sizeof(ia_rot3))) bad_keep++;
    for (k = n - 5; k < n; k++) if (memcmp(&p[k].rot[3], &c.p[n - 6].rot[3], sizeof(ia_rot3))) bad_keep++;
    for (k = 0; k < n; k++) if (memcmp(&p[k].rot[6], &c.p[k].rot[6], sizeof(ia_rot3))) bad_keep++;
    for (k = 0; k < n; k++)
        for (j = 0; j < nj; j++)
            if (!hid[k * nj + j] && memcmp(&p[k].rot[j], &c.p[k].rot[j], sizeof(ia_rot3))) bad_keep++;
    CHECK_EQ_INT(bad_keep, 0);
    sum_err /= nrun * (k1 - k0);
    if (slow)
        CHECK_MSG(sum_err < 0.01 && max_err < 0.03,
                  "filled vs truth: mean %.3g max %.3g rad (mean motion over the gap %.3g rad)",
                  sum_err, max_err, sum_motion / nrun);
    else
        CHECK_MSG(sum_err < 0.05 && max_err < 0.3, "filled vs truth: mean %.3g max %.3g rad", sum_err,
                  max_err);
    printf("fill_hidden (frames %d..%d, %s): %d rotations filled, vs slerp %.2g rad, vs truth mean "
           "%.4f max %.4f rad (%.2f deg; the joints moved %.3f rad over the 12-frame gap)\n",
           first, first + n - 1, slow ? "slow start" : "mid-walk", cnt, worst_slerp, sum_err, max_err,
           max_err * 180 / PI, sum_motion / nrun);
    ORACLE(slow ? "fill_err_slow" : "fill_err_walk", sum_err, 1e-4);
    CHECK_EQ_INT(ia_pose_fill_hidden(&c.s, p, 0, hid), 0);
    CHECK_EQ_INT(ia_pose_fill_hidden(&c.s, p, n, NULL), 0);
    free(p);
    free(c.p);
}

/* ======================================================================
 * The paper's Fig. 3: drift of accumulated tracking, corrected at the
 * next keyframe
 *
 * A still texture (generated: sinusoids and blobs) is moved frame by frame
 * (bilinear resampling into 160 x 120 8-bit frames, sensor noise of 2 gray
 * levels); a 40 x 30 rectangle is tracked by accumulating LK flow frame to
 * frame; the true pose of the last frame is then the keyframe.  Measured
 * when written (both builds alike, to 0.001 px):
 *  - round a circle of radius 20 px in 60 frames, steady exposure, LK's
 *    default 21-px windows: each frame's error is unbiased, so the sum is a
 *    random walk of a few 0.01 px (end 0.005 px, max 0.023) that no linear
 *    spread can remove (corrected max 0.026).  Asserted: below 0.1 px, and
 *    the correction does no harm.
 *  - the same with auto-exposure darkening 0.5% a frame (30% over the
 *    circle) and 11-px windows (a limb's width at this size): brightness
 *    constancy fails the same way every frame, the error gets a bias and
 *    the drift grows steadily, as in the paper's figure: end 0.47 px, mean
 *    0.21, max 0.47; corrected mean 0.030, max 0.051 (7x, 9x).  (With 21-px
 *    windows the same ramp drifts 0.08 px.)  Asserted: end above 0.25 px
 *    (half the measured drift, 50 times the steady case's), corrected mean
 *    and max 4x below the accumulated ones.
 *  - the image turning 1.5 degrees a frame about its centre (90 degrees):
 *    the rectangle's orientation (Procrustes fit of its tracked grid) comes
 *    out 3.5% short every frame, a steady bias: 3.2 degrees short at the
 *    end; ia_drift_solve_rotation finds X = 9.2e-4 rad about z in 2
 *    iterations and the corrected orientation is within 1.1e-3 rad
 *    throughout (50-60x better).  With the exposure ramp and 11-px
 *    windows: 1.1 degrees, corrected 9-13x.  Asserted: end above 0.03
 *    (0.01) rad, corrected 4x below, X about z only.
 * ==================================================================== */
#define FW 160
#define FH 120
#define BW 256
#define BH 224
#define NFR 60 /* frame pairs: frames 0..60 */
static double big[BH][BW];
static uint8_t frm[2][FW * FH];

/* A still texture: sinusoids of 7-27 px wavelength and Gaussian blobs. */
static void tex_make(void)
{
    double sk[12][4], bl[40][4];
    int i, x, y;
    lcg_s = 0x243F6A8885A308D3ull; /* its own seed: the texture does not depend on the tests before */
    for (i = 0; i < 12; i++) {
        double a = rndr(0, 2 * PI), lam = rndr(7, 27);
        sk[i][0] = cos(a) * 2 * PI / lam;
        sk[i][1] = sin(a) * 2 * PI / lam;
        sk[i][2] = rndr(0, 2 * PI);
        sk[i][3] = rndr(8, 18);
    }
    for (i = 0; i < 40; i++) {
        bl[i][0] = rndr(0, BW);
        bl[i][1] = rndr(0, BH);
        bl[i][2] = rndr(3, 9);
        bl[i][3] = rndr(-60, 60);
    }
    for (y = 0; y < BH; y++)
        for (x = 0; x < BW; x++) {
            double v = 128;
            for (i = 0; i < 12; i++) v += sk[i][3] * sin(sk[i][0] * x + sk[i][1] * y + sk[i][2]);
            for (i = 0; i < 40; i++) {
                double dx = x - bl[i][0], dy = y - bl[i][1];
                v += bl[i][3] * exp(-(dx * dx + dy * dy) / (2 * bl[i][2] * bl[i][2]));
            }
            big[y][x] = v < 0 ? 0 : v > 255 ? 255 : v;
        }
}
static double big_at(double x, double y)
{
    int ix, iy;
    double fx, fy;
    x = fmin(fmax(x, 0), BW - 1.001);
    y = fmin(fmax(y, 0), BH - 1.001);
    ix = (int)x; iy = (int)y; fx = x - ix; fy = y - iy;
    return (1 - fy) * ((1 - fx) * big[iy][ix] + fx * big[iy][ix + 1]) +
           fy * ((1 - fx) * big[iy + 1][ix] + fx * big[iy + 1][ix + 1]);
}
/* Frame k: the texture shifted by (dx, dy) and turned by phi about the
 * frame's centre (bilinear resampling), times the exposure gain, plus
 * sensor noise; 8-bit. */
static void frame_make(uint8_t *img, double dx, double dy, double phi, double gain, double noise)
{
    double c = cos(phi), s = sin(phi);
    int x, y;
    for (y = 0; y < FH; y++)
        for (x = 0; x < FW; x++) {
            double u = x - FW / 2.0 - dx, v = y - FH / 2.0 - dy, g;
            g = gain * big_at(BW / 2.0 + c * u + s * v, BH / 2.0 - s * u + c * v);
            g += noise * gauss();
            img[y * FW + x] = (uint8_t)(g < 0 ? 0 : g > 255 ? 255 : g + 0.5);
        }
}

typedef struct fig3 {
    double tx[NFR + 1], ty[NFR + 1], tphi[NFR + 1]; /* the truth */
    double cx[NFR + 1], cy[NFR + 1], th[NFR + 1];   /* accumulated tracking */
    double dth[NFR + 1];                            /* per-frame orientation increments */
} fig3;

/* Track the 40 x 30 rectangle through frames 0..NFR: each frame, a 5 x 4
 * grid of points placed by the accumulated pose (centre, orientation) is
 * tracked by LK into the next frame on its own, and the pose moves by the
 * points' rigid fit (Procrustes).  rot: the image turns about its centre
 * (1.5 degrees a frame), else it moves round a circle of radius 20 px
 * (2.1 px a frame). */
static int fig3_track(fig3 *f, int rot, double gain_step, double noise, int win)
{
    ia_lk_params lp;
    ia_pyramid pyr[2];
    void *mem[2];
    size_t nb;
    int k, i, cur = 0;
    ia_lk_default_params(&lp);
    lp.win = win;
    nb = ia_pyramid_bytes(FW, FH, lp.max_level + 1, lp.win, IA_PYR_DERIVS);
    mem[0] = malloc(nb);
    mem[1] = malloc(nb);
    lcg_s = 0x13198A2E03707344ull; /* the sensor noise */
    for (k = 0; k <= NFR; k++) {
        double a = 2 * PI * k / NFR;
        ia_image im;
        f->tphi[k] = rot ? k * 1.5 * PI / 180 : 0;
        f->tx[k] = FW / 2.0 + (rot ? 0 : 20 * cos(a) - 20);
        f->ty[k] = FH / 2.0 + (rot ? 0 : 20 * sin(a));
        frame_make(frm[cur], f->tx[k] - FW / 2.0, f->ty[k] - FH / 2.0, f->tphi[k], 1 + gain_step * k, noise);
        im.data = frm[cur]; im.width = FW; im.height = FH; im.stride = FW;
        if (ia_pyramid_build(&pyr[cur], &im, lp.max_level + 1, lp.win, IA_PYR_DERIVS, mem[cur], nb)) {
            CHECK(0);
            break;
        }
        if (k == 0) {
            f->cx[0] = f->tx[0]; f->cy[0] = f->ty[0]; f->th[0] = f->tphi[0]; f->dth[0] = 0;
        } else {
            ia_point a0[20], a1[20];
            uint8_t st[20];
            double pcx = 0, pcy = 0, qcx = 0, qcy = 0, sc = 0, ss = 0, c0 = cos(f->th[k - 1]), s0 = sin(f->th[k - 1]);
            double px[20], py[20];
            int m = 0;
            for (i = 0; i < 20; i++) {
                double gx = -20 + 10 * (i % 5), gy = -15 + 10 * (i / 5);
                px[i] = f->cx[k - 1] + c0 * gx - s0 * gy;
                py[i] = f->cy[k - 1] + s0 * gx + c0 * gy;
                a0[i].x = X(px[i]); a0[i].y = X(py[i]);
            }
            CHECK_EQ_INT(ia_lk_track(&pyr[1 - cur], &pyr[cur], a0, a1, st, NULL, 20, &lp), IA_OK);
            for (i = 0; i < 20; i++)
                if (st[i]) { pcx += px[i]; pcy += py[i]; qcx += F(a1[i].x); qcy += F(a1[i].y); m++; }
            CHECK(m == 20);
            if (!m) m = 1;
            pcx /= m; pcy /= m; qcx /= m; qcy /= m;
            for (i = 0; i < 20; i++)
                if (st[i]) {
                    double ax = px[i] - pcx, ay = py[i] - pcy, bx = F(a1[i].x) - qcx, by = F(a1[i].y) - qcy;
                    sc += ax * bx + ay * by;
                    ss += ax * by - ay * bx;
                }
            f->dth[k] = atan2(ss, sc);
            f->th[k] = f->th[k - 1] + f->dth[k];
            f->cx[k] = f->cx[k - 1] + qcx - pcx;
            f->cy[k] = f->cy[k - 1] + qcy - pcy;
        }
        cur = 1 - cur;
    }
    free(mem[0]);
    free(mem[1]);
    return 1;
}

/* Position drift: the accumulated centre against the true arc, then
 * corrected by ia_drift_correct on a one-node skeleton whose root
 * translation is the 2-D point (the end frame as the keyframe). */
static void test_fig3_position(const char *tag, double gain_step, int win, int strict)
{
    static fig3 f;
    static ia_skeleton s;
    static ia_pose p[NFR + 1], key;
    double e_end, e_mean = 0, e_max = 0, c_mean = 0, c_max = 0, c_end;
    int k;
    char okey[64];
    fig3_track(&f, 0, gain_step, 2.0, win);
    memset(&s, 0, sizeof s);
    s.njoints = 1;
    s.j[0].parent = -1;
    s.j[0].has_pos = 1;
    for (k = 0; k <= NFR; k++) {
        p[k].pos[0] = ia_vec3_make(X(f.cx[k]), X(f.cy[k]), 0);
        ia_rot3_identity(&p[k].rot[0]);
        if (k) {
            double e = hypot(f.cx[k] - f.tx[k], f.cy[k] - f.ty[k]);
            e_mean += e / NFR;
            e_max = fmax(e_max, e);
        }
    }
    e_end = hypot(f.cx[NFR] - f.tx[NFR], f.cy[NFR] - f.ty[NFR]);
    key = p[NFR];
    key.pos[0] = ia_vec3_make(X(f.tx[NFR]), X(f.ty[NFR]), 0);
    CHECK_EQ_INT(ia_drift_correct(&s, p, NFR + 1, &key), IA_OK);
    for (k = 1; k <= NFR; k++) {
        double e = hypot(F(p[k].pos[0].x) - f.tx[k], F(p[k].pos[0].y) - f.ty[k]);
        c_mean += e / NFR;
        c_max = fmax(c_max, e);
    }
    c_end = hypot(F(p[NFR].pos[0].x) - f.tx[NFR], F(p[NFR].pos[0].y) - f.ty[NFR]);
    CHECK_MSG(c_end < 1e-4, "%s: the corrected end is %.3g px off the keyframe", tag, c_end);
    if (strict) {
        CHECK_MSG(e_end > 0.25, "%s: accumulated tracking ends only %.3g px off", tag, e_end);
        CHECK_MSG(c_mean * 4 < e_mean && c_max * 4 < e_max,
                  "%s: corrected mean %.3g max %.3g px vs %.3g, %.3g accumulated", tag, c_mean, c_max,
                  e_mean, e_max);
    } else {
        /* LK on a steady image: the per-frame errors are unbiased, their
         * sum a random walk of a few 0.01 px; the correction pins the end
         * and does no harm elsewhere. */
        CHECK_MSG(e_end < 0.1 && e_max < 0.1, "%s: end %.3g, max %.3g px", tag, e_end, e_max);
        CHECK_MSG(c_max < e_max + 0.02, "%s: corrected max %.3g px vs %.3g", tag, c_max, e_max);
    }
    printf("fig3 position %s: accumulated end %.3f px, mean %.3f max %.3f; corrected mean %.3f max "
           "%.3f (%.1fx, %.1fx)\n",
           tag, e_end, e_mean, e_max, c_mean, c_max, e_mean / c_mean, e_max / c_max);
    snprintf(okey, sizeof okey, "fig3_%s_end", tag);
    ORACLE(okey, e_end, 0.1 + 0.5 * e_end);
}

/* Orientation drift: the image turns about its centre; the accumulated
 * orientation increments, embedded as rotations about z, corrected by
 * ia_drift_solve_rotation against the true end orientation. */
static void test_fig3_rotation(const char *tag, double gain_step, int win, double min_end)
{
    static fig3 f;
    static ia_rot3 r[NFR];
    ia_rot3 t0, tn, x;
    M3 acc, xm;
    double e_end, e_mean = 0, e_max = 0, c_mean = 0, c_max = 0, c_end = 0, xz, xo;
    int k, it;
    char okey[64];
    ia_status st;
    fig3_track(&f, 1, gain_step, 2.0, win);
    for (k = 1; k <= NFR; k++) {
        double e = fabs(f.th[k] - f.tphi[k]);
        e_mean += e / NFR;
        e_max = fmax(e_max, e);
        rot_of(m3_exp(0, 0, f.dth[k]), &r[k - 1]);
    }
    e_end = fabs(f.th[NFR] - f.tphi[NFR]);
    ia_rot3_identity(&t0);
    rot_of(m3_exp(0, 0, f.tphi[NFR]), &tn);
    st = ia_drift_solve_rotation(&t0, r, NFR, &tn, &x, 0, &it);
    CHECK_EQ_INT(st, IA_OK);
    xm = m3_of(&x);
    xz = atan2(xm.m[1][0], xm.m[0][0]);
    xo = fabs(xm.m[0][2]) + fabs(xm.m[1][2]) + fabs(xm.m[2][0]) + fabs(xm.m[2][1]);
    CHECK_MSG(xo < 1e-6, "%s: the correction leaves the image plane (%.3g)", tag, xo);
    acc = m3_of(&t0);
    for (k = 1; k <= NFR; k++) {
        double e;
        acc = m3_mul(m3_mul(acc, m3_of(&r[k - 1])), xm);
        e = m3_dist(acc, m3_exp(0, 0, f.tphi[k]));
        c_mean += e / NFR;
        c_max = fmax(c_max, e);
        if (k == NFR) c_end = e;
    }
    CHECK_MSG(c_end < 1e-5, "%s: the corrected end is %.3g rad off the keyframe", tag, c_end);
    CHECK_MSG(e_end > min_end, "%s: accumulated orientation ends only %.3g rad off", tag, e_end);
    CHECK_MSG(c_mean * 4 < e_mean && c_max * 4 < e_max,
              "%s: corrected mean %.3g max %.3g rad vs %.3g, %.3g accumulated", tag, c_mean, c_max,
              e_mean, e_max);
    printf("fig3 rotation %s: accumulated end %.2e rad (%.3f deg), mean %.2e max %.2e; X %.2e rad "
           "about z, %d iterations; corrected mean %.2e max %.2e (%.1fx, %.1fx)\n",
           tag, e_end, e_end * 180 / PI, e_mean, e_max, xz, it, c_mean, c_max, e_mean / c_mean,
           e_max / c_max);
    snprintf(okey, sizeof okey, "fig3_rot_%s_end", tag);
    ORACLE(okey, e_end, 0.002 + 0.2 * e_end);
}

int main(void)
{
    TEST_BEGIN("test_drift");
    test_slerp();
    test_interpolate();
    test_solve();
    test_correct_clip("mocap/cmu/131_01.bvh", 300, 121, "cmu");
    test_correct_clip("mocap/bandai/dataset-1/dataset-1_walk_normal_001.bvh", 30, 61, "bandai");
    test_correct_singular();
    test_fill_hidden(0, 1);
    test_fill_hidden(300, 0);
    tex_make();
    test_fig3_position("steady", 0, 21, 0);
    test_fig3_position("exposure", -0.005, 11, 1);
    test_fig3_rotation("steady", 0, 21, 0.03);
    test_fig3_rotation("exposure", -0.005, 11, 0.01);
    return TEST_END();
}
