/*
 * studio.c - the studio's thin wrappers over the core, for wasm32 with no C
 * library: what studio.js calls.  Each does what one CLI command does and
 * writes the same bytes:
 *
 *   st_fk      invanim fk FILE.bvh            (every frame)
 *   st_render  invanim render --frames F:F+1  (the luma plane of frame F)
 *   st_fit     invanim fit                     (the keyframe line)
 *
 * Memory: a bump arena above the static data (grown with memory.grow),
 * reset by st_reset; JS copies inputs into st_alloc'ed blocks, calls, and
 * reads the result at st_out_ptr/st_out_len or the message at st_error.
 * Numbers in the CLI's formats: fk prints "%.6f" of a Q16.16 value (printf
 * rounds an exact tie to even, which fix_dec reproduces); fit's line is the
 * core's own BVH row writer.  Decimal input (camera strings, points,
 * keyframes) is rounded exactly to Q16.16, half away from zero, as
 * ia_fix_from_double(strtod()) does for every number of up to 9 decimals.
 */
#include <stdint.h>
#include <string.h>

#include "invanim.h"

#define EXPORT(name) __attribute__((export_name(#name)))

/* ---- the arena ------------------------------------------------------------ */
extern unsigned char __heap_base;
static size_t arena_top;

static void *st_arena(size_t n)
{
    size_t base = (size_t)&__heap_base, at, end, have;
    if (!arena_top) arena_top = base;
    at = (arena_top + 15) & ~(size_t)15;
    if (n > 0x7FFFFFFFu - at) return NULL;
    end = at + n;
    have = __builtin_wasm_memory_size(0) * 65536u;
    if (end > have) {
        size_t pages = (end - have + 65535) / 65536;
        if (__builtin_wasm_memory_grow(0, pages) == (size_t)-1) return NULL;
    }
    arena_top = end;
    return (void *)at;
}

static size_t arena_floor; /* st_pin: what st_reset keeps (the page's BVH text) */
EXPORT(st_reset) void st_reset(void) { arena_top = arena_floor; }
EXPORT(st_pin) void st_pin(void) { arena_floor = arena_top; }
EXPORT(st_unpin) void st_unpin(void) { arena_floor = 0; arena_top = 0; }
EXPORT(st_alloc) void *st_alloc(size_t n) { return st_arena(n ? n : 1); }

static char st_err[320];
static char *st_out;
static size_t st_outlen;
static char st_msg[320]; /* the CLI's stderr summary, when there is one */

EXPORT(st_error) const char *st_error(void) { return st_err; }
EXPORT(st_info) const char *st_info(void) { return st_msg; }
EXPORT(st_out_ptr) const char *st_out_ptr(void) { return st_out; }
EXPORT(st_out_len) size_t st_out_len(void) { return st_outlen; }
static int st_w, st_h; /* the last render's image size */
EXPORT(st_width) int st_width(void) { return st_w; }
EXPORT(st_height) int st_height(void) { return st_h; }

/* ---- text out ---------------------------------------------------------------- */
typedef struct sb {
    char *p;
    size_t n, cap;
} sb;

static void sb_c(sb *b, char c)
{
    if (b->n + 1 < b->cap) b->p[b->n] = c;
    b->n++;
}
static void sb_s(sb *b, const char *s)
{
    while (*s) sb_c(b, *s++);
}
static void sb_sn(sb *b, const char *s, size_t n)
{
    size_t i;
    for (i = 0; i < n && s[i]; i++) sb_c(b, s[i]);
}
static void sb_u(sb *b, uint64_t v, int mind)
{
    char d[24];
    int n = 0;
    do {
        d[n++] = (char)('0' + (int)(v % 10));
        v /= 10;
    } while (v || n < mind);
    while (n) sb_c(b, d[--n]);
}
static void sb_i(sb *b, int64_t v)
{
    if (v < 0) {
        sb_c(b, '-');
        sb_u(b, (uint64_t)0 - (uint64_t)v, 1);
    } else {
        sb_u(b, (uint64_t)v, 1);
    }
}
static void sb_end(sb *b)
{
    if (b->cap) b->p[b->n < b->cap ? b->n : b->cap - 1] = 0;
}

/* printf("%.Nf", v / 65536.0) for N in 1..6: the exact binary value rounded
 * to N decimals, an exact tie to the even last digit (glibc's rounding in
 * the default rounding mode). */
static void fix_dec(sb *b, ia_fix v, int nd)
{
    uint64_t a = v < 0 ? (uint64_t)0 - (uint64_t)(int64_t)v : (uint64_t)v, ip = a >> 16, scale = 1, t, q,
             rem;
    int k;
    for (k = 0; k < nd; k++) scale *= 10;
    t = (a & 0xFFFFu) * scale;
    q = t >> 16;
    rem = t & 0xFFFFu;
    if (rem > 0x8000u || (rem == 0x8000u && (q & 1))) q++;
    if (q >= scale) {
        ip++;
        q -= scale;
    }
    if (v < 0) sb_c(b, '-');
    sb_u(b, ip, 1);
    sb_c(b, '.');
    sb_u(b, q, nd);
}

static sb err_sb(void)
{
    sb b;
    b.p = st_err;
    b.n = 0;
    b.cap = sizeof st_err;
    return b;
}

/* "WHAT:LINE: MSG" into st_err; returns 1 (the wrappers' failure). */
static int fail_line(const char *what, int line, const char *msg)
{
    sb b = err_sb();
    sb_s(&b, what);
    sb_c(&b, ':');
    sb_i(&b, line);
    sb_s(&b, ": ");
    sb_s(&b, msg);
    sb_end(&b);
    return 1;
}
static int fail(const char *m1, const char *m2, const char *m3)
{
    sb b = err_sb();
    sb_s(&b, m1);
    if (m2) sb_s(&b, m2);
    if (m3) sb_s(&b, m3);
    sb_end(&b);
    return 1;
}

/* ---- decimal in ---------------------------------------------------------------- */
enum { NUM_OK, NUM_BAD, NUM_RANGE };

/* A decimal [+-] digits [. digits] [e [+-] digits] (cli_double_text's
 * syntax; 19 significant digits kept, as the core's BVH reader) as
 * floor(2 |x| 65536) (saturated at 2^62) and its sign. */
static int dec_q2(const char *s, size_t n, uint64_t *q2, int *neg)
{
    size_t i = 0;
    uint64_t m = 0;
    int digits = 0, sig = 0, eneg = 0;
    long ex = 0, e10 = 0;
    uint32_t l[4];
    *neg = 0;
    if (i < n && (s[i] == '+' || s[i] == '-')) *neg = s[i++] == '-';
    while (i < n && s[i] >= '0' && s[i] <= '9') {
        if (m || s[i] != '0') {
            if (sig < 19) { m = m * 10 + (uint64_t)(s[i] - '0'); sig++; }
            else e10++;
        }
        i++;
        digits++;
    }
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && s[i] >= '0' && s[i] <= '9') {
            if (sig < 19 && (m || s[i] != '0')) {
                m = m * 10 + (uint64_t)(s[i] - '0');
                sig++;
                e10--;
            } else if (!m) {
                e10--;
            }
            i++;
            digits++;
        }
    }
    if (!digits) return NUM_BAD;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        size_t e0;
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-')) eneg = s[i++] == '-';
        e0 = i;
        while (i < n && s[i] >= '0' && s[i] <= '9') {
            if (ex < 100000) ex = ex * 10 + (s[i] - '0');
            i++;
        }
        if (i == e0) return NUM_BAD;
    }
    if (i != n) return NUM_BAD;
    if (n >= 80) return NUM_RANGE;
    ex = (eneg ? -ex : ex) + e10;
    *q2 = 0;
    if (m == 0) return NUM_OK;
    if (ex >= 0) {
        for (; ex > 0; ex--) {
            if (m > ((uint64_t)1 << 44)) { *q2 = (uint64_t)1 << 62; return NUM_OK; }
            m *= 10;
        }
        *q2 = m > ((uint64_t)1 << 44) ? (uint64_t)1 << 62 : m << 17;
        return NUM_OK;
    }
    /* floor(m 2^17 / 10^-ex): m 2^17 < 2^81 in four 32-bit limbs, most
     * significant first, divided by 10 -ex times (floor of floors is the
     * floor of the quotient). */
    l[0] = 0;
    l[1] = (uint32_t)(m >> 47);
    l[2] = (uint32_t)(m >> 15);
    l[3] = (uint32_t)(m << 17);
    for (; ex < 0 && (l[1] | l[2] | l[3]); ex++) {
        uint64_t r = 0;
        int k;
        for (k = 1; k < 4; k++) {
            uint64_t cur = (r << 32) | l[k];
            l[k] = (uint32_t)(cur / 10);
            r = cur % 10;
        }
    }
    if (l[1]) *q2 = (uint64_t)1 << 62; /* past 2^64: far out of range */
    else *q2 = ((uint64_t)l[2] << 32) | l[3];
    return NUM_OK;
}

static ia_fix q2_fix(uint64_t q2, int neg)
{
    uint64_t q = (q2 + 1) >> 1;
    if (q > (uint64_t)IA_FIX_MAX) q = (uint64_t)IA_FIX_MAX;
    return neg ? -(ia_fix)q : (ia_fix)q;
}

/* A Q16.16 value within +-IA_FIX_MAX (cli_double_text's +-CLI_FIX_LIMIT). */
static int dec_fix(const char *s, size_t n, ia_fix *out)
{
    uint64_t q2;
    int neg, r = dec_q2(s, n, &q2, &neg);
    if (r != NUM_OK) return r;
    if (q2 >= (uint64_t)2 * IA_FIX_MAX) return NUM_RANGE;
    *out = q2_fix(q2, neg);
    return NUM_OK;
}

