//! `GimbalAzimuthPlant`: the thesis's azimuth drive (Chapter 2) as an FMI 2.0 co-simulation
//! FMU. This crate only binds [`gimbal_physics::Drive`] to a variable table; the export layer
//! (`fmu-src`) does everything FMI.

mod variables;

use fmu_src::state::{StateError, StateReader, StateWriter};
use fmu_src::{DefaultExperiment, EventUpdate, FmuModel, ModelInfo, Variable};
use gimbal_physics::{Drive, DriveOutputs, Motion, Relations, N_STATES};

/// The plant model behind the FMU: the drive, the inputs the master set, and the drive's
/// outputs for them (updated by the export layer before a read when anything changed).
#[derive(Clone, Debug, Default)]
pub struct PlantFmu {
    drive: Drive,
    /// Analog command from the DSP (V).
    u_cmd: f64,
    /// External torque on the load (N·m).
    tau_ext: f64,
    /// Inertial rate of the base (rad/s).
    omega_base: f64,
    /// The drive's signals for the present inputs and state (SI units).
    outputs: DriveOutputs,
    /// Whether `initialize` prepared the drive (restored with a serialized state).
    prepared: bool,
    /// Whether an external integrator integrates the drive (Model Exchange): the base rate
    /// then follows its input (restored with a serialized state).
    continuous: bool,
}

impl PlantFmu {
    /// Under an external integrator the base rate is the input's, not a state ramped over a
    /// step (see [`Drive::follow_base_rate`]).
    fn follow_base_under_integrator(&mut self) {
        if self.continuous {
            self.drive.follow_base_rate(self.omega_base);
        }
    }

    /// The time derivative of continuous state `k` for the present inputs (SI units).
    fn derivative(&self, k: usize) -> f64 {
        self.drive
            .continuous_derivative(k, self.u_cmd, self.tau_ext)
    }

    /// Event indicator `k` for the present inputs; 1 (no event) before initialisation.
    fn indicator(&self, k: usize) -> f64 {
        self.drive
            .event_indicators(self.u_cmd, self.tau_ext)
            .map_or(1.0, |z| z[k])
    }
}

static INFO: ModelInfo = ModelInfo {
    model_name: "GimbalAzimuthPlant",
    model_identifier: "GimbalAzimuthPlant",
    description: "Azimuth drive of a two-axis gimbal: servo amplifier with bus saturation, \
                  brushless torque motor with back-EMF, optional drive/structure compliance, \
                  stick-slip friction, load inertia on a base that may rotate, encoder rate \
                  filter and a rate gyro on the load (physics-based \
                  model of Chapter 2 of 'Modeling of a Gimbal Azimuth Drive and Simulation of \
                  Control Techniques', UNM 2010).",
    version: env!("CARGO_PKG_VERSION"),
    author: "gimbal-fmi project",
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 10.0,
        tolerance: 1e-6,
        step_size: 1e-3,
    },
    documentation_html: include_str!("documentation.html"),
    // 1 until the base-motion port, which added the base acceleration and the base-rate and
    // gyro inputs to the payload; 2 until Model Exchange added its flag; 3 until the frozen
    // amplifier region and play contact; 4 since.
    state_version: 4,
    model_exchange: true,
    // A step stops at the load's first stick or slip inside it (Drive::step_on_base_to_switch).
    early_return: true,
};

