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

/* Error report: the line and a message (err may be NULL). */
static ia_status ia__bvh_fail(ia_bvh_error *err, int line, ia_status st, const char *m1,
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
    ia_fix nf;
    ia_status st;
    if (j->end_site) return ia__bvh_fail(err, line, IA_ERR_FORMAT, "End Site with CHANNELS", NULL, 0, NULL);
    if (j->nchannels || j->has_pos || j->has_rot)
        return ia__bvh_fail(err, line, IA_ERR_FORMAT, "CHANNELS given twice", NULL, 0, NULL);
    if (!ia__next_word(c, &w, &wl, &wline))
        return ia__bvh_fail(err, wline, IA_ERR_TRUNCATED, "file ends in CHANNELS", NULL, 0, NULL);
    st = ia__parse_fix(w, wl, &nf);
    n = -1;
#ifdef INVANIM_FLOAT
    if (!st && nf == (float)(int)nf) n = (int)nf;
#else
    if (!st && (nf & 0xFFFF) == 0) n = nf >> 16;
#endif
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
    ia_fix nf;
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
            int64_t nfr;
            if (!ia__next_word(&c, &w, &wl, &line) || !ia__eqi(w, wl - (wl && w[wl - 1] == ':'), "Frames") ||
                !ia__colon(&c, w, wl))
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "expected 'Frames:' after MOTION", NULL, 0, NULL);
            if ((st = ia__want_fix(&c, &nf, err, "Frames:"))) return st;
#ifdef INVANIM_FLOAT
            nfr = nf >= 0 && nf < 2147483647.0f && nf == (float)(int64_t)nf ? (int64_t)nf : -1;
#else
            nfr = nf >= 0 && (nf & 0xFFFF) == 0 ? nf >> 16 : -1;
#endif
            if (nfr < 0)
                return ia__bvh_fail(err, line, IA_ERR_FORMAT, "Frames: is not a count", NULL, 0, NULL);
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
