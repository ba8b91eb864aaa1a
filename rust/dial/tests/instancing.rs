//! Instanced meshes (`dial::accel::InstancedAccel`) against the same meshes flattened into
//! world-space triangles, as the add-on exported every instance before: the same hits, by the
//! same scene-wide triangle indices, and the same images up to what float rounding moves.
//! The instances turn, scale unevenly and mirror; their materials are textured through a UV
//! map, glossy, glass (caustics and projection maps), a half-transparent cut-out, and light
//! (a textured and a constant emission).
mod common;
use common::*;
use dial::material::textured::{Input, Textures};
use dial::ray::Ray;
use dial::scene::{InstancedMeshDesc, MeshAttributes};
use dial::session::{RenderSettings, Session};
use dial::texture::program::{Op, Program};
use dial::texture::{Extension, Image, Interpolation, Texels};
use dial::{DialSettings, IntegratorKind, Scene, SceneDesc};
use glam::{Affine3A, Mat3, Quat, Vec3, Vec4};
use std::sync::Arc;

/// An icosphere with smooth normals and a UV map (u by longitude, v by height).
fn ball(subdiv: u32, materials: &[u32]) -> InstancedMeshDesc {
    let (positions, triangles) = icosphere(subdiv, 1.0);
    let corner = |i: u32| Vec3::from(positions[i as usize]);
    let uv = |p: Vec3| [p.y.atan2(p.x) / std::f32::consts::TAU + 0.5, p.z * 0.5 + 0.5];
    let uv_map = triangles.iter().map(|t| t.map(|i| uv(corner(i)))).collect();
    let normals = Some(triangles.iter().map(|t| t.map(|i| corner(i).to_array())).collect());
    let material_ids = (0..triangles.len()).map(|k| materials[k % materials.len()]).collect();
    InstancedMeshDesc {
        positions,
        triangles,
        normals,
        material_ids,
        attributes: MeshAttributes { uv_maps: vec![uv_map], ..Default::default() },
        transforms: Vec::new(),
    }
}

fn rows(m: Affine3A) -> [[f32; 4]; 3] {
    let c = m.to_cols_array();
    std::array::from_fn(|r| [c[r], c[3 + r], c[6 + r], c[9 + r]])
}

