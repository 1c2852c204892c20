/*
 * invanim.c - the whole invanim core.
 *
 * Freestanding C99: includes only <stdint.h>, <stddef.h> and <string.h>
 * (memcpy/memset).  No heap, no stdio, no libm, no OS call.  The fixed build
 * (default) uses no floating point at all; -DINVANIM_FLOAT builds the same
 * algorithms on float (and libm's float functions), the oracle the tests
 * compare the fixed build against.
 *
 * Sections:
 *   1. private helpers (wide multiply, integer square root, saturation)
 *   2. status strings
 *   3. Q16.16 scalars: saturating arithmetic, sqrt, trigonometry, exp/log
 *   4. 3-D linear algebra: vec3, mat3, rotations, Euler angles, exp/log map
 *   5. dense linear algebra: Cholesky, LDL^T, damped least squares, Jacobi
 *   6. images: Gaussian pyramid, Scharr derivatives, bilinear sampling
 *   7. sparse pyramidal Lucas-Kanade
 */
#include "invanim.h"

#include <string.h>

#ifdef INVANIM_FLOAT
#include <math.h>
#endif

#if INVANIM_LK_MAX_WIN > 31 || INVANIM_LK_MAX_WIN < 3 || (INVANIM_LK_MAX_WIN % 2) == 0
#error "INVANIM_LK_MAX_WIN must be odd and in 3..31 (the LK accumulator bound needs it)"
#endif
#if INVANIM_MAX_LEVELS < 1 || INVANIM_MAX_LEVELS > 8
#error "INVANIM_MAX_LEVELS must be in 1..8"
#endif
#if INVANIM_MAX_DOF < 3
#error "INVANIM_MAX_DOF must be at least 3"
#endif

/* ========================================================================
 * 1. Private helpers
 *
 * Everything here is integer-only and used by both builds.
 * ====================================================================== */
#if defined(__GNUC__) || defined(__clang__)
#define IA__MAYBE_UNUSED __attribute__((unused))
#else
#define IA__MAYBE_UNUSED
#endif
#define IA__MIN(a, b) ((a) < (b) ? (a) : (b))
#define IA__MAX(a, b) ((a) > (b) ? (a) : (b))
#define IA__ABS(a) ((a) < 0 ? -(a) : (a))

/* Clamp a 64-bit value to the symmetric int32 range. */
IA__MAYBE_UNUSED static int32_t ia__sat32(int64_t v)
{
    if (v > INT32_MAX) return INT32_MAX;
    if (v < -INT32_MAX) return -INT32_MAX;
    return (int32_t)v;
}

/* Arithmetic shift right with rounding half away from zero (s in 1..62). */
IA__MAYBE_UNUSED static int64_t ia__rshift_round(int64_t v, int s)
{
    int64_t half = (int64_t)1 << (s - 1);
    return v >= 0 ? (v + half) >> s : -((-v + half) >> s);
}

/* Number of significant bits of a non-negative 64-bit value (0 for 0).  On
 * the hot path of the tracker's solve: a count-leading-zeros instruction
 * where the compiler has one, else a 6-step binary search. */
IA__MAYBE_UNUSED static int ia__bits64(uint64_t v)
{
#if defined(__GNUC__) || defined(__clang__)
    return v ? 64 - __builtin_clzll(v) : 0;
#else
    int n = 0, s;
    for (s = 32; s; s >>= 1)
        if (v >> s) { v >>= s; n += s; }
    return n + (int)v;
#endif
}

