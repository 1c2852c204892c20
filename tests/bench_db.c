/*
 * tests/bench_db.c - the motion database's cost at 1,000 samples.
 *
 *   bench_db WHAT N DB.bvh [DB.bvh ...]
 *
 * Builds a database of the first 1,000 frames of the clips (the pose
 * vectors of invanim recover: mean rotations as references, each clip
 * centred, 12 KL axes), then runs WHAT on N frames of the first clip with
 * the legs (UpperLeg_L, UpperLeg_R and below) hidden: recover (ia_db_
 * recover, 12 axes, ridge 1), match (ia_db_match_seq, window 5), match0
 * (window 0), matchall (ia_db_match_all, window 5: what invanim recover
 * runs), smooth (ia_db_smooth over the N frames' vectors, lambda 8).
 * Under callgrind --toggle-collect=ia_db_* the instruction count of one
 * call over N is the per-frame cost.  Prints the database's bytes.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"
#include "slurp.h"

#define NS 1000

static ia_skeleton s0, s;
static ia_pose pose;
static ia_db db;

int main(int argc, char **argv)
{
    static ia_fix mem[NS * INVANIM_KL_MAX_DIM + NS];
    static unsigned char work[IA_KL_WORK_BYTES(INVANIM_KL_MAX_DIM)];
    static ia_fix xs[4096 * INVANIM_KL_MAX_DIM], out[INVANIM_KL_MAX_DIM], conf[4096];
    uint8_t hidden[INVANIM_MAX_JOINTS], obs[INVANIM_KL_MAX_DIM];
    static ia_fix values[INVANIM_MAX_JOINTS * 6];
    int pass, i, j, n, nx = 0;
    const char *what;
    if (argc < 4) { fprintf(stderr, "usage: bench_db recover|match|match0|smooth N DB.bvh...\n"); return 2; }
    what = argv[1];
    n = atoi(argv[2]);
    for (pass = 0; pass < 2; pass++) {
        for (i = 3; i < argc && db.n < NS; i++) {
            size_t len, at;
            int line, first = db.n;
            ia_bvh_error err;
            ia_bvh_reader rd;
            char *t = ia_t_slurp(argv[i], &len);
            if (!t || ia_bvh_parse(t, len, &s, &at, &line, &err) != IA_OK) { fprintf(stderr, "%s: unreadable\n", argv[i]); return 1; }
            if (i == 3 && pass == 0) {
                s0 = s;
                if (ia_db_init(&db, &s0, NULL, NS, mem, sizeof mem) != IA_OK) return 1;
            }
            if (ia_skeleton_mismatch(&s0, &s) >= 0) { fprintf(stderr, "%s: another skeleton\n", argv[i]); return 1; }
            ia_db_new_clip(&db);
            ia_bvh_reader_init(&rd, t, len, at, line);
            while (ia_bvh_next_frame(&rd, &s, values, &err) == IA_OK) {
                ia_pose_from_channels(&s0, values, &pose);
                if (pass == 0) {
                    ia_db_ref_add(&db, &s0, &pose);
                } else {
                    if (db.n >= NS) break;
                    ia_db_add(&db, &s0, &pose);
                    if (i == 3 && nx < n && nx < 4096) ia_posevec(&s0, &db.layout, &pose, xs + (size_t)nx++ * db.dim);
                }
            }
            if (pass == 1 && db.n > first) ia_posevec_recentre(db.x + (size_t)first * db.dim, db.n - first, db.dim, NULL, NULL);
            free(t);
        }
        if (pass == 0 && ia_db_ref_done(&db) != IA_OK) return 1;
    }
    if (ia_db_train(&db, 12, work, sizeof work) != IA_OK) return 1;
    ia_posevec_recentre(xs, nx, db.dim, NULL, NULL);
    memset(hidden, 0, sizeof hidden);
    for (j = 0; j < s0.njoints; j++) {
        int a;
        for (a = j; a >= 0; a = s0.j[a].parent)
            if (!strcmp(s0.j[a].name, "UpperLeg_L") || !strcmp(s0.j[a].name, "UpperLeg_R")) hidden[j] = 1;
    }
    ia_db_observed(&db, hidden, obs);
    for (i = 0; i < nx; i++) {
        ia_fix d;
        if (!strcmp(what, "recover")) ia_db_recover(&db, xs + (size_t)i * db.dim, obs, 12, IA_FIX_ONE, out, NULL);
        else if (!strcmp(what, "match")) ia_db_match_seq(&db, xs, nx, i, 5, obs, &d);
        else if (!strcmp(what, "match0")) ia_db_match_seq(&db, xs, nx, i, 0, obs, &d);
        (void)d;
        conf[i] = IA_FIX_ONE;
    }
    if (!strcmp(what, "matchall")) {
        static uint64_t mw[11 * NS];
        static int best[4096];
        ia_db_match_all(&db, xs, nx, 5, obs, best, conf, mw, sizeof mw);
    }
    if (!strcmp(what, "smooth")) {
        static unsigned char sw[IA_DB_SMOOTH_WORK_BYTES(4096)];
        ia_db_smooth(xs, nx, db.dim, db.dim, conf, IA_FIX(8), sw, sizeof sw);
    }
    printf("samples %d dim %d frames %d bytes %zu (struct %zu)\n", db.n, db.dim, nx, ia_db_bytes(db.n, db.dim), sizeof db);
    return 0;
}
