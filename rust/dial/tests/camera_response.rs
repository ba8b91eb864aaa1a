//! What camera rays see (`CameraPath`): holdouts, surfaces invisible to the camera and a
//! transparent background, and the alpha they give, against the same scenes without them.
mod common;
use common::*;
use dial::film::PassImage;
use dial::integrator::{render_pass, IntegratorKind, PassContext};
use dial::material::CameraResponse;
use dial::{Film, Scene, SceneDesc};
use glam::Vec3;

const SIZE: u32 = 24;

/// The Cornell box with a black quad in front of its opening covering the middle of the view;
/// black, so that it reflects nothing and only what camera rays make of it matters.
fn box_with_a_screen(camera: CameraResponse) -> SceneDesc {
    let mut b = cornell_box();
    let mut black = lambert("screen", 0.0, 0.0);
    black.camera = camera;
    let screen = b.material(black);
    b.quad(Vec3::new(0.0, -2.0, 1.0), Vec3::new(0.0, 0.0, 0.3), Vec3::new(0.3, 0.0, 0.0), screen);
    b.build(cornell_camera())
}

/// The film's RGBA after `passes` passes (alpha 1 where the scene has no alpha).
fn render(desc: SceneDesc, kind: IntegratorKind, passes: u32) -> Vec<f32> {
    let scene = Scene::build(desc).unwrap();
    let pixels = (SIZE * SIZE) as usize;
    let mut film = Film::new(SIZE, SIZE).with_alpha(scene.has_alpha);
    let mut out = PassImage::new(pixels, 0).with_alpha(scene.has_alpha);
    for pass in 0..passes {
        let ctx = PassContext { width: SIZE, height: SIZE, seed: 7, pass: pass as u64, max_bounces: 8, sampling: Default::default() };
        render_pass(kind, &scene, &ctx, &Default::default(), &mut out);
        film.add_pass_image(&out);
    }
    film.rgba()
}

fn alpha(rgba: &[f32]) -> Vec<f32> {
    rgba.chunks(4).map(|p| p[3]).collect()
}

#[test]
fn a_holdout_shows_nothing_takes_the_alpha_and_leaves_every_other_pixel_as_it_was() {
    for kind in [IntegratorKind::Path, IntegratorKind::Dial] {
        let plain = render(box_with_a_screen(CameraResponse::default()), kind, 4);
        let holdout = render(box_with_a_screen(CameraResponse { holdout: 1.0, visible: true }), kind, 4);
        let a = alpha(&holdout);
        let hole: Vec<usize> = (0..a.len()).filter(|&i| a[i] == 0.0).collect();
        assert!(hole.len() > 20, "{kind:?}: the screen covers the middle of the view ({} pixels)", hole.len());
        assert!(alpha(&plain).iter().all(|&x| x == 1.0), "no alpha without a holdout");
        for &i in &hole {
            assert_eq!(&holdout[4 * i..4 * i + 3], &[0.0; 3], "{kind:?}: a holdout shows nothing");
        }
        if kind == IntegratorKind::Path {
            // Pixels whose camera rays miss the screen take the same samples: the same values.
            for i in (0..a.len()).filter(|&i| a[i] == 1.0) {
                assert_eq!(&holdout[4 * i..4 * i + 3], &plain[4 * i..4 * i + 3], "pixel {i}");
            }
        }
    }
}

#[test]
fn a_half_holdout_takes_half_the_alpha() {
    let holdout = render(box_with_a_screen(CameraResponse { holdout: 0.5, visible: true }), IntegratorKind::Path, 2);
    let a = alpha(&holdout);
    assert!(a.iter().filter(|&&x| x == 0.5).count() > 20);
    assert!(a.iter().all(|&x| (0.5..=1.0).contains(&x)));
}

#[test]
fn camera_rays_pass_a_surface_invisible_to_them() {
    // Without the screen the camera sees into the box; with it invisible to the camera, the
    // same, sample for sample (the black screen reflects and blocks nothing the camera's
    // paths need); visible, it hides the middle.
    let mut b = cornell_box();
    let _unused = b.material(lambert("screen", 0.0, 0.0));
    let without = render(b.build(cornell_camera()), IntegratorKind::Path, 4);
    let invisible = render(box_with_a_screen(CameraResponse { holdout: 0.0, visible: false }), IntegratorKind::Path, 4);
    let visible = render(box_with_a_screen(CameraResponse::default()), IntegratorKind::Path, 4);
    // Equal within float rounding: the screen changes the BVH, and with it which of two
    // triangles sharing an edge a ray on that edge reports, and a camera ray continues from
    // its point on the screen (its origin rounded there). 1e-4 held with independent
    // samples; with stratified ones the worst pixel was 1.09e-4: 5e-4 is still far below the
    // few per cent a sample taken differently would move a 4-pass pixel.
    let worst = invisible.iter().zip(&without).map(|(a, b)| (a - b).abs() / b.abs().max(1e-3)).fold(0.0f32, f32::max);
    assert!(worst < 5e-4, "largest relative difference {worst}");
    let hidden = visible.chunks(4).zip(without.chunks(4)).filter(|(v, w)| v[..3] != w[..3]).count();
    assert!(hidden > 20, "the visible screen hides {hidden} pixels");
}

#[test]
fn a_transparent_background_hides_the_world_from_camera_rays_only() {
    let mut desc = box_with_a_screen(CameraResponse::default());
    desc.world = Some(Vec3::splat(0.5));
    let opaque = render(desc.clone(), IntegratorKind::Path, 4);
    desc.transparent_background = true;
    let transparent = render(desc, IntegratorKind::Path, 4);
    let a = alpha(&transparent);
    let outside: Vec<usize> = (0..a.len()).filter(|&i| a[i] == 0.0).collect();
    assert!(!outside.is_empty(), "the camera sees past the box at the image's edge");
    for i in 0..a.len() {
        if a[i] == 0.0 {
            assert_eq!(&transparent[4 * i..4 * i + 3], &[0.0; 3]);
            assert!(opaque[4 * i] > 0.0, "the opaque render shows the world there");
        } else if a[i] == 1.0 {
            // Inside the box the world still lights, through the opening: the same samples.
            assert_eq!(&transparent[4 * i..4 * i + 3], &opaque[4 * i..4 * i + 3]);
        }
    }
}
