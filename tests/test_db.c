/*
 * tests/test_db.c - the motion database (section 19): skeleton checks, the
 * pose vector's inverse, eigenspace recovery against its closed form,
 * partial matching against brute force, the confidence-weighted smoother
 * against a dense solve, recentring; fixed against float.
 */
#include "test.h"

static const char body_bvh[] =
    "HIERARCHY\n"
    "ROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    " JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT Head\n  {\n   OFFSET 0 10 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 0 5 0\n   }\n  }\n }\n"
    " JOINT LegL\n {\n  OFFSET 3 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT KneeL\n  {\n   OFFSET 0 -10 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 0 -10 0\n   }\n  }\n }\n"
    " JOINT LegR\n {\n  OFFSET -3 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  JOINT KneeR\n  {\n   OFFSET 0 -10 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "   End Site\n   {\n    OFFSET 0 -10 0\n   }\n  }\n }\n}\n"
    "MOTION\nFrames: 0\nFrame Time: 0.033333\n";

static uint32_t rng = 12345;
static double urand(void) /* [0, 1) */
{
    rng = rng * 1664525u + 1013904223u;
    return (rng >> 8) / 16777216.0;
}
static double nrand(void)
{
    double s = 0;
    int i;
    for (i = 0; i < 12; i++) s += urand();
    return s - 6;
}

static int parse(const char *text, ia_skeleton *s)
{
    size_t at;
    int line;
    ia_bvh_error err;
    return ia_bvh_parse(text, strlen(text), s, &at, &line, &err) == IA_OK;
}

static void random_pose(const ia_skeleton *s, ia_pose *p, double deg)
{
    ia_fix v[INVANIM_MAX_DOF];
    int c;
    for (c = 0; c < s->nchannels; c++) v[c] = ia_fix_from_double(c < 3 ? 10 * nrand() : deg * (2 * urand() - 1));
    ia_pose_from_channels(s, v, p);
}

static double rot_diff(const ia_rot3 *a, const ia_rot3 *b)
{
    double m = 0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) m = fmax(m, fabs(ia_unit_to_double(a->m[i][j]) - ia_unit_to_double(b->m[i][j])));
    return m;
}

static ia_skeleton sk, sk2;
static ia_pose pose;
static ia_db db;
static ia_fix mem[2000 * INVANIM_KL_MAX_DIM];
static unsigned char work[IA_KL_WORK_BYTES(INVANIM_KL_MAX_DIM)];

static void test_mismatch(void)
{
    char alt[sizeof body_bvh + 8], *p;
    CHECK(parse(body_bvh, &sk));
    CHECK(parse(body_bvh, &sk2));
    CHECK_EQ_INT(ia_skeleton_mismatch(&sk, &sk2), -1);
    memcpy(alt, body_bvh, sizeof body_bvh);
    p = strstr(alt, "KneeR");
    p[0] = 'H'; /* HneeR: joint 8 in file order (End Sites count) */
    CHECK(parse(alt, &sk2));
    CHECK_EQ_INT(ia_skeleton_mismatch(&sk, &sk2), 8);
    memcpy(alt, body_bvh, sizeof body_bvh);
    p = strstr(alt, "JOINT LegL\n {\n  OFFSET 3 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation");
    p = strstr(p, "Zrotation Xrotation");
    memcpy(p, "Xrotation Zrotation", 19);
    CHECK(parse(alt, &sk2));
    CHECK_EQ_INT(ia_skeleton_mismatch(&sk, &sk2), 4);
    CHECK(parse("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
                "Xrotation Yrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n",
                &sk2));
    CHECK_EQ_INT(ia_skeleton_mismatch(&sk, &sk2), 1);
}

/* ia_posevec_joint_rotation inverts ia_posevec, references and all. */
static void test_inverse(void)
{
    ia_fix v[INVANIM_KL_MAX_DIM];
    ia_rot3 rot[INVANIM_MAX_JOINTS], r;
    int i, k;
    double worst = 0;
    CHECK_EQ_INT(ia_db_init(&db, &sk, NULL, 2000, mem, sizeof mem), IA_OK);
    CHECK_EQ_INT(db.dim, 21); /* Hips, Spine, Head, LegL, KneeL, LegR, KneeR */
    CHECK_EQ_INT(ia_db_ref_done(&db), IA_ERR_ARG); /* nothing summed */
    for (k = 0; k < 50; k++) {
        random_pose(&sk, &pose, 60);
        ia_db_ref_add(&db, &sk, &pose);
    }
    CHECK_EQ_INT(ia_db_ref_done(&db), IA_OK);
    for (k = 0; k < 20; k++) {
        random_pose(&sk, &pose, 60);
        ia_posevec(&sk, &db.layout, &pose, v);
        ia_posevec_rotations(&sk, &db.layout, &pose, rot, NULL);
        for (i = 0; i < db.layout.njoints; i++) {
            ia_posevec_joint_rotation(&db.layout, v, i, &r);
            worst = fmax(worst, rot_diff(&r, &rot[i]));
        }
    }
    CHECK_NEAR(worst, 0, TOLS(2e-4, 1e-5));
}

