//! Physics of the gimbal azimuth drive of the thesis (Chapter 2), in SI units.
//!
//! [`DriveParams`] holds the parameters with the thesis's values as defaults, [`Drive`]
//! integrates the nonlinear drive (bus saturation, stick-slip friction, encoder quantisation)
//! exactly between events, and [`LinearDrive`] is its linearisation for frequency responses
//! and control design. Nothing here knows about FMI.

pub mod delay;
pub mod drive;
pub mod params;

pub use drive::{
    AmplifierRegion, ContinuousState, Drive, DriveOutputs, LinearDrive, Motion, PlayContact,
    RateLoopModel, RateSensor, Relations, StepError, AMPLIFIER_HYSTERESIS, CONTINUOUS_STATES,
    EVENT_INDICATORS, MAX_SUBSTEP, N_CONTINUOUS_STATES, N_EVENT_INDICATORS, N_STATES,
    PLAY_HYSTERESIS, RESTICK_HYSTERESIS,
};
pub use params::{
    AsNumber, Compliance, DriveParams, Extension, ParamError, ParamKind, ParamSpec, PlantParam,
    UnknownParameter, AMP_MODES, CURRENT_AMPLIFIER, PARAMETERS, VOLTAGE_AMPLIFIER,
};

#[cfg(test)]
mod tests;
