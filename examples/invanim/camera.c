/*
 * invanim camera MOTION.bvh [--size WxH] [--shot SIZE] [--side DEG] [--frames A:B]
 *                [--lens MM]
 *
 * A --camera string framing a motion over a range of frames: the previs
 * solver's still camera (ia_previs_frame_still), in the motion's own
 * coordinates, so render, fit and track take it as it is.
 */
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char camera_help[] =
    "usage: invanim camera MOTION.bvh [--size WxH] [--shot SIZE] [--side DEG] [--frames A:B]\n"
    "                      [--lens MM]\n"
    "\n"
    "Print a --camera string (f,cx,cy,W,H:ex,ey,ez:tx,ty,tz) for render, fit and\n"
    "track: one still camera that frames the motion over the frames, solved as\n"
    "invanim previs solves a shot (by projecting the joints of every frame).\n"
    "\n"
    "  --size WxH     image size (default 320x240; 16..4096 each)\n"
    "  --shot SIZE    long (default: the whole body, 80% of the height, every\n"
    "                 joint of every frame in), medium (from the waist up),\n"
    "                 close-up (head and shoulders), or extreme-long,\n"
    "                 medium-long, medium-close, extreme-close-up; a walk wider\n"
    "                 than the size allows is framed whole (the camera backs off\n"
    "                 until every kept joint is within 90% of the width)\n"
    "  --side DEG     the camera's bearing from the way the body faces in the\n"
    "                 first frame, degrees about +Y (0 in front, 90 its left,\n"
    "                 -90 its right); default 30, a three-quarter view from its\n"
    "                 left, or 90 when the body travels more than its height\n"
    "                 over the frames.  A bearing from which no still camera\n"
    "                 sees every frame (a long walk toward it) is an error\n"
    "  --frames A:B   frames A up to B-1 (default all)\n"
    "  --lens MM      focal length in mm on a 36 mm wide frame (default 35 for\n"
    "                 long sizes, 50 medium, 85 close)\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (the message names FILE:LINE), 2 bad usage.\n";

/* The still camera framing PATH's motion over FRAMES_ARG (NULL: every
 * frame) for SUB: 1 with *cam set, 0 on bad usage (said), -1 on bad input
 * (said).  shot an ia_shot_size; side_set 0: the default bearing. */
static int camera_auto(const char *sub, const char *path, const char *frames_arg, int shot, int side_set, double side,
                       double lens, int width, int height, ia_camera *out, char *str, size_t strsz)
{
    static ia_skeleton s;
    static ia_body_shape shape;
    static ia_previs_body body;
    int a, b, f, rc = -1, motion_line;
    char *text = NULL;
    size_t len, motion_at;
    ia_fix *values = NULL;
    ia_xform *worlds = NULL;
    ia_bvh_reader rd;
    ia_bvh_error berr;
    ia_pose pose;
    ia_previs_cam cam;
    ia_status st;
    if (!cli_read_bvh(sub, path, &s, &text, &len, &motion_at, &motion_line)) return -1;
    if (s.nframes <= 0) {
        fprintf(stderr, "invanim %s: %s: no frames\n", sub, path);
        goto done;
    }
    a = 0;
    b = s.nframes;
    if (frames_arg && !cli_parse_range(sub, "--frames", frames_arg, s.nframes, &a, &b)) { rc = 0; goto done; }
    values = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *values);
    worlds = (ia_xform *)malloc((size_t)(b - a) * (size_t)s.njoints * sizeof *worlds);
    if (!values || !worlds) {
        fprintf(stderr, "invanim %s: out of memory\n", sub);
        goto done;
    }
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    for (f = 0; f < b; f++) {
        st = ia_bvh_next_frame(&rd, &s, values, &berr);
        if (st != IA_OK) {
            fprintf(stderr, "invanim %s: %s:%d: %s\n", sub, path, berr.line,
                    st == IA_ERR_EOF ? "fewer frames than declared" : berr.msg);
            goto done;
        }
        if (f < a) continue;
        ia_pose_from_channels(&s, values, &pose);
        ia_fk(&s, &pose, &worlds[(size_t)(f - a) * (size_t)s.njoints]);
    }
    ia_body_shape_default(&s, &shape);
    if (ia_previs_body_init(&s, &shape, worlds, &body) != IA_OK) {
        fprintf(stderr, "invanim %s: %s: no pelvis with two legs, a chest, a head and two arms to frame\n", sub, path);
        goto done;
    }
    if (!side_set) { /* a motion that travels more than its height: seen from its left */
        ia_vec3 d = ia_vec3_sub(worlds[(size_t)(b - a - 1) * (size_t)s.njoints + (size_t)body.pelvis].t, worlds[body.pelvis].t);
        d.y = 0;
        side = ia_vec3_norm(d) > body.height ? 90 : 30;
    }
    st = ia_previs_frame_still(&body, worlds, b - a, s.njoints, (ia_shot_size)shot, ia_fix_from_double(side),
                               ia_fix_from_double(lens), width, height, &cam);
    if (st != IA_OK) {
        fprintf(stderr, "invanim %s: %s: no camera (%s)\n", sub, path, ia_strerror(st));
        goto done;
    }
    { /* every frame seen: the head always, every joint for the long sizes */
        int bad = -1, j;
        for (f = 0; f < b - a && bad < 0; f++)
            for (j = body.pelvis; j < s.njoints; j++) {
                ia_fix u, v, z;
                if (j != body.head && shot > IA_SHOT_LONG) continue;
                if (!ia_camera_project(&cam.cam, worlds[(size_t)f * (size_t)s.njoints + (size_t)j].t, &u, &v, &z) ||
                    u < 0 || v < 0 || u >= ia_fix_from_int(width) || v >= ia_fix_from_int(height)) {
                    bad = f + a;
                    break;
                }
            }
        if (bad >= 0) {
            fprintf(stderr, "invanim %s: %s: no still camera from side %g holds every frame (frame %d leaves it: "
                            "the motion travels toward the camera); try another --side (90 sees a walk from its "
                            "left) or fewer --frames\n", sub, path, side, bad);
            goto done;
        }
    }
    snprintf(str, strsz, "%.4f,%.4f,%.4f,%d,%d:%.4f,%.4f,%.4f:%.4f,%.4f,%.4f", ia_fix_to_double(cam.cam.f),
             ia_fix_to_double(cam.cam.cx), ia_fix_to_double(cam.cam.cy), cam.cam.width, cam.cam.height,
             ia_fix_to_double(cam.eye.x), ia_fix_to_double(cam.eye.y), ia_fix_to_double(cam.eye.z),
             ia_fix_to_double(cam.target.x), ia_fix_to_double(cam.target.y), ia_fix_to_double(cam.target.z));
    /* the printed string, parsed back: what a later --camera with it gives */
    rc = cli_camera(sub, str, out) ? 1 : -1;
