//! Emitters: emissive triangles, Blender's point, spot, sun and area lights, and the world's
//! constant background. All of them are one closed `enum Light`.
//!
//! Units follow Blender so a scene lit in Cycles is as bright in Dial: mesh emission is
//! radiance (Emission Color × Strength, from both faces); point, spot and area lights take
//! their power in watts (a point light of P watts has intensity P/4π W/sr, a spot the same
//! before its cone mask, an area light of P watts radiance P/(π·area) from its front);
//! the sun takes irradiance in W/m² on a surface facing it.
//!
//! Next-event estimation picks one light by its estimated irradiance at the shading point
//! (`selection`); the primary VPLs pick one by power (built once per scene: the paper's
//! area × intensity PDF for triangles, extended to lights).
pub mod area;
pub mod emission;
pub mod environment;
pub mod point;
pub mod selection;
pub mod sky;
mod solid_angle;
pub mod sun;
pub mod triangle;

use crate::accel::TriangleVerts;
use crate::error::{DialError, Result};
use crate::material::textured::{CornerData, Footprint, SceneTextures, TrianglePoint};
use crate::material::Material;
use crate::math::luminance;
use crate::math::sampling::{uniform_triangle, Distribution1D};
use crate::ray::Ray;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

pub use area::AreaLight;
pub use emission::EmissionPoint;
pub use environment::{EnvironmentDesc, EnvironmentLight};
pub use point::PointLight;
pub use selection::LightChoice;
use selection::PointSelection;
pub use sky::{PreethamSky, Sky, SkyDesc, SkyModel};
pub use sun::SunLight;
pub use triangle::TriangleLight;

