/*
 * port/ia_wav.c - WAV reading and writing (see ia_wav.h).
 *
 * The file is read whole into memory and parsed there, so a file and a
 * buffer go through the same checks.
 */
#define _POSIX_C_SOURCE 200809L

#include "ia_wav.h"
#include "ia_file.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint32_t ia__wav_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static unsigned ia__wav_u16(const uint8_t *p) { return (unsigned)p[0] | (unsigned)p[1] << 8; }

/* A chunk id for a message: printable or in hex. */
static void ia__wav_id(const uint8_t *p, char *buf)
{
    int i, ok = 1;
    for (i = 0; i < 4; i++)
        if (p[i] < 0x20 || p[i] > 0x7e) ok = 0;
    if (ok) {
        buf[0] = '\'';
        memcpy(buf + 1, p, 4);
        buf[5] = '\'';
        buf[6] = 0;
    } else {
        snprintf(buf, 16, "0x%02x%02x%02x%02x", p[0], p[1], p[2], p[3]);
    }
}

/* One sample (the file's encoding) scaled to 32 bits: the 16-bit result
 * times 2^16 before rounding (a float sample brought to the same scale). */
static int64_t ia__wav_sample(const uint8_t *p, int bits, int is_float)
{
    if (is_float) {
        double v;
        if (bits == 32) {
            float f;
            uint32_t u = ia__wav_u32(p);
            memcpy(&f, &u, 4);
            v = f;
        } else {
            uint64_t u = (uint64_t)ia__wav_u32(p) | (uint64_t)ia__wav_u32(p + 4) << 32;
            memcpy(&v, &u, 8);
        }
        if (!(v == v)) v = 0; /* NaN */
        if (v > 1.0) v = 1.0;
        if (v < -1.0) v = -1.0;
        return (int64_t)(v * 32768.0 * 65536.0);
    }
    /* products, not shifts: the values are negative half the time */
    switch (bits) {
    case 8: return (int64_t)((int)p[0] - 128) * 16777216;
    case 16: return (int64_t)(int16_t)ia__wav_u16(p) * 65536;
    case 24: {
        int32_t v = (int32_t)((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16);
        if (v & 0x800000) v -= 0x1000000;
        return (int64_t)v * 256;
    }
    default: return (int64_t)(int32_t)ia__wav_u32(p);
    }
}

ia_status ia_wav_read_mem(const uint8_t *buf, size_t len, const char *name, ia_wav *out, char *err,
                          size_t errlen)
{
    size_t pos, riff_end, data_at = 0, data_len = 0, i, frames;
    int have_fmt = 0, have_data = 0;
    unsigned tag = 0, channels = 0, bits = 0, align = 0;
    uint32_t rate = 0, byte_rate = 0;
    int is_float;
    int16_t *smp;
    char id[16];
    if (!name) name = "<memory>";
    if (!out) return ia_port_fail(err, errlen, IA_ERR_ARG, name, "no output struct");
    memset(out, 0, sizeof *out);
    if (!buf && len) return ia_port_fail(err, errlen, IA_ERR_ARG, name, "NULL buffer");
    if (len < 12)
        return ia_port_fail(err, errlen, IA_ERR_TRUNCATED, name,
                            "RIFF header: %lu bytes, shorter than the 12 of a RIFF header", (unsigned long)len);
    if (memcmp(buf, "RIFF", 4)) {
        ia__wav_id(buf, id);
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "RIFF header: id %s is not 'RIFF'", id);
    }
    if (memcmp(buf + 8, "WAVE", 4)) {
        ia__wav_id(buf + 8, id);
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "RIFF header: form %s is not 'WAVE'",
                            id);
    }
    riff_end = (size_t)ia__wav_u32(buf + 4);
    if (riff_end < 4)
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "RIFF header: size %lu is less than 4",
                            (unsigned long)riff_end);
    if (riff_end > len - 8)
        return ia_port_fail(err, errlen, IA_ERR_TRUNCATED, name,
                            "RIFF header: size %lu runs past the end of the file (%lu bytes follow it)",
                            (unsigned long)riff_end, (unsigned long)(len - 8));
    riff_end += 8;
    pos = 12;
    while (pos < riff_end) {
        size_t csize, left;
        if (riff_end - pos < 8)
            return ia_port_fail(err, errlen, IA_ERR_TRUNCATED, name,
                                "chunk header at byte %lu: %lu bytes left of the RIFF size, need 8", (unsigned long)pos,
                                (unsigned long)(riff_end - pos));
        ia__wav_id(buf + pos, id);
        csize = (size_t)ia__wav_u32(buf + pos + 4);
        left = riff_end - pos - 8;
        if (csize > left)
            return ia_port_fail(err, errlen, IA_ERR_TRUNCATED, name,
                                "%s chunk: size %lu runs past the end of the file (%lu bytes left)",
                                !memcmp(buf + pos, "data", 4) ? "data" : id, (unsigned long)csize, (unsigned long)left);
        if (!memcmp(buf + pos, "fmt ", 4)) {
            const uint8_t *f = buf + pos + 8;
            if (have_fmt) return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "fmt chunk: a second one");
            if (csize < 16)
                return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "fmt chunk: size %lu is less than 16",
                                    (unsigned long)csize);
            tag = ia__wav_u16(f);
            channels = ia__wav_u16(f + 2);
            rate = ia__wav_u32(f + 4);
            byte_rate = ia__wav_u32(f + 8);
            align = ia__wav_u16(f + 12);
            bits = ia__wav_u16(f + 14);
            if (tag == 0xFFFE) {
                unsigned cb;
                if (csize < 40)
                    return ia_port_fail(err, errlen, IA_ERR_FORMAT, name,
                                        "fmt chunk: size %lu is too short for WAVE_FORMAT_EXTENSIBLE (40)", (unsigned long)csize);
                cb = ia__wav_u16(f + 16);
                if (cb < 22)
                    return ia_port_fail(err, errlen, IA_ERR_FORMAT, name,
                                        "fmt chunk: extension size %u is less than 22", cb);
                tag = ia__wav_u16(f + 24); /* the sub-format GUID's first two bytes */
            }
            have_fmt = 1;
        } else if (!memcmp(buf + pos, "data", 4)) {
            if (have_data) return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "data chunk: a second one");
            if (!have_fmt)
                return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "data chunk: comes before the fmt chunk");
            data_at = pos + 8;
            data_len = csize;
            have_data = 1;
        }
        pos += 8 + csize;
        if ((csize & 1) && pos < riff_end) pos++; /* the pad byte */
    }
    if (!have_fmt) return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "fmt chunk: missing");
    if (tag != 1 && tag != 3)
        return ia_port_fail(err, errlen, IA_ERR_UNSUPPORTED, name,
                            "fmt chunk: format tag 0x%04x is not PCM (1) or IEEE float (3)", tag);
    is_float = tag == 3;
    if (channels < 1 || channels > 64)
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "fmt chunk: channels %u out of range (1..64)",
                            channels);
    if (rate < 1 || rate > 1000000)
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name,
                            "fmt chunk: sample_rate %lu out of range (1..1000000)", (unsigned long)rate);
    if (is_float ? (bits != 32 && bits != 64) : (bits != 8 && bits != 16 && bits != 24 && bits != 32))
        return ia_port_fail(err, errlen, bits == 0 || bits > 64 ? IA_ERR_FORMAT : IA_ERR_UNSUPPORTED, name,
                            "fmt chunk: bits_per_sample %u is not %s", bits, is_float ? "32 or 64 (float)" : "8, 16, 24 or 32 (PCM)");
    if (align != channels * (bits / 8))
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name,
                            "fmt chunk: block_align %u is not channels (%u) x bytes per sample (%u)", align,
                            channels, bits / 8);
    if ((uint64_t)byte_rate != (uint64_t)rate * align)
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name,
                            "fmt chunk: byte_rate %lu is not sample_rate (%lu) x block_align (%u)",
                            (unsigned long)byte_rate, (unsigned long)rate, align);
    if (!have_data) return ia_port_fail(err, errlen, IA_ERR_FORMAT, name, "data chunk: missing");
    if (data_len % align)
        return ia_port_fail(err, errlen, IA_ERR_FORMAT, name,
                            "data chunk: size %lu is not a whole number of %u-byte sample frames", (unsigned long)data_len,
                            align);
    frames = data_len / align;
    if (frames > (size_t)INT_MAX)
        return ia_port_fail(err, errlen, IA_ERR_TOO_BIG, name, "data chunk: %lu sample frames (at most %d)",
                            (unsigned long)frames, INT_MAX);
    smp = (int16_t *)malloc(frames ? frames * sizeof *smp : 1);
    if (!smp) return ia_port_fail(err, errlen, IA_ERR_NOMEM, name, "out of memory for %lu samples", (unsigned long)frames);
    for (i = 0; i < frames; i++) {
        const uint8_t *p = buf + data_at + i * align;
        int64_t sum = 0, v, half;
        unsigned c;
        for (c = 0; c < channels; c++) sum += ia__wav_sample(p + c * (bits / 8), (int)bits, is_float);
        /* mean of the channels, then the top 16 bits, rounded half away from 0 */
        half = (int64_t)channels << 15;
        v = sum >= 0 ? (sum + half) / ((int64_t)channels << 16) : -((-sum + half) / ((int64_t)channels << 16));
        if (v > 32767) v = 32767;
        if (v < -32768) v = -32768;
        smp[i] = (int16_t)v;
    }
    out->rate = (int)rate;
    out->channels = (int)channels;
    out->bits = (int)bits;
    out->is_float = is_float;
    out->nsamples = frames;
    out->samples = smp;
    ia_port_ok(err, errlen);
    return IA_OK;
}

