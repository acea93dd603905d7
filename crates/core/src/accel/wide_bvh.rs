//! The pure-Rust backend: an 8-wide BVH with SIMD box tests and 4-wide watertight triangle
//! tests (`wide::f32x4`), in safe code. The box test runs in AVX when the CPU has AVX2/FMA
//! (detected at run time, so the binary stays portable and needs no `target-cpu`), else in
//! SSE2 as two halves; see [`lanes`].
//!
//! Method (the single-ray wide BVH of Embree; Wald et al., "Embree: A Kernel Framework for
//! Efficient CPU Ray Tracing", SIGGRAPH 2014):
//! * build: top-down binned SAH directly into an 8-ary tree, in parallel with rayon
//!   ([`build`]); leaves hold at most four triangles;
//! * nodes: 256 bytes (64-byte aligned), the eight child boxes in SoA (`lo/hi x axis x
//!   lane`) and eight child references (a high bit marks a leaf block). The inner children
//!   of a node are stored next to each other, and so are its leaf blocks;
//! * leaves: one [`Tri4`] block of four triangles' vertices in SoA, tested at once with the
//!   watertight test of Woop, Benthin and Wald (JCGT 2013), deciding exactly as the scalar
//!   test in `geometry/triangle.rs` does (see [`tri4`]);
//! * traversal: a stack with entry distances. The near and far planes of each axis are
//!   picked once per ray from the direction's signs (the ray octant), all eight children
//!   are tested at once, hit children are visited nearest first and stack entries farther
//!   than the current hit are skipped. Occlusion has its own traversal that stops at the
//!   first hit and does not sort;
//! * instruction set: the traversals are generic over [`lanes::Lanes8`] and
//!   `#[inline(always)]`; `intersect` and `occluded` run them inside `pulp`'s
//!   `V3::vectorize` (a function compiled for x86-64-v3) when `V3::try_new` found the
//!   features at build, so the whole traversal is compiled with AVX2 (and BMI, for the
//!   child-mask loops) without `unsafe` in this crate. Both instruction sets compute the
//!   same operations in the same order (no FMA), so hits are bit-identical either way
//!   (tested);
//! * robust slab test (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013): exit distances
//!   (and the ray's `t_max`) are padded by `1 + 2 gamma(3)` (the exit reciprocals are
//!   pre-multiplied by `1 + 2 gamma(5)`, which covers the extra rounding), so rounding never
//!   culls a box the ray touches, and entry distances are clamped to the ray's own `t_min`
//!   only. This keeps hits at `t` of 1e-4 and less (contact rays over a floor), which
//!   obvhs' CWBVH loses. A zero direction component is replaced by `±1e-30` (sign kept) so
//!   no slab distance is NaN;
//! * prefetch (`prefetcht0`, through `pulp`'s safe wrapper, so AVX path only): on entering
//!   a node, the line of its child references, which are read only after the box test
//!   (the test's loads fetch the other three lines); and when a node has several hit
//!   children, every line of each child pushed on the stack (node or leaf block), so
//!   those loads overlap the descent into the nearest child instead of starting when the
//!   child is popped.
//!
//! Parameters: `build::WIDTH` (8), `build::BINS` (32), `build::LEAF_SIZE` (4),
//! `stack::STACK` (64 inline stack entries; more spill to the heap).
//!
//! Camera and shadow rays are bound by the box test and gain most from AVX; diffuse bounce
//! rays are bound by the latency of the loads of nodes and leaf blocks (they visit about as
//! many nodes as camera rays but take much longer per ray), which the prefetching shortens
//! (measured against Embree: `docs/decisions/acceleration.md`).
//!
//! Tried and not kept (numbers in `docs/decisions/acceleration.md`):
//! * compressed nodes (each child plane 8 bits relative to the node box, per-axis origin
//!   and power-of-two scale, decoded to a float box checked at build to contain the child box,
//!   so the robust test stays as it is; 128 bytes, two lines): much slower for camera and
//!   shadow rays; for diffuse ones about as fast (a little faster with the decode as one
//!   FMA) and slower once prefetching is on. Halving the node saves no misses while the
//!   caches hold the tree's levels either way, and the decode lengthens every step of the
//!   dependent chain of loads.
//!   Embree's quantized nodes decode straight to slab distances, which is shorter but needs
//!   its own error bound;
//! * prefetching pushed children every 128 bytes only (relying on the adjacent-line
//!   prefetcher): no better;
//! * the node, leaf and centroid arrays in 2 MB pages (`memmap2` with `Advice::HugePage`,
//!   typed through `bytemuck`, no `unsafe`), as Embree `madvise`s its allocations into
//!   transparent huge pages while these `Vec`s get 4 KB pages: a small gain, not worth two
//!   dependencies; `GLIBC_TUNABLES=glibc.malloc.hugetlb=1` gives the same;
//! * a whole-crate `-C target-feature=+avx2,+fma` build: no faster than the run-time AVX
//!   dispatch.
//!
//! Plain `[f32; 8]` loops instead of explicit intrinsics were tried first: see [`lanes`].

