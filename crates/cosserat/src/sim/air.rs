//! Aerodynamic loads: a wind field w(x, t) and the quadratic pressure and skin-friction forces
//! it exerts on a sheet moving through it ([`super::Load::Air`]).
//!
//! **The force** on the dual cell of vertex i (rest area A_i, unit normal n_i, velocity v_i), with
//! u = w(x_i, t) − v_i the relative air velocity, u_n = (u·n) n its normal and u_t = u − u_n
//! its tangential part:
//! ```text
//! f_i = ½ ρ A_i ( C_N |u| (u·n) n + C_f |u_t| u_t )          (N)
//! ```
//! - The first term is the normal (pressure) force of a flat plate: for a plate at the angle α
//!   to the flow its magnitude is ½ ρ A C_N |u|² sin α, normal to the plate; it carries the
//!   plate's drag and its lift (the components along and across u). C_N is the normal-force
//!   coefficient of a plate broadside to the flow: 1.17 for a square plate, 1.98 for a long
//!   strip (Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3). Linear in sin α, it underestimates the
//!   slope of thin-airfoil theory (2π) at small α, as a low-aspect-ratio plate does.
//! - The second is the skin friction of both faces together: the turbulent flat-plate value is
//!   0.074 Re^(−1/5) per face (Schlichting), ≈ 0.005 per face at Re ≈ 10⁶, so C_f ≈ 0.01.
//! - Both terms are odd in u and even in n: the side the normal points to does not matter.
//!
//! **The linearization** both integrators use: f = D u with the symmetric positive
//! semi-definite drag matrix
//! ```text
//! D_i = ½ ρ A_i ( C_N |u| n nᵀ + C_f |u_t| (I − n nᵀ) )      (kg/s),
//! ```
//! taken at the step's start (u_n, n_n) and applied to the end velocity: f ≈ D (w − v_{n+1}).
//! That is a linear damping towards the wind velocity, a quadratic potential in x_{n+1}, so the
//! step stays a minimisation; the relative velocity of a cell falls monotonically, never
//! overshooting, for any step (in one dimension e_{n+1} = e_n / (1 + h D/m)). At a steady state
//! it is the exact force.
//!
//! **The wind field** ([`WindField`]): a mean velocity U plus travelling modes
//! a_k sin(k_k·x − ω_k t + φ_k). [`WindField::turbulent`] draws modes frozen into the mean flow
//! (Taylor's hypothesis, ω_k = k_k·U) with a_k ⊥ k_k, so that the field is divergence-free.

use crate::math::{Mat3, Real, Vec3};
use crate::rng::SplitMix64;

/// One travelling mode of a [`WindField`]: the velocity a sin(k·x − ω t + φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindMode {
    /// Amplitude a (m/s).
    pub amplitude: Vec3,
    /// Wave vector k (rad/m).
    pub wavevector: Vec3,
    /// Angular frequency ω (rad/s).
    pub angular_frequency: Real,
    /// Phase φ (rad).
    pub phase: Real,
}

/// A wind velocity field w(x, t) = U + Σ_k a_k sin(k_k·x − ω_k t + φ_k) (m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct WindField {
    /// The mean velocity U (m/s).
    pub mean: Vec3,
    /// The travelling modes.
    pub modes: Vec<WindMode>,
}

impl WindField {
    /// A steady, uniform wind U.
    #[must_use]
    pub fn uniform(mean: Vec3) -> Self {
        Self {
            mean,
            modes: Vec::new(),
        }
    }

    /// Adds a gust that travels with the mean wind: amplitude g (m/s), frequency f (Hz) at a
    /// fixed point, wave vector k = (2π f / |U|) Û, phased so that at x = 0 the velocity is
    /// U + g sin(2π f t). With U = 0 the gust does not travel (k = 0): the whole field pulses.
    #[must_use]
    pub fn with_gust(mut self, amplitude: Vec3, frequency: Real) -> Self {
        let omega = std::f64::consts::TAU * frequency;
        let speed = self.mean.norm();
        let wavevector = if speed > 0.0 {
            self.mean * (omega / (speed * speed))
        } else {
            Vec3::zeros()
        };
        // a sin(k·x − ωt + π) = a sin(ωt − k·x): U + g sin(2πft) at x = 0.
        self.modes.push(WindMode {
            amplitude,
            wavevector,
            angular_frequency: omega,
            phase: std::f64::consts::PI,
        });
        self
    }

