//! The render session: a thread running passes until a halt condition (pass count, time
//! limit or a stop request), accumulating them in the film. The caller polls the image and
//! stats while it runs. A panic inside a pass ends the session with an error instead of
//! unwinding into the host.
use crate::error::{DialError, Result};
use crate::film::Film;
use crate::film::PassImage;
use crate::integrator::choice::{self, Choice};
use crate::integrator::ppgi::{DialSettings, Technique};
use crate::integrator::{render_pass, IntegratorKind, PassContext, PassStats};
use crate::math::rng::Sampling;
use crate::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Most worker threads (Blender's own limit) and scattering events per path accepted.
pub const MAX_THREADS: usize = 1024;
pub const MAX_BOUNCES: u32 = 1024;

#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub integrator: IntegratorKind,
    pub seed: u64,
    /// 0: no limit.
    pub max_passes: u32,
    /// Seconds; 0: no limit.
    pub time_limit: f64,
    /// Worker threads; 0: all cores.
    pub threads: usize,
    pub max_bounces: u32,
    /// The `dial` integrator's settings.
    pub dial: DialSettings,
    /// Stop once the film's noise estimate (relMSE, see `Film::noise_estimate`) is below
    /// this; 0: no noise target.
    pub noise_target: f64,
    /// Keep a render pass per technique (direct, VPL, specular gathering, caustic).
    pub technique_passes: bool,
    /// Draw the passes' samples from Owen-scrambled Sobol sequences (quasi-Monte Carlo:
    /// successive passes fill the pixel, lens, light and BSDF samples evenly, `math::rng`);
    /// false: independent pseudo-random passes, as before.
    pub stratified: bool,
    /// Test hook: a worker thread panics at the start of this pass (tests of fault handling).
    #[cfg(feature = "testing")]
    pub panic_at_pass: Option<u32>,
}

impl RenderSettings {
    /// Defaults for a `width` × `height` render with `integrator`.
    pub fn new(width: u32, height: u32, integrator: IntegratorKind) -> RenderSettings {
        RenderSettings {
            width,
            height,
            integrator,
            seed: 0,
            max_passes: 64,
            time_limit: 0.0,
            threads: 0,
            max_bounces: 12,
            dial: DialSettings::default(),
            noise_target: 0.0,
            technique_passes: false,
            stratified: true,
            #[cfg(feature = "testing")]
            panic_at_pass: None,
        }
    }

    /// How the passes' random streams are drawn.
    pub fn sampling(&self) -> Sampling {
        if self.stratified {
            Sampling::Stratified
        } else {
            Sampling::Independent
        }
    }

    /// The film's parts: the paper's techniques when technique passes were asked for.
    fn technique_parts(&self) -> usize {
        if self.technique_passes {
            Technique::ALL.len()
        } else {
            0
        }
    }

    /// Bytes a render of this size holds at its peak besides the scene, an upper bound for
    /// any scene ([`RenderSettings::memory_estimate_for`] with caustics).
    pub fn memory_estimate(&self) -> u64 {
        self.memory_estimate_for(true)
    }

