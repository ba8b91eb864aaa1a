//! The scene: [`SceneDesc`] holds plain owned arrays as the binding receives them;
//! [`Scene::build`] validates them and builds the BVH, the shading data and the emitters.
use crate::accel::{Accel, Hit, HitFilter, InstancedAccel, PacketScratch, TriangleVerts};
use crate::camera::{Camera, CameraDesc};
use crate::emitter::{EmissionPoint, EmissiveSurfaces, LightSample};
use crate::emitter::{Emitters, EnvironmentDesc, LightDesc};
use crate::error::{DialError, Result};
use crate::limits::MAX_COORDINATE;
use crate::material::cutout::{self, Opacity};
use crate::material::textured::Input;
pub use crate::material::textured::{CornerData, Footprint, MeshAttributes, SceneTextures, TrianglePoint};
use crate::material::Material;
use crate::ray::{offset_origin, spawn_offset, Ray};
use glam::{Vec2, Vec3};
use std::borrow::Cow;
use std::sync::Arc;

mod instanced;
pub use instanced::Located;
use instanced::{validate_instanced_mesh, Instanced};

#[derive(Clone, Debug)]
pub struct SceneDesc {
    /// World-space vertex positions, metres.
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Optional per-corner shading normals (world space), one triple per triangle.
    pub normals: Option<Vec<[[f32; 3]; 3]>>,
    pub material_ids: Vec<u32>,
    pub materials: Vec<Material>,
    pub lights: Vec<LightDesc>,
    /// Constant background radiance (colour × strength), W/(m² sr).
    pub world: Option<Vec3>,
    pub camera: CameraDesc,
    /// Film Transparent (`SceneShared::transparent_background`).
    pub transparent_background: bool,
    /// κ above which a layer is specular (the paper's 0.2), for every material.
    pub specular_threshold: f32,
    /// What the materials' texture programs read; empty for a scene without textures.
    pub textures: SceneTextures,
    /// The world's Environment Texture, lighting the scene beside (added to) `world`.
    pub environment: Option<EnvironmentDesc>,
    /// Meshes kept in object space and placed by transforms, beside the world-space
    /// triangles above; empty for a scene without instancing.
    pub instanced_meshes: Vec<InstancedMeshDesc>,
}

/// A mesh in object space and where its instances stand. Its triangles are named after the
/// scene's own, instance by instance (`accel::InstancedAccel`).
#[derive(Clone, Debug, Default)]
pub struct InstancedMeshDesc {
    /// Object-space vertex positions.
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Optional per-corner shading normals (object space), one triple per triangle.
    pub normals: Option<Vec<[[f32; 3]; 3]>>,
    pub material_ids: Vec<u32>,
    /// Corner data with as many maps of each kind as the scene's own
    /// (`SceneTextures::attributes`); tangents in object space.
    pub attributes: MeshAttributes,
    /// Each instance's object-to-world matrix, row-major, without the last row (0, 0, 0, 1).
    /// A singular one (a scale of 0) leaves nothing to see: that instance is not placed.
    pub transforms: Vec<[[f32; 4]; 3]>,
}

/// Geometry and shading data at a ray hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    pub p: Vec3,
    /// Unit geometric normal from the triangle's winding (p1-p0)×(p2-p0).
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    pub prim: u32,
    pub material: u32,
    /// Distance scale for spawning rays off this point without self-intersection.
    pub offset: f32,
    /// Barycentric weights of the triangle's second and third corners (textures read them).
    pub b1: f32,
    pub b2: f32,
}

impl SurfacePoint {
    /// Blender shades an opaque surface seen from behind as if seen from the front; only
    /// transmitting materials keep the side, which tells entering from leaving the medium.
    pub fn facing(mut self, wo: Vec3, material: &Material) -> SurfacePoint {
        if wo.dot(self.ng) < 0.0 && !material.is_transmissive() {
            self.ng = -self.ng;
            self.ns = -self.ns;
        }
        self
    }
}

/// A scene as one camera sees it: the shared geometry, materials and emitters (reached through
/// `Deref`) and the camera. `with_camera` makes another view of the same geometry (a stereo
/// eye) without building anything again.
pub struct Scene {
    shared: Arc<SceneShared>,
    pub camera: Camera,
}

