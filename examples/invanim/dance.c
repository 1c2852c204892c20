/*
 * invanim dance MODEL SOUND.wav -o OUT.bvh [--skeleton S.bvh]
 * invanim dance --scenario SCRIPT.txt SOUND.wav -o OUT.bvh [--skeleton S.bvh]
 *
 * Motion from sound alone with a sound-action model (eq. (10), the core's
 * ia_sam_*), learned by invanim learn-sound; with a scenario (the paper's
 * Fig. 11) each line picks the model for a stretch of the sound.
 *
 * Also what learn-sound shares: the sound's inputs per video frame, the
 * model file (invanim-sound-model 1) written and read.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "ia_wav.h"

static const char dance_help[] =
    "usage: invanim dance MODEL SOUND.wav -o OUT.bvh [--skeleton S.bvh] [--fade S] [--innovation K] [--seed N]\n"
    "       invanim dance --scenario SCRIPT.txt SOUND.wav -o OUT.bvh [--skeleton S.bvh] [--fade S]\n"
    "\n"
    "Generate a motion for SOUND.wav (any WAV invanim reads: PCM 8-32 bit or\n"
    "float, channels mixed down, any rate) with a sound-action model that\n"
    "invanim learn-sound wrote: per video frame (the model's frame rate) the\n"
    "sound's inputs (its power, and the onset and beat phase when the model\n"
    "uses them) drive every channel by eq. (10), from the mean pose; each\n"
    "channel is kept within the range seen in the learned clips; the channels\n"
    "the model holds (the root's horizontal position) keep their mean.  The\n"
    "BVH has as many frames as the sound has whole frames, on the model's\n"
    "skeleton (or S.bvh, which must have the same channels).\n"
    "\n"
    "--scenario SCRIPT.txt: lines `START_S END_S MODEL` (seconds, MODEL a path\n"
    "relative to the script's folder; `#` comments) pick the model for a\n"
    "stretch of the sound; before the first line's start the first model\n"
    "plays, in a gap or after the last line's end the last one keeps playing.\n"
    "At a change the new model starts from the motion so far (its past values\n"
    "are the last frames' values) and the output fades from the old model's\n"
    "to the new one's over --fade seconds (default 0.5), so it never jumps.\n"
    "Every model must be for the same channels (the same skeleton).\n"
    "\n"
    "  --innovation K  add K times each channel's one-step residual (the model's\n"
    "                  resid) as Gaussian noise to every step: a model with\n"
    "                  motion terms then moves as the learned motion does, where\n"
    "                  the bare recursion settles near the mean pose (default 1\n"
    "                  for eq. (10) models with motion terms, 0.125 for drive\n"
    "                  models (learn-sound --drive) with them, 0, deterministic\n"
    "                  as the paper's, without)\n"
    "  --seed N        the noise's seed (default 0; the same output for a seed)\n"
    "\n"
    "Prints `frames=N seconds=S models=K changes=C`.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (FILE:LINE named), 2 bad usage.\n";

/* ---- the sound's inputs ---- */

