/*
 * tests/test_numerics.c - Q16.16 scalars, trigonometry, exp/log and the 3-D
 * linear algebra of invanim.c sections 3 and 4.
 *
 * Truths are closed forms in double (libm) on the exact input values; the
 * float build's values are recorded as the oracle the fixed build is then
 * compared with.  Tolerances are the accuracy each routine promises in the
 * fixed build (tighter than the header's where this implementation
 * guarantees more: the comment at each says why), and float-rounding sized
 * in the float build.  Inputs come from a fixed-seed LCG, plus extremes.
 */
#include "tests/test.h"

#define ULP (1.0 / 65536.0)
#define UULP (1.0 / 1073741824.0)
#define PI 3.14159265358979323846
#define D2R (PI / 180.0)
/* half an ulp plus the double reference's own rounding (a tie computed in
 * double may land a hair above 0.5 ulp) */
#define HALFU (0.5 * ULP + 1e-11)
#define HALFUU (0.5 * UULP + 1e-15)

/* ---- deterministic inputs ---- */
static uint64_t lcg_s = 0x9E3779B97F4A7C15ull;
static uint32_t rnd32(void) {
    lcg_s = lcg_s * 6364136223846793005ull + 1442695040888963407ull;
    return (uint32_t)(lcg_s >> 32);
}
static double rndu(void) { return rnd32() / 4294967296.0; } /* [0, 1) */
static double rndr(double lo, double hi) { return lo + (hi - lo) * rndu(); }
/* A Q16-exact value in [lo, hi]: both builds then see the same number. */
static double q16(double d) {
    double m = 2147483647.0 / 65536.0;
    d = floor(d * 65536.0 + 0.5) / 65536.0;
    return d > m ? m : d < -m ? -m : d;
}
static ia_fix rq(double lo, double hi) { return ia_fix_from_double(q16(rndr(lo, hi))); }
/* (one draw per statement: argument evaluation order is unspecified) */
static ia_vec3 rv3(double lo, double hi) {
    ia_fix x = rq(lo, hi), y = rq(lo, hi), z = rq(lo, hi);
    return ia_vec3_make(x, y, z);
}
/* Log-uniform magnitude in [2^lo2, 2^hi2], random sign. */
static double rlog(double lo2, double hi2) {
    double v = pow(2.0, rndr(lo2, hi2));
    return (rnd32() & 1) ? -v : v;
}

static double F(ia_fix x) { return ia_fix_to_double(x); }
static double U(ia_unit x) { return ia_unit_to_double(x); }
static double q16(double d);
static ia_fix fx(double d) { return ia_fix_from_double(q16(d)); }
static ia_unit ux(double d) { return ia_unit_from_double(d); }
static double satd(double v) /* the fixed range (float: no saturation) */
{
    double m = FIXB ? 2147483647.0 / 65536.0 : 1e300;
    return v > m ? m : v < -m ? -m : v;
}

/* ---- max error bookkeeping ---- */
typedef struct {
    const char *name;
    double max, unit;
    long n;
} errstat;
static errstat stats[64];
static int nstats;
static void track(const char *name, double err, double unit) {
    int i;
    for (i = 0; i < nstats; i++)
        if (strcmp(stats[i].name, name) == 0) break;
    if (i == nstats && nstats < 64) {
        stats[nstats].name = name;
        stats[nstats].unit = unit;
        stats[nstats].max = 0;
        nstats++;
    }
    if (i < 64) {
        if (err > stats[i].max) stats[i].max = err;
        stats[i].n++;
    }
}
/* CHECK_NEAR plus a record of the worst error under a name. */
#define NEAR(name, unit, got, want, tol)                                                                     \
    do {                                                                                                     \
        double ng_ = (got), nw_ = (want);                                                                    \
        track(name, fabs(ng_ - nw_), unit);                                                                  \
        CHECK_NEAR(ng_, nw_, tol);                                                                           \
    } while (0)

static int okey_n;
static char okey_buf[64];
static const char *okey(const char *p) {
    snprintf(okey_buf, sizeof okey_buf, "%s_%d", p, okey_n++);
    return okey_buf;
}

/* ---- double closed forms ---- */
typedef struct {
    double m[3][3];
} dmat;
static dmat dmul(dmat a, dmat b) {
    dmat c;
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            c.m[i][j] = 0;
            for (k = 0; k < 3; k++) c.m[i][j] += a.m[i][k] * b.m[k][j];
        }
    return c;
}
static dmat daxis(int a, double rad) {
    dmat r;
    int i = (a + 1) % 3, j = (a + 2) % 3;
    memset(&r, 0, sizeof r);
    r.m[a][a] = 1;
    r.m[i][i] = r.m[j][j] = cos(rad);
    r.m[i][j] = -sin(rad);
    r.m[j][i] = sin(rad);
    return r;
}
static dmat deuler(ia_euler_order o, const ia_fix deg[3]) {
    dmat r = daxis(ia_euler_axis(o, 0), F(deg[0]) * D2R);
    r = dmul(r, daxis(ia_euler_axis(o, 1), F(deg[1]) * D2R));
    return dmul(r, daxis(ia_euler_axis(o, 2), F(deg[2]) * D2R));
}
static dmat drodrigues(double wx, double wy, double wz) {
    dmat r;
    double t = sqrt(wx * wx + wy * wy + wz * wz), n[3], c, s;
    int a, b;
    if (t == 0) {
        memset(&r, 0, sizeof r);
        r.m[0][0] = r.m[1][1] = r.m[2][2] = 1;
        return r;
    }
    n[0] = wx / t;
    n[1] = wy / t;
    n[2] = wz / t;
    c = cos(t);
    s = sin(t);
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++)
            r.m[a][b] = (1 - c) * n[a] * n[b] + (a == b ? c : (b == (a + 1) % 3 ? -s : s) * n[3 - a - b]);
    return r;
}
static dmat rot2d(const ia_rot3 *r) {
    dmat d;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) d.m[i][j] = U(r->m[i][j]);
    return d;
}
static void d2rot(dmat d, ia_rot3 *r) {
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) r->m[i][j] = ux(d.m[i][j]);
}
static double dmaxdiff(dmat a, dmat b) {
    double m = 0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if (fabs(a.m[i][j] - b.m[i][j]) > m) m = fabs(a.m[i][j] - b.m[i][j]);
    return m;
}
/* max |R^T R - I| and |det - 1| */
static double orth_err(const ia_rot3 *r) {
    dmat d = rot2d(r), t;
    double e = 0, det;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) t.m[i][j] = d.m[j][i];
    t = dmul(t, d);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) e = fmax(e, fabs(t.m[i][j] - (i == j)));
    det = d.m[0][0] * (d.m[1][1] * d.m[2][2] - d.m[1][2] * d.m[2][1]) -
          d.m[0][1] * (d.m[1][0] * d.m[2][2] - d.m[1][2] * d.m[2][0]) +
          d.m[0][2] * (d.m[1][0] * d.m[2][1] - d.m[1][1] * d.m[2][0]);
    return fmax(e, fabs(det - 1));
}
static dmat drandrot(void) {
    /* uniform-ish: random axis, random angle */
    double x = rndr(-1, 1), y = rndr(-1, 1), z = rndr(-1, 1), n = sqrt(x * x + y * y + z * z) + 1e-9;
    double t = rndr(0, PI);
    return drodrigues(x / n * t, y / n * t, z / n * t);
}

