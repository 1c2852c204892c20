"""Framing of a previs cut measured independently of the solver.

Usage: previs_check.py INVANIM SCRIPT.txt CAMS.txt [--dump SHOT JOINT...]
       previs_check.py INVANIM --camera CAMERA MOTION.bvh  (one camera, every frame)

Reads the script itself (its actor and shot lines), the forward kinematics
of every motion from `invanim fk` (nothing from the solver), places each
actor by the script's rule (its first frame's pelvis, the first joint with
two or more joint children, over X,Z, turned DEG about +Y), maps every
output frame to each actor's motion frame, and projects the joints through
the camera of CAMS.txt (`frame f,cx,cy,W,H:ex,ey,ez:tx,ty,tz`) with its own
pinhole (look-at, world up +Y, image x right, y down).  Prints one line a
shot:

  shot K size=SIZE frames=N all_in=FRACTION body_min=H body_max=H
       hips_from_bottom_max=D head_in=FRACTION hips_out=FRACTION

all_in: the fraction of frames with every joint in the image; body_min/max:
the projected extent of all joints over the frame height; hips_from_bottom:
|v_hips - H| / H; head_in: frames with the head joint in the image; hips_out:
frames with the hips out of it.
"""
import math
import os
import subprocess
import sys


def words(line):
    return line.split("#", 1)[0].split()


def read_script(path):
    actors, shots = [], []
    for line in open(path):
        w = words(line)
        if not w:
            continue
        if w[0] == "actor":
            a = {"name": w[1], "motion": w[2], "x": 0.0, "z": 0.0, "facing": 0.0, "start": 0.0}
            i = 3
            while i + 1 < len(w):
                if w[i] == "at":
                    a["x"], a["z"] = (float(v) for v in w[i + 1].split(","))
                elif w[i] == "facing":
                    a["facing"] = float(w[i + 1])
                elif w[i] == "start":
                    a["start"] = float(w[i + 1])
                i += 2
            actors.append(a)
        elif w[0] == "shot":
            shots.append({"start": float(w[1]), "end": float(w[2]), "size": w[3], "subject": w[4]})
    return actors, shots


def read_bvh_tree(path):
    """Joint names in file order with parents (End Sites as PARENT_end)."""
    names, parents, stack, last = [], [], [], None
    frame_time = None
    for line in open(path):
        t = line.split()
        if not t:
            continue
        k = t[0].upper()
        if k in ("ROOT", "JOINT"):
            names.append(" ".join(t[1:]))
            parents.append(stack[-1] if stack else -1)
            last = len(names) - 1
        elif k == "END":
            names.append(names[stack[-1]] + "_end")
            parents.append(stack[-1])
            last = len(names) - 1
        elif k == "{":
            stack.append(last)
        elif k == "}":
            stack.pop()
        elif k == "FRAME" and len(t) >= 3 and t[1].upper().startswith("TIME"):
            frame_time = float(t[2])
        elif k == "MOTION":
            pass
    return names, parents, frame_time


def fk(invanim, path):
    out = subprocess.run([invanim, "fk", path], check=True, capture_output=True, text=True).stdout
    frames = {}
    for line in out.splitlines():
        t = line.split()
        f = int(t[0])
        name = " ".join(t[1:-3])
        frames.setdefault(f, {})[name] = tuple(float(v) for v in t[-3:])
    return [frames[f] for f in sorted(frames)]


def project(cam, p):
    f, cx, cy, W, H, e, t = cam
    fw = [t[i] - e[i] for i in range(3)]
    n = math.sqrt(sum(v * v for v in fw))
    fw = [v / n for v in fw]
    rt = [-fw[2], 0.0, fw[0]]
    n = math.sqrt(rt[0] ** 2 + rt[2] ** 2)
    rt = [v / n for v in rt]
    dn = [fw[1] * rt[2] - fw[2] * rt[1], fw[2] * rt[0] - fw[0] * rt[2], fw[0] * rt[1] - fw[1] * rt[0]]
    d = [p[i] - e[i] for i in range(3)]
    z = sum(d[i] * fw[i] for i in range(3))
    if z <= 0:
        return None
    return (cx + f * sum(d[i] * rt[i] for i in range(3)) / z, cy + f * sum(d[i] * dn[i] for i in range(3)) / z)


