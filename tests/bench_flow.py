#!/usr/bin/env python3
"""tests/bench_flow.py - invanim's sparse Lucas-Kanade against OpenCV's on
the 8 Middlebury optical-flow training pairs (frame10 -> frame11, dense
ground truth flow10.flo).

Usage: python3 tests/bench_flow.py BUILD_DIR DATA_DIR [--repeat N] [--runs R]
       (normally through `make bench`, i.e. `sh tests/bench.sh BUILD PYTHON`)

Points: a 10-pixel grid at pixel centres x, y = 5, 15, 25, ... (0-based,
inside the image), restricted to points whose ground truth is known
(|u|, |v| <= 1e9 and finite).  The points are integer pixel coordinates, so
the truth at a point is the .flo value of that very pixel; truth endpoint =
(x + u, y + v).

Both trackers get the same images, points and parameters: 21x21 window,
maxLevel 3 (4 pyramid levels), 30 iterations, eps 0.01, OpenCV's default
minEigThreshold 1e-4.
  OpenCV : cv2.calcOpticalFlowPyrLK(prev, next, pts, None, ...) with
           cv2.setNumThreads(1); each call builds both pyramids itself.
           Time = median over R timed runs of (wall time of N calls) / N.
  invanim: BUILD/invanim flow frame10.pgm frame11.pgm --points PTS --repeat N
           (stdout: "x y status err" per input point; stderr:
           "us_per_frame=<float>" = mean time of building both pyramids and
           tracking all points, I/O excluded).  Time = median over R runs of
           the reported figure.  PTS is a text file, one "x y" per line.

Tracked: status 1 AND the result inside the image [-0.5, w-0.5) x [-0.5, h-0.5) (pixel centres at integers), for
both tools.  invanim's contract reports a point that left the image as lost;
OpenCV keeps tracking up to half a window off the image (status 1 there),
and on Grove3, Urban2/3 and Venus dozens of grid points really do leave the
image, so without this the lost fractions would not be like for like.
OpenCV's own status-0 fraction is printed too ('lost cv raw').

Per pair: median endpoint error (EPE) over each tool's own tracked points
and over the points both tracked, lost fraction (status 0), time per frame
and the ratios (EPE invanim/OpenCV; speedup = time OpenCV / time invanim).
Targets: median EPE (own tracked points) no worse than OpenCV's on every
pair, lost fraction no higher on every pair, overall speedup (sum of
OpenCV times / sum of invanim times) >= 1.5.  The script is a report: it
exits 0 even when a target fails (but says FAIL), and non-zero only when it
cannot run at all.  Output is markdown.
"""
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

try:
    import cv2
except ImportError:  # bench.sh checks first; this is the fallback
    print("bench_flow: skipped: cv2 cannot be imported")
    sys.exit(0)

PAIRS = ["Dimetrodon", "Grove2", "Grove3", "Hydrangea", "RubberWhale", "Urban2",
         "Urban3", "Venus"]
GRID_STEP = 10
GRID_OFF = 5
WIN = 21
MAX_LEVEL = 3
ITERS = 30
EPS = 0.01
UNKNOWN = 1e9
SPEED_TARGET = 1.5


def read_flo(path):
    """Middlebury .flo: 'PIEH' (float32 202021.25), int32 w, int32 h, then
    w*h*(u, v) float32, little-endian, row-major.  Returns (h, w, 2) and a
    mask of known flow."""
    with open(path, "rb") as f:
        raw = f.read()
    if len(raw) < 12:
        raise ValueError("%s: truncated header" % path)
    tag = np.frombuffer(raw, "<f4", 1, 0)[0]
    if raw[:4] != b"PIEH" or tag != np.float32(202021.25):
        raise ValueError("%s: bad magic" % path)
    w, h = (int(v) for v in np.frombuffer(raw, "<i4", 2, 4))
    if w <= 0 or h <= 0 or w > 100000 or h > 100000:
        raise ValueError("%s: bad size %dx%d" % (path, w, h))
    n = w * h * 2
    if len(raw) < 12 + 4 * n:
        raise ValueError("%s: truncated data" % path)
    flow = np.frombuffer(raw, "<f4", n, 12).reshape(h, w, 2).astype(np.float64)
    known = np.isfinite(flow).all(axis=2) & (np.abs(flow) <= UNKNOWN).all(axis=2)
    return flow, known


def read_pgm(path):
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise ValueError("%s: cannot read" % path)
    return img


def grid_points(w, h, known):
    xs = np.arange(GRID_OFF, w, GRID_STEP)
    ys = np.arange(GRID_OFF, h, GRID_STEP)
    pts = [(x, y) for y in ys for x in xs if known[y, x]]
    return np.array(pts, dtype=np.float32).reshape(-1, 1, 2)


