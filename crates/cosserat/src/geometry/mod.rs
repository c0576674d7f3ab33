//! Per-vertex discrete geometry (paper §5.1–5.2, the first boxes of its Fig. 1): convected basis
//! a_α, normal a_3, metric a_αβ, Christoffel symbols Γ and curvature tensor b_αβ.
//!
//! Data flow: [`ReferenceGeometry::new`] builds the fitting operators once from the rest state
//! in a [`MaterialChart`] and evaluates the rest geometry with them; every step,
//! [`Estimator::update`] refills a preallocated [`StepGeometry`]. Two estimator sets are
//! selectable through [`EstimatorKind`]: the jet set (the dual-cell operator by default, or point
//! jets: [`HessianRule`], [`estimator::EstimatorOptions::order`]) and the paper's.

pub mod chart;
pub mod christoffel;
pub mod cubic;
pub mod curvature;
mod dual;
mod error;
pub mod estimator;
pub mod frame;
pub(crate) mod jet;
pub mod metric;
pub mod reference;
pub mod stencil;

pub use chart::MaterialChart;
pub use christoffel::Christoffel;
pub use cubic::JetOrder;
pub use curvature::{
    gaussian_curvature, mean_curvature, principal_at, LocalFrame, PrincipalCurvatures,
};
pub use error::ReferenceError;
pub use estimator::{
    jet_at, Estimator, EstimatorKind, EstimatorOptions, StepGeometry, VertexGeometry,
};
pub use frame::Frame;
pub use metric::Metric;
pub use reference::{ReferenceGeometry, RestGeometry, RestVertex};
pub use stencil::{HessianRule, JetStencil};
