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
