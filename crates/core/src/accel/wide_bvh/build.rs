//! Top-down binned-SAH construction of a wide BVH (the method of Wald, "On fast
//! Construction of SAH-based Bounding Volume Hierarchies", RT 2007, applied directly to a
//! `WIDTH`-ary tree as Embree's builders do).
//!
//! * A node starts as one candidate range of primitives. The candidate with the largest
//!   surface area that is still too big for a leaf is split in two by the binned SAH
//!   (`BINS` = 32 bins per axis over the centroid bounds, cost `area * ceil(n / 4)` per side,
//!   since leaves are tested four triangles at a time), until the node has `WIDTH` children
//!   (`WIDTH` = 8) or nothing is left to split.
//! * A range of at most `LEAF_SIZE` primitives is a leaf. When all centroids coincide
//!   (no axis can be binned) or the path is deeper than `MAX_SAH_DEPTH` binary splits, the
//!   range is split at its middle instead, which bounds the tree depth (and so the
//!   traversal stack) by `MAX_SAH_DEPTH + 32` binary splits.
//! * Primitive references (box and index) are partitioned in place; ranges over
//!   `PARALLEL_PRIMS` are binned with rayon and their children built with rayon.
//!
//! The result is a tree of [`BuildNode`]s over the permuted references, which
//! [`super::WideBvh`] flattens into its traversal layout.

use glam::Vec3A;
use rayon::prelude::*;

/// Bins per axis.
const BINS: usize = 32;
/// Largest leaf (one four-lane triangle block).
pub(super) const LEAF_SIZE: usize = 4;
/// Children per node.
pub(super) const WIDTH: usize = 8;
/// Binary-split depth after which ranges are split at the middle.
const MAX_SAH_DEPTH: u32 = 48;
/// Ranges at least this large are binned and built in parallel.
const PARALLEL_PRIMS: usize = 16 * 1024;

#[derive(Clone, Copy, Debug)]
pub(super) struct Aabb {
    pub lo: Vec3A,
    pub hi: Vec3A,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { lo: Vec3A::splat(f32::INFINITY), hi: Vec3A::splat(f32::NEG_INFINITY) };

