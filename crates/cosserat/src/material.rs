//! The material constants of the paper's isotropic Cosserat surface (paper eq 19 and eq 27) and
//! their engineering equivalents (spec §2).
//!
//! The three elastic tensors all have the isotropic form of paper eq 19,
//! `Φ = ζ C`, `Ψ = ξ C`, `Θ = φ C` with `C^αβγδ = A^αβ A^γδ + A^αγ A^βδ + A^αδ A^βγ`
//! (see [`crate::constitutive`]). The stored energy per unit **reference** area is convention (E)
//! of the spec (decision D3):
//!
//! ```text
//! W = ½ ζ C(ε,ε) + ½ ξ C(κ,κ) + φ C(ε,κ),   N′ = ∂W/∂ε = ζ C[ε] + φ C[κ],   M = ∂W/∂κ = ξ C[κ] + φ C[ε]
//! ```
//!
//! This is paper eq 27 as printed; paper eq 18 lacks the ½ factors, and reading it literally
//! would double every modulus below (D = 6ξ instead of 3ξ).
//!
//! # Engineering constants (spec §2.1–2.2, decision D4)
//!
//! | quantity | formula | units |
//! |---|---|---|
//! | 2-D Lamé constants λ, μ_s | λ = μ_s = ζ | N/m |
//! | tensile stiffness (2-D Young's modulus) Eh | 8ζ/3 | N/m |
//! | Poisson ratio ν (stretching and bending) | 1/3, fixed by eq 19 | – |
//! | in-plane shear modulus Gh | ζ | N/m |
//! | area modulus K_A | 2ζ | N/m |
//! | bending stiffness (flexural rigidity) D | 3ξ | N·m |
//! | effective thickness h_eff | √(12 ξ / ζ) = √(12(1−ν²) D / Eh) | m |
//!
//! Units of the moduli (SI): ζ in N/m, ξ in N·m, φ in N; the density μ in kg/m² (mass per
//! reference area) and the damping ϱ in kg/(m²·s) (force per reference area per unit speed).
//!
//! # Validity
//!
//! W is positive definite iff `ζ > 0`, `ξ > 0` and `φ² < ζ ξ` (spec §1.5). This crate requires
//! `ζ > 0` and `ξ ≥ 0`: ξ = 0 is accepted as a pure membrane (W is then only semi-definite in
//! κ, and φ must be 0). The coupling must satisfy `|φ| < √(ζ ξ)`, or be exactly 0. The density
//! must be `> 0` and the damping `≥ 0`. All values must be finite.

use crate::math::Real;

/// Constants of an isotropic elastic Cosserat surface (paper eq 19, 27; spec §2).
///
/// Build with [`CosseratMaterial::try_new`] (validated), then [`CosseratMaterial::with_density`]
/// and [`CosseratMaterial::with_damping`]; or from engineering constants with
/// [`CosseratMaterial::from_engineering`]. The fields are public: a value built as a struct
/// literal should be checked with [`CosseratMaterial::validate`].
///
/// ```
/// use cosserat::material::CosseratMaterial;
/// let m = CosseratMaterial::try_new(1e-1, 1e-4, 1e-6)?.with_density(0.15)?.with_damping(0.02)?;
/// assert!((m.bending_stiffness() - 3e-4).abs() < 1e-18);
/// # Ok::<(), cosserat::error::MaterialError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CosseratMaterial {
    /// ζ: stretch modulus, scale of Φ = ζ C (paper eq 19). Units N/m. Must be `> 0`.
    /// Equal to both 2-D Lamé constants; the tensile stiffness is Eh = 8ζ/3. Raising it makes
    /// the sheet less stretchy and shortens the stable explicit time step (∝ 1/√ζ).
    pub stretch: Real,
    /// ξ: bending modulus, scale of Ψ = ξ C (paper eq 19). Units N·m. Must be `≥ 0`
    /// (0 = pure membrane). The bending stiffness is D = 3ξ.
    pub bend: Real,
    /// φ: stretch–bend coupling, scale of Θ = φ C (paper eq 19, the "wrinkling factor").
    /// Units N. Requires `|φ| < √(ζ ξ)` or `φ = 0`. Its sign depends on the normal orientation
    /// and on the sign of κ (spec D2); use 0 for classical plate comparisons.
    pub coupling: Real,
    /// μ: mass per unit reference area. Units kg/m². Must be `> 0`. Default 1 (the paper gives no
    /// value; spec E17).
    pub density: Real,
    /// ϱ: viscous damping per unit reference area (paper eq 1, the term ϱ ∂r/∂t). Units
    /// kg/(m²·s). Must be `≥ 0`. Default 0 (undamped).
    pub damping: Real,
}

