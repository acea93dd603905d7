//! `OUT/report.html` of `parallax bench SCENE...`: one self-contained page
//! (inline CSS, JS and SVG; every image a base64 JPEG data URI; no network) built from
//! `OUT/results.json` and the images it names.
//!
//! The bench rewrites it after every run, right after results.json; `parallax bench
//! --report-only OUT` rewrites it from an existing folder. It holds:
//!
//! - the headline table (time / decomp time at equal error, relMSE and robust relMSE; with
//!   a `--compare-with mitsuba` peer also Mitsuba's relMSE over decomp's at equal time
//!   against the issue-6 target, and the peer's note when it could not run);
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

use anyhow::Context;
use parallax_core::image::{self, exr_io, metrics, Image, ImageError, ToneMap};
use parallax_core::Vec3;
use serde_json::Value;

/// Thumbnails are at most this many pixels wide.
pub const THUMB_WIDTH: u32 = 320;

/// Error maps and sample layers are stored at most this wide (shown at the thumbnails'
/// size, with square pixels): they are noisy and would dominate the file.
pub const SMALL_WIDTH: u32 = 160;
/// JPEG quality of the report's images.
pub const JPEG_QUALITY: u8 = 88;

/// Method colours of the curves and the legend (`mitsuba`: the `--compare-with` peer).
const COLOURS: [(&str, &str); 5] = [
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
    let json_path = out.join("results.json");
    let text =
        std::fs::read_to_string(&json_path).with_context(|| format!("reading {}", json_path.display()))?;
    let results: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", json_path.display()))?;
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
fn render(out: &Path, results: &Value) -> anyhow::Result<String> {
    let scenes = results["scenes"].as_array().cloned().unwrap_or_default();
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>parallax bench report</title>\n<style>\n");
    h.push_str(CSS);
    h.push_str("</style>\n</head>\n<body>\n<h1>parallax bench report</h1>\n");
    let command: Vec<&str> = results["command"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let _ = writeln!(h, "<p class=\"meta\"><code>{}</code></p>", esc(&command.join(" ")));
    headline_table(&mut h, &scenes);
    for (i, s) in scenes.iter().enumerate() {
        scene_section(&mut h, out, i, s)?;
    }
    h.push_str("<script>\n");
    h.push_str(JS);
    h.push_str("</script>\n</body>\n</html>\n");
    Ok(h)
}

fn headline_table(h: &mut String, scenes: &[Value]) {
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
        let name = s["name"].as_str().unwrap_or("?");
        let _ = write!(h, "<tr><td><a href=\"#scene-{}\">{}</a></td>", esc(name), esc(name));
        for hl in [&s["headline"], &s["headline"]["robust_rel_mse"]] {
            for m in ["irrcache", "photon", "path"] {
                let v = hl[format!("{m}_over_decomp")].as_f64();
                let n = hl[format!("{m}_targets")].as_u64().unwrap_or(0);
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

/// Issue 6's targets against irrcache, per scene and metric (`bench_scenes::targets`).
fn irrcache_targets(h: &mut String, scenes: &[Value]) {
    if !scenes.iter().any(|s| s["headline"].get("irrcache_over_decomp_ceiling").is_some()) {
        return;
    }
    h.push_str(
        "<p class=\"meta\">Issue 6's targets against irrcache, geometric means over decomp's errors: \
         irrcache time / decomp time (target &ge; 10); the same with the decomposition taking no \
         time (its far-field, near-field and pixel near-sum phases and its per-sample estimate in \
         the render phase: a ceiling; below 10, no speed-up of the decomposition meets the \
         target); decomp's far-field samples / the records of irrcache's cheapest run at \
         decomp's error (target &le; 0.1). In brackets the number of targets.</p>\n\
         <table class=\"headline\">\n<tr><th>scene</th><th>metric</th><th>irrcache / decomp</th>\
         <th>met</th><th>ceiling</th><th>samples / records</th><th>met</th></tr>\n",
    );
    for s in scenes {
        for (label, hl) in [("relMSE", &s["headline"]), ("robust", &s["headline"]["robust_rel_mse"])] {
            if hl.get("irrcache_over_decomp_ceiling").is_none() {
                continue;
            }
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{label}</td>{}<td>{}</td>{}{}<td>{}</td></tr>",
                esc(s["name"].as_str().unwrap_or("?")),
                ratio_cell(&hl["irrcache_over_decomp"], &hl["irrcache_targets"]),
                yes_no(&hl["irrcache_time_target_met"]),
                ratio_cell(&hl["irrcache_over_decomp_ceiling"], &hl["irrcache_ceiling_targets"]),
                ratio_cell(&hl["samples_over_records"], &hl["samples_over_records_targets"]),
                yes_no(&hl["samples_target_met"]),
            );
        }
    }
    h.push_str("</table>\n");
}

/// Mitsuba's rows of the headline: time at equal error and error at equal time over
/// decomp's, or why it did not run.
fn peer_headline(h: &mut String, scenes: &[Value]) {
    if !scenes.iter().any(|s| s["peers"].as_array().is_some_and(|p| !p.is_empty())) {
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
        let name = s["name"].as_str().unwrap_or("?");
        let hl = &s["headline"];
        let notes: Vec<String> = s["peers"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|p| format!("{}: {}", p["status"].as_str().unwrap_or("?"), p["note"].as_str().unwrap_or("")))
            .collect();
        let _ = writeln!(
            h,
            "<tr><td>{}</td>{}{}{}<td>{}</td><td>{}</td></tr>",
            esc(name),
            ratio_cell(&hl["mitsuba_over_decomp"], &hl["mitsuba_targets"]),
            ratio_cell(&hl["mitsuba_error_over_decomp"], &hl["mitsuba_error_targets"]),
            ratio_cell(&hl["mitsuba_error_at_least"], &hl["mitsuba_error_at_least_targets"]),
            yes_no(&hl["mitsuba_error_target_met"]),
            esc(&notes.join("; "))
        );
    }
    h.push_str("</table>\n");
}

/// A headline ratio as a table cell, with its number of targets in brackets.
fn ratio_cell(v: &Value, targets: &Value) -> String {
    match v.as_f64() {
        Some(v) => {
            format!("<td class=\"num\">{v:.2} <small>({})</small></td>", targets.as_u64().unwrap_or(0))
        }
        None => "<td class=\"num\">&ndash;</td>".to_string(),
    }
}

/// Whether a target is met, for a table cell.
fn yes_no(met: &Value) -> &'static str {
    match met.as_bool() {
        Some(true) => "yes",
        Some(false) => "no",
        None => "&ndash;",
    }
}

/// An image path from results.json, else the same file name in `out/<scene>/`.
fn resolve(out: &Path, scene: &str, p: &Value) -> Option<PathBuf> {
    let p = PathBuf::from(p.as_str()?);
    if p.is_file() {
        return Some(p);
    }
    let alt = out.join(scene).join(p.file_name()?);
    alt.is_file().then_some(alt)
}

fn scene_section(h: &mut String, out: &Path, index: usize, s: &Value) -> anyhow::Result<()> {
    let name = s["name"].as_str().unwrap_or("scene");
    let _ = writeln!(h, "<section class=\"scene\" id=\"scene-{}\">\n<h2>{}</h2>", esc(name), esc(name));
    let _ =
        writeln!(h, "<p class=\"meta\">scene <code>{}</code></p>", esc(s["scene"].as_str().unwrap_or("")));
    if let Some(e) = s["error"].as_str() {
        let _ = writeln!(h, "<p class=\"error\">error: {}</p>", esc(e));
    }
    let r = &s["reference"];
    if r.is_object() {
        let _ = writeln!(
            h,
            "<p class=\"meta\">reference <code>{}</code> ({}{}, {}&times;{})</p>",
            esc(r["path"].as_str().unwrap_or("")),
            esc(r["source"].as_str().unwrap_or("")),
            r["spp"].as_u64().map_or(String::new(), |n| format!(", {n} spp")),
            r["resolution"][0],
            r["resolution"][1]
        );
    }
    let floor = &s["noise_floor"];
    if floor.is_object() {
        let _ = writeln!(
            h,
            "<p class=\"meta\">noise floor relMSE {}, robust {} ({}: {}); runs marked * are below {}&times; it</p>",
            fmt_e(floor["rel_mse"].as_f64()),
            fmt_e(floor["robust_rel_mse"].as_f64()),
            esc(floor["kind"].as_str().unwrap_or("")),
            esc(floor["source"].as_str().unwrap_or("")),
            floor["flag_below"]
        );
    } else {
        h.push_str("<p class=\"meta\">noise floor unknown</p>\n");
    }
    let runs = s["runs"].as_array().cloned().unwrap_or_default();
    runs_table(h, &runs);
    for p in s["peers"].as_array().into_iter().flatten() {
        let _ = writeln!(
            h,
            "<p class=\"meta\">peer {} ({}): {}</p>",
            esc(p["peer"].as_str().unwrap_or("?")),
            esc(p["status"].as_str().unwrap_or("?")),
            esc(p["note"].as_str().unwrap_or(""))
        );
    }
    for (key, label) in [("skipped", "reason"), ("failed", "error")] {
        for x in s[key].as_array().into_iter().flatten() {
            let _ = writeln!(
                h,
                "<p class=\"meta\">{key} {}: {}</p>",
                esc(x["run"].as_str().unwrap_or("?")),
                esc(x[label].as_str().unwrap_or(""))
            );
        }
    }

    h.push_str("<div class=\"plots\">\n");
    for (key, label) in [("rel_mse", "relMSE"), ("robust_rel_mse", "robust relMSE")] {
        h.push_str(&curve_svg(&runs, key, label, floor[key].as_f64()));
    }
    h.push_str("</div>\n");

    // Images.
    let reference = resolve(out, name, &r["path"]).and_then(|p| match Image::read(&p) {
        Ok(img) => Some(img),
        Err(e) => {
            eprintln!("report: {name}: reference: {e}");
            None
        }
    });
    let width = reference.as_ref().map(|i| i.width).or_else(|| r["resolution"][0].as_u64().map(|w| w as u32));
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
    for run in &runs {
        let run_name = run["run"].as_str().unwrap_or("run");
        let method = run["method"].as_str().unwrap_or("");
        let _ = write!(
            cards,
            "<figure class=\"card\"><figcaption><b>{}</b> {}<br>{:.2} s, relMSE {}</figcaption>",
            esc(run_name),
            esc(run["settings"].as_str().unwrap_or("")),
            run["seconds_method"].as_f64().unwrap_or(f64::NAN),
            fmt_e(run["rel_mse"].as_f64())
        );
        let Some(path) = resolve(out, name, &run["image"]) else {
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

fn runs_table(h: &mut String, runs: &[Value]) {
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
        let mark = |key: &str| if r[key] == true { " *" } else { "" };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.3}</td>\
             <td class=\"num\">{:.3}</td><td class=\"num\">{}{}</td><td class=\"num\">{}{}</td>\
             <td class=\"num\">{:.4}</td><td class=\"num\">{}</td></tr>",
            esc(r["run"].as_str().unwrap_or("")),
            esc(r["settings"].as_str().unwrap_or("")),
            r["seconds_method"].as_f64().unwrap_or(f64::NAN),
            r["seconds_preprocess"].as_f64().unwrap_or(f64::NAN),
            r["seconds_total"].as_f64().unwrap_or(f64::NAN),
            fmt_e(r["rel_mse"].as_f64()),
            mark("on_noise_floor"),
            fmt_e(r["robust_rel_mse"].as_f64()),
            mark("robust_on_noise_floor"),
            r["mean_lum_ratio"].as_f64().unwrap_or(f64::NAN),
            // Results written before the column existed have no such key.
            r["mean_lum_ratio_unlit"].as_f64().map_or("&ndash;".into(), |v| format!("{v:.4}"))
        );
    }
    h.push_str("</table>\n");
}

/// A method, its colour and its runs' (seconds, error, run name), fastest first.
type Series<'a> = (&'a str, &'a str, Vec<(f64, f64, &'a str)>);

/// Log-log error (`key`) against method seconds, one polyline per method.
fn curve_svg(runs: &[Value], key: &str, label: &str, floor: Option<f64>) -> String {
    const W: f64 = 440.0;
    const H: f64 = 300.0;
    const L: f64 = 64.0;
    const R: f64 = 16.0;
    const T: f64 = 24.0;
    const B: f64 = 44.0;
    let series: Vec<Series> = COLOURS
        .iter()
        .map(|(m, c)| {
            let mut pts: Vec<(f64, f64, &str)> = runs
                .iter()
                .filter(|r| r["method"] == *m)
                .filter_map(|r| {
                    let t = r["seconds_method"].as_f64()?;
                    let e = r[key].as_f64()?;
                    (t > 0.0 && e > 0.0 && t.is_finite() && e.is_finite()).then_some((
                        t,
                        e,
                        r["run"].as_str().unwrap_or(""),
                    ))
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            (*m, *c, pts)
        })
        .filter(|(_, _, p)| !p.is_empty())
        .collect();
    let mut s = format!(
        "<svg class=\"curve\" width=\"{W}\" height=\"{H}\" viewBox=\"0 0 {W} {H}\" role=\"img\">\
         <title>{label} against method seconds (log-log)</title>\n"
    );
    let all: Vec<(f64, f64)> = series.iter().flat_map(|(_, _, p)| p.iter().map(|q| (q.0, q.1))).collect();
    if all.is_empty() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">no runs</text></svg>",
            W / 2.0,
            H / 2.0
        );
        return s;
    }
    let range = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) =
            v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x.log10()), b.max(x.log10())));
        let pad = ((hi - lo) * 0.08).max(0.05);
        (lo - pad, hi + pad)
    };
    let (x0, x1) = range(&mut all.iter().map(|p| p.0));
    let floor = floor.filter(|f| *f > 0.0 && f.is_finite());
    let (y0, y1) = range(&mut all.iter().map(|p| p.1).chain(floor));
    let px = |t: f64| L + (t.log10() - x0) / (x1 - x0) * (W - L - R);
    let py = |e: f64| T + (y1 - e.log10()) / (y1 - y0) * (H - T - B);
    let _ = writeln!(
        s,
        "<rect x=\"{L}\" y=\"{T}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999\"/>",
        W - L - R,
        H - T - B
    );
    for (v, _) in log_ticks(x0, x1) {
        let x = px(v);
        let _ = writeln!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{T}\" x2=\"{x:.1}\" y2=\"{}\" stroke=\"#ddd\"/>\
             <text x=\"{x:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            H - B,
            H - B + 14.0,
            fmt_tick(v)
        );
    }
    for (v, _) in log_ticks(y0, y1) {
        let y = py(v);
        let _ = writeln!(
            s,
            "<line x1=\"{L}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\
             <text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            W - R,
            L - 4.0,
            y + 4.0,
            fmt_tick(v)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">method seconds (preprocess + render)</text>\
         <text x=\"14\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {})\">{label}</text>",
        (L + W - R) / 2.0,
        H - 8.0,
        (T + H - B) / 2.0,
        (T + H - B) / 2.0
    );
    if let Some(f) = floor {
        let y = py(f);
        let _ = writeln!(
            s,
            "<line x1=\"{L}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#000\" stroke-dasharray=\"4 3\"/>\
             <text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\" class=\"small\">noise floor</text>",
            W - R,
            W - R - 4.0,
            y - 4.0
        );
    }
    for (k, (m, c, pts)) in series.iter().enumerate() {
        let line: Vec<String> = pts.iter().map(|(t, e, _)| format!("{:.1},{:.1}", px(*t), py(*e))).collect();
        let _ = write!(
            s,
            "<polyline class=\"method-{m}\" points=\"{}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"2\"/>",
            line.join(" ")
        );
        for (t, e, run) in pts {
            let _ = write!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{c}\"><title>{}: {t:.3} s, {label} {e:.3e}</title></circle>",
                px(*t),
                py(*e),
                esc(run)
            );
        }
        let ly = T + 14.0 + 14.0 * k as f64;
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{:.1}\" x2=\"{}\" y2=\"{:.1}\" stroke=\"{c}\" stroke-width=\"2\"/>\
             <text x=\"{}\" y=\"{:.1}\">{m}</text>",
            W - R - 80.0,
            ly - 4.0,
            W - R - 64.0,
            ly - 4.0,
            W - R - 60.0,
            ly
        );
    }
    s.push_str("</svg>\n");
    s
}

