//! Why a design request was refused; each variant names what was wrong.

use std::fmt;

/// A design that cannot be done as asked.
#[derive(Clone, Debug, PartialEq)]
pub enum DesignError {
    /// A matrix or list has the wrong size.
    Dimension {
        /// Which argument (`B`, `poles`, `Q`).
        what: &'static str,
        /// What its size must be.
        expected: String,
        /// What it is.
        found: String,
    },
    /// Only single-input (or single-output, for observers) designs are supported here.
    NotSingleInput(&'static str),
    /// The pair is not controllable (or observable), so the poles cannot be placed.
    Uncontrollable(&'static str),
    /// A requested closed-loop pole is not in the open left half plane, or complex poles do
    /// not come in conjugate pairs.
    BadPoles(String),
    /// The Riccati equation has no stabilising solution (not stabilisable or not detectable).
    NoStabilizingSolution(String),
    /// A weight is not positive (semi)definite.
    BadWeight(String),
    /// A value is not finite.
    NotFinite(&'static str),
    /// A matrix that must be inverted is singular (with what it was).
    Singular(&'static str),
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::Dimension {
                what,
                expected,
                found,
            } => {
                write!(f, "{what} must be {expected}, found {found}")
            }
            DesignError::NotSingleInput(what) => {
                write!(f, "{what}: only single-input systems are supported")
            }
            DesignError::Uncontrollable(what) => write!(
                f,
                "{what}: the pair is not controllable, the poles cannot be placed"
            ),
            DesignError::BadPoles(why) => write!(f, "poles: {why}"),
            DesignError::NoStabilizingSolution(why) => {
                write!(f, "LQR: no stabilising Riccati solution ({why})")
            }
            DesignError::BadWeight(why) => write!(f, "LQR weights: {why}"),
            DesignError::NotFinite(what) => write!(f, "{what} contains a NaN or infinite entry"),
            DesignError::Singular(what) => write!(f, "{what} is singular"),
        }
    }
}

impl std::error::Error for DesignError {}
