/* ------------------------------------------------------------------------
 * Keyframe fitting from 2-D joints (issue 3, item 7): the paper's GUI
 * keyframe fit made scriptable.  Given the image positions of some nodes
 * (joints or End Sites) seen through a camera, find the pose whose
 * projection matches them: damped least squares (Levenberg-Marquardt) on
 * the reprojection error, over the ia_pose_dofs parameters (the root's
 * translation, then rotation increments in each part's moving frame,
 * eq. (2)).  Bone lengths are the skeleton's: non-root position channels
 * keep the initial pose's values.  Priors, each a weighted residual added
 * to the pixel residuals (weights in pixels, so they compare directly with
 * the reprojection error):
 *  - the initial pose: prior_weight px per radian of each joint's rotation
 *    away from its initial rotation (|log(R_init^T R)|);
 *  - joint limits: a BVH file carries no anatomical limits, so the limit is
 *    a cone around the initial pose: a rotation more than limit_angle
 *    radians away from its initial one costs a further limit_weight px per
 *    radian beyond the cone (a soft bound, one-sided, quadratic cost);
 *  - the root's depth, weakly observed by one camera: depth_weight px per
 *    relative change of the root's camera depth (moving the root along the
 *    viewing axis by 1% of its initial distance costs 0.01 depth_weight px).
 * ---------------------------------------------------------------------- */
#ifndef IA_FIT_H
#define IA_FIT_H

/* One observed node: its index in the skeleton and its image position
 * (pixels, the camera's convention: x right, y down). */
typedef struct ia_fit_obs {
    int16_t joint;
    ia_fix u, v;
} ia_fit_obs;

typedef struct ia_fit_params {
    int max_iters;        /* LM trials, accepted or not (default 200) */
    ia_fix lambda;        /* initial Marquardt damping, relative to the
                             Jacobi-scaled normal equations (1/8); kept in
                             [1/512, 64] */
    ia_fix prior_weight;  /* px per radian away from the initial pose (8) */
    ia_fix limit_angle;   /* radians of free rotation around the initial
                             pose before the limit penalty (pi/4) */
    ia_fix limit_weight;  /* px per radian beyond limit_angle (64) */
    ia_fix depth_weight;  /* px per relative root depth change (32) */
    ia_fix max_step;      /* largest rotation increment of a step, radians (0.5) */
    ia_fix step_tol;      /* converged when a step moves no parameter by more
                             than this, in px of its scaled effect (1/256) */
} ia_fit_params;
void ia_fit_default_params(ia_fit_params *p);

typedef struct ia_fit_report {
    int iters;          /* LM trials used */
    int converged;      /* 1 when the step or the cost stopped changing */
    ia_fix rms_init_px; /* RMS reprojection error (px per point) at the init */
    ia_fix rms_px;      /* ... at the result */
} ia_fit_report;

/* Work area of ia_fit_pose (bytes) for nobs observations and ndof
 * parameters (ia_pose_dofs); usable in static sizes.  ia_fit_work_bytes
 * gives the same figure from the skeleton (0 for a NULL or empty skeleton
 * or nobs < 1).  About 115 KB for a 31-joint CMU skeleton (96 parameters)
 * and 31 observations: the two 96 x 96 normal matrices dominate. */
#define IA_FIT_WORK_BYTES(nobs, ndof)                                                        \
    (sizeof(ia_xform) * INVANIM_MAX_JOINTS + 2 * sizeof(ia_pose) +                          \
     sizeof(ia_fix) * ((size_t)2 * (size_t)(nobs) * (size_t)(ndof) + (size_t)2 * (nobs) +   \
                       (size_t)2 * (size_t)(ndof) * (size_t)(ndof) + (size_t)9 * (ndof)) + 64)
size_t ia_fit_work_bytes(const ia_skeleton *s, int nobs);

/* Fit the pose to nobs observations (a node may appear more than once: it
 * then weighs more) from init, through camera c.  out (may be init)
 * receives the best pose found; rep (may be NULL) the figures above.
 * Non-root position channels keep init's values; a root without position
 * channels keeps its translation.  Accuracy (tests/test_fit.c, 1-px noise,
 * 20% of the nodes unseen, init 10-15 degrees off per joint): 2.4-4.1% of
 * the body height mean 3-D error, almost all of it along the viewing axis
 * (one view resolves depth only to second order).
 * p may be NULL (defaults).  Returns IA_OK when converged; IA_ERR_NOCONV
 * when max_iters ran out first (out still holds the best pose);
 * IA_ERR_ARG for NULL pointers, nobs < 1, a node index out of range, or an
 * observed node behind the camera at the initial pose; IA_ERR_CAPACITY when
 * the skeleton has more than INVANIM_MAX_DOF parameters; IA_ERR_NOMEM when
 * work_bytes is below ia_fit_work_bytes; IA_ERR_OVERFLOW when a Jacobian
 * entry or a normal-equation sum passes the number range (fixed build:
 * entries past 32767 px per radian or unit, as for a node very near the
 * camera); IA_ERR_ILLCOND (or the factorisation's status) when the damped
 * normal equations cannot be solved even at the largest damping.  After
 * NOCONV, OVERFLOW or ILLCOND out holds the best pose reached; after ARG,
 * NOMEM or CAPACITY its content is unspecified. */
ia_status ia_fit_pose(const ia_skeleton *s, const ia_camera *c, const ia_fit_obs *obs, int nobs,
                      const ia_pose *init, const ia_fit_params *p, void *work, size_t work_bytes,
                      ia_pose *out, ia_fit_report *rep);

#endif
