/*
 * invanim.h - inverse animation for small machines: the whole public API.
 *
 * invanim turns video of people into articulated motion, recognises actions
 * in that motion and reuses it (after M. Yamamoto, "inverse animation",
 * IPSJ Journal 2006).  The core (invanim.c) is freestanding C99: no heap,
 * no stdio, no libm, no OS call.  Numbers are Q16.16 fixed point by default;
 * building with -DINVANIM_FLOAT makes the same source use float, the oracle
 * the tests compare the fixed build against.
 *
 * Options: define INVANIM_CONFIG_FILE as a header name ("my_config.h") to
 * have it included first; every option below then gets its default only if
 * that file left it undefined.
 *
 * Memory: the caller owns every state struct (put them on the stack or in a
 * global) and every variable-size work area; a macro or a query gives the
 * bytes an area needs ("ask the size, then hand me the memory").
 *
 * Errors: every fallible call returns an ia_status (0 ok, negative codes);
 * ia_strerror() names it.
 */
#ifndef INVANIM_H
#define INVANIM_H

#ifdef INVANIM_CONFIG_FILE
#include INVANIM_CONFIG_FILE
#endif

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define INVANIM_VERSION_MAJOR 0
#define INVANIM_VERSION_MINOR 1
#define INVANIM_VERSION_PATCH 0
#define INVANIM_VERSION_STRING "0.1.0"

/* ------------------------------------------------------------------------
 * Options (each overridable from INVANIM_CONFIG_FILE or -D)
 * ---------------------------------------------------------------------- */

/* Largest dense system (rows/cols) the small linear algebra handles; bounds
 * the stack temporaries of ia_dls_solve and ia_sym_eigen. */
#ifndef INVANIM_MAX_DOF
#define INVANIM_MAX_DOF 96
#endif

/* Most pyramid levels (level 0 is the full-size image). */
#ifndef INVANIM_MAX_LEVELS
#define INVANIM_MAX_LEVELS 8
#endif

/* Largest Lucas-Kanade window side (odd).  The accumulator bound written in
 * invanim.c holds for sides up to 31; a larger value is refused at compile
 * time. */
#ifndef INVANIM_LK_MAX_WIN
#define INVANIM_LK_MAX_WIN 31
#endif

/* Body model: most nodes (joints and End Sites) of a skeleton, and the
 * longest joint name kept (longer names are an error, never truncated). */
#ifndef INVANIM_MAX_JOINTS
#define INVANIM_MAX_JOINTS 96
#endif
#ifndef INVANIM_MAX_NAME
#define INVANIM_MAX_NAME 48
#endif
/* Surface samples the tracker uses per frame at most (ia_track_frame; 24
 * bytes of work area each). */
#ifndef INVANIM_TRACK_MAX_SAMPLES
#define INVANIM_TRACK_MAX_SAMPLES 8192
#endif

/* Largest image side any parser or pyramid accepts (hostile-input cap). */
#ifndef INVANIM_MAX_IMAGE_DIM
#define INVANIM_MAX_IMAGE_DIM 16384
#endif

/* ------------------------------------------------------------------------
 * Status codes
 * ---------------------------------------------------------------------- */
typedef enum ia_status {
    IA_OK = 0,
    IA_ERR_ARG = -1,         /* invalid argument (NULL, size out of range) */
    IA_ERR_NOMEM = -2,       /* caller's work area too small */
    IA_ERR_SINGULAR = -3,    /* system singular (zero or negative pivot) */
    IA_ERR_ILLCOND = -4,     /* system too ill-conditioned for the precision */
    IA_ERR_OVERFLOW = -5,    /* a result saturated the number range */
    IA_ERR_NOCONV = -6,      /* iteration did not converge */
    IA_ERR_CAPACITY = -7,    /* a compile-time capacity is exceeded */
    IA_ERR_FORMAT = -8,      /* malformed input (bad magic, bad field) */
    IA_ERR_TRUNCATED = -9,   /* input ends early */
    IA_ERR_TOO_BIG = -10,    /* dimensions past a cap, or size overflow */
    IA_ERR_UNSUPPORTED = -11,/* valid input this build does not handle */
    IA_ERR_IO = -12,         /* an OS call failed (ports only) */
    IA_ERR_EOF = -13         /* no more frames (ports only; not an error) */
} ia_status;

/* A short constant string naming a status ("ok", "singular system", ...). */
const char *ia_strerror(ia_status s);

/* ------------------------------------------------------------------------
 * Scalars
 *
 * ia_fix: Q16.16 in the fixed build, range [-32768, 32768), resolution
 * 2^-16 (1.5e-5).  Arithmetic saturates to [-IA_FIX_MAX, IA_FIX_MAX]
 * (symmetric, so negation never overflows) instead of wrapping.
 * ia_unit: Q2.30 in the fixed build, range [-2, 2), resolution 2^-30; used
 * for rotation-matrix entries so long kinematic chains keep 1e-8 precision.
 * In the float build both are float.
 * ---------------------------------------------------------------------- */
#ifdef INVANIM_FLOAT
typedef float ia_fix;
typedef float ia_unit;
#define IA_FIX(x) ((ia_fix)(x))
#define IA_UNIT(x) ((ia_unit)(x))
#define IA_FIX_ONE 1.0f
#define IA_UNIT_ONE 1.0f
#define IA_FIX_MAX 3.0e38f
#define IA_FIX_EPS 1.1920929e-7f
#else
typedef int32_t ia_fix;
typedef int32_t ia_unit;
#define IA_FIX_SHIFT 16
#define IA_UNIT_SHIFT 30
#define IA_FIX_ONE ((ia_fix)0x10000)
#define IA_UNIT_ONE ((ia_unit)0x40000000)
#define IA_FIX_MAX ((ia_fix)0x7FFFFFFF)
#define IA_FIX_EPS ((ia_fix)1)
/* Constants only (folded at compile time, never a runtime float op). */
#define IA_FIX(x) ((ia_fix)((x) >= 0 ? (x)*65536.0 + 0.5 : (x)*65536.0 - 0.5))
#define IA_UNIT(x) ((ia_unit)((x) >= 0 ? (x)*1073741824.0 + 0.5 : (x)*1073741824.0 - 0.5))
#endif

ia_fix ia_fix_from_int(int32_t i);           /* saturating */
int32_t ia_fix_to_int(ia_fix x);             /* rounds half away from zero */
ia_fix ia_fix_from_ratio(int32_t num, int32_t den); /* rounded; den 0 saturates */
ia_fix ia_fix_add(ia_fix a, ia_fix b);       /* saturating */
ia_fix ia_fix_sub(ia_fix a, ia_fix b);       /* saturating */
ia_fix ia_fix_mul(ia_fix a, ia_fix b);       /* rounded to nearest, saturating */
ia_fix ia_fix_div(ia_fix a, ia_fix b);       /* rounded; b == 0 saturates to sign(a) */
ia_fix ia_fix_abs(ia_fix a);
ia_fix ia_fix_sqrt(ia_fix a);                /* a < 0 gives 0; error <= 0.5 ulp */
/* Trigonometry in radians.  sin/cos: any input, absolute error <= 2 ulp.
 * atan2: result in [-pi, pi], absolute error <= 2 ulp; atan2(0,0) = 0. */
ia_fix ia_fix_sin(ia_fix rad);
ia_fix ia_fix_cos(ia_fix rad);
ia_fix ia_fix_atan2(ia_fix y, ia_fix x);
/* exp: relative error <= 1e-4 (absolute 2 ulp for small results); saturates
 * above x = 10.3972 and is 0 below -11.09.  log: x <= 0 gives -IA_FIX_MAX;
 * absolute error <= 2 ulp. */
ia_fix ia_fix_exp(ia_fix x);
ia_fix ia_fix_log(ia_fix x);

#define IA_FIX_PI IA_FIX(3.14159265358979323846)

/* Host-side conversions (tests, ports, CLI).  The core never calls them, so
 * a freestanding build without floating point never links them. */
static inline double ia_fix_to_double(ia_fix x)
{
#ifdef INVANIM_FLOAT
    return (double)x;
#else
    return (double)x / 65536.0;
#endif
}
static inline ia_fix ia_fix_from_double(double d)
{
#ifdef INVANIM_FLOAT
    return (ia_fix)d;
#else
    double s = d * 65536.0;
    if (s >= 2147483647.0) return IA_FIX_MAX;
    if (s <= -2147483647.0) return -IA_FIX_MAX;
    return (ia_fix)(s >= 0 ? s + 0.5 : s - 0.5);
#endif
}
static inline double ia_unit_to_double(ia_unit x)
{
#ifdef INVANIM_FLOAT
    return (double)x;
#else
    return (double)x / 1073741824.0;
#endif
}
static inline ia_unit ia_unit_from_double(double d) /* rounded, saturating */
{
#ifdef INVANIM_FLOAT
    return (ia_unit)d;
#else
    double s = d * 1073741824.0;
    if (s > 2147483647.0) s = 2147483647.0;
    if (s < -2147483647.0) s = -2147483647.0;
    return (ia_unit)(s >= 0 ? s + 0.5 : s - 0.5);
#endif
}

/* ------------------------------------------------------------------------
 * Small 3-D linear algebra
 *
 * Positions and general 3x3 matrices are ia_fix; rotations (ia_rot3) keep
 * ia_unit entries.  A rigid transform maps p to R p + t (column vectors).
 * ---------------------------------------------------------------------- */
typedef struct ia_vec3 { ia_fix x, y, z; } ia_vec3;
typedef struct ia_mat3 { ia_fix m[3][3]; } ia_mat3;   /* m[row][col] */
typedef struct ia_rot3 { ia_unit m[3][3]; } ia_rot3;  /* orthonormal */
typedef struct ia_xform { ia_rot3 r; ia_vec3 t; } ia_xform;

ia_vec3 ia_vec3_make(ia_fix x, ia_fix y, ia_fix z);
ia_vec3 ia_vec3_add(ia_vec3 a, ia_vec3 b);
ia_vec3 ia_vec3_sub(ia_vec3 a, ia_vec3 b);
ia_vec3 ia_vec3_scale(ia_vec3 a, ia_fix s);
ia_fix ia_vec3_dot(ia_vec3 a, ia_vec3 b);    /* 64-bit accumulate, one rounding */
ia_vec3 ia_vec3_cross(ia_vec3 a, ia_vec3 b);
ia_fix ia_vec3_norm(ia_vec3 a);              /* 64-bit sum of squares */
/* Unit vector; IA_ERR_SINGULAR for the zero vector (out set to 0). */
ia_status ia_vec3_normalize(ia_vec3 a, ia_vec3 *out);

void ia_mat3_identity(ia_mat3 *m);
void ia_mat3_mul(const ia_mat3 *a, const ia_mat3 *b, ia_mat3 *out); /* out may alias */
ia_vec3 ia_mat3_apply(const ia_mat3 *m, ia_vec3 v);
void ia_mat3_transpose(const ia_mat3 *a, ia_mat3 *out);
ia_fix ia_mat3_det(const ia_mat3 *a);
/* IA_ERR_SINGULAR when |det| is below 2^-16 relative to the entries. */
ia_status ia_mat3_inverse(const ia_mat3 *a, ia_mat3 *out);

void ia_rot3_identity(ia_rot3 *r);
void ia_rot3_mul(const ia_rot3 *a, const ia_rot3 *b, ia_rot3 *out); /* out may alias */
void ia_rot3_transpose(const ia_rot3 *a, ia_rot3 *out);             /* = inverse */
ia_vec3 ia_rot3_apply(const ia_rot3 *r, ia_vec3 v);
/* Re-orthonormalise (Gram-Schmidt on rows), keeping repeated products exact. */
void ia_rot3_orthonormalize(ia_rot3 *r);
void ia_rot3_to_mat3(const ia_rot3 *r, ia_mat3 *out);

/* Euler angles, BVH convention.  The order names the channel order as it
 * appears in the file: IA_EULER_ZXY means "Zrotation Xrotation Yrotation",
 * R = Rz(a0) * Rx(a1) * Ry(a2) acting on column vectors (intrinsic).
 * Angles are DEGREES in ia_fix (exact range reduction; 1.5e-5 degree
 * resolution, what BVH round trips need). */
typedef enum ia_euler_order {
    IA_EULER_XYZ = 0, IA_EULER_XZY, IA_EULER_YXZ,
    IA_EULER_YZX, IA_EULER_ZXY, IA_EULER_ZYX
} ia_euler_order;
/* Axis index (0 = X, 1 = Y, 2 = Z) of the order's i-th rotation. */
int ia_euler_axis(ia_euler_order order, int i);
void ia_rot3_from_euler(ia_rot3 *r, ia_euler_order order, const ia_fix deg[3]);
/* Extract angles in the given order.  With prev (may be NULL) the solution
 * nearest to prev is chosen among the two equivalent triples and all their
 * 360-degree shifts, so sequences stay continuous; at the middle axis'
 * +-90 degrees (gimbal) the free sum/difference is split to stay near prev.
 * Without prev the middle angle is kept in [-90, 90] and the others in
 * (-180, 180]. */
void ia_rot3_to_euler(const ia_rot3 *r, ia_euler_order order, const ia_fix *prev_deg,
                      ia_fix out_deg[3]);
/* Rotation vector (axis * angle, RADIANS in ia_fix) <-> rotation: the
 * exponential and logarithm maps.  The log returns an angle in [0, pi]. */
void ia_rot3_from_rotvec(ia_rot3 *r, ia_vec3 w);
ia_vec3 ia_rot3_to_rotvec(const ia_rot3 *r);

void ia_xform_identity(ia_xform *x);
/* out = a * b (apply b first); out may alias a or b. */
void ia_xform_compose(const ia_xform *a, const ia_xform *b, ia_xform *out);
void ia_xform_inverse(const ia_xform *a, ia_xform *out);
ia_vec3 ia_xform_apply(const ia_xform *x, ia_vec3 p);
/* Homogeneous 4x4, row-major, ia_fix entries (last row 0 0 0 1). */
void ia_xform_to_mat4(const ia_xform *x, ia_fix out[16]);
void ia_xform_from_mat4(ia_xform *x, const ia_fix m[16]);

/* ------------------------------------------------------------------------
 * Dense linear algebra, n <= INVANIM_MAX_DOF, row-major arrays owned by the
 * caller (element (i, j) at a[i * n + j]).  Dot products accumulate in 64
 * bits and round once.  Singular or ill-conditioned systems are reported,
 * never silently wrong.
 * ---------------------------------------------------------------------- */
/* In place: the lower triangle of a becomes L with a = L L^T (only the
 * lower triangle is read; the upper one is left unspecified).
 * IA_ERR_SINGULAR on a pivot <= 0, IA_ERR_ILLCOND when the pivot^2 of row j
 * (1-based) is not clearly above its rounding noise: below 2^-13 of its
 * diagonal entry a_jj (float), below 2^-10 sqrt(j a_jj) (fixed, whose
 * rounding is absolute: 2^-10 of a_jj = 1 in row 1, relatively stricter for
 * small entries and long rows).  The condition number is then past the
 * inverse of that ratio, beyond what the precision resolves. */
ia_status ia_chol_factor(ia_fix *a, int n);
/* Solve L L^T x = b with the factor from ia_chol_factor; b and x may alias. */
ia_status ia_chol_solve(const ia_fix *l, int n, const ia_fix *b, ia_fix *x);
/* In place: a = L D L^T, L unit lower (strictly lower part stored), D on the
 * diagonal (only the lower triangle is read).  Works for indefinite
 * symmetric matrices, without pivoting: zero pivots are reported as
 * IA_ERR_SINGULAR; a pivot d_j failing the Cholesky test against
 * (|L||D||L^T|)_jj (= a_jj when definite), or growth of |L||D||L^T| past
 * 2^13 (fixed: 2^10) times max |a_ij|, as IA_ERR_ILLCOND. */
ia_status ia_ldlt_factor(ia_fix *a, int n);
ia_status ia_ldlt_solve(const ia_fix *ld, int n, const ia_fix *b, ia_fix *x);
/* Damped least squares: x = argmin |J x - r|^2 + lambda^2 |x|^2, J is m x n
 * (row-major, m rows).  work must hold IA_DLS_WORK(n) ia_fix.  Solved by
 * Cholesky of J^T J + lambda^2 I (which squares J's condition number), with
 * its statuses. */
#define IA_DLS_WORK(n) ((size_t)(n) * (size_t)(n) + (size_t)(n))
ia_status ia_dls_solve(const ia_fix *j, int m, int n, const ia_fix *r, ia_fix lambda,
                       ia_fix *x, ia_fix *work);
/* Symmetric eigen decomposition by cyclic Jacobi rotations.  a (n x n; only
 * its lower triangle is read) is destroyed; evals (n) come out sorted in
 * decreasing order and evecs (n x n) holds the matching unit eigenvectors as
 * COLUMNS.  IA_ERR_NOCONV if the off-diagonal mass is not below tolerance
 * after max_sweeps sweeps (0 = default 50); IA_ERR_OVERFLOW if an
 * eigenvalue is past the number range. */
ia_status ia_sym_eigen(ia_fix *a, int n, ia_fix *evals, ia_fix *evecs, int max_sweeps);

/* ------------------------------------------------------------------------
 * Images
 * ---------------------------------------------------------------------- */
/* A view of an 8-bit gray image; stride in bytes (>= width). */
typedef struct ia_image {
    uint8_t *data;
    int width, height, stride;
} ia_image;

/* A Gaussian pyramid built into caller memory.  Every level is stored with a
 * border of `border` pixels on each side, filled by reflection (OpenCV's
 * BORDER_REFLECT_101), so window sampling needs no bounds checks;
 * img[l].data points at the level's first real pixel.  Each level is also
 * kept as int16 samples times 64 (wide[l], border included): the tracker's
 * inner loops read those, which lets them run on 16-bit vector lanes.  With
 * IA_PYR_DERIVS the Scharr derivatives of every level are kept too, as two
 * int16 planes (ix, iy), zero in the border.  wide, ix and iy share one
 * geometry, stride16 int16 elements per row. */
#define IA_PYR_DERIVS 1u
typedef struct ia_pyramid {
    int levels;
    int border;
    ia_image img[INVANIM_MAX_LEVELS];
    int16_t *wide[INVANIM_MAX_LEVELS];
    int16_t *ix[INVANIM_MAX_LEVELS];      /* NULL without IA_PYR_DERIVS */
    int16_t *iy[INVANIM_MAX_LEVELS];
    int stride16[INVANIM_MAX_LEVELS];     /* in int16 elements */
} ia_pyramid;

/* Border a window of side `win` needs (what ia_pyramid_build uses): the
 * window may sit up to its side outside the image, and its rows are read
 * rounded up to 8 samples (whole 16-bit vector registers), plus the
 * bilinear neighbour. */
#define IA_PYR_BORDER(win) ((((win) + 7) & ~7) + 1)
#define IA__PYR_LVL(w, h, b, l, n, bpp) \
    ((l) < (n) ? ((size_t)(((w) >> (l)) + 1 + 2 * (b)) * (size_t)(((h) >> (l)) + 1 + 2 * (b)) * (bpp) + 128) : 0)
#define IA__PYR_SUM(w, h, b, n, bpp) \
    (IA__PYR_LVL(w, h, b, 0, n, bpp) + IA__PYR_LVL(w, h, b, 1, n, bpp) + \
     IA__PYR_LVL(w, h, b, 2, n, bpp) + IA__PYR_LVL(w, h, b, 3, n, bpp) + \
     IA__PYR_LVL(w, h, b, 4, n, bpp) + IA__PYR_LVL(w, h, b, 5, n, bpp) + \
     IA__PYR_LVL(w, h, b, 6, n, bpp) + IA__PYR_LVL(w, h, b, 7, n, bpp))
/* Upper bound of the bytes ia_pyramid_build needs (levels <= 8), usable in
 * static array sizes; ia_pyramid_bytes() gives the exact figure.  Per pixel:
 * 1 byte, 2 for the wide samples, 4 more for derivatives. */
#define IA_PYRAMID_BYTES(w, h, levels, win) IA__PYR_SUM(w, h, IA_PYR_BORDER(win), levels, 3)
#define IA_PYRAMID_DERIV_BYTES(w, h, levels, win) IA__PYR_SUM(w, h, IA_PYR_BORDER(win), levels, 7)
size_t ia_pyramid_bytes(int width, int height, int levels, int win, unsigned flags);
/* Build `levels` levels (1..INVANIM_MAX_LEVELS; fewer if the image gets
 * smaller than the window) from src: level l+1 is the 5x5 binomial
 * ([1 4 6 4 1]/16 each way) low-pass of level l, subsampled by 2, size
 * ((w+1)/2, (h+1)/2), borders by reflection (as OpenCV's pyrDown). */
ia_status ia_pyramid_build(ia_pyramid *pyr, const ia_image *src, int levels, int win,
                           unsigned flags, void *mem, size_t mem_bytes);
/* Scharr derivatives of src into two planes ix, iy (stride in int16
 * elements), borders by reflection, unnormalised as OpenCV's: Ix = 32 times
 * the gray-level gradient for a ramp; |Ix|, |Iy| <= 16 * 255. */
