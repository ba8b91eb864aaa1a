"""The render settings the add-on exposes, one row each: the add-on's only list of them.

A row names a core setting (``dial_core.settings()``, rust/dial/src/settings.rs) and says how
the add-on shows it: the scene property that stores it, its UI label and tooltip, the panel
that draws it, its ``dial render`` option and help. Defaults and hard limits are never written
here: they are read from the core when the add-on registers its properties and when the CLI
builds its parser. ``{default}`` in a tooltip or a help text is the core's default.

From this table (and nothing else):
- properties.py makes ``scene.dial.<prop>`` (core default; hard limits the core's, within
  what a Blender property holds: 32-bit ints, single-precision floats);
- cli.py makes the option, checks a given value against the same limits, and sets the
  property only when the option is given;
- engine/settings.py reads the property into RenderSettings and passes it to
  ``dial_core.Session`` under the core's name;
- ui.py draws the property in the row's panel (at the end, unless the panel lays it out).

A new core setting: its row here. Settings that are not the core's session settings (the
integrator, the scene's specular threshold, the material's Abbe number) are in properties.py.
"""

import math
import struct
from dataclasses import dataclass, field

# What a Blender property can hold: IntProperty is a C int, FloatProperty a C float.
INT_MIN, INT_MAX = -(2**31), 2**31 - 1
FLOAT_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]  # 3.4028234663852886e38

PANELS = ("sampling", "light_paths", "light_transport", "passes")  # ui.py's Dial panels
CLI_GROUPS = ("render", "dial")  # dial render's general options, the dial integrator's


@dataclass(frozen=True)
class Setting:
    name: str  # the core's name: dial_core.settings(), dial_core.Session keyword
    label: str  # the property's UI name
    tooltip: object  # its description (a str, or a function returning one); may hold {default}
    help: str  # the CLI option's help; may hold {default}
    prop: str | None = ""  # the scene.dial property ("": the core's name; None: no property)
    flag: str | None = ""  # the CLI option ("": --prop-with-dashes; None: no option)
    metavar: str = "N"  # the CLI option's value (int and float settings)
    panel: str | None = None  # the Dial panel (PANELS) that draws the property, None: none
    cli_group: str = "render"  # CLI_GROUPS
    ui: dict = field(default_factory=dict)  # UI-only property options: soft_min, soft_max, step, precision, unit...
    updates_render_passes: bool = False  # changing it changes the render passes Dial registers

    @property
    def attr(self):
        """The scene property's name, the CLI option's dest and RenderSettings' attribute."""
        return self.prop if self.prop else self.name

    @property
    def option(self):
        """The CLI option ("--passes"), or None."""
        if self.flag is None:
            return None
        return self.flag or "--" + self.attr.replace("_", "-")


def _technique_passes_tooltip():
    from .properties import TECHNIQUE_PASSES

    return (
        "With the Dial integrator, add a render pass per light transport technique: "
        + ", ".join(f"{name} ({what.split(':')[0]})" for _id, name, what in TECHNIQUE_PASSES)
        + ". Their sum is the Combined pass"
    )


