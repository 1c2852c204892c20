#!/usr/bin/python3
"""tests/bench_sound.py BUILD [--small] - motion from sound on the Tang 2018 dances.

Leave one dance out over the 9: every dance is turned into BVH by
examples/dance/tang-to-bvh (invanim ik), models are learned from the other 8
(invanim learn-sound) and a dance is generated for the held-out music
(invanim dance), for these models:

  paper-raw  eq. (10) as the paper has it (m = 2, no motion terms) on the
         angles as the IK gives them (--no-wrap)
  paper  the same on rotations within half a turn of their mean (default)
  beat   m = 2, no motion terms, --beat (the onset and beat phase as inputs)
  ar     m = 2, n = 2 (the motion terms; generated with dance's default
         innovation, the one-step residual as noise)
  eq10-full  m = 2, n = 2, --beat, fitted for the next frame
  full   m = 2, n = 2, --drive (fitted for generation), its beat harmonics,
         onset and dance --innovation chosen per outer fold by leave one
         dance out inside its 8 training dances (nested; SELECT_GRID)
  eigen-paper, eigen-full  the paper's and the full model on the pose's 12
         KL (eigenspace) coordinates instead of the joint angles: PCA of the
         learned clips' standardised channels, the coordinates learned and
         generated as channels, the pose rebuilt from them (not clamped)

and scored against the recorded (held-out) dance on the same music:

  speed    mean joint speed (every node but End Sites, relative to the root,
           units/s) over the recorded dance's (target >= 0.5: not frozen)
  limits   frames with a channel outside the range of the learned clips
  corr     Pearson correlation of joint speed and power, both smoothed over
           0.5 s (target: above the recorded dance's own)
  tempo    strongest frequency of joint speed in 0.3-5 Hz within 8% of 1/3,
           1/2, 1, 2 or 3 times the music's beat (the median of ia_sound's
           tempo): songs that match, against the recorded dances' count
  BAS      beat alignment score (Li et al. 2021): mean over kinematic beats
           (local minima of joint speed) of exp(-d^2 / (2 sigma^2)), d the
           distance to the nearest music beat (ia_sound's beat phase wrapping),
           sigma = 3 frames; and the same with the music beats shifted by half
           a beat (chance)

Then cost: callgrind instructions per frame of learn-sound and dance (when
valgrind is installed) and a model's bytes.  --small: one fold (W_24 held
out), the paper's and the full model only.  IA_SOUND_MODELS=NAME=OPTS;...
tries others (OPTS learn-sound's options, then `|` and dance's; SELECT for
the nested choice), IA_SOUND_NOCOST=1 skips callgrind, IA_BENCH_JOBS (2) runs
that many at once.
Skipped (exit 0) without ../shared/data or numpy.
"""
import os, subprocess, sys, tempfile, threading
from concurrent.futures import ThreadPoolExecutor

try:
    import numpy as np
except ImportError:
    print("bench_sound: skipped (no numpy)")
    sys.exit(0)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
B = sys.argv[1] if len(sys.argv) > 1 else "build"
SMALL = "--small" in sys.argv
DATA = os.environ.get("IA_DATA", os.path.join(ROOT, "..", "shared", "data"))
TANG = os.path.join(DATA, "audio-motion", "tang2018")
INV = os.path.join(B, "invanim")
FEAT = os.path.join(B, "sound_features")
FPS = 25.0
DANCES = ["DANCE_W_1", "DANCE_W_3", "DANCE_W_4", "DANCE_W_5", "DANCE_W_6", "DANCE_W_24", "DANCE_R_2", "DANCE_C_2",
          "DANCE_T_5"]
MODELS = {"paper-raw": ["--no-wrap"], "paper": [], "beat": ["--beat"], "ar": ["--motion-order", "2"],
          "eq10-full": ["--motion-order", "2", "--beat"], "full": None,
          "eigen-paper": [], "eigen-full": None}
