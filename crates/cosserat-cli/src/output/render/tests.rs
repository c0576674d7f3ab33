//! Unit tests for the renderer (the CLI is a binary crate, so they live here rather than in `tests/`).

use super::*;

const WHITE: [u8; 3] = [255, 255, 255];

fn px(img: &RgbImage, x: u32, y: u32) -> [u8; 3] {
    img.get_pixel(x, y).0
}

/// Options for exact-colour tests: no lighting, no legend, white background.
fn flat(w: u32, h: u32) -> RenderOptions {
    RenderOptions {
        legend: false,
        shading: false,
        ..RenderOptions::sized(w, h)
    }
}

/// Orthographic top camera centred on the origin showing [-1, 1]² across the shorter side.
fn top_unit() -> Camera {
    Camera {
        eye: [0.0, 0.0, 10.0],
        target: [0.0, 0.0, 0.0],
        up: [0.0, 1.0, 0.0],
        projection: Projection::Orthographic { half_extent: 1.0 },
    }
}

/// The test triangle around the origin: base at y = −0.4 from x = −0.5 to 0.5, apex (0, 0.6).
const TRI: [[f64; 3]; 3] = [[-0.5, -0.4, 0.0], [0.5, -0.4, 0.0], [0.0, 0.6, 0.0]];

/// [`TRI`] as face (0 1 2), seen by [`top_unit`] with `values` styled by `style`, and its stats.
fn render_tri(values: &[f64], style: &FieldStyle, opts: &RenderOptions) -> (RgbImage, RenderStats) {
    render_mesh_with_stats(&TRI, &[[0, 1, 2]], Some((values, style)), &top_unit(), opts)
}

/// The library's unit icosphere with `levels` subdivisions (outward, counter-clockwise faces).
fn icosphere(levels: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let g = cosserat::mesh::build::icosphere(levels, 1.0);
    (
        g.positions.iter().map(|p| [p.x, p.y, p.z]).collect(),
        g.faces,
    )
}

/// `<target dir>/render-figures/`, derived from the test executable's location
/// (`<target>/debug/deps/<exe>`), created if missing.
fn figure_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let target = exe
        .ancestors()
        .nth(3)
        .map_or_else(|| PathBuf::from("target"), Path::to_path_buf);
    let dir = target.join("render-figures");
    std::fs::create_dir_all(&dir).expect("create figure dir");
    dir
}

fn tmp_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "tmp"))
        .collect()
}

#[test]
fn colormap_endpoints_are_exact_stops_and_clamped() {
    for (map, first, last) in [
        (ColorMap::Viridis, [68, 1, 84], [253, 231, 37]),
        (ColorMap::Coolwarm, [59, 76, 192], [180, 4, 38]),
        (ColorMap::Magma, [0, 0, 4], [252, 253, 191]),
    ] {
        assert_eq!(map.color(0.0), first, "{map:?} at 0");
        assert_eq!(map.color(1.0), last, "{map:?} at 1");
        assert_eq!(map.color(-3.0), first, "{map:?} clamps below");
        assert_eq!(map.color(7.0), last, "{map:?} clamps above");
        assert_eq!(map.color(f64::NAN), FLAG_COLOR);
        // Interior stops are hit exactly at t = k / (stops − 1).
        let stops = map.stops();
        let m = (stops.len() - 1) as f64;
        for (k, s) in stops.iter().enumerate() {
            assert_eq!(map.color(k as f64 / m), *s, "{map:?} stop {k}");
        }
    }
    // Coolwarm's midpoint is its neutral grey; viridis at 0.5 is halfway between stops 3 and 4
    // ((39+31)/2, (127+161)/2, (142+135)/2 rounded) = (35, 144, 139).
    assert_eq!(ColorMap::Coolwarm.color(0.5), [221, 221, 221]);
    assert_eq!(ColorMap::Viridis.color(0.5), [35, 144, 139]);
}

