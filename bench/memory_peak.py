"""Peak resident memory of a `dial` render of a sample scene, above what the process held
before it, against `dial_core.memory_estimate` (the buffers docs/benchmarks.md lists):

    .venv/bin/python bench/memory_peak.py [SCENE ...] [--size 2048] [--passes 2] [--integrator dial]

One scene per process (the peak is the process's high-water mark, VmHWM).
"""

import argparse
import subprocess
import sys

PROBE = r"""
import sys
sys.path.insert(0, {bench!r})
import scenes, throughput, dial_core

def peak_resident():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM:"))

scenes.open_scene(scenes.REPO / "blend_scenes" / "{scene}.blend", 64)
core = throughput.core_scene_of_open_file()
before = peak_resident()
session = dial_core.Session(core, {size}, {size}, integrator={integrator!r}, max_passes={passes})
session.start(); session.wait()
session.image()
caustics = session.stats()["techniques"].get("caustics_ran", False)
print(peak_resident() - before, dial_core.memory_estimate({size}, {size}, {integrator!r}, caustics=caustics), caustics)
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", default=["cornell_box", "caustic"])
    parser.add_argument("--size", type=int, default=2048)
    parser.add_argument("--passes", type=int, default=2)
    parser.add_argument("--integrator", default="dial")
    args = parser.parse_args()
    bench = __import__("os").path.dirname(__import__("os").path.abspath(__file__))
    for scene in args.scenes:
        code = PROBE.format(bench=bench, scene=scene, size=args.size, integrator=args.integrator, passes=args.passes)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        peak, estimate, caustics = out.split()[-3:]
        pixels = args.size * args.size
        print(
            f"{scene} {args.size}² {args.integrator}: peak {int(peak) / 2**20:.0f} MiB ({int(peak) / pixels:.0f} B/px), "
            f"estimate {int(estimate) / 2**20:.0f} MiB ({int(estimate) / pixels:.0f} B/px), caustics {caustics}"
        )


if __name__ == "__main__":
    main()