def still(invanim, spec, path):
    """One camera over a whole motion (invanim camera's): the same measures."""
    g = spec.split(":")
    f, cx, cy, W, H = (float(v) for v in g[0].split(","))
    cam = (f, cx, cy, W, H, [float(v) for v in g[1].split(",")], [float(v) for v in g[2].split(",")])
    names, parents, _ = read_bvh_tree(path)
    kids = [0] * len(names)
    for j, p in enumerate(parents):
        if p >= 0 and not names[j].endswith("_end"):
            kids[p] += 1
    pj = next(j for j in range(len(names)) if kids[j] >= 2)
    below = set(names[pj:])  # the pelvis and what follows it (not a placement root)
    frames = fk(invanim, path)
    inside = lambda q: q is not None and 0 <= q[0] < W and 0 <= q[1] < H
    all_in = head_in = hips_out = 0
    bmin, bmax, hips_max = 1e9, 0.0, 0.0
    for joints in frames:
        proj = {nm: project(cam, p) for nm, p in joints.items() if nm in below}
        all_in += all(inside(q) for q in proj.values())
        vs = [q[1] for q in proj.values() if q is not None]
        ext = (max(vs) - min(vs)) / H
        bmin, bmax = min(bmin, ext), max(bmax, ext)
        hp = proj[names[pj]]
        hips_max = max(hips_max, abs(hp[1] - H) / H if hp else 9)
        head = next((nm for nm in ("Head", "head") if nm in proj), None)
        head_in += inside(proj.get(head))
        hips_out += not inside(hp)
    n = len(frames)
    print("still frames=%d all_in=%.3f body_min=%.3f body_max=%.3f hips_from_bottom_max=%.3f head_in=%.3f hips_out=%.3f"
          % (n, all_in / n, bmin, bmax, hips_max, head_in / n, hips_out / n))


def main():
    if sys.argv[2] == "--camera":
        still(sys.argv[1], sys.argv[3], sys.argv[4])
        return
    invanim, script, camfile = sys.argv[1:4]
    dump = sys.argv[5:] if len(sys.argv) > 4 and sys.argv[4] == "--dump" else None
    actors, shots = read_script(script)
    base = os.path.dirname(script)
    for a in actors:
        path = a["motion"] if a["motion"].startswith("/") else os.path.join(base, a["motion"])
        names, parents, ft = read_bvh_tree(path)
        kids = [0] * len(names)
        for j, p in enumerate(parents):
            if p >= 0 and not names[j].endswith("_end"):
                kids[p] += 1
        pelvis = names[next(j for j in range(len(names)) if kids[j] >= 2)]
        a["frames"] = fk(invanim, path)
        a["fps"] = 1.0 / ft
        a["pelvis"] = pelvis
        p0 = a["frames"][0][pelvis]
        c, s = math.cos(math.radians(a["facing"])), math.sin(math.radians(a["facing"]))
        a["rot"] = (c, s)
        a["p0"] = p0

    def placed(a, t):
        f = math.floor((t - a["start"]) * a["fps"] + 0.5)
        f = max(0, min(len(a["frames"]) - 1, f))
        c, s = a["rot"]
        out = {}
        for name, (x, y, z) in a["frames"][f].items():
            dx, dz = x - a["p0"][0], z - a["p0"][2]
            out[name] = (a["x"] + dx * c + dz * s, y, a["z"] - dx * s + dz * c)
        return out

    cams = {}
    for line in open(camfile):
        fr, spec = line.split()
        g = spec.split(":")
        f, cx, cy, W, H = (float(v) for v in g[0].split(","))
        cams[int(fr)] = (f, cx, cy, W, H, [float(v) for v in g[1].split(",")], [float(v) for v in g[2].split(",")])
    fps = actors[0]["fps"]
    frame = 0
    for k, sh in enumerate(shots):
        n = max(1, int(math.floor((sh["end"] - sh["start"]) * fps + 0.5)))
        subj = next(a for a in actors if a["name"] == sh["subject"].split(":")[0])
        all_in = head_in = hips_out = 0
        bmin, bmax, hips_max = 1e9, 0.0, 0.0
        for i in range(n):
            t = sh["start"] + i / fps
            cam = cams[frame + i]
            W, H = cam[3], cam[4]
            joints = placed(subj, t)
            proj = {nm: project(cam, p) for nm, p in joints.items() if nm != "joint_Root"}
            inside = lambda q: q is not None and 0 <= q[0] < W and 0 <= q[1] < H
            all_in += all(inside(q) for q in proj.values())
            vs = [q[1] for q in proj.values() if q is not None]
            ext = (max(vs) - min(vs)) / H
            bmin, bmax = min(bmin, ext), max(bmax, ext)
            hp = proj[subj["pelvis"]]
            hips_max = max(hips_max, abs(hp[1] - H) / H if hp else 9)
            head_in += inside(proj.get("Head"))
            hips_out += not inside(hp)
            if dump and int(dump[0]) == k + 1:
                print(frame + i, " ".join("%s=%.1f,%.1f" % (nm, proj[nm][0], proj[nm][1]) for nm in dump[1:] if proj.get(nm)))
        print("shot %d size=%s frames=%d all_in=%.3f body_min=%.3f body_max=%.3f hips_from_bottom_max=%.3f "
              "head_in=%.3f hips_out=%.3f" % (k + 1, sh["size"], n, all_in / n, bmin, bmax, hips_max, head_in / n,
                                              hips_out / n))
        frame += n


main()
