//! `dial_core.Scene`: the scene arrays and dicts of docs/binding-api.md into a built core scene.
use crate::convert::{f32_rows, u32_rows, Fields};
use crate::texture;
use crate::{detached, InvalidSceneError};
use dial::camera::SensorFit;
use dial::emitter::EnvironmentDesc;
use dial::scene::{InstancedMeshDesc, MeshAttributes, SceneTextures};
use dial::texture::Image;
use dial::{ApertureDesc, Border, CameraDesc, Component, Layer, LayerKind, LightDesc, LightShape, Material, Projection, SceneDesc};
use glam::{Mat4, Vec2, Vec3};
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::sync::Arc;

#[pyclass(module = "dial_core", frozen)]
pub struct Scene {
    pub inner: Arc<dial::Scene>,
}

#[pymethods]
impl Scene {
    #[new]
    #[pyo3(signature = (positions, triangles, material_ids, materials, camera, normals=None, lights=None, world=None, specular_threshold=None, transparent_background=false, uv_maps=None, color_attributes=None, tangents=None, images=None, environment=None, instanced_meshes=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        positions: &Bound<'_, PyAny>,
        triangles: &Bound<'_, PyAny>,
        material_ids: &Bound<'_, PyAny>,
        materials: &Bound<'_, PyAny>,
        camera: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        lights: Option<&Bound<'_, PyAny>>,
        world: Option<(f32, f32, f32)>,
        specular_threshold: Option<f32>,
        transparent_background: bool,
        uv_maps: Option<&Bound<'_, PyAny>>,
        color_attributes: Option<&Bound<'_, PyAny>>,
        tangents: Option<&Bound<'_, PyAny>>,
        images: Option<&Bound<'_, PyAny>>,
        environment: Option<&Bound<'_, PyAny>>,
        instanced_meshes: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Scene> {
        let uv_maps = texture::uv_maps(uv_maps)?;
        let color_attributes = texture::color_attributes(color_attributes)?;
        let tangents = texture::tangents(tangents)?;
        let images = texture::images(images)?;
        let environment = texture::environment(environment)?;
        let instanced_meshes = match instanced_meshes {
            Some(l) if !l.is_none() => {
                list(l, "instanced_meshes")?.iter().enumerate().map(|(i, m)| instanced_mesh(&m, i)).collect::<PyResult<_>>()?
            }
            _ => Vec::new(),
        };
        let desc = SceneDesc {
            positions: f32_rows::<3>(positions, "positions", &[3])?,
            triangles: u32_rows::<3>(triangles, "triangles", &[3])?,
            normals: normals
                .filter(|n| !n.is_none())
                .map(|n| f32_rows::<9>(n, "normals", &[3, 3]))
                .transpose()?
                .map(|rows| rows.into_iter().map(|r| [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]]).collect()),
            material_ids: u32_rows::<1>(material_ids, "material_ids", &[])?.into_iter().map(|m| m[0]).collect(),
            materials: list(materials, "materials")?.iter().enumerate().map(|(i, m)| material(&m, i)).collect::<PyResult<_>>()?,
            lights: match lights {
                Some(l) if !l.is_none() => list(l, "lights")?.iter().enumerate().map(|(i, l)| light(&l, i)).collect::<PyResult<_>>()?,
                _ => Vec::new(),
            },
            world: world.map(|w| Vec3::new(w.0, w.1, w.2)),
            camera: camera_desc(camera)?,
            specular_threshold: specular_threshold.unwrap_or(dial::material::SPECULAR_THRESHOLD),
            transparent_background,
            textures: Default::default(),
            environment: None,
            instanced_meshes,
        };
        let inner = detached(py, move || {
            let mut desc = desc;
            desc.textures = build_textures(uv_maps, color_attributes, tangents, images)?;
            desc.environment = environment.map(build_environment).transpose()?;
            dial::Scene::build(desc)
        })?;
        Ok(Scene { inner: Arc::new(inner) })
    }

    /// The same scene seen by another camera (a camera dict as `Scene` takes): a stereo eye
    /// or another border. The geometry, BVH and emitters are shared, not built again.
    fn with_camera(&self, py: Python<'_>, camera: &Bound<'_, PyAny>) -> PyResult<Scene> {
        let desc = camera_desc(camera)?;
        let inner = self.inner.clone();
        let view = detached(py, move || inner.with_camera(&desc))?;
        Ok(Scene { inner: Arc::new(view) })
    }

    /// Whether the image has an alpha other than 1 somewhere (a transparent background or a
    /// holdout): Session.image()'s alpha channel is then worth reading.
    #[getter]
    fn has_alpha(&self) -> bool {
        self.inner.has_alpha
    }

    #[getter]
    fn triangle_count(&self) -> usize {
        self.inner.triangle_count()
    }

    #[getter]
    fn emitter_count(&self) -> usize {
        self.inner.emitters.len()
    }

    #[getter]
    fn material_names(&self) -> Vec<String> {
        self.inner.materials.iter().map(|m| m.name.clone()).collect()
    }
}

