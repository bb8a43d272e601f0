//! `GimbalRateController`: the DSP's rate loop (thesis Chapter 3) as an FMI 2.0 co-simulation
//! FMU. This crate only binds [`gimbal_controller::RateController`] to a variable table.

use fmu_src::state::{StateError, StateReader, StateWriter};
use fmu_src::{Causality, DefaultExperiment, FmuModel, ModelInfo, Variable};
use gimbal_controller::{DesignModel, Feedback, Filterset, Law, RateController, STATE_LEN};
use gimbal_physics::PlantParam;

/// The controller model behind the FMU.
#[derive(Clone, Debug, Default)]
pub struct ControllerFmu {
    ctl: RateController,
    /// Commanded rate (rad/s).
    rate_cmd: f64,
    /// Measured rate from the encoder (rad/s).
    omega_meas: f64,
    /// Measured rate from the gyro (rad/s).
    omega_gyro: f64,
    /// Measured angle (rad).
    theta: f64,
    /// Time of the first step: sample instants are counted from it (s).
    start: Option<f64>,
    /// Whether `initialize` succeeded (restored with a serialized state).
    prepared: bool,
}

static INFO: ModelInfo = ModelInfo {
    model_name: "GimbalRateController",
    model_identifier: "GimbalRateController",
    description: "Sampled rate-loop controller of the gimbal azimuth axis: the thesis's classical \
                  filterset (PI, lead, low-pass) or observer-based state feedback by pole \
                  placement or LQR, with output saturation and anti-windup.",
    version: env!("CARGO_PKG_VERSION"),
    author: "gimbal-fmi project",
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 2.0,
        tolerance: 1e-6,
        step_size: 1e-3,
    },
    documentation_html: include_str!("documentation.html"),
    // 1 until the design model's plant parameters were generated from the plant's declaration,
    // which put them (and so the serialized parameters) in the declaration's order; 2 since.
    state_version: 2,
};

type V = Variable<ControllerFmu>;
use Causality::{CalculatedParameter as Calculated, Input, Output, Parameter};

macro_rules! indexed {
    ($name:literal, $desc:literal, $unit:expr, $field:ident, $i:literal) => {
        V::real($name, Parameter, $desc, |m| m.ctl.params().$field[$i])
            .unit($unit, None)
            .set_real(|m, v| m.ctl.params_mut().$field[$i] = v)
    };
}

macro_rules! classical {
    ($name:literal, $desc:literal, $field:ident) => {
        V::real($name, Parameter, $desc, |m| m.ctl.params().custom.$field)
            .set_real(|m, v| m.ctl.params_mut().custom.$field = v)
    };
}

macro_rules! gain {
    ($name:literal, $desc:literal, $field:ident, $i:literal) => {
        V::real($name, Calculated, $desc, |m| m.ctl.gains().$field[$i])
    };
}

/// Every variable of the controller FMU. The design model's plant parameters
/// (`design.plant.*`) are generated from the plant's one declaration: those published first
/// after `design.model`, those added since at the end, so that every earlier value reference
/// stays what it was.
static VARIABLES: [V; HEAD.len() + MIRROR.len() + MIDDLE.len()] = {
    let (first, added) = MIRROR.split_at(MIRRORED_FIRST);
    fmu_src::table(&[&HEAD, first, &MIDDLE, added])
};