/// Poisson's ratio fixed by the isotropic tensor of paper eq 19 (λ = μ_s ⇒ ν = λ/(λ+2μ_s) = 1/3).
pub const POISSON: Real = 1.0 / 3.0;

/// Tolerance on ν in [`CosseratMaterial::from_engineering_with_poisson`]: |ν − 1/3| must not
/// exceed it.
pub const POISSON_TOLERANCE: Real = 1e-12;

fn check_finite(parameter: Parameter, value: Real) -> Result<(), MaterialError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(MaterialError::NonFinite { parameter, value })
    }
}

fn check_positive(parameter: Parameter, value: Real) -> Result<(), MaterialError> {
    check_finite(parameter, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(MaterialError::NotPositive { parameter, value })
    }
}

fn check_non_negative(parameter: Parameter, value: Real) -> Result<(), MaterialError> {
    check_finite(parameter, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(MaterialError::Negative { parameter, value })
    }
}

impl CosseratMaterial {
    /// A validated material with moduli ζ (`stretch`, N/m), ξ (`bend`, N·m) and φ (`coupling`,
    /// N), density μ = 1 and damping ϱ = 0.
    ///
    /// # Errors
    /// [`MaterialError::NonFinite`] for a NaN or infinite value; [`MaterialError::NotPositive`]
    /// for ζ ≤ 0; [`MaterialError::Negative`] for ξ < 0; [`MaterialError::IndefiniteCoupling`]
    /// for `|φ| ≥ √(ζ ξ)` with φ ≠ 0. Checked in that order, ζ first.
    pub fn try_new(stretch: Real, bend: Real, coupling: Real) -> Result<Self, MaterialError> {
        let m = Self {
            stretch,
            bend,
            coupling,
            density: 1.0,
            damping: 0.0,
        };
        m.validate()?;
        Ok(m)
    }

    /// The same material with density μ (kg/m², mass per reference area).
    ///
    /// # Errors
    /// [`MaterialError::NonFinite`] or [`MaterialError::NotPositive`] (parameter [`Parameter::Density`]).
    pub fn with_density(self, density: Real) -> Result<Self, MaterialError> {
        check_positive(Parameter::Density, density)?;
        Ok(Self { density, ..self })
    }

    /// The same material with damping ϱ (kg/(m²·s), per reference area; 0 = undamped).
    ///
    /// # Errors
    /// [`MaterialError::NonFinite`] or [`MaterialError::Negative`] (parameter [`Parameter::Damping`]).
    pub fn with_damping(self, damping: Real) -> Result<Self, MaterialError> {
        check_non_negative(Parameter::Damping, damping)?;
        Ok(Self { damping, ..self })
    }

    /// Checks every constant against the rules in the [module docs](self): all finite, ζ > 0,
    /// ξ ≥ 0, |φ| < √(ζ ξ) or φ = 0, μ > 0, ϱ ≥ 0 (checked in this order).
    ///
    /// # Errors
    /// The first violated rule, as the matching [`MaterialError`] variant.
    pub fn validate(&self) -> Result<(), MaterialError> {
        check_positive(Parameter::Stretch, self.stretch)?;
        check_non_negative(Parameter::Bend, self.bend)?;
        check_finite(Parameter::Coupling, self.coupling)?;
        let bound = self.critical_coupling();
        if self.coupling != 0.0 && self.coupling.abs() >= bound {
            return Err(MaterialError::IndefiniteCoupling {
                coupling: self.coupling,
                stretch: self.stretch,
                bend: self.bend,
                bound,
            });
        }
        check_positive(Parameter::Density, self.density)?;
        check_non_negative(Parameter::Damping, self.damping)?;
        Ok(())
    }