/* Rows on a known 3-D subspace: recovery of hidden dims, plain and
 * regularised, against the closed forms computed here in double. */
static void test_recover(void)
{
    static double A[INVANIM_KL_MAX_DIM][3], m[INVANIM_KL_MAX_DIM], truth[200][INVANIM_KL_MAX_DIM];
    uint8_t obs[INVANIM_KL_MAX_DIM];
    ia_fix x[INVANIM_KL_MAX_DIM], out[INVANIM_KL_MAX_DIM], y[3];
    int dim = db.dim, i, j, r, n = 400;
    double worst_plain = 0, worst_ridge = 0, worst_match = 0;
    for (i = 0; i < dim; i++) {
        m[i] = 0.3 * nrand();
        for (j = 0; j < 3; j++) A[i][j] = 0.4 * nrand();
    }
    db.n = 0;
    for (r = 0; r < n; r++) {
        double z[3];
        for (j = 0; j < 3; j++) z[j] = nrand() * (1.0 - 0.25 * j);
        for (i = 0; i < dim; i++) {
            double v = m[i] + 0.001 * nrand();
            for (j = 0; j < 3; j++) v += A[i][j] * z[j];
            db.x[(size_t)r * dim + i] = ia_fix_from_double(v);
            if (r < 200) truth[r][i] = ia_fix_to_double(db.x[(size_t)r * dim + i]);
        }
    }
    db.n = n;
    CHECK_EQ_INT(ia_db_train(&db, 3, work, sizeof work), IA_OK);
    CHECK(ia_fix_to_double(ia_db_explained(&db, 0)) + ia_fix_to_double(ia_db_explained(&db, 1)) +
              ia_fix_to_double(ia_db_explained(&db, 2)) > 0.999);
    ORACLE("db_var0", ia_fix_to_double(db.kl.var[0]), 2e-3);
    {
        uint8_t hid[INVANIM_MAX_JOINTS];
        memset(hid, 0, sizeof hid);
        hid[db.layout.joint[1]] = hid[db.layout.joint[2]] = 1;
        CHECK_EQ_INT(ia_db_observed(&db, hid, obs), dim - 6);
    }
    for (r = 0; r < 200; r += 7) {
        double ata[3][3] = {{0}}, atb[3] = {0}, c[3];
        for (i = 0; i < dim; i++) x[i] = ia_fix_from_double(obs[i] ? truth[r][i] : 99);
        CHECK_EQ_INT(ia_db_recover(&db, x, obs, 3, 0, out, y), IA_OK);
        for (i = 0; i < dim; i++)
            if (!obs[i]) worst_plain = fmax(worst_plain, fabs(ia_fix_to_double(out[i]) - truth[r][i]));
            else CHECK(out[i] == x[i]);
        /* regularised, against the normal equations in double */
        CHECK_EQ_INT(ia_db_recover(&db, x, obs, 3, IA_FIX(4), out, y), IA_OK);
        for (j = 0; j < 3; j++) {
            int l;
            for (i = 0; i < dim; i++)
                if (obs[i]) {
                    atb[j] += ia_fix_to_double(db.kl.axis[j][i]) * (truth[r][i] - ia_fix_to_double(db.kl.mean[i]));
                    for (l = 0; l < 3; l++) ata[j][l] += ia_fix_to_double(db.kl.axis[j][i]) * ia_fix_to_double(db.kl.axis[l][i]);
                }
            ata[j][j] += 4 * ia_fix_to_double(db.noise) / ia_fix_to_double(db.kl.var[j]);
        }
        { /* 3x3 by Cramer */
            double d = ata[0][0] * (ata[1][1] * ata[2][2] - ata[1][2] * ata[2][1]) -
                       ata[0][1] * (ata[1][0] * ata[2][2] - ata[1][2] * ata[2][0]) +
                       ata[0][2] * (ata[1][0] * ata[2][1] - ata[1][1] * ata[2][0]);
            int q;
            for (q = 0; q < 3; q++) {
                double M[3][3];
                int a, b;
                for (a = 0; a < 3; a++)
                    for (b = 0; b < 3; b++) M[a][b] = b == q ? atb[a] : ata[a][b];
                c[q] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                        M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / d;
            }
        }
        for (i = 0; i < dim; i++)
            if (!obs[i]) {
                double want = ia_fix_to_double(db.kl.mean[i]);
                for (j = 0; j < 3; j++) want += ia_fix_to_double(db.kl.axis[j][i]) * c[j];
                worst_ridge = fmax(worst_ridge, fabs(ia_fix_to_double(out[i]) - want));
            }
        if (r == 14) ORACLE("db_recover_y0", ia_fix_to_double(y[0]), 2e-3);
        /* matching: brute force over the rows in double */
        {
            ia_fix d;
            int best = ia_db_match(&db, x, obs, &d), b = -1, s;
            double bd = 0;
            for (s = 0; s < db.n; s++) {
                double acc = 0;
                for (i = 0; i < dim; i++)
                    if (obs[i]) {
                        double e = ia_fix_to_double(x[i]) - ia_fix_to_double(db.x[(size_t)s * dim + i]);
                        acc += e * e;
                    }
                if (b < 0 || acc < bd) { b = s; bd = acc; }
            }
            CHECK_EQ_INT(best, b);
            CHECK_EQ_INT(best, r); /* the row itself */
            worst_match = fmax(worst_match, fabs(ia_fix_to_double(d) - sqrt(bd)));
        }
    }
    { /* windowed matching: rows 50..59 of the database as a sequence find themselves */
        int t2, okw = 1;
        ia_fix d;
        for (t2 = 0; t2 < 10; t2++) okw &= ia_db_match_seq(&db, db.x + 50 * (size_t)dim, 10, t2, 3, obs, &d) == 50 + t2;
        CHECK(okw);
        ia_db_match_seq(&db, db.x + 50 * (size_t)dim, 10, 5, 3, obs, &d); /* inside: the window matches exactly */
        CHECK_NEAR(ia_fix_to_double(d), 0, 1e-6);
        CHECK_EQ_INT(ia_db_match_seq(&db, db.x, 10, 10, 3, obs, &d), -1);
        { /* all frames at once: the same matches and distances (a noisy sequence, ends and all) */
            static ia_fix seq[40 * INVANIM_KL_MAX_DIM], dall[40];
            static uint64_t mw[7 * 400];
            int ball[40], same = 1, q;
            double dd = 0;
            for (q = 0; q < 40 * dim; q++) seq[q] = ia_fix_add(db.x[(size_t)100 * dim + q], ia_fix_from_double(0.05 * nrand()));
            CHECK_EQ_INT(ia_db_match_all(&db, seq, 40, 3, obs, ball, dall, mw, sizeof mw - 1), IA_ERR_NOMEM);
            CHECK_EQ_INT(ia_db_match_all(&db, seq, 40, 3, obs, ball, dall, mw, sizeof mw), IA_OK);
            for (t2 = 0; t2 < 40; t2++) {
                same &= ia_db_match_seq(&db, seq, 40, t2, 3, obs, &d) == ball[t2];
                dd = fmax(dd, fabs(ia_fix_to_double(d) - ia_fix_to_double(dall[t2])));
            }
            CHECK(same);
            CHECK_NEAR(dd, 0, TOLS(0, 1e-5));
        }
    }
    CHECK_NEAR(worst_plain, 0, 0.01); /* the 0.001 noise, amplified */
    CHECK_NEAR(worst_ridge, 0, TOLS(2e-3, 1e-5));
    CHECK_NEAR(worst_match, 0, TOLS(1e-4, 1e-6));
    CHECK_NEAR(ia_fix_to_double(ia_db_confidence(IA_FIX(0.25))), 4, 1e-3);
    CHECK_NEAR(ia_fix_to_double(ia_db_confidence(0)), 1024, 0.5);
    /* too few observed rows: plain least squares refuses, the ridge copes */
    for (i = 0; i < dim; i++) obs[i] = i < 2;
    CHECK(ia_db_recover(&db, x, obs, 3, 0, out, y) != IA_OK);
    CHECK_EQ_INT(ia_db_recover(&db, x, obs, 3, IA_FIX(1), out, y), IA_OK);
    CHECK_EQ_INT(ia_db_recover(&db, x, obs, 4, IA_FIX(1), out, y), IA_ERR_ARG); /* k past the trained axes */
}

