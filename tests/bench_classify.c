/*
 * tests/bench_classify.c - the cost of classifying one 200-frame pose clip
 * on a small board: everything from the poses on (pose vectors against the
 * model's references, projection on the KL axes, motion channels from the
 * pelvis's heading and position, resampling and the elastic match against
 * every template) in static memory, in classify_clip(), which
 * `make bench-recognise` counts with callgrind (--toggle-collect).
 *
 *   bench_classify MODEL CLIP.bvh [FRAMES]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"
#include "slurp.h"

#define MAXF 400
static ia_rec_model model;
static ia_skeleton skel;
static ia_pose poses[MAXF];
/* what a board keeps while a clip is under way */
static ia_posevec_layout layout;
static ia_fix traj[MAXF][INVANIM_TRAJ_MAX_DIM];
static ia_fix heading[MAXF];
static ia_vec3 pelvis[MAXF];
static ia_rec_traj prepared;


/* The pelvis's world position: its chain of transforms only. */
static ia_vec3 pelvis_position(const ia_pose *p, int pelvis)
{
    int chain[INVANIM_MAX_JOINTS], nc = 0, a;
    ia_rot3 r;
    ia_vec3 t = ia_vec3_make(0, 0, 0);
    for (a = pelvis; a >= 0; a = skel.j[a].parent) chain[nc++] = a;
    ia_rot3_identity(&r);
    while (nc) {
        int j = chain[--nc];
        t = ia_vec3_add(t, ia_rot3_apply(&r, p->pos[j]));
        ia_rot3_mul(&r, &p->rot[j], &r);
    }
    return t;
}

__attribute__((noinline)) int classify_clip(int n, ia_rec_result *res)
{
    int f, axes = model.dim - 2 * model.motion;
    ia_fix v[INVANIM_KL_MAX_DIM];
    for (f = 0; f < n; f++) {
        ia_rot3 rot[INVANIM_REC_MAX_POSE_JOINTS];
        int j;
        ia_posevec_rotations(&skel, &layout, &poses[f], rot, &heading[f]);
        for (j = 0; j < layout.njoints; j++) {
            ia_rot3 rt, t;
            ia_vec3 r;
            ia_rot3_transpose(&layout.ref[j], &rt);
            ia_rot3_mul(&rt, &rot[j], &t);
            r = ia_rot3_to_rotvec(&t);
            v[3 * j] = r.x; v[3 * j + 1] = r.y; v[3 * j + 2] = r.z;
        }
        ia_kl_project(&model.kl, v, axes, traj[f]);
        pelvis[f] = pelvis_position(&poses[f], layout.pelvis);
    }
    if (model.motion) ia_rec_motion_channels(&model, heading, pelvis, n, &traj[0][axes], INVANIM_TRAJ_MAX_DIM);
    /* rows of model.dim for the resampler */
    for (f = 0; f < n; f++) memmove(&traj[0][0] + (size_t)f * model.dim, traj[f], sizeof(ia_fix) * (size_t)model.dim);
    if (ia_rec_prepare(&traj[0][0], n, model.dim, &model.match, &prepared) != IA_OK) return 0;
    return ia_rec_classify(&model, &prepared, res) == IA_OK;
}

int main(int argc, char **argv)
{
    size_t len, at;
    int line = 0, f, n = 200;
    char *text;
    ia_bvh_error err;
    ia_bvh_reader rd;
    static ia_fix vals[6 * INVANIM_MAX_JOINTS];
    ia_rec_result r;
    if (argc < 3) { fprintf(stderr, "usage: bench_classify MODEL CLIP.bvh [FRAMES]\n"); return 2; }
    if (argc > 3) n = atoi(argv[3]);
    if (n < 2 || n > MAXF) return 2;
    text = ia_t_slurp(argv[1], &len);
    if (!text || ia_rec_model_parse(text, len, &model, &line) != IA_OK || model.kind != IA_REC_POSES) {
        fprintf(stderr, "bench_classify: %s: not a pose model (line %d)\n", argv[1], line);
        return 1;
    }
    free(text);
    text = ia_t_slurp(argv[2], &len);
    if (!text || ia_bvh_parse(text, len, &skel, &at, &line, &err) != IA_OK || skel.nframes < n ||
        ia_rec_pose_layout(&model, &skel, &layout) != IA_OK) {
        fprintf(stderr, "bench_classify: %s: unreadable, shorter than %d frames, or not the model's skeleton\n", argv[2], n);
        return 1;
    }
    ia_bvh_reader_init(&rd, text, len, at, line);
    for (f = 0; f < n; f++) {
        if (ia_bvh_next_frame(&rd, &skel, vals, &err) != IA_OK) return 1;
        ia_pose_from_channels(&skel, vals, &poses[f]);
    }
    free(text);
    if (!classify_clip(n, &r)) { fprintf(stderr, "bench_classify: classification failed\n"); return 1; }
    printf("bench_classify: %d frames -> %s (score %.6f)\n", n, r.cls < 0 ? "none" : model.label[r.cls],
           ia_fix_to_double(r.score));
    printf("bench_classify: static RAM: model %zu bytes (capacities: %d classes, %d templates, %d values; this "
           "model uses %zu bytes of templates), clip state %zu bytes (%d frames), layout %zu, prepared trajectory %zu\n",
           sizeof model, INVANIM_REC_MAX_CLASSES, INVANIM_REC_MAX_TEMPLATES, INVANIM_REC_MAX_VALUES,
           (size_t)model.ntempl * (size_t)model.match.points * (size_t)model.dim * 2 * sizeof(ia_fix),
           (size_t)n * (INVANIM_TRAJ_MAX_DIM * sizeof(ia_fix) + sizeof(ia_fix) + sizeof(ia_vec3)), n, sizeof layout,
           sizeof prepared);
    return 0;
}
