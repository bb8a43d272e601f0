//! The controller's parameters, declared once: their typed ids, their declarations and the
//! numeric access that the FMU's rows, the loop analysis of a study and the command line share.

use std::fmt;

use gimbal_physics::{AsNumber, ParamError, ParamKind, ParamSpec, PlantParam};

use crate::laws::{ControllerParams, RateController, MAX_DESIGN_ORDER};

/// Every controller parameter, declared once, in the order of the controller FMU's value
/// references (the design model's plant parameters, `design.plant.*`, are the plant's own
/// declaration; the FMU places them after `design.model`): `IDENT = "dotted.name": KIND, field
/// of ControllerParams; unit, display unit, bounds, documentation`.
///
/// The declaration is handed to `callback`, a macro of the caller's: this crate generates
/// [`ControllerParam`], [`CONTROLLER_PARAMETERS`] and [`ControllerParams::get`] /
/// [`ControllerParams::set`] from it, the controller FMU its parameter rows.
#[macro_export]
macro_rules! controller_parameters {
    ($callback:ident) => {
        $callback! {
            Law = "law": Choice($crate::Law::CHOICES), law;
                unit: None, display: None, min: None, max: None, min_excluded: false,
                doc: "Control law";
            Feedback = "feedback": Choice($crate::Feedback::CHOICES), feedback;
                unit: None, display: None, min: None, max: None, min_excluded: false,
                doc: "Measured rate the law feeds back";
            SampleTime = "sample_time": Real, sample_time;
                unit: Some("s"), display: Some("ms"), min: Some(0.0), max: None, min_excluded: false,
                doc: "DSP sample period (s)";
            OutputLimit = "output.limit": Real, output_limit;
                unit: Some("V"), display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "Saturation of u_cmd: the DSP's full-scale analog output (V)";
            RateToVolts = "classical.rate_to_volts": Real, rate_to_volts;
                unit: Some("V.s/rad"), display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "Rate-to-volts scaling, 1.5 V per 2.5 rad/s (V.s/rad)";
            Filterset = "classical.filterset": Choice($crate::Filterset::CHOICES), filterset;
                unit: None, display: None, min: None, max: None, min_excluded: false,
                doc: "Filterset of the classical law";
            LoopGain = "classical.loop_gain": Real, custom.loop_gain;
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "Rate-loop gain K of the custom set (1)";
            PiFreq = "classical.pi_freq": Real, custom.pi_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "PI corner (integral over proportional gain) of the custom set (Hz)";
            LeadZeroFreq = "classical.lead_zero_freq": Real, custom.lead_zero_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "Lead zero of the custom set (Hz)";
            LeadGainDb = "classical.lead_gain_db": Real, custom.lead_gain_db;
                unit: None, display: None, min: None, max: None, min_excluded: false,
                doc: "High-frequency gain of the lead of the custom set (dB)";
            Lowpass1Freq = "classical.lowpass1_freq": Real, custom.lowpass1_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "First low-pass cut-off of the custom set (Hz)";
            Lowpass1Order = "classical.lowpass1_order": Integer, custom.lowpass1_order;
                unit: None, display: None, min: Some(0.0), max: Some(2.0), min_excluded: false,
                doc: "First low-pass order of the custom set: 0 none, 1, 2";
            Lowpass2Freq = "classical.lowpass2_freq": Real, custom.lowpass2_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "Second low-pass cut-off of the custom set (Hz)";
            Lowpass2Order = "classical.lowpass2_order": Integer, custom.lowpass2_order;
                unit: None, display: None, min: Some(0.0), max: Some(2.0), min_excluded: false,
                doc: "Second low-pass order of the custom set: 0 none, 1, 2";
            LowpassDamping = "classical.lowpass_damping": Real, custom.lowpass_damping;
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "Damping ratio of 2nd-order low-passes of the custom set (1)";
            DesignModel = "design.model": Choice($crate::DesignModel::CHOICES), design_model;
                unit: None, display: None, min: None, max: None, min_excluded: false,
                doc: "Design model of the state-feedback laws";
            PolePlacementPole1 = "pole_placement.pole1_freq": Real, pp_poles_hz[0];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "First closed-loop pole, negative real; used when the design model has at least 1 states (Hz)";
            PolePlacementPole2 = "pole_placement.pole2_freq": Real, pp_poles_hz[1];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Second closed-loop pole, negative real; used when the design model has at least 2 states (Hz)";
            PolePlacementPole3 = "pole_placement.pole3_freq": Real, pp_poles_hz[2];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Third closed-loop pole, negative real; used when the design model has at least 3 states (Hz)";
            PolePlacementPole4 = "pole_placement.pole4_freq": Real, pp_poles_hz[3];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Fourth closed-loop pole, negative real; used when the design model has at least 4 states (Hz)";
            PolePlacementPole5 = "pole_placement.pole5_freq": Real, pp_poles_hz[4];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Fifth closed-loop pole, negative real; used when the design model has at least 5 states (Hz)";
            PolePlacementPole6 = "pole_placement.pole6_freq": Real, pp_poles_hz[5];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Sixth closed-loop pole, negative real; used when the design model has at least 6 states (Hz)";
            ObserverPole1 = "observer.pole1_freq": Real, observer_poles_hz[0];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "First observer pole of the design states, negative real (Hz)";
            ObserverPole2 = "observer.pole2_freq": Real, observer_poles_hz[1];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Second observer pole of the design states, negative real (Hz)";
            ObserverPole3 = "observer.pole3_freq": Real, observer_poles_hz[2];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Third observer pole of the design states, negative real (Hz)";
            ObserverPole4 = "observer.pole4_freq": Real, observer_poles_hz[3];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Fourth observer pole of the design states, negative real (Hz)";
            ObserverPole5 = "observer.pole5_freq": Real, observer_poles_hz[4];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Fifth observer pole of the design states, negative real (Hz)";
            ObserverPole6 = "observer.pole6_freq": Real, observer_poles_hz[5];
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Sixth observer pole of the design states, negative real (Hz)";
            DisturbancePole = "observer.disturbance_pole_freq": Real, disturbance_pole_hz;
                unit: Some("Hz"), display: None, min: None, max: None, min_excluded: false,
                doc: "Observer pole of the disturbance estimate, negative real (Hz)";
            EstimateDisturbance = "observer.estimate_disturbance": Boolean, estimate_disturbance;
                unit: None, display: None, min: None, max: None, min_excluded: false,
                doc: "Estimate and cancel a constant input disturbance (friction, bias): integral action the thesis's designs lack";
            LqrQ1 = "lqr.q1": Real, lqr_q[0];
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "LQR state weight on the first design state (1)";
            LqrQ2 = "lqr.q2": Real, lqr_q[1];
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "LQR state weight on the second design state (1)";
            LqrQ3 = "lqr.q3": Real, lqr_q[2];
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "LQR state weight on the third design state (1)";
            LqrQ4 = "lqr.q4": Real, lqr_q[3];
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "LQR state weight on the fourth design state (1)";
            LqrQ5 = "lqr.q5": Real, lqr_q[4];
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "LQR state weight on the fifth design state (1)";
            LqrQ6 = "lqr.q6": Real, lqr_q[5];
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "LQR state weight on the sixth design state (1)";
            LqrR = "lqr.r": Real, lqr_r;
                unit: None, display: None, min: Some(0.0), max: None, min_excluded: false,
                doc: "LQR input weight; 0 means the Frobenius norm of Q, the thesis's choice (1)";
        }
    };
}

