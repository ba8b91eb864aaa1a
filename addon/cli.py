"""``dial render``: render a .blend headlessly through the same RenderEngine as F12.

    dial render FILE.blend --output OUT.{exr,png,npy} [--integrator dial|path] [--resolution WxH]
                [--frame F] [--scene NAME] [--specular-threshold K] [SETTING OPTIONS]
    dial render --factory-startup --output OUT.png      # Blender's default cube scene

The setting options (--passes N, --time-limit S, --seed K, --threads N, --vpl-paths N,
--[no-]culling, ...) are made from settings_table, one per render setting, with the core's
limits and the core's default in their help: ``dial render --help`` lists them.
Options left out keep the file's settings (for a file that never changed them: the dial
integrator with the paper's defaults).
.npy is the engine's own linear float32 H x W x 3 scene-referred RGB, top row first.
.exr (32-bit float, linear) and .png (8-bit RGB, through the scene's view transform) are
written by Blender's image pipeline (``bpy.ops.render.render(write_still=True)``).
With technique passes (dial integrator): OUT.npy plus OUT.direct.npy, OUT.vpl.npy,
OUT.specular.npy, OUT.caustic.npy (they sum to OUT.npy); or one multilayer OUT.exr holding
Combined and the passes "Dial Direct", "Dial VPL", "Dial Specular Gathering", "Dial Caustic".
Exit status: 0 on success, 1 when the render failed, 2 for bad arguments or input files.
"""

import argparse
import os
import re
import sys

from . import settings_table

OUTPUT_FORMATS = {".exr": "OPEN_EXR", ".png": "PNG", ".npy": None}
RESOLUTION_PATTERN = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")
MAX_RESOLUTION = 65536


def scene_options():
    """The attributes of scene.dial that options set when given (argparse dest = attribute):
    the settings table's and the specular threshold."""
    return tuple(row.attr for row in settings_table.option_rows() if row.prop is not None) + ("specular_threshold",)


class UsageError(Exception):
    """Bad arguments or input: reported as 'dial: error: ...' with exit status 2."""


def _integrator_ids():
    from .properties import INTEGRATOR_IDS

    return INTEGRATOR_IDS


def _technique_integrators():
    from .properties import TECHNIQUE_INTEGRATORS

    return TECHNIQUE_INTEGRATORS


def _core_specular_threshold():
    from .engine.core import import_core

    return float(import_core().SPECULAR_THRESHOLD)


def parse_resolution(text):
    match = RESOLUTION_PATTERN.match(text)
    if not match:
        raise UsageError(f"bad --resolution {text!r}: expected WIDTHxHEIGHT, e.g. 640x480")
    width, height = int(match.group(1)), int(match.group(2))
    if not (1 <= width <= MAX_RESOLUTION and 1 <= height <= MAX_RESOLUTION):
        raise UsageError(f"bad --resolution {text!r}: width and height must be between 1 and {MAX_RESOLUTION}")
    return width, height


def build_parser():
    parser = argparse.ArgumentParser(prog="dial", description="Dial renderer command line")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True

    render = commands.add_parser(
        "render",
        help="render a .blend file to an image",
        description="Render a .blend file through Dial's RenderEngine (the same code path as F12).",
    )
    render.add_argument("file", nargs="?", metavar="FILE.blend", help="the .blend file to render")
    render.add_argument(
        "--factory-startup",
        action="store_true",
        help="render Blender's factory startup scene (cube, light, camera) instead of a file",
    )
    render.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="output image: .exr (linear float), .png (view transform), .npy (linear float32 HxWx3)",
    )
    render.add_argument(
        "--integrator",
        metavar="NAME",
        help="integrator: " + ", ".join(_integrator_ids()) + " (default: the file's, dial unless it chose another)",
    )
    core = settings_table.core_settings()
    add_setting_options(render, settings_table.option_rows("render"), core)
    render.add_argument("--resolution", metavar="WxH", help="render size in pixels (percentage set to 100)")
    render.add_argument("--frame", type=int, metavar="F", help="frame to render")
    render.add_argument("--scene", metavar="NAME", help="scene to render (default: the file's active scene)")
    transport = render.add_argument_group("light transport of the dial integrator (default: the file's settings)")
    add_setting_options(transport, settings_table.option_rows("dial"), core)
    transport.add_argument(
        "--specular-threshold",
        type=float,
        metavar="K",
        help=f"glossiness κ above which a layer is specular (paper: {_core_specular_threshold():g})",
    )
    return parser


def add_setting_options(group, rows, core):
    """An option per settings-table row: --flag VALUE of the core's type, or --[no-]flag for a
    bool; its help states the core's default where the row's help names it. Left out: None."""
    for row in rows:
        info = settings_table.core_info(row, core)
        text = settings_table.describe(row.help, info)
        if info["kind"] == "bool":
            group.add_argument(row.option, dest=row.attr, action=argparse.BooleanOptionalAction, help=text)
        else:
            kind = int if info["kind"] == "int" else float
            group.add_argument(row.option, dest=row.attr, type=kind, metavar=row.metavar, help=text)


