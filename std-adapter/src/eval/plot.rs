//! Plots of the evaluations (plotters), as PNG, SVG or both ([`PlotFormat`]): line charts for
//! accuracy curves and the protocol accuracy of the open-ended runs (paper Fig. 8), grouped
//! bar charts for the distance comparison and the stored instances per category.
//!
//! Text is drawn with DejaVu Sans, embedded in the binary (`assets/fonts/`, with its licence),
//! so plots look the same on every machine and need no system font. Colours are the
//! Okabe–Ito palette (distinguishable with the common colour-vision deficiencies), its yellow
//! last; the legend sits below the chart, where long method names fit and hide no data.
//!
//! Built without the `plots` feature, the plot functions write nothing ([`ENABLED`] says so).

use super::EvalError;
#[cfg(feature = "plots")]
use plotters::{coord::Shift, prelude::*};
use serde::{Deserialize, Serialize};
use std::{ops::Range, path::Path};

/// Whether this build draws plots (the `plots` feature); without it the plot functions
/// write nothing and the commands say so.
pub const ENABLED: bool = cfg!(feature = "plots");

/// The files a plot is written as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlotFormat {
    /// A PNG image.
    #[default]
    Png,
    /// An SVG drawing (text as text, scalable).
    Svg,
    /// Both, side by side.
    Both,
}

