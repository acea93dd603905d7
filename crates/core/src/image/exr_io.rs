//! OpenEXR through the `exr` crate. The beauty image goes in the default `R`, `G`, `B`
//! channels (what every viewer shows); extra layers are channel groups (`albedo.R`, ...).

use std::path::Path;

use exr::prelude::{AnyChannel, AnyChannels, Encoding, FlatSamples, LayerAttributes, SmallVec};
use glam::Vec3;

use super::{Image, ImageError, Layers};

fn channels_of(prefix: &str, image: &Image, names: [&str; 3]) -> [AnyChannel<FlatSamples>; 3] {
    names.map(|n| {
        let idx = match n {
            "R" | "X" => 0,
            "G" | "Y" => 1,
            _ => 2,
        };
        let name = if prefix.is_empty() { n.to_string() } else { format!("{prefix}.{n}") };
        AnyChannel::new(name.as_str(), FlatSamples::F32(image.pixels.iter().map(|p| p[idx]).collect()))
    })
}

pub fn write(path: &Path, beauty: &Image, layers: &Layers<'_>) -> Result<(), ImageError> {
    let mut list: Vec<AnyChannel<FlatSamples>> = channels_of("", beauty, ["R", "G", "B"]).into();
    for (name, img) in &layers.named {
        if img.width != beauty.width || img.height != beauty.height {
            return Err(ImageError::SizeMismatch(beauty.width, beauty.height, img.width, img.height));
        }
        let axes = if *name == "normal" { ["X", "Y", "Z"] } else { ["R", "G", "B"] };
        list.extend(channels_of(name, img, axes));
    }
    let layer = exr::prelude::Layer::new(
        (beauty.width as usize, beauty.height as usize),
        LayerAttributes::default(),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(list)),
    );
    use exr::prelude::WritableImage;
    exr::prelude::Image::from_layer(layer).write().to_file(path).map_err(|e| ImageError::io(path, e))
}

pub fn read(path: &Path) -> Result<Image, ImageError> {
    read_layer(path, "")
}

/// The layer `name` (channels `name.R`, `name.G`, `name.B`; "" for the beauty `R`, `G`, `B`).
pub fn read_layer(path: &Path, name: &str) -> Result<Image, ImageError> {
    let image = exr::prelude::read_first_flat_layer_from_file(path).map_err(|e| ImageError::io(path, e))?;
    let layer = &image.layer_data;
    let (w, h) = (layer.size.0, layer.size.1);
    let find = |name: &str| layer.channel_data.list.iter().find(|c| c.name.to_string() == name);
    let mut pixels = vec![Vec3::ZERO; w * h];
    let prefix = if name.is_empty() { String::new() } else { format!("{name}.") };
    for (k, c) in ["R", "G", "B"].iter().enumerate() {
        let channel = format!("{prefix}{c}");
        let ch = find(&channel).ok_or_else(|| ImageError::io(path, format!("no channel {channel}")))?;
        for (i, v) in ch.sample_data.values_as_f32().enumerate().take(w * h) {
            pixels[i][k] = v;
        }
    }
    Ok(Image::from_pixels(w as u32, h as u32, pixels))
}
