/*
 * tests/test_fit_prior.c - the motion-database prior of the keyframe fit
 * (invanim.c section 22, ia_fit_pose_prior).
 *
 * Truths, in both builds:
 *  - without a prior ia_fit_pose_prior is ia_fit_pose bit for bit (the
 *    same pose, the same report), on every real fit below;
 *  - the prior's target: the nearest sample is the brute-force nearest,
 *    the eigen target of a database sample lies within rounding of it
 *    (a sample is on its own eigenspace only with every axis: checked
 *    with k = dim on a small database), argument errors;
 *  - real poses (Bandai Namco clips in ../shared/data; skipped when
 *    absent) under test_fit's conditions: the known pose of a frame
 *    projected through a camera 3 heights away (640x480, f = 800), 1-px
 *    Gaussian noise, 20% of the nodes dropped, the init every rotation
 *    10-15 degrees off and the root 5% of the height away; and the same
 *    observations fitted from the pose 0.4 s earlier (the previous
 *    keyframe).  The database: the same action's takes in other styles,
 *    never the clip measured.  Error: the mean 3-D joint error over all
 *    nodes as a share of the body's height (frame 0's vertical extent),
 *    over 4 frames x 2 views.
 * Asserted (make test, the held-out clip dataset-1 walk_normal_001 with
 * the tested setting, IA_PRIOR_*): the prior lowers the mean error both
 * from the perturbed pose and from the pose 0.4 s earlier.  Printed (make
 * bench-fit, --all): every row, eigen and nearest, the tuning clips
 * (dataset-2's normal-style walk and run, on which the setting was
 * chosen) marked [tune], the bench's clips [held], against the issue's
 * targets (1.5% and 2.5% of height), `met` or `not met`.
 *
 * Usage: test_fit_prior [--all] [--weight W] [--mode nearest|eigen]
 *                       [--clip BVH --db BVH...]
 *   --all    every bench row (make bench-fit)
 *   --clip   one clip against the listed database (tuning)
 *   --cost N N calls of ia_pose_prior_rotations on a 1,000-sample
 *            database (--mode), callgrind's subject
 *            (tests/bench_prior_cost.sh)
 */
#include "tests/test.h"
/* Usage: test_fit_prior [--all] [--weight W] [--mode nearest|eigen]
 *        [--init-weight W] [--shrink S] [--k K] [--cost N]
 *        [--clip BVH --db BVH...] */

#include "tests/fit_perturb.h"

static double F(ia_fix x) { return ia_fix_to_double(x); }
static ia_fix X(double d) { return ia_fix_from_double(d); }
static ia_vec3 V(double x, double y, double z) { return ia_vec3_make(X(x), X(y), X(z)); }