int cli_sound_inputs(const char *sub, const char *wav_path, double fps, int full, ia_fix **x_out, ia_fix **u_out,
                     int *nframes, double *bpm_median)
{
    ia_wav w;
    char err[IA_ERRMSG];
    ia_sound_params p;
    ia_sound s;
    void *mem;
    size_t need, off = 0;
    int maxf, nf = 0, i;
    ia_sound_frame *fr;
    ia_fix *x, *u = NULL;
    *x_out = NULL;
    if (u_out) *u_out = NULL;
    if (ia_wav_read(wav_path, &w, err, sizeof err) != IA_OK) {
        fprintf(stderr, "invanim %s: %s\n", sub, err);
        return 0;
    }
    ia_sound_default_params(&p, w.rate);
    p.fps_num = (int)floor(fps * 1000 + 0.5);
    p.fps_den = 1000;
    need = ia_sound_work_bytes(&p);
    if (need == 0) {
        fprintf(stderr, "invanim %s: %s: a sample rate of %d Hz is too low for %.3f video frames per second\n", sub,
                wav_path, w.rate, fps);
        ia_wav_free(&w);
        return 0;
    }
    maxf = (int)((double)w.nsamples * fps / w.rate) + 2;
    mem = malloc(need);
    fr = (ia_sound_frame *)malloc(sizeof *fr * (size_t)maxf);
    x = (ia_fix *)malloc(sizeof *x * (size_t)maxf);
    if (full) u = (ia_fix *)malloc(sizeof *u * (size_t)maxf * CLI_SOUND_NU);
    if (!mem || !fr || !x || (full && !u) || ia_sound_init(&s, &p, mem, need) != IA_OK) {
        fprintf(stderr, "invanim %s: out of memory\n", sub);
        free(mem), free(fr), free(x), free(u);
        ia_wav_free(&w);
        return 0;
    }
    while (off < w.nsamples) {
        size_t used;
        int got = ia_sound_feed(&s, w.samples + off, w.nsamples - off, fr + nf, maxf - nf, &used);
        if (got < 0) break;
        nf += got;
        off += used;
    }
    for (i = 0; i < nf; i++) {
        x[i] = fr[i].power;
        if (full) {
            double ph = ia_fix_to_double(fr[i].beat_phase) * 2 * 3.14159265358979323846;
            int k;
            u[i * CLI_SOUND_NU + 0] = fr[i].onset;
            for (k = 1; k <= CLI_SOUND_HARM; k++) {
                u[i * CLI_SOUND_NU + 2 * k - 1] = ia_fix_from_double(cos(k * ph));
                u[i * CLI_SOUND_NU + 2 * k] = ia_fix_from_double(sin(k * ph));
            }
        }
    }
    if (bpm_median) {
        /* the median of the known tempo */
        int n = 0, a, b;
        double *t = (double *)malloc(sizeof *t * (size_t)(nf + 1));
        *bpm_median = 0;
        if (t) {
            for (i = 0; i < nf; i++)
                if (fr[i].tempo_bpm > 0) t[n++] = ia_fix_to_double(fr[i].tempo_bpm);
            for (a = 1; a < n; a++)
                for (b = a; b > 0 && t[b - 1] > t[b]; b--) {
                    double q = t[b];
                    t[b] = t[b - 1], t[b - 1] = q;
                }
            if (n) *bpm_median = t[n / 2];
            free(t);
        }
    }
    free(mem);
    free(fr);
    ia_wav_free(&w);
    *x_out = x;
    if (u_out) *u_out = u;
    else free(u);
    *nframes = nf;
    return 1;
}

/* ---- the model file ---- */

void cli_sound_pick(const cli_sound_model *m, const ia_fix *all, ia_fix *u)
{
    int k, p = 0;
    if (m->onset) u[p++] = all[0];
    for (k = 1; k <= m->harm; k++) u[p++] = all[2 * k - 1], u[p++] = all[2 * k];
}

void cli_sound_model_free(cli_sound_model *m)
{
    free(m->ch);
    free(m->hold);
    free(m->lo);
    free(m->hi);
    free(m->skel_text);
    memset(m, 0, sizeof *m);
}

static void fmt_chan(const ia_skeleton *s, int c, char *buf, size_t cap)
{
    static const char *names[6] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
    int j, k;
    for (j = 0; j < s->njoints; j++)
        for (k = 0; k < s->j[j].nchannels; k++)
            if (s->j[j].first_channel + k == c) {
                snprintf(buf, cap, "%s.%s", s->j[j].name, names[s->j[j].channel[k]]);
                return;
            }
    snprintf(buf, cap, "channel%d", c);
}

