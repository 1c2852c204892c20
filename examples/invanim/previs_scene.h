/*
 * previs_scene.h - what invanim previs does around the core's calls, shared
 * by the CLI (examples/invanim/previs.c) and the studio's wasm build
 * (examples/studio/studio.c), so both place the actors, take their
 * velocities and draw the floor grid with the very same double arithmetic:
 * the same report, cameras and frames of the cut, byte for byte.  Static
 * functions; PV_FLOOR and PV_FABS default to libm's floor and fabs (the
 * studio, with no C library, gives the compiler's builtins: the same
 * correctly rounded operations).
 */
#ifndef PREVIS_SCENE_H
#define PREVIS_SCENE_H
#include <stdint.h>

#include "invanim.h"

#ifndef PV_FLOOR
#include <math.h>
#define PV_FLOOR floor
#define PV_FABS fabs
#endif

typedef struct pv_actor {
    ia_skeleton s;
    ia_body_shape shape;
    ia_previs_body body;
    ia_xform place;
    ia_xform *world; /* nframes x njoints, the motion's own */
    int nframes;
    double fps;
} pv_actor;

/* ---- the floor grid ---- */
static void draw_line(uint8_t *img, int w, int h, double x0, double y0, double x1, double y1, int gray)
{
    double dx = x1 - x0, dy = y1 - y0, len = PV_FABS(dx) > PV_FABS(dy) ? PV_FABS(dx) : PV_FABS(dy);
    int n = (int)len + 1, i;
    if (len > 8 * (w + h)) return;
    for (i = 0; i <= n; i++) {
        int x = (int)PV_FLOOR(x0 + dx * i / n + 0.5), y = (int)PV_FLOOR(y0 + dy * i / n + 0.5);
        if (x >= 0 && x < w && y >= 0 && y < h) img[(size_t)y * (size_t)w + (size_t)x] = (uint8_t)gray;
    }
}

static void draw_grid(uint8_t *img, const ia_camera *c, double cx, double cz, double step)
{
    int line, piece, dir;
    const int half = 20, pieces = 40;
    for (dir = 0; dir < 2; dir++)
        for (line = -half; line <= half; line++)
            for (piece = 0; piece < pieces; piece++) {
                double a = -half * step + 2.0 * half * step * piece / pieces, b = a + 2.0 * half * step / pieces;
                double o = line * step;
                ia_vec3 p, q;
                ia_fix u0, v0, z0, u1, v1, z1;
                if (dir == 0) {
                    p = ia_vec3_make(ia_fix_from_double(cx + o), 0, ia_fix_from_double(cz + a));
                    q = ia_vec3_make(ia_fix_from_double(cx + o), 0, ia_fix_from_double(cz + b));
                } else {
                    p = ia_vec3_make(ia_fix_from_double(cx + a), 0, ia_fix_from_double(cz + o));
                    q = ia_vec3_make(ia_fix_from_double(cx + b), 0, ia_fix_from_double(cz + o));
                }
                if (!ia_camera_project(c, p, &u0, &v0, &z0) || !ia_camera_project(c, q, &u1, &v1, &z1)) continue;
                if (ia_fix_to_double(z0) < step * 0.05 || ia_fix_to_double(z1) < step * 0.05) continue;
                draw_line(img, c->width, c->height, ia_fix_to_double(u0), ia_fix_to_double(v0), ia_fix_to_double(u1),
                          ia_fix_to_double(v1), 110);
            }
}

/* An actor's local frame at script time t. */
static int actor_frame(const pv_actor *a, const ia_previs_actor *pa, double t)
{
    double f = PV_FLOOR((t - ia_fix_to_double(pa->start)) * a->fps + 0.5);
    if (f < 0) f = 0;
    if (f > a->nframes - 1) f = a->nframes - 1;
    return (int)f;
}

/* Actor a's placed pose at script time t into out (njoints). */
static void placed(const pv_actor *a, const ia_previs_actor *pa, double t, ia_xform *out)
{
    int f = actor_frame(a, pa, t), j;
    for (j = 0; j < a->s.njoints; j++)
        ia_xform_compose(&a->place, &a->world[(size_t)f * (size_t)a->s.njoints + (size_t)j], &out[j]);
}

static ia_vec3 pelvis_at(const pv_actor *a, const ia_previs_actor *pa, double t)
{
    ia_xform w[INVANIM_MAX_JOINTS];
    placed(a, pa, t, w);
    return w[a->body.pelvis].t;
}

static ia_vec3 velocity(const pv_actor *a, const ia_previs_actor *pa, double t0, double t1)
{
    ia_vec3 p0 = pelvis_at(a, pa, t0), p1 = pelvis_at(a, pa, t1);
    double k = 1.0 / (t1 - t0);
    return ia_vec3_make(ia_fix_from_double(ia_fix_to_double(ia_fix_sub(p1.x, p0.x)) * k),
                        ia_fix_from_double(ia_fix_to_double(ia_fix_sub(p1.y, p0.y)) * k),
                        ia_fix_from_double(ia_fix_to_double(ia_fix_sub(p1.z, p0.z)) * k));
}

#endif /* PREVIS_SCENE_H */
