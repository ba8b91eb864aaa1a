//! The scene's texture data (`uv_maps`, `color_attributes`, `images`) and a material's
//! `"textures"` dict (docs/binding-api.md) into the core's `SceneTextures` and `Textures`.
use crate::convert::Fields;
use crate::InvalidSceneError;
use dial::emitter::{PreethamSky, Sky, SkyDesc, SkyModel};
use dial::material::textured::{Input, Textures};
use dial::texture::program::{Blend, ColorRamp, MathOp, NormalSpace, Op, Program, RampInterpolation, VectorOp};
use dial::texture::{Extension, Interpolation, Texels};
use glam::{Mat3, Mat4, Vec3, Vec4};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::sync::Arc;

/// An image as received: its size and texels; the mip-map pyramid is built with the GIL released.
pub struct ImageData {
    pub width: u32,
    pub height: u32,
    pub texels: Texels,
}

fn err(message: String) -> PyErr {
    InvalidSceneError::new_err(message)
}

fn list<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyList>> {
    obj.cast::<PyList>().cloned().map_err(|_| err(format!("{what} must be a list")))
}

/// `uv_maps`: a list of float32 (T, 3, 2) arrays, each UV map's (u, v) at every triangle's corners.
pub fn uv_maps(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Vec<[[f32; 2]; 3]>>> {
    maps(obj, "uv_maps", |item, name| {
        let rows = crate::convert::f32_rows::<6>(item, name, &[3, 2])?;
        Ok(rows.into_iter().map(|r| [[r[0], r[1]], [r[2], r[3]], [r[4], r[5]]]).collect())
    })
}

/// `color_attributes`: a list of float32 (T, 3, 4) arrays, linear RGBA at every triangle's corners.
pub fn color_attributes(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Vec<[[f32; 4]; 3]>>> {
    maps(obj, "color_attributes", |item, name| {
        let rows = crate::convert::f32_rows::<12>(item, name, &[3, 4])?;
        Ok(rows.into_iter().map(|r| [[r[0], r[1], r[2], r[3]], [r[4], r[5], r[6], r[7]], [r[8], r[9], r[10], r[11]]]).collect())
    })
}

/// `tangents`: a list of float32 (T, 3, 4) arrays, each tangent map's tangent (xyz, world space)
/// and bitangent sign (w) at every triangle's corners.
pub fn tangents(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Vec<[[f32; 4]; 3]>>> {
    maps(obj, "tangents", |item, name| {
        let rows = crate::convert::f32_rows::<12>(item, name, &[3, 4])?;
        Ok(rows.into_iter().map(|r| [[r[0], r[1], r[2], r[3]], [r[4], r[5], r[6], r[7]], [r[8], r[9], r[10], r[11]]]).collect())
    })
}

fn maps<T>(obj: Option<&Bound<'_, PyAny>>, name: &str, read: impl Fn(&Bound<'_, PyAny>, &str) -> PyResult<T>) -> PyResult<Vec<T>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Vec::new()) };
    list(obj, name)?.iter().enumerate().map(|(k, item)| read(&item, &format!("{name}[{k}]"))).collect()
}

/// `images`: a list of dicts {"pixels": (H, W, 4) array, "colorspace": ...}, bottom row first.
pub fn images(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<ImageData>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Vec::new()) };
    list(obj, "images")?.iter().enumerate().map(|(i, item)| image(&item, &format!("images[{i}]"))).collect()
}

/// The world's Environment Texture as received (`Scene(environment=)`).
pub struct EnvironmentData {
    pub source: EnvironmentSource,
    pub strength: Vec3,
    pub to_map: Mat3,
    pub interpolation: Interpolation,
}

/// Where the environment's radiance comes from: an image, or a Sky Texture baked to one.
pub enum EnvironmentSource {
    Image(ImageData),
    Sky(Sky),
}