/// The inputs, outputs and parameters up to the design model's choice.
const HEAD: [V; 22] = [
    V::real("rate_cmd", Input, "Commanded azimuth rate (rad/s)", |m| {
        m.rate_cmd
    })
    .unit("rad/s", Some("deg/s"))
    .set_real(|m, v| m.rate_cmd = v),
    V::real(
        "omega_meas",
        Input,
        "Measured rate from the encoder (rad/s)",
        |m| m.omega_meas,
    )
    .unit("rad/s", Some("deg/s"))
    .set_real(|m, v| m.omega_meas = v),
    V::real(
        "omega_gyro",
        Input,
        "Measured rate from the rate gyro on the load, fed back when feedback = 2 (rad/s)",
        |m| m.omega_gyro,
    )
    .unit("rad/s", Some("deg/s"))
    .set_real(|m, v| m.omega_gyro = v),
    V::real(
        "theta",
        Input,
        "Measured azimuth angle; wired as in the thesis, not used by the rate laws (rad)",
        |m| m.theta,
    )
    .unit("rad", Some("deg"))
    .set_real(|m, v| m.theta = v),
    V::real(
        "u_cmd",
        Output,
        "Analog command to the servo amplifier, held between samples (V)",
        |m| m.ctl.output(),
    )
    .unit("V", None),
    V::boolean(
        "saturated",
        Output,
        "True while the last sample hit the output limit",
        |m| m.ctl.saturated(),
    ),
    V::choice("law", Parameter, "Control law", Law::CHOICES, |m| {
        m.ctl.params().law as i32
    })
    .set_integer(|m, v| m.ctl.params_mut().law = Law::from_i32(v).expect("range checked")),
    V::choice(
        "feedback",
        Parameter,
        "Measured rate the law feeds back",
        Feedback::CHOICES,
        |m| m.ctl.params().feedback as i32,
    )
    .set_integer(|m, v| {
        m.ctl.params_mut().feedback = Feedback::from_i32(v).expect("range checked")
    }),
    V::real("sample_time", Parameter, "DSP sample period (s)", |m| {
        m.ctl.params().sample_time
    })
    .unit("s", Some("ms"))
    .min(0.0)
    .set_real(|m, v| m.ctl.params_mut().sample_time = v),
    V::real(
        "output.limit",
        Parameter,
        "Saturation of u_cmd: the DSP's full-scale analog output (V)",
        |m| m.ctl.params().output_limit,
    )
    .unit("V", None)
    .min(0.0)
    .set_real(|m, v| m.ctl.params_mut().output_limit = v),
    V::real(
        "classical.rate_to_volts",
        Parameter,
        "Rate-to-volts scaling, 1.5 V per 2.5 rad/s (V.s/rad)",
        |m| m.ctl.params().rate_to_volts,
    )
    .unit("V.s/rad", None)
    .min(0.0)
    .set_real(|m, v| m.ctl.params_mut().rate_to_volts = v),
    V::choice(
        "classical.filterset",
        Parameter,
        "Filterset of the classical law",
        Filterset::CHOICES,
        |m| m.ctl.params().filterset as i32,
    )
    .set_integer(|m, v| {
        m.ctl.params_mut().filterset = Filterset::from_i32(v).expect("range checked")
    }),
    classical!(
        "classical.loop_gain",
        "Rate-loop gain K of the custom set (1)",
        loop_gain
    )
    .min(0.0),
    classical!(
        "classical.pi_freq",
        "PI corner (integral over proportional gain) of the custom set (Hz)",
        pi_freq
    )
    .unit("Hz", None)
    .min(0.0),
    classical!(
        "classical.lead_zero_freq",
        "Lead zero of the custom set (Hz)",
        lead_zero_freq
    )
    .unit("Hz", None)
    .min(0.0),
    classical!(
        "classical.lead_gain_db",
        "High-frequency gain of the lead of the custom set (dB)",
        lead_gain_db
    ),
    classical!(
        "classical.lowpass1_freq",
        "First low-pass cut-off of the custom set (Hz)",
        lowpass1_freq
    )
    .unit("Hz", None)
    .min(0.0),
    V::integer(
        "classical.lowpass1_order",
        Parameter,
        "First low-pass order of the custom set: 0 none, 1, 2",
        |m| m.ctl.params().custom.lowpass1_order,
    )
    .int_range(0, 2)
    .set_integer(|m, v| m.ctl.params_mut().custom.lowpass1_order = v),
    classical!(
        "classical.lowpass2_freq",
        "Second low-pass cut-off of the custom set (Hz)",
        lowpass2_freq
    )
    .unit("Hz", None)
    .min(0.0),
    V::integer(
        "classical.lowpass2_order",
        Parameter,
        "Second low-pass order of the custom set: 0 none, 1, 2",
        |m| m.ctl.params().custom.lowpass2_order,
    )
    .int_range(0, 2)
    .set_integer(|m, v| m.ctl.params_mut().custom.lowpass2_order = v),
    classical!(
        "classical.lowpass_damping",
        "Damping ratio of 2nd-order low-passes of the custom set (1)",
        lowpass_damping
    )
    .min(0.0),
    V::choice(
        "design.model",
        Parameter,
        "Design model of the state-feedback laws",
        DesignModel::CHOICES,
        |m| m.ctl.params().design_model as i32,
    )
    .set_integer(|m, v| {
        m.ctl.params_mut().design_model = DesignModel::from_i32(v).expect("range checked")
    }),
];

