//! Textured materials through whole renders: a texture that is one colour renders as that
//! constant colour does, to the bit, in both integrators; and an image on a floor under a
//! uniform world shows each texel's albedo × the world's radiance where the camera sees it.
mod common;
use common::*;
use dial::material::textured::{Input, Textures};
use dial::session::{RenderSettings, Session};
use dial::texture::program::{Op, Program};
use dial::texture::{Extension, Image, Interpolation, Texels};
use dial::{IntegratorKind, Scene, SceneDesc};
use glam::{Vec3, Vec4};
use std::sync::Arc;

const SIZE: u32 = 16;

fn render(desc: SceneDesc, integrator: IntegratorKind, passes: u32) -> Vec<Vec3> {
    let scene = Arc::new(Scene::build(desc).unwrap());
    let settings = RenderSettings { seed: 7, max_passes: passes, max_bounces: 4, ..RenderSettings::new(SIZE, SIZE, integrator) };
    let mut s = Session::new(scene, settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    s.with_film(|f| f.mean())
}

/// A floor (uv 0..1 over it) seen from straight above, lit by a uniform world of radiance 1
/// only: a Lambertian floor then returns its albedo, with no variance under cosine sampling.
fn floor_scene(floor: dial::Material) -> SceneDesc {
    let mut b = Builder::default();
    let m = b.material(floor);
    b.quad(Vec3::ZERO, Vec3::X, Vec3::Y, m);
    let mut camera = look_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO);
    camera.lens = 50.0;
    let mut desc = b.build(camera);
    desc.world = Some(Vec3::ONE);
    // Builder::quad's corners are c − u − v, c + u − v, c + u + v, c − u + v.
    let corner = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    desc.textures.attributes.uv_maps = vec![vec![[corner[0], corner[1], corner[2]], [corner[0], corner[2], corner[3]]]];
    desc
}

fn image_texture(image: u32, interpolation: Interpolation) -> Vec<Op> {
    vec![Op::Uv(0), Op::Image { vector: 0, image, interpolation, extension: Extension::Repeat }]
}

fn textured_albedo(texels: Texels, width: u32, height: u32) -> (dial::Material, Image) {
    let mut material = layered("textured", vec![reflect(0.0, Vec3::splat(0.5))], Vec3::ZERO);
    let program = Program::new(image_texture(0, Interpolation::Closest)).unwrap();
    material.textures = Some(Arc::new(Textures { program, bindings: vec![(Input::LayerColor { component: 0, layer: 0 }, 1)] }));
    (material, Image::new(width, height, texels).unwrap())
}

#[test]
fn a_one_colour_texture_renders_as_its_constant_colour_to_the_bit() {
    let code = [200u8, 90, 30, 255];
    let linear = Vec3::from_array([0, 1, 2].map(|i| dial::texture::image::srgb_to_linear(code[i] as f32 / 255.0)));
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let (material, image) = textured_albedo(Texels::Srgb8(vec![code]), 1, 1);
        let mut textured = floor_scene(material);
        textured.textures.images = vec![image];
        let constant = floor_scene(layered("constant", vec![reflect(0.0, linear)], Vec3::ZERO));
        let (a, b) = (render(textured, integrator, 4), render(constant, integrator, 4));
        assert!(a.iter().zip(&b).all(|(x, y)| x == y), "{integrator:?}: textured {:?} vs constant {:?}", a[100], b[100]);
    }
}

