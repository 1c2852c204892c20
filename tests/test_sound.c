/*
 * tests/test_sound.c - WAV files (port/ia_wav.c) and the core's sound
 * features (section 20).
 *
 *  - WAV: every encoding the reader takes (PCM 8/16/24/32, float 32/64,
 *    WAVE_FORMAT_EXTENSIBLE), channels mixed down, unknown chunks skipped
 *    (odd sizes with their pad byte), each sample against the value it
 *    must give; bad headers (truncated, lying sizes, inconsistent fields,
 *    unsupported encodings), each an error naming the file and the field;
 *    a write read back.
 *  - features against truths: power against the sum of squares computed
 *    here; a click track at 100 bpm (tempo within 1%, phase 0 at the
 *    clicks); on a waltz of the dance data (skipped without ../shared),
 *    every output against a double-precision implementation of the same
 *    definitions written here (log2 from libm, the autocorrelation and the
 *    comb in double): power to 1e-6 relative, onsets to 1e-3, tempo and
 *    phase on 98% of the frames.
 */
#include <errno.h>
#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ia_wav.h"
#include "test.h"

/* ---- building WAV bytes ---- */
static uint8_t wbuf[1 << 16];
static size_t wlen;

static void put(const void *p, size_t n)
{
    memcpy(wbuf + wlen, p, n);
    wlen += n;
}
static void put16(unsigned v)
{
    uint8_t b[2] = {(uint8_t)v, (uint8_t)(v >> 8)};
    put(b, 2);
}
static void put32(uint32_t v)
{
    uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
    put(b, 4);
}
static void fix_riff(void)
{
    uint32_t v = (uint32_t)(wlen - 8);
    wbuf[4] = (uint8_t)v;
    wbuf[5] = (uint8_t)(v >> 8);
    wbuf[6] = (uint8_t)(v >> 16);
    wbuf[7] = (uint8_t)(v >> 24);
}

/* A WAV of nframes x channels samples given as doubles in [-1, 1]. */
static void make_wav(unsigned tag, int ext, unsigned channels, unsigned bits, uint32_t rate,
                     const double *v, size_t nframes, int list_chunk)
{
    size_t i, n = nframes * channels;
    unsigned align = channels * bits / 8;
    wlen = 0;
    put("RIFF", 4);
    put32(0);
    put("WAVE", 4);
    if (list_chunk) { /* an odd-sized chunk before fmt, with its pad byte */
        put("LIST", 4);
        put32(5);
        put("INFOx\0", 6);
    }
    put("fmt ", 4);
    put32(ext ? 40 : 16);
    put16(ext ? 0xFFFE : tag);
    put16(channels);
    put32(rate);
    put32(rate * align);
    put16(align);
    put16(bits);
    if (ext) {
        static const uint8_t guid_tail[14] = {0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80,
                                              0x00, 0x00, 0xAA, 0x00, 0x38, 0x9B, 0x71};
        put16(22);
        put16(bits);
        put32(0);
        put16(tag);
        put(guid_tail, 14);
    }
    put("fact", 4);
    put32(4);
    put32((uint32_t)nframes);
    put("data", 4);
    put32((uint32_t)(n * bits / 8));
    for (i = 0; i < n; i++) {
        double x = v[i];
        if (tag == 3 && bits == 32) {
            float f = (float)x;
            uint32_t u;
            memcpy(&u, &f, 4);
            put32(u);
        } else if (tag == 3) {
            uint64_t u;
            memcpy(&u, &x, 8);
            put32((uint32_t)u);
            put32((uint32_t)(u >> 32));
        } else if (bits == 8) {
            uint8_t b = (uint8_t)lround(x * 128 + 128 > 255 ? 255 : x * 128 + 128);
            put(&b, 1);
        } else if (bits == 16) {
            put16((unsigned)(uint16_t)(int16_t)lround(x * 32767));
        } else if (bits == 24) {
            int32_t s = (int32_t)lround(x * 8388607);
            uint8_t b[3] = {(uint8_t)s, (uint8_t)(s >> 8), (uint8_t)(s >> 16)};
            put(b, 3);
        } else {
            put32((uint32_t)(int32_t)llround(x * 2147483647.0));
        }
    }
    fix_riff();
}

