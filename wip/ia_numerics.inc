/* ------------------------------------------------------------------------
 * 3 (continued). Trigonometry, exp and log
 *
 * Fixed build: an angle becomes a phase, a uint64 fraction of a full turn
 * (2^64 = 360 degrees), so range reduction is one wrapping unsigned
 * multiply: exact for degrees (after an integer mod 360), within 2^-48 of
 * a turn for radians (at 32768 rad; proportionally better below).  The
 * top three phase bits pick the octant; sin and cos of the remaining
 * [0, pi/4] come from nested Taylor forms in unsigned
 * Q32 (every partial value stays in [0, 1], so no signed shifts), good to
 * about 1e-9 before the final rounding to Q30.  atan2 reduces to |u| <= 1/16
 * with a dyadic table (one division) and returns 2^-40 turns, which
 * convert exactly-scaled to degrees (x 360) or to radians.
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_FLOAT

#define IA__Q32 ((uint64_t)1 << 32)
#define IA__TURN_QUARTER ((int64_t)1 << 38) /* atan2 unit: 2^-40 turn */

/* round(a * b / 2^s), unsigned; callers keep a * b below 2^64 - 2^(s-1). */
static uint64_t ia__mulq(uint64_t a, uint64_t b, int s)
{
    return (a * b + ((uint64_t)1 << (s - 1))) >> s;
}

/* sin and cos (Q30) of a phase (2^64 = one turn). */
static void ia__sincos_phase(uint64_t ph, int32_t *s, int32_t *c)
{
    /* 1/(n(n+1)) of the nested Taylor forms, Q32, innermost first:
     * sin t = t(1 - t^2/6 (1 - t^2/20 (... (1 - t^2/110)))), error 7e-12
     * cos t = 1 - t^2/2 (1 - t^2/12 (... (1 - t^2/132))), error 4e-13 */
    static const uint32_t rs[5] = {39045157u, 59652324u, 102261126u, 214748365u, 715827883u};
    static const uint32_t rc[6] = {32537631u, 47721859u, 76695845u, 143165577u, 357913941u,
                                   2147483648u};
    unsigned oct = (unsigned)(ph >> 61);
    uint64_t f = ph & (((uint64_t)1 << 61) - 1), t, t2, ps = IA__Q32, pc = IA__Q32;
    int32_t sv, cv, tmp;
    int i;
    /* Odd octants measure from the next multiple of 45 degrees, so sin(-x)
     * is exactly -sin(x) and multiples of 90 degrees give exact 0 and 1. */
    if (oct & 1) f = ((uint64_t)1 << 61) - f;
    t = ia__mulq(f >> 29, 3373259426u, 32); /* f * pi/4, Q32 radians */
    t2 = ia__mulq(t, t, 32);
    for (i = 0; i < 5; i++) ps = IA__Q32 - ia__mulq(ia__mulq(t2, rs[i], 32), ps, 32);
    for (i = 0; i < 6; i++) pc = IA__Q32 - ia__mulq(ia__mulq(t2, rc[i], 32), pc, 32);
    sv = (int32_t)ia__mulq(t, ps, 34); /* Q32 * Q32 -> Q30, one rounding */
    cv = (int32_t)((pc + 2) >> 2);
    if ((oct + 1) & 2) { tmp = sv; sv = cv; cv = tmp; }
    *s = (oct & 4) ? -sv : sv;
    *c = ((oct + 2) & 4) ? -cv : cv;
}

/* Phase of an angle in Q32 radians: q32 * 2^64 / (2 pi * 2^32), the 64x64
 * product formed from 32-bit halves (only its low 64 bits matter: they are
 * the angle modulo one turn). */
static uint64_t ia__phase_rad(int64_t q32)
{
    const uint64_t kh = 683565275u, kl = 2475754826u; /* 2^64 / (2 pi) */
    uint64_t a = q32 < 0 ? (uint64_t)0 - (uint64_t)q32 : (uint64_t)q32;
    uint64_t ah = a >> 32, al = a & 0xFFFFFFFFu;
    uint64_t ph = ah * ((kh << 32) | kl) + al * kh + ((al * kl) >> 32);
    return q32 < 0 ? (uint64_t)0 - ph : ph;
}

/* Phase of Q16.16 degrees: exact mod 360, then 2^64 / (360 * 2^16) per unit
 * (the constant's rounding costs < 2^-40 turn).  Sign handled apart so the
 * result is odd exactly. */
static uint64_t ia__phase_deg(ia_fix d)
{
    uint64_t a = (uint64_t)(d < 0 ? -(int64_t)d : (int64_t)d) % 23592960u;
    uint64_t ph = a * 781874935307u;
    return d < 0 ? (uint64_t)0 - ph : ph;
}

/* atan2(y, x) in 2^-40 turns, [-2^39, 2^39]; any |x|, |y| < 2^62.  Octant
 * symmetry gives 0 <= y <= x; k = round(8 y / x) and the exact dyadic
 * identity atan(y/x) = atan(k/8) + atan((8y - kx) / (8x + ky)) leave
 * |u| <= 1/16, where five Taylor terms are good to 1e-14. */