/* floor(sqrt(v)) for any 64-bit unsigned value, bit by bit (no division). */
IA__MAYBE_UNUSED static uint32_t ia__isqrt64(uint64_t v)
{
    uint64_t res = 0, bit = (uint64_t)1 << 62;
    while (bit > v) bit >>= 2;
    while (bit) {
        if (v >= res + bit) {
            v -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return (uint32_t)res;
}

/* round(num / den * 2^16), saturated to int32, for any 64-bit num and den
 * (den != 0).  Long division on normalised operands: no 128-bit type. */
IA__MAYBE_UNUSED static int32_t ia__div64_q16(int64_t num, int64_t den)
{
    int neg = (num < 0) != (den < 0);
    uint64_t n = num < 0 ? (uint64_t)0 - (uint64_t)num : (uint64_t)num;
    uint64_t d = den < 0 ? (uint64_t)0 - (uint64_t)den : (uint64_t)den;
    uint64_t q, r, f;
    int s;
    /* Keep d < 2^46 so the remainder shifted by 17 fits in 64 bits; the
     * relative precision lost is below 2^-45. */
    s = ia__bits64(d) - 46;
    if (s > 0) { n >>= s; d >>= s; if (d == 0) d = 1; }
    q = n / d;
    if (q >= ((uint64_t)1 << 15)) return neg ? -INT32_MAX : INT32_MAX;
    r = n - q * d;
    f = ((r << 17) / d + 1) >> 1; /* rounded 16 fractional bits */
    q = (q << 16) + f;
    if (q > (uint64_t)INT32_MAX) q = (uint64_t)INT32_MAX;
    return neg ? -(int32_t)q : (int32_t)q;
}

/* ========================================================================
 * 2. Status strings
 * ====================================================================== */
const char *ia_strerror(ia_status s)
{
    switch (s) {
    case IA_OK: return "ok";
    case IA_ERR_ARG: return "invalid argument";
    case IA_ERR_NOMEM: return "work area too small";
    case IA_ERR_SINGULAR: return "singular system";
    case IA_ERR_ILLCOND: return "ill-conditioned system";
    case IA_ERR_OVERFLOW: return "number range overflow";
    case IA_ERR_NOCONV: return "no convergence";
    case IA_ERR_CAPACITY: return "capacity exceeded";
    case IA_ERR_FORMAT: return "malformed input";
    case IA_ERR_TRUNCATED: return "truncated input";
    case IA_ERR_TOO_BIG: return "dimensions too large";
    case IA_ERR_UNSUPPORTED: return "unsupported input";
    case IA_ERR_IO: return "i/o error";
    case IA_ERR_EOF: return "end of stream";
    }
    return "unknown status";
}

/* ========================================================================
 * 3. Scalars
 *
 * Q16.16 with saturation to [-IA_FIX_MAX, IA_FIX_MAX] (libfixmath's
 * discipline, but symmetric so negation is safe).  Products and quotients
 * are formed in 64 bits and rounded to nearest once.
 * ====================================================================== */
#ifdef INVANIM_FLOAT
ia_fix ia_fix_from_int(int32_t i) { return (ia_fix)i; }
int32_t ia_fix_to_int(ia_fix x) { return (int32_t)(x >= 0 ? x + 0.5f : x - 0.5f); }
ia_fix ia_fix_from_ratio(int32_t num, int32_t den)
{
    if (den == 0) return num >= 0 ? IA_FIX_MAX : -IA_FIX_MAX;
    return (ia_fix)((double)num / (double)den);
}
ia_fix ia_fix_add(ia_fix a, ia_fix b) { return a + b; }
ia_fix ia_fix_sub(ia_fix a, ia_fix b) { return a - b; }
ia_fix ia_fix_mul(ia_fix a, ia_fix b) { return a * b; }
ia_fix ia_fix_div(ia_fix a, ia_fix b)
{
    if (b == 0) return a >= 0 ? IA_FIX_MAX : -IA_FIX_MAX;
    return a / b;
}
ia_fix ia_fix_abs(ia_fix a) { return a < 0 ? -a : a; }
ia_fix ia_fix_sqrt(ia_fix a) { return a <= 0 ? 0 : sqrtf(a); }
#else
ia_fix ia_fix_from_int(int32_t i) { return ia__sat32((int64_t)i * 65536); }
int32_t ia_fix_to_int(ia_fix x)
{
    return x >= 0 ? (int32_t)(((int64_t)x + 0x8000) >> 16) : -(int32_t)((-(int64_t)x + 0x8000) >> 16);
}
ia_fix ia_fix_from_ratio(int32_t num, int32_t den)
{
    if (den == 0) return num >= 0 ? IA_FIX_MAX : -IA_FIX_MAX;
    return ia__div64_q16(num, den);
}
ia_fix ia_fix_add(ia_fix a, ia_fix b) { return ia__sat32((int64_t)a + b); }
ia_fix ia_fix_sub(ia_fix a, ia_fix b) { return ia__sat32((int64_t)a - b); }
ia_fix ia_fix_mul(ia_fix a, ia_fix b) { return ia__sat32(ia__rshift_round((int64_t)a * b, 16)); }
ia_fix ia_fix_div(ia_fix a, ia_fix b)
{
    if (b == 0) return a >= 0 ? IA_FIX_MAX : -IA_FIX_MAX;
    return ia__div64_q16(a, b);
}
ia_fix ia_fix_abs(ia_fix a) { return a < 0 ? (a == INT32_MIN ? INT32_MAX : -a) : a; }
/* sqrt(a / 2^16) * 2^16 = sqrt(a * 2^16): one 64-bit integer root, then
 * round by comparing with the midpoint (error <= 0.5 ulp). */
ia_fix ia_fix_sqrt(ia_fix a)
{
    uint64_t v, r;
    if (a <= 0) return 0;
    v = (uint64_t)a << 16;
    r = ia__isqrt64(v);
    if (v - r * r > r) r++; /* v >= (r + 0.5)^2 = r^2 + r + 0.25 */
    return (ia_fix)r;
}
#endif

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

/* ---- general 3x3 ----
 * ia_mat3 (Q16.16) and ia_rot3 (Q2.30) share one layout and one scalar type,
 * so these helpers serve both, told how many fractional bits the entries
 * carry. */
static void ia__id33(ia_fix m[3][3], ia_fix one)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) m[i][j] = i == j ? one : 0;
}
static void ia__mul33(const ia_fix a[3][3], const ia_fix b[3][3], ia_fix out[3][3], int sh)
{
    ia_fix t[3][3];
    int i, j;
    (void)sh; /* the float build ignores it */
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            t[i][j] = IA__DOT3(a[i][0], b[0][j], a[i][1], b[1][j], a[i][2], b[2][j], sh);
    memcpy(out, t, sizeof t);
}
static ia_vec3 ia__apply33(const ia_fix m[3][3], ia_vec3 v, int sh)
{
    (void)sh;
    return ia_vec3_make(IA__DOT3(m[0][0], v.x, m[0][1], v.y, m[0][2], v.z, sh),
                        IA__DOT3(m[1][0], v.x, m[1][1], v.y, m[1][2], v.z, sh),
                        IA__DOT3(m[2][0], v.x, m[2][1], v.y, m[2][2], v.z, sh));
}
static void ia__transpose33(const ia_fix a[3][3], ia_fix out[3][3])
{
    ia_fix t[3][3];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) t[i][j] = a[j][i];
    memcpy(out, t, sizeof t);
}

