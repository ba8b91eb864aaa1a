//! The instanced part of a scene: meshes in object space, the instances that place them, and
//! what shading reads of an instanced triangle (its world-space corners, material, normals and
//! corner data). Triangles are named scene-wide (`crate::accel::InstancedAccel`).
use super::{InstancedMeshDesc, SceneDesc};
use crate::accel::{inverse_at_unit_scale, world_bounds, Instance, InstancedAccel, TriangleVerts};
use crate::emitter::InstancedEmitter;
use crate::error::{DialError, Result};
use crate::limits::MAX_COORDINATE;
use crate::material::textured::{CornerData, MeshAttributes};
use crate::material::Material;
use glam::Vec3;

pub(super) struct Instanced {
    pub(super) accel: InstancedAccel,
    meshes: Vec<MeshShading>,
    /// Scene-wide index of the first instanced triangle (the scene's own come before).
    pub(super) first_prim: u32,
    /// Scene-wide triangle count, the scene's own included.
    pub(super) end_prim: u32,
    /// The box (lo, hi) around every placed instance; None without one.
    bounds: Option<(Vec3, Vec3)>,
}

struct MeshShading {
    /// Unit object-space corner normals (zero where none was given).
    normals: Option<Vec<[Vec3; 3]>>,
    material_ids: Vec<u32>,
    attributes: MeshAttributes,
    /// Whether some instance places the mesh.
    placed: bool,
}

/// Triangle `prim` in world space with what shading reads of it.
pub struct Located<'a> {
    pub verts: TriangleVerts,
    pub material: u32,
    pub corners: CornerData<'a>,
    /// The corners' unit shading normals in world space (zero where none was given), if
    /// the mesh has them.
    pub normals: Option<[Vec3; 3]>,
    /// A mirroring instance: the winding of `verts` is the reverse of the mesh's.
    pub mirrored: bool,
}

impl Instanced {
    /// The meshes (validated) placed after the scene's `own_triangles`. Instances with a
    /// singular transform are not placed, nor meshes without triangles.
    pub(super) fn build(descs: Vec<InstancedMeshDesc>, own_triangles: usize) -> Result<Instanced> {
        let first_prim = own_triangles as u32;
        let mut next = own_triangles as u64;
        let (mut instances, mut local_meshes, mut meshes) = (Vec::new(), Vec::new(), Vec::new());
        let mut bounds: Option<(Vec3, Vec3)> = None;
        for (k, desc) in descs.into_iter().enumerate() {
            if desc.triangles.is_empty() || desc.transforms.is_empty() {
                continue;
            }
            let tris: Vec<TriangleVerts> = desc
                .triangles
                .iter()
                .map(|t| {
                    let p = |i: u32| Vec3::from(desc.positions[i as usize]);
                    TriangleVerts { p0: p(t[0]), p1: p(t[1]), p2: p(t[2]) }
                })
                .collect();
            let lo = tris.iter().fold(Vec3::INFINITY, |lo, t| lo.min(t.p0).min(t.p1).min(t.p2));
            let hi = tris.iter().fold(Vec3::NEG_INFINITY, |hi, t| hi.max(t.p0).max(t.p1).max(t.p2));
            let mesh = local_meshes.len() as u32;
            let count = tris.len() as u64;
            let mut placed = false;
            for (i, rows) in desc.transforms.iter().enumerate() {
                let inst = Instance { to_world: column_major(rows), mesh, first_prim: next as u32 };
                if !inst.invertible() {
                    continue;
                }
                let world = world_bounds(&inst.affine(), lo, hi);
                let (wlo, whi) = (Vec3::from(world.min), Vec3::from(world.max));
                if wlo.abs().max(whi.abs()).max_element() > MAX_COORDINATE {
                    return Err(DialError::InvalidScene(format!(
                        "instanced mesh {k}: instance {i} reaches beyond ±{MAX_COORDINATE:e} m, which Dial does not support"
                    )));
                }
                if next + count > u32::MAX as u64 {
                    return Err(DialError::InvalidScene(format!(
                        "the instances hold more than {} triangles in all, more than Dial can name",
                        u32::MAX
                    )));
                }
                bounds = Some(bounds.map_or((wlo, whi), |(a, b)| (a.min(wlo), b.max(whi))));
                instances.push(inst);
                next += count;
                placed = true;
            }
            let normals =
                desc.normals.map(|ns| ns.iter().map(|c| c.map(|n| Vec3::from(n).try_normalize().unwrap_or(Vec3::ZERO))).collect());
            meshes.push(MeshShading { normals, material_ids: desc.material_ids, attributes: desc.attributes, placed });
            local_meshes.push(tris);
        }
        let accel = if instances.is_empty() { InstancedAccel::empty() } else { InstancedAccel::build(local_meshes, instances) };
        Ok(Instanced { accel, meshes, first_prim, end_prim: next as u32, bounds })
    }

    pub(super) fn is_empty(&self) -> bool {
        self.accel.instances().is_empty()
    }

