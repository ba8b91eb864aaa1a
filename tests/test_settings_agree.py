"""The core is the only home of a setting's default and limits (dial_core.settings()); the
add-on's scene properties, the CLI options and their help are made from one table
(addon/settings_table.py) with those defaults and limits. These tests fail when a property, a
CLI option and the core disagree on a default or a limit, when a tooltip or a help text writes
a default out instead of taking the core's, and when a row added to the table does not give a
property, an option, a session argument and a place in its panel by itself."""

import math
import re
import types

import bpy
import dial_core
import numpy as np
import pytest

import dial
from dial import cli, settings_table, ui
from dial.engine.settings import RenderSettings
from helpers import BLEND_DIR, ensure_registered
from test_binding import CAMERA, quad_scene

INT_MIN, INT_MAX = -(2**31), 2**31 - 1  # a Blender IntProperty is a C int
FLOAT_MAX = float(np.finfo(np.float32).max)  # a FloatProperty a C float
PROPERTY_TYPE = {"bool": "BOOLEAN", "int": "INT", "float": "FLOAT"}
SOME_FILE = f"{BLEND_DIR}/cornell_box.blend"


def scene_properties():
    ensure_registered()
    return bpy.types.Scene.bl_rna.properties["dial"].fixed_type.properties


def core_info(name):
    return next(s for s in dial_core.settings() if s["name"] == name)


def rows_with_options():
    return [row for row in settings_table.SETTINGS if row.option is not None]


def numeric_rows_with_options():
    return [row for row in rows_with_options() if core_info(row.name)["kind"] != "bool"]


def expected_limits(info):
    """The core's limits as a Blender property can hold them, worked out here with numpy
    (independently of settings_table.limits): inclusive (low, high)."""
    low, high = info["min"], info["max"]
    if info["kind"] == "int":
        high = int(high) - 1 if info["max_exclusive"] else int(high)
        return max(int(low), INT_MIN), min(high, INT_MAX)
    f32_low = np.float32(max(low, -FLOAT_MAX))
    if f32_low < low:
        f32_low = np.nextafter(f32_low, np.float32(np.inf))
    f32_high = np.float32(min(high, FLOAT_MAX))
    if f32_high > high or (info["max_exclusive"] and f32_high >= high):
        f32_high = np.nextafter(f32_high, np.float32(-np.inf))
    return float(f32_low), float(f32_high)


def parse(*options):
    return cli.build_parser().parse_args(["render", SOME_FILE, "-o", "x.npy", *options])


def check_property(prop, info):
    """The property's type and default are the core's, its hard limits the core's within what
    the property can hold."""
    assert prop.type == PROPERTY_TYPE[info["kind"]], (prop.type, info)
    if info["kind"] == "float":
        # Blender stores float properties in single precision, as the core does its own floats.
        assert prop.default == np.float32(info["default"]), (prop.default, info)
    else:
        assert prop.default == info["default"], (prop.default, info)
    if info["kind"] != "bool":
        assert (prop.hard_min, prop.hard_max) == expected_limits(info), (prop.hard_min, prop.hard_max, info)
        too_high = prop.hard_max >= info["max"] if info["max_exclusive"] else prop.hard_max > info["max"]
        assert prop.hard_min >= info["min"] and not too_high, (prop.hard_min, prop.hard_max, info)


def outside(value, kind, direction):
    """The next value past ``value`` (an int one further, a float the next double)."""
    return value + direction if kind == "int" else math.nextafter(value, direction * math.inf)


# ---------------------------------------------------------------------------
# The table and the core


def test_the_core_reports_every_setting_once_with_its_default_inside_its_limits():
    names = [s["name"] for s in dial_core.settings()]
    assert len(names) == len(set(names)) and len(names) >= 15
    for s in dial_core.settings():
        assert s["kind"] in ("bool", "int", "float"), s
        default = float(s["default"])
        assert s["min"] <= default and (default < s["max"] if s["max_exclusive"] else default <= s["max"]), s


