//! Line plots (time series and convergence curves) for run folders and the paper report, drawn
//! by `plotters` (bitmap backend into an RGB buffer, text in the embedded DejaVu Sans of
//! [`super::render`]'s text module, so no system font library is needed). Linear or
//! logarithmic y axis.

use image::RgbImage;

use std::path::Path;

use anyhow::Context;
use plotters::prelude::*;

use super::render::{save_png, text};

/// One curve: a legend label, its (x, y) points and a colour.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points in drawing order; non-finite points are skipped (and break the line).
    pub points: &'a [(f64, f64)],
    /// RGB colour.
    pub color: [u8; 3],
}

impl<'a> Series<'a> {
    /// A curve labelled `label` through `points` in `color`.
    #[must_use]
    pub fn new(label: &'a str, points: &'a [(f64, f64)], color: [u8; 3]) -> Self {
        Self {
            label,
            points,
            color,
        }
    }
}

/// Decades shown below the largest value on a logarithmic axis.
const LOG_DECADES: f64 = 12.0;

/// Options of [`line_plot`].
pub struct PlotOptions<'a> {
    /// Title line at the top.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Logarithmic y axis (non-positive values are skipped; at most 12 decades are shown, smaller
    /// values are drawn on the bottom edge).
    pub log_y: bool,
    /// Image size in pixels.
    pub size: (u32, u32),
}

impl<'a> PlotOptions<'a> {
    /// A plot titled `title` with the axis labels `x_label` and `y_label`, `size` pixels, on a
    /// linear y axis.
    #[must_use]
    pub fn new(title: &'a str, x_label: &'a str, y_label: &'a str, size: (u32, u32)) -> Self {
        Self {
            title,
            x_label,
            y_label,
            log_y: false,
            size,
        }
    }

    /// The same plot on a logarithmic y axis when `log_y`.
    #[must_use]
    pub fn with_log_y(mut self, log_y: bool) -> Self {
        self.log_y = log_y;
        self
    }
}

/// Draws [`line_plot`]`(series, options)` and saves it as a PNG at `path` ([`save_png`]).
///
/// # Errors
/// Drawing or saving the PNG failed.
pub fn save_line_plot(
    path: &Path,
    series: &[Series<'_>],
    options: &PlotOptions<'_>,
) -> anyhow::Result<()> {
    let img = line_plot(series, options).with_context(|| format!("plotting {}", path.display()))?;
    save_png(&img, path)
}

/// A short tick label: `0`, a plain decimal with at most 4 significant digits for
/// 10⁻² ≤ |v| < 10⁴, otherwise `1.5e-7`-style scientific notation (trailing zeros dropped).
fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let a = v.abs();
    if (1e-2..1e4).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 5) as usize;
        let s = format!("{v:.digits$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    } else {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    }
}

