//! What fuzzing found, as explicit scenes (the saved byte inputs in regressions/ depend on the
//! decoder's byte layout; these do not). Before the fixes each built and then traced rays with
//! NaN or infinite origins or directions (a debug-assertion panic in obvhs' `Ray::new`, in
//! release builds silently lost samples) or returned an infinite pixel; now each is refused
//! with a message, and `dial_fuzz::check` runs every one without a panic.
//!
//!   cargo test --release --no-default-features --manifest-path rust/fuzz/Cargo.toml
use dial::DialSettings;
use dial::IntegratorKind;
use dial::{CameraDesc, Component, Layer, LayerKind, LightDesc, LightShape, Material, RenderSettings, Scene, SceneDesc, Session};
use dial_fuzz::{check, Case};
use glam::{Mat4, Vec2, Vec3};
use std::sync::Arc;

/// The emitting quad of tests/test_binding.py seen by its camera, lit by a point light.
fn quad() -> SceneDesc {
    let mut grey = Material::diffuse("grey", Vec3::splat(0.5));
    grey.emission = Vec3::splat(2.0);
    SceneDesc {
        positions: vec![[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 2.0], [-1.0, 0.0, 2.0]],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        normals: None,
        material_ids: vec![0, 0],
        materials: vec![grey],
        lights: vec![light(LightShape::Point { radius: 0.1, soft_falloff: true })],
        world: None,
        camera: CameraDesc { camera_to_world: camera_matrix(Vec3::new(0.0, -3.5, 1.0)), lens: 40.0, ..CameraDesc::default() },
        specular_threshold: 0.2,
        transparent_background: false,
        textures: Default::default(),
        environment: None,
        instanced_meshes: Vec::new(),
    }
}

fn camera_matrix(position: Vec3) -> Mat4 {
    // Looking along +Y with +Z up (the camera's −Z is world +Y).
    Mat4::from_cols(Vec3::X.extend(0.0), Vec3::Z.extend(0.0), Vec3::NEG_Y.extend(0.0), position.extend(1.0))
}

fn light(shape: LightShape) -> LightDesc {
    LightDesc {
        shape,
        power: Vec3::splat(50.0),
        position: Vec3::new(0.0, -1.0, 1.0),
        direction: Vec3::NEG_Z,
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    }
}

fn case(scene: SceneDesc) -> Case {
    Case {
        scene,
        width: 4,
        height: 3,
        seed: 1,
        pass: 0,
        max_bounces: 4,
        dial: DialSettings { photons_per_pixel: 500.0 / 12.0, vpl_paths: 4, ..DialSettings::default() },
        technique_passes: true,
    }
}

/// Refused by `Scene::build` with a message containing `message`; and the fuzz target is clean.
fn refused(scene: SceneDesc, message: &str) {
    let error = Scene::build(scene.clone()).err().expect("the scene must be refused").to_string();
    assert!(error.contains(message), "{error}");
    let outcome = check(case(scene));
    assert!(!outcome.built);
}

#[test]
fn the_fixture_itself_renders_light() {
    let outcome = check(case(quad()));
    assert!(outcome.built && outcome.passes == 2 && outcome.lit_pixels > 0, "{outcome:?}");
}

#[test]
fn an_area_light_with_a_zero_axis() {
    // Its half extent normalize()d to NaN: NaN VPL origins.
    let mut s = quad();
    s.lights = vec![LightDesc { axis_v: Vec3::ZERO, ..light(LightShape::Area { ellipse: true, size_u: 0.9, size_v: 0.6 }) }];
    refused(s, "must be non-zero");
}

#[test]
fn a_light_far_beyond_the_geometry_limit() {
    // Sampled points on an area light at -3.4e38 m overflowed to infinity.
    let mut s = quad();
    s.lights =
        vec![LightDesc { position: Vec3::new(0.0, 2.4, -f32::MAX), ..light(LightShape::Area { ellipse: true, size_u: 2.7, size_v: 9.9 }) }];
    refused(s, "lies beyond");
    let mut s = quad();
    s.lights = vec![light(LightShape::Point { radius: 3e38, soft_falloff: false })];
    refused(s, "out-of-range size");
}