def validate(args):
    """Check the arguments before Blender is touched; returns (resolution, output path, format)."""
    if args.factory_startup and args.file:
        raise UsageError("give either FILE.blend or --factory-startup, not both")
    if not args.factory_startup and not args.file:
        raise UsageError("no input: give FILE.blend or --factory-startup")
    if args.file and not os.path.isfile(args.file):
        raise UsageError(f"no such file: {args.file}")
    output = os.path.abspath(args.output)
    extension = os.path.splitext(output)[1].lower()
    if extension not in OUTPUT_FORMATS:
        raise UsageError(f"unsupported output {args.output!r}: use .exr, .png or .npy")
    if "#" in os.path.basename(output):
        raise UsageError("the output file name may not contain '#'")
    resolution = parse_resolution(args.resolution) if args.resolution is not None else None
    core = settings_table.core_settings()
    for row in settings_table.option_rows():
        value = getattr(args, row.attr)
        info = settings_table.core_info(row, core)
        if value is None or info["kind"] == "bool":
            continue
        problem = settings_table.limits(info).problem(value)
        if problem:
            raise UsageError(f"{row.option} {problem}")
    if args.integrator is not None and args.integrator not in _integrator_ids():
        raise UsageError(f"unknown integrator {args.integrator!r}: choose from {', '.join(_integrator_ids())}")
    if args.specular_threshold is not None and not (0.0 <= args.specular_threshold < 1.0):
        raise UsageError("--specular-threshold must be in [0, 1)")
    if args.technique_passes and extension == ".png":
        raise UsageError("--technique-passes needs .npy or .exr output (a .png holds one image)")
    if args.technique_passes and args.integrator not in (None, *_technique_integrators()):
        raise UsageError("--technique-passes needs the dial integrator (or auto, which then takes dial)")
    return resolution, output, extension


def load_scene(args):
    import bpy

    from . import is_registered, register

    if not is_registered():
        register()  # before loading, so Blender knows the file's render engine
    if args.factory_startup:
        bpy.ops.wm.read_homefile(use_factory_startup=True)
    else:
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.file))
        except RuntimeError as error:
            raise UsageError(f"cannot open {args.file}: {str(error).strip()}") from error
    if not is_registered():
        register()

    if args.scene is not None:
        scene = bpy.data.scenes.get(args.scene)
        if scene is None:
            names = ", ".join(s.name for s in bpy.data.scenes)
            raise UsageError(f"no scene named {args.scene!r} (scenes: {names})")
    else:
        scene = bpy.context.scene
    return scene


def apply_overrides(scene, args, resolution):
    scene.render.engine = "DIAL"
    dial = scene.dial
    if args.integrator is not None:
        dial.integrator = args.integrator
    for name in scene_options():  # the options given override the file's settings
        value = getattr(args, name)
        if value is not None:
            setattr(dial, name, value)
    if args.threads is not None:
        if args.threads == 0:
            scene.render.threads_mode = "AUTO"
        else:
            scene.render.threads_mode = "FIXED"
            scene.render.threads = args.threads
    if resolution is not None:
        scene.render.resolution_x, scene.render.resolution_y = resolution
        scene.render.resolution_percentage = 100
    if args.frame is not None:
        scene.frame_set(args.frame)


def configure_image_output(scene, output, extension, multilayer=False):
    """Blender's output settings for write_still; ``multilayer``: an EXR with every render pass."""
    settings = scene.render.image_settings
    if multilayer:
        if hasattr(settings, "media_type"):  # Blender 5.0 lists OPEN_EXR_MULTILAYER under this type
            settings.media_type = "MULTI_LAYER_IMAGE"
        settings.file_format = "OPEN_EXR_MULTILAYER"
        settings.color_depth = "32"
        settings.exr_codec = "ZIP"
        scene.render.filepath = output
        scene.render.use_file_extension = True
        return
    if hasattr(settings, "media_type"):
        settings.media_type = "IMAGE"
    settings.file_format = OUTPUT_FORMATS[extension]
    settings.color_mode = "RGB"
    if extension == ".exr":
        settings.color_depth = "32"
        settings.exr_codec = "ZIP"
    else:
        settings.color_depth = "8"
    scene.render.filepath = output
    scene.render.use_file_extension = True