/// The mip-map pyramids are built here, with the GIL released.
fn build_textures(
    uv_maps: Vec<Vec<[[f32; 2]; 3]>>,
    color_attributes: Vec<Vec<[[f32; 4]; 3]>>,
    tangents: Vec<Vec<[[f32; 4]; 3]>>,
    images: Vec<texture::ImageData>,
) -> dial::error::Result<SceneTextures> {
    let images = images
        .into_iter()
        .enumerate()
        .map(|(i, d)| Image::new(d.width, d.height, d.texels).ok_or_else(|| dial::DialError::InvalidScene(format!("images[{i}] is empty"))))
        .collect::<dial::error::Result<Vec<_>>>()?;
    Ok(SceneTextures { attributes: MeshAttributes { uv_maps, color_attributes, tangents }, images })
}

/// One dict of `instanced_meshes`: a mesh in object space and its instances' transforms.
fn instanced_mesh(obj: &Bound<'_, PyAny>, index: usize) -> PyResult<InstancedMeshDesc> {
    let f = Fields::new(obj, format!("instanced_meshes[{index}]"))?;
    let name = |key: &str| format!("{}['{key}']", f.what());
    let required = |key: &str| f.item(key)?.ok_or_else(|| InvalidSceneError::new_err(format!("{} is missing", name(key))));
    let normals = f
        .item("normals")?
        .map(|n| f32_rows::<9>(&n, &name("normals"), &[3, 3]))
        .transpose()?
        .map(|rows| rows.into_iter().map(|r| [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]]).collect());
    let transforms = f32_rows::<12>(&required("transforms")?, &name("transforms"), &[3, 4])?
        .into_iter()
        .map(|r| [[r[0], r[1], r[2], r[3]], [r[4], r[5], r[6], r[7]], [r[8], r[9], r[10], r[11]]])
        .collect();
    let attributes = MeshAttributes {
        uv_maps: texture::uv_maps(f.item("uv_maps")?.as_ref())?,
        color_attributes: texture::color_attributes(f.item("color_attributes")?.as_ref())?,
        tangents: texture::tangents(f.item("tangents")?.as_ref())?,
    };
    let mesh = InstancedMeshDesc {
        positions: f32_rows::<3>(&required("positions")?, &name("positions"), &[3])?,
        triangles: u32_rows::<3>(&required("triangles")?, &name("triangles"), &[3])?,
        normals,
        material_ids: u32_rows::<1>(&required("material_ids")?, &name("material_ids"), &[])?.into_iter().map(|m| m[0]).collect(),
        attributes,
        transforms,
    };
    f.no_unknown_keys()?;
    Ok(mesh)
}

fn build_environment(e: texture::EnvironmentData) -> dial::error::Result<EnvironmentDesc> {
    let image = match e.source {
        texture::EnvironmentSource::Image(i) => Image::new(i.width, i.height, i.texels)
            .ok_or_else(|| dial::DialError::InvalidScene("environment['image'] is empty".to_string()))?,
        texture::EnvironmentSource::Sky(sky) => sky.bake()?,
    };
    Ok(EnvironmentDesc { image, strength: e.strength, to_map: e.to_map, interpolation: e.interpolation })
}

fn list<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyList>> {
    obj.cast::<PyList>().cloned().map_err(|_| InvalidSceneError::new_err(format!("{what} must be a list")))
}