    /// Adds `count` turbulent modes frozen into the mean flow (Taylor's hypothesis: the pattern
    /// is carried along by U, ω_k = k_k·U), drawn from `seed`:
    /// - wavelengths 2π/|k| log-spaced from 4ℓ down to ℓ/4 (ℓ = `scale`, m, the size of the
    ///   energetic eddies);
    /// - directions k̂ uniform on the sphere, amplitudes a_k ⊥ k_k (each mode, so the field, is
    ///   divergence-free) in a uniform direction of that plane, phases uniform;
    /// - |a_k|² ∝ |k|^(−2/3), the Kolmogorov spectrum E(k) ∝ k^(−5/3) over log-spaced bands,
    ///   scaled so that the turbulence intensity (the rms of one velocity component over |U|)
    ///   is `intensity`: Σ |a_k|²/2 = 3 (intensity |U|)².
    ///
    /// Nothing is added for `count = 0`, `intensity = 0` or U = 0.
    #[must_use]
    pub fn with_turbulence(
        mut self,
        intensity: Real,
        scale: Real,
        count: usize,
        seed: u64,
    ) -> Self {
        let speed = self.mean.norm();
        if count == 0 || !(intensity > 0.0) || !(speed > 0.0) || !(scale > 0.0) {
            return self;
        }
        let mut rng = SplitMix64(seed);
        let k_low = std::f64::consts::TAU / (4.0 * scale);
        let k_high = std::f64::consts::TAU / (0.25 * scale);
        let mut modes = Vec::with_capacity(count);
        let mut weights = 0.0;
        for j in 0..count {
            let s = if count > 1 {
                j as Real / (count - 1) as Real
            } else {
                0.0
            };
            let k = k_low * (k_high / k_low).powf(s);
            // Uniform on the sphere (Archimedes: z uniform in [−1, 1], azimuth uniform).
            let z = rng.symmetric();
            let phi = std::f64::consts::TAU * rng.unit();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let dir = Vec3::new(r * phi.cos(), r * phi.sin(), z);
            // An orthonormal pair (e1, e2) ⊥ dir, and a uniform direction in their plane.
            let helper = if dir.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            let e1 = dir.cross(&helper).normalize();
            let e2 = dir.cross(&e1);
            let psi = std::f64::consts::TAU * rng.unit();
            let weight = k.powf(-2.0 / 3.0);
            weights += weight;
            modes.push(WindMode {
                amplitude: (e1 * psi.cos() + e2 * psi.sin()) * weight.sqrt(),
                wavevector: dir * k,
                angular_frequency: 0.0,
                phase: std::f64::consts::TAU * rng.unit(),
            });
        }
        // Σ |a|²/2 = 3 (I |U|)²: |a_k|² = 6 (I|U|)² w_k / Σ w.
        let norm = (6.0 * (intensity * speed).powi(2) / weights).sqrt();
        for m in &mut modes {
            m.amplitude *= norm;
            m.angular_frequency = m.wavevector.dot(&self.mean);
        }
        self.modes.extend(modes);
        self
    }

    /// The velocity w(x, t) (m/s) at the point `x` (m) and time `t` (s).
    #[must_use]
    pub fn velocity(&self, x: &Vec3, t: Real) -> Vec3 {
        let mut w = self.mean;
        for m in &self.modes {
            w += m.amplitude * (m.wavevector.dot(x) - m.angular_frequency * t + m.phase).sin();
        }
        w
    }

    /// Whether every number is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        let fin = |v: &Vec3| v.iter().all(|c| c.is_finite());
        fin(&self.mean)
            && self.modes.iter().all(|m| {
                fin(&m.amplitude)
                    && fin(&m.wavevector)
                    && m.angular_frequency.is_finite()
                    && m.phase.is_finite()
            })
    }
}