static int64_t ia__atan2_t(int64_t y, int64_t x)
{
    static const int64_t atk[9] = {0, 21761217566, 42869480287, 62782252056, 81134951838,
                                   97750808302, 112608003268, 125790010057, 137438953472};
    /* 1/9, 1/7, 1/5, 1/3 in Q32 */
    static const uint32_t ra[4] = {477218588u, 613566757u, 858993459u, 1431655765u};
    uint64_t ax = x < 0 ? (uint64_t)0 - (uint64_t)x : (uint64_t)x;
    uint64_t ay = y < 0 ? (uint64_t)0 - (uint64_t)y : (uint64_t)y;
    uint64_t t, u, u2, p, num, den;
    int64_t a;
    int k = 0, i, sh, neg, sw;
    if (!ax && !ay) return 0;
    sh = ia__bits64(ax > ay ? ax : ay) - 31; /* keep |num| << 33 in 64 bits */
    if (sh > 0) { ax >>= sh; ay >>= sh; }
    sw = ay > ax;
    if (sw) { t = ax; ax = ay; ay = t; }
    while (k < 8 && 16 * ay >= (uint64_t)(2 * k + 1) * ax) k++;
    neg = 8 * ay < (uint64_t)k * ax;
    num = neg ? (uint64_t)k * ax - 8 * ay : 8 * ay - (uint64_t)k * ax; /* <= ax / 2 */
    den = 8 * ax + (uint64_t)k * ay;
    u = ((num << 33) / den + 1) >> 1; /* Q32, <= 1/16 */
    u2 = ia__mulq(u, u, 32);
    p = ra[0];
    for (i = 1; i < 4; i++) p = ra[i] - ia__mulq(u2, p, 32);
    p = IA__Q32 - ia__mulq(u2, p, 32);
    t = ia__mulq(ia__mulq(u, p, 32), 683565276u, 24); /* radians Q32 -> 2^-40 turn */
    a = atk[k] + (neg ? -(int64_t)t : (int64_t)t);
    if (sw) a = IA__TURN_QUARTER - a;
    if (x < 0) a = 2 * IA__TURN_QUARTER - a;
    return y < 0 ? -a : a;
}

/* 2^-40 turns -> Q16.16 degrees (exact scale 360, one rounding). */
static int64_t ia__turn_to_deg(int64_t a) { return ia__rshift_round(a * 360, 24); }
/* 2^-40 turns -> Q30 radians, a * 2 pi 2^32 / 2^42 with a 35-bit constant
 * (a 24-bit one would cost 3e-8 relative), the product split at 2^24. */
static int64_t ia__turn_to_rad30(int64_t a)
{
    const uint64_t k = 26986075409u; /* 2 pi 2^32 */
    uint64_t m = a < 0 ? (uint64_t)0 - (uint64_t)a : (uint64_t)a, r;
    r = ((m >> 24) * k + (((m & 0xFFFFFFu) * k) >> 24) + ((uint64_t)1 << 17)) >> 18;
    return a < 0 ? -(int64_t)r : (int64_t)r;
}

ia_fix ia_fix_sin(ia_fix rad)
{
    int32_t s, c;
    ia__sincos_phase(ia__phase_rad((int64_t)rad * 65536), &s, &c);
    return (ia_fix)ia__rshift_round(s, 14);
}

ia_fix ia_fix_cos(ia_fix rad)
{
    int32_t s, c;
    ia__sincos_phase(ia__phase_rad((int64_t)rad * 65536), &s, &c);
    return (ia_fix)ia__rshift_round(c, 14);
}

ia_fix ia_fix_atan2(ia_fix y, ia_fix x)
{
    return (ia_fix)ia__rshift_round(ia__turn_to_rad30(ia__atan2_t(y, x)), 14);
}

/* exp(x) = 2^n e^u with x log2(e) = n + f, u = f ln 2 in [0, ln 2); e^u by
 * nested Taylor in unsigned Q31 (error 3e-11 relative, 5e-10 with the
 * roundings), then one rounding shift.  Below x = -11.09 (results under
 * one ulp) the header's 0. */
ia_fix ia_fix_exp(ia_fix x)
{
    /* 1/k, k = 11..2, Q31 */
    static const uint32_t rk[10] = {195225786u, 214748365u, 238609294u, 268435456u, 306783378u,
                                    357913941u, 429496730u, 536870912u, 715827883u, 1073741824u};
    int64_t t, n;
    uint64_t u, p = (uint64_t)1 << 31;
    int i;
    if (x < -726794) return 0;
    if (x > 681391) return IA_FIX_MAX; /* e^x >= 32768 - 2^-17 */
    /* |x| < 2^19.5 here, so a 43-bit log2(e) fits: t = x log2(e) in Q58 */
    t = (int64_t)x * 6345039891169;
    n = t >= 0 ? t >> 58 : -((-t + (((int64_t)1 << 58) - 1)) >> 58);
    u = ia__mulq((uint64_t)(t - n * ((int64_t)1 << 58)) >> 26, 2977044472u, 33); /* Q31 */
    for (i = 0; i < 10; i++) p = ((uint64_t)1 << 31) + ia__mulq(ia__mulq(u, rk[i], 31), p, 31);
    p = ((uint64_t)1 << 31) + ia__mulq(u, p, 31); /* e^u in [1, 2), Q31 */
    return ia__sat32(ia__rshift_round((int64_t)p, (int)(15 - n)));
}

/* log(x) = e ln 2 + log(m), m in [sqrt(1/2), sqrt(2)); log(m) = 2 atanh(s),
 * s = (m - 1) / (m + 1), |s| <= 0.1716, six odd terms (error 2e-11). */
ia_fix ia_fix_log(ia_fix x)
{
    static const uint32_t ro[5] = {390451572u, 477218588u, 613566757u, 858993459u, 1431655765u};
    uint64_t m, s, s2, p, num, den;
    int64_t r;
    int b, e, neg, i;
    if (x <= 0) return -IA_FIX_MAX;
    b = ia__bits64((uint64_t)x);
    m = (uint64_t)x << (32 - b); /* mantissa in [1, 2), Q31 */
    e = b - 17;
    if (m > 3037000500u) { /* past sqrt(2): use m / 2 */
        num = ((uint64_t)1 << 32) - m; den = m + ((uint64_t)1 << 32); neg = 1; e++;
    } else {
        num = m - ((uint64_t)1 << 31); den = m + ((uint64_t)1 << 31); neg = 0;
    }
    s = ((num << 33) / den + 1) >> 1; /* Q32 */
    s2 = ia__mulq(s, s, 32);
    p = ro[0];
    for (i = 1; i < 5; i++) p = ro[i] + ia__mulq(s2, p, 32);
    p = IA__Q32 + ia__mulq(s2, p, 32);
    r = (int64_t)ia__mulq(s, p, 31); /* 2 s p, Q32 */
    r = (int64_t)e * 2977044472 + (neg ? -r : r);
    return (ia_fix)ia__rshift_round(r, 16);
}