/// The Cornell box with instances of two balls standing on its floor.
fn scene_with_instances() -> SceneDesc {
    let mut b = cornell_box();
    let mut red_blue = lambert("red or blue", 0.8, 0.0);
    let ops = vec![Op::Uv(0), Op::Image { vector: 0, image: 0, interpolation: Interpolation::Closest, extension: Extension::Repeat }];
    red_blue.textures =
        Some(Arc::new(Textures { program: Program::new(ops).unwrap(), bindings: vec![(Input::LayerColor { component: 0, layer: 0 }, 1)] }));
    let textured = b.material(red_blue);
    let glossy = b.material(layered("glossy", vec![reflect(0.1, Vec3::new(0.9, 0.7, 0.3))], Vec3::ZERO));
    let mut half = lambert("half", 0.7, 0.0);
    half.transparency = 0.5;
    let cut_out = b.material(half);
    let glass = b.material(glass(1.0, 1.5));
    let own_triangles = b.triangles.len();
    let mut desc = b.build(cornell_camera());
    desc.textures.attributes.uv_maps = vec![vec![[[0.0; 2]; 3]; own_triangles]];
    desc.textures.images =
        vec![Image::new(2, 1, Texels::Float(vec![Vec4::new(0.8, 0.1, 0.1, 1.0), Vec4::new(0.1, 0.1, 0.8, 1.0)])).unwrap()];

    let mut stones = ball(2, &[textured, glossy, cut_out]);
    let place = |scale: Vec3, angle: f32, at: Vec3| Affine3A::from_scale_rotation_translation(scale, Quat::from_rotation_z(angle), at);
    stones.transforms = vec![
        rows(place(Vec3::splat(0.2), 0.0, Vec3::new(-0.55, 0.3, 0.2))),
        rows(place(Vec3::new(0.3, 0.15, 0.2), 0.7, Vec3::new(0.0, 0.4, 0.2))),
        // Mirrored: its world winding is reversed.
        rows(place(Vec3::new(-0.2, 0.25, 0.25), 2.0, Vec3::new(0.55, 0.2, 0.25))),
        rows(place(Vec3::splat(0.12), 1.0, Vec3::new(-0.3, -0.3, 0.12))),
        // A scale of 0: singular, not placed (nothing of it can be seen).
        rows(place(Vec3::ZERO, 0.0, Vec3::new(0.0, 0.0, 1.0))),
    ];
    let mut drops = ball(1, &[glass]);
    drops.transforms = vec![
        rows(place(Vec3::splat(0.25), 0.3, Vec3::new(0.3, -0.2, 0.6))),
        rows(place(Vec3::new(0.15, 0.15, 0.3), 0.0, Vec3::new(-0.5, -0.1, 0.9))),
    ];
    // Small lamps under the ceiling, instanced emitters beside the box's own light: one
    // textured (its emission from the image through the UV map), one of a constant.
    let mut lamp_glow = lambert("lamp", 0.0, 0.0);
    let ops = vec![Op::Uv(0), Op::Image { vector: 0, image: 0, interpolation: Interpolation::Closest, extension: Extension::Repeat }];
    lamp_glow.textures = Some(Arc::new(Textures { program: Program::new(ops).unwrap(), bindings: vec![(Input::Emission, 1)] }));
    let lit = desc.materials.len() as u32;
    desc.materials.push(lamp_glow);
    desc.materials.push(lambert("lamp white", 0.0, 3.0));
    let mut lamps = ball(1, &[lit, lit + 1]);
    lamps.transforms = vec![
        rows(place(Vec3::splat(0.06), 0.0, Vec3::new(-0.6, 0.6, 1.7))),
        rows(place(Vec3::new(0.08, 0.05, 0.05), 0.5, Vec3::new(0.6, 0.5, 1.6))),
    ];
    desc.instanced_meshes = vec![stones, drops, lamps];
    desc
}

/// The scene with every instance's triangles copied into world space (corners reversed under
/// a mirroring transform, normals by the inverse transpose, tangent signs flipped), by the
/// same f32 transform the core applies, in the order of the scene-wide indices.
fn flattened(desc: &SceneDesc) -> SceneDesc {
    let mut flat = desc.clone();
    flat.instanced_meshes.clear();
    let mut normals = flat.normals.take().unwrap_or_else(|| vec![[[0.0; 3]; 3]; flat.triangles.len()]);
    for mesh in &desc.instanced_meshes {
        for r in &mesh.transforms {
            let m = Affine3A::from_cols_array(&std::array::from_fn(|i| r[i % 3][i / 3]));
            let linear = Mat3::from(m.matrix3);
            if linear.determinant() == 0.0 {
                continue;
            }
            let mirrored = linear.determinant() < 0.0;
            let normal_matrix = linear.inverse().transpose();
            let base = flat.positions.len() as u32;
            flat.positions.extend(mesh.positions.iter().map(|p| m.transform_point3(Vec3::from(*p)).to_array()));
            let order = |c: [usize; 3]| if mirrored { [c[2], c[1], c[0]] } else { c };
            for (k, t) in mesh.triangles.iter().enumerate() {
                let o = order([0, 1, 2]);
                flat.triangles.push(o.map(|c| t[c] + base));
                flat.material_ids.push(mesh.material_ids[k]);
                let n = mesh.normals.as_ref().map_or([[0.0; 3]; 3], |n| n[k]);
                normals.push(o.map(|c| (normal_matrix * Vec3::from(n[c])).to_array()));
                for (slot, map) in mesh.attributes.uv_maps.iter().enumerate() {
                    flat.textures.attributes.uv_maps[slot].push(o.map(|c| map[k][c]));
                }
            }
        }
    }
    flat.normals = Some(normals);
    flat
}

