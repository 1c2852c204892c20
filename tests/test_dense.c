/*
 * tests/test_dense.c - dense linear algebra: Cholesky, LDL^T, damped least
 * squares, symmetric Jacobi eigen decomposition.
 *
 * Truth, in decreasing strength:
 *  - closed forms: diagonal matrices, the tridiagonal (-1, 2, -1) matrix
 *    (Cholesky factor l_jj = sqrt((j+2)/(j+1)), l_j+1,j = -sqrt((j+1)/(j+2)),
 *    eigenvalues 2 - 2 cos(k pi / (n+1))), Q diag(lambda) Q^T with a known
 *    spectrum, 2x2 eigen problems, 1- and 2-unknown damped least squares;
 *  - rigorous a-posteriori bounds: every test matrix and right-hand side is
 *    put on a grid both builds represent exactly (2^-16 below 256, coarser
 *    above), so A, b are known exactly here, and the rounding model of the
 *    build (fixed: every stored result off by <= 2^-17 absolute; float: by
 *    <= 2^-24 relative, double accumulation) gives an elementwise bound on
 *    |A - L L^T| (resp. |A - L D L^T|) and on |A x - b| from the returned
 *    factor and solution alone; the forward error is then bounded by
 *    |A^-1|_inf times the residual bound (A^-1 from a double-precision
 *    Gauss-Jordan written here);
 *  - a double-precision reference (Gauss with partial pivoting, cyclic
 *    Jacobi) written here;
 *  - the float build through ORACLE (float records, fixed compares).
 * Ill-conditioned input (Hilbert matrices, rank-deficient matrices) must
 * give IA_ERR_ILLCOND / IA_ERR_SINGULAR or an accurate answer.
 */
#include "test.h"

#include <stdint.h>

#define NMAX INVANIM_MAX_DOF
#define PI 3.14159265358979323846

#ifdef INVANIM_FLOAT
#define RND_ABS 0.0
#define RND_REL (1.0 / 16777216.0) /* half an ulp of float, relative */
#define ULP 0.0
#else
#define RND_ABS (0.5 / 65536.0) /* half an ulp of Q16.16, absolute */
#define RND_REL 0.0
#define ULP (1.0 / 65536.0)
#endif
/* Bound on the rounding error of one stored result of magnitude v. */
static double rnd(double v) { return RND_ABS + RND_REL * fabs(v); }
/* Slack for what the model leaves out: double accumulation (2^-53 per
 * term) and the 2^-45 pre-shift of the fixed division. */
#define SLACK 1.001

/* ---------------------------------------------------------------------
 * Deterministic inputs on a grid both builds hold exactly
 * ------------------------------------------------------------------- */
static uint32_t rng_s = 0x2545F491u;
static uint32_t rng_u32(void)
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 17;
    rng_s ^= rng_s << 5;
    return rng_s;
}
static double rng_sym(void) { return (rng_u32() >> 8) * (2.0 / 16777216.0) - 1.0; }

/* Grid 2^-16 for |v| < 256 (24 significant bits: exact in float too),
 * 2^-8 below 65536. */
static double quant(double v)
{
    double g = fabs(v) < 255.0 ? 65536.0 : 256.0;
    return floor(v * g + 0.5) / g;
}

static ia_fix F[NMAX * NMAX], F2[NMAX * NMAX], FV[NMAX * NMAX];
static ia_fix fb[NMAX], fx[NMAX], fw[NMAX * NMAX + NMAX];
static double A[NMAX * NMAX], Ainv[NMAX * NMAX], L[NMAX * NMAX], V[NMAX * NMAX];
static double Q[NMAX * NMAX], T[NMAX * NMAX];
static double b[NMAX], x[NMAX], w[NMAX], tmp[NMAX], lam[NMAX];

static double fd(ia_fix v) { return ia_fix_to_double(v); }
static ia_fix df(double v) { return ia_fix_from_double(v); }

static void to_fix(const double *a, ia_fix *f, int cnt)
{
    int i;
    for (i = 0; i < cnt; i++) f[i] = df(a[i]);
}

static double norm_inf(const double *a, int n)
{
    double m = 0;
    int i, j;
    for (i = 0; i < n; i++) {
        double s = 0;
        for (j = 0; j < n; j++) s += fabs(a[i * n + j]);
        if (s > m) m = s;
    }
    return m;
}
static double norm_fro(const double *a, int n)
{
    double s = 0;
    int i;
    for (i = 0; i < n * n; i++) s += a[i] * a[i];
    return sqrt(s);
}
static double vmax_abs(const double *v, int n)
{
    double m = 0;
    int i;
    for (i = 0; i < n; i++) m = fabs(v[i]) > m ? fabs(v[i]) : m;
    return m;
}

/* Random orthogonal Q: a product of three Householder reflections. */
static void make_q(double *q, int n)
{
    int h, i, k;
    double v[NMAX];
    for (i = 0; i < n * n; i++) q[i] = (i % (n + 1)) == 0 ? 1.0 : 0.0;
    for (h = 0; h < 3; h++) {
        double vv = 0;
        for (i = 0; i < n; i++) { v[i] = rng_sym(); vv += v[i] * v[i]; }
        if (vv == 0) continue;
        for (i = 0; i < n; i++) { /* q <- q (I - 2 v v^T / vv) */
            double d = 0;
            for (k = 0; k < n; k++) d += q[i * n + k] * v[k];
            for (k = 0; k < n; k++) q[i * n + k] -= 2.0 * d * v[k] / vv;
        }
    }
}

/* A = quant(Q diag(l) Q^T), exactly symmetric. */
static void make_spectral(double *a, int n, const double *l)
{
    int i, j, k;
    make_q(Q, n);
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++) {
            double s = 0;
            for (k = 0; k < n; k++) s += Q[i * n + k] * l[k] * Q[j * n + k];
            a[i * n + j] = a[j * n + i] = quant(s);
        }
}

/* Double references ---------------------------------------------------- */

/* Gauss-Jordan inverse with partial pivoting; 0 if singular. */
static int ref_inverse(const double *a, double *inv, int n)
{
    int i, j, k;
    for (i = 0; i < n * n; i++) { T[i] = a[i]; inv[i] = (i % (n + 1)) == 0 ? 1.0 : 0.0; }
    for (k = 0; k < n; k++) {
        int p = k;
        double piv;
        for (i = k + 1; i < n; i++)
            if (fabs(T[i * n + k]) > fabs(T[p * n + k])) p = i;
        if (T[p * n + k] == 0) return 0;
        for (j = 0; j < n; j++) {
            double t = T[k * n + j]; T[k * n + j] = T[p * n + j]; T[p * n + j] = t;
            t = inv[k * n + j]; inv[k * n + j] = inv[p * n + j]; inv[p * n + j] = t;
        }
        piv = T[k * n + k];
        for (j = 0; j < n; j++) { T[k * n + j] /= piv; inv[k * n + j] /= piv; }
        for (i = 0; i < n; i++) {
            double f;
            if (i == k) continue;
            f = T[i * n + k];
            if (f == 0) continue;
            for (j = 0; j < n; j++) { T[i * n + j] -= f * T[k * n + j]; inv[i * n + j] -= f * inv[k * n + j]; }
        }
    }
    return 1;
}

static void matvec(const double *a, const double *v, double *out, int n)
{
    int i, j;
    for (i = 0; i < n; i++) {
        double s = 0;
        for (j = 0; j < n; j++) s += a[i * n + j] * v[j];
        out[i] = s;
    }
}

