"""Compare `invanim fk` with Blender's own BVH importer (bone heads).

Run inside Blender:
    blender -b --factory-startup --python-exit-code 1 -P tests/blender_fk.py -- \
        INVANIM EVERY FILE.bvh...

For every file: import it with Blender's io_anim_bvh importer, axes left as
in the file (global_matrix = identity, i.e. axis_forward='Y', axis_up='Z',
the conversion Blender turns into no change), scale 1, one Blender frame per
BVH frame; evaluate every EVERY-th frame and compare each bone's head in
world coordinates with the `frame joint x y z` lines of `invanim fk FILE
--every EVERY`.  End Sites are not bones in Blender (they only shape the
parent's tail), so they are not compared.  The error is the largest
distance, relative to the body height (max minus min joint y in frame 0).

Prints one line per file and one per dataset (the folder under mocap/), and
a final `max_rel_err=...`; exits 1 when any file is past 1e-4 of its body
height, or when a bone is missing.

Blender 3.4's importer opens files with mode 'rU', which Python 3.11
refuses; the module's `open` is replaced at run time with one that drops the
'U' (no system file is touched).
"""
import builtins
import math
import os
import subprocess
import sys

import bpy
from mathutils import Matrix

TOL = 1e-4


def patched_import_bvh():
    import io_anim_bvh.import_bvh as ib

    def open_no_u(path, mode="r", *args, **kwargs):
        return builtins.open(path, mode.replace("U", ""), *args, **kwargs)

    ib.open = open_no_u  # module globals shadow the builtin
    return ib


def invanim_fk(invanim, path, every):
    out = subprocess.run([invanim, "fk", path, "--every", str(every)], check=True,
                         capture_output=True, text=True).stdout
    frames = {}
    for line in out.splitlines():
        parts = line.split()
        f, name = int(parts[0]), " ".join(parts[1:-3])
        frames.setdefault(f, {})[name] = tuple(float(v) for v in parts[-3:])
    return frames


def blender_heads(ib, path, frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    ib.load(bpy.context, path, rotate_mode="NATIVE", global_scale=1.0, frame_start=1,
            global_matrix=Matrix.Identity(4), use_fps_scale=False, update_scene_fps=False,
            update_scene_duration=True, report=lambda *a: None)
    arm = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"][0]
    scene = bpy.context.scene
    res = {}
    for f in frames:
        scene.frame_set(1 + f)
        mw = arm.matrix_world
        res[f] = {pb.name: tuple(mw @ pb.head) for pb in arm.pose.bones}
    return res


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    invanim, every, files = argv[0], int(argv[1]), argv[2:]
    ib = patched_import_bvh()
    worst, per_set, bad = 0.0, {}, 0
    for path in files:
        ours = invanim_fk(invanim, path, every)
        theirs = blender_heads(ib, path, sorted(ours))
        f0 = ours[min(ours)]
        ys = [p[1] for p in f0.values()]
        height = max(ys) - min(ys)
        err, n = 0.0, 0
        for f, joints in theirs.items():
            for name, h in joints.items():
                # Blender joins a name's spaces with underscores.
                p = ours[f].get(name)
                if p is None:
                    p = {k.replace(" ", "_"): v for k, v in ours[f].items()}.get(name)
                if p is None:
                    print("%s: bone %s not in invanim's output" % (path, name))
                    bad += 1
                    continue
                err = max(err, math.dist(p, h))
                n += 1
        rel = err / height if height > 0 else err
        worst = max(worst, rel)
        ds = os.path.basename(os.path.dirname(path))
        if "cmu" in path.split(os.sep):
            ds = "cmu"
        per_set.setdefault(ds, [0, 0.0])
        per_set[ds][0] += 1
        per_set[ds][1] = max(per_set[ds][1], rel)
        print("%s: %d frames, %d heads, height %.3f, max err %.3g (%.3g of height)%s" %
              (path, len(theirs), n, height, err, rel, "" if rel <= TOL else "  FAIL"))
        if rel > TOL:
            bad += 1
    for ds, (nf, e) in sorted(per_set.items()):
        print("dataset %s: %d files, max err %.3g of body height" % (ds, nf, e))
    print("max_rel_err=%.3g (target %.0e)" % (worst, TOL))
    sys.stdout.flush()
    if bad:
        sys.exit(1)


main()