macro_rules! declare_parameters {
    ($( $id:ident = $name:literal : $kind:ident $(($choices:expr))?, $($field:ident).+ $([$index:literal])?;
        unit: $unit:expr, display: $display:expr, min: $min:expr, max: $max:expr,
        min_excluded: $min_excluded:literal, doc: $doc:literal; )*) => {
        /// A controller parameter: the typed identity of one row of [`CONTROLLER_PARAMETERS`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum ControllerParam {
            $( #[doc = $doc] $id, )*
        }

        impl ControllerParam {
            /// Every parameter, in declaration order.
            pub const ALL: [ControllerParam; [$($name),*].len()] = [$(ControllerParam::$id),*];
        }

        /// Every controller parameter's declaration, in the order of [`ControllerParam::ALL`].
        pub static CONTROLLER_PARAMETERS: [ParamSpec<ControllerParam>; ControllerParam::ALL.len()] = [$(
            gimbal_physics::param_spec!(ControllerParam::$id, $name, ParamKind::$kind $(($choices))?;
                $unit, $display, $min, $max, $min_excluded, $doc),
        )*];

        impl ControllerParams {
            /// The value of `param` as a number (a choice as its value, a switch as 0 or 1).
            pub fn get(&self, param: ControllerParam) -> f64 {
                match param {
                    $( ControllerParam::$id => self.$($field).+ $([$index])?.to_number(), )*
                }
            }

            /// Set `param` from a number within its declaration (switches: non-zero is on);
            /// the error names the parameter and what it must be.
            pub fn set(
                &mut self,
                param: ControllerParam,
                value: f64,
            ) -> Result<(), ParamError<ControllerParam>> {
                param.spec().check(value)?;
                match param {
                    $( ControllerParam::$id => self.$($field).+ $([$index])? = AsNumber::from_number(value), )*
                }
                Ok(())
            }
        }
    };
}

controller_parameters!(declare_parameters);