void ia_mat3_identity(ia_mat3 *m) { ia__id33(m->m, IA_FIX_ONE); }
void ia_mat3_mul(const ia_mat3 *a, const ia_mat3 *b, ia_mat3 *out) { ia__mul33(a->m, b->m, out->m, 16); }
ia_vec3 ia_mat3_apply(const ia_mat3 *m, ia_vec3 v) { return ia__apply33(m->m, v, 16); }
void ia_mat3_transpose(const ia_mat3 *a, ia_mat3 *out) { ia__transpose33(a->m, out->m); }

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
void ia_rot3_identity(ia_rot3 *r) { ia__id33(r->m, IA_UNIT_ONE); }
void ia_rot3_mul(const ia_rot3 *a, const ia_rot3 *b, ia_rot3 *out) { ia__mul33(a->m, b->m, out->m, 30); }
void ia_rot3_transpose(const ia_rot3 *a, ia_rot3 *out) { ia__transpose33(a->m, out->m); }
ia_vec3 ia_rot3_apply(const ia_rot3 *r, ia_vec3 v) { return ia__apply33(r->m, v, 30); }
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
/* ========================================================================
 * 5. Dense linear algebra
 *
 * Cholesky (row-oriented Cholesky-Crout), LDL^T without pivoting (row-
 * oriented Crout with the row's L D products in a stack temporary), their
 * triangular solves, damped least squares through the normal equations,
 * and the symmetric eigenproblem by cyclic Jacobi rotations.
 *
 * Both builds share one source through a small accumulator abstraction:
 * ia__acc is int64 Q32.32 in the fixed build (exact products of Q16.16
 * values, added with overflow detection) and double in the float build
 * (products of two floats are exact in double).  Every dot product is
 * accumulated there and rounded to ia_fix once.  Any saturation sets an
 * overflow flag the caller turns into IA_ERR_OVERFLOW: a result is never a
 * silently clipped number.
 *
 * Conditioning.  A pivot is compared with the rounding noise it carries,
 * and refused (IA_ERR_ILLCOND) unless it is 2^M times above it (M below).
 * For Cholesky the pivot is s_j = a_jj - sum_k l_jk^2 = l_jj^2 and the
 * magnitude it was computed from is m_j = a_jj; for LDL^T it is d_j with
 * m_j = |d_j| + sum_k l_jk^2 |d_k| = (|L||D||L^T|)_jj (= a_jj when A is
 * definite).  Since s_j >= lambda_min(A) and a_jj <= lambda_max(A), a
 * refused system certainly has a condition number past a_jj / threshold.
 * The converse is a heuristic: a matrix can be ill-conditioned without a
 * small pivot (Kahan's examples); the solves' saturation checks are then
 * the remaining guard in the fixed build.
 *  - float (double accumulation): the products are exact, the noise comes
 *    from the float rounding of the l_jk, about 2 eps m_j = 2^-23 m_j.
 *  - fixed: the l_jk carry an ABSOLUTE error of 2^-17 (Q16.16), so the
 *    noise is 2 * 2^-17 * sum_k |l_jk| <= 2^-16 sqrt((j + 1) m_j) (Cauchy-
 *    Schwarz), dimension- and scale-aware: Q16.16 resolves large entries
 *    relatively better and small ones worse than float does.
 * LDL^T without pivoting can also grow |L||D||L^T| far past |A| on an
 * indefinite matrix (backward error grows with it); growth past 1 / the
 * relative noise is refused as IA_ERR_ILLCOND too.
 * ====================================================================== */

/* A pivot must be 2^M times above its rounding-noise estimate (and the
 * LDL^T growth 2^M below the inverse relative noise).  Fixed: M = 6 on the
 * worst-case (Cauchy-Schwarz) noise, which is sqrt(n) pessimistic for
 * random-signed rows.  Float: M = 10 on the first-order noise 2^-23 m_j,
 * which leaves out the errors the earlier l_jk carry in: the refused
 * threshold is then s_j < 2^-13 a_jj (kappa certainly > 8192; Hilbert
 * matrices are refused from n = 6, kappa 1.5e7, on). */
#ifdef INVANIM_FLOAT
#define IA__PIV_MARGIN_LOG2 10
#else
#define IA__PIV_MARGIN_LOG2 6
#endif

#ifdef INVANIM_FLOAT
typedef double ia__acc;
#define IA__ACC_ZERO 0.0
static ia__acc ia__acc_of(ia_fix a) { return (double)a; }
static ia__acc ia__prod(ia_fix a, ia_fix b) { return (double)a * (double)b; }
static ia__acc ia__acc_add(ia__acc acc, ia__acc p, int *ovf) { (void)ovf; return acc + p; }
static ia__acc ia__acc_abs(ia__acc v) { return fabs(v); }
static ia_fix ia__acc_round(ia__acc v, int *ovf)
{
    /* !(|v| <= max) also catches NaN. */
    if (!(fabs(v) <= (double)IA_FIX_MAX)) { *ovf = 1; return v < 0 ? -IA_FIX_MAX : IA_FIX_MAX; }
    return (ia_fix)v;
}
static ia_fix ia__acc_div(ia__acc num, ia_fix den, int *ovf)
{
    return ia__acc_round(num / (double)den, ovf);
}
static ia_fix ia__acc_sqrt(ia__acc v) { return (ia_fix)sqrt(v); }
/* ILLCOND if the pivot piv (> 0) of row j is within 2^M of its noise
 * 2^-23 m_j. */
