//! Minimal line plots (time series and convergence curves) for run folders and the paper report,
//! drawn with the renderer's bitmap font. Linear or logarithmic y axis.

use image::{Rgb, RgbImage};

use std::path::Path;

use super::render::{draw_text, format_ticks, save_png};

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
/// Saving the PNG failed.
pub fn save_line_plot(
    path: &Path,
    series: &[Series<'_>],
    options: &PlotOptions<'_>,
) -> anyhow::Result<()> {
    save_png(&line_plot(series, options), path)
}

fn line(img: &mut RgbImage, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3]) {
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let (mut x, mut y, mut err) = (x0, y0, dx + dy);
    loop {
        for (ox, oy) in [(0, 0), (1, 0), (0, 1)] {
            let (px, py) = (x + ox, y + oy);
            if px >= 0 && py >= 0 && (px as u32) < img.width() && (py as u32) < img.height() {
                img.put_pixel(px as u32, py as u32, Rgb(c));
            }
        }
        if x == x1 && y == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// Draws the series on shared axes with tick labels, axis labels and a legend. Empty or
/// all-non-finite input gives the empty axes with the title.
#[must_use]
pub fn line_plot(series: &[Series<'_>], o: &PlotOptions<'_>) -> RgbImage {
    let (w, h) = o.size;
    let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    let ty = |y: f64| if o.log_y { y.log10() } else { y };
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| x.is_finite() && y.is_finite() && (!o.log_y || *y > 0.0))
        .map(|(x, y)| (x, ty(y)))
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (0.0, 1.0, 0.0, 1.0);
    if !pts.is_empty() {
        x0 = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        x1 = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        y0 = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        y1 = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if o.log_y {
            // At most LOG_DECADES decades below the top: round-off-sized values (a sheet at
            // rest) are drawn on the bottom edge instead of squeezing the curves.
            y0 = y0.max(y1 - LOG_DECADES);
        }
        if y1 <= y0 {
            y1 = y0 + 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        y0 -= pad;
        y1 += pad;
    }
    let (left, right, top, bottom) = (80i64, w as i64 - 20, 30i64, h as i64 - 50);
    let black = [0, 0, 0];
    draw_text(&mut img, left, 8, o.title, 1, black);
    line(&mut img, (left, bottom), (right, bottom), black);
    line(&mut img, (left, top), (left, bottom), black);
    let px = |x: f64| left + ((x - x0) / (x1 - x0) * (right - left) as f64).round() as i64;
    let py = |y: f64| bottom - ((y - y0) / (y1 - y0) * (bottom - top) as f64).round() as i64;
    let xt = [x0, 0.5 * (x0 + x1), x1];
    for (v, label) in xt.iter().zip(format_ticks(&xt)) {
        line(&mut img, (px(*v), bottom), (px(*v), bottom + 4), black);
        draw_text(&mut img, px(*v) - 12, bottom + 8, &label, 1, black);
    }
    let yt = [y0, 0.5 * (y0 + y1), y1];
    let yv: Vec<f64> = yt
        .iter()
        .map(|v| if o.log_y { 10f64.powf(*v) } else { *v })
        .collect();
    for (v, label) in yt.iter().zip(format_ticks(&yv)) {
        line(&mut img, (left - 4, py(*v)), (left, py(*v)), black);
        draw_text(&mut img, 4, py(*v) - 3, &label, 1, black);
    }
    draw_text(
        &mut img,
        (left + right) / 2 - 20,
        h as i64 - 16,
        o.x_label,
        1,
        black,
    );
    let ylab = if o.log_y {
        format!("{} (log)", o.y_label)
    } else {
        o.y_label.to_string()
    };
    draw_text(&mut img, left + 4, top - 12, &ylab, 1, black);
    for (k, s) in series.iter().enumerate() {
        let mut last: Option<(i64, i64)> = None;
        for &(x, y) in s.points {
            if !(x.is_finite() && y.is_finite()) || (o.log_y && y <= 0.0) {
                last = None;
                continue;
            }
            let p = (px(x), py(ty(y).max(y0)));
            if let Some(q) = last {
                line(&mut img, q, p, s.color);
            }
            last = Some(p);
        }
        let ly = top + 4 + 12 * k as i64;
        line(
            &mut img,
            (right - 150, ly + 3),
            (right - 130, ly + 3),
            s.color,
        );
        draw_text(&mut img, right - 125, ly, s.label, 1, black);
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rising_line_goes_from_bottom_left_to_top_right() {
        let pts = [(0.0, 0.0), (1.0, 1.0)];
        let red = [255, 0, 0];
        let img = line_plot(
            &[Series {
                label: "y = x",
                points: &pts,
                color: red,
            }],
            &PlotOptions {
                title: "t",
                x_label: "x",
                y_label: "y",
                log_y: false,
                size: (400, 300),
            },
        );
        let reds: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(x, _, p)| p.0 == red && *x < 240)
            .map(|(x, y, _)| (x, y))
            .collect();
        assert!(reds.len() > 100, "the curve is drawn");
        let first = reds.iter().min_by_key(|p| p.0).unwrap();
        let last = reds.iter().max_by_key(|p| p.0).unwrap();
        assert!(first.1 > last.1, "rising: {first:?} → {last:?}");
    }

    #[test]
    fn non_finite_and_empty_input_do_not_panic() {
        let pts = [(0.0, f64::NAN), (1.0, f64::INFINITY)];
        let o = PlotOptions {
            title: "t",
            x_label: "x",
            y_label: "y",
            log_y: true,
            size: (200, 150),
        };
        let img = line_plot(
            &[Series {
                label: "bad",
                points: &pts,
                color: [0, 0, 255],
            }],
            &o,
        );
        assert_eq!(img.dimensions(), (200, 150));
        let _ = line_plot(&[], &o);
    }
}