/* ======================================================================== */
static void test_scalars(void) {
    int i;
    /* from_int / to_int */
    CHECK_NEAR(F(ia_fix_from_int(5)), 5.0, 0);
    CHECK_NEAR(F(ia_fix_from_int(-32768)), -32768.0, TOLS(ULP, 0));
    CHECK_EQ_INT(ia_fix_to_int(fx(2.5)), 3);
    CHECK_EQ_INT(ia_fix_to_int(fx(-2.5)), -3);
    CHECK_EQ_INT(ia_fix_to_int(fx(2.5 - ULP)), 2);
    CHECK_EQ_INT(ia_fix_to_int(fx(-2.5 + ULP)), -2);
    CHECK_EQ_INT(ia_fix_to_int(0), 0);
#ifndef INVANIM_FLOAT
    CHECK_EQ_INT(ia_fix_from_int(40000), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_from_int(-40000), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_from_int(INT32_MIN), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_to_int(IA_FIX_MAX), 32768);
    CHECK_EQ_INT(ia_fix_to_int(-IA_FIX_MAX), -32768);
    CHECK_EQ_INT(ia_fix_abs(INT32_MIN), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_abs(-IA_FIX_MAX), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_add(IA_FIX_MAX, 1), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_add(-IA_FIX_MAX, -IA_FIX_MAX), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_sub(-IA_FIX_MAX, IA_FIX_MAX), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_sub(IA_FIX_MAX, -5), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_mul(fx(200), fx(200)), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_mul(fx(-200), fx(200)), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_mul(1, 32768), 1); /* 2^-16 * 0.5 rounds half away */
    CHECK_EQ_INT(ia_fix_mul(-1, 32768), -1);
    CHECK_EQ_INT(ia_fix_mul(1, 32767), 0);
    CHECK_EQ_INT(ia_fix_div(fx(1), 0), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_div(fx(-1), 0), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_div(0, 0), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_div(fx(30000), fx(0.5)), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_div(fx(-30000), fx(0.5)), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_div(1, fx(2)), 1); /* 0.5 ulp rounds away */
    CHECK_EQ_INT(ia_fix_from_ratio(1, 0), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_from_ratio(-1, 0), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_from_ratio(INT32_MAX, 1), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_from_ratio(INT32_MIN, 1), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_from_ratio(1, 131072), 1);
    CHECK_EQ_INT(ia_fix_from_ratio(-1, 131072), -1);
    CHECK_EQ_INT(ia_fix_sqrt(IA_FIX_MAX), 11863283); /* sqrt(32768) * 2^16 = 11863283.2 */
#endif
    CHECK_NEAR(F(ia_fix_from_ratio(1, 3)), 1.0 / 3.0, TOLS(HALFU, 1e-7));
    CHECK_NEAR(F(ia_fix_from_ratio(-22, 7)), -22.0 / 7.0, TOLS(HALFU, 1e-6));
    CHECK_NEAR(F(ia_fix_sqrt(-fx(4))), 0, 0);
    CHECK_NEAR(F(ia_fix_sqrt(0)), 0, 0);
    CHECK_NEAR(F(ia_fix_sqrt(fx(2))), sqrt(2.0), TOLS(HALFU, 2e-7));

    for (i = 0; i < 4000; i++) {
        /* wide magnitudes: half uniform over the range, half log-uniform */
        double ad = (i & 1) ? rndr(-32767, 32767) : rlog(-16, 14.9);
        double bd = (i & 2) ? rndr(-32767, 32767) : rlog(-16, 14.9);
        ia_fix a = fx(ad), b = fx(bd);
        double A = F(a), B = F(b), r;
        int32_t ni = (int32_t)rnd32(), di;
        ni >>= rnd32() % 31;
        di = (int32_t)rnd32();
        di >>= rnd32() % 31;
        /* add/sub exact (saturated) in fixed; float rounding in float */
        NEAR("add", ULP, F(ia_fix_add(a, b)), satd(A + B), TOLS(0, 1e-7 * (fabs(A) + fabs(B))));
        NEAR("sub", ULP, F(ia_fix_sub(a, b)), satd(A - B), TOLS(0, 1e-7 * (fabs(A) + fabs(B))));
        /* mul, div: rounded to nearest once (0.5 ulp) */
        NEAR("mul", ULP, F(ia_fix_mul(a, b)), satd(A * B), TOLS(HALFU, 1.2e-7 * fabs(A * B)));
        if (b != 0) {
            r = A / B;
            NEAR("div", ULP, F(ia_fix_div(a, b)), satd(r), TOLS(HALFU + 1e-12 * fabs(r), 1.2e-7 * fabs(r)));
        }
        if (di != 0) {
            r = (double)ni / di;
            NEAR("from_ratio", ULP, F(ia_fix_from_ratio(ni, di)), satd(r),
                 TOLS(HALFU + 1e-12 * fabs(r), 1.2e-7 * fabs(r)));
        }
        if (A >= 0)
            NEAR("sqrt", ULP, F(ia_fix_sqrt(a)), sqrt(A), TOLS(HALFU, 1.2e-7 * sqrt(A)));
        else
            CHECK_NEAR(F(ia_fix_sqrt(a)), 0, 0);
        CHECK_NEAR(F(ia_fix_abs(a)), fabs(A), 0);
        if (FIXB || fabs(A) < 1e6)
            CHECK_EQ_INT(ia_fix_to_int(a), (long)(A >= 0 ? floor(A + 0.5) : -floor(-A + 0.5)));
        if (i < 300) {
            /* (past the fixed range the float value is not comparable) */
            ORACLE(okey("mul"), F(ia_fix_mul(a, b)), fabs(A * B) < 32767 ? ULP + 2e-7 * fabs(A * B) : 1e300);
            if (b)
                ORACLE(okey("div"), F(ia_fix_div(a, b)),
                       fabs(A / B) < 32767 ? ULP + 2e-7 * fabs(A / B) : 1e300);
            if (A >= 0) ORACLE(okey("sqrt"), F(ia_fix_sqrt(a)), ULP + 2e-7 * sqrt(A));
        }
    }
}

/* ======================================================================== */
static void test_trig(void) {
    int i;
    /* fixed: the header promises 2 ulp; this implementation rounds a result
     * good to 1e-9 once, so 1 ulp is asserted (fails if it degrades). */
    const double trig_tol = TOLS(1.0 * ULP, 2e-7);
    static const double special[] = {0,          1e-5,        -1e-5,        0.5,        1,   PI / 4, PI / 2,
                                     PI,         -PI,         2 * PI,       3 * PI / 2, 100, 1000.5, 10000,
                                     -12345.678, 32767.99998, -32767.99998, 30000};
    for (i = 0; i < (int)(sizeof special / sizeof *special) + 6000; i++) {
        ia_fix x;
        double X;
        if (i < (int)(sizeof special / sizeof *special))
            x = fx(special[i]);
        else if (i % 3 == 0)
            x = rq(-32767, 32767);
        else if (i % 3 == 1)
            x = rq(-8, 8);
        else
            x = fx(rlog(-16, 15));
        X = F(x);
        NEAR("sin", ULP, F(ia_fix_sin(x)), sin(X), trig_tol);
        NEAR("cos", ULP, F(ia_fix_cos(x)), cos(X), trig_tol);
#ifndef INVANIM_FLOAT
        CHECK_EQ_INT(ia_fix_sin(-x), -ia_fix_sin(x));
        CHECK_EQ_INT(ia_fix_cos(-x), ia_fix_cos(x));
#endif
        if (i < 400) {
            /* float keeps 24 bits of x: |x| 6e-8 more */
            ORACLE(okey("sin"), F(ia_fix_sin(x)), 2 * ULP + 6e-8 * fabs(X));
            ORACLE(okey("cos"), F(ia_fix_cos(x)), 2 * ULP + 6e-8 * fabs(X));
        }
    }
    /* atan2: quadrants, axes, tiny and huge operands */
    CHECK_NEAR(F(ia_fix_atan2(0, 0)), 0, 0);
    CHECK_NEAR(F(ia_fix_atan2(0, fx(-1))), PI, TOLS(HALFU, 1e-6));
    CHECK_NEAR(F(ia_fix_atan2(0, fx(3))), 0, 0);
    CHECK_NEAR(F(ia_fix_atan2(fx(2), 0)), PI / 2, TOLS(HALFU, 1e-6));
    CHECK_NEAR(F(ia_fix_atan2(fx(-2), 0)), -PI / 2, TOLS(HALFU, 1e-6));
    CHECK_NEAR(F(ia_fix_atan2(IA_FIX_MAX, IA_FIX_MAX)), PI / 4, TOLS(HALFU, 1e-6));
    CHECK_NEAR(F(ia_fix_atan2(-IA_FIX_MAX, -IA_FIX_MAX)), -3 * PI / 4, TOLS(HALFU, 1e-6));
    CHECK_NEAR(F(ia_fix_atan2(1, IA_FIX_MAX)), atan2(ULP, 32768.0), TOLS(HALFU, 1e-6));
#ifndef INVANIM_FLOAT
    CHECK_NEAR(F(ia_fix_atan2(INT32_MIN, INT32_MIN)), -3 * PI / 4, HALFU);
    CHECK_EQ_INT(ia_fix_atan2(0, fx(-1)), IA_FIX_PI);
#endif
    for (i = 0; i < 6000; i++) {
        ia_fix y, x;
        if (i % 4 == 0) {
            y = rq(-32767, 32767);
            x = rq(-32767, 32767);
        } else if (i % 4 == 1) {
            y = fx(rlog(-16, 14.9));
            x = fx(rlog(-16, 14.9));
        } else if (i % 4 == 2) {
            y = rq(-2, 2);
            x = rq(-2, 2);
        } else {
            y = fx(((int)(rnd32() % 64) - 32) * ULP);
            x = fx(((int)(rnd32() % 64) - 32) * ULP);
        }
        NEAR("atan2", ULP, F(ia_fix_atan2(y, x)), (F(y) == 0 && F(x) == 0) ? 0 : atan2(F(y), F(x)),
             TOLS(1.0 * ULP, 3e-7));
        if (i < 400) ORACLE(okey("atan2"), F(ia_fix_atan2(y, x)), 2 * ULP);
    }
}

