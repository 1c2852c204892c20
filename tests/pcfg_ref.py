#!/usr/bin/python3
"""tests/pcfg_ref.py - `invanim parse` against exact references and NLTK.

Usage: /usr/bin/python3 tests/pcfg_ref.py [--invanim build/invanim]
           [--float build/invanim_float] [--seed N] [--families N] [--quick]
           [--selftest]

Random PCFGs (seeded) in NLTK's syntax, in families of three grammars over
one alphabet (strings up to 12 symbols): left recursion, unit productions and unit cycles (A -> B,
B -> A), epsilon rules, ambiguous rules.  Inputs: strings sampled from the
grammars, strings in none of them, and lattices (2-4 segments, 2-3
candidates each, sometimes a terminal no grammar has, sometimes a name
repeated in a segment: the header says repeated names add up).

References, all in exact rational arithmetic (fractions.Fraction):
  inside   a CKY-like chart over every non-empty span of the input for the
           grammar as written (no CNF): for a span, the rules' splits that
           use two or more non-empty parts only need shorter spans; the
           splits where one symbol covers the whole span and the others
           derive the empty string give a linear system
           beta = c + M beta, M[A][B] = sum p * prod(null of the others),
           solved exactly (M <= the expected-children matrix elementwise,
           whose spectral radius is below 1, so I - M is invertible).
  viterbi  the same chart with max for sum; the linear part is a best path
           without repeated nonterminals (a cycle only multiplies by a
           probability <= 1), found exactly by #nonterminals rounds of
           relaxation.
  prefix   Jelinek-Lafferty generalised to any rule shape: pi[X][i] =
           sum over v of P(X =>* w[i:] v), by rules: the symbols before the
           one in which the input ends derive exact spans (the inside
           chart), that one prefix-derives the rest, those after it derive
           anything (probability 1: a proper grammar is consistent).  The
           part where the input's rest starts at the rule's left edge is a
           linear system with the left-corner matrix, solved exactly.
  null     P(X =>* empty) is the least fixed point of a polynomial system,
           irrational in general: Kleene iteration rounded down to 2^-300,
           stopped when a step changes less than 2^-280 (the error is then
           below 2^-270, far under any tolerance here).
  lattice  brute force over every candidate sequence: sum of likelihood
           products times inside (or prefix), max of products times viterbi.
Checks of the references themselves (--selftest runs only these):
  NLTK     InsideChartParser (sum of its parses' probabilities) where the
           grammar is finitely ambiguous (no epsilon, no unit cycle; it
           recurses forever on unit cycles and fails on empty rules), and
           ViterbiParser where there are no empty rules (it misses them).
  search   best-first enumeration of leftmost derivations with the
           remaining mass as a bound: lower <= exact <= lower + remaining,
           for inside and prefix; the first complete derivation of the
           input popped is the Viterbi parse (probabilities never grow
           along a derivation).
  sums     prefix(w) = inside(w) + sum over terminals a of prefix(w a).
`invanim parse` (fixed: relative error <= 1e-4; float: <= 1e-9, or the
resolution of the digits it printed if coarser) on every value above 1e-30,
and below it too (the header promises a scaled domain that never
underflows);
an exact zero must be printed as 0; the best interpretation must be the
exact one's (inputs whose best two are within 1e-6 of each other are not
asked); --online's prefix and posterior after every segment; --tree's tree
must yield the input (a candidate sequence of the lattice) and have the
Viterbi probability.  Prints `N passed, N failed` last; exits 1 on a
failure; `skipped: ...` and exit 0 without nltk or without the binary.
"""
import argparse
import heapq
import os
import random
import subprocess
import sys
import tempfile
import time
from decimal import Decimal
from fractions import Fraction

try:
    import numpy
    import nltk
    from nltk.parse.pchart import InsideChartParser
except ImportError:
    if __name__ == "__main__":
        print("pcfg_ref: skipped: nltk or numpy cannot be imported by %s" % sys.executable)
        print("pcfg_ref: 0 passed, 0 failed, 1 skipped")
        sys.exit(0)
    raise

# ---------------------------------------------------------------- grammars