#else /* INVANIM_FLOAT */

ia_fix ia_fix_sin(ia_fix rad) { return sinf(rad); }
ia_fix ia_fix_cos(ia_fix rad) { return cosf(rad); }
ia_fix ia_fix_atan2(ia_fix y, ia_fix x) { return (x == 0 && y == 0) ? 0.0f : atan2f(y, x); }
ia_fix ia_fix_exp(ia_fix x)
{
    float r = expf(x);
    return r > IA_FIX_MAX ? IA_FIX_MAX : r;
}
ia_fix ia_fix_log(ia_fix x) { return x <= 0 ? -IA_FIX_MAX : logf(x); }

#endif /* INVANIM_FLOAT */

/* ========================================================================
 * 4. 3-D linear algebra: vectors, 3x3 matrices, rotations, Euler angles,
 *    exponential and logarithm maps, rigid transforms
 *
 * Fixed build: a dot product of three terms is summed exactly in 64 bits
 * (positive and negative parts apart, so no intermediate can wrap) and
 * rounded once; rotations keep Q30 entries.
 * ====================================================================== */
#ifndef INVANIM_FLOAT

/* round((a0 b0 + a1 b1 + a2 b2) / 2^sh), saturated; |a|, |b| <= 2^31. */
static int32_t ia__dot3(int64_t a0, int64_t b0, int64_t a1, int64_t b1, int64_t a2, int64_t b2,
                        int sh)
{
    int64_t t[3];
    uint64_t p = 0, n = 0, v;
    int i;
    t[0] = a0 * b0; t[1] = a1 * b1; t[2] = a2 * b2;
    for (i = 0; i < 3; i++) {
        if (t[i] >= 0) p += (uint64_t)t[i];
        else n += (uint64_t)0 - (uint64_t)t[i];
    }
    v = p >= n ? p - n : n - p;
    if (v > ((uint64_t)1 << 62)) return p >= n ? INT32_MAX : -INT32_MAX;
    v = (uint64_t)ia__rshift_round((int64_t)v, sh);
    return ia__sat32(p >= n ? (int64_t)v : -(int64_t)v);
}
#define IA__DOT3(a0, b0, a1, b1, a2, b2, sh) ia__dot3(a0, b0, a1, b1, a2, b2, sh)
#define IA__NEG(v) (-(int64_t)(v))

/* round(num / den * 2^sh), saturated to int32, den != 0, any sh: both
 * operands are normalised (num to 62 bits, den to 46) so the quotient has
 * 17 bits before the final scaling; relative error below 2^-44. */
static int32_t ia__divsh(int64_t num, int64_t den, int sh)
{
    uint64_t n = num < 0 ? (uint64_t)0 - (uint64_t)num : (uint64_t)num;
    uint64_t d = den < 0 ? (uint64_t)0 - (uint64_t)den : (uint64_t)den, q, r;
    int nb = ia__bits64(n), db = ia__bits64(d), e;
    int32_t res;
    if (!n || !d) return 0;
    if (nb > 62) n >>= nb - 62; else n <<= 62 - nb;
    if (db > 46) d >>= db - 46; else d <<= 46 - db;
    e = nb - db - 16 + sh; /* value = (n / d) * 2^e, n / d in (2^15, 2^17) */
    if (e > 15) {
        res = INT32_MAX;
    } else if (e >= 0) {
        q = n / d;
        r = n - q * d;
        q = (q << e) + (((r << (e + 1)) / d + 1) >> 1);
        res = q > (uint64_t)INT32_MAX ? INT32_MAX : (int32_t)q;
    } else if (e < -17) {
        res = 0;
    } else {
        d <<= -e;
        res = (int32_t)((n + (d >> 1)) / d);
    }
    return (num < 0) != (den < 0) ? -res : res;
}

/* v / |v| with sh fractional bits (|v_i| < 2^62); 0 for the zero vector.
 * v is first scaled so its largest entry has 31 bits. */
static int ia__unit3(const int64_t *v, int32_t *out, int sh)
{
    uint64_t m = 0, s = 0, q, a;
    int64_t b[3];
    int i, e;
    for (i = 0; i < 3; i++) {
        a = v[i] < 0 ? (uint64_t)0 - (uint64_t)v[i] : (uint64_t)v[i];
        if (a > m) m = a;
    }
    if (!m) { out[0] = out[1] = out[2] = 0; return 0; }
    e = 31 - ia__bits64(m);
    for (i = 0; i < 3; i++) {
        b[i] = e >= 0 ? v[i] * ((int64_t)1 << e) : ia__rshift_round(v[i], -e);
        s += (uint64_t)(b[i] * b[i]);
    }
    q = ia__isqrt64(s);
    if (s - q * q > q) q++;
    for (i = 0; i < 3; i++) out[i] = ia__divsh(b[i], (int64_t)q, sh);
    return 1;
}

#else /* INVANIM_FLOAT */

#define IA__DOT3(a0, b0, a1, b1, a2, b2, sh) ((a0) * (b0) + (a1) * (b1) + (a2) * (b2))
#define IA__NEG(v) (-(v))

#endif /* INVANIM_FLOAT */

