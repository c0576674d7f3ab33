//! Text for figures: DejaVu Sans (the `dejavu` crate's embedded TTF, so no system font library
//! is needed) rasterised with anti-aliasing by `ab_glyph`; the same font is registered with
//! plotters for the plots ([`crate::output::plot`]).
//!
//! DejaVu Sans was chosen for its coverage of the project's labels (Greek, `×`, `Δ`, `±`, `²`,
//! `‖`, sub- and superscripts) and for legibility at 12–14 px; a bitmap mono font (font8x8,
//! embedded-graphics) has neither the glyphs nor the anti-aliasing.
//!
//! Metrics: at integer text scale s the font is [`FONT_PX`]·s pixels (ab_glyph's scale: ascent
//! − descent), a line is [`LINE_HEIGHT`]·s pixels tall, and text drawn at (x, y) has its line
//! box's top-left corner there (baseline at y + ascent).

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, ScaleFont};
use image::RgbImage;
use plotters::style::FontStyle;

/// The family name under which the embedded font is registered with plotters.
pub const FAMILY: &str = "sans-serif";
/// Font size at text scale 1, pixels (ascent − descent).
pub const FONT_PX: u32 = 13;
/// Line height at text scale 1, pixels (font size plus 3 px of leading).
pub const LINE_HEIGHT: u32 = FONT_PX + 3;

/// The embedded DejaVu Sans, registered with plotters as [`FAMILY`] on first use. `None` only
/// if the embedded bytes do not parse (a broken build of the `dejavu` crate); text is then left
/// out rather than panicking.
pub fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| {
        let bytes = dejavu::sans::regular();
        let parsed = FontRef::try_from_slice(bytes).ok()?;
        plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).ok()?;
        Some(parsed)
    })
    .as_ref()
}

/// Font size in pixels at integer text `scale` (≥ 1).
#[must_use]
pub fn font_px(scale: u32) -> f64 {
    f64::from(FONT_PX * scale.max(1))
}

/// Line height in pixels at integer text `scale` (≥ 1).
#[must_use]
pub fn line_height(scale: u32) -> u32 {
    LINE_HEIGHT * scale.max(1)
}

/// Advance width of `text` in pixels at size `px` (not rounded): the sum of the glyph advances
/// plus kerning. Zero for the empty string or without the font.
#[must_use]
pub fn advance(text: &str, px: f32) -> f32 {
    let Some(f) = font() else { return 0.0 };
    let sf = f.as_scaled(px);
    let mut w = 0f32;
    let mut prev = None;
    for c in text.chars() {
        let g = sf.glyph_id(c);
        if let Some(p) = prev {
            w += sf.kern(p, g);
        }
        w += sf.h_advance(g);
        prev = Some(g);
    }
    w
}

/// Advance width of `text` in pixels at integer `scale`: the sum of the glyph advances plus
/// kerning, rounded up. Zero for the empty string.
#[must_use]
pub fn text_width(text: &str, scale: u32) -> u32 {
    advance(text, font_px(scale) as f32).ceil().max(0.0) as u32
}

/// Draws `text` with its line box's top-left corner at pixel (`x`, `y`) at integer `scale`
/// (≥ 1) in `color`, anti-aliased: each pixel is blended towards `color` by ab_glyph's coverage
/// c ∈ [0, 1], p ← p + c (color − p). Glyphs are placed at their advances plus kerning, each
/// outline at its own bearing (plotters' text path drops the bearing, which spaces letters
/// unevenly, so the renderer lays the glyphs out itself). Pixels outside the image are clipped.
/// Returns x + [`text_width`].
pub fn draw_text(
    img: &mut RgbImage,
    x: i64,
    y: i64,
    text: &str,
    scale: u32,
    color: [u8; 3],
) -> i64 {
    let end = x + i64::from(text_width(text, scale));
    let Some(f) = font() else { return end };
    let px = font_px(scale) as f32;
    let sf = f.as_scaled(px);
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let mut caret = x as f32;
    let baseline = y as f32 + sf.ascent();
    let mut prev = None;
    for c in text.chars() {
        let id = sf.glyph_id(c);
        if let Some(p) = prev {
            caret += sf.kern(p, id);
        }
        prev = Some(id);
        let glyph = id.with_scale_and_position(px, ab_glyph::point(caret, baseline));
        caret += sf.h_advance(id);
        let Some(outline) = f.outline_glyph(glyph) else {
            continue;
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, cov| {
            let (qx, qy) = (
                b.min.x as i64 + i64::from(gx),
                b.min.y as i64 + i64::from(gy),
            );
            if (0..w).contains(&qx) && (0..h).contains(&qy) {
                let p = img.get_pixel_mut(qx as u32, qy as u32);
                let a = f64::from(cov.clamp(0.0, 1.0));
                for (q, c) in p.0.iter_mut().zip(color) {
                    let v = f64::from(*q);
                    *q = (v + a * (f64::from(c) - v)).round() as u8;
                }
            }
        });
    }
    end
}
