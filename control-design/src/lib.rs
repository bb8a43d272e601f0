//! Linear control design, with python-control's vocabulary (`place`, `lqr`, `margin`,
//! `bandwidth`, `step_info`, `c2d`) on nalgebra matrices. Knows nothing about gimbals or FMI.
//!
//! Numerically sound choices: rank tests use the PBH criterion with the SVD after balancing,
//! pole placement balances and rescales time before Ackermann's formula, the Riccati equation is
//! solved by the matrix sign function and polished by Newton-Kleinman steps, and every design
//! reports a residual.

mod analysis;
mod design;
mod discrete;
mod error;
mod lti;

pub use analysis::{
    bandwidth, bandwidth_on, is_controllable, is_observable, margin, margin_on, step_info,
    step_response, Margins, RankTest, StepInfo, GRID_POINTS,
};
pub use design::{lqr, observer_gain, place, reference_gain, Lqr};
pub use discrete::{c2d, Discretization};
pub use error::DesignError;
pub use lti::{poles, StateSpace, TransferFunction};

/// Complex numbers (re-exported from nalgebra).
pub use nalgebra::Complex;
/// Dynamically sized real matrices (re-exported from nalgebra).
pub use nalgebra::{DMatrix, DVector};
