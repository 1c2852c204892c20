#!/usr/bin/env python3
"""Recognise routines built from real motion (issue 5, item 6).

Routines are sequences of Bandai Namco clips (dataset-2: ten actions, three
takes each in the "normal" style, three more "active") joined by tests/make_routine (each clip moved and turned to
start where the last one ended, 8 blended frames between them).  For each
fold f the primitives are learned (invanim learn-primitives) from the two
takes other than f of every action; each routine is then built from the
takes f, and `invanim recognize` runs it against one grammar per routine
(NLTK PCFG syntax, each action a run of one or more segments).  Reported:
routine accuracy (best= names the right grammar), how often the
segmentation puts a cut within 10 frames (1/3 s) of a true join, the mean
distance of the nearest cut, per-segment accuracy (segments lying inside
one clip whose most likely symbol is that clip's action), and online (the
posterior over prefix probabilities after each segment) after what share
of the segments the right routine leads for good.  The full run then
builds the routines from the three "active" takes with the primitives
learned from all normal takes (the style itself held out).

usage: bench_routines.py BUILD_DIR [--small]
  --small   one fold, two routines (the `make test` case; a few seconds)
Skips (exit 0, "skipped: no ../shared/data") without the data.  Last line:
"bench_routines: N passed, N failed" (passed = routines recognised; with --small, failing
to recognise either routine fails the test).
"""
import math
import os
import re
import subprocess
import sys
import tempfile
import time

ACTIONS = {
    "walk": "walk", "run": "run", "turnl": "walk-turn-left", "turnr": "walk-turn-right",
    "raiseb": "raise-up-both-hands", "raisel": "raise-up-left-hand",
    "raiser": "raise-up-right-hand", "waveb": "wave-both-hands",
    "wavel": "wave-left-hand", "waver": "wave-right-hand",
}
ROUTINES = {
    "r1": ["walk", "wavel", "raiseb"],
    "r2": ["walk", "waver", "raiseb"],
    "r3": ["run", "turnl", "walk"],
    "r4": ["run", "turnr", "walk"],
    "r5": ["raisel", "waveb", "walk"],
    "r6": ["raiser", "waveb", "walk"],
    "r7": ["walk", "raiseb", "wavel"],
    "r8": ["turnl", "wavel", "run"],
}
TOL = 10  # frames: a cut this close to a true join matches it


def data_dir():
    d = os.environ.get("IA_DATA") or "../shared/data"
    return d if os.path.exists(os.path.join(d, "README.md")) else None


def clip(data, action, take, style="normal"):
    d = "dataset-2" if style == "normal" else "dataset-2-" + style
    return os.path.join(data, "mocap/bandai", d,
                        "dataset-2_%s_%s_%03d.bvh" % (ACTIONS[action], style, take))