fn material(obj: &Bound<'_, PyAny>, index: usize) -> PyResult<Material> {
    let f = Fields::new(obj, format!("materials[{index}]"))?;
    let name: String = f.get_or("name", format!("material {index}"))?;
    let f = Fields::new(obj, format!("material '{name}'"))?;
    let emission = match f.item("emission")? {
        Some(_) => f.vec3("emission")?,
        None => Vec3::ZERO,
    };
    let mut components = Vec::new();
    if let Some(cs) = f.item("components")? {
        for (ci, c) in list(&cs, &format!("{}['components']", f.what()))?.iter().enumerate() {
            let cf = Fields::new(&c, format!("{} component {ci}", f.what()))?;
            let mut layers = Vec::new();
            for (li, l) in
                list(&cf.item("layers")?.ok_or_else(|| InvalidSceneError::new_err(format!("{} has no 'layers'", cf.what())))?, "layers")?
                    .iter()
                    .enumerate()
            {
                layers.push(layer(&l, &format!("{} layer {li}", cf.what()))?);
            }
            components.push(Component { weight: cf.finite("weight", Some(1.0))?, layers });
            cf.no_unknown_keys()?;
        }
    }
    let dispersion = f.finite("dispersion", Some(0.0))?;
    let textures = f.item("textures")?.map(|t| texture::textures(&t, f.what())).transpose()?;
    let camera = dial::material::CameraResponse { holdout: f.finite("holdout", Some(0.0))?, visible: f.get_or("camera_visible", true)? };
    let transparency = f.finite("transparency", Some(0.0))?;
    f.item("name")?;
    f.no_unknown_keys()?;
    Ok(Material {
        name,
        components,
        emission,
        dispersion,
        specular_threshold: dial::material::SPECULAR_THRESHOLD,
        camera,
        transparency,
        textures,
    })
}

