#!/usr/bin/python3
"""tests/tea_grammars.py - tea-ceremony-like interpretation grammars and a
noisy lattice from one of them (deterministic: everything from --seed).

Usage: python3 tests/tea_grammars.py OUTDIR [--temae 30] [--procedures 20]
           [--segments 200] [--candidates 3] [--seed 2006] [--epsilon-free]
           [--strings N] [--vary-from SLOT]

The paper's scale: about 30 kinds of temae, each about 200 primitive
actions.  A temae is a sequence of procedures (S -> P.. P.. ... [1.0]); a
procedure is about 10 primitives from an alphabet of 18, some optional
(O_x -> 'x' [0.8] | [0.2]) and some repeated (R_x -> 'x' R_x [0.3] |
'x' [0.7]).  The temae share one skeleton of procedure slots and differ in
some of them: a slot is either the common procedure or one of its
variants (one to three primitives substituted, dropped, inserted, or made
optional), so most temae have most procedures in common and any two differ
in a few places, as real temae do.  With --vary-from SLOT only the slots
from SLOT on have variants: every temae shares the opening, so every
grammar stays alive that long (the costly case for a recogniser).

With --epsilon-free each procedure's optional primitives are expanded into
alternatives with the products of their probabilities (the same language
and the same distribution; what NLTK's parsers can take).

Writes OUTDIR/temaeNN.pcfg, OUTDIR/lattice.lat (--segments segments of a
sentence of the true temae, resampled until it has exactly that many
primitives; --candidates per segment: the true primitive among confusable
ones, shuffled, likelihoods noisy so the true one is often but not always
the most likely), OUTDIR/truth.txt ("temae NN" and the true sequence), and
with --strings N, OUTDIR/strings.txt: N sentences of the true temae, one a
line (for the NLTK timing).
"""
import argparse
import itertools
import os
import random

PRIMS = ["bow", "enter", "place", "fold", "purify", "wipe", "lid", "pour", "whisk",
         "rinse", "discard", "scoop", "tap", "present", "turn", "drink", "cold", "exit"]
# what a recogniser confuses with what (similar motions)
CONFUSE = {
    "bow": ["enter", "exit", "present"], "enter": ["bow", "exit", "place"],
    "place": ["present", "turn", "lid"], "fold": ["purify", "wipe", "turn"],
    "purify": ["fold", "wipe", "tap"], "wipe": ["purify", "rinse", "fold"],
    "lid": ["place", "pour", "cold"], "pour": ["cold", "discard", "lid"],
    "whisk": ["rinse", "scoop", "tap"], "rinse": ["whisk", "discard", "wipe"],
    "discard": ["pour", "rinse", "cold"], "scoop": ["tap", "whisk", "pour"],
    "tap": ["scoop", "purify", "whisk"], "present": ["place", "turn", "bow"],
    "turn": ["present", "drink", "place"], "drink": ["turn", "bow", "present"],
    "cold": ["pour", "discard", "lid"], "exit": ["bow", "enter", "place"],
}
P_OPT = ("0.8", "0.2")      # optional primitive present / absent
P_REP = ("0.3", "0.7")      # repeated primitive: one more / stop


def random_procedure(rng, length):
    """A list of (primitive, kind), kind '' / 'opt' / 'rep'; at most two
    optional and one repeated element (bounds the compiled variants)."""
    out = []
    nopt = nrep = 0
    prev = None
    for _ in range(length):
        p = rng.choice([x for x in PRIMS if x != prev])
        r = rng.random()
        kind = ""
        if r < 0.12 and nopt < 2:
            kind, nopt = "opt", nopt + 1
        elif r < 0.18 and nrep < 1:
            kind, nrep = "rep", nrep + 1
        out.append((p, kind))
        prev = p
    return out


def variant_of(rng, proc):
    """One to three edits of a procedure: a primitive replaced by a similar
    one, dropped, inserted, or made optional."""
    v = list(proc)
    for _ in range(rng.randint(1, 3)):
        op = rng.choice(["sub", "sub", "drop", "ins", "opt"])
        i = rng.randrange(len(v))
        nopt = sum(1 for _, k in v if k == "opt")
        if op == "sub":     # a similar motion in its place (what a recogniser confuses)
            v[i] = (rng.choice(CONFUSE[v[i][0]]), v[i][1])
        elif op == "drop" and len(v) > 6:
            del v[i]
        elif op == "ins" and len(v) < 13:
            v.insert(i, (rng.choice(PRIMS), ""))
        elif op == "opt" and nopt < 2 and v[i][1] == "":
            v[i] = (v[i][0], "opt")
    return v