class Grammar:
    """rules: list of (lhs, rhs tuple, Fraction p, text of p).  Nonterminals
    are the left-hand sides; every other symbol is a terminal."""

    def __init__(self, rules, start=None):
        self.rules = rules
        self.start = start or rules[0][0]
        self.nts = []
        for lhs, _, _, _ in rules:
            if lhs not in self.nts:
                self.nts.append(lhs)
        self.terms = sorted({s for _, rhs, _, _ in rules for s in rhs if s not in self.nts})
        self.by_lhs = {a: [(rhs, p) for l, rhs, p, _ in rules if l == a] for a in self.nts}
        self.prob = {}
        for l, rhs, p, _ in rules:
            self.prob[(l, rhs)] = self.prob.get((l, rhs), 0) + p
        self._null = None
        self._nullv = None

    def is_nt(self, s):
        return s in self.by_lhs

    def text(self):
        out = []
        for a in self.nts:
            alts = []
            for l, rhs, p, pt in self.rules:
                if l != a:
                    continue
                syms = " ".join(s if self.is_nt(s) else "'%s'" % s for s in rhs)
                alts.append(("%s [%s]" % (syms, pt)).strip())
            out.append("%s -> %s" % (a, " | ".join(alts)))
        return "\n".join(out) + "\n"

    def has_epsilon(self):
        return any(len(rhs) == 0 for _, rhs, _, _ in self.rules)

    def has_unit_cycle(self):
        unit = {a: {rhs[0] for rhs, _ in self.by_lhs[a] if len(rhs) == 1 and self.is_nt(rhs[0])}
                for a in self.nts}
        # with epsilon rules a longer rule can act as a unit rule too
        nullable = {a for a in self.nts if self.null()[a] > 0}
        for a in self.nts:
            for rhs, _ in self.by_lhs[a]:
                for m, s in enumerate(rhs):
                    if self.is_nt(s) and all(self.is_nt(t) and t in nullable
                                             for k, t in enumerate(rhs) if k != m):
                        unit[a].add(s)
        for a in self.nts:
            seen, todo = set(), list(unit[a])
            while todo:
                b = todo.pop()
                if b == a:
                    return True
                if b not in seen:
                    seen.add(b)
                    todo.extend(unit[b])
        return False

    def expected_children(self):
        idx = {a: k for k, a in enumerate(self.nts)}
        n = len(self.nts)
        e = [[0.0] * n for _ in range(n)]
        for l, rhs, p, _ in self.rules:
            for s in rhs:
                if self.is_nt(s):
                    e[idx[l]][idx[s]] += float(p)
        return e

    def null(self):
        """P(X =>* empty), rounded down to 2^-300 (see the module comment)."""
        if self._null is None:
            scale = 2 ** 300
            x = {a: Fraction(0) for a in self.nts}
            for _ in range(100000):
                y = {}
                for a in self.nts:
                    s = Fraction(0)
                    for rhs, p in self.by_lhs[a]:
                        t = p
                        for sym in rhs:
                            t = t * x[sym] if self.is_nt(sym) else 0
                            if t == 0:
                                break
                        s += t
                    y[a] = Fraction(int(s * scale), scale)   # floor: stays below the fixpoint
                done = max(abs(y[a] - x[a]) for a in self.nts) < Fraction(1, 2 ** 280)
                x = y
                if done:
                    break
            else:
                raise RuntimeError("null probabilities did not converge")
            self._null = x
        return self._null

    def nullv(self):
        """The best empty derivation of each nonterminal (0 when none)."""
        if self._nullv is None:
            x = {a: Fraction(0) for a in self.nts}
            for _ in range(len(self.nts) + 1):
                y = {}
                for a in self.nts:
                    best = Fraction(0)
                    for rhs, p in self.by_lhs[a]:
                        t = p
                        for sym in rhs:
                            t = t * x[sym] if self.is_nt(sym) else 0
                        best = max(best, t)
                    y[a] = best
                x = y
            self._nullv = x
        return self._nullv


def solve(m, c):
    """x = c + m x, exactly (Gauss-Jordan on I - m)."""
    n = len(c)
    a = [[(1 if i == j else 0) - m[i][j] for j in range(n)] + [c[i]] for i in range(n)]
    for col in range(n):
        piv = next(r for r in range(col, n) if a[r][col] != 0)
        a[col], a[piv] = a[piv], a[col]
        inv = 1 / a[col][col]
        a[col] = [v * inv for v in a[col]]
        for r in range(n):
            if r != col and a[r][col] != 0:
                f = a[r][col]
                a[r] = [v - f * w for v, w in zip(a[r], a[col])]
    return [a[i][n] for i in range(n)]


