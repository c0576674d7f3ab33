//! The drape test's measures (Cusick drape meter, BS 5058 / ISO 9073-9): the drape coefficient
//! from the shadow of the draped specimen and the number of folds (nodes).
//!
//! * DC = (A_s − A_d) / (A_D − A_d), dimensionless: A_D the specimen's area, A_d the pedestal
//!   disc's, A_s the shadow, the area of the cloth projected on the xy plane (looking down −z; the
//!   pedestal is under the cloth, so the shadow holds it). DC = 1 for a specimen that stays flat,
//!   0 for one that hangs straight down from the pedestal's rim.
//! * A_s is rasterised: a square grid of cells of side h (m) over the projected cloth, a cell is
//!   in the shadow when its centre lies in a projected triangle (closed). The error of that count
//!   is at most the area of the cells the boundary passes through; [`Drape::area_error`] estimates
//!   that as the area of the shadow's boundary cells (cells in the shadow with a 4-neighbour
//!   outside, and the reverse: about twice the cells a smooth boundary crosses), and [`Drape::coefficient_error`] as that over A_D − A_d.
//! * Folds: the boundary radius r(θ) (m) about the pedestal's centre, the largest distance of a
//!   shadow cell centre in each of `bins` equal angular bins, smoothed by a periodic Gaussian of
//!   standard deviation `smoothing` (rad); a fold is a local maximum of the smoothed r(θ) whose
//!   topographic prominence (height above the higher of the two lowest points between it and the
//!   nearest higher samples on each side — an equal one counts as higher on the left —, or above
//!   the global minimum for the highest) is at least
//!   `prominence` (m).

use crate::math::{Point3, Real};

/// Parameters of [`drape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrapeOptions {
    /// Pedestal centre (x, y) (m).
    pub centre: [Real; 2],
    /// A_D: the specimen's area (m², > 0), e.g. its rest area.
    pub specimen_area: Real,
    /// A_d: the pedestal disc's area (m², 0 < A_d < A_D).
    pub pedestal_area: Real,
    /// Raster cell side h (m, > 0).
    pub cell: Real,
    /// Angular bins of r(θ) (≥ 8).
    pub bins: usize,
    /// Standard deviation of the periodic Gaussian smoothing of r(θ) (rad, ≥ 0).
    pub smoothing: Real,
    /// Minimum prominence of a fold (m, ≥ 0).
    pub prominence: Real,
}

impl DrapeOptions {
    /// The defaults for a specimen of radius `r_specimen` on a pedestal of radius `r_pedestal`
    /// (m) centred at the origin: A_D = π R_D², A_d = π R_d², h = R_D/1000, 360 bins,
    /// smoothing 3°, prominence R_D/150 (1 mm for a 15 cm specimen).
    pub fn for_radii(r_specimen: Real, r_pedestal: Real) -> Self {
        let pi = std::f64::consts::PI;
        Self {
            centre: [0.0, 0.0],
            specimen_area: pi * r_specimen * r_specimen,
            pedestal_area: pi * r_pedestal * r_pedestal,
            cell: r_specimen / 1000.0,
            bins: 360,
            smoothing: 3f64.to_radians(),
            prominence: r_specimen / 150.0,
        }
    }
}

/// The drape measures of one cloth state.
#[derive(Debug, Clone, PartialEq)]
pub struct Drape {
    /// DC (dimensionless).
    pub coefficient: Real,
    /// Bound on |DC − DC_exact| from the rasterisation: `area_error / (A_D − A_d)`.
    pub coefficient_error: Real,
    /// A_s, the rasterised shadow area (m²).
    pub shadow_area: Real,
    /// Area of the shadow's boundary cells (m²): the resolution error bound of A_s.
    pub area_error: Real,
    /// Number of folds (nodes).
    pub folds: usize,
    /// The smoothed boundary radius r(θ) (m) per bin, bin k centred at θ = (k + ½) 2π/bins.
    pub radius: Vec<Real>,
}