/// Tick values within [lo, hi] (log10 units): the powers of ten, with 2x and 5x when the
/// range holds fewer than two powers. Returns (value, log10 value).
fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let decades = (lo.floor() as i32)..=(hi.ceil() as i32);
    let powers: Vec<(f64, f64)> =
        decades.clone().map(|d| (10f64.powi(d), d as f64)).filter(|(_, l)| *l >= lo && *l <= hi).collect();
    if powers.len() >= 2 {
        return powers;
    }
    decades
        .flat_map(|d| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(d)))
        .map(|v| (v, v.log10()))
        .filter(|(_, l)| *l >= lo && *l <= hi)
        .collect()
}

fn fmt_tick(v: f64) -> String {
    if (1e-2..1e4).contains(&v) {
        format!("{}", (v * 1e4).round() / 1e4)
    } else {
        format!("{v:.0e}")
    }
}

fn fmt_e(v: Option<f64>) -> String {
    v.map_or("&ndash;".into(), |v| format!("{v:.3e}"))
}

/// Box-downsamples (or max-pools, for sample masks) by an integer factor.
fn shrink(img: &Image, factor: u32, max: bool) -> Image {
    if factor <= 1 || img.width < factor || img.height < factor {
        return img.clone();
    }
    if !max {
        return img.downsample(factor);
    }
    let (w, h) = (img.width / factor, img.height / factor);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut m = Vec3::ZERO;
            for dy in 0..factor {
                for dx in 0..factor {
                    m = m.max(img.get(x * factor + dx, y * factor + dy));
                }
            }
            pixels.push(m);
        }
    }
    Image::from_pixels(w, h, pixels)
}