mod build;
mod lanes;
mod stack;
mod tri4;

use glam::Vec3A;

use self::build::{Aabb, BuildNode, PrimRef, WIDTH};
use self::lanes::{Lanes8, Portable, Row, N};
use self::stack::Stack;
use self::tri4::{Shear4, Tri4};
use super::Accelerator;
use crate::geometry::{Geometry, Hit, Ray};

/// Marks a child reference as a leaf (the rest is the block index).
const LEAF: u32 = 1 << 31;
/// An unused child slot (its box is empty, so it is never entered).
const EMPTY: u32 = u32::MAX;
/// `gamma(n) = n u / (1 - n u)`, `u = 2^-24`: the relative error bound of `n` roundings.
const fn gamma(n: f32) -> f32 {
    n * (f32::EPSILON * 0.5) / (1.0 - n * (f32::EPSILON * 0.5))
}
/// `1 + 2 gamma(3)` (Ize 2013): a computed entry distance is within `1 + gamma(3)` of the
/// exact one (three roundings: subtraction, reciprocal, product), an exit distance too.
const EXIT_SCALE: f32 = 1.0 + 2.0 * gamma(3.0);
/// The exit-plane reciprocals are pre-multiplied by this instead of scaling every exit
/// distance: the extra rounding of that product needs `1 + 2 gamma(5)` (> `(1 + u)^3 /
/// (1 - u)^4`) for the test to stay conservative.
const EXIT_RCP_SCALE: f32 = 1.0 + 2.0 * gamma(5.0);

const EMPTY_NODE: Node = Node { bounds: [[Row([0.0; N]); 3]; 2], children: [EMPTY; WIDTH] };

#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    /// `bounds[0]` lower, `bounds[1]` upper corners; `[axis]` one lane per child.
    bounds: [[Row; 3]; 2],
    children: [u32; WIDTH],
}

pub struct WideBvh {
    nodes: Vec<Node>,
    blocks: Vec<Tri4>,
    /// AVX2/FMA when the CPU has them (detected once, at build): the ray queries then run
    /// in a function compiled for them, else in the portable SSE2 build.
    #[cfg(target_arch = "x86_64")]
    avx: Option<pulp::x86::V3>,
}

/// Per-ray constants of the slab test, in the lanes of instruction set `L`.
struct RayBoxes<L: Lanes8> {
    l: L,
    o: [L::V; 3],
    inv_d: [L::V; 3],
    /// `inv_d * EXIT_RCP_SCALE`, for the exit planes.
    inv_d_far: [L::V; 3],
    /// Per axis, 0 when the near plane is the lower one (direction >= 0), else 1.
    near: [usize; 3],
}

