/*
 * examples/firmware/mkdata.c - the firmware's data file from a clip, a
 * flow model and two grammars (a host tool, run at build time):
 *
 *   mkdata -o fw_data.c --model M.txt --grammar NAME=G.pcfg --grammar NAME=G.pcfg
 *          [--start S] [--frames N] [--roi X,Y,W,H] CLIP.y4m
 *
 * Frames S .. S+N-1 (default all) of the clip's luma, cropped to the
 * region (default the model's `roi` line, else the whole frame): the
 * pipeline reads only the region, and a watcher of the cropped frames
 * computes exactly what one of the whole frames does, so flash holds only
 * what is used.  The frames go to section .fw_frames (fw.ld keeps it apart
 * from the pipeline's own flash); the grammars become C strings; the model
 * is parsed here by ia_rec_model_parse (mkdata is built with the
 * firmware's fw_config.h, so its capacities are the firmware's) and
 * written as the bytes of the parsed ia_rec_model, a flash image the
 * firmware uses in place: 44 KB of text and a 20 KB RAM copy become 20 KB
 * of flash.  The struct holds only int32 fields and bytes (no pointer, no
 * long, no float), so its layout is the same on every 32- and 64-bit
 * little-endian target; the file checks sizeof and offsets at compile
 * time on each.
 * The file is written beside OUT and renamed into place.  Errors: "mkdata:
 * problem" on stderr, exit 1 (2 for usage).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <stddef.h>

#include "ia_y4m.h"
#include "invanim.h"

static void die(const char *a, const char *b)
{
    fprintf(stderr, "mkdata: %s%s\n", a, b ? b : "");
    exit(1);
}

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0, r;
    if (!f) die("cannot open ", path);
    for (;;) {
        if (n + 4096 > cap) {
            char *nb = realloc(buf, cap = 2 * cap + 8192);
            if (!nb) die("out of memory", NULL);
            buf = nb;
        }
        r = fread(buf + n, 1, cap - n - 1, f);
        if (r == 0) break;
        n += r;
    }
    if (ferror(f)) die("cannot read ", path);
    fclose(f);
    buf[n] = 0;
    *len = n;
    return buf;
}

/* Text as a NUL-terminated char array (a string literal that long is past
 * what C99 promises compilers take). */
static void put_string(FILE *o, const char *name, const char *text, size_t n)
{
    size_t i;
    fprintf(o, "const char %s[] = {", name);
    for (i = 0; i < n; i++) fprintf(o, "%s%d,", i % 20 ? "" : "\n    ", (int)(signed char)text[i]);
    fputs("0};\n", o);
}

