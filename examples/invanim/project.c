/*
 * invanim project MOTION.bvh --camera C --frame N [--joints J,...] [-o P.txt]
 *
 * The clicks a user would make: one frame's joints (forward kinematics,
 * ia_fk) projected through the pinhole camera (ia_camera_project), written
 * as `joint x y` lines, the format invanim fit --points reads.  A joint
 * behind the camera or outside the image is left out (a user could not
 * click it) and named in a warning; none left is an error.
 */
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char project_help[] =
    "usage: invanim project MOTION.bvh --camera C --frame N [--joints J,...] [-o P.txt]\n"
    "\n"
    "Project one frame of a BVH motion through a camera: the 2-D joint positions a\n"
    "user would click, as `joint x y` lines (pixels, x right, y down, 6 decimals;\n"
    "an End Site is its parent's name plus `_end`), the format of invanim fit\n"
    "--points.  Joints behind the camera or outside the image are left out with a\n"
    "warning naming them; when none is left the camera does not see the body: an\n"
    "error.\n"
    "\n"
    "  MOTION.bvh     the motion\n"
    "  --camera C     f,cx,cy,W,H:ex,ey,ez:tx,ty,tz (focal length, principal point\n"
    "                 and image size in pixels; eye and target in the BVH's world\n"
    "                 coordinates; up is +Y), as for render, fit and track\n"
    "  --frame N      the frame (0-based, below the BVH's frame count)\n"
    "  --joints J,... only these joints, in this order (names as in the BVH,\n"
    "                 comma-separated; default every joint and End Site in file\n"
    "                 order)\n"
    "  -o P.txt       the output (a temporary renamed into place; default: stdout)\n"
    "\n"
    "Example, a round trip through fit:\n"
    "  invanim project walk.bvh --camera C --frame 40 -o clicks.txt\n"
    "  invanim fit --skeleton walk.bvh --camera C --points clicks.txt --frame 40 -o kf.txt\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (messages name FILE:LINE) or no joint in view,\n"
    "2 bad usage.\n";

/* The node named [s, s + n), or -1. */
static int find_joint(const ia_skeleton *s, const char *name, size_t n)
{
    int j;
    for (j = 0; j < s->njoints; j++)
        if (strlen(s->j[j].name) == n && !memcmp(s->j[j].name, name, n)) return j;
    return -1;
}

