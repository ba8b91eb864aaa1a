//! `auto` (`integrator::choice`): the paper's renderer for mirrors, smooth glass and scenes of
//! much interreflection, `path` for scenes lit directly; and the session reports its choice.
mod common;
use common::*;
use dial::integrator::choice::{self, INDIRECT_SHARE_FOR_VPLS};
use dial::integrator::{render_pass, PassContext};
use dial::{film::PassImage, DialSettings, IntegratorKind, RenderSettings, Scene, Session};
use glam::Vec3;
use std::sync::Arc;

/// A grey sphere on a grey floor under an emissive quad, open to a black world: lit directly.
fn open_floor(sphere_material: Option<dial::Material>) -> Scene {
    let mut b = Builder::default();
    let grey = b.material(lambert("grey", 0.5, 0.0));
    let light = b.material(lambert("light", 0.0, 20.0));
    let sphere = sphere_material.map_or(grey, |m| b.material(m));
    b.quad(Vec3::ZERO, Vec3::X * 4.0, Vec3::Y * 4.0, grey);
    b.sphere(Vec3::new(0.0, 0.0, 0.6), 0.6, 2, sphere);
    b.quad(Vec3::new(0.0, 0.0, 3.0), Vec3::Y * 0.5, Vec3::X * 0.5, light);
    Scene::build(b.build(look_at(Vec3::new(3.0, -3.0, 2.0), Vec3::new(0.0, 0.0, 0.5)))).unwrap()
}

fn cornell() -> Scene {
    Scene::build(cornell_box().build(cornell_camera())).unwrap()
}

/// 1 − direct / all from `path` at `size`² and `passes` passes (independent of the pilot's
/// sampler: other seeds, independent streams).
fn measured_share(scene: &Scene, size: u32, passes: u64) -> f64 {
    let total = |bounces: u32| -> f64 {
        let mut out = PassImage::new((size * size) as usize, 0);
        (0..passes)
            .map(|pass| {
                let ctx = PassContext {
                    width: size,
                    height: size,
                    seed: 77,
                    pass,
                    max_bounces: bounces,
                    sampling: dial::math::rng::Sampling::Independent,
                };
                render_pass(IntegratorKind::Path, scene, &ctx, &DialSettings::default(), &mut out);
                out.combined.iter().map(|c| c.element_sum() as f64).sum::<f64>()
            })
            .sum()
    };
    1.0 - total(0) / total(12)
}

#[test]
fn a_scene_lit_directly_gets_path_and_a_closed_box_gets_dial() {
    let open = choice::choose(&open_floor(None), 64, 64, 12, 0);
    assert_eq!(open.integrator, IntegratorKind::Path, "{open:?}");
    let boxed = choice::choose(&cornell(), 64, 64, 12, 0);
    assert_eq!(boxed.integrator, IntegratorKind::Dial, "{boxed:?}");
    // The shares sit well away from the threshold, so the pilot's noise cannot flip them.
    let (open_share, box_share) = (open.indirect_share.unwrap(), boxed.indirect_share.unwrap());
    assert!(open_share < 0.5 * INDIRECT_SHARE_FOR_VPLS && box_share > 1.2 * INDIRECT_SHARE_FOR_VPLS, "{open_share} {box_share}");
    assert!(boxed.reason.starts_with("dial") && open.reason.starts_with("path"));
}

#[test]
fn the_pilots_indirect_share_is_the_scenes() {
    // Against 256 independent passes at 48²: the pilot (16 stratified passes at 32²) is within
    // 0.03 of it on both scenes, a tenth of the gap between them and the threshold's margins.
    for scene in [open_floor(None), cornell()] {
        let pilot = choice::indirect_share(&scene, 64, 64, 12, 0) as f64;
        let measured = measured_share(&scene, 48, 256);
        assert!((pilot - measured).abs() < 0.03, "pilot {pilot:.3} measured {measured:.3}");
    }
}

#[test]
fn a_mirror_or_smooth_glass_gets_dial_without_a_pilot() {
    for material in [dial::testing::mirror(), dial::testing::glass()] {
        let chosen = choice::choose(&open_floor(Some(material)), 64, 64, 12, 0);
        assert_eq!(chosen.integrator, IntegratorKind::Dial);
        assert_eq!(chosen.indirect_share, None);
    }
    // A rough metal is found by BSDF sampling and light samples alike: the pilot decides.
    let rough = layered("rough metal", vec![reflect(0.6, Vec3::splat(0.9))], Vec3::ZERO);
    assert_eq!(choice::choose(&open_floor(Some(rough)), 64, 64, 12, 0).integrator, IntegratorKind::Path);
}

#[test]
fn a_black_scene_and_zero_bounces_choose_without_dividing_by_zero() {
    let mut b = Builder::default();
    let grey = b.material(lambert("grey", 0.5, 0.0));
    b.quad(Vec3::ZERO, Vec3::X, Vec3::Y, grey);
    let dark = Scene::build(b.build(look_at(Vec3::new(0.0, -3.0, 2.0), Vec3::ZERO))).unwrap();
    assert_eq!(choice::indirect_share(&dark, 16, 16, 12, 0), 0.0);
    assert_eq!(choice::indirect_share(&cornell(), 1, 1, 0, 0), 0.0);
    // A 1 × 1000 render's pilot keeps a height the pilot can render.
    assert!(choice::indirect_share(&cornell(), 1, 1000, 12, 0).is_finite());
}

#[test]
fn the_session_reports_what_auto_chose_and_renders_with_it() {
    let scene = Arc::new(open_floor(None));
    let mut auto =
        Session::new(scene.clone(), RenderSettings { max_passes: 4, ..RenderSettings::new(32, 32, IntegratorKind::Auto) }).unwrap();
    auto.start().unwrap();
    auto.wait(None).unwrap();
    let chosen = auto.stats().choice.expect("auto reports its choice");
    assert_eq!(chosen.integrator, IntegratorKind::Path);
    // Rendered by path: no VPL was stored.
    assert_eq!(auto.stats().totals.ppgi.vpls_stored, 0);
    let mut dial = Session::new(scene, RenderSettings { max_passes: 4, ..RenderSettings::new(32, 32, IntegratorKind::Dial) }).unwrap();
    dial.start().unwrap();
    dial.wait(None).unwrap();
    assert!(dial.stats().choice.is_none() && dial.stats().totals.ppgi.vpls_stored > 0);
    // Technique passes are dial's techniques: auto takes dial for them, without a pilot.
    let settings = RenderSettings { max_passes: 1, technique_passes: true, ..RenderSettings::new(32, 32, IntegratorKind::Auto) };
    let mut techniques = Session::new(Arc::new(open_floor(None)), settings).unwrap();
    techniques.start().unwrap();
    techniques.wait(None).unwrap();
    assert_eq!(techniques.stats().choice, Some(dial::integrator::choice::Choice::for_technique_passes()));
    assert!(techniques.stats().totals.ppgi.vpls_stored > 0);
}
