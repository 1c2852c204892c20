/*
 * tests/test_fit.c - keyframe fitting from 2-D joints (invanim.c section 11).
 *
 * Truths, in both builds:
 *  - closed forms: a root with translation only, two observed points a
 *    known distance apart (the depth follows from the scale), and a planar
 *    two-link arm seen head-on, both noise-free: the fit must reproduce the
 *    generating pose;
 *  - real poses nobody here wrote (CMU and Bandai Namco clips in
 *    ../shared/data/mocap; skipped when absent): the known pose of a frame
 *    is projected through a camera that sees the whole body, 1-pixel
 *    Gaussian noise added (own deterministic generator), 20% of the nodes
 *    dropped, and the pose fitted from an initial pose whose every joint
 *    rotation is perturbed by 10-15 degrees and whose root is moved by 5%
 *    of the body height.  Error: mean 3-D joint error (FK of the fit
 *    against FK of the truth, over all joints and End Sites) as a fraction
 *    of the body height (frame 0's vertical extent), per clip over its 8
 *    fits (4 frames x 2 views, the camera 3 heights away, 640x480,
 *    f = 800); a single fit past 10% fails.  Asserted: the fit halves the
 *    initial error and stays within 5%; the 2% target is reported
 *    (`target ...: met` / `not met` lines, `make bench-fit`), not met yet.
 *    Printed: the mean, the worst fit and joint, the initial pose's error,
 *    and the error of a fit started at the true pose itself (what the noise
 *    alone costs: monocular depth, since a bone tilted out of the image
 *    plane by phi shortens only by 1 - cos phi).  Measured when written:
 *    2.3-4.1% of height from the perturbed pose (initial 10-24%; 2.3-2.8%
 *    with the depth search, off by default, which is also run and must
 *    lower the mean over the clips), 1.6-2.0% from the true one, the error
 *    almost all along the viewing axis; the target is NOT met and this test
 *    says so.
 *    Exact observations fitted from the true pose must stay there (the
 *    depth search must not move them).
 *    The same observations fitted from the pose 0.4 s earlier (`fit
 *    --init` with the previous keyframe): the image must be fitted (mean
 *    RMS at most 1.5 px); the 3-D error is printed (4.9-15% of height when
 *    written: one view leaves the limbs' depth to priors centred on the
 *    wrong pose).
 *  - argument and capacity errors.
 * The float build's mean errors are the oracle of the fixed build's
 * (tolerant: the two take different rounding paths through the LM).
 */
#include "tests/test.h"


/* ---- deterministic generator (same sequence in both builds) ---- */
#include "tests/fit_perturb.h"

static double F(ia_fix x) { return ia_fix_to_double(x); }
static ia_fix X(double d) { return ia_fix_from_double(d); }
static ia_vec3 V(double x, double y, double z) { return ia_vec3_make(X(x), X(y), X(z)); }

static int parse(const char *text, ia_skeleton *s)
{
    size_t at;
    int line;
    ia_bvh_error err;
    ia_status st = ia_bvh_parse(text, strlen(text), s, &at, &line, &err);
    if (st) fprintf(stderr, "parse: line %d: %s\n", err.line, err.msg);
    return st == IA_OK;
}