impl std::ops::Deref for Scene {
    type Target = SceneShared;
    fn deref(&self) -> &SceneShared {
        &self.shared
    }
}

/// What every view of a scene shares: the BVH, the shading data and the emitters.
pub struct SceneShared {
    pub accel: Accel,
    shading_normals: Option<Vec<[Vec3; 3]>>,
    pub material_ids: Vec<u32>,
    pub materials: Vec<Material>,
    /// `Material::constant_diffuse` of each material, worked out once: gathering needs it
    /// for every eye vertex of every pass.
    constant_diffuse: Vec<Option<[Vec3; 2]>>,
    pub emitters: Emitters,
    textures: SceneTextures,
    /// Per material, how much of its surface stops rays (`cutout`); None when every
    /// triangle's material is opaque, and rays then take every triangle they cross.
    cutouts: Option<Vec<Opacity>>,
    /// Film Transparent: camera rays that leave the scene, straight or through surfaces light
    /// crosses unchanged, see no world and make the pixel transparent (alpha); the world still
    /// lights the scene.
    pub transparent_background: bool,
    /// Some triangle's material changes what camera rays see (`CameraResponse`: holdout or
    /// camera visibility): eye paths then check each camera hit.
    pub has_camera_response: bool,
    /// The image has an alpha other than 1 somewhere: a transparent background or a holdout.
    pub has_alpha: bool,
    /// Triangles whose material has a specular layer (κ above the threshold): the only
    /// geometry caustic photons and projection maps care about.
    pub specular_prims: Vec<u32>,
    /// Some material is dispersive and used by a triangle (lazy spectral work is needed).
    pub has_dispersion: bool,
    /// Some material used by a triangle has a perfect mirror or perfect refraction layer, or a
    /// κ a texture drives (which may reach 1): light a path tracer finds poorly (`choice`).
    pub has_delta_layers: bool,
    /// Centre and radius of a sphere bounding all geometry (for distant lights).
    pub bounds_center: Vec3,
    pub bounds_radius: f32,
    instanced: Instanced,
}