/// Blender's light types as the add-on describes them (world space).
#[derive(Clone, Debug, PartialEq)]
pub enum LightShape {
    /// A sphere of `radius` (0: a true point).
    Point { radius: f32, soft_falloff: bool },
    /// A point light masked by a cone of full angle `spot_size`, softened by `blend`.
    Spot { radius: f32, spot_size: f32, blend: f32, soft_falloff: bool },
    /// A distant light of angular diameter `angle` (radians).
    Sun { angle: f32 },
    /// A one-sided rectangle or ellipse of full extents `size_u` × `size_v`.
    Area { ellipse: bool, size_u: f32, size_v: f32 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct LightDesc {
    pub shape: LightShape,
    /// Watts per channel (W/m² for the sun): colour × energy × 2^exposure.
    pub power: Vec3,
    pub position: Vec3,
    /// The direction the light points along (the light object's −Z).
    pub direction: Vec3,
    /// The light object's X and Y axes (area lights' extents, spot orientation).
    pub axis_u: Vec3,
    pub axis_v: Vec3,
}

impl LightDesc {
    pub fn validate(&self) -> std::result::Result<(), String> {
        let finite = self.power.is_finite()
            && self.position.is_finite()
            && self.direction.is_finite()
            && self.axis_u.is_finite()
            && self.axis_v.is_finite();
        if !finite {
            return Err("has a non-finite value".into());
        }
        if self.power.min_element() < 0.0 {
            return Err(format!("power {:?} is negative", self.power));
        }
        // Estimates from a light of f32::MAX watts overflowed to infinity.
        if self.power.max_element() > crate::limits::MAX_LIGHT_POWER {
            return Err(format!("power {:?} is beyond the {:e} W Dial supports", self.power, crate::limits::MAX_LIGHT_POWER));
        }
        // As for the geometry (limits::MAX_COORDINATE): beyond it, points sampled on the light
        // and squared distances to it overflow f32.
        let max = crate::limits::MAX_COORDINATE;
        if self.position.abs().max_element() > max {
            return Err(format!("position {:?} lies beyond ±{max:e} m, which Dial does not support", self.position));
        }
        // Vectors the light normalises: too short, or so long that the length overflows.
        let normalisable = |v: Vec3| (1e-12..f32::INFINITY).contains(&v.length_squared());
        if !normalisable(self.direction) {
            return Err("has no direction".into());
        }
        if matches!(self.shape, LightShape::Area { .. }) && !(normalisable(self.axis_u) && normalisable(self.axis_v)) {
            return Err(format!("axis_u {:?} and axis_v {:?} must be non-zero", self.axis_u, self.axis_v));
        }
        let ok = match self.shape {
            LightShape::Point { radius, .. } => (0.0..=max).contains(&radius),
            LightShape::Spot { radius, spot_size, blend, .. } => {
                (0.0..=max).contains(&radius) && spot_size.is_finite() && spot_size >= 0.0 && blend.is_finite()
            }
            LightShape::Sun { angle } => angle.is_finite() && angle >= 0.0,
            LightShape::Area { size_u, size_v, .. } => (0.0..=max).contains(&size_u) && (0.0..=max).contains(&size_v),
        };
        if ok {
            Ok(())
        } else {
            Err(format!("{:?} has an out-of-range size or angle", self.shape))
        }
    }
}

#[derive(Clone, Debug)]
pub enum Light {
    Triangle(TriangleLight),
    Point(PointLight),
    Sun(SunLight),
    Area(AreaLight),
    /// Constant background radiance from every direction.
    World {
        radiance: Vec3,
    },
    /// The world's Environment Texture.
    Environment(Box<EnvironmentLight>),
}

/// A sampled connection from a shading point to a light.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Point on the light (for distant lights: the shading point's far direction is used instead).
    pub p: Vec3,
    /// Normal at `p` for surface lights (offsets the shadow ray's end), zero otherwise.
    pub n: Vec3,
    /// Whether the light is at infinity (shadow ray along `wi` without end).
    pub distant: bool,
    /// Incident radiance (for delta lights: irradiance-like intensity / d², already in units
    /// that make `li · f · cos / pdf` the estimate).
    pub li: Vec3,
    /// Solid-angle pdf, including the light-selection probability; for delta lights the
    /// selection probability alone.
    pub pdf: f32,
    pub delta: bool,
    /// For an emissive triangle with a textured emission: the point sampled, whose radiance
    /// the caller reads from the texture (`li` is then the triangle's mean).
    pub textured_at: Option<TrianglePoint>,
}

/// The scene's triangles with what makes them emit: their materials and what those
/// materials' textures read; and the instanced triangles whose material emits, each placed.
pub struct EmissiveSurfaces<'a> {
    pub tris: &'a [TriangleVerts],
    pub material_ids: &'a [u32],
    pub materials: &'a [Material],
    pub textures: &'a SceneTextures,
    pub instanced: Vec<InstancedEmitter<'a>>,
}

/// An instanced triangle whose material emits: its scene-wide index, world-space corners,
/// material and corner data.
pub struct InstancedEmitter<'a> {
    pub prim: u32,
    pub verts: TriangleVerts,
    pub material: u32,
    pub corners: CornerData<'a>,
}

/// Texture lookups per emissive triangle whose mean radiance sets its power (a 4 × 4 grid).
const EMISSION_ESTIMATE_GRID: u32 = 4;

impl EmissiveSurfaces<'_> {
    /// Triangle `prim`'s radiance: its material's, or for a textured emission the mean over a
    /// grid of points, each lookup filtered over its cell of the triangle, so that a feature
    /// smaller than the grid still counts.
    fn radiance(&self, prim: usize) -> (Vec3, bool) {
        let corners = CornerData { attributes: &self.textures.attributes, local: prim as u32, to_world: None };
        self.radiance_of(prim as u32, &self.tris[prim], self.material_ids[prim], corners)
    }

    fn radiance_of(&self, prim: u32, t: &TriangleVerts, material: u32, corners: CornerData) -> (Vec3, bool) {
        let material = &self.materials[material as usize];
        if !material.textures.as_ref().is_some_and(|t| t.emission_varies()) {
            return (material.emission, false);
        }
        let n = EMISSION_ESTIMATE_GRID;
        let footprint = Footprint { dpdx: (t.p1 - t.p0) / n as f32, dpdy: (t.p2 - t.p0) / n as f32 };
        let mut sum = Vec3::ZERO;
        for i in 0..n * n {
            let cell = Vec2::new((i % n) as f32 + 0.5, (i / n) as f32 + 0.5) / n as f32;
            let (b1, b2) = uniform_triangle(cell);
            let at = TrianglePoint { prim, b1, b2 };
            sum += self.textures.shade(material, t, corners, at, footprint).emission;
        }
        (sum / (n * n) as f32, true)
    }
}