/* ---- vectors ---- */
ia_vec3 ia_vec3_make(ia_fix x, ia_fix y, ia_fix z)
{
    ia_vec3 v;
    v.x = x; v.y = y; v.z = z;
    return v;
}
ia_vec3 ia_vec3_add(ia_vec3 a, ia_vec3 b)
{
    return ia_vec3_make(ia_fix_add(a.x, b.x), ia_fix_add(a.y, b.y), ia_fix_add(a.z, b.z));
}
ia_vec3 ia_vec3_sub(ia_vec3 a, ia_vec3 b)
{
    return ia_vec3_make(ia_fix_sub(a.x, b.x), ia_fix_sub(a.y, b.y), ia_fix_sub(a.z, b.z));
}
ia_vec3 ia_vec3_scale(ia_vec3 a, ia_fix s)
{
    return ia_vec3_make(ia_fix_mul(a.x, s), ia_fix_mul(a.y, s), ia_fix_mul(a.z, s));
}
ia_fix ia_vec3_dot(ia_vec3 a, ia_vec3 b) { return IA__DOT3(a.x, b.x, a.y, b.y, a.z, b.z, 16); }
ia_vec3 ia_vec3_cross(ia_vec3 a, ia_vec3 b)
{
    return ia_vec3_make(IA__DOT3(a.y, b.z, IA__NEG(a.z), b.y, 0, 0, 16),
                        IA__DOT3(a.z, b.x, IA__NEG(a.x), b.z, 0, 0, 16),
                        IA__DOT3(a.x, b.y, IA__NEG(a.y), b.x, 0, 0, 16));
}

#ifndef INVANIM_FLOAT
ia_fix ia_vec3_norm(ia_vec3 a)
{
    /* sum of squares is Q32, its integer root is Q16 directly */
    uint64_t s = (uint64_t)((int64_t)a.x * a.x) + (uint64_t)((int64_t)a.y * a.y) +
                 (uint64_t)((int64_t)a.z * a.z);
    uint64_t r = ia__isqrt64(s);
    if (s - r * r > r) r++;
    return r > (uint64_t)INT32_MAX ? IA_FIX_MAX : (ia_fix)r;
}
ia_status ia_vec3_normalize(ia_vec3 a, ia_vec3 *out)
{
    int64_t v[3];
    int32_t u[3];
    int ok;
    v[0] = a.x; v[1] = a.y; v[2] = a.z;
    ok = ia__unit3(v, u, 16);
    *out = ia_vec3_make(u[0], u[1], u[2]);
    return ok ? IA_OK : IA_ERR_SINGULAR;
}
#else
ia_fix ia_vec3_norm(ia_vec3 a) { return sqrtf(a.x * a.x + a.y * a.y + a.z * a.z); }
ia_status ia_vec3_normalize(ia_vec3 a, ia_vec3 *out)
{
    float n = ia_vec3_norm(a);
    if (n == 0) {
        *out = ia_vec3_make(0, 0, 0);
        return IA_ERR_SINGULAR;
    }
    *out = ia_vec3_make(a.x / n, a.y / n, a.z / n);
    return IA_OK;
}
#endif

/* ---- general 3x3 ---- */
void ia_mat3_identity(ia_mat3 *m)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) m->m[i][j] = i == j ? IA_FIX_ONE : 0;
}
void ia_mat3_mul(const ia_mat3 *a, const ia_mat3 *b, ia_mat3 *out)
{
    ia_mat3 t;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            t.m[i][j] = IA__DOT3(a->m[i][0], b->m[0][j], a->m[i][1], b->m[1][j], a->m[i][2],
                                 b->m[2][j], 16);
    *out = t;
}
ia_vec3 ia_mat3_apply(const ia_mat3 *m, ia_vec3 v)
{
    return ia_vec3_make(IA__DOT3(m->m[0][0], v.x, m->m[0][1], v.y, m->m[0][2], v.z, 16),
                        IA__DOT3(m->m[1][0], v.x, m->m[1][1], v.y, m->m[1][2], v.z, 16),
                        IA__DOT3(m->m[2][0], v.x, m->m[2][1], v.y, m->m[2][2], v.z, 16));
}
void ia_mat3_transpose(const ia_mat3 *a, ia_mat3 *out)
{
    ia_mat3 t;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) t.m[i][j] = a->m[j][i];
    *out = t;
}

#ifndef INVANIM_FLOAT
/* Scale a so its largest entry has 30 bits (b = a * 2^e, exact when e >= 0),
 * take the exact 64-bit cofactors c[i][j] of b, and det(b) / 2^30 from them
 * (the cofactors split at 2^30 keep every partial sum in 64 bits).
 * Returns e; *mx gets the largest |b|. */
static int ia__mat3_cof(const ia_mat3 *a, int64_t c[3][3], int64_t *det, int64_t *mx)
{
    int64_t b[3][3], hi = 0, lo = 0, ch;
    uint64_t m = 0, v;
    int i, j, e;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            v = a->m[i][j] < 0 ? (uint64_t)0 - (uint64_t)(int64_t)a->m[i][j] : (uint64_t)a->m[i][j];
            if (v > m) m = v;
        }
    e = m ? 30 - ia__bits64(m) : 0;
    *mx = 0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            b[i][j] = e >= 0 ? (int64_t)a->m[i][j] * ((int64_t)1 << e)
                             : ia__rshift_round(a->m[i][j], -e);
            if (IA__ABS(b[i][j]) > *mx) *mx = IA__ABS(b[i][j]);
        }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            c[i][j] = b[i1][j1] * b[i2][j2] - b[i1][j2] * b[i2][j1];
        }
    for (j = 0; j < 3; j++) {
        ch = c[0][j] >= 0 ? c[0][j] >> 30 : -((-c[0][j]) >> 30);
        hi += b[0][j] * ch;
        lo += b[0][j] * (c[0][j] - ch * ((int64_t)1 << 30));
    }
    *det = hi + ia__rshift_round(lo, 30);
    return e;
}

ia_fix ia_mat3_det(const ia_mat3 *a)
{
    int64_t c[3][3], d, mx;
    int s = -3 * ia__mat3_cof(a, c, &d, &mx) - 2; /* det(a) Q16 = d * 2^s */
    if (s >= 0) { /* entries of 16384 and more (e < 0) */
        if (d > (INT32_MAX >> s)) return IA_FIX_MAX;
        if (d < -(INT32_MAX >> s)) return -IA_FIX_MAX;
        return (ia_fix)(d * ((int64_t)1 << s));
    }
    return -s > 62 ? 0 : ia__sat32(ia__rshift_round(d, -s));
}