/// The axis ranges of [`line_plot`]: x over the finite points (a zero-width range widened to
/// one unit), y over the finite (on a log axis: positive, as log₁₀) values, at most
/// [`LOG_DECADES`] decades below the top on a log axis, padded by 5 %; (0, 1) × (0, 1) without
/// points.
fn ranges(series: &[Series<'_>], o: &PlotOptions<'_>) -> ((f64, f64), (f64, f64)) {
    let ty = |y: f64| if o.log_y { y.log10() } else { y };
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| x.is_finite() && y.is_finite() && (!o.log_y || *y > 0.0))
        .map(|(x, y)| (x, ty(y)))
        .collect();
    if pts.is_empty() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let x0 = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let mut x1 = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let mut y0 = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let mut y1 = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if o.log_y {
        // At most LOG_DECADES decades below the top: round-off-sized values (a sheet at rest)
        // are drawn on the bottom edge instead of squeezing the curves.
        y0 = y0.max(y1 - LOG_DECADES);
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    ((x0, x1), (y0 - pad, y1 + pad))
}

/// Draws the series on shared axes with a title, tick labels, axis labels and a legend (upper
/// right), 2-px lines. On a log axis the curves are drawn as log₁₀ y and the ticks labelled
/// with the values; values below the axis are drawn on its bottom edge. Non-finite points (and
/// non-positive ones on a log axis) are skipped and break the line. Empty or all-non-finite
/// input gives the empty axes with the title.
///
/// # Errors
/// plotters failed to draw (the embedded font did not load).
pub fn line_plot(series: &[Series<'_>], o: &PlotOptions<'_>) -> anyhow::Result<RgbImage> {
    let (w, h) = o.size;
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    anyhow::ensure!(
        text::font().is_some(),
        "the embedded DejaVu Sans font did not load"
    );
    draw(&mut buf, series, o).map_err(|e| anyhow::anyhow!("drawing the plot: {e}"))?;
    RgbImage::from_raw(w, h, buf).context("plot buffer size")
}

fn draw(
    buf: &mut [u8],
    series: &[Series<'_>],
    o: &PlotOptions<'_>,
) -> Result<(), Box<dyn std::error::Error>> {
    let ((x0, x1), (y0, y1)) = ranges(series, o);
    let root = BitMapBackend::with_buffer(buf, o.size).into_drawing_area();
    root.fill(&WHITE)?;
    let family = text::FAMILY;
    let mut chart = ChartBuilder::on(&root)
        .caption(o.title, (family, 17))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let log = o.log_y;
    let y_fmt = move |v: &f64| tick_label(if log { 10f64.powf(*v) } else { *v });
    let y_desc = if log {
        format!("{} (log scale)", o.y_label)
    } else {
        o.y_label.to_string()
    };
    chart
        .configure_mesh()
        .x_desc(o.x_label)
        .y_desc(y_desc)
        .label_style((family, 13))
        .axis_desc_style((family, 14))
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&y_fmt)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    for s in series {
        let color = RGBColor(s.color[0], s.color[1], s.color[2]);
        // Runs of consecutive drawable points, each its own line.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(x, y) in s.points {
            if x.is_finite() && y.is_finite() && (!log || y > 0.0) {
                let y = if log { y.log10().max(y0) } else { y };
                if let Some(r) = runs.last_mut() {
                    r.push((x, y));
                }
            } else if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
        for (k, run) in runs.into_iter().enumerate() {
            let line = chart.draw_series(LineSeries::new(run, color.stroke_width(2)))?;
            if k == 0 {
                line.label(s.label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
    }
    if !series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((family, 13))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pixels of exactly `c`.
    fn count(img: &RgbImage, c: [u8; 3]) -> Vec<(u32, u32)> {
        img.enumerate_pixels()
            .filter(|(_, _, p)| p.0 == c)
            .map(|(x, y, _)| (x, y))
            .collect()
    }

    #[test]
    fn a_rising_line_goes_from_bottom_left_to_top_right() {
        let pts = [(0.0, 0.0), (1.0, 1.0)];
        let red = [255, 0, 0];
        let img = line_plot(
            &[Series::new("y = x", &pts, red)],
            &PlotOptions::new("t", "x", "y", (400, 300)),
        )
        .unwrap();
        // Leave out the legend's sample line (upper right).
        let reds: Vec<(u32, u32)> = count(&img, red).into_iter().filter(|p| p.0 < 240).collect();
        assert!(reds.len() > 100, "the curve is drawn: {}", reds.len());
        let first = reds.iter().min_by_key(|p| p.0).unwrap();
        let last = reds.iter().max_by_key(|p| p.0).unwrap();
        assert!(first.1 > last.1 + 50, "rising: {first:?} → {last:?}");
    }

    #[test]
    fn log_axis_puts_each_decade_at_equal_steps() {
        // y = 10^x for x = 0..4: a straight line on a log axis.
        let pts: Vec<(f64, f64)> = (0..=4).map(|k| (f64::from(k), 10f64.powi(k))).collect();
        let blue = [0, 0, 255];
        let img = line_plot(
            &[Series::new("10^x", &pts, blue)],
            &PlotOptions::new("t", "x", "y", (500, 400)).with_log_y(true),
        )
        .unwrap();
        let blues: Vec<(u32, u32)> = count(&img, blue)
            .into_iter()
            .filter(|p| p.0 < 330)
            .collect();
        assert!(blues.len() > 100, "{}", blues.len());
        // A straight line: the mean y over columns of the left third and the middle third
        // differ by the same as middle to right (within 3 px).
        let mean_y = |lo: u32, hi: u32| {
            let v: Vec<f64> = blues
                .iter()
                .filter(|p| (lo..hi).contains(&p.0))
                .map(|p| f64::from(p.1))
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let (xs_lo, xs_hi) = (
            blues.iter().map(|p| p.0).min().unwrap(),
            blues.iter().map(|p| p.0).max().unwrap(),
        );
        let third = (xs_hi - xs_lo) / 3;
        let (a, b, c) = (
            mean_y(xs_lo, xs_lo + third),
            mean_y(xs_lo + third, xs_lo + 2 * third),
            mean_y(xs_lo + 2 * third, xs_hi),
        );
        assert!(((a - b) - (b - c)).abs() < 0.1 * (a - b), "{a} {b} {c}");
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(0.5), "0.5");
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(1234.6), "1235");
        assert_eq!(tick_label(-0.025), "-0.025");
        assert_eq!(tick_label(1.5e-7), "1.5e-7");
        assert_eq!(tick_label(2e5), "2e5");
    }

    #[test]
    fn non_finite_and_empty_input_do_not_panic() {
        let pts = [(0.0, f64::NAN), (1.0, f64::INFINITY)];
        let o = PlotOptions::new("t", "x", "y", (200, 150)).with_log_y(true);
        let img = line_plot(&[Series::new("bad", &pts, [0, 0, 255])], &o).unwrap();
        assert_eq!(img.dimensions(), (200, 150));
        assert_eq!(line_plot(&[], &o).unwrap().dimensions(), (200, 150));
    }
}
