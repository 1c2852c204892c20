/*
 * invanim flow PREV.pgm NEXT.pgm [--points FILE] [--win N] [--levels N]
 *              [--iters N] [--eps F] [--min-eig F] [--repeat N]
 *
 * Sparse pyramidal Lucas-Kanade between two images: reads `x y` lines
 * (stdin without --points) and prints, for each point in order,
 * `x y status err`: the position in NEXT, 1 tracked / 0 lost, and the mean
 * absolute gray-level difference over the window.  With --repeat N the mean
 * time of building both pyramids and tracking every point (file I/O
 * excluded) is printed on stderr as `us_per_frame=<float>`.
 */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "ia_pnm.h"

static const char flow_help[] =
    "usage: invanim flow PREV.pgm NEXT.pgm [--points FILE] [--win N] [--levels N]\n"
    "                    [--iters N] [--eps F] [--min-eig F] [--uniform] [--repeat N]\n"
    "\n"
    "Track points from PREV to NEXT with sparse pyramidal Lucas-Kanade (Bouguet's\n"
    "formulation, as OpenCV's calcOpticalFlowPyrLK), in fixed point.  The window\n"
    "is centre-weighted at the two finest levels (more accurate where the flow\n"
    "varies across it); a point that weighting loses is retried uniformly.\n"
    "\n"
    "  PREV.pgm NEXT.pgm  images of the same size: PGM/PPM, binary or ASCII\n"
    "                     (colour is converted to luma, 16-bit to 8-bit)\n"
    "  --points FILE      points to track, one `x y` per line in PREV's pixel\n"
    "                     coordinates (x right, y down, pixel centres at integers);\n"
    "                     `#` starts a comment; default: standard input\n"
    "  --win N            window side, odd, 3..31 (default 21, OpenCV's 21x21)\n"
    "  --levels N         coarsest pyramid level, 0..7 (default 3 = OpenCV's\n"
    "                     maxLevel 3, i.e. four levels)\n"
    "  --iters N          iterations per level (default 30)\n"
    "  --eps F            stop when a step is below F pixels (default 0.01)\n"
    "  --min-eig F        lose points whose window's minimum eigenvalue is below F,\n"
    "                     in OpenCV's units (default 1e-4)\n"
    "  --uniform          a uniform window throughout: OpenCV's exact model\n"
    "  --repeat N         run N times and print us_per_frame=<mean microseconds>\n"
    "                     on stderr: both pyramids and the tracking, no file I/O\n"
    "\n"
    "Output, one line per input point, in input order:\n"
    "  x y status err     position in NEXT; status 1 tracked, 0 lost (left the\n"
    "                     image, or too little texture); err: mean absolute\n"
    "                     gray-level difference over the window (0 when lost)\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (the message names the file and the problem),\n"
    "2 bad usage.\n";

/* Read `x y` lines; returns the count or -1 after printing an error. */
static int read_points(const char *path, ia_point **out)
{
    FILE *f = path ? fopen(path, "r") : stdin;
    const char *name = path ? path : "<stdin>";
    char *line = NULL;
    size_t lcap = 0;
    ssize_t got;
    int n = 0, cap = 0, lineno = 0;
    ia_point *pts = NULL;
    if (!f) {
        fprintf(stderr, "invanim flow: %s: cannot open points file\n", name);
        return -1;
    }
    while ((got = getline(&line, &lcap, f)) >= 0) {
        char *s = line, *end, *fld[2];
        size_t fl[2];
        double x, y;
        int k, r;
        lineno++;
        if (memchr(line, 0, (size_t)got)) {
            fprintf(stderr, "invanim flow: %s:%d: a NUL byte (not a text file)\n", name, lineno);
            goto fail;
        }
        if ((end = strchr(s, '#')) != NULL) *end = 0;
        for (k = 0; k < 2; k++) { /* two fields, then nothing */
            while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
            fld[k] = s;
            while (*s && *s != ' ' && *s != '\t' && *s != '\r' && *s != '\n') s++;
            fl[k] = (size_t)(s - fld[k]);
        }
        while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
        if (!fl[0]) continue;
        if (!fl[1] || *s) goto bad;
        r = cli_double_text(fld[0], fl[0], -16383.99, 16383.99, &x);
        if (r == CLI_NUM_OK) r = cli_double_text(fld[1], fl[1], -16383.99, 16383.99, &y);
        if (r == CLI_NUM_BAD) goto bad;
        if (r != CLI_NUM_OK) {
            fprintf(stderr, "invanim flow: %s:%d: coordinates out of range (-16383.99..16383.99)\n", name, lineno);
            goto fail;
        }
        if (n == cap) {
            ia_point *np;
            cap = cap ? cap * 2 : 1024;
            np = (ia_point *)realloc(pts, (size_t)cap * sizeof *pts);
            if (!np) {
                fprintf(stderr, "invanim flow: out of memory\n");
                goto fail;
            }
            pts = np;
        }
        pts[n].x = ia_fix_from_double(x);
        pts[n].y = ia_fix_from_double(y);
        n++;
    }
    if (ferror(f)) {
        fprintf(stderr, "invanim flow: %s: read error\n", name);
        goto fail;
    }
    if (path) fclose(f);
    free(line);
    *out = pts;
    return n;
bad:
    fprintf(stderr, "invanim flow: %s:%d: expected `x y`\n", name, lineno);
fail:
    if (path) fclose(f);
    free(line);
    free(pts);
    return -1;
}