class Exact:
    """Inside, Viterbi and prefix probabilities of one string (a tuple of
    terminals, non-empty) or one lattice (a list of dicts terminal ->
    likelihood: a terminal's span weight is its likelihood, so the sums run
    over every candidate sequence too and the max over sequences and
    trees together) under a Grammar, exactly."""

    def __init__(self, g, w):
        # a string is a lattice of one candidate of likelihood 1 a segment
        self.segs = [x if isinstance(x, dict) else {x: Fraction(1)} for x in w]
        self.g, self.n = g, len(w)
        self.N, self.Nv = g.null(), g.nullv()
        self._inside_chart()

    def span(self, x, i, j, table, nullt):
        if i == j:
            return nullt[x] if self.g.is_nt(x) else 0
        if self.g.is_nt(x):
            return table.get((x, i, j), 0)
        return self.segs[i].get(x, 0) if j == i + 1 else 0

    def _seq(self, rhs, i, j, table, nullt, vit):
        """Weight of rhs covering [i, j] exactly (sum or max over splits)."""
        f = {i: Fraction(1)}
        for x in rhs:
            h = {}
            for a, va in f.items():
                for b in range(a, j + 1):
                    s = self.span(x, a, b, table, nullt)
                    if s == 0:
                        continue
                    v = va * s
                    if vit:
                        if v > h.get(b, 0):
                            h[b] = v
                    else:
                        h[b] = h.get(b, 0) + v
            f = h
            if not f:
                return 0
        return f.get(j, 0)

    def _inside_chart(self):
        g, n = self.g, self.n
        nts = g.nts
        idx = {a: k for k, a in enumerate(nts)}
        self.beta, self.vit = {}, {}
        # the linear parts (same span) depend only on the grammar
        m = [[Fraction(0)] * len(nts) for _ in nts]
        mv = [[Fraction(0)] * len(nts) for _ in nts]
        for l, rhs, p, _ in g.rules:
            for k, x in enumerate(rhs):
                if not g.is_nt(x):
                    continue
                t, tv = p, p
                for kk, y in enumerate(rhs):
                    if kk != k:
                        t *= self.N[y] if g.is_nt(y) else 0
                        tv *= self.Nv[y] if g.is_nt(y) else 0
                m[idx[l]][idx[x]] += t
                mv[idx[l]][idx[x]] = max(mv[idx[l]][idx[x]], tv)
        for length in range(1, n + 1):
            for i in range(0, n - length + 1):
                j = i + length
                c = [sum((p * self._seq(rhs, i, j, self.beta, self.N, False)
                          for rhs, p in g.by_lhs[a]), Fraction(0)) for a in nts]
                x = solve(m, c)
                for a, v in zip(nts, x):
                    if v:
                        self.beta[(a, i, j)] = v
                cv = [max([p * self._seq(rhs, i, j, self.vit, self.Nv, True)
                           for rhs, p in g.by_lhs[a]] + [Fraction(0)]) for a in nts]
                v = list(cv)
                for _ in range(len(nts) + 1):
                    v = [max([cv[r]] + [mv[r][s] * v[s] for s in range(len(nts))])
                         for r in range(len(nts))]
                for a, val in zip(nts, v):
                    if val:
                        self.vit[(a, i, j)] = val

    def inside(self):
        return self.beta.get((self.g.start, 0, self.n), Fraction(0))

    def viterbi(self):
        return self.vit.get((self.g.start, 0, self.n), Fraction(0))

    def prefix(self):
        g, n = self.g, self.n
        nts = g.nts
        idx = {a: k for k, a in enumerate(nts)}
        lc = [[Fraction(0)] * len(nts) for _ in nts]
        for l, rhs, p, _ in g.rules:
            t = p
            for x in rhs:
                if g.is_nt(x):
                    lc[idx[l]][idx[x]] += t
                    t *= self.N[x]
                else:
                    break
                if t == 0:
                    break
        pi = {}

        def pi_of(x, j):
            if g.is_nt(x):
                return pi.get((x, j), 0)
            return self.segs[j].get(x, 0) if j == n - 1 else 0

        for i in range(n - 1, -1, -1):
            c = []
            for a in nts:
                s = Fraction(0)
                for rhs, p in g.by_lhs[a]:
                    f = {i: Fraction(1)}          # rhs[:k] covers [i, b]
                    for x in rhs:
                        for b, vb in f.items():
                            if b == i and g.is_nt(x):
                                continue          # the linear part, in lc
                            if b < n:
                                s += p * vb * pi_of(x, b)
                        h = {}
                        for b0, vb in f.items():
                            for b in range(b0, n):
                                sp = self.span(x, b0, b, self.beta, self.N)
                                if sp:
                                    h[b] = h.get(b, 0) + vb * sp
                        f = h
                        if not f:
                            break
                c.append(s)
            for a, v in zip(nts, solve(lc, c)):
                if v:
                    pi[(a, i)] = v
        return pi.get((g.start, 0), Fraction(0))


# ------------------------------------------------------- reference checks


def search_bounds(g, w, pops=4000):
    """Best-first over leftmost derivations, one search for the sentence and
    one for the prefix: (inside_lo, inside_rem, prefix_lo, prefix_rem,
    viterbi or None).  The remaining mass is what the unexpanded forms still
    hold (each form's completions sum to its probability: the grammar is
    consistent), so lo <= exact <= lo + rem."""
    n = len(w)
    nts = set(g.nts)
    rules = {a: [(rhs, q, sum(1 for s in rhs if s not in nts)) for rhs, q in g.by_lhs[a]]
             for a in g.nts}

    def run(for_prefix):
        # entries: (-p, tick, p, form, leading terminals, terminals)
        heap = [(-1.0, 0, Fraction(1), (g.start,), 0, 0)]
        tick, lo, vit = 1, Fraction(0), None
        for _ in range(pops):
            if not heap:
                break
            _, _, p, form, k, nterm = heapq.heappop(heap)
            if form[:min(k, n)] != w[:min(k, n)]:
                continue
            if for_prefix and k >= n:
                lo += p                      # every completion starts with w
                continue
            if k == len(form):
                if not for_prefix and k == n:
                    lo += p
                    if vit is None:
                        vit = p
                continue
            if not for_prefix and nterm > n:
                continue
            rest = form[k + 1:]
            for rhs, q, t in rules[form[k]]:
                nf = form[:k] + rhs + rest
                nk = k
                while nk < len(nf) and nf[nk] not in nts:
                    nk += 1
                heapq.heappush(heap, (-float(p * q), tick, p * q, nf, nk, nterm + t))
                tick += 1
        return lo, sum((e[2] for e in heap), Fraction(0)), vit

    in_lo, in_rem, vit = run(False)
    pre_lo, pre_rem, _ = run(True)
    return in_lo, in_rem, pre_lo, pre_rem, vit


def nltk_grammar(g):
    return nltk.PCFG.fromstring(g.text())


def nltk_inside(ng, w):
    try:
        ng.check_coverage(list(w))
    except ValueError:
        return 0.0                  # NLTK refuses words it has no rule for
    return sum(t.prob() for t in InsideChartParser(ng).parse(list(w)))


def nltk_viterbi(ng, w):
    try:
        ng.check_coverage(list(w))
    except ValueError:
        return 0.0
    for t in nltk.ViterbiParser(ng).parse(list(w)):
        return t.prob()
    return 0.0


# ---------------------------------------------------------- random grammars


def prob_texts(rng, k, units=20):
    """k probabilities summing to 1 exactly: multiples of 1/units."""
    cuts = sorted(rng.sample(range(1, units), k - 1))
    parts = [b - a for a, b in zip([0] + cuts, cuts + [units])]
    out = []
    for q in parts:
        f = Fraction(q, units)
        out.append((f, str(Decimal(f.numerator) / Decimal(f.denominator))))
    return out