JOBS = int(os.environ.get("IA_BENCH_JOBS", "2"))  # at most 2 at once on a shared 2-core machine
if os.environ.get("IA_SOUND_MODELS"):  # NAME=OPTS;... to try others
    MODELS = {kv.split("=")[0]: (None if kv.split("=")[1].strip() == "SELECT" else kv.split("=")[1].split())
              for kv in os.environ["IA_SOUND_MODELS"].split(";")}


def rot_channels(path):
    """a flag per channel: a rotation"""
    f = []
    for line in open(path):
        w = line.split()
        if w and w[0] == "CHANNELS":
            f += [c.endswith("rotation") for c in w[2:]]
        if line.startswith("MOTION"):
            break
    return np.array(f)


def circ_mean(Ys, path):
    """the rotations' circular mean over the clips (degrees) and the flags"""
    A = np.radians(np.concatenate(Ys))
    return np.degrees(np.arctan2(np.sin(A).sum(axis=0), np.cos(A).sum(axis=0))), rot_channels(path)


def wrap(C, mu, rot):
    """rotations within half a turn of mu (the same joint rotations): the
    joint limits are compared there, as learn-sound models them"""
    C = C.copy()
    C[:, rot] = C[:, rot] - 360 * np.floor((C[:, rot] - mu[rot] + 180) / 360)
    return C


def split_opts(opts):
    """learn-sound's options, then (after `|`) dance's"""
    if "|" in opts:
        i = opts.index("|")
        return opts[:i], opts[i + 1:]
    return opts, []


def run(cmd, **kw):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        raise SystemExit("bench_sound: failed: %s" % " ".join(cmd))
    return r


def fk(bvh):
    out = run([INV, "fk", bvh]).stdout.split("\n")
    names, frames = [], {}
    for line in out:
        w = line.split()
        if len(w) != 5 or w[1].endswith("_end"):
            continue
        f = int(w[0])
        if f == 0:
            names.append(w[1])
        frames.setdefault(f, []).append([float(w[2]), float(w[3]), float(w[4])])
    return np.array([frames[f] for f in sorted(frames)])  # T x J x 3


def channels(bvh):
    rows, on = [], False
    for line in open(bvh):
        if line.startswith("Frame Time"):
            on = True
            continue
        if on and line.strip():
            rows.append([float(v) for v in line.split()])
    return np.array(rows)


def features(wav):
    a = np.loadtxt(run([FEAT, wav, "%g" % FPS]).stdout.split("\n"), ndmin=2)
    return a  # frame power onset bpm phase conf


def speed(P):
    rel = P - P[:, :1, :]  # relative to the root
    v = np.linalg.norm(np.diff(rel, axis=0), axis=2) * FPS  # (T-1) x J
    return v.mean(axis=1)


def smooth(x, n):
    k = np.ones(n) / n
    return np.convolve(x, k, mode="same")


def pearson(a, b):
    a, b = a - a.mean(), b - b.mean()
    d = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / d) if d > 0 else 0.0


def peak_freq(s):
    s = s - s.mean()
    n = len(s)
    spec = np.abs(np.fft.rfft(s * np.hanning(n)))
    f = np.fft.rfftfreq(n, 1 / FPS)
    band = (f >= 0.3) & (f <= 5)
    return float(f[band][np.argmax(spec[band])])


def tempo_match(fpk, fbeat):
    return any(abs(fpk - k * fbeat) <= 0.08 * k * fbeat for k in (1 / 3, 1 / 2, 1, 2, 3))


def music_beats(ph):
    return np.where(np.diff(ph) < -0.5)[0] + 1


def bas(sp, mb, sigma=3.0):
    s = smooth(sp, 3)
    kb = [t for t in range(1, len(s) - 1) if s[t] < s[t - 1] and s[t] <= s[t + 1]]
    if not kb or len(mb) == 0:
        return 0.0
    return float(np.mean([np.exp(-np.min((mb - t) ** 2) / (2 * sigma * sigma)) for t in kb]))


EIGEN_K = 12  # KL axes of the pose for the eigen models


def bvh_split(path):
    """header text (through Frame Time) and the channel rows"""
    head, rows, on = [], [], False
    for line in open(path):
        if on:
            if line.strip():
                rows.append([float(v) for v in line.split()])
        else:
            head.append(line)
            if line.startswith("Frame Time"):
                on = True
    return "".join(head), np.array(rows)


