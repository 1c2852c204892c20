/*
 * cli.h - shared helpers of the invanim command-line tool (examples/invanim).
 * Each subcommand lives in its own file and is a readable use of the API.
 */
#ifndef IA_CLI_H
#define IA_CLI_H

#include <stdio.h>

#include "invanim.h"

/* Subcommands: return the process exit status. */
int ia_cmd_flow(int argc, char **argv);
int ia_cmd_demo(int argc, char **argv);
int ia_cmd_fk(int argc, char **argv);
int ia_cmd_fit(int argc, char **argv);
int ia_cmd_render(int argc, char **argv);
int ia_cmd_track(int argc, char **argv);
int ia_cmd_parse(int argc, char **argv);
int ia_cmd_learn(int argc, char **argv);
int ia_cmd_classify(int argc, char **argv);
int ia_cmd_plot(int argc, char **argv);
int ia_cmd_learn_primitives(int argc, char **argv);
int ia_cmd_segment(int argc, char **argv);
int ia_cmd_recognize(int argc, char **argv);
int ia_cmd_ik(int argc, char **argv);
int ia_cmd_learn_sound(int argc, char **argv);
int ia_cmd_dance(int argc, char **argv);
int ia_cmd_warp(int argc, char **argv);

/* ---- warp.c: a motion larger/smaller, faster/slower (learn --augment) ---- */
/* in: n MOTION rows of s; out: room for (n - 1) / speed + 2 rows; *nout the
 * rows written.  window: 0 for amplitude about each joint's mean over the
 * clip, else about its mean over that many frames around each frame
 * (warp_frames: seconds to frames).  0 when out of memory. */
int warp_clip(const ia_skeleton *s, const ia_fix *in, int n, double amp, double speed, int window,
              ia_fix *out, int *nout);
int warp_frames(const ia_skeleton *s, double window_s);

/* ---- dance.c: what learn-sound and dance share ---- */
/* The sound's further inputs, per frame, all a model may pick from: the
 * onset, then cos and sin of 2 pi k beat phase for k = 1..CLI_SOUND_HARM. */
#define CLI_SOUND_HARM 3
#define CLI_SOUND_NU (1 + 2 * CLI_SOUND_HARM)
/* The WAV's power per video frame at fps (and, with full, the further
 * inputs, CLI_SOUND_NU a frame), malloc'd; bpm_median (may be NULL) the
 * median tempo.  Prints the problem and returns 0 on failure. */
int cli_sound_inputs(const char *sub, const char *wav_path, double fps, int full, ia_fix **x, ia_fix **u,
                     int *nframes, double *bpm_median);
/* A model file (invanim-sound-model 1, or 2 for what 1 cannot say: the
 * drive form, beat harmonics, no onset). */
typedef struct cli_sound_model {
    ia_sam_model sam;
    int onset, harm;     /* further inputs: the onset (0/1), beat harmonics */
    ia_sam_channel *ch;  /* sam.nch */
    int *hold;           /* channels held at their mean */
    ia_fix *lo, *hi;     /* each channel's range in the learned clips */
    double fps;
    int clips, frames;
    ia_skeleton skel;
    char *skel_text;
    char path[8192];
} cli_sound_model;
/* The model's further inputs (sam.nu of them) from a frame's CLI_SOUND_NU. */
void cli_sound_pick(const cli_sound_model *m, const ia_fix *all, ia_fix *u);
int cli_write_sound_model(const char *sub, const char *path, const cli_sound_model *m);
int cli_read_sound_model(const char *sub, const char *path, cli_sound_model *m);
void cli_sound_model_free(cli_sound_model *m);

/* Read a whole file into a malloc'd, NUL-terminated buffer (*len excludes
 * the NUL).  On failure prints "invanim SUB: PATH: reason" and returns NULL. */
char *cli_read_file(const char *sub, const char *path, size_t *len);
/* Read a BVH file: its skeleton, the text, and where the MOTION rows start.
 * On failure prints "invanim SUB: PATH:LINE: message" and returns 0. */