/* ======================================================================== */
static void test_explog(void) {
    int i;
    double lo = -726794 / 65536.0; /* IA_FIX(-11.09) */
#ifndef INVANIM_FLOAT
    CHECK_EQ_INT(ia_fix_exp(0), IA_FIX_ONE);
    CHECK_EQ_INT(ia_fix_exp(fx(10.3973)), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_exp(fx(11)), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_exp(IA_FIX_MAX), IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_exp(fx(-11.1)), 0);
    CHECK_EQ_INT(ia_fix_exp(-IA_FIX_MAX), 0);
    CHECK_EQ_INT(ia_fix_exp(INT32_MIN), 0);
    CHECK_EQ_INT(ia_fix_exp(fx(-11.09)), 1);
    CHECK_EQ_INT(ia_fix_log(IA_FIX_ONE), 0);
    CHECK_EQ_INT(ia_fix_log(0), -IA_FIX_MAX);
    CHECK_EQ_INT(ia_fix_log(INT32_MIN), -IA_FIX_MAX);
    CHECK_NEAR(F(ia_fix_exp(fx(10.3972))), exp(F(fx(10.3972))), HALFU + 1e-9 * 32768);
#endif
    CHECK_NEAR(F(ia_fix_log(-fx(1))), -F(IA_FIX_MAX), 0);
    CHECK_NEAR(F(ia_fix_exp(fx(1))), exp(1.0), TOLS(HALFU, 3e-7));
    CHECK_NEAR(F(ia_fix_log(fx(ULP))), log(ULP), TOLS(HALFU, 1e-6));
    CHECK_NEAR(F(ia_fix_log(fx(32767.99998))), log(F(fx(32767.99998))), TOLS(HALFU, 1e-6));
    for (i = 0; i < 6000; i++) {
        ia_fix x = (i & 1) ? rq(lo, 10.397) : rq(-3, 3);
        ia_fix y = (i & 1) ? fx(fabs(rlog(-16, 14.99))) : rq(ULP, 32767);
        double e = exp(F(x)), X = F(y);
        /* fixed: the header allows 1e-4 relative; e^u here is good to 5e-10
         * and rounded once: asserted 0.5 ulp + 1e-9 relative */
        NEAR("exp_abs", ULP, F(ia_fix_exp(x)), e, TOLS(HALFU + 1e-9 * e, 2.5e-7 * e));
        if (e > 0.3) track("exp_rel_above_0.3", fabs(F(ia_fix_exp(x)) - e) / e, 1);
        if (y <= 0) y = 1;
        X = F(y);
        /* header: 2 ulp; asserted 1 ulp (one rounding of a 1e-10 result) */
        NEAR("log", ULP, F(ia_fix_log(y)), log(X), TOLS(1.0 * ULP, 3e-7 * fmax(1, fabs(log(X)))));
        if (i < 300) {
            ORACLE(okey("exp"), F(ia_fix_exp(x)), 2 * ULP + 3e-7 * e);
            ORACLE(okey("log"), F(ia_fix_log(y)), 2 * ULP);
        }
    }
}

