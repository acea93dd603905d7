//! The report's error-versus-time curves: inline SVG on log-log axes, one polyline per
//! method, the noise floor dashed.

use std::fmt::Write as _;

use crate::results::RunRecord;

use super::{esc, COLOURS};

/// A method, its colour and its runs' (seconds, error, run name), fastest first.
type Series<'a> = (&'a str, &'a str, Vec<(f64, f64, &'a str)>);

/// Log-log error (`key`) against method seconds, one polyline per method.
pub(super) fn curve_svg(runs: &[RunRecord], key: &str, label: &str, floor: Option<f64>) -> String {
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
                .filter(|r| r.method == *m)
                .filter_map(|r| {
                    let (t, e) = (r.seconds_method, r.error(key));
                    (t > 0.0 && e > 0.0 && t.is_finite() && e.is_finite()).then_some((t, e, r.run.as_str()))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_cover_the_range() {
        let t: Vec<f64> = log_ticks(-3.2, -0.5).iter().map(|t| t.0).collect();
        assert_eq!(t, [1e-3, 1e-2, 1e-1]);
        let t: Vec<f64> = log_ticks(0.1, 0.9).iter().map(|t| t.0).collect();
        assert_eq!(t, [2.0, 5.0]);
    }
}