#[test]
fn field_style_normalization() {
    let lin = FieldStyle::new("e", ColorMap::Viridis);
    assert_eq!(lin.resolved_range(&[3.0, f64::NAN, -1.0, 2.0]), (-1.0, 3.0));
    assert_eq!(lin.normalize(1.0, (-1.0, 3.0)), 0.5);
    assert_eq!(lin.normalize(9.0, (-1.0, 3.0)), 1.0);
    assert!(lin.normalize(f64::INFINITY, (-1.0, 3.0)).is_nan());
    assert_eq!(
        lin.normalize(2.0, (2.0, 2.0)),
        0.5,
        "degenerate range maps to 0.5"
    );
    let sym = FieldStyle {
        symmetric: true,
        ..FieldStyle::new("s", ColorMap::Coolwarm)
    };
    assert_eq!(sym.resolved_range(&[-0.5, 2.0]), (-2.0, 2.0));
    let log = FieldStyle::new("l", ColorMap::Magma).with_log(true);
    assert_eq!(log.resolved_range(&[0.0, 1e-4, 1e-2, -5.0]), (1e-4, 1e-2));
    assert!((log.normalize(1e-3, (1e-4, 1e-2)) - 0.5).abs() < 1e-12);
    assert_eq!(log.normalize(-1.0, (1e-4, 1e-2)), 0.0);
    assert!((log.value_at(0.5, (1e-4, 1e-2)) - 1e-3).abs() < 1e-15);
    let fixed = FieldStyle::new("f", ColorMap::Viridis).with_range(0.0, 10.0);
    assert_eq!(fixed.resolved_range(&[50.0]), (0.0, 10.0));
}

#[test]
fn tick_labels_use_short_scientific_notation_and_stay_distinct() {
    assert_eq!(
        format_ticks(&[0.001, 0.0042, 0.0065]),
        ["1.0e-3", "4.2e-3", "6.5e-3"]
    );
    assert_eq!(format_ticks(&[0.0, 0.5, 1.0]), ["0", "5.0e-1", "1.0e0"]);
    // 0.99, 1.0, 1.01 need two decimals to differ.
    assert_eq!(
        format_ticks(&[0.99, 1.0, 1.01]),
        ["9.90e-1", "1.00e0", "1.01e0"]
    );
}

#[test]
fn single_triangle_top_down_has_colormap_colour_at_centre() {
    // Triangle around the origin; 200×200 image, 100 px per world unit, origin at pixel (100, 100).
    let values = [2.5; 3];
    let style = FieldStyle::new("const", ColorMap::Viridis);
    let (img, stats) = render_tri(&values, &style, &flat(200, 200));
    assert_eq!(stats.faces_drawn, 1);
    assert_eq!(stats.nonfinite_field_values, 0);
    // Constant field: degenerate auto range maps to t = 0.5.
    assert_eq!(px(&img, 100, 100), ColorMap::Viridis.color(0.5));
    // Outside the triangle (top-left corner, and just outside the left edge) stays background.
    assert_eq!(px(&img, 5, 5), WHITE);
    assert_eq!(px(&img, 60, 50), WHITE);
    // Covered area ≈ triangle area (1 × 1 / 2 world units² = 5000 px²) within edge rounding.
    let covered = img.pixels().filter(|p| p.0 != WHITE).count();
    assert!((covered as f64 - 5000.0).abs() < 150.0, "covered {covered}");
    assert_eq!(covered, stats.pixels_covered);
    // +y is up: the apex (world y = 0.6) is near the top of the image (pixel y ≈ 40).
    assert_ne!(px(&img, 100, 45), WHITE);
    assert_eq!(px(&img, 100, 35), WHITE);
}

#[test]
fn shading_keeps_colour_within_lighting_bounds() {
    let values = [2.5; 3];
    let style = FieldStyle::new("const", ColorMap::Viridis);
    let opts = RenderOptions {
        legend: false,
        ..RenderOptions::sized(200, 200)
    };
    let img = render_tri(&values, &style, &opts).0;
    let lit = px(&img, 100, 100);
    let unlit = ColorMap::Viridis.color(0.5);
    // Lambert + ambient only darkens: intensity ∈ [AMBIENT, 1].
    for c in 0..3 {
        let lo = (f64::from(unlit[c]) * AMBIENT).floor() as u8;
        assert!(
            lit[c] <= unlit[c] && lit[c] >= lo,
            "channel {c}: {lit:?} vs {unlit:?}"
        );
    }
    // Facing the camera with a light from the viewer's side: clearly brighter than ambient only.
    assert!(f64::from(lit[1]) > 0.6 * f64::from(unlit[1]), "{lit:?}");
}