void ia_scharr(const ia_image *src, int16_t *ix, int16_t *iy, int stride);
/* Bilinear sample at (x, y) in pixels, 1/16384-pixel weights; result in
 * gray levels as ia_fix.  Coordinates are clamped to the image. */
ia_fix ia_image_sample(const ia_image *img, ia_fix x, ia_fix y);

/* ------------------------------------------------------------------------
 * Sparse pyramidal Lucas-Kanade (Bouguet's formulation, as OpenCV's
 * calcOpticalFlowPyrLK)
 * ---------------------------------------------------------------------- */
typedef struct ia_point { ia_fix x, y; } ia_point;

#define IA_LK_USE_INITIAL 1u   /* next_pts holds initial guesses */
/* A uniform window throughout, exactly OpenCV's model.  By default the two
 * finest levels use a centre-weighted window (separable parabolic weights
 * 1 - u^2), as cheap and measurably more accurate where the flow varies
 * across the window (Middlebury: median endpoint error 5-19% lower on four
 * of the eight pairs, 0.5-3% lower on three, equal on RubberWhale); the
 * coarser levels, which only seed the finer ones, stay uniform, and a point
 * the weighted window loses is retried with the uniform one, so weighting
 * never loses a point the uniform tracker keeps.  The texture test
 * (min_eig) is always on the unweighted gradients, as OpenCV's. */
#define IA_LK_UNIFORM 2u
typedef struct ia_lk_params {
    int win;          /* window side, odd, 3..INVANIM_LK_MAX_WIN (OpenCV: 21) */
    int max_level;    /* coarsest level used, 0..INVANIM_MAX_LEVELS-1: OpenCV's
                         maxLevel (3, i.e. four levels) */
    int max_iters;    /* per level (30) */
    ia_fix eps;       /* stop when the step is below eps pixels (0.01); above
                         level 0, whose estimates the finer levels refine,
                         below 4 eps */
    /* Minimum eigenvalue of the window's mean gradient matrix, in (gray
     * levels per pixel)^2; equals OpenCV's minEigThreshold * 1024 (default
     * 1e-4 * 1024 = 0.1024). */
    ia_fix min_eig;
    unsigned flags;
} ia_lk_params;
/* OpenCV's defaults: 21x21 window (or INVANIM_LK_MAX_WIN if smaller),
 * maxLevel 3, 30 iterations, eps 0.01, minEigThreshold 1e-4. */
void ia_lk_default_params(ia_lk_params *p);

/* Track n points from prev to next.  prev must be built with IA_PYR_DERIVS,
 * both with the same window (border) and max_level + 1 levels (the levels
 * both pyramids have are used when the image was too small for more).  status[i] is 1 when tracked; 0 when the point left the
 * image, its window left the pyramid border, or its system was degenerate
 * (then next_pts[i] holds the last estimate and err[i] is 0).  err[i] (may be
 * NULL) is the mean absolute gray-level difference over the window, as
 * OpenCV's default error. */
ia_status ia_lk_track(const ia_pyramid *prev, const ia_pyramid *next, const ia_point *prev_pts,
                      ia_point *next_pts, uint8_t *status, ia_fix *err, int n,
                      const ia_lk_params *p);


/* ------------------------------------------------------------------------
 * Body model (the paper's eq. (1)-(2)): a tree of parts, each a frame
 * relative to its parent.  Read and written as BVH, as Blender reads it.
 *
 * Units: positions in the file's units (Q16.16: up to 32767), angles in
 * degrees (Q16.16), rotations as ia_rot3 (Q2.30).
 * ---------------------------------------------------------------------- */
typedef enum ia_channel {
    IA_CH_XPOS = 0, IA_CH_YPOS, IA_CH_ZPOS, IA_CH_XROT, IA_CH_YROT, IA_CH_ZROT
} ia_channel;

typedef struct ia_joint {
    char name[INVANIM_MAX_NAME]; /* an End Site is named after its parent plus "_end" */
    int16_t parent;              /* -1 for the root; parents come before children */
    uint8_t end_site;            /* 1 for an End Site (no channels) */
    uint8_t nchannels;           /* 0..6 distinct channels (files have 0, 3 or 6) */
    uint8_t channel[6];          /* ia_channel values in file order */
    uint8_t has_pos, has_rot;    /* position / rotation channels present */
    ia_euler_order order;        /* order of its rotation channels (file order;
                                    missing axes appended in X, Y, Z order at 0) */
    int16_t first_channel;       /* index of its first value in a MOTION row */
    ia_vec3 offset;              /* OFFSET from the parent */
} ia_joint;

typedef struct ia_skeleton {
    int njoints;        /* nodes, in file (depth-first) order */
    int nchannels;      /* values per MOTION row */
    int nframes;        /* frames declared by MOTION (0 when absent) */
    int64_t frame_ns;   /* Frame Time in nanoseconds */
    ia_joint j[INVANIM_MAX_JOINTS];
} ia_skeleton;

/* A pose: every node's translation from its parent (its OFFSET, or its
 * position channels where it has them: they replace the OFFSET, as Blender
 * and MotionBuilder read them) and rotation relative to its parent. */
typedef struct ia_pose {
    ia_vec3 pos[INVANIM_MAX_JOINTS];
    ia_rot3 rot[INVANIM_MAX_JOINTS];
} ia_pose;

/* Where a BVH problem is: the line (1-based) and a short message. */
typedef struct ia_bvh_error {
    int line;
    char msg[96];
} ia_bvh_error;

/* Parse the HIERARCHY and the MOTION header (Frames, Frame Time) from a
 * memory buffer; *motion_at receives the offset of the first frame row and
 * *motion_line its line.  Keywords are case-insensitive, CRLF or LF, tabs,
 * names with spaces, any channel order, 0/3/6 channels.  Errors name the
 * line: unknown keyword, too many joints (IA_ERR_CAPACITY), unbalanced
 * braces, a number that is not one, a bad channel count. */
ia_status ia_bvh_parse(const char *text, size_t len, ia_skeleton *s, size_t *motion_at,
                       int *motion_line, ia_bvh_error *err);
/* Frame by frame over the MOTION rows (no frame is stored). */
typedef struct ia_bvh_reader {
    const char *text;
    size_t len, pos;
    int line, frame;
} ia_bvh_reader;
void ia_bvh_reader_init(ia_bvh_reader *r, const char *text, size_t len, size_t motion_at,
                        int motion_line);
/* Next row into values (s->nchannels, Q16.16).  IA_ERR_EOF after the last
 * declared frame; errors name the line: a row with the wrong number of
 * values, fewer rows than Frames declares, rows past it. */
ia_status ia_bvh_next_frame(ia_bvh_reader *r, const ia_skeleton *s, ia_fix *values,
                            ia_bvh_error *err);
/* Text out, into caller buffers; each returns the bytes the text needs (as
 * snprintf: nothing past cap is written, the text is NUL-terminated when it
 * fits).  Numbers are written with 6 decimals, so reading them back gives
 * every channel exactly. */
size_t ia_bvh_write_hierarchy(const ia_skeleton *s, int nframes, char *buf, size_t cap);
size_t ia_bvh_write_frame(const ia_skeleton *s, const ia_fix *values, char *buf, size_t cap);

/* Channels <-> pose.  to_channels extracts Euler angles in each joint's
 * order, continuous with prev (may be NULL) through +-180 and +-90. */
void ia_pose_from_channels(const ia_skeleton *s, const ia_fix *values, ia_pose *p);
void ia_pose_to_channels(const ia_skeleton *s, const ia_pose *p, const ia_fix *prev, ia_fix *values);
/* Forward kinematics: world[j] = world[parent] * (pos[j], rot[j]). */
void ia_fk(const ia_skeleton *s, const ia_pose *p, ia_xform *world);
/* Motion as increments in a part's own moving frame (eq. (2)): rot <- rot *
 * exp(w) with w in radians, so incremental updates never meet gimbal lock;
 * dt moves the part's translation in its parent's frame. */
void ia_pose_apply_increment(ia_pose *p, int joint, ia_vec3 w, ia_vec3 dt);
/* The pose parameters the tracker and the fitter solve for: the root's
 * translation (columns 0..2), then 3 rotation increments per node with
 * rotation channels, in node order (the root's own rotation, if any, at
 * 3..5).  Returns the count; index[j] receives the first parameter of node
 * j (-1 when it has none; index[root] = 0, its translation). */
int ia_pose_dofs(const ia_skeleton *s, int16_t *index);

/* ------------------------------------------------------------------------
 * Cameras: a pinhole looking from eye at target, world up +Y, image x to
 * the right and y down, focal length and principal point in pixels.
 * ---------------------------------------------------------------------- */
typedef struct ia_camera {
    ia_fix f, cx, cy;
    int width, height;
    ia_xform world_to_cam; /* camera frame: x right, y down, z forward */
} ia_camera;
/* IA_ERR_ARG when eye == target, the view is along +-Y (up undefined), or
 * f <= 0. */
ia_status ia_camera_look_at(ia_camera *c, ia_fix f, ia_fix cx, ia_fix cy, int width, int height,
                            ia_vec3 eye, ia_vec3 target);
/* Project a world point: 1 and (u, v, depth) when in front of the camera
 * (depth > 0), 0 otherwise. */
int ia_camera_project(const ia_camera *c, ia_vec3 p, ia_fix *u, ia_fix *v, ia_fix *depth);
/* The 2 x ndof Jacobian of the projection of a point fixed to node `joint`
 * (given in world coordinates at the current pose, world[] from ia_fk) with
 * respect to the ia_pose_dofs parameters; rows u then v, row-major, ndof
 * columns.  IA_ERR_ARG when the point is behind the camera (jac zeroed),
 * IA_ERR_OVERFLOW when an entry saturates the Q16.16 range. */
ia_status ia_camera_point_jacobian(const ia_camera *c, const ia_skeleton *s, const ia_xform *world,
                                   int joint, ia_vec3 p, const int16_t *dof_index, int ndof,
                                   ia_fix *jac);


/* ------------------------------------------------------------------------
 * Body shape and rendering (issue 3, items 5-6).
 *
 * The body is drawn as one capsule per bone: the segment from node j's
 * parent to node j (both from ia_fk's world transforms), swept by a sphere
 * of radius radius[j] (file units; 0 = no capsule, the root never has one).
 * ---------------------------------------------------------------------- */
typedef struct ia_body_shape {
    ia_fix radius[INVANIM_MAX_JOINTS];
} ia_body_shape;

/* The default shape, from the rest pose (the OFFSETs) and its largest
 * extent H (the body's height for a standing skeleton): 0.2 times the
 * bone's length clamped to [0.03 H, 0.055 H]; 0.085 H for the trunk (bones
 * with three or more End Sites below them: spine, chest); 0.055 H for a
 * bone to an End Site pointing up (+Y, the head); none for zero-length
 * bones. */
void ia_body_shape_default(const ia_skeleton *s, ia_body_shape *b);

/* Override radii from text, one joint a line:
 *     # comment (also after a value)
 *     JOINT_NAME RADIUS
 * JOINT_NAME is the node's name as in the skeleton (spaces allowed: the
 * radius is the last field; an End Site is its parent's name plus "_end");
 * RADIUS a non-negative decimal number (digits, optional '.' and fraction)
 * in file units, 0 removing the capsule.  Joints not named keep the radius
 * b already holds (call ia_body_shape_default first).  Errors:
 * IA_ERR_FORMAT with *err_line (1-based, may be NULL) for an unknown joint,
 * a missing or malformed radius, a radius past 32767 or a line longer than
 * INVANIM_MAX_NAME + 64; b is left unchanged on error. */
ia_status ia_body_shape_parse(const ia_skeleton *s, const char *text, size_t len,
                              ia_body_shape *b, int *err_line);

/* Render flags. */
#define IA_RENDER_TEXTURED 1u /* a solid texture fixed to every part */
#define IA_RENDER_STICK 2u    /* only a stick figure, over target's content */

/* The depth buffer: one int32 per pixel (width * height, row-major, no
 * padding) holding the INVERSE depth of the nearest surface drawn,
 * IA_RENDER_ZSCALE / depth (depth in file units along the camera's axis);
 * 0 (nothing drawn, infinitely far) after ia_render_clear.  Nearer is
 * larger.  Bones with an end nearer than IA_RENDER_NEAR are not drawn. */
#define IA_ZBUF_BYTES(w, h) ((size_t)(w) * (size_t)(h) * 4)
#define IA_RENDER_ZSCALE 268435456.0 /* 2^28 */
#define IA_RENDER_NEAR 0.25

/* Fill target with gray (0..255) and zero the depth buffer (either may be
 * NULL; zbuf holds target's width * height entries). */
void ia_render_clear(ia_image *target, int gray, int32_t *zbuf);

/* Draw the body (world[] from ia_fk) seen by c into target (8-bit gray, the
 * camera's width and height, else IA_ERR_ARG) over what target and zbuf
 * already hold.  Pixel (x, y) samples the image point u = x, v = y.
 *
 * Shaded capsules (default), drawn front to back: each capsule is drawn
 * as its perspective impostor.  A pixel is covered when its distance d to
 * the projected segment is below the projected radius rho at the nearest
 * segment point (rho = f r / sqrt(z^2 - r^2) at the ends, affine between
 * them, as the inverse depth is).  Its depth is that point's, moved along
 * the pixel's own ray, minus the bulge r beta sqrt(1 - (d / rho)^2), where
 * beta accounts for how obliquely the ray meets the bone.  Against an exact
 * ray-capsule intersection (tests/test_render.c) the mean depth error is
 * under 1.5% of r and the silhouettes differ only on boundary pixels.  The
 * end caps sit 0.1% of the depth back, so where two bones meet the side of
 * the neighbouring bone wins instead of rounding noise.  Lambert shading
 * with a fixed light above-left of the camera (gray 40..235; with
 * IA_RENDER_TEXTURED mostly ambient, 180..235, so a turning part keeps its
 * brightness as optical flow assumes).  With
 * IA_RENDER_TEXTURED the albedo (55..245) is a sum of two sinusoids of the
 * drawn surface point itself (from the pixel's ray and depth) in the parent
 * node's frame, in units of the radius, with per-node directions and
 * phases, so the texture moves rigidly with the part at any angle to the
 * view.
 *
 * IA_RENDER_STICK: lines from every node to its parent and a dot at every
 * node, white (255) with a black outline, over target; zbuf is neither
 * read nor written (may be NULL).  Nodes behind the camera are skipped,
 * and so is a placement root (a root with a single child above a body that
 * branches, such as the Bandai Namco files' joint_Root on the floor while
 * the hips move): no false bone from it to the hips.
 *
 * IA_RENDER_STICK takes precedence over the capsule flags.  Limits:
 * image sides up to 4096 (else IA_ERR_ARG), f >= 8 pixels; capsules whose
 * ends project farther than 2048 pixels outside the image are skipped.
 *
 * Cost (callgrind, x86-64 -O3): about 220 instructions per pixel of every
 * capsule covering it (overlaps at joints count twice), 60 fewer without
 * the texture; a 320x240 textured frame of a 31-joint CMU skeleton covering
 * 16% of the image takes 4.6 million, 27% 7.4 million (clearing included).
 * No heap; under 2 KB of stack. */
ia_status ia_render_body(const ia_skeleton *s, const ia_body_shape *b, const ia_xform *world,
                         const ia_camera *c, unsigned flags, ia_image *target, int32_t *zbuf);
#define IA_RENDER_MAX_DIM 4096 /* largest image side ia_render_body draws */
#define IA_RENDER_MIN_F 8      /* smallest focal length, pixels */

/* ------------------------------------------------------------------------
 * Keyframe fitting from 2-D joints (issue 3, item 7): the paper's GUI
 * keyframe fit made scriptable.  Given the image positions of some nodes
 * (joints or End Sites) seen through a camera, find the pose whose
 * projection matches them: damped least squares (Levenberg-Marquardt) on
 * the reprojection error, over the ia_pose_dofs parameters (the root's
 * translation, then rotation increments in each part's moving frame,
 * eq. (2)).  Bone lengths are the skeleton's: non-root position channels
 * keep the initial pose's values.  Priors, each a weighted residual added
 * to the pixel residuals (weights in pixels, so they compare directly with
 * the reprojection error):
 *  - the initial pose: prior_weight px per radian of each joint's rotation
 *    away from its initial rotation (|log(R_init^T R)|);
 *  - joint limits: a BVH file carries no anatomical limits, so the limit is
 *    a cone around the initial pose: a rotation more than limit_angle
 *    radians away from its initial one costs a further limit_weight px per
 *    radian beyond the cone (a soft bound, one-sided, quadratic cost);
 *  - the root's depth, weakly observed by one camera: depth_weight px per
 *    relative change of the root's camera depth (moving the root along the
 *    viewing axis by 1% of its initial distance costs 0.01 depth_weight px).
 * One view cannot tell a bone tilted toward the camera from its mirror
 * image tilted away, and LM keeps the side it reaches; so after the solve,
 * every bone (a node with one child, something observed below it) tilted
 * more than about 15 degrees out of the plane through its near end
 * perpendicular to the viewing ray is flipped to the other side, the bones
 * below it keeping their directions, refined for up to flip_iters trials,
 * and kept when the total cost is lower.
 * ---------------------------------------------------------------------- */

/* One observed node: its index in the skeleton and its image position
 * (pixels, the camera's convention: x right, y down). */
typedef struct ia_fit_obs {
    int16_t joint;
    ia_fix u, v;
} ia_fit_obs;

typedef struct ia_fit_params {
    int max_iters;        /* LM trials, accepted or not (default 200) */
    ia_fix lambda;        /* initial Marquardt damping, relative to the
                             Jacobi-scaled normal equations (1/8); kept in
                             [1/512, 64] */
    ia_fix prior_weight;  /* px per radian away from the initial pose (8) */
    ia_fix limit_angle;   /* radians of free rotation around the initial
                             pose before the limit penalty (pi/4) */
    ia_fix limit_weight;  /* px per radian beyond limit_angle (64) */
    ia_fix depth_weight;  /* px per relative root depth change (32) */
    ia_fix max_step;      /* largest rotation increment of a step, radians (0.5) */
    ia_fix step_tol;      /* converged when a step moves no parameter by more
                             than this, in px of its scaled effect (1/256) */
    int flip_iters;       /* LM trials of each depth-flip restart; 0: none (40) */
    int depth_evals;      /* distances tried by the depth search; 0 (the
                             default): none; 12 is the tested setting */
    ia_fix depth_step;    /* its step, relative to the root's distance (1/128) */
    ia_fix noise_px;      /* the observations' noise in px, which weighs the
                             data against the search's volume term; 0 (the
                             default): the RMS residual of the solve, so
                             exact observations leave the solve's depth */
} ia_fit_params;
void ia_fit_default_params(ia_fit_params *p);

typedef struct ia_fit_report {
    int iters;          /* LM trials of the main solve (<= max_iters) */
    int converged;      /* 1 when the step or the cost stopped changing */
    ia_fix rms_init_px; /* RMS reprojection error (px per point) at the init */
    ia_fix rms_px;      /* ... at the result */
    int flips;          /* depth-flip restarts kept (a lower cost) */
    int flip_trials;    /* LM trials spent on depth-flip restarts */
    int depth_trials;   /* LM trials spent by the depth search */
    ia_fix depth_shift; /* the distance it chose, relative to the solve's
                           (0.02: the root 2% farther from the camera) */
} ia_fit_report;

/* Work area of ia_fit_pose (bytes) for nobs observations and ndof
 * parameters (ia_pose_dofs); usable in static sizes.  ia_fit_work_bytes
 * gives the same figure from the skeleton (0 for a NULL or empty skeleton
 * or nobs < 1).  About 120 KB for a 31-joint CMU skeleton (96 parameters)
 * and 31 observations: the two 96 x 96 normal matrices dominate. */
#define IA_FIT_WORK_BYTES(nobs, ndof)                                                        \
    (sizeof(ia_xform) * INVANIM_MAX_JOINTS + 3 * sizeof(ia_pose) +                          \
     sizeof(ia_fix) * ((size_t)2 * (size_t)(nobs) * (size_t)(ndof) + (size_t)2 * (nobs) +   \
                       (size_t)2 * (size_t)(ndof) * (size_t)(ndof) + (size_t)9 * (ndof)) + 64)
size_t ia_fit_work_bytes(const ia_skeleton *s, int nobs);

