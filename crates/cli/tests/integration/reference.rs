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

/// The fast companion of the test above, in the default run: the same scene at a quarter of
/// the resolution (each pixel covers a 4x4 block of the reference's, and with a box filter
/// it estimates exactly the block's mean), against the reference downsampled 4x. The mean
/// luminance must agree within 1% (our standard error here is about 0.3%), and the relMSE
/// must stay within 1.5x of what the same number of Mitsuba samples gives: Mitsuba's 64-spp
/// image downsampled has 1024 samples per block against our 64, so its relMSE is scaled by
/// 1024/64 (relMSE of an unbiased estimate is inversely proportional to the sample count).
#[test]
fn cornell_box_quarter_resolution_agrees_with_mitsuba() {
    let Some(shared) = shared_dir() else {
        eprintln!("skipped: ../shared is not present");
        return;
    };
    let dir = shared.join("references/cornell-box-mitsuba3");
    let out = scratch("cbox-quarter.exr");
    let o = parallax(&[
        "render",
        dir.join("scene-mi3.xml").to_str().unwrap(),
        "-D",
        "res=64",
        "--spp",
        "64",
        "--seed",
        "5",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ours = Image::read(&out).unwrap();
    let reference = Image::read(&dir.join("ref.exr")).unwrap().downsample(4);
    let mitsuba = Image::read(&dir.join("spp64.exr")).unwrap().downsample(4);
    let c_ours = metrics::compare(&ours, &reference).unwrap();
    let c_mitsuba = metrics::compare(&mitsuba, &reference).unwrap();
    let expected = c_mitsuba.rel_mse * 1024.0 / 64.0;
    eprintln!(
        "cornell quarter: relMSE {:.5} (Mitsuba-equivalent {expected:.5}), mean luminance ratio {:.5}",
        c_ours.rel_mse, c_ours.mean_luminance_ratio
    );
    assert!(
        (c_ours.mean_luminance_ratio - 1.0).abs() < 0.01,
        "mean luminance ratio {}",
        c_ours.mean_luminance_ratio
    );
    assert!(c_ours.rel_mse < 1.5 * expected, "relMSE {} vs Mitsuba-equivalent {expected}", c_ours.rel_mse);
}