#[test]
fn nearer_triangle_occludes_farther_one_in_either_order() {
    // Two overlapping triangles; the one at z = 1 is nearer to the top camera than z = 0.
    let pos = [
        [-0.8, -0.8, 0.0],
        [0.8, -0.8, 0.0],
        [0.0, 0.8, 0.0],
        [-0.6, -0.6, 1.0],
        [0.6, -0.6, 1.0],
        [0.0, 0.6, 1.0],
    ];
    let values = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let style = FieldStyle::new("id", ColorMap::Coolwarm).with_range(0.0, 1.0);
    for faces in [[[0, 1, 2], [3, 4, 5]], [[3, 4, 5], [0, 1, 2]]] {
        let img = render_mesh(
            &pos,
            &faces,
            Some((&values, &style)),
            &top_unit(),
            &flat(200, 200),
        );
        assert_eq!(
            px(&img, 100, 100),
            ColorMap::Coolwarm.color(1.0),
            "{faces:?}"
        );
        // Near the far triangle's base corner only the far triangle is present.
        assert_eq!(
            px(&img, 30, 175),
            ColorMap::Coolwarm.color(0.0),
            "{faces:?}"
        );
    }
    // Same check under a perspective camera from above.
    let cam = Camera {
        eye: [0.0, 0.0, 5.0],
        target: [0.0, 0.0, 0.0],
        up: [0.0, 1.0, 0.0],
        projection: Projection::Perspective { fov_deg: 40.0 },
    };
    for faces in [[[0, 1, 2], [3, 4, 5]], [[3, 4, 5], [0, 1, 2]]] {
        let img = render_mesh(&pos, &faces, Some((&values, &style)), &cam, &flat(200, 200));
        assert_eq!(
            px(&img, 100, 100),
            ColorMap::Coolwarm.color(1.0),
            "{faces:?}"
        );
    }
}

#[test]
fn back_faces_get_a_different_tint() {
    let opts = RenderOptions::sized(200, 200);
    let from_above = render_mesh(&TRI, &[[0, 1, 2]], None, &top_unit(), &opts);
    let from_below = render_mesh(&TRI, &[[0, 2, 1]], None, &top_unit(), &opts);
    let (front, back) = (px(&from_above, 100, 100), px(&from_below, 100, 100));
    assert_ne!(front, WHITE);
    assert_ne!(back, WHITE);
    // Same geometry and lighting, so only the tint differs: back is warmer (r/b larger).
    let warmth = |c: [u8; 3]| f64::from(c[0]) / f64::from(c[2]);
    assert!(
        warmth(back) > warmth(front) * 1.15,
        "front {front:?} back {back:?}"
    );
}

#[test]
fn wireframe_darkens_edges_only() {
    let values = [1.0; 3];
    let style = FieldStyle::new("c", ColorMap::Viridis);
    let opts = RenderOptions {
        wireframe: true,
        ..flat(200, 200)
    };
    let img = render_tri(&values, &style, &opts).0;
    let fill = ColorMap::Viridis.color(0.5);
    assert_eq!(px(&img, 100, 100), fill, "interior untouched");
    // Bottom edge at world y = −0.4 → pixel row 140 (centre 140.5 is 0.5 px from the edge).
    let edge = px(&img, 100, 139);
    assert!(
        edge.iter().zip(fill).all(|(e, f)| *e < f),
        "edge {edge:?} vs fill {fill:?}"
    );
}

#[test]
fn non_finite_field_values_are_magenta_and_counted() {
    let style = FieldStyle::new("bad", ColorMap::Viridis).with_range(0.0, 1.0);
    // All non-finite.
    let values = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let (img, stats) = render_tri(&values, &style, &flat(200, 200));
    assert_eq!(stats.nonfinite_field_values, 3);
    assert_eq!(px(&img, 100, 100), FLAG_COLOR);
    // One NaN vertex (the apex): magenta near it, the finite colour near the others.
    let values = [0.0, 0.0, f64::NAN];
    let (img, stats) = render_tri(&values, &style, &flat(200, 200));
    assert_eq!(stats.nonfinite_field_values, 1);
    assert_eq!(px(&img, 100, 50), FLAG_COLOR, "near the NaN apex");
    assert_eq!(
        px(&img, 60, 135),
        ColorMap::Viridis.color(0.0),
        "near a finite corner"
    );
    // A field shorter than the vertex list: the missing vertex is flagged, no panic.
    let short = [0.0, 0.0];
    let (img, stats) = render_tri(&short, &style, &flat(200, 200));
    assert!(stats.field_len_mismatch);
    assert_eq!(stats.nonfinite_field_values, 1);
    assert_eq!(px(&img, 100, 50), FLAG_COLOR);
    // With the legend on, the count is printed in magenta in the legend strip (anti-aliased
    // text: magenta blended into white keeps red and blue at 255 and lowers green).
    let opts = RenderOptions {
        shading: false,
        ..RenderOptions::sized(300, 200)
    };
    let img = render_tri(&values, &style, &opts).0;
    let strip_x = 300 - 80;
    let magenta_in_legend = (0..200)
        .flat_map(|y| (strip_x..300).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = px(&img, x, y);
            p[0] == 255 && p[2] == 255 && p[1] < 160
        })
        .count();
    assert!(
        magenta_in_legend > 20,
        "magenta legend pixels: {magenta_in_legend}"
    );
}

