//! A balanced kd-tree over points for k-nearest-neighbour queries (Jensen 2001, §6.3,
//! "Locating the nearest photons"; Bentley 1975).
//!
//! The tree is implicit: `build` reorders the items in place so that every range
//! `[lo, hi)` has its splitting item at `(lo + hi) / 2`, the left subtree before it and the
//! right subtree after it; only one split axis per item is stored. Construction splits at
//! the median along the axis of largest extent with `select_nth_unstable_by`, which is
//! deterministic, so the same items in the same order give the same tree. The selections
//! run over (point, item index) keys, large halves on two threads, and the items are
//! permuted into tree order once at the end.
//!
//! Queries treat ranges of at most `LEAF` (16) items as leaves and test their points in
//! memory order rather than descending to each: faster than descending to every item for
//! every query kind, and faster for k-nearest than leaves of 8 or 32. Arya and Mount's
//! incremental cell distance is slower here: on points spread over planes the split plane
//! alone prunes almost as well, and the bookkeeping costs more (measured:
//! `docs/decisions/photon-kdtree.md`).
//!
//! The interface is deliberately tiny (`build`, `nearest`) so a crate such as `kiddo` can
//! replace it without touching the photon map.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::Vec3;
use rayon::prelude::*;

/// One neighbour found by a query: squared distance and index (in tree order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    pub d2: f32,
    pub index: u32,
}

impl Eq for Neighbour {}