/// Air density ρ at 20 °C and sea level (kg/m³): [`Air::new`]'s.
pub const AIR_DENSITY: Real = 1.2;
/// Normal-force coefficient C_N of a square plate broadside to the flow (Hoerner 1965):
/// [`Air::new`]'s.
pub const PLATE_NORMAL: Real = 1.17;
/// Skin-friction coefficient C_f of both faces together (turbulent, Re ≈ 10⁶): [`Air::new`]'s.
pub const SKIN_FRICTION: Real = 0.01;

/// The aerodynamic load of a wind field on the sheet (module docs): air density ρ, normal-force
/// coefficient C_N and skin-friction coefficient C_f.
#[derive(Debug, Clone, PartialEq)]
pub struct Air {
    /// The wind w(x, t).
    pub wind: WindField,
    /// Air density ρ (kg/m³): 1.2 at 20 °C and sea level.
    pub density: Real,
    /// Normal-force coefficient C_N (dimensionless): 1.17 for a square plate broadside to the
    /// flow (Hoerner 1965).
    pub normal: Real,
    /// Skin-friction coefficient C_f of both faces together (dimensionless): ≈ 0.01.
    pub friction: Real,
}

impl Air {
    /// Air at 20 °C ([`AIR_DENSITY`]) with C_N = [`PLATE_NORMAL`] and C_f = [`SKIN_FRICTION`],
    /// in the wind `wind`.
    #[must_use]
    pub fn new(wind: WindField) -> Self {
        Self {
            wind,
            density: AIR_DENSITY,
            normal: PLATE_NORMAL,
            friction: SKIN_FRICTION,
        }
    }

    /// The force f = ½ ρ A (C_N |u| (u·n) n + C_f |u_t| u_t) (N) on a cell of area `area` (m²)
    /// with unit normal `n` in the relative air velocity `u` = w − v (m/s).
    #[must_use]
    pub fn force(&self, area: Real, n: &Vec3, u: &Vec3) -> Vec3 {
        let un = u.dot(n);
        let ut = u - n * un;
        (n * (self.normal * u.norm() * un) + ut * (self.friction * ut.norm()))
            * (0.5 * self.density * area)
    }

    /// The drag matrix D = ½ ρ A (C_N |u| n nᵀ + C_f |u_t| (I − n nᵀ)) (kg/s) of the same cell:
    /// symmetric, positive semi-definite, with D u = [`Self::force`].
    #[must_use]
    pub fn drag_matrix(&self, area: Real, n: &Vec3, u: &Vec3) -> Mat3 {
        let nn = n * n.transpose();
        let ut = u - n * u.dot(n);
        let q = 0.5 * self.density * area;
        nn * (q * self.normal * u.norm())
            + (Mat3::identity() - nn) * (q * self.friction * ut.norm())
    }