/* What a sample must read as: the reader's rule from the stored integer. */
static int16_t expect16(unsigned tag, unsigned bits, const double *ch, unsigned channels)
{
    double sum = 0;
    unsigned c;
    for (c = 0; c < channels; c++) {
        double x = ch[c], s;
        if (tag == 3) {
            if (bits == 32) x = (float)x;
            s = x * 32768.0;
        } else if (bits == 8) {
            s = (double)((int)lround(x * 128 + 128 > 255 ? 255 : x * 128 + 128) - 128) * 256;
        } else if (bits == 16) {
            s = (double)lround(x * 32767);
        } else if (bits == 24) {
            s = (double)lround(x * 8388607) / 256.0;
        } else {
            s = (double)llround(x * 2147483647.0) / 65536.0;
        }
        sum += s;
    }
    sum /= channels;
    sum = sum >= 0 ? floor(sum + 0.5) : -floor(-sum + 0.5);
    if (sum > 32767) sum = 32767;
    if (sum < -32768) sum = -32768;
    return (int16_t)sum;
}

static void test_wav_formats(void)
{
    static const struct { unsigned tag; int ext; unsigned bits; } fm[] = {
        {1, 0, 8}, {1, 0, 16}, {1, 0, 24}, {1, 0, 32}, {3, 0, 32}, {3, 0, 64}, {1, 1, 24}, {3, 1, 32},
    };
    double v[3 * 200];
    size_t i, f;
    char err[IA_ERRMSG];
    for (i = 0; i < 3 * 200; i++) v[i] = 0.9 * sin(0.37 * (double)i) + (i % 7 == 0 ? 0.1 : -0.05);
    for (f = 0; f < sizeof fm / sizeof fm[0]; f++) {
        unsigned ch;
        for (ch = 1; ch <= 3; ch += 2) {
            ia_wav w;
            ia_status st;
            size_t k, bad = 0;
            make_wav(fm[f].tag, fm[f].ext, ch, fm[f].bits, 22050, v, 200, f % 2);
            st = ia_wav_read_mem(wbuf, wlen, "t.wav", &w, err, sizeof err);
            CHECK_MSG(st == IA_OK, "format %u/%u bits ch %u: %s", fm[f].tag, fm[f].bits, ch, err);
            if (st != IA_OK) continue;
            CHECK_EQ_INT(w.rate, 22050);
            CHECK_EQ_INT(w.channels, (int)ch);
            CHECK_EQ_INT(w.bits, (int)fm[f].bits);
            CHECK_EQ_INT((long)w.nsamples, 200);
            for (k = 0; k < 200; k++) {
                int16_t e = expect16(fm[f].tag, fm[f].bits, v + k * ch, ch);
                if (abs(w.samples[k] - e) > 0) bad++;
            }
            CHECK_MSG(bad == 0, "format %u/%u bits ch %u: %lu samples differ", fm[f].tag, fm[f].bits, ch,
                      (unsigned long)bad);
            ia_wav_free(&w);
        }
    }
}

/* Corrupt one field of a good file and check the message names it. */
static void expect_bad(const char *what, ia_status want, const char *field)
{
    ia_wav w;
    char err[IA_ERRMSG];
    ia_status st = ia_wav_read_mem(wbuf, wlen, "bad.wav", &w, err, sizeof err);
    CHECK_MSG(st == want, "%s: status %d, want %d (%s)", what, (int)st, (int)want, err);
    CHECK_MSG(strstr(err, "bad.wav: ") == err && strstr(err, field), "%s: message '%s' lacks '%s'", what,
              err, field);
    CHECK(w.samples == NULL && w.nsamples == 0);
}

static void set32(size_t at, uint32_t v)
{
    wbuf[at] = (uint8_t)v;
    wbuf[at + 1] = (uint8_t)(v >> 8);
    wbuf[at + 2] = (uint8_t)(v >> 16);
    wbuf[at + 3] = (uint8_t)(v >> 24);
}

