/*
 * tests/fuzz_parsers.c - libFuzzer targets for every parser of the core and
 * the ports, and the code that uses what they accept.  One binary per
 * target: built with -DFUZZ_FN=fuzz_NAME by tests/fuzz.sh (`make fuzz`):
 *
 *   bvh      BVH text (ia_bvh_parse), every MOTION row, FK, channels back,
 *            writing
 *   posevec  a BVH clip's pose vectors (default layout, references from its
 *            own frames) and motion channels with scales from the input
 *   shape    body-shape text against a small skeleton
 *   pcfg     NLTK PCFG text, then an online parse of its own terminals, the
 *            Viterbi tree and posteriors
 *   prob     probability strings (ia_prob_parse), their arithmetic
 *   prim     invanim-primitives 1 files, written back, a segment's
 *            likelihoods
 *   pnm      PGM/PPM from memory
 *   y4m      YUV4MPEG2 streams (every frame, luma and chroma)
 *   wav      WAV files from memory (ia_wav_read_mem), the samples through
 *            the sound features (ia_sound) at 25 fps
 *   model    invanim-model 1 files (ia_rec_model_parse_ex), written back
 *            and read again (the same model), then what uses them: a
 *            trajectory from the input's tail prepared and classified
 *            (strokes), projected with motion channels (poses), or a
 *            synthetic video watched frame by frame with candidates for the
 *            parser (flow)
 *
 * The model target's input is the model text, then optionally "\n%%\n" and
 * bytes that make the trajectory (or the video's motion).
 */
#if defined(__linux__) && !defined(_GNU_SOURCE)
#define _GNU_SOURCE 1
#endif
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "invanim.h"
#include "ia_pnm.h"
#include "ia_y4m.h"

static ia_skeleton sk;
static ia_fix values[6 * INVANIM_MAX_JOINTS];

/* ---- BVH ---- */
static int fuzz_bvh(const uint8_t *data, size_t size)
{
    const char *text = (const char *)data;
    size_t motion_at;
    int motion_line, rows = 0;
    ia_bvh_error err;
    if (ia_bvh_parse(text, size, &sk, &motion_at, &motion_line, &err) == IA_OK) {
        ia_bvh_reader r;
        static ia_pose pose;
        static ia_xform world[INVANIM_MAX_JOINTS];
        static char out[8192];
        ia_bvh_reader_init(&r, text, size, motion_at, motion_line);
        while (rows < 1000 && ia_bvh_next_frame(&r, &sk, values, &err) == IA_OK) {
            ia_pose_from_channels(&sk, values, &pose);
            ia_fk(&sk, &pose, world);
            ia_pose_to_channels(&sk, &pose, NULL, values);
            (void)ia_bvh_write_frame(&sk, values, out, sizeof out);
            rows++;
        }
        (void)ia_bvh_write_hierarchy(&sk, rows, out, sizeof out);
    }
    return 0;
}

/* ---- pose vectors and motion channels of a clip ---- */
static int fuzz_posevec(const uint8_t *data, size_t size)
{
    const char *text = (const char *)data;
    size_t motion_at;
    int motion_line, n = 0, j;
    ia_bvh_error err;
    static ia_posevec_layout lay;
    static ia_pose pose;
    static ia_xform world[INVANIM_MAX_JOINTS];
    static ia_rot3 rot[64][INVANIM_KL_MAX_DIM / 3 + 1];
    static ia_fix heading[64], vec[INVANIM_KL_MAX_DIM], ch[2 * 64];
    static ia_vec3 pos[64];
    static ia_rec_model m;
    ia_bvh_reader r;
    if (ia_bvh_parse(text, size, &sk, &motion_at, &motion_line, &err) != IA_OK) return 0;
    if (ia_posevec_layout_default(&sk, INVANIM_KL_MAX_DIM, &lay) != IA_OK) return 0;
    ia_bvh_reader_init(&r, text, size, motion_at, motion_line);
    while (n < 64 && ia_bvh_next_frame(&r, &sk, values, &err) == IA_OK) {
        ia_pose_from_channels(&sk, values, &pose);
        ia_posevec_rotations(&sk, &lay, &pose, rot[n], &heading[n]);
        ia_fk(&sk, &pose, world);
        pos[n] = world[lay.pelvis].t;
        n++;
    }
    if (!n) return 0;
    /* references: frame 0's rotations; then every frame's vector */
    for (j = 0; j < lay.njoints; j++) lay.ref[j] = rot[0][j];
    lay.has_ref = 1;
    for (j = 0; j < n; j++) ia_posevec(&sk, &lay, &pose, vec);
    memset(&m, 0, sizeof m);
    /* scales from the clip's last row (any value the file holds) */
    m.motion_scale[0] = values[0];
    m.motion_scale[1] = sk.nchannels > 1 ? values[1] : IA_FIX_ONE;
    m.motion_mean_speed = sk.nchannels > 2 ? values[2] : 0;
    ia_rec_motion_channels(&m, heading, pos, n, ch, 2);
    return 0;
}

