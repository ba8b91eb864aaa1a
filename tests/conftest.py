"""Fixtures of the headless-bpy add-on tests.

The add-on (package ``dial``, source addon/) is registered once per session in this
process's bpy. Tests that build scenes take ``clean_scene`` (factory settings, empty
scene, engine DIAL) or ``startup_scene`` (the factory startup cube); tests of the sample
scenes take ``open_blend`` and call it with a scene name. ``render_dial`` and the other
helpers live in helpers.py (``from helpers import render_dial``) and are re-exported here.
"""

import os
import sys

TESTS = os.path.dirname(os.path.abspath(__file__))
if TESTS not in sys.path:
    sys.path.insert(0, TESTS)  # helpers.py and cycles_reference.py import as top-level modules
BLEND_SCENES = os.path.join(TESTS, "..", "blend_scenes")
if BLEND_SCENES not in sys.path:
    sys.path.insert(0, BLEND_SCENES)  # the scene builders (corpus_scenes.py, ...)

import bpy  # noqa: E402,F401  (first: the add-on imports bpy at import time)
import pytest  # noqa: E402

import helpers  # noqa: E402
from helpers import open_blend as _open_blend  # noqa: E402
from helpers import render_dial, render_outcome  # noqa: E402,F401  (re-exported for other test modules)


@pytest.fixture(scope="session", autouse=True)
def dial_addon():
    """The add-on module ``dial``, registered in this bpy process for the whole session."""
    import dial

    helpers.ensure_registered()
    return dial


@pytest.fixture
def clean_scene(dial_addon):
    """A factory-clean, empty scene (no objects, no world) with the render engine DIAL."""
    scene = helpers.factory_empty_scene()
    yield scene


@pytest.fixture
def startup_scene(dial_addon):
    """Blender's factory startup scene (Cube, Light, Camera) with the render engine DIAL."""
    scene = helpers.factory_startup_scene()
    yield scene


@pytest.fixture
def open_blend(dial_addon):
    """``open_blend(name)``: opens blend_scenes/NAME.blend and returns its active scene."""
    return _open_blend
