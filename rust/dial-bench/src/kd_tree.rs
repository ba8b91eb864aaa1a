//! The caustic histogram's bin search, compared: a balanced kd-tree over the bin spheres (the
//! structure the core's hash grid, `dial::integrator::ppgi::caustic_bins::Bins`, was measured
//! against and replaced), and the closest-bin rule on both. A bin is a sphere given as
//! (centre, radius); radius ≤ 0 or non-finite catches nothing, as in the core. The closest
//! bin of a point is the containing bin nearest it by distance to the centre, ties to the
//! lower index, so both structures return the same bin.
use dial::integrator::ppgi::caustic_bins::Bins;
use glam::{Vec3, Vec4, Vec4Swizzles};

/// The closest containing bin by the core's hash grid: the bins `Bins::containing` finds,
/// nearest centre first, ties to the lower index. `input` is what `bins` was built from;
/// `scratch` holds the containing bins afterwards.
pub fn closest(bins: &Bins, input: &[Vec4], q: Vec3, scratch: &mut Vec<u32>) -> Option<u32> {
    bins.containing(q, scratch);
    let mut best = Best::NONE;
    // Ascending index order: a later bin at the same distance does not replace the first.
    for &i in scratch.iter() {
        let b = input[i as usize];
        best.offer(q, b.xyz().extend(b.w * b.w), i);
    }
    best.get()
}

/// Best candidate so far: (squared distance, index).
#[derive(Clone, Copy)]
struct Best(f32, u32);

impl Best {
    const NONE: Best = Best(f32::INFINITY, u32::MAX);

    /// `bin` holds (centre, r²).
    #[inline]
    fn offer(&mut self, q: Vec3, bin: Vec4, index: u32) {
        let d2 = (q - bin.xyz()).length_squared();
        if d2 < bin.w && (d2 < self.0 || (d2 == self.0 && index < self.1)) {
            *self = Best(d2, index);
        }
    }

    fn get(self) -> Option<u32> {
        (self.1 != u32::MAX).then_some(self.1)
    }
}

fn usable(b: &Vec4) -> bool {
    b.is_finite() && b.w > 0.0
}

/// An implicit balanced kd-tree: node of range [lo, hi) sits at (lo + hi) / 2, split on the
/// axis of the range's largest extent; each node knows the largest radius below it, so a
/// subtree farther than that (or than the best so far) is skipped.
pub struct KdTree {
    nodes: Vec<KdNode>,
}

#[derive(Clone, Copy)]
struct KdNode {
    /// Centre and r².
    bin: Vec4,
    index: u32,
    axis: u32,
    /// Largest radius in the subtree rooted here, squared.
    subtree_r2: f32,
}

impl KdTree {
    /// The tree over bins given as (centre, radius); unusable bins are left out.
    pub fn build(input: &[Vec4]) -> KdTree {
        let mut nodes: Vec<KdNode> = input
            .iter()
            .enumerate()
            .filter(|(_, b)| usable(b))
            .map(|(i, b)| KdNode { bin: b.xyz().extend(b.w * b.w), index: i as u32, axis: 0, subtree_r2: 0.0 })
            .collect();
        build_subtree(&mut nodes);
        KdTree { nodes }
    }

    /// The closest bin containing `q`.
    #[inline]
    pub fn closest(&self, q: Vec3) -> Option<u32> {
        let mut best = Best::NONE;
        self.walk(q, 0, self.nodes.len(), Vec3::ZERO, 0.0, &mut best);
        best.get()
    }

    /// Every bin whose sphere contains `q`, in ascending index order, each once (as
    /// `Bins::containing`).
    pub fn containing(&self, q: Vec3, out: &mut Vec<u32>) {
        out.clear();
        self.walk(q, 0, self.nodes.len(), Vec3::ZERO, 0.0, out);
        out.sort_unstable();
    }

    /// Visits the nodes whose subtree may hold a bin containing `q` (and, for a closest-bin
    /// query, one nearer than the best so far). `offset`: per-axis distance from q to this
    /// subtree's cell, `cell_d2` its squared length.
    fn walk<V: KdVisitor>(&self, q: Vec3, lo: usize, hi: usize, mut offset: Vec3, cell_d2: f32, visitor: &mut V) {
        if lo >= hi {
            return;
        }
        let mid = (lo + hi) / 2;
        let node = &self.nodes[mid];
        // No bin here can contain q (>= r²), or (closest query) beat the best (> so that ties
        // still compete).
        if cell_d2 >= node.subtree_r2 || cell_d2 > visitor.bound() {
            return;
        }
        visitor.visit(q, node);
        let axis = node.axis as usize;
        let diff = q[axis] - node.bin[axis];
        let (near, far) = if diff < 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
        self.walk(q, near.0, near.1, offset, cell_d2, visitor);
        let far_d2 = cell_d2 - offset[axis] * offset[axis] + diff * diff;
        offset[axis] = diff;
        self.walk(q, far.0, far.1, offset, far_d2, visitor);
    }
}

/// What a kd-tree walk collects: the closest containing bin, or every containing bin.
trait KdVisitor {
    fn bound(&self) -> f32;
    fn visit(&mut self, q: Vec3, node: &KdNode);
}

impl KdVisitor for Best {
    fn bound(&self) -> f32 {
        self.0
    }

    fn visit(&mut self, q: Vec3, node: &KdNode) {
        self.offer(q, node.bin, node.index);
    }
}

impl KdVisitor for Vec<u32> {
    fn bound(&self) -> f32 {
        f32::INFINITY
    }

    fn visit(&mut self, q: Vec3, node: &KdNode) {
        if (q - node.bin.xyz()).length_squared() < node.bin.w {
            self.push(node.index);
        }
    }
}

/// Arranges `nodes` as the implicit tree and returns the subtree's largest r².
fn build_subtree(nodes: &mut [KdNode]) -> f32 {
    if nodes.is_empty() {
        return 0.0;
    }
    let (lo, hi) = nodes
        .iter()
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), n| (lo.min(n.bin.xyz()), hi.max(n.bin.xyz())));
    let axis = (hi - lo).max_position();
    let mid = nodes.len() / 2;
    nodes.select_nth_unstable_by(mid, |a, b| a.bin[axis].total_cmp(&b.bin[axis]));
    let (left, rest) = nodes.split_at_mut(mid);
    let (node, right) = rest.split_first_mut().expect("mid < len");
    // Big subtrees in parallel: the tree's shape does not depend on the thread count.
    let (l, r) = if left.len() > 8192 {
        rayon::join(|| build_subtree(left), || build_subtree(right))
    } else {
        (build_subtree(left), build_subtree(right))
    };
    let r2 = l.max(r).max(node.bin.w);
    node.axis = axis as u32;
    node.subtree_r2 = r2;
    r2
}
