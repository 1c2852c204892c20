/* ========================================================================
 * 10. Rendering: capsules, z-buffer, texture, stick figure
 *
 * The body is one capsule per bone (issue 3, items 5-6), drawn as its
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

#define IA__R_MAXDIM 4096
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
void ia_body_shape_default(const ia_skeleton *s, ia_body_shape *b)
{
    ia_vec3 rest[INVANIM_MAX_JOINTS], lo, hi;
    int ends[INVANIM_MAX_JOINTS];
    ia_fix ext, rmin, rmax, rtrunk, rhead, len, r;
    int j, p, n = s->njoints;
    memset(b, 0, sizeof *b);
    if (n <= 0 || n > INVANIM_MAX_JOINTS) return;
    lo = hi = rest[0] = s->j[0].offset;
    for (j = 0; j < n; j++) {
        p = s->j[j].parent;
        ends[j] = 0;
        if (j > 0 && p >= 0) rest[j] = ia_vec3_add(rest[p], s->j[j].offset);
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
        if (s->j[j].parent < 0) continue;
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
    int32_t c0[IA__R_WAVES], c1[IA__R_WAVES]; /* texture phase: constant and along the axis, Q14 */
    int32_t g[IA__R_WAVES][3]; /* texture phase per normal component, Q14 */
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
    for (i = 0; i < IA__R_WAVES; i++) {
        const int8_t *dir = ia__r_dirs[(node * 5 + i * 4 + 1) % 13];
        int nz = (dir[0] != 0) + (dir[1] != 0) + (dir[2] != 0);
        int64_t kv[3], s0 = 0, s1 = 0;
        for (m = 0; m < 3; m++) kv[m] = (int64_t)dir[m] * ia__r_wavenum[i] * ia__r_invlen[nz] / 16384;
        for (m = 0; m < 3; m++) { s0 += kv[m] * o[m]; s1 += kv[m] * dl[m]; }
        cp->c0[i] = (int32_t)ia__r_clamp64(s0, -INT32_MAX, INT32_MAX);
        cp->c1[i] = (int32_t)ia__r_clamp64(s1, -INT32_MAX, INT32_MAX);
        for (m = 0; m < 3; m++)
            cp->g[i][m] = (int32_t)(kv[0] * rcl[0][m] + kv[1] * rcl[1][m] + kv[2] * rcl[2][m]);
        cp->ph[i] = (node * 97 + i * 61) & 255;
    }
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
            shade = 40 + ((195 * ndl) >> 14); /* 40..235 */
            if (flags & IA_RENDER_TEXTURED) {
                /* s: the 3-D axis parameter of screen parameter t,
                 * t rho_b / rho(t) (w is affine in t, z is not). */
                int64_t sp = ((tc * cp->rb) >> 8) * irho >> 22, tex = 0, ph;
                int i;
                if (sp > 65536) sp = 65536;
                for (i = 0; i < IA__R_WAVES; i++) {
                    ph = cp->c0[i] + ((sp * cp->c1[i]) >> 16) +
                         ((cp->g[i][0] * nx + cp->g[i][1] * ny - cp->g[i][2] * h) >> 14);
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
    if (k.f16 < 8 * 65536) return IA_ERR_ARG; /* f >= 8 pixels */
    k.invf = ((int64_t)1 << 38) / k.f16;
    k.cx8 = ia__rshift_round(k.cx16, 8);
    k.cy8 = ia__rshift_round(k.cy16, 8);
    k.w = c->width;
    k.h = c->height;
    if (flags & IA_RENDER_STICK) {
        int64_t u[INVANIM_MAX_JOINTS], v[INVANIM_MAX_JOINTS];
        uint8_t ok[INVANIM_MAX_JOINTS];
        int pass;
        for (j = 0; j < n; j++) {
            int64_t p[3];
            ia__r_to_cam(c, world[j].t, p);
            ok[j] = (uint8_t)(p[2] >= IA__R_NEAR16 && ia__r_project(&k, p, &u[j], &v[j]));
        }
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