ia_status ia_mat3_inverse(const ia_mat3 *a, ia_mat3 *out)
{
    int64_t c[3][3], d, mx, lim;
    int e = ia__mat3_cof(a, c, &d, &mx), i, j;
    ia_mat3 t;
    /* singular when |det| < 2^-16 max|a|^3, i.e. |d| < mx^3 / 2^46 */
    lim = (((mx * mx) >> 30) * mx) >> 16;
    if (IA__ABS(d) <= lim || d == 0) {
        memset(out, 0, sizeof *out);
        return IA_ERR_SINGULAR;
    }
    /* inv(a)_ij in Q16 = c_ji 2^(32 + e) / det(b) = c_ji 2^(2 + e) / d */
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) t.m[i][j] = ia__divsh(c[j][i], d, 2 + e);
    *out = t;
    return IA_OK;
}
#else
ia_fix ia_mat3_det(const ia_mat3 *a)
{
    const float(*m)[3] = a->m;
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}
ia_status ia_mat3_inverse(const ia_mat3 *a, ia_mat3 *out)
{
    float c[3][3], d = 0, mx = 0;
    int i, j;
    ia_mat3 t;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            c[i][j] = a->m[i1][j1] * a->m[i2][j2] - a->m[i1][j2] * a->m[i2][j1];
            if (fabsf(a->m[i][j]) > mx) mx = fabsf(a->m[i][j]);
        }
    for (j = 0; j < 3; j++) d += a->m[0][j] * c[0][j];
    if (fabsf(d) <= mx * mx * mx * (1.0f / 65536.0f) || d == 0) {
        memset(out, 0, sizeof *out);
        return IA_ERR_SINGULAR;
    }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) t.m[i][j] = c[j][i] / d;
    *out = t;
    return IA_OK;
}
#endif

/* ---- rotations ---- */
void ia_rot3_identity(ia_rot3 *r)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) r->m[i][j] = i == j ? IA_UNIT_ONE : 0;
}
void ia_rot3_mul(const ia_rot3 *a, const ia_rot3 *b, ia_rot3 *out)
{
    ia_rot3 t;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            t.m[i][j] = IA__DOT3(a->m[i][0], b->m[0][j], a->m[i][1], b->m[1][j], a->m[i][2],
                                 b->m[2][j], 30);
    *out = t;
}
void ia_rot3_transpose(const ia_rot3 *a, ia_rot3 *out)
{
    ia_rot3 t;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) t.m[i][j] = a->m[j][i];
    *out = t;
}
ia_vec3 ia_rot3_apply(const ia_rot3 *r, ia_vec3 v)
{
    return ia_vec3_make(IA__DOT3(r->m[0][0], v.x, r->m[0][1], v.y, r->m[0][2], v.z, 30),
                        IA__DOT3(r->m[1][0], v.x, r->m[1][1], v.y, r->m[1][2], v.z, 30),
                        IA__DOT3(r->m[2][0], v.x, r->m[2][1], v.y, r->m[2][2], v.z, 30));
}
void ia_rot3_to_mat3(const ia_rot3 *r, ia_mat3 *out)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
#ifdef INVANIM_FLOAT
            out->m[i][j] = r->m[i][j];
#else
            out->m[i][j] = (ia_fix)ia__rshift_round(r->m[i][j], 14);
#endif
}

/* Rows: r0 = unit(r0); r1 = unit(r1 - (r1.r0) r0); r2 = r0 x r1, so the
 * result is a proper rotation even from a drifted (or reflected) input. */
void ia_rot3_orthonormalize(ia_rot3 *r)
{
    ia_unit (*m)[3] = r->m;
    int i, pass;
#ifndef INVANIM_FLOAT
    int64_t v[3], d, lim;
    int32_t u[3];
    for (i = 0; i < 3; i++) v[i] = m[0][i];
    if (!ia__unit3(v, u, 30)) { ia_rot3_identity(r); return; }
    for (i = 0; i < 3; i++) m[0][i] = u[i];
    /* Project r0 out twice: after a large cancellation (r1 nearly parallel
     * to r0) the first residual's rounding is not orthogonal to r0.  A
     * residual below 2^-20 of what was projected is rounding noise: r1 is
     * parallel.  d is kept in 64 bits (|r1| may reach 2 sqrt 3). */
    for (pass = 0; pass < 2; pass++) {
        int small = 1;
        d = 0;
        lim = 0;
        for (i = 0; i < 3; i++) {
            d += (int64_t)m[1][i] * m[0][i];
            lim = IA__MAX(lim, IA__ABS((int64_t)m[1][i]) >> 20);
        }
        d = ia__rshift_round(d, 30);
        for (i = 0; i < 3; i++) {
            v[i] = (int64_t)m[1][i] - ia__rshift_round(d * m[0][i], 30);
            if (IA__ABS(v[i]) > lim) small = 0;
        }
        if (small || !ia__unit3(v, u, 30)) {
            /* r1 parallel to r0: any perpendicular will do */
            int k = IA__ABS((int64_t)m[0][0]) < IA__ABS((int64_t)m[0][1]) ? 0 : 1;
            if (IA__ABS((int64_t)m[0][2]) < IA__ABS((int64_t)m[0][k])) k = 2;
            v[k] = 0;
            v[(k + 1) % 3] = m[0][(k + 2) % 3];
            v[(k + 2) % 3] = -(int64_t)m[0][(k + 1) % 3];
            ia__unit3(v, u, 30);
        }
        for (i = 0; i < 3; i++) m[1][i] = u[i];
    }
#else
    float n = sqrtf(m[0][0] * m[0][0] + m[0][1] * m[0][1] + m[0][2] * m[0][2]), d, lim;
    if (n == 0) { ia_rot3_identity(r); return; }
    for (i = 0; i < 3; i++) m[0][i] /= n;
    for (pass = 0; pass < 2; pass++) {
        lim = 1e-5f * sqrtf(m[1][0] * m[1][0] + m[1][1] * m[1][1] + m[1][2] * m[1][2]);
        d = m[1][0] * m[0][0] + m[1][1] * m[0][1] + m[1][2] * m[0][2];
        for (i = 0; i < 3; i++) m[1][i] -= d * m[0][i];
        n = sqrtf(m[1][0] * m[1][0] + m[1][1] * m[1][1] + m[1][2] * m[1][2]);
        if (n <= lim) {
            int k = fabsf(m[0][0]) < fabsf(m[0][1]) ? 0 : 1;
            if (fabsf(m[0][2]) < fabsf(m[0][k])) k = 2;
            m[1][k] = 0;
            m[1][(k + 1) % 3] = m[0][(k + 2) % 3];
            m[1][(k + 2) % 3] = -m[0][(k + 1) % 3];
            n = sqrtf(m[1][0] * m[1][0] + m[1][1] * m[1][1] + m[1][2] * m[1][2]);
        }
        for (i = 0; i < 3; i++) m[1][i] /= n;
    }
#endif
    for (i = 0; i < 3; i++) {
        int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
        m[2][i] = IA__DOT3(m[0][i1], m[1][i2], IA__NEG(m[0][i2]), m[1][i1], 0, 0, 30);
    }
}

