/*
 * tests/fuzz_parsers.c - libFuzzer target for every parser of untrusted
 * input: BVH (the core, from memory, then every MOTION row), body-shape
 * text, PGM/PPM (ports, from memory), PCFG text (then a parse of the
 * grammar's own terminals and a Viterbi tree).  Build and run (clang):
 *   make fuzz            # or by hand:
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -I. -Iport \
 *     tests/fuzz_parsers.c invanim.c port/ia_pnm.c port/ia_port.c -o build/fuzz_parsers
 *   build/fuzz_parsers -max_total_time=60 CORPUS_DIR
 * The first input byte chooses the parser.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"
#include "ia_pnm.h"

static ia_skeleton sk;
static ia_fix values[6 * INVANIM_MAX_JOINTS];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *text;
    size_t len, motion_at;
    int motion_line, rows = 0, line;
    ia_bvh_error err;
    if (size < 1) return 0;
    text = (const char *)data + 1;
    len = size - 1;
    switch (data[0] % 4) {
    case 0:
        if (ia_bvh_parse(text, len, &sk, &motion_at, &motion_line, &err) == IA_OK) {
            ia_bvh_reader r;
            ia_pose pose;
            static ia_xform world[INVANIM_MAX_JOINTS];
            char out[4096];
            ia_bvh_reader_init(&r, text, len, motion_at, motion_line);
            while (rows < 1000 && ia_bvh_next_frame(&r, &sk, values, &err) == IA_OK) {
                ia_pose_from_channels(&sk, values, &pose);
                ia_fk(&sk, &pose, world);
                ia_pose_to_channels(&sk, &pose, NULL, values);
                (void)ia_bvh_write_frame(&sk, values, out, sizeof out);
                rows++;
            }
            (void)ia_bvh_write_hierarchy(&sk, rows, out, sizeof out);
        }
        break;
    case 1: {
        /* A body-shape override against a small fixed skeleton. */
        static const char bvh[] = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation "
                                  "Zrotation\nJOINT b c\n{\nOFFSET 0 1 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n";
        ia_body_shape shape;
        if (ia_bvh_parse(bvh, sizeof bvh - 1, &sk, &motion_at, &motion_line, &err) == IA_OK) {
            ia_body_shape_default(&sk, &shape);
            (void)ia_body_shape_parse(&sk, text, len, &shape, &line);
        }
        break;
    }
    case 2: {
        static ia_pcfg g;
        static ia_earley ep;
        static unsigned char chart[1 << 16];
        static char tree[4096];
        ia_pcfg_error perr;
        if (ia_pcfg_parse(text, len, &g, &perr) == IA_OK && ia_earley_init(&ep, &g, chart, sizeof chart) == IA_OK) {
            int k, t;
            /* the terminals in turn, each segment two candidates */
            for (k = 0; k < 24; k++) {
                ia_cand c[2];
                for (t = 0; t < 2; t++) {
                    int sym = (k * 7 + t * 3) % g.nsym;
                    c[t].sym = ia_pcfg_symbol_name(&g, sym);
                    c[t].like = ia_prob_from_ratio((unsigned)(k + t + 1), 32);
                }
                if (ia_earley_step(&ep, c, 2) != IA_OK) break;
                (void)ia_earley_tree(&ep, tree, sizeof tree);
            }
        }
        break;
    }
    default: {
        ia_pnm p;
        char msg[IA_ERRMSG];
        if (ia_pnm_read_mem((const uint8_t *)text, len, "fuzz.pnm", &p, msg, sizeof msg) == IA_OK)
            ia_pnm_free(&p);
        break;
    }
    }
    return 0;
}
