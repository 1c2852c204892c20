/*
 * port/ia_wav.h - WAV (RIFF WAVE) sound files in, mixed down to one channel.
 *
 * Reading: a RIFF "WAVE" file whose "fmt " chunk says PCM (format 1) with
 * 8 (unsigned), 16, 24 or 32 (signed, little-endian) bits per sample,
 * IEEE float (format 3) with 32 or 64 bits, or WAVE_FORMAT_EXTENSIBLE
 * (0xFFFE) whose sub-format is one of those two; any number of channels
 * (1..64) and any sample rate (1..1,000,000 Hz).  Chunks it does not need
 * (LIST, fact, cue, ...) are skipped, with their pad byte when their size
 * is odd.  The channels are averaged into one, and every sample is brought
 * to 16 bits: integer samples by rounding their top 16 bits, 8-bit ones as
 * (v - 128) * 256, float ones as round(v * 32768) clipped to -32768..32767.
 *
 * Hostile input: every field is checked before it is used, and a file that
 * lies about itself is an error naming the file and the field, e.g.
 *   "song.wav: data chunk: size 1843200 runs past the end of the file (1000 bytes left)"
 *   "song.wav: fmt chunk: block_align 3 is not channels (1) x bytes per sample (2)"
 * A RIFF size that disagrees with the file's length, a missing fmt or data
 * chunk, a data size that is not a whole number of sample frames, a chunk
 * running past the end are all errors (IA_ERR_FORMAT or IA_ERR_TRUNCATED);
 * a valid file in an encoding this does not read (A-law, mu-law, ADPCM,
 * 12-bit PCM) is IA_ERR_UNSUPPORTED naming the format tag.
 *
 * Errors: every call returns an ia_status and, when err is not NULL,
 * writes a message of at most errlen bytes naming the file and the field;
 * on success err is set to "".
 *
 * Writing (ia_wav_write): 16-bit PCM mono through ia_file.h (a temporary,
 * renamed into place once complete: nothing is destroyed on failure).
 */
#ifndef IA_WAV_H
#define IA_WAV_H

#include <stddef.h>
#include <stdint.h>

#include "ia_port.h"
#include "invanim.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ia_wav {
    int rate;           /* samples per second (per channel) */
    int channels;       /* the file's channels (mixed down in samples) */
    int bits;           /* the file's bits per sample */
    int is_float;       /* 1 for IEEE float samples */
    size_t nsamples;    /* sample frames */
    int16_t *samples;   /* malloc'd: nsamples mono samples */
} ia_wav;

/* Read a WAV file ("-" = standard input).  On failure *out is zeroed. */
ia_status ia_wav_read(const char *path, ia_wav *out, char *err, size_t errlen);
/* The same from memory; name (NULL: "<memory>") is what messages call it. */
ia_status ia_wav_read_mem(const uint8_t *buf, size_t len, const char *name, ia_wav *out, char *err,
                          size_t errlen);
/* Write n mono 16-bit samples at rate Hz. */
ia_status ia_wav_write(const char *path, const int16_t *samples, size_t n, int rate, char *err,
                       size_t errlen);
/* Free the samples and zero *w (safe on a zeroed or freed ia_wav). */
void ia_wav_free(ia_wav *w);

#ifdef __cplusplus
}
#endif
#endif /* IA_WAV_H */
