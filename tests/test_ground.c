/*
 * tests/test_ground.c - feet on the ground (section 23): contacts against
 * their definition, the planting corrections against means and linear
 * interpolation computed here, the leg IK reaching the FK of another pose
 * (a target known to be reachable), its arguments; fixed against float.
 */
#include "test.h"

static const char leg_bvh[] =
    "HIERARCHY\n"
    "ROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    " JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 0 5 0\n   }\n }\n"
    " JOINT UpLeg\n {\n  OFFSET 3 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT Knee\n  {\n   OFFSET 0 -20 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   JOINT Ankle\n   {\n    OFFSET 0 -21 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT Toe\n    {\n     OFFSET 0 -2 6\n     CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "     End Site\n     {\n      OFFSET 0 0 1\n     }\n    }\n   }\n  }\n }\n}\n"
    "MOTION\nFrames: 0\nFrame Time: 0.033333\n";

#define N 48

static void test_contacts(void)
{
    ia_vec3 p[N];
    uint8_t c[N];
    int t, want[N], count = 0;
    /* 0-11 low and still; 12-19 lifted; 20-21 low and still (too short);
     * 22-29 low but sliding fast; 30-47 low and still elsewhere */
    for (t = 0; t < N; t++) {
        double x = t < 12 ? 1.0 : t < 22 ? 1.0 + 0.5 * (t - 11) : t < 30 ? 6.0 + 2.0 * (t - 21) : 30.0;
        double y = (t >= 12 && t < 20) ? 5.0 : 0.25;
        p[t] = ia_vec3_make(ia_fix_from_double(x + 0.01 * (t % 3)), ia_fix_from_double(y), ia_fix_from_double(-2.0));
        want[t] = t < 11 || (t >= 31);
    }
    /* hmax 1 above floor 0, vmax 0.2 per frame, runs of 3 frames at least */
    ia_ground_contacts(p, N, 0, IA_FIX(1.0), IA_FIX(0.2), 3, c);
    for (t = 0; t < N; t++) {
        CHECK_MSG(c[t] == want[t], "contact frame %d: %d, want %d", t, c[t], want[t]);
        count += c[t];
    }
    CHECK_EQ_INT(ia_ground_contacts(p, N, 0, IA_FIX(1.0), IA_FIX(0.2), 3, c), count);
    CHECK_EQ_INT(ia_ground_contacts(p, N, 0, IA_FIX(0.1), IA_FIX(0.2), 3, c), 0); /* all above 0.1 */
    {
        /* the offsets: in each run the mean horizontal position at the floor,
         * linear between the runs, held outside them */
        ia_vec3 off[N];
        double m0x = 0, m1x = 0, m0z = 0, m1z = 0, fl = 0.125;
        int n0 = 0, n1 = 0;
        ia_ground_contacts(p, N, 0, IA_FIX(1.0), IA_FIX(0.2), 3, c);
        ia_ground_offsets(p, N, c, ia_fix_from_double(fl), off);
        for (t = 0; t < N; t++)
            if (c[t] && t < 20) { m0x += ia_fix_to_double(p[t].x); m0z += ia_fix_to_double(p[t].z); n0++; }
            else if (c[t]) { m1x += ia_fix_to_double(p[t].x); m1z += ia_fix_to_double(p[t].z); n1++; }
        m0x /= n0; m0z /= n0; m1x /= n1; m1z /= n1;
        for (t = 0; t < N; t++) {
            double tx, ty, tz;
            if (c[t]) {
                tx = (t < 20 ? m0x : m1x) - ia_fix_to_double(p[t].x);
                ty = fl - ia_fix_to_double(p[t].y);
                tz = (t < 20 ? m0z : m1z) - ia_fix_to_double(p[t].z);
            } else if (t >= 11 && t < 31) { /* between run 0..10 and run 31..47 */
                double f = (t - 11 + 1) / (double)(31 - 11 + 1);
                double ax = m0x - ia_fix_to_double(p[10].x), bx = m1x - ia_fix_to_double(p[31].x);
                double ay = fl - ia_fix_to_double(p[10].y), by = fl - ia_fix_to_double(p[31].y);
                tx = ax + (bx - ax) * f;
                ty = ay + (by - ay) * f;
                tz = (m0z - ia_fix_to_double(p[10].z)) + ((m1z - ia_fix_to_double(p[31].z)) - (m0z - ia_fix_to_double(p[10].z))) * f;
            } else {
                tx = ty = tz = 1e9; /* not reached: every frame is in a run or between */
            }
            CHECK_NEAR(ia_fix_to_double(off[t].x), tx, TOLS(2e-3, 1e-4));
            CHECK_NEAR(ia_fix_to_double(off[t].y), ty, TOLS(2e-3, 1e-4));
            CHECK_NEAR(ia_fix_to_double(off[t].z), tz, TOLS(2e-3, 1e-4));
        }
        ORACLE("off20x", ia_fix_to_double(off[20].x), 2e-3);
        /* held before the first run */
        for (t = 0; t < N; t++) c[t] = t >= 5 && t < 9;
        ia_ground_offsets(p, N, c, 0, off);
        CHECK(off[0].x == off[5].x && off[0].y == off[5].y && off[4].z == off[5].z);
        CHECK(off[47].x == off[8].x && off[20].y == off[8].y);
        /* no contact: no correction */
        memset(c, 0, sizeof c);
        ia_ground_offsets(p, N, c, 0, off);
        for (t = 0; t < N; t++) CHECK(off[t].x == 0 && off[t].y == 0 && off[t].z == 0);
    }
}