done:
    free(values);
    free(worlds);
    free(text);
    return rc;
}

int cli_camera_for(const char *sub, const char *arg, const char *bvh_path, const char *frames_arg, ia_camera *c)
{
    int shot = IA_SHOT_LONG, k;
    char str[256];
    if (strncmp(arg, "auto", 4) || (arg[4] && arg[4] != ':')) return cli_camera(sub, arg, c) ? 1 : 0;
    if (arg[4] == ':') {
        for (shot = 0; shot <= IA_SHOT_EXTREME_CLOSE_UP; shot++)
            if (!strcmp(arg + 5, ia_shot_size_name((ia_shot_size)shot))) break;
        if (shot > IA_SHOT_EXTREME_CLOSE_UP) {
            fprintf(stderr, "invanim %s: --camera auto:%s: not a shot size (long, medium, close-up, extreme-long, "
                            "medium-long, medium-close, extreme-close-up)\n", sub, arg + 5);
            return 0;
        }
    }
    k = camera_auto(sub, bvh_path, frames_arg, shot, 0, 0, 0, 320, 240, c, str, sizeof str);
    if (k == 1) fprintf(stderr, "invanim %s: --camera %s: %s\n", sub, arg, str);
    return k;
}

int ia_cmd_camera(int argc, char **argv)
{
    const char *path = NULL, *frames_arg = NULL, *v;
    int size[2] = {320, 240}, i, shot = IA_SHOT_LONG, side_set = 0, k;
    double side = 30, lens = 0;
    ia_camera cam;
    char str[256];
    if (cli_wants_help(argc, argv)) {
        fputs(camera_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--size")) {
            if (!(v = cli_value("camera", argc, argv, &i))) return 2;
            if (!cli_pair("camera", "--size", v, 16, IA_RENDER_MAX_DIM, 0, size)) return 2;
        } else if (!strcmp(argv[i], "--shot")) {
            if (!(v = cli_value("camera", argc, argv, &i))) return 2;
            for (shot = 0; shot <= IA_SHOT_EXTREME_CLOSE_UP; shot++)
                if (!strcmp(v, ia_shot_size_name((ia_shot_size)shot))) break;
            if (shot > IA_SHOT_EXTREME_CLOSE_UP) {
                fprintf(stderr, "invanim camera: --shot: '%s' is not a size (long, medium, close-up, extreme-long, "
                                "medium-long, medium-close, extreme-close-up)\n", v);
                return 2;
            }
        } else if (!strcmp(argv[i], "--side")) {
            if (!(v = cli_value("camera", argc, argv, &i))) return 2;
            if (!cli_double("camera", "--side", v, -360, 360, &side)) return 2;
            side_set = 1;
        } else if (!strcmp(argv[i], "--lens")) {
            if (!(v = cli_value("camera", argc, argv, &i))) return 2;
            if (!cli_double("camera", "--lens", v, 8, 600, &lens)) return 2;
        } else if (!strcmp(argv[i], "--frames")) {
            if (!(frames_arg = cli_value("camera", argc, argv, &i))) return 2;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim camera: unknown option '%s' (see invanim camera --help)\n", argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "invanim camera: one BVH file only (see invanim camera --help)\n");
            return 2;
        }
    }
    if (!path) {
        fprintf(stderr, "invanim camera: a BVH file is needed (see invanim camera --help)\n");
        return 2;
    }
    k = camera_auto("camera", path, frames_arg, shot, side_set, side, lens, size[0], size[1], &cam, str, sizeof str);
    if (k <= 0) return k ? 1 : 2;
    printf("%s\n", str);
    return 0;
}
