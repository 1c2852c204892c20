/*
 * tests/test_fit_turns.c - heading restarts for the keyframe fit
 * (invanim.c section 24): ia_pose_pelvis, ia_pose_turn, ia_fit_pose_turns.
 *
 * Truths, in both builds:
 *  - ia_pose_pelvis: the first node with more than one child below a
 *    chain of single children (a hand-built tree; Bandai's Hips below its
 *    floor node joint_Root);
 *  - ia_pose_turn against the rotation written out in double: every
 *    node's world position p turned to c + Ry(a) (p - c) about the
 *    pivot's position c, every world orientation Ry(a) R, for several
 *    angles on real poses (a Bandai walk in ../shared/data; skipped when
 *    absent), the pivot itself unmoved, no channel but the root's changed;
 *  - ia_fit_pose_turns with turns = 1 is ia_fit_pose_prior bit for bit;
 *  - from the hips up (a Bandai walk's joints above the legs, 1-px noise,
 *    the camera in front and to the side), the initial pose the true one
 *    turned half a turn about the pelvis and every joint 10-15 degrees
 *    off: the plain fit's pelvis stays far from the truth's orientation
 *    (reported), the fit with 4 turns must end within 20 degrees of it on
 *    every frame, choose the half turn back, and fit the image better;
 *  - argument errors.
 */
#include "tests/test.h"

#include "tests/fit_perturb.h"

static double F(ia_fix x) { return ia_fix_to_double(x); }
static double U(ia_unit x) { return ia_unit_to_double(x); }
static ia_fix X(double d) { return ia_fix_from_double(d); }

/* the angle of R1^T R2, degrees */
static double rot_angle(const ia_rot3 *a, const ia_rot3 *b)
{
    double tr = 0;
    int i, k;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) tr += U(a->m[k][i]) * U(b->m[k][i]);
    tr = (tr - 1) / 2;
    if (tr > 1) tr = 1;
    if (tr < -1) tr = -1;
    return acos(tr) * 180 / 3.14159265358979323846;
}

static void test_pelvis_tree(void)
{
    static ia_skeleton s;
    static const char bvh[] =
        "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        " JOINT b\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
        "  JOINT c\n  {\n   OFFSET 1 0 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   End Site\n   {\n    OFFSET 1 0 0\n   }\n  }\n"
        "  JOINT d\n  {\n   OFFSET -1 0 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   End Site\n   {\n    OFFSET -1 0 0\n   }\n  }\n"
        " }\n}\nMOTION\nFrames: 0\nFrame Time: 0.033333\n";
    size_t at;
    int line;
    ia_bvh_error err;
    CHECK(ia_bvh_parse(bvh, strlen(bvh), &s, &at, &line, &err) == IA_OK);
    CHECK_EQ_INT(ia_pose_pelvis(&s), 1);
    CHECK_EQ_INT(ia_pose_pelvis(NULL), -1);
}

