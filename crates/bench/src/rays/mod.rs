//! Ray-throughput benchmark of the real backends (`parallax bench rays`).
//!
//! The scene is generated, deterministic and closed: a room with tessellated walls full
//! of displaced spheres and rotated tessellated boxes (an "interior", so bounce rays hit
//! things). Three ray sets are made once and given to every backend:
//! * `camera`: pinhole primary rays from inside the room, traced in 16x16 pixel tiles;
//! * `diffuse`: one cosine-distributed bounce from each primary hit, origin moved off the
//!   surface with [`offset_origin`](parallax_core::geometry::ray::offset_origin);
//! * `shadow`: an occlusion segment from each primary hit to a random point of a ceiling
//!   area light (only hits that face the light).
//!
//! For each backend and thread count (a rayon pool of that size) the backend is built
//! inside the pool (obvhs builds on the pool's threads; Embree's TBB build uses every
//! core whatever the pool), then each set is traced once to warm up and `repetitions`
//! times; the figure is the median wall-clock rate. The hit count of every set is kept
//! as a checksum: backends that agree report (nearly) the same counts.
//!
//! On a shared machine wall-clock rates (and so 2T/1T) mostly measure the other tenants.
//! On Linux each pass therefore also records the CPU time of all threads of the process
//! (summed from `/proc/self/task/*/schedstat`) and reports Mrays per CPU-second, which
//! leaves out time the threads were descheduled (for 2 threads it is a per-core rate:
//! equal to the 1-thread rate when nothing contends). Anything else running in the same
//! process (another test) is counted too.
//!
//! Not measured here: FTZ/DAZ (left at the defaults; setting it did not change the
//! figures), packet tracing.

use std::fmt;
use std::time::Instant;

use rayon::prelude::*;

mod workload;

pub use workload::interior_scene;
use workload::make_ray_sets;

use parallax_core::accel::{self, AccelError, AccelKind, Accelerator};
use parallax_core::geometry::{Geometry, Ray};

/// What to measure.
#[derive(Clone, Debug)]
pub struct RayBenchConfig {
    /// Target triangle count of the generated scene (the result is within one object).
    pub triangles: usize,
    /// Camera rays; the diffuse and shadow sets have one ray per camera hit.
    pub rays_per_set: usize,
    /// Backends to measure; unavailable ones are skipped with a note.
    pub backends: Vec<AccelKind>,
    /// Rayon thread counts.
    pub threads: Vec<usize>,
    /// Timed passes per set (at least 3 are run); the median is reported.
    pub repetitions: usize,
    /// Also measure Embree with the other setting of `RTC_SCENE_FLAG_ROBUST` (reported as
    /// `embree-fast`, non-robust, next to `embree`, robust).
    pub compare_embree_robustness: bool,
    /// Seed of the scene and the rays.
    pub seed: u64,
}

impl Default for RayBenchConfig {
    fn default() -> Self {
        RayBenchConfig {
            triangles: 1_000_000,
            rays_per_set: 1 << 20,
            backends: default_backends(),
            threads: vec![1, 2],
            repetitions: 5,
            compare_embree_robustness: false,
            seed: 1,
        }
    }
}

/// Every real backend available in this build: bvh, obvhs, and Embree when linked.
pub fn default_backends() -> Vec<AccelKind> {
    let mut b = vec![AccelKind::Bvh, AccelKind::Obvhs];
    if accel::embree_available() {
        b.push(AccelKind::Embree);
    }
    b
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RaySet {
    Camera,
    Diffuse,
    Shadow,
}

impl RaySet {
    pub const ALL: [RaySet; 3] = [RaySet::Camera, RaySet::Diffuse, RaySet::Shadow];

    pub fn name(self) -> &'static str {
        match self {
            RaySet::Camera => "camera",
            RaySet::Diffuse => "diffuse",
            RaySet::Shadow => "shadow",
        }
    }

    /// Occlusion (any hit) rather than closest hit.
    pub fn is_occlusion(self) -> bool {
        self == RaySet::Shadow
    }
}