/* ---- the BVH ------------------------------------------------------------------ */
static ia_skeleton sk;
static ia_pose pose;
static ia_xform world[INVANIM_MAX_JOINTS];
static ia_fix values[INVANIM_MAX_JOINTS * 6 + 1], prevv[INVANIM_MAX_JOINTS * 6 + 1];
static size_t motion_at;
static int motion_line;

static int load_bvh(const char *text, size_t len)
{
    ia_bvh_error e;
    if (ia_bvh_parse(text, len, &sk, &motion_at, &motion_line, &e) != IA_OK)
        return fail_line("BVH", e.line, e.msg);
    return 0;
}

/* invanim fk: every frame, `frame joint x y z` with 6 decimals. */
EXPORT(st_fk) int st_fk(const char *text, size_t len)
{
    ia_bvh_reader rd;
    ia_bvh_error e;
    ia_status st;
    size_t per = 0, cap;
    int j, frame;
    sb o;
    st_out = NULL;
    st_outlen = 0;
    if (load_bvh(text, len)) return 1;
    for (j = 0; j < sk.njoints; j++) per += strlen(sk.j[j].name) + 12 + 3 * 14;
    cap = per * (size_t)(sk.nframes > 0 ? sk.nframes : 0) + 1;
    if (!(o.p = (char *)st_arena(cap))) return fail("out of memory", NULL, NULL);
    o.n = 0;
    o.cap = cap;
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    for (frame = 0;; frame++) {
        st = ia_bvh_next_frame(&rd, &sk, values, &e);
        if (st == IA_ERR_EOF) break;
        if (st != IA_OK) return fail_line("BVH", e.line, e.msg);
        ia_pose_from_channels(&sk, values, &pose);
        ia_fk(&sk, &pose, world);
        for (j = 0; j < sk.njoints; j++) {
            sb_i(&o, frame);
            sb_c(&o, ' ');
            sb_s(&o, sk.j[j].name);
            sb_c(&o, ' ');
            fix_dec(&o, world[j].t.x, 6);
            sb_c(&o, ' ');
            fix_dec(&o, world[j].t.y, 6);
            sb_c(&o, ' ');
            fix_dec(&o, world[j].t.z, 6);
            sb_c(&o, '\n');
        }
    }
    if (o.n >= o.cap) return fail("internal error: the fk text does not fit", NULL, NULL);
    st_out = o.p;
    st_outlen = o.n;
    return 0;
}

/* ---- the camera string (camera_arg.c's cli_camera) ------------------------- */
static const char *const field_name[11] = {
    "focal length f", "principal point cx", "principal point cy", "image width W",
    "image height H", "eye x", "eye y", "eye z", "target x", "target y", "target z"};

static int cam_field_fail(int k, const char *s, size_t n, const char *what)
{
    sb b = err_sb();
    sb_s(&b, "--camera: ");
    sb_s(&b, field_name[k]);
    sb_s(&b, " '");
    sb_sn(&b, s, n);
    sb_s(&b, "' ");
    sb_s(&b, what);
    sb_end(&b);
    return 0;
}

static int cam_field(int k, const char *s, size_t n, ia_fix *out)
{
    uint64_t q2;
    int neg, r;
    size_t i;
    if (n == 0) return fail("--camera: ", field_name[k], " is empty"), 0;
    if (n >= 64) return fail("--camera: ", field_name[k], " is too long"), 0;
    r = dec_q2(s, n, &q2, &neg);
    if (r != NUM_OK) return cam_field_fail(k, s, n, "is not a number");
    if (k == 3 || k == 4) {
        int bad = neg && q2;
        for (i = 0; i < n; i++) bad |= s[i] == '.' || s[i] == 'e' || s[i] == 'E';
        if (bad || q2 < 2 * 65536u || q2 > (uint64_t)2 * 65536u * IA_RENDER_MAX_DIM || q2 % (2 * 65536u)) {
            sb b = err_sb();
            sb_s(&b, "--camera: ");
            sb_s(&b, field_name[k]);
            sb_s(&b, " '");
            sb_sn(&b, s, n);
            sb_s(&b, "' is not an integer in 1..");
            sb_i(&b, IA_RENDER_MAX_DIM);
            sb_end(&b);
            return 0;
        }
    } else if (k == 0) {
        if (neg || q2 < (uint64_t)2 * 65536u * IA_RENDER_MIN_F || q2 >= (uint64_t)2 * 65536u * 32767) {
            sb b = err_sb();
            sb_s(&b, "--camera: ");
            sb_s(&b, field_name[k]);
            sb_s(&b, " '");
            sb_sn(&b, s, n);
            sb_s(&b, "' must be at least ");
            sb_i(&b, IA_RENDER_MIN_F);
            sb_s(&b, " and below 32767 pixels");
            sb_end(&b);
            return 0;
        }
    } else if (q2 >= (uint64_t)2 * 65536u * 32767) {
        return cam_field_fail(k, s, n, "is out of the range -32767..32767");
    }
    *out = q2_fix(q2, neg);
    return 1;
}

static int parse_camera(const char *arg, size_t alen, ia_camera *c)
{
    static const int group_size[3] = {5, 3, 3};
    static const char *const group_name[3] = {"f,cx,cy,W,H", "ex,ey,ez", "tx,ty,tz"};
    ia_fix v[11];
    double d[3], e2, len2, h2;
    const char *p = arg, *end = arg + alen;
    int g, k = 0, i;
    ia_status st;
    if (!alen) return fail("--camera: empty; expected f,cx,cy,W,H:ex,ey,ez:tx,ty,tz", NULL, NULL), 0;
    if (memchr(arg, 0, alen)) return fail("--camera: a NUL byte", NULL, NULL), 0;
    if (alen >= 4 && !memcmp(arg, "auto", 4))
        return fail("--camera: auto is the CLI's (invanim camera); give f,cx,cy,W,H:ex,ey,ez:tx,ty,tz", NULL,
                    NULL), 0;
    for (g = 0; g < 3; g++) {
        const char *gend = (const char *)memchr(p, ':', (size_t)(end - p));
        size_t glen = gend ? (size_t)(gend - p) : (size_t)(end - p);
        int n = 1;
        for (i = 0; i < (int)glen; i++) n += p[i] == ',';
        if ((g < 2 && !gend) || (g == 2 && gend)) {
            sb b = err_sb();
            sb_s(&b, "--camera: '");
            sb_sn(&b, arg, alen);
            if (g < 2) {
                sb_s(&b, "' has ");
                sb_i(&b, g + 1);
                sb_s(&b, g ? " parts" : " part");
                sb_s(&b, ", expected 3 (f,cx,cy,W,H:ex,ey,ez:tx,ty,tz)");
            } else {
                sb_s(&b, "' has more than 3 parts (f,cx,cy,W,H:ex,ey,ez:tx,ty,tz)");
            }
            sb_end(&b);
            return 0;
        }
        if (n != group_size[g]) {
            sb b = err_sb();
            sb_s(&b, "--camera: part ");
            sb_i(&b, g + 1);
            sb_s(&b, " '");
            sb_sn(&b, p, glen);
            sb_s(&b, "' has ");
            sb_i(&b, n);
            sb_s(&b, n == 1 ? " value, expected " : " values, expected ");
            sb_i(&b, group_size[g]);
            sb_s(&b, " (");
            sb_s(&b, group_name[g]);
            sb_s(&b, ")");
            sb_end(&b);
            return 0;
        }
        {
            const char *q = p, *ge = p + glen, *fe;
            for (i = 0; i < group_size[g]; i++, k++) {
                for (fe = q; fe < ge && *fe != ','; fe++) continue;
                if (!cam_field(k, q, (size_t)(fe - q), &v[k])) return 0;
                q = fe + 1;
            }
        }
        if (gend) p = gend + 1;
    }
    e2 = 0;
    for (i = 0; i < 3; i++) e2 += ia_fix_to_double(v[5 + i]) * ia_fix_to_double(v[5 + i]);
    if (!(e2 < 32767.0 * 32767.0))
        return fail("--camera: the eye is 32767 units or more from the origin (out of the fixed-point range)",
                    NULL, NULL), 0;
    for (i = 0; i < 3; i++) d[i] = ia_fix_to_double(v[8 + i]) - ia_fix_to_double(v[5 + i]);
    len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    h2 = d[0] * d[0] + d[2] * d[2];
    if (len2 == 0) return fail("--camera: the eye and the target are the same point", NULL, NULL), 0;
    if (h2 <= 1e-12 * len2 || h2 < (2.0 / 65536) * (2.0 / 65536))
        return fail("--camera: the view from the eye to the target is along ", d[1] > 0 ? "+Y" : "-Y",
                    " (world up), so the image's up is undefined; move the eye or the target sideways"), 0;
    st = ia_camera_look_at(c, v[0], v[1], v[2], (int)(v[3] >> 16), (int)(v[4] >> 16),
                           ia_vec3_make(v[5], v[6], v[7]), ia_vec3_make(v[8], v[9], v[10]));
    if (st != IA_OK) return fail("--camera: ", ia_strerror(st), NULL), 0;
    return 1;
}

/* ---- render: one frame's luma (invanim render --frames F:F+1) ----------------- */
static int read_keyframe(const char *text, size_t len, long *index, ia_fix *vals);

/* kf_len > 0: the pose of the keyframe line kf instead of frame `frame`
 * (the page's views of a fit). */
