//! The eight-lane operations of the slab test (one lane per child of a node), once per
//! instruction set, so the traversal is written once and compiled twice:
//! * [`Portable`]: `wide::f32x8`, which in the portable build (no `target-cpu`) is two SSE
//!   halves;
//! * [`Avx`]: one AVX register, through `pulp`'s `V3` token, whose methods are safe because
//!   holding the token proves the CPU has AVX2/FMA. [`super::WideBvh`] runs the traversal
//!   inside `V3::vectorize`, a function compiled with those features, into which it is
//!   inlined (every operation here is `#[inline(always)]`).
//!
//! Why not plain `[f32; 8]` loops: LLVM's SLP vectorizer turned them into a mix of scalar
//! inserts and misaligned 4-lane loads (seen in the disassembly), slower than either.
//!
//! Besides the arithmetic, [`Lanes8::prefetch`] issues cache hints: `prefetcht0` in the AVX
//! set (pulp's wrapper is safe: a hint never reads memory), nothing in the portable one.
//!
//! Exactness: both sets compute `(plane - origin) * reciprocal` (no FMA) and the SSE/AVX
//! `min`/`max` (the second operand when either is NaN), so the two builds decide every
//! box bit for bit alike.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::{__m256, _CMP_LE_OQ, _MM_HINT_T0};

use wide::{f32x8, CmpLe};

/// Lanes per node.
pub(super) const N: usize = 8;

/// One 32-byte row of a node's boxes (one plane of one axis for every child).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub(super) struct Row(pub [f32; N]);

/// An instruction set's eight-lane vector and the operations the slab test uses.
pub(super) trait Lanes8: Copy {
    type V: Copy;
    fn load(self, row: &Row) -> Self::V;
    fn splat(self, x: f32) -> Self::V;
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    /// `if a < b { a } else { b }` per lane.
    fn min(self, a: Self::V, b: Self::V) -> Self::V;
    /// `if a > b { a } else { b }` per lane.
    fn max(self, a: Self::V, b: Self::V) -> Self::V;
    /// Bit `i` set where lane `i` of `a` is `<=` that of `b` (false for NaN).
    fn le_mask(self, a: Self::V, b: Self::V) -> u32;
    fn to_array(self, v: Self::V) -> [f32; N];
    /// Hints that the cache lines of `p`, `p + 64`, ..., `p + 64 (lines - 1)` will be read
    /// soon (a no-op where the instruction set has no prefetch). The addresses are only
    /// hints, never read, so any value is fine (`wrapping_add` keeps this safe code).
    fn prefetch(self, p: *const u8, lines: usize);
}

/// `wide::f32x8`, whatever the build's target features are.
#[derive(Clone, Copy, Debug)]
pub(super) struct Portable;

impl Lanes8 for Portable {
    type V = f32x8;
    #[inline(always)]
    fn load(self, row: &Row) -> f32x8 {
        f32x8::from(row.0)
    }
    #[inline(always)]
    fn splat(self, x: f32) -> f32x8 {
        f32x8::splat(x)
    }
    #[inline(always)]
    fn sub(self, a: f32x8, b: f32x8) -> f32x8 {
        a - b
    }
    #[inline(always)]
    fn mul(self, a: f32x8, b: f32x8) -> f32x8 {
        a * b
    }
    #[inline(always)]
    fn min(self, a: f32x8, b: f32x8) -> f32x8 {
        a.fast_min(b)
    }
    #[inline(always)]
    fn max(self, a: f32x8, b: f32x8) -> f32x8 {
        a.fast_max(b)
    }
    #[inline(always)]
    fn le_mask(self, a: f32x8, b: f32x8) -> u32 {
        a.cmp_le(b).move_mask() as u32
    }
    #[inline(always)]
    fn to_array(self, v: f32x8) -> [f32; N] {
        v.to_array()
    }
    /// None: `std`'s `_mm_prefetch` needs `unsafe` outside a function compiled with the
    /// feature, and this path only runs on CPUs older than AVX2.
    #[inline(always)]
    fn prefetch(self, _: *const u8, _: usize) {}
}

/// AVX through `pulp`'s x86-64-v3 token.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub(super) struct Avx(pub pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
impl Lanes8 for Avx {
    type V = __m256;
    #[inline(always)]
    fn load(self, row: &Row) -> __m256 {
        pulp::bytemuck::cast(row.0)
    }
    #[inline(always)]
    fn splat(self, x: f32) -> __m256 {
        self.0.avx._mm256_set1_ps(x)
    }
    #[inline(always)]
    fn sub(self, a: __m256, b: __m256) -> __m256 {
        self.0.avx._mm256_sub_ps(a, b)
    }
    #[inline(always)]
    fn mul(self, a: __m256, b: __m256) -> __m256 {
        self.0.avx._mm256_mul_ps(a, b)
    }
    #[inline(always)]
    fn min(self, a: __m256, b: __m256) -> __m256 {
        self.0.avx._mm256_min_ps(a, b)
    }
    #[inline(always)]
    fn max(self, a: __m256, b: __m256) -> __m256 {
        self.0.avx._mm256_max_ps(a, b)
    }
    #[inline(always)]
    fn le_mask(self, a: __m256, b: __m256) -> u32 {
        self.0.avx._mm256_movemask_ps(self.0.avx._mm256_cmp_ps::<_CMP_LE_OQ>(a, b)) as u32
    }
    #[inline(always)]
    fn to_array(self, v: __m256) -> [f32; N] {
        pulp::bytemuck::cast(v)
    }
    #[inline(always)]
    fn prefetch(self, p: *const u8, lines: usize) {
        for line in 0..lines {
            self.0.sse._mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line).cast());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both instruction sets give the same bits, NaNs and signed zeros included.
    #[test]
    fn instruction_sets_agree() {
        fn ops<L: Lanes8>(l: L, a: &Row, b: &Row) -> ([[u32; N]; 4], u32) {
            let (x, y) = (l.load(a), l.load(b));
            let bits = |v| l.to_array(v).map(f32::to_bits);
            ([bits(l.sub(x, y)), bits(l.mul(x, y)), bits(l.min(x, y)), bits(l.max(x, y))], l.le_mask(x, y))
        }
        let a = Row([1.0, f32::NAN, 3.0, -0.0, 0.0, f32::INFINITY, -1.0, 2.0]);
        let b = Row([2.0, 5.0, f32::NAN, 0.0, -0.0, 1.0, -2.0, 2.0]);
        let portable = ops(Portable, &a, &b);
        let bits = |x: [f32; N]| x.map(f32::to_bits);
        // The second operand whenever the comparison is false (NaN, equal, signed zeros).
        assert_eq!(portable.0[3], bits([2.0, 5.0, f32::NAN, 0.0, -0.0, f32::INFINITY, -1.0, 2.0]));
        assert_eq!(portable.0[2], bits([1.0, 5.0, f32::NAN, 0.0, -0.0, 1.0, -2.0, 2.0]));
        assert_eq!(portable.1, 0b1001_1001);
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            let avx = v3.vectorize(|| ops(Avx(v3), &a, &b));
            assert_eq!(avx, portable);
        }
    }
}
