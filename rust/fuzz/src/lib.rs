//! The fuzz target body shared by the libFuzzer driver (`fuzz_targets/scene_build.rs`) and
//! the stable randomized driver (`src/bin/fuzz-stable.rs`).
//!
//! [`decode`] turns arbitrary bytes into a [`SceneDesc`] (positions with NaN/Inf/huge/denormal
//! values, out-of-range triangle and material indices, materials with arbitrary layers, lights
//! of every kind, optional normals, singular or non-finite camera matrices) and the settings
//! of one small pass. [`run`] builds the scene and, when `Scene::build` accepts it, renders
//! one pass with each integrator and checks every estimate.
//!
//! What counts as a bug (a panic here, a crash for libFuzzer):
//! - a panic or abort anywhere in `Scene::build` or a pass (an `Err` from `Scene::build` or
//!   from the settings' `validate` is fine: those are the clear messages);
//! - a pass estimate, combined or per technique, that is NaN, infinite or negative (checked
//!   on the integrator's raw output, before the film would hide it as a rejected sample);
//! - a hang: libFuzzer's `-timeout`, and the stable driver's watchdog.
use arbitrary::{Result, Unstructured};
use dial::camera::SensorFit;
use dial::film::PassImage;
use dial::integrator::ppgi::Technique;
use dial::integrator::{choice, render_pass, IntegratorKind, PassContext};
use dial::math::Sampling;
use dial::DialSettings;
use dial::{
    ApertureDesc, CameraDesc, Component, Layer, LayerKind, LightDesc, LightShape, Material, Projection, RenderSettings, Scene, SceneDesc,
    Session,
};
use glam::{Mat4, Vec2, Vec3};
use std::cell::Cell;
use std::sync::{Arc, Once, OnceLock};

/// Size limits, so that one input renders in milliseconds.
pub const MAX_VERTICES: usize = 48;
pub const MAX_TRIANGLES: usize = 48;
pub const MAX_MATERIALS: usize = 5;
pub const MAX_LIGHTS: usize = 6;

/// One decoded input: the scene and the pass to render.
#[derive(Clone, Debug)]
pub struct Case {
    pub scene: SceneDesc,
    pub width: u32,
    pub height: u32,
    pub seed: u64,
    pub pass: u64,
    pub max_bounces: u32,
    pub dial: DialSettings,
    pub technique_passes: bool,
}

const SPECIAL: [f32; 24] = [
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    0.0,
    -0.0,
    f32::MIN_POSITIVE,
    1e-40, // denormal
    -1e-40,
    1e-30,
    f32::EPSILON,
    f32::MAX,
    f32::MIN,
    1e17, // dial::scene::MAX_COORDINATE
    -1e17,
    1.0000001e17,
    1e18,
    1e30,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e-3,
    1e6,
    -1e6,
];

thread_local! {
    /// How often this input's values are wild (special floats, bad indices): one in
    /// 2^CHAOS draws. Chosen per input by its first byte, so that most inputs build (few
    /// bad values) while others test the validation (many).
    static CHAOS: std::cell::Cell<u32> = const { std::cell::Cell::new(3) };
}

/// True once in 2^CHAOS draws (never for CHAOS = 31).
fn wild(u: &mut Unstructured) -> Result<bool> {
    let chaos = CHAOS.with(|c| c.get());
    if chaos >= 31 {
        return Ok(false);
    }
    Ok(u.int_in_range(0u32..=(1 << chaos) - 1)? == 0)
}

/// Any float: mostly small values on a grid, sometimes a special value or raw bits.
fn any_f32(u: &mut Unstructured) -> Result<f32> {
    if wild(u)? {
        return any_f32_wild(u);
    }
    Ok(u.int_in_range(-64i32..=64)? as f32 / 16.0)
}

/// A float meant to be in [0, 1] (colours, κ, weights), sometimes anything.
fn unit_f32(u: &mut Unstructured) -> Result<f32> {
    if wild(u)? {
        return any_f32_wild(u);
    }
    Ok(match u.int_in_range(0u8..=9)? {
        0 => *u.choose(&[0.0, 1.0, 0.2, 0.20000001, 0.999, 0.9999999, 1.0000001])?,
        _ => u.int_in_range(0u8..=16)? as f32 / 16.0,
    })
}