/* Fit the pose to nobs observations (a node may appear more than once: it
 * then weighs more) from init, through camera c.  out (may be init)
 * receives the best pose found; rep (may be NULL) the figures above.
 * Non-root position channels keep init's values; a root without position
 * channels keeps its translation.  Accuracy (tests/test_fit.c, 1-px noise,
 * 20% of the nodes unseen, init 10-15 degrees off per joint and its root
 * 5% of the height away, camera 3 heights away, body about 270 px tall):
 * mean 3-D joint error 2.3-4.1% of the body height, almost all of it along
 * the viewing axis.  The solve leans toward the camera: a bone it may tilt
 * out of the image plane absorbs noise and the init's perturbation by
 * shortening, never by lengthening, so the body comes closer.  Fitted from
 * the true pose itself the same data give 1.6-2.0%: the issue's 2% target
 * is not met.  The depth search (off by default) takes the distance back
 * by its marginal likelihood: from those randomly perturbed inits it
 * lowers the mean over the four test clips from 2.95% to 2.52%
 * (cmu_131_03 4.1 -> 2.4%, cmu_01_01 2.57 -> 2.76%); from the pose 0.4 s
 * earlier (the previous keyframe, keyframes every 12 frames at 30 fps) it
 * is worse on two clips of four (cmu_01_01 8.7 -> 10.0%, bandai_kick 4.9
 * -> 5.1%) and better on two, hence off by default.  From that init the
 * solve itself fits the image to the noise (mean RMS 1.0-1.3 px) but ends
 * 4.9-15% of the height from the truth (the init 7-35%): one view leaves
 * the depth of every limb to the priors, and they are centred on the wrong
 * pose.  The evidence the search acts on is thin: on the test clips the
 * chosen distance scores 0.05-0.5 nats better than the solve's own
 * (requiring a gain of 1 nat leaves every fit where the solve put it), so
 * it follows a weak preference for the farther, less foreshortened body
 * rather than a measurement.
 * The depth search (depth_evals > 0, a root with position channels): the
 * body is moved along the ray through its root in steps of depth_step of
 * its distance, from the solve's distance outward while the score drops,
 * then to the vertex of the parabola through the best and its two
 * neighbours; at each distance the pose is refined (flip_iters LM trials)
 * with the depth held, and scored by cost / (2 noise_px^2) + log det(A) / 2
 * (A the Gauss-Newton normal matrix: Laplace's approximation of the
 * likelihood with every other parameter integrated out).  The pose of the
 * best score is returned; exact observations leave the solve's distance.
 * p may be NULL (defaults).  Returns IA_OK when converged; IA_ERR_NOCONV
 * when max_iters ran out first (out still holds the best pose);
 * IA_ERR_ARG for NULL pointers, nobs < 1, a node index out of range, or an
 * observed node behind the camera at the initial pose; IA_ERR_CAPACITY when
 * the skeleton has more than INVANIM_MAX_DOF parameters; IA_ERR_NOMEM when
 * work_bytes is below ia_fit_work_bytes; IA_ERR_OVERFLOW when a Jacobian
 * entry or a normal-equation sum passes the number range (fixed build:
 * entries past 32767 px per radian or unit, as for a node very near the
 * camera); IA_ERR_ILLCOND (or the factorisation's status) when the damped
 * normal equations cannot be solved even at the largest damping.  After
 * NOCONV, OVERFLOW or ILLCOND out holds the best pose reached; after ARG,
 * NOMEM or CAPACITY its content is unspecified. */
ia_status ia_fit_pose(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                      const ia_pose *init, const ia_fit_params *p, void *work, size_t work_bytes,
                      ia_pose *out, ia_fit_report *rep);

/* ------------------------------------------------------------------------
 * Motion capture from video (issue 4): model-based tracking between
 * keyframes, drift correction, scene constraints, temporary occlusion.
 * ---------------------------------------------------------------------- */

/* --- Pose interpolation and drift correction (the paper's chapter 3) --- */

/* Spherical linear interpolation of rotations: a at t = 0, b at t = 1 (t in
 * [0, 1], Q16.16; outside it clamps), along the shorter arc:
 * a exp(t log(a^T b)).  The ends are copies of a and b, bit for bit.  Near
 * a half turn the arc's axis comes from the symmetric part of a^T b (as
 * ia_rot3_to_rotvec); at exactly pi both arcs are shortest and either may
 * be taken.  Fixed build: the log and exp are taken in Q30 radians, a few
 * 1e-9 from the exact slerp away from pi.  out may alias a or b. */
void ia_rot3_slerp(const ia_rot3 *a, const ia_rot3 *b, ia_fix t, ia_rot3 *out);
/* Every node: rotation slerped, translation (pos[]) linearly interpolated;
 * t = 0 and 1 give a and b exactly. */
void ia_pose_interpolate(const ia_skeleton *s, const ia_pose *a, const ia_pose *b, ia_fix t,
                         ia_pose *out);

/* The paper's rotation drift correction for one part: given the keyframe
 * rotation t0, the n >= 1 measured per-frame increments r[0..n-1] (part
 * frame: rot_k = rot_{k-1} r[k-1]) and the next keyframe's rotation tn, find
 * the per-frame correction X with t0 r[0] X r[1] X ... r[n-1] X = tn.
 * Newton's method on X: moving X to X exp(d) moves the product P to
 * P exp(M d) to first order, M = sum_k S_k^T with S_k the product after
 * the k-th X; each step solves the 3x3 system M d = -log(tn^T P) (exact in
 * the residual, so convergence is quadratic: 2-4 iterations in the tests,
 * from X = I), until the step is below 2^-20 rad (about 1e-6) or max_iters
 * (0: default 20) ran out.  The steps and residuals are kept in Q30 radians
 * in the fixed build: the corrected product then ends within about 2e-7 rad
 * of tn for n up to 600 (the products' rounding).  A total drift past a
 * half turn (n |x| > pi) may converge to another X that also ends on tn.
 * *x_out receives X; *iters (may be NULL) the iterations used.  IA_OK;
 * IA_ERR_NOCONV when the iterations ran out (x_out holds the last
 * estimate); IA_ERR_SINGULAR when M is singular (x_out holds the estimate
 * so far): a half turn per frame, or a part turning a full turn about one
 * axis within the interval (corrections about the other two axes average
 * out over it, so no constant X is determined); IA_ERR_ARG for n < 1 or
 * NULL pointers. */
ia_status ia_drift_solve_rotation(const ia_rot3 *t0, const ia_rot3 *r, int n, const ia_rot3 *tn,
                                  ia_rot3 *x_out, int max_iters, int *iters);

/* Correct a tracked interval in place: poses[0] is the first keyframe
 * (left unchanged), poses[1..n-1] the accumulated tracking, key_end the
 * keyframe pose of poses[n-1]'s frame.  Every node's translation (pos[],
 * the root's and any position channel's) gets the final error spread
 * evenly: pos_k += (key_end.pos - poses[n-1].pos) k / (n-1) (exact at
 * k = n-1); every node with rotation channels has its rotations rebuilt
 * from their measured per-frame increments rot_{k-1}^T rot_k with the
 * correction X of ia_drift_solve_rotation (no work area: the increments
 * are re-read from poses), so poses[n-1] ends on key_end to the solve's
 * accuracy (about 1e-7 rad).  A node whose solve is SINGULAR gets its end
 * error spread instead, rot_k times the slerp from I to
 * rot_{n-1}^T key_end.rot by k / (n-1), and also ends on key_end.  n >= 2.
 * Returns IA_OK, else the worst status of the per-node solves (SINGULAR
 * before NOCONV; the poses are corrected either way); IA_ERR_ARG for NULL
 * pointers or n < 2 (nothing changed). */
ia_status ia_drift_correct(const ia_skeleton *s, ia_pose *poses, int n, const ia_pose *key_end);

/* Temporary occlusion: hidden[k * s->njoints + j] != 0 marks node j's
 * rotation in poses[k] as unmeasured (too few visible samples).  Each run
 * of hidden frames of a node is replaced by the slerp of that node's local
 * rotation between the nearest unhidden frames before and after it (a run
 * touching either end of the array keeps the nearest unhidden rotation; a
 * node hidden in every frame is left alone).  Translations are left as
 * they are.  Returns the number of (frame, node) rotations replaced (0 for
 * NULL pointers or n < 1). */
int ia_pose_fill_hidden(const ia_skeleton *s, ia_pose *poses, int n, const uint8_t *hidden);

/* --- Frame-to-frame pose increments from image differences --- */

/* A scene constraint on one node for one frame: its world position should
 * be target on the axes set in axes (bit 0 x, 1 y, 2 z), weighted by weight
 * (px per file unit: a 1-unit miss costs as much as weight px of image
 * motion error).  The ground constraint is made of these. */
typedef struct ia_track_anchor {
    int16_t joint;
    uint8_t axes;
    ia_vec3 target;
    ia_fix weight;
} ia_track_anchor;

typedef struct ia_track_params {
    int levels;         /* pyramid levels used, coarse to fine (3) */
    int max_iters;      /* Gauss-Newton iterations per level (4) */
    ia_fix sample_step; /* pixels between surface samples at level 0 (2; at
                           least 0.5) */
    int min_samples;    /* a part with fewer visible samples is hidden (12) */
    ia_fix damping;     /* prior toward the guess: gray levels of mean
                           residual per radian of a part's increment (or per
                           body size / 8 of the root's), each part's weighted by
                           the square root of its share of the samples (16) */
    ia_fix robust;      /* Huber threshold on the brightness residual (coarse
                           levels; Tukey's biweight at 4 times it on the
                           finest), gray levels (8) */
    int max_samples;    /* at most INVANIM_TRACK_MAX_SAMPLES (the default) */
    const struct ia_pose_prior *prior; /* the motion database's prior
                           (section 22's ia_pose_prior; its weight in this
                           struct's damping units, gray levels of mean
                           residual per radian, times each part's share as
                           the damping is): NULL (the default), none */
} ia_track_params;
void ia_track_default_params(ia_track_params *p);

typedef struct ia_track_report {
    int samples;                           /* visible samples used at level 0 */
    int iters;                             /* iterations over all levels */
    ia_fix rms_init, rms;                  /* brightness residual (gray levels) at the
                                              initial guess and the result, level 0 */
    uint16_t part_samples[INVANIM_MAX_JOINTS]; /* visible samples per node (its bone) */
    uint8_t hidden[INVANIM_MAX_JOINTS];    /* 1 when its subtree's samples are under
                                              min_samples, or when the midpoint of
                                              every bone of the node (to each child)
                                              is outside the image or behind the
                                              camera at from (such a bone gives no
                                              samples: out of the image is hidden,
                                              as occluded is) */
} ia_track_report;

/* Work area (bytes) of ia_track_frame for a width x height camera and a
 * skeleton of ndof parameters; ia_track_work_bytes gives it from the
 * skeleton. */
size_t ia_track_work_bytes(const ia_skeleton *s, int width, int height);

/* Estimate the pose in the next frame.  from is the pose in the previous
 * frame (prev, next: the two frames' pyramids, IA_PYR_DERIVS on next, the
 * camera's size); *pose is the initial guess for the next frame (from
 * itself, or a prediction) and receives the estimate.  Samples are points
 * on the body shape's capsules visible in the model's own z-buffer at
 * from; each gives Ix u + Iy v + It = 0 with (u, v) written through the
 * kinematic Jacobian; stacked, robustly weighted, solved by damped least
 * squares coarse to fine, iterated; increments applied in each part's
 * moving frame; the prior pulls toward the guess.  anchors (may be NULL,
 * nanchors 0) add scene constraints for the next frame. */
ia_status ia_track_frame(const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c,
                         const ia_pyramid *prev, const ia_pyramid *next, const ia_pose *from,
                         ia_pose *pose, const ia_track_anchor *anchors, int nanchors,
                         const ia_track_params *p, void *work, size_t work_bytes,
                         ia_track_report *rep);

/* --- A whole interval between two keyframes (the paper's procedure) --- */

/* Supplies frame k (0..n-1) of the interval into *img (8-bit gray, the
 * camera's width and height; img->data points into memory the callback
 * owns and keeps valid until the next call).  Return IA_OK or an error,
 * which ia_track_interval passes on. */
typedef ia_status (*ia_track_frames_fn)(void *user, int k, ia_image *img);

typedef struct ia_track_interval_params {
    ia_track_params frame;  /* per-frame tracking (ia_track_default_params's, but
                               damping 24, sample_step 1.5, min_samples 6,
                               robust 6) */
    int rounds;             /* rounds of tracking + correction, at most (3); the
                               loop stops earlier once no node moves by more than
                               round_tol between rounds */
    int correct;            /* 1: drift correction against the end keyframe (default);
                               0: plain accumulation (--no-correction) */
    int predict;            /* where each frame's solve starts (and what its prior
                               pulls toward): 0 the last frame's pose; bit 0: the
                               last frame's motion continued (first round); bit 1:
                               the previous round's corrected pose (later rounds);
                               bit 2: the last frame's pose moved on by the
                               keyframes' own motion, ia_pose_interpolate's from
                               key0 to key1 (first round, with correction; bit 0
                               takes precedence).  Default 6 (bits 1 and 2): a
                               fast foot starts near where it goes */
    ia_fix round_tol;       /* file units (default: 0.1% of the body's size S) */
    int use_ground;         /* 1: the ground plane y = ground_y holds feet in contact */
    ia_fix ground_y;
    ia_fix contact_height;  /* a foot node within this of the plane (default 3% of S) */
    ia_fix contact_speed;   /* and moving less than this per frame (default 0.4% of S)
                               is in contact */
    ia_fix ground_weight;   /* gray levels per file unit of a constraint's miss
                               (default 64 / (1% of S)) */
    int depth_from_keys;    /* 1 (default): with correction and a neighbouring
                               keyframe (below), the body's distance from the camera
                               (its nodes' mean) follows a cubic through the
                               keyframes' distances, the track's frames moved along
                               the ray to meet it; 0: the track's own distance */
    const ia_pose *key_before; /* the keyframe before key0, gap_before frames before
                                  it (NULL: none; default) */
    int gap_before;
    const ia_pose *key_after;  /* the keyframe after key1, gap_after frames after it
                                  (NULL: none; default) */
    int gap_after;
    int check_keys;         /* 1 (default): with correction, after the last round the
                               interval's track is compared with the keyframes alone
                               (ia_pose_interpolate's) by the images: each sequence's
                               brightness residual summed over the interval's frame
                               pairs (from frame t's pose to frame t+1's, no solve);
                               the keyframes alone are kept when theirs is at most
                               keys_margin times the track's (the track, solved on
                               these images, fits their noise too)
                               (ia_track_interval_report.keys_kept); 0: never;
                               2: the residuals measured and reported, the track kept */
    ia_fix keys_margin;     /* 1.35 (chosen on make bench-track-slow's tune clips) */
} ia_track_interval_params;
/* Defaults for skeleton s.  S, the body's size: the longest path between two
 * ends of the tree in bone lengths (hand to hand or head to foot; about the
 * height of a person, whatever the rest pose's orientation). */
void ia_track_interval_default_params(const ia_skeleton *s, ia_track_interval_params *p);

typedef struct ia_track_interval_report {
    int rounds;             /* rounds run */
    ia_fix end_drift;       /* first round: largest node distance between the
                               accumulated last frame and the end keyframe (file units) */
    ia_fix last_change;     /* largest node movement in the last round */
    ia_fix rms;             /* mean brightness residual of the last round (gray levels) */
    int hidden;             /* (frame, node) rotations filled in by interpolation */
    int contacts;           /* (frame, foot) ground contacts enforced */
    int keys_kept;          /* 1: check_keys kept the keyframes alone */
    ia_fix rms_track, rms_keys; /* check_keys's mean residuals (gray levels) */
} ia_track_interval_report;

/* Bytes of work ia_track_interval needs for an interval of n frames. */
size_t ia_track_interval_work_bytes(const ia_skeleton *s, int width, int height, int n);

/* Track frames 0..n-1 (n >= 2) from key0 (frame 0's pose) and, unless
 * key1 is NULL or p->correct is 0, correct against key1 (frame n-1's pose)
 * and alternate re-tracking and correction (the paper's procedure: each
 * round re-measures every frame's increment from the corrected pose of the
 * frame before, accumulates them from key0 and corrects again).  Parts
 * hidden in a frame are interpolated (ia_pose_fill_hidden).  With
 * use_ground, feet (the lowest 12% of the body at either keyframe, at least
 * three rotating parts below the root) low and slow are held during
 * tracking, and after the last correction each contact run (a foot near
 * the lowest it comes in the interval, moving little across the viewing
 * ray) is held at one place (the keyframe's if it reaches one) and feet
 * below the plane are raised onto it, each frame solved for them with the
 * legs alone moving (every other node held where it is).
 * poses[0..n-1] receive the result (poses[0] = key0; with correction
 * poses[n-1] = key1).  Frames come through the callback, in order, once per
 * round (and once more for check_keys); errors from it are returned as
 * they are. */
ia_status ia_track_interval(const ia_skeleton *s, const ia_body_shape *b, const ia_camera *c,
                            ia_track_frames_fn frames, void *user, int n, const ia_pose *key0,
                            const ia_pose *key1, const ia_track_interval_params *p,
                            ia_pose *poses, void *work, size_t work_bytes,
                            ia_track_interval_report *rep);


/* ------------------------------------------------------------------------
 * Probabilities (grammar recognition)
 *
 * ia_prob: a non-negative number m * 2^e that never underflows: a scaled
 * domain with a 32-bit mantissa (m in [2^31, 2^32), or m = 0 for zero) and
 * a 32-bit exponent, so a product of 10,000 likelihoods of 1e-30 never
 * underflows.  Each operation rounds to nearest (2^-32 relative); a
 * likelihood's own rounding repeats once per factor, so 10,000 factors of
 * 0.3 are off by 1.6e-6 relative.  The float build keeps m a double in
 * [0.5, 1).  Exponents saturate at +-2^30.
 * ---------------------------------------------------------------------- */
#ifdef INVANIM_FLOAT
typedef struct ia_prob { double m; int32_t e; } ia_prob;
#else
typedef struct ia_prob { uint32_t m; int32_t e; } ia_prob;
#endif

ia_prob ia_prob_zero(void);
ia_prob ia_prob_one(void);
ia_prob ia_prob_from_ratio(uint32_t num, uint32_t den); /* den 0 gives 0 */
ia_prob ia_prob_from_fix(ia_fix x);          /* x <= 0 gives 0 */
ia_fix ia_prob_to_fix(ia_prob p);            /* saturating */
ia_prob ia_prob_mul(ia_prob a, ia_prob b);
ia_prob ia_prob_add(ia_prob a, ia_prob b);
ia_prob ia_prob_sub(ia_prob a, ia_prob b);   /* max(a - b, 0) */
ia_prob ia_prob_div(ia_prob a, ia_prob b);   /* b == 0 gives 0 */
ia_prob ia_prob_max(ia_prob a, ia_prob b);
int ia_prob_cmp(ia_prob a, ia_prob b);       /* -1, 0, 1 */
int ia_prob_is_zero(ia_prob a);
/* e^x for x in Q16.16 (any x: likelihoods from log-likelihoods); relative
 * error <= 1e-6. */
ia_prob ia_prob_exp(ia_fix x);
/* log2 p in Q16.16 (saturating; p = 0 gives -IA_FIX_MAX). */
ia_fix ia_prob_log2(ia_prob p);
/* A decimal number ("0.25", "1e-300", "3.5E+2") as an ia_prob: relative
 * error below 1e-9 for exponents up to 100, below 5e-9 up to 1e100000.
 * IA_ERR_FORMAT when the text is not one non-negative number;
 * IA_ERR_OVERFLOW when it is not 0 and outside 10^-IA_PROB_MAX_EXP10 ..
 * 10^IA_PROB_MAX_EXP10 (its leading digit's place, so 9.9e99999 is in). */
#define IA_PROB_MAX_EXP10 99999
ia_status ia_prob_parse(const char *s, size_t n, ia_prob *out);

/* Host-side conversions (tests, ports, CLI), never linked by the core.
 * ia_prob_split gives d in [0.5, 1) and *e2 with p = d * 2^*e2 (0 for 0),
 * for printing numbers past double's range. */
static inline double ia_prob_split(ia_prob p, long *e2)
{
#ifdef INVANIM_FLOAT
    *e2 = p.m == 0 ? 0 : (long)p.e;
    return p.m;
#else
    *e2 = p.m == 0 ? 0 : (long)p.e + 32;
    return (double)p.m / 4294967296.0;
#endif
}
static inline double ia_prob_to_double(ia_prob p) /* 0 below double's range */
{
    long e2;
    double d = ia_prob_split(p, &e2);
    if (d == 0 || e2 < -1070) return 0;
    if (e2 > 1023) return 1e308 * 10;
    while (e2 > 0) { long k = e2 > 60 ? 60 : e2; d *= (double)(1ULL << k); e2 -= k; }
    while (e2 < 0) { long k = -e2 > 60 ? 60 : -e2; d /= (double)(1ULL << k); e2 += k; }
    return d;
}
static inline ia_prob ia_prob_from_double(double d) /* d <= 0 (or NaN) gives 0 */
{
    ia_prob p;
    int32_t e = 0;
    if (!(d > 0)) { p.m = 0; p.e = 0; return p; }
    if (d > 1e300) d = 1e300;
    while (d >= 1.0) { d *= 0.5; e++; }
    while (d < 0.5) { d *= 2.0; e--; }
#ifdef INVANIM_FLOAT
    p.m = d; p.e = e;
#else
    {
        double s = d * 4294967296.0 + 0.5;
        if (s >= 4294967296.0) { s = 2147483648.0; e++; }
        p.m = (uint32_t)s; p.e = e - 32;
    }
#endif
    return p;
}