static double dist3(ia_vec3 a, ia_vec3 b)
{
    double dx = F(a.x) - F(b.x), dy = F(a.y) - F(b.y), dz = F(a.z) - F(b.z);
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* ---- a database from BVH clips (every frame) ---- */
static ia_db db;
static void *db_mem;

static int each_frame(const char *path, const ia_skeleton *want, int (*fn)(const ia_skeleton *, const ia_pose *))
{
    static ia_skeleton s;
    static ia_pose p;
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    char *text = ia_t_slurp(path, NULL);
    size_t at;
    int line, ok = 1;
    ia_bvh_error err;
    ia_bvh_reader rd;
    if (!text) { fprintf(stderr, "%s: absent\n", path); return 0; }
    if (ia_bvh_parse(text, strlen(text), &s, &at, &line, &err) != IA_OK) {
        fprintf(stderr, "%s:%d: %s\n", path, err.line, err.msg);
        free(text);
        return 0;
    }
    if (ia_skeleton_mismatch(want, &s) >= 0) {
        fprintf(stderr, "%s: another skeleton\n", path);
        free(text);
        return 0;
    }
    ia_bvh_reader_init(&rd, text, strlen(text), at, line);
    while (ia_bvh_next_frame(&rd, &s, vals, &err) == IA_OK) {
        ia_pose_from_channels(want, vals, &p);
        if (!fn(want, &p)) { ok = 0; break; }
    }
    free(text);
    return ok;
}
static int ref_fn(const ia_skeleton *s, const ia_pose *p) { ia_db_ref_add(&db, s, p); return 1; }
static int db_cap = 20000; /* samples kept (--cost: 1000; the rest of the clips left out) */
static int add_fn(const ia_skeleton *s, const ia_pose *p) { return db.n >= db_cap || ia_db_add(&db, s, p) == IA_OK; }

static int build_db(const ia_skeleton *s, char **paths, int n)
{
    int i;
    static unsigned char kw[IA_KL_WORK_BYTES(INVANIM_KL_MAX_DIM)];
    free(db_mem);
    db_mem = malloc(ia_db_bytes(20000, INVANIM_KL_MAX_DIM));
    if (!db_mem || ia_db_init(&db, s, NULL, 20000, db_mem, ia_db_bytes(20000, INVANIM_KL_MAX_DIM)) != IA_OK) return 0;
    for (i = 0; i < n; i++)
        if (!each_frame(paths[i], s, ref_fn)) return 0;
    if (ia_db_ref_done(&db) != IA_OK) return 0;
    for (i = 0; i < n; i++) {
        ia_db_new_clip(&db);
        if (!each_frame(paths[i], s, add_fn)) return 0;
    }
    return ia_db_train(&db, db.dim < 12 ? db.dim : 12, kw, sizeof kw) == IA_OK;
}

/* ---- the fits ---- */
#define NFRAMES 4
#define NVIEWS 2
#define RING 64
static ia_pose ring[RING];

typedef struct row {
    double none, prior, none_prev, prior_prev, init, init_prev;
    double al_none, al_prior, al_none_prev, al_prior_prev; /* centroids aligned */
    int n, nprev, identical;
} row;

static double last_aligned; /* the last err_of's error with the centroids aligned */
static double err_of(const ia_skeleton *s, const ia_pose *p, const ia_xform *wt, double height)
{
    static ia_xform wf[INVANIM_MAX_JOINTS];
    double e = 0, c[3] = {0, 0, 0}, a = 0;
    int j;
    ia_fk(s, p, wf);
    for (j = 0; j < s->njoints; j++) {
        e += dist3(wf[j].t, wt[j].t) / height;
        c[0] += (F(wf[j].t.x) - F(wt[j].t.x)) / s->njoints;
        c[1] += (F(wf[j].t.y) - F(wt[j].t.y)) / s->njoints;
        c[2] += (F(wf[j].t.z) - F(wt[j].t.z)) / s->njoints;
    }
    for (j = 0; j < s->njoints; j++) {
        double dx = F(wf[j].t.x) - F(wt[j].t.x) - c[0], dy = F(wf[j].t.y) - F(wt[j].t.y) - c[1],
               dz = F(wf[j].t.z) - F(wt[j].t.z) - c[2];
        a += sqrt(dx * dx + dy * dy + dz * dz) / height;
    }
    last_aligned = a / s->njoints;
    return e / s->njoints;
}

/* The clip's fits with and without the prior (a database already built
 * for its skeleton). */
static ia_fit_params prior_params; /* the fit's parameters with the prior */

static int fit_clip(const char *path, const ia_pose_prior *pr, row *r)
{
    static ia_skeleton s;
    static ia_pose truth, init, out, out2;
    static ia_xform wt[INVANIM_MAX_JOINTS];
    static ia_fit_obs obs[INVANIM_MAX_JOINTS];
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    int frames_wanted[NFRAMES];
    char *text = ia_t_slurp(path, NULL);
    size_t at;
    int line, fi, frame, k, j, i, drop[INVANIM_MAX_JOINTS], back = 12;
    ia_bvh_error err;
    ia_bvh_reader rd;
    double height = 0;
    memset(r, 0, sizeof *r);
    r->identical = 1;
    lcg_s = 0x9E3779B97F4A7C15ull; /* every clip its own fixed draws */
    if (!text) return 0;
    if (ia_bvh_parse(text, strlen(text), &s, &at, &line, &err) != IA_OK) { free(text); return 0; }
    for (fi = 0; fi < NFRAMES; fi++) frames_wanted[fi] = (int)((s.nframes - 1) * (fi + 0.5) / NFRAMES);
    if (s.frame_ns > 0 && s.frame_ns < 20000000) back = 48;
    ia_bvh_reader_init(&rd, text, strlen(text), at, line);
    for (frame = 0, fi = 0; fi < NFRAMES; frame++) {
        if (ia_bvh_next_frame(&rd, &s, vals, &err) != IA_OK) break;
        ia_pose_from_channels(&s, vals, &truth);
        if (frame == 0) {
            double lo = 1e30, hi = -1e30;
            ia_fk(&s, &truth, wt);
            for (j = 0; j < s.njoints; j++) { lo = fmin(lo, F(wt[j].t.y)); hi = fmax(hi, F(wt[j].t.y)); }
            height = hi - lo;
        }
        ring[frame % RING] = truth;
        if (frame != frames_wanted[fi]) continue;
        for (k = 0; k < NVIEWS; k++) {
            ia_camera cam;
            ia_fit_report r1, r2;
            ia_status s1, s2;
            double az = 6.283185307179586 * (0.1 + 0.37 * (fi * NVIEWS + k)), cx = 0, cy = 0, cz = 0;
            ia_vec3 root, eye;
            int nobs = 0, ndrop = (int)(0.2 * s.njoints + 0.5);
            ia_fk(&s, &truth, wt);
            for (j = 0; j < s.njoints; j++) { cx += F(wt[j].t.x); cy += F(wt[j].t.y); cz += F(wt[j].t.z); }
            root = V(cx / s.njoints, cy / s.njoints, cz / s.njoints);
            eye = V(F(root.x) + 3.0 * height * sin(az), F(root.y) + 0.3 * height, F(root.z) + 3.0 * height * cos(az));
            CHECK(ia_camera_look_at(&cam, X(800), X(320), X(240), 640, 480, eye, root) == IA_OK);
            for (j = 0; j < s.njoints; j++) drop[j] = 0;
            for (i = 0; i < ndrop;) {
                j = (int)(rnd32() % (uint32_t)s.njoints);
                if (!drop[j]) { drop[j] = 1; i++; }
            }
            for (j = 0; j < s.njoints; j++) {
                ia_fix u, v;
                double du = gauss(), dv = gauss();
                if (!ia_camera_project(&cam, wt[j].t, &u, &v, NULL) || F(u) < 0 || F(u) > 640 || F(v) < 0 ||
                    F(v) > 480 || drop[j])
                    continue;
                obs[nobs].joint = (int16_t)j;
                obs[nobs].u = X(F(u) + du);
                obs[nobs].v = X(F(v) + dv);
                nobs++;
            }
            init = truth;
            perturb_init(&init, &s, height);
            need_work(ia_fit_work_bytes(&s, nobs));
            s1 = ia_fit_pose(&s, &cam, obs, nobs, &init, NULL, work, work_cap, &out, &r1);
            s2 = ia_fit_pose_prior(&s, &cam, obs, nobs, &init, NULL, NULL, work, work_cap, &out2, &r2);
            if (s1 != s2 || memcmp(&out, &out2, sizeof out) || memcmp(&r1, &r2, sizeof r1)) r->identical = 0;
            r->none += err_of(&s, &out, wt, height);
            r->al_none += last_aligned;
            r->init += err_of(&s, &init, wt, height);
            s2 = ia_fit_pose_prior(&s, &cam, obs, nobs, &init, &prior_params, pr, work, work_cap, &out2, &r2);
            CHECK_MSG(s2 == IA_OK || s2 == IA_ERR_NOCONV, "%s: %s", path, ia_strerror(s2));
            r->prior += err_of(&s, &out2, wt, height);
            r->al_prior += last_aligned;
            if (getenv("IA_VERBOSE")) {
                static ia_pose o3;
                ia_fit_report r3;
                double e1 = err_of(&s, &out, wt, height), e2 = err_of(&s, &out2, wt, height), e3;
                ia_fit_pose_prior(&s, &cam, obs, nobs, &truth, &prior_params, pr, work, work_cap, &o3, &r3);
                e3 = err_of(&s, &o3, wt, height);
                printf("  frame %d view %d: none %.2f%% (rms %.2f) prior %.2f%% (rms %.2f) prior-from-truth %.2f%% (rms %.2f, aligned %.2f%%)\n",
                       frame, k, 100 * e1, F(r1.rms_px), 100 * e2, F(r2.rms_px), 100 * e3, F(r3.rms_px), 100 * last_aligned);
            }
            r->n++;
            if (frame >= back) {
                const ia_pose *pv = &ring[(frame - back) % RING];
                s1 = ia_fit_pose(&s, &cam, obs, nobs, pv, NULL, work, work_cap, &out, &r1);
                r->none_prev += err_of(&s, &out, wt, height);
                r->al_none_prev += last_aligned;
                r->init_prev += err_of(&s, pv, wt, height);
                s2 = ia_fit_pose_prior(&s, &cam, obs, nobs, pv, &prior_params, pr, work, work_cap, &out2, &r2);
                CHECK_MSG(s2 == IA_OK || s2 == IA_ERR_NOCONV, "%s: %s", path, ia_strerror(s2));
                r->prior_prev += err_of(&s, &out2, wt, height);
                r->al_prior_prev += last_aligned;
                if (getenv("IA_VERBOSE"))
                    printf("  frame %d view %d from 0.4 s earlier: none %.2f%% (rms %.2f) prior %.2f%% (rms %.2f, aligned %.2f%%)\n",
                           frame, k, 100 * err_of(&s, &out, wt, height), F(r1.rms_px), 100 * err_of(&s, &out2, wt, height),
                           F(r2.rms_px), 100 * last_aligned);
                r->nprev++;
            }
        }
        fi++;
    }
    free(text);
    if (r->n) { r->none /= r->n; r->prior /= r->n; r->init /= r->n; r->al_none /= r->n; r->al_prior /= r->n; }
    if (r->nprev) {
        r->none_prev /= r->nprev; r->prior_prev /= r->nprev; r->init_prev /= r->nprev;
        r->al_none_prev /= r->nprev; r->al_prior_prev /= r->nprev;
    }
    return r->n > 0;
}

static int load_skeleton(const char *path, ia_skeleton *s)
{
    char *text = ia_t_slurp(path, NULL);
    size_t at;
    int line, ok;
    ia_bvh_error err;
    if (!text) return 0;
    ok = ia_bvh_parse(text, strlen(text), s, &at, &line, &err) == IA_OK;
    free(text);
    return ok;
}

static const char *const styles[] = {"dataset-2-styles/dataset-2_%s_feminine_00%d.bvh",
                                     "dataset-2-styles/dataset-2_%s_youthful_00%d.bvh",
                                     "dataset-2-active/dataset-2_%s_active_00%d.bvh",
                                     "dataset-2/dataset-2_%s_normal_00%d.bvh"};

/* The database of `action` in every style but `skip` (3: the normal style
 * left out), takes 1-3. */
static int style_db(const char *data, const char *action, int skip, char **paths)
{
    int st, t, n = 0;
    for (st = 0; st < 4; st++) {
        if (st == skip) continue;
        for (t = 1; t <= 3; t++) {
            char rel[200];
            snprintf(rel, sizeof rel, styles[st], action, t);
            paths[n] = (char *)malloc(strlen(data) + strlen(rel) + 16);
            sprintf(paths[n], "%s/mocap/bandai/%s", data, rel);
            n++;
        }
    }
    return n;
}

static void report(const char *name, const char *mode, double w, const row *r, int ndb)
{
    printf("fit prior %s (%s, weight %.0f, database %d samples): from the perturbed pose %.3f%% of height "
           "without, %.3f%% with (init %.3f%%); target <= 1.5%%: %s\n",
           name, mode, w, ndb, 100 * r->none, 100 * r->prior, 100 * r->init, r->prior <= 0.015 ? "met" : "not met");
    printf("fit prior %s: centroid-aligned %.3f%% without, %.3f%% with; from 0.4 s earlier %.3f%%, %.3f%%\n", name,
           100 * r->al_none, 100 * r->al_prior, 100 * r->al_none_prev, 100 * r->al_prior_prev);
    if (r->nprev)
        printf("fit prior %s (%s, weight %.0f): from the pose 0.4 s earlier %.3f%% without, %.3f%% with "
               "(that pose %.3f%%); target <= 2.5%%: %s\n",
               name, mode, w, 100 * r->none_prev, 100 * r->prior_prev, 100 * r->init_prev,
               r->prior_prev <= 0.025 ? "met" : "not met");
}

/* ---- the target against brute force, errors ---- */
static void test_target(const char *data)
{
    static ia_skeleton s;
    char path[700], *paths[12];
    ia_pose_prior pr;
    ia_fix t[INVANIM_KL_MAX_DIM], x[INVANIM_KL_MAX_DIM];
    int n, i, r, best = -1, got;
    double bd = 1e300;
    snprintf(path, sizeof path, "%s/mocap/bandai/dataset-2/dataset-2_run_normal_001.bvh", data);
    if (!load_skeleton(path, &s)) { SKIP("%s absent", path); return; }
    n = style_db(data, "run", 3, paths);
    CHECK(build_db(&s, paths, n));
    for (i = 0; i < n; i++) free(paths[i]);
    /* a pose vector off every sample: sample 10 plus 0.05 rad on every dim */
    for (i = 0; i < db.dim; i++) x[i] = ia_fix_add(db.x[10 * db.dim + i], X(i % 2 ? 0.05 : -0.05));
    for (r = 0; r < db.n; r++) {
        double d = 0;
        for (i = 0; i < db.dim; i++) { double e = F(x[i]) - F(db.x[r * db.dim + i]); d += e * e; }
        if (d < bd) { bd = d; best = r; }
    }
    pr.db = &db; pr.mode = IA_PRIOR_NEAREST; pr.k = 0; pr.weight = X(16); pr.shrink = 0;
    CHECK(ia_pose_prior_target(&pr, x, t, &got) == IA_OK);
    CHECK_EQ_INT(got, best);
    CHECK(!memcmp(t, db.x + (size_t)best * db.dim, sizeof *t * db.dim));
    /* the eigen target: mean + E E^T (x - mean), against doubles */
    pr.mode = IA_PRIOR_EIGEN;
    CHECK(ia_pose_prior_target(&pr, x, t, &got) == IA_OK && got == -1);
    {
        double y[INVANIM_KL_MAX_AXES], worst = 0;
        int j;
        for (j = 0; j < db.kl.k; j++) {
            double lim = 3 * sqrt(F(db.kl.var[j]));
            y[j] = 0;
            for (i = 0; i < db.dim; i++) y[j] += F(db.kl.axis[j][i]) * (F(x[i]) - F(db.kl.mean[i]));
            if (y[j] > lim) y[j] = lim;
            if (y[j] < -lim) y[j] = -lim;
        }
        for (i = 0; i < db.dim; i++) {
            double v = F(db.kl.mean[i]);
            for (j = 0; j < db.kl.k; j++) v += F(db.kl.axis[j][i]) * y[j];
            worst = fmax(worst, fabs(v - F(t[i])));
        }
        CHECK_MSG(worst < 2e-3, "eigen target off by %.5f rad", worst);
    }
    pr.weight = 0;
    CHECK_EQ_INT(ia_pose_prior_target(&pr, x, t, NULL), IA_ERR_ARG);
    pr.weight = X(16); pr.k = db.kl.k + 1;
    CHECK_EQ_INT(ia_pose_prior_target(&pr, x, t, NULL), IA_ERR_ARG);
    pr.k = 0; pr.mode = 7;
    CHECK_EQ_INT(ia_pose_prior_target(&pr, x, t, NULL), IA_ERR_ARG);
    /* the rotations of a database pose reproduce it: its own nearest sample */
    {
        static ia_pose p;
        static ia_rot3 tg[INVANIM_MAX_JOINTS];
        static ia_fix w[INVANIM_MAX_JOINTS];
        static ia_fix vals[INVANIM_MAX_JOINTS * 6];
        char *text = ia_t_slurp(path, NULL);
        size_t at;
        int line, j, bad = 0;
        ia_bvh_error err;
        ia_bvh_reader rd;
        double worst = 0;
        CHECK(ia_bvh_parse(text, strlen(text), &s, &at, &line, &err) == IA_OK);
        ia_bvh_reader_init(&rd, text, strlen(text), at, line);
        CHECK(ia_bvh_next_frame(&rd, &s, vals, &err) == IA_OK);
        free(text);
        ia_pose_from_channels(&s, vals, &p);
        /* a database of that one pose: the target is the pose itself */
        {
            static unsigned char one[IA_DB_BYTES(2, INVANIM_KL_MAX_DIM)];
            static ia_db d1;
            CHECK(ia_db_init(&d1, &s, NULL, 2, one, sizeof one) == IA_OK);
            ia_db_ref_add(&d1, &s, &p);
            CHECK(ia_db_ref_done(&d1) == IA_OK);
            CHECK(ia_db_add(&d1, &s, &p) == IA_OK);
            pr.db = &d1; pr.mode = IA_PRIOR_NEAREST; pr.k = 0; pr.weight = X(16); pr.shrink = 0;
            CHECK(ia_pose_prior_rotations(&pr, &s, &p, tg, w) == IA_OK);
            for (j = 0; j < s.njoints; j++) {
                int e;
                if (w[j] == 0) continue;
                for (e = 0; e < 9; e++) worst = fmax(worst, fabs(ia_unit_to_double(tg[j].m[e / 3][e % 3]) -
                                                                ia_unit_to_double(p.rot[j].m[e / 3][e % 3])));
                bad += w[j] != X(16);
            }
            CHECK_MSG(worst < 2e-3, "a database pose's own target off by %.5f", worst);
            CHECK_EQ_INT(bad, 0);
            pr.db = &db;
        }
    }
}

int main(int argc, char **argv)
{
    const char *data = ia_t_data_dir();
    const char *clip = NULL, *modes = "eigen";
    static char *dbp[256];
    int ndb = 0, all = 0, i, cost_mode = 0;
    double weight = IA_PRIOR_WEIGHT;
    ia_pose_prior pr;
    static ia_skeleton s;
    pr.k = 0;
   
    pr.shrink = X(IA_PRIOR_SHRINK);
    TEST_BEGIN("test_fit_prior");
    (void)FIXB;
    ia_fit_default_params(&prior_params);
    prior_params.prior_weight = X(IA_PRIOR_INIT_WEIGHT);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--all")) all = 1;
        else if (!strcmp(argv[i], "--weight") && i + 1 < argc) weight = atof(argv[++i]);
        else if (!strcmp(argv[i], "--mode") && i + 1 < argc) modes = argv[++i];
        else if (!strcmp(argv[i], "--init-weight") && i + 1 < argc) prior_params.prior_weight = X(atof(argv[++i]));
        else if (!strcmp(argv[i], "--k") && i + 1 < argc) pr.k = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--shrink") && i + 1 < argc) pr.shrink = X(atof(argv[++i]));
        else if (!strcmp(argv[i], "--clip") && i + 1 < argc) clip = argv[++i];
        else if (!strcmp(argv[i], "--cost") && i + 1 < argc) cost_mode = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--db")) { while (i + 1 < argc && argv[i + 1][0] != '-' && ndb < 256) dbp[ndb++] = argv[++i]; }
    }
    pr.db = &db; pr.weight = X(weight);
    pr.mode = !strcmp(modes, "eigen") ? IA_PRIOR_EIGEN : IA_PRIOR_NEAREST;
    if (cost_mode) {
        /* callgrind's subject (tests/bench_prior_cost.sh): n calls of the
         * prior's per-evaluation work on a 1,000-sample database of walks */
        static ia_pose p;
        static ia_rot3 tg[INVANIM_MAX_JOINTS];
        static ia_fix w[INVANIM_MAX_JOINTS], vals[INVANIM_MAX_JOINTS * 6];
        char path[700], *text;
        size_t at;
        int line, k;
        ia_bvh_error err;
        ia_bvh_reader rd;
        if (!data) { SKIP("../shared/data absent"); return TEST_END(); }
        snprintf(path, sizeof path, "%s/mocap/bandai/dataset-1/dataset-1_walk_normal_001.bvh", data);
        if (!load_skeleton(path, &s)) { SKIP("%s absent", path); return TEST_END(); }
        db_cap = 1000;
        ndb = style_db(data, "walk", 3, dbp);
        CHECK(build_db(&s, dbp, ndb));
        CHECK_EQ_INT(db.n, 1000);
        text = ia_t_slurp(path, NULL);
        CHECK(ia_bvh_parse(text, strlen(text), &s, &at, &line, &err) == IA_OK);
        ia_bvh_reader_init(&rd, text, strlen(text), at, line);
        CHECK(ia_bvh_next_frame(&rd, &s, vals, &err) == IA_OK);
        free(text);
        ia_pose_from_channels(&s, vals, &p);
        pr.mode = !strcmp(modes, "eigen") ? IA_PRIOR_EIGEN : IA_PRIOR_NEAREST;
        pr.shrink = pr.mode == IA_PRIOR_EIGEN ? X(IA_PRIOR_SHRINK) : 0;
        for (k = 0; k < cost_mode; k++) CHECK(ia_pose_prior_rotations(&pr, &s, &p, tg, w) == IA_OK);
        printf("prior cost: %d calls, %s, %d samples of %d dims, IA_DB_BYTES %zu\n", cost_mode, modes, db.n, db.dim,
               (size_t)IA_DB_BYTES(db.n, db.dim));
        return TEST_END();
    }
    if (clip) {
        row r;
        if (!load_skeleton(clip, &s) || !build_db(&s, dbp, ndb)) { CHECK_MSG(0, "%s: cannot load", clip); return TEST_END(); }
        if (fit_clip(clip, &pr, &r)) report(clip, modes, weight, &r, db.n);
        return TEST_END();
    }
    if (!data) { SKIP("../shared/data absent"); return TEST_END(); }
    test_target(data);
    {
        /* make test: the held-out bench clip dataset-1 walk_normal_001
         * (database: dataset-2's walks in the other three styles) with the
         * tested setting; --all: every row, both modes */
        static const struct { const char *name, *clip, *action, *role; } cases[] = {
            {"bandai_walk", "dataset-1/dataset-1_walk_normal_001.bvh", "walk", "held"},
            {"bandai_kick", "dataset-1/dataset-1_kick_normal_001.bvh", NULL, "held"},
            {"d2_walk_normal_001", "dataset-2/dataset-2_walk_normal_001.bvh", "walk", "tune"},
            {"d2_run_normal_001", "dataset-2/dataset-2_run_normal_001.bvh", "run", "tune"},
        };
        static const char *const actions[] = {"raise-up-both-hands", "raise-up-left-hand", "raise-up-right-hand",
                                              "run", "walk", "walk-turn-left", "walk-turn-right",
                                              "wave-both-hands", "wave-left-hand", "wave-right-hand"};
        char path[700];
        size_t c, a;
        int mi;
        row r;
        for (c = 0; c < (all ? sizeof cases / sizeof cases[0] : 1); c++) {
            snprintf(path, sizeof path, "%s/mocap/bandai/%s", data, cases[c].clip);
            if (!load_skeleton(path, &s)) { SKIP("%s absent", path); continue; }
            ndb = 0;
            if (cases[c].action) ndb = style_db(data, cases[c].action, 3, dbp);
            else /* no other take of a kick: every dataset-2 action in the other styles */
                for (a = 0; a < sizeof actions / sizeof actions[0]; a++) ndb += style_db(data, actions[a], 3, dbp + ndb);
            CHECK(build_db(&s, dbp, ndb));
            for (i = 0; i < ndb; i++) free(dbp[i]);
            for (mi = 0; mi < (all ? 2 : 1); mi++) {
                char name[128];
                /* nearest at its own best weight on the tuning walk, 8 */
                pr.mode = mi == 0 ? IA_PRIOR_EIGEN : IA_PRIOR_NEAREST;
                pr.shrink = mi == 0 ? X(IA_PRIOR_SHRINK) : 0;
                pr.weight = X(mi == 0 ? weight : 8);
                snprintf(name, sizeof name, "%s [%s]", cases[c].name, cases[c].role);
                CHECK(fit_clip(path, &pr, &r));
                CHECK_MSG(r.identical, "%s: no prior: not ia_fit_pose bit for bit", cases[c].name);
                report(name, mi == 0 ? "eigen" : "nearest", F(pr.weight), &r, db.n);
                if (c == 0 && mi == 0) {
                    /* measured when written: 12.66 -> 11.44% and 2.95 -> 2.11% */
                    CHECK_MSG(r.prior_prev < r.none_prev, "walk from 0.4 s earlier: prior %.3f%% not below %.3f%%",
                              100 * r.prior_prev, 100 * r.none_prev);
                    CHECK_MSG(r.prior < r.none, "walk from the perturbed pose: prior %.3f%% not below %.3f%%",
                              100 * r.prior, 100 * r.none);
                    ORACLE("walk_prior", r.prior, 0.003);
                    ORACLE("walk_prior_prev", r.prior_prev, 0.01);
                }
            }
        }
    }
    free(work);
    free(db_mem);
    return TEST_END();
}