/* ======================================================================== */
static void test_vec_mat(void) {
    int i, j, k, n;
    ia_vec3 z = ia_vec3_make(0, 0, 0), o;
    CHECK_EQ_INT(ia_vec3_normalize(z, &o), IA_ERR_SINGULAR);
    CHECK(o.x == 0 && o.y == 0 && o.z == 0);
    CHECK_NEAR(F(ia_vec3_norm(z)), 0, 0);
#ifndef INVANIM_FLOAT
    {
        ia_vec3 big = ia_vec3_make(IA_FIX_MAX, IA_FIX_MAX, -IA_FIX_MAX),
                mn = ia_vec3_make(INT32_MIN, INT32_MIN, INT32_MIN);
        CHECK_EQ_INT(ia_vec3_norm(big), IA_FIX_MAX);
        CHECK_EQ_INT(ia_vec3_dot(big, big), IA_FIX_MAX);
        CHECK_EQ_INT(ia_vec3_dot(mn, mn), IA_FIX_MAX);
        CHECK_EQ_INT(ia_vec3_cross(mn, ia_vec3_make(INT32_MIN, INT32_MIN, -INT32_MAX)).z, 0);
        CHECK_EQ_INT(ia_vec3_add(big, big).x, IA_FIX_MAX);
        CHECK_EQ_INT(ia_vec3_sub(big, big).z, 0);
        CHECK_EQ_INT(ia_vec3_scale(big, fx(-2)).x, -IA_FIX_MAX);
        CHECK_EQ_INT(ia_vec3_normalize(ia_vec3_make(1, 0, 0), &o), IA_OK);
        CHECK(o.x == IA_FIX_ONE && o.y == 0 && o.z == 0);
        CHECK_EQ_INT(ia_vec3_normalize(mn, &o), IA_OK);
        CHECK_NEAR(F(o.x), -1 / sqrt(3.0), HALFU);
        /* cancellation of huge terms is exact (no intermediate wraps) */
        CHECK_EQ_INT(ia_vec3_dot(ia_vec3_make(IA_FIX_MAX, IA_FIX_MAX, 1),
                                 ia_vec3_make(IA_FIX_MAX, -IA_FIX_MAX, IA_FIX_ONE)),
                     1);
    }
#endif
    for (i = 0; i < 3000; i++) {
        double s = (i & 1) ? 100 : 2;
        ia_vec3 a = rv3(-s, s);
        ia_vec3 b = rv3(-s, s), c, u;
        ia_fix f = rq(-4, 4);
        double ax = F(a.x), ay = F(a.y), az = F(a.z), bx = F(b.x), by = F(b.y), bz = F(b.z), d, nrm;
        if (i % 7 == 0) a.z = b.z = 0, az = bz = 0;
        if (i % 11 == 0) { /* a few ulp */
            a.x = fx((rnd32() % 5) * ULP);
            a.y = fx((rnd32() % 5) * ULP);
            a.z = fx((rnd32() % 5) * ULP);
            ax = F(a.x);
            ay = F(a.y);
            az = F(a.z);
        }
        c = ia_vec3_add(a, b);
        CHECK_NEAR(F(c.x) + F(c.y) + F(c.z), ax + bx + ay + by + az + bz, TOLS(0, 1e-4));
        c = ia_vec3_sub(a, b);
        CHECK_NEAR(F(c.y), ay - by, TOLS(0, 1e-5));
        c = ia_vec3_scale(a, f);
        NEAR("vec3_scale", ULP, F(c.z), az * F(f), TOLS(HALFU, 1.2e-7 * fabs(az * F(f))));
        d = ax * bx + ay * by + az * bz;
        /* one rounding of the exact sum */
        NEAR("vec3_dot", ULP, F(ia_vec3_dot(a, b)), satd(d), TOLS(HALFU, 3e-7 * s * s));
        c = ia_vec3_cross(a, b);
        NEAR("vec3_cross", ULP, F(c.x), ay * bz - az * by, TOLS(HALFU, 3e-7 * s * s));
        NEAR("vec3_cross", ULP, F(c.y), az * bx - ax * bz, TOLS(HALFU, 3e-7 * s * s));
        NEAR("vec3_cross", ULP, F(c.z), ax * by - ay * bx, TOLS(HALFU, 3e-7 * s * s));
        nrm = sqrt(ax * ax + ay * ay + az * az);
        NEAR("vec3_norm", ULP, F(ia_vec3_norm(a)), nrm, TOLS(HALFU, 2e-7 * nrm));
        if (nrm > 0) {
            CHECK_EQ_INT(ia_vec3_normalize(a, &u), IA_OK);
            /* quotient of a 31-bit root, rounded once: 0.5 ulp + 2^-30 */
            NEAR("vec3_normalize", ULP, F(u.x), ax / nrm, TOLS(HALFU + 1e-9, 2e-7));
            NEAR("vec3_normalize", ULP, F(u.y), ay / nrm, TOLS(HALFU + 1e-9, 2e-7));
            NEAR("vec3_normalize", ULP, F(u.z), az / nrm, TOLS(HALFU + 1e-9, 2e-7));
        }
        if (i < 200) {
            ORACLE(okey("dot"), F(ia_vec3_dot(a, b)), ULP + 1e-6 * s * s);
            ORACLE(okey("norm"), F(ia_vec3_norm(a)), ULP + 1e-6 * s);
            ORACLE(okey("cross"), F(ia_vec3_cross(a, b).y), ULP + 1e-6 * s * s);
        }
    }

    /* mat3 */
    {
        ia_mat3 I, A, B, C;
        ia_mat3_identity(&I);
        CHECK_NEAR(F(ia_mat3_det(&I)), 1, 0);
        /* singular detection: exact rank 2, and |det| either side of
         * 2^-16 max|a|^3 at two scales */
        memset(&A, 0, sizeof A);
        A.m[0][0] = fx(1);
        A.m[0][1] = fx(2);
        A.m[0][2] = fx(3);
        A.m[1][0] = fx(4);
        A.m[1][1] = fx(5);
        A.m[1][2] = fx(6);
        A.m[2][0] = fx(5);
        A.m[2][1] = fx(7);
        A.m[2][2] = fx(9);
        CHECK_EQ_INT(ia_mat3_inverse(&A, &B), IA_ERR_SINGULAR);
        CHECK_NEAR(F(B.m[1][1]), 0, 0);
        CHECK_NEAR(F(ia_mat3_det(&A)), 0, TOLS(0, 1e-5));
        memset(&A, 0, sizeof A);
        CHECK_EQ_INT(ia_mat3_inverse(&A, &B), IA_ERR_SINGULAR);
        /* entries past 2^14 (scaled down inside): exact, and saturating */
        A.m[0][0] = fx(16384);
        A.m[1][1] = fx(2);
        A.m[2][2] = fx(0.25);
        CHECK_NEAR(F(ia_mat3_det(&A)), 8192, 0);
        /* 8192 / 16384^3 is below 2^-16: singular relative to the entries */
        CHECK_EQ_INT(ia_mat3_inverse(&A, &B), IA_ERR_SINGULAR);
        A.m[1][1] = fx(8192);
        A.m[2][2] = fx(4096);
        CHECK_EQ_INT(ia_mat3_inverse(&A, &B), IA_OK);
        CHECK_NEAR(F(B.m[0][0]), 1.0 / 16384, 0);
        CHECK_NEAR(F(B.m[2][2]), 1.0 / 4096, 0);
        A.m[2][2] = fx(0.25);
        A.m[1][1] = fx(20000);
        CHECK_NEAR(F(ia_mat3_det(&A)), satd(16384.0 * 20000 * 0.25), TOLS(0, 1e2));
        A.m[1][1] = fx(-20000);
        CHECK_NEAR(F(ia_mat3_det(&A)), satd(-16384.0 * 20000 * 0.25), TOLS(0, 1e2));
        for (k = 0; k < 4; k++) {
            double sc = k < 2 ? 1 : 100, ep = (k & 1) ? 1.0 / 32768 : 1.0 / 131072;
            memset(&A, 0, sizeof A);
            A.m[0][1] = fx(sc);
            A.m[1][0] = fx(-sc);
            A.m[2][2] = fx(sc * ep);
            CHECK_EQ_INT(ia_mat3_inverse(&A, &B), (k & 1) ? IA_OK : IA_ERR_SINGULAR);
            if (k & 1) CHECK_NEAR(F(B.m[2][2]), satd(1 / F(A.m[2][2])), TOLS(HALFU, 1e-6 / (sc * ep)));
        }
        for (n = 0; n < 2000; n++) {
            dmat a, b, ab, inv;
            double det, s = n % 3 == 0 ? 40 : 4, cond, mi = 0;
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) {
                    A.m[i][j] = rq(-s, s);
                    B.m[i][j] = rq(-s, s);
                    a.m[i][j] = F(A.m[i][j]);
                    b.m[i][j] = F(B.m[i][j]);
                }
            if (n % 13 == 0) {
                A.m[2][0] = A.m[0][0];
                A.m[2][1] = A.m[0][1];
                A.m[2][2] = A.m[0][2];
                for (j = 0; j < 3; j++) a.m[2][j] = a.m[0][j];
            }
            ab = dmul(a, b);
            ia_mat3_mul(&A, &B, &C);
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++)
                    NEAR("mat3_mul", ULP, F(C.m[i][j]), satd(ab.m[i][j]), TOLS(HALFU, 4e-7 * s * s));
            C = A;
            ia_mat3_mul(&C, &B, &C); /* aliasing */
            CHECK_NEAR(F(C.m[1][2]), satd(ab.m[1][2]), TOLS(HALFU, 4e-7 * s * s));
            ia_mat3_transpose(&A, &C);
            CHECK(C.m[0][2] == A.m[2][0] && C.m[1][0] == A.m[0][1] && C.m[2][2] == A.m[2][2]);
            C = A;
            ia_mat3_transpose(&C, &C);
            CHECK(C.m[2][1] == A.m[1][2]);
            {
                ia_vec3 v = rv3(-s, s), r = ia_mat3_apply(&A, v);
                NEAR("mat3_apply", ULP, F(r.y),
                     satd(a.m[1][0] * F(v.x) + a.m[1][1] * F(v.y) + a.m[1][2] * F(v.z)),
                     TOLS(HALFU, 4e-7 * s * s));
            }
            det = a.m[0][0] * (a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1]) -
                  a.m[0][1] * (a.m[1][0] * a.m[2][2] - a.m[1][2] * a.m[2][0]) +
                  a.m[0][2] * (a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0]);
            NEAR("mat3_det", ULP, F(ia_mat3_det(&A)), satd(det),
                 TOLS(HALFU + 1e-12 * s * s * s, 2e-6 * s * s * s));
            if (n < 150)
                ORACLE(okey("det"), F(ia_mat3_det(&A)), fabs(det) < 32000 ? ULP + 4e-6 * s * s * s : 1e9);
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) mi = fmax(mi, fabs(a.m[i][j]));
            if (fabs(det) <= mi * mi * mi / 65536 * 0.999) {
                CHECK_EQ_INT(ia_mat3_inverse(&A, &C), IA_ERR_SINGULAR);
                continue;
            }
            if (fabs(det) < mi * mi * mi / 65536 * 1.001) continue; /* at the threshold */
            CHECK_EQ_INT(ia_mat3_inverse(&A, &C), IA_OK);
            cond = 0;
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) {
                    int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
                    inv.m[i][j] = (a.m[i1][j1] * a.m[i2][j2] - a.m[i1][j2] * a.m[i2][j1]) / det;
                    cond = fmax(cond, fabs(inv.m[i][j]));
                }
            cond *= mi;
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) /* exact cofactors, det to 2^-42: one rounding */
                    NEAR("mat3_inverse", ULP, F(C.m[i][j]), satd(inv.m[i][j]),
                         TOLS(HALFU + 1e-10 * fabs(inv.m[i][j]),
                              2e-6 * cond * cond * fabs(inv.m[i][j]) + 1e-6 * cond / mi));
            if (n < 150 && cond < 50)
                ORACLE(okey("inv"), F(C.m[1][0]),
                       fabs(inv.m[1][0]) < 30000 ? ULP + 4e-6 * cond * cond / mi : 1e9);
        }
    }
}

