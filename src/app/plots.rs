//! Figures with plotters, PNG and SVG. Text uses an embedded font (no system fonts needed).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::model::sim::Row;

/// A named time series to draw.
pub struct Series<'a> {
    /// Legend.
    pub label: String,
    /// (x, y) points.
    pub points: &'a [(f64, f64)],
}

static FONT_ONCE: std::sync::Once = std::sync::Once::new();

/// Register the embedded font under plotters' "sans-serif" family (once).
pub fn register_font() {
    FONT_ONCE.call_once(|| {
        let font: &'static [u8] = epaint_default_fonts::UBUNTU_LIGHT;
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
            let _ = plotters::style::register_font("sans-serif", style, font);
        }
    });
}

/// Ten distinct colours (matplotlib's tab10).
const COLORS: [RGBColor; 10] = [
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

/// A series' colour: a controller always gets its own (by its place in the list of names), any
/// other series the `i`-th.
fn color_for(label: &str, i: usize) -> RGBColor {
    match mrd::control::CONTROLLER_NAMES.iter().position(|c| *c == label) {
        Some(k) => COLORS[k % COLORS.len()],
        None => COLORS[i % COLORS.len()],
    }
}

/// The colour a controller (or the `i`-th other series) has in every figure, as RGB bytes, for
/// drawings outside plotters (the viewer's HUD).
pub fn series_rgb(label: &str, i: usize) -> [u8; 3] {
    let c = color_for(label, i);
    [c.0, c.1, c.2]
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() && (!log || (x > 0.0 && y > 0.0)) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        return Err(format!("{title}: nothing to draw"));
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let xpad = if log { 0.0 } else { 0.02 * (x1 - x0) };
    let (x0, x1) = (x0 - xpad, x1 + xpad);
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64);
    if log {
        let mut chart = builder
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        lines_and_legend(&mut chart, series, |&(x, y)| x > 0.0 && y > 0.0)?;
    } else {
        let mut chart = builder
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().x_desc(x_label).y_desc(y_label).draw().map_err(|e| e.to_string())?;
        lines_and_legend(&mut chart, series, |_| true)?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Each series as a line (the points `keep` keeps), one colour each, and the legend.
fn lines_and_legend<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    series: &[Series],
    keep: impl Fn(&(f64, f64)) -> bool,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for (i, s) in series.iter().enumerate() {
        let c = color_for(&s.label, i);
        chart
            .draw_series(LineSeries::new(s.points.iter().copied().filter(&keep), c.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if s.points.len() <= 40 {
            // few points (a sweep): mark each
            chart
                .draw_series(
                    s.points.iter().copied().filter(&keep).map(|p| Circle::new(p, 4, c.filled())),
                )
                .map_err(|e| e.to_string())?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A figure that draws on any plotters backend: [`write`] draws it once as PNG and once as SVG.
trait Figure {
    /// Width and height, px.
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

/// `figure` to `stem.png` and `stem.svg`; an error names the file.
fn write(stem: &Path, figure: &impl Figure) -> Result<(), String> {
    register_font();
    let png = stem.with_extension("png");
    let size = figure.size();
    figure
        .draw(BitMapBackend::new(&png, size).into_drawing_area())
        .map_err(|e| format!("{}: {e}", png.display()))?;
    let svg = stem.with_extension("svg");
    figure
        .draw(SVGBackend::new(&svg, size).into_drawing_area())
        .map_err(|e| format!("{}: {e}", svg.display()))
}

/// Stacked panels of line series, one per group, each titled.
struct Panels<'a> {
    /// Width and height, px.
    size: (u32, u32),
    titles: &'a [String],
    x_label: &'a str,
    y_label: &'a str,
    groups: &'a [Vec<Series<'a>>],
    log: bool,
}

impl Figure for Panels<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let areas = root.split_evenly((self.groups.len(), 1));
        for (area, (g, t)) in areas.into_iter().zip(self.groups.iter().zip(self.titles)) {
            draw(area, t, self.x_label, self.y_label, g, self.log)?;
        }
        Ok(())
    }
}

/// Draw line series to `stem.png` and `stem.svg`.
pub fn line_chart(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log: bool,
) -> Result<(), String> {
    let titles = [title.to_string()];
    let groups =
        [series.iter().map(|s| Series { label: s.label.clone(), points: s.points }).collect()];
    write(
        stem,
        &Panels { size: (1000, 560), titles: &titles, x_label, y_label, groups: &groups, log },
    )
}

/// Draw several stacked panels (one per group of series) to `stem.png` and `stem.svg`.
pub fn panels(
    stem: &Path,
    titles: &[String],
    x_label: &str,
    y_label: &str,
    groups: &[Vec<Series>],
) -> Result<(), String> {
    let size = (1000, 260 * groups.len() as u32);
    write(stem, &Panels { size, titles, x_label, y_label, groups, log: false })
}

/// One bar of [`bars`]: a name and its two values (drawn in two panels).
pub struct Bar {
    /// The bar's name (a controller's draws in its colour).
    pub label: String,
    /// The left panel's value.
    pub left: f64,
    /// The right panel's value.
    pub right: f64,
}

fn draw_bars<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    bars: &[Bar],
    right: bool,
    marks: &[(String, f64)],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let value = |b: &Bar| if right { b.right } else { b.left };
    let top = bars
        .iter()
        .map(value)
        .chain(marks.iter().map(|m| m.1))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        * 1.15;
    let top = if top > 0.0 { top } else { 1.0 };
    let n = bars.len().max(1);
    let names: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((0..n - 1).into_segmented(), 0.0..top)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc("W [-]")
        .x_labels(n)
        .x_label_style(("sans-serif", 12))
        .x_label_formatter(&|x| match x {
            SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .draw()
        .map_err(|e| e.to_string())?;
    // One series a bar, drawn in the bars' order: a histogram of them all gathers its values in
    // a hash map, whose order (and so the SVG's elements) changes from run to run.
    for (i, b) in bars.iter().enumerate() {
        chart
            .draw_series(
                Histogram::vertical(&chart)
                    .margin(8)
                    .style(color_for(&b.label, i).filled())
                    .data(std::iter::once((i, value(b)))),
            )
            .map_err(|e| e.to_string())?;
    }
    for (i, b) in bars.iter().enumerate() {
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{:.4}", value(b)),
                (SegmentValue::Exact(i), value(b) + 0.03 * top),
                ("sans-serif", 13),
            )))
            .map_err(|e| e.to_string())?;
    }
    for (k, (label, v)) in marks.iter().enumerate() {
        let c = if k == 0 { BLACK } else { RGBColor(90, 90, 90) };
        chart
            .draw_series(DashedLineSeries::new(
                [(SegmentValue::Exact(0), *v), (SegmentValue::Last, *v)],
                6,
                4,
                c.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(format!("{label} {v:.4}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    if !marks.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Bar panels side by side, each with its own dashed marks; `right` draws each bar's `right`
/// value instead of its `left`.
struct BarPanels<'a> {
    /// Width and height, px.
    size: (u32, u32),
    titles: Vec<&'a str>,
    groups: Vec<&'a [Bar]>,
    right: Vec<bool>,
    marks: Vec<&'a [(String, f64)]>,
}

impl Figure for BarPanels<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        for (k, area) in root.split_evenly((1, self.groups.len())).into_iter().enumerate() {
            draw_bars(area, self.titles[k], self.groups[k], self.right[k], self.marks[k])?;
        }
        root.present().map_err(|e| e.to_string())
    }
}

/// Two bar panels side by side (each bar's `left` and `right` values, titled `titles`), with
/// dashed lines across the left panel at `marks` (for example passive and the bound), to
/// `stem.png` and `stem.svg`.
pub fn bars(
    stem: &Path,
    titles: [&str; 2],
    bars: &[Bar],
    marks: &[(String, f64)],
) -> Result<(), String> {
    let figure = BarPanels {
        size: (1500, 520),
        titles: titles.to_vec(),
        groups: vec![bars, bars],
        right: vec![false, true],
        marks: vec![marks, &[]],
    };
    write(stem, &figure)
}

/// Bar panels side by side, one per group (each bar's `left` value), each with its own dashed
/// marks, to `stem.png` and `stem.svg`.
pub fn bar_panels(
    stem: &Path,
    titles: &[String],
    groups: &[Vec<Bar>],
    marks: &[Vec<(String, f64)>],
) -> Result<(), String> {
    let figure = BarPanels {
        size: (560 * groups.len().max(1) as u32, 520),
        titles: titles.iter().map(String::as_str).collect(),
        groups: groups.iter().map(Vec::as_slice).collect(),
        right: vec![false; groups.len()],
        marks: marks.iter().map(Vec::as_slice).collect(),
    };
    write(stem, &figure)
}

/// The moving mean of `points` (evenly spaced in x) over `window` (in x units), centred.
pub fn moving_mean(points: &[(f64, f64)], window: f64) -> Vec<(f64, f64)> {
    if points.len() < 2 {
        return points.to_vec();
    }
    let dx = (points[points.len() - 1].0 - points[0].0) / (points.len() - 1) as f64;
    let half = if dx > 0.0 { ((0.5 * window / dx).round() as usize).max(1) } else { 1 };
    let mut prefix = Vec::with_capacity(points.len() + 1);
    prefix.push(0.0);
    for p in points {
        prefix.push(prefix.last().unwrap() + p.1);
    }
    (0..points.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(points.len()));
            (points[i].0, (prefix[b] - prefix[a]) / (b - a) as f64)
        })
        .collect()
}

/// W(t) points of a run (time s, W).
pub fn w_points(rows: &[Row], from_s: f64) -> Vec<(f64, f64)> {
    rows.iter().filter(|r| r.t_s >= from_s).map(|r| (r.t_s, r.w)).collect()
}

/// Current points of one corner (time s, A).
pub fn current_points(rows: &[Row], corner: usize, from_s: f64) -> Vec<(f64, f64)> {
    rows.iter().filter(|r| r.t_s >= from_s).map(|r| (r.t_s, r.current_a[corner])).collect()
}