/// A positive-ish scale (sizes, radii, angles), sometimes anything.
fn size_f32(u: &mut Unstructured) -> Result<f32> {
    if wild(u)? {
        return any_f32_wild(u);
    }
    Ok(match u.int_in_range(0u8..=7)? {
        0 => 0.0,
        _ => u.int_in_range(1u16..=400)? as f32 / 40.0,
    })
}

/// A special value or raw bits.
fn any_f32_wild(u: &mut Unstructured) -> Result<f32> {
    Ok(if u.ratio(1u8, 4)? { f32::from_bits(u.arbitrary()?) } else { *u.choose(&SPECIAL)? })
}

fn vec3(u: &mut Unstructured, f: fn(&mut Unstructured) -> Result<f32>) -> Result<Vec3> {
    Ok(Vec3::new(f(u)?, f(u)?, f(u)?))
}

/// A direction: usually an axis or a random grid vector, sometimes anything (zero, NaN).
fn direction(u: &mut Unstructured) -> Result<Vec3> {
    if wild(u)? {
        return Ok(if u.arbitrary()? { Vec3::ZERO } else { vec3(u, any_f32_wild)? });
    }
    Ok(match u.int_in_range(0u8..=3)? {
        0 | 1 => *u.choose(&[Vec3::X, Vec3::Y, Vec3::Z, Vec3::NEG_X, Vec3::NEG_Y, Vec3::NEG_Z])?,
        _ => Vec3::new(u.int_in_range(-8i8..=8)? as f32, u.int_in_range(-8i8..=8)? as f32, u.int_in_range(-8i8..=8)? as f32) / 8.0,
    })
}

/// An index below `n` most of the time, sometimes at or past it (or anything).
fn index(u: &mut Unstructured, n: usize) -> Result<u32> {
    if wild(u)? {
        return Ok(if u.arbitrary()? { u.arbitrary()? } else { n as u32 });
    }
    u.int_in_range(0..=n.saturating_sub(1) as u32)
}

fn layer(u: &mut Unstructured) -> Result<Layer> {
    Ok(Layer {
        kind: if u.arbitrary()? { LayerKind::Reflect } else { LayerKind::Transmit },
        kappa: unit_f32(u)?,
        color: vec3(u, unit_f32)?,
        ior: match u.int_in_range(0u8..=5)? {
            0 if wild(u)? => any_f32_wild(u)?,
            1 => *u.choose(&[1.0, 1.0001, 0.9999, 1000.0, 1e-3, 1e4, f32::MIN_POSITIVE])?,
            _ => 1.0 + u.int_in_range(0u8..=40)? as f32 / 20.0,
        },
        weight: unit_f32(u)?,
        fresnel: u.arbitrary()?,
    })
}

fn material(u: &mut Unstructured, i: usize) -> Result<Material> {
    let n_components = u.int_in_range(0..=3)?;
    let mut components = Vec::new();
    for _ in 0..n_components {
        let n_layers = u.int_in_range(0..=4)?;
        let layers = (0..n_layers).map(|_| layer(u)).collect::<Result<_>>()?;
        components.push(Component { weight: unit_f32(u)?, layers });
    }
    let emission = if u.ratio(1u8, 3)? { vec3(u, size_f32)? } else { Vec3::ZERO };
    let dispersion = match u.int_in_range(0u8..=5)? {
        0 if wild(u)? => any_f32_wild(u)?,
        1 => u.int_in_range(1u8..=20)? as f32 / 100.0,
        _ => 0.0,
    };
    Ok(Material {
        name: format!("m{i}"),
        components,
        emission,
        dispersion,
        // Scene::build overwrites it with the scene's threshold.
        specular_threshold: any_f32(u)?,
        // Drawn last, from the bytes left (`camera_settings`), so that saved inputs decode as before.
        camera: dial::material::CameraResponse::default(),
        transparency: 0.0,
        textures: None,
    })
}