int ia_cmd_flow(int argc, char **argv)
{
    const char *files[2] = {NULL, NULL}, *points_path = NULL;
    ia_lk_params lk;
    int nfiles = 0, repeat = 0, i, n, r, rc = 1;
    double d;
    ia_pnm a, b;
    char err[IA_ERRMSG];
    ia_point *pts = NULL, *out = NULL;
    uint8_t *st = NULL;
    ia_fix *er = NULL;
    void *mem0 = NULL, *mem1 = NULL;
    size_t bytes0, bytes1;
    ia_pyramid p0, p1;
    ia_image i0, i1;
    ia_status s;

    if (cli_wants_help(argc, argv)) {
        fputs(flow_help, stdout);
        return 0;
    }
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    ia_lk_default_params(&lk);
    for (i = 1; i < argc; i++) {
        const char *v;
        if (!strcmp(argv[i], "--uniform")) {
            lk.flags |= IA_LK_UNIFORM;
        } else if (argv[i][0] == '-' && argv[i][1] == '-') {
            if (!(v = cli_value("flow", argc, argv, &i))) return 2;
            if (!strcmp(argv[i - 1], "--points")) {
                points_path = v;
            } else if (!strcmp(argv[i - 1], "--win")) {
                if (!cli_int("flow", "--win", v, 3, INVANIM_LK_MAX_WIN, &lk.win)) return 2;
                if (lk.win % 2 == 0) {
                    fprintf(stderr, "invanim flow: --win: %d is even; the window side must be odd\n",
                            lk.win);
                    return 2;
                }
            } else if (!strcmp(argv[i - 1], "--levels")) {
                if (!cli_int("flow", "--levels", v, 0, INVANIM_MAX_LEVELS - 1, &lk.max_level)) return 2;
            } else if (!strcmp(argv[i - 1], "--iters")) {
                if (!cli_int("flow", "--iters", v, 1, 1000, &lk.max_iters)) return 2;
            } else if (!strcmp(argv[i - 1], "--eps")) {
                if (!cli_double("flow", "--eps", v, 0, 100, &d)) return 2;
                lk.eps = ia_fix_from_double(d);
            } else if (!strcmp(argv[i - 1], "--min-eig")) {
                if (!cli_double("flow", "--min-eig", v, 0, 1e3, &d)) return 2;
                lk.min_eig = ia_fix_from_double(d * 1024.0);
            } else if (!strcmp(argv[i - 1], "--repeat")) {
                if (!cli_int("flow", "--repeat", v, 1, 1000000, &repeat)) return 2;
            } else {
                fprintf(stderr, "invanim flow: unknown option %s (see invanim flow --help)\n",
                        argv[i - 1]);
                return 2;
            }
        } else if (nfiles < 2) {
            files[nfiles++] = argv[i];
        } else {
            fprintf(stderr, "invanim flow: unexpected argument '%s'\n", argv[i]);
            return 2;
        }
    }
    if (nfiles != 2) {
        fprintf(stderr, "invanim flow: needs PREV and NEXT images (see invanim flow --help)\n");
        return 2;
    }
    if (ia_pnm_read_gray(files[0], &a, err, sizeof err) != IA_OK ||
        ia_pnm_read_gray(files[1], &b, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim flow: %s\n", err);
        goto done;
    }
    if (a.width != b.width || a.height != b.height) {
        fprintf(stderr, "invanim flow: %s is %dx%d but %s is %dx%d; the images must be the same size\n",
                files[0], a.width, a.height, files[1], b.width, b.height);
        goto done;
    }
    if ((n = read_points(points_path, &pts)) < 0) goto done;
    out = (ia_point *)malloc(sizeof *out * (size_t)(n ? n : 1));
    st = (uint8_t *)malloc((size_t)(n ? n : 1));
    er = (ia_fix *)malloc(sizeof *er * (size_t)(n ? n : 1));
    bytes0 = ia_pyramid_bytes(a.width, a.height, lk.max_level + 1, lk.win, IA_PYR_DERIVS);
    bytes1 = ia_pyramid_bytes(a.width, a.height, lk.max_level + 1, lk.win, 0);
    mem0 = malloc(bytes0 ? bytes0 : 1);
    mem1 = malloc(bytes1 ? bytes1 : 1);
    if (!out || !st || !er || !mem0 || !mem1) {
        fprintf(stderr, "invanim flow: out of memory\n");
        goto done;
    }
    i0 = ia_pnm_image(&a);
    i1 = ia_pnm_image(&b);
    {
        double t0 = cli_now_us();
        for (r = 0; r < (repeat ? repeat : 1); r++) {
            if ((s = ia_pyramid_build(&p0, &i0, lk.max_level + 1, lk.win, IA_PYR_DERIVS, mem0, bytes0)) ||
                (s = ia_pyramid_build(&p1, &i1, lk.max_level + 1, lk.win, 0, mem1, bytes1)) ||
                (s = ia_lk_track(&p0, &p1, pts, out, st, er, n, &lk))) {
                fprintf(stderr, "invanim flow: %s: %s\n", files[0], ia_strerror(s));
                goto done;
            }
        }
        if (repeat) fprintf(stderr, "us_per_frame=%.3f\n", (cli_now_us() - t0) / repeat);
    }
    for (i = 0; i < n; i++)
        printf("%.5f %.5f %d %.5f\n", ia_fix_to_double(out[i].x), ia_fix_to_double(out[i].y), st[i],
               ia_fix_to_double(er[i]));
    rc = fflush(stdout) == 0 ? 0 : 1;
done:
    ia_pnm_free(&a);
    ia_pnm_free(&b);
    free(pts);
    free(out);
    free(st);
    free(er);
    free(mem0);
    free(mem1);
    return rc;
}
