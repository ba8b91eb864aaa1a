"""Blender images -> the image dicts dial_core.Scene takes (docs/binding-api.md, "Textures").

Each image crosses once, however many materials and nodes use it (``ImageTable.index_of``
dedupes by the image's identity). Pixels are read with ``Image.pixels.foreach_get``, bottom
row first as Blender holds them, and sent as Blender's buffers are:

| Blender image                                 | sent as                                          |
|-----------------------------------------------|--------------------------------------------------|
| 8-bit, colour space sRGB (or another display  | uint8 "srgb": the core decodes sRGB at lookup     |
|   space, with a warning: read as sRGB)        |                                                   |
| 8-bit, Non-Color or a linear space            | uint8 "linear": the codes / 255 as they are       |
| float (EXR, HDR, 16-bit PNG)                  | float32 "linear": Blender's float buffers are     |
|                                               |   scene linear, with premultiplied alpha, which   |
|                                               |   is divided out (the core's images are straight) |
| Alpha Mode None                               | alpha 1 everywhere                                |
| 1, 2 or 3 channels                            | grey or RGB with alpha 1 (2: grey and alpha)      |

An image without pixels (its file missing, a render result) is not sent: the node's colour
is Cycles' missing-texture magenta, with a warning. A UDIM (tiled) image sends each tile as an
image of its own, read from the tile's file (``tiles_of``); where the tiles cannot be read
(packed, generated), its first tile stands for all, with a warning.
"""

import numpy as np

MISSING_TEXTURE_COLOR = (1.0, 0.0, 1.0, 1.0)  # what Cycles renders for an image it cannot load

# Colour spaces whose 8-bit codes are linear values (Blender 4.2-5.x names, lower case).
LINEAR_SPACES = {
    "linear",
    "linear rec.709",
    "linear rec.2020",
    "linear cie-xyz e",
    "linear cie-xyz d65",
    "acescg",
    "aces2065-1",
}


class ImageTable:
    """The scene's images, each read once: ``index_of`` gives the index texture programs use."""

    def __init__(self, warnings):
        self.warnings = warnings
        self.images = []  # image dicts for dial_core
        self.has_alpha = []  # per image: whether any texel's alpha is below 1
        self._index = {}

    def index_of(self, image):
        """The index of a Blender image, or None when it has no pixels (then warned about)."""
        key = _identity(image)
        if key not in self._index:
            converted = self._convert(image)
            index = None if converted is None else self._append(converted)
            self._index[key] = index
        return self._index[key]

    def tiles_of(self, image):
        """[(tile number, image index), ...] of a UDIM image, each tile read from its file
        (the path's <UDIM> token replaced); None where they cannot be read."""
        key = ("tiles", _identity(image))
        if key not in self._index:
            self._index[key] = self._read_tiles(image)
        return self._index[key]

    def _read_tiles(self, image):
        import bpy

        path = bpy.path.abspath(image.filepath_raw or image.filepath)
        if "<UDIM>" not in path or image.packed_file is not None:
            return None
        tiles = []
        for tile in image.tiles:
            try:
                loaded = bpy.data.images.load(path.replace("<UDIM>", str(tile.number)), check_existing=False)
            except RuntimeError:
                self._warn(image, f"tile {tile.number} could not be read; it renders transparent black")
                continue
            try:
                loaded.colorspace_settings.name = image.colorspace_settings.name
                loaded.alpha_mode = image.alpha_mode
                converted = self._convert(loaded)
            finally:
                bpy.data.images.remove(loaded)
            if converted is not None:
                tiles.append((int(tile.number), self._append(converted)))
        return sorted(tiles) or None

    def _append(self, converted):
        index = len(self.images)
        self.images.append(converted)
        pixels = converted["pixels"]
        self.has_alpha.append(bool((pixels[..., 3] < (255 if pixels.dtype == np.uint8 else 1.0)).any()))
        return index

    def _warn(self, image, message):
        self.warnings.add(f"Image '{image.name}': {message}")

    def _convert(self, image):
        if image.source in ("SEQUENCE", "MOVIE"):
            self._warn(image, "image sequences and movies are read at the frame Blender has loaded")
        pixels = read_pixels(image)
        if pixels is None:
            self._warn(image, "has no pixels (is its file missing?); rendered magenta, as Cycles does")
            return None
        colorspace = "linear"
        if pixels.dtype == np.uint8:
            colorspace = self._byte_colorspace(image)
        return {"name": image.name, "pixels": pixels, "colorspace": colorspace}

    def _byte_colorspace(self, image):
        colorspace, unknown = byte_colorspace(image)
        if unknown:
            self._warn(image, f"colour space '{image.colorspace_settings.name}' is read as sRGB")
        return colorspace


def byte_colorspace(image):
    """("srgb" | "linear", whether the image's colour space is one Dial reads as sRGB without
    knowing it) for an 8-bit image's codes."""
    settings = image.colorspace_settings
    name = settings.name.lower()
    if getattr(settings, "is_data", False) or name == "non-color" or name in LINEAR_SPACES:
        return "linear", False
    return "srgb", name != "srgb"


def _identity(image):
    original = getattr(image, "original", None) or image
    return original.session_uid if hasattr(original, "session_uid") else original.name_full


def read_pixels(image):
    """(H, W, 4) uint8 for an 8-bit image, float32 (straight alpha) for a float one; None
    when the image has no pixels."""
    try:
        width, height = (int(s) for s in image.size)
        channels = int(image.channels)
        count = len(image.pixels)
    except (RuntimeError, ValueError, TypeError):
        return None
    if width * height == 0 or channels < 1 or count != width * height * channels:
        return None
    flat = np.empty(count, dtype=np.float32)
    image.pixels.foreach_get(flat)
    rgba = _to_rgba(flat.reshape(height, width, channels))
    rgba = np.nan_to_num(rgba, nan=0.0, posinf=0.0, neginf=0.0)
    if image.alpha_mode == "NONE":
        rgba[..., 3] = 1.0
    if image.is_float:
        if image.alpha_mode in ("PREMUL", "STRAIGHT"):
            alpha = rgba[..., 3:4]
            rgba[..., :3] = np.where(alpha > 0.0, rgba[..., :3] / np.where(alpha > 0.0, alpha, 1.0), 0.0)
        return np.ascontiguousarray(rgba, dtype=np.float32)
    return np.ascontiguousarray(np.rint(np.clip(rgba, 0.0, 1.0) * 255.0), dtype=np.uint8)


def _to_rgba(pixels):
    channels = pixels.shape[2]
    if channels >= 4:
        return pixels[..., :4].copy()
    height, width = pixels.shape[:2]
    rgba = np.ones((height, width, 4), dtype=np.float32)
    if channels == 3:
        rgba[..., :3] = pixels
    else:
        rgba[..., :3] = pixels[..., :1]
        if channels == 2:
            rgba[..., 3] = pixels[..., 1]
    return rgba
