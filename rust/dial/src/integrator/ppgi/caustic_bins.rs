//! The caustic histogram's bins (Section 5.3): one sphere per eye vertex, of the vertex's
//! footprint radius; a photon's deposit finds every bin whose sphere contains it through a hash
//! grid with one level per power-of-two radius class (every bin in at most 8 cells, a query
//! looks at one cell per level).
use glam::{Vec3, Vec4, Vec4Swizzles};
use rayon::prelude::*;

/// Grid levels: level L has cells of 2^L times the smallest bin's diameter, and holds the bins
/// whose diameter fits a cell, so each bin overlaps at most 2 × 2 × 2 cells of its level.
pub struct Bins {
    /// (centre, r²) by bin index.
    bins: Vec<Vec4>,
    origin: Vec3,
    /// 1 / cell size per level, and the levels that hold bins.
    inv_cell: Vec<f32>,
    levels: Vec<u32>,
    mask: u64,
    /// Slot s holds entries[starts[s]..starts[s + 1]].
    starts: Vec<u32>,
    entries: Vec<u32>,
}

const MAX_LEVEL: u32 = 40;

#[inline]
fn grid_hash(level: u32, x: i32, y: i32, z: i32) -> u64 {
    let mut h = (x as u32 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u32 as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (z as u32 as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ (level as u64).wrapping_mul(0x27D4_EB2F_1656_67C5);
    h ^= h >> 31;
    h
}

impl Bins {
    /// Bins from (centre, radius); bins of radius ≤ 0 or non-finite catch nothing.
    pub fn build(input: &[Vec4]) -> Bins {
        let bins: Vec<Vec4> =
            input.iter().map(|b| if usable(b) { b.xyz().extend(b.w * b.w) } else { Vec4::new(0.0, 0.0, 0.0, 0.0) }).collect();
        // Level 0's cells fit the 10th-percentile bin: smaller bins share it (still at most
        // 2 cells per axis), which spares queries the levels of a few tiny grazing bins.
        let mut radii: Vec<f32> = input.iter().filter(|b| usable(b)).map(|b| b.w).collect();
        let r_min = if radii.is_empty() {
            f32::INFINITY
        } else {
            let k = radii.len() / 10;
            *radii.select_nth_unstable_by(k, f32::total_cmp).1
        };
        let mut grid =
            Bins { bins, origin: Vec3::ZERO, inv_cell: Vec::new(), levels: Vec::new(), mask: 0, starts: vec![0, 0], entries: Vec::new() };
        if !r_min.is_finite() {
            return grid;
        }
        grid.origin = input.iter().filter(|b| usable(b)).fold(Vec3::splat(f32::INFINITY), |lo, b| lo.min(b.xyz() - b.w));
        let cell0 = 2.0 * r_min;
        let sizes: Vec<f32> = (0..=MAX_LEVEL).map(|l| cell0 * (l as f32).exp2()).collect();
        grid.inv_cell = sizes.iter().map(|c| 1.0 / c).collect();
        // The smallest level whose cells are at least the bin's diameter.
        let level_of = |r: f32| {
            let mut l = ((2.0 * r / cell0).log2().ceil().max(0.0) as u32).min(MAX_LEVEL);
            while l > 0 && sizes[l as usize - 1] >= 2.0 * r {
                l -= 1;
            }
            while l < MAX_LEVEL && sizes[l as usize] < 2.0 * r {
                l += 1;
            }
            l
        };
        let levels: Vec<u32> = input.iter().map(|b| if usable(b) { level_of(b.w) } else { u32::MAX }).collect();
        // (hash, bin) for every cell a bin overlaps at its level (at most 2 per axis below
        // MAX_LEVEL), in fixed chunks so the order is the same on any thread count.
        let (origin, inv) = (grid.origin, &grid.inv_cell);
        let pairs: Vec<(u32, u32)> = input
            .par_chunks(4096)
            .enumerate()
            .flat_map_iter(|(c, chunk)| {
                let mut out = Vec::with_capacity(chunk.len() * 4);
                for (k, b) in chunk.iter().enumerate() {
                    let i = c * 4096 + k;
                    let l = levels[i];
                    if l == u32::MAX {
                        continue;
                    }
                    let inv_l = inv[l as usize];
                    let cell = |x: f32| (x * inv_l).floor() as i32;
                    let (lo, hi) = (b.xyz() - b.w - origin, b.xyz() + b.w - origin);
                    for x in cell(lo.x)..=cell(hi.x) {
                        for y in cell(lo.y)..=cell(hi.y) {
                            for z in cell(lo.z)..=cell(hi.z) {
                                out.push((grid_hash(l, x, y, z) as u32, i as u32));
                            }
                        }
                    }
                }
                out
            })
            .collect();
        let slots = pairs.len().next_power_of_two().max(16);
        let mask = slots as u64 - 1;
        // Counting sort of the pairs by slot.
        let mut starts = vec![0u32; slots + 1];
        for &(h, _) in &pairs {
            starts[(h as u64 & mask) as usize + 1] += 1;
        }
        for s in 0..slots {
            starts[s + 1] += starts[s];
        }
        let mut fill = starts.clone();
        let mut entries = vec![0u32; pairs.len()];
        for &(h, i) in &pairs {
            let s = (h as u64 & mask) as usize;
            entries[fill[s] as usize] = i;
            fill[s] += 1;
        }
        let mut present: Vec<u32> = levels.iter().copied().filter(|&l| l != u32::MAX).collect();
        present.sort_unstable();
        present.dedup();
        grid.levels = present;
        grid.mask = mask;
        grid.starts = starts;
        grid.entries = entries;
        grid
    }

    /// Every bin whose sphere contains `q`, in ascending index order, each once.
    pub fn containing(&self, q: Vec3, out: &mut Vec<u32>) {
        out.clear();
        self.candidates_containing(q, out);
        out.sort_unstable();
        out.dedup();
    }

    /// Bins containing `q`; a bin can sit in a hash slot twice, so it may come twice.
    fn candidates_containing(&self, q: Vec3, out: &mut Vec<u32>) {
        let rel = q - self.origin;
        for &l in &self.levels {
            let inv = self.inv_cell[l as usize];
            let c = |x: f32| (x * inv).floor() as i32;
            let s = (grid_hash(l, c(rel.x), c(rel.y), c(rel.z)) as u32 as u64 & self.mask) as usize;
            for &i in &self.entries[self.starts[s] as usize..self.starts[s + 1] as usize] {
                let b = self.bins[i as usize];
                if (q - b.xyz()).length_squared() < b.w {
                    out.push(i);
                }
            }
        }
    }
}

fn usable(b: &Vec4) -> bool {
    b.is_finite() && b.w > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::Purpose;
    use crate::math::Sampler;

    #[test]
    fn every_containing_bin_is_found() {
        // Overlapping bins: a point in the overlap is in both; the structures agree with brute force.
        let bins = [Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::new(1.2, 0.0, 0.0, 1.0), Vec4::new(5.0, 0.0, 0.0, 0.5)];
        let mut s = Sampler::new(4, 0, Purpose::Photon, 0);
        {
            let b = Bins::build(&bins);
            let mut found = Vec::new();
            b.containing(Vec3::new(0.6, 0.0, 0.0), &mut found);
            assert_eq!(found, vec![0, 1]);
            for _ in 0..2000 {
                let q = Vec3::new(s.next_f32() * 7.0 - 1.0, s.next_f32() * 2.0 - 1.0, s.next_f32() * 2.0 - 1.0);
                b.containing(q, &mut found);
                let brute: Vec<u32> = (0..3u32).filter(|&i| (q - bins[i as usize].xyz()).length() < bins[i as usize].w).collect();
                assert_eq!(found, brute, "at {q}");
            }
        }
    }
}
