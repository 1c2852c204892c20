/*
 * make_routine -o OUT.bvh [--blend K] CLIP1.bvh CLIP2.bvh ...
 *
 * A routine: the clips played one after another as one BVH motion.  Each
 * clip after the first is moved on the floor and turned about +Y so its
 * first frame's pelvis stands where the previous clip's last frame's
 * pelvis stands and faces where it faces (the pelvis and its heading as
 * ia_prim_features defines them), and K frames (default 8) interpolating
 * from that last pose to the moved first pose (ia_pose_interpolate:
 * slerped rotations, linear translations) are put between them.  All clips
 * must share the first clip's hierarchy (the same node names and parents;
 * the first clip's OFFSETs are written).
 *
 * Prints one line per join, `join FRAME`, FRAME the middle of the blend
 * (the true cut between the two clips), and `frames N` last.  Used by
 * tests/bench_routines.sh.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "invanim.h"
#include "slurp.h"


static ia_skeleton s0, s1;
static ia_prim_body body;

/* The pelvis's horizontal position and heading of a pose. */
static void placement(const ia_skeleton *s, const ia_pose *p, ia_vec3 *pos, ia_fix *yaw)
{
    static ia_xform world[INVANIM_MAX_JOINTS];
    static ia_fix feat[INVANIM_PRIM_MAX_DIM];
    ia_fk(s, p, world);
    *yaw = ia_prim_features(&body, world, NULL, feat);
    *pos = world[body.pelvis].t;
    pos->y = 0;
}