impl<L: Lanes8> RayBoxes<L> {
    #[inline(always)]
    fn new(l: L, ray: &Ray) -> Self {
        let d = ray.d.to_array();
        let mut inv_d = [0.0f32; 3];
        let mut near = [0usize; 3];
        for axis in 0..3 {
            let di = if d[axis].abs() < 1e-30 { 1e-30f32.copysign(d[axis]) } else { d[axis] };
            inv_d[axis] = 1.0 / di;
            near[axis] = usize::from(di < 0.0);
        }
        RayBoxes {
            l,
            o: [l.splat(ray.o.x), l.splat(ray.o.y), l.splat(ray.o.z)],
            inv_d: inv_d.map(|x| l.splat(x)),
            inv_d_far: inv_d.map(|x| l.splat(x * EXIT_RCP_SCALE)),
            near,
        }
    }

    /// Entry distances of the children and the mask of those the ray meets within
    /// `(t_min, t_max)`.
    #[inline(always)]
    fn test(&self, node: &Node, t_min: L::V, t_max: L::V) -> (L::V, u32) {
        let l = self.l;
        let [nx, ny, nz] = self.near;
        let b = &node.bounds;
        let slab =
            |row: &Row, axis: usize, inv: &[L::V; 3]| l.mul(l.sub(l.load(row), self.o[axis]), inv[axis]);
        let tnx = slab(&b[nx][0], 0, &self.inv_d);
        let tny = slab(&b[ny][1], 1, &self.inv_d);
        let tnz = slab(&b[nz][2], 2, &self.inv_d);
        let tfx = slab(&b[1 - nx][0], 0, &self.inv_d_far);
        let tfy = slab(&b[1 - ny][1], 1, &self.inv_d_far);
        let tfz = slab(&b[1 - nz][2], 2, &self.inv_d_far);
        let t_near = l.max(l.max(tnx, tny), l.max(tnz, t_min));
        let t_far = l.min(l.min(l.min(tfx, tfy), tfz), t_max);
        (t_near, l.le_mask(t_near, t_far))
    }
}

impl WideBvh {
    pub fn new(geometry: &Geometry) -> Self {
        use rayon::prelude::*;
        let mut refs: Vec<PrimRef> = (0..geometry.triangle_count() as u32)
            .into_par_iter()
            .map(|i| {
                let [a, b, c] = geometry.vertices(i).map(Vec3A::from);
                PrimRef { bb: Aabb { lo: a.min(b).min(c), hi: a.max(b).max(c) }, index: i }
            })
            .collect();
        let mut bvh = WideBvh {
            nodes: Vec::new(),
            blocks: Vec::new(),
            #[cfg(target_arch = "x86_64")]
            avx: pulp::x86::V3::try_new(),
        };
        if let Some((_, BuildNode::Inner(root))) = build::build(&mut refs) {
            bvh.nodes.reserve(refs.len() / 12 + 1);
            bvh.blocks.reserve(refs.len() / 3 + 1);
            bvh.nodes.push(EMPTY_NODE);
            bvh.flatten(&root, 0, &refs, geometry);
        }
        bvh
    }