/* ------------------------------------------------------------------------
 * Probabilistic context-free grammars (the paper's chapter 4.2)
 *
 * Text in NLTK's PCFG syntax, so grammars move between invanim and NLTK:
 *   # usucha
 *   S -> 'h' 'k' [1.0] | A 'k' [0.0]
 *   A -> 'h' 'r' [1.0]
 *   E -> [0.3] | 'x' E [0.7]          (an empty alternative: epsilon)
 * Terminals in single or double quotes, nonterminals bare words, `|`
 * alternatives each with its probability in brackets, `#` comments, a
 * trailing backslash continues a line; the first left-hand side is the
 * start symbol; a left-hand side may have rules on several lines.
 *
 * Loading validates (each error names the line): the probabilities of a
 * left-hand side must sum to 1 within 1e-3; every nonterminal used must be
 * defined, reachable from the start symbol and productive; the grammar must
 * be proper (the expected number of children of each nonterminal, a
 * matrix, has spectral radius below 1, so no mass leaks to infinite
 * derivations); every capacity below holds (IA_ERR_CAPACITY).
 *
 * Empty rules are compiled away exactly: each nonterminal's null
 * probability is solved for, and each rule gets one variant per way its
 * nullable symbols can be empty (renormalised, so the compiled grammar is
 * a proper PCFG of the non-empty strings); trees still print the empty
 * constituents.  The left-corner and unit closures R_L = (I - P_L)^-1 and
 * R_U = (I - P_U)^-1 (Stolcke 1995) are computed at load time by an
 * elimination that only adds, multiplies and divides non-negative numbers.
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_PCFG_MAX_SYMBOLS
#define INVANIM_PCFG_MAX_SYMBOLS 64   /* terminals + nonterminals */
#endif
#ifndef INVANIM_PCFG_MAX_RULES
#define INVANIM_PCFG_MAX_RULES 160     /* compiled rules (empty-rule variants included) */
#endif
#ifndef INVANIM_PCFG_MAX_RHS
#define INVANIM_PCFG_MAX_RHS 1024      /* right-hand-side symbols over all rules */
#endif
#ifndef INVANIM_PCFG_MAX_CLOSURE
#define INVANIM_PCFG_MAX_CLOSURE 512  /* non-zero entries of R_L plus R_U */
#endif
#ifndef INVANIM_PCFG_NAME_BYTES
#define INVANIM_PCFG_NAME_BYTES 1024   /* symbol names, NUL-terminated */
#endif

/* Internal tables; public so a grammar is a plain struct the caller owns
 * (a global, or a const image a firmware build embeds). */
typedef struct ia_pcfg_rule {
    uint16_t lhs;       /* symbol */
    uint16_t rhs;       /* index of the first right-hand-side symbol */
    uint16_t len;       /* right-hand-side length */
    uint16_t src;       /* compiled rules: the source rule; source rules: its line */
    uint32_t drop;      /* compiled rules: source positions that are empty (bit i) */
    ia_prob p;          /* probability (compiled: renormalised) */
    ia_prob v;          /* compiled: the best single derivation's weight (Viterbi) */
} ia_pcfg_rule;
typedef struct ia_pcfg_closure {
    uint16_t row, col;  /* R_L: R_L(row, col); R_U: R_U(col, row), stored by the
                           completed symbol `row` */
    uint16_t first;     /* R_U: the first unit rule of the best chain from col
                           down to row (0xFFFF: col == row) */
    uint16_t kind;      /* 0 left corner, 1 unit */
    ia_prob p;          /* R_L or R_U entry */
    ia_prob v;          /* R_U: the best chain's Viterbi weight */
} ia_pcfg_closure;
typedef struct ia_pcfg {
    int nsym, nterm;                /* symbols; terminals among them */
    int start;                      /* start symbol */
    int nsrc, nrule, nrhs, nclosure;
    uint16_t name[INVANIM_PCFG_MAX_SYMBOLS];      /* offset in names */
    uint8_t is_term[INVANIM_PCFG_MAX_SYMBOLS];
    int16_t null_rule[INVANIM_PCFG_MAX_SYMBOLS];  /* best empty derivation's source rule, or -1 */
    uint16_t rules_of[INVANIM_PCFG_MAX_SYMBOLS + 1]; /* compiled rules of each lhs: a range */
    uint16_t lc_lo[INVANIM_PCFG_MAX_SYMBOLS];     /* R_L row X: closure[lc_lo[X] .. lc_hi[X]) */
    uint16_t lc_hi[INVANIM_PCFG_MAX_SYMBOLS];
    uint16_t unit_lo[INVANIM_PCFG_MAX_SYMBOLS];   /* R_U column Y (row Y of its transpose) */
    uint16_t unit_hi[INVANIM_PCFG_MAX_SYMBOLS];
    ia_prob null_p[INVANIM_PCFG_MAX_SYMBOLS];     /* P(X =>* empty) */
    ia_prob null_v[INVANIM_PCFG_MAX_SYMBOLS];     /* its best derivation */
    ia_prob empty;                  /* probability of the empty sentence */
    ia_pcfg_rule src[INVANIM_PCFG_MAX_RULES];     /* as written */
    ia_pcfg_rule rule[INVANIM_PCFG_MAX_RULES];    /* compiled; rule 0 is start' -> S */
    uint16_t rhs[INVANIM_PCFG_MAX_RHS];
    ia_pcfg_closure closure[INVANIM_PCFG_MAX_CLOSURE];
    char names[INVANIM_PCFG_NAME_BYTES];
    int name_bytes;
} ia_pcfg;

typedef struct ia_pcfg_error {
    int line;           /* 1-based; 0 when the problem is the grammar as a whole */
    char msg[112];
    /* Set also on success: a nonterminal no rule reaches from the start
     * symbol (NLTK reads such a grammar; its rules are ignored). */
    int warn_line;      /* 0: no warning */
    char warn[112];
} ia_pcfg_error;

ia_status ia_pcfg_parse(const char *text, size_t len, ia_pcfg *g, ia_pcfg_error *err);
/* The terminal named name (length n), or -1. */
int ia_pcfg_terminal(const ia_pcfg *g, const char *name, size_t n);
const char *ia_pcfg_symbol_name(const ia_pcfg *g, int sym);

/* ------------------------------------------------------------------------
 * Earley-Stolcke parsing over lattices, online
 *
 * One parser per grammar (interpretation).  Input comes segment by
 * segment; each segment carries candidate terminals with likelihoods, and
 * scanning multiplies them in (Stolcke's lattice extension), so every
 * number below sums (or, for Viterbi, maximises) over every candidate
 * sequence weighted by its likelihoods.  A plain string is a lattice with
 * one candidate of likelihood 1 per segment.
 *
 * After each segment: prefix (the probability that a sentence begins with
 * the input), inside (the probability of the input as a whole sentence,
 * summed over every parse) and viterbi (the best single parse).  The chart
 * lives in the caller's work area: items from its start, one index per
 * segment from its end; a segment that does not fit returns
 * IA_ERR_CAPACITY and leaves the parser as it was before the call.
 * ---------------------------------------------------------------------- */
typedef struct ia_cand {
    const char *sym;    /* terminal name (NUL-terminated) */
    ia_prob like;       /* its likelihood */
} ia_cand;

typedef struct ia_earley_item {
    uint16_t rule, dot;
    uint32_t origin;    /* segment index where the rule started */
    ia_prob alpha;      /* forward probability */
    ia_prob gamma;      /* inner probability */
    ia_prob vit;        /* Viterbi inner probability */
    uint32_t bp_prev;   /* Viterbi: the item before the dot moved (or none) */
    uint32_t bp_child;  /* Viterbi: the completed child, or none (scanned) */
} ia_earley_item;

typedef struct ia_earley {
    const ia_pcfg *g;
    ia_earley_item *item;
    uint32_t *set_end;  /* set_end[-k]: one past segment k's last item (grows down) */
    size_t cap_bytes;
    uint32_t nitem;
    int k;              /* segments consumed */
    ia_prob prefix, inside, viterbi;
    uint32_t best;      /* the item holding the Viterbi parse of the whole input */
    size_t peak_bytes;  /* most chart bytes used (within a step too) */
    int compact;        /* ia_earley_init_online: the chart keeps only what later
                           segments need (no Viterbi tree); its sets are then
                           (segment, end) pairs, only the non-empty ones */
    uint32_t nsets;     /* compact: the pairs stored */
} ia_earley;

/* Bytes of chart for n segments with m items per segment on average. */
#define IA_EARLEY_BYTES(n, m) ((size_t)((n) + 1) * (sizeof(uint32_t) + \
                                (size_t)(m) * sizeof(ia_earley_item)))
/* Start a sentence (also a reset).  IA_ERR_NOMEM when the work area
 * cannot hold the first segment's predictions. */
ia_status ia_earley_init(ia_earley *p, const ia_pcfg *g, void *work, size_t bytes);
/* The same for online use over long streams: after each segment the
 * chart keeps only the items later segments can use (those waiting for a
 * nonterminal, and the newest set's), so it grows with the nesting of the
 * sentence, not with its length, and the Viterbi probability is still
 * computed but ia_earley_tree has no tree to print (returns 0).  Write
 * repetition left-recursively (S -> S 'a'): a right-recursive rule
 * (S -> 'a' S) makes each segment's completion walk back over every
 * earlier one, so its time grows with the square of the input. */
ia_status ia_earley_init_online(ia_earley *p, const ia_pcfg *g, void *work, size_t bytes);
/* One segment: n candidates (a terminal not in the grammar matches
 * nothing; repeated names add up).  IA_ERR_CAPACITY when the chart is
 * full (the parser is left unchanged). */
ia_status ia_earley_step(ia_earley *p, const ia_cand *cand, int n);
/* Chart bytes in use. */
size_t ia_earley_chart_bytes(const ia_earley *p);
/* The Viterbi tree of the whole input in NLTK's bracket form, e.g.
 * "(S (A h r) k)", into buf (snprintf-like: returns the bytes wanted, the
 * text NUL-terminated when it fits); 0 when the input has no parse. */
size_t ia_earley_tree(const ia_earley *p, char *buf, size_t cap);

/* Posteriors over interpretations from their probabilities (prefix or
 * inside) and priors (NULL: uniform): post[i] = prior[i] like[i] / sum.
 * All zero when every one is zero. */
void ia_posteriors(const ia_prob *like, const ia_prob *prior, int n, ia_prob *post);

/* ------------------------------------------------------------------------
 * Alarms: the rule that raises an output when an interpretation wins
 *
 * An interpretation's alarm fires (callback with on = 1) when its posterior
 * reaches on_threshold and it is armed; it then stays raised until the
 * posterior falls below off_threshold (callback with on = 0: hysteresis),
 * and cannot fire again until refractory time units have passed since it
 * fired.  Time is the caller's (segments, frames or milliseconds).
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_MAX_INTERPRETATIONS
#define INVANIM_MAX_INTERPRETATIONS 32
#endif
typedef void (*ia_alarm_fn)(void *user, int interpretation, int on, int64_t time);
typedef struct ia_alarm_params {
    ia_prob on_threshold;   /* default 0.9 */
    ia_prob off_threshold;  /* default 0.5 */
    int64_t refractory;     /* default 0 */
} ia_alarm_params;
typedef struct ia_alarm {
    ia_alarm_params p;
    ia_alarm_fn fn;
    void *user;
    int n;
    uint8_t raised[INVANIM_MAX_INTERPRETATIONS];
    uint8_t fired_once[INVANIM_MAX_INTERPRETATIONS];
    int64_t fired_at[INVANIM_MAX_INTERPRETATIONS];
    int fires;              /* times fired so far */
} ia_alarm;
void ia_alarm_default_params(ia_alarm_params *p);
/* IA_ERR_ARG for n outside 1..INVANIM_MAX_INTERPRETATIONS or thresholds
 * with off > on. */
ia_status ia_alarm_init(ia_alarm *a, const ia_alarm_params *p, int n, ia_alarm_fn fn,
                        void *user);
/* Feed the posteriors at a time (non-decreasing). */
void ia_alarm_update(ia_alarm *a, int64_t time, const ia_prob *posterior);


/* ------------------------------------------------------------------------
 * Motion primitives (issue 5, item 6): pose features that do not depend on
 * where the actor stands or faces, segmentation at acceleration extrema,
 * and a model of each primitive action whose likelihood of a segment feeds
 * the lattice parser above.
 *
 * Features of a frame (ia_prim_features), from its forward kinematics:
 * the pelvis is the first node (file order) with two or more children that
 * are joints (Bandai Namco: Hips, below a fixed joint_Root; CMU: the root);
 * its heading is the twist about world +Y of its world rotation R,
 * yaw = atan2(R02 - R20, R00 + R22), which turning the whole body by phi
 * about +Y shifts by exactly phi (undefined only for a pelvis turned half
 * a turn about a horizontal axis from its rest orientation; 0 then).  Then, for every joint below the pelvis
 * (End Sites left out), in node order, its position relative to the pelvis
 * rotated by -yaw about +Y and divided by the body's size S (the longest
 * path between two ends of the rest skeleton, about a person's height or
 * arm span): three values each, invariant to where the actor stands and
 * faces.  After them IA_PRIM_MOTION_DIMS values of the pelvis's own motion
 * since the frame before, also in the heading frame: forward-x, up and
 * forward-z speed in S per second, and the yaw rate in radians per second
 * (all 0 in the first frame of a stream).
 *
 * Segmentation (ia_prim_segment): the pose part of the features is
 * smoothed by a binomial kernel of radius `smooth` frames and
 * differentiated twice (one combined kernel, ends replicated), giving the
 * acceleration norm A(t) in S per second^2 over all joints.  A cut (the
 * first frame of a new segment) is put at every t that is a local maximum
 * of A over t +- min_frames (earlier frame wins a tie), at least min_frames
 * from either end, with A(t) >= min_accel; segments are therefore longer
 * than min_frames.  A maximum of A is where the body reverses or starts
 * and stops a movement (a hand's reversal puts the deceleration and the
 * return's acceleration, one vector, on one peak).  Online
 * (ia_prim_segmenter), a cut at t is final once frame
 * t + min_frames + smooth + 1 is in.
 *
 * A primitive model (ia_prim_model) is one or more templates per symbol,
 * each the feature trajectory of its example segments resampled to
 * `samples` frames (linear interpolation, first and last frames kept) with
 * a mean and a spread per value, plus the mean and spread of ln(duration in
 * seconds).  A segment's log-likelihood under a template is a tempered
 * diagonal Gaussian,
 *     ll = -temper / N * (sum_i (z_i^2 / 2 + ln sd_i) + D (z_d^2 / 2 + ln sd_d))
 * z_i = (x_i - mean_i) / sd_i over the N' = samples * D resampled values,
 * z_d the duration's, N = (samples + 1) D (the duration weighs as much as
 * one resampled frame); the constant -ln(2 pi) / 2 is left out (it cancels
 * in posteriors).  |z| is clamped to 128 and ll saturates at -30000, so a
 * far template is merely very unlikely.  temper is the number of
 * independent measurements a segment is taken to be worth (the D values of
 * a frame are strongly correlated, so the untempered product would be
 * overconfident by about that factor).  A symbol with several templates
 * (clusters of its examples) is their mixture, each weighted by its share
 * of the symbol's examples.  In a lattice (ia_prim_candidates) every
 * symbol's likelihood also gets e^(outlier) times the best symbol's: a
 * segment is, with that small probability, an outlier (a join between
 * actions, a movement no example showed) that any symbol may have made, so
 * one odd segment costs an interpretation at most -outlier in log
 * likelihood instead of vetoing it (default -10).
 *
 * The model file (ia_prim_parse / ia_prim_write), text, version 1:
 *     invanim-primitives 1
 *     # comments start with '#' (whole lines)
 *     body NODES SIGNATURE DIM     skeleton nodes, signature (8 hex digits,
 *                                  FNV-1a of the node names and parents),
 *                                  feature values per frame
 *     samples M                    2..INVANIM_PRIM_SAMPLES
 *     segment SMOOTH MIN_FRAMES MIN_ACCEL
 *     temper T                     (0, 1024]
 *     outlier L                    [-1000, 0]: ln of the outlier share below
 *     template SYMBOL EXAMPLES DUR_MEAN DUR_SD
 *     mean K V1 ... VDIM           K = 0..M-1, in order
 *     sd K V1 ... VDIM             likewise, after the M mean lines
 *     end
 * one `template` ... `end` block per template.  A SYMBOL is 1 to
 * INVANIM_PRIM_MAX_NAME - 1 characters of letters, digits and `_-.+`.
 * Spreads must be >= 1/256 (so 1/sd fits the fixed build); numbers are
 * decimal.  Errors name the line.
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_PRIM_MAX
#define INVANIM_PRIM_MAX 64          /* templates in a model (about 9 KB each) */
#endif
#ifndef INVANIM_PRIM_MAX_DIM
#define INVANIM_PRIM_MAX_DIM 96      /* feature values per frame (3 per joint + 4) */
#endif
#ifndef INVANIM_PRIM_SAMPLES
#define INVANIM_PRIM_SAMPLES 8       /* most resampled frames per template */
#endif
#ifndef INVANIM_PRIM_MAX_NAME
#define INVANIM_PRIM_MAX_NAME 32     /* symbol name bytes, NUL included */
#endif
#define IA_PRIM_MOTION_DIMS 4
#define IA_PRIM_FILE_VERSION 1

/* What the features of a skeleton are: built once per skeleton. */
typedef struct ia_prim_body {
    int pelvis;                       /* node giving position and heading */
    int nnodes;                       /* joints below the pelvis used */
    int16_t node[INVANIM_MAX_JOINTS];
    int dim;                          /* 3 nnodes + IA_PRIM_MOTION_DIMS */
    int pose_dim;                     /* 3 nnodes: the part segmentation uses */
    int njoints;
    uint32_t signature;               /* FNV-1a of node names and parents */
    ia_fix size;                      /* S, file units */
    ia_fix fps;                       /* frames per second (from Frame Time; 30 if 0) */
} ia_prim_body;
/* IA_ERR_ARG for a NULL or empty skeleton, IA_ERR_CAPACITY when the
 * features would pass INVANIM_PRIM_MAX_DIM. */
ia_status ia_prim_body_init(ia_prim_body *b, const ia_skeleton *s);

/* The previous frame, for the motion features. */
typedef struct ia_prim_stream {
    int frames;
    ia_vec3 prev_pos;
    ia_fix prev_yaw;
} ia_prim_stream;
void ia_prim_stream_reset(ia_prim_stream *st);
/* One frame's b->dim features from its world transforms (ia_fk); st may be
 * NULL (motion features 0).  Returns the heading (radians, [-pi, pi]). */
ia_fix ia_prim_features(const ia_prim_body *b, const ia_xform *world, ia_prim_stream *st,
                        ia_fix *out);

typedef struct ia_prim_seg_params {
    int smooth;         /* binomial smoothing radius, frames, 0..8 (3) */
    int min_frames;     /* a cut is the largest maximum within this many frames (10) */
    ia_fix min_accel;   /* smaller maxima are no cut, S per second^2 (2) */
} ia_prim_seg_params;
void ia_prim_seg_default_params(ia_prim_seg_params *p);
/* The acceleration norm A(t) of n frames of features (n * b->dim, row per
 * frame) into accel[0..n-1]. */
ia_status ia_prim_accel(const ia_prim_body *b, const ia_fix *feat, int n,
                        const ia_prim_seg_params *p, ia_fix *accel);
/* Cuts of n frames (ascending frame indices, each the first frame of a
 * segment; segments [0, c0), [c0, c1), ..., [c_last, n)).  accel (n
 * entries) is the work area and receives A(t).  *ncuts gets the count;
 * IA_ERR_CAPACITY when more than max_cuts were found (the first max_cuts
 * are kept). */
ia_status ia_prim_segment(const ia_prim_body *b, const ia_fix *feat, int n,
                          const ia_prim_seg_params *p, ia_fix *accel, int *cuts, int max_cuts,
                          int *ncuts);
/* The same cuts online, frame by frame, in static memory: push each
 * frame's features (b->dim values; the pose part is kept) as it comes;
 * push returns 1 with *cut set when a cut became final (frame
 * *cut + min_frames + smooth + 1 has just come in), else 0.  When the
 * stream ends, finish returns the cuts still pending (near the end, where
 * the batch replicates the last frame; at most max_cuts written).  The cuts
 * are exactly ia_prim_segment's.  min_frames at most
 * INVANIM_PRIM_MAX_WINDOW (IA_ERR_CAPACITY); b must outlive s. */
#ifndef INVANIM_PRIM_MAX_WINDOW
#define INVANIM_PRIM_MAX_WINDOW 32
#endif
typedef struct ia_prim_segmenter {
    const ia_prim_body *b;
    ia_prim_seg_params p;
    int64_t frames, naccel, next;
    int32_t kernel[2 * 8 + 3];
    ia_fix fps2;
    ia_fix feat[(2 * 8 + 3) * INVANIM_PRIM_MAX_DIM];     /* ring of frames */
    ia_fix accel[2 * INVANIM_PRIM_MAX_WINDOW + 1];      /* ring of A(t) */
} ia_prim_segmenter;
ia_status ia_prim_segmenter_init(ia_prim_segmenter *s, const ia_prim_body *b,
                                 const ia_prim_seg_params *p);
