/*
 * tests/bench_fk.c - forward kinematics speed: decode every MOTION row of a
 * BVH file into a pose and run FK, N times over; prints frames per second
 * (and, under callgrind, the instructions per frame follow from the total).
 * Usage: bench_fk FILE.bvh [REPEAT]
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "invanim.h"

static ia_fix values[6 * INVANIM_MAX_JOINTS];
static ia_pose pose;
static ia_xform world[INVANIM_MAX_JOINTS];
static ia_skeleton sk;

int main(int argc, char **argv)
{
    FILE *f;
    char *text;
    long len;
    size_t motion_at;
    int motion_line, r, repeat = argc > 2 ? atoi(argv[2]) : 20, frames = 0, i;
    ia_bvh_error err;
    ia_fix (*rows)[6 * INVANIM_MAX_JOINTS];
    struct timespec t0, t1;
    double s, check = 0;
    if (argc < 2 || !(f = fopen(argv[1], "rb"))) {
        fprintf(stderr, "usage: bench_fk FILE.bvh [REPEAT]\n");
        return 2;
    }
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    text = (char *)malloc((size_t)len + 1);
    if (!text || fread(text, 1, (size_t)len, f) != (size_t)len) return 1;
    fclose(f);
    if (ia_bvh_parse(text, (size_t)len, &sk, &motion_at, &motion_line, &err) != IA_OK) {
        fprintf(stderr, "%s:%d: %s\n", argv[1], err.line, err.msg);
        return 1;
    }
    rows = malloc(sizeof *rows * (size_t)(sk.nframes ? sk.nframes : 1));
    {
        ia_bvh_reader rd;
        ia_bvh_reader_init(&rd, text, (size_t)len, motion_at, motion_line);
        while (frames < sk.nframes && ia_bvh_next_frame(&rd, &sk, rows[frames], &err) == IA_OK) frames++;
    }
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (r = 0; r < repeat; r++)
        for (i = 0; i < frames; i++) {
            ia_pose_from_channels(&sk, rows[i], &pose);
            ia_fk(&sk, &pose, world);
            check += ia_fix_to_double(world[sk.njoints - 1].t.y);
        }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    s = (double)(t1.tv_sec - t0.tv_sec) + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-9;
    printf("bench_fk: %s: %d nodes, %d channels, %d frames x %d: %.0f frames/s (%.2f us per frame: "
           "channels to pose + FK)  [checksum %.3f]\n",
           argv[1], sk.njoints, sk.nchannels, frames, repeat, frames * (double)repeat / s,
           s * 1e6 / (frames * (double)repeat), check);
    (void)values;
    free(rows);
    free(text);
    return 0;
}