    /// Bytes a render of this size holds at its peak besides the scene, an upper bound: the
    /// film (two half sums, and four technique sums with technique passes), one pass's output,
    /// the RGBA image handed to the caller and its copy, and for `dial` one pass's per-pixel
    /// work. That is the eye vertices (held once: `eye_paths::trace` writes them in place)
    /// and, beside them, either the eye paths' direct light and alpha or one technique's
    /// light per vertex (`pass.rs` adds each to the pass image and drops it), or, in a scene
    /// with `caustics` (specular layers), the caustic histogram's bins while they are built
    /// and gathered: one per eye vertex and one per compensation walk (at most one per eye
    /// vertex, `compensation::WalkBin`), with the walk bins themselves.
    /// `tests/test_robustness.py` checks it against the measured peak at 1024² and 4096²
    /// without caustics, and at 2048² with caustics and a walk bin for nearly every eye vertex.
    pub fn memory_estimate_for(&self, caustics: bool) -> u64 {
        let pixels = self.width as u64 * self.height as u64;
        let v3 = std::mem::size_of::<glam::Vec3>() as u64;
        let f32_size = std::mem::size_of::<f32>() as u64;
        let techniques = if self.technique_passes { 4 } else { 0 };
        // The alpha sums of film and output are counted whether the background is
        // transparent or not (4 bytes each): the estimate stays an upper bound.
        let alpha = 2 * f32_size;
        let film = v3 * (2 + techniques) + alpha;
        let output = v3 * (1 + techniques);
        let image = 2 * 4 * f32_size;
        let pass = match self.integrator {
            IntegratorKind::Path => 0,
            IntegratorKind::Dial | IntegratorKind::Auto => {
                let vertex = std::mem::size_of::<crate::integrator::ppgi::eye_paths::EyeVertex>() as u64;
                let bin = crate::integrator::ppgi::caustic_histogram::BYTES_PER_BIN;
                if caustics {
                    vertex + bin + (vertex + bin)
                } else {
                    vertex + v3 + f32_size
                }
            }
        };
        pixels * (film + output + image + pass)
    }

    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(DialError::InvalidSettings(m));
        if self.width == 0 || self.height == 0 || self.width > 65536 || self.height > 65536 {
            return bad(format!("resolution {}x{} must be between 1 and 65536 on each side", self.width, self.height));
        }
        if (self.width as u64) * (self.height as u64) > 1 << 28 {
            let gib = self.memory_estimate() as f64 / (1u64 << 30) as f64;
            return bad(format!(
                "resolution {}x{} is too large: its buffers alone would need about {gib:.0} GiB; Dial renders at most 2^28 pixels (268 million)",
                self.width, self.height
            ));
        }
        if !self.time_limit.is_finite() || self.time_limit < 0.0 {
            return bad(format!("time limit {} must be ≥ 0", self.time_limit));
        }
        if !self.noise_target.is_finite() || self.noise_target < 0.0 {
            return bad(format!("noise target {} must be ≥ 0", self.noise_target));
        }
        if self.max_passes == 0 && self.time_limit == 0.0 && self.noise_target == 0.0 {
            return bad("a render needs a pass count, a time limit or a noise target".into());
        }
        if self.max_bounces > MAX_BOUNCES {
            return bad(format!("max bounces {} is absurd (at most {MAX_BOUNCES})", self.max_bounces));
        }
        if self.threads > MAX_THREADS {
            return bad(format!("{} threads is absurd (at most {MAX_THREADS})", self.threads));
        }
        self.dial.validate()
    }
}

#[derive(Clone, Debug, Default)]
pub struct SessionStats {
    pub passes: u32,
    pub seconds_per_pass: f64,
    pub rays_per_second: f64,
    pub elapsed: f64,
    pub running: bool,
    pub error: Option<String>,
    pub rejected_samples: u64,
    /// The film's noise estimate (relMSE) after the last pass, once there are two.
    pub noise: Option<f64>,
    /// Totals over the passes so far (for `dial`: which techniques ran, their time, VPLs kept).
    pub totals: PassStats,
    /// What `auto` chose for the scene (None for another integrator, or before the first pass).
    pub choice: Option<Choice>,
}

struct Shared {
    film: Mutex<Film>,
    stats: Mutex<SessionStats>,
    stop: AtomicBool,
}

pub struct Session {
    shared: Arc<Shared>,
    settings: RenderSettings,
    scene: Option<Arc<Scene>>,
    thread: Option<JoinHandle<()>>,
}

impl Session {
    pub fn new(scene: Arc<Scene>, settings: RenderSettings) -> Result<Session> {
        settings.validate()?;
        scene.camera.check_resolution(settings.width, settings.height)?;
        check_memory(&settings, !scene.specular_prims.is_empty(), 0, available_memory()?)?;
        let shared = Arc::new(Shared {
            film: Mutex::new(Film::new(settings.width, settings.height).with_parts(settings.technique_parts()).with_alpha(scene.has_alpha)),
            stats: Mutex::new(SessionStats::default()),
            stop: AtomicBool::new(false),
        });
        Ok(Session { shared, settings, scene: Some(scene), thread: None })
    }

