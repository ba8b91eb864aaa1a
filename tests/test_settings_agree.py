"""The core is the only home of a setting's default and limits (dial_core.settings()): the
add-on's scene properties must start from the same default and never allow a value the core
refuses. The properties are still written by hand (issue 14 item 1: generating them and the
CLI's options from one table is the next step); until then this test is what keeps them in step."""

import bpy
import dial_core
import numpy as np
import pytest

from helpers import ensure_registered
from test_binding import CAMERA, quad_scene

# Core setting name -> the scene property that holds it (same name unless listed).
PROPERTY_OF = {"max_passes": "passes"}
# Settings only the CLI or the session sets (Blender's Performance panel holds the threads).
NOT_A_PROPERTY = {"threads", "shadow_roulette"}


def scene_properties():
    ensure_registered()
    return bpy.types.Scene.bl_rna.properties["dial"].fixed_type.properties


def core_settings():
    return [s for s in dial_core.settings() if s["name"] not in NOT_A_PROPERTY]


def test_the_core_reports_every_setting_once_with_its_default_inside_its_limits():
    names = [s["name"] for s in dial_core.settings()]
    assert len(names) == len(set(names)) and len(names) >= 15
    for s in dial_core.settings():
        assert s["kind"] in ("bool", "int", "float"), s
        default = float(s["default"])
        assert s["min"] <= default and (default < s["max"] if s["max_exclusive"] else default <= s["max"]), s


@pytest.mark.parametrize("setting", core_settings(), ids=lambda s: s["name"])
def test_a_scene_property_starts_from_the_core_default_within_the_core_limits(setting):
    prop = scene_properties()[PROPERTY_OF.get(setting["name"], setting["name"])]
    if setting["kind"] == "float":
        # Blender stores float properties in single precision, as the core does its own floats.
        assert prop.default == np.float32(setting["default"]), (prop.default, setting)
    else:
        assert prop.default == setting["default"], (prop.default, setting)
    if setting["kind"] != "bool":
        assert prop.hard_min >= setting["min"], (prop.hard_min, setting)
        too_high = prop.hard_max >= setting["max"] if setting["max_exclusive"] else prop.hard_max > setting["max"]
        assert not too_high, (prop.hard_max, setting)


def test_a_session_starts_from_the_core_defaults():
    """A Session given no settings renders as one given every core default by name."""
    scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    images = []
    for kwargs in ({}, {s["name"]: s["default"] for s in dial_core.settings()}):
        session = dial_core.Session(scene, 8, 8, **{**kwargs, "max_passes": 2})
        session.start()
        session.wait()
        images.append(session.image())
    np.testing.assert_array_equal(images[0], images[1])