static double dist3(ia_vec3 a, ia_vec3 b)
{
    double dx = F(a.x) - F(b.x), dy = F(a.y) - F(b.y), dz = F(a.z) - F(b.z);
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* ---- closed forms ---- */
static const char *bvh_trans =
    "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
    " End Site\n {\n  OFFSET 1 0 0\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";

static const char *bvh_arm =
    "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
    " JOINT B\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  End Site\n  {\n   OFFSET 0.8 0 0\n  }\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";

static void test_closed_forms(void)
{
    static ia_skeleton s;
    static ia_pose truth, init, out;
    static ia_xform wt[INVANIM_MAX_JOINTS], wf[INVANIM_MAX_JOINTS];
    ia_camera cam;
    ia_fit_obs obs[4];
    ia_fit_params p;
    ia_fit_report rep;
    ia_status st;
    int i, n;

    CHECK(ia_camera_look_at(&cam, X(500), X(160), X(120), 320, 240, V(0, 0, 10), V(0, 0, 0)) ==
          IA_OK);
    /* Translation only: the root at (0.3, -0.2, 0.5), the end 1 unit along
     * +X; init at the origin.  No depth prior (the answer is exact). */
    CHECK(parse(bvh_trans, &s));
    {
        ia_fix ch[3] = {X(0.3), X(-0.2), X(0.5)}, z[3] = {0, 0, 0};
        ia_pose_from_channels(&s, ch, &truth);
        ia_pose_from_channels(&s, z, &init);
    }
    ia_fk(&s, &truth, wt);
    for (i = 0; i < 2; i++) {
        obs[i].joint = (int16_t)i;
        CHECK(ia_camera_project(&cam, wt[i].t, &obs[i].u, &obs[i].v, NULL));
    }
    ia_fit_default_params(&p);
    p.depth_weight = 0;
    need_work(ia_fit_work_bytes(&s, 2));
    CHECK_EQ_INT(ia_fit_work_bytes(&s, 2), IA_FIT_WORK_BYTES(2, 3));
    st = ia_fit_pose(&s, &cam, obs, 2, &init, &p, work, work_cap, &out, &rep);
    CHECK_EQ_INT(st, IA_OK);
    CHECK(rep.converged);
    CHECK_NEAR(F(out.pos[0].x), 0.3, 2e-3);
    CHECK_NEAR(F(out.pos[0].y), -0.2, 2e-3);
    CHECK_NEAR(F(out.pos[0].z), 0.5, 1e-2); /* depth: through the 50-px scale */
    CHECK(F(rep.rms_px) < 0.01);
    CHECK(F(rep.rms_init_px) > 10);
    printf("closed form, translation: (%.5f %.5f %.5f) in %d iterations, rms %.4f px\n",
           F(out.pos[0].x), F(out.pos[0].y), F(out.pos[0].z), rep.iters, F(rep.rms_px));

    /* Planar two-link arm seen head-on: shoulder 40 deg, elbow -70 deg about
     * Z; init 25 deg off on each; elbow and hand observed.  No prior
     * (weight 0: twist is unobserved and simply stays). */
    CHECK(parse(bvh_arm, &s));
    {
        ia_fix ch[6] = {X(40), 0, 0, X(-70), 0, 0}, c0[6] = {X(15), 0, 0, X(-45), 0, 0};
        ia_pose_from_channels(&s, ch, &truth);
        ia_pose_from_channels(&s, c0, &init);
    }
    ia_fk(&s, &truth, wt);
    for (i = 0; i < 2; i++) {
        obs[i].joint = (int16_t)(i + 1);
        CHECK(ia_camera_project(&cam, wt[i + 1].t, &obs[i].u, &obs[i].v, NULL));
    }
    p.prior_weight = 0;
    n = ia_pose_dofs(&s, NULL);
    CHECK_EQ_INT(n, 9);
    need_work(ia_fit_work_bytes(&s, 2));
    st = ia_fit_pose(&s, &cam, obs, 2, &init, &p, work, work_cap, &out, &rep);
    CHECK_EQ_INT(st, IA_OK);
    ia_fk(&s, &out, wf);
    for (i = 0; i < 3; i++) CHECK_NEAR(dist3(wf[i].t, wt[i].t), 0, 2e-3);
    {
        ia_fix ch[6];
        ia_pose_to_channels(&s, &out, NULL, ch);
        CHECK_NEAR(F(ch[0]), 40, 0.1);  /* Zrotation of A */
        CHECK_NEAR(F(ch[3]), -70, 0.1); /* Zrotation of B */
        ORACLE("arm_z0", F(ch[0]), 0.05);
        ORACLE("arm_z1", F(ch[3]), 0.05);
        printf("closed form, arm: %.4f %.4f deg (want 40, -70) in %d iterations\n", F(ch[0]),
               F(ch[3]), rep.iters);
    }
}

/* ---- arguments, capacity, iteration limit ---- */
static void test_errors(void)
{
    static ia_skeleton s;
    static ia_pose init, out;
    static char big[40000];
    ia_camera cam;
    ia_fit_obs obs[2];
    ia_fit_params p;
    ia_fit_report rep;
    size_t need;
    int i, len;

    CHECK(ia_camera_look_at(&cam, X(500), X(160), X(120), 320, 240, V(0, 0, 10), V(0, 0, 0)) ==
          IA_OK);
    CHECK(parse(bvh_arm, &s));
    {
        ia_fix c0[6] = {X(15), 0, 0, X(-45), 0, 0};
        ia_pose_from_channels(&s, c0, &init);
    }
    {
        static ia_pose tp;
        static ia_xform tw[INVANIM_MAX_JOINTS];
        ia_fix ch[6] = {X(40), 0, 0, X(-70), 0, 0};
        ia_pose_from_channels(&s, ch, &tp);
        ia_fk(&s, &tp, tw);
        obs[0].joint = 2;
        obs[1].joint = 1;
        for (i = 0; i < 2; i++) CHECK(ia_camera_project(&cam, tw[obs[i].joint].t, &obs[i].u, &obs[i].v, NULL));
    }
    need = ia_fit_work_bytes(&s, 2);
    need_work(need);
    CHECK_EQ_INT(ia_fit_pose(NULL, &cam, obs, 2, &init, NULL, work, need, &out, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_fit_pose(&s, NULL, obs, 2, &init, NULL, work, need, &out, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, NULL, 2, &init, NULL, work, need, &out, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 0, &init, NULL, work, need, &out, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, NULL, NULL, work, need, &out, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, NULL, NULL, need, &out, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, NULL, work, need, NULL, NULL), IA_ERR_ARG);
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, NULL, work, need - 1, &out, NULL),
                 IA_ERR_NOMEM);
    CHECK_EQ_INT(ia_fit_work_bytes(NULL, 2), 0);
    CHECK_EQ_INT(ia_fit_work_bytes(&s, 0), 0);
    obs[1].joint = 3;
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, NULL, work, need, &out, NULL), IA_ERR_ARG);
    obs[1].joint = -1;
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, NULL, work, need, &out, NULL), IA_ERR_ARG);
    obs[1].joint = 1;
    /* An observed node behind the camera at the init. */
    {
        ia_camera back;
        CHECK(ia_camera_look_at(&back, X(500), X(160), X(120), 320, 240, V(0.5, 0, 0.5),
                                V(0.5, 0, 10)) == IA_OK);
        CHECK_EQ_INT(ia_fit_pose(&s, &back, obs, 2, &init, NULL, work, need, &out, NULL),
                     IA_ERR_ARG);
    }
    /* One trial is not enough from this far: NOCONV, and out is no worse. */
    ia_fit_default_params(&p);
    p.max_iters = 1;
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, &p, work, need, &out, &rep), IA_ERR_NOCONV);
    CHECK_EQ_INT(rep.iters, 1);
    CHECK(!rep.converged);
    CHECK(rep.rms_px <= rep.rms_init_px);
    /* out may alias init. */
    {
        static ia_pose a, b;
        a = init;
        CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, NULL, work, need, &b, NULL), IA_OK);
        CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &a, NULL, work, need, &a, NULL), IA_OK);
        CHECK(memcmp(&a, &b, sizeof a) == 0);
    }
    /* More parameters than INVANIM_MAX_DOF: a 40-joint chain (123). */
    len = sprintf(big, "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition "
                       "Zposition Zrotation Xrotation Yrotation\n");
    for (i = 1; i < 40; i++)
        len += sprintf(big + len, "JOINT J%d\n{\nOFFSET 0.1 0 0\nCHANNELS 3 Zrotation Xrotation "
                                  "Yrotation\n", i);
    len += sprintf(big + len, "End Site\n{\nOFFSET 0.1 0 0\n}\n");
    for (i = 0; i < 40; i++) len += sprintf(big + len, "}\n");
    sprintf(big + len, "MOTION\nFrames: 0\nFrame Time: 0.1\n");
    CHECK(parse(big, &s));
    CHECK(ia_pose_dofs(&s, NULL) > INVANIM_MAX_DOF);
    {
        static ia_fix z[INVANIM_MAX_JOINTS * 6];
        ia_pose_from_channels(&s, z, &init);
    }
    CHECK_EQ_INT(ia_fit_pose(&s, &cam, obs, 2, &init, NULL, work, work_cap, &out, NULL),
                 IA_ERR_CAPACITY);
}

