//! The caustic histogram's bin search and projection maps, measured (bench/caustic_bench.sh
//! runs the #[ignore] benchmarks, bench/RESULTS.md records them), and the tests that keep the
//! comparison honest: the core's hash grid and the kd-tree find the same closest bin, and the
//! kd-tree agrees with brute force.
//!
//! Benchmark data: the caustic sample scene rebuilt in Rust (`dial::testing::caustic_scene(4)`,
//! a 5120-triangle smooth glass sphere on a diffuse plane, a small emissive quad), its eye
//! vertices at 256² from `eye_paths::trace`, the 16 primary VPLs of `vpl::generate`, the
//! default settings' 1.5 photons per pixel, 98 304 per pass.
use dial::integrator::ppgi::caustic_bins::Bins;
use dial::integrator::ppgi::caustic_histogram::{gather, CausticSettings, PhotonCounts, PhotonTracer};
use dial::integrator::ppgi::eye_paths::{self, EyeVertex};
use dial::integrator::ppgi::projection_map::{self, Coverage, SpecularClusters};
use dial::integrator::ppgi::vpl::{self, PrimaryVpl};
use dial::integrator::PassContext;
use dial::math::rng::Purpose;
use dial::math::sampling::concentric_disk;
use dial::math::{Frame, Sampler};
use dial::testing::caustic_scene;
use dial::{DialSettings, Scene};
use dial_bench::kd_tree::{self, KdTree};
use glam::{Vec3, Vec4, Vec4Swizzles};
use std::f32::consts::PI;
use std::time::Instant;

/// Brute force: the containing bin nearest `q` by distance to its centre, ties to the lower
/// index; bins of radius ≤ 0 or non-finite catch nothing.
fn brute_closest(input: &[Vec4], q: Vec3) -> Option<u32> {
    let mut best: Option<(f32, u32)> = None;
    for (i, b) in input.iter().enumerate() {
        let d2 = (q - b.xyz()).length_squared();
        let nearer = match best {
            None => true,
            Some((e, _)) => d2 < e,
        };
        if b.is_finite() && b.w > 0.0 && d2 < b.w * b.w && nearer {
            best = Some((d2, i as u32));
        }
    }
    best.map(|(_, i)| i)
}

/// Brute force: every bin containing `q`, ascending.
fn brute_containing(input: &[Vec4], q: Vec3) -> Vec<u32> {
    (0..input.len() as u32)
        .filter(|&i| {
            let b = input[i as usize];
            b.is_finite() && b.w > 0.0 && (q - b.xyz()).length_squared() < b.w * b.w
        })
        .collect()
}

/// Bins at random in a 4 m cube, radii from 0.01 to 0.31 m, most of them small.
fn random_bins(s: &mut Sampler, n: usize) -> Vec<Vec4> {
    (0..n).map(|_| (s.next_2d().extend(s.next_f32()) * 4.0).extend(0.01 + 0.3 * s.next_f32().powi(4))).collect()
}