/// `environment`: {"image": an image dict (float32 or uint8 RGBA, bottom row first) or "sky": a
/// sky dict, "strength": (r, g, b), "rotation": 9 floats row-major (world direction -> the
/// image's frame), "interpolation"}.
pub fn environment(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<EnvironmentData>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let f = Fields::new(obj, "environment")?;
    let source = match (f.item("image")?, f.item("sky")?) {
        (Some(image_dict), None) => EnvironmentSource::Image(image(&image_dict, "environment['image']")?),
        (None, Some(sky_dict)) => EnvironmentSource::Sky(sky(&sky_dict)?),
        (Some(_), Some(_)) => return Err(err("environment has both an 'image' and a 'sky'".to_string())),
        (None, None) => return Err(err("environment has neither an 'image' nor a 'sky'".to_string())),
    };
    let strength: (f32, f32, f32) = f.get_or("strength", (1.0, 1.0, 1.0))?;
    let strength = Vec3::new(strength.0, strength.1, strength.2);
    if !strength.is_finite() || strength.min_element() < 0.0 {
        return Err(err(format!("environment: strength {strength} must be finite and non-negative")));
    }
    let rotation: Vec<f32> = f.get_or("rotation", vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])?;
    if rotation.len() != 9 || rotation.iter().any(|v| !v.is_finite()) {
        return Err(err("environment: rotation must be 9 finite numbers (a row-major 3x3 matrix)".to_string()));
    }
    let to_map = Mat3::from_cols_array(&rotation.try_into().unwrap()).transpose();
    let interpolation = match f.get_or("interpolation", "linear".to_string())?.as_str() {
        "closest" => Interpolation::Closest,
        "linear" => Interpolation::Linear,
        "cubic" => Interpolation::Cubic,
        other => return Err(err(format!("environment: interpolation '{other}' is not closest, linear or cubic"))),
    };
    f.no_unknown_keys()?;
    Ok(Some(EnvironmentData { source, strength, to_map, interpolation }))
}

/// A Sky Texture's settings: {"model": "multiple_scattering" | "single_scattering", "sun_disc",
/// "sun_size", "sun_intensity", "sun_elevation", "sun_rotation", "altitude", "air_density",
/// "aerosol_density", "ozone_density"} or {"model": "preetham", "turbidity", "sun_direction"},
/// in the node's units; Blender's defaults where absent.
pub fn sky(obj: &Bound<'_, PyAny>) -> PyResult<Sky> {
    let f = Fields::new(obj, "environment['sky']")?;
    let model = match f.get_or("model", "multiple_scattering".to_string())?.as_str() {
        "multiple_scattering" => SkyModel::MultipleScattering,
        "single_scattering" => SkyModel::SingleScattering,
        "preetham" => {
            let sun: (f32, f32, f32) = f.get_or("sun_direction", (0.0, 0.0, 1.0))?;
            let preetham = PreethamSky { turbidity: f.get_or("turbidity", 2.2)?, sun_direction: Vec3::new(sun.0, sun.1, sun.2) };
            f.no_unknown_keys()?;
            return Ok(Sky::Preetham(preetham));
        }
        other => {
            let expected = "'multiple_scattering', 'single_scattering' or 'preetham'";
            return Err(err(format!("sky: model '{other}' is not {expected}")));
        }
    };
    let desc = SkyDesc {
        model,
        sun_disc: f.get_or("sun_disc", true)?,
        sun_size: f.get_or("sun_size", 0.009_512)?,
        sun_intensity: f.get_or("sun_intensity", 1.0)?,
        sun_elevation: f.get_or("sun_elevation", 15f32.to_radians())?,
        sun_rotation: f.get_or("sun_rotation", 0.0)?,
        altitude: f.get_or("altitude", 100.0)?,
        air_density: f.get_or("air_density", 1.0)?,
        aerosol_density: f.get_or("aerosol_density", 1.0)?,
        ozone_density: f.get_or("ozone_density", 1.0)?,
    };
    f.no_unknown_keys()?;
    Ok(Sky::Physical(desc))
}