    /// Whether the parameters are admissible: a finite wind, finite ρ, C_N, C_f ≥ 0.
    #[must_use]
    pub fn is_admissible(&self) -> bool {
        let ok = |c: Real| c.is_finite() && c >= 0.0;
        self.wind.is_finite() && ok(self.density) && ok(self.normal) && ok(self.friction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plate at the angle α to a uniform wind: the normal force ½ρA C_N U² sin α along n,
    /// the friction ½ρA C_f U² cos² α along the plate; D u equals the force.
    #[test]
    fn a_plate_at_an_angle_gets_the_flat_plate_forces() {
        let air = Air {
            wind: WindField::uniform(Vec3::new(10.0, 0.0, 0.0)),
            density: 1.2,
            normal: 1.17,
            friction: 0.01,
        };
        for alpha in [0.0, 0.3, 1.0, std::f64::consts::FRAC_PI_2] {
            let n = Vec3::new(alpha.sin(), alpha.cos(), 0.0);
            let u = air.wind.velocity(&Vec3::zeros(), 0.0);
            let f = air.force(2.0, &n, &u);
            let q = 0.5 * 1.2 * 2.0 * 100.0;
            let fn_expected = q * 1.17 * alpha.sin();
            let ut = u - n * u.dot(&n);
            let ft_expected = ut * (q * 0.01 * alpha.cos() / 10.0);
            let expected = n * fn_expected + ft_expected;
            assert!(
                (f - expected).norm() <= 1e-12 * q,
                "α = {alpha}: {f} vs {expected}"
            );
            assert!((f.dot(&n) - fn_expected).abs() <= 1e-12 * q);
            let d = air.drag_matrix(2.0, &n, &u);
            assert!((d * u - f).norm() <= 1e-12 * q);
            assert!((d - d.transpose()).amax() <= 1e-15 * q);
            let eig = d.symmetric_eigenvalues();
            assert!(eig.iter().all(|&e| e >= -1e-15 * q), "{eig}");
            // The force is odd in u and even in n.
            assert_eq!(air.force(2.0, &(-n), &u), f);
            assert!((air.force(2.0, &n, &(-u)) + f).norm() == 0.0);
        }
    }

    /// The turbulent field: divergence-free modes frozen into the mean flow (w(x + U τ, t + τ)
    /// = w(x, t)), with the asked intensity Σ|a|²/2 = 3 (I|U|)², and seeded (the same seed,
    /// the same field).
    #[test]
    fn turbulent_modes_are_divergence_free_frozen_and_scaled() {
        let mean = Vec3::new(8.0, 0.5, 0.0);
        let w = WindField::uniform(mean).with_turbulence(0.15, 0.3, 12, 7);
        assert_eq!(w.modes.len(), 12);
        assert_eq!(
            w,
            WindField::uniform(mean).with_turbulence(0.15, 0.3, 12, 7)
        );
        assert_ne!(
            w,
            WindField::uniform(mean).with_turbulence(0.15, 0.3, 12, 8)
        );
        let energy: Real = w
            .modes
            .iter()
            .map(|m| 0.5 * m.amplitude.norm_squared())
            .sum();
        let expected = 3.0 * (0.15 * mean.norm()).powi(2);
        assert!(
            (energy - expected).abs() <= 1e-12 * expected,
            "{energy} vs {expected}"
        );
        for m in &w.modes {
            assert!(
                m.amplitude.dot(&m.wavevector).abs()
                    <= 1e-12 * m.amplitude.norm() * m.wavevector.norm()
            );
        }
        // Frozen: the pattern moves with U.
        let x = Vec3::new(0.3, -0.2, 0.7);
        for tau in [0.01, 0.37] {
            let a = w.velocity(&x, 0.2);
            let b = w.velocity(&(x + mean * tau), 0.2 + tau);
            assert!((a - b).norm() <= 1e-12 * mean.norm(), "{a} vs {b}");
        }
        // Divergence by central differences (second order; a mode's is exactly zero).
        let h = 1e-4;
        let div: Real = (0..3)
            .map(|c| {
                let mut e = Vec3::zeros();
                e[c] = h;
                (w.velocity(&(x + e), 0.1)[c] - w.velocity(&(x - e), 0.1)[c]) / (2.0 * h)
            })
            .sum();
        let kmax = std::f64::consts::TAU / (0.25 * 0.3);
        assert!(div.abs() <= 1e-6 * 0.15 * 8.0 * kmax, "div w = {div}");
    }

    /// A travelling gust is U + g sin(2πft) at x = 0 and arrives a distance d downstream d/|U|
    /// later.
    #[test]
    fn a_gust_travels_with_the_wind() {
        let mean = Vec3::new(5.0, 0.0, 0.0);
        let g = Vec3::new(0.0, 2.0, 0.0);
        let w = WindField::uniform(mean).with_gust(g, 1.5);
        for t in [0.0, 0.1, 0.37] {
            let expected = mean + g * (std::f64::consts::TAU * 1.5 * t).sin();
            assert!((w.velocity(&Vec3::zeros(), t) - expected).norm() < 1e-12);
            let later = w.velocity(&Vec3::new(1.0, 0.4, 0.0), t + 0.2);
            assert!((later - expected).norm() < 1e-12);
        }
        // Still air: the gust pulses in place.
        let still = WindField::uniform(Vec3::zeros()).with_gust(g, 1.0);
        assert_eq!(still.modes[0].wavevector, Vec3::zeros());
        assert!((still.velocity(&Vec3::new(3.0, 1.0, 0.0), 0.25) - g).norm() < 1e-12);
    }
}
