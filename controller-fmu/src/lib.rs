//! `GimbalRateController`: the DSP's rate loop (thesis Chapter 3) as an FMI 2.0 co-simulation
//! FMU. This crate only binds [`gimbal_controller::RateController`] to a variable table.

use fmu_src::state::{StateError, StateReader, StateWriter};
use fmu_src::{Causality, DefaultExperiment, EventUpdate, FmuModel, ModelInfo, Variable};
use gimbal_controller::{ControllerParam, RateController, STATE_LEN};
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

impl ControllerFmu {
    /// The measured rate the chosen feedback uses (rad/s).
    fn fed_back_rate(&self) -> f64 {
        self.ctl
            .params()
            .feedback
            .select(self.omega_meas, self.omega_gyro)
    }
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
    model_exchange: true,
    early_return: false,
};

type V = Variable<ControllerFmu>;
use Causality::{CalculatedParameter as Calculated, Input, Output};

macro_rules! gain {
    ($name:literal, $desc:literal, $field:ident, $i:literal) => {
        V::real($name, Calculated, $desc, |m| m.ctl.gains().$field[$i])
    };
}

/// Every variable of the controller FMU: the signals, the controller's declared parameters
/// with the design model's plant parameters (`design.plant.*`, generated from the plant's one
/// declaration) after `design.model`, then the gains computed at initialisation. The plant
/// parameters added since the first publication come last, so that every earlier value
/// reference stays what it was.
static VARIABLES: [V; SIGNALS.len() + PARAMETERS.len() + MIRROR.len() + CALCULATED.len()] = {
    let (mirror_first, mirror_added) = MIRROR.split_at(MIRRORED_FIRST);
    let (params_first, params_after) =
        PARAMETERS.split_at(ControllerParam::PolePlacementPole1 as usize);
    fmu_src::table(&[
        &SIGNALS,
        params_first,
        mirror_first,
        params_after,
        &CALCULATED,
        mirror_added,
    ])
};

/// The inputs and outputs.
const SIGNALS: [V; 6] = [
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
];

macro_rules! parameter_rows {
    ($( $id:ident = $name:literal : $kind:ident $(($values:expr))?, $($field:ident).+ $([$index:literal])?;
        unit: $unit:expr, display: $display:expr, min: $min:expr, max: $max:expr,
        min_excluded: $min_excluded:literal, doc: $doc:literal; )*) => {
        /// A row for every controller parameter, by [`ControllerParam`].
        const PARAMETERS: [V; ControllerParam::ALL.len()] = [$(
            fmu_src::parameter_variable!($kind $(($values))?, $name, $doc,
                unit: $unit, display: $display, min: $min, max: $max,
                get: |m: &ControllerFmu| m.ctl.params().$($field).+ $([$index])?,
                set: |m| m.ctl.params_mut().$($field).+ $([$index])?),
        )*];
    };
}

gimbal_controller::controller_parameters!(parameter_rows);

/// The gains the design computes at initialisation.
const CALCULATED: [V; 15] = [
    V::integer(
        "design.order",
        Calculated,
        "Number of states of the design model, computed at initialisation",
        |m| m.ctl.gains().order as i32,
    ),
    gain!(
        "gain.k1",
        "State-feedback gain on the first design state, computed at initialisation (1)",
        k,
        0
    ),
    gain!(
        "gain.k2",
        "State-feedback gain on the second design state, computed at initialisation (1)",
        k,
        1
    ),
    gain!(
        "gain.k3",
        "State-feedback gain on the third design state, computed at initialisation (1)",
        k,
        2
    ),
    gain!(
        "gain.k4",
        "State-feedback gain on the fourth design state, computed at initialisation (1)",
        k,
        3
    ),
    gain!(
        "gain.k5",
        "State-feedback gain on the fifth design state, computed at initialisation (1)",
        k,
        4
    ),
    gain!(
        "gain.k6",
        "State-feedback gain on the sixth design state, computed at initialisation (1)",
        k,
        5
    ),
    gain!(
        "gain.l1",
        "Discrete observer gain entry 1: the design states, then the disturbance estimate (1)",
        l,
        0
    ),
    gain!(
        "gain.l2",
        "Discrete observer gain entry 2: the design states, then the disturbance estimate (1)",
        l,
        1
    ),
    gain!(
        "gain.l3",
        "Discrete observer gain entry 3: the design states, then the disturbance estimate (1)",
        l,
        2
    ),
    gain!(
        "gain.l4",
        "Discrete observer gain entry 4: the design states, then the disturbance estimate (1)",
        l,
        3
    ),
    gain!(
        "gain.l5",
        "Discrete observer gain entry 5: the design states, then the disturbance estimate (1)",
        l,
        4
    ),
    gain!(
        "gain.l6",
        "Discrete observer gain entry 6: the design states, then the disturbance estimate (1)",
        l,
        5
    ),
    gain!(
        "gain.l7",
        "Discrete observer gain entry 7: the design states, then the disturbance estimate (1)",
        l,
        6
    ),
    V::real(
        "gain.n",
        Calculated,
        "Reference scaling H_k(0)^-1 of the state-feedback laws (1)",
        |m| m.ctl.gains().n_ref,
    ),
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
        let rate = self.fed_back_rate();
        self.ctl.step(start, time, step, self.rate_cmd, rate)
    }

    /// Under an external integrator the controller is its sample instants as time events: the
    /// first at the first event (the end of initialisation), each naming the next.
    fn event_update(&mut self, time: f64) -> Result<EventUpdate, String> {
        let start = *self.start.get_or_insert(time);
        let rate = self.fed_back_rate();
        let next = self.ctl.sample_at(start, time, self.rate_cmd, rate)?;
        Ok(EventUpdate {
            states_changed: false,
            next_event_time: Some(next),
        })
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
fmu_src::export_fmu3!(ControllerFmu);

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

    /// The committed FMI 3.0 modelDescription must be what the code generates.
    #[test]
    fn committed_fmi3_model_description_matches_the_code() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/fmi3/GimbalRateController.xml"
        );
        fmu_src::xml3::check_committed::<ControllerFmu>(std::path::Path::new(path)).unwrap();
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