/// Where a ray met an analytic light (point spheres and area lights are not in the BVH).
#[derive(Clone, Copy, Debug)]
pub struct LightHit {
    pub light: usize,
    pub t: f32,
    pub radiance: Vec3,
}

pub struct Emitters {
    pub lights: Vec<Light>,
    /// Light index of each of the scene's own triangles (by primitive id; NO_LIGHT where it
    /// does not emit), for MIS when a ray hits it.
    triangle_light: Vec<u32>,
    /// The same for the instanced triangles that emit (by scene-wide index).
    instanced_light: std::collections::HashMap<u32, u32>,
    selection: Distribution1D,
    at_point: PointSelection,
    distant: Vec<usize>,
    analytic_surfaces: Vec<usize>,
    /// Some light has an area or a solid angle that a ray can find: an emissive triangle, an
    /// area light, the world or a sun of non-zero angle.
    extended: bool,
}

const NO_LIGHT: u32 = u32::MAX;

impl Emitters {
    pub fn build(
        surfaces: &EmissiveSurfaces,
        descs: &[LightDesc],
        world: Option<Vec3>,
        environment: Option<EnvironmentDesc>,
        scene_center: Vec3,
        scene_radius: f32,
    ) -> Result<Emitters> {
        let mut lights = Vec::new();
        let mut triangle_light = vec![NO_LIGHT; surfaces.tris.len()];
        for (prim, t) in surfaces.tris.iter().enumerate() {
            let (radiance, textured) = surfaces.radiance(prim);
            if radiance.max_element() <= 0.0 {
                continue;
            }
            if let Some(l) = TriangleLight::new(prim as u32, t, radiance, textured) {
                triangle_light[prim] = lights.len() as u32;
                lights.push(Light::Triangle(l));
            }
        }
        let mut instanced_light = std::collections::HashMap::new();
        for e in &surfaces.instanced {
            let (radiance, textured) = surfaces.radiance_of(e.prim, &e.verts, e.material, e.corners);
            if radiance.max_element() <= 0.0 {
                continue;
            }
            if let Some(l) = TriangleLight::new(e.prim, &e.verts, radiance, textured) {
                instanced_light.insert(e.prim, lights.len() as u32);
                lights.push(Light::Triangle(l));
            }
        }
        for d in descs {
            if d.power.max_element() <= 0.0 {
                continue;
            }
            let light = match d.shape {
                LightShape::Point { radius, soft_falloff } => Light::Point(PointLight::new(d, radius, None, soft_falloff)),
                LightShape::Spot { radius, spot_size, blend, soft_falloff } => {
                    Light::Point(PointLight::new(d, radius, Some((spot_size, blend)), soft_falloff))
                }
                LightShape::Sun { angle } => Light::Sun(SunLight::new(d, angle)),
                LightShape::Area { ellipse, size_u, size_v } => match AreaLight::new(d, ellipse, size_u, size_v) {
                    Some(a) => Light::Area(a),
                    None => continue,
                },
            };
            lights.push(light);
        }
        if let Some(radiance) = world.filter(|w| w.max_element() > 0.0) {
            lights.push(Light::World { radiance });
        }
        if let Some(light) = environment.and_then(EnvironmentLight::new) {
            lights.push(Light::Environment(Box::new(light)));
        }
        let weights: Vec<f32> = lights.iter().map(|l| selection_weight(l, scene_radius)).collect();
        if weights.iter().any(|w| !w.is_finite()) {
            return Err(DialError::InvalidScene("an emitter's power is not finite (absurdly large strength?)".into()));
        }
        let distant = lights
            .iter()
            .enumerate()
            .filter(|(_, l)| matches!(l, Light::Sun(_) | Light::World { .. } | Light::Environment(_)))
            .map(|(i, _)| i)
            .collect();
        let analytic_surfaces = lights
            .iter()
            .enumerate()
            .filter(|(_, l)| matches!(l, Light::Point(p) if p.radius > 0.0) || matches!(l, Light::Area(_)))
            .map(|(i, _)| i)
            .collect();
        let _ = scene_center;
        let extended = lights.iter().any(|l| match l {
            Light::Triangle(_) | Light::Area(_) | Light::World { .. } | Light::Environment(_) => true,
            Light::Sun(s) => !s.is_delta(),
            Light::Point(_) => false,
        });
        let selection = Distribution1D::new(&weights);
        let at_point = PointSelection::new(&lights, (1e-4 * scene_radius).max(1e-12));
        Ok(Emitters { lights, triangle_light, instanced_light, selection, at_point, distant, analytic_surfaces, extended })
    }

