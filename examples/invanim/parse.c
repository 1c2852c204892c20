/*
 * invanim parse G1.pcfg [G2.pcfg ...] (--string "h r k" | --lattice FILE)
 *               [--online] [--tree]
 *
 * One grammar per interpretation (NLTK's PCFG syntax); the input a string
 * of terminals or a lattice (one segment a line of symbol:likelihood
 * pairs).  For each grammar `FILE inside=<p> viterbi=<p> prefix=<p>`, then
 * `best=FILE posterior=<p>` (uniform priors over inside).  --online first
 * prints `k=<K> FILE prefix=<p> posterior=<p>` after each segment K (the
 * posterior over prefix probabilities); --tree prints each grammar's
 * Viterbi tree in NLTK's bracket form on the line after its result.
 *
 * Also the CLI's helpers for grammars, lattices and probabilities, which
 * segment and recognize share: cli_prob_str, cli_read_pcfg, cli_read_lattice.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char parse_help[] =
    "usage: invanim parse G1.pcfg [G2.pcfg ...] (--string \"h r k\" | --lattice FILE)\n"
    "                     [--online] [--tree]\n"
    "\n"
    "Probabilistic context-free parsing (Earley-Stolcke) of a string or a lattice\n"
    "of primitive actions against one grammar per interpretation.\n"
    "\n"
    "  G.pcfg            a grammar in NLTK's PCFG syntax: S -> 'h' 'k' [1.0] | A 'k' [0.0]\n"
    "  --string \"...\"    terminals separated by spaces (each one a segment)\n"
    "  --lattice FILE    one segment a line: symbol:likelihood pairs separated by\n"
    "                    spaces; `#` comments and blank lines are skipped\n"
    "  --online          after each segment K: k=K FILE prefix=<p> posterior=<p>\n"
    "  --tree            each grammar's Viterbi tree (NLTK bracket form) on the\n"
    "                    line after its result (`no parse` when there is none)\n"
    "\n"
    "Output, per grammar: FILE inside=<p> viterbi=<p> prefix=<p> log10_inside=<l>\n"
    "                     log10_viterbi=<l> log10_prefix=<l>\n"
    "  inside   the probability of the whole input (every parse; for a lattice\n"
    "           every candidate sequence, weighted by its likelihoods)\n"
    "  viterbi  the best single parse (for a lattice: times its likelihoods)\n"
    "  prefix   the probability that a sentence begins with the input\n"
    "then best=FILE posterior=<p> (uniform priors), or best=none posterior=0 when\n"
    "no grammar parses the input (a note on stderr says so).  Numbers have 10\n"
    "significant digits and never underflow (exponents past double's range print\n"
    "as such); the log10_ fields are the same values' base-10 logarithms (-inf for\n"
    "0): with a lattice's likelihoods (densities, not probabilities) inside and\n"
    "viterbi may exceed 1, and the logs are the values to compare.  A symbol of\n"
    "the input that is a word of none of the grammars is warned about on stderr.\n"
    "\n"
    "Exit status: 0 ok, 1 bad input (the message names FILE:LINE), 2 bad usage.\n";

void cli_prob_str(ia_prob p, char *buf, size_t cap)
{
    long e2;
    double d = ia_prob_split(p, &e2), l10, fl, mant;
    long ex;
    if (d == 0) {
        snprintf(buf, cap, "0");
        return;
    }
    if (e2 > -1000 && e2 < 1000) {
        snprintf(buf, cap, "%.9e", ldexp(d, (int)e2));
        return;
    }
    l10 = log10(d) + (double)e2 * 0.30102999566398119521;
    fl = floor(l10);
    mant = pow(10.0, l10 - fl);
    ex = (long)fl;
    if (mant >= 9.9999999995) { mant /= 10; ex++; }
    snprintf(buf, cap, "%.9fe%+ld", mant, ex);
}

int cli_read_pcfg(const char *sub, const char *path, ia_pcfg *g)
{
    size_t len;
    char *text = cli_read_text(sub, path, &len);
    ia_pcfg_error err;
    ia_status st;
    if (!text) return 0;
    st = ia_pcfg_parse(text, len, g, &err);
    free(text);
    if (st == IA_OK && err.warn_line > 0)
        fprintf(stderr, "invanim %s: %s:%d: warning: %s\n", sub, path, err.warn_line, err.warn);
    if (st != IA_OK) {
        if (err.line > 0)
            fprintf(stderr, "invanim %s: %s:%d: %s\n", sub, path, err.line, err.msg);
        else
            fprintf(stderr, "invanim %s: %s: %s\n", sub, path, err.msg[0] ? err.msg : ia_strerror(st));
        return 0;
    }
    return 1;
}

void cli_lattice_free(cli_lattice *l)
{
    int i;
    for (i = 0; i < l->nseg; i++) {
        int c;
        for (c = 0; c < l->ncand[i]; c++) free((void *)l->cand[i][c].sym);
        free(l->cand[i]);
    }
    free(l->cand);
    free(l->ncand);
    free(l->line);
    memset(l, 0, sizeof *l);
}

static int lattice_push(cli_lattice *l, int line)
{
    if (l->nseg == l->cap) {
        int nc = l->cap ? l->cap * 2 : 64;
        ia_cand **c = (ia_cand **)realloc(l->cand, (size_t)nc * sizeof *c);
        int *n;
        int *ln;
        if (!c) return 0;
        l->cand = c;
        n = (int *)realloc(l->ncand, (size_t)nc * sizeof *n);
        if (!n) return 0;
        l->ncand = n;
        ln = (int *)realloc(l->line, (size_t)nc * sizeof *ln);
        if (!ln) return 0;
        l->line = ln;
        l->cap = nc;
    }
    l->cand[l->nseg] = NULL;
    l->ncand[l->nseg] = 0;
    l->line[l->nseg] = line;
    l->nseg++;
    return 1;
}

static int lattice_add(cli_lattice *l, const char *sym, size_t n, ia_prob like)
{
    int s = l->nseg - 1, c = l->ncand[s];
    ia_cand *nc = (ia_cand *)realloc(l->cand[s], (size_t)(c + 1) * sizeof *nc);
    char *name;
    if (!nc) return 0;
    l->cand[s] = nc;
    name = (char *)malloc(n + 1);
    if (!name) return 0;
    memcpy(name, sym, n);
    name[n] = 0;
    nc[c].sym = name;
    nc[c].like = like;
    l->ncand[s] = c + 1;
    return 1;
}

int cli_lattice_from_string(const char *sub, const char *s, cli_lattice *l)
{
    memset(l, 0, sizeof *l);
    for (;;) {
        size_t a;
        while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') s++;
        if (!*s) break;
        a = strcspn(s, " \t\n\r");
        if (!lattice_push(l, 1) || !lattice_add(l, s, a, ia_prob_one())) {
            fprintf(stderr, "invanim %s: out of memory\n", sub);
            cli_lattice_free(l);
            return 0;
        }
        s += a;
    }
    return 1;
}

int cli_read_lattice(const char *sub, const char *path, cli_lattice *l)
{
    size_t len, i = 0;
    int line = 0;
    char *text = cli_read_text(sub, path, &len);
    memset(l, 0, sizeof *l);
    if (!text) return 0;
    while (i < len) {
        size_t e = i;
        int first = 1;
        line++;
        while (e < len && text[e] != '\n') e++;
        while (i < e) {
            size_t a, b, colon;
            ia_prob like;
            while (i < e && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) i++;
            if (i >= e || text[i] == '#') break;
            a = i;
            while (i < e && text[i] != ' ' && text[i] != '\t' && text[i] != '\r') i++;
            b = i;
            for (colon = b; colon > a && text[colon - 1] != ':'; colon--) {}
            if (colon == a || colon - 1 == a) {
                fprintf(stderr, "invanim %s: %s:%d: '%.*s' is not symbol:likelihood\n", sub, path, line,
                        (int)(b - a > 40 ? 40 : b - a), text + a);
                goto fail;
            }
            {
                ia_status ps = ia_prob_parse(text + colon, b - colon, &like);
                if (ps != IA_OK) {
                    fprintf(stderr, "invanim %s: %s:%d: likelihood '%.*s' of '%.*s' %s\n", sub, path, line,
                            (int)(b - colon > 40 ? 40 : b - colon), text + colon,
                            (int)(colon - 1 - a > 40 ? 40 : colon - 1 - a), text + a,
                            ps == IA_ERR_OVERFLOW ? "is out of range (0, or 1e-99999 to 9.99e99999)"
                                                  : "is not a non-negative number");
                    goto fail;
                }
            }
            if (first && !lattice_push(l, line)) goto oom;
            first = 0;
            if (!lattice_add(l, text + a, colon - 1 - a, like)) goto oom;
        }
        i = e + 1;
    }
    free(text);
    return 1;
oom:
    fprintf(stderr, "invanim %s: %s: out of memory\n", sub, path);
fail:
    free(text);
    cli_lattice_free(l);
    return 0;
}

/* Parse the whole lattice with g; prefix[k] after each segment (k = 0 is
 * before any).  The chart grows by doubling (a fresh parse each time). */
