//! The shared image driver: tiles in parallel (rayon), samples in waves of 1, 1, 2, 4, …
//! up to `MAX_WAVE` samples per pixel. A wave is committed to the film only when every
//! tile finished it, so a cancelled or timed-out render ends on a wave boundary with the
//! same sample count in every pixel. Tiles are merged in a fixed order and every random
//! number is keyed by (pixel, sample, dimension, seed): the image does not depend on the
//! number of threads.

pub mod component;
pub mod counters;
pub mod estimator;
pub mod phases;

pub use component::Component;
pub use counters::{Entries, MethodCounts, NoCounts, RayCounters, Tally};
pub use estimator::{PixelEstimator, NO_PIXEL};
pub use phases::{CacheEntries, CacheReport, PhaseReport, PhotonMapReport, Source};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec2;
use rayon::prelude::*;

use crate::film::{Film, PixelSums};
use crate::sampling::Sampler;
use crate::scene::Scene;

/// Samples per pixel in the largest wave; bounds how much work a cancel discards.
pub const MAX_WAVE: u32 = 16;

#[derive(Clone, Debug)]
pub struct RenderSettings {
    pub spp: u32,
    pub seed: u64,
    pub tile_size: u32,
    pub time_limit: Option<Duration>,
    /// The light paths the image holds (`component`); preprocessing does not depend on it.
    pub component: Component,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings { spp: 16, seed: 0, tile_size: 16, time_limit: None, component: Component::All }
    }
}

/// Where progress goes (a terminal bar, log lines, or nowhere). Units are pixel samples.
pub trait ProgressSink: Sync {
    fn begin(&self, phase: &str, total: u64);
    fn advance(&self, amount: u64);
    fn end(&self);
}

/// A sink that shows nothing.
pub struct NoProgress;