    /// A material with φ = 0 from the tensile stiffness `eh` = Eh (N/m, > 0) and the bending
    /// stiffness `d` = D (N·m, ≥ 0), with ν = 1/3 (fixed by the model): ζ = 3Eh/8, ξ = D/3.
    /// Density 1, damping 0.
    ///
    /// # Errors
    /// [`MaterialError::NonFinite`], [`MaterialError::NotPositive`] ([`Parameter::TensileStiffness`])
    /// or [`MaterialError::Negative`] ([`Parameter::BendingStiffness`]).
    pub fn from_engineering(eh: Real, d: Real) -> Result<Self, MaterialError> {
        check_positive(Parameter::TensileStiffness, eh)?;
        check_non_negative(Parameter::BendingStiffness, d)?;
        Self::try_new(3.0 * eh / 8.0, d / 3.0, 0.0)
    }

    /// As [`CosseratMaterial::from_engineering`], with the Poisson ratio ν given explicitly so
    /// that a configuration asking for another ν fails loudly instead of being ignored.
    ///
    /// # Errors
    /// [`MaterialError::UnsupportedPoisson`] unless |ν − 1/3| ≤ [`POISSON_TOLERANCE`] (a NaN ν
    /// gives [`MaterialError::NonFinite`]); otherwise as
    /// [`CosseratMaterial::from_engineering`].
    pub fn from_engineering_with_poisson(
        eh: Real,
        poisson: Real,
        d: Real,
    ) -> Result<Self, MaterialError> {
        check_finite(Parameter::Poisson, poisson)?;
        if (poisson - POISSON).abs() > POISSON_TOLERANCE {
            return Err(MaterialError::UnsupportedPoisson { poisson });
        }
        Self::from_engineering(eh, d)
    }

    /// The paper's first parameter set (§6), (ζ, ξ, φ) = (1e-1, 1e-4, 1e-6); density 1,
    /// damping 0 (the paper gives neither, spec E17). h_eff = √(12·1e-3) ≈ 0.110.
    #[must_use]
    pub fn paper_set_a() -> Self {
        Self {
            stretch: 1e-1,
            bend: 1e-4,
            coupling: 1e-6,
            density: 1.0,
            damping: 0.0,
        }
    }

    /// The paper's second parameter set (§6), (ζ, ξ, φ) = (1e-2, 1e-5, 1e-7): set A scaled by
    /// 1/10, same h_eff ≈ 0.110. Density 1, damping 0.
    #[must_use]
    pub fn paper_set_b() -> Self {
        Self {
            stretch: 1e-2,
            bend: 1e-5,
            coupling: 1e-7,
            density: 1.0,
            damping: 0.0,
        }
    }

    /// √(ζ ξ) (N): the coupling bound; |φ| must stay below it for W to be positive definite.
    #[must_use]
    pub fn critical_coupling(&self) -> Real {
        (self.stretch * self.bend).sqrt()
    }

    /// The 2-D Lamé constants (λ, μ_s) = (ζ, ζ) in N/m of the equivalent St-Venant–Kirchhoff
    /// membrane `N′ = λ tr(A⁻¹ε) A⁻¹ + 2 μ_s A⁻¹ ε A⁻¹` (spec §2.1). These are 2-D (per unit
    /// length) constants, not the 3-D ones.
    #[must_use]
    pub fn lame_2d(&self) -> (Real, Real) {
        (self.stretch, self.stretch)
    }

    /// Eh = 4μ_s(λ+μ_s)/(λ+2μ_s) = 8ζ/3 (N/m): the 2-D Young's modulus (tensile stiffness)
    /// under uniaxial stress (spec §2.1).
    #[must_use]
    pub fn youngs_modulus_2d(&self) -> Real {
        8.0 * self.stretch / 3.0
    }