int cli_parse_run(const char *sub, const char *gpath, const ia_pcfg *g, const cli_lattice *l,
                  ia_prob *prefix, ia_earley *p, void **work)
{
    size_t bytes = IA_EARLEY_BYTES(l->nseg, 16);
    for (;;) {
        ia_status st;
        int k;
        free(*work);
        *work = malloc(bytes);
        if (!*work) {
            fprintf(stderr, "invanim %s: %s: out of memory for the chart (%zu bytes)\n", sub, gpath, bytes);
            return 0;
        }
        st = ia_earley_init(p, g, *work, bytes);
        prefix[0] = p->prefix;
        for (k = 0; st == IA_OK && k < l->nseg; k++) {
            st = ia_earley_step(p, l->cand[k], l->ncand[k]);
            prefix[k + 1] = p->prefix;
        }
        if (st == IA_OK) return 1;
        if ((st != IA_ERR_CAPACITY && st != IA_ERR_NOMEM) || bytes > ((size_t)1 << 34)) {
            fprintf(stderr, "invanim %s: %s: %s\n", sub, gpath, ia_strerror(st));
            return 0;
        }
        bytes *= 2;
    }
}

void cli_print_online(const char *const *gpath, int ng, ia_prob *const *pre, int k)
{
    ia_prob like[INVANIM_MAX_INTERPRETATIONS], post[INVANIM_MAX_INTERPRETATIONS];
    char b1[40], b2[40];
    int i;
    if (ng < 1 || ng > INVANIM_MAX_INTERPRETATIONS) return;
    memset(like, 0, sizeof like);
    for (i = 0; i < ng; i++) like[i] = pre[i][k];
    ia_posteriors(like, NULL, ng, post);
    for (i = 0; i < ng; i++) {
        cli_prob_str(pre[i][k], b1, sizeof b1);
        cli_prob_str(post[i], b2, sizeof b2);
        printf("k=%d %s prefix=%s posterior=%s\n", k, gpath[i], b1, b2);
    }
}

