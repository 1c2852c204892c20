/*
 * invanim fk FILE.bvh [--every K]
 *
 * Forward kinematics of every K-th frame of a BVH file: one line
 * `frame joint x y z` per joint and End Site (named after its parent plus
 * `_end`), in file order, in the file's world coordinates, 6 decimals.
 * Position channels on any joint replace its OFFSET, as Blender reads them.
 *
 * Also the CLI's file helpers: cli_read_file, cli_read_bvh.
 */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char fk_help[] =
    "usage: invanim fk FILE.bvh [--every K]\n"
    "\n"
    "Forward kinematics of a BVH motion (the paper's eq. (1)): for every K-th\n"
    "frame (frames counted from 0; default K = 1, every frame) print one line\n"
    "per joint and End Site, in file order:\n"
    "\n"
    "  frame joint x y z\n"
    "\n"
    "the joint's origin (a bone's head, as Blender's importer places it) in the\n"
    "file's world coordinates and units, 6 decimals.  An End Site is named after\n"
    "its parent plus `_end`.  Position channels on any joint replace its OFFSET\n"
    "(Blender's and MotionBuilder's reading).\n"
    "\n"
    "  --every K   print frames 0, K, 2K, ... (K >= 1)\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (the message names FILE:LINE), 2 bad usage.\n";

char *cli_read_file(const char *sub, const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL, *nb;
    size_t cap = 0, n = 0, got;
    if (!f) {
        fprintf(stderr, "invanim %s: %s: %s\n", sub, path, strerror(errno));
        return NULL;
    }
    for (;;) {
        if (cap - n < 65536) {
            cap = cap ? cap * 2 : 1 << 20;
            nb = (char *)realloc(buf, cap + 1);
            if (!nb) {
                fprintf(stderr, "invanim %s: %s: out of memory\n", sub, path);
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
        }
        got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        fprintf(stderr, "invanim %s: %s: read error\n", sub, path);
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    buf[n] = 0;
    if (len) *len = n;
    return buf;
}

int cli_read_bvh(const char *sub, const char *path, ia_skeleton *s, char **text, size_t *len,
                 size_t *motion_at, int *motion_line)
{
    ia_bvh_error err;
    ia_status st;
    size_t n;
    char *t = cli_read_file(sub, path, &n);
    if (!t) return 0;
    st = ia_bvh_parse(t, n, s, motion_at, motion_line, &err);
    if (st != IA_OK) {
        fprintf(stderr, "invanim %s: %s:%d: %s\n", sub, path, err.line, err.msg);
        free(t);
        return 0;
    }
    *text = t;
    if (len) *len = n;
    return 1;
}

int ia_cmd_fk(int argc, char **argv)
{
    static ia_skeleton s;
    static ia_pose pose;
    static ia_xform world[INVANIM_MAX_JOINTS];
    const char *path = NULL, *v;
    char *text;
    size_t len, motion_at;
    int motion_line, every = 1, i, j, frame;
    ia_fix *values;
    ia_bvh_reader rd;
    ia_bvh_error err;
    ia_status st;
    static char obuf[1 << 16];

    if (cli_wants_help(argc, argv)) {
        fputs(fk_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--every")) {
            if (!(v = cli_value("fk", argc, argv, &i))) return 2;
            if (!cli_int("fk", "--every", v, 1, 1000000000L, &every)) return 2;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim fk: unknown option '%s' (see invanim fk --help)\n", argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "invanim fk: one BVH file only (see invanim fk --help)\n");
            return 2;
        }
    }
    if (!path) {
        fprintf(stderr, "invanim fk: no BVH file given (see invanim fk --help)\n");
        return 2;
    }
    if (!cli_read_bvh("fk", path, &s, &text, &len, &motion_at, &motion_line)) return 1;
    values = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *values);
    if (!values) {
        fprintf(stderr, "invanim fk: out of memory\n");
        free(text);
        return 1;
    }
    setvbuf(stdout, obuf, _IOFBF, sizeof obuf);
    ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
    for (frame = 0;; frame++) {
        st = ia_bvh_next_frame(&rd, &s, values, &err);
        if (st == IA_ERR_EOF) break;
        if (st != IA_OK) {
            fflush(stdout);
            fprintf(stderr, "invanim fk: %s:%d: %s\n", path, err.line, err.msg);
            free(values);
            free(text);
            return 1;
        }
        if (frame % every) continue;
        ia_pose_from_channels(&s, values, &pose);
        ia_fk(&s, &pose, world);
        for (j = 0; j < s.njoints; j++)
            printf("%d %s %.6f %.6f %.6f\n", frame, s.j[j].name, ia_fix_to_double(world[j].t.x),
                   ia_fix_to_double(world[j].t.y), ia_fix_to_double(world[j].t.z));
    }
    free(values);
    free(text);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "invanim fk: write error\n");
        return 1;
    }
    return 0;
}