EXPORT(st_render) int st_render(const char *text, size_t len, const char *cam_arg, size_t cam_len, int frame,
                                int textured, const char *kf, size_t kf_len)
{
    static ia_body_shape shape;
    ia_camera cam;
    ia_bvh_reader rd;
    ia_bvh_error e;
    ia_status st;
    ia_image im;
    uint8_t *luma;
    int32_t *zbuf;
    size_t npix, p;
    int f, seen = 0;
    st_out = NULL;
    st_outlen = 0;
    if (!parse_camera(cam_arg, cam_len, &cam)) return 1;
    if (load_bvh(text, len)) return 1;
    if (kf_len) {
        long index;
        if (!read_keyframe(kf, kf_len, &index, values)) return 1;
    } else if (sk.nframes <= 0) {
        return fail("BVH: no frames", NULL, NULL);
    } else if (frame < 0 || frame >= sk.nframes) {
        sb b = err_sb();
        sb_s(&b, "frame ");
        sb_i(&b, frame);
        sb_s(&b, ": the motion has frames 0..");
        sb_i(&b, sk.nframes - 1);
        sb_end(&b);
        return 1;
    }
    ia_body_shape_default(&sk, &shape);
    npix = (size_t)cam.width * (size_t)cam.height;
    luma = (uint8_t *)st_arena(npix);
    zbuf = (int32_t *)st_arena(IA_ZBUF_BYTES(cam.width, cam.height));
    if (!luma || !zbuf) return fail("out of memory", NULL, NULL);
    im.data = luma;
    im.width = cam.width;
    im.height = cam.height;
    im.stride = cam.width;
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    for (f = 0; f <= frame && !kf_len; f++) {
        st = ia_bvh_next_frame(&rd, &sk, values, &e);
        if (st != IA_OK) return fail_line("BVH", e.line, st == IA_ERR_EOF ? "fewer frames than declared" : e.msg);
    }
    ia_render_clear(&im, 64, zbuf);
    ia_pose_from_channels(&sk, values, &pose);
    ia_fk(&sk, &pose, world);
    st = ia_render_body(&sk, &shape, world, &cam, textured ? IA_RENDER_TEXTURED : 0, &im, zbuf);
    if (st != IA_OK) return fail("render: ", ia_strerror(st), NULL);
    for (p = 0; p < npix && !seen; p++) seen = zbuf[p] != 0 || luma[p] != 64;
    if (!seen)
        return fail("--camera: the camera sees no part of the body in this frame: behind it or outside its image",
                    NULL, NULL);
    st_out = (char *)luma;
    st_outlen = npix;
    st_w = cam.width;
    st_h = cam.height;
    return 0;
}

/* ---- fit (invanim fit: fit.c) ---------------------------------------------------- */
static int has_nul(const char *t, size_t n, const char *what)
{
    size_t i;
    int line = 1;
    for (i = 0; i < n; i++) {
        if (!t[i]) return fail_line(what, line, "a NUL byte (not a text file)");
        line += t[i] == '\n';
    }
    return 0;
}

/* The next whitespace-separated field of [*p, end), or 0 at the end. */
static int next_field(const char **p, const char *end, const char **f, size_t *n)
{
    const char *s = *p;
    while (s < end && (*s == ' ' || *s == '\t' || *s == '\r')) s++;
    if (s >= end) return 0;
    *f = s;
    while (s < end && *s != ' ' && *s != '\t' && *s != '\r') s++;
    *n = (size_t)(s - *f);
    *p = s;
    return 1;
}

/* [t, *e) the line's content before a '#', *next the next line. */
static void line_at(const char *t, const char *tend, const char **e, const char **next)
{
    const char *x = (const char *)memchr(t, '\n', (size_t)(tend - t)), *h;
    if (!x) x = tend;
    *next = x < tend ? x + 1 : x;
    h = (const char *)memchr(t, '#', (size_t)(x - t));
    *e = h ? h : x;
}

static int read_points(const char *text, size_t len, ia_fit_obs **obs, int *nobs)
{
    const char *t, *next, *tend = text + len;
    int line = 0, n = 0, j;
    ia_fit_obs *o = NULL;
    size_t lines = 1, i;
    if (has_nul(text, len, "points")) return 0;
    for (i = 0; i < len; i++) lines += text[i] == '\n';
    if (!(o = (ia_fit_obs *)st_arena(lines * sizeof *o))) return !fail("out of memory", NULL, NULL);
    for (t = text; t < tend; t = next) {
        const char *e, *f, *p = t, *fl[3] = {0, 0, 0};
        size_t fn[3] = {0, 0, 0}, nl;
        ia_fix x, y;
        int nf = 0;
        line_at(t, tend, &e, &next);
        line++;
        while (next_field(&p, e, &f, &nl)) {
            fl[0] = fl[1]; fn[0] = fn[1];
            fl[1] = fl[2]; fn[1] = fn[2];
            fl[2] = f; fn[2] = nl;
            nf++;
        }
        if (nf == 0) continue;
        if (nf < 3) return !fail_line("points", line, "expected `joint x y`");
        if (dec_fix(fl[1], fn[1], &x) != NUM_OK || dec_fix(fl[2], fn[2], &y) != NUM_OK) {
            sb b = err_sb();
            sb_s(&b, "points:");
            sb_i(&b, line);
            sb_s(&b, ": not a pixel position (two numbers within +-32767.99998): '");
            sb_sn(&b, fl[1], fn[1]);
            sb_c(&b, ' ');
            sb_sn(&b, fl[2], fn[2]);
            sb_c(&b, '\'');
            sb_end(&b);
            return 0;
        }
        {
            const char *ns = t;
            size_t nlen;
            while (*ns == ' ' || *ns == '\t') ns++;
            nlen = (size_t)(fl[0] + fn[0] - ns);
            for (j = 0; j < sk.njoints; j++)
                if (strlen(sk.j[j].name) == nlen && !memcmp(sk.j[j].name, ns, nlen)) break;
            if (j == sk.njoints) {
                sb b = err_sb();
                sb_s(&b, "points:");
                sb_i(&b, line);
                sb_s(&b, ": unknown joint '");
                sb_sn(&b, ns, nlen);
                sb_c(&b, '\'');
                sb_end(&b);
                return 0;
            }
        }
        o[n].joint = (int16_t)j;
        o[n].u = x;
        o[n].v = y;
        n++;
    }
    if (n == 0) return !fail("points: no joints given", NULL, NULL);
    *obs = o;
    *nobs = n;
    return 1;
}

/* The first keyframe line of text (track.c's cli_read_keyframes). */
static int read_keyframe(const char *text, size_t len, long *index, ia_fix *vals)
{
    const char *t, *next, *tend = text + len;
    int line = 0, nch = sk.nchannels;
    if (has_nul(text, len, "init")) return 0;
    for (t = text; t < tend; t = next) {
        const char *e, *p = t, *f;
        size_t fn;
        int k = 0;
        uint64_t q2;
        int neg, r;
        line_at(t, tend, &e, &next);
        line++;
        if (!next_field(&p, e, &f, &fn)) continue;
        {
            size_t i;
            int ok = fn > 0;
            long v = 0;
            size_t i0 = fn && (f[0] == '+' || f[0] == '-') ? 1 : 0;
            ok = fn > i0 && !(f[0] == '-');
            for (i = i0; i < fn && ok; i++) {
                ok = f[i] >= '0' && f[i] <= '9' && v <= (2147483647L - (f[i] - '0')) / 10;
                if (ok) v = v * 10 + (f[i] - '0');
            }
            if (fn == 2 && f[0] == '-' && f[1] == '0') ok = 1, v = 0;
            if (!ok) {
                sb b = err_sb();
                sb_s(&b, "init:");
                sb_i(&b, line);
                sb_s(&b, ": not a frame index: '");
                sb_sn(&b, f, fn > 40 ? 40 : fn);
                sb_s(&b, "' (a whole number 0..2147483647)");
                sb_end(&b);
                return 0;
            }
            *index = v;
        }
        while (next_field(&p, e, &f, &fn)) {
            r = dec_q2(f, fn, &q2, &neg);
            if (r == NUM_OK && q2 >= (uint64_t)2 * IA_FIX_MAX) r = NUM_RANGE;
            if (r != NUM_OK) {
                sb b = err_sb();
                sb_s(&b, "init:");
                sb_i(&b, line);
                sb_s(&b, r == NUM_RANGE ? ": channel value out of range: '" : ": not a number: '");
                sb_sn(&b, f, fn > 40 ? 40 : fn);
                sb_c(&b, '\'');
                if (r == NUM_RANGE) sb_s(&b, " (-32767.99998..32767.99998)");
                sb_end(&b);
                return 0;
            }
            if (k < nch) vals[k] = q2_fix(q2, neg);
            k++;
        }
        if (k != nch) {
            sb b = err_sb();
            sb_s(&b, "init:");
            sb_i(&b, line);
            sb_s(&b, ": ");
            sb_i(&b, k);
            sb_s(&b, " channel values, the skeleton has ");
            sb_i(&b, nch);
            sb_end(&b);
            return 0;
        }
        return 1;
    }
    return !fail("init: no keyframe line", NULL, NULL);
}

static double st_sqrt(double x) { return __builtin_sqrt(x); }

/* fit.c's starting pose without --init: the same double arithmetic (IEEE
 * on wasm as on the host), st_sqrt correctly rounded as libm's sqrt. */
#define FIT_SQRT st_sqrt
#include "examples/invanim/fit_rest.h"