    /// ν = λ/(λ+2μ_s) = 1/3, for stretching and for bending alike (fixed by paper eq 19).
    #[must_use]
    pub fn poisson(&self) -> Real {
        POISSON
    }

    /// Gh = μ_s = ζ (N/m): the in-plane shear modulus.
    #[must_use]
    pub fn shear_modulus_2d(&self) -> Real {
        self.stretch
    }

    /// K_A = λ + μ_s = 2ζ (N/m): the area (bulk) modulus, N′ = K_A tr(ε) under equibiaxial
    /// strain of a flat sheet.
    #[must_use]
    pub fn area_modulus(&self) -> Real {
        2.0 * self.stretch
    }

    /// D = 3ξ (N·m): the bending stiffness (flexural rigidity) of the equivalent Kirchhoff plate,
    /// `M^00 = D(κ_00 + ν κ_11)` for A = I (spec §2.2).
    #[must_use]
    pub fn bending_stiffness(&self) -> Real {
        3.0 * self.bend
    }

    /// h_eff = √(12 ξ / ζ) = √(12(1−ν²) D / Eh) (m): the thickness of a homogeneous plate with
    /// the same Eh and D (spec §2.2). 0 for a pure membrane (ξ = 0).
    #[must_use]
    pub fn effective_thickness(&self) -> Real {
        (12.0 * self.bend / self.stretch).sqrt()
    }

    /// D(1 − φ²/(ζ ξ)) (N·m): the bending stiffness seen when membrane strains relax freely
    /// under the coupling (spec §2.3). Equals D for φ = 0; 0 for a pure membrane.
    #[must_use]
    pub fn relaxed_bending_stiffness(&self) -> Real {
        if self.bend == 0.0 {
            return 0.0;
        }
        self.bending_stiffness()
            * (1.0 - self.coupling * self.coupling / (self.stretch * self.bend))
    }
}

/// A material constant, as named in a [`MaterialError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Parameter {
    /// The stretch modulus ζ ([`CosseratMaterial::stretch`]).
    Stretch,
    /// The bending modulus ξ ([`CosseratMaterial::bend`]).
    Bend,
    /// The coupling φ ([`CosseratMaterial::coupling`]).
    Coupling,
    /// The density μ ([`CosseratMaterial::density`]).
    Density,
    /// The damping ϱ ([`CosseratMaterial::damping`]).
    Damping,
    /// The tensile stiffness Eh of [`CosseratMaterial::from_engineering`].
    TensileStiffness,
    /// The bending stiffness D of [`CosseratMaterial::from_engineering`].
    BendingStiffness,
    /// The Poisson ratio ν of [`CosseratMaterial::from_engineering_with_poisson`].
    Poisson,
}

impl std::fmt::Display for Parameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Stretch => "stretch ζ",
            Self::Bend => "bend ξ",
            Self::Coupling => "coupling φ",
            Self::Density => "density μ",
            Self::Damping => "damping ϱ",
            Self::TensileStiffness => "tensile stiffness Eh",
            Self::BendingStiffness => "bending stiffness D",
            Self::Poisson => "Poisson ratio ν",
        })
    }
}