def render(args):
    resolution, output, extension = validate(args)
    scene = load_scene(args)
    if scene.camera is None:
        raise UsageError(f"scene {scene.name!r} has no active camera")
    apply_overrides(scene, args, resolution)
    if args.technique_passes and scene.dial.integrator not in _technique_integrators():
        raise UsageError(f"--technique-passes needs the dial integrator (the file uses {scene.dial.integrator})")

    import bpy
    import numpy as np

    from .engine.outcome import record_outcomes
    from .engine.settings import RenderFrame, RenderSettings, check_render_memory, render_views, uses_technique_passes
    from .properties import TECHNIQUE_PASSES

    technique_passes = uses_technique_passes(scene)
    if technique_passes and extension == ".png":
        print("Dial: the file asks for technique passes; a .png holds only the combined image", flush=True)

    frame = RenderFrame.from_scene(scene)
    width, height = frame.width, frame.height
    try:
        check_render_memory(frame, RenderSettings.from_scene(scene), len(render_views(scene)))
    except Exception as error:  # dial_core.InvalidSettingsError: too large for this machine
        raise UsageError(str(error)) from error
    passes = scene.dial.passes
    limit = scene.dial.time_limit
    source = "factory startup" if args.factory_startup else args.file
    halt = []
    if passes > 0:
        halt.append(f"{passes} passes")
    if limit > 0:
        halt.append(f"{limit:g} s")
    print(
        f"Dial: rendering {source} scene '{scene.name}' frame {scene.frame_current} at {width}x{height}, "
        f"integrator {scene.dial.integrator}, {' or '.join(halt) or 'no halt condition'}"
        + (", technique passes" if technique_passes else ""),
        flush=True,
    )

    os.makedirs(os.path.dirname(output), exist_ok=True)
    existed_before = os.path.exists(output)
    write_still = extension != ".npy"
    if write_still:
        configure_image_output(scene, output, extension, multilayer=technique_passes and extension == ".exr")
    with record_outcomes() as outcomes:  # every view of every view layer the render makes
        try:
            bpy.ops.render.render(write_still=write_still, scene=scene.name)
        except RuntimeError as error:  # Blender raises when the engine reported an error
            if outcomes.last is None or not outcomes.last.error:
                print(f"dial: error: Blender could not render: {str(error).strip()}", file=sys.stderr)
                return 1

    if outcomes.last is None:
        print("dial: error: the render did not run (is a view layer enabled for rendering?)", file=sys.stderr)
        return 1
    failed = outcomes.failed()
    if failed:
        for failure in failed:
            print(f"dial: error: {failure.error}", file=sys.stderr)
        if write_still and not existed_before and os.path.exists(output):
            os.remove(output)  # a black image must not pass for a render
        return 1

    also_written = []
    if extension == ".npy":
        chosen = _npy_outcome(bpy, scene, outcomes)
        layers = len(outcomes.by_view_layer())
        if layers > 1:
            print(f"Dial: {layers} view layers rendered; the .npy holds '{chosen.view_layer}'")
        eyes = [o for (layer, view), o in outcomes.items() if layer == chosen.view_layer and view]
        if eyes:  # multiview: one file per view, named as Blender names them (OUT_L.npy, OUT_R.npy)
            for eye in eyes:
                path = view_path(output, scene, eye.view)
                np.save(path, np.ascontiguousarray(outcome_pixels(eye), dtype=np.float32))
                also_written.append(path)
            output = also_written.pop(0)
        else:
            np.save(output, np.ascontiguousarray(outcome_pixels(chosen), dtype=np.float32))
        if technique_passes:
            missing = [name for name, _pass, _what in TECHNIQUE_PASSES if name not in chosen.techniques]
            if missing:
                print(f"dial: error: the render has no technique images for {', '.join(missing)}", file=sys.stderr)
                return 1
            for name, _pass, _what in TECHNIQUE_PASSES:
                path = technique_path(output, name)
                np.save(path, np.ascontiguousarray(chosen.techniques[name], dtype=np.float32))
                also_written.append(path)
    elif not os.path.exists(output):
        views = [view for (_layer, view) in outcomes if view]
        written = [view_path(output, scene, view) for view in views]
        if not written or not all(os.path.exists(path) for path in written):
            print(f"dial: error: Blender did not write {output}", file=sys.stderr)
            return 1
        output, also_written = written[0], written[1:]  # Blender wrote one file per view
    print(f"Dial: wrote {output}", flush=True)
    for path in also_written:
        print(f"Dial: wrote {path}", flush=True)
    return 0


def outcome_pixels(outcome):
    """H x W x 3 RGB, or H x W x 4 RGBA when the render has alpha (Film Transparent, holdouts)."""
    import numpy as np

    return outcome.image if outcome.alpha is None else np.dstack((outcome.image, outcome.alpha))


def view_path(output, scene, view):
    """OUT.ext -> OUT_L.ext: Blender's file name for one view of a multiview render."""
    root, extension = os.path.splitext(output)
    found = scene.render.views.get(view)
    suffix = found.file_suffix if found is not None else f"_{view}"
    return f"{root}{suffix}{extension}"


def technique_path(output, name):
    """OUT.npy -> OUT.NAME.npy: where a technique's image goes beside the combined one."""
    root, extension = os.path.splitext(output)
    return f"{root}.{name}{extension}"


def _npy_outcome(bpy, scene, outcomes):
    """With several view layers rendered: the active one when it was rendered, else the first."""
    by_layer = outcomes.by_view_layer()
    context_layer = bpy.context.view_layer
    if bpy.context.scene == scene and context_layer is not None and context_layer.name in by_layer:
        return by_layer[context_layer.name]
    for view_layer in scene.view_layers:
        if view_layer.name in by_layer:
            return by_layer[view_layer.name]
    return outcomes.last


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "render":
            return render(args)
    except UsageError as error:
        parser.exit(2, f"dial: error: {error}\n")
    parser.error(f"unknown command {args.command!r}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