static int nodes_in_view(const ia_fix *vals, const ia_camera *c)
{
    static ia_pose p;
    static ia_xform w[INVANIM_MAX_JOINTS];
    int j, n = 0;
    ia_pose_from_channels(&sk, vals, &p);
    ia_fk(&sk, &p, w);
    for (j = 0; j < sk.njoints; j++) {
        ia_fix u, v, d;
        if (ia_camera_project(c, w[j].t, &u, &v, &d) && u >= 0 && v >= 0 && u <= ia_fix_from_int(c->width) &&
            v <= ia_fix_from_int(c->height))
            n++;
    }
    return n;
}

/* `index values` (the BVH writer's numbers, as invanim fit writes the
 * keyframe line) into st_out. */
static int out_keyframe(long index, const ia_fix *v)
{
    size_t ll = ia_bvh_write_frame(&sk, v, NULL, 0) + 1;
    char *line;
    sb o;
    if (!(line = (char *)st_arena(ll + 16))) return fail("out of memory", NULL, NULL);
    o.p = line;
    o.n = 0;
    o.cap = ll + 16;
    sb_i(&o, index);
    sb_c(&o, ' ');
    ia_bvh_write_frame(&sk, v, line + o.n, o.cap - o.n);
    st_out = line;
    st_outlen = o.n + ll - 1;
    return 0;
}

/* invanim fit --skeleton S --camera C --points P [--init I] [--frame N]
 * [--depth-search]: the keyframe line into st_out, the summary into
 * st_info.  init_len 0: no --init; frame < 0: no --frame.  flags: 1 the
 * depth search; 2 the page's preview while a joint is dragged (not the
 * CLI's fit: no depth-flip restarts, at most 6 LM trials, meant to start
 * from the last fit). */
EXPORT(st_fit) int st_fit(const char *skel, size_t skel_len, const char *cam_arg, size_t cam_len, const char *pts,
                          size_t pts_len, const char *init_text, size_t init_len, int frame, int flags)
{
    static ia_pose init, out;
    ia_camera cam;
    ia_fit_obs *obs = NULL;
    ia_fit_report rep;
    ia_fit_params fp;
    ia_status st;
    long index = 0;
    int nobs = 0, i;
    size_t need;
    void *work;
    st_out = NULL;
    st_outlen = 0;
    st_msg[0] = 0;
    if (!parse_camera(cam_arg, cam_len, &cam)) return 1;
    if (load_bvh(skel, skel_len)) return 1;
    memset(values, 0, sizeof values);
    if (!read_points(pts, pts_len, &obs, &nobs)) return 1;
    if (init_len) {
        if (!read_keyframe(init_text, init_len, &index, values)) return 1;
    } else if (sk.nframes > 0) {
        ia_bvh_reader rd;
        ia_bvh_error e;
        ia_bvh_reader_init(&rd, skel, skel_len, motion_at, motion_line);
        if (ia_bvh_next_frame(&rd, &sk, values, &e) != IA_OK) return fail_line("BVH", e.line, e.msg);
    } else {
        rest_init(&sk, &cam, obs, nobs, values);
    }
    {
        int inside = 0;
        for (i = 0; i < nobs; i++)
            inside += obs[i].u >= 0 && obs[i].v >= 0 && obs[i].u <= ia_fix_from_int(cam.width) &&
                      obs[i].v <= ia_fix_from_int(cam.height);
        if (!inside)
            return fail("points: none of the clicked points is inside the camera's image (--camera)", NULL, NULL);
        if (!nodes_in_view(values, &cam))
            return fail("--camera: the camera sees no joint of the initial pose: all behind it or outside its "
                        "image; give a camera that sees the body or an initial pose in its view",
                        NULL, NULL);
    }
    memcpy(prevv, values, (size_t)sk.nchannels * sizeof *values);
    ia_pose_from_channels(&sk, values, &init);
    need = ia_fit_work_bytes(&sk, nobs);
    if (!(work = st_arena(need ? need : 1))) return fail("out of memory", NULL, NULL);
    ia_fit_default_params(&fp);
    if (flags & 1) fp.depth_evals = 12;
    if (flags & 2) {
        fp.flip_iters = 0;
        fp.max_iters = 6;
    }
    st = ia_fit_pose(&sk, &cam, obs, nobs, &init, &fp, work, need, &out, &rep);
    if (st != IA_OK && st != IA_ERR_NOCONV)
        return fail(ia_strerror(st), st == IA_ERR_ARG ? " (is every clicked joint in front of the camera?)" : "",
                    NULL);
    {
        sb b;
        b.p = st_msg;
        b.n = 0;
        b.cap = sizeof st_msg;
        sb_i(&b, nobs);
        sb_s(&b, " points, ");
        sb_i(&b, rep.iters);
        sb_s(&b, " iterations, rms reprojection error ");
        fix_dec(&b, rep.rms_px, 3);
        sb_s(&b, " px (initial ");
        fix_dec(&b, rep.rms_init_px, 3);
        sb_s(&b, " px)");
        if (st == IA_ERR_NOCONV) sb_s(&b, "; warning: iteration limit reached before convergence");
        sb_end(&b);
    }
    ia_pose_to_channels(&sk, &out, prevv, values);
    if (frame >= 0) index = frame;
    return out_keyframe(index, values);
}

/* ---- the page's overlay: a pose's joints in the image ------------------------- */
/* The pose of BVH frame `frame`, or of the keyframe line kf when kf_len > 0,
 * through the camera: one line `joint parent u v` per joint (parent -1 for
 * the root; u v 6 decimals, or `-` `-` when behind the camera). */
EXPORT(st_pose2d) int st_pose2d(const char *text, size_t len, const char *cam_arg, size_t cam_len, int frame,
                                const char *kf, size_t kf_len)
{
    ia_camera cam;
    sb o;
    size_t cap;
    int j;
    st_out = NULL;
    st_outlen = 0;
    if (!parse_camera(cam_arg, cam_len, &cam)) return 1;
    if (load_bvh(text, len)) return 1;
    if (kf_len) {
        long index;
        if (!read_keyframe(kf, kf_len, &index, values)) return 1;
    } else {
        ia_bvh_reader rd;
        ia_bvh_error e;
        int f;
        if (frame < 0 || frame >= sk.nframes) return fail("frame: out of the motion's range", NULL, NULL);
        ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
        for (f = 0; f <= frame; f++)
            if (ia_bvh_next_frame(&rd, &sk, values, &e) != IA_OK) return fail_line("BVH", e.line, e.msg);
    }
    ia_pose_from_channels(&sk, values, &pose);
    ia_fk(&sk, &pose, world);
    cap = (size_t)sk.njoints * (INVANIM_MAX_NAME + 48) + 1;
    if (!(o.p = (char *)st_arena(cap))) return fail("out of memory", NULL, NULL);
    o.n = 0;
    o.cap = cap;
    for (j = 0; j < sk.njoints; j++) {
        ia_fix u, v, d;
        sb_s(&o, sk.j[j].name);
        sb_c(&o, ' ');
        sb_i(&o, sk.j[j].parent);
        if (ia_camera_project(&cam, world[j].t, &u, &v, &d)) {
            sb_c(&o, ' ');
            fix_dec(&o, u, 6);
            sb_c(&o, ' ');
            fix_dec(&o, v, 6);
        } else {
            sb_s(&o, " - -");
        }
        sb_c(&o, '\n');
    }
    if (o.n >= o.cap) return fail("internal error: the overlay does not fit", NULL, NULL);
    st_out = o.p;
    st_outlen = o.n;
    return 0;
}

/* ---- keyframe lines -------------------------------------------------------------- */
/* The first keyframe line of kf read as invanim fit --init and track
 * --keyframes read it, written back (`index values`, 6 decimals): the
 * page checks a keyframe file with it, the tests the decimal reader. */
EXPORT(st_keyframe) int st_keyframe(const char *text, size_t len, const char *kf, size_t kf_len)
{
    long index = 0;
    st_out = NULL;
    st_outlen = 0;
    if (load_bvh(text, len)) return 1;
    if (!read_keyframe(kf, kf_len, &index, values)) return 1;
    return out_keyframe(index, values);
}

/* ---- a limb's depth flipped (the page's one action against a depth flip) ------ */
/* The keyframe kf with the bone from joint j's parent to j mirrored through
 * the plane at the parent perpendicular to the camera's ray to it (the
 * other of the two depths one view cannot tell apart), the limb below it
 * turning with it: the parent's rotation turned by the rotation taking the
 * bone to its mirror image.  Written as a keyframe line (the same index),
 * the init of a fit (invanim fit --init) that then settles the rest. */
