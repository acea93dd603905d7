//! The records' spatial index: an octree in pbrt-v2's manner (`core/octree.h`), which
//! takes insertions while the first pass runs. A record's box (centre ± radius) is
//! stored in every node it overlaps at the first depth whose nodes are smaller than the
//! box, so the records that may contain a point x are exactly those stored along the one
//! path from the root to the leaf holding x. Each record sits at a single depth, so it is
//! met at most once on that path.
//!
//! Visits follow the path from the root down and each node's items in insertion order:
//! the same insertions give the same traversal, hence bit-identical sums. A radius that
//! shrinks after insertion (neighbour clamping) leaves the record in nodes for its old
//! box, which only costs a distance test.

use glam::Vec3;

/// Nodes at this depth store whatever reaches them.
const MAX_DEPTH: u32 = 24;
/// The root cube's margin around the box it must cover, relative to its size.
const ROOT_MARGIN: f32 = 1e-3;

#[derive(Clone, Debug, Default)]
struct Node {
    /// Child node indices by octant (bit 0: +x, bit 1: +y, bit 2: +z); 0 = none (the root
    /// is never a child).
    children: [u32; 8],
    items: Vec<u32>,
}

#[derive(Clone, Debug)]
pub struct Octree {
    centre: Vec3,
    half: f32,
    nodes: Vec<Node>,
}

