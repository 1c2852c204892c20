/*
 * tests/test_eigen.c - the eigenplane's parts: pose vectors (invariant to
 * where the actor stands and faces), the KL expansion against closed forms
 * (data built on known axes with known variances) and against a double
 * computation of the same covariance, projection, arc-length resampling,
 * normalisation and DTW against an independent double implementation.
 */
#include "test.h"

static ia_fix data[4000 * 12];
static unsigned char work[IA_KL_WORK_BYTES(INVANIM_KL_MAX_DIM)];
static unsigned rs = 7;
static double urand(void) { rs = rs * 1103515245u + 12345u; return ((rs >> 8) & 0xFFFF) / 65536.0; }
static double nrand(void) { double u = urand() + 1e-9, v = urand(); return sqrt(-2 * log(u)) * cos(6.283185307179586 * v); }

static void test_kl(void)
{
    enum { N = 4000, D = 12 };
    static ia_kl kl;
    double u[3][D], sd[3] = {1.5, 0.6, 0.05}, mean[D];
    double cov[D][D], m[D];
    int i, j, r, a;
    /* three orthonormal axes by Gram-Schmidt on fixed vectors */
    for (a = 0; a < 3; a++) {
        double nn = 0;
        for (i = 0; i < D; i++) u[a][i] = sin(1.3 * (a + 1) * (i + 1)) + (i == a ? 2 : 0);
        for (j = 0; j < a; j++) {
            double d = 0;
            for (i = 0; i < D; i++) d += u[a][i] * u[j][i];
            for (i = 0; i < D; i++) u[a][i] -= d * u[j][i];
        }
        for (i = 0; i < D; i++) nn += u[a][i] * u[a][i];
        for (i = 0; i < D; i++) u[a][i] /= sqrt(nn);
    }
    for (i = 0; i < D; i++) mean[i] = 0.3 * cos(i);
    for (r = 0; r < N; r++) {
        double c[3];
        for (a = 0; a < 3; a++) c[a] = sd[a] * nrand();
        for (i = 0; i < D; i++) {
            double v = mean[i];
            for (a = 0; a < 3; a++) v += c[a] * u[a][i];
            data[r * D + i] = ia_fix_from_double(v);
        }
    }
    /* the sample covariance in double, from the same (rounded) numbers */
    for (i = 0; i < D; i++) {
        m[i] = 0;
        for (r = 0; r < N; r++) m[i] += ia_fix_to_double(data[r * D + i]);
        m[i] /= N;
    }
    for (i = 0; i < D; i++)
        for (j = 0; j < D; j++) {
            double c = 0;
            for (r = 0; r < N; r++)
                c += (ia_fix_to_double(data[r * D + i]) - m[i]) * (ia_fix_to_double(data[r * D + j]) - m[j]);
            cov[i][j] = c / N;
        }
    CHECK(ia_kl_train(data, N, D, 3, &kl, work, sizeof work) == IA_OK);
    for (i = 0; i < D; i++) CHECK_NEAR(ia_fix_to_double(kl.mean[i]), m[i], 2e-5);
    for (a = 0; a < 3; a++) {
        double d = 0, rq = 0, v[D];
        for (i = 0; i < D; i++) d += ia_fix_to_double(kl.axis[a][i]) * u[a][i];
        /* the axis is the true one (sampling moves it by about sd_other/sd/sqrt(N)) */
        CHECK_MSG(fabs(fabs(d) - 1) < (a < 2 ? 2e-3 : 2e-2), "axis %d |dot| = %.6f", a, fabs(d));
        /* its variance is the Rayleigh quotient of the double covariance */
        for (i = 0; i < D; i++) v[i] = ia_fix_to_double(kl.axis[a][i]);
        for (i = 0; i < D; i++)
            for (j = 0; j < D; j++) rq += v[i] * cov[i][j] * v[j];
        CHECK_NEAR(ia_fix_to_double(kl.var[a]), rq, TOLS(2e-4 + 1e-4 * rq, 1e-5 + 1e-5 * rq));
        CHECK_NEAR(sqrt(ia_fix_to_double(kl.var[a])), sd[a], 0.05 * sd[a]);
        ORACLE("kl.var", ia_fix_to_double(kl.var[a]), 2e-4 + 1e-4 * rq);
    }
    {
        double tv = 0;
        for (i = 0; i < D; i++) tv += cov[i][i];
        CHECK_NEAR(ia_fix_to_double(kl.total_var), tv, 1e-3);
        /* three axes explain all of it but the rounding */
        CHECK(ia_fix_to_double(kl.var[0] + kl.var[1] + kl.var[2]) > 0.999 * tv - 1e-4);
    }
    /* projection: y = axis . (x - mean) */
    for (r = 0; r < 50; r++) {
        ia_fix y[3];
        ia_kl_project(&kl, data + r * D, 3, y);
        for (a = 0; a < 3; a++) {
            double want = 0;
            for (i = 0; i < D; i++)
                want += ia_fix_to_double(kl.axis[a][i]) * (ia_fix_to_double(data[r * D + i]) - ia_fix_to_double(kl.mean[i]));
            CHECK_NEAR(ia_fix_to_double(y[a]), want, 3e-5);
        }
    }
    CHECK(ia_kl_train(data, 1, D, 3, &kl, work, sizeof work) == IA_ERR_ARG);
    CHECK(ia_kl_train(data, N, D, D + 1, &kl, work, sizeof work) == IA_ERR_ARG);
    CHECK(ia_kl_train(data, N, D, 3, &kl, work, 100) == IA_ERR_NOMEM);
}