int cli_write_sound_model(const char *sub, const char *path, const cli_sound_model *m)
{
    FILE *f;
    char *tmp, name[128];
    int c, k;
    f = cli_open_tmp(sub, path, &tmp);
    if (!f) return 0;
    {
        /* version 1 when it says all: eq. (10) at once, no input or the onset and one harmonic */
        int v2 = m->sam.form != IA_SAM_EQ10 || (m->sam.nu && (!m->onset || m->harm != 1));
        fprintf(f, "invanim-sound-model %d\n", v2 ? 2 : 1);
        if (m->sam.form == IA_SAM_DRIVE) {
            fprintf(f, "# the drive form per channel: y = mean + scale z, z_t = d_t + v_t, d_t = a0 + a1 xn + .. + am xn^m\n");
            fprintf(f, "#   + c . u_t, v_t = b1 v_{t-1} + .. + bn v_{t-n}, xn = power / power-scale (clamped to 0..8)\n");
        } else {
            fprintf(f, "# eq. (10) per channel: y = mean + scale z, z_t = a0 + a1 xn + .. + am xn^m + b1 z_{t-1} + ..\n");
            fprintf(f, "#   + bn z_{t-n} + c . u_t, xn = power / power-scale (clamped to 0..8)\n");
        }
        if (v2) fprintf(f, "form %s\n", m->sam.form == IA_SAM_DRIVE ? "drive" : "eq10");
        fprintf(f, "sound-order %d\nmotion-order %d\ninputs power", m->sam.m, m->sam.n);
        if (m->sam.nu) {
            int k;
            if (m->onset) fprintf(f, " onset");
            for (k = 1; k <= m->harm; k++) {
                if (k == 1) fprintf(f, " beat-cos beat-sin");
                else fprintf(f, " beat-cos%d beat-sin%d", k, k);
            }
        }
        fprintf(f, "\n");
    }
    fprintf(f, "power-scale %.9g\nfps %.6f\nclips %d\nframes %d\ndamped %d\nchannels %d\n",
            ia_fix_to_double(m->sam.x_scale), m->fps, m->clips, m->frames, m->sam.damped, m->sam.nch);
    for (c = 0; c < m->sam.nch; c++) {
        const ia_sam_channel *ch = &m->ch[c];
        fmt_chan(&m->skel, c, name, sizeof name);
        fprintf(f, "channel %d %s %s mean %.9g scale %.9g min %.9g max %.9g damp %.9g ridge %.9g resid %.9g a", c, name,
                m->hold[c] ? "hold" : "model", ia_fix_to_double(ch->mean), ia_fix_to_double(ch->scale),
                ia_fix_to_double(m->lo[c]), ia_fix_to_double(m->hi[c]), ia_fix_to_double(ch->damp),
                ia_fix_to_double(ch->ridge), ia_fix_to_double(ch->resid));
        for (k = 0; k <= m->sam.m; k++) fprintf(f, " %.9g", ia_fix_to_double(ch->a[k]));
        if (m->sam.n) {
            fprintf(f, " b");
            for (k = 0; k < m->sam.n; k++) fprintf(f, " %.9g", ia_fix_to_double(ch->b[k]));
        }
        if (m->sam.nu) {
            fprintf(f, " c");
            for (k = 0; k < m->sam.nu; k++) fprintf(f, " %.9g", ia_fix_to_double(ch->c[k]));
        }
        fprintf(f, "\n");
    }
    fprintf(f, "skeleton\n");
    {
        size_t need = ia_bvh_write_hierarchy(&m->skel, 0, NULL, 0);
        char *h = (char *)malloc(need + 1), *mo;
        if (!h) {
            fprintf(stderr, "invanim %s: out of memory\n", sub);
            cli_abort_tmp(f, tmp);
            return 0;
        }
        ia_bvh_write_hierarchy(&m->skel, 0, h, need + 1);
        mo = strstr(h, "MOTION");
        if (mo) *mo = 0; /* the hierarchy only */
        fputs(h, f);
        free(h);
    }
    return cli_commit_tmp(sub, path, f, tmp);
}

/* One number of a model line: word w (its name for the message). */
static int model_num(const char *path, int ln, const char *what, const char *w, double lo, double hi, ia_fix *out)
{
    double v;
    if (!w || cli_double_text(w, strlen(w), lo, hi, &v) != CLI_NUM_OK) {
        fprintf(stderr, "invanim dance: %s:%d: %s '%s' is not a number in %g..%g\n", path, ln, what, w ? w : "",
                lo, hi);
        return 0;
    }
    *out = ia_fix_from_double(v);
    return 1;
}

static char *next_line(char **p)
{
    char *l = *p, *e;
    if (!l || !*l) return NULL;
    e = strchr(l, '\n');
    if (e) {
        *e = 0;
        *p = e + 1;
    } else {
        *p = l + strlen(l);
    }
    if (e && e > l && e[-1] == '\r') e[-1] = 0;
    return l;
}

/* Split into at most max words (blank separated). */
static int words(char *l, char **w, int max)
{
    int n = 0;
    while (*l) {
        while (*l == ' ' || *l == '\t') l++;
        if (!*l) break;
        if (n == max) return max + 1;
        w[n++] = l;
        while (*l && *l != ' ' && *l != '\t') l++;
        if (*l) *l++ = 0;
    }
    return n;
}