SETTINGS = (
    Setting(
        "max_passes",
        prop="passes",
        label="Passes",
        tooltip="Number of progressive passes to render; 0 renders until stopped or the time limit",
        help="number of passes (0 = no pass limit)",
        panel="sampling",
        ui=dict(soft_max=4096),
    ),
    Setting(
        "time_limit",
        label="Time Limit",
        tooltip="Stop after this many seconds; 0 means no time limit",
        help="time limit in seconds (0 = none)",
        metavar="S",
        panel="sampling",
        ui=dict(subtype="TIME_ABSOLUTE", unit="TIME_ABSOLUTE"),
    ),
    Setting(
        "noise_target",
        label="Noise Target",
        tooltip=(
            "Stop once the estimated noise, the image's squared error relative to its mean square "
            "(from the spread of all the passes), is below this; 0 = no target. The "
            "estimate measures noise, not the small bias of the Dial integrator's approximations"
        ),
        help="stop once the estimated noise (squared error relative to the image's mean square) is below E",
        metavar="E",
        panel="sampling",
        ui=dict(soft_max=0.1, precision=4),
    ),
    Setting(
        "seed",
        label="Seed",
        tooltip="Seed of the random number generator",
        help="random seed",
        metavar="K",
        panel="sampling",
    ),
    Setting(
        "stratified",
        label="Stratified Sampling",
        tooltip=(
            "Draw the passes' pixel, lens, light and BSDF samples from scrambled Sobol sequences "
            "(quasi-Monte Carlo, as Cycles' Sobol-Burley), so that successive passes fill them evenly: "
            "less noise after the same passes. The noise estimate then overstates the remaining noise. "
            "Off: independent random passes"
        ),
        help="stratified (quasi-Monte Carlo) samples (default {default}); off: independent random passes",
        panel="sampling",
    ),
    Setting(
        "max_bounces",
        label="Max Bounces",
        tooltip="Maximum number of scattering events along a light path",
        help="maximum number of scattering events along a light path",
        panel="light_paths",
        ui=dict(soft_max=128),
    ),
    Setting(
        "threads",  # Blender's Performance panel holds it: scene.render.threads (cli.py, engine/settings.py)
        prop=None,
        label="Threads",
        tooltip="",
        help="render threads (default: all cores)",
    ),
    # --- Light transport of the dial integrator (the core's defaults are the paper's) ----------
    Setting(
        "vpl_paths",
        label="VPL Paths",
        tooltip="Light paths traced per pass to place virtual point lights (VPLs) in the scene",
        help="VPL light paths per pass (paper: {default})",
        panel="light_transport",
        cli_group="dial",
        ui=dict(soft_min=1, soft_max=256),
    ),
    Setting(
        "vpl_sets",
        label="Interleaved VPL Sets",
        tooltip=(
            "Independent sets of VPL light paths traced per pass; each pixel gathers from one of "
            "them, so neighbouring pixels see different VPLs and the VPLs' error is fine grain "
            "instead of splotches. Light paths cost this many times as much; gathering costs the same"
        ),
        help="interleaved VPL sets per pass, each pixel gathering from one (default {default})",
        panel="light_transport",
        cli_group="dial",
        ui=dict(soft_min=1, soft_max=64),
    ),
    Setting(
        "photons_per_pixel",
        label="Caustic Photons per Pixel",
        tooltip=(
            "Photons shot per pass, per pixel of the image, from the primary VPLs towards specular "
            "surfaces for the caustic histograms (at 256 x 256, one per pixel is 65 536 a pass); used "
            "only when the scene has specular surfaces. 0 disables caustics"
        ),
        help="caustic photons per pass per pixel of the image (default {default}; 0 = no caustics)",
        metavar="F",
        panel="light_transport",
        cli_group="dial",
        ui=dict(soft_max=16.0, precision=2, step=10),
    ),
    Setting(
        "caustic_radius_alpha",
        label="Caustic Radius Alpha",
        tooltip=(
            "Progressive photon mapping's alpha: each pass gathers caustic photons within a radius "
            "that shrinks with the pass count from half a pixel's footprint (its square as the pass "
            "count to the power alpha minus one), so caustics sharpen to the converged image as passes grow, at some noise. At the maximum the radius "
            "stays fixed (a blur of about a pixel that stays)"
        ),
        help="progressive photon mapping's alpha for the caustic bins' radius (default {default}; the maximum keeps it fixed)",
        metavar="A",
        panel="light_transport",
        cli_group="dial",
        ui=dict(soft_min=0.5, precision=3, step=1),
    ),
    Setting(
        "clamp_distance",
        label="Clamp Distance",
        tooltip=(
            "Geometry-term clamp between a surface and a VPL, as a fraction of the scene size (the radius "
            "of the scene's bounding sphere): closer than this, the geometry term is held at "
            "1/distance^2 to avoid bright splotches. 0 disables clamping"
        ),
        help="geometry-term clamp distance as a fraction of the scene's bounding radius (default {default}; 0 = none)",
        metavar="F",
        panel="light_transport",
        cli_group="dial",
        ui=dict(soft_max=0.5, precision=3, step=0.1),
    ),
    Setting(
        "bias_compensation",
        label="Bias Compensation",
        tooltip=(
            "Add back the light removed by the geometry-term clamp (Kollig and Keller's compensation): "
            "without it corners and contact shadows stay darker than they are, for somewhat faster passes"
        ),
        help="compensate the clamp (default {default}; the paper's: off)",
        panel="light_transport",
        cli_group="dial",
    ),
    Setting(
        "culling",
        label="Stochastic VPL Culling",
        tooltip=(
            "Drop most of the VPLs that none of 256 sample points of the image can see (the kept "
            "ones are reweighted, so no bias): fewer shadow rays where light cannot reach the camera"
        ),
        help="stochastic VPL culling (paper: {default})",
        panel="light_transport",
        cli_group="dial",
    ),
    Setting(
        "projection_maps",
        label="Projection Maps",
        tooltip="Aim caustic photons only at the directions of specular surfaces instead of the whole sphere",
        help="aim caustic photons at specular surfaces (paper: {default})",
        panel="light_transport",
        cli_group="dial",
    ),
    Setting(
        "indirect_caustic_depth",
        flag="--indirect-caustics",
        label="Indirect Caustics",
        tooltip=(
            "Also send caustic photons from the VPLs of light paths up to this depth (caustics of "
            "indirect light, EDS+D+L: a room lit through glass or mirrors). 0 leaves them out, as the "
            "paper does, for faster passes and a darker image where such light matters"
        ),
        help="caustic photons also from VPLs of light depth up to DEPTH (default {default}; 0 = off, the paper's)",
        metavar="DEPTH",
        panel="light_transport",
        cli_group="dial",
        ui=dict(soft_max=16),
    ),
    Setting(
        "next_event_direct",
        flag="--per-pixel-direct",
        label="Per-Pixel Direct Light",
        tooltip=(
            "Light surfaces seen by the camera directly from the lamps with a light sample and a BSDF "
            "sample per pixel, as a path tracer does. Off: from the pass's primary VPLs, which every "
            "pixel shares (the paper's), slower to a clean image"
        ),
        help="direct light by a light and a BSDF sample per pixel (default {default}; the paper's: off)",
        panel="light_transport",
        cli_group="dial",
    ),
    # --- Render passes --------------------------------------------------------------------
    Setting(
        "technique_passes",
        label="Technique Passes",
        tooltip=_technique_passes_tooltip,
        help="also write a pass per technique (direct, vpl, specular, caustic; they sum to the image): "
        "OUT.TECHNIQUE.npy files beside OUT.npy, or layers of a multilayer OUT.exr",
        panel="passes",
        cli_group="dial",
        updates_render_passes=True,
    ),
)

