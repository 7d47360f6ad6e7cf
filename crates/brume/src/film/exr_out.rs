//! Linear OpenEXR output (and input, for tests and tools): float32 channels with named header
//! attributes. Channels are flat and may carry a layer prefix (`depth.Z`, `R.stderr`), the
//! convention Nuke and Blender read as layers.

use super::write_with;
use exr::prelude::*;
use std::path::Path;

/// A header attribute value.
#[derive(Clone, Debug, PartialEq)]
pub enum ExrMeta {
    Int(i32),
    Float(f64),
    Text(String),
}

/// A float32 image: named channels of `width × height` samples, row-major, top row first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExrImage {
    pub width: usize,
    pub height: usize,
    pub channels: Vec<(String, Vec<f32>)>,
    pub attributes: Vec<(String, ExrMeta)>,
}

impl ExrImage {
    /// The samples of channel `name`, if present.
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        self.channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// The attribute `name`, if present.
    pub fn attribute(&self, name: &str) -> Option<&ExrMeta> {
        self.attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }
}

/// Where an image's pixels sit in a larger frame: the EXR data window starts at `origin` inside
/// a display window of `display` pixels at (0, 0) (a crop of a `display`-sized render).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExrWindow {
    pub origin: (i32, i32),
    pub display: (usize, usize),
}

/// Write `img` to `path` (atomically), ZIP-compressed (lossless).
pub fn write_exr(img: &ExrImage, path: &Path) -> crate::Result<()> {
    write_exr_window(img, None, path)
}

/// [`write_exr`] with the data window at `window.origin` inside the display window (default:
/// both windows are the image).
pub fn write_exr_window(
    img: &ExrImage,
    window: Option<ExrWindow>,
    path: &Path,
) -> crate::Result<()> {
    let err = |e: exr::error::Error| crate::Error::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    for (name, data) in &img.channels {
        if data.len() != img.width * img.height {
            return Err(crate::Error::Invalid(format!(
                "EXR channel {name}: {} samples for a {}×{} image",
                data.len(),
                img.width,
                img.height
            )));
        }
    }
    let channels: Vec<AnyChannel<FlatSamples>> = img
        .channels
        .iter()
        .map(|(n, d)| AnyChannel::new(n.as_str(), FlatSamples::F32(d.clone())))
        .collect();
    let mut attrs = LayerAttributes::default();
    for (k, v) in &img.attributes {
        let value = match v {
            ExrMeta::Int(i) => AttributeValue::I32(*i),
            ExrMeta::Float(f) => AttributeValue::F64(*f),
            ExrMeta::Text(t) => AttributeValue::Text(Text::from(t.as_str())),
        };
        attrs.other.insert(Text::from(k.as_str()), value);
    }
    let w = window.unwrap_or(ExrWindow {
        origin: (0, 0),
        display: (img.width, img.height),
    });
    attrs.layer_position = Vec2(w.origin.0, w.origin.1);
    let layer = Layer::new(
        (img.width, img.height),
        attrs,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels.into()),
    );
    let display = IntegerBounds::new(Vec2(0, 0), Vec2(w.display.0, w.display.1));
    let image = Image::new(ImageAttributes::new(display), layer);
    write_with(path, |w| image.write().to_buffered(w).map_err(err))
}

/// The custom header attributes of the first layer of an EXR file (`brume/spp`, …), sorted by
/// name, without decoding its pixels.
pub fn read_exr_attributes(path: &Path) -> crate::Result<Vec<(String, ExrMeta)>> {
    let err = |e: exr::error::Error| crate::Error::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    crate::input::regular_len(path)?;
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(err)?;
    let header = meta.headers.first().ok_or_else(|| crate::Error::Image {
        path: path.to_path_buf(),
        message: "the file has no layers".into(),
    })?;
    let mut out: Vec<(String, ExrMeta)> = header
        .own_attributes
        .other
        .iter()
        .filter_map(|(k, v)| {
            let value = match v {
                AttributeValue::I32(i) => ExrMeta::Int(*i),
                AttributeValue::F64(f) => ExrMeta::Float(*f),
                AttributeValue::F32(f) => ExrMeta::Float(*f as f64),
                AttributeValue::Text(t) => ExrMeta::Text(t.to_string()),
                _ => return None,
            };
            Some((k.to_string(), value))
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Bytes per channel sample while an EXR file is read: the decoder's sample (at most 4 bytes) and
/// its f32 copy in [`ExrImage`].
const DECODED_BYTES_PER_SAMPLE: u64 = 8;

/// Read every float channel and the custom attributes of the first layer of an EXR file; an image
/// whose header claims more than the machine's memory is refused before decoding.
pub fn read_exr(path: &Path) -> crate::Result<ExrImage> {
    Ok(read_exr_window(path)?.0)
}

/// [`read_exr`], with where the data window sits in the display window.
pub fn read_exr_window(path: &Path) -> crate::Result<(ExrImage, ExrWindow)> {
    let err = |e: exr::error::Error| crate::Error::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    crate::input::regular_len(path)?;
    // The decoder allocates every layer's samples from the header's data window before reading
    // any: a few bytes can claim terabytes (found by fuzzing, issue 17). Refuse what cannot fit.
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(err)?;
    let decoded = meta
        .headers
        .iter()
        .map(|h| {
            (h.layer_size.area() as u64)
                .saturating_mul(h.channels.list.len() as u64)
                .saturating_mul(DECODED_BYTES_PER_SAMPLE)
        })
        .fold(0, u64::saturating_add);
    crate::grid::budget::MemoryBudget::system_default()
        .check(&format!("the EXR image {}", path.display()), decoded)?;
    let image = read_all_flat_layers_from_file(path).map_err(err)?;
    let layer = image
        .layer_data
        .first()
        .ok_or_else(|| crate::Error::Image {
            path: path.to_path_buf(),
            message: "the file has no layers".into(),
        })?;
    let size = layer.size;
    let mut out = ExrImage {
        width: size.0,
        height: size.1,
        ..Default::default()
    };
    for ch in &layer.channel_data.list {
        let data: Vec<f32> = ch.sample_data.values_as_f32().collect();
        out.channels.push((ch.name.to_string(), data));
    }
    for (k, v) in &layer.attributes.other {
        let value = match v {
            AttributeValue::I32(i) => ExrMeta::Int(*i),
            AttributeValue::F64(f) => ExrMeta::Float(*f),
            AttributeValue::F32(f) => ExrMeta::Float(*f as f64),
            AttributeValue::Text(t) => ExrMeta::Text(t.to_string()),
            _ => continue,
        };
        out.attributes.push((k.to_string(), value));
    }
    out.attributes.sort_by(|a, b| a.0.cmp(&b.0));
    let pos = layer.attributes.layer_position;
    let disp = image.attributes.display_window;
    let window = ExrWindow {
        origin: (pos.0 - disp.position.0, pos.1 - disp.position.1),
        display: (disp.size.0, disp.size.1),
    };
    Ok((out, window))
}
