//! Line plots (time series and convergence curves) for run folders and the paper report, drawn
//! by `plotters` (bitmap backend into an RGB buffer, text in the embedded DejaVu Sans of
//! [`super::render`]'s text module, so no system font library is needed). Linear or
//! logarithmic y axis.
//!
//! The text is laid out here ([`GlyphText`]), not by plotters' ab_glyph path, which places each
//! glyph at its truncated caret without its left bearing (letters unevenly spaced: "kin etic").

use image::RgbImage;

use std::path::Path;

use ab_glyph::{Font, ScaleFont};
use anyhow::Context;
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
// Not `BackendStyle`: in scope, its `stroke_width` would clash with plotters' `Color`'s.
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};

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
    let root = GlyphText(BitMapBackend::with_buffer(buf, o.size)).into_drawing_area();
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

/// plotters' bitmap backend with its text drawn here: glyphs of the embedded DejaVu Sans
/// ([`text::font`]) at size s = the style's size (px, ab_glyph's scale), each placed at the
/// caret x = Σ (advance + kerning) of the glyphs before it (fractional) and drawn at its own
/// bearing, the line box (width Σ advances, height ascent − descent) anchored at the point
/// plotters gives as its style asks and rotated by its transform. Own code: plotters has no
/// hook for text layout but the backend, and its ab_glyph path drops the bearing.
struct GlyphText<'a>(BitMapBackend<'a>);

impl GlyphText<'_> {
    /// The line box (width, height) in pixels of `text` at size `px`, and its ascent.
    fn line_box(text: &str, px: f32) -> (f32, f32, f32) {
        let Some(f) = text::font() else {
            return (0.0, 0.0, 0.0);
        };
        let sf = f.as_scaled(px);
        (
            text::advance(text, px),
            sf.ascent() - sf.descent(),
            sf.ascent(),
        )
    }
}

impl<'a> DrawingBackend for GlyphText<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }
    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }
    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }
    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (w, h, _) = Self::line_box(text, style.size() as f32);
        // The height is the size itself but for f32 round-off (13 px: 13.000001).
        Ok((w.ceil() as u32, (h - 1e-3).ceil() as u32))
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        let Some(f) = text::font().filter(|_| color.alpha > 0.0) else {
            return Ok(());
        };
        let px = style.size() as f32;
        let (w, h, ascent) = Self::line_box(text, px);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0.0,
            HPos::Center => -0.5 * w,
            HPos::Right => -w,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0.0,
            VPos::Center => -0.5 * h,
            VPos::Bottom => -h,
        };
        let trans = style.transform();
        let (width, height) = self.get_size();
        let sf = f.as_scaled(px);
        let mut caret = dx;
        let mut prev = None;
        let mut result = Ok(());
        for c in text.chars() {
            let id = sf.glyph_id(c);
            if let Some(p) = prev {
                caret += sf.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(px, ab_glyph::point(caret, dy + ascent));
            caret += sf.h_advance(id);
            let Some(outline) = f.outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            outline.draw(|gx, gy, cov| {
                let (x, y) =
                    trans.transform(b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if result.is_ok()
                    && (0..width as i32).contains(&x)
                    && (0..height as i32).contains(&y)
                {
                    let alpha = color.alpha * f64::from(cov.clamp(0.0, 1.0));
                    result = self.0.draw_pixel(
                        (x, y),
                        BackendColor {
                            alpha,
                            rgb: color.rgb,
                        },
                    );
                }
            });
        }
        result
    }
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
    fn plot_text_is_laid_out_like_the_renderers() {
        // "kinetic" at 13 px through the plots' backend and through render::text::draw_text
        // (each glyph at its bearing and fractional caret): the same pixels, up to one level
        // of blending round-off, and real ink.
        let (w, h) = (120u32, 30u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let mut b = GlyphText(BitMapBackend::with_buffer(&mut buf, (w, h)));
            let _ = text::font();
            let style = TextStyle::from((text::FAMILY, 13).into_font()).color(&BLACK);
            b.draw_text("kinetic", &style, (10, 5)).unwrap();
            b.present().unwrap();
        }
        let plot = RgbImage::from_raw(w, h, buf).unwrap();
        let mut own = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
        text::draw_text(&mut own, 10, 5, "kinetic", 1, [0, 0, 0]);
        let ink = own.pixels().filter(|p| p.0[0] < 128).count();
        assert!(ink > 40, "{ink} dark pixels");
        let worst = plot
            .pixels()
            .zip(own.pixels())
            .map(|(a, b)| a.0[0].abs_diff(b.0[0]))
            .max()
            .unwrap();
        assert!(worst <= 2, "largest difference {worst}");
        let (tw, th) = b_size("kinetic");
        assert_eq!(tw, text::text_width("kinetic", 1));
        assert_eq!(th, 13);
    }

    /// [`GlyphText::estimate_text_size`] of `s` at 13 px.
    fn b_size(s: &str) -> (u32, u32) {
        let mut buf = vec![255u8; 3];
        let b = GlyphText(BitMapBackend::with_buffer(&mut buf, (1, 1)));
        let style = TextStyle::from((text::FAMILY, 13).into_font());
        b.estimate_text_size(s, &style).unwrap()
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