fn light(u: &mut Unstructured) -> Result<LightDesc> {
    let shape = match u.int_in_range(0u8..=3)? {
        0 => LightShape::Point { radius: size_f32(u)?, soft_falloff: u.arbitrary()? },
        1 => LightShape::Spot { radius: size_f32(u)?, spot_size: size_f32(u)?, blend: unit_f32(u)?, soft_falloff: u.arbitrary()? },
        2 => LightShape::Sun { angle: size_f32(u)? },
        _ => LightShape::Area { ellipse: u.arbitrary()?, size_u: size_f32(u)?, size_v: size_f32(u)? },
    };
    Ok(LightDesc {
        shape,
        power: vec3(u, size_f32)? * *u.choose(&[1.0, 10.0, 1000.0])?,
        position: vec3(u, any_f32)?,
        direction: direction(u)?,
        axis_u: direction(u)?,
        axis_v: direction(u)?,
    })
}

/// Camera-to-world matrices that see the geometry's usual range [-4, 4]³ (row-major like the
/// binding's dict): from (0, -3.5, 1) looking along +Y, and from (0, 0, 6) looking along −Z.
const CAMERAS: [[f32; 16]; 2] = [
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -3.5, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 6.0, 0.0, 0.0, 0.0, 1.0],
];

fn camera(u: &mut Unstructured) -> Result<CameraDesc> {
    let mut m = *u.choose(&CAMERAS)?;
    if wild(u)? {
        if u.arbitrary()? {
            // Entirely arbitrary (singular, NaN, huge).
            m.iter_mut().try_for_each(|x| any_f32(u).map(|v| *x = v))?;
        } else {
            // A few entries changed (scaled, sheared, non-affine bottom row, degenerate axes).
            for _ in 0..u.int_in_range(1..=4)? {
                m[u.int_in_range(0..=15)?] = any_f32_wild(u)?;
            }
        }
    }
    let d = CameraDesc::default();
    let pick = |u: &mut Unstructured, default: f32| -> Result<f32> {
        Ok(match u.int_in_range(0u8..=7)? {
            0 if wild(u)? => any_f32_wild(u)?,
            1 => default * u.int_in_range(1u8..=32)? as f32 / 8.0,
            _ => default,
        })
    };
    let aperture = if u.ratio(1u8, 4)? {
        Some(ApertureDesc {
            focus_distance: size_f32(u)?,
            fstop: size_f32(u)?,
            blades: *u.choose(&[0, 1, 2, 3, 5, 6, 64, u32::MAX])?,
            rotation: any_f32(u)?,
            ratio: size_f32(u)?,
        })
    } else {
        None
    };
    Ok(CameraDesc {
        projection: if u.ratio(1u8, 4)? { Projection::Orthographic } else { Projection::Perspective },
        camera_to_world: Mat4::from_cols_slice(&m).transpose(),
        lens: pick(u, d.lens)?,
        sensor_width: pick(u, d.sensor_width)?,
        sensor_height: pick(u, d.sensor_height)?,
        sensor_fit: *u.choose(&[SensorFit::Auto, SensorFit::Horizontal, SensorFit::Vertical])?,
        shift: Vec2::new(pick(u, 0.0)?, pick(u, 0.0)?),
        ortho_scale: pick(u, d.ortho_scale)?,
        clip_start: pick(u, d.clip_start)?,
        clip_end: pick(u, d.clip_end)?,
        pixel_aspect: Vec2::new(pick(u, 1.0)?, pick(u, 1.0)?),
        aperture,
        border: None,
    })
}