static int ia__piv_small(ia__acc piv, ia__acc mag, int j)
{
    (void)j;
    return piv * (double)(1L << (23 - IA__PIV_MARGIN_LOG2)) < mag;
}
/* ILLCOND if the growth m_j / max|a| times the relative noise 2^-23 comes
 * within 2^M of 1. */
static int ia__growth_big(ia__acc mag, ia_fix amax)
{
    return mag > (double)amax * (double)(1L << (23 - IA__PIV_MARGIN_LOG2));
}
#else
typedef int64_t ia__acc;
#define IA__ACC_ZERO 0
static ia__acc ia__acc_of(ia_fix a) { return (int64_t)a * 65536; }
static ia__acc ia__prod(ia_fix a, ia_fix b) { return (int64_t)a * b; }
/* acc + p with the 64-bit wrap detected (|p| < 2^62: a product of int32). */
static ia__acc ia__acc_add(ia__acc acc, ia__acc p, int *ovf)
{
    if (p > 0 ? acc > INT64_MAX - p : acc < -INT64_MAX - p) {
        *ovf = 1;
        return p > 0 ? INT64_MAX : -INT64_MAX;
    }
    return acc + p;
}
static ia__acc ia__acc_abs(ia__acc v) { return v < 0 ? -v : v; }
/* Q32.32 -> Q16.16, rounded.  Reaching the saturation value counts as
 * overflow: downstream it is indistinguishable from a clipped result. */
static ia_fix ia__acc_round(ia__acc v, int *ovf)
{
    /* Anything that would round to +-INT32_MAX or beyond; the test first
     * also keeps the rounding add of a saturated accumulator in range. */
    const int64_t lim = (int64_t)INT32_MAX * 65536 - 32768;
    if (v >= lim || v <= -lim) { *ovf = 1; return v < 0 ? -IA_FIX_MAX : IA_FIX_MAX; }
    return (ia_fix)ia__rshift_round(v, 16);
}
/* Q32.32 / Q16.16 -> Q16.16 with one rounding (den != 0). */
static ia_fix ia__acc_div(ia__acc num, ia_fix den, int *ovf)
{
    int32_t q = ia__div64_q16(num, (int64_t)den * 65536);
    if (q == INT32_MAX || q == -INT32_MAX) *ovf = 1;
    return q;
}
/* The square root of a Q32.32 value is directly Q16.16: round(sqrt(v)). */
static ia_fix ia__acc_sqrt(ia__acc v)
{
    uint64_t u = (uint64_t)v, r = ia__isqrt64(u);
    if (u - r * r > r) r++;
    return (ia_fix)r;
}
/* ILLCOND if piv < 2^M * 2^-16 sqrt((j+1) m_j).  In Q32.32 raw units the
 * 2^-16 and the 2^16 of sqrt(Q32.32) -> Q16.16 cancel against piv's 2^32:
 * piv_raw < 2^M sqrt((j+1) m_raw).  sqrt(j+1) is taken with 8 fraction
 * bits; sqrt(m_raw) < 2^31.5, so the product stays below 2^43. */
static int ia__piv_small(ia__acc piv, ia__acc mag, int j)
{
    uint64_t sm = (uint64_t)ia__isqrt64((uint64_t)mag) + 1;
    uint64_t sj = ia__isqrt64((uint64_t)(j + 1) << 16);
    return (uint64_t)piv < ((sm * sj) >> (8 - IA__PIV_MARGIN_LOG2));
}
/* ILLCOND if m_j > 2^(16-M) max|a|: the absolute 2^-16 noise scaled by the
 * growth would come within 2^M of the entries (mag Q32.32, amax Q16.16). */
static int ia__growth_big(ia__acc mag, ia_fix amax)
{
    return (uint64_t)mag > ((uint64_t)(uint32_t)amax << (32 - IA__PIV_MARGIN_LOG2));
}
#endif

/* acc - sum_i a[i*sa] b[i*sb]: the one dot product everything uses. */
static ia__acc ia__dot_sub(ia__acc acc, const ia_fix *a, int sa, const ia_fix *b, int sb, int n,
                           int *ovf)
{
    int i;
    for (i = 0; i < n; i++) acc = ia__acc_add(acc, -ia__prod(a[(size_t)i * sa], b[(size_t)i * sb]), ovf);
    return acc;
}

static ia_status ia__dense_args(const void *a, int n)
{
    if (!a || n <= 0) return IA_ERR_ARG;
    if (n > INVANIM_MAX_DOF) return IA_ERR_CAPACITY;
    return IA_OK;
}

ia_status ia_chol_factor(ia_fix *a, int n)
{
    int j, k, ovf = 0;
    ia_status st = ia__dense_args(a, n);
    if (st) return st;
    for (j = 0; j < n; j++) {
        ia_fix *lj = a + (size_t)j * n;
        ia__acc s, ajj;
        /* l_jk = (a_jk - sum_{i<k} l_ki l_ji) / l_kk; rows < j of L are done
         * and a_jk is read just before l_jk replaces it. */
        for (k = 0; k < j; k++) {
            ia__acc v = ia__dot_sub(ia__acc_of(lj[k]), a + (size_t)k * n, 1, lj, 1, k, &ovf);
            lj[k] = ia__acc_div(v, a[(size_t)k * n + k], &ovf);
        }
        ajj = ia__acc_of(lj[j]);
        s = ia__dot_sub(ajj, lj, 1, lj, 1, j, &ovf);
        if (ovf) return IA_ERR_OVERFLOW;
        if (s <= 0) return IA_ERR_SINGULAR;
        if (ia__piv_small(s, ajj, j)) return IA_ERR_ILLCOND;
        lj[j] = ia__acc_sqrt(s);
    }
    return IA_OK;
}

