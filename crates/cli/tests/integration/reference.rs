//! The path tracer against Mitsuba 3 on the Cornell box (`../shared/references`): at the
//! same spp, our relMSE against Mitsuba's high-spp reference must be no worse than 1.2x
//! Mitsuba's own 64-spp render's, and the mean luminance within 1%. Slow: run with
//! `cargo test --release -p parallax-cli -- --ignored`.

use parallax_core::image::{metrics, Image};

use crate::{parallax, scratch, shared_dir};

#[test]
#[ignore = "slow: renders 256x256 at 64 spp; run with --release -- --ignored"]
fn cornell_box_matches_mitsuba_at_equal_spp() {
    let Some(shared) = shared_dir() else {
        eprintln!("skipped: ../shared is not present");
        return;
    };
    let dir = shared.join("references/cornell-box-mitsuba3");
    let out = scratch("cbox64.exr");
    let o = parallax(&[
        "render",
        dir.join("scene-mi3.xml").to_str().unwrap(),
        "--spp",
        "64",
        "--seed",
        "1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ours = Image::read(&out).unwrap();
    let reference = Image::read(&dir.join("ref.exr")).unwrap();
    let mitsuba64 = Image::read(&dir.join("spp64.exr")).unwrap();
    let c_ours = metrics::compare(&ours, &reference).unwrap();
    let c_mitsuba = metrics::compare(&mitsuba64, &reference).unwrap();
    let ratio = c_ours.rel_mse / c_mitsuba.rel_mse;
    eprintln!(
        "cornell 64 spp: relMSE ours {:.5}, mitsuba {:.5}, ratio {ratio:.3}; mean luminance ratio ours {:.5}, mitsuba {:.5}",
        c_ours.rel_mse, c_mitsuba.rel_mse, c_ours.mean_luminance_ratio, c_mitsuba.mean_luminance_ratio
    );
    assert!(ratio <= 1.2, "relMSE ratio {ratio}");
    assert!(
        (c_ours.mean_luminance_ratio - 1.0).abs() < 0.01,
        "mean luminance ratio {}",
        c_ours.mean_luminance_ratio
    );
}