static void test_clip(const char *path)
{
    static ia_skeleton s;
    static ia_pose truth, turned, init, out, out2;
    static ia_xform wt[INVANIM_MAX_JOINTS], wr[INVANIM_MAX_JOINTS];
    static ia_fit_obs obs[INVANIM_MAX_JOINTS];
    static ia_fix vals[INVANIM_MAX_JOINTS * 6];
    static ia_fit_report each[4];
    char *text = ia_t_slurp(path, NULL);
    size_t at;
    int line, frame, j, pelvis, nfit = 0, chose_half = 0, better_rms = 0;
    ia_bvh_error err;
    ia_bvh_reader rd;
    double height = 0, worst_turn = 0, plain_mean = 0, turn_mean = 0, worst_pos = 0, worst_rot = 0;
    int only_root = 1;
    if (!text) { SKIP("%s absent", path); return; }
    CHECK(ia_bvh_parse(text, strlen(text), &s, &at, &line, &err) == IA_OK);
    pelvis = ia_pose_pelvis(&s);
    CHECK(pelvis > 0 && !strcmp(s.j[pelvis].name, "Hips"));
    ia_bvh_reader_init(&rd, text, strlen(text), at, line);
    for (frame = 0; ia_bvh_next_frame(&rd, &s, vals, &err) == IA_OK && frame <= 400; frame++) {
        int a;
        if (frame % 30) continue;
        ia_pose_from_channels(&s, vals, &truth);
        ia_fk(&s, &truth, wt);
        if (frame == 0) {
            double lo = 1e30, hi = -1e30;
            for (j = 0; j < s.njoints; j++) { lo = fmin(lo, F(wt[j].t.y)); hi = fmax(hi, F(wt[j].t.y)); }
            height = hi - lo;
        }
        /* the turn against the rotation in double */
        for (a = -3; a <= 4; a++) {
            double ang = a * 0.8, c = cos(ang), sn = sin(ang);
            double px = F(wt[pelvis].t.x), pz = F(wt[pelvis].t.z);
            ia_pose_turn(&s, &truth, pelvis, X(ang), &turned);
            ia_fk(&s, &turned, wr);
            for (j = 0; j < s.njoints; j++) {
                double dx = F(wt[j].t.x) - px, dz = F(wt[j].t.z) - pz;
                double ex = px + c * dx + sn * dz, ez = pz - sn * dx + c * dz, ey = F(wt[j].t.y);
                double d = sqrt((F(wr[j].t.x) - ex) * (F(wr[j].t.x) - ex) + (F(wr[j].t.y) - ey) * (F(wr[j].t.y) - ey) +
                                (F(wr[j].t.z) - ez) * (F(wr[j].t.z) - ez));
                int r, k;
                double m = 0;
                if (d > worst_pos) worst_pos = d;
                /* world orientation: Ry(a) R */
                for (r = 0; r < 3; r++)
                    for (k = 0; k < 3; k++) {
                        double w0 = U(wt[j].r.m[0][k]), w2 = U(wt[j].r.m[2][k]);
                        double want = r == 0 ? c * w0 + sn * w2 : r == 1 ? U(wt[j].r.m[1][k]) : -sn * w0 + c * w2;
                        double e = fabs(U(wr[j].r.m[r][k]) - want);
                        if (e > m) m = e;
                    }
                if (m > worst_rot) worst_rot = m;
                if (j > 0 && (memcmp(&turned.rot[j], &truth.rot[j], sizeof turned.rot[j]) ||
                              memcmp(&turned.pos[j], &truth.pos[j], sizeof turned.pos[j])))
                    only_root = 0;
            }
        }
        /* from the hips up, the start turned half a turn */
        {
            ia_camera cam;
            ia_fit_report r1, r2;
            ia_status s1, s2;
            int nobs = 0, chosen = -1;
            double az = 0.6 + 0.3 * (frame / 30 % 3), cx = F(wt[pelvis].t.x), cy = F(wt[pelvis].t.y),
                   cz = F(wt[pelvis].t.z);
            ia_vec3 eye = ia_vec3_make(X(cx + 3.0 * height * sin(az)), X(cy + 0.2 * height), X(cz + 3.0 * height * cos(az)));
            CHECK(ia_camera_look_at(&cam, X(800), X(320), X(240), 640, 480, eye,
                                    ia_vec3_make(X(cx), X(cy + 0.25 * height), X(cz))) == IA_OK);
            for (j = 0; j < s.njoints; j++) {
                ia_fix u, v;
                double du = gauss(), dv = gauss();
                const char *n = s.j[j].name;
                if (!strncmp(n, "LowerLeg", 8) || !strncmp(n, "Foot", 4) || !strncmp(n, "Toes", 4)) continue;
                if (j == 0 || !ia_camera_project(&cam, wt[j].t, &u, &v, NULL)) continue;
                obs[nobs].joint = (int16_t)j;
                obs[nobs].u = X(F(u) + du);
                obs[nobs].v = X(F(v) + dv);
                nobs++;
            }
            ia_pose_turn(&s, &truth, pelvis, X(3.14159265358979323846), &init);
            perturb_init(&init, &s, height);
            need_work(ia_fit_work_bytes(&s, nobs));
            s1 = ia_fit_pose_prior(&s, &cam, obs, nobs, &init, NULL, NULL, work, work_cap, &out, &r1);
            s2 = ia_fit_pose_turns(&s, &cam, obs, nobs, &init, NULL, NULL, 1, work, work_cap, &out2, &r2, &chosen, NULL);
            CHECK(s1 == s2 && chosen == 0 && !memcmp(&out, &out2, sizeof out) && !memcmp(&r1, &r2, sizeof r1));
            ia_fk(&s, &out, wr);
            plain_mean += rot_angle(&wt[pelvis].r, &wr[pelvis].r);
            s2 = ia_fit_pose_turns(&s, &cam, obs, nobs, &init, NULL, NULL, 4, work, work_cap, &out2, &r2, &chosen, each);
            CHECK_MSG(s2 == IA_OK || s2 == IA_ERR_NOCONV, "%s frame %d: %s", path, frame, ia_strerror(s2));
            CHECK(!memcmp(&each[0], &r1, sizeof r1)); /* the first start is the plain fit */
            CHECK(r2.rms_px <= each[0].rms_px && r2.rms_px <= each[1].rms_px && r2.rms_px <= each[2].rms_px &&
                  r2.rms_px <= each[3].rms_px);
            ia_fk(&s, &out2, wr);
            {
                double t = rot_angle(&wt[pelvis].r, &wr[pelvis].r);
                turn_mean += t;
                if (t > worst_turn) worst_turn = t;
                if (getenv("IA_VERBOSE"))
                    printf("  frame %d: plain rms %.3f px, turns rms %.3f %.3f %.3f %.3f px, kept %d, pelvis %.1f deg\n",
                           frame, F(r1.rms_px), F(each[0].rms_px), F(each[1].rms_px), F(each[2].rms_px),
                           F(each[3].rms_px), chosen, t);
            }
            chose_half += chosen == 2;
            better_rms += r2.rms_px < r1.rms_px;
            nfit++;
        }
    }
    free(text);
    CHECK(only_root);
    CHECK_MSG(worst_pos < TOLS(0.05, 1e-3), "ia_pose_turn: a node %.4f units from the rotation's", worst_pos);
    CHECK_MSG(worst_rot < TOLS(2e-3, 1e-5), "ia_pose_turn: an orientation entry off by %.5f", worst_rot);
    CHECK(nfit >= 8);
    CHECK_MSG(worst_turn < 20, "fit --turns 4: the pelvis %.1f degrees off at worst", worst_turn);
    CHECK_EQ_INT(chose_half, nfit);
    CHECK_EQ_INT(better_rms, nfit);
    printf("fit turns: %d fits from the hips up, start turned half a turn: pelvis off by %.1f degrees (plain fit), "
           "%.1f (4 turns; worst %.1f); the half turn back kept %d of %d; turned by within %.2g units, %.2g in "
           "orientation\n",
           nfit, plain_mean / nfit, turn_mean / nfit, worst_turn, chose_half, nfit, worst_pos, worst_rot);
    ORACLE("turns_pelvis_mean", turn_mean / nfit, 3.0);
}