impl PlotFormat {
    /// The file extensions written.
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            PlotFormat::Png => &["png"],
            PlotFormat::Svg => &["svg"],
            PlotFormat::Both => &["png", "svg"],
        }
    }
}

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE`).
#[cfg(feature = "plots")]
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
#[cfg(feature = "plots")]
pub(crate) const FAMILY: &str = "sans-serif";
#[cfg(feature = "plots")]
const SIZE: (u32, u32) = (1100, 650);
/// Height of one legend line, pixels.
#[cfg(feature = "plots")]
const LEGEND_LINE: u32 = 24;

/// Okabe & Ito's colour-blind-safe palette, yellow (hard to see on white) last.
#[cfg(feature = "plots")]
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(230, 159, 0),   // orange
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

#[cfg(feature = "plots")]
fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Registers the embedded font once.
#[cfg(feature = "plots")]
pub(crate) fn font() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
                .map_err(|_| "the embedded plot font is not a valid TrueType font".to_string())
        })
        .clone()
}

/// A named series of (x, y) points.
pub type Series = (String, Vec<(f64, f64)>);

/// What a line chart shows.
#[derive(Debug, Clone, Default)]
pub struct LineChart<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// X axis description.
    pub x_label: &'a str,
    /// Y axis description.
    pub y_label: &'a str,
    /// The curves.
    pub series: &'a [Series],
    /// Horizontal dashed reference lines with their legend label (e.g. the protocol
    /// threshold τ on the protocol-accuracy plot).
    pub hlines: &'a [(f64, String)],
    /// Vertical markers with a label (e.g. category introductions).
    pub vlines: &'a [(f64, String)],
    /// Y range; `None` fits the data.
    pub y_range: Option<Range<f64>>,
}

/// What a grouped bar chart shows: one group per label in `groups`, one bar per series
/// (values aligned with `groups`).
#[derive(Debug, Clone, Default)]
pub struct BarChart<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// X axis description (what the groups are).
    pub x_label: &'a str,
    /// Y axis description.
    pub y_label: &'a str,
    /// The group labels.
    pub groups: &'a [String],
    /// The bars: a name and one value per group.
    pub series: &'a [(String, Vec<f64>)],
    /// Y range; `None` is 0 to a little above the tallest bar.
    pub y_range: Option<Range<f64>>,
}

#[cfg(feature = "plots")]
fn io_err(path: &Path) -> impl Fn(String) -> EvalError + '_ {
    move |message| EvalError::Output {
        path: path.to_path_buf(),
        message,
    }
}

#[cfg(feature = "plots")]
fn span(values: impl Iterator<Item = f64> + Clone) -> Range<f64> {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        return 0.0..1.0;
    }
    if hi - lo < 1e-9 {
        lo - 0.5..hi + 0.5
    } else {
        lo..hi
    }
}

/// Draws `chart` into `stem`.png and/or `stem`.svg (by `format`).
pub fn line_chart(stem: &Path, format: PlotFormat, chart: &LineChart<'_>) -> Result<(), EvalError> {
    #[cfg(feature = "plots")]
    {
        let entries = chart.series.len() + chart.hlines.len();
        write_each(stem, format, SIZE.0, entries, |root| {
            draw_lines(root, chart)
        })
    }
    #[cfg(not(feature = "plots"))]
    {
        let _ = (stem, format, chart);
        Ok(())
    }
}

/// Draws `chart` into `stem`.png and/or `stem`.svg (by `format`).
pub fn bar_chart(stem: &Path, format: PlotFormat, chart: &BarChart<'_>) -> Result<(), EvalError> {
    #[cfg(feature = "plots")]
    {
        // Wide enough for every group's label written horizontally.
        let width = SIZE.0.max(75 * chart.groups.len() as u32 + 200);
        let entries = chart.series.len();
        write_each(stem, format, width, entries, |root| draw_bars(root, chart))
    }
    #[cfg(not(feature = "plots"))]
    {
        let _ = (stem, format, chart);
        Ok(())
    }
}

/// Writes one file per extension of `format`, `width` wide and tall enough for the chart
/// and a legend of `entries` lines below it.
#[cfg(feature = "plots")]
fn write_each<F>(
    stem: &Path,
    format: PlotFormat,
    width: u32,
    entries: usize,
    draw: F,
) -> Result<(), EvalError>
where
    F: for<'b> Fn(Target<'b>) -> Result<(), String>,
{
    font().map_err(io_err(stem))?;
    let size = (width, SIZE.1 + LEGEND_LINE * entries as u32 + 20);
    for ext in format.extensions() {
        let path = stem.with_extension(ext);
        let result = if *ext == "svg" {
            draw(Target::Svg(
                SVGBackend::new(&path, size).into_drawing_area(),
            ))
        } else {
            png(&path, size, &draw)
        };
        result.map_err(io_err(&path))?;
    }
    Ok(())
}

/// Draws into a pixel buffer and writes it as the PNG `path`.
#[cfg(feature = "plots")]
fn png<F>(path: &Path, size: (u32, u32), draw: &F) -> Result<(), String>
where
    F: for<'b> Fn(Target<'b>) -> Result<(), String>,
{
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw(Target::Png(
        BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area(),
    ))?;
    image::RgbImage::from_raw(size.0, size.1, pixels)
        .ok_or_else(|| "the plot buffer has the wrong size".to_string())?
        .save(path)
        .map_err(|e| e.to_string())
}

/// The drawing area of one output file.
#[cfg(feature = "plots")]
enum Target<'b> {
    Png(DrawingArea<BitMapBackend<'b>, Shift>),
    Svg(DrawingArea<SVGBackend<'b>, Shift>),
}

#[cfg(feature = "plots")]
fn draw_lines(target: Target<'_>, c: &LineChart<'_>) -> Result<(), String> {
    match target {
        Target::Png(root) => lines_on(root, c),
        Target::Svg(root) => lines_on(root, c),
    }
}

#[cfg(feature = "plots")]
fn draw_bars(target: Target<'_>, c: &BarChart<'_>) -> Result<(), String> {
    match target {
        Target::Png(root) => bars_on(root, c),
        Target::Svg(root) => bars_on(root, c),
    }
}

/// One legend entry: its colour, whether it is a dashed reference line, its text.
#[cfg(feature = "plots")]
type Entry = (RGBColor, bool, String);

/// Splits `root` into the chart and the legend band below it (one line per entry).
#[cfg(feature = "plots")]
fn with_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: usize,
) -> (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>) {
    let (_, height) = root.dim_in_pixel();
    let band = LEGEND_LINE * entries as u32 + 20;
    root.split_vertically(height.saturating_sub(band))
}

/// Draws the legend `entries` into `area`, one per line, left-aligned under the chart.
#[cfg(feature = "plots")]
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), String> {
    for (i, (colour, dashed, text)) in entries.iter().enumerate() {
        let y = 10 + (i as u32 * LEGEND_LINE) as i32 + LEGEND_LINE as i32 / 2;
        let x = 90;
        let style = colour.stroke_width(3);
        if *dashed {
            area.draw(&PathElement::new([(x, y), (x + 10, y)], style))
                .map_err(|e| e.to_string())?;
            area.draw(&PathElement::new([(x + 16, y), (x + 26, y)], style))
                .map_err(|e| e.to_string())?;
        } else {
            area.draw(&Rectangle::new(
                [(x, y - 6), (x + 26, y + 6)],
                colour.filled(),
            ))
            .map_err(|e| e.to_string())?;
        }
        let font = (FAMILY, 16).into_font().color(&BLACK);
        area.draw(&Text::new(text.clone(), (x + 36, y - 9), font))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(feature = "plots")]
fn lines_on<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    c: &LineChart<'_>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (plot_area, legend_area) = with_legend(&root, c.series.len() + c.hlines.len());
    let points = c.series.iter().flat_map(|(_, p)| p.iter());
    let x = span(
        points
            .clone()
            .map(|p| p.0)
            .chain(c.vlines.iter().map(|v| v.0)),
    );
    let y = c
        .y_range
        .clone()
        .unwrap_or_else(|| span(points.map(|p| p.1).chain(c.hlines.iter().map(|h| h.0))));
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(c.title, (FAMILY, 26))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(75)
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .x_label_formatter(&tick)
        .y_label_formatter(&|y| format!("{y:.2}"))
        .label_style((FAMILY, 16))
        .draw()
        .map_err(|e| e.to_string())?;
    let grey = RGBColor(110, 110, 110);
    for (at, label) in c.vlines {
        let line = DashedLineSeries::new(
            [(*at, y.start), (*at, y.end)],
            5,
            5,
            grey.mix(0.6).stroke_width(1),
        );
        chart.draw_series(line).map_err(|e| e.to_string())?;
        let text = Text::new(
            label.clone(),
            (*at, y.end),
            (FAMILY, 12).into_font().color(&grey),
        );
        chart
            .draw_series(std::iter::once(text))
            .map_err(|e| e.to_string())?;
    }
    let mut entries: Vec<Entry> = Vec::new();
    for (i, (name, pts)) in c.series.iter().enumerate() {
        let colour = colour(i);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        if pts.len() <= 30 {
            let dots = pts.iter().map(|&p| Circle::new(p, 3, colour.filled()));
            chart.draw_series(dots).map_err(|e| e.to_string())?;
        }
        entries.push((colour, false, name.clone()));
    }
    for (h, label) in c.hlines {
        let dashes =
            DashedLineSeries::new([(x.start, *h), (x.end, *h)], 8, 6, BLACK.stroke_width(2));
        chart.draw_series(dashes).map_err(|e| e.to_string())?;
        entries.push((BLACK, true, label.clone()));
    }
    legend(&legend_area, &entries)?;
    root.present().map_err(|e| e.to_string())
}

/// A tick label: integers without decimals, others with two.
#[cfg(feature = "plots")]
fn tick(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{:.0}", x)
    } else {
        format!("{x:.2}")
    }
}

#[cfg(feature = "plots")]
fn bars_on<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    c: &BarChart<'_>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (plot_area, legend_area) = with_legend(&root, c.series.len());
    let top = c
        .series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .fold(0.0, f64::max);
    let y = c.y_range.clone().unwrap_or(0.0..(top * 1.1).max(1e-9));
    let n = c.groups.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(c.title, (FAMILY, 26))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(75)
        .build_cartesian_2d(-0.5..n - 0.5, y)
        .map_err(|e| e.to_string())?;
    let label_of = |x: &f64| {
        let i = x.round();
        let on_tick = (x - i).abs() < 1e-6 && i >= 0.0;
        if on_tick {
            c.groups.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(c.groups.len().max(1) * 4 + 1)
        .x_label_formatter(&label_of)
        .x_label_style((FAMILY, 13))
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .y_label_formatter(&|y| format!("{y:.2}"))
        .label_style((FAMILY, 15))
        .draw()
        .map_err(|e| e.to_string())?;
    let width = 0.8 / c.series.len().max(1) as f64;
    let mut entries: Vec<Entry> = Vec::new();
    for (s, (name, values)) in c.series.iter().enumerate() {
        let colour = colour(s);
        let left = |g: usize| g as f64 - 0.4 + s as f64 * width;
        let bars = values
            .iter()
            .enumerate()
            .map(|(g, &v)| Rectangle::new([(left(g), 0.0), (left(g) + width, v)], colour.filled()));
        chart.draw_series(bars).map_err(|e| e.to_string())?;
        entries.push((colour, false, name.clone()));
    }
    legend(&legend_area, &entries)?;
    root.present().map_err(|e| e.to_string())
}

#[cfg(all(test, feature = "plots"))]
mod tests {
    use super::*;

    #[test]
    fn writes_png_and_svg_files_with_the_embedded_font() {
        let dir = tempfile::tempdir().unwrap();
        let series = vec![("a".to_string(), vec![(0.0, 0.5), (1.0, 0.9)])];
        let chart = LineChart {
            title: "t",
            x_label: "x",
            y_label: "y",
            series: &series,
            hlines: &[(0.67, "τ = 0.67".into())],
            vlines: &[(0.5, "cup".into())],
            y_range: Some(0.0..1.05),
        };
        line_chart(&dir.path().join("line"), PlotFormat::Both, &chart).unwrap();
        let bars = BarChart {
            title: "t",
            x_label: "g",
            y_label: "y",
            groups: &["g1".into(), "g2".into()],
            series: &[("s".into(), vec![1.0, 2.0])],
            y_range: None,
        };
        bar_chart(&dir.path().join("bars"), PlotFormat::Svg, &bars).unwrap();
        let png = std::fs::read(dir.path().join("line.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        for stem in ["line", "bars"] {
            let svg = std::fs::read_to_string(dir.path().join(format!("{stem}.svg"))).unwrap();
            assert!(svg.starts_with("<svg"), "{stem}");
            assert!(
                svg.contains("τ = 0.67") || stem == "bars",
                "the τ line is labelled"
            );
        }
        assert!(!dir.path().join("bars.png").exists(), "svg only");
        let missing = dir.path().join("no/such/dir/x");
        assert!(line_chart(&missing, PlotFormat::Png, &chart).is_err());
        assert_eq!(font(), Ok(()), "the embedded font registers");
    }
}