int ia_prim_segmenter_push(ia_prim_segmenter *s, const ia_fix *feat, int *cut);
int ia_prim_segmenter_finish(ia_prim_segmenter *s, int *cuts, int max_cuts);
/* Frames [start, end) of n-frame features resampled to m frames
 * (m * dim values into out). */
ia_status ia_prim_resample(const ia_fix *feat, int dim, int start, int end, int m, ia_fix *out);

typedef struct ia_prim_template {
    char sym[INVANIM_PRIM_MAX_NAME];
    int symbol;                       /* index in the model's symbol list */
    int examples;                     /* segments it was learned from */
    ia_fix dur_mean, dur_sd;          /* ln(duration in seconds) */
    ia_fix norm;                      /* derived: the ln sd part of ll */
    ia_fix mean[INVANIM_PRIM_SAMPLES * INVANIM_PRIM_MAX_DIM]; /* [k * dim + i] */
    ia_fix sd[INVANIM_PRIM_SAMPLES * INVANIM_PRIM_MAX_DIM];
    ia_fix inv_sd[INVANIM_PRIM_SAMPLES * INVANIM_PRIM_MAX_DIM]; /* derived */
} ia_prim_template;
typedef struct ia_prim_model {
    int njoints, dim, samples;
    uint32_t signature;
    ia_prim_seg_params seg;
    ia_fix temper;
    ia_fix outlier;                   /* ln of the outlier share (<= 0) */
    int ntemplates, nsym;
    int sym_first[INVANIM_PRIM_MAX];  /* each symbol's first template */
    ia_prim_template t[INVANIM_PRIM_MAX];
} ia_prim_model;
#define IA_PRIM_MIN_SD IA_FIX(1.0 / 256.0)

/* An empty model for body b (samples 2..INVANIM_PRIM_SAMPLES; seg NULL:
 * defaults; temper > 0; outlier -10, set m->outlier to change it). */
ia_status ia_prim_model_init(ia_prim_model *m, const ia_prim_body *b, int samples,
                             const ia_prim_seg_params *seg, ia_fix temper);
/* Learn a template for symbol sym from k >= 1 examples: ex holds k rows of
 * m->samples * m->dim resampled features (ia_prim_resample), dur their
 * durations in seconds.  Spread: sqrt(variance + floor^2) (floor >=
 * IA_PRIM_MIN_SD, for values and ln duration alike), so one example gives
 * spread floor.  IA_ERR_CAPACITY when the model is full, IA_ERR_ARG for a
 * bad name or k outside 1..16384. */
ia_status ia_prim_learn(ia_prim_model *m, const char *sym, const ia_fix *ex, const ia_fix *dur,
                        int k, ia_fix floor);
/* IA_OK when the model was learned on b's skeleton (same nodes,
 * signature and feature count), else IA_ERR_FORMAT. */
ia_status ia_prim_model_check(const ia_prim_model *m, const ia_prim_body *b);
/* Log-likelihood of frames [start, end) of feat (rows of m->dim) under
 * every template (ll[0..ntemplates-1]) and every symbol (sym_ll[0..nsym-1],
 * either may be NULL).  fps: frames per second (b->fps).  Stack: the
 * resampled segment, 4 INVANIM_PRIM_SAMPLES INVANIM_PRIM_MAX_DIM bytes
 * (3 KB at the defaults), and 4 INVANIM_PRIM_MAX. */
ia_status ia_prim_loglik(const ia_prim_model *m, const ia_fix *feat, int start, int end,
                         ia_fix fps, ia_fix *ll, ia_fix *sym_ll);
/* The symbol list, for lattices: name of symbol i. */
const char *ia_prim_symbol(const ia_prim_model *m, int i);
/* Every symbol as a lattice candidate, likelihood e^(sym_ll) +
 * e^(max sym_ll + outlier) (ia_prob_exp, ia_prob_add): out gets m->nsym
 * entries, their names pointing into m. */
ia_status ia_prim_candidates(const ia_prim_model *m, const ia_fix *feat, int start, int end,
                             ia_fix fps, ia_cand *out);

typedef struct ia_prim_error {
    int line;           /* 1-based; 0 for the model as a whole */
    char msg[96];
} ia_prim_error;
/* Read a model file.  On error m is unspecified and err names the line. */
ia_status ia_prim_parse(const char *text, size_t len, ia_prim_model *m, ia_prim_error *err);
/* Write it (snprintf-like: the bytes wanted; NUL-terminated when it fits).
 * Numbers have 6 decimals, which read back to the same Q16.16 values. */
size_t ia_prim_write(const ia_prim_model *m, char *buf, size_t cap);

/* ------------------------------------------------------------------------
 * The eigenplane (the paper's chapter 4.1): KL expansion of pose vectors
 *
 * A pose vector does not depend on where the actor stands or which way
 * they face: the root position is dropped; the pelvis (the first node from
 * the root with two or more children) contributes its world rotation with
 * the heading (the rotation about world +Y that turns its local +Z axis,
 * projected on the ground, to world +Z) removed; every other joint below
 * it its rotation relative to its parent.  Each rotation is a rotation
 * vector (axis times angle in radians, the logarithm map): 3 continuous
 * numbers, no Euler wrap-around (the map jumps only at 180 degrees, which
 * no joint reaches relative to its parent in human motion, nor the pelvis
 * once its heading is gone).  Joints above the pelvis (a fixed scene root)
 * are left out.
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_KL_MAX_DIM
#define INVANIM_KL_MAX_DIM INVANIM_MAX_DOF
#endif
#ifndef INVANIM_KL_MAX_AXES
#define INVANIM_KL_MAX_AXES 12
#endif

typedef struct ia_posevec_layout {
    int pelvis;                     /* node whose heading is removed */
    int njoints;                    /* joints in the vector (pelvis first) */
    int dim;                        /* 3 * njoints */
    int16_t joint[INVANIM_MAX_JOINTS];
    /* Optional reference rotations (has_ref): each joint's rotation is
     * taken relative to its reference, ref^T R, before the logarithm, so a
     * joint whose usual rotation is near 180 degrees (a leg bone pointing
     * down from a hip frame pointing up) stays far from the map's jump;
     * invanim learn uses each joint's mean rotation over the training
     * frames. */
    int has_ref;
    ia_rot3 ref[INVANIM_MAX_JOINTS];
} ia_posevec_layout;
/* Every rotating joint from the pelvis down; when 3 per joint would pass
 * max_dim (at most INVANIM_KL_MAX_DIM), the joints nearest the ends of the
 * tree (fingers, toes) are left out first.  IA_ERR_ARG when max_dim < 3. */
ia_status ia_posevec_layout_default(const ia_skeleton *s, int max_dim, ia_posevec_layout *l);
/* The pose vector of p (l->dim values). */
void ia_posevec(const ia_skeleton *s, const ia_posevec_layout *l, const ia_pose *p, ia_fix *v);
/* The body's size in a pose (world: ia_fk's): the longest path between
 * two ends of the pelvis's subtree in bone lengths (hand to hand or head
 * to foot, about a person's height), file units.  Measured in the pose,
 * not from the OFFSETs, since position channels may replace those (the
 * Bandai Namco files carry the start position in the pelvis's). */
ia_fix ia_posevec_size(const ia_skeleton *s, const ia_posevec_layout *l, const ia_xform *world);
/* The position encoding of a pose vector: each layout joint but the
 * pelvis, its world position (world: ia_fk's) relative to the pelvis's,
 * turned by -heading about +Y (heading as ia_posevec_rotations gives it)
 * and divided by size (ia_posevec_size): 3 (l->njoints - 1) values,
 * invariant to where the actor stands and faces.  Where the rotations say
 * how each joint turns, this says where the hands and feet are, which
 * performance styles change less (see the eigenplane section). */
void ia_posevec_positions(const ia_posevec_layout *l, const ia_xform *world, ia_fix heading, ia_fix size, ia_fix *v);
/* The rotations the vector encodes, before the references and the
 * logarithm (rot: l->njoints; the pelvis's without its heading), and the
 * pelvis's heading in radians, (-pi, pi] (may be NULL). */
void ia_posevec_rotations(const ia_skeleton *s, const ia_posevec_layout *l, const ia_pose *p, ia_rot3 *rot,
                          ia_fix *heading);

/* The KL expansion: mean, the k strongest axes (unit vectors), their
 * variances, and the total variance of the training vectors. */
typedef struct ia_kl {
    int dim, k;
    ia_fix mean[INVANIM_KL_MAX_DIM];
    ia_fix axis[INVANIM_KL_MAX_AXES][INVANIM_KL_MAX_DIM];
    ia_fix var[INVANIM_KL_MAX_AXES];
    ia_fix total_var;
} ia_kl;
/* Work bytes ia_kl_train needs for dim. */
#define IA_KL_WORK_BYTES(dim) ((size_t)(dim) * (size_t)(dim) * (2 * sizeof(ia_fix) + sizeof(int64_t)) + \
                               (size_t)(dim) * (sizeof(ia_fix) + sizeof(int64_t)))
/* Train on n vectors of dim values (x: n rows): two passes (mean, then
 * centred products summed exactly in 64 bits), the covariance scaled to
 * the solver's best range, Jacobi eigen decomposition (ia_sym_eigen).
 * Axes are signed so their largest component is positive.  Needs
 * n >= 2, 1 <= k <= min(dim, INVANIM_KL_MAX_AXES); |x| < 2^14. */
ia_status ia_kl_train(const ia_fix *x, int n, int dim, int k, ia_kl *kl, void *work, size_t bytes);
/* y[0..k-1]: the projection of x on the first k axes (k <= kl->k). */
void ia_kl_project(const ia_kl *kl, const ia_fix *x, int k, ia_fix *y);

/* ------------------------------------------------------------------------
 * Trajectories (eigenplane curves or plain 2-D strokes)
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_TRAJ_POINTS
#define INVANIM_TRAJ_POINTS 64
#endif
#ifndef INVANIM_TRAJ_MAX_DIM
#define INVANIM_TRAJ_MAX_DIM 8
#endif
typedef struct ia_traj {
    int n, dim;
    ia_fix p[INVANIM_TRAJ_POINTS][INVANIM_TRAJ_MAX_DIM];
} ia_traj;
/* Resample a polyline of n points (pts: n rows of dim values) to m points
 * equally spaced along its arc length (first and last kept).  A polyline
 * of zero length gives m copies of its first point.  IA_ERR_ARG for n < 1,
 * m outside 2..INVANIM_TRAJ_POINTS or dim outside 1..INVANIM_TRAJ_MAX_DIM. */
ia_status ia_traj_resample(const ia_fix *pts, int n, int dim, int m, ia_traj *out);
/* Centroid to the origin, then scaled so the RMS distance from it is 1
 * (a single point stays at the origin).  Returns the scale removed. */
ia_fix ia_traj_normalize(ia_traj *t);
/* Mean Euclidean distance between corresponding points (same n and dim). */
ia_fix ia_traj_dist(const ia_traj *a, const ia_traj *b);
/* Dynamic time warping: the least mean point distance over monotone
 * alignments within a Sakoe-Chiba band (|i - j| <= band; band < 0: no
 * band), each step (1,0), (0,1) or (1,1), divided by the path length. */
ia_fix ia_traj_dtw(const ia_traj *a, const ia_traj *b, int band);


/* ------------------------------------------------------------------------
 * Trajectory recognition, the character-recognition approach
 *
 * A trajectory (an eigenplane curve, or any k-D one, or a 2-D stroke) is
 * resampled to `points` points equally spaced along its arc length,
 * centred on its centroid, and scaled per axis by sqrt(extent_axis *
 * extent_max) (halfway between keeping the aspect and squaring it; an axis
 * narrower than 1/64 of the widest is scaled as if it were that wide).
 * Each point gets its unit direction (forward difference, the last one
 * repeated).  Two trajectories are matched elastically (dynamic
 * programming, the symmetric pattern: a diagonal step counts its point
 * twice, so every path weighs N + M points) within a band around the
 * diagonal, the local cost |p - q|^2 + w |dp - dq|^2, the total divided by
 * N + M.  A class scores its best template; the best class wins unless its
 * score passes the rejection threshold (then `none`).  Measured on the $1
 * unistroke logs: 32 points, band 4, w = 0.05.
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_REC_MAX_CLASSES
#define INVANIM_REC_MAX_CLASSES 24
#endif
#ifndef INVANIM_REC_MAX_TEMPLATES
#define INVANIM_REC_MAX_TEMPLATES 96
#endif
#ifndef INVANIM_REC_MAX_VALUES
#define INVANIM_REC_MAX_VALUES 49152    /* template numbers over all templates (96 of 32 points x 8 dims x 2) */
#endif
#ifndef INVANIM_REC_MAX_POSE_JOINTS
#define INVANIM_REC_MAX_POSE_JOINTS 32  /* joints of a pose model's vector */
#endif
#define IA_REC_LABEL 32

enum { IA_REC_ROTATIONS = 0, IA_REC_POSITIONS = 1 }; /* ia_rec_model.encoding */

typedef enum ia_rec_kind {
    IA_REC_STROKES = 0,     /* input: 2-D points (or any dims) used as they are */
    IA_REC_POSES = 1,       /* input: poses -> pose vectors -> the first k KL axes */
    IA_REC_FLOW = 2         /* input: video -> flow descriptors (ia_watch) -> the
                               first k KL axes */
} ia_rec_kind;

/* How video becomes motion descriptors (ia_watch, below), kept in a flow
 * model so watching uses what learning used.  Sizes are fractions of the
 * region of interest's height, so a model holds at another resolution. */
#define IA_WATCH_MAX_SMOOTH 15

typedef struct ia_flow_params {
    int grid_x, grid_y;     /* LK points across and down the region (10 x 8) */
    int cells_x, cells_y;   /* descriptor cells (3 x 3): 2 values each */
    int win;                /* LK window (9) */
    int levels;             /* pyramid levels (3) */
    ia_fix on;              /* motion energy (mean point speed over the region's
                               height, per frame) that starts an action (0.004) */
    ia_fix off;             /* energy below which a frame is quiet (0.002) */
    int hold;               /* quiet frames that end an action (2): the latency */
    int min_frames;         /* shortest action (6 frames) */
    int max_rest;           /* quiet frames after which motion that matched
                               nothing is dropped (15) */
    ia_fix magnitude;       /* > 0: after the k KL axes (the shape, which
                               ia_rec_prepare centres and scales), the same k
                               coordinates again as channels matched as they
                               are, times magnitude, so a small movement does
                               not pass for a large one of the same shape
                               (dim = 2 k); 0: the axes alone (dim = k) */
    int roi[4];             /* the region learned on (x, y, w, h; w = 0: the
                               whole frame): a default for callers, which
                               ia_watch_init does not read */
    int box;                /* 0: the cells divide the region of interest;
                               1: they divide the action's motion box (where
                               its points moved, found when it ends), and the
                               flow is measured in the box's height, so the
                               descriptor follows the person: where they stand
                               and how large they are in the frame (see
                               "Watching video" below) */
    int smooth;             /* box mode: the path averaged over 2 smooth + 1
                               frames before it is recognised (0: not; at most
                               IA_WATCH_MAX_SMOOTH), so a wave's oscillation
                               does not alias between a trajectory's points */
    int lean;               /* 0: the fast path (two pyramids with
                               derivatives); IA_WATCH_LEAN or
                               IA_WATCH_LEAN_KEEP: plain 8-bit levels and
                               ia_lk_track_u8, same results, a fraction of
                               the memory (see "Lean sparse LK" at the end;
                               0 also takes INVANIM_WATCH_LEAN).  Not kept
                               in models. */
    int roi_frame[2];       /* the frame size (W, H) roi was given in (0:
                               unknown; a model keeps it on its roi line), so
                               a caller can tell a region learned on other
                               frames; ia_watch_init does not read it */
} ia_flow_params;
void ia_flow_default_params(ia_flow_params *p);

typedef struct ia_match_params {
    int points;             /* resampled points (default 32) */
    int band;               /* |i - j| <= band on the diagonal (default 4; < 0: none) */
    ia_fix dir_weight;      /* w (default 0.05) */
    int shape;              /* the leading dims that are the shape (arc length,
                               centring, scaling and directions come from them;
                               the others, channels such as the heading turned,
                               are resampled at the same places and matched as
                               they are); 0 (default): every dim */
    ia_fix time_weight;     /* 0..1: how far the points' spacing moves from arc
                               length towards time (each step's length mixed
                               with the mean step), so a pause or a small
                               wiggle keeps some points (default 0: arc length) */
} ia_match_params;
void ia_match_default_params(ia_match_params *p);

/* A trajectory ready to match: points and their unit directions. */
typedef struct ia_rec_traj {
    int n, dim;
    ia_fix p[INVANIM_TRAJ_POINTS][INVANIM_TRAJ_MAX_DIM];
    ia_fix d[INVANIM_TRAJ_POINTS][INVANIM_TRAJ_MAX_DIM];
} ia_rec_traj;
/* Resample, centre, scale and add directions (the steps above). */
ia_status ia_rec_prepare(const ia_fix *pts, int n, int dim, const ia_match_params *mp, ia_rec_traj *out);
/* The elastic distance of two prepared trajectories (same dim). */
ia_fix ia_rec_match(const ia_rec_traj *a, const ia_rec_traj *b, const ia_match_params *mp);

typedef struct ia_rec_model {
    int kind;               /* ia_rec_kind */
    int dim;                /* trajectory dims (POSES: the KL axes used, then the
                               motion channels) */
    ia_match_params match;
    ia_fix reject;          /* scores above it come out `none` (IA_FIX_MAX: never);
                               with reject_relative, the score divided by its
                               class's spread */
    int reject_relative;
    ia_fix spread[INVANIM_REC_MAX_CLASSES]; /* each class's mean distance from a
                               template to its nearest other template (0: unknown) */
    int nclass;
    char label[INVANIM_REC_MAX_CLASSES][IA_REC_LABEL];
    int ntempl;
    uint8_t tclass[INVANIM_REC_MAX_TEMPLATES];
    ia_fix tval[INVANIM_REC_MAX_VALUES]; /* templates: n points x dim, then the directions */
    /* IA_REC_POSES: the pose vector's joints (by name) and the KL axes */
    int njoints;
    char joint[INVANIM_REC_MAX_POSE_JOINTS][INVANIM_MAX_NAME];
    int pelvis_index;       /* which of them is the pelvis (0) */
    ia_vec3 ref[INVANIM_REC_MAX_POSE_JOINTS]; /* their reference rotations (rotation vectors) */
    int encoding;           /* IA_REC_ROTATIONS (0): the pose vector of
                               ia_posevec (3 njoints); IA_REC_POSITIONS: of
                               ia_posevec_positions (3 (njoints - 1)) */
    ia_kl kl;
    /* motion channels (poses, motion = 1): after the KL axes, the heading
     * turned since the clip's first frame times motion_scale[0] (clamped to
     * +-4), and the pelvis's forward speed (file units per frame, in its
     * heading frame, a centred 15-frame mean) less motion_mean_speed, times
     * motion_scale[1] */
    int motion;
    ia_fix motion_scale[2];
    ia_fix motion_mean_speed;
    /* IA_REC_FLOW: how descriptors are made (and the KL axes above) */
    ia_flow_params flow;
    /* Box-mode flow models: each class's training actions' shortest and
     * longest duration in frames, narrowest and widest motion box (width
     * over height) and lowest and tallest (over the region's height); 0:
     * unknown.  An action matched in less than
     * IA_WATCH_PART of the shortest is taken for its first part, and
     * watching waits for the rest (see ia_watch).  With gate > 0 a match
     * is rejected when its duration or box lies outside the class's range
     * widened gate times (ia_rec_gate): a person walking by has neither a
     * gesture's duration nor its box, and a head turned is no arm raised. */
    int min_frames[INVANIM_REC_MAX_CLASSES], max_frames[INVANIM_REC_MAX_CLASSES];
    ia_fix min_aspect[INVANIM_REC_MAX_CLASSES], max_aspect[INVANIM_REC_MAX_CLASSES];
    ia_fix min_height[INVANIM_REC_MAX_CLASSES], max_height[INVANIM_REC_MAX_CLASSES]; /* the box's
                               height over the region's */
    ia_fix gate;
    /* Size tolerance (flow models with magnitude channels; core section
     * 25): size_band > 0 scores the shape alone (the first match.shape
     * dims) and judges the size, the magnitude channels' RMS about their
     * mean, on its own: a class is a candidate only when the size lies
     * within [min_size / size_band, max_size * size_band] of its training
     * templates' (0: off, the scores as before) */
    ia_fix size_band;
    ia_fix min_size[INVANIM_REC_MAX_CLASSES], max_size[INVANIM_REC_MAX_CLASSES];
} ia_rec_model;