def epe(tracked, pts, flow):
    p = pts.reshape(-1, 2).astype(np.float64)
    xi = p[:, 0].astype(int)
    yi = p[:, 1].astype(int)
    truth = p + flow[yi, xi]
    return np.hypot(tracked[:, 0] - truth[:, 0], tracked[:, 1] - truth[:, 1])


def run_opencv(prev, nxt, pts, repeat, runs):
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, ITERS, EPS)
    args = dict(winSize=(WIN, WIN), maxLevel=MAX_LEVEL, criteria=crit)
    out, st, _ = cv2.calcOpticalFlowPyrLK(prev, nxt, pts, None, **args)  # warm-up + result
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        for _ in range(repeat):
            cv2.calcOpticalFlowPyrLK(prev, nxt, pts, None, **args)
        times.append((time.perf_counter() - t0) / repeat * 1e6)
    return out.reshape(-1, 2).astype(np.float64), st.reshape(-1).astype(bool), \
        float(np.median(times))


def run_invanim(cli, f0, f1, pts, repeat, runs):
    n = pts.shape[0]
    fd, ptsfile = tempfile.mkstemp(prefix="ia_bench_", suffix=".txt")
    try:
        with os.fdopen(fd, "w") as f:
            for x, y in pts.reshape(-1, 2):
                f.write("%.6f %.6f\n" % (x, y))
        cmd = [cli, "flow", f0, f1, "--points", ptsfile, "--repeat", str(repeat),
               "--win", str(WIN), "--levels", str(MAX_LEVEL), "--iters", str(ITERS),
               "--eps", str(EPS)]
        times, res = [], None
        for _ in range(runs):
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               universal_newlines=True)
            if p.returncode != 0:
                raise RuntimeError("%s exited %d: %s" % (" ".join(cmd), p.returncode,
                                                         p.stderr.strip()[-400:]))
            us = None
            for line in p.stderr.splitlines():
                if line.startswith("us_per_frame="):
                    us = float(line.split("=", 1)[1])
            if us is None:
                raise RuntimeError("no us_per_frame= on stderr of %s" % " ".join(cmd))
            times.append(us)
            rows = [l.split() for l in p.stdout.splitlines() if l.strip()]
            if len(rows) != n:
                raise RuntimeError("%d output lines for %d points" % (len(rows), n))
            res = np.array([[float(r[0]), float(r[1]), float(r[2])] for r in rows])
        return res[:, :2], res[:, 2] == 1, float(np.median(times))
    finally:
        os.unlink(ptsfile)


def in_image(q, w, h):
    return (q[:, 0] >= -0.5) & (q[:, 0] < w - 0.5) & (q[:, 1] >= -0.5) & (q[:, 1] < h - 0.5)


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def lost_str(st):
    k = int((~st).sum())
    return "%.4f (%d)" % (k / float(len(st)), k)


def med(a):
    return float(np.median(a)) if len(a) else float("nan")