/* A skeleton like Bandai's: a scene root with one child (the pelvis), legs and a spine. */
static const char bvh[] =
    "HIERARCHY\nROOT scene\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "JOINT hips\n{\nOFFSET 0 90 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "JOINT spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 40 0\n}\n}\n"
    "JOINT leg_l\n{\nOFFSET 10 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "JOINT foot_l\n{\nOFFSET 0 -80 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 0 10\n}\n}\n}\n"
    "JOINT leg_r\n{\nOFFSET -10 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "JOINT foot_r\n{\nOFFSET 0 -80 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 0 10\n}\n}\n}\n"
    "}\n}\nMOTION\nFrames: 0\nFrame Time: 0.033333\n";

/* A random pose of s (the hips tilted up to 30 degrees, the rest up to
 * 75), and the same pose turned by psi about +Y and moved on the ground. */
static void random_pose(const ia_skeleton *s, ia_pose *p)
{
    ia_fix deg[3];
    int i, j;
    for (j = 0; j < s->njoints; j++) {
        p->pos[j] = s->j[j].offset;
        for (i = 0; i < 3; i++) deg[i] = ia_fix_from_double((urand() - 0.5) * (j == 1 ? 60 : 150));
        ia_rot3_from_euler(&p->rot[j], IA_EULER_ZXY, deg);
    }
    ia_rot3_identity(&p->rot[0]);
}

static void turned_pose(const ia_pose *p, double psi, double dx, double dz, ia_pose *q, ia_rot3 *h)
{
    ia_fix deg[3];
    ia_rot3 t;
    *q = *p;
    deg[0] = 0; deg[1] = 0; deg[2] = ia_fix_from_double(psi * 57.29577951308232);
    ia_rot3_from_euler(h, IA_EULER_ZXY, deg);
    ia_rot3_mul(h, &q->rot[1], &t);
    q->rot[1] = t;
    q->pos[1].x += ia_fix_from_double(dx);
    q->pos[1].z += ia_fix_from_double(dz);
}

static void test_posevec(void)
{
    static ia_skeleton s;
    static ia_pose p, q;
    ia_posevec_layout l, l2;
    size_t at;
    int line, i, j, trial;
    ia_bvh_error err;
    ia_fix v[64], w[64];
    CHECK(ia_bvh_parse(bvh, sizeof bvh - 1, &s, &at, &line, &err) == IA_OK);
    CHECK(ia_posevec_layout_default(&s, 96, &l) == IA_OK);
    CHECK_EQ_INT(l.pelvis, 1);                 /* hips: the first node with two children */
    CHECK_EQ_INT(l.njoints, 6);                /* hips, spine, legs and feet */
    CHECK_EQ_INT(l.dim, 18);
    CHECK(ia_posevec_layout_default(&s, 12, &l2) == IA_OK);
    /* room for 4: the feet (the deepest of the joints nearest the ends) go first */
    CHECK_EQ_INT(l2.njoints, 4);
    CHECK(l2.joint[0] == 1 && l2.joint[1] == 2 && l2.joint[2] == 4 && l2.joint[3] == 7);
    for (trial = 0; trial < 50; trial++) {
        double psi = (urand() - 0.5) * 6.2, dx = (urand() - 0.5) * 500, dz = (urand() - 0.5) * 500;
        ia_rot3 h;
        random_pose(&s, &p);
        ia_posevec(&s, &l, &p, v);
        /* the same pose turned about +Y by psi and moved on the ground */
        turned_pose(&p, psi, dx, dz, &q, &h);
        ia_posevec(&s, &l, &q, w);
        for (i = 0; i < l.dim; i++) CHECK_NEAR(ia_fix_to_double(w[i]), ia_fix_to_double(v[i]), 2e-3);
        /* the heading may sit on the scene root instead: the same vector */
        q = p;
        q.rot[0] = h;
        ia_posevec(&s, &l, &q, w);
        for (i = 0; i < l.dim; i++) CHECK_NEAR(ia_fix_to_double(w[i]), ia_fix_to_double(v[i]), 2e-3);
        /* joints below the pelvis: their own rotation vectors */
        for (j = 1; j < l.njoints; j++) {
            ia_vec3 rv = ia_rot3_to_rotvec(&p.rot[l.joint[j]]);
            CHECK(v[3 * j] == rv.x && v[3 * j + 1] == rv.y && v[3 * j + 2] == rv.z);
        }
        /* and the pelvis with no heading: its tilt only (no rotation about +Y left
         * when the pose is a pure tilt about X) */
    }
}

