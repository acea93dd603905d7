//! The interface every rendering method implements.

use crate::cache_file::CacheFileError;
use crate::render::{Cancel, ProgressSink, RenderOutcome, RenderSettings};
use crate::scene::Scene;

/// A whole-image rendering method. Its render fails only on the files it was given
/// (`files::CacheFiles`): one that cannot be read or written, or not made for this scene.
pub trait Integrator: Sync {
    fn name(&self) -> &'static str;
    fn render(
        &self,
        scene: &Scene,
        settings: &RenderSettings,
        progress: &dyn ProgressSink,
        cancel: &Cancel,
    ) -> Result<RenderOutcome, CacheFileError>;
}