/* The smoother against a dense solve of (W + lambda D^T D) z = W v. */
static void test_smooth(void)
{
    enum { N = 60, D = 2 };
    static ia_fix v[N * D], conf[N];
    static double orig[N][D], M[N][N + D], w[N];
    static unsigned char sw[IA_DB_SMOOTH_WORK_BYTES(N)];
    double lambda = 12, mean = 0, worst = 0, sd_in = 0, sd_out = 0;
    int t, c, r, i;
    for (t = 0; t < N; t++) {
        conf[t] = ia_fix_from_double(t == 30 ? 500 : 0.5 + 3 * urand());
        for (c = 0; c < D; c++) {
            orig[t][c] = sin(t * 0.2 + c) + 0.2 * nrand();
            v[t * D + c] = ia_fix_from_double(orig[t][c]);
            orig[t][c] = ia_fix_to_double(v[t * D + c]);
        }
    }
    for (t = 0; t < N; t++) mean += ia_fix_to_double(conf[t]);
    mean /= N;
    for (t = 0; t < N; t++) w[t] = fmin(64, fmax(1.0 / 256, ia_fix_to_double(conf[t]) / mean));
    memset(M, 0, sizeof M);
    for (t = 0; t < N; t++) {
        M[t][t] = w[t];
        for (c = 0; c < D; c++) M[t][N + c] = w[t] * orig[t][c];
    }
    for (r = 1; r < N - 1; r++) {
        int a, b;
        double k[3] = {1, -2, 1};
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) M[r - 1 + a][r - 1 + b] += lambda * k[a] * k[b];
    }
    for (i = 0; i < N; i++) /* Gauss-Jordan (the matrix is positive definite) */
        for (r = 0; r < N; r++) {
            double f;
            if (r == i) continue;
            f = M[r][i] / M[i][i];
            for (c = i; c < N + D; c++) M[r][c] -= f * M[i][c];
        }
    CHECK_EQ_INT(ia_db_smooth(v, N, D, D, conf, ia_fix_from_double(lambda), sw, sizeof sw - 1), IA_ERR_NOMEM);
    CHECK_EQ_INT(ia_db_smooth(v, N, D, D, conf, ia_fix_from_double(lambda), sw, sizeof sw), IA_OK);
    for (t = 0; t < N; t++)
        for (c = 0; c < D; c++) worst = fmax(worst, fabs(ia_fix_to_double(v[t * D + c]) - M[t][N + c] / M[t][t]));
    /* a Q16.16 factor of a matrix of condition ~10^3: 3.3e-4 and 5.5e-4 on
     * two draws of this data (about 20-40 ulp) */
    CHECK_NEAR(worst, 0, TOLS(1e-3, 3e-5));
    for (t = 1; t < N - 1; t++) {
        sd_in += fabs(orig[t - 1][0] - 2 * orig[t][0] + orig[t + 1][0]);
        sd_out += fabs(ia_fix_to_double(v[(t - 1) * D]) - 2 * ia_fix_to_double(v[t * D]) + ia_fix_to_double(v[(t + 1) * D]));
    }
    CHECK(sd_out < 0.3 * sd_in);
    /* the confident frame stays nearly where it was */
    CHECK_NEAR(ia_fix_to_double(v[30 * D]), orig[30][0], 0.02);
    ORACLE("db_smooth_v10", ia_fix_to_double(v[10 * D]), 2e-4);
    CHECK_EQ_INT(ia_db_smooth(v, N, D, D, conf, IA_FIX(5000), sw, sizeof sw), IA_ERR_ARG);
}

static void test_recentre(void)
{
    ia_fix x[30 * 3], to[3] = {IA_FIX(1), IA_FIX(-2), 0}, m[3];
    int t, c;
    for (t = 0; t < 30; t++)
        for (c = 0; c < 3; c++) x[t * 3 + c] = ia_fix_from_double(5 + nrand());
    ia_posevec_recentre(x, 30, 3, to, m);
    for (c = 0; c < 3; c++) {
        double s = 0;
        for (t = 0; t < 30; t++) s += ia_fix_to_double(x[t * 3 + c]);
        CHECK_NEAR(s / 30, ia_fix_to_double(to[c]), TOLS(1e-4, 1e-5));
        CHECK(ia_fix_to_double(m[c]) > 3 && ia_fix_to_double(m[c]) < 7);
    }
}

int main(void)
{
    TEST_BEGIN("test_db");
    test_mismatch();
    test_inverse();
    test_recover();
    test_smooth();
    test_recentre();
    CHECK_EQ_INT(ia_db_bytes(1000, 63), 1000 * (63 * sizeof(ia_fix) + sizeof(int32_t)));
    CHECK_EQ_INT(ia_db_bytes(0, 63), 0);
    return TEST_END();
}