int main(int argc, char **argv)
{
    const char *outp = NULL;
    int blend = 8, i, c, nclip = 0, nout = 0, cap = 0, j;
    const char **clip = (const char **)calloc((size_t)argc + 1, sizeof *clip);
    ia_pose *out = NULL; /* every output frame's pose */
    ia_fix *values = NULL, *prev = NULL;
    char tmp[4200], *buf = NULL;
    FILE *f;
    size_t need, k;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) outp = argv[++i];
        else if (!strcmp(argv[i], "--blend") && i + 1 < argc) blend = atoi(argv[++i]);
        else clip[nclip++] = argv[i];
    }
    if (!outp || nclip < 1 || blend < 0 || blend > 1000 || strlen(outp) > 4000) {
        fprintf(stderr, "usage: make_routine -o OUT.bvh [--blend K] CLIP.bvh ...\n");
        return 2;
    }
    for (c = 0; c < nclip; c++) {
        ia_skeleton *s = c ? &s1 : &s0;
        size_t len, motion_at;
        int motion_line, first = 1;
        ia_bvh_error err;
        ia_bvh_reader rd;
        ia_status st;
        ia_rot3 turn;
        ia_vec3 from = {0, 0, 0}, to = {0, 0, 0};
        char *text = ia_t_slurp(clip[c], &len);
        if (!text) {
            fprintf(stderr, "make_routine: %s: %s\n", clip[c], strerror(errno));
            return 1;
        }
        if ((st = ia_bvh_parse(text, len, s, &motion_at, &motion_line, &err)) != IA_OK) {
            fprintf(stderr, "make_routine: %s:%d: %s\n", clip[c], err.line, err.msg);
            return 1;
        }
        if (c == 0) {
            if (ia_prim_body_init(&body, s) != IA_OK) {
                fprintf(stderr, "make_routine: %s: unusable skeleton\n", clip[c]);
                return 1;
            }
            values = (ia_fix *)calloc((size_t)s->nchannels + 1, sizeof *values);
            prev = (ia_fix *)calloc((size_t)s->nchannels + 1, sizeof *prev);
            if (!values || !prev) return 1;
        } else {
            ia_prim_body b1;
            if (ia_prim_body_init(&b1, s) != IA_OK || b1.signature != body.signature ||
                s->nchannels != s0.nchannels) {
                fprintf(stderr, "make_routine: %s: another hierarchy than %s's\n", clip[c], clip[0]);
                return 1;
            }
        }
        ia_rot3_identity(&turn);
        ia_bvh_reader_init(&rd, text, len, motion_at, motion_line);
        for (;;) {
            ia_pose p;
            st = ia_bvh_next_frame(&rd, s, values, &err);
            if (st == IA_ERR_EOF) break;
            if (st) {
                fprintf(stderr, "make_routine: %s:%d: %s\n", clip[c], err.line, err.msg);
                return 1;
            }
            ia_pose_from_channels(s, values, &p);
            if (first && nout > 0) {
                /* Place this clip where the last one ended, then blend. */
                ia_vec3 pb, pa;
                ia_fix yb, ya;
                ia_pose moved;
                placement(s, &p, &pb, &yb);
                placement(&s0, &out[nout - 1], &pa, &ya);
                ia_rot3_from_rotvec(&turn, ia_vec3_make(0, ia_fix_sub(ya, yb), 0));
                from = pb;
                to = pa;
                moved = p;
                ia_rot3_mul(&turn, &p.rot[0], &moved.rot[0]);
                moved.pos[0] = ia_vec3_add(ia_rot3_apply(&turn, ia_vec3_sub(p.pos[0], from)), to);
                if (nout + blend + 1 > cap) {
                    cap = (nout + blend + 1) * 2;
                    out = (ia_pose *)realloc(out, (size_t)cap * sizeof *out);
                    if (!out) return 1;
                }
                for (j = 1; j <= blend; j++) {
                    ia_pose_interpolate(&s0, &out[nout - 1], &moved,
                                        ia_fix_from_ratio(j, blend + 1), &out[nout]);
                    nout++;
                }
                printf("join %d\n", nout - blend + blend / 2);
            }
            if (nout > 0 && c > 0) {
                ia_rot3 r0 = p.rot[0];
                ia_rot3_mul(&turn, &r0, &p.rot[0]);
                ia_rot3_orthonormalize(&p.rot[0]);
                p.pos[0] = ia_vec3_add(ia_rot3_apply(&turn, ia_vec3_sub(p.pos[0], from)), to);
            }
            first = 0;
            if (nout + 1 > cap) {
                cap = (nout + 1) * 2;
                out = (ia_pose *)realloc(out, (size_t)cap * sizeof *out);
                if (!out) return 1;
            }
            out[nout++] = p;
        }
        free(text);
    }
    /* Write: hierarchy of the first clip, rows continuous in angle. */
    sprintf(tmp, "%s.tmp%ld", outp, (long)getpid());
    f = fopen(tmp, "wb");
    if (!f) {
        fprintf(stderr, "make_routine: %s: %s\n", tmp, strerror(errno));
        return 1;
    }
    need = ia_bvh_write_hierarchy(&s0, nout, NULL, 0) + 1;
    buf = (char *)malloc(need > 65536 ? need : 65536);
    if (!buf) return 1;
    ia_bvh_write_hierarchy(&s0, nout, buf, need);
    fputs(buf, f);
    for (i = 0; i < nout; i++) {
        ia_pose_to_channels(&s0, &out[i], i ? prev : NULL, values);
        k = ia_bvh_write_frame(&s0, values, NULL, 0) + 1;
        if (k > 65536) { buf = (char *)realloc(buf, k); if (!buf) return 1; }
        ia_bvh_write_frame(&s0, values, buf, k);
        fputs(buf, f);
        memcpy(prev, values, (size_t)s0.nchannels * sizeof *prev);
    }
    if (ferror(f) || fclose(f) != 0 || rename(tmp, outp) != 0) {
        fprintf(stderr, "make_routine: %s: write error\n", outp);
        remove(tmp);
        return 1;
    }
    printf("frames %d\n", nout);
    free(buf);
    free(out);
    free(values);
    free(prev);
    free(clip);
    return 0;
}