/* ---- Euler angles (BVH: R = R_a0 R_a1 R_a2, intrinsic, degrees) ---- */
static const unsigned char ia__eax[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                            {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};

int ia_euler_axis(ia_euler_order order, int i)
{
    if ((unsigned)order > 5u || i < 0 || i > 2) return -1;
    return ia__eax[order][i];
}

#ifndef INVANIM_FLOAT
typedef int64_t ia__deg; /* Q16.16 degrees with headroom */
#define IA__D180 ((int64_t)11796480)
#define IA__D360 ((int64_t)23592960)
/* a + 360 n nearest p, in (p - 180, p + 180] */
static ia__deg ia__near(ia__deg a, ia__deg p)
{
    int64_t d = p - a + IA__D180, n = d / IA__D360;
    if (d % IA__D360 < 0) n--;
    return a + n * IA__D360;
}
#define IA__HALF(d) ((d) / 2)
#else
typedef float ia__deg;
#define IA__D180 180.0f
#define IA__D360 360.0f
static ia__deg ia__near(ia__deg a, ia__deg p)
{
    return a + 360.0f * floorf((p - a + 180.0f) / 360.0f);
}
#define IA__HALF(d) ((d) * 0.5f)
#define IA__R2D 57.29577951308232f
/* sin, cos of degrees: exact mod 360 and quadrant, so multiples of 90
 * degrees give exact 0 and 1 (gimbal detection relies on it). */
static void ia__sincos_deg(float d, float *s, float *c)
{
    float q, ss, cc;
    int k;
    d = fmodf(d, 360.0f);
    q = floorf(d / 90.0f + 0.5f);
    d = (d - q * 90.0f) * (3.14159265358979f / 180.0f);
    k = (((int)q % 4) + 4) % 4;
    ss = sinf(d); cc = cosf(d);
    *s = k == 0 ? ss : k == 1 ? cc : k == 2 ? -ss : -cc;
    *c = k == 0 ? cc : k == 1 ? -ss : k == 2 ? -cc : ss;
}
#endif

/* Rotation by deg about axis a. */
static void ia__rot_axis(ia_rot3 *r, int a, ia_fix deg)
{
    ia_unit s, c;
    int i = (a + 1) % 3, j = (a + 2) % 3;
#ifdef INVANIM_FLOAT
    ia__sincos_deg(deg, &s, &c);
#else
    ia__sincos_phase(ia__phase_deg(deg), &s, &c);
#endif
    memset(r, 0, sizeof *r);
    r->m[a][a] = IA_UNIT_ONE;
    r->m[i][i] = c; r->m[j][j] = c;
    r->m[i][j] = -s; r->m[j][i] = s;
}

void ia_rot3_from_euler(ia_rot3 *r, ia_euler_order order, const ia_fix deg[3])
{
    ia_rot3 e;
    int n;
    if ((unsigned)order > 5u) { ia_rot3_identity(r); return; }
    ia__rot_axis(r, ia__eax[order][0], deg[0]);
    for (n = 1; n < 3; n++) {
        ia__rot_axis(&e, ia__eax[order][n], deg[n]);
        ia_rot3_mul(r, &e, r);
    }
}

/* Angles of r = R_i(a) R_j(b) R_k(c), sg = +1 when (i, j, k) is cyclic:
 * r[i][k] = sg sin b, (r[j][k], r[k][k]) = cos b (-sg sin a, cos a).  The
 * third angle comes from R_i(a)^T r = R_j(b) R_k(c), whose row j is
 * (sg sin c, cos c) at columns (i, j): computed with the a actually chosen,
 * it absorbs a's error, so the triple rebuilds r even near gimbal lock.  At
 * gimbal lock (cos b at the noise floor) a is set to 0 and c takes the whole
 * free angle; returns 1 then. */
static int ia__euler_get(const ia_rot3 *r, int i, int j, int k, int sg, ia__deg out[3])
{
    const ia_unit(*m)[3] = r->m;
#ifndef INVANIM_FLOAT
    uint64_t cs = (uint64_t)((int64_t)m[i][i] * m[i][i]) + (uint64_t)((int64_t)m[i][j] * m[i][j]);
    uint64_t cb = ia__isqrt64(cs);
    int64_t a, y, x;
    int32_t sa, ca;
    int g;
    if (cs - cb * cb > cb) cb++;
    g = cb <= 16; /* cos b <= 1.5e-8 */
    a = g ? 0 : ia__atan2_t(-sg * (int64_t)m[j][k], m[k][k]);
    out[1] = ia__turn_to_deg(ia__atan2_t(sg * (int64_t)m[i][k], (int64_t)cb));
    ia__sincos_phase((uint64_t)a << 24, &sa, &ca);
    y = (int64_t)ca * m[j][i] + sg * (int64_t)sa * m[k][i];
    x = (int64_t)ca * m[j][j] + sg * (int64_t)sa * m[k][j];
    out[0] = ia__turn_to_deg(a);
    out[2] = ia__turn_to_deg(ia__atan2_t(sg * y, x));
#else
    float cb = sqrtf(m[i][i] * m[i][i] + m[i][j] * m[i][j]), a, sa, ca;
    int g = cb <= 4.76837158e-7f; /* 2^-21 */
    a = g ? 0.0f : atan2f(-sg * m[j][k], m[k][k]);
    out[1] = atan2f(sg * m[i][k], cb) * IA__R2D;
    sa = sinf(a); ca = cosf(a);
    out[0] = a * IA__R2D;
    out[2] = atan2f(sg * (ca * m[j][i] + sg * sa * m[k][i]), ca * m[j][j] + sg * sa * m[k][j]) *
             IA__R2D;
#endif
    return g;
}

void ia_rot3_to_euler(const ia_rot3 *r, ia_euler_order order, const ia_fix *prev_deg,
                      ia_fix out_deg[3])
{
    ia__deg e[3], c[2][3], p[3], dist[2];
    int i, j, k, sg, n, t;
    if ((unsigned)order > 5u) { out_deg[0] = out_deg[1] = out_deg[2] = 0; return; }
    i = ia__eax[order][0]; j = ia__eax[order][1]; k = ia__eax[order][2];
    sg = (j - i + 3) % 3 == 1 ? 1 : -1;
    t = ia__euler_get(r, i, j, k, sg, e);
    if (!prev_deg) {
        e[0] = ia__near(e[0], 0);
        e[2] = ia__near(e[2], 0);
    } else if (t) {
        /* Gimbal: only a + s c is fixed (s = sg * sign(sin b), here a = 0);
         * split its change from prev evenly between a and c. */
        int s = (e[1] > 0) == (sg > 0) ? 1 : -1;
        ia__deg d;
        for (n = 0; n < 3; n++) p[n] = prev_deg[n];
        d = ia__near(s * e[2] - (p[0] + s * p[2]), 0);
        e[0] = p[0] + IA__HALF(d);
        e[2] = p[2] + s * (d - IA__HALF(d));
        e[1] = ia__near(e[1], p[1]);
    } else {
        /* (a, b, c) and (a + 180, 180 - b, c + 180), each 360-shifted
         * towards prev; keep the closer. */
        for (n = 0; n < 3; n++) p[n] = prev_deg[n];
        c[1][0] = e[0] + IA__D180; c[1][1] = IA__D180 - e[1]; c[1][2] = e[2] + IA__D180;
        for (t = 0; t < 2; t++) {
            dist[t] = 0;
            for (n = 0; n < 3; n++) {
                c[t][n] = ia__near(t ? c[1][n] : e[n], p[n]);
                dist[t] += c[t][n] > p[n] ? c[t][n] - p[n] : p[n] - c[t][n];
            }
        }
        t = dist[1] < dist[0];
        for (n = 0; n < 3; n++) e[n] = c[t][n];
    }
    for (n = 0; n < 3; n++) {
#ifndef INVANIM_FLOAT
        while (e[n] > IA_FIX_MAX) e[n] -= IA__D360; /* prev at the range's edge */
        while (e[n] < -IA_FIX_MAX) e[n] += IA__D360;
        out_deg[n] = (ia_fix)e[n];
#else
        out_deg[n] = e[n];
#endif
    }
}

/* ---- exponential and logarithm maps ---- */
/* R = cos t I + sin t [n]x + (1 - cos t) n n^T with t = |w|, n = w / t. */
void ia_rot3_from_rotvec(ia_rot3 *r, ia_vec3 w)
{
    ia_unit n[3], s, c;
    int a, b;
#ifndef INVANIM_FLOAT
    int64_t v[3], th, omc, acc;
    uint64_t sq = 0, q, rem;
    int m;
    v[0] = w.x; v[1] = w.y; v[2] = w.z;
    if (!ia__unit3(v, n, 30)) { ia_rot3_identity(r); return; }
    for (a = 0; a < 3; a++) sq += (uint64_t)(v[a] * v[a]);
    /* t in Q32 = sqrt(sq) 2^16: root of sq scaled to 61-62 bits, plus one
     * Newton correction rem / 2q, so t keeps 32 fractional bits */
    b = ia__bits64(sq);
    m = b < 62 ? (62 - b) / 2 : 0;
    sq <<= 2 * m;
    q = ia__isqrt64(sq);
    rem = sq - q * q;
    if (m <= 16) th = (int64_t)((q << (16 - m)) + (rem << (16 - m)) / (2 * q));
    else th = (int64_t)((q + ((uint64_t)1 << (m - 17))) >> (m - 16));
    ia__sincos_phase(ia__phase_rad(th), &s, &c);
    omc = IA_UNIT_ONE - (int64_t)c;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            acc = omc * ia__rshift_round((int64_t)n[a] * n[b], 30);
            if (a == b) acc += (int64_t)c * IA_UNIT_ONE;
            else acc += (b == (a + 1) % 3 ? -(int64_t)s : (int64_t)s) * n[3 - a - b];
            r->m[a][b] = ia__sat32(ia__rshift_round(acc, 30));
        }
#else
    float th = sqrtf(w.x * w.x + w.y * w.y + w.z * w.z), omc;
    if (th == 0) { ia_rot3_identity(r); return; }
    n[0] = w.x / th; n[1] = w.y / th; n[2] = w.z / th;
    s = sinf(th); c = cosf(th);
    omc = 1.0f - c;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++)
            r->m[a][b] = omc * n[a] * n[b] +
                         (a == b ? c : (b == (a + 1) % 3 ? -s : s) * n[3 - a - b]);