    /// Starts the render thread; a second call does nothing.
    pub fn start(&mut self) -> Result<()> {
        let Some(scene) = self.scene.take() else { return Ok(()) };
        let shared = self.shared.clone();
        let settings = self.settings.clone();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads)
            .thread_name(|i| format!("dial-worker-{i}"))
            .build()
            .map_err(|e| DialError::Internal(format!("cannot start worker threads: {e}")))?;
        shared.stats.lock().unwrap().running = true;
        let handle = std::thread::Builder::new()
            .name("dial-session".into())
            .spawn(move || {
                let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| pool.install(|| run(&scene, &settings, &shared))));
                let mut stats = shared.stats.lock().unwrap_or_else(|e| e.into_inner());
                stats.running = false;
                if let Err(payload) = outcome {
                    stats.error = Some(panic_message(&payload));
                }
            })
            .map_err(|e| DialError::Internal(format!("cannot start the render thread: {e}")))?;
        self.thread = Some(handle);
        Ok(())
    }

    pub fn stop(&self) {
        self.shared.stop.store(true, Ordering::SeqCst);
    }

    /// Waits for the thread to finish, up to `timeout`; true when it has finished.
    pub fn wait(&mut self, timeout: Option<Duration>) -> Result<bool> {
        let deadline = timeout.map(|t| Instant::now() + t);
        while self.thread.as_ref().is_some_and(|t| !t.is_finished()) {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(false);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        match self.stats().error {
            Some(e) => Err(DialError::Internal(e)),
            None => Ok(true),
        }
    }

    pub fn stats(&self) -> SessionStats {
        self.shared.stats.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    pub fn image_rgba(&self) -> Vec<f32> {
        self.shared.film.lock().unwrap_or_else(|e| e.into_inner()).rgba()
    }

    pub fn technique_rgba(&self, technique: Technique) -> Option<Vec<f32>> {
        self.shared.film.lock().unwrap_or_else(|e| e.into_inner()).part_rgba(technique.part())
    }

    pub fn with_film<R>(&self, f: impl FnOnce(&Film) -> R) -> R {
        f(&self.shared.film.lock().unwrap_or_else(|e| e.into_inner()))
    }

    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }
}

/// Refuses a render whose `memory_estimate_for(caustics)` plus `host_bytes` (what the caller
/// allocates for the same render: Blender's render result and its copies) exceeds the memory
/// available (`None`: unknown, nothing is checked): an allocation that fails would abort the
/// host process.
pub fn check_memory(settings: &RenderSettings, caustics: bool, host_bytes: u64, available: Option<u64>) -> Result<()> {
    let needed = settings.memory_estimate_for(caustics).saturating_add(host_bytes);
    match available {
        Some(available) if needed > available => {
            let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
            let what = if host_bytes > 0 { "film, one pass's buffers and the render result" } else { "film and one pass's buffers" };
            Err(DialError::InvalidSettings(format!(
                "a {}x{} render needs about {:.1} GiB ({what}) but only {:.1} GiB of memory is available; lower the resolution",
                settings.width,
                settings.height,
                gib(needed),
                gib(available)
            )))
        }
        _ => Ok(()),
    }
}

/// Memory a render may use: what the system can give this process now (Linux: MemAvailable),
/// capped by the environment variable DIAL_MEMORY_LIMIT_MB (for render farms that share a
/// machine between jobs); None where neither is known. A limit that is not a whole number of
/// MiB is an error, not ignored.
pub fn available_memory() -> Result<Option<u64>> {
    let limit = match std::env::var("DIAL_MEMORY_LIMIT_MB") {
        Ok(v) => Some(
            v.trim()
                .parse::<u64>()
                .map_err(|_| DialError::InvalidSettings(format!("DIAL_MEMORY_LIMIT_MB='{v}' is not a whole number of MiB")))?
                << 20,
        ),
        Err(_) => None,
    };
    let system = || -> Option<u64> {
        let info = std::fs::read_to_string("/proc/meminfo").ok()?;
        let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib * 1024)
    };
    Ok(match (system(), limit) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    })
}