ia_status ia_chol_solve(const ia_fix *l, int n, const ia_fix *b, ia_fix *x)
{
    int i, ovf = 0;
    ia_status st = ia__dense_args(l, n);
    if (st) return st;
    if (!b || !x) return IA_ERR_ARG;
    /* Not a factor ia_chol_factor made: refuse before touching x. */
    for (i = 0; i < n; i++)
        if (l[(size_t)i * n + i] <= 0) return IA_ERR_SINGULAR;
    /* Forward L y = b with y in x (b[i] is read before x[i] is written, so
     * b and x may alias), then backward L^T x = y down L's columns. */
    for (i = 0; i < n; i++) {
        const ia_fix *li = l + (size_t)i * n;
        x[i] = ia__acc_div(ia__dot_sub(ia__acc_of(b[i]), li, 1, x, 1, i, &ovf), li[i], &ovf);
    }
    for (i = n - 1; i >= 0; i--) {
        ia__acc v = ia__acc_of(x[i]);
        if (i < n - 1) /* (the column pointer would leave the array) */
            v = ia__dot_sub(v, l + (size_t)(i + 1) * n + i, n, x + i + 1, 1, n - 1 - i, &ovf);
        x[i] = ia__acc_div(v, l[(size_t)i * n + i], &ovf);
    }
    return ovf ? IA_ERR_OVERFLOW : IA_OK;
}

ia_status ia_ldlt_factor(ia_fix *a, int n)
{
    /* c[k] = l_jk d_k for the current row j (the Crout values before the
     * division), so the inner products need no three-way product and the
     * upper triangle stays untouched. */
    ia_fix c[INVANIM_MAX_DOF];
    ia_fix amax = 0;
    int i, j, k, ovf = 0;
    ia_status st = ia__dense_args(a, n);
    if (st) return st;
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++) amax = IA__MAX(amax, ia_fix_abs(a[(size_t)i * n + j]));
    for (j = 0; j < n; j++) {
        ia_fix *lj = a + (size_t)j * n;
        ia__acc d, mag = IA__ACC_ZERO;
        for (k = 0; k < j; k++) {
            ia__acc v = ia__dot_sub(ia__acc_of(lj[k]), a + (size_t)k * n, 1, c, 1, k, &ovf);
            c[k] = ia__acc_round(v, &ovf);
            lj[k] = ia__acc_div(v, a[(size_t)k * n + k], &ovf);
        }
        /* d_j = a_jj - sum l_jk c_k; mag = m_j = |d_j| + sum |l_jk c_k|. */
        d = ia__acc_of(lj[j]);
        for (k = 0; k < j; k++) {
            ia__acc p = ia__prod(lj[k], c[k]);
            d = ia__acc_add(d, -p, &ovf);
            mag = ia__acc_add(mag, ia__acc_abs(p), &ovf);
        }
        mag = ia__acc_add(mag, ia__acc_abs(d), &ovf);
        if (ovf) return IA_ERR_OVERFLOW;
        if (d == 0) return IA_ERR_SINGULAR;
        if (ia__growth_big(mag, amax) || ia__piv_small(ia__acc_abs(d), mag, j))
            return IA_ERR_ILLCOND;
        lj[j] = ia__acc_round(d, &ovf);
        if (ovf) return IA_ERR_OVERFLOW;
    }
    return IA_OK;
}

ia_status ia_ldlt_solve(const ia_fix *ld, int n, const ia_fix *b, ia_fix *x)
{
    int i, ovf = 0;
    ia_status st = ia__dense_args(ld, n);
    if (st) return st;
    if (!b || !x) return IA_ERR_ARG;
    for (i = 0; i < n; i++)
        if (ld[(size_t)i * n + i] == 0) return IA_ERR_SINGULAR;
    /* L y = b (unit diagonal), z = D^-1 y, L^T x = z; aliasing as above. */
    for (i = 0; i < n; i++)
        x[i] = ia__acc_round(ia__dot_sub(ia__acc_of(b[i]), ld + (size_t)i * n, 1, x, 1, i, &ovf),
                             &ovf);
    for (i = n - 1; i >= 0; i--) {
        ia__acc v = ia__acc_of(ia__acc_div(ia__acc_of(x[i]), ld[(size_t)i * n + i], &ovf));
        if (i < n - 1)
            v = ia__dot_sub(v, ld + (size_t)(i + 1) * n + i, n, x + i + 1, 1, n - 1 - i, &ovf);
        x[i] = ia__acc_round(v, &ovf);
    }
    return ovf ? IA_ERR_OVERFLOW : IA_OK;
}

