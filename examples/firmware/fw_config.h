/* examples/firmware/fw_config.h - the firmware's option set, passed as
 * INVANIM_CONFIG_FILE: capacities for flow + recogniser + grammar at
 * 160 x 120 on a board with 64 KB of RAM to spare.  Every build of the
 * pipeline (bare metal, semihosted under qemu-arm, host) uses it, so their
 * structs are the same and their outputs can be compared byte for byte. */
#ifndef FW_CONFIG_H
#define FW_CONFIG_H

/* flow: 3 levels, windows up to 9, a grid of up to 120 points (the demo: 10 x 12), 3 x 3 cells */
#define INVANIM_MAX_LEVELS 3
#define INVANIM_LK_MAX_WIN 9
#define INVANIM_MAX_IMAGE_DIM 640
#define INVANIM_WATCH_MAX_POINTS 120
#define INVANIM_WATCH_MAX_CELLS 9
#define INVANIM_WATCH_MAX_FRAMES 64       /* longest action: 64 frames */
#ifndef INVANIM_WATCH_LEAN
#define INVANIM_WATCH_LEAN IA_WATCH_LEAN_KEEP /* frames stay in flash */
#endif

/* recogniser: a few classes and templates, 32-point trajectories of up
 * to 8 dims, KL over 18 descriptor values */
#define INVANIM_MAX_DOF 18
#define INVANIM_KL_MAX_DIM 18
#define INVANIM_KL_MAX_AXES 6
#define INVANIM_TRAJ_POINTS 32
#define INVANIM_TRAJ_MAX_DIM 8
#define INVANIM_REC_MAX_CLASSES 6
#define INVANIM_REC_MAX_TEMPLATES 18
#define INVANIM_REC_MAX_VALUES 4608       /* 18 templates of 32 points x 4 dims x 2 */
#define INVANIM_REC_MAX_POSE_JOINTS 1

/* grammar: two small interpretations */
#define INVANIM_PCFG_MAX_SYMBOLS 16
#define INVANIM_PCFG_MAX_RULES 24
#define INVANIM_PCFG_MAX_RHS 64
#define INVANIM_PCFG_MAX_CLOSURE 64
#define INVANIM_PCFG_NAME_BYTES 160
#define INVANIM_MAX_INTERPRETATIONS 2

/* parts the firmware does not use, kept small */
#define INVANIM_MAX_JOINTS 4
#define INVANIM_MAX_NAME 16
#define INVANIM_TRACK_MAX_SAMPLES 16
#define INVANIM_PRIM_MAX 4
#define INVANIM_PRIM_MAX_DIM 8
#define INVANIM_PRIM_SAMPLES 2
#define INVANIM_PRIM_MAX_NAME 16
#define INVANIM_PRIM_MAX_WINDOW 4

#endif