/* Cyclic Jacobi in double, eigenvalues sorted decreasing, vectors columns. */
static void ref_jacobi(const double *a0, int n, double *ev, double *vec)
{
    int i, p, q, r, sweep;
    double fro;
    for (i = 0; i < n * n; i++) { T[i] = a0[i]; vec[i] = (i % (n + 1)) == 0 ? 1.0 : 0.0; }
    fro = norm_fro(T, n);
    for (sweep = 0; sweep < 100; sweep++) {
        double off = 0;
        for (p = 0; p < n; p++)
            for (q = p + 1; q < n; q++) off += T[p * n + q] * T[p * n + q];
        if (sqrt(off) <= 1e-17 * fro) break;
        for (p = 0; p < n; p++)
            for (q = p + 1; q < n; q++) {
                double apq = T[p * n + q], th, t, c, s;
                if (apq == 0) continue;
                th = (T[q * n + q] - T[p * n + p]) / (2 * apq);
                t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1));
                c = 1 / sqrt(t * t + 1);
                s = t * c;
                for (r = 0; r < n; r++) { /* A <- A G, then G^T A */
                    double xp = T[r * n + p], xq = T[r * n + q];
                    T[r * n + p] = c * xp - s * xq;
                    T[r * n + q] = s * xp + c * xq;
                }
                for (r = 0; r < n; r++) {
                    double xp = T[p * n + r], xq = T[q * n + r];
                    T[p * n + r] = c * xp - s * xq;
                    T[q * n + r] = s * xp + c * xq;
                }
                for (r = 0; r < n; r++) {
                    double xp = vec[r * n + p], xq = vec[r * n + q];
                    vec[r * n + p] = c * xp - s * xq;
                    vec[r * n + q] = s * xp + c * xq;
                }
            }
    }
    for (i = 0; i < n; i++) ev[i] = T[i * n + i];
    for (i = 0; i < n; i++) { /* selection sort */
        int best = i, j;
        for (j = i + 1; j < n; j++)
            if (ev[j] > ev[best]) best = j;
        if (best != i) {
            double t = ev[i]; ev[i] = ev[best]; ev[best] = t;
            for (r = 0; r < n; r++) {
                t = vec[r * n + i]; vec[r * n + i] = vec[r * n + best]; vec[r * n + best] = t;
            }
        }
    }
}

/* Measured worst errors, printed at the end. */
static double worst_chol_fwd, worst_ldlt_fwd, worst_dls_fwd, worst_eval, worst_evec_res,
    worst_orth, worst_chol_res_ratio, worst_ldlt_res_ratio, worst_eval_small, worst_evec;
static double upd(double *w_, double v) { if (v > *w_) *w_ = v; return v; }

/* ---------------------------------------------------------------------
 * Rounding-model bounds
 * ------------------------------------------------------------------- */

/* Cholesky: l_ij = round(v / l_jj) with v = a_ij - sum l_ik l_jk exact, so
 * (L L^T - A)_ij = l_jj * delta_ij; l_jj = round(sqrt(s)) gives
 * |l_jj^2 - s| <= 2 l_jj rnd + rnd^2.  E[] gets the elementwise bound. */
static int check_chol_backward(const double *a, const double *l, int n, double *E, const char *what)
{
    int i, j, k, bad = 0;
    double worst = 0;
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++) {
            double s = 0, bound;
            for (k = 0; k <= j; k++) s += l[i * n + k] * l[j * n + k];
            if (i == j) bound = 2 * l[j * n + j] * rnd(l[j * n + j]) + rnd(l[j * n + j]) * rnd(l[j * n + j]);
            else bound = fabs(l[j * n + j]) * rnd(l[i * n + j]);
            bound = bound * SLACK + 1e-300;
            E[i * n + j] = E[j * n + i] = bound;
            if (fabs(s - a[i * n + j]) > bound) bad++;
            if (fabs(s - a[i * n + j]) / bound > worst) worst = fabs(s - a[i * n + j]) / bound;
        }
    CHECK_MSG(bad == 0, "%s: |L L^T - A| above the rounding bound at %d entries (worst %.3g x)", what, bad, worst);
    return bad == 0;
}

/* LDL^T, row i computed as v_ij = a_ij - sum_k<j l_jk c_ik with the
 * rounded Crout values c_ik = round(v_ik), l_ik = round(v_ik / d_k):
 * (L D L^T - A)_ij <= |d_j| rnd(l_ij) + sum_k |l_jk| (rnd(c_ik) +
 * |d_k| rnd(l_ik)); diagonal rnd(d_j) + the same sum. */
static int check_ldlt_backward(const double *a, const double *ld, int n, double *E, const char *what)
{
    int i, j, k, bad = 0;
    double worst = 0;
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++) {
            double s = 0, bound = 0, dj = ld[j * n + j];
            for (k = 0; k < j; k++) {
                double lik = ld[i * n + k], ljk = ld[j * n + k], dk = ld[k * n + k];
                s += lik * ljk * dk;
                bound += fabs(ljk) * (rnd(lik * dk) + fabs(dk) * rnd(lik));
            }
            if (i == j) { s += dj; bound += rnd(dj); }
            else { s += ld[i * n + j] * dj; bound += fabs(dj) * rnd(ld[i * n + j]); }
            bound = bound * SLACK + 1e-300;
            E[i * n + j] = E[j * n + i] = bound;
            if (fabs(s - a[i * n + j]) > bound) bad++;
            if (fabs(s - a[i * n + j]) / bound > worst) worst = fabs(s - a[i * n + j]) / bound;
        }
    CHECK_MSG(bad == 0, "%s: |L D L^T - A| above the rounding bound at %d entries (worst %.3g x)", what, bad, worst);
    return bad == 0;
}

/* Residual bound of the two triangular solves with factor l (y = L^T x):
 * A x - b = E x + L (L^T x - y) + (L y - b), each solve step's rounding
 * scaled by the pivot it was divided by. */
static void chol_resid_bound(const double *l, const double *E, const double *xs, int n, double *rb)
{
    int i, j;
    for (i = 0; i < n; i++) { /* y = L^T x */
        double s = 0;
        for (j = i; j < n; j++) s += l[j * n + i] * xs[j];
        tmp[i] = s;
    }
    for (i = 0; i < n; i++) {
        double s = l[i * n + i] * rnd(tmp[i]);
        for (j = 0; j < n; j++) s += E[i * n + j] * fabs(xs[j]);
        for (j = 0; j <= i; j++) s += fabs(l[i * n + j]) * l[j * n + j] * rnd(xs[j]);
        rb[i] = s * SLACK + 1e-300;
    }
}

/* LDL^T solve: y = L^-1 b, z = D^-1 y, x = L^-T z (unit L):
 * A x - b = E x + L D (L^T x - z) + L (D z - y) + (L y - b). */
static void ldlt_resid_bound(const double *ld, const double *E, const double *xs, int n, double *rb)
{
    int i, j;
    double z[NMAX], y[NMAX];
    for (i = 0; i < n; i++) { /* z = L^T x, y = D z */
        double s = xs[i];
        for (j = i + 1; j < n; j++) s += ld[j * n + i] * xs[j];
        z[i] = s;
        y[i] = s * ld[i * n + i];
    }
    for (i = 0; i < n; i++) {
        double s = rnd(y[i]);
        for (j = 0; j < n; j++) s += E[i * n + j] * fabs(xs[j]);
        for (j = 0; j <= i; j++) {
            double lij = j == i ? 1.0 : fabs(ld[i * n + j]), dj = fabs(ld[j * n + j]);
            s += lij * (dj * rnd(xs[j]) + dj * rnd(z[j]) + (j < i ? rnd(y[j]) : 0));
        }
        rb[i] = s * SLACK + 1e-300;
    }
}

/* Given the residual bound rb, check |A x - b| <= rb elementwise and the
 * forward error against the exact solution (A^-1 b in double) <=
 * |A^-1| rb.  Returns the forward error. */