/// Build time of one backend in a pool of `threads` threads.
#[derive(Clone, Debug)]
pub struct BuildTiming {
    pub backend: String,
    pub threads: usize,
    /// Wall clock.
    pub seconds: f64,
    /// CPU time of all threads of the process (Linux only).
    pub cpu_seconds: Option<f64>,
}

/// Throughput of one backend on one set with one thread count.
#[derive(Clone, Debug)]
pub struct RayBenchResult {
    pub backend: String,
    pub set: RaySet,
    pub threads: usize,
    pub rays: usize,
    /// Median over the repetitions, million rays per wall-clock second.
    pub mrays_per_s: f64,
    /// Every repetition, in order.
    pub repetitions_mrays_per_s: Vec<f64>,
    /// Median Mrays per CPU-second of the whole process (Linux only).
    pub mrays_per_cpu_s: Option<f64>,
    /// Rays that hit (closest-hit sets) or were occluded (shadow set).
    pub hits: usize,
}

/// A throughput ratio, e.g. `embree/obvhs` at 1 thread or `obvhs 2T/1T`.
#[derive(Clone, Debug)]
pub struct Ratio {
    pub label: String,
    pub set: RaySet,
    /// Of the wall-clock rates.
    pub value: f64,
    /// Of the CPU-time rates, when both were measured.
    pub cpu_value: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct RayBenchReport {
    pub triangles: usize,
    pub scene_seconds: f64,
    pub ray_generation_seconds: f64,
    /// Rays per set, in `RaySet::ALL` order.
    pub rays: Vec<(RaySet, usize)>,
    pub repetitions: usize,
    pub builds: Vec<BuildTiming>,
    pub results: Vec<RayBenchResult>,
    pub notes: Vec<String>,
}

/// Generates the scene and rays, then measures every backend.
pub fn ray_benchmark(config: &RayBenchConfig) -> RayBenchReport {
    let repetitions = config.repetitions.max(3);
    let mut notes = Vec::new();

    let t0 = Instant::now();
    let scene = interior_scene(config.triangles, config.seed);
    let scene_seconds = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let sets = match make_ray_sets(&scene, config.rays_per_set, config.seed) {
        Ok(s) => s,
        Err(e) => {
            notes.push(format!("could not generate rays: {e}"));
            Vec::new()
        }
    };
    let ray_generation_seconds = t0.elapsed().as_secs_f64();

    let mut variants: Vec<Variant> = Vec::new();
    for &kind in &config.backends {
        match kind {
            AccelKind::Brute => notes.push("brute force is not benchmarked".into()),
            AccelKind::Embree if !accel::embree_available() => {
                notes.push("embree: not available in this build".into())
            }
            AccelKind::Embree => {
                variants.push(Variant::Default(kind));
                if config.compare_embree_robustness {
                    variants.push(Variant::EmbreeOtherRobustness);
                }
            }
            AccelKind::Bvh | AccelKind::Obvhs => variants.push(Variant::Default(kind)),
        }
    }
    variants.dedup();

    let mut builds = Vec::new();
    let mut results = Vec::new();
    for variant in &variants {
        for &threads in &config.threads {
            let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build() {
                Ok(p) => p,
                Err(e) => {
                    notes.push(format!("rayon pool of {threads} threads: {e}"));
                    continue;
                }
            };
            pool.install(|| {
                let cpu0 = CpuSnapshot::take();
                let t0 = Instant::now();
                let accel = match variant.build(&scene) {
                    Ok(a) => a,
                    Err(e) => {
                        notes.push(format!("{variant:?}: build failed: {e}"));
                        return;
                    }
                };
                let seconds = t0.elapsed().as_secs_f64();
                let cpu_seconds = cpu_seconds_since(&cpu0);
                builds.push(BuildTiming { backend: accel.name().to_string(), threads, seconds, cpu_seconds });
                for (set, rays) in &sets {
                    let hits = trace(accel.as_ref(), *set, rays); // warm-up
                    let mut cpu_rates = Vec::new();
                    let mut rates: Vec<f64> = (0..repetitions)
                        .map(|_| {
                            let cpu0 = CpuSnapshot::take();
                            let t0 = Instant::now();
                            let h = trace(accel.as_ref(), *set, rays);
                            let dt = t0.elapsed().as_secs_f64();
                            if let Some(cpu) = cpu_seconds_since(&cpu0) {
                                cpu_rates.push(rays.len() as f64 / cpu.max(1e-12) / 1e6);
                            }
                            debug_assert_eq!(h, hits);
                            rays.len() as f64 / dt.max(1e-12) / 1e6
                        })
                        .collect();
                    let repetitions_mrays_per_s = rates.clone();
                    rates.sort_by(f64::total_cmp);
                    cpu_rates.sort_by(f64::total_cmp);
                    let mrays_per_cpu_s =
                        (cpu_rates.len() == repetitions).then(|| cpu_rates[cpu_rates.len() / 2]);
                    results.push(RayBenchResult {
                        backend: accel.name().to_string(),
                        set: *set,
                        threads,
                        rays: rays.len(),
                        mrays_per_s: rates[rates.len() / 2],
                        repetitions_mrays_per_s,
                        mrays_per_cpu_s,
                        hits,
                    });
                }
            });
        }
    }

    RayBenchReport {
        triangles: scene.triangle_count(),
        scene_seconds,
        ray_generation_seconds,
        rays: sets.iter().map(|(s, r)| (*s, r.len())).collect(),
        repetitions,
        builds,
        results,
        notes,
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Variant {
    Default(AccelKind),
    /// Embree with the non-default `RTC_SCENE_FLAG_ROBUST` setting.
    EmbreeOtherRobustness,
}

impl Variant {
    fn build(self, geometry: &Geometry) -> Result<Box<dyn Accelerator>, AccelError> {
        match self {
            Variant::Default(kind) => accel::build(kind, geometry),
            Variant::EmbreeOtherRobustness => accel::build_embree_other_robustness(geometry),
        }
    }
}

/// Per-thread CPU times of this process, `(thread id, ns)` (Linux; `None` elsewhere).
struct CpuSnapshot(Vec<(u32, u64)>);

impl CpuSnapshot {
    fn take() -> Option<Self> {
        let mut threads = Vec::new();
        for entry in std::fs::read_dir("/proc/self/task").ok()? {
            let entry = entry.ok()?;
            let Some(tid) = entry.file_name().to_str().and_then(|s| s.parse().ok()) else {
                continue;
            };
            // A thread that exits meanwhile just drops out.
            let Ok(text) = std::fs::read_to_string(entry.path().join("schedstat")) else {
                continue;
            };
            threads.push((tid, text.split_whitespace().next()?.parse().ok()?));
        }
        Some(CpuSnapshot(threads))
    }

    /// CPU seconds the threads alive now used since `earlier`. A thread that exited in
    /// between is left out (the idle workers of a dropped pool, here); summing the
    /// totals instead would go negative when one exits.
    fn seconds_since(&self, earlier: &CpuSnapshot) -> f64 {
        let ns: u64 = self
            .0
            .iter()
            .map(|&(tid, now)| {
                let before = earlier.0.iter().find(|t| t.0 == tid).map_or(0, |t| t.1);
                now.saturating_sub(before)
            })
            .sum();
        ns as f64 * 1e-9
    }
}

fn cpu_seconds_since(earlier: &Option<CpuSnapshot>) -> Option<f64> {
    Some(CpuSnapshot::take()?.seconds_since(earlier.as_ref()?))
}

/// Traces a set in chunks on the current rayon pool; returns the number of hits.
fn trace(accel: &dyn Accelerator, set: RaySet, rays: &[Ray]) -> usize {
    // 256 rays: one 16x16 tile of the camera set.
    rays.par_chunks(256)
        .map(|chunk| {
            if set.is_occlusion() {
                chunk.iter().filter(|r| accel.occluded(r)).count()
            } else {
                chunk.iter().filter(|r| accel.intersect(r).is_some()).count()
            }
        })
        .sum()
}

// ---------------------------------------------------------------------------------------
// Report.

impl Ratio {
    fn of(label: String, set: RaySet, x: &RayBenchResult, base: &RayBenchResult) -> Self {
        Ratio {
            label,
            set,
            value: x.mrays_per_s / base.mrays_per_s,
            cpu_value: x.mrays_per_cpu_s.zip(base.mrays_per_cpu_s).map(|(a, b)| a / b),
        }
    }
}

impl RayBenchReport {
    pub fn result(&self, backend: &str, set: RaySet, threads: usize) -> Option<&RayBenchResult> {
        self.results.iter().find(|r| r.backend == backend && r.set == set && r.threads == threads)
    }

    fn backends(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for r in &self.results {
            if !out.contains(&r.backend.as_str()) {
                out.push(&r.backend);
            }
        }
        out
    }

    fn thread_counts(&self) -> Vec<usize> {
        let mut out: Vec<usize> = self.results.iter().map(|r| r.threads).collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// `B/obvhs` for every other backend B per set and thread count, then `B mT/1T` for the
    /// largest thread count m against the smallest, per backend and set.
    pub fn ratios(&self) -> Vec<Ratio> {
        let mut out = Vec::new();
        let threads = self.thread_counts();
        let backends = self.backends();
        for &b in backends.iter().filter(|&&b| b != "obvhs") {
            for &t in &threads {
                for set in RaySet::ALL {
                    if let (Some(x), Some(base)) = (self.result(b, set, t), self.result("obvhs", set, t)) {
                        out.push(Ratio::of(format!("{b}/obvhs {t}T"), set, x, base));
                    }
                }
            }
        }
        if let (Some(&lo), Some(&hi)) = (threads.first(), threads.last()) {
            if hi != lo {
                for &b in &backends {
                    for set in RaySet::ALL {
                        if let (Some(x), Some(base)) = (self.result(b, set, hi), self.result(b, set, lo)) {
                            out.push(Ratio::of(format!("{b} {hi}T/{lo}T"), set, x, base));
                        }
                    }
                }
            }
        }
        out
    }

    /// The whole report as a JSON object (written by hand: the core has no serde).
    pub fn to_json_string(&self) -> String {
        let mut s = String::from("{");
        s += &format!(
            "\"triangles\":{},\"scene_seconds\":{},\"ray_generation_seconds\":{},\"repetitions\":{},",
            self.triangles,
            json_f64(self.scene_seconds),
            json_f64(self.ray_generation_seconds),
            self.repetitions
        );
        let rays: Vec<String> =
            self.rays.iter().map(|(set, n)| format!("{}:{n}", json_str(set.name()))).collect();
        s += &format!("\"rays\":{{{}}},", rays.join(","));
        let builds: Vec<String> = self
            .builds
            .iter()
            .map(|b| {
                format!(
                    "{{\"backend\":{},\"threads\":{},\"seconds\":{},\"cpu_seconds\":{}}}",
                    json_str(&b.backend),
                    b.threads,
                    json_f64(b.seconds),
                    json_opt(b.cpu_seconds)
                )
            })
            .collect();
        s += &format!("\"builds\":[{}],", builds.join(","));
        let results: Vec<String> = self
            .results
            .iter()
            .map(|r| {
                let reps: Vec<String> =
                    r.repetitions_mrays_per_s.iter().map(|&x| json_f64(x)).collect();
                format!(
                    "{{\"backend\":{},\"set\":{},\"threads\":{},\"rays\":{},\"mrays_per_s\":{},\"repetitions_mrays_per_s\":[{}],\"mrays_per_cpu_s\":{},\"hits\":{}}}",
                    json_str(&r.backend),
                    json_str(r.set.name()),
                    r.threads,
                    r.rays,
                    json_f64(r.mrays_per_s),
                    reps.join(","),
                    json_opt(r.mrays_per_cpu_s),
                    r.hits
                )
            })
            .collect();
        s += &format!("\"results\":[{}],", results.join(","));
        let ratios: Vec<String> = self
            .ratios()
            .iter()
            .map(|r| {
                format!(
                    "{{\"label\":{},\"set\":{},\"value\":{},\"cpu_value\":{}}}",
                    json_str(&r.label),
                    json_str(r.set.name()),
                    json_f64(r.value),
                    json_opt(r.cpu_value)
                )
            })
            .collect();
        s += &format!("\"ratios\":[{}],", ratios.join(","));
        let notes: Vec<String> = self.notes.iter().map(|n| json_str(n)).collect();
        s += &format!("\"notes\":[{}]}}", notes.join(","));
        s
    }
}

fn json_f64(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

fn json_opt(x: Option<f64>) -> String {
    x.map_or_else(|| "null".into(), json_f64)
}

fn json_str(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A plain-text table: builds, Mrays/s per backend x set x threads, then the ratios.
impl fmt::Display for RayBenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "scene: {} triangles (generated in {:.2} s); rays:{}; median of {} passes",
            self.triangles,
            self.scene_seconds,
            self.rays.iter().map(|(s, n)| format!(" {} {n}", s.name())).collect::<String>(),
            self.repetitions
        )?;
        let opt = |x: Option<f64>, prec: usize| x.map_or("-".to_string(), |v| format!("{v:.prec$}"));
        for b in &self.builds {
            writeln!(
                f,
                "build {:<12} {}T: {:.3} s wall, {} s CPU",
                b.backend,
                b.threads,
                b.seconds,
                opt(b.cpu_seconds, 3)
            )?;
        }
        writeln!(
            f,
            "{:<12} {:>7} {:>8} {:>10} {:>12} {:>10}",
            "backend", "threads", "set", "Mrays/s", "Mrays/CPU-s", "hits"
        )?;
        for r in &self.results {
            writeln!(
                f,
                "{:<12} {:>7} {:>8} {:>10.3} {:>12} {:>10}",
                r.backend,
                r.threads,
                r.set.name(),
                r.mrays_per_s,
                opt(r.mrays_per_cpu_s, 3),
                r.hits
            )?;
        }
        writeln!(f, "{:<24} {:>8} {:>6} {:>6}", "ratio", "set", "wall", "CPU")?;
        for r in self.ratios() {
            writeln!(f, "{:<24} {:>8} {:>6.2} {:>6}", r.label, r.set.name(), r.value, opt(r.cpu_value, 2))?;
        }
        for n in &self.notes {
            writeln!(f, "note: {n}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_benchmark_runs_and_reports() {
        let config = RayBenchConfig {
            triangles: 30_000,
            rays_per_set: 4096,
            threads: vec![1, 2],
            repetitions: 3,
            compare_embree_robustness: true,
            ..RayBenchConfig::default()
        };
        let report = ray_benchmark(&config);
        assert!(report.triangles >= 30_000);
        assert!(report.notes.is_empty(), "{:?}", report.notes);
        let backends = default_backends().len() + usize::from(parallax_core::accel::embree_available());
        assert_eq!(report.results.len(), backends * 2 * 3);
        // A closed room: every camera ray and nearly every bounce hits something.
        let camera = report.result("obvhs", RaySet::Camera, 1).unwrap();
        assert_eq!(camera.hits, camera.rays);
        let diffuse = report.result("obvhs", RaySet::Diffuse, 1).unwrap();
        assert!(diffuse.hits as f64 > 0.999 * diffuse.rays as f64);
        // Backends agree on what they hit.
        for r in &report.results {
            let base = report.result("obvhs", r.set, r.threads).unwrap();
            let diff = r.hits.abs_diff(base.hits) as f64;
            assert!(diff <= 1e-3 * r.rays as f64, "{r:?} vs {base:?}");
        }
        let json = report.to_json_string();
        assert!(json.starts_with('{') && json.ends_with('}'));
        assert!(json.contains("\"set\":\"shadow\""));
        assert!(!report.to_string().is_empty());
    }

    #[test]
    fn scene_is_deterministic_and_near_the_target() {
        let a = interior_scene(20_000, 3);
        let b = interior_scene(20_000, 3);
        assert_eq!(a.triangles, b.triangles);
        assert_eq!(a.positions, b.positions);
        assert!(a.triangle_count() >= 20_000 && a.triangle_count() < 25_000);
    }

    /// The full benchmark (1M triangles, 1M rays per set, 1 and 2 threads, both Embree
    /// modes). Run it in release:
    /// `cargo test --release -p parallax-core --lib full_ray_benchmark -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn full_ray_benchmark() {
        let config = RayBenchConfig { compare_embree_robustness: true, ..RayBenchConfig::default() };
        let report = ray_benchmark(&config);
        println!("{report}");
        println!("{}", report.to_json_string());
    }
}