void cli_log10_str(ia_prob p, char *buf, size_t cap)
{
    long e2;
    double d = ia_prob_split(p, &e2);
    if (d == 0) snprintf(buf, cap, "-inf");
    else snprintf(buf, cap, "%.6f", log10(d) + (double)e2 * 0.30102999566398119521);
}

int cli_parses_none(const ia_earley *p, int ng)
{
    int i;
    for (i = 0; i < ng; i++)
        if (ia_prob_cmp(p[i].inside, ia_prob_from_ratio(0, 1)) > 0) return 0;
    return 1;
}

int cli_unknown_symbols(const char *sub, const char *src, const cli_lattice *l, const ia_pcfg *g, int ng)
{
    int k, c, i, warned = 0;
    for (k = 0; k < l->nseg; k++)
        for (c = 0; c < l->ncand[k]; c++) {
            const char *sym = l->cand[k][c].sym;
            int kk, cc, seen = 0;
            for (i = 0; i < ng && ia_pcfg_terminal(&g[i], sym, strlen(sym)) < 0; i++) continue;
            if (i < ng) continue;
            /* once per symbol: its first place */
            for (kk = 0; kk <= k && !seen; kk++)
                for (cc = 0; cc < (kk == k ? c : l->ncand[kk]) && !seen; cc++) seen = !strcmp(l->cand[kk][cc].sym, sym);
            if (seen) continue;
            if (src)
                fprintf(stderr, "invanim %s: warning: %s:%d: '%s' is a word of none of the grammars (its likelihood counts as 0)\n",
                        sub, src, l->line[k], sym);
            else
                fprintf(stderr, "invanim %s: warning: --string: symbol %d '%s' is a word of none of the grammars (it "
                                "matches nothing)\n", sub, k + 1, sym);
            warned++;
        }
    return warned;
}

