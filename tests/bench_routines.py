#!/usr/bin/env python3
"""Recognise routines built from real motion (issue 5, item 6).

Routines are sequences of Bandai Namco clips (dataset-2: ten actions, three
takes each) joined by tests/make_routine (each clip moved and turned to
start where the last one ended, 8 blended frames between them).  For each
fold f the primitives are learned (invanim learn-primitives) from the two
takes other than f of every action; each routine is then built from the
takes f, and `invanim recognize` runs it against one grammar per routine
(NLTK PCFG syntax, each action a run of one or more segments).  Reported:
routine accuracy (best= names the right grammar), how often the
segmentation puts a cut within 10 frames (1/3 s) of a true join, the mean
distance of the nearest cut, and per-segment accuracy (segments lying
inside one clip whose most likely symbol is that clip's action).

usage: bench_routines.py BUILD_DIR [--small]
  --small   one fold, two routines (the `make test` case; a few seconds)
Skips (exit 0, "skipped: no ../shared/data") without the data.  Last line:
"N passed, N failed" (passed = routines recognised; with --small, failing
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


def clip(data, action, take):
    return os.path.join(data, "mocap/bandai/dataset-2",
                        "dataset-2_%s_normal_%03d.bvh" % (ACTIONS[action], take))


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
        print("0 passed, 0 failed, 1 skipped")
        return 0
    folds = [3] if small else [1, 2, 3]
    routines = ["r1", "r2"] if small else sorted(ROUTINES)
    actions = sorted({a for r in routines for a in ROUTINES[r]})
    tmp = tempfile.mkdtemp(prefix="ia_routines.")
    right = total = 0
    joins = joins_hit = 0
    offsets = []
    seg_right = seg_total = 0
    t_learn = t_rec = 0.0
    rec_frames = 0
    for f in folds:
        prim = os.path.join(tmp, "fold%d.prim" % f)
        ex = ["%s:%s" % (clip(data, a, t), a) for a in actions for t in (1, 2, 3) if t != f]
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
                    fh.write("%s -> '%s' %s [%.6f] | '%s' [%.6f]\n" % (a.upper(), a, a.upper(), p, a, 1 - p))
            grammars.append(g)
        for r in routines:
            bvh = os.path.join(tmp, "%s_take%d.bvh" % (r, f))
            mko = run([mk, "-o", bvh] + [clip(data, a, f) for a in ROUTINES[r]])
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
                joins += 1
                d = min(abs(c - j) for c in cuts) if cuts else 10 ** 9
                offsets.append(d)
                joins_hit += d <= TOL
            for (a, b), best in zip(segs, cands):
                for k in range(len(bounds) - 1):
                    if a >= bounds[k] and b <= bounds[k + 1]:
                        seg_total += 1
                        seg_right += best == ROUTINES[r][k]
            t0 = time.time()
            out = run([inv, "recognize", bvh, "--primitives", prim] + grammars)
            t_rec += time.time() - t0
            rec_frames += nframes
            m = re.search(r"^best=(\S+) posterior=(\S+)", out, re.M)
            got = os.path.basename(m.group(1))[:-5] if m else "?"
            ok = got == r
            right += ok
            total += 1
            print("fold %d %s (%s): %d frames, %d segments, best=%s posterior=%s %s" % (
                f, r, " ".join(ROUTINES[r]), nframes, len(segs), got, m.group(2) if m else "?",
                "ok" if ok else "WRONG"))
    print("routines recognised: %d of %d (%.1f%%)" % (right, total, 100.0 * right / total))
    print("joins with a cut within %d frames: %d of %d (%.1f%%); nearest cut %.1f frames on average"
          % (TOL, joins_hit, joins, 100.0 * joins_hit / joins, sum(offsets) / len(offsets)))
    print("segments inside one clip labelled with its action: %d of %d (%.1f%%)"
          % (seg_right, seg_total, 100.0 * seg_right / max(1, seg_total)))
    print("time: learn-primitives %.2f s per fold; recognize %.1f ms per routine (%.0f frames/s)"
          % (t_learn / len(folds), 1000 * t_rec / total, rec_frames / max(t_rec, 1e-9)))
    print("%d passed, %d failed" % (right, total - right))
    return 0 if right == total or not small else 1


if __name__ == "__main__":
    sys.exit(main())