/* ---- real clips ---- */

static double all_search, all_default; /* per-clip means, summed */

#define NFRAMES 4
#define NVIEWS 2
#define RING 64 /* poses kept: the one 0.4 s back (48 frames at 120 fps) */
static ia_pose ring[RING];

static void fit_clip(const char *name, const char *path)
{
    static ia_skeleton s;
    static ia_pose truth, init, out;
    static ia_xform wt[INVANIM_MAX_JOINTS], wf[INVANIM_MAX_JOINTS];
    static ia_fit_obs obs[INVANIM_MAX_JOINTS];
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    static int frames_wanted[NFRAMES];
    char *text = ia_t_slurp(path, NULL);
    size_t at;
    int line, fi, frame, k, j, i, nfit = 0, drop[INVANIM_MAX_JOINTS];
    ia_bvh_error err;
    ia_bvh_reader rd;
    double height = 0, sum_init = 0, sum_from_truth = 0, sum_search = 0, sum_mean = 0, worst_mean = 0, worst_max = 0, sum_rms = 0;
    int worst_iters = 0, nnoconv = 0, nprev = 0;
    double sum_prev = 0, sum_prev_init = 0, sum_prev_rms = 0;
    int back = 12; /* frames in 0.4 s: 12 at 30 fps, 48 at 120 (set below) */
    char key[128];

    if (!text) { SKIP("%s absent", path); return; }
    if (ia_bvh_parse(text, strlen(text), &s, &at, &line, &err) != IA_OK) {
        CHECK_MSG(0, "%s:%d: %s", path, err.line, err.msg);
        free(text);
        return;
    }
    for (fi = 0; fi < NFRAMES; fi++) frames_wanted[fi] = (int)((s.nframes - 1) * (fi + 0.5) / NFRAMES);
    if (s.frame_ns > 0 && s.frame_ns < 20000000) back = 48;
    ia_bvh_reader_init(&rd, text, strlen(text), at, line);
    for (frame = 0, fi = 0; fi < NFRAMES; frame++) {
        ia_status st = ia_bvh_next_frame(&rd, &s, vals, &err);
        if (st) { CHECK_MSG(0, "%s: frame %d: %s", path, frame, err.msg); break; }
        if (frame == 0) {
            double lo = 1e30, hi = -1e30;
            ia_pose_from_channels(&s, vals, &truth);
            ia_fk(&s, &truth, wt);
            for (j = 0; j < s.njoints; j++) {
                lo = fmin(lo, F(wt[j].t.y));
                hi = fmax(hi, F(wt[j].t.y));
            }
            height = hi - lo;
        }
        ia_pose_from_channels(&s, vals, &ring[frame % RING]);
        if (frame != frames_wanted[fi]) continue;
        for (k = 0; k < NVIEWS; k++, nfit++) {
            ia_camera cam;
            ia_fit_report rep;
            ia_status fst;
            double az = 6.283185307179586 * (0.1 + 0.37 * (fi * NVIEWS + k)), sum = 0, mx = 0;
            ia_vec3 root, eye;
            int nobs = 0, ndrop = (int)(0.2 * s.njoints + 0.5), outside = 0;
            ia_pose_from_channels(&s, vals, &truth);
            ia_fk(&s, &truth, wt);
            {
                double cx = 0, cy = 0, cz = 0;
                for (j = 0; j < s.njoints; j++) {
                    cx += F(wt[j].t.x); cy += F(wt[j].t.y); cz += F(wt[j].t.z);
                }
                root = V(cx / s.njoints, cy / s.njoints, cz / s.njoints); /* the body's centroid */
            }
            eye = V(F(root.x) + 3.0 * height * sin(az), F(root.y) + 0.3 * height,
                    F(root.z) + 3.0 * height * cos(az));
            CHECK(ia_camera_look_at(&cam, X(800), X(320), X(240), 640, 480, eye, root) == IA_OK);
            /* Drop 20% of the nodes, chosen at random. */
            for (j = 0; j < s.njoints; j++) drop[j] = 0;
            for (i = 0; i < ndrop;) {
                j = (int)(rnd32() % (uint32_t)s.njoints);
                if (!drop[j]) { drop[j] = 1; i++; }
            }
            for (j = 0; j < s.njoints; j++) {
                ia_fix u, v;
                double du = gauss(), dv = gauss();
                /* A node outside the image (the Bandai files' floor-level
                 * joint_Root once the actor has walked off) cannot be
                 * clicked: it is not observed. */
                if (!ia_camera_project(&cam, wt[j].t, &u, &v, NULL) || F(u) < 0 || F(u) > 640 ||
                    F(v) < 0 || F(v) > 480) {
                    outside++;
                    continue;
                }
                if (drop[j]) continue;
                obs[nobs].joint = (int16_t)j;
                obs[nobs].u = X(F(u) + du);
                obs[nobs].v = X(F(v) + dv);
                nobs++;
            }
            CHECK_MSG(outside <= 1, "%s frame %d view %d: %d nodes outside the image", name, frame,
                      k, outside);
            /* Initial pose: every rotation 10-15 degrees off (random axis),
             * the root moved by 5% of the height. */
            init = truth;
            perturb_init(&init, &s, height);
            need_work(ia_fit_work_bytes(&s, nobs));
            fst = ia_fit_pose(&s, &cam, obs, nobs, &init, NULL, work, work_cap, &out, &rep);
            CHECK_MSG(fst == IA_OK || fst == IA_ERR_NOCONV, "%s: %s", name, ia_strerror(fst));
            if (fst != IA_OK) nnoconv++;
            ia_fk(&s, &out, wf);
            for (j = 0; j < s.njoints; j++) {
                double e = dist3(wf[j].t, wt[j].t) / height;
                sum += e;
                mx = fmax(mx, e);
            }
            sum /= s.njoints;
            sum_mean += sum;
            /* For scale: the same observations fitted from the true pose
             * itself (what the noise alone does, monocular depth mostly). */
            {
                static ia_pose o2;
                double e2 = 0;
                ia_fit_report r2;
                ia_status st2 = ia_fit_pose(&s, &cam, obs, nobs, &truth, NULL, work, work_cap, &o2, &r2);
                CHECK(st2 == IA_OK || st2 == IA_ERR_NOCONV);
                ia_fk(&s, &o2, wf);
                for (j = 0; j < s.njoints; j++) e2 += dist3(wf[j].t, wt[j].t) / height;
                sum_from_truth += e2 / s.njoints;
            }
            /* The same fit with the depth search (off by default). */
            {
                static ia_pose o3;
                ia_fit_params p0;
                double e3 = 0;
                ia_status st3;
                ia_fit_default_params(&p0);
                p0.depth_evals = 12;
                st3 = ia_fit_pose(&s, &cam, obs, nobs, &init, &p0, work, work_cap, &o3, NULL);
                CHECK(st3 == IA_OK || st3 == IA_ERR_NOCONV);
                ia_fk(&s, &o3, wf);
                for (j = 0; j < s.njoints; j++) e3 += dist3(wf[j].t, wt[j].t) / height;
                sum_search += e3 / s.njoints;
            }
            /* From the pose 0.4 s earlier, as `fit --init` with the previous
             * keyframe (keyframes every 12 frames at 30 fps): the same
             * observations. */
            if (frame >= back) {
                static ia_pose o5;
                static ia_xform wi5[INVANIM_MAX_JOINTS];
                ia_fit_report r5;
                double e5 = 0, e5i = 0;
                ia_status st5 = ia_fit_pose(&s, &cam, obs, nobs, &ring[(frame - back) % RING], NULL, work,
                                            work_cap, &o5, &r5);
                CHECK(st5 == IA_OK || st5 == IA_ERR_NOCONV);
                ia_fk(&s, &o5, wf);
                ia_fk(&s, &ring[(frame - back) % RING], wi5);
                for (j = 0; j < s.njoints; j++) {
                    e5 += dist3(wf[j].t, wt[j].t) / height;
                    e5i += dist3(wi5[j].t, wt[j].t) / height;
                }
                sum_prev += e5 / s.njoints;
                sum_prev_init += e5i / s.njoints;
                sum_prev_rms += F(r5.rms_px);
                nprev++;
            }
            /* Exact observations from the true pose: nothing to correct, so
             * the search (its noise taken from the residual) stays put. */
            if (k == 0 && fi == 0) {
                static ia_fit_obs ex[INVANIM_MAX_JOINTS];
                static ia_pose o4;
                ia_fit_report r4;
                double e4 = 0;
                int ne = 0;
                for (i = 0; i < nobs; i++) {
                    ex[ne].joint = obs[i].joint;
                    if (!ia_camera_project(&cam, wt[obs[i].joint].t, &ex[ne].u, &ex[ne].v, NULL)) continue;
                    ne++;
                }
                ia_fit_params p4;
                ia_fit_default_params(&p4);
                p4.depth_evals = 12;
                CHECK(ia_fit_pose(&s, &cam, ex, ne, &truth, &p4, work, work_cap, &o4, &r4) == IA_OK);
                ia_fk(&s, &o4, wf);
                for (j = 0; j < s.njoints; j++) e4 += dist3(wf[j].t, wt[j].t) / height;
                CHECK_MSG(e4 / s.njoints < 0.0005, "%s: exact observations from the truth: %.4f%% of height",
                          name, 100 * e4 / s.njoints);
                CHECK_MSG(fabs(F(r4.depth_shift)) < 1e-3, "%s: exact observations moved %.5f by the depth search",
                          name, F(r4.depth_shift));
            }
            sum_rms += F(rep.rms_px);
            worst_mean = fmax(worst_mean, sum);
            worst_max = fmax(worst_max, mx);
            worst_iters = rep.iters > worst_iters ? rep.iters : worst_iters;
            /* The target is on the mean over fits (below); a single fit far
             * past it means the solver went astray. */
            CHECK_MSG(sum <= 0.10, "%s frame %d view %d: mean 3-D error %.2f%% of height", name,
                      frame, k, 100 * sum);
            {
                double e0 = 0;
                static ia_xform wi[INVANIM_MAX_JOINTS];
                ia_fk(&s, &init, wi);
                for (j = 0; j < s.njoints; j++) e0 += dist3(wi[j].t, wt[j].t) / height;
                sum_init += e0 / s.njoints;
            }
        }
        fi++;
    }
    if (nfit) {
        printf("%s (%d nodes, %d dofs, height %.2f): %d fits; mean 3-D joint error %.3f%% of "
               "height (initial pose %.3f%%), worst fit %.3f%%, worst joint %.3f%%; mean rms "
               "%.3f px; <= %d iterations; %d hit the iteration limit; from the true pose "
               "(noise alone) %.3f%%; with the depth search %.3f%%\n",
               name, s.njoints, ia_pose_dofs(&s, NULL), height, nfit, 100 * sum_mean / nfit,
               100 * sum_init / nfit, 100 * worst_mean, 100 * worst_max, sum_rms / nfit,
               worst_iters, nnoconv, 100 * sum_from_truth / nfit, 100 * sum_search / nfit);
        all_default += sum_mean / nfit;
        all_search += sum_search / nfit;
        /* Regression bounds a working fitter meets with margin and a broken
         * one does not: the fit removes at least half of the initial pose's
         * error, and the mean stays within 5% of the height (measured
         * 2.3-4.1%).  The target, 2%, is NOT met: `make bench-fit`
         * reports it against these same fits. */
        CHECK_MSG(sum_mean <= 0.5 * sum_init, "%s: fit %.3f%% did not halve the initial %.3f%%", name,
                  100 * sum_mean / nfit, 100 * sum_init / nfit);
        CHECK_MSG(sum_mean / nfit <= 0.05, "%s: mean 3-D joint error %.3f%% of height > 5%%", name,
                  100 * sum_mean / nfit);
        /* a measurement against the target, not a check: "not met"
         * rather than a FAIL that reads as a failing test in a passing run */
        printf("%s: target (mean <= 2%% of height): %s\n", name, sum_mean / nfit <= 0.02 ? "met" : "not met");
        /* From the pose 0.4 s earlier the image is fitted as well (the mean
         * RMS near the 1-pixel noise, from inits 10-120 px away), but one
         * view leaves the 3-D pose to the priors, centred on the wrong pose:
         * measured when written 4.9-15% of height (that pose 7-35%). */
        if (nprev) {
            printf("%s: from the pose 0.4 s earlier (%d fits): mean 3-D joint error %.3f%% of height "
                   "(that pose %.3f%%), mean rms %.3f px\n",
                   name, nprev, 100 * sum_prev / nprev, 100 * sum_prev_init / nprev, sum_prev_rms / nprev);
            CHECK_MSG(sum_prev_rms / nprev <= 1.5, "%s: from the pose 0.4 s earlier, mean rms %.3f px", name,
                      sum_prev_rms / nprev);
        }
        snprintf(key, sizeof key, "%s_mean", name);
        ORACLE(key, sum_mean / nfit, 0.003);
    }
    free(text);
}