#[test]
fn text_renderer_draws_inside_its_line_box() {
    let mut img = RgbImage::from_pixel(140, 50, Rgb(WHITE));
    let w = text_width("1.2e-3 Δα", 2);
    let end = draw_text(&mut img, 10, 5, "1.2e-3 Δα", 2, [0, 0, 0]);
    assert_eq!(end, 10 + i64::from(w));
    // DejaVu Sans at 26 px: digits are about 0.55 em wide, so 9 glyphs are 100–150 px.
    assert!((100..150).contains(&w), "width {w}");
    let inked: Vec<(u32, u32)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0 != WHITE)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(inked.len() > 200, "inked {}", inked.len());
    let lh = line_height(2);
    for &(x, y) in &inked {
        assert!(
            (10..=10 + w).contains(&x) && (5..5 + lh).contains(&y),
            "({x}, {y}) outside {w}×{lh}"
        );
    }
    // The ink spans most of the box: it starts within 3 px of x = 10 and ends within 4 px of
    // the advance width.
    let min_x = inked.iter().map(|p| p.0).min().unwrap_or(0);
    let max_x = inked.iter().map(|p| p.0).max().unwrap_or(0);
    assert!(
        min_x <= 13 && max_x + 4 >= 10 + w,
        "ink x {min_x}..{max_x}, width {w}"
    );
    // Anti-aliased: some pixels are neither white nor black.
    assert!(img.pixels().any(|p| p.0[0] > 40 && p.0[0] < 215));
}

#[test]
fn legend_draws_bar_and_labels_on_the_right() {
    let values = [0.001, 0.0065, 0.004];
    let style = FieldStyle::new("metric error", ColorMap::Viridis);
    let opts = RenderOptions {
        shading: false,
        ..RenderOptions::sized(320, 240)
    };
    let img = render_tri(&values, &style, &opts).0;
    // Re-derive the layout the renderer uses.
    let labels = format_ticks(&[0.001, 0.00375, 0.0065]);
    let legend = Legend {
        name: style.name.clone(),
        map: style.map,
        labels: [labels[0].clone(), labels[1].clone(), labels[2].clone()],
        nonfinite: 0,
        scale: 1,
    };
    let strip_x = 320 - legend.width();
    let bar_x = strip_x + legend.pad();
    let label_x = bar_x + legend.bar_width() + 1 + 7;
    // The bar's top and bottom rows are the map's ends.
    let bar_col: Vec<[u8; 3]> = (0..240).map(|y| px(&img, bar_x + 3, y)).collect();
    assert!(bar_col.contains(&ColorMap::Viridis.color(1.0)));
    assert!(bar_col.contains(&ColorMap::Viridis.color(0.0)));
    let bar_top = bar_col
        .iter()
        .position(|c| *c == ColorMap::Viridis.color(1.0))
        .unwrap_or(0) as u32;
    // Tick labels: dark pixels in the label column region below the caption, in three separate
    // vertical groups.
    let dark_rows: Vec<u32> = (bar_top - 4..240)
        .filter(|&y| (label_x..320).any(|x| px(&img, x, y)[0] < 100))
        .collect();
    let groups = dark_rows.windows(2).filter(|w| w[1] > w[0] + 1).count() + 1;
    assert!(
        dark_rows.len() >= 3 * 7,
        "dark label rows {}",
        dark_rows.len()
    );
    assert_eq!(groups, 3, "three tick labels, rows {dark_rows:?}");
    // The caption sits above the bar.
    let caption = (0..bar_top.saturating_sub(2))
        .flat_map(|y| (strip_x - 40..320).map(move |x| (x, y)))
        .filter(|&(x, y)| px(&img, x, y)[0] < 100)
        .count();
    assert!(caption > 30, "caption pixels {caption}");
    // The mesh stays inside the plot area left of the strip.
    assert_eq!(px(&img, strip_x - 1, 120), WHITE);
}

