//! The gimbal simulation library: the project's FMUs in one engine and what the `gimbal`
//! command line computes with them, as functions with typed results (the diagnoses of measured
//! data build on it in `gimbal-diagnose`).
//!
//! - [`cosim`]: the one co-simulation engine (the plant alone or the closed loop, Gauss-Seidel
//!   or Jacobi, exchanging at communication points or controller samples, recording);
//! - [`simulate`]: a rate step through the closed loop and its metrics;
//! - [`frf`]: the plant's frequency response, analytic or by stepped sines through the FMU;
//! - [`design_model`], [`design`], [`analysis`]: design models, state-feedback design and
//!   the analysis functions; [`reproduce`]: the thesis's Chapter 3 tables;
//! - [`parameters`] and [`ssp`]: parameter assignments and SSP files; [`output`]: files
//!   written whole or not at all.

pub mod analysis;
pub mod cosim;
pub mod design;
pub mod design_model;
pub mod error;
pub mod frf;
pub mod output;
pub mod parameters;
pub mod reproduce;
pub mod simulate;
pub mod ssp;

pub use error::{Error, Result, Setting};
pub use gimbal_physics::PlantParam;