static void test_args(void)
{
    static ia_skeleton s;
    static ia_pose p, o;
    ia_camera cam;
    ia_fit_obs ob = {0, 0, 0};
    unsigned char w[16];
    memset(&s, 0, sizeof s);
    memset(&p, 0, sizeof p);
    CHECK(ia_fit_pose_turns(NULL, &cam, &ob, 1, &p, NULL, NULL, 4, w, sizeof w, &o, NULL, NULL, NULL) == IA_ERR_ARG);
    CHECK(ia_fit_pose_turns(&s, &cam, &ob, 1, &p, NULL, NULL, 0, w, sizeof w, &o, NULL, NULL, NULL) == IA_ERR_ARG);
    CHECK(ia_fit_pose_turns(&s, &cam, &ob, 1, &p, NULL, NULL, 361, w, sizeof w, &o, NULL, NULL, NULL) == IA_ERR_ARG);
    CHECK(ia_fit_pose_turns(&s, &cam, &ob, 1, &p, NULL, NULL, 4, w, sizeof w, &p, NULL, NULL, NULL) == IA_ERR_ARG);
}

int main(void)
{
    const char *data = ia_t_data_dir();
    TEST_BEGIN("fit_turns");
    test_pelvis_tree();
    test_args();
    if (!data) SKIP("../shared/data absent");
    else {
        char path[700];
        snprintf(path, sizeof path, "%s/mocap/bandai/dataset-2-styles/dataset-2_walk_feminine_001.bvh", data);
        test_clip(path);
    }
    return TEST_END();
}