#[test]
fn degenerate_inputs_never_panic_and_keep_the_title() {
    let opts = RenderOptions::sized(160, 120).with_title("empty (t=0)");
    let cam = Camera::fit_default(&[]);
    let title_ink = |img: &RgbImage| {
        img.enumerate_pixels()
            .filter(|(_, y, p)| *y < 20 && p.0 != WHITE)
            .count()
    };
    // Empty everything.
    let (img, stats) = render_mesh_with_stats(&[], &[], None, &cam, &opts);
    assert_eq!(img.dimensions(), (160, 120));
    assert!(title_ink(&img) > 30);
    assert_eq!(stats.faces_drawn, 0);
    // Out-of-range indices, NaN positions, a zero-area triangle and a face through the eye.
    let pos = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [f64::NAN, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 0.0, 10.0],
    ];
    let faces = [[0, 1, 9], [0, 1, 2], [0, 1, 3], [0, 1, 4]];
    let cam = top_unit();
    let (img, stats) = render_mesh_with_stats(&pos, &faces, None, &cam, &opts);
    assert_eq!(stats.faces_invalid, 2);
    assert_eq!(
        stats.faces_degenerate, 2,
        "collinear, and edge-on to the top view"
    );
    assert_eq!(stats.faces_drawn, 0);
    assert!(title_ink(&img) > 30);
    let persp = Camera {
        projection: Projection::Perspective { fov_deg: 60.0 },
        ..cam
    };
    let (_, stats) = render_mesh_with_stats(&pos, &[[0, 1, 4]], None, &persp, &opts);
    assert_eq!(stats.faces_behind_camera, 1);
    // Zero-size image and all-NaN field with legend: no panic.
    let tiny = RenderOptions::sized(0, 0);
    let style = FieldStyle::new("x", ColorMap::Magma).with_log(true);
    let vals = [f64::NAN; 5];
    let img = render_mesh(&pos, &faces, Some((&vals, &style)), &cam, &tiny);
    assert_eq!(img.dimensions(), (0, 0));
    let img = render_mesh(
        &pos,
        &faces,
        Some((&vals, &style)),
        &cam,
        &RenderOptions::sized(40, 30),
    );
    assert_eq!(img.dimensions(), (40, 30));
    // Degenerate cameras: eye == target, up parallel to the view direction.
    let weird = Camera {
        eye: [0.0; 3],
        target: [0.0; 3],
        up: [0.0, 0.0, 1.0],
        projection: Projection::Orthographic {
            half_extent: f64::NAN,
        },
    };
    let _ = render_mesh(&pos, &faces, None, &weird, &opts);
}

#[test]
fn fitted_cameras_frame_the_mesh_in_the_plot_area() {
    let (pos, faces) = icosphere(3);
    let pos: Vec<[f64; 3]> = pos
        .iter()
        .map(|p| [3.0 + 2.0 * p[0], -1.0 + 2.0 * p[1], 0.5 + 2.0 * p[2]])
        .collect();
    for cam in [Camera::fit_default(&pos), Camera::top(&pos)] {
        let (img, stats) =
            render_mesh_with_stats(&pos, &faces, None, &cam, &RenderOptions::sized(240, 180));
        assert_eq!(stats.faces_invalid + stats.faces_behind_camera, 0);
        let covered: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0 != WHITE)
            .map(|(x, y, _)| (x, y))
            .collect();
        let n = covered.len() as f64;
        let mx = covered.iter().map(|p| f64::from(p.0)).sum::<f64>() / n;
        let my = covered.iter().map(|p| f64::from(p.1)).sum::<f64>() / n;
        assert!(
            (mx - 120.0).abs() < 3.0 && (my - 90.0).abs() < 3.0,
            "centroid ({mx}, {my})"
        );
        // Not clipped: nothing on the border rows/columns.
        assert!(covered
            .iter()
            .all(|&(x, y)| x > 0 && y > 0 && x < 239 && y < 179));
        // Fills a good part of the shorter side: disc diameter > 60% of 180 px.
        let ys = covered.iter().map(|p| p.1);
        let (y0, y1) = (ys.clone().min().unwrap_or(0), ys.max().unwrap_or(0));
        assert!(f64::from(y1 - y0) > 0.6 * 180.0, "height {}", y1 - y0);
    }
}

