//! Line plots with a spread band, in the style of the paper's Figures 6–15, as PNG (with
//! the bundled DejaVu Sans, so text renders without system fonts) and SVG.

use super::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::OnceLock;

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

fn register_font() -> Result<(), ReportError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(ReportError::Plot(
            "the bundled font cannot be loaded".into(),
        ))
    }
}

/// The paper's palette order (matplotlib's tab10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One line with its band.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub label: String,
    pub x: Vec<f64>,
    pub mean: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Vertical markers (x, label), e.g. stage boundaries.
    pub markers: Vec<(f64, String)>,
    /// Keep the y axis at least [0, 1] (fractions).
    pub unit_y: bool,
}

pub const SIZE: (u32, u32) = (1100, 680);

/// Write `fig` as `<stem>.png` and `<stem>.svg` in `dir`; returns the two paths. Both are
/// drawn in memory and written atomically, so an interrupted report leaves the old plots or
/// the new ones, never half a file.
pub fn save(fig: &Figure, dir: &Path, stem: &str) -> Result<Vec<std::path::PathBuf>, ReportError> {
    register_font()?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    fn plot_err(path: &Path) -> impl Fn(String) -> ReportError + '_ {
        move |e| ReportError::Plot(format!("{}: {e}", path.display()))
    }
    let mut rgb = vec![0u8; SIZE.0 as usize * SIZE.1 as usize * 3];
    draw(
        BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(),
        fig,
    )
    .map_err(plot_err(&png))?;
    let mut svg_text = String::new();
    draw(
        SVGBackend::with_string(&mut svg_text, SIZE).into_drawing_area(),
        fig,
    )
    .map_err(plot_err(&svg))?;
    let write = |path: &Path, bytes: &[u8]| {
        crate::atomic::write(path, bytes).map_err(|source| ReportError::Io {
            path: path.to_path_buf(),
            source,
        })
    };
    write(&png, &png_rgb(&rgb).map_err(plot_err(&png))?)?;
    write(&svg, svg_text.as_bytes())?;
    Ok(vec![png, svg])
}

/// An RGB buffer of [`SIZE`] as PNG bytes.
fn png_rgb(rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, SIZE.0, SIZE.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Per-row filter choice (as the image crate did): a third of the fixed filter's size.
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = enc.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

fn range(fig: &Figure) -> ((f64, f64), (f64, f64)) {
    let xs = fig.curves.iter().flat_map(|c| c.x.iter().copied());
    let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let ys = fig
        .curves
        .iter()
        .flat_map(|c| c.lo.iter().chain(&c.hi).copied())
        .filter(|y| y.is_finite());
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if fig.unit_y {
        y0 = y0.min(0.0);
        y1 = y1.max(1.0);
    }
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let pad = 0.03 * (y1 - y0);
    ((x0, x1), (y0 - pad, y1 + pad))
}

/// Whole numbers without a decimal point (episodes), others with up to 3 decimals.
fn format_tick(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{x:.0}")
    } else {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(s)?;
    let ((x0, x1), (y0, y1)) = range(fig);
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, (FONT, 26))
        .margin(18)
        .x_label_area_size(56)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 19))
        .light_line_style(RGBColor(246, 246, 246))
        .bold_line_style(RGBColor(220, 220, 220))
        .x_label_formatter(&|x| format_tick(*x))
        .draw()
        .map_err(s)?;
    for (x, label) in &fig.markers {
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(*x, y0), (*x, y1)],
                6,
                5,
                grey.stroke_width(1),
            ))
            .map_err(s)?;
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                (*x, y1),
                (FONT, 15).into_font().color(&grey),
            )))
            .map_err(s)?;
    }
    for (i, c) in fig.curves.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        if c.x.len() > 1 {
            let band: Vec<(f64, f64)> =
                c.x.iter()
                    .zip(&c.hi)
                    .map(|(x, y)| (*x, *y))
                    .chain(c.x.iter().zip(&c.lo).rev().map(|(x, y)| (*x, *y)))
                    .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    color.mix(0.18).filled(),
                )))
                .map_err(s)?;
        }
        let line: Vec<(f64, f64)> = c.x.iter().copied().zip(c.mean.iter().copied()).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))
            .map_err(s)?
            .label(c.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 26, y)], color.stroke_width(3))
            });
        if line.len() == 1 {
            chart
                .draw_series(std::iter::once(Circle::new(line[0], 4, color.filled())))
                .map_err(s)?;
        }
    }
    if !fig.curves.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font((FONT, 17))
            .draw()
            .map_err(s)?;
    }
    root.present().map_err(s)?;
    Ok(())
}
