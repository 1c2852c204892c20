/*
 * tests/bench_parse.c - the paper's recognition at its scale through the
 * core API: one Earley-Stolcke parser per interpretation grammar, the
 * lattice fed online segment by segment to every parser in turn, the
 * posteriors over the interpretations after every segment.
 *
 * Usage: bench_parse LATTICE G1.pcfg [G2.pcfg ...] [--truth I] [--work BYTES] [--online]
 *        bench_parse --time REPEAT --string "a b c" G.pcfg
 *
 * The first form prints the chart bytes of every grammar (in use at the end
 * and peak), their total, the winning interpretation and its posterior
 * (over inside; and over prefix, what an online recogniser sees), and with
 * --truth I whether grammar I (0-based) won.  Parsing is the function
 * run_parse, so `valgrind --tool=callgrind --toggle-collect='run_parse*'`
 * counts it alone (file reading and grammar loading excluded; the
 * wildcard catches a clone the compiler may make).  --work
 * gives each parser that many bytes of chart (default 1 MiB, so the peak
 * is what the chart needs, not what it was given).
 *
 * The second form times one grammar on one string: REPEAT parses (init and
 * every segment; the numbers are what `invanim parse` prints), prints
 * us_per_parse and the inside, Viterbi and prefix probabilities.  Exit 1 on
 * any API error or, with --truth, a wrong winner.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "invanim.h"

#if defined(__GNUC__)
#define BENCH_NOINLINE __attribute__((noinline))
#else
#define BENCH_NOINLINE
#endif

#define MAX_G INVANIM_MAX_INTERPRETATIONS
#define MAX_SEG 4096
#define MAX_CAND 8

static ia_pcfg grammars[MAX_G];
static ia_earley parsers[MAX_G];
static void *work[MAX_G];
static ia_cand lattice[MAX_SEG][MAX_CAND];
static int ncand[MAX_SEG];
static ia_prob like_prefix[MAX_G], post_prefix[MAX_G], like_inside[MAX_G], post_inside[MAX_G];
static int died_at[MAX_G];      /* the segment (1-based) after which the prefix was 0; 0: alive */

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *t;
    long n;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET)) {
        fclose(f);
        return NULL;
    }
    t = (char *)malloc((size_t)n + 1);
    if (t && fread(t, 1, (size_t)n, f) != (size_t)n) {
        free(t);
        t = NULL;
    }
    fclose(f);
    if (t) t[n] = 0;
    *len = (size_t)n;
    return t;
}

static int load_grammar(const char *path, ia_pcfg *g)
{
    size_t len;
    char *text = read_file(path, &len);
    ia_pcfg_error err;
    ia_status st;
    if (!text) {
        fprintf(stderr, "bench_parse: %s: cannot read\n", path);
        return 0;
    }
    st = ia_pcfg_parse(text, len, g, &err);
    free(text);
    if (st != IA_OK) {
        fprintf(stderr, "bench_parse: %s:%d: %s (%s)\n", path, err.line, err.msg, ia_strerror(st));
        return 0;
    }
    return 1;
}

/* Segments of "sym:like" words (or, with plain, of bare symbols of
 * likelihood 1), one a line; the text is cut in place and kept. */
static int read_segments(char *text, int plain, const char *what)
{
    int nseg = 0, line = 1;
    char *p = text;
    while (*p) {
        char *end = p;
        while (*end && *end != '\n') end++;
        if (*end) *end++ = 0;
        {
            char *tok = strtok(p, " \t\r");
            if (tok && nseg >= MAX_SEG) {
                fprintf(stderr, "bench_parse: %s: more than %d segments\n", what, MAX_SEG);
                return -1;
            }
            for (; tok; tok = strtok(NULL, " \t\r")) {
                if (plain && ncand[nseg]) {     /* a string: one symbol a segment */
                    if (++nseg >= MAX_SEG) {
                        fprintf(stderr, "bench_parse: %s: more than %d segments\n", what, MAX_SEG);
                        return -1;
                    }
                }
                char *colon = plain ? NULL : strrchr(tok, ':');
                ia_prob l = ia_prob_one();
                if (ncand[nseg] == MAX_CAND) {
                    fprintf(stderr, "bench_parse: %s:%d: more than %d candidates\n", what, line, MAX_CAND);
                    return -1;
                }
                if (!plain) {
                    if (!colon || ia_prob_parse(colon + 1, strlen(colon + 1), &l) != IA_OK) {
                        fprintf(stderr, "bench_parse: %s:%d: '%s' is not symbol:likelihood\n", what, line, tok);
                        return -1;
                    }
                    *colon = 0;
                }
                lattice[nseg][ncand[nseg]].sym = tok;
                lattice[nseg][ncand[nseg]].like = l;
                ncand[nseg]++;
            }
            if (ncand[nseg]) nseg++;
        }
        p = end;
        line++;
    }
    return nseg;
}

