//! The plant's variable table: the one place that names, documents, bounds and dispatches
//! every variable. A variable's value reference is its position here.

use fmu_src::{Causality, Variable};

use crate::PlantFmu;

use Causality::{CalculatedParameter as Calculated, Input, Output, Parameter};

type V = Variable<PlantFmu>;

/// Every variable of the plant FMU.
pub static VARIABLES: [Variable<PlantFmu>; 66] = [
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
    // Parameters
    V::real("amp.gain", Parameter, "Servo amplifier gain: V/V for a voltage amplifier (28 V / 1.5 V), A/V for a current amplifier (amp.mode = 2) (1)", |m| m.drive.params().amp_gain)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().amp_gain = v),
    V::real("amp.bus_voltage", Parameter, "Bus voltage: a voltage amplifier's output saturates at plus or minus this (V)", |m| m.drive.params().bus_voltage)
        .unit("V", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().bus_voltage = v),
    V::real("motor.kt", Parameter, "Motor torque constant, 44.5 oz.in/A (N.m/A)", |m| m.drive.params().kt)
        .unit("N.m/A", Some("oz.in/A"))
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().kt = v),
    V::real("motor.kb", Parameter, "Motor back-EMF constant; equals Kt in SI (V.s/rad)", |m| m.drive.params().kb)
        .unit("V.s/rad", Some("V/krpm"))
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().kb = v),
    V::real("motor.resistance", Parameter, "Winding resistance (Ohm)", |m| m.drive.params().resistance)
        .unit("Ohm", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().resistance = v),
    V::real("motor.inductance", Parameter, "Winding inductance; 0 is the thesis's static motor, 6.197 mH puts the electrical pole at 823 rad/s (H)", |m| m.drive.params().inductance)
        .unit("H", Some("mH"))
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().inductance = v),
    V::real("drive.ratio", Parameter, "Drive (Roto-Lok) ratio, motor turns per load turn (1)", |m| m.drive.params().drive_ratio)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().drive_ratio = v),
    V::real("load.inertia", Parameter, "Load inertia about the azimuth axis, 5.7 lb.in.s2 (kg.m2)", |m| m.drive.params().inertia)
        .unit("kg.m2", Some("lb.in.s2"))
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().inertia = v),
    V::real("friction.static", Parameter, "Static (breakaway) friction torque, 25 % of Kt*Imax (N.m)", |m| m.drive.params().static_friction)
        .unit("N.m", Some("oz.in"))
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().static_friction = v),
    V::real("friction.coulomb", Parameter, "Coulomb (sliding) friction torque, 2/3 of static (N.m)", |m| m.drive.params().coulomb_friction)
        .unit("N.m", Some("oz.in"))
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().coulomb_friction = v),
    V::real("friction.viscous", Parameter, "Viscous friction coefficient, numerically equal to static friction (N.m.s/rad)", |m| m.drive.params().viscous_friction)
        .unit("N.m.s/rad", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().viscous_friction = v),
    V::real("current.bias", Parameter, "Current-loop bias: offset current at standstill, entered as R*bias at a voltage amplifier's output, added to a current amplifier's (A)", |m| m.drive.params().current_bias)
        .unit("A", Some("mA"))
        .set_real(|m, v| m.drive.params_mut().current_bias = v),
    V::boolean("compliance.enabled", Parameter, "Put the pseudo-dynamics compliance pair (thesis eq. 2.1) in the torque path", |m| m.drive.params().compliance.enabled)
        .set_boolean(|m, v| m.drive.params_mut().compliance.enabled = v),
    V::real("compliance.zero_freq", Parameter, "Anti-resonance (zero pair) frequency of the compliance (Hz)", |m| m.drive.params().compliance.zero_freq)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().compliance.zero_freq = v),
    V::real("compliance.zero_damping", Parameter, "Anti-resonance damping ratio (1)", |m| m.drive.params().compliance.zero_damping)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().compliance.zero_damping = v),
    V::real("compliance.pole_freq", Parameter, "Resonance (pole pair) frequency of the compliance (Hz)", |m| m.drive.params().compliance.pole_freq)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().compliance.pole_freq = v),
    V::real("compliance.pole_damping", Parameter, "Resonance damping ratio (1)", |m| m.drive.params().compliance.pole_damping)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().compliance.pole_damping = v),
    V::integer("encoder.counts_per_rev", Parameter, "Encoder counts per revolution; 0 is an ideal, unquantised encoder", |m| m.drive.params().encoder_counts_per_rev)
        .int_range(0, i32::MAX)
        .set_integer(|m, v| m.drive.params_mut().encoder_counts_per_rev = v),
    V::real("encoder.filter_freq", Parameter, "Cut-off of the 2nd-order low-pass on the differentiated encoder angle (Hz)", |m| m.drive.params().encoder_filter_freq)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().encoder_filter_freq = v),
    V::real("encoder.filter_damping", Parameter, "Damping ratio of the encoder low-pass; 0.7071 is Butterworth (1)", |m| m.drive.params().encoder_filter_damping)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().encoder_filter_damping = v),
    V::real("gyro.bandwidth", Parameter, "Natural frequency of the rate gyro's 2nd-order response (Hz)", |m| m.drive.params().gyro_bandwidth)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().gyro_bandwidth = v),
    V::real("gyro.damping", Parameter, "Damping ratio of the rate gyro's response; 0.7071 is Butterworth (1)", |m| m.drive.params().gyro_damping)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().gyro_damping = v),
    // Measurement-side extension, for what a diagnosis finds that the physics lacks
    V::boolean("extension.mode_enabled", Parameter, "Apply a 2nd-order mode to the measured rate: a structural mode the encoder sees (found by gimbal diagnose)", |m| m.drive.params().extension.mode_enabled)
        .set_boolean(|m, v| m.drive.params_mut().extension.mode_enabled = v),
    V::real("extension.mode_freq", Parameter, "Frequency of the measurement-side mode (Hz)", |m| m.drive.params().extension.mode_freq)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().extension.mode_freq = v),
    V::real("extension.mode_damping", Parameter, "Damping ratio of the measurement-side mode (1)", |m| m.drive.params().extension.mode_damping)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().extension.mode_damping = v),
    V::boolean("extension.lag_enabled", Parameter, "Apply a 1st-order lag to the measured rate (found by gimbal diagnose)", |m| m.drive.params().extension.lag_enabled)
        .set_boolean(|m, v| m.drive.params_mut().extension.lag_enabled = v),
    V::real("extension.lag_freq", Parameter, "Corner frequency of the measurement-side lag (Hz)", |m| m.drive.params().extension.lag_freq)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().extension.lag_freq = v),
    V::boolean("extension.zero_enabled", Parameter, "Apply a real zero to the measured rate, 1 + s/wz (a lead: a measurement-side filter or a tachometer mix), or 1 - s/wz with extension.zero_rhp (found by gimbal diagnose)", |m| m.drive.params().extension.zero_enabled)
        .set_boolean(|m, v| m.drive.params_mut().extension.zero_enabled = v),
    V::real("extension.zero_freq", Parameter, "Frequency of the measurement-side zero (Hz)", |m| m.drive.params().extension.zero_freq)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().extension.zero_freq = v),
    V::boolean("extension.zero_rhp", Parameter, "Put the measurement-side zero in the right half-plane, 1 - s/wz: a non-minimum-phase zero (a non-collocated sensor, a sampled-data artefact)", |m| m.drive.params().extension.zero_rhp)
        .set_boolean(|m, v| m.drive.params_mut().extension.zero_rhp = v),
    V::boolean("extension.highpass_enabled", Parameter, "High-pass the measured rate, s/(s + wh): an AC-coupled or washout-filtered rate sensor that loses the low frequencies (found by gimbal diagnose)", |m| m.drive.params().extension.highpass_enabled)
        .set_boolean(|m, v| m.drive.params_mut().extension.highpass_enabled = v),
    V::real("extension.highpass_freq", Parameter, "Corner frequency of the measurement-side high-pass (Hz)", |m| m.drive.params().extension.highpass_freq)
        .unit("Hz", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().extension.highpass_freq = v),
    V::real("extension.delay", Parameter, "Pure delay of the measured rate: sampling and computation latency; 0 for none (s)", |m| m.drive.params().extension.delay)
        .unit("s", Some("ms"))
        .min(0.0)
        .max(1.0)
        .set_real(|m, v| m.drive.params_mut().extension.delay = v),
    V::real("extension.backlash", Parameter, "Full width of the play between load and encoder; the encoder lags the load at each reversal; 0 for none (rad)", |m| m.drive.params().extension.backlash)
        .unit("rad", Some("deg"))
        .min(0.0)
        .max(0.1)
        .set_real(|m, v| m.drive.params_mut().extension.backlash = v),
    // Calculated parameters: the thesis's headline numbers for the chosen parameters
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
    // Parameters added since: at the end, so that every earlier value reference stays what it was
    V::choice("amp.mode", Parameter, "What the amplifier controls", AMP_MODES, |m| m.drive.params().amp_mode)
        .set_integer(|m, v| m.drive.params_mut().amp_mode = v),
    V::real("amp.current_limit", Parameter, "Current amplifier (amp.mode = 2): the winding current saturates at plus or minus this (A)", |m| m.drive.params().current_limit)
        .unit("A", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().current_limit = v),
    V::integer("friction.asymmetric", Parameter, "Friction that differs with the direction of motion: 0 = the same both ways, 1 = friction.coulomb_neg and friction.viscous_neg act in the negative direction (static friction stays one value)", |m| m.drive.params().friction_asymmetric as i32)
        .int_range(0, 1)
        .set_integer(|m, v| m.drive.params_mut().friction_asymmetric = v != 0),
    V::real("friction.coulomb_neg", Parameter, "Coulomb friction in the negative direction, with friction.asymmetric = 1 (N.m)", |m| m.drive.params().coulomb_friction_neg)
        .unit("N.m", Some("oz.in"))
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().coulomb_friction_neg = v),
    V::real("friction.viscous_neg", Parameter, "Viscous friction in the negative direction, with friction.asymmetric = 1 (N.m.s/rad)", |m| m.drive.params().viscous_friction_neg)
        .unit("N.m.s/rad", None)
        .min(0.0)
        .set_real(|m, v| m.drive.params_mut().viscous_friction_neg = v),
    V::real("init.theta", Parameter, "Load angle at the start, the initial condition of a run that starts moving, such as one segment of a measured record (rad)", |m| m.drive.params().init_theta)
        .unit("rad", Some("deg"))
        .set_real(|m, v| m.drive.params_mut().init_theta = v),
    V::real("init.omega", Parameter, "Load rate relative to the base at the start, sliding that way with the encoder filter and the gyro settled on it; 0 starts the drive at rest (rad/s)", |m| m.drive.params().init_omega)
        .unit("rad/s", Some("deg/s"))
        .set_real(|m, v| m.drive.params_mut().init_omega = v),
];

/// The values of `amp.mode`.
const AMP_MODES: &[(&str, &str)] = &[
    ("voltage", "a voltage amplifier: the winding sees amp.gain * u_cmd (V), saturated at the bus voltage; back-EMF and the winding shape the current (the thesis's drive)"),
    ("current", "a current (torque) amplifier: its current loop forces the winding current to amp.gain * u_cmd + current.bias (A), limited to amp.current_limit; back-EMF and the winding do not act on it"),
];