static void test_wav_bad(void)
{
    double v[100];
    int i;
    size_t good;
    for (i = 0; i < 100; i++) v[i] = 0.5 * sin(i);
    /* fmt at 12 (size at 16, tag 20, channels 22, rate 24, byte_rate 28,
     * align 32, bits 34), fact at 36, data header at 48 (size at 52) */
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    good = wlen;
    wlen = 11;
    expect_bad("short", IA_ERR_TRUNCATED, "RIFF header");
    wlen = good;
    wbuf[0] = 'R', wbuf[1] = 'I', wbuf[2] = 'F', wbuf[3] = 'X';
    expect_bad("magic", IA_ERR_FORMAT, "'RIFX' is not 'RIFF'");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    memcpy(wbuf + 8, "AVI ", 4);
    expect_bad("form", IA_ERR_FORMAT, "form 'AVI ' is not 'WAVE'");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    wlen -= 10; /* truncated: the RIFF size now lies */
    expect_bad("truncated", IA_ERR_TRUNCATED, "RIFF header: size");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    set32(52, 100000); /* data size past the end */
    expect_bad("data size", IA_ERR_TRUNCATED, "data chunk: size 100000 runs past the end");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    set32(52, 199); /* not whole frames */
    fix_riff();
    expect_bad("data odd", IA_ERR_FORMAT, "data chunk: size 199");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    wbuf[32] = 3;
    expect_bad("align", IA_ERR_FORMAT, "block_align 3");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    set32(28, 16000);
    expect_bad("byte_rate", IA_ERR_FORMAT, "byte_rate 16000");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    wbuf[20] = 2; /* ADPCM */
    expect_bad("tag", IA_ERR_UNSUPPORTED, "format tag 0x0002");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    wbuf[22] = 0;
    expect_bad("channels", IA_ERR_FORMAT, "channels 0");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    set32(24, 0);
    expect_bad("rate", IA_ERR_FORMAT, "sample_rate 0");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    wbuf[34] = 12;
    expect_bad("bits", IA_ERR_UNSUPPORTED, "bits_per_sample 12");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    memcpy(wbuf + 12, "junk", 4);
    expect_bad("no fmt", IA_ERR_FORMAT, "data chunk: comes before the fmt chunk");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    memcpy(wbuf + 48, "junk", 4);
    expect_bad("no data", IA_ERR_FORMAT, "data chunk: missing");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    set32(16, 8);
    expect_bad("fmt short", IA_ERR_FORMAT, "fmt chunk: size 8");
    make_wav(1, 0, 1, 16, 16000, v, 100, 0);
    set32(4, 2);
    expect_bad("riff size", IA_ERR_FORMAT, "RIFF header: size 2");
}

#if !defined(__unix__) && !defined(__APPLE__)
static void test_wav_files(void) { SKIP("no POSIX files here (newlib): the WAV written and read back"); }
#else
static void test_wav_files(void)
{
    const char *build = getenv("IA_BUILD");
    char path[512], err[IA_ERRMSG];
    int16_t s[1000];
    ia_wav w;
    int i, same = 1;
    ia_status st;
    if (!build || !*build) build = "build";
    snprintf(path, sizeof path, "%s/test_sound.%ld.wav", build, (long)getpid());
    for (i = 0; i < 1000; i++) s[i] = (int16_t)(i * 61 - 30000);
    st = ia_wav_write(path, s, 1000, 8000, err, sizeof err);
    CHECK_MSG(st == IA_OK, "%s", err);
    st = ia_wav_read(path, &w, err, sizeof err);
    CHECK_MSG(st == IA_OK, "%s", err);
    CHECK_EQ_INT(w.rate, 8000);
    CHECK_EQ_INT((long)w.nsamples, 1000);
    for (i = 0; i < 1000 && st == IA_OK; i++) same &= w.samples[i] == s[i];
    CHECK(same);
    ia_wav_free(&w);
    unlink(path);
    st = ia_wav_read(path, &w, err, sizeof err);
    CHECK(st == IA_ERR_IO && strstr(err, path) && strstr(err, "cannot open"));
}
#endif

/* ---- features: a double-precision implementation of the definitions ---- */
typedef struct ref_frame {
    double power, onset, bpm, phase;
} ref_frame;