#endif
}

/* t = atan2(|v|, tr - 1) with v = 2 sin t n the skew part, accurate over
 * [0, pi].  Up to cos t = -1/4, n = v / |v|; beyond, where |v| vanishes,
 * n comes from the symmetric part R + R^T - 2 cos t I = 2 (1 - cos t) n n^T
 * (its largest-diagonal column), signed to agree with v. */
ia_vec3 ia_rot3_to_rotvec(const ia_rot3 *r)
{
    const ia_unit(*m)[3] = r->m;
    int i, a = 0;
#ifndef INVANIM_FLOAT
    int64_t v[3], col[3], tr, th, dg[3];
    int32_t n[3];
    uint64_t sq = 0, nv;
    v[0] = (int64_t)m[2][1] - m[1][2];
    v[1] = (int64_t)m[0][2] - m[2][0];
    v[2] = (int64_t)m[1][0] - m[0][1];
    tr = (int64_t)m[0][0] + m[1][1] + m[2][2] - IA_UNIT_ONE; /* 2 cos t, Q30 */
    for (i = 0; i < 3; i++) {
        v[i] = IA__MAX(IA__MIN(v[i], (int64_t)INT32_MAX), -(int64_t)INT32_MAX);
        sq += (uint64_t)(v[i] * v[i]);
    }
    nv = ia__isqrt64(sq);
    if (sq - nv * nv > nv) nv++;
    th = ia__turn_to_rad30(ia__atan2_t((int64_t)nv, tr)); /* Q30 */
    if (tr >= -((int64_t)1 << 29)) {
        if (!nv) return ia_vec3_make(0, 0, 0);
        return ia_vec3_make(ia__divsh(th * v[0], (int64_t)nv, -14),
                            ia__divsh(th * v[1], (int64_t)nv, -14),
                            ia__divsh(th * v[2], (int64_t)nv, -14));
    }
    for (i = 0; i < 3; i++) {
        dg[i] = 2 * (int64_t)m[i][i] - tr;
        if (dg[i] > dg[a]) a = i;
    }
    for (i = 0; i < 3; i++) col[i] = i == a ? dg[a] : (int64_t)m[i][a] + m[a][i];
    ia__unit3(col, n, 30);
    if (n[0] * v[0] + n[1] * v[1] + n[2] * v[2] < 0)
        for (i = 0; i < 3; i++) n[i] = -n[i];
    return ia_vec3_make((ia_fix)ia__rshift_round(th * n[0], 44),
                        (ia_fix)ia__rshift_round(th * n[1], 44),
                        (ia_fix)ia__rshift_round(th * n[2], 44));
#else
    float v[3], col[3], dg[3], tr, th, nv, cn;
    v[0] = m[2][1] - m[1][2];
    v[1] = m[0][2] - m[2][0];
    v[2] = m[1][0] - m[0][1];
    tr = m[0][0] + m[1][1] + m[2][2] - 1.0f;
    nv = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    th = atan2f(nv, tr);
    if (tr >= -0.5f) {
        if (nv == 0) return ia_vec3_make(0, 0, 0);
        return ia_vec3_make(th * v[0] / nv, th * v[1] / nv, th * v[2] / nv);
    }
    for (i = 0; i < 3; i++) {
        dg[i] = 2 * m[i][i] - tr;
        if (dg[i] > dg[a]) a = i;
    }
    for (i = 0; i < 3; i++) col[i] = i == a ? dg[a] : m[i][a] + m[a][i];
    cn = sqrtf(col[0] * col[0] + col[1] * col[1] + col[2] * col[2]);
    if (col[0] * v[0] + col[1] * v[1] + col[2] * v[2] < 0) cn = -cn;
    return ia_vec3_make(th * col[0] / cn, th * col[1] / cn, th * col[2] / cn);
#endif
}