int cli_read_bvh(const char *sub, const char *path, ia_skeleton *s, char **text, size_t *len,
                 size_t *motion_at, int *motion_line);
/* --camera f,cx,cy,W,H:ex,ey,ez:tx,ty,tz (focal length and principal point
 * in pixels, image size; eye and target in world coordinates, up +Y).  On
 * failure prints "invanim SUB: --camera: what is wrong" and returns 0. */
int cli_camera(const char *sub, const char *arg, ia_camera *c);
/* --camera for a command with a BVH at hand: `auto` or `auto:SHOT` frames
 * bvh_path's motion over frames_arg (NULL: all) as `invanim camera` does (320x240,
 * the string printed on stderr); anything else is cli_camera's.  1 ok, 0
 * bad usage (said), -1 bad input (said). */
int cli_camera_for(const char *sub, const char *arg, const char *bvh_path, const char *frames_arg, ia_camera *c);
/* How many nodes of the pose of a MOTION row (values) the camera sees: in
 * front of it and projected within its image (camera_arg.c).  0: the
 * camera does not see the body, an error for render, fit and track. */
int cli_nodes_in_view(const ia_skeleton *s, const ia_fix *values, const ia_camera *c);

/* The keyframes of a keyframe file, in file order.  The format (what
 * invanim fit writes): one keyframe a line, the frame index (0..INT_MAX)
 * followed by every channel value in the BVH's channel order (the numbers
 * of a MOTION row); `#` starts a comment; blank lines are skipped. */
typedef struct cli_keyframes {
    int n;
    long *frame;    /* frame indices */
    int *line;      /* each one's line in the file (1-based) */
    ia_fix *values; /* n rows of s->nchannels values */
} cli_keyframes;
/* Read every keyframe line of path (at least one).  On failure prints
 * "invanim SUB: PATH:LINE: problem" (a bad frame index, a value that is not
 * a number, the wrong number of values) or "invanim SUB: PATH: no keyframe
 * line" and returns 0 with *kf empty.  cli_keyframes_free releases it. */
int cli_read_keyframes(const char *sub, const char *path, const ia_skeleton *s,
                       cli_keyframes *kf);
void cli_keyframes_free(cli_keyframes *kf);

/* ---- cliutil.c: the one way numbers, composite arguments and outputs
 * are read and written by every subcommand ---- */
/* A number in [s, s + n): the whole text (no blanks, no trailing junk),
 * overflow-checked, within lo..hi.  Integers: [+-]digits.  Decimals:
 * [+-]digits[.digits][e[+-]digits] (no hex, inf, nan), finite.  Return
 * CLI_NUM_OK (*out set), CLI_NUM_BAD (not a number) or CLI_NUM_RANGE
 * (a number past the limits, or past what the type holds). */
enum { CLI_NUM_OK = 0, CLI_NUM_BAD = 1, CLI_NUM_RANGE = 2 };
#define CLI_FIX_LIMIT 32767.99998474 /* the largest Q16.16 value (IA_FIX_MAX) */
int cli_long_text(const char *s, size_t n, long lo, long hi, long *out);
int cli_double_text(const char *s, size_t n, double lo, double hi, double *out);
/* A flag's value: on failure print "invanim SUB: FLAG: 'S' is not an
 * integer in LO..HI" (or "a number") and return 0. */
int cli_int(const char *sub, const char *flag, const char *s, long lo, long hi, int *out);
int cli_double(const char *sub, const char *flag, const char *s, double lo, double hi, double *out);
/* NxM (--grid, --cells, --size): each lo..hi and, when product_max is not
 * 0, N x M at most product_max; on failure "invanim SUB: FLAG S: expected
 * NxM ..." and 0. */
int cli_pair(const char *sub, const char *flag, const char *s, long lo, long hi, long product_max, int *out);
/* A:B frame range, either end may be left out: a = 0, b = n by default,
 * b clamped to n, a < b required; prints the problem. */