/// A material rejected by [`crate::material::CosseratMaterial::try_new`], its `with_*` builders,
/// [`crate::material::CosseratMaterial::validate`] or the engineering-constant constructors.
///
/// `parameter` names the offending constant ([`Parameter`]; its `Display` gives the name with
/// the symbol, e.g. `stretch ζ`, `density μ`, `tensile stiffness Eh`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    /// A constant is NaN or infinite.
    ///
    /// # How to fix
    /// Give a finite value; note that text such as `"inf"`, `"nan"` or `"1e400"` parses to a
    /// non-finite `f64` without error.
    #[error("material {parameter} = {value} is not finite; give a finite value")]
    NonFinite {
        /// The constant.
        parameter: Parameter,
        /// The value given.
        value: Real,
    },
    /// A constant that must be strictly positive is zero or negative: the stretch modulus ζ
    /// (no membrane stiffness leaves the effective thickness and the stable time step undefined),
    /// the density μ (the acceleration is force / μ), or the tensile stiffness Eh.
    ///
    /// # How to fix
    /// Give a value `> 0`; typical cloth has ζ ~ 10–1000 N/m and μ ~ 0.05–0.5 kg/m².
    #[error("material {parameter} = {value:e} must be > 0; give a positive value")]
    NotPositive {
        /// The constant.
        parameter: Parameter,
        /// The value given.
        value: Real,
    },
    /// A constant that must be non-negative is negative: the bending modulus ξ, the damping ϱ,
    /// or the bending stiffness D.
    ///
    /// # How to fix
    /// Give a value `>= 0` (0 switches the term off).
    #[error("material {parameter} = {value:e} must be >= 0; give a non-negative value (0 switches it off)")]
    Negative {
        /// The constant.
        parameter: Parameter,
        /// The value given.
        value: Real,
    },
    /// The coupling φ is too large: with `φ² ≥ ζ ξ` the stored energy
    /// W = ½ζ C(ε,ε) + ½ξ C(κ,κ) + φ C(ε,κ) is not positive definite (a strain pair with
    /// `κ = −(φ/ξ) ε` has W ≤ 0), so the sheet can gain energy by deforming.
    ///
    /// # How to fix
    /// Keep `|φ| < √(ζ ξ)` (`bound`), e.g. reduce |φ| or raise ζ or ξ. With ξ = 0 only φ = 0 is
    /// allowed. Use φ = 0 for every classical plate comparison.
    #[error("material coupling φ = {coupling:e} makes the energy indefinite: need |φ| < √(ζ ξ) = {bound:e} (ζ = {stretch:e}, ξ = {bend:e}), or φ = 0; reduce |φ| or raise ζ or ξ")]
    IndefiniteCoupling {
        /// The coupling φ given.
        coupling: Real,
        /// The stretch modulus ζ.
        stretch: Real,
        /// The bending modulus ξ.
        bend: Real,
        /// The bound √(ζ ξ) that |φ| must stay below.
        bound: Real,
    },
    /// A Poisson ratio other than 1/3 was asked for. The paper's isotropic tensor (eq 19) has
    /// equal Lamé-like constants, which fixes ν = 1/3 for both stretching and bending.
    ///
    /// # How to fix
    /// Use ν = 1/3 (or [`crate::material::CosseratMaterial::from_engineering`], which assumes
    /// it); a free ν needs the two-constant tensors of spec §2.4, not implemented here.
    #[error("Poisson ratio ν = {poisson} is not supported: this model fixes ν = 1/3 (paper eq 19, λ = μ); use ν = 1/3")]
    UnsupportedPoisson {
        /// The Poisson ratio given.
        poisson: Real,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Real, b: Real, rel: Real) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    #[test]
    fn paper_sets_are_valid_and_match_spec_constants() {
        for (m, z, x, p) in [
            (CosseratMaterial::paper_set_a(), 1e-1, 1e-4, 1e-6),
            (CosseratMaterial::paper_set_b(), 1e-2, 1e-5, 1e-7),
        ] {
            m.validate().unwrap();
            assert_eq!((m.stretch, m.bend, m.coupling), (z, x, p));
            assert_eq!((m.density, m.damping), (1.0, 0.0));
            // h_eff = sqrt(12e-3) = 0.10954... for both sets (spec §2.2).
            assert!(close(
                m.effective_thickness(),
                0.109_544_511_501_033_2,
                1e-14
            ));
        }
    }

    #[test]
    fn engineering_constants_of_set_a() {
        let m = CosseratMaterial::paper_set_a();
        assert!(close(m.youngs_modulus_2d(), 0.8 / 3.0, 1e-15));
        assert_eq!(m.poisson(), 1.0 / 3.0);
        assert_eq!(m.shear_modulus_2d(), 0.1);
        assert_eq!(m.area_modulus(), 0.2);
        assert_eq!(m.lame_2d(), (0.1, 0.1));
        assert!(close(m.bending_stiffness(), 3e-4, 1e-15));
        assert!(close(
            m.critical_coupling(),
            3.162_277_660_168_379_4e-3,
            1e-14
        ));
        // Eh and nu from the Lamé constants by the general 2-D formulas of spec §2.4.
        let (lam, mu) = m.lame_2d();
        assert!(close(
            m.youngs_modulus_2d(),
            4.0 * mu * (lam + mu) / (lam + 2.0 * mu),
            1e-15
        ));
        assert!(close(m.poisson(), lam / (lam + 2.0 * mu), 1e-15));
        // h_eff = sqrt(12 (1 - nu^2) D / Eh).
        let nu = m.poisson();
        let h = (12.0 * (1.0 - nu * nu) * m.bending_stiffness() / m.youngs_modulus_2d()).sqrt();
        assert!(close(m.effective_thickness(), h, 1e-14));
        // Relaxed stiffness D(1 - phi^2/(zeta xi)) = 3e-4 (1 - 1e-12/1e-5).
        assert!(close(
            m.relaxed_bending_stiffness(),
            3e-4 * (1.0 - 1e-7),
            1e-14
        ));
    }

    #[test]
    fn from_engineering_round_trips() {
        let m = CosseratMaterial::from_engineering(400.0, 2e-5).unwrap();
        assert_eq!(m.stretch, 150.0);
        assert!(close(m.bend, 2e-5 / 3.0, 1e-15));
        assert_eq!(m.coupling, 0.0);
        assert!(close(m.youngs_modulus_2d(), 400.0, 1e-15));
        assert!(close(m.bending_stiffness(), 2e-5, 1e-15));
        let p = CosseratMaterial::from_engineering_with_poisson(400.0, 1.0 / 3.0, 2e-5).unwrap();
        assert_eq!(p, m);
        // A pure membrane (D = 0) is allowed and has zero effective thickness.
        let memb = CosseratMaterial::from_engineering(8.0, 0.0).unwrap();
        assert_eq!((memb.stretch, memb.bend), (3.0, 0.0));
        assert_eq!(memb.effective_thickness(), 0.0);
        assert_eq!(memb.relaxed_bending_stiffness(), 0.0);
    }

    #[test]
    fn builders_set_density_and_damping() {
        let m = CosseratMaterial::try_new(1.0, 0.1, 0.0)
            .unwrap()
            .with_density(0.15)
            .unwrap()
            .with_damping(0.02)
            .unwrap();
        assert_eq!((m.density, m.damping), (0.15, 0.02));
        assert_eq!((m.stretch, m.bend, m.coupling), (1.0, 0.1, 0.0));
        assert_eq!(m.with_damping(0.0).unwrap().damping, 0.0);
    }

    #[test]
    fn rejects_non_finite_values_naming_the_parameter() {
        let cases: [(Result<CosseratMaterial, MaterialError>, &str); 7] = [
            (CosseratMaterial::try_new(Real::NAN, 1.0, 0.0), "stretch ζ"),
            (
                CosseratMaterial::try_new(1.0, Real::INFINITY, 0.0),
                "bend ξ",
            ),
            (
                CosseratMaterial::try_new(1.0, 1.0, Real::NEG_INFINITY),
                "coupling φ",
            ),
            (
                CosseratMaterial::paper_set_a().with_density(Real::NAN),
                "density μ",
            ),
            (
                CosseratMaterial::paper_set_a().with_damping(Real::INFINITY),
                "damping ϱ",
            ),
            (
                CosseratMaterial::from_engineering(Real::NAN, 1.0),
                "tensile stiffness Eh",
            ),
            (
                CosseratMaterial::from_engineering_with_poisson(1.0, Real::NAN, 1.0),
                "Poisson ratio ν",
            ),
        ];
        for (r, name) in cases {
            let e = r.unwrap_err();
            assert!(
                matches!(e, MaterialError::NonFinite { parameter, .. } if parameter.to_string() == name),
                "{e:?}"
            );
            let msg = e.to_string();
            assert!(msg.contains(name) && msg.contains("not finite"), "{msg}");
        }
    }

    #[test]
    fn rejects_non_positive_stretch_and_density() {
        for z in [0.0, -1.0] {
            let e = CosseratMaterial::try_new(z, 1.0, 0.0).unwrap_err();
            assert_eq!(
                e,
                MaterialError::NotPositive {
                    parameter: Parameter::Stretch,
                    value: z
                }
            );
            assert!(e.to_string().contains("stretch ζ") && e.to_string().contains("> 0"));
        }
        let e = CosseratMaterial::paper_set_a()
            .with_density(0.0)
            .unwrap_err();
        assert!(
            matches!(e, MaterialError::NotPositive { parameter: Parameter::Density, value } if value == 0.0)
        );
        assert!(e.to_string().contains("density μ = 0e0 must be > 0"), "{e}");
        let e = CosseratMaterial::from_engineering(-2.0, 1.0).unwrap_err();
        assert!(matches!(
            e,
            MaterialError::NotPositive {
                parameter: Parameter::TensileStiffness,
                ..
            }
        ));
        // A struct literal is caught by validate().
        let lit = CosseratMaterial {
            density: -1.0,
            ..CosseratMaterial::paper_set_b()
        };
        assert!(matches!(
            lit.validate(),
            Err(MaterialError::NotPositive {
                parameter: Parameter::Density,
                ..
            })
        ));
    }

    #[test]
    fn rejects_negative_bend_and_damping() {
        let e = CosseratMaterial::try_new(1.0, -1e-3, 0.0).unwrap_err();
        assert_eq!(
            e,
            MaterialError::Negative {
                parameter: Parameter::Bend,
                value: -1e-3
            }
        );
        assert!(e.to_string().contains("bend ξ = -1e-3 must be >= 0"), "{e}");
        let e = CosseratMaterial::paper_set_a()
            .with_damping(-0.5)
            .unwrap_err();
        assert!(matches!(
            e,
            MaterialError::Negative {
                parameter: Parameter::Damping,
                ..
            }
        ));
        assert!(e.to_string().contains("damping ϱ") && e.to_string().contains(">= 0"));
        let e = CosseratMaterial::from_engineering(1.0, -1.0).unwrap_err();
        assert!(matches!(
            e,
            MaterialError::Negative {
                parameter: Parameter::BendingStiffness,
                ..
            }
        ));
    }

    #[test]
    fn coupling_bound_is_strict_and_reported() {
        // zeta xi = 4 => bound 2.
        assert!(CosseratMaterial::try_new(4.0, 1.0, 1.999_999).is_ok());
        assert!(CosseratMaterial::try_new(4.0, 1.0, -1.999_999).is_ok());
        for phi in [2.0, -2.0, 3.0] {
            let e = CosseratMaterial::try_new(4.0, 1.0, phi).unwrap_err();
            assert_eq!(
                e,
                MaterialError::IndefiniteCoupling {
                    coupling: phi,
                    stretch: 4.0,
                    bend: 1.0,
                    bound: 2.0
                }
            );
            let msg = e.to_string();
            assert!(
                msg.contains("coupling φ") && msg.contains("√(ζ ξ) = 2e0"),
                "{msg}"
            );
        }
        // Pure membrane: only phi = 0 is allowed.
        assert!(CosseratMaterial::try_new(1.0, 0.0, 0.0).is_ok());
        let e = CosseratMaterial::try_new(1.0, 0.0, 1e-9).unwrap_err();
        assert!(matches!(e, MaterialError::IndefiniteCoupling { bound, .. } if bound == 0.0));
    }

    #[test]
    fn rejects_other_poisson_ratios() {
        for nu in [0.3, 0.0, 0.5, 1.0 / 3.0 + 1e-9] {
            let e = CosseratMaterial::from_engineering_with_poisson(1.0, nu, 1.0).unwrap_err();
            assert_eq!(e, MaterialError::UnsupportedPoisson { poisson: nu });
            let msg = e.to_string();
            assert!(
                msg.contains("Poisson ratio ν") && msg.contains("ν = 1/3"),
                "{msg}"
            );
        }
    }
}