static int ref_features(const int16_t *x, size_t n, int rate, ref_frame *out, int maxf)
{
    int hop = (rate + 50) / 100, lmin, lmax, W = 512, k = 0, nf = 0, hn = 0, have = 0, t = 0;
    double *ring, *ac, *wt, l1p = 0, l2p = 0, mean = 0, fpow = 0, fon = 0, period = 0, phase = 0;
    double e1 = 0, e2 = 0, last = 0;
    long hops = 0, fh = 0;
    size_t i;
    int64_t next;
    lmin = (int)(60.0 * rate / (hop * 220.0));
    lmax = (int)ceil(60.0 * rate / (hop * 50.0) - 1e-9);
    if (lmin < 2) lmin = 2;
    ring = calloc((size_t)W, sizeof *ring);
    ac = calloc((size_t)lmax + 2, sizeof *ac);
    wt = calloc((size_t)lmax + 2, sizeof *wt);
    for (i = 1; i <= (size_t)lmax + 1; i++) {
        double u = log2((double)rate / (2.0 * hop * (double)i)) / 1.5;
        wt[i] = 1.0 / (1.0 + u * u);
    }
    while ((2 << k) <= W) k++;
    next = (int64_t)rate / 25;
    for (i = 0; i < n && nf < maxf; i++) {
        double v = x[i], d = v - last;
        fpow += (v / 32768.0) * (v / 32768.0);
        e1 += v * v;
        e2 += d * d;
        last = v;
        if (++hn == hop) {
            double l1 = log2(e1 + 64.0 * hop), l2 = log2(e2 + 64.0 * hop), o = 0, c;
            int l, cur = (int)(hops % W);
            if (have) o = fmax(0, l1 - l1p) + fmax(0, l2 - l2p);
            have = 1;
            l1p = l1, l2p = l2, e1 = e2 = 0, hn = 0;
            fon += o, fh++;
            mean += (o - mean) / 128;
            c = o - mean;
            ring[cur] = c;
            for (l = 0; l <= lmax + 1; l++) ac[l] += c * ring[(cur - l + W) % W] - ac[l] / (1 << k);
            hops++;
            if (period > 0) phase = fmod(phase + 1.0 / period, 1.0);
        }
        if ((int64_t)i + 1 == next) {
            ref_frame *f = &out[nf++];
            f->power = fpow;
            f->onset = fh ? fon / fh : 0;
            f->bpm = 0;
            if (hops >= 2 * lmax && ac[0] > 0) {
                int l, best = -1;
                double bs = 0;
                for (l = lmin; l <= lmax; l++)
                    if (ac[l] > 0 && (best < 0 || ac[l] * wt[l] > bs)) best = l, bs = ac[l] * wt[l];
                if (best < 0) {
                    period = 0;
                } else {
                    double a = ac[best - 1], b = ac[best], cc = ac[best + 1], den = a - 2 * b + cc, dl = 0;
                    int first = period == 0, phi, pint, bphi = 0, cur = (int)((hops - 1) % W);
                    double bsum = -1e300;
                    if (den < 0) dl = fmax(-0.5, fmin(0.5, (a - cc) / (2 * den)));
                    period = best + dl;
                    pint = (int)floor(period + 0.5);
                    for (phi = 0; phi < pint; phi++) {
                        double sum = 0;
                        int kk;
                        for (kk = 0;; kk++) {
                            long back = phi + (long)floor(kk * period + 0.5);
                            if (back >= W || back >= hops) break;
                            sum += ring[(cur - back + W) % W];
                        }
                        if (sum > bsum) bsum = sum, bphi = phi;
                    }
                    {
                        double meas = bphi / period, e = meas - phase;
                        e -= floor(e + 0.5);
                        phase = first ? meas : fmod(phase + e / 4 + 1.0, 1.0);
                    }
                }
            }
            if (period > 0) f->bpm = 60.0 * rate / (hop * period), f->phase = phase;
            else f->phase = 0;
            fpow = fon = 0, fh = 0;
            t++;
            next = (int64_t)(t + 1) * rate / 25;
        }
    }
    free(ring), free(ac), free(wt);
    return nf;
}

static int run_core(const int16_t *x, size_t n, int rate, ia_sound_frame *out, int maxf)
{
    ia_sound_params p;
    ia_sound s;
    void *mem;
    size_t off = 0;
    int nf = 0;
    ia_sound_default_params(&p, rate);
    mem = malloc(ia_sound_work_bytes(&p));
    if (!mem || ia_sound_init(&s, &p, mem, ia_sound_work_bytes(&p)) != IA_OK) {
        free(mem);
        return -1;
    }
    /* in uneven pieces, as a stream comes */
    while (off < n) {
        size_t piece = 37 + (off * 7919) % 1500, used;
        int got;
        if (piece > n - off) piece = n - off;
        got = ia_sound_feed(&s, x + off, piece, out + nf, maxf - nf, &used);
        if (got < 0) break;
        nf += got;
        off += used;
    }
    free(mem);
    return nf;
}

static double circ(double a, double b)
{
    double d = a - b;
    d -= floor(d + 0.5);
    return fabs(d);
}