#[test]
fn an_image_on_a_floor_under_a_uniform_world_shows_each_texels_albedo() {
    // 2×2 texels, bottom row first: the floor's quadrants in uv.
    let colors =
        [Vec4::new(0.8, 0.1, 0.1, 1.0), Vec4::new(0.1, 0.8, 0.1, 1.0), Vec4::new(0.1, 0.1, 0.8, 1.0), Vec4::new(0.5, 0.5, 0.5, 1.0)];
    let (material, image) = textured_albedo(Texels::Float(colors.to_vec()), 2, 2);
    let mut desc = floor_scene(material);
    desc.textures.images = vec![image];
    let image = render(desc, IntegratorKind::Path, 16);
    // The camera looks down −z with +y up in the image: pixel row 0 is the top (v = 1).
    let quadrant = |x: u32, y: u32| colors[(y < SIZE / 2) as usize * 2 + (x >= SIZE / 2) as usize].truncate();
    // Each pixel is its texel's albedo times a grey estimate of the world's light (next-event
    // and BSDF samples of a uniform world): the colour is exact up to that one factor.
    let mut factors = Vec::new();
    for (y, x) in (1..SIZE - 1)
        .flat_map(|y| (1..SIZE - 1).map(move |x| (y, x)))
        .filter(|&(y, x)| x != SIZE / 2 && y != SIZE / 2 && x + 1 != SIZE / 2 && y + 1 != SIZE / 2)
    {
        let ratio = image[(y * SIZE + x) as usize] / quadrant(x, y);
        assert!((ratio.max_element() - ratio.min_element()) < 1e-4 * ratio.x, "pixel ({x}, {y}): {ratio} is not grey");
        factors.push(ratio.x as f64);
    }
    let n = factors.len() as f64;
    let mean = factors.iter().sum::<f64>() / n;
    let sd = (factors.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    // Pixels are independent samples of that factor, whose expectation is 1 (the world's
    // radiance): four standard errors.
    assert!((mean - 1.0).abs() < 4.0 * sd / n.sqrt() + 1e-4, "world factor {mean} ± {}", sd / n.sqrt());
}

#[test]
fn scenes_refuse_textures_that_read_what_they_do_not_have() {
    let (material, _) = textured_albedo(Texels::Float(vec![Vec4::ONE]), 1, 1);
    let no_image = floor_scene(material.clone());
    let err = Scene::build(no_image).err().expect("image 0 is missing").to_string();
    assert!(err.contains("image 0"), "{err}");
    let mut no_uv = floor_scene(material);
    no_uv.textures.attributes.uv_maps.clear();
    no_uv.textures.images = vec![Image::new(1, 1, Texels::Float(vec![Vec4::ONE])).unwrap()];
    let err = Scene::build(no_uv).err().expect("UV map 0 is missing").to_string();
    assert!(err.contains("UV map 0"), "{err}");
    let mut nan_uv = floor_scene(layered("plain", vec![reflect(0.0, Vec3::ONE)], Vec3::ZERO));
    nan_uv.textures.attributes.uv_maps[0][1][2] = [f32::NAN, 0.0];
    let err = Scene::build(nan_uv).err().expect("a NaN uv").to_string();
    assert!(err.contains("not finite"), "{err}");
}

/// A diffuse floor under a downward emitter quad (at z = 1, 1 m square), seen from above
/// through a gap beside the emitter: the floor's image is lit by the emitter only.
fn lamp_scene(emitter: dial::Material, half_width: f32, offset_x: f32) -> SceneDesc {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let lamp = b.material(emitter);
    b.quad(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0, floor);
    b.quad(Vec3::new(offset_x, 0.0, 1.0), Vec3::X * half_width, -Vec3::Y * 0.5, lamp);
    let mut camera = look_at(Vec3::new(0.0, -3.0, 3.0), Vec3::ZERO);
    camera.lens = 35.0;
    let mut desc = b.build(camera);
    let corner = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let lamp_uv = vec![[corner[0], corner[1], corner[2]], [corner[0], corner[2], corner[3]]];
    desc.textures.attributes.uv_maps = vec![[vec![[[0.0; 2]; 3]; 2], lamp_uv].concat()];
    desc
}

/// An emitter whose emission is an image (radiance per texel, Closest).
fn textured_emitter(texels: Vec<Vec4>, width: u32) -> (dial::Material, Image) {
    let mut material = layered("lamp", vec![], Vec3::ONE);
    let program = Program::new(image_texture(0, Interpolation::Closest)).unwrap();
    material.textures = Some(Arc::new(Textures { program, bindings: vec![(Input::Emission, 1)] }));
    (material, Image::new(width, 1, Texels::Float(texels)).unwrap())
}

#[test]
fn a_one_colour_emission_texture_renders_as_its_constant_emission_to_the_bit() {
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let (material, image) = textured_emitter(vec![Vec4::new(3.0, 2.0, 1.0, 1.0)], 1);
        let mut textured = lamp_scene(material, 0.5, 0.0);
        textured.textures.images = vec![image];
        let constant = lamp_scene(layered("lamp", vec![], Vec3::new(3.0, 2.0, 1.0)), 0.5, 0.0);
        let (a, b) = (render(textured, integrator, 4), render(constant, integrator, 4));
        let differ: Vec<_> = a.iter().zip(&b).enumerate().filter(|(_, (x, y))| x != y).map(|(i, (x, y))| (i, *x, *y)).collect();
        assert!(differ.is_empty(), "{integrator:?}: {} pixels differ, first {:?}", differ.len(), differ.first());
    }
}

#[test]
fn an_emission_texture_lights_as_the_part_of_the_emitter_it_lights() {
    // The lamp's left half emits 4 (texel 0), its right half nothing (texel 1): the floor must
    // be lit as by a constant lamp of the left half alone. Light is sampled over the whole
    // quad by its mean radiance, so half the samples find black: noisier, not biased.
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let mut means = [Vec::new(), Vec::new()];
        for seed in 0..8u64 {
            let (material, image) = textured_emitter(vec![Vec4::new(4.0, 4.0, 4.0, 1.0), Vec4::ZERO], 2);
            let mut textured = lamp_scene(material, 0.5, 0.0);
            textured.textures.images = vec![image];
            let half = lamp_scene(layered("lamp", vec![], Vec3::splat(4.0)), 0.25, -0.25);
            for (k, desc) in [textured, half].into_iter().enumerate() {
                let scene = Arc::new(Scene::build(desc).unwrap());
                let settings = RenderSettings { seed, max_passes: 8, max_bounces: 1, ..RenderSettings::new(SIZE, SIZE, integrator) };
                let mut s = Session::new(scene, settings).unwrap();
                s.start().unwrap();
                assert!(s.wait(None).unwrap());
                let image = s.with_film(|f| f.mean());
                means[k].push(image.iter().map(|c| c.x as f64).sum::<f64>() / image.len() as f64);
            }
        }
        let stats = |v: &Vec<f64>| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (m, v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0) / v.len() as f64)
        };
        let ((a, va), (b, vb)) = (stats(&means[0]), stats(&means[1]));
        // Eight seeds each: the difference of the means within 5 standard errors (a t statistic
        // of 14 degrees of freedom: a false alarm about once in 5 000 runs).
        assert!((a - b).abs() < 5.0 * (va + vb).sqrt(), "{integrator:?}: textured {a} ± {} vs half lamp {b} ± {}", va.sqrt(), vb.sqrt());
        assert!(b > 0.01, "the floor is lit: {b}");
    }
}
