//! `parallax compare IMAGE REFERENCE`: the error metrics of `parallax_core::image::metrics`.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use parallax_core::image::{self, metrics, Image, Layers};

#[derive(Args)]
pub struct CompareArgs {
    /// The image to judge (.exr or .pfm).
    pub image: PathBuf,
    /// The reference (.exr or .pfm).
    pub reference: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write a false-colour map of per-pixel relMSE (log scale, 1e-4 black to 1 white).
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
}

pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let img = Image::read(&args.image)?;
    let reference = Image::read(&args.reference)?;
    let c = metrics::compare(&img, &reference)?;
    if let Some(map) = &args.map {
        let m = metrics::error_map(&img, &reference)?;
        image::write(map, &m, &Layers::default()).with_context(|| format!("writing {}", map.display()))?;
    }
    if args.json {
        let v = serde_json::json!({
            "image": args.image, "reference": args.reference,
            "rmse": c.rmse, "rel_mse": c.rel_mse, "robust_rel_mse": c.robust_rel_mse,
            "mean_luminance_ratio": c.mean_luminance_ratio,
            "mean_luminance_difference": c.mean_luminance_ratio - 1.0,
            "mean_luminance_ratio_unlit": c.mean_luminance_ratio_unlit,
            "bright_pixels": c.bright_pixels,
            "nonfinite_pixels": c.nonfinite_pixels,
        });
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        outln!("RMSE                 {:.6}", c.rmse);
        outln!("relMSE (eps 0.01)    {:.6}", c.rel_mse);
        outln!(
            "robust relMSE        {:.6}   (4x downsampled, worst 0.1% of blocks dropped)",
            c.robust_rel_mse
        );
        outln!(
            "mean luminance ratio {:.5}   ({:+.3}%)",
            c.mean_luminance_ratio,
            (c.mean_luminance_ratio - 1.0) * 100.0
        );
        if c.bright_pixels > 0 {
            outln!(
                "  without emitters   {:.5}   ({:+.3}%; {} pixels at or beside reference pixels over {}x its mean left out)",
                c.mean_luminance_ratio_unlit,
                (c.mean_luminance_ratio_unlit - 1.0) * 100.0,
                c.bright_pixels,
                metrics::BRIGHT_FACTOR
            );
        }
        if c.nonfinite_pixels > 0 {
            outln!("non-finite pixels    {}", c.nonfinite_pixels);
        }
    }
    Ok(())
}