impl FmuModel for PlantFmu {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        &variables::VARIABLES
    }

    fn new() -> Self {
        Self::default()
    }

    fn initialize(&mut self) -> Result<(), String> {
        self.drive.prepare().map_err(|e| e.to_string())?;
        self.drive.start_moving();
        self.drive.set_base_rate(self.omega_base);
        self.prepared = true;
        Ok(())
    }

    fn start_continuous_time(&mut self) -> Result<(), String> {
        self.drive.continuous_time_support().map_err(|param| {
            format!(
                "{} is not 0: it is discrete (encoder counts or a delay line) and has no \
                 continuous-time form; set it to 0 or run the FMU as co-simulation",
                param.name()
            )
        })?;
        self.drive.freeze_relations(self.u_cmd);
        self.continuous = true;
        self.follow_base_under_integrator();
        Ok(())
    }

    fn event_update(&mut self, _time: f64) -> Result<EventUpdate, String> {
        self.follow_base_under_integrator();
        let states_changed = self
            .drive
            .update_mode(self.u_cmd, self.tau_ext)
            .map_err(|e| e.to_string())?;
        Ok(EventUpdate {
            states_changed,
            next_event_time: None,
        })
    }

    fn do_step(&mut self, _time: f64, step: f64) -> Result<(), String> {
        self.drive
            .step_on_base(self.u_cmd, self.tau_ext, self.omega_base, step)
            .map_err(|e| e.to_string())
    }

    fn step_to_event(&mut self, _time: f64, step: f64) -> Result<f64, String> {
        self.drive
            .step_on_base_to_switch(self.u_cmd, self.tau_ext, self.omega_base, step)
            .map_err(|e| e.to_string())
    }

    fn update_outputs(&mut self) {
        self.follow_base_under_integrator();
        self.outputs = self.drive.outputs(self.u_cmd, self.tau_ext);
    }

    fn write_state(&self, out: &mut StateWriter) {
        let (x, motion, base_accel) = self.drive.state();
        out.f64s(&x);
        out.u8(motion.code());
        out.f64(base_accel);
        out.bool(self.prepared);
        out.bool(self.continuous);
        out.u8(self.drive.relations().map_or(u8::MAX, Relations::code));
        let (elapsed, encoder_angle, samples) = self.drive.measurement_memory();
        out.f64(elapsed);
        out.f64(encoder_angle);
        out.i32(samples.len() as i32);
        for (t, v) in samples {
            out.f64(t);
            out.f64(v);
        }
    }

    fn read_state(&mut self, input: &mut StateReader<'_>) -> Result<(), StateError> {
        let mut x = [0.0; N_STATES];
        input.f64s(&mut x, "drive state")?;
        let motion = Motion::from_code(input.u8("friction mode")?)
            .ok_or(StateError::Invalid("friction mode"))?;
        let base_accel = input.f64("base acceleration")?;
        self.prepared = input.bool("prepared flag")?;
        self.continuous = input.bool("Model Exchange flag")?;
        let relations = match input.u8("frozen relations")? {
            u8::MAX => None,
            code => {
                Some(Relations::from_code(code).ok_or(StateError::Invalid("frozen relations"))?)
            }
        };
        if self.prepared {
            self.drive
                .prepare()
                .map_err(|_| StateError::Invalid("parameters"))?;
        }
        self.drive.set_state(x, motion, base_accel);
        self.drive.set_relations(relations);
        let elapsed = input.f64("elapsed time")?;
        let encoder_angle = input.f64("encoder angle")?;
        let count = input.i32("delay history length")?;
        if count < 0 || count as usize > input.remaining() / 16 {
            return Err(StateError::Invalid("delay history length"));
        }
        let mut samples = Vec::with_capacity(count as usize);
        for _ in 0..count {
            samples.push((input.f64("delay history")?, input.f64("delay history")?));
        }
        self.drive
            .set_measurement_memory(elapsed, encoder_angle, &samples);
        Ok(())
    }
}

