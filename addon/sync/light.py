"""Blender lights -> dial_core light dicts (world space).

power = colour (x blackbody colour when "Temperature" is on) x energy x 2^exposure, in watts
(W/m^2 for the sun). With "Normalize" off, Blender's power is per unit emitting area:
Dial multiplies by that area (pi r^2 for point/spot, the rectangle or ellipse for area
lights, pi tan^2(angle/2) for the sun's disc), as Cycles does.
"""

import math

import numpy as np

# Blender's area shapes -> the core's, after object scale: a square or disk on an object scaled
# unevenly in X and Y is the rectangle or ellipse it looks like, so both export the two sides.
AREA_SHAPES = {"SQUARE": "rectangle", "RECTANGLE": "rectangle", "DISK": "ellipse", "ELLIPSE": "ellipse"}


def _unit(v):
    length = float(np.linalg.norm(v))
    return tuple(float(c) / length for c in v) if length > 1e-30 else (0.0, 0.0, 1.0), length


def light_color(light):
    color = np.array(light.color[:3], dtype=np.float64)
    if getattr(light, "use_temperature", False) and hasattr(light, "temperature_color"):
        color = color * np.array(light.temperature_color[:3], dtype=np.float64)
    return color


def _emitting_area(light, size_u, size_v):
    if light.type in ("POINT", "SPOT"):
        return math.pi * float(light.shadow_soft_size) ** 2
    if light.type == "SUN":
        return math.pi * math.tan(float(light.angle) / 2.0) ** 2
    if light.type == "AREA":
        area = size_u * size_v
        return area * math.pi / 4.0 if light.shape in ("DISK", "ELLIPSE") else area
    return 0.0


def light_dict(name, light, matrix_world, warnings):
    """One light object instance (its object's name, its evaluated Light) -> a light dict, or
    None when it emits nothing."""
    m = np.array([list(row) for row in matrix_world], dtype=np.float64)
    if not np.all(np.isfinite(m)):
        warnings.add(f"Light '{name}': its transform is not finite (NaN/Inf); skipped")
        return None
    axis_u, scale_u = _unit(m[:3, 0])
    axis_v, scale_v = _unit(m[:3, 1])
    direction, _ = _unit(-m[:3, 2])
    position = tuple(float(c) for c in m[:3, 3])

    exposure = float(getattr(light, "exposure", 0.0))
    power = light_color(light) * float(light.energy) * (2.0**exposure)

    kind = light.type
    if kind == "AREA" and getattr(getattr(light, "cycles", None), "is_portal", False):
        warnings.add(f"Light '{name}': portals are not supported; skipped")
        return None
    if getattr(light, "use_nodes", False) and light.node_tree is not None:
        warnings.add(f"Light '{name}': light nodes are ignored")

    result = {"position": position, "direction": direction}
    if kind in ("POINT", "SPOT"):
        result.update(
            type="point" if kind == "POINT" else "spot",
            radius=float(light.shadow_soft_size),
            soft_falloff=bool(getattr(light, "use_soft_falloff", True)),
        )
        if kind == "SPOT":
            result.update(spot_size=float(light.spot_size), spot_blend=float(light.spot_blend))
            if not math.isclose(scale_u, scale_v, rel_tol=1e-3):
                warnings.add(
                    f"Light '{name}': a non-uniformly scaled spot cone (scale {scale_u:g} x {scale_v:g}) "
                    f"is not supported; rendered as a round cone"
                )
        area = _emitting_area(light, 0.0, 0.0)
    elif kind == "SUN":
        result.update(type="sun", angle=float(light.angle))
        area = _emitting_area(light, 0.0, 0.0)
    elif kind == "AREA":
        size_u = float(light.size)
        size_v = float(light.size_y) if light.shape in ("RECTANGLE", "ELLIPSE") else float(light.size)
        size_u *= scale_u
        size_v *= scale_v
        if size_u <= 0.0 or size_v <= 0.0:
            warnings.add(f"Light '{name}': area light of zero size skipped")
            return None
        result.update(
            type="area",
            shape=AREA_SHAPES.get(light.shape, "rectangle"),
            axis_u=axis_u,
            axis_v=axis_v,
            size_u=size_u,
            size_v=size_v,
        )
        spread = float(getattr(light, "spread", math.pi))
        if spread < math.pi - 1e-3:
            warnings.add(
                f"Light '{name}': area light spread ({math.degrees(spread):.0f}°) is not supported; "
                f"it emits into the whole hemisphere"
            )
        area = _emitting_area(light, size_u, size_v)
    else:
        warnings.add(f"Light '{name}': light type {kind} is not supported; skipped")
        return None

    if not getattr(light, "normalize", True) and area > 0.0:
        power = power * area
    if not np.all(np.isfinite(power)):
        warnings.add(f"Light '{name}': its power is not finite (energy {float(light.energy):g}); skipped")
        return None
    if np.any(power < 0.0):
        warnings.add(f"Light '{name}': negative power (energy {float(light.energy):g}) is not supported; treated as 0")
    if not np.any(power > 0.0):
        return None
    result["power"] = tuple(float(max(c, 0.0)) for c in power)
    return result


def sync_lights(instances, warnings):
    """The light dicts of ``instances.lights`` (sync/instances.py: read by its ``meshes()``)."""
    lights = []
    for name, light, matrix in instances.lights:
        try:
            converted = light_dict(name, light, matrix, warnings)
        except Exception as error:  # one odd light must not stop the render
            warnings.add(f"Light '{name}': could not be read ({type(error).__name__}: {error}); skipped")
            continue
        if converted is not None:
            lights.append(converted)
    return lights