fn finite3(v: &[f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Scene {
    pub fn build(desc: SceneDesc) -> Result<Scene> {
        let (shared, camera) = SceneShared::build(desc)?;
        Ok(Scene { shared: Arc::new(shared), camera })
    }

    /// The same scene seen by another camera; the geometry is shared, not copied.
    pub fn with_camera(&self, camera: &CameraDesc) -> Result<Scene> {
        Ok(Scene { shared: self.shared.clone(), camera: Camera::new(camera)? })
    }
}

impl SceneShared {
    /// The shared part and the camera, checked in this order: the arrays, the camera, the emitters.
    fn build(mut desc: SceneDesc) -> Result<(SceneShared, Camera)> {
        validate(&desc)?;
        let instanced = Instanced::build(std::mem::take(&mut desc.instanced_meshes), desc.triangles.len())?;
        let pos = |i: u32| Vec3::from(desc.positions[i as usize]);
        let tris: Vec<TriangleVerts> =
            desc.triangles.iter().map(|t| TriangleVerts { p0: pos(t[0]), p1: pos(t[1]), p2: pos(t[2]) }).collect();
        let shading_normals =
            desc.normals.as_ref().map(|ns| ns.iter().map(|c| c.map(|n| Vec3::from(n).try_normalize().unwrap_or(Vec3::ZERO))).collect());
        let (bounds_center, bounds_radius) = bounding_sphere(&tris, instanced.world_bounds());
        let camera = Camera::new(&desc.camera)?;
        let mut materials = desc.materials;
        for m in &mut materials {
            if let Some(folded) = m.textures.as_ref().and_then(|t| t.fold_constant(m)) {
                *m = folded;
            }
            m.specular_threshold = desc.specular_threshold;
        }
        let surfaces = EmissiveSurfaces {
            tris: &tris,
            material_ids: &desc.material_ids,
            materials: &materials,
            textures: &desc.textures,
            instanced: instanced.emitters(&materials),
        };
        let emitters = Emitters::build(&surfaces, &desc.lights, desc.world, desc.environment.take(), bounds_center, bounds_radius)?;
        let mut in_use = vec![false; materials.len()];
        for &m in desc.material_ids.iter().chain(instanced.used_material_ids()) {
            in_use[m as usize] = true;
        }
        // After the emitters, which take a cut-out's emission as the surface's mean.
        let cutouts = cutouts(&mut materials, &in_use);
        // A layer whose κ a texture drives may be specular somewhere.
        let is_specular: Vec<bool> =
            materials.iter().map(|m| m.layers().any(|l| m.is_specular_layer(l)) || has_textured_kappa(m)).collect();
        let mut specular_prims: Vec<u32> =
            desc.material_ids.iter().enumerate().filter(|(_, &m)| is_specular[m as usize]).map(|(i, _)| i as u32).collect();
        instanced.add_specular_prims(&is_specular, &mut specular_prims);
        let used = |f: &dyn Fn(&Material) -> bool| materials.iter().zip(&in_use).any(|(m, &u)| u && f(m));
        let has_dispersion = used(&|m| m.dispersion > 0.0);
        let has_delta_layers = used(&|m| m.layers().any(|l| l.is_delta()) || has_textured_kappa(m));
        let has_holdout = used(&|m| m.camera.holdout > 0.0);
        let has_camera_response = has_holdout || used(&|m| !m.camera.visible);
        let constant_diffuse = materials.iter().map(Material::constant_diffuse).collect();
        let shared = SceneShared {
            constant_diffuse,
            specular_prims,
            has_dispersion,
            has_delta_layers,
            accel: Accel::build(tris),
            shading_normals,
            material_ids: desc.material_ids,
            materials,
            emitters,
            textures: desc.textures,
            cutouts,
            transparent_background: desc.transparent_background,
            has_camera_response,
            has_alpha: desc.transparent_background || has_holdout,
            bounds_center,
            bounds_radius,
            instanced,
        };
        Ok((shared, camera))
    }

    /// The closest surface along `ray` that stops it (cut-outs let some rays through).
    pub fn intersect(&self, ray: &Ray) -> Option<(Hit, SurfacePoint)> {
        let hit = match &self.cutouts {
            None => self.closest_hit(ray, crate::accel::EveryHit),
            Some(opacity) => self.closest_hit(ray, CutoutFilter { scene: self, opacity }),
        }?;
        Some((hit, self.surface_point(&hit)))
    }

    /// The closest of the scene's own triangles and the instances' that `stops` keeps.
    fn closest_hit(&self, ray: &Ray, stops: impl HitFilter + Copy) -> Option<Hit> {
        let own = self.accel.intersect_filtered(ray, stops);
        if self.instanced.is_empty() {
            return own;
        }
        let nearer = Ray { tmax: own.map_or(ray.tmax, |h| h.t), ..*ray };
        self.instanced.accel.intersect_filtered(&nearer, &stops).or(own)
    }

    /// Whether something that stops `ray` lies on it within (tmin, tmax).
    pub fn ray_occluded(&self, ray: &Ray) -> bool {
        match &self.cutouts {
            None => self.any_hit(ray, crate::accel::EveryHit),
            Some(opacity) => self.any_hit(ray, CutoutFilter { scene: self, opacity }),
        }
    }

    fn any_hit(&self, ray: &Ray, stops: impl HitFilter + Copy) -> bool {
        self.accel.occluded_filtered(ray, stops) || (!self.instanced.is_empty() && self.instanced.accel.occluded_filtered(ray, &stops))
    }

    /// For each ray of a packet of up to `crate::accel::PACKET`, whether something stops it
    /// (bit k for ray k; `Accel::occluded_packet`). Instances are tested ray by ray.
    pub fn packet_occluded(&self, packet: &[Ray], scratch: &mut PacketScratch) -> u64 {
        match &self.cutouts {
            None => self.packet_blocked(packet, scratch, crate::accel::EveryHit),
            Some(opacity) => self.packet_blocked(packet, scratch, CutoutFilter { scene: self, opacity }),
        }
    }

    fn packet_blocked(&self, packet: &[Ray], scratch: &mut PacketScratch, stops: impl HitFilter + Copy) -> u64 {
        let mut blocked = self.accel.occluded_packet_filtered(packet, scratch, stops);
        if !self.instanced.is_empty() {
            for (k, ray) in packet.iter().enumerate() {
                if blocked & (1u64 << k) == 0 && self.instanced.accel.occluded_filtered(ray, &stops) {
                    blocked |= 1u64 << k;
                }
            }
        }
        blocked
    }

    /// Whether `ray` stops where it crosses triangle `prim` at (b1, b2): always on an opaque
    /// material, with probability its opacity there on a cut-out.
    #[inline]
    fn stops(&self, opacity: &[Opacity], ray: &Ray, prim: u32, b1: f32, b2: f32) -> bool {
        let material = self.material_of(prim) as usize;
        let alpha = match opacity[material] {
            Opacity::Opaque => return true,
            Opacity::Constant(alpha) => alpha,
            Opacity::Textured => {
                let at = TrianglePoint { prim, b1, b2 };
                let loc = self.locate(prim);
                1.0 - self.textures.transparency_at(&self.materials[material], &loc.verts, loc.corners, at)
            }
        };
        cutout::crossing_u(ray, prim) < alpha
    }

    /// Whether the segment from `a` (on a surface with normal `na`) to `b` (normal `nb`, or
    /// zero for a point in space) is blocked. Both ends are offset off their surfaces.
    pub fn occluded(&self, a: &SurfacePoint, target: Vec3, target_normal: Vec3) -> bool {
        self.ray_occluded(&Self::shadow_ray(a, target, target_normal))
    }

    /// The segment `occluded` tests: both ends pushed off their surfaces, t in (0, 1).
    #[inline(always)]
    pub fn shadow_ray(a: &SurfacePoint, target: Vec3, target_normal: Vec3) -> Ray {
        let d = target - a.p;
        let origin = offset_origin(a.p, a.ng, a.offset, d);
        let end = if target_normal == Vec3::ZERO { target } else { offset_origin(target, target_normal, spawn_offset(target), -d) };
        Ray { origin, dir: end - origin, tmin: 0.0, tmax: 1.0 }
    }

    /// Whether anything lies from the surface point along `dir` (a direction to a distant light).
    pub fn occluded_dir(&self, a: &SurfacePoint, dir: Vec3) -> bool {
        self.ray_occluded(&Self::shadow_ray_dir(a, dir))
    }

    /// The ray `occluded_dir` tests: pushed off the surface, unbounded.
    #[inline(always)]
    pub fn shadow_ray_dir(a: &SurfacePoint, dir: Vec3) -> Ray {
        Ray::new(offset_origin(a.p, a.ng, a.offset, dir), dir)
    }

    pub fn surface_point(&self, hit: &Hit) -> SurfacePoint {
        let loc = self.locate(hit.prim);
        let tri = &loc.verts;
        let b0 = 1.0 - hit.b1 - hit.b2;
        // Interpolated from the vertices, not o + t·d: its error then scales with the
        // vertices' magnitude only, which is what the spawn offset assumes.
        let p = tri.p0 * b0 + tri.p1 * hit.b1 + tri.p2 * hit.b2;
        let cross = (tri.p1 - tri.p0).cross(tri.p2 - tri.p0);
        // The mesh's winding, which a mirroring instance reverses in world space.
        // Scaled to its largest component first: beyond about 1e19 (edges of 1e10 m, as a
        // large instance has) its squared length overflows f32.
        let ng = (cross / cross.abs().max_element()).try_normalize().unwrap_or(Vec3::Z) * if loc.mirrored { -1.0 } else { 1.0 };
        let mut ns = ng;
        if let Some(n) = loc.normals {
            if let Some(interp) = (n[0] * b0 + n[1] * hit.b1 + n[2] * hit.b2).try_normalize() {
                ns = if interp.dot(ng) < 0.0 { -interp } else { interp };
            }
        }
        let err = tri.p0.abs().max(tri.p1.abs()).max(tri.p2.abs());
        let at = TrianglePoint { prim: hit.prim, b1: hit.b1, b2: hit.b2 };
        if let Some(mapped) = self.textures.normal_at(&self.materials[loc.material as usize], tri, loc.corners, at, ns) {
            ns = above_surface(mapped, ng);
        }
        let offset = spawn_offset(err.max(p.abs()));
        SurfacePoint { p, ng, ns, prim: hit.prim, material: loc.material, offset, b1: hit.b1, b2: hit.b2 }
    }

    /// Triangle `prim` (scene-wide index) in world space, with its material, corner data and
    /// shading normals.
    pub fn locate(&self, prim: u32) -> Located<'_> {
        if prim < self.instanced.first_prim {
            return Located {
                verts: *self.accel.triangle(prim),
                material: self.material_ids[prim as usize],
                corners: CornerData { attributes: &self.textures.attributes, local: prim, to_world: None },
                normals: self.shading_normals.as_ref().map(|n| n[prim as usize]),
                mirrored: false,
            };
        }
        self.instanced.locate(prim)
    }

    /// Triangle `prim`'s material index.
    #[inline]
    pub fn material_of(&self, prim: u32) -> u32 {
        if prim < self.instanced.first_prim {
            return self.material_ids[prim as usize];
        }
        self.instanced.material_of(prim)
    }

    /// Triangle `prim` in world space.
    pub fn triangle(&self, prim: u32) -> TriangleVerts {
        if prim < self.instanced.first_prim {
            return *self.accel.triangle(prim);
        }
        self.instanced.triangle(prim)
    }

    /// The point's material as the scene holds it: its constants, textures not evaluated (what
    /// holdouts, camera visibility and the medium's side depend on).
    pub fn material(&self, sp: &SurfacePoint) -> &Material {
        &self.materials[sp.material as usize]
    }

    /// The material a path shades the point with: the scene's, or for a textured material
    /// the one its textures make at the point, filtered over `footprint`.
    /// A cut-out's is its opaque part, which a ray that stopped there sees (`cutout`).
    pub fn shading_material(&self, sp: &SurfacePoint, footprint: Footprint) -> Cow<'_, Material> {
        let constants = &self.materials[sp.material as usize];
        if constants.textures.is_none() {
            return Cow::Borrowed(constants);
        }
        let at = TrianglePoint { prim: sp.prim, b1: sp.b1, b2: sp.b2 };
        let loc = self.locate(sp.prim);
        let material = self.textures.shade(constants, &loc.verts, loc.corners, at, footprint);
        if material.transparency > 0.0 {
            return Cow::Owned(cutout::opaque_part(&material));
        }
        material
    }

    /// Picks a light by its estimated irradiance at `p` and samples a direction to it from `p`
    /// on a surface of shading normal `n` (`Emitters::sample_li`), with a textured emitter's
    /// radiance at the point sampled.
    pub fn sample_li(&self, p: Vec3, n: Vec3, u_select: f32, u: Vec2) -> Option<LightSample> {
        let mut ls = self.emitters.sample_li(p, n, u_select, u)?;
        if let Some(at) = ls.textured_at {
            ls.li = self.emission_at(at);
        }
        (ls.li.max_element() > 0.0).then_some(ls)
    }

    /// A point on the emitters by area × power (`Emitters::sample_emission_point`), with a
    /// textured emitter's radiance at the point sampled.
    pub fn sample_emission_point(&self, u_light: f32, u: Vec2) -> Option<EmissionPoint> {
        let mut point = self.emitters.sample_emission_point(u_light, u)?;
        if let EmissionPoint::Surface { radiance, textured_at: Some(at), .. } = &mut point {
            *radiance = self.emission_at(*at);
        }
        Some(point)
    }

    /// The radiance a textured emissive triangle emits at a point (read at mip level 0, as
    /// light paths read textures).
    fn emission_at(&self, at: TrianglePoint) -> Vec3 {
        let loc = self.locate(at.prim);
        self.textures.shade(&self.materials[loc.material as usize], &loc.verts, loc.corners, at, Footprint::default()).emission
    }

    /// `Material::constant_diffuse` of `material`, the point's material or (dispersive) that
    /// material at a wavelength.
    #[allow(clippy::ptr_arg)] // the Cow's variant is the point: a borrowed material has the cached value
    pub fn constant_diffuse(&self, sp: &SurfacePoint, material: &Cow<Material>) -> Option<[Vec3; 2]> {
        match material {
            Cow::Borrowed(_) => self.constant_diffuse[sp.material as usize],
            Cow::Owned(m) => m.constant_diffuse(),
        }
    }

    /// Triangles in the scene, each instance's counted: the scene-wide indices' range.
    pub fn triangle_count(&self) -> usize {
        self.instanced.end_prim as usize
    }

    /// The two-level BVH of the instanced meshes (empty without instancing).
    pub fn instanced_accel(&self) -> &InstancedAccel {
        &self.instanced.accel
    }

    /// A ray leaving the surface point in `dir`, offset to the side `dir` points to.
    pub fn spawn_ray(&self, sp: &SurfacePoint, dir: Vec3) -> Ray {
        Ray::new(offset_origin(sp.p, sp.ng, sp.offset, dir), dir)
    }
}