/* ---- body shape ---- */
static int fuzz_shape(const uint8_t *data, size_t size)
{
    static const char bvh[] = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation "
                              "Zrotation\nJOINT b c\n{\nOFFSET 0 1 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n";
    ia_body_shape shape;
    size_t motion_at;
    int motion_line, line;
    ia_bvh_error err;
    if (ia_bvh_parse(bvh, sizeof bvh - 1, &sk, &motion_at, &motion_line, &err) == IA_OK) {
        ia_body_shape_default(&sk, &shape);
        (void)ia_body_shape_parse(&sk, (const char *)data, size, &shape, &line);
    }
    return 0;
}

/* ---- shot scripts (previs) ---- */
static int fuzz_previs(const uint8_t *data, size_t size)
{
    static ia_previs_script sc;
    static const char bvh[] = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation "
                              "Zrotation\nJOINT b c\n{\nOFFSET 0 1 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n";
    ia_previs_error perr;
    size_t motion_at;
    int motion_line, a, k;
    ia_bvh_error err;
    if (ia_previs_parse((const char *)data, size, &sc, &perr) != IA_OK) {
        if (perr.line < 0 || !memchr(perr.msg, 0, sizeof perr.msg)) abort();
        return 0;
    }
    if (sc.nshots < 1 || sc.nactors < 1 || sc.nactors > INVANIM_PREVIS_MAX_ACTORS) abort();
    for (k = 0; k < sc.nshots; k++)
        if (sc.shot[k].actor < 0 || sc.shot[k].actor >= sc.nactors || sc.shot[k].end <= sc.shot[k].start) abort();
    if (ia_bvh_parse(bvh, sizeof bvh - 1, &sk, &motion_at, &motion_line, &err) == IA_OK)
        for (a = 0; a < sc.nactors; a++) (void)ia_previs_resolve(&sc, a, &sk, &perr);
    return 0;
}

/* ---- grammars ---- */
static int fuzz_pcfg(const uint8_t *data, size_t size)
{
    static ia_pcfg g;
    static ia_earley ep;
    static unsigned char chart[1 << 16];
    static char tree[4096];
    ia_pcfg_error perr;
    if (ia_pcfg_parse((const char *)data, size, &g, &perr) == IA_OK && ia_earley_init_online(&ep, &g, chart, sizeof chart) == IA_OK) {
        int k, t;
        static ia_earley full;
        static unsigned char chart2[1 << 16];
        int have_full = ia_earley_init(&full, &g, chart2, sizeof chart2) == IA_OK;
        for (k = 0; k < 24; k++) { /* the terminals in turn, two candidates a segment */
            ia_cand c[2];
            ia_prob post[2], ins[2];
            for (t = 0; t < 2; t++) {
                int sym = (k * 7 + t * 3) % g.nsym;
                c[t].sym = ia_pcfg_symbol_name(&g, sym);
                c[t].like = ia_prob_from_ratio((unsigned)(k + t + 1), 32);
            }
            if (ia_earley_step(&ep, c, 2) != IA_OK) break;
            if (have_full && ia_earley_step(&full, c, 2) == IA_OK) (void)ia_earley_tree(&full, tree, sizeof tree);
            ins[0] = ep.inside;
            ins[1] = ep.prefix;
            ia_posteriors(ins, NULL, 2, post);
        }
    }
    return 0;
}

/* ---- probability strings ---- */
static int fuzz_prob(const uint8_t *data, size_t size)
{
    ia_prob p, q;
    if (ia_prob_parse((const char *)data, size, &p) == IA_OK) {
        q = ia_prob_mul(p, p);
        q = ia_prob_add(q, ia_prob_div(p, ia_prob_from_ratio(3, 7)));
        (void)ia_prob_sub(q, p);
        (void)ia_prob_log2(q);
        (void)ia_prob_to_fix(p);
    }
    return 0;
}