/// The rows after the first mirrored plant parameters: poles, weights and the gains.
const MIDDLE: [V; 36] = [
    indexed!("pole_placement.pole1_freq", "First closed-loop pole, negative real; used when the design model has at least 1 states (Hz)", "Hz", pp_poles_hz, 0),
    indexed!("pole_placement.pole2_freq", "Second closed-loop pole, negative real; used when the design model has at least 2 states (Hz)", "Hz", pp_poles_hz, 1),
    indexed!("pole_placement.pole3_freq", "Third closed-loop pole, negative real; used when the design model has at least 3 states (Hz)", "Hz", pp_poles_hz, 2),
    indexed!("pole_placement.pole4_freq", "Fourth closed-loop pole, negative real; used when the design model has at least 4 states (Hz)", "Hz", pp_poles_hz, 3),
    indexed!("pole_placement.pole5_freq", "Fifth closed-loop pole, negative real; used when the design model has at least 5 states (Hz)", "Hz", pp_poles_hz, 4),
    indexed!("pole_placement.pole6_freq", "Sixth closed-loop pole, negative real; used when the design model has at least 6 states (Hz)", "Hz", pp_poles_hz, 5),
    indexed!("observer.pole1_freq", "First observer pole of the design states, negative real (Hz)", "Hz", observer_poles_hz, 0),
    indexed!("observer.pole2_freq", "Second observer pole of the design states, negative real (Hz)", "Hz", observer_poles_hz, 1),
    indexed!("observer.pole3_freq", "Third observer pole of the design states, negative real (Hz)", "Hz", observer_poles_hz, 2),
    indexed!("observer.pole4_freq", "Fourth observer pole of the design states, negative real (Hz)", "Hz", observer_poles_hz, 3),
    indexed!("observer.pole5_freq", "Fifth observer pole of the design states, negative real (Hz)", "Hz", observer_poles_hz, 4),
    indexed!("observer.pole6_freq", "Sixth observer pole of the design states, negative real (Hz)", "Hz", observer_poles_hz, 5),
    V::real("observer.disturbance_pole_freq", Parameter, "Observer pole of the disturbance estimate, negative real (Hz)", |m| m.ctl.params().disturbance_pole_hz)
        .unit("Hz", None)
        .set_real(|m, v| m.ctl.params_mut().disturbance_pole_hz = v),
    V::boolean("observer.estimate_disturbance", Parameter, "Estimate and cancel a constant input disturbance (friction, bias): integral action the thesis's designs lack", |m| m.ctl.params().estimate_disturbance)
        .set_boolean(|m, v| m.ctl.params_mut().estimate_disturbance = v),
    V::real("lqr.q1", Parameter, "LQR state weight on the first design state (1)", |m| m.ctl.params().lqr_q[0])
        .min(0.0)
        .set_real(|m, v| m.ctl.params_mut().lqr_q[0] = v),
    V::real("lqr.q2", Parameter, "LQR state weight on the second design state (1)", |m| m.ctl.params().lqr_q[1])
        .min(0.0)
        .set_real(|m, v| m.ctl.params_mut().lqr_q[1] = v),
    V::real("lqr.q3", Parameter, "LQR state weight on the third design state (1)", |m| m.ctl.params().lqr_q[2])
        .min(0.0)
        .set_real(|m, v| m.ctl.params_mut().lqr_q[2] = v),
    V::real("lqr.q4", Parameter, "LQR state weight on the fourth design state (1)", |m| m.ctl.params().lqr_q[3])
        .min(0.0)
        .set_real(|m, v| m.ctl.params_mut().lqr_q[3] = v),
    V::real("lqr.q5", Parameter, "LQR state weight on the fifth design state (1)", |m| m.ctl.params().lqr_q[4])
        .min(0.0)
        .set_real(|m, v| m.ctl.params_mut().lqr_q[4] = v),
    V::real("lqr.q6", Parameter, "LQR state weight on the sixth design state (1)", |m| m.ctl.params().lqr_q[5])
        .min(0.0)
        .set_real(|m, v| m.ctl.params_mut().lqr_q[5] = v),
    V::real("lqr.r", Parameter, "LQR input weight; 0 means the Frobenius norm of Q, the thesis's choice (1)", |m| m.ctl.params().lqr_r)
        .min(0.0)
        .set_real(|m, v| m.ctl.params_mut().lqr_r = v),
    V::integer("design.order", Calculated, "Number of states of the design model, computed at initialisation", |m| m.ctl.gains().order as i32),
    gain!("gain.k1", "State-feedback gain on the first design state, computed at initialisation (1)", k, 0),
    gain!("gain.k2", "State-feedback gain on the second design state, computed at initialisation (1)", k, 1),
    gain!("gain.k3", "State-feedback gain on the third design state, computed at initialisation (1)", k, 2),
    gain!("gain.k4", "State-feedback gain on the fourth design state, computed at initialisation (1)", k, 3),
    gain!("gain.k5", "State-feedback gain on the fifth design state, computed at initialisation (1)", k, 4),
    gain!("gain.k6", "State-feedback gain on the sixth design state, computed at initialisation (1)", k, 5),
    gain!("gain.l1", "Discrete observer gain entry 1: the design states, then the disturbance estimate (1)", l, 0),
    gain!("gain.l2", "Discrete observer gain entry 2: the design states, then the disturbance estimate (1)", l, 1),
    gain!("gain.l3", "Discrete observer gain entry 3: the design states, then the disturbance estimate (1)", l, 2),
    gain!("gain.l4", "Discrete observer gain entry 4: the design states, then the disturbance estimate (1)", l, 3),
    gain!("gain.l5", "Discrete observer gain entry 5: the design states, then the disturbance estimate (1)", l, 4),
    gain!("gain.l6", "Discrete observer gain entry 6: the design states, then the disturbance estimate (1)", l, 5),
    gain!("gain.l7", "Discrete observer gain entry 7: the design states, then the disturbance estimate (1)", l, 6),
    V::real("gain.n", Calculated, "Reference scaling H_k(0)^-1 of the state-feedback laws (1)", |m| m.ctl.gains().n_ref),
];