/* One segment to every parser, then the posteriors (a function of its own
 * so callgrind can dump after each: --dump-after='parse_segment*'). */
static BENCH_NOINLINE ia_status parse_segment(int ng, int k, int *bad_g)
{
    int i;
    ia_status st;
    for (i = 0; i < ng; i++) {
        if ((st = ia_earley_step(&parsers[i], lattice[k], ncand[k])) != IA_OK) {
            *bad_g = i;
            return st;
        }
        like_prefix[i] = parsers[i].prefix;
        if (!died_at[i] && ia_prob_is_zero(like_prefix[i])) died_at[i] = k + 1;
    }
    ia_posteriors(like_prefix, NULL, ng, post_prefix);
    return IA_OK;
}

static int online; /* --online: ia_earley_init_online (the compact chart, no trees) */

/* Everything that is parsing: init, every segment to every parser, the
 * posteriors after each segment. */
static BENCH_NOINLINE ia_status run_parse(int ng, int nseg, size_t bytes, int *bad_g, int *bad_k)
{
    int i, k;
    ia_status st;
    for (i = 0; i < ng; i++)
        if ((st = (online ? ia_earley_init_online : ia_earley_init)(&parsers[i], &grammars[i], work[i], bytes)) != IA_OK) {
            *bad_g = i;
            *bad_k = -1;
            return st;
        }
    for (k = 0; k < nseg; k++)
        if ((st = parse_segment(ng, k, bad_g)) != IA_OK) {
            *bad_k = k;
            return st;
        }
    for (i = 0; i < ng; i++) like_inside[i] = parsers[i].inside;
    ia_posteriors(like_inside, NULL, ng, post_inside);
    return IA_OK;
}

static int argmax(const ia_prob *p, int n)
{
    int i, b = 0;
    for (i = 1; i < n; i++)
        if (ia_prob_cmp(p[i], p[b]) > 0) b = i;
    return b;
}

static void print_prob(const char *key, ia_prob p)
{
    long e2;
    double d = ia_prob_split(p, &e2);
    if (d == 0)
        printf(" %s=0", key);
    else if (e2 > -1000 && e2 < 1000)
        printf(" %s=%.9g", key, ia_prob_to_double(p));
    else
        printf(" %s=%.9f*2^%ld", key, d, e2);
}