/* ======================================================================== */
static void test_rot(void) {
    int i, j, n, o;
    ia_rot3 R, Q, P;
    ia_rot3_identity(&R);
    CHECK(R.m[0][0] == IA_UNIT_ONE && R.m[0][1] == 0 && R.m[2][2] == IA_UNIT_ONE);
    for (n = 0; n < 2000; n++) {
        dmat a = drandrot(), b = drandrot(), ab;
        ia_vec3 v = rv3(-1000, 1000), w;
        ia_mat3 M;
        d2rot(a, &R);
        d2rot(b, &Q);
        a = rot2d(&R);
        b = rot2d(&Q); /* the exact inputs */
        ab = dmul(a, b);
        ia_rot3_mul(&R, &Q, &P);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) NEAR("rot3_mul", UULP, U(P.m[i][j]), ab.m[i][j], TOLS(HALFUU, 3e-7));
        P = R;
        ia_rot3_mul(&P, &Q, &P);
        CHECK_NEAR(U(P.m[2][0]), ab.m[2][0], TOLS(HALFUU, 3e-7));
        ia_rot3_transpose(&R, &P);
        CHECK(P.m[0][1] == R.m[1][0] && P.m[2][0] == R.m[0][2]);
        w = ia_rot3_apply(&R, v);
        NEAR("rot3_apply", ULP, F(w.x), a.m[0][0] * F(v.x) + a.m[0][1] * F(v.y) + a.m[0][2] * F(v.z),
             TOLS(HALFU, 3e-4));
        NEAR("rot3_apply", ULP, F(w.z), a.m[2][0] * F(v.x) + a.m[2][1] * F(v.y) + a.m[2][2] * F(v.z),
             TOLS(HALFU, 3e-4));
        ia_rot3_to_mat3(&R, &M);
        NEAR("rot3_to_mat3", ULP, F(M.m[1][2]), a.m[1][2], TOLS(HALFU, 1e-7));
        if (n < 200) ORACLE(okey("rapply"), F(w.y), 2 * ULP + 3e-4);

        /* orthonormalize a perturbed matrix: orthonormal, and equal to the
         * double Gram-Schmidt result */
        {
            dmat p = a, g;
            double nr, d;
            int k;
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) p.m[i][j] += rndr(-1e-3, 1e-3) * (n % 5 == 0 ? 100 : 1);
            d2rot(p, &P);
            p = rot2d(&P);
            g = p;
            nr = sqrt(g.m[0][0] * g.m[0][0] + g.m[0][1] * g.m[0][1] + g.m[0][2] * g.m[0][2]);
            for (k = 0; k < 3; k++) g.m[0][k] /= nr;
            d = g.m[1][0] * g.m[0][0] + g.m[1][1] * g.m[0][1] + g.m[1][2] * g.m[0][2];
            for (k = 0; k < 3; k++) g.m[1][k] -= d * g.m[0][k];
            nr = sqrt(g.m[1][0] * g.m[1][0] + g.m[1][1] * g.m[1][1] + g.m[1][2] * g.m[1][2]);
            for (k = 0; k < 3; k++) g.m[1][k] /= nr;
            for (k = 0; k < 3; k++)
                g.m[2][k] =
                    g.m[0][(k + 1) % 3] * g.m[1][(k + 2) % 3] - g.m[0][(k + 2) % 3] * g.m[1][(k + 1) % 3];
            ia_rot3_orthonormalize(&P);
            NEAR("orthonormalize", UULP, dmaxdiff(rot2d(&P), g), 0, TOLS(4 * UULP, 1e-6));
            NEAR("orthonormalize_orth", UULP, orth_err(&P), 0, TOLS(6 * UULP, 1e-6));
        }
    }
    /* degenerate rows */
    memset(&P, 0, sizeof P);
    ia_rot3_orthonormalize(&P);
    CHECK(orth_err(&P) < TOLS(4 * UULP, 1e-6));
    memset(&P, 0, sizeof P);
    P.m[0][0] = P.m[1][0] = ux(0.5);
    P.m[0][1] = P.m[1][1] = ux(0.5);
    ia_rot3_orthonormalize(&P);
    CHECK(orth_err(&P) < TOLS(4 * UULP, 1e-6));
    P.m[0][0] = ux(-1);
    P.m[1][1] = ux(-1);
    P.m[2][2] = ux(-1); /* a reflection in */
    P.m[0][1] = P.m[0][2] = P.m[1][0] = P.m[1][2] = P.m[2][0] = P.m[2][1] = 0;
    ia_rot3_orthonormalize(&P);
    CHECK(orth_err(&P) < TOLS(4 * UULP, 1e-6));
    CHECK(U(P.m[2][2]) > 0.99);

    /* Euler axes */
    {
        static const int ax[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
        for (o = 0; o < 6; o++)
            for (i = 0; i < 3; i++) CHECK_EQ_INT(ia_euler_axis((ia_euler_order)o, i), ax[o][i]);
        CHECK_EQ_INT(ia_euler_axis((ia_euler_order)6, 0), -1);
        CHECK_EQ_INT(ia_euler_axis(IA_EULER_XYZ, 3), -1);
    }
    /* BVH meaning: ZXY = Rz(a0) Rx(a1) Ry(a2), column vectors */
    {
        ia_fix d[3];
        ia_vec3 v;
        d[0] = fx(90);
        d[1] = 0;
        d[2] = 0;
        ia_rot3_from_euler(&R, IA_EULER_ZXY, d);
        v = ia_rot3_apply(&R, ia_vec3_make(IA_FIX_ONE, 0, 0)); /* Rz(90) x = y */
        CHECK(v.x == 0 && v.y == IA_FIX_ONE && v.z == 0);
        d[0] = fx(90);
        d[1] = fx(90);
        d[2] = 0;
        ia_rot3_from_euler(&R, IA_EULER_ZXY, d);
        v = ia_rot3_apply(&R, ia_vec3_make(0, IA_FIX_ONE, 0)); /* Rz(90) Rx(90) y = Rz(90) z = z */
        CHECK(v.x == 0 && v.y == 0 && v.z == IA_FIX_ONE);
    }
}

/* ======================================================================== */
static double angdiff(double a, double b) { return fabs(a - b); }

