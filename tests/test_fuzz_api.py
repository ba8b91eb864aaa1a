"""Property-based fuzzing of the binding's scene-building entry points (hypothesis).

dial_core.Scene gets numpy arrays of many dtypes, shapes (wrong and empty ones), memory
layouts and values (NaN, Inf, huge, denormal, negative and out-of-range indices), and
material, light and camera dicts with missing keys, wrong types and absurd values. What
must hold (docs/binding-api.md):

- a bad scene raises dial_core.InvalidSceneError (the binding names what is wrong), never
  dial_core.InternalError (a Rust panic) or any other exception;
- arguments converted by pyo3 itself (`world`, `specular_threshold`) may instead raise
  pyo3's TypeError, ValueError or OverflowError naming the argument;
- a scene that builds renders one small pass with either integrator, or its Session refuses
  the settings with a DialError; the render finishes in time, its image is finite and
  non-negative with alpha 1, and no sample was rejected as non-finite.

CI runs a fixed, derandomized set of examples (seconds in all). For a longer
search by hand set DIAL_FUZZ_EXAMPLES, which also draws new random examples on every run:

    DIAL_FUZZ_EXAMPLES=5000 .venv/bin/python -m pytest tests/test_fuzz_api.py -q

The Rust core's scene builder has its own fuzz target (rust/fuzz, scripts/fuzz.sh).
"""

import math
import os
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import dial_core

LONG = int(os.environ.get("DIAL_FUZZ_EXAMPLES", "0"))


def fuzz_settings(ci_examples):
    """CI: a fixed set of `ci_examples` examples; by hand: DIAL_FUZZ_EXAMPLES random ones."""
    return settings(
        max_examples=LONG or ci_examples,
        derandomize=not LONG,
        deadline=None,
        database=None,  # no .hypothesis/ directory in the working tree
        print_blob=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
    )


# ---------------------------------------------------------------------------------------
# Values

SPECIAL = [
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    1e-40,
    -1e-40,
    1e-30,
    1.17549435e-38,
    3.4028235e38,
    -3.4028235e38,
    1e17,
    -1e17,
    1.0000001e17,
    1e18,
    1e30,
    1e39,
]

any_float = st.one_of(
    st.floats(-4, 4, width=32), st.sampled_from(SPECIAL), st.floats(width=32, allow_nan=True, allow_infinity=True)
)

# Values of the wrong Python type where a dict wants a number, a bool, a string or a tuple.
wrong = st.one_of(
    st.none(),
    st.text(max_size=4),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.lists(st.floats(-2, 2), max_size=4),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.just(np.float32(1.5)),
    st.just(np.array([1.0, 2.0, 3.0])),
    st.just(b"\x00"),
)

GOOD_MATRICES = [
    # From (0, -3.5, 1) looking along +Y (tests/test_binding.py's camera), and from (0, 0, 6) along −Z.
    [1, 0, 0, 0, 0, 0, -1, -3.5, 0, 1, 0, 1, 0, 0, 0, 1],
    [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 6, 0, 0, 0, 1],
]

# float32 arrays are drawn as their bit patterns: that reaches every float32 (subnormals, NaN
# payloads), and hypothesis refuses array elements that change when stored as float32.


