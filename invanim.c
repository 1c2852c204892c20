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

/* IA_NUMERICS_FRAGMENT: trigonometry, exp/log and 3-D linear algebra. */
#include "wip/ia_numerics.inc"
/* IA_DENSE_FRAGMENT: dense linear algebra. */
#include "wip/ia_dense.inc"
/* IA_FLOW_FRAGMENT: images and Lucas-Kanade. */
#include "wip/ia_flow.inc"