EXPORT(st_flip) int st_flip(const char *text, size_t len, const char *cam_arg, size_t cam_len, const char *kf,
                            size_t kf_len, int j)
{
    ia_camera cam;
    ia_rot3 q, wt, tmp;
    double d[3], r[3], e[3], m[3], ax[3], dn, rn, dr, an, c, ang;
    long index = 0;
    int p, k, i;
    st_out = NULL;
    st_outlen = 0;
    if (!parse_camera(cam_arg, cam_len, &cam)) return 1;
    if (load_bvh(text, len)) return 1;
    if (!read_keyframe(kf, kf_len, &index, values)) return 1;
    if (j < 0 || j >= sk.njoints || (p = sk.j[j].parent) < 0)
        return fail("flip: a joint with a parent is needed (the bone from it is mirrored)", NULL, NULL);
    if (!sk.j[p].has_rot) return fail("flip: the joint's parent has no rotation channels", NULL, NULL);
    memcpy(prevv, values, (size_t)sk.nchannels * sizeof *values);
    ia_pose_from_channels(&sk, values, &pose);
    ia_fk(&sk, &pose, world);
    /* the eye: -R^T t */
    for (i = 0; i < 3; i++) {
        e[i] = 0;
        for (k = 0; k < 3; k++)
            e[i] -= ia_unit_to_double(cam.world_to_cam.r.m[k][i]) *
                    ia_fix_to_double(k == 0 ? cam.world_to_cam.t.x : k == 1 ? cam.world_to_cam.t.y : cam.world_to_cam.t.z);
    }
    d[0] = ia_fix_to_double(world[j].t.x) - ia_fix_to_double(world[p].t.x);
    d[1] = ia_fix_to_double(world[j].t.y) - ia_fix_to_double(world[p].t.y);
    d[2] = ia_fix_to_double(world[j].t.z) - ia_fix_to_double(world[p].t.z);
    r[0] = ia_fix_to_double(world[p].t.x) - e[0];
    r[1] = ia_fix_to_double(world[p].t.y) - e[1];
    r[2] = ia_fix_to_double(world[p].t.z) - e[2];
    dn = st_sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    rn = st_sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    if (dn < 1e-6 || rn < 1e-6) return fail("flip: the bone has no length, or its joint is at the eye", NULL, NULL);
    dr = (d[0] * r[0] + d[1] * r[1] + d[2] * r[2]) / rn;
    for (i = 0; i < 3; i++) m[i] = d[i] - 2 * dr * r[i] / rn;
    ax[0] = d[1] * m[2] - d[2] * m[1];
    ax[1] = d[2] * m[0] - d[0] * m[2];
    ax[2] = d[0] * m[1] - d[1] * m[0];
    an = st_sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    c = (d[0] * m[0] + d[1] * m[1] + d[2] * m[2]) / (dn * dn);
    if (an < 1e-9 * dn * dn) return fail("flip: the bone lies in the image plane or along the ray: its mirror is itself",
                                         NULL, NULL);
    /* the angle from its cosine and sine (no libm): atan2 by the core */
    ang = ia_fix_to_double(ia_fix_atan2(ia_fix_from_double(an / (dn * dn)), ia_fix_from_double(c)));
    ia_rot3_from_rotvec(&q, ia_vec3_make(ia_fix_from_double(ax[0] / an * ang), ia_fix_from_double(ax[1] / an * ang),
                                         ia_fix_from_double(ax[2] / an * ang)));
    /* rot[p]' = world[parent(p)].r^T q world[p].r (the root: q world[p].r) */
    ia_rot3_mul(&q, &world[p].r, &tmp);
    if (sk.j[p].parent >= 0) {
        ia_rot3_transpose(&world[sk.j[p].parent].r, &wt);
        ia_rot3_mul(&wt, &tmp, &pose.rot[p]);
    } else {
        pose.rot[p] = tmp;
    }
    ia_pose_to_channels(&sk, &pose, prevv, values);
    return out_keyframe(index, values);
}

/* ---- shot assessment: invanim previs ------------------------------------------ */
/* examples/invanim/previs.c's steps over the same core calls and the same
 * double arithmetic (IEEE on wasm as on the host; floor and sqrt are exact
 * wasm instructions, as glibc's): the report it prints, byte for byte, the
 * camera of every output frame (its --cameras line) and every frame of its
 * cut (its OUT.y4m).  The page's order: st_previs_parse (the script), one
 * st_previs_motion per actor (its BVH), st_previs_run (the report), then
 * st_previs_frame / st_previs_camera for any output frame; the state lives
 * in the arena from the parse on (JS pins it after the run).  The steps
 * around the core's calls are previs.c's own (previs_scene.h). */
#define PV_FLOOR __builtin_floor
#define PV_FABS __builtin_fabs
#include "examples/invanim/previs_scene.h"

static ia_previs_script pv_sc;
static pv_actor pv_act[INVANIM_PREVIS_MAX_ACTORS];
static int pv_nact, pv_w, pv_h, pv_frames, pv_ran;
static int pv_first[INVANIM_PREVIS_MAX_SHOTS], pv_n[INVANIM_PREVIS_MAX_SHOTS];
static ia_previs_cam *pv_cams; /* one per output frame */
static double pv_fps;

/* printf("%.Nf", x) for a finite double below 2^63, N in 0..3: the exact
 * binary value rounded, an exact tie to even (as glibc). */
static void dbl_dec(sb *b, double x, int nd)
{
    union { double d; uint64_t u; } c;
    uint64_t m, scale = 1, ip, fp, rem, half;
    int e, k, neg;
    c.d = x;
    neg = (int)(c.u >> 63);
    e = (int)((c.u >> 52) & 0x7FF);
    m = c.u & (((uint64_t)1 << 52) - 1);
    if (e) m |= (uint64_t)1 << 52;
    else e = 1;
    e -= 1075; /* x = m 2^e */
    for (k = 0; k < nd; k++) scale *= 10;
    if (e >= 0) {
        ip = e < 11 ? m << e : m; /* the scripts' numbers stay far below 2^63 */
        fp = 0;
    } else if (e > -64) {
        /* m scale < 2^53 10^6 < 2^73: split m into its integer and fraction */
        uint64_t frac, t;
        int s = -e;
        ip = s < 64 ? m >> s : 0;
        frac = s < 64 ? m & (((uint64_t)1 << s) - 1) : m; /* frac / 2^s */
        /* fp = round(frac scale / 2^s), half to even: in pieces so nothing
         * overflows (frac < 2^53, scale <= 10^6 < 2^20) */
        if (s <= 43) {
            t = frac * scale;
            fp = t >> s;
            rem = t & (((uint64_t)1 << s) - 1);
            half = (uint64_t)1 << (s - 1);
        } else {
            /* frac scale / 2^s with s > 43: frac scale < 2^73, so use the
             * 128-bit split: frac = fh 2^32 + fl */
            uint64_t fh = frac >> 32, fl = frac & 0xFFFFFFFFu, hi = fh * scale, lo = fl * scale;
            /* value = (hi 2^32 + lo) / 2^s */
            uint64_t lo_hi = lo >> 32, lo_lo = lo & 0xFFFFFFFFu;
            uint64_t top = hi + lo_hi; /* (top 2^32 + lo_lo) / 2^s */
            int s2 = s - 32;
            fp = s2 < 64 ? top >> s2 : 0;
            /* the remainder against a half, exactly */
            {
                uint64_t rtop = s2 < 64 ? top & (((uint64_t)1 << s2) - 1) : top;
                uint64_t htop = (uint64_t)1 << (s2 - 1); /* half = htop 2^32 */
                if (rtop > htop || (rtop == htop && lo_lo > 0)) rem = 2, half = 1;
                else if (rtop == htop) rem = 1, half = 1;
                else rem = 0, half = 1;
            }
        }
        if (rem > half || (rem == half && (fp & 1))) fp++;
        if (fp >= scale) {
            ip++;
            fp -= scale;
        }
    } else {
        ip = 0;
        fp = 0;
    }
    if (neg) sb_c(b, '-'); /* printf prints -0.00 for a negative that rounds to 0 */
    sb_u(b, ip, 1);
    if (nd) {
        sb_c(b, '.');
        sb_u(b, fp, nd);
    }
}

/* The script: the actors and shots as lines `actor NAME MOTION LINE`, `shot
 * K LINE` (K from 1).  An error: "NAME:LINE: MSG" (name: the script's, as
 * the CLI names its path). */
EXPORT(st_previs_parse) int st_previs_parse(const char *text, size_t len, const char *name, size_t name_len)
{
    ia_previs_error e;
    sb o;
    int a, k;
    size_t cap;
    char nm[128];
    st_out = NULL;
    st_outlen = 0;
    pv_nact = 0;
    pv_ran = 0;
    if (name_len >= sizeof nm) name_len = sizeof nm - 1;
    memcpy(nm, name, name_len);
    nm[name_len] = 0;
    if (ia_previs_parse(text, len, &pv_sc, &e) != IA_OK) return fail_line(nm, e.line, e.msg);
    cap = (size_t)pv_sc.nactors * (INVANIM_MAX_NAME + IA_PREVIS_PATH + 24) + (size_t)pv_sc.nshots * 32 + 1;
    if (!(o.p = (char *)st_arena(cap))) return fail("out of memory", NULL, NULL);
    o.n = 0;
    o.cap = cap;
    for (a = 0; a < pv_sc.nactors; a++) {
        sb_s(&o, "actor ");
        sb_s(&o, pv_sc.actor[a].name);
        sb_c(&o, ' ');
        sb_s(&o, pv_sc.actor[a].motion);
        sb_c(&o, ' ');
        sb_i(&o, pv_sc.actor[a].line);
        sb_c(&o, '\n');
    }
    for (k = 0; k < pv_sc.nshots; k++) {
        sb_s(&o, "shot ");
        sb_i(&o, k + 1);
        sb_c(&o, ' ');
        sb_i(&o, pv_sc.shot[k].line);
        sb_c(&o, '\n');
    }
    st_out = o.p;
    st_outlen = o.n;
    return 0;
}

/* Actor a's motion (the actors in the script's order, after st_previs_parse):
 * every frame's forward kinematics, the body found, placed and the shots'
 * joints resolved.  Errors name the motion (mname) or the script's line. */