/// The scene's filter where some material is a cut-out: `SceneShared::stops` with its opacities.
#[derive(Clone, Copy)]
struct CutoutFilter<'a> {
    scene: &'a SceneShared,
    opacity: &'a [Opacity],
}

impl HitFilter for CutoutFilter<'_> {
    #[inline(always)]
    fn stops(&self, ray: &Ray, prim: u32, b1: f32, b2: f32) -> bool {
        self.scene.stops(self.opacity, ray, prim, b1, b2)
    }
}

/// A normal-mapped shading normal kept on the geometric normal's side (bent to just above the
/// surface where the map tilts it under), as the interpolated one is.
fn above_surface(n: Vec3, ng: Vec3) -> Vec3 {
    const LEAST_COSINE: f32 = 1e-3;
    let cos = n.dot(ng);
    if cos >= LEAST_COSINE {
        return n;
    }
    (n + ng * (LEAST_COSINE - cos)).try_normalize().unwrap_or(ng)
}

/// Each material's opacity, None when no triangle's material is a cut-out. Materials of
/// constants are replaced by their opaque part once here (textured ones at each shading point).
fn cutouts(materials: &mut [Material], in_use: &[bool]) -> Option<Vec<Opacity>> {
    let opacity: Vec<Opacity> = materials.iter().map(Opacity::of).collect();
    if opacity.iter().zip(in_use).all(|(&o, &used)| !used || o == Opacity::Opaque) {
        return None;
    }
    for m in materials.iter_mut().filter(|m| m.textures.is_none() && m.transparency > 0.0) {
        *m = cutout::opaque_part(m);
    }
    Some(opacity)
}