/* ---- rigid transforms ---- */
void ia_xform_identity(ia_xform *x)
{
    ia_rot3_identity(&x->r);
    x->t = ia_vec3_make(0, 0, 0);
}
void ia_xform_compose(const ia_xform *a, const ia_xform *b, ia_xform *out)
{
    ia_xform t;
    ia_rot3_mul(&a->r, &b->r, &t.r);
    t.t = ia_vec3_add(ia_rot3_apply(&a->r, b->t), a->t);
    *out = t;
}
void ia_xform_inverse(const ia_xform *a, ia_xform *out)
{
    ia_xform t;
    ia_vec3 p;
    ia_rot3_transpose(&a->r, &t.r);
    p = ia_rot3_apply(&t.r, a->t);
    t.t = ia_vec3_make(-p.x, -p.y, -p.z); /* saturation is symmetric: safe */
    *out = t;
}
ia_vec3 ia_xform_apply(const ia_xform *x, ia_vec3 p)
{
    return ia_vec3_add(ia_rot3_apply(&x->r, p), x->t);
}
void ia_xform_to_mat4(const ia_xform *x, ia_fix out[16])
{
    ia_mat3 m;
    int i, j;
    ia_rot3_to_mat3(&x->r, &m);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) out[4 * i + j] = m.m[i][j];
    out[3] = x->t.x; out[7] = x->t.y; out[11] = x->t.z;
    out[12] = out[13] = out[14] = 0;
    out[15] = IA_FIX_ONE;
}
/* The 3x3 block is taken to Q30 and re-orthonormalised: Q16 entries carry
 * only 1.5e-5, and an ia_rot3 must be a rotation. */
void ia_xform_from_mat4(ia_xform *x, const ia_fix m[16])
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
#ifdef INVANIM_FLOAT
            x->r.m[i][j] = m[4 * i + j];
#else
            x->r.m[i][j] = ia__sat32((int64_t)m[4 * i + j] * 16384);
#endif
    ia_rot3_orthonormalize(&x->r);
    x->t = ia_vec3_make(m[3], m[7], m[11]);
}