macro_rules! design_plant_rows {
    ($( $id:ident = $name:literal : $kind:ident $(($values:expr))?, $($field:ident).+;
        unit: $unit:expr, display: $display:expr, min: $min:expr, max: $max:expr,
        min_excluded: $min_excluded:literal, design: $design:tt, doc: $doc:literal; )*) => {
        /// A row `design.plant.NAME` for every plant parameter the design model uses, by
        /// [`gimbal_physics::PlantParam`].
        const MIRROR_ROWS: [Option<V>; PlantParam::ALL.len()] = [$(
            design_plant_rows!(@$design fmu_src::parameter_variable!($kind $(($values))?,
                concat!("design.plant.", $name), concat!("In the plant design model: ", $doc),
                unit: $unit, display: $display, min: $min, max: $max,
                get: |m: &ControllerFmu| m.ctl.params().design_plant.$($field).+,
                set: |m| m.ctl.params_mut().design_plant.$($field).+)),
        )*];
    };
    (@true $row:expr) => { Some($row) };
    (@false $row:expr) => { None };
}

gimbal_physics::drive_parameters!(design_plant_rows);

/// The design model's plant parameters, in declaration order.
const MIRROR: [V; fmu_src::count_present(&MIRROR_ROWS)] = fmu_src::present(&MIRROR_ROWS);