int ia_cmd_project(int argc, char **argv)
{
    static ia_skeleton s;
    static ia_pose pose;
    static ia_xform world[INVANIM_MAX_JOINTS];
    static int sel[INVANIM_MAX_JOINTS];
    const char *path = NULL, *cam_arg = NULL, *frame_arg = NULL, *joints = NULL, *out = NULL;
    char *text = NULL, *buf = NULL, *omitted = NULL;
    size_t len, motion_at, cap = 0, n = 0, olen = 0;
    int motion_line, i, k, nsel = 0, frame = -1, rc = 1, nomit = 0;
    ia_fix *values = NULL;
    ia_camera cam;
    ia_bvh_reader rd;
    ia_bvh_error berr;
    ia_status st;

    if (cli_wants_help(argc, argv)) {
        fputs(project_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        const char **dst = !strcmp(argv[i], "--camera") ? &cam_arg
                           : !strcmp(argv[i], "--frame") ? &frame_arg
                           : !strcmp(argv[i], "--joints") ? &joints
                           : !strcmp(argv[i], "-o")      ? &out
                                                         : NULL;
        if (dst) {
            if (!(*dst = cli_value("project", argc, argv, &i))) return 2;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim project: unknown option '%s' (see invanim project --help)\n", argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "invanim project: one BVH file only (see invanim project --help)\n");
            return 2;
        }
    }
    if (!path || !cam_arg || !frame_arg) {
        fprintf(stderr, "invanim project: %s needed (see invanim project --help)\n",
                !path ? "a BVH file is" : !cam_arg ? "--camera is" : "--frame N is");
        return 2;
    }
    if (!cli_int("project", "--frame", frame_arg, 0, 2147483647L, &frame)) return 2;
    {
        int k = cli_camera_for("project", cam_arg, path, NULL, &cam);
        if (k <= 0) return k ? 1 : 2;
    }
    if (out && strcmp(out, "-")) {
        const char *ins[1];
        ins[0] = path;
        if (!cli_outputs_distinct("project", &out, 1, ins, 1)) return 2;
    }
    if (!cli_read_bvh("project", path, &s, &text, &len, &motion_at, &motion_line)) return 1;
    if (frame >= s.nframes) {
        fprintf(stderr, "invanim project: --frame %d: %s has %d frame%s (0..%d)\n", frame, path,
                s.nframes, s.nframes == 1 ? "" : "s", s.nframes - 1);
        goto done;
    }
    if (joints) {
        const char *p = joints;
        for (;;) {
            const char *e = strchr(p, ',');
            size_t nl = e ? (size_t)(e - p) : strlen(p);
            int j = find_joint(&s, p, nl);
            if (j < 0) {
                fprintf(stderr, "invanim project: --joints: %s has no joint '%.*s'\n", path, (int)nl, p);
                rc = 2;
                goto done;
            }
            if (nsel == INVANIM_MAX_JOINTS) {
                fprintf(stderr, "invanim project: --joints: more than %d names\n", INVANIM_MAX_JOINTS);
                rc = 2;
                goto done;
            }
            sel[nsel++] = j;
            if (!e) break;
            p = e + 1;
        }
    } else {
        for (nsel = 0; nsel < s.njoints; nsel++) sel[nsel] = nsel;
    }
    values = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *values);
    if (!values) {
        fprintf(stderr, "invanim project: out of memory\n");
        goto done;
    }
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    for (i = 0; i <= frame; i++) {
        st = ia_bvh_next_frame(&rd, &s, values, &berr);
        if (st != IA_OK) {
            fprintf(stderr, "invanim project: %s:%d: %s\n", path, berr.line,
                    st == IA_ERR_EOF ? "fewer frames than declared" : berr.msg);
            goto done;
        }
    }
    ia_pose_from_channels(&s, values, &pose);
    ia_fk(&s, &pose, world);
    for (k = 0; k < nsel; k++) {
        const ia_joint *jt = &s.j[sel[k]];
        ia_fix u, v, d;
        double x, y;
        int in = ia_camera_project(&cam, world[sel[k]].t, &u, &v, &d);
        x = ia_fix_to_double(u);
        y = ia_fix_to_double(v);
        if (!in || x < 0 || y < 0 || x > cam.width || y > cam.height) {
            size_t need = olen + strlen(jt->name) + 3;
            char *no = (char *)realloc(omitted, need);
            if (!no) { fprintf(stderr, "invanim project: out of memory\n"); goto done; }
            omitted = no;
            olen += (size_t)sprintf(omitted + olen, "%s%s", nomit ? ", " : "", jt->name);
            nomit++;
            continue;
        }
        if (cap - n < strlen(jt->name) + 64) {
            char *nb;
            cap = cap ? 2 * cap : 4096;
            nb = (char *)realloc(buf, cap);
            if (!nb) { fprintf(stderr, "invanim project: out of memory\n"); goto done; }
            buf = nb;
        }
        n += (size_t)sprintf(buf + n, "%s %.6f %.6f\n", jt->name, x, y);
    }
    if (n == 0) {
        fprintf(stderr, "invanim project: frame %d of %s: no joint is in view of the camera "
                        "(all %d behind it or outside its %dx%d image); nothing written\n",
                frame, path, nsel, cam.width, cam.height);
        goto done;
    }
    if (nomit)
        fprintf(stderr, "invanim project: warning: %d joint%s behind the camera or outside the "
                        "image left out: %s\n", nomit, nomit == 1 ? "" : "s", omitted);
    if (!cli_write_atomic("project", out ? out : "-", buf, n)) goto done;
    rc = 0;
done:
    free(omitted);
    free(buf);
    free(values);
    free(text);
    return rc;
}
