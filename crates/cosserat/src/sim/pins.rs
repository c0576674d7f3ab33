//! Pins: vertex groups that follow a prescribed motion (fixed, linear, sinusoidal, rotation).

use crate::ids::VertexId;
use crate::math::{Point3, Real, Vec3};

use super::error::{SimError, Subject};

/// A prescribed motion of a pin group, as a function of time t (s) applied to each vertex's
/// anchor position p₀ (its position at t = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PinMotion {
    /// p(t) = p₀.
    Fixed,
    /// p(t) = p₀ + v t.
    Linear {
        /// Velocity (m/s).
        velocity: Vec3,
    },
    /// p(t) = p₀ + A sin(2π f t).
    Sinusoidal {
        /// Amplitude vector A (m).
        amplitude: Vec3,
        /// Frequency f (Hz).
        frequency: Real,
    },
    /// p(t) = c + Rot(axis, ω t)(p₀ − c).
    Rotation {
        /// Centre c of the rotation.
        center: Point3,
        /// Rotation axis (normalized on use).
        axis: Vec3,
        /// Angular velocity ω (rad/s).
        angular_velocity: Real,
    },
}

impl PinMotion {
    /// The position at time t of a vertex anchored at p₀.
    #[must_use]
    pub fn position(&self, anchor: &Point3, t: Real) -> Point3 {
        match *self {
            Self::Fixed => *anchor,
            Self::Linear { velocity } => anchor + velocity * t,
            Self::Sinusoidal {
                amplitude,
                frequency,
            } => anchor + amplitude * (std::f64::consts::TAU * frequency * t).sin(),
            Self::Rotation {
                center,
                axis,
                angular_velocity,
            } => {
                let rot = nalgebra::Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    angular_velocity * t,
                );
                center + rot * (anchor - center)
            }
        }
    }

    fn validate(&self, subject: Subject) -> Result<(), SimError> {
        let finite = match *self {
            Self::Fixed => true,
            Self::Linear { velocity } => velocity.iter().all(|c| c.is_finite()),
            Self::Sinusoidal {
                amplitude,
                frequency,
            } => amplitude.iter().all(|c| c.is_finite()) && frequency.is_finite(),
            Self::Rotation {
                center,
                axis,
                angular_velocity,
            } => {
                center.iter().all(|c| c.is_finite())
                    && axis.iter().all(|c| c.is_finite())
                    && angular_velocity.is_finite()
                    && axis.norm() > 0.0
            }
        };
        if finite {
            Ok(())
        } else {
            Err(SimError::InvalidParameter {
                subject,
                why: "pin motion parameters must be finite (and a rotation axis non-zero)".into(),
            })
        }
    }
}

/// A set of vertices that follow one prescribed motion.
#[derive(Debug, Clone, PartialEq)]
pub struct PinGroup {
    /// Name used in messages (e.g. `"top corners"`).
    pub name: String,
    /// The pinned vertices.
    pub vertices: Vec<VertexId>,
    /// Their motion.
    pub motion: PinMotion,
    /// Clamp the group's boundary edges: besides the positions, hold the sheet's slope there
    /// (the dual-cell operator evaluates the boundary pieces of edges with both ends in the
    /// group at the rest positions, docs/method.md §3). A clamped group may translate but not
    /// rotate ([`PinMotion::Rotation`] is refused).
    pub clamp: bool,
}

/// The pin group of every vertex (`None`: free), after checking the groups: motion parameters
/// finite, vertex indices in range for `n` vertices, no vertex in two groups, no rotating
/// clamp.
pub(super) fn pin_map(pins: &[PinGroup], n: usize) -> Result<Vec<Option<u32>>, SimError> {
    let mut pinned = vec![None; n];
    for (g, group) in pins.iter().enumerate() {
        let subject = || Subject::PinGroup {
            index: g,
            name: group.name.clone(),
        };
        group.motion.validate(subject())?;
        if group.clamp && matches!(group.motion, PinMotion::Rotation { .. }) {
            return Err(SimError::ClampRotates { subject: subject() });
        }
        for v in &group.vertices {
            if v.idx() >= n {
                return Err(SimError::VertexOutOfRange {
                    subject: subject(),
                    index: v.idx(),
                    n_vertices: n,
                });
            }
            if let Some(first) = pinned[v.idx()] {
                return Err(SimError::DoublyPinned {
                    vertex: *v,
                    first: first as usize,
                    second: g,
                });
            }
            pinned[v.idx()] = Some(g as u32);
        }
    }
    Ok(pinned)
}

/// Per vertex: in a clamped pin group (empty when no group clamps).
pub(super) fn clamp_map(pins: &[PinGroup], n: usize) -> Vec<bool> {
    if !pins.iter().any(|g| g.clamp) {
        return Vec::new();
    }
    let mut clamped = vec![false; n];
    for g in pins.iter().filter(|g| g.clamp) {
        for v in &g.vertices {
            if let Some(c) = clamped.get_mut(v.idx()) {
                *c = true;
            }
        }
    }
    clamped
}