ia_status ia_wav_read(const char *path, ia_wav *out, char *err, size_t errlen)
{
    FILE *f;
    uint8_t *buf = NULL;
    size_t len = 0, cap = 0;
    ia_status st;
    int is_stdin;
    if (!path) return ia_port_fail(err, errlen, IA_ERR_ARG, "(null)", "no path");
    if (!out) return ia_port_fail(err, errlen, IA_ERR_ARG, path, "no output struct");
    memset(out, 0, sizeof *out);
    is_stdin = strcmp(path, "-") == 0;
    f = is_stdin ? stdin : fopen(path, "rb");
    if (!f) return ia_port_fail(err, errlen, IA_ERR_IO, path, "cannot open: %s", strerror(errno));
    for (;;) {
        size_t got;
        if (len == cap) {
            size_t ncap = cap ? cap * 2 : 65536;
            uint8_t *nb = (uint8_t *)realloc(buf, ncap);
            if (!nb) {
                free(buf);
                if (!is_stdin) fclose(f);
                return ia_port_fail(err, errlen, IA_ERR_NOMEM, path, "out of memory reading the file");
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        int e = errno;
        free(buf);
        if (!is_stdin) fclose(f);
        return ia_port_fail(err, errlen, IA_ERR_IO, path, "read error: %s", strerror(e));
    }
    if (!is_stdin) fclose(f);
    st = ia_wav_read_mem(buf, len, is_stdin ? "<stdin>" : path, out, err, errlen);
    free(buf);
    return st;
}

ia_status ia_wav_write(const char *path, const int16_t *samples, size_t n, int rate, char *err,
                       size_t errlen)
{
    ia_file_out o;
    ia_status st;
    uint8_t h[44];
    size_t i;
    uint32_t data = (uint32_t)(n * 2);
    if (!path) return ia_port_fail(err, errlen, IA_ERR_ARG, "(null)", "no path");
    if ((!samples && n) || rate < 1 || rate > 1000000 || n > (size_t)(UINT32_MAX - 36) / 2)
        return ia_port_fail(err, errlen, IA_ERR_ARG, path, "bad samples, count or rate %d", rate);
    memcpy(h, "RIFF", 4);
#define IA__PUT32(p, v) ((p)[0] = (uint8_t)(v), (p)[1] = (uint8_t)((v) >> 8), (p)[2] = (uint8_t)((v) >> 16), (p)[3] = (uint8_t)((v) >> 24))
    IA__PUT32(h + 4, 36 + data);
    memcpy(h + 8, "WAVEfmt ", 8);
    IA__PUT32(h + 16, 16u);
    h[20] = 1; h[21] = 0; h[22] = 1; h[23] = 0;
    IA__PUT32(h + 24, (uint32_t)rate);
    IA__PUT32(h + 28, (uint32_t)rate * 2u);
    h[32] = 2; h[33] = 0; h[34] = 16; h[35] = 0;
    memcpy(h + 36, "data", 4);
    IA__PUT32(h + 40, data);
    st = ia_file_create(&o, path, err, errlen);
    if (st != IA_OK) return st;
    fwrite(h, 1, 44, o.f);
    for (i = 0; i < n && !ferror(o.f); i++) {
        uint8_t b[2];
        b[0] = (uint8_t)((uint16_t)samples[i] & 0xff);
        b[1] = (uint8_t)((uint16_t)samples[i] >> 8);
        fwrite(b, 1, 2, o.f);
    }
#undef IA__PUT32
    return ia_file_commit(&o, err, errlen);
}

void ia_wav_free(ia_wav *w)
{
    if (!w) return;
    free(w->samples);
    memset(w, 0, sizeof *w);
}