static void test_clips(void)
{
    const char *data = ia_t_data_dir();
    char path[700];
    static const char *const clips[][2] = {
        {"cmu_01_01", "mocap/cmu/01_01.bvh"},
        {"cmu_131_03", "mocap/cmu/131_03.bvh"},
        {"bandai_kick", "mocap/bandai/dataset-1/dataset-1_kick_normal_001.bvh"},
        {"bandai_walk", "mocap/bandai/dataset-1/dataset-1_walk_normal_001.bvh"},
    };
    size_t i;
    if (!data) { SKIP("../shared/data absent: real-clip fits"); return; }
    for (i = 0; i < sizeof clips / sizeof clips[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", data, clips[i][1]);
        fit_clip(clips[i][0], path);
    }
    /* From these randomly perturbed inits the depth search must lower the
     * mean error over the clips (measured when written: 2.52% against 2.95%
     * without; cmu_01_01 alone rises). */
    if (all_default > 0) {
        printf("all clips: mean 3-D joint error %.3f%% with the depth search, %.3f%% without\n",
               100 * all_search / 4, 100 * all_default / 4);
        CHECK_MSG(all_search < all_default, "depth search: %.3f%% not below %.3f%%", 100 * all_search / 4,
                  100 * all_default / 4);
    }
}

int main(void)
{
    TEST_BEGIN("test_fit");
    (void)FIXB;
    test_closed_forms();
    test_errors();
    test_clips();
    free(work);
    return TEST_END();
}