/// Decodes bytes into a scene and a pass. Total: running out of bytes gives zeros, never an error.
pub fn decode(data: &[u8]) -> Result<Case> {
    let mut u = Unstructured::new(data);
    let u = &mut u;
    let chaos = match u.int_in_range(0u8..=7)? {
        0..=2 => 31,
        3 | 4 => 7,
        5 => 4,
        6 => 2,
        _ => 0,
    };
    CHAOS.with(|c| c.set(chaos));
    let n_vertices = u.int_in_range(0..=MAX_VERTICES)?;
    let positions: Vec<[f32; 3]> = (0..n_vertices).map(|_| vec3(u, any_f32).map(|v| v.to_array())).collect::<Result<_>>()?;
    let n_triangles = u.int_in_range(0..=MAX_TRIANGLES)?;
    let triangles: Vec<[u32; 3]> =
        (0..n_triangles).map(|_| Ok([index(u, n_vertices)?, index(u, n_vertices)?, index(u, n_vertices)?])).collect::<Result<_>>()?;
    let n_materials = u.int_in_range(0..=MAX_MATERIALS)?;
    let materials: Vec<Material> = (0..n_materials).map(|i| material(u, i)).collect::<Result<_>>()?;
    // Usually one id per triangle; sometimes one too many or too few.
    let n_ids = match wild(u)? {
        true if u.arbitrary()? => n_triangles + 1,
        true => n_triangles.saturating_sub(1),
        false => n_triangles,
    };
    let material_ids = (0..n_ids).map(|_| index(u, n_materials)).collect::<Result<_>>()?;
    let normals = if u.ratio(1u8, 3)? {
        let n = if wild(u)? { n_triangles + 1 } else { n_triangles };
        Some((0..n).map(|_| Ok([direction(u)?.to_array(), direction(u)?.to_array(), direction(u)?.to_array()])).collect::<Result<_>>()?)
    } else {
        None
    };
    let n_lights = u.int_in_range(0..=MAX_LIGHTS)?;
    let lights = (0..n_lights).map(|_| light(u)).collect::<Result<_>>()?;
    let world = if u.ratio(1u8, 3)? { Some(vec3(u, size_f32)?) } else { None };
    let specular_threshold = match u.int_in_range(0u8..=7)? {
        0 if wild(u)? => any_f32_wild(u)?,
        1 => *u.choose(&[0.0, 0.999, 0.5, 0.9999999])?,
        _ => dial::material::SPECULAR_THRESHOLD,
    };
    let camera = camera(u)?;
    let mut scene = SceneDesc {
        positions,
        triangles,
        normals,
        material_ids,
        materials,
        lights,
        world,
        camera,
        specular_threshold,
        transparent_background: false,
        textures: Default::default(),
        environment: None,
        instanced_meshes: Vec::new(),
    };

    let defaults = DialSettings::default();
    let dial = DialSettings {
        vpl_paths: u.int_in_range(0..=8)?,
        photons_per_pixel: *u.choose(&[0.0, 0.05, 2.0, 16.0, 64.0])?,
        clamp_distance: if u.ratio(1u8, 4)? { any_f32(u)?.abs() } else { defaults.clamp_distance },
        bias_compensation: u.arbitrary()?,
        culling: u.arbitrary()?,
        culling_probes: *u.choose(&[defaults.culling_probes, 0, 1, 16])?,
        min_acceptance: if u.ratio(1u8, 8)? { unit_f32(u)? } else { defaults.min_acceptance },
        projection_maps: u.arbitrary()?,
        indirect_caustic_depth: u.int_in_range(0..=3)?,
        shadow_roulette: if u.ratio(1u8, 4)? { unit_f32(u)? } else { defaults.shadow_roulette },
        // Set from the seed in `run`, so that saved inputs decode as before.
        next_event_direct: defaults.next_event_direct,
        caustic_radius_alpha: defaults.caustic_radius_alpha,
        vpl_sets: defaults.vpl_sets,
    };
    let (width, height) = (u.int_in_range(1..=6)?, u.int_in_range(1..=6)?);
    let (seed, pass, max_bounces) = (u.arbitrary()?, u.int_in_range(0..=3)?, *u.choose(&[0, 1, 2, 4, 12])?);
    let technique_passes = u.arbitrary()?;
    camera_settings(u, &mut scene, width, height)?;
    Ok(Case { scene, width, height, seed, pass, max_bounces, dial, technique_passes })
}

/// What camera rays see (holdouts, camera visibility, a transparent background) and a render
/// border, from the bytes left after everything else: none left, none of them (the inputs saved
/// before these settings existed decode to the scenes they were saved for).
fn camera_settings(u: &mut Unstructured, scene: &mut SceneDesc, width: u32, height: u32) -> Result<()> {
    if u.is_empty() {
        return Ok(());
    }
    scene.transparent_background = u.arbitrary()?;
    for m in &mut scene.materials {
        let holdout = match u.int_in_range(0u8..=7)? {
            0 => 1.0,
            1 => 0.5,
            2 if wild(u)? => any_f32_wild(u)?,
            _ => 0.0,
        };
        m.camera = dial::material::CameraResponse { holdout, visible: !u.ratio(1u8, 4)? };
    }
    if u.ratio(1u8, 3)? {
        let (x, y) = (u.int_in_range(0..=4)?, u.int_in_range(0..=4)?);
        let (full_width, full_height) = if wild(u)? {
            (u.int_in_range(0..=width)?, u.int_in_range(0..=height)?) // too small for the window: refused
        } else {
            (x + width + u.int_in_range(0..=4)?, y + height + u.int_in_range(0..=4)?)
        };
        scene.camera.border = Some(dial::camera::Border { full_width, full_height, x, y });
    }
    // Cut-outs, drawn after everything older inputs decode.
    for m in &mut scene.materials {
        if u.is_empty() {
            break;
        }
        m.transparency = match u.int_in_range(0u8..=5)? {
            0 => 1.0,
            1 => 0.5,
            2 if wild(u)? => any_f32_wild(u)?,
            _ => 0.0,
        };
    }
    instances(u, scene)
}