EXPORT(st_previs_motion) int st_previs_motion(int a, const char *text, size_t len, const char *mname, size_t mlen,
                                              const char *name, size_t name_len)
{
    pv_actor *ac;
    ia_bvh_reader rd;
    ia_bvh_error be;
    ia_previs_error pe;
    ia_fix *vals;
    ia_status st;
    size_t mat;
    int ml, f;
    char mn[IA_PREVIS_PATH + 8], nm[128];
    if (mlen >= sizeof mn) mlen = sizeof mn - 1;
    memcpy(mn, mname, mlen);
    mn[mlen] = 0;
    if (name_len >= sizeof nm) name_len = sizeof nm - 1;
    memcpy(nm, name, name_len);
    nm[name_len] = 0;
    if (a != pv_nact || a >= pv_sc.nactors) return fail("previs: the motions in the script's actor order", NULL, NULL);
    ac = &pv_act[a];
    if (ia_bvh_parse(text, len, &ac->s, &mat, &ml, &be) != IA_OK) return fail_line(mn, be.line, be.msg);
    if (ac->s.nframes <= 0) {
        sb b = err_sb();
        sb_s(&b, mn);
        sb_s(&b, ": no frames (actor ");
        sb_s(&b, pv_sc.actor[a].name);
        sb_s(&b, ", ");
        sb_s(&b, nm);
        sb_c(&b, ':');
        sb_i(&b, pv_sc.actor[a].line);
        sb_c(&b, ')');
        sb_end(&b);
        return 1;
    }
    ac->nframes = ac->s.nframes;
    ac->fps = ac->s.frame_ns > 0 ? 1e9 / (double)ac->s.frame_ns : 30.0;
    ac->world = (ia_xform *)st_arena((size_t)ac->nframes * (size_t)ac->s.njoints * sizeof(ia_xform));
    vals = (ia_fix *)st_arena(((size_t)ac->s.nchannels + 1) * sizeof *vals);
    if (!ac->world || !vals) return fail("out of memory", NULL, NULL);
    memset(vals, 0, ((size_t)ac->s.nchannels + 1) * sizeof *vals);
    ia_bvh_reader_init(&rd, text, len, mat, ml);
    for (f = 0; f < ac->nframes; f++) {
        st = ia_bvh_next_frame(&rd, &ac->s, vals, &be);
        if (st != IA_OK) return fail_line(mn, be.line, st == IA_ERR_EOF ? "fewer frames than declared" : be.msg);
        ia_pose_from_channels(&ac->s, vals, &pose);
        ia_fk(&ac->s, &pose, &ac->world[(size_t)f * (size_t)ac->s.njoints]);
    }
    ia_body_shape_default(&ac->s, &ac->shape);
    if (ia_previs_body_init(&ac->s, &ac->shape, ac->world, &ac->body) != IA_OK) {
        sb b = err_sb();
        sb_s(&b, nm);
        sb_c(&b, ':');
        sb_i(&b, pv_sc.actor[a].line);
        sb_s(&b, ": actor ");
        sb_s(&b, pv_sc.actor[a].name);
        sb_s(&b, ": ");
        sb_s(&b, mn);
        sb_s(&b, " has no pelvis with two legs, a chest, a head and two arms");
        sb_end(&b);
        return 1;
    }
    if (ac->shape.radius[ac->body.head] < ac->body.head_radius) ac->shape.radius[ac->body.head] = ac->body.head_radius;
    ia_previs_place(&ac->body, ac->world, pv_sc.actor[a].x, pv_sc.actor[a].z, pv_sc.actor[a].facing, &ac->place);
    if (ia_previs_resolve(&pv_sc, a, &ac->s, &pe) != IA_OK) return fail_line(nm, pe.line, pe.msg);
    pv_nact = a + 1;
    return 0;
}

static void pv_nf(sb *o, int n, int first)
{
    if (n <= 0) {
        sb_s(o, "none");
    } else {
        sb_i(o, n);
        sb_c(o, '@');
        sb_i(o, first);
    }
}

/* invanim previs --size WxH's assessment: the report into st_out (what the
 * CLI prints), every output frame's camera kept for st_previs_frame. */
EXPORT(st_previs_run) int st_previs_run(int width, int height, const char *name, size_t name_len)
{
    static ia_previs_view prev_views[INVANIM_PREVIS_MAX_ACTORS];
    const ia_body_shape *shapes[INVANIM_PREVIS_MAX_ACTORS];
    ia_xform *worlds, *prev_worlds;
    ia_previs_view *views;
    ia_previs_cam prev_cam;
    void *work;
    int k, a, f, nmax = 0, frame = 0, findings = 0, nact = pv_nact;
    double lengths[INVANIM_PREVIS_MAX_SHOTS], fps;
    size_t cap;
    ia_status st;
    char nm[128];
    sb o;
    st_out = NULL;
    st_outlen = 0;
    pv_ran = 0;
    if (name_len >= sizeof nm) name_len = sizeof nm - 1;
    memcpy(nm, name, name_len);
    nm[name_len] = 0;
    if (nact != pv_sc.nactors || nact < 1) return fail("previs: every actor's motion is needed first", NULL, NULL);
    if (width < 16 || height < 16 || width > IA_RENDER_MAX_DIM || height > IA_RENDER_MAX_DIM)
        return fail("previs: --size: each of W and H in 16..4096", NULL, NULL);
    for (a = 0; a < nact; a++) shapes[a] = &pv_act[a].shape;
    fps = pv_act[0].fps;
    pv_fps = fps;
    pv_w = width;
    pv_h = height;
    for (k = 0; k < pv_sc.nshots; k++) {
        double t0 = ia_fix_to_double(pv_sc.shot[k].start), t1 = ia_fix_to_double(pv_sc.shot[k].end);
        int n = (int)__builtin_floor((t1 - t0) * fps + 0.5);
        if (n < 1) n = 1;
        pv_n[k] = n;
        pv_first[k] = frame;
        frame += n;
        if (n > nmax) nmax = n;
    }
    pv_frames = frame;
    frame = 0;
    pv_cams = (ia_previs_cam *)st_arena((size_t)pv_frames * sizeof *pv_cams);
    worlds = (ia_xform *)st_arena((size_t)nmax * (size_t)nact * INVANIM_MAX_JOINTS * sizeof(ia_xform));
    views = (ia_previs_view *)st_arena((size_t)nmax * (size_t)nact * sizeof *views);
    prev_worlds = (ia_xform *)st_arena((size_t)nact * INVANIM_MAX_JOINTS * sizeof(ia_xform));
    work = st_arena(IA_PREVIS_SOLVE_BYTES(nmax));
    cap = (size_t)pv_sc.nshots * (200 + 2 * INVANIM_MAX_NAME) + 256;
    o.p = (char *)st_arena(cap);
    o.n = 0;
    o.cap = cap;
    if (!pv_cams || !worlds || !views || !prev_worlds || !work || !o.p) return fail("out of memory", NULL, NULL);
    for (k = 0; k < pv_sc.nshots; k++) {
        const ia_previs_shot *sh = &pv_sc.shot[k];
        double t0 = ia_fix_to_double(sh->start);
        int n = pv_n[k];
        ia_previs_cam *cams = &pv_cams[pv_first[k]];
        ia_previs_shot_report r;
        lengths[k] = n / fps;
        for (f = 0; f < n; f++)
            for (a = 0; a < nact; a++) {
                ia_xform *w = &worlds[((size_t)f * (size_t)nact + (size_t)a) * INVANIM_MAX_JOINTS];
                placed(&pv_act[a], &pv_sc.actor[a], t0 + f / fps, w);
                views[(size_t)f * (size_t)nact + (size_t)a].body = &pv_act[a].body;
                views[(size_t)f * (size_t)nact + (size_t)a].world = w;
            }
        st = ia_previs_solve_shot(&pv_sc, k, views, nact, n, ia_fix_from_double(fps), width, height, work,
                                  IA_PREVIS_SOLVE_BYTES(n), cams);
        if (st != IA_OK) {
            sb b = err_sb();
            sb_s(&b, nm);
            sb_c(&b, ':');
            sb_i(&b, sh->line);
            sb_s(&b, ": shot ");
            sb_i(&b, k + 1);
            sb_s(&b, ": no camera (");
            sb_s(&b, ia_strerror(st));
            sb_s(&b, ")");
            sb_end(&b);
            return 1;
        }
        if (k > 0) {
            ia_previs_cut_report cr;
            ia_vec3 vb[INVANIM_PREVIS_MAX_ACTORS], va[INVANIM_PREVIS_MAX_ACTORS];
            double te = ia_fix_to_double(pv_sc.shot[k - 1].start) + (pv_n[k - 1] - 1) / fps;
            for (a = 0; a < nact; a++) {
                vb[a] = velocity(&pv_act[a], &pv_sc.actor[a], te - 0.2, te);
                va[a] = velocity(&pv_act[a], &pv_sc.actor[a], t0, t0 + 0.2);
            }
            ia_previs_assess_cut(&pv_sc, k - 1, prev_views, views, vb, va, nact, &prev_cam, &cams[0], frame, &cr);
            sb_s(&o, "cut ");
            sb_i(&o, k);
            sb_s(&o, cr.crossed ? " line=crossed" : " line=kept");
            sb_s(&o, cr.jump ? " jump=yes" : " jump=no");
            sb_s(&o, cr.direction == 2 ? " direction=reversed" : cr.direction == 1 ? " direction=kept" : " direction=none");
            sb_s(&o, " frame=");
            sb_i(&o, frame);
            sb_c(&o, '\n');
            findings += cr.crossed + cr.jump + (cr.direction == 2);
        }
        ia_previs_report_init(&r);
        for (f = 0; f < n; f++, frame++)
            ia_previs_assess_frame(&pv_sc, k, &views[(size_t)f * (size_t)nact], nact, shapes, &cams[f], frame, &r);
        ia_previs_report_finish(&r);
        sb_s(&o, "shot ");
        sb_i(&o, k + 1);
        sb_s(&o, " start=");
        fix_dec(&o, sh->start, 2);
        sb_s(&o, " end=");
        fix_dec(&o, sh->end, 2);
        sb_s(&o, " size=");
        sb_s(&o, ia_shot_size_name(sh->size));
        sb_s(&o, " subject=");
        sb_s(&o, pv_sc.actor[sh->actor].name);
        if (sh->joint[0]) {
            sb_c(&o, ':');
            sb_s(&o, sh->joint);
        }
        sb_s(&o, " height=");
        fix_dec(&o, r.height, 2);
        sb_s(&o, " headroom=");
        fix_dec(&o, r.headroom, 2);
        sb_s(&o, " thirds=");
        fix_dec(&o, r.thirds, 2);
        sb_s(&o, " out_of_frame=");
        pv_nf(&o, r.out_frames, r.out_first);
        sb_s(&o, " occluded=");
        pv_nf(&o, r.occ_frames, r.occ_first);
        sb_s(&o, " cut_at_joint=");
        if (r.cut_kind < 0) {
            sb_s(&o, "none");
        } else {
            sb_s(&o, ia_previs_joint_kind_name(r.cut_kind));
            sb_c(&o, '@');
            sb_i(&o, r.cut_first);
        }
        sb_c(&o, '\n');
        findings += (r.out_frames > 0) + (r.occ_frames > 0) + (r.cut_kind >= 0);
        for (a = 0; a < nact; a++) {
            memcpy(&prev_worlds[(size_t)a * INVANIM_MAX_JOINTS],
                   &worlds[((size_t)(n - 1) * (size_t)nact + (size_t)a) * INVANIM_MAX_JOINTS],
                   INVANIM_MAX_JOINTS * sizeof(ia_xform));
            prev_views[a].body = &pv_act[a].body;
            prev_views[a].world = &prev_worlds[(size_t)a * INVANIM_MAX_JOINTS];
        }
        prev_cam = cams[n - 1];
    }
    {
        double mean = 0, var = 0;
        for (k = 0; k < pv_sc.nshots; k++) mean += lengths[k];
        mean /= pv_sc.nshots;
        for (k = 0; k < pv_sc.nshots; k++) var += (lengths[k] - mean) * (lengths[k] - mean);
        var /= pv_sc.nshots;
        sb_s(&o, "summary shots=");
        sb_i(&o, pv_sc.nshots);
        sb_s(&o, " cuts=");
        sb_i(&o, pv_sc.nshots - 1);
        sb_s(&o, " frames=");
        sb_i(&o, frame);
        sb_s(&o, " mean_length=");
        dbl_dec(&o, mean, 2);
        sb_s(&o, " spread=");
        dbl_dec(&o, st_sqrt(var), 2);
        sb_s(&o, " findings=");
        sb_i(&o, findings);
        sb_c(&o, '\n');
    }
    if (o.n >= o.cap) return fail("internal error: the report does not fit", NULL, NULL);
    pv_ran = 1;
    st_out = o.p;
    st_outlen = o.n;
    return 0;
}

