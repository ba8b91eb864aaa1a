"""What a render is asked to do: the session's settings from ``scene.dial``, the pixels it
covers (frame and render border), the views it makes, and whether it fits in memory."""

from dataclasses import dataclass

from .. import settings_table
from ..properties import DEFAULT_INTEGRATOR, TECHNIQUE_INTEGRATORS
from .core import import_core


class RenderSettings:
    """What a render asks for: the integrator, the scene's specular threshold (None: the core's,
    dial_core.SPECULAR_THRESHOLD), and every core setting of settings_table by its attribute (the scene property's name: ``passes`` holds
    the core's ``max_passes``; ``threads``, 0 for all cores, is Blender's). A setting not given
    is the core's default. ``technique_passes`` reaches the core only with the dial integrator.

        RenderSettings(integrator="path", passes=16, seed=3)
        RenderSettings.from_scene(scene)
    """

    def __init__(self, integrator=DEFAULT_INTEGRATOR, specular_threshold=None, **values):
        known = {row.attr for row in settings_table.rows()}
        unknown = sorted(set(values) - known)
        if unknown:
            raise TypeError(f"RenderSettings has no setting {', '.join(unknown)} (known: {', '.join(sorted(known))})")
        self.integrator = integrator
        self.specular_threshold = specular_threshold
        self.values = dict(values)

    def __getattr__(self, name):  # only for names that are not instance attributes: the settings
        values = self.__dict__.get("values", {})
        if name in values:
            return values[name]
        for row in settings_table.rows():
            if row.attr == name:
                return settings_table.default_value(settings_table.core_info(row))
        raise AttributeError(f"RenderSettings has no attribute {name!r}")

    def replace(self, **changes):
        """A copy with ``changes`` (the integrator, the specular threshold or settings)."""
        fields = dict(self.values, integrator=self.integrator, specular_threshold=self.specular_threshold)
        return RenderSettings(**{**fields, **changes})

    def __eq__(self, other):
        return isinstance(other, RenderSettings) and self._fields() == other._fields()

    def __repr__(self):
        return f"RenderSettings({', '.join(f'{key}={value!r}' for key, value in self._fields().items())})"

    def _fields(self):
        fields = dict(integrator=self.integrator, specular_threshold=self.specular_threshold)
        fields.update((row.attr, getattr(self, row.attr)) for row in settings_table.rows())
        return fields

    @classmethod
    def from_scene(cls, scene):
        dial = scene.dial
        cast = {"bool": bool, "int": int, "float": float}
        core = settings_table.core_settings()
        values = {
            row.attr: cast[settings_table.core_info(row, core)["kind"]](getattr(dial, row.attr))
            for row in settings_table.property_rows()
        }
        values["threads"] = int(scene.render.threads) if scene.render.threads_mode == "FIXED" else 0
        values["technique_passes"] = uses_technique_passes(scene)
        return cls(integrator=dial.integrator, specular_threshold=float(dial.specular_threshold), **values)

    def session_arguments(self):
        """Keyword arguments of dial_core.Session after (scene, width, height): the integrator and
        every setting of the table by the core's name, max_passes aside (run_session decides it)."""
        arguments = {row.name: getattr(self, row.attr) for row in settings_table.rows() if row.name != "max_passes"}
        arguments["technique_passes"] = bool(arguments["technique_passes"]) and self.integrator in TECHNIQUE_INTEGRATORS
        return dict(integrator=self.integrator, **arguments)

    def has_halt_condition(self):
        return self.passes > 0 or self.time_limit > 0.0 or self.noise_target > 0.0


def uses_technique_passes(scene):
    """Whether renders of ``scene`` have Dial's per-technique passes (the dial integrator only)."""
    dial = scene.dial
    return bool(dial.technique_passes) and dial.integrator in TECHNIQUE_INTEGRATORS


def render_resolution(scene):
    """Render size in pixels, resolution percentage applied (as Blender computes it)."""
    render = scene.render
    percentage = render.resolution_percentage
    width = max(1, render.resolution_x * percentage // 100)
    height = max(1, render.resolution_y * percentage // 100)
    return width, height


@dataclass
class RenderFrame:
    """The pixels a render covers: Blender's frame, or with a render border the window of it
    that Blender's render result holds (x, y_top: its top-left pixel, y from the top)."""

    full_width: int
    full_height: int
    x: int
    y_top: int
    width: int
    height: int

    @classmethod
    def from_scene(cls, scene):
        full_width, full_height = render_resolution(scene)
        render = scene.render
        if not render.use_border:
            return cls(full_width, full_height, 0, 0, full_width, full_height)
        # Blender's own rounding of the border to pixels (the render result's size).
        x0, x1 = (int(f * full_width) for f in (render.border_min_x, render.border_max_x))
        y0, y1 = (int(f * full_height) for f in (render.border_min_y, render.border_max_y))
        x0, y0 = min(max(x0, 0), full_width - 1), min(max(y0, 0), full_height - 1)
        x1, y1 = min(max(x1, x0 + 1), full_width), min(max(y1, y0 + 1), full_height)
        return cls(full_width, full_height, x0, full_height - y1, x1 - x0, y1 - y0)

    def camera_border(self):
        """The camera dict's "border" (None for the full frame)."""
        if (self.width, self.height) == (self.full_width, self.full_height):
            return None
        return {"full_width": self.full_width, "full_height": self.full_height, "x": self.x, "y": self.y_top}


def render_views(scene):
    """The views a final render makes: [""] without multiview, else each eye or view in use."""
    render = scene.render
    if not render.use_multiview:
        return [""]
    names = [view.name for view in render.views if view.use]
    if render.views_format == "STEREO_3D":
        names = [name for name in names if name in ("left", "right")]
    return names or [""]


# Bytes per pixel Dial's Python side and Blender allocate for a final render besides the core's
# buffers: Blender's render result (RGBA float per view, RGB per technique pass), the outcome's
# RGB and alpha, and the flipped copy written into each pass.
HOST_BYTES_PER_PIXEL = 16 + 12 + 4 + 16
HOST_BYTES_PER_TECHNIQUE_PIXEL = 12 + 12 + 12


def check_render_memory(frame, settings, views=1):
    """Refuses, before anything is allocated, a render that would not fit in memory
    (dial_core.InvalidSettingsError naming the size needed)."""
    dial_core = import_core()
    techniques = settings.technique_passes and settings.integrator in TECHNIQUE_INTEGRATORS
    per_pixel = HOST_BYTES_PER_PIXEL + (4 * HOST_BYTES_PER_TECHNIQUE_PIXEL if techniques else 0)
    host = frame.width * frame.height * per_pixel * max(views, 1)
    dial_core.check_memory(frame.width, frame.height, settings.integrator, techniques, host)
