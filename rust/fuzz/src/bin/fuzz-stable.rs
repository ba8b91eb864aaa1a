//! The fuzz target on stable Rust, without libFuzzer: runs `dial_fuzz::run` on every file of
//! the given corpus directories, then on seeded random byte strings and random mutations of
//! the corpus files, until a time or run budget is spent. No coverage feedback, so it is a
//! randomized test, not a fuzzer; it runs the same target code as `cargo fuzz run scene_build`.
//!
//!   fuzz-stable [--seconds S] [--runs N] [--seed K] [--timeout S] [--artifacts DIR] [CORPUS_DIR|FILE]...
//!
//! A panic (a bug) or an input running longer than --timeout seconds (a hang) writes the input
//! to DIR/crash-<hash> or DIR/timeout-<hash> and exits 1. Replay a saved input by passing the
//! file. Exit 0: every input ran clean.
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// splitmix64: a tiny deterministic generator for the inputs.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

fn random_input(rng: &mut Rng) -> Vec<u8> {
    // Lengths spread over the whole range the decoder uses (a full scene takes a few KB).
    let len = match rng.below(4) {
        0 => rng.below(64),
        1 => rng.below(512),
        _ => rng.below(4096),
    };
    (0..len).map(|_| rng.next() as u8).collect()
}

fn mutate(rng: &mut Rng, base: &[u8], corpus: &[Vec<u8>]) -> Vec<u8> {
    let mut v = base.to_vec();
    for _ in 0..1 + rng.below(8) {
        match rng.below(6) {
            0 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] ^= 1 << rng.below(8);
            }
            1 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] = rng.next() as u8;
            }
            2 => {
                let i = rng.below(v.len() + 1);
                v.insert(i, rng.next() as u8);
            }
            3 if !v.is_empty() => {
                let i = rng.below(v.len());
                v.remove(i);
            }
            4 if !corpus.is_empty() => {
                // Splice: the head of this input and the tail of another.
                let other = &corpus[rng.below(corpus.len())];
                let cut = rng.below(v.len() + 1);
                let from = rng.below(other.len() + 1);
                v.truncate(cut);
                v.extend_from_slice(&other[from..]);
            }
            _ => v.truncate(rng.below(v.len() + 1)),
        }
    }
    v
}

/// Inputs kept for mutation.
const MAX_POOL: usize = 4096;