def log10p(v):
    """log10 of a printed probability (also past double's range); -inf for 0."""
    if v == "0":
        return -math.inf
    mant, e = v.lower().split("e")
    return math.log10(float(mant)) + int(e)


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.stderr.write("bench_routines: %s: exit %d\n%s" % (" ".join(cmd), p.returncode, p.stderr))
        raise SystemExit(1)
    return p.stdout


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    small = "--small" in sys.argv
    build = args[0] if args else "build"
    inv = os.path.join(build, "invanim")
    mk = os.path.join(build, "make_routine")
    data = data_dir()
    if not data or not os.path.exists(os.path.join(data, "mocap/bandai/dataset-2")):
        print("skipped: no ../shared/data")
        print("bench_routines: 0 passed, 0 failed, 1 skipped")
        return 0
    # (test takes, their style, the takes learned from): the three folds of
    # the normal takes, then (full run) the "active" takes with everything
    # learned from the three normal takes: the style itself held out.
    conds = [(f, "normal", [t for t in (1, 2, 3) if t != f]) for f in ([3] if small else [1, 2, 3])]
    if not small and os.path.exists(os.path.join(data, "mocap/bandai/dataset-2-active")):
        conds += [(f, "active", [1, 2, 3]) for f in (1, 2, 3)]
    routines = ["r1", "r2"] if small else sorted(ROUTINES)
    actions = sorted({a for r in routines for a in ROUTINES[r]})
    tmp = tempfile.mkdtemp(prefix="ia_routines.")
    right = total = 0
    t_learn = t_rec = 0.0
    rec_frames = 0
    stats = {}
    for f, style, learn_takes in conds:
        st = stats.setdefault(style, {"right": 0, "total": 0, "joins": 0, "hit": 0, "off": [],
                                      "seg_right": 0, "seg_total": 0, "lead": [], "online_end": 0})
        prim = os.path.join(tmp, "learn%s.prim" % "".join(map(str, learn_takes)))
        ex = ["%s:%s" % (clip(data, a, t), a) for a in actions for t in learn_takes]
        t0 = time.time()
        out = run([inv, "learn-primitives", "-o", prim] + ex)
        t_learn += time.time() - t0
        per_clip = {}
        for line in out.splitlines():
            m = re.match(r"(\S+) clips=\d+ segments=\d+ per-clip=([0-9.]+)", line)
            if m:
                per_clip[m.group(1)] = float(m.group(2))
        grammars = []
        for r in routines:
            g = os.path.join(tmp, "%s.pcfg" % r)
            with open(g, "w") as fh:
                fh.write("# routine %s: %s\n" % (r, " ".join(ROUTINES[r])))
                fh.write("S -> %s [1.0]\n" % " ".join(a.upper() for a in ROUTINES[r]))
                for a in dict.fromkeys(ROUTINES[r]):
                    # A run of segments: geometric with the learned mean length.
                    p = max(0.05, min(0.95, 1.0 - 1.0 / max(1.0, per_clip.get(a, 2.0))))
                    # left-recursive: the chart stays linear in the segments
                    fh.write("%s -> %s '%s' [%.6f] | '%s' [%.6f]\n" % (a.upper(), a.upper(), a, p, a, 1 - p))
            grammars.append(g)
        for r in routines:
            bvh = os.path.join(tmp, "%s_%s%d.bvh" % (r, style, f))
            mko = run([mk, "-o", bvh] + [clip(data, a, f, style) for a in ROUTINES[r]])
            truth = [int(x.split()[1]) for x in mko.splitlines() if x.startswith("join")]
            nframes = int([x for x in mko.splitlines() if x.startswith("frames")][0].split()[1])
            bounds = [0] + truth + [nframes]
            # Segmentation and per-segment labels.
            lat = run([inv, "segment", bvh, "--primitives", prim])
            segs, cands = [], []
            for line in lat.splitlines():
                m = re.match(r"# segment \d+ frames (\d+)-(\d+)", line)
                if m:
                    segs.append((int(m.group(1)), int(m.group(2)) + 1))
                elif line and not line.startswith("#"):
                    best, bv = None, -1e300
                    for pair in line.split():
                        s, v = pair.rsplit(":", 1)
                        mant, e = v.split("e")
                        lv = math.log10(float(mant)) + int(e)
                        if lv > bv:
                            best, bv = s, lv
                    cands.append(best)
            cuts = [a for a, _ in segs[1:]]
            for j in truth:
                st["joins"] += 1
                d = min(abs(c - j) for c in cuts) if cuts else 10 ** 9
                st["off"].append(d)
                st["hit"] += d <= TOL
            for (a, b), best in zip(segs, cands):
                for k in range(len(bounds) - 1):
                    if a >= bounds[k] and b <= bounds[k + 1]:
                        st["seg_total"] += 1
                        st["seg_right"] += best == ROUTINES[r][k]
            t0 = time.time()
            out = run([inv, "recognize", bvh, "--primitives", prim, "--online"] + grammars)
            t_rec += time.time() - t0
            rec_frames += nframes
            # Online: the first segment after which the right grammar leads
            # (prefix posterior) to the end.
            post = {}
            for line in out.splitlines():
                m = re.match(r"k=(\d+) (\S+) prefix=\S+ posterior=(\S+)", line)
                if m:
                    post.setdefault(int(m.group(1)), {})[os.path.basename(m.group(2))[:-5]] = log10p(m.group(3))
            lead = None
            for k in sorted(post, reverse=True):
                if max(post[k], key=post[k].get) != r:
                    break
                lead = k
            if lead is not None:
                st["lead"].append(lead / len(segs))
                st["online_end"] += 1
            m = re.search(r"^best=(\S+) posterior=(\S+)", out, re.M)
            got = os.path.basename(m.group(1))[:-5] if m else "?"
            ok = got == r
            st["right"] += ok
            st["total"] += 1
            right += ok
            total += 1
            print("%s take %d %s (%s): %d frames, %d segments, best=%s posterior=%s %s%s" % (
                style, f, r, " ".join(ROUTINES[r]), nframes, len(segs), got,
                m.group(2) if m else "?", "ok" if ok else "WRONG",
                "; online it leads from segment %d" % lead if lead else "; online it does not lead at the end"))
    for style, st in stats.items():
        held = "takes held out" if style == "normal" else "style held out (learned from normal takes)"
        print("%s takes, %s:" % (style, held))
        print("  routines recognised: %d of %d (%.1f%%)" % (st["right"], st["total"], 100.0 * st["right"] / st["total"]))
        print("  online: the right routine leads at the end in %d of %d; it leads for good after %.0f%% of "
              "the segments on average (median %.0f%%)" % (
                  st["online_end"], st["total"], 100.0 * sum(st["lead"]) / max(1, len(st["lead"])),
                  100.0 * sorted(st["lead"])[len(st["lead"]) // 2] if st["lead"] else 0))
        print("  joins with a cut within %d frames: %d of %d (%.1f%%); nearest cut %.1f frames on average"
              % (TOL, st["hit"], st["joins"], 100.0 * st["hit"] / st["joins"], sum(st["off"]) / len(st["off"])))
        print("  segments inside one clip labelled with its action: %d of %d (%.1f%%)"
              % (st["seg_right"], st["seg_total"], 100.0 * st["seg_right"] / max(1, st["seg_total"])))
    print("time: learn-primitives %.2f s per model; recognize %.1f ms per routine (%.0f frames/s, "
          "the whole command: BVH reading, features, cuts, likelihoods, %d parses)"
          % (t_learn / len(conds), 1000 * t_rec / total, rec_frames / max(t_rec, 1e-9), len(routines)))
    print("bench_routines: %d passed, %d failed" % (right, total - right))
    return 0 if right == total or not small else 1


if __name__ == "__main__":
    sys.exit(main())
