//! The plant's variable table: the one place that names, documents, bounds and dispatches
//! every variable. A variable's value reference is its position here. The parameters' rows are
//! generated from their one declaration, `gimbal_physics::drive_parameters!`.

use fmu_src::{Causality, Variable};
use gimbal_physics::{
    PlantParam, CONTINUOUS_STATES, EVENT_INDICATORS, N_CONTINUOUS_STATES, N_EVENT_INDICATORS,
};

use crate::PlantFmu;

use Causality::{CalculatedParameter as Calculated, Input, Local, Output};

type V = Variable<PlantFmu>;

/// Every variable of the plant FMU: the inputs and outputs, the parameters published first, the
/// calculated parameters, the parameters added since, then what an external integrator needs
/// (at the end, so that every earlier value reference stays what it was).
pub static VARIABLES: [V; SIGNALS.len()
    + PARAMETERS.len()
    + CALCULATED.len()
    + STATES.len()
    + DERIVATIVES.len()
    + INDICATORS.len()] = {
    let (first, added) = PARAMETERS.split_at(PlantParam::AmpMode as usize);
    fmu_src::table(&[
        &SIGNALS,
        first,
        &CALCULATED,
        added,
        &STATES,
        &DERIVATIVES,
        &INDICATORS,
    ])
};

/// The inputs and outputs.
const SIGNALS: [V; 17] = [
    // Inputs
    V::real("u_cmd", Input, "Analog command from the DSP to the servo amplifier (V)", |m| m.u_cmd)
        .unit("V", None)
        .set_real(|m, v| m.u_cmd = v),
    V::real("tau_ext", Input, "External or disturbance torque on the load, for coupling structural models (N.m)", |m| m.tau_ext)
        .unit("N.m", Some("oz.in"))
        .set_real(|m, v| m.tau_ext = v),
    V::real("omega_base", Input, "Inertial rate of the base the drive stands on, about the azimuth axis, for coupling a vehicle or a mount model; ramped over each step from the value set for the step before, so the base's acceleration is finite (rad/s)", |m| m.omega_base)
        .unit("rad/s", Some("deg/s"))
        .set_real(|m, v| m.omega_base = v),
    // Outputs
    V::real("theta", Output, "Load angle about the azimuth axis (rad)", |m| m.outputs.theta)
        .unit("rad", Some("deg")),
    V::real("theta_meas", Output, "Encoder angle reading: the load angle after the extension.backlash play and the quantisation to counts (rad)", |m| m.outputs.theta_meas)
        .unit("rad", Some("deg")),
    V::real("omega", Output, "True load rate relative to the base: what the encoder sees and what back-EMF and friction act on (rad/s)", |m| m.outputs.omega)
        .unit("rad/s", Some("deg/s")),
    V::real("omega_meas", Output, "Measured rate: encoder angle differentiated and smoothed by the 2nd-order low-pass (rad/s)", |m| m.outputs.omega_meas)
        .unit("rad/s", Some("deg/s")),
    V::real("omega_inertial", Output, "Load rate in space: omega plus the base rate (rad/s)", |m| m.outputs.omega_inertial)
        .unit("rad/s", Some("deg/s")),
    V::real("omega_gyro", Output, "Rate gyro on the load: its rate in space through a 2nd-order response of gyro.bandwidth and gyro.damping (rad/s)", |m| m.outputs.omega_gyro)
        .unit("rad/s", Some("deg/s")),
    V::real("tau_base", Output, "Reaction torque of the drive on the base, motor stator and friction: the torque input of a base or mount model (N.m)", |m| m.outputs.tau_base)
        .unit("N.m", Some("oz.in"))
        .depends_on(&["u_cmd", "tau_ext"]),
    V::real("alpha", Output, "Load angular acceleration relative to the base (rad/s2)", |m| m.outputs.alpha)
        .unit("rad/s2", Some("deg/s2"))
        .depends_on(&["u_cmd", "tau_ext"]),
    V::real("current", Output, "Winding current (A)", |m| m.outputs.current)
        .unit("A", None)
        .depends_on(&["u_cmd"]),
    V::real("v_motor", Output, "Voltage across the winding: after bus saturation, or what a current amplifier applies, R*i + Kb*N*omega (V)", |m| m.outputs.v_motor)
        .unit("V", None)
        .depends_on(&["u_cmd"]),
    V::real("motor_torque", Output, "Motor shaft torque Kt*i before the drive (N.m)", |m| m.outputs.motor_torque)
        .unit("N.m", Some("oz.in"))
        .depends_on(&["u_cmd"]),
    V::real("friction_torque", Output, "Friction torque opposing the load; while stuck, the torque holding it (N.m)", |m| m.outputs.friction_torque)
        .unit("N.m", Some("oz.in"))
        .depends_on(&["u_cmd", "tau_ext"]),
    V::boolean("saturated", Output, "True while the amplifier output is at its limit: the bus voltage, or a current amplifier's current limit", |m| m.outputs.saturated)
        .depends_on(&["u_cmd"]),
    V::boolean("stuck", Output, "True while static friction holds the load at rest", |m| m.outputs.stuck),
];

