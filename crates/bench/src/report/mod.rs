//! `OUT/report.html` of `parallax bench SCENE...`: one self-contained page
//! (inline CSS, JS and SVG; every image a base64 JPEG data URI; no network) built from
//! `OUT/results.json` and the images it names.
//!
//! The bench rewrites it after every run, right after results.json; `parallax bench
//! --report-only OUT` rewrites it from an existing folder. It holds:
//!
//! - the headline table (time / decomp time at equal error, relMSE and robust relMSE; with
//!   a `--compare-with mitsuba` peer also Mitsuba's relMSE over decomp's at equal time
//!   against its target, and the peer's note when it could not run);
//! - per scene: the reference, the noise floor and a table of the runs; error-versus-time
//!   curves as inline SVG on log-log axes, one polyline per method (method time =
//!   preprocess + render), for relMSE and robust relMSE, with the noise floor dashed;
//!   a before/after slider (reference against any run, enlarged with square pixels); and
//!   one card per run: its image, its false-colour relMSE map
//!   ([`metrics::error_map`]: log scale, 1e-4 black to 1 white) and, for `decomp` and
//!   `irrcache`, the sample locations of its `samples` / `records` EXR layer in red over the
//!   dimmed reference.
//!
//! Images are tonemapped as `parallax render -o x.png` does (no exposure change, sRGB),
//! stored as JPEG of quality [`JPEG_QUALITY`] (a noisy render is 4-6x smaller than as PNG,
//! which keeps a five-scene report in a few MB), and
//! box-downsampled by an integer factor to at most [`THUMB_WIDTH`] pixels wide (the sample
//! layers are max-pooled so that no sample disappears). Image paths in results.json are
//! used as written, else looked up in `OUT/<scene>/` (a folder moved or read from another
//! working directory). Missing images or layers are left out with a note, not an error.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::results::{Results, RunRecord, SceneRecord};
use anyhow::Context;
use parallax_core::image::{self, exr_io, metrics, Image, ImageError};

mod images;
mod plots;

use images::{img_tag, overlay, shrink};
pub use images::{JPEG_QUALITY, SMALL_WIDTH, THUMB_WIDTH};
use plots::curve_svg;

/// The page's style sheet and its script (the before/after sliders; it sets
/// `data-report-ready` on the body once done).
const CSS: &str = include_str!("assets/report.css");
const JS: &str = include_str!("assets/report.js");

/// Method colours of the curves and the legend (`mitsuba`: the `--compare-with` peer).
pub(super) const COLOURS: [(&str, &str); 5] = [
    ("decomp", "#d62728"),
    ("irrcache", "#1f77b4"),
    ("photon", "#2ca02c"),
    ("path", "#7f7f7f"),
    ("mitsuba", "#9467bd"),
];

/// The EXR layer with each method's sample locations.
const LAYERS: [(&str, &str); 2] = [("decomp", "samples"), ("irrcache", "records")];

