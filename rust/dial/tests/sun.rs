//! A sun of angle 0 is a delta directional light (Blender allows it): a surface facing it
//! receives its strength E in W/m² and reflects albedo/π · E. `emitters.rs` checks a sun with a
//! disc; cargo-mutants found nothing that renders one without (`SunLight::is_delta` returning
//! false, which makes its radiance and pdf infinite and the image black, went unnoticed).
mod common;
use common::*;
use dial::film::PassImage;
use dial::integrator::{render_pass, PassContext};
use dial::{DialSettings, IntegratorKind, Scene};
use glam::Vec3;
use std::f32::consts::PI;

#[test]
fn a_sun_of_angle_zero_lights_a_floor_facing_it_with_its_strength() {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    b.quad(Vec3::ZERO, Vec3::X * 20.0, Vec3::Y * 20.0, floor);
    let mut desc = b.build(look_at(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO));
    desc.lights.push(sun_straight_down(3.0));
    let scene = Scene::build(desc).unwrap();
    let expected = 0.8 / PI * 3.0;
    for kind in [IntegratorKind::Path, IntegratorKind::Dial] {
        let mut out = PassImage::new(64, 0);
        for pass in 0..4 {
            // Direct light only: the floor cannot light itself.
            let ctx = PassContext { width: 8, height: 8, seed: 1, pass, max_bounces: 0, sampling: Default::default() };
            render_pass(kind, &scene, &ctx, &DialSettings::default(), &mut out);
            // Every connection to a delta light is exact: no noise to allow for, only rounding.
            for (i, c) in out.combined.iter().enumerate() {
                assert!((*c - Vec3::splat(expected)).abs().max_element() < 1e-4, "{kind:?}, pass {pass}, pixel {i}: {c} vs {expected}");
            }
        }
    }
}