static void test_ik(void)
{
    static ia_skeleton s;
    static ia_pose a, b, c0;
    static ia_xform wa[INVANIM_MAX_JOINTS], wb[INVANIM_MAX_JOINTS];
    size_t at;
    int line, trial, j, eff[2], top = -1, worst = 0;
    ia_bvh_error err;
    double maxres = 0;
    CHECK(ia_bvh_parse(leg_bvh, strlen(leg_bvh), &s, &at, &line, &err) == IA_OK);
    for (j = 0; j < s.njoints; j++) {
        if (!strcmp(s.j[j].name, "UpLeg")) top = j;
        if (!strcmp(s.j[j].name, "Ankle")) eff[0] = j;
        if (!strcmp(s.j[j].name, "Toe")) eff[1] = j;
    }
    for (trial = 0; trial < 12; trial++) {
        ia_fix v[32];
        ia_vec3 tg[2];
        double res = 0, ph = 0.7 * trial;
        int c;
        /* two poses of the leg: b's ankle and toe are a's targets, so reachable */
        for (c = 0; c < s.nchannels; c++) v[c] = 0;
        v[3] = ia_fix_from_double(5 * sin(ph)); /* the hips' yaw and tilt */
        v[4] = ia_fix_from_double(4 * cos(ph));
        for (c = 9; c < s.nchannels; c++) v[c] = ia_fix_from_double(12 * sin(ph + c));
        v[12] = ia_fix_from_double(-10 - 8 * fabs(sin(ph))); /* the knee bent, as knees are */
        ia_pose_from_channels(&s, v, &a);
        for (c = 9; c < s.nchannels; c++) v[c] = ia_fix_from_double(ia_fix_to_double(v[c]) + 9 * cos(2 * ph + c));
        v[12] = ia_fix_from_double(-25 - 10 * fabs(cos(ph)));
        ia_pose_from_channels(&s, v, &b);
        ia_fk(&s, &b, wb);
        tg[0] = wb[eff[0]].t;
        tg[1] = wb[eff[1]].t;
        c0 = a;
        /* lightly damped and solved to convergence (recover --ground damps
         * more and stops sooner: a compromise the bench chose) */
        CHECK_EQ_INT(ia_ground_ik(&s, &a, top, eff, tg, 2, IA_FIX(41.0), IA_FIX(0.05), 30), IA_OK);
        ia_fk(&s, &a, wa);
        for (c = 0; c < 2; c++) {
            ia_vec3 d = ia_vec3_sub(wa[eff[c]].t, tg[c]);
            res = fmax(res, ia_fix_to_double(ia_vec3_norm(d)));
        }
        if (res > maxres) { maxres = res; worst = trial; }
        /* the joints outside the chain and every translation left */
        for (j = 0; j < s.njoints; j++) {
            int inchain = j == top || j == eff[0] || s.j[eff[0]].parent == j;
            if (!inchain) CHECK(!memcmp(&a.rot[j], &c0.rot[j], sizeof a.rot[j]));
            CHECK(!memcmp(&a.pos[j], &c0.pos[j], sizeof a.pos[j]));
        }
    }
    CHECK_MSG(maxres < TOLS(0.02, 0.005), "IK residual %.4f (trial %d), leg 41 units", maxres, worst);
    ORACLE("ik_maxres", maxres, 0.02);
    { /* arguments */
        ia_vec3 tg[2] = {{0, 0, 0}, {0, 0, 0}};
        int bad[2];
        bad[0] = eff[0];
        bad[1] = 1; /* Spine: not below UpLeg */
        CHECK_EQ_INT(ia_ground_ik(&s, &a, top, bad, tg, 2, IA_FIX_ONE, IA_FIX(0.2), 4), IA_ERR_ARG);
        CHECK_EQ_INT(ia_ground_ik(&s, &a, top, eff, tg, 2, 0, IA_FIX(0.2), 4), IA_ERR_ARG);
        CHECK_EQ_INT(ia_ground_ik(&s, &a, top, eff, tg, IA_GROUND_MAX_EFF + 1, IA_FIX_ONE, IA_FIX(0.2), 4), IA_ERR_ARG);
        CHECK_EQ_INT(ia_ground_ik(&s, &a, top, eff, tg, 2, IA_FIX_ONE, IA_FIX(0.2), 0), IA_OK);
        { /* an effector at top itself: nothing above top moves */
            static ia_pose q;
            int e2[2];
            e2[0] = top;
            e2[1] = eff[1];
            q = a;
            tg[0] = ia_vec3_make(0, 0, 0);
            tg[1] = ia_vec3_make(0, -30 * IA_FIX_ONE, 0);
            CHECK_EQ_INT(ia_ground_ik(&s, &q, top, e2, tg, 2, IA_FIX(41.0), IA_FIX(0.2), 4), IA_OK);
            CHECK(!memcmp(&q.rot[0], &a.rot[0], sizeof q.rot[0]));
        }
    }
}

int main(void)
{
    TEST_BEGIN("test_ground");
    test_contacts();
    test_ik();
    return TEST_END();
}