#[test]
fn caustic_single_closest_bin() {
    let mut scratch = Vec::new();
    // The core's hash grid (closest from `Bins::containing`) and the kd-tree, on the same bins.
    let both = |input: &[Vec4], q: Vec3, scratch: &mut Vec<u32>| {
        let grid = kd_tree::closest(&Bins::build(input), input, q, scratch);
        let tree = KdTree::build(input).closest(q);
        assert_eq!(grid, tree, "hash grid and kd-tree at {q}");
        grid
    };
    // Two overlapping bins: the overlap goes to the closer centre only.
    let two = [Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::new(1.2, 0.0, 0.0, 1.0)];
    assert_eq!(both(&two, Vec3::new(0.5, 0.0, 0.0), &mut scratch), Some(0));
    assert_eq!(both(&two, Vec3::new(0.7, 0.1, 0.0), &mut scratch), Some(1));
    assert_eq!(both(&two, Vec3::new(-0.9, 0.0, 0.0), &mut scratch), Some(0));
    assert_eq!(both(&two, Vec3::new(2.1, 0.0, 0.0), &mut scratch), Some(1));
    assert_eq!(both(&two, Vec3::new(3.0, 0.0, 0.0), &mut scratch), None);
    // Equidistant from both centres: the lower index.
    assert_eq!(both(&two, Vec3::new(0.6, 0.3, 0.0), &mut scratch), Some(0));
    // Nearer a small bin's centre but outside it: the big bin that contains it.
    let nested = [Vec4::new(0.0, 0.0, 0.0, 5.0), Vec4::new(1.0, 0.0, 0.0, 0.1)];
    assert_eq!(both(&nested, Vec3::new(1.15, 0.0, 0.0), &mut scratch), Some(0));
    assert_eq!(both(&nested, Vec3::new(1.05, 0.0, 0.0), &mut scratch), Some(1));
    // Unusable bins catch nothing.
    let unusable = [Vec4::new(0.0, 0.0, 0.0, 0.0), Vec4::new(0.0, 0.0, 0.0, f32::NAN)];
    assert_eq!(both(&unusable, Vec3::ZERO, &mut scratch), None);

    // Both structures agree with brute force on random bins of very different radii.
    let mut s = Sampler::new(1, 2, Purpose::Photon, 3);
    let input = random_bins(&mut s, 3000);
    let grid = Bins::build(&input);
    let tree = KdTree::build(&input);
    let mut found = 0;
    for _ in 0..20_000 {
        let q = s.next_2d().extend(s.next_f32()) * 4.0;
        let brute = brute_closest(&input, q);
        assert_eq!(kd_tree::closest(&grid, &input, q, &mut scratch), brute, "hash grid at {q}");
        assert_eq!(tree.closest(q), brute, "kd-tree at {q}");
        found += brute.is_some() as u32;
    }
    assert!(found > 1000, "the queries hit bins: {found}");
}

#[test]
fn kd_tree_agrees_with_brute_force() {
    let mut s = Sampler::new(5, 0, Purpose::Photon, 7);
    // Random bins (enough for the parallel build, > 2 × 8192), with unusable ones mixed in,
    // and the same centre twice (a tie at any point: the lower index wins).
    let mut input = random_bins(&mut s, 20_000);
    for (i, bad) in [0.0, -0.2, f32::NAN, f32::INFINITY].into_iter().enumerate() {
        input[100 * i + 7] = input[100 * i + 7].xyz().extend(bad);
    }
    input[3] = Vec4::new(1.0, 1.0, 1.0, 0.2);
    input[9000] = Vec4::new(1.0, 1.0, 1.0, 0.3);
    let tree = KdTree::build(&input);
    let mut containing = Vec::new();
    let (mut found, mut overlaps) = (0, 0);
    for k in 0..10_000 {
        // Every tenth query near the shared centre.
        let q =
            if k % 10 == 0 { Vec3::ONE + (s.next_2d().extend(s.next_f32()) - 0.5) * 0.5 } else { s.next_2d().extend(s.next_f32()) * 4.0 };
        let brute = brute_containing(&input, q);
        tree.containing(q, &mut containing);
        assert_eq!(containing, brute, "every containing bin at {q}");
        assert_eq!(tree.closest(q), brute_closest(&input, q), "closest at {q}");
        found += !brute.is_empty() as u32;
        overlaps += (brute.len() > 1) as u32;
    }
    // Measured: 9467 of the 10 000 queries in a bin, 7952 in more than one.
    assert!(found > 8000 && found < 10_000 && overlaps > 6000, "queries in bins {found}, in overlaps {overlaps}, of 10 000");
    assert_eq!(tree.closest(Vec3::ONE), Some(3));
    // No usable bin: an empty tree.
    let empty = KdTree::build(&[Vec4::new(0.0, 0.0, 0.0, 0.0), Vec4::new(0.0, 0.0, 0.0, f32::NAN)]);
    empty.containing(Vec3::ZERO, &mut containing);
    assert!(empty.closest(Vec3::ZERO).is_none() && containing.is_empty());
}

fn settings() -> CausticSettings {
    CausticSettings::of(&DialSettings::default(), 256 * 256, 12, 0)
}