/* ---- primitive models ---- */
static int fuzz_prim(const uint8_t *data, size_t size)
{
    static ia_prim_model pm;
    static ia_fix feat[20 * INVANIM_PRIM_MAX_DIM];
    static char out[1 << 16];
    ia_prim_error perr;
    ia_cand cand[INVANIM_PRIM_MAX];
    int i;
    if (ia_prim_parse((const char *)data, size, &pm, &perr) == IA_OK) {
        for (i = 0; i < 20 * pm.dim; i++) feat[i] = (ia_fix)((uint32_t)i * 2654435761u) >> 8;
        (void)ia_prim_write(&pm, out, sizeof out);
        (void)ia_prim_candidates(&pm, feat, 3, 20, IA_FIX(30.0), cand);
    }
    return 0;
}

/* ---- PGM/PPM ---- */
static int fuzz_pnm(const uint8_t *data, size_t size)
{
    ia_pnm p;
    char msg[IA_ERRMSG];
    if (ia_pnm_read_mem(data, size, "fuzz.pnm", &p, msg, sizeof msg) == IA_OK) ia_pnm_free(&p);
    if (ia_pnm_read_gray_mem(data, size, "fuzz.pnm", &p, msg, sizeof msg) == IA_OK) ia_pnm_free(&p);
    return 0;
}

/* ---- WAV, and its samples through the sound features ---- */
#include "ia_wav.h"
static int fuzz_wav(const uint8_t *data, size_t size)
{
    ia_wav w;
    char msg[IA_ERRMSG];
    if (ia_wav_read_mem(data, size, "fuzz.wav", &w, msg, sizeof msg) == IA_OK) {
        ia_sound_params p;
        ia_sound s;
        ia_sound_frame fr[8];
        static uint8_t mem[1 << 16];
        size_t off = 0;
        ia_sound_default_params(&p, w.rate);
        if (ia_sound_work_bytes(&p) <= sizeof mem && ia_sound_init(&s, &p, mem, sizeof mem) == IA_OK)
            while (off < w.nsamples) {
                size_t used;
                int got = ia_sound_feed(&s, w.samples + off, w.nsamples - off, fr, 8, &used);
                if (got < 0 && got != IA_ERR_CAPACITY) break;
                if (used == 0 && got != IA_ERR_CAPACITY) break;
                off += used;
            }
        ia_wav_free(&w);
    }
    return 0;
}

/* ---- Y4M: the reader takes a path; the input goes through a memfd ---- */
#include "fuzz_memfd.h"

static int fuzz_y4m(const uint8_t *data, size_t size)
{
    ia_y4m_reader r;
    char err[IA_ERRMSG];
    if (ia_y4m_open(&r, as_file(data, size), err, sizeof err) != IA_OK) return 0;
    if (r.luma_bytes <= ((size_t)1 << 22)) { /* (the reader's own cap is INVANIM_MAX_IMAGE_DIM squared) */
        uint8_t *luma = (uint8_t *)malloc(r.luma_bytes + 1), *chroma = (uint8_t *)malloc(r.chroma_bytes + 1);
        int k;
        for (k = 0; luma && chroma && k < 64; k++)
            if (ia_y4m_read_frame(&r, luma, r.width, r.chroma == IA_Y4M_420 ? chroma : NULL, err, sizeof err) != IA_OK)
                break;
        free(luma);
        free(chroma);
    }
    ia_y4m_close(&r);
    return 0;
}

/* ---- models and the code that uses them ---- */
static uint32_t tail_word(const uint8_t *t, size_t n, size_t i)
{
    uint32_t v = 0;
    size_t k;
    if (!n) return (uint32_t)(i * 2654435761u);
    for (k = 0; k < 4; k++) v = v << 8 | t[(i * 4 + k) % n];
    return v;
}

