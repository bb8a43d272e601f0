//! The DSP's rate loop (thesis Chapter 3): the classical filterset (PI, lead, low-passes) and
//! observer-based state feedback (pole placement or LQR), run as a sampled controller with
//! zero-order hold and output saturation with anti-windup. Knows nothing about FMI.

mod laws;
mod params;

pub use laws::{
    choice_value, thesis_linear, ClassicalParams, ClassicalPreset, ControllerParams, DesignModel,
    Feedback, Filterset, Gains, Law, RateController, SampledLoop, MAX_DESIGN_ORDER, STATE_LEN,
};
pub use params::{ControllerParam, CONTROLLER_PARAMETERS, DESIGN_PLANT_PREFIX};
