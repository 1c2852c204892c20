/* tests/config_small.h - a small-board option set, built by `make
 * test-config` to check that every option really is overridable through
 * INVANIM_CONFIG_FILE and that the core and its tests adapt to it. */
#define INVANIM_MAX_DOF 12
#define INVANIM_MAX_LEVELS 3
#define INVANIM_LK_MAX_WIN 11
#define INVANIM_MAX_IMAGE_DIM 1024
#define INVANIM_PRIM_MAX 16
#define INVANIM_PRIM_MAX_DIM 64
#define INVANIM_PRIM_SAMPLES 6
