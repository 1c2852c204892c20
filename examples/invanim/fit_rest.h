/*
 * fit_rest.h - invanim fit's starting pose without --init, shared by the
 * CLI (examples/invanim/fit.c) and the studio's wasm build
 * (examples/studio/studio.c), so both start the fit from the very same
 * doubles: the same keyframe line, byte for byte.  A static function;
 * FIT_SQRT defaults to libm's sqrt (the studio, with no C library, gives
 * its own correctly rounded one).
 */
#ifndef FIT_REST_H
#define FIT_REST_H
#include "invanim.h"

#ifndef FIT_SQRT
#include <math.h>
#define FIT_SQRT sqrt
#endif

/* The rest pose (OFFSETs, no rotation), its root moved so the clicked
 * nodes' centroid lies on the ray through their image centroid, at the
 * depth where their 3-D spread matches their spread in the image. */
static void rest_init(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                      ia_fix *values)
{
    static ia_pose p;
    static ia_xform w[INVANIM_MAX_JOINTS];
    double c3[3] = {0, 0, 0}, c2[2] = {0, 0}, s3 = 0, s2 = 0, z, pc[3], pw[3];
    int i, j, k;
    for (j = 0; j < s->njoints; j++) {
        const ia_joint *jt = &s->j[j];
        ia_fix off[3] = {jt->offset.x, jt->offset.y, jt->offset.z};
        for (k = 0; k < jt->nchannels; k++)
            values[jt->first_channel + k] = jt->channel[k] < 3 ? off[jt->channel[k]] : 0;
    }
    ia_pose_from_channels(s, values, &p);
    ia_fk(s, &p, w);
    for (i = 0; i < nobs; i++) {
        const ia_vec3 *t = &w[obs[i].joint].t;
        c3[0] += ia_fix_to_double(t->x) / nobs;
        c3[1] += ia_fix_to_double(t->y) / nobs;
        c3[2] += ia_fix_to_double(t->z) / nobs;
        c2[0] += ia_fix_to_double(obs[i].u) / nobs;
        c2[1] += ia_fix_to_double(obs[i].v) / nobs;
    }
    for (i = 0; i < nobs; i++) {
        const ia_vec3 *t = &w[obs[i].joint].t;
        double dx = ia_fix_to_double(t->x) - c3[0], dy = ia_fix_to_double(t->y) - c3[1],
               dz = ia_fix_to_double(t->z) - c3[2], du = ia_fix_to_double(obs[i].u) - c2[0],
               dv = ia_fix_to_double(obs[i].v) - c2[1];
        s3 += dx * dx + dy * dy + dz * dz;
        s2 += du * du + dv * dv;
    }
    /* A point's image spread is f/z times its spread across the view (about
     * 2/3 of its 3-D spread for a random orientation). */
    z = s2 > 0 && s3 > 0 ? ia_fix_to_double(c->f) * FIT_SQRT(s3 * 2.0 / 3.0 / s2) : 1.0;
    pc[0] = (c2[0] - ia_fix_to_double(c->cx)) * z / ia_fix_to_double(c->f);
    pc[1] = (c2[1] - ia_fix_to_double(c->cy)) * z / ia_fix_to_double(c->f);
    pc[2] = z;
    /* world = R^T (pc - t) */
    for (i = 0; i < 3; i++) {
        pw[i] = 0;
        for (k = 0; k < 3; k++)
            pw[i] += ia_unit_to_double(c->world_to_cam.r.m[k][i]) *
                     (pc[k] - ia_fix_to_double(k == 0 ? c->world_to_cam.t.x
                                               : k == 1 ? c->world_to_cam.t.y
                                                        : c->world_to_cam.t.z));
    }
    {
        const ia_joint *r = &s->j[0];
        double root[3] = {ia_fix_to_double(w[0].t.x), ia_fix_to_double(w[0].t.y),
                          ia_fix_to_double(w[0].t.z)};
        for (k = 0; k < r->nchannels; k++)
            if (r->channel[k] < 3)
                values[r->first_channel + k] =
                    ia_fix_from_double(pw[r->channel[k]] - c3[r->channel[k]] + root[r->channel[k]]);
    }
}

#endif
