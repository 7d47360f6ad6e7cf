//! PNG line plots on log–log axes (plotters, bitmap backend, text through ab_glyph).
//!
//! Text needs a TrueType font: `BRUME_FONT` (a `.ttf` path) when set, else the first of a few
//! usual system locations (DejaVu Sans, Liberation Sans, Arial). Without one, the plots are
//! drawn without text (lines and grid only) and [`font_found`] says so.

use brume::{Error, Result};
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Register a font once; whether one was found.
pub fn font_found() -> bool {
    static FOUND: OnceLock<bool> = OnceLock::new();
    *FOUND.get_or_init(|| {
        let env = std::env::var_os("BRUME_FONT").map(std::path::PathBuf::from);
        let candidates = env
            .into_iter()
            .chain(FONT_CANDIDATES.iter().map(std::path::PathBuf::from));
        for path in candidates {
            let Ok(bytes) = std::fs::read(&path) else {
                continue;
            };
            // Registered once for the life of the process (plotters needs 'static bytes).
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                return true;
            }
        }
        false
    })
}

/// Line colours, in series order.
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(0, 0, 0),
];

/// One line of a plot.
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// What to draw.
pub struct Plot<'a> {
    pub title: &'a str,
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    pub lines: &'a [Line],
}

fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if hi <= 0.0 {
        return None;
    }
    if hi <= lo * 1.01 {
        return Some((lo / 2.0, hi * 2.0));
    }
    Some((lo / 1.3, hi * 1.3))
}

fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::Invalid(format!("cannot draw a plot: {e:?}"))
}

/// Draw `plot` on log–log axes to a PNG at `path` (width × height pixels). Points that are not
/// positive and finite are left out.
pub fn log_log(path: &Path, plot: &Plot, (width, height): (u32, u32)) -> Result<()> {
    let text = font_found();
    let xs = range(plot.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
    let ys = range(plot.lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)));
    let ((x0, x1), (y0, y1)) = (xs.unwrap_or((0.1, 10.0)), ys.unwrap_or((0.1, 10.0)));
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut builder = ChartBuilder::on(&root);
        builder.margin(12);
        if text {
            builder
                .caption(plot.title, ("sans-serif", 20))
                .x_label_area_size(42)
                .y_label_area_size(64);
        }
        let mut chart = builder
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(plot_error)?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(235, 235, 235));
        if text {
            mesh.x_desc(plot.x_desc)
                .y_desc(plot.y_desc)
                .x_labels(6)
                .y_labels(6)
                .x_label_formatter(&|v| super::report::sig(*v))
                .y_label_formatter(&|v| super::report::sig(*v))
                .label_style(("sans-serif", 13));
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(plot_error)?;
        for (i, line) in plot.lines.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let pts: Vec<(f64, f64)> = line
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
                .collect();
            let series = chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(plot_error)?;
            if text {
                series.label(line.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.filled())))
                .map_err(plot_error)?;
        }
        if text && !plot.lines.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    brume::film::write_atomically(path, |tmp| {
        image::save_buffer_with_format(
            tmp,
            &buf,
            width,
            height,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| Error::Invalid(format!("{}: cannot write the plot: {e}", tmp.display())))
    })
}
