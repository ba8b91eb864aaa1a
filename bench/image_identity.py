"""Same images before and after a change? Renders every sample scene's export through whichever
dial_core is first on the path, or compares two such runs bit for bit.

    .venv/bin/python bench/image_identity.py render OUT_DIR [--size 64] [--passes 8] [--seed 3]
    PYTHONPATH=/path/to/old/dial_core .venv/bin/python bench/image_identity.py render OLD_DIR
    .venv/bin/python bench/image_identity.py compare OLD_DIR NEW_DIR

The scenes are exported by this tree's add-on and built with the core directly, so an older
binding (a wheel built from an earlier commit, installed with pip --target) renders the same
input. Keys the older binding does not know are sent only when the scene uses them.
"""

import argparse
import os
import pathlib
import sys

import bpy  # noqa: F401  (first: Blender must be loaded before the add-on)
import numpy as np

TESTS = pathlib.Path(__file__).resolve().parent.parent / "tests"
sys.path.insert(0, str(TESTS))
import helpers  # noqa: E402


def render(out_dir, size, passes, seed):
    import dial_core
    from dial import sync

    print(f"dial_core from {dial_core.__file__}")
    os.makedirs(out_dir, exist_ok=True)
    for name in helpers.SCENE_NAMES:
        helpers.open_blend(name)
        data = sync.sync_depsgraph(bpy.context.evaluated_depsgraph_get())
        g = data.geometry
        core = dial_core.Scene(
            g.positions,
            g.triangles,
            g.material_ids,
            data.materials,
            normals=g.normals if g.triangle_count else None,
            lights=data.lights,
            world=data.world,
            camera=data.camera,
        )
        for integrator in ("dial", "path"):
            session = dial_core.Session(core, size, size, integrator=integrator, seed=seed, max_passes=passes)
            session.start()
            session.wait()
            np.save(os.path.join(out_dir, f"{name}_{integrator}.npy"), session.image())
        print(f"{name}: rendered")


def compare(old_dir, new_dir):
    names = sorted(f for f in os.listdir(old_dir) if f.endswith(".npy"))
    different = 0
    for name in names:
        old, new = np.load(os.path.join(old_dir, name)), np.load(os.path.join(new_dir, name))
        same = old.shape == new.shape and np.array_equal(old, new)
        different += not same
        print(f"{name}: {'bit-equal' if same else f'differs, max {np.abs(old - new).max():.3g}'}")
    print(f"{len(names) - different} of {len(names)} images bit-equal")
    return 1 if different else 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render")
    r.add_argument("out_dir")
    r.add_argument("--size", type=int, default=64)
    r.add_argument("--passes", type=int, default=8)
    r.add_argument("--seed", type=int, default=3)
    c = sub.add_parser("compare")
    c.add_argument("old_dir")
    c.add_argument("new_dir")
    args = parser.parse_args()
    if args.command == "render":
        render(args.out_dir, args.size, args.passes, args.seed)
        return 0
    return compare(args.old_dir, args.new_dir)


if __name__ == "__main__":
    sys.exit(main())