static void test_euler(void) {
    int o, n, i;
    double worst_ok = 0;
    for (o = 0; o < 6; o++) {
        ia_euler_order ord = (ia_euler_order)o;
        for (n = 0; n < 3000; n++) {
            ia_fix d[3], e[3], e2[3], prev[3];
            ia_rot3 R, R2;
            dmat t;
            double cb, tol;
            int mode = n % 10;
            d[0] = rq(-179.99, 179.99);
            d[2] = rq(-179.99, 179.99);
            if (mode < 6)
                d[1] = rq(-89.9, 89.9);
            else if (mode == 6)
                d[1] = fx((n & 16) ? 90 : -90);
            else if (mode == 7)
                d[1] = fx(((n & 16) ? 1 : -1) * (90 - pow(10, -rndr(0, 4.8))));
            else if (mode == 8)
                d[1] = rq(-720, 720), d[0] = rq(-720, 720), d[2] = rq(-720, 720);
            else
                d[1] = fx(((n & 16) ? 1 : -1) * rndr(89, 89.9));
            if (n < 12) { /* axes-aligned specials, gimbal among them */
                d[0] = d[2] = 0;
                d[1] = fx((n % 3 - 1) * 90.0);
                if (n >= 6) d[0] = fx(180);
                mode = n % 3 == 1 ? 0 : 6;
            }
            ia_rot3_from_euler(&R, ord, d);
            t = deuler(ord, d);
            /* Q30 sin/cos (1.5e-9) then two rounded products */
            NEAR("from_euler", UULP, dmaxdiff(rot2d(&R), t), 0, TOLS(5 * UULP, 4e-7));
            NEAR("from_euler_orth", UULP, orth_err(&R), 0, TOLS(8 * UULP, 1e-6));
            if (n < 100) ORACLE(okey("feul"), U(R.m[n % 3][(n / 3) % 3]), 1e-6);

            ia_rot3_to_euler(&R, ord, NULL, e);
            /* ranges without prev */
            CHECK(F(e[1]) >= -90 && F(e[1]) <= 90);
            CHECK(F(e[0]) > -180 && F(e[0]) <= 180 && F(e[2]) > -180 && F(e[2]) <= 180);
            /* rebuilding: the result quantised to 2^-16 degree (2.3e-7 rad
             * per angle) plus the two matrices' 2e-9 */
            ia_rot3_from_euler(&R2, ord, e);
            NEAR("to_euler_rebuild", UULP, dmaxdiff(rot2d(&R2), rot2d(&R)), 0, TOLS(5e-7, 3e-6));
            cb = cos(F(d[1]) * D2R);
            if (mode < 6 || mode == 9) {
                /* angles themselves: 0.5 ulp output rounding plus the
                 * matrix's 2e-9 amplified by 1 / cos(middle) */
                tol = TOLS(0.6 * ULP + 3e-9 / fabs(cb) / D2R, 1e-4 + 2e-7 / fabs(cb) / D2R);
                for (i = 0; i < 3; i++) NEAR("to_euler", ULP, F(e[i]), F(d[i]), tol);
                if (fabs(F(d[1])) < 89) {
                    for (i = 0; i < 3; i++) worst_ok = fmax(worst_ok, angdiff(F(e[i]), F(d[i])));
                    if (n < 120)
                        for (i = 0; i < 3; i++) ORACLE(okey("teul"), F(e[i]), 2e-4 + 1e-5 / fabs(cb));
                }
            }
            if (mode == 6) {
                /* gimbal: first angle 0, middle exactly +-90, the third
                 * takes a0 + s a2 (s = parity * sign(middle)) */
                int sg = (ia_euler_axis(ord, 1) - ia_euler_axis(ord, 0) + 3) % 3 == 1 ? 1 : -1;
                int s = ((F(d[1]) > 0) == (sg > 0)) ? 1 : -1;
                double th = s * (F(d[0]) + s * F(d[2])), w;
                w = th - 360 * floor((th + 180) / 360);
                CHECK_NEAR(F(e[0]), 0, 0);
                CHECK_NEAR(F(e[1]), F(d[1]), 0);
                NEAR("to_euler_gimbal", ULP, fabs(F(e[2]) - w) > 359 ? 360 - fabs(F(e[2]) - w) : F(e[2]) - w,
                     0, TOLS(0.6 * ULP, 2e-4));
            }
            /* with prev = the truth, the truth comes back (gimbal included:
             * the split of the free angle's zero change is zero) */
            ia_rot3_to_euler(&R, ord, d, e2);
            if (mode != 7) {
                tol = TOLS(0.6 * ULP + 3e-9 / fmax(fabs(cb), 1e-9) / D2R,
                           2e-4 + 2e-7 / fmax(fabs(cb), 1e-9) / D2R);
                if (mode == 6) tol = TOLS(0.6 * ULP, 3e-4); /* exact zeros: nothing amplified */
                for (i = 0; i < 3; i++) NEAR("to_euler_prev", ULP, F(e2[i]), F(d[i]), tol);
            }
            ia_rot3_from_euler(&R2, ord, e2);
            NEAR("to_euler_rebuild", UULP, dmaxdiff(rot2d(&R2), rot2d(&R)), 0, TOLS(5e-7, 3e-6));
            /* prev far away: a 360 shift of the result, never a jump */
            for (i = 0; i < 3; i++)
                prev[i] = ia_fix_add(e2[i], fx(((int)(rnd32() % 7) - 3) * 360.0 + rndr(-20, 20)));
            ia_rot3_to_euler(&R, ord, prev, e);
            for (i = 0; i < 3; i++) {
                double k = (F(e[i]) - F(e2[i])) / 360;
                /* (at gimbal lock the split is relative to prev instead) */
                if (mode != 6 && mode != 7 && mode != 9) CHECK_NEAR(k, floor(k + 0.5), TOLS(2e-7, 1e-6));
                CHECK(fabs(F(e[i]) - F(prev[i])) <= 180 + 1e-3);
            }
        }
    }
    track("to_euler_mid_lt_89deg", worst_ok, ULP);

    /* continuity over sequences, through and past gimbal lock */
    for (o = 0; o < 6; o++) {
        ia_euler_order ord = (ia_euler_order)o;
        int seq;
        for (seq = 0; seq < 4; seq++) {
            double a[3];
            ia_fix d[3], prev[3], e[3];
            ia_rot3 R, R2;
            a[0] = rndr(-170, 170);
            a[1] = seq < 2 ? rndr(-60, 60) : 80;
            a[2] = rndr(-170, 170);
            for (i = 0; i < 3; i++) prev[i] = d[i] = fx(a[i]);
            for (n = 0; n < 500; n++) {
                double db = seq < 2 ? rndr(-1.5, 1.5) : ((n / 80) & 1 ? -0.5 : 0.5);
                a[0] += rndr(-1.5, 1.5) + (seq & 1) * 1.0; /* drift past +-180 */
                a[2] += rndr(-1.5, 1.5) - (seq & 1) * 1.0;
                a[1] += db;
                if (seq < 2 && fabs(a[1]) > 80) a[1] -= 2 * db;
                for (i = 0; i < 3; i++) d[i] = fx(a[i]);
                ia_rot3_from_euler(&R, ord, d);
                ia_rot3_to_euler(&R, ord, prev, e);
                for (i = 0; i < 3; i++) {
                    /* no 360 jumps: each step moves at most the input step
                     * (+ the gimbal split, at most half the free angle) */
                    NEAR("to_euler_cont_step", ULP, fabs(F(e[i]) - F(prev[i])), 0, 8.0);
                    /* away from gimbal the unwrapped truth itself */
                    if (fabs(cos(F(d[1]) * D2R)) > 0.02)
                        NEAR("to_euler_cont", ULP, F(e[i]), F(d[i]),
                             TOLS(0.6 * ULP + 3e-9 / 0.02 / D2R, 2e-4 + 2e-7 / 0.02 / D2R));
                }
                ia_rot3_from_euler(&R2, ord, e);
                NEAR("to_euler_rebuild", UULP, dmaxdiff(rot2d(&R2), rot2d(&R)), 0, TOLS(5e-7, 3e-6));
                for (i = 0; i < 3; i++) prev[i] = e[i];
            }
        }
    }
    /* invalid order */
    {
        ia_fix d[3] = {1, 2, 3}, e[3];
        ia_rot3 R;
        ia_rot3_from_euler(&R, (ia_euler_order)9, d);
        CHECK(orth_err(&R) == 0);
        ia_rot3_to_euler(&R, (ia_euler_order)9, NULL, e);
        CHECK(e[0] == 0 && e[1] == 0 && e[2] == 0);
    }
}

