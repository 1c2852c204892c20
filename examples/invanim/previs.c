/*
 * invanim previs SCRIPT.txt -o OUT.y4m [--sheet SHEET.ppm] [--cameras CAMS.txt]
 *                [--report REPORT.txt] [--size WxH] [--textured]
 *
 * Virtual cinematography over captured motion: the actors of a shot script
 * placed in a set with a floor grid, each shot's camera solved by the core
 * (ia_previs_solve_shot), the cut rendered by the core renderer, and every
 * shot and cut assessed (ia_previs_assess_frame, ia_previs_assess_cut).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "ia_pnm.h"
#include "ia_y4m.h"
#include "previs_scene.h"

static const char previs_help[] =
    "usage: invanim previs SCRIPT.txt -o OUT.y4m [--sheet SHEET.ppm] [--cameras CAMS.txt]\n"
    "                      [--report REPORT.txt] [--size WxH] [--textured]\n"
    "\n"
    "Lay out actors and their captured motion, write the shots, and see the cut\n"
    "before filming: every shot's camera is solved from its size, angle, side and\n"
    "lens by projecting the subject's joints, the cut is rendered (all actors, a\n"
    "floor grid) into OUT.y4m at the first actor's frame rate, and each shot and\n"
    "cut is assessed.  The script (`#` comments, blank lines skipped):\n"
    "\n"
    "  actor NAME MOTION.bvh [at X,Z] [facing DEG] [start S]\n"
    "  shot START_S END_S SIZE SUBJECT [angle eye|high|low|overhead] [side DEG]\n"
    "       [move static|pan|tilt|dolly|track] [lens MM] [over ACTOR]\n"
    "\n"
    "MOTION.bvh is relative to the script's directory.  The motion is moved so\n"
    "its first frame's pelvis stands over (X, Z), turned DEG degrees about +Y,\n"
    "and starts at script time S.  SIZE: extreme-long (whole body, 30% of the\n"
    "frame height), long (whole body, 80%), medium-long (from the shins up),\n"
    "medium (from the waist up), medium-close (from the chest up), close-up\n"
    "(head and shoulders), extreme-close-up (the head).  SUBJECT: ACTOR or\n"
    "ACTOR:JOINT.  side: the camera's bearing from the way the subject faces\n"
    "(0 in front, 90 its left); lens: mm on a 36 mm frame; over: over ACTOR's\n"
    "shoulder.  Defaults: angle eye, side 0, move track, the size's lens.\n"
    "\n"
    "  -o OUT.y4m          the cut (mono; ffmpeg -i OUT.y4m OUT.mp4 makes an MP4);\n"
    "                      - for standard output (the assessment then goes to\n"
    "                      standard error)\n"
    "  --sheet SHEET.ppm   the storyboard: the middle frame of every shot at half\n"
    "                      size, three to a row, labelled `K SIZE SUBJECT`, with a\n"
    "                      red border where the shot or the cut into it has a\n"
    "                      finding\n"
    "  --cameras CAMS.txt  the camera of every output frame, one line each:\n"
    "                      `frame f,cx,cy,W,H:ex,ey,ez:tx,ty,tz` (--camera syntax)\n"
    "  --report REPORT.txt the assessment (also printed on standard output)\n"
    "  --size WxH          output size (default 640x360; 16..4096 each)\n"
    "  --textured          the renderer's texture on every part\n"
    "\n"
    "The assessment, one line a shot, a cut, then the summary:\n"
    "  shot K start=S end=S size=SIZE subject=ACTOR height=H headroom=R thirds=T\n"
    "       out_of_frame=none|N@F occluded=none|N@F cut_at_joint=none|NAME@F\n"
    "  cut K line=kept|crossed jump=no|yes direction=kept|reversed|none frame=F\n"
    "  summary shots=N cuts=N frames=N mean_length=S spread=S findings=N\n"
    "height: the subject's projected height over the frame's (mean); headroom:\n"
    "the top edge to the head's top over the frame height; thirds: the head's\n"
    "distance to the nearest thirds line; N@F: N frames, the first output frame\n"
    "F; NAME: knee, ankle, elbow, wrist or neck.  Outputs are written to\n"
    "temporaries and renamed into place when everything has worked.\n"
    "\n"
    "Exit status: 0 ok (findings are not errors), 1 bad input, 2 bad usage.\n";

/* ---- a 3x5 font for the sheet's labels ---- */
static const char *glyph(char c)
{
    static const char *const digits[10] = {"111101101101111", "010110010010111", "111001111100111", "111001111001111",
                                           "101101111001001", "111100111001111", "111100111101111", "111001001001001",
                                           "111101111101111", "111101111001111"};
    static const char *const letters[26] = {
        "010101111101101", "110101110101110", "011100100100011", "110101101101110", "111100110100111",
        "111100110100100", "011100101101011", "101101111101101", "111010010010111", "001001001101010",
        "101101110101101", "100100100100111", "101111111101101", "110101101101101", "010101101101010",
        "110101110100100", "010101101110011", "110101110101101", "011100010001110", "111010010010010",
        "101101101101111", "101101101101010", "101101111111101", "101101010101101", "101101010010010",
        "111001010100111"};
    if (c >= '0' && c <= '9') return digits[c - '0'];
    if (c >= 'a' && c <= 'z') return letters[c - 'a'];
    if (c >= 'A' && c <= 'Z') return letters[c - 'A'];
    if (c == '-') return "000000111000000";
    if (c == ':') return "000010000010000";
    if (c == '_') return "000000000000111";
    if (c == '.') return "000000000000010";
    return "000000000000000";
}