    pub fn is_empty(&self) -> bool {
        self.selection.is_empty()
    }

    /// Whether some light has an area or a solid angle that a ray can find (an emissive
    /// triangle, an area light, the world, a sun of non-zero angle): not only points and
    /// delta suns.
    pub fn has_extended(&self) -> bool {
        self.extended
    }

    pub fn len(&self) -> usize {
        self.lights.len()
    }

    /// Whether some light is a surface a ray can hit (an area light, a point light of radius > 0).
    pub fn has_analytic_surfaces(&self) -> bool {
        !self.analytic_surfaces.is_empty()
    }

    /// Probability that light `i` is picked by power (the primary VPLs' choice).
    pub fn selection_pmf(&self, i: usize) -> f32 {
        if self.selection.is_empty() {
            0.0
        } else {
            self.selection.pmf(i)
        }
    }

    /// Probability that `choice` picks light `i` for a shading point at `p`.
    pub fn choice_pmf(&self, i: usize, p: Vec3, choice: LightChoice) -> f32 {
        match choice {
            LightChoice::AtPoint => self.at_point.pmf(i, p),
            LightChoice::ByPower => self.selection_pmf(i),
        }
    }

    /// Picks a light by power: its index and probability.
    pub fn sample_light(&self, u: f32) -> Option<(usize, f32)> {
        if self.selection.is_empty() {
            return None;
        }
        let (i, pmf, _) = self.selection.sample(u);
        Some((i, pmf))
    }

    /// Picks a light by its estimated irradiance at `p` (`LightChoice::AtPoint`) and samples a
    /// direction to it from `p`, on a surface of shading normal `n` (zero for none: an area
    /// light's samples are warped by the receiver's cosine, `AreaLight::sample_li`).
    pub fn sample_li(&self, p: Vec3, n: Vec3, u_select: f32, u: Vec2) -> Option<LightSample> {
        let (i, pmf) = self.at_point.sample(p, u_select)?;
        let mut s = match &self.lights[i] {
            Light::Triangle(t) => t.sample_li(p, n, u)?,
            Light::Point(l) => l.sample_li(p, u)?,
            Light::Sun(l) => l.sample_li(u)?,
            Light::Area(l) => l.sample_li(p, n, u)?,
            Light::World { radiance } => {
                let wi = crate::math::sampling::uniform_sphere(u);
                LightSample {
                    wi,
                    p: Vec3::ZERO,
                    n: Vec3::ZERO,
                    distant: true,
                    li: *radiance,
                    pdf: 1.0 / (4.0 * PI),
                    delta: false,
                    textured_at: None,
                }
            }
            Light::Environment(env) => {
                let (wi, pdf) = env.sample(u)?;
                LightSample { wi, p: Vec3::ZERO, n: Vec3::ZERO, distant: true, li: env.le(wi), pdf, delta: false, textured_at: None }
            }
        };
        s.pdf *= pmf;
        (s.pdf > 0.0 && s.li.is_finite()).then_some(s)
    }