def test_every_core_setting_has_a_row_or_is_named_as_not_exposed():
    """A new core setting fails here until it has its row in settings_table (or is left out on purpose)."""
    core = {s["name"] for s in dial_core.settings()}
    names = [row.name for row in settings_table.SETTINGS]
    assert len(names) == len(set(names)), names
    assert set(names) <= core, set(names) - core
    assert not set(names) & set(settings_table.NOT_EXPOSED)
    assert set(names) | set(settings_table.NOT_EXPOSED) == core, core - set(names) - set(settings_table.NOT_EXPOSED)
    attrs = [row.attr for row in settings_table.SETTINGS]
    assert len(attrs) == len(set(attrs)) and "integrator" not in attrs and "specular_threshold" not in attrs
    options = [row.option for row in rows_with_options()]
    assert len(options) == len(set(options)), options
    for row in settings_table.SETTINGS:
        assert row.panel in settings_table.PANELS + (None,), row
        assert row.cli_group in settings_table.CLI_GROUPS, row
        assert row.panel is None or row.prop is not None, row
        assert not {"default", "min", "max"} & set(row.ui), row  # the core's, never the row's


# ---------------------------------------------------------------------------
# Properties


@pytest.mark.parametrize("row", settings_table.property_rows(), ids=lambda row: row.name)
def test_a_scene_property_has_the_core_default_and_limits(row):
    prop = scene_properties()[row.attr]
    check_property(prop, core_info(row.name))
    assert prop.name == row.label


@pytest.mark.parametrize("row", settings_table.SETTINGS, ids=lambda row: row.name)
def test_tooltips_and_help_do_not_write_a_default_out(row):
    """A default in a tooltip or a help text is the core's, by {default}; a number equal to the
    default written into the text would not follow the core. (0 is left alone: it is the "off"
    or "none" of many settings, and the texts say so.)"""
    info = core_info(row.name)
    default = settings_table.format_value(info, settings_table.default_value(info))
    tooltip = row.tooltip() if callable(row.tooltip) else row.tooltip
    for text in (tooltip, row.help):
        if info["kind"] != "bool" and float(info["default"]) != 0.0:
            assert not re.search(rf"(?<![\w.]){re.escape(default)}(?![\w.])", text), (row.name, text)
    if "{default}" in tooltip and row.prop is not None:
        assert default in scene_properties()[row.attr].description


# ---------------------------------------------------------------------------
# CLI options


@pytest.mark.parametrize("row", rows_with_options(), ids=lambda row: row.name)
def test_a_cli_option_parses_to_the_core_type_and_is_left_out_by_default(row):
    info = core_info(row.name)
    assert getattr(parse(), row.attr) is None  # left out: the file's setting stays
    if info["kind"] == "bool":
        assert getattr(parse(row.option), row.attr) is True
        assert getattr(parse("--no-" + row.option[2:]), row.attr) is False
        return
    value = getattr(parse(row.option, "3"), row.attr)
    assert type(value) is {"int": int, "float": float}[info["kind"]] and value == 3


@pytest.mark.parametrize("row", rows_with_options(), ids=lambda row: row.name)
def test_a_cli_help_names_the_core_default(row):
    info = core_info(row.name)
    help_text = next(a.help for a in _render_actions(cli.build_parser()) if row.option in a.option_strings)
    assert "{default}" not in help_text
    if "{default}" in row.help:
        assert settings_table.format_value(info, settings_table.default_value(info)) in help_text, help_text


def _render_actions(parser):
    render = parser._subparsers._group_actions[0].choices["render"]
    return render._actions


def _other_default(info):
    """A value within the limits that is not the default (to see the help follow the core)."""
    if info["kind"] == "bool":
        return not info["default"]
    low, high = expected_limits(info)
    value = 7 if info["kind"] == "int" else 0.375
    if not low <= value <= high or value == info["default"]:
        value = low if info["default"] != low else high
    return value


def test_cli_help_follows_a_changed_core_default(monkeypatch):
    """With every core default changed, each help that names a default names the new one."""
    real = dial_core.settings()
    changed = [dict(s, default=_other_default(s)) for s in real]
    monkeypatch.setattr(dial_core, "settings", lambda: [dict(s) for s in changed])
    helps = {a.dest: a.help for a in _render_actions(cli.build_parser())}
    for row in rows_with_options():
        if "{default}" in row.help:
            info = next(s for s in changed if s["name"] == row.name)
            assert settings_table.format_value(info, info["default"]) in helps[row.attr], (row.name, helps[row.attr])