/// The scene's own triangles placed again as an instanced mesh by a few transforms (turns,
/// scales, mirrors, singular ones and wild entries), from bytes older inputs do not reach.
fn instances(u: &mut Unstructured, scene: &mut SceneDesc) -> Result<()> {
    if u.is_empty() || !u.ratio(1u8, 3)? {
        return Ok(());
    }
    let count = u.int_in_range(1..=3)?;
    let mut transforms = Vec::with_capacity(count);
    for _ in 0..count {
        let mut rows = [[0.0f32; 4]; 3];
        for (r, row) in rows.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = if u.ratio(1u8, 2)? {
                    any_f32(u)?
                } else if r == c {
                    1.0
                } else {
                    0.0
                };
            }
        }
        transforms.push(rows);
    }
    scene.instanced_meshes.push(dial::scene::InstancedMeshDesc {
        positions: scene.positions.clone(),
        triangles: scene.triangles.clone(),
        normals: scene.normals.clone(),
        material_ids: scene.material_ids.clone(),
        attributes: Default::default(),
        transforms,
    });
    Ok(())
}

/// One worker thread for every pass: deterministic, and no thread-pool start per input.
fn pool() -> &'static rayon::ThreadPool {
    static POOL: OnceLock<rayon::ThreadPool> = OnceLock::new();
    POOL.get_or_init(|| rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a one-thread pool"))
}

/// What one input did (for the stable driver's summary).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    pub built: bool,
    /// Passes rendered (0, 1 or 2: settings the validation refuses are skipped).
    pub passes: u32,
    /// Pixels of those passes with a non-zero estimate.
    pub lit_pixels: u32,
    /// obvhs' debug-only validation of the BVH failed (see `is_obvhs_self_check`): not rendered.
    pub obvhs_self_check_failed: bool,
}

/// The target body: decode, build, render one pass with each integrator, check the pixels.
/// Panics on a bug.
pub fn run(data: &[u8]) -> Outcome {
    let Ok(case) = decode(data) else { return Outcome::default() };
    check(case)
}

thread_local! {
    /// Set while `Scene::build` runs, so that the panic hook knows a BVH is being built.
    static IN_BUILD: Cell<bool> = const { Cell::new(false) };
    /// Set by the panic hook when it let an obvhs self-check failure through.
    static SELF_CHECK_FAILED: Cell<bool> = const { Cell::new(false) };
}

/// Whether a panic comes from obvhs' own validation of a BVH it has just built
/// (`Bvh2::validate`, `CwBvh::validate`), which obvhs runs only with debug assertions.
///
/// Those checks have limits its release traversal does not need (rust/fuzz/README.md): a depth
/// below 32, which boxes of zero area break (obvhs chains them, one per level: 33 degenerate
/// triangles at one point or along an axis-aligned line), and child boxes within an absolute
/// 1e-5 of their parent's, which rounding breaks once coordinates reach about 1e2..1e4. Release
/// builds skip the checks, so these are not Dial bugs; they are counted, not reported.
fn is_obvhs_self_check(location: Option<&std::panic::Location<'_>>) -> bool {
    let Some(l) = location else { return false };
    let file = l.file().replace('\\', "/");
    IN_BUILD.with(|b| b.get())
        && (file.contains("/obvhs-") || file.contains("vendor/obvhs/"))
        && (file.ends_with("cwbvh/mod.rs") || file.ends_with("bvh2/mod.rs"))
}

/// Installs (once) a panic hook in front of the current one (libFuzzer's, which aborts):
/// an obvhs self-check failure during `Scene::build` is let through silently to the
/// `catch_unwind` in [`check`]; every other panic goes to the previous hook.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if is_obvhs_self_check(info.location()) {
                SELF_CHECK_FAILED.with(|f| f.set(true));
                return;
            }
            previous(info);
        }));
    });
}