EXPORT(st_previs_frames) int st_previs_frames(void) { return pv_ran ? pv_frames : 0; }
EXPORT(st_previs_fps) double st_previs_fps(void) { return pv_ran ? pv_fps : 0; }
EXPORT(st_previs_shot_first) int st_previs_shot_first(int k) { return pv_ran && k >= 0 && k < pv_sc.nshots ? pv_first[k] : -1; }
EXPORT(st_previs_shot_frames) int st_previs_shot_frames(int k) { return pv_ran && k >= 0 && k < pv_sc.nshots ? pv_n[k] : 0; }

static int pv_shot_of(int frame)
{
    int k;
    for (k = pv_sc.nshots - 1; k > 0 && pv_first[k] > frame; k--) continue;
    return k;
}

/* Output frame `frame` of the cut (invanim previs -o OUT.y4m's frame, its
 * luma), after st_previs_run. */
EXPORT(st_previs_frame) int st_previs_frame(int frame, int textured)
{
    static ia_xform w[INVANIM_PREVIS_MAX_ACTORS][INVANIM_MAX_JOINTS];
    const ia_previs_shot *sh;
    const ia_camera *c;
    ia_image im;
    int32_t *zbuf;
    uint8_t *luma;
    double t;
    int k, a;
    st_out = NULL;
    st_outlen = 0;
    if (!pv_ran) return fail("previs: no assessment run yet", NULL, NULL);
    if (frame < 0 || frame >= pv_frames) return fail("previs: frame out of the cut's range", NULL, NULL);
    k = pv_shot_of(frame);
    sh = &pv_sc.shot[k];
    t = ia_fix_to_double(sh->start) + (frame - pv_first[k]) / pv_fps;
    for (a = 0; a < pv_nact; a++) placed(&pv_act[a], &pv_sc.actor[a], t, w[a]);
    c = &pv_cams[frame].cam;
    luma = (uint8_t *)st_arena((size_t)pv_w * (size_t)pv_h);
    zbuf = (int32_t *)st_arena(IA_ZBUF_BYTES(pv_w, pv_h));
    if (!luma || !zbuf) return fail("out of memory", NULL, NULL);
    im.data = luma;
    im.width = pv_w;
    im.height = pv_h;
    im.stride = pv_w;
    ia_render_clear(&im, 64, zbuf);
    draw_grid(luma, c, ia_fix_to_double(w[sh->actor][pv_act[sh->actor].body.pelvis].t.x),
            ia_fix_to_double(w[sh->actor][pv_act[sh->actor].body.pelvis].t.z),
            ia_fix_to_double(pv_act[0].body.height) * 0.5);
    for (a = 0; a < pv_nact; a++) {
        ia_status st = ia_render_body(&pv_act[a].s, &pv_act[a].shape, w[a], c, textured ? IA_RENDER_TEXTURED : 0, &im,
                                      zbuf);
        if (st != IA_OK) return fail("previs: render: ", ia_strerror(st), NULL);
    }
    st_w = pv_w;
    st_h = pv_h;
    st_out = (char *)luma;
    st_outlen = (size_t)pv_w * (size_t)pv_h;
    return 0;
}

/* Output frame `frame`'s camera: its line of invanim previs --cameras
 * (`frame f,cx,cy,W,H:ex,ey,ez:tx,ty,tz`, 4 decimals, no newline). */
EXPORT(st_previs_camera) int st_previs_camera(int frame)
{
    const ia_previs_cam *pc;
    sb o;
    ia_fix v[9];
    int i;
    st_out = NULL;
    st_outlen = 0;
    if (!pv_ran) return fail("previs: no assessment run yet", NULL, NULL);
    if (frame < 0 || frame >= pv_frames) return fail("previs: frame out of the cut's range", NULL, NULL);
    pc = &pv_cams[frame];
    if (!(o.p = (char *)st_arena(256))) return fail("out of memory", NULL, NULL);
    o.n = 0;
    o.cap = 256;
    v[0] = pc->cam.f; v[1] = pc->cam.cx; v[2] = pc->cam.cy;
    v[3] = pc->eye.x; v[4] = pc->eye.y; v[5] = pc->eye.z;
    v[6] = pc->target.x; v[7] = pc->target.y; v[8] = pc->target.z;
    sb_i(&o, frame);
    sb_c(&o, ' ');
    for (i = 0; i < 9; i++) {
        fix_dec(&o, v[i], 4);
        if (i == 2) {
            sb_c(&o, ',');
            sb_i(&o, pc->cam.width);
            sb_c(&o, ',');
            sb_i(&o, pc->cam.height);
        }
        if (i < 8) sb_c(&o, i == 2 || i == 5 ? ':' : ',');
    }
    st_out = o.p;
    st_outlen = o.n;
    return 0;
}

/* ---- tracking between keyframes: invanim track --------------------------------- */
/* track.c's steps over the video's frames held in the arena (frames: n
 * luma planes of the camera's size, one after another): backward before
 * the first keyframe, between keyframes corrected, forward after the last;
 * the output BVH text (hierarchy and one row per frame, the CLI's -o) into
 * st_out, the overlay's luma planes (its --overlay, the stick figure over
 * the frames) at st_track_overlay.  fps_num 0: no F tag (the skeleton's
 * Frame Time, else 1/25 s).  flags: 1 --no-correction, 2 --no-key-check. */
typedef struct tr_ctx {
    const uint8_t *const *slot;
    int n, reverse, width, height;
} tr_ctx;

static ia_status tr_serve(void *user, int k, ia_image *img)
{
    tr_ctx *c = (tr_ctx *)user;
    if (k < 0 || k >= c->n) return IA_ERR_ARG;
    img->data = (uint8_t *)c->slot[c->reverse ? c->n - 1 - k : k];
    img->width = c->width;
    img->height = c->height;
    img->stride = c->width;
    return IA_OK;
}

static uint8_t *tr_overlay;
EXPORT(st_track_overlay) const uint8_t *st_track_overlay(void) { return tr_overlay; }

typedef struct tr_run {
    ia_camera cam;
    ia_body_shape shape;
    ia_track_interval_params ip;
    const uint8_t *frames;
    int nframes, nk;
    long *kfr;
    int *kline;
    ia_fix *kval;
    ia_pose *poses;
    ia_fix *rows;
    void *work;
    size_t work_cap;
    sb *o;
    int emitted;
} tr_run;

static const ia_fix *tr_kv(const tr_run *r, int i) { return r->kval + (size_t)i * (size_t)sk.nchannels; }

static void tr_emit(tr_run *r, const ia_fix *vals, const ia_pose *p, int frame)
{
    size_t npix = (size_t)r->cam.width * (size_t)r->cam.height, ll = ia_bvh_write_frame(&sk, vals, NULL, 0) + 1;
    uint8_t *ov = tr_overlay + (size_t)r->emitted * npix;
    ia_image im;
    if (r->o->n + ll < r->o->cap) ia_bvh_write_frame(&sk, vals, r->o->p + r->o->n, r->o->cap - r->o->n);
    r->o->n += ll - 1;
    memcpy(ov, r->frames + (size_t)frame * npix, npix);
    im.data = ov;
    im.width = r->cam.width;
    im.height = r->cam.height;
    im.stride = r->cam.width;
    ia_fk(&sk, p, world);
    ia_render_body(&sk, &r->shape, world, &r->cam, IA_RENDER_STICK, &im, NULL);
    r->emitted++;
}