/* ======================================================================== */
static void test_rotvec(void) {
    int n, i;
    ia_rot3 R;
    ia_vec3 w;
    ia_rot3_from_rotvec(&R, ia_vec3_make(0, 0, 0));
    CHECK(orth_err(&R) == 0 && R.m[0][0] == IA_UNIT_ONE);
    w = ia_rot3_to_rotvec(&R);
    CHECK(w.x == 0 && w.y == 0 && w.z == 0);
    for (n = 0; n < 6000; n++) {
        double wd[3], t, tt;
        ia_vec3 v, back;
        dmat r;
        int mode = n % 6;
        if (mode == 0) { /* near 0: a few ulp */
            for (i = 0; i < 3; i++) wd[i] = (double)((int)(rnd32() % 41) - 20) * ULP;
        } else if (mode == 1 || mode == 2) { /* near pi */
            double x = rndr(-1, 1), y = rndr(-1, 1), z = rndr(-1, 1),
                   nn = sqrt(x * x + y * y + z * z) + 1e-12;
            t = mode == 1 ? PI - pow(10, -rndr(1, 4.5)) : PI - rndr(0, 3e-5);
            wd[0] = x / nn * t;
            wd[1] = y / nn * t;
            wd[2] = z / nn * t;
        } else if (mode == 5) { /* beyond pi and large */
            for (i = 0; i < 3; i++) wd[i] = rndr(-(n % 4 ? 6 : 18000), n % 4 ? 6 : 18000);
        } else {
            for (i = 0; i < 3; i++) wd[i] = rndr(-1.8, 1.8);
        }
        v = ia_vec3_make(fx(wd[0]), fx(wd[1]), fx(wd[2]));
        wd[0] = F(v.x);
        wd[1] = F(v.y);
        wd[2] = F(v.z);
        tt = sqrt(wd[0] * wd[0] + wd[1] * wd[1] + wd[2] * wd[2]);
        ia_rot3_from_rotvec(&R, v);
        r = drodrigues(wd[0], wd[1], wd[2]);
        /* theta to 2^-32, Q30 sin/cos, two roundings per entry */
        NEAR("from_rotvec", UULP, dmaxdiff(rot2d(&R), r), 0,
             TOLS(5 * UULP, (mode == 5 ? 2e-6 * fmax(1, tt) : 1e-6)));
        NEAR("from_rotvec_orth", UULP, orth_err(&R), 0, TOLS(8 * UULP, 1e-6));
        if (n < 200 && mode != 5) ORACLE(okey("frv"), U(R.m[n % 3][(n / 3) % 3]), 1e-6);
        back = ia_rot3_to_rotvec(&R);
        if (tt < PI - 1e-4 && mode != 5) {
            /* log(exp(w)) = w: 1e-9 rad from the matrix, one rounding;
             * the float build loses ~1e-7 / sin(theta) near pi */
            double tol = TOLS(mode == 1 ? HALFU + 3e-9 / sin(tt) : HALFU + 3e-9,
                              (mode == 0 ? 1e-9 : 3e-7 / sin(tt) + 1e-6));
            NEAR(mode == 1 ? "rotvec_roundtrip_near_pi" : "rotvec_roundtrip", ULP, F(back.x), wd[0], tol);
            NEAR(mode == 1 ? "rotvec_roundtrip_near_pi" : "rotvec_roundtrip", ULP, F(back.y), wd[1], tol);
            NEAR(mode == 1 ? "rotvec_roundtrip_near_pi" : "rotvec_roundtrip", ULP, F(back.z), wd[2], tol);
            if (n < 300) ORACLE(okey("trv"), F(back.x), 2 * ULP + 1e-5);
        }
        /* always: the log rebuilds the rotation and has angle in [0, pi] */
        {
            ia_rot3 R2;
            double bt = sqrt(F(back.x) * F(back.x) + F(back.y) * F(back.y) + F(back.z) * F(back.z));
            CHECK(bt <= PI + 2 * ULP);
            ia_rot3_from_rotvec(&R2, back);
            /* rotvec quantised to 2^-16 rad */
            NEAR("rotvec_rebuild", UULP, dmaxdiff(rot2d(&R2), rot2d(&R)), 0, TOLS(1.5 * ULP, 2e-6));
        }
    }
    /* exactly pi about the axes and a diagonal (sign free) */
    {
        static const double axes[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.6, -0.8, 0}};
        for (n = 0; n < 4; n++) {
            dmat r = drodrigues(axes[n][0] * PI, axes[n][1] * PI, axes[n][2] * PI);
            double bt;
            d2rot(r, &R);
            w = ia_rot3_to_rotvec(&R);
            bt = fabs(F(w.x) * axes[n][0] + F(w.y) * axes[n][1] + F(w.z) * axes[n][2]);
            CHECK_NEAR(bt, PI, TOLS(2 * ULP, 1e-5));
            CHECK_NEAR(fabs(F(w.x)), PI * fabs(axes[n][0]), TOLS(2 * ULP, 1e-5));
            CHECK_NEAR(fabs(F(w.y)), PI * fabs(axes[n][1]), TOLS(2 * ULP, 1e-5));
        }
    }
    /* log of independent rotations (double-built, quantised): angle-axis truth */
    for (n = 0; n < 2000; n++) {
        double x = rndr(-1, 1), y = rndr(-1, 1), z = rndr(-1, 1), nn = sqrt(x * x + y * y + z * z) + 1e-12, t;
        t = n % 4 == 0 ? rndr(0, 1e-3) : n % 4 == 1 ? PI - rndr(1e-3, 0.3) : rndr(0, PI - 1e-3);
        d2rot(drodrigues(x / nn * t, y / nn * t, z / nn * t), &R);
        w = ia_rot3_to_rotvec(&R);
        {
            double tol = TOLS(HALFU + 3e-9 / fmax(sin(t), 1e-3), 3e-7 + 3e-7 / fmax(sin(t), 1e-3));
            NEAR("to_rotvec", ULP, F(w.x), x / nn * t, tol);
            NEAR("to_rotvec", ULP, F(w.y), y / nn * t, tol);
            NEAR("to_rotvec", ULP, F(w.z), z / nn * t, tol);
        }
    }
}

/* ======================================================================== */
static void rand_xform(ia_xform *x, double tr) {
    dmat r = drandrot();
    d2rot(r, &x->r);
    x->t = rv3(-tr, tr);
}

static void test_xform(void) {
    int n, i, j;
    ia_xform I, A, B, C, D;
    ia_fix m4[16];
    ia_xform_identity(&I);
    CHECK(orth_err(&I.r) == 0 && I.t.x == 0 && I.t.y == 0 && I.t.z == 0);
    for (n = 0; n < 2000; n++) {
        ia_vec3 p = rv3(-500, 500), q, q2;
        dmat ar, br;
        double want[3], pt[3];
        rand_xform(&A, 1000);
        rand_xform(&B, 1000);
        ar = rot2d(&A.r);
        br = rot2d(&B.r);
        /* compose against the double closed form */
        ia_xform_compose(&A, &B, &C);
        NEAR("xform_compose_r", UULP, dmaxdiff(rot2d(&C.r), dmul(ar, br)), 0, TOLS(HALFUU, 3e-7));
        for (i = 0; i < 3; i++) {
            double bt[3] = {F(B.t.x), F(B.t.y), F(B.t.z)}, at[3] = {F(A.t.x), F(A.t.y), F(A.t.z)};
            want[i] = at[i];
            for (j = 0; j < 3; j++) want[i] += ar.m[i][j] * bt[j];
        }
        NEAR("xform_compose_t", ULP, F(C.t.x), want[0], TOLS(HALFU, 2e-4));
        NEAR("xform_compose_t", ULP, F(C.t.y), want[1], TOLS(HALFU, 2e-4));
        NEAR("xform_compose_t", ULP, F(C.t.z), want[2], TOLS(HALFU, 2e-4));
        if (n < 100) ORACLE(okey("xct"), F(C.t.y), 2 * ULP + 3e-4);
        /* apply */
        q = ia_xform_apply(&A, p);
        pt[0] = F(p.x);
        pt[1] = F(p.y);
        pt[2] = F(p.z);
        for (i = 0; i < 3; i++) want[i] = ar.m[i][0] * pt[0] + ar.m[i][1] * pt[1] + ar.m[i][2] * pt[2];
        NEAR("xform_apply", ULP, F(q.x), want[0] + F(A.t.x), TOLS(HALFU, 2e-4));
        NEAR("xform_apply", ULP, F(q.z), want[2] + F(A.t.z), TOLS(HALFU, 2e-4));
        /* apply(compose(a, b)) = apply(a, apply(b)) */
        q = ia_xform_apply(&C, p);
        q2 = ia_xform_apply(&A, ia_xform_apply(&B, p));
        NEAR("xform_compose_apply", ULP, F(q.x), F(q2.x), TOLS(3 * ULP, 4e-4));
        NEAR("xform_compose_apply", ULP, F(q.y), F(q2.y), TOLS(3 * ULP, 4e-4));
        /* inverse: a * a^-1 = I, a^-1(a(p)) = p */
        ia_xform_inverse(&A, &D);
        ia_xform_compose(&A, &D, &C);
        NEAR("xform_inverse_r", UULP, dmaxdiff(rot2d(&C.r), rot2d(&I.r)), 0, TOLS(3 * UULP, 1e-6));
        NEAR("xform_inverse_t", ULP, F(C.t.x), 0, TOLS(1.5 * ULP, 4e-4));
        NEAR("xform_inverse_t", ULP, F(C.t.y), 0, TOLS(1.5 * ULP, 4e-4));
        NEAR("xform_inverse_t", ULP, F(C.t.z), 0, TOLS(1.5 * ULP, 4e-4));
        q = ia_xform_apply(&D, ia_xform_apply(&A, p));
        NEAR("xform_inverse_apply", ULP, F(q.x), pt[0], TOLS(2 * ULP, 4e-4));
        NEAR("xform_inverse_apply", ULP, F(q.z), pt[2], TOLS(2 * ULP, 4e-4));
        /* aliasing */
        C = A;
        ia_xform_compose(&C, &B, &C);
        D = B;
        ia_xform_compose(&A, &D, &D);
        CHECK(memcmp(&C, &D, sizeof C) == 0);
        C = A;
        ia_xform_inverse(&C, &C);
        ia_xform_inverse(&A, &D);
        CHECK(memcmp(&C, &D, sizeof C) == 0);
        /* homogeneous 4x4 */
        ia_xform_to_mat4(&A, m4);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++)
                NEAR("xform_to_mat4", ULP, F(m4[4 * i + j]), ar.m[i][j], TOLS(HALFU, 1e-7));
        CHECK(m4[3] == A.t.x && m4[7] == A.t.y && m4[11] == A.t.z);
        CHECK(m4[12] == 0 && m4[13] == 0 && m4[14] == 0 && m4[15] == IA_FIX_ONE);
        ia_xform_from_mat4(&C, m4);
        NEAR("xform_from_mat4", UULP, dmaxdiff(rot2d(&C.r), ar), 0, TOLS(2 * ULP, 1e-6));
        NEAR("xform_from_mat4_orth", UULP, orth_err(&C.r), 0, TOLS(6 * UULP, 1e-6));
        CHECK(C.t.x == A.t.x && C.t.y == A.t.y && C.t.z == A.t.z);
    }
