/*
 * tests/dtw_baseline.c - the DTW baseline of issue 6's Bandai benchmark:
 * 1-nearest-neighbour over training clips, dynamic time warping on each
 * frame's joint rotations (every rotation channel of the BVH, degrees, as
 * the file has them), symmetric steps (diagonal counted twice), Euclidean
 * local cost, the total over N + M, no band.
 *
 *   dtw_baseline TRAIN.bvh:LABEL ... -- TEST.bvh:LABEL ...
 * prints `FILE TRUE PREDICTED distance` per test clip and the accuracy.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"
#include "slurp.h"


typedef struct clip { char label[64]; int n, d; double *x; } clip;

static int load(const char *arg, clip *c)
{
    static ia_skeleton s;
    char path[1024];
    const char *colon = strrchr(arg, ':');
    size_t len, at;
    int line, f, j, k;
    char *text;
    ia_bvh_error err;
    ia_bvh_reader rd;
    ia_fix vals[6 * INVANIM_MAX_JOINTS];
    if (!colon) return 0;
    snprintf(path, sizeof path, "%.*s", (int)(colon - arg), arg);
    snprintf(c->label, sizeof c->label, "%s", colon + 1);
    text = ia_t_slurp(path, &len);
    if (!text || ia_bvh_parse(text, len, &s, &at, &line, &err) != IA_OK) { free(text); return 0; }
    c->d = 0;
    for (j = 0; j < s.njoints; j++)
        for (k = 0; k < s.j[j].nchannels; k++) c->d += s.j[j].channel[k] >= IA_CH_XROT;
    c->n = s.nframes;
    c->x = (double *)malloc(sizeof(double) * (size_t)c->n * (size_t)c->d);
    ia_bvh_reader_init(&rd, text, len, at, line);
    for (f = 0; f < c->n; f++) {
        int q = 0;
        if (ia_bvh_next_frame(&rd, &s, vals, &err) != IA_OK) { free(text); return 0; }
        for (j = 0; j < s.njoints; j++)
            for (k = 0; k < s.j[j].nchannels; k++)
                if (s.j[j].channel[k] >= IA_CH_XROT) c->x[(size_t)f * c->d + q++] = ia_fix_to_double(vals[s.j[j].first_channel + k]);
    }
    free(text);
    return 1;
}

static double dtw(const clip *a, const clip *b)
{
    double *g = (double *)malloc(sizeof(double) * (size_t)(a->n + 1) * (size_t)(b->n + 1)), r;
    int i, j, k, W = b->n + 1;
    for (i = 0; i <= a->n; i++)
        for (j = 0; j <= b->n; j++) g[i * W + j] = 1e300;
    for (i = 1; i <= a->n; i++)
        for (j = 1; j <= b->n; j++) {
            double c = 0, v;
            for (k = 0; k < a->d; k++) {
                double e = a->x[(size_t)(i - 1) * a->d + k] - b->x[(size_t)(j - 1) * b->d + k];
                c += e * e;
            }
            c = sqrt(c);
            if (i == 1 && j == 1) { g[i * W + j] = 2 * c; continue; }
            v = g[(i - 1) * W + j] + c;
            if (g[(i - 1) * W + j - 1] + 2 * c < v) v = g[(i - 1) * W + j - 1] + 2 * c;
            if (g[i * W + j - 1] + c < v) v = g[i * W + j - 1] + c;
            g[i * W + j] = v;
        }
    r = g[a->n * W + b->n] / (a->n + b->n);
    free(g);
    return r;
}

int main(int argc, char **argv)
{
    static clip tr[256], te[256];
    int ntr = 0, nte = 0, i, j, side = 0, ok = 0;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--")) { side = 1; continue; }
        if (side ? nte >= 256 : ntr >= 256) break;
        if (!load(argv[i], side ? &te[nte] : &tr[ntr])) { fprintf(stderr, "dtw_baseline: cannot read %s\n", argv[i]); return 1; }
        if (side) nte++; else ntr++;
    }
    for (i = 0; i < nte; i++) {
        double best = 1e300;
        int bj = 0;
        for (j = 0; j < ntr; j++) {
            double d = tr[j].d == te[i].d ? dtw(&te[i], &tr[j]) : 1e300;
            if (d < best) { best = d; bj = j; }
        }
        ok += !strcmp(tr[bj].label, te[i].label);
        printf("%s %s %.4f\n", te[i].label, tr[bj].label, best);
    }
    printf("dtw_baseline: %d of %d correct (%.1f%%)\n", ok, nte, nte ? 100.0 * ok / nte : 0);
    return 0;
}