/// How many of [`MIRROR`] were published before the parameters added at the end.
const MIRRORED_FIRST: usize =
    fmu_src::count_present(MIRROR_ROWS.split_at(PlantParam::AmpMode as usize).0);

impl FmuModel for ControllerFmu {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn new() -> Self {
        Self::default()
    }

    fn initialize(&mut self) -> Result<(), String> {
        self.ctl.initialize()?;
        self.prepared = true;
        self.start = None;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        let start = *self.start.get_or_insert(time);
        let rate = self
            .ctl
            .params()
            .feedback
            .select(self.omega_meas, self.omega_gyro);
        self.ctl.step(start, time, step, self.rate_cmd, rate)
    }

    fn write_state(&self, out: &mut StateWriter) {
        let (x, integral, u, saturated, next) = self.ctl.state();
        out.f64s(&x);
        out.f64(integral);
        out.f64(u);
        out.bool(saturated);
        out.f64(next as f64);
        out.bool(self.start.is_some());
        out.f64(self.start.unwrap_or(0.0));
        out.bool(self.prepared);
    }

    fn read_state(&mut self, input: &mut StateReader<'_>) -> Result<(), StateError> {
        let mut x = [0.0; STATE_LEN];
        input.f64s(&mut x, "controller state")?;
        let integral = input.f64("integral")?;
        let u = input.f64("output")?;
        let saturated = input.bool("saturated")?;
        let next = input.f64("sample index")?;
        let started = input.bool("start flag")?;
        let start = input.f64("start time")?;
        self.prepared = input.bool("prepared flag")?;
        if self.prepared {
            self.ctl
                .initialize()
                .map_err(|_| StateError::Invalid("parameters"))?;
        }
        if !(next.is_finite() && next >= 0.0) {
            return Err(StateError::Invalid("sample index"));
        }
        self.ctl.set_state(x, integral, u, saturated, next as u64);
        self.start = started.then_some(start);
        Ok(())
    }
}

#[cfg(feature = "export")]
fmu_src::export_fmu!(ControllerFmu);

/// The controller the FMU runs with `settings` (names of its variable table and values, in
/// order), initialised: for importers that analyse the law in-process, such as the loop
/// margins of a study, without loading the FMU.
pub fn rate_controller(settings: &[(String, f64)]) -> Result<RateController, String> {
    let mut model = ControllerFmu::new();
    for (name, value) in settings {
        fmu_src::set_by_name(&mut model, name, *value)?;
    }
    model.ctl.initialize()?;
    Ok(model.ctl)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_model_description_matches_the_code() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/GimbalRateController.xml"
        );
        fmu_src::xml::check_committed::<ControllerFmu>(std::path::Path::new(path)).unwrap();
    }

    #[test]
    fn choices_read_and_write_as_integers_within_their_values() {
        // SAFETY: an all-NULL callback struct is valid (no logger: nothing is logged).
        let callbacks: fmu_src::fmi2::fmi2CallbackFunctions = unsafe { std::mem::zeroed() };
        let mut inst = fmu_src::instance::Instance::<ControllerFmu>::new(
            c"t".into(),
            "{g}",
            &callbacks,
            false,
        );
        let vr = |name: &str| {
            ControllerFmu::variables()
                .iter()
                .position(|v| v.name == name)
                .unwrap() as u32
        };
        inst.enter_initialization();
        for name in ["law", "classical.filterset", "design.model"] {
            assert_eq!(inst.get_integer(vr(name)).unwrap(), 1, "{name}");
        }
        inst.set_integer(vr("law"), 3).unwrap();
        assert_eq!(inst.get_integer(vr("law")).unwrap(), 3);
        let refused = inst.set_integer(vr("law"), 4).unwrap_err();
        assert!(refused.message.contains("law"), "{}", refused.message);
    }
}