static void test_clicks(void)
{
    /* 20 s at 16 kHz: a 5 ms burst of a 2 kHz tone every 0.6 s (100 bpm),
     * starting at 0.25 s, over quiet noise */
    int rate = 16000, n = 20 * 16000, i, nf, good = 0, tot = 0, pgood = 0, ptot = 0;
    int16_t *x = malloc((size_t)n * sizeof *x);
    ia_sound_frame *f = malloc(600 * sizeof *f);
    unsigned r = 1;
    double pw = 0;
    for (i = 0; i < n; i++) {
        double t = (double)i / rate, ph = fmod(t - 0.25 + 6.0, 0.6);
        r = r * 1103515245u + 12345u;
        x[i] = (int16_t)((int)((r >> 16) % 41) - 20);
        if (t >= 0.25 && ph < 0.005) x[i] = (int16_t)(x[i] + 12000 * sin(2 * 3.14159265358979 * 2000 * t));
    }
    nf = run_core(x, (size_t)n, rate, f, 600);
    CHECK_EQ_INT(nf, 500);
    for (i = 0; i < 640; i++) pw += ((double)x[i] / 32768) * ((double)x[i] / 32768);
    CHECK_NEAR(ia_fix_to_double(f[0].power), pw, 2e-5);
    for (i = 250; i < nf; i++) { /* after 10 s */
        double t_end = (i + 1) / 25.0, since = fmod(t_end - 0.25 + 6.0, 0.6) / 0.6;
        tot++;
        if (fabs(ia_fix_to_double(f[i].tempo_bpm) - 100.0) <= 1.0) good++;
        ptot++;
        if (circ(ia_fix_to_double(f[i].beat_phase), since) < 0.06) pgood++;
    }
    printf("clicks at 100 bpm: tempo within 1%% on %d/%d frames, phase within 0.06 on %d/%d; frame 400: %.2f bpm, phase %.3f (true %.3f)\n",
           good, tot, pgood, ptot, ia_fix_to_double(f[400].tempo_bpm), ia_fix_to_double(f[400].beat_phase),
           fmod(401 / 25.0 - 0.25 + 6.0, 0.6) / 0.6);
    CHECK(good == tot);
    CHECK(pgood >= tot * 95 / 100);
    free(x);
    free(f);
}

static void test_dance_music(void)
{
    const char *data = ia_t_data_dir();
    char path[600], err[IA_ERRMSG];
    ia_wav w;
    ia_sound_frame *f;
    ref_frame *rf;
    int nf, nr, i, tv = 0, tgood = 0, pgood = 0, obad = 0;
    double pmax = 0;
    if (!data) {
        SKIP("../shared/data absent: the dance music");
        return;
    }
    snprintf(path, sizeof path, "%s/audio-motion/tang2018/DANCE_W_24/dance_mono16k.wav", data);
    if (ia_wav_read(path, &w, err, sizeof err) != IA_OK) {
        SKIP("%s", err);
        return;
    }
    CHECK_EQ_INT(w.rate, 16000);
    CHECK_EQ_INT(w.channels, 1);
    f = malloc(4000 * sizeof *f);
    rf = malloc(4000 * sizeof *rf);
    nf = run_core(w.samples, w.nsamples, w.rate, f, 4000);
    nr = ref_features(w.samples, w.nsamples, w.rate, rf, 4000);
    CHECK_EQ_INT(nf, nr);
    CHECK(nf >= 970); /* the skeleton's 970 frames */
    for (i = 0; i < nf && i < nr; i++) {
        double p = ia_fix_to_double(f[i].power), b = ia_fix_to_double(f[i].tempo_bpm);
        if (fabs(p - rf[i].power) > 1e-6 * rf[i].power + 1.0 / 65536) obad++;
        if (fabs(ia_fix_to_double(f[i].onset) - rf[i].onset) > 1e-3) obad++;
        if (p > pmax) pmax = p;
        if (rf[i].bpm > 0 || b > 0) {
            tv++;
            if (fabs(b - rf[i].bpm) <= 0.002 * rf[i].bpm) tgood++;
            if (circ(ia_fix_to_double(f[i].beat_phase), rf[i].phase) < 0.01) pgood++;
        }
    }
    printf("DANCE_W_24 music: %d frames, max power %.2f, tempo known on %d, tempo as the double reference on %d, phase on %d; "
           "frame 600: %.2f bpm (reference %.2f)\n",
           nf, pmax, tv, tgood, pgood, ia_fix_to_double(f[600].tempo_bpm), rf[600].bpm);
    CHECK_EQ_INT(obad, 0);
    CHECK(tv > nf * 3 / 4);
    CHECK(tgood >= tv * 98 / 100);
    CHECK(pgood >= tv * 98 / 100);
    ORACLE("w24_bpm600", ia_fix_to_double(f[600].tempo_bpm), 1e-3);
    ORACLE("w24_phase600", ia_fix_to_double(f[600].beat_phase), 1e-4);
    free(f);
    free(rf);
    ia_wav_free(&w);
}