@pytest.mark.parametrize("row", numeric_rows_with_options(), ids=lambda row: row.name)
def test_a_cli_option_takes_what_the_property_and_the_core_take(clean_scene, row):
    """The CLI accepts exactly the property's range, which is the core's within Blender's: its
    ends are accepted, held by the property without clamping and accepted by a core session;
    one step past either end is refused with the option's name."""
    info = core_info(row.name)
    low, high = expected_limits(info)
    core_scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    for value in (low, high):
        text = str(value) if info["kind"] == "int" else repr(value)
        args = parse(f"{row.option}={text}")
        cli.validate(args)
        halt = {"time_limit": 1.0}  # max_passes=0 alone has no halt condition
        # The core also bounds the light paths of all VPL sets together (vpl_paths × vpl_sets
        # at most 2^20, `test_vpl_paths_and_sets_are_bounded_together`): each one's ends are
        # taken with the other at 1.
        jointly = {"vpl_paths": "vpl_sets", "vpl_sets": "vpl_paths"}
        other = {jointly[row.name]: 1} if row.name in jointly else {}
        dial_core.Session(core_scene, 4, 4, **{**halt, **other, row.name: getattr(args, row.attr)})  # not started
        if row.prop is not None:
            cli.apply_overrides(clean_scene, args, None)
            held = getattr(clean_scene.dial, row.attr)
            assert held == (value if info["kind"] == "int" else np.float32(value)), (row.name, value, held)
    for value, direction in ((low, -1), (high, 1)):
        beyond = outside(value, info["kind"], direction)
        text = str(beyond) if info["kind"] == "int" else repr(beyond)
        with pytest.raises(cli.UsageError, match=re.escape(row.option) + " must be"):
            cli.validate(parse(f"{row.option}={text}"))
    if info["kind"] == "float":
        with pytest.raises(cli.UsageError, match="must be a finite number"):
            cli.validate(parse(row.option, "nan"))


def test_options_left_out_keep_the_files_settings(clean_scene):
    dial = clean_scene.dial
    dial.vpl_paths, dial.passes, dial.culling, dial.clamp_distance = 5, 9, False, 0.25
    cli.apply_overrides(clean_scene, parse("--photons-per-pixel", "12"), None)
    assert (dial.vpl_paths, dial.passes, dial.culling, dial.photons_per_pixel) == (5, 9, False, 12)
    assert dial.clamp_distance == pytest.approx(0.25)


# ---------------------------------------------------------------------------
# Sessions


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


def test_render_settings_pass_every_row_to_the_session_under_the_core_name(clean_scene):
    arguments = RenderSettings.from_scene(clean_scene).session_arguments()
    names = {row.name for row in settings_table.SETTINGS} - {"max_passes"}  # run_session decides the passes
    assert set(arguments) == names | {"integrator"}
    for name in names:
        assert arguments[name] == pytest.approx(core_info(name)["default"]), name
    assert RenderSettings() == RenderSettings.from_scene(clean_scene).replace(specular_threshold=None)


def test_the_specular_threshold_starts_from_the_cores():
    """Not a session setting (the core's Scene takes it), but its default is the core's too."""
    threshold = dial_core.SPECULAR_THRESHOLD
    prop = scene_properties()["specular_threshold"]
    assert prop.default == np.float32(threshold) and prop.hard_min == 0.0 and prop.hard_max < 1.0
    assert f"default {threshold:g}" in prop.description
    help_text = next(a.help for a in _render_actions(cli.build_parser()) if a.dest == "specular_threshold")
    assert f"paper: {threshold:g}" in help_text


# ---------------------------------------------------------------------------
# A new row


FAKE_CORE = [
    dict(name="fake_count", kind="int", default=7, min=2, max=99, max_exclusive=False),
    dict(name="fake_ratio", kind="float", default=0.25, min=0.0, max=1.0, max_exclusive=True),
    dict(name="fake_toggle", kind="bool", default=True, min=0.0, max=1.0, max_exclusive=False),
]
FAKE_ROWS = (
    settings_table.Setting(
        "fake_count",
        prop="fake_knob",
        label="Fake Knob",
        tooltip="A knob (default {default})",
        help="a knob (default {default})",
        panel="light_transport",
        cli_group="dial",
        ui=dict(soft_max=50),
    ),
    settings_table.Setting(
        "fake_ratio", label="Fake Ratio", tooltip="A ratio", help="a ratio (paper: {default})", panel="sampling"
    ),
    settings_table.Setting(
        "fake_toggle", label="Fake Toggle", tooltip="A toggle", help="a toggle (paper: {default})", panel="passes"
    ),
)


@pytest.fixture
def added_settings():
    """The core reports three more settings and the table has their rows; the add-on registers again."""
    real = dial_core.settings
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(dial_core, "settings", lambda: real() + [dict(s) for s in FAKE_CORE])
        patch.setattr(settings_table, "SETTINGS", settings_table.SETTINGS + FAKE_ROWS)
        dial.unregister()
        try:
            dial.register()
            yield
        finally:
            dial.unregister()
    dial.register()


