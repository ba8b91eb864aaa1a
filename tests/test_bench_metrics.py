"""The benchmark's own arithmetic (bench/metrics.py): the relMSE, a reference's noise from its
halves, and the time to reach an error, on inputs whose answers are known."""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "bench"))
import metrics  # noqa: E402


def test_rel_mse_is_the_issue_formula():
    r = np.full((4, 4, 3), 0.3, np.float32)
    x = r + 0.1
    assert metrics.rel_mse(x, r) == pytest.approx(0.01 / (0.09 + 0.01), rel=1e-5)
    assert metrics.rel_mse(r, r) == 0.0


def test_reference_noise_from_halves_matches_the_mean_of_the_halves():
    # Two independent noisy halves of a known image: a quarter of their mutual relMSE must
    # be the relMSE of their mean against the truth (within the scatter of 3·10^5 values).
    rng = np.random.default_rng(1)
    truth = np.full((100, 100, 3), 0.5)
    halves = [truth + rng.normal(0.0, 0.05, truth.shape) for _ in range(2)]
    estimate = metrics.reference_noise(*halves)
    actual = metrics.rel_mse(0.5 * (halves[0] + halves[1]), truth)
    assert estimate == pytest.approx(actual, rel=0.02)


def test_time_to_reach_interpolates_log_log():
    # error = 1/t exactly: log–log interpolation is exact.
    points = [(t, 1.0 / t) for t in (1.0, 2.0, 4.0, 8.0)]
    assert metrics.time_to_reach(points, 1.0 / 3.0) == pytest.approx(3.0, rel=1e-9)
    assert metrics.time_to_reach(points, 2.0) == 1.0  # reached by the first point already
    assert metrics.time_to_reach(points, 0.01) is None
    assert metrics.extrapolated_time(points, 0.01) == pytest.approx(100.0)
    # A plateau before the drop: the bracket is the last two points, not the first.
    f = math.log(0.3 / 0.5) / math.log(0.2 / 0.5)
    assert metrics.time_to_reach([(1.0, 0.5), (2.0, 0.5), (4.0, 0.2)], 0.3) == pytest.approx(2.0 ** (1.0 + f), rel=1e-9)


def test_the_report_takes_a_merge_of_runs_from_before_and_after_the_split_visibility_timings():
    # A results.json that merges a run from before the benchmark split gathering's timings
    # (2ebcab8's: no visibility stage, no packet timing) with a later one once crashed the doc
    # writer on the older scenes. Each scene's visibility line must say what its own run
    # measured: the committed results, with the first scene made an older run's.
    import json
    import report

    path = os.path.join(os.path.dirname(__file__), "..", "docs", "benchmarks", "results.json")
    results = json.load(open(path))
    split_keys = (
        "visibility_stage_rays_per_second",
        "connect_seconds",
        "packet_occlusion_seconds",
        "packet_occlusion_rays_per_second",
    )
    older = results["scenes"][0]
    older["visibility"] = {k: v for k, v in older["visibility"].items() if k not in split_keys}
    kinds = {"visibility_stage_rays_per_second" in r["visibility"] for r in results["scenes"] if "visibility" in r}
    assert kinds == {True, False}, "the committed results have no scene with the split timings to merge with"
    text = "\n".join(report.generated_section(results))
    for r in results["scenes"]:
        section = text.split(f"### {r['scene']}\n", 1)[1].split("\n### ", 1)[0]
        assert ("visibility stage" in section) == ("visibility_stage_rays_per_second" in r["visibility"]), r["scene"]


def test_a_merge_of_runs_on_two_machines_names_both():
    import run

    machine = {"commit": "a", "cpu": "Xeon", "cores": 2, "python": "3.11", "blender": "5.0.1", "date": "d"}
    old = {
        "machine": machine,
        "command": "bench/bench --doc",
        "seconds": 10.0,
        "scenes": [{"scene": "x"}, {"scene": "y"}],
    }
    new = {
        "machine": dict(machine, commit="b", cpu="EPYC"),
        "command": "bench/bench --doc --merge --scenes y",
        "seconds": 2.0,
        "scenes": [{"scene": "y", "new": True}],
    }
    merged = run.merged(old, new)
    assert merged["machine"]["cpu"] == "Xeon (then EPYC)" and merged["machine"]["commit"] == "a (then b)"
    assert [s["scene"] for s in merged["scenes"]] == ["x", "y"] and merged["scenes"][1]["new"]
    assert run.merged(old, dict(new, machine=dict(new["machine"], cpu="Xeon")))["machine"]["cpu"] == "Xeon"