int cli_read_sound_model(const char *sub, const char *path, cli_sound_model *m)
{
    size_t len;
    char *text = cli_read_text(sub, path, &len), *p, *l;
    int ln = 0, c, nch = -1, seen = 0, version;
    long v;
    memset(m, 0, sizeof *m);
    if (!text) return 0;
    p = text;
    l = next_line(&p);
    ln = 1;
    if (!l || (strcmp(l, "invanim-sound-model 1") && strcmp(l, "invanim-sound-model 2"))) {
        if (l && !strncmp(l, "invanim-sound-model ", 20))
            fprintf(stderr, "invanim %s: %s:1: '%s': this invanim reads invanim-sound-model 1 and 2\n", sub, path, l);
        else
            fprintf(stderr, "invanim %s: %s:1: not an invanim-sound-model 1 or 2 file\n", sub, path);
        free(text);
        return 0;
    }
    version = l[20] - '0';
    m->sam.m = m->sam.n = -1;
    while ((l = next_line(&p))) {
        char *w[3 + 10 + 2 * (IA_SAM_MAX_P + 3)];
        int nw;
        ln++;
        if (l[0] == '#' || !l[0]) continue;
        if (!strcmp(l, "skeleton")) break;
        nw = words(l, w, (int)(sizeof w / sizeof w[0]) - 1);
#define MBAD(...)                                                   \
    do {                                                            \
        fprintf(stderr, "invanim %s: %s:%d: ", sub, path, ln);      \
        fprintf(stderr, __VA_ARGS__);                               \
        fputc('\n', stderr);                                        \
        goto bad;                                                   \
    } while (0)
        if (nw < 2) MBAD("a key and its value expected");
        if (!strcmp(w[0], "sound-order") || !strcmp(w[0], "motion-order") || !strcmp(w[0], "clips") ||
            !strcmp(w[0], "frames") || !strcmp(w[0], "damped") || !strcmp(w[0], "channels")) {
            long hi = !strcmp(w[0], "sound-order") ? IA_SAM_MAX_M : !strcmp(w[0], "motion-order") ? IA_SAM_MAX_N
                                                                                                : 100000000L;
            if (nw != 2 || cli_long_text(w[1], strlen(w[1]), 0, hi, &v) != CLI_NUM_OK)
                MBAD("%s: '%s' is not an integer in 0..%ld", w[0], w[1], hi);
            if (!strcmp(w[0], "sound-order")) m->sam.m = (int)v;
            else if (!strcmp(w[0], "motion-order")) m->sam.n = (int)v;
            else if (!strcmp(w[0], "clips")) m->clips = (int)v;
            else if (!strcmp(w[0], "frames")) m->frames = (int)v;
            else if (!strcmp(w[0], "damped")) m->sam.damped = (int)v;
            else {
                if (v < 1 || v > INVANIM_MAX_JOINTS * 6) MBAD("channels: %ld out of range (1..%d)", v, INVANIM_MAX_JOINTS * 6);
                nch = (int)v;
                m->sam.nch = nch;
                m->ch = (ia_sam_channel *)calloc((size_t)nch, sizeof *m->ch);
                m->hold = (int *)calloc((size_t)nch, sizeof *m->hold);
                m->lo = (ia_fix *)calloc((size_t)nch, sizeof *m->lo);
                m->hi = (ia_fix *)calloc((size_t)nch, sizeof *m->hi);
                if (!m->ch || !m->hold || !m->lo || !m->hi) MBAD("out of memory");
            }
        } else if (!strcmp(w[0], "form")) {
            if (version < 2) MBAD("form: not a key of invanim-sound-model 1");
            if (nw == 2 && !strcmp(w[1], "eq10")) m->sam.form = IA_SAM_EQ10;
            else if (nw == 2 && !strcmp(w[1], "drive")) m->sam.form = IA_SAM_DRIVE;
            else MBAD("form: expected `eq10` or `drive`");
        } else if (!strcmp(w[0], "inputs")) {
            int k, i2 = 2, okin = nw >= 2 && !strcmp(w[1], "power");
            m->onset = m->harm = 0;
            if (okin && i2 < nw && !strcmp(w[i2], "onset")) m->onset = 1, i2++;
            for (k = 1; okin && i2 < nw; k++) {
                char cn[32], sn[32];
                if (k > CLI_SOUND_HARM) {
                    okin = 0;
                    break;
                }
                snprintf(cn, sizeof cn, k == 1 ? "beat-cos" : "beat-cos%d", k);
                snprintf(sn, sizeof sn, k == 1 ? "beat-sin" : "beat-sin%d", k);
                if (i2 + 1 >= nw || strcmp(w[i2], cn) || strcmp(w[i2 + 1], sn)) okin = 0;
                else m->harm = k, i2 += 2;
            }
            if (okin && version < 2 && !(nw == 2 || (m->onset && m->harm == 1 && nw == 5))) okin = 0;
            if (!okin && version < 2) MBAD("inputs: expected `power` or `power onset beat-cos beat-sin`");
            if (!okin)
                MBAD("inputs: expected `power`, then `onset` and `beat-cos beat-sin beat-cos2 beat-sin2 ..` "
                     "(up to %d harmonics), each optional", CLI_SOUND_HARM);
            m->sam.nu = m->onset + 2 * m->harm;
        } else if (!strcmp(w[0], "power-scale")) {
            if (nw != 2 || !model_num(path, ln, "power-scale", w[1], 1e-6, 32767, &m->sam.x_scale)) goto bad;
        } else if (!strcmp(w[0], "fps")) {
            ia_fix f;
            if (nw != 2 || !model_num(path, ln, "fps", w[1], 0.01, 10000, &f)) goto bad;
            cli_double_text(w[1], strlen(w[1]), 0.01, 10000, &m->fps);
        } else if (!strcmp(w[0], "channel")) {
            ia_sam_channel *ch;
            int k, i;
            static const char *keys[7] = {"mean", "scale", "min", "max", "damp", "ridge", "resid"};
            ia_fix vals[7];
            if (nch < 0 || m->sam.m < 0 || m->sam.n < 0) MBAD("a channel line before channels, sound-order and motion-order");
            if (cli_long_text(w[1], strlen(w[1]), 0, nch - 1, &v) != CLI_NUM_OK) MBAD("channel index '%s' is not in 0..%d", w[1], nch - 1);
            if (v != seen) MBAD("channel %ld where channel %d was expected (in order)", v, seen);
            c = (int)v;
            ch = &m->ch[c];
            if (nw != 3 + 1 + 14 + 1 + m->sam.m + 1 + (m->sam.n ? m->sam.n + 1 : 0) + (m->sam.nu ? m->sam.nu + 1 : 0))
                MBAD("channel %d: %d fields, expected %d for sound order %d, motion order %d and %d inputs", c, nw,
                     3 + 1 + 14 + 1 + m->sam.m + 1 + (m->sam.n ? m->sam.n + 1 : 0) + (m->sam.nu ? m->sam.nu + 1 : 0),
                     m->sam.m, m->sam.n, m->sam.nu);
            if (!strcmp(w[3], "hold")) m->hold[c] = 1;
            else if (strcmp(w[3], "model")) MBAD("channel %d: '%s' is not hold or model", c, w[3]);
            for (k = 0; k < 7; k++) {
                if (strcmp(w[4 + 2 * k], keys[k])) MBAD("channel %d: '%s' where %s was expected", c, w[4 + 2 * k], keys[k]);
                if (!model_num(path, ln, keys[k], w[5 + 2 * k], -32767, 32767, &vals[k])) goto bad;
            }
            ch->mean = vals[0], ch->scale = vals[1], m->lo[c] = vals[2], m->hi[c] = vals[3];
            ch->damp = vals[4], ch->ridge = vals[5], ch->resid = vals[6];
            if (ch->scale <= 0) MBAD("channel %d: scale must be positive", c);
            if (m->lo[c] > m->hi[c]) MBAD("channel %d: min above max", c);
            i = 18;
            if (strcmp(w[i], "a")) MBAD("channel %d: 'a' expected, not '%s'", c, w[i]);
            for (k = 0; k <= m->sam.m; k++)
                if (!model_num(path, ln, "a", w[++i], -32767, 32767, &ch->a[k])) goto bad;
            if (m->sam.n) {
                if (strcmp(w[++i], "b")) MBAD("channel %d: 'b' expected, not '%s'", c, w[i]);
                for (k = 0; k < m->sam.n; k++)
                    if (!model_num(path, ln, "b", w[++i], -32767, 32767, &ch->b[k])) goto bad;
                if (!m->hold[c] && !ia_sam_stable(ch->b, m->sam.n, IA_FIX_ONE))
                    MBAD("channel %d: its motion terms b diverge (roots outside the unit circle)", c);
            }
            if (m->sam.nu) {
                if (strcmp(w[++i], "c")) MBAD("channel %d: 'c' expected, not '%s'", c, w[i]);
                for (k = 0; k < m->sam.nu; k++)
                    if (!model_num(path, ln, "c", w[++i], -32767, 32767, &ch->c[k])) goto bad;
            }
            seen++;
        } else {
            MBAD("unknown key '%s'", w[0]);
        }
    }
    if (!l) MBAD("no skeleton section (the file ends early)");
    if (m->sam.m < 0 || m->sam.n < 0 || nch < 0 || m->sam.x_scale <= 0 || m->fps <= 0)
        MBAD("sound-order, motion-order, power-scale, fps and channels must all come before the skeleton");
    if (seen != nch) MBAD("%d channel lines for %d channels", seen, nch);
    {
        size_t at, rest = strlen(p);
        int mline;
        ia_bvh_error be;
        m->skel_text = (char *)malloc(rest + 1);
        if (!m->skel_text) MBAD("out of memory");
        memcpy(m->skel_text, p, rest + 1);
        if (ia_bvh_parse(m->skel_text, rest, &m->skel, &at, &mline, &be) != IA_OK) {
            ln += be.line;
            MBAD("skeleton: %s", be.msg);
        }
        if (m->skel.nchannels != nch) MBAD("skeleton: %d channels, the model has %d", m->skel.nchannels, nch);
    }
    m->sam.ch = m->ch;
    free(text);
    return 1;
bad:
#undef MBAD
    free(text);
    cli_sound_model_free(m);
    return 0;
}