macro_rules! parameter_rows {
    ($( $id:ident = $name:literal : $kind:ident $(($values:expr))?, $($field:ident).+;
        unit: $unit:expr, display: $display:expr, min: $min:expr, max: $max:expr,
        min_excluded: $min_excluded:literal, design: $design:literal, doc: $doc:literal; )*) => {
        /// The parameters, in declaration order.
        const PARAMETERS: [V; PlantParam::ALL.len()] = [$(
            fmu_src::parameter_variable!($kind $(($values))?, $name, $doc,
                unit: $unit, display: $display, min: $min, max: $max,
                get: |m: &PlantFmu| m.drive.params().$($field).+,
                set: |m| m.drive.params_mut().$($field).+),
        )*];
    };
}

gimbal_physics::drive_parameters!(parameter_rows);

/// The calculated parameters: the thesis's headline numbers for the chosen parameters.
const CALCULATED: [V; 8] = [
    V::real("motor.max_current", Calculated, "Maximum current at full bus voltage and standstill, thesis eq. 2.4; a current amplifier's limit (A)", |m| m.drive.params().max_current())
        .unit("A", None),
    V::real("friction.breakaway_torque", Calculated, "Torque that must be exceeded to leave standstill: max(static, Coulomb), the larger direction's with asymmetric friction (N.m)", |m| m.drive.params().breakaway_torque())
        .unit("N.m", Some("oz.in")),
    V::real("friction.breakaway_current", Calculated, "Motor current that breaks the load away, breakaway torque / (ratio*Kt) (A)", |m| {
        let p = m.drive.params();
        p.breakaway_torque() / (p.drive_ratio * p.kt)
    })
    .unit("A", None),
    V::real("load.max_acceleration", Calculated, "Acceleration at full bus voltage from rest with friction ignored, thesis 2.7 rad/s2 (rad/s2)", |m| m.drive.params().max_acceleration())
        .unit("rad/s2", Some("deg/s2")),
    V::real("load.max_rate", Calculated, "Steady rate at full bus voltage, limited by back-EMF and friction, thesis Fig. 2.13 (rad/s)", |m| m.drive.params().max_rate())
        .unit("rad/s", Some("deg/s")),
    V::real("motor.electrical_pole_freq", Calculated, "Electrical pole R/(2 pi L) of the winding; 0 when the inductance is 0 (Hz)", |m| {
        let p = m.drive.params();
        if p.inductance > 0.0 { p.resistance / (std::f64::consts::TAU * p.inductance) } else { 0.0 }
    })
    .unit("Hz", None),
    V::real("compliance.inertia_ratio", Calculated, "Total over motor-side inertia implied by a two-mass reading of the compliance pair, (pole/zero)^2 (1)", |m| {
        let c = m.drive.params().compliance;
        (c.pole_freq / c.zero_freq).powi(2)
    }),
    V::real("solver.max_substep", Calculated, "Longest internal sub-step of the exact-discretisation solver (s)", |_| gimbal_physics::MAX_SUBSTEP)
        .unit("s", None),
];

/// Rows `state.*` and `der(state.*)` for the continuous states of the physics, by index.
macro_rules! state_rows {
    ($($k:literal)*) => {
        /// The continuous states of Model Exchange, in the order of the state vector.
        const STATES: [V; N_CONTINUOUS_STATES] = [$({
            let s = &CONTINUOUS_STATES[$k];
            V::real(s.name, Local, s.doc, |m| m.drive.continuous_state($k))
                .unit(s.unit, None)
                .state(s.nominal, |m, v| m.drive.set_continuous_state($k, v))
        },)*];
        /// Their time derivatives, in the same order.
        const DERIVATIVES: [V; N_CONTINUOUS_STATES] = [$({
            let s = &CONTINUOUS_STATES[$k];
            V::real(DERIVATIVE_NAMES[$k], Local, "Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)", |m| m.derivative($k))
                .unit(s.derivative_unit, None)
                .derivative_of(s.name)
        },)*];
    };
}

state_rows!(0 1 2 3 4 5 6 7 8 9 10 11 12);

/// `der(NAME)` for each state (the standard's name of a derivative).
const DERIVATIVE_NAMES: [&str; N_CONTINUOUS_STATES] = [
    "der(state.current)",
    "der(state.omega)",
    "der(state.theta)",
    "der(state.compliance[1])",
    "der(state.compliance[2])",
    "der(state.encoder_filter.angle)",
    "der(state.encoder_filter.rate)",
    "der(state.extension.mode[1])",
    "der(state.extension.mode[2])",
    "der(state.extension.lag)",
    "der(state.extension.highpass)",
    "der(state.gyro.rate)",
    "der(state.gyro.acceleration)",
];

/// Rows `indicator.*` for the event indicators of the physics, by index.
macro_rules! indicator_rows {
    ($($k:literal)*) => {
        /// The event indicators: friction, amplifier, play.
        const INDICATORS: [V; N_EVENT_INDICATORS] = [$(
            V::real(EVENT_INDICATORS[$k].0, Local, EVENT_INDICATORS[$k].1, |m| m.indicator($k))
                .event_indicator(),
        )*];
    };
}

indicator_rows!(0 1 2 3 4 5);