# Core settings the add-on leaves at the core's default (neither a property nor an option).
NOT_EXPOSED = ("shadow_roulette",)


def rows():
    """The table (a function, so that tests can stand in another)."""
    return SETTINGS


def property_rows():
    """Rows stored as scene.dial properties."""
    return [row for row in rows() if row.prop is not None]


def option_rows(group=None):
    """Rows with a CLI option (of ``group`` when given)."""
    return [row for row in rows() if row.option is not None and group in (None, row.cli_group)]


def core_settings():
    """{name: the core's dict (kind, default, min, max, max_exclusive)} from dial_core.settings()."""
    from .engine.core import import_core

    return {info["name"]: info for info in import_core().settings()}


def core_info(row, core=None):
    """The core's dict for ``row``; KeyError naming the row if the core has no such setting."""
    core = core_settings() if core is None else core
    if row.name not in core:
        raise KeyError(f"the settings table names {row.name!r}, which dial_core.settings() does not have")
    return core[row.name]


def default_value(info):
    """The core's default as a Python bool, int or float."""
    return {"bool": bool, "int": int, "float": float}[info["kind"]](info["default"])


def format_value(info, value):
    """How tooltips and help texts write a value of this setting: on/off, 16, 0.1."""
    if info["kind"] == "bool":
        return "on" if value else "off"
    if info["kind"] == "int":
        return str(int(value))
    return f"{float(value):g}"


def describe(text, info):
    """A tooltip or help text with {default} replaced by the core's default."""
    if callable(text):
        text = text()
    return text.replace("{default}", format_value(info, default_value(info)))


def _float32_inside(value, towards):
    """The single-precision float closest to ``value`` that is not beyond it (away from ``towards``)."""
    value = max(-FLOAT_MAX, min(FLOAT_MAX, value))
    rounded = struct.unpack("<f", struct.pack("<f", value))[0]
    if (rounded - value) * (towards - value) < 0:  # rounding moved it outside: one step back in
        rounded = _float32_step(rounded, towards)
    return rounded


def _float32_step(value, towards):
    """The next single-precision float after ``value`` in the direction of ``towards``."""
    bits = struct.unpack("<i", struct.pack("<f", value))[0]
    up = towards > value
    if value == 0.0:
        bits = 1 if up else -(2**31) + 1
    elif (value > 0) == up:
        bits += 1
    else:
        bits -= 1
    return struct.unpack("<f", struct.pack("<i", bits))[0]


@dataclass(frozen=True)
class Limits:
    """A setting's hard limits as a Blender property holds them (both inclusive). A side is
    bounded when its limit lies inside what the property can store; an unbounded side is only
    the end of the property's range (the core's limit there is the end of its own type).
    ``excluded``: the core's maximum when the core excludes it (``max`` is the value below it)."""

    min: float
    max: float
    bounded_below: bool
    bounded_above: bool
    excluded: float | None = None

    def problem(self, value):
        """Why ``value`` is refused ("must be ..."), or None when it is within the limits."""
        if isinstance(value, float) and not math.isfinite(value):
            return "must be a finite number"
        if self.min <= value <= self.max:
            return None
        low, high = _number(self.min), _number(self.max)
        if self.excluded is not None:
            return f"must be in [{low}, {_number(self.excluded)})" if self.bounded_below else f"must be below {high}"
        if self.bounded_below and self.bounded_above:
            return f"must be between {low} and {high}"
        if value < self.min:
            return f"must be {low} or more"
        return f"must be at most {high}"


def _number(value):
    return str(int(value)) if float(value).is_integer() and abs(value) < 2**63 else f"{value:g}"


def limits(info):
    """The hard limits of the property (and the CLI option) of an int or float core setting:
    the core's, within a 32-bit int or a single-precision float; an excluded maximum becomes
    the largest value below it."""
    low, high, exclusive = info["min"], info["max"], info["max_exclusive"]
    excluded = high if exclusive else None
    if info["kind"] == "int":
        low, high = int(low), int(high) - (1 if exclusive else 0)
        return Limits(max(low, INT_MIN), min(high, INT_MAX), low > INT_MIN, high < INT_MAX, excluded)
    low, high = float(low), float(high)
    prop_low = _float32_inside(low, towards=high)
    prop_high = _float32_inside(high, towards=low)
    if exclusive and prop_high >= high:
        prop_high = _float32_step(prop_high, low)
    return Limits(prop_low, prop_high, low > -FLOAT_MAX, high < FLOAT_MAX, excluded)