/* ---- generation ---- */

/* One model's running state. */
typedef struct dance_run {
    const cli_sound_model *m;
    ia_fix *hist; /* nch x n */
    ia_fix *y;    /* nch */
} dance_run;

static int run_init(dance_run *r, const cli_sound_model *m, const ia_fix *last, int have_last, ia_fix x,
                    const ia_fix *uall)
{
    int c, k;
    ia_fix u[IA_SAM_MAX_U];
    r->m = m;
    r->hist = (ia_fix *)calloc((size_t)m->sam.nch * (size_t)(m->sam.n + 1), sizeof *r->hist);
    r->y = (ia_fix *)calloc((size_t)m->sam.nch, sizeof *r->y);
    if (!r->hist || !r->y) return 0;
    if (m->sam.nu) cli_sound_pick(m, uall, u);
    if (have_last)
        for (c = 0; c < m->sam.nch; c++)
            for (k = 0; k < m->sam.n; k++) {
                /* a drive model's history is the motion less its drive (this frame's, for all) */
                ia_fix z = ia_fix_div(ia_fix_sub(last[(size_t)k * m->sam.nch + c], m->ch[c].mean), m->ch[c].scale);
                if (m->sam.form == IA_SAM_DRIVE) z = ia_fix_sub(z, ia_sam_drive(&m->sam, c, x, m->sam.nu ? u : NULL));
                r->hist[c * m->sam.n + k] = z;
            }
    return 1;
}