/// Bad input to [`drape`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DrapeError {
    /// A parameter outside its range.
    #[error("drape: {what} = {value} is out of range ({range})")]
    Parameter {
        /// Which.
        what: &'static str,
        /// The value.
        value: Real,
        /// The allowed range.
        range: &'static str,
    },
    /// A cloth position is not finite.
    #[error("drape: vertex {0} is not finite")]
    NonFinite(usize),
    /// A face names a vertex that does not exist.
    #[error("drape: face {0} names a vertex out of range")]
    BadFace(usize),
    /// The raster would be too large (more than 10⁸ cells).
    #[error("drape: the shadow spans {0} cells of the raster; use a larger cell")]
    TooLarge(usize),
}

/// The drape coefficient and folds of the cloth `positions` (m) with triangles `faces`.
pub fn drape(
    positions: &[Point3],
    faces: &[[u32; 3]],
    opts: &DrapeOptions,
) -> Result<Drape, DrapeError> {
    let check = |what, value: Real, ok: bool, range| {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(DrapeError::Parameter { what, value, range })
        }
    };
    check("cell", opts.cell, opts.cell > 0.0, "> 0")?;
    check(
        "pedestal_area",
        opts.pedestal_area,
        opts.pedestal_area > 0.0 && opts.pedestal_area < opts.specimen_area,
        "0 < A_d < A_D",
    )?;
    check(
        "specimen_area",
        opts.specimen_area,
        opts.specimen_area > 0.0,
        "> 0",
    )?;
    check("smoothing", opts.smoothing, opts.smoothing >= 0.0, "≥ 0")?;
    check("prominence", opts.prominence, opts.prominence >= 0.0, "≥ 0")?;
    check("bins", opts.bins as Real, opts.bins >= 8, "≥ 8")?;
    check("centre.x", opts.centre[0], true, "finite")?;
    check("centre.y", opts.centre[1], true, "finite")?;
    if let Some(i) = positions
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
    {
        return Err(DrapeError::NonFinite(i));
    }
    if let Some(f) = faces
        .iter()
        .position(|f| f.iter().any(|&v| v as usize >= positions.len()))
    {
        return Err(DrapeError::BadFace(f));
    }
    let h = opts.cell;
    let (mut lo, mut hi) = ([Real::MAX; 2], [Real::MIN; 2]);
    for p in positions {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    if positions.is_empty() {
        lo = [0.0; 2];
        hi = [0.0; 2];
    }
    // One empty cell of margin on each side.
    let x0 = [lo[0] - h, lo[1] - h];
    let nx = ((hi[0] - x0[0]) / h).ceil() as usize + 2;
    let ny = ((hi[1] - x0[1]) / h).ceil() as usize + 2;
    if nx.saturating_mul(ny) > 100_000_000 {
        return Err(DrapeError::TooLarge(nx.saturating_mul(ny)));
    }
    let mut grid = vec![false; nx * ny];
    let centre =
        |i: usize, j: usize| [x0[0] + (i as Real + 0.5) * h, x0[1] + (j as Real + 0.5) * h];
    for f in faces {
        let [a, b, c] = f.map(|v| [positions[v as usize].x, positions[v as usize].y]);
        let orient = |p: [Real; 2], q: [Real; 2], r: [Real; 2]| {
            (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        };
        let area = orient(a, b, c);
        if area == 0.0 {
            continue;
        }
        let s = area.signum();
        let cell_range = |k: usize| {
            let lo = a[k].min(b[k]).min(c[k]);
            let hi = a[k].max(b[k]).max(c[k]);
            let first = ((lo - x0[k]) / h - 0.5).ceil().max(0.0) as usize;
            let last = ((hi - x0[k]) / h - 0.5).floor() as usize;
            (first, last)
        };
        let (j0, j1) = cell_range(1);
        for j in j0..=j1.min(ny - 1) {
            // Scan line through the row's centres: the triangle's x interval there (widened by
            // a cell), then the exact centre-in-triangle test on it.
            let y = centre(0, j)[1];
            let (mut xl, mut xr) = (Real::MAX, Real::MIN);
            for (p, q) in [(a, b), (b, c), (c, a)] {
                if (p[1] - y) * (q[1] - y) <= 0.0 && p[1] != q[1] {
                    let x = p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1]);
                    xl = xl.min(x);
                    xr = xr.max(x);
                }
            }
            if xl > xr {
                continue;
            }
            let i0 = ((xl - x0[0]) / h - 1.5).floor().max(0.0) as usize;
            let i1 = (((xr - x0[0]) / h + 0.5).ceil().max(0.0) as usize).min(nx - 1);
            for i in i0..=i1 {
                let p = centre(i, j);
                if s * orient(a, b, p) >= 0.0
                    && s * orient(b, c, p) >= 0.0
                    && s * orient(c, a, p) >= 0.0
                {
                    grid[j * nx + i] = true;
                }
            }
        }
    }
    let inside = |i: usize, j: usize| grid[j * nx + i];
    let mut count = 0usize;
    let mut boundary = 0usize;
    let mut rmax = vec![0.0; opts.bins];
    let tau = std::f64::consts::TAU;
    for j in 0..ny {
        for i in 0..nx {
            let me = inside(i, j);
            let differs = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|&(di, dj)| {
                    let (a, b) = (i as i64 + di, j as i64 + dj);
                    let other = a >= 0
                        && b >= 0
                        && (a as usize) < nx
                        && (b as usize) < ny
                        && inside(a as usize, b as usize);
                    other != me
                });
            boundary += usize::from(differs);
            if me {
                count += 1;
                let p = centre(i, j);
                let (dx, dy) = (p[0] - opts.centre[0], p[1] - opts.centre[1]);
                let theta = dy.atan2(dx).rem_euclid(tau);
                let k = ((theta / tau * opts.bins as Real) as usize).min(opts.bins - 1);
                rmax[k] = Real::max(rmax[k], dx.hypot(dy));
            }
        }
    }
    let shadow_area = count as Real * h * h;
    let area_error = boundary as Real * h * h;
    let span = opts.specimen_area - opts.pedestal_area;
    let radius = smooth_periodic(&rmax, opts.smoothing * opts.bins as Real / tau);
    Ok(Drape {
        coefficient: (shadow_area - opts.pedestal_area) / span,
        coefficient_error: area_error / span,
        shadow_area,
        area_error,
        folds: count_peaks(&radius, opts.prominence),
        radius,
    })
}