    /// The emissive-triangle light of primitive `prim`, if it emits.
    pub fn triangle_light(&self, prim: u32) -> Option<usize> {
        let i = match self.triangle_light.get(prim as usize) {
            Some(&i) => i,
            None => *self.instanced_light.get(&prim)?,
        };
        (i != NO_LIGHT).then_some(i as usize)
    }

    /// Solid-angle pdf (with `choice`'s selection) that a light sample from `p` (shading
    /// normal `n`, as given to `sample_li`) produces the direction to the point `hit_p` on
    /// emissive triangle light `light`.
    pub fn pdf_li_triangle(&self, light: usize, p: Vec3, n: Vec3, hit_p: Vec3, choice: LightChoice) -> f32 {
        match &self.lights[light] {
            Light::Triangle(t) => self.choice_pmf(light, p, choice) * t.pdf_li(p, n, hit_p),
            _ => 0.0,
        }
    }

    /// The closest analytic surface light (sphere or area light) along the ray before `tmax`.
    pub fn intersect_analytic(&self, ray: &Ray, tmax: f32) -> Option<LightHit> {
        let mut best: Option<LightHit> = None;
        for &i in &self.analytic_surfaces {
            let limit = best.map_or(tmax, |b| b.t);
            let hit = match &self.lights[i] {
                Light::Point(l) => l.intersect(ray, limit),
                Light::Area(l) => l.intersect(ray, limit),
                _ => None,
            };
            if let Some((t, radiance)) = hit {
                best = Some(LightHit { light: i, t, radiance });
            }
        }
        best
    }

    /// Pdf (with `choice`'s selection) of sampling the analytic light `hit.light` in `dir`
    /// from `p` with shading normal `n` (as given to `sample_li`).
    pub fn pdf_li_analytic(&self, hit: &LightHit, p: Vec3, n: Vec3, dir: Vec3, choice: LightChoice) -> f32 {
        let pmf = self.choice_pmf(hit.light, p, choice);
        pmf * match &self.lights[hit.light] {
            Light::Point(l) => l.pdf_li(p),
            Light::Area(l) => l.pdf_li(p, n, p + dir * hit.t),
            _ => 0.0,
        }
    }

    /// Radiance from lights at infinity in unit direction `dir`, and for each such light the
    /// pdf (with `choice`'s selection) that a light sample from `p` has for that direction,
    /// where `from` is `Some((p, choice))`: a ray leaving a scattering vertex. A camera ray
    /// (`from` None) sees the world but not sun discs (Blender's lights are invisible to camera
    /// rays), and the pdf it gets is 0.
    pub fn escaped(&self, dir: Vec3, from: Option<(Vec3, LightChoice)>) -> Vec<(Vec3, f32)> {
        let lights_visible = from.is_some();
        self.distant
            .iter()
            .filter_map(|&i| {
                let pmf = from.map_or(0.0, |(p, choice)| self.choice_pmf(i, p, choice));
                match &self.lights[i] {
                    Light::World { radiance } => Some((*radiance, pmf / (4.0 * PI))),
                    Light::Environment(env) => Some((env.le(dir), pmf * env.pdf(dir))),
                    Light::Sun(s) if lights_visible => s.le(dir).map(|(l, pdf)| (l, pmf * pdf)),
                    _ => None,
                }
            })
            .collect()
    }
}

fn selection_weight(light: &Light, scene_radius: f32) -> f32 {
    let disc = PI * scene_radius * scene_radius;
    match light {
        Light::Triangle(t) => luminance(t.power()),
        Light::Point(l) => luminance(l.power),
        Light::Sun(l) => luminance(l.irradiance) * disc,
        Light::Area(l) => luminance(l.power()),
        Light::World { radiance } => luminance(*radiance) * PI * disc,
        Light::Environment(env) => luminance(env.mean_radiance()) * PI * disc,
    }
    .max(0.0)
}