/// A pass's eye vertices at 256² and its 16 primary VPLs, seed 1.
fn bench_pass(scene: &Scene, pass: u64) -> (Vec<EyeVertex>, Vec<PrimaryVpl>) {
    let ctx = PassContext { width: 256, height: 256, seed: 1, pass, max_bounces: 12, sampling: Default::default() };
    let eye = eye_paths::trace(scene, &ctx);
    (eye.vertices, vpl::generate(scene, &light_ctx(pass, 12), 16).primaries)
}

/// The bins of a pass: (centre, radius) per eye vertex.
fn bin_input(vertices: &[EyeVertex]) -> Vec<Vec4> {
    vertices.iter().map(|v| v.sp.p.extend(v.radius)).collect()
}

fn maps(scene: &Scene, vpls: &[PrimaryVpl]) -> Vec<Coverage> {
    let clusters = SpecularClusters::new(scene);
    vpls.iter().map(|v| projection_map::build(scene, &clusters, v)).collect()
}

/// The fastest of `runs` runs of `f`, seconds, and its last result.
fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let start = Instant::now();
        out = Some(f());
        best = best.min(start.elapsed().as_secs_f64());
    }
    (best, out.expect("runs > 0"))
}

/// Hash grid against kd-tree: build and closest-bin query time per pass. The grid's closest
/// bin is `kd_tree::closest` over `Bins::containing` (the core keeps only that query), so its
/// query time includes finding, sorting and deduplicating every containing bin; the last
/// column times `containing` itself on both, the query the core makes per deposit.
#[test]
#[ignore]
fn bench_caustic_bin_search() {
    let scene = caustic_scene(4);
    let settings = settings();
    println!(
        "| pass | bins | search | build ms | deposit queries | their ms | all-hits queries | their ms | ns/query | build + deposit queries ms | all-hits containing ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut sums = [[0.0f64; 4]; 2];
    let passes = 4;
    for pass in 0..passes {
        let (vertices, vpls) = bench_pass(&scene, pass);
        // The deposit candidates of a real pass: diffuse hits after a specular bounce.
        let maps = maps(&scene, &vpls);
        let tracer = PhotonTracer::new(&scene, &vpls, Some(&maps), &settings, 1, pass);
        let mut deposits = Vec::new();
        let mut counts = PhotonCounts::default();
        for i in 0..settings.photons {
            tracer.trace(i, &mut counts, |p, _, _| deposits.push(p));
        }
        // A query-heavy load on the same bins: the first hit of every photon.
        let all_hits: Vec<Vec3> = (0..settings.photons)
            .filter_map(|i| {
                let mut s = Sampler::new(1, pass, Purpose::Photon, i as u64);
                let k = ((s.next_f32() * vpls.len() as f32) as usize).min(vpls.len() - 1);
                let (ray, _) = vpls[k].sample_emission(&scene, &mut s)?;
                scene.intersect(&ray).map(|(_, sp)| sp.p)
            })
            .collect();
        let input = bin_input(&vertices);
        let mut answers = Vec::new();
        for (k, name) in ["HashGrid", "KdTree"].into_iter().enumerate() {
            let mut scratch = Vec::new();
            let (build, query, query_all, containing_all, hits, found, found_all) = if k == 0 {
                let (build, bins) = best_of(9, || Bins::build(&input));
                let mut closest = |p: Vec3| kd_tree::closest(&bins, &input, p, &mut scratch);
                let (query, found) = best_of(9, || deposits.iter().map(|&p| closest(p)).collect::<Vec<_>>());
                let (query_all, found_all) = best_of(5, || all_hits.iter().map(|&p| closest(p)).collect::<Vec<_>>());
                let (containing_all, hits) = best_of(5, || {
                    all_hits
                        .iter()
                        .map(|&p| {
                            bins.containing(p, &mut scratch);
                            scratch.len()
                        })
                        .sum::<usize>()
                });
                (build, query, query_all, containing_all, hits, found, found_all)
            } else {
                let (build, tree) = best_of(9, || KdTree::build(&input));
                let (query, found) = best_of(9, || deposits.iter().map(|&p| tree.closest(p)).collect::<Vec<_>>());
                let (query_all, found_all) = best_of(5, || all_hits.iter().map(|&p| tree.closest(p)).collect::<Vec<_>>());
                let (containing_all, hits) = best_of(5, || {
                    all_hits
                        .iter()
                        .map(|&p| {
                            tree.containing(p, &mut scratch);
                            scratch.len()
                        })
                        .sum::<usize>()
                });
                (build, query, query_all, containing_all, hits, found, found_all)
            };
            answers.push((found, found_all, hits));
            sums[k][0] += build / passes as f64;
            sums[k][1] += query / passes as f64;
            sums[k][2] += query_all / passes as f64;
            sums[k][3] += containing_all / passes as f64;
            println!(
                "| {pass} | {} | {name} | {:.2} | {} | {:.3} | {} | {:.1} | {:.0} | {:.2} | {:.1} |",
                input.len(),
                build * 1e3,
                deposits.len(),
                query * 1e3,
                all_hits.len(),
                query_all * 1e3,
                query_all * 1e9 / all_hits.len().max(1) as f64,
                (build + query) * 1e3,
                containing_all * 1e3
            );
        }
        assert!(answers[0] == answers[1], "both structures find the same bins (closest and every containing one)");
    }
    for (k, name) in ["HashGrid", "KdTree"].iter().enumerate() {
        println!(
            "mean {name}: build {:.2} ms, deposit queries {:.3} ms, build + deposit queries {:.2} ms, all-hits queries {:.1} ms, all-hits containing {:.1} ms",
            sums[k][0] * 1e3,
            sums[k][1] * 1e3,
            (sums[k][0] + sums[k][1]) * 1e3,
            sums[k][2] * 1e3,
            sums[k][3] * 1e3
        );
    }
}

/// Projection maps on against off: photons traced, rays, map and gather time per pass; the
/// image must not change.
#[test]
#[ignore]
fn bench_caustic_projection_maps() {
    let scene = caustic_scene(4);
    let on = settings();
    let off = CausticSettings { projection_maps: false, ..on };
    println!("| pass | maps | emitted | traced | traced/emitted | rays | deposited | map ms | gather ms (best of 3) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut sums = [[0.0f64; 4]; 2];
    for pass in 0..8 {
        let (vertices, vpls) = bench_pass(&scene, pass);
        let mut images = Vec::new();
        for (k, settings) in [on, off].iter().enumerate() {
            let (seconds, (image, stats)) = best_of(3, || gather(&scene, &[&vertices], &vpls, settings, 1, pass));
            let share = stats.photons_traced as f64 / stats.photons_emitted as f64;
            println!(
                "| {pass} | {} | {} | {} | {:.4} | {} | {} | {:.3} | {:.1} |",
                if settings.projection_maps { "on" } else { "off" },
                stats.photons_emitted,
                stats.photons_traced,
                share,
                stats.rays,
                stats.photons_deposited,
                stats.projection_map_seconds * 1e3,
                seconds * 1e3
            );
            sums[k][0] += share;
            sums[k][1] += stats.rays as f64;
            sums[k][2] += stats.projection_map_seconds;
            sums[k][3] += seconds;
            images.push(image);
        }
        assert_eq!(images[0], images[1], "maps leave the image unchanged");
    }
    for (k, name) in ["on", "off"].iter().enumerate() {
        println!(
            "mean maps {name}: traced/emitted {:.4}, rays {:.0}, map {:.3} ms, gather {:.1} ms",
            sums[k][0] / 8.0,
            sums[k][1] / 8.0,
            sums[k][2] * 125.0,
            sums[k][3] * 125.0
        );
    }
}

/// Map building and the photon loop alone, on one thread.
#[test]
#[ignore]
fn bench_caustic_map_build() {
    let scene = caustic_scene(4);
    let vpls = vpl::generate(&scene, &light_ctx(0, 12), 16).primaries;
    let (t_clusters, clusters) = best_of(5, || SpecularClusters::new(&scene));
    let (t_maps, maps) = best_of(5, || vpls.iter().map(|v| projection_map::build(&scene, &clusters, v)).collect::<Vec<_>>());
    let fraction: f32 = maps.iter().map(|m| m.solid_angle_fraction()).sum::<f32>() / maps.len() as f32;
    println!(
        "clusters {:.3} ms, {} maps {:.3} ms (1 thread), mean solid-angle fraction {fraction:.4}",
        t_clusters * 1e3,
        maps.len(),
        t_maps * 1e3
    );
    let settings = settings();
    for coverage in [Some(&maps[..]), None] {
        let tracer = PhotonTracer::new(&scene, &vpls, coverage, &settings, 1, 0);
        let (t, n) = best_of(3, || {
            let mut counts = PhotonCounts::default();
            let mut n = 0;
            for i in 0..settings.photons {
                tracer.trace(i, &mut counts, |_, _, _| n += 1);
            }
            (n, counts.rays)
        });
        let (t_sample, _) = best_of(3, || {
            let mut acc = 0.0;
            for i in 0..settings.photons {
                let mut s = Sampler::new(1, 0, Purpose::Photon, i as u64);
                let k = ((s.next_f32() * vpls.len() as f32) as usize).min(vpls.len() - 1);
                if let Some((ray, _)) = vpls[k].sample_emission(&scene, &mut s) {
                    acc += ray.dir.x;
                }
            }
            acc
        });
        println!(
            "photon loop (1 thread, maps {}): {:.2} ms, deposits/rays {n:?}; sampling alone {:.2} ms",
            coverage.is_some(),
            t * 1e3,
            t_sample * 1e3
        );
    }
}

/// How much of each bin's disc the single-closest-bin rule leaves it (the rest goes to a
/// closer overlapping bin): with E smooth, a bin's expected estimate is E times this.
#[test]
#[ignore]
fn bench_caustic_bin_overlap_share() {
    let scene = caustic_scene(4);
    let (vertices, _) = bench_pass(&scene, 0);
    let input = bin_input(&vertices);
    let bins = Bins::build(&input);
    let mut scratch = Vec::new();
    let mut s = Sampler::new(9, 0, Purpose::Photon, 0);
    let (mut kept, mut total) = (0u64, 0u64);
    for (i, v) in vertices.iter().enumerate() {
        // Points on the bin's disc in the surface's tangent plane, uniform by area.
        let frame = Frame::from_normal(v.sp.ng);
        for _ in 0..16 {
            let d = concentric_disk(s.next_2d()) * v.radius * 0.999;
            let q = v.sp.p + frame.s * d.x + frame.t * d.y;
            total += 1;
            kept += (kd_tree::closest(&bins, &input, q, &mut scratch) == Some(i as u32)) as u64;
        }
    }
    println!("bins {}: share of a bin's disc it keeps under the closest-bin rule {:.4}", vertices.len(), kept as f64 / total as f64);

    // The caustic itself over 8 passes: closest bin only, against every bin containing
    // the hit (whose expectation is the disc mean of the irradiance, without the loss).
    let settings = settings();
    let (mut closest, mut every) = (0.0f64, 0.0f64);
    for pass in 0..8 {
        let (vertices, vpls) = bench_pass(&scene, pass);
        let input = bin_input(&vertices);
        let bins = Bins::build(&input);
        let maps = maps(&scene, &vpls);
        let tracer = PhotonTracer::new(&scene, &vpls, Some(&maps), &settings, 1, pass);
        let mut counts = PhotonCounts::default();
        for i in 0..settings.photons {
            tracer.trace(i, &mut counts, |p, w_in, flux| {
                let value = |b: u32| {
                    let v = &vertices[b as usize];
                    v.diffuse_response(&scene, w_in).x as f64 * flux.x as f64 / (PI * v.radius * v.radius) as f64
                };
                // `closest` leaves every containing bin in `scratch`.
                if let Some(b) = kd_tree::closest(&bins, &input, p, &mut scratch) {
                    closest += value(b);
                }
                every += scratch.iter().map(|&b| value(b)).sum::<f64>();
            });
        }
    }
    println!("caustic power over 8 passes: closest bin {closest:.4e}, every containing bin {every:.4e}, ratio {:.4}", closest / every);
}

/// The context `vpl::generate` draws a pass's light paths with (seed 1).
fn light_ctx(pass: u64, max_bounces: u32) -> PassContext {
    PassContext { width: 1, height: 1, seed: 1, pass, max_bounces, sampling: Default::default() }
}
