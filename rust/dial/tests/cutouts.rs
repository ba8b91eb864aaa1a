//! Cut-outs (`dial::material::cutout`) through whole renders: a surface that is all
//! transparent, by a constant or by a texture, renders as if it were not there, to the bit, in
//! both integrators (every query of every technique lets it through); and a half-transparent
//! sheet shows half of what is behind it and passes half the light, as independent choices.
mod common;
use common::*;
use dial::material::textured::{Input, Textures};
use dial::session::{RenderSettings, Session};
use dial::texture::program::{Op, Program};
use dial::texture::{Extension, Image, Interpolation, Texels};
use dial::{IntegratorKind, Material, Scene, SceneDesc};
use glam::{Vec3, Vec4};
use std::sync::Arc;

const SIZE: u32 = 24;

fn render(desc: SceneDesc, integrator: IntegratorKind, passes: u32) -> Vec<Vec3> {
    let scene = Arc::new(Scene::build(desc).unwrap());
    let settings = RenderSettings { seed: 3, max_passes: passes, max_bounces: 6, ..RenderSettings::new(SIZE, SIZE, integrator) };
    let mut s = Session::new(scene, settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    s.with_film(|f| f.mean())
}

/// The Cornell box with a glass sphere (caustics, projection maps) and, at the end of the
/// triangle list, horizontal quads across the middle of the box, each of `sheets`' materials
/// (added after the box's, so every index before them is the same with or without them).
fn box_with_sheets(sheets: &[(f32, Material)]) -> SceneDesc {
    let mut b = cornell_box();
    let glass = b.material(glass(1.0, 1.5));
    b.sphere(Vec3::new(0.4, 0.3, 0.35), 0.35, 2, glass);
    let box_triangles = b.triangles.len();
    for (x, material) in sheets {
        let m = b.material(material.clone());
        b.quad(Vec3::new(*x, 0.0, 1.2), Vec3::X * 0.3, Vec3::Y * 0.6, m);
    }
    let mut desc = b.build(cornell_camera());
    // One UV map: (0.25, 0.5) on the first sheet, (0.75, 0.5) on the second (texel 0 or 1 of a
    // 2 × 1 image), 0 on the box.
    let mut uv = vec![[[0.0f32; 2]; 3]; box_triangles];
    for k in 0..sheets.len() {
        uv.extend([[[0.25 + 0.5 * k as f32, 0.5]; 3]; 2]);
    }
    desc.textures.attributes.uv_maps = vec![uv];
    desc
}

fn white() -> Material {
    lambert("sheet", 0.75, 0.0)
}

#[test]
fn a_surface_transparent_by_a_constant_renders_as_if_it_were_not_there_to_the_bit() {
    let mut clear = white();
    clear.transparency = 1.0;
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let with = render(box_with_sheets(&[(0.0, clear.clone())]), integrator, 3);
        let mut without = box_with_sheets(&[(0.0, clear.clone())]);
        without.triangles.truncate(without.triangles.len() - 2);
        without.material_ids.truncate(without.triangles.len());
        without.textures.attributes.uv_maps[0].truncate(without.triangles.len());
        let without = render(without, integrator, 3);
        assert!(with.iter().zip(&without).all(|(a, b)| a == b), "{integrator:?}: the clear sheet changed the image");
        assert!(with.iter().any(|c| c.max_element() > 0.0));
    }
}