/* ---- the position encoding: closed forms on the small skeleton ---- */
static void test_positions(void)
{
    static ia_skeleton s;
    static ia_pose p, q;
    static ia_xform world[INVANIM_MAX_JOINTS];
    ia_posevec_layout l;
    ia_rot3 rot[INVANIM_MAX_JOINTS];
    size_t at;
    int line, i, j, trial;
    ia_bvh_error err;
    ia_fix v[64], w[64], psi0, size;
    static const double want[5][3] = {{0, 10, 0}, {10, 0, 0}, {10, -80, 0}, {-10, 0, 0}, {-10, -80, 0}};
    CHECK(ia_bvh_parse(bvh, sizeof bvh - 1, &s, &at, &line, &err) == IA_OK);
    CHECK(ia_posevec_layout_default(&s, 96, &l) == IA_OK);
    for (j = 0; j < s.njoints; j++) { p.pos[j] = s.j[j].offset; ia_rot3_identity(&p.rot[j]); }
    ia_fk(&s, &p, world);
    /* at rest: the longest path between two ends of the hips' subtree is
     * foot to foot, 10 + 80 + 10 twice; each joint's offset from the hips
     * over it */
    size = ia_posevec_size(&s, &l, world);
    CHECK_NEAR(ia_fix_to_double(size), 200, 1e-3);
    ia_posevec_rotations(&s, &l, &p, rot, &psi0);
    ia_posevec_positions(&l, world, psi0, size, v);
    for (j = 0; j < 5; j++)
        for (i = 0; i < 3; i++) CHECK_NEAR(ia_fix_to_double(v[3 * j + i]), want[j][i] / 200, 2e-5);
    /* a placement root far from the body (its OFFSET carrying the start, as
     * the Bandai Namco files have it) changes neither */
    p.pos[1].z = ia_fix_from_double(450);
    ia_fk(&s, &p, world);
    CHECK_NEAR(ia_fix_to_double(ia_posevec_size(&s, &l, world)), 200, 1e-3);
    for (trial = 0; trial < 50; trial++) {
        double psi = (urand() - 0.5) * 6.2, dx = (urand() - 0.5) * 500, dz = (urand() - 0.5) * 500;
        ia_rot3 h;
        ia_fix hp, hq;
        random_pose(&s, &p);
        ia_fk(&s, &p, world);
        ia_posevec_rotations(&s, &l, &p, rot, &hp);
        size = ia_posevec_size(&s, &l, world);
        CHECK_NEAR(ia_fix_to_double(size), 200, 2e-3); /* bone lengths do not bend */
        ia_posevec_positions(&l, world, hp, size, v);
        /* the same pose turned about +Y and moved on the ground: the same
         * vector (the heading and the place are removed) */
        turned_pose(&p, psi, dx, dz, &q, &h);
        ia_fk(&s, &q, world);
        ia_posevec_rotations(&s, &l, &q, rot, &hq);
        ia_posevec_positions(&l, world, hq, ia_posevec_size(&s, &l, world), w);
        for (i = 0; i < 15; i++) CHECK_NEAR(ia_fix_to_double(w[i]), ia_fix_to_double(v[i]), 3e-4);
        ORACLE("pos.foot_l.y", ia_fix_to_double(v[7]), 1e-4);
    }
}

/* ---- the time weight: spacing between arc length and time ----
 * A stroke of 10 long steps (10 each) then 10 tiny ones (0.1): the second
 * dimension is a channel holding the frame index, resampled at the same
 * places and kept as it is, so it tells at what time each point was
 * taken.  A double reference of the mixed step lengths is the truth. */
static void test_time_weight(void)
{
    static const double tws[3] = {0, 0.5, 1};
    ia_fix pts[21 * 2];
    ia_match_params mp;
    static ia_rec_traj tr;
    int i, k, n = 21, m = 16;
    for (i = 0; i < n; i++) {
        double x = i <= 10 ? 10.0 * i : 100 + 0.1 * (i - 10);
        pts[2 * i] = ia_fix_from_double(x);
        pts[2 * i + 1] = ia_fix_from_int(i);
    }
    ia_match_default_params(&mp);
    mp.points = m;
    mp.shape = 1;
    for (k = 0; k < 3; k++) {
        double len[21], total = 0, mean, acc = 0, at[16];
        int j = 1;
        mp.time_weight = ia_fix_from_double(tws[k]);
        CHECK_EQ_INT(ia_rec_prepare(pts, n, 2, &mp, &tr), IA_OK);
        for (i = 1; i < n; i++) { len[i] = i <= 10 ? 10 : 0.1; total += len[i]; }
        mean = total / (n - 1);
        total = 0;
        for (i = 1; i < n; i++) { len[i] += tws[k] * (mean - len[i]); total += len[i]; }
        at[0] = 0;
        for (i = 1; i < n && j < m - 1; i++) { /* the frame where each point falls */
            while (j < m - 1 && total * j / (m - 1) <= acc + len[i]) {
                at[j] = (i - 1) + (total * j / (m - 1) - acc) / len[i];
                j++;
            }
            acc += len[i];
        }
        for (; j < m; j++) at[j] = n - 1;
        for (i = 0; i < m; i++) CHECK_NEAR(ia_fix_to_double(tr.p[i][1]), at[i], 1e-3);
        if (k == 2)
            for (i = 0; i < m; i++) CHECK_NEAR(ia_fix_to_double(tr.p[i][1]), i * 20.0 / 15, 1e-3); /* evenly in time */
    }
    /* a model keeps it; one of 0 writes the old line */
    {
        static ia_rec_model rm, back;
        static char buf[1 << 16];
        size_t len;
        int line;
        mp.time_weight = IA_FIX(0.25);
        ia_rec_model_init(&rm, IA_REC_STROKES, 2, &mp);
        CHECK_EQ_INT(ia_rec_class(&rm, "a"), 0);
        CHECK_EQ_INT(ia_rec_add_template(&rm, 0, &tr), IA_OK);
        len = ia_rec_model_write(&rm, buf, sizeof buf);
        CHECK(strstr(buf, "\nmatch 16 4 ") != NULL && strstr(buf, " 1 0.250000\nreject") != NULL);
        CHECK_EQ_INT(ia_rec_model_parse(buf, len, &back, &line), IA_OK);
        CHECK_NEAR(ia_fix_to_double(back.match.time_weight), 0.25, 1e-5);
        rm.match.time_weight = 0;
        len = ia_rec_model_write(&rm, buf, sizeof buf);
        CHECK(strstr(buf, "\nmatch 16 4 ") != NULL && strstr(buf, " 1\nreject") != NULL);
    }
}

/* ---- KL of a covariance of nearly one rank over many dims: its one
 * eigenvalue is the trace, dim times its entries, which must not pass the
 * number range however it is scaled inside ---- */