ia_status ia_dls_solve(const ia_fix *j, int m, int n, const ia_fix *r, ia_fix lambda,
                       ia_fix *x, ia_fix *work)
{
    ia_fix *a = work, *g = work + (size_t)n * n;
    ia__acc lam2;
    int k, l, ovf = 0;
    ia_status st;
    if (!j || !r || !x || !work || m <= 0 || n <= 0) return IA_ERR_ARG;
    if (n > INVANIM_MAX_DOF) return IA_ERR_CAPACITY;
    /* A = J^T J + lambda^2 I (lower triangle: all Cholesky reads) and
     * g = J^T r, each entry one 64-bit dot product down J's columns. */
    lam2 = ia__prod(lambda, lambda);
    for (k = 0; k < n; k++) {
        for (l = 0; l <= k; l++) {
            ia__acc v = -ia__dot_sub(IA__ACC_ZERO, j + k, n, j + l, n, m, &ovf);
            if (k == l) v = ia__acc_add(v, lam2, &ovf);
            a[(size_t)k * n + l] = ia__acc_round(v, &ovf);
        }
        g[k] = ia__acc_round(-ia__dot_sub(IA__ACC_ZERO, j + k, n, r, 1, m, &ovf), &ovf);
    }
    if (ovf) return IA_ERR_OVERFLOW;
    st = ia_chol_factor(a, n);
    return st ? st : ia_chol_solve(a, n, g, x);
}

/* Cyclic Jacobi.  Each rotation zeroes a_pq with the stable small-angle
 * root t = sign(theta) / (|theta| + sqrt(theta^2 + 1)), theta =
 * (a_qq - a_pp) / (2 a_pq), written t = sign(d) e / (|d| + sqrt(d^2 + e^2))
 * with d = a_qq - a_pp, e = 2 a_pq so it needs no division before the root
 * and cannot overflow; |t| <= 1 (rotation by at most 45 degrees), which is
 * what makes cyclic Jacobi converge (quadratically in the end).
 *
 * Fixed build: Q16.16 would lose the eigenvectors' orthogonality after a
 * few hundred rotations, so the work is done in the caller's arrays at
 * higher precision.  a is rescaled to a block format with 16 + k fraction
 * bits chosen so |A|_F < 2^29 raw (rotations preserve |A|_F, hence every
 * entry, and d, e < 2^31); the eigenvectors accumulate in Q2.30 inside
 * evecs; c, s and t are Q2.30; every update is one 64-bit two-term sum
 * rounded once.  Entries and eigenvectors are rounded back to Q16.16 at
 * the end. */
#define IA__JACOBI_SWEEPS 50