fn image(obj: &Bound<'_, PyAny>, label: &str) -> PyResult<ImageData> {
    let f = Fields::new(obj, label.to_string())?;
    let colorspace: String = f.get_or("colorspace", "linear".to_string())?;
    let pixels = f.item("pixels")?.ok_or_else(|| err(format!("{label} has no 'pixels'")))?;
    f.item("name")?;
    f.no_unknown_keys()?;
    let shape_error = |shape: &[usize]| err(format!("{label}['pixels'] must have shape (H, W, 4), got {shape:?}"));
    if let Ok(arr) = pixels.extract::<PyReadonlyArrayDyn<u8>>() {
        let shape = arr.shape().to_vec();
        if shape.len() != 3 || shape[2] != 4 || shape[0] == 0 || shape[1] == 0 {
            return Err(shape_error(&shape));
        }
        let bytes: Vec<u8> = arr.as_array().iter().copied().collect();
        let texels: Vec<[u8; 4]> = bytes.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        let texels = match colorspace.as_str() {
            "srgb" => Texels::Srgb8(texels),
            "linear" => Texels::Linear8(texels),
            other => return Err(err(format!("{label}: colorspace '{other}' is neither 'srgb' nor 'linear'"))),
        };
        return Ok(ImageData { width: shape[1] as u32, height: shape[0] as u32, texels });
    }
    let arr: PyReadonlyArrayDyn<f32> =
        pixels.extract().map_err(|_| err(format!("{label}['pixels'] must be a uint8 or float32 numpy array")))?;
    let shape = arr.shape().to_vec();
    if shape.len() != 3 || shape[2] != 4 || shape[0] == 0 || shape[1] == 0 {
        return Err(shape_error(&shape));
    }
    if colorspace != "linear" {
        return Err(err(format!("{label}: float pixels must be linear (colorspace 'linear'), not '{colorspace}'")));
    }
    let floats: Vec<f32> = arr.as_array().iter().copied().collect();
    let texels = floats.chunks_exact(4).map(|c| Vec4::new(c[0], c[1], c[2], c[3])).collect();
    Ok(ImageData { width: shape[1] as u32, height: shape[0] as u32, texels: Texels::Float(texels) })
}

