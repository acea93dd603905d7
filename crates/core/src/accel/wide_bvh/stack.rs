//! The traversal stack of [`super::WideBvh`]: `(child reference, entry distance)` pairs,
//! `STACK` of them inline (no allocation per ray), the rest on the heap.

/// Entries kept inline; deeper stacks (possible only on degenerate trees) spill to the
/// heap.
pub(super) const STACK: usize = 64;

/// A traversal stack of `(child reference, entry distance)`: `STACK` entries inline,
/// the rest on the heap.
pub(super) struct Stack {
    items: [(u32, f32); STACK],
    len: usize,
    spill: Vec<(u32, f32)>,
}

impl Stack {
    #[inline(always)]
    pub fn new() -> Self {
        Stack { items: [(0, 0.0); STACK], len: 0, spill: Vec::new() }
    }

    #[inline(always)]
    pub fn push(&mut self, child: u32, t: f32) {
        if self.len < STACK {
            self.items[self.len] = (child, t);
            self.len += 1;
        } else {
            self.spill.push((child, t));
        }
    }

    #[inline(always)]
    pub fn pop(&mut self) -> Option<(u32, f32)> {
        if self.len == STACK {
            if let Some(item) = self.spill.pop() {
                return Some(item);
            }
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.items[self.len])
    }
}