/// Reads `out/results.json` and atomically writes `out/report.html`; returns its path.
pub fn write(out: &Path) -> anyhow::Result<PathBuf> {
    let results = Results::read(&out.join("results.json"))?;
    let html = render(out, &results)?;
    let path = out.join("report.html");
    image::atomic_write(&path, |tmp| {
        std::fs::write(tmp, &html)
            .map_err(|e| ImageError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
    .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// The whole page.
fn render(out: &Path, results: &Results) -> anyhow::Result<String> {
    let scenes = &results.scenes;
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>parallax bench report</title>\n<style>\n");
    h.push_str(CSS);
    h.push_str("</style>\n</head>\n<body>\n<h1>parallax bench report</h1>\n");
    let _ = writeln!(h, "<p class=\"meta\"><code>{}</code></p>", esc(&results.command.join(" ")));
    headline_table(&mut h, scenes);
    for (i, s) in scenes.iter().enumerate() {
        scene_section(&mut h, out, i, s)?;
    }
    h.push_str("<script>\n");
    h.push_str(JS);
    h.push_str("</script>\n</body>\n</html>\n");
    Ok(h)
}

fn headline_table(h: &mut String, scenes: &[SceneRecord]) {
    h.push_str("<h2>Headline</h2>\n<p class=\"meta\">Geometric mean over decomp's own errors of method time / \
                decomp time to reach them (above 1: decomp is faster); in brackets the number of targets.</p>\n");
    h.push_str(
        "<table class=\"headline\">\n<tr><th rowspan=\"2\">scene</th><th colspan=\"3\">relMSE</th>\
                <th colspan=\"3\">robust relMSE</th></tr>\n<tr>",
    );
    for _ in 0..2 {
        for m in ["irrcache", "photon", "path"] {
            let _ = write!(h, "<th>{m} / decomp</th>");
        }
    }
    h.push_str("</tr>\n");
    for s in scenes {
        let name = &s.name;
        let _ = write!(h, "<tr><td><a href=\"#scene-{}\">{}</a></td>", esc(name), esc(name));
        for hl in [&s.headline.rel_mse, &s.headline.robust_rel_mse] {
            for m in ["irrcache", "photon", "path"] {
                let (v, n) = hl.over_decomp(m);
                let n = n.unwrap_or(0);
                match v {
                    Some(v) => {
                        let _ = write!(h, "<td class=\"num\">{v:.2} <small>({n})</small></td>");
                    }
                    None => h.push_str("<td class=\"num\">&ndash;</td>"),
                }
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    peer_headline(h, scenes);
    irrcache_targets(h, scenes);
}

/// The decomposition's targets against irrcache, per scene and metric (`scenes::targets`).
fn irrcache_targets(h: &mut String, scenes: &[SceneRecord]) {
    if !scenes.iter().any(|s| s.headline.rel_mse.irrcache_over_decomp_ceiling.is_some()) {
        return;
    }
    h.push_str(
        "<p class=\"meta\">The targets against irrcache, geometric means over decomp's errors: \
         irrcache time / decomp time (target &ge; 10); the same with the decomposition taking no \
         time (its far-field, near-field and pixel near-sum phases and its per-sample estimate in \
         the render phase: a ceiling; below 10, no speed-up of the decomposition meets the \
         target); decomp's far-field samples / the records of irrcache's cheapest run at \
         decomp's error (target &le; 0.1). In brackets the number of targets.</p>\n\
         <table class=\"headline\">\n<tr><th>scene</th><th>metric</th><th>irrcache / decomp</th>\
         <th>met</th><th>ceiling</th><th>samples / records</th><th>met</th></tr>\n",
    );
    for s in scenes {
        for (label, hl) in [("relMSE", &s.headline.rel_mse), ("robust", &s.headline.robust_rel_mse)] {
            let Some(ceiling) = hl.irrcache_over_decomp_ceiling else {
                continue;
            };
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{label}</td>{}<td>{}</td>{}{}<td>{}</td></tr>",
                esc(&s.name),
                ratio_cell(hl.irrcache_over_decomp, Some(hl.irrcache_targets)),
                yes_no(hl.irrcache_time_target_met.flatten()),
                ratio_cell(ceiling, hl.irrcache_ceiling_targets),
                ratio_cell(hl.samples_over_records.flatten(), hl.samples_over_records_targets),
                yes_no(hl.samples_target_met.flatten()),
            );
        }
    }
    h.push_str("</table>\n");
}

/// Mitsuba's rows of the headline: time at equal error and error at equal time over
/// decomp's, or why it did not run.
fn peer_headline(h: &mut String, scenes: &[SceneRecord]) {
    if !scenes.iter().any(|s| !s.peers.is_empty()) {
        return;
    }
    h.push_str(
        "<p class=\"meta\">Mitsuba 3's path tracer at decomp's times (<code>--compare-with mitsuba</code>; \
         its time is its whole wall time). Target: at equal time, Mitsuba's relMSE at least 5&times; \
         decomp's. In brackets the number of targets; &ge;: with lower bounds at times below Mitsuba's \
         fastest run.</p>\n<table class=\"headline\">\n<tr><th>scene</th><th>mitsuba time / decomp \
         (relMSE)</th><th>mitsuba relMSE / decomp at equal time</th><th>&ge;</th><th>target met</th>\
         <th>peer</th></tr>\n",
    );
    for s in scenes {
        let hl = &s.headline.rel_mse;
        let notes: Vec<String> = s.peers.iter().map(|p| format!("{}: {}", p.status, p.note)).collect();
        let _ = writeln!(
            h,
            "<tr><td>{}</td>{}{}{}<td>{}</td><td>{}</td></tr>",
            esc(&s.name),
            ratio_cell(hl.mitsuba_over_decomp.flatten(), hl.mitsuba_targets),
            ratio_cell(hl.mitsuba_error_over_decomp.flatten(), hl.mitsuba_error_targets),
            ratio_cell(hl.mitsuba_error_at_least.flatten(), hl.mitsuba_error_at_least_targets),
            yes_no(hl.mitsuba_error_target_met.flatten()),
            esc(&notes.join("; "))
        );
    }
    h.push_str("</table>\n");
}

/// A headline ratio as a table cell, with its number of targets in brackets.
fn ratio_cell(v: Option<f64>, targets: Option<u64>) -> String {
    match v {
        Some(v) => format!("<td class=\"num\">{v:.2} <small>({})</small></td>", targets.unwrap_or(0)),
        None => "<td class=\"num\">&ndash;</td>".to_string(),
    }
}

/// Whether a target is met, for a table cell.
fn yes_no(met: Option<bool>) -> &'static str {
    match met {
        Some(true) => "yes",
        Some(false) => "no",
        None => "&ndash;",
    }
}

/// An image path from results.json, else the same file name in `out/<scene>/`.
fn resolve(out: &Path, scene: &str, p: &Path) -> Option<PathBuf> {
    let p = p.to_path_buf();
    if p.as_os_str().is_empty() {
        return None;
    }
    if p.is_file() {
        return Some(p);
    }
    let alt = out.join(scene).join(p.file_name()?);
    alt.is_file().then_some(alt)
}

fn scene_section(h: &mut String, out: &Path, index: usize, s: &SceneRecord) -> anyhow::Result<()> {
    let name = s.name.as_str();
    let _ = writeln!(h, "<section class=\"scene\" id=\"scene-{}\">\n<h2>{}</h2>", esc(name), esc(name));
    let _ = writeln!(h, "<p class=\"meta\">scene <code>{}</code></p>", esc(&s.scene.to_string_lossy()));
    if let Some(e) = &s.error {
        let _ = writeln!(h, "<p class=\"error\">error: {}</p>", esc(e));
    }
    if let Some(r) = &s.reference {
        let _ = writeln!(
            h,
            "<p class=\"meta\">reference <code>{}</code> ({}{}, {}&times;{})</p>",
            esc(&r.path.to_string_lossy()),
            esc(&r.source),
            r.spp.map_or(String::new(), |n| format!(", {n} spp")),
            r.resolution[0],
            r.resolution[1]
        );
    }
    match &s.noise_floor {
        Some(floor) => {
            let _ = writeln!(
                h,
                "<p class=\"meta\">noise floor relMSE {}, robust {} ({}: {}); runs marked * are below {}&times; it</p>",
                fmt_e(floor.rel_mse),
                fmt_e(floor.robust_rel_mse),
                esc(&floor.kind),
                esc(&floor.source),
                serde_json::Value::from(floor.flag_below)
            );
        }
        None => h.push_str("<p class=\"meta\">noise floor unknown</p>\n"),
    }
    let runs = &s.runs;
    runs_table(h, runs);
    for p in &s.peers {
        let _ =
            writeln!(h, "<p class=\"meta\">peer {} ({}): {}</p>", esc(&p.peer), esc(&p.status), esc(&p.note));
    }
    for x in &s.skipped {
        let _ = writeln!(h, "<p class=\"meta\">skipped {}: {}</p>", esc(&x.run), esc(&x.reason));
    }
    for x in &s.failed {
        let _ = writeln!(h, "<p class=\"meta\">failed {}: {}</p>", esc(&x.run), esc(&x.error));
    }

    h.push_str("<div class=\"plots\">\n");
    for (key, label) in [("rel_mse", "relMSE"), ("robust_rel_mse", "robust relMSE")] {
        let floor =
            s.noise_floor.as_ref().map(|f| if key == "rel_mse" { f.rel_mse } else { f.robust_rel_mse });
        h.push_str(&curve_svg(runs, key, label, floor.filter(|v| v.is_finite())));
    }
    h.push_str("</div>\n");

    // Images.
    let reference_path = s.reference.as_ref().map(|r| r.path.clone()).unwrap_or_default();
    let reference = resolve(out, name, &reference_path).and_then(|p| match Image::read(&p) {
        Ok(img) => Some(img),
        Err(e) => {
            eprintln!("report: {name}: reference: {e}");
            None
        }
    });
    let width = reference.as_ref().map(|i| i.width).or_else(|| s.reference.as_ref().map(|r| r.resolution[0]));
    let factor = width.map_or(1, |w| w.div_ceil(THUMB_WIDTH).max(1));
    let small = width.map_or(1, |w| w.div_ceil(SMALL_WIDTH).max(1));
    let thumb_w = width.map_or(THUMB_WIDTH, |w| w / factor).max(1);
    let id = |what: &str| format!("s{index}-{what}");
    let mut cards = String::new();
    let mut options = String::new();
    match &reference {
        Some(img) => {
            let _ = writeln!(
                cards,
                "<figure class=\"card\"><figcaption>reference</figcaption>{}</figure>",
                img_tag(&id("ref"), &shrink(img, factor, false), "reference", thumb_w)?
            );
        }
        None => cards.push_str("<p class=\"meta\">reference image not found: no error maps</p>\n"),
    }
    for run in runs {
        let run_name = run.run.as_str();
        let method = run.method.as_str();
        let _ = write!(
            cards,
            "<figure class=\"card\"><figcaption><b>{}</b> {}<br>{:.2} s, relMSE {}</figcaption>",
            esc(run_name),
            esc(&run.settings),
            run.seconds_method,
            fmt_e(run.rel_mse)
        );
        let Some(path) = resolve(out, name, &run.image) else {
            cards.push_str("<p class=\"meta\">image not found</p></figure>\n");
            continue;
        };
        let img = match Image::read(&path) {
            Ok(img) => img,
            Err(e) => {
                let _ = writeln!(cards, "<p class=\"meta\">{}</p></figure>", esc(&e.to_string()));
                continue;
            }
        };
        let run_id = id(&format!("run-{run_name}"));
        cards.push_str(&img_tag(&run_id, &shrink(&img, factor, false), run_name, thumb_w)?);
        let _ = write!(options, "<option value=\"{}\">{}</option>", esc(&run_id), esc(run_name));
        if let Some(reference) = &reference {
            match metrics::error_map(&img, reference) {
                Ok(map) => {
                    cards.push_str("<div class=\"label\">relMSE map</div>");
                    cards.push_str(&img_tag("", &shrink(&map, small, false), "error map", thumb_w)?);
                }
                Err(e) => {
                    let _ = write!(cards, "<p class=\"meta\">{}</p>", esc(&e.to_string()));
                }
            }
        }
        if let Some((_, layer)) = LAYERS.iter().find(|(m, _)| *m == method) {
            if let Ok(mask) = exr_io::read_layer(&path, layer) {
                let back = reference.as_ref().filter(|r| r.width == mask.width && r.height == mask.height);
                let overlay =
                    overlay(&shrink(back.unwrap_or(&img), small, false), &shrink(&mask, small, true));
                let _ = write!(cards, "<div class=\"label\">{layer} layer</div>");
                cards.push_str(&img_tag("", &overlay, layer, thumb_w)?);
            }
        }
        cards.push_str("</figure>\n");
    }

    if reference.is_some() && !options.is_empty() {
        let scale = (640 / thumb_w).clamp(1, 8);
        let _ = writeln!(
            h,
            "<div class=\"compare\" data-ref=\"{}\"><label>reference | <select>{options}</select> \
             (drag the slider)</label><div class=\"slider\" style=\"width:{}px\"><img alt=\"reference\">\
             <div class=\"top\"><img alt=\"run\"></div></div>\
             <input type=\"range\" min=\"0\" max=\"100\" value=\"50\" style=\"width:{}px\"></div>",
            esc(&id("ref")),
            thumb_w * scale,
            thumb_w * scale
        );
    }
    let _ = writeln!(h, "<div class=\"cards\">\n{cards}</div>\n</section>");
    Ok(())
}

fn runs_table(h: &mut String, runs: &[RunRecord]) {
    if runs.is_empty() {
        h.push_str("<p class=\"meta\">no finished runs</p>\n");
        return;
    }
    h.push_str(
        "<table class=\"runs\">\n<tr><th>run</th><th>settings</th><th>method s</th><th>preprocess s</th>\
         <th>total s</th><th>relMSE</th><th>robust relMSE</th><th>mean lum.</th>\
         <th title=\"without reference pixels over 20x its mean, grown by one pixel\">mean lum. without emitters</th></tr>\n",
    );
    for r in runs {
        let mark = |on: Option<bool>| if on == Some(true) { " *" } else { "" };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.3}</td>\
             <td class=\"num\">{:.3}</td><td class=\"num\">{}{}</td><td class=\"num\">{}{}</td>\
             <td class=\"num\">{:.4}</td><td class=\"num\">{}</td></tr>",
            esc(&r.run),
            esc(&r.settings),
            r.seconds_method,
            r.seconds_preprocess,
            r.seconds_total,
            fmt_e(r.rel_mse),
            mark(r.on_noise_floor),
            fmt_e(r.robust_rel_mse),
            mark(r.robust_on_noise_floor),
            r.mean_lum_ratio,
            // Results written before the column existed have no such key.
            r.mean_lum_ratio_unlit.filter(|v| v.is_finite()).map_or("&ndash;".into(), |v| format!("{v:.4}"))
        );
    }
    h.push_str("</table>\n");
}

/// A number in scientific notation; NaN (null in results.json) as a dash.
fn fmt_e(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "&ndash;".into()
    }
}

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
