"""Dial's VPL gathering against its own and obvhs' bare occlusion queries, on one scene:

    .venv/bin/python bench/visibility.py [SCENE ...] [--size 256] [--repeats 7] [--runs 3] [--shadow-roulette 0.2]

Prints Mrays/s of each and the ratios (the target: gathering ≥ 70 % of obvhs' rate, with every
ray cast: --shadow-roulette 0). The core function is dial::integrator::visibility_benchmark;
the full benchmark runs it per scene. An older build's binding (PYTHONPATH pointing at it) prints
gathering/obvhs alone.
"""

import argparse
import sys

sys.path.insert(0, __import__("os").path.dirname(__file__))
import scenes  # noqa: E402
import throughput  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("scenes", nargs="*", default=["cornell_box"])
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--shadow-roulette", type=float, default=0.2, help="0: every visibility ray cast")
    args = parser.parse_args()
    import dial_core

    for scene in args.scenes:
        scenes.open_scene(scenes.REPO / "blend_scenes" / f"{scene}.blend", args.size)
        core = throughput.core_scene_of_open_file()
        for _ in range(args.runs):
            b = dial_core.visibility_benchmark(
                core,
                args.size,
                args.size,
                seed=1,
                threads=2,
                repeats=args.repeats,
                shadow_roulette=args.shadow_roulette,
            )
            g, o = b["gather_rays_per_second"] / 1e6, b["obvhs_occlusion_rays_per_second"] / 1e6
            if "connect_seconds" not in b:
                # A binding from before the split timings (an older commit's, through PYTHONPATH).
                print(
                    f"{scene} {args.size}²: gathering {g:.1f} ({b['gather_seconds'] * 1e3:.1f} ms), obvhs occlusion {o:.1f} Mrays/s; "
                    f"gathering/obvhs {g / o:.2f}",
                    flush=True,
                )
                continue
            v, d, p = (
                b[k] / 1e6
                for k in (
                    "visibility_stage_rays_per_second",
                    "dial_occlusion_rays_per_second",
                    "packet_occlusion_rays_per_second",
                )
            )
            print(
                f"{scene} {args.size}²: gathering {g:.1f} ({b['gather_seconds'] * 1e3:.1f} ms, of which connections "
                f"{b['connect_seconds'] * 1e3:.1f} ms; visibility stage {v:.1f}), Dial occlusion {d:.1f}, in packets {p:.1f}, "
                f"obvhs occlusion {o:.1f} Mrays/s; gathering/obvhs {g / o:.2f}, visibility stage/obvhs {v / o:.2f}, "
                f"Dial/obvhs {d / o:.2f}, packets/obvhs {p / o:.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
