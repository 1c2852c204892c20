/*
 * invanim fit --skeleton S.bvh --camera C --points P.txt [--init KF.txt] -o KF.txt
 *             [--depth-search] [--frame N] [--turns N] [--turn DEG]
 *             [--prior DB.bvh [DB.bvh ...] [--prior-weight W] [--prior-mode M]]
 *
 * The paper's keyframe fit, scriptable: the pose whose projection matches
 * the clicked joints (damped least squares on the reprojection error, bone
 * lengths from the skeleton, the initial pose and a joint-limit cone as
 * priors; see ia_fit_pose), written as one keyframe line.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "fit_rest.h"

#define FIT_PRIOR_WEIGHT IA_PRIOR_WEIGHT
#define FIT_PRIOR_WEIGHT_S "32"

static const char fit_help[] =
    "usage: invanim fit --skeleton S.bvh --camera C --points P.txt [--init KF.txt] -o KF.txt\n"
    "                   [--depth-search] [--frame N] [--turns N] [--turn DEG]\n"
    "                   [--prior DB.bvh [DB.bvh ...] [--prior-weight W] [--prior-mode M]]\n"
    "\n"
    "Fit the body model to 2-D joint positions (the paper's keyframe fit): the\n"
    "pose whose projection through the camera matches the given joints, by\n"
    "damped least squares on the reprojection error, with the skeleton's bone\n"
    "lengths, the initial pose as a prior and a joint-limit cone around it.\n"
    "\n"
    "  --skeleton S.bvh  the skeleton (its HIERARCHY; its first MOTION frame, if\n"
    "                    any, is the default initial pose)\n"
    "  --camera C        f,cx,cy,W,H:ex,ey,ez:tx,ty,tz (focal length, principal\n"
    "                    point and image size in pixels; eye and target in the\n"
    "                    BVH's world coordinates; up is +Y); auto[:SHOT]: the\n"
    "                    camera invanim camera gives for the skeleton's motion\n"
    "                    (as render --camera auto does), printed on stderr\n"
    "  --points P.txt    one clicked joint a line: `joint x y` (pixels, x right,\n"
    "                    y down); the name as in the BVH (spaces allowed: the last\n"
    "                    two fields are the numbers), an End Site as its parent's\n"
    "                    name plus `_end`; `#` starts a comment; joints not\n"
    "                    clicked are simply omitted\n"
    "  --init KF.txt     the initial pose: the first keyframe line of KF.txt\n"
    "                    (default: the BVH's first frame, else its rest pose\n"
    "                    placed in front of the camera over the clicked joints)\n"
    "  --depth-search    then choose the body's distance by its marginal\n"
    "                    likelihood (helps a rough init, whose fit leans toward\n"
    "                    the camera; slightly worse from a close one)\n"
    "  --frame N         the result's frame index (0..2147483647; the video frame\n"
    "                    the clicks are from), as track's --keyframes expects it\n"
    "  --turns N         also fit from the initial pose turned about the vertical\n"
    "                    through the pelvis by 360/N, 2 360/N ... degrees (N in\n"
    "                    1..360; 4: quarter turns) and keep the fit of the lowest\n"
    "                    RMS reprojection error: from the hips up, one view\n"
    "                    hardly tells which way the trunk faces; a line on stderr\n"
    "                    gives every start's error and the turn kept\n"
    "  --turn DEG        first turn the initial pose by DEG degrees (-360..360)\n"
    "                    about the vertical through the pelvis (with --turns,\n"
    "                    the turns count from there)\n"
    "  --prior DB.bvh ...  keep the pose near a motion database: every frame of\n"
    "                    the clips (the skeleton's joints, parents and channels)\n"
    "                    as pose vectors; each joint's rotation pulled toward the\n"
    "                    database's pose (--prior-mode), W px per radian away\n"
    "                    (the initial-pose prior's units: it has 8)\n"
    "  --prior-weight W  the prior's weight, 0.01..1000 px per radian (default " FIT_PRIOR_WEIGHT_S ")\n"
    "  --prior-mode M    eigen (default): the pose projected on the database's 12\n"
    "                    KL axes (only the part off them costs); nearest: the\n"
    "                    database frame nearest the pose\n"
    "  -o KF.txt         the result\n"
    "\n";
static const char fit_help2[] =
    "Keyframe files: one keyframe a line, the frame index followed by every\n"
    "channel value in the BVH's channel order (the numbers of a MOTION row);\n"
    "`#` comments.  The result keeps --init's frame index (else 0) unless --frame\n"
    "gives it, 6 decimals.  A summary (iterations, RMS reprojection error) goes to\n"
    "stderr.  Each clicked joint gives two coordinates; the pose parameters they\n"
    "move are the body's position (3) and orientation (up to 3) and, for each joint\n"
    "with clicked joints below it, 2 per bone of non-zero length leading to them\n"
    "(its direction; 3 at most per joint).  When the clicked joints give fewer\n"
    "coordinates than that, a\n"
    "warning names how many joints it needed: the rest of the pose came from the\n"
    "initial pose, not from the clicks.\n"
    "\n"
    "Exit status: 0 ok (also when the iteration limit was reached first: a\n"
    "warning says so), 1 bad input or a failed fit (messages name FILE:LINE;\n"
    "no output file is left), 2 bad usage.\n";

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

static int parse_num(const char *f, size_t n, double *out)
{
    return cli_double_text(f, n, -CLI_FIX_LIMIT, CLI_FIX_LIMIT, out) == CLI_NUM_OK;
}

/* End of the line at t (exclusive of '\n'), its content up to a '#'. */
static const char *line_end(const char *t, const char **next)
{
    const char *e = strchr(t, '\n'), *h;
    if (!e) e = t + strlen(t);
    *next = *e ? e + 1 : e;
    h = memchr(t, '#', (size_t)(e - t));
    return h ? h : e;
}