def random_grammar(rng, terms, features, big=False):
    """features: a set of 'left', 'cycle', 'eps', 'hidden', 'ambig'; big:
    up to 8 nonterminals, 4 more alternatives each, right-hand sides up to 5."""
    for _ in range(1000):
        nts = ["S", "A", "B", "C", "D", "E", "F", "G"][:rng.randint(5, 8) if big else rng.randint(3, 5)]
        alts = {a: [] for a in nts}
        for a in nts:
            # one alternative that can end the recursion: terminals only
            alts[a].append(tuple(rng.choice(terms) for _ in range(rng.randint(1, 2))))
            for _ in range(rng.randint(0, 4 if big else 2)):
                rhs = []
                for _ in range(rng.randint(1, 5 if big else 3)):
                    rhs.append(rng.choice(nts[1:]) if rng.random() < 0.5 else rng.choice(terms))
                alts[a].append(tuple(rhs))
        if "left" in features:
            a = rng.choice(nts)
            alts[a].append((a, rng.choice(terms)))
        if "cycle" in features:
            a, b = rng.sample(nts[1:], 2)
            alts[a].append((b,))
            alts[b].append((a,))
            alts["S"].append((a,))
        if "eps" in features:
            nul = rng.sample(nts[1:], rng.randint(1, 2))
            for a in nul:
                alts[a].append(())
            if "hidden" in features:
                # left recursion behind a nullable symbol: A -> N A t
                a = rng.choice(nts)
                alts[a].append((nul[0], a, rng.choice(terms)))
        if "ambig" in features:
            # two trees for the same strings: S -> A t and S -> B -> A t
            a, b = rng.sample(nts[1:], 2)
            t = rng.choice(terms)
            alts["S"].append((a, t))
            alts["S"].append((b,))
            alts[b].append((a, t))
        rules = []
        for a in nts:
            uniq = []                   # a repeated rule would be one tree to NLTK
            for r in alts[a]:
                if r not in uniq:
                    uniq.append(r)
            uniq = uniq[:19]
            for r, (p, pt) in zip(uniq, prob_texts(rng, len(uniq))):
                rules.append((a, r, p, pt))
        g = Grammar(rules, "S")
        if acceptable(g):
            return g
    raise RuntimeError("no acceptable grammar")


def spectral_radius(e):
    return float(max(abs(numpy.linalg.eigvals(numpy.array(e))))) if e else 0.0


def acceptable(g):
    # every nonterminal used is defined (by construction), reachable, productive
    reach, todo = {g.start}, [g.start]
    while todo:
        a = todo.pop()
        for rhs, _ in g.by_lhs[a]:
            for s in rhs:
                if g.is_nt(s) and s not in reach:
                    reach.add(s)
                    todo.append(s)
    if reach != set(g.nts):
        return False
    if spectral_radius(g.expected_children()) > 0.85:
        return False
    # compiled variants (one per way the nullable symbols can be empty) fit
    nullable = {a for a in g.nts if g.null()[a] > 0}
    variants = sum(2 ** sum(1 for s in rhs if s in nullable) for _, rhs, _, _ in g.rules)
    return variants <= 120 and g.null()[g.start] < Fraction(1, 2)


def sample(rng, g, maxlen, depth=0):
    out = []

    def go(a, d):
        if d > 40 or len(out) > maxlen:
            raise ValueError
        r = rng.random()
        for rhs, p in g.by_lhs[a]:
            r -= float(p)
            if r <= 0:
                break
        for s in rhs:
            if g.is_nt(s):
                go(s, d + 1)
            else:
                out.append(s)
    go(g.start, 0)
    if not out or len(out) > maxlen:
        raise ValueError
    return tuple(out)


# -------------------------------------------------------------- invanim


def fnum(text):
    return Fraction(Decimal(text))


def digits_of(text):
    mant = text.lower().split("e")[0].replace(".", "").replace("-", "").lstrip("0")
    return max(len(mant), 1)


def run_invanim(binary, files, args):
    r = subprocess.run([binary, "parse"] + files + args, capture_output=True, text=True,
                       timeout=60)
    return r.returncode, r.stdout, r.stderr


def parse_output(out, files):
    """{file: {key: text}}, best file, posterior text, {file: tree}, online
    list of (k, file, prefix text, posterior text)."""
    vals, trees, online = {}, {}, []
    best = post = None
    last = None
    for line in out.splitlines():
        line = line.strip()
        if not line:
            continue
        if line.startswith("("):
            if last is not None:
                trees[last] = line
            continue
        toks = line.split()
        if toks[0].startswith("best="):
            best = toks[0][5:]
            post = dict(t.split("=", 1) for t in toks[1:]).get("posterior")
            continue
        if toks[0].startswith("k="):
            kv = dict(t.split("=", 1) for t in toks[1:] if "=" in t)
            online.append((int(toks[0][2:]), toks[1], kv.get("prefix"), kv.get("posterior")))
            continue
        if toks[0] in files:
            vals[toks[0]] = dict(t.split("=", 1) for t in toks[1:] if "=" in t)
            last = toks[0]
    return vals, best, post, trees, online