def build(rng, ntemae, nslots, vary_from):
    """The procedure library and each temae's slot choices."""
    common = [random_procedure(rng, rng.randint(8, 12)) for _ in range(nslots)]
    # a third of the slots (from vary_from on) have variants (1-3 each)
    free = list(range(min(vary_from, nslots - 1), nslots))
    variants = {s: [variant_of(rng, common[s]) for _ in range(rng.randint(1, 3))]
                for s in rng.sample(free, min(len(free), max(1, nslots // 3 + 1)))}
    temae, seen = [], set()
    for _ in range(100000):
        if len(temae) == ntemae:
            break
        choice = []
        for s in range(nslots):
            if s in variants and rng.random() < 0.35:
                choice.append(1 + rng.randrange(len(variants[s])))
            else:
                choice.append(0)
        key = tuple(choice)
        if key not in seen:
            seen.add(key)
            temae.append(key)
    if len(temae) < ntemae:
        raise SystemExit("tea_grammars: too few distinct temae for %d slots" % nslots)
    procs = {}
    for s in range(nslots):
        procs[(s, 0)] = common[s]
        for k, v in enumerate(variants.get(s, [])):
            procs[(s, k + 1)] = v
    return procs, temae


def proc_name(s, k):
    return "P%02d%s" % (s, "" if k == 0 else "v%d" % k)


def grammar_text(procs, choice, title, epsilon_free):
    lines = ["# %s" % title]
    used = [(s, k) for s, k in enumerate(choice)]
    lines.append("S -> %s [1.0]" % " ".join(proc_name(s, k) for s, k in used))
    opts, reps = set(), set()
    for s, k in used:
        body = procs[(s, k)]
        if not epsilon_free:
            syms = []
            for p, kind in body:
                if kind == "opt":
                    syms.append("O_" + p)
                    opts.add(p)
                elif kind == "rep":
                    syms.append("R_" + p)
                    reps.add(p)
                else:
                    syms.append("'%s'" % p)
            lines.append("%s -> %s [1.0]" % (proc_name(s, k), " ".join(syms)))
            continue
        # every way the optional elements can be absent, with its probability
        opt_at = [i for i, (_, kind) in enumerate(body) if kind == "opt"]
        alts = []
        for present in itertools.product([True, False], repeat=len(opt_at)):
            prob = 1.0
            syms = []
            on = dict(zip(opt_at, present))
            for i, (p, kind) in enumerate(body):
                if kind == "opt":
                    prob *= float(P_OPT[0] if on[i] else P_OPT[1])
                    if on[i]:
                        syms.append("'%s'" % p)
                elif kind == "rep":
                    syms.append("R_" + p)
                    reps.add(p)
                else:
                    syms.append("'%s'" % p)
            alts.append("%s [%s]" % (" ".join(syms), ("%.6f" % prob).rstrip("0").rstrip(".")))
        lines.append("%s -> %s" % (proc_name(s, k), " | ".join(alts)))
    for p in sorted(opts):
        lines.append("O_%s -> '%s' [%s] | [%s]" % (p, p, P_OPT[0], P_OPT[1]))
    for p in sorted(reps):
        lines.append("R_%s -> '%s' R_%s [%s] | '%s' [%s]" % (p, p, p, P_REP[0], p, P_REP[1]))
    return "\n".join(lines) + "\n"


def sample_sentence(rng, procs, choice):
    out = []
    for s, k in enumerate(choice):
        for p, kind in procs[(s, k)]:
            if kind == "opt":
                if rng.random() < float(P_OPT[0]):
                    out.append(p)
            elif kind == "rep":
                out.append(p)
                while rng.random() < float(P_REP[0]):
                    out.append(p)
            else:
                out.append(p)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("outdir")
    ap.add_argument("--temae", type=int, default=30)
    ap.add_argument("--procedures", type=int, default=20)
    ap.add_argument("--segments", type=int, default=200)
    ap.add_argument("--candidates", type=int, default=3)
    ap.add_argument("--seed", type=int, default=2006)
    ap.add_argument("--epsilon-free", action="store_true")
    ap.add_argument("--strings", type=int, default=0)
    ap.add_argument("--vary-from", type=int, default=0,
                    help="only slots from this one on have variants (temae share their opening)")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    procs, temae = build(rng, a.temae, a.procedures, a.vary_from)
    os.makedirs(a.outdir, exist_ok=True)
    for t, choice in enumerate(temae):
        with open(os.path.join(a.outdir, "temae%02d.pcfg" % t), "w") as f:
            f.write(grammar_text(procs, choice, "temae %02d: slots %s" % (
                t, " ".join(proc_name(s, k) for s, k in enumerate(choice))), a.epsilon_free))
    truth = rng.randrange(len(temae))
    seq = None
    for _ in range(100000):
        seq = sample_sentence(rng, procs, temae[truth])
        if a.segments <= 0 or len(seq) == a.segments:
            break
    else:
        raise SystemExit("tea_grammars: no sentence of %d primitives" % a.segments)
    with open(os.path.join(a.outdir, "lattice.lat"), "w") as f:
        for p in seq:
            others = [x for x in CONFUSE[p] if x != p]
            rng.shuffle(others)
            cands = [(p, rng.uniform(0.3, 0.95))] + \
                [(x, rng.uniform(0.02, 0.6)) for x in others[:a.candidates - 1]]
            rng.shuffle(cands)
            f.write(" ".join("%s:%.4f" % c for c in cands) + "\n")
    with open(os.path.join(a.outdir, "truth.txt"), "w") as f:
        f.write("temae %02d\n%s\n" % (truth, " ".join(seq)))
    if a.strings:
        with open(os.path.join(a.outdir, "strings.txt"), "w") as f:
            for _ in range(a.strings):
                f.write(" ".join(sample_sentence(rng, procs, temae[truth])) + "\n")


if __name__ == "__main__":
    main()
