//! `OUT/report.html` of `parallax bench SCENE...` on a tiny Cornell box: self-contained
//! (PNG data URIs, inline SVG, no network), rewritten by `--report-only`, and, when a
//! headless Chromium is available, loaded with its script run.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::{parallax, scratch, workspace_root};

#[test]
fn bench_writes_a_self_contained_report() {
    let scene = workspace_root().join("scenes/cornell-box.xml");
    let scene = scene.to_str().unwrap();
    let reference = scratch("report-ref.exr");
    let o = parallax(&[
        "render",
        scene,
        "-D",
        "res=16",
        "--spp",
        "32",
        "--seed",
        "5",
        "-o",
        reference.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let out = scratch("report-out");
    let o = parallax(&[
        "bench",
        scene,
        "--quick",
        "-D",
        "res=16",
        "--reference",
        reference.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = out.join("report.html");
    let html = std::fs::read_to_string(&report).expect("the bench writes report.html");
    check_static(&html, 1);

    // --report-only rebuilds it from the folder alone.
    std::fs::remove_file(&report).unwrap();
    let o = parallax(&["bench", "--report-only", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = std::fs::read_to_string(&report).expect("--report-only writes report.html");
    check_static(&again, 1);
    // It cannot be mixed with scenes.
    assert!(!parallax(&["bench", scene, "--report-only", out.to_str().unwrap()]).status.success());

    let Some(chromium) = chromium() else {
        eprintln!(
            "report test: no chromium on PATH (install Debian's chromium, or run as root with CI set): \
             skipping the headless-browser check"
        );
        return;
    };
    let dom = dump_dom(&chromium, &report);
    assert!(dom.contains(r#"data-report-ready="1""#), "the report's script did not run:\n{}", head(&dom));
    let count = |s: &str, pat: &str| s.matches(pat).count();
    assert!(count(&dom, "<svg") >= 2, "{}", head(&dom));
    assert!(count(&dom, "<img") >= count(&html, "<img"), "{}", head(&dom));
    // The slider's images get their sources from the script.
    assert!(count(&dom, "data:image/jpeg") > count(&html, "data:image/jpeg"), "{}", head(&dom));
}

/// What every report must hold: images as JPEG data URIs, inline SVG per scene, no URLs.
fn check_static(html: &str, scenes: usize) {
    assert!(html.starts_with("<!DOCTYPE html>"), "{}", head(html));
    // Reference + 8 runs, error maps of the 8 runs, samples/records layers of the 4
    // decomp and irrcache runs.
    let images = html.matches("<img id=").count() + html.matches("<img src=\"data:image/jpeg").count();
    assert!(html.matches("src=\"data:image/jpeg;base64,").count() >= 9 + 8 + 4, "{}", head(html));
    assert!(images >= 21, "{images} images");
    assert!(html.matches("<svg").count() >= 2 * scenes);
    assert!(html.matches("<polyline").count() >= 8, "one curve per method and metric");
    assert!(html.contains("samples layer") && html.contains("records layer"));
    assert_eq!(html.matches("mean lum. without emitters</th>").count(), scenes, "one runs table per scene");
    assert!(html.contains("<script>") && html.contains("irrcache / decomp"));
    assert!(!html.contains("http://") && !html.contains("https://"), "the report must not reach the network");
    assert!(html.len() < 2_000_000, "{} bytes", html.len());
}

fn head(s: &str) -> &str {
    &s[..s.len().min(2000)]
}

fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?).map(|d| d.join(name)).find(|p| p.is_file())
}

/// `chromium` or `chromium-browser` on PATH; when missing and running as root in CI,
/// Debian's `chromium` and `chromium-driver` are installed first.
fn chromium() -> Option<PathBuf> {
    let find = || on_path("chromium").or_else(|| on_path("chromium-browser"));
    if let Some(p) = find() {
        return Some(p);
    }
    let root =
        Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    if !(root && std::env::var_os("CI").is_some() && on_path("apt-get").is_some()) {
        return None;
    }
    eprintln!("report test: installing chromium with apt-get (CI, root)");
    let install = || {
        Command::new("apt-get")
            .args(["install", "-y", "-qq", "chromium", "chromium-driver"])
            .env("DEBIAN_FRONTEND", "noninteractive")
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if !install() {
        let _ = Command::new("apt-get").args(["update", "-qq"]).stdout(Stdio::null()).status();
        if !install() {
            eprintln!("report test: apt-get could not install chromium");
        }
    }
    find()
}

/// The DOM after load, from `chromium --headless --dump-dom` (killed after 60 s).
fn dump_dom(chromium: &Path, report: &Path) -> String {
    let profile = scratch("report-chromium-profile");
    let stdout = scratch("report-dom.html");
    let mut child = Command::new(chromium)
        .args(["--headless", "--disable-gpu", "--no-sandbox", "--no-first-run"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", report.canonicalize().unwrap().display()))
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "chromium failed: {status}");
            break;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium --dump-dom took over 60 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    std::fs::read_to_string(&stdout).unwrap()
}