static void test_sound_args(void)
{
    ia_sound_params p;
    ia_sound s;
    char mem[64];
    ia_sound_frame fr[1];
    int16_t x[2000] = {0};
    size_t used;
    ia_sound_default_params(&p, 16000);
    CHECK(ia_sound_work_bytes(&p) > 0);
    CHECK(ia_sound_init(&s, &p, mem, sizeof mem) == IA_ERR_NOMEM);
    p.window_hops = 100; /* shorter than 2 * 120 + 1 lags */
    CHECK(ia_sound_work_bytes(&p) == 0);
    CHECK(ia_sound_init(&s, &p, mem, sizeof mem) == IA_ERR_ARG);
    ia_sound_default_params(&p, 0);
    CHECK(ia_sound_init(&s, &p, mem, sizeof mem) == IA_ERR_ARG);
    {
        void *m;
        ia_sound_default_params(&p, 16000);
        m = malloc(ia_sound_work_bytes(&p));
        CHECK(ia_sound_init(&s, &p, m, ia_sound_work_bytes(&p)) == IA_OK);
        /* 2000 samples are 3 frames: one fits */
        CHECK(ia_sound_feed(&s, x, 2000, fr, 1, &used) == IA_ERR_CAPACITY);
        CHECK_EQ_INT((long)used, 1279);
        CHECK(ia_sound_feed(&s, x + used, 2000 - used, fr, 1, &used) == IA_ERR_CAPACITY);
        CHECK_EQ_INT((long)used, 640);
        free(m);
    }
    /* 29.97 fps at 48 kHz: frame t starts at floor(t 48000 1001 / 30000) */
    p.rate = 48000, p.fps_num = 30000, p.fps_den = 1001;
    CHECK_EQ_INT((long)ia_sound_frame_start(&p, 7), (long)(7LL * 48000 * 1001 / 30000));
    CHECK_EQ_INT((long)ia_sound_frame_start(&p, 123457), (long)(123457LL * 48000 * 1001 / 30000));
}

/* ---- the drive form and skipped equations ---- */
static void test_sam_drive(void)
{
    enum { T = 4000 };
    static ia_fix x[T], y[T], u[T], yj[T];
    static unsigned char skip[T];
    ia_sam_channel ch[1];
    ia_sam_model md;
    ia_sam_clip clip;
    unsigned r = 11;
    double v = 0, sc, z[3], hist = 0, gy, sumd = 0;
    int t;
    ia_status st;
    /* y = 5 + 2 u + v, u a beat's cosine, v = 0.8 v_{t-1} + noise: the
     * drive form finds the drive and the disturbance's pole */
    for (t = 0; t < T; t++) {
        double n;
        r = r * 1103515245u + 12345u;
        n = (((r >> 16) % 2001) / 1000.0 - 1.0) * 0.3;
        v = 0.8 * v + n;
        x[t] = IA_FIX_ONE;
        u[t] = ia_fix_from_double(cos(t * 0.6));
        y[t] = ia_fix_from_double(5 + 2 * cos(t * 0.6) + v);
        /* v alone with one frame a turn off (30 = 100 noise steps), marked
         * as not continuous with the frame before and after */
        yj[t] = ia_fix_from_double(v + (t == 2000 ? 30.0 : 0.0));
        skip[t] = t == 2000 || t == 2001;
    }
    memset(&clip, 0, sizeof clip);
    clip.nframes = T, clip.x = x, clip.u = u, clip.y = y;
    memset(&md, 0, sizeof md);
    md.m = 0, md.n = 1, md.nu = 1, md.nch = 1, md.ch = ch, md.form = IA_SAM_DRIVE;
    st = ia_sam_learn(&md, &clip, 1);
    CHECK_MSG(st == IA_OK, "drive learn: %s", ia_strerror(st));
    sc = ia_fix_to_double(ch[0].scale);
    CHECK_NEAR(ia_fix_to_double(ch[0].c[0]) * sc, 2.0, 0.05);
    CHECK_NEAR(ia_fix_to_double(ch[0].mean) + ia_fix_to_double(ch[0].a[0]) * sc, 5.0, 0.05);
    CHECK_NEAR(ia_fix_to_double(ch[0].b[0]), 0.8, 0.03);
    /* the one-step residual is the noise's (0.3 / sqrt(3)) */
    CHECK_NEAR(ia_fix_to_double(ch[0].resid) * sc, 0.3 / sqrt(3.0), 0.01);
    /* generated without innovation: exactly the drive */
    {
        ia_fix h[1] = {0}, yo;
        for (t = 0; t < 50; t++) {
            ia_sam_step(&md, x[t], &u[t], NULL, h, &yo);
            gy = ia_fix_to_double(yo);
            z[0] = ia_fix_to_double(ch[0].mean) + sc * ia_fix_to_double(ia_sam_drive(&md, 0, x[t], &u[t]));
            sumd += fabs(gy - z[0]);
        }
        CHECK_NEAR(sumd / 50, 0.0, 1e-3);
        (void)hist;
    }
    /* the jump: without the mark it dominates the residual, with it not */
    clip.y = yj;
    md.form = IA_SAM_EQ10, md.nu = 0;
    st = ia_sam_learn(&md, &clip, 1);
    CHECK_MSG(st == IA_OK, "jump learn: %s", ia_strerror(st));
    z[1] = ia_fix_to_double(ch[0].resid) * ia_fix_to_double(ch[0].scale);
    clip.skip = skip;
    st = ia_sam_learn(&md, &clip, 1);
    CHECK_MSG(st == IA_OK, "skip learn: %s", ia_strerror(st));
    CHECK_NEAR(ia_fix_to_double(ch[0].b[0]), 0.8, 0.05);
    z[2] = ia_fix_to_double(ch[0].resid) * ia_fix_to_double(ch[0].scale);
    CHECK_NEAR(z[2], 0.3 / sqrt(3.0), 0.01);
    CHECK_MSG(z[1] > 2 * z[2], "the unmarked jump raises the residual (%g vs %g)", z[1], z[2]);
}

