#!/usr/bin/python3
"""tests/bench_nltk.py - invanim's Earley-Stolcke parser against NLTK's
InsideChartParser and ViterbiParser, timed side by side in one run.

Usage: /usr/bin/python3 tests/bench_nltk.py BUILD_DIR [--runs 3]
       (normally through `make bench-parse`)

Grammars: tests/tea_grammars.py --epsilon-free (NLTK's parsers cannot take
empty rules; the expansion is the same language and distribution) with 2,
5, 10 and 20 procedures, strings: sentences of the true temae (about 20 to
220 primitives).  Both sides get the same grammar file and the same string.
  NLTK    InsideChartParser(g).parse(s) summed over its parses, and
          ViterbiParser(g).parse(s); grammar loading excluded; time = the
          best of --runs runs (a run repeats the parse until it takes 0.2 s).
  invanim BUILD/bench_parse --time R --string S G: R parses (init and every
          segment: inside, Viterbi and prefix together, the numbers
          `invanim parse` prints), us_per_parse; and BUILD/invanim parse G
          --string S as a process (start, grammar loading, parse, print),
          best of --runs.
The ratios are NLTK's time over bench_parse's.  The values are compared too
(relative 1e-4: the fixed build's tolerance), so a fast wrong answer shows;
and invanim on the same temae written with empty rules (O_x -> 'x' | [],
the same language and distribution) must give NLTK's numbers as well.
Exits 1 when a value differs, else 0 (the times are a report).
"""
import argparse
import os
import subprocess
import sys
import time

try:
    import nltk
    from nltk.parse.pchart import InsideChartParser
except ImportError:
    print("bench-parse: NLTK comparison skipped: nltk cannot be imported by %s" % sys.executable)
    sys.exit(0)

HERE = os.path.dirname(os.path.abspath(__file__))


def best_time(fn, runs, min_s=0.2):
    best, val = None, None
    for _ in range(runs):
        n, t0 = 0, time.perf_counter()
        while True:
            val = fn()
            n += 1
            dt = time.perf_counter() - t0
            if dt >= min_s:
                break
        per = dt / n
        best = per if best is None else min(best, per)
    return best, val


def kv(line):
    return dict(t.split("=", 1) for t in line.split() if "=" in t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--procedures", default="2,5,10,20")
    a = ap.parse_args()
    bp = os.path.join(a.build, "bench_parse")
    inv = os.path.join(a.build, "invanim")
    rows = []
    agree = disagree = 0
    for nproc in [int(x) for x in a.procedures.split(",")]:
        d = os.path.join(a.build, "tea_nltk", "p%d" % nproc)
        subprocess.run([sys.executable, os.path.join(HERE, "tea_grammars.py"), d, "--epsilon-free",
                        "--procedures", str(nproc), "--temae", "1", "--segments", "0",
                        "--strings", "1", "--seed", str(2006 + nproc)], check=True)
        gpath = os.path.join(d, "temae00.pcfg")
        s = open(os.path.join(d, "strings.txt")).read().split()
        text = open(gpath).read()
        g = nltk.PCFG.fromstring(text)
        t_in, v_in = best_time(lambda: sum(t.prob() for t in InsideChartParser(g).parse(s)), a.runs)
        t_vi, v_vi = best_time(lambda: next(iter(nltk.ViterbiParser(g).parse(s))).prob(), a.runs)
        # invanim through the core API: enough repeats for about 0.2 s
        rep, us, got = 1, None, None
        for _ in range(12):
            r = subprocess.run([bp, "--time", str(rep), "--string", " ".join(s), gpath],
                               capture_output=True, text=True)
            if r.returncode != 0:
                print("bench-parse: bench_parse --time failed on %s: %s" % (gpath, r.stderr.strip()))
                break
            got = kv(r.stdout)
            us = float(got["us_per_parse"])
            if us * rep >= 2e5:
                break
            rep = max(rep * 2, int(2.5e5 / max(us, 1e-3)))
        if us is None:
            continue
        best_us = us
        for _ in range(a.runs - 1):
            r = subprocess.run([bp, "--time", str(rep), "--string", " ".join(s), gpath],
                               capture_output=True, text=True)
            if r.returncode == 0:
                best_us = min(best_us, float(kv(r.stdout)["us_per_parse"]))
        t_cli = None
        if os.access(inv, os.X_OK):
            for _ in range(a.runs):
                t0 = time.perf_counter()
                r = subprocess.run([inv, "parse", gpath, "--string", " ".join(s)],
                                   capture_output=True, text=True)
                dt = time.perf_counter() - t0
                if r.returncode == 0:
                    t_cli = dt if t_cli is None else min(t_cli, dt)
        for name, ref, key in (("inside", v_in, "inside"), ("viterbi", v_vi, "viterbi")):
            mine = float(got.get(key, "nan").split("*")[0]) if "*" not in got.get(key, "") else None
            if mine is not None and ref > 0 and abs(mine - ref) <= 1e-4 * ref:
                agree += 1
            else:
                disagree += 1
                print("bench-parse: %s of %s (%d symbols): NLTK %.9g, invanim %s"
                      % (name, gpath, len(s), ref, got.get(key)))
        # the same temae with its empty rules (what NLTK cannot take): the same
        # language and distribution, so the same inside and Viterbi
        de = os.path.join(a.build, "tea_nltk", "p%d_eps" % nproc)
        subprocess.run([sys.executable, os.path.join(HERE, "tea_grammars.py"), de,
                        "--procedures", str(nproc), "--temae", "1", "--segments", "0",
                        "--strings", "1", "--seed", str(2006 + nproc)], check=True)
        r = subprocess.run([bp, "--time", "1", "--string", " ".join(s), os.path.join(de, "temae00.pcfg")],
                           capture_output=True, text=True)
        ge = kv(r.stdout) if r.returncode == 0 else {}
        for name, ref, key in (("inside", v_in, "inside"), ("viterbi", v_vi, "viterbi")):
            txt = ge.get(key, "")
            mine = float(txt) if txt and "*" not in txt else None
            if mine is not None and ref > 0 and abs(mine - ref) <= 1e-4 * ref:
                agree += 1
            else:
                disagree += 1
                print("bench-parse: %s of %s with empty rules (%d symbols): NLTK on the expanded "
                      "grammar %.9g, invanim %s" % (name, de, len(s), ref, txt or r.stderr.strip()))
        rows.append((nproc, len(s), t_in, t_vi, best_us * 1e-6, t_cli, v_in))
    print()
    print("| procedures | symbols | NLTK Inside ms | NLTK Viterbi ms | invanim us | "
          "Inside / invanim | Viterbi / invanim | invanim parse process ms | inside |")
    print("|---|---|---|---|---|---|---|---|---|")
    for nproc, n, t_in, t_vi, t_me, t_cli, v in rows:
        print("| %d | %d | %.2f | %.2f | %.1f | %.0fx | %.0fx | %s | %.6g |"
              % (nproc, n, t_in * 1e3, t_vi * 1e3, t_me * 1e6, t_in / t_me, t_vi / t_me,
                 "%.2f" % (t_cli * 1e3) if t_cli is not None else "-", v))
    print()
    print("bench-parse: NLTK agreement: %d values agree within 1e-4, %d differ" % (agree, disagree))
    return 1 if disagree else 0


if __name__ == "__main__":
    sys.exit(main())