static int time_string(int repeat, char *str, const char *gpath)
{
    struct timespec t0, t1;
    int nseg, r, k;
    size_t bytes = (size_t)4 << 20;
    double us;
    ia_status st = IA_OK;
    if (!load_grammar(gpath, &grammars[0])) return 1;
    if ((nseg = read_segments(str, 1, "--string")) <= 0) return 1;
    work[0] = malloc(bytes);
    if (!work[0]) return 1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (r = 0; r < repeat && st == IA_OK; r++) {
        st = ia_earley_init(&parsers[0], &grammars[0], work[0], bytes);
        for (k = 0; k < nseg && st == IA_OK; k++) st = ia_earley_step(&parsers[0], lattice[k], 1);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (st != IA_OK) {
        fprintf(stderr, "bench_parse: %s: %s\n", gpath, ia_strerror(st));
        return 1;
    }
    us = ((double)(t1.tv_sec - t0.tv_sec) * 1e6 + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-3) / repeat;
    printf("%s segments=%d us_per_parse=%.3f chart_peak=%lu", gpath, nseg, us,
           (unsigned long)parsers[0].peak_bytes);
    print_prob("inside", parsers[0].inside);
    print_prob("viterbi", parsers[0].viterbi);
    print_prob("prefix", parsers[0].prefix);
    printf("\n");
    return 0;
}

int main(int argc, char **argv)
{
    const char *lat_path = NULL, *gpath[MAX_G];
    char *lat_text;
    size_t len, bytes = (size_t)1 << 20, total = 0, peak_total = 0, peak_max = 0;
    int ng = 0, i, nseg, truth = -1, bad_g = -1, bad_k = -1, w, wp, ok = 1;
    long seg_cands = 0, alive = 0;
    ia_status st;
    if (argc >= 6 && !strcmp(argv[1], "--time") && !strcmp(argv[3], "--string"))
        return time_string(atoi(argv[2]) > 0 ? atoi(argv[2]) : 1, argv[4], argv[5]);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--truth") && i + 1 < argc)
            truth = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--online"))
            online = 1;
        else if (!strcmp(argv[i], "--work") && i + 1 < argc)
            bytes = (size_t)strtoul(argv[++i], NULL, 10);
        else if (!lat_path)
            lat_path = argv[i];
        else if (ng < MAX_G)
            gpath[ng++] = argv[i];
        else {
            fprintf(stderr, "bench_parse: more than %d grammars\n", MAX_G);
            return 2;
        }
    }
    if (!lat_path || !ng) {
        fprintf(stderr, "usage: bench_parse LATTICE G1.pcfg [G2.pcfg ...] [--truth I] [--work BYTES]\n"
                        "       bench_parse --time REPEAT --string \"a b c\" G.pcfg\n");
        return 2;
    }
    for (i = 0; i < ng; i++) {
        if (!load_grammar(gpath[i], &grammars[i])) return 1;
        if (!(work[i] = malloc(bytes))) return 1;
    }
    if (!(lat_text = read_file(lat_path, &len))) {
        fprintf(stderr, "bench_parse: %s: cannot read\n", lat_path);
        return 1;
    }
    if ((nseg = read_segments(lat_text, 0, lat_path)) <= 0) return 1;
    for (i = 0; i < nseg; i++) seg_cands += ncand[i];

    st = run_parse(ng, nseg, bytes, &bad_g, &bad_k);
    if (st != IA_OK) {
        fprintf(stderr, "bench_parse: %s: segment %d: %s\n", gpath[bad_g], bad_k + 1, ia_strerror(st));
        return 1;
    }
    for (i = 0; i < ng; i++) {
        size_t c = ia_earley_chart_bytes(&parsers[i]);
        total += c;
        peak_total += parsers[i].peak_bytes;
        if (parsers[i].peak_bytes > peak_max) peak_max = parsers[i].peak_bytes;
        printf("grammar %s rules=%d chart_bytes=%lu peak_bytes=%lu items=%lu alive_segments=%d",
               gpath[i], grammars[i].nrule, (unsigned long)c, (unsigned long)parsers[i].peak_bytes,
               (unsigned long)parsers[i].nitem, died_at[i] ? died_at[i] - 1 : nseg);
        alive += died_at[i] ? died_at[i] - 1 : nseg;
        print_prob("inside", parsers[i].inside);
        print_prob("prefix", parsers[i].prefix);
        print_prob("posterior", post_inside[i]);
        printf("\n");
    }
    w = argmax(post_inside, ng);
    wp = argmax(post_prefix, ng);
    printf("segments=%d grammars=%d candidates=%ld (%.2f per segment) alive_grammar_segments=%ld "
           "(%.1f grammars alive per segment on average)\n", nseg, ng, seg_cands,
           (double)seg_cands / nseg, alive, (double)alive / nseg);
    printf("chart: total_bytes=%lu peak_total_bytes=%lu max_grammar_peak_bytes=%lu "
           "mean_grammar_peak_bytes=%lu\n",
           (unsigned long)total, (unsigned long)peak_total, (unsigned long)peak_max,
           (unsigned long)(peak_total / (size_t)ng));
    printf("winner=%s", gpath[w]);
    print_prob("posterior", post_inside[w]);
    printf(" (online, over prefix: %s", gpath[wp]);
    print_prob("posterior", post_prefix[wp]);
    printf(")\n");
    if (ia_prob_is_zero(like_inside[w])) {
        printf("FAIL: no grammar accepts the lattice\n");
        ok = 0;
    }
    if (truth >= 0) {
        printf("truth=%s: %s\n", truth < ng ? gpath[truth] : "?",
               w == truth && wp == truth ? "the winner" : "FAIL: not the winner");
        if (w != truth || wp != truth) ok = 0;
    }
    return ok ? 0 : 1;
}
