//! The interface every rendering method implements.

use crate::render::{Cancel, ProgressSink, RenderOutcome, RenderSettings};
use crate::scene::Scene;

/// A whole-image rendering method.
pub trait Integrator: Sync {
    fn name(&self) -> &'static str;
    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> RenderOutcome;
}