static int read_points(const char *path, const ia_skeleton *s, ia_fit_obs **obs, int *nobs)
{
    size_t len;
    char *text = cli_read_text("fit", path, &len);
    const char *t, *next;
    int line = 0, n = 0, cap = 0;
    ia_fit_obs *o = NULL;
    if (!text) return 0;
    for (t = text; *t; t = next) {
        const char *e = line_end(t, &next), *f, *p = t, *fl[3] = {0, 0, 0};
        size_t fn[3] = {0, 0, 0}, nl;
        double x, y;
        int nf = 0, j;
        line++;
        /* Keep the last three fields' starts: name ... x y. */
        while (next_field(&p, e, &f, &nl)) {
            fl[0] = fl[1]; fn[0] = fn[1];
            fl[1] = fl[2]; fn[1] = fn[2];
            fl[2] = f; fn[2] = nl;
            nf++;
        }
        if (nf == 0) continue;
        if (nf < 3) {
            fprintf(stderr, "invanim fit: %s:%d: expected `joint x y`\n", path, line);
            goto fail;
        }
        if (!parse_num(fl[1], fn[1], &x) || !parse_num(fl[2], fn[2], &y)) {
            fprintf(stderr, "invanim fit: %s:%d: not a pixel position (two numbers within +-32767.99998): '%.*s %.*s'\n",
                    path, line, (int)fn[1], fl[1], (int)fn[2], fl[2]);
            goto fail;
        }
        {
            /* The name: from the first field to the end of the third-last. */
            const char *ns = t;
            size_t nlen;
            while (*ns == ' ' || *ns == '\t') ns++;
            nlen = (size_t)(fl[0] + fn[0] - ns);
            for (j = 0; j < s->njoints; j++)
                if (strlen(s->j[j].name) == nlen && !memcmp(s->j[j].name, ns, nlen)) break;
            if (j == s->njoints) {
                fprintf(stderr, "invanim fit: %s:%d: unknown joint '%.*s'\n", path, line,
                        (int)nlen, ns);
                goto fail;
            }
        }
        if (n == cap) {
            ia_fit_obs *no;
            cap = cap ? 2 * cap : 64;
            no = (ia_fit_obs *)realloc(o, (size_t)cap * sizeof *o);
            if (!no) { fprintf(stderr, "invanim fit: out of memory\n"); goto fail; }
            o = no;
        }
        o[n].joint = (int16_t)j;
        o[n].u = ia_fix_from_double(x);
        o[n].v = ia_fix_from_double(y);
        n++;
    }
    if (n == 0) {
        fprintf(stderr, "invanim fit: %s: no joints given\n", path);
        goto fail;
    }
    free(text);
    *obs = o;
    *nobs = n;
    return 1;
fail:
    free(text);
    free(o);
    return 0;
}