fn has_textured_kappa(m: &Material) -> bool {
    m.textures.as_ref().is_some_and(|t| t.bindings.iter().any(|(input, _)| matches!(input, Input::LayerRoughness { .. })))
}

/// The sphere around the triangles and the box `instances` (lo, hi; None without instances).
fn bounding_sphere(tris: &[TriangleVerts], instances: Option<(Vec3, Vec3)>) -> (Vec3, f32) {
    if tris.is_empty() && instances.is_none() {
        return (Vec3::ZERO, 1.0);
    }
    let (mut lo, mut hi) = instances.unwrap_or((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)));
    for t in tris {
        lo = lo.min(t.p0).min(t.p1).min(t.p2);
        hi = hi.max(t.p0).max(t.p1).max(t.p2);
    }
    let c = (lo + hi) * 0.5;
    (c, ((hi - lo).length() * 0.5).max(1e-6))
}

fn validate(desc: &SceneDesc) -> Result<()> {
    let bad = |m: String| Err(DialError::InvalidScene(m));
    let n_verts = desc.positions.len() as u64;
    if let Some(i) = desc.positions.iter().position(|p| !finite3(p)) {
        return bad(format!("positions[{i}] is not finite: {:?}", desc.positions[i]));
    }
    // obvhs quantises positions through 64-bit integers and panics beyond about 9e18; no
    // Blender scene is near that (a light year is 9.5e15 m).
    if let Some(i) = desc.positions.iter().position(|p| p.iter().any(|c| c.abs() > MAX_COORDINATE)) {
        return bad(format!("positions[{i}] = {:?} lies beyond ±{MAX_COORDINATE:e} m, which Dial does not support", desc.positions[i]));
    }
    if let Some((i, t)) = desc.triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&v| v as u64 >= n_verts)) {
        return bad(format!("triangles[{i}] = {t:?} indexes past the {n_verts} positions"));
    }
    if desc.material_ids.len() != desc.triangles.len() {
        return bad(format!("material_ids has {} entries for {} triangles", desc.material_ids.len(), desc.triangles.len()));
    }
    if let Some((i, m)) = desc.material_ids.iter().enumerate().find(|(_, &m)| m as usize >= desc.materials.len()) {
        return bad(format!("material_ids[{i}] = {m} but there are {} materials", desc.materials.len()));
    }
    if let Some(ns) = &desc.normals {
        if ns.len() != desc.triangles.len() {
            return bad(format!("normals has {} triangles' corners for {} triangles", ns.len(), desc.triangles.len()));
        }
        if let Some(i) = ns.iter().position(|c| !c.iter().all(finite3)) {
            return bad(format!("normals[{i}] is not finite"));
        }
    }
    desc.textures.attributes.validate(desc.triangles.len()).map_err(DialError::InvalidScene)?;
    for (k, mesh) in desc.instanced_meshes.iter().enumerate() {
        validate_instanced_mesh(mesh, desc).map_err(|e| DialError::InvalidScene(format!("instanced mesh {k}: {e}")))?;
    }
    for m in &desc.materials {
        validate_material(m, &desc.textures).map_err(|e| DialError::InvalidScene(format!("material '{}': {e}", m.name)))?;
    }
    if !(desc.specular_threshold >= 0.0 && desc.specular_threshold < 1.0) {
        return bad(format!("specular threshold {} must be in [0, 1)", desc.specular_threshold));
    }
    if let Some(w) = desc.world {
        if !w.is_finite() || w.min_element() < 0.0 {
            return bad(format!("world colour {w:?} must be finite and non-negative"));
        }
    }
    for (i, l) in desc.lights.iter().enumerate() {
        l.validate().map_err(|e| DialError::InvalidScene(format!("light {i}: {e}")))?;
    }
    Ok(())
}

