/*
 * tests/bench_dollar.c - the $1 unistroke logs (Wobbrock et al., UIST
 * 2007; ../shared/data/strokes/dollar1: 10 subjects x 16 gestures x 10
 * repetitions, "medium" speed), user-dependent: per subject and per random
 * draw, E repetitions of each gesture are the templates and every other
 * one is tested.  Side by side in one run: the core's recogniser
 * (ia_rec_prepare + ia_rec_match, fixed point or float by build) and the
 * plain nearest-template baseline (64 points by arc length, centred,
 * scaled by the larger bounding-box side, mean Euclidean distance, no
 * rotation search), in double here.
 *
 *   bench_dollar [DATA_DIR] [--draws N] [--subjects N]
 * Prints accuracy with E = 1 and E = 3 for both; exits 0 (skips) when the
 * data is absent.
 */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"

#define NG 16
#define NR 10
#define NS (NG * NR)

static const char *gestures[NG] = {"arrow", "caret", "check", "circle", "delete_mark", "left_curly_brace",
                                   "left_sq_bracket", "pigtail", "question_mark", "rectangle",
                                   "right_curly_brace", "right_sq_bracket", "star", "triangle", "v", "x"};

typedef struct stroke { int n; double *xy; } stroke;

static int read_stroke(const char *path, stroke *s)
{
    FILE *f = fopen(path, "rb");
    static char buf[1 << 20];
    size_t n;
    char *p;
    int cap = 0;
    if (!f) return 0;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    s->n = 0;
    s->xy = NULL;
    for (p = strstr(buf, "<Point"); p; p = strstr(p + 1, "<Point")) {
        char *x = strstr(p, "X=\""), *y = strstr(p, "Y=\"");
        if (!x || !y) break;
        if (s->n == cap) { cap = cap ? cap * 2 : 128; s->xy = (double *)realloc(s->xy, sizeof(double) * 2 * (size_t)cap); }
        s->xy[2 * s->n] = atof(x + 3);
        s->xy[2 * s->n + 1] = atof(y + 3);
        s->n++;
    }
    return s->n > 0;
}

/* the baseline's features: 64 points, centred, / max(w, h) */
static void baseline_feat(const stroke *s, double *out)
{
    double total = 0, acc = 0, step, cx = 0, cy = 0, x0 = 1e30, x1 = -1e30, y0 = 1e30, y1 = -1e30, sc;
    int i, k = 1;
    for (i = 1; i < s->n; i++) total += hypot(s->xy[2 * i] - s->xy[2 * i - 2], s->xy[2 * i + 1] - s->xy[2 * i - 1]);
    step = total / 63;
    out[0] = s->xy[0]; out[1] = s->xy[1];
    for (i = 1; i < s->n && k < 63; i++) {
        double len = hypot(s->xy[2 * i] - s->xy[2 * i - 2], s->xy[2 * i + 1] - s->xy[2 * i - 1]);
        while (k < 63 && step * k <= acc + len) {
            double f = len > 0 ? (step * k - acc) / len : 0;
            out[2 * k] = s->xy[2 * i - 2] + f * (s->xy[2 * i] - s->xy[2 * i - 2]);
            out[2 * k + 1] = s->xy[2 * i - 1] + f * (s->xy[2 * i + 1] - s->xy[2 * i - 1]);
            k++;
        }
        acc += len;
    }
    for (; k < 64; k++) { out[2 * k] = s->xy[2 * s->n - 2]; out[2 * k + 1] = s->xy[2 * s->n - 1]; }
    for (i = 0; i < 64; i++) { cx += out[2 * i] / 64; cy += out[2 * i + 1] / 64; }
    for (i = 0; i < 64; i++) {
        out[2 * i] -= cx; out[2 * i + 1] -= cy;
        x0 = fmin(x0, out[2 * i]); x1 = fmax(x1, out[2 * i]);
        y0 = fmin(y0, out[2 * i + 1]); y1 = fmax(y1, out[2 * i + 1]);
    }
    sc = fmax(fmax(x1 - x0, y1 - y0), 1e-9);
    for (i = 0; i < 128; i++) out[i] /= sc;
}

static unsigned long long rng = 88172645463325252ULL;
static unsigned rnd(unsigned n) { rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17; return (unsigned)(rng % n); }

/* accuracy over draws: D[test][templ] distances of one subject */
static double evaluate(const double *D, int e, int draws, long *tests)
{
    int d, g, ok = 0, total = 0;
    for (d = 0; d < draws; d++) {
        int perm[NG][NR], r, i;
        for (g = 0; g < NG; g++) {
            for (r = 0; r < NR; r++) perm[g][r] = g * NR + r;
            for (r = NR - 1; r > 0; r--) { int j = (int)rnd((unsigned)r + 1), t = perm[g][r]; perm[g][r] = perm[g][j]; perm[g][j] = t; }
        }
        for (g = 0; g < NG; g++)
            for (r = e; r < NR; r++) {
                int t = perm[g][r], best = -1, c;
                double bd = 1e300;
                for (c = 0; c < NG; c++)
                    for (i = 0; i < e; i++) {
                        double v = D[t * NS + perm[c][i]];
                        if (v < bd) { bd = v; best = c; }
                    }
                ok += best == g;
                total++;
            }
    }
    *tests += total;
    return (double)ok / total;
}