def test_a_new_row_makes_a_property_an_option_a_session_argument_and_a_panel_entry(added_settings, clean_scene):
    properties = scene_properties()
    for row, info in zip(FAKE_ROWS, FAKE_CORE):
        check_property(properties[row.attr], info)
    assert properties["fake_knob"].description == "A knob (default 7)" and properties["fake_knob"].soft_max == 50
    assert properties["fake_ratio"].hard_max == np.nextafter(np.float32(1.0), np.float32(0.0))

    args = parse("--fake-knob", "5", "--fake-ratio", "0.5", "--no-fake-toggle")
    assert (args.fake_knob, args.fake_ratio, args.fake_toggle) == (5, 0.5, False)
    helps = {a.dest: a.help for a in _render_actions(cli.build_parser())}
    assert (helps["fake_knob"], helps["fake_ratio"], helps["fake_toggle"]) == (
        "a knob (default 7)",
        "a ratio (paper: 0.25)",
        "a toggle (paper: on)",
    )
    cli.validate(args)
    with pytest.raises(cli.UsageError, match="--fake-knob must be between 2 and 99"):
        cli.validate(parse("--fake-knob", "1"))
    with pytest.raises(cli.UsageError, match=re.escape("--fake-ratio must be in [0, 1)")):
        cli.validate(parse("--fake-ratio", "1.0"))

    assert (clean_scene.dial.fake_knob, clean_scene.dial.fake_toggle) == (7, True)
    cli.apply_overrides(clean_scene, args, None)
    dial_settings = clean_scene.dial
    assert (dial_settings.fake_knob, dial_settings.fake_ratio, dial_settings.fake_toggle) == (5, 0.5, False)
    cli.apply_overrides(clean_scene, parse("--fake-ratio", "0.125"), None)
    assert (dial_settings.fake_knob, dial_settings.fake_ratio) == (5, 0.125)  # left out: kept

    settings = RenderSettings.from_scene(clean_scene)
    assert (settings.fake_knob, settings.fake_ratio, settings.fake_toggle) == (5, 0.125, False)
    arguments = settings.session_arguments()
    assert (arguments["fake_count"], arguments["fake_ratio"], arguments["fake_toggle"]) == (5, 0.125, False)
    assert RenderSettings().fake_knob == 7

    for panel, name in (
        (ui.RENDER_PT_dial_light_transport, "fake_knob"),
        (ui.RENDER_PT_dial_sampling, "fake_ratio"),
        (ui.VIEWLAYER_PT_dial_passes, "fake_toggle"),
    ):
        drawn = _drawn_properties(panel, clean_scene)
        assert drawn[-1] == name and drawn.count(name) == 1, (panel, drawn)


# ---------------------------------------------------------------------------
# Panels


class _Layout:
    def __init__(self, log):
        self.log = log

    def column(self, **_kwargs):
        return _Layout(self.log)

    row = column

    def prop(self, _data, name, **_kwargs):
        self.log.append(name)

    def label(self, **_kwargs):
        pass


def _drawn_properties(panel, scene):
    log = []
    panel.draw(types.SimpleNamespace(layout=_Layout(log)), types.SimpleNamespace(scene=scene, engine="DIAL"))
    return log


@pytest.mark.parametrize("key", settings_table.PANELS)
def test_each_panel_draws_its_rows_once(clean_scene, key):
    (panel,) = [cls for cls in vars(ui).values() if isinstance(cls, type) and getattr(cls, "SETTINGS_PANEL", 0) == key]
    drawn = _drawn_properties(panel, clean_scene)
    for row in settings_table.property_rows():
        assert drawn.count(row.attr) == (1 if row.panel == key else 0), (key, row.attr, drawn)
    assert set(panel.LAID_OUT) <= {row.attr for row in settings_table.property_rows() if row.panel == key}


def test_vpl_paths_and_sets_are_bounded_together():
    """Each VPL set traces vpl_paths light paths a pass: the core refuses more than 2^20 of
    them in all (their VPLs would outgrow the memory), with a message naming both settings."""
    info = {s["name"]: s for s in dial_core.settings()}
    core_scene = dial_core.Scene(*quad_scene(), camera=CAMERA)
    most = info["vpl_paths"]["max"]
    dial_core.Session(core_scene, 4, 4, time_limit=1.0, vpl_paths=most // 16, vpl_sets=16)
    with pytest.raises(dial_core.InvalidSettingsError, match="VPL paths × VPL sets"):
        dial_core.Session(core_scene, 4, 4, time_limit=1.0, vpl_paths=most // 16 + 1, vpl_sets=16)