/// Periodic Gaussian smoothing of `r` with standard deviation `sigma` (in samples; 0 = none),
/// the kernel cut at 4σ and normalised.
fn smooth_periodic(r: &[Real], sigma: Real) -> Vec<Real> {
    if !(sigma > 0.0) {
        return r.to_vec();
    }
    let n = r.len() as i64;
    let reach = (4.0 * sigma).ceil() as i64;
    let w: Vec<Real> = (-reach..=reach)
        .map(|k| (-0.5 * (k as Real / sigma).powi(2)).exp())
        .collect();
    let total: Real = w.iter().sum();
    (0..n)
        .map(|i| {
            (-reach..=reach)
                .map(|k| w[(k + reach) as usize] * r[(i + k).rem_euclid(n) as usize])
                .sum::<Real>()
                / total
        })
        .collect()
}

/// The number of local maxima of the periodic sequence `s` with topographic prominence ≥
/// `prominence` (a plateau counts once).
pub fn count_peaks(s: &[Real], prominence: Real) -> usize {
    let n = s.len();
    if n < 3 {
        return 0;
    }
    let at = |i: i64| s[i.rem_euclid(n as i64) as usize];
    let global_min = s.iter().copied().fold(Real::MAX, Real::min);
    let mut peaks = 0;
    for i in 0..n as i64 {
        // Left end of a plateau that is a maximum: rises into it, does not rise after it.
        if !(at(i) > at(i - 1)) {
            continue;
        }
        let mut j = i + 1;
        while j < i + n as i64 && at(j) == at(i) {
            j += 1;
        }
        if at(j) > at(i) {
            continue;
        }
        // Walk each way to the first higher sample, keeping the lowest on the way; an equal
        // sample counts as higher to the left only (so of two equal twin peaks one is measured
        // from the dip between them).
        let walk = |dir: i64| {
            let mut low = at(i);
            let mut k = i + dir;
            for _ in 0..n {
                if at(k) > at(i) || (dir < 0 && at(k) == at(i)) {
                    return Some(low);
                }
                low = low.min(at(k));
                k += dir;
            }
            None
        };
        let base = match (walk(-1), walk(1)) {
            (Some(a), Some(b)) => a.max(b),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => global_min,
        };
        if at(i) - base >= prominence {
            peaks += 1;
        }
    }
    peaks
}
