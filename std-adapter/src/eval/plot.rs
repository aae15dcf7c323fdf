//! PNG plots of the evaluations (plotters, bitmap backend): line charts for accuracy curves
//! and the protocol accuracy of the open-ended runs (paper Fig. 8), grouped bar charts for the
//! distance comparison and the stored instances per category.
//!
//! Text is drawn with a TrueType font read from the system at run time: `$LENSE_FONT`, or
//! DejaVu Sans / Liberation Sans at their usual Linux paths.

use super::EvalError;
use plotters::prelude::*;
use std::{
    ops::Range,
    path::{Path, PathBuf},
    sync::OnceLock,
};

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];
pub(crate) const FAMILY: &str = "sans-serif";
const SIZE: (u32, u32) = (1100, 650);

/// Registers the font once; the error names every place that was tried.
pub(crate) fn font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let env = std::env::var_os("LENSE_FONT").map(PathBuf::from);
        let paths: Vec<PathBuf> = env
            .into_iter()
            .chain(FONT_PATHS.iter().map(PathBuf::from))
            .collect();
        let bytes = paths
            .iter()
            .find_map(|p| std::fs::read(p).ok())
            .ok_or_else(|| {
                let tried: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
                format!(
                    "no TrueType font for the plots (set LENSE_FONT); tried {}",
                    tried.join(", ")
                )
            })?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font(FAMILY, FontStyle::Normal, bytes)
            .map_err(|_| "the plot font is not a valid TrueType font".to_string())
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
    /// Horizontal dashed reference lines (e.g. the protocol threshold τ).
    pub hlines: &'a [f64],
    /// Vertical markers with a label (e.g. category introductions).
    pub vlines: &'a [(f64, String)],
    /// Y range; `None` fits the data.
    pub y_range: Option<Range<f64>>,
}

fn io_err(path: &Path) -> impl Fn(String) -> EvalError + '_ {
    move |message| EvalError::Output {
        path: path.to_path_buf(),
        message,
    }
}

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

/// Draws `chart` into the PNG `path`.
pub fn line_chart(path: &Path, chart: &LineChart<'_>) -> Result<(), EvalError> {
    font().map_err(io_err(path))?;
    draw_lines(path, chart).map_err(io_err(path))
}

fn draw_lines(path: &Path, c: &LineChart<'_>) -> Result<(), String> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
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
        .unwrap_or_else(|| span(points.map(|p| p.1).chain(c.hlines.iter().copied())));
    let mut chart = ChartBuilder::on(&root)
        .caption(c.title, (FAMILY, 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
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
    for &h in c.hlines {
        let dashes = DashedLineSeries::new([(x.start, h), (x.end, h)], 8, 6, GREEN.stroke_width(2));
        chart.draw_series(dashes).map_err(|e| e.to_string())?;
    }
    for (at, label) in c.vlines {
        let line = DashedLineSeries::new(
            [(*at, y.start), (*at, y.end)],
            5,
            5,
            RED.mix(0.6).stroke_width(1),
        );
        chart.draw_series(line).map_err(|e| e.to_string())?;
        let text = Text::new(
            label.clone(),
            (*at, y.end),
            (FAMILY, 12).into_font().color(&RED),
        );
        chart
            .draw_series(std::iter::once(text))
            .map_err(|e| e.to_string())?;
    }
    for (i, (name, pts)) in c.series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
        if pts.len() <= 30 {
            let dots = pts.iter().map(|&p| Circle::new(p, 3, color.filled()));
            chart.draw_series(dots).map_err(|e| e.to_string())?;
        }
    }
    if !c.series.is_empty() {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// A tick label: integers without decimals, others with two.
fn tick(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{:.0}", x)
    } else {
        format!("{x:.2}")
    }
}

/// Draws grouped bars: one group per label in `groups`, one bar per series (values aligned
/// with `groups`), into the PNG `path`.
pub fn bar_chart(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<(), EvalError> {
    font().map_err(io_err(path))?;
    draw_bars(path, title, y_label, groups, series).map_err(io_err(path))
}

fn draw_bars(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<(), String> {
    // Wide enough for every group's label written horizontally.
    let width = SIZE.0.max(75 * groups.len() as u32 + 200);
    let root = BitMapBackend::new(path, (width, SIZE.1)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let top = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .fold(0.0, f64::max);
    let n = groups.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..n - 0.5, 0.0..(top * 1.3).max(1e-9))
        .map_err(|e| e.to_string())?;
    let label_of = |x: &f64| {
        let i = x.round();
        let on_tick = (x - i).abs() < 1e-6 && i >= 0.0;
        if on_tick {
            groups.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(groups.len().max(1) * 4 + 1)
        .x_label_formatter(&label_of)
        .x_label_style((FAMILY, 13))
        .y_desc(y_label)
        .label_style((FAMILY, 15))
        .draw()
        .map_err(|e| e.to_string())?;
    let width = 0.8 / series.len().max(1) as f64;
    for (s, (name, values)) in series.iter().enumerate() {
        let color = Palette99::pick(s).to_rgba();
        let left = |g: usize| g as f64 - 0.4 + s as f64 * width;
        let bars = values
            .iter()
            .enumerate()
            .map(|(g, &v)| Rectangle::new([(left(g), 0.0), (left(g) + width, v)], color.filled()));
        chart
            .draw_series(bars)
            .map_err(|e| e.to_string())?
            .label(name.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], color.filled()));
    }
    if !series.is_empty() {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_png_files() {
        let dir = tempfile::tempdir().unwrap();
        let line = dir.path().join("line.png");
        let series = vec![("a".to_string(), vec![(0.0, 0.5), (1.0, 0.9)])];
        let chart = LineChart {
            title: "t",
            x_label: "x",
            y_label: "y",
            series: &series,
            hlines: &[0.67],
            vlines: &[(0.5, "cup".into())],
            y_range: Some(0.0..1.05),
        };
        line_chart(&line, &chart).unwrap();
        let bars = dir.path().join("bars.png");
        bar_chart(
            &bars,
            "t",
            "y",
            &["g1".into(), "g2".into()],
            &[("s".into(), vec![1.0, 2.0])],
        )
        .unwrap();
        for p in [line, bars] {
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{}", p.display());
        }
        let missing = dir.path().join("no/such/dir/x.png");
        assert!(line_chart(&missing, &chart).is_err());
    }
}