#ifndef INVANIM_FLOAT
    /* translations saturate, never wrap */
    A = I;
    A.t = ia_vec3_make(IA_FIX_MAX, -IA_FIX_MAX, 0);
    ia_xform_compose(&A, &A, &C);
    CHECK(C.t.x == IA_FIX_MAX && C.t.y == -IA_FIX_MAX);
    ia_xform_inverse(&A, &C);
    CHECK(C.t.x == -IA_FIX_MAX && C.t.y == IA_FIX_MAX);
#endif
}

/* ======================================================================== */
/* Nearly parallel rows, and (fixed) arbitrary bit patterns everywhere: no
 * overflow (UBSan runs this), rotations stay rotations. */
static void test_hostile(void) {
    int n, j;
    for (n = 0; n < 400; n++) {
        dmat a = drandrot();
        ia_rot3 P;
        double dl = pow(10, -rndr(2, 9));
        for (j = 0; j < 3; j++) a.m[1][j] = a.m[0][j] + dl * rndr(-1, 1);
        d2rot(a, &P);
        ia_rot3_orthonormalize(&P);
        NEAR("orthonormalize_parallel", UULP, orth_err(&P), 0, TOLS(6 * UULP, 1e-6));
        for (j = 0; j < 3; j++) CHECK_NEAR(U(P.m[0][j]), a.m[0][j], TOLS(2 * UULP, 3e-7));
    }
#ifndef INVANIM_FLOAT
    for (n = 0; n < 3000; n++) {
        int i, o;
        ia_rot3 R, S;
        ia_mat3 M, Mi;
        ia_vec3 v, w;
        ia_xform X, Y;
        ia_fix d[3], e[3], p[3], m4[16];
        int32_t raw[12];
        for (i = 0; i < 12; i++) {
            uint32_t k = rnd32() % 8;
            raw[i] = k == 0   ? INT32_MIN
                     : k == 1 ? INT32_MAX
                     : k == 2 ? -INT32_MAX
                     : k == 3 ? 0
                              : (int32_t)rnd32();
        }
        for (i = 0; i < 9; i++) {
            R.m[i / 3][i % 3] = raw[i];
            M.m[i / 3][i % 3] = raw[(i + 3) % 12];
        }
        v = ia_vec3_make(raw[9], raw[10], raw[11]);
        w = ia_vec3_make(raw[0], raw[4], raw[8]);
        o = (int)(rnd32() % 6);
        for (i = 0; i < 3; i++) {
            d[i] = raw[i + 5];
            p[i] = raw[i + 1];
        }
        ia_rot3_to_euler(&R, (ia_euler_order)o, NULL, e);
        CHECK(e[1] >= fx(-90) && e[1] <= fx(90));
        ia_rot3_to_euler(&R, (ia_euler_order)o, p, e);
        for (i = 0; i < 3; i++) CHECK(fabs(F(e[i]) - F(p[i])) <= 180.001 || fabs(F(p[i])) > 32500);
        (void)ia_rot3_to_rotvec(&R);
        ia_rot3_mul(&R, &R, &S);
        (void)ia_rot3_apply(&R, v);
        ia_rot3_to_mat3(&R, &Mi);
        S = R;
        ia_rot3_orthonormalize(&S);
        CHECK(orth_err(&S) < 6 * UULP);
        ia_rot3_from_rotvec(&S, v);
        CHECK(orth_err(&S) < 8 * UULP);
        NEAR("from_rotvec_huge", UULP, dmaxdiff(rot2d(&S), drodrigues(F(v.x), F(v.y), F(v.z))), 0, 5 * UULP);
        ia_rot3_from_euler(&S, (ia_euler_order)o, d);
        CHECK(orth_err(&S) < 8 * UULP);
        NEAR("from_euler_huge", UULP, dmaxdiff(rot2d(&S), deuler((ia_euler_order)o, d)), 0, 5 * UULP);
        ia_rot3_to_euler(&S, (ia_euler_order)o, d, e);
        for (i = 0; i < 3; i++) CHECK(fabs(F(e[i]) - F(d[i])) <= 180.001 || fabs(F(d[i])) > 32500);
        (void)ia_mat3_det(&M);
        ia_mat3_inverse(&M, &Mi);
        ia_mat3_mul(&M, &M, &Mi);
        (void)ia_mat3_apply(&M, v);
        (void)ia_vec3_dot(v, w);
        (void)ia_vec3_cross(v, w);
        (void)ia_vec3_norm(v);
        (void)ia_vec3_normalize(v, &w);
        (void)ia_vec3_scale(v, raw[3]);
        (void)ia_fix_sin(raw[0]);
        (void)ia_fix_cos(raw[1]);
        (void)ia_fix_atan2(raw[2], raw[3]);
        (void)ia_fix_exp(raw[4]);
        (void)ia_fix_log(raw[5]);
        (void)ia_fix_mul(raw[6], raw[7]);
        (void)ia_fix_div(raw[8], raw[9]);
        (void)ia_fix_from_ratio(raw[10], raw[11]);
        (void)ia_fix_sqrt(raw[0]);
        /* (not raw[1]: ia_fix_to_int(INT32_MIN) negates INT32_MIN in int) */
        (void)ia_fix_to_int(raw[1] == INT32_MIN ? -INT32_MAX : raw[1]);
        (void)ia_fix_abs(raw[2]);
        CHECK_NEAR(F(ia_fix_atan2(raw[2], raw[3])),
                   (raw[2] == 0 && raw[3] == 0) ? 0 : atan2(F(raw[2]), F(raw[3])), HALFU);
        CHECK_NEAR(F(ia_fix_sin(raw[0])), sin(F(raw[0])), HALFU + 1e-9);
        for (i = 0; i < 16; i++) m4[i] = raw[i % 12];
        ia_xform_from_mat4(&X, m4);
        CHECK(orth_err(&X.r) < 6 * UULP);
        X.t = v;
        ia_xform_compose(&X, &X, &Y);
        ia_xform_inverse(&X, &Y);
        (void)ia_xform_apply(&X, w);
        ia_xform_to_mat4(&X, m4);
    }
#endif
}

int main(void) {
    int i;
    TEST_BEGIN("test_numerics");
    (void)ia_t_data_dir; /* the harness helper this file does not need */
    test_scalars();
    test_trig();
    test_explog();
    test_vec_mat();
    test_rot();
    test_euler();
    test_rotvec();
    test_xform();
    test_hostile();
    /* the worst errors met, with IA_TEST_VERBOSE set */
    for (i = 0; getenv("IA_TEST_VERBOSE") && i < nstats; i++)
        printf("  max error %-28s %.3g (%.4g %s, %ld values)\n", stats[i].name, stats[i].max,
               stats[i].max / stats[i].unit,
               stats[i].unit == ULP    ? "ulp Q16"
               : stats[i].unit == UULP ? "ulp Q30"
                                       : "x1",
               stats[i].n);
    return TEST_END();
}