#[test]
fn a_surface_transparent_by_a_texture_renders_as_if_it_were_not_there_to_the_bit() {
    // Texel 0 is transparent (x = 1), texel 1 opaque: the first sheet is a hole, the second
    // renders as the same white sheet without a texture.
    let image = Image::new(2, 1, Texels::Float(vec![Vec4::ONE, Vec4::ZERO])).unwrap();
    let ops = vec![Op::Uv(0), Op::Image { vector: 0, image: 0, interpolation: Interpolation::Closest, extension: Extension::Extend }];
    let mut cut_out = white();
    cut_out.textures = Some(Arc::new(Textures { program: Program::new(ops).unwrap(), bindings: vec![(Input::Transparency, 1)] }));
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let mut textured = box_with_sheets(&[(-0.35, cut_out.clone()), (0.35, cut_out.clone())]);
        textured.textures.images = vec![image.clone()];
        let with = render(textured, integrator, 3);
        // The same scene with the hole's triangles left out and the opaque sheet plain white.
        let mut plain = box_with_sheets(&[(-0.35, white()), (0.35, white())]);
        let first = plain.triangles.len() - 4;
        plain.textures.attributes.uv_maps[0].drain(first..first + 2);
        plain.triangles.drain(first..first + 2);
        plain.material_ids.drain(first..first + 2);
        let without = render(plain, integrator, 3);
        let differing = with.iter().zip(&without).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "{integrator:?}: {differing} pixels differ");
    }
}

/// A white floor under a sun straight down (strength 3 W/m², so the lit floor is 0.8/π × 3),
/// seen from 5 m above through a black sheet at z = 2 with transparency `t` covering |x|, |y|
/// < 0.5. Direct light only: nothing but the floor reflects.
fn floor_under_a_sheet(t: f32) -> SceneDesc {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let mut black = lambert("sheet", 0.0, 0.0);
    black.transparency = t;
    let sheet = b.material(black);
    b.quad(Vec3::ZERO, Vec3::X * 3.0, Vec3::Y * 3.0, floor);
    b.quad(Vec3::new(0.0, 0.0, 2.0), Vec3::X * 0.5, Vec3::Y * 0.5, sheet);
    let mut camera = look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO);
    camera.lens = 50.0;
    let mut desc = b.build(camera);
    desc.lights.push(sun_straight_down(3.0));
    desc
}

#[test]
fn a_half_transparent_sheet_shows_half_of_what_is_behind_it_and_casts_half_a_shadow() {
    let lit = 0.8 / std::f32::consts::PI * 3.0;
    let passes = 32;
    // Pixels by what their camera rays meet on the floor (x, y at z = 0, pixel centres):
    // seen through the sheet (it covers |x| < 0.5·5/3 there) and in its shadow (|x| < 0.5);
    // seen through it and lit; seen past it (and lit). Pixels near an edge are left out.
    let camera = floor_under_a_sheet(0.5).camera;
    let half_view = 18.0 / camera.lens * 5.0; // the 36 mm sensor at 5 m
    let floor_at = |i: u32| ((i as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0) * half_view;
    let region = |x: u32, y: u32| {
        let r = floor_at(x).abs().max(floor_at(y).abs());
        match r {
            r if r < 0.4 => Some(0),
            r if (0.6..0.75).contains(&r) => Some(1),
            r if r > 0.95 => Some(2),
            _ => None,
        }
    };
    // Expected share of the lit floor's radiance: through (0.5) × unshadowed (0.5), through,
    // and all. Each pixel and pass is a Bernoulli draw of that probability of seeing `lit`
    // when the choices are independent: four standard errors of the region's mean.
    let expected = [0.25, 0.5, 1.0];
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let image = render(floor_under_a_sheet(0.5), integrator, passes);
        let mut sums = [(0.0f64, 0u32); 3];
        for y in 0..SIZE {
            for x in 0..SIZE {
                if let Some(k) = region(x, y) {
                    sums[k].0 += (image[(y * SIZE + x) as usize].x / lit) as f64;
                    sums[k].1 += 1;
                }
            }
        }
        for (k, (sum, count)) in sums.iter().enumerate() {
            assert!(*count >= 16, "region {k} has {count} pixels");
            let p = expected[k];
            let mean = sum / *count as f64;
            let se = (p * (1.0 - p) / (*count as f64 * passes as f64)).sqrt();
            assert!((mean - p).abs() <= 4.0 * se + 1e-4, "{integrator:?}, region {k}: {mean:.4} vs {p} ± {se:.4}");
        }
    }
}