/* The pose parameters the clicked nodes move (see fit_help): the root's
 * position (3), and for every node with rotation channels 2 per child
 * branch holding a clicked node (the direction of the bone toward it), 3 at
 * most; *distinct the clicked nodes, each counted once. */
static int determined_params(const ia_skeleton *s, const ia_fit_obs *obs, int nobs, int *distinct)
{
    static unsigned char seen[INVANIM_MAX_JOINTS], below[INVANIM_MAX_JOINTS];
    static int branches[INVANIM_MAX_JOINTS];
    int i, j, params = 3;
    memset(seen, 0, sizeof seen);
    memset(below, 0, sizeof below);
    memset(branches, 0, sizeof branches);
    *distinct = 0;
    for (i = 0; i < nobs; i++)
        if (!seen[obs[i].joint]) {
            seen[obs[i].joint] = 1;
            (*distinct)++;
        }
    /* children come after their parents: one pass from the leaves */
    for (j = s->njoints - 1; j >= 0; j--) {
        if (seen[j]) below[j] = 1;
        if (below[j] && s->j[j].parent >= 0) {
            const ia_joint *c = &s->j[j];
            below[c->parent] = 1;
            /* a zero-length bone moves nothing its own rotation does not */
            if (c->has_pos || c->offset.x || c->offset.y || c->offset.z) branches[c->parent]++;
        }
    }
    for (j = 0; j < s->njoints; j++)
        if (s->j[j].has_rot) params += 2 * branches[j] < 3 ? 2 * branches[j] : 3;
    return params;
}

/* The first keyframe of path (cli_read_keyframes) into index and values. */
static int read_keyframe(const char *path, const ia_skeleton *s, long *index, ia_fix *values)
{
    cli_keyframes kf;
    if (!cli_read_keyframes("fit", path, s, &kf)) return 0;
    *index = kf.frame[0];
    memcpy(values, kf.values, sizeof *values * (size_t)s->nchannels);
    cli_keyframes_free(&kf);
    return 1;
}