/* Start an empty model. */
void ia_rec_model_init(ia_rec_model *m, ia_rec_kind kind, int dim, const ia_match_params *mp);
/* The class labelled label (added when new); -1 when full, or the label is
 * empty, IA_REC_LABEL bytes or longer, or not one word of printable bytes
 * (no blank or control character: the model file's `class LABEL` line). */
int ia_rec_class(ia_rec_model *m, const char *label);
/* The class labelled label, or -1. */
int ia_rec_find_class(const ia_rec_model *m, const char *label);
/* The negative class: templates labelled "none" are examples of what is no
 * action (invanim learn FILE:none); a trajectory nearest to them is
 * rejected (ia_rec_result.cls = -1) whatever its score. */
#define IA_REC_NONE "none"
/* Add a prepared template of class cls.  IA_ERR_CAPACITY when full. */
ia_status ia_rec_add_template(ia_rec_model *m, int cls, const ia_rec_traj *t);

typedef struct ia_rec_result {
    int cls;                /* the class, or -1 for none (rejected) */
    int nearest;            /* the best class even when rejected */
    ia_fix score;           /* its distance */
    ia_fix relative;        /* the distance over the class's spread (IA_FIX_MAX
                               when the spread is unknown) */
    ia_fix second;          /* the next class's distance (IA_FIX_MAX if none) */
    ia_fix best[INVANIM_REC_MAX_CLASSES]; /* every class's distance */
} ia_rec_result;
/* Classify a prepared trajectory (dim == m->dim). */
ia_status ia_rec_classify(const ia_rec_model *m, const ia_rec_traj *t, ia_rec_result *r);

/* 1 when an action of class cls lasting `frames` frames with a motion box
 * of width over height `aspect` and of height `height` (over the
 * region's) passes the class's gate (always when the model has no gate;
 * a range left 0 is not tested). */
int ia_rec_gate(const ia_rec_model *m, int cls, int frames, ia_fix aspect, ia_fix height);
/* The result r of ia_rec_classify decided again among the classes whose
 * gate such an action passes (the negative class always counts): the
 * nearest of them, or none.  Nothing changes without a gate. */
void ia_rec_gate_result(const ia_rec_model *m, ia_rec_result *r, int frames, ia_fix aspect, ia_fix height);
/* Each class's spread from its templates (leave-one-out); classes with
 * fewer than two templates get 0. */
void ia_rec_compute_spreads(ia_rec_model *m);
/* Each class's margin into spread[]: the mean over its templates of the
 * distance to the nearest template of any other class (0 for a class
 * alone).  With reject_relative, a score over its class's margin above
 * reject is rejected: how far a clip may lie from its class is measured
 * against how far that class lies from the others, which a class's own
 * takes (often one performer's, alike) do not tell. */
void ia_rec_compute_margins(ia_rec_model *m);
/* A pose model's layout for skeleton s: its joints found by name, their
 * references set.  IA_ERR_FORMAT when one is missing. */
ia_status ia_rec_pose_layout(const ia_rec_model *m, const ia_skeleton *s, ia_posevec_layout *l);
/* The motion channels of a clip of n frames from the pelvis's heading
 * (radians, each frame's, as ia_posevec_rotations gives it) and world
 * position per frame: 2 values a frame into out[f * stride + 0..1]. */
void ia_rec_motion_channels(const ia_rec_model *m, const ia_fix *heading, const ia_vec3 *pos, int n, ia_fix *out,
                            int stride);

/* The model as text (a documented, versioned format a firmware build can
 * embed as a string):
 *   invanim-model 1
 *   kind strokes|poses|flow
 *   dim D
 *   match POINTS BAND DIR_WEIGHT SHAPE [TIME_WEIGHT]   (TIME_WEIGHT when not 0)
 *   reject T|none             or `reject relative T` (then `spread` below)
 *   joints N NAME...          (poses: one per line after the count)
 *   encoding positions        (poses, optional: IA_REC_POSITIONS)
 *   reference X Y Z ...       (poses: each joint's reference rotation vector)
 *   motion SCALE_H SCALE_U MEAN_SPEED   (poses with motion channels)
 *   flow GX GY CX CY WIN LEVELS ON OFF HOLD MIN REST MAGNITUDE [BOX [SMOOTH]]
 *                             (flow: ia_flow_params; BOX, SMOOTH when not 0)
 *   roi X Y W H [FW FH]       (flow, optional: the region learned on, and the
 *                             size of the frames it was given in)
 *   kl DIM K TOTAL_VAR        (poses, flow) then `mean` DIM numbers, K lines
 *                             `axis VAR` + DIM numbers
 *   class LABEL               (once per class, in order)
 *   spread S...               (one per class; with relative rejection)
 *   frames MIN MAX ...        (optional, two per class: min_frames, max_frames)
 *   aspect MIN MAX ...        (optional, two per class: min_aspect, max_aspect)
 *   height MIN MAX ...        (optional, two per class: min_height, max_height)
 *   gate G                    (optional: gate)
 *   size BAND MIN MAX ...     (optional: size_band, then two per class:
 *                             min_size, max_size; section 25)
 *   template CLASS_INDEX      then POINTS lines of D point values and D
 *                             direction values
 * Numbers have 6 decimals.  ia_rec_model_write returns the bytes wanted
 * (snprintf-like); ia_rec_model_parse names the line of any problem. */
size_t ia_rec_model_write(const ia_rec_model *m, char *buf, size_t cap);
ia_status ia_rec_model_parse(const char *text, size_t len, ia_rec_model *m, int *err_line);
/* The same with a message: the line and what is wrong, e.g. "template
 * value '40000.0' is out of range (-4096..4096)".  Every number is checked
 * against what the arithmetic that uses it holds exactly (the limits
 * below); a failed load leaves *m zeroed. */
typedef struct ia_rec_error {
    int line;           /* 1-based; 0 for an argument error */
    char msg[112];
} ia_rec_error;
ia_status ia_rec_model_parse_ex(const char *text, size_t len, ia_rec_model *m, ia_rec_error *err);
/* Limits of a model's numbers.  Template points: the matcher's squared
 * differences stay exact in 64 bits for points within +-4096 (beyond, a
 * difference is clamped and the distance saturates); directions are unit
 * vectors (components within +-1, 2 allowed for rounding); KL axes are
 * unit rows (the same); reference rotations are rotation vectors (length
 * at most pi).  Variances, spreads and thresholds are >= 0. */
#define IA_REC_MAX_VALUE 4096
#define IA_REC_MAX_DIRECTION 2
#define IA_REC_MAX_AXIS 2
#define IA_REC_MAX_ROTVEC 4
#define IA_REC_MAX_DIR_WEIGHT 1024


/* ------------------------------------------------------------------------
 * Watching video: flow descriptors, action spotting and the live pipeline
 *
 * Per frame: a grid of points over the region of interest is tracked from
 * the frame before by the pyramidal LK tracker (the grid is laid anew each
 * frame, so every point measures one frame's motion); the points' mean
 * displacement in each of a few cells, over the region's height, is the
 * frame's motion descriptor, and their mean speed its motion energy.  An
 * action starts when the energy passes `on`, and the descriptors summed
 * since then trace its path (where each part of the region has moved to,
 * a pose of sorts); after `hold` quiet frames (energy below `off`) that
 * path is projected on the model's KL axes and recognised as a trajectory
 * (ia_rec_classify).  Motion that matches nothing stays open, since a
 * reversal (a wave at its top) is quiet for a moment too; when it ends
 * again the whole and each part since the motion resumed (the newest four
 * such points) are tried, since the first part may have been something
 * else; the best match wins.
 * Motion that never matches is dropped after max_rest quiet frames; so is
 * motion longer than
 * INVANIM_WATCH_MAX_FRAMES.  Without a model the same segments come out
 * whole (ending after max_rest quiet frames, or at ia_watch_flush), to
 * learn from.  Memory: the struct and two pyramids of the region in the
 * caller's work area (ia_watch_work_bytes).
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_WATCH_MAX_POINTS
#define INVANIM_WATCH_MAX_POINTS 512
#endif
#ifndef INVANIM_WATCH_MAX_CELLS
#define INVANIM_WATCH_MAX_CELLS 16
#endif
#ifndef INVANIM_WATCH_MAX_FRAMES
#define INVANIM_WATCH_MAX_FRAMES 256
#endif
#define IA_WATCH_MAX_DESC (2 * INVANIM_WATCH_MAX_CELLS)

typedef enum ia_watch_event_kind {
    IA_WATCH_NONE = 0,
    IA_WATCH_ACTION = 1,    /* an action was recognised (model given) */
    IA_WATCH_SEGMENT = 2    /* a segment of motion ended (no model: learning) */
} ia_watch_event_kind;

/* A match shorter than this share of its class's shortest training action
 * (ia_rec_model.min_frames) waits for the rest of the action: arms raised,
 * held overhead and lowered again are one action whose pause is as quiet
 * as its end.  Q16 (0.6). */
#define IA_WATCH_PART 39322

typedef struct ia_watch_event {
    int kind;               /* ia_watch_event_kind */
    int frame;              /* the frame it was decided on (0-based) */
    int start, end;         /* the action's first and last moving frames */
    ia_rec_result rec;      /* ACTION: the recognition (rec.cls >= 0) */
} ia_watch_event;

typedef struct ia_watch {
    ia_flow_params p;
    ia_lk_params lk;
    const ia_rec_model *model;      /* NULL: segments only */
    int rx, ry, rw, rh;             /* the region of interest */
    int width, height;              /* the frames' size */
    int npts;
    ia_point grid[INVANIM_WATCH_MAX_POINTS];
    ia_point next[INVANIM_WATCH_MAX_POINTS];
    uint8_t status[INVANIM_WATCH_MAX_POINTS];
    uint8_t cell[INVANIM_WATCH_MAX_POINTS];
    int dim;                        /* descriptor values: 2 per cell */
    ia_pyramid pyr[2];
    unsigned char *mem[2];
    size_t pyr_bytes;
    int cur;                        /* which pyramid holds the newest frame */
    int frame;                      /* frames seen */
    ia_fix energy;                  /* the newest frame's motion energy */
    int tracked;                    /* points the newest frame tracked */
    ia_fix desc[IA_WATCH_MAX_DESC]; /* the newest frame's descriptor */
    /* the open segment */
    int active, start, last_moving, quiet, len, tried;
    int nresume;                    /* rows where motion resumed after a try
                                       that matched nothing (the newest 4) */
    int resume[4], resume_frame[4];
    ia_fix proj0[INVANIM_TRAJ_MAX_DIM]; /* the origin on the KL axes */
    ia_watch_event last_try;        /* the newest try, matched or not (for
                                       diagnostics: rec.nearest, rec.score) */
    int tries;
    ia_fix acc[IA_WATCH_MAX_DESC];
    ia_fix seg[INVANIM_WATCH_MAX_FRAMES][IA_WATCH_MAX_DESC]; /* the path, a row a frame */
    /* box mode (p.box): each frame's point displacements (Q5 pixels,
     * INT16_MIN when lost) and its noise floor (twice the quiet frames'
     * median point speed, Q5), a row per path row, in the work area; and
     * the newest box found (region pixels: x0, y0, x1, y1) */
    int16_t *hist;
    int16_t *hist_floor;
    int floor_q5;                   /* the newest frame's noise floor */
    int noise_q5;                   /* the quiet frames' median point speed */
    ia_fix box[4];
    ia_fix proj[INVANIM_WATCH_MAX_FRAMES * INVANIM_TRAJ_MAX_DIM];
    ia_rec_traj traj;
    int actions, dropped;           /* counters */
    ia_watch_event pending;         /* a match too short for its class, decided
                                       when max_rest quiet frames pass with no
                                       more motion (kind IA_WATCH_NONE: none) */
    const ia_rec_model *check;      /* NULL, or a second model of the same
                                       descriptor that checks each match
                                       (ia_watch_set_check) */
    ia_fix check_proj0[INVANIM_TRAJ_MAX_DIM]; /* the origin on its KL axes */
} ia_watch;

/* Work bytes: two pyramids of a rw x rh region, and in box mode (p->box)
 * INVANIM_WATCH_MAX_FRAMES rows of the grid's displacements (4 bytes a
 * point a frame). */
size_t ia_watch_work_bytes(int rw, int rh, const ia_flow_params *p);
/* Watch frames of width x height, the region (rx, ry, rw, rh) (rw = 0:
 * the whole frame).  p NULL: the model's flow parameters, or the defaults
 * without a model.  A model must be IA_REC_FLOW with its descriptor's
 * size.  IA_ERR_ARG for a region outside the frame or smaller than 16 x
 * 16, grid or cells past the capacities; IA_ERR_NOMEM for a short work
 * area. */
ia_status ia_watch_init(ia_watch *w, const ia_flow_params *p, const ia_rec_model *m, int width, int height,
                        int rx, int ry, int rw, int rh, void *work, size_t bytes);
/* A check model for every match (NULL: none, the default): a flow model
 * of the same descriptor (grid, cells, box and smooth as the model's) and
 * of every class of the model.  A match stands only when the check model
 * scores the same path, for the class of the same label, within its own
 * rejection (over that class's spread when its rejection is relative);
 * else the try matched nothing (the motion stays open, as for a score past
 * the model's threshold).  The model names, the check rejects: say the
 * same clips on more KL axes, `--reject margin:1`.  IA_ERR_ARG when the
 * descriptor or a class differs. */
ia_status ia_watch_set_check(ia_watch *w, const ia_rec_model *check);
/* One frame (width x height; only the region is read).  ev->kind tells
 * whether an action was recognised (or, without a model, a segment
 * ended) on this frame. */
ia_status ia_watch_frame(ia_watch *w, const ia_image *img, ia_watch_event *ev);
/* End of input: the open segment is decided now (as if quiet long enough). */
ia_status ia_watch_flush(ia_watch *w, ia_watch_event *ev);
/* The path of the segment an event reported: *n rows of w->dim values
 * (valid until the next frame). */
const ia_fix *ia_watch_path(const ia_watch *w, int *n, int *stride);
/* Box mode: the newest motion box's width over its height, and its height
 * over the region's (0 before any). */
ia_fix ia_watch_box_aspect(const ia_watch *w);
ia_fix ia_watch_box_height(const ia_watch *w);
/* Lattice candidates of a recognised action for ia_earley_step: each class
 * within the model's rejection gives its label with likelihood
 * exp(-(score / spread)^2 / 2) (the relative score; the plain score when
 * spreads are unknown).  Returns how many (at most max). */
int ia_watch_candidates(const ia_watch *w, const ia_watch_event *ev, ia_cand *cand, int max);

/* ------------------------------------------------------------------------
 * Lean sparse LK for small boards
 *
 * The same pyramidal Lucas-Kanade as ia_lk_track, on plain 8-bit levels:
 * level 0 is the caller's image itself (a view: it may sit in flash),
 * the coarser levels small uint8 images in caller memory, built by the
 * same [1 4 6 4 1] pyrDown as ia_pyramid_build (identical pixels).  Each
 * window's intensities and Scharr derivatives are made on the fly from a
 * (win + 3)-square patch, reflected at the image edges and with zero
 * derivatives outside it exactly as the padded pyramid holds them, and fed
 * to the same integer kernels: ia_lk_track_u8 returns bit for bit what
 * ia_lk_track returns on pyramids of the same images, for
 * (w/2 * h/2 + w/4 * h/4 + ...) bytes per pyramid instead of about
 * 7 (w + 2 border)(h + 2 border) per level, at the cost of recomputing
 * derivatives per window (a few percent more time for sparse grids).
 * ---------------------------------------------------------------------- */
typedef struct ia_pyramid_u8 {
    int levels;
    ia_image img[INVANIM_MAX_LEVELS];   /* img[0]: the caller's image (a view) */
} ia_pyramid_u8;

/* Bytes ia_pyramid_u8_build needs for levels 1.. of a width x height image
 * (0 when one level is all it makes, or for arguments it refuses). */
size_t ia_pyramid_u8_bytes(int width, int height, int levels, int win);
/* Level sizes as ia_pyramid_build (a level only while it stays larger
 * than the window).  src's pixels must stay valid and unchanged while the
 * pyramid is used.  IA_ERR_ARG for bad arguments (the same rules as
 * ia_pyramid_build), IA_ERR_NOMEM for a short area (mem may be NULL when
 * 0 bytes are needed). */
ia_status ia_pyramid_u8_build(ia_pyramid_u8 *pyr, const ia_image *src, int levels, int win, void *mem,
                              size_t mem_bytes);
/* ia_lk_track on lean pyramids: the same parameters, statuses and errors
 * (IA_ERR_ARG for mismatched level sizes or bad parameters); no border
 * requirement.  Stack: about 8 (win + 1)(pitch + 1) + 6 win pitch bytes,
 * pitch = win rounded up to 8. */
ia_status ia_lk_track_u8(const ia_pyramid_u8 *prev, const ia_pyramid_u8 *next, const ia_point *prev_pts,
                         ia_point *next_pts, uint8_t *status, ia_fix *err, int n, const ia_lk_params *p);

/* ia_watch on lean pyramids (ia_flow_params.lean, or INVANIM_WATCH_LEAN
 * for every watcher whose parameters leave it 0):
 *   IA_WATCH_LEAN       the previous frame's region is copied (rw * rh
 *                       bytes), so the caller may reuse its frame buffer;
 *   IA_WATCH_LEAN_KEEP  no copy: the caller keeps the previous frame's
 *                       pixels unchanged until the next ia_watch_frame
 *                       returns (frames in flash, a ring of buffers).
 * Descriptors, energies and events are those of the fast path, bit for
 * bit; ia_watch_work_bytes gives the small size (an 80 x 120 region, 3
 * levels, window 9: about 6 KB with KEEP, 16 KB without, against 383 KB
 * for the fast path). */
#define IA_WATCH_LEAN 1
#define IA_WATCH_LEAN_KEEP 2
#ifndef INVANIM_WATCH_LEAN
#define INVANIM_WATCH_LEAN 0
#endif

/* ------------------------------------------------------------------------
 * The motion database (the paper's chapter 5.1): eigenspace recovery,
 * partial matching, priors
 *
 * Sample poses from clips that share one skeleton, as pose vectors (the
 * eigenplane's rotation encoding: ia_posevec with each joint's mean
 * rotation as its reference), and their KL expansion x = mean + E y.  A
 * pose seen only in part (the observed dims of x) is completed two ways:
 *   eigen  (eqs. 4-7) y from the observed rows by least squares, the
 *          hidden part mean' + E' y.  Few observed rows amplify the
 *          error (the paper's warning), so the solve is regularised by
 *          the expansion's own Gaussian: minimise
 *            |x~ - mean~ - E~ y|^2 + ridge * sum_k (noise / var_k) y_k^2
 *          (noise: the mean variance per dim the k axes leave out; ridge
 *          1 is the MAP estimate of probabilistic PCA, 0 plain least
 *          squares), and with ridge > 0 each y_k held within 3 standard
 *          deviations of its axis (a pose outside the database is not
 *          extrapolated);
 *   match  (eq. 8) the sample whose observed part is nearest, its
 *          inverse distance the frame's confidence; the sequence then
 *          smoothed by ia_db_smooth.
 * Samples live in caller memory (ia_db_bytes); the KL axes in the struct
 * (INVANIM_KL_MAX_AXES of them at most).
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_DB_MAX_SAMPLES
#define INVANIM_DB_MAX_SAMPLES 65536
#endif
#if INVANIM_DB_MAX_SAMPLES >= (1 << 21)
#error "INVANIM_DB_MAX_SAMPLES must be below 2^21 (the KL expansion's exact sums)"
#endif

/* -1 when a and b have the same joints (names, parents, End Sites) and
 * the same channels in the same order, else the index of the first joint
 * that differs (the smaller joint count when one skeleton ends early).
 * OFFSETs, frame counts and frame times may differ. */
int ia_skeleton_mismatch(const ia_skeleton *a, const ia_skeleton *b);

typedef struct ia_db {
    ia_posevec_layout layout;   /* has_ref once ia_db_ref_done ran */
    int dim, n, max;            /* vector size, samples held, capacity */
    ia_fix *x;                  /* n rows of dim values (caller memory) */
    int32_t *start;             /* each sample's clip's first sample */
    int32_t clip;               /* the current clip's first sample */
    int nref;                   /* poses ia_db_ref_add summed */
    int64_t refsum[INVANIM_MAX_JOINTS][9]; /* rotation sums, Q2.30 */
    ia_kl kl;                   /* after ia_db_train (kl.k == 0 before) */
    ia_fix noise;               /* mean variance per dim outside the axes */
} ia_db;

/* Bytes of caller memory max samples of dim values need. */
#define IA_DB_BYTES(max_samples, dim) ((size_t)(max_samples) * ((size_t)(dim) * sizeof(ia_fix) + sizeof(int32_t)))
size_t ia_db_bytes(int max_samples, int dim);
/* An empty database for skeleton s: layout l (NULL: ia_posevec_layout_
 * default with INVANIM_KL_MAX_DIM; its references are replaced by
 * ia_db_ref_done), room for max samples (1..INVANIM_DB_MAX_SAMPLES) in
 * mem.  IA_ERR_ARG, IA_ERR_NOMEM for a short area. */