#[test]
fn side_by_side_composes_panels_with_labels() {
    let a = RgbImage::from_pixel(50, 40, Rgb(WHITE));
    let b = RgbImage::from_pixel(30, 60, Rgb([10, 200, 10]));
    let out = side_by_side(&[a, b], &["paper", "ours"]);
    let strip = text::LINE_HEIGHT + 4;
    assert_eq!(out.dimensions(), (8 + 50 + 8 + 30 + 8, 60 + strip + 8));
    assert_eq!(px(&out, 8 + 50 + 8 + 15, strip + 30), [10, 200, 10]);
    let label_ink = (0..strip)
        .flat_map(|y| (0..out.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| px(&out, x, y) != WHITE)
        .count();
    assert!(label_ink > 40, "label pixels {label_ink}");
    assert_eq!(side_by_side(&[], &[]).dimensions(), (1, 1));
}

#[test]
fn save_png_is_atomic_and_lossless() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("frame.png");
    let (pos, faces) = icosphere(2);
    let img = render_mesh(
        &pos,
        &faces,
        None,
        &Camera::fit_default(&pos),
        &RenderOptions::sized(64, 48),
    );
    save_png(&img, &path).expect("save");
    assert!(
        tmp_files(dir.path()).is_empty(),
        "left behind: {:?}",
        tmp_files(dir.path())
    );
    let back = image::open(&path).expect("decode").to_rgb8();
    assert_eq!(back, img);
    // Overwrite works; a failing write (missing directory) leaves nothing behind and names the path.
    save_png(&img, &path).expect("overwrite");
    let bad = dir.path().join("missing").join("x.png");
    let err = save_png(&img, &bad).expect_err("missing dir");
    assert!(format!("{err:#}").contains("x.png.tmp"), "{err:#}");
    assert!(save_png(&RgbImage::new(0, 0), dir.path().join("z.png")).is_err());
    assert!(tmp_files(dir.path()).is_empty());
}

#[test]
fn gif_writer_frame_count_round_trips_and_is_atomic() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (pos, faces) = icosphere(2);
    let cam = Camera::fit_default(&pos);
    let path = dir.path().join("anim.gif");
    let mut gw = GifWriter::new(&path, 7);
    for k in 0..4 {
        let moved: Vec<[f64; 3]> = pos
            .iter()
            .map(|p| [p[0] + 0.1 * f64::from(k), p[1], p[2]])
            .collect();
        let img = render_mesh(&moved, &faces, None, &cam, &RenderOptions::sized(80, 60));
        gw.add_frame(&img).expect("frame");
    }
    assert_eq!(gw.frame_count(), 4);
    // Size mismatch is a typed error, not a panic, and the writer stays usable.
    assert!(gw.add_frame(&RgbImage::new(10, 10)).is_err());
    assert!(!path.exists(), "nothing at the final path before finish");
    let out = gw.finish().expect("finish");
    assert_eq!(out, path);
    assert!(tmp_files(dir.path()).is_empty());

    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(File::open(&path).expect("open"))
        .expect("header");
    assert_eq!((dec.width(), dec.height()), (80, 60));
    assert_eq!(dec.repeat(), gif::Repeat::Infinite);
    let mut n = 0;
    while let Some(frame) = dec.read_next_frame().expect("frame") {
        assert_eq!(frame.delay, 7);
        n += 1;
    }
    assert_eq!(n, 4);
    // No frames: error, and nothing written. Dropping an unfinished writer removes its temp file.
    assert!(GifWriter::new(dir.path().join("none.gif"), 5)
        .finish()
        .is_err());
    let mut gw = GifWriter::new(dir.path().join("dropped.gif"), 5);
    gw.add_frame(&RgbImage::new(8, 8)).expect("frame");
    assert_eq!(tmp_files(dir.path()).len(), 1);
    drop(gw);
    assert!(tmp_files(dir.path()).is_empty());
    assert!(!dir.path().join("dropped.gif").exists());
}

