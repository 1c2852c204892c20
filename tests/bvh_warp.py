#!/usr/bin/python3
"""tests/bvh_warp.py IN.bvh OUT.bvh [--amp A] [--speed S]: a BVH's motion
warped, for learning from synthesised variations of a take.

--amp A    every rotation channel (unwrapped over the clip first) and the
           root's position scaled about the clip's mean by A (1: as is)
--speed S  played S times as fast: resampled at S frames a frame, linear
           between the unwrapped frames (the frame time kept)
The hierarchy is copied as it is.  Exit 1 on a file it cannot read."""
import sys


def fail(msg):
    sys.stderr.write("bvh_warp: %s\n" % msg)
    sys.exit(1)


def main(argv):
    if len(argv) < 3:
        fail("usage: bvh_warp.py IN.bvh OUT.bvh [--amp A] [--speed S]")
    src, dst = argv[1], argv[2]
    amp, speed = 1.0, 1.0
    i = 3
    while i < len(argv):
        if argv[i] in ("--amp", "--speed") and i + 1 < len(argv):
            v = float(argv[i + 1])
            if v <= 0:
                fail("%s must be > 0" % argv[i])
            if argv[i] == "--amp":
                amp = v
            else:
                speed = v
            i += 2
        else:
            fail("unknown argument %s" % argv[i])
    try:
        lines = open(src).read().split("\n")
    except OSError as e:
        fail("%s: %s" % (src, e))
    kinds = []  # per channel: 'rot', 'rootpos' or 'pos'
    k = 0
    first = True
    while k < len(lines) and lines[k].strip() != "MOTION":
        t = lines[k].split()
        if t and t[0] == "CHANNELS":
            for c in t[2:]:
                if c.endswith("rotation"):
                    kinds.append("rot")
                else:
                    kinds.append("rootpos" if first else "pos")
            first = False
        k += 1
    if k + 2 >= len(lines):
        fail("%s: no MOTION section" % src)
    head = lines[:k + 1]
    ftime = lines[k + 2]
    rows = []
    for ln, s in enumerate(lines[k + 3:], k + 4):
        if s.strip():
            v = [float(x) for x in s.split()]
            if len(v) != len(kinds):
                fail("%s:%d: %d values, the hierarchy has %d channels" % (src, ln, len(v), len(kinds)))
            rows.append(v)
    if not rows:
        fail("%s: no frames" % src)
    n, m = len(rows), len(kinds)
    for j in range(m):  # unwrap rotations
        if kinds[j] != "rot":
            continue
        for f in range(1, n):
            d = rows[f][j] - rows[f - 1][j]
            while d > 180.0:
                rows[f][j] -= 360.0
                d -= 360.0
            while d < -180.0:
                rows[f][j] += 360.0
                d += 360.0
    for j in range(m):
        if kinds[j] == "pos":
            continue
        mean = sum(r[j] for r in rows) / n
        for r in rows:
            r[j] = mean + amp * (r[j] - mean)
    out = []
    nf = max(2, int((n - 1) / speed) + 1)
    for f in range(nf):
        x = min(f * speed, n - 1.0)
        a = int(x)
        b = min(a + 1, n - 1)
        w = x - a
        out.append([rows[a][j] * (1 - w) + rows[b][j] * w for j in range(m)])
    with open(dst, "w") as o:
        o.write("\n".join(head) + "\n")
        o.write("Frames: %d\n%s\n" % (len(out), ftime))
        for r in out:
            o.write(" ".join("%.6f" % v for v in r) + "\n")


main(sys.argv)