static void put_text(uint8_t *rgb, int w, int h, int x0, int y0, int scale, const char *s, const uint8_t *col)
{
    int i, r, c, dy, dx;
    for (i = 0; s[i]; i++) {
        const char *g = glyph(s[i]);
        for (r = 0; r < 5; r++)
            for (c = 0; c < 3; c++) {
                if (g[r * 3 + c] != '1') continue;
                for (dy = 0; dy < scale; dy++)
                    for (dx = 0; dx < scale; dx++) {
                        int x = x0 + (i * 4 + c) * scale + dx, y = y0 + r * scale + dy;
                        if (x >= 0 && x < w && y >= 0 && y < h) memcpy(rgb + ((size_t)y * (size_t)w + (size_t)x) * 3, col, 3);
                    }
            }
    }
}

/* A text buffer that grows. */
typedef struct pv_text {
    char *s;
    size_t n, cap;
} pv_text;

static int pv_printf(pv_text *t, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
#include <stdarg.h>
static int pv_printf(pv_text *t, const char *fmt, ...)
{
    va_list ap;
    int k;
    if (t->cap - t->n < 512) {
        size_t nc = t->cap ? t->cap * 2 : 65536;
        char *ns = (char *)realloc(t->s, nc);
        if (!ns) return 0;
        t->s = ns;
        t->cap = nc;
    }
    va_start(ap, fmt);
    k = vsnprintf(t->s + t->n, t->cap - t->n, fmt, ap);
    va_end(ap);
    if (k < 0 || (size_t)k >= t->cap - t->n) return 0;
    t->n += (size_t)k;
    return 1;
}

static void nf(char *buf, size_t cap, int n, int first)
{
    if (n <= 0) snprintf(buf, cap, "none");
    else snprintf(buf, cap, "%d@%d", n, first);
}

int ia_cmd_previs(int argc, char **argv)
{
    static ia_previs_script sc;
    static pv_actor actors[INVANIM_PREVIS_MAX_ACTORS];
    const char *path = NULL, *out = NULL, *sheet = NULL, *cams_path = NULL, *report = NULL, *v;
    int size[2] = {640, 360}, textured = 0, i, a, k, rc = 1, nact = 0, frame = 0, findings = 0;
    char *text = NULL, err[IA_ERRMSG], dir[4096];
    size_t len;
    ia_previs_error perr;
    ia_status st;
    ia_y4m_writer wr;
    FILE *camf = NULL;
    char *cam_tmp = NULL;
    pv_text rep = {NULL, 0, 0};
    uint8_t *luma = NULL, *sheet_rgb = NULL, *bad_cut = NULL;
    int32_t *zbuf = NULL;
    ia_xform *worlds = NULL;
    ia_previs_view *views = NULL, prev_views[INVANIM_PREVIS_MAX_ACTORS];
    ia_xform *prev_worlds = NULL;
    ia_previs_cam *cams = NULL, prev_cam;
    void *work = NULL;
    int *shot_frames = NULL, sheet_w = 0, sheet_h = 0, cols = 3, tw, th;
    double fps, *lengths = NULL;
    const ia_body_shape *shapes[INVANIM_PREVIS_MAX_ACTORS];

    memset(&wr, 0, sizeof wr);
    if (cli_wants_help(argc, argv)) {
        fputs(previs_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (!(out = cli_value("previs", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--sheet")) {
            if (!(sheet = cli_value("previs", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--cameras")) {
            if (!(cams_path = cli_value("previs", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--report")) {
            if (!(report = cli_value("previs", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--size")) {
            if (!(v = cli_value("previs", argc, argv, &i))) return 2;
            if (!cli_pair("previs", "--size", v, 16, IA_RENDER_MAX_DIM, 0, size)) return 2;
        } else if (!strcmp(argv[i], "--textured")) {
            textured = 1;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim previs: unknown option '%s' (see invanim previs --help)\n", argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "invanim previs: one script only (see invanim previs --help)\n");
            return 2;
        }
    }
    if (!path || !out) {
        fprintf(stderr, "invanim previs: %s needed (see invanim previs --help)\n", !path ? "a SCRIPT.txt is" : "-o OUT.y4m is");
        return 2;
    }
    if (!(text = cli_read_text("previs", path, &len))) return 1;
    st = ia_previs_parse(text, len, &sc, &perr);
    if (st != IA_OK) {
        fprintf(stderr, "invanim previs: %s:%d: %s\n", path, perr.line, perr.msg);
        goto done;
    }
    {
        const char *slash = strrchr(path, '/');
        size_t dl = slash ? (size_t)(slash - path + 1) : 0;
        if (dl >= sizeof dir) dl = 0;
        memcpy(dir, path, dl);
        dir[dl] = 0;
    }
    /* the inputs: the script and every motion; the outputs must be none of them */
    {
        const char *outs[4], *ins[1 + INVANIM_PREVIS_MAX_ACTORS];
        static char mpath[INVANIM_PREVIS_MAX_ACTORS][4096 + IA_PREVIS_PATH];
        outs[0] = out; outs[1] = sheet; outs[2] = cams_path; outs[3] = report;
        ins[0] = path;
        for (a = 0; a < sc.nactors; a++) {
            const char *m = sc.actor[a].motion;
            snprintf(mpath[a], sizeof mpath[a], "%s%s", m[0] == '/' ? "" : dir, m);
            ins[1 + a] = mpath[a];
        }
        if (!cli_outputs_distinct("previs", outs, 4, ins, 1 + sc.nactors)) { rc = 2; goto done; }
        for (a = 0; a < sc.nactors; a++) {
            pv_actor *ac = &actors[a];
            char *bt = NULL, sub[64];
            size_t bl, mat;
            int ml, f;
            ia_fix *vals;
            ia_pose pose;
            ia_bvh_reader rd;
            ia_bvh_error be;
            snprintf(sub, sizeof sub, "previs");
            if (!cli_read_bvh(sub, mpath[a], &ac->s, &bt, &bl, &mat, &ml)) {
                fprintf(stderr, "invanim previs: %s:%d: actor %s's motion could not be read\n", path, sc.actor[a].line,
                        sc.actor[a].name);
                goto done;
            }
            if (ac->s.nframes <= 0) {
                fprintf(stderr, "invanim previs: %s: no frames (actor %s, %s:%d)\n", mpath[a], sc.actor[a].name, path,
                        sc.actor[a].line);
                free(bt);
                goto done;
            }
            ac->nframes = ac->s.nframes;
            ac->fps = ac->s.frame_ns > 0 ? 1e9 / (double)ac->s.frame_ns : 30.0;
            ac->world = (ia_xform *)malloc((size_t)ac->nframes * (size_t)ac->s.njoints * sizeof(ia_xform));
            vals = (ia_fix *)calloc((size_t)ac->s.nchannels + 1, sizeof *vals);
            if (!ac->world || !vals) {
                fprintf(stderr, "invanim previs: out of memory\n");
                free(vals);
                free(bt);
                goto done;
            }
            nact = a + 1;
            ia_bvh_reader_init(&rd, bt, bl, mat, ml);
            for (f = 0; f < ac->nframes; f++) {
                st = ia_bvh_next_frame(&rd, &ac->s, vals, &be);
                if (st != IA_OK) {
                    fprintf(stderr, "invanim previs: %s:%d: %s\n", mpath[a], be.line,
                            st == IA_ERR_EOF ? "fewer frames than declared" : be.msg);
                    free(vals);
                    free(bt);
                    goto done;
                }
                ia_pose_from_channels(&ac->s, vals, &pose);
                ia_fk(&ac->s, &pose, &ac->world[(size_t)f * (size_t)ac->s.njoints]);
            }
            free(vals);
            free(bt);
            ia_body_shape_default(&ac->s, &ac->shape);
            if (ia_previs_body_init(&ac->s, &ac->shape, ac->world, &ac->body) != IA_OK) {
                fprintf(stderr, "invanim previs: %s:%d: actor %s: %s has no pelvis with two legs, a chest, a head and "
                                "two arms\n", path, sc.actor[a].line, sc.actor[a].name, mpath[a]);
                goto done;
            }
            /* a head with no bone of its own (an End Site on it at zero
             * length) is drawn as a ball on the neck's top bone */
            if (ac->shape.radius[ac->body.head] < ac->body.head_radius)
                ac->shape.radius[ac->body.head] = ac->body.head_radius;
            ia_previs_place(&ac->body, ac->world, sc.actor[a].x, sc.actor[a].z, sc.actor[a].facing, &ac->place);
            if (ia_previs_resolve(&sc, a, &ac->s, &perr) != IA_OK) {
                fprintf(stderr, "invanim previs: %s:%d: %s\n", path, perr.line, perr.msg);
                goto done;
            }
            shapes[a] = &ac->shape;
        }
    }
    fps = actors[0].fps;
    tw = size[0] / 2;
    th = size[1] / 2;
    {
        int rows = (sc.nshots + cols - 1) / cols;
        sheet_w = cols * (tw + 8) + 8;
        sheet_h = rows * (th + 24) + 8;
    }
    luma = (uint8_t *)malloc((size_t)size[0] * (size_t)size[1]);
    zbuf = (int32_t *)malloc(IA_ZBUF_BYTES(size[0], size[1]));
    sheet_rgb = (uint8_t *)calloc((size_t)sheet_w * (size_t)sheet_h * 3, 1);
    shot_frames = (int *)calloc((size_t)sc.nshots, sizeof *shot_frames);
    lengths = (double *)calloc((size_t)sc.nshots, sizeof *lengths);
    bad_cut = (uint8_t *)calloc((size_t)sc.nshots, 1);
    prev_worlds = (ia_xform *)malloc((size_t)nact * INVANIM_MAX_JOINTS * sizeof(ia_xform));
    if (!luma || !zbuf || !sheet_rgb || !shot_frames || !lengths || !bad_cut || !prev_worlds) {
        fprintf(stderr, "invanim previs: out of memory\n");
        goto done;
    }
    memset(sheet_rgb, 24, (size_t)sheet_w * (size_t)sheet_h * 3);
    {
        double r = floor(fps + 0.5);
        int num = fabs(fps - r) < 0.001 * r ? (int)r : (int)(fps * 1000 + 0.5), den = fabs(fps - r) < 0.001 * r ? 1 : 1000;
        if (ia_y4m_create(&wr, out, size[0], size[1], IA_Y4M_MONO, num, den, err, sizeof err) != IA_OK) {
            fprintf(stderr, "invanim previs: %s\n", err);
            goto done;
        }
    }
    if (cams_path && !(camf = cli_open_tmp("previs", cams_path, &cam_tmp))) goto done;
    for (k = 0; k < sc.nshots; k++) {
        const ia_previs_shot *sh = &sc.shot[k];
        double t0 = ia_fix_to_double(sh->start), t1 = ia_fix_to_double(sh->end);
        int n = (int)floor((t1 - t0) * fps + 0.5), f;
        ia_previs_shot_report r;
        char o1[32], o2[32], o3[48];
        if (n < 1) n = 1;
        shot_frames[k] = n;
        lengths[k] = n / fps;
        free(worlds); free(views); free(cams); free(work);
        worlds = (ia_xform *)malloc((size_t)n * (size_t)nact * INVANIM_MAX_JOINTS * sizeof(ia_xform));
        views = (ia_previs_view *)malloc((size_t)n * (size_t)nact * sizeof *views);
        cams = (ia_previs_cam *)malloc((size_t)n * sizeof *cams);
        work = malloc(IA_PREVIS_SOLVE_BYTES(n));
        if (!worlds || !views || !cams || !work) {
            fprintf(stderr, "invanim previs: out of memory\n");
            goto done;
        }
        for (f = 0; f < n; f++)
            for (a = 0; a < nact; a++) {
                ia_xform *w = &worlds[((size_t)f * (size_t)nact + (size_t)a) * INVANIM_MAX_JOINTS];
                placed(&actors[a], &sc.actor[a], t0 + f / fps, w);
                views[(size_t)f * (size_t)nact + (size_t)a].body = &actors[a].body;
                views[(size_t)f * (size_t)nact + (size_t)a].world = w;
            }
        st = ia_previs_solve_shot(&sc, k, views, nact, n, ia_fix_from_double(fps), size[0], size[1], work,
                                  IA_PREVIS_SOLVE_BYTES(n), cams);
        if (st != IA_OK) {
            fprintf(stderr, "invanim previs: %s:%d: shot %d: no camera (%s)\n", path, sh->line, k + 1, ia_strerror(st));
            goto done;
        }
        if (k > 0) { /* the cut into this shot */
            ia_previs_cut_report cr;
            ia_vec3 vb[INVANIM_PREVIS_MAX_ACTORS], va[INVANIM_PREVIS_MAX_ACTORS];
            double te = ia_fix_to_double(sc.shot[k - 1].start) + (shot_frames[k - 1] - 1) / fps;
            for (a = 0; a < nact; a++) {
                vb[a] = velocity(&actors[a], &sc.actor[a], te - 0.2, te);
                va[a] = velocity(&actors[a], &sc.actor[a], t0, t0 + 0.2);
            }
            ia_previs_assess_cut(&sc, k - 1, prev_views, views, vb, va, nact, &prev_cam, &cams[0], frame, &cr);
            if (!pv_printf(&rep, "cut %d line=%s jump=%s direction=%s frame=%d\n", k, cr.crossed ? "crossed" : "kept",
                           cr.jump ? "yes" : "no", cr.direction == 2 ? "reversed" : cr.direction == 1 ? "kept" : "none",
                           frame))
                goto oom;
            findings += cr.crossed + cr.jump + (cr.direction == 2);
            if (cr.crossed || cr.jump || cr.direction == 2) bad_cut[k] = 1;
        }
        ia_previs_report_init(&r);
        for (f = 0; f < n; f++, frame++) {
            ia_image im;
            ia_previs_view *fv = &views[(size_t)f * (size_t)nact];
            const ia_camera *c = &cams[f].cam;
            ia_previs_assess_frame(&sc, k, fv, nact, shapes, &cams[f], frame, &r);
            im.data = luma; im.width = size[0]; im.height = size[1]; im.stride = size[0];
            ia_render_clear(&im, 64, zbuf);
            draw_grid(luma, c, ia_fix_to_double(fv[sh->actor].world[actors[sh->actor].body.pelvis].t.x),
                      ia_fix_to_double(fv[sh->actor].world[actors[sh->actor].body.pelvis].t.z),
                      ia_fix_to_double(actors[0].body.height) * 0.5);
            for (a = 0; a < nact; a++) {
                st = ia_render_body(&actors[a].s, &actors[a].shape, fv[a].world, c, textured ? IA_RENDER_TEXTURED : 0,
                                    &im, zbuf);
                if (st != IA_OK) {
                    fprintf(stderr, "invanim previs: shot %d frame %d: %s\n", k + 1, frame, ia_strerror(st));
                    goto done;
                }
            }
            if (ia_y4m_write_frame(&wr, luma, size[0], NULL, err, sizeof err) != IA_OK) {
                fprintf(stderr, "invanim previs: %s\n", err);
                goto done;
            }
            if (camf)
                fprintf(camf, "%d %.4f,%.4f,%.4f,%d,%d:%.4f,%.4f,%.4f:%.4f,%.4f,%.4f\n", frame, ia_fix_to_double(c->f),
                        ia_fix_to_double(c->cx), ia_fix_to_double(c->cy), c->width, c->height,
                        ia_fix_to_double(cams[f].eye.x), ia_fix_to_double(cams[f].eye.y),
                        ia_fix_to_double(cams[f].eye.z), ia_fix_to_double(cams[f].target.x),
                        ia_fix_to_double(cams[f].target.y), ia_fix_to_double(cams[f].target.z));
            if (f == n / 2) { /* the storyboard's frame */
                int col = k % cols, row = k / cols, x, y, x0 = 8 + col * (tw + 8), y0 = 8 + row * (th + 24);
                for (y = 0; y < th; y++)
                    for (x = 0; x < tw; x++) {
                        const uint8_t *p = luma + (size_t)(2 * y) * (size_t)size[0] + (size_t)(2 * x);
                        int g = (p[0] + p[1] + p[size[0]] + p[size[0] + 1] + 2) / 4;
                        uint8_t *q = sheet_rgb + ((size_t)(y0 + y) * (size_t)sheet_w + (size_t)(x0 + x)) * 3;
                        q[0] = q[1] = q[2] = (uint8_t)g;
                    }
            }
        }
        ia_previs_report_finish(&r);
        nf(o1, sizeof o1, r.out_frames, r.out_first);
        nf(o2, sizeof o2, r.occ_frames, r.occ_first);
        if (r.cut_kind < 0) snprintf(o3, sizeof o3, "none");
        else snprintf(o3, sizeof o3, "%s@%d", ia_previs_joint_kind_name(r.cut_kind), r.cut_first);
        if (!pv_printf(&rep, "shot %d start=%.2f end=%.2f size=%s subject=%s%s%s height=%.2f headroom=%.2f thirds=%.2f "
                             "out_of_frame=%s occluded=%s cut_at_joint=%s\n",
                       k + 1, t0, t1, ia_shot_size_name(sh->size), sc.actor[sh->actor].name, sh->joint[0] ? ":" : "",
                       sh->joint, ia_fix_to_double(r.height), ia_fix_to_double(r.headroom), ia_fix_to_double(r.thirds),
                       o1, o2, o3))
            goto oom;
        findings += (r.out_frames > 0) + (r.occ_frames > 0) + (r.cut_kind >= 0);
        if (r.out_frames > 0 || r.occ_frames > 0 || r.cut_kind >= 0) bad_cut[k] = 1;
        /* keep the last frame for the next cut */
        for (a = 0; a < nact; a++) {
            memcpy(&prev_worlds[(size_t)a * INVANIM_MAX_JOINTS],
                   &worlds[((size_t)(n - 1) * (size_t)nact + (size_t)a) * INVANIM_MAX_JOINTS],
                   INVANIM_MAX_JOINTS * sizeof(ia_xform));
            prev_views[a].body = &actors[a].body;
            prev_views[a].world = &prev_worlds[(size_t)a * INVANIM_MAX_JOINTS];
        }
        prev_cam = cams[n - 1];
    }
    {
        double mean = 0, var = 0;
        for (k = 0; k < sc.nshots; k++) mean += lengths[k];
        mean /= sc.nshots;
        for (k = 0; k < sc.nshots; k++) var += (lengths[k] - mean) * (lengths[k] - mean);
        var /= sc.nshots;
        if (!pv_printf(&rep, "summary shots=%d cuts=%d frames=%d mean_length=%.2f spread=%.2f findings=%d\n", sc.nshots,
                       sc.nshots - 1, frame, mean, sqrt(var), findings))
            goto oom;
    }
    /* the sheet's labels and borders */
    for (k = 0; k < sc.nshots; k++) {
        static const uint8_t yellow[3] = {255, 220, 64}, red[3] = {230, 40, 40};
        int col = k % cols, row = k / cols, x0 = 8 + col * (tw + 8), y0 = 8 + row * (th + 24), x, y;
        char lab[128];
        snprintf(lab, sizeof lab, "%d %s %s", k + 1, ia_shot_size_name(sc.shot[k].size), sc.actor[sc.shot[k].actor].name);
        put_text(sheet_rgb, sheet_w, sheet_h, x0, y0 + th + 5, 2, lab, bad_cut[k] ? red : yellow);
        if (bad_cut[k])
            for (y = -3; y < th + 3; y++)
                for (x = -3; x < tw + 3; x++)
                    if ((y < 0 || y >= th || x < 0 || x >= tw) && y0 + y >= 0 && x0 + x >= 0)
                        memcpy(sheet_rgb + ((size_t)(y0 + y) * (size_t)sheet_w + (size_t)(x0 + x)) * 3, red, 3);
    }
    /* everything worked: commit the outputs */
    if (ia_y4m_commit(&wr, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim previs: %s\n", err);
        goto done;
    }
    if (camf) {
        FILE *f = camf;
        camf = NULL;
        if (!cli_commit_tmp("previs", cams_path, f, cam_tmp)) { cam_tmp = NULL; goto done; }
        cam_tmp = NULL;
    }
    if (sheet && ia_pnm_write(sheet, sheet_rgb, sheet_w, sheet_h, 3, sheet_w * 3, 0, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim previs: %s\n", err);
        goto done;
    }
    if (report && !cli_write_atomic("previs", report, rep.s, rep.n)) goto done;
    fwrite(rep.s, 1, rep.n, strcmp(out, "-") ? stdout : stderr); /* -o - : the video owns stdout */
    rc = 0;
    goto done;
oom:
    fprintf(stderr, "invanim previs: out of memory\n");
done:
    if (rc) ia_y4m_abort(&wr);
    if (camf) cli_abort_tmp(camf, cam_tmp);
    for (a = 0; a < nact; a++) free(actors[a].world);
    free(text); free(luma); free(zbuf); free(sheet_rgb); free(shot_frames); free(lengths); free(bad_cut);
    free(prev_worlds); free(worlds); free(views); free(cams); free(work); free(rep.s);
    return rc;
}