impl Octree {
    /// An empty tree whose root cube covers the box [lo, hi] (with a small margin).
    pub fn new(lo: Vec3, hi: Vec3) -> Self {
        let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
            (lo, hi)
        } else {
            (Vec3::splat(-1.0), Vec3::splat(1.0))
        };
        let centre = (lo + hi) * 0.5;
        let extent = (hi - lo).max_element().max(1e-6);
        let half = 0.5 * extent * (1.0 + ROOT_MARGIN) + 1e-6 * (1.0 + centre.abs().max_element());
        Octree { centre, half, nodes: vec![Node::default()] }
    }

    /// Stores `item` for the box `centre` ± `radius`.
    pub fn insert(&mut self, item: u32, centre: Vec3, radius: f32) {
        let (lo, hi) = (centre - Vec3::splat(radius), centre + Vec3::splat(radius));
        if !overlaps(self.centre, self.half, lo, hi) {
            self.nodes[0].items.push(item);
            return;
        }
        self.insert_at(0, self.centre, self.half, 0, item, lo, hi, radius);
    }

    #[allow(clippy::too_many_arguments)]
    fn insert_at(&mut self, node: usize, c: Vec3, h: f32, depth: u32, item: u32, lo: Vec3, hi: Vec3, r: f32) {
        if h < r || depth >= MAX_DEPTH {
            self.nodes[node].items.push(item);
            return;
        }
        let q = 0.5 * h;
        for octant in 0..8 {
            let cc = child_centre(c, q, octant);
            if !overlaps(cc, q, lo, hi) {
                continue;
            }
            let child = match self.nodes[node].children[octant] {
                0 => {
                    self.nodes.push(Node::default());
                    let id = (self.nodes.len() - 1) as u32;
                    self.nodes[node].children[octant] = id;
                    id
                }
                id => id,
            };
            self.insert_at(child as usize, cc, q, depth + 1, item, lo, hi, r);
        }
    }

    /// Calls `visit` for every item whose box may contain `x`, each at most once, root
    /// first.
    pub fn for_each_at(&self, x: Vec3, mut visit: impl FnMut(u32)) {
        let (mut node, mut c, mut h) = (0usize, self.centre, self.half);
        loop {
            for &item in &self.nodes[node].items {
                visit(item);
            }
            let octant = octant_of(c, x);
            let child = self.nodes[node].children[octant];
            if child == 0 {
                return;
            }
            h *= 0.5;
            c = child_centre(c, h, octant);
            node = child as usize;
        }
    }

    /// Every item whose box may overlap [lo, hi], ascending and without repeats.
    pub fn overlapping(&self, lo: Vec3, hi: Vec3) -> Vec<u32> {
        let mut out = Vec::new();
        let mut stack = vec![(0usize, self.centre, self.half)];
        while let Some((node, c, h)) = stack.pop() {
            out.extend_from_slice(&self.nodes[node].items);
            let q = 0.5 * h;
            for octant in 0..8 {
                let child = self.nodes[node].children[octant];
                if child != 0 {
                    let cc = child_centre(c, q, octant);
                    if overlaps(cc, q, lo, hi) {
                        stack.push((child as usize, cc, q));
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Nodes allocated (for statistics).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

#[inline]
fn child_centre(c: Vec3, q: f32, octant: usize) -> Vec3 {
    let s = |bit: usize| if octant & bit != 0 { q } else { -q };
    c + Vec3::new(s(1), s(2), s(4))
}

#[inline]
fn octant_of(c: Vec3, x: Vec3) -> usize {
    (x.x >= c.x) as usize | ((x.y >= c.y) as usize) << 1 | ((x.z >= c.z) as usize) << 2
}

#[inline]
fn overlaps(c: Vec3, h: f32, lo: Vec3, hi: Vec3) -> bool {
    (c - Vec3::splat(h)).cmple(hi).all() && (c + Vec3::splat(h)).cmpge(lo).all()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Sampler;

    fn spheres(count: u64) -> Vec<(Vec3, f32)> {
        (0..count)
            .map(|i| {
                let mut s = Sampler::for_domain(11, i, 3);
                let p = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d() * 0.2);
                // Radii over two orders of magnitude, as records have.
                (p, 0.002 * 100f32.powf(s.next_1d()))
            })
            .collect()
    }

    #[test]
    fn point_queries_find_every_containing_sphere_once() {
        let items = spheres(3000);
        let mut tree = Octree::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.2));
        for (i, (p, r)) in items.iter().enumerate() {
            tree.insert(i as u32, *p, *r);
        }
        let mut visited = 0usize;
        for j in 0..300 {
            let mut s = Sampler::for_domain(12, j, 3);
            let x = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d() * 0.2);
            let mut found = Vec::new();
            tree.for_each_at(x, |i| found.push(i));
            visited += found.len();
            let mut unique = found.clone();
            unique.sort_unstable();
            unique.dedup();
            assert_eq!(unique.len(), found.len(), "an item was visited twice");
            let inside: Vec<u32> = found
                .iter()
                .copied()
                .filter(|&i| (items[i as usize].0 - x).length() < items[i as usize].1)
                .collect();
            let brute: Vec<u32> = (0..items.len() as u32)
                .filter(|&i| (items[i as usize].0 - x).length() < items[i as usize].1)
                .collect();
            let mut inside_sorted = inside.clone();
            inside_sorted.sort_unstable();
            assert_eq!(inside_sorted, brute, "query {j}");
        }
        // The query looks at a small part of the records.
        assert!(visited < 300 * items.len() / 20, "visited {visited}");
    }

    #[test]
    fn box_queries_find_every_overlapping_sphere() {
        let items = spheres(2000);
        let mut tree = Octree::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.2));
        for (i, (p, r)) in items.iter().enumerate() {
            tree.insert(i as u32, *p, *r);
        }
        for j in 0..50 {
            let mut s = Sampler::for_domain(13, j, 3);
            let c = Vec3::new(s.next_1d(), s.next_1d(), 0.1);
            let r = 0.05 * s.next_1d();
            let found = tree.overlapping(c - Vec3::splat(r), c + Vec3::splat(r));
            assert!(found.windows(2).all(|w| w[0] < w[1]));
            for (i, (p, ri)) in items.iter().enumerate() {
                if (*p - c).length() < r + ri {
                    assert!(found.binary_search(&(i as u32)).is_ok(), "query {j} missed {i}");
                }
            }
        }
    }

    #[test]
    fn points_outside_the_root_and_degenerate_boxes_are_safe() {
        let mut tree = Octree::new(Vec3::ZERO, Vec3::ZERO);
        tree.insert(0, Vec3::ZERO, 0.5);
        tree.insert(1, Vec3::splat(10.0), 0.1);
        let mut found = Vec::new();
        tree.for_each_at(Vec3::splat(10.0), |i| found.push(i));
        assert!(found.contains(&1));
        let mut bad = Octree::new(Vec3::splat(f32::NAN), Vec3::ONE);
        bad.insert(0, Vec3::ZERO, 0.1);
        let mut found = Vec::new();
        bad.for_each_at(Vec3::ZERO, |i| found.push(i));
        assert_eq!(found, vec![0]);
    }
}