#[test]
fn instances_are_hit_where_their_flattened_triangles_are() {
    let desc = scene_with_instances();
    let instanced = Scene::build(desc.clone()).unwrap();
    let flat = Scene::build(flattened(&desc)).unwrap();
    assert_eq!(instanced.triangle_count(), flat.triangle_count());
    assert_eq!(instanced.specular_prims, flat.specular_prims);
    // The box's light (2 triangles) and every triangle of both lamps.
    assert_eq!(instanced.emitters.len(), flat.emitters.len());
    assert_eq!(instanced.emitters.len(), 2 + 2 * 80);
    for prim in 0..flat.triangle_count() as u32 {
        assert_eq!(instanced.emitters.triangle_light(prim), flat.emitters.triangle_light(prim), "triangle {prim}");
    }
    let mut s = dial::math::Sampler::new(5, 0, dial::math::rng::Purpose::Pixel, 0);
    let mut rnd = || Vec3::new(s.next_f32() * 2.0 - 1.0, s.next_f32() * 2.0 - 1.0, s.next_f32() * 2.0);
    let (rays, mut other_triangle, mut hits) = (20_000, 0, 0);
    for _ in 0..rays {
        let origin = rnd();
        let ray = Ray::new(origin, rnd() - origin);
        let (a, b) = (instanced.intersect(&ray), flat.intersect(&ray));
        match (a, b) {
            (Some((ha, sa)), Some((hb, sb))) => {
                hits += 1;
                // The same surface within float rounding of the distance; at a shared edge
                // the two may name either neighbour.
                assert!((ha.t - hb.t).abs() <= 1e-5 * ha.t.max(1.0), "t {} against {}", ha.t, hb.t);
                if ha.prim != hb.prim {
                    other_triangle += 1;
                    continue;
                }
                assert!((sa.p - sb.p).length() < 1e-5 && sa.ng.dot(sb.ng) > 0.9999 && sa.ns.dot(sb.ns) > 0.999, "{sa:?} against {sb:?}");
                assert_eq!(sa.material, sb.material);
                let (ma, mb) = (instanced.shading_material(&sa, Default::default()), flat.shading_material(&sb, Default::default()));
                assert!((ma.components[0].layers[0].color - mb.components[0].layers[0].color).abs().max_element() < 1e-6);
            }
            (None, None) => {}
            (a, b) => panic!("instanced {a:?} but flattened {b:?}"),
        }
        assert_eq!(instanced.ray_occluded(&ray), flat.ray_occluded(&ray));
    }
    assert!(hits > rays / 2, "{hits} of {rays} rays hit");
    assert!(other_triangle * 1000 < hits, "{other_triangle} of {hits} hits named another triangle");
}