pub fn check(case: Case) -> Outcome {
    let mut outcome = Outcome::default();
    install_panic_hook();
    IN_BUILD.with(|b| b.set(true));
    SELF_CHECK_FAILED.with(|f| f.set(false));
    let built = std::panic::catch_unwind(|| Scene::build(case.scene.clone()));
    IN_BUILD.with(|b| b.set(false));
    let built = match built {
        Ok(b) => b,
        Err(_) if SELF_CHECK_FAILED.with(|f| f.get()) => {
            outcome.obvhs_self_check_failed = true;
            return outcome;
        }
        Err(payload) => std::panic::resume_unwind(payload),
    };
    let scene = match built {
        Ok(s) => Arc::new(s),
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return outcome;
        }
    };
    outcome.built = true;
    // What the binding reads back.
    let _ = (scene.triangle_count(), scene.emitters.len(), scene.materials.iter().map(|m| m.name.len()).sum::<usize>());
    // Auto's pilot on this scene: a share in [0, 1] whatever the scene (it renders `path`).
    let chosen = pool().install(|| choice::choose(&scene, case.width, case.height, case.max_bounces, case.seed));
    assert!(chosen.indirect_share.is_none_or(|s| (0.0..=1.0).contains(&s)), "auto: {chosen:?}");
    // Both ways of making dial's direct light: the seed's second bit picks one.
    // From the seed too: a shrinking caustic radius on half the inputs (pass ≤ 3, so the
    // schedule's smallest scale is 4^-0.45 at α = 0.1).
    // And interleaved VPL sets on half: three sets over at most 36 pixels leave some empty.
    let alpha = if case.seed & 4 == 0 { case.dial.caustic_radius_alpha } else { 0.1 };
    let vpl_sets = if case.seed & 8 == 0 { case.dial.vpl_sets } else { 3 };
    let dial = DialSettings { next_event_direct: case.seed & 2 == 0, caustic_radius_alpha: alpha, vpl_sets, ..case.dial };
    for kind in [IntegratorKind::Path, IntegratorKind::Dial] {
        let settings = RenderSettings {
            max_passes: 1,
            threads: 1,
            max_bounces: case.max_bounces,
            dial,
            technique_passes: case.technique_passes,
            seed: case.seed,
            ..RenderSettings::new(case.width, case.height, kind)
        };
        // The checks a render goes through (settings, camera at this resolution, memory):
        // what Session::new refuses is not rendered.
        if Session::new(scene.clone(), settings.clone()).is_err() {
            continue;
        }
        // Both kinds of random streams: the seed's parity picks one.
        let sampling = if case.seed % 2 == 0 { Sampling::Stratified } else { Sampling::Independent };
        let ctx = PassContext {
            width: case.width,
            height: case.height,
            seed: case.seed,
            pass: case.pass,
            max_bounces: case.max_bounces,
            sampling,
        };
        let pixels = (case.width * case.height) as usize;
        let parts = if case.technique_passes { Technique::ALL.len() } else { 0 };
        let mut out = PassImage::new(pixels, parts).with_alpha(scene.has_alpha);
        pool().install(|| render_pass(kind, &scene, &ctx, &dial, &mut out));
        outcome.passes += 1;
        if let Some(alpha) = &out.alpha {
            // A pass's alpha may leave [0, 1] (the film clamps the average) but never be NaN.
            assert!(alpha.iter().all(|a| a.is_finite()), "{kind:?}: a non-finite alpha");
        }
        assert_eq!(out.combined.len(), pixels);
        for (i, v) in out.combined.iter().enumerate() {
            assert!(v.is_finite() && v.min_element() >= 0.0, "{kind:?}: pixel {i} = {v} (not finite or negative)");
            outcome.lit_pixels += (v.max_element() > 0.0) as u32;
        }
        if let Some(parts) = &out.parts {
            for (t, part) in Technique::ALL.iter().zip(parts) {
                for (i, v) in part.iter().enumerate() {
                    assert!(v.is_finite() && v.min_element() >= 0.0, "{kind:?}: technique {} pixel {i} = {v}", t.name());
                }
            }
        }
    }
    outcome
}