static void test_kl_rank_one(void)
{
    static ia_fix x[200 * 18];
    static unsigned char work[IA_KL_WORK_BYTES(18)];
    ia_kl kl;
    int r, i;
    double var = 0;
    for (r = 0; r < 200; r++) {
        double a = sin(r * 0.37) * 0.3;
        for (i = 0; i < 18; i++) x[r * 18 + i] = ia_fix_from_double(a);
        var += a * a;
    }
    var /= 200; /* the mean is near 0; the one eigenvalue is 18 var */
    CHECK_EQ_INT(ia_kl_train(x, 200, 18, 2, &kl, work, sizeof work), IA_OK);
    CHECK_NEAR(ia_fix_to_double(kl.var[0]), 18 * var, 18 * var * 0.01);
    for (i = 0; i < 18; i++) CHECK_NEAR(ia_fix_to_double(kl.axis[0][i]), 1 / sqrt(18.0), 1e-3);
}

/* ---- trajectories, against a double implementation ---- */
static void ref_resample(const double *pts, int n, int m, double *out)
{
    double total = 0, acc = 0, step;
    int i, k = 1;
    for (i = 1; i < n; i++) total += hypot(pts[2 * i] - pts[2 * i - 2], pts[2 * i + 1] - pts[2 * i - 1]);
    step = total / (m - 1);
    out[0] = pts[0]; out[1] = pts[1];
    for (i = 1; i < n && k < m - 1; i++) {
        double len = hypot(pts[2 * i] - pts[2 * i - 2], pts[2 * i + 1] - pts[2 * i - 1]);
        while (k < m - 1 && step * k <= acc + len) {
            double f = len > 0 ? (step * k - acc) / len : 0;
            out[2 * k] = pts[2 * i - 2] + f * (pts[2 * i] - pts[2 * i - 2]);
            out[2 * k + 1] = pts[2 * i - 1] + f * (pts[2 * i + 1] - pts[2 * i - 1]);
            k++;
        }
        acc += len;
    }
    for (; k < m; k++) { out[2 * k] = pts[2 * n - 2]; out[2 * k + 1] = pts[2 * n - 1]; }
}

static double ref_dtw(const ia_traj *a, const ia_traj *b)
{
    static double c[65][65];
    static int l[65][65];
    int i, j;
    for (i = 0; i <= a->n; i++)
        for (j = 0; j <= b->n; j++) { c[i][j] = 1e300; l[i][j] = 0; }
    c[0][0] = 0;
    for (i = 1; i <= a->n; i++)
        for (j = 1; j <= b->n; j++) {
            double d = 0, best = c[i - 1][j - 1];
            int k, bl = l[i - 1][j - 1];
            for (k = 0; k < a->dim; k++) {
                double e = ia_fix_to_double(a->p[i - 1][k]) - ia_fix_to_double(b->p[j - 1][k]);
                d += e * e;
            }
            if (c[i - 1][j] < best || (c[i - 1][j] == best && l[i - 1][j] > bl)) { best = c[i - 1][j]; bl = l[i - 1][j]; }
            if (c[i][j - 1] < best || (c[i][j - 1] == best && l[i][j - 1] > bl)) { best = c[i][j - 1]; bl = l[i][j - 1]; }
            c[i][j] = best + sqrt(d);
            l[i][j] = bl + 1;
        }
    return c[a->n][b->n] / l[a->n][b->n];
}