fmu_src::export_fmu!(PlantFmu);
fmu_src::export_fmu3!(PlantFmu);

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed modelDescription must be what the code generates.
    #[test]
    fn committed_model_description_matches_the_code() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/GimbalAzimuthPlant.xml"
        );
        fmu_src::xml::check_committed::<PlantFmu>(std::path::Path::new(path)).unwrap();
    }

    /// The committed FMI 3.0 modelDescription must be what the code generates.
    #[test]
    fn committed_fmi3_model_description_matches_the_code() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/fmi3/GimbalAzimuthPlant.xml"
        );
        fmu_src::xml3::check_committed::<PlantFmu>(std::path::Path::new(path)).unwrap();
    }

    fn instance() -> fmu_src::instance::Instance<PlantFmu> {
        // SAFETY: an all-NULL callback struct is valid (no logger: nothing is logged).
        let callbacks: fmu_src::fmi2::fmi2CallbackFunctions = unsafe { std::mem::zeroed() };
        let guid: &'static str = Box::leak(fmu_src::xml::guid::<PlantFmu>().into_boxed_str());
        fmu_src::instance::Instance::new(c"test".into(), guid, &callbacks, false)
    }

    fn vr(name: &str) -> u32 {
        PlantFmu::variables()
            .iter()
            .position(|v| v.name == name)
            .unwrap() as u32
    }

    fn run(inst: &mut fmu_src::instance::Instance<PlantFmu>, steps: usize) -> Vec<f64> {
        let mut out = Vec::new();
        for _ in 0..steps {
            let t = inst.time();
            inst.set_real(vr("u_cmd"), 0.5 * (7.0 * t).sin() + 0.05)
                .unwrap();
            inst.do_step(t, 1e-3).unwrap();
            out.extend(
                ["theta", "omega", "omega_meas", "friction_torque"]
                    .map(|n| inst.get_real(vr(n)).unwrap()),
            );
        }
        out
    }

    #[test]
    fn snapshots_and_serialized_states_rerun_bit_identically() {
        let mut inst = instance();
        inst.set_boolean(vr("compliance.enabled"), true).unwrap();
        inst.set_real(vr("motor.inductance"), 6.197e-3).unwrap();
        inst.setup_experiment(0.0, None).unwrap();
        inst.enter_initialization();
        inst.exit_initialization().unwrap();
        run(&mut inst, 700);
        let snapshot = inst.snapshot();
        let bytes = inst.serialize(&snapshot);
        let first = run(&mut inst, 1500);
        inst.restore(&snapshot);
        assert_eq!(first, run(&mut inst, 1500));
        let mut fresh = instance();
        let decoded = fresh.deserialize(&bytes).expect("own state");
        fresh.restore(&decoded);
        assert_eq!(first, run(&mut fresh, 1500));
        let mut corrupted = bytes.clone();
        corrupted[40] ^= 1;
        assert!(fresh.deserialize(&corrupted).is_err());
        assert!(fresh.deserialize(&bytes[..bytes.len() - 1]).is_err());
    }

    #[test]
    fn a_state_of_the_previous_payload_version_is_refused_by_name() {
        let mut inst = instance();
        inst.setup_experiment(0.0, None).unwrap();
        inst.enter_initialization();
        inst.exit_initialization().unwrap();
        run(&mut inst, 10);
        let bytes = inst.serialize(&inst.snapshot());
        // The same envelope with the state version of the payload before Model Exchange:
        // magic, format version, GUID, then the state version, and the checksum recomputed.
        let guid_len = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
        let at = 8 + guid_len;
        assert_eq!(
            u16::from_le_bytes([bytes[at], bytes[at + 1]]),
            INFO.state_version
        );
        let mut old = bytes.clone();
        old[at..at + 2].copy_from_slice(&2u16.to_le_bytes());
        let body = old.len() - 4;
        let crc = crc32fast::hash(&old[..body]);
        old[body..].copy_from_slice(&crc.to_le_bytes());
        let e = instance().deserialize(&old).err().expect("refused");
        assert_eq!(
            e,
            fmu_src::state::StateError::StateVersion {
                found: 2,
                reads: INFO.state_version
            }
        );
        assert!(
            e.to_string().contains("version 2 of this model's state"),
            "{e}"
        );
    }

    #[test]
    fn cached_outputs_always_match_a_fresh_evaluation() {
        let mut inst = instance();
        inst.setup_experiment(0.0, None).unwrap();
        inst.enter_initialization();
        inst.exit_initialization().unwrap();
        let outputs = [
            "theta",
            "omega",
            "omega_meas",
            "alpha",
            "current",
            "v_motor",
            "omega_inertial",
            "omega_gyro",
            "tau_base",
        ];
        for k in 0..400 {
            let t = inst.time();
            inst.set_real(vr("u_cmd"), 1.2 * (9.0 * t).sin()).unwrap();
            if k % 3 == 0 {
                inst.set_real(vr("tau_ext"), 0.1 * (k % 5) as f64).unwrap();
                inst.set_real(vr("omega_base"), 0.05 * (k % 7) as f64)
                    .unwrap();
            }
            let read: Vec<f64> = outputs.map(|n| inst.get_real(vr(n)).unwrap()).to_vec();
            let fresh = inst.snapshot();
            let model = fresh.model();
            let d = model.drive.outputs(model.u_cmd, model.tau_ext);
            let expected = [
                d.theta,
                d.omega,
                d.omega_meas,
                d.alpha,
                d.current,
                d.v_motor,
                d.omega_inertial,
                d.omega_gyro,
                d.tau_base,
            ];
            assert_eq!(
                read, expected,
                "step {k}: the feedthrough of a new input is seen"
            );
            inst.do_step(t, 1e-3).unwrap();
        }
    }

    #[test]
    fn every_variable_has_a_description_and_reals_have_units() {
        for var in PlantFmu::variables() {
            assert!(!var.description.is_empty(), "{}", var.name);
            if let fmu_src::Accessor::Real { unit, .. } = var.accessor {
                let dimensionless = var.description.contains("(1)");
                // An indicator is a torque margin while stuck and a rate while sliding, an angle
                // while free in the play and a rate while pushing: its description gives the
                // units in parentheses.
                let by_mode = matches!(var.role, fmu_src::Role::EventIndicator)
                    && var.description.contains(" (")
                    && var.description.ends_with(')');
                assert!(
                    unit.is_some() || dimensionless || by_mode,
                    "{} has no unit",
                    var.name
                );
            }
        }
    }

    #[test]
    fn each_derivative_is_named_der_of_its_state() {
        let states = fmu_src::instance::rows::<PlantFmu>(fmu_src::instance::Kind::State);
        let derivatives = fmu_src::instance::rows::<PlantFmu>(fmu_src::instance::Kind::Derivative);
        let mut n = 0;
        for (state, derivative) in states.zip(derivatives) {
            assert_eq!(derivative.name, format!("der({})", state.name));
            n += 1;
        }
        assert_eq!(n, gimbal_physics::N_CONTINUOUS_STATES);
    }
}
