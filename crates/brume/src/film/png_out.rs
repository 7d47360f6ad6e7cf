//! The tone-mapped 8-bit sRGB PNG preview.

use super::{write_with, Film, ToneSettings};
use std::path::Path;

/// Write the film's mean radiance as an sRGB PNG through `tone`.
pub fn write_png(film: &Film, tone: &ToneSettings, path: &Path) -> crate::Result<()> {
    let mut img = image::RgbImage::new(film.width, film.height);
    for y in 0..film.height {
        for x in 0..film.width {
            let (c, _) = film.mean(x, y);
            img.put_pixel(x, y, image::Rgb(tone.apply(c)));
        }
    }
    write_with(path, |w| {
        img.write_to(w, image::ImageFormat::Png)
            .map_err(|e| crate::Error::Image {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    })
}
