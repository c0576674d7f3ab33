//! Contact: the cloth against rigid colliders and against itself.
//!
//! Data (this file): [`ContactOptions`] (in [`crate::sim::SimOptions::contact`]), the colliders
//! ([`collider`]: shapes, poses, motion, signed distance), friction coefficients and the
//! self-contact thickness. The solver side — distances between mesh primitives, the barrier, the
//! broad phase, continuous collision detection — lives in the sibling files and is used by the
//! integrators in [`crate::sim`]. [`audit`] holds the checks that are independent of the contact
//! code (exact triangle–triangle intersection, clearance to colliders) used to verify it.
//!
//! Units: lengths in m, times in s, velocities in m/s; friction coefficients are dimensionless.

pub mod audit;
pub mod barrier;
pub mod broad;
pub mod ccd;
pub mod collider;
pub mod distance;
pub mod intersect;
pub mod solve;
pub mod trimesh;

pub use collider::{Collider, ColliderError, Keyframe, MeshCache, Motion, Proximity, Shape};
pub use solve::{ContactModel, ContactStats, Violation};

use crate::math::Real;

/// Coulomb friction coefficients (dimensionless, ≥ 0): μ_s while sticking, μ_k while sliding
/// (μ_k ≤ μ_s expected, not required).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Static coefficient μ_s.
    pub static_coefficient: Real,
    /// Kinetic coefficient μ_k.
    pub kinetic_coefficient: Real,
}

impl Friction {
    /// No friction (μ_s = μ_k = 0).
    pub const NONE: Friction = Friction {
        static_coefficient: 0.0,
        kinetic_coefficient: 0.0,
    };
}

impl Default for Friction {
    fn default() -> Self {
        Self::NONE
    }
}

/// Self-contact of the cloth: a thickness and friction between cloth primitives.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfContact {
    /// Minimum separation between non-adjacent cloth primitives (m, > 0): point–triangle and
    /// edge–edge distances stay above it.
    pub thickness: Real,
    /// Friction between the cloth's own layers.
    pub friction: Friction,
}

/// Everything about contact in a simulation (default: none).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactOptions {
    /// Rigid bodies the cloth meets (ground planes, spheres, boxes, …, meshes).
    pub colliders: Vec<Collider>,
    /// Contact of the cloth with itself (off when `None`).
    pub self_contact: Option<SelfContact>,
}

impl ContactOptions {
    /// True when there is nothing to collide with.
    pub fn is_empty(&self) -> bool {
        self.colliders.is_empty() && self.self_contact.is_none()
    }

    /// Checks every collider ([`Collider::validate`], with its index) and the self-contact
    /// thickness (finite, > 0) and friction (finite, ≥ 0).
    pub fn validate(&self) -> Result<(), ColliderError> {
        for (index, c) in self.colliders.iter().enumerate() {
            c.validate(index)?;
        }
        if let Some(s) = &self.self_contact {
            if !(s.thickness > 0.0 && s.thickness.is_finite()) {
                return Err(ColliderError::BadSelfThickness { value: s.thickness });
            }
            collider::check_friction("self-contact", &s.friction)?;
        }
        Ok(())
    }
}