class Tally:
    def __init__(self, verbose):
        self.passed = self.failed = self.tiny = 0
        self.verbose = verbose
        self.fails = []

    def check(self, ok, what):
        if ok:
            self.passed += 1
        else:
            self.failed += 1
            self.fails.append(what)
            print("FAIL: " + what)
        return ok

    def close(self, ref, text, tol, what):
        """ref Fraction; text as printed (None: missing)."""
        if text is None:
            return self.check(False, what + ": missing")
        try:
            got = fnum(text)
        except Exception:
            return self.check(False, what + ": not a number: %r" % text)
        if ref == 0:
            return self.check(got == 0, "%s: want 0, got %s" % (what, text))
        if ref <= Fraction(1, 10 ** 30):
            # below the 1e-30 floor the header still promises relative
            # accuracy (a scaled domain that never underflows): held to the same
            self.tiny += 1
        res = Fraction(5, 10 ** digits_of(text))     # half a unit of the last digit printed
        t = max(Fraction(tol), res)
        err = abs(got - ref) / ref
        return self.check(err <= t, "%s: want %.12g, got %s (rel %.3g > %.3g)"
                          % (what, float(ref), text, float(err), float(t)))


def tree_prob(g, text):
    t = nltk.Tree.fromstring(text)
    p = Fraction(1)

    def go(node):
        nonlocal p
        if isinstance(node, str):
            return
        rhs = tuple(c if isinstance(c, str) else c.label() for c in node)
        p *= g.prob.get((node.label(), rhs), 0)
        for c in node:
            go(c)
    go(t)
    return p, tuple(t.leaves())


# ------------------------------------------------------------------- main


def lattice_refs(g, lat, cache):
    """Brute force over every candidate sequence of lat (list of dicts
    symbol -> Fraction likelihood, duplicates already added up): (inside,
    viterbi, prefix after each k, best sequences set)."""
    def ex(seq):
        key = (id(g), seq)
        if key not in cache:
            cache[key] = Exact(g, seq)
        return cache[key]
    seqs = [((), Fraction(1))]
    pre = []
    for seg in lat:
        seqs = [(s + (a,), l * la) for s, l in seqs for a, la in seg.items()]
        pre.append(sum((l * ex(s).prefix() for s, l in seqs), Fraction(0)))
    inside = sum((l * ex(s).inside() for s, l in seqs), Fraction(0))
    vit = max([l * ex(s).viterbi() for s, l in seqs] + [Fraction(0)])
    return inside, vit, pre


def lattice_chart(g, lat):
    """The lattice's inside, Viterbi and prefix after each segment, by the
    chart over the lattice itself."""
    e = Exact(g, lat)
    return e.inside(), e.viterbi(), [Exact(g, lat[:k]).prefix() for k in range(1, len(lat))] + \
        [e.prefix()]


def make_family(rng, fam, big=False):
    terms = ["a", "b", "c", "d"][:rng.randint(2, 4)]
    kinds = [{"left"}, {"cycle"}, {"eps"}, {"ambig"}, {"left", "eps"}, {"cycle", "eps"},
             {"left", "cycle", "ambig"}, set(), {"eps", "hidden"}, {"eps", "hidden", "cycle"}]
    gs = []
    for k in range(3):
        feats = kinds[(fam * 3 + k) % len(kinds)]
        gs.append((random_grammar(rng, terms, feats, big), feats))
    return terms, gs


def fixed_cases(bins, tmp, T):
    """Cases the random families do not reach: Catalan ambiguity (S -> S S,
    40 symbols: about 10^20 trees, beyond NLTK's enumeration; the exact chart
    as reference) and long streams: 500 segments of likelihood 1e-30 on a
    left- and a right-recursive grammar, closed form (1/2)^n 10^(-30 n) for
    inside and Viterbi, twice that for the prefix: far below double's
    range, where only the scaled domain keeps the digits."""
    cat = Grammar([("S", ("S", "S"), Fraction(3, 10), "0.3"), ("S", ("a",), Fraction(7, 10), "0.7")])
    gl = Grammar([("S", ("S", "a"), Fraction(1, 2), "0.5"), ("S", ("a",), Fraction(1, 2), "0.5")])
    gr = Grammar([("S", ("a", "S"), Fraction(1, 2), "0.5"), ("S", ("a",), Fraction(1, 2), "0.5")])
    paths = {}
    for name, g in (("catalan", cat), ("left", gl), ("right", gr)):
        paths[name] = os.path.join(tmp, "fixed_%s.pcfg" % name)
        with open(paths[name], "w") as f:
            f.write(g.text())
    n_long = 500
    lpath = os.path.join(tmp, "fixed_long.lat")
    with open(lpath, "w") as f:
        f.write("a:1e-30 b:0.5\n" * n_long)
    long_in = Fraction(1, 2) ** n_long * Fraction(1, 10 ** 30) ** n_long
    for path, tol, bname in bins:
        for n in (8, 40):
            e = Exact(cat, ("a",) * n)
            rc, out, err = run_invanim(path, [paths["catalan"]], ["--string", " ".join("a" * n)])
            vals = parse_output(out, [paths["catalan"]])[0].get(paths["catalan"], {})
            for key, ref in (("inside", e.inside()), ("viterbi", e.viterbi()), ("prefix", e.prefix())):
                T.close(ref, vals.get(key), tol, "%s catalan a^%d %s" % (bname, n, key))
        rc, out, err = run_invanim(path, [paths["left"], paths["right"]], ["--lattice", lpath])
        vals, best, post, _, _ = parse_output(out, [paths["left"], paths["right"]])
        for name in ("left", "right"):
            v = vals.get(paths[name], {})
            T.close(long_in, v.get("inside"), tol, "%s long stream %s inside" % (bname, name))
            T.close(long_in, v.get("viterbi"), tol, "%s long stream %s viterbi" % (bname, name))
            T.close(2 * long_in, v.get("prefix"), tol, "%s long stream %s prefix" % (bname, name))
        T.close(Fraction(1, 2), post, tol, "%s long stream posterior of two equal grammars" % bname)
    unreachable_and_near_one(bins, tmp, T)