def f32_bits(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


SPECIAL_BITS = [
    0x7FC00000,
    0x7FA00001,
    0xFFC00000,
    0x7F800000,
    0xFF800000,
    0x00000000,
    0x80000000,
    0x00000001,
    0x007FFFFF,
    0x80000001,
    0x00800000,
    0x7F7FFFFF,
    0xFF7FFFFF,
    f32_bits(1e17),
    f32_bits(-1e17),
    f32_bits(1.0000001e17),
    f32_bits(1e18),
    f32_bits(1e30),
]

FLOAT_DTYPES = [np.float64, np.float16, np.int32, np.uint32, np.int64, np.uint8, np.bool_, np.complex64, ">f4"]
INDEX_DTYPES = [np.int32, np.int64, np.uint64, np.uint16, np.uint8, np.float32, np.float64, ">u4"]


@st.composite
def relayout(draw, a, chaos=2):
    """`a` as is, or the same values as a strided view, in Fortran order, read-only, or
    (with chaos) as a list or a scalar instead of an array."""
    ways = ["as is"] * 6 + ["strided", "reversed", "fortran", "readonly"] + (["list", "scalar"] if chaos else [])
    how = draw(st.sampled_from(ways))
    if how == "strided" and a.ndim >= 1:
        big = np.zeros((a.shape[0] * 2,) + a.shape[1:], a.dtype)
        big[::2] = a
        return big[::2]
    if how == "reversed" and a.ndim >= 1:
        return np.ascontiguousarray(a[::-1])[::-1]
    if how == "fortran":
        return np.asfortranarray(a)
    if how == "readonly":
        a = a.copy()
        a.setflags(write=False)
        return a
    if how == "list":
        return a.tolist()
    if how == "scalar":
        return a.dtype.type(0)
    return a


def scene_args(chaos):
    """Positional and keyword arguments of dial_core.Scene. chaos 0: valid types and values
    only (the scene may still be refused, e.g. for a degenerate camera); 1: now and then a
    wrong one; 2: often."""

    def usually(good, *bad):
        if chaos == 0 or not bad:
            return good
        return st.one_of(*([good] * (15 if chaos == 1 else 3)), *bad)

    unit = usually(st.floats(0, 1, width=32), st.sampled_from([1.0000001, -0.0, 1e-40]))
    size = st.floats(0, 10, width=32)
    number = usually(st.floats(-4, 4, width=32), any_float, wrong)
    positive = usually(size, any_float, wrong)
    fraction = usually(unit, any_float, wrong)

    def vec3(element):
        return usually(
            st.tuples(element, element, element),
            st.lists(element, min_size=3, max_size=3),
            st.tuples(element, element),
            st.tuples(element, element, element, element),
            wrong,
        )

    direction = usually(
        st.one_of(
            st.sampled_from([(0.0, 0.0, -1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]),
            st.tuples(*[st.integers(-8, 8)] * 3).map(lambda v: (v[0] / 8, v[1] / 8, v[2] / 8 if any(v) else 1.0)),
        ),
        st.just((0.0, 0.0, 0.0)),
        vec3(any_float),
    )

    layer = st.fixed_dictionaries(
        {
            "kind": usually(st.sampled_from(["reflect", "transmit"]), st.text(max_size=8), wrong),
            "kappa": fraction,
            "color": vec3(unit),
        },
        optional={
            "ior": usually(st.floats(1, 3, width=32), any_float, wrong),
            "weight": fraction,
            "fresnel": usually(st.booleans(), wrong),
        },
    )
    component = st.fixed_dictionaries(
        {"layers": usually(st.lists(layer, max_size=3), wrong)},
        optional={"weight": fraction},
    )
    material = usually(
        st.fixed_dictionaries(
            {},
            optional={
                "name": usually(st.text(max_size=12), wrong),
                "emission": vec3(usually(size, any_float)),
                "components": usually(st.lists(component, max_size=3), wrong),
                "dispersion": usually(st.sampled_from([0.0, 0.02]), any_float, wrong),
            },
        ),
        wrong,
    )

    # The keys the binding reads for each light type (it refuses others); with chaos, keys
    # of other types and shapes turn up too, and required ones may be missing.
    light_keys = {
        "point": {"radius": positive, "soft_falloff": usually(st.booleans(), wrong)},
        "spot": {
            "radius": positive,
            "spot_size": positive,
            "spot_blend": fraction,
            "soft_falloff": usually(st.booleans(), wrong),
        },
        "sun": {"angle": positive},
        "area": {"size_u": positive},
    }
    required = {"spot": ["spot_size"], "area": ["size_u"]}
    area_shapes = ["square", "rectangle", "disk", "ellipse"]
    stray = {"size_v": positive, "spread": positive, "scale_u": positive, "angle": positive, "radius": positive}

    @st.composite
    def light(draw):
        kind = draw(usually(st.sampled_from(sorted(light_keys)), st.text(max_size=6), wrong))
        if not isinstance(kind, str):
            kind = None if isinstance(kind, np.ndarray) else kind
        keys = dict(light_keys.get(kind, {})) if isinstance(kind, str) else {}
        if kind == "area":
            shape = draw(usually(st.sampled_from(area_shapes), st.text(max_size=6), wrong))
            keys["shape"] = st.just(shape)
            if isinstance(shape, str) and shape in ("rectangle", "ellipse"):
                keys["size_v"] = positive
                required["area"] = ["size_u", "size_v", "shape"]
            else:
                required["area"] = ["size_u", "shape"]
        if chaos:
            keys.update({k: v for k, v in stray.items() if k not in keys and draw(st.integers(0, 7)) == 0})
        must = {k: keys.pop(k) for k in (required.get(kind, []) if chaos == 0 else [])}
        return draw(
            st.fixed_dictionaries(
                {"type": st.just(kind), "power": usually(vec3(st.floats(0, 1000, width=32)), vec3(any_float)), **must},
                optional={
                    "position": vec3(usually(st.floats(-4, 4, width=32), any_float)),
                    "direction": direction,
                    "axis_u": direction,
                    "axis_v": direction,
                    **keys,
                },
            )
        )

    @st.composite
    def matrix(draw):
        m = [float(x) for x in draw(st.sampled_from(GOOD_MATRICES))]
        how = draw(
            st.sampled_from(
                ["good"] * (8 if chaos < 2 else 3) + (["perturbed", "random", "length", "wrong"] if chaos else [])
            )
        )
        if how == "perturbed":
            for i in draw(st.lists(st.integers(0, 15), min_size=1, max_size=4)):
                m[i] = draw(any_float)
        elif how == "random":
            m = draw(st.lists(any_float, min_size=16, max_size=16))
        elif how == "length":
            m = m[: draw(st.integers(0, 15))] or m + [1.0]
        elif how == "wrong":
            return draw(wrong)
        return m

    dof = st.fixed_dictionaries(
        {"focus_distance": positive, "fstop": positive},
        optional={
            "blades": usually(st.sampled_from([0, 3, 6]), st.integers(-5, 2**40), wrong),
            "rotation": number,
            "ratio": usually(st.floats(0.5, 2, width=32), any_float, wrong),
        },
    )
    camera = usually(
        st.fixed_dictionaries(
            {"matrix": matrix()},
            optional={
                "type": usually(st.sampled_from(["persp", "ortho"]), st.text(max_size=5), wrong),
                "lens": usually(st.floats(1, 200, width=32), any_float, wrong),
                "sensor_width": usually(st.floats(1, 100, width=32), any_float, wrong),
                "sensor_height": usually(st.floats(1, 100, width=32), any_float, wrong),
                "sensor_fit": usually(st.sampled_from(["AUTO", "HORIZONTAL", "VERTICAL"]), st.text(max_size=5), wrong),
                "shift_x": number,
                "shift_y": number,
                "ortho_scale": usually(st.floats(0.125, 20, width=32), any_float, wrong),
                "clip_start": usually(st.sampled_from([0.0, 0.1, 1.0]), any_float, wrong),
                "clip_end": usually(st.sampled_from([100.0, 1000.0]), any_float, wrong),
                "pixel_aspect": usually(
                    st.tuples(st.floats(0.5, 2, width=32), st.floats(0.5, 2, width=32)),
                    st.tuples(any_float, any_float),
                    wrong,
                ),
                "dof": usually(st.none(), dof, wrong),
            },
        ),
        wrong,
    )

    def f32_elements(sane):
        """Bit patterns of float32 values: `sane` ones, with chaos special or any bits."""
        return usually(sane.map(f32_bits), st.sampled_from(SPECIAL_BITS), st.integers(0, 2**32 - 1))

    @st.composite
    def array(draw, shape, dtype, elements, bad_dtypes):
        """`dtype` of `shape` with `elements`; with chaos sometimes another dtype or shape."""
        if chaos and draw(st.integers(0, 15 if chaos == 1 else 5)) == 0:
            shape = draw(
                st.sampled_from(
                    [
                        shape[:1],
                        shape + (1,),
                        shape[:1] + (2,) * (len(shape) - 1),
                        (),
                        (0,),
                        (shape[0], 4) if len(shape) > 1 else (shape[0], 1),
                    ]
                )
            )
        if chaos and draw(st.integers(0, 15 if chaos == 1 else 5)) == 0:
            dtype = np.dtype(draw(st.sampled_from(bad_dtypes)))
            a = draw(
                hnp.arrays(
                    dtype, shape, elements=hnp.from_dtype(dtype, allow_subnormal=False) if dtype.kind in "fc" else None
                )
            )
        elif np.dtype(dtype) == np.float32:
            a = draw(hnp.arrays(np.uint32, shape, elements=elements)).view(np.float32)
        else:
            a = draw(hnp.arrays(dtype, shape, elements=elements))
        return draw(relayout(a, chaos))

    @st.composite
    def geometry(draw, n_materials):
        n_vertices = draw(st.integers(0, 12))
        n_triangles = draw(st.integers(0, 10)) if n_vertices and n_materials else 0
        positions = draw(array((n_vertices, 3), np.float32, f32_elements(st.floats(-4, 4, width=32)), FLOAT_DTYPES))
        vertex = usually(st.integers(0, max(n_vertices - 1, 0)), st.integers(0, 2**32 - 1), st.just(n_vertices))
        triangles = draw(array((n_triangles, 3), np.uint32, vertex, INDEX_DTYPES))
        material_id = usually(st.integers(0, max(n_materials - 1, 0)), st.integers(0, 2**32 - 1), st.just(n_materials))
        n_ids = draw(usually(st.just(n_triangles), st.integers(0, 12)))
        material_ids = draw(array((n_ids,), np.uint32, material_id, INDEX_DTYPES))
        unit_vectors = f32_elements(st.floats(-1, 1, width=32))
        normals = draw(st.one_of(st.none(), array((n_triangles, 3, 3), np.float32, unit_vectors, FLOAT_DTYPES)))
        return positions, triangles, material_ids, normals

    @st.composite
    def args(draw):
        materials = draw(usually(st.lists(material, max_size=3), st.tuples(material), wrong))
        n_materials = len(materials) if isinstance(materials, list) else 0
        positions, triangles, material_ids, normals = draw(geometry(n_materials))
        kwargs = {"camera": draw(camera)}
        if draw(st.booleans()):
            kwargs["normals"] = normals
        if draw(st.integers(0, 3)):
            kwargs["lights"] = draw(usually(st.lists(light(), max_size=3), wrong))
        if draw(st.booleans()):
            kwargs["world"] = draw(
                usually(st.one_of(st.none(), st.tuples(size, size, size)), st.tuples(any_float, any_float, any_float))
            )
        if draw(st.booleans()):
            kwargs["specular_threshold"] = draw(usually(st.sampled_from([0.2, 0.0, 0.5, 0.999]), any_float))
        return (positions, triangles, material_ids, materials), kwargs

    return args()


# Half the examples valid, a quarter with an odd bad value, a quarter with many.
any_scene_args = st.one_of(scene_args(0), scene_args(0), scene_args(1), scene_args(2))

session_args = st.fixed_dictionaries(
    {
        "width": st.integers(1, 6),
        "height": st.integers(1, 6),
        "seed": st.integers(0, 2**64 - 1),
        "max_bounces": st.sampled_from([0, 1, 3, 12]),
        "vpl_paths": st.integers(0, 4),
        "photons_per_pixel": st.sampled_from([0.0, 0.05, 3.0, 30.0]),
        "clamp_distance": st.sampled_from([0.1, 0.0, 1.0]),
        "bias_compensation": st.booleans(),
        "culling": st.booleans(),
        "projection_maps": st.booleans(),
        "indirect_caustic_depth": st.integers(0, 2),
        "technique_passes": st.booleans(),
        "shadow_roulette": st.sampled_from([0.2, 0.0, 0.9]),
    }
)

# ---------------------------------------------------------------------------------------
# Checks


def build(args, kwargs):
    """The Scene, or None when it raised InvalidSceneError (anything else fails the test)."""
    try:
        return dial_core.Scene(*args, **kwargs)
    except dial_core.InvalidSceneError as e:
        assert str(e), "an InvalidSceneError without a message"
        return None


def render_checked(scene, session_kwargs, integrator):
    """One pass; checks the image. Returns it, or None when the Session refused the settings."""
    try:
        session = dial_core.Session(scene, integrator=integrator, max_passes=1, threads=1, **session_kwargs)
    except (dial_core.InvalidSceneError, dial_core.InvalidSettingsError) as e:
        assert str(e)
        return None
    session.start()
    assert session.wait(60), "one pass of a tiny image took over a minute (a hang?)"
    stats = session.stats()
    assert stats["error"] is None and stats["passes"] == 1 and not stats["running"], stats
    image = session.image()
    h, w = session_kwargs["height"], session_kwargs["width"]
    assert image.shape == (h, w, 4) and image.dtype == np.float32
    assert np.isfinite(image).all(), image
    assert (image[..., :3] >= 0).all(), image
    assert (image[..., 3] == 1).all()
    assert stats["rejected_samples"] == 0, (
        f"{stats['rejected_samples']} non-finite or negative estimates were replaced by zero"
    )
    if session_kwargs.get("technique_passes") and integrator == "dial":
        for name in ("direct", "vpl", "specular", "caustic"):
            part = session.technique_image(name)
            assert np.isfinite(part).all() and (part[..., :3] >= 0).all(), name
    return image


@fuzz_settings(ci_examples=400)
@given(any_scene_args, session_args)
def test_scene_raises_only_invalid_scene_errors_and_renders_finite(scene, session_kwargs):
    args, kwargs = scene
    built = build(args, kwargs)
    if built is None:
        event("refused")
        return
    # Every triangle is kept (degenerate ones too: they are never hit); each light, emissive
    # triangle and the world is at most one emitter.
    triangles = np.asarray(args[1]).shape[0]
    assert built.triangle_count == triangles
    assert built.emitter_count <= len(kwargs.get("lights") or []) + triangles + 1
    assert len(built.material_names) == len(args[3])
    for integrator in ("path", "dial"):
        image = render_checked(built, session_kwargs, integrator)
        # --hypothesis-show-statistics shows how often the renders see anything.
        event(
            "refused by the Session"
            if image is None
            else "rendered, lit"
            if image[..., :3].max() > 0
            else "rendered, black"
        )


# A lit, valid scene for the layout and typed-argument tests.
QUAD = (
    np.array([[-1, 0, 0], [1, 0, 0], [1, 0, 2], [-1, 0, 2]], np.float32),
    np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
    np.array([0, 0], np.uint32),
)
GREY = {
    "name": "grey",
    "emission": (2.0, 2.0, 2.0),
    "components": [{"weight": 1.0, "layers": [{"kind": "reflect", "kappa": 0.0, "color": (0.5, 0.5, 0.5)}]}],
}
CAMERA = {"type": "persp", "matrix": GOOD_MATRICES[0], "lens": 40.0}
LIGHTS = [{"type": "point", "power": (50.0, 50.0, 50.0), "position": (0.0, -1.0, 1.0), "radius": 0.1}]


def render_image(scene, integrator="path"):
    return render_checked(scene, {"width": 6, "height": 5, "seed": 3}, integrator)


@fuzz_settings(ci_examples=60)
@given(st.data())
def test_array_layouts_are_read_as_their_values_or_refused(data):
    """A strided, reversed, Fortran-order or read-only array with the right dtype and shape
    renders exactly as its C-contiguous copy, or is refused with InvalidSceneError."""
    arrays = [
        data.draw(relayout(a.copy()), label=name) for a, name in zip(QUAD, ("positions", "triangles", "material_ids"))
    ]
    reference = dial_core.Scene(*QUAD, [GREY], camera=CAMERA, lights=LIGHTS)
    scene = build((*arrays, [GREY]), {"camera": CAMERA, "lights": LIGHTS})
    event("refused" if scene is None else "read")
    if scene is None:
        # Only what docs/binding-api.md rules out: a non-C-contiguous array, or no array at all.
        assert any(not isinstance(a, np.ndarray) or not a.flags.c_contiguous for a in arrays), (
            "a C-contiguous array of the right dtype was refused"
        )
        return
    assert scene.triangle_count == 2
    np.testing.assert_array_equal(render_image(scene), render_image(reference))


@fuzz_settings(ci_examples=60)
@given(
    world=st.one_of(
        st.none(), st.tuples(any_float, any_float, any_float), wrong, st.tuples(st.floats(0, 1), st.floats(0, 1))
    ),
    threshold=st.one_of(any_float, wrong),
)
def test_typed_arguments_raise_type_errors_or_invalid_scene(world, threshold):
    """`world` and `specular_threshold` are converted by pyo3: a value of the wrong Python
    type raises TypeError, a tuple of the wrong length ValueError, an int too large for a
    float OverflowError (pyo3's conversion errors, naming the argument in a note)."""
    try:
        scene = dial_core.Scene(*QUAD, [GREY], camera=CAMERA, world=world, specular_threshold=threshold)
    except (TypeError, ValueError, OverflowError) as e:
        where = str(e) + " ".join(getattr(e, "__notes__", []))  # pyo3 names the argument in a note
        assert "'world'" in where or "'specular_threshold'" in where, where
        return
    except dial_core.InvalidSceneError as e:
        assert not isinstance(e, dial_core.InternalError)
        return
    render_image(scene)


@pytest.mark.parametrize("integrator", ["path", "dial"])
def test_the_fuzz_scenes_render_light(integrator):
    """The fixtures above are lit: a check of the checks (an all-black render passes them)."""
    scene = dial_core.Scene(*QUAD, [GREY], camera=CAMERA, lights=LIGHTS)
    image = render_image(scene, integrator)
    assert image[..., :3].max() > 0


def lambert(color):
    return {"name": "m", "components": [{"weight": 1.0, "layers": [{"kind": "reflect", "kappa": 0.0, "color": color}]}]}


# What the fuzzers found (rust/fuzz/README.md): each of these built and then traced rays with
# NaN or infinite origins or directions, or rendered an infinite pixel; each is now refused.
FOUND_BY_FUZZING = [
    (
        "an area light with a zero axis",
        {"lights": [{"type": "area", "power": (9.0, 6.0, 0.0), "size_u": 1.0, "axis_v": (0.0, 0.0, 0.0)}]},
        "must be non-zero",
    ),
    (
        "a light at -3.4e38 m",
        {"lights": [{"type": "area", "power": (1.0, 5.0, 6.0), "size_u": 2.7, "position": (0.0, 2.4, -3.4028235e38)}]},
        "lies beyond",
    ),
    (
        "a point light of radius 3e38 m",
        {"lights": [{"type": "point", "power": (1.0, 5.0, 6.0), "radius": 3e38}]},
        "out-of-range size",
    ),
    ("a layer colour of 2e23", {"materials": [lambert((2.1e23, 0.8, 0.9))]}, "must be in [0, 1]"),
    (
        "a light of 3.4e38 W",
        {
            "lights": [
                {"type": "area", "shape": "ellipse", "power": (8.6, 0.0, 3.4028235e38), "size_u": 7.0, "size_v": 3.2}
            ]
        },
        "beyond the 1e30 W",
    ),
    (
        "a camera at -3.4e38 m",
        {"camera": {"matrix": [1, 0, 0, 0, 0, 0, -1, -3.5, 0, 1, 0, -3.4028235e38, 0, 0, 0, 1]}},
        "lies beyond",
    ),
    (
        "a camera with a zero axis and a non-affine bottom row",
        {"camera": {"matrix": [0, 0, 0, 0, 0, 0, -1, -3.5, 0, 1, 0, 1, 1, 0, 0, 1]}},
        "singular",
    ),
]


@pytest.mark.parametrize("what, change, message", FOUND_BY_FUZZING, ids=[c[0] for c in FOUND_BY_FUZZING])
def test_what_fuzzing_found_is_refused(what, change, message):
    kwargs = {"camera": CAMERA, "lights": LIGHTS, **change}
    materials = kwargs.pop("materials", [GREY])
    with pytest.raises(dial_core.InvalidSceneError, match=None) as info:
        dial_core.Scene(*QUAD, materials, **kwargs)
    assert message in str(info.value)


def test_a_view_plane_that_overflows_is_refused_by_the_session():
    """A sensor of 3.4e38 mm behind a 0.56 mm lens: every camera ray was NaN."""
    scene = dial_core.Scene(
        *QUAD, [GREY], camera={"matrix": CAMERA["matrix"], "lens": 0.5625, "sensor_width": 3.4028235e38}, lights=LIGHTS
    )
    with pytest.raises(dial_core.InvalidSceneError, match="rays at 1x3 are not finite"):
        dial_core.Session(scene, 1, 3, max_passes=1)