/* n frames from video frame `first` (reverse: served from the last down). */
static int tr_interval(tr_run *r, int first, int n, int reverse, int k0, int k1)
{
    static ia_pose key0, key1, kbefore, kafter;
    const uint8_t **sl;
    ia_track_interval_report rep;
    tr_ctx fc;
    ia_status st;
    size_t nch = (size_t)sk.nchannels, npix = (size_t)r->cam.width * (size_t)r->cam.height, need;
    int i, last = k1 >= 0 ? n - 1 : n;
    sl = (const uint8_t **)st_arena((size_t)n * sizeof *sl);
    r->poses = (ia_pose *)st_arena((size_t)n * sizeof *r->poses);
    r->rows = (ia_fix *)st_arena((size_t)n * (nch + 1) * sizeof *r->rows);
    need = ia_track_interval_work_bytes(&sk, r->cam.width, r->cam.height, n);
    if (need > r->work_cap) {
        r->work = st_arena(need);
        r->work_cap = need;
    }
    if (!sl || !r->poses || !r->rows || !r->work) return fail("out of memory", NULL, NULL), 0;
    for (i = 0; i < n; i++) sl[i] = r->frames + (size_t)(first + i) * npix;
    ia_pose_from_channels(&sk, tr_kv(r, k0), &key0);
    if (k1 >= 0) ia_pose_from_channels(&sk, tr_kv(r, k1), &key1);
    r->ip.key_before = r->ip.key_after = NULL;
    r->ip.gap_before = r->ip.gap_after = 0;
    if (!reverse && k1 >= 0) {
        if (k0 > 0) {
            ia_pose_from_channels(&sk, tr_kv(r, k0 - 1), &kbefore);
            r->ip.key_before = &kbefore;
            r->ip.gap_before = (int)(r->kfr[k0] - r->kfr[k0 - 1]);
        }
        if (k1 + 1 < r->nk) {
            ia_pose_from_channels(&sk, tr_kv(r, k1 + 1), &kafter);
            r->ip.key_after = &kafter;
            r->ip.gap_after = (int)(r->kfr[k1 + 1] - r->kfr[k1]);
        }
    }
    fc.slot = sl;
    fc.n = n;
    fc.reverse = reverse;
    fc.width = r->cam.width;
    fc.height = r->cam.height;
    memset(&rep, 0, sizeof rep);
    st = ia_track_interval(&sk, &r->shape, &r->cam, tr_serve, &fc, n, &key0, k1 >= 0 ? &key1 : NULL, &r->ip,
                           r->poses, r->work, r->work_cap, &rep);
    if (st != IA_OK && st != IA_ERR_NOCONV) return fail("track: ", ia_strerror(st), NULL), 0;
    memcpy(r->rows, tr_kv(r, k0), nch * sizeof *r->rows);
    for (i = 1; i < last; i++)
        ia_pose_to_channels(&sk, &r->poses[i], r->rows + (size_t)(i - 1) * nch, r->rows + (size_t)i * nch);
    if (reverse) {
        for (i = n - 1; i >= 1; i--) tr_emit(r, r->rows + (size_t)i * nch, &r->poses[i], first + n - 1 - i);
    } else {
        for (i = 0; i < last; i++) tr_emit(r, r->rows + (size_t)i * nch, i ? &r->poses[i] : &key0, first + i);
    }
    return 1;
}

/* "keyframes:LINE" m1 v1 m2 [v2] m3 (v2 < 0: left out); returns 1. */
static int tr_kf_fail(int line, const char *m1, long v1, const char *m2, long v2, const char *m3)
{
    sb b = err_sb();
    sb_s(&b, "keyframes:");
    sb_i(&b, line);
    sb_s(&b, m1);
    sb_i(&b, v1);
    sb_s(&b, m2);
    if (v2 >= 0) sb_i(&b, v2);
    sb_s(&b, m3);
    sb_end(&b);
    return 1;
}

EXPORT(st_track) int st_track(const char *skel, size_t skel_len, const char *cam_arg, size_t cam_len,
                              const char *kf, size_t kf_len, const uint8_t *frames, int nframes, int fps_num,
                              int fps_den, int flags)
{
    static tr_run r;
    const char *t, *next, *tend = kf + kf_len;
    size_t nlines = 1, i, hl, cap, npix;
    int line = 0, k;
    sb o;
    st_out = NULL;
    st_outlen = 0;
    tr_overlay = NULL;
    memset(&r, 0, sizeof r);
    if (!parse_camera(cam_arg, cam_len, &r.cam)) return 1;
    if (load_bvh(skel, skel_len)) return 1;
    if (nframes < 1) return fail("video: no frames", NULL, NULL);
    r.frames = frames;
    r.nframes = nframes;
    if (has_nul(kf, kf_len, "keyframes")) return 1;
    for (i = 0; i < kf_len; i++) nlines += kf[i] == '\n';
    r.kfr = (long *)st_arena(nlines * sizeof *r.kfr);
    r.kline = (int *)st_arena(nlines * sizeof *r.kline);
    r.kval = (ia_fix *)st_arena(nlines * ((size_t)sk.nchannels + 1) * sizeof *r.kval);
    if (!r.kfr || !r.kline || !r.kval) return fail("out of memory", NULL, NULL);
    /* each keyframe line as fit --init reads one (its message's line fixed up) */
    for (t = kf; t < tend; t = next) {
        const char *e, *p, *f;
        size_t fn;
        line_at(t, tend, &e, &next);
        line++;
        p = t;
        if (!next_field(&p, e, &f, &fn)) continue;
        if (!read_keyframe(t, (size_t)(e - t), &r.kfr[r.nk], r.kval + (size_t)r.nk * (size_t)sk.nchannels)) {
            char rest[320];
            const char *c = st_err + 5; /* "init:1: ..." */
            sb b;
            while (*c && *c != ':') c++;
            memcpy(rest, c, sizeof rest - 1);
            rest[sizeof rest - 1] = 0;
            b = err_sb();
            sb_s(&b, "keyframes:");
            sb_i(&b, line);
            sb_s(&b, rest);
            sb_end(&b);
            return 1;
        }
        r.kline[r.nk++] = line;
    }
    if (!r.nk) return fail("keyframes: no keyframe line", NULL, NULL);
    for (k = 1; k < r.nk; k++)
        if (r.kfr[k] <= r.kfr[k - 1])
            return tr_kf_fail(r.kline[k], ": frame ", r.kfr[k], " is not after the keyframe before it (frame ",
                              r.kfr[k - 1], "); keyframes go in increasing frame order");
    for (k = 0; k < r.nk; k++) {
        if (r.kfr[k] >= nframes)
            return tr_kf_fail(r.kline[k], ": frame ", r.kfr[k], " is past the video's last frame ", nframes - 1, "");
        if (!nodes_in_view(tr_kv(&r, k), &r.cam))
            return tr_kf_fail(r.kline[k], ": the camera sees no joint of keyframe ", r.kfr[k], "", -1, "");
    }
    ia_body_shape_default(&sk, &r.shape);
    ia_track_interval_default_params(&sk, &r.ip);
    r.ip.correct = !(flags & 1);
    r.ip.check_keys = !(flags & 2);
    if (fps_num > 0 || sk.frame_ns <= 0) {
        int num = fps_num > 0 ? fps_num : 25, den = fps_num > 0 ? fps_den : 1;
        sk.frame_ns = (int64_t)__builtin_floor(1e9 * den / num + 0.5);
    }
    npix = (size_t)r.cam.width * (size_t)r.cam.height;
    tr_overlay = (uint8_t *)st_arena(npix * (size_t)nframes);
    hl = ia_bvh_write_hierarchy(&sk, nframes, NULL, 0) + 1;
    cap = hl + (size_t)nframes * (16 * (size_t)sk.nchannels + 4); /* a value: at most 13 characters and a space */
    o.p = (char *)st_arena(cap);
    o.n = 0;
    o.cap = cap;
    if (!tr_overlay || !o.p) return fail("out of memory", NULL, NULL);
    ia_bvh_write_hierarchy(&sk, nframes, o.p, o.cap);
    o.n = hl - 1;
    r.o = &o;
    {
        int nk = r.nk, k0 = (int)r.kfr[0], klast = (int)r.kfr[nk - 1];
        if (k0 > 0 && !tr_interval(&r, 0, k0 + 1, 1, 0, -1)) return 1;
        for (k = 0; k + 1 < nk; k++)
            if (!tr_interval(&r, (int)r.kfr[k], (int)(r.kfr[k + 1] - r.kfr[k]) + 1, 0, k, k + 1)) return 1;
        if (klast < nframes - 1) {
            if (!tr_interval(&r, klast, nframes - klast, 0, nk - 1, -1)) return 1;
        } else {
            static ia_pose key;
            ia_pose_from_channels(&sk, tr_kv(&r, nk - 1), &key);
            tr_emit(&r, tr_kv(&r, nk - 1), &key, klast);
        }
    }
    if (o.n >= o.cap) return fail("internal error: the tracked BVH does not fit", NULL, NULL);
    if (r.emitted != nframes) return fail("internal error: frames missed", NULL, NULL);
    st_out = o.p;
    st_outlen = o.n;
    return 0;
}
