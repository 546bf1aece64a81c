//! Figures with plotters, PNG and SVG. Text uses an embedded font (no system fonts needed).

use std::path::Path;

use plotters::prelude::*;

use crate::sim::Row;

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
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            let _ = plotters::style::register_font("sans-serif", style, font);
        }
    });
}

const COLORS: [RGBColor; 6] = [
    RGBColor(200, 60, 40),
    RGBColor(30, 90, 200),
    RGBColor(40, 150, 60),
    RGBColor(150, 60, 170),
    RGBColor(220, 140, 20),
    RGBColor(60, 60, 60),
];

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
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
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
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
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .draw()
            .map_err(|e| e.to_string())?;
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
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied().filter(&keep),
                c.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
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
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw(
        BitMapBackend::new(&png, (1000, 560)).into_drawing_area(),
        title,
        x_label,
        y_label,
        series,
        log,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    draw(
        SVGBackend::new(&svg, (1000, 560)).into_drawing_area(),
        title,
        x_label,
        y_label,
        series,
        log,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(())
}

/// Draw several stacked panels (one per group of series) to `stem.png` and `stem.svg`.
pub fn panels(
    stem: &Path,
    titles: &[String],
    x_label: &str,
    y_label: &str,
    groups: &[Vec<Series>],
) -> Result<(), String> {
    register_font();
    let h = 260 * groups.len() as u32;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, (1000, h)).into_drawing_area();
        for (area, (g, t)) in root
            .split_evenly((groups.len(), 1))
            .into_iter()
            .zip(groups.iter().zip(titles))
        {
            draw(area, t, x_label, y_label, g, false)
                .map_err(|e| format!("{}: {e}", png.display()))?;
        }
    }
    {
        let root = SVGBackend::new(&svg, (1000, h)).into_drawing_area();
        for (area, (g, t)) in root
            .split_evenly((groups.len(), 1))
            .into_iter()
            .zip(groups.iter().zip(titles))
        {
            draw(area, t, x_label, y_label, g, false)
                .map_err(|e| format!("{}: {e}", svg.display()))?;
        }
    }
    Ok(())
}

/// W(t) points of a run (time s, W).
pub fn w_points(rows: &[Row], from_s: f64) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.t_s >= from_s)
        .map(|r| (r.t_s, r.w))
        .collect()
}

/// Current points of one corner (time s, A).
pub fn current_points(rows: &[Row], corner: usize, from_s: f64) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.t_s >= from_s)
        .map(|r| (r.t_s, r.current_a[corner]))
        .collect()
}
