/*
 * tests/test.h - the small test harness every tests/test_*.c uses.
 *
 * Each test file is built twice: against the fixed-point core
 * (build/tests/NAME) and against the float core (build/tests/NAME_float).
 * `make test` runs the float build first; its ORACLE() values are recorded
 * in build/oracle/NAME.txt, and the fixed build then compares its own values
 * with them, so every numeric routine is checked fixed-against-float with a
 * tolerance stated at the call.  Both builds also check against closed forms
 * (CHECK_NEAR with a double computed here, the independent truth).
 *
 * The last line a test prints is "N passed, N failed".
 */
#ifndef IA_TEST_H
#define IA_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invanim.h"

/* Which build this is, and a tolerance chosen per build. */
#ifdef INVANIM_FLOAT
#define FIXB 0
#else
#define FIXB 1
#endif
#define TOLS(fx, fl) (FIXB ? (fx) : (fl))

/* Not every test uses every helper below (the port tests use no oracle). */
#if defined(__GNUC__) || defined(__clang__)
#define IA_T_UNUSED __attribute__((unused))
#else
#define IA_T_UNUSED
#endif

static int ia_t_pass, ia_t_fail, ia_t_skip;
IA_T_UNUSED static const char *ia_t_name = "test";

#define CHECK(cond)                                                                  \
    do {                                                                             \
        if (cond) {                                                                  \
            ia_t_pass++;                                                             \
        } else {                                                                     \
            ia_t_fail++;                                                             \
            fprintf(stderr, "%s:%d: FAIL: %s\n", __FILE__, __LINE__, #cond);         \
        }                                                                            \
    } while (0)

#define CHECK_MSG(cond, ...)                                                         \
    do {                                                                             \
        if (cond) {                                                                  \
            ia_t_pass++;                                                             \
        } else {                                                                     \
            ia_t_fail++;                                                             \
            fprintf(stderr, "%s:%d: FAIL: %s: ", __FILE__, __LINE__, #cond);         \
            fprintf(stderr, __VA_ARGS__);                                            \
            fputc('\n', stderr);                                                     \
        }                                                                            \
    } while (0)

#define CHECK_NEAR(got, want, tol)                                                   \
    do {                                                                             \
        double g_ = (double)(got), w_ = (double)(want), t_ = (double)(tol);          \
        if (fabs(g_ - w_) <= t_) {                                                   \
            ia_t_pass++;                                                             \
        } else {                                                                     \
            ia_t_fail++;                                                             \
            fprintf(stderr, "%s:%d: FAIL: %s = %.9g, want %.9g (tol %.3g)\n",       \
                    __FILE__, __LINE__, #got, g_, w_, t_);                           \
        }                                                                            \
    } while (0)

#define CHECK_EQ_INT(got, want)                                                      \
    do {                                                                             \
        long g_ = (long)(got), w_ = (long)(want);                                    \
        if (g_ == w_) {                                                              \
            ia_t_pass++;                                                             \
        } else {                                                                     \
            ia_t_fail++;                                                             \
            fprintf(stderr, "%s:%d: FAIL: %s = %ld, want %ld\n", __FILE__, __LINE__, \
                    #got, g_, w_);                                                   \
        }                                                                            \
    } while (0)

/* Skip a whole part of a test (data absent, tool missing): say so. */
#define SKIP(...)                                                                    \
    do {                                                                             \
        ia_t_skip++;                                                                 \
        fprintf(stderr, "%s: skipped: ", ia_t_name);                                 \
        fprintf(stderr, __VA_ARGS__);                                                \
        fputc('\n', stderr);                                                         \
    } while (0)

/* ---- fixed-against-float oracle ---- */
#define IA_T_ORACLE_MAX 200000
IA_T_UNUSED static FILE *ia_t_ofile;
#ifndef INVANIM_FLOAT
IA_T_UNUSED static char *ia_t_okeys[IA_T_ORACLE_MAX];
IA_T_UNUSED static double ia_t_ovals[IA_T_ORACLE_MAX];
IA_T_UNUSED static int ia_t_on;
IA_T_UNUSED static int ia_t_oracle_missing;
#endif

IA_T_UNUSED static void ia_t_oracle_open(void)
{
    char path[512];
    const char *dir = getenv("IA_ORACLE_DIR");
    if (!dir) dir = "build/oracle";
    snprintf(path, sizeof path, "%s/%s.txt", dir, ia_t_name);
#ifdef INVANIM_FLOAT
    ia_t_ofile = fopen(path, "w");
    if (!ia_t_ofile) fprintf(stderr, "%s: cannot write oracle file %s\n", ia_t_name, path);
#else
    {
        FILE *f = fopen(path, "r");
        char key[256];
        double v;
        if (!f) {
            ia_t_oracle_missing = 1;
            fprintf(stderr, "%s: no float oracle at %s (run the float build first); "
                            "fixed-vs-float checks skipped\n", ia_t_name, path);
            ia_t_skip++;
            return;
        }
        while (ia_t_on < IA_T_ORACLE_MAX && fscanf(f, "%255s %lf", key, &v) == 2) {
            ia_t_okeys[ia_t_on] = (char *)malloc(strlen(key) + 1);
            strcpy(ia_t_okeys[ia_t_on], key);
            ia_t_ovals[ia_t_on] = v;
            ia_t_on++;
        }
        fclose(f);
    }
#endif
}

/* Record (float build) or compare (fixed build) one value under a key.  Keys
 * must be unique per test file and free of spaces. */
IA_T_UNUSED static void ia_t_oracle(const char *key, double got, double tol, const char *file, int line)
{
#ifdef INVANIM_FLOAT
    (void)tol; (void)file; (void)line;
    if (ia_t_ofile) fprintf(ia_t_ofile, "%s %.17g\n", key, got);
#else
    static int cursor;
    int i, k;
    if (ia_t_oracle_missing) return;
    /* Keys come in the same order in both builds: search from the cursor. */
    for (k = 0; k < ia_t_on; k++) {
        i = (cursor + k) % ia_t_on;
        if (strcmp(ia_t_okeys[i], key) == 0) {
            cursor = i + 1;
            if (fabs(got - ia_t_ovals[i]) <= tol) {
                ia_t_pass++;
            } else {
                ia_t_fail++;
                fprintf(stderr, "%s:%d: FAIL: fixed %s = %.9g, float %.9g (tol %.3g)\n", file,
                        line, key, got, ia_t_ovals[i], tol);
            }
            return;
        }
    }
    ia_t_fail++;
    fprintf(stderr, "%s:%d: FAIL: oracle key %s not in the float build's record\n", file, line,
            key);
#endif
}
#define ORACLE(key, got, tol) ia_t_oracle((key), (double)(got), (tol), __FILE__, __LINE__)

#define TEST_BEGIN(name)                                                             \
    do {                                                                             \
        ia_t_name = (name);                                                          \
        ia_t_oracle_open();                                                          \
    } while (0)

static int ia_t_end(void)
{
    if (ia_t_ofile) fclose(ia_t_ofile);
    printf("%s%s: %d passed, %d failed", ia_t_name,
#ifdef INVANIM_FLOAT
           " (float)",
#else
           "",
#endif
           ia_t_pass, ia_t_fail);
    if (ia_t_skip) printf(", %d skipped", ia_t_skip);
    printf("\n");
    return ia_t_fail ? 1 : 0;
}
#define TEST_END() ia_t_end()

#include "slurp.h"

/* Where ../shared/data is (IA_DATA overrides); NULL when absent. */
IA_T_UNUSED static inline const char *ia_t_data_dir(void)
{
    static char buf[512];
    const char *env = getenv("IA_DATA");
    FILE *f;
    if (env && *env) return env;
    strcpy(buf, "../shared/data");
    snprintf(buf + strlen(buf), sizeof buf - strlen(buf), "/README.md");
    f = fopen(buf, "r");
    if (!f) return NULL;
    fclose(f);
    buf[strlen(buf) - strlen("/README.md")] = 0;
    return buf;
}

#endif
