"""What a render is asked to do: the session's settings from ``scene.dial``, the pixels it
covers (frame and render border), the views it makes, and whether it fits in memory."""

from dataclasses import dataclass

from ..properties import DEFAULT_INTEGRATOR
from .core import import_core


@dataclass
class RenderSettings:
    integrator: str = DEFAULT_INTEGRATOR
    passes: int = 64
    time_limit: float = 0.0
    seed: int = 0
    max_bounces: int = 12
    threads: int = 0  # 0: all cores
    # Light transport of the dial integrator (ignored by path); the paper's defaults.
    vpl_paths: int = 16
    photons: int = 100_000
    clamp_distance: float = 0.1  # fraction of the scene's bounding radius
    bias_compensation: bool = False
    culling: bool = True
    projection_maps: bool = True
    indirect_caustic_depth: int = 0  # 0: off
    noise_target: float = 0.0  # stop when the noise estimate (relative MSE) is below; 0: none
    specular_threshold: float = 0.2  # κ above it is specular (a scene setting in the core)
    technique_passes: bool = False  # a render pass per technique (dial only)

    @classmethod
    def from_scene(cls, scene):
        dial = scene.dial
        threads = scene.render.threads if scene.render.threads_mode == "FIXED" else 0
        return cls(
            integrator=dial.integrator,
            passes=int(dial.passes),
            time_limit=float(dial.time_limit),
            seed=int(dial.seed),
            max_bounces=int(dial.max_bounces),
            threads=int(threads),
            vpl_paths=int(dial.vpl_paths),
            photons=int(dial.photons),
            clamp_distance=float(dial.clamp_distance),
            bias_compensation=bool(dial.bias_compensation),
            culling=bool(dial.culling),
            projection_maps=bool(dial.projection_maps),
            indirect_caustic_depth=int(dial.indirect_caustic_depth),
            noise_target=float(dial.noise_target),
            specular_threshold=float(dial.specular_threshold),
            technique_passes=uses_technique_passes(scene),
        )

    def session_arguments(self):
        """Keyword arguments of dial_core.Session after (scene, width, height), max_passes aside."""
        return dict(
            integrator=self.integrator,
            seed=self.seed,
            time_limit=self.time_limit,
            threads=self.threads,
            max_bounces=self.max_bounces,
            vpl_paths=self.vpl_paths,
            photons=self.photons,
            clamp_distance=self.clamp_distance,
            bias_compensation=self.bias_compensation,
            culling=self.culling,
            projection_maps=self.projection_maps,
            indirect_caustic_depth=self.indirect_caustic_depth,
            noise_target=self.noise_target,
            technique_passes=self.technique_passes and self.integrator == "dial",
        )

    def has_halt_condition(self):
        return self.passes > 0 or self.time_limit > 0.0 or self.noise_target > 0.0


def uses_technique_passes(scene):
    """Whether renders of ``scene`` have Dial's per-technique passes (the dial integrator only)."""
    dial = scene.dial
    return bool(dial.technique_passes) and dial.integrator == "dial"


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
    techniques = settings.technique_passes and settings.integrator == "dial"
    per_pixel = HOST_BYTES_PER_PIXEL + (4 * HOST_BYTES_PER_TECHNIQUE_PIXEL if techniques else 0)
    host = frame.width * frame.height * per_pixel * max(views, 1)
    dial_core.check_memory(frame.width, frame.height, settings.integrator, techniques, host)
