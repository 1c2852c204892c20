/*
 * examples/tea/tea.c - the paper's tea ceremony (chapter 4.2, Tables 1 and
 * 2) the way firmware would run it: the grammars compiled in as text, every
 * structure static, primitive actions arriving one segment at a time as a
 * lattice (each candidate with its likelihood), and an alarm raised the
 * moment one interpretation's posterior passes 0.9.
 *
 *   build/examples/tea            prints each segment's posteriors, the
 *                                 alarms, and the final interpretation
 *
 * Primitive actions: h put down the ladle, r the bow, k advance the
 * waste-water bowl.  Usucha (thin tea) is `h k`, koicha (thick tea) `h r k`.
 */
#include <stdio.h>
#include <string.h>

#include "invanim.h"

static const char *const names[2] = {"usucha", "koicha"};
static const char grammar_text[2][128] = {
    "S -> 'h' 'k' [1.0] | A 'k' [0.0]\nA -> 'h' 'r' [1.0]\n",
    "S -> 'h' 'k' [0.0] | A 'k' [1.0]\nA -> 'h' 'r' [1.0]\n",
};

static ia_pcfg grammar[2];
static ia_earley parser[2];
static unsigned char chart[2][IA_EARLEY_BYTES(16, 8)];
static ia_alarm alarm_rule;

static void on_alarm(void *user, int interpretation, int on, int64_t segment)
{
    (void)user;
    /* a board would drive its GPIO line here */
    printf("  alarm %s %s at segment %ld\n", names[interpretation], on ? "raised" : "lowered", (long)segment);
}

/* One performance: segments of candidates (symbol, likelihood in 1/1000). */
typedef struct seg { const char *sym[3]; unsigned like[3]; } seg;

static int perform(const char *title, const seg *s, int n)
{
    ia_alarm_params ap;
    ia_prob like[2], post[2];
    int i, k;
    printf("%s\n", title);
    ia_alarm_default_params(&ap);
    if (ia_alarm_init(&alarm_rule, &ap, 2, on_alarm, NULL) != IA_OK) return 1;
    for (i = 0; i < 2; i++)
        if (ia_earley_init(&parser[i], &grammar[i], chart[i], sizeof chart[i]) != IA_OK) return 1;
    for (k = 0; k < n; k++) {
        ia_cand c[3];
        int nc = 0;
        while (nc < 3 && s[k].sym[nc]) {
            c[nc].sym = s[k].sym[nc];
            c[nc].like = ia_prob_from_ratio(s[k].like[nc], 1000);
            nc++;
        }
        for (i = 0; i < 2; i++) {
            if (ia_earley_step(&parser[i], c, nc) != IA_OK) return 1;
            like[i] = parser[i].prefix;
        }
        ia_posteriors(like, NULL, 2, post);
        printf("  segment %d: usucha %.4f  koicha %.4f\n", k + 1, ia_prob_to_double(post[0]),
               ia_prob_to_double(post[1]));
        ia_alarm_update(&alarm_rule, k + 1, post);
    }
    for (i = 0; i < 2; i++) like[i] = parser[i].inside;
    ia_posteriors(like, NULL, 2, post);
    i = ia_prob_cmp(post[1], post[0]) > 0;
    printf("  the whole performance: %s, posterior %.4f\n", names[i], ia_prob_to_double(post[i]));
    return 0;
}

int main(void)
{
    static const seg usucha_clean[] = {{{"h"}, {1000}}, {{"k"}, {1000}}};
    static const seg koicha_clean[] = {{{"h"}, {1000}}, {{"r"}, {1000}}, {{"k"}, {1000}}};
    static const seg koicha_noisy[] = {
        {{"h", "k"}, {600, 400}}, {{"k", "r"}, {550, 450}}, {{"k", "h"}, {700, 300}}};
    static const seg usucha_noisy[] = {{{"h", "r"}, {700, 300}}, {{"r", "k"}, {600, 400}}};
    int i;
    for (i = 0; i < 2; i++) {
        ia_pcfg_error err;
        if (ia_pcfg_parse(grammar_text[i], strlen(grammar_text[i]), &grammar[i], &err) != IA_OK) {
            fprintf(stderr, "tea: %s grammar, line %d: %s\n", names[i], err.line, err.msg);
            return 1;
        }
    }
    printf("static memory: %lu bytes of grammar, %lu bytes of chart per interpretation\n",
           (unsigned long)sizeof grammar[0], (unsigned long)sizeof chart[0]);
    return perform("h k (usucha, clean)", usucha_clean, 2) ||
           perform("h r k (koicha, clean)", koicha_clean, 3) ||
           perform("h|k  k|r  k|h (koicha, noisy)", koicha_noisy, 3) ||
           perform("h|r  r|k (usucha, noisy)", usucha_noisy, 2);
}