static void test_traj(void)
{
    static double pts[2 * 2000], ref[2 * 64];
    static ia_fix fx[2 * 2000];
    static ia_traj t, u, prev;
    int i, n, trial;
    /* a straight line sampled unevenly: points at exactly k * L / 63 */
    for (i = 0; i < 1000; i++) {
        double s = pow(i / 999.0, 2.5) * 630;
        fx[2 * i] = ia_fix_from_double(s);
        fx[2 * i + 1] = ia_fix_from_double(-0.5 * s);
    }
    CHECK(ia_traj_resample(fx, 1000, 2, 64, &t) == IA_OK);
    for (i = 0; i < 64; i++) {
        CHECK_NEAR(ia_fix_to_double(t.p[i][0]), 10.0 * i, 2e-3);
        CHECK_NEAR(ia_fix_to_double(t.p[i][1]), -5.0 * i, 2e-3);
    }
    /* random strokes against the double resampler */
    for (trial = 0; trial < 200; trial++) {
        double x = 200, y = 200, ang = urand() * 6.28;
        n = 5 + (int)(urand() * 300);
        for (i = 0; i < n; i++) {
            ang += (urand() - 0.5) * 0.8;
            x += cos(ang) * urand() * 6;
            y += sin(ang) * urand() * 6;
            fx[2 * i] = ia_fix_from_double(x);
            fx[2 * i + 1] = ia_fix_from_double(y);
            pts[2 * i] = ia_fix_to_double(fx[2 * i]);
            pts[2 * i + 1] = ia_fix_to_double(fx[2 * i + 1]);
        }
        CHECK(ia_traj_resample(fx, n, 2, 64, &t) == IA_OK);
        ref_resample(pts, n, 64, ref);
        for (i = 0; i < 64; i++) {
            CHECK_NEAR(ia_fix_to_double(t.p[i][0]), ref[2 * i], TOLS(2e-3, 1e-3));
            CHECK_NEAR(ia_fix_to_double(t.p[i][1]), ref[2 * i + 1], TOLS(2e-3, 1e-3));
        }
        /* normalised: centroid 0, RMS radius 1 */
        u = t;
        {
            double cx = 0, cy = 0, rr = 0;
            ia_fix sc = ia_traj_normalize(&u);
            for (i = 0; i < 64; i++) { cx += ia_fix_to_double(u.p[i][0]); cy += ia_fix_to_double(u.p[i][1]); }
            for (i = 0; i < 64; i++) rr += pow(ia_fix_to_double(u.p[i][0]), 2) + pow(ia_fix_to_double(u.p[i][1]), 2);
            CHECK_NEAR(cx / 64, 0, 1e-3);
            CHECK_NEAR(cy / 64, 0, 1e-3);
            CHECK_NEAR(sqrt(rr / 64), 1, 1e-3);
            CHECK(sc > 0);
        }
        /* DTW against the double dynamic programme, on this and the previous
         * stroke (both normalised) */
        if (trial) {
            ia_fix d = ia_traj_dtw(&u, &prev, -1);
            double want = ref_dtw(&u, &prev);
            CHECK_NEAR(ia_fix_to_double(d), want, 1e-4 + 1e-5 * want);
            ORACLE("traj.dtw", ia_fix_to_double(d), 2e-3);
        }
        prev = u;
    }
    /* DTW: a copy at another speed costs far less than point-to-point */
    for (i = 0; i < 400; i++) {
        double s = i / 399.0, s2 = pow(s, 1.8);
        fx[2 * i] = ia_fix_from_double(cos(5 * s) * 3);
        fx[2 * i + 1] = ia_fix_from_double(sin(7 * s) * 2);
        pts[2 * i] = cos(5 * s2) * 3;
        pts[2 * i + 1] = sin(7 * s2) * 2;
    }
    CHECK(ia_traj_resample(fx, 400, 2, 32, &t) == IA_OK);
    for (i = 0; i < 32; i++) {
        double s = pow(i / 31.0, 1.8) ;
        (void)s;
    }
    {
        /* u: the same curve with its first half slowed (time-warped samples) */
        u.n = 32; u.dim = 2;
        for (i = 0; i < 32; i++) {
            double s = pow(i / 31.0, 1.6);
            u.p[i][0] = ia_fix_from_double(cos(5 * s) * 3);
            u.p[i][1] = ia_fix_from_double(sin(7 * s) * 2);
        }
        t.n = 32; t.dim = 2;
        for (i = 0; i < 32; i++) {
            double s = i / 31.0;
            t.p[i][0] = ia_fix_from_double(cos(5 * s) * 3);
            t.p[i][1] = ia_fix_from_double(sin(7 * s) * 2);
        }
        CHECK(ia_fix_to_double(ia_traj_dtw(&t, &u, -1)) < 0.35 * ia_fix_to_double(ia_traj_dist(&t, &u)));
        CHECK(ia_traj_dtw(&t, &t, 3) == 0);
        CHECK(ia_traj_dtw(&t, &u, 0) == ia_traj_dist(&t, &u)); /* a zero band is the diagonal */
    }
    /* zero length and argument errors */
    for (i = 0; i < 10; i++) { fx[2 * i] = IA_FIX(3); fx[2 * i + 1] = IA_FIX(4); }
    CHECK(ia_traj_resample(fx, 10, 2, 16, &t) == IA_OK);
    CHECK(t.p[15][0] == IA_FIX(3) && t.p[7][1] == IA_FIX(4));
    CHECK(ia_traj_normalize(&t) == 0 && t.p[3][0] == 0);
    CHECK(ia_traj_resample(fx, 0, 2, 16, &t) == IA_ERR_ARG);
    CHECK(ia_traj_resample(fx, 10, 2, INVANIM_TRAJ_POINTS + 1, &t) == IA_ERR_ARG);
    CHECK(ia_traj_resample(fx, 10, INVANIM_TRAJ_MAX_DIM + 1, 16, &t) == IA_ERR_ARG);
}


/* ---- the recogniser on generated strokes ---- */
static int gen_stroke(int cls, double *xy, int maxn)
{
    /* shapes drawn at a random speed profile, scale, place and slight rotation, with jitter */
    double sc = 50 + 150 * urand(), ox = 500 * urand(), oy = 500 * urand(), rot = (urand() - 0.5) * 0.3;
    double warp = 0.6 + 0.8 * urand();
    int n = 40 + (int)(urand() * 80), i;
    if (n > maxn) n = maxn;
    for (i = 0; i < n; i++) {
        double t = pow(i / (double)(n - 1), warp), x, y, c = cos(rot), s = sin(rot);
        switch (cls) {
        case 0: x = cos(6.2832 * t); y = sin(6.2832 * t); break;                    /* circle */
        case 1: x = t < 0.5 ? 4 * t - 1 : 3 - 4 * t; y = t < 0.5 ? 1 - 4 * t : -3 + 4 * t; if (t >= 0.5) y = 4 * t - 3; break; /* v */
        case 2: x = 2 * t - 1; y = (fmod(t * 4, 1) < 0.5 ? 1 : -1) * (fmod(t * 8, 2) < 1 ? fmod(t * 8, 1) : 1 - fmod(t * 8, 1)); break; /* zigzag */
        case 3: { double u = fmod(t * 4, 1); int side = (int)(t * 4 > 3.999 ? 3 : t * 4);
                  x = side == 0 ? -1 + 2 * u : side == 1 ? 1 : side == 2 ? 1 - 2 * u : -1;
                  y = side == 0 ? -1 : side == 1 ? -1 + 2 * u : side == 2 ? 1 : 1 - 2 * u; break; } /* square */
        case 4: x = t * 2 - 1; y = 0.5 * sin(3.1416 * t); break;                       /* arc */
        default: x = (0.2 + 0.8 * t) * cos(12.566 * t); y = (0.2 + 0.8 * t) * sin(12.566 * t); break; /* spiral: unknown */
        }
        x += 0.02 * nrand(); y += 0.02 * nrand();
        xy[2 * i] = ox + sc * (c * x - s * y);
        xy[2 * i + 1] = oy + sc * (s * x + c * y);
    }
    return n;
}

static ia_rec_model rm, rm2;
static char mtext[1 << 20], mtext2[1 << 20];

static int prep_stroke(int cls, ia_rec_traj *t, const ia_match_params *mp)
{
    double xy[2 * 200];
    ia_fix fx[2 * 200];
    int n = gen_stroke(cls, xy, 200), i;
    for (i = 0; i < 2 * n; i++) fx[i] = ia_fix_from_double(xy[i]);
    return ia_rec_prepare(fx, n, 2, mp, t) == IA_OK;
}

