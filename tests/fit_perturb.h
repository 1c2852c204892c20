/* tests/fit_perturb.h - the fitting bench's random draws, shared by
 * test_fit.c and test_fit_prior.c: a deterministic generator (the same
 * sequence in the fixed and float builds) and the initial pose's
 * perturbation (every rotation 10-15 degrees off about a random axis, the
 * root moved by 5% of the body's height), and the work area the fits
 * share (need_work grows it), for test_fit_turns.c too. */
#ifndef IA_TESTS_FIT_PERTURB_H
#define IA_TESTS_FIT_PERTURB_H
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include "invanim.h"

static uint64_t lcg_s = 0x9E3779B97F4A7C15ull;
static uint32_t rnd32(void)
{
    lcg_s = lcg_s * 6364136223846793005ull + 1442695040888963407ull;
    return (uint32_t)(lcg_s >> 32);
}
static double rnd01(void) { return (rnd32() + 0.5) / 4294967296.0; }
static double gauss(void) { return sqrt(-2.0 * log(rnd01())) * cos(6.283185307179586 * rnd01()); }

static void perturb_init(ia_pose *init, const ia_skeleton *s, double height)
{
    int i, j;
    for (j = 0; j < s->njoints; j++) {
        double ax[3], n2 = 0, ang = (10.0 + 5.0 * rnd01()) * 3.14159265358979 / 180.0;
        ia_vec3 dt = ia_vec3_make(0, 0, 0), w = ia_vec3_make(0, 0, 0);
        if (!s->j[j].has_rot && j) continue;
        do {
            for (i = 0; i < 3; i++) ax[i] = 2 * rnd01() - 1;
            n2 = ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2];
        } while (n2 > 1 || n2 < 1e-3);
        n2 = sqrt(n2);
        if (j == 0) {
            double d[3], m = 0;
            for (i = 0; i < 3; i++) { d[i] = 2 * rnd01() - 1; m += d[i] * d[i]; }
            m = 0.05 * height / sqrt(m);
            dt = ia_vec3_make(ia_fix_from_double(d[0] * m), ia_fix_from_double(d[1] * m),
                              ia_fix_from_double(d[2] * m));
        }
        if (s->j[j].has_rot)
            w = ia_vec3_make(ia_fix_from_double(ax[0] / n2 * ang), ia_fix_from_double(ax[1] / n2 * ang),
                             ia_fix_from_double(ax[2] / n2 * ang));
        ia_pose_apply_increment(init, j, w, dt);
    }
}

static unsigned char *work;
static size_t work_cap;
static void need_work(size_t n)
{
    if (n > work_cap) {
        free(work);
        work = (unsigned char *)malloc(n);
        work_cap = n;
    }
}

#endif