void cli_print_results(const char *const *gpath, int ng, const ia_earley *p, int tree)
{
    ia_prob like[INVANIM_MAX_INTERPRETATIONS], post[INVANIM_MAX_INTERPRETATIONS];
    char b1[40], b2[40], b3[40], l1[40], l2[40], l3[40];
    int i, best = 0;
    if (ng < 1 || ng > INVANIM_MAX_INTERPRETATIONS) return;
    memset(like, 0, sizeof like);
    for (i = 0; i < ng; i++) {
        cli_prob_str(p[i].inside, b1, sizeof b1);
        cli_prob_str(p[i].viterbi, b2, sizeof b2);
        cli_prob_str(p[i].prefix, b3, sizeof b3);
        cli_log10_str(p[i].inside, l1, sizeof l1);
        cli_log10_str(p[i].viterbi, l2, sizeof l2);
        cli_log10_str(p[i].prefix, l3, sizeof l3);
        printf("%s inside=%s viterbi=%s prefix=%s log10_inside=%s log10_viterbi=%s log10_prefix=%s\n", gpath[i], b1, b2,
               b3, l1, l2, l3);
        if (tree) {
            size_t n = ia_earley_tree(&p[i], NULL, 0);
            char *t = n ? (char *)malloc(n + 1) : NULL;
            if (n && t) {
                ia_earley_tree(&p[i], t, n + 1);
                printf("%s\n", t);
            } else {
                printf("no parse\n");
            }
            free(t);
        }
        like[i] = p[i].inside;
    }
    if (cli_parses_none(p, ng)) { /* nothing matches: no grammar is best */
        printf("best=none posterior=0\n");
        return;
    }
    ia_posteriors(like, NULL, ng, post);
    for (i = 1; i < ng; i++)
        if (ia_prob_cmp(post[i], post[best]) > 0) best = i;
    cli_prob_str(post[best], b1, sizeof b1);
    printf("best=%s posterior=%s\n", gpath[best], b1);
}

int ia_cmd_parse(int argc, char **argv)
{
    const char *str = NULL, *lat = NULL;
    const char **gpath;
    int ng = 0, online = 0, tree = 0, i, k, rc = 1;
    ia_pcfg *g = NULL;
    ia_earley *p = NULL;
    void **work = NULL;
    ia_prob **pre = NULL;
    cli_lattice l;
    memset(&l, 0, sizeof l);
    if (cli_wants_help(argc, argv)) {
        fputs(parse_help, stdout);
        return 0;
    }
    gpath = (const char **)calloc((size_t)argc, sizeof *gpath);
    if (!gpath) return 1;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--string")) {
            if (!(str = cli_value("parse", argc, argv, &i))) { free(gpath); return 2; }
        } else if (!strcmp(a, "--lattice")) {
            if (!(lat = cli_value("parse", argc, argv, &i))) { free(gpath); return 2; }
        } else if (!strcmp(a, "--online")) {
            online = 1;
        } else if (!strcmp(a, "--tree")) {
            tree = 1;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "invanim parse: unknown option %s (see invanim parse --help)\n", a);
            free(gpath);
            return 2;
        } else {
            gpath[ng++] = a;
        }
    }
    if (!ng || (!str == !lat)) {
        fprintf(stderr, "invanim parse: give one or more grammars and exactly one of --string, --lattice\n"
                        "usage: invanim parse G1.pcfg [G2.pcfg ...] (--string \"h r k\" | --lattice FILE) [--online] [--tree]\n");
        free(gpath);
        return 2;
    }
    if (ng > INVANIM_MAX_INTERPRETATIONS) {
        fprintf(stderr, "invanim parse: at most %d grammars\n", INVANIM_MAX_INTERPRETATIONS);
        free(gpath);
        return 2;
    }
    g = (ia_pcfg *)calloc((size_t)ng, sizeof *g);
    p = (ia_earley *)calloc((size_t)ng, sizeof *p);
    work = (void **)calloc((size_t)ng, sizeof *work);
    pre = (ia_prob **)calloc((size_t)ng, sizeof *pre);
    if (!g || !p || !work || !pre) goto out;
    for (i = 0; i < ng; i++)
        if (!cli_read_pcfg("parse", gpath[i], &g[i])) goto out;
    if (str ? !cli_lattice_from_string("parse", str, &l) : !cli_read_lattice("parse", lat, &l)) goto out;
    cli_unknown_symbols("parse", str ? NULL : lat, &l, g, ng);
    for (i = 0; i < ng; i++) {
        pre[i] = (ia_prob *)calloc((size_t)l.nseg + 1, sizeof **pre);
        if (!pre[i]) goto out;
        if (!cli_parse_run("parse", gpath[i], &g[i], &l, pre[i], &p[i], &work[i])) goto out;
    }
    if (online)
        for (k = 1; k <= l.nseg; k++) cli_print_online(gpath, ng, pre, k);
    cli_print_results(gpath, ng, p, tree);
    if (cli_parses_none(p, ng))
        fprintf(stderr, "invanim parse: no grammar parses the input (every inside probability is 0): best=none\n");
    rc = 0;
out:
    if (rc && !(g && p && work && pre)) fprintf(stderr, "invanim parse: out of memory\n");
    for (i = 0; i < ng && work && pre; i++) { free(work[i]); free(pre[i]); }
    cli_lattice_free(&l);
    free(g); free(p); free(work); free(pre); free(gpath);
    return rc;
}