fn hash(data: &[u8]) -> u64 {
    // FNV-1a, only to name artifact files.
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

fn save(dir: &Path, kind: &str, data: &[u8]) -> PathBuf {
    let _ = std::fs::create_dir_all(dir);
    let path = dir.join(format!("{kind}-{:016x}", hash(data)));
    std::fs::write(&path, data).expect("cannot write the artifact");
    path
}

fn read_inputs(path: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
    if path.is_dir() {
        let mut entries: Vec<PathBuf> =
            std::fs::read_dir(path).expect("cannot read the corpus directory").filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for e in entries.into_iter().filter(|e| e.is_file()) {
            out.push((e.clone(), std::fs::read(&e).expect("cannot read a corpus file")));
        }
    } else if path.is_file() {
        out.push((path.to_path_buf(), std::fs::read(path).expect("cannot read the input")));
    } else {
        eprintln!("fuzz-stable: {} does not exist, skipped", path.display());
    }
}

fn main() {
    let mut seconds = 60.0f64;
    let mut runs = u64::MAX;
    let mut seed = 0u64;
    let mut timeout = 20.0f64;
    let mut artifacts = PathBuf::from("artifacts/scene_build");
    let mut paths = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().unwrap_or_else(|| panic!("{name} needs a value"));
        match a.as_str() {
            "--seconds" => seconds = value("--seconds").parse().expect("--seconds: a number"),
            "--runs" => runs = value("--runs").parse().expect("--runs: an integer"),
            "--seed" => seed = value("--seed").parse().expect("--seed: an integer"),
            "--timeout" => timeout = value("--timeout").parse().expect("--timeout: a number"),
            "--artifacts" => artifacts = PathBuf::from(value("--artifacts")),
            "-h" | "--help" => {
                println!("fuzz-stable [--seconds S] [--runs N] [--seed K] [--timeout S] [--artifacts DIR] [CORPUS_DIR|FILE]...");
                return;
            }
            _ => paths.push(PathBuf::from(a)),
        }
    }
    let mut fixed = Vec::new();
    for p in &paths {
        read_inputs(p, &mut fixed);
    }
    // The inputs mutated: the corpus files, and the random inputs that rendered some light
    // (a crude stand-in for coverage feedback: most random bytes are refused by validation).
    let mut corpus: Vec<Vec<u8>> = fixed.iter().map(|(_, d)| d.clone()).collect();

    // Watchdog: the input in flight and when it started (ms since `epoch`, 0 = idle).
    let epoch = Instant::now();
    let started = Arc::new(AtomicU64::new(0));
    let current = Arc::new(Mutex::new(Vec::<u8>::new()));
    {
        let (started, current, artifacts) = (started.clone(), current.clone(), artifacts.clone());
        std::thread::spawn(move || loop {
            std::thread::sleep(Duration::from_millis(100));
            let s = started.load(Ordering::SeqCst);
            if s > 0 && (epoch.elapsed().as_millis() as u64).saturating_sub(s) as f64 > timeout * 1000.0 {
                let data = current.lock().unwrap_or_else(|e| e.into_inner()).clone();
                let path = save(&artifacts, "timeout", &data);
                eprintln!("fuzz-stable: an input ran longer than {timeout} s (a hang?); saved to {}", path.display());
                std::process::exit(1);
            }
        });
    }

    let mut rng = Rng(seed);
    let start = Instant::now();
    let (mut n, mut built, mut rendered, mut lit, mut self_check, mut slowest) = (0u64, 0u64, 0u64, 0u64, 0u64, 0.0f64);
    let mut fixed_iter = fixed.iter();
    loop {
        let (origin, data) = match fixed_iter.next() {
            Some((p, d)) => (p.display().to_string(), d.clone()),
            None => {
                if n >= runs || start.elapsed().as_secs_f64() >= seconds {
                    break;
                }
                if !corpus.is_empty() && rng.below(4) != 0 {
                    let base = &corpus[rng.below(corpus.len())];
                    ("mutated corpus input".to_string(), mutate(&mut rng, base, &corpus))
                } else {
                    ("random input".to_string(), random_input(&mut rng))
                }
            }
        };
        *current.lock().unwrap() = data.clone();
        let t0 = Instant::now();
        started.store((epoch.elapsed().as_millis() as u64).max(1), Ordering::SeqCst);
        let result = std::panic::catch_unwind(|| dial_fuzz::run(&data));
        started.store(0, Ordering::SeqCst);
        slowest = slowest.max(t0.elapsed().as_secs_f64());
        n += 1;
        match result {
            Ok(o) => {
                if o.lit_pixels > 0 {
                    if corpus.len() < MAX_POOL {
                        corpus.push(data);
                    } else {
                        let i = rng.below(corpus.len());
                        corpus[i] = data;
                    }
                }
                built += o.built as u64;
                self_check += o.obvhs_self_check_failed as u64;
                rendered += (o.passes > 0) as u64;
                lit += (o.lit_pixels > 0) as u64;
            }
            Err(_) => {
                let path = save(&artifacts, "crash", &data);
                eprintln!("fuzz-stable: {origin} panicked (message above); saved to {}", path.display());
                eprintln!("fuzz-stable: decoded input: {:#?}", dial_fuzz::decode(&data));
                std::process::exit(1);
            }
        }
    }
    println!(
        "fuzz-stable: {n} inputs in {:.1} s ({} from files), {built} scenes built, {rendered} rendered, {lit} with light, {self_check} skipped for obvhs' debug self-check; slowest input {:.3} s; no bug found",
        start.elapsed().as_secs_f64(),
        fixed.len(),
        slowest
    );
}