impl Drop for Session {
    fn drop(&mut self) {
        self.stop();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(scene: &Scene, settings: &RenderSettings, shared: &Shared) {
    let start = Instant::now();
    let mut output =
        PassImage::new(settings.width as usize * settings.height as usize, settings.technique_parts()).with_alpha(scene.has_alpha);
    let mut totals = PassStats::default();
    let integrator = match settings.integrator {
        IntegratorKind::Auto => {
            let chosen = if settings.technique_passes {
                Choice::for_technique_passes()
            } else {
                choice::choose(scene, settings.width, settings.height, settings.max_bounces, settings.seed)
            };
            let integrator = chosen.integrator;
            shared.stats.lock().unwrap_or_else(|e| e.into_inner()).choice = Some(chosen);
            integrator
        }
        other => other,
    };
    let mut pass = 0u32;
    loop {
        if shared.stop.load(Ordering::SeqCst) || (settings.max_passes > 0 && pass >= settings.max_passes) {
            break;
        }
        if settings.time_limit > 0.0 && start.elapsed().as_secs_f64() >= settings.time_limit {
            break;
        }
        let ctx = PassContext {
            width: settings.width,
            height: settings.height,
            seed: settings.seed,
            pass: pass as u64,
            max_bounces: settings.max_bounces,
            sampling: settings.sampling(),
        };
        #[cfg(feature = "testing")]
        if settings.panic_at_pass == Some(pass) {
            crate::testing::inject_worker_panic(pass);
        }
        let stats = render_pass(integrator, scene, &ctx, &settings.dial, &mut output);
        totals.accumulate(&stats);
        let (rejected, noise) = {
            let mut film = shared.film.lock().unwrap_or_else(|e| e.into_inner());
            film.add_pass_image(&output);
            (film.rejected_samples, film.noise_estimate())
        };
        pass += 1;
        let elapsed = start.elapsed().as_secs_f64();
        let mut stats = shared.stats.lock().unwrap_or_else(|e| e.into_inner());
        stats.passes = pass;
        stats.elapsed = elapsed;
        stats.seconds_per_pass = elapsed / pass as f64;
        stats.rays_per_second = totals.rays.total() as f64 / elapsed.max(1e-9);
        stats.rejected_samples = rejected;
        stats.totals = totals;
        stats.noise = noise;
        drop(stats);
        // A few passes first: with two or three, the halves' difference is itself too noisy.
        if settings.noise_target > 0.0 && pass >= MIN_PASSES_FOR_NOISE && noise.is_some_and(|n| n <= settings.noise_target) {
            break;
        }
    }
}

/// Passes before a noise target may end a render.
const MIN_PASSES_FOR_NOISE: u32 = 8;

fn panic_message(payload: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "the render thread panicked".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_render_larger_than_the_memory_available_is_refused_with_its_size() {
        let settings = RenderSettings::new(4096, 4096, IntegratorKind::Dial);
        let needed = settings.memory_estimate();
        // The film alone is 4096² × 2 × 12 bytes; one pass's eye vertices come on top.
        assert!(needed > 4096 * 4096 * 24 * 4, "{needed}");
        let message = check_memory(&settings, true, 0, Some(needed - 1)).unwrap_err().to_string();
        assert!(message.contains("4096x4096") && message.contains("GiB") && message.contains("lower the resolution"), "{message}");
        assert!(check_memory(&settings, true, 0, Some(needed)).is_ok());
        assert!(check_memory(&settings, true, 0, None).is_ok(), "unknown memory: nothing is refused");
    }

    #[test]
    fn the_estimate_grows_with_the_pixels_and_the_buffers_kept() {
        let small = RenderSettings::new(100, 100, IntegratorKind::Dial).memory_estimate();
        let large = RenderSettings::new(200, 100, IntegratorKind::Dial).memory_estimate();
        assert_eq!(large, 2 * small);
        let path = RenderSettings::new(100, 100, IntegratorKind::Path).memory_estimate();
        let techniques = RenderSettings { technique_passes: true, ..RenderSettings::new(100, 100, IntegratorKind::Dial) }.memory_estimate();
        assert!(path < small && small < techniques);
    }

    #[test]
    fn this_machine_reports_its_available_memory() {
        // CI and development run on Linux, where /proc/meminfo exists.
        if cfg!(target_os = "linux") {
            let available = available_memory().unwrap().expect("MemAvailable in /proc/meminfo");
            assert!(available > 64 << 20, "{available} bytes");
        }
    }
}