fn layer(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Layer> {
    let f = Fields::new(obj, what)?;
    let kind = match f.get::<String>("kind")?.as_str() {
        "reflect" => LayerKind::Reflect,
        "transmit" => LayerKind::Transmit,
        other => return Err(InvalidSceneError::new_err(format!("{what}: kind '{other}' is neither 'reflect' nor 'transmit'"))),
    };
    let layer = Layer {
        kind,
        kappa: f.finite("kappa", None)?,
        color: f.vec3("color")?,
        ior: f.finite("ior", Some(1.5))?,
        weight: f.finite("weight", Some(1.0))?,
        fresnel: f.get_or("fresnel", false)?,
    };
    f.no_unknown_keys()?;
    Ok(layer)
}

fn light(obj: &Bound<'_, PyAny>, index: usize) -> PyResult<LightDesc> {
    let f = Fields::new(obj, format!("lights[{index}]"))?;
    let kind: String = f.get("type")?;
    let shape = match kind.as_str() {
        "point" => LightShape::Point { radius: f.finite("radius", Some(0.0))?, soft_falloff: f.get_or("soft_falloff", true)? },
        "spot" => LightShape::Spot {
            radius: f.finite("radius", Some(0.0))?,
            spot_size: f.finite("spot_size", None)?,
            blend: f.finite("spot_blend", Some(0.0))?,
            soft_falloff: f.get_or("soft_falloff", true)?,
        },
        "sun" => LightShape::Sun { angle: f.finite("angle", Some(0.0))? },
        "area" => {
            let shape: String = f.get_or("shape", "square".to_string())?;
            let size_u = f.finite("size_u", None)?;
            let (ellipse, size_v) = match shape.as_str() {
                "square" | "disk" => (shape == "disk", equal_side(&f, size_u, &shape, index)?),
                "rectangle" => (false, f.finite("size_v", None)?),
                "ellipse" => (true, f.finite("size_v", None)?),
                other => return Err(InvalidSceneError::new_err(format!("lights[{index}]: unknown area shape '{other}'"))),
            };
            LightShape::Area { ellipse, size_u, size_v }
        }
        other => return Err(InvalidSceneError::new_err(format!("lights[{index}]: unknown light type '{other}'"))),
    };
    let axis = |k: &str, d: Vec3| -> PyResult<Vec3> {
        if f.item(k)?.is_some() {
            f.vec3(k)
        } else {
            Ok(d)
        }
    };
    let light = LightDesc {
        shape,
        power: f.vec3("power")?,
        position: axis("position", Vec3::ZERO)?,
        direction: axis("direction", Vec3::NEG_Z)?,
        axis_u: axis("axis_u", Vec3::X)?,
        axis_v: axis("axis_v", Vec3::Y)?,
    };
    f.no_unknown_keys()?;
    Ok(light)
}

/// A square's or disk's second side: `size_v` may be given, and must then equal `size_u`.
fn equal_side(f: &Fields<'_, '_>, size_u: f32, shape: &str, index: usize) -> PyResult<f32> {
    let size_v = f.finite("size_v", Some(size_u))?;
    if size_v != size_u {
        let wider = if shape == "disk" { "ellipse" } else { "rectangle" };
        return Err(InvalidSceneError::new_err(format!(
            "lights[{index}]: a {shape} has equal sides but size_u = {size_u} and size_v = {size_v}; use shape '{wider}'"
        )));
    }
    Ok(size_v)
}

fn camera_desc(obj: &Bound<'_, PyAny>) -> PyResult<CameraDesc> {
    let f = Fields::new(obj, "camera")?;
    let d = CameraDesc::default();
    let projection = match f.get_or("type", "persp".to_string())?.as_str() {
        "persp" => Projection::Perspective,
        "ortho" => Projection::Orthographic,
        other => return Err(InvalidSceneError::new_err(format!("camera type '{other}' is not supported (persp, ortho)"))),
    };
    let m: Vec<f32> = f.get("matrix")?;
    if m.len() != 16 {
        return Err(InvalidSceneError::new_err(format!("camera['matrix'] must have 16 floats, got {}", m.len())));
    }
    // Row-major from Python; glam is column-major.
    let camera_to_world = Mat4::from_cols_slice(&m).transpose();
    let sensor_fit = match f.get_or("sensor_fit", "AUTO".to_string())?.as_str() {
        "AUTO" => SensorFit::Auto,
        "HORIZONTAL" => SensorFit::Horizontal,
        "VERTICAL" => SensorFit::Vertical,
        other => return Err(InvalidSceneError::new_err(format!("camera sensor_fit '{other}' is unknown"))),
    };
    let pa: (f32, f32) = f.get_or("pixel_aspect", (1.0, 1.0))?;
    let aperture = match f.item("dof")? {
        None => None,
        Some(dof) => {
            let g = Fields::new(&dof, "camera['dof']")?;
            let aperture = ApertureDesc {
                focus_distance: g.finite("focus_distance", None)?,
                fstop: g.finite("fstop", None)?,
                blades: g.get_or("blades", 0u32)?,
                rotation: g.finite("rotation", Some(0.0))?,
                ratio: g.finite("ratio", Some(1.0))?,
            };
            g.no_unknown_keys()?;
            Some(aperture)
        }
    };
    let border = match f.item("border")? {
        None => None,
        Some(border) => {
            let g = Fields::new(&border, "camera['border']")?;
            let border = Border { full_width: g.get("full_width")?, full_height: g.get("full_height")?, x: g.get("x")?, y: g.get("y")? };
            g.no_unknown_keys()?;
            Some(border)
        }
    };
    let camera = CameraDesc {
        projection,
        camera_to_world,
        lens: f.finite("lens", Some(d.lens))?,
        sensor_width: f.finite("sensor_width", Some(d.sensor_width))?,
        sensor_height: f.finite("sensor_height", Some(d.sensor_height))?,
        sensor_fit,
        shift: Vec2::new(f.finite("shift_x", Some(0.0))?, f.finite("shift_y", Some(0.0))?),
        ortho_scale: f.finite("ortho_scale", Some(d.ortho_scale))?,
        clip_start: f.finite("clip_start", Some(d.clip_start))?,
        clip_end: f.finite("clip_end", Some(d.clip_end))?,
        pixel_aspect: Vec2::new(pa.0, pa.1),
        aperture,
        border,
    };
    f.no_unknown_keys()?;
    Ok(camera)
}
