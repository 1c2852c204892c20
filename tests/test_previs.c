/*
 * tests/test_previs.c - virtual cinematography in the core (section 21)
 * against closed forms, on a built-in figure: the body's landmarks found
 * by topology, the placement rule (the first frame's pelvis over X,Z,
 * turned about +Y), the facing and the camera's bearing, the sizes'
 * framing measured by an independent pinhole (double precision, from the
 * solved eye and target), the cut rules on arranged cameras, the script's
 * values and errors.  Built fixed and float (make test); the shell test
 * tests/previs_test.sh covers the real motions.
 */
#include "test.h"

#define PI 3.14159265358979323846

/* A figure standing at rest facing +Z (toes forward), 170 units tall. */
static const char figure[] =
    "HIERARCHY\n"
    "ROOT Hips\n{\n OFFSET 0 95 0\n CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
    " JOINT LeftUpLeg\n {\n  OFFSET 10 -5 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT LeftLeg\n  {\n   OFFSET 0 -43 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   JOINT LeftFoot\n   {\n    OFFSET 0 -42 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT LeftToe\n    {\n     OFFSET 0 -5 14\n     CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "     End Site\n     {\n      OFFSET 0 0 4\n     }\n    }\n   }\n  }\n }\n"
    " JOINT RightUpLeg\n {\n  OFFSET -10 -5 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT RightLeg\n  {\n   OFFSET 0 -43 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   JOINT RightFoot\n   {\n    OFFSET 0 -42 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT RightToe\n    {\n     OFFSET 0 -5 14\n     CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "     End Site\n     {\n      OFFSET 0 0 4\n     }\n    }\n   }\n  }\n }\n"
    " JOINT Spine\n {\n  OFFSET 0 15 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT Chest\n  {\n   OFFSET 0 20 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   JOINT Neck\n   {\n    OFFSET 0 15 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT Head\n    {\n     OFFSET 0 10 0\n     CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "     End Site\n     {\n      OFFSET 0 15 0\n     }\n    }\n   }\n"
    "   JOINT LeftArm\n   {\n    OFFSET 18 12 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT LeftForeArm\n    {\n     OFFSET 0 -28 0\n     CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "     JOINT LeftHand\n     {\n      OFFSET 0 -25 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "      End Site\n      {\n       OFFSET 0 -8 0\n      }\n     }\n    }\n   }\n"
    "   JOINT RightArm\n   {\n    OFFSET -18 12 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    JOINT RightForeArm\n    {\n     OFFSET 0 -28 0\n     CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "     JOINT RightHand\n     {\n      OFFSET 0 -25 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "      End Site\n      {\n       OFFSET 0 -8 0\n      }\n     }\n    }\n   }\n  }\n }\n}\n"
    "MOTION\nFrames: 1\nFrame Time: 0.0333333\n";

static ia_skeleton sk;
static ia_body_shape shape;
static ia_xform rest[INVANIM_MAX_JOINTS];

static int node(const char *name)
{
    int j;
    for (j = 0; j < sk.njoints; j++)
        if (!strcmp(sk.j[j].name, name)) return j;
    return -1;
}

static double D(ia_fix x) { return ia_fix_to_double(x); }

/* An independent pinhole from the eye and target (world up +Y). */
static int project(const ia_previs_cam *c, ia_vec3 p, double *u, double *v)
{
    double e[3] = {D(c->eye.x), D(c->eye.y), D(c->eye.z)}, t[3] = {D(c->target.x), D(c->target.y), D(c->target.z)};
    double fw[3], rt[3], dn[3], d[3], n, z;
    int i;
    for (i = 0; i < 3; i++) fw[i] = t[i] - e[i];
    n = sqrt(fw[0] * fw[0] + fw[1] * fw[1] + fw[2] * fw[2]);
    for (i = 0; i < 3; i++) fw[i] /= n;
    rt[0] = -fw[2]; rt[1] = 0; rt[2] = fw[0];
    n = sqrt(rt[0] * rt[0] + rt[2] * rt[2]);
    rt[0] /= n; rt[2] /= n;
    dn[0] = fw[1] * rt[2] - fw[2] * rt[1];
    dn[1] = fw[2] * rt[0] - fw[0] * rt[2];
    dn[2] = fw[0] * rt[1] - fw[1] * rt[0];
    d[0] = D(p.x) - e[0]; d[1] = D(p.y) - e[1]; d[2] = D(p.z) - e[2];
    z = d[0] * fw[0] + d[1] * fw[1] + d[2] * fw[2];
    if (z <= 0) return 0;
    *u = D(c->cam.cx) + D(c->cam.f) * (d[0] * rt[0] + d[1] * rt[1] + d[2] * rt[2]) / z;
    *v = D(c->cam.cy) + D(c->cam.f) * (d[0] * dn[0] + d[1] * dn[1] + d[2] * dn[2]) / z;
    return 1;
}

static void pose_with_yaw(double yaw_deg, ia_xform *world)
{
    ia_fix vals[INVANIM_MAX_DOF * 2];
    ia_pose p;
    memset(vals, 0, sizeof vals);
    vals[1] = IA_FIX(95);
    vals[3] = ia_fix_from_double(yaw_deg); /* the root's Yrotation */
    ia_pose_from_channels(&sk, vals, &p);
    ia_fk(&sk, &p, world);
}

static void test_body(void)
{
    ia_previs_body b;
    ia_xform w[INVANIM_MAX_JOINTS], place, moved;
    ia_vec3 f;
    CHECK_EQ_INT(ia_previs_body_init(&sk, &shape, rest, &b), IA_OK);
    CHECK_EQ_INT(b.pelvis, node("Hips"));
    CHECK_EQ_INT(b.chest, node("Chest"));
    CHECK_EQ_INT(b.neck, node("Neck"));
    CHECK_EQ_INT(b.head, node("Head_end"));
    CHECK(b.knee[0] == node("LeftLeg") || b.knee[0] == node("RightLeg"));
    CHECK(b.ankle[0] == node("LeftFoot") || b.ankle[0] == node("RightFoot"));
    CHECK(b.elbow[0] == node("LeftForeArm") || b.elbow[0] == node("RightForeArm"));
    CHECK(b.wrist[1] == node("LeftHand") || b.wrist[1] == node("RightHand"));
    /* standing: head top (the End Site at 95 + 15 + 20 + 15 + 10 + 15 = 170)
     * plus its radius, minus the toes' 90 - 43 - 42 - 5 = 0 */
    CHECK_NEAR(D(b.height) - D(b.head_radius), 170.0, 0.01);
    f = ia_previs_facing(&b, rest);
    CHECK_NEAR(D(f.x), 0.0, 1e-4);
    CHECK_NEAR(D(f.z), 1.0, 1e-4);
    /* turned by 90 about +Y: faces +X */
    pose_with_yaw(90, w);
    f = ia_previs_facing(&b, w);
    CHECK_NEAR(D(f.x), 1.0, 1e-3);
    CHECK_NEAR(D(f.z), 0.0, 1e-3);
    /* placement: the pelvis over (300, -200), the figure turned -90 (faces -X) */
    ia_previs_place(&b, rest, IA_FIX(300), IA_FIX(-200), IA_FIX(-90), &place);
    ia_xform_compose(&place, &rest[b.pelvis], &moved);
    CHECK_NEAR(D(moved.t.x), 300.0, 2e-3);
    CHECK_NEAR(D(moved.t.y), 95.0, 2e-3);
    CHECK_NEAR(D(moved.t.z), -200.0, 2e-3);
    {
        ia_xform toe;
        int j = node("LeftToe");
        /* rest toe (10, 0, 14) relative to the pelvis's (0, _, 0): turned by
         * -90 about +Y, x' = x cos + z sin = -14, z' = z cos - x sin = 10 */
        ia_xform_compose(&place, &rest[j], &toe);
        CHECK_NEAR(D(toe.t.x), 300.0 - 14.0, TOLS(0.01, 2e-3)); /* Q16.16 angle and Q2.30 rotation */
        CHECK_NEAR(D(toe.t.z), -200.0 + 10.0, TOLS(0.01, 2e-3));
        ia_xform_compose(&place, &rest[0], &moved);
        for (j = 0; j < sk.njoints; j++) ia_xform_compose(&place, &rest[j], &w[j]);
        f = ia_previs_facing(&b, w);
        CHECK_NEAR(D(f.x), -1.0, 1e-3);
    }
}

/* A shot of the still figure: the camera's bearing and the size's lines. */
static void test_framing(void)
{
    static ia_previs_script sc;
    static ia_previs_body b;
    static ia_previs_view views[20];
    static ia_previs_cam cams[20];
    static unsigned char work[IA_PREVIS_SOLVE_BYTES(20)];
    static const char *const sizes[4] = {"long", "medium", "close-up", "extreme-long"};
    ia_previs_error err;
    char text[256];
    int s, i, j, side;
    ia_previs_body_init(&sk, &shape, rest, &b);
    for (i = 0; i < 20; i++) { views[i].body = &b; views[i].world = rest; }
    for (s = 0; s < 4; s++)
        for (side = -120; side <= 120; side += 60) {
            double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9, u, v, bear, want;
            ia_previs_shot_report r;
            snprintf(text, sizeof text, "actor a x.bvh\nshot 0 1 %s a side %d\n", sizes[s], side);
            CHECK_EQ_INT(ia_previs_parse(text, strlen(text), &sc, &err), IA_OK);
            CHECK_EQ_INT(ia_previs_solve_shot(&sc, 0, views, 1, 20, IA_FIX(30), 320, 180, work, sizeof work, cams), IA_OK);
            /* the bearing from the subject (facing +Z) turned by side about +Y */
            bear = atan2(D(cams[10].eye.x) - D(rest[b.pelvis].t.x), D(cams[10].eye.z) - D(rest[b.pelvis].t.z));
            want = side * PI / 180;
            CHECK_MSG(fabs(remainder(bear - want, 2 * PI)) < 0.01, "%s side %d: bearing %.3f rad", sizes[s], side, bear);
            for (j = b.pelvis; j < sk.njoints; j++) {
                CHECK(project(&cams[10], rest[j].t, &u, &v));
                if (u < umin) umin = u;
                if (u > umax) umax = u;
                if (v < vmin) vmin = v;
                if (v > vmax) vmax = v;
            }
            ia_previs_report_init(&r);
            for (i = 0; i < 20; i++) {
                const ia_body_shape *sh[1] = {&shape};
                ia_previs_assess_frame(&sc, 0, &views[i], 1, sh, &cams[i], i, &r);
            }
            ia_previs_report_finish(&r);
            CHECK_EQ_INT(r.out_frames, 0);
            CHECK_EQ_INT(r.occ_frames, 0);
            { /* the rule by hand: a joint within 3% of the top or bottom
                 * edge with its parent and the next node on either side */
                static const char *const kinds[5][3] = {{"LeftLeg", "LeftUpLeg", "LeftFoot"},
                                                        {"LeftFoot", "LeftLeg", "LeftToe"},
                                                        {"LeftForeArm", "LeftArm", "LeftHand"},
                                                        {"LeftHand", "LeftForeArm", "LeftHand_end"},
                                                        {"Neck", "Chest", "Head"}};
                int want = IA_PREVIS_CUT_NONE, k, sd, e;
                for (k = 0; k < 5 && want < 0; k++)
                    for (sd = 0; sd < 2 && want < 0; sd++) {
                        char nm[3][32];
                        double vv[3], uu;
                        int q;
                        for (q = 0; q < 3; q++) {
                            snprintf(nm[q], sizeof nm[q], "%s", kinds[k][q]);
                            if (sd && !strncmp(nm[q], "Left", 4)) snprintf(nm[q], sizeof nm[q], "Right%s", kinds[k][q] + 4);
                            project(&cams[10], rest[node(nm[q])].t, &uu, &vv[q]);
                        }
                        for (e = 0; e < 2; e++) {
                            double edge = e ? 180 : 0;
                            if (fabs(vv[0] - edge) < 0.03 * 180 && (vv[1] < edge) != (vv[2] < edge)) want = k;
                        }
                    }
                CHECK_MSG(r.cut_kind == want, "%s side %d: cut at %s, by hand %s", sizes[s], side,
                          ia_previs_joint_kind_name(r.cut_kind), ia_previs_joint_kind_name(want));
            }
            if (s == 0) { /* long: every joint in; head top at 0.08, lowest at 0.88 */
                double top = 0;
                ia_vec3 ht = rest[b.head].t;
                ht.y = ia_fix_add(ht.y, b.head_radius);
                project(&cams[10], ht, &u, &top);
                CHECK_MSG(umin >= 0 && umax < 320 && vmin >= 0 && vmax < 180, "long side %d: %.1f..%.1f x %.1f..%.1f", side,
                          umin, umax, vmin, vmax);
                CHECK_NEAR(top / 180, 0.08, 0.01);
                CHECK_NEAR(vmax / 180, 0.88, 0.01);
                CHECK_NEAR(D(r.headroom), 0.08, 0.01);
            } else if (s == 1) { /* medium: pelvis at 1.02, head top at 0.07 */
                project(&cams[10], rest[b.pelvis].t, &u, &v);
                CHECK_NEAR(v / 180, 1.02, 0.01);
                CHECK_NEAR(D(r.headroom), 0.07, 0.01);
            } else if (s == 2) { /* close-up: 3/4 of the way from the pelvis to the neck at the bottom */
                ia_vec3 p = rest[b.pelvis].t;
                p.y = ia_fix_add(p.y, ia_fix_mul(IA_FIX(0.75), ia_fix_sub(rest[b.neck].t.y, p.y)));
                project(&cams[10], p, &u, &v);
                CHECK_NEAR(v / 180, 1.0, 0.01);
                project(&cams[10], rest[b.head].t, &u, &v);
                CHECK(v > 0 && v < 180);
            } else { /* extreme-long: 30% of the height */
                CHECK_NEAR(D(r.height), 0.30, 0.02);
            }
            /* centred horizontally (no motion, no lead room) */
            project(&cams[10], rest[b.pelvis].t, &u, &v);
            CHECK_NEAR(u, 160.0, 1.0);
        }
    CHECK_EQ_INT(ia_previs_solve_shot(&sc, 0, views, 1, 20, IA_FIX(30), 320, 180, work, IA_PREVIS_SOLVE_BYTES(20) - 1, cams),
                 IA_ERR_NOMEM);
    CHECK_EQ_INT(ia_previs_solve_shot(&sc, 1, views, 1, 20, IA_FIX(30), 320, 180, work, sizeof work, cams), IA_ERR_ARG);
}

/* Cuts between cameras placed by hand around two figures on the X axis. */
static void cam_at(ia_previs_cam *c, double ex, double ez, double tx, double tz)
{
    c->eye = ia_vec3_make(ia_fix_from_double(ex), IA_FIX(150), ia_fix_from_double(ez));
    c->target = ia_vec3_make(ia_fix_from_double(tx), IA_FIX(120), ia_fix_from_double(tz));
    ia_camera_look_at(&c->cam, IA_FIX(300), IA_FIX(160), IA_FIX(90), 320, 180, c->eye, c->target);
}

static void test_cuts(void)
{
    static ia_previs_script sc;
    static ia_previs_body b;
    static ia_xform wa[INVANIM_MAX_JOINTS], wb[INVANIM_MAX_JOINTS];
    ia_previs_view v[2];
    ia_previs_cam c0, c1;
    ia_previs_cut_report r;
    ia_previs_error err;
    ia_vec3 still[2] = {{0, 0, 0}, {0, 0, 0}}, walk[2];
    ia_xform place;
    const char *text = "actor a x.bvh\nactor b y.bvh at 200,0\nshot 0 1 medium a\nshot 1 2 medium b\n"
                       "shot 2 3 medium b\nshot 3 4 medium-close b\nshot 4 5 close-up b\n";
    int j;
    CHECK_EQ_INT(ia_previs_parse(text, strlen(text), &sc, &err), IA_OK);
    ia_previs_body_init(&sk, &shape, rest, &b);
    for (j = 0; j < sk.njoints; j++) wa[j] = rest[j];
    ia_previs_place(&b, rest, IA_FIX(200), 0, 0, &place);
    for (j = 0; j < sk.njoints; j++) ia_xform_compose(&place, &rest[j], &wb[j]);
    v[0].body = v[1].body = &b;
    v[0].world = wa;
    v[1].world = wb;
    /* a at x = 0, b at x = 200: the line is the X axis */
    cam_at(&c0, -100, -400, 0, 0);
    cam_at(&c1, 300, -400, 200, 0);
    ia_previs_assess_cut(&sc, 0, v, v, still, still, 2, &c0, &c1, 30, &r);
    CHECK_EQ_INT(r.crossed, 0);
    CHECK_EQ_INT(r.frame, 30);
    CHECK_EQ_INT(r.direction, 0);
    cam_at(&c1, 300, 400, 200, 0);
    ia_previs_assess_cut(&sc, 0, v, v, still, still, 2, &c0, &c1, 30, &r);
    CHECK_EQ_INT(r.crossed, 1);
    /* on the line (behind b): neutral, not a crossing */
    cam_at(&c1, 600, 30, 200, 0);
    ia_previs_assess_cut(&sc, 0, v, v, still, still, 2, &c0, &c1, 30, &r);
    CHECK_EQ_INT(r.crossed, 0);
    /* the same subject: 20 degrees round is a jump cut, 40 is not */
    cam_at(&c0, 200, -400, 200, 0);
    cam_at(&c1, 200 + 400 * sin(20 * PI / 180), -400 * cos(20 * PI / 180), 200, 0);
    ia_previs_assess_cut(&sc, 1, v, v, still, still, 2, &c0, &c1, 60, &r);
    CHECK_EQ_INT(r.jump, 1);
    CHECK_EQ_INT(r.crossed, 0);
    ia_previs_assess_cut(&sc, 2, v, v, still, still, 2, &c0, &c1, 60, &r); /* medium -> medium-close: one step */
    CHECK_EQ_INT(r.jump, 1);
    ia_previs_assess_cut(&sc, 3, v, v, still, still, 2, &c0, &c1, 60, &r); /* medium-close -> close-up */
    CHECK_EQ_INT(r.jump, 1);
    cam_at(&c1, 200 + 400 * sin(40 * PI / 180), -400 * cos(40 * PI / 180), 200, 0);
    ia_previs_assess_cut(&sc, 1, v, v, still, still, 2, &c0, &c1, 60, &r);
    CHECK_EQ_INT(r.jump, 0);
    /* screen direction: a walking along +X seen from -Z and from +Z */
    walk[0] = ia_vec3_make(IA_FIX(120), 0, 0);
    walk[1] = ia_vec3_make(0, 0, 0);
    cam_at(&c0, 0, -400, 0, 0);
    cam_at(&c1, 0, -400, 0, 0);
    ia_previs_assess_cut(&sc, 0, v, v, walk, walk, 2, &c0, &c1, 30, &r);
    CHECK_EQ_INT(r.direction, 1);
    cam_at(&c1, 0, 400, 0, 0);
    ia_previs_assess_cut(&sc, 0, v, v, walk, walk, 2, &c0, &c1, 30, &r);
    CHECK_EQ_INT(r.direction, 2);
    /* toward the camera: not across the view, not compared */
    cam_at(&c1, 400, 0, 0, 0);
    ia_previs_assess_cut(&sc, 0, v, v, walk, walk, 2, &c0, &c1, 30, &r);
    CHECK_EQ_INT(r.direction, 0);
}

static void test_script(void)
{
    static ia_previs_script sc;
    ia_previs_error err;
    const char *ok = "# a comment\n\nactor walker w.bvh at -1.5,2e1 facing 45 start 0.5\r\n"
                     "actor b b.bvh\nshot 0 2.5 extreme-close-up walker:Head angle overhead side -30 move dolly lens 135 over b\n"
                     "shot 2.5 4 medium b   # trailing comment\n";
    CHECK_EQ_INT(ia_previs_parse(ok, strlen(ok), &sc, &err), IA_OK);
    CHECK_EQ_INT(sc.nactors, 2);
    CHECK_EQ_INT(sc.nshots, 2);
    CHECK(!strcmp(sc.actor[0].name, "walker") && !strcmp(sc.actor[0].motion, "w.bvh"));
    CHECK_NEAR(D(sc.actor[0].x), -1.5, 1e-4);
    CHECK_NEAR(D(sc.actor[0].z), 20.0, 1e-4);
    CHECK_NEAR(D(sc.actor[0].facing), 45.0, 1e-4);
    CHECK_NEAR(D(sc.actor[0].start), 0.5, 1e-4);
    CHECK_EQ_INT(sc.actor[0].line, 3);
    CHECK_EQ_INT((int)sc.shot[0].size, (int)IA_SHOT_EXTREME_CLOSE_UP);
    CHECK(!strcmp(sc.shot[0].joint, "Head"));
    CHECK_EQ_INT((int)sc.shot[0].angle, (int)IA_ANGLE_OVERHEAD);
    CHECK_EQ_INT((int)sc.shot[0].move, (int)IA_MOVE_DOLLY);
    CHECK_NEAR(D(sc.shot[0].side), -30.0, 1e-4);
    CHECK_NEAR(D(sc.shot[0].lens), 135.0, 1e-4);
    CHECK_EQ_INT(sc.shot[0].over, 1);
    CHECK_EQ_INT(sc.shot[1].line, 6);
    CHECK_EQ_INT((int)sc.shot[1].move, (int)IA_MOVE_TRACK); /* the default */
    CHECK_EQ_INT(sc.shot[1].over, -1);
    CHECK_EQ_INT(ia_previs_resolve(&sc, 0, &sk, &err), IA_OK);
    CHECK_EQ_INT(sc.shot[0].joint_index, node("Head"));
    {
        const char *nojoint = "actor a a.bvh\nshot 0 1 long a\nshot 1 2 long a:Tail\n";
        CHECK_EQ_INT(ia_previs_parse(nojoint, strlen(nojoint), &sc, &err), IA_OK);
        CHECK_EQ_INT(ia_previs_resolve(&sc, 0, &sk, &err), IA_ERR_FORMAT);
        CHECK_EQ_INT(err.line, 3);
        CHECK(strstr(err.msg, "'Tail'") != NULL);
    }
    {
        char many[4096];
        size_t n = 0;
        int k;
        n += (size_t)snprintf(many + n, sizeof many - n, "actor a a.bvh\n");
        for (k = 0; k <= INVANIM_PREVIS_MAX_SHOTS; k++) n += (size_t)snprintf(many + n, sizeof many - n, "shot %d %d long a\n", k, k + 1);
        CHECK_EQ_INT(ia_previs_parse(many, n, &sc, &err), IA_ERR_CAPACITY);
        CHECK_EQ_INT(err.line, INVANIM_PREVIS_MAX_SHOTS + 2);
        CHECK_EQ_INT(sc.nshots, 0);
    }
    CHECK(!strcmp(ia_shot_size_name(IA_SHOT_MEDIUM_CLOSE), "medium-close"));
    CHECK(!strcmp(ia_previs_joint_kind_name(0), "knee") && !strcmp(ia_previs_joint_kind_name(-1), "none"));
}

int main(void)
{
    size_t motion_at;
    int motion_line;
    ia_bvh_error berr;
    ia_pose p;
    ia_fix vals[INVANIM_MAX_DOF * 2];
    TEST_BEGIN("test_previs");
    if (ia_bvh_parse(figure, sizeof figure - 1, &sk, &motion_at, &motion_line, &berr) != IA_OK) {
        fprintf(stderr, "figure: line %d: %s\n", berr.line, berr.msg);
        CHECK(0);
        return TEST_END();
    }
    memset(vals, 0, sizeof vals);
    vals[1] = IA_FIX(95);
    ia_pose_from_channels(&sk, vals, &p);
    ia_fk(&sk, &p, rest);
    ia_body_shape_default(&sk, &shape);
    test_body();
    test_framing();
    test_cuts();
    test_script();
    return TEST_END();
}