static double check_solution(const double *a, const double *bb, const double *xs, const double *rb,
                             int n, const char *what, double *worst_fwd, double *worst_ratio)
{
    int i, j, bad = 0;
    double r[NMAX], fwd = 0, fbound = 0, ratio = 0;
    matvec(a, xs, r, n);
    for (i = 0; i < n; i++) {
        r[i] -= bb[i];
        if (fabs(r[i]) > rb[i]) bad++;
        if (fabs(r[i]) / rb[i] > ratio) ratio = fabs(r[i]) / rb[i];
    }
    CHECK_MSG(bad == 0, "%s: residual above its rounding bound at %d rows (worst %.3g x)", what, bad, ratio);
    upd(worst_ratio, ratio);
    for (i = 0; i < n; i++) {
        double xe = 0, fb_ = 0;
        for (j = 0; j < n; j++) { xe += Ainv[i * n + j] * bb[j]; fb_ += fabs(Ainv[i * n + j]) * rb[j]; }
        x[i] = xe;
        if (fabs(xs[i] - xe) > fwd) fwd = fabs(xs[i] - xe);
        if (fb_ > fbound) fbound = fb_;
        CHECK_MSG(fabs(xs[i] - xe) <= fb_ * 1.01 + 1e-12 * fabs(xe),
                  "%s: x[%d] = %.9g, exact %.9g, bound %.3g", what, i, xs[i], xe, fb_);
    }
    upd(worst_fwd, fwd / fmax(vmax_abs(x, n), 1e-300)); /* relative */
    return fbound;
}

/* ---------------------------------------------------------------------
 * Cholesky / LDL^T / solves on one matrix (in A, exact), rhs b (exact)
 * ------------------------------------------------------------------- */
static void fixvec_to_double(const ia_fix *f, double *d, int n)
{
    int i;
    for (i = 0; i < n; i++) d[i] = fd(f[i]);
}

/* Factor + solve with Cholesky; returns the status.  With oracle_key the
 * first entries of x go to the oracle (only for systems both builds must
 * solve). */
static ia_status run_chol(int n, const char *what, const char *oracle_key)
{
    ia_status st;
    int i;
    static double Eb[NMAX * NMAX];
    double xs[NMAX], rb[NMAX], fbound;
    to_fix(A, F, n * n);
    st = ia_chol_factor(F, n);
    if (st != IA_OK) return st;
    for (i = 0; i < n * n; i++) L[i] = (i % n) <= (i / n) ? fd(F[i]) : 0.0;
    check_chol_backward(A, L, n, Eb, what);
    to_fix(b, fb, n);
    CHECK_EQ_INT(ia_chol_solve(F, n, fb, fx), IA_OK);
    fixvec_to_double(fx, xs, n);
    chol_resid_bound(L, Eb, xs, n, rb);
    CHECK(ref_inverse(A, Ainv, n));
    fbound = check_solution(A, b, xs, rb, n, what, &worst_chol_fwd, &worst_chol_res_ratio);
    /* b and x may alias: the same answer in place. */
    CHECK_EQ_INT(ia_chol_solve(F, n, fb, fb), IA_OK);
    CHECK(memcmp(fb, fx, (size_t)n * sizeof fb[0]) == 0);
    if (oracle_key) {
        char key[96];
        for (i = 0; i < n && i < 4; i++) {
            snprintf(key, sizeof key, "%s.x%d", oracle_key, i);
            /* fixed's rigorous forward bound plus float's (same model,
             * 2^-24 relative: kappa * 2^-22 |x| covers it). */
            ORACLE(key, xs[i], fbound * 1.01 + norm_inf(A, n) * norm_inf(Ainv, n) * vmax_abs(xs, n) / 4194304.0);
        }
    }
    return st;
}

static ia_status run_ldlt(int n, const char *what, const char *oracle_key)
{
    ia_status st;
    int i;
    static double Eb[NMAX * NMAX], LD[NMAX * NMAX];
    double xs[NMAX], rb[NMAX], fbound;
    to_fix(A, F, n * n);
    st = ia_ldlt_factor(F, n);
    if (st != IA_OK) return st;
    for (i = 0; i < n * n; i++) LD[i] = (i % n) <= (i / n) ? fd(F[i]) : 0.0;
    check_ldlt_backward(A, LD, n, Eb, what);
    to_fix(b, fb, n);
    CHECK_EQ_INT(ia_ldlt_solve(F, n, fb, fx), IA_OK);
    fixvec_to_double(fx, xs, n);
    ldlt_resid_bound(LD, Eb, xs, n, rb);
    CHECK(ref_inverse(A, Ainv, n));
    fbound = check_solution(A, b, xs, rb, n, what, &worst_ldlt_fwd, &worst_ldlt_res_ratio);
    CHECK_EQ_INT(ia_ldlt_solve(F, n, fb, fb), IA_OK);
    CHECK(memcmp(fb, fx, (size_t)n * sizeof fb[0]) == 0);
    if (oracle_key) {
        char key[96];
        for (i = 0; i < n && i < 4; i++) {
            snprintf(key, sizeof key, "%s.x%d", oracle_key, i);
            ORACLE(key, xs[i], fbound * 1.01 + norm_inf(A, n) * norm_inf(Ainv, n) * vmax_abs(xs, n) / 4194304.0);
        }
    }
    return st;
}

static void random_rhs(int n, double scale)
{
    int i;
    for (i = 0; i < n; i++) b[i] = quant(scale * rng_sym());
}

/* Sizes tried, those up to INVANIM_MAX_DOF (a small-board option set has
 * fewer); filled by init_sizes(). */
static const int all_sizes[] = {1, 2, 3, 4, 5, 7, 8, 12, 16, 24, 33, 48, 64, 95, NMAX};
static int sizes[sizeof all_sizes / sizeof all_sizes[0]];
static int nsizes;
#define NSIZES nsizes
static void init_sizes(void)
{
    size_t i;
    for (i = 0; i < sizeof all_sizes / sizeof all_sizes[0]; i++)
        if (all_sizes[i] <= NMAX) sizes[nsizes++] = all_sizes[i];
}

/* ---------------------------------------------------------------------
 * Tests
 * ------------------------------------------------------------------- */