    /// Fills node `index` with `children`, then appends its subtree. The inner children of
    /// a node are allocated next to each other, and so are its leaf blocks.
    fn flatten(
        &mut self,
        children: &[(Aabb, BuildNode)],
        index: usize,
        refs: &[PrimRef],
        geometry: &Geometry,
    ) {
        let mut lo = [[f32::INFINITY; WIDTH]; 3];
        let mut hi = [[f32::NEG_INFINITY; WIDTH]; 3];
        let mut refs_out = [EMPTY; WIDTH];
        let mut inner = Vec::new();
        for (lane, (bb, child)) in children.iter().enumerate() {
            for axis in 0..3 {
                lo[axis][lane] = bb.lo[axis];
                hi[axis][lane] = bb.hi[axis];
            }
            refs_out[lane] = match child {
                BuildNode::Leaf { start, len } => {
                    let tris =
                        refs[*start..start + len].iter().map(|r| (r.index, geometry.vertices(r.index)));
                    self.blocks.push(Tri4::pack(tris));
                    LEAF | (self.blocks.len() - 1) as u32
                }
                BuildNode::Inner(grandchildren) => {
                    self.nodes.push(EMPTY_NODE);
                    inner.push((self.nodes.len() - 1, grandchildren));
                    (self.nodes.len() - 1) as u32
                }
            };
        }
        self.nodes[index] = Node { bounds: [lo.map(Row), hi.map(Row)], children: refs_out };
        for (slot, grandchildren) in inner {
            self.flatten(grandchildren, slot, refs, geometry);
        }
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    pub fn block_count(&self) -> usize {
        self.blocks.len()
    }
}

/// The most 64-byte cache lines a `T` can touch (a 256-byte node four, a 160-byte,
/// 32-byte aligned leaf block three), counted from the line of its first byte.
const fn lines_spanned<T>() -> usize {
    let align = if std::mem::align_of::<T>() < 64 { std::mem::align_of::<T>() } else { 64 };
    (64 - align + std::mem::size_of::<T>()).div_ceil(64)
}

/// The traversals, generic over the instruction set of the box test and
/// `#[inline(always)]` so that each is compiled whole inside the dispatching function.
impl WideBvh {
    /// Starts loading the node or leaf block `child` refers to.
    #[inline(always)]
    fn prefetch<L: Lanes8>(&self, l: L, child: u32) {
        if child & LEAF == 0 {
            l.prefetch(self.nodes.as_ptr().wrapping_add(child as usize).cast(), lines_spanned::<Node>());
        } else {
            let block = (child & !LEAF) as usize;
            l.prefetch(self.blocks.as_ptr().wrapping_add(block).cast(), lines_spanned::<Tri4>());
        }
    }

    #[inline(always)]
    fn closest<L: Lanes8>(&self, l: L, ray: &Ray) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let boxes = RayBoxes::new(l, ray);
        let shear = Shear4::new(ray);
        let t_min = l.splat(ray.t_min);
        let mut t_best = ray.t_max;
        // Boxes are tested against `t_best` padded like an exit distance.
        let mut t_box = l.splat(t_best * EXIT_SCALE);
        let mut best: Option<(u32, usize, f32, f32)> = None; // block, lane, b1, b2
        let mut stack = Stack::new();
        stack.push(0, ray.t_min);
        'pop: while let Some((mut cur, t_entry)) = stack.pop() {
            if t_entry > t_best * EXIT_SCALE {
                continue;
            }
            // Descend through inner nodes, keeping the nearest hit child.
            while cur & LEAF == 0 {
                let node = &self.nodes[cur as usize];
                // The child references are read only after the box test: start their line now.
                l.prefetch(node.children.as_ptr().cast(), 1);
                let (t_near, mut mask) = boxes.test(node, t_min, t_box);
                if mask == 0 {
                    continue 'pop;
                }
                let t_near = l.to_array(t_near);
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    cur = node.children[first];
                    continue;
                }
                let second = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    let (near, far) =
                        if t_near[first] <= t_near[second] { (first, second) } else { (second, first) };
                    self.prefetch(l, node.children[far]);
                    stack.push(node.children[far], t_near[far]);
                    cur = node.children[near];
                    continue;
                }
                // Three or more: sort by entry distance, push all but the nearest far to near.
                let mut hits = [(0u32, 0.0f32); WIDTH];
                hits[0] = (node.children[first], t_near[first]);
                hits[1] = (node.children[second], t_near[second]);
                let mut n = 2;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    hits[n] = (node.children[lane], t_near[lane]);
                    n += 1;
                }
                let hits = &mut hits[..n];
                // Descending insertion sort (at most `WIDTH` entries).
                for i in 1..n {
                    let mut j = i;
                    while j > 0 && hits[j - 1].1 < hits[j].1 {
                        hits.swap(j - 1, j);
                        j -= 1;
                    }
                }
                for &(child, t) in &hits[..n - 1] {
                    self.prefetch(l, child);
                    stack.push(child, t);
                }
                cur = hits[n - 1].0;
            }
            let block = cur & !LEAF;
            if let Some((lane, t, b1, b2)) = shear.closest(&self.blocks[block as usize], ray.t_min, t_best) {
                t_best = t;
                t_box = l.splat(t * EXIT_SCALE);
                best = Some((block, lane, b1, b2));
            }
        }
        best.map(|(block, lane, b1, b2)| Hit {
            t: t_best,
            prim: self.blocks[block as usize].prim[lane],
            b1,
            b2,
        })
    }

    #[inline(always)]
    fn occluded_in<L: Lanes8>(&self, l: L, ray: &Ray) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let boxes = RayBoxes::new(l, ray);
        let shear = Shear4::new(ray);
        let (t_min, t_max) = (l.splat(ray.t_min), l.splat(ray.t_max * EXIT_SCALE));
        let mut stack = Stack::new();
        stack.push(0, ray.t_min);
        'pop: while let Some((mut cur, _)) = stack.pop() {
            while cur & LEAF == 0 {
                let node = &self.nodes[cur as usize];
                l.prefetch(node.children.as_ptr().cast(), 1);
                let (_, mut mask) = boxes.test(node, t_min, t_max);
                if mask == 0 {
                    continue 'pop;
                }
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    self.prefetch(l, node.children[lane]);
                    stack.push(node.children[lane], 0.0);
                }
                cur = node.children[first];
            }
            if shear.any(&self.blocks[(cur & !LEAF) as usize], ray.t_min, ray.t_max) {
                return true;
            }
        }
        false
    }
}