fn render(desc: SceneDesc, integrator: IntegratorKind) -> Vec<Vec3> {
    let scene = Arc::new(Scene::build(desc).unwrap());
    // One VPL set: a light path that takes another turn changes the pixels of its set, and
    // with the default 16 sets a pass traces 16 times the paths, so one of them does (108
    // pixels, z −0.63): the count of differing pixels below is about eye paths.
    let dial = DialSettings { vpl_sets: 1, ..DialSettings::default() };
    let settings = RenderSettings { seed: 9, max_passes: 4, max_bounces: 6, dial, ..RenderSettings::new(32, 32, integrator) };
    let mut s = Session::new(scene, settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    s.with_film(|f| f.mean())
}

#[test]
fn instances_render_as_their_flattened_triangles() {
    // The points met differ in their last bits (object space against world space), and a
    // path that leaves from a point a bit away can take another turn: the cut-out's crossing
    // hashes the ray's bits, a glass boundary picks another lobe. Such pixels are two
    // independent samples of the same estimate, so their differences d have mean 0 and sum
    // to within four of their standard deviation, about sqrt(Σ d²). Everywhere else the
    // images are the same to float rounding (1e-4 relative), whose small differences are
    // coherent and left out of the sum.
    let desc = scene_with_instances();
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let a = render(desc.clone(), integrator);
        let b = render(flattened(&desc), integrator);
        let diverged = |x: &Vec3, y: &Vec3| (*x - *y).abs().max_element() > 1e-4 * x.max_element().max(1.0);
        let d: Vec<f64> =
            a.iter().zip(&b).filter(|(x, y)| diverged(x, y)).map(|(x, y)| (x.element_sum() - y.element_sum()) as f64).collect();
        let differing = d.len();
        let (sum, spread) = (d.iter().sum::<f64>(), d.iter().map(|x| x * x).sum::<f64>().sqrt());
        println!("{integrator:?}: {differing} of {} pixels differ, z = {:.2}", a.len(), sum / spread.max(1e-30));
        assert!(a.iter().any(|c| c.max_element() > 0.0));
        assert!(differing * 10 < a.len(), "{integrator:?}: {differing} of {} pixels differ", a.len());
        assert!(sum.abs() <= 4.0 * spread, "{integrator:?}: the differences sum to {sum:.4}, {:.1} times their spread", sum / spread);
    }
}

#[test]
fn instances_beyond_the_supported_coordinates_are_refused_and_singular_ones_skipped() {
    let mut desc = scene_with_instances();
    desc.instanced_meshes[1].transforms.push(rows(Affine3A::from_translation(Vec3::new(2e19, 0.0, 0.0))));
    let error = Scene::build(desc).err().expect("a scene reaching 1e19 m must be refused").to_string();
    assert!(error.contains("instanced mesh 1: instance 2 reaches beyond"), "{error}");
    // The one singular placement of `scene_with_instances` is left out of the count.
    let scene = Scene::build(scene_with_instances()).unwrap();
    let placed = 4 * 320 + 2 * 80 + 2 * 80;
    assert_eq!(scene.triangle_count(), 12 + placed);
}

#[test]
fn an_instance_scaled_past_the_f32_determinant_range_is_still_hit() {
    // Scale 1e13: the determinant (1e39) overflows f32, the coordinates (1e13 m) do not.
    let mut desc = scene_with_instances();
    desc.instanced_meshes.truncate(1);
    desc.instanced_meshes[0].transforms =
        vec![rows(Affine3A::from_scale_rotation_translation(Vec3::splat(1e13), Quat::from_rotation_z(0.3), Vec3::new(0.0, 3e13, 0.0)))];
    let scene = Scene::build(desc).unwrap();
    // From outside the box, straight at the sphere: its faceted front (an icosphere of 320
    // triangles lies within 2 % of the sphere) at about y = 2e13, facing the ray.
    let ray = Ray::new(Vec3::new(0.0, 10.0, 0.0), Vec3::Y);
    let (hit, sp) = scene.intersect(&ray).expect("the sphere of radius 1e13 at y = 3e13 is hit");
    assert!((hit.t / 2e13 - 1.0).abs() < 0.02, "t = {}", hit.t);
    assert!(sp.ng.dot(-Vec3::Y) > 0.9, "{sp:?}");
}

#[test]
fn more_placed_triangles_than_a_u32_can_name_are_refused() {
    // 52 430 placements of an icosphere of 81 920 triangles: 4.295e9 in all, one placement past
    // u32::MAX. Refused while the placements are counted, before anything is built.
    let mut desc = scene_with_instances();
    let mut big = ball(6, &[0]);
    big.transforms = (0..52_430).map(|i| rows(Affine3A::from_translation(Vec3::new(i as f32 * 3.0, 0.0, 0.0)))).collect();
    desc.instanced_meshes = vec![big];
    let error = Scene::build(desc).err().expect("4.3e9 placed triangles must be refused").to_string();
    assert!(error.contains("more than 4294967295 triangles"), "{error}");
}