    #[inline]
    fn union(self, o: Aabb) -> Aabb {
        Aabb { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }

    #[inline]
    fn grow(&mut self, p: Vec3A) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    /// Half the surface area (0 for an empty box).
    #[inline]
    fn half_area(self) -> f32 {
        let d = (self.hi - self.lo).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

/// A primitive reference: its box and its index.
#[derive(Clone, Copy, Debug)]
pub(super) struct PrimRef {
    pub bb: Aabb,
    pub index: u32,
}

impl PrimRef {
    /// Twice the box centre (the factor does not matter for binning).
    #[inline]
    fn centroid2(&self) -> Vec3A {
        self.bb.lo + self.bb.hi
    }
}

pub(super) enum BuildNode {
    /// `refs[start..start + len]`.
    Leaf { start: usize, len: usize },
    /// Up to `WIDTH` children with their boxes.
    Inner(Vec<(Aabb, BuildNode)>),
}

/// Builds the tree over `refs` (reordered in place). The root is always `Inner` (with one
/// leaf child when there are at most `LEAF_SIZE` primitives); `None` for no primitives.
pub(super) fn build(refs: &mut [PrimRef]) -> Option<(Aabb, BuildNode)> {
    if refs.is_empty() {
        return None;
    }
    let (bb, cb) = bounds_of(refs);
    Some((bb, build_inner(refs, 0, Range { start: 0, end: refs.len(), bb, cb, depth: 0 })))
}

/// A candidate child: `refs[start..end]` of the node being built, its box, the bounds of
/// its centroids (`centroid2`) and its binary-split depth.
#[derive(Clone, Copy, Debug)]
struct Range {
    start: usize,
    end: usize,
    bb: Aabb,
    cb: Aabb,
    depth: u32,
}

impl Range {
    fn len(&self) -> usize {
        self.end - self.start
    }
}

/// One node over `refs` (whose first element is `offset` in the whole array); `whole`
/// covers all of `refs`.
fn build_inner(refs: &mut [PrimRef], offset: usize, whole: Range) -> BuildNode {
    let mut ranges = vec![whole];
    while ranges.len() < WIDTH {
        let Some(i) = (0..ranges.len())
            .filter(|&i| ranges[i].len() > LEAF_SIZE)
            .max_by(|&a, &b| ranges[a].bb.half_area().total_cmp(&ranges[b].bb.half_area()))
        else {
            break;
        };
        let r = ranges[i];
        let (left, right) = split(&mut refs[r.start..r.end], r);
        ranges[i] = left;
        ranges.push(right);
    }
    ranges.sort_by_key(|r| r.start);

    // Disjoint sub-slices, one per child.
    let mut parts: Vec<(&mut [PrimRef], Range)> = Vec::with_capacity(ranges.len());
    let mut rest = refs;
    let mut consumed = 0;
    for r in ranges {
        let (head, tail) = rest.split_at_mut(r.end - consumed);
        let part = &mut head[r.start - consumed..];
        consumed = r.end;
        rest = tail;
        parts.push((part, r));
    }
    let child = |(part, r): (&mut [PrimRef], Range)| {
        let node = if r.len() <= LEAF_SIZE {
            BuildNode::Leaf { start: offset + r.start, len: r.len() }
        } else {
            let len = r.len();
            build_inner(part, offset + r.start, Range { start: 0, end: len, ..r })
        };
        (r.bb, node)
    };
    let children = if whole.len() >= PARALLEL_PRIMS {
        parts.into_par_iter().map(child).collect()
    } else {
        parts.into_iter().map(child).collect()
    };
    BuildNode::Inner(children)
}

/// Box and centroid bounds of `refs`.
fn bounds_of(refs: &[PrimRef]) -> (Aabb, Aabb) {
    let one = |refs: &[PrimRef]| {
        let mut bb = Aabb::EMPTY;
        let mut cb = Aabb::EMPTY;
        for r in refs {
            bb = bb.union(r.bb);
            cb.grow(r.centroid2());
        }
        (bb, cb)
    };
    if refs.len() >= PARALLEL_PRIMS {
        refs.par_chunks(PARALLEL_PRIMS / 2)
            .map(one)
            .reduce(|| (Aabb::EMPTY, Aabb::EMPTY), |a, b| (a.0.union(b.0), a.1.union(b.1)))
    } else {
        one(refs)
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bb: Aabb,
    cb: Aabb,
    n: u32,
}

const EMPTY_BIN: Bin = Bin { bb: Aabb::EMPTY, cb: Aabb::EMPTY, n: 0 };

type Bins = [[Bin; BINS]; 3];

/// Maps a centroid to its bin per axis.
#[derive(Clone, Copy)]
struct Binner {
    lo: Vec3A,
    scale: Vec3A,
}

impl Binner {
    fn new(cb: Aabb) -> Self {
        let extent = cb.hi - cb.lo;
        let k = BINS as f32 * (1.0 - 1e-5);
        let scale = Vec3A::select(extent.cmpgt(Vec3A::ZERO), Vec3A::splat(k) / extent, Vec3A::ZERO);
        Binner { lo: cb.lo, scale }
    }

    #[inline]
    fn bins(&self, c: Vec3A) -> [usize; 3] {
        let b = (c - self.lo) * self.scale;
        // `as` saturates (and maps NaN to 0), so any float is a valid bin.
        [(b.x as usize).min(BINS - 1), (b.y as usize).min(BINS - 1), (b.z as usize).min(BINS - 1)]
    }

    fn fill(&self, refs: &[PrimRef]) -> Box<Bins> {
        let mut bins = Box::new([[EMPTY_BIN; BINS]; 3]);
        for r in refs {
            let c = r.centroid2();
            for (axis, b) in self.bins(c).into_iter().enumerate() {
                let bin = &mut bins[axis][b];
                bin.bb = bin.bb.union(r.bb);
                bin.cb.grow(c);
                bin.n += 1;
            }
        }
        bins
    }
}

/// SAH cost weight of `n` primitives: the number of four-lane blocks they fill.
#[inline]
fn blocks(n: u32) -> f32 {
    n.div_ceil(LEAF_SIZE as u32) as f32
}

/// Splits `refs` (the range `r`) in two, reordering it; returns the two ranges in the
/// node's coordinates.
fn split(refs: &mut [PrimRef], r: Range) -> (Range, Range) {
    let depth = r.depth + 1;
    if r.depth < MAX_SAH_DEPTH {
        if let Some((axis, bin, left, right)) = best_sah_split(refs, r.cb) {
            let binner = Binner::new(r.cb);
            let mid = partition(refs, |p| binner.bins(p.centroid2())[axis] < bin);
            debug_assert_eq!(mid, left.n as usize);
            let m = r.start + mid;
            return (
                Range { start: r.start, end: m, bb: left.bb, cb: left.cb, depth },
                Range { start: m, end: r.end, bb: right.bb, cb: right.cb, depth },
            );
        }
    }
    // Middle split (coincident centroids or too deep).
    let mid = refs.len() / 2;
    let (lb, lc) = bounds_of(&refs[..mid]);
    let (rb, rc) = bounds_of(&refs[mid..]);
    let m = r.start + mid;
    (
        Range { start: r.start, end: m, bb: lb, cb: lc, depth },
        Range { start: m, end: r.end, bb: rb, cb: rc, depth },
    )
}

/// The cheapest binned split: axis, first bin of the right side, and the two sides.
fn best_sah_split(refs: &[PrimRef], cb: Aabb) -> Option<(usize, usize, Bin, Bin)> {
    let binner = Binner::new(cb);
    if binner.scale == Vec3A::ZERO {
        return None;
    }
    let bins = if refs.len() >= PARALLEL_PRIMS {
        refs.par_chunks(PARALLEL_PRIMS / 2).map(|c| binner.fill(c)).reduce_with(|mut a, b| {
            for axis in 0..3 {
                for k in 0..BINS {
                    let (x, y) = (&mut a[axis][k], &b[axis][k]);
                    x.bb = x.bb.union(y.bb);
                    x.cb = x.cb.union(y.cb);
                    x.n += y.n;
                }
            }
            a
        })?
    } else {
        binner.fill(refs)
    };
    let merge = |a: Bin, b: &Bin| Bin { bb: a.bb.union(b.bb), cb: a.cb.union(b.cb), n: a.n + b.n };
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        if binner.scale[axis] == 0.0 {
            continue;
        }
        let bins = &bins[axis];
        // right_cost[k]: SAH term of bins k.. .
        let mut right_cost = [0.0f32; BINS];
        let mut acc = EMPTY_BIN;
        for k in (1..BINS).rev() {
            acc = merge(acc, &bins[k]);
            right_cost[k] = if acc.n > 0 { acc.bb.half_area() * blocks(acc.n) } else { f32::NAN };
        }
        let mut acc = EMPTY_BIN;
        for k in 1..BINS {
            acc = merge(acc, &bins[k - 1]);
            if acc.n == 0 || right_cost[k].is_nan() {
                continue;
            }
            let cost = acc.bb.half_area() * blocks(acc.n) + right_cost[k];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, k));
            }
        }
    }
    let (_, axis, k) = best?;
    let left = bins[axis][..k].iter().fold(EMPTY_BIN, merge);
    let right = bins[axis][k..].iter().fold(EMPTY_BIN, merge);
    Some((axis, k, left, right))
}

/// Moves the elements for which `left` holds to the front; returns how many there are.
fn partition(refs: &mut [PrimRef], left: impl Fn(&PrimRef) -> bool) -> usize {
    let (mut i, mut j) = (0, refs.len());
    loop {
        while i < j && left(&refs[i]) {
            i += 1;
        }
        while i < j && !left(&refs[j - 1]) {
            j -= 1;
        }
        if i >= j {
            return i;
        }
        refs.swap(i, j - 1);
        i += 1;
        j -= 1;
    }
}