static int fuzz_model(const uint8_t *data, size_t size)
{
    static ia_rec_model m, m2;
    static ia_rec_traj tr;
    static char text[1 << 17], text2[1 << 17];
    static ia_fix pts[64 * INVANIM_TRAJ_MAX_DIM];
    const uint8_t *sep = NULL, *tail;
    size_t mlen = size, tn = 0, i, n1, n2;
    ia_rec_error e;
    ia_rec_result res;
    for (i = 0; i + 4 <= size; i++)
        if (!memcmp(data + i, "\n%%\n", 4)) { sep = data + i; break; }
    if (sep) {
        mlen = (size_t)(sep - data) + 1;
        tail = sep + 4;
        tn = size - mlen - 3;
    } else {
        tail = data;
    }
    if (ia_rec_model_parse_ex((const char *)data, mlen, &m, &e) != IA_OK) return 0;
    /* written back and read again: the same text */
    n1 = ia_rec_model_write(&m, text, sizeof text);
    if (n1 < sizeof text) {
        if (ia_rec_model_parse_ex(text, n1, &m2, &e) != IA_OK) abort(); /* it wrote what it cannot read */
        n2 = ia_rec_model_write(&m2, text2, sizeof text2);
        if (n1 != n2 || memcmp(text, text2, n1)) abort();
    }
    if (m.kind == IA_REC_FLOW) {
        /* a 64x48 texture moved by the tail's bytes, watched frame by frame */
        static ia_watch w;
        static uint8_t img[64 * 48];
        static unsigned char work[1 << 20];
        ia_watch_event ev;
        ia_image im = {img, 64, 48, 64};
        int f, x, y, nf = 40;
        size_t need = ia_watch_work_bytes(48, 40, &m.flow);
        if (need > sizeof work || ia_watch_init(&w, NULL, &m, 64, 48, 8, 4, 48, 40, work, sizeof work) != IA_OK) return 0;
        for (f = 0; f < nf; f++) {
            int dx = (int)(tail_word(tail, tn, (size_t)f) % 7) - 3, dy = (int)(tail_word(tail, tn, (size_t)f + 99) % 5) - 2;
            for (y = 0; y < 48; y++)
                for (x = 0; x < 64; x++)
                    img[y * 64 + x] = (uint8_t)(((x + f * dx) * 37 ^ (y + f * dy) * 91) * 2654435761u >> 24);
            if (ia_watch_frame(&w, &im, &ev) != IA_OK) break;
            if (ev.kind == IA_WATCH_ACTION) {
                ia_cand cand[INVANIM_REC_MAX_CLASSES];
                (void)ia_watch_candidates(&w, &ev, cand, INVANIM_REC_MAX_CLASSES);
            }
        }
        ia_watch_flush(&w, &ev);
        return 0;
    }
    {
        /* a trajectory of n points in the model's space from the tail */
        int n = 2 + (int)(tail_word(tail, tn, 0) % 62), d, k;
        for (k = 0; k < n; k++)
            for (d = 0; d < m.dim; d++) pts[k * m.dim + d] = (ia_fix)tail_word(tail, tn, 1 + (size_t)(k * m.dim + d));
        if (m.kind == IA_REC_POSES) {
            /* the KL projection of vectors from the tail, then the motion channels */
            static ia_fix vec[INVANIM_KL_MAX_DIM], heading[64];
            static ia_vec3 pos[64];
            int axes = m.dim - 2 * m.motion;
            for (k = 0; k < n; k++) {
                for (d = 0; d < m.kl.dim; d++) vec[d] = (ia_fix)tail_word(tail, tn, 7 + (size_t)(k * 131 + d));
                ia_kl_project(&m.kl, vec, axes, pts + k * m.dim);
                heading[k] = (ia_fix)(tail_word(tail, tn, (size_t)k + 3) % (2 * IA_FIX_PI + 1)) - IA_FIX_PI;
                pos[k] = ia_vec3_make((ia_fix)tail_word(tail, tn, (size_t)k + 5), 0, (ia_fix)tail_word(tail, tn, (size_t)k + 11));
            }
            if (m.motion) ia_rec_motion_channels(&m, heading, pos, n, pts + axes, m.dim);
        }
        if (ia_rec_prepare(pts, n, m.dim, &m.match, &tr) == IA_OK && ia_rec_classify(&m, &tr, &res) == IA_OK) {
            if (res.score < 0) abort(); /* a distance is never negative */
        }
    }
    return 0;
}

#ifndef FUZZ_FN
#error "build with -DFUZZ_FN=fuzz_NAME (tests/fuzz.sh)"
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return FUZZ_FN(data, size);
}
