/* ========================================================================
 * 9. Cameras: pinhole projection and the pose Jacobian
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
