//! What a render counts: the rays every method traces, each method's own per-tile tally
//! (a type of the method's, merged in tile order like the pixels), and each method's
//! counts for its statistics (a type of the method's too).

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

/// A method's counts for its statistics (photons stored, far-field samples, records, …),
/// in a type of the method's own.
pub trait MethodCounts: std::fmt::Debug + Send + Sync {
    /// Every count that applies to this render, by name (the keys of `--stats`' `counts`).
    fn entries(&self) -> Vec<(&'static str, f64)>;
    /// The counts as their own type, for `downcast_ref`.
    fn as_any(&self) -> &dyn std::any::Any;
}

/// The counts of a method that has none (`path`, `direct`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoCounts;

impl MethodCounts for NoCounts {
    fn entries(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// Collects a counts struct's fields for [`MethodCounts::entries`]: numbers always, and
/// optional ones only where the render has them.
#[derive(Default)]
pub struct Entries(Vec<(&'static str, f64)>);

impl Entries {
    pub fn new() -> Self {
        Entries(Vec::new())
    }
    pub fn number(mut self, name: &'static str, value: impl Into<f64>) -> Self {
        self.0.push((name, value.into()));
        self
    }
    pub fn count(self, name: &'static str, value: u64) -> Self {
        self.number(name, value as f64)
    }
    pub fn optional(mut self, name: &'static str, value: Option<impl Into<f64>>) -> Self {
        if let Some(v) = value {
            self.0.push((name, v.into()));
        }
        self
    }
    pub fn optional_count(self, name: &'static str, value: Option<u64>) -> Self {
        self.optional(name, value.map(|v| v as f64))
    }
    pub fn done(self) -> Vec<(&'static str, f64)> {
        self.0
    }
}
