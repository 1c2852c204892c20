/* ========================================================================
 * 11. Keyframe fitting from 2-D joints
 *
 * The paper fits its model by hand at keyframes; here the same fit is a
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

typedef struct ia__fit {
    const ia_skeleton *s;
    const ia_camera *c;
    const ia_fit_obs *obs;
    int nobs, n, nb, fit_trans;
    ia_fit_params p;
    int16_t dof[INVANIM_MAX_JOINTS];
    int16_t rcol[INVANIM_MAX_JOINTS]; /* first rotation column of node j, -1 if none */
    ia_vec3 zaxis;                    /* the camera's viewing axis in world coordinates */
    ia_fix wz;                        /* depth_weight / z_init, px per unit */
    ia_xform *world;
    ia_pose *prior, *trial;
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
    if (f->fit_trans) {
        ia_fix dz = ia_vec3_dot(f->zaxis, ia_vec3_sub(q->pos[0], f->prior->pos[0]));
        blk[0].q[0] = ia_fix_mul(f->wz, f->zaxis.x);
        blk[0].q[1] = ia_fix_mul(f->wz, f->zaxis.y);
        blk[0].q[2] = ia_fix_mul(f->wz, f->zaxis.z);
        blk[0].rq = -ia_fix_mul(f->wz, dz);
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

ia_status ia_fit_pose(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                      const ia_pose *init, const ia_fit_params *p, void *work, size_t work_bytes,
                      ia_pose *out, ia_fit_report *rep)
{
    ia__fit f;
    ia__fcost dc, tc, tdc, ttc;
    ia_fix lambda;
    ia_status st = IA_OK;
    int i, j, k, sh, iter = 0, converged = 0, relin = 1;
    ia_fix gmax;
    unsigned char *w;
    size_t need, nn;

    if (rep) { rep->iters = 0; rep->converged = 0; rep->rms_init_px = 0; rep->rms_px = 0; }
    if (!s || !c || !obs || !init || !work || !out || nobs < 1 || s->njoints < 1 ||
        s->njoints > INVANIM_MAX_JOINTS)
        return IA_ERR_ARG;
    for (i = 0; i < nobs; i++)
        if (obs[i].joint < 0 || obs[i].joint >= s->njoints) return IA_ERR_ARG;
    f.n = ia_pose_dofs(s, f.dof);
    if (f.n > INVANIM_MAX_DOF) return IA_ERR_CAPACITY;
    need = IA_FIT_WORK_BYTES(nobs, f.n);
    if (work_bytes < need) return IA_ERR_NOMEM;
    f.s = s; f.c = c; f.obs = obs; f.nobs = nobs; f.nb = f.n / 3;
    if (p) f.p = *p; else ia_fit_default_params(&f.p);
    if (f.p.max_iters < 1) f.p.max_iters = 1;
    /* Work layout: 8-aligned start, then 4-byte-aligned areas. */
    w = (unsigned char *)work;
    w += (8 - ((uintptr_t)w & 7)) & 7;
    nn = (size_t)f.n * f.n;
    f.world = (ia_xform *)(void *)w; w += sizeof(ia_xform) * INVANIM_MAX_JOINTS;
    f.prior = (ia_pose *)(void *)w; w += sizeof(ia_pose);
    f.trial = (ia_pose *)(void *)w; w += sizeof(ia_pose);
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
        if (ia_camera_project(c, f.prior->pos[0], NULL, NULL, &z0) && z0 > 0)
            f.wz = ia_fix_div(f.p.depth_weight, z0);
    }

    if (!ia__fit_eval(&f, out, f.blk, &dc, &tc)) return IA_ERR_ARG;
    if (rep) rep->rms_init_px = ia__fit_rms(dc, nobs);
    lambda = IA__MAX(f.p.lambda, IA__FIT_LAMBDA_MIN);
    lambda = IA__MIN(lambda, IA__FIT_LAMBDA_MAX);

    while (iter < f.p.max_iters) {
        ia_fix ymax = 0, smax = 0;
        if (relin) {
            /* f.world and f.res are the current pose's here (the first
             * evaluation, or the trial just accepted). */
            st = ia__fit_linearise(&f);
            if (st) break;
            relin = 0;
        }
        /* (2^SL (A' + lambda I)) y'' = 2^sh g', with sh <= SL as large as
         * keeps the right side below 2^14 px: y = 2^(SL - sh) y''. */
        gmax = 0;
        for (k = 0; k < f.n; k++) {
            for (i = 0; i <= k; i++) f.m[(size_t)k * f.n + i] = f.a[(size_t)k * f.n + i];
            f.m[(size_t)k * f.n + k] = ia_fix_add(f.m[(size_t)k * f.n + k], lambda * (1 << IA__FIT_SL));
            gmax = IA__MAX(gmax, ia_fix_abs(f.g[k]));
        }
        for (sh = IA__FIT_SL; sh > 0 && gmax >= IA_FIX(16384.0) / (1 << sh); sh--) {}
        for (k = 0; k < f.n; k++) f.y[k] = f.g[k] * (1 << sh);
        st = ia_chol_factor(f.m, f.n);
        if (st == IA_OK) st = ia_chol_solve(f.m, f.n, f.y, f.y);
        if (st == IA_OK && sh < IA__FIT_SL)
            for (k = 0; k < f.n; k++) f.y[k] = ia_fix_mul(f.y[k], ia_fix_from_int(1 << (IA__FIT_SL - sh)));
        if (st) {
            if (lambda >= IA__FIT_LAMBDA_MAX) break;
            lambda = IA__MIN(ia_fix_mul(lambda, IA_FIX(4.0)), IA__FIT_LAMBDA_MAX);
            st = IA_OK;
            iter++;
            continue;
        }
        for (k = 0; k < f.n; k++) ymax = IA__MAX(ymax, ia_fix_abs(f.y[k]));
        if (ymax <= f.p.step_tol) { converged = 1; break; }
        iter++;
        /* delta = D^-1 y, capped so no part turns by more than max_step. */
        for (k = 0; k < f.n; k++) f.y[k] = ia_fix_div(f.y[k], f.d[k]);
        for (j = 0; j < s->njoints; j++) {
            int cc = f.rcol[j];
            if (cc >= 0) smax = IA__MAX(smax, ia_vec3_norm(ia_vec3_make(f.y[cc], f.y[cc + 1], f.y[cc + 2])));
        }
        if (smax > f.p.max_step && f.p.max_step > 0) {
            ia_fix sc = ia_fix_div(f.p.max_step, smax);
            for (k = 0; k < f.n; k++) f.y[k] = ia_fix_mul(f.y[k], sc);
        }
        *f.trial = *out;
        for (j = 0; j < s->njoints; j++) {
            int cc = f.rcol[j];
            ia_vec3 wv = ia_vec3_make(0, 0, 0), dt = ia_vec3_make(0, 0, 0);
            if (j == 0 && f.fit_trans) dt = ia_vec3_make(f.y[0], f.y[1], f.y[2]);
            if (cc >= 0) wv = ia_vec3_make(f.y[cc], f.y[cc + 1], f.y[cc + 2]);
            if (cc >= 0 || (j == 0 && f.fit_trans)) ia_pose_apply_increment(f.trial, j, wv, dt);
        }
        if (ia__fit_eval(&f, f.trial, f.tblk, &tdc, &ttc) && ttc < tc) {
            *out = *f.trial;
            for (k = 0; k < f.nb; k++) f.blk[k] = f.tblk[k];
            dc = tdc;
            tc = ttc;
            relin = 1;
            lambda = IA__MAX(ia_fix_div(lambda, IA_FIX(4.0)), IA__FIT_LAMBDA_MIN);
        } else {
            if (lambda >= IA__FIT_LAMBDA_MAX) { converged = 1; break; } /* no descent left */
            lambda = IA__MIN(ia_fix_mul(lambda, IA_FIX(4.0)), IA__FIT_LAMBDA_MAX);
        }
    }
    if (rep) {
        rep->iters = iter;
        rep->converged = converged;
        rep->rms_px = ia__fit_rms(dc, nobs);
    }
    if (st) return st;
    return converged ? IA_OK : IA_ERR_NOCONV;
}