static void test_recogniser(void)
{
    static ia_rec_traj t, tmpl[15];
    ia_match_params mp;
    ia_rec_result r;
    int c, i, ok = 0, total = 0, rejected_known = 0, accepted_unknown = 0, line;
    double kmax = 0, umin = 1e30;
    static const char *names[5] = {"circle", "v", "zigzag", "square", "arc"};
    ia_match_default_params(&mp);
    ia_rec_model_init(&rm, IA_REC_STROKES, 2, &mp);
    for (c = 0; c < 5; c++) {
        int k = ia_rec_class(&rm, names[c]);
        CHECK_EQ_INT(k, c);
        for (i = 0; i < 3; i++) {
            CHECK(prep_stroke(c, &tmpl[c * 3 + i], &mp));
            CHECK(ia_rec_add_template(&rm, k, &tmpl[c * 3 + i]) == IA_OK);
        }
    }
    CHECK_EQ_INT(ia_rec_class(&rm, "circle"), 0);
    /* the rejection threshold from the templates alone: 3 times the worst
     * leave-one-out distance of a template to its own class */
    {
        double worst = 0;
        for (i = 0; i < 15; i++) {
            double best = 1e30;
            int j;
            for (j = 0; j < 15; j++)
                if (j != i && j / 3 == i / 3) best = fmin(best, ia_fix_to_double(ia_rec_match(&tmpl[i], &tmpl[j], &mp)));
            worst = fmax(worst, best);
        }
        rm.reject = ia_fix_from_double(3 * worst);
        printf("rejection threshold %.4f (3 x the worst leave-one-out distance)\n", 3 * worst);
    }
    /* each class's margin: its templates' mean distance to the nearest
     * template of another class, against the matcher on the prepared
     * trajectories */
    {
        double worst_err = 0;
        ia_rec_compute_margins(&rm);
        for (c = 0; c < 5; c++) {
            double sum = 0, want;
            for (i = 0; i < 3; i++) {
                double best = 1e30;
                int j;
                for (j = 0; j < 15; j++)
                    if (j / 3 != c) best = fmin(best, ia_fix_to_double(ia_rec_match(&tmpl[c * 3 + i], &tmpl[j], &mp)));
                sum += best;
            }
            want = sum / 3;
            CHECK(want > 0);
            CHECK_NEAR(ia_fix_to_double(rm.spread[c]), want, 2e-4 + 1e-6 * want);
            worst_err = fmax(worst_err, fabs(ia_fix_to_double(rm.spread[c]) - want));
        }
        printf("class margins: within %.2e of the matcher's nearest other-class distances\n", worst_err);
        /* a class alone has no margin */
        {
            static ia_rec_model one;
            ia_rec_model_init(&one, IA_REC_STROKES, 2, &mp);
            CHECK_EQ_INT(ia_rec_class(&one, "circle"), 0);
            CHECK(ia_rec_add_template(&one, 0, &tmpl[0]) == IA_OK);
            CHECK(ia_rec_add_template(&one, 0, &tmpl[1]) == IA_OK);
            ia_rec_compute_margins(&one);
            CHECK(one.spread[0] == 0);
        }
        rm.spread[0] = rm.spread[1] = rm.spread[2] = rm.spread[3] = rm.spread[4] = 0;
    }
    for (c = 0; c < 5; c++)
        for (i = 0; i < 40; i++) {
            CHECK(prep_stroke(c, &t, &mp));
            CHECK(ia_rec_classify(&rm, &t, &r) == IA_OK);
            ok += r.nearest == c;
            rejected_known += r.cls < 0;
            if (ia_fix_to_double(r.score) > kmax) kmax = ia_fix_to_double(r.score);
            total++;
        }
    for (i = 0; i < 40; i++) {
        CHECK(prep_stroke(5, &t, &mp));
        CHECK(ia_rec_classify(&rm, &t, &r) == IA_OK);
        accepted_unknown += r.cls >= 0;
        if (ia_fix_to_double(r.score) < umin) umin = ia_fix_to_double(r.score);
    }
    printf("known strokes score at most %.4f, spirals at least %.4f\n", kmax, umin);
    printf("generated strokes: %d of %d recognised, %d known rejected, %d of 40 spirals accepted\n", ok, total,
           rejected_known, accepted_unknown);
    CHECK_MSG(ok >= total * 97 / 100, "%d of %d", ok, total);
    CHECK_MSG(rejected_known <= total / 50, "%d known strokes rejected", rejected_known);
    CHECK_MSG(accepted_unknown <= 4, "%d unknown strokes accepted", accepted_unknown);
    /* the model file: write, parse, write again gives the same text, and the same scores */
    {
        size_t n1 = ia_rec_model_write(&rm, mtext, sizeof mtext), n2;
        ia_rec_result r2;
        CHECK(n1 > 0 && n1 < sizeof mtext);
        CHECK(ia_rec_model_parse(mtext, n1, &rm2, &line) == IA_OK);
        n2 = ia_rec_model_write(&rm2, mtext2, sizeof mtext2);
        CHECK(n1 == n2 && !memcmp(mtext, mtext2, n1));
        CHECK(prep_stroke(3, &t, &mp));
        CHECK(ia_rec_classify(&rm, &t, &r) == IA_OK && ia_rec_classify(&rm2, &t, &r2) == IA_OK);
        /* 6 decimals of each template number: scores agree to 1e-4 */
        CHECK(r.nearest == r2.nearest);
        CHECK_NEAR(ia_fix_to_double(r.score), ia_fix_to_double(r2.score), 1e-4);
        CHECK(fabs(ia_fix_to_double(rm2.reject) - ia_fix_to_double(rm.reject)) <= 1e-6 && rm2.ntempl == 15 && rm2.nclass == 5 && !strcmp(rm2.label[4], "arc"));
        /* every truncation is refused, none crashes; errors name a line */
        {
            size_t cut;
            int refused = 0;
            for (cut = 0; cut < n1; cut += 97) refused += ia_rec_model_parse(mtext, cut, &rm2, &line) != IA_OK;
            CHECK_EQ_INT(refused, (int)((n1 + 96) / 97));
        }
        {
            char bad[256];
            snprintf(bad, sizeof bad, "invanim-model 2\nkind strokes\n");
            CHECK(ia_rec_model_parse(bad, strlen(bad), &rm2, &line) == IA_ERR_UNSUPPORTED && line == 1);
            snprintf(bad, sizeof bad, "invanim-model 1\nkind strokes\ndim 2\nmatch 4 1 0.05 0\nclass a\ntemplate 0\n1 2 0.6 0.8\n1 2 x 4\n");
            CHECK(ia_rec_model_parse(bad, strlen(bad), &rm2, &line) == IA_ERR_FORMAT && line == 8);
            {
                /* every number against what the arithmetic holds, the limit
                 * in the message; a value past Q16.16 is out of range too */
                static const struct { const char *row, *want; int line; } rng[] = {
                    {"match 4 1 0.05 0\nclass a\ntemplate 0\n4097 0 0.6 0.8\n", "template value '4097' is out of range (-4096..4096)", 7},
                    {"match 4 1 0.05 0\nclass a\ntemplate 0\n0 -40000 0.6 0.8\n", "template value '-40000' is out of range", 7},
                    {"match 4 1 0.05 0\nclass a\ntemplate 0\n0 0 2.5 0.8\n", "template direction '2.5' is out of range (-2..2)", 7},
                    {"match 4 1 -0.05 0\n", "direction weight '-0.05' is out of range (0..1024)", 4},
                    {"match 4 1 0.05 0\nreject -1\n", "rejection threshold '-1' is out of range", 5},
                    {"match 4 1 0.05 0\nclass a\ntemplate 0\n0 0 0.6 @.8\n", "a NUL byte", 7}, /* @: a NUL */
                };
                int q;
                ia_rec_error re;
                for (q = 0; q < (int)(sizeof rng / sizeof rng[0]); q++) {
                    int nb = snprintf(bad, sizeof bad, "invanim-model 1\nkind strokes\ndim 2\n%s", rng[q].row);
                    if (strchr(bad, '@')) *strchr(bad, '@') = 0;
                    CHECK_MSG(ia_rec_model_parse_ex(bad, (size_t)nb, &rm2, &re) == IA_ERR_FORMAT && re.line == rng[q].line &&
                                  strstr(re.msg, rng[q].want),
                              "case %d: line %d '%s'", q, re.line, re.msg);
                    CHECK(rm2.nclass == 0 && rm2.ntempl == 0); /* zeroed */
                }
            }
            snprintf(bad, sizeof bad, "invanim-model 1\nkind strokes\ndim 2\nmatch 4 1 0.05 0\nclass a\ntemplate 1\n");
            CHECK(ia_rec_model_parse(bad, strlen(bad), &rm2, &line) == IA_ERR_FORMAT && line == 6);
            snprintf(bad, sizeof bad, "invanim-model 1\nkind strokes\ndim 2\nbogus 1\n");
            CHECK(ia_rec_model_parse(bad, strlen(bad), &rm2, &line) == IA_ERR_FORMAT && line == 4);
        }
    }
    /* capacity */
    {
        int added = 0;
        ia_status st = IA_OK;
        ia_match_params big = mp;
        big.points = 64;
        ia_rec_model_init(&rm2, IA_REC_STROKES, 2, &big);
        c = ia_rec_class(&rm2, "x");
        while (st == IA_OK && added < 10000) {
            CHECK(prep_stroke(0, &t, &big));
            st = ia_rec_add_template(&rm2, c, &t);
            added += st == IA_OK;
        }
        CHECK(st == IA_ERR_CAPACITY);
        CHECK_EQ_INT(added, INVANIM_REC_MAX_VALUES / (64 * 2 * 2) < INVANIM_REC_MAX_TEMPLATES
                                ? INVANIM_REC_MAX_VALUES / (64 * 2 * 2) : INVANIM_REC_MAX_TEMPLATES);
        CHECK(ia_rec_class(&rm2, "a label far too long to fit in the thirty-two bytes") == -1);
    }
}