/* ---- the sound-action model ---- */
static void test_sam(void)
{
    enum { T = 3000, NCH = 2 };
    static ia_fix x[T], y[T * NCH], u[T];
    ia_sam_channel ch[NCH];
    ia_sam_model md;
    ia_sam_clip clip[2];
    double ys[NCH][3] = {{0}}, xs = 0;
    unsigned r = 7;
    int t, c;
    ia_status st;
    /* closed forms of the stability test */
    {
        ia_fix b1[2] = {IA_FIX(1.4), IA_FIX(-0.45)};   /* roots 0.9, 0.5 */
        ia_fix b2[2] = {IA_FIX(1.51), IA_FIX(-0.505)}; /* roots 1.01, 0.5 */
        /* a complex pair of radius 0.99 at 0.3 rad */
        ia_fix b3[2] = {IA_FIX(2 * 0.99 * 0.955336489), IA_FIX(-0.99 * 0.99)};
        ia_fix b4[1] = {IA_FIX(-0.999)};
        CHECK(ia_sam_stable(b1, 2, IA_FIX_ONE));
        CHECK(!ia_sam_stable(b2, 2, IA_FIX_ONE));
        CHECK(ia_sam_stable(b3, 2, IA_FIX(0.995)));
        CHECK(!ia_sam_stable(b3, 2, IA_FIX(0.98)));
        CHECK(ia_sam_stable(b4, 1, IA_FIX_ONE));
        CHECK(!ia_sam_stable(b4, 1, IA_FIX(0.99)));
    }
    /* two channels from known coefficients, x a positive "power" */
    for (t = 0; t < T; t++) {
        double xv, n1, n2, y0, y1;
        r = r * 1103515245u + 12345u;
        xv = 2.0 + 1.5 * sin(t * 0.05) + ((r >> 16) % 1000) / 1000.0;
        r = r * 1103515245u + 12345u;
        n1 = (((r >> 16) % 2001) / 1000.0 - 1.0) * 0.02;
        r = r * 1103515245u + 12345u;
        n2 = (((r >> 16) % 2001) / 1000.0 - 1.0) * 0.02;
        x[t] = ia_fix_from_double(xv);
        u[t] = ia_fix_from_double(cos(t * 0.3));
        /* ch 0: 10 + 3 x - 0.5 x^2 + 1.2 y1 - 0.5 y2 + 2 u (deg-like values) */
        y0 = 10 + 3 * xv - 0.5 * xv * xv + 2 * cos(t * 0.3) + n1;
        if (t >= 2) y0 += 1.2 * ys[0][1] - 0.5 * ys[0][2];
        /* ch 1: an unstable AR: y = 1.001 y1 + 0.2 x (grows to about 9000) */
        y1 = 0.2 * xv + n2 + (t >= 1 ? 1.001 * ys[1][1] : 0);
        ys[0][2] = ys[0][1], ys[0][1] = y0;
        ys[1][2] = ys[1][1], ys[1][1] = y1;
        y[t * NCH + 0] = ia_fix_from_double(y0);
        y[t * NCH + 1] = ia_fix_from_double(y1);
        xs += xv;
    }
    xs /= T;
    memset(clip, 0, sizeof clip);
    clip[0].nframes = 2000, clip[0].x = x, clip[0].u = u, clip[0].y = y;
    clip[1].nframes = T - 2000, clip[1].x = x + 2000, clip[1].u = u + 2000, clip[1].y = y + 2000 * NCH;
    memset(&md, 0, sizeof md);
    md.m = 2, md.n = 2, md.nu = 1, md.nch = NCH, md.ch = ch;
    st = ia_sam_learn(&md, clip, 2);
    CHECK_MSG(st == IA_OK, "learn: %s", ia_strerror(st));
    {
        double sc = ia_fix_to_double(ch[0].scale), xsc = ia_fix_to_double(md.x_scale);
        CHECK_NEAR(xsc, xs, TOLS(1e-3, 1e-4));
        CHECK_NEAR(ia_fix_to_double(ch[0].b[0]), 1.2, 0.01);
        CHECK_NEAR(ia_fix_to_double(ch[0].b[1]), -0.5, 0.01);
        CHECK_NEAR(ia_fix_to_double(ch[0].a[1]) * sc / xsc, 3.0, 0.05);
        CHECK_NEAR(ia_fix_to_double(ch[0].a[2]) * sc / (xsc * xsc), -0.5, 0.01);
        CHECK_NEAR(ia_fix_to_double(ch[0].c[0]) * sc, 2.0, 0.02);
        CHECK_NEAR(ia_fix_to_double(ch[0].damp), 1.0, 0);
        /* the noise's RMS is 0.02 / sqrt(3) */
        CHECK_NEAR(ia_fix_to_double(ch[0].resid) * sc, 0.02 / sqrt(3.0), 0.002);
        ORACLE("sam_b1", ia_fix_to_double(ch[0].b[0]), 2e-3);
        ORACLE("sam_a1", ia_fix_to_double(ch[0].a[1]), 2e-3);
        printf("eq. (10) on known coefficients: b = %.4f %.4f (1.2 -0.5), a1 %.4f (3), a2 %.4f (-0.5), c %.4f (2)\n",
               ia_fix_to_double(ch[0].b[0]), ia_fix_to_double(ch[0].b[1]),
               ia_fix_to_double(ch[0].a[1]) * sc / xsc, ia_fix_to_double(ch[0].a[2]) * sc / (xsc * xsc),
               ia_fix_to_double(ch[0].c[0]) * sc);
    }
    CHECK_EQ_INT(md.damped, 1); /* channel 1, an explosive one, is damped */
    /* the diverging channel alone, n = 1: damped, and then stable */
    md.m = 1, md.n = 1, md.nu = 0, md.nch = 1, md.ch = ch + 1;
    for (t = 0; t < T; t++) y[t] = y[t * NCH + 1];
    clip[0].nframes = T, clip[0].u = NULL;
    st = ia_sam_learn(&md, clip, 1);
    CHECK_MSG(st == IA_OK, "learn: %s", ia_strerror(st));
    CHECK_EQ_INT(md.damped, 1);
    CHECK(ch[1].damp < IA_FIX_ONE && ch[1].damp > IA_FIX(0.9));
    CHECK(ia_sam_stable(ch[1].b, 1, IA_FIX(0.995)));
    printf("unstable channel (b1 1.001 as generated): damped by %.4f to b1 = %.4f\n", ia_fix_to_double(ch[1].damp),
           ia_fix_to_double(ch[1].b[0]));
    /* generation stays bounded on the damped model: within the steady
     * state a1 x / (1 - b1) of the largest x */
    {
        ia_fix hist[1] = {0}, out[1];
        double mx = 0, bound;
        for (t = 0; t < 20000; t++) {
            ia_sam_step(&md, x[t % T], NULL, NULL, hist, out);
            mx = fmax(mx, fabs(ia_fix_to_double(out[0]) - ia_fix_to_double(ch[1].mean)));
        }
        bound = ia_fix_to_double(ch[1].scale) * (fabs(ia_fix_to_double(ch[1].a[0])) + 8 * fabs(ia_fix_to_double(ch[1].a[1]))) /
                (1 - ia_fix_to_double(ch[1].b[0]));
        printf("damped channel: generated within %.1f of its mean over 20000 frames (bound %.1f)\n", mx, bound);
        CHECK(mx <= bound * 1.01);
    }
    (void)c;
    /* too few frames, bad orders */
    clip[0].nframes = 5;
    CHECK(ia_sam_learn(&md, clip, 1) == IA_ERR_ARG);
    md.m = IA_SAM_MAX_M + 1;
    CHECK(ia_sam_learn(&md, clip, 2) == IA_ERR_ARG);
}

int main(void)
{
    TEST_BEGIN("test_sound");
    test_wav_formats();
    test_wav_bad();
    test_wav_files();
    test_sound_args();
    test_clicks();
    test_dance_music();
    test_sam();
    test_sam_drive();
    return TEST_END();
}