/// Rejects material values no lobe can work with (non-finite, negative), and texture
/// programs that read UV maps, attributes or images the scene does not have.
fn validate_material(m: &Material, scene_textures: &SceneTextures) -> std::result::Result<(), String> {
    if let Some(t) = &m.textures {
        t.validate(m)?;
        let (uv, attribute, images) = t.program.uses();
        let slots = &scene_textures.attributes;
        if let Some(k) = uv.filter(|&k| k as usize >= slots.uv_maps.len()) {
            return Err(format!("its textures read UV map {k}, but the scene has {}", slots.uv_maps.len()));
        }
        if let Some(k) = t.program.tangent_maps().filter(|&k| k as usize >= slots.tangents.len()) {
            return Err(format!("its textures read tangent map {k}, but the scene has {}", slots.tangents.len()));
        }
        if let Some(k) = attribute.filter(|&k| k as usize >= slots.color_attributes.len()) {
            return Err(format!("its textures read colour attribute {k}, but the scene has {}", slots.color_attributes.len()));
        }
        if let Some(k) = images.into_iter().find(|&k| k as usize >= scene_textures.images.len()) {
            return Err(format!("its textures read image {k}, but the scene has {}", scene_textures.images.len()));
        }
    }
    if !(0.0..=1.0).contains(&m.camera.holdout) {
        return Err(format!("holdout {} must be in [0, 1]", m.camera.holdout));
    }
    if !(0.0..=1.0).contains(&m.transparency) {
        return Err(format!("transparency {} must be in [0, 1]", m.transparency));
    }
    if !m.dispersion.is_finite() || m.dispersion < 0.0 {
        return Err(format!("dispersion {} must be finite and non-negative", m.dispersion));
    }
    if !m.emission.is_finite() || m.emission.min_element() < 0.0 {
        return Err(format!("emission {:?} must be finite and non-negative", m.emission));
    }
    for c in &m.components {
        if !c.weight.is_finite() || c.weight < 0.0 {
            return Err(format!("component weight {} must be finite and non-negative", c.weight));
        }
        for l in &c.layers {
            let finite = l.color.is_finite() && l.kappa.is_finite() && l.ior.is_finite() && l.weight.is_finite();
            if !finite || l.color.min_element() < 0.0 || l.ior <= 0.0 || l.weight < 0.0 {
                return Err(format!("layer {l:?} has a non-finite or out-of-range value"));
            }
            // An albedo: above 1 a layer adds energy at every bounce, and path throughputs
            // overflow to infinity (the add-on clamps colours to [0, 1]).
            if l.color.max_element() > 1.0 {
                return Err(format!("layer colour {} must be in [0, 1] (it is an albedo)", l.color));
            }
        }
    }
    Ok(())
}