#[test]
fn a_light_of_f32_max_watts() {
    // Passed the finite selection-weight check; its estimates overflowed (an infinite pixel).
    let mut s = quad();
    s.lights =
        vec![LightDesc { power: Vec3::new(8.6, 0.0, f32::MAX), ..light(LightShape::Area { ellipse: true, size_u: 7.0, size_v: 3.2 }) }];
    refused(s, "beyond the 1e30 W");
}

#[test]
fn lights_so_small_their_radiance_overflows() {
    // An ellipse 1.2e-38 m wide (f32::MIN_POSITIVE): radiance P/(π·area) was infinite, and a VPL
    // connection to it an infinite pixel (found once cut-outs let eye paths reach the light's
    // surroundings). It emits nothing, as a zero-size area light; a sphere light that small is
    // the point light it shrinks to.
    for shape in [
        LightShape::Area { ellipse: true, size_u: 5.2, size_v: f32::MIN_POSITIVE },
        LightShape::Point { radius: 1e-30, soft_falloff: false },
    ] {
        let mut s = quad();
        s.lights = vec![LightDesc { power: Vec3::splat(9e3), ..light(shape.clone()) }];
        let outcome = check(case(s));
        assert!(outcome.built && outcome.passes == 2, "{shape:?}: {outcome:?}");
    }
}

#[test]
fn a_layer_colour_above_one() {
    // An albedo of 2e23 made the path tracer's throughput infinite in two bounces.
    let mut s = quad();
    s.materials = vec![Material {
        components: vec![Component {
            weight: 1.0,
            layers: vec![Layer {
                kind: LayerKind::Reflect,
                kappa: 0.375,
                color: Vec3::new(2.1e23, 0.8, 0.9),
                ior: 1.25,
                weight: 0.9,
                fresnel: false,
            }],
        }],
        ..Material::diffuse("bright", Vec3::ONE)
    }];
    refused(s, "must be in [0, 1]");
}

#[test]
fn a_camera_far_beyond_the_geometry_limit() {
    // Its rays' origins, pushed back for the BVH query, overflowed to -inf.
    let mut s = quad();
    s.camera.camera_to_world = camera_matrix(Vec3::new(0.0, -3.5, -f32::MAX));
    refused(s, "lies beyond");
}

#[test]
fn a_camera_with_a_zero_axis_and_a_non_affine_bottom_row() {
    // The 4x4 determinant was far from 0, but the zero X axis normalize()d to NaN.
    let mut s = quad();
    let mut m = camera_matrix(Vec3::new(0.0, -3.5, 1.0));
    m.x_axis = glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
    s.camera.camera_to_world = m;
    refused(s, "singular");
}

#[test]
fn a_view_plane_that_overflows_is_refused_by_the_session() {
    // A 3.4e38 mm sensor behind a 0.56 mm lens: every camera ray's direction was NaN.
    let mut s = quad();
    s.camera.lens = 0.5625;
    s.camera.sensor_width = f32::MAX;
    let scene = Arc::new(Scene::build(s.clone()).expect("the scene itself is valid"));
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let error = Session::new(scene.clone(), RenderSettings::new(1, 3, integrator)).err().expect("refused").to_string();
        assert!(error.contains("rays at 1x3 are not finite"), "{error}");
    }
    // Huge shifts and pixel aspects overflow the same way.
    let mut s2 = quad();
    s2.camera.shift = Vec2::new(3e38, 0.0);
    let scene = Arc::new(Scene::build(s2).expect("valid"));
    assert!(Session::new(scene, RenderSettings::new(4, 4, IntegratorKind::Path)).is_err());
    let outcome = check(case(s));
    assert!(outcome.built && outcome.passes == 0, "{outcome:?}");
}

#[test]
fn the_saved_inputs_run_clean() {
    // regressions/: inputs of the current decoder that once failed; known/: obvhs' debug-only
    // self-check failures, which the target counts instead of reporting. This crate builds
    // obvhs without debug assertions (Cargo.toml), so there they must render as in a release
    // build; with obvhs' self-check compiled in, they must trip it.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for sub in ["regressions", "known"] {
        for entry in std::fs::read_dir(dir.join(sub)).unwrap() {
            let path = entry.unwrap().path();
            let outcome = dial_fuzz::run(&std::fs::read(&path).unwrap());
            if sub == "known" {
                assert!(outcome.obvhs_self_check_failed || outcome.built, "{}: {outcome:?}", path.display());
            }
        }
    }
}
