"""Instructions a render's passes execute, counted by valgrind's callgrind: the same count for
the same build, scene and settings whatever else the machine is doing, where this machine's
timings of one build move by ±15 % between runs. A cost change of a few per cent that timings
cannot resolve shows here; what it is worth in seconds a timing (bench/bench) still has to say,
since instructions do not count cache misses.

    .venv/bin/python bench/instructions.py [SCENE ...] [--integrator path] [--size 128] [--passes 8]

For each scene of blend_scenes/ (default roughness_spheres roughness_sweep cornell_box
floor_contact) it renders PASSES passes at SIZE² (seed 1, the bench's max_bounces) under
callgrind and prints the instructions inclusive in the core's `integrator::render_pass` (the
passes; not the export, the BVH or the session's thread), per pass and per pixel sample.
Needs valgrind (Debian's package; on every machine here); a render of 8 passes at 128² takes
under a minute under it. To count another build, put a copy of its `dial_core` package first
on PYTHONPATH.
"""

import argparse
import pathlib
import re
import subprocess
import sys
import tempfile

REPO = pathlib.Path(__file__).resolve().parent.parent
DEFAULT_SCENES = ["roughness_spheres", "roughness_sweep", "cornell_box", "floor_contact"]
PASSES_FUNCTION = re.compile(r"^\s*([\d,]+)\s.*\bdial::integrator::render_pass\s*(\[|$)")


def render_child(scene, integrator, size, passes):
    """The render callgrind counts (run in the child process)."""
    sys.path.insert(0, str(REPO / "bench"))
    import scenes

    scenes.open_scene(REPO / "blend_scenes" / f"{scene}.blend", size)
    scenes.render_dial(integrator, passes, 1, size)


def count(scene, integrator, size, passes):
    """Instructions inclusive in `integrator::render_pass` over the render's passes."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "callgrind.out"
        child = [sys.executable, __file__, "--child", scene, "--integrator", integrator]
        child += ["--size", str(size), "--passes", str(passes)]
        subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *child],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        report = subprocess.run(
            ["callgrind_annotate", "--inclusive=yes", str(out)], check=True, capture_output=True, text=True
        ).stdout
    for line in report.splitlines():
        match = PASSES_FUNCTION.match(line)
        if match:
            return int(match.group(1).replace(",", ""))
    raise RuntimeError(f"{scene}: callgrind_annotate did not list dial::integrator::render_pass")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenes", nargs="*", default=DEFAULT_SCENES)
    parser.add_argument("--integrator", default="path")
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--passes", type=int, default=8)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        render_child(args.scenes[0], args.integrator, args.size, args.passes)
        return
    for scene in args.scenes:
        total = count(scene, args.integrator, args.size, args.passes)
        per_sample = total / (args.passes * args.size * args.size)
        print(
            f"{scene} {args.integrator} {args.size}² × {args.passes}: {total:,} instructions, "
            f"{total / args.passes / 1e6:.1f} M per pass, {per_sample:,.0f} per pixel sample",
            flush=True,
        )


if __name__ == "__main__":
    main()
