//! Portable float map: a text header (`PF`, size, scale with the sign giving the byte
//! order) then RGB f32 rows from the bottom up.

use std::io::{BufWriter, Read, Write};
use std::path::Path;

use glam::Vec3;

use super::{Image, ImageError};

pub fn write(path: &Path, image: &Image) -> Result<(), ImageError> {
    let file = std::fs::File::create(path).map_err(|e| ImageError::io(path, e))?;
    let mut w = BufWriter::new(file);
    let io = |e: std::io::Error| ImageError::io(path, e);
    write!(w, "PF\n{} {}\n-1.0\n", image.width, image.height).map_err(io)?;
    for y in (0..image.height).rev() {
        for x in 0..image.width {
            let p = image.get(x, y);
            for c in [p.x, p.y, p.z] {
                w.write_all(&c.to_le_bytes()).map_err(io)?;
            }
        }
    }
    w.flush().map_err(io)
}

pub fn read(path: &Path) -> Result<Image, ImageError> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(|e| ImageError::io(path, e))?;
    let bad = |m: &str| ImageError::io(path, format!("not a valid PFM file: {m}"));
    // Three whitespace-separated header tokens after the magic, then one whitespace byte.
    let mut tokens = Vec::new();
    let mut pos = 0;
    while tokens.len() < 4 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err(bad("truncated header"));
        }
        tokens.push(String::from_utf8_lossy(&bytes[start..pos]).into_owned());
    }
    pos += 1;
    if tokens[0] != "PF" {
        return Err(bad("only colour PFM (PF) is supported"));
    }
    let width: u32 = tokens[1].parse().map_err(|_| bad("bad width"))?;
    let height: u32 = tokens[2].parse().map_err(|_| bad("bad height"))?;
    let scale: f32 = tokens[3].parse().map_err(|_| bad("bad scale"))?;
    let little = scale < 0.0;
    let count = width as usize * height as usize;
    let data = bytes.get(pos..).unwrap_or(&[]);
    if data.len() < count * 12 {
        return Err(bad("truncated pixel data"));
    }
    let mut pixels = vec![Vec3::ZERO; count];
    for (i, chunk) in data.chunks_exact(12).take(count).enumerate() {
        let f = |k: usize| {
            let b = [chunk[k], chunk[k + 1], chunk[k + 2], chunk[k + 3]];
            if little {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }
        };
        let (x, y_from_bottom) = (i % width as usize, i / width as usize);
        let y = height as usize - 1 - y_from_bottom;
        pixels[y * width as usize + x] = Vec3::new(f(0), f(4), f(8));
    }
    Ok(Image::from_pixels(width, height, pixels))
}