/// Red where the mask is set, over the dimmed background.
fn overlay(back: &Image, mask: &Image) -> Image {
    let (w, h) = (back.width.min(mask.width), back.height.min(mask.height));
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let set = mask.get(x, y).max_element() > 0.0;
            pixels.push(if set { Vec3::new(1.0, 0.05, 0.05) } else { back.get(x, y) * 0.35 });
        }
    }
    Image::from_pixels(w, h, pixels)
}

/// `<img>` with the image as an sRGB PNG data URI, shown `display_width` pixels wide.
fn img_tag(id: &str, img: &Image, alt: &str, display_width: u32) -> anyhow::Result<String> {
    let id = if id.is_empty() { String::new() } else { format!(" id=\"{}\"", esc(id)) };
    let w = display_width.max(1);
    let h = (img.height as u64 * w as u64 / img.width.max(1) as u64).max(1);
    Ok(format!("<img{id} src=\"{}\" width=\"{w}\" height=\"{h}\" alt=\"{}\">", jpeg_data_uri(img)?, esc(alt)))
}

/// The image as `data:image/jpeg;base64,...`, tonemapped by `parallax_core::image::png`.
fn jpeg_data_uri(img: &Image) -> anyhow::Result<String> {
    let rgb = image::png::to_rgb8(img, &ToneMap::default());
    let mut bytes = Vec::new();
    ::image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, JPEG_QUALITY)
        .encode_image(&rgb)
        .context("encoding a report image as JPEG")?;
    Ok(format!("data:image/jpeg;base64,{}", base64(&bytes)))
}

fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        s.push(T[(n >> 18) as usize & 63] as char);
        s.push(T[(n >> 12) as usize & 63] as char);
        s.push(if c.len() > 1 { T[(n >> 6) as usize & 63] as char } else { '=' });
        s.push(if c.len() > 2 { T[n as usize & 63] as char } else { '=' });
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

const CSS: &str = r#"body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.3em; margin-top: 1.5em; border-bottom: 1px solid #ccc; }
.meta { color: #555; margin: 0.2em 0; } .error { color: #b00; }
table { border-collapse: collapse; margin: 0.6em 0; }
td, th { border: 1px solid #ccc; padding: 2px 6px; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.plots { display: flex; flex-wrap: wrap; gap: 1em; margin: 0.8em 0; }
svg.curve { font-size: 11px; background: #fff; } svg .small { font-size: 10px; }
img { image-rendering: pixelated; display: block; }
.cards { display: flex; flex-wrap: wrap; gap: 0.8em; align-items: flex-start; }
.card { margin: 0; padding: 4px; border: 1px solid #ddd; background: #fafafa; }
.card figcaption, .card .label { font-size: 12px; margin: 2px 0; }
.compare { margin: 0.8em 0; }
.slider { position: relative; line-height: 0; margin-top: 4px; }
.slider img { width: 100%; height: auto; }
.slider .top { position: absolute; top: 0; right: 0; height: 100%; width: 50%; overflow: hidden; border-left: 2px solid #fff; }
.slider .top img { position: absolute; top: 0; right: 0; height: 100%; width: auto; max-width: none; }
"#;

/// The before/after sliders; sets `data-report-ready` on the body once done.
const JS: &str = r#"(function () {
  function setup() {
    document.querySelectorAll('.compare').forEach(function (c) {
      var ref = document.getElementById(c.dataset.ref);
      var slider = c.querySelector('.slider');
      var imgs = slider.querySelectorAll('img');
      var top = slider.querySelector('.top');
      var select = c.querySelector('select');
      var range = c.querySelector('input');
      if (!ref) { return; }
      imgs[0].src = ref.src;
      function show() {
        var run = document.getElementById(select.value);
        if (run) { imgs[1].src = run.src; }
        imgs[1].style.width = slider.clientWidth + 'px';
        top.style.width = (100 - range.value) + '%';
      }
      select.addEventListener('change', show);
      range.addEventListener('input', show);
      show();
    });
    document.body.dataset.reportReady = '1';
  }
  if (document.readyState === 'loading') {
    document.addEventListener('DOMContentLoaded', setup);
  } else {
    setup();
  }
})();
"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_pads() {
        assert_eq!(base64(b"Man"), "TWFu");
        assert_eq!(base64(b"Ma"), "TWE=");
        assert_eq!(base64(b"M"), "TQ==");
        assert_eq!(base64(b""), "");
    }

    #[test]
    fn log_ticks_cover_the_range() {
        let t: Vec<f64> = log_ticks(-3.2, -0.5).iter().map(|t| t.0).collect();
        assert_eq!(t, [1e-3, 1e-2, 1e-1]);
        let t: Vec<f64> = log_ticks(0.1, 0.9).iter().map(|t| t.0).collect();
        assert_eq!(t, [2.0, 5.0]);
    }

    #[test]
    fn max_pooling_keeps_isolated_samples() {
        let mut m = Image::new(4, 4);
        m.pixels[5] = Vec3::ONE;
        assert_eq!(shrink(&m, 2, true).get(0, 0), Vec3::ONE);
        assert!(shrink(&m, 2, false).get(0, 0).x < 1.0);
    }
}