/* The fixed build saturates at IA_FIX_MAX; the float one just holds it. */
#ifdef INVANIM_FLOAT
#define SATURATED(v) ((v) >= 32767)
#else
#define SATURATED(v) ((v) == IA_FIX_MAX)
#endif

/* The elastic match in double: cost |p - q|^2 + w |dp - dq|^2, the first
 * cell twice, diagonal steps twice, a band of band (n - 1) in i (m - 1) -
 * j (n - 1), divided by n + m. */
static double ref_rec_match(const ia_rec_traj *a, const ia_rec_traj *b, const ia_match_params *mp)
{
    static double g[INVANIM_TRAJ_POINTS][INVANIM_TRAJ_POINTS];
    double w = ia_fix_to_double(mp->dir_weight), inf = 1e300;
    int i, j, k, n = a->n, m = b->n;
    long band = mp->band < 0 ? -1 : (long)mp->band * (n > 1 ? n - 1 : 1);
    for (i = 0; i < n; i++)
        for (j = 0; j < m; j++) {
            long off = (long)i * (m - 1) - (long)j * (n - 1);
            double c = 0, cd = 0, best = inf;
            if (band >= 0 && labs(off) > band) { g[i][j] = inf; continue; }
            for (k = 0; k < a->dim; k++) {
                double e = ia_fix_to_double(a->p[i][k]) - ia_fix_to_double(b->p[j][k]);
                double f = ia_fix_to_double(a->d[i][k]) - ia_fix_to_double(b->d[j][k]);
                c += e * e;
                cd += f * f;
            }
            c += w * cd;
            if (i == 0 && j == 0) { g[0][0] = 2 * c; continue; }
            if (i > 0 && g[i - 1][j] < inf && g[i - 1][j] + c < best) best = g[i - 1][j] + c;
            if (i > 0 && j > 0 && g[i - 1][j - 1] < inf && g[i - 1][j - 1] + 2 * c < best) best = g[i - 1][j - 1] + 2 * c;
            if (j > 0 && g[i][j - 1] < inf && g[i][j - 1] + c < best) best = g[i][j - 1] + c;
            g[i][j] = best;
        }
    return g[n - 1][m - 1] / (n + m);
}