impl ControllerParam {
    /// Its declaration.
    pub fn spec(self) -> &'static ParamSpec<ControllerParam> {
        &CONTROLLER_PARAMETERS[self as usize]
    }

    /// The dotted name (`classical.loop_gain`).
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// The parameter called `name`, if any.
    pub fn named(name: &str) -> Option<ControllerParam> {
        ParamSpec::find(&CONTROLLER_PARAMETERS, name)
    }

    /// The pole-placement poles, one per state of the largest design model.
    pub const POLE_PLACEMENT_POLES: [ControllerParam; MAX_DESIGN_ORDER] = {
        use ControllerParam::*;
        [
            PolePlacementPole1,
            PolePlacementPole2,
            PolePlacementPole3,
            PolePlacementPole4,
            PolePlacementPole5,
            PolePlacementPole6,
        ]
    };

    /// The observer poles of the design states.
    pub const OBSERVER_POLES: [ControllerParam; MAX_DESIGN_ORDER] = {
        use ControllerParam::*;
        [
            ObserverPole1,
            ObserverPole2,
            ObserverPole3,
            ObserverPole4,
            ObserverPole5,
            ObserverPole6,
        ]
    };

    /// The diagonal of the LQR state weight.
    pub const LQR_STATE_WEIGHTS: [ControllerParam; MAX_DESIGN_ORDER] = {
        use ControllerParam::*;
        [LqrQ1, LqrQ2, LqrQ3, LqrQ4, LqrQ5, LqrQ6]
    };
}

impl fmt::Display for ControllerParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The prefix of the design model's plant parameters among the controller's names.
pub const DESIGN_PLANT_PREFIX: &str = "design.plant.";

impl ControllerParams {
    /// Set the parameter the controller FMU calls `name`, its own or one of the design model's
    /// plant parameters (`design.plant.NAME`), from a number within its declaration.
    pub fn set_named(&mut self, name: &str, value: f64) -> Result<(), String> {
        if let Some(plant) = name.strip_prefix(DESIGN_PLANT_PREFIX) {
            let param = PlantParam::named(plant)
                .filter(|p| p.in_design_model())
                .ok_or_else(|| format!("{name} is no parameter of the design model"))?;
            param.spec().check(value).map_err(|e| e.to_string())?;
            self.design_plant.set(param, value);
            return Ok(());
        }
        let param = ControllerParam::named(name)
            .ok_or_else(|| format!("{name} is no parameter of the controller"))?;
        self.set(param, value).map_err(|e| e.to_string())
    }
}

impl RateController {
    /// The controller the FMU runs with `settings` (its parameters' names and values, in
    /// order), initialised: for importers that analyse the law in-process, such as the loop
    /// margins of a study, without loading the FMU.
    pub fn with_settings(settings: &[(String, f64)]) -> Result<RateController, String> {
        let mut params = ControllerParams::default();
        for (name, value) in settings {
            params.set_named(name, *value)?;
        }
        let mut controller = RateController::new(params);
        controller.initialize()?;
        Ok(controller)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_reads_back_what_was_set() {
        let mut params = ControllerParams::default();
        for (k, param) in ControllerParam::ALL.into_iter().enumerate() {
            let value = match param.spec().kind {
                ParamKind::Choice(values) => values.len() as f64,
                ParamKind::Boolean | ParamKind::Flag => 0.0,
                ParamKind::Integer => 2.0,
                ParamKind::Real => k as f64 + 0.5,
            };
            params.set(param, value).unwrap();
            assert_eq!(params.get(param), value, "{param}");
        }
    }

    #[test]
    fn a_value_outside_the_declaration_is_refused_by_name() {
        let mut params = ControllerParams::default();
        let e = params.set(ControllerParam::Law, 4.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter law = 4 must be 1 (classical) or 2 (pole_placement) or 3 (lqr)"
        );
        let e = params
            .set_named("classical.lowpass1_order", 3.0)
            .unwrap_err();
        assert!(
            e.contains("classical.lowpass1_order = 3 must be in [0, 2]"),
            "{e}"
        );
        let e = params
            .set_named("design.plant.friction.static", 1.0)
            .unwrap_err();
        assert!(e.contains("no parameter of the design model"), "{e}");
        assert!(params
            .set_named("gain.k1", 1.0)
            .unwrap_err()
            .contains("gain.k1"));
        assert_eq!(params, ControllerParams::default());
    }

    #[test]
    fn the_indexed_parameters_are_those_of_their_fields() {
        let mut params = ControllerParams::default();
        for (k, param) in ControllerParam::POLE_PLACEMENT_POLES
            .into_iter()
            .enumerate()
        {
            params.set(param, -(k as f64) - 1.0).unwrap();
        }
        for (k, param) in ControllerParam::OBSERVER_POLES.into_iter().enumerate() {
            params.set(param, -(k as f64) - 100.0).unwrap();
        }
        for (k, param) in ControllerParam::LQR_STATE_WEIGHTS.into_iter().enumerate() {
            params.set(param, k as f64 + 0.25).unwrap();
        }
        assert_eq!(params.pp_poles_hz, [-1.0, -2.0, -3.0, -4.0, -5.0, -6.0]);
        assert_eq!(
            params.observer_poles_hz,
            [-100.0, -101.0, -102.0, -103.0, -104.0, -105.0]
        );
        assert_eq!(params.lqr_q, [0.25, 1.25, 2.25, 3.25, 4.25, 5.25]);
    }

    #[test]
    fn the_design_models_plant_parameters_are_set_by_their_mirrored_names() {
        let mut params = ControllerParams::default();
        params.set_named("design.plant.load.inertia", 0.5).unwrap();
        assert_eq!(params.design_plant.get(PlantParam::LoadInertia), 0.5);
    }
}
