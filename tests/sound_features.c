/*
 * tests/sound_features.c - a WAV's sound features per video frame (the
 * core's ia_sound through port/ia_wav), for the benches:
 *
 *   sound_features SOUND.wav [FPS]
 *
 * prints `frame power onset tempo_bpm beat_phase beat_conf` lines (FPS
 * default 25).
 */
#include <stdio.h>
#include <stdlib.h>

#include "ia_wav.h"
#include "invanim.h"

int main(int argc, char **argv)
{
    ia_wav w;
    char err[IA_ERRMSG];
    ia_sound_params p;
    ia_sound s;
    ia_sound_frame fr[64];
    size_t off = 0;
    void *mem;
    long t = 0;
    if (argc < 2) {
        fprintf(stderr, "usage: sound_features SOUND.wav [FPS]\n");
        return 2;
    }
    if (ia_wav_read(argv[1], &w, err, sizeof err) != IA_OK) {
        fprintf(stderr, "sound_features: %s\n", err);
        return 1;
    }
    ia_sound_default_params(&p, w.rate);
    if (argc > 2) p.fps_num = (int)(atof(argv[2]) * 1000 + 0.5), p.fps_den = 1000;
    mem = malloc(ia_sound_work_bytes(&p));
    if (!mem || ia_sound_init(&s, &p, mem, ia_sound_work_bytes(&p)) != IA_OK) {
        fprintf(stderr, "sound_features: %s: bad rate\n", argv[1]);
        return 1;
    }
    while (off < w.nsamples) {
        size_t used;
        int i, got = ia_sound_feed(&s, w.samples + off, w.nsamples - off, fr, 64, &used);
        if (got == IA_ERR_CAPACITY) got = 64;
        if (got < 0) break;
        for (i = 0; i < got; i++, t++)
            printf("%ld %.6f %.6f %.4f %.5f %.5f\n", t, ia_fix_to_double(fr[i].power), ia_fix_to_double(fr[i].onset),
                   ia_fix_to_double(fr[i].tempo_bpm), ia_fix_to_double(fr[i].beat_phase),
                   ia_fix_to_double(fr[i].beat_conf));
        off += used;
    }
    free(mem);
    ia_wav_free(&w);
    return 0;
}