impl PartialOrd for Neighbour {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Neighbour {
    fn cmp(&self, other: &Self) -> Ordering {
        self.d2.total_cmp(&other.d2).then(self.index.cmp(&other.index))
    }
}

#[derive(Clone, Debug, Default)]
pub struct KdTree {
    points: Vec<Vec3>,
    axis: Vec<u8>,
}

impl KdTree {
    /// Reorders `items` into tree order and builds the tree over `position(item)`; query
    /// results index the reordered slice.
    pub fn build<T: Clone + Send + Sync>(items: &mut [T], position: impl Fn(&T) -> Vec3 + Copy) -> KdTree {
        assert!(items.len() <= u32::MAX as usize, "a kd-tree indexes at most 2^32 items");
        // The median selections move 16-byte keys instead of the items (photons are 48
        // bytes), and the items are permuted once at the end.
        let mut keys: Vec<Key> =
            items.iter().enumerate().map(|(i, t)| Key { p: position(t), item: i as u32 }).collect();
        let mut axis = vec![0u8; items.len()];
        build_range(&mut keys, &mut axis);
        permute(items, &keys);
        let points = keys.iter().map(|k| k.p).collect();
        KdTree { points, axis }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The split axis (0, 1, 2) of every item, in tree order (what `from_parts` takes back).
    pub fn axes(&self) -> &[u8] {
        &self.axis
    }

    /// A tree over points already in tree order with their split axes (as saved from
    /// `build` + `axes`), without rebuilding, so a reloaded tree is the same tree;
    /// `None` unless the lengths match and every axis is 0, 1 or 2.
    pub fn from_parts(points: Vec<Vec3>, axis: Vec<u8>) -> Option<KdTree> {
        (points.len() == axis.len() && axis.iter().all(|&a| a < 3)).then_some(KdTree { points, axis })
    }

    /// The at most `k` nearest points to `q` within squared distance `r2_max` for which
    /// `accept(index)` holds, written to `out` (cleared first) in no particular order.
    pub fn nearest(
        &self,
        q: Vec3,
        k: usize,
        r2_max: f32,
        accept: impl Fn(usize) -> bool,
        out: &mut Vec<Neighbour>,
    ) {
        out.clear();
        if k == 0 || self.points.is_empty() || !(r2_max > 0.0) {
            return;
        }
        let mut heap = BinaryHeap::with_capacity(k + 1);
        let mut query = Query { tree: self, q, k, r2: r2_max, heap: &mut heap, accept: &accept };
        query.visit(0, self.points.len());
        out.extend(heap);
    }

    /// The one nearest point to `q` within squared distance `r2_max` for which
    /// `accept(index)` holds (ties to the lower index): `nearest` with k = 1, without
    /// the heap.
    pub fn nearest_one(&self, q: Vec3, r2_max: f32, accept: impl Fn(usize) -> bool) -> Option<Neighbour> {
        if self.points.is_empty() || !(r2_max > 0.0) {
            return None;
        }
        let mut best = None;
        let mut r2 = r2_max;
        self.visit_one(0, self.points.len(), q, &accept, &mut r2, &mut best);
        best
    }

    /// Calls `visit(index, d2)` for every point within squared distance `r2` of `q` (in
    /// tree order of traversal, which is deterministic) and returns how many points the
    /// traversal examined (the query's cost, for tests and statistics).
    pub fn for_each_within(&self, q: Vec3, r2: f32, mut visit: impl FnMut(usize, f32)) -> usize {
        if self.points.is_empty() || !(r2 > 0.0) {
            return 0;
        }
        let mut examined = 0;
        let mut stack: [(u32, u32); 64] = [(0, 0); 64];
        let mut top = 1;
        stack[0] = (0, self.points.len() as u32);
        while top > 0 {
            top -= 1;
            let (lo, hi) = (stack[top].0 as usize, stack[top].1 as usize);
            if hi - lo <= LEAF {
                examined += hi - lo;
                for (i, p) in self.points[lo..hi].iter().enumerate() {
                    let d2 = (*p - q).length_squared();
                    if d2 < r2 {
                        visit(lo + i, d2);
                    }
                }
                continue;
            }
            let mid = (lo + hi) / 2;
            let p = self.points[mid];
            examined += 1;
            let d2 = (p - q).length_squared();
            if d2 < r2 {
                visit(mid, d2);
            }
            let a = self.axis[mid] as usize;
            let d = q[a] - p[a];
            // The median split makes the depth at most log2(n) + 1 < 64.
            if d < 0.0 || d * d < r2 {
                stack[top] = (lo as u32, mid as u32);
                top += 1;
            }
            if d >= 0.0 || d * d < r2 {
                stack[top] = (mid as u32 + 1, hi as u32);
                top += 1;
            }
        }
        examined
    }

    fn visit_one(
        &self,
        lo: usize,
        hi: usize,
        q: Vec3,
        accept: &impl Fn(usize) -> bool,
        r2: &mut f32,
        best: &mut Option<Neighbour>,
    ) {
        if hi - lo <= LEAF {
            for i in lo..hi {
                self.consider_one(i, q, accept, r2, best);
            }
            return;
        }
        let mid = (lo + hi) / 2;
        let a = self.axis[mid] as usize;
        let d = q[a] - self.points[mid][a];
        let (near, far) = if d < 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
        self.visit_one(near.0, near.1, q, accept, r2, best);
        self.consider_one(mid, q, accept, r2, best);
        if d * d <= *r2 {
            self.visit_one(far.0, far.1, q, accept, r2, best);
        }
    }

    fn consider_one(
        &self,
        i: usize,
        q: Vec3,
        accept: &impl Fn(usize) -> bool,
        r2: &mut f32,
        best: &mut Option<Neighbour>,
    ) {
        let d2 = (self.points[i] - q).length_squared();
        let candidate = Neighbour { d2, index: i as u32 };
        let better = match best {
            Some(b) => candidate < *b,
            None => d2 < *r2,
        };
        if better && accept(i) {
            *best = Some(candidate);
            *r2 = d2;
        }
    }
}

/// A point and the index of its item before reordering.
#[derive(Clone, Copy)]
struct Key {
    p: Vec3,
    item: u32,
}

/// Ranges this short are leaves: queries test all their points in memory order instead
/// of descending to each (the tree itself is unchanged).
const LEAF: usize = 16;

/// Ranges at least this long build their two halves on two threads (the result does
/// not depend on it: the halves are disjoint and each is built the same either way).
const PARALLEL_BUILD: usize = 1 << 15;

fn build_range(keys: &mut [Key], axis: &mut [u8]) {
    if keys.len() <= 1 {
        return;
    }
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for k in keys.iter() {
        lo = lo.min(k.p);
        hi = hi.max(k.p);
    }
    let extent = hi - lo;
    let a = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = keys.len() / 2;
    // One comparison per axis, so the selection's inner loop does not index by a variable.
    match a {
        0 => keys.select_nth_unstable_by(mid, |u, v| u.p.x.total_cmp(&v.p.x)),
        1 => keys.select_nth_unstable_by(mid, |u, v| u.p.y.total_cmp(&v.p.y)),
        _ => keys.select_nth_unstable_by(mid, |u, v| u.p.z.total_cmp(&v.p.z)),
    };
    axis[mid] = a as u8;
    let (left, rest) = keys.split_at_mut(mid);
    let (axis_left, axis_rest) = axis.split_at_mut(mid);
    let (right, axis_right) = (&mut rest[1..], &mut axis_rest[1..]);
    if left.len() >= PARALLEL_BUILD {
        rayon::join(|| build_range(left, axis_left), || build_range(right, axis_right));
    } else {
        build_range(left, axis_left);
        build_range(right, axis_right);
    }
}

/// Puts `items` into the order of `keys` (`items[i]` becomes the old `items[keys[i].item]`)
/// by a gather: independent reads, which overlap, unlike swaps along the permutation's cycles.
fn permute<T: Clone + Send + Sync>(items: &mut [T], keys: &[Key]) {
    let ordered: Vec<T> = keys.par_iter().map(|k| items[k.item as usize].clone()).collect();
    items.clone_from_slice(&ordered);
}

struct Query<'a, F> {
    tree: &'a KdTree,
    q: Vec3,
    k: usize,
    /// Current squared search radius: `r2_max`, shrunk to the k-th distance once k are found.
    r2: f32,
    heap: &'a mut BinaryHeap<Neighbour>,
    accept: &'a F,
}

impl<F: Fn(usize) -> bool> Query<'_, F> {
    fn visit(&mut self, lo: usize, hi: usize) {
        if hi - lo <= LEAF {
            for i in lo..hi {
                self.consider(i);
            }
            return;
        }
        let mid = (lo + hi) / 2;
        let a = self.tree.axis[mid] as usize;
        let d = self.q[a] - self.tree.points[mid][a];
        let (near, far) = if d < 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
        self.visit(near.0, near.1);
        self.consider(mid);
        if d * d < self.r2 {
            self.visit(far.0, far.1);
        }
    }

