//! What a tile counts while it renders: the rays every method traces, and each method's
//! own tally (a type of the method's, merged in tile order like the pixels).

/// Rays traced, kept per tile and summed in tile order.
#[derive(Clone, Copy, Debug, Default)]
pub struct RayCounters {
    /// Camera, bounce and gather rays.
    pub rays: u64,
    /// Shadow rays of next-event estimation.
    pub shadow_rays: u64,
}

impl RayCounters {
    pub fn merge(&mut self, other: &RayCounters) {
        self.rays += other.rays;
        self.shadow_rays += other.shadow_rays;
    }

    /// Every ray, shadow rays included.
    pub fn total(&self) -> u64 {
        self.rays + self.shadow_rays
    }
}

/// A method's own per-tile counts; tiles' tallies are merged in tile order.
pub trait Tally: Default + Send {
    fn merge(&mut self, other: &Self);
}

/// The tally of a method that counts nothing beyond rays.
impl Tally for () {
    fn merge(&mut self, _: &()) {}
}