ia_status ia_db_init(ia_db *db, const ia_skeleton *s, const ia_posevec_layout *l, int max, void *mem,
                     size_t bytes);
/* The references (optional, before any ia_db_add): each layout joint's
 * rotation as the pose vector sees it (the pelvis's without its heading)
 * summed over every pose given to ia_db_ref_add, then ia_db_ref_done sets
 * each reference to the sum orthonormalised (the mean rotation), so no
 * joint sits near the logarithm's jump at 180 degrees.  IA_ERR_ARG after
 * samples were added or with no pose summed. */
void ia_db_ref_add(ia_db *db, const ia_skeleton *s, const ia_pose *p);
ia_status ia_db_ref_done(ia_db *db);
/* The samples added next are another clip (windows of ia_db_match_seq
 * stop at clip ends). */
void ia_db_new_clip(ia_db *db);
/* Append p's pose vector.  IA_ERR_CAPACITY when full. */
ia_status ia_db_add(ia_db *db, const ia_skeleton *s, const ia_pose *p);
/* The KL expansion of the samples (k axes, 1..min(dim, INVANIM_KL_MAX_
 * AXES); work: IA_KL_WORK_BYTES(db->dim)) and the noise level.  Needs at
 * least 2 samples (IA_ERR_ARG). */
ia_status ia_db_train(ia_db *db, int k, void *work, size_t bytes);
/* The share of the total variance axis i explains, 0..1 (Q16.16). */
ia_fix ia_db_explained(const ia_db *db, int i);
/* obs[d] (db->dim values): 0 for the dims of the layout joints hidden[j]
 * marks (hidden: one flag per skeleton node), 1 for the rest.  Returns
 * how many are observed. */
int ia_db_observed(const ia_db *db, const uint8_t *hidden, uint8_t *obs);
/* Eigenspace recovery of x (db->dim values; only its observed dims are
 * read) with the first k axes (1..kl.k): out gets x's observed dims and
 * the hidden ones mean + E y; y (k values, may be NULL) the coordinates.
 * ridge >= 0 as above.  IA_ERR_SINGULAR or IA_ERR_ILLCOND when the
 * observed rows do not fix y (plain least squares with too few or
 * degenerate rows); IA_ERR_ARG before ia_db_train. */
ia_status ia_db_recover(const ia_db *db, const ia_fix *x, const uint8_t *obs, int k, ia_fix ridge,
                        ia_fix *out, ia_fix *y);
/* Partial matching: the index of the sample nearest x over the observed
 * dims (Euclidean), its distance in *dist (may be NULL); -1 for an empty
 * database. */
int ia_db_match(const ia_db *db, const ia_fix *x, const uint8_t *obs, ia_fix *dist);
/* Partial matching of a sequence's frame t (xs: n rows of db->dim) by
 * its neighbourhood: the sample r minimising the mean over o = -half..half
 * of the observed squared distance between frame t + o and sample r + o
 * (both held at their sequence's or clip's ends), so the direction of
 * motion counts, not only the pose; *dist its root.  half 0 is
 * ia_db_match. */
int ia_db_match_seq(const ia_db *db, const ia_fix *xs, int n, int t, int half, const uint8_t *obs, ia_fix *dist);
/* ia_db_match_seq for every frame of xs at once: best[t] and dist[t] (may
 * be NULL) as it gives them, each frame's distances to every sample
 * computed once and kept while a window needs them ((2 half + 1) times
 * fewer operations).  work: IA_DB_MATCH_WORK_BYTES(db->n, half).
 * IA_ERR_ARG, IA_ERR_NOMEM. */
#define IA_DB_MATCH_WORK_BYTES(samples, half) ((size_t)(2 * (half) + 1) * (size_t)(samples) * 8)
ia_status ia_db_match_all(const ia_db *db, const ia_fix *xs, int n, int half, const uint8_t *obs, int *best,
                          ia_fix *dist, void *work, size_t bytes);
/* A match's confidence: 1 / max(dist, 2^-10). */
ia_fix ia_db_confidence(ia_fix dist);
/* The rotation of layout joint i that pose vector v encodes (the inverse
 * of ia_posevec for that joint: ref_i exp(v_i); the pelvis's without its
 * heading). */
void ia_posevec_joint_rotation(const ia_posevec_layout *l, const ia_fix *v, int i, ia_rot3 *rot);

/* Style taken out: each of the dim columns of n rows (row t at x + t *
 * dim) shifted so its mean is to[c] (to NULL: 0); mean (may be NULL)
 * gets the means before.  invanim recover centres each database clip and
 * the input this way (a performer's posture, a style's offset, leaving
 * the motion about it) and puts the database's overall mean back. */
void ia_posevec_recentre(ia_fix *x, int n, int dim, const ia_fix *to, ia_fix *mean);

/* Confidence-weighted smoothing: the dim columns of n rows (row t at
 * v + t * stride) replaced, each column z, by the minimiser of
 *   sum_t w_t (z_t - v_t)^2 + lambda sum_t (z_{t-1} - 2 z_t + z_{t+1})^2
 * with w_t = conf_t over the mean confidence, clamped to [1/256, 64]: a
 * frame moves less the higher its confidence, and the sequence keeps
 * little second difference (jitter).  A pentadiagonal system, factored
 * once (banded Cholesky) and solved per column in 64 bits.  lambda in
 * 0..4096 (0 leaves v as it is).  work: IA_DB_SMOOTH_WORK_BYTES(n). */
#define IA_DB_SMOOTH_WORK_BYTES(n) ((size_t)(n) * (4 * sizeof(ia_fix) + sizeof(int64_t)))
ia_status ia_db_smooth(ia_fix *v, int n, int dim, int stride, const ia_fix *conf, ia_fix lambda, void *work,
                       size_t bytes);

/* ------------------------------------------------------------------------
 * Sound: power, onsets, tempo, and the sound-action model (eq. (10))
 *
 * The paper's 5.3 drives a body with sound.  ia_sound turns a stream of
 * 16-bit mono samples into one feature row per video frame, in caller
 * memory, integer arithmetic only (both builds give the same numbers):
 *  - power: the paper's x_t, the sum of the squared samples of the frame,
 *    samples taken as fractions of full scale (s / 32768), so a frame of n
 *    full-scale samples has power n.  Frame t holds samples
 *    [floor(t rate den / num), floor((t + 1) rate den / num)) for a video
 *    rate of num / den frames per second.
 *  - onset: the rise of loudness, what a step lands on.  Hops of
 *    round(rate / 100) samples; per hop the energies of the samples and of
 *    their first differences (the latter weighs the high, percussive part),
 *    each as log2(E + 64 H) (H the hop's samples, about -72 dB of full
 *    scale as the floor); a hop's onset is the sum of the two logs' rises,
 *    rises only (half-wave rectified), in log2 units (1 = energy doubled).
 *    The frame's onset is the mean of the hops that end in it.
 *  - tempo: the onset minus its running mean (time constant 128 hops) is
 *    autocorrelated with leaky sums (time constant window_hops); the lag
 *    with the largest correlation weighted by 1 / (1 + (log2(bpm / 120) /
 *    1.5)^2) (a broad preference around 120 bpm against octave errors),
 *    refined by a parabola through its neighbours, gives the beat period;
 *    tempo_bpm is 0 until 2 * the longest lag hops have been heard or while
 *    no lag correlates positively.
 *  - beat phase: the fraction of the beat period since the last beat, in
 *    [0, 1).  A phase accumulator advances by hop / period per hop; once
 *    per frame, a comb over the last window_hops onsets at the period (the
 *    offset whose onsets, one period apart, sum highest) gives the phase
 *    it measures, and the accumulator moves a quarter of the way to it.
 * Cost: about 90 instructions per sample plus (lags + window) per frame.
 * ---------------------------------------------------------------------- */
typedef struct ia_sound_params {
    int rate;              /* samples per second (1..1,000,000) */
    int fps_num, fps_den;  /* video frames per second, num / den (25 / 1) */
    int window_hops;       /* tempo memory in hops (0: 512, about 5 s) */
    int bpm_min, bpm_max;  /* tempo range (0: 50 and 220) */
} ia_sound_params;
void ia_sound_default_params(ia_sound_params *p, int rate);

typedef struct ia_sound_frame {
    ia_fix power;       /* sum of (s / 32768)^2 over the frame */
    ia_fix onset;       /* mean onset strength of its hops (log2 units) */
    ia_fix tempo_bpm;   /* beats per minute, 0 while unknown */
    ia_fix beat_phase;  /* [0, 1): fraction of the beat since the last one */
    ia_fix beat_conf;   /* the chosen lag's correlation over the zero lag's */
} ia_sound_frame;

typedef struct ia_sound {
    ia_sound_params p;
    int hop, lag_min, lag_max, wlen;   /* hop samples, lags, ring length */
    int64_t frame_no, sample_no;       /* video frames done, samples seen */
    int64_t next_frame_end;            /* sample index where the frame ends */
    uint64_t fpow;                     /* the frame's sum of s^2 */
    int64_t fonset;                    /* the frame's hops' onset sum (Q16) */
    int fhops;                         /* hops ended in this frame */
    uint64_t he1, he2;                 /* the hop's energies */
    int hn, have_prev;                 /* samples in the hop; prev logs valid */
    int16_t last;                      /* previous sample */
    int32_t l1, l2;                    /* previous hop's log2 energies (Q16) */
    int32_t mean;                      /* running mean of the onset (Q16) */
    int64_t hops;                      /* hops done */
    int32_t *ring;                     /* wlen centred onsets (Q16) */
    int64_t *ac;                       /* lag_max + 1 leaky autocorrelations */
    int32_t *weight;                   /* lag_max + 1 tempo weights (Q16) */
    int32_t period;                    /* beat period in hops (Q16), 0 unknown */
    uint32_t phase;                    /* beat phase, 2^32 per beat */
    int32_t conf;                      /* Q16 */
} ia_sound;

/* Bytes of caller memory ia_sound_init needs (0 for bad parameters). */
size_t ia_sound_work_bytes(const ia_sound_params *p);
/* IA_ERR_ARG for bad parameters (a rate, fps or bpm range out of range, a
 * window shorter than 2 * the longest lag + 1), IA_ERR_NOMEM for a short
 * area. */
ia_status ia_sound_init(ia_sound *s, const ia_sound_params *p, void *mem, size_t bytes);
/* Feed n samples; every video frame they complete is written to out (at
 * most max_out; feed fewer samples than max_out frames hold, one frame's
 * samples is rate den / num).  Returns the frames written, or IA_ERR_ARG
 * (NULL pointers), IA_ERR_CAPACITY when out would overflow (the samples up
 * to the frame that did not fit are consumed: *used, may be NULL, says how
 * many). */
int ia_sound_feed(ia_sound *s, const int16_t *x, size_t n, ia_sound_frame *out, int max_out,
                  size_t *used);
/* The samples frame t (0-based) starts at. */
int64_t ia_sound_frame_start(const ia_sound_params *p, int64_t t);

/* The sound-action model, the paper's eq. (10) per channel:
 *
 *   y_t = a0 + a1 x_t + ... + am x_t^m + b1 y_{t-1} + ... + bn y_{t-n}
 *         [+ c1 u1_t + ... + ck uk_t]
 *
 * x_t the frame's power (divided by the learned clips' mean power, so the
 * powers of x stay near 1), y a channel (a joint angle, or any coordinate
 * of the pose), u optional further inputs of the sound (the CLI's: the
 * onset and the cosine and sine of 1..3 times the beat phase).  Each channel
 * is standardised first (z = (y - mean) / scale, scale its standard
 * deviation over the clips); the coefficients are the least-squares
 * solution over every frame t >= n of every clip (a clip's first n frames
 * only feed the history), through the normal equations with a ridge of
 * on their correlation form (Cholesky), 2^-14 and 4 times more until the
 * factorisation takes it (ridge records it; in Q16.16 a pivot must stay
 * clear of the rounding, so strongly collinear inputs get a larger ridge
 * and a small bias toward 0).  So that the system stays well conditioned
 * the powers enter as (xn - 1)^k (xn = x / x_scale, mean 1, clamped to
 * [0, 8]), the past values as z_{t-1} and the differences z_{t-j+1} -
 * z_{t-j}, every column centred and scaled to unit variance; the
 * coefficients are converted back to eq. (10)'s.  Stability: the
 * autoregressive part's roots (of q^n - b1 q^(n-1) - ... - bn) must lie
 * within radius 0.995, tested by the Schur-Cohn step-down recursion on
 * b_j / 0.995^j; when they do not, the model is damped: b_j multiplied by
 * rho^j for the largest rho (bisection, 2^-16) that passes, which shrinks
 * every root by rho; damp records rho (1: as learned).
 * ---------------------------------------------------------------------- */
#define IA_SAM_MAX_M 4   /* highest power of x */
#define IA_SAM_MAX_N 8   /* most past values */
#define IA_SAM_MAX_U 8   /* most further inputs */
#define IA_SAM_MAX_P (1 + IA_SAM_MAX_M + IA_SAM_MAX_N + IA_SAM_MAX_U)

typedef struct ia_sam_channel {
    ia_fix mean, scale;            /* y = mean + scale z */
    ia_fix a[IA_SAM_MAX_M + 1];    /* a0..am (z units) */
    ia_fix b[IA_SAM_MAX_N];        /* b1..bn (after damping) */
    ia_fix c[IA_SAM_MAX_U];        /* further inputs */
    ia_fix damp;                   /* rho applied to b (1: none) */
    ia_fix resid;                  /* RMS one-step residual, z units */
    ia_fix ridge;                  /* the ridge the solve took */
} ia_sam_channel;

typedef struct ia_sam_model {
    int m, n, nu;       /* orders and further inputs */
    int nch;            /* channels */
    ia_fix x_scale;     /* the learned clips' mean power (x is divided by it) */
    int damped;         /* channels that were damped */
    ia_sam_channel *ch; /* nch channels (caller memory) */
    int form;           /* IA_SAM_EQ10 (0) or IA_SAM_DRIVE (see below) */
} ia_sam_model;
/* form: IA_SAM_EQ10 is eq. (10) as the paper has it, all coefficients in
 * one least-squares fit of the one-step prediction.  IA_SAM_DRIVE fits for
 * free-running generation: z_t = d_t + v_t, the drive d_t = a0 + a1 xn_t +
 * .. + c . u_t fitted alone first (least squares of z on the inputs: the
 * drive's own simulation error, no past values to lean on), then the
 * motion terms on what it leaves, v_t = b1 v_{t-1} + .. + bn v_{t-n} (+ the
 * innovation), by the same solve and stability check.  The AR part then
 * colours the motion around the drive and cannot wash it out; in
 * ia_sam_step the history holds v, not z. */
#define IA_SAM_EQ10 0
#define IA_SAM_DRIVE 1

/* One clip: nframes rows; x[t] its power, u[t * nu + k] its further
 * inputs (NULL when nu = 0), y[t * nch + c] its channels. */
typedef struct ia_sam_clip {
    int nframes;
    const ia_fix *x, *u, *y;
    /* NULL, or nframes x nch flags: skip[t * nch + c] nonzero leaves out
     * every equation of channel c whose frames (t - n .. t) include t, e.g.
     * where a wrapped angle jumps by a turn (its mean and scale still count
     * the frame) */
    const unsigned char *skip;
} ia_sam_clip;

/* Learn model->ch[0..nch-1] (the caller sets ch; m, n, nu, nch in model
 * are the request) from nclips clips.  IA_ERR_ARG for bad orders or
 * pointers, fewer than 2 p + n frames in all (p = 1 + m + nu + n
 * coefficients); IA_ERR_OVERFLOW when a channel's values pass the number
 * range; the factorisation's status when a channel's equations cannot be
 * solved (a constant channel is not an error: it keeps its mean). */
ia_status ia_sam_learn(ia_sam_model *model, const ia_sam_clip *clips, int nclips);
/* (IA_ERR_CAPACITY when m + nu + n passes INVANIM_MAX_DOF.)  Work: the
 * stack only, about 6 KB; time: three passes over the frames per channel
 * (five for IA_SAM_DRIVE with motion terms). */
/* Clips' values past about +-32000 overflow nothing: the variance sums are
 * taken in Q16.16 (fixed build), the others on standardised values. */
/* The stability test alone: 1 when the roots of q^n - b1 q^(n-1) - ... -
 * bn lie within radius r (0 < r <= 1), else 0. */
int ia_sam_stable(const ia_fix *b, int n, ia_fix r);
/* One generated frame: hist holds each channel's last n values in z units
 * (hist[c * n + 0] the latest; all 0, the mean pose, to start), updated;
 * y[c] receives the channel's value.  e (may be NULL) is added to each
 * channel's z before it enters the history: an innovation (the caller's
 * noise, e.g. of the channel's resid) that keeps a model with motion terms
 * moving as the learned motion does, where without it the deterministic
 * recursion settles to the inputs' slow response. */
void ia_sam_step(const ia_sam_model *model, ia_fix x, const ia_fix *u, const ia_fix *e, ia_fix *hist, ia_fix *y);
/* Channel c's drive in z units: a0 + a1 xn + .. + am xn^m + c . u (the
 * part of eq. (10) without motion terms). */
ia_fix ia_sam_drive(const ia_sam_model *model, int c, ia_fix x, const ia_fix *u);

/* ------------------------------------------------------------------------
 * Virtual cinematography (the paper's 5.2): shot scripts over captured
 * motion, a camera solved per frame for every shot, and the shots and cuts
 * assessed against the conventions camera operators use (Katz, Film
 * Directing Shot by Shot: shot sizes, headroom, lead room, the 180- and
 * 30-degree rules, screen direction, never cutting the frame at a joint).
 *
 * The script (text in caller memory; `#` starts a comment, blank lines are
 * skipped, words separated by blanks, keywords lower case):
 *
 *   actor NAME MOTION.bvh [at X,Z] [facing DEG] [start S]
 *   shot START_S END_S SIZE SUBJECT [angle eye|high|low|overhead] [side DEG]
 *        [move static|pan|tilt|dolly|track] [lens MM] [over ACTOR]
 *
 * An actor's motion is moved so that its first frame's pelvis (the first
 * node with two or more joint children) stands over (X, Z) (default 0,0),
 * turned by DEG degrees (default 0) about the vertical through it,
 * right-handed about +Y; heights are the motion's own (the floor is y = 0).
 * Its frame 0 plays at script time S seconds (default 0); before it the
 * actor holds frame 0, after its last frame it holds that one.  Shots come
 * in time order (START_S not before the previous shot's start, END_S after
 * START_S) and are numbered from 1; the cut plays them one after another,
 * cut K being the cut from shot K to shot K + 1.  SUBJECT is an actor or
 * ACTOR:JOINT.  `side` is the camera's bearing around the subject, degrees
 * about +Y from the direction the subject faces (0: in front, 90: on its
 * left, taken at the shot's first frame); `lens` the focal length in mm on
 * a 36 mm wide frame (default 35 for extreme-long, long and medium-long, 50
 * for medium and medium-close, 85 for close-ups); `over ACTOR` puts the
 * camera behind ACTOR's shoulder looking at the subject (over the shoulder:
 * the distance is then fixed and the lens zooms to frame).  Defaults: angle
 * eye, side 0, move track.
 *
 * SIZE frames (v: image rows from the top, as a fraction of the height;
 * "top" is the highest joint for the whole-body sizes, the head's top, the
 * highest head node plus its capsule radius, for the others):
 *   extreme-long     the whole body, 30% of the frame height (top at 0.35,
 *                    lowest joint at 0.65)
 *   long             the whole body with a margin: 80% (top 0.08, lowest
 *                    joint 0.88)
 *   medium-long      from the shins up: top 0.07, the bottom edge halfway
 *                    between the knees and the ankles
 *   medium           from the waist up: top 0.07, the pelvis at 1.02 (just
 *                    below the bottom edge)
 *   medium-close     from the chest up: top 0.06, the bottom edge halfway
 *                    between the pelvis and the neck
 *   close-up         head and shoulders: top 0.05, the bottom edge three
 *                    quarters of the way from the pelvis to the neck
 *   extreme-close-up the head: its top at the top edge, the bottom edge
 *                    0.4 of the way from the neck to the head's top
 * and must keep in frame (the joints whose leaving the frame is a fault):
 * every node (extreme-long, long), every node but the knees and below
 * (medium-long), the head and neck nodes and the shoulders (medium), the
 * head and neck nodes (medium-close, close-up), the head's top node
 * (extreme-close-up); for ACTOR:JOINT, that joint, held at the frame's
 * centre with the vertical span the size gives the actor.
 * ---------------------------------------------------------------------- */
#ifndef INVANIM_PREVIS_MAX_ACTORS
#define INVANIM_PREVIS_MAX_ACTORS 8
#endif
#ifndef INVANIM_PREVIS_MAX_SHOTS
#define INVANIM_PREVIS_MAX_SHOTS 64
#endif
#define IA_PREVIS_PATH 256 /* longest MOTION path, NUL included */

