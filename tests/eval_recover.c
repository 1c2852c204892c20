/*
 * tests/eval_recover.c - score a recovered BVH against the truth.
 *
 *   eval_recover TRUTH.bvh RECOVERED.bvh JOINT[,JOINT...] [--origin JOINT|none]
 *
 * The joints below the named ones (their children down to the End Sites;
 * the named joints themselves sit where their observed parents put them)
 * in world coordinates relative to the root node, per frame, through the
 * core's forward kinematics, computed here in double from each file's
 * channels.  --origin: relative to that joint's world position instead
 * (each file's own), or none: the world positions themselves (a fitted
 * or tracked motion may place its root node elsewhere than the truth's,
 * as the Bandai files' floor node joint_Root, the pelvis Hips below it).
 * Prints one line:
 *
 *   error E height H jitter J truth_jitter T ratio R
 *
 * E: the mean distance between recovered and true positions in percent of
 * the body's height H (ia_posevec_size of the truth's first frame, file
 * units); J and T: the mean |second difference| of those positions over
 * frames (file units per frame^2), R = J / T.  With --origin JOINT the
 * line goes on with `turn A`: the mean angle in degrees between that
 * joint's world orientation in the two files (|log(Rt^T Rr)|; for the
 * pelvis, mostly how far the body's heading is off).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"
#include "slurp.h"

static ia_skeleton st, sr;

static int load(const char *path, ia_skeleton *s, char **text, size_t *len, size_t *at, int *line)
{
    ia_bvh_error err;
    *text = ia_t_slurp(path, len);
    if (!*text) { fprintf(stderr, "eval_recover: %s: cannot read\n", path); return 0; }
    if (ia_bvh_parse(*text, *len, s, at, line, &err) != IA_OK) {
        fprintf(stderr, "eval_recover: %s:%d: %s\n", path, err.line, err.msg);
        return 0;
    }
    return 1;
}

int main(int argc, char **argv)
{
    static ia_pose pose;
    static ia_xform world[INVANIM_MAX_JOINTS];
    char *tt, *tr;
    size_t lt, lr, at, ar;
    int mt, mr, j, f, n, nsel = 0, origin = 0;
    uint8_t sel[INVANIM_MAX_JOINTS], named[INVANIM_MAX_JOINTS];
    ia_fix *vt, *vr;
    double *pt, *pr, err = 0, jit = 0, tjit = 0, height = 0, turn = 0;
    ia_rot3 orot[2];
    ia_bvh_reader rt, rr;
    ia_bvh_error e;
    if (argc != 4 && !(argc == 6 && !strcmp(argv[4], "--origin"))) {
        fprintf(stderr, "usage: eval_recover TRUTH.bvh RECOVERED.bvh JOINT[,JOINT...] [--origin JOINT|none]\n");
        return 2;
    }
    if (!load(argv[1], &st, &tt, &lt, &at, &mt) || !load(argv[2], &sr, &tr, &lr, &ar, &mr)) return 1;
    if (argc == 6) {
        if (!strcmp(argv[5], "none")) origin = -1;
        else {
            for (origin = 0; origin < st.njoints && strcmp(st.j[origin].name, argv[5]); origin++) {}
            if (origin == st.njoints) { fprintf(stderr, "eval_recover: --origin: no joint '%s'\n", argv[5]); return 1; }
        }
    }
    if (ia_skeleton_mismatch(&st, &sr) >= 0 || st.nframes != sr.nframes) {
        fprintf(stderr, "eval_recover: the two files differ in skeleton or frame count\n");
        return 1;
    }
    memset(named, 0, sizeof named);
    {
        char *list = argv[3], *p;
        for (p = strtok(list, ","); p; p = strtok(NULL, ",")) {
            int found = 0;
            for (j = 0; j < st.njoints; j++)
                if (!strcmp(st.j[j].name, p)) { named[j] = 1; found = 1; }
            if (!found) { fprintf(stderr, "eval_recover: no joint '%s'\n", p); return 1; }
        }
    }
    for (j = 0; j < st.njoints; j++) {
        int a = st.j[j].parent, in = 0;
        for (; a >= 0; a = st.j[a].parent) in |= named[a];
        sel[j] = (uint8_t)in;
        nsel += in;
    }
    n = st.nframes;
    vt = (ia_fix *)calloc((size_t)st.nchannels + 1, sizeof *vt);
    vr = (ia_fix *)calloc((size_t)st.nchannels + 1, sizeof *vr);
    pt = (double *)calloc((size_t)n * nsel * 3 + 1, sizeof *pt);
    pr = (double *)calloc((size_t)n * nsel * 3 + 1, sizeof *pr);
    if (!vt || !vr || !pt || !pr || !nsel || n < 3) { fprintf(stderr, "eval_recover: nothing to score\n"); return 1; }
    ia_bvh_reader_init(&rt, tt, lt, at, mt);
    ia_bvh_reader_init(&rr, tr, lr, ar, mr);
    for (f = 0; f < n; f++) {
        int c = 0, w;
        if (ia_bvh_next_frame(&rt, &st, vt, &e) != IA_OK || ia_bvh_next_frame(&rr, &sr, vr, &e) != IA_OK) {
            fprintf(stderr, "eval_recover: frame %d unreadable: %s\n", f, e.msg);
            return 1;
        }
        for (w = 0; w < 2; w++) {
            double *dst = (w ? pr : pt) + (size_t)f * nsel * 3;
            ia_pose_from_channels(&st, w ? vr : vt, &pose);
            ia_fk(&st, &pose, world);
            if (origin >= 0) orot[w] = world[origin].r;
            if (!w && f == 0) {
                ia_posevec_layout l;
                ia_posevec_layout_default(&st, INVANIM_KL_MAX_DIM, &l);
                height = ia_fix_to_double(ia_posevec_size(&st, &l, world));
            }
            for (j = 0, c = 0; j < st.njoints; j++) {
                if (!sel[j]) continue;
                dst[3 * c] = ia_fix_to_double(world[j].t.x) - (origin < 0 ? 0 : ia_fix_to_double(world[origin].t.x));
                dst[3 * c + 1] = ia_fix_to_double(world[j].t.y) - (origin < 0 ? 0 : ia_fix_to_double(world[origin].t.y));
                dst[3 * c + 2] = ia_fix_to_double(world[j].t.z) - (origin < 0 ? 0 : ia_fix_to_double(world[origin].t.z));
                c++;
            }
        }
        if (origin >= 0) {
            ia_rot3 rt, d;
            ia_rot3_transpose(&orot[0], &rt);
            ia_rot3_mul(&rt, &orot[1], &d);
            {
                ia_vec3 v = ia_rot3_to_rotvec(&d);
                double x = ia_fix_to_double(v.x), y = ia_fix_to_double(v.y), z = ia_fix_to_double(v.z);
                turn += sqrt(x * x + y * y + z * z) * 180 / 3.14159265358979323846;
            }
        }
    }
    for (f = 0; f < n; f++)
        for (j = 0; j < nsel; j++) {
            const double *a = pt + ((size_t)f * nsel + j) * 3, *b = pr + ((size_t)f * nsel + j) * 3;
            err += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
            if (f >= 1 && f + 1 < n) {
                int w;
                for (w = 0; w < 2; w++) {
                    const double *p = (w ? pr : pt) + ((size_t)f * nsel + j) * 3;
                    double d0 = p[-3 * nsel] - 2 * p[0] + p[3 * nsel];
                    double d1 = p[1 - 3 * nsel] - 2 * p[1] + p[1 + 3 * nsel];
                    double d2 = p[2 - 3 * nsel] - 2 * p[2] + p[2 + 3 * nsel];
                    *(w ? &jit : &tjit) += sqrt(d0 * d0 + d1 * d1 + d2 * d2);
                }
            }
        }
    err /= (double)n * nsel;
    jit /= (double)(n - 2) * nsel;
    tjit /= (double)(n - 2) * nsel;
    printf("error %.3f height %.2f jitter %.4f truth_jitter %.4f ratio %.3f", 100 * err / height, height, jit, tjit,
           tjit > 0 ? jit / tjit : 0);
    if (origin >= 0) printf(" turn %.1f", turn / n);
    printf("\n");
    free(vt); free(vr); free(pt); free(pr); free(tt); free(tr);
    return 0;
}