    pub(super) fn world_bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bounds
    }

    /// The material indices of the placed meshes' triangles.
    pub(super) fn used_material_ids(&self) -> impl Iterator<Item = &u32> {
        self.meshes.iter().filter(|m| m.placed).flat_map(|m| m.material_ids.iter())
    }

    /// Appends the scene-wide index of every instanced triangle whose material `is_specular`.
    pub(super) fn add_specular_prims(&self, is_specular: &[bool], out: &mut Vec<u32>) {
        let locals: Vec<Vec<u32>> = self
            .meshes
            .iter()
            .map(|m| m.material_ids.iter().enumerate().filter(|(_, &id)| is_specular[id as usize]).map(|(i, _)| i as u32).collect())
            .collect();
        for inst in self.accel.instances() {
            out.extend(locals[inst.mesh as usize].iter().map(|&local| inst.first_prim + local));
        }
    }

    /// Every placed triangle whose material (of `materials`, constants folded) emits, in world
    /// space: the emitters' candidates, each instance's own.
    pub(super) fn emitters(&self, materials: &[Material]) -> Vec<InstancedEmitter<'_>> {
        let mut out = Vec::new();
        for inst in self.accel.instances() {
            let mesh = &self.meshes[inst.mesh as usize];
            for (local, &material) in mesh.material_ids.iter().enumerate() {
                if emits(&materials[material as usize]) {
                    let prim = inst.first_prim + local as u32;
                    let Located { verts, corners, .. } = self.locate(prim);
                    out.push(InstancedEmitter { prim, verts, material, corners });
                }
            }
        }
        out
    }

    /// Instanced triangle `prim` (scene-wide, at least `first_prim`).
    pub(super) fn locate(&self, prim: u32) -> Located<'_> {
        let index = self.accel.instance_of(prim);
        let inst = &self.accel.instances()[index];
        let local = prim - inst.first_prim;
        let mesh = &self.meshes[inst.mesh as usize];
        let linear = inst.linear();
        let mirrored = linear.determinant() < 0.0;
        // Unit length per corner before they are interpolated, as the scene's own normals.
        let normals = mesh.normals.as_ref().map(|ns| {
            let normal_matrix = inverse_at_unit_scale(linear).0.transpose();
            ns[local as usize].map(|n| (normal_matrix * n).try_normalize().unwrap_or(Vec3::ZERO))
        });
        Located {
            verts: self.accel.triangle(index, local),
            material: mesh.material_ids[local as usize],
            corners: CornerData { attributes: &mesh.attributes, local, to_world: Some((linear, mirrored)) },
            normals,
            mirrored,
        }
    }

    /// Instanced triangle `prim` in world space.
    pub(super) fn triangle(&self, prim: u32) -> TriangleVerts {
        let index = self.accel.instance_of(prim);
        self.accel.triangle(index, prim - self.accel.instances()[index].first_prim)
    }

    /// Instanced triangle `prim`'s material index.
    pub(super) fn material_of(&self, prim: u32) -> u32 {
        let inst = &self.accel.instances()[self.accel.instance_of(prim)];
        self.meshes[inst.mesh as usize].material_ids[(prim - inst.first_prim) as usize]
    }
}

fn emits(m: &Material) -> bool {
    m.emission.max_element() > 0.0 || m.textures.as_ref().is_some_and(|t| t.emission_varies())
}

/// A row-major 3 × 4 matrix as `Instance::to_world` holds it (columns: axes, translation).
fn column_major(rows: &[[f32; 4]; 3]) -> [f32; 12] {
    std::array::from_fn(|i| rows[i % 3][i / 3])
}

/// Rejects an instanced mesh's arrays as `super::validate` rejects the scene's own.
pub(super) fn validate_instanced_mesh(mesh: &InstancedMeshDesc, scene: &SceneDesc) -> std::result::Result<(), String> {
    let finite3 = |v: &[f32; 3]| v.iter().all(|x| x.is_finite());
    if let Some(i) = mesh.positions.iter().position(|p| !finite3(p)) {
        return Err(format!("positions[{i}] is not finite: {:?}", mesh.positions[i]));
    }
    if let Some(i) = mesh.positions.iter().position(|p| p.iter().any(|c| c.abs() > MAX_COORDINATE)) {
        return Err(format!("positions[{i}] = {:?} lies beyond ±{MAX_COORDINATE:e} m", mesh.positions[i]));
    }
    let n_verts = mesh.positions.len() as u64;
    if let Some((i, t)) = mesh.triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&v| v as u64 >= n_verts)) {
        return Err(format!("triangles[{i}] = {t:?} indexes past the {n_verts} positions"));
    }
    let n = mesh.triangles.len();
    if mesh.material_ids.len() != n {
        return Err(format!("material_ids has {} entries for {n} triangles", mesh.material_ids.len()));
    }
    if let Some((i, m)) = mesh.material_ids.iter().enumerate().find(|(_, &m)| m as usize >= scene.materials.len()) {
        return Err(format!("material_ids[{i}] = {m} but there are {} materials", scene.materials.len()));
    }
    if let Some(ns) = &mesh.normals {
        if ns.len() != n {
            return Err(format!("normals has {} triangles' corners for {n} triangles", ns.len()));
        }
        if let Some(i) = ns.iter().position(|c| !c.iter().all(finite3)) {
            return Err(format!("normals[{i}] is not finite"));
        }
    }
    mesh.attributes.validate(n)?;
    let own = &scene.textures.attributes;
    if !mesh.attributes.same_slots(own) {
        let counts =
            |a: &MeshAttributes| format!("{} UV, {} tangent, {} colour", a.uv_maps.len(), a.tangents.len(), a.color_attributes.len());
        return Err(format!(
            "it has {} maps but the scene's triangles have {}: every mesh has the scene's slots",
            counts(&mesh.attributes),
            counts(own)
        ));
    }
    if let Some(i) = mesh.transforms.iter().position(|t| !t.iter().flatten().all(|x| x.is_finite())) {
        return Err(format!("transforms[{i}] is not finite"));
    }
    Ok(())
}