static void test_args(void)
{
    ia_fix a4[4] = {IA_FIX_ONE, 0, 0, IA_FIX_ONE}, v2[2] = {0, 0}, e2[2], ev4[4];
    static ia_fix big[(NMAX + 1) * (NMAX + 1)];
    CHECK_EQ_INT(ia_chol_factor(NULL, 2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_chol_factor(a4, 0), IA_ERR_ARG);
    CHECK_EQ_INT(ia_chol_factor(a4, -3), IA_ERR_ARG);
    CHECK_EQ_INT(ia_chol_factor(big, NMAX + 1), IA_ERR_CAPACITY);
    CHECK_EQ_INT(ia_chol_solve(NULL, 2, v2, v2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_chol_solve(a4, 2, NULL, v2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_chol_solve(a4, 2, v2, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_chol_solve(a4, 0, v2, v2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_chol_solve(big, NMAX + 1, v2, v2), IA_ERR_CAPACITY);
    CHECK_EQ_INT(ia_ldlt_factor(NULL, 2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_ldlt_factor(a4, 0), IA_ERR_ARG);
    CHECK_EQ_INT(ia_ldlt_factor(big, NMAX + 1), IA_ERR_CAPACITY);
    CHECK_EQ_INT(ia_ldlt_solve(NULL, 2, v2, v2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_ldlt_solve(a4, 2, NULL, v2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_ldlt_solve(a4, 2, v2, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_ldlt_solve(a4, -1, v2, v2), IA_ERR_ARG);
    CHECK_EQ_INT(ia_ldlt_solve(big, NMAX + 1, v2, v2), IA_ERR_CAPACITY);
    CHECK_EQ_INT(ia_dls_solve(NULL, 2, 2, v2, 0, e2, fw), IA_ERR_ARG);
    CHECK_EQ_INT(ia_dls_solve(a4, 2, 2, NULL, 0, e2, fw), IA_ERR_ARG);
    CHECK_EQ_INT(ia_dls_solve(a4, 2, 2, v2, 0, NULL, fw), IA_ERR_ARG);
    CHECK_EQ_INT(ia_dls_solve(a4, 2, 2, v2, 0, e2, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_dls_solve(a4, 0, 2, v2, 0, e2, fw), IA_ERR_ARG);
    CHECK_EQ_INT(ia_dls_solve(a4, 2, 0, v2, 0, e2, fw), IA_ERR_ARG);
    CHECK_EQ_INT(ia_dls_solve(big, 1, NMAX + 1, v2, 0, e2, fw), IA_ERR_CAPACITY);
    CHECK_EQ_INT(ia_sym_eigen(NULL, 2, e2, ev4, 0), IA_ERR_ARG);
    CHECK_EQ_INT(ia_sym_eigen(a4, 2, NULL, ev4, 0), IA_ERR_ARG);
    CHECK_EQ_INT(ia_sym_eigen(a4, 2, e2, NULL, 0), IA_ERR_ARG);
    CHECK_EQ_INT(ia_sym_eigen(a4, 0, e2, ev4, 0), IA_ERR_ARG);
    CHECK_EQ_INT(ia_sym_eigen(a4, 2, e2, ev4, -1), IA_ERR_ARG);
    CHECK_EQ_INT(ia_sym_eigen(big, NMAX + 1, e2, ev4, 0), IA_ERR_CAPACITY);
    /* A factor with a non-positive pivot is refused by the solves. */
    a4[3] = 0;
    CHECK_EQ_INT(ia_chol_solve(a4, 2, v2, e2), IA_ERR_SINGULAR);
    CHECK_EQ_INT(ia_ldlt_solve(a4, 2, v2, e2), IA_ERR_SINGULAR);
    CHECK(strcmp(ia_strerror(IA_ERR_ILLCOND), "ill-conditioned system") == 0);
}

/* Diagonal: L = sqrt(D) and x = b / d in closed form. */
static void test_diagonal(void)
{
    int si, n, i;
    for (si = 0; si < NSIZES; si++) {
        char key[64];
        n = sizes[si];
        memset(A, 0, sizeof(double) * (size_t)n * n);
        for (i = 0; i < n; i++) A[i * n + i] = quant(0.25 + 4.0 * (rng_u32() >> 8) / 16777216.0);
        random_rhs(n, 2.0);
        snprintf(key, sizeof key, "diag%d", n);
        CHECK_EQ_INT(run_chol(n, key, NULL), IA_OK);
        for (i = 0; i < n; i++) {
            double d = A[i * n + i];
            /* l_ii = round(sqrt(d)): half an ulp (float: relative). */
            CHECK_NEAR(L[i * n + i], sqrt(d), rnd(sqrt(d)) * SLACK);
            /* x = round(round(b / sqrt d) / sqrt d'): two roundings of
             * quotients by l >= 0.5, plus l's own rounding. */
            CHECK_NEAR(fd(fx[i]), b[i] / d,
                       (rnd(b[i] / sqrt(d)) / sqrt(d) + rnd(b[i] / d) +
                        2 * fabs(b[i] / d) * rnd(sqrt(d)) / sqrt(d)) * 1.01);
        }
        CHECK_EQ_INT(run_ldlt(n, key, NULL), IA_OK);
        for (i = 0; i < n; i++) CHECK(F[i * n + i] == df(A[i * n + i])); /* d = a exactly */
    }
}

/* Tridiagonal (-1, 2, -1): closed-form factor, kappa ~ 0.4 (n+1)^2. */
static void test_tridiag_solve(void)
{
    int si, n, i;
    for (si = 0; si < NSIZES; si++) {
        char key[64];
        double worst = 0;
        n = sizes[si];
        memset(A, 0, sizeof(double) * (size_t)n * n);
        for (i = 0; i < n; i++) {
            A[i * n + i] = 2;
            if (i) A[i * n + i - 1] = A[(i - 1) * n + i] = -1;
        }
        random_rhs(n, 1.0);
        snprintf(key, sizeof key, "tri%d", n);
        CHECK_EQ_INT(run_chol(n, key, key), IA_OK);
        {
            /* First-order error recursion of the closed form (rigorous up
             * to SLACK): l_j+1,j = -1 / l_jj carries e_jj / l_jj^2 plus its
             * rounding; l_j+1,j+1 = sqrt(2 - l^2) carries |l| / l' times
             * that plus its rounding.  The contraction factor tends to 1,
             * so the bound grows with n. */
            double ed = rnd(sqrt(2.0)), el = 0, bound = ed, wl = 0;
            for (i = 0; i < n; i++) {
                double ld = sqrt((i + 2.0) / (i + 1.0)), lo = -sqrt((double)i / (i + 1.0));
                if (i) {
                    double lprev = sqrt((i + 1.0) / i);
                    el = ed / (lprev * lprev) + rnd(lo);
                    ed = fabs(lo) / ld * el + rnd(ld);
                    bound = fmax(bound, fmax(ed, el));
                    wl = fmax(wl, fabs(L[i * n + i - 1] - lo));
                }
                worst = fmax(worst, fmax(wl, fabs(L[i * n + i] - ld)));
            }
            CHECK_MSG(worst <= bound * 1.01, "tri%d closed-form factor error %.3g > %.3g", n, worst, bound);
        }
        snprintf(key, sizeof key, "tri%d.ldlt", n);
        CHECK_EQ_INT(run_ldlt(n, key, key), IA_OK);
        worst = 0;
        {
            /* d_j = (j+2)/(j+1), l_j+1,j = -(j+1)/(j+2) = -1/d_j; c = -1
             * exactly, so d_j+1 = 2 + l_j+1,j carries l's error plus one
             * rounding, l carries e_d / d_j^2 plus one. */
            double ed = 0, el, bound = 0;
            for (i = 0; i < n; i++) {
                double dd = (i + 2.0) / (i + 1.0);
                if (i) {
                    double dp = (i + 1.0) / i;
                    el = ed / (dp * dp) + rnd(1.0 / dp);
                    ed = el + rnd(dd);
                    bound = fmax(bound, fmax(el, ed));
                    worst = fmax(worst, fabs(fd(F[i * n + i - 1]) + 1.0 / dp));
                }
                worst = fmax(worst, fabs(fd(F[i * n + i]) - dd));
            }
            CHECK_MSG(worst <= bound * 1.01 + 1e-300, "tri%d closed-form LDL^T error %.3g > %.3g", n, worst, bound);
        }
    }
}

/* Q diag Q^T SPD / indefinite with chosen spectra. */
static void test_spectral_solve(void)
{
    static const struct { double lo, hi; int neg; } sp[] = {
        {1, 2, 0}, {0.1, 10, 0}, {0.01, 1, 0}, {10, 1000, 0}, {1, 4, 1}, {0.5, 20, 1}};
    int c, si, i;
    for (c = 0; c < (int)(sizeof sp / sizeof sp[0]); c++) {
        for (si = 0; si < NSIZES; si++) {
            int n = sizes[si];
            char key[64];
            ia_status st;
            for (i = 0; i < n; i++) {
                double t = n > 1 ? (double)i / (n - 1) : 0.5;
                lam[i] = sp[c].lo * pow(sp[c].hi / sp[c].lo, t);
                if (sp[c].neg && (i % 3) == 1) lam[i] = -lam[i];
            }
            make_spectral(A, n, lam);
            random_rhs(n, sp[c].hi > 100 ? 100.0 : 1.0);
            snprintf(key, sizeof key, "spec%d.%d", c, n);
            if (!sp[c].neg) {
                st = run_chol(n, key, key);
                CHECK_MSG(st == IA_OK, "%s: cholesky status %d", key, st);
            } else {
                CHECK_EQ_INT(ia_chol_factor((to_fix(A, F, n * n), F), n), n == 1 ? IA_OK : IA_ERR_SINGULAR);
            }
            snprintf(key, sizeof key, "spec%d.%d.ldlt", c, n);
            st = run_ldlt(n, key, NULL);
            /* Without pivoting an indefinite matrix may hit a small pivot:
             * then ILLCOND is the right answer; definite ones never do. */
            CHECK_MSG(st == IA_OK || (sp[c].neg && st == IA_ERR_ILLCOND), "%s: ldlt status %d", key, st);
        }
    }
}

/* Hilbert matrices, kappa 1.9e1 .. 1.6e13: IA_ERR_ILLCOND / SINGULAR, or a
 * solution accurate to 1% (fixed) / 0.1% (float) relative. */
static void test_hilbert(void)
{
    int n, i, j;
#ifdef INVANIM_FLOAT
    const double acc = 1e-3;
#else
    const double acc = 1e-2;
#endif
    int var;
#ifdef INVANIM_FLOAT
    const int nvar = 2; /* also Hilbert rounded to float (kappa as the real one) */
#else
    const int nvar = 1;
#endif
    for (var = 0; var < nvar; var++)
    for (n = 2; n <= 12; n++) {
        ia_status st;
        double err = 0, xn;
        char key[32];
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++)
                A[i * n + j] = var ? (double)(float)(1.0 / (i + j + 1)) : quant(1.0 / (i + j + 1));
        for (i = 0; i < n; i++) b[i] = quant(1.0);
        CHECK(ref_inverse(A, Ainv, n));
        snprintf(key, sizeof key, "hilbert%d", n);
        matvec(Ainv, b, x, n);
        xn = vmax_abs(x, n);
        to_fix(A, F, n * n);
        to_fix(b, fb, n);
        st = ia_chol_factor(F, n);
        if (st == IA_OK) st = ia_chol_solve(F, n, fb, fx);
        if (st == IA_OK) {
            for (i = 0; i < n; i++) err = fmax(err, fabs(fd(fx[i]) - x[i]));
            CHECK_MSG(err <= acc * xn, "%s: cholesky accepted, relative error %.3g", key, err / xn);
        } else {
            CHECK_MSG(st == IA_ERR_ILLCOND || st == IA_ERR_SINGULAR || st == IA_ERR_OVERFLOW,
                      "%s: status %d", key, st);
        }
        printf("  hilbert%s n=%2d kappa_inf %.2g: cholesky %s", var ? "(float-rounded)" : "(2^-16 grid)", n, norm_inf(A, n) * norm_inf(Ainv, n),
               st == IA_OK ? "ok" : ia_strerror(st));
        if (st == IA_OK) printf(" (rel err %.2g)", err / xn);
        to_fix(A, F, n * n);
        err = 0;
        st = ia_ldlt_factor(F, n);
        if (st == IA_OK) st = ia_ldlt_solve(F, n, fb, fx);
        if (st == IA_OK) {
            for (i = 0; i < n; i++) err = fmax(err, fabs(fd(fx[i]) - x[i]));
            CHECK_MSG(err <= acc * xn, "%s: ldlt accepted, relative error %.3g", key, err / xn);
        } else {
            CHECK_MSG(st == IA_ERR_ILLCOND || st == IA_ERR_SINGULAR || st == IA_ERR_OVERFLOW,
                      "%s: ldlt status %d", key, st);
        }
        printf(", ldlt %s", st == IA_OK ? "ok" : ia_strerror(st));
        if (st == IA_OK) printf(" (rel err %.2g)", err / xn);
        printf("\n");
    }
}

static void test_singular(void)
{
    int n, i, j;
    ia_fix m2[4];
    /* Exactly singular integer matrices: the pivot cancels exactly. */
    for (n = 2; n <= 12; n++) {
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) A[i * n + j] = (double)((i % 4) + 1) * ((j % 4) + 1); /* v v^T */
        to_fix(A, F, n * n);
        CHECK_EQ_INT(ia_chol_factor(F, n), IA_ERR_SINGULAR);
        to_fix(A, F, n * n);
        CHECK_EQ_INT(ia_ldlt_factor(F, n), IA_ERR_SINGULAR);
    }
    /* Rank n-1 exactly: A = B B^T, B n x (n-1) with entries k/16, |k| <= 8:
     * every entry is a multiple of 2^-8 below 256, exact in both builds.
     * Rounding makes the last pivot tiny of either sign: singular or
     * flagged, never OK. */
    for (n = 2; n <= NMAX; n += n < 8 ? 1 : 29) {
        static double B[NMAX * NMAX];
        int k;
        for (i = 0; i < n * (n - 1); i++) B[i] = ((int)(rng_u32() % 17) - 8) / 16.0;
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                double s = 0;
                for (k = 0; k < n - 1; k++) s += B[i * (n - 1) + k] * B[j * (n - 1) + k];
                A[i * n + j] = s;
            }
        to_fix(A, F, n * n);
        i = ia_chol_factor(F, n);
        CHECK_MSG(i == IA_ERR_SINGULAR || i == IA_ERR_ILLCOND, "rank-deficient n=%d: chol %d", n, i);
        to_fix(A, F, n * n);
        i = ia_ldlt_factor(F, n);
        CHECK_MSG(i == IA_ERR_SINGULAR || i == IA_ERR_ILLCOND, "rank-deficient n=%d: ldlt %d", n, i);
    }
    /* Indefinite / negative for Cholesky; zero leading pivot for LDL^T. */
    m2[0] = IA_FIX_ONE; m2[1] = m2[2] = 2 * IA_FIX_ONE; m2[3] = IA_FIX_ONE;
    CHECK_EQ_INT(ia_chol_factor(m2, 2), IA_ERR_SINGULAR);
    m2[0] = -IA_FIX_ONE;
    CHECK_EQ_INT(ia_chol_factor(m2, 1), IA_ERR_SINGULAR);
    m2[0] = 0;
    CHECK_EQ_INT(ia_chol_factor(m2, 1), IA_ERR_SINGULAR);
    m2[0] = 0; m2[1] = m2[2] = IA_FIX_ONE; m2[3] = 0;
    CHECK_EQ_INT(ia_ldlt_factor(m2, 2), IA_ERR_SINGULAR);
    /* [[eps, 1], [1, 0]], eps = 2^-14: d = eps passes, then the growth
     * |L||D||L^T| = 2 / eps = 2^15 |A| is refused (fixed limit 2^10,
     * float 2^13). */
    m2[0] = df(1.0 / 16384); m2[1] = m2[2] = IA_FIX_ONE; m2[3] = 0;
    CHECK_EQ_INT(ia_ldlt_factor(m2, 2), IA_ERR_ILLCOND);
    /* [[1, 1 - 2^-16], [1 - 2^-16, 1]]: pivot^2 = 2^-15 of its diagonal,
     * kappa 2^17: refused by both builds (fixed limit 2^-9.5, float 2^-13). */
    m2[0] = m2[3] = IA_FIX_ONE; m2[1] = m2[2] = df(1.0 - 1.0 / 65536);
    CHECK_EQ_INT(ia_chol_factor(m2, 2), IA_ERR_ILLCOND);
    m2[0] = m2[3] = IA_FIX_ONE; m2[1] = m2[2] = df(1.0 - 1.0 / 65536);
    CHECK_EQ_INT(ia_ldlt_factor(m2, 2), IA_ERR_ILLCOND);
    /* ... while diag(1, 2^-14) is perfectly conditioned after diagonal
     * scaling and the pivot test (rightly) accepts it. */
    m2[0] = IA_FIX_ONE; m2[1] = m2[2] = 0; m2[3] = df(1.0 / 16384.0);
    CHECK_EQ_INT(ia_chol_factor(m2, 2), IA_OK);
#ifndef INVANIM_FLOAT
    /* Fixed only: results past Q16.16 are reported, not clipped. */
    m2[0] = df(1.0 / 64); m2[1] = m2[2] = 0; m2[3] = df(1.0 / 64);
    CHECK_EQ_INT(ia_chol_factor(m2, 2), IA_OK);
    {
        ia_fix bb[2] = {IA_FIX(30000.0), IA_FIX(1.0)}, xx[2];
        CHECK_EQ_INT(ia_chol_solve(m2, 2, bb, xx), IA_ERR_OVERFLOW);
    }
    /* l_10 = 30000 / 2^-3 = 240000 is past Q16.16: OVERFLOW (the float
     * build goes on to a negative pivot: SINGULAR). */
    m2[0] = df(1.0 / 64); m2[1] = m2[2] = IA_FIX(30000.0); m2[3] = IA_FIX_ONE;
    CHECK_EQ_INT(ia_chol_factor(m2, 2), IA_ERR_OVERFLOW);
    m2[0] = df(1.0 / 64); m2[1] = m2[2] = IA_FIX(30000.0); m2[3] = IA_FIX_ONE;
    CHECK_EQ_INT(ia_ldlt_factor(m2, 2), IA_ERR_OVERFLOW);
#else
    m2[0] = 1.0f / 64; m2[1] = m2[2] = 30000.0f; m2[3] = 1.0f;
    CHECK_EQ_INT(ia_chol_factor(m2, 2), IA_ERR_SINGULAR);
#endif
    /* A bad factor is refused before x is touched. */
    {
        ia_fix bad[4] = {IA_FIX_ONE, 0, IA_FIX_ONE, 0}, bb[2] = {IA_FIX_ONE, IA_FIX_ONE}, xx[2] = {7, 7};
        CHECK_EQ_INT(ia_chol_solve(bad, 2, bb, xx), IA_ERR_SINGULAR);
        CHECK_EQ_INT(ia_ldlt_solve(bad, 2, bb, xx), IA_ERR_SINGULAR);
        CHECK(xx[0] == 7 && xx[1] == 7);
    }
}

/* Damped least squares against closed forms and the double normal
 * equations. */
static void test_dls(void)
{
    static const int ms[] = {1, 2, 3, 5, 8, 20, 40, 130};
    int ni, mi, i, j, k;
    ia_fix jf[2 * 3], rf[3], lam0;
    static double N[NMAX * NMAX];
    /* n = 1: x = sum j r / (sum j^2 + lambda^2). */
    for (mi = 0; mi < 8; mi++) {
        int m = ms[mi];
        double jj = 0, jr = 0, l2 = quant(0.3), ex;
        static ia_fix J1[130], R1[130];
        for (i = 0; i < m; i++) {
            double a = quant(rng_sym()), r = quant(2 * rng_sym());
            J1[i] = df(a); R1[i] = df(r);
            jj += a * a; jr += a * r;
        }
        CHECK_EQ_INT(ia_dls_solve(J1, m, 1, R1, df(l2), fx, fw), IA_OK);
        ex = jr / (jj + l2 * l2);
        /* rounding of J^T J and J^T r (half ulp each), the 1x1 factor and
         * two divisions: |dx| <= (rnd(jr) + |x| rnd(jj + l2^2)) / a + 3 rnd
         * with a = jj + l2^2 >= 0.09. */
        CHECK_NEAR(fd(fx[0]), ex, ((rnd(jr) + fabs(ex) * rnd(jj + l2 * l2)) / (jj + l2 * l2) +
                                   3 * rnd(ex) / sqrt(jj + l2 * l2) * (1 + 1 / sqrt(jj + l2 * l2))) * 1.5);
    }
    /* 2 x 2, J = [[1, 2], [3, 4]], r = (1, 1), lambda = 0.5:
     * N = [[10.25, 14], [14, 20.25]], g = (4, 6), det = 11.5625,
     * x = (20.25*4 - 14*6, 10.25*6 - 14*4) / det = (-3, 5.5) / 11.5625. */
    jf[0] = IA_FIX(1.0); jf[1] = IA_FIX(2.0); jf[2] = IA_FIX(3.0); jf[3] = IA_FIX(4.0);
    rf[0] = rf[1] = IA_FIX(1.0);
    CHECK_EQ_INT(ia_dls_solve(jf, 2, 2, rf, IA_FIX(0.5), fx, fw), IA_OK);
    /* |N^-1|_inf = 34.25 / 11.5625 ~ 2.96 times a residual bound of a few
     * roundings of entries of size ~6: 2^-16 * 64 covers it (float 2^-24 * 64). */
    CHECK_NEAR(fd(fx[0]), -3.0 / 11.5625, (ULP + 1.0 / 16777216.0) * 64);
    CHECK_NEAR(fd(fx[1]), 5.5 / 11.5625, (ULP + 1.0 / 16777216.0) * 64);
    ORACLE("dls2x2.x0", fd(fx[0]), ULP * 64 + 1e-6);
    ORACLE("dls2x2.x1", fd(fx[1]), ULP * 64 + 1e-6);
    /* Rank-deficient J (equal columns) without damping: singular; damped: ok. */
    jf[0] = jf[1] = IA_FIX(1.0); jf[2] = jf[3] = IA_FIX(2.0);
    CHECK_EQ_INT(ia_dls_solve(jf, 2, 2, rf, 0, fx, fw), IA_ERR_SINGULAR);
    CHECK_EQ_INT(ia_dls_solve(jf, 2, 2, rf, IA_FIX(0.5), fx, fw), IA_OK);
    /* x = J^T (J J^T + l^2 I)^-1 r: J J^T = [[2,4],[4,8]] + .25 I,
     * r = (1,1): y = inv([[2.25,4],[4,8.25]]) (1,1) = (4.25, -1.75)/2.5625,
     * x = (y0 + 2 y1) (1, 1) = (0.75/2.5625) (1, 1). */
    CHECK_NEAR(fd(fx[0]), 0.75 / 2.5625, (ULP + 1.0 / 16777216.0) * 256);
    CHECK_NEAR(fd(fx[1]), 0.75 / 2.5625, (ULP + 1.0 / 16777216.0) * 256);
    /* Underdetermined m < n, lambda = 0: singular normal equations. */
    jf[0] = IA_FIX(1.0); jf[1] = IA_FIX(2.0); jf[2] = IA_FIX(3.0);
    i = ia_dls_solve(jf, 1, 3, rf, 0, fx, fw);
    CHECK_MSG(i == IA_ERR_SINGULAR || i == IA_ERR_ILLCOND, "dls m<n undamped: %d", i);
    /* Random cases against the double normal equations, with the bound:
     * x - x* = N^-1 (N x - g); |N x - g| <= half-ulp rounding of N, g plus
     * the Cholesky solve bound (computed with the double factor of N, as
     * the fixed factor is internal; factor 1.5 for that approximation). */
    for (ni = 0; ni < NSIZES; ni++) {
        int n = sizes[ni];
        if (n > 48) break; /* m up to 2 n + 3 rows of a 48-column J */
        for (mi = 0; mi < 3; mi++) {
            int m = mi == 0 ? n : mi == 1 ? 2 * n + 3 : (n + 1) / 2;
            double l2 = mi == 2 ? quant(0.7) : quant(0.1), rb[NMAX], fbv = 0, err = 0, fbound = 0;
            static ia_fix JF[(2 * 48 + 3) * 48], RF[2 * 48 + 3];
            static double JD[(2 * 48 + 3) * 48], RD[2 * 48 + 3];
            static double Eb[NMAX * NMAX];
            char key[64];
            ia_status st;
            lam0 = df(l2);
            for (i = 0; i < m * n; i++) { JD[i] = quant(rng_sym()); JF[i] = df(JD[i]); }
            for (i = 0; i < m; i++) { RD[i] = quant(rng_sym()); RF[i] = df(RD[i]); }
            for (k = 0; k < n; k++) {
                double g = 0;
                for (j = 0; j < n; j++) {
                    double s = 0;
                    for (i = 0; i < m; i++) s += JD[i * n + k] * JD[i * n + j];
                    N[k * n + j] = s + (k == j ? l2 * l2 : 0);
                }
                for (i = 0; i < m; i++) g += JD[i * n + k] * RD[i];
                b[k] = g;
            }
            snprintf(key, sizeof key, "dls%d.%d", n, m);
            st = ia_dls_solve(JF, m, n, RF, lam0, fx, fw);
            CHECK_MSG(st == IA_OK, "%s: status %d", key, st);
            if (st != IA_OK) continue;
            memcpy(A, N, sizeof(double) * (size_t)n * n);
            CHECK(ref_inverse(A, Ainv, n));
            /* double Cholesky of N for the bound */
            for (i = 0; i < n; i++)
                for (j = 0; j <= i; j++) {
                    double s = N[i * n + j];
                    for (k = 0; k < j; k++) s -= L[i * n + k] * L[j * n + k];
                    L[i * n + j] = i == j ? sqrt(s) : s / L[j * n + j];
                    L[j * n + i] = i == j ? L[i * n + i] : 0;
                }
            for (i = 0; i < n; i++)
                for (j = 0; j < n; j++) {
                    double ljj = L[(j < i ? j : i) * n + (j < i ? j : i)];
                    Eb[i * n + j] = (i == j ? 2.0 : 1.0) * ljj * rnd(i > j ? L[i * n + j] : L[j * n + i]) + rnd(ljj) * rnd(ljj);
                    Eb[i * n + j] += rnd(N[i * n + j]); /* rounding N to ia_fix */
                }
            {
                double xs[NMAX];
                fixvec_to_double(fx, xs, n);
                chol_resid_bound(L, Eb, xs, n, rb);
                for (i = 0; i < n; i++) rb[i] = (rb[i] + rnd(b[i])) * 1.5;
                fbound = check_solution(N, b, xs, rb, n, key, &worst_dls_fwd, &fbv);
                for (i = 0; i < n; i++) err = fmax(err, fabs(xs[i] - x[i]));
                for (i = 0; i < n && i < 3; i++) {
                    char k2[80];
                    snprintf(k2, sizeof k2, "%s.x%d", key, i);
                    ORACLE(k2, xs[i], fbound * 1.01 + norm_inf(N, n) * norm_inf(Ainv, n) * vmax_abs(xs, n) / 4194304.0);
                }
            }
        }
    }
#ifndef INVANIM_FLOAT
    /* J^T J past Q16.16: reported, not clipped. */
    {
        static ia_fix J8[8 * 2], R8[8];
        for (i = 0; i < 16; i++) J8[i] = IA_FIX(20000.0);
        for (i = 0; i < 8; i++) R8[i] = IA_FIX(1.0);
        CHECK_EQ_INT(ia_dls_solve(J8, 8, 2, R8, 0, fx, fw), IA_ERR_OVERFLOW);
    }
#endif
}

/* ---------------------------------------------------------------------
 * Eigen decomposition
 * ------------------------------------------------------------------- */

/* Run ia_sym_eigen on A (exact, n x n) and check against the known
 * spectrum want (sorted decreasing; NULL: the double Jacobi reference),
 * the residuals, orthonormality, and (gap > 0) the eigenvectors against
 * the reference ones.  Tolerances (fro = |A|_F, u = ulp):
 *  fixed: eigenvalues u (1/2 output rounding + n/16 for the dropped
 *    off-diagonal entries, each < u/16, by Weyl) + 2^-24 sqrt(n) fro (the
 *    block format's rounding, 2^-28 fro per update, random walk over
 *    ~20 n updates, factor 3.5 margin);
 *    residual |A v - l v|_2: sqrt(n) u fro (Q16.16 vector entries) plus
 *    the eigenvalue tolerance; orthonormality sqrt(n) u + 2^-20.
 *  float: eigenvalues (16 sqrt(n) + n) 2^-24 fro (2^-24 per update,
 *    random walk, plus the 2^-24 fro dropping threshold by Weyl);
 *    residual twice that, orthonormality 16 sqrt(n) 2^-24. */
static int run_eigen(int n, const double *want, double gap, const char *key, int oracle)
{
    int i, j, k;
    ia_status st;
    double fro = norm_fro(A, n), tol_ev, tol_res, tol_orth, e_ev = 0, e_res = 0, e_orth = 0, e_vec = 0;
#ifdef INVANIM_FLOAT
    tol_ev = (16 * sqrt((double)n) + n) * fro / 16777216.0;
    tol_res = 2 * tol_ev;
    tol_orth = 16 * sqrt((double)n) / 16777216.0;
#else
    tol_ev = ULP * (0.5 + n / 16.0) + sqrt((double)n) * fro / 16777216.0;
    tol_res = sqrt((double)n) * ULP * fro + tol_ev;
    tol_orth = sqrt((double)n) * ULP + 1.0 / 1048576.0;
#endif
    to_fix(A, F, n * n);
    st = ia_sym_eigen(F, n, fb, FV, 0);
    CHECK_MSG(st == IA_OK, "%s: eigen status %d", key, st);
    if (st != IA_OK) return st;
    ref_jacobi(A, n, w, V);
    if (!want) want = w;
    for (i = 0; i < n; i++) {
        double r2 = 0;
        if (i) CHECK(fb[i] <= fb[i - 1]);
        e_ev = fmax(e_ev, fabs(fd(fb[i]) - want[i]));
        for (j = 0; j < n; j++) {
            double s = -fd(fb[i]) * fd(FV[j * n + i]);
            for (k = 0; k < n; k++) s += A[j * n + k] * fd(FV[k * n + i]);
            r2 += s * s;
        }
        e_res = fmax(e_res, sqrt(r2));
        for (j = 0; j <= i; j++) {
            double s = 0;
            for (k = 0; k < n; k++) s += fd(FV[k * n + i]) * fd(FV[k * n + j]);
            e_orth = fmax(e_orth, fabs(s - (i == j ? 1.0 : 0.0)));
        }
        if (gap > 0) { /* sin(angle) <= residual / gap */
            double dot = 0, sg;
            for (k = 0; k < n; k++) dot += fd(FV[k * n + i]) * V[k * n + i];
            sg = dot < 0 ? -1.0 : 1.0;
            for (k = 0; k < n; k++) e_vec = fmax(e_vec, fabs(sg * fd(FV[k * n + i]) - V[k * n + i]));
        }
        if (oracle && i < 6) {
            char k2[80];
            snprintf(k2, sizeof k2, "%s.l%d", key, i);
            ORACLE(k2, fd(fb[i]), tol_ev + (16 * sqrt((double)n) + n) * fro / 16777216.0);
        }
    }
    CHECK_MSG(e_ev <= tol_ev, "%s: eigenvalue error %.3g > %.3g", key, e_ev, tol_ev);
    CHECK_MSG(e_res <= tol_res, "%s: eigen residual %.3g > %.3g", key, e_res, tol_res);
    CHECK_MSG(e_orth <= tol_orth, "%s: orthonormality %.3g > %.3g", key, e_orth, tol_orth);
    if (gap > 0) {
        double tv = 2 * tol_res / gap + tol_orth;
        CHECK_MSG(e_vec <= tv, "%s: eigenvector error %.3g > %.3g (gap %.3g)", key, e_vec, tv, gap);
    }
    upd(&worst_eval, e_ev / (fro > 1 ? fro : 1));
    upd(&worst_evec_res, e_res / (fro > 1 ? fro : 1));
    upd(&worst_orth, e_orth);
    if (fro <= 256) upd(&worst_eval_small, e_ev);
    if (gap >= 0.1) upd(&worst_evec, e_vec);
    return st;
}

static void test_eigen(void)
{
    int si, i, j, n;
    char key[64];
    /* Diagonal, unsorted, with negative and repeated values: exact. */
    for (si = 0; si < NSIZES; si++) {
        n = sizes[si];
        memset(A, 0, sizeof(double) * (size_t)n * n);
        for (i = 0; i < n; i++) A[i * n + i] = lam[i] = quant(((i * 37) % 11) - 5.5 + 0.125 * (i % 2));
        to_fix(A, F, n * n);
        CHECK_EQ_INT(ia_sym_eigen(F, n, fb, FV, 0), IA_OK);
        for (i = 0; i < n; i++) {
            int col = -1, ones = 0;
            if (i) CHECK(fb[i] <= fb[i - 1]);
            for (j = 0; j < n; j++) {
                if (FV[j * n + i] == df(1.0)) { ones++; col = j; }
                else CHECK(FV[j * n + i] == 0);
            }
            CHECK(ones == 1 && col >= 0 && fb[i] == df(lam[col]));
        }
    }
    /* Tridiagonal (-1, 2, -1): 2 - 2 cos(k pi / (n+1)), gaps ~ (pi/(n+1))^2. */
    for (si = 0; si < NSIZES; si++) {
        n = sizes[si];
        memset(A, 0, sizeof(double) * (size_t)n * n);
        for (i = 0; i < n; i++) {
            A[i * n + i] = 2;
            if (i) A[i * n + i - 1] = A[(i - 1) * n + i] = -1;
            lam[i] = 2 - 2 * cos((n - i) * PI / (n + 1));
        }
        snprintf(key, sizeof key, "eigtri%d", n);
        run_eigen(n, lam, n > 1 ? lam[n - 2] - lam[n - 1] : 0, key, 1);
    }
    /* Q diag Q^T: distinct well-separated, clustered, repeated, mixed sign,
     * large scale (block shift k < 4). */
    for (si = 0; si < NSIZES; si++) {
        int c;
        n = sizes[si];
        for (c = 0; c < 5; c++) {
            double gap = 0;
            for (i = 0; i < n; i++) {
                switch (c) {
                case 0: lam[i] = 4.0 - 3.0 * i / (n > 1 ? n - 1 : 1); break;  /* 4 .. 1 */
                case 1: lam[i] = 1.0 + (i < n / 2 ? 0.001 * i : 2.0); break; /* cluster */
                case 2: lam[i] = (i % 2) ? -1.5 : 2.5; break;                  /* repeated */
                case 3: lam[i] = 2.0 * (n - 1 - 2 * i) / (n > 1 ? n : 1); break; /* +- */
                default: lam[i] = 3000.0 - 5000.0 * i / (n > 1 ? n - 1 : 1); break;
                }
            }
            make_spectral(A, n, lam);
            /* exact spectrum of the quantised matrix is within Weyl's
             * |quant error|_2 <= n 2^-17 of lam (c < 4) */
            for (i = 0; i < n; i++) tmp[i] = lam[i];
            for (i = 0; i < n; i++) /* sort decreasing */
                for (j = i + 1; j < n; j++)
                    if (tmp[j] > tmp[i]) { double t = tmp[i]; tmp[i] = tmp[j]; tmp[j] = t; }
            if (c == 0 || c == 3 || c == 4)
                gap = n > 1 ? fabs(tmp[0] - tmp[1]) : 0;
            for (i = 1; i < n && gap > 0; i++) gap = fmin(gap, tmp[i - 1] - tmp[i]);
            snprintf(key, sizeof key, "eigq%d.%d", c, n);
            run_eigen(n, NULL, gap, key, 1);
            /* closed form, with the grid's perturbation added (Weyl) */
            {
                double qerr = n * (c == 4 ? 1.0 / 512 : 1.0 / 131072), e = 0;
                for (i = 0; i < n; i++) e = fmax(e, fabs(fd(fb[i]) - tmp[i]));
                CHECK_MSG(e <= qerr + ULP * (1 + n / 16.0) + sqrt((double)n) * norm_fro(A, n) / 1048576.0,
                          "%s: vs closed-form spectrum %.3g", key, e);
            }
        }
    }
    /* 2x2 closed form. */
    {
        double a = quant(1.25), bb = quant(-0.75), c = quant(-0.5), m = (a + c) / 2,
               r = sqrt((a - c) * (a - c) / 4 + bb * bb);
        A[0] = a; A[1] = A[2] = bb; A[3] = c;
        lam[0] = m + r; lam[1] = m - r;
        run_eigen(2, lam, 2 * r, "eig2x2", 1);
        /* the first eigenvector is (b, lam0 - a) normalised */
        {
            double vx = bb, vy = lam[0] - a, nn = sqrt(vx * vx + vy * vy), sg;
            sg = fd(FV[0]) * vx + fd(FV[2]) * vy < 0 ? -1 : 1;
            CHECK_NEAR(sg * fd(FV[0]), vx / nn, 4 * (ULP + 1.0 / 16777216.0));
            CHECK_NEAR(sg * fd(FV[2]), vy / nn, 4 * (ULP + 1.0 / 16777216.0));
        }
    }
    /* One sweep is not enough for a dense 12 x 12: NOCONV, still sorted. */
    {
        n = 12;
        for (i = 0; i < n; i++) lam[i] = 1.0 + i;
        make_spectral(A, n, lam);
        to_fix(A, F, n * n);
        CHECK_EQ_INT(ia_sym_eigen(F, n, fb, FV, 1), IA_ERR_NOCONV);
        for (i = 1; i < n; i++) CHECK(fb[i] <= fb[i - 1]);
        to_fix(A, F, n * n);
        CHECK_EQ_INT(ia_sym_eigen(F, n, fb, FV, 50), IA_OK);
    }
    /* Sweeps a dense NMAX x NMAX needs (info; the default 50 must do). */
    {
        int sw;
        n = NMAX;
        for (i = 0; i < n; i++) lam[i] = 1.0 + 3.0 * rng_sym();
        make_spectral(A, n, lam);
        for (sw = 1; sw <= 50; sw++) {
            to_fix(A, F, n * n);
            if (ia_sym_eigen(F, n, fb, FV, sw) == IA_OK) break;
        }
        CHECK(sw <= 50);
        printf("  jacobi: %d x %d dense converges in %d sweeps\n", n, n, sw);
    }
    /* Only the lower triangle is read. */
    {
        n = 3;
        for (i = 0; i < 9; i++) A[i] = 0;
        A[0] = 2; A[4] = 3; A[8] = 5; A[3] = 1; A[6] = 0.5; A[7] = -1;
        to_fix(A, F, 9);
        F[1] = df(100); F[2] = df(-7); F[5] = df(9);
        CHECK_EQ_INT(ia_sym_eigen(F, 3, fb, FV, 0), IA_OK);
        A[1] = 1; A[2] = 0.5; A[5] = -1;
        ref_jacobi(A, 3, w, V);
        for (i = 0; i < 3; i++) CHECK_NEAR(fd(fb[i]), w[i], 2 * ULP + 1e-6);
    }
#ifndef INVANIM_FLOAT
    /* Eigenvalue past Q16.16 (4 x 4 of 30000: lambda_max = 120000). */
    for (i = 0; i < 16; i++) F[i] = IA_FIX(30000.0);
    CHECK_EQ_INT(ia_sym_eigen(F, 4, fb, FV, 0), IA_ERR_OVERFLOW);
#endif
    (void)F2;
}

int main(void)
{
    (void)ia_t_data_dir; /* test.h helper this file has no use for */
    TEST_BEGIN("test_dense");
    init_sizes();
    test_args();
    test_diagonal();
    test_tridiag_solve();
    test_spectral_solve();
    test_hilbert();
    test_singular();
    test_dls();
    test_eigen();
    printf("  worst relative forward error vs exact: chol %.3g, ldlt %.3g, dls %.3g; "
           "residual / rigorous bound: chol %.3g, ldlt %.3g\n",
           worst_chol_fwd, worst_ldlt_fwd, worst_dls_fwd, worst_chol_res_ratio, worst_ldlt_res_ratio);
    printf("  worst eigen: eigenvalue %.3g (%.3g absolute for |A|_F <= 256), residual %.3g (both "
           "relative to max(1, |A|_F)), orthonormality %.3g, eigenvector (gap >= 0.1) %.3g\n",
           worst_eval, worst_eval_small, worst_evec_res, worst_orth, worst_evec);
    return TEST_END();
}