    fn consider(&mut self, i: usize) {
        let d2 = (self.tree.points[i] - self.q).length_squared();
        if d2 < self.r2 && (self.accept)(i) {
            let candidate = Neighbour { d2, index: i as u32 };
            if self.heap.len() < self.k {
                self.heap.push(candidate);
            } else if let Some(mut farthest) = self.heap.peek_mut() {
                // One sift-down instead of a push and a pop.
                if candidate < *farthest {
                    *farthest = candidate;
                }
            }
            if self.heap.len() == self.k {
                self.r2 = self.heap.peek().map_or(self.r2, |n| n.d2);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Sampler;

    #[test]
    fn matches_brute_force() {
        let mut pts: Vec<Vec3> = (0..2000)
            .map(|i| {
                let mut s = Sampler::for_domain(1, i, 7);
                Vec3::new(s.next_1d(), s.next_1d(), s.next_1d() * 0.1)
            })
            .collect();
        let tree = KdTree::build(&mut pts, |p| *p);
        let mut out = Vec::new();
        for j in 0..50 {
            let mut s = Sampler::for_domain(2, j, 7);
            let q = Vec3::new(s.next_1d(), s.next_1d(), 0.05);
            let (k, r2) = (1 + j as usize % 20, 0.01 + 0.001 * j as f32);
            let accept = |i: usize| !i.is_multiple_of(3);
            tree.nearest(q, k, r2, accept, &mut out);
            let mut brute: Vec<Neighbour> = pts
                .iter()
                .enumerate()
                .map(|(i, p)| Neighbour { d2: (*p - q).length_squared(), index: i as u32 })
                .filter(|n| n.d2 < r2 && accept(n.index as usize))
                .collect();
            brute.sort();
            brute.truncate(k);
            out.sort();
            assert_eq!(out, brute, "query {j}");
            assert_eq!(tree.nearest_one(q, r2, accept), brute.first().copied(), "query {j}, k = 1");
        }
    }

    #[test]
    fn range_query_matches_brute_force_and_prunes() {
        let mut pts: Vec<Vec3> = (0..20_000)
            .map(|i| {
                let mut s = Sampler::for_domain(3, i, 7);
                Vec3::new(s.next_1d(), s.next_1d(), s.next_1d())
            })
            .collect();
        let tree = KdTree::build(&mut pts, |p| *p);
        for j in 0..20 {
            let mut s = Sampler::for_domain(4, j, 7);
            let q = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d());
            let r2 = 0.0004 + 0.0005 * j as f32;
            let mut found = Vec::new();
            let examined = tree.for_each_within(q, r2, |i, d2| found.push((i, d2)));
            found.sort_by_key(|f| f.0);
            let brute: Vec<(usize, f32)> = pts
                .iter()
                .enumerate()
                .map(|(i, p)| (i, (*p - q).length_squared()))
                .filter(|f| f.1 < r2)
                .collect();
            assert_eq!(found, brute, "query {j}");
            assert!(examined < pts.len() / 10, "query {j} examined {examined} points");
        }
    }

    #[test]
    fn build_orders_the_items_with_their_points_whatever_the_thread_count() {
        let n = 3 * PARALLEL_BUILD + 17;
        let make = || -> Vec<(Vec3, usize)> {
            (0..n)
                .map(|i| {
                    let mut s = Sampler::for_domain(5, i as u64, 7);
                    (Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()), i)
                })
                .collect()
        };
        let build = |threads: usize| {
            let mut items = make();
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let tree = pool.install(|| KdTree::build(&mut items, |it| it.0));
            (items, tree)
        };
        let (items, tree) = build(2);
        let mut ids: Vec<usize> = items.iter().map(|it| it.1).collect();
        ids.sort_unstable();
        assert!(ids.iter().enumerate().all(|(i, &id)| i == id), "build lost or duplicated items");
        assert!(items.iter().zip(&tree.points).all(|(it, p)| it.0 == *p), "items and points disagree");
        // Every split item separates its range by its axis.
        fn check(tree: &KdTree, lo: usize, hi: usize) {
            if hi - lo <= 1 {
                return;
            }
            let mid = (lo + hi) / 2;
            let a = tree.axis[mid] as usize;
            let m = tree.points[mid][a];
            assert!(tree.points[lo..mid].iter().all(|p| p[a] <= m));
            assert!(tree.points[mid + 1..hi].iter().all(|p| p[a] >= m));
            check(tree, lo, mid);
            check(tree, mid + 1, hi);
        }
        check(&tree, 0, n);
        let (items_1, tree_1) = build(1);
        assert!(items == items_1 && tree.axis == tree_1.axis, "the tree depends on the thread count");
    }

    #[test]
    fn empty_and_degenerate_queries_find_nothing() {
        let mut none: Vec<Vec3> = Vec::new();
        let tree = KdTree::build(&mut none, |p| *p);
        let mut out = vec![Neighbour { d2: 0.0, index: 0 }];
        tree.nearest(Vec3::ZERO, 5, 1.0, |_| true, &mut out);
        assert!(out.is_empty());
        let mut same = vec![Vec3::ONE; 10];
        let tree = KdTree::build(&mut same, |p| *p);
        tree.nearest(Vec3::ONE, 3, f32::NAN, |_| true, &mut out);
        assert!(out.is_empty());
        tree.nearest(Vec3::ONE, 3, 1.0, |_| true, &mut out);
        assert_eq!(out.len(), 3);
    }
}