def unreachable_and_near_one(bins, tmp, T):
    """A grammar with nonterminals no rule reaches (NLTK reads it and parses
    with it): accepted with a warning naming the first one's line, and the
    numbers NLTK's.  Unit cycles and left recursion of probability near 1:
    1 - p is where rounding errors grow by 1/(1 - p); the closures take it
    from the rules that leave the cycle, so inside and prefix stay within
    2e-9 of the exact value (not the 1e-4 of the random families) and never
    above 1."""
    g = Grammar([("S", ("A", "b"), Fraction(3, 5), "0.6"), ("S", ("b",), Fraction(2, 5), "0.4"),
                 ("A", ("a",), Fraction(7, 10), "0.7"), ("A", ("a", "A"), Fraction(3, 10), "0.3"),
                 ("T", ("c", "S"), Fraction(1, 4), "0.25"), ("T", ("U",), Fraction(3, 4), "0.75"),
                 ("U", ("d",), Fraction(1), "1.0")])
    path = os.path.join(tmp, "unreachable.pcfg")
    with open(path, "w") as f:
        f.write(g.text())
    ng = nltk_grammar(g)
    for path_b, tol, bname in bins:
        for s in (("b",), ("a", "b"), ("a", "a", "a", "b"), ("c", "b"), ("d",)):
            rc, out, err = run_invanim(path_b, [path], ["--string", " ".join(s)])
            T.check(rc == 0 and "unreachable.pcfg:3: warning: nonterminal 'T' is unreachable" in err,
                    "%s unreachable: exit %d, warning %r" % (bname, rc, err.strip()))
            v = parse_output(out, [path])[0].get(path, {})
            ni = Fraction(nltk_inside(ng, s))
            nv = Fraction(nltk_viterbi(ng, s))
            e = Exact(g, s)
            T.check(abs(ni - e.inside()) <= Fraction(1, 10 ** 12) * max(e.inside(), Fraction(1, 10 ** 300)),
                    "ref: NLTK inside of the unreachable grammar %s" % (s,))
            T.close(ni, v.get("inside"), tol, "%s unreachable %s inside (NLTK's)" % (bname, " ".join(s)))
            T.close(nv, v.get("viterbi"), tol, "%s unreachable %s viterbi (NLTK's)" % (bname, " ".join(s)))
    near = []
    for p in ("0.999", "0.99999", "0.9999999"):
        q = str(1 - Decimal(p))
        near.append(("unit %s" % p, Grammar([("S", ("S",), fnum(p), p), ("S", ("a",), fnum(q), q)]), ("a",)))
        near.append(("left %s" % p, Grammar([("S", ("S", "a"), fnum(p), p), ("S", ("a",), fnum(q), q)]),
                     ("a", "a")))
    near.append(("unit pair 0.999", Grammar([("S", ("A",), Fraction(1, 2), "0.5"), ("S", ("a",), Fraction(1, 2), "0.5"),
                                              ("A", ("S",), fnum("0.999"), "0.999"),
                                              ("A", ("b",), fnum("0.001"), "0.001")]), ("a",)))
    for k, (name, g, s) in enumerate(near):
        path = os.path.join(tmp, "near_one_%d.pcfg" % k)
        with open(path, "w") as f:
            f.write(g.text())
        e = Exact(g, s)
        for path_b, tol, bname in bins:
            rc, out, err = run_invanim(path_b, [path], ["--string", " ".join(s)])
            v = parse_output(out, [path])[0].get(path, {})
            for key, ref in (("inside", e.inside()), ("prefix", e.prefix())):
                T.close(ref, v.get(key), Fraction(2, 10 ** 9), "%s near 1: %s %s" % (bname, name, key))
                T.check(v.get(key) is not None and fnum(v.get(key)) <= 1,
                        "%s near 1: %s %s %s above 1" % (bname, name, key, v.get(key)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--invanim", default="build/invanim")
    ap.add_argument("--float", default="build/invanim_float")
    ap.add_argument("--seed", type=int, default=2006)
    ap.add_argument("--families", type=int, default=24)
    ap.add_argument("--selftest", action="store_true", help="only check the references")
    ap.add_argument("--big", action="store_true", help="larger grammars (slower)")
    ap.add_argument("--keep", help="write the grammars and inputs to this directory")
    ap.add_argument("-v", action="store_true")
    a = ap.parse_args()

    bins = []
    if not a.selftest:
        for path, tol, name in ((a.invanim, Fraction(1, 10 ** 4), "fixed"),
                                (a.float, Fraction(1, 10 ** 9), "float")):
            if os.access(path, os.X_OK):
                bins.append((path, tol, name))
            else:
                print("pcfg_ref: note: no %s build at %s" % (name, path))
        if bins:
            r = subprocess.run([bins[0][0], "parse", "--help"], capture_output=True, text=True)
            if "unknown command" in r.stderr:
                print("pcfg_ref: skipped: %s has no parse command yet" % bins[0][0])
                print("pcfg_ref: 0 passed, 0 failed, 1 skipped")
                return 0
        if not bins:
            print("pcfg_ref: skipped: no invanim binary")
            print("pcfg_ref: 0 passed, 0 failed, 1 skipped")
            return 0

    rng = random.Random(a.seed)
    T = Tally(a.v)
    tmp = a.keep or tempfile.mkdtemp(prefix="pcfg_ref.")
    os.makedirs(tmp, exist_ok=True)
    stats = {"nltk_inside": 0, "nltk_viterbi": 0, "search": 0, "strings": 0, "lattices": 0,
             "zero": 0, "search_tight": 0, "lattice_brute": 0, "unit_cycle": 0, "epsilon": 0, "invanim_runs": 0}
    t_start = time.time()
    for fam in range(a.families):
        if fam and fam % 5 == 0:    # a word every few families: the run takes about a minute
            print("pcfg_ref: %d of %d families checked (%d s)" % (fam, a.families, time.time() - t_start),
                  flush=True)
        cache = {}                  # (id(grammar), string) -> Exact, this family's grammars only
        terms, gs = make_family(rng, fam, a.big)
        files = []
        for k, (g, feats) in enumerate(gs):
            path = os.path.join(tmp, "f%02d_g%d.pcfg" % (fam, k))
            with open(path, "w") as f:
                f.write("# family %d grammar %d: %s\n" % (fam, k, " ".join(sorted(feats)) or "plain"))
                f.write(g.text())
            files.append(path)
            stats["unit_cycle"] += g.has_unit_cycle()
            stats["epsilon"] += g.has_epsilon()
        # inputs: strings of each grammar, strings of none, lattices
        strings = []
        for g, _ in gs:
            got = 0
            for _ in range(60):
                try:
                    s = sample(rng, g, 12 if got == 2 else 6)
                except ValueError:
                    continue
                if s not in strings:
                    strings.append(s)
                    got += 1
                if got == 3:
                    break
        for _ in range(30):
            s = tuple(rng.choice(terms) for _ in range(rng.randint(1, 5)))
            if s not in strings and all(Exact(g, s).inside() == 0 for g, _ in gs):
                strings.append(s)
                break
        lattices = []
        for li in range(4):
            if li < 3:
                base = strings[rng.randrange(len(strings))][:4]
            else:
                # a long one (brute force is out of reach: the lattice chart only)
                base = max(strings, key=len)
                for _ in range(300):
                    try:
                        cand = sample(rng, rng.choice(gs)[0], 14)
                    except ValueError:
                        continue
                    if len(cand) > len(base):
                        base = cand
                    if len(base) >= 9:
                        break
            if len(base) < 2:
                base = base + (rng.choice(terms),)
            lat, text = [], []
            for k, sym in enumerate(base):
                cands = [sym] + rng.sample([t for t in terms if t != sym],
                                           min(len(terms) - 1, rng.randint(1, 2)))
                if rng.random() < 0.2:
                    cands.append("zz")           # in no grammar: matches nothing
                if rng.random() < 0.15:
                    cands.append(cands[0])       # repeated: adds up
                if li == 2 and k == len(base) - 1 and fam % 4 == 0:
                    cands = ["zz"]               # nothing matches: all zero from here
                rng.shuffle(cands)
                seg, line = {}, []
                for c in cands:
                    e = rng.choice([0, 0, 0, 1, 3, 20, 45])
                    lt = "%d.%03de-%d" % (rng.randint(1, 9), rng.randint(0, 999), e) if e else \
                        "0.%03d" % rng.randint(50, 999)
                    seg[c] = seg.get(c, 0) + fnum(lt)
                    line.append("%s:%s" % (c, lt))
                lat.append(seg)
                text.append(" ".join(line))
            lattices.append((lat, "\n".join(text) + "\n", li < 3))

        # reference checks of the references
        for g, feats in gs:
            ng = nltk_grammar(g)
            for s in strings:
                e = Exact(g, s)
                cache[(id(g), s)] = e
                inside, vit, pre = e.inside(), e.viterbi(), e.prefix()
                if not g.has_epsilon() and not g.has_unit_cycle():
                    ni = nltk_inside(ng, s)
                    T.check(abs(ni - float(inside)) <= 1e-12 * max(float(inside), 1e-300),
                            "ref: NLTK inside %r %s %s: %r vs %r" % (feats, g.text(), s, ni, float(inside)))
                    stats["nltk_inside"] += 1
                if not g.has_epsilon() and not g.has_unit_cycle():
                    nv = nltk_viterbi(ng, s)
                    T.check(abs(nv - float(vit)) <= 1e-12 * max(float(vit), 1e-300),
                            "ref: NLTK viterbi %s %s: %r vs %r" % (g.text(), s, nv, float(vit)))
                    stats["nltk_viterbi"] += 1
                if len(s) <= 4:
                    lo, rem, plo, prem, bv = search_bounds(g, s)
                    slack = Fraction(1, 2 ** 250)
                    T.check(lo - slack <= inside <= lo + rem + slack,
                            "ref: search inside %s %s: %g..%g vs %g" % (g.text(), s, lo, lo + rem, inside))
                    T.check(plo - slack <= pre <= plo + prem + slack,
                            "ref: search prefix %s %s: %g..%g vs %g" % (g.text(), s, plo, plo + prem, pre))
                    if bv is not None:
                        T.check(bv == vit, "ref: search viterbi %s %s: %s vs %s" % (g.text(), s, bv, vit))
                    stats["search"] += 1
                    tight = Fraction(1, 10 ** 6)
                    stats["search_tight"] += (rem <= tight * max(inside, tight * tight)) + \
                        (prem <= tight * max(pre, tight * tight))
                if len(s) <= 3:
                    tot = inside + sum((Exact(g, s + (t,)).prefix() for t in g.terms), Fraction(0))
                    T.check(abs(tot - pre) <= Fraction(1, 2 ** 250),
                            "ref: prefix sum %s %s: %s vs %s" % (g.text(), s, float(tot), float(pre)))
        if a.selftest:
            continue

        # invanim on every input, all three grammars at once
        inputs = [("string", s, None) for s in strings] + [("lattice", None, l) for l in lattices]
        for li, (kind, s, lat) in enumerate(inputs):
            if kind == "string":
                args = ["--string", " ".join(s)]
                refs = [(Exact(g, s).inside(), Exact(g, s).viterbi(), [None] * (len(s) - 1) +
                         [cache[(id(g), s)].prefix()]) for g, _ in gs]
                stats["strings"] += 1
                desc = "string %r" % " ".join(s)
            else:
                lpath = os.path.join(tmp, "f%02d_l%d.lat" % (fam, li))
                with open(lpath, "w") as f:
                    f.write(lat[1])
                args = ["--lattice", lpath]
                refs = [lattice_chart(g, lat[0]) for g, _ in gs]
                if lat[2]:
                    for (g, _), r in zip(gs, refs):
                        b = lattice_refs(g, lat[0], cache)
                        T.check(r[0] == b[0] and r[1] == b[1] and r[2] == b[2],
                                "ref: lattice chart vs brute force %s %s: %s vs %s"
                                % (g.text(), lpath, [float(x) for x in r[:2]], [float(x) for x in b[:2]]))
                        stats["lattice_brute"] += 1
                stats["lattices"] += 1
                desc = "lattice %s" % lpath
            insides = [r[0] for r in refs]
            stats["zero"] += sum(1 for x in insides if x == 0)
            tot = sum(insides)
            order = sorted(range(3), key=lambda i: -insides[i])
            decided = tot > 0 and insides[order[0]] > insides[order[1]] * (1 + Fraction(1, 10 ** 6))
            for path, tol, bname in bins:
                rc, out, err = run_invanim(path, files, args + ["--tree"])
                stats["invanim_runs"] += 1
                tag = "%s fam %d %s" % (bname, fam, desc)
                if not T.check(rc == 0, "%s: exit %d: %s" % (tag, rc, err.strip()[:200])):
                    continue
                vals, best, post, trees, _ = parse_output(out, files)
                for (g, _), fpath, (ins, vit, pre) in zip(gs, files, refs):
                    v = vals.get(fpath, {})
                    T.close(ins, v.get("inside"), tol, "%s %s inside" % (tag, fpath))
                    T.close(vit, v.get("viterbi"), tol, "%s %s viterbi" % (tag, fpath))
                    T.close(pre[-1], v.get("prefix"), tol, "%s %s prefix" % (tag, fpath))
                    if vit > 0:
                        tr = trees.get(fpath)
                        if T.check(tr is not None, "%s %s: no tree" % (tag, fpath)):
                            try:
                                tp, leaves = tree_prob(g, tr)
                            except Exception as ex:
                                T.check(False, "%s %s: tree %r: %s" % (tag, fpath, tr, ex))
                                continue
                            if kind == "string":
                                like = Fraction(1) if leaves == s else Fraction(0)
                            else:
                                like = Fraction(1)
                                if len(leaves) != len(lat[0]):
                                    like = 0
                                for seg, x in zip(lat[0], leaves):
                                    like *= seg.get(x, 0)
                            T.close(vit, str(Decimal(tp.numerator) / Decimal(tp.denominator) *
                                             Decimal(like.numerator) / Decimal(like.denominator)),
                                    tol, "%s %s tree %s probability" % (tag, fpath, tr))
                if decided:
                    T.check(best == files[order[0]], "%s: best=%s, want %s" % (tag, best, files[order[0]]))
                    T.close(insides[order[0]] / tot, post, tol, "%s posterior" % tag)
                if kind == "lattice":
                    rc, out, err = run_invanim(path, files, args + ["--online"])
                    stats["invanim_runs"] += 1
                    if not T.check(rc == 0, "%s --online: exit %d: %s" % (tag, rc, err.strip()[:200])):
                        continue
                    _, _, _, _, online = parse_output(out, files)
                    T.check(sorted({k for k, _, _, _ in online}) == list(range(1, len(lat[0]) + 1)),
                            "%s --online: k values %s" % (tag, sorted({k for k, _, _, _ in online})))
                    for k, fpath, ptext, posttext in online:
                        if fpath not in files or not 1 <= k <= len(lat[0]):
                            continue
                        gi = files.index(fpath)
                        pk = [r[2][k - 1] for r in refs]
                        T.close(pk[gi], ptext, tol, "%s --online k=%d %s prefix" % (tag, k, fpath))
                        if sum(pk) > 0:
                            T.close(pk[gi] / sum(pk), posttext, tol,
                                    "%s --online k=%d %s posterior" % (tag, k, fpath))
    if not a.selftest:
        fixed_cases(bins, tmp, T)
    print("pcfg_ref: %d families of 3 grammars (%d with a unit cycle, %d with empty rules); "
          "%d strings, %d lattices, %d zero insides; references checked against NLTK "
          "(%d inside, %d viterbi) and derivation search (%d strings; %d of the inside and prefix "
          "brackets within 1e-6 relative), lattice charts against brute force (%d); "
          "%d invanim runs, %d values below 1e-30 checked"
          % (a.families, stats["unit_cycle"], stats["epsilon"], stats["strings"],
             stats["lattices"], stats["zero"], stats["nltk_inside"], stats["nltk_viterbi"],
             stats["search"], stats["search_tight"], stats["lattice_brute"],
             stats["invanim_runs"], T.tiny))
    print("pcfg_ref: %d passed, %d failed" % (T.passed, T.failed))
    return 1 if T.failed else 0


if __name__ == "__main__":
    sys.exit(main())