int cli_parse_range(const char *sub, const char *flag, const char *v, int n, int *a, int *b);
/* A class label as learn takes it (FILE:LABEL): 1..IA_REC_LABEL-1 bytes,
 * one word (no blank or control character); prints the problem. */
int cli_label_ok(const char *sub, const char *arg, const char *label);
/* s as XML character data: & < > " ' as references, every byte that is
 * not part of valid UTF-8 (or a control character) as '?'; truncated to
 * fit cap (NUL included). */
void cli_xml_escape(const char *s, char *out, size_t cap);
/* The line (1-based) of the first NUL byte of text, 0 when there is none. */
int cli_nul_line(const char *text, size_t len);
/* cli_read_file for a text file: a NUL byte is "invanim SUB: PATH:LINE: a
 * NUL byte (not a text file)" and NULL. */
char *cli_read_text(const char *sub, const char *path, size_t *len);
/* Before any work: an output (outs[i], NULL skipped) that is one of the
 * inputs (the same file: device and inode, links followed) or another
 * output is "invanim SUB: OUT: the output is also an input (IN); nothing
 * written" and 0. */
int cli_outputs_distinct(const char *sub, const char *const *outs, int nout, const char *const *ins, int nin);
/* The value after argv[*i], or an error if it is missing. */
const char *cli_value(const char *sub, int argc, char **argv, int *i);
/* Monotonic microseconds. */
double cli_now_us(void);
/* 1 if argv holds -h or --help. */
int cli_wants_help(int argc, char **argv);

/* Write n bytes to path through port/ia_file.h (a temporary renamed into
 * place, no partial file on failure or on a signal; a device or FIFO
 * written in place; "-" standard output); prints "invanim SUB: ..." and
 * returns 0 on error. */
int cli_write_atomic(const char *sub, const char *path, const char *data, size_t n);
/* The same for a stream: an output for path (NULL, message printed, on
 * failure), then committed (0, message printed, temporary removed, on
 * failure) or aborted; tmp is a token either frees. */
FILE *cli_open_tmp(const char *sub, const char *path, char **tmp);
int cli_commit_tmp(const char *sub, const char *path, FILE *f, char *tmp);
void cli_abort_tmp(FILE *f, char *tmp);

/* Grammars, lattices and probabilities (parse.c). */
/* p with 10 significant digits ("%.9e"; exponents past double's range too). */
void cli_prob_str(ia_prob p, char *buf, size_t cap);
/* Load a grammar; on failure prints "invanim SUB: PATH:LINE: problem". */
int cli_read_pcfg(const char *sub, const char *path, ia_pcfg *g);
/* A lattice: nseg segments, each ncand[i] candidates (names malloc'd). */
typedef struct cli_lattice {
    int nseg, cap;
    ia_cand **cand;
    int *ncand;
    int *line;      /* each segment's line in its file */
} cli_lattice;
/* One segment a line of symbol:likelihood pairs; `#` comments and blank
 * lines skipped.  On failure prints "invanim SUB: PATH:LINE: problem". */
int cli_read_lattice(const char *sub, const char *path, cli_lattice *l);
/* Terminals separated by blanks, each a segment of likelihood 1. */
int cli_lattice_from_string(const char *sub, const char *s, cli_lattice *l);
void cli_lattice_free(cli_lattice *l);
/* Parse all of l with g into p (its chart in *work, malloc'd and grown as
 * needed; free it after); prefix[k] after each segment k (0: before any). */
int cli_parse_run(const char *sub, const char *gpath, const ia_pcfg *g, const cli_lattice *l,
                  ia_prob *prefix, ia_earley *p, void **work);
/* parse's lines: `k=K FILE prefix=<p> posterior=<p>` for segment k (pre[i]:
 * grammar i's prefix after each segment), and the results: per grammar
 * `FILE inside=<p> viterbi=<p> prefix=<p> log10_inside=<l> log10_viterbi=<l>
 * log10_prefix=<l>` (with tree, the Viterbi tree or `no parse` after it),
 * then `best=FILE posterior=<p>` (`best=none posterior=0` when every
 * inside is 0). */