/// A material's `"textures"`: {"ops": [op dicts], "bindings": [binding dicts]}.
pub fn textures(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Arc<Textures>> {
    let f = Fields::new(obj, format!("{what} textures"))?;
    let ops_list = f.item("ops")?.ok_or_else(|| err(format!("{} has no 'ops'", f.what())))?;
    let ops =
        list(&ops_list, "ops")?.iter().enumerate().map(|(i, o)| op(&o, &format!("{} op {i}", f.what()))).collect::<PyResult<Vec<_>>>()?;
    let program = Program::new(ops).map_err(|e| err(format!("{}: {e}", f.what())))?;
    let bindings_list = f.item("bindings")?.ok_or_else(|| err(format!("{} has no 'bindings'", f.what())))?;
    let bindings = list(&bindings_list, "bindings")?
        .iter()
        .enumerate()
        .map(|(i, b)| binding(&b, &format!("{} binding {i}", f.what())))
        .collect::<PyResult<Vec<_>>>()?;
    f.no_unknown_keys()?;
    Ok(Arc::new(Textures { program, bindings }))
}

fn binding(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Input, u16)> {
    let f = Fields::new(obj, what)?;
    let component: u16 = f.get_or("component", 0)?;
    let layer: u16 = f.get_or("layer", 0)?;
    let input = match f.get::<String>("input")?.as_str() {
        "component_weight" => Input::ComponentWeight { component },
        "layer_color" => Input::LayerColor { component, layer },
        "layer_roughness" => Input::LayerRoughness { component, layer },
        "layer_weight" => Input::LayerWeight { component, layer },
        "layer_ior" => Input::LayerIor { component, layer },
        "layer_specular_level" => Input::LayerSpecularLevel { component, layer, ior: f.finite("ior", None)? },
        "emission" => Input::Emission,
        "normal" => Input::Normal,
        "transparency" => Input::Transparency,
        other => return Err(err(format!("{what}: unknown input '{other}'"))),
    };
    let value: u16 = f.get("value")?;
    f.no_unknown_keys()?;
    Ok((input, value))
}

fn op(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Op> {
    let f = Fields::new(obj, what)?;
    let reg = |key: &str| f.get::<u16>(key);
    let name: String = f.get("op")?;
    let op = match name.as_str() {
        "constant" => {
            let v: (f32, f32, f32, f32) = f.get("value")?;
            let v = Vec4::new(v.0, v.1, v.2, v.3);
            if !v.is_finite() {
                return Err(err(format!("{what}: value {v} is not finite")));
            }
            Op::Constant(v)
        }
        "uv" => Op::Uv(f.get("map")?),
        "attribute" => Op::Attribute(f.get("attribute")?),
        "mapping" => {
            let m: Vec<f32> = f.get("matrix")?;
            if m.len() != 16 || m.iter().any(|x| !x.is_finite()) {
                return Err(err(format!("{what}: 'matrix' must be 16 finite numbers (row-major 4×4)")));
            }
            let matrix = Mat4::from_cols_slice(&m).transpose();
            Op::Mapping {
                vector: reg("vector")?,
                matrix,
                translate: f.get_or("translate", true)?,
                normalize: f.get_or("normalize", false)?,
            }
        }
        "image" => Op::Image {
            vector: reg("vector")?,
            image: f.get("image")?,
            interpolation: named(&f, "interpolation", INTERPOLATIONS)?,
            extension: named(&f, "extension", EXTENSIONS)?,
        },
        "tiled_image" => Op::TiledImage {
            vector: reg("vector")?,
            tiles: tile_list(&f, what)?,
            interpolation: named(&f, "interpolation", INTERPOLATIONS)?,
            extension: named(&f, "extension", EXTENSIONS)?,
        },
        "math" => {
            Op::Math { op: named(&f, "operation", MATH_OPS)?, a: reg("a")?, b: reg("b")?, c: reg("c")?, clamp: f.get_or("clamp", false)? }
        }
        "mix" => Op::Mix {
            blend: named(&f, "blend", BLENDS)?,
            factor: reg("factor")?,
            a: reg("a")?,
            b: reg("b")?,
            clamp_factor: f.get_or("clamp_factor", true)?,
            clamp_result: f.get_or("clamp_result", false)?,
        },
        "lerp" => Op::Lerp { factor: reg("factor")?, a: reg("a")?, b: reg("b")?, clamp_factor: f.get_or("clamp_factor", true)? },
        "ramp" => Op::Ramp { factor: reg("factor")?, ramp: ramp(&f, what)? },
        "channel" => Op::Channel { input: reg("input")?, channel: f.get("channel")? },
        "combine" => Op::Combine { x: reg("x")?, y: reg("y")?, z: reg("z")? },
        "invert" => Op::Invert { factor: reg("factor")?, color: reg("color")? },
        "luminance" => Op::Luminance(reg("input")?),
        "vector_math" => Op::VectorMath { op: named(&f, "operation", VECTOR_OPS)?, a: reg("a")?, b: reg("b")? },
        "normal_map" => Op::NormalMap {
            color: reg("color")?,
            strength: reg("strength")?,
            space: match f.get::<String>("space")?.as_str() {
                "tangent" => NormalSpace::Tangent(f.get("tangent")?),
                "world" => NormalSpace::World,
                "object" => NormalSpace::Object(f.get("axes")?),
                other => return Err(err(format!("{what}: space '{other}' is not 'tangent', 'world' or 'object'"))),
            },
        },
        "bump" => Op::Bump {
            height: reg("height")?,
            strength: reg("strength")?,
            distance: reg("distance")?,
            normal: f.get_or::<Option<u16>>("normal", None)?,
            invert: f.get_or("invert", false)?,
        },
        other => return Err(err(format!("{what}: unknown op '{other}'"))),
    };
    f.no_unknown_keys()?;
    Ok(op)
}

/// `tiles`: [(tile number, image index), ...] as tuples or two-item lists.
fn tile_list(f: &Fields<'_, '_>, what: &str) -> PyResult<Vec<(u32, u32)>> {
    let pairs: Vec<Vec<u32>> = f.get("tiles")?;
    pairs
        .into_iter()
        .map(|p| match p[..] {
            [number, image] => Ok((number, image)),
            _ => Err(err(format!("{what}: each tile is [number, image]"))),
        })
        .collect()
}

fn ramp(f: &Fields<'_, '_>, what: &str) -> PyResult<ColorRamp> {
    let positions: Vec<f32> = f.get("positions")?;
    let colors: Vec<(f32, f32, f32, f32)> = f.get("colors")?;
    if positions.len() != colors.len() || positions.iter().any(|p| !p.is_finite()) {
        return Err(err(format!("{what}: a ramp needs as many finite positions as colours")));
    }
    let stops = positions.into_iter().zip(colors).map(|(p, c)| (p, Vec4::new(c.0, c.1, c.2, c.3))).collect();
    let interpolation = named(
        f,
        "interpolation",
        &[("constant", RampInterpolation::Constant), ("linear", RampInterpolation::Linear), ("ease", RampInterpolation::Ease)],
    )?;
    Ok(ColorRamp { stops, interpolation })
}

fn named<T: Copy>(f: &Fields<'_, '_>, key: &str, table: &[(&str, T)]) -> PyResult<T> {
    let name: String = f.get(key)?;
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| {
        let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
        err(format!("{}: {key} '{name}' is not one of {}", f.what(), names.join(", ")))
    })
}

const INTERPOLATIONS: &[(&str, Interpolation)] =
    &[("closest", Interpolation::Closest), ("linear", Interpolation::Linear), ("cubic", Interpolation::Cubic)];
const EXTENSIONS: &[(&str, Extension)] =
    &[("repeat", Extension::Repeat), ("extend", Extension::Extend), ("clip", Extension::Clip), ("mirror", Extension::Mirror)];

/// Blender's Math operations (their identifiers in lower case).
const MATH_OPS: &[(&str, MathOp)] = &[
    ("add", MathOp::Add),
    ("subtract", MathOp::Subtract),
    ("multiply", MathOp::Multiply),
    ("divide", MathOp::Divide),
    ("multiply_add", MathOp::MultiplyAdd),
    ("power", MathOp::Power),
    ("logarithm", MathOp::Logarithm),
    ("sqrt", MathOp::Sqrt),
    ("inverse_sqrt", MathOp::InverseSqrt),
    ("absolute", MathOp::Absolute),
    ("exponent", MathOp::Exponent),
    ("minimum", MathOp::Minimum),
    ("maximum", MathOp::Maximum),
    ("less_than", MathOp::LessThan),
    ("greater_than", MathOp::GreaterThan),
    ("sign", MathOp::Sign),
    ("compare", MathOp::Compare),
    ("round", MathOp::Round),
    ("floor", MathOp::Floor),
    ("ceil", MathOp::Ceil),
    ("trunc", MathOp::Truncate),
    ("fract", MathOp::Fraction),
    ("modulo", MathOp::Modulo),
    ("floored_modulo", MathOp::FlooredModulo),
    ("wrap", MathOp::Wrap),
    ("snap", MathOp::Snap),
    ("pingpong", MathOp::PingPong),
    ("sine", MathOp::Sine),
    ("cosine", MathOp::Cosine),
    ("tangent", MathOp::Tangent),
    ("arcsine", MathOp::Arcsine),
    ("arccosine", MathOp::Arccosine),
    ("arctangent", MathOp::Arctangent),
    ("arctan2", MathOp::Arctan2),
    ("radians", MathOp::Radians),
    ("degrees", MathOp::Degrees),
];

/// Blender's Mix blend types (lower case) that Dial evaluates.
const BLENDS: &[(&str, Blend)] = &[
    ("mix", Blend::Mix),
    ("darken", Blend::Darken),
    ("multiply", Blend::Multiply),
    ("burn", Blend::Burn),
    ("lighten", Blend::Lighten),
    ("screen", Blend::Screen),
    ("dodge", Blend::Dodge),
    ("add", Blend::Add),
    ("overlay", Blend::Overlay),
    ("subtract", Blend::Subtract),
    ("divide", Blend::Divide),
    ("difference", Blend::Difference),
    ("exclusion", Blend::Exclusion),
    ("linear_light", Blend::LinearLight),
    ("soft_light", Blend::SoftLight),
];

const VECTOR_OPS: &[(&str, VectorOp)] = &[
    ("add", VectorOp::Add),
    ("subtract", VectorOp::Subtract),
    ("multiply", VectorOp::Multiply),
    ("divide", VectorOp::Divide),
    ("scale", VectorOp::Scale),
    ("minimum", VectorOp::Minimum),
    ("maximum", VectorOp::Maximum),
];

/// sky_texture(sky) -> float32 (H, W, 4): a Sky Texture (a sky dict as `environment['sky']`
/// takes) baked as the environment light receives it: linear Rec. 709, equirectangular, bottom
/// row first, the map's u = (atan2(y, x) - π) / -2π.
#[pyfunction]
pub fn sky_texture<'py>(py: Python<'py>, sky: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let desc = self::sky(sky)?;
    let image = crate::detached(py, move || desc.bake())?;
    let (w, h) = (image.width(), image.height());
    let pixels: Vec<f32> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).flat_map(|(x, y)| image.texel(x, y).to_array()).collect();
    Ok(PyArray1::from_vec(py, pixels).reshape([h as usize, w as usize, 4])?.into_any())
}