def main(argv):
    args = [a for a in argv[1:]]
    repeat, runs = 10, 3
    pos = []
    i = 0
    while i < len(args):
        if args[i] == "--repeat":
            repeat = int(args[i + 1]); i += 2
        elif args[i] == "--runs":
            runs = int(args[i + 1]); i += 2
        else:
            pos.append(args[i]); i += 1
    if len(pos) != 2:
        print(__doc__)
        return 2
    build, data = pos
    mb = os.path.join(data, "middlebury") if os.path.isdir(os.path.join(data, "middlebury")) \
        else data
    cli = os.path.join(build, "invanim")
    have_cli = os.access(cli, os.X_OK)
    cv2.setNumThreads(1)

    print("### Sparse Lucas-Kanade: invanim vs OpenCV on Middlebury\n")
    print("- machine: %s, %s" % (platform.machine(), cpu_model()))
    print("- OpenCV %s (cv2.setNumThreads(1)), numpy %s, Python %s" %
          (cv2.__version__, np.__version__, platform.python_version()))
    print("- invanim: %s" % (cli if have_cli else "%s missing: OpenCV half only" % cli))
    print("- points: 10-px grid x, y = 5, 15, 25, ... with known ground truth; "
          "win %d, maxLevel %d, %d iters, eps %g; time = median of %d runs x %d repeats, "
          "both pyramids built each frame" % (WIN, MAX_LEVEL, ITERS, EPS, runs, repeat))
    print("- tracked = status 1 and the result inside the image [-0.5, w-0.5) x [-0.5, h-0.5) (pixel centres at integers) "
          "(invanim's contract; OpenCV keeps points up to half a window off the image, "
          "'lost cv raw' is its own status 0 fraction)")
    print("- EPE = endpoint error (px), median over the tool's tracked points; "
          "'both' = over points both tracked; lost = fraction (count)\n")
    print("| pair | size | points | EPE cv | EPE ia | EPE both cv | EPE both ia | "
          "lost cv | lost ia | lost cv raw | us cv | us ia | EPE ia/cv | speedup |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")

    tot_cv = tot_ia = 0.0
    epe_ok = lost_ok = True
    failures = []
    ran_ia = have_cli
    for name in PAIRS:
        d = os.path.join(mb, name)
        f0, f1 = os.path.join(d, "frame10.pgm"), os.path.join(d, "frame11.pgm")
        prev, nxt = read_pgm(f0), read_pgm(f1)
        flow, known = read_flo(os.path.join(d, "flow10.flo"))
        h, w = prev.shape
        if flow.shape[:2] != (h, w):
            raise ValueError("%s: flow %s vs image %dx%d" % (name, flow.shape, w, h))
        pts = grid_points(w, h, known)
        n = pts.shape[0]
        # The timed runs alternate between the tools, so that load on the
        # machine during the benchmark falls on both alike.
        cv_times, ia_times = [], []
        for _ in range(runs):
            cv_pts, cv_st_raw, t = run_opencv(prev, nxt, pts, repeat, 1)
            cv_times.append(t)
            if ran_ia:
                try:
                    ia_pts, ia_st_raw, t = run_invanim(cli, f0, f1, pts, repeat, 1)
                    ia_times.append(t)
                except (RuntimeError, OSError, ValueError) as e:
                    print("\ninvanim failed on %s: %s\n" % (name, e))
                    ran_ia = False
        cv_us = float(np.median(cv_times))
        cv_st = cv_st_raw & in_image(cv_pts, w, h)
        cv_e = epe(cv_pts, pts, flow)
        cv_med, cv_lost = med(cv_e[cv_st]), 1.0 - cv_st.mean()
        tot_cv += cv_us
        row = [name, "%dx%d" % (w, h), str(n), "%.4f" % cv_med]
        if ran_ia:
            ia_us = float(np.median(ia_times))
            ia_st = ia_st_raw & in_image(ia_pts, w, h)
            ia_off = int((ia_st_raw & ~ia_st).sum())
            if ia_off:
                failures.append("%s: invanim reported %d points tracked outside the image "
                                "(its contract says lost)" % (name, ia_off))
            ia_e = epe(ia_pts, pts, flow)
            ia_med, ia_lost = med(ia_e[ia_st]), 1.0 - ia_st.mean()
            both = cv_st & ia_st
            tot_ia += ia_us
            row += ["%.4f" % ia_med, "%.4f" % med(cv_e[both]), "%.4f" % med(ia_e[both]),
                    lost_str(cv_st), lost_str(ia_st), lost_str(cv_st_raw),
                    "%.0f" % cv_us, "%.0f" % ia_us,
                    "%.3f" % (ia_med / cv_med), "%.2f" % (cv_us / ia_us)]
            if not ia_med <= cv_med:
                epe_ok = False
                failures.append("%s: EPE %.5f > OpenCV %.5f" % (name, ia_med, cv_med))
            if not ia_lost <= cv_lost:
                lost_ok = False
                failures.append("%s: lost %d points > OpenCV %d" %
                                (name, int((~ia_st).sum()), int((~cv_st).sum())))
        else:
            row += ["-", "%.4f" % cv_med, "-", lost_str(cv_st), "-", lost_str(cv_st_raw),
                    "%.0f" % cv_us, "-", "-", "-"]
        print("| " + " | ".join(row) + " |")
        sys.stdout.flush()
    if ran_ia:
        speed = tot_cv / tot_ia
        print("| **overall** | | | | | | | | | | %.0f | %.0f | | **%.2f** |" %
              (tot_cv, tot_ia, speed))
        print()
        print("- %s: median EPE no worse than OpenCV on every pair" %
              ("PASS" if epe_ok else "FAIL"))
        print("- %s: lost fraction no higher than OpenCV on every pair" %
              ("PASS" if lost_ok else "FAIL"))
        print("- %s: overall speedup %.2fx >= %.1fx" %
              ("PASS" if speed >= SPEED_TARGET else "FAIL", speed, SPEED_TARGET))
        for f in failures:
            print("  - %s" % f)
    else:
        print("| **overall** | | | | | | | | | | %.0f | - | | - |" % tot_cv)
        print()
        print("- targets not evaluated: invanim flow did not run")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