impl ProgressSink for NoProgress {
    fn begin(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn end(&self) {}
}

/// A shared flag that asks a render to stop at the next wave boundary (Ctrl-C).
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A finished (possibly partial) render.
#[derive(Debug)]
pub struct RenderOutcome {
    pub film: Film,
    /// Samples per pixel in the film (equal in every pixel).
    pub spp_done: u32,
    /// Ended before `spp` by cancel or time limit.
    pub stopped_early: bool,
    pub counters: RayCounters,
    /// Seconds per named phase, in order.
    pub phases: Vec<(String, f64)>,
    /// Names of the film's method-specific layers in use (`PixelSample::aux`), in order;
    /// empty when the method writes none.
    pub aux_names: Vec<String>,
    /// Further whole-image layers the method made (e.g. where its cache samples are).
    pub extra_layers: Vec<(String, crate::image::Image)>,
    /// The method's counts for statistics (photons stored, cache samples, …), typed by the
    /// method: `counts.as_any().downcast_ref::<DecompCounts>()`.
    pub counts: Box<dyn MethodCounts>,
    /// Where the photon map came from and whether it was saved (methods that read one).
    pub photon_map: Option<PhotonMapReport>,
    /// The same for the method's cache (`decomp`, `irrcache`).
    pub cache: Option<CacheReport>,
}

impl RenderOutcome {
    /// One of the method's counts by name, if this render has it.
    pub fn count(&self, name: &str) -> Option<f64> {
        self.counts.entries().into_iter().find(|(k, _)| *k == name).map(|(_, v)| v)
    }
}

struct Tile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

fn tiles(width: u32, height: u32, size: u32) -> Vec<Tile> {
    let size = size.max(1);
    let mut out = Vec::new();
    for y0 in (0..height).step_by(size as usize) {
        for x0 in (0..width).step_by(size as usize) {
            out.push(Tile { x0, y0, x1: (x0 + size).min(width), y1: (y0 + size).min(height) });
        }
    }
    out
}

/// Wave sizes in samples per pixel: 1, 1, 2, 4, … capped at `MAX_WAVE`, summing to `spp`.
pub fn wave_sizes(spp: u32) -> Vec<u32> {
    let mut out = Vec::new();
    let mut done = 0;
    let mut next = 1;
    while done < spp {
        let n = next.min(spp - done);
        out.push(n);
        done += n;
        if out.len() > 1 {
            next = (next * 2).min(MAX_WAVE);
        }
    }
    out
}

/// One tile's wave: its pixels' sums, its rays and the estimator's tally.
type TileResult<T> = (Vec<PixelSums>, RayCounters, T);

/// Renders `settings.spp` samples per pixel of `estimator` over the scene's camera; also
/// returns the estimator's tally, merged over the tiles of the committed waves.
pub fn render_tiles<E: PixelEstimator>(
    scene: &Scene,
    estimator: &E,
    settings: &RenderSettings,
    progress: &dyn ProgressSink,
    cancel: &Cancel,
) -> (RenderOutcome, E::Tally) {
    let start = Instant::now();
    let width = scene.camera.width;
    let crop = scene.film_window();
    let mut film = Film::new(crop.width, crop.height);
    // Tiles in film coordinates; samplers are keyed by full-image pixels, so a crop
    // renders exactly the pixels the full image would have.
    let tile_list = tiles(crop.width, crop.height, settings.tile_size);
    let mut counters = RayCounters::default();
    let mut tally = E::Tally::default();
    let mut spp_done = 0;
    let mut stopped_early = false;
    let out_of_time = || settings.time_limit.is_some_and(|limit| start.elapsed() >= limit);

    progress.begin("render", crop.width as u64 * crop.height as u64 * settings.spp as u64);
    for wave in wave_sizes(settings.spp) {
        if cancel.is_cancelled() || out_of_time() {
            stopped_early = true;
            break;
        }
        let first_sample = spp_done;
        let results: Vec<Option<TileResult<E::Tally>>> = tile_list
            .par_iter()
            .map(|tile| {
                if cancel.is_cancelled() || out_of_time() {
                    return None;
                }
                let mut sums = Vec::with_capacity(((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as usize);
                let mut tile_counters = RayCounters::default();
                let mut tile_tally = E::Tally::default();
                for y in tile.y0..tile.y1 {
                    for x in tile.x0..tile.x1 {
                        let (fx, fy) = (x + crop.x, y + crop.y);
                        let pixel_index = fy as u64 * width as u64 + fx as u64;
                        let mut acc = PixelSums::default();
                        for s in first_sample..first_sample + wave {
                            let mut sampler = Sampler::new(pixel_index, s as u64, settings.seed);
                            let offset = scene.film.filter.sample_offset(sampler.next_2d());
                            let centre = Vec2::new(fx as f32 + 0.5, fy as f32 + 0.5);
                            let ray = scene.camera.generate_ray(centre + offset);
                            let sample = estimator.estimate(
                                scene,
                                pixel_index,
                                ray,
                                &mut sampler,
                                &mut tile_counters,
                                &mut tile_tally,
                            );
                            acc.add(&sanitize(sample));
                        }
                        sums.push(acc);
                    }
                }
                progress.advance(sums.len() as u64 * wave as u64);
                Some((sums, tile_counters, tile_tally))
            })
            .collect();
        if results.iter().any(Option::is_none) {
            stopped_early = true;
            break;
        }
        for (tile, result) in tile_list.iter().zip(results) {
            let (sums, c, t) = result.expect("checked above");
            counters.merge(&c);
            tally.merge(&t);
            let mut k = 0;
            for y in tile.y0..tile.y1 {
                for x in tile.x0..tile.x1 {
                    film.pixel_mut(x, y).merge(&sums[k]);
                    k += 1;
                }
            }
        }
        spp_done += wave;
    }
    progress.end();
    let outcome = RenderOutcome {
        film,
        spp_done,
        stopped_early,
        counters,
        phases: vec![("render".to_string(), start.elapsed().as_secs_f64())],
        aux_names: Vec::new(),
        extra_layers: Vec::new(),
        counts: Box::new(NoCounts),
        photon_map: None,
        cache: None,
    };
    (outcome, tally)
}

/// A NaN or infinite sample would poison its pixel forever; it is dropped to zero (and
/// never expected: the tests check renders for non-finite values).
#[inline]
fn sanitize(mut s: crate::film::PixelSample) -> crate::film::PixelSample {
    if !s.radiance.is_finite() {
        s.radiance = crate::Color::ZERO;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waves_sum_to_spp_and_are_capped() {
        for spp in [1, 2, 3, 7, 64, 100, 1000] {
            let w = wave_sizes(spp);
            assert_eq!(w.iter().sum::<u32>(), spp);
            assert!(w.iter().all(|&n| n <= MAX_WAVE && n > 0));
        }
        assert_eq!(wave_sizes(8), vec![1, 1, 2, 4]);
    }

    #[test]
    fn tiles_cover_the_image_once() {
        let t = tiles(37, 20, 16);
        let area: u32 = t.iter().map(|t| (t.x1 - t.x0) * (t.y1 - t.y0)).sum();
        assert_eq!(area, 37 * 20);
    }
}