def write_bvh(path, head, rows):
    lines = head.split("\n")
    lines = [("Frames: %d" % len(rows)) if l.startswith("Frames:") else l for l in lines]
    with open(path, "w") as f:
        f.write("\n".join(lines))
        for r in rows:
            f.write(" ".join("%.6f" % v for v in r) + "\n")


def coord_skeleton(k):
    """a BVH skeleton with k rotation channels (k a multiple of 3): the eigen
    coordinates as channels learn-sound models (none of them held)"""
    t = "HIERARCHY\nROOT c0\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n"
    for j in range(1, k // 3):
        t += " JOINT c%d\n {\n OFFSET 1 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n" % j
    t += " End Site\n {\n OFFSET 1 0 0\n }\n" + " }\n" * (k // 3 - 1) + "}\n"
    return t + "MOTION\nFrames: 0\nFrame Time: 0.040000\n"


def eigen_model(work, held, train, bvh, wav, opts, tag="eigen"):
    """PCA of the learned clips' channels (rotations within half a turn of
    their circular mean, as learn-sound takes them; standardised; the root's
    X and Z position held at the mean as learn-sound does), EIGEN_K axes;
    the coordinates learned and generated as channels (learn-sound
    --no-wrap: they are not angles); the pose rebuilt"""
    lo_opts, da_opts = split_opts(opts)
    head, _ = bvh_split(bvh[train[0]])
    Y = [bvh_split(bvh[d])[1] for d in train]
    mu, rot = circ_mean(Y, bvh[train[0]])
    Y = [wrap(y, mu, rot) for y in Y]
    A = np.concatenate(Y)
    mean, sd = A.mean(axis=0), A.std(axis=0)
    sd[sd < 1e-6] = 1
    act = np.ones(A.shape[1], bool)
    act[[0, 2]] = False  # the root's X and Z position
    Z = (A[:, act] - mean[act]) / sd[act]
    w, V = np.linalg.eigh(np.cov(Z.T))
    V = V[:, ::-1][:, :EIGEN_K]
    frac = w[::-1][:EIGEN_K].sum() / w.sum()
    sk = coord_skeleton(EIGEN_K)
    clips = []
    for d, y in zip(train, Y):
        q = ((y[:, act] - mean[act]) / sd[act]) @ V * 10  # tenths of a standard deviation
        cp = os.path.join(work, "%s.%s.coords.bvh" % (held, d))
        write_bvh(cp, sk, q)
        clips.append("%s:%s" % (cp, wav[d]))
    mpath = os.path.join(work, "%s.%s.model" % (held, tag))
    run([INV, "learn-sound", "-o", mpath] + clips + lo_opts + ["--no-wrap"])
    gq = os.path.join(work, "%s.%s.coords.bvh" % (held, tag))
    run([INV, "dance", mpath, wav[held], "-o", gq] + da_opts)
    _, q = bvh_split(gq)
    out = np.tile(mean, (len(q), 1))
    out[:, act] = mean[act] + sd[act] * (q / 10 @ V.T)
    gen = os.path.join(work, "%s.%s.bvh" % (held, tag))
    write_bvh(gen, head, out)
    return gen, mpath, frac


# The full model's choices, made by leave-one-dance-out inside the 8
# training dances of every outer fold (nested): beat harmonics, the onset,
# dance's --innovation.  Criterion: most inner songs whose speed peaks at
# the beat, then the mean |log speed ratio| (nearest the recorded speed).
SELECT_GRID = [(h, on, k) for h in (1, 2, 3) for on in (1, 0) for k in (0.125, 0.25, 0.5, 1.0)]
FULL_BASE = ["--motion-order", "2", "--drive"]


def grid_opts(h, on, k):
    return FULL_BASE + ["--harmonics", str(h)] + ([] if on else ["--no-onset"]) + ["|", "--innovation", "%g" % k]


class Ctx:
    pass


def recorded(cx, d):
    """the recorded dance d on its music: speed, beat, beats"""
    if d in cx.rec:
        return cx.rec[d]
    ft = features(cx.wav[d])
    bpm = np.median(ft[ft[:, 3] > 0, 3])
    fbeat = bpm / 60
    mb = music_beats(ft[:, 4])
    mb_shift = (mb + int(round(FPS / fbeat / 2))).clip(0, len(ft) - 1)
    P = fk(cx.bvh[d])
    n = min(len(P), len(ft))
    sp = speed(P[:n])
    pw = smooth(ft[1:n, 1], int(FPS / 2))
    r = dict(d=d, ft=ft, fbeat=fbeat, mb=mb, mb_shift=mb_shift, speed=sp.mean(),
             corr=pearson(smooth(sp, int(FPS / 2)), pw), fpk=peak_freq(sp), bas=bas(sp, mb), bas0=bas(sp, mb_shift))
    cx.rec[d] = r
    return r


def learned(cx, train, lo_opts):
    """a model learned from the dances train (cached by set and options)"""
    key = (tuple(sorted(train)), tuple(lo_opts))
    with cx.lock:
        if key not in cx.cache:
            cx.cache[key] = (threading.Lock(), os.path.join(cx.work, "m%d.model" % len(cx.cache)))
        lk, mpath = cx.cache[key]
    with lk:
        if not os.path.exists(mpath):
            run([INV, "learn-sound", "-o", mpath + ".tmp"] + ["%s:%s" % (cx.bvh[d], cx.wav[d]) for d in train] + lo_opts)
            os.rename(mpath + ".tmp", mpath)
    return mpath


def generated(cx, held, train, opts, tag, lo=None, hi=None, mu=None, rot=None):
    """a dance generated for held's music by a model of train, scored"""
    r = recorded(cx, held)
    ft = r["ft"]
    extra = {}
    if tag.startswith("eigen"):
        gen, mpath, frac = eigen_model(cx.work, held, train, cx.bvh, cx.wav, opts, tag)
        extra["frac"] = frac
    else:
        lo_opts, da_opts = split_opts(opts)
        mpath = learned(cx, train, lo_opts)
        with cx.lock:
            cx.ngen += 1
            gen = os.path.join(cx.work, "g%d.bvh" % cx.ngen)
        run([INV, "dance", mpath, cx.wav[held], "-o", gen] + da_opts)
    G = fk(gen)
    g = min(len(G), len(ft))
    sg = speed(G[:g])
    out = 0
    if lo is not None:
        C = wrap(channels(gen), mu, rot)
        out = int(((C < lo - 1e-4) | (C > hi + 1e-4)).any(axis=1).sum())
    res = dict(d=held, speed=sg.mean() / r["speed"], out=out,
               corr=pearson(smooth(sg, int(FPS / 2)), smooth(ft[1:g, 1], int(FPS / 2))),
               fpk=peak_freq(sg), bas=bas(sg, r["mb"]), bas0=bas(sg, r["mb_shift"]),
               bytes=os.path.getsize(mpath),
               core=core_bytes(mpath) + (4 * 52 * (EIGEN_K + 2) if tag.startswith("eigen") else 0), **extra)
    if not tag.startswith("eigen"):
        os.remove(gen)
    return res


def select(cx, outer, pool):
    """the grid's choice for the outer fold: leave one out over its 8"""
    train = [d for d in DANCES if d != outer]
    jobs = {}
    for gi, (h, on, k) in enumerate(SELECT_GRID):
        for inner in train:
            jobs[(gi, inner)] = pool.submit(generated, cx, inner, [d for d in train if d != inner], grid_opts(h, on, k),
                                            "sel")
    best = None
    for gi, cfg in enumerate(SELECT_GRID):
        rs = [jobs[(gi, inner)].result() for inner in train]
        nt = sum(tempo_match(x["fpk"], recorded(cx, x["d"])["fbeat"]) for x in rs)
        dev = np.mean([abs(np.log(max(x["speed"], 1e-6))) for x in rs])
        key = (-nt, dev, gi)
        if best is None or key < best[0]:
            best = (key, cfg, nt, dev)
    return best[1], best[2], best[3]


def main():
    if not os.path.isdir(TANG):
        print("bench_sound: skipped (no %s)" % TANG)
        return 0
    cx = Ctx()
    cx.work = work = tempfile.mkdtemp(prefix="bench_sound.", dir=B)
    cx.rec, cx.cache, cx.lock, cx.ngen = {}, {}, threading.Lock(), 0
    dances = ["DANCE_W_24"] if SMALL else DANCES
    models = {k: MODELS[k] for k in (("paper", "full") if SMALL else MODELS)}
    bvh = cx.bvh = {}
    for d in DANCES:
        bvh[d] = os.path.join(work, d + ".bvh")
        run([os.path.join(ROOT, "examples", "dance", "tang-to-bvh"), os.path.join(TANG, d), bvh[d], "--invanim", INV])
    wav = cx.wav = {d: os.path.join(TANG, d, "dance_mono16k.wav") for d in DANCES}
    rows = {k: [] for k in models}
    rec = []
    fracs = []
    chosen = {}
    pool = ThreadPoolExecutor(max_workers=JOBS)
    for held in dances:
        train = [d for d in DANCES if d != held]
        rec.append(recorded(cx, held))
        mu, rot = circ_mean([channels(bvh[d]) for d in train], bvh[train[0]])
        lo = np.min([wrap(channels(bvh[d]), mu, rot).min(axis=0) for d in train], axis=0)
        hi = np.max([wrap(channels(bvh[d]), mu, rot).max(axis=0) for d in train], axis=0)
        if any(v is None for v in models.values()):
            chosen[held] = select(cx, held, pool)
        jobs = {}
        for name, opts in models.items():
            if opts is None:  # the nested choice
                opts = grid_opts(*chosen[held][0])
            if name.startswith("eigen"):
                r = generated(cx, held, train, opts, name, lo, hi, mu, rot)
                fracs.append(r["frac"])
                jobs[name] = r
            else:
                jobs[name] = pool.submit(generated, cx, held, train, opts, name, lo, hi, mu, rot)
        for name in models:
            rows[name].append(jobs[name] if isinstance(jobs[name], dict) else jobs[name].result())
    print("bench_sound: leave one dance out over %d (%s), generated for the held-out music" %
          (len(dances), "W_24 only: --small" if SMALL else "all 9"))
    if chosen:
        print("full model's choices (nested: leave one out inside the 8 training dances; grid harmonics 1-3, onset or "
              "not, innovation 0.125/0.25/0.5/1; most inner songs at the beat, then speed nearest the recorded):")
        for held in dances:
            (h, on, k), nt, dev = chosen[held]
            print("  held out %-10s  --harmonics %d%s --innovation %g  (inner: tempo %d/8, mean |log speed ratio| %.2f)" % (
                held, h, "" if on else " --no-onset", k, nt, dev))
    print("%-11s %7s %6s | %-28s | %-44s" % ("held out", "bpm", "", "recorded: corr  peak Hz  tempo  BAS",
                                               "generated (per model): speed-ratio corr peak tempo BAS out"))
    for i, r in enumerate(rec):
        line = "%-11s %7.1f %6s | %5.2f %6.2f %5s %5.2f/%4.2f |" % (
            r["d"], r["fbeat"] * 60, "", r["corr"], r["fpk"], "yes" if tempo_match(r["fpk"], r["fbeat"]) else "no",
            r["bas"], r["bas0"])
        for name in models:
            g = rows[name][i]
            line += " %s %4.2f %5.2f %4.2f %3s %4.2f/%4.2f %d |" % (
                name, g["speed"], g["corr"], g["fpk"], "yes" if tempo_match(g["fpk"], r["fbeat"]) else "no", g["bas"],
                g["bas0"], g["out"])
        print(line)
    nrec = sum(tempo_match(r["fpk"], r["fbeat"]) for r in rec)
    if fracs:
        print("eigen models: %d KL axes of the standardised pose, %.0f-%.0f%% of its variance" % (
            EIGEN_K, 100 * min(fracs), 100 * max(fracs)))
    print("summary (mean over the held-out songs; tempo: songs matched of %d; BAS against chance):" % len(rec))
    print("  recorded    speed 1.00  corr %5.2f  tempo %d/%d  BAS %.3f (chance %.3f)" % (
        np.mean([r["corr"] for r in rec]), nrec, len(rec), np.mean([r["bas"] for r in rec]),
        np.mean([r["bas0"] for r in rec])))
    ok = True
    for name in models:
        g = rows[name]
        nt = sum(tempo_match(x["fpk"], r["fbeat"]) for x, r in zip(g, rec))
        ms, mc = np.mean([x["speed"] for x in g]), np.mean([x["corr"] for x in g])
        outs = sum(x["out"] for x in g)
        print("  %-10s  speed %.2f  corr %5.2f  tempo %d/%d  BAS %.3f (chance %.3f)  frames out of the limits %d  model %d bytes (%d on disk)"
              % (name, ms, mc, nt, len(g), np.mean([x["bas"] for x in g]), np.mean([x["bas0"] for x in g]), outs,
                 int(np.mean([x["core"] for x in g])), int(np.mean([x["bytes"] for x in g]))))
        print("              targets: speed >= 0.5 %s, limits %s, corr above recorded %s, tempo >= recorded %s" % (
            "met" if ms >= 0.5 else "MISSED", "met" if outs == 0 else "MISSED",
            "met" if mc > np.mean([r["corr"] for r in rec]) else "MISSED", "met" if nt >= nrec else "MISSED"))
        if outs and not name.startswith("eigen") and name != "paper-raw":  # the angle models clamp: a regression
            ok = False
    # cost: callgrind instructions per frame (one fold)
    if subprocess.run(["sh", "-c", "command -v valgrind >/dev/null"]).returncode == 0 and not SMALL and \
            not os.environ.get("IA_SOUND_NOCOST"):
        held = "DANCE_W_24"
        train = [d for d in DANCES if d != held]
        frames = sum(len(channels(bvh[d])) for d in train)
        for name, opts in models.items():
            if name.startswith("eigen"):
                continue
            if opts is None:
                opts = grid_opts(*chosen[held][0])
            lo_opts, da_opts = split_opts(opts)
            mpath = os.path.join(work, "cost.%s.model" % name)
            cg = os.path.join(work, "cg.out")
            cmd = [INV, "learn-sound", "-o", mpath] + ["%s:%s" % (bvh[d], wav[d]) for d in train] + lo_opts
            run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + cg, "--toggle-collect=ia_sam_learn"] + cmd)
            il = callgrind_total(cg)
            cmd = [INV, "dance", mpath, wav[held], "-o", os.path.join(work, "cost.bvh")] + da_opts
            run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + cg, "--toggle-collect=ia_sam_step"] + cmd)
            ig = callgrind_total(cg)
            run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + cg, "--toggle-collect=ia_sound_feed"] + cmd)
            isnd = callgrind_total(cg)
            ng = len(channels(os.path.join(work, "cost.bvh")))
            print("  cost %-10s learn %.0f instructions per learned frame (ia_sam_learn, %d frames, 54 channels); "
                  "generate %.0f per frame (ia_sam_step) + %.0f (ia_sound_feed, the sound's features)" % (
                      name, il / frames, frames, ig / ng, isnd / ng))
    return 0 if ok else 1


def core_bytes(mpath):
    """the model's coefficients in the core: one ia_sam_channel per channel
    (mean, scale, a0..a4, b1..b8, c1..c8, damp, resid, ridge: 26 ia_fix);
    an eigen model adds its basis (52 channels x 12 axes, means, spreads)"""
    nch = int([l.split()[1] for l in open(mpath) if l.startswith("channels ")][0])
    return nch * 26 * 4 + 28


def callgrind_total(path):
    for line in open(path):
        if line.startswith("totals:") or line.startswith("summary:"):
            return float(line.split()[1])
    return 0.0


if __name__ == "__main__":
    sys.exit(main())