void cli_print_online(const char *const *gpath, int ng, ia_prob *const *pre, int k);
void cli_print_results(const char *const *gpath, int ng, const ia_earley *p, int tree);
/* p's base-10 logarithm with 6 decimals ("-inf" for 0). */
void cli_log10_str(ia_prob p, char *buf, size_t cap);
/* 1 when no grammar parses the input (every inside probability 0). */
int cli_parses_none(const ia_earley *p, int ng);
/* A warning per symbol of l that is a terminal of none of the grammars
 * (src: the lattice file, its line named; NULL: --string, its position);
 * returns how many. */
int cli_unknown_symbols(const char *sub, const char *src, const cli_lattice *l, const ia_pcfg *g, int ng);

/* A recogniser model (invanim-model 1); on failure prints "invanim SUB: PATH:LINE: ...". */
int cli_read_rec_model(const char *sub, const char *path, ia_rec_model *m);
/* The descriptor path of the longest action in a .y4m clip (ia_watch
 * without a model) in the region roi (x, y, w, h; NULL or w = 0: the whole
 * frame): *n rows of *dim values, malloc'd; box (may be NULL; box mode): its
 * motion box's width over height, then its height over the region's. */
int cli_flow_path(const char *sub, const char *path, const ia_flow_params *fp, const int *roi, ia_fix **rows, int *n,
                  int *dim, ia_fix *box);
/* Every stretch of motion of a .y4m clip where watch would try it (ia_watch
 * without a model, cut after the model's hold quiet frames): *nseg of
 * them, (*lens)[i] rows each, the rows one after another in *rows; both
 * malloc'd. */
int cli_flow_segments(const char *sub, const char *path, const ia_flow_params *fp, const int *roi, ia_fix **rows,
                      int **lens, int *nseg, int *dim);
/* --roi x,y,w,h (x, y 0..INVANIM_MAX_IMAGE_DIM - 16, w, h 16..INVANIM_MAX_IMAGE_DIM);
 * prints the problem (cliutil.c). */
int cli_parse_roi(const char *sub, const char *v, int *roi);
/* The region of a flow model f (from mpath) on a source's w x h frames
 * (src names it): the whole frame when the model has none; scaled when the
 * model learned it on frames of another size of the same shape (a note on
 * stderr); another shape: "invanim SUB: ... give --roi" and 0 (watch.c). */
int cli_model_roi(const char *sub, const char *mpath, const ia_flow_params *f, const char *src, int w, int h, int *roi);
int ia_cmd_watch(int argc, char **argv);
int ia_cmd_motions(int argc, char **argv);
int ia_cmd_project(int argc, char **argv);
int ia_cmd_keyframes(int argc, char **argv);
int ia_cmd_recover(int argc, char **argv);
int ia_cmd_previs(int argc, char **argv);
int ia_cmd_camera(int argc, char **argv);

/* The motion-database prior of fit and track (prior_arg.c): --prior's
 * clips (one skeleton, s's; the first mismatch named) as an ia_db with
 * CLI_PRIOR_DIMS KL axes; pr.db set, the rest of pr the caller's.  0 after
 * printing the problem. */
#define CLI_PRIOR_DIMS 12
#define CLI_PRIOR_MAX_FILES 4096
typedef struct cli_prior {
    ia_db db;
    void *mem;
    ia_pose_prior pr;
} cli_prior;
int cli_prior_load(const char *sub, const char *skel_path, const ia_skeleton *s, char **paths, int n,
                   cli_prior *out);
/* --prior DB.bvh [DB.bvh ...], --prior-weight W (0.01..1000), --prior-mode
 * eigen|nearest at argv[*i]: 1 taken (*i past it), 0 not one of them, -1
 * bad usage (printed).  paths point into argv. */
typedef struct cli_prior_opts {
    char *paths[CLI_PRIOR_MAX_FILES];
    int n, mode;
    double weight;
} cli_prior_opts;
int cli_prior_arg(const char *sub, int argc, char **argv, int *i, cli_prior_opts *o);
void cli_prior_free(cli_prior *p);
#endif