/// Writes the figures under `<target>/render-figures/` for visual inspection, and times GIF encoding
/// of 480×360 frames (printed; asserted only against a generous 1 s per frame).
#[test]
fn write_inspection_figures() {
    let dir = figure_dir();
    let (pos, faces) = icosphere(3);
    // A smooth field with a signed and an unsigned variant; one NaN vertex to show the flag.
    let mut field: Vec<f64> = pos
        .iter()
        .map(|p| 1e-3 * (1.0 + p[2] + 0.5 * p[0] * p[1]))
        .collect();
    let signed: Vec<f64> = pos.iter().map(|p| p[0] * p[2]).collect();
    // Flag the vertex facing the default camera most directly, so the magenta patch is visible.
    let d = Camera::DEFAULT_VIEW_DIR;
    let facing = (0..pos.len())
        .max_by(|&a, &b| dot(pos[a], d).total_cmp(&dot(pos[b], d)))
        .unwrap_or(0);
    field[facing] = f64::NAN;
    let style = FieldStyle::new("metric error |Δa|", ColorMap::Viridis);
    let opts = RenderOptions {
        wireframe: true,
        ..RenderOptions::sized(480, 360).with_title("icosphere n=3: error field (viridis)")
    };
    let (img, stats) = render_mesh_with_stats(
        &pos,
        &faces,
        Some((&field, &style)),
        &Camera::fit_default(&pos),
        &opts,
    );
    assert_eq!(stats.nonfinite_field_values, 1);
    save_png(&img, dir.join("icosphere.png")).expect("save");

    let sstyle = FieldStyle {
        symmetric: true,
        ..FieldStyle::new("κ_11 − K", ColorMap::Coolwarm)
    };
    let img2 = render_mesh(
        &pos,
        &faces,
        Some((&signed, &sstyle)),
        &Camera::top(&pos),
        &RenderOptions::sized(480, 360).with_title("top view, coolwarm"),
    );
    // An open cloth-like sheet (half sphere cap) seen from below shows the back-face tint.
    let cap: Vec<[u32; 3]> = faces
        .iter()
        .copied()
        .filter(|f| f.iter().all(|&v| pos[v as usize][2] >= -1e-9))
        .collect();
    let img3 = render_mesh(
        &pos,
        &cap,
        None,
        &Camera::fit(&pos, [-1.0, -1.3, -0.6]),
        &RenderOptions::sized(480, 360).with_title("open cap from below"),
    );
    let panel = side_by_side(
        &[img.clone(), img2, img3],
        &["3/4 view", "top", "back faces"],
    );
    save_png(&panel, dir.join("panel.png")).expect("save panel");

    // Font sheet.
    let mut sheet = RgbImage::from_pixel(420, 110, Rgb(WHITE));
    let lines = [
        " !\"#$%&'()*+,-./0123456789:;<=>?@",
        "ABCDEFGHIJKLMNOPQRSTUVWXYZ[\\]^_`",
        "abcdefghijklmnopqrstuvwxyz{|}~",
        "×·±°²− αβεζθκλμνξρσφωΓΔ ∇∞≤≥≈‖",
        "1.2e-3 (x=5%) κ_11 − K  |Δa|/|A|",
    ];
    for (i, l) in lines.iter().enumerate() {
        draw_text(&mut sheet, 4, 4 + 20 * i as i64, l, 2, [0, 0, 0]);
    }
    save_png(&sheet, dir.join("font.png")).expect("save font");

    // GIF timing: 10 frames of a rotating view at 480×360.
    let mut gw = GifWriter::new(dir.join("spin.gif"), 8);
    let mut encode = std::time::Duration::ZERO;
    let mut render = std::time::Duration::ZERO;
    let frames = 10;
    for k in 0..frames {
        let a = f64::from(k) / f64::from(frames) * std::f64::consts::TAU;
        let cam = Camera::fit(&pos, [a.cos() * 1.6, a.sin() * 1.6, 1.1]);
        let t0 = std::time::Instant::now();
        let img = render_mesh(&pos, &faces, Some((&field, &style)), &cam, &opts);
        let t1 = std::time::Instant::now();
        gw.add_frame(&img).expect("frame");
        render += t1 - t0;
        encode += t1.elapsed();
    }
    gw.finish().expect("finish gif");
    // Decode the first GIF frame back: NeuQuant keeps the picture close to the rendered frame.
    let first = render_mesh(
        &pos,
        &faces,
        Some((&field, &style)),
        &Camera::fit(&pos, [1.6, 0.0, 1.1]),
        &opts,
    );
    let mut dopts = gif::DecodeOptions::new();
    dopts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = dopts
        .read_info(File::open(dir.join("spin.gif")).expect("open gif"))
        .expect("gif header");
    let frame = dec.read_next_frame().expect("decode").expect("one frame");
    let rgb: Vec<u8> = frame
        .buffer
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let decoded = RgbImage::from_raw(480, 360, rgb).expect("frame size");
    let mean_err = decoded
        .as_raw()
        .iter()
        .zip(first.as_raw())
        .map(|(a, b)| f64::from(a.abs_diff(*b)))
        .sum::<f64>()
        / first.as_raw().len() as f64;
    save_png(&decoded, dir.join("spin-frame0.png")).expect("save frame");
    println!("GIF frame 0 mean abs channel error vs source: {mean_err:.2}");
    assert!(mean_err < 4.0, "GIF quantization error {mean_err}");
    let per_render = render.as_secs_f64() / f64::from(frames);
    let per_encode = encode.as_secs_f64() / f64::from(frames);
    println!(
        "480x360, {} faces: render {:.1} ms/frame, GIF encode {:.1} ms/frame; figures in {}",
        faces.len(),
        per_render * 1e3,
        per_encode * 1e3,
        dir.display()
    );
    assert!(per_encode < 1.0, "GIF encode {per_encode} s/frame");
}

/// The sphere body of the decor tests: the icosphere (level 2) of radius `r` centred at `c`.
fn ball(c: [f64; 3], r: f64) -> Body {
    let (pos, faces) = icosphere(2);
    Body {
        name: "ball".into(),
        positions: pos
            .iter()
            .map(|p| [c[0] + r * p[0], c[1] + r * p[1], c[2] + r * p[2]])
            .collect(),
        triangles: faces,
        color: [200, 60, 40],
        pose: Pose::IDENTITY,
    }
}