int main(int argc, char **argv)
{
    const char *dir = "../shared/data/strokes/dollar1";
    int draws = 100, nsub = 10, s, i, j, g, r, a;
    static stroke st[NS];
    static ia_rec_traj tr[NS];
    static double bf[NS][128], Dm[NS * NS], Db[NS * NS], Dd[NS * NS];
    static ia_traj tt[NS];
    double acc[3][2] = {{0, 0}, {0, 0}, {0, 0}}, worst1 = 1;
    long tests = 0;
    int used = 0;
    ia_match_params mp;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--draws") && a + 1 < argc) draws = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--subjects") && a + 1 < argc) nsub = atoi(argv[++a]);
        else dir = argv[a];
    }
    ia_match_default_params(&mp);
    for (s = 2; s < 12 && used < nsub; s++) {
        char path[1024];
        int missing = 0;
        for (g = 0; g < NG && !missing; g++)
            for (r = 0; r < NR; r++) {
                snprintf(path, sizeof path, "%s/s%02d/medium/%s%02d.xml", dir, s, gestures[g], r + 1);
                if (!read_stroke(path, &st[g * NR + r])) { missing = 1; break; }
            }
        if (missing) {
            if (!used && s == 2) { printf("bench_dollar: skipped: no $1 logs under %s\n", dir); return 0; }
            continue;
        }
        for (i = 0; i < NS; i++) {
            static ia_fix pts[2 * 4096];
            int n = st[i].n > 4096 ? 4096 : st[i].n;
            for (j = 0; j < 2 * n; j++) pts[j] = ia_fix_from_double(st[i].xy[j]);
            if (ia_rec_prepare(pts, n, 2, &mp, &tr[i]) != IA_OK) { fprintf(stderr, "prepare failed\n"); return 1; }
            baseline_feat(&st[i], bf[i]);
            /* the DTW nearest template: the same prepared points, no directions */
            tt[i].n = tr[i].n;
            tt[i].dim = 2;
            for (j = 0; j < tr[i].n; j++) { tt[i].p[j][0] = tr[i].p[j][0]; tt[i].p[j][1] = tr[i].p[j][1]; }
        }
        for (i = 0; i < NS; i++)
            for (j = 0; j < NS; j++) {
                double e = 0;
                int k;
                Dm[i * NS + j] = ia_fix_to_double(ia_rec_match(&tr[i], &tr[j], &mp));
                Dd[i * NS + j] = ia_fix_to_double(ia_traj_dtw(&tt[i], &tt[j], -1));
                for (k = 0; k < 64; k++) e += hypot(bf[i][2 * k] - bf[j][2 * k], bf[i][2 * k + 1] - bf[j][2 * k + 1]);
                Db[i * NS + j] = e / 64;
            }
        {
            unsigned long long save = rng;
            double m1 = evaluate(Dm, 1, draws, &tests), m3, b1, b3;
            m3 = evaluate(Dm, 3, draws, &tests);
            rng = save; /* the same draws for the baseline */
            b1 = evaluate(Db, 1, draws, &tests);
            b3 = evaluate(Db, 3, draws, &tests);
            rng = save;
            acc[2][0] += evaluate(Dd, 1, draws, &tests);
            acc[2][1] += evaluate(Dd, 3, draws, &tests);
            acc[0][0] += m1; acc[0][1] += m3; acc[1][0] += b1; acc[1][1] += b3;
            if (m1 < worst1) worst1 = m1;
            printf("s%02d  invanim E=1 %.2f%% E=3 %.2f%%   baseline E=1 %.2f%% E=3 %.2f%%\n", s, 100 * m1, 100 * m3,
                   100 * b1, 100 * b3);
        }
        used++;
        for (i = 0; i < NS; i++) free(st[i].xy);
    }
    printf("$1 logs, %d subjects x %d draws, user-dependent (%s build):\n", used, draws,
#ifdef INVANIM_FLOAT
           "float"
#else
           "fixed"
#endif
    );
    printf("  invanim (%d points, band %d, direction weight %.3f): E=1 %.2f%%  E=3 %.2f%%  (worst subject E=1 %.2f%%)\n",
           mp.points, mp.band, ia_fix_to_double(mp.dir_weight), 100 * acc[0][0] / used, 100 * acc[0][1] / used,
           100 * worst1);
    printf("  baseline (64 points, centred, bbox-scaled, mean Euclidean): E=1 %.2f%%  E=3 %.2f%%\n",
           100 * acc[1][0] / used, 100 * acc[1][1] / used);
    printf("  DTW nearest template (ia_traj_dtw, the same 32 points, no band): E=1 %.2f%%  E=3 %.2f%%\n",
           100 * acc[2][0] / used, 100 * acc[2][1] / used);
    printf("  targets: E=1 >= 99.3%%, E=3 >= 99.7%%: %s\n",
           acc[0][0] / used >= 0.993 && acc[0][1] / used >= 0.997 ? "met" : "NOT met");
    return 0;
}