ia_status ia_sym_eigen(ia_fix *a, int n, ia_fix *evals, ia_fix *evecs, int max_sweeps)
{
    int i, p, q, r, sweep, converged = 0, ovf = 0;
    ia_status st = ia__dense_args(a, n);
    if (st) return st;
    if (!evals || !evecs || max_sweeps < 0) return IA_ERR_ARG;
    if (max_sweeps == 0) max_sweeps = IA__JACOBI_SWEEPS;
    /* Only the lower triangle is trusted: mirror it, so A stays exactly
     * symmetric through the rotations (both halves get the same values). */
    for (p = 0; p < n; p++)
        for (q = p + 1; q < n; q++) a[(size_t)p * n + q] = a[(size_t)q * n + p];
#ifdef INVANIM_FLOAT
    {
        double fro = 0, thr;
        for (i = 0; i < n * n; i++) fro += (double)a[i] * (double)a[i];
        /* Off-diagonal entries below float resolution of |A|_F move no
         * eigenvalue by more than rounding would. */
        thr = sqrt(fro) * (1.0 / 16777216.0);
        for (i = 0; i < n * n; i++) evecs[i] = (i % (n + 1)) == 0 ? 1.0f : 0.0f;
        for (sweep = 0; sweep <= max_sweeps; sweep++) {
            double off = 0;
            for (p = 0; p < n; p++)
                for (q = p + 1; q < n; q++) off = IA__MAX(off, fabs((double)a[(size_t)p * n + q]));
            if (off <= thr) { converged = 1; break; }
            if (sweep == max_sweeps) break;
            for (p = 0; p < n - 1; p++) {
                for (q = p + 1; q < n; q++) {
                    double apq = a[(size_t)p * n + q], d, e, t, c, s;
                    if (apq == 0) continue;
                    d = (double)a[(size_t)q * n + q] - a[(size_t)p * n + p];
                    e = 2.0 * apq;
                    t = e / (fabs(d) + sqrt(d * d + e * e));
                    if (d < 0) t = -t;
                    c = 1.0 / sqrt(1.0 + t * t);
                    s = t * c;
                    a[(size_t)p * n + p] = (float)(a[(size_t)p * n + p] - t * apq);
                    a[(size_t)q * n + q] = (float)(a[(size_t)q * n + q] + t * apq);
                    a[(size_t)p * n + q] = a[(size_t)q * n + p] = 0;
                    for (r = 0; r < n; r++) {
                        double vp = evecs[(size_t)r * n + p], vq = evecs[(size_t)r * n + q];
                        evecs[(size_t)r * n + p] = (float)(c * vp - s * vq);
                        evecs[(size_t)r * n + q] = (float)(s * vp + c * vq);
                        if (r == p || r == q) continue;
                        vp = a[(size_t)r * n + p];
                        vq = a[(size_t)r * n + q];
                        a[(size_t)r * n + p] = a[(size_t)p * n + r] = (float)(c * vp - s * vq);
                        a[(size_t)r * n + q] = a[(size_t)q * n + r] = (float)(s * vp + c * vq);
                    }
                }
            }
        }
        for (i = 0; i < n; i++) evals[i] = a[(size_t)i * n + i];
    }
#else
    {
        const int64_t one30 = (int64_t)1 << 30;
        uint32_t amax = 0;
        uint64_t sum = 0, fro;
        int32_t thr;
        int sh, k;
        for (i = 0; i < n * n; i++) {
            uint32_t v = a[i] < 0 ? (uint32_t)0 - (uint32_t)a[i] : (uint32_t)a[i];
            amax = IA__MAX(amax, v);
        }
        /* |A|_F upper bound: squares of values < 2^25 summed over <= 2^13.2
         * entries fit 64 bits; truncating each adds at most n to the root. */
        sh = IA__MAX(0, ia__bits64(amax) - 25);
        for (i = 0; i < n * n; i++) {
            uint64_t v = (uint64_t)(a[i] < 0 ? (uint32_t)0 - (uint32_t)a[i] : (uint32_t)a[i]) >> sh;
            sum += v * v;
        }
        fro = ((uint64_t)ia__isqrt64(sum) + 1 + (uint64_t)n) << sh;
        k = 29 - ia__bits64(fro);
        for (i = 0; i < n * n; i++)
            a[i] = k >= 0 ? (int32_t)((int64_t)a[i] * ((int64_t)1 << k)) : (int32_t)ia__rshift_round(a[i], -k);
        for (i = 0; i < n * n; i++) evecs[i] = (i % (n + 1)) == 0 ? (int32_t)one30 : 0;
        /* Converged when every off-diagonal entry is below 1/16 of a Q16.16
         * ulp (it moves eigenvalues by far less), but never asking for less
         * than 8 raw units: one rotation's rounding leaves about one. */
        thr = k >= 7 ? (int32_t)1 << (k - 4) : 8;
        for (sweep = 0; sweep <= max_sweeps; sweep++) {
            int32_t off = 0;
            for (p = 0; p < n; p++)
                for (q = p + 1; q < n; q++) off = IA__MAX(off, IA__ABS(a[(size_t)p * n + q]));
            if (off <= thr) { converged = 1; break; }
            if (sweep == max_sweeps) break;
            for (p = 0; p < n - 1; p++) {
                for (q = p + 1; q < n; q++) {
                    int32_t apq = a[(size_t)p * n + q], c, s;
                    int64_t d, e, t, tapq;
                    uint64_t ud, ue, den, h;
                    if (apq == 0) continue;
                    d = (int64_t)a[(size_t)q * n + q] - a[(size_t)p * n + p];
                    e = 2 * (int64_t)apq;
                    ud = (uint64_t)(d < 0 ? -d : d);
                    ue = (uint64_t)(e < 0 ? -e : e);
                    den = ud + ia__isqrt64(ud * ud + ue * ue); /* >= |e| > 0 */
                    t = (int64_t)(((ue << 30) + den / 2) / den);     /* Q2.30, <= 1 */
                    if ((e < 0) != (d < 0)) t = -t;
                    a[(size_t)p * n + q] = a[(size_t)q * n + p] = 0;
                    if (t == 0) continue; /* a_pq^2 / d is below resolution */
                    /* c = 1 / sqrt(1 + t^2), s = t c, both Q2.30. */
                    h = ia__isqrt64(((uint64_t)1 << 60) + (uint64_t)(t * t));
                    c = (int32_t)((((uint64_t)1 << 60) + h / 2) / h);
                    s = (int32_t)ia__rshift_round(t * c, 30);
                    tapq = ia__rshift_round(t * apq, 30);
                    a[(size_t)p * n + p] = (int32_t)(a[(size_t)p * n + p] - tapq);
                    a[(size_t)q * n + q] = (int32_t)(a[(size_t)q * n + q] + tapq);
                    for (r = 0; r < n; r++) {
                        int64_t vp = evecs[(size_t)r * n + p], vq = evecs[(size_t)r * n + q];
                        evecs[(size_t)r * n + p] = (int32_t)ia__rshift_round(c * vp - s * vq, 30);
                        evecs[(size_t)r * n + q] = (int32_t)ia__rshift_round(s * vp + c * vq, 30);
                        if (r == p || r == q) continue;
                        vp = a[(size_t)r * n + p];
                        vq = a[(size_t)r * n + q];
                        a[(size_t)r * n + p] = a[(size_t)p * n + r] =
                            (int32_t)ia__rshift_round(c * vp - s * vq, 30);
                        a[(size_t)r * n + q] = a[(size_t)q * n + r] =
                            (int32_t)ia__rshift_round(s * vp + c * vq, 30);
                    }
                }
            }
        }
        /* Back to Q16.16: eigenvalues from the block format, vectors from
         * Q2.30 (after sorting, so the order is decided at full precision). */
        for (i = 0; i < n; i++) {
            int64_t v = a[(size_t)i * n + i];
            if (k > 0) v = ia__rshift_round(v, k);
            else if (k < 0) v *= (int64_t)1 << -k;
            if (v >= INT32_MAX || v <= -INT32_MAX) ovf = 1;
            evals[i] = ia__sat32(v);
        }
    }
#endif
    /* Selection sort, decreasing, moving eigenvector columns along. */
    for (i = 0; i < n - 1; i++) {
        int best = i;
        for (p = i + 1; p < n; p++)
            if (evals[p] > evals[best]) best = p;
        if (best != i) {
            ia_fix tmp = evals[i];
            evals[i] = evals[best];
            evals[best] = tmp;
            for (r = 0; r < n; r++) {
                tmp = evecs[(size_t)r * n + i];
                evecs[(size_t)r * n + i] = evecs[(size_t)r * n + best];
                evecs[(size_t)r * n + best] = tmp;
            }
        }
    }
#ifndef INVANIM_FLOAT
    for (i = 0; i < n * n; i++) evecs[i] = (ia_fix)ia__rshift_round(evecs[i], 14);
#endif
    if (ovf) return IA_ERR_OVERFLOW;
    return converged ? IA_OK : IA_ERR_NOCONV;
}
/* ========================================================================
 * 6. Images: Gaussian pyramid, Scharr derivatives, bilinear sampling
 *
 * The pyramid is Burt and Adelson's: each level is the 5x5 binomial low-pass
 * ([1 4 6 4 1] / 16 in each direction) of the one below, subsampled by two,
 * exactly as OpenCV's pyrDown (integer, rounded once, borders by
 * reflect-101).  Levels are stored with a reflected border wide enough for a
 * whole LK window plus the bilinear neighbour, so the tracker's inner loops
 * never test bounds, and also as int16 samples times 64, so those loops run
 * on 16-bit vector lanes without widening bytes.  Derivatives are OpenCV's
 * Scharr pair (3 10 3 smoothing across, central difference along), kept
 * unnormalised in int16.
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
 * Sub-pixel positions: the integer part and the fraction in Q0.15 (exact in
 * the fixed build, where the position is Q16.16; rounded in the float one).
 * ---------------------------------------------------------------------- */
