/*
 * camera_arg.c - the --camera argument: f,cx,cy,W,H:ex,ey,ez:tx,ty,tz
 * (focal length and principal point in pixels, image size, eye and target
 * in the BVH's world coordinates; world up +Y, image x right, y down).
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char *const field_name[11] = {
    "focal length f", "principal point cx", "principal point cy", "image width W",
    "image height H", "eye x", "eye y", "eye z", "target x", "target y", "target z"};

/* One field [s, e): a plain decimal number (no spaces, finite). */
static int parse_field(const char *sub, int k, const char *s, size_t n, double *out)
{
    char buf[64];
    double v = 0;
    if (n == 0) {
        fprintf(stderr, "invanim %s: --camera: %s is empty\n", sub, field_name[k]);
        return 0;
    }
    if (n >= sizeof buf) {
        fprintf(stderr, "invanim %s: --camera: %s is too long\n", sub, field_name[k]);
        return 0;
    }
    memcpy(buf, s, n);
    buf[n] = 0;
    if (cli_double_text(s, n, -1e300, 1e300, &v) != CLI_NUM_OK) {
        fprintf(stderr, "invanim %s: --camera: %s '%s' is not a number\n", sub, field_name[k], buf);
        return 0;
    }
    if (k == 3 || k == 4) { /* what the renderer (render, track's model) draws */
        if (strpbrk(buf, ".eE") || v != floor(v) || v < 1 || v > IA_RENDER_MAX_DIM) {
            fprintf(stderr, "invanim %s: --camera: %s '%s' is not an integer in 1..%d\n", sub,
                    field_name[k], buf, IA_RENDER_MAX_DIM);
            return 0;
        }
    } else if (k == 0) {
        if (!(v >= IA_RENDER_MIN_F) || v >= 32767) {
            fprintf(stderr, "invanim %s: --camera: %s '%s' must be at least %d and below 32767 pixels\n",
                    sub, field_name[k], buf, IA_RENDER_MIN_F);
            return 0;
        }
    } else if (!(fabs(v) < 32767)) {
        fprintf(stderr, "invanim %s: --camera: %s '%s' is out of the range -32767..32767\n", sub,
                field_name[k], buf);
        return 0;
    }
    *out = v;
    return 1;
}

int cli_camera(const char *sub, const char *arg, ia_camera *c)
{
    static const int group_size[3] = {5, 3, 3};
    static const char *const group_name[3] = {"f,cx,cy,W,H", "ex,ey,ez", "tx,ty,tz"};
    double v[11], d[3], len, horiz;
    const char *p = arg;
    int g, k = 0, i;
    ia_status st;
    if (!arg || !*arg) {
        fprintf(stderr, "invanim %s: --camera: empty; expected f,cx,cy,W,H:ex,ey,ez:tx,ty,tz\n", sub);
        return 0;
    }
    for (g = 0; g < 3; g++) {
        const char *gend = strchr(p, ':');
        size_t glen = gend ? (size_t)(gend - p) : strlen(p);
        int n = 1;
        for (i = 0; i < (int)glen; i++) n += p[i] == ',';
        if (g < 2 && !gend) {
            fprintf(stderr, "invanim %s: --camera: '%s' has %d part%s, expected 3 "
                            "(f,cx,cy,W,H:ex,ey,ez:tx,ty,tz)\n", sub, arg, g + 1, g ? "s" : "");
            return 0;
        }
        if (g == 2 && gend) {
            fprintf(stderr, "invanim %s: --camera: '%s' has more than 3 parts "
                            "(f,cx,cy,W,H:ex,ey,ez:tx,ty,tz)\n", sub, arg);
            return 0;
        }
        if (n != group_size[g]) {
            fprintf(stderr, "invanim %s: --camera: part %d '%.*s' has %d value%s, expected %d (%s)\n",
                    sub, g + 1, (int)glen, p, n, n == 1 ? "" : "s", group_size[g], group_name[g]);
            return 0;
        }
        {
            const char *q = p, *ge = p + glen, *fe;
            for (i = 0; i < group_size[g]; i++, k++) {
                for (fe = q; fe < ge && *fe != ','; fe++) continue;
                if (!parse_field(sub, k, q, (size_t)(fe - q), &v[k])) return 0;
                q = fe + 1;
            }
        }
        if (gend) p = gend + 1;
    }
    if (!(sqrt(v[5] * v[5] + v[6] * v[6] + v[7] * v[7]) < 32767)) {
        fprintf(stderr, "invanim %s: --camera: the eye is 32767 units or more from the origin "
                        "(out of the fixed-point range)\n", sub);
        return 0;
    }
    for (i = 0; i < 3; i++) d[i] = v[8 + i] - v[5 + i];
    len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    horiz = sqrt(d[0] * d[0] + d[2] * d[2]);
    if (len == 0) {
        fprintf(stderr, "invanim %s: --camera: the eye and the target are the same point\n", sub);
        return 0;
    }
    if (horiz <= 1e-6 * len || horiz < 2.0 / 65536) {
        fprintf(stderr, "invanim %s: --camera: the view from the eye to the target is along %sY "
                        "(world up), so the image's up is undefined; move the eye or the target "
                        "sideways\n", sub, d[1] > 0 ? "+" : "-");
        return 0;
    }
    st = ia_camera_look_at(c, ia_fix_from_double(v[0]), ia_fix_from_double(v[1]),
                           ia_fix_from_double(v[2]), (int)v[3], (int)v[4],
                           ia_vec3_make(ia_fix_from_double(v[5]), ia_fix_from_double(v[6]),
                                        ia_fix_from_double(v[7])),
                           ia_vec3_make(ia_fix_from_double(v[8]), ia_fix_from_double(v[9]),
                                        ia_fix_from_double(v[10])));
    if (st != IA_OK) {
        fprintf(stderr, "invanim %s: --camera: %s\n", sub, ia_strerror(st));
        return 0;
    }
    return 1;
}

int cli_nodes_in_view(const ia_skeleton *s, const ia_fix *values, const ia_camera *c)
{
    static ia_pose p;
    static ia_xform w[INVANIM_MAX_JOINTS];
    int j, n = 0;
    ia_pose_from_channels(s, values, &p);
    ia_fk(s, &p, w);
    for (j = 0; j < s->njoints; j++) {
        ia_fix u, v, d;
        if (ia_camera_project(c, w[j].t, &u, &v, &d) && u >= 0 && v >= 0 &&
            u <= ia_fix_from_int(c->width) && v <= ia_fix_from_int(c->height))
            n++;
    }
    return n;
}
