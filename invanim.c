/*
 * invanim.c - the whole invanim core.
 *
 * Freestanding C99: includes only <stdint.h>, <stddef.h> and <string.h>
 * (memcpy/memset/memcmp; the compiler may turn a counting loop into strlen).  No heap, no stdio, no libm, no OS call.  The fixed build
 * (default) uses no floating point at all; -DINVANIM_FLOAT builds the same
 * algorithms on float (and libm's float functions), the oracle the tests
 * compare the fixed build against.
 *
 * Sections (in brackets what of Yamamoto's "inverse animation", IPSJ
 * Journal 2006, each implements; "support": not in the paper, what the
 * rest stands on):
 *   1. private helpers (wide multiply, integer square root, saturation)
 *      [support]
 *   2. status strings [support]
 *   3. Q16.16 scalars: saturating arithmetic, sqrt, trigonometry, exp/log
 *      [support]
 *   4. 3-D linear algebra: vec3, mat3, rotations, Euler angles, exp/log map
 *      [support: the exp map of eq. (2)]
 *   5. dense linear algebra: Cholesky, LDL^T, damped least squares, Jacobi
 *      [support: the solves of chapter 3 and the KL expansion of 4.1]
 *   6. images: Gaussian pyramid, Scharr derivatives, bilinear sampling
 *      [support: chapter 3's image measurements]
 *   7. sparse pyramidal Lucas-Kanade [the optical flow of chapter 3 and
 *      Fig. 3]
 *   8. body model: skeleton, BVH, forward kinematics [eq. (1) and (2)]
 *   9. cameras: pinhole projection and the pose Jacobian [chapter 3's
 *      projection of the model]
 *  10. rendering: capsules, z-buffer, texture, stick figure [chapter 3's
 *      model surface; Fig. 4's overlay]
 *  11. keyframe fitting from 2-D joints [chapter 3's keyframes, fitted by
 *      hand in the paper]
 *  12. pose interpolation and drift correction [chapter 3; Fig. 3]
 *  13. motion capture from video: model-based tracking between keyframes
 *      [chapter 3, eq. (2); Fig. 4]
 *  14. probabilities, PCFGs, Earley-Stolcke parsing over lattices, alarms
 *      [chapter 4.2; Tables 1 and 2]
 *  15. motion primitives: pose features, segmentation, likelihoods
 *      [chapter 4.1, the lattices of 4.2]
 *  16. the eigenplane: pose vectors, KL expansion, trajectories
 *      [chapter 4.1; Fig. 7]
 *  17. watching video: flow descriptors and action spotting [chapter 4.1
 *      on a camera]
 *  18. lean sparse LK for small boards [section 7 in less memory]
 *  19. the motion database: eigenspace recovery, partial matching, priors [chapter 5.1;
 *      eqs. 4-8; Fig. 8]
 *  20. sound: power, onsets, tempo, and the sound-action model (eq. 10)
 *      [chapter 5.3]
 *  21. virtual cinematography: shot scripts, camera solving, assessment
 *      [chapter 5.2; Fig. 9]
 *  22. priors from the motion database for fitting and tracking
 *      [chapter 5.1's database applied to chapter 3's measuring]
 *  23. feet on the ground: contacts, planted feet, leg IK [chapter 5.1's
 *      scene constraint on recovered legs]
 *  24. heading restarts for the keyframe fit [chapter 3's keyframes]
 *  25. size tolerance for flow models: shape scored, size judged as a
 *      ratio [chapter 4.1 on performers of other sizes of motion]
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
 * Support, not from the paper.  Everything here is integer-only and used
 * by both builds.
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
 *
 * Support, not from the paper.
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
 * Support, not from the paper: the number type every other section
 * computes in.  Q16.16 with saturation to [-IA_FIX_MAX, IA_FIX_MAX] (libfixmath's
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
 * Support for the paper's eq. (1) and (2): the rigid transforms that chain
 * a part's frame to its parent's, and the exponential map of a rotation
 * increment in a part's moving frame.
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
#ifndef INVANIM_FLOAT
    /* v's entries below 2^29 (every point within 8192 units): each product
     * is below 2^60 and each row's sum below 2^62, so the plain sums round
     * exactly as ia__dot3's (the same values, without its sign split). */
    if (v.x < (1 << 29) && v.x > -(1 << 29) && v.y < (1 << 29) && v.y > -(1 << 29) && v.z < (1 << 29) &&
        v.z > -(1 << 29))
        return ia_vec3_make(
            ia__sat32(ia__rshift_round((int64_t)m[0][0] * v.x + (int64_t)m[0][1] * v.y + (int64_t)m[0][2] * v.z, sh)),
            ia__sat32(ia__rshift_round((int64_t)m[1][0] * v.x + (int64_t)m[1][1] * v.y + (int64_t)m[1][2] * v.z, sh)),
            ia__sat32(ia__rshift_round((int64_t)m[2][0] * v.x + (int64_t)m[2][1] * v.y + (int64_t)m[2][2] * v.z, sh)));
#endif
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
#ifndef INVANIM_FLOAT
/* R = cos t I + sin t [n]x + (1 - cos t) n n^T: n a Q30 unit axis, th the
 * angle in Q32 radians. */
static void ia__rot3_axis_angle(ia_rot3 *r, const ia_unit n[3], int64_t th)
{
    ia_unit s, c;
    int64_t omc, acc;
    int a, b;
    ia__sincos_phase(ia__phase_rad(th), &s, &c);
    omc = IA_UNIT_ONE - (int64_t)c;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            acc = omc * ia__rshift_round((int64_t)n[a] * n[b], 30);
            if (a == b) acc += (int64_t)c * IA_UNIT_ONE;
            else acc += (b == (a + 1) % 3 ? -(int64_t)s : (int64_t)s) * n[3 - a - b];
            r->m[a][b] = ia__sat32(ia__rshift_round(acc, 30));
        }
}
#endif

/* R = cos t I + sin t [n]x + (1 - cos t) n n^T with t = |w|, n = w / t. */
void ia_rot3_from_rotvec(ia_rot3 *r, ia_vec3 w)
{
    ia_unit n[3];
    int a, b;
#ifndef INVANIM_FLOAT
    int64_t v[3], th;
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
    ia__rot3_axis_angle(r, n, th);
#else
    float th = sqrtf(w.x * w.x + w.y * w.y + w.z * w.z), omc, s, c;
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
 * Support: the damped least-squares solves of chapter 3's fitting and
 * tracking, and the symmetric eigenproblem of chapter 4.1's KL expansion.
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

/* acc - sum a_i b_i over unit strides when no partial sum can pass the
 * 64-bit range (the caller has bounded every term): no overflow test, so
 * the loop has no branch to keep it from vectorising. */
static ia__acc ia__dot_sub_bounded(ia__acc acc, const ia_fix *a, const ia_fix *b, int n)
{
    int i;
    for (i = 0; i < n; i++) acc -= ia__prod(a[i], b[i]);
    return acc;
}

ia_status ia_chol_factor(ia_fix *a, int n)
{
    int16_t lo[INVANIM_MAX_DOF];
    int j, k, ovf = 0, bounded = 1;
    ia_status st = ia__dense_args(a, n);
    if (st) return st;
#ifndef INVANIM_FLOAT
    /* Entries below 2^26 raw (1024.0) bound every factor entry of a
     * positive definite matrix by the square root of its row's diagonal
     * (|l_jk| <= sqrt(a_jj) < 2^21); any entry found past 2^26 switches
     * back to the checked sums.  Below that no sum of up to
     * INVANIM_MAX_DOF products passes 2^59, so the dot products need no
     * overflow test (the tracker's and fitter's scaled systems, diagonal
     * 256, qualify). */
    for (j = 0; j < n && bounded; j++)
        for (k = 0; k <= j; k++)
            if (a[(size_t)j * n + k] >= (1 << 26) || a[(size_t)j * n + k] <= -(1 << 26)) { bounded = 0; break; }
#endif
    for (j = 0; j < n; j++) {
        ia_fix *lj = a + (size_t)j * n;
        ia__acc s, ajj;
        int i0;
        /* Row j's envelope: its first nonzero lo[j].  L's row j is zero
         * before it too (l_jk = (0 - sum of l_ki l_ji, each l_ji already 0)
         * / l_kk), so every product skipped below is an exact zero: the
         * same factor as the dense loops, and a matrix ordered so its rows
         * start late (the tracker's, its tree's leaves first) costs far
         * less. */
        for (lo[j] = 0; lo[j] < j && lj[lo[j]] == 0; lo[j]++) {}
        /* l_jk = (a_jk - sum_{i<k} l_ki l_ji) / l_kk; rows < j of L are done
         * and a_jk is read just before l_jk replaces it. */
        for (k = lo[j]; k < j; k++) {
            ia__acc v;
            i0 = IA__MAX(lo[j], lo[k]);
            v = bounded ? ia__dot_sub_bounded(ia__acc_of(lj[k]), a + (size_t)k * n + i0, lj + i0, k - i0)
                        : ia__dot_sub(ia__acc_of(lj[k]), a + (size_t)k * n + i0, 1, lj + i0, 1, k - i0, &ovf);
            lj[k] = ia__acc_div(v, a[(size_t)k * n + k], &ovf);
            /* Past the definite bound: not positive definite; the checked
             * sums take over (they report what the matrix is). */
            if (lj[k] >= (1 << 26) || lj[k] <= -(1 << 26)) bounded = 0;
        }
        ajj = ia__acc_of(lj[j]);
        s = ia__dot_sub(ajj, lj + lo[j], 1, lj + lo[j], 1, j - lo[j], &ovf);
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
 * Support: the image measurements of chapter 3 (optical flow and the
 * brightness constancy of model-based tracking).  The pyramid is Burt and Adelson's: each level is the 5x5 binomial low-pass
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
 * The optical flow of the paper's chapter 3 (Fig. 3: a textured image
 * followed by accumulated flow, whose drift section 12 corrects), also the
 * motion descriptors of section 17.  Bouguet's pyramidal implementation of the Lucas-Kanade feature tracker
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

/* Weighted gradients (|w g| <= |g|) replace the plain ones of one window
 * row: b and G both use them, so the iterations cost nothing more.  A pass
 * of its own keeps the interpolation pass within the registers; the local
 * copy of the weights keeps the vectoriser's alias checks few.  The row's
 * weighted sums go to r11, r12, r22. */
static void ia__lk_weight_row(int16_t *restrict wx, int16_t *restrict wy, const int16_t *w, int pitch,
                              int32_t *r11, int32_t *r12, int32_t *r22)
{
    int16_t wrow[IA__LK_PITCH_MAX];
    int32_t s11 = 0, s12 = 0, s22 = 0;
    int x;
    memcpy(wrow, w, sizeof(int16_t) * (size_t)pitch);
    for (x = 0; x < pitch; x++) {
        int16_t vx = wx[x], vy = wy[x];
        int16_t ux = ia__mulhi((int16_t)(vx * 2), wrow[x]), uy = ia__mulhi((int16_t)(vy * 2), wrow[x]);
        wx[x] = ux;
        wy[x] = uy;
        s11 += vx * ux;
        s12 += vx * uy;
        s22 += vy * uy;
    }
    *r11 = s11;
    *r12 = s12;
    *r22 = s22;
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
            if (wr) ia__lk_weight_row(wx, wy, wr + y * pitch, pitch, &r11, &r12, &r22);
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
        if (wr) ia__lk_weight_row(wx, wy, wr + y * pitch, pitch, &r11, &r12, &r22);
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

#ifdef INVANIM_FLOAT
typedef double ia__lk_eps2_t;
#else
typedef int64_t ia__lk_eps2_t; /* Q32.32 */
#endif

/* The parameters both trackers (ia_lk_track, ia_lk_track_u8) accept. */
static int ia__lk_params_ok(const ia_lk_params *p)
{
    return p->win >= 3 && p->win <= INVANIM_LK_MAX_WIN && (p->win & 1) && p->max_level >= 0 &&
           p->max_level < INVANIM_MAX_LEVELS && p->max_iters >= 1 && p->eps >= 0;
}

/* What both trackers derive from the parameters: the window weights wr
 * unless IA_LK_UNIFORM (returns 1 then), the window's half side and eps^2.
 * Weights: separable parabolic (Epanechnikov) 1 - u^2, u the distance from
 * the centre over (win + 1) / 2, exact in Q0.15.  They favour the pixels
 * nearest the point, so windows straddling a motion boundary or a change of
 * flow are less biased than with OpenCV's uniform window. */
static int ia__lk_setup(const ia_lk_params *p, int16_t *wr, ia_fix *half, ia__lk_eps2_t *eps2)
{
    const int win = p->win, uniform = (p->flags & IA_LK_UNIFORM) != 0;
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
    *half = (ia_fix)(win - 1) * 0.5f;
    *eps2 = (double)p->eps * (double)p->eps;
#else
    *half = (ia_fix)((win - 1) << 15);
    *eps2 = (int64_t)p->eps * p->eps;
#endif
    return uniform;
}

/* The error both trackers report: the window's mean |d| in gray levels,
 * sad / (2^IBITS win^2). */
static ia_fix ia__lk_err_of(int64_t sad, int win)
{
#ifdef INVANIM_FLOAT
    return (ia_fix)((double)sad / (double)((1 << IA__LK_IBITS) * win * win));
#else
    return ia__div64_q16(sad, (int64_t)(1 << IA__LK_IBITS) * win * win);
#endif
}

/* What every point of one ia_lk_track call shares. */
typedef struct ia__lk_ctx {
    const ia_pyramid *prev, *next;
    const ia_lk_params *p;
    int levels, win;
    ia_fix half;
    ia__lk_eps2_t eps2;
} ia__lk_ctx;

/* The estimate's window top-left as level l starts: at the coarsest level
 * the guess (IA_LK_USE_INITIAL) or the point itself, below it the coarser
 * level's estimate carried down, (n + half) * 2 - half.  Shared by
 * ia__lk_point and the lean tracker's ia__lk8_point. */
static void ia__lk_level_start(int l, int levels, unsigned flags, ia_point guess, ia_fix px, ia_fix py,
                               ia_fix half, ia_fix *nx, ia_fix *ny)
{
    if (l == levels - 1) {
        if (flags & IA_LK_USE_INITIAL) {
            *nx = ia_fix_sub(ia__fix_scale_pow2(guess.x, -l), half);
            *ny = ia_fix_sub(ia__fix_scale_pow2(guess.y, -l), half);
        } else {
            *nx = px;
            *ny = py;
        }
    } else {
        *nx = ia_fix_sub(ia__fix_scale_pow2(ia_fix_add(*nx, half), 1), half);
        *ny = ia_fix_sub(ia__fix_scale_pow2(ia_fix_add(*ny, half), 1), half);
    }
}

/* One iteration's step (dx, dy) applied to the estimate; 1 when the level
 * is done: the step is below eps (above level 0, whose estimate only
 * starts the finer level, 4 eps is precise enough: 16 eps^2), or it undoes
 * the one before (oscillating around the optimum: OpenCV's test; settle
 * halfway).  (pdx, pdy) is the step before, updated. */
static int ia__lk_advance(ia_fix *nx, ia_fix *ny, ia_fix dx, ia_fix dy, ia_fix *pdx, ia_fix *pdy, int j, int l,
                          ia__lk_eps2_t eps2)
{
    static const ia_fix half_osc = IA_FIX(0.01);
    *nx = ia_fix_add(*nx, dx);
    *ny = ia_fix_add(*ny, dy);
#ifdef INVANIM_FLOAT
    if ((double)dx * dx + (double)dy * dy <= (l ? 16 * eps2 : eps2)) return 1;
#else
    if ((int64_t)dx * dx + (int64_t)dy * dy <= (l ? 16 * eps2 : eps2)) return 1;
#endif
    if (j > 0 && ia__fix_abs(ia_fix_add(dx, *pdx)) < half_osc && ia__fix_abs(ia_fix_add(dy, *pdy)) < half_osc) {
        *nx = ia_fix_sub(*nx, ia__fix_scale_pow2(dx, -1));
        *ny = ia_fix_sub(*ny, ia__fix_scale_pow2(dy, -1));
        return 1;
    }
    *pdx = dx;
    *pdy = dy;
    return 0;
}

/* The tracked point from the level-0 window top-left (nx, ny): out its
 * centre, top the top-left; still tracked (ok) only when the centre lies in
 * the image, whose pixels (centres at integers) cover [-0.5, w - 0.5) x
 * [-0.5, h - 0.5) (OpenCV would return points up to a window outside it as
 * tracked). */
static int ia__lk_finish(const ia_image *im0, ia_fix nx, ia_fix ny, ia_fix half, int ok, ia_point *out,
                         ia_point *top)
{
    out->x = ia_fix_add(nx, half);
    out->y = ia_fix_add(ny, half);
    if (ok) {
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

/* Track one point through the levels, coarse to fine, with the window
 * weights wr at the two finest levels (NULL: uniform).  Returns 1 when
 * tracked; wd then holds the level-0 window and *top the final window
 * top-left (for the error). */
static int ia__lk_point(const ia__lk_ctx *c, ia_point p0, ia_point guess, const int16_t *wr,
                        ia__lk_win *wd, ia_point *out, ia_point *top)
{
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
        ia__lk_level_start(l, c->levels, c->p->flags, guess, px, py, c->half, &nx, &ny);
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
            if (ia__lk_advance(&nx, &ny, dx, dy, &pdx, &pdy, j, l, c->eps2)) break;
        }
        if (!ok) break;
    }
    return ia__lk_finish(&c->next->img[0], nx, ny, c->half, ok, out, top);
}

ia_status ia_lk_track(const ia_pyramid *prev, const ia_pyramid *next, const ia_point *prev_pts,
                      ia_point *next_pts, uint8_t *status, ia_fix *err, int n,
                      const ia_lk_params *p)
{
    ia__lk_ctx c;
    ia__lk_win wd;
    int16_t wr[IA__LK_WIN_MAX * IA__LK_PITCH_MAX];
    int levels, i, l, win, uniform;
    if (!prev || !next || !p || (n > 0 && (!prev_pts || !next_pts || !status)) || n < 0)
        return IA_ERR_ARG;
    if (!ia__lk_params_ok(p)) return IA_ERR_ARG;
    win = p->win;
    if (prev->border < IA_PYR_BORDER(win) || next->border < IA_PYR_BORDER(win)) return IA_ERR_ARG;
    levels = IA__MIN(IA__MIN(prev->levels, next->levels), p->max_level + 1);
    if (levels < 1) return IA_ERR_ARG;
    for (l = 0; l < levels; l++) {
        if (!prev->ix[l] || !prev->iy[l]) return IA_ERR_ARG;
        if (prev->img[l].width != next->img[l].width || prev->img[l].height != next->img[l].height)
            return IA_ERR_ARG;
    }
    uniform = ia__lk_setup(p, wr, &c.half, &c.eps2); /* IA_LK_UNIFORM: OpenCV's window */
    c.prev = prev;
    c.next = next;
    c.p = p;
    c.levels = levels;
    c.win = win;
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
            err[i] = ia__lk_err_of(sad, win);
        } else if (err) {
            err[i] = 0;
        }
        status[i] = (uint8_t)ok;
    }
    return IA_OK;
}

/* ========================================================================
 * 8. Body model: skeleton, BVH, forward kinematics
 *
 * The paper's eq. (1): a part's pose is a rigid transform relative to its
 * parent, T_j = (t_j, R_j), and the world transform of part j is the
 * product along its chain, W_j = W_parent(j) T_j.  Eq. (2): motion is an
 * increment in the part's own moving frame, R_j <- R_j exp([w]x), so the
 * fitter and the tracker never parameterise by Euler angles and never meet
 * gimbal lock; Euler angles exist only at the BVH boundary, extracted in the
 * file's channel order and kept continuous with the previous frame.
 *
 * BVH: the reader works on a memory buffer.  Keywords are case-insensitive,
 * lines end in LF or CRLF, words are separated by spaces or tabs, a JOINT's
 * name is the rest of its line (spaces allowed).  A joint has 0..6 distinct
 * channels in any order.  Position channels replace the OFFSET component
 * they name (Blender's and MotionBuilder's reading; the Bandai Namco files
 * carry 6 channels on every joint).  A joint with fewer than three rotation
 * channels gets the missing axes appended to its order in X, Y, Z order
 * ("Zrotation Yrotation" is ZYX, "Yrotation" is YXZ) with angle 0; writing
 * its channels back drops them.  Numbers are decimal with optional sign,
 * fraction and exponent, converted with integer arithmetic only: exact
 * round-to-nearest into Q16.16 from up to 18 significant digits (later
 * digits are dropped).  Output uses 6 decimals, which reads back to the
 * same Q16.16 value (6 decimals are within 0.04 ulp of it).
 * ====================================================================== */

/* ---- text helpers: a bounded string builder (snprintf-like) ---- */
typedef struct ia__sb {
    char *buf;
    size_t cap, n; /* n counts every byte wanted, even past cap */
} ia__sb;

static void ia__sb_putc(ia__sb *b, char c)
{
    if (b->n + 1 < b->cap) b->buf[b->n] = c;
    b->n++;
}
static void ia__sb_puts(ia__sb *b, const char *s)
{
    while (*s) ia__sb_putc(b, *s++);
}
static void ia__sb_putn(ia__sb *b, const char *s, size_t n)
{
    size_t i;
    for (i = 0; i < n && s[i]; i++) ia__sb_putc(b, s[i]);
}
static void ia__sb_u64(ia__sb *b, uint64_t v, int mindigits)
{
    char d[24];
    int n = 0;
    do {
        d[n++] = (char)('0' + (int)(v % 10));
        v /= 10;
    } while (v || n < mindigits);
    while (n) ia__sb_putc(b, d[--n]);
}
static void ia__sb_int(ia__sb *b, int64_t v)
{
    if (v < 0) {
        ia__sb_putc(b, '-');
        ia__sb_u64(b, (uint64_t)0 - (uint64_t)v, 1);
    } else {
        ia__sb_u64(b, (uint64_t)v, 1);
    }
}
/* NUL-terminate (within cap) and return the length wanted. */
static size_t ia__sb_end(ia__sb *b)
{
    if (b->cap) b->buf[b->n < b->cap ? b->n : b->cap - 1] = 0;
    return b->n;
}

/* A number with 6 decimals, rounded to nearest. */
static void ia__sb_fix(ia__sb *b, ia_fix v)
{
    uint64_t ip, micro;
#ifdef INVANIM_FLOAT
    double d = (double)v, a = d < 0 ? -d : d;
    uint64_t u;
    if (!(a < 9.0e12)) a = 9.0e12; /* past any BVH value; NaN too */
    u = (uint64_t)(a * 1e6 + 0.5);
    ip = u / 1000000u;
    micro = u % 1000000u;
    if (d < 0 && u) ia__sb_putc(b, '-');
#else
    uint64_t a = v < 0 ? (uint64_t)0 - (uint64_t)(int64_t)v : (uint64_t)v;
    ip = a >> 16;
    micro = ((a & 0xFFFFu) * 1000000u + 0x8000u) >> 16;
    if (micro >= 1000000u) { ip++; micro -= 1000000u; }
    if (v < 0) ia__sb_putc(b, '-');
#endif
    ia__sb_u64(b, ip, 1);
    ia__sb_putc(b, '.');
    ia__sb_u64(b, micro, 6);
}

/* An error message into msg: m1, then word (quoted, cut after maxw bytes
 * with "..."; none when NULL), then m2 (may be NULL). */
static void ia__errmsg(char *msg, size_t cap, const char *m1, const char *word, size_t wl, size_t maxw,
                       const char *m2)
{
    ia__sb b;
    b.buf = msg; b.cap = cap; b.n = 0;
    ia__sb_puts(&b, m1);
    if (word) {
        ia__sb_putc(&b, '\'');
        ia__sb_putn(&b, word, wl > maxw ? maxw : wl);
        if (wl > maxw) ia__sb_puts(&b, "...");
        ia__sb_putc(&b, '\'');
    }
    if (m2) ia__sb_puts(&b, m2);
    ia__sb_end(&b);
}

/* Error report: the line and a message (err may be NULL). */
static ia_status ia__bvh_fail(ia_bvh_error *err, int line, ia_status st, const char *m1,
                              const char *word, size_t wl, const char *m2)
{
    if (!err) return st;
    err->line = line;
    ia__errmsg(err->msg, sizeof err->msg, m1, word, wl, 32, m2);
    return st;
}

static size_t ia__strlen(const char *s)
{
    size_t n = 0;
    while (s[n]) n++;
    return n;
}

static int ia__is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
static int ia__is_space(char c) { return ia__is_blank(c) || c == '\n'; }
static char ia__lower(char c) { return c >= 'A' && c <= 'Z' ? (char)(c - 'A' + 'a') : c; }

/* Case-insensitive: does the word w (length wl) equal kw? */
static int ia__eqi(const char *w, size_t wl, const char *kw)
{
    size_t i;
    for (i = 0; i < wl; i++)
        if (!kw[i] || ia__lower(w[i]) != ia__lower(kw[i])) return 0;
    return kw[wl] == 0;
}

/* ---- decimal numbers ---- */
/* A decimal: value = (neg ? -1 : 1) * m * 10^e, m < 10^18. */
typedef struct ia__dec {
    int neg;
    uint64_t m;
    int32_t e;
} ia__dec;

/* Scan the whole word as a decimal; 0 when it is not one. */
static int ia__dec_scan(const char *w, size_t wl, ia__dec *d)
{
    size_t i = 0;
    int digits = 0, dot = 0;
    int32_t ex = 0;
    d->neg = 0; d->m = 0; d->e = 0;
    if (i < wl && (w[i] == '+' || w[i] == '-')) d->neg = w[i++] == '-';
    for (; i < wl; i++) {
        char c = w[i];
        if (c == '.' && !dot) { dot = 1; continue; }
        if (c < '0' || c > '9') break;
        digits++;
        if (d->m < (uint64_t)100000000000000000u) { /* keep 18 significant digits */
            d->m = d->m * 10 + (uint64_t)(c - '0');
            if (dot) d->e--;
        } else if (!dot) {
            d->e++;
        }
    }
    if (!digits) return 0;
    if (i < wl && (w[i] == 'e' || w[i] == 'E')) {
        int eneg = 0, ed = 0;
        i++;
        if (i < wl && (w[i] == '+' || w[i] == '-')) eneg = w[i++] == '-';
        for (; i < wl && w[i] >= '0' && w[i] <= '9'; i++, ed++)
            if (ex < 100000) ex = ex * 10 + (w[i] - '0');
        if (!ed) return 0;
        d->e += eneg ? -ex : ex;
    }
    if (i != wl) return 0;
    if (d->m == 0) d->e = 0;
    return 1;
}

/* round(m * 10^e * 2^fb) as a non-negative 64-bit value; 0 when it does
 * not fit below lim.  Exact: integer part by division, fraction bits by
 * long division of the remainder. */
static int ia__dec_scaled(const ia__dec *d, int fb, uint64_t lim, uint64_t *out)
{
    uint64_t m = d->m, p = 1, q, r, f = 0;
    int32_t e = d->e;
    int k;
    if (m == 0) { *out = 0; return 1; }
    if (e >= 0) {
        for (; e > 0; e--) {
            if (m > lim) return 0;
            m *= 10;
        }
        if (m > (lim >> fb)) return 0;
        *out = m << fb;
        return *out <= lim;
    }
    while (e < -18) { /* 10^-19 and beyond: shorten the mantissa */
        m /= 10;
        e++;
        if (!m) { *out = 0; return 1; }
    }
    for (k = 0; k < -e; k++) p *= 10;
    q = m / p;
    r = m % p;
    if (q > (lim >> fb)) return 0;
    for (k = 0; k <= fb; k++) { /* fb + 1 bits, the last for rounding */
        r <<= 1;
        f <<= 1;
        if (r >= p) { r -= p; f |= 1; }
    }
    f = (f + 1) >> 1;
    *out = (q << fb) + f;
    return *out <= lim;
}

/* A word as an ia_fix: IA_ERR_FORMAT when it is not a number,
 * IA_ERR_OVERFLOW when it is past the range. */
static ia_status ia__parse_fix(const char *w, size_t wl, ia_fix *out)
{
    ia__dec d;
    if (!ia__dec_scan(w, wl, &d)) return IA_ERR_FORMAT;
#ifdef INVANIM_FLOAT
    {
        double v;
        uint64_t m = d.m, p = 1;
        int32_t e = d.e;
        int k;
        if (e >= 0) {
            v = (double)m;
            for (; e > 0; e--) {
                v *= 10.0;
                if (v > 3.0e38) return IA_ERR_OVERFLOW;
            }
        } else {
            while (e < -18) { m /= 10; e++; }
            for (k = 0; k < -e; k++) p *= 10;
            v = (double)(m / p) + (double)(m % p) / (double)p;
        }
        if (v > 3.0e38) return IA_ERR_OVERFLOW;
        *out = (ia_fix)(d.neg ? -v : v);
    }
#else
    {
        uint64_t v;
        if (!ia__dec_scaled(&d, 16, (uint64_t)INT32_MAX, &v)) return IA_ERR_OVERFLOW;
        *out = d.neg ? -(ia_fix)v : (ia_fix)v;
    }
#endif
    return IA_OK;
}

/* ---- the tokenizer ---- */
typedef struct ia__cur {
    const char *t;
    size_t len, pos;
    int line;
} ia__cur;

/* Next word (maximal run of non-space), 0 at the end.  *line gets its line. */
static int ia__next_word(ia__cur *c, const char **w, size_t *wl, int *line)
{
    size_t s;
    while (c->pos < c->len && ia__is_space(c->t[c->pos])) {
        if (c->t[c->pos] == '\n') c->line++;
        c->pos++;
    }
    *line = c->line;
    if (c->pos >= c->len || c->t[c->pos] == 0) { c->pos = c->len; return 0; }
    s = c->pos;
    while (c->pos < c->len && c->t[c->pos] && !ia__is_space(c->t[c->pos])) c->pos++;
    *w = c->t + s;
    *wl = c->pos - s;
    return 1;
}

/* The rest of the current line, blanks trimmed at both ends. */
static void ia__rest_of_line(ia__cur *c, const char **w, size_t *wl)
{
    size_t s, e;
    while (c->pos < c->len && ia__is_blank(c->t[c->pos])) c->pos++;
    s = c->pos;
    while (c->pos < c->len && c->t[c->pos] && c->t[c->pos] != '\n') c->pos++;
    e = c->pos;
    while (e > s && ia__is_blank(c->t[e - 1])) e--;
    *w = c->t + s;
    *wl = e - s;
}

/* A word that must be a number. */
static ia_status ia__want_fix(ia__cur *c, ia_fix *out, ia_bvh_error *err, const char *what)
{
    const char *w;
    size_t wl;
    int line;
    ia_status st;
    if (!ia__next_word(c, &w, &wl, &line))
        return ia__bvh_fail(err, line, IA_ERR_TRUNCATED, "file ends in ", NULL, 0, what);
    st = ia__parse_fix(w, wl, out);
    if (st == IA_ERR_FORMAT) return ia__bvh_fail(err, line, st, "not a number: ", w, wl, NULL);
    if (st) return ia__bvh_fail(err, line, st, "number out of range: ", w, wl, NULL);
    return IA_OK;
}

/* A word that is a count: decimal digits only, at most lim (< 2^62).  1
 * when it is, 0 when it is not digits, -1 when the digits pass lim. */
static int ia__count_word(const char *w, size_t wl, int64_t lim, int64_t *out)
{
    size_t i;
    int64_t v = 0;
    int big = 0;
    if (wl == 0) return 0;
    for (i = 0; i < wl; i++) {
        if (w[i] < '0' || w[i] > '9') return 0;
        if (!big) v = v * 10 + (w[i] - '0');
        if (v > lim) big = 1;
    }
    if (big) return -1;
    *out = v;
    return 1;
}

/* ---- the hierarchy ---- */
static const char *const ia__chname[6] = {"Xposition", "Yposition", "Zposition",
                                          "Xrotation", "Yrotation", "Zrotation"};

/* The Euler order of a joint's rotation channels, missing axes appended in
 * X, Y, Z order. */
static ia_euler_order ia__joint_order(const ia_joint *j)
{
    int ax[3], n = 0, a, k, o;
    for (k = 0; k < j->nchannels; k++)
        if (j->channel[k] >= IA_CH_XROT) ax[n++] = j->channel[k] - IA_CH_XROT;
    for (a = 0; a < 3 && n < 3; a++) {
        for (k = 0; k < n; k++)
            if (ax[k] == a) break;
        if (k == n) ax[n++] = a;
    }
    for (o = 0; o < 6; o++)
        if (ia__eax[o][0] == ax[0] && ia__eax[o][1] == ax[1]) return (ia_euler_order)o;
    return IA_EULER_XYZ;
}

/* New node as child of parent; IA_ERR_CAPACITY past INVANIM_MAX_JOINTS. */
static ia_status ia__new_node(ia_skeleton *s, int parent, int line, ia_bvh_error *err)
{
    ia_joint *j;
    if (s->njoints >= INVANIM_MAX_JOINTS) {
        ia__sb b;
        char m[48];
        b.buf = m; b.cap = sizeof m; b.n = 0;
        ia__sb_puts(&b, "too many joints (INVANIM_MAX_JOINTS is ");
        ia__sb_int(&b, INVANIM_MAX_JOINTS);
        ia__sb_putc(&b, ')');
        ia__sb_end(&b);
        return ia__bvh_fail(err, line, IA_ERR_CAPACITY, m, NULL, 0, NULL);
    }
    j = &s->j[s->njoints++];
    memset(j, 0, sizeof *j);
    j->parent = (int16_t)parent;
    j->order = IA_EULER_XYZ;
    j->first_channel = (int16_t)s->nchannels;
    return IA_OK;
}

static ia_status ia__set_name(ia_joint *j, const char *w, size_t wl, const char *suffix, int line,
                              ia_bvh_error *err)
{
    size_t sl = suffix ? ia__strlen(suffix) : 0;
    if (wl == 0) return ia__bvh_fail(err, line, IA_ERR_FORMAT, "a joint needs a name", NULL, 0, NULL);
    if (wl + sl >= INVANIM_MAX_NAME)
        return ia__bvh_fail(err, line, IA_ERR_CAPACITY, "name too long (INVANIM_MAX_NAME): ", w, wl,
                            NULL);
    memcpy(j->name, w, wl);
    if (sl) memcpy(j->name + wl, suffix, sl);
    j->name[wl + sl] = 0;
    return IA_OK;
}

static ia_status ia__parse_channels(ia__cur *c, ia_skeleton *s, ia_joint *j, int line,
                                    ia_bvh_error *err)
{
    const char *w;
    size_t wl;
    int wline, n, k, q, seen = 0;
    int64_t nf;
    ia_status st = IA_OK;
    if (j->end_site) return ia__bvh_fail(err, line, IA_ERR_FORMAT, "End Site with CHANNELS", NULL, 0, NULL);
    if (j->nchannels || j->has_pos || j->has_rot)
        return ia__bvh_fail(err, line, IA_ERR_FORMAT, "CHANNELS given twice", NULL, 0, NULL);
    if (!ia__next_word(c, &w, &wl, &wline))
        return ia__bvh_fail(err, wline, IA_ERR_TRUNCATED, "file ends in CHANNELS", NULL, 0, NULL);
    n = ia__count_word(w, wl, 6, &nf) == 1 ? (int)nf : -1;
    (void)st;
    if (n < 0 || n > 6)
        return ia__bvh_fail(err, wline, IA_ERR_FORMAT, "bad channel count ", w, wl,
                            " (0..6 channels)");
    for (k = 0; k < n; k++) {
        if (!ia__next_word(c, &w, &wl, &wline) || wline != line)
            return ia__bvh_fail(err, line, IA_ERR_FORMAT,
                                "channel count does not match the channels listed", NULL, 0, NULL);
        for (q = 0; q < 6; q++)
            if (ia__eqi(w, wl, ia__chname[q])) break;
        if (q == 6) return ia__bvh_fail(err, wline, IA_ERR_FORMAT, "unknown channel ", w, wl, NULL);
        if (seen & (1 << q)) return ia__bvh_fail(err, wline, IA_ERR_FORMAT, "repeated channel ", w, wl, NULL);
        seen |= 1 << q;
        j->channel[k] = (uint8_t)q;
        if (q < 3) j->has_pos = 1; else j->has_rot = 1;
    }
    /* Nothing else may follow on the line. */
    while (c->pos < c->len && ia__is_blank(c->t[c->pos])) c->pos++;
    if (c->pos < c->len && c->t[c->pos] != '\n' && c->t[c->pos])
        return ia__bvh_fail(err, line, IA_ERR_FORMAT,
                            "channel count does not match the channels listed", NULL, 0, NULL);
    j->nchannels = (uint8_t)n;
    j->first_channel = (int16_t)s->nchannels;
    j->order = ia__joint_order(j);
    s->nchannels += n;
    return IA_OK;
}

/* Frames: and Frame Time: accept the colon attached or as its own word. */
static int ia__colon(ia__cur *c, const char *w, size_t wl)
{
    const char *x;
    size_t xl;
    int line;
    ia__cur save = *c;
    if (wl && w[wl - 1] == ':') return 1;
    if (ia__next_word(c, &x, &xl, &line) && xl == 1 && x[0] == ':') return 1;
    *c = save;
    return 0;
}

/* Frame Time in nanoseconds, rounded. */
static ia_status ia__frame_time(ia__cur *c, ia_skeleton *s, ia_bvh_error *err)
{
    const char *w;
    size_t wl;
    int line;
    ia__dec d;
    uint64_t v;
    if (!ia__next_word(c, &w, &wl, &line))
        return ia__bvh_fail(err, line, IA_ERR_TRUNCATED, "file ends before the Frame Time", NULL, 0, NULL);
    if (!ia__dec_scan(w, wl, &d) || d.neg)
        return ia__bvh_fail(err, line, IA_ERR_FORMAT, "Frame Time is not a number: ", w, wl, NULL);
    d.e += 9;
    if (!ia__dec_scaled(&d, 0, (uint64_t)INT64_MAX >> 1, &v))
        return ia__bvh_fail(err, line, IA_ERR_OVERFLOW, "Frame Time out of range: ", w, wl, NULL);
    s->frame_ns = (int64_t)v;
    return IA_OK;
}

ia_status ia_bvh_parse(const char *text, size_t len, ia_skeleton *s, size_t *motion_at,
                       int *motion_line, ia_bvh_error *err)
{
    ia__cur c;
    const char *w;
    size_t wl;
    int line, cur = -1, depth = 0, want_brace = 0, roots = 0, seen_h = 0;
    ia_status st;
    if (err) { err->line = 0; err->msg[0] = 0; }
    if (!text || !s) return ia__bvh_fail(err, 0, IA_ERR_ARG, "no text or skeleton", NULL, 0, NULL);
    s->njoints = 0; s->nchannels = 0; s->nframes = 0; s->frame_ns = 0;
    c.t = text; c.len = len; c.pos = 0; c.line = 1;
    if (motion_at) *motion_at = len;
    if (motion_line) *motion_line = 1;
    for (;;) {
        if (!ia__next_word(&c, &w, &wl, &line)) {
            if (depth || want_brace)
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "unbalanced braces: missing '}'", NULL, 0, NULL);
            if (!roots) return ia__bvh_fail(err, line, IA_ERR_FORMAT, "no ROOT in the file", NULL, 0, NULL);
            if (motion_line) *motion_line = c.line;
            return IA_OK;
        }
        if (want_brace) {
            if (!(wl == 1 && w[0] == '{'))
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "expected '{', found ", w, wl, NULL);
            want_brace = 0;
            depth++;
            continue;
        }
        if (!seen_h) {
            if (!ia__eqi(w, wl, "HIERARCHY"))
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "expected HIERARCHY, found ", w, wl, NULL);
            seen_h = 1;
            continue;
        }
        if (ia__eqi(w, wl, "ROOT") || ia__eqi(w, wl, "JOINT")) {
            int root = ia__eqi(w, wl, "ROOT");
            const char *nm;
            size_t nl;
            if (root ? depth != 0 : depth == 0)
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, root ? "ROOT inside a joint" : "JOINT outside a ROOT", NULL, 0, NULL);
            if (!root && s->j[cur].end_site)
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "JOINT inside an End Site", NULL, 0, NULL);
            if ((st = ia__new_node(s, root ? -1 : cur, line, err))) return st;
            ia__rest_of_line(&c, &nm, &nl);
            if (nl && nm[nl - 1] == '{') { /* "JOINT name {" */
                nl--;
                while (nl && ia__is_blank(nm[nl - 1])) nl--;
                depth++;
            } else {
                want_brace = 1;
            }
            if ((st = ia__set_name(&s->j[s->njoints - 1], nm, nl, NULL, line, err))) return st;
            cur = s->njoints - 1;
            roots += root;
            continue;
        }
        if (ia__eqi(w, wl, "End")) {
            const char *x;
            size_t xl;
            int xline;
            if (depth == 0 || !ia__next_word(&c, &x, &xl, &xline) || !ia__eqi(x, xl, "Site"))
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "'End' must be 'End Site' inside a joint", NULL, 0, NULL);
            if (s->j[cur].end_site)
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "End Site inside an End Site", NULL, 0, NULL);
            if ((st = ia__new_node(s, cur, line, err))) return st;
            if ((st = ia__set_name(&s->j[s->njoints - 1], s->j[cur].name, ia__strlen(s->j[cur].name), "_end",
                                   line, err)))
                return st;
            s->j[s->njoints - 1].end_site = 1;
            cur = s->njoints - 1;
            want_brace = 1;
            continue;
        }
        if (wl == 1 && w[0] == '{')
            return ia__bvh_fail(err, line, IA_ERR_FORMAT, "unbalanced braces: '{' without a joint", NULL, 0, NULL);
        if (wl == 1 && w[0] == '}') {
            if (depth == 0)
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "unbalanced braces: '}' without '{'", NULL, 0, NULL);
            depth--;
            cur = s->j[cur].parent;
            continue;
        }
        if (ia__eqi(w, wl, "OFFSET")) {
            ia_fix o[3];
            int k;
            if (depth == 0) return ia__bvh_fail(err, line, IA_ERR_FORMAT, "OFFSET outside a joint", NULL, 0, NULL);
            for (k = 0; k < 3; k++)
                if ((st = ia__want_fix(&c, &o[k], err, "OFFSET"))) return st;
            s->j[cur].offset = ia_vec3_make(o[0], o[1], o[2]);
            continue;
        }
        if (ia__eqi(w, wl, "CHANNELS")) {
            if (depth == 0) return ia__bvh_fail(err, line, IA_ERR_FORMAT, "CHANNELS outside a joint", NULL, 0, NULL);
            if ((st = ia__parse_channels(&c, s, &s->j[cur], line, err))) return st;
            continue;
        }
        if (ia__eqi(w, wl, "MOTION") && depth == 0 && roots) {
            int64_t nfr = 0;
            int k;
            if (!ia__next_word(&c, &w, &wl, &line) || !ia__eqi(w, wl - (wl && w[wl - 1] == ':'), "Frames") ||
                !ia__colon(&c, w, wl))
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "expected 'Frames:' after MOTION", NULL, 0, NULL);
            /* a count, not a Q16.16 number: any frame count an int holds
             * (the rows are read one by one, nothing stored per frame) */
            if (!ia__next_word(&c, &w, &wl, &line))
                return ia__bvh_fail(err, line, IA_ERR_TRUNCATED, "file ends in ", NULL, 0, "Frames:");
            {
                size_t d = 0, z; /* "36000.0" as written by some exporters */
                while (d < wl && w[d] != '.') d++;
                for (z = d + 1; z < wl && w[z] == '0'; z++) continue;
                if (d < wl && z >= wl && d > 0) wl = d;
            }
            k = ia__count_word(w, wl, 2147483647, &nfr);
            if (k == 0) return ia__bvh_fail(err, line, IA_ERR_FORMAT, "Frames: is not a count: ", w, wl, NULL);
            if (k < 0)
                return ia__bvh_fail(err, line, IA_ERR_OVERFLOW, "Frames: past the largest count 2147483647: ", w, wl,
                                    NULL);
            s->nframes = (int)nfr;
            if (!ia__next_word(&c, &w, &wl, &line) || !ia__eqi(w, wl, "Frame") ||
                !ia__next_word(&c, &w, &wl, &line) || !ia__eqi(w, wl - (wl && w[wl - 1] == ':'), "Time") ||
                !ia__colon(&c, w, wl))
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "expected 'Frame Time:'", NULL, 0, NULL);
            if ((st = ia__frame_time(&c, s, err))) return st;
            /* The rows start on the next line. */
            while (c.pos < c.len && ia__is_blank(c.t[c.pos])) c.pos++;
            if (c.pos < c.len && c.t[c.pos] != '\n' && c.t[c.pos])
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "text after the Frame Time", NULL, 0, NULL);
            if (c.pos < c.len && c.t[c.pos] == '\n') { c.pos++; c.line++; }
            if (motion_at) *motion_at = c.pos;
            if (motion_line) *motion_line = c.line;
            return IA_OK;
        }
        return ia__bvh_fail(err, line, IA_ERR_FORMAT, "unknown keyword ", w, wl, NULL);
    }
}

/* ---- MOTION rows ---- */
void ia_bvh_reader_init(ia_bvh_reader *r, const char *text, size_t len, size_t motion_at,
                        int motion_line)
{
    r->text = text;
    r->len = len;
    r->pos = motion_at > len ? len : motion_at;
    r->line = motion_line;
    r->frame = 0;
}

ia_status ia_bvh_next_frame(ia_bvh_reader *r, const ia_skeleton *s, ia_fix *values,
                            ia_bvh_error *err)
{
    ia__cur c;
    int k = 0, line;
    ia_status st;
    if (err) { err->line = 0; err->msg[0] = 0; }
    if (!r || !s || (!values && s->nchannels)) return IA_ERR_ARG;
    if (s->nchannels == 0) { /* rows carry nothing */
        if (r->frame >= s->nframes) return IA_ERR_EOF;
        r->frame++;
        return IA_OK;
    }
    c.t = r->text; c.len = r->len; c.pos = r->pos; c.line = r->line;
    while (c.pos < c.len && ia__is_space(c.t[c.pos])) {
        if (c.t[c.pos] == '\n') c.line++;
        c.pos++;
    }
    line = c.line;
    r->pos = c.pos; r->line = c.line;
    if (c.pos >= c.len || !c.t[c.pos]) {
        ia__sb b;
        char m[80];
        if (r->frame >= s->nframes) return IA_ERR_EOF;
        b.buf = m; b.cap = sizeof m; b.n = 0;
        ia__sb_puts(&b, "frame count does not match: ");
        ia__sb_int(&b, r->frame);
        ia__sb_puts(&b, " rows, Frames: says ");
        ia__sb_int(&b, s->nframes);
        ia__sb_end(&b);
        return ia__bvh_fail(err, line, IA_ERR_TRUNCATED, m, NULL, 0, NULL);
    }
    if (r->frame >= s->nframes) {
        ia__sb b;
        char m[80];
        b.buf = m; b.cap = sizeof m; b.n = 0;
        ia__sb_puts(&b, "frame count does not match: more rows than Frames: ");
        ia__sb_int(&b, s->nframes);
        ia__sb_end(&b);
        return ia__bvh_fail(err, line, IA_ERR_FORMAT, m, NULL, 0, NULL);
    }
    for (;;) {
        size_t b0;
        while (c.pos < c.len && ia__is_blank(c.t[c.pos])) c.pos++;
        if (c.pos >= c.len || c.t[c.pos] == '\n' || !c.t[c.pos]) break;
        b0 = c.pos;
        while (c.pos < c.len && c.t[c.pos] && !ia__is_space(c.t[c.pos])) c.pos++;
        if (k >= s->nchannels) { k++; continue; }
        st = ia__parse_fix(c.t + b0, c.pos - b0, &values[k]);
        if (st == IA_ERR_FORMAT)
            return ia__bvh_fail(err, line, st, "not a number: ", c.t + b0, c.pos - b0, NULL);
        if (st) return ia__bvh_fail(err, line, st, "number out of range: ", c.t + b0, c.pos - b0, NULL);
        k++;
    }
    if (k != s->nchannels) {
        ia__sb b;
        char m[80];
        b.buf = m; b.cap = sizeof m; b.n = 0;
        ia__sb_puts(&b, "channel count does not match: ");
        ia__sb_int(&b, k);
        ia__sb_puts(&b, " values, the HIERARCHY has ");
        ia__sb_int(&b, s->nchannels);
        ia__sb_end(&b);
        return ia__bvh_fail(err, line, IA_ERR_FORMAT, m, NULL, 0, NULL);
    }
    if (c.pos < c.len && c.t[c.pos] == '\n') { c.pos++; c.line++; }
    r->pos = c.pos;
    r->line = c.line;
    r->frame++;
    return IA_OK;
}

/* ---- writer ---- */
static void ia__sb_tabs(ia__sb *b, int n)
{
    while (n-- > 0) ia__sb_putc(b, '\t');
}

static int ia__depth(const ia_skeleton *s, int j)
{
    int d = 0;
    while (j >= 0 && d <= INVANIM_MAX_JOINTS) { j = s->j[j].parent; d++; }
    return d;
}

size_t ia_bvh_write_hierarchy(const ia_skeleton *s, int nframes, char *buf, size_t cap)
{
    ia__sb b;
    int j, k, d, dn;
    uint64_t ns;
    b.buf = buf; b.cap = buf ? cap : 0; b.n = 0;
    ia__sb_puts(&b, "HIERARCHY\n");
    for (j = 0; j < s->njoints; j++) {
        const ia_joint *p = &s->j[j];
        d = ia__depth(s, j) - 1;
        ia__sb_tabs(&b, d);
        if (p->end_site) {
            ia__sb_puts(&b, "End Site");
        } else {
            ia__sb_puts(&b, p->parent < 0 ? "ROOT " : "JOINT ");
            ia__sb_puts(&b, p->name);
        }
        ia__sb_putc(&b, '\n');
        ia__sb_tabs(&b, d);
        ia__sb_puts(&b, "{\n");
        ia__sb_tabs(&b, d + 1);
        ia__sb_puts(&b, "OFFSET ");
        ia__sb_fix(&b, p->offset.x);
        ia__sb_putc(&b, ' ');
        ia__sb_fix(&b, p->offset.y);
        ia__sb_putc(&b, ' ');
        ia__sb_fix(&b, p->offset.z);
        ia__sb_putc(&b, '\n');
        if (!p->end_site) {
            ia__sb_tabs(&b, d + 1);
            ia__sb_puts(&b, "CHANNELS ");
            ia__sb_int(&b, p->nchannels);
            for (k = 0; k < p->nchannels && k < 6; k++) {
                ia__sb_putc(&b, ' ');
                ia__sb_puts(&b, ia__chname[p->channel[k] % 6]);
            }
            ia__sb_putc(&b, '\n');
        }
        /* Close every block the next node is not inside. */
        dn = j + 1 < s->njoints ? ia__depth(s, j + 1) - 1 : 0;
        for (k = d; k >= dn; k--) {
            ia__sb_tabs(&b, k);
            ia__sb_puts(&b, "}\n");
        }
    }
    ia__sb_puts(&b, "MOTION\nFrames: ");
    ia__sb_int(&b, nframes);
    ia__sb_puts(&b, "\nFrame Time: ");
    ns = s->frame_ns > 0 ? (uint64_t)s->frame_ns : 0;
    ia__sb_u64(&b, ns / 1000000000u, 1);
    ia__sb_putc(&b, '.');
    {
        uint64_t f = ns % 1000000000u;
        int nd = 9;
        while (nd > 1 && f % 10 == 0) { f /= 10; nd--; }
        ia__sb_u64(&b, f, nd);
    }
    ia__sb_putc(&b, '\n');
    return ia__sb_end(&b);
}

size_t ia_bvh_write_frame(const ia_skeleton *s, const ia_fix *values, char *buf, size_t cap)
{
    ia__sb b;
    int k;
    b.buf = buf; b.cap = buf ? cap : 0; b.n = 0;
    for (k = 0; k < s->nchannels; k++) {
        if (k) ia__sb_putc(&b, ' ');
        ia__sb_fix(&b, values[k]);
    }
    ia__sb_putc(&b, '\n');
    return ia__sb_end(&b);
}

/* ---- channels <-> pose ---- */
void ia_pose_from_channels(const ia_skeleton *s, const ia_fix *values, ia_pose *p)
{
    int j, k;
    for (j = 0; j < s->njoints; j++) {
        const ia_joint *jt = &s->j[j];
        ia_fix pos[3], ang[3] = {0, 0, 0}, deg[3];
        pos[0] = jt->offset.x; pos[1] = jt->offset.y; pos[2] = jt->offset.z;
        for (k = 0; k < jt->nchannels; k++) {
            ia_fix v = values[jt->first_channel + k];
            if (jt->channel[k] < 3) pos[jt->channel[k]] = v;
            else ang[jt->channel[k] - 3] = v;
        }
        p->pos[j] = ia_vec3_make(pos[0], pos[1], pos[2]);
        if (jt->has_rot) {
            for (k = 0; k < 3; k++) deg[k] = ang[ia__eax[jt->order][k]];
            ia_rot3_from_euler(&p->rot[j], jt->order, deg);
        } else {
            ia_rot3_identity(&p->rot[j]);
        }
    }
}

void ia_pose_to_channels(const ia_skeleton *s, const ia_pose *p, const ia_fix *prev, ia_fix *values)
{
    int j, k;
    for (j = 0; j < s->njoints; j++) {
        const ia_joint *jt = &s->j[j];
        ia_fix ang[3] = {0, 0, 0}, pd[3], out[3], pos[3];
        if (jt->has_rot) {
            if (prev) {
                ang[0] = ang[1] = ang[2] = 0;
                for (k = 0; k < jt->nchannels; k++)
                    if (jt->channel[k] >= 3) ang[jt->channel[k] - 3] = prev[jt->first_channel + k];
                for (k = 0; k < 3; k++) pd[k] = ang[ia__eax[jt->order][k]];
            }
            ia_rot3_to_euler(&p->rot[j], jt->order, prev ? pd : NULL, out);
            for (k = 0; k < 3; k++) ang[ia__eax[jt->order][k]] = out[k];
        }
        pos[0] = p->pos[j].x; pos[1] = p->pos[j].y; pos[2] = p->pos[j].z;
        for (k = 0; k < jt->nchannels; k++)
            values[jt->first_channel + k] = jt->channel[k] < 3 ? pos[jt->channel[k]] : ang[jt->channel[k] - 3];
    }
}

/* ---- forward kinematics (eq. (1)) and increments (eq. (2)) ---- */
void ia_fk(const ia_skeleton *s, const ia_pose *p, ia_xform *world)
{
    int j;
    for (j = 0; j < s->njoints; j++) {
        ia_xform local;
        local.r = p->rot[j];
        local.t = p->pos[j];
        if (s->j[j].parent < 0) world[j] = local;
        else ia_xform_compose(&world[s->j[j].parent], &local, &world[j]);
    }
}

void ia_pose_apply_increment(ia_pose *p, int joint, ia_vec3 w, ia_vec3 dt)
{
    ia_rot3 e;
    if (joint < 0 || joint >= INVANIM_MAX_JOINTS) return;
    ia_rot3_from_rotvec(&e, w);
    ia_rot3_mul(&p->rot[joint], &e, &p->rot[joint]);
    ia_rot3_orthonormalize(&p->rot[joint]);
    p->pos[joint] = ia_vec3_add(p->pos[joint], dt);
}

/* Root translation first (3), then 3 per node with rotation channels.  The
 * root's index is 0 (its translation); its rotation, if any, follows at 3. */
int ia_pose_dofs(const ia_skeleton *s, int16_t *index)
{
    int j, n = 0;
    for (j = 0; j < s->njoints; j++) {
        int first = -1;
        if (j == 0) { first = 0; n = 3; }
        if (s->j[j].has_rot) {
            if (first < 0) first = n;
            n += 3;
        }
        if (index) index[j] = (int16_t)first;
    }
    return n;
}
/* ========================================================================
 * 9. Cameras: pinhole projection and the pose Jacobian
 *
 * Chapter 3's projection of the body model into the image, and its
 * derivative with respect to the eq. (2) increments, which the keyframe
 * fit (section 11) and the tracker (section 13) linearise.
 *
 * The camera frame is OpenCV's: x to the right, y down, z forward (the
 * viewing direction), right-handed.  From eye looking at target with world
 * up +Y: forward = (target - eye) / |target - eye|, right = forward x up
 * (normalised), down = forward x right; world_to_cam has those as the rows
 * of its rotation and t = -R eye.  A camera on +Z looking at the origin sees
 * world +X to its right (image u grows) and world +Y up (image v shrinks).
 *
 * Projection: pc = R p + t, u = cx + f x / z, v = cy + f y / z, depth z;
 * points with z <= 1/256 unit (IA__CAM_ZMIN) are behind the camera.
 *
 * Fixed build ranges: positions (p, eye, target, world origins) in the
 * Q16.16 range, |eye| < 32768 so t = -R eye fits; f, cx, cy in Q16.16.
 * pc is summed exactly in 64 bits from the Q30 rotation and rounded once to
 * a 64-bit Q16 value (it may exceed the ia_fix range); f x / z is one 64-bit
 * multiply (operands pre-shifted when their product could pass 2^62) and
 * one normalised division: u and v carry about 1 ulp of rounding on top of
 * the input's own quantisation, and saturate (never wrap) far off-image.
 * The Jacobian's intermediates: x/z in Q24 (|x/z| < 128, i.e. within 89.5
 * degrees of the optical axis), the image gradient of the point d(u,v)/dp
 * in Q24 px/unit (Q16 when an entry reaches 128; f/z below 32767), its
 * cross product with the lever arm p - o_a in Q16 px/rad (|p - o_a| *
 * |du/dp| below 32767, e.g. 3000 units at f/z = 10).  A saturated entry makes the call return
 * IA_ERR_OVERFLOW (the matrix is still filled).
 * ====================================================================== */
#ifndef INVANIM_FLOAT
#define IA__CAM_ZMIN ((int64_t)256) /* 1/256 in Q16 */
#else
#define IA__CAM_ZMIN (1.0f / 256.0f)
#endif

ia_status ia_camera_look_at(ia_camera *c, ia_fix f, ia_fix cx, ia_fix cy, int width, int height,
                            ia_vec3 eye, ia_vec3 target)
{
    ia_rot3 r;
    ia_vec3 te;
    int i;
    if (!c || !(f > 0) || width <= 0 || height <= 0) return IA_ERR_ARG;
#ifndef INVANIM_FLOAT
    {
        int64_t d[3], h[3];
        int32_t fw[3], rt[3];
        d[0] = (int64_t)target.x - eye.x;
        d[1] = (int64_t)target.y - eye.y;
        d[2] = (int64_t)target.z - eye.z;
        /* The horizontal part defines "right"; zero means along +-Y. */
        if (d[0] == 0 && d[2] == 0) return IA_ERR_ARG;
        h[0] = -d[2]; h[1] = 0; h[2] = d[0];
        if (!ia__unit3(d, fw, 30) || !ia__unit3(h, rt, 30)) return IA_ERR_ARG;
        for (i = 0; i < 3; i++) {
            r.m[0][i] = rt[i];
            r.m[2][i] = fw[i];
        }
        /* down = forward x right (both unit and orthogonal: a unit vector) */
        r.m[1][0] = ia__dot3(fw[1], rt[2], -(int64_t)fw[2], rt[1], 0, 0, 30);
        r.m[1][1] = ia__dot3(fw[2], rt[0], -(int64_t)fw[0], rt[2], 0, 0, 30);
        r.m[1][2] = ia__dot3(fw[0], rt[1], -(int64_t)fw[1], rt[0], 0, 0, 30);
    }
#else
    {
        float d[3], n, hn, fw[3], rt[3];
        d[0] = target.x - eye.x;
        d[1] = target.y - eye.y;
        d[2] = target.z - eye.z;
        if (d[0] == 0.0f && d[2] == 0.0f) return IA_ERR_ARG;
        n = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        hn = sqrtf(d[0] * d[0] + d[2] * d[2]);
        if (!(n > 0.0f) || !(hn > 0.0f)) return IA_ERR_ARG;
        for (i = 0; i < 3; i++) fw[i] = d[i] / n;
        rt[0] = -d[2] / hn; rt[1] = 0.0f; rt[2] = d[0] / hn;
        for (i = 0; i < 3; i++) {
            r.m[0][i] = rt[i];
            r.m[2][i] = fw[i];
        }
        r.m[1][0] = fw[1] * rt[2] - fw[2] * rt[1];
        r.m[1][1] = fw[2] * rt[0] - fw[0] * rt[2];
        r.m[1][2] = fw[0] * rt[1] - fw[1] * rt[0];
    }
#endif
    c->f = f;
    c->cx = cx;
    c->cy = cy;
    c->width = width;
    c->height = height;
    c->world_to_cam.r = r;
    te = ia_rot3_apply(&r, eye);
    c->world_to_cam.t = ia_vec3_make(-te.x, -te.y, -te.z); /* symmetric saturation */
    return IA_OK;
}

#ifndef INVANIM_FLOAT
/* Camera coordinates of p, Q16 in 64 bits: the Q30 x Q16 products summed
 * exactly (each below 2^61.1, three below 2^63), rounded once, plus t. */
static void ia__cam_point(const ia_camera *c, ia_vec3 p, int64_t pc[3])
{
    const ia_xform *x = &c->world_to_cam;
    const int64_t t[3] = {x->t.x, x->t.y, x->t.z};
    int i;
    for (i = 0; i < 3; i++) {
        int64_t s = (int64_t)x->r.m[i][0] * p.x + (int64_t)x->r.m[i][1] * p.y +
                    (int64_t)x->r.m[i][2] * p.z;
        pc[i] = ia__rshift_round(s, 30) + t[i];
    }
}

/* round(f * a / z) in Q16 (f, a, z Q16; z > 0), saturated. */
static int32_t ia__cam_fdiv(ia_fix f, int64_t a, int64_t z)
{
    uint64_t ua = a < 0 ? (uint64_t)0 - (uint64_t)a : (uint64_t)a;
    int sh = ia__bits64((uint64_t)(f < 0 ? -(int64_t)f : f)) + ia__bits64(ua) - 62;
    if (a == 0) return 0;
    if (sh > 0) { /* keep the product below 2^62: scale a and z alike */
        a = ia__rshift_round(a, sh);
        z = ia__rshift_round(z, sh);
        if (z == 0) return a < 0 ? -INT32_MAX : INT32_MAX;
    }
    return ia__divsh((int64_t)f * a, z, 0);
}
#endif

int ia_camera_project(const ia_camera *c, ia_vec3 p, ia_fix *u, ia_fix *v, ia_fix *depth)
{
#ifndef INVANIM_FLOAT
    int64_t pc[3];
    if (!c) return 0;
    ia__cam_point(c, p, pc);
    if (pc[2] <= IA__CAM_ZMIN) return 0;
    if (u) *u = ia__sat32((int64_t)c->cx + ia__cam_fdiv(c->f, pc[0], pc[2]));
    if (v) *v = ia__sat32((int64_t)c->cy + ia__cam_fdiv(c->f, pc[1], pc[2]));
    if (depth) *depth = ia__sat32(pc[2]);
    return 1;
#else
    ia_vec3 q;
    if (!c) return 0;
    q = ia_xform_apply(&c->world_to_cam, p);
    if (!(q.z > IA__CAM_ZMIN)) return 0;
    if (u) *u = c->cx + c->f * q.x / q.z;
    if (v) *v = c->cy + c->f * q.y / q.z;
    if (depth) *depth = q.z;
    return 1;
#endif
}

#ifndef INVANIM_FLOAT
static int ia__cam_sat(ia_fix v) { return v == INT32_MAX || v == -INT32_MAX; }
/* A Q(gs) value (gs 16 or 24) in Q16. */
static ia_fix ia__cam_q16(ia_fix v, int gs) { return gs > 16 ? (ia_fix)ia__rshift_round(v, gs - 16) : v; }
/* l x g in Q16, l Q16 and g Q(gs): exact 64-bit sums, one rounding. */
static ia_vec3 ia__cam_cross(ia_vec3 l, ia_vec3 g, int gs)
{
    return ia_vec3_make(ia__dot3(l.y, g.z, -(int64_t)l.z, g.y, 0, 0, gs),
                        ia__dot3(l.z, g.x, -(int64_t)l.x, g.z, 0, 0, gs),
                        ia__dot3(l.x, g.y, -(int64_t)l.y, g.x, 0, 0, gs));
}
#else
static int ia__cam_sat(ia_fix v) { return !(v > -1e30f && v < 1e30f); }
static ia_fix ia__cam_q16(ia_fix v, int gs) { (void)gs; return v; }
static ia_vec3 ia__cam_cross(ia_vec3 l, ia_vec3 g, int gs) { (void)gs; return ia_vec3_cross(l, g); }
#endif

ia_status ia_camera_point_jacobian(const ia_camera *c, const ia_skeleton *s, const ia_xform *world,
                                   int joint, ia_vec3 p, const int16_t *dof_index, int ndof,
                                   ia_fix *jac)
{
    ia_vec3 g[2]; /* d(u, v)/dp, world frame, px per unit (fixed: Q(gs)) */
    int gs[2] = {16, 16}, sat = 0, i, a, guard;
    if (!c || !s || !world || !dof_index || !jac || ndof < 3 || s->njoints < 1 ||
        s->njoints > INVANIM_MAX_JOINTS || joint < 0 || joint >= s->njoints)
        return IA_ERR_ARG;
    for (i = 0; i < 2 * ndof; i++) jac[i] = 0;
    {
        const ia_rot3 *r = &c->world_to_cam.r;
#ifndef INVANIM_FLOAT
        int64_t pc[3];
        int k;
        ia__cam_point(c, p, pc);
        if (pc[2] <= IA__CAM_ZMIN) return IA_ERR_ARG;
        for (i = 0; i < 2; i++) {
            /* du/dp = f/z (R_0 - (x/z) R_2), dv/dp = f/z (R_1 - (y/z) R_2),
             * kept in Q24 (Q16 when an entry reaches 128 px/unit). */
            int32_t b = ia__divsh(pc[i], pc[2], 24), e[3];
            int64_t q[3];
            int big = 0;
            if (b == INT32_MAX || b == -INT32_MAX) sat = 1;
            for (k = 0; k < 3; k++) {
                q[k] = (int64_t)r->m[i][k] * ((int64_t)1 << 24) - (int64_t)b * r->m[2][k]; /* Q54 */
                q[k] = ia__rshift_round(q[k], 30);                                         /* Q24 */
                e[k] = ia__divsh((int64_t)c->f * q[k], pc[2], 0);                          /* Q24 */
                big |= ia__cam_sat(e[k]);
            }
            gs[i] = 24;
            if (big) {
                gs[i] = 16;
                for (k = 0; k < 3; k++) {
                    e[k] = ia__divsh((int64_t)c->f * q[k], pc[2], -8); /* Q16 */
                    sat |= ia__cam_sat(e[k]);
                }
            }
            g[i] = ia_vec3_make(e[0], e[1], e[2]);
        }
#else
        ia_vec3 q = ia_xform_apply(&c->world_to_cam, p);
        if (!(q.z > IA__CAM_ZMIN)) return IA_ERR_ARG;
        for (i = 0; i < 2; i++) {
            float b = (i ? q.y : q.x) / q.z, fz = c->f / q.z;
            g[i] = ia_vec3_make(fz * (r->m[i][0] - b * r->m[2][0]),
                                fz * (r->m[i][1] - b * r->m[2][1]),
                                fz * (r->m[i][2] - b * r->m[2][2]));
        }
#endif
    }
    /* Walk from the point's node up to the root; only ancestors move it. */
    for (a = joint, guard = 0; a >= 0; a = s->j[a].parent) {
        int col;
        if (a >= s->njoints || ++guard > s->njoints) return IA_ERR_ARG; /* bad parents */
        col = dof_index[a];
        if (a == 0 && s->j[0].parent < 0) {
            /* The root's translation, in the world frame: dp = dt. */
            for (i = 0; i < 2; i++) {
                jac[i * ndof + 0] = ia__cam_q16(g[i].x, gs[i]);
                jac[i * ndof + 1] = ia__cam_q16(g[i].y, gs[i]);
                jac[i * ndof + 2] = ia__cam_q16(g[i].z, gs[i]);
            }
            /* Its rotation follows (index[0] may name either). */
            if (col == 0) col = s->j[0].has_rot ? 3 : -1;
        }
        if (col < 0) continue;
        if (col > ndof - 3) return IA_ERR_ARG;
        {
            /* dp = (R_a w) x (p - o_a), so du/dw = R_a^T ((p - o_a) x g_u). */
            ia_vec3 lever = ia_vec3_sub(p, world[a].t), cr, col3;
            ia_rot3 rt;
            ia_rot3_transpose(&world[a].r, &rt);
            for (i = 0; i < 2; i++) {
                cr = ia__cam_cross(lever, g[i], gs[i]);
                col3 = ia_rot3_apply(&rt, cr);
                jac[i * ndof + col] = col3.x;
                jac[i * ndof + col + 1] = col3.y;
                jac[i * ndof + col + 2] = col3.z;
                sat |= ia__cam_sat(cr.x) | ia__cam_sat(cr.y) | ia__cam_sat(cr.z) |
                       ia__cam_sat(col3.x) | ia__cam_sat(col3.y) | ia__cam_sat(col3.z);
            }
        }
    }
    return sat ? IA_ERR_OVERFLOW : IA_OK;
}
/* ========================================================================
 * 10. Rendering: capsules, z-buffer, texture, stick figure
 *
 * The body model's surface that chapter 3's tracking samples (and the test
 * renders it is measured on), and the stick figure of the tracked result
 * over the video (the paper's Fig. 4).
 * The body is one capsule per bone, drawn as its
 * perspective impostor: along the projected segment a'b' the inverse depth
 * w = 1/z and the projected radius rho = f r w are affine in the screen
 * parameter t (perspective-correct interpolation), so a pixel at distance
 * d from the segment point t is covered when d < rho(t), with no division;
 * its surface normal is (e / rho, -sqrt(1 - d^2/rho^2)) in the camera frame
 * (e the pixel's offset from the axis point), which gives Lambert shading,
 * the depth (axis depth minus r times the bulge) for the z-buffer, and the
 * surface point in the parent node's frame for a solid texture that moves
 * rigidly with the part.  The pixel loop is integer-only in both builds:
 * per capsule the geometry is taken to integers (Q8 pixels, Q14 unit
 * vectors, 2^28/z inverse depth), so the float build differs only by the
 * rounding of that setup.  Bounds: image sides <= 4096, capsule ends
 * within 2048 pixels of the image, so Q8 coordinates stay below 2^21 and
 * every product below 2^62.
 * ====================================================================== */

#define IA__R_MAXDIM IA_RENDER_MAX_DIM
#define IA__R_MARGIN 2048
#define IA__R_NEAR16 16384 /* IA_RENDER_NEAR in Q16 */

/* sqrt(i / 256) in Q14, i = 0..256. */
static const uint16_t ia__r_sqrt_tab[257] = {
    0, 1024, 1448, 1774, 2048, 2290, 2508, 2709, 2896, 3072, 3238, 3396, 3547, 3692, 3831, 3966,
    4096, 4222, 4344, 4464, 4579, 4693, 4803, 4911, 5017, 5120, 5221, 5321, 5418, 5514, 5609, 5701,
    5793, 5882, 5971, 6058, 6144, 6229, 6312, 6395, 6476, 6557, 6636, 6715, 6792, 6869, 6945, 7020,
    7094, 7168, 7241, 7313, 7384, 7455, 7525, 7594, 7663, 7731, 7799, 7865, 7932, 7998, 8063, 8128,
    8192, 8256, 8319, 8382, 8444, 8506, 8567, 8628, 8689, 8749, 8809, 8868, 8927, 8986, 9044, 9102,
    9159, 9216, 9273, 9329, 9385, 9441, 9496, 9551, 9606, 9660, 9715, 9768, 9822, 9875, 9928, 9981,
    10033, 10085, 10137, 10189, 10240, 10291, 10342, 10392, 10443, 10493, 10543, 10592, 10642, 10691,
    10740, 10789, 10837, 10885, 10933, 10981, 11029, 11076, 11123, 11171, 11217, 11264, 11310, 11357,
    11403, 11449, 11494, 11540, 11585, 11630, 11675, 11720, 11765, 11809, 11854, 11898, 11942, 11986,
    12029, 12073, 12116, 12159, 12202, 12245, 12288, 12331, 12373, 12415, 12457, 12500, 12541, 12583,
    12625, 12666, 12708, 12749, 12790, 12831, 12871, 12912, 12953, 12993, 13033, 13074, 13114, 13154,
    13193, 13233, 13273, 13312, 13351, 13391, 13430, 13469, 13507, 13546, 13585, 13623, 13662, 13700,
    13738, 13777, 13815, 13852, 13890, 13928, 13965, 14003, 14040, 14078, 14115, 14152, 14189, 14226,
    14263, 14299, 14336, 14373, 14409, 14445, 14482, 14518, 14554, 14590, 14626, 14661, 14697, 14733,
    14768, 14804, 14839, 14874, 14910, 14945, 14980, 15015, 15050, 15084, 15119, 15154, 15188, 15223,
    15257, 15292, 15326, 15360, 15394, 15428, 15462, 15496, 15530, 15563, 15597, 15631, 15664, 15698,
    15731, 15764, 15798, 15831, 15864, 15897, 15930, 15963, 15995, 16028, 16061, 16093, 16126, 16158,
    16191, 16223, 16255, 16288, 16320, 16352, 16384};

/* 127 sin(2 pi i / 256). */
static const int8_t ia__r_sin_tab[256] = {
    0, 3, 6, 9, 12, 16, 19, 22, 25, 28, 31, 34, 37, 40, 43, 46, 49, 51, 54, 57, 60, 63, 65, 68,
    71, 73, 76, 78, 81, 83, 85, 88, 90, 92, 94, 96, 98, 100, 102, 104, 106, 107, 109, 111, 112,
    113, 115, 116, 117, 118, 120, 121, 122, 122, 123, 124, 125, 125, 126, 126, 126, 127, 127, 127,
    127, 127, 127, 127, 126, 126, 126, 125, 125, 124, 123, 122, 122, 121, 120, 118, 117, 116, 115,
    113, 112, 111, 109, 107, 106, 104, 102, 100, 98, 96, 94, 92, 90, 88, 85, 83, 81, 78, 76, 73,
    71, 68, 65, 63, 60, 57, 54, 51, 49, 46, 43, 40, 37, 34, 31, 28, 25, 22, 19, 16, 12, 9, 6, 3,
    0, -3, -6, -9, -12, -16, -19, -22, -25, -28, -31, -34, -37, -40, -43, -46, -49, -51, -54, -57,
    -60, -63, -65, -68, -71, -73, -76, -78, -81, -83, -85, -88, -90, -92, -94, -96, -98, -100,
    -102, -104, -106, -107, -109, -111, -112, -113, -115, -116, -117, -118, -120, -121, -122,
    -122, -123, -124, -125, -125, -126, -126, -126, -127, -127, -127, -127, -127, -127, -127,
    -126, -126, -126, -125, -125, -124, -123, -122, -122, -121, -120, -118, -117, -116, -115,
    -113, -112, -111, -109, -107, -106, -104, -102, -100, -98, -96, -94, -92, -90, -88, -85, -83,
    -81, -78, -76, -73, -71, -68, -65, -63, -60, -57, -54, -51, -49, -46, -43, -40, -37, -34, -31,
    -28, -25, -22, -19, -16, -12, -9, -6, -3};

/* Texture wave directions (13: axes, face and body diagonals, not
 * normalised: the frequencies below absorb it) and wave numbers in table
 * steps (256 a period) per radius: wavelengths of 1.35 and 2.1 radii (two waves: texture enough for
 * optical flow at two multiplies a wave and pixel). */
static const int8_t ia__r_dirs[13][3] = {
    {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, -1, 0}, {1, 0, 1}, {1, 0, -1},
    {0, 1, 1}, {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};
static const int16_t ia__r_wavenum[2] = {190, 120};
#define IA__R_WAVES 2
/* 1 / |dir| in Q14 for 1, 2 and 3 non-zero components. */
static const int16_t ia__r_invlen[4] = {0, 16384, 11585, 9459};

/* The light, toward it, in the camera frame (x right, y down, z forward):
 * above-left of the camera, (-0.36, -0.48, -0.8), Q14. */
#define IA__R_LX (-5898)
#define IA__R_LY (-7864)
#define IA__R_LZ (-13107)

/* ia_fix -> Q16 integer (the identity in the fixed build). */
static int64_t ia__r_q16(ia_fix v)
{
#ifdef INVANIM_FLOAT
    float s = v * 65536.0f;
    if (s > 2147483647.0f) return INT32_MAX;
    if (s < -2147483647.0f) return -INT32_MAX;
    return (int64_t)(s >= 0 ? s + 0.5f : s - 0.5f);
#else
    return v;
#endif
}
/* ia_unit -> Q14 integer. */
static int32_t ia__r_q14(ia_unit v)
{
#ifdef INVANIM_FLOAT
    float s = v * 16384.0f;
    return (int32_t)(s >= 0 ? s + 0.5f : s - 0.5f);
#else
    return (int32_t)ia__rshift_round(v, 16);
#endif
}
static int64_t ia__r_clamp64(int64_t v, int64_t lo, int64_t hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

/* ---- body shape ---- */
/* 1 when some node has two or more children that are joints. */
static int ia__skeleton_branches(const ia_skeleton *s)
{
    int kids[INVANIM_MAX_JOINTS], j;
    for (j = 0; j < s->njoints; j++) kids[j] = 0;
    for (j = 1; j < s->njoints; j++)
        if (s->j[j].parent >= 0 && !s->j[j].end_site && ++kids[s->j[j].parent] >= 2) return 1;
    return 0;
}

void ia_body_shape_default(const ia_skeleton *s, ia_body_shape *b)
{
    ia_vec3 rest[INVANIM_MAX_JOINTS], lo, hi;
    int ends[INVANIM_MAX_JOINTS], kids[INVANIM_MAX_JOINTS];
    ia_fix ext, rmin, rmax, rtrunk, rhead, len, r;
    int j, p, n = s->njoints, place;
    memset(b, 0, sizeof *b);
    if (n <= 0 || n > INVANIM_MAX_JOINTS) return;
    rest[0] = s->j[0].offset;
    for (j = 0; j < n; j++) {
        p = s->j[j].parent;
        ends[j] = 0;
        kids[j] = 0;
        if (j > 0 && p >= 0) {
            rest[j] = ia_vec3_add(rest[p], s->j[j].offset);
            kids[p]++;
        }
    }
    /* the extent without a placement root (a root with a single child
     * above a body that branches, as ia__trk_rest_height has it: its
     * OFFSET to the hips may carry the start position, as in the Bandai
     * Namco files) */
    place = n > 1 && kids[0] == 1 && ia__skeleton_branches(s);
    lo = hi = rest[place];
    for (j = place; j < n; j++) {
        lo.x = IA__MIN(lo.x, rest[j].x); hi.x = IA__MAX(hi.x, rest[j].x);
        lo.y = IA__MIN(lo.y, rest[j].y); hi.y = IA__MAX(hi.y, rest[j].y);
        lo.z = IA__MIN(lo.z, rest[j].z); hi.z = IA__MAX(hi.z, rest[j].z);
    }
    /* End Sites below each node (children come after their parents). */
    for (j = n - 1; j > 0; j--) {
        if (s->j[j].end_site) ends[j]++;
        p = s->j[j].parent;
        if (p >= 0) ends[p] += ends[j];
    }
    ext = IA__MAX(ia_fix_sub(hi.x, lo.x), IA__MAX(ia_fix_sub(hi.y, lo.y), ia_fix_sub(hi.z, lo.z)));
    rmin = ia_fix_mul(ext, IA_FIX(0.03));
    rmax = ia_fix_mul(ext, IA_FIX(0.055));
    rtrunk = ia_fix_mul(ext, IA_FIX(0.085));
    rhead = ia_fix_mul(ext, IA_FIX(0.055));
    for (j = 1; j < n; j++) {
        p = s->j[j].parent;
        if (p < 0) continue;
        /* A root with a single child is a placement node, not a body part
         * (Bandai Namco's joint_Root sits on the floor under the hips). */
        if (s->j[p].parent < 0 && kids[p] == 1) continue;
        len = ia_vec3_norm(s->j[j].offset);
        if (len <= 0) continue;
        if (ends[j] >= 3) {
            r = rtrunk;
        } else if (s->j[j].end_site && s->j[j].offset.y > ia_fix_mul(len, IA_FIX(0.7))) {
            r = rhead; /* an End Site straight up: the head's top */
        } else {
            r = ia_fix_mul(len, IA_FIX(0.2));
            r = IA__MAX(r, rmin);
            r = IA__MIN(r, rmax);
        }
        b->radius[j] = r;
    }
}

/* A non-negative decimal number [digits][.digits] in [0, 32767] as ia_fix;
 * 0 when malformed. */
static int ia__r_number(const char *p, const char *e, ia_fix *out)
{
    int64_t ip = 0, fr = 0, scale = 1000000;
    int digits = 0;
    if (p < e && *p == '+') p++;
    while (p < e && *p >= '0' && *p <= '9') {
        ip = ip * 10 + (*p++ - '0');
        digits++;
        if (ip > 32767) return 0;
    }
    if (p < e && *p == '.') {
        p++;
        while (p < e && *p >= '0' && *p <= '9') {
            if (scale > 1) { scale /= 10; fr += (*p - '0') * scale; }
            p++;
            digits++;
        }
    }
    if (!digits || p != e) return 0;
    fr += ip * 1000000;
#ifdef INVANIM_FLOAT
    *out = (ia_fix)((double)fr / 1e6);
#else
    *out = (ia_fix)((fr * 65536 + 500000) / 1000000);
#endif
    return 1;
}

/* name (NUL-terminated) equals the n bytes at p; the core uses no
 * string functions but memcpy and memset. */
static int ia__r_name_is(const char *name, const char *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (name[i] != p[i] || !name[i]) return 0;
    return name[n] == 0;
}

static int ia__r_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

ia_status ia_body_shape_parse(const ia_skeleton *s, const char *text, size_t len,
                              ia_body_shape *b, int *err_line)
{
    ia_fix tmp[INVANIM_MAX_JOINTS];
    size_t pos = 0;
    int line = 0, j;
    if (err_line) *err_line = 0;
    if (!s || !b || (!text && len) || s->njoints < 0 || s->njoints > INVANIM_MAX_JOINTS)
        return IA_ERR_ARG;
    memcpy(tmp, b->radius, sizeof tmp);
    while (pos < len) {
        const char *ls = text + pos, *le, *q, *ns, *ne, *vs;
        ia_fix r;
        size_t nl;
        line++;
        while (pos < len && text[pos] != '\n') pos++;
        le = text + pos;
        if (pos < len) pos++;
        for (q = ls; q < le && *q != '#'; q++) {}
        le = q;
        while (ls < le && ia__r_space(*ls)) ls++;
        while (le > ls && ia__r_space(le[-1])) le--;
        if (ls == le) continue;
        if (le - ls > INVANIM_MAX_NAME + 64) goto bad;
        for (vs = le; vs > ls && !ia__r_space(vs[-1]); vs--) {}
        if (vs == ls) goto bad; /* one field only */
        ns = ls;
        for (ne = vs; ne > ns && ia__r_space(ne[-1]); ne--) {}
        nl = (size_t)(ne - ns);
        for (j = 0; j < s->njoints; j++)
            if (ia__r_name_is(s->j[j].name, ns, nl)) break;
        if (j == s->njoints) goto bad;
        if (!ia__r_number(vs, le, &r)) goto bad;
        tmp[j] = r;
    }
    memcpy(b->radius, tmp, sizeof tmp);
    return IA_OK;
bad:
    if (err_line) *err_line = line;
    return IA_ERR_FORMAT;
}

/* ---- capsules ---- */
void ia_render_clear(ia_image *target, int gray, int32_t *zbuf)
{
    int y;
    if (target && target->data) {
        uint8_t g = (uint8_t)(gray < 0 ? 0 : gray > 255 ? 255 : gray);
        for (y = 0; y < target->height; y++)
            memset(target->data + (size_t)y * (size_t)target->stride, g, (size_t)target->width);
    }
    if (target && zbuf) memset(zbuf, 0, IA_ZBUF_BYTES(target->width, target->height));
}

/* A world point in the camera frame, Q16 integers. */
static void ia__r_to_cam(const ia_camera *c, ia_vec3 p, int64_t out[3])
{
    ia_vec3 q = ia_xform_apply(&c->world_to_cam, p);
    out[0] = ia__r_q16(q.x);
    out[1] = ia__r_q16(q.y);
    out[2] = ia__r_q16(q.z);
}

typedef struct ia__r_cam {
    int64_t f16, cx16, cy16, invf; /* invf = 2^38 / f16: 1 / (f in Q8) in Q30 */
    int64_t cx8, cy8;
    int w, h;
} ia__r_cam;

/* Project a camera-frame point (z >= near): Q8 pixel coordinates; 0 when
 * it lands farther than the margin from the image. */
static int ia__r_project(const ia__r_cam *k, const int64_t p[3], int64_t *u8, int64_t *v8)
{
    int64_t u = k->cx16 + k->f16 * p[0] / p[2], v = k->cy16 + k->f16 * p[1] / p[2];
    if (u < -(int64_t)IA__R_MARGIN * 65536 || u > (int64_t)(k->w + IA__R_MARGIN) * 65536 ||
        v < -(int64_t)IA__R_MARGIN * 65536 || v > (int64_t)(k->h + IA__R_MARGIN) * 65536)
        return 0;
    *u8 = ia__rshift_round(u, 8);
    *v8 = ia__rshift_round(v, 8);
    return 1;
}

typedef struct ia__capsule {
    int64_t ua, va, dx, dy;   /* Q8 pixels: end a and b - a */
    int64_t ra, dr;           /* projected radius at a and its change to b, Q8 */
    int64_t wa, dw;           /* inverse depth (2^28 / z) at a and its change */
    int64_t rb;               /* projected radius at b */
    int64_t ba, db;           /* bulge factor (Q14) at a and its change */
    int64_t sa, sb;           /* the end spheres' bulge factors, Q14 */
    int64_t ig;               /* 1 / |(u - cx, v - cy, f) / f|^2 at the middle, Q14 */
    int64_t org[3];            /* end a as given (the parent node), camera frame, Q16 */
    int64_t gp[IA__R_WAVES][3]; /* texture phase (Q14 table steps) per camera unit, 2^20 */
    int32_t ph[IA__R_WAVES];   /* phase offsets, table steps */
} ia__capsule;

/* Set up a capsule from a to b (camera frame, Q16) of radius r16; rcl is
 * the camera -> texture frame rotation (Q14).  0 when not drawable. */
/* The bulge factor at an end p of a segment along d: the depth a ray
 * through p travels from the axis to the cylinder per unit radius, p_z /
 * (|p| sin alpha), alpha the angle between the ray and the axis (1 for a
 * bone across the view on the optical axis); at most 3 (a bone seen end-on
 * shows its caps).  Q14.  *sphere receives a sphere's factor, p_z / |p|. */
static int64_t ia__r_bulge(const int64_t p[3], const int64_t d[3], int64_t *sphere)
{
    ia_vec3 pv, dv, pu, du;
    ia_fix ca, sa, beta;
#ifdef INVANIM_FLOAT
    pv = ia_vec3_make((float)p[0] / 65536.0f, (float)p[1] / 65536.0f, (float)p[2] / 65536.0f);
    dv = ia_vec3_make((float)d[0] / 65536.0f, (float)d[1] / 65536.0f, (float)d[2] / 65536.0f);
#else
    pv = ia_vec3_make((ia_fix)p[0], (ia_fix)p[1], (ia_fix)p[2]);
    dv = ia_vec3_make((ia_fix)ia__r_clamp64(d[0], -INT32_MAX, INT32_MAX),
                      (ia_fix)ia__r_clamp64(d[1], -INT32_MAX, INT32_MAX),
                      (ia_fix)ia__r_clamp64(d[2], -INT32_MAX, INT32_MAX));
#endif
    *sphere = 16384;
    if (ia_vec3_normalize(pv, &pu) != IA_OK) return 16384;
    *sphere = (ia__r_q16(pu.z) + 2) >> 2;
    if (ia_vec3_normalize(dv, &du) != IA_OK) return *sphere;
    ca = ia_vec3_dot(pu, du);
    sa = ia_fix_sqrt(ia_fix_sub(IA_FIX_ONE, ia_fix_mul(ca, ca)));
    if (sa * 3 <= pu.z) return 3 * 16384;
    beta = ia_fix_div(pu.z, sa);
    return ia__r_clamp64((ia__r_q16(beta) + 2) >> 2, 0, 3 * 16384);
}

/* Projected radius of a sphere of radius r16 at camera point p (Q8
 * pixels): f r / sqrt(z^2 - r^2), the tangent cone's, not f r / z. */
static int64_t ia__r_rho(const ia__r_cam *k, const int64_t p[3], int64_t r16)
{
    int64_t zz = p[2] * p[2] - r16 * r16, q;
    if (zz <= 0) return -1;
    q = (int64_t)ia__isqrt64((uint64_t)zz);
    if (q < 1) q = 1;
    return ia__r_clamp64(k->f16 * r16 / q / 256, 0, (int64_t)1 << 21);
}

/* Set up a capsule from a to b (camera frame, Q16) of radius r16; rcl is
 * the camera -> texture frame rotation (Q14).  0 when not drawable. */
static int ia__r_capsule(const ia__r_cam *k, const int64_t a[3], const int64_t b[3], int64_t r16,
                         int32_t rcl[3][3], int node, ia__capsule *cp)
{
    int64_t ua, va, ub, vb, ra, rb, wa, wb, ba, bb, sa, sb, d[3], dl[3], o[3] = {0, 0, 0}, t;
    int i, m, swap;
    if (a[2] < IA__R_NEAR16 || b[2] < IA__R_NEAR16 || r16 <= 0) return 0;
    if (!ia__r_project(k, a, &ua, &va) || !ia__r_project(k, b, &ub, &vb)) return 0;
    ra = ia__r_rho(k, a, r16);
    rb = ia__r_rho(k, b, r16);
    if (ra < 0 || rb < 0) return 0; /* the camera is inside */
    wa = ((int64_t)1 << 44) / a[2];
    wb = ((int64_t)1 << 44) / b[2];
    for (i = 0; i < 3; i++) d[i] = b[i] - a[i];
    ba = ia__r_bulge(a, d, &sa);
    bb = ia__r_bulge(b, d, &sb);
    /* The texture: the segment in the texture frame, in radii (Q14). */
    for (i = 0; i < 3; i++)
        dl[i] = ia__r_clamp64((rcl[i][0] * d[0] + rcl[i][1] * d[1] + rcl[i][2] * d[2]) / r16,
                              -((int64_t)1 << 30), (int64_t)1 << 30);
    /* Degenerate on screen (shorter than a pixel): a sphere at the nearer
     * end, drawn as end a. */
    swap = (ub - ua) * (ub - ua) + (vb - va) * (vb - va) < 65536 ? rb > ra : 0;
    if (swap) {
        t = ua; ua = ub; ub = t;
        t = va; va = vb; vb = t;
        t = ra; ra = rb; rb = t;
        t = wa; wa = wb; wb = t;
        t = ba; ba = bb; bb = t;
        t = sa; sa = sb; sb = t;
        for (i = 0; i < 3; i++) { o[i] = dl[i]; dl[i] = -dl[i]; }
    }
    cp->ua = ua; cp->va = va; cp->dx = ub - ua; cp->dy = vb - va;
    cp->ra = ra; cp->rb = rb; cp->dr = rb - ra;
    cp->wa = wa; cp->dw = wb - wa;
    cp->ba = ba; cp->db = bb - ba;
    cp->sa = sa; cp->sb = sb;
    {
        int64_t f8 = k->f16 >> 8, um = (ua + ub) / 2 - (k->cx16 >> 8), vm = (va + vb) / 2 - (k->cy16 >> 8);
        cp->ig = f8 * f8 * 16384 / (f8 * f8 + um * um + vm * vm);
    }
    for (i = 0; i < 3; i++) cp->org[i] = a[i];
    for (i = 0; i < IA__R_WAVES; i++) {
        const int8_t *dir = ia__r_dirs[(node * 5 + i * 4 + 1) % 13];
        int nz = (dir[0] != 0) + (dir[1] != 0) + (dir[2] != 0);
        int64_t kv[3];
        for (m = 0; m < 3; m++) kv[m] = (int64_t)dir[m] * ia__r_wavenum[i] * ia__r_invlen[nz] / 16384;
        /* The phase of a camera point P is k . R_cl (P - a) / r: per camera
         * unit (Q16) g / r16, kept times 2^20 (below 2^36 for r16 >= 2^4). */
        for (m = 0; m < 3; m++)
            cp->gp[i][m] = (kv[0] * rcl[0][m] + kv[1] * rcl[1][m] + kv[2] * rcl[2][m]) * ((int64_t)1 << 20) / r16;
        cp->ph[i] = (node * 97 + i * 61) & 255;
    }
    (void)o;
    (void)dl;
    return 1;
}

/* floor(a / b), b != 0. */
static int64_t ia__r_fdiv(int64_t a, int64_t b)
{
    int64_t q = a / b;
    if ((a % b != 0) && ((a < 0) != (b < 0))) q--;
    return q;
}

static void ia__r_draw_capsule(const ia__r_cam *k, const ia__capsule *cp, unsigned flags,
                               ia_image *img, int32_t *zbuf)
{
    int64_t l2 = cp->dx * cp->dx + cp->dy * cp->dy, tsx = 0, rl = 0, x0f, x1f, y0f, y1f;
    int64_t ouc = cp->ua - k->cx8, ovc = cp->va - k->cy8; /* a from the principal point */
    int64_t qs = (((k->invf * k->invf) >> 16) * cp->ig) >> 14; /* Q14 of 1/(f8^2 |c|^2) scaled 2^44 */
    int x0, x1, y0, y1, x, y;
    x0f = IA__MIN(cp->ua - cp->ra, cp->ua + cp->dx - cp->rb);
    x1f = IA__MAX(cp->ua + cp->ra, cp->ua + cp->dx + cp->rb);
    y0f = IA__MIN(cp->va - cp->ra, cp->va + cp->dy - cp->rb);
    y1f = IA__MAX(cp->va + cp->ra, cp->va + cp->dy + cp->rb);
    if (x1f < 0 || y1f < 0 || x0f > (int64_t)(k->w - 1) * 256 || y0f > (int64_t)(k->h - 1) * 256)
        return;
    x0 = (int)IA__MAX(0, (x0f + 255) / 256);
    y0 = (int)IA__MAX(0, (y0f + 255) / 256);
    x1 = (int)IA__MIN(k->w - 1, x1f / 256);
    y1 = (int)IA__MIN(k->h - 1, y1f / 256);
    if (l2 < 65536) l2 = 0; /* a sphere at end a */
    if (l2) {
        tsx = cp->dx * 256 * 65536 / l2;
        rl = (IA__MAX(cp->ra, cp->rb) + 256) * (int64_t)ia__isqrt64((uint64_t)l2);
    }
    for (y = y0; y <= y1; y++) {
        int64_t py = (int64_t)y * 256 - cp->va, px, t;
        int xs = x0, xe = x1;
        uint8_t *row = img->data + (size_t)y * (size_t)img->stride;
        int32_t *zrow = zbuf + (size_t)y * (size_t)k->w;
        if (l2) {
            /* The row within the rectangle around the capsule: distance to
             * the axis line at most max(ra, rb) + 1, and along it within
             * that of the ends (X = x - ua, Q8; both bounds affine in X). */
            int64_t lo = -((int64_t)1 << 40), hi = (int64_t)1 << 40, c = py * cp->dx, e = py * cp->dy;
            if (cp->dy) {
                int64_t b0 = ia__r_fdiv(c - rl, cp->dy), b1 = ia__r_fdiv(c + rl, cp->dy);
                lo = IA__MAX(lo, IA__MIN(b0, b1));
                hi = IA__MIN(hi, IA__MAX(b0, b1) + 1);
            } else if (c > rl || c < -rl) {
                continue;
            }
            if (cp->dx) {
                int64_t b0 = ia__r_fdiv(-rl - e, cp->dx), b1 = ia__r_fdiv(l2 + rl - e, cp->dx);
                lo = IA__MAX(lo, IA__MIN(b0, b1));
                hi = IA__MIN(hi, IA__MAX(b0, b1) + 1);
            } else if (e < -rl || e > l2 + rl) {
                continue;
            }
            lo = ia__r_fdiv(lo + cp->ua + 255, 256);
            hi = ia__r_fdiv(hi + cp->ua, 256);
            if (lo > xs) xs = (int)IA__MIN(lo, (int64_t)x1 + 1);
            if (hi < xe) xe = (int)IA__MAX(hi, (int64_t)x0 - 1);
        }
        px = (int64_t)xs * 256 - cp->ua;
        t = l2 ? (px * cp->dx + py * cp->dy) * 65536 / l2 : -1; /* a sphere: the cap at a */
        for (x = xs; x <= xe; x++, px += 256, t += tsx) {
            int64_t tc = t < 0 ? 0 : t > 65536 ? 65536 : t;
            int64_t ex = px - ((tc * cp->dx) >> 16), ey = py - ((tc * cp->dy) >> 16);
            int64_t rho = cp->ra + ((tc * cp->dr) >> 16), d2 = ex * ex + ey * ey;
            int64_t irho, nx, ny, q, h, w, rf, yb, y2, beta, ndl, shade;
            int idx, gray;
            if (d2 >= rho * rho) continue;
            irho = (int64_t)(((uint32_t)1 << 30) / (uint32_t)rho); /* rho < 2^21 */
            nx = (ex * irho) >> 16;
            ny = (ey * irho) >> 16;
            q = ((int64_t)1 << 28) - nx * nx - ny * ny;
            if (q < 0) q = 0;
            idx = (int)(q >> 20);
            h = idx >= 256 ? 16384
                           : ia__r_sqrt_tab[idx] +
                                 (((ia__r_sqrt_tab[idx + 1] - ia__r_sqrt_tab[idx]) * (q & 0xFFFFF)) >> 20);
            /* Depth along the pixel's ray d = (u - cx, v - cy, f) / f, from
             * the axis point's ray c: the distance along the ray |c| z
             * cos(c, d) - r beta h, times d_z, is z (1 - y) with
             * y = (c.e + e.e) / |c|^2 + beta h rho / f to first order (e = d -
             * c); in inverse depth w / (1 - y) = w (1 + y + y^2 + y^3), the
             * error below 1e-4 of the depth for capsules under 6 degrees. */
            w = cp->wa + ((tc * cp->dw) >> 16);
            rf = (rho * k->invf) >> 16;
            if (rf > 16384) rf = 16384;
            q = (((((px + ouc) * ex + (py + ovc) * ey) >> 8) * qs) >> 22);
            beta = t < 0 ? cp->sa : t > 65536 ? cp->sb : cp->ba + ((tc * cp->db) >> 16);
            yb = ((((h * rf) >> 14) * beta) >> 14) + q;
            if (yb > 12288) yb = 12288;
            y2 = (yb * yb) >> 14;
            w += (w * (yb + y2 + ((y2 * yb) >> 14))) >> 14;
            /* Where two bones meet, their end spheres coincide: the caps
             * are put 0.1% back so the neighbour's side wins instead of
             * rounding noise. */
            if (t < 0 || t > 65536) w -= w >> 10;
            if (w > INT32_MAX) w = INT32_MAX;
            if (w <= zrow[x]) continue;
            zrow[x] = (int32_t)w;
            ndl = (IA__R_LX * nx + IA__R_LY * ny - IA__R_LZ * h) >> 14;
            if (ndl < 0) ndl = 0;
            /* 40..235; textured, mostly ambient light (180..235), so a
             * turning part keeps its brightness, as optical flow assumes. */
            shade = (flags & IA_RENDER_TEXTURED) ? 180 + ((55 * ndl) >> 14) : 40 + ((195 * ndl) >> 14);
            if (flags & IA_RENDER_TEXTURED) {
                /* The solid texture at the drawn surface point itself: P =
                 * z ((u - cx) / f, (v - cy) / f, 1) from the pixel's depth,
                 * so the pattern moves exactly as the part does, whatever
                 * its angle to the view (z Q16 below 2^31; x/z in Q20 below
                 * 2^30 within the 2048-pixel margin at f >= 8). */
                int64_t z = ((int64_t)1 << 44) / (w > 0 ? w : 1), dv[3], tex = 0, ph;
                int i;
                dv[0] = ((z * (((px + ouc) * k->invf) >> 10)) >> 20) - cp->org[0];
                dv[1] = ((z * (((py + ovc) * k->invf) >> 10)) >> 20) - cp->org[1];
                dv[2] = z - cp->org[2];
                for (i = 0; i < IA__R_WAVES; i++) {
                    ph = (cp->gp[i][0] * dv[0] + cp->gp[i][1] * dv[1] + cp->gp[i][2] * dv[2]) >> 20;
                    tex += ia__r_sin_tab[(((uint64_t)ph >> 14) + (uint64_t)cp->ph[i]) & 255u];
                }
                /* albedo 55..245 */
                gray = (int)((shade * (150 + ((tex * 3) >> 3))) >> 8);
            } else {
                gray = (int)shade;
            }
            row[x] = (uint8_t)(gray < 0 ? 0 : gray > 255 ? 255 : gray);
        }
    }
}

/* ---- stick figure ---- */
static void ia__r_plot(ia_image *img, int x, int y, int rad, uint8_t g)
{
    int i, j;
    for (j = -rad; j <= rad; j++)
        for (i = -rad; i <= rad; i++) {
            int px = x + i, py = y + j;
            if (rad > 1 && i * i + j * j > rad * rad + rad / 2) continue;
            if (px >= 0 && py >= 0 && px < img->width && py < img->height)
                img->data[(size_t)py * (size_t)img->stride + (size_t)px] = g;
        }
}

static void ia__r_line(ia_image *img, int64_t u0, int64_t v0, int64_t u1, int64_t v1, int rad,
                       uint8_t g)
{
    int64_t du = u1 - u0, dv = v1 - v0, n = IA__MAX(IA__ABS(du), IA__ABS(dv)) / 256 + 1, i;
    for (i = 0; i <= n; i++) {
        int64_t u = u0 + du * i / n, v = v0 + dv * i / n;
        ia__r_plot(img, (int)((u + 128) >> 8), (int)((v + 128) >> 8), rad, g);
    }
}

ia_status ia_render_body(const ia_skeleton *s, const ia_body_shape *b, const ia_xform *world,
                         const ia_camera *c, unsigned flags, ia_image *target, int32_t *zbuf)
{
    ia__r_cam k;
    int j, n;
    if (!s || !world || !c || !target || !target->data || s->njoints < 0 ||
        s->njoints > INVANIM_MAX_JOINTS || c->width <= 0 || c->height <= 0 ||
        target->width != c->width || target->height != c->height ||
        target->stride < target->width || c->width > IA__R_MAXDIM || c->height > IA__R_MAXDIM)
        return IA_ERR_ARG;
    if (!(flags & IA_RENDER_STICK) && (!b || !zbuf)) return IA_ERR_ARG;
    n = s->njoints;
    k.f16 = ia__r_q16(c->f);
    k.cx16 = ia__r_q16(c->cx);
    k.cy16 = ia__r_q16(c->cy);
    if (k.f16 < IA_RENDER_MIN_F * 65536) return IA_ERR_ARG; /* f >= 8 pixels */
    k.invf = ((int64_t)1 << 38) / k.f16;
    k.cx8 = ia__rshift_round(k.cx16, 8);
    k.cy8 = ia__rshift_round(k.cy16, 8);
    k.w = c->width;
    k.h = c->height;
    if (flags & IA_RENDER_STICK) {
        int64_t u[INVANIM_MAX_JOINTS], v[INVANIM_MAX_JOINTS];
        uint8_t ok[INVANIM_MAX_JOINTS];
        int pass, rootkids = 0;
        for (j = 0; j < n; j++) {
            int64_t p[3];
            ia__r_to_cam(c, world[j].t, p);
            ok[j] = (uint8_t)(p[2] >= IA__R_NEAR16 && ia__r_project(&k, p, &u[j], &v[j]));
            rootkids += s->j[j].parent == 0;
        }
        /* A placement root (a root with a single child above a body that
         * branches, as ia_body_shape_default has it: Bandai Namco's
         * joint_Root left on the floor while the hips move) is no body
         * part: neither its dot nor the line to its child. */
        if (n > 1 && s->j[0].parent < 0 && rootkids == 1 && ia__skeleton_branches(s)) ok[0] = 0;
        /* A black outline first, then the white lines and dots over it. */
        for (pass = 0; pass < 2; pass++) {
            for (j = 0; j < n; j++) {
                int p = s->j[j].parent;
                if (p >= 0 && ok[j] && ok[p])
                    ia__r_line(target, u[p], v[p], u[j], v[j], pass ? 0 : 1, pass ? 255 : 0);
            }
            for (j = 0; j < n; j++)
                if (ok[j] && !s->j[j].end_site)
                    ia__r_plot(target, (int)((u[j] + 128) >> 8), (int)((v[j] + 128) >> 8),
                               pass ? 2 : 3, pass ? 255 : 0);
        }
        return IA_OK;
    }
    {
        /* Front to back (by the nearer end), so hidden pixels fail the
         * depth test before they are shaded. */
        int32_t key[INVANIM_MAX_JOINTS], zc[INVANIM_MAX_JOINTS];
        int16_t order[INVANIM_MAX_JOINTS];
        int cnt = 0, i2;
        ia_rot3 wt;
        ia_rot3_transpose(&c->world_to_cam.r, &wt);
        for (j = 0; j < n; j++) {
            int64_t pc[3];
            ia__r_to_cam(c, world[j].t, pc);
            zc[j] = (int32_t)pc[2];
        }
        for (j = 0; j < n; j++) {
            int p = s->j[j].parent;
            int32_t kz;
            if (p < 0 || p >= n || b->radius[j] <= 0) continue;
            kz = IA__MIN(zc[j], zc[p]);
            for (i2 = cnt; i2 > 0 && key[i2 - 1] > kz; i2--) {
                key[i2] = key[i2 - 1];
                order[i2] = order[i2 - 1];
            }
            key[i2] = kz;
            order[i2] = (int16_t)j;
            cnt++;
        }
        for (i2 = 0; i2 < cnt; i2++) {
            int p, a, m;
            int64_t pa[3], pb[3];
            int32_t rcl[3][3];
            ia_rot3 r;
            ia__capsule cp;
            j = order[i2];
            p = s->j[j].parent;
            ia__r_to_cam(c, world[p].t, pa);
            ia__r_to_cam(c, world[j].t, pb);
            /* camera -> parent frame: R_p^T W^T. */
            ia_rot3_transpose(&world[p].r, &r);
            ia_rot3_mul(&r, &wt, &r);
            for (a = 0; a < 3; a++)
                for (m = 0; m < 3; m++) rcl[a][m] = ia__r_q14(r.m[a][m]);
            if (!ia__r_capsule(&k, pa, pb, ia__r_q16(b->radius[j]), rcl, j, &cp)) continue;
            ia__r_draw_capsule(&k, &cp, flags, target, zbuf);
        }
    }
    return IA_OK;
}
/* ========================================================================
 * 11. Keyframe fitting from 2-D joints
 *
 * The keyframes of the paper's chapter 3, which it fits by hand; here the same fit is a
 * damped least-squares solve (Levenberg-Marquardt) of the reprojection
 * error of the observed nodes, over the ia_pose_dofs parameters: the
 * root's translation and, per part with rotation channels, an increment w
 * in its own moving frame (eq. (2): R <- R exp(w)), so no step meets
 * gimbal lock.  Residuals, all in pixels (r = target - prediction):
 *  - data: (u, v) observed minus projected, 2 per observation, with the
 *    camera's point Jacobian (section 9);
 *  - per rotation block, the prior toward the initial pose, prior_weight
 *    times d = log(R_init^T R), and the joint-limit cone, limit_weight
 *    times (|d| - limit_angle) where positive; both are linearised with
 *    d(w) ~ d + w (the Gauss-Newton approximation of log's Jacobian, exact
 *    at d = 0; the cost itself is always evaluated exactly, so the LM
 *    acceptance test stays honest);
 *  - the root's depth: depth_weight times (z . (t - t_init)) / z_init with
 *    z the camera's viewing axis and z_init the root's initial depth.
 * Depth flips (ia__fit_flip): after the solve, each bone from node j to
 * its only child, with an observation at or below the child and tilted by
 * more than asin(1/4) out of the plane through j perpendicular to the ray
 * to j, is mirrored through that plane (j turned by twice the tilt about
 * bone x ray, the child counter-rotated so the bones below keep their
 * world directions: to first order the image does not change), refined by
 * up to flip_iters LM trials and kept when the total cost is lower.  On the
 * test's real clips this removes the legs LM had left bent the wrong way in
 * depth (a 25%-of-height foot error), and every fit then ends within 1% of
 * the cost the same priors reach when LM starts at the true pose.
 * Depth search (ia__fit_depth_score): the lowest cost is not the likeliest
 * distance.  Moving the body toward the camera lets every bone near the
 * image plane tilt out of it, which shortens its image whichever way it
 * turns, so noise and the init's perturbation that shorten a bone are
 * absorbed while those that lengthen one are not: the solve ends closer
 * than the truth (on the test clips by up to 7% of the height).  Scoring
 * each distance by the likelihood with the other parameters integrated out
 * (Laplace: cost / 2 sigma^2 + log det(A) / 2) counts that at the closer
 * distance those tilts are pinned by the data, where nearer the truth
 * they are free.  sigma is noise_px, or the solve's RMS residual.
 * Every block of 3 columns (root translation, then each rotation) thus
 * adds wd^2 I + q q^T to the normal matrix: wd the prior weight, q the
 * rank-one limit or depth direction.
 *
 * Scaling for Q16.16: pixels per radian and pixels per unit differ by
 * orders of magnitude, so the normal equations A = J^T J + priors are
 * Jacobi-scaled, A' = D^-1 A D^-1 with D = sqrt(diag A): A' has a unit
 * diagonal and |A'_kl| <= 1 (Cauchy-Schwarz, A is positive semidefinite),
 * and g' = D^-1 J^T r is bounded by the residual norm in pixels.  Every
 * entry of A and g is one 64-bit accumulation of exact Q32.32 products
 * (J entries below 2^13 px/rad keep 2 * nobs rows of products below 2^62;
 * past that the build reports IA_ERR_OVERFLOW), divided once.  The
 * Marquardt damping lambda is added to A''s unit diagonal and kept in
 * [1/512, 64], the system solved times 256 (see IA__FIT_SL) so every
 * Cholesky pivot stays above the fixed build's rounding-noise test.  A
 * column that is numerically zero (an unobserved twist) gets D floored at
 * 1/64 of its kind's largest, so its noise cannot make a step.  The solved
 * y = D delta is the step's effect in pixels: the step tolerance is in
 * pixels too.  The cost is summed in int64 Q16 px^2 (fixed) or double.
 * ====================================================================== */

typedef struct ia__fit_blk {
    ia_fix wd;      /* prior weight on the block's diagonal */
    ia_fix rd[3];   /* its residual, -wd d */
    ia_fix q[3];    /* rank-one Jacobian row (limit or depth), 0 when off */
    ia_fix rq;      /* its residual */
} ia__fit_blk;

#ifdef INVANIM_FLOAT
typedef double ia__fcost;
static ia__fcost ia__fit_sq(ia_fix r) { return (double)r * (double)r; }
#else
typedef int64_t ia__fcost; /* px^2, Q16; a term is below 2^46, sums far below 2^63 */
static ia__fcost ia__fit_sq(ia_fix r) { return ia__rshift_round((int64_t)r * r, 16); }
#endif

/* An extra prior (section 22's motion-database prior): fn, given the pose
 * q, fills tgt[j] (the local rotation node j is pulled toward) and w[j]
 * (its weight, px per radian; 0: none) for every node.  NULL in
 * ia_fit_pose, which then runs exactly as without it. */
typedef struct ia__fit_hook {
    void (*fn)(void *ctx, const ia_skeleton *s, const ia_pose *q);
    void *ctx;
    const ia_rot3 *tgt;
    const ia_fix *w;
} ia__fit_hook;

typedef struct ia__fit {
    const ia_skeleton *s;
    const ia__fit_hook *hook;
    const ia_camera *c;
    const ia_fit_obs *obs;
    int nobs, n, nb, fit_trans;
    ia_fit_params p;
    int16_t dof[INVANIM_MAX_JOINTS];
    int16_t rcol[INVANIM_MAX_JOINTS]; /* first rotation column of node j, -1 if none */
    ia_vec3 zaxis;                    /* the camera's viewing axis in world coordinates */
    ia_fix wz;                        /* depth_weight / z_init, px per unit */
    int pin;                          /* depth search: root depth held at dz_pin */
    ia_fix dz_pin, wz_pin;            /* target offset along zaxis; its weight */
    ia__fcost weak;                   /* the depth prior's cost, when pinned */
    ia_fix sig;                       /* the noise the search assumes, px */
    ia_fix z0;                        /* the prior root's camera depth (0: none) */
    ia_xform *world;
    ia_pose *prior, *trial, *cand;
    ia__fit_blk *blk, *tblk;
    ia_fix *jac, *res, *a, *m, *g, *y, *d;
} ia__fit;

void ia_fit_default_params(ia_fit_params *p)
{
    if (!p) return;
    p->max_iters = 200;
    p->lambda = IA_FIX(0.125);
    p->prior_weight = IA_FIX(8.0);
    p->limit_angle = IA_FIX(0.78539816339744831);
    p->limit_weight = IA_FIX(64.0);
    p->depth_weight = IA_FIX(32.0);
    p->max_step = IA_FIX(0.5);
    p->step_tol = IA_FIX(1.0 / 256.0);
    p->flip_iters = 40;
    p->depth_evals = 0;
    p->depth_step = IA_FIX(1.0 / 128.0);
    p->noise_px = 0;
}

size_t ia_fit_work_bytes(const ia_skeleton *s, int nobs)
{
    int n;
    if (!s || nobs < 1 || s->njoints < 1 || s->njoints > INVANIM_MAX_JOINTS) return 0;
    n = ia_pose_dofs(s, NULL);
    return IA_FIT_WORK_BYTES(nobs, n);
}

/* d = log(R0^T R): the rotation from the initial pose, in the part's frame. */
static ia_vec3 ia__fit_dev(const ia_rot3 *r0, const ia_rot3 *r)
{
    ia_rot3 t, e;
    ia_rot3_transpose(r0, &t);
    ia_rot3_mul(&t, r, &e);
    return ia_rot3_to_rotvec(&e);
}

/* The hook's prior: per node with a weight w, the residual -w log(T^T R)
 * toward its target T, merged into the block's prior toward the initial
 * pose as the one quadratic the linearisation sees (weight sqrt(wd^2 +
 * w^2), residual (wd rd + w r) / that: the same normal-equation rows as
 * the two terms).  Returns the cost the merge leaves out, so the total
 * stays the exact sum of both terms' squares. */
static ia__fcost ia__fit_eval_hook(ia__fit *f, const ia_pose *q, ia__fit_blk *blk)
{
    ia__fcost corr = 0;
    int j, e;
    f->hook->fn(f->hook->ctx, f->s, q);
    for (j = 0; j < f->s->njoints; j++) {
        ia__fit_blk *k;
        ia_vec3 dv;
        ia_fix w = f->hook->w[j], r[3], we;
        if (f->rcol[j] < 0 || w <= 0) continue;
        k = &blk[f->rcol[j] / 3];
        dv = ia__fit_dev(&f->hook->tgt[j], &q->rot[j]);
        r[0] = -ia_fix_mul(w, dv.x);
        r[1] = -ia_fix_mul(w, dv.y);
        r[2] = -ia_fix_mul(w, dv.z);
        we = ia_fix_sqrt(ia_fix_add(ia_fix_mul(k->wd, k->wd), ia_fix_mul(w, w)));
        if (we <= 0) continue;
        for (e = 0; e < 3; e++) {
            ia_fix m;
#ifdef INVANIM_FLOAT
            m = (k->wd * k->rd[e] + w * r[e]) / we;
#else
            m = ia__sat32((((int64_t)k->wd * k->rd[e] + (int64_t)w * r[e])) / we);
#endif
            corr += ia__fit_sq(k->rd[e]) + ia__fit_sq(r[e]) - ia__fit_sq(m);
            k->rd[e] = m;
        }
        k->wd = we;
    }
    return corr;
}

/* Forward kinematics, residuals and prior blocks of pose q; the data cost
 * and the total.  0 when an observed node is not in front of the camera. */
static int ia__fit_eval(ia__fit *f, const ia_pose *q, ia__fit_blk *blk, ia__fcost *data,
                        ia__fcost *total)
{
    const ia_fit_params *p = &f->p;
    ia__fcost dc = 0, tc;
    int i, j, b;
    ia_fk(f->s, q, f->world);
    for (i = 0; i < f->nobs; i++) {
        ia_fix u, v;
        if (!ia_camera_project(f->c, f->world[f->obs[i].joint].t, &u, &v, NULL)) return 0;
        f->res[2 * i] = ia_fix_sub(f->obs[i].u, u);
        f->res[2 * i + 1] = ia_fix_sub(f->obs[i].v, v);
        dc += ia__fit_sq(f->res[2 * i]) + ia__fit_sq(f->res[2 * i + 1]);
    }
    for (b = 0; b < f->nb; b++) {
        ia__fit_blk *k = &blk[b];
        k->wd = 0;
        k->rd[0] = k->rd[1] = k->rd[2] = 0;
        k->q[0] = k->q[1] = k->q[2] = 0;
        k->rq = 0;
    }
    f->weak = 0;
    if (f->fit_trans) {
        ia_fix dz = ia_vec3_dot(f->zaxis, ia_vec3_sub(q->pos[0], f->prior->pos[0]));
        ia_fix wz = f->pin ? f->wz_pin : f->wz;
        blk[0].q[0] = ia_fix_mul(wz, f->zaxis.x);
        blk[0].q[1] = ia_fix_mul(wz, f->zaxis.y);
        blk[0].q[2] = ia_fix_mul(wz, f->zaxis.z);
        blk[0].rq = -ia_fix_mul(wz, f->pin ? ia_fix_sub(dz, f->dz_pin) : dz);
        if (f->pin) f->weak = ia__fit_sq(ia_fix_mul(f->wz, dz));
    }
    for (j = 0; j < f->s->njoints; j++) {
        ia__fit_blk *k;
        ia_vec3 dv;
        ia_fix nd;
        if (f->rcol[j] < 0) continue;
        k = &blk[f->rcol[j] / 3];
        dv = ia__fit_dev(&f->prior->rot[j], &q->rot[j]);
        k->wd = p->prior_weight;
        k->rd[0] = -ia_fix_mul(p->prior_weight, dv.x);
        k->rd[1] = -ia_fix_mul(p->prior_weight, dv.y);
        k->rd[2] = -ia_fix_mul(p->prior_weight, dv.z);
        nd = ia_vec3_norm(dv);
        if (nd > p->limit_angle && p->limit_weight > 0) {
            ia_vec3 un;
            if (ia_vec3_normalize(dv, &un) == IA_OK) {
                k->q[0] = ia_fix_mul(p->limit_weight, un.x);
                k->q[1] = ia_fix_mul(p->limit_weight, un.y);
                k->q[2] = ia_fix_mul(p->limit_weight, un.z);
                k->rq = -ia_fix_mul(p->limit_weight, ia_fix_sub(nd, p->limit_angle));
            }
        }
    }
    tc = dc;
    for (b = 0; b < f->nb; b++)
        tc += ia__fit_sq(blk[b].rd[0]) + ia__fit_sq(blk[b].rd[1]) + ia__fit_sq(blk[b].rd[2]) +
              ia__fit_sq(blk[b].rq);
    if (f->hook) tc += ia__fit_eval_hook(f, q, blk);
    *data = dc;
    *total = tc;
    return 1;
}

/* The scaled normal matrix is stored times 2^IA__FIT_SL (its diagonal is
 * 256, not 1): the fixed build's Cholesky refuses pivots below 2^-10
 * sqrt((j+1) a_jj) absolute, which relative to a unit diagonal would be 1%
 * and forbid light damping; at 256 it is 0.06%, so lambda may go down to
 * 1/512 (pivots >= 256 lambda = 0.5 > 0.16) and the weakly observed
 * directions converge in tens of steps rather than hundreds. */
#define IA__FIT_SL 8
#ifdef INVANIM_FLOAT
static ia_fix ia__fit_ratio(ia__acc num, ia_fix dk, ia_fix dl)
{
    return (ia_fix)(num * (double)(1 << IA__FIT_SL) / ((double)dk * (double)dl));
}
#else
/* 2^SL num (Q32.32) / (dk dl) (Q16 each, so their product is Q32.32), in
 * Q16; |num| <= dk dl (Cauchy-Schwarz) keeps the shifted numerator small
 * when the denominator is. */
static ia_fix ia__fit_ratio(ia__acc num, ia_fix dk, ia_fix dl)
{
    int64_t den = (int64_t)dk * dl;
    if (den >= ((int64_t)1 << 40)) return ia__div64_q16(num, den >> IA__FIT_SL);
    return ia__div64_q16(num * (1 << IA__FIT_SL), den);
}
#endif

/* The Jacobi-scaled normal equations at the current pose (f->world and
 * f->res hold its FK and residuals): a = A', g = g', d = D. */
static ia_status ia__fit_linearise(ia__fit *f)
{
    const int n = f->n, rows = 2 * f->nobs;
    int i, k, l, ovf = 0;
    for (i = 0; i < f->nobs; i++) {
        int jt = f->obs[i].joint;
        ia_fix *row = f->jac + (size_t)2 * i * n;
        ia_status st = ia_camera_point_jacobian(f->c, f->s, f->world, jt, f->world[jt].t, f->dof,
                                                n, row);
        if (st) return st; /* OVERFLOW (ARG cannot happen: every node is in front) */
        if (!f->fit_trans) row[0] = row[1] = row[2] = row[n] = row[n + 1] = row[n + 2] = 0;
    }
    /* A_kl accumulated exactly, plus the block priors wd^2 I + q q^T. */
    for (k = 0; k < n; k++) {
        const ia__fit_blk *bk = &f->blk[k / 3];
        ia__acc v = -ia__dot_sub(IA__ACC_ZERO, f->jac + k, n, f->jac + k, n, rows, &ovf);
        v = ia__acc_add(v, ia__prod(bk->wd, bk->wd), &ovf);
        v = ia__acc_add(v, ia__prod(bk->q[k % 3], bk->q[k % 3]), &ovf);
        f->d[k] = ia__acc_sqrt(v);
    }
    /* Floor each D at 1/64 of the largest of its kind (translation columns
     * in px per unit, rotation columns in px per radian): a column that is
     * only rounding noise (the twist of a bone observed at its end alone)
     * has g and A entries of noise, whose ratio would be a wild step; the
     * floor damps it by lambda (D_max / 64)^2, which the columns it applies
     * to barely feel (they move no projection by D_max / 64 px per unit). */
    {
        ia_fix dmax[2] = {0, 0};
        for (k = 0; k < n; k++) dmax[k >= 3] = IA__MAX(dmax[k >= 3], f->d[k]);
        for (k = 0; k < n; k++) {
            ia_fix lo = dmax[k >= 3] / 64;
            if (lo <= 0) lo = IA_FIX_ONE; /* all-zero kind: its steps are 0 */
            if (f->d[k] < lo) f->d[k] = lo;
        }
    }
    for (k = 0; k < n; k++) {
        const ia__fit_blk *bk = &f->blk[k / 3];
        for (l = 0; l <= k; l++) {
            ia__acc w = -ia__dot_sub(IA__ACC_ZERO, f->jac + k, n, f->jac + l, n, rows, &ovf);
            if (k / 3 == l / 3) {
                if (k == l) w = ia__acc_add(w, ia__prod(bk->wd, bk->wd), &ovf);
                w = ia__acc_add(w, ia__prod(bk->q[k % 3], bk->q[l % 3]), &ovf);
            }
            f->a[(size_t)k * n + l] = ia__fit_ratio(w, f->d[k], f->d[l]);
        }
    }
    for (k = 0; k < n; k++) {
        const ia__fit_blk *bk = &f->blk[k / 3];
        ia__acc v = -ia__dot_sub(IA__ACC_ZERO, f->jac + k, n, f->res, 1, rows, &ovf);
        v = ia__acc_add(v, ia__prod(bk->wd, bk->rd[k % 3]), &ovf);
        v = ia__acc_add(v, ia__prod(bk->q[k % 3], bk->rq), &ovf);
        f->g[k] = ia__acc_div(v, f->d[k], &ovf);
    }
    return ovf ? IA_ERR_OVERFLOW : IA_OK;
}

static ia_fix ia__fit_rms(ia__fcost dc, int nobs)
{
#ifdef INVANIM_FLOAT
    return (ia_fix)sqrt(dc / (double)nobs);
#else
    int64_t mean = dc / nobs; /* Q16 px^2 */
    uint64_t r;
    if (mean >= ((int64_t)1 << 46)) return IA_FIX_MAX;
    r = ia__isqrt64((uint64_t)mean << 16);
    return (ia_fix)r;
#endif
}

#define IA__FIT_LAMBDA_MIN IA_FIX(1.0 / 512.0)
#define IA__FIT_LAMBDA_MAX IA_FIX(64.0) /* times 2^SL stays in Q16 */
#define IA__FIT_FLIP_MIN IA_FIX(0.25) /* sine of the least tilt worth a flip */
#define IA__FIT_PIN IA_FIX(2048.0)    /* px per relative depth: the search's pin */

/* Levenberg-Marquardt from pose x (updated in place to the best pose
 * reached) for at most max_iters trials; dc and tc receive its data and
 * total cost, *iters the trials used, *converged 1 when the step or the
 * cost stopped changing.  0 when x itself cannot be evaluated (a node
 * behind the camera). */
static ia_status ia__fit_lm(ia__fit *f, ia_pose *x, int max_iters, ia__fcost *dcp, ia__fcost *tcp,
                            int *iters, int *convp)
{
    const ia_skeleton *s = f->s;
    ia__fcost dc, tc, tdc, ttc;
    ia_fix lambda, gmax;
    ia_status st = IA_OK;
    int i, j, k, sh, iter = 0, converged = 0, relin = 1;
    if (!ia__fit_eval(f, x, f->blk, &dc, &tc)) return IA_ERR_ARG;
    lambda = IA__MAX(f->p.lambda, IA__FIT_LAMBDA_MIN);
    lambda = IA__MIN(lambda, IA__FIT_LAMBDA_MAX);
    while (iter < max_iters) {
        ia_fix ymax = 0, smax = 0;
        if (relin) {
            /* f->world and f->res are the current pose's here (the first
             * evaluation, or the trial just accepted). */
            st = ia__fit_linearise(f);
            if (st) break;
            relin = 0;
        }
        /* (2^SL (A' + lambda I)) y'' = 2^sh g', with sh <= SL as large as
         * keeps the right side below 2^14 px: y = 2^(SL - sh) y''. */
        gmax = 0;
        for (k = 0; k < f->n; k++) {
            for (i = 0; i <= k; i++) f->m[(size_t)k * f->n + i] = f->a[(size_t)k * f->n + i];
            f->m[(size_t)k * f->n + k] = ia_fix_add(f->m[(size_t)k * f->n + k], lambda * (1 << IA__FIT_SL));
            gmax = IA__MAX(gmax, ia_fix_abs(f->g[k]));
        }
        for (sh = IA__FIT_SL; sh > 0 && gmax >= IA_FIX(16384.0) / (1 << sh); sh--) {}
        for (k = 0; k < f->n; k++) f->y[k] = f->g[k] * (1 << sh);
        st = ia_chol_factor(f->m, f->n);
        if (st == IA_OK) st = ia_chol_solve(f->m, f->n, f->y, f->y);
        if (st == IA_OK && sh < IA__FIT_SL)
            for (k = 0; k < f->n; k++) f->y[k] = ia_fix_mul(f->y[k], ia_fix_from_int(1 << (IA__FIT_SL - sh)));
        if (st) {
            if (lambda >= IA__FIT_LAMBDA_MAX) break;
            lambda = IA__MIN(ia_fix_mul(lambda, IA_FIX(4.0)), IA__FIT_LAMBDA_MAX);
            st = IA_OK;
            iter++;
            continue;
        }
        for (k = 0; k < f->n; k++) ymax = IA__MAX(ymax, ia_fix_abs(f->y[k]));
        if (ymax <= f->p.step_tol) { converged = 1; break; }
        iter++;
        /* delta = D^-1 y, capped so no part turns by more than max_step. */
        for (k = 0; k < f->n; k++) f->y[k] = ia_fix_div(f->y[k], f->d[k]);
        for (j = 0; j < s->njoints; j++) {
            int cc = f->rcol[j];
            if (cc >= 0) smax = IA__MAX(smax, ia_vec3_norm(ia_vec3_make(f->y[cc], f->y[cc + 1], f->y[cc + 2])));
        }
        if (smax > f->p.max_step && f->p.max_step > 0) {
            ia_fix sc = ia_fix_div(f->p.max_step, smax);
            for (k = 0; k < f->n; k++) f->y[k] = ia_fix_mul(f->y[k], sc);
        }
        *f->trial = *x;
        for (j = 0; j < s->njoints; j++) {
            int cc = f->rcol[j];
            ia_vec3 wv = ia_vec3_make(0, 0, 0), dt = ia_vec3_make(0, 0, 0);
            if (j == 0 && f->fit_trans) dt = ia_vec3_make(f->y[0], f->y[1], f->y[2]);
            if (cc >= 0) wv = ia_vec3_make(f->y[cc], f->y[cc + 1], f->y[cc + 2]);
            if (cc >= 0 || (j == 0 && f->fit_trans)) ia_pose_apply_increment(f->trial, j, wv, dt);
        }
        if (ia__fit_eval(f, f->trial, f->tblk, &tdc, &ttc) && ttc < tc) {
            *x = *f->trial;
            for (k = 0; k < f->nb; k++) f->blk[k] = f->tblk[k];
            dc = tdc;
            tc = ttc;
            relin = 1;
            lambda = IA__MAX(ia_fix_div(lambda, IA_FIX(4.0)), IA__FIT_LAMBDA_MIN);
        } else {
            if (lambda >= IA__FIT_LAMBDA_MAX) { converged = 1; break; } /* no descent left */
            lambda = IA__MIN(ia_fix_mul(lambda, IA_FIX(4.0)), IA__FIT_LAMBDA_MAX);
        }
    }
    *dcp = dc;
    *tcp = tc;
    *iters = iter;
    *convp = converged;
    return st;
}

/* The depth flip of the bone from node j to its only child ch: the
 * rotation turning the bone into its mirror image in the plane through
 * node j perpendicular to the viewing ray (same image to first order),
 * applied to j, with ch counter-rotated so every bone below keeps its
 * world direction.  0 when the bone is too close to that plane (or along
 * the ray) for the flip to matter; else cand = x flipped. */
static int ia__fit_flip(const ia__fit *f, const ia_pose *x, int j, int ch, ia_vec3 eye,
                        ia_pose *cand)
{
    const ia_xform *wj = &f->world[j];
    ia_vec3 dh, ray, cr, w;
    ia_fix sb, cb, ang;
    ia_rot3 rt, e;
    if (ia_vec3_normalize(ia_vec3_sub(f->world[ch].t, wj->t), &dh) != IA_OK) return 0;
    if (ia_vec3_normalize(ia_vec3_sub(wj->t, eye), &ray) != IA_OK) return 0;
    sb = ia_vec3_dot(dh, ray); /* sine of the bone's tilt out of that plane */
    cr = ia_vec3_cross(dh, ray);
    cb = ia_vec3_norm(cr);
    if (ia_fix_abs(sb) < IA__FIT_FLIP_MIN || cb < IA_FIX(1.0 / 64.0)) return 0;
    /* Turning dh about dh x ray by t moves it toward the ray: t = -2 tilt. */
    ang = -2 * ia_fix_atan2(sb, cb);
    w = ia_vec3_scale(cr, ia_fix_div(ang, cb));
    ia_rot3_transpose(&wj->r, &rt);
    w = ia_rot3_apply(&rt, w); /* in j's moving frame */
    *cand = *x;
    ia_pose_apply_increment(cand, j, w, ia_vec3_make(0, 0, 0));
    if (f->s->j[ch].has_rot) {
        ia_rot3_from_rotvec(&e, ia_vec3_scale(w, -IA_FIX_ONE));
        ia_rot3_mul(&e, &cand->rot[ch], &cand->rot[ch]);
        ia_rot3_orthonormalize(&cand->rot[ch]);
    }
    return 1;
}

/* The depth search's score of pose x, refined by LM with the root's depth
 * held at f->dz_pin: minus the log of the marginal likelihood of that
 * depth in Laplace's approximation, cost / (2 noise^2) + log det(A) / 2,
 * A the Gauss-Newton normal matrix of every other parameter (the pin's own
 * stiff row is the same at every depth).  A depth where the bones must
 * tilt out of the image plane to fit pins those tilts (a large det); one
 * where they lie in it leaves them free: the cost alone cannot see that,
 * and so drifts toward the camera.  In Q16 nats (fixed) or nats. */
static ia_status ia__fit_depth_score(ia__fit *f, ia_pose *x, ia__fcost *score, int *trials)
{
    ia__fcost dc, tc, pinc, ld = 0;
    int it = 0, conv, k;
    ia_status st;
    f->dz_pin = ia_vec3_dot(f->zaxis, ia_vec3_sub(x->pos[0], f->prior->pos[0])); /* x's own depth */
    st = ia__fit_lm(f, x, f->p.flip_iters > 0 ? f->p.flip_iters : 40, &dc, &tc, &it, &conv);
    *trials += it;
    if (st) return st;
    if (!ia__fit_eval(f, x, f->blk, &dc, &tc)) return IA_ERR_ARG;
    pinc = ia__fit_sq(f->blk[0].rq);
    st = ia__fit_linearise(f);
    if (st) return st;
    for (k = 0; k < f->n; k++) {
        int l;
        for (l = 0; l <= k; l++) f->m[(size_t)k * f->n + l] = f->a[(size_t)k * f->n + l];
        f->m[(size_t)k * f->n + k] = ia_fix_add(f->m[(size_t)k * f->n + k], IA__FIT_LAMBDA_MIN * (1 << IA__FIT_SL));
    }
    st = ia_chol_factor(f->m, f->n);
    if (st) return st;
    /* log det A = 2 sum log L''_kk - n SL log 2 + 2 sum log D_k; the
     * constant drops out of every comparison. */
    for (k = 0; k < f->n; k++) {
#ifdef INVANIM_FLOAT
        ld += log((double)f->m[(size_t)k * f->n + k]) + log((double)f->d[k]);
#else
        ld += (ia__fcost)ia_fix_log(f->m[(size_t)k * f->n + k]) + ia_fix_log(f->d[k]);
#endif
    }
    tc = tc - pinc + f->weak;
    {
        ia_fix sg = f->sig;
#ifdef INVANIM_FLOAT
        *score = tc / (2.0 * (double)sg * (double)sg) + ld;
#else
        int64_t s2 = (int64_t)sg * sg >> 16; /* Q16 px^2 */
        if (s2 < 1) s2 = 1;
        *score = tc * 32768 / s2 + ld;
#endif
    }
    return IA_OK;
}

/* x moved along the ray from eye through its root by the relative
 * distance sh (the image of the root stays; every node's image scales). */
static void ia__fit_depth_move(const ia_pose *from, ia_vec3 eye, ia_fix sh, ia_pose *x)
{
    ia_vec3 d = ia_vec3_sub(from->pos[0], eye);
    *x = *from;
    x->pos[0] = ia_vec3_add(from->pos[0], ia_vec3_scale(d, sh));
}

/* ia_fit_pose with a hook (NULL: none). */
static ia_status ia__fit_pose_run(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                                  const ia_pose *init, const ia_fit_params *p, void *work, size_t work_bytes,
                                  ia_pose *out, ia_fit_report *rep, const ia__fit_hook *hook);

ia_status ia_fit_pose(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                      const ia_pose *init, const ia_fit_params *p, void *work, size_t work_bytes,
                      ia_pose *out, ia_fit_report *rep)
{
    return ia__fit_pose_run(s, c, obs, nobs, init, p, work, work_bytes, out, rep, NULL);
}

static ia_status ia__fit_pose_run(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                                  const ia_pose *init, const ia_fit_params *p, void *work, size_t work_bytes,
                                  ia_pose *out, ia_fit_report *rep, const ia__fit_hook *hook)
{
    ia__fit f;
    ia__fcost dc, tc;
    ia_status st = IA_OK;
    int i, j, iter = 0, converged = 0, nflip = 0, ftrials = 0, dtrials = 0;
    ia_fix dshift = 0;
    unsigned char *w;
    size_t need, nn;

    if (rep) { rep->iters = 0; rep->converged = 0; rep->rms_init_px = 0; rep->rms_px = 0; rep->flips = 0; rep->flip_trials = 0; rep->depth_trials = 0; rep->depth_shift = 0; }
    if (!s || !c || !obs || !init || !work || !out || nobs < 1 || s->njoints < 1 ||
        s->njoints > INVANIM_MAX_JOINTS)
        return IA_ERR_ARG;
    for (i = 0; i < nobs; i++)
        if (obs[i].joint < 0 || obs[i].joint >= s->njoints) return IA_ERR_ARG;
    f.n = ia_pose_dofs(s, f.dof);
    if (f.n > INVANIM_MAX_DOF) return IA_ERR_CAPACITY;
    need = IA_FIT_WORK_BYTES(nobs, f.n);
    if (work_bytes < need) return IA_ERR_NOMEM;
    f.s = s; f.c = c; f.obs = obs; f.nobs = nobs; f.nb = f.n / 3; f.hook = hook;
    if (p) f.p = *p; else ia_fit_default_params(&f.p);
    if (f.p.max_iters < 1) f.p.max_iters = 1;
    /* Work layout: 8-aligned start, then 4-byte-aligned areas. */
    w = (unsigned char *)work;
    w += (8 - ((uintptr_t)w & 7)) & 7;
    nn = (size_t)f.n * f.n;
    f.world = (ia_xform *)(void *)w; w += sizeof(ia_xform) * INVANIM_MAX_JOINTS;
    f.prior = (ia_pose *)(void *)w; w += sizeof(ia_pose);
    f.trial = (ia_pose *)(void *)w; w += sizeof(ia_pose);
    f.cand = (ia_pose *)(void *)w; w += sizeof(ia_pose);
    f.blk = (ia__fit_blk *)(void *)w; w += sizeof(ia__fit_blk) * (size_t)f.nb;
    f.tblk = (ia__fit_blk *)(void *)w; w += sizeof(ia__fit_blk) * (size_t)f.nb;
    f.jac = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)2 * nobs * f.n;
    f.res = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)2 * nobs;
    f.a = (ia_fix *)(void *)w; w += sizeof(ia_fix) * nn;
    f.m = (ia_fix *)(void *)w; w += sizeof(ia_fix) * nn;
    f.g = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)f.n;
    f.y = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)f.n;
    f.d = (ia_fix *)(void *)w;

    *f.prior = *init; /* out may alias init */
    if (out != init) *out = *init;
    for (j = 0; j < s->njoints; j++)
        f.rcol[j] = (int16_t)(j == 0 ? (s->j[0].has_rot ? 3 : -1) : f.dof[j]);
    /* A root without position channels cannot move: its translation
     * columns are frozen (zeroed). */
    f.fit_trans = s->j[0].has_pos;
    f.zaxis = ia_vec3_make(0, 0, 0);
    f.wz = 0;
    f.pin = 0; f.dz_pin = 0; f.wz_pin = 0; f.weak = 0;
    {
        ia_fix z0;
        const ia_rot3 *r = &c->world_to_cam.r;
#ifdef INVANIM_FLOAT
        f.zaxis = ia_vec3_make(r->m[2][0], r->m[2][1], r->m[2][2]);
#else
        f.zaxis = ia_vec3_make((ia_fix)ia__rshift_round(r->m[2][0], 14),
                               (ia_fix)ia__rshift_round(r->m[2][1], 14),
                               (ia_fix)ia__rshift_round(r->m[2][2], 14));
#endif
        f.z0 = 0;
        if (ia_camera_project(c, f.prior->pos[0], NULL, NULL, &z0) && z0 > 0) {
            f.wz = ia_fix_div(f.p.depth_weight, z0);
            f.z0 = z0;
        }
    }

    if (!ia__fit_eval(&f, out, f.blk, &dc, &tc)) return IA_ERR_ARG;
    if (rep) rep->rms_init_px = ia__fit_rms(dc, nobs);
    st = ia__fit_lm(&f, out, f.p.max_iters, &dc, &tc, &iter, &converged);

    /* Depth flips: each bone whose far end sees an observation, flipped in
     * depth from the best pose so far and refined; kept when the total
     * cost drops.  A single view cannot tell a limb bent toward the camera
     * from one bent away, and LM keeps whichever side it reached. */
    if (st == IA_OK && f.p.flip_iters > 0) {
        int16_t nch[INVANIM_MAX_JOINTS], ch1[INVANIM_MAX_JOINTS];
        uint8_t seen[INVANIM_MAX_JOINTS];
        ia_xform inv;
        ia_vec3 eye;
        ia_xform_inverse(&c->world_to_cam, &inv);
        eye = inv.t;
        for (j = 0; j < s->njoints; j++) { nch[j] = 0; ch1[j] = -1; seen[j] = 0; }
        for (i = 0; i < nobs; i++) seen[obs[i].joint] = 1;
        for (j = s->njoints - 1; j > 0; j--) {
            int pj = s->j[j].parent;
            nch[pj]++;
            ch1[pj] = (int16_t)j;
            seen[pj] |= seen[j];
        }
        ia_fk(s, out, f.world);
        for (j = 1; j < s->njoints; j++) {
            ia__fcost cdc, ctc;
            int cit, cconv;
            ia_status cst;
            if (f.rcol[j] < 0 || nch[j] != 1 || !seen[ch1[j]]) continue;
            if (!ia__fit_flip(&f, out, j, ch1[j], eye, f.cand)) continue;
            cst = ia__fit_lm(&f, f.cand, f.p.flip_iters, &cdc, &ctc, &cit, &cconv);
            ftrials += cit;
            if (cst == IA_OK && ctc < tc) {
                *out = *f.cand;
                dc = cdc;
                tc = ctc;
                nflip++;
            }
            ia_fk(s, out, f.world);
        }
    }

    /* Depth search: the body's distance by its marginal likelihood (see
     * ia__fit_depth_score), from the solve's own distance outward in
     * steps of depth_step while the score drops, then at the vertex of
     * the parabola through the best three; each distance refined from the
     * best pose so far.  The best score's pose is kept. */
    if (st == IA_OK && f.p.depth_evals > 0 && f.fit_trans && f.z0 > 0 && f.p.depth_step > 0) {
        ia_xform inv;
        ia_vec3 eye;
        ia_fix h = f.p.depth_step, d0;
        ia__fcost bsc = 0, sl = 0, sr = 0, tsc;
        int ev = 0, dir = 1, kl = 0, kr = 0, ok;
        ia_xform_inverse(&c->world_to_cam, &inv);
        eye = inv.t;
        d0 = ia_vec3_norm(ia_vec3_sub(out->pos[0], eye)); /* the solve's distance */
        f.pin = 1;
        f.wz_pin = ia_fix_div(IA__FIT_PIN, f.z0);
        f.sig = f.p.noise_px > 0 ? f.p.noise_px : ia__fit_rms(dc, nobs);
        if (f.sig < IA_FIX(1.0 / 64.0)) f.sig = IA_FIX(1.0 / 64.0);
        /* The solve's own distance, then a step at a time (farther first:
         * the drift is toward the camera) while the score drops, until the
         * best has a worse neighbour on either side. */
        *f.cand = *out;
        ok = ia__fit_depth_score(&f, f.cand, &bsc, &dtrials) == IA_OK;
        if (ok) *out = *f.cand;
        ev = 1;
        while (ok && ev < f.p.depth_evals && !(kl && kr)) {
            int side = kr ? -1 : kl ? 1 : dir;
            ia__fit_depth_move(out, eye, side > 0 ? h : -h, f.cand);
            if (ia__fit_depth_score(&f, f.cand, &tsc, &dtrials) != IA_OK) break;
            ev++;
            if (tsc < bsc) {
                if (side > 0) { sl = bsc; kl = 1; kr = 0; } else { sr = bsc; kr = 1; kl = 0; }
                bsc = tsc;
                *out = *f.cand;
                dir = side;
            } else if (side > 0) { sr = tsc; kr = 1; }
            else { sl = tsc; kl = 1; }
        }
        /* The vertex of the parabola through the best and its neighbours. */
        if (ok && kl && kr && ev < f.p.depth_evals && sl - 2 * bsc + sr > 0) {
            ia__fcost den = 2 * (sl - 2 * bsc + sr);
#ifdef INVANIM_FLOAT
            ia_fix t = (ia_fix)((double)h * (double)(sl - sr) / (double)den);
#else
            ia_fix t = (ia_fix)(((int64_t)h * (sl - sr)) / den);
#endif
            if (t != 0) {
                ia__fit_depth_move(out, eye, t, f.cand);
                if (ia__fit_depth_score(&f, f.cand, &tsc, &dtrials) == IA_OK && tsc < bsc) *out = *f.cand;
            }
        }
        f.pin = 0;
        /* The distance chosen relative to the solve's, measured (the steps
         * were each relative to the best distance so far, and the refined
         * pose may settle a little off its pin). */
        if (d0 > 0) dshift = ia_fix_div(ia_fix_sub(ia_vec3_norm(ia_vec3_sub(out->pos[0], eye)), d0), d0);
        /* The chosen pose's own costs (the pin is off again). */
        if (!ia__fit_eval(&f, out, f.blk, &dc, &tc)) return IA_ERR_ARG;
    }

    if (rep) {
        rep->iters = iter;
        rep->converged = converged;
        rep->flips = nflip;
        rep->flip_trials = ftrials;
        rep->depth_trials = dtrials;
        rep->depth_shift = dshift;
        rep->rms_px = ia__fit_rms(dc, nobs);
    }
    if (st) return st;
    return converged ? IA_OK : IA_ERR_NOCONV;
}

/* ========================================================================
 * 12. Pose interpolation and drift correction (the paper's chapter 3)
 *
 * Tracking accumulates frame-to-frame increments from a keyframe, and so
 * accumulates their errors.  At the next keyframe Yamamoto's method
 * corrects the interval: translations get the final error spread evenly
 * over the frames; each part's rotation gets one constant per-frame
 * correction X in its moving frame, the solution of
 *     T0 R1 X R2 X ... Rn X = Tn
 * (keyframe rotations T0, Tn; measured increments Rk).  X is found by
 * Newton's method on the rotation group.  Moving X to X exp(d) at its k-th
 * place is, by the adjoint, the product P times exp(S_k^T d), S_k = R_{k+1}
 * X ... Rn X the suffix after the k-th X; all places at once give P exp(M d
 * + O(d^2)) with M = sum_k S_k^T.  The step solving Tn^T P exp(M d) = I is
 * then M d = -log(Tn^T P): exact in the residual, linear only in d, so the
 * iteration converges quadratically from a large drift too.  A part whose
 * suffixes average out (spinning a full turn about one axis in the
 * interval, or a pi turn per frame) leaves M singular: a constant
 * correction cannot be told from the motion there.  Occluded parts are
 * filled in by slerp between the frames around them.
 *
 * Rotation vectors are kept in Q30 radians (int64) here: the public Q16.16
 * ones would quantise X to 1.5e-5 rad, which n frames multiply into an
 * n * 7.6e-6 rad miss of the keyframe.
 * ====================================================================== */
#ifndef INVANIM_FLOAT
typedef int64_t ia__w;                        /* radians, Q30 */
#define IA__W_ONE ((int64_t)1 << 30)
#define IA__W_TOL ((int64_t)1 << 10)          /* 2^-20 rad: the Newton stop */

static int64_t ia__div_round(int64_t a, int64_t b) /* b > 0 */
{
    return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b);
}
static ia__w ia__w_scale(ia__w w, ia_fix t) { return ia__rshift_round(w * t, 16); }

/* ia_rot3_to_rotvec's formulas (see there) with a Q30 result. */
static void ia__log_w(const ia_rot3 *r, ia__w w[3])
{
    const ia_unit(*m)[3] = r->m;
    int64_t v[3], col[3], tr, th;
    int32_t n[3];
    uint64_t sq = 0, nv;
    int i, a = 0;
    v[0] = (int64_t)m[2][1] - m[1][2];
    v[1] = (int64_t)m[0][2] - m[2][0];
    v[2] = (int64_t)m[1][0] - m[0][1];
    tr = (int64_t)m[0][0] + m[1][1] + m[2][2] - IA_UNIT_ONE; /* 2 cos t */
    for (i = 0; i < 3; i++) {
        v[i] = IA__MAX(IA__MIN(v[i], (int64_t)INT32_MAX), -(int64_t)INT32_MAX);
        sq += (uint64_t)(v[i] * v[i]);
    }
    nv = ia__isqrt64(sq);
    if (sq - nv * nv > nv) nv++;
    th = ia__turn_to_rad30(ia__atan2_t((int64_t)nv, tr));
    if (tr >= -((int64_t)1 << 29)) { /* t <= 2 pi / 3: th v[i] < 2^63 */
        for (i = 0; i < 3; i++) w[i] = nv ? ia__div_round(th * v[i], (int64_t)nv) : 0;
        return;
    }
    /* near pi: the axis from the symmetric part, signed to agree with v */
    for (i = 0; i < 3; i++)
        if (2 * (int64_t)m[i][i] > 2 * (int64_t)m[a][a]) a = i;
    for (i = 0; i < 3; i++) col[i] = i == a ? 2 * (int64_t)m[a][a] - tr : (int64_t)m[i][a] + m[a][i];
    ia__unit3(col, n, 30);
    if (n[0] * v[0] + n[1] * v[1] + n[2] * v[2] < 0)
        for (i = 0; i < 3; i++) n[i] = -n[i];
    for (i = 0; i < 3; i++) w[i] = ia__rshift_round(th * n[i], 30);
}

/* ia_rot3_from_rotvec from a Q30 vector, |w| < 4 rad (|w|^2 Q60 < 2^64). */
static void ia__exp_w(ia_rot3 *r, const ia__w w[3])
{
    int32_t n[3];
    uint64_t sq = 0, q;
    int64_t th;
    int a;
    if (!ia__unit3(w, n, 30)) { ia_rot3_identity(r); return; }
    for (a = 0; a < 3; a++) sq += (uint64_t)IA__ABS(w[a]) * (uint64_t)IA__ABS(w[a]);
    q = ia__isqrt64(sq);                               /* |w| Q30, floor */
    th = (int64_t)(4 * q + (2 * (sq - q * q)) / q);    /* Q32, one Newton step */
    ia__rot3_axis_angle(r, n, th);
}
#else
typedef float ia__w;
#define IA__W_ONE 1.0f
#define IA__W_TOL 9.5367432e-7f
static ia__w ia__w_scale(ia__w w, ia_fix t) { return w * t; }
static void ia__log_w(const ia_rot3 *r, ia__w w[3])
{
    ia_vec3 v = ia_rot3_to_rotvec(r);
    w[0] = v.x; w[1] = v.y; w[2] = v.z;
}
static void ia__exp_w(ia_rot3 *r, const ia__w w[3])
{
    ia_rot3_from_rotvec(r, ia_vec3_make(w[0], w[1], w[2]));
}
#endif

/* a + (b - a) t, t in [0, 1] (Q16.16), exact at both ends. */
static ia_fix ia__fix_lerp(ia_fix a, ia_fix b, ia_fix t)
{
    if (t <= 0) return a;
    if (t >= IA_FIX_ONE) return b;
#ifndef INVANIM_FLOAT
    return ia__sat32((int64_t)a + ia__rshift_round(((int64_t)b - a) * t, 16));
#else
    return a + (b - a) * t;
#endif
}

void ia_rot3_slerp(const ia_rot3 *a, const ia_rot3 *b, ia_fix t, ia_rot3 *out)
{
    ia_rot3 d;
    ia__w w[3];
    int i;
    if (t <= 0) { *out = *a; return; }          /* exact ends, no rounding */
    if (t >= IA_FIX_ONE) { *out = *b; return; }
    ia_rot3_transpose(a, &d);
    ia_rot3_mul(&d, b, &d);
    ia__log_w(&d, w);                           /* angle in [0, pi]: the shorter arc */
    for (i = 0; i < 3; i++) w[i] = ia__w_scale(w[i], t);
    ia__exp_w(&d, w);
    ia_rot3_mul(a, &d, out);
    ia_rot3_orthonormalize(out);
}

void ia_pose_interpolate(const ia_skeleton *s, const ia_pose *a, const ia_pose *b, ia_fix t,
                         ia_pose *out)
{
    int j;
    for (j = 0; j < s->njoints; j++) {
        ia_vec3 pa = a->pos[j], pb = b->pos[j];
        ia_rot3_slerp(&a->rot[j], &b->rot[j], t, &out->rot[j]);
        out->pos[j] = ia_vec3_make(ia__fix_lerp(pa.x, pb.x, t), ia__fix_lerp(pa.y, pb.y, t),
                                   ia__fix_lerp(pa.z, pb.z, t));
    }
}

/* The increments R1..Rn, either given (r) or measured from tracked poses:
 * R_{k+1} = rot_k^T rot_{k+1} of node j (no work area needed). */
typedef struct ia__incs {
    const ia_rot3 *r;
    const ia_pose *p;
    int j;
} ia__incs;
static void ia__inc(const ia__incs *in, int k, ia_rot3 *out)
{
    ia_rot3 t;
    if (in->r) { *out = in->r[k]; return; }
    ia_rot3_transpose(&in->p[k].rot[in->j], &t);
    ia_rot3_mul(&t, &in->p[k + 1].rot[in->j], out);
}

static ia_status ia__drift_solve(const ia_rot3 *t0, const ia__incs *in, int n, const ia_rot3 *tn,
                                 ia_rot3 *x_out, int max_iters, int *iters)
{
    ia_rot3 x, s, t;
    ia_mat3 ma, mi;
    ia__w e[3], d[3], big;
#ifndef INVANIM_FLOAT
    int64_t sum[3][3];
#else
    double sum[3][3];
#endif
    int it, k, i, j, done = 0;
    if (max_iters <= 0) max_iters = 20;
    ia_rot3_identity(&x);
    for (it = 0; it < max_iters && !done; it++) {
        /* One backward pass: the suffixes S_k (S_n = I, S_{k-1} = R_k X
         * S_k), their transposes summed into M, and the product T0 S_0. */
        memset(sum, 0, sizeof sum);
        ia_rot3_identity(&s);
        for (k = n - 1; k >= 0; k--) {
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++) sum[i][j] += s.m[j][i];
            ia__inc(in, k, &t);
            ia_rot3_mul(&t, &x, &t);
            ia_rot3_mul(&t, &s, &s);
        }
        ia_rot3_mul(t0, &s, &s);
        ia_rot3_transpose(tn, &t);
        ia_rot3_mul(&t, &s, &t);
        ia__log_w(&t, e); /* the residual rotation at the end */
        /* Solve with the mean M / n (entries in [-1, 1], where the Q16.16
         * inverse keeps 1.5e-5 relative: only the convergence rate, not the
         * answer, depends on it), d = -(M / n)^-1 e / n. */
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++)
#ifndef INVANIM_FLOAT
                ma.m[i][j] = ia__divsh(sum[i][j], n, -14);
#else
                ma.m[i][j] = (float)(sum[i][j] / n);
#endif
        if (ia_mat3_inverse(&ma, &mi) != IA_OK) {
            *x_out = x;
            if (iters) *iters = it;
            return IA_ERR_SINGULAR;
        }
        big = 0;
        for (i = 0; i < 3; i++) {
#ifndef INVANIM_FLOAT
            int64_t acc = 0;
            for (j = 0; j < 3; j++) acc += ia__rshift_round((int64_t)mi.m[i][j] * e[j], 16);
            d[i] = -ia__div_round(acc, n);
#else
            d[i] = -(mi.m[i][0] * e[0] + mi.m[i][1] * e[1] + mi.m[i][2] * e[2]) / (float)n;
#endif
            big = IA__MAX(big, IA__ABS(d[i]));
        }
        /* A near-singular M can ask for a huge step: cap it at 1 rad. */
        if (big > IA__W_ONE) {
#ifndef INVANIM_FLOAT
            for (; big >= ((int64_t)1 << 31); big >>= 1) /* keep d * 2^30 in 64 bits */
                for (i = 0; i < 3; i++) d[i] /= 2;
#endif
            for (i = 0; i < 3; i++) d[i] = d[i] * IA__W_ONE / big;
        }
        ia__exp_w(&t, d);
        ia_rot3_mul(&x, &t, &x);
        ia_rot3_orthonormalize(&x);
        done = big <= IA__W_TOL;
    }
    *x_out = x;
    if (iters) *iters = it;
    return done ? IA_OK : IA_ERR_NOCONV;
}

ia_status ia_drift_solve_rotation(const ia_rot3 *t0, const ia_rot3 *r, int n, const ia_rot3 *tn,
                                  ia_rot3 *x_out, int max_iters, int *iters)
{
    ia__incs in;
    if (iters) *iters = 0;
    if (!t0 || !r || !tn || !x_out || n < 1) return IA_ERR_ARG;
    in.r = r;
    in.p = NULL;
    in.j = 0;
    return ia__drift_solve(t0, &in, n, tn, x_out, max_iters, iters);
}

ia_status ia_drift_correct(const ia_skeleton *s, ia_pose *poses, int n, const ia_pose *key_end)
{
    ia_status worst = IA_OK, st;
    ia_rot3 x, old, prev, t;
    ia__incs in;
    int j, k;
    if (!s || !poses || !key_end || n < 2 || s->njoints < 0 || s->njoints > INVANIM_MAX_JOINTS)
        return IA_ERR_ARG;
    for (j = 0; j < s->njoints; j++) {
        /* Translations: the final error, spread linearly (exact at n - 1). */
        ia_vec3 e = ia_vec3_sub(key_end->pos[j], poses[n - 1].pos[j]);
        for (k = 1; k < n; k++) {
#ifndef INVANIM_FLOAT
            ia_vec3 dk = ia_vec3_make((ia_fix)ia__div_round((int64_t)e.x * k, n - 1),
                                      (ia_fix)ia__div_round((int64_t)e.y * k, n - 1),
                                      (ia_fix)ia__div_round((int64_t)e.z * k, n - 1));
#else
            ia_vec3 dk = ia_vec3_scale(e, (float)k / (float)(n - 1));
#endif
            poses[k].pos[j] = ia_vec3_add(poses[k].pos[j], dk);
        }
        if (!s->j[j].has_rot) continue;
        in.r = NULL;
        in.p = poses;
        in.j = j;
        st = ia__drift_solve(&poses[0].rot[j], &in, n - 1, &key_end->rot[j], &x, 0, NULL);
        if (st == IA_ERR_SINGULAR) {
            /* No constant X exists: spread the end error instead, rot_k
             * times the slerp from I to rot_{n-1}^T key by k / (n - 1), so
             * the interval still ends on the keyframe. */
            ia_rot3 id, dend;
            ia_rot3_identity(&id);
            ia_rot3_transpose(&poses[n - 1].rot[j], &dend);
            ia_rot3_mul(&dend, &key_end->rot[j], &dend);
            for (k = 1; k < n; k++) {
                ia_rot3_slerp(&id, &dend, ia_fix_from_ratio(k, n - 1), &t);
                ia_rot3_mul(&poses[k].rot[j], &t, &poses[k].rot[j]);
                ia_rot3_orthonormalize(&poses[k].rot[j]);
            }
        } else {
            /* Rebuild forward: rot_k = rot_{k-1} R_k X with the measured
             * R_k = old_{k-1}^T old_k (old_{k-1} kept before it is
             * overwritten), as ia_pose_apply_increment keeps rotations. */
            prev = poses[0].rot[j];
            for (k = 1; k < n; k++) {
                old = poses[k].rot[j];
                ia_rot3_transpose(&prev, &t);
                ia_rot3_mul(&t, &old, &t);
                ia_rot3_mul(&t, &x, &t);
                ia_rot3_mul(&poses[k - 1].rot[j], &t, &poses[k].rot[j]);
                ia_rot3_orthonormalize(&poses[k].rot[j]);
                prev = old;
            }
        }
        if (st == IA_ERR_SINGULAR || (st && worst == IA_OK)) worst = st;
    }
    return worst;
}

int ia_pose_fill_hidden(const ia_skeleton *s, ia_pose *poses, int n, const uint8_t *hidden)
{
    int j, k, k1, i, a, b, nj, count = 0;
    if (!s || !poses || !hidden || n < 1) return 0;
    nj = s->njoints;
    for (j = 0; j < nj; j++)
        for (k = 0; k < n; k = k1) {
            if (!hidden[(size_t)k * nj + j]) { k1 = k + 1; continue; }
            for (k1 = k; k1 < n && hidden[(size_t)k1 * nj + j]; k1++) {}
            a = k - 1; /* the run is k .. k1 - 1; a, b the unhidden frames around it */
            b = k1;
            if (a < 0 && b >= n) break; /* hidden throughout: nothing to go by */
            for (i = k; i < k1; i++, count++) {
                if (a < 0) poses[i].rot[j] = poses[b].rot[j];
                else if (b >= n) poses[i].rot[j] = poses[a].rot[j];
                else ia_rot3_slerp(&poses[a].rot[j], &poses[b].rot[j], ia_fix_from_ratio(i - a, b - a),
                                   &poses[i].rot[j]);
            }
        }
    return count;
}

/* ========================================================================
 * 13. Motion capture from video: model-based tracking between keyframes
 *
 * The paper's chapter 3 (and Yamamoto's robot-arm-model tracking; Bregler
 * and Malik's twists are the same idea): a surface point X of a part moves
 * in the image by (u, v) = J_img dX, and dX is linear in the pose
 * increments through the kinematic chain, so every visible surface sample
 * gives one brightness-constancy equation Ix u + Iy v + It = 0 in the
 * increments.  All of them, robustly weighted (Huber), are solved by damped
 * Gauss-Newton, coarse to fine over the pyramids of the two frames; which
 * samples are visible is decided by rendering the model's own z-buffer at
 * the previous pose.  The increments are applied in each part's moving
 * frame (eq. (2)), so tracking never meets gimbal lock.
 *
 * Cost structure.  The row of a sample on a part attached to node a is
 * B_a s, with s = (q, m) a 6-vector of the sample alone (q = J_img^T grad I
 * in the world frame, m = (X - o_a) x q) and B_a a matrix of the pose alone
 * (per ancestor k of a: R_k^T [[o_a - o_k]x, I]; the root translation: [I,
 * 0]).  So the normal equations are sum_a B_a H_a B_a^T with H_a the 6x6
 * sum of s s^T over a's samples: 27 multiply-adds per sample instead of one
 * per pair of the chain's columns (several hundred).
 *
 * Units, so the fixed build keeps every figure in range: lengths in L =
 * the rest height / 8 (the body is 8 units tall whatever the file's
 * units); brightness in units of 16 gray levels per pixel of gradient
 * times the pixels one L spans at the level, so |q| is about the image
 * gradient / 16 and |m| below 8 |q| whatever the body's size in the image;
 * H_a a mean over its node's samples (then weighted by the node's share of
 * all of them, in 64 bits), so it stays inside Q16.16 whatever their
 * number (a saturation is reported as IA_ERR_OVERFLOW).  The normal matrix
 * is summed in 64 bits and Jacobi-scaled before the Cholesky solve, as the
 * fitter's; a system the precision cannot factor is damped further.
 *
 * The prior: each frame's whole increment is pulled toward no motion,
 * damping gray levels of mean residual per radian (or per L), each part's
 * weighted by the square root of its share of the samples, so a forearm's
 * few samples are not outweighed by a prior sized for the trunk.  Steps
 * are Gauss-Newton, capped at 0.2 rad (0.2 L) and halved until the total
 * cost (Huber data term, prior, scene constraints) goes down.
 *
 * Samples: a grid about sample_step pixels apart along and around every
 * capsule's side facing the camera (within 52 degrees of the view), kept
 * when the z-buffer shows the model's surface at the sample's depth at its
 * pixel and its four diagonal neighbours: away from silhouettes and
 * occlusion edges, where the image is not a smooth function of the pose.
 * A bone whose midpoint is outside the image gives none: the parts the
 * frame cuts off are hidden, as occluded ones are.
 * ====================================================================== */

#define IA__TRK_PHI IA_FIX(0.9) /* finest level: samples within 52 degrees of the view */
#define IA__TRK_PHI_COARSE IA_FIX(1.3) /* coarser: 75 degrees, up to the silhouette */

typedef struct ia__trk_sample {
    ia_vec3 local;  /* the point in its node's frame (file units) */
    ia_vec3 normal; /* its surface normal in the same frame */
    int16_t node;   /* the node it moves with (its bone's parent) */
    int16_t bone;   /* the bone (child node) whose capsule it is on */
    ia_fix tmpl;    /* brightness in the previous frame at this level (gray) */
} ia__trk_sample;

typedef struct ia__trk {
    const ia_skeleton *s;
    const ia_body_shape *b;
    const ia_camera *c;
    const ia_track_params *p;
    int n, nsamp, cap;
    int16_t dof[INVANIM_MAX_JOINTS], rcol[INVANIM_MAX_JOINTS];
    ia_fix len_unit, inv_len; /* L (file units) and 1/L */
    ia_xform *world;
    int32_t *zbuf, *zcur; /* the model's depth at the previous pose, at the estimate */
    ia_image gray;
    ia__trk_sample *smp;
    ia__acc *h;       /* 27 per node: the 21 of H_a (upper, row-major), 6 of b_a */
    ia_fix *cm;       /* 27 per node: its subtree's mean H and b at its origin */
    ia__acc *nrm, *rhs;
    ia_fix *m, *y, *d, *tot, *dk;
    uint32_t sub[INVANIM_MAX_JOINTS];   /* samples used per node, then per subtree */
    uint32_t own[INVANIM_MAX_JOINTS];   /* samples used per node */
    ia_vec3 eye;                        /* the camera's centre, world frame */
    uint8_t active[INVANIM_MAX_DOF];    /* columns with data or anchors */
    ia_vec3 lview[INVANIM_MAX_JOINTS];  /* unit vector from each node to the eye, in its frame */
    ia_fix share[INVANIM_MAX_JOINTS];   /* sqrt of the subtree's share */
} ia__trk;

void ia_track_default_params(ia_track_params *p)
{
    if (!p) return;
    p->levels = 3;
    p->max_iters = 4;
    p->sample_step = IA_FIX(2.0);
    p->min_samples = 12;
    p->damping = IA_FIX(16.0);
    p->robust = IA_FIX(8.0);
    p->max_samples = INVANIM_TRACK_MAX_SAMPLES;
    p->prior = NULL;
}

#define IA__TRK_WORK(w, h, ndof)                                                                  \
    ((size_t)(w) * (size_t)(h) * 9 + sizeof(ia__trk_sample) * INVANIM_TRACK_MAX_SAMPLES +           \
     sizeof(ia_xform) * INVANIM_MAX_JOINTS + sizeof(ia__acc) * 27 * INVANIM_MAX_JOINTS +            \
     sizeof(ia_fix) * 27 * INVANIM_MAX_JOINTS +                                                      \
     sizeof(ia__acc) * ((size_t)(ndof) * (ndof) + (ndof)) + sizeof(ia_fix) * ((size_t)(ndof) * (ndof) + 4 * (ndof)) + 64)

size_t ia_track_work_bytes(const ia_skeleton *s, int width, int height)
{
    if (!s || s->njoints < 1 || s->njoints > INVANIM_MAX_JOINTS || width < 1 || height < 1 ||
        width > INVANIM_MAX_IMAGE_DIM || height > INVANIM_MAX_IMAGE_DIM)
        return 0;
    return IA__TRK_WORK(width, height, ia_pose_dofs(s, NULL));
}

/* The body's size whatever its files' rest orientation (a Bandai Namco
 * skeleton lies along x at rest): the longest path between two ends of
 * the tree (End Sites, or a root with one child) in bone lengths, hand to
 * hand or head to foot, about the body's height for a person. */
static ia_fix ia__trk_rest_height(const ia_skeleton *s)
{
    ia_fix down[INVANIM_MAX_JOINTS], best1[INVANIM_MAX_JOINTS], best2[INVANIM_MAX_JOINTS], diam = 0;
    int j, nchild0 = 0;
    for (j = 0; j < s->njoints; j++) down[j] = best1[j] = best2[j] = 0;
    for (j = s->njoints - 1; j >= 0; j--) {
        int pj = s->j[j].parent;
        down[j] = best1[j];
        diam = IA__MAX(diam, ia_fix_add(best1[j], best2[j]));
        if (pj >= 0 && pj < j) {
            ia_fix len = ia_fix_add(ia_vec3_norm(s->j[j].offset), down[j]);
            if (len > best1[pj]) { best2[pj] = best1[pj]; best1[pj] = len; }
            else if (len > best2[pj]) best2[pj] = len;
            if (pj == 0) nchild0++;
        }
    }
    /* a root with one child is an end of the body (an arm's shoulder) unless
     * a node below branches: then it is a placement node (Bandai Namco's
     * joint_Root on the floor, whose OFFSET to the hips may carry the start
     * position), not part of the body */
    if (nchild0 == 1 && !ia__skeleton_branches(s)) diam = IA__MAX(diam, down[0]);
    return diam > 0 ? diam : IA_FIX_ONE;
}

/* Bilinear value of an int16 plane (first real pixel at p, stride st) at
 * (x, y) of its level, shifted right by sh bits from the plane's units:
 * wide planes are gray x 64 (sh 6), Scharr planes 32 x gray/px (sh 5). */
#ifndef INVANIM_FLOAT
static ia_fix ia__trk_bilin(const int16_t *p, int st, ia_fix x, ia_fix y, int sh)
{
    int xi = x >> 16, yi = y >> 16;
    int64_t fx = x & 0xFFFF, fy = y & 0xFFFF;
    const int16_t *r = p + (ptrdiff_t)yi * st + xi;
    int64_t top = (int64_t)r[0] * (65536 - fx) + (int64_t)r[1] * fx;
    int64_t bot = (int64_t)r[st] * (65536 - fx) + (int64_t)r[st + 1] * fx;
    return (ia_fix)ia__rshift_round(top * (65536 - fy) + bot * fy, 16 + sh);
}
#else
static ia_fix ia__trk_bilin(const int16_t *p, int st, ia_fix x, ia_fix y, int sh)
{
    int xi = (int)floorf(x), yi = (int)floorf(y);
    float fx = x - (float)xi, fy = y - (float)yi;
    const int16_t *r = p + (ptrdiff_t)yi * st + xi;
    float top = (float)r[0] * (1 - fx) + (float)r[1] * fx;
    float bot = (float)r[st] * (1 - fx) + (float)r[st + 1] * fx;
    return (top * (1 - fy) + bot * fy) / (float)(1 << sh);
}
#endif

/* A level-0 pixel coordinate at level l. */
static ia_fix ia__trk_level(ia_fix u, int l)
{
#ifndef INVANIM_FLOAT
    return l ? (ia_fix)ia__rshift_round(u, l) : u;
#else
    return u / (float)(1 << l);
#endif
}

/* ia_camera_project for the tracker's samples, with bx = Px / Pz and by =
 * Py / Pz of the camera-frame point P: 0 when behind the camera.  The
 * fixed build divides once (2^60 / Pz) instead of twice with
 * normalisation: u and v within 2^-28 f of the exact quotient (7e-6 px at
 * f = 2000), off by at most an ulp or two from ia_camera_project. */
static int ia__trk_project(const ia_camera *c, ia_vec3 x, ia_fix *u, ia_fix *v, ia_fix *z, ia_fix *bx,
                           ia_fix *by)
{
#ifndef INVANIM_FLOAT
    int64_t pc[3], iz, b0, b1;
    ia__cam_point(c, x, pc);
    if (pc[2] <= IA__CAM_ZMIN) return 0;
    if (pc[2] > INT32_MAX || pc[0] >= 4 * pc[2] || pc[0] <= -4 * pc[2] || pc[1] >= 4 * pc[2] ||
        pc[1] <= -4 * pc[2]) {
        /* More than 4 focal lengths off the axis (in the image only when
         * the focal length is under a quarter of its width): exact. */
        if (!ia_camera_project(c, x, u, v, z)) return 0;
        *bx = ia__divsh(pc[0], pc[2], 16);
        *by = ia__divsh(pc[1], pc[2], 16);
        return 1;
    }
    iz = ((int64_t)1 << 60) / pc[2];
    b0 = ia__rshift_round(pc[0] * iz, 32); /* Q28, |b0| < 2^30; the product below 2^62 */
    b1 = ia__rshift_round(pc[1] * iz, 32);
    *u = ia__sat32((int64_t)c->cx + ia__rshift_round((int64_t)c->f * b0, 28));
    *v = ia__sat32((int64_t)c->cy + ia__rshift_round((int64_t)c->f * b1, 28));
    *z = (ia_fix)pc[2];
    *bx = (ia_fix)ia__rshift_round(b0, 12);
    *by = (ia_fix)ia__rshift_round(b1, 12);
    return 1;
#else
    ia_vec3 q = ia_xform_apply(&c->world_to_cam, x);
    if (!(q.z > IA__CAM_ZMIN)) return 0;
    *bx = q.x / q.z;
    *by = q.y / q.z;
    *u = c->cx + c->f * *bx;
    *v = c->cy + c->f * *by;
    *z = q.z;
    return 1;
#endif
}

/* gx du/dX + gy dv/dX for a world point X in front of the camera at depth
 * z, (bx, by) as ia__trk_project gives them: the world direction (per file
 * unit) in which the image point moves along the gradient (gx, gy).  With
 * P = R X + t in the camera frame, u = cx + f bx and v = cy + f by, it is
 * R^T (f / z) (gx, gy, -(gx bx + gy by)). */
static ia_vec3 ia__trk_img_grad(const ia_camera *c, ia_fix z, ia_fix bx, ia_fix by, ia_fix gx, ia_fix gy)
{
    const ia_fix(*m)[3] = c->world_to_cam.r.m;
    ia_fix fz = ia_fix_div(c->f, z), a = ia_fix_mul(gx, fz), b = ia_fix_mul(gy, fz);
    ia_fix cz = IA__DOT3(IA__NEG(a), bx, IA__NEG(b), by, 0, 0, 16);
#ifndef INVANIM_FLOAT
    return ia_vec3_make(IA__DOT3(m[0][0], a, m[1][0], b, m[2][0], cz, 30),
                        IA__DOT3(m[0][1], a, m[1][1], b, m[2][1], cz, 30),
                        IA__DOT3(m[0][2], a, m[1][2], b, m[2][2], cz, 30));
#else
    return ia_vec3_make(m[0][0] * a + m[1][0] * b + m[2][0] * cz, m[0][1] * a + m[1][1] * b + m[2][1] * cz,
                        m[0][2] * a + m[1][2] * b + m[2][2] * cz);
#endif
}

#ifdef INVANIM_FLOAT
/* Depth of the z-buffer's surface at pixel (x, y), file units; huge when
 * nothing was drawn there.  (The fixed build compares 2^44 / zb with z
 * without dividing: ia__trk_zoff.) */
static ia_fix ia__trk_zdepth(int32_t zb)
{
    if (zb <= 0) return IA_FIX_MAX;
    return (ia_fix)(IA_RENDER_ZSCALE / (double)zb);
}
#endif

/* |z - the z-buffer's depth at a pixel holding zb| > h (h >= 0): exactly
 * ia_fix_abs(ia_fix_sub(z, ia__trk_zdepth(zb))) > h, without its division
 * (z > 0; for integer Z, Z > floor(q) when and only when Z > q).  behind:
 * only z - depth > h. */
static int ia__trk_zoff(ia_fix z, ia_fix h, int32_t zb, int behind)
{
#ifndef INVANIM_FLOAT
    const int64_t one = (int64_t)1 << 44;
    if (zb <= 8192) return behind ? (int64_t)z - h > INT32_MAX : INT32_MAX - (int64_t)z > h; /* depth saturated */
    if (((int64_t)z - h) * zb > one) return 1;                         /* z - depth > h */
    return !behind && ((int64_t)z + h + 1) * zb <= one;               /* depth - z > h */
#else
    ia_fix dz = ia_fix_sub(z, ia__trk_zdepth(zb));
    return behind ? dz > h : ia_fix_abs(dz) > h;
#endif
}

/* The samples of level l: points on every capsule's side facing the
 * camera, a grid of about spacing px along the bone and around it, kept
 * when the z-buffer shows them.  Fills f->smp (templates from prev at
 * level l) and returns the count; counts[] (may be NULL) receives the
 * samples per bone. */
static int ia__trk_samples(ia__trk *f, const ia_pyramid *prev, int l, ia_fix spacing,
                           uint16_t *counts)
{
    const ia_skeleton *s = f->s;
    const ia_camera *c = f->c;
    const ia_vec3 eye = f->eye;
    int j, ns = 0, lw = prev->img[l].width, lh = prev->img[l].height;
    if (counts)
        for (j = 0; j < s->njoints; j++) counts[j] = 0;
    for (j = 1; j < s->njoints; j++) {
        int a = s->j[j].parent, it, ip, nt, np;
        ia_fix r = f->b->radius[j], ua, va, za, ub, vb, zb, plen, prad, zmid, bxa, bya;
        ia_vec3 pa, pb, ax, e, v, n1, n2;
        ia_rot3 ra_t;
        if (a < 0 || r <= 0) continue;
        pa = f->world[a].t;
        pb = f->world[j].t;
        if (!ia__trk_project(c, pa, &ua, &va, &za, &bxa, &bya) || !ia__trk_project(c, pb, &ub, &vb, &zb, &bxa, &bya))
            continue;
        {
            /* A bone whose midpoint is outside the image (or behind the
             * camera) gives no samples: what the frame's edge leaves of it
             * (a thigh's top under a medium shot's bottom edge) does not
             * fix where it went, and with no samples its node is hidden,
             * as an occluded one.  A body in view never meets this. */
            ia_fix um, vm, zm;
            ia_vec3 mid = ia_vec3_scale(ia_vec3_add(pa, pb), IA_FIX(0.5));
            if (!ia_camera_project(c, mid, &um, &vm, &zm) || um < 0 || vm < 0 || um >= ia_fix_from_int(c->width) ||
                vm >= ia_fix_from_int(c->height))
                continue;
        }
        ax = ia_vec3_sub(pb, pa);
        if (ia_vec3_normalize(ax, &e) != IA_OK) continue;
        zmid = (ia_fix)(((int64_t)za + zb) / 2);
        if (zmid <= r) continue;
        v = ia_vec3_sub(eye, ia_vec3_add(pa, ia_vec3_scale(ax, IA_FIX(0.5))));
        v = ia_vec3_sub(v, ia_vec3_scale(e, ia_vec3_dot(v, e)));
        if (ia_vec3_normalize(v, &n1) != IA_OK) continue; /* seen end-on */
        n2 = ia_vec3_cross(e, n1);
        plen = ia_vec3_norm(ia_vec3_make(ia_fix_sub(ub, ua), ia_fix_sub(vb, va), 0));
        prad = ia_fix_div(ia_fix_mul(c->f, r), zmid);
        nt = ia_fix_to_int(ia_fix_div(plen, spacing));
        np = ia_fix_to_int(ia_fix_div(ia_fix_mul(prad, l ? IA_FIX(1.93) : IA_FIX(1.57)), spacing)); /* 2 sin(phi) */
        if (nt < 1) nt = 1;
        if (np < 1) np = 1;
        if (nt > 256) nt = 256;
        if (np > 64) np = 64;
        ia_rot3_transpose(&f->world[a].r, &ra_t);
        for (it = 0; it < nt; it++) {
            ia_fix t = ia_fix_from_ratio(2 * it + 1, 2 * nt);
            ia_vec3 onax = ia_vec3_add(pa, ia_vec3_scale(ax, t));
            for (ip = 0; ip < np; ip++) {
                ia_fix phi = ia_fix_mul(l ? IA__TRK_PHI_COARSE : IA__TRK_PHI, ia_fix_from_ratio(2 * (2 * ip + 1) - 2 * np, 2 * np));
                ia_vec3 dir = ia_vec3_add(ia_vec3_scale(n1, ia_fix_cos(phi)), ia_vec3_scale(n2, ia_fix_sin(phi)));
                ia_vec3 x = ia_vec3_add(onax, ia_vec3_scale(dir, r));
                ia_fix u, vv, z, ul, vl, bxs, bys;
                int px, py;
                if (ns >= f->cap) return ns;
                if (!ia__trk_project(c, x, &u, &vv, &z, &bxs, &bys)) continue;
                px = ia_fix_to_int(u);
                py = ia_fix_to_int(vv);
                if (px < 1 || py < 1 || px >= c->width - 1 || py >= c->height - 1) continue;
                /* Visible, and away from every silhouette and occlusion
                 * edge: the model's surface at the pixel and its four
                 * diagonal neighbours lies within half a radius of the
                 * sample's depth (edges are where the rendering is not a
                 * smooth function of the pose). */
                if (l) {
                    /* Coarser levels keep the samples by the silhouettes:
                     * blurred, its edge is smooth, and it is what holds a
                     * fast part whose texture the blur has averaged out. */
                    if (ia__trk_zoff(z, r / 2, f->zbuf[(size_t)py * c->width + px], 0)) continue;
                } else {
                    const int32_t *zr = f->zbuf + (size_t)py * c->width + px;
                    const int cw = c->width;
                    if (ia__trk_zoff(z, r / 2, zr[0], 0) || ia__trk_zoff(z, r / 2, zr[-cw - 1], 0) ||
                        ia__trk_zoff(z, r / 2, zr[-cw + 1], 0) || ia__trk_zoff(z, r / 2, zr[cw - 1], 0) ||
                        ia__trk_zoff(z, r / 2, zr[cw + 1], 0))
                        continue;
                }
                ul = ia__trk_level(u, l);
                vl = ia__trk_level(vv, l);
                if (ul < IA_FIX_ONE || vl < IA_FIX_ONE || ul > ia_fix_from_int(lw - 2) ||
                    vl > ia_fix_from_int(lh - 2))
                    continue;
                f->smp[ns].local = ia_rot3_apply(&ra_t, ia_vec3_sub(x, pa));
                f->smp[ns].normal = ia_rot3_apply(&ra_t, dir);
                f->smp[ns].node = (int16_t)a;
                f->smp[ns].bone = (int16_t)j;
                f->smp[ns].tmpl = ia__trk_bilin(prev->wide[l], prev->stride16[l], ul, vl, 6);
                if (counts && counts[j] < 65535) counts[j]++;
                ns++;
            }
        }
    }
    return ns;
}

/* v * num / den (num <= den): a node's share of the sample mean. */
static ia__acc ia__trk_share(ia__acc v, uint32_t num, int den)
{
#ifdef INVANIM_FLOAT
    return v * (double)num / (double)den;
#else
    /* Quotient and remainder apart: no product passes 2^63 (num, den
     * below 2^14, the remainder below den). */
    return (v / den) * (int64_t)num + ((v % den) * (int64_t)num) / den;
#endif
}

/* One Gauss-Newton step at level l from f->world (the current estimate):
 * accumulate, solve, write the increments (normalised units) into f->y.
 * *rms receives the mean absolute residual (gray), *used the samples used. */
/* The motion database's prior at the current estimate (f->world): per
 * node its deviation from the prior's target, log(T^T R) (R its local
 * rotation), and its weight (the prior's times the part's share; 0: none).
 * Linearised as the fitter's: d(R exp(w)) ~ d + w. */
static void ia__trk_prior(const ia__trk *f, ia_vec3 *dv, ia_fix *w)
{
    ia_pose q;
    ia_rot3 tgt[INVANIM_MAX_JOINTS], rt;
    ia_fix pw[INVANIM_MAX_JOINTS];
    const ia_skeleton *s = f->s;
    int j;
    memset(&q, 0, sizeof q);
    for (j = 0; j < s->njoints; j++) {
        int pj = s->j[j].parent;
        w[j] = 0;
        q.pos[j] = f->world[j].t;
        if (pj < 0) { q.rot[j] = f->world[j].r; continue; }
        ia_rot3_transpose(&f->world[pj].r, &rt);
        ia_rot3_mul(&rt, &f->world[j].r, &q.rot[j]);
        ia_rot3_orthonormalize(&q.rot[j]);
    }
    if (ia_pose_prior_rotations(f->p->prior, s, &q, tgt, pw) != IA_OK) return;
    for (j = 0; j < s->njoints; j++) {
        if (f->rcol[j] < 0 || pw[j] <= 0) continue;
        dv[j] = ia__fit_dev(&tgt[j], &q.rot[j]);
        w[j] = ia_fix_mul(pw[j], f->share[j]);
    }
}

static ia_status ia__trk_step(ia__trk *f, const ia_pyramid *next, int l, const ia_track_anchor *anc,
                              int nanc, int solve, ia__acc *cost, ia_fix *rms, int *used)
{
    ia_vec3 pdv[INVANIM_MAX_JOINTS];
    ia_fix pwt[INVANIM_MAX_JOINTS];
    ia__acc csum = IA__ACC_ZERO, cextra = IA__ACC_ZERO;
    const ia_skeleton *s = f->s;
    const int n = f->n, lw = next ? next->img[l].width : 0, lh = next ? next->img[l].height : 0;
    ia__acc sum_abs = IA__ACC_ZERO;
    int i, j, k, q, ovf = 0, cnt = 0;
    ia_fix gs, lscale, zr;
    /* The brightness unit: 16 gray levels per pixel of gradient times the
     * pixels one L spans at this level (at the root's depth), so |q| is
     * about the gradient / 16 whatever the body's size in the image, and
     * lscale = L / (gs 2^l) = z / (16 f). */
    if (!ia_camera_project(f->c, f->world[0].t, NULL, NULL, &zr) || zr <= 0) zr = ia_fix_mul(f->len_unit, IA_FIX(8.0));
    lscale = ia_fix_div(zr, ia_fix_mul(f->c->f, IA_FIX(16.0)));
    gs = ia_fix_div(ia_fix_mul(f->len_unit, IA_FIX_ONE), ia_fix_mul(lscale, ia_fix_from_int(1 << l)));
    if (gs <= 0) gs = IA_FIX_EPS;
    for (i = 0; i < 27 * s->njoints; i++) f->h[i] = IA__ACC_ZERO;
    for (i = 0; i < s->njoints; i++) {
        ia_vec3 vd;
        ia_rot3 rt;
        f->sub[i] = f->own[i] = 0;
        if (ia_vec3_normalize(ia_vec3_sub(f->eye, f->world[i].t), &vd) != IA_OK) vd = ia_vec3_make(0, 0, 0);
        ia_rot3_transpose(&f->world[i].r, &rt);
        f->lview[i] = ia_rot3_apply(&rt, vd);
    }
    for (i = 0; i < f->nsamp; i++) {
        const ia__trk_sample *sm = &f->smp[i];
        const ia_xform *wa = &f->world[sm->node];
        ia_vec3 d, x, qv, mv;
        ia_fix u, v, z, bx, by, ul, vl, val, gx, gy, r, ar, w, sv[6];
        ia__acc *h;
        /* A sample the part has turned away from the camera (its normal
         * more than 75 degrees off the view of its node) shows no more. */
        if (ia_vec3_dot(sm->normal, f->lview[sm->node]) < IA_FIX(0.26)) continue;
        d = ia_rot3_apply(&wa->r, sm->local);
        x = ia_vec3_add(wa->t, d);
        if (!ia__trk_project(f->c, x, &u, &v, &z, &bx, &by)) continue;
        if (f->zcur) {
            int px = ia_fix_to_int(u), py = ia_fix_to_int(v);
            if (px < 0 || py < 0 || px >= f->c->width || py >= f->c->height) continue;
            if (ia__trk_zoff(z, f->b->radius[sm->bone] / 2, f->zcur[(size_t)py * f->c->width + px], 1)) continue;
        }
        ul = ia__trk_level(u, l);
        vl = ia__trk_level(v, l);
        if (ul < IA_FIX_ONE || vl < IA_FIX_ONE || ul > ia_fix_from_int(lw - 2) || vl > ia_fix_from_int(lh - 2))
            continue;
        val = ia__trk_bilin(next->wide[l], next->stride16[l], ul, vl, 6);
        r = ia_fix_sub(sm->tmpl, val);
        ar = ia_fix_abs(r);
        sum_abs = ia__acc_add(sum_abs, ia__acc_of(ar), &ovf);
        cnt++;
        f->sub[sm->node]++;
        f->own[sm->node]++;
        /* Huber on the coarse levels: weight 1 inside the threshold, robust
         * / |r| outside; cost r^2 / 2 inside, k |r| - k^2 / 2 outside
         * (gray^2).  On the finest, Tukey's biweight with c = 4 robust:
         * weight (1 - (r/c)^2)^2, none past c (a sample the new frame
         * hides, or shows something else at), cost c^2/6 (1 - (1 -
         * (r/c)^2)^3). */
        if (l == 0 && f->p->robust > 0) {
            ia_fix cc = f->p->robust * 4, uu, t1, c6 = ia_fix_div(ia_fix_mul(cc, cc), IA_FIX(6.0));
            if (ar >= cc) {
                w = 0;
                csum = ia__acc_add(csum, ia__acc_of(c6), &ovf);
            } else {
                uu = ia_fix_div(ar, cc);
                t1 = ia_fix_sub(IA_FIX_ONE, ia_fix_mul(uu, uu));
                w = ia_fix_mul(t1, t1);
                csum = ia__acc_add(csum, ia__prod(c6, ia_fix_sub(IA_FIX_ONE, ia_fix_mul(w, t1))), &ovf);
            }
        } else if (ar > f->p->robust && f->p->robust > 0) {
            w = ia_fix_div(f->p->robust, ar);
            csum = ia__acc_add(csum, ia__prod(f->p->robust, ia_fix_sub(ar, f->p->robust / 2)), &ovf);
        } else {
            w = IA_FIX_ONE;
            csum = ia__acc_add(csum, ia__prod(ar, ar / 2), &ovf);
        }
        if (!solve) continue; /* a trial: the cost alone */
        gx = ia_fix_mul(ia__trk_bilin(next->ix[l], next->stride16[l], ul, vl, 5), lscale);
        gy = ia_fix_mul(ia__trk_bilin(next->iy[l], next->stride16[l], ul, vl, 5), lscale);
        qv = ia__trk_img_grad(f->c, z, bx, by, gx, gy);
        mv = ia_vec3_cross(ia_vec3_scale(d, f->inv_len), qv);
        sv[0] = qv.x; sv[1] = qv.y; sv[2] = qv.z;
        sv[3] = mv.x; sv[4] = mv.y; sv[5] = mv.z;
        r = ia_fix_div(r, gs);
        h = f->h + 27 * sm->node;
        {
            /* Terms below 2^24 raw (256.0, as every sample of a sane view
             * gives) cannot carry the 64-bit sums past 2^61 over
             * INVANIM_TRACK_MAX_SAMPLES (2^13) samples: summed unchecked. */
            ia_fix big = ia_fix_abs(r);
            for (j = 0; j < 6; j++) big = IA__MAX(big, ia_fix_abs(sv[j]));
#ifndef INVANIM_FLOAT
            if (big < (1 << 24) && INVANIM_TRACK_MAX_SAMPLES <= 8192) {
                for (j = 0, q = 0; j < 6; j++) {
                    ia_fix wj = ia_fix_mul(w, sv[j]);
                    for (k = j; k < 6; k++, q++) h[q] += ia__prod(wj, sv[k]);
                    h[21 + j] += ia__prod(wj, r);
                }
                continue;
            }
#endif
            for (j = 0, q = 0; j < 6; j++) {
                ia_fix wj = ia_fix_mul(w, sv[j]);
                for (k = j; k < 6; k++, q++) h[q] = ia__acc_add(h[q], ia__prod(wj, sv[k]), &ovf);
                h[21 + j] = ia__acc_add(h[21 + j], ia__prod(wj, r), &ovf);
            }
        }
    }
    *used = cnt;
    *rms = cnt ? ia__acc_div(sum_abs, ia_fix_from_int(cnt), &ovf) : 0;
    /* Each part's prior weighs as much of the damping as its share of the
     * samples (those of its subtree; at least 1/64): the data term is a
     * mean over every sample, so a forearm's few samples would otherwise
     * never outweigh a prior sized for the trunk. */
    for (j = s->njoints - 1; j > 0; j--)
        if (s->j[j].parent >= 0) f->sub[s->j[j].parent] += f->sub[j];
    for (j = 0; j < s->njoints; j++) {
        ia_fix share = cnt ? ia_fix_from_ratio((int32_t)f->sub[j], cnt) : IA_FIX_ONE;
        share = IA__MAX(share, IA_FIX(1.0 / 64));
        f->share[j] = ia_fix_sqrt(IA__MIN(share, IA_FIX_ONE));
    }
    for (k = 0; k < n; k++) f->dk[k] = ia_fix_mul(f->p->damping, k < 3 ? IA_FIX_ONE : f->share[0]);
    for (j = 0; j < s->njoints; j++)
        if (f->rcol[j] >= 0)
            for (k = 0; k < 3; k++) f->dk[f->rcol[j] + k] = ia_fix_mul(f->p->damping, f->share[j]);
    /* The prior on the frame's whole increment so far (tot, normalised
     * units: damping gray levels per radian or per L) and the anchors'
     * misses join the mean data cost. */
    for (k = 0; k < n; k++) cextra = ia__acc_add(cextra, ia__prod(ia_fix_mul(f->dk[k], f->tot[k]), ia_fix_mul(f->dk[k], f->tot[k])), &ovf);
    if (f->p->prior) {
        ia__trk_prior(f, pdv, pwt);
        for (j = 0; j < s->njoints; j++) {
            ia_fix e0, e1, e2;
            if (pwt[j] <= 0) continue;
            e0 = ia_fix_mul(pwt[j], pdv[j].x);
            e1 = ia_fix_mul(pwt[j], pdv[j].y);
            e2 = ia_fix_mul(pwt[j], pdv[j].z);
            cextra = ia__acc_add(cextra, ia__prod(e0, e0), &ovf);
            cextra = ia__acc_add(cextra, ia__prod(e1, e1), &ovf);
            cextra = ia__acc_add(cextra, ia__prod(e2, e2), &ovf);
        }
    }
    for (i = 0; i < nanc; i++) {
        const ia_track_anchor *an = &anc[i];
        ia_vec3 miss;
        if (an->joint < 0 || an->joint >= s->njoints) return IA_ERR_ARG;
        miss = ia_vec3_sub(an->target, f->world[an->joint].t);
        if (an->axes & 1u) cextra = ia__acc_add(cextra, ia__prod(ia_fix_mul(an->weight, miss.x), ia_fix_mul(an->weight, miss.x)), &ovf);
        if (an->axes & 2u) cextra = ia__acc_add(cextra, ia__prod(ia_fix_mul(an->weight, miss.y), ia_fix_mul(an->weight, miss.y)), &ovf);
        if (an->axes & 4u) cextra = ia__acc_add(cextra, ia__prod(ia_fix_mul(an->weight, miss.z), ia_fix_mul(an->weight, miss.z)), &ovf);
    }
#ifdef INVANIM_FLOAT
    *cost = (cnt ? csum / cnt : 0) + cextra;
#else
    *cost = ia__acc_add(cnt ? csum / cnt : 0, cextra, &ovf);
#endif
    if (!solve) return ovf ? IA_ERR_OVERFLOW : IA_OK;
    for (i = 0; i < n * n; i++) f->nrm[i] = IA__ACC_ZERO;
    for (i = 0; i < n; i++) f->rhs[i] = IA__ACC_ZERO;
    if (cnt) {
        /* The normal equations through the tree (as the composite-body
         * algorithms of robot dynamics do).  Node a's samples give the
         * 6x6 H_a and b_a of its twist (v, w) at its origin o_a (v in L
         * per unit, world axes).  Moved to another point p, the twist at
         * o_a is X (v_p, w) with X = [I -[e]x; 0 I], e = (o_a - p) / L, so
         * H becomes X^T H X and b X^T b.  C_j, the mean over node j's
         * subtree of its nodes' H and b moved to o_j, is built leaves
         * first from each node's own and its children's C moved up one
         * bone.  Part k's rotation (about o_k, its frame's axes R_k) moves
         * the twist at o_l, for l in k's subtree, by S_k = [[g]x R_k; R_k]
         * (g = (o_k - o_l) / L), the root's translation by [I; 0]; so the
         * block of columns k and l is share_l S_k^T C_l [0; R_l] and the
         * right-hand side of k share_k R_k^T (C_k's b)_w, share_j the
         * subtree's part of all the samples.  The same sums as every
         * sample's chain taken one by one, in about the tree's size times
         * its depth instead of its size times its depth squared. */
        static const uint8_t up[6][6] = {{0, 1, 2, 3, 4, 5},     {1, 6, 7, 8, 9, 10},    {2, 7, 11, 12, 13, 14},
                                         {3, 8, 12, 15, 16, 17}, {4, 9, 13, 16, 18, 19}, {5, 10, 14, 17, 19, 20}};
        int j2, r2, k2;
        /* Leaves first: node j2's sums (its own samples', then its
         * children's added below) become its mean C, which is moved to its
         * parent's origin and added there weighted by its samples. */
        for (j2 = s->njoints - 1; j2 >= 0; j2--) {
            ia_fix *cm = f->cm + 27 * j2, hv[3][3], hw[3][3], hd[3][3], ae[3][3], t[6][6], e[3], tb[6], nsub;
            ia__acc *hp;
            ia_vec3 ev;
            int par = s->j[j2].parent;
            if (!f->sub[j2]) continue;
            nsub = ia_fix_from_int((int32_t)f->sub[j2]);
            for (q = 0; q < 27; q++) cm[q] = ia__acc_div(f->h[27 * j2 + q], nsub, &ovf);
            if (par < 0) continue;
            ev = ia_vec3_scale(ia_vec3_sub(f->world[j2].t, f->world[par].t), f->inv_len);
            e[0] = ev.x; e[1] = ev.y; e[2] = ev.z;
            /* C's blocks A (vv), B (vw), D (ww). */
            for (r2 = 0; r2 < 3; r2++)
                for (k2 = 0; k2 < 3; k2++) {
                    hv[r2][k2] = cm[up[r2][k2]];
                    hw[r2][k2] = cm[up[r2][3 + k2]];
                    hd[r2][k2] = cm[up[3 + r2][3 + k2]];
                }
            /* With E = [e]x = [[0,-e2,e1],[e2,0,-e0],[-e1,e0,0]] (E^T = -E;
             * with r1 = r+1, r3 = r+2 mod 3, E_{r,r1} = -e_{r3}, E_{r,r3} =
             * e_{r1}): X^T H X has vv A, vw B - A E and ww D - B^T E + E B
             * - E (A E); X^T b is (b_v, E b_v + b_w). */
            for (r2 = 0; r2 < 3; r2++)
                for (k2 = 0; k2 < 3; k2++) {
                    int k1 = (k2 + 1) % 3, k3 = (k2 + 2) % 3;
                    /* (A E)_rk = A_{r,k1} e_{k3} - A_{r,k3} e_{k1} */
                    ae[r2][k2] = ia__acc_round(ia__acc_add(ia__prod(hv[r2][k1], e[k3]),
                                                          -ia__prod(hv[r2][k3], e[k1]), &ovf), &ovf);
                }
            for (r2 = 0; r2 < 3; r2++)
                for (k2 = 0; k2 < 3; k2++) {
                    int r1 = (r2 + 1) % 3, r3 = (r2 + 2) % 3, k1 = (k2 + 1) % 3, k3 = (k2 + 2) % 3;
                    ia__acc v = ia__acc_of(hd[r2][k2]);
                    t[r2][k2] = hv[r2][k2];
                    t[r2][3 + k2] = ia_fix_sub(hw[r2][k2], ae[r2][k2]);
                    /* - (B^T E)_rk = - B_{k1,r} e_{k3} + B_{k3,r} e_{k1} */
                    v = ia__acc_add(v, -ia__prod(hw[k1][r2], e[k3]), &ovf);
                    v = ia__acc_add(v, ia__prod(hw[k3][r2], e[k1]), &ovf);
                    /* + (E B)_rk = - e_{r3} B_{r1,k} + e_{r1} B_{r3,k} */
                    v = ia__acc_add(v, -ia__prod(e[r3], hw[r1][k2]), &ovf);
                    v = ia__acc_add(v, ia__prod(e[r1], hw[r3][k2]), &ovf);
                    /* - (E (A E))_rk */
                    v = ia__acc_add(v, ia__prod(e[r3], ae[r1][k2]), &ovf);
                    v = ia__acc_add(v, -ia__prod(e[r1], ae[r3][k2]), &ovf);
                    t[3 + r2][3 + k2] = ia__acc_round(v, &ovf);
                }
            for (r2 = 0; r2 < 3; r2++) {
                int r1 = (r2 + 1) % 3, r3 = (r2 + 2) % 3;
                tb[r2] = cm[21 + r2];
                /* (E b_v)_r = e_{r1} b_{r3} - e_{r3} b_{r1} */
                tb[3 + r2] = ia_fix_add(cm[24 + r2], ia__acc_round(ia__acc_add(ia__prod(e[r1], cm[21 + r3]),
                                                                              -ia__prod(e[r3], cm[21 + r1]), &ovf), &ovf));
            }
            hp = f->h + 27 * par;
            for (r2 = 0, q = 0; r2 < 6; r2++)
                for (k2 = r2; k2 < 6; k2++, q++) hp[q] = ia__acc_add(hp[q], ia__prod(t[r2][k2], nsub), &ovf);
            for (r2 = 0; r2 < 6; r2++) hp[21 + r2] = ia__acc_add(hp[21 + r2], ia__prod(tb[r2], nsub), &ovf);
        }
        /* The blocks. */
        for (j2 = 0; j2 < s->njoints; j2++) {
            const ia_fix *cm = f->cm + 27 * j2;
            ia_fix fv[3][3], fw[3][3], cvw[3][3], cww[3][3];
            const ia_rot3 *rl = &f->world[j2].r;
            int cl = f->rcol[j2];
            if (!f->sub[j2]) continue;
            for (r2 = 0; r2 < 3; r2++)
                for (k2 = 0; k2 < 3; k2++) {
                    cvw[r2][k2] = cm[up[r2][3 + k2]];
                    cww[r2][k2] = cm[up[3 + r2][3 + k2]];
                }
            if (j2 == 0) {
                /* The translation: its own block (C_0's vv) and right-hand side. */
                for (r2 = 0; r2 < 3; r2++) {
                    for (k2 = 0; k2 < 3; k2++)
                        f->nrm[(size_t)r2 * n + k2] = ia__trk_share(ia__acc_of(cm[up[r2][k2]]), f->sub[0], cnt);
                    f->rhs[r2] = ia__trk_share(ia__acc_of(cm[21 + r2]), f->sub[0], cnt);
                }
            }
            if (cl < 0) continue;
            /* F = C_l [0; R_l]: F_v = B R_l, F_w = D R_l. */
            for (r2 = 0; r2 < 3; r2++)
                for (k2 = 0; k2 < 3; k2++) {
                    ia__acc av = IA__ACC_ZERO, aw = IA__ACC_ZERO;
                    for (q = 0; q < 3; q++) {
#ifndef INVANIM_FLOAT
                        ia_fix rq = rl->m[q][k2] >> 14;
#else
                        ia_fix rq = rl->m[q][k2];
#endif
                        av = ia__acc_add(av, ia__prod(cvw[r2][q], rq), &ovf);
                        aw = ia__acc_add(aw, ia__prod(cww[r2][q], rq), &ovf);
                    }
                    fv[r2][k2] = ia__acc_round(av, &ovf);
                    fw[r2][k2] = ia__acc_round(aw, &ovf);
                }
            /* Its right-hand side: share_l R_l^T (C_l's b)_w. */
            for (r2 = 0; r2 < 3; r2++) {
                ia__acc v = IA__ACC_ZERO;
                for (q = 0; q < 3; q++) {
#ifndef INVANIM_FLOAT
                    v = ia__acc_add(v, ia__prod(rl->m[q][r2] >> 14, cm[24 + q]), &ovf);
#else
                    v = ia__acc_add(v, ia__prod(rl->m[q][r2], cm[24 + q]), &ovf);
#endif
                }
                f->rhs[cl + r2] = ia__trk_share(v, f->sub[j2], cnt);
            }
            /* With the translation: F_v. */
            for (r2 = 0; r2 < 3; r2++)
                for (k2 = 0; k2 < 3; k2++)
                    f->nrm[(size_t)(cl + k2) * n + r2] = ia__trk_share(ia__acc_of(fv[r2][k2]), f->sub[j2], cnt);
            /* With each rotating ancestor k (and itself): R_k^T (F_w - [g]x F_v). */
            for (k = j2; k >= 0; k = s->j[k].parent) {
                ia_vec3 g;
                ia_fix gm[3][3], gg[3];
                const ia_rot3 *rk = &f->world[k].r;
                int ck = f->rcol[k];
                if (ck < 0) continue;
                g = ia_vec3_scale(ia_vec3_sub(f->world[k].t, f->world[j2].t), f->inv_len);
                gg[0] = g.x; gg[1] = g.y; gg[2] = g.z;
                for (r2 = 0; r2 < 3; r2++) {
                    int r1 = (r2 + 1) % 3, r3 = (r2 + 2) % 3;
                    for (k2 = 0; k2 < 3; k2++) {
                        /* (g x F_v[:,k])_r = g_{r1} F_{r3,k} - g_{r3} F_{r1,k} */
                        ia__acc v = ia__acc_of(fw[r2][k2]);
                        if (k != j2) {
                            v = ia__acc_add(v, -ia__prod(gg[r1], fv[r3][k2]), &ovf);
                            v = ia__acc_add(v, ia__prod(gg[r3], fv[r1][k2]), &ovf);
                        }
                        gm[r2][k2] = ia__acc_round(v, &ovf);
                    }
                }
                for (r2 = 0; r2 < 3; r2++)
                    for (k2 = 0; k2 < 3; k2++) {
                        ia__acc v = IA__ACC_ZERO;
                        for (q = 0; q < 3; q++) {
#ifndef INVANIM_FLOAT
                            v = ia__acc_add(v, ia__prod(rk->m[q][r2] >> 14, gm[q][k2]), &ovf);
#else
                            v = ia__acc_add(v, ia__prod(rk->m[q][r2], gm[q][k2]), &ovf);
#endif
                        }
                        /* N(k, l)[r][c] at row l's column c, column k's r. */
                        f->nrm[(size_t)(cl + k2) * n + ck + r2] = ia__trk_share(v, f->sub[j2], cnt);
                    }
            }
        }
    }
    /* Scene constraints: weight (o_j - target) on each axis, per anchor. */
    for (i = 0; i < nanc; i++) {
        const ia_track_anchor *an = &anc[i];
        int ax;
        if (an->joint < 0 || an->joint >= s->njoints) return IA_ERR_ARG;
        for (ax = 0; ax < 3; ax++) {
            ia_fix row[INVANIM_MAX_DOF], wgt = ia_fix_div(an->weight, gs), res;
            int cols[INVANIM_MAX_DOF], nz = 0, a2, b2;
            ia_vec3 e = ia_vec3_make(ax == 0 ? IA_FIX_ONE : 0, ax == 1 ? IA_FIX_ONE : 0, ax == 2 ? IA_FIX_ONE : 0);
            ia_fix cur = ax == 0 ? f->world[an->joint].t.x : ax == 1 ? f->world[an->joint].t.y : f->world[an->joint].t.z;
            ia_fix tgt = ax == 0 ? an->target.x : ax == 1 ? an->target.y : an->target.z;
            if (!(an->axes & (1u << ax))) continue;
            res = ia_fix_mul(wgt, ia_fix_mul(ia_fix_sub(tgt, cur), f->inv_len));
            /* Translation (in L): d o_j = L dt~; rotation k: (o_j - o_k) x e. */
            for (k = 0; k < 3; k++) { row[nz] = k == ax ? wgt : 0; cols[nz++] = k; }
            for (k = s->j[an->joint].parent; k >= 0; k = s->j[k].parent) {
                ia_vec3 lv, cr;
                ia_rot3 rt;
                if (f->rcol[k] < 0) continue;
                lv = ia_vec3_scale(ia_vec3_sub(f->world[an->joint].t, f->world[k].t), f->inv_len);
                cr = ia_vec3_cross(lv, e);
                ia_rot3_transpose(&f->world[k].r, &rt);
                cr = ia_vec3_scale(ia_rot3_apply(&rt, cr), wgt);
                row[nz] = cr.x; cols[nz++] = f->rcol[k];
                row[nz] = cr.y; cols[nz++] = f->rcol[k] + 1;
                row[nz] = cr.z; cols[nz++] = f->rcol[k] + 2;
            }
            for (a2 = 0; a2 < nz; a2++) {
                f->rhs[cols[a2]] = ia__acc_add(f->rhs[cols[a2]], ia__prod(row[a2], res), &ovf);
                for (b2 = 0; b2 < nz; b2++)
                    if (cols[b2] <= cols[a2])
                        f->nrm[(size_t)cols[a2] * n + cols[b2]] =
                            ia__acc_add(f->nrm[(size_t)cols[a2] * n + cols[b2]], ia__prod(row[a2], row[b2]), &ovf);
            }
        }
    }
    if (!s->j[0].has_pos) {
        /* A root without position channels cannot move. */
        for (k = 0; k < 3; k++) {
            f->rhs[k] = IA__ACC_ZERO;
            for (i = 0; i < n; i++) { f->nrm[(size_t)k * n + i] = IA__ACC_ZERO; f->nrm[(size_t)i * n + k] = IA__ACC_ZERO; }
        }
    }
    for (k = 0; k < n; k++) f->active[k] = f->nrm[(size_t)k * n + k] != IA__ACC_ZERO;
    /* The database prior's rows (as the damping's, in the solve's units):
     * (pw / gs)^2 on the diagonal, -(pw / gs)^2 d on the right. */
    if (f->p->prior)
        for (j = 0; j < s->njoints; j++) {
            ia_fix dw, dv3[3];
            ia__acc dd;
            if (pwt[j] <= 0) continue;
            dw = ia_fix_div(pwt[j], gs);
            dd = ia__prod(dw, dw);
            dv3[0] = pdv[j].x; dv3[1] = pdv[j].y; dv3[2] = pdv[j].z;
            for (k = 0; k < 3; k++) {
                int c2 = f->rcol[j] + k;
                f->nrm[(size_t)c2 * n + c2] = ia__acc_add(f->nrm[(size_t)c2 * n + c2], dd, &ovf);
                f->rhs[c2] = ia__acc_add(f->rhs[c2], -ia__prod(ia_fix_mul(dw, dw), dv3[k]), &ovf);
            }
        }
    /* Damping (Tikhonov toward no motion), Jacobi scaling, Cholesky. */
    {
        for (k = 0; k < n; k++) {
            ia_fix dw = ia_fix_div(f->dk[k], gs);
            ia__acc dd = ia__prod(dw, dw);
            if (dd == IA__ACC_ZERO) dd = ia__prod(IA_FIX(1.0 / 256), IA_FIX(1.0 / 256));
            f->nrm[(size_t)k * n + k] = ia__acc_add(f->nrm[(size_t)k * n + k], dd, &ovf);
            f->rhs[k] = ia__acc_add(f->rhs[k], -ia__prod(ia_fix_mul(dw, dw), f->tot[k]), &ovf);
            f->d[k] = ia__acc_sqrt(f->nrm[(size_t)k * n + k]);
        }
        /* D floored at 1/1024 of the largest of its kind (translation,
         * rotation): a column of rounding noise must not make a ratio the
         * fixed build saturates (as in the fitter). */
        {
            ia_fix dmax[2] = {0, 0};
            for (k = 0; k < n; k++) dmax[k >= 3] = IA__MAX(dmax[k >= 3], f->d[k]);
            for (k = 0; k < n; k++) {
                ia_fix lo2 = dmax[k >= 3] / 1024;
                if (lo2 <= 0) lo2 = IA_FIX_EPS;
                if (f->d[k] < lo2) f->d[k] = lo2;
            }
        }
    }
    if (ovf) return IA_ERR_OVERFLOW;
    {
        /* A system the precision cannot factor (near-degenerate views of
         * a part) is solved again with Marquardt damping added to the
         * scaled diagonal, 1/16 up to 4: a shorter, still downhill step. */
        ia_status st = IA_OK;
        int attempt, na = 0, ka, ia;
        int16_t act[INVANIM_MAX_DOF];
        ia_fix yc[INVANIM_MAX_DOF];
        /* Only the columns something observes are solved for (a hidden
         * hand's have the prior alone, so their step is 0): the Cholesky
         * is the cost, cubic in the columns. */
        /* Last column first: the skeleton's parts come parents before
         * children, so reversed every subtree's columns are consecutive and
         * end at its root's, a row couples only its own subtree (a sample
         * moves a part and its ancestors alone), and the factor's rows
         * start late (ia_chol_factor skips the zeros before them: its cost
         * falls from cubic to about the sum of the subtrees' squares). */
        for (k = n - 1; k >= 0; k--)
            if (f->active[k]) act[na++] = (int16_t)k;
        for (attempt = 0; attempt < 5; attempt++) {
            ia_fix extra = attempt ? ia_fix_mul(IA_FIX(1.0 / 16), ia_fix_from_int(1 << (2 * (attempt - 1)))) : 0;
            for (ka = 0; ka < na; ka++) {
                k = act[ka];
                for (ia = 0; ia <= ka; ia++) {
                    i = act[ia]; /* i >= k: nrm holds its lower triangle */
                    f->m[(size_t)ka * na + ia] = ia__fit_ratio(f->nrm[(size_t)i * n + k], f->d[k], f->d[i]);
                }
                f->m[(size_t)ka * na + ka] = ia_fix_add(f->m[(size_t)ka * na + ka], extra * (1 << IA__FIT_SL));
                yc[ka] = ia__acc_div(f->rhs[k], f->d[k], &ovf) * (1 << IA__FIT_SL);
            }
            if (!na) break;
            st = ia_chol_factor(f->m, na);
            if (st == IA_OK) st = ia_chol_solve(f->m, na, yc, yc);
            if (st != IA_ERR_ILLCOND && st != IA_ERR_SINGULAR) break;
        }
        if (st) return st;
        for (k = 0; k < n; k++) f->y[k] = 0;
        for (ka = 0; ka < na; ka++) f->y[act[ka]] = ia_fix_div(yc[ka], f->d[act[ka]]);
    }
    return IA_OK;
}

/* The tracker's state over the caller's work area (ia_track_work_bytes;
 * f->n already set). */
static void ia__trk_setup(ia__trk *fp, const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c,
                          const ia_track_params *p, void *work)
{
    unsigned char *w;
    int j;
#define f (*fp)
    f.s = s; f.b = b; f.c = c; f.p = p;
    f.cap = IA__MIN(p->max_samples, INVANIM_TRACK_MAX_SAMPLES);
    if (f.cap < 1) f.cap = 1;
    for (j = 0; j < s->njoints; j++) f.rcol[j] = (int16_t)(j == 0 ? (s->j[0].has_rot ? 3 : -1) : f.dof[j]);
    f.len_unit = ia_fix_div(ia__trk_rest_height(s), IA_FIX(8.0));
    if (f.len_unit <= 0) f.len_unit = IA_FIX_EPS;
    f.inv_len = ia_fix_div(IA_FIX_ONE, f.len_unit);
    w = (unsigned char *)work;
    w += (8 - ((uintptr_t)w & 7)) & 7;
    f.h = (ia__acc *)(void *)w; w += sizeof(ia__acc) * 27 * INVANIM_MAX_JOINTS;
    f.cm = (ia_fix *)(void *)w; w += sizeof(ia_fix) * 27 * INVANIM_MAX_JOINTS;
    f.nrm = (ia__acc *)(void *)w; w += sizeof(ia__acc) * (size_t)f.n * f.n;
    f.rhs = (ia__acc *)(void *)w; w += sizeof(ia__acc) * (size_t)f.n;
    f.world = (ia_xform *)(void *)w; w += sizeof(ia_xform) * INVANIM_MAX_JOINTS;
    f.smp = (ia__trk_sample *)(void *)w; w += sizeof(ia__trk_sample) * INVANIM_TRACK_MAX_SAMPLES;
    f.m = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)f.n * f.n;
    f.y = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)f.n;
    f.d = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)f.n;
    f.tot = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)f.n;
    f.dk = (ia_fix *)(void *)w; w += sizeof(ia_fix) * (size_t)f.n;
    f.zbuf = (int32_t *)(void *)w; w += (size_t)4 * c->width * c->height;
    f.zcur = (int32_t *)(void *)w; w += (size_t)4 * c->width * c->height;
    f.gray.data = w;
    f.gray.width = c->width;
    f.gray.height = c->height;
    f.gray.stride = c->width;
    f.nsamp = 0;
    {
        ia_rot3 rt;
        ia_rot3_transpose(&c->world_to_cam.r, &rt);
        f.eye = ia_rot3_apply(&rt, ia_vec3_make(-c->world_to_cam.t.x, -c->world_to_cam.t.y,
                                                -c->world_to_cam.t.z));
    }
#undef f
}

/* est moved by sc times the solved increments f->y (normalised units). */
static void ia__trk_apply(const ia__trk *f, ia_pose *est, ia_fix sc)
{
    const ia_skeleton *s = f->s;
    int j;
    for (j = 0; j < s->njoints; j++) {
        int cc = f->rcol[j];
        ia_vec3 wv = ia_vec3_make(0, 0, 0), dt = ia_vec3_make(0, 0, 0);
        if (j == 0 && s->j[0].has_pos)
            dt = ia_vec3_scale(ia_vec3_make(ia_fix_mul(f->y[0], sc), ia_fix_mul(f->y[1], sc), ia_fix_mul(f->y[2], sc)), f->len_unit);
        if (cc >= 0) wv = ia_vec3_make(ia_fix_mul(f->y[cc], sc), ia_fix_mul(f->y[cc + 1], sc), ia_fix_mul(f->y[cc + 2], sc));
        if (cc >= 0 || j == 0) ia_pose_apply_increment(est, j, wv, dt);
    }
}

/* Scene constraints alone (no image): the smallest change of *pose, in
 * the tracker's damped metric, that puts the anchored nodes on their
 * targets: damped Gauss-Newton on the anchors' misses, up to 12 steps. */
static ia_status ia__trk_constrain(const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c,
                                   ia_pose *pose, const ia_track_anchor *anc, int na,
                                   const ia_track_params *p, void *work)
{
    ia__trk f;
    ia__acc cost, cst;
    ia_fix rms;
    int it, used, j;
    ia_status st;
    f.n = ia_pose_dofs(s, f.dof);
    ia__trk_setup(&f, s, b, c, p, work);
    f.nsamp = 0;
    f.zcur = NULL;
    for (j = 0; j < f.n; j++) f.tot[j] = 0;
    ia_fk(s, pose, f.world);
    st = ia__trk_step(&f, NULL, 0, anc, na, 0, &cost, &rms, &used);
    if (st) return st;
    for (it = 0; it < 12; it++) {
        ia_fix sc = IA_FIX_ONE;
        int ok = 0, bt;
        ia_fk(s, pose, f.world);
        st = ia__trk_step(&f, NULL, 0, anc, na, 1, &cst, &rms, &used);
        if (st) return st;
        for (bt = 0; bt < 5 && !ok; bt++, sc /= 2) {
            ia_pose trial = *pose;
            ia__trk_apply(&f, &trial, sc);
            for (j = 0; j < f.n; j++) f.tot[j] = ia_fix_add(f.tot[j], ia_fix_mul(f.y[j], sc));
            ia_fk(s, &trial, f.world);
            st = ia__trk_step(&f, NULL, 0, anc, na, 0, &cst, &rms, &used);
            if (st) return st;
            if (cst < cost) { ok = 1; *pose = trial; cost = cst; }
            else for (j = 0; j < f.n; j++) f.tot[j] = ia_fix_sub(f.tot[j], ia_fix_mul(f.y[j], sc));
        }
        if (!ok) break;
    }
    return IA_OK;
}

ia_status ia_track_frame(const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c,
                         const ia_pyramid *prev, const ia_pyramid *next, const ia_pose *from,
                         ia_pose *pose, const ia_track_anchor *anchors, int nanchors,
                         const ia_track_params *p, void *work, size_t work_bytes,
                         ia_track_report *rep)
{
    ia__trk f;
    ia_track_params dp;
    int levels, l, j, it, total_iters = 0;
    ia_status st = IA_OK;
    ia_fix spacing0;

    if (rep) memset(rep, 0, sizeof *rep);
    if (!s || !b || !c || !prev || !next || !from || !pose || !work || (nanchors > 0 && !anchors) ||
        nanchors < 0 || s->njoints < 1 || s->njoints > INVANIM_MAX_JOINTS)
        return IA_ERR_ARG;
    if (!p) { ia_track_default_params(&dp); p = &dp; }
    if (prev->img[0].width != c->width || prev->img[0].height != c->height ||
        next->img[0].width != c->width || next->img[0].height != c->height || !next->ix[0])
        return IA_ERR_ARG;
    f.n = ia_pose_dofs(s, f.dof);
    if (f.n > INVANIM_MAX_DOF) return IA_ERR_CAPACITY;
    if (work_bytes < IA__TRK_WORK(c->width, c->height, f.n)) return IA_ERR_NOMEM;
    ia__trk_setup(&f, s, b, c, p, work);

    /* The model's own z-buffer at the previous pose decides visibility. */
    ia_fk(s, from, f.world);
    ia_render_clear(&f.gray, 0, f.zbuf);
    st = ia_render_body(s, b, f.world, c, 0, &f.gray, f.zbuf);
    if (st) return st;

    levels = IA__MIN(p->levels, IA__MIN(prev->levels, next->levels));
    if (levels < 1) levels = 1;
    spacing0 = p->sample_step >= IA_FIX(0.5) ? p->sample_step : IA_FIX(2.0);
    /* Place the samples once per level from the previous pose, then iterate
     * from the running estimate. */
    {
        ia_pose prevpose = *from, est = *pose;
        uint16_t counts[INVANIM_MAX_JOINTS];
        for (j = 0; j < f.n; j++) f.tot[j] = 0;
        for (l = levels - 1; l >= 0; l--) {
            /* Coarse levels sample twice as densely as their pixels. */
            ia_fix spacing = l > 1 ? spacing0 * (1 << (l - 1)) : spacing0;
            ia_fix rms = 0;
            int used = 0, ns;
            ia_fk(s, &prevpose, f.world);
            ns = ia__trk_samples(&f, prev, l, spacing, l == 0 ? counts : NULL);
            if (l == 0 && ns >= f.cap) {
                /* Too many at the nominal spacing: spread them wider. */
                ia_fix sp2 = ia_fix_mul(spacing0, IA_FIX(1.5));
                while (ns >= f.cap && sp2 < ia_fix_from_int(64)) {
                    ns = ia__trk_samples(&f, prev, 0, sp2, counts);
                    sp2 = ia_fix_mul(sp2, IA_FIX(1.3));
                }
            }
            f.nsamp = ns;
            if (!ns) continue;
            /* Occlusion at the running estimate: the model's z-buffer there
             * (each level starts nearer the new frame's pose), so samples the
             * new frame hides (a leg passing the other) drop out. */
            ia_fk(s, &est, f.world);
            ia_render_clear(&f.gray, 0, f.zcur);
            st = ia_render_body(s, b, f.world, c, 0, &f.gray, f.zcur);
            if (st) break;
            {
                ia__acc cur_cost;
                ia_fk(s, &est, f.world);
                st = ia__trk_step(&f, next, l, anchors, nanchors, 0, &cur_cost, &rms, &used);
                if (st) break;
                if (rep && l == 0) rep->rms_init = rms;
                for (it = 0; it < p->max_iters; it++) {
                    ia_fix smax = 0, tmax = 0, sc = IA_FIX_ONE;
                    ia__acc cst = cur_cost, dummy;
                    int bt, ok = 0;
                    ia_fix r2;
                    int u2;
                    ia_fk(s, &est, f.world);
                    st = ia__trk_step(&f, next, l, anchors, nanchors, 1, &dummy, &r2, &u2);
                    if (st) break;
                    total_iters++;
                    for (j = 0; j < s->njoints; j++)
                        if (f.rcol[j] >= 0)
                            smax = IA__MAX(smax, ia_vec3_norm(ia_vec3_make(f.y[f.rcol[j]], f.y[f.rcol[j] + 1], f.y[f.rcol[j] + 2])));
                    tmax = ia_vec3_norm(ia_vec3_make(f.y[0], f.y[1], f.y[2]));
                    /* At most 0.2 rad or 0.2 L a step; halved (up to 4
                     * times) until the cost goes down. */
                    if (smax > IA_FIX(0.2)) sc = ia_fix_div(IA_FIX(0.2), smax);
                    if (tmax > IA_FIX(0.2)) sc = IA__MIN(sc, ia_fix_div(IA_FIX(0.2), tmax));
                    for (bt = 0; bt < 5 && !ok; bt++, sc /= 2) {
                        ia_pose trial = est;
                        ia__trk_apply(&f, &trial, sc);
                        for (j = 0; j < f.n; j++) f.tot[j] = ia_fix_add(f.tot[j], ia_fix_mul(f.y[j], sc));
                        ia_fk(s, &trial, f.world);
                        st = ia__trk_step(&f, next, l, anchors, nanchors, 0, &cst, &r2, &u2);
                        if (st) break;
                        if (cst < cur_cost) {
                            ok = 1;
                            est = trial;
                            cur_cost = cst;
                            rms = r2;
                            used = u2;
                        } else {
                            for (j = 0; j < f.n; j++) f.tot[j] = ia_fix_sub(f.tot[j], ia_fix_mul(f.y[j], sc));
                        }
                    }
                    if (st || !ok) break;
                    if (ia_fix_mul(IA__MAX(smax, tmax), sc * 2) < IA_FIX(0.0005)) break;
                }
            }
            if (st) break;
            if (rep && l == 0) {
                ia_fk(s, &est, f.world);
                rep->rms = rms;
                rep->samples = ns;
                (void)used;
            }
        }
        if (rep) {
            /* Per node: the samples moving with it (its child bones); hidden
             * when its whole subtree shows fewer than min_samples. */
            uint32_t sub[INVANIM_MAX_JOINTS];
            for (j = 0; j < s->njoints; j++) { rep->part_samples[j] = 0; sub[j] = 0; }
            if (levels >= 1)
                for (j = 1; j < s->njoints; j++) {
                    int a = s->j[j].parent;
                    if (a >= 0) {
                        uint32_t v2 = (uint32_t)rep->part_samples[a] + counts[j];
                        rep->part_samples[a] = (uint16_t)IA__MIN(v2, 65535u);
                    }
                }
            for (j = s->njoints - 1; j >= 0; j--) {
                sub[j] += rep->part_samples[j];
                if (s->j[j].parent >= 0) sub[s->j[j].parent] += sub[j];
            }
            for (j = 0; j < s->njoints; j++)
                rep->hidden[j] = (uint8_t)(f.rcol[j] >= 0 && sub[j] < (uint32_t)p->min_samples);
            {
                /* Out of the image: a node whose every bone (to each of its
                 * children) has its midpoint outside the image or behind
                 * the camera at from is hidden as an occluded one is,
                 * whatever samples its bones' visible ends still gave (a
                 * thigh cut by the frame's bottom edge: its few samples by
                 * the hip do not fix where the knee went).  A body in view
                 * never meets this: nothing changes for it. */
                uint8_t any[INVANIM_MAX_JOINTS], in[INVANIM_MAX_JOINTS];
                const ia_fix wmax = ia_fix_from_int(c->width), hmax = ia_fix_from_int(c->height);
                ia_fk(s, from, f.world);
                for (j = 0; j < s->njoints; j++) { any[j] = 0; in[j] = 0; }
                for (j = 1; j < s->njoints; j++) {
                    int a = s->j[j].parent;
                    ia_fix u, v, z;
                    ia_vec3 mid;
                    if (a < 0) continue;
                    any[a] = 1;
                    mid = ia_vec3_scale(ia_vec3_add(f.world[a].t, f.world[j].t), IA_FIX(0.5));
                    if (ia_camera_project(c, mid, &u, &v, &z) && u >= 0 && v >= 0 && u < wmax && v < hmax) in[a] = 1;
                }
                for (j = 0; j < s->njoints; j++)
                    if (f.rcol[j] >= 0 && any[j] && !in[j]) rep->hidden[j] = 1;
            }
            rep->iters = total_iters;
        }
        if (st == IA_OK || st == IA_ERR_NOCONV) *pose = est;
    }
    return st;
}

/* ------------------------------------------------------------------------
 * A whole interval: accumulate from the first keyframe, correct the drift
 * against the second (section 12), re-track from the corrected poses and
 * correct again, until a round changes no node by more than round_tol.
 * Round 1 tracks frame k+1 from its own running estimate of frame k; a
 * later round tracks it from the corrected frame k, keeps the measured
 * increment (corrected k -> tracked k+1) and accumulates those from the
 * keyframe again, so the correction always acts on measured increments.
 *
 * Feet, for the ground plane: nodes at least three rotating parts below
 * the root (so a floor-level placement root is never one) that lie in the
 * lowest 12% of the body at the first keyframe.  A foot within
 * contact_height of the plane and moving less than contact_speed per frame
 * is held where it was (no sliding) and never below the plane; after a
 * frame is tracked, a foot found below the plane is lifted onto it and the
 * frame solved again.
 * ---------------------------------------------------------------------- */

void ia_track_interval_default_params(const ia_skeleton *s, ia_track_interval_params *p)
{
    ia_fix h = IA_FIX(100.0);
    if (!p) return;
    if (s && s->njoints > 0 && s->njoints <= INVANIM_MAX_JOINTS) h = ia__trk_rest_height(s);
    ia_track_default_params(&p->frame);
    /* Measured on make bench-track (five clips' corrected means summed):
     * predict 0 and damping 16, 10.89%; predict 2, 10.04%; with damping
     * 24 too, 9.86% (32: 9.89%, 48: 10.67%, 8: 11.88%); predict 6, 9.34%
     * (damping 16: 9.73%, 32: 9.55%); predict 3, 9.83% but 10.18% with
     * the ground plane (6: 9.49%).  Then denser samples (1.75 px apart
     * instead of 2) with parts hidden below 6 samples (not 12) and
     * Tukey's cut at 24 gray levels (robust 6, not 8): 8.70%, 9.08%
     * with the ground plane.  With the samples' projection made cheaper
     * (one division each), 1.5 px apart: 8.51%, 8.76% with the plane,
     * bandai_walk 1.755 -> 1.644%, for 1.36x the samples at about the
     * time 1.75 px took before. */
    p->frame.damping = IA_FIX(24.0);
    p->frame.sample_step = IA_FIX(1.5);
    p->frame.min_samples = 6;
    p->frame.robust = IA_FIX(6.0);
    p->rounds = 3;
    p->correct = 1;
    p->predict = 6;
    p->round_tol = ia_fix_mul(h, IA_FIX(0.001));
    p->use_ground = 0;
    p->ground_y = 0;
    p->contact_height = ia_fix_mul(h, IA_FIX(0.03));
    p->contact_speed = ia_fix_mul(h, IA_FIX(0.004));
    p->ground_weight = ia_fix_div(IA_FIX(64.0), IA__MAX(ia_fix_mul(h, IA_FIX(0.01)), IA_FIX_EPS));
    p->depth_from_keys = 1;
    p->key_before = p->key_after = NULL;
    p->gap_before = p->gap_after = 0;
    p->check_keys = 1;
    p->keys_margin = IA_FIX(1.35);
}

#define IA__TRK_WIN 3 /* pyramid border for bilinear samples only */

/* A foot's state in one frame for the ground pass. */
typedef struct ia__trk_hold {
    ia_vec3 at;      /* its world position */
    ia_vec3 target;  /* where its contact run holds it */
    uint8_t contact; /* 1: low and slow; 2: in a run with a target */
} ia__trk_hold;

size_t ia_track_interval_work_bytes(const ia_skeleton *s, int width, int height, int n)
{
    size_t tw = ia_track_work_bytes(s, width, height), pb;
    if (!tw || n < 2) return 0;
    pb = ia_pyramid_bytes(width, height, INVANIM_MAX_LEVELS, IA__TRK_WIN, IA_PYR_DERIVS);
    if (!pb) return 0;
    return tw + 2 * pb + sizeof(ia_pose) * (size_t)n * 2 + (size_t)n * s->njoints +
           sizeof(ia_xform) * INVANIM_MAX_JOINTS * 2 + sizeof(ia__trk_hold) * (size_t)n * s->njoints + 64;
}

/* Append an anchor: node j held at target on the axes set (weight as
 * ia_track_anchor's). */
static void ia__trk_anchor(ia_track_anchor *anc, int *na, int j, unsigned axes, ia_vec3 target,
                           ia_fix weight)
{
    anc[*na].joint = (int16_t)j;
    anc[*na].axes = (uint8_t)axes;
    anc[*na].target = target;
    anc[*na].weight = weight;
    (*na)++;
}

/* b moved on by the motion from a to b: rotations b (a^T b), translations
 * 2 b - a (constant velocity). */
static void ia__trk_extrapolate(const ia_skeleton *s, const ia_pose *a, const ia_pose *b, ia_pose *out)
{
    int j;
    for (j = 0; j < s->njoints; j++) {
        ia_rot3 at, d;
        ia_rot3_transpose(&a->rot[j], &at);
        ia_rot3_mul(&at, &b->rot[j], &d);
        ia_rot3_mul(&b->rot[j], &d, &out->rot[j]);
        ia_rot3_orthonormalize(&out->rot[j]);
        out->pos[j] = ia_vec3_add(b->pos[j], ia_vec3_sub(b->pos[j], a->pos[j]));
    }
}

/* from moved on by the keyframes' own motion from frame t to t + 1 of an
 * interval of n frames (ia_pose_interpolate's, key0 to key1): each local
 * rotation by the slerp's increment in its moving frame, each translation
 * by the interpolation's step. */
static void ia__trk_key_motion(const ia_skeleton *s, const ia_pose *key0, const ia_pose *key1, int n, int t,
                               const ia_pose *from, ia_pose *out)
{
    ia_pose ba, bb;
    int j;
    ia_pose_interpolate(s, key0, key1, ia_fix_div(ia_fix_from_int(t), ia_fix_from_int(n - 1)), &ba);
    ia_pose_interpolate(s, key0, key1, ia_fix_div(ia_fix_from_int(t + 1), ia_fix_from_int(n - 1)), &bb);
    for (j = 0; j < s->njoints; j++) {
        ia_rot3 at, d;
        ia_rot3_transpose(&ba.rot[j], &at);
        ia_rot3_mul(&at, &bb.rot[j], &d);
        ia_rot3_mul(&from->rot[j], &d, &out->rot[j]);
        ia_rot3_orthonormalize(&out->rot[j]);
        out->pos[j] = ia_vec3_add(from->pos[j], ia_vec3_sub(bb.pos[j], ba.pos[j]));
    }
}

/* Largest distance between corresponding nodes of two poses. */
static ia_fix ia__trk_pose_dist(const ia_skeleton *s, const ia_pose *a, const ia_pose *b, ia_xform *wa,
                                ia_xform *wb)
{
    ia_fix m = 0;
    int j;
    ia_fk(s, a, wa);
    ia_fk(s, b, wb);
    for (j = 0; j < s->njoints; j++) m = IA__MAX(m, ia_vec3_norm(ia_vec3_sub(wa[j].t, wb[j].t)));
    return m;
}

/* A foot moving less than speed from prev to at, counting only motion
 * across the ray from the eye: one camera measures that well, while the
 * motion along the ray is the depth the tracker is least sure of. */
static int ia__trk_slow(ia_vec3 eye, ia_vec3 at, ia_vec3 prev, ia_fix speed)
{
    ia_vec3 d = ia_vec3_sub(at, prev), ray;
    if (ia_vec3_normalize(ia_vec3_sub(at, eye), &ray) == IA_OK)
        d = ia_vec3_sub(d, ia_vec3_scale(ray, ia_vec3_dot(d, ray)));
    return ia_vec3_norm(d) <= speed;
}

/* The mean distance of a pose's nodes from the eye (wa: its world frames),
 * and the unit vector from the eye toward their centroid in *ray. */
static ia_fix ia__trk_eye_dist(const ia_skeleton *s, const ia_xform *wa, ia_vec3 eye, ia_vec3 *ray)
{
    ia__acc sd = IA__ACC_ZERO, sx = IA__ACC_ZERO, sy = IA__ACC_ZERO, sz = IA__ACC_ZERO;
    ia_fix cnt = ia_fix_from_int(s->njoints);
    int j, ovf = 0;
    for (j = 0; j < s->njoints; j++) {
        ia_vec3 d = ia_vec3_sub(wa[j].t, eye);
        sd = ia__acc_add(sd, ia__acc_of(ia_vec3_norm(d)), &ovf);
        sx = ia__acc_add(sx, ia__acc_of(d.x), &ovf);
        sy = ia__acc_add(sy, ia__acc_of(d.y), &ovf);
        sz = ia__acc_add(sz, ia__acc_of(d.z), &ovf);
    }
    if (ray) {
        ia_vec3 m = ia_vec3_make(ia__acc_div(sx, cnt, &ovf), ia__acc_div(sy, cnt, &ovf), ia__acc_div(sz, cnt, &ovf));
        if (ia_vec3_normalize(m, ray) != IA_OK) *ray = ia_vec3_make(0, 0, 0);
    }
    return ia__acc_div(sd, cnt, &ovf);
}

/* The body's distance from the camera through the interval taken from the
 * keyframes (see ia_track_interval_params.depth_from_keys): d, the mean
 * distance of the nodes from the eye, follows the cubic Hermite curve
 * from key0's d0 to key1's d1 with Catmull-Rom slopes (d1 - d_before) /
 * (gap_before + n - 1) and (d_after - d0) / (gap_after + n - 1) per frame,
 * d1 - d0 over the interval where a neighbour is missing; every frame
 * in between is moved (its root, when it has position channels) along
 * the ray from the eye to its centroid to meet it.  A move along that ray
 * changes little in the image but the body's size there, which is what a
 * single camera measures least: on make bench-track the common part of
 * the depth error (the whole body too near or too far) was 0.8-1.8% of
 * the height after drift correction, and this cut the five clips' summed
 * mean error from 11.93% to 10.89%. */
static void ia__trk_depth_from_keys(const ia_skeleton *s, const ia_track_interval_params *p, ia_vec3 eye,
                                    const ia_pose *key0, const ia_pose *key1, ia_pose *poses, int n,
                                    ia_xform *wa)
{
    ia_fix d0, d1, m0, m1, span = ia_fix_from_int(n - 1);
    int t;
    if (n < 3) return;
    ia_fk(s, key0, wa);
    d0 = ia__trk_eye_dist(s, wa, eye, NULL);
    ia_fk(s, key1, wa);
    d1 = ia__trk_eye_dist(s, wa, eye, NULL);
    /* Slopes per interval (the change over n - 1 frames). */
    m0 = m1 = ia_fix_sub(d1, d0);
    if (p->key_before && p->gap_before > 0) {
        ia_fk(s, p->key_before, wa);
        m0 = ia_fix_mul(ia_fix_div(ia_fix_sub(d1, ia__trk_eye_dist(s, wa, eye, NULL)),
                                   ia_fix_from_int(p->gap_before + n - 1)), span);
    }
    if (p->key_after && p->gap_after > 0) {
        ia_fk(s, p->key_after, wa);
        m1 = ia_fix_mul(ia_fix_div(ia_fix_sub(ia__trk_eye_dist(s, wa, eye, NULL), d0),
                                   ia_fix_from_int(p->gap_after + n - 1)), span);
    }
    for (t = 1; t + 1 < n; t++) {
        ia_fix u = ia_fix_div(ia_fix_from_int(t), span), u2 = ia_fix_mul(u, u), u3 = ia_fix_mul(u2, u);
        ia_fix h00 = ia_fix_add(ia_fix_sub(2 * u3, 3 * u2), IA_FIX_ONE), h10 = ia_fix_add(ia_fix_sub(u3, 2 * u2), u);
        ia_fix h01 = ia_fix_sub(3 * u2, 2 * u3), h11 = ia_fix_sub(u3, u2);
        ia_fix want = ia_fix_add(ia_fix_add(ia_fix_mul(h00, d0), ia_fix_mul(h10, m0)),
                                 ia_fix_add(ia_fix_mul(h01, d1), ia_fix_mul(h11, m1)));
        ia_vec3 ray;
        ia_fix have;
        ia_fk(s, &poses[t], wa);
        have = ia__trk_eye_dist(s, wa, eye, &ray);
        poses[t].pos[0] = ia_vec3_add(poses[t].pos[0], ia_vec3_scale(ray, ia_fix_sub(want, have)));
    }
}

ia_status ia_track_interval(const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c,
                            ia_track_frames_fn frames, void *user, int n, const ia_pose *key0,
                            const ia_pose *key1, const ia_track_interval_params *p,
                            ia_pose *poses, void *work, size_t work_bytes,
                            ia_track_interval_report *rep)
{
    ia_track_interval_params dp;
    unsigned char *w;
    size_t pb, tw;
    ia_pyramid pyr[2];
    void *pmem[2];
    ia_pose *est, *old;
    uint8_t *hidden;
    ia__trk_hold *hold;
    ia_xform *wa, *wb;
    int16_t feet[INVANIM_MAX_JOINTS];
    ia_vec3 eye;
    int nfeet = 0, round, t, j, correct;
    ia_status st = IA_OK;
    ia__acc rms_sum = IA__ACC_ZERO;
    int rms_n = 0, dummy_ovf = 0;

    if (rep) memset(rep, 0, sizeof *rep);
    if (!s || !b || !c || !frames || !key0 || !poses || !work || n < 2) return IA_ERR_ARG;
    if (!p) { ia_track_interval_default_params(s, &dp); p = &dp; }
    if (work_bytes < ia_track_interval_work_bytes(s, c->width, c->height, n)) return IA_ERR_NOMEM;
    correct = p->correct && key1;
    pb = ia_pyramid_bytes(c->width, c->height, INVANIM_MAX_LEVELS, IA__TRK_WIN, IA_PYR_DERIVS);
    tw = ia_track_work_bytes(s, c->width, c->height);
    w = (unsigned char *)work;
    w += (8 - ((uintptr_t)w & 7)) & 7;
    est = (ia_pose *)(void *)w; w += sizeof(ia_pose) * (size_t)n;
    old = (ia_pose *)(void *)w; w += sizeof(ia_pose) * (size_t)n;
    wa = (ia_xform *)(void *)w; w += sizeof(ia_xform) * INVANIM_MAX_JOINTS;
    wb = (ia_xform *)(void *)w; w += sizeof(ia_xform) * INVANIM_MAX_JOINTS;
    pmem[0] = w; w += pb;
    pmem[1] = w; w += pb;
    hidden = w; w += (size_t)n * s->njoints;
    w += (8 - ((uintptr_t)w & 7)) & 7;
    hold = (ia__trk_hold *)(void *)w; w += sizeof(ia__trk_hold) * (size_t)n * s->njoints;
    /* w now has tw bytes left for ia_track_frame (8-aligned below). */

    /* Feet (see above): the lowest 12% of the body at either keyframe
     * (a foot raised at one is low at the other), at least three rotating
     * parts below the root. */
    {
        int kf;
        uint8_t is_foot[INVANIM_MAX_JOINTS];
        memset(is_foot, 0, sizeof is_foot);
        for (kf = 0; kf < (key1 ? 2 : 1); kf++) {
            ia_fix lo = IA_FIX_MAX, hi = -IA_FIX_MAX, lim;
            ia_fk(s, kf ? key1 : key0, wa);
            for (j = 0; j < s->njoints; j++) { lo = IA__MIN(lo, wa[j].t.y); hi = IA__MAX(hi, wa[j].t.y); }
            lim = ia_fix_add(lo, ia_fix_mul(ia_fix_sub(hi, lo), IA_FIX(0.12)));
            for (j = 1; j < s->njoints; j++) {
                int k, depth = 0;
                for (k = s->j[j].parent; k >= 0; k = s->j[k].parent) depth += s->j[k].has_rot;
                if (depth >= 3 && wa[j].t.y <= lim) is_foot[j] = 1;
            }
        }
        for (j = 1; j < s->njoints; j++)
            if (is_foot[j]) feet[nfeet++] = (int16_t)j;
        {
            ia_xform inv;
            ia_xform_inverse(&c->world_to_cam, &inv);
            eye = inv.t;
        }
    }

    poses[0] = *key0;
    for (round = 0; round < (p->rounds > 0 ? p->rounds : 1); round++) {
        ia_image img;
        int cur = 0;
        memset(hidden, 0, (size_t)n * s->njoints);
        if (round) for (t = 0; t < n; t++) old[t] = poses[t];
        st = frames(user, 0, &img);
        if (st) return st;
        if (img.width != c->width || img.height != c->height) return IA_ERR_ARG;
        st = ia_pyramid_build(&pyr[0], &img, p->frame.levels, IA__TRK_WIN, IA_PYR_DERIVS, pmem[0], pb);
        if (st) return st;
        rms_sum = IA__ACC_ZERO;
        rms_n = 0;
        for (t = 0; t + 1 < n; t++) {
            ia_track_anchor anc[INVANIM_MAX_JOINTS];
            ia_track_report tr;
            ia_pose start = poses[t], e, guess;
            int na = 0, f2, pass;
            unsigned char *fw = w + ((8 - ((uintptr_t)w & 7)) & 7);
            st = frames(user, t + 1, &img);
            if (st) return st;
            if (img.width != c->width || img.height != c->height) return IA_ERR_ARG;
            st = ia_pyramid_build(&pyr[cur ^ 1], &img, p->frame.levels, IA__TRK_WIN, IA_PYR_DERIVS,
                                  pmem[cur ^ 1], pb);
            if (st) return st;
            if (p->use_ground && nfeet) {
                /* Contacts: low and slow at the frames around the step. */
                const ia_pose *before = round ? &old[t + 1] : (t ? &poses[t - 1] : &poses[t]);
                ia_fk(s, &start, wa);
                ia_fk(s, before, wb);
                for (f2 = 0; f2 < nfeet; f2++) {
                    int jf = feet[f2];
                    ia_vec3 at = wa[jf].t;
                    if (ia_fix_sub(at.y, p->ground_y) > p->contact_height) continue;
                    if (ia_vec3_norm(ia_vec3_sub(at, wb[jf].t)) > p->contact_speed) continue;
                    if (ia_fix_sub(wb[jf].t.y, p->ground_y) > p->contact_height) continue;
                    ia__trk_anchor(anc, &na, jf, 7, ia_vec3_make(at.x, IA__MAX(at.y, p->ground_y), at.z), p->ground_weight);
                }
                if (rep) rep->contacts += na;
            }
            /* The initial guess (and what the prior pulls toward): the
             * previous round's corrected pose of frame t+1 (re-tracking
             * from the corrected poses); in the first round the last
             * frame's motion continued, or the keyframes' (only with an
             * end keyframe to correct against: plain accumulation knows
             * none). */
            if (round && (p->predict & 2)) guess = old[t + 1];
            else if (!round && t && (p->predict & 1)) ia__trk_extrapolate(s, &poses[t - 1], &poses[t], &guess);
            else if (!round && correct && (p->predict & 4)) ia__trk_key_motion(s, key0, key1, n, t, &start, &guess);
            else guess = start;
            for (pass = 0; pass < 2; pass++) {
                int lifted = 0;
                e = guess;
                st = ia_track_frame(s, b, c, &pyr[cur], &pyr[cur ^ 1], &start, &e, anc, na, &p->frame,
                                    fw, tw, &tr);
                if (st) return st;
                if (!p->use_ground || !nfeet || pass) break;
                /* A foot below the plane: lift it onto it and solve again. */
                ia_fk(s, &e, wa);
                for (f2 = 0; f2 < nfeet && na < INVANIM_MAX_JOINTS; f2++) {
                    int jf = feet[f2], k2, dup = 0;
                    if (wa[jf].t.y >= p->ground_y) continue;
                    for (k2 = 0; k2 < na; k2++) dup |= anc[k2].joint == jf;
                    if (dup) continue;
                    ia__trk_anchor(anc, &na, jf, 2, ia_vec3_make(0, p->ground_y, 0), p->ground_weight);
                    lifted = 1;
                }
                if (!lifted) break;
            }
            rms_sum = ia__acc_add(rms_sum, ia__acc_of(tr.rms), &dummy_ovf);
            rms_n++;
            for (j = 0; j < s->njoints; j++) hidden[(size_t)(t + 1) * s->njoints + j] = tr.hidden[j];
            if (round == 0) poses[t + 1] = e;
            else est[t + 1] = e;
            cur ^= 1;
        }
        if (round) {
            /* Accumulate the re-measured increments from the keyframe. */
            for (t = 0; t + 1 < n; t++) {
                for (j = 0; j < s->njoints; j++) {
                    ia_rot3 it, d;
                    ia_rot3_transpose(&old[t].rot[j], &it);
                    ia_rot3_mul(&it, &est[t + 1].rot[j], &d);
                    ia_rot3_mul(&poses[t].rot[j], &d, &poses[t + 1].rot[j]);
                    ia_rot3_orthonormalize(&poses[t + 1].rot[j]);
                    poses[t + 1].pos[j] = ia_vec3_add(poses[t].pos[j], ia_vec3_sub(est[t + 1].pos[j], old[t].pos[j]));
                }
            }
        }
        if (rep) rep->hidden += ia_pose_fill_hidden(s, poses, n, hidden);
        else (void)ia_pose_fill_hidden(s, poses, n, hidden);
        if (round == 0 && rep && key1) rep->end_drift = ia__trk_pose_dist(s, &poses[n - 1], key1, wa, wb);
        if (correct) {
            st = ia_drift_correct(s, poses, n, key1);
            if (st != IA_OK && st != IA_ERR_NOCONV) return st;
            st = IA_OK;
        }
        if (rep) {
            rep->rounds = round + 1;
            rep->rms = rms_n ? ia__acc_div(rms_sum, ia_fix_from_int(rms_n), &dummy_ovf) : 0;
        }
        if (!correct) break; /* tracking again from the same poses repeats itself */
        if (round) {
            ia_fix ch = 0;
            for (t = 1; t < n; t++) ch = IA__MAX(ch, ia__trk_pose_dist(s, &poses[t], &old[t], wa, wb));
            if (rep) rep->last_change = ch;
            if (ch <= p->round_tol) break;
        }
    }
    /* Never worse than the keyframes: the track against the keyframes alone
     * (every node slerped, est[] holds them), judged by the images.  For
     * each sequence, each frame pair's brightness residual of the motion
     * from frame t's pose to frame t+1's (ia_track_frame with no iteration,
     * level 0 alone: its rms_init), averaged over the interval; the
     * keyframes alone are kept when theirs is at most keys_margin times
     * the track's.  The track's residual is optimistic (the track was
     * solved on these very images, noise and all), hence the margin.  On
     * make bench-track-slow's tune clips (18 Bandai waves and raises of
     * the feminine, youthful and active styles, take 001, 190 intervals),
     * intervals where the keyframes alone were nearer the truth had ratios
     * 1.12-1.3 (one 2.07); on make bench-track's five clips (80 intervals)
     * none did, the smallest ratio 1.525.  Margin 1.0 left the worst tune
     * clip +0.55% of body height above its keyframes, 1.3 +0.23, 1.35
     * +0.18, 1.5 +0.09 (too near 1.525), estimated from the intervals'
     * errors; 1.35 it is (the bench then measured +0.20). */
    if (correct && p->check_keys && n > 2) {
        ia_image img;
        ia_track_params fp = p->frame;
        ia__acc sum[2];
        int cur = 0, q;
        unsigned char *fw = w + ((8 - ((uintptr_t)w & 7)) & 7);
        fp.levels = 1;
        fp.max_iters = 0;
        sum[0] = sum[1] = IA__ACC_ZERO;
        for (t = 0; t < n; t++)
            ia_pose_interpolate(s, key0, key1, ia_fix_div(ia_fix_from_int(t), ia_fix_from_int(n - 1)), &est[t]);
        st = frames(user, 0, &img);
        if (st) return st;
        if (img.width != c->width || img.height != c->height) return IA_ERR_ARG;
        st = ia_pyramid_build(&pyr[0], &img, 1, IA__TRK_WIN, IA_PYR_DERIVS, pmem[0], pb);
        if (st) return st;
        for (t = 0; t + 1 < n; t++) {
            st = frames(user, t + 1, &img);
            if (st) return st;
            if (img.width != c->width || img.height != c->height) return IA_ERR_ARG;
            st = ia_pyramid_build(&pyr[cur ^ 1], &img, 1, IA__TRK_WIN, IA_PYR_DERIVS, pmem[cur ^ 1], pb);
            if (st) return st;
            for (q = 0; q < 2; q++) {
                ia_track_report tr;
                const ia_pose *seq = q ? est : poses;
                ia_pose e = seq[t + 1];
                st = ia_track_frame(s, b, c, &pyr[cur], &pyr[cur ^ 1], &seq[t], &e, NULL, 0, &fp, fw, tw, &tr);
                if (st && st != IA_ERR_NOCONV) return st;
                st = IA_OK;
                sum[q] = ia__acc_add(sum[q], ia__acc_of(tr.rms_init), &dummy_ovf);
            }
            cur ^= 1;
        }
        {
            ia_fix rt = ia__acc_div(sum[0], ia_fix_from_int(n - 1), &dummy_ovf);
            ia_fix rk = ia__acc_div(sum[1], ia_fix_from_int(n - 1), &dummy_ovf);
            if (rep) { rep->rms_track = rt; rep->rms_keys = rk; }
            q = p->check_keys == 1 && rk <= ia_fix_mul(rt, p->keys_margin);
        }
        if (q) {
            for (t = 1; t + 1 < n; t++) poses[t] = est[t];
            if (rep) rep->keys_kept = 1;
        }
    }
    /* The body's distance from the camera from the keyframes (before the
     * ground pass, which then holds the feet where this put them). */
    if (correct && p->depth_from_keys && (p->key_before || p->key_after) && s->j[0].has_pos)
        ia__trk_depth_from_keys(s, p, eye, key0, key1, poses, n, wa);
    /* The ground plane on the final poses (the correction moves feet too).
     * Per foot, its runs of contact are found over the interval: low
     * (within contact_height of the lowest the node comes in the interval,
     * never below the plane: an ankle stands its own height above it) and
     * slow (moving less than contact_speed across the viewing ray; the
     * motion along it is the monocular depth, the least sure part of the
     * track), grown over the low frames beside it that move less than
     * twice that (hysteresis).  A run is held at one place: the keyframe's
     * if it reaches one (so it meets the keyframe without a jump), else its
     * mean (never below the plane); a foot low at both keyframes at one
     * place is held there through the interval (below); a foot below the
     * plane elsewhere is lifted onto it.
     * Each frame is then solved for them with every node outside the legs
     * held where it is (the keyframes stay as given).  On make bench-track
     * this took the ground runs' sliding from 4.1-10.2 cm to 1.3-4.1 cm and
     * their mean error down on all five clips (e.g. bandai_walk 2.70% ->
     * 2.25%): with the body free, holding a foot shifted the trunk. */
    if (p->use_ground && nfeet) {
        int last = correct ? n - 1 : n, f2, hold_body = 0;
        uint8_t legfree[INVANIM_MAX_JOINTS]; /* nodes the ground pass may move */
        unsigned char *fw = w + ((8 - ((uintptr_t)w & 7)) & 7);
#define IA__HOLD(t, f) hold[(size_t)(t) * s->njoints + (f)]
        for (t = 0; t < n; t++) {
            ia_fk(s, &poses[t], wa);
            for (f2 = 0; f2 < nfeet; f2++) IA__HOLD(t, f2).at = wa[feet[f2]].t;
        }
        for (f2 = 0; f2 < nfeet; f2++) {
            int t0;
            /* Its height when planted: an ankle stands above the plane by
             * its own height, so contact is measured from the lowest the
             * node comes in the interval (never below the plane). */
            ia_fix low = IA__HOLD(0, f2).at.y;
            for (t = 1; t < n; t++) low = IA__MIN(low, IA__HOLD(t, f2).at.y);
            low = IA__MAX(low, p->ground_y);
            for (t = 0; t < n; t++) {
                ia_vec3 at = IA__HOLD(t, f2).at, nb = IA__HOLD(t ? t - 1 : (n > 1 ? 1 : 0), f2).at;
                IA__HOLD(t, f2).contact = (uint8_t)(ia_fix_sub(at.y, low) <= p->contact_height &&
                                                   ia__trk_slow(eye, at, nb, p->contact_speed));
            }
            /* Hysteresis: a run grows over the low frames beside it that
             * move less than twice contact_speed (a tracked foot settles a
             * few frames after the true one, and leaves a little early). */
            for (t = 1; t < n; t++)
                if (!IA__HOLD(t, f2).contact && IA__HOLD(t - 1, f2).contact == 1 &&
                    ia_fix_sub(IA__HOLD(t, f2).at.y, low) <= p->contact_height &&
                    ia__trk_slow(eye, IA__HOLD(t, f2).at, IA__HOLD(t - 1, f2).at, 2 * p->contact_speed))
                    IA__HOLD(t, f2).contact = 1;
            for (t = n - 2; t >= 0; t--)
                if (!IA__HOLD(t, f2).contact && IA__HOLD(t + 1, f2).contact == 1 &&
                    ia_fix_sub(IA__HOLD(t, f2).at.y, low) <= p->contact_height &&
                    ia__trk_slow(eye, IA__HOLD(t, f2).at, IA__HOLD(t + 1, f2).at, 2 * p->contact_speed))
                    IA__HOLD(t, f2).contact = 1;
            /* Landing late: a run that reaches the end keyframe (held at
             * its exact place there) grows back over the low frames before
             * it whose foot lies within 20 contact_speeds (8% of the body)
             * of that place across the floor, fast or not, up to any other
             * run.  A foot that moves along the viewing ray lands in the
             * track a few frames after the true one, catching up in depth;
             * on make bench-track this took bandai_walk's sliding from 2.97
             * to 1.72 cm, the other clips' unchanged, the five ground means
             * summed 8.76 -> 8.80% (10 contact_speeds: 2.56 cm; 30: 1.74
             * cm; a limit of 4 or 9 frames: the same). */
            if (correct && IA__HOLD(n - 1, f2).contact) {
                ia_vec3 kp = IA__HOLD(n - 1, f2).at;
                ia_fix reach = ia_fix_mul(p->contact_speed, IA_FIX(20.0));
                for (t = n - 1; t > 0 && IA__HOLD(t - 1, f2).contact; t--) {}
                while (t > 1 && !IA__HOLD(t - 2, f2).contact &&
                       ia_fix_sub(IA__HOLD(t - 1, f2).at.y, low) <= p->contact_height &&
                       ia_vec3_norm(ia_vec3_make(ia_fix_sub(IA__HOLD(t - 1, f2).at.x, kp.x), 0,
                                                 ia_fix_sub(IA__HOLD(t - 1, f2).at.z, kp.z))) <= reach)
                    IA__HOLD(--t, f2).contact = 1;
            }
            /* Planted throughout: low at both keyframes, at the same place
             * there (within twice contact_speed across the floor), and never
             * more than contact_height up in between (twice that measured
             * the same on the bench; a heel raised higher is let go): held on
             * the line between the keyframes' places in every frame,
             * whatever the track says (it is the keyframes that are sure).
             * Likewise a foot the track shows low and slow in every frame
             * but at two places at the keyframes: dragged or turned on the
             * floor (on make bench-track: bandai_kick's sliding 2.32 -> 1.68
             * cm, the five ground means summed 9.08 -> 8.87%; such a run was
             * held at the first keyframe's place). */
            if (correct && n > 2) {
                ia_vec3 a = IA__HOLD(0, f2).at, z = IA__HOLD(n - 1, f2).at;
                ia_fix dx = ia_fix_sub(z.x, a.x), dz = ia_fix_sub(z.z, a.z);
                int up = 0, all = 1;
                for (t = 0; t < n; t++) {
                    up |= ia_fix_sub(IA__HOLD(t, f2).at.y, low) > p->contact_height;
                    all &= IA__HOLD(t, f2).contact != 0;
                }
                /* (up covers the keyframes' own heights too) */
                if (all || (!up && ia_vec3_norm(ia_vec3_make(dx, 0, dz)) <= 2 * p->contact_speed)) {
                    for (t = 0; t < n; t++) {
                        ia_fix u = ia_fix_div(ia_fix_from_int(t), ia_fix_from_int(n - 1));
                        ia_vec3 tg = ia_vec3_add(a, ia_vec3_scale(ia_vec3_sub(z, a), u));
                        if (tg.y < p->ground_y) tg.y = p->ground_y;
                        IA__HOLD(t, f2).contact = 2;
                        IA__HOLD(t, f2).target = tg;
                    }
                    continue;
                }
            }
            for (t0 = 0; t0 < n;) {
                int t1 = t0, k2;
                ia_vec3 tgt;
                if (!IA__HOLD(t0, f2).contact) { t0++; continue; }
                while (t1 + 1 < n && IA__HOLD(t1 + 1, f2).contact) t1++;
                if (t0 == 0) tgt = IA__HOLD(0, f2).at;
                else if (t1 == n - 1 && correct) tgt = IA__HOLD(n - 1, f2).at;
                else {
                    ia__acc sx = IA__ACC_ZERO, sy = IA__ACC_ZERO, sz = IA__ACC_ZERO;
                    ia_fix cnt2 = ia_fix_from_int(t1 - t0 + 1);
                    for (k2 = t0; k2 <= t1; k2++) {
                        sx = ia__acc_add(sx, ia__acc_of(IA__HOLD(k2, f2).at.x), &dummy_ovf);
                        sy = ia__acc_add(sy, ia__acc_of(IA__HOLD(k2, f2).at.y), &dummy_ovf);
                        sz = ia__acc_add(sz, ia__acc_of(IA__HOLD(k2, f2).at.z), &dummy_ovf);
                    }
                    tgt = ia_vec3_make(ia__acc_div(sx, cnt2, &dummy_ovf), ia__acc_div(sy, cnt2, &dummy_ovf),
                                       ia__acc_div(sz, cnt2, &dummy_ovf));
                }
                if (tgt.y < p->ground_y) tgt.y = p->ground_y;
                for (k2 = t0; k2 <= t1; k2++) {
                    IA__HOLD(k2, f2).contact = 2;
                    IA__HOLD(k2, f2).target = tgt;
                }
                t0 = t1 + 1;
            }
        }
        /* The legs alone move: every node outside the subtrees of the
         * feet's legs (a leg: the single-child chain above a foot, up to
         * the node it branches from) is held where it is, so holding a
         * foot bends its leg instead of shifting the body. */
        {
            uint8_t nchild[INVANIM_MAX_JOINTS];
            memset(nchild, 0, sizeof nchild);
            memset(legfree, 0, sizeof legfree);
            for (j = 1; j < s->njoints; j++) nchild[s->j[j].parent]++;
            for (f2 = 0; f2 < nfeet; f2++) {
                int top = feet[f2];
                while (s->j[top].parent > 0 && nchild[s->j[top].parent] == 1) top = s->j[top].parent;
                if (s->j[top].parent >= 0) legfree[top] = 1;
            }
            for (j = 1; j < s->njoints; j++) /* parents come before children */
                if (legfree[s->j[j].parent]) legfree[j] = 1;
            for (j = 0; j < s->njoints; j++) hold_body |= !legfree[j];
        }
        for (t = 1; t < last; t++) {
            ia_track_anchor anc[INVANIM_MAX_JOINTS];
            uint8_t low[INVANIM_MAX_JOINTS];
            int na = 0, pass, below = 1;
            memset(low, 0, sizeof low);
            /* Up to six passes: lifting one foot node can lower another
             * (a toe raised by turning the foot drops the heel). */
            for (pass = 0; pass < 6 && below; pass++) {
                if (pass) {
                    ia_fk(s, &poses[t], wa);
                    below = 0;
                    for (f2 = 0; f2 < nfeet; f2++) {
                        IA__HOLD(t, f2).at = wa[feet[f2]].t;
                        if (wa[feet[f2]].t.y < ia_fix_sub(p->ground_y, ia_fix_mul(p->contact_height, IA_FIX(0.05)))) below = low[f2] = 1;
                    }
                    if (!below) break;
                    na = 0;
                }
                for (f2 = 0; f2 < nfeet; f2++) {
                    int jf = feet[f2];
                    if (IA__HOLD(t, f2).contact == 2) {
                        /* Still below after a pass (its hold at odds with
                         * its parent's): its own hold first. */
                        ia__trk_anchor(anc, &na, jf, 7, IA__HOLD(t, f2).target,
                                       low[f2] ? ia_fix_mul(p->ground_weight, IA_FIX(8.0)) : p->ground_weight);
                    } else if (IA__HOLD(t, f2).at.y < p->ground_y) {
                        /* Lifted straight up (a vertical anchor alone would let
                         * the solve flip a toe up rather than raise the foot),
                         * unless its parent is held in a contact: then only
                         * its height (it turns about the held parent, and a
                         * point straight above may be out of its reach). */
                        int pf, held = 0;
                        for (pf = 0; pf < nfeet; pf++)
                            if (feet[pf] == s->j[jf].parent && IA__HOLD(t, pf).contact == 2) held = 1;
                        ia__trk_anchor(anc, &na, jf, held ? 2 : 7, ia_vec3_make(IA__HOLD(t, f2).at.x, p->ground_y, IA__HOLD(t, f2).at.z), p->ground_weight);
                    }
                }
                if (!na) break;
                if (rep && !pass) rep->contacts += na;
                if (hold_body) {
                    /* Feet are in the legs' subtrees: no node is anchored twice. */
                    ia_fk(s, &poses[t], wa);
                    for (j = 0; j < s->njoints && na < INVANIM_MAX_JOINTS; j++)
                        if (!legfree[j]) ia__trk_anchor(anc, &na, j, 7, wa[j].t, p->ground_weight);
                }
                st = ia__trk_constrain(s, b, c, &poses[t], anc, na, &p->frame, fw);
                if (st) return st;
            }
        }
#undef IA__HOLD
    }
    return st;
}

/* ========================================================================
 * 14. Probabilities, PCFGs, Earley-Stolcke parsing over lattices, alarms
 *
 * The paper's chapter 4.2: habitual actions as sentences of primitive
 * actions, one probabilistic grammar per interpretation, the most probable
 * interpretation chosen in the Bayes sense.  The parser is Stolcke's
 * (Computational Linguistics 21(2), 1995): Earley's chart with forward
 * (alpha) and inner (gamma) probabilities, prediction through the
 * left-corner closure R_L = (I - P_L)^-1 and completion through the unit
 * closure R_U = (I - P_U)^-1, so left recursion and unit cycles cost one
 * matrix each at load time instead of loops; scanning multiplies in each
 * candidate's likelihood (his lattice extension, section 5.5).  Empty rules
 * are compiled away exactly (null probabilities, renormalised variants).
 * Numbers are ia_prob: a 32-bit mantissa with its own exponent.
 * ====================================================================== */

/* ---- ia_prob ---- */
#define IA__PE_LIM ((int64_t)1 << 30)

static ia_prob ia__prob_zero(void)
{
    ia_prob p;
    p.m = 0; p.e = 0;
    return p;
}

#ifdef INVANIM_FLOAT
static ia_prob ia__prob_norm(double m, int64_t e)
{
    ia_prob p;
    int k;
    if (!(m > 0)) return ia__prob_zero();
    m = frexp(m, &k);
    e += k;
    if (e > IA__PE_LIM) e = IA__PE_LIM;
    if (e < -IA__PE_LIM) e = -IA__PE_LIM;
    p.m = m; p.e = (int32_t)e;
    return p;
}
ia_prob ia_prob_one(void) { return ia__prob_norm(1.0, 0); }
ia_prob ia_prob_from_ratio(uint32_t num, uint32_t den)
{
    return den ? ia__prob_norm((double)num / (double)den, 0) : ia__prob_zero();
}
ia_prob ia_prob_from_fix(ia_fix x) { return ia__prob_norm((double)x, 0); }
ia_fix ia_prob_to_fix(ia_prob p)
{
    double d;
    if (p.m == 0 || p.e < -200) return 0;
    if (p.e > 128) return IA_FIX_MAX;
    d = ldexp(p.m, p.e);
    return d > (double)IA_FIX_MAX ? IA_FIX_MAX : (ia_fix)d;
}
ia_prob ia_prob_mul(ia_prob a, ia_prob b)
{
    if (a.m == 0 || b.m == 0) return ia__prob_zero();
    return ia__prob_norm(a.m * b.m, (int64_t)a.e + b.e);
}
ia_prob ia_prob_div(ia_prob a, ia_prob b)
{
    if (a.m == 0 || b.m == 0) return ia__prob_zero();
    return ia__prob_norm(a.m / b.m, (int64_t)a.e - b.e);
}
static ia_prob ia__prob_addsub(ia_prob a, ia_prob b, int sub)
{
    int64_t d;
    if (b.m == 0) return a;
    if (a.m == 0) return sub ? ia__prob_zero() : b;
    d = (int64_t)a.e - b.e;
    if (sub && ia_prob_cmp(a, b) <= 0) return ia__prob_zero();
    if (!sub && d < 0) { ia_prob t = a; a = b; b = t; d = -d; }
    if (d > 80) return a;
    return ia__prob_norm(sub ? a.m - ldexp(b.m, -(int)d) : a.m + ldexp(b.m, -(int)d), a.e);
}
ia_prob ia_prob_exp(ia_fix x)
{
    double y = (double)x * 1.4426950408889634, n = floor(y);
    return ia__prob_norm(exp2(y - n), (int64_t)n);
}
ia_fix ia_prob_log2(ia_prob p)
{
    double d;
    if (p.m == 0) return -IA_FIX_MAX;
    d = log2(p.m) + (double)p.e;
    if (d > 32767.0) return IA_FIX_MAX;
    if (d < -32767.0) return -IA_FIX_MAX;
    return (ia_fix)d;
}
#else
/* x * 2^e as an ia_prob, rounded to nearest (x may be any 64-bit value). */
static ia_prob ia__prob_norm(uint64_t x, int64_t e)
{
    ia_prob p;
    int b = ia__bits64(x);
    if (!x) return ia__prob_zero();
    if (b > 32) {
        int s = b - 32;
        uint64_t r = (x + ((uint64_t)1 << (s - 1))) >> s;
        if (r >> 32) { r >>= 1; s++; }
        x = r;
        e += s;
    } else if (b < 32) {
        x <<= 32 - b;
        e -= 32 - b;
    }
    if (e > IA__PE_LIM) e = IA__PE_LIM;
    if (e < -IA__PE_LIM) e = -IA__PE_LIM;
    p.m = (uint32_t)x; p.e = (int32_t)e;
    return p;
}
ia_prob ia_prob_one(void) { return ia__prob_norm(1, 0); }
ia_prob ia_prob_mul(ia_prob a, ia_prob b)
{
    if (a.m == 0 || b.m == 0) return ia__prob_zero();
    return ia__prob_norm((uint64_t)a.m * b.m, (int64_t)a.e + b.e);
}
ia_prob ia_prob_div(ia_prob a, ia_prob b)
{
    uint64_t n, q, r;
    if (a.m == 0 || b.m == 0) return ia__prob_zero();
    n = (uint64_t)a.m << 32;
    q = n / b.m;                 /* in (2^31, 2^33) */
    r = n - q * b.m;
    /* one more bit for rounding: q2 = 2q + (2r >= b), rounded by norm */
    q = (q << 1) | (uint64_t)((r << 1) >= b.m);
    return ia__prob_norm(q, (int64_t)a.e - b.e - 33);
}
static ia_prob ia__prob_addsub(ia_prob a, ia_prob b, int sub)
{
    int64_t d;
    uint64_t x, y;
    if (b.m == 0) return a;
    if (a.m == 0) return sub ? ia__prob_zero() : b;
    if (sub && ia_prob_cmp(a, b) <= 0) return ia__prob_zero();
    d = (int64_t)a.e - b.e;
    if (!sub && d < 0) { ia_prob t = a; a = b; b = t; d = -d; }
    if (d > 62) return a;
    x = (uint64_t)a.m << 31;     /* < 2^63 */
    y = ((uint64_t)b.m << 31) >> d;
    return ia__prob_norm(sub ? x - y : x + y, (int64_t)a.e - 31);
}
ia_prob ia_prob_from_ratio(uint32_t num, uint32_t den)
{
    if (!den) return ia__prob_zero();
    return ia_prob_div(ia__prob_norm(num, 0), ia__prob_norm(den, 0));
}
ia_prob ia_prob_from_fix(ia_fix x)
{
    return x > 0 ? ia__prob_norm((uint64_t)x, -16) : ia__prob_zero();
}
ia_fix ia_prob_to_fix(ia_prob p)
{
    int64_t s;
    if (p.m == 0) return 0;
    s = (int64_t)p.e + 16;
    if (s >= 0) return s > 0 ? IA_FIX_MAX : (p.m > (uint32_t)IA_FIX_MAX ? IA_FIX_MAX : (ia_fix)p.m);
    if (s < -33) return 0;
    return (ia_fix)(((uint64_t)p.m + ((uint64_t)1 << (-s - 1))) >> -s);
}
/* 2^(i/16) in Q31, i = 0..15. */
static const uint32_t ia__exp2_16[16] = {
    2147483648u, 2242560872u, 2341847524u, 2445529972u, 2553802834u, 2666869345u,
    2784941738u, 2908241642u, 3037000500u, 3171459999u, 3311872529u, 3458501653u,
    3611622603u, 3771522796u, 3938502376u, 4112874773u};
ia_prob ia_prob_exp(ia_fix x)
{
    /* y = x log2(e) in Q46: log2 e to 60 bits as 1549082005 * 2^30 -
     * 343736809, so |x| up to 2^31 keeps y exact to 2^-45 (|y| < 2^62). */
    int64_t y = (int64_t)x * 1549082005 - (((int64_t)x * 343736809) >> 30);
    int64_t n = y >> 46;                        /* floor */
    uint64_t f = ((uint64_t)y & (((uint64_t)1 << 46) - 1)) >> 14; /* fraction, Q32 */
    uint64_t t, t2, t3, t4, s;
    uint32_t idx = (uint32_t)(f >> 28);
    /* 2^r for r = (f mod 2^28) / 2^32 < 1/16: e^t, t = r ln 2 < 0.0434, to
     * the t^4 term (error below 1.4e-9). */
    t = ((f & 0x0FFFFFFFu) * 2977044472u) >> 32; /* Q32 */
    t2 = (t * t) >> 32;
    t3 = (t2 * t) >> 32;
    t4 = (t3 * t) >> 32;
    s = ((uint64_t)1 << 32) + t + (t2 >> 1) + t3 / 6 + t4 / 24;
    return ia__prob_norm((uint64_t)ia__exp2_16[idx] * (s >> 1), n - 31 - 31);
}
ia_fix ia_prob_log2(ia_prob p)
{
    int64_t v;
    if (p.m == 0) return -IA_FIX_MAX;
    /* log2(m / 2^31) in [0, 1): ln of the Q16 mantissa times log2 e. */
    v = ((int64_t)ia_fix_log((ia_fix)(p.m >> 15)) * 1549082005 + ((int64_t)1 << 29)) >> 30;
    v += ((int64_t)p.e + 31) * 65536; /* a product: p.e + 31 may be negative */
    if (v > IA_FIX_MAX) return IA_FIX_MAX;
    if (v < -IA_FIX_MAX) return -IA_FIX_MAX;
    return (ia_fix)v;
}
#endif

ia_prob ia_prob_zero(void) { return ia__prob_zero(); }
int ia_prob_is_zero(ia_prob a) { return a.m == 0; }
int ia_prob_cmp(ia_prob a, ia_prob b)
{
    if (a.m == 0 || b.m == 0) return (a.m != 0) - (b.m != 0);
    if (a.e != b.e) return a.e > b.e ? 1 : -1;
    return (a.m > b.m) - (a.m < b.m);
}
ia_prob ia_prob_add(ia_prob a, ia_prob b) { return ia__prob_addsub(a, b, 0); }
ia_prob ia_prob_sub(ia_prob a, ia_prob b) { return ia__prob_addsub(a, b, 1); }
ia_prob ia_prob_max(ia_prob a, ia_prob b) { return ia_prob_cmp(a, b) >= 0 ? a : b; }

/* 10^k (0 <= k < 2^17): the float build by repeated squaring (double's
 * 53 bits keep 10^100000 to 1e-11), the fixed one from 10^(2^i) correctly
 * rounded, so at most 17 roundings (relative error below 4e-9). */
static ia_prob ia__prob_pow10(int32_t k)
{
    ia_prob r = ia_prob_one();
#ifdef INVANIM_FLOAT
    ia_prob b = ia_prob_from_ratio(10, 1);
    while (k) {
        if (k & 1) r = ia_prob_mul(r, b);
        b = ia_prob_mul(b, b);
        k >>= 1;
    }
#else
    static const ia_prob pow2k[17] = {
        {2684354560u, -28}, {3355443200u, -25}, {2621440000u, -18}, {3200000000u, -5},
        {2384185791u, 22}, {2646977960u, 75}, {3262652234u, 181}, {2478458826u, 394},
        {2860444668u, 819}, {3810107567u, 1669}, {3379983751u, 3370}, {2659924830u, 6772},
        {3294646787u, 13575}, {2527306193u, 27182}, {2974307442u, 54395}, {4119474794u, 108821},
        {3951152922u, 217674}};
    int i;
    for (i = 0; i < 17 && k; i++, k >>= 1)
        if (k & 1) r = ia_prob_mul(r, pow2k[i]);
#endif
    return r;
}
ia_status ia_prob_parse(const char *s, size_t n, ia_prob *out)
{
    ia__dec d;
    ia_prob m;
    if (!s || !out) return IA_ERR_ARG;
    if (!ia__dec_scan(s, n, &d) || d.neg) return IA_ERR_FORMAT;
    if (d.m) { /* the leading digit's place: within 10^-IA_PROB_MAX_EXP10 .. 10^IA_PROB_MAX_EXP10 */
        int64_t place = d.e;
        uint64_t q;
        for (q = d.m; q >= 10; q /= 10) place++;
        if (place > IA_PROB_MAX_EXP10 || place < -IA_PROB_MAX_EXP10) return IA_ERR_OVERFLOW;
    }
#ifdef INVANIM_FLOAT
    m = ia__prob_norm((double)d.m, 0);
#else
    m = ia__prob_norm(d.m, 0);
#endif
    *out = d.e >= 0 ? ia_prob_mul(m, ia__prob_pow10(d.e)) : ia_prob_div(m, ia__prob_pow10(-d.e));
    return IA_OK;
}

/* ---- grammar text ---- */
/* p (below 2^40) with 6 decimals. */
static void ia__sb_prob6(ia__sb *b, ia_prob p)
{
    ia_prob s = ia_prob_mul(p, ia__prob_pow10(6));
    uint64_t v = 0;
#ifdef INVANIM_FLOAT
    if (s.m) v = (uint64_t)(ldexp(s.m, s.e) + 0.5);
#else
    int64_t sh = (int64_t)s.e;
    if (s.m && sh > -33) v = sh >= 0 ? (uint64_t)s.m << (sh > 24 ? 24 : sh)
                                     : ((uint64_t)s.m + ((uint64_t)1 << (-sh - 1))) >> -sh;
#endif
    ia__sb_u64(b, v / 1000000u, 1);
    ia__sb_putc(b, '.');
    ia__sb_u64(b, v % 1000000u, 6);
}

#define IA__NONE16 0xFFFFu
#define IA__NONE32 0xFFFFFFFFu

static ia_status ia__pcfg_fail(ia_pcfg_error *err, int line, ia_status st, const char *m1,
                               const char *word, const char *m2)
{
    if (!err) return st;
    err->line = line;
    ia__errmsg(err->msg, sizeof err->msg, m1, word, word ? ia__strlen(word) : 0, 40, m2);
    return st;
}

const char *ia_pcfg_symbol_name(const ia_pcfg *g, int sym)
{
    if (!g || sym < 0 || sym >= g->nsym) return "";
    return g->names + g->name[sym];
}

static int ia__pcfg_find(const ia_pcfg *g, const char *w, size_t wl, int term)
{
    int i;
    for (i = 0; i < g->nsym; i++) {
        const char *nm = g->names + g->name[i];
        size_t j;
        if (g->is_term[i] != term) continue;
        for (j = 0; j < wl && nm[j] && nm[j] == w[j]; j++) {}
        if (j == wl && nm[wl] == 0) return i;
    }
    return -1;
}

int ia_pcfg_terminal(const ia_pcfg *g, const char *name, size_t n)
{
    if (!g || !name) return -1;
    return ia__pcfg_find(g, name, n, 1);
}

/* The symbol (w, wl, term), added when new; -1 when a capacity is full. */
static int ia__pcfg_intern(ia_pcfg *g, const char *w, size_t wl, int term)
{
    int i = ia__pcfg_find(g, w, wl, term);
    if (i >= 0) return i;
    if (g->nsym >= INVANIM_PCFG_MAX_SYMBOLS - 1) return -1; /* one left for the start rule */
    if ((size_t)g->name_bytes + wl + 1 > INVANIM_PCFG_NAME_BYTES) return -1;
    i = g->nsym++;
    g->name[i] = (uint16_t)g->name_bytes;
    memcpy(g->names + g->name_bytes, w, wl);
    g->names[g->name_bytes + wl] = 0;
    g->name_bytes += (int)wl + 1;
    g->is_term[i] = (uint8_t)term;
    if (term) g->nterm++;
    return i;
}

/* NLTK's nonterminal characters: [\w/][\w/^<>-]* (bytes past ASCII count
 * as letters, so UTF-8 names work). */
static int ia__pcfg_word_char(char c, int first)
{
    unsigned char u = (unsigned char)c;
    if ((u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z') || (u >= '0' && u <= '9') || u == '_' ||
        u == '/' || u >= 0x80)
        return 1;
    return !first && (u == '^' || u == '<' || u == '>' || u == '-');
}

/* Blanks, and a backslash that ends a line (the production goes on). */
static void ia__pcfg_skip(const char *t, size_t len, size_t *i, int *line)
{
    for (;;) {
        while (*i < len && ia__is_blank(t[*i])) (*i)++;
        if (*i < len && t[*i] == '\\') {
            size_t j = *i + 1;
            while (j < len && (t[j] == ' ' || t[j] == '\t' || t[j] == '\r')) j++;
            if (j >= len || t[j] == '\n') {
                *i = j < len ? j + 1 : j;
                (*line)++;
                continue;
            }
        }
        return;
    }
}

/* The exact sum of a nonterminal's probabilities as written (decimal
 * text), so the closures can take 1 - (the sum) without the cancellation
 * of subtracting rounded numbers: the value times 10^36 in base-10^9
 * limbs.  A probability with a digit below 10^-36 makes the sum inexact
 * (then the rounded probabilities' sum is used). */
#define IA__PSUM_LIMBS 5
typedef struct ia__psum {
    uint32_t limb[IA__PSUM_LIMBS];
    int inexact;
} ia__psum;

static void ia__psum_digit(ia__psum *s, int d, int32_t pos) /* += d * 10^pos */
{
    static const uint32_t p10[9] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000};
    int32_t at = pos + 36;
    uint64_t carry;
    int k;
    if (!d) return;
    if (at < 0 || at >= 9 * IA__PSUM_LIMBS) { s->inexact = 1; return; }
    k = (int)(at / 9);
    carry = (uint64_t)d * p10[at % 9];
    for (; k < IA__PSUM_LIMBS && carry; k++) {
        uint64_t v = (uint64_t)s->limb[k] + carry;
        s->limb[k] = (uint32_t)(v % 1000000000u);
        carry = v / 1000000000u;
    }
    if (carry) s->inexact = 1;
}

/* Add the decimal w (what ia_prob_parse accepted: digits, a point, an
 * exponent) exactly. */
static void ia__psum_add(ia__psum *s, const char *w, size_t wl)
{
    size_t i, dot = wl, end = wl;
    int32_t ex = 0, ipart = 0;
    int eneg = 0;
    for (i = 0; i < wl; i++) {
        if (w[i] == '.') dot = i;
        if (w[i] == 'e' || w[i] == 'E') { end = i; break; }
    }
    if (end < wl) {
        for (i = end + 1; i < wl; i++) {
            if (w[i] == '-') eneg = 1;
            else if (w[i] >= '0' && w[i] <= '9') { if (ex < 100000) ex = ex * 10 + (w[i] - '0'); }
        }
        if (eneg) ex = -ex;
    }
    if (dot > end) dot = end;
    for (i = 0; i < dot; i++) ipart += w[i] >= '0' && w[i] <= '9';
    /* the digit before the point (or the end) has place 10^0 */
    {
        int32_t place = ipart - 1;
        for (i = 0; i < end; i++) {
            if (w[i] < '0' || w[i] > '9') continue;
            ia__psum_digit(s, w[i] - '0', place + ex);
            place--;
        }
    }
}

/* 1 - sum, signed (neg set when the sum exceeds 1). */
static ia_prob ia__psum_deficit(const ia__psum *s, int *neg)
{
    uint32_t one[IA__PSUM_LIMBS], d[IA__PSUM_LIMBS];
    const uint32_t *a = one, *b = s->limb;
    int k, cmp = 0;
    int64_t borrow = 0;
    ia_prob v = ia__prob_zero(), base = ia_prob_from_ratio(1000000000u, 1);
    for (k = 0; k < IA__PSUM_LIMBS; k++) one[k] = k == 4 ? 1u : 0u; /* 10^36 */
    for (k = IA__PSUM_LIMBS - 1; k >= 0 && !cmp; k--) cmp = (one[k] > s->limb[k]) - (one[k] < s->limb[k]);
    *neg = cmp < 0;
    if (cmp < 0) { a = s->limb; b = one; }
    for (k = 0; k < IA__PSUM_LIMBS; k++) {
        int64_t x = (int64_t)a[k] - b[k] - borrow;
        borrow = x < 0;
        d[k] = (uint32_t)(x < 0 ? x + 1000000000 : x);
    }
    for (k = IA__PSUM_LIMBS - 1; k >= 0; k--) v = ia_prob_add(ia_prob_mul(v, base), ia_prob_from_ratio(d[k], 1));
    return ia_prob_div(v, ia__prob_pow10(36));
}

/* Read the productions of text into g->src (symbols interned); each
 * nonterminal's probabilities are also summed exactly into psum. */
static ia_status ia__pcfg_read(const char *t, size_t len, ia_pcfg *g, ia_pcfg_error *err, ia__psum *psum)
{
    size_t i = 0;
    int line = 1;
    while (i < len) {
        size_t w0;
        int lhs, pline;
        ia__pcfg_skip(t, len, &i, &line);
        if (i >= len) break;
        if (t[i] == '\n') { i++; line++; continue; }
        if (t[i] == '#') {
            while (i < len && t[i] != '\n') i++;
            continue;
        }
        pline = line;
        w0 = i;
        if (!ia__pcfg_word_char(t[i], 1))
            return ia__pcfg_fail(err, line, IA_ERR_FORMAT,
                                 "expected a nonterminal at the start of a production", 0, 0);
        while (i < len && ia__pcfg_word_char(t[i], 0)) {
            if (t[i] == '-' && i + 1 < len && t[i + 1] == '>') break;
            i++;
        }
        lhs = ia__pcfg_intern(g, t + w0, i - w0, 0);
        if (lhs < 0)
            return ia__pcfg_fail(err, line, IA_ERR_CAPACITY,
                                 "too many symbols (INVANIM_PCFG_MAX_SYMBOLS, INVANIM_PCFG_NAME_BYTES)",
                                 0, 0);
        ia__pcfg_skip(t, len, &i, &line);
        if (i + 1 >= len || t[i] != '-' || t[i + 1] != '>')
            return ia__pcfg_fail(err, line, IA_ERR_FORMAT, "expected '->' after ",
                                 g->names + g->name[lhs], 0);
        i += 2;
        for (;;) { /* one alternative a round */
            ia_pcfg_rule *r;
            int have_p = 0;
            if (g->nsrc >= INVANIM_PCFG_MAX_RULES)
                return ia__pcfg_fail(err, line, IA_ERR_CAPACITY, "too many rules (INVANIM_PCFG_MAX_RULES)",
                                     0, 0);
            r = &g->src[g->nsrc];
            r->lhs = (uint16_t)lhs;
            r->rhs = (uint16_t)g->nrhs;
            r->len = 0;
            r->src = (uint16_t)(pline > 65535 ? 65535 : pline);
            r->drop = 0;
            r->p = ia__prob_zero();
            r->v = ia__prob_zero();
            for (;;) {
                ia__pcfg_skip(t, len, &i, &line);
                if (i >= len || t[i] == '\n' || t[i] == '#' || t[i] == '|') break;
                if (t[i] == '[') {
                    size_t a = ++i;
                    ia_prob pr;
                    while (i < len && t[i] != ']' && t[i] != '\n') i++;
                    if (i >= len || t[i] != ']')
                        return ia__pcfg_fail(err, line, IA_ERR_FORMAT, "unterminated probability '['", 0, 0);
                    while (a < i && ia__is_blank(t[a])) a++;
                    {
                        size_t b = i;
                        while (b > a && ia__is_blank(t[b - 1])) b--;
                        if (have_p)
                            return ia__pcfg_fail(err, line, IA_ERR_FORMAT,
                                                 "two probabilities in one alternative", 0, 0);
                        ia_status ps = ia_prob_parse(t + a, b - a, &pr);
                        if (ps == IA_ERR_OVERFLOW)
                            return ia__pcfg_fail(err, line, IA_ERR_FORMAT,
                                                 "a probability below 1e-99999 (and not 0)", 0, 0);
                        if (ps != IA_OK)
                            return ia__pcfg_fail(err, line, IA_ERR_FORMAT,
                                                 "a probability that is not a number in [0, 1]", 0, 0);
                        if (ia_prob_cmp(pr, ia_prob_one()) > 0)
                            return ia__pcfg_fail(err, line, IA_ERR_FORMAT, "a probability above 1", 0, 0);
                    }
                    i++;
                    r->p = pr;
                    ia__psum_add(&psum[lhs], t + a, i - 1 - a);
                    have_p = 1;
                    continue;
                }
                if (have_p)
                    return ia__pcfg_fail(err, line, IA_ERR_FORMAT,
                                         "a symbol after the probability (missing '|'?)", 0, 0);
                if (g->nrhs >= INVANIM_PCFG_MAX_RHS)
                    return ia__pcfg_fail(err, line, IA_ERR_CAPACITY,
                                         "too many right-hand-side symbols (INVANIM_PCFG_MAX_RHS)", 0, 0);
                if (t[i] == '\'' || t[i] == '"') {
                    char q = t[i];
                    size_t a = ++i;
                    int s;
                    while (i < len && t[i] != q && t[i] != '\n' && t[i] != 0) i++;
                    if (i < len && t[i] == 0)
                        return ia__pcfg_fail(err, line, IA_ERR_FORMAT, "a NUL byte in a terminal", 0, 0);
                    if (i >= len || t[i] != q)
                        return ia__pcfg_fail(err, line, IA_ERR_FORMAT, "unterminated terminal (a quote is missing)",
                                             0, 0);
                    s = ia__pcfg_intern(g, t + a, i - a, 1);
                    i++;
                    if (s < 0)
                        return ia__pcfg_fail(err, line, IA_ERR_CAPACITY,
                                             "too many symbols (INVANIM_PCFG_MAX_SYMBOLS, INVANIM_PCFG_NAME_BYTES)",
                                             0, 0);
                    g->rhs[g->nrhs++] = (uint16_t)s;
                } else if (ia__pcfg_word_char(t[i], 1)) {
                    size_t a = i;
                    int s;
                    while (i < len && ia__pcfg_word_char(t[i], 0)) i++;
                    s = ia__pcfg_intern(g, t + a, i - a, 0);
                    if (s < 0)
                        return ia__pcfg_fail(err, line, IA_ERR_CAPACITY,
                                             "too many symbols (INVANIM_PCFG_MAX_SYMBOLS, INVANIM_PCFG_NAME_BYTES)",
                                             0, 0);
                    g->rhs[g->nrhs++] = (uint16_t)s;
                } else {
                    char cs[2];
                    cs[0] = t[i]; cs[1] = 0;
                    return ia__pcfg_fail(err, line, IA_ERR_FORMAT, "unexpected character ", cs, 0);
                }
                r->len++;
            }
            if (!have_p)
                return ia__pcfg_fail(err, line, IA_ERR_FORMAT, "an alternative without a probability [p]", 0,
                                     0);
            g->nsrc++;
            if (i < len && t[i] == '|') { i++; continue; }
            break;
        }
        if (i < len && t[i] == '#')
            while (i < len && t[i] != '\n') i++;
    }
    if (!g->nsrc) return ia__pcfg_fail(err, 0, IA_ERR_FORMAT, "no productions", 0, 0);
    return IA_OK;
}

/* ---- signed numbers for the closures' eliminations ---- */
typedef struct ia__sp { ia_prob v; int neg; } ia__sp;

/* ia__pcfg_read, and each symbol's written probabilities' shortfall from 1
 * (neg 2: the decimals did not sum exactly; the sum is taken later from
 * the rounded ones).  A frame of its own, so the exact sums are gone
 * before the closures need the stack. */
static ia_status ia__pcfg_read_sums(const char *text, size_t len, ia_pcfg *g, ia_pcfg_error *err, ia__sp *deficit)
{
    ia__psum psum[INVANIM_PCFG_MAX_SYMBOLS];
    ia_status st;
    int x;
    memset(psum, 0, sizeof psum);
    st = ia__pcfg_read(text, len, g, err, psum);
    for (x = 0; x < INVANIM_PCFG_MAX_SYMBOLS; x++) {
        int neg = 0;
        deficit[x].v = psum[x].inexact ? ia__prob_zero() : ia__psum_deficit(&psum[x], &neg);
        deficit[x].neg = psum[x].inexact ? 2 : neg;
    }
    return st;
}
static ia__sp ia__sp_make(ia_prob v, int neg) { ia__sp s; s.v = v; s.neg = v.m ? neg : 0; return s; }
static ia__sp ia__sp_add(ia__sp a, ia__sp b)
{
    if (a.neg == b.neg) return ia__sp_make(ia_prob_add(a.v, b.v), a.neg);
    if (ia_prob_cmp(a.v, b.v) >= 0) return ia__sp_make(ia_prob_sub(a.v, b.v), a.neg);
    return ia__sp_make(ia_prob_sub(b.v, a.v), b.neg);
}
static ia__sp ia__sp_mul(ia__sp a, ia__sp b) { return ia__sp_make(ia_prob_mul(a.v, b.v), a.neg ^ b.neg); }
static ia__sp ia__sp_div(ia__sp a, ia__sp b) { return ia__sp_make(ia_prob_div(a.v, b.v), a.neg ^ b.neg); }

/* ---- the matrices of a grammar, one dense row at a time ----
 * kind 0: M, the expected children (source rules; the properness test);
 * kind 1: P_L, left corners (compiled rules); kind 2: P_U^T, the unit
 * relation transposed (row Y: every X with a unit rule X -> Y). */
static void ia__pcfg_row(const ia_pcfg *g, int kind, int x, ia_prob *row)
{
    int i, k;
    for (i = 0; i < g->nsym; i++) row[i] = ia__prob_zero();
    if (kind == 0) {
        for (i = 0; i < g->nsrc; i++) {
            const ia_pcfg_rule *r = &g->src[i];
            if (r->lhs != x || !r->p.m) continue;
            for (k = 0; k < r->len; k++) {
                int y = g->rhs[r->rhs + k];
                if (!g->is_term[y]) row[y] = ia_prob_add(row[y], r->p);
            }
        }
    } else if (kind == 1) {
        for (i = g->rules_of[x]; i < g->rules_of[x + 1]; i++) {
            const ia_pcfg_rule *r = &g->rule[i];
            int y = g->rhs[r->rhs];
            if (!g->is_term[y]) row[y] = ia_prob_add(row[y], r->p);
        }
    } else {
        for (i = 1; i < g->nrule; i++) {
            const ia_pcfg_rule *r = &g->rule[i];
            if (r->len == 1 && g->rhs[r->rhs] == x && !g->is_term[x]) row[r->lhs] = ia_prob_add(row[r->lhs], r->p);
        }
    }
}

#ifndef INVANIM_PCFG_MAX_SCC
#define INVANIM_PCFG_MAX_SCC 16  /* most nonterminals in one recursive group */
#endif
#define IA__REACH_WORDS ((INVANIM_PCFG_MAX_SYMBOLS + 31) / 32)

/* What leaves row i of a recursive group's block of P (kind 1: the left
 * corner relation, kind 2: the unit relation, of the compiled rules): the
 * rules of mem[i] whose left corner (unit child) is not in the group, plus
 * deficit[mem[i]] (what its rules fall short of 1 by), summed without a
 * subtraction (the closure's pivots, below). */
static ia__sp ia__pcfg_escape(const ia_pcfg *g, int kind, const int *mem, int m, int i, const ia__sp *deficit)
{
    int x = mem[i], k, e;
    ia_prob out = ia__prob_zero();
    for (k = g->rules_of[x]; k < g->rules_of[x + 1]; k++) {
        const ia_pcfg_rule *r = &g->rule[k];
        int f = g->rhs[r->rhs], in = 0;
        if (!g->is_term[f] && (kind == 1 || r->len == 1))
            for (e = 0; e < m && !in; e++) in = mem[e] == f;
        if (!in) out = ia_prob_add(out, r->p);
    }
    return ia__sp_add(ia__sp_make(out, 0), deficit[x]);
}

/* The closure (I - A)^-1 of a kind's matrix A over the nonterminals, by
 * strongly connected groups: each group's block inverted by Gauss-Jordan
 * (an M-matrix needs no pivoting; a pivot that is not positive means the
 * spectral radius is 1 or more), the rows combined with those of the
 * groups it reaches, which are done first.  With emit, the non-zero
 * entries go to g->closure as rows; without, only the test runs.  On an
 * improper matrix *bad is the nonterminal whose pivot failed. */
static ia_status ia__pcfg_closure(ia_pcfg *g, int kind, int emit, const ia__sp *deficit, int *bad)
{
    uint32_t reach[INVANIM_PCFG_MAX_SYMBOLS][IA__REACH_WORDS];
    uint16_t order[INVANIM_PCFG_MAX_SYMBOLS], cnt[INVANIM_PCFG_MAX_SYMBOLS];
    uint8_t done[INVANIM_PCFG_MAX_SYMBOLS];
    ia_prob row[INVANIM_PCFG_MAX_SYMBOLS], acc[INVANIM_PCFG_MAX_SYMBOLS];
    ia__sp a[INVANIM_PCFG_MAX_SCC][INVANIM_PCFG_MAX_SCC], esc[INVANIM_PCFG_MAX_SCC];
    int mem[INVANIM_PCFG_MAX_SCC];
    int n = g->nsym, i, j, k, oi, nn = 0;
    uint16_t *lo = kind == 1 ? g->lc_lo : g->unit_lo, *hi = kind == 1 ? g->lc_hi : g->unit_hi;
    memset(reach, 0, sizeof reach);
    for (i = 0; i < n; i++) {
        if (g->is_term[i]) continue;
        ia__pcfg_row(g, kind, i, row);
        for (j = 0; j < n; j++)
            if (row[j].m) reach[i][j >> 5] |= 1u << (j & 31);
    }
    for (k = 0; k < n; k++) /* Warshall: reach becomes the transitive closure */
        for (i = 0; i < n; i++)
            if (reach[i][k >> 5] >> (k & 31) & 1)
                for (j = 0; j < IA__REACH_WORDS; j++) reach[i][j] |= reach[k][j];
    for (i = 0; i < n; i++) {
        int c = 0;
        done[i] = 0;
        if (g->is_term[i]) continue;
        for (j = 0; j < n; j++) c += reach[i][j >> 5] >> (j & 31) & 1;
        c += !(reach[i][i >> 5] >> (i & 31) & 1); /* |reach(i) + {i}|: strictly more than what it reaches */
        cnt[i] = (uint16_t)c;
        order[nn++] = (uint16_t)i;
    }
    for (i = 1; i < nn; i++) { /* fewest reached first: a group after every group it reaches */
        uint16_t t = order[i];
        for (j = i; j > 0 && cnt[order[j - 1]] > cnt[t]; j--) order[j] = order[j - 1];
        order[j] = t;
    }
    for (oi = 0; oi < nn; oi++) {
        int x = order[oi], m = 0, xi;
        if (done[x]) continue;
        for (j = 0; j < n; j++) {
            if (g->is_term[j]) continue;
            if (j == x || ((reach[x][j >> 5] >> (j & 31) & 1) && (reach[j][x >> 5] >> (x & 31) & 1))) {
                if (m >= INVANIM_PCFG_MAX_SCC) { *bad = x; return IA_ERR_CAPACITY; }
                mem[m++] = j;
            }
        }
        for (i = 0; i < m; i++) {
            ia__pcfg_row(g, kind, mem[i], row);
            for (j = 0; j < m; j++) { /* kind 2: P_U itself, transposed back below */
                ia__sp e = ia__sp_add(ia__sp_make(i == j ? ia_prob_one() : ia__prob_zero(), 0), ia__sp_make(row[mem[j]], 1));
                if (kind == 2) a[j][i] = e; else a[i][j] = e;
            }
            if (kind != 0) esc[i] = ia__pcfg_escape(g, kind, mem, m, i, deficit);
        }
        for (k = 0; k < m; k++) { /* in-place Gauss-Jordan inverse */
            ia__sp piv = a[k][k], f;
            if (kind != 0) {
                /* Grassmann-Taksar-Heyman: the pivot 1 - A'_kk as what
                 * leaves the row, summed (A' the reduced matrix: its row k
                 * right of k is still a[k][j], j > k, each <= 0) */
                piv = esc[k];
                for (j = k + 1; j < m; j++) piv = ia__sp_add(piv, ia__sp_make(a[k][j].v, 0));
            }
            if (piv.neg || ia_prob_cmp(piv.v, ia_prob_from_ratio(1, 1u << 24)) < 0) { *bad = mem[k]; return IA_ERR_FORMAT; }
            if (kind != 0) /* the rows below: what left through k leaves them too */
                for (i = k + 1; i < m; i++)
                    if (a[i][k].v.m) esc[i] = ia__sp_add(esc[i], ia__sp_mul(ia__sp_make(ia_prob_div(a[i][k].v, piv.v), 0), esc[k]));
            a[k][k] = ia__sp_make(ia_prob_one(), 0);
            for (j = 0; j < m; j++) a[k][j] = ia__sp_div(a[k][j], piv);
            for (i = 0; i < m; i++) {
                if (i == k || !a[i][k].v.m) continue;
                f = a[i][k];
                f.neg ^= 1;
                a[i][k] = ia__sp_make(ia__prob_zero(), 0);
                for (j = 0; j < m; j++) a[i][j] = ia__sp_add(a[i][j], ia__sp_mul(f, a[k][j]));
            }
        }
        if (kind == 2) /* the inverse of I - P_U^T: the transpose */
            for (i = 0; i < m; i++)
                for (j = i + 1; j < m; j++) { ia__sp t = a[i][j]; a[i][j] = a[j][i]; a[j][i] = t; }
        for (i = 0; i < m; i++) done[mem[i]] = 1;
        if (!emit) continue;
        for (xi = 0; xi < m; xi++) {
            int zi;
            for (j = 0; j < n; j++) acc[j] = ia__prob_zero();
            for (zi = 0; zi < m; zi++) {
                ia_prob c = a[xi][zi].neg ? ia__prob_zero() : a[xi][zi].v;
                int z = mem[zi], w;
                if (!c.m) continue;
                acc[z] = ia_prob_add(acc[z], c);
                ia__pcfg_row(g, kind, z, row);
                for (w = 0; w < n; w++) {
                    int e, inside = 0;
                    ia_prob cw;
                    if (!row[w].m) continue;
                    for (e = 0; e < m; e++) inside |= mem[e] == w;
                    if (inside) continue;
                    cw = ia_prob_mul(c, row[w]);
                    for (e = lo[w]; e < hi[w]; e++)
                        acc[g->closure[e].col] = ia_prob_add(acc[g->closure[e].col],
                                                             ia_prob_mul(cw, g->closure[e].p));
                }
            }
            lo[mem[xi]] = (uint16_t)g->nclosure;
            for (j = 0; j < n; j++) {
                ia_pcfg_closure *ce;
                if (!acc[j].m) continue;
                if (g->nclosure >= INVANIM_PCFG_MAX_CLOSURE) { *bad = mem[xi]; return IA_ERR_CAPACITY; }
                ce = &g->closure[g->nclosure++];
                ce->row = (uint16_t)mem[xi];
                ce->col = (uint16_t)j;
                ce->kind = (uint16_t)(kind == 1 ? 0 : 1);
                ce->first = IA__NONE16;
                ce->p = acc[j];
                ce->v = ia__prob_zero();
            }
            hi[mem[xi]] = (uint16_t)g->nclosure;
        }
    }
    return IA_OK;
}

/* Best unit chains (Viterbi): for each completed Y and each X with
 * R_U(X, Y) > 0, the largest product of unit-rule weights from X down to
 * Y and the chain's first rule.  Weights are at most 1, so cycles never
 * help and Bellman-Ford rounds end. */
static void ia__pcfg_unit_viterbi(ia_pcfg *g)
{
    ia_prob best[INVANIM_PCFG_MAX_SYMBOLS];
    uint16_t first[INVANIM_PCFG_MAX_SYMBOLS];
    int y, i, e, round, changed;
    for (y = 0; y < g->nsym; y++) {
        if (g->is_term[y] || g->unit_lo[y] == g->unit_hi[y]) continue;
        for (i = 0; i < g->nsym; i++) { best[i] = ia__prob_zero(); first[i] = IA__NONE16; }
        best[y] = ia_prob_one();
        for (round = 0, changed = 1; changed && round <= g->nsym; round++) {
            changed = 0;
            for (i = 1; i < g->nrule; i++) {
                const ia_pcfg_rule *r = &g->rule[i];
                int w = g->rhs[r->rhs];
                ia_prob c;
                if (r->len != 1 || g->is_term[w] || !best[w].m) continue;
                c = ia_prob_mul(r->v, best[w]);
                if (ia_prob_cmp(c, best[r->lhs]) > 0) {
                    best[r->lhs] = c;
                    first[r->lhs] = (uint16_t)i;
                    changed = 1;
                }
            }
        }
        for (e = g->unit_lo[y]; e < g->unit_hi[y]; e++) {
            g->closure[e].v = best[g->closure[e].col];
            g->closure[e].first = first[g->closure[e].col];
        }
    }
}

/* Null probabilities e_X = P(X =>* empty) (the least fixed point, by
 * Gauss-Seidel rounds from 0) and the best empty derivation of each. */
static void ia__pcfg_nulls(ia_pcfg *g)
{
    int round, i, k, changed;
    ia_prob tiny = ia_prob_from_ratio(1, 1u << 31);
    for (i = 0; i < g->nsym; i++) {
        g->null_p[i] = ia__prob_zero();
        g->null_v[i] = ia__prob_zero();
        g->null_rule[i] = -1;
    }
    tiny = ia_prob_mul(tiny, ia_prob_from_ratio(1, 1u << 12)); /* 2^-43 */
    for (round = 0, changed = 1; changed && round < 100000; round++) {
        ia_prob sum[INVANIM_PCFG_MAX_SYMBOLS];
        changed = 0;
        for (i = 0; i < g->nsym; i++) sum[i] = ia__prob_zero();
        for (i = 0; i < g->nsrc; i++) {
            const ia_pcfg_rule *r = &g->src[i];
            ia_prob pr = r->p;
            for (k = 0; k < r->len && pr.m; k++) {
                int y = g->rhs[r->rhs + k];
                pr = g->is_term[y] ? ia__prob_zero() : ia_prob_mul(pr, g->null_p[y]);
            }
            sum[r->lhs] = ia_prob_add(sum[r->lhs], pr);
        }
        for (i = 0; i < g->nsym; i++) {
            ia_prob d = ia_prob_sub(sum[i], g->null_p[i]);
            if (ia_prob_cmp(d, ia_prob_mul(sum[i], tiny)) > 0) changed = 1;
            if (ia_prob_cmp(sum[i], g->null_p[i]) > 0) g->null_p[i] = sum[i];
        }
    }
    for (round = 0, changed = 1; changed && round <= g->nsym; round++) {
        changed = 0;
        for (i = 0; i < g->nsrc; i++) {
            const ia_pcfg_rule *r = &g->src[i];
            ia_prob pr = r->p;
            for (k = 0; k < r->len && pr.m; k++) {
                int y = g->rhs[r->rhs + k];
                pr = g->is_term[y] ? ia__prob_zero() : ia_prob_mul(pr, g->null_v[y]);
            }
            if (ia_prob_cmp(pr, g->null_v[r->lhs]) > 0) {
                g->null_v[r->lhs] = pr;
                g->null_rule[r->lhs] = (int16_t)i;
                changed = 1;
            }
        }
    }
}

/* Rule variants without the empty constituents. */
static ia_status ia__pcfg_compile(ia_pcfg *g, ia_pcfg_error *err)
{
    int x, i, k;
    ia_prob one = ia_prob_one();
    int start2 = g->nsym;
    ia_pcfg_rule *r0;
    /* the start rule start' -> S, its own symbol */
    g->name[start2] = (uint16_t)g->name_bytes; /* room kept by intern */
    if ((size_t)g->name_bytes + 8 > INVANIM_PCFG_NAME_BYTES)
        return ia__pcfg_fail(err, 0, IA_ERR_CAPACITY, "too many symbol names (INVANIM_PCFG_NAME_BYTES)", 0, 0);
    memcpy(g->names + g->name_bytes, "<start>", 8);
    g->name_bytes += 8;
    g->is_term[start2] = 0;
    g->null_p[start2] = ia__prob_zero();
    g->null_v[start2] = ia__prob_zero();
    g->null_rule[start2] = -1;
    g->nsym++;
    if (g->nrhs >= INVANIM_PCFG_MAX_RHS)
        return ia__pcfg_fail(err, 0, IA_ERR_CAPACITY, "too many right-hand-side symbols (INVANIM_PCFG_MAX_RHS)", 0, 0);
    r0 = &g->rule[0];
    r0->lhs = (uint16_t)start2;
    r0->rhs = (uint16_t)g->nrhs;
    g->rhs[g->nrhs++] = (uint16_t)g->start;
    r0->len = 1;
    r0->src = IA__NONE16;
    r0->drop = 0;
    r0->p = ia_prob_sub(one, g->null_p[g->start]);
    r0->v = one;
    g->nrule = 1;
    for (x = 0; x <= g->nsym; x++) g->rules_of[x] = 1;
    for (x = 0; x < start2; x++) {
        ia_prob notnull = ia_prob_sub(one, g->null_p[x]);
        g->rules_of[x] = (uint16_t)g->nrule;
        if (g->is_term[x] || !notnull.m) { g->rules_of[x + 1] = (uint16_t)g->nrule; continue; }
        for (i = 0; i < g->nsrc; i++) {
            const ia_pcfg_rule *s = &g->src[i];
            int pos[16], np = 0;
            uint32_t mask, nmask;
            if (s->lhs != x || !s->p.m) continue;
            for (k = 0; k < s->len; k++) {
                int y = g->rhs[s->rhs + k];
                if (g->is_term[y] || !g->null_p[y].m) continue;
                if (np >= 16 || k >= 32)
                    return ia__pcfg_fail(err, s->src, IA_ERR_CAPACITY,
                                         "a rule with more than 16 symbols that can be empty (or one past position 32)",
                                         0, 0);
                pos[np++] = k;
            }
            nmask = 1u << np;
            for (mask = 0; mask < nmask; mask++) {
                ia_prob ps = ia_prob_div(s->p, notnull), pv = s->p;
                uint32_t drop = 0;
                int kept = s->len, j, ok = 1;
                ia_pcfg_rule *r;
                for (j = 0; j < np; j++) {
                    int y = g->rhs[s->rhs + pos[j]];
                    if (mask >> j & 1) {
                        drop |= 1u << pos[j];
                        kept--;
                        ps = ia_prob_mul(ps, g->null_p[y]);
                        pv = ia_prob_mul(pv, g->null_v[y]);
                    } else {
                        ia_prob nn = ia_prob_sub(one, g->null_p[y]);
                        if (!nn.m) ok = 0;
                        ps = ia_prob_mul(ps, nn);
                    }
                }
                if (!kept || !ok || !ps.m) continue;
                if (g->nrule >= INVANIM_PCFG_MAX_RULES)
                    return ia__pcfg_fail(err, s->src, IA_ERR_CAPACITY,
                                         "too many rules once empty constituents are compiled away (INVANIM_PCFG_MAX_RULES)",
                                         0, 0);
                if (g->nrhs + kept > INVANIM_PCFG_MAX_RHS)
                    return ia__pcfg_fail(err, s->src, IA_ERR_CAPACITY,
                                         "too many right-hand-side symbols (INVANIM_PCFG_MAX_RHS)", 0, 0);
                r = &g->rule[g->nrule++];
                r->lhs = (uint16_t)x;
                r->rhs = (uint16_t)g->nrhs;
                r->len = (uint16_t)kept;
                r->src = (uint16_t)i;
                r->drop = drop;
                r->p = ps;
                r->v = pv;
                for (k = 0; k < s->len; k++)
                    if (!(k < 32 && (drop >> k & 1))) g->rhs[g->nrhs++] = g->rhs[s->rhs + k];
            }
        }
        g->rules_of[x + 1] = (uint16_t)g->nrule;
    }
    /* <start> keeps an empty range: its one rule, rule 0, is only ever the
     * parser's first item, and nothing waits on <start> */
    g->rules_of[start2] = g->rules_of[start2 + 1] = (uint16_t)g->nrule;
    return IA_OK;
}

ia_status ia_pcfg_parse(const char *text, size_t len, ia_pcfg *g, ia_pcfg_error *err)
{
    ia_status st;
    int i, k, x, bad = -1, changed;
    uint8_t seen[INVANIM_PCFG_MAX_SYMBOLS], prod[INVANIM_PCFG_MAX_SYMBOLS];
    int first_line[INVANIM_PCFG_MAX_SYMBOLS];
    ia_prob sum[INVANIM_PCFG_MAX_SYMBOLS];
    ia__sp deficit[INVANIM_PCFG_MAX_SYMBOLS];
    if (err) { err->line = 0; err->msg[0] = 0; err->warn_line = 0; err->warn[0] = 0; }
    if (!g || (!text && len)) return IA_ERR_ARG;
    memset(g, 0, sizeof *g);
    st = ia__pcfg_read_sums(text, len, g, err, deficit);
    if (st != IA_OK) return st;
    g->start = g->src[0].lhs;
    for (i = 0; i < g->nsym; i++) { first_line[i] = 0; sum[i] = ia__prob_zero(); }
    for (i = g->nsrc - 1; i >= 0; i--) {
        first_line[g->src[i].lhs] = g->src[i].src;
        sum[g->src[i].lhs] = ia_prob_add(sum[g->src[i].lhs], g->src[i].p);
    }
    memset(seen, 0, sizeof seen); /* reachability from the start symbol */
    seen[g->start] = 1;
    for (changed = 1; changed;) {
        changed = 0;
        for (i = 0; i < g->nsrc; i++) {
            if (!seen[g->src[i].lhs]) continue;
            for (k = 0; k < g->src[i].len; k++) {
                int y = g->rhs[g->src[i].rhs + k];
                if (!seen[y]) { seen[y] = 1; changed = 1; }
            }
        }
    }
    for (i = 0; i < g->nsrc; i++) /* undefined nonterminals, in file order */
        for (k = 0; k < g->src[i].len && seen[g->src[i].lhs]; k++) {
            int y = g->rhs[g->src[i].rhs + k];
            if (!g->is_term[y] && !first_line[y])
                return ia__pcfg_fail(err, g->src[i].src, IA_ERR_FORMAT, "undefined nonterminal ",
                                     g->names + g->name[y], " (no rule has it on the left)");
        }
    for (x = 0; x < g->nsym; x++) {
        ia__sb b;
        char msg[40];
        ia_prob lo = ia_prob_from_ratio(999, 1000), hi = ia_prob_from_ratio(1001, 1000);
        if (g->is_term[x] || !first_line[x] || (ia_prob_cmp(sum[x], lo) >= 0 && ia_prob_cmp(sum[x], hi) <= 0))
            continue; /* (no rules at all: undefined, an error where reachable) */
        b.buf = msg; b.cap = sizeof msg; b.n = 0;
        ia__sb_puts(&b, " sum to ");
        ia__sb_prob6(&b, sum[x]);
        ia__sb_puts(&b, ", not 1 within 1e-3");
        ia__sb_end(&b);
        return ia__pcfg_fail(err, first_line[x], IA_ERR_FORMAT, "the probabilities of ", g->names + g->name[x],
                             msg);
    }
    /* Unreachable nonterminals (NLTK reads them): a warning naming the
     * first one's line; their rules are dropped (probability 0), so they
     * take no part in any later check or in parsing. */
    {
        int nun = 0, first = -1;
        for (x = 0; x < g->nsym; x++)
            if (!g->is_term[x] && !seen[x] && first_line[x]) { /* (one without rules: undefined) */
                if (first < 0 || first_line[x] < first_line[first]) first = x;
                nun++;
            }
        for (i = 0; i < g->nsrc; i++)
            if (!seen[g->src[i].lhs]) g->src[i].p = ia__prob_zero();
        if (first >= 0 && err) {
            ia__sb b;
            char msg[96];
            b.buf = msg; b.cap = sizeof msg; b.n = 0;
            ia__sb_puts(&b, " is unreachable from the start symbol");
            if (nun > 1) {
                ia__sb_puts(&b, " (and ");
                ia__sb_int(&b, nun - 1);
                ia__sb_puts(&b, " more)");
            }
            ia__sb_puts(&b, "; its rules are ignored");
            ia__sb_end(&b);
            err->warn_line = first_line[first];
            ia__errmsg(err->warn, sizeof err->warn, "nonterminal ", g->names + g->name[first],
                       ia__strlen(g->names + g->name[first]), 40, msg);
        }
    }
    memset(prod, 0, sizeof prod); /* productive: derives some string of terminals */
    for (x = 0; x < g->nsym; x++) prod[x] = g->is_term[x] || !seen[x];
    for (changed = 1; changed;) {
        changed = 0;
        for (i = 0; i < g->nsrc; i++) {
            int ok = g->src[i].p.m != 0;
            if (prod[g->src[i].lhs]) continue;
            for (k = 0; k < g->src[i].len && ok; k++) ok = prod[g->rhs[g->src[i].rhs + k]];
            if (ok) { prod[g->src[i].lhs] = 1; changed = 1; }
        }
    }
    for (x = 0; x < g->nsym; x++)
        if (!prod[x])
            return ia__pcfg_fail(err, first_line[x], IA_ERR_FORMAT, "nonterminal ", g->names + g->name[x],
                                 " is unproductive (derives no string of terminals)");
    st = ia__pcfg_closure(g, 0, 0, NULL, &bad);
    if (st == IA_ERR_CAPACITY)
        return ia__pcfg_fail(err, first_line[bad], st, "a recursive group of nonterminals larger than INVANIM_PCFG_MAX_SCC, at ",
                             g->names + g->name[bad], 0);
    if (st != IA_OK)
        return ia__pcfg_fail(err, first_line[bad], IA_ERR_FORMAT, "improper grammar: the expected number of children of ",
                             g->names + g->name[bad],
                             "'s recursion has spectral radius >= 1 (mass leaks to infinite derivations)");
    ia__pcfg_nulls(g);
    g->empty = g->null_p[g->start];
    st = ia__pcfg_compile(g, err);
    if (st != IA_OK) return st;
    /* What each nonterminal's compiled rules fall short of 1 by: the
     * written probabilities' shortfall (exact when the decimals allow),
     * over P(not empty); all of it for a nonterminal without rules. */
    for (x = 0; x < g->nsym; x++) {
        if (g->is_term[x]) { deficit[x] = ia__sp_make(ia__prob_zero(), 0); continue; }
        if (g->rules_of[x] == g->rules_of[x + 1]) { deficit[x] = ia__sp_make(ia_prob_one(), 0); continue; }
        if (deficit[x].neg == 2) { /* inexact decimals: from the rounded sum */
            ia_prob one = ia_prob_one();
            int neg = ia_prob_cmp(sum[x], one) > 0;
            deficit[x] = ia__sp_make(neg ? ia_prob_sub(sum[x], one) : ia_prob_sub(one, sum[x]), neg);
        }
        deficit[x] = ia__sp_make(ia_prob_div(deficit[x].v, ia_prob_sub(ia_prob_one(), g->null_p[x])), deficit[x].neg);
    }
    st = ia__pcfg_closure(g, 1, 1, deficit, &bad);
    if (st == IA_OK) st = ia__pcfg_closure(g, 2, 1, deficit, &bad);
    if (st != IA_OK)
        return ia__pcfg_fail(err, bad >= 0 && bad < g->nsym - 1 ? first_line[bad] : 0, st,
                             st == IA_ERR_CAPACITY ? "the closures exceed INVANIM_PCFG_MAX_CLOSURE or INVANIM_PCFG_MAX_SCC at "
                                                   : "the left-corner or unit closure is singular at ",
                             g->names + g->name[bad], 0);
    ia__pcfg_unit_viterbi(g);
    return IA_OK;
}

/* ---- Earley-Stolcke ---- */
/* Where each segment's items end.  Dense: set_end[-k] for every segment k.
 * Compact (online): (segment, end) pairs for the non-empty sets only,
 * segment at set_end[-2i], end at set_end[-2i - 1], in increasing segment
 * order; a set without a pair is empty. */
static int ia__e_pair(const ia_earley *p, int k) /* the last pair of segment <= k, or -1 */
{
    int lo = 0, hi = (int)p->nsets - 1, at = -1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if ((int)p->set_end[-2 * mid] <= k) { at = mid; lo = mid + 1; } else hi = mid - 1;
    }
    return at;
}
static uint32_t ia__e_hi(const ia_earley *p, int k)
{
    int i;
    if (!p->compact) return p->set_end[-k];
    i = ia__e_pair(p, k);
    return i < 0 ? 0 : p->set_end[-2 * i - 1];
}
static uint32_t ia__e_lo(const ia_earley *p, int k) { return k ? ia__e_hi(p, k - 1) : 0; }

/* Bytes of the set index when the newest set is k (while a step builds set
 * k = p->k + 1, its entry is claimed beyond the stored ones). */
static size_t ia__e_index_bytes(const ia_earley *p, int k)
{
    if (!p->compact) return (size_t)(k + 1) * sizeof(uint32_t);
    return (size_t)(p->nsets + (k > p->k ? 1 : 0)) * 2 * sizeof(uint32_t);
}

static int ia__e_fits(const ia_earley *p, uint32_t nitem, int k)
{
    return (size_t)nitem * sizeof(ia_earley_item) + ia__e_index_bytes(p, k) <= p->cap_bytes;
}

/* Claim (or move) the newest set's end while a step builds it. */
static void ia__e_claim(ia_earley *p, int k, uint32_t end)
{
    if (!p->compact) {
        p->set_end[-k] = end;
    } else {
        p->set_end[-2 * (int)p->nsets] = (uint32_t)k;
        p->set_end[-2 * (int)p->nsets - 1] = end;
    }
}

static int ia__e_next(const ia_pcfg *g, const ia_earley_item *it)
{
    const ia_pcfg_rule *r = &g->rule[it->rule];
    return it->dot < r->len ? g->rhs[r->rhs + it->dot] : -1;
}

/* Predict: every nonterminal Z waited on in the set [lo, hi) with the sum
 * of forward probabilities A[Z]; each Y with R_L(Z, Y) > 0 gets B[Y] +=
 * A[Z] R_L(Z, Y); each rule Y -> v a new item with alpha = B[Y] P(rule). */
static int ia__e_predict(ia_earley *p, uint32_t lo, uint32_t *hi, int k)
{
    const ia_pcfg *g = p->g;
    ia_prob a[INVANIM_PCFG_MAX_SYMBOLS], b[INVANIM_PCFG_MAX_SYMBOLS];
    uint8_t wa[INVANIM_PCFG_MAX_SYMBOLS];
    uint16_t list[INVANIM_PCFG_MAX_SYMBOLS];
    int nl = 0, i, y;
    uint32_t j, n = *hi;
    memset(wa, 0, (size_t)g->nsym);
    for (j = lo; j < n; j++) {
        int z = ia__e_next(g, &p->item[j]);
        if (z < 0 || g->is_term[z]) continue;
        if (!wa[z]) { wa[z] = 1; a[z] = ia__prob_zero(); list[nl++] = (uint16_t)z; }
        a[z] = ia_prob_add(a[z], p->item[j].alpha);
    }
    if (!nl) return 1;
    for (i = 0; i < g->nsym; i++) b[i] = ia__prob_zero();
    for (i = 0; i < nl; i++) {
        int z = list[i], e;
        for (e = g->lc_lo[z]; e < g->lc_hi[z]; e++)
            b[g->closure[e].col] = ia_prob_add(b[g->closure[e].col], ia_prob_mul(a[z], g->closure[e].p));
    }
    for (y = 0; y < g->nsym; y++) {
        int r;
        if (!b[y].m) continue;
        for (r = g->rules_of[y]; r < g->rules_of[y + 1]; r++) {
            ia_earley_item *it;
            if (!ia__e_fits(p, n + 1, k)) return 0;
            it = &p->item[n++];
            it->rule = (uint16_t)r;
            it->dot = 0;
            it->origin = (uint32_t)k;
            it->alpha = ia_prob_mul(b[y], g->rule[r].p);
            it->gamma = g->rule[r].p;
            it->vit = g->rule[r].v;
            it->bp_prev = IA__NONE32;
            it->bp_child = IA__NONE32;
        }
    }
    *hi = n;
    return 1;
}

size_t ia_earley_chart_bytes(const ia_earley *p)
{
    return p ? (size_t)p->nitem * sizeof(ia_earley_item) + ia__e_index_bytes(p, p->k) : 0;
}

static void ia__e_peak(ia_earley *p)
{
    size_t b = ia_earley_chart_bytes(p);
    if (b > p->peak_bytes) p->peak_bytes = b;
}

static ia_status ia__earley_init(ia_earley *p, const ia_pcfg *g, void *work, size_t bytes, int compact);
ia_status ia_earley_init_online(ia_earley *p, const ia_pcfg *g, void *work, size_t bytes)
{
    return ia__earley_init(p, g, work, bytes, 1);
}
ia_status ia_earley_init(ia_earley *p, const ia_pcfg *g, void *work, size_t bytes)
{
    return ia__earley_init(p, g, work, bytes, 0);
}

static ia_status ia__earley_init(ia_earley *p, const ia_pcfg *g, void *work, size_t bytes, int compact)
{
    uintptr_t a, e;
    uint32_t hi = 1;
    ia_earley_item *it;
    if (!p || !g || !work || g->nrule < 1) return IA_ERR_ARG;
    memset(p, 0, sizeof *p);
    a = ((uintptr_t)work + 7u) & ~(uintptr_t)7u;
    e = ((uintptr_t)work + bytes) & ~(uintptr_t)3u;
    if (e < a + sizeof(ia_earley_item) + 2 * sizeof(uint32_t)) return IA_ERR_NOMEM;
    p->g = g;
    p->item = (ia_earley_item *)a;
    p->set_end = (uint32_t *)e - 1;
    p->cap_bytes = (size_t)(e - a);
    p->k = 0;
    p->compact = compact;
    p->nsets = 0;
    it = &p->item[0];
    it->rule = 0;
    it->dot = 0;
    it->origin = 0;
    /* <start> -> . S, weighted by the probability of a non-empty sentence */
    it->alpha = g->rule[0].p;
    it->gamma = g->rule[0].p;
    it->vit = g->rule[0].v;
    it->bp_prev = IA__NONE32;
    it->bp_child = IA__NONE32;
    p->k = -1; /* set 0 is being built: its index entry is claimed */
    if (!ia__e_predict(p, 0, &hi, 0)) return IA_ERR_NOMEM;
    p->k = 0;
    p->nitem = hi;
    ia__e_claim(p, 0, hi);
    p->nsets = compact ? 1 : 0;
    p->prefix = ia_prob_one();
    p->inside = g->empty;
    p->viterbi = g->null_v[g->start];
    p->best = IA__NONE32;
    ia__e_peak(p);
    return IA_OK;
}

/* The item (rule, dot, origin) in [lo, n), or n. */
static uint32_t ia__e_find(const ia_earley *p, uint32_t lo, uint32_t n, uint16_t rule, uint16_t dot,
                           uint32_t origin)
{
    uint32_t j;
    for (j = lo; j < n; j++) {
        const ia_earley_item *it = &p->item[j];
        if (it->rule == rule && it->dot == dot && it->origin == origin) return j;
    }
    return n;
}

static int ia__e_is_unit(const ia_pcfg *g, const ia_earley_item *it)
{
    const ia_pcfg_rule *r = &g->rule[it->rule];
    return r->len == 1 && !g->is_term[g->rhs[r->rhs]];
}

ia_status ia_earley_step(ia_earley *p, const ia_cand *cand, int n)
{
    const ia_pcfg *g;
    uint16_t tid[INVANIM_PCFG_MAX_SYMBOLS];
    ia_prob tl[INVANIM_PCFG_MAX_SYMBOLS];
    ia_prob ru[INVANIM_PCFG_MAX_SYMBOLS], rv[INVANIM_PCFG_MAX_SYMBOLS];
    uint8_t mark[INVANIM_PCFG_MAX_SYMBOLS];
    int nt = 0, c, k;
    uint32_t lo, hi, base, m, j;
    ia_prob prefix = ia__prob_zero(), inside = ia__prob_zero(), viterbi = ia__prob_zero();
    uint32_t best = IA__NONE32;
    int64_t cur;
    if (!p || !p->g || (n && !cand) || n < 0) return IA_ERR_ARG;
    g = p->g;
    k = p->k;
    if (k >= 0x7FFFFFFF - 1) return IA_ERR_CAPACITY;
    for (c = 0; c < n; c++) { /* the segment's terminals; repeated names add */
        int id, t;
        if (!cand[c].sym) return IA_ERR_ARG;
        id = ia__pcfg_find(g, cand[c].sym, ia__strlen(cand[c].sym), 1);
        if (id < 0 || !cand[c].like.m) continue;
        for (t = 0; t < nt && tid[t] != id; t++) {}
        if (t == nt) { tid[nt] = (uint16_t)id; tl[nt++] = ia__prob_zero(); }
        tl[t] = ia_prob_add(tl[t], cand[c].like);
    }
    lo = ia__e_lo(p, k);
    hi = ia__e_hi(p, k);
    base = m = p->nitem;
    /* scan */
    for (j = lo; j < hi && nt; j++) {
        const ia_earley_item *w = &p->item[j];
        int a = ia__e_next(g, w), t;
        ia_earley_item *it;
        if (a < 0 || !g->is_term[a]) continue;
        for (t = 0; t < nt && tid[t] != a; t++) {}
        if (t == nt) continue;
        if (!ia__e_fits(p, m + 1, k + 1)) return IA_ERR_CAPACITY;
        it = &p->item[m++];
        it->rule = w->rule;
        it->dot = (uint16_t)(w->dot + 1);
        it->origin = w->origin;
        it->alpha = ia_prob_mul(w->alpha, tl[t]);
        it->gamma = ia_prob_mul(w->gamma, tl[t]);
        it->vit = ia_prob_mul(w->vit, tl[t]);
        it->bp_prev = j;
        it->bp_child = IA__NONE32;
        prefix = ia_prob_add(prefix, it->alpha);
    }
    /* complete, the complete non-unit items in decreasing origin: each one's
     * inner probability is final when its turn comes, since completing an
     * item of origin j only makes items of origin below j (or unit items,
     * which R_U already accounts for and which complete nothing) */
    memset(mark, 0, (size_t)g->nsym);
    cur = (int64_t)k + 1;
    for (;;) {
        int64_t next = -1;
        uint32_t ci;
        for (ci = base; ci < m; ci++) {
            const ia_earley_item *it = &p->item[ci];
            if (ia__e_next(g, it) < 0 && (int64_t)it->origin < cur && (int64_t)it->origin > next &&
                !ia__e_is_unit(g, it))
                next = it->origin;
        }
        if (next < 0) break;
        for (ci = base; ci < m; ci++) {
            const ia_earley_item *cc = &p->item[ci];
            uint32_t wlo, whi, wj;
            int y, e;
            if ((int64_t)cc->origin != next || ia__e_next(g, cc) >= 0 || ia__e_is_unit(g, cc)) continue;
            y = g->rule[cc->rule].lhs;
            if (g->unit_lo[y] == g->unit_hi[y]) continue;
            for (e = g->unit_lo[y]; e < g->unit_hi[y]; e++) {
                int z = g->closure[e].col;
                mark[z] = 1;
                ru[z] = g->closure[e].p;
                rv[z] = g->closure[e].v;
            }
            wlo = ia__e_lo(p, (int)next);
            whi = ia__e_hi(p, (int)next);
            for (wj = wlo; wj < whi; wj++) {
                const ia_earley_item *w = &p->item[wj];
                int z = ia__e_next(g, w);
                uint32_t at;
                ia_prob f, vv;
                ia_earley_item *it;
                if (z < 0 || !mark[z]) continue;
                cc = &p->item[ci];
                f = ia_prob_mul(ru[z], cc->gamma);
                vv = ia_prob_mul(ia_prob_mul(w->vit, rv[z]), cc->vit);
                at = ia__e_find(p, base, m, w->rule, (uint16_t)(w->dot + 1), w->origin);
                if (at == m) {
                    if (!ia__e_fits(p, m + 1, k + 1)) {
                        for (e = g->unit_lo[y]; e < g->unit_hi[y]; e++) mark[g->closure[e].col] = 0;
                        return IA_ERR_CAPACITY;
                    }
                    it = &p->item[m++];
                    it->rule = w->rule;
                    it->dot = (uint16_t)(w->dot + 1);
                    it->origin = w->origin;
                    it->alpha = ia__prob_zero();
                    it->gamma = ia__prob_zero();
                    it->vit = ia__prob_zero();
                    it->bp_prev = IA__NONE32;
                    it->bp_child = IA__NONE32;
                } else {
                    it = &p->item[at];
                }
                it->alpha = ia_prob_add(it->alpha, ia_prob_mul(w->alpha, f));
                it->gamma = ia_prob_add(it->gamma, ia_prob_mul(w->gamma, f));
                if (ia_prob_cmp(vv, it->vit) > 0 || it->bp_prev == IA__NONE32) {
                    it->vit = vv;
                    it->bp_prev = wj;
                    it->bp_child = ci;
                }
            }
            for (e = g->unit_lo[y]; e < g->unit_hi[y]; e++) mark[g->closure[e].col] = 0;
        }
        cur = next;
    }
    j = ia__e_find(p, base, m, 0, 1, 0);
    if (j < m) {
        inside = p->item[j].gamma;
        viterbi = p->item[j].vit;
        best = j;
    }
    /* predict */
    {
        uint32_t hi2 = m;
        if (!ia__e_fits(p, m, k + 1)) return IA_ERR_CAPACITY;
        if (!ia__e_predict(p, base, &hi2, k + 1)) return IA_ERR_CAPACITY;
        m = hi2;
    }
    {
        size_t b = (size_t)m * sizeof(ia_earley_item) + ia__e_index_bytes(p, k + 1);
        if (b > p->peak_bytes) p->peak_bytes = b;
    }
    if (!p->compact) {
        p->set_end[-(k + 1)] = m;
    } else {
        /* set k keeps its items waiting for a nonterminal (later completions
         * advance them); set k + 1 drops its complete items (done with) */
        uint32_t w = lo, kend;
        int last = (int)p->nsets - 1; /* set k's pair: the newest set always has one */
        for (j = lo; j < hi; j++) {
            int z = ia__e_next(g, &p->item[j]);
            if (z >= 0 && !g->is_term[z]) p->item[w++] = p->item[j];
        }
        kend = w;
        for (j = base; j < m; j++) /* items only move down (w <= j) */
            if (ia__e_next(g, &p->item[j]) >= 0) p->item[w++] = p->item[j];
        m = w;
        if (kend == lo && k > 0) { /* set k is empty: its pair becomes set k + 1's */
            p->set_end[-2 * last] = (uint32_t)(k + 1);
            p->set_end[-2 * last - 1] = m;
        } else {
            p->set_end[-2 * last - 1] = kend;
            p->set_end[-2 * (last + 1)] = (uint32_t)(k + 1);
            p->set_end[-2 * (last + 1) - 1] = m;
            p->nsets++;
        }
        best = IA__NONE32;
    }
    p->nitem = m;
    p->k = k + 1;
    p->prefix = prefix;
    p->inside = inside;
    p->viterbi = viterbi;
    p->best = best;
    ia__e_peak(p);
    return IA_OK;
}

/* ---- the Viterbi tree ---- */
#ifndef INVANIM_PCFG_TREE_DEPTH
#define INVANIM_PCFG_TREE_DEPTH 2048 /* deepest tree ia_earley_tree prints (recursion) */
#endif

static int ia__t_null(const ia_pcfg *g, ia__sb *b, int x, int depth)
{
    int r = g->null_rule[x], k;
    if (depth > INVANIM_PCFG_TREE_DEPTH || r < 0) return 0;
    ia__sb_putc(b, '(');
    ia__sb_puts(b, g->names + g->name[x]);
    ia__sb_putc(b, ' ');
    for (k = 0; k < g->src[r].len; k++) {
        if (k) ia__sb_putc(b, ' ');
        if (!ia__t_null(g, b, g->rhs[g->src[r].rhs + k], depth + 1)) return 0;
    }
    ia__sb_putc(b, ')');
    return 1;
}

/* Source position of kept symbol t of a compiled rule. */
static int ia__t_srcpos(const ia_pcfg_rule *r, int t)
{
    int k = 0;
    for (;; k++) {
        if (k < 32 && (r->drop >> k & 1)) continue;
        if (t-- == 0) return k;
    }
}

static int ia__t_item(const ia_earley *p, ia__sb *b, uint32_t idx, int depth);

/* The empty constituents of source rule positions [from, to). */
static int ia__t_drops(const ia_pcfg *g, ia__sb *b, const ia_pcfg_rule *r, int from, int to, int depth)
{
    int k;
    const ia_pcfg_rule *s = &g->src[r->src];
    for (k = from; k < to; k++) {
        ia__sb_putc(b, ' ');
        if (!ia__t_null(g, b, g->rhs[s->rhs + k], depth + 1)) return 0;
    }
    return 1;
}

/* Nonterminal z rewritten down a best unit chain to the completed item c. */
static int ia__t_chain(const ia_earley *p, ia__sb *b, int z, uint32_t c, int depth)
{
    const ia_pcfg *g = p->g;
    int y = g->rule[p->item[c].rule].lhs, e, u = -1;
    const ia_pcfg_rule *r;
    if (depth > INVANIM_PCFG_TREE_DEPTH) return 0;
    if (z == y) return ia__t_item(p, b, c, depth);
    for (e = g->unit_lo[y]; e < g->unit_hi[y]; e++)
        if (g->closure[e].col == z) u = g->closure[e].first;
    if (u < 0 || u == (int)IA__NONE16) return 0;
    r = &g->rule[u];
    ia__sb_putc(b, '(');
    ia__sb_puts(b, g->names + g->name[z]);
    if (!ia__t_drops(g, b, r, 0, ia__t_srcpos(r, 0), depth)) return 0;
    ia__sb_putc(b, ' ');
    if (!ia__t_chain(p, b, g->rhs[r->rhs], c, depth + 1)) return 0;
    if (!ia__t_drops(g, b, r, ia__t_srcpos(r, 0) + 1, g->src[r->src].len, depth)) return 0;
    ia__sb_putc(b, ')');
    return 1;
}

/* The children before the dot of item idx, in order. */
static int ia__t_children(const ia_earley *p, ia__sb *b, uint32_t idx, int depth)
{
    const ia_pcfg *g = p->g;
    const ia_earley_item *it = &p->item[idx];
    const ia_pcfg_rule *r = &g->rule[it->rule];
    int t, sp, prev_sp, sym;
    if (it->dot == 0) return 1;
    if (it->bp_prev == IA__NONE32) return 0;
    if (!ia__t_children(p, b, it->bp_prev, depth)) return 0;
    t = it->dot - 1;
    sym = g->rhs[r->rhs + t];
    sp = it->rule ? ia__t_srcpos(r, t) : 0;
    prev_sp = t && it->rule ? ia__t_srcpos(r, t - 1) + 1 : 0;
    if (it->rule && !ia__t_drops(g, b, r, prev_sp, sp, depth)) return 0;
    ia__sb_putc(b, ' ');
    if (g->is_term[sym]) {
        ia__sb_puts(b, g->names + g->name[sym]);
        return 1;
    }
    return it->bp_child != IA__NONE32 && ia__t_chain(p, b, sym, it->bp_child, depth + 1);
}

static int ia__t_item(const ia_earley *p, ia__sb *b, uint32_t idx, int depth)
{
    const ia_pcfg *g = p->g;
    const ia_earley_item *it = &p->item[idx];
    const ia_pcfg_rule *r = &g->rule[it->rule];
    if (depth > INVANIM_PCFG_TREE_DEPTH) return 0;
    ia__sb_putc(b, '(');
    ia__sb_puts(b, g->names + g->name[r->lhs]);
    if (!ia__t_children(p, b, idx, depth)) return 0;
    if (!ia__t_drops(g, b, r, ia__t_srcpos(r, r->len - 1) + 1, g->src[r->src].len, depth)) return 0;
    ia__sb_putc(b, ')');
    return 1;
}

size_t ia_earley_tree(const ia_earley *p, char *buf, size_t cap)
{
    ia__sb b;
    int ok;
    b.buf = buf; b.cap = buf ? cap : 0; b.n = 0;
    if (!p || !p->g) return 0;
    if (p->k == 0) {
        if (!p->g->empty.m) return 0;
        ok = ia__t_null(p->g, &b, p->g->start, 0);
    } else {
        const ia_earley_item *top;
        if (p->best == IA__NONE32) return 0;
        top = &p->item[p->best]; /* <start> -> S . */
        ok = top->bp_child != IA__NONE32 && ia__t_chain(p, &b, p->g->start, top->bp_child, 0);
    }
    if (!ok) {
        if (cap && buf) buf[0] = 0;
        return 0;
    }
    return ia__sb_end(&b);
}

void ia_posteriors(const ia_prob *like, const ia_prob *prior, int n, ia_prob *post)
{
    ia_prob sum = ia__prob_zero();
    int i;
    if (!like || !post || n <= 0) return;
    for (i = 0; i < n; i++) {
        post[i] = prior ? ia_prob_mul(prior[i], like[i]) : like[i];
        sum = ia_prob_add(sum, post[i]);
    }
    for (i = 0; i < n; i++) post[i] = ia_prob_div(post[i], sum);
}

/* ---- alarms ---- */
void ia_alarm_default_params(ia_alarm_params *p)
{
    if (!p) return;
    p->on_threshold = ia_prob_from_ratio(9, 10);
    p->off_threshold = ia_prob_from_ratio(1, 2);
    p->refractory = 0;
}

ia_status ia_alarm_init(ia_alarm *a, const ia_alarm_params *p, int n, ia_alarm_fn fn, void *user)
{
    if (!a || n < 1 || n > INVANIM_MAX_INTERPRETATIONS) return IA_ERR_ARG;
    memset(a, 0, sizeof *a);
    if (p) a->p = *p; else ia_alarm_default_params(&a->p);
    if (ia_prob_cmp(a->p.off_threshold, a->p.on_threshold) > 0 || a->p.refractory < 0) return IA_ERR_ARG;
    a->fn = fn;
    a->user = user;
    a->n = n;
    return IA_OK;
}

void ia_alarm_update(ia_alarm *a, int64_t time, const ia_prob *posterior)
{
    int i;
    if (!a || !posterior) return;
    for (i = 0; i < a->n; i++) {
        ia_prob q = posterior[i];
        if (a->raised[i]) {
            if (ia_prob_cmp(q, a->p.off_threshold) < 0) {
                a->raised[i] = 0;
                if (a->fn) a->fn(a->user, i, 0, time);
            }
        } else if (ia_prob_cmp(q, a->p.on_threshold) >= 0 &&
                   (!a->fired_once[i] || time - a->fired_at[i] >= a->p.refractory)) {
            a->raised[i] = 1;
            a->fired_once[i] = 1;
            a->fired_at[i] = time;
            a->fires++;
            if (a->fn) a->fn(a->user, i, 1, time);
        }
    }
}

/* ========================================================================
 * 15. Motion primitives: pose features, segmentation at acceleration
 *     extrema, primitive models and their likelihoods
 *
 * The paper's chapter 4.1: motion is cut into segments where it changes
 * (extrema of the acceleration), each segment is scored against a model of
 * every primitive action, and the scores go to the grammar parser (section
 * 14) as a lattice.  The features, the cut rule, the model and its file are
 * documented with the declarations in invanim.h.  Everything here runs on
 * a board: features per frame, the acceleration and cuts over a buffer of
 * frames, likelihoods per segment; learning is a mean and a variance.
 * ====================================================================== */

#ifdef INVANIM_FLOAT
#define IA__PRIM_U2F(u) (u)
#else
#define IA__PRIM_U2F(u) ((ia_fix)ia__rshift_round((int64_t)(u), 14))
#endif

static uint32_t ia__fnv1a(uint32_t h, const char *s, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) { h ^= (uint8_t)s[i]; h *= 16777619u; }
    return h;
}

ia_status ia_prim_body_init(ia_prim_body *b, const ia_skeleton *s)
{
    int j, k, pelvis = 0, nn = 0;
    uint32_t h = 2166136261u;
    if (!b || !s || s->njoints < 1 || s->njoints > INVANIM_MAX_JOINTS) return IA_ERR_ARG;
    for (j = 0; j < s->njoints; j++) {
        int kids = 0;
        for (k = j + 1; k < s->njoints; k++)
            if (s->j[k].parent == j && !s->j[k].end_site) kids++;
        if (kids >= 2) { pelvis = j; break; }
    }
    for (j = pelvis + 1; j < s->njoints; j++) {
        int a = s->j[j].parent;
        while (a > pelvis) a = s->j[a].parent;
        if (a != pelvis || s->j[j].end_site) continue;
        if (3 * (nn + 1) + IA_PRIM_MOTION_DIMS > INVANIM_PRIM_MAX_DIM) return IA_ERR_CAPACITY;
        b->node[nn++] = (int16_t)j;
    }
    for (j = 0; j < s->njoints; j++) {
        uint8_t par[2];
        par[0] = (uint8_t)(s->j[j].parent & 0xFF);
        par[1] = (uint8_t)((s->j[j].parent >> 8) & 0xFF);
        h = ia__fnv1a(h, s->j[j].name, ia__strlen(s->j[j].name) + 1);
        h = ia__fnv1a(h, (const char *)par, 2);
    }
    b->pelvis = pelvis;
    b->nnodes = nn;
    b->pose_dim = 3 * nn;
    b->dim = 3 * nn + IA_PRIM_MOTION_DIMS;
    b->njoints = s->njoints;
    b->signature = h;
    b->size = ia__trk_rest_height(s);
    /* fps = 1e9 / frame_ns, rounded in Q16.16 (frame_ns >= 1e5: <= 10 kHz). */
    if (s->frame_ns >= 100000 && s->frame_ns <= 1000000000LL * 60) {
#ifdef INVANIM_FLOAT
        b->fps = (ia_fix)(1e9 / (double)s->frame_ns);
#else
        b->fps = ia__div64_q16(1000000000LL, s->frame_ns);
#endif
    } else {
        b->fps = ia_fix_from_int(30);
    }
    return IA_OK;
}

void ia_prim_stream_reset(ia_prim_stream *st)
{
    if (!st) return;
    st->frames = 0;
    st->prev_pos = ia_vec3_make(0, 0, 0);
    st->prev_yaw = 0;
}

/* v rotated by -yaw about +Y (c = cos yaw, s = sin yaw), then divided by
 * the body size (a division, not a product with 1/size, which Q16.16
 * would hold to only 0.1% for a size of 180). */
static ia_vec3 ia__prim_unyaw(ia_vec3 v, ia_fix c, ia_fix s, ia_fix size)
{
    ia_vec3 r;
    r.x = ia_fix_div(ia_fix_sub(ia_fix_mul(c, v.x), ia_fix_mul(s, v.z)), size);
    r.y = ia_fix_div(v.y, size);
    r.z = ia_fix_div(ia_fix_add(ia_fix_mul(s, v.x), ia_fix_mul(c, v.z)), size);
    return r;
}

ia_fix ia_prim_features(const ia_prim_body *b, const ia_xform *world, ia_prim_stream *st,
                        ia_fix *out)
{
    const ia_xform *pw = &world[b->pelvis];
    ia_fix a = ia_fix_sub(IA__PRIM_U2F(pw->r.m[0][2]), IA__PRIM_U2F(pw->r.m[2][0]));
    ia_fix bb = ia_fix_add(IA__PRIM_U2F(pw->r.m[0][0]), IA__PRIM_U2F(pw->r.m[2][2]));
    ia_fix yaw = ia_fix_atan2(a, bb), c = ia_fix_cos(yaw), s = ia_fix_sin(yaw);
    int i, o = 0;
    for (i = 0; i < b->nnodes; i++) {
        ia_vec3 r = ia__prim_unyaw(ia_vec3_sub(world[b->node[i]].t, pw->t), c, s, b->size);
        out[o++] = r.x;
        out[o++] = r.y;
        out[o++] = r.z;
    }
    if (st && st->frames > 0) {
        ia_vec3 v = ia__prim_unyaw(ia_vec3_scale(ia_vec3_sub(pw->t, st->prev_pos), b->fps), c, s,
                                   b->size);
        ia_fix dy = ia_fix_sub(yaw, st->prev_yaw);
        if (dy > IA_FIX_PI) dy = ia_fix_sub(dy, 2 * IA_FIX_PI);
        if (dy < -IA_FIX_PI) dy = ia_fix_add(dy, 2 * IA_FIX_PI);
        out[o++] = v.x;
        out[o++] = v.y;
        out[o++] = v.z;
        out[o++] = ia_fix_mul(dy, b->fps);
    } else {
        for (i = 0; i < IA_PRIM_MOTION_DIMS; i++) out[o++] = 0;
    }
    if (st) {
        st->frames++;
        st->prev_pos = pw->t;
        st->prev_yaw = yaw;
    }
    return yaw;
}

void ia_prim_seg_default_params(ia_prim_seg_params *p)
{
    if (!p) return;
    p->smooth = 3;
    p->min_frames = 10;
    p->min_accel = IA_FIX(2.0);
}

static int ia__prim_seg_ok(const ia_prim_seg_params *p)
{
    return p->smooth >= 0 && p->smooth <= 8 && p->min_frames >= 1 && p->min_frames <= 100000 &&
           p->min_accel >= 0;
}

/* The second difference of the binomial kernel of radius r: integer taps
 * d[0..2r+2] (centre r+1) with sum |d| <= 4^(r+1), the kernel's sum 4^r. */
static void ia__prim_kernel(int r, int32_t *d)
{
    int32_t c[2 * 8 + 1];
    int i, k;
    for (i = 0; i < 2 * 8 + 1; i++) c[i] = 0;
    c[0] = 1;
    for (k = 1; k <= 2 * r; k++)
        for (i = k; i > 0; i--) c[i] += c[i - 1];
    for (i = 0; i <= 2 * r + 2; i++) {
        int32_t lo = i - 2 >= 0 && i - 2 <= 2 * r ? c[i - 2] : 0;
        int32_t mid = i - 1 >= 0 && i - 1 <= 2 * r ? c[i - 1] : 0;
        int32_t hi = i <= 2 * r ? c[i] : 0;
        d[i] = lo - 2 * mid + hi;
    }
}

/* A(t) from the 2r + 3 frames around t (fr[k] = frame t + k - r - 1, the
 * ends already replicated), kernel d, fps^2. */
static ia_fix ia__prim_accel_at(const ia_prim_body *b, int r, const int32_t *d,
                                const ia_fix *const *fr, ia_fix fps2)
{
    int k, i;
#ifdef INVANIM_FLOAT
    double sum = 0;
    for (i = 0; i < b->pose_dim; i++) {
        double acc = 0;
        for (k = 0; k <= 2 * r + 2; k++) acc += (double)d[k] * fr[k][i];
        acc /= (double)((int64_t)1 << (2 * r));
        sum += acc * acc;
    }
    return (ia_fix)(sqrt(sum) * fps2);
#else
    /* Per value: |sum d_k F| <= 4^(r+1) 2^31 <= 2^49 (r <= 8); divided by
     * 4^r and clamped to 2^26 (1024 S per frame^2), its square is <= 2^52
     * and the sum over at most 3 INVANIM_MAX_JOINTS values stays below
     * 2^61. */
    uint64_t sum = 0, q;
    for (i = 0; i < b->pose_dim; i++) {
        int64_t acc = 0;
        for (k = 0; k <= 2 * r + 2; k++) acc += (int64_t)d[k] * fr[k][i];
        if (r) acc = ia__rshift_round(acc, 2 * r);
        if (acc > ((int64_t)1 << 26)) acc = (int64_t)1 << 26;
        if (acc < -((int64_t)1 << 26)) acc = -((int64_t)1 << 26);
        sum += (uint64_t)(acc * acc);
    }
    /* sqrt of a Q32 sum is Q16; rounded by the midpoint test. */
    q = ia__isqrt64(sum);
    if (sum - q * q > q) q++;
    return ia_fix_mul((ia_fix)IA__MIN(q, (uint64_t)INT32_MAX), fps2);
#endif
}

ia_status ia_prim_accel(const ia_prim_body *b, const ia_fix *feat, int n,
                        const ia_prim_seg_params *p, ia_fix *accel)
{
    int32_t d[2 * 8 + 3];
    const ia_fix *fr[2 * 8 + 3];
    int r, t, k;
    ia_fix fps2;
    if (!b || !feat || !accel || n < 1) return IA_ERR_ARG;
    if (!p || !ia__prim_seg_ok(p)) return IA_ERR_ARG;
    r = p->smooth;
    ia__prim_kernel(r, d);
    fps2 = ia_fix_mul(b->fps, b->fps);
    for (t = 0; t < n; t++) {
        for (k = 0; k <= 2 * r + 2; k++) {
            int u = t + k - r - 1;
            u = u < 0 ? 0 : u >= n ? n - 1 : u;
            fr[k] = feat + (size_t)u * (size_t)b->dim;
        }
        accel[t] = ia__prim_accel_at(b, r, d, fr, fps2);
    }
    return IA_OK;
}

/* Is t a cut among the accelerations a(u), u in [lo, hi] (the frames that
 * exist within t +- m)? */
static int ia__prim_is_cut(ia_fix at, const ia_prim_seg_params *p, int64_t t, int64_t lo,
                           int64_t hi, const ia_fix *ring, int64_t cap)
{
    int64_t u;
    if (at < p->min_accel) return 0;
    for (u = lo; u <= hi; u++) {
        ia_fix au;
        if (u == t) continue;
        au = ring[u % cap];
        if (u < t ? au >= at : au > at) return 0;
    }
    return 1;
}

ia_status ia_prim_segment(const ia_prim_body *b, const ia_fix *feat, int n,
                          const ia_prim_seg_params *p, ia_fix *accel, int *cuts, int max_cuts,
                          int *ncuts)
{
    ia_prim_seg_params dp;
    ia_status st;
    int t, u, m, nc = 0, over = 0;
    if (!ncuts || (!cuts && max_cuts > 0) || max_cuts < 0) return IA_ERR_ARG;
    *ncuts = 0;
    if (!p) { ia_prim_seg_default_params(&dp); p = &dp; }
    st = ia_prim_accel(b, feat, n, p, accel);
    if (st) return st;
    m = p->min_frames;
    for (t = m; t <= n - m; t++) {
        int peak = accel[t] >= p->min_accel;
        for (u = t - m; peak && u <= t + m; u++) {
            if (u < 0 || u >= n || u == t) continue;
            if (u < t ? accel[u] >= accel[t] : accel[u] > accel[t]) peak = 0;
        }
        if (!peak) continue;
        if (nc < max_cuts) cuts[nc++] = t;
        else over = 1;
    }
    *ncuts = nc;
    return over ? IA_ERR_CAPACITY : IA_OK;
}

/* ---- the same cuts online ----
 * Frame j completes A(j - r - 1) (frames before 0 are frame 0, as in the
 * batch); A(t + m) completes the decision on t.  The rings hold the last
 * 2r + 3 frames' pose features and the last 2 INVANIM_PRIM_MAX_WINDOW + 1
 * accelerations; ia_prim_segmenter_finish replicates the last frame as the
 * batch does at the end. */

ia_status ia_prim_segmenter_init(ia_prim_segmenter *s, const ia_prim_body *b,
                                 const ia_prim_seg_params *p)
{
    if (!s || !b || b->pose_dim > INVANIM_PRIM_MAX_DIM) return IA_ERR_ARG;
    if (p) s->p = *p;
    else ia_prim_seg_default_params(&s->p);
    if (!ia__prim_seg_ok(&s->p)) return IA_ERR_ARG;
    if (s->p.min_frames > INVANIM_PRIM_MAX_WINDOW) return IA_ERR_CAPACITY;
    s->b = b;
    s->frames = 0;
    s->naccel = 0;
    s->next = s->p.min_frames;
    ia__prim_kernel(s->p.smooth, s->kernel);
    s->fps2 = ia_fix_mul(b->fps, b->fps);
    return IA_OK;
}

#define IA__SEG_FCAP (2 * 8 + 3)
#define IA__SEG_ACAP (2 * INVANIM_PRIM_MAX_WINDOW + 1)

/* A(t) from the ring, frames clamped to [0, last]. */
static void ia__prim_seg_accel(ia_prim_segmenter *s, int64_t t, int64_t last)
{
    const ia_fix *fr[2 * 8 + 3];
    int k, r = s->p.smooth;
    for (k = 0; k <= 2 * r + 2; k++) {
        int64_t u = t + k - r - 1;
        u = u < 0 ? 0 : u > last ? last : u;
        /* frame 0 stays in the ring while it is needed: t <= r here */
        fr[k] = s->feat + (size_t)(u % IA__SEG_FCAP) * INVANIM_PRIM_MAX_DIM;
    }
    s->accel[t % IA__SEG_ACAP] = ia__prim_accel_at(s->b, r, s->kernel, fr, s->fps2);
    s->naccel = t + 1;
}

/* Decide the candidates whose windows are complete (end < 0: the stream
 * goes on; else it ended at frame end - 1); cuts into out, at most max. */
static int ia__prim_seg_decide(ia_prim_segmenter *s, int64_t end, int *out, int max)
{
    int n = 0, m = s->p.min_frames;
    while (n < max) {
        int64_t t = s->next, hi;
        if (end < 0) {
            if (t + m >= s->naccel) break;
            hi = t + m;
        } else {
            if (t > end - m) break;
            hi = IA__MIN(t + m, end - 1);
        }
        if (ia__prim_is_cut(s->accel[t % IA__SEG_ACAP], &s->p, t, t - m, hi, s->accel, IA__SEG_ACAP))
            out[n++] = (int)t;
        s->next++;
    }
    return n;
}

int ia_prim_segmenter_push(ia_prim_segmenter *s, const ia_fix *feat, int *cut)
{
    int i, r;
    int64_t j;
    if (!s || !feat || !cut) return 0;
    r = s->p.smooth;
    j = s->frames;
    for (i = 0; i < s->b->pose_dim; i++)
        s->feat[(size_t)(j % IA__SEG_FCAP) * INVANIM_PRIM_MAX_DIM + i] = feat[i];
    s->frames = j + 1;
    if (j - r - 1 >= 0) ia__prim_seg_accel(s, j - r - 1, j);
    /* cuts are more than min_frames apart, so one push decides one at most */
    return ia__prim_seg_decide(s, -1, cut, 1);
}

int ia_prim_segmenter_finish(ia_prim_segmenter *s, int *cuts, int max_cuts)
{
    int64_t t, n;
    if (!s || (!cuts && max_cuts > 0) || s->frames < 1) return 0;
    n = s->frames;
    for (t = s->naccel; t < n; t++) ia__prim_seg_accel(s, t, n - 1);
    return ia__prim_seg_decide(s, n, cuts, max_cuts);
}

ia_status ia_prim_resample(const ia_fix *feat, int dim, int start, int end, int m, ia_fix *out)
{
    int k, i;
    if (!feat || !out || dim < 1 || start < 0 || end <= start || m < 1) return IA_ERR_ARG;
    for (k = 0; k < m; k++) {
        /* position start + (end - 1 - start) k / (m - 1), in Q16 frames */
        int64_t span = (int64_t)(end - 1 - start);
        int64_t pos = m > 1 ? (span * 65536 * k + (m - 1) / 2) / (m - 1) : 0;
        int f0 = start + (int)(pos >> 16);
        int64_t w = pos & 0xFFFF;
        const ia_fix *a = feat + (size_t)f0 * dim;
        const ia_fix *bq = f0 + 1 < end ? a + dim : a;
        for (i = 0; i < dim; i++) {
#ifdef INVANIM_FLOAT
            out[k * dim + i] = a[i] + (bq[i] - a[i]) * (ia_fix)((double)w / 65536.0);
#else
            out[k * dim + i] = ia__sat32(a[i] + ia__rshift_round(((int64_t)bq[i] - a[i]) * w, 16));
#endif
        }
    }
    return IA_OK;
}

static int ia__prim_name_ok(const char *s, size_t n)
{
    size_t i;
    if (n < 1 || n >= INVANIM_PRIM_MAX_NAME) return 0;
    for (i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '-' || c == '.' || c == '+'))
            return 0;
    }
    return 1;
}

ia_status ia_prim_model_init(ia_prim_model *m, const ia_prim_body *b, int samples,
                             const ia_prim_seg_params *seg, ia_fix temper)
{
    if (!m || !b || samples < 2 || samples > INVANIM_PRIM_SAMPLES || temper <= 0 ||
        b->dim < 1 || b->dim > INVANIM_PRIM_MAX_DIM)
        return IA_ERR_ARG;
    if (seg && !ia__prim_seg_ok(seg)) return IA_ERR_ARG;
    m->njoints = b->njoints;
    m->dim = b->dim;
    m->samples = samples;
    m->signature = b->signature;
    if (seg) m->seg = *seg;
    else ia_prim_seg_default_params(&m->seg);
    m->temper = temper;
    m->outlier = IA_FIX(-10.0);
    m->ntemplates = 0;
    m->nsym = 0;
    return IA_OK;
}

/* After a template's mean and sd are set: 1/sd, its ln sd term and its
 * symbol.  IA_ERR_FORMAT for a spread below IA_PRIM_MIN_SD. */
static ia_status ia__prim_finish(ia_prim_model *m, ia_prim_template *t)
{
    int n = m->samples * m->dim, i, s;
#ifdef INVANIM_FLOAT
    double lsum = 0;
#else
    int64_t lsum = 0;
#endif
    if (t->dur_sd < IA_PRIM_MIN_SD) return IA_ERR_FORMAT;
    for (i = 0; i < n; i++) {
        if (t->sd[i] < IA_PRIM_MIN_SD) return IA_ERR_FORMAT;
        t->inv_sd[i] = ia_fix_div(IA_FIX_ONE, t->sd[i]);
        lsum += ia_fix_log(t->sd[i]);
    }
    lsum += (int64_t)m->dim * ia_fix_log(t->dur_sd);
#ifdef INVANIM_FLOAT
    t->norm = (ia_fix)(lsum / (double)(n + m->dim));
#else
    t->norm = ia__sat32(lsum / (n + m->dim));
#endif
    for (s = 0; s < m->nsym; s++) {
        const char *a = m->t[m->sym_first[s]].sym, *b = t->sym;
        size_t k = 0;
        while (a[k] && a[k] == b[k]) k++;
        if (a[k] == b[k]) break;
    }
    if (s == m->nsym) {
        if (m->nsym >= INVANIM_PRIM_MAX) return IA_ERR_CAPACITY;
        m->sym_first[m->nsym++] = (int)(t - m->t);
    }
    t->symbol = s;
    return IA_OK;
}

static void ia__prim_copy_name(char *dst, const char *src, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) dst[i] = src[i];
    dst[n] = 0;
}

/* Mean and spread of k values x[0], x[stride], ... (k <= 16384; each
 * deviation clamped to 256, so the squares' sum stays below 2^62). */
static void ia__prim_moments(const ia_fix *x, size_t stride, int k, ia_fix floor, ia_fix *mean,
                             ia_fix *sd)
{
    int e;
#ifdef INVANIM_FLOAT
    double s = 0, v = 0, mu;
    for (e = 0; e < k; e++) s += x[(size_t)e * stride];
    mu = s / k;
    for (e = 0; e < k; e++) { double dd = x[(size_t)e * stride] - mu; v += dd * dd; }
    v /= k;
    *mean = (ia_fix)mu;
    *sd = (ia_fix)sqrt(v + (double)floor * floor);
#else
    int64_t s = 0, mu;
    uint64_t v = 0, f2;
    for (e = 0; e < k; e++) s += x[(size_t)e * stride];
    mu = s >= 0 ? (s + k / 2) / k : -((-s + k / 2) / k);
    for (e = 0; e < k; e++) {
        int64_t dd = (int64_t)x[(size_t)e * stride] - mu;
        if (dd > ((int64_t)1 << 24)) dd = (int64_t)1 << 24;
        if (dd < -((int64_t)1 << 24)) dd = -((int64_t)1 << 24);
        v += (uint64_t)(dd * dd);
    }
    v = (v + (uint64_t)k / 2) / (uint64_t)k;      /* Q32 variance */
    f2 = (uint64_t)((int64_t)floor * floor);
    v += f2;
    {
        uint64_t q = ia__isqrt64(v);
        if (v - q * q > q) q++;
        *mean = (ia_fix)mu;
        *sd = (ia_fix)IA__MIN(q, (uint64_t)INT32_MAX);
    }
#endif
}

ia_status ia_prim_learn(ia_prim_model *m, const char *sym, const ia_fix *ex, const ia_fix *dur,
                        int k, ia_fix floor)
{
    ia_prim_template *t;
    int n, i;
    size_t len;
    ia_status st;
    if (!m || !sym || !ex || !dur || k < 1 || k > 16384) return IA_ERR_ARG;
    len = ia__strlen(sym);
    if (!ia__prim_name_ok(sym, len)) return IA_ERR_ARG;
    if (floor < IA_PRIM_MIN_SD) floor = IA_PRIM_MIN_SD;
    if (m->ntemplates >= INVANIM_PRIM_MAX) return IA_ERR_CAPACITY;
    t = &m->t[m->ntemplates];
    ia__prim_copy_name(t->sym, sym, len);
    t->examples = k;
    n = m->samples * m->dim;
    for (i = 0; i < n; i++) ia__prim_moments(ex + i, (size_t)n, k, floor, &t->mean[i], &t->sd[i]);
    /* ln durations: the same moments, the logs taken in each pass. */
    {
#ifdef INVANIM_FLOAT
        double s = 0, v = 0, mu;
        for (i = 0; i < k; i++) s += ia_fix_log(dur[i]);
        mu = s / k;
        for (i = 0; i < k; i++) { double dd = ia_fix_log(dur[i]) - mu; v += dd * dd; }
        t->dur_mean = (ia_fix)mu;
        t->dur_sd = (ia_fix)sqrt(v / k + (double)floor * floor);
#else
        int64_t s = 0, mu;
        uint64_t v = 0;
        for (i = 0; i < k; i++) s += ia_fix_log(dur[i]);
        mu = s >= 0 ? (s + k / 2) / k : -((-s + k / 2) / k);
        for (i = 0; i < k; i++) {
            int64_t dd = (int64_t)ia_fix_log(dur[i]) - mu;
            if (dd > ((int64_t)1 << 24)) dd = (int64_t)1 << 24;
            if (dd < -((int64_t)1 << 24)) dd = -((int64_t)1 << 24);
            v += (uint64_t)(dd * dd);
        }
        v = (v + (uint64_t)k / 2) / (uint64_t)k + (uint64_t)((int64_t)floor * floor);
        {
            uint64_t q = ia__isqrt64(v);
            if (v - q * q > q) q++;
            t->dur_mean = (ia_fix)mu;
            t->dur_sd = (ia_fix)IA__MIN(q, (uint64_t)INT32_MAX);
        }
#endif
    }
    st = ia__prim_finish(m, t);
    if (st) return st;
    m->ntemplates++;
    return IA_OK;
}

ia_status ia_prim_model_check(const ia_prim_model *m, const ia_prim_body *b)
{
    if (!m || !b) return IA_ERR_ARG;
    if (m->njoints != b->njoints || m->signature != b->signature || m->dim != b->dim)
        return IA_ERR_FORMAT;
    return IA_OK;
}

#define IA__PRIM_ZMAX 128
#define IA__PRIM_LL_MIN IA_FIX(-30000.0)

/* ll of one template against resampled x (samples * dim) and ln duration. */
static ia_fix ia__prim_ll(const ia_prim_model *m, const ia_prim_template *t, const ia_fix *x,
                          ia_fix ldur)
{
    int n = m->samples * m->dim, i;
#ifdef INVANIM_FLOAT
    double s = 0, z, mean;
    for (i = 0; i < n; i++) {
        z = ((double)x[i] - t->mean[i]) * t->inv_sd[i];
        if (z > IA__PRIM_ZMAX) z = IA__PRIM_ZMAX;
        if (z < -IA__PRIM_ZMAX) z = -IA__PRIM_ZMAX;
        s += z * z;
    }
    z = ((double)ldur - t->dur_mean) / t->dur_sd;
    if (z > IA__PRIM_ZMAX) z = IA__PRIM_ZMAX;
    if (z < -IA__PRIM_ZMAX) z = -IA__PRIM_ZMAX;
    s += m->dim * z * z;
    mean = 0.5 * s / (double)(n + m->dim) + t->norm;
    z = -(double)m->temper * mean;
    return (ia_fix)(z < IA__PRIM_LL_MIN ? IA__PRIM_LL_MIN : z);
#else
    /* z in Q16 clamped to 128 = 2^23 raw: z^2 <= 2^46 (Q32), and the sum of
     * at most (INVANIM_PRIM_SAMPLES + 1) INVANIM_PRIM_MAX_DIM of them (the
     * duration counted dim times) stays far below 2^63 for any capacity
     * below 2^16 values. */
    uint64_t s = 0;
    int64_t z, mean, ll;
    const int64_t zmax = (int64_t)IA__PRIM_ZMAX << 16;
    for (i = 0; i < n; i++) {
        z = ia__rshift_round(((int64_t)x[i] - t->mean[i]) * t->inv_sd[i], 16);
        if (z > zmax) z = zmax;
        if (z < -zmax) z = -zmax;
        s += (uint64_t)(z * z);
    }
    z = ia_fix_div(ia_fix_sub(ldur, t->dur_mean), t->dur_sd);
    if (z > zmax) z = zmax;
    if (z < -zmax) z = -zmax;
    s += (uint64_t)m->dim * (uint64_t)(z * z);
    /* mean of z^2 / 2 in Q16: s / (2 N 2^16); <= 2^13 */
    mean = (int64_t)((s + (uint64_t)(n + m->dim) * 65536u) / ((uint64_t)(n + m->dim) * 131072u));
    mean += t->norm;
    ll = -ia__rshift_round(mean * m->temper, 16);
    return ll < IA__PRIM_LL_MIN ? IA__PRIM_LL_MIN : (ia_fix)ll;
#endif
}

ia_status ia_prim_loglik(const ia_prim_model *m, const ia_fix *feat, int start, int end,
                         ia_fix fps, ia_fix *ll, ia_fix *sym_ll)
{
    ia_fix x[INVANIM_PRIM_SAMPLES * INVANIM_PRIM_MAX_DIM];
    ia_fix ldur, tl[INVANIM_PRIM_MAX];
    int i, s;
    ia_status st;
    if (!m || !feat || start < 0 || end <= start || fps <= 0) return IA_ERR_ARG;
    st = ia_prim_resample(feat, m->dim, start, end, m->samples, x);
    if (st) return st;
    ldur = ia_fix_log(ia_fix_div(ia_fix_from_int(end - start), fps));
    for (i = 0; i < m->ntemplates; i++) {
        tl[i] = ia__prim_ll(m, &m->t[i], x, ldur);
        if (ll) ll[i] = tl[i];
    }
    if (!sym_ll) return IA_OK;
    /* A symbol's templates are a mixture weighted by their examples: ll =
     * max + log(sum_t w_t e^(ll_t - max)), w_t = examples_t / total; every
     * e^(...) in (0, 1] and at least one is 1, so the sum is in (0, 1]
     * (Q16.16: 2^-16 resolution, 2 ulp for the log's argument). */
    for (s = 0; s < m->nsym; s++) {
        ia_fix mx = -IA_FIX_MAX, sum = 0;
        int64_t tot = 0;
        int cnt = 0;
        for (i = 0; i < m->ntemplates; i++)
            if (m->t[i].symbol == s) {
                if (tl[i] > mx) mx = tl[i];
                tot += m->t[i].examples;
                cnt++;
            }
        for (i = 0; i < m->ntemplates && cnt > 1; i++)
            if (m->t[i].symbol == s) {
#ifdef INVANIM_FLOAT
                ia_fix w = (ia_fix)((double)m->t[i].examples / (double)tot);
#else
                ia_fix w = ia__div64_q16(m->t[i].examples, tot);
#endif
                sum = ia_fix_add(sum, ia_fix_mul(w, ia_fix_exp(ia_fix_sub(tl[i], mx))));
            }
        sym_ll[s] = cnt > 1 ? ia_fix_add(mx, ia_fix_log(sum)) : mx;
    }
    return IA_OK;
}

const char *ia_prim_symbol(const ia_prim_model *m, int i)
{
    if (!m || i < 0 || i >= m->nsym) return "";
    return m->t[m->sym_first[i]].sym;
}

/* ---- the model file ---- */

static ia_status ia__prim_fail(ia_prim_error *err, int line, ia_status st, const char *m1,
                               const char *word, size_t wl, const char *m2)
{
    ia__sb b;
    if (!err) return st;
    err->line = line;
    b.buf = err->msg; b.cap = sizeof err->msg; b.n = 0;
    ia__sb_puts(&b, m1);
    if (word) {
        ia__sb_putc(&b, '\'');
        ia__sb_putn(&b, word, wl > 32 ? 32 : wl);
        if (wl > 32) ia__sb_puts(&b, "...");
        ia__sb_putc(&b, '\'');
    }
    if (m2) ia__sb_puts(&b, m2);
    ia__sb_end(&b);
    return st;
}

/* One line's words (at most max); 0 words for a blank or comment line. */
static int ia__prim_words(const char *t, size_t len, size_t *pos, const char **w, size_t *wl,
                          int max, int *toomany)
{
    size_t p = *pos;
    int n = 0;
    *toomany = 0;
    while (p < len && t[p] != '\n' && t[p]) {
        size_t s;
        while (p < len && ia__is_blank(t[p])) p++;
        if (p >= len || t[p] == '\n' || !t[p]) break;
        if (n == 0 && t[p] == '#') {
            while (p < len && t[p] != '\n' && t[p]) p++;
            break;
        }
        s = p;
        while (p < len && t[p] && t[p] != '\n' && !ia__is_blank(t[p])) p++;
        if (n < max) { w[n] = t + s; wl[n] = p - s; }
        else *toomany = 1;
        n++;
    }
    if (p < len && t[p] == '\n') p++;
    if (p < len && !t[p]) p = len;
    *pos = p;
    return n;
}

static int ia__prim_int(const char *w, size_t wl, long lo, long hi, long *out)
{
    long v = 0;
    size_t i = 0;
    int neg = 0;
    if (wl && (w[0] == '-' || w[0] == '+')) { neg = w[0] == '-'; i = 1; }
    if (i >= wl) return 0;
    for (; i < wl; i++) {
        if (w[i] < '0' || w[i] > '9') return 0;
        if (v > 100000000L) return 0;
        v = v * 10 + (w[i] - '0');
    }
    if (neg) v = -v;
    if (v < lo || v > hi) return 0;
    *out = v;
    return 1;
}

static int ia__prim_hex(const char *w, size_t wl, uint32_t *out)
{
    uint32_t v = 0;
    size_t i;
    if (wl != 8) return 0;
    for (i = 0; i < wl; i++) {
        char c = ia__lower(w[i]);
        int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
        if (d < 0) return 0;
        v = (v << 4) | (uint32_t)d;
    }
    *out = v;
    return 1;
}

ia_status ia_prim_parse(const char *text, size_t len, ia_prim_model *m, ia_prim_error *err)
{
    /* Header keys in order, then template blocks. */
    enum { H_MAGIC, H_BODY, H_SAMPLES, H_SEGMENT, H_TEMPER, H_OUTLIER, H_TEMPLATES } state = H_MAGIC;
    const char *w[INVANIM_PRIM_MAX_DIM + 2];
    size_t wl[INVANIM_PRIM_MAX_DIM + 2], pos = 0;
    int line = 0, n, toomany, want = 0; /* want: next mean/sd row, or -1 outside a block */
    ia_prim_template *t = NULL;
    long v;
    ia_status st;
    if (err) { err->line = 0; err->msg[0] = 0; }
    if (!text || !m) return IA_ERR_ARG;
    m->ntemplates = 0;
    m->nsym = 0;
    want = -1;
    while (pos < len && text[pos]) {
        line++;
        n = ia__prim_words(text, len, &pos, w, wl, INVANIM_PRIM_MAX_DIM + 2, &toomany);
        if (n == 0) continue;
        if (toomany) return ia__prim_fail(err, line, IA_ERR_FORMAT, "too many values", NULL, 0, NULL);
        switch (state) {
        case H_MAGIC:
            if (n != 2 || !ia__eqi(w[0], wl[0], "invanim-primitives"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "not a primitive model (no 'invanim-primitives 1' line)", NULL, 0, NULL);
            if (!ia__prim_int(w[1], wl[1], 1, 1000000, &v) || v != IA_PRIM_FILE_VERSION)
                return ia__prim_fail(err, line, IA_ERR_UNSUPPORTED, "unsupported version ", w[1], wl[1], NULL);
            state = H_BODY;
            continue;
        case H_BODY:
            if (n != 4 || !ia__eqi(w[0], wl[0], "body"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'body NODES SIGNATURE DIM'", NULL, 0, NULL);
            if (!ia__prim_int(w[1], wl[1], 1, INVANIM_MAX_JOINTS, &v))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad node count ", w[1], wl[1], NULL);
            m->njoints = (int)v;
            if (!ia__prim_hex(w[2], wl[2], &m->signature))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad signature ", w[2], wl[2], " (8 hex digits)");
            if (!ia__prim_int(w[3], wl[3], 1, 1000000, &v))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad feature count ", w[3], wl[3], NULL);
            if (v > INVANIM_PRIM_MAX_DIM)
                return ia__prim_fail(err, line, IA_ERR_CAPACITY, "more features than INVANIM_PRIM_MAX_DIM: ", w[3], wl[3], NULL);
            m->dim = (int)v;
            state = H_SAMPLES;
            continue;
        case H_SAMPLES:
            if (n != 2 || !ia__eqi(w[0], wl[0], "samples"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'samples M'", NULL, 0, NULL);
            if (!ia__prim_int(w[1], wl[1], 2, 1000000, &v))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad sample count ", w[1], wl[1], NULL);
            if (v > INVANIM_PRIM_SAMPLES)
                return ia__prim_fail(err, line, IA_ERR_CAPACITY, "more samples than INVANIM_PRIM_SAMPLES: ", w[1], wl[1], NULL);
            m->samples = (int)v;
            state = H_SEGMENT;
            continue;
        case H_SEGMENT:
            if (n != 4 || !ia__eqi(w[0], wl[0], "segment"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'segment SMOOTH MIN_FRAMES MIN_ACCEL'", NULL, 0, NULL);
            if (!ia__prim_int(w[1], wl[1], 0, 8, &v))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad smoothing radius ", w[1], wl[1], " (0..8)");
            m->seg.smooth = (int)v;
            if (!ia__prim_int(w[2], wl[2], 1, 100000, &v))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad minimum segment ", w[2], wl[2], NULL);
            m->seg.min_frames = (int)v;
            if (ia__parse_fix(w[3], wl[3], &m->seg.min_accel) || m->seg.min_accel < 0)
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad minimum acceleration ", w[3], wl[3], NULL);
            state = H_TEMPER;
            continue;
        case H_TEMPER:
            if (n != 2 || !ia__eqi(w[0], wl[0], "temper"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'temper T'", NULL, 0, NULL);
            if (ia__parse_fix(w[1], wl[1], &m->temper) || m->temper <= 0 || m->temper > IA_FIX(1024.0))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad temper ", w[1], wl[1], " (0 < T <= 1024)");
            state = H_OUTLIER;
            continue;
        case H_OUTLIER:
            if (n != 2 || !ia__eqi(w[0], wl[0], "outlier"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'outlier L'", NULL, 0, NULL);
            if (ia__parse_fix(w[1], wl[1], &m->outlier) || m->outlier > 0 || m->outlier < IA_FIX(-1000.0))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad outlier ", w[1], wl[1], " (-1000 <= L <= 0)");
            state = H_TEMPLATES;
            continue;
        case H_TEMPLATES:
            break;
        }
        if (want < 0) {
            ia_fix x;
            if (!ia__eqi(w[0], wl[0], "template"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'template', got ", w[0], wl[0], NULL);
            if (n != 5)
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'template SYMBOL EXAMPLES DUR_MEAN DUR_SD'", NULL, 0, NULL);
            if (m->ntemplates >= INVANIM_PRIM_MAX)
                return ia__prim_fail(err, line, IA_ERR_CAPACITY, "more templates than INVANIM_PRIM_MAX", NULL, 0, NULL);
            t = &m->t[m->ntemplates];
            if (!ia__prim_name_ok(w[1], wl[1]))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad symbol ", w[1], wl[1], " (letters, digits, _-.+)");
            ia__prim_copy_name(t->sym, w[1], wl[1]);
            if (!ia__prim_int(w[2], wl[2], 1, 100000000L, &v))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad example count ", w[2], wl[2], NULL);
            t->examples = (int)v;
            if (ia__parse_fix(w[3], wl[3], &x))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad duration mean ", w[3], wl[3], NULL);
            t->dur_mean = x;
            if (ia__parse_fix(w[4], wl[4], &x) || x < IA_PRIM_MIN_SD)
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "bad duration spread ", w[4], wl[4], " (>= 1/256)");
            t->dur_sd = x;
            want = 0;
            continue;
        }
        if (want == 2 * m->samples) {
            if (n != 1 || !ia__eqi(w[0], wl[0], "end"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "expected 'end', got ", w[0], wl[0], NULL);
            st = ia__prim_finish(m, t);
            if (st == IA_ERR_CAPACITY)
                return ia__prim_fail(err, line, st, "more symbols than INVANIM_PRIM_MAX", NULL, 0, NULL);
            if (st) return ia__prim_fail(err, line, st, "bad template", NULL, 0, NULL);
            m->ntemplates++;
            want = -1;
            continue;
        }
        {
            int is_sd = want >= m->samples, k = is_sd ? want - m->samples : want, i;
            ia_fix *dst = is_sd ? t->sd : t->mean;
            if (!ia__eqi(w[0], wl[0], is_sd ? "sd" : "mean"))
                return ia__prim_fail(err, line, IA_ERR_FORMAT, is_sd ? "expected 'sd', got " : "expected 'mean', got ", w[0], wl[0], NULL);
            if (!ia__prim_int(w[1], wl[1], 0, 1000000, &v) || v != k)
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "rows out of order: ", w[1], wl[1], NULL);
            if (n != m->dim + 2)
                return ia__prim_fail(err, line, IA_ERR_FORMAT, "wrong number of values (want DIM)", NULL, 0, NULL);
            for (i = 0; i < m->dim; i++) {
                ia_fix x;
                if (ia__parse_fix(w[i + 2], wl[i + 2], &x))
                    return ia__prim_fail(err, line, IA_ERR_FORMAT, "not a number: ", w[i + 2], wl[i + 2], NULL);
                if (is_sd && x < IA_PRIM_MIN_SD)
                    return ia__prim_fail(err, line, IA_ERR_FORMAT, "spread below 1/256: ", w[i + 2], wl[i + 2], NULL);
                dst[k * m->dim + i] = x;
            }
            want++;
        }
    }
    if (state != H_TEMPLATES)
        return ia__prim_fail(err, line, IA_ERR_TRUNCATED, "the header ends early", NULL, 0, NULL);
    if (want >= 0)
        return ia__prim_fail(err, line, IA_ERR_TRUNCATED, "the last template has no 'end'", NULL, 0, NULL);
    if (m->ntemplates == 0)
        return ia__prim_fail(err, line, IA_ERR_FORMAT, "no template", NULL, 0, NULL);
    return IA_OK;
}

static void ia__sb_hex32(ia__sb *b, uint32_t v)
{
    int i;
    for (i = 7; i >= 0; i--) ia__sb_putc(b, "0123456789abcdef"[(v >> (4 * i)) & 15]);
}

size_t ia_prim_write(const ia_prim_model *m, char *buf, size_t cap)
{
    ia__sb b;
    int ti, k, i, r;
    b.buf = buf; b.cap = cap; b.n = 0;
    if (!m) return ia__sb_end(&b);
    ia__sb_puts(&b, "invanim-primitives 1\n# invanim learn-primitives: per template, mean and sd of\n"
                    "# ln(duration s), then mean and sd of each resampled feature value\n");
    ia__sb_puts(&b, "body ");
    ia__sb_int(&b, m->njoints);
    ia__sb_putc(&b, ' ');
    ia__sb_hex32(&b, m->signature);
    ia__sb_putc(&b, ' ');
    ia__sb_int(&b, m->dim);
    ia__sb_puts(&b, "\nsamples ");
    ia__sb_int(&b, m->samples);
    ia__sb_puts(&b, "\nsegment ");
    ia__sb_int(&b, m->seg.smooth);
    ia__sb_putc(&b, ' ');
    ia__sb_int(&b, m->seg.min_frames);
    ia__sb_putc(&b, ' ');
    ia__sb_fix(&b, m->seg.min_accel);
    ia__sb_puts(&b, "\ntemper ");
    ia__sb_fix(&b, m->temper);
    ia__sb_puts(&b, "\noutlier ");
    ia__sb_fix(&b, m->outlier);
    ia__sb_putc(&b, '\n');
    for (ti = 0; ti < m->ntemplates; ti++) {
        const ia_prim_template *t = &m->t[ti];
        ia__sb_puts(&b, "template ");
        ia__sb_puts(&b, t->sym);
        ia__sb_putc(&b, ' ');
        ia__sb_int(&b, t->examples);
        ia__sb_putc(&b, ' ');
        ia__sb_fix(&b, t->dur_mean);
        ia__sb_putc(&b, ' ');
        ia__sb_fix(&b, t->dur_sd);
        ia__sb_putc(&b, '\n');
        for (r = 0; r < 2; r++)
            for (k = 0; k < m->samples; k++) {
                ia__sb_puts(&b, r ? "sd " : "mean ");
                ia__sb_int(&b, k);
                for (i = 0; i < m->dim; i++) {
                    ia__sb_putc(&b, ' ');
                    ia__sb_fix(&b, (r ? t->sd : t->mean)[k * m->dim + i]);
                }
                ia__sb_putc(&b, '\n');
            }
        ia__sb_puts(&b, "end\n");
    }
    return ia__sb_end(&b);
}

ia_status ia_prim_candidates(const ia_prim_model *m, const ia_fix *feat, int start, int end,
                             ia_fix fps, ia_cand *out)
{
    ia_fix sl[INVANIM_PRIM_MAX];
    int s;
    ia_status st;
    if (!out) return IA_ERR_ARG;
    st = ia_prim_loglik(m, feat, start, end, fps, NULL, sl);
    if (st) return st;
    {
        /* The outlier share: e^(max ll + outlier) added to every symbol. */
        ia_fix mx = -IA_FIX_MAX;
        ia_prob floor_p;
        for (s = 0; s < m->nsym; s++) mx = IA__MAX(mx, sl[s]);
        floor_p = ia_prob_exp(ia_fix_add(mx, m->outlier));
        for (s = 0; s < m->nsym; s++) {
            out[s].sym = ia_prim_symbol(m, s);
            out[s].like = ia_prob_add(ia_prob_exp(sl[s]), floor_p);
        }
    }
    return IA_OK;
}

/* ========================================================================
 * 16. The eigenplane: pose vectors, KL expansion, trajectories
 *
 * The paper's chapter 4.1: a pose needs 30 or more numbers, but the parts
 * move together, so the KL expansion (principal components) of many
 * motions' poses keeps their character in a few axes; on the two strongest
 * (the eigenplane) each kind of motion draws its own curve, recognised as
 * handwriting is: resampled by arc length, normalised, matched elastically.
 * ====================================================================== */

/* ---- pose vectors ---- */
ia_status ia_posevec_layout_default(const ia_skeleton *s, int max_dim, ia_posevec_layout *l)
{
    int nchild[INVANIM_MAX_JOINTS], height[INVANIM_MAX_JOINTS], depth[INVANIM_MAX_JOINTS];
    uint8_t in[INVANIM_MAX_JOINTS];
    int j, pelvis = 0, count = 0;
    if (!s || !l || s->njoints < 1 || max_dim < 3) return IA_ERR_ARG;
    if (max_dim > INVANIM_KL_MAX_DIM) max_dim = INVANIM_KL_MAX_DIM;
    for (j = 0; j < s->njoints; j++) { nchild[j] = 0; height[j] = 0; in[j] = 0; }
    for (j = 0; j < s->njoints; j++) {
        int p = s->j[j].parent;
        depth[j] = p < 0 ? 0 : depth[p] + 1;
        if (p >= 0 && !s->j[j].end_site) nchild[p]++;
    }
    for (j = s->njoints - 1; j > 0; j--) { /* children come after parents */
        int p = s->j[j].parent;
        if (!s->j[j].end_site && height[j] + 1 > height[p]) height[p] = height[j] + 1;
    }
    while (nchild[pelvis] == 1) { /* down a chain of single children */
        int next = -1;
        for (j = pelvis + 1; j < s->njoints; j++)
            if (s->j[j].parent == pelvis && !s->j[j].end_site) { next = j; break; }
        pelvis = next;
    }
    for (j = 0; j < s->njoints; j++) { /* the pelvis's subtree */
        int a = j;
        if (s->j[j].end_site || (!s->j[j].has_rot && j != pelvis)) continue;
        while (a >= 0 && a != pelvis) a = s->j[a].parent;
        if (a == pelvis) { in[j] = 1; count++; }
    }
    while (count * 3 > max_dim) { /* leave out the joints nearest the ends first */
        int drop = -1;
        for (j = 0; j < s->njoints; j++) {
            if (!in[j] || j == pelvis) continue;
            if (drop < 0 || height[j] < height[drop] || (height[j] == height[drop] && depth[j] >= depth[drop]))
                drop = j;
        }
        if (drop < 0) break;
        in[drop] = 0;
        count--;
    }
    l->pelvis = pelvis;
    l->has_ref = 0;
    l->njoints = 0;
    l->joint[l->njoints++] = (int16_t)pelvis;
    for (j = 0; j < s->njoints; j++)
        if (in[j] && j != pelvis) l->joint[l->njoints++] = (int16_t)j;
    l->dim = 3 * l->njoints;
    return IA_OK;
}

/* The heading rotation about the vertical: R_y(psi), or R_y(-psi) when
 * inverse (the same cosine and sine, the sine's sign swapped). */
static void ia__rot3_heading(ia_fix psi, int inverse, ia_rot3 *h)
{
    ia_unit c, sn;
#ifdef INVANIM_FLOAT
    c = cosf(psi);
    sn = sinf(psi);
#else
    c = ia_fix_cos(psi) * (1 << 14);
    sn = ia_fix_sin(psi) * (1 << 14);
#endif
    if (inverse) sn = -sn;
    ia_rot3_identity(h);
    h->m[0][0] = c; h->m[0][2] = sn;
    h->m[2][0] = -sn; h->m[2][2] = c;
}

void ia_posevec_rotations(const ia_skeleton *s, const ia_posevec_layout *l, const ia_pose *p, ia_rot3 *rot,
                          ia_fix *heading)
{
    ia_rot3 w, h;
    ia_fix psi, fx, fz;
    int j, a, chain[INVANIM_MAX_JOINTS], nc = 0;
    /* the pelvis's world rotation */
    for (a = l->pelvis; a >= 0; a = s->j[a].parent) chain[nc++] = a;
    ia_rot3_identity(&w);
    while (nc) ia_rot3_mul(&w, &p->rot[chain[--nc]], &w);
    /* heading of its local +Z on the ground (local +X if +Z is vertical) */
#ifdef INVANIM_FLOAT
#define IA__U2F(u) (u)
#else
#define IA__U2F(u) ((ia_fix)((u) >> 14))
#endif
    fx = IA__U2F(w.m[0][2]);
    fz = IA__U2F(w.m[2][2]);
    if (ia_fix_abs(fx) + ia_fix_abs(fz) < IA_FIX(0.05))
        psi = ia_fix_atan2(-IA__U2F(w.m[2][0]), IA__U2F(w.m[0][0]));
    else
        psi = ia_fix_atan2(fx, fz);
#undef IA__U2F
    if (heading) *heading = psi;
    ia__rot3_heading(psi, 1, &h); /* R_y(-psi) */
    ia_rot3_mul(&h, &w, &rot[0]);
    ia_rot3_orthonormalize(&rot[0]);
    for (j = 1; j < l->njoints; j++) rot[j] = p->rot[l->joint[j]];
}

/* ia_posevec, and the pelvis's heading in *heading (may be NULL). */
static void ia__posevec_heading(const ia_skeleton *s, const ia_posevec_layout *l, const ia_pose *p, ia_fix *v,
                                ia_fix *heading)
{
    ia_rot3 rot[INVANIM_MAX_JOINTS], t, rt;
    int j;
    ia_posevec_rotations(s, l, p, rot, heading);
    for (j = 0; j < l->njoints; j++) {
        ia_vec3 r;
        if (l->has_ref) {
            ia_rot3_transpose(&l->ref[j], &rt);
            ia_rot3_mul(&rt, &rot[j], &t);
            r = ia_rot3_to_rotvec(&t);
        } else {
            r = ia_rot3_to_rotvec(&rot[j]);
        }
        v[3 * j] = r.x; v[3 * j + 1] = r.y; v[3 * j + 2] = r.z;
    }
}

void ia_posevec(const ia_skeleton *s, const ia_posevec_layout *l, const ia_pose *p, ia_fix *v)
{
    ia__posevec_heading(s, l, p, v, NULL);
}

/* The position encoding: where each joint is relative to the pelvis, in
 * the pelvis's heading frame, over the body's size (the joint features of
 * the primitives section, section 15, by the layout's joints). */
ia_fix ia_posevec_size(const ia_skeleton *s, const ia_posevec_layout *l, const ia_xform *world)
{
    ia_fix best1[INVANIM_MAX_JOINTS], best2[INVANIM_MAX_JOINTS], diam = 0;
    uint8_t in[INVANIM_MAX_JOINTS];
    int j;
    if (!s || !l || !world || s->njoints < 1 || l->pelvis < 0 || l->pelvis >= s->njoints) return 0;
    for (j = 0; j < s->njoints; j++) {
        int p = s->j[j].parent;
        best1[j] = best2[j] = 0;
        in[j] = j == l->pelvis || (p >= 0 && p < j && in[p]);
    }
    for (j = s->njoints - 1; j >= 0; j--) { /* children come after parents */
        int p = s->j[j].parent;
        diam = IA__MAX(diam, ia_fix_add(best1[j], best2[j]));
        if (in[j] && j != l->pelvis && p >= 0) {
            ia_fix len = ia_fix_add(ia_vec3_norm(ia_vec3_sub(world[j].t, world[p].t)), best1[j]);
            if (len > best1[p]) { best2[p] = best1[p]; best1[p] = len; }
            else if (len > best2[p]) best2[p] = len;
        }
    }
    return diam;
}

void ia_posevec_positions(const ia_posevec_layout *l, const ia_xform *world, ia_fix heading, ia_fix size, ia_fix *v)
{
    ia_fix c = ia_fix_cos(heading), sn = ia_fix_sin(heading);
    int j;
    if (!l || !world || !v) return;
    if (size <= 0) size = IA_FIX_ONE;
    for (j = 1; j < l->njoints; j++) {
        ia_vec3 r = ia__prim_unyaw(ia_vec3_sub(world[l->joint[j]].t, world[l->pelvis].t), c, sn, size);
        v[3 * (j - 1)] = r.x; v[3 * (j - 1) + 1] = r.y; v[3 * (j - 1) + 2] = r.z;
    }
}

/* ---- KL expansion ---- */
ia_status ia_kl_train(const ia_fix *x, int n, int dim, int k, ia_kl *kl, void *work, size_t bytes)
{
    int64_t *csum, *sum;
    ia_fix *a, *ev, *evals;
    int i, j, r;
    ia_status st;
    int64_t cmax = 0;
    int t;
    if (!x || !kl || !work || n < 2 || dim < 1 || dim > INVANIM_KL_MAX_DIM || k < 1 || k > dim ||
        k > INVANIM_KL_MAX_AXES || n >= (1 << 21))
        return IA_ERR_ARG;
    if (bytes < IA_KL_WORK_BYTES(dim)) return IA_ERR_NOMEM;
    csum = (int64_t *)work;
    sum = csum + (size_t)dim * dim;
    a = (ia_fix *)(sum + dim);
    ev = a + (size_t)dim * dim;
    evals = ev + (size_t)dim * dim;
    memset(kl, 0, sizeof *kl);
    kl->dim = dim;
    kl->k = k;
#ifdef INVANIM_FLOAT
    (void)sum;
    for (i = 0; i < dim; i++) {
        double m = 0;
        for (r = 0; r < n; r++) m += x[(size_t)r * dim + i];
        kl->mean[i] = (ia_fix)(m / n);
    }
    for (i = 0; i < dim; i++)
        for (j = 0; j <= i; j++) {
            double c = 0;
            for (r = 0; r < n; r++)
                c += ((double)x[(size_t)r * dim + i] - kl->mean[i]) * ((double)x[(size_t)r * dim + j] - kl->mean[j]);
            a[(size_t)i * dim + j] = a[(size_t)j * dim + i] = (ia_fix)(c / n);
        }
    (void)csum; (void)cmax; (void)t;
    st = ia_sym_eigen(a, dim, evals, ev, 0);
    if (st != IA_OK) return st;
    for (i = 0; i < dim; i++) {
        double c = 0;
        for (r = 0; r < n; r++)
            c += ((double)x[(size_t)r * dim + i] - kl->mean[i]) * ((double)x[(size_t)r * dim + i] - kl->mean[i]);
        kl->total_var += (ia_fix)(c / n);
    }
    for (j = 0; j < k; j++) kl->var[j] = evals[j];
#else
    for (i = 0; i < dim; i++) sum[i] = 0;
    for (r = 0; r < n; r++)
        for (i = 0; i < dim; i++) {
            if (x[(size_t)r * dim + i] >= (1 << 20) || x[(size_t)r * dim + i] <= -(1 << 20)) return IA_ERR_ARG;
            sum[i] += x[(size_t)r * dim + i];
        }
    for (i = 0; i < dim; i++) /* mean, rounded to nearest */
        kl->mean[i] = (ia_fix)(sum[i] >= 0 ? (sum[i] + n / 2) / n : -((-sum[i] + n / 2) / n));
    /* centred products, exact: |x - mean| < 2^21 raw, products < 2^42, n < 2^21 */
    for (i = 0; i < dim; i++)
        for (j = 0; j <= i; j++) csum[(size_t)i * dim + j] = 0;
    for (r = 0; r < n; r++) {
        const ia_fix *row = x + (size_t)r * dim;
        for (i = 0; i < dim; i++) {
            int64_t di = (int64_t)row[i] - kl->mean[i];
            if (!di) continue;
            for (j = 0; j <= i; j++) csum[(size_t)i * dim + j] += di * ((int64_t)row[j] - kl->mean[j]);
        }
    }
    for (i = 0; i < dim; i++) { /* covariance in Q32: csum / n */
        for (j = 0; j <= i; j++) {
            int64_t c = csum[(size_t)i * dim + j] / n;
            csum[(size_t)i * dim + j] = c;
            if ((c < 0 ? -c : c) > cmax) cmax = c < 0 ? -c : c;
        }
    }
    {
        int64_t tv = 0;
        for (i = 0; i < dim; i++) tv += csum[(size_t)i * dim + i];
        kl->total_var = (ia_fix)ia__sat32(ia__rshift_round(tv, 16));
        /* scale so the largest entry is about 2^28 raw (4096), the solver's
         * best range, but the trace (the eigenvalues' sum, so at least the
         * largest) below 2^30 raw (16384): a covariance of nearly one rank
         * over many dims has an eigenvalue of dim times its largest entry,
         * which would pass Q16.16.  a = cov * 2^t in Q16 */
        t = 28 + 16 - ia__bits64((uint64_t)(cmax ? cmax : 1));
        if (tv > 0 && 30 + 16 - ia__bits64((uint64_t)tv) < t) t = 30 + 16 - ia__bits64((uint64_t)tv);
    }
    for (i = 0; i < dim; i++)
        for (j = 0; j <= i; j++) {
            int64_t c = csum[(size_t)i * dim + j];
            int sh = 16 - t; /* Q32 -> Q16 scaled by 2^t */
            int64_t v = sh > 0 ? ia__rshift_round(c, sh) : c * ((int64_t)1 << -sh);
            a[(size_t)i * dim + j] = a[(size_t)j * dim + i] = ia__sat32(v);
        }
    st = ia_sym_eigen(a, dim, evals, ev, 0);
    if (st != IA_OK) return st;
    for (j = 0; j < k; j++) { /* back to the data's units: / 2^t */
        int64_t e = evals[j] < 0 ? 0 : evals[j];
        kl->var[j] = t > 0 ? (ia_fix)ia__rshift_round(e, t) : ia__sat32(e * ((int64_t)1 << -t));
    }
#endif
    for (j = 0; j < k; j++) { /* axes as unit rows, largest component positive */
        int big = 0;
        for (i = 0; i < dim; i++) {
            kl->axis[j][i] = ev[(size_t)i * dim + j];
            if (ia_fix_abs(kl->axis[j][i]) > ia_fix_abs(kl->axis[j][big])) big = i;
        }
        if (kl->axis[j][big] < 0)
            for (i = 0; i < dim; i++) kl->axis[j][i] = -kl->axis[j][i];
    }
    return IA_OK;
}

void ia_kl_project(const ia_kl *kl, const ia_fix *x, int k, ia_fix *y)
{
    int i, j;
    for (j = 0; j < k && j < kl->k; j++) {
#ifdef INVANIM_FLOAT
        double acc = 0;
        for (i = 0; i < kl->dim; i++) acc += (double)kl->axis[j][i] * ((double)x[i] - kl->mean[i]);
        y[j] = (ia_fix)acc;
#else
        /* axes are unit rows: a component clamped to +-16 keeps each term
         * below 2^53 (|x - mean| < 2^32), any INVANIM_KL_MAX_DIM of them in
         * range */
        int64_t acc = 0;
        for (i = 0; i < kl->dim; i++) {
            int64_t a = kl->axis[j][i];
            if (a > ((int64_t)1 << 20)) a = (int64_t)1 << 20;
            if (a < -((int64_t)1 << 20)) a = -((int64_t)1 << 20);
            acc += a * ((int64_t)x[i] - kl->mean[i]);
        }
        y[j] = ia__sat32(ia__rshift_round(acc, 16));
#endif
    }
}

/* ---- trajectories ---- */
#ifdef INVANIM_FLOAT
static double ia__traj_seg(const ia_fix *a, const ia_fix *b, int dim)
{
    double s = 0;
    int d;
    for (d = 0; d < dim; d++) s += ((double)b[d] - a[d]) * ((double)b[d] - a[d]);
    return sqrt(s);
}
#else
/* |b - a| in raw Q16 units (differences past 16384 clamp; 8 squares of
 * at most 2^60 fit). */
static int64_t ia__traj_seg(const ia_fix *a, const ia_fix *b, int dim)
{
    uint64_t s = 0;
    int d;
    for (d = 0; d < dim; d++) {
        int64_t e = (int64_t)b[d] - a[d];
        if (e < 0) e = -e;
        if (e > ((int64_t)1 << 30)) e = (int64_t)1 << 30; /* 8 squares below 2^63 */
        s += (uint64_t)e * (uint64_t)e;
    }
    {
        /* rounded to nearest, so thousands of short segments add up without bias */
        uint64_t r = ia__isqrt64(s);
        return (int64_t)(s - r * r > r ? r + 1 : r);
    }
}
#endif

/* Resample by the arc length of the first arc dims (all dims
 * interpolated); a zero-length path is resampled evenly in time. */
static ia_status ia__traj_resample(const ia_fix *pts, int n, int dim, int arc, ia_fix time_weight, int m, ia_traj *out);

ia_status ia_traj_resample(const ia_fix *pts, int n, int dim, int m, ia_traj *out)
{
    int i, k, d;
    if (!pts || !out || n < 1 || m < 2 || m > INVANIM_TRAJ_POINTS || dim < 1 || dim > INVANIM_TRAJ_MAX_DIM)
        return IA_ERR_ARG;
    for (i = 1; i < n; i++)
        for (d = 0; d < dim; d++)
            if (pts[(size_t)i * dim + d] != pts[d]) return ia__traj_resample(pts, n, dim, dim, 0, m, out);
    out->n = m;
    out->dim = dim;
    for (k = 0; k < m; k++) /* every point the same */
        for (d = 0; d < dim; d++) out->p[k][d] = pts[d];
    return IA_OK;
}

/* Resampling by arc length on the first `arc` dims; with time_weight
 * (Q16, 0..1) each step's length is moved that far towards the mean step
 * (total / (n - 1)), so the points are spaced by a mix of arc length and
 * time: a pause or a small wiggle keeps a share of the points that pure
 * arc length would give to the big strokes around it. */
static ia_status ia__traj_resample(const ia_fix *pts, int n, int dim, int arc, ia_fix time_weight, int m, ia_traj *out)
{
    int i, k, d;
#ifdef INVANIM_FLOAT
    double total = 0, acc = 0, target, step, mean_step = 0, tw = time_weight;
#else
    int64_t total = 0, acc = 0, target, mean_step = 0, tw = time_weight;
#endif
    out->n = m;
    out->dim = dim;
    for (i = 1; i < n; i++) total += ia__traj_seg(pts + (size_t)(i - 1) * dim, pts + (size_t)i * dim, arc);
    for (d = 0; d < dim; d++) out->p[0][d] = pts[d];
    if (tw < 0) tw = 0;
#ifdef INVANIM_FLOAT
    if (tw > 1) tw = 1;
#else
    if (tw > 65536) tw = 65536;
#endif
    if (total == 0 || tw >= IA_FIX_ONE) { /* evenly in time */
        for (k = 1; k < m; k++) {
            int64_t at = (int64_t)k * (n - 1) * 65536 / (m - 1);
            int i0 = (int)(at >> 16);
            int32_t f = (int32_t)(at & 0xFFFF);
            if (i0 >= n - 1) { i0 = n - 2 < 0 ? 0 : n - 2; f = n > 1 ? 65536 : 0; }
            for (d = 0; d < dim; d++) {
#ifdef INVANIM_FLOAT
                double a = pts[(size_t)i0 * dim + d], b = n > 1 ? pts[(size_t)(i0 + 1) * dim + d] : a;
                out->p[k][d] = (ia_fix)(a + f / 65536.0 * (b - a));
#else
                int64_t a = pts[(size_t)i0 * dim + d], b = n > 1 ? pts[(size_t)(i0 + 1) * dim + d] : a;
                out->p[k][d] = ia__sat32(a + ia__rshift_round((int64_t)f * (b - a), 16));
#endif
            }
        }
        return IA_OK;
    }
    if (tw > 0) { /* the mixed lengths: their total, step by step as below */
        mean_step = total / (n - 1);
        total = 0;
        for (i = 1; i < n; i++) {
#ifdef INVANIM_FLOAT
            double len = ia__traj_seg(pts + (size_t)(i - 1) * dim, pts + (size_t)i * dim, arc);
            total += len + tw * (mean_step - len);
#else
            int64_t len = ia__traj_seg(pts + (size_t)(i - 1) * dim, pts + (size_t)i * dim, arc);
            total += len + ((tw * (mean_step - len)) >> 16); /* steps < 2^32, tw <= 2^16 */
#endif
        }
    }
#ifdef INVANIM_FLOAT
    step = total / (m - 1);
#endif
    /* walk the segments, emitting point k where the arc length reaches
     * k / (m - 1) of the total */
    k = 1;
    for (i = 1; i < n && k < m - 1; i++) {
        const ia_fix *a = pts + (size_t)(i - 1) * dim, *b = pts + (size_t)i * dim;
#ifdef INVANIM_FLOAT
        double len = ia__traj_seg(a, b, arc);
        if (tw > 0) len += tw * (mean_step - len);
        while (k < m - 1 && (target = step * k) <= acc + len) {
            double f = len > 0 ? (target - acc) / len : 0;
            for (d = 0; d < dim; d++) out->p[k][d] = (ia_fix)(a[d] + f * ((double)b[d] - a[d]));
            k++;
        }
#else
        int64_t len = ia__traj_seg(a, b, arc);
        if (tw > 0) len += (tw * (mean_step - len)) >> 16;
        while (k < m - 1 && (target = (total * k + (m - 1) / 2) / (m - 1)) <= acc + len) {
            int32_t f = len > 0 ? ia__div64_q16(target - acc, len) : 0; /* Q16 in [0, 1] */
            for (d = 0; d < dim; d++)
                out->p[k][d] = ia__sat32((int64_t)a[d] + ia__rshift_round((int64_t)f * ((int64_t)b[d] - a[d]), 16));
            k++;
        }
#endif
        acc += len;
    }
    for (; k < m; k++) /* the last point (and any left by rounding) */
        for (d = 0; d < dim; d++) out->p[k][d] = pts[(size_t)(n - 1) * dim + d];
    return IA_OK;
}

ia_fix ia_traj_normalize(ia_traj *t)
{
    int i, d;
    ia_fix r;
    if (!t || t->n < 1) return 0;
    for (d = 0; d < t->dim; d++) {
#ifdef INVANIM_FLOAT
        double s = 0;
#else
        int64_t s = 0;
#endif
        ia_fix c;
        for (i = 0; i < t->n; i++) s += t->p[i][d];
        c = (ia_fix)(s / t->n);
        for (i = 0; i < t->n; i++) t->p[i][d] -= c;
    }
#ifdef INVANIM_FLOAT
    {
        double s = 0;
        for (i = 0; i < t->n; i++)
            for (d = 0; d < t->dim; d++) s += (double)t->p[i][d] * t->p[i][d];
        r = (ia_fix)sqrt(s / t->n);
        if (r > 0)
            for (i = 0; i < t->n; i++)
                for (d = 0; d < t->dim; d++) t->p[i][d] /= r;
    }
#else
    {
        uint64_t s = 0;
        for (i = 0; i < t->n; i++)
            for (d = 0; d < t->dim; d++) {
                int64_t v = t->p[i][d];
                s += (uint64_t)(v * v) >> 6; /* |v| < 2^31: 64 points x 8 dims fit */
            }
        r = (ia_fix)ia__isqrt64((s / (uint64_t)t->n) << 6);
        if (r > 0)
            for (i = 0; i < t->n; i++)
                for (d = 0; d < t->dim; d++) t->p[i][d] = ia__div64_q16(t->p[i][d], r);
    }
#endif
    return r;
}

ia_fix ia_traj_dist(const ia_traj *a, const ia_traj *b)
{
    int i;
#ifdef INVANIM_FLOAT
    double s = 0;
    for (i = 0; i < a->n; i++) s += ia__traj_seg(a->p[i], b->p[i], a->dim);
    return (ia_fix)(s / a->n);
#else
    int64_t s = 0;
    for (i = 0; i < a->n; i++) s += ia__traj_seg(a->p[i], b->p[i], a->dim);
    return (ia_fix)(s / a->n);
#endif
}

ia_fix ia_traj_dtw(const ia_traj *a, const ia_traj *b, int band)
{
    /* cost and path length of the best alignment ending at (i, j) */
#ifdef INVANIM_FLOAT
    double c0[INVANIM_TRAJ_POINTS + 1], c1[INVANIM_TRAJ_POINTS + 1];
    const double inf = 1e300;
#else
    int64_t c0[INVANIM_TRAJ_POINTS + 1], c1[INVANIM_TRAJ_POINTS + 1];
    const int64_t inf = INT64_MAX / 4;
#endif
    int l0[INVANIM_TRAJ_POINTS + 1], l1[INVANIM_TRAJ_POINTS + 1];
    int i, j, n = a->n, m = b->n;
    if (band < 0) band = n + m;
    for (j = 0; j <= m; j++) { c0[j] = inf; l0[j] = 0; }
    c0[0] = 0;
    for (i = 1; i <= n; i++) {
        c1[0] = inf;
        l1[0] = 0;
        for (j = 1; j <= m; j++) {
            int dj = i * m / n - j; /* the band follows the diagonal of unequal lengths */
            if (dj < 0) dj = -dj;
            if (dj > band) { c1[j] = inf; l1[j] = 0; continue; }
            {
#ifdef INVANIM_FLOAT
                double best = c0[j - 1], d = ia__traj_seg(a->p[i - 1], b->p[j - 1], a->dim);
#else
                int64_t best = c0[j - 1], d = ia__traj_seg(a->p[i - 1], b->p[j - 1], a->dim);
#endif
                int bl = l0[j - 1];
                if (c0[j] < best || (c0[j] == best && l0[j] > bl)) { best = c0[j]; bl = l0[j]; }
                if (c1[j - 1] < best || (c1[j - 1] == best && l1[j - 1] > bl)) { best = c1[j - 1]; bl = l1[j - 1]; }
                c1[j] = best >= inf ? inf : best + d;
                l1[j] = bl + 1;
            }
        }
        memcpy(c0, c1, sizeof c0);
        memcpy(l0, l1, sizeof l0);
    }
    if (c0[m] >= inf || !l0[m]) return IA_FIX_MAX;
    return (ia_fix)(c0[m] / l0[m]);
}

/* ---- trajectory recognition ---- */
void ia_match_default_params(ia_match_params *p)
{
    if (!p) return;
    p->points = 32;
    p->band = 4;
    p->dir_weight = IA_FIX(0.05);
    p->shape = 0;
    p->time_weight = 0;
}

ia_status ia_rec_prepare(const ia_fix *pts, int n, int dim, const ia_match_params *mp, ia_rec_traj *out)
{
    static const ia_match_params def = {32, 4, IA_FIX(0.05), 0, 0};
    ia_traj t;
    ia_status st;
    int i, d, sh;
    ia_fix lo[INVANIM_TRAJ_MAX_DIM], hi[INVANIM_TRAJ_MAX_DIM], ext_max = 0;
    if (!out) return IA_ERR_ARG;
    if (!mp) mp = &def;
    sh = mp->shape > 0 && mp->shape < dim ? mp->shape : dim;
    if (!pts || n < 1 || mp->points < 2 || mp->points > INVANIM_TRAJ_POINTS || dim < 1 || dim > INVANIM_TRAJ_MAX_DIM)
        return IA_ERR_ARG;
    st = ia__traj_resample(pts, n, dim, sh, mp->time_weight, mp->points, &t);
    if (st != IA_OK) return st;
    out->n = t.n;
    out->dim = dim;
    for (d = 0; d < dim; d++) {
#ifdef INVANIM_FLOAT
        double s = 0;
#else
        int64_t s = 0;
#endif
        ia_fix c;
        if (d >= sh) { /* a channel: as it is */
            for (i = 0; i < t.n; i++) { out->p[i][d] = t.p[i][d]; out->d[i][d] = 0; }
            continue;
        }
        for (i = 0; i < t.n; i++) s += t.p[i][d];
        c = (ia_fix)(s / t.n);
#ifdef INVANIM_FLOAT
        lo[d] = hi[d] = t.p[0][d] - c;
        for (i = 0; i < t.n; i++) {
            t.p[i][d] -= c;
#else
        /* centred values and extents saturate (a path spanning more than
         * Q16.16 holds; its shape is then the clamped one's) */
        lo[d] = hi[d] = ia__sat32((int64_t)t.p[0][d] - c);
        for (i = 0; i < t.n; i++) {
            t.p[i][d] = ia__sat32((int64_t)t.p[i][d] - c);
#endif
            if (t.p[i][d] < lo[d]) lo[d] = t.p[i][d];
            if (t.p[i][d] > hi[d]) hi[d] = t.p[i][d];
        }
#ifdef INVANIM_FLOAT
        if (hi[d] - lo[d] > ext_max) ext_max = hi[d] - lo[d];
#else
        if (ia__sat32((int64_t)hi[d] - lo[d]) > ext_max) ext_max = ia__sat32((int64_t)hi[d] - lo[d]);
#endif
    }
    for (d = 0; d < sh; d++) {
#ifdef INVANIM_FLOAT
        ia_fix ext = hi[d] - lo[d], sc;
#else
        ia_fix ext = ia__sat32((int64_t)hi[d] - lo[d]), sc;
#endif
        if (ext < ext_max / 64) ext = ext_max / 64;
#ifdef INVANIM_FLOAT
        sc = (ia_fix)sqrt((double)ext * ext_max);
        for (i = 0; i < t.n; i++) out->p[i][d] = sc > 0 ? t.p[i][d] / sc : 0;
#else
        sc = (ia_fix)ia__isqrt64((uint64_t)ext * (uint64_t)ext_max);
        for (i = 0; i < t.n; i++) out->p[i][d] = sc > 0 ? ia__div64_q16(t.p[i][d], sc) : 0;
#endif
    }
    for (i = 0; i < t.n; i++) { /* unit directions of the shape, forward differences */
        int a = i < t.n - 1 ? i : t.n - 2;
#ifdef INVANIM_FLOAT
        double s2 = 0, r;
        for (d = 0; d < sh; d++) s2 += ((double)out->p[a + 1][d] - out->p[a][d]) * ((double)out->p[a + 1][d] - out->p[a][d]);
        r = sqrt(s2);
        for (d = 0; d < sh; d++) out->d[i][d] = r > 0 ? (ia_fix)((out->p[a + 1][d] - out->p[a][d]) / r) : 0;
#else
        uint64_t s2 = 0;
        uint32_t r;
        for (d = 0; d < sh; d++) {
            int64_t e = (int64_t)out->p[a + 1][d] - out->p[a][d];
            s2 += (uint64_t)(e * e); /* normalised points: |e| < 2^20 */
        }
        r = ia__isqrt64(s2);
        for (d = 0; d < sh; d++)
            out->d[i][d] = r ? ia__div64_q16((int64_t)out->p[a + 1][d] - out->p[a][d], r) : 0;
#endif
    }
    return IA_OK;
}

/* The symmetric DP over (p, d) arrays with row strides. */
static ia_fix ia__rec_dp(const ia_fix *ap, const ia_fix *ad, int as, int n, const ia_fix *bp, const ia_fix *bd,
                         int bs, int m, int dim, const ia_match_params *mp)
{
#ifdef INVANIM_FLOAT
    double g0[INVANIM_TRAJ_POINTS], g1[INVANIM_TRAJ_POINTS];
    const double inf = 1e300;
    double w = mp->dir_weight;
#else
    int64_t g0[INVANIM_TRAJ_POINTS], g1[INVANIM_TRAJ_POINTS];
    const int64_t inf = INT64_MAX / 4, cap = inf - 1; /* sums saturate at cap (scores past 2^38: IA_FIX_MAX) */
    int64_t w = mp->dir_weight < 0 ? 0 : mp->dir_weight;
#endif
    int i, j, k;
    int64_t band = mp->band < 0 ? -1 : (int64_t)mp->band * (n > 1 ? n - 1 : 1);
    for (i = 0; i < n; i++) {
        for (j = 0; j < m; j++) {
            int64_t off = (int64_t)i * (m - 1) - (int64_t)j * (n - 1);
#ifdef INVANIM_FLOAT
            double c = 0, cd = 0, best;
#else
            int64_t c = 0, cd = 0, best; /* squares of differences < 2^18: Q32 sums < 2^40 */
#endif
            if (band >= 0 && (off < 0 ? -off : off) > band) { g1[j] = inf; continue; }
            for (k = 0; k < dim; k++) {
#ifdef INVANIM_FLOAT
                double e = (double)ap[i * as + k] - bp[j * bs + k], f = (double)ad[i * as + k] - bd[j * bs + k];
#else
                /* points within +-IA_REC_MAX_VALUE differ by at most 2^29 raw and
                 * unit directions by 2^17: exact; past that clamped (the
                 * distance then saturates), so 8 squares stay below 2^61 */
                int64_t e = (int64_t)ap[i * as + k] - bp[j * bs + k], f = (int64_t)ad[i * as + k] - bd[j * bs + k];
                if (e > ((int64_t)1 << 29)) e = (int64_t)1 << 29;
                if (e < -((int64_t)1 << 29)) e = -((int64_t)1 << 29);
                if (f > ((int64_t)1 << 18)) f = (int64_t)1 << 18;
                if (f < -((int64_t)1 << 18)) f = -((int64_t)1 << 18);
#endif
                c += e * e;
                cd += f * f;
            }
#ifdef INVANIM_FLOAT
            c += w * cd;
#else
            c += (w * (cd >> 8)) >> 8; /* w (Q16, < 2^31) times cd >> 8 (< 2^31): < 2^62 */
            if (c > cap / 2) c = cap / 2;
#endif
            if (i == 0 && j == 0) { g1[0] = 2 * c; continue; }
            best = inf;
            if (i > 0 && g0[j] < inf && g0[j] + c < best) best = g0[j] + c;
            if (i > 0 && j > 0 && g0[j - 1] < inf && g0[j - 1] + 2 * c < best) best = g0[j - 1] + 2 * c;
            if (j > 0 && g1[j - 1] < inf && g1[j - 1] + c < best) best = g1[j - 1] + c;
#ifndef INVANIM_FLOAT
            if (best < inf && best > cap) best = cap;
#endif
            g1[j] = best;
        }
        memcpy(g0, g1, sizeof g0);
    }
    if (g0[m - 1] >= inf) return IA_FIX_MAX;
#ifdef INVANIM_FLOAT
    return (ia_fix)(g0[m - 1] / (n + m));
#else
    return ia__sat32(ia__rshift_round(g0[m - 1] / (n + m), 16)); /* Q32 -> Q16 */
#endif
}

ia_fix ia_rec_match(const ia_rec_traj *a, const ia_rec_traj *b, const ia_match_params *mp)
{
    static const ia_match_params def = {32, 4, IA_FIX(0.05), 0, 0};
    if (!a || !b || a->dim != b->dim || a->n < 1 || b->n < 1) return IA_FIX_MAX;
    return ia__rec_dp(&a->p[0][0], &a->d[0][0], INVANIM_TRAJ_MAX_DIM, a->n, &b->p[0][0], &b->d[0][0],
                      INVANIM_TRAJ_MAX_DIM, b->n, a->dim, mp ? mp : &def);
}

void ia_rec_model_init(ia_rec_model *m, ia_rec_kind kind, int dim, const ia_match_params *mp)
{
    if (!m) return;
    memset(m, 0, sizeof *m);
    m->kind = kind;
    m->dim = dim;
    if (mp) m->match = *mp; else ia_match_default_params(&m->match);
    m->reject = IA_FIX_MAX;
}

int ia_rec_class(ia_rec_model *m, const char *label)
{
    int i;
    size_t n;
    if (!m || !label || !*label) return -1;
    n = ia__strlen(label);
    if (n >= IA_REC_LABEL) return -1;
    for (i = 0; i < (int)n; i++) /* one word of printable bytes: the model file's `class LABEL` line */
        if ((unsigned char)label[i] <= ' ' || label[i] == 0x7f) return -1;
    for (i = 0; i < m->nclass; i++)
        if (!memcmp(m->label[i], label, n + 1)) return i;
    if (m->nclass >= INVANIM_REC_MAX_CLASSES) return -1;
    memcpy(m->label[m->nclass], label, n + 1);
    return m->nclass++;
}

/* v within [lo / g, hi * g] (a bound of 0 is not tested). */
static int ia__in_range(ia_fix v, ia_fix lo, ia_fix hi, ia_fix g)
{
#ifdef INVANIM_FLOAT
    return !(hi > 0 && v > hi * g) && !(lo > 0 && v * g < lo);
#else
    return !(hi > 0 && (int64_t)v * 65536 > (int64_t)hi * g) && !(lo > 0 && (int64_t)v * g < (int64_t)lo * 65536);
#endif
}

int ia_rec_gate(const ia_rec_model *m, int cls, int frames, ia_fix aspect, ia_fix height)
{
    ia_fix g;
    if (!m || cls < 0 || cls >= m->nclass || m->gate <= 0) return 1;
    g = m->gate;
#ifdef INVANIM_FLOAT
    if (m->max_frames[cls] > 0 && frames > m->max_frames[cls] * g) return 0;
    if (m->min_frames[cls] > 0 && frames * g < m->min_frames[cls]) return 0;
#else
    if (m->max_frames[cls] > 0 && (int64_t)frames * 65536 > (int64_t)m->max_frames[cls] * g) return 0;
    if (m->min_frames[cls] > 0 && (int64_t)frames * g < (int64_t)m->min_frames[cls] * 65536) return 0;
#endif
    return ia__in_range(aspect, m->min_aspect[cls], m->max_aspect[cls], g) &&
           ia__in_range(height, m->min_height[cls], m->max_height[cls], g);
}

int ia_rec_find_class(const ia_rec_model *m, const char *label)
{
    int i;
    size_t n;
    if (!m || !label || !*label) return -1;
    n = ia__strlen(label);
    if (n >= IA_REC_LABEL) return -1;
    for (i = 0; i < m->nclass; i++)
        if (!memcmp(m->label[i], label, n + 1)) return i;
    return -1;
}

static size_t ia__rec_tsize(const ia_rec_model *m) { return (size_t)m->match.points * (size_t)m->dim * 2; }

ia_status ia_rec_add_template(ia_rec_model *m, int cls, const ia_rec_traj *t)
{
    size_t sz, at;
    int i, d;
    if (!m || !t || cls < 0 || cls >= m->nclass || t->dim != m->dim || t->n != m->match.points) return IA_ERR_ARG;
    sz = ia__rec_tsize(m);
    at = (size_t)m->ntempl * sz;
    if (m->ntempl >= INVANIM_REC_MAX_TEMPLATES || at + sz > INVANIM_REC_MAX_VALUES) return IA_ERR_CAPACITY;
    for (i = 0; i < t->n; i++)
        for (d = 0; d < t->dim; d++) {
            m->tval[at + (size_t)i * t->dim + d] = t->p[i][d];
            m->tval[at + sz / 2 + (size_t)i * t->dim + d] = t->d[i][d];
        }
    m->tclass[m->ntempl++] = (uint8_t)cls;
    return IA_OK;
}

/* The decision from every class's distance (r->best): the nearest of the
 * classes allowed (all when allowed is NULL), its relative score, the
 * runner-up, and the rejection. */
static void ia__rec_finish(const ia_rec_model *m, ia_rec_result *r, const uint8_t *allowed)
{
    int c, none = ia_rec_find_class(m, IA_REC_NONE);
    r->nearest = -1;
    for (c = 0; c < m->nclass; c++)
        if ((!allowed || allowed[c]) && (r->nearest < 0 || r->best[c] < r->best[r->nearest])) r->nearest = c;
    if (r->nearest < 0) { /* nothing allowed */
        r->nearest = 0;
        r->score = r->relative = r->second = IA_FIX_MAX;
        r->cls = -1;
        return;
    }
    r->score = r->best[r->nearest];
    r->second = IA_FIX_MAX;
    for (c = 0; c < m->nclass; c++)
        if (c != r->nearest && (!allowed || allowed[c]) && r->best[c] < r->second) r->second = r->best[c];
    r->relative = IA_FIX_MAX;
    if (m->spread[r->nearest] > 0 && r->score < IA_FIX_MAX) {
        int64_t q = ((int64_t)r->score << 16) / m->spread[r->nearest];
        r->relative = q > IA_FIX_MAX ? IA_FIX_MAX : (ia_fix)q;
    }
#ifdef INVANIM_FLOAT
    if (m->spread[r->nearest] > 0 && r->score < IA_FIX_MAX) r->relative = r->score / m->spread[r->nearest];
#endif
    if (r->score >= IA_FIX_MAX || r->nearest == none)
        r->cls = -1; /* nothing, or nearest to the negative examples */
    else if (m->reject_relative)
        r->cls = r->relative <= m->reject ? r->nearest : -1;
    else
        r->cls = r->score <= m->reject ? r->nearest : -1;
}

void ia_rec_gate_result(const ia_rec_model *m, ia_rec_result *r, int frames, ia_fix aspect, ia_fix height)
{
    uint8_t allowed[INVANIM_REC_MAX_CLASSES];
    int c;
    if (!m || !r || m->gate <= 0) return;
    for (c = 0; c < m->nclass; c++) allowed[c] = (uint8_t)ia_rec_gate(m, c, frames, aspect, height);
    c = ia_rec_find_class(m, IA_REC_NONE);
    if (c >= 0) allowed[c] = 1; /* the negative examples always count */
    ia__rec_finish(m, r, allowed);
}

ia_status ia_rec_classify(const ia_rec_model *m, const ia_rec_traj *t, ia_rec_result *r)
{
    ia_fix best[INVANIM_REC_MAX_CLASSES];
    int i, c;
    size_t sz;
    if (!m || !t || !r || t->dim != m->dim || m->nclass < 1) return IA_ERR_ARG;
    sz = ia__rec_tsize(m);
    for (c = 0; c < m->nclass; c++) best[c] = IA_FIX_MAX;
    for (i = 0; i < m->ntempl; i++) {
        const ia_fix *tp = m->tval + (size_t)i * sz;
        ia_fix s = ia__rec_dp(&t->p[0][0], &t->d[0][0], INVANIM_TRAJ_MAX_DIM, t->n, tp, tp + sz / 2, m->dim,
                              m->match.points, ia_rec_score_dim(m), &m->match);
        if (s < best[m->tclass[i]]) best[m->tclass[i]] = s;
    }
    ia_rec_size_filter(m, t, best);
    for (c = 0; c < INVANIM_REC_MAX_CLASSES; c++) r->best[c] = c < m->nclass ? best[c] : IA_FIX_MAX;
    ia__rec_finish(m, r, NULL);
    return IA_OK;
}

/* Each class's mean over its templates of the distance to the nearest
 * template of the same class (other = 0: leave-one-out) or of any other
 * class (other = 1: the margin) into spread[]; 0 where there is none. */
static void ia__rec_nearest_means(ia_rec_model *m, int other)
{
    size_t sz;
    int c, i, j;
    if (!m) return;
    sz = ia__rec_tsize(m);
    for (c = 0; c < m->nclass; c++) {
#ifdef INVANIM_FLOAT
        double sum = 0;
#else
        int64_t sum = 0;
#endif
        int cnt = 0;
        for (i = 0; i < m->ntempl; i++) {
            ia_fix best = IA_FIX_MAX;
            const ia_fix *tp = m->tval + (size_t)i * sz;
            if (m->tclass[i] != c) continue;
            for (j = 0; j < m->ntempl; j++) {
                const ia_fix *tq = m->tval + (size_t)j * sz;
                ia_fix s;
                if (other ? m->tclass[j] == c : (j == i || m->tclass[j] != c)) continue;
                s = ia__rec_dp(tp, tp + sz / 2, m->dim, m->match.points, tq, tq + sz / 2, m->dim, m->match.points,
                               ia_rec_score_dim(m), &m->match);
                if (s < best) best = s;
            }
            if (best < IA_FIX_MAX) { sum += best; cnt++; }
        }
        m->spread[c] = cnt ? (ia_fix)(sum / cnt) : 0;
        if (cnt && m->spread[c] <= 0) m->spread[c] = IA_FIX_EPS;
    }
}

void ia_rec_compute_spreads(ia_rec_model *m) { ia__rec_nearest_means(m, 0); }

void ia_rec_compute_margins(ia_rec_model *m) { ia__rec_nearest_means(m, 1); }

/* The pelvis's forward speed at frame f (frame 0 copies frame 1): (R_y(-psi)
 * d).z = sin(psi) dx + cos(psi) dz.  Fixed build: in 64 bits, exact, so a
 * root that moves 32768 units or more between frames (a difference past
 * Q16.16) still gives its speed. */
#ifdef INVANIM_FLOAT
static double ia__rec_speed(const ia_fix *heading, const ia_vec3 *pos, int n, int f)
{
    int a = f ? f : (n > 1 ? 1 : 0);
    ia_fix dx = a ? pos[a].x - pos[a - 1].x : 0, dz = a ? pos[a].z - pos[a - 1].z : 0;
    return ia_fix_add(ia_fix_mul(ia_fix_sin(heading[a]), dx), ia_fix_mul(ia_fix_cos(heading[a]), dz));
}
#else
static int64_t ia__rec_speed(const ia_fix *heading, const ia_vec3 *pos, int n, int f)
{
    int a = f ? f : (n > 1 ? 1 : 0);
    int64_t dx, dz;
    if (!a) return 0;
    dx = (int64_t)pos[a].x - pos[a - 1].x;
    dz = (int64_t)pos[a].z - pos[a - 1].z;
    return ia__rshift_round(ia_fix_sin(heading[a]) * dx, 16) + ia__rshift_round(ia_fix_cos(heading[a]) * dz, 16);
}

/* round(v * s / 2^16), saturated to Q16.16 (no 64-bit overflow for any v). */
static ia_fix ia__rec_scale(int64_t v, ia_fix s)
{
    int64_t as = s < 0 ? -(int64_t)s : s;
    if (as && (v > (INT64_MAX >> 1) / as || v < -((INT64_MAX >> 1) / as)))
        return (v > 0) == (s > 0) ? IA_FIX_MAX : -IA_FIX_MAX;
    return ia__sat32(ia__rshift_round(v * s, 16));
}
#endif

void ia_rec_motion_channels(const ia_rec_model *m, const ia_fix *heading, const ia_vec3 *pos, int n, ia_fix *out,
                            int stride)
{
    int f, k;
#ifdef INVANIM_FLOAT
    double unwrap = 0, prev = 0, acc = 0;
#else
    int64_t unwrap = 0, prev = 0, acc = 0;
#endif
    if (!m || !heading || !pos || !out || n < 1) return;
    for (f = 0; f < n; f++) { /* heading turned since frame 0, unwrapped */
#ifdef INVANIM_FLOAT
        double h = heading[f], d = f ? h - prev : 0, v;
        while (d > 3.14159265358979) d -= 6.28318530717959;
        while (d < -3.14159265358979) d += 6.28318530717959;
        unwrap += d;
        prev = h;
        v = unwrap * m->motion_scale[0];
        out[(size_t)f * stride] = (ia_fix)(v > 4 ? 4 : v < -4 ? -4 : v);
#else
        int64_t h = heading[f], d = f ? h - prev : 0, v;
        while (d > IA_FIX_PI) d -= 2 * (int64_t)IA_FIX_PI;
        while (d < -IA_FIX_PI) d += 2 * (int64_t)IA_FIX_PI;
        unwrap += d;
        prev = h;
        v = ia__rec_scale(unwrap, m->motion_scale[0]);
        out[(size_t)f * stride] = (ia_fix)(v > IA_FIX(4) ? IA_FIX(4) : v < -IA_FIX(4) ? -IA_FIX(4) : v);
#endif
    }
    /* the forward speed's centred 15-frame mean (edges repeated), less the
     * mean speed, scaled; the speeds computed as the window slides */
    for (k = -7; k <= 7; k++) acc += ia__rec_speed(heading, pos, n, k < 0 ? 0 : k >= n ? n - 1 : k);
    for (f = 0; f < n; f++) {
        int gout = f - 7 < 0 ? 0 : f - 7, gin = f + 8 > n - 1 ? n - 1 : f + 8;
#ifdef INVANIM_FLOAT
        out[(size_t)f * stride + 1] = (ia_fix)((acc / 15 - m->motion_mean_speed) * m->motion_scale[1]);
#else
        out[(size_t)f * stride + 1] =
            ia__rec_scale((acc >= 0 ? acc + 7 : acc - 7) / 15 - m->motion_mean_speed, m->motion_scale[1]);
#endif
        acc += ia__rec_speed(heading, pos, n, gin);
        acc -= ia__rec_speed(heading, pos, n, gout);
    }
}

ia_status ia_rec_pose_layout(const ia_rec_model *m, const ia_skeleton *s, ia_posevec_layout *l)
{
    int i, j;
    if (!m || !s || !l || m->kind != IA_REC_POSES || m->njoints < 1) return IA_ERR_ARG;
    l->njoints = m->njoints;
    l->dim = 3 * m->njoints;
    for (i = 0; i < m->njoints; i++) {
        for (j = 0; j < s->njoints; j++)
            if (!s->j[j].end_site && !memcmp(s->j[j].name, m->joint[i], ia__strlen(m->joint[i]) + 1)) break;
        if (j == s->njoints) return IA_ERR_FORMAT;
        l->joint[i] = (int16_t)j;
        ia_rot3_from_rotvec(&l->ref[i], m->ref[i]);
    }
    l->has_ref = 1;
    l->pelvis = l->joint[0];
    return IA_OK;
}

/* ---- the model file ---- */
/* `NAME lo hi lo hi ...`, a pair a class, unless every pair is 0. */
static void ia__sb_ranges(ia__sb *b, const char *name, const ia_fix *lo, const ia_fix *hi, int n)
{
    int i;
    for (i = 0; i < n && !lo[i] && !hi[i]; i++) {}
    if (i == n) return;
    ia__sb_puts(b, name);
    for (i = 0; i < n; i++) {
        ia__sb_putc(b, ' '); ia__sb_fix(b, lo[i]);
        ia__sb_putc(b, ' '); ia__sb_fix(b, hi[i]);
    }
    ia__sb_putc(b, '\n');
}

size_t ia_rec_model_write(const ia_rec_model *m, char *buf, size_t cap)
{
    ia__sb b;
    int i, j, d;
    size_t sz;
    b.buf = buf; b.cap = buf ? cap : 0; b.n = 0;
    if (!m) return 0;
    sz = ia__rec_tsize(m);
    ia__sb_puts(&b, "invanim-model 1\nkind ");
    ia__sb_puts(&b, m->kind == IA_REC_POSES ? "poses" : m->kind == IA_REC_FLOW ? "flow" : "strokes");
    ia__sb_puts(&b, "\ndim ");
    ia__sb_int(&b, m->dim);
    ia__sb_puts(&b, "\nmatch ");
    ia__sb_int(&b, m->match.points);
    ia__sb_putc(&b, ' ');
    ia__sb_int(&b, m->match.band);
    ia__sb_putc(&b, ' ');
    ia__sb_fix(&b, m->match.dir_weight);
    ia__sb_putc(&b, ' ');
    ia__sb_int(&b, m->match.shape);
    if (m->match.time_weight) { ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->match.time_weight); }
    ia__sb_puts(&b, "\nreject ");
    if (m->reject == IA_FIX_MAX) ia__sb_puts(&b, "none");
    else {
        if (m->reject_relative) ia__sb_puts(&b, "relative ");
        ia__sb_fix(&b, m->reject);
    }
    ia__sb_putc(&b, '\n');
    if (m->kind == IA_REC_POSES) {
        ia__sb_puts(&b, "joints ");
        ia__sb_int(&b, m->njoints);
        ia__sb_putc(&b, '\n');
        for (i = 0; i < m->njoints; i++) { ia__sb_puts(&b, m->joint[i]); ia__sb_putc(&b, '\n'); }
        if (m->encoding == IA_REC_POSITIONS) ia__sb_puts(&b, "encoding positions\n");
        ia__sb_puts(&b, "reference");
        for (i = 0; i < m->njoints; i++) {
            ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->ref[i].x);
            ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->ref[i].y);
            ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->ref[i].z);
        }
        ia__sb_putc(&b, '\n');
    }
    if (m->kind == IA_REC_FLOW) {
        const ia_flow_params *f = &m->flow;
        int v[9], q;
        v[0] = f->grid_x; v[1] = f->grid_y; v[2] = f->cells_x; v[3] = f->cells_y; v[4] = f->win; v[5] = f->levels;
        ia__sb_puts(&b, "flow");
        for (q = 0; q < 6; q++) { ia__sb_putc(&b, ' '); ia__sb_int(&b, v[q]); }
        ia__sb_putc(&b, ' '); ia__sb_fix(&b, f->on);
        ia__sb_putc(&b, ' '); ia__sb_fix(&b, f->off);
        v[6] = f->hold; v[7] = f->min_frames; v[8] = f->max_rest;
        for (q = 6; q < 9; q++) { ia__sb_putc(&b, ' '); ia__sb_int(&b, v[q]); }
        ia__sb_putc(&b, ' '); ia__sb_fix(&b, f->magnitude);
        if (f->box || f->smooth) { ia__sb_putc(&b, ' '); ia__sb_int(&b, f->box); }
        if (f->smooth) { ia__sb_putc(&b, ' '); ia__sb_int(&b, f->smooth); }
        ia__sb_putc(&b, '\n');
        if (f->roi[2] > 0) {
            ia__sb_puts(&b, "roi");
            for (q = 0; q < 4; q++) { ia__sb_putc(&b, ' '); ia__sb_int(&b, f->roi[q]); }
            if (f->roi_frame[0] > 0 && f->roi_frame[1] > 0) /* the frames it was given in */
                for (q = 0; q < 2; q++) { ia__sb_putc(&b, ' '); ia__sb_int(&b, f->roi_frame[q]); }
            ia__sb_putc(&b, '\n');
        }
    }
    if (m->kind == IA_REC_POSES || m->kind == IA_REC_FLOW) {
        if (m->kind == IA_REC_POSES && m->motion) {
            ia__sb_puts(&b, "motion ");
            ia__sb_fix(&b, m->motion_scale[0]);
            ia__sb_putc(&b, ' ');
            ia__sb_fix(&b, m->motion_scale[1]);
            ia__sb_putc(&b, ' ');
            ia__sb_fix(&b, m->motion_mean_speed);
            ia__sb_putc(&b, '\n');
        }
        ia__sb_puts(&b, "kl ");
        ia__sb_int(&b, m->kl.dim);
        ia__sb_putc(&b, ' ');
        ia__sb_int(&b, m->kl.k);
        ia__sb_putc(&b, ' ');
        ia__sb_fix(&b, m->kl.total_var);
        ia__sb_puts(&b, "\nmean");
        for (d = 0; d < m->kl.dim; d++) { ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->kl.mean[d]); }
        ia__sb_putc(&b, '\n');
        for (j = 0; j < m->kl.k; j++) {
            ia__sb_puts(&b, "axis ");
            ia__sb_fix(&b, m->kl.var[j]);
            for (d = 0; d < m->kl.dim; d++) { ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->kl.axis[j][d]); }
            ia__sb_putc(&b, '\n');
        }
    }
    for (i = 0; i < m->nclass; i++) {
        ia__sb_puts(&b, "class ");
        ia__sb_puts(&b, m->label[i]);
        ia__sb_putc(&b, '\n');
    }
    if (m->reject_relative) {
        ia__sb_puts(&b, "spread");
        for (i = 0; i < m->nclass; i++) { ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->spread[i]); }
        ia__sb_putc(&b, '\n');
    }
    for (i = 0; i < m->nclass && !m->min_frames[i] && !m->max_frames[i]; i++) {}
    if (i < m->nclass) {
        ia__sb_puts(&b, "frames");
        for (i = 0; i < m->nclass; i++) {
            ia__sb_putc(&b, ' '); ia__sb_int(&b, m->min_frames[i]);
            ia__sb_putc(&b, ' '); ia__sb_int(&b, m->max_frames[i]);
        }
        ia__sb_putc(&b, '\n');
    }
    ia__sb_ranges(&b, "aspect", m->min_aspect, m->max_aspect, m->nclass);
    ia__sb_ranges(&b, "height", m->min_height, m->max_height, m->nclass);
    if (m->gate > 0) {
        ia__sb_puts(&b, "gate ");
        ia__sb_fix(&b, m->gate);
        ia__sb_putc(&b, '\n');
    }
    if (m->size_band > 0) {
        ia__sb_puts(&b, "size ");
        ia__sb_fix(&b, m->size_band);
        for (i = 0; i < m->nclass; i++) {
            ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->min_size[i]);
            ia__sb_putc(&b, ' '); ia__sb_fix(&b, m->max_size[i]);
        }
        ia__sb_putc(&b, '\n');
    }
    for (j = 0; j < m->ntempl; j++) {
        const ia_fix *tp = m->tval + (size_t)j * sz;
        ia__sb_puts(&b, "template ");
        ia__sb_int(&b, m->tclass[j]);
        ia__sb_putc(&b, '\n');
        for (i = 0; i < m->match.points; i++) {
            for (d = 0; d < m->dim; d++) {
                if (d) ia__sb_putc(&b, ' ');
                ia__sb_fix(&b, tp[(size_t)i * m->dim + d]);
            }
            for (d = 0; d < m->dim; d++) {
                ia__sb_putc(&b, ' ');
                ia__sb_fix(&b, tp[sz / 2 + (size_t)i * m->dim + d]);
            }
            ia__sb_putc(&b, '\n');
        }
    }
    return ia__sb_end(&b);
}

/* A line's words: up to max, as (start, length). */
static int ia__words(const char *s, size_t n, const char **w, size_t *wl, int max)
{
    size_t i = 0;
    int k = 0;
    while (i < n && k < max) {
        while (i < n && ia__is_blank(s[i])) i++;
        if (i >= n) break;
        w[k] = s + i;
        while (i < n && !ia__is_blank(s[i])) i++;
        wl[k] = (size_t)(s + i - w[k]);
        k++;
    }
    while (i < n && ia__is_blank(s[i])) i++;
    return i < n ? max + 1 : k; /* max + 1: more words than asked for */
}

static int ia__word_int(const char *w, size_t wl, int lo, int hi, int *out)
{
    size_t i = 0;
    int neg = 0;
    int64_t v = 0;
    if (i < wl && w[i] == '-') { neg = 1; i++; }
    if (i == wl) return 0;
    for (; i < wl; i++) {
        if (w[i] < '0' || w[i] > '9' || v > 100000000) return 0;
        v = v * 10 + (w[i] - '0');
    }
    if (neg) v = -v;
    if (v < lo || v > hi) return 0;
    *out = (int)v;
    return 1;
}

static int ia__flow_params_ok(const ia_flow_params *p);

/* A failed load: the line, a message, and the model zeroed. */
static ia_status ia__rm_fail(ia_rec_error *err, int line, ia_status st, const char *m1, const char *word, size_t wl,
                             const char *m2)
{
    if (err) {
        err->line = line;
        ia__errmsg(err->msg, sizeof err->msg, m1 ? m1 : ia_strerror(st), word, wl, 32, m2);
    }
    return st;
}

/* A number of the model: IA_OK, or the message "WHAT 'WORD' is out of
 * range (LO..HI)" / "... is not a number" (lo, hi: whole numbers). */
static ia_status ia__rm_fix(ia_rec_error *err, int line, const char *what, const char *w, size_t wl, int lo, int hi,
                            ia_fix *out)
{
    ia_status st = ia__parse_fix(w, wl, out);
    ia__sb b;
    char m[48];
    if (st == IA_ERR_FORMAT) {
        b.buf = m; b.cap = sizeof m; b.n = 0;
        ia__sb_puts(&b, what);
        ia__sb_putc(&b, ' ');
        ia__sb_end(&b);
        return ia__rm_fail(err, line, IA_ERR_FORMAT, m, w, wl, " is not a number");
    }
    #ifdef INVANIM_FLOAT
    if (st == IA_OK && *out >= (ia_fix)lo && *out <= (ia_fix)hi) return IA_OK;
#else
    if (st == IA_OK && (int64_t)*out >= (int64_t)lo * 65536 && (int64_t)*out <= (int64_t)hi * 65536) return IA_OK;
#endif
    b.buf = m; b.cap = sizeof m; b.n = 0;
    ia__sb_puts(&b, " is out of range (");
    ia__sb_int(&b, lo);
    ia__sb_puts(&b, "..");
    ia__sb_int(&b, hi);
    ia__sb_putc(&b, ')');
    ia__sb_end(&b);
    {
        char m1[40];
        ia__sb c;
        c.buf = m1; c.cap = sizeof m1; c.n = 0;
        ia__sb_puts(&c, what);
        ia__sb_putc(&c, ' ');
        ia__sb_end(&c);
        return ia__rm_fail(err, line, IA_ERR_FORMAT, m1, w, wl, m);
    }
}

ia_status ia_rec_model_parse(const char *text, size_t len, ia_rec_model *m, int *err_line)
{
    ia_rec_error e;
    ia_status st = ia_rec_model_parse_ex(text, len, m, &e);
    if (err_line) *err_line = st == IA_OK ? 0 : e.line;
    return st;
}

ia_status ia_rec_model_parse_ex(const char *text, size_t len, ia_rec_model *m, ia_rec_error *err)
{
    size_t pos = 0, sz = 0;
    int line = 0, stage = 0, want_joints = 0, kl_rows = 0, trow = 0, tcur = -1, relative = 0, have_spread = 0;
    int dim = 0, kind = -1;
    ia_match_params mp;
    ia_fix rej = IA_FIX_MAX;
    ia_status fs;
    if (err) { err->line = 0; err->msg[0] = 0; }
    if (!m || (!text && len)) return ia__rm_fail(err, 0, IA_ERR_ARG, NULL, NULL, 0, NULL);
    ia_match_default_params(&mp);
    memset(m, 0, sizeof *m);
#define IA__MFAIL(st) do { ia__rm_fail(err, line, (st), NULL, NULL, 0, NULL); memset(m, 0, sizeof *m); return (st); } while (0)
#define IA__MFAILM(st, m1, wd, wdl, m2) \
    do { ia__rm_fail(err, line, (st), (m1), (wd), (wdl), (m2)); memset(m, 0, sizeof *m); return (st); } while (0)
    /* a bounded number: on failure the message is already written */
#define IA__MFIX(what, i, lo, hi, dst) \
    do { if ((fs = ia__rm_fix(err, line, (what), w[i], wl[i], (lo), (hi), &(dst))) != IA_OK) { \
            memset(m, 0, sizeof *m); return fs; } } while (0)
    while (pos < len) {
        const char *ls = text + pos, *w[2 + INVANIM_KL_MAX_DIM + 2 * INVANIM_TRAJ_MAX_DIM];
        size_t wl[2 + INVANIM_KL_MAX_DIM + 2 * INVANIM_TRAJ_MAX_DIM], ll = 0;
        int nw, i;
        const int maxw = 2 + INVANIM_KL_MAX_DIM + 2 * INVANIM_TRAJ_MAX_DIM;
        while (pos < len && text[pos] != '\n') { pos++; ll++; }
        if (pos < len) pos++;
        line++;
        if (ll && ls[ll - 1] == '\r') ll--;
        if (memchr(ls, 0, ll)) IA__MFAILM(IA_ERR_FORMAT, "a NUL byte (not a text file)", NULL, 0, NULL);
        if (ll == 0 || ls[0] == '#') continue;
        if (want_joints) { /* one joint name a line */
            if (ll >= INVANIM_MAX_NAME) IA__MFAILM(IA_ERR_FORMAT, "joint name longer than INVANIM_MAX_NAME", NULL, 0, NULL);
            memcpy(m->joint[m->njoints], ls, ll);
            m->joint[m->njoints][ll] = 0;
            m->njoints++;
            want_joints--;
            continue;
        }
        nw = ia__words(ls, ll, w, wl, maxw);
        if (nw < 1 || nw > maxw) IA__MFAILM(IA_ERR_FORMAT, "too many numbers on a line", NULL, 0, NULL);
        if (stage == 0) {
            if (nw != 2 || !ia__eqi(w[0], wl[0], "invanim-model"))
                IA__MFAILM(IA_ERR_FORMAT, "not a model (no 'invanim-model 1' line)", NULL, 0, NULL);
            if (wl[1] != 1 || w[1][0] != '1') IA__MFAILM(IA_ERR_UNSUPPORTED, "unsupported version ", w[1], wl[1], NULL);
            stage = 1;
            continue;
        }
        if (trow > 0) { /* a template row: dim point values, dim directions */
            size_t at = (size_t)(m->ntempl - 1) * sz + (size_t)(mp.points - trow) * (size_t)dim;
            if (nw != 2 * dim) IA__MFAILM(IA_ERR_FORMAT, "a template row needs 2 x dim numbers", NULL, 0, NULL);
            for (i = 0; i < 2 * dim; i++) {
                ia_fix f;
                if (i < dim) IA__MFIX("template value", i, -IA_REC_MAX_VALUE, IA_REC_MAX_VALUE, f);
                else IA__MFIX("template direction", i, -IA_REC_MAX_DIRECTION, IA_REC_MAX_DIRECTION, f);
                m->tval[at + (i < dim ? (size_t)i : sz / 2 + (size_t)(i - dim))] = f;
            }
            trow--;
            continue;
        }
        if (kl_rows > 0) {
            int j = m->kl.k - kl_rows;
            if (!ia__eqi(w[0], wl[0], "axis") || nw != 2 + m->kl.dim)
                IA__MFAILM(IA_ERR_FORMAT, "expected 'axis VAR' and the kl dimension's numbers", NULL, 0, NULL);
            IA__MFIX("axis variance", 1, 0, 32768, m->kl.var[j]);
            for (i = 0; i < m->kl.dim; i++)
                IA__MFIX("axis component", 2 + i, -IA_REC_MAX_AXIS, IA_REC_MAX_AXIS, m->kl.axis[j][i]);
            kl_rows--;
            continue;
        }
        if (ia__eqi(w[0], wl[0], "kind") && nw == 2 && stage == 1) {
            if (ia__eqi(w[1], wl[1], "strokes")) kind = IA_REC_STROKES;
            else if (ia__eqi(w[1], wl[1], "poses")) kind = IA_REC_POSES;
            else if (ia__eqi(w[1], wl[1], "flow")) kind = IA_REC_FLOW;
            else IA__MFAILM(IA_ERR_FORMAT, "unknown kind ", w[1], wl[1], " (strokes, poses or flow)");
        } else if (ia__eqi(w[0], wl[0], "flow") && nw >= 13 && nw <= 15 && kind == IA_REC_FLOW) {
            ia_flow_params *f = &m->flow;
            if (!ia__word_int(w[1], wl[1], 1, INVANIM_WATCH_MAX_POINTS, &f->grid_x) ||
                !ia__word_int(w[2], wl[2], 1, INVANIM_WATCH_MAX_POINTS, &f->grid_y) ||
                !ia__word_int(w[3], wl[3], 1, INVANIM_WATCH_MAX_CELLS, &f->cells_x) ||
                !ia__word_int(w[4], wl[4], 1, INVANIM_WATCH_MAX_CELLS, &f->cells_y) ||
                !ia__word_int(w[5], wl[5], 3, INVANIM_LK_MAX_WIN, &f->win) ||
                !ia__word_int(w[6], wl[6], 1, INVANIM_MAX_LEVELS, &f->levels) ||
                ia__parse_fix(w[7], wl[7], &f->on) != IA_OK || ia__parse_fix(w[8], wl[8], &f->off) != IA_OK ||
                !ia__word_int(w[9], wl[9], 1, 1000, &f->hold) ||
                !ia__word_int(w[10], wl[10], 2, 100000, &f->min_frames) ||
                !ia__word_int(w[11], wl[11], 1, 100000, &f->max_rest) ||
                ia__parse_fix(w[12], wl[12], &f->magnitude) != IA_OK ||
                (nw >= 14 && !ia__word_int(w[13], wl[13], 0, 1, &f->box)) ||
                (nw == 15 && !ia__word_int(w[14], wl[14], 0, IA_WATCH_MAX_SMOOTH, &f->smooth)) || !ia__flow_params_ok(f))
                IA__MFAILM(IA_ERR_FORMAT, "bad flow parameters (see ia_flow_params for their ranges)", NULL, 0, NULL);
        } else if (ia__eqi(w[0], wl[0], "roi") && (nw == 5 || nw == 7) && kind == IA_REC_FLOW && stage == 1) {
            for (i = 0; i < 4; i++)
                if (!ia__word_int(w[1 + i], wl[1 + i], i < 2 ? 0 : 16, 65535, &m->flow.roi[i]))
                    IA__MFAILM(IA_ERR_FORMAT, "roi value ", w[1 + i], wl[1 + i], " is not a whole number in 0..65535 (w, h >= 16)");
            for (i = 0; nw == 7 && i < 2; i++) /* the frame size it was given in */
                if (!ia__word_int(w[5 + i], wl[5 + i], 16, 65535, &m->flow.roi_frame[i]))
                    IA__MFAILM(IA_ERR_FORMAT, "roi frame size ", w[5 + i], wl[5 + i], " is not a whole number in 16..65535");
        } else if (ia__eqi(w[0], wl[0], "dim") && nw == 2 && stage == 1) {
            if (!ia__word_int(w[1], wl[1], 1, INVANIM_TRAJ_MAX_DIM, &dim))
                IA__MFAILM(IA_ERR_FORMAT, "dim ", w[1], wl[1], " is not 1..INVANIM_TRAJ_MAX_DIM");
        } else if (ia__eqi(w[0], wl[0], "match") && (nw == 5 || nw == 6) && stage == 1) {
            if (!ia__word_int(w[1], wl[1], 2, INVANIM_TRAJ_POINTS, &mp.points) ||
                !ia__word_int(w[2], wl[2], -1, INVANIM_TRAJ_POINTS, &mp.band) ||
                !ia__word_int(w[4], wl[4], 0, INVANIM_TRAJ_MAX_DIM, &mp.shape))
                IA__MFAILM(IA_ERR_FORMAT, "bad match parameters (points 2..INVANIM_TRAJ_POINTS, band, shape)", NULL, 0, NULL);
            IA__MFIX("direction weight", 3, 0, IA_REC_MAX_DIR_WEIGHT, mp.dir_weight);
            if (nw == 6) IA__MFIX("time weight", 5, 0, IA_FIX_ONE, mp.time_weight);
        } else if (ia__eqi(w[0], wl[0], "reject") && (nw == 2 || nw == 3) && stage == 1) {
            if (nw == 3 && !ia__eqi(w[1], wl[1], "relative")) IA__MFAILM(IA_ERR_FORMAT, "expected 'reject relative T'", NULL, 0, NULL);
            relative = nw == 3;
            if (ia__eqi(w[nw - 1], wl[nw - 1], "none") && nw == 2) rej = IA_FIX_MAX;
            else IA__MFIX("rejection threshold", nw - 1, 0, 32768, rej);
        } else if (ia__eqi(w[0], wl[0], "spread") && relative && nw == 1 + m->nclass && !m->ntempl) {
            for (i = 0; i < m->nclass; i++) IA__MFIX("class spread", 1 + i, 0, 32768, m->spread[i]);
            have_spread = 1;
        } else if (ia__eqi(w[0], wl[0], "frames") && nw == 1 + 2 * m->nclass && !m->ntempl) {
            for (i = 0; i < m->nclass; i++)
                if (!ia__word_int(w[1 + 2 * i], wl[1 + 2 * i], 0, 1000000, &m->min_frames[i]) ||
                    !ia__word_int(w[2 + 2 * i], wl[2 + 2 * i], 0, 1000000, &m->max_frames[i]))
                    IA__MFAILM(IA_ERR_FORMAT, "frames: each class's shortest and longest action, 0..1000000", NULL, 0, NULL);
        } else if ((ia__eqi(w[0], wl[0], "aspect") || ia__eqi(w[0], wl[0], "height")) && nw == 1 + 2 * m->nclass &&
                   !m->ntempl) {
            int asp = w[0][0] == 'a' || w[0][0] == 'A';
            ia_fix *lo = asp ? m->min_aspect : m->min_height, *hi = asp ? m->max_aspect : m->max_height;
            for (i = 0; i < m->nclass; i++) { /* a box's width over its height, or height over the region's */
                IA__MFIX(asp ? "box aspect" : "box height", 1 + 2 * i, 0, IA_FIX(1024.0), lo[i]);
                IA__MFIX(asp ? "box aspect" : "box height", 2 + 2 * i, 0, IA_FIX(1024.0), hi[i]);
            }
        } else if (ia__eqi(w[0], wl[0], "gate") && nw == 2 && !m->ntempl) {
            IA__MFIX("gate", 1, 0, IA_FIX(1024.0), m->gate);
        } else if (ia__eqi(w[0], wl[0], "size") && kind == IA_REC_FLOW && nw == 2 + 2 * m->nclass && !m->ntempl) {
            IA__MFIX("size band", 1, 1, 1024, m->size_band);
            for (i = 0; i < m->nclass; i++) { /* each class's template sizes */
                IA__MFIX("class size", 2 + 2 * i, 0, 32767, m->min_size[i]);
                IA__MFIX("class size", 3 + 2 * i, 0, 32767, m->max_size[i]);
            }
        } else if (ia__eqi(w[0], wl[0], "reference") && kind == IA_REC_POSES && m->njoints && nw == 1 + 3 * m->njoints) {
            for (i = 0; i < m->njoints; i++) {
                IA__MFIX("reference rotation", 1 + 3 * i, -IA_REC_MAX_ROTVEC, IA_REC_MAX_ROTVEC, m->ref[i].x);
                IA__MFIX("reference rotation", 2 + 3 * i, -IA_REC_MAX_ROTVEC, IA_REC_MAX_ROTVEC, m->ref[i].y);
                IA__MFIX("reference rotation", 3 + 3 * i, -IA_REC_MAX_ROTVEC, IA_REC_MAX_ROTVEC, m->ref[i].z);
            }
        } else if (ia__eqi(w[0], wl[0], "encoding") && kind == IA_REC_POSES && nw == 2 && stage == 1) {
            if (ia__eqi(w[1], wl[1], "positions")) m->encoding = IA_REC_POSITIONS;
            else if (ia__eqi(w[1], wl[1], "rotations")) m->encoding = IA_REC_ROTATIONS;
            else IA__MFAILM(IA_ERR_FORMAT, "unknown encoding ", w[1], wl[1], " (positions or rotations)");
        } else if (ia__eqi(w[0], wl[0], "motion") && kind == IA_REC_POSES && nw == 4) {
            IA__MFIX("heading scale", 1, -32768, 32768, m->motion_scale[0]);
            IA__MFIX("speed scale", 2, -32768, 32768, m->motion_scale[1]);
            IA__MFIX("mean speed", 3, -32768, 32768, m->motion_mean_speed);
            m->motion = 1;
        } else if (ia__eqi(w[0], wl[0], "joints") && nw == 2 && kind == IA_REC_POSES && !m->njoints) {
            if (!ia__word_int(w[1], wl[1], 1, INVANIM_REC_MAX_POSE_JOINTS, &want_joints))
                IA__MFAILM(IA_ERR_CAPACITY, "joint count ", w[1], wl[1], " is not 1..INVANIM_REC_MAX_POSE_JOINTS");
        } else if (ia__eqi(w[0], wl[0], "kl") && nw == 4 && (kind == IA_REC_POSES || kind == IA_REC_FLOW) && !m->kl.dim) {
            int kd, kk;
            if (!ia__word_int(w[1], wl[1], 1, INVANIM_KL_MAX_DIM, &kd) ||
                !ia__word_int(w[2], wl[2], 1, INVANIM_KL_MAX_AXES, &kk) || kk > kd)
                IA__MFAILM(IA_ERR_FORMAT, "bad kl sizes (DIM 1..INVANIM_KL_MAX_DIM, K 1..INVANIM_KL_MAX_AXES, K <= DIM)", NULL, 0, NULL);
            IA__MFIX("total variance", 3, 0, 32768, m->kl.total_var);
            m->kl.dim = kd;
            m->kl.k = kk;
        } else if (ia__eqi(w[0], wl[0], "mean") && m->kl.dim && nw == 1 + m->kl.dim) {
            for (i = 0; i < m->kl.dim; i++) IA__MFIX("kl mean", 1 + i, -32768, 32768, m->kl.mean[i]);
            kl_rows = m->kl.k;
        } else if (ia__eqi(w[0], wl[0], "class") && nw == 2) {
            if (wl[1] >= IA_REC_LABEL || m->nclass >= INVANIM_REC_MAX_CLASSES || m->ntempl)
                IA__MFAILM(IA_ERR_CAPACITY, "class ", w[1], wl[1], ": a label too long (IA_REC_LABEL), too many classes "
                           "(INVANIM_REC_MAX_CLASSES) or after a template");
            memcpy(m->label[m->nclass], w[1], wl[1]);
            m->label[m->nclass][wl[1]] = 0;
            m->nclass++;
        } else if (ia__eqi(w[0], wl[0], "template") && nw == 2) {
            if (kind < 0 || !dim || !m->nclass || !ia__word_int(w[1], wl[1], 0, m->nclass - 1, &tcur))
                IA__MFAILM(IA_ERR_FORMAT, "template ", w[1], wl[1], ": not a class index, or the header is incomplete");
            if (stage == 1) { /* the header is complete: fix the sizes */
                m->kind = kind;
                m->dim = dim;
                m->match = mp;
                m->reject = rej;
                m->reject_relative = relative;
                if (kind == IA_REC_POSES && (!m->kl.dim || kl_rows ||
                                             (m->njoints - (m->encoding == IA_REC_POSITIONS)) * 3 != m->kl.dim ||
                                             dim - 2 * m->motion > m->kl.k || dim - 2 * m->motion < 1 ||
                                             (m->motion && mp.shape != dim - 2)))
                    IA__MFAILM(IA_ERR_FORMAT, "the header's sizes do not agree (dim, kl, joints, motion, shape)", NULL, 0, NULL);
                if (kind == IA_REC_FLOW && (!m->flow.grid_x || !m->kl.dim || kl_rows ||
                                            m->kl.dim != 2 * m->flow.cells_x * m->flow.cells_y ||
                                            (m->flow.magnitude > 0 ? (dim & 1) || dim / 2 > m->kl.k || mp.shape != dim / 2
                                                                   : dim > m->kl.k)))
                    IA__MFAILM(IA_ERR_FORMAT, "the header's sizes do not agree (dim, kl, flow cells, magnitude, shape)", NULL, 0, NULL);
                if (relative && !have_spread) IA__MFAILM(IA_ERR_FORMAT, "relative rejection without a spread line", NULL, 0, NULL);
                sz = (size_t)mp.points * (size_t)dim * 2;
                stage = 2;
            }
            if (m->ntempl >= INVANIM_REC_MAX_TEMPLATES || (size_t)(m->ntempl + 1) * sz > INVANIM_REC_MAX_VALUES)
                IA__MFAILM(IA_ERR_CAPACITY, "too many templates (INVANIM_REC_MAX_TEMPLATES, INVANIM_REC_MAX_VALUES)", NULL, 0, NULL);
            m->tclass[m->ntempl++] = (uint8_t)tcur;
            trow = mp.points;
        } else {
            IA__MFAILM(IA_ERR_FORMAT, "unexpected line starting ", w[0], wl[0], NULL);
        }
    }
    line++;
    if (stage < 2 || trow || want_joints || kl_rows)
        IA__MFAILM(stage == 0 ? IA_ERR_FORMAT : IA_ERR_TRUNCATED, stage == 0 ? "not a model (no 'invanim-model 1' line)" : "the file ends early", NULL, 0, NULL);
#undef IA__MFAIL
#undef IA__MFAILM
#undef IA__MFIX
    return IA_OK;
}

/* ========================================================================
 * 17. Watching video: flow descriptors and action spotting
 *
 * The paper's chapter 4.1 on a camera (and 4.2's parsers fed by it).
 * The front end the paper's recognition (chapter 4.1) needs on a camera: a
 * sparse LK grid over the region of interest gives each frame's motion per
 * cell (the motion descriptor) and its energy; energy cuts the stream into
 * actions, and each action's summed descriptors, projected on the model's
 * KL axes, are recognised as a trajectory.  See the header for the rules.
 * ====================================================================== */
void ia_flow_default_params(ia_flow_params *p)
{
    if (!p) return;
    p->grid_x = 10;
    p->grid_y = 8;
    p->cells_x = 3;
    p->cells_y = 3;
    p->win = 9;
    p->levels = 3;
    p->on = IA_FIX(0.004);
    p->off = IA_FIX(0.002);
    p->hold = 2;
    p->min_frames = 6;
    p->max_rest = 15;
    p->magnitude = 0;
    p->roi[0] = p->roi[1] = p->roi[2] = p->roi[3] = 0;
    p->box = 0;
    p->smooth = 0;
    p->lean = 0;
    p->roi_frame[0] = p->roi_frame[1] = 0;
}

static int ia__flow_params_ok(const ia_flow_params *p)
{
    /* each count bounded before the product (65536 x 65536 wraps in int) */
    return p->grid_x >= 1 && p->grid_y >= 1 && p->grid_x <= INVANIM_WATCH_MAX_POINTS &&
           p->grid_y <= INVANIM_WATCH_MAX_POINTS / p->grid_x && p->cells_x >= 1 && p->cells_y >= 1 &&
           p->cells_x <= INVANIM_WATCH_MAX_CELLS && p->cells_y <= INVANIM_WATCH_MAX_CELLS / p->cells_x &&
           p->cells_x <= p->grid_x && p->cells_y <= p->grid_y && p->win >= 3 && (p->win & 1) &&
           p->win <= INVANIM_LK_MAX_WIN && p->levels >= 1 && p->levels <= INVANIM_MAX_LEVELS && p->on > 0 &&
           p->off > 0 && p->off <= p->on && p->hold >= 1 && p->min_frames >= 2 &&
           p->min_frames < INVANIM_WATCH_MAX_FRAMES && p->max_rest >= p->hold && p->magnitude >= 0 &&
           (p->box == 0 || p->box == 1) && p->smooth >= 0 && p->smooth <= IA_WATCH_MAX_SMOOTH;
}

/* Box mode's share of the work area: a row of point displacements and a
 * noise floor per path row (INVANIM_WATCH_MAX_FRAMES), 4 bytes of slack
 * for alignment. */
static size_t ia__watch_box_bytes(const ia_flow_params *p)
{
    if (!p->box) return 0;
    return (size_t)INVANIM_WATCH_MAX_FRAMES * ((size_t)p->grid_x * (size_t)p->grid_y * 2 + 1) * sizeof(int16_t) + 4;
}

/* The lean path (section 18): INVANIM_WATCH_LEAN, ia_flow_params.lean. */
static int ia__watch_lean_mode(const ia_flow_params *p);
static size_t ia__watch_lean_bytes(int rw, int rh, const ia_flow_params *p);
static ia_status ia__watch_lean_setup(ia_watch *w, void *work, size_t bytes);
static ia_status ia__watch_lean_build(ia_watch *w, const ia_image *roi, int nxt);
static ia_status ia__watch_lean_track(ia_watch *w, int nxt);
/* Constant in a lean build (INVANIM_WATCH_LEAN), so the fast path drops out. */
#define IA__WATCH_IS_LEAN(w) (INVANIM_WATCH_LEAN || (w)->p.lean)

size_t ia_watch_work_bytes(int rw, int rh, const ia_flow_params *p)
{
    ia_flow_params d;
    size_t one;
    if (!p) { ia_flow_default_params(&d); p = &d; }
    if (rw < 1 || rh < 1) return 0;
    if (ia__watch_lean_mode(p)) return ia__watch_lean_bytes(rw, rh, p) + ia__watch_box_bytes(p); /* section 18 */
    one = ia_pyramid_bytes(rw, rh, p->levels, p->win, IA_PYR_DERIVS);
    one = (one + 15) & ~(size_t)15;
    return 2 * one + 16 + ia__watch_box_bytes(p);
}

/* Close the open segment (its rows stay for ia_watch_path until the next
 * one starts). */
static void ia__watch_reset_segment(ia_watch *w)
{
    w->pending.kind = IA_WATCH_NONE;
    w->active = 0;
    w->nresume = 0;
    w->quiet = 0;
    w->tried = 0;
    memset(w->acc, 0, sizeof w->acc);
}

ia_status ia_watch_init(ia_watch *w, const ia_flow_params *p, const ia_rec_model *m, int width, int height,
                        int rx, int ry, int rw, int rh, void *work, size_t bytes)
{
    size_t need, one;
    unsigned char *base;
    int i, j;
    if (!w) return IA_ERR_ARG;
    memset(w, 0, sizeof *w);
    if (m) {
        if (m->kind != IA_REC_FLOW || m->nclass < 1) return IA_ERR_ARG;
        if (!p) p = &m->flow;
    }
    if (p) w->p = *p;
    else ia_flow_default_params(&w->p);
    w->p.lean = ia__watch_lean_mode(&w->p); /* section 18 */
    if (!ia__flow_params_ok(&w->p)) return IA_ERR_ARG;
    if (m && (m->kl.dim != 2 * w->p.cells_x * w->p.cells_y ||
              (m->flow.magnitude > 0 ? (m->dim & 1) || m->dim / 2 > m->kl.k : m->dim > m->kl.k)))
        return IA_ERR_ARG;
    if (rw == 0 && rh == 0) { rx = 0; ry = 0; rw = width; rh = height; }
    if (width < 16 || height < 16 || rx < 0 || ry < 0 || rw < 16 || rh < 16 || rx > width - rw ||
        ry > height - rh)
        return IA_ERR_ARG;
    w->model = m;
    w->width = width;
    w->height = height;
    w->rx = rx; w->ry = ry; w->rw = rw; w->rh = rh;
    if (w->p.box && (!work || bytes < ia_watch_work_bytes(rw, rh, &w->p))) return IA_ERR_NOMEM;
    if (IA__WATCH_IS_LEAN(w)) { /* section 18 */
        ia_status ls = ia__watch_lean_setup(w, work, bytes);
        if (ls != IA_OK) return ls;
    } else {
    one = ia_pyramid_bytes(rw, rh, w->p.levels, w->p.win, IA_PYR_DERIVS);
    one = (one + 15) & ~(size_t)15;
    need = ia_watch_work_bytes(rw, rh, &w->p);
    if (!work || bytes < need) return IA_ERR_NOMEM;
    base = (unsigned char *)work;
    base += (16 - ((uintptr_t)base & 15)) & 15;
    w->mem[0] = base;
    w->mem[1] = base + one;
    w->pyr_bytes = one;
    }
    if (w->p.box) { /* the history after the pyramids' share */
        size_t at = ia_watch_work_bytes(rw, rh, &w->p) - ia__watch_box_bytes(&w->p);
        unsigned char *hb = (unsigned char *)work + at;
        hb += (4 - ((uintptr_t)hb & 3)) & 3;
        w->hist = (int16_t *)(void *)hb;
        w->hist_floor = w->hist + (size_t)INVANIM_WATCH_MAX_FRAMES * (size_t)w->p.grid_x * (size_t)w->p.grid_y * 2;
    }
    ia_lk_default_params(&w->lk);
    w->lk.win = w->p.win;
    w->lk.max_level = w->p.levels - 1;
    w->lk.max_iters = 10;
    w->lk.eps = IA_FIX(0.03);
    /* Only points on texture: sensor noise on a plain wall has mean squared
     * gradients of a few (gray levels per pixel)^2 and would track noise. */
    w->lk.min_eig = IA_FIX(8.0);
    w->dim = 2 * w->p.cells_x * w->p.cells_y;
    /* The grid: the centre of each of grid_x x grid_y tiles of the region
     * (coordinates in the region's own pixels). */
    w->npts = 0;
    for (j = 0; j < w->p.grid_y; j++)
        for (i = 0; i < w->p.grid_x; i++) {
            ia_point *q = &w->grid[w->npts];
            int cx = i * w->p.cells_x / w->p.grid_x, cy = j * w->p.cells_y / w->p.grid_y;
#ifdef INVANIM_FLOAT
            q->x = (ia_fix)((i + 0.5) * rw / w->p.grid_x);
            q->y = (ia_fix)((j + 0.5) * rh / w->p.grid_y);
#else
            q->x = (ia_fix)((((int64_t)(2 * i + 1) * rw) << 15) / w->p.grid_x);
            q->y = (ia_fix)((((int64_t)(2 * j + 1) * rh) << 15) / w->p.grid_y);
#endif
            w->cell[w->npts] = (uint8_t)(cy * w->p.cells_x + cx);
            w->npts++;
        }
    w->cur = -1;
    if (m) {
        ia_fix zero[IA_WATCH_MAX_DESC];
        memset(zero, 0, sizeof zero);
        ia_kl_project(&m->kl, zero, m->flow.magnitude > 0 ? m->dim / 2 : m->dim, w->proj0);
    }
    ia__watch_reset_segment(w);
    return IA_OK;
}

/* ---- box mode: the cells over the action's motion box ----
 *
 * A person waving fills a few cells of a fixed grid when near the camera
 * and one when far, and other ones when standing elsewhere.  So in box
 * mode each frame's point displacements are kept, and when an action ends
 * the cells are laid over where it moved: each point weighs its speed
 * above the frame's noise floor (twice the median point speed, plus the
 * quiet threshold `off`) summed over the action, the box spans the 5% to
 * 95% weighted quantiles across and down (a column's or row's weight
 * spread evenly over its tile), widened by 10% on each side, and the flow
 * in each cell is measured in the box's height.  What stays is the shape
 * of the motion relative to the body part that made it. */
#ifdef INVANIM_FLOAT
#define IA__Q5(v) ((int32_t)lrintf((v) * 32.0f))
#else
#define IA__Q5(v) ((int32_t)(((v) + ((v) >= 0 ? 1024 : -1024)) / 2048))
#endif
static int32_t ia__q5(ia_fix v) { return IA__Q5(v); }

static void ia__watch_box_store(ia_watch *w, int row)
{
    int16_t *h;
    int i;
    if (row < 0 || row >= INVANIM_WATCH_MAX_FRAMES) return;
    h = w->hist + (size_t)row * (size_t)w->npts * 2;
    for (i = 0; i < w->npts; i++) {
        int32_t dx, dy;
        if (!w->status[i]) { h[2 * i] = h[2 * i + 1] = INT16_MIN; continue; }
        dx = ia__q5(w->next[i].x - w->grid[i].x);
        dy = ia__q5(w->next[i].y - w->grid[i].y);
        h[2 * i] = (int16_t)(dx > INT16_MAX ? INT16_MAX : dx < -INT16_MAX ? -INT16_MAX : dx);
        h[2 * i + 1] = (int16_t)(dy > INT16_MAX ? INT16_MAX : dy < -INT16_MAX ? -INT16_MAX : dy);
    }
    w->hist_floor[row] = (int16_t)w->floor_q5;
}

/* The weighted quantile q (Q16) of n tiles of side `side` (Q16 pixels)
 * with weights wt: the position, Q16 region pixels. */
static int64_t ia__watch_quantile(const int64_t *wt, int n, int64_t total, int64_t side, int32_t q)
{
    int64_t want = (total * q) >> 16, acc = 0;
    int i;
    for (i = 0; i < n; i++) {
        if (wt[i] > 0 && acc + wt[i] >= want) /* inside tile i */
            return side * i + (side * ((want - acc) << 8) / wt[i] >> 8);
        acc += wt[i];
    }
    return side * n;
}

/* Rows [from, from + n) of w->seg averaged over a centred window of
 * 2 p.smooth + 1 rows (the ends repeated), in place: a wave's quick
 * oscillation would alias between the few points a trajectory keeps, so
 * it is smoothed away and the gesture's course (up, held, down) stays.
 * A ring of the window's raw rows keeps the ones already overwritten. */
static void ia__watch_smooth(ia_watch *w, int from, int n)
{
    enum { RING = 2 * IA_WATCH_MAX_SMOOTH + 1 };
    ia_fix ring[RING][IA_WATCH_MAX_DESC];
    int64_t sum[IA_WATCH_MAX_DESC];
    int k = w->p.smooth > IA_WATCH_MAX_SMOOTH ? IA_WATCH_MAX_SMOOTH : w->p.smooth, i, d, dim = w->dim, win = 2 * k + 1;
    for (d = 0; d < dim; d++) sum[d] = 0;
    for (i = -k; i <= k; i++) { /* the window of row 0: rows -k..k, ends repeated */
        int r = i < 0 ? 0 : i >= n ? n - 1 : i;
        for (d = 0; d < dim; d++) sum[d] += w->seg[from + r][d];
    }
    for (i = 0; i < n; i++) {
        int in = i + k + 1 >= n ? n - 1 : i + k + 1, out = i - k < 0 ? 0 : i - k;
        for (d = 0; d < dim; d++) ring[i % RING][d] = w->seg[from + i][d];
        for (d = 0; d < dim; d++) {
            ia_fix vout = ring[out % RING][d]; /* out <= i: a raw row kept in the ring */
#ifdef INVANIM_FLOAT
            w->seg[from + i][d] = (ia_fix)(sum[d] / win);
#else
            w->seg[from + i][d] = (ia_fix)((sum[d] >= 0 ? sum[d] + win / 2 : sum[d] - win / 2) / win);
#endif
            sum[d] += w->seg[from + in][d] - vout; /* row in is not yet overwritten (in > i) */
        }
    }
}

/* 1 when point i moved above frame t's noise floor (t inside the rows'
 * frames [from, from + n - 1)). */
static int ia__watch_moves(const ia_watch *w, int t, int i, int from, int n)
{
    const int16_t *h;
    int64_t dx, dy, fl;
    if (t < from || t >= from + n - 1) return 0;
    h = w->hist + (size_t)t * (size_t)w->npts * 2;
    dx = h[2 * i]; dy = h[2 * i + 1];
    if (dx == INT16_MIN) return 0;
#ifdef INVANIM_FLOAT
    fl = (int64_t)w->hist_floor[t] + (int64_t)(w->p.off * 32.0f * (float)w->rh);
#else
    fl = (int64_t)w->hist_floor[t] + (((int64_t)w->p.off * w->rh + 1024) >> 11);
#endif
    return dx * dx + dy * dy > fl * fl;
}

/* Rows [from, from + n) of w->seg rebuilt from the stored displacements
 * hist[from .. from + n - 2], the cells over those frames' motion box;
 * row `from` is zero. */
static void ia__watch_box_path(ia_watch *w, int from, int n)
{
    int gx = w->p.grid_x, gy = w->p.grid_y, cx = w->p.cells_x, cy = w->p.cells_y, np = w->npts;
    int t, i, c, ncell = cx * cy;
    int64_t colw[INVANIM_WATCH_MAX_POINTS], roww[INVANIM_WATCH_MAX_POINTS], total = 0;
    int64_t delta; /* the quiet threshold off (per region height) in Q5 pixels */
    int64_t tx = ((int64_t)w->rw << 16) / gx, ty = ((int64_t)w->rh << 16) / gy; /* tiles, Q16 pixels */
    int64_t x0, x1, y0, y1, bw, bh;
    int16_t cu[INVANIM_WATCH_MAX_POINTS], cv[INVANIM_WATCH_MAX_POINTS];
    ia_fix acc[IA_WATCH_MAX_DESC];
    if (n < 1 || from < 0 || from + n > INVANIM_WATCH_MAX_FRAMES) return;
#ifdef INVANIM_FLOAT
    delta = (int64_t)(w->p.off * 32.0f * (float)w->rh);
#else
    delta = ((int64_t)w->p.off * w->rh + 1024) >> 11;
#endif
    for (i = 0; i < gx; i++) colw[i] = 0;
    for (i = 0; i < gy; i++) roww[i] = 0;
    for (t = from; t < from + n - 1; t++) {
        const int16_t *h = w->hist + (size_t)t * (size_t)np * 2;
        int64_t fl = (int64_t)w->hist_floor[t] + delta;
        for (i = 0; i < np; i++) {
            int64_t dx = h[2 * i], dy = h[2 * i + 1], sp;
            if (dx == INT16_MIN) continue;
            sp = (int64_t)ia__isqrt64((uint64_t)(dx * dx + dy * dy)) - fl;
            if (sp <= 0) continue;
            /* motion in one frame only (a jolt, a cut between clips) is no
             * part of an action's place: a point counts where it also moves
             * in a frame next to this one */
            if (!ia__watch_moves(w, t - 1, i, from, n) && !ia__watch_moves(w, t + 1, i, from, n)) continue;
            colw[i % gx] += sp;
            roww[i / gx] += sp;
            total += sp;
        }
    }
    if (total > 0) {
        x0 = ia__watch_quantile(colw, gx, total, tx, 3277);
        x1 = ia__watch_quantile(colw, gx, total, tx, 62259);
        y0 = ia__watch_quantile(roww, gy, total, ty, 3277);
        y1 = ia__watch_quantile(roww, gy, total, ty, 62259);
    } else { /* no motion above the floor: the region */
        x0 = 0; x1 = (int64_t)w->rw << 16; y0 = 0; y1 = (int64_t)w->rh << 16;
    }
    bw = x1 - x0; bh = y1 - y0;
    if (bw < 2 * tx) { x0 -= (2 * tx - bw) / 2; bw = 2 * tx; } /* at least two tiles */
    if (bh < 2 * ty) { y0 -= (2 * ty - bh) / 2; bh = 2 * ty; }
    x0 -= bw / 10; bw += bw / 5;
    y0 -= bh / 10; bh += bh / 5;
    x1 = x0 + bw; y1 = y0 + bh;
#ifdef INVANIM_FLOAT
    w->box[0] = (ia_fix)x0 / 65536; w->box[1] = (ia_fix)y0 / 65536; w->box[2] = (ia_fix)x1 / 65536; w->box[3] = (ia_fix)y1 / 65536;
#else
    w->box[0] = (ia_fix)x0; w->box[1] = (ia_fix)y0; w->box[2] = (ia_fix)x1; w->box[3] = (ia_fix)y1;
#endif
    for (i = 0; i < np; i++) { /* each point's place in the box's cells, in 1/256 of a cell */
        int64_t px = tx * (i % gx) + tx / 2, py = ty * (i / gx) + ty / 2;
        int64_t u = ((px - x0) * cx * 256) / bw - 128, v = ((py - y0) * cy * 256) / bh - 128;
        if (px < x0 || px >= x1 || py < y0 || py >= y1) { cu[i] = INT16_MIN; continue; }
        cu[i] = (int16_t)(u < 0 ? 0 : u > (cx - 1) * 256 ? (cx - 1) * 256 : u);
        cv[i] = (int16_t)(v < 0 ? 0 : v > (cy - 1) * 256 ? (cy - 1) * 256 : v);
    }
    for (c = 0; c < 2 * ncell; c++) { acc[c] = 0; w->seg[from][c] = 0; }
    for (t = from; t < from + n - 1; t++) {
        /* each point shared between the four cells around it (bilinear
         * weights, Q16), so the descriptor moves smoothly with the box */
        const int16_t *h = w->hist + (size_t)t * (size_t)np * 2;
        int64_t sx[INVANIM_WATCH_MAX_CELLS], sy[INVANIM_WATCH_MAX_CELLS], sw[INVANIM_WATCH_MAX_CELLS];
        for (c = 0; c < ncell; c++) sx[c] = sy[c] = sw[c] = 0;
        for (i = 0; i < np; i++) {
            int ux, vy, a, b;
            int64_t fu, fv;
            if (cu[i] == INT16_MIN || h[2 * i] == INT16_MIN) continue;
            ux = cu[i] >> 8; vy = cv[i] >> 8;
            fu = cu[i] & 255; fv = cv[i] & 255;
            for (b = 0; b < 2; b++)
                for (a = 0; a < 2; a++) {
                    int64_t wgt = (a ? fu : 256 - fu) * (b ? fv : 256 - fv);
                    if (!wgt || ux + a >= cx || vy + b >= cy) continue;
                    c = (vy + b) * cx + ux + a;
                    sx[c] += wgt * h[2 * i];
                    sy[c] += wgt * h[2 * i + 1];
                    sw[c] += wgt;
                }
        }
        for (c = 0; c < ncell; c++) {
            if (sw[c]) {
#ifdef INVANIM_FLOAT
                acc[2 * c] += (ia_fix)((double)sx[c] / 32.0 / (double)sw[c] / ((double)bh / 65536.0));
                acc[2 * c + 1] += (ia_fix)((double)sy[c] / 32.0 / (double)sw[c] / ((double)bh / 65536.0));
#else
                /* mean Q5 displacement (|.| < 2^15) over the box's height:
                 * sums of at most 2^8 points x 2^16 x 2^15 = 2^39, so
                 * the quotient is taken in two steps to stay in 64 bits */
                int64_t mx = sx[c] * 2048 / sw[c], my = sy[c] * 2048 / sw[c]; /* Q16 pixels */
                acc[2 * c] = ia_fix_add(acc[2 * c], (ia_fix)(mx * 65536 / bh));
                acc[2 * c + 1] = ia_fix_add(acc[2 * c + 1], (ia_fix)(my * 65536 / bh));
#endif
            }
            w->seg[t + 1][2 * c] = acc[2 * c];
            w->seg[t + 1][2 * c + 1] = acc[2 * c + 1];
        }
    }
    if (w->p.smooth > 0 && n > 2) ia__watch_smooth(w, from, n);
}

ia_fix ia_watch_box_aspect(const ia_watch *w)
{
    ia_fix bw, bh;
    if (!w) return 0;
    bw = ia_fix_sub(w->box[2], w->box[0]);
    bh = ia_fix_sub(w->box[3], w->box[1]);
    return bh > 0 ? ia_fix_div(bw, bh) : 0;
}

ia_fix ia_watch_box_height(const ia_watch *w)
{
    if (!w || w->rh < 1) return 0;
    return ia_fix_div(ia_fix_sub(w->box[3], w->box[1]), ia_fix_from_int(w->rh));
}

/* Rows [from, from + n) of the open segment on model m's KL axes into
 * w->proj (m->dim values a row), the path taken relative to row `from`
 * and moved to proj0 (the origin's projection). */
static void ia__watch_project(ia_watch *w, const ia_rec_model *m, const ia_fix *proj0, int from, int n)
{
    int k = m->flow.magnitude > 0 ? m->dim / 2 : m->dim, i, j;
    ia_fix base[INVANIM_TRAJ_MAX_DIM];
    ia_kl_project(&m->kl, w->seg[from], k, base);
    for (i = 0; i < n; i++) {
        ia_fix *y = w->proj + (size_t)i * (size_t)m->dim;
        ia_kl_project(&m->kl, w->seg[from + i], k, y);
        /* a path starts at the origin: KL coordinates are relative to the
         * training mean, so only from = 0 lands there; subtract the start */
        for (j = 0; j < k; j++) y[j] = ia_fix_add(ia_fix_sub(y[j], base[j]), proj0[j]);
        if (m->flow.magnitude > 0)
            for (j = 0; j < k; j++) y[k + j] = ia_fix_mul(y[j], m->flow.magnitude);
    }
}

/* The check model's verdict on rows [from, from + n) named `label`: 1
 * when its score for that class (over the class's spread when its
 * rejection is relative) is within its threshold.  w->proj and w->traj are
 * reused (the model's match is decided by then). */
static int ia__watch_check(ia_watch *w, int from, int n, const char *label)
{
    const ia_rec_model *c = w->check;
    int cls = ia_rec_find_class(c, label);
    ia_fix s;
    ia_rec_result r;
    if (cls < 0) return 0;
    ia__watch_project(w, c, w->check_proj0, from, n);
    if (ia_rec_prepare(w->proj, n, c->dim, &c->match, &w->traj) != IA_OK) return 0;
    if (ia_rec_classify(c, &w->traj, &r) != IA_OK) return 0;
    s = r.best[cls];
    if (s >= IA_FIX_MAX) return 0;
    if (c->reject_relative) {
        if (c->spread[cls] <= 0) return 0;
#ifdef INVANIM_FLOAT
        return s / c->spread[cls] <= c->reject;
#else
        return (((int64_t)s << 16) / c->spread[cls]) <= (int64_t)c->reject;
#endif
    }
    return s <= c->reject;
}

ia_status ia_watch_set_check(ia_watch *w, const ia_rec_model *check)
{
    const ia_rec_model *m;
    int c;
    if (!w) return IA_ERR_ARG;
    if (!check) { w->check = NULL; return IA_OK; }
    m = w->model;
    if (!m || check->kind != IA_REC_FLOW || check->dim < 1 || check->dim > INVANIM_TRAJ_MAX_DIM ||
        check->kl.dim != w->dim || check->flow.grid_x != w->p.grid_x || check->flow.grid_y != w->p.grid_y ||
        check->flow.cells_x != w->p.cells_x || check->flow.cells_y != w->p.cells_y ||
        (check->flow.box != 0) != (w->p.box != 0) || check->flow.smooth != w->p.smooth ||
        (check->flow.magnitude > 0 ? check->dim / 2 : check->dim) > check->kl.k)
        return IA_ERR_ARG;
    for (c = 0; c < m->nclass; c++)
        if (ia_rec_find_class(m, IA_REC_NONE) != c && ia_rec_find_class(check, m->label[c]) < 0) return IA_ERR_ARG;
    {
        ia_fix zero[IA_WATCH_MAX_DESC];
        memset(zero, 0, sizeof zero);
        ia_kl_project(&check->kl, zero, check->flow.magnitude > 0 ? check->dim / 2 : check->dim, w->check_proj0);
    }
    w->check = check;
    return IA_OK;
}

/* Recognise rows [from, from + n) of the open segment, the path taken
 * relative to row `from`.  1 when it matched a class. */
static int ia__watch_try(ia_watch *w, int from, int n, ia_rec_result *r)
{
    const ia_rec_model *m = w->model;
    if (w->p.box) ia__watch_box_path(w, from, n);
    ia__watch_project(w, m, w->proj0, from, n);
    w->tries++;
    if (ia_rec_prepare(w->proj, n, m->dim, &m->match, &w->traj) != IA_OK) return 0;
    if (ia_rec_classify(m, &w->traj, r) != IA_OK) return 0;
    if (w->p.box) ia_rec_gate_result(m, r, n - 1, ia_watch_box_aspect(w), ia_watch_box_height(w));
    if (r->cls >= 0 && w->check && !ia__watch_check(w, from, n, m->label[r->cls])) r->cls = -1;
    return r->cls >= 0;
}

/* Decide the open segment: recognise it (model) or hand it out (no model).
 * 1: an event; 0: not yet (too short, or it matched nothing). */
static int ia__watch_decide(ia_watch *w, ia_watch_event *ev)
{
    int n = w->last_moving - w->start + 2;
    if (n > w->len) n = w->len;
    if (w->last_moving - w->start + 1 < w->p.min_frames || n < 2) return 0;
    if (w->model) {
        ia_rec_result whole, part;
        int ok = ia__watch_try(w, 0, n, &whole), okp, start = w->start, i, best_from = 0;
        w->last_try.kind = IA_WATCH_NONE;
        w->last_try.rec = whole;
        w->last_try.start = w->start;
        w->last_try.end = w->last_moving;
        w->last_try.frame = w->frame - 1;
        for (i = 0; i < w->nresume; i++) {
            int r = w->resume[i];
            if (n - r < w->p.min_frames + 1) continue;
            okp = ia__watch_try(w, r, n - r, &part);
            if (okp && (!ok || part.score < whole.score)) {
                whole = part;
                ok = 1;
                start = w->resume_frame[i];
                best_from = r;
            }
        }
        if (!ok) return 0;
        if (w->p.box && w->nresume) ia__watch_box_path(w, best_from, n - best_from); /* the winner's path */
        if (w->model->min_frames[whole.cls] > 0 &&
            (int64_t)(n - best_from - 1) * 65536 < (int64_t)w->model->min_frames[whole.cls] * IA_WATCH_PART) {
            w->pending.kind = IA_WATCH_ACTION; /* its first part, it seems: wait for the rest */
            w->pending.rec = whole;
            w->pending.start = start;
            w->pending.end = w->last_moving;
            w->pending.frame = w->frame - 1;
            return 0;
        }
        ev->kind = IA_WATCH_ACTION;
        ev->rec = whole;
        ev->start = start;
        w->actions++;
    } else {
        if (w->p.box) ia__watch_box_path(w, 0, n);
        ev->kind = IA_WATCH_SEGMENT;
        ev->start = w->start;
    }
    ev->end = w->last_moving;
    ev->frame = w->frame - 1;
    w->len = n;
    return 1;
}

/* The newest frame's descriptor and energy from the tracked grid.  The
 * energy is the mean speed of the fastest quarter of the tracked points (at
 * least one): an arm waving moves a few points only, and the mean over
 * every point would depend on how much of the region is still. */
static void ia__watch_describe(ia_watch *w)
{
    int i, c, ncell = w->p.cells_x * w->p.cells_y, good = 0, top;
    int cnt[INVANIM_WATCH_MAX_CELLS];
    ia_fix speed[INVANIM_WATCH_MAX_POINTS];
#ifdef INVANIM_FLOAT
    double sx[INVANIM_WATCH_MAX_CELLS], sy[INVANIM_WATCH_MAX_CELLS], se = 0;
#else
    int64_t sx[INVANIM_WATCH_MAX_CELLS], sy[INVANIM_WATCH_MAX_CELLS], se = 0;
#endif
    for (c = 0; c < ncell; c++) { cnt[c] = 0; sx[c] = 0; sy[c] = 0; }
    for (i = 0; i < w->npts; i++) {
        ia_fix dx, dy, sp;
        int k;
        if (!w->status[i]) continue;
        dx = w->next[i].x - w->grid[i].x;
        dy = w->next[i].y - w->grid[i].y;
        c = w->cell[i];
        sx[c] += dx;
        sy[c] += dy;
        cnt[c]++;
        sp = ia_fix_sqrt(ia_fix_mul(dx, dx) + ia_fix_mul(dy, dy));
        for (k = good; k > 0 && speed[k - 1] < sp; k--) speed[k] = speed[k - 1]; /* descending */
        speed[k] = sp;
        good++;
    }
    w->tracked = good;
    top = (good + 3) / 4;
    for (i = 0; i < top; i++) se += speed[i];
    for (c = 0; c < ncell; c++) {
        if (!cnt[c]) { w->desc[2 * c] = 0; w->desc[2 * c + 1] = 0; continue; }
#ifdef INVANIM_FLOAT
        w->desc[2 * c] = (ia_fix)(sx[c] / ((double)cnt[c] * w->rh));
        w->desc[2 * c + 1] = (ia_fix)(sy[c] / ((double)cnt[c] * w->rh));
#else
        {
            int64_t den = (int64_t)cnt[c] * w->rh;
            w->desc[2 * c] = (ia_fix)((sx[c] >= 0 ? sx[c] + den / 2 : sx[c] - den / 2) / den);
            w->desc[2 * c + 1] = (ia_fix)((sy[c] >= 0 ? sy[c] + den / 2 : sy[c] - den / 2) / den);
        }
#endif
    }
#ifdef INVANIM_FLOAT
    w->energy = top ? (ia_fix)(se / ((double)top * w->rh)) : 0;
#else
    w->energy = top ? (ia_fix)((se + (int64_t)top * w->rh / 2) / ((int64_t)top * w->rh)) : 0;
#endif
    /* the noise floor: twice the median point speed of the quiet frames
     * (an average over the last eight or so), measured while nothing moves,
     * since during an action on a plain background most tracked points are
     * on the body */
    if (good && !w->active && w->energy <= w->p.on) {
        int32_t med = (int32_t)IA__MIN((int64_t)INT16_MAX / 2, (int64_t)ia__q5(speed[good / 2]));
        w->noise_q5 = w->noise_q5 ? (7 * w->noise_q5 + med + 4) / 8 : med;
    }
    w->floor_q5 = 2 * w->noise_q5;
}

ia_status ia_watch_frame(ia_watch *w, const ia_image *img, ia_watch_event *ev)
{
    ia_image roi;
    ia_status st;
    int nxt, i;
    if (!w || !img || !ev || !img->data || img->width != w->width || img->height != w->height ||
        img->stride < img->width)
        return IA_ERR_ARG;
    memset(ev, 0, sizeof *ev);
    ev->kind = IA_WATCH_NONE;
    ev->rec.cls = -1;
    roi.data = img->data + (size_t)w->ry * (size_t)img->stride + (size_t)w->rx;
    roi.width = w->rw;
    roi.height = w->rh;
    roi.stride = img->stride;
    nxt = w->cur < 0 ? 0 : 1 - w->cur;
    st = IA__WATCH_IS_LEAN(w) ? ia__watch_lean_build(w, &roi, nxt) /* section 18 */
                   : ia_pyramid_build(&w->pyr[nxt], &roi, w->p.levels, w->p.win, IA_PYR_DERIVS, w->mem[nxt], w->pyr_bytes);
    if (st != IA_OK) return st;
    if (w->cur < 0) {
        w->cur = nxt;
        w->energy = 0;
        memset(w->desc, 0, sizeof w->desc);
        w->frame++;
        return IA_OK;
    }
    st = IA__WATCH_IS_LEAN(w) ? ia__watch_lean_track(w, nxt) /* section 18 */
                   : ia_lk_track(&w->pyr[w->cur], &w->pyr[nxt], w->grid, w->next, w->status, NULL, w->npts, &w->lk);
    if (st != IA_OK) return st;
    w->cur = nxt;
    ia__watch_describe(w);
    w->frame++;
    /* The segment: frame w->frame - 1 is the newest. */
    if (!w->active) {
        if (w->energy <= w->p.on) return IA_OK;
        ia__watch_reset_segment(w);
        w->active = 1;
        w->start = w->frame - 1;
        w->last_moving = w->start;
        memset(w->seg[0], 0, sizeof w->seg[0]);
        w->len = 1;
    }
    if (w->len >= INVANIM_WATCH_MAX_FRAMES) { /* too long for an action: drop it */
        w->dropped++;
        ia__watch_reset_segment(w);
        return IA_OK;
    }
    for (i = 0; i < w->dim; i++) {
        w->acc[i] += w->desc[i];
        w->seg[w->len][i] = w->acc[i];
    }
    if (w->p.box) ia__watch_box_store(w, w->len - 1);
    w->len++;
    if (w->energy >= w->p.off) {
        if (w->tried) { /* motion again after a try that matched nothing */
            if (w->nresume == 4) {
                memmove(w->resume, w->resume + 1, 3 * sizeof w->resume[0]);
                memmove(w->resume_frame, w->resume_frame + 1, 3 * sizeof w->resume_frame[0]);
                w->nresume = 3;
            }
            w->resume[w->nresume] = w->len - 2;
            w->resume_frame[w->nresume] = w->frame - 1;
            w->nresume++;
        }
        w->quiet = 0;
        w->last_moving = w->frame - 1;
        w->tried = 0;
        return IA_OK;
    }
    w->quiet++;
    if (w->model && w->quiet >= w->p.hold && !w->tried) {
        w->tried = 1;
        if (ia__watch_decide(w, ev)) { ia__watch_reset_segment(w); return IA_OK; }
        /* box mode: a blip too short for any action (a jolt, a cut between
         * clips) is let go, not kept for what follows: its motion would
         * widen the next action's box */
        if (w->p.box && !w->nresume && w->last_moving - w->start + 1 < w->p.min_frames) {
            ia__watch_reset_segment(w);
            return IA_OK;
        }
    }
    if (w->quiet >= w->p.max_rest) {
        if (!w->model && ia__watch_decide(w, ev)) { ia__watch_reset_segment(w); return IA_OK; }
        if (w->model && w->pending.kind == IA_WATCH_ACTION) { /* no rest came: the part was all of it */
            *ev = w->pending;
            ev->frame = w->frame - 1;
            w->actions++;
        } else if (w->model) {
            w->dropped++;
        }
        ia__watch_reset_segment(w);
    }
    return IA_OK;
}

ia_status ia_watch_flush(ia_watch *w, ia_watch_event *ev)
{
    if (!w || !ev) return IA_ERR_ARG;
    memset(ev, 0, sizeof *ev);
    ev->rec.cls = -1;
    if (w->active) {
        if (!ia__watch_decide(w, ev) && w->model) {
            if (w->pending.kind == IA_WATCH_ACTION) { /* the part was all there is */
                *ev = w->pending;
                w->actions++;
            } else {
                w->dropped++;
            }
        }
        ia__watch_reset_segment(w);
    }
    return IA_OK;
}

const ia_fix *ia_watch_path(const ia_watch *w, int *n, int *stride)
{
    if (n) *n = w ? w->len : 0;
    if (stride) *stride = IA_WATCH_MAX_DESC;
    return w ? w->seg[0] : NULL;
}

int ia_watch_candidates(const ia_watch *w, const ia_watch_event *ev, ia_cand *cand, int max)
{
    const ia_rec_model *m;
    int c, k = 0;
    if (!w || !ev || !cand || !w->model || ev->kind != IA_WATCH_ACTION) return 0;
    m = w->model;
    for (c = 0; c < m->nclass && k < max; c++) {
        ia_fix s = ev->rec.best[c], r;
        if (s >= IA_FIX_MAX || c == ia_rec_find_class(m, IA_REC_NONE)) continue;
        r = s;
        if (m->spread[c] > 0) r = ia_fix_div(s, m->spread[c]);
        if (m->reject_relative ? r > m->reject : s > m->reject) continue;
        if (r > IA_FIX(60.0)) continue; /* exp(-1800): nothing */
        cand[k].sym = m->label[c];
        cand[k].like = ia_prob_exp(-(ia_fix_mul(r, r) / 2));
        k++;
    }
    return k;
}

/* ========================================================================
 * 18. Lean sparse LK for small boards
 *
 * Section 7 (chapter 3's optical flow) in less memory; not in the paper.
 * Bouguet's pyramidal LK exactly as section 7, for memory that cannot hold
 * padded int16 pyramids with derivatives: levels are plain uint8 (level 0
 * the caller's image, the others pyrDown's integer output as section 6
 * makes it), and each window's int16 intensities (times 2^IBITS) and
 * Scharr derivatives are made from a small patch of the level, reflected
 * (101) at its edges with zero derivatives outside the image: the values
 * section 6's padded planes hold at the same places.  The patches go
 * through section 7's kernels (ia__lk_prepare, ia__lk_mismatch,
 * ia__lk_sad) and its 2x2 solve, so the result is ia_lk_track's, bit for
 * bit; ia__lk8_point repeats ia__lk_point step for step on patches
 * (tests/test_lean.c holds the two to equality).
 * ====================================================================== */

size_t ia_pyramid_u8_bytes(int width, int height, int levels, int win)
{
    int lw[INVANIM_MAX_LEVELS], lh[INVANIM_MAX_LEVELS], n, l;
    size_t total = 0;
    if (width < 1 || height < 1 || width > INVANIM_MAX_IMAGE_DIM || height > INVANIM_MAX_IMAGE_DIM ||
        levels < 1 || levels > INVANIM_MAX_LEVELS || win < 3 || win > INVANIM_LK_MAX_WIN)
        return 0;
    n = ia__pyr_plan(width, height, levels, win, lw, lh);
    for (l = 1; l < n; l++) total += (size_t)lw[l] * (size_t)lh[l];
    return total;
}

/* pyrDown of s into d ((s->width + 1) / 2 x (s->height + 1) / 2), reading
 * s reflected at its edges: ia__pyr_down_row's sums on the pixels a padded
 * level holds there. */
static void ia__pyr_down_u8(const ia_image *s, const ia_image *d)
{
    uint16_t col[2 * IA__PYR_CHUNK + 4];
    int x0, x, y, k;
    for (y = 0; y < d->height; y++) {
        const uint8_t *r[5];
        for (k = 0; k < 5; k++) r[k] = s->data + (ptrdiff_t)ia__reflect101(2 * y - 2 + k, s->height) * s->stride;
        for (x0 = 0; x0 < d->width; x0 += IA__PYR_CHUNK) {
            int n = IA__MIN(IA__PYR_CHUNK, d->width - x0), st = 2 * x0 - 2, m = 2 * n + 3;
            for (x = 0; x < m; x++) {
                int c = st + x;
                if (c < 0 || c >= s->width) c = ia__reflect101(c, s->width);
                col[x] = (uint16_t)(r[0][c] + r[4][c] + 4 * (r[1][c] + r[3][c]) + 6 * r[2][c]);
            }
            for (x = 0; x < n; x++) {
                const uint16_t *q = col + 2 * x + 2;
                int v = q[-2] + q[2] + 4 * (q[-1] + q[1]) + 6 * q[0]; /* <= 256 * 255 */
                d->data[(ptrdiff_t)y * d->stride + x0 + x] = (uint8_t)((v + 128) >> 8);
            }
        }
    }
}

ia_status ia_pyramid_u8_build(ia_pyramid_u8 *pyr, const ia_image *src, int levels, int win, void *mem,
                              size_t mem_bytes)
{
    int lw[INVANIM_MAX_LEVELS], lh[INVANIM_MAX_LEVELS], n, l;
    size_t need;
    uint8_t *m = (uint8_t *)mem;
    if (!pyr || !src || !src->data || src->stride < src->width || (win & 1) == 0) return IA_ERR_ARG;
    if (src->width < 1 || src->height < 1 || src->width > INVANIM_MAX_IMAGE_DIM ||
        src->height > INVANIM_MAX_IMAGE_DIM || levels < 1 || levels > INVANIM_MAX_LEVELS || win < 3 ||
        win > INVANIM_LK_MAX_WIN)
        return IA_ERR_ARG;
    need = ia_pyramid_u8_bytes(src->width, src->height, levels, win);
    if (need > 0 && (!mem || mem_bytes < need)) return IA_ERR_NOMEM;
    n = ia__pyr_plan(src->width, src->height, levels, win, lw, lh);
    memset(pyr, 0, sizeof *pyr);
    pyr->levels = n;
    pyr->img[0] = *src;
    for (l = 1; l < n; l++) {
        ia_image *im = &pyr->img[l];
        im->data = m;
        im->width = lw[l];
        im->height = lh[l];
        im->stride = lw[l];
        m += (size_t)lw[l] * (size_t)lh[l];
        ia__pyr_down_u8(&pyr->img[l - 1], im);
    }
    return IA_OK;
}

/* A window's patch: rows 0..win and columns 0..pitch from its top-left
 * (what section 7's kernels read), int16. */
#define IA__LK8_PS (IA__LK_PITCH_MAX + 1)          /* patch stride */
#define IA__LK8_ROWS (IA__LK_WIN_MAX + 1)
#define IA__LK8_GS (IA__LK_PITCH_MAX + 3)          /* gathered bytes per row */

/* rows x cols pixels of im from (x0, y0), reflected (101) at the edges. */
static void ia__lk8_gather(const ia_image *im, int x0, int y0, int cols, int rows, uint8_t *dst, int dstride)
{
    int x, y;
    for (y = 0; y < rows; y++) {
        const uint8_t *r = im->data + (ptrdiff_t)ia__reflect101(y0 + y, im->height) * im->stride;
        uint8_t *d = dst + (ptrdiff_t)y * dstride;
        if (x0 >= 0 && x0 + cols <= im->width) memcpy(d, r + x0, (size_t)cols);
        else for (x = 0; x < cols; x++) d[x] = r[ia__reflect101(x0 + x, im->width)];
    }
}

/* The previous image's window from top-left (x0, y0): intensities times
 * 2^IBITS and Scharr derivatives (zero outside the image), each
 * (win + 1) x (pitch + 1) with stride IA__LK8_PS. */
static void ia__lk8_prev_patch(const ia_image *im, int x0, int y0, int win, int16_t *pi, int16_t *px,
                               int16_t *py)
{
    uint8_t g[(IA__LK8_ROWS + 2) * IA__LK8_GS];
    const int cols = IA__LK_PITCH(win) + 1, gs = IA__LK8_GS;
    int x, y;
    ia__lk8_gather(im, x0 - 1, y0 - 1, cols + 2, win + 3, g, gs);
    for (y = 0; y <= win; y++) {
        const uint8_t *s0 = g + (ptrdiff_t)y * gs + 1, *s1 = s0 + gs, *s2 = s1 + gs;
        int16_t *di = pi + y * IA__LK8_PS, *dx = px + y * IA__LK8_PS, *dy = py + y * IA__LK8_PS;
        int yin = y0 + y >= 0 && y0 + y < im->height;
        for (x = 0; x < cols; x++) {
            di[x] = (int16_t)(s1[x] << IA__LK_IBITS);
            if (yin && x0 + x >= 0 && x0 + x < im->width) {
                dx[x] = (int16_t)(3 * (s0[x + 1] + s2[x + 1] - s0[x - 1] - s2[x - 1]) + 10 * (s1[x + 1] - s1[x - 1]));
                dy[x] = (int16_t)(3 * (s2[x - 1] + s2[x + 1] - s0[x - 1] - s0[x + 1]) + 10 * (s2[x] - s0[x]));
            } else {
                dx[x] = 0;
                dy[x] = 0;
            }
        }
    }
}

/* The next image's window from top-left (x0, y0): intensities only. */
static void ia__lk8_next_patch(const ia_image *im, int x0, int y0, int win, int16_t *pj)
{
    uint8_t g[IA__LK8_ROWS * IA__LK8_PS];
    const int cols = IA__LK_PITCH(win) + 1;
    int x, y;
    ia__lk8_gather(im, x0, y0, cols, win + 1, g, IA__LK8_PS);
    for (y = 0; y <= win; y++)
        for (x = 0; x < cols; x++)
            pj[y * IA__LK8_PS + x] = (int16_t)(g[y * IA__LK8_PS + x] << IA__LK_IBITS);
}

typedef struct ia__lk8_ctx {
    const ia_pyramid_u8 *prev, *next;
    const ia_lk_params *p;
    int levels, win;
    ia_fix half;
    ia__lk_eps2_t eps2;
    int16_t pi[IA__LK8_ROWS * IA__LK8_PS], px[IA__LK8_ROWS * IA__LK8_PS], py[IA__LK8_ROWS * IA__LK8_PS];
    int16_t pj[IA__LK8_ROWS * IA__LK8_PS];
} ia__lk8_ctx;

/* ia__lk_point on lean pyramids (keep the two in step). */
static int ia__lk8_point(ia__lk8_ctx *c, ia_point p0, ia_point guess, const int16_t *wr, ia__lk_win *wd,
                         ia_point *out, ia_point *top)
{
    ia_fix nx = 0, ny = 0;
    int ok = 1, l;
    for (l = c->levels - 1; l >= 0; l--) {
        const ia_image *im = &c->prev->img[l], *jm = &c->next->img[l];
        ia_fix px = ia_fix_sub(ia__fix_scale_pow2(p0.x, -l), c->half);
        ia_fix py = ia_fix_sub(ia__fix_scale_pow2(p0.y, -l), c->half);
        ia__bilin bl, lb;
        ia__lk_sys sys;
        int64_t g[6];
        ia_fix pdx = 0, pdy = 0;
        int j;
        ia__lk_level_start(l, c->levels, c->p->flags, guess, px, py, c->half, &nx, &ny);
        ia__bilin_make(&bl, px, py);
        if (!ia__lk_inside(im, bl.ix, bl.iy, c->win)) {
            if (l == 0) ok = 0;
            continue;
        }
        ia__lk8_prev_patch(im, bl.ix, bl.iy, c->win, c->pi, c->px, c->py);
        lb = bl;
        lb.ix = 0;
        lb.iy = 0;
        ia__lk_prepare(c->pi, c->px, c->py, IA__LK8_PS, &lb, c->win, l > 1 ? NULL : wr, wd, g);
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
            ia__lk8_next_patch(jm, bl.ix, bl.iy, c->win, c->pj);
            lb = bl;
            lb.ix = 0;
            lb.iy = 0;
            ia__lk_mismatch(c->pj, IA__LK8_PS, &lb, c->win, wd, b);
            ia__lk_step(&sys, b, &dx, &dy);
            if (ia__lk_advance(&nx, &ny, dx, dy, &pdx, &pdy, j, l, c->eps2)) break;
        }
        if (!ok) break;
    }
    return ia__lk_finish(&c->next->img[0], nx, ny, c->half, ok, out, top);
}

ia_status ia_lk_track_u8(const ia_pyramid_u8 *prev, const ia_pyramid_u8 *next, const ia_point *prev_pts,
                         ia_point *next_pts, uint8_t *status, ia_fix *err, int n, const ia_lk_params *p)
{
    ia__lk8_ctx c;
    ia__lk_win wd;
    int16_t wr[IA__LK_WIN_MAX * IA__LK_PITCH_MAX];
    int levels, i, l, win, uniform;
    if (!prev || !next || !p || (n > 0 && (!prev_pts || !next_pts || !status)) || n < 0) return IA_ERR_ARG;
    if (!ia__lk_params_ok(p)) return IA_ERR_ARG;
    win = p->win;
    levels = IA__MIN(IA__MIN(prev->levels, next->levels), p->max_level + 1);
    if (levels < 1) return IA_ERR_ARG;
    for (l = 0; l < levels; l++)
        if (!prev->img[l].data || !next->img[l].data || prev->img[l].width != next->img[l].width ||
            prev->img[l].height != next->img[l].height)
            return IA_ERR_ARG;
    uniform = ia__lk_setup(p, wr, &c.half, &c.eps2);
    c.prev = prev;
    c.next = next;
    c.p = p;
    c.levels = levels;
    c.win = win;
    for (i = 0; i < n; i++) {
        ia_point top, guess = next_pts[i];
        int ok = ia__lk8_point(&c, prev_pts[i], guess, uniform ? NULL : wr, &wd, &next_pts[i], &top);
        if (!ok && !uniform) {
            ia_point out;
            ok = ia__lk8_point(&c, prev_pts[i], guess, NULL, &wd, &out, &top);
            if (ok) next_pts[i] = out;
        }
        if (ok && err) {
            ia__bilin bl;
            int64_t sad;
            ia__bilin_make(&bl, top.x, top.y);
            ia__lk8_next_patch(&next->img[0], bl.ix, bl.iy, win, c.pj);
            bl.ix = 0;
            bl.iy = 0;
            sad = ia__lk_sad(c.pj, IA__LK8_PS, &bl, win, &wd);
            err[i] = ia__lk_err_of(sad, win);
        } else if (err) {
            err[i] = 0;
        }
        status[i] = (uint8_t)ok;
    }
    return IA_OK;
}

/* ia_watch on lean pyramids: its work area holds this header, the coarser
 * levels of two frames (alternating as the fast path's two pyramids) and,
 * for IA_WATCH_LEAN, the previous frame's region. */
typedef struct ia__watch_lean {
    ia_pyramid_u8 pyr[2];
    uint8_t *levels[2];
    size_t level_bytes;
    uint8_t *copy;          /* NULL for IA_WATCH_LEAN_KEEP */
} ia__watch_lean;

static int ia__watch_lean_mode(const ia_flow_params *p)
{
    return p->lean ? p->lean : INVANIM_WATCH_LEAN;
}

static size_t ia__watch_lean_bytes(int rw, int rh, const ia_flow_params *p)
{
    int mode = ia__watch_lean_mode(p);
    size_t lv = (ia_pyramid_u8_bytes(rw, rh, p->levels, p->win) + 15) & ~(size_t)15;
    size_t total = ((sizeof(ia__watch_lean) + 15) & ~(size_t)15) + 2 * lv + 16;
    if (mode == IA_WATCH_LEAN) total += (size_t)rw * (size_t)rh;
    return total;
}

static ia_status ia__watch_lean_setup(ia_watch *w, void *work, size_t bytes)
{
    unsigned char *base;
    ia__watch_lean *L;
    size_t lv;
    if (w->p.lean != IA_WATCH_LEAN && w->p.lean != IA_WATCH_LEAN_KEEP) return IA_ERR_ARG;
    if (!work || bytes < ia__watch_lean_bytes(w->rw, w->rh, &w->p)) return IA_ERR_NOMEM;
    base = (unsigned char *)work;
    base += (16 - ((uintptr_t)base & 15)) & 15;
    L = (ia__watch_lean *)(void *)base;
    memset(L, 0, sizeof *L);
    lv = (ia_pyramid_u8_bytes(w->rw, w->rh, w->p.levels, w->p.win) + 15) & ~(size_t)15;
    base += (sizeof(ia__watch_lean) + 15) & ~(size_t)15;
    L->levels[0] = base;
    L->levels[1] = base + lv;
    L->level_bytes = lv;
    L->copy = w->p.lean == IA_WATCH_LEAN ? base + 2 * lv : NULL;
    w->mem[0] = (unsigned char *)L;
    w->mem[1] = NULL;
    w->pyr_bytes = ia__watch_lean_bytes(w->rw, w->rh, &w->p);
    return IA_OK;
}

/* IA_WATCH_LEAN: the newest frame's region into the copy, which becomes
 * that pyramid's level 0 (its coarser levels are built already). */
static void ia__watch_lean_keep(ia_watch *w, ia__watch_lean *L, int slot)
{
    ia_image *im = &L->pyr[slot].img[0];
    int y;
    if (!L->copy) return;
    for (y = 0; y < w->rh; y++)
        memcpy(L->copy + (size_t)y * (size_t)w->rw, im->data + (ptrdiff_t)y * im->stride, (size_t)w->rw);
    im->data = L->copy;
    im->stride = w->rw;
}

static ia_status ia__watch_lean_build(ia_watch *w, const ia_image *roi, int nxt)
{
    ia__watch_lean *L = (ia__watch_lean *)(void *)w->mem[0];
    ia_status st = ia_pyramid_u8_build(&L->pyr[nxt], roi, w->p.levels, w->p.win, L->levels[nxt], L->level_bytes);
    if (st == IA_OK && w->cur < 0) ia__watch_lean_keep(w, L, nxt);
    return st;
}

static ia_status ia__watch_lean_track(ia_watch *w, int nxt)
{
    ia__watch_lean *L = (ia__watch_lean *)(void *)w->mem[0];
    ia_status st = ia_lk_track_u8(&L->pyr[w->cur], &L->pyr[nxt], w->grid, w->next, w->status, NULL, w->npts, &w->lk);
    if (st == IA_OK) ia__watch_lean_keep(w, L, nxt);
    return st;
}

/* ========================================================================
 * 19. The motion database: eigenspace recovery, partial matching, priors
 *
 * The paper's chapter 5.1: what a shot never shows (the legs below the
 * frame) is completed from a database of other motions, by the
 * eigenspace (the observed part fixes the coordinates, eqs. 4-7) or by
 * the nearest sample on the observed part (eq. 8), smoothed so frames
 * the database matches well move least.
 * ====================================================================== */
int ia_skeleton_mismatch(const ia_skeleton *a, const ia_skeleton *b)
{
    int j, k, n;
    if (!a || !b) return 0;
    n = IA__MIN(a->njoints, b->njoints);
    for (j = 0; j < n; j++) {
        const ia_joint *x = &a->j[j], *y = &b->j[j];
        if (x->parent != y->parent || x->end_site != y->end_site || x->nchannels != y->nchannels) return j;
        for (k = 0; k < INVANIM_MAX_NAME; k++) {
            if (x->name[k] != y->name[k]) return j;
            if (!x->name[k]) break;
        }
        for (k = 0; k < x->nchannels; k++)
            if (x->channel[k] != y->channel[k]) return j;
    }
    return a->njoints == b->njoints ? -1 : n;
}

size_t ia_db_bytes(int max_samples, int dim)
{
    if (max_samples < 1 || max_samples > INVANIM_DB_MAX_SAMPLES || dim < 3 || dim > INVANIM_KL_MAX_DIM) return 0;
    return IA_DB_BYTES(max_samples, dim);
}

ia_status ia_db_init(ia_db *db, const ia_skeleton *s, const ia_posevec_layout *l, int max, void *mem,
                     size_t bytes)
{
    ia_status st;
    if (!db || !s || !mem || max < 1 || max > INVANIM_DB_MAX_SAMPLES) return IA_ERR_ARG;
    memset(db, 0, sizeof *db);
    if (l) {
        if (l->njoints < 1 || l->njoints > INVANIM_MAX_JOINTS || l->dim != 3 * l->njoints || l->dim > INVANIM_KL_MAX_DIM)
            return IA_ERR_ARG;
        db->layout = *l;
    } else {
        st = ia_posevec_layout_default(s, INVANIM_KL_MAX_DIM, &db->layout);
        if (st) return st;
    }
    db->layout.has_ref = 0;
    db->dim = db->layout.dim;
    if (bytes < IA_DB_BYTES(max, db->dim)) return IA_ERR_NOMEM;
    db->max = max;
    db->x = (ia_fix *)mem;
    db->start = (int32_t *)(void *)(db->x + (size_t)max * db->dim);
    db->clip = 0;
    return IA_OK;
}

void ia_db_ref_add(ia_db *db, const ia_skeleton *s, const ia_pose *p)
{
    ia_rot3 rot[INVANIM_MAX_JOINTS];
    int j, e;
    if (!db || !s || !p || db->n || db->layout.has_ref) return;
    ia_posevec_rotations(s, &db->layout, p, rot, NULL);
    for (j = 0; j < db->layout.njoints; j++)
        for (e = 0; e < 9; e++) {
#ifdef INVANIM_FLOAT
            float u = rot[j].m[e / 3][e % 3] * 1073741824.0f;
            db->refsum[j][e] += (int64_t)(u >= 0 ? u + 0.5f : u - 0.5f);
#else
            db->refsum[j][e] += rot[j].m[e / 3][e % 3];
#endif
        }
    db->nref++;
}

ia_status ia_db_ref_done(ia_db *db)
{
    int j, e;
    if (!db || db->n || !db->nref || db->layout.has_ref) return IA_ERR_ARG;
    for (j = 0; j < db->layout.njoints; j++) {
        ia_rot3 *r = &db->layout.ref[j];
        for (e = 0; e < 9; e++) {
            int64_t m = db->refsum[j][e] >= 0 ? (db->refsum[j][e] + db->nref / 2) / db->nref
                                               : -((-db->refsum[j][e] + db->nref / 2) / db->nref);
#ifdef INVANIM_FLOAT
            r->m[e / 3][e % 3] = (float)m / 1073741824.0f;
#else
            r->m[e / 3][e % 3] = (ia_unit)m;
#endif
        }
        ia_rot3_orthonormalize(r);
    }
    db->layout.has_ref = 1;
    return IA_OK;
}

void ia_db_new_clip(ia_db *db)
{
    if (db) db->clip = db->n;
}

ia_status ia_db_add(ia_db *db, const ia_skeleton *s, const ia_pose *p)
{
    if (!db || !s || !p || !db->x) return IA_ERR_ARG;
    if (db->n >= db->max) return IA_ERR_CAPACITY;
    ia_posevec(s, &db->layout, p, db->x + (size_t)db->n * db->dim);
    db->start[db->n] = db->clip;
    db->n++;
    return IA_OK;
}

ia_status ia_db_train(ia_db *db, int k, void *work, size_t bytes)
{
    ia_status st;
    ia_fix left;
    int i;
    if (!db || db->n < 2 || k < 1 || k > db->dim || k > INVANIM_KL_MAX_AXES) return IA_ERR_ARG;
    st = ia_kl_train(db->x, db->n, db->dim, k, &db->kl, work, bytes);
    if (st) { db->kl.k = 0; return st; }
    left = db->kl.total_var;
    for (i = 0; i < k; i++) left = ia_fix_sub(left, db->kl.var[i]);
    db->noise = db->dim > k ? left / (db->dim - k) : 0;
    if (db->noise < IA_FIX(1.0 / 4096)) db->noise = IA_FIX(1.0 / 4096);
    return IA_OK;
}

ia_fix ia_db_explained(const ia_db *db, int i)
{
    if (!db || i < 0 || i >= db->kl.k || db->kl.total_var <= 0) return 0;
    return ia_fix_div(db->kl.var[i], db->kl.total_var);
}

int ia_db_observed(const ia_db *db, const uint8_t *hidden, uint8_t *obs)
{
    int i, c, n = 0;
    if (!db || !obs) return 0;
    for (i = 0; i < db->layout.njoints; i++) {
        int h = hidden && hidden[db->layout.joint[i]];
        for (c = 0; c < 3; c++) obs[3 * i + c] = (uint8_t)!h;
        n += h ? 0 : 3;
    }
    return n;
}

/* Component i of the pose mean + sum_j axis_j y_j (the first k axes): the
 * eigenspace's x = E y of eq. (4), one row. */
static ia_fix ia__kl_expand(const ia_kl *kl, int i, const ia_fix *y, int k)
{
    int j;
#ifdef INVANIM_FLOAT
    double acc = kl->mean[i];
    for (j = 0; j < k; j++) acc += (double)kl->axis[j][i] * y[j];
    return (ia_fix)acc;
#else
    int64_t acc = (int64_t)kl->mean[i] * 65536; /* not a shift: the mean may be negative */
    for (j = 0; j < k; j++) acc += (int64_t)kl->axis[j][i] * y[j];
    return ia__sat32(ia__rshift_round(acc, 16));
#endif
}

#ifndef IA__DB_SIGMAS
#define IA__DB_SIGMAS 3.0
#endif
ia_status ia_db_recover(const ia_db *db, const ia_fix *x, const uint8_t *obs, int k, ia_fix ridge,
                        ia_fix *out, ia_fix *y)
{
    ia_fix a[INVANIM_KL_MAX_AXES * INVANIM_KL_MAX_AXES], b[INVANIM_KL_MAX_AXES], c[INVANIM_KL_MAX_AXES];
    ia_fix d[INVANIM_KL_MAX_DIM];
    const ia_kl *kl;
    int i, j, l, dim;
    ia_status st;
    if (!db || !x || !obs || !out || db->kl.k < 1 || k < 1 || k > db->kl.k || ridge < 0) return IA_ERR_ARG;
    kl = &db->kl;
    dim = kl->dim;
    for (i = 0; i < dim; i++) d[i] = obs[i] ? ia_fix_sub(x[i], kl->mean[i]) : 0;
    for (j = 0; j < k; j++) {
#ifdef INVANIM_FLOAT
        double acc = 0;
        for (i = 0; i < dim; i++) if (obs[i]) acc += (double)kl->axis[j][i] * d[i];
        b[j] = (ia_fix)acc;
        for (l = 0; l <= j; l++) {
            double s = 0;
            for (i = 0; i < dim; i++) if (obs[i]) s += (double)kl->axis[j][i] * kl->axis[l][i];
            a[j * k + l] = a[l * k + j] = (ia_fix)s;
        }
#else
        int64_t acc = 0;
        for (i = 0; i < dim; i++) if (obs[i]) acc += (int64_t)kl->axis[j][i] * d[i];
        b[j] = ia__sat32(ia__rshift_round(acc, 16));
        for (l = 0; l <= j; l++) {
            int64_t s = 0;
            for (i = 0; i < dim; i++) if (obs[i]) s += (int64_t)kl->axis[j][i] * kl->axis[l][i];
            a[j * k + l] = a[l * k + j] = ia__sat32(ia__rshift_round(s, 16));
        }
#endif
        if (ridge > 0) {
            ia_fix v = kl->var[j] > IA_FIX(1.0 / 16384) ? kl->var[j] : IA_FIX(1.0 / 16384);
            a[j * k + j] = ia_fix_add(a[j * k + j], ia_fix_div(ia_fix_mul(ridge, db->noise), v));
        }
    }
    st = ia_chol_factor(a, k);
    if (st) return st;
    st = ia_chol_solve(a, k, b, c);
    if (st) return st;
    if (ridge > 0) /* within IA__DB_SIGMAS standard deviations of each axis: no extrapolation */
        for (j = 0; j < k; j++) {
            ia_fix lim = ia_fix_mul(IA_FIX(IA__DB_SIGMAS), ia_fix_sqrt(kl->var[j]));
            if (c[j] > lim) c[j] = lim;
            if (c[j] < -lim) c[j] = -lim;
        }
    for (i = 0; i < dim; i++) {
        if (obs[i]) { out[i] = x[i]; continue; }
        out[i] = ia__kl_expand(kl, i, c, k);
    }
    if (y) for (j = 0; j < k; j++) y[j] = c[j];
    return IA_OK;
}

int ia_db_match(const ia_db *db, const ia_fix *x, const uint8_t *obs, ia_fix *dist)
{
    return ia_db_match_seq(db, x, 1, 0, 0, obs, dist);
}

int ia_db_match_seq(const ia_db *db, const ia_fix *xs, int n, int t, int half, const uint8_t *obs, ia_fix *dist)
{
    int r, i, o, best = -1;
#ifdef INVANIM_FLOAT
    double bd = 0;
#else
    uint64_t bd = 0;
#endif
    if (dist) *dist = IA_FIX_MAX;
    if (!db || !xs || !obs || db->n < 1 || n < 1 || t < 0 || t >= n || half < 0) return -1;
    for (r = 0; r < db->n; r++) {
#ifdef INVANIM_FLOAT
        double acc = 0;
#else
        uint64_t acc = 0;
#endif
        for (o = -half; o <= half; o++) {
            int tt = t + o, rr = r + o;
            const ia_fix *x, *s;
            if (tt < 0) tt = 0;
            if (tt >= n) tt = n - 1;
            if (rr < db->start[r]) rr = db->start[r];
            while (rr > r && (rr >= db->n || db->start[rr] != db->start[r])) rr--;
            x = xs + (size_t)tt * db->dim;
            s = db->x + (size_t)rr * db->dim;
#ifdef INVANIM_FLOAT
            for (i = 0; i < db->dim; i++)
                if (obs[i]) { double e = (double)x[i] - s[i]; acc += e * e; }
#else
            for (i = 0; i < db->dim; i++)
                if (obs[i]) { int64_t e = (int64_t)x[i] - s[i]; acc += (uint64_t)(e * e); }
#endif
        }
        if (best < 0 || acc < bd) { best = r; bd = acc; }
    }
    if (dist) {
#ifdef INVANIM_FLOAT
        *dist = (ia_fix)sqrt(bd / (2 * half + 1));
#else
        uint64_t q = ia__isqrt64(bd / (uint64_t)(2 * half + 1));
        *dist = q > (uint64_t)INT32_MAX ? IA_FIX_MAX : (ia_fix)q;
#endif
    }
    return best;
}

ia_status ia_db_match_all(const ia_db *db, const ia_fix *xs, int n, int half, const uint8_t *obs, int *best,
                          ia_fix *dist, void *work, size_t bytes)
{
#ifdef INVANIM_FLOAT
    double *rows;
#else
    uint64_t *rows;
#endif
    int w = 2 * half + 1, t, u, r, i, o, next = 0;
    if (!db || !xs || !obs || !best || db->n < 1 || n < 1 || half < 0) return IA_ERR_ARG;
    if (!work || bytes < IA_DB_MATCH_WORK_BYTES(db->n, half)) return IA_ERR_NOMEM;
#ifdef INVANIM_FLOAT
    rows = (double *)work;
#else
    rows = (uint64_t *)work;
#endif
    for (t = 0; t < n; t++) {
        int b = -1;
#ifdef INVANIM_FLOAT
        double bd = 0;
#else
        uint64_t bd = 0;
#endif
        /* frame u's squared distances to every sample in ring slot u % w */
        for (; next < n && next <= t + half; next++) {
            const ia_fix *x = xs + (size_t)next * db->dim;
            u = next % w;
            for (r = 0; r < db->n; r++) {
                const ia_fix *s = db->x + (size_t)r * db->dim;
#ifdef INVANIM_FLOAT
                double acc = 0;
                for (i = 0; i < db->dim; i++)
                    if (obs[i]) { double e = (double)x[i] - s[i]; acc += e * e; }
#else
                uint64_t acc = 0;
                for (i = 0; i < db->dim; i++)
                    if (obs[i]) { int64_t e = (int64_t)x[i] - s[i]; acc += (uint64_t)(e * e); }
#endif
                rows[(size_t)u * db->n + r] = acc;
            }
        }
        for (r = 0; r < db->n; r++) {
#ifdef INVANIM_FLOAT
            double acc = 0;
#else
            uint64_t acc = 0;
#endif
            for (o = -half; o <= half; o++) {
                int tt = t + o, rr = r + o;
                if (tt < 0) tt = 0;
                if (tt >= n) tt = n - 1;
                if (rr < db->start[r]) rr = db->start[r];
                while (rr > r && (rr >= db->n || db->start[rr] != db->start[r])) rr--;
                acc += rows[(size_t)(tt % w) * db->n + rr];
            }
            if (b < 0 || acc < bd) { b = r; bd = acc; }
        }
        best[t] = b;
        if (dist) {
#ifdef INVANIM_FLOAT
            dist[t] = (ia_fix)sqrt(bd / w);
#else
            uint64_t q = ia__isqrt64(bd / (uint64_t)w);
            dist[t] = q > (uint64_t)INT32_MAX ? IA_FIX_MAX : (ia_fix)q;
#endif
        }
    }
    return IA_OK;
}

ia_fix ia_db_confidence(ia_fix dist)
{
    if (dist < IA_FIX(1.0 / 1024)) dist = IA_FIX(1.0 / 1024);
    return ia_fix_div(IA_FIX_ONE, dist);
}

void ia_posevec_joint_rotation(const ia_posevec_layout *l, const ia_fix *v, int i, ia_rot3 *rot)
{
    ia_rot3 e;
    if (!l || !v || !rot || i < 0 || i >= l->njoints) return;
    ia_rot3_from_rotvec(&e, ia_vec3_make(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
    if (l->has_ref) {
        ia_rot3_mul(&l->ref[i], &e, rot);
        ia_rot3_orthonormalize(rot);
    } else {
        *rot = e;
    }
}

void ia_posevec_recentre(ia_fix *x, int n, int dim, const ia_fix *to, ia_fix *mean)
{
    int t, c;
    if (!x || n < 1 || dim < 1) return;
    for (c = 0; c < dim; c++) {
        ia_fix m, shift;
#ifdef INVANIM_FLOAT
        double acc = 0;
        for (t = 0; t < n; t++) acc += x[(size_t)t * dim + c];
        m = (ia_fix)(acc / n);
#else
        int64_t acc = 0;
        for (t = 0; t < n; t++) acc += x[(size_t)t * dim + c];
        m = (ia_fix)(acc >= 0 ? (acc + n / 2) / n : -((-acc + n / 2) / n));
#endif
        if (mean) mean[c] = m;
        shift = ia_fix_sub(to ? to[c] : 0, m);
        for (t = 0; t < n; t++) x[(size_t)t * dim + c] = ia_fix_add(x[(size_t)t * dim + c], shift);
    }
}

/* (D^T D)(t, t + off) for the second-difference operator D of n points
 * (rows r = 1..n-2: z_{r-1} - 2 z_r + z_{r+1}), off 0..2. */
static int ia__dd(int n, int t, int off)
{
    int r, s = 0;
    for (r = t - 1; r <= t + 1; r++) {
        int u = t + off;
        if (r < 1 || r > n - 2 || u > r + 1) continue;
        s += (t == r ? -2 : 1) * (u == r ? -2 : 1);
    }
    return s;
}

#ifndef INVANIM_FLOAT
/* round(num / den) for den > 0. */
static int64_t ia__div64_round(int64_t num, ia_fix den)
{
    return num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
}
#endif

ia_status ia_db_smooth(ia_fix *v, int n, int dim, int stride, const ia_fix *conf, ia_fix lambda, void *work,
                       size_t bytes)
{
    ia_fix *l0, *l1, *l2, *w;
    int t, c;
#ifdef INVANIM_FLOAT
    double *y, mean = 0;
#else
    int64_t *y, mean = 0;
#endif
    if (!v || !conf || n < 1 || dim < 1 || stride < dim || lambda < 0 || lambda > IA_FIX(4096)) return IA_ERR_ARG;
    if (lambda == 0 || n < 3) return IA_OK;
    if (!work || bytes < IA_DB_SMOOTH_WORK_BYTES(n)) return IA_ERR_NOMEM;
#ifdef INVANIM_FLOAT
    y = (double *)work;
#else
    y = (int64_t *)work;
#endif
    l0 = (ia_fix *)(void *)(y + n);
    l1 = l0 + n;
    l2 = l1 + n;
    w = l2 + n;
    for (t = 0; t < n; t++) mean += conf[t] > 0 ? conf[t] : 0;
#ifdef INVANIM_FLOAT
    mean /= n;
#else
    mean = (mean + n / 2) / n;
#endif
    if (mean <= 0) mean = 1;
    for (t = 0; t < n; t++) {
        ia_fix q = ia_fix_div(conf[t] > 0 ? conf[t] : 0, (ia_fix)mean);
        if (q < IA_FIX(1.0 / 256)) q = IA_FIX(1.0 / 256);
        if (q > IA_FIX(64)) q = IA_FIX(64);
        w[t] = q;
    }
    /* banded Cholesky of W + lambda D^T D: L(t,t) = l0, L(t,t-1) = l1,
     * L(t,t-2) = l2 */
    for (t = 0; t < n; t++) {
        ia_fix a0 = ia_fix_add(w[t], lambda * ia__dd(n, t, 0)), d;
        ia_fix m2 = t >= 2 ? ia_fix_div(lambda * ia__dd(n, t - 2, 2), l0[t - 2]) : 0;
        ia_fix m1 = 0;
        if (t >= 1) {
            ia_fix a1 = lambda * ia__dd(n, t - 1, 1);
            if (t >= 2) a1 = ia_fix_sub(a1, ia_fix_mul(m2, l1[t - 1]));
            m1 = ia_fix_div(a1, l0[t - 1]);
        }
        d = ia_fix_sub(ia_fix_sub(a0, ia_fix_mul(m1, m1)), ia_fix_mul(m2, m2));
        if (d <= 0) return IA_ERR_SINGULAR;
        l0[t] = ia_fix_sqrt(d);
        l1[t] = m1;
        l2[t] = m2;
    }
    for (c = 0; c < dim; c++) {
        /* the column's mean taken out first (the smoother keeps constants),
         * so the 64-bit solve works on small numbers */
#ifdef INVANIM_FLOAT
        double cm = 0;
        for (t = 0; t < n; t++) cm += v[(size_t)t * stride + c];
        cm /= n;
        for (t = 0; t < n; t++) {
            double b = (double)w[t] * (v[(size_t)t * stride + c] - cm);
            if (t >= 1) b -= (double)l1[t] * y[t - 1];
            if (t >= 2) b -= (double)l2[t] * y[t - 2];
            y[t] = b / l0[t];
        }
        for (t = n - 1; t >= 0; t--) {
            double b = y[t];
            if (t + 1 < n) b -= (double)l1[t + 1] * y[t + 1];
            if (t + 2 < n) b -= (double)l2[t + 2] * y[t + 2];
            y[t] = b / l0[t];
        }
        for (t = 0; t < n; t++) v[(size_t)t * stride + c] = (ia_fix)(y[t] + cm);
#else
        int64_t cs = 0;
        ia_fix cm;
        for (t = 0; t < n; t++) cs += v[(size_t)t * stride + c];
        cm = (ia_fix)(cs >= 0 ? (cs + n / 2) / n : -((-cs + n / 2) / n));
        /* y and z in Q32: l (Q16) times y (Q32) >> 16 */
        for (t = 0; t < n; t++) {
            int64_t b = (int64_t)w[t] * ((int64_t)v[(size_t)t * stride + c] - cm);
            if (t >= 1) b -= ia__rshift_round((int64_t)l1[t] * y[t - 1], 16);
            if (t >= 2) b -= ia__rshift_round((int64_t)l2[t] * y[t - 2], 16);
            y[t] = ia__div64_round(b * 65536, l0[t]);
        }
        for (t = n - 1; t >= 0; t--) {
            int64_t b = y[t];
            if (t + 1 < n) b -= ia__rshift_round((int64_t)l1[t + 1] * y[t + 1], 16);
            if (t + 2 < n) b -= ia__rshift_round((int64_t)l2[t + 2] * y[t + 2], 16);
            y[t] = ia__div64_round(b * 65536, l0[t]);
        }
        for (t = 0; t < n; t++) v[(size_t)t * stride + c] = ia__sat32(ia__rshift_round(y[t], 16) + cm);
#endif
    }
    return IA_OK;
}

/* ========================================================================
 * 20. Sound: power, onsets, tempo, and the sound-action model (eq. (10))
 *
 * The features (ia_sound) are integer arithmetic throughout, so the fixed
 * and float builds give the same numbers; only the conversion of the
 * outputs to ia_fix differs.  Power is exact (a 64-bit sum of squares);
 * the onset's logarithms are ia__sound_log2's, exact to 2^-16; the tempo
 * and phase follow from them by integer sums.  tests/test_sound.c holds
 * them to an independent double-precision implementation on the dance
 * music.
 * ====================================================================== */

/* log2 v in Q16.16 for v >= 1 (0 for v = 0): the integer part from the
 * bit count, 16 fraction bits by repeated squaring of the mantissa. */
static int32_t ia__sound_log2(uint64_t v)
{
    int b, i;
    uint64_t m;
    int32_t r;
    if (v == 0) return 0;
    b = ia__bits64(v) - 1;
    m = b >= 31 ? v >> (b - 31) : v << (31 - b); /* [2^31, 2^32): 1.m in Q31 */
    r = (int32_t)b << 16;
    for (i = 15; i >= 0; i--) {
        m = (m * m) >> 31;
        if (m >= ((uint64_t)1 << 32)) {
            m >>= 1;
            r |= (int32_t)1 << i;
        }
    }
    return r;
}

static ia_fix ia__sound_fix(int32_t q)
{
#ifdef INVANIM_FLOAT
    return (ia_fix)q / 65536.0f;
#else
    return q;
#endif
}

void ia_sound_default_params(ia_sound_params *p, int rate)
{
    if (!p) return;
    memset(p, 0, sizeof *p);
    p->rate = rate;
    p->fps_num = 25;
    p->fps_den = 1;
    p->window_hops = 512;
    p->bpm_min = 50;
    p->bpm_max = 220;
}

/* The plan the parameters give: hop, lags, ring; 0 when they are bad. */
static int ia__sound_plan(const ia_sound_params *p, int *hop, int *lmin, int *lmax, int *wlen)
{
    int h, bmin, bmax, w;
    int64_t num;
    if (!p || p->rate < 1 || p->rate > 1000000 || p->fps_num < 1 || p->fps_num > 1000000 ||
        p->fps_den < 1 || p->fps_den > 1000000)
        return 0;
    if ((int64_t)p->rate * p->fps_den < p->fps_num) return 0; /* a frame holds a sample at least */
    bmin = p->bpm_min ? p->bpm_min : 50;
    bmax = p->bpm_max ? p->bpm_max : 220;
    w = p->window_hops ? p->window_hops : 512;
    if (bmin < 10 || bmax > 1000 || bmin >= bmax || w < 8 || w > 65536) return 0;
    h = (p->rate + 50) / 100;
    if (h < 1) h = 1;
    num = (int64_t)60 * p->rate;
    *lmin = (int)(num / ((int64_t)h * bmax));
    *lmax = (int)((num + (int64_t)h * bmin - 1) / ((int64_t)h * bmin));
    if (*lmin < 2) *lmin = 2;
    if (*lmax <= *lmin + 1 || 2 * *lmax + 1 > w) return 0;
    *hop = h;
    *wlen = w;
    return 1;
}

size_t ia_sound_work_bytes(const ia_sound_params *p)
{
    int hop, lmin, lmax, wlen;
    if (!ia__sound_plan(p, &hop, &lmin, &lmax, &wlen)) return 0;
    return (size_t)wlen * sizeof(int32_t) + (size_t)(lmax + 2) * (sizeof(int64_t) + sizeof(int32_t)) + 8;
}

int64_t ia_sound_frame_start(const ia_sound_params *p, int64_t t)
{
    int64_t q, num;
    if (!p || p->fps_num < 1 || t < 0) return 0;
    q = (int64_t)p->rate * p->fps_den;
    num = p->fps_num;
    return (t / num) * q + ((t % num) * q) / num;
}

ia_status ia_sound_init(ia_sound *s, const ia_sound_params *p, void *mem, size_t bytes)
{
    int hop, lmin, lmax, wlen, l;
    size_t need;
    uint8_t *m;
    if (!s || !p) return IA_ERR_ARG;
    if (!ia__sound_plan(p, &hop, &lmin, &lmax, &wlen)) return IA_ERR_ARG;
    need = ia_sound_work_bytes(p);
    if (!mem || bytes < need) return IA_ERR_NOMEM;
    memset(s, 0, sizeof *s);
    memset(mem, 0, need);
    s->p = *p;
    s->hop = hop;
    s->lag_min = lmin;
    s->lag_max = lmax;
    s->wlen = wlen;
    m = (uint8_t *)mem;
    m += (8 - ((uintptr_t)m & 7)) & 7;
    s->ac = (int64_t *)(void *)m;
    m += (size_t)(lmax + 2) * sizeof(int64_t);
    s->ring = (int32_t *)(void *)m;
    m += (size_t)wlen * sizeof(int32_t);
    s->weight = (int32_t *)(void *)m;
    /* 1 / (1 + (log2(bpm / 120) / 1.5)^2), bpm = 60 rate / (hop lag) */
    for (l = 1; l <= lmax + 1; l++) {
        int64_t d = (int64_t)ia__sound_log2((uint64_t)p->rate) - ia__sound_log2((uint64_t)2 * hop * l);
        int64_t u = d * 2 / 3;
        s->weight[l] = (int32_t)(((int64_t)1 << 32) / (65536 + ((u * u) >> 16)));
    }
    s->next_frame_end = ia_sound_frame_start(p, 1);
    return IA_OK;
}

/* One hop ended: its onset, the autocorrelations, the phase's advance. */
static void ia__sound_hop(ia_sound *s)
{
    int32_t l1 = ia__sound_log2(s->he1 + (uint64_t)64 * s->hop);
    int32_t l2 = ia__sound_log2(s->he2 + (uint64_t)64 * s->hop);
    int32_t o = 0, c;
    int cur, l, k = 0;
    if (s->have_prev) o = IA__MAX(0, l1 - s->l1) + IA__MAX(0, l2 - s->l2);
    s->l1 = l1;
    s->l2 = l2;
    s->have_prev = 1;
    s->he1 = s->he2 = 0;
    s->hn = 0;
    s->fonset += o;
    s->fhops++;
    s->mean += (o - s->mean) / 128;
    c = o - s->mean;
    cur = (int)(s->hops % s->wlen);
    s->ring[cur] = c;
    while ((2 << k) <= s->wlen) k++;
    for (l = 0; l <= s->lag_max + 1; l++) {
        int j = cur - l;
        if (j < 0) j += s->wlen;
        s->ac[l] += (int64_t)c * s->ring[j] - (s->ac[l] >> k);
    }
    s->hops++;
    if (s->period > 0) s->phase += (uint32_t)(((uint64_t)1 << 48) / (uint64_t)s->period);
}

/* At a frame's end: the tempo from the autocorrelations, the phase from
 * the comb. */
static void ia__sound_tempo(ia_sound *s)
{
    int l, best = -1, phi, bphi = 0, pint;
    int64_t bscore = 0, bsum = INT64_MIN;
    if (s->hops < 2 * (int64_t)s->lag_max || s->ac[0] <= 0) return;
    for (l = s->lag_min; l <= s->lag_max; l++) {
        int64_t sc;
        if (s->ac[l] <= 0) continue;
        sc = (s->ac[l] >> 16) * s->weight[l];
        if (best < 0 || sc > bscore) {
            best = l;
            bscore = sc;
        }
    }
    if (best < 0) {
        s->period = 0;
        s->conf = 0;
        return;
    }
    {
        int64_t a = s->ac[best - 1], b = s->ac[best], cc = s->ac[best + 1];
        int64_t den = a - 2 * b + cc;
        int32_t delta = 0;
        if (den < 0) {
            delta = ia__div64_q16(a - cc, 2 * den);
            delta = IA__MAX(-32768, IA__MIN(32768, delta));
        }
        s->conf = ia__div64_q16(b, s->ac[0]);
        {
            int first = s->period == 0;
            s->period = (int32_t)best * 65536 + delta;
            /* the comb: the offset (hops since a beat) whose onsets one
             * period apart sum highest */
            pint = (s->period + 32768) >> 16;
            {
                int cur = (int)((s->hops - 1) % s->wlen);
                for (phi = 0; phi < pint; phi++) {
                    int64_t sum = 0, back;
                    int kk;
                    for (kk = 0;; kk++) {
                        int j;
                        back = phi + (((int64_t)kk * s->period + 32768) >> 16);
                        if (back >= s->wlen || back >= s->hops) break;
                        j = cur - (int)back;
                        if (j < 0) j += s->wlen;
                        sum += s->ring[j];
                    }
                    if (sum > bsum) {
                        bsum = sum;
                        bphi = phi;
                    }
                }
            }
            {
                uint32_t meas = (uint32_t)(((uint64_t)bphi << 48) / (uint64_t)s->period);
                if (first) s->phase = meas;
                else s->phase += (uint32_t)((int32_t)(meas - s->phase) / 4);
            }
        }
    }
}

int ia_sound_feed(ia_sound *s, const int16_t *x, size_t n, ia_sound_frame *out, int max_out,
                  size_t *used)
{
    size_t i;
    int w = 0;
    if (used) *used = 0;
    if (!s || (!x && n) || (!out && max_out > 0) || max_out < 0 || !s->ring) return IA_ERR_ARG;
    for (i = 0; i < n; i++) {
        int32_t v = x[i], d = v - s->last;
        if (s->sample_no + 1 == s->next_frame_end && w == max_out) {
            if (used) *used = i;
            return IA_ERR_CAPACITY;
        }
        s->fpow += (uint64_t)((int64_t)v * v);
        s->he1 += (uint64_t)((int64_t)v * v);
        s->he2 += (uint64_t)((int64_t)d * d);
        s->last = (int16_t)v;
        s->sample_no++;
        if (++s->hn == s->hop) ia__sound_hop(s);
        if (s->sample_no == s->next_frame_end) {
            ia_sound_frame *f = &out[w++];
            uint64_t q = (s->fpow + 8192) >> 14;
            ia__sound_tempo(s);
            f->power = ia__sound_fix(q > (uint64_t)INT32_MAX ? INT32_MAX : (int32_t)q);
            f->onset = ia__sound_fix(s->fhops ? (int32_t)(s->fonset / s->fhops) : 0);
            f->tempo_bpm = s->period > 0 ? ia__sound_fix(ia__div64_q16((int64_t)60 * s->p.rate * 65536,
                                                                       (int64_t)s->hop * s->period))
                                         : 0;
            f->beat_phase = s->period > 0 ? ia__sound_fix((int32_t)(s->phase >> 16)) : 0;
            f->beat_conf = ia__sound_fix(s->conf);
            s->fpow = 0;
            s->fonset = 0;
            s->fhops = 0;
            s->frame_no++;
            s->next_frame_end = ia_sound_frame_start(&s->p, s->frame_no + 1);
        }
    }
    if (used) *used = n;
    return w;
}

/* ---- the sound-action model (eq. (10)) ---- */

/* Sums over frames kept as ia__acc (Q32.32 in the fixed build, double in
 * the float one): the mean of count values or products. */
static ia_fix ia__sam_mean(ia__acc sum, int64_t count)
{
#ifdef INVANIM_FLOAT
    return (ia_fix)(sum / (double)count);
#else
    return ia__div64_q16(sum, count * ((int64_t)1 << 32));
#endif
}
/* sqrt of a sum of squares, in Q16 of the sum's value (fixed: raw isqrt of
 * the Q32 sum) */
static ia__acc ia__sam_sqrt(ia__acc sum)
{
#ifdef INVANIM_FLOAT
    return sum > 0 ? sqrt(sum) : 0;
#else
    return sum > 0 ? (ia__acc)ia__isqrt64((uint64_t)sum) : 0;
#endif
}
/* sum / (sa sb) as ia_fix (sa, sb from ia__sam_sqrt) */
static ia_fix ia__sam_corr(ia__acc sum, ia__acc sa, ia__acc sb)
{
#ifdef INVANIM_FLOAT
    return (ia_fix)(sum / (sa * sb));
#else
    return ia__div64_q16(sum, sa * sb);
#endif
}
/* v sa / sb (v ia_fix, sa sb from ia__sam_sqrt) */
static ia_fix ia__sam_rescale(ia_fix v, ia__acc sa, ia__acc sb)
{
#ifdef INVANIM_FLOAT
    return (ia_fix)((double)v * sa / sb);
#else
    int64_t q = (int64_t)v * sa / sb;
    return ia__sat32(q);
#endif
}

int ia_sam_stable(const ia_fix *b, int n, ia_fix r)
{
    /* Schur-Cohn step-down on A(q) = 1 - sum b_j / r^j q^-j */
    ia_fix a[IA_SAM_MAX_N + 1], t[IA_SAM_MAX_N + 1], rp = IA_FIX_ONE;
    int p, i;
    if (n <= 0) return 1;
    if (!b || n > IA_SAM_MAX_N || r <= 0 || r > IA_FIX_ONE) return 0;
    for (i = 1; i <= n; i++) {
        rp = ia_fix_mul(rp, r);
        if (rp <= 0) return 0;
        a[i] = -ia_fix_div(b[i - 1], rp);
    }
    for (p = n; p >= 1; p--) {
        ia_fix k = a[p], d;
        if (k >= IA_FIX_ONE || k <= -IA_FIX_ONE) return 0;
        d = IA_FIX_ONE - ia_fix_mul(k, k);
        if (d <= 0) return 0;
        for (i = 1; i < p; i++) {
#ifdef INVANIM_FLOAT
            t[i] = (a[i] - k * a[p - i]) / d;
#else
            int64_t num = (int64_t)a[i] * 65536 - (int64_t)k * a[p - i];
            t[i] = ia__div64_q16(num, (int64_t)d * 65536);
#endif
        }
        for (i = 1; i < p; i++) a[i] = t[i];
    }
    return 1;
}

/* x / x_scale, clamped to [0, 8], and its powers 1..m into xp[0..m-1] */
static void ia__sam_xpowers(ia_fix x, ia_fix scale, int m, ia_fix *xp)
{
    ia_fix xn = scale > 0 ? ia_fix_div(x, scale) : 0;
    int k;
    if (xn < 0) xn = 0;
    if (xn > 8 * IA_FIX_ONE) xn = 8 * IA_FIX_ONE;
    for (k = 0; k < m; k++) xp[k] = k ? ia_fix_mul(xp[k - 1], xn) : xn;
}

/* The fit's basis for the powers: (xn - 1)^k (xn's mean is 1), nearly
 * uncorrelated with each other where xn^k are not. */
static void ia__sam_xbasis(ia_fix x, ia_fix scale, int m, ia_fix *xp)
{
    ia_fix xn = scale > 0 ? ia_fix_div(x, scale) : 0, d;
    int k;
    if (xn < 0) xn = 0;
    if (xn > 8 * IA_FIX_ONE) xn = 8 * IA_FIX_ONE;
    d = ia_fix_sub(xn, IA_FIX_ONE);
    for (k = 0; k < m; k++) xp[k] = k ? ia_fix_mul(xp[k - 1], d) : d;
}

/* A channel's drive from the powers of x already taken. */
static ia_fix ia__sam_drive_xp(const ia_sam_model *md, const ia_sam_channel *ch, const ia_fix *xp, const ia_fix *u)
{
    ia_fix z = ch->a[0];
    int k;
    for (k = 0; k < md->m; k++) z = ia_fix_add(z, ia_fix_mul(ch->a[k + 1], xp[k]));
    for (k = 0; k < md->nu; k++) z = ia_fix_add(z, ia_fix_mul(ch->c[k], u[k]));
    return z;
}

/* Channel c's drive in z units: the constant, the powers and the inputs. */
ia_fix ia_sam_drive(const ia_sam_model *md, int c, ia_fix x, const ia_fix *u)
{
    ia_fix xp[IA_SAM_MAX_M];
    if (!md || !md->ch || c < 0 || c >= md->nch || (md->nu && !u)) return 0;
    ia__sam_xpowers(x, md->x_scale, md->m, xp);
    return ia__sam_drive_xp(md, &md->ch[c], xp, u);
}

/* The fit's stages: 0 eq. (10) at once; 1 the drive alone (powers and
 * inputs); 2 the motion terms on what the drive (md->ch[c]'s a and c)
 * leaves. */
static int ia__sam_np(const ia_sam_model *md, int stage)
{
    return stage == 0 ? md->m + md->nu + md->n : stage == 1 ? md->m + md->nu : md->n;
}

/* Frame t's target of a stage: z, or z less the drive (stage 2). */
static ia_fix ia__sam_z(const ia_sam_model *md, const ia_sam_clip *cl, int stage, int c, int t, ia_fix mean,
                        ia_fix scale)
{
    ia_fix z = ia_fix_div(ia_fix_sub(cl->y[(size_t)t * md->nch + c], mean), scale);
    if (stage == 2) z = ia_fix_sub(z, ia_sam_drive(md, c, cl->x[t], md->nu ? cl->u + (size_t)t * md->nu : NULL));
    return z;
}

/* 1 when channel c's equation at frame t over npast past frames spans a
 * frame the clip marks as not continuous with the one before. */
static int ia__sam_skipped(const ia_sam_model *md, const ia_sam_clip *cl, int c, int t, int npast)
{
    int k;
    if (!cl->skip) return 0;
    for (k = 0; k < npast; k++)
        if (cl->skip[(size_t)(t - k) * md->nch + c]) return 1;
    return 0;
}

/* Frame t's regressors of a stage (m powers and nu inputs unless stage 2;
 * n past values as z_{t-1} and differences unless stage 1) and target,
 * channel c. */
static void ia__sam_row(const ia_sam_model *md, const ia_sam_clip *cl, int c, int t, ia_fix mean,
                        ia_fix scale, int stage, ia_fix *r, ia_fix *z)
{
    int k, p = 0, npast = stage == 1 ? 0 : md->n;
    ia_fix past[IA_SAM_MAX_N + 1] = {0};
    if (stage != 2) {
        ia__sam_xbasis(cl->x[t], md->x_scale, md->m, r);
        p = md->m;
        for (k = 0; k < md->nu; k++) r[p++] = cl->u[(size_t)t * md->nu + k];
    }
    for (k = 0; k <= npast; k++) past[k] = ia__sam_z(md, cl, stage, c, t - k, mean, scale);
    *z = past[0];
    if (npast >= 1) r[p++] = past[1];
    for (k = 2; k <= npast; k++) r[p++] = ia_fix_sub(past[k - 1], past[k]);
}

/* One stage's least squares for channel c: th[0..np-1] the coefficients of
 * the regressors, *a0 the constant; ch->ridge the ridge it took. */
static ia_status ia__sam_solve(const ia_sam_model *md, const ia_sam_clip *clips, int nclips, int c, ia_fix mean,
                               ia_fix sd, int stage, ia_sam_channel *ch, ia_fix *th, ia_fix *a0)
{
    int i, j, q, t, np = ia__sam_np(md, stage), npast = stage == 1 ? 0 : md->n;
    int64_t nfit = 0;
    ia__acc sr[IA_SAM_MAX_P], sz = 0, S[IA_SAM_MAX_P][IA_SAM_MAX_P], Sz[IA_SAM_MAX_P], Szz = 0, sq[IA_SAM_MAX_P], sqz;
    ia_fix rmean[IA_SAM_MAX_P], zmean, G[IA_SAM_MAX_P * IA_SAM_MAX_P], h[IA_SAM_MAX_P], r[IA_SAM_MAX_P], z;
    ia_status st;
    /* the regressors' means, then their centred sums */
    for (i = 0; i < np; i++) sr[i] = 0;
    for (q = 0; q < nclips; q++)
        for (t = md->n; t < clips[q].nframes; t++) {
            if (ia__sam_skipped(md, &clips[q], c, t, npast)) continue;
            ia__sam_row(md, &clips[q], c, t, mean, sd, stage, r, &z);
            for (i = 0; i < np; i++) sr[i] += ia__acc_of(r[i]);
            sz += ia__acc_of(z);
            nfit++;
        }
    for (i = 0; i < np; i++) th[i] = 0;
    *a0 = 0;
    if (nfit < 2 * (np + 1)) return IA_ERR_ARG;
    for (i = 0; i < np; i++) rmean[i] = ia__sam_mean(sr[i], nfit);
    zmean = ia__sam_mean(sz, nfit);
    for (i = 0; i < np; i++) {
        Sz[i] = 0;
        for (j = 0; j < np; j++) S[i][j] = 0;
    }
    for (q = 0; q < nclips; q++)
        for (t = md->n; t < clips[q].nframes; t++) {
            ia_fix dz;
            if (ia__sam_skipped(md, &clips[q], c, t, npast)) continue;
            ia__sam_row(md, &clips[q], c, t, mean, sd, stage, r, &z);
            for (i = 0; i < np; i++) r[i] = ia_fix_sub(r[i], rmean[i]);
            dz = ia_fix_sub(z, zmean);
            for (i = 0; i < np; i++) {
                for (j = 0; j <= i; j++) S[i][j] += ia__prod(r[i], r[j]);
                Sz[i] += ia__prod(r[i], dz);
            }
            Szz += ia__prod(dz, dz);
        }
    /* the correlation form and a ridge: 2^-14, 4 times more until the
     * factorisation takes it */
    sqz = ia__sam_sqrt(Szz);
    for (i = 0; i < np; i++) sq[i] = ia__sam_sqrt(S[i][i]);
    ch->ridge = IA_FIX(1.0 / 16384);
    for (;;) {
        for (i = 0; i < np; i++) {
            for (j = 0; j <= i; j++) {
                ia_fix v;
                if (sq[i] <= 0 || sq[j] <= 0) v = (i == j) ? IA_FIX_ONE : 0;
                else v = i == j ? IA_FIX_ONE : ia__sam_corr(S[i][j], sq[i], sq[j]);
                if (i == j) v = ia_fix_add(v, ch->ridge);
                G[i * np + j] = G[j * np + i] = v;
            }
            h[i] = (sq[i] <= 0 || sqz <= 0) ? 0 : ia__sam_corr(Sz[i], sq[i], sqz);
        }
        if (np == 0) break;
        st = ia_chol_factor(G, np);
        if (st == IA_OK) st = ia_chol_solve(G, np, h, th);
        if (st == IA_OK) break;
        if (ch->ridge >= IA_FIX(0.25)) return st;
        ch->ridge = ia_fix_mul(ch->ridge, IA_FIX(4));
    }
    for (i = 0; i < np; i++) th[i] = sq[i] > 0 ? ia__sam_rescale(th[i], sqz, sq[i]) : 0;
    *a0 = zmean;
    for (i = 0; i < np; i++) *a0 = ia_fix_sub(*a0, ia_fix_mul(th[i], rmean[i]));
    return IA_OK;
}

ia_status ia_sam_learn(ia_sam_model *md, const ia_sam_clip *clips, int nclips)
{
    int c, j, k, t, q, np;
    int64_t nall = 0, nfit = 0;
    ia__acc sx = 0;
    if (!md || !md->ch || !clips || nclips < 1 || md->nch < 1 || md->m < 0 || md->m > IA_SAM_MAX_M ||
        md->n < 0 || md->n > IA_SAM_MAX_N || md->nu < 0 || md->nu > IA_SAM_MAX_U ||
        (md->form != IA_SAM_EQ10 && md->form != IA_SAM_DRIVE))
        return IA_ERR_ARG;
    np = md->m + md->nu + md->n; /* without the constant */
    if (np > INVANIM_MAX_DOF) return IA_ERR_CAPACITY; /* the dense solve's bound */
    for (q = 0; q < nclips; q++) {
        const ia_sam_clip *cl = &clips[q];
        if (cl->nframes < 0 || (cl->nframes && (!cl->x || !cl->y || (md->nu && !cl->u)))) return IA_ERR_ARG;
        nall += cl->nframes;
        if (cl->nframes > md->n) nfit += cl->nframes - md->n;
        for (t = 0; t < cl->nframes; t++) {
            if (cl->x[t] < 0) return IA_ERR_ARG;
            sx += ia__acc_of(cl->x[t]);
        }
    }
    if (nfit < 2 * (np + 1)) return IA_ERR_ARG;
    md->x_scale = ia__sam_mean(sx, nall);
    if (md->x_scale <= 0) md->x_scale = IA_FIX_ONE;
    md->damped = 0;
    for (c = 0; c < md->nch; c++) {
        ia_sam_channel *ch = &md->ch[c];
        ia__acc sy = 0, syy = 0, sres = 0;
        ia_fix mean, sd, th[IA_SAM_MAX_P], r[IA_SAM_MAX_P], z, a0, beta[IA_SAM_MAX_N + 1];
        ia_status st;
        int boff, form2 = md->form == IA_SAM_DRIVE ? 2 : 0;
        int64_t nres = 0;
        memset(ch, 0, sizeof *ch);
        ch->damp = IA_FIX_ONE;
        for (q = 0; q < nclips; q++)
            for (t = 0; t < clips[q].nframes; t++) sy += ia__acc_of(clips[q].y[(size_t)t * md->nch + c]);
        mean = ia__sam_mean(sy, nall);
        for (q = 0; q < nclips; q++)
            for (t = 0; t < clips[q].nframes; t++) {
                ia_fix d = ia_fix_sub(clips[q].y[(size_t)t * md->nch + c], mean);
#ifdef INVANIM_FLOAT
                syy += ia__prod(d, d);
#else
                syy += ia__prod(d, d) >> 16; /* Q16 sums: 32767^2 x 2^28 frames fit */
#endif
            }
#ifdef INVANIM_FLOAT
        sd = ia_fix_sqrt(ia__sam_mean(syy, nall));
#else
        sd = ia__sat32((int64_t)ia__isqrt64((uint64_t)(syy / nall) << 16));
#endif
        ch->mean = mean;
        ch->scale = sd;
        if (sd < IA_FIX(1.0 / 1024)) { /* a constant channel keeps its mean */
            ch->scale = IA_FIX_ONE;
            continue;
        }
        /* eq. (10) at once, or the drive first */
        st = ia__sam_solve(md, clips, nclips, c, mean, sd, form2 ? 1 : 0, ch, th, &a0);
        if (st != IA_OK) return st;
        ch->a[0] = a0;
        {
            /* (xn - 1)^k = sum_j C(k, j) (-1)^(k-j) xn^j */
            static const int16_t binom[IA_SAM_MAX_M + 1][IA_SAM_MAX_M + 1] = {
                {1}, {1, 1}, {1, 2, 1}, {1, 3, 3, 1}, {1, 4, 6, 4, 1}};
            for (j = 0; j <= md->m; j++) {
                ia_fix acc = j == 0 ? ch->a[0] : 0;
                for (k = IA__MAX(j, 1); k <= md->m; k++) {
                    ia_fix term = ia_fix_mul(th[k - 1], ia_fix_from_int(binom[k][j]));
                    acc = ((k - j) & 1) ? ia_fix_sub(acc, term) : ia_fix_add(acc, term);
                }
                ch->a[j] = acc;
            }
        }
        for (k = 0; k < md->nu; k++) ch->c[k] = th[md->m + k];
        boff = md->m + md->nu;
        if (form2 && md->n > 0) {
            /* the motion terms on the drive's residual (its constant, the
             * residual's mean over the equations, left out: 0 but for the
             * skipped frames) */
            ia_fix ridge = ch->ridge;
            st = ia__sam_solve(md, clips, nclips, c, mean, sd, 2, ch, th, &a0);
            if (st != IA_OK) return st;
            if (ridge > ch->ridge) ch->ridge = ridge;
            boff = 0;
        }
        for (k = 0; k < md->n; k++) beta[k + 1] = th[boff + k];
        if (md->n == 1) ch->b[0] = beta[1];
        for (k = 1; k < md->n; k++) {
            /* z_{t-1}: beta1 + beta2; z_{t-j}: beta_{j+1} - beta_j; z_{t-n}: -beta_n */
            if (k == 1) ch->b[0] = ia_fix_add(beta[1], beta[2]);
            ch->b[k] = k + 1 < md->n ? ia_fix_sub(beta[k + 2], beta[k + 1]) : -beta[md->n];
        }
        /* stability: roots within 0.995, or damped */
        if (md->n > 0 && !ia_sam_stable(ch->b, md->n, IA_FIX(0.995))) {
            ia_fix lo = 0, hi = IA_FIX_ONE, bb[IA_SAM_MAX_N];
            int it;
            for (it = 0; it < 16; it++) {
                ia_fix mid = (ia_fix)((lo + hi) / 2), rp = IA_FIX_ONE;
                for (k = 0; k < md->n; k++) {
                    rp = ia_fix_mul(rp, mid);
                    bb[k] = ia_fix_mul(ch->b[k], rp);
                }
                if (ia_sam_stable(bb, md->n, IA_FIX(0.995))) lo = mid;
                else hi = mid;
            }
            {
                ia_fix rp = IA_FIX_ONE;
                for (k = 0; k < md->n; k++) {
                    rp = ia_fix_mul(rp, lo);
                    ch->b[k] = ia_fix_mul(ch->b[k], rp);
                }
            }
            ch->damp = lo;
            md->damped++;
        }
        /* the one-step residual (of v for a drive model) */
        for (q = 0; q < nclips; q++)
            for (t = md->n; t < clips[q].nframes; t++) {
                ia_fix pred, e;
                if (ia__sam_skipped(md, &clips[q], c, t, md->n)) continue;
                z = ia__sam_z(md, &clips[q], form2, c, t, mean, sd);
                pred = form2 ? 0 : ia_sam_drive(md, c, clips[q].x[t], md->nu ? clips[q].u + (size_t)t * md->nu : NULL);
                for (k = 1; k <= md->n; k++)
                    pred = ia_fix_add(pred, ia_fix_mul(ch->b[k - 1], ia__sam_z(md, &clips[q], form2, c, t - k, mean, sd)));
                e = ia_fix_sub(z, pred);
                sres += ia__prod(e, e);
                nres++;
            }
        (void)r;
        if (nres == 0) nres = 1;
#ifdef INVANIM_FLOAT
        ch->resid = (ia_fix)sqrt(sres / (double)nres);
#else
        ch->resid = ia__sat32((int64_t)ia__isqrt64((uint64_t)(sres / nres)));
#endif
    }
    return IA_OK;
}

void ia_sam_step(const ia_sam_model *md, ia_fix x, const ia_fix *u, const ia_fix *e, ia_fix *hist, ia_fix *y)
{
    ia_fix xp[IA_SAM_MAX_M];
    int c, k;
    if (!md || !md->ch || !y || (md->n && !hist) || (md->nu && !u)) return;
    ia__sam_xpowers(x, md->x_scale, md->m, xp);
    for (c = 0; c < md->nch; c++) {
        const ia_sam_channel *ch = &md->ch[c];
        ia_fix d = ia__sam_drive_xp(md, ch, xp, u), v = md->form == IA_SAM_DRIVE ? 0 : d, z;
        ia_fix *hc = hist + (size_t)c * md->n;
        for (k = 0; k < md->n; k++) v = ia_fix_add(v, ia_fix_mul(ch->b[k], hc[k]));
        if (e) v = ia_fix_add(v, e[c]);
        for (k = md->n - 1; k > 0; k--) hc[k] = hc[k - 1];
        if (md->n) hc[0] = v;
        z = md->form == IA_SAM_DRIVE ? ia_fix_add(d, v) : v;
        y[c] = ia_fix_add(ch->mean, ia_fix_mul(ch->scale, z));
    }
}

/* ========================================================================
 * 21. Virtual cinematography: shot scripts, camera solving, assessment
 *
 * The paper's 5.2: a director lays out actors and their captured motion in
 * a virtual set, writes the shots, and watches the cut before filming.
 * A shot's camera is solved per frame from its size, angle, side and lens
 * by projecting the subject's joints (so the framing follows the body, not
 * a guess of its size), smoothed over the shot and moved as the shot says;
 * the shots and cuts are then assessed against the conventions camera
 * operators use (Katz, Film Directing Shot by Shot): the subject's height
 * fraction, headroom and the thirds, frames where it leaves the frame or
 * is hidden, frame edges cutting a limb at a joint; at the cuts the
 * 180-degree rule, the 30-degree rule and screen direction.  Lengths are in
 * the motions' file units; the fixed build keeps every product of two
 * lengths in 64 bits or in units of the body's height.
 * ====================================================================== */
#define IA__PV_DEG IA_FIX(0.017453292519943295)

static const char *const ia__pv_size_names[7] = {"extreme-long", "long", "medium-long", "medium",
                                                  "medium-close", "close-up", "extreme-close-up"};
static const char *const ia__pv_angle_names[4] = {"eye", "high", "low", "overhead"};
static const char *const ia__pv_move_names[5] = {"static", "pan", "tilt", "dolly", "track"};
static const char *const ia__pv_kind_names[5] = {"knee", "ankle", "elbow", "wrist", "neck"};

const char *ia_shot_size_name(ia_shot_size s) { return (unsigned)s < 7 ? ia__pv_size_names[s] : "?"; }
const char *ia_shot_angle_name(ia_shot_angle a) { return (unsigned)a < 4 ? ia__pv_angle_names[a] : "?"; }
const char *ia_shot_move_name(ia_shot_move m) { return (unsigned)m < 5 ? ia__pv_move_names[m] : "?"; }
const char *ia_previs_joint_kind_name(int kind) { return kind >= 0 && kind < 5 ? ia__pv_kind_names[kind] : "none"; }

/* ---- the script ---- */
static int ia__pv_word_is(const char *w, size_t wl, const char *kw)
{
    size_t i;
    for (i = 0; i < wl; i++)
        if (!kw[i] || w[i] != kw[i]) return 0;
    return kw[wl] == 0;
}

static int ia__pv_pick(const char *w, size_t wl, const char *const *names, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (ia__pv_word_is(w, wl, names[i])) return i;
    return -1;
}

static ia_status ia__pv_fail(ia_previs_error *err, int line, ia_status st, const char *m1, const char *w, size_t wl,
                             const char *m2)
{
    if (err) {
        err->line = line;
        ia__errmsg(err->msg, sizeof err->msg, m1, w, wl, 48, m2);
    }
    return st;
}

/* A number word in lo..hi. */
static ia_status ia__pv_num(ia_previs_error *err, int line, const char *what, const char *w, size_t wl, ia_fix lo,
                            ia_fix hi, ia_fix *out)
{
    char m[64];
    ia__sb b;
    ia_status st = ia__parse_fix(w, wl, out);
    b.buf = m; b.cap = sizeof m; b.n = 0;
    ia__sb_puts(&b, what);
    ia__sb_putc(&b, ' ');
    ia__sb_end(&b);
    if (st == IA_ERR_FORMAT) return ia__pv_fail(err, line, IA_ERR_FORMAT, m, w, wl, " is not a number");
    if (st != IA_OK || *out < lo || *out > hi) {
        b.n = 0;
        ia__sb_puts(&b, " is out of range (");
        ia__sb_int(&b, (int64_t)(lo / IA_FIX_ONE)); /* the limits are whole numbers */
        ia__sb_puts(&b, "..");
        ia__sb_int(&b, (int64_t)(hi / IA_FIX_ONE));
        ia__sb_putc(&b, ')');
        ia__sb_end(&b);
        {
            char m1[64];
            size_t i;
            for (i = 0; i < sizeof m1 - 1 && what[i]; i++) m1[i] = what[i];
            m1[i++] = ' ';
            m1[i] = 0;
            return ia__pv_fail(err, line, IA_ERR_FORMAT, m1, w, wl, m);
        }
    }
    return IA_OK;
}

static int ia__pv_find_actor(const ia_previs_script *sc, const char *w, size_t wl)
{
    int a;
    for (a = 0; a < sc->nactors; a++)
        if (ia__pv_word_is(w, wl, sc->actor[a].name)) return a;
    return -1;
}

#define IA__PV_MAXW 24
static ia_status ia__pv_actor_line(ia_previs_script *sc, const char **w, size_t *wl, int nw, int line,
                                   ia_previs_error *err)
{
    ia_previs_actor *a;
    int i;
    ia_status st;
    if (nw < 3) return ia__pv_fail(err, line, IA_ERR_FORMAT, "actor needs a NAME and a MOTION.bvh", 0, 0, 0);
    if (sc->nactors >= INVANIM_PREVIS_MAX_ACTORS)
        return ia__pv_fail(err, line, IA_ERR_CAPACITY, "too many actors (INVANIM_PREVIS_MAX_ACTORS)", 0, 0, 0);
    if (wl[1] >= INVANIM_MAX_NAME) return ia__pv_fail(err, line, IA_ERR_CAPACITY, "actor name ", w[1], wl[1], " is too long");
    for (i = 0; i < (int)wl[1]; i++)
        if (w[1][i] == ':') return ia__pv_fail(err, line, IA_ERR_FORMAT, "actor name ", w[1], wl[1], " has a ':'");
    if (ia__pv_find_actor(sc, w[1], wl[1]) >= 0)
        return ia__pv_fail(err, line, IA_ERR_FORMAT, "actor ", w[1], wl[1], " is declared twice");
    if (wl[2] >= IA_PREVIS_PATH) return ia__pv_fail(err, line, IA_ERR_CAPACITY, "motion path ", w[2], wl[2], " is too long");
    a = &sc->actor[sc->nactors];
    memset(a, 0, sizeof *a);
    memcpy(a->name, w[1], wl[1]);
    memcpy(a->motion, w[2], wl[2]);
    a->line = line;
    for (i = 3; i < nw; i += 2) {
        if (i + 1 >= nw) return ia__pv_fail(err, line, IA_ERR_FORMAT, "", w[i], wl[i], " needs a value");
        if (ia__pv_word_is(w[i], wl[i], "at")) {
            size_t c;
            for (c = 0; c < wl[i + 1] && w[i + 1][c] != ','; c++) continue;
            if (c == wl[i + 1]) return ia__pv_fail(err, line, IA_ERR_FORMAT, "at ", w[i + 1], wl[i + 1], " is not X,Z");
            st = ia__pv_num(err, line, "at X", w[i + 1], c, -IA_FIX(30000), IA_FIX(30000), &a->x);
            if (st != IA_OK) return st;
            st = ia__pv_num(err, line, "at Z", w[i + 1] + c + 1, wl[i + 1] - c - 1, -IA_FIX(30000), IA_FIX(30000), &a->z);
            if (st != IA_OK) return st;
        } else if (ia__pv_word_is(w[i], wl[i], "facing")) {
            st = ia__pv_num(err, line, "facing", w[i + 1], wl[i + 1], -IA_FIX(360), IA_FIX(360), &a->facing);
            if (st != IA_OK) return st;
        } else if (ia__pv_word_is(w[i], wl[i], "start")) {
            st = ia__pv_num(err, line, "start", w[i + 1], wl[i + 1], -IA_FIX(3600), IA_FIX(3600), &a->start);
            if (st != IA_OK) return st;
        } else {
            return ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown actor option ", w[i], wl[i],
                               " (at X,Z, facing DEG, start S)");
        }
    }
    sc->nactors++;
    return IA_OK;
}

static ia_status ia__pv_shot_line(ia_previs_script *sc, const char **w, size_t *wl, int nw, int line,
                                  ia_previs_error *err)
{
    ia_previs_shot *s;
    int i, k;
    size_t c;
    ia_status st;
    if (nw < 5) return ia__pv_fail(err, line, IA_ERR_FORMAT, "shot needs START_S END_S SIZE SUBJECT", 0, 0, 0);
    if (sc->nshots >= INVANIM_PREVIS_MAX_SHOTS)
        return ia__pv_fail(err, line, IA_ERR_CAPACITY, "too many shots (INVANIM_PREVIS_MAX_SHOTS)", 0, 0, 0);
    s = &sc->shot[sc->nshots];
    memset(s, 0, sizeof *s);
    s->line = line;
    s->over = -1;
    s->joint_index = -1;
    s->move = IA_MOVE_TRACK;
    if ((st = ia__pv_num(err, line, "START_S", w[1], wl[1], 0, IA_FIX(3600), &s->start)) != IA_OK) return st;
    if ((st = ia__pv_num(err, line, "END_S", w[2], wl[2], 0, IA_FIX(3600), &s->end)) != IA_OK) return st;
    if (s->end <= s->start) return ia__pv_fail(err, line, IA_ERR_FORMAT, "END_S ", w[2], wl[2], " is not after START_S");
    if (sc->nshots > 0 && s->start < sc->shot[sc->nshots - 1].start)
        return ia__pv_fail(err, line, IA_ERR_FORMAT, "START_S ", w[1], wl[1],
                           " is before the previous shot's start (shots come in time order)");
    k = ia__pv_pick(w[3], wl[3], ia__pv_size_names, 7);
    if (k < 0)
        return ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown SIZE ", w[3], wl[3],
                           " (extreme-long, long, medium-long, medium, medium-close, close-up, extreme-close-up)");
    s->size = (ia_shot_size)k;
    for (c = 0; c < wl[4] && w[4][c] != ':'; c++) continue;
    s->actor = ia__pv_find_actor(sc, w[4], c);
    if (s->actor < 0)
        return ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown actor ", w[4], c, " (declare it with an actor line above)");
    if (c < wl[4]) {
        if (wl[4] - c - 1 == 0 || wl[4] - c - 1 >= INVANIM_MAX_NAME)
            return ia__pv_fail(err, line, IA_ERR_FORMAT, "bad joint in SUBJECT ", w[4], wl[4], 0);
        memcpy(s->joint, w[4] + c + 1, wl[4] - c - 1);
    }
    for (i = 5; i < nw; i += 2) {
        if (i + 1 >= nw) return ia__pv_fail(err, line, IA_ERR_FORMAT, "", w[i], wl[i], " needs a value");
        if (ia__pv_word_is(w[i], wl[i], "angle")) {
            k = ia__pv_pick(w[i + 1], wl[i + 1], ia__pv_angle_names, 4);
            if (k < 0) return ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown angle ", w[i + 1], wl[i + 1], " (eye, high, low, overhead)");
            s->angle = (ia_shot_angle)k;
        } else if (ia__pv_word_is(w[i], wl[i], "side")) {
            if ((st = ia__pv_num(err, line, "side", w[i + 1], wl[i + 1], -IA_FIX(360), IA_FIX(360), &s->side)) != IA_OK) return st;
        } else if (ia__pv_word_is(w[i], wl[i], "move")) {
            k = ia__pv_pick(w[i + 1], wl[i + 1], ia__pv_move_names, 5);
            if (k < 0) return ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown move ", w[i + 1], wl[i + 1], " (static, pan, tilt, dolly, track)");
            s->move = (ia_shot_move)k;
        } else if (ia__pv_word_is(w[i], wl[i], "lens")) {
            if ((st = ia__pv_num(err, line, "lens", w[i + 1], wl[i + 1], IA_FIX(8), IA_FIX(600), &s->lens)) != IA_OK) return st;
        } else if (ia__pv_word_is(w[i], wl[i], "over")) {
            s->over = ia__pv_find_actor(sc, w[i + 1], wl[i + 1]);
            if (s->over < 0) return ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown actor ", w[i + 1], wl[i + 1], " after over");
            if (s->over == s->actor) return ia__pv_fail(err, line, IA_ERR_FORMAT, "over ", w[i + 1], wl[i + 1], " is the subject itself");
        } else {
            return ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown shot option ", w[i], wl[i],
                               " (angle, side, move, lens, over)");
        }
    }
    sc->nshots++;
    return IA_OK;
}

ia_status ia_previs_parse(const char *text, size_t len, ia_previs_script *sc, ia_previs_error *err)
{
    size_t pos = 0;
    int line = 0;
    ia_status st;
    if (err) { err->line = 0; err->msg[0] = 0; }
    if (!sc || (!text && len)) return IA_ERR_ARG;
    sc->nactors = 0;
    sc->nshots = 0;
    while (pos < len) {
        const char *w[IA__PV_MAXW];
        size_t wl[IA__PV_MAXW], e = pos, n;
        int nw;
        line++;
        while (e < len && text[e] != '\n') e++;
        n = e - pos;
        {
            size_t h;
            for (h = 0; h < n; h++)
                if (text[pos + h] == '#') { n = h; break; }
        }
        nw = ia__words(text + pos, n, w, wl, IA__PV_MAXW);
        if (nw > IA__PV_MAXW) { st = ia__pv_fail(err, line, IA_ERR_FORMAT, "too many words on the line", 0, 0, 0); goto fail; }
        if (nw > 0) {
            if (ia__pv_word_is(w[0], wl[0], "actor")) st = ia__pv_actor_line(sc, w, wl, nw, line, err);
            else if (ia__pv_word_is(w[0], wl[0], "shot")) st = ia__pv_shot_line(sc, w, wl, nw, line, err);
            else st = ia__pv_fail(err, line, IA_ERR_FORMAT, "unknown keyword ", w[0], wl[0], " (actor, shot)");
            if (st != IA_OK) goto fail;
        }
        pos = e < len ? e + 1 : e;
    }
    if (sc->nshots == 0) { st = ia__pv_fail(err, line, IA_ERR_FORMAT, "no shot line", 0, 0, 0); goto fail; }
    return IA_OK;
fail:
    sc->nactors = 0;
    sc->nshots = 0;
    return st;
}

ia_status ia_previs_resolve(ia_previs_script *sc, int a, const ia_skeleton *s, ia_previs_error *err)
{
    int k, j;
    if (!sc || !s || a < 0 || a >= sc->nactors) return IA_ERR_ARG;
    for (k = 0; k < sc->nshots; k++) {
        ia_previs_shot *sh = &sc->shot[k];
        if (sh->actor != a || !sh->joint[0]) continue;
        for (j = 0; j < s->njoints; j++)
            if (ia__pv_word_is(sh->joint, strlen(sh->joint), s->j[j].name)) break;
        if (j == s->njoints)
            return ia__pv_fail(err, sh->line, IA_ERR_FORMAT, "no joint ", sh->joint, strlen(sh->joint),
                               " in the actor's skeleton");
        sh->joint_index = j;
    }
    return IA_OK;
}

/* ---- the body ---- */
static ia_fix ia__pv_u2f(ia_unit u)
{
#ifdef INVANIM_FLOAT
    return u;
#else
    return (ia_fix)((u + (1 << 13)) >> 14);
#endif
}

/* Walk a chain from node c down through first children. */
static int ia__pv_chain(const ia_skeleton *s, int c, int *out)
{
    int n = 0, j;
    while (c >= 0 && n < IA_PREVIS_CHAIN) {
        out[n++] = c;
        for (j = c + 1; j < s->njoints; j++)
            if (s->j[j].parent == c) break;
        c = j < s->njoints ? j : -1;
    }
    return n;
}

/* The ends of the chain's two longest bones (bone i: chain[i-1] or the
 * chain's parent to chain[i]), in chain order. */
static void ia__pv_two_longest(const ia_skeleton *s, const ia_xform *w, const int *ch, int n, int *first, int *second)
{
    ia_fix best[2] = {-1, -1};
    int at[2] = {0, 0}, i;
    for (i = 0; i < n; i++) {
        int p = i ? ch[i - 1] : s->j[ch[0]].parent;
        ia_fix l = p >= 0 ? ia_vec3_norm(ia_vec3_sub(w[ch[i]].t, w[p].t)) : 0;
        if (l > best[0]) { best[1] = best[0]; at[1] = at[0]; best[0] = l; at[0] = i; }
        else if (l > best[1]) { best[1] = l; at[1] = i; }
    }
    if (at[0] > at[1]) { i = at[0]; at[0] = at[1]; at[1] = i; }
    *first = ch[at[0]];
    *second = ch[at[1]];
}

static ia_fix ia__pv_chain_min_y(const ia_xform *w, const int *ch, int n, int top)
{
    ia_fix v = w[ch[0]].t.y;
    int i;
    for (i = 1; i < n; i++) {
        ia_fix y = w[ch[i]].t.y;
        if (top ? y > v : y < v) v = y;
    }
    return v;
}

ia_status ia_previs_body_init(const ia_skeleton *s, const ia_body_shape *shape, const ia_xform *world0,
                              ia_previs_body *b)
{
    int kids[INVANIM_MAX_JOINTS], j, k, n, c, legs[2] = {-1, -1}, spine = -1, headc = -1, arms[2] = {-1, -1};
    int ch[IA_PREVIS_CHAIN];
    ia_fix lo, hi, low[2];
    ia_vec3 lat, fw, foot;
    ia_rot3 rt;
    if (!s || !world0 || !b) return IA_ERR_ARG;
    memset(b, 0, sizeof *b);
    n = s->njoints;
    b->njoints = n;
    for (j = 0; j < n; j++) b->parent[j] = s->j[j].parent;
    for (j = 0; j < n; j++) kids[j] = 0;
    for (j = 1; j < n; j++)
        if (s->j[j].parent >= 0 && !s->j[j].end_site) kids[s->j[j].parent]++;
    for (j = 0; j < n && kids[j] < 2; j++) continue;
    if (j == n) return IA_ERR_FORMAT;
    b->pelvis = j;
    /* legs: the two children reaching lowest; the spine: the highest */
    low[0] = low[1] = IA_FIX_MAX;
    for (c = b->pelvis + 1; c < n; c++) {
        ia_fix y;
        if (s->j[c].parent != b->pelvis || s->j[c].end_site) continue;
        k = ia__pv_chain(s, c, ch);
        y = ia__pv_chain_min_y(world0, ch, k, 0);
        if (y < low[0]) { low[1] = low[0]; legs[1] = legs[0]; low[0] = y; legs[0] = c; }
        else if (y < low[1]) { low[1] = y; legs[1] = c; }
    }
    hi = -IA_FIX_MAX;
    for (c = b->pelvis + 1; c < n; c++) {
        ia_fix y;
        if (s->j[c].parent != b->pelvis || s->j[c].end_site || c == legs[0] || c == legs[1]) continue;
        k = ia__pv_chain(s, c, ch);
        y = ia__pv_chain_min_y(world0, ch, k, 1);
        if (y > hi) { hi = y; spine = c; }
    }
    if (legs[1] < 0 || spine < 0) return IA_ERR_FORMAT;
    for (c = spine; c >= 0 && kids[c] < 2;) {
        for (j = c + 1; j < n; j++)
            if (s->j[j].parent == c && !s->j[j].end_site) break;
        c = j < n ? j : -1;
    }
    if (c < 0) return IA_ERR_FORMAT;
    b->chest = c;
    hi = -IA_FIX_MAX;
    for (j = c + 1; j < n; j++) {
        ia_fix y;
        if (s->j[j].parent != c || s->j[j].end_site) continue;
        k = ia__pv_chain(s, j, ch);
        y = ia__pv_chain_min_y(world0, ch, k, 1);
        if (y > hi) { hi = y; headc = j; }
    }
    for (j = c + 1; j < n; j++) {
        if (s->j[j].parent != c || s->j[j].end_site || j == headc) continue;
        if (arms[0] < 0) arms[0] = j;
        else if (arms[1] < 0) arms[1] = j;
    }
    if (headc < 0 || arms[1] < 0) return IA_ERR_FORMAT;
    b->nhead = ia__pv_chain(s, headc, b->hchain);
    b->neck = headc;
    b->head = b->hchain[0];
    for (k = 1; k < b->nhead; k++)
        if (world0[b->hchain[k]].t.y >= world0[b->head].t.y) b->head = b->hchain[k];
    for (k = 0; k < 2; k++) {
        b->nleg[k] = ia__pv_chain(s, legs[k], b->leg[k]);
        b->narm[k] = ia__pv_chain(s, arms[k], b->arm[k]);
        if (b->nleg[k] < 2 || b->narm[k] < 2) return IA_ERR_FORMAT;
        ia__pv_two_longest(s, world0, b->leg[k], b->nleg[k], &b->knee[k], &b->ankle[k]);
        ia__pv_two_longest(s, world0, b->arm[k], b->narm[k], &b->elbow[k], &b->wrist[k]);
    }
    lo = IA_FIX_MAX;
    hi = -IA_FIX_MAX;
    for (j = 0; j < n; j++) {
        if (j < b->pelvis) continue; /* a placement root above the pelvis */
        if (world0[j].t.y < lo) lo = world0[j].t.y;
        if (world0[j].t.y > hi) hi = world0[j].t.y;
    }
    b->height = ia_fix_sub(hi, lo);
    b->head_radius = 0;
    if (shape)
        for (k = 0; k < b->nhead; k++)
            if (shape->radius[b->hchain[k]] > b->head_radius) b->head_radius = shape->radius[b->hchain[k]];
    if (b->head_radius < ia_fix_mul(b->height, IA_FIX(0.05))) b->head_radius = ia_fix_mul(b->height, IA_FIX(0.05));
    b->height = ia_fix_add(b->height, b->head_radius);
    if (b->height <= IA_FIX(0.01)) return IA_ERR_FORMAT;
    /* facing: across the hips (the thighs' starts), toward the toes */
    {
        int h0 = s->j[b->knee[0]].parent, h1 = s->j[b->knee[1]].parent;
        lat = ia_vec3_sub(world0[h0].t, world0[h1].t);
        lat.y = 0;
        foot = ia_vec3_add(ia_vec3_sub(world0[b->leg[0][b->nleg[0] - 1]].t, world0[b->ankle[0]].t),
                           ia_vec3_sub(world0[b->leg[1][b->nleg[1] - 1]].t, world0[b->ankle[1]].t));
        fw = ia_vec3_make(lat.z, 0, -lat.x); /* up x lat */
        if (ia_vec3_normalize(fw, &fw) != IA_OK) fw = ia_vec3_make(0, 0, IA_FIX_ONE);
        if (ia_vec3_dot(fw, foot) < 0) fw = ia_vec3_scale(fw, -IA_FIX_ONE);
    }
    ia_rot3_transpose(&world0[b->pelvis].r, &rt);
    b->forward = ia_rot3_apply(&rt, fw);
    return IA_OK;
}

ia_vec3 ia_previs_facing(const ia_previs_body *b, const ia_xform *world)
{
    ia_vec3 v = ia_rot3_apply(&world[b->pelvis].r, b->forward);
    v.y = 0;
    if (ia_vec3_normalize(v, &v) != IA_OK) v = ia_vec3_make(0, 0, IA_FIX_ONE);
    return v;
}

/* Rotation about +Y by a (radians): x' = x cos + z sin, z' = -x sin + z cos. */
static ia_vec3 ia__pv_turn(ia_vec3 v, ia_fix rad)
{
    ia_fix c = ia_fix_cos(rad), s = ia_fix_sin(rad);
    return ia_vec3_make(ia_fix_add(ia_fix_mul(v.x, c), ia_fix_mul(v.z, s)), v.y,
                        ia_fix_sub(ia_fix_mul(v.z, c), ia_fix_mul(v.x, s)));
}

void ia_previs_place(const ia_previs_body *b, const ia_xform *world0, ia_fix x, ia_fix z, ia_fix facing_deg,
                     ia_xform *place)
{
    ia_vec3 p0 = world0[b->pelvis].t, w;
    w = ia_vec3_make(0, ia_fix_mul(facing_deg, IA__PV_DEG), 0);
    ia_rot3_from_rotvec(&place->r, w);
    p0.y = 0;
    p0 = ia_rot3_apply(&place->r, p0);
    place->t = ia_vec3_make(ia_fix_sub(x, p0.x), 0, ia_fix_sub(z, p0.z));
}

/* ---- framing ---- */
typedef struct ia__pv_frame {
    ia_fix vt, vb;    /* where the top and bottom points go (fractions) */
    ia_vec3 top, bot; /* those points */
} ia__pv_frame;

static ia_vec3 ia__pv_lerp(ia_vec3 a, ia_vec3 b, ia_fix t)
{
    return ia_vec3_add(a, ia_vec3_scale(ia_vec3_sub(b, a), t));
}

static ia_vec3 ia__pv_head_top(const ia_previs_body *b, const ia_xform *w)
{
    ia_vec3 t = w[b->head].t;
    t.y = ia_fix_add(t.y, b->head_radius);
    return t;
}

static void ia__pv_framing(ia_shot_size size, const ia_previs_body *b, const ia_xform *w, ia__pv_frame *f)
{
    static const ia_fix vt[7] = {IA_FIX(0.35), IA_FIX(0.08), IA_FIX(0.07), IA_FIX(0.07), IA_FIX(0.06), IA_FIX(0.05), 0};
    static const ia_fix vb[7] = {IA_FIX(0.65), IA_FIX(0.88), IA_FIX(1.0), IA_FIX(1.02), IA_FIX(1.0), IA_FIX(1.0), IA_FIX(1.0)};
    ia_vec3 ht = ia__pv_head_top(b, w), pel = w[b->pelvis].t, neck = w[b->neck].t;
    int j;
    f->vt = vt[size];
    f->vb = vb[size];
    f->top = ht;
    if (size <= IA_SHOT_MEDIUM_LONG) /* whole-body sizes: the highest node too (a raised hand) */
        for (j = b->pelvis; j < b->njoints; j++)
            if (w[j].t.y > f->top.y) f->top = w[j].t;
    switch (size) {
    case IA_SHOT_EXTREME_LONG:
    case IA_SHOT_LONG:
        f->bot = w[b->pelvis].t;
        for (j = b->pelvis; j < b->njoints; j++)
            if (w[j].t.y < f->bot.y) f->bot = w[j].t;
        break;
    case IA_SHOT_MEDIUM_LONG:
        f->bot = ia__pv_lerp(ia__pv_lerp(w[b->knee[0]].t, w[b->ankle[0]].t, IA_FIX(0.5)),
                             ia__pv_lerp(w[b->knee[1]].t, w[b->ankle[1]].t, IA_FIX(0.5)), IA_FIX(0.5));
        break;
    case IA_SHOT_MEDIUM: f->bot = pel; break;
    case IA_SHOT_MEDIUM_CLOSE: f->bot = ia__pv_lerp(pel, neck, IA_FIX(0.5)); break;
    case IA_SHOT_CLOSE_UP: f->bot = ia__pv_lerp(pel, neck, IA_FIX(0.75)); break;
    default: f->bot = ia__pv_lerp(neck, ht, IA_FIX(0.4)); break;
    }
}

static ia_fix ia__pv_default_lens(ia_shot_size s)
{
    return s <= IA_SHOT_MEDIUM_LONG ? IA_FIX(35) : s <= IA_SHOT_MEDIUM_CLOSE ? IA_FIX(50) : IA_FIX(85);
}

/* The eye's height for the angle, at horizontal distance d from the target. */
static ia_fix ia__pv_eye_y(ia_shot_angle a, const ia_previs_body *b, const ia_xform *w, ia_fix ty, ia_fix d)
{
    ia_fix y;
    switch (a) {
    case IA_ANGLE_HIGH: return ia_fix_add(ty, ia_fix_mul(d, IA_FIX(0.57735)));
    case IA_ANGLE_OVERHEAD: return ia_fix_add(ty, ia_fix_mul(d, IA_FIX(2.7475)));
    case IA_ANGLE_LOW:
        y = ia_fix_sub(ty, ia_fix_mul(d, IA_FIX(0.36397)));
        if (y < ia_fix_mul(b->height, IA_FIX(0.08))) y = ia_fix_mul(b->height, IA_FIX(0.08));
        return y;
    default: return w[b->head].t.y;
    }
}

/* One frame's raw framing: refine distance (focal length over the
 * shoulder) and target height by projecting the framing points. */
static void ia__pv_aim_frame(const ia_previs_shot *sh, const ia_previs_view *v, const ia_previs_view *over, ia_vec3 dir,
                             int width, int height, ia_previs_aim *a)
{
    const ia_previs_body *b = v->body;
    const ia_xform *w = v->world;
    ia__pv_frame fr;
    ia_fix want_span, want_c, f;
    ia_vec3 anchor = sh->joint_index >= 0 ? w[sh->joint_index].t : w[b->pelvis].t;
    int it;
    ia__pv_framing(sh->size, b, w, &fr);
    want_span = ia_fix_mul(ia_fix_sub(fr.vb, fr.vt), ia_fix_from_int(height));
    want_c = sh->joint_index >= 0 ? ia_fix_from_int(height / 2)
                                  : ia_fix_mul(ia_fix_add(fr.vb, fr.vt), ia_fix_from_int(height / 2));
    f = ia_fix_mul(ia_fix_div(sh->lens ? sh->lens : ia__pv_default_lens(sh->size), IA_FIX(36)), ia_fix_from_int(width));
    a->anchor = anchor;
    a->dir = dir;
    a->f = f;
    a->ty = sh->joint_index >= 0 ? anchor.y : ia__pv_lerp(fr.top, fr.bot, IA_FIX(0.5)).y;
    /* distance for the span, f * span / pixels, as a ratio first */
    a->dist = ia_fix_mul(f, ia_fix_div(ia_fix_abs(ia_fix_sub(fr.top.y, fr.bot.y)), want_span));
    if (a->dist < ia_fix_mul(b->height, IA_FIX(0.15))) a->dist = ia_fix_mul(b->height, IA_FIX(0.15));
    if (over) { /* behind the over actor's shoulder, beside the line to the subject */
        const ia_previs_body *ob = over->body;
        ia_vec3 o = over->world[ob->neck].t, u = ia_vec3_sub(o, anchor), side;
        u.y = 0;
        if (ia_vec3_normalize(u, &u) != IA_OK) u = dir;
        side = ia_vec3_make(u.z, 0, -u.x);
        if (sh->side < 0) side = ia_vec3_scale(side, -IA_FIX_ONE);
        a->head = ia_vec3_add(ia_vec3_add(o, ia_vec3_scale(u, ia_fix_mul(ob->height, IA_FIX(0.3)))),
                              ia_vec3_scale(side, ia_fix_mul(ob->height, IA_FIX(0.15))));
        a->head.y = ia_fix_add(a->head.y, ia_fix_mul(ob->height, IA_FIX(0.04)));
        a->dir = u;
    }
    for (it = 0; it < 4; it++) {
        ia_camera cam;
        ia_vec3 eye, tgt = ia_vec3_make(anchor.x, a->ty, anchor.z);
        ia_fix ut, vt, zt, ub, vb, zb, span, vc, depth;
        if (over) {
            eye = a->head;
        } else {
            eye = ia_vec3_add(tgt, ia_vec3_scale(a->dir, a->dist));
            eye.y = ia__pv_eye_y(sh->angle, b, w, a->ty, a->dist);
        }
        a->eyey = eye.y;
        if (ia_camera_look_at(&cam, a->f, ia_fix_from_int(width / 2), ia_fix_from_int(height / 2), width, height, eye,
                              tgt) != IA_OK)
            break;
        if (!ia_camera_project(&cam, fr.top, &ut, &vt, &zt) || !ia_camera_project(&cam, fr.bot, &ub, &vb, &zb)) {
            if (over) a->f = ia_fix_mul(a->f, IA_FIX(0.5));
            else a->dist = ia_fix_mul(a->dist, IA_FIX(2));
            continue;
        }
        /* the projected extremes: every node for the whole-body sizes (a
         * foot nearer the camera sits lower in the image than a higher
         * one farther away), the head's nodes above for the others */
        {
            int j, q, lo = sh->size <= IA_SHOT_MEDIUM_LONG ? b->pelvis : 0, hi = sh->size <= IA_SHOT_MEDIUM_LONG ? b->njoints : b->nhead;
            for (q = lo; q < hi; q++) {
                ia_fix uq, vq, zq;
                j = sh->size <= IA_SHOT_MEDIUM_LONG ? q : b->hchain[q];
                if (!ia_camera_project(&cam, w[j].t, &uq, &vq, &zq)) continue;
                if (vq < vt) vt = vq;
                if (sh->size <= IA_SHOT_LONG && vq > vb) vb = vq;
            }
        }
        span = ia_fix_sub(vb, vt);
        if (span < ia_fix_from_int(2)) span = ia_fix_from_int(2);
        if (over) {
            a->f = ia_fix_mul(a->f, ia_fix_div(want_span, span));
            if (a->f < ia_fix_from_int(IA_RENDER_MIN_F)) a->f = ia_fix_from_int(IA_RENDER_MIN_F);
            if (a->f > IA_FIX(30000)) a->f = IA_FIX(30000);
        } else {
            ia_fix r = ia_fix_div(span, want_span);
            if (r > IA_FIX(4)) r = IA_FIX(4);
            if (r < IA_FIX(0.25)) r = IA_FIX(0.25);
            a->dist = ia_fix_mul(a->dist, r);
            if (a->dist < ia_fix_mul(b->height, IA_FIX(0.15))) a->dist = ia_fix_mul(b->height, IA_FIX(0.15));
        }
        /* the centre (the joint's own row for ACTOR:JOINT) */
        if (sh->joint_index >= 0) {
            ia_fix uj, zj;
            if (!ia_camera_project(&cam, anchor, &uj, &vc, &zj)) vc = want_c;
        } else {
            vc = ia_fix_mul(ia_fix_add(vt, vb), IA_FIX(0.5));
        }
        depth = ia_vec3_norm(ia_vec3_sub(tgt, eye));
        a->ty = ia_fix_add(a->ty, ia_fix_mul(ia_fix_sub(want_c, vc), ia_fix_div(depth, a->f)));
    }
}

#ifdef INVANIM_FLOAT
typedef double ia__pv_acc;
#define IA__PV_MEAN(acc, m) ((ia_fix)((acc) / (m)))
#else
typedef int64_t ia__pv_acc;
#define IA__PV_MEAN(acc, m) ((ia_fix)((acc) >= 0 ? ((acc) + (m) / 2) / (m) : -((-(acc) + (m) / 2) / (m))))
#endif

ia_status ia_previs_solve_shot(const ia_previs_script *sc, int k, const ia_previs_view *views, int nactors, int n,
                               ia_fix fps, int width, int height, void *work, size_t bytes, ia_previs_cam *cams)
{
    const ia_previs_shot *sh;
    ia_previs_aim *raw = (ia_previs_aim *)work, *sm;
    ia_vec3 dir, eye0, tgt0;
    ia_fix f0;
    int i, r, subj;
    if (!sc || k < 0 || k >= sc->nshots || !views || n < 1 || nactors < 1 || !cams || !work || fps <= 0 ||
        width < 8 || height < 8)
        return IA_ERR_ARG;
    if (bytes < IA_PREVIS_SOLVE_BYTES(n)) return IA_ERR_NOMEM;
    sh = &sc->shot[k];
    subj = sh->actor;
    if (subj >= nactors || sh->over >= nactors) return IA_ERR_ARG;
    sm = raw + n;
    dir = ia__pv_turn(ia_previs_facing(views[subj].body, views[subj].world), ia_fix_mul(sh->side, IA__PV_DEG));
    for (i = 0; i < n; i++)
        ia__pv_aim_frame(sh, &views[(size_t)i * (size_t)nactors + (size_t)subj],
                         sh->over >= 0 ? &views[(size_t)i * (size_t)nactors + (size_t)sh->over] : NULL, dir, width,
                         height, &raw[i]);
    /* centred mean over 0.4 s each side */
    r = (int)ia_fix_mul(fps, IA_FIX(0.4));
#ifndef INVANIM_FLOAT
    r = (r + 0x8000) >> 16;
#endif
    if (r < 0) r = 0;
    for (i = 0; i < n; i++) {
        ia__pv_acc s[11];
        /* centred (so never lagging), narrower near the shot's ends */
        int h = IA__MIN(r, IA__MIN(i, n - 1 - i)), lo = i - h, hi = i + h, m = hi - lo + 1, q, c;
        for (c = 0; c < 11; c++) s[c] = 0;
        for (q = lo; q <= hi; q++) {
            s[0] += raw[q].anchor.x; s[1] += raw[q].anchor.y; s[2] += raw[q].anchor.z;
            s[3] += raw[q].dist; s[4] += raw[q].ty; s[5] += raw[q].f; s[6] += raw[q].eyey;
            s[7] += raw[q].head.x; s[8] += raw[q].head.y; s[9] += raw[q].head.z;
        }
        sm[i] = raw[i];
        sm[i].anchor = ia_vec3_make(IA__PV_MEAN(s[0], m), IA__PV_MEAN(s[1], m), IA__PV_MEAN(s[2], m));
        sm[i].dist = IA__PV_MEAN(s[3], m);
        sm[i].ty = IA__PV_MEAN(s[4], m);
        sm[i].f = IA__PV_MEAN(s[5], m);
        sm[i].eyey = IA__PV_MEAN(s[6], m);
        sm[i].head = ia_vec3_make(IA__PV_MEAN(s[7], m), IA__PV_MEAN(s[8], m), IA__PV_MEAN(s[9], m));
    }
    eye0 = ia_vec3_add(ia_vec3_make(sm[0].anchor.x, 0, sm[0].anchor.z), ia_vec3_scale(sm[0].dir, sm[0].dist));
    eye0.y = sm[0].eyey;
    if (sh->over >= 0) eye0 = sm[0].head;
    tgt0 = ia_vec3_make(sm[0].anchor.x, sm[0].ty, sm[0].anchor.z);
    f0 = sm[0].f;
    for (i = 0; i < n; i++) {
        ia_previs_aim *a = &sm[i];
        ia_vec3 eye, tgt = ia_vec3_make(a->anchor.x, a->ty, a->anchor.z), vel, rt;
        ia_fix f = a->f, lead = 0;
        int follow = 1;
        switch (sh->move) {
        case IA_MOVE_STATIC: eye = eye0; tgt = tgt0; f = f0; follow = 0; break;
        case IA_MOVE_PAN: eye = eye0; f = f0; break;
        case IA_MOVE_TILT: eye = eye0; tgt.x = tgt0.x; tgt.z = tgt0.z; f = f0; follow = 0; break;
        case IA_MOVE_DOLLY: {
            ia_vec3 d = ia_vec3_sub(a->anchor, sm[0].anchor);
            d.y = 0;
            eye = ia_vec3_add(ia_vec3_make(sm[0].anchor.x, 0, sm[0].anchor.z),
                              ia_vec3_scale(sm[0].dir, ia_fix_add(ia_vec3_dot(d, sm[0].dir), a->dist)));
            eye.y = a->eyey;
            if (sh->over >= 0) eye = a->head;
            break;
        }
        default:
            if (sh->over >= 0) {
                eye = a->head;
            } else {
                eye = ia_vec3_add(ia_vec3_make(a->anchor.x, 0, a->anchor.z), ia_vec3_scale(dir, a->dist));
                eye.y = a->eyey;
            }
            break;
        }
        if (follow && n > 1) { /* lead room ahead of a moving subject */
            int i0 = i > 0 ? i - 1 : 0, i1 = i < n - 1 ? i + 1 : n - 1;
            ia_fix depth, span_w, vr, hgt = views[subj].body->height;
            vel = ia_vec3_scale(ia_vec3_sub(sm[i1].anchor, sm[i0].anchor), ia_fix_div(fps, ia_fix_from_int(i1 - i0)));
            rt = ia_vec3_sub(tgt, eye);
            rt = ia_vec3_make(-rt.z, 0, rt.x);
            if (ia_vec3_normalize(rt, &rt) == IA_OK) {
                vr = ia_fix_div(ia_vec3_dot(vel, rt), ia_fix_mul(hgt, IA_FIX(0.5)));
                if (vr > IA_FIX_ONE) vr = IA_FIX_ONE;
                if (vr < -IA_FIX_ONE) vr = -IA_FIX_ONE;
                depth = ia_vec3_norm(ia_vec3_sub(tgt, eye));
                span_w = ia_fix_mul(ia_fix_div(depth, f), ia_fix_from_int(width)); /* frame width there */
                lead = ia_fix_mul(vr, ia_fix_div(span_w, IA_FIX(6)));
                tgt = ia_vec3_add(tgt, ia_vec3_scale(rt, lead));
            }
        }
        cams[i].eye = eye;
        cams[i].target = tgt;
        if (ia_camera_look_at(&cams[i].cam, f, ia_fix_from_int(width / 2), ia_fix_from_int(height / 2), width, height,
                              eye, tgt) != IA_OK) {
            /* straight down (overhead on the vertical): nudge the target */
            tgt.x = ia_fix_add(tgt.x, ia_fix_mul(views[subj].body->height, IA_FIX(0.01)));
            cams[i].target = tgt;
            if (ia_camera_look_at(&cams[i].cam, f, ia_fix_from_int(width / 2), ia_fix_from_int(height / 2), width,
                                  height, eye, tgt) != IA_OK)
                return IA_ERR_ARG;
        }
    }
    return IA_OK;
}

/* ---- assessment ---- */
void ia_previs_report_init(ia_previs_shot_report *r)
{
    memset(r, 0, sizeof *r);
    r->out_first = r->occ_first = r->cut_first = r->run_first = -1;
    r->cut_kind = r->run_kind = IA_PREVIS_CUT_NONE;
}

/* The nodes the shot keeps in frame, as a mask. */
static void ia__pv_kept(const ia_previs_shot *sh, const ia_previs_body *b, uint8_t *keep)
{
    int j, k, i;
    memset(keep, 0, (size_t)b->njoints);
    if (sh->joint_index >= 0) { keep[sh->joint_index] = 1; return; }
    switch (sh->size) {
    case IA_SHOT_EXTREME_LONG:
    case IA_SHOT_LONG:
    case IA_SHOT_MEDIUM_LONG:
        for (j = b->pelvis; j < b->njoints; j++) keep[j] = 1;
        if (sh->size == IA_SHOT_MEDIUM_LONG)
            for (k = 0; k < 2; k++) {
                for (i = 0; i < b->nleg[k] && b->leg[k][i] != b->knee[k]; i++) continue;
                for (; i < b->nleg[k]; i++) keep[b->leg[k][i]] = 0;
            }
        break;
    case IA_SHOT_MEDIUM:
        for (k = 0; k < 2; k++)
            for (i = 0; i < b->narm[k] && b->arm[k][i] != b->elbow[k]; i++) keep[b->arm[k][i]] = 1;
        /* fall through */
    case IA_SHOT_MEDIUM_CLOSE:
    case IA_SHOT_CLOSE_UP:
        for (i = 0; i < b->nhead; i++) keep[b->hchain[i]] = 1;
        break;
    default: keep[b->head] = 1; break;
    }
}

/* Squared distance between segments p1q1 and p2q2 (Ericson's closest
 * points), in the units given (body heights: every product small). */
static ia_fix ia__pv_seg_dist2(ia_vec3 p1, ia_vec3 q1, ia_vec3 p2, ia_vec3 q2)
{
    ia_vec3 d1 = ia_vec3_sub(q1, p1), d2 = ia_vec3_sub(q2, p2), r = ia_vec3_sub(p1, p2), c1, c2;
    ia_fix a = ia_vec3_dot(d1, d1), e = ia_vec3_dot(d2, d2), f = ia_vec3_dot(d2, r), s, t;
    ia_fix eps = IA_FIX(0.000001);
    if (a <= eps && e <= eps) return ia_vec3_dot(r, r);
    if (a <= eps) {
        s = 0;
        t = ia_fix_div(f, e);
    } else {
        ia_fix c = ia_vec3_dot(d1, r);
        if (e <= eps) {
            t = 0;
            s = ia_fix_div(-c, a);
        } else {
            ia_fix bb = ia_vec3_dot(d1, d2), den = ia_fix_sub(ia_fix_mul(a, e), ia_fix_mul(bb, bb));
            s = den > eps ? ia_fix_div(ia_fix_sub(ia_fix_mul(bb, f), ia_fix_mul(c, e)), den) : 0;
            if (s < 0) s = 0;
            if (s > IA_FIX_ONE) s = IA_FIX_ONE;
            t = ia_fix_div(ia_fix_add(ia_fix_mul(bb, s), f), e);
            if (t < 0) { t = 0; s = ia_fix_div(-c, a); }
            else if (t > IA_FIX_ONE) { t = IA_FIX_ONE; s = ia_fix_div(ia_fix_sub(bb, c), a); }
        }
        if (s < 0) s = 0;
        if (s > IA_FIX_ONE) s = IA_FIX_ONE;
    }
    if (t < 0) t = 0;
    if (t > IA_FIX_ONE) t = IA_FIX_ONE;
    c1 = ia_vec3_add(p1, ia_vec3_scale(d1, s));
    c2 = ia_vec3_add(p2, ia_vec3_scale(d2, t));
    r = ia_vec3_sub(c1, c2);
    return ia_vec3_dot(r, r);
}

/* Is p hidden from the eye by another actor's capsules or by the floor? */
static int ia__pv_hidden(ia_vec3 eye, ia_vec3 p, int subj, const ia_previs_view *views, int nactors,
                         const ia_body_shape *const *shapes, ia_fix inv_h)
{
    ia_vec3 o = ia_vec3_make(0, 0, 0), q = ia_vec3_scale(ia_vec3_sub(p, eye), inv_h);
    int a, j;
    if ((eye.y > 0 && p.y < 0) || (eye.y < 0 && p.y > 0)) return 1;
    for (a = 0; a < nactors; a++) {
        const ia_previs_body *b = views[a].body;
        const ia_xform *w = views[a].world;
        if (a == subj || !shapes || !shapes[a]) continue;
        for (j = b->pelvis + 1; j < b->njoints; j++) {
            int pj = b->parent[j];
            ia_fix r = ia_fix_mul(shapes[a]->radius[j], inv_h);
            if (r <= 0 || pj < 0) continue;
            if (ia__pv_seg_dist2(o, q, ia_vec3_scale(ia_vec3_sub(w[pj].t, eye), inv_h),
                                 ia_vec3_scale(ia_vec3_sub(w[j].t, eye), inv_h)) < ia_fix_mul(r, r))
                return 1;
        }
    }
    return 0;
}

/* Which side of the edge x = e (or y = e) a value is on. */
static int ia__pv_sgn(ia_fix v, ia_fix e) { return v < e ? -1 : 1; }

void ia_previs_assess_frame(const ia_previs_script *sc, int k, const ia_previs_view *views, int nactors,
                            const ia_body_shape *const *shapes, const ia_previs_cam *cam, int frame,
                            ia_previs_shot_report *r)
{
    const ia_previs_shot *sh;
    const ia_previs_body *b;
    const ia_xform *w;
    uint8_t keep[INVANIM_MAX_JOINTS];
    ia_fix U[INVANIM_MAX_JOINTS], V[INVANIM_MAX_JOINTS], z, W, H, top, bot, hu, hv, th, tol, inv_h;
    uint8_t in[INVANIM_MAX_JOINTS];
    int j, out = 0, hidden = 0, nkept = 0, head_hidden = 0, kind = IA_PREVIS_CUT_NONE, subj;
    if (!sc || k < 0 || k >= sc->nshots || !views || !cam || !r) return;
    sh = &sc->shot[k];
    subj = sh->actor;
    if (subj >= nactors) return;
    b = views[subj].body;
    w = views[subj].world;
    W = ia_fix_from_int(cam->cam.width);
    H = ia_fix_from_int(cam->cam.height);
    inv_h = ia_fix_div(IA_FIX_ONE, b->height);
    ia__pv_kept(sh, b, keep);
    top = IA_FIX_MAX;
    bot = -IA_FIX_MAX;
    for (j = b->pelvis; j < b->njoints; j++) {
        in[j] = (uint8_t)ia_camera_project(&cam->cam, w[j].t, &U[j], &V[j], &z);
        if (in[j]) {
            if (V[j] < top) top = V[j];
            if (V[j] > bot) bot = V[j];
        }
        if (in[j] && (U[j] < 0 || U[j] >= W || V[j] < 0 || V[j] >= H)) in[j] = 2; /* projected, outside */
        if (keep[j]) {
            nkept++;
            if (in[j] != 1) out = 1;
            if (ia__pv_hidden(cam->eye, w[j].t, subj, views, nactors, shapes, inv_h)) {
                hidden++;
                if (j == b->head) head_hidden = 1;
            }
        }
    }
    {
        ia_fix ht_u, ht_v;
        if (ia_camera_project(&cam->cam, ia__pv_head_top(b, w), &ht_u, &ht_v, &z)) {
            if (ht_v < top) top = ht_v;
        } else {
            ht_v = 0;
        }
        if (top > bot) top = bot;
        r->sum_h += ia_fix_div(ia_fix_sub(bot, top), H);
        r->sum_hr += ia_fix_div(ht_v, H);
    }
    hu = U[b->head];
    hv = V[b->head];
    {
        ia_fix d1 = ia_fix_abs(ia_fix_sub(hu, ia_fix_div(W, IA_FIX(3)))), d2 = ia_fix_abs(ia_fix_sub(hu, ia_fix_mul(W, IA_FIX(2.0 / 3))));
        ia_fix d3 = ia_fix_abs(ia_fix_sub(hv, ia_fix_div(H, IA_FIX(3)))), d4 = ia_fix_abs(ia_fix_sub(hv, ia_fix_mul(H, IA_FIX(2.0 / 3))));
        d1 = ia_fix_div(IA__MIN(d1, d2), W);
        d3 = ia_fix_div(IA__MIN(d3, d4), H);
        th = IA__MIN(d1, d3);
        r->sum_t += th;
    }
    r->frames++;
    if (out) {
        if (!r->out_frames) r->out_first = frame;
        r->out_frames++;
    }
    if (head_hidden || 2 * hidden > nkept) {
        if (!r->occ_frames) r->occ_first = frame;
        r->occ_frames++;
    }
    /* the frame's edges across a limb at a joint */
    tol = ia_fix_mul(H, IA_FIX(0.03));
    if (!out) {
        int kk, sd;
        for (kk = 0; kk < 5 && kind < 0; kk++)
            for (sd = 0; sd < 2 && kind < 0; sd++) {
                int jj = kk == 0 ? b->knee[sd] : kk == 1 ? b->ankle[sd] : kk == 2 ? b->elbow[sd] : kk == 3 ? b->wrist[sd] : b->neck;
                int pj = b->parent[jj], cj = -1, e;
                if (kk == 4 && sd) break;
                /* the limb goes on past the joint: its next node down the
                 * chain at least 2% of the height away (a wrist with no hand
                 * is the limb's end, not a joint the edge can cut at) */
                {
                    int at = jj, nx;
                    ia_fix gap = ia_fix_mul(b->height, IA_FIX(0.02));
                    for (;;) {
                        for (nx = at + 1; nx < b->njoints && b->parent[nx] != at; nx++) continue;
                        if (nx >= b->njoints) break;
                        if (ia_vec3_norm(ia_vec3_sub(w[nx].t, w[jj].t)) >= gap) { cj = nx; break; }
                        at = nx;
                    }
                }
                if (pj < b->pelvis || cj < 0 || in[jj] == 0 || in[pj] == 0 || in[cj] == 0) continue;
                for (e = 0; e < 2; e++) { /* the top and bottom edges: the size's lines */
                    ia_fix edge = e == 0 ? 0 : H;
                    ia_fix vj = e < 2 ? V[jj] : U[jj], vp = e < 2 ? V[pj] : U[pj], vc = e < 2 ? V[cj] : U[cj];
                    ia_fix across = e < 2 ? U[jj] : V[jj], lim = e < 2 ? W : H;
                    if (across < 0 || across >= lim) continue;
                    if (ia_fix_abs(ia_fix_sub(vj, edge)) < tol && ia__pv_sgn(vp, edge) != ia__pv_sgn(vc, edge)) {
                        kind = kk;
                        break;
                    }
                }
            }
    }
    if (kind == r->run_kind && kind >= 0) {
        r->run_len++;
    } else {
        r->run_kind = kind;
        r->run_len = kind >= 0 ? 1 : 0;
        r->run_first = frame;
    }
    if (r->run_len >= 4 && r->cut_kind < 0) {
        r->cut_kind = r->run_kind;
        r->cut_first = r->run_first;
    }
}

void ia_previs_report_finish(ia_previs_shot_report *r)
{
    if (!r || r->frames <= 0) return;
    r->height = IA__PV_MEAN(r->sum_h, r->frames);
    r->headroom = IA__PV_MEAN(r->sum_hr, r->frames);
    r->thirds = IA__PV_MEAN(r->sum_t, r->frames);
}

/* The eye's side of the line through p along u (unit, horizontal), as the
 * sine of its bearing from s off the line; 0 when on it. */
static ia_fix ia__pv_side(ia_vec3 u, ia_vec3 s, ia_vec3 eye)
{
    ia_vec3 d = ia_vec3_sub(eye, s);
    d.y = 0;
    if (ia_vec3_normalize(d, &d) != IA_OK) return 0;
    return ia_fix_sub(ia_fix_mul(u.z, d.x), ia_fix_mul(u.x, d.z));
}

static ia_vec3 ia__pv_anchor(const ia_previs_shot *sh, const ia_previs_view *v)
{
    return v->world[sh->joint_index >= 0 ? sh->joint_index : v->body->pelvis].t;
}

/* The camera's image x axis in world coordinates. */
static ia_vec3 ia__pv_cam_right(const ia_previs_cam *c)
{
    return ia_vec3_make(ia__pv_u2f(c->cam.world_to_cam.r.m[0][0]), ia__pv_u2f(c->cam.world_to_cam.r.m[0][1]),
                        ia__pv_u2f(c->cam.world_to_cam.r.m[0][2]));
}

static int ia__pv_visible(const ia_previs_cam *c, ia_vec3 p)
{
    ia_fix u, v, z;
    return ia_camera_project(&c->cam, p, &u, &v, &z) && u >= 0 && v >= 0 && u < ia_fix_from_int(c->cam.width) &&
           v < ia_fix_from_int(c->cam.height);
}

void ia_previs_assess_cut(const ia_previs_script *sc, int k, const ia_previs_view *before, const ia_previs_view *after,
                          const ia_vec3 *vel_before, const ia_vec3 *vel_after, int nactors,
                          const ia_previs_cam *cam_before, const ia_previs_cam *cam_after, int frame,
                          ia_previs_cut_report *r)
{
    const ia_previs_shot *s0, *s1;
    int a0, a1, a, other = -1, have_line = 0;
    ia_vec3 p0, p1, u0, u1;
    if (!r) return;
    memset(r, 0, sizeof *r);
    r->frame = frame;
    if (!sc || k < 0 || k + 1 >= sc->nshots || !before || !after || !cam_before || !cam_after) return;
    s0 = &sc->shot[k];
    s1 = &sc->shot[k + 1];
    a0 = s0->actor;
    a1 = s1->actor;
    if (a0 >= nactors || a1 >= nactors) return;
    p0 = ia__pv_anchor(s0, &before[a0]);
    p1 = ia__pv_anchor(s1, &after[a1]);
    /* the line of action, before and after the cut */
    if (a0 != a1) {
        u0 = ia_vec3_sub(before[a1].world[before[a1].body->pelvis].t, p0);
        u1 = ia_vec3_sub(p1, after[a0].world[after[a0].body->pelvis].t);
        have_line = 1;
    } else if (nactors >= 2) {
        ia_fix best = IA_FIX_MAX;
        for (a = 0; a < nactors; a++) {
            ia_fix d;
            if (a == a1) continue;
            d = ia_vec3_norm(ia_vec3_sub(after[a].world[after[a].body->pelvis].t, p1));
            if (d < best) { best = d; other = a; }
        }
        u0 = ia_vec3_sub(before[other].world[before[other].body->pelvis].t, p0);
        u1 = ia_vec3_sub(after[other].world[after[other].body->pelvis].t, p1);
        have_line = 1;
    } else if (vel_before && ia_vec3_norm(vel_before[a0]) > ia_fix_mul(before[a0].body->height, IA_FIX(0.1))) {
        u0 = u1 = vel_before[a0];
        have_line = 1;
    }
    if (have_line) {
        u0.y = u1.y = 0;
        if (ia_vec3_normalize(u0, &u0) == IA_OK && ia_vec3_normalize(u1, &u1) == IA_OK) {
            ia_fix sb = ia__pv_side(u0, p0, cam_before->eye), sa = ia__pv_side(u1, p1, cam_after->eye);
            ia_fix lim = IA_FIX(0.17365); /* sin 10 degrees */
            if (ia_fix_abs(sb) > lim && ia_fix_abs(sa) > lim && (sb < 0) != (sa < 0)) r->crossed = 1;
        }
    }
    /* the 30-degree rule */
    if (a0 == a1 && s0->joint_index == s1->joint_index) {
        ia_vec3 d0 = ia_vec3_sub(cam_before->target, cam_before->eye), d1 = ia_vec3_sub(cam_after->target, cam_after->eye);
        int ds = (int)s0->size - (int)s1->size;
        if (ia_vec3_normalize(d0, &d0) == IA_OK && ia_vec3_normalize(d1, &d1) == IA_OK &&
            ia_vec3_dot(d0, d1) > IA_FIX(0.86603) && ds <= 1 && ds >= -1)
            r->jump = 1;
    }
    /* screen direction */
    if (vel_before && vel_after) {
        ia_vec3 rb = ia__pv_cam_right(cam_before), ra = ia__pv_cam_right(cam_after);
        for (a = 0; a < nactors; a++) {
            ia_fix nb = ia_vec3_norm(vel_before[a]), na = ia_vec3_norm(vel_after[a]), hgt = before[a].body->height;
            ia_fix xb, xa;
            if (nb <= ia_fix_mul(hgt, IA_FIX(0.1)) || na <= ia_fix_mul(hgt, IA_FIX(0.1))) continue;
            if (!ia__pv_visible(cam_before, before[a].world[before[a].body->neck].t) ||
                !ia__pv_visible(cam_after, after[a].world[after[a].body->neck].t))
                continue;
            xb = ia_fix_div(ia_vec3_dot(vel_before[a], rb), nb);
            xa = ia_fix_div(ia_vec3_dot(vel_after[a], ra), na);
            if (ia_fix_abs(xb) <= IA_FIX(0.25) || ia_fix_abs(xa) <= IA_FIX(0.25)) continue;
            if ((xb < 0) != (xa < 0)) r->direction = 2;
            else if (r->direction == 0) r->direction = 1;
        }
    }
}

/* ---- one still camera for a whole motion ---- */
ia_status ia_previs_frame_still(const ia_previs_body *b, const ia_xform *worlds, int n, int stride, ia_shot_size size,
                                ia_fix side_deg, ia_fix lens, int width, int height, ia_previs_cam *out)
{
    ia_previs_shot sh;
    uint8_t keep[INVANIM_MAX_JOINTS];
    ia__pv_frame fr;
    ia_vec3 dir, c = ia_vec3_make(0, 0, 0);
    ia_fix f, dist, ty, eyey, want_span, want_c, maxspan = 0, mind;
    ia__pv_acc sx = 0, sz = 0, sy = 0, se = 0;
    int i, j, it;
    if (!b || !worlds || n < 1 || stride < b->njoints || !out || (unsigned)size > IA_SHOT_EXTREME_CLOSE_UP || width < 8 ||
        height < 8)
        return IA_ERR_ARG;
    memset(&sh, 0, sizeof sh);
    sh.size = size;
    sh.joint_index = -1;
    sh.over = -1;
    ia__pv_kept(&sh, b, keep);
    dir = ia__pv_turn(ia_previs_facing(b, worlds), ia_fix_mul(side_deg, IA__PV_DEG));
    for (i = 0; i < n; i++) {
        const ia_xform *w = worlds + (size_t)i * (size_t)stride;
        ia_fix span;
        ia__pv_framing(size, b, w, &fr);
        span = ia_fix_abs(ia_fix_sub(fr.top.y, fr.bot.y));
        if (span > maxspan) maxspan = span;
        sx += w[b->pelvis].t.x;
        sz += w[b->pelvis].t.z;
        sy += ia__pv_lerp(fr.top, fr.bot, IA_FIX(0.5)).y;
        se += w[b->head].t.y;
    }
    c.x = IA__PV_MEAN(sx, n);
    c.z = IA__PV_MEAN(sz, n);
    ty = IA__PV_MEAN(sy, n);
    eyey = IA__PV_MEAN(se, n);
    want_span = ia_fix_mul(ia_fix_sub(fr.vb, fr.vt), ia_fix_from_int(height));
    want_c = ia_fix_mul(ia_fix_add(fr.vb, fr.vt), ia_fix_from_int(height / 2));
    f = ia_fix_mul(ia_fix_div(lens ? lens : ia__pv_default_lens(size), IA_FIX(36)), ia_fix_from_int(width));
    dist = ia_fix_mul(f, ia_fix_div(maxspan, want_span));
    /* never inside the motion: every joint of every pose half a height or
     * more in front of the eye along the bearing */
    {
        ia_fix dmin = ia_fix_mul(b->height, IA_FIX(0.15));
        for (i = 0; i < n; i++)
            for (j = b->pelvis; j < b->njoints; j++) {
                ia_vec3 d = ia_vec3_sub(worlds[(size_t)i * (size_t)stride + (size_t)j].t, c);
                ia_fix reach;
                d.y = 0;
                reach = ia_fix_add(ia_vec3_dot(d, dir), ia_fix_mul(b->height, IA_FIX(0.5)));
                if (reach > dmin) dmin = reach;
            }
        if (dist < dmin) dist = dmin;
        mind = dmin;
    }
    for (it = 0; it < 20; it++) {
        ia_vec3 eye, tgt = ia_vec3_make(c.x, ty, c.z), rt;
        ia_fix vt = IA_FIX_MAX, vb = -IA_FIX_MAX, umin = IA_FIX_MAX, umax = -IA_FIX_MAX, r, rs, depth;
        int behind = 0;
        eye = ia_vec3_add(tgt, ia_vec3_scale(dir, dist));
        eye.y = eyey;
        if (ia_camera_look_at(&out->cam, f, ia_fix_from_int(width / 2), ia_fix_from_int(height / 2), width, height, eye,
                              tgt) != IA_OK)
            return IA_ERR_ARG;
        out->eye = eye;
        out->target = tgt;
        for (i = 0; i < n && !behind; i++) {
            const ia_xform *w = worlds + (size_t)i * (size_t)stride;
            ia_fix u, v, z;
            ia__pv_framing(size, b, w, &fr);
            if (!ia_camera_project(&out->cam, fr.top, &u, &v, &z) || !ia_camera_project(&out->cam, fr.bot, &u, &z, &z)) {
                behind = 1;
                break;
            }
            ia_camera_project(&out->cam, fr.top, &u, &v, &z);
            if (v < vt) vt = v;
            ia_camera_project(&out->cam, fr.bot, &u, &v, &z);
            if (v > vb) vb = v;
            for (j = b->pelvis; j < b->njoints; j++) {
                if (!ia_camera_project(&out->cam, w[j].t, &u, &v, &z)) { behind = 1; break; }
                if (size <= IA_SHOT_MEDIUM_LONG && v < vt) vt = v;
                if (size <= IA_SHOT_LONG && v > vb) vb = v;
                if (!keep[j]) continue;
                if (u < umin) umin = u;
                if (u > umax) umax = u;
            }
        }
        if (behind) { dist = ia_fix_mul(dist, IA_FIX(2)); continue; }
        /* the vertical span as the size says, and every kept joint within
         * 90% of the width: the larger of the two scales */
        r = ia_fix_div(ia_fix_sub(vb, vt) > ia_fix_from_int(2) ? ia_fix_sub(vb, vt) : ia_fix_from_int(2), want_span);
        rs = ia_fix_div(ia_fix_sub(umax, umin), ia_fix_mul(ia_fix_from_int(width), IA_FIX(0.9)));
        if (rs > r) r = rs;
        if (r > IA_FIX(4)) r = IA_FIX(4);
        if (r < IA_FIX(0.25)) r = IA_FIX(0.25);
        depth = ia_vec3_norm(ia_vec3_sub(tgt, eye));
        ty = ia_fix_add(ty, ia_fix_mul(ia_fix_sub(want_c, ia_fix_mul(ia_fix_add(vt, vb), IA_FIX(0.5))), ia_fix_div(depth, f)));
        rt = ia_vec3_sub(tgt, eye);
        rt = ia_vec3_make(-rt.z, 0, rt.x);
        if (ia_vec3_normalize(rt, &rt) == IA_OK)
            c = ia_vec3_add(c, ia_vec3_scale(rt, ia_fix_mul(ia_fix_sub(ia_fix_mul(ia_fix_add(umin, umax), IA_FIX(0.5)),
                                                                           ia_fix_from_int(width / 2)),
                                                             ia_fix_div(depth, f))));
        dist = ia_fix_mul(dist, r);
        if (dist < mind) dist = mind;
    }
    {
        ia_vec3 eye, tgt = ia_vec3_make(c.x, ty, c.z);
        eye = ia_vec3_add(tgt, ia_vec3_scale(dir, dist));
        eye.y = eyey;
        out->eye = eye;
        out->target = tgt;
        return ia_camera_look_at(&out->cam, f, ia_fix_from_int(width / 2), ia_fix_from_int(height / 2), width, height,
                                 eye, tgt);
    }
}

/* ========================================================================
 * 22. Priors from the motion database for fitting and tracking
 *
 * The paper's chapter 5.1 database applied to chapter 3's measuring: the
 * keyframe fit (section 11) gets a further prior pulling each layout
 * joint toward a target pose of the database (the nearest sample, or the
 * pose's projection on the eigenspace), through section 11's hook.
 * ====================================================================== */
ia_status ia_pose_prior_target(const ia_pose_prior *pr, const ia_fix *x, ia_fix *target, int *sample)
{
    const ia_db *db;
    int i, r, dim;
    if (sample) *sample = -1;
    if (!pr || !pr->db || !x || !target || pr->weight <= 0) return IA_ERR_ARG;
    db = pr->db;
    dim = db->dim;
    if (pr->mode == IA_PRIOR_NEAREST) {
        int best = -1;
#ifdef INVANIM_FLOAT
        double bd = 0;
#else
        uint64_t bd = 0;
#endif
        if (db->n < 1 || !db->x) return IA_ERR_ARG;
        for (r = 0; r < db->n; r++) {
            const ia_fix *v = db->x + (size_t)r * dim;
#ifdef INVANIM_FLOAT
            double acc = 0;
            for (i = 0; i < dim; i++) {
                double e = (double)x[i] - v[i];
                acc += e * e;
                if (best >= 0 && acc >= bd) break;
            }
#else
            uint64_t acc = 0;
            /* partial sums stop once past the best: the same winner */
            for (i = 0; i < dim; i++) {
                int64_t e = (int64_t)x[i] - (int64_t)v[i];
                acc += (uint64_t)(e * e);
                if (best >= 0 && acc >= bd) break;
            }
#endif
            if (best < 0 || acc < bd) { best = r; bd = acc; }
        }
        memcpy(target, db->x + (size_t)best * dim, sizeof *target * (size_t)dim);
        if (sample) *sample = best;
        return IA_OK;
    }
    if (pr->mode == IA_PRIOR_EIGEN) {
        const ia_kl *kl = &db->kl;
        int k = pr->k ? pr->k : kl->k, j;
        ia_fix y[INVANIM_KL_MAX_AXES];
        if (kl->k < 1 || k < 1 || k > kl->k || kl->dim != dim) return IA_ERR_ARG;
        for (j = 0; j < k; j++) {
            ia_fix lim = ia_fix_mul(IA_FIX(3.0), ia_fix_sqrt(kl->var[j]));
#ifdef INVANIM_FLOAT
            double acc = 0;
            for (i = 0; i < dim; i++) acc += (double)kl->axis[j][i] * ((double)x[i] - kl->mean[i]);
            y[j] = (ia_fix)acc;
#else
            int64_t acc = 0;
            for (i = 0; i < dim; i++) acc += (int64_t)kl->axis[j][i] * ((int64_t)x[i] - kl->mean[i]);
            y[j] = ia__sat32(ia__rshift_round(acc, 16));
#endif
            if (y[j] > lim) y[j] = lim;
            if (y[j] < -lim) y[j] = -lim;
            if (pr->shrink > 0) { /* toward the mean: var / (var + shrink noise) */
                ia_fix v = kl->var[j] > IA_FIX(1.0 / 16384) ? kl->var[j] : IA_FIX(1.0 / 16384);
                y[j] = ia_fix_mul(y[j], ia_fix_div(v, ia_fix_add(v, ia_fix_mul(pr->shrink, db->noise))));
            }
        }
        for (i = 0; i < dim; i++) target[i] = ia__kl_expand(kl, i, y, k);
        return IA_OK;
    }
    return IA_ERR_ARG;
}

/* The local rotations pose vector xt gives the layout's joints of q
 * (tgt[node]; the pelvis's with heading psi, in its parent's frame as q
 * has it); the other nodes untouched. */
static void ia__prior_apply(const ia_posevec_layout *l, const ia_skeleton *s, const ia_pose *q, const ia_fix *xt,
                            ia_fix psi, ia_rot3 *tgt)
{
    ia_rot3 t, rt, h, up;
    int j, a, chain[INVANIM_MAX_JOINTS], nc = 0;
    for (j = 0; j < l->njoints; j++) ia_posevec_joint_rotation(l, xt, j, &tgt[l->joint[j]]);
    /* The pelvis: its target is a world rotation without heading; put the
     * heading back (R_y(psi)) and take it into its parent's frame. */
    ia__rot3_heading(psi, 0, &h);
    a = l->joint[0];
    ia_rot3_mul(&h, &tgt[a], &t);
    for (j = s->j[a].parent; j >= 0; j = s->j[j].parent) chain[nc++] = j;
    ia_rot3_identity(&up);
    while (nc) ia_rot3_mul(&up, &q->rot[chain[--nc]], &up);
    ia_rot3_transpose(&up, &rt);
    ia_rot3_mul(&rt, &t, &tgt[a]);
    ia_rot3_orthonormalize(&tgt[a]);
}

static int ia__prior_layout_ok(const ia_posevec_layout *l, const ia_db *db, const ia_skeleton *s)
{
    int j;
    if (l->njoints < 1 || l->dim != db->dim) return 0;
    for (j = 0; j < l->njoints; j++)
        if (l->joint[j] < 0 || l->joint[j] >= s->njoints) return 0;
    return 1;
}

ia_status ia_pose_prior_rotations(const ia_pose_prior *pr, const ia_skeleton *s, const ia_pose *q, ia_rot3 *tgt,
                                  ia_fix *w)
{
    const ia_posevec_layout *l;
    ia_fix x[INVANIM_KL_MAX_DIM], xt[INVANIM_KL_MAX_DIM], psi;
    ia_status st;
    int j;
    if (!pr || !pr->db || !s || !q || !tgt || !w) return IA_ERR_ARG;
    l = &pr->db->layout;
    if (!ia__prior_layout_ok(l, pr->db, s)) return IA_ERR_ARG;
    ia__posevec_heading(s, l, q, x, &psi);
    st = ia_pose_prior_target(pr, x, xt, NULL);
    if (st) return st;
    for (j = 0; j < s->njoints; j++) { w[j] = 0; ia_rot3_identity(&tgt[j]); }
    ia__prior_apply(l, s, q, xt, psi, tgt);
    for (j = 0; j < l->njoints; j++) w[l->joint[j]] = pr->weight;
    return IA_OK;
}

typedef struct ia__prior_state {
    const ia_pose_prior *pr;
    ia_rot3 tgt[INVANIM_MAX_JOINTS];
    ia_fix w[INVANIM_MAX_JOINTS];
} ia__prior_state;

static void ia__prior_hook(void *ctx, const ia_skeleton *s, const ia_pose *q)
{
    ia__prior_state *ps = (ia__prior_state *)ctx;
    int j;
    if (ia_pose_prior_rotations(ps->pr, s, q, ps->tgt, ps->w) != IA_OK)
        for (j = 0; j < s->njoints; j++) ps->w[j] = 0;
}

ia_status ia_fit_pose_prior(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                            const ia_pose *init, const ia_fit_params *p, const ia_pose_prior *pr, void *work,
                            size_t work_bytes, ia_pose *out, ia_fit_report *rep)
{
    ia__prior_state ps;
    ia__fit_hook hook;
    if (!pr) return ia_fit_pose(s, c, obs, nobs, init, p, work, work_bytes, out, rep);
    if (!s || !c || !obs || !init || !out || !pr->db || pr->weight <= 0 ||
        (pr->mode != IA_PRIOR_NEAREST && pr->mode != IA_PRIOR_EIGEN) || pr->shrink < 0)
        return IA_ERR_ARG;
    if (pr->mode == IA_PRIOR_NEAREST && (pr->db->n < 1 || !pr->db->x)) return IA_ERR_ARG;
    if (pr->mode == IA_PRIOR_EIGEN && (pr->db->kl.k < 1 || pr->k < 0 || pr->k > pr->db->kl.k)) return IA_ERR_ARG;
    if (!ia__prior_layout_ok(&pr->db->layout, pr->db, s)) return IA_ERR_ARG;
    ps.pr = pr;
    hook.fn = ia__prior_hook;
    hook.ctx = &ps;
    hook.tgt = ps.tgt;
    hook.w = ps.w;
    return ia__fit_pose_run(s, c, obs, nobs, init, p, work, work_bytes, out, rep, &hook);
}

/* ========================================================================
 * 23. Feet on the ground: contacts, planted feet, leg IK
 *
 * The scene constraint of chapter 5.1: a recovered leg's foot that is in
 * contact with the floor is put on the floor and kept where it is while
 * the contact lasts, by moving the leg's rotations (the root's
 * translation, observed, stays).  Contacts from the foot point's height
 * above its floor height and its horizontal speed; each contact's target
 * the point's mean horizontal position over it at the floor height; the
 * correction (target minus recovered) interpolated linearly between
 * contacts so the leg moves smoothly in and out of them; then a damped
 * least-squares IK on the chain's rotations per frame.
 * ====================================================================== */
int ia_ground_contacts(const ia_vec3 *p, int n, ia_fix floor, ia_fix hmax, ia_fix vmax, int minlen,
                       uint8_t *contact)
{
    int t, count = 0;
    if (!p || !contact || n <= 0) return 0;
    for (t = 0; t < n; t++) {
        int a = t > 0 ? t - 1 : t, b = t + 1 < n ? t + 1 : t;
        ia_fix dx = ia_fix_sub(p[b].x, p[a].x), dz = ia_fix_sub(p[b].z, p[a].z), v;
        v = ia_vec3_norm(ia_vec3_make(dx, 0, dz));
        if (b > a) v = ia_fix_div(v, ia_fix_from_int(b - a));
        contact[t] = (uint8_t)(ia_fix_sub(p[t].y, floor) <= hmax && v <= vmax);
    }
    for (t = 0; t < n;) { /* runs shorter than minlen dropped */
        int e = t;
        if (!contact[t]) { t++; continue; }
        while (e < n && contact[e]) e++;
        if (e - t < minlen) memset(contact + t, 0, (size_t)(e - t));
        else count += e - t;
        t = e;
    }
    return count;
}

void ia_ground_offsets(const ia_vec3 *p, int n, const uint8_t *contact, ia_fix floor, ia_vec3 *off)
{
    int t, last = -1; /* last: the end (exclusive) of the previous run */
    ia_vec3 prev = ia_vec3_make(0, 0, 0);
    if (!p || !contact || !off || n <= 0) return;
    for (t = 0; t < n; t++) off[t] = ia_vec3_make(0, 0, 0);
    for (t = 0; t < n;) {
        int e = t, k, i;
        ia_vec3 m = ia_vec3_make(0, 0, 0);
        if (!contact[t]) { t++; continue; }
        while (e < n && contact[e]) e++;
        for (k = t; k < e; k++) { /* running mean, no overflow */
            ia_fix w = ia_fix_from_ratio(1, k - t + 1);
            m.x = ia_fix_add(m.x, ia_fix_mul(ia_fix_sub(p[k].x, m.x), w));
            m.z = ia_fix_add(m.z, ia_fix_mul(ia_fix_sub(p[k].z, m.z), w));
        }
        m.y = floor;
        for (k = t; k < e; k++) off[k] = ia_vec3_sub(m, p[k]);
        /* the gap before this run: from the previous run's last offset
         * to this run's first, or this one's held before the first run */
        for (i = last < 0 ? 0 : last; i < t; i++) {
            if (last < 0) off[i] = off[t];
            else {
                ia_fix f = ia_fix_from_ratio(i - last + 1, t - last + 1);
                off[i] = ia_vec3_add(prev, ia_vec3_scale(ia_vec3_sub(off[t], prev), f));
            }
        }
        prev = off[e - 1];
        last = e;
        t = e;
    }
    if (last > 0)
        for (t = last; t < n; t++) off[t] = prev;
}

ia_status ia_ground_ik(const ia_skeleton *s, ia_pose *p, int top, const int *eff, const ia_vec3 *target,
                       int neff, ia_fix scale, ia_fix lambda, int iters)
{
    static const int max_chain = IA_GROUND_MAX_CHAIN;
    ia_xform world[INVANIM_MAX_JOINTS];
    int chain[IA_GROUND_MAX_CHAIN], nc = 0, e, a, it, i, k, guard;
    ia_fix jac[3 * IA_GROUND_MAX_EFF * 3 * IA_GROUND_MAX_CHAIN], r[3 * IA_GROUND_MAX_EFF];
    ia_fix x[3 * IA_GROUND_MAX_CHAIN], work[IA_DLS_WORK(3 * IA_GROUND_MAX_CHAIN)];
    ia_status st;
    if (!s || !p || !eff || !target || neff < 1 || neff > IA_GROUND_MAX_EFF || scale <= 0 || lambda < 0 ||
        iters < 0 || top < 0 || top >= s->njoints || s->njoints > INVANIM_MAX_JOINTS)
        return IA_ERR_ARG;
    /* the chain: every ancestor of an effector up to top, with rotation */
    for (e = 0; e < neff; e++) {
        int found = 0;
        if (eff[e] < 0 || eff[e] >= s->njoints) return IA_ERR_ARG;
        if (eff[e] == top) continue; /* its origin does not move with the chain */
        for (a = s->j[eff[e]].parent, guard = 0; a >= 0; a = s->j[a].parent) {
            if (a >= s->njoints || ++guard > s->njoints) return IA_ERR_ARG;
            if (s->j[a].has_rot) {
                for (i = 0; i < nc && chain[i] != a; i++) {}
                if (i == nc) {
                    if (nc == max_chain) return IA_ERR_CAPACITY;
                    chain[nc++] = a;
                }
            }
            if (a == top) { found = 1; break; }
        }
        if (!found) return IA_ERR_ARG; /* not below top */
    }
    if (!nc) return IA_OK;
    for (it = 0; it < iters; it++) {
        ia_fk(s, p, world);
        for (i = 0; i < 3 * neff * 3 * nc; i++) jac[i] = 0;
        for (e = 0; e < neff; e++) {
            ia_vec3 pe = world[eff[e]].t, d = ia_vec3_sub(target[e], pe);
            r[3 * e] = ia_fix_div(d.x, scale);
            r[3 * e + 1] = ia_fix_div(d.y, scale);
            r[3 * e + 2] = ia_fix_div(d.z, scale);
            for (i = 0; i < nc; i++) {
                ia_vec3 lever;
                int below = 0;
                for (a = eff[e] == top ? -1 : s->j[eff[e]].parent; a >= 0; a = s->j[a].parent) {
                    if (a == chain[i]) below = 1;
                    if (a == top) break;
                }
                if (!below) continue;
                lever = ia_vec3_sub(pe, world[chain[i]].t);
                lever = ia_vec3_make(ia_fix_div(lever.x, scale), ia_fix_div(lever.y, scale), ia_fix_div(lever.z, scale));
                for (k = 0; k < 3; k++) {
                    /* dp = (R_c e_k) x (p - o_c) per radian about the joint's own axis k */
                    ia_vec3 ax = ia_rot3_apply(&world[chain[i]].r, ia_vec3_make(k == 0 ? IA_FIX_ONE : 0,
                                                                                 k == 1 ? IA_FIX_ONE : 0,
                                                                                 k == 2 ? IA_FIX_ONE : 0));
                    ia_vec3 c = ia_vec3_cross(ax, lever);
                    int col = 3 * i + k, m = 3 * nc;
                    jac[(3 * e) * m + col] = c.x;
                    jac[(3 * e + 1) * m + col] = c.y;
                    jac[(3 * e + 2) * m + col] = c.z;
                }
            }
        }
        st = ia_dls_solve(jac, 3 * neff, 3 * nc, r, lambda, x, work);
        if (st) return st;
        for (i = 0; i < nc; i++) ia_pose_apply_increment(p, chain[i], ia_vec3_make(x[3 * i], x[3 * i + 1], x[3 * i + 2]),
                                                         ia_vec3_make(0, 0, 0));
    }
    return IA_OK;
}

/* ========================================================================
 * 24. Heading restarts for the keyframe fit
 *
 * Support for chapter 3's keyframes: one view of a body filmed from the
 * hips up hardly tells which way the trunk faces (the shoulders and hips
 * project alike turned by a half turn, an arm flipped in depth makes up
 * the rest), and the fit keeps the side its start is on.  So the start is
 * turned about the vertical through the pelvis to several headings, each
 * fitted, and the fit of the lowest cost kept.
 * ====================================================================== */
int ia_pose_pelvis(const ia_skeleton *s)
{
    int j, pelvis = 0;
    if (!s || s->njoints < 1) return -1;
    for (;;) { /* down a chain of single children from the root */
        int kids = 0, next = -1;
        for (j = pelvis + 1; j < s->njoints; j++)
            if (s->j[j].parent == pelvis && !s->j[j].end_site) {
                if (next < 0) next = j;
                kids++;
            }
        if (kids != 1) break;
        pelvis = next;
    }
    return pelvis;
}

void ia_pose_turn(const ia_skeleton *s, const ia_pose *in, int node, ia_fix angle, ia_pose *out)
{
    ia_xform world[INVANIM_MAX_JOINTS];
    ia_rot3 ry;
    ia_vec3 pv, d;
    if (out != in) memcpy(out, in, sizeof *out);
    if (!s || s->njoints < 1) return;
    if (node < 0 || node >= s->njoints) node = 0;
    ia_fk(s, in, world);
    pv = world[node].t;
    ia_rot3_from_rotvec(&ry, ia_vec3_make(0, angle, 0));
    /* world[j] = root * local chain: turning the root's transform about
     * the vertical through pv turns every node about it */
    ia_rot3_mul(&ry, &in->rot[0], &out->rot[0]);
    ia_rot3_orthonormalize(&out->rot[0]);
    d = ia_rot3_apply(&ry, ia_vec3_sub(in->pos[0], pv));
    out->pos[0] = ia_vec3_add(pv, d);
}

ia_status ia_fit_pose_turns(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                            const ia_pose *init, const ia_fit_params *p, const ia_pose_prior *pr, int turns,
                            void *work, size_t work_bytes, ia_pose *out, ia_fit_report *rep, int *chosen,
                            ia_fit_report *each)
{
    ia_pose cand;
    ia_fit_report r, best_rep;
    ia_status st, best_st = IA_ERR_ARG;
    int k, pelvis, have = 0;
    if (chosen) *chosen = -1;
    if (!s || !c || !obs || !init || !out || out == init || turns < 1 || turns > 360) return IA_ERR_ARG;
    pelvis = ia_pose_pelvis(s);
    memset(&best_rep, 0, sizeof best_rep);
    for (k = 0; k < turns; k++) {
        /* k turns of 2 pi / turns: the start turned about the pelvis */
#ifdef INVANIM_FLOAT
        ia_fix a = (ia_fix)(2.0 * 3.14159265358979323846 * k / turns);
#else
        ia_fix a = (ia_fix)((2 * (int64_t)IA_FIX_PI * k + turns / 2) / turns);
#endif
        if (k) ia_pose_turn(s, init, pelvis, a, &cand);
        else memcpy(&cand, init, sizeof cand); /* exactly the init */
        memset(&r, 0, sizeof r);
        st = ia_fit_pose_prior(s, c, obs, nobs, &cand, p, pr, work, work_bytes, &cand, &r);
        if (each) {
            each[k] = r;
            if (st != IA_OK && st != IA_ERR_NOCONV) each[k].iters = -1;
        }
        if (st != IA_OK && st != IA_ERR_NOCONV) {
            /* a turned start with an observed node behind the camera is
             * skipped; any other failure is the caller's to see */
            if (k == 0 || st != IA_ERR_ARG) return st;
            continue;
        }
        if (!have || r.rms_px < best_rep.rms_px) {
            memcpy(out, &cand, sizeof *out);
            best_rep = r;
            best_st = st;
            have = 1;
            if (chosen) *chosen = k;
        }
    }
    if (rep) *rep = best_rep;
    return best_st;
}

/* ========================================================================
 * 25. Size tolerance for flow models
 *
 * Support for chapter 4.1's recognition on a camera, for performers who
 * move more or less than the ones learned: a flow trajectory with
 * magnitude channels
 * (ia_flow_params.magnitude) carries its shape in the first k dims (the
 * KL axes, centred and scaled by ia_rec_prepare) and its size in the
 * next k (the same axes unscaled).  Scored together, a vigorous
 * performer's wave lies as far from the learned waves as another action
 * does.  With a size band the shape alone is scored, and the size, the
 * RMS of the magnitude channels about their mean, is judged as a ratio
 * to the class's training sizes: a class is a candidate when the size
 * lies within its range widened size_band times each way.
 * ====================================================================== */
int ia_rec_score_dim(const ia_rec_model *m)
{
    if (m->size_band > 0 && m->match.shape > 0 && m->match.shape < m->dim) return m->match.shape;
    return m->dim;
}

ia_fix ia_rec_size(const ia_fix *p, int n, int dim, int stride, int from)
{
    int i, d;
    if (!p || n < 1 || from < 0 || from >= dim) return 0;
#ifdef INVANIM_FLOAT
    {
        double s = 0;
        for (d = from; d < dim; d++) {
            double mean = 0;
            for (i = 0; i < n; i++) mean += p[i * stride + d];
            mean /= n;
            for (i = 0; i < n; i++) s += (p[i * stride + d] - mean) * (p[i * stride + d] - mean);
        }
        return (ia_fix)sqrt(s / n);
    }
#else
    {
        uint64_t s = 0;
        for (d = from; d < dim; d++) {
            int64_t mean = 0;
            for (i = 0; i < n; i++) mean += p[i * stride + d];
            mean /= n;
            for (i = 0; i < n; i++) {
                int64_t e = (int64_t)p[i * stride + d] - mean;
                if (e > ((int64_t)1 << 29)) e = (int64_t)1 << 29;
                if (e < -((int64_t)1 << 29)) e = -((int64_t)1 << 29);
                s += (uint64_t)(e * e) >> 8; /* < 2^50 each, at most 2^12 of them */
            }
        }
        /* Q24 mean square -> Q12 root -> Q16 */
        return (ia_fix)ia__sat32((int64_t)ia__isqrt64(s / (uint64_t)n) << 4);
    }
#endif
}

void ia_rec_compute_sizes(ia_rec_model *m)
{
    size_t sz;
    int c, i;
    if (!m || m->match.shape <= 0 || m->match.shape >= m->dim) return;
    sz = ia__rec_tsize(m);
    for (c = 0; c < m->nclass; c++) m->min_size[c] = m->max_size[c] = 0;
    for (i = 0; i < m->ntempl; i++) {
        int c2 = m->tclass[i];
        ia_fix s = ia_rec_size(m->tval + (size_t)i * sz, m->match.points, m->dim, m->dim, m->match.shape);
        if (s <= 0) s = IA_FIX_EPS;
        if (!m->min_size[c2] || s < m->min_size[c2]) m->min_size[c2] = s;
        if (s > m->max_size[c2]) m->max_size[c2] = s;
    }
}

void ia_rec_size_filter(const ia_rec_model *m, const ia_rec_traj *t, ia_fix *best)
{
    int c, none;
    ia_fix s;
    if (!m || !t || !best || m->size_band <= 0 || m->match.shape <= 0 || m->match.shape >= m->dim) return;
    s = ia_rec_size(&t->p[0][0], t->n, t->dim, INVANIM_TRAJ_MAX_DIM, m->match.shape);
    none = ia_rec_find_class(m, IA_REC_NONE);
    for (c = 0; c < m->nclass; c++)
        if (c != none && !ia__in_range(s, m->min_size[c], m->max_size[c], m->size_band)) best[c] = IA_FIX_MAX;
}