static void run_free(dance_run *r)
{
    free(r->hist);
    free(r->y);
    r->hist = r->y = NULL;
}

/* A standard normal draw (xorshift64* and Box-Muller: the same on every
 * host for a seed). */
static uint64_t dance_rng = 88172645463325252ull;
static double dance_gauss(void)
{
    double u1, u2;
    dance_rng ^= dance_rng >> 12, dance_rng ^= dance_rng << 25, dance_rng ^= dance_rng >> 27;
    u1 = ((double)((dance_rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
    dance_rng ^= dance_rng >> 12, dance_rng ^= dance_rng << 25, dance_rng ^= dance_rng >> 27;
    u2 = ((double)((dance_rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
    return sqrt(-2 * log(u1)) * cos(2 * 3.14159265358979323846 * u2);
}
static double dance_innov = -1; /* -1: the model's default (below) */
/* --innovation's default for a drive model with motion terms (chosen by
 * leave-one-dance-out inside the training dances: make bench-sound) */
#define DANCE_DRIVE_INNOVATION 0.125

static void run_step(dance_run *r, ia_fix x, const ia_fix *uall)
{
    const cli_sound_model *m = r->m;
    int c;
    ia_fix e[INVANIM_MAX_JOINTS * 6], ub[IA_SAM_MAX_U], *u = m->sam.nu ? ub : NULL;
    if (u) cli_sound_pick(m, uall, u);
    double k = dance_innov >= 0 ? dance_innov
                                : m->sam.n == 0 ? 0 : m->sam.form == IA_SAM_DRIVE ? DANCE_DRIVE_INNOVATION : 1;
    for (c = 0; c < m->sam.nch; c++) e[c] = k > 0 ? ia_fix_from_double(k * ia_fix_to_double(m->ch[c].resid) * dance_gauss()) : 0;
    ia_sam_step(&m->sam, x, u, k > 0 ? e : NULL, r->hist, r->y);
    for (c = 0; c < m->sam.nch; c++) {
        if (m->hold[c]) r->y[c] = m->ch[c].mean;
        if (r->y[c] < m->lo[c]) r->y[c] = m->lo[c];
        if (r->y[c] > m->hi[c]) r->y[c] = m->hi[c];
        /* the history follows what is written (a clamped value too) */
        if (m->sam.n && !m->hold[c]) {
            ia_fix z = ia_fix_div(ia_fix_sub(r->y[c], m->ch[c].mean), m->ch[c].scale);
            if (m->sam.form == IA_SAM_DRIVE) z = ia_fix_sub(z, ia_sam_drive(&m->sam, c, x, u));
            r->hist[c * m->sam.n] = z;
        }
    }
}

typedef struct scen_line {
    double t0, t1;
    int model; /* index into the loaded models */
} scen_line;

int ia_cmd_dance(int argc, char **argv)
{
    const char *mpath = NULL, *wpath = NULL, *opath = NULL, *spath = NULL, *scpath = NULL, *v;
    cli_sound_model *models = NULL;
    int nmodels = 0, i, rc = 1, nf = 0, t, c, nlines = 0, changes = 0;
    scen_line *lines = NULL;
    double fade = 0.5;
    ia_fix *x = NULL, *u = NULL, *last = NULL, *row = NULL;
    static ia_skeleton sk;
    char *stext = NULL, *tmp = NULL, *buf = NULL;
    FILE *out = NULL;
    dance_run cur, old;
    int fading = 0, fade_frames, fade_at = 0, nch;
    memset(&cur, 0, sizeof cur);
    memset(&old, 0, sizeof old);
    if (cli_wants_help(argc, argv)) {
        fputs(dance_help, stdout);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (!(opath = cli_value("dance", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--skeleton")) {
            if (!(spath = cli_value("dance", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--scenario")) {
            if (!(scpath = cli_value("dance", argc, argv, &i))) return 2;
        } else if (!strcmp(argv[i], "--innovation")) {
            if (!(v = cli_value("dance", argc, argv, &i))) return 2;
            if (!cli_double("dance", "--innovation", v, 0, 100, &dance_innov)) return 2;
        } else if (!strcmp(argv[i], "--seed")) {
            int sd;
            if (!(v = cli_value("dance", argc, argv, &i))) return 2;
            if (!cli_int("dance", "--seed", v, 0, 2147483647L, &sd)) return 2;
            dance_rng = 88172645463325252ull ^ ((uint64_t)sd * 0x9E3779B97F4A7C15ull);
            if (!dance_rng) dance_rng = 1;
        } else if (!strcmp(argv[i], "--fade")) {
            if (!(v = cli_value("dance", argc, argv, &i))) return 2;
            if (!cli_double("dance", "--fade", v, 0, 60, &fade)) return 2;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "invanim dance: unknown option '%s' (see invanim dance --help)\n", argv[i]);
            return 2;
        } else if (!scpath && !mpath) {
            mpath = argv[i];
        } else if (!wpath) {
            wpath = argv[i];
        } else {
            fprintf(stderr, "invanim dance: too many arguments (see invanim dance --help)\n");
            return 2;
        }
    }
    if (scpath && mpath && !wpath) wpath = mpath, mpath = NULL;
    if ((!mpath && !scpath) || (mpath && scpath) || !wpath || !opath) {
        fprintf(stderr, "invanim dance: need MODEL (or --scenario SCRIPT), SOUND.wav and -o OUT.bvh (see invanim dance --help)\n");
        return 2;
    }
    {
        const char *outs[1] = {opath}, *ins[4] = {wpath, mpath ? mpath : scpath, spath, NULL};
        if (!cli_outputs_distinct("dance", outs, 1, ins, spath ? 3 : 2)) return 1;
    }
    if (mpath) {
        models = (cli_sound_model *)calloc(1, sizeof *models);
        if (!models || !cli_read_sound_model("dance", mpath, &models[0])) goto done;
        nmodels = 1;
    } else {
        /* the scenario: START_S END_S MODEL lines */
        size_t len;
        char *text = cli_read_text("dance", scpath, &len), *p, *l, dir[4096];
        int ln = 0;
        const char *slash = strrchr(scpath, '/');
        if (!text) goto done;
        snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - scpath + 1) : 0, scpath);
        lines = (scen_line *)calloc(len / 4 + 2, sizeof *lines);
        models = (cli_sound_model *)calloc(len / 4 + 2, sizeof *models);
        if (!lines || !models) {
            free(text);
            goto done;
        }
        p = text;
        while ((l = next_line(&p))) {
            char *w[4], mp[8192];
            int nw, k;
            ln++;
            if (strchr(l, '#')) *strchr(l, '#') = 0;
            nw = words(l, w, 3);
            if (nw == 0) continue;
            if (nw != 3 || cli_double_text(w[0], strlen(w[0]), 0, 1e7, &lines[nlines].t0) != CLI_NUM_OK ||
                cli_double_text(w[1], strlen(w[1]), 0, 1e7, &lines[nlines].t1) != CLI_NUM_OK) {
                fprintf(stderr, "invanim dance: %s:%d: expected `START_S END_S MODEL` (seconds 0..1e7)\n", scpath, ln);
                free(text);
                goto done;
            }
            if (lines[nlines].t1 <= lines[nlines].t0 || (nlines && lines[nlines].t0 < lines[nlines - 1].t1)) {
                fprintf(stderr, "invanim dance: %s:%d: the stretch %s..%s %s\n", scpath, ln, w[0], w[1],
                        lines[nlines].t1 <= lines[nlines].t0 ? "ends before it starts" : "overlaps the line before");
                free(text);
                goto done;
            }
            if (w[2][0] == '/') snprintf(mp, sizeof mp, "%s", w[2]);
            else snprintf(mp, sizeof mp, "%s%s", dir, w[2]);
            for (k = 0; k < nmodels; k++)
                if (!strcmp(models[k].path, mp)) break;
            if (k == nmodels) {
                if (!cli_read_sound_model("dance", mp, &models[k])) {
                    fprintf(stderr, "invanim dance: %s:%d: model %s not read\n", scpath, ln, w[2]);
                    free(text);
                    goto done;
                }
                snprintf(models[k].path, sizeof models[k].path, "%s", mp);
                if (k && (models[k].sam.nch != models[0].sam.nch || fabs(models[k].fps - models[0].fps) > 1e-6)) {
                    fprintf(stderr, "invanim dance: %s:%d: model %s is for %d channels at %.3f fps, the first for %d at %.3f\n",
                            scpath, ln, w[2], models[k].sam.nch, models[k].fps, models[0].sam.nch, models[0].fps);
                    free(text);
                    goto done;
                }
                nmodels++;
            }
            lines[nlines++].model = k;
        }
        free(text);
        if (!nlines) {
            fprintf(stderr, "invanim dance: %s: no scenario line\n", scpath);
            goto done;
        }
    }
    nch = models[0].sam.nch;
    if (spath) {
        size_t slen, at;
        int mline;
        if (!cli_read_bvh("dance", spath, &sk, &stext, &slen, &at, &mline)) goto done;
        if (sk.nchannels != nch) {
            fprintf(stderr, "invanim dance: %s: %d channels, the model has %d\n", spath, sk.nchannels, nch);
            goto done;
        }
    } else {
        sk = models[0].skel;
    }
    {
        int full = 0;
        for (i = 0; i < nmodels; i++) full |= models[i].sam.nu > 0;
        if (!cli_sound_inputs("dance", wpath, models[0].fps, full, &x, &u, &nf, NULL)) goto done;
    }
    if (nf < 1) {
        fprintf(stderr, "invanim dance: %s: shorter than one frame\n", wpath);
        goto done;
    }
    sk.frame_ns = (int64_t)(1e9 / models[0].fps + 0.5);
    last = (ia_fix *)calloc((size_t)nch * (IA_SAM_MAX_N + 1), sizeof *last);
    row = (ia_fix *)calloc((size_t)nch + 1, sizeof *row);
    buf = (char *)malloc(1 << 16);
    if (!last || !row || !buf) goto done;
    out = cli_open_tmp("dance", opath, &tmp);
    if (!out) goto done;
    {
        size_t need = ia_bvh_write_hierarchy(&sk, nf, NULL, 0);
        char *h = (char *)malloc(need + 1);
        if (!h) goto done;
        ia_bvh_write_hierarchy(&sk, nf, h, need + 1);
        fputs(h, out);
        free(h);
    }
    fade_frames = (int)floor(fade * models[0].fps + 0.5);
    {
        int li = 0, mcur = lines ? lines[0].model : 0;
        if (!run_init(&cur, &models[mcur], last, 0, x[0], u)) goto done;
        for (t = 0; t < nf; t++) {
            double ts = t / models[0].fps;
            int want = mcur;
            if (lines) {
                while (li + 1 < nlines && ts >= lines[li + 1].t0) li++;
                want = lines[li].model;
            }
            if (want != mcur) {
                /* the new model from the motion so far, fading in */
                if (fading) run_free(&old);
                old = cur;
                if (!run_init(&cur, &models[want], last, t > 0, x[t], u ? u + (size_t)t * CLI_SOUND_NU : NULL)) goto done;
                mcur = want;
                fading = fade_frames > 0;
                fade_at = t;
                changes++;
                if (!fading) run_free(&old);
            }
            {
                const ia_fix *uu = u ? u + (size_t)t * CLI_SOUND_NU : NULL;
                run_step(&cur, x[t], uu);
                if (fading) run_step(&old, x[t], uu);
            }
            for (c = 0; c < nch; c++) {
                ia_fix yv = cur.y[c];
                if (fading) {
                    ia_fix w = ia_fix_from_ratio(t - fade_at + 1, fade_frames + 1);
                    yv = ia_fix_add(old.y[c], ia_fix_mul(w, ia_fix_sub(cur.y[c], old.y[c])));
                }
                row[c] = yv;
            }
            if (fading && t - fade_at + 1 >= fade_frames) {
                fading = 0;
                run_free(&old);
            }
            /* the last IA_SAM_MAX_N rows, latest first */
            memmove(last + nch, last, sizeof *last * (size_t)nch * IA_SAM_MAX_N);
            memcpy(last, row, sizeof *last * (size_t)nch);
            if (ia_bvh_write_frame(&sk, row, buf, 1 << 16) >= (1 << 16)) {
                fprintf(stderr, "invanim dance: a frame's row is too long\n");
                goto done;
            }
            fputs(buf, out);
        }
    }
    if (!cli_commit_tmp("dance", opath, out, tmp)) {
        out = NULL;
        goto done;
    }
    out = NULL;
    printf("frames=%d seconds=%.2f models=%d changes=%d\n", nf, nf / models[0].fps, nmodels, changes);
    rc = 0;
done:
    if (out) cli_abort_tmp(out, tmp);
    run_free(&cur);
    if (fading) run_free(&old);
    for (i = 0; i < nmodels; i++) cli_sound_model_free(&models[i]);
    free(models);
    free(lines);
    free(x);
    free(u);
    free(last);
    free(row);
    free(buf);
    free(stext);
    return rc;
}