/* Values the arithmetic cannot hold exactly: the matcher saturates (never
 * a negative distance), the KL projection of unit axes holds any input,
 * and a root that moves 40000 units between frames (past Q16.16) still
 * gives its speed. */
static void test_extremes(void)
{
    static ia_rec_traj a, b;
    static ia_rec_model m;
    static ia_kl kl;
    ia_match_params mp;
    ia_fix heading[20], out[40], x[4], y[2];
    ia_vec3 pos[20];
    int i, d, f;
    ia_match_default_params(&mp);
    a.n = b.n = 32;
    a.dim = b.dim = 8;
    for (i = 0; i < 32; i++)
        for (d = 0; d < 8; d++) {
            a.p[i][d] = IA_FIX_MAX;
            b.p[i][d] = -IA_FIX_MAX;
            a.d[i][d] = IA_FIX_MAX;
            b.d[i][d] = -IA_FIX_MAX;
        }
    CHECK(SATURATED(ia_rec_match(&a, &b, &mp)));
    mp.dir_weight = IA_FIX_MAX;
    CHECK(SATURATED(ia_rec_match(&a, &b, &mp)));
    for (i = 0; i < 32; i++)
        for (d = 0; d < 8; d++) { a.p[i][d] = ia_fix_from_int(4096); b.p[i][d] = ia_fix_from_int(-4096); a.d[i][d] = b.d[i][d] = 0; }
    mp.dir_weight = IA_FIX(0.05);
    CHECK(SATURATED(ia_rec_match(&a, &b, &mp))); /* 8 x 8192^2 per point: past 32767 */
    /* points anywhere within +-4096 (the model's limit), close enough for a
     * score below 32768: exact, against the double recurrence */
    {
        int trial, worst_ok = 1;
        for (trial = 0; trial < 50; trial++) {
            double ref, got;
            for (i = 0; i < 32; i++)
                for (d = 0; d < 8; d++) {
                    double v = (urand() * 2 - 1) * 4096;
                    a.p[i][d] = ia_fix_from_double(v);
                    b.p[i][d] = ia_fix_from_double(v + (urand() * 2 - 1) * (trial % 5 == 0 ? 200 : 10));
                    a.d[i][d] = ia_fix_from_double(urand() * 2 - 1);
                    b.d[i][d] = ia_fix_from_double(urand() * 2 - 1);
                }
            ref = ref_rec_match(&a, &b, &mp);
            got = ia_fix_to_double(ia_rec_match(&a, &b, &mp));
#ifdef INVANIM_FLOAT
            if (fabs(got - ref) > 1e-6 * ref + 1e-3) worst_ok = 0;
#else
            if (ref < 32767 ? fabs(got - ref) > 1e-4 * ref + 1e-3 : got != ia_fix_to_double(IA_FIX_MAX)) worst_ok = 0;
#endif
            CHECK_MSG(worst_ok, "trial %d: %.6f, want %.6f", trial, got, ref);
            if (!worst_ok) break;
        }
    }
    memset(&kl, 0, sizeof kl);
    kl.dim = 4;
    kl.k = 2;
    for (d = 0; d < 4; d++) {
        kl.mean[d] = -IA_FIX_MAX;
        kl.axis[0][d] = IA_FIX_MAX; /* not a unit row: clamped, no overflow */
        kl.axis[1][d] = d == 0 ? IA_FIX_ONE : 0;
        x[d] = IA_FIX_MAX;
    }
    ia_kl_project(&kl, x, 2, y);
    CHECK(SATURATED(y[0]) && SATURATED(y[1]));
    memset(&m, 0, sizeof m);
    m.motion_scale[0] = IA_FIX_ONE;
    m.motion_scale[1] = IA_FIX(0.5);
    for (f = 0; f < 20; f++) {
        heading[f] = 0;
        pos[f] = ia_vec3_make(0, 0, ia_fix_from_int(f < 10 ? -20000 : 20000));
    }
    ia_rec_motion_channels(&m, heading, pos, 20, out, 2);
    for (f = 0; f < 20; f++)
        CHECK_MSG(fabs(ia_fix_to_double(out[2 * f + 1]) - (f >= 3 && f <= 17 ? 0.5 * 40000 / 15 : 0)) < 1e-3,
                  "frame %d: speed channel %.6f", f, ia_fix_to_double(out[2 * f + 1]));
    m.motion_scale[1] = IA_FIX_MAX; /* saturates, with the sign of the motion */
    ia_rec_motion_channels(&m, heading, pos, 20, out, 2);
    CHECK(SATURATED(out[2 * 10 + 1]) && out[1] == 0);
    printf("extremes: matcher saturates (never negative), KL projection clamped, a 40000-unit root step's speed exact\n");
}

int main(void)
{
    TEST_BEGIN("test_eigen");
    test_kl();
    test_posevec();
    test_traj();
    test_recogniser();
    test_positions();
    test_time_weight();
    test_kl_rank_one();
    test_extremes();
    return TEST_END();
}