int main(int argc, char **argv)
{
    const char *outp = NULL, *modelp = NULL, *clip = NULL, *gname[2] = {0, 0}, *gpath[2] = {0, 0};
    int ng = 0, start = 0, nframes = -1, roi[4] = {0, 0, 0, 0}, have_roi = 0, i, f, y;
    char err[IA_ERRMSG], tmp[1100];
    ia_y4m_reader r;
    uint8_t *luma;
    char *model, *g[2];
    size_t mlen, glen[2];
    FILE *o;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) outp = argv[++i];
        else if (!strcmp(argv[i], "--model") && i + 1 < argc) modelp = argv[++i];
        else if (!strcmp(argv[i], "--start") && i + 1 < argc) start = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--frames") && i + 1 < argc) nframes = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--roi") && i + 1 < argc) {
            if (sscanf(argv[++i], "%d,%d,%d,%d", &roi[0], &roi[1], &roi[2], &roi[3]) != 4) die("bad --roi ", argv[i]);
            have_roi = 1;
        } else if (!strcmp(argv[i], "--grammar") && i + 1 < argc && ng < 2) {
            char *eq = strchr(argv[++i], '=');
            if (!eq) die("--grammar wants NAME=FILE: ", argv[i]);
            *eq = 0;
            gname[ng] = argv[i];
            gpath[ng++] = eq + 1;
        } else if (argv[i][0] != '-' && !clip) clip = argv[i];
        else {
            fprintf(stderr, "usage: mkdata -o OUT.c --model M.txt --grammar NAME=G --grammar NAME=G "
                            "[--start S] [--frames N] [--roi X,Y,W,H] CLIP.y4m\n");
            return 2;
        }
    }
    if (!outp || !modelp || !clip || ng != 2) {
        fprintf(stderr, "mkdata: -o, --model, two --grammar and a clip are needed\n");
        return 2;
    }
    model = slurp(modelp, &mlen);
    for (i = 0; i < 2; i++) g[i] = slurp(gpath[i], &glen[i]);
    if (!have_roi) {
        const char *p = strstr(model, "\nroi ");
        if (p && sscanf(p + 5, "%d %d %d %d", &roi[0], &roi[1], &roi[2], &roi[3]) == 4 && roi[2] > 0) have_roi = 1;
    }
    if (ia_y4m_open(&r, clip, err, sizeof err) != IA_OK) die(err, NULL);
    if (!have_roi) { roi[0] = roi[1] = 0; roi[2] = r.width; roi[3] = r.height; }
    if (roi[0] < 0 || roi[1] < 0 || roi[2] < 16 || roi[3] < 16 || roi[0] + roi[2] > r.width ||
        roi[1] + roi[3] > r.height)
        die("the region is outside the clip's frames", NULL);
    luma = malloc(r.luma_bytes);
    if (!luma) die("out of memory", NULL);
    snprintf(tmp, sizeof tmp, "%s.tmp", outp);
    o = fopen(tmp, "w");
    if (!o) die("cannot write ", tmp);
    fprintf(o, "/* generated by examples/firmware/mkdata from %s (frames %d.., region %d,%d %dx%d): do not edit */\n",
            clip, start, roi[0], roi[1], roi[2], roi[3]);
    fprintf(o, "#include <stddef.h>\n\n#include \"fw_data.h\"\n\n");
    fprintf(o, "#if defined(__GNUC__)\n__attribute__((section(\".fw_frames\"), aligned(4)))\n#endif\n");
    fprintf(o, "const uint8_t fw_frames[] = {\n");
    for (f = 0; nframes < 0 || f < start + nframes; f++) {
        ia_status st = ia_y4m_read_frame(&r, luma, r.width, NULL, err, sizeof err);
        if (st == IA_ERR_EOF) break;
        if (st != IA_OK) die(err, NULL);
        if (f < start) continue;
        for (y = 0; y < roi[3]; y++) {
            const uint8_t *row = luma + (size_t)(roi[1] + y) * (size_t)r.width + (size_t)roi[0];
            int x;
            for (x = 0; x < roi[2]; x++) fprintf(o, "%u,%s", row[x], (x % 24 == 23) ? "\n" : "");
            fputc('\n', o);
        }
    }
    fprintf(o, "};\n");
    if (f - start < 2) die("fewer than two frames in the range", NULL);
    fprintf(o, "const int fw_width = %d, fw_height = %d, fw_nframes = %d, fw_first_frame = %d, fw_every = 1;\n",
            roi[2], roi[3], f - start, start);
    /* the frames are the region: the watcher's region is all of them */
    fprintf(o, "const int fw_roi[4] = {0, 0, %d, %d};\n", roi[2], roi[3]);
    {
        static ia_rec_model m;
        const unsigned char *b = (const unsigned char *)&m;
        int line = 0;
        size_t k;
        ia_status st = ia_rec_model_parse(model, mlen, &m, &line);
        if (st != IA_OK) {
            fprintf(stderr, "mkdata: %s:%d: %s (with the firmware's capacities)\n", modelp, line, ia_strerror(st));
            exit(1);
        }
        fprintf(o, "/* the layout this image was made with, checked on every target */\n");
        fprintf(o, "typedef char fw_model_layout[sizeof(ia_rec_model) == %zu && offsetof(ia_rec_model, kl) == %zu &&\n"
                   "    offsetof(ia_rec_model, flow) == %zu && offsetof(ia_rec_model, tval) == %zu ? 1 : -1];\n",
                sizeof m, offsetof(ia_rec_model, kl), offsetof(ia_rec_model, flow), offsetof(ia_rec_model, tval));
        fprintf(o, "const fw_model_image fw_model = {{");
        for (k = 0; k < sizeof m; k++) fprintf(o, "%s%u,", k % 24 ? "" : "\n    ", b[k]);
        fprintf(o, "}};\n");
        fprintf(stderr, "mkdata: model %s: %d classes, %d templates, %zu bytes parsed\n", modelp, m.nclass, m.ntempl,
                sizeof m);
    }
    for (i = 0; i < 2; i++) {
        char nm[32];
        snprintf(nm, sizeof nm, "fw_grammar_%d", i);
        put_string(o, nm, g[i], glen[i]);
    }
    fprintf(o, "const char *const fw_grammar_name[FW_GRAMMARS] = {\"%s\", \"%s\"};\n", gname[0], gname[1]);
    fprintf(o, "const char *const fw_grammar_text[FW_GRAMMARS] = {fw_grammar_0, fw_grammar_1};\n");
    if (fflush(o) || ferror(o) || fclose(o)) die("cannot write ", tmp);
    if (rename(tmp, outp)) die("cannot rename into ", outp);
    ia_y4m_close(&r);
    fprintf(stderr, "mkdata: %s: %d frames of %dx%d, model %zu bytes\n", outp, f - start, roi[2], roi[3], mlen);
    return 0;
}
