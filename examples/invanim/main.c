/*
 * invanim - the command-line front end.  `invanim --help` lists the
 * subcommands; `invanim SUB --help` documents one.
 */
#include <string.h>

#include "cli.h"

static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} commands[] = {
    {"flow", ia_cmd_flow, "sparse pyramidal Lucas-Kanade flow between two PGM/PPM images"},
    {"demo", ia_cmd_demo, "the LK tracker on a generated sequence (not make demo, which watches)"},
    {"fk", ia_cmd_fk, "forward kinematics of a BVH file: frame joint x y z"},
    {"fit", ia_cmd_fit, "fit a keyframe pose to clicked 2-D joints through a camera"},
    {"render", ia_cmd_render, "render a BVH motion through a camera into a Y4M video"},
    {"track", ia_cmd_track, "track a body through a Y4M video from keyframes into a BVH"},
    {"parse", ia_cmd_parse, "parse strings or lattices of actions with probabilistic grammars"},
    {"learn", ia_cmd_learn, "learn KL axes and trajectory templates from pose clips, strokes or .y4m videos"},
    {"classify", ia_cmd_classify, "classify pose clips, 2-D strokes or .y4m videos with a learned model"},
    {"plot", ia_cmd_plot, "draw trajectories on a model's eigenplane as SVG"},
    {"learn-primitives", ia_cmd_learn_primitives, "learn primitive actions from example BVH clips"},
    {"segment", ia_cmd_segment, "cut a BVH motion and score its segments: a lattice file"},
    {"motions", ia_cmd_motions, "write the built-in demo motions (three actions and others) as BVH"},
    {"watch", ia_cmd_watch, "watch a video or camera for learned actions and raise alarms"},
    {"recognize", ia_cmd_recognize, "segment a BVH motion and parse it: which grammar it is"},
    {"project", ia_cmd_project, "project a BVH frame's joints through a camera: fit's clicks"},
    {"keyframes", ia_cmd_keyframes, "turn a keyframe file into a BVH motion to look at"},
    {"recover", ia_cmd_recover, "recover the joints a shot hides from a database of BVH clips"},
    {"previs", ia_cmd_previs, "lay out actors and shots over captured motion: solve, render, assess"},
    {"camera", ia_cmd_camera, "print a --camera string framing a BVH motion (long, medium, close-up)"},
    {"ik", ia_cmd_ik, "solve a BVH motion whose joints meet given 3-D positions"},
    {"learn-sound", ia_cmd_learn_sound, "learn how a body moves with sound (eq. (10)) from BVH clips and WAVs"},
    {"dance", ia_cmd_dance, "generate a BVH motion for a WAV with learned sound-action models"},
    {"warp", ia_cmd_warp, "write a BVH motion with larger/smaller swings, faster or slower"},
};

static void usage(FILE *f)
{
    size_t i;
    fprintf(f,
            "invanim %s - inverse animation for small machines\n\n"
            "usage: invanim COMMAND [ARGS...]\n"
            "       invanim COMMAND --help\n\ncommands:\n",
            INVANIM_VERSION_STRING);
    for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-16s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\nExit status: 0 on success, 1 on bad input or failure, 2 on bad usage.\n");
}

int main(int argc, char **argv)
{
    size_t i;
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("invanim %s\n", INVANIM_VERSION_STRING);
        return 0;
    }
    for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "invanim: unknown command '%s' (see invanim --help)\n", argv[1]);
    return 2;
}