#[test]
fn decor_draws_the_body_the_ground_and_its_shadow() {
    // A ball resting on the ground z = 0, seen from straight above (orthographic), unlit; a
    // small sheet triangle off to the side.
    let body = ball([0.0, 0.0, 0.3], 0.3);
    let sheet: Vec<[f64; 3]> = TRI
        .iter()
        .map(|p| [p[0] * 0.2 + 0.7, p[1] * 0.2 + 0.7, 0.05])
        .collect();
    let mut all = sheet.clone();
    all.extend_from_slice(&body.positions);
    let cam = Camera::top(&all);
    let opts = RenderOptions {
        decor: Decor {
            ground: Some(0.0),
            bodies: vec![body.clone()],
        },
        ..flat(240, 240)
    };
    let (img, stats) = render_mesh_with_stats(&sheet, &[[0, 1, 2]], None, &cam, &opts);
    // Seen from straight above, the faces on the equator are edge-on (degenerate).
    assert_eq!(
        stats.faces_drawn + stats.faces_degenerate,
        1 + body.triangles.len()
    );
    assert_eq!(stats.faces_invalid, 0);
    assert!(
        stats.ground_pixels > 10_000,
        "ground pixels {}",
        stats.ground_pixels
    );
    let proj = Projector::new(
        &cam,
        PlotArea {
            x: 0,
            y: 0,
            w: 240,
            h: 240,
        },
    );
    let at = |p: [f64; 3]| {
        let q = proj.project(p).unwrap();
        px(&img, q[0] as u32, q[1] as u32)
    };
    // The ball's top is its own colour exactly (unlit).
    assert_eq!(at([0.0, 0.0, 0.6]), body.color);
    // Its shadow falls away from the light (towards −x −y): a ground point there, outside the
    // ball's silhouette (0.39 from its axis > 0.3), is darker than the far ground by more than
    // the checker's 4.5 %.
    let shadow = at([-0.34, -0.2, 0.0]);
    let far = at([-0.8, 0.8, 0.0]);
    let luma = |c: [u8; 3]| f64::from(c[0]) + f64::from(c[1]) + f64::from(c[2]);
    assert!(
        luma(shadow) < 0.85 * luma(far),
        "shadow {shadow:?} vs ground {far:?}"
    );
    // The lit side (+x +y) has no shadow there: within the checker's contrast of the far ground.
    let lit = at([0.34, 0.2, 0.0]);
    assert!(
        luma(lit) > 0.95 * luma(far),
        "lit side {lit:?} vs ground {far:?}"
    );

    // Seen from below the ground, no ground is drawn.
    let below = Camera::fit(&all, [0.3, 0.2, -1.0]);
    let stats = render_mesh_with_stats(&sheet, &[[0, 1, 2]], None, &below, &opts).1;
    assert_eq!(stats.ground_pixels, 0);
    // A body face indexing outside its body is invalid, not a panic.
    let mut broken = body;
    broken.triangles[0][1] = 10_000;
    let opts = RenderOptions {
        decor: Decor {
            ground: None,
            bodies: vec![broken],
        },
        ..flat(64, 64)
    };
    let stats = render_mesh_with_stats(&sheet, &[[0, 1, 2]], None, &cam, &opts).1;
    assert_eq!(stats.faces_invalid, 1);
}

#[test]
fn write_decor_figure() {
    // A draped sheet over a ball on the ground, shaded, with the wireframe: for the eye.
    let n = 24u32;
    let mut pos = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (
                f64::from(i) / f64::from(n) - 0.5,
                f64::from(j) / f64::from(n) - 0.5,
            );
            let r2 = x * x + y * y;
            pos.push([x * 1.2, y * 1.2, 0.05 + 0.55 * (-r2 / 0.05).exp()]);
        }
    }
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            faces.push([a, a + 1, a + n + 2]);
            faces.push([a, a + n + 2, a + n + 1]);
        }
    }
    let body = ball([0.0, 0.0, 0.3], 0.28);
    let opts = RenderOptions {
        wireframe: true,
        decor: Decor {
            ground: Some(0.0),
            bodies: vec![body],
        },
        ..RenderOptions::sized(480, 360).with_title("decor: ground, soft shadow, a body")
    };
    let img = render_mesh(&pos, &faces, None, &Camera::fit_default(&pos), &opts);
    save_png(&img, figure_dir().join("decor.png")).expect("save");
}