int ia_cmd_fit(int argc, char **argv)
{
    static ia_skeleton s;
    static ia_pose init, out;
    const char *skel = NULL, *camarg = NULL, *pts = NULL, *initp = NULL, *outp = NULL;
    char *text = NULL, *tmp = NULL, *line = NULL;
    size_t len, motion_at, need, ll;
    int motion_line, i, nobs = 0, rc = 1;
    long index = 0;
    ia_fix *values = NULL, *prev = NULL;
    ia_fit_obs *obs = NULL;
    ia_camera cam;
    ia_fit_report rep;
    ia_fit_params fp;
    ia_status st;
    void *work = NULL;
    FILE *f;
    int depth_search = 0, frame_arg = -1, turns = 0, chosen = 0;
    double turn_deg = 0;
    ia_fit_report each[360];
    static cli_prior_opts po;
    static cli_prior prior;

    if (cli_wants_help(argc, argv)) {
        fputs(fit_help, stdout);
        fputs(fit_help2, stdout);
        return 0;
    }
    prior.mem = NULL;
    po.n = 0;
    po.mode = IA_PRIOR_EIGEN;
    po.weight = FIT_PRIOR_WEIGHT;
    for (i = 1; i < argc; i++) {
        const char **dst;
        if (!strcmp(argv[i], "--depth-search")) { depth_search = 1; continue; }
        {
            int pa = cli_prior_arg("fit", argc, argv, &i, &po);
            if (pa < 0) return 2;
            if (pa) continue;
        }
        if (!strcmp(argv[i], "--turns")) {
            const char *fv = cli_value("fit", argc, argv, &i);
            if (!fv || !cli_int("fit", "--turns", fv, 1, 360, &turns)) return 2;
            continue;
        }
        if (!strcmp(argv[i], "--turn")) {
            const char *fv = cli_value("fit", argc, argv, &i);
            if (!fv || !cli_double("fit", "--turn", fv, -360, 360, &turn_deg)) return 2;
            continue;
        }
        if (!strcmp(argv[i], "--frame")) {
            const char *fv = cli_value("fit", argc, argv, &i);
            int fr;
            if (!fv || !cli_int("fit", "--frame", fv, 0, 2147483647L, &fr)) return 2;
            frame_arg = fr;
            continue;
        }
        dst = !strcmp(argv[i], "--skeleton") ? &skel
                           : !strcmp(argv[i], "--camera") ? &camarg
                           : !strcmp(argv[i], "--points") ? &pts
                           : !strcmp(argv[i], "--init")   ? &initp
                           : !strcmp(argv[i], "-o")       ? &outp
                                                          : NULL;
        if (!dst) {
            fprintf(stderr, "invanim fit: unknown argument '%s' (see invanim fit --help)\n", argv[i]);
            return 2;
        }
        if (!(*dst = cli_value("fit", argc, argv, &i))) return 2;
    }
    if (!skel || !camarg || !pts || !outp) {
        fprintf(stderr, "invanim fit: --skeleton, --camera, --points and -o are required "
                        "(see invanim fit --help)\n");
        return 2;
    }
    {
        int k = cli_camera_for("fit", camarg, skel, NULL, &cam);
        if (k <= 0) return k ? 1 : 2;
    }
    {
        static const char *ins[3 + CLI_PRIOR_MAX_FILES];
        ins[0] = skel; ins[1] = pts; ins[2] = initp;
        for (i = 0; i < po.n; i++) ins[3 + i] = po.paths[i];
        if (!cli_outputs_distinct("fit", &outp, 1, ins, 3 + po.n)) return 2;
    }
    if (!cli_read_bvh("fit", skel, &s, &text, &len, &motion_at, &motion_line)) return 1;
    values = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *values);
    prev = (ia_fix *)calloc((size_t)s.nchannels + 1, sizeof *prev);
    if (!values || !prev) { fprintf(stderr, "invanim fit: out of memory\n"); goto done; }
    if (!read_points(pts, &s, &obs, &nobs)) goto done;
    if (initp) {
        if (!read_keyframe(initp, &s, &index, values)) goto done;
    } else if (s.nframes > 0) {
        ia_bvh_reader rd;
        ia_bvh_error err;
        ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
        if (ia_bvh_next_frame(&rd, &s, values, &err) != IA_OK) {
            fprintf(stderr, "invanim fit: %s:%d: %s\n", skel, err.line, err.msg);
            goto done;
        }
    } else {
        rest_init(&s, &cam, obs, nobs, values);
    }
    {
        int inside = 0;
        for (i = 0; i < nobs; i++)
            inside += obs[i].u >= 0 && obs[i].v >= 0 && obs[i].u <= ia_fix_from_int(cam.width) &&
                      obs[i].v <= ia_fix_from_int(cam.height);
        if (!inside) {
            fprintf(stderr, "invanim fit: %s: none of the %d clicked points is inside the camera's %dx%d "
                            "image (--camera)\n", pts, nobs, cam.width, cam.height);
            goto done;
        }
        if (!cli_nodes_in_view(&s, values, &cam)) {
            fprintf(stderr, "invanim fit: --camera: the camera sees no joint of the initial pose (%s): all "
                            "behind it or outside its %dx%d image; give a camera that sees the body or "
                            "an --init pose in its view\n",
                    initp ? initp : skel, cam.width, cam.height);
            goto done;
        }
    }
    memcpy(prev, values, (size_t)s.nchannels * sizeof *values);
    ia_pose_from_channels(&s, values, &init);
    if (turn_deg != 0) {
        ia_pose_turn(&s, &init, ia_pose_pelvis(&s), ia_fix_from_double(turn_deg * 3.14159265358979323846 / 180), &init);
        ia_pose_to_channels(&s, &init, prev, values);
        if (!cli_nodes_in_view(&s, values, &cam)) {
            fprintf(stderr, "invanim fit: --turn %g: the camera sees no joint of the turned initial pose\n", turn_deg);
            goto done;
        }
    }

    need = ia_fit_work_bytes(&s, nobs);
    work = malloc(need ? need : 1);
    if (!work) { fprintf(stderr, "invanim fit: out of memory\n"); goto done; }
    ia_fit_default_params(&fp);
    if (depth_search) fp.depth_evals = 12;
    if (po.n) {
        if (!cli_prior_load("fit", skel, &s, po.paths, po.n, &prior)) goto done;
        prior.pr.mode = po.mode;
        prior.pr.weight = ia_fix_from_double(po.weight);
        prior.pr.shrink = po.mode == IA_PRIOR_EIGEN ? ia_fix_from_double(IA_PRIOR_SHRINK) : 0;
        fp.prior_weight = ia_fix_from_double(IA_PRIOR_INIT_WEIGHT);
    }
    if (turns)
        st = ia_fit_pose_turns(&s, &cam, obs, nobs, &init, &fp, po.n ? &prior.pr : NULL, turns, work, need, &out,
                               &rep, &chosen, each);
    else
        st = ia_fit_pose_prior(&s, &cam, obs, nobs, &init, &fp, po.n ? &prior.pr : NULL, work, need, &out, &rep);
    if (st != IA_OK && st != IA_ERR_NOCONV) {
        fprintf(stderr, "invanim fit: %s%s\n", ia_strerror(st),
                st == IA_ERR_ARG ? " (is every clicked joint in front of the camera?)" : "");
        goto done;
    }
    fprintf(stderr, "invanim fit: %d points, %d iterations, rms reprojection error %.3f px "
                    "(initial %.3f px)%s\n",
            nobs, rep.iters, ia_fix_to_double(rep.rms_px), ia_fix_to_double(rep.rms_init_px),
            st == IA_ERR_NOCONV ? "; warning: iteration limit reached before convergence" : "");
    if (turns) {
        int k;
        fprintf(stderr, "invanim fit: turns: kept %g degrees;", 360.0 * chosen / turns);
        for (k = 0; k < turns; k++) {
            if (each[k].iters < 0) fprintf(stderr, " %g: failed", 360.0 * k / turns);
            else fprintf(stderr, " %g: %.3f px", 360.0 * k / turns, ia_fix_to_double(each[k].rms_px));
            fputs(k + 1 < turns ? "," : "\n", stderr);
        }
    }
    if (rep.depth_trials > 0)
        fprintf(stderr, "invanim fit: depth search: the body moved %.2f%% %s the camera (%d trials)\n",
                100 * fabs(ia_fix_to_double(rep.depth_shift)),
                rep.depth_shift < 0 ? "toward" : "away from", rep.depth_trials);
    {
        int distinct = 0, params = determined_params(&s, obs, nobs, &distinct);
        if (2 * distinct < params)
            fprintf(stderr, "invanim fit: warning: %d clicked joint%s give%s %d coordinates for the %d pose "
                            "parameters %s move%s; at least %d clicked joints are needed to determine "
                            "them (the rest of this pose is the initial pose's, not measured)\n",
                    distinct, distinct == 1 ? "" : "s", distinct == 1 ? "s" : "", 2 * distinct, params,
                    distinct == 1 ? "it" : "they", distinct == 1 ? "s" : "", (params + 1) / 2);
    }
    ia_pose_to_channels(&s, &out, prev, values);
    if (frame_arg >= 0) index = frame_arg;

    /* The line, then the output (a temporary renamed into place). */
    ll = ia_bvh_write_frame(&s, values, NULL, 0) + 1;
    line = (char *)malloc(ll);
    if (!line) { fprintf(stderr, "invanim fit: out of memory\n"); goto done; }
    ia_bvh_write_frame(&s, values, line, ll);
    if (!(f = cli_open_tmp("fit", outp, &tmp))) goto done;
    if (fprintf(f, "%ld %s", index, line) < 0) {
        fprintf(stderr, "invanim fit: %s: write error\n", outp);
        cli_abort_tmp(f, tmp);
        goto done;
    }
    if (!cli_commit_tmp("fit", outp, f, tmp)) goto done;
    rc = 0;
done:
    cli_prior_free(&prior);
    free(line);
    free(work);
    free(obs);
    free(prev);
    free(values);
    free(text);
    return rc;
}