impl Accelerator for WideBvh {
    fn name(&self) -> &'static str {
        "bvh"
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = self.avx {
            return v3.vectorize(|| self.closest(lanes::Avx(v3), ray));
        }
        self.closest(Portable, ray)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = self.avx {
            return v3.vectorize(|| self.occluded_in(lanes::Avx(v3), ray));
        }
        self.occluded_in(Portable, ray)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn empty_geometry_builds_and_misses() {
        let accel = WideBvh::new(&Geometry::default());
        assert!(accel.intersect(&Ray::new(Vec3::ZERO, Vec3::X)).is_none());
        assert!(!accel.occluded(&Ray::new(Vec3::ZERO, Vec3::X)));
    }

    #[test]
    fn single_triangle_hit_matches_the_contract() {
        let mut g = Geometry::default();
        g.append(&[Vec3::ZERO, Vec3::X, Vec3::Y], &[], &[], &[[0, 1, 2]]);
        let accel = WideBvh::new(&g);
        let hit = accel.intersect(&Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z)).unwrap();
        assert_eq!(hit.prim, 0);
        assert!((hit.t - 1.0).abs() < 1e-6);
        assert!((hit.b1 - 0.25).abs() < 1e-6 && (hit.b2 - 0.5).abs() < 1e-6);
        assert!(accel.intersect(&Ray::new(Vec3::new(0.25, 0.5, -1.0), Vec3::Z)).is_some());
        let o = Vec3::new(0.25, 0.25, 1.0);
        assert!(accel.intersect(&Ray::segment(o, -Vec3::Z, 0.5)).is_none());
        assert!(!accel.occluded(&Ray::segment(o, -Vec3::Z, 1.0)));
        assert!(accel.occluded(&Ray::segment(o, -Vec3::Z, 1.001)));
        // A flat (zero-thickness) box hit from 1e-6 above, straight down (-0.0 in x, z).
        let down = Ray::new(Vec3::new(0.25, 0.25, 1e-6), Vec3::new(-0.0, -0.0, -1.0));
        assert!((accel.intersect(&down).unwrap().t - 1e-6).abs() < 1e-9);
    }

    /// The AVX traversal (when this CPU has it) and the portable one return the same hits,
    /// bit for bit, on a random soup with rays of every kind of direction (axis-parallel
    /// ones too, whose zero components take the `±1e-30` path) and short segments.
    #[test]
    fn instruction_sets_give_identical_hits() {
        use crate::sampling::warp::square_to_uniform_sphere;
        use crate::sampling::Sampler;
        let mut s = Sampler::for_domain(12, 0, 1);
        let mut pos = Vec::new();
        for _ in 0..3000 {
            let c = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - 2.0;
            for _ in 0..3 {
                pos.push(c + square_to_uniform_sphere(s.next_2d()) * 0.15);
            }
        }
        let tris: Vec<[u32; 3]> = (0..3000u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        let mut g = Geometry::default();
        g.append(&pos, &[], &[], &tris);
        let bvh = WideBvh::new(&g);
        let mut hits = 0;
        for k in 0..20_000u64 {
            let mut s = Sampler::for_domain(13, k, 1);
            let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 5.0 - 2.5;
            let mut d = square_to_uniform_sphere(s.next_2d());
            match k % 4 {
                0 => d.x = 0.0,
                1 => d = Vec3::new(0.0, -0.0, d.z.signum()),
                _ => {}
            }
            let ray = if k % 3 == 0 { Ray::segment(o, d, 0.5) } else { Ray::new(o, d) };
            let hit = bvh.intersect(&ray);
            hits += usize::from(hit.is_some());
            assert_eq!(bvh.closest(Portable, &ray), hit, "ray {k}");
            assert_eq!(bvh.occluded_in(Portable, &ray), bvh.occluded(&ray), "ray {k}");
        }
        assert!(hits > 1000, "{hits} hits");
    }

    /// The edge-leak probe of `embree.rs` (which only runs when Embree is linked): rays
    /// aimed exactly at shared vertices and edges of a tilted, jittered grid all cross it,
    /// so a watertight backend hits every one. This backend must leak none, and match the
    /// brute-force oracle's distance.
    #[test]
    fn does_not_leak_through_shared_edges() {
        use crate::accel::brute::BruteForce;
        use crate::sampling::Sampler;
        let n = 32u32;
        let mut pos = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let mut s = Sampler::for_domain(10, (i * (n + 1) + j) as u64, 5);
                let x = (i as f32 + 0.6 * s.next_1d() - 0.3) / n as f32 * 10.0 - 5.0;
                let z = (j as f32 + 0.6 * s.next_1d() - 0.3) / n as f32 * 10.0 - 5.0;
                pos.push(Vec3::new(x, 0.2 * x + 0.1 * z, z));
            }
        }
        let mut tris = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let k = i * (n + 1) + j;
                tris.push([k, k + 1, k + n + 2]);
                tris.push([k, k + n + 2, k + n + 1]);
            }
        }
        let mut g = Geometry::default();
        g.append(&pos, &[], &[], &tris);
        let vertex = |i: u32, j: u32| pos[(i * (n + 1) + j) as usize];
        let (bvh, brute) = (WideBvh::new(&g), BruteForce::new(&g));
        let mut leaks = [0usize; 2];
        for k in 0..40_000u64 {
            let mut s = Sampler::for_domain(11, k, 5);
            let i = 1 + (s.next_1d() * (n - 2) as f32) as u32;
            let j = 1 + (s.next_1d() * (n - 2) as f32) as u32;
            let a = vertex(i, j);
            let t = s.next_1d();
            let target = match k % 8 {
                0 | 2 => a,
                1 | 3 => a.lerp(vertex(i + 1, j), t),
                4 | 6 => a.lerp(vertex(i, j + 1), t),
                _ => a.lerp(vertex(i + 1, j + 1), t),
            };
            let (x, z) = (s.next_1d() * 8.0 - 4.0, s.next_1d() * 8.0 - 4.0);
            let o = Vec3::new(x, 0.2 * x + 0.1 * z + 1.0 + 3.0 * s.next_1d(), z);
            let ray = Ray::new(o, (target - o).normalize());
            let hit = bvh.intersect(&ray);
            // The portable build decides exactly as the dispatched one.
            assert_eq!(bvh.closest(Portable, &ray), hit, "ray {k}");
            if hit.is_none() || !bvh.occluded(&ray) {
                leaks[(k % 2) as usize] += 1;
            }
            let expected = brute.intersect(&ray);
            // Triangles meeting at the aimed point give t a few ulps apart.
            let (t, e) = (hit.map_or(-1.0, |h| h.t), expected.map_or(-1.0, |h| h.t));
            assert!((t - e).abs() <= 1e-5 * e.abs(), "ray {k}: {t} vs oracle {e}");
        }
        assert_eq!(leaks, [0, 0], "[vertex, edge] leaks");
    }
}