typedef enum ia_shot_size {
    IA_SHOT_EXTREME_LONG = 0, IA_SHOT_LONG, IA_SHOT_MEDIUM_LONG, IA_SHOT_MEDIUM,
    IA_SHOT_MEDIUM_CLOSE, IA_SHOT_CLOSE_UP, IA_SHOT_EXTREME_CLOSE_UP
} ia_shot_size;
typedef enum ia_shot_angle { IA_ANGLE_EYE = 0, IA_ANGLE_HIGH, IA_ANGLE_LOW, IA_ANGLE_OVERHEAD } ia_shot_angle;
typedef enum ia_shot_move { IA_MOVE_STATIC = 0, IA_MOVE_PAN, IA_MOVE_TILT, IA_MOVE_DOLLY, IA_MOVE_TRACK } ia_shot_move;
/* The script's words for them ("extreme-long", ..., "eye", ..., "static", ...). */
const char *ia_shot_size_name(ia_shot_size s);
const char *ia_shot_angle_name(ia_shot_angle a);
const char *ia_shot_move_name(ia_shot_move m);

typedef struct ia_previs_actor {
    char name[INVANIM_MAX_NAME];
    char motion[IA_PREVIS_PATH]; /* the BVH path as written */
    ia_fix x, z, facing, start;  /* file units, degrees, seconds */
    int line;
} ia_previs_actor;

typedef struct ia_previs_shot {
    ia_fix start, end;          /* seconds of script time */
    ia_shot_size size;
    int actor;                  /* the subject */
    char joint[INVANIM_MAX_NAME]; /* ACTOR:JOINT's joint ("" for the actor) */
    int joint_index;            /* its node (ia_previs_resolve), -1 for none */
    ia_shot_angle angle;
    ia_fix side, lens;          /* degrees; mm (0: the size's default) */
    ia_shot_move move;
    int over;                   /* the over-the-shoulder actor, -1 for none */
    int line;
} ia_previs_shot;

typedef struct ia_previs_script {
    int nactors, nshots;
    ia_previs_actor actor[INVANIM_PREVIS_MAX_ACTORS];
    ia_previs_shot shot[INVANIM_PREVIS_MAX_SHOTS];
} ia_previs_script;

typedef struct ia_previs_error {
    int line;      /* 1-based; 0 when the problem is the whole script */
    char msg[128];
} ia_previs_error;

/* Parse a script.  Errors: IA_ERR_FORMAT (an unknown keyword or option, a
 * missing value, a number that is not one or is out of range, an unknown
 * size, angle or move, an actor named twice, a shot naming an actor not
 * declared above it, shots out of time order, no shot), IA_ERR_CAPACITY
 * (more than INVANIM_PREVIS_MAX_ACTORS actors or _SHOTS shots, a name past
 * INVANIM_MAX_NAME - 1 bytes or a path past IA_PREVIS_PATH - 1), each with
 * err->line and a message naming the word. */
ia_status ia_previs_parse(const char *text, size_t len, ia_previs_script *sc, ia_previs_error *err);
/* Resolve the shots' ACTOR:JOINT names against actor a's skeleton:
 * IA_ERR_FORMAT with the shot's line for a joint the skeleton lacks. */
ia_status ia_previs_resolve(ia_previs_script *sc, int a, const ia_skeleton *s, ia_previs_error *err);

/* What the framing needs of a skeleton, found from its topology and its
 * first frame: the pelvis, the two legs (the pelvis's children reaching
 * lowest), the spine to the chest (the first node above the pelvis with
 * two or more joint children), the head chain (the chest's child reaching
 * highest) and the two arms; on each limb the ends of its two longest bones
 * (thigh and shin: knee, ankle; upper arm and forearm: elbow, wrist); the
 * facing direction (perpendicular to the hips, toward the toes) in the
 * pelvis's frame; the standing height and the head's radius. */
#define IA_PREVIS_CHAIN 8
typedef struct ia_previs_body {
    int pelvis, chest, neck, head;     /* head: the head chain's top node */
    int leg[2][IA_PREVIS_CHAIN], nleg[2];
    int arm[2][IA_PREVIS_CHAIN], narm[2];
    int hchain[IA_PREVIS_CHAIN], nhead; /* chest's child up to the head */
    int knee[2], ankle[2], elbow[2], wrist[2];
    ia_vec3 forward;                   /* unit, in the pelvis's frame */
    ia_fix height, head_radius;        /* file units */
    int njoints;
    int16_t parent[INVANIM_MAX_JOINTS];
} ia_previs_body;
/* IA_ERR_FORMAT when the skeleton has no pelvis, two legs, a chest with a
 * head chain and two arms. */
ia_status ia_previs_body_init(const ia_skeleton *s, const ia_body_shape *shape, const ia_xform *world0,
                              ia_previs_body *b);
/* The placement of an actor: world'[j] = place * world[j] (ia_xform_compose). */
void ia_previs_place(const ia_previs_body *b, const ia_xform *world0, ia_fix x, ia_fix z, ia_fix facing_deg,
                     ia_xform *place);
/* The direction the body faces (unit, horizontal), from its pelvis. */
ia_vec3 ia_previs_facing(const ia_previs_body *b, const ia_xform *world);

/* One actor's placed pose at one output frame. */
typedef struct ia_previs_view {
    const ia_previs_body *body;
    const ia_xform *world;
} ia_previs_view;

/* A solved camera, with its eye and target (the --camera string's). */
typedef struct ia_previs_cam {
    ia_camera cam;
    ia_vec3 eye, target;
} ia_previs_cam;

/* Per-frame work of the solver: IA_PREVIS_SOLVE_BYTES(n) for a shot of n
 * frames. */
typedef struct ia_previs_aim {
    ia_vec3 anchor;   /* the subject's followed point */
    ia_fix dist, ty;  /* horizontal distance, the target's height */
    ia_fix f;         /* focal length, pixels */
    ia_vec3 head, dir; /* over the shoulder: the eye; the bearing (unit) */
    ia_fix eyey;
} ia_previs_aim;
#define IA_PREVIS_SOLVE_BYTES(n) ((size_t)(n) * 2 * sizeof(ia_previs_aim))

/* Cameras for every frame of shot k: views[i * nactors + a] is actor a at
 * the shot's frame i (n frames at fps frames a second).  Each frame's
 * framing is solved by projecting the subject's joints (four refinements
 * of distance, or focal length over the shoulder, and target height, so
 * the top and bottom land where the size says), then smoothed over the
 * shot (a centred mean over 0.4 s each side, narrower near the shot's
 * ends so it never lags), then the move: track (the
 * camera keeps its bearing and distance, following), dolly (moves along its
 * first view axis to keep the size, turning to follow), pan (stays at its
 * first position, turning to follow), tilt (stays, turning only up and
 * down), static (its first frame's camera throughout).  Following moves
 * give lead room: the target moves ahead of a walking subject (by up to a
 * sixth of the frame width at a speed of half its height a second), so the
 * subject sits on the thirds line behind.  IA_ERR_NOMEM when bytes is below
 * IA_PREVIS_SOLVE_BYTES(n); IA_ERR_ARG for a bad size, n < 1. */
ia_status ia_previs_solve_shot(const ia_previs_script *sc, int k, const ia_previs_view *views, int nactors, int n,
                               ia_fix fps, int width, int height, void *work, size_t bytes, ia_previs_cam *cams);

/* The assessment of a shot, accumulated frame by frame. */
#define IA_PREVIS_CUT_NONE (-1)
typedef struct ia_previs_shot_report {
    int frames;
    ia_fix height, headroom, thirds; /* means: fractions of the frame (thirds:
                                        of its width for the vertical lines) */
    int out_frames, out_first;       /* output frames, first one (-1: none) */
    int occ_frames, occ_first;
    int cut_kind, cut_first;         /* IA_PREVIS_CUT_NONE or a kind, below */
    int run_kind, run_len, run_first; /* the run being counted */
#ifdef INVANIM_FLOAT
    double sum_h, sum_hr, sum_t;
#else
    int64_t sum_h, sum_hr, sum_t;
#endif
} ia_previs_shot_report;
/* Joint kinds cut by the frame edge: "knee", "ankle", "elbow", "wrist", "neck". */
const char *ia_previs_joint_kind_name(int kind);
void ia_previs_report_init(ia_previs_shot_report *r);
/* Assess one frame of shot k (frame: its output frame number) seen by cam:
 * the subject's projected height (highest to lowest node, head top
 * included), headroom (the top edge to the head's top), distance of the
 * head from the nearest thirds line; out of frame when a joint the size
 * keeps is outside the image or behind the camera; occluded when the
 * head, or more than half of the kept joints, is hidden from the eye by
 * another actor's capsules or by the floor; a cut at a joint when the
 * frame's top or bottom edge (the lines the size draws) passes within 3% of the frame height of a knee, ankle,
 * elbow, wrist or the neck whose limb crosses that edge there (the limb
 * going on past the joint: its next node down at least 2% of the height
 * away, so a wrist with no hand is a limb's end), for 4
 * frames or more in a row (frames the subject is out of frame excepted). */
void ia_previs_assess_frame(const ia_previs_script *sc, int k, const ia_previs_view *views, int nactors,
                            const ia_body_shape *const *shapes, const ia_previs_cam *cam, int frame,
                            ia_previs_shot_report *r);
/* Finish: the means. */
void ia_previs_report_finish(ia_previs_shot_report *r);

/* A cut: the last frame of shot k and the first of shot k + 1 (views and
 * cameras at each; velocities: each actor's pelvis velocity, file units a
 * second, before and after).  line: the line of action joins the subject
 * of shot k + 1 (or k) with the other actor nearest it (the two subjects
 * when they differ); with one actor, the subject's direction of motion;
 * crossed when the two eyes are on opposite sides of it, both more than 10
 * degrees off it as seen from the subject.  jump: the same subject, its
 * view direction turned less than 30 degrees and its size changed by at
 * most one step.  direction: for each actor moving faster than a tenth of
 * its height a second on both sides and in both frames (its neck in the
 * image), the sign of its
 * velocity along the image's x axis (counted when the velocity is more
 * than 25% across the view); reversed when one flips, kept when one was
 * compared, else none. */
typedef struct ia_previs_cut_report {
    int frame;      /* the output frame of shot k + 1's first frame */
    int crossed;    /* 1: the line was crossed */
    int jump;       /* 1: a jump cut */
    int direction;  /* 0 none, 1 kept, 2 reversed */
} ia_previs_cut_report;
void ia_previs_assess_cut(const ia_previs_script *sc, int k, const ia_previs_view *before, const ia_previs_view *after,
                          const ia_vec3 *vel_before, const ia_vec3 *vel_after, int nactors,
                          const ia_previs_cam *cam_before, const ia_previs_cam *cam_after, int frame,
                          ia_previs_cut_report *r);

/* One still camera for a whole motion (n poses, worlds[i * stride + j],
 * the motion's own coordinates): the bearing `side` degrees from the way
 * the body faces in the first pose, at the head's mean height, the lens
 * (0: the size's default) on a 36 mm frame, distance and aim refined by
 * projecting every pose so the size's top and bottom over all of them land
 * where the size says, every kept joint of every pose within 90% of the
 * width (the farther of the two wins). */
ia_status ia_previs_frame_still(const ia_previs_body *b, const ia_xform *worlds, int n, int stride, ia_shot_size size,
                                ia_fix side_deg, ia_fix lens, int width, int height, ia_previs_cam *out);

/* ------------------------------------------------------------------------
 * Priors from the motion database for fitting and tracking
 *
 * One camera does not fix a limb's depth, and the fitter's own priors
 * (the initial pose, a joint-limit cone) are centred on whatever pose it
 * started from.  A motion database (ia_db) says which poses people take:
 * the prior pulls every layout joint's rotation toward a target pose of
 * the database, weight px per radian of |log(T_j^T R_j)| (the same units
 * as the initial-pose prior's prior_weight, added to it), the target
 * chosen afresh at each evaluation of the cost:
 *   IA_PRIOR_NEAREST  the database sample nearest the current pose
 *                     vector (Euclidean over every dim): the pose is
 *                     pulled toward something a person did;
 *   IA_PRIOR_EIGEN    the current pose vector projected on the first k
 *                     KL axes (mean + E y, y = E^T (x - mean), each y_k
 *                     held within 3 standard deviations and, with shrink,
 *                     scaled toward the mean): mostly the part off the
 *                     database's eigenspace is penalised.
 * The fitter takes it through ia_fit_pose_prior; the tracker through
 * ia_track_params.prior (the weight then in the tracker's damping units,
 * times each part's share of the samples, as its damping).
 * The pelvis's target keeps the current heading (the pose vector has
 * none).  The cost is evaluated exactly (the nearest sample can change
 * between evaluations; LM's acceptance test compares true costs); the
 * linearisation takes d log(T^T R exp(w)) / dw as the identity, as the
 * initial-pose prior does (for EIGEN the gradient is then exact and the
 * curvature an upper bound).
 * ---------------------------------------------------------------------- */
#define IA_PRIOR_NEAREST 1
#define IA_PRIOR_EIGEN 2

typedef struct ia_pose_prior {
    const ia_db *db;  /* samples (NEAREST); trained (EIGEN); its layout's
                         skeleton is the one fitted */
    int mode;         /* IA_PRIOR_NEAREST or IA_PRIOR_EIGEN */
    int k;            /* EIGEN: axes, 1..db->kl.k (0: all of them) */
    ia_fix weight;    /* px per radian away from the target (> 0) */
    ia_fix shrink;    /* EIGEN: each coordinate y_k scaled by var_k /
                         (var_k + shrink noise) toward the mean (0: none;
                         1: probabilistic PCA's posterior mean) */
} ia_pose_prior;
/* The tested setting (tuned on Bandai's dataset-2 normal-style walk and
 * run against their other three styles; tests/test_fit_prior.c): EIGEN,
 * all 12 axes, weight 32, shrink 1, with the initial-pose prior lowered
 * to IA_PRIOR_INIT_WEIGHT px per radian (ia_fit_params.prior_weight). */
#define IA_PRIOR_WEIGHT 32.0
#define IA_PRIOR_SHRINK 1.0
#define IA_PRIOR_INIT_WEIGHT 4.0

/* The target pose vector for pose vector x (db->dim values each): the
 * nearest sample's (its index in *sample, may be NULL; -1 for EIGEN) or
 * the projection.  IA_ERR_ARG for a bad prior (no samples, EIGEN before
 * ia_db_train, k out of range, weight <= 0). */
ia_status ia_pose_prior_target(const ia_pose_prior *pr, const ia_fix *x, ia_fix *target, int *sample);

/* The prior for pose q of skeleton s (the database's): tgt[j] the local
 * rotation node j is pulled toward and w[j] its weight (pr->weight for
 * the layout's joints, 0 for the rest), for every node of s.  What the
 * fit evaluates once per cost evaluation (its whole cost per frame). */
ia_status ia_pose_prior_rotations(const ia_pose_prior *pr, const ia_skeleton *s, const ia_pose *q, ia_rot3 *tgt,
                                  ia_fix *w);

/* ia_fit_pose with the database prior added (pr NULL: ia_fit_pose
 * itself, the same result bit for bit).  The same work area
 * (ia_fit_work_bytes); the prior's state is on the stack (about 10 KB
 * with the default INVANIM_MAX_JOINTS).
 * IA_ERR_ARG also for a bad prior or a skeleton that is not the database
 * layout's. */
ia_status ia_fit_pose_prior(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                            const ia_pose *init, const ia_fit_params *p, const ia_pose_prior *pr, void *work,
                            size_t work_bytes, ia_pose *out, ia_fit_report *rep);

/* ------------------------------------------------------------------------
 * Feet on the ground (chapter 5.1's scene constraint on recovered legs)
 *
 * A recovered leg's foot in contact with the floor is put on it and kept
 * planted while the contact lasts, by the leg's rotations alone.
 * ---------------------------------------------------------------------- */
#define IA_GROUND_MAX_EFF 4   /* effector points per IK solve */
#define IA_GROUND_MAX_CHAIN 6 /* rotating joints per IK solve */

/* The frames where a foot point p[t] (world, n frames) is in contact:
 * its height above floor at most hmax and its horizontal speed (central
 * difference, units per frame) at most vmax; runs of fewer than minlen
 * frames dropped.  contact[t] 1 or 0; returns the contact frames. */
int ia_ground_contacts(const ia_vec3 *p, int n, ia_fix floor, ia_fix hmax, ia_fix vmax, int minlen,
                       uint8_t *contact);
/* The corrections that plant point p: in each contact run, off[t] =
 * (mean x of the run, floor, mean z of the run) - p[t]; between two runs
 * interpolated linearly from the first's last to the second's first;
 * before the first run its first, after the last its last; all zero
 * without contact. */
void ia_ground_offsets(const ia_vec3 *p, int n, const uint8_t *contact, ia_fix floor, ia_vec3 *off);
/* Damped least-squares IK: the rotations of the nodes from top down to
 * the parents of the effector nodes eff[0..neff-1] (at most
 * IA_GROUND_MAX_CHAIN with rotation channels) are moved by iters
 * Gauss-Newton steps (rot <- rot exp(w)) so that the effectors' origins
 * reach target[] (world); residuals and levers in units of scale (e.g.
 * the leg's length), lambda the damping (scale units per radian).  The
 * other nodes and every translation are left.  IA_ERR_ARG for an
 * effector not below top; the solve's statuses.  About 7 KB of stack
 * (the whole body's forward kinematics). */
ia_status ia_ground_ik(const ia_skeleton *s, ia_pose *p, int top, const int *eff, const ia_vec3 *target,
                       int neff, ia_fix scale, ia_fix lambda, int iters);

/* ------------------------------------------------------------------------
 * Heading restarts for the keyframe fit (core section 24).  A body seen
 * from the hips up projects nearly alike with the trunk turned about the
 * vertical (and an arm flipped in depth), and the fit keeps the heading
 * its start has; so the start is turned to several headings and each
 * fitted.
 * ---------------------------------------------------------------------- */
/* The pelvis: the root, or the first node below it with more than one
 * child, down a chain of single children (-1 for an empty skeleton). */
int ia_pose_pelvis(const ia_skeleton *s);
/* in turned by angle radians about the vertical (+Y) through node's world
 * position (node out of range: the root): the root's rotation and
 * position change, nothing else.  out may be in. */
void ia_pose_turn(const ia_skeleton *s, const ia_pose *in, int node, ia_fix angle, ia_pose *out);
/* ia_fit_pose_prior (pr may be NULL) from init turned about the pelvis by
 * k 360/turns degrees, k = 0 .. turns-1 (k = 0: init itself), the fit of
 * the lowest RMS reprojection error kept in out (not init) and its
 * figures in rep; *chosen (may be NULL) gets its k; each (may be NULL,
 * turns entries) every start's figures, iters -1 for a start that failed.
 * turns = 1 is ia_fit_pose_prior itself, bit for bit.  A turned start with
 * an observed node behind the camera is skipped; turns in 1..360, else
 * IA_ERR_ARG.  Returns the kept fit's status (IA_OK or IA_ERR_NOCONV),
 * or the first start's error.  The same work area as ia_fit_pose; one
 * pose on the stack besides its own (about 3 KB with the default
 * INVANIM_MAX_JOINTS).  turns times the cost of one fit. */
ia_status ia_fit_pose_turns(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                            const ia_pose *init, const ia_fit_params *p, const ia_pose_prior *pr, int turns,
                            void *work, size_t work_bytes, ia_pose *out, ia_fit_report *rep, int *chosen,
                            ia_fit_report *each);

/* ------------------------------------------------------------------------
 * Size tolerance for flow models (core section 25).  With magnitude
 * channels a flow trajectory's score mixes its shape (the KL axes,
 * centred and scaled) with its size (the same axes unscaled), and a
 * performer who moves twice as far scores as far out as a different
 * action.  With size_band > 0 (invanim learn --size-band B) the match
 * scores the shape alone, and the size is judged on its own as a ratio:
 * a class whose training sizes, widened B times each way, do not hold the
 * clip's size is no candidate (its distance IA_FIX_MAX), so a clip is
 * named by shape among the classes of its size, and rejected when none
 * is.  Models without it read and score as before.
 * ---------------------------------------------------------------------- */
/* The dims a model's match scores: match.shape with a size band, else dim. */
int ia_rec_score_dim(const ia_rec_model *m);
/* The size of n points of dim values (row stride `stride`): the RMS over
 * the points of the distance of dims from..dim-1 to their mean (0 when
 * from >= dim or n < 1). */
ia_fix ia_rec_size(const ia_fix *p, int n, int dim, int stride, int from);
/* Each class's smallest and largest template size into min_size, max_size
 * (the negative class's too; it is never gated). */
void ia_rec_compute_sizes(ia_rec_model *m);
/* best[] (one per class) set to IA_FIX_MAX for each class whose size band
 * does not hold t's size (the negative class kept); nothing without a
 * size band. */
void ia_rec_size_filter(const ia_rec_model *m, const ia_rec_traj *t, ia_fix *best);

#ifdef __cplusplus
}
#endif
#endif /* INVANIM_H */