typedef struct ia__bilin {
    int ix, iy;     /* floor of the position */
    int16_t ax, ay; /* fractional parts, Q0.15 */
} ia__bilin;

static void ia__bilin_make(ia__bilin *b, ia_fix x, ia_fix y)
{
#ifdef INVANIM_FLOAT
    float fx = floorf(x), fy = floorf(y);
    b->ix = (int)fx;
    b->iy = (int)fy;
    b->ax = (int16_t)IA__MIN(32767, (int)lrintf((x - fx) * 32768.f));
    b->ay = (int16_t)IA__MIN(32767, (int)lrintf((y - fy) * 32768.f));
#else
    b->ix = (int)(x >> 16); /* arithmetic shift: floor */
    b->iy = (int)(y >> 16);
    b->ax = (int16_t)((x & 0xFFFF) >> 1);
    b->ay = (int16_t)((y & 0xFFFF) >> 1);
#endif
}

ia_fix ia_image_sample(const ia_image *img, ia_fix x, ia_fix y)
{
    ia__bilin b;
    int x0, x1, y0, y1, v, w00, w01, w10, w11;
    const uint8_t *r0, *r1;
    ia__bilin_make(&b, x, y);
    /* Weights (1-a)(1-c) ... in Q0.14, summing to 2^14 exactly. */
    w00 = (int)(((int32_t)(32768 - b.ax) * (32768 - b.ay) + (1 << 15)) >> 16);
    w01 = (int)(((int32_t)b.ax * (32768 - b.ay) + (1 << 15)) >> 16);
    w10 = (int)(((int32_t)(32768 - b.ax) * b.ay + (1 << 15)) >> 16);
    w11 = (1 << 14) - w00 - w01 - w10;
    x0 = IA__MIN(IA__MAX(b.ix, 0), img->width - 1);
    x1 = IA__MIN(IA__MAX(b.ix + 1, 0), img->width - 1);
    y0 = IA__MIN(IA__MAX(b.iy, 0), img->height - 1);
    y1 = IA__MIN(IA__MAX(b.iy + 1, 0), img->height - 1);
    r0 = img->data + (ptrdiff_t)y0 * img->stride;
    r1 = img->data + (ptrdiff_t)y1 * img->stride;
    v = r0[x0] * w00 + r0[x1] * w01 + r1[x0] * w10 + r1[x1] * w11; /* <= 255 * 2^14 */
#ifdef INVANIM_FLOAT
    return (ia_fix)v / (1 << 14);
#else
    return (ia_fix)(v << 2); /* exact: 14 fractional bits into 16 */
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
 * level, doubled, starts the next.  Beyond OpenCV: the two finest levels
 * weight the window towards its centre (see IA_LK_UNIFORM in invanim.h).
 *
 * Every row of a 0 <= x < pitch loop below is padded to a multiple of 8
 * samples (zero gradients in the padding), so the compiler vectorises it on
 * 16-bit lanes with no scalar tail; the padding never reaches G or b.
 *
 * Integer inner loops and their worst-case bound (windows up to 31x31):
 *   I window    i = bilinear(I) * 2^6      |i|  <= 255 * 64   = 16320
 *   gradients   bilinear(Scharr)           |Ix| <= 16 * 255   = 4080
 *   mismatch    d = bilinear(J) * 2^6 - i  |d|  <= 16320
 *   the bilinear steps stay within int16 (see ia__mulhi below)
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
    p->win = IA__MIN(21, INVANIM_LK_MAX_WIN);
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

/* IA_BODY_FRAGMENT (issue 3, in progress): skeleton, BVH, forward kinematics. */
#include "wip/ia_body.inc"
/* IA_CAMERA_FRAGMENT (issue 3, in progress): cameras and the pose Jacobian. */
#include "wip/ia_camera.inc"
/* IA_RENDER_FRAGMENT (issue 3, in progress): body shape and rendering. */
#include "wip/ia_render.h"
#include "wip/ia_render.inc"
/* IA_FIT_FRAGMENT (issue 3, in progress): keyframe fitting from 2-D joints. */
#include "wip/ia_fit.h"
#include "wip/ia_fit.inc"
