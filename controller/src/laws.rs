//! The controller: parameters, the design done at initialisation, and the sampled runtime.

use std::f64::consts::TAU;

use control_design::{
    c2d, lqr, observer_gain, place, reference_gain, Complex, DMatrix, DVector, Discretization,
    StateSpace, TransferFunction,
};
use gimbal_physics::{AsNumber, DriveParams, LinearDrive, ParamKind, PlantParam, RateSensor};

use crate::params::{ControllerParam, DESIGN_PLANT_PREFIX};
use nalgebra::{SMatrix, SVector};

/// Largest filter order of the classical law (lead 1 + two 2nd-order low-passes).
const MAX_FILTER_ORDER: usize = 5;
/// Largest state-feedback design model: the plant's rate loop with winding inductance and
/// compliance has six states (three at the defaults, as the thesis's published model).
pub const MAX_DESIGN_ORDER: usize = 6;
const N: usize = MAX_DESIGN_ORDER;
/// Largest observer: the design states and an input-disturbance estimate.
const NO: usize = N + 1;
/// Samples one step may run: a longer communication step is refused rather than left to run
/// for hours.
const MAX_SAMPLES_PER_STEP: f64 = 1e8;
/// Length of the controller's state vector (filter or observer state).
pub const STATE_LEN: usize = NO;

/// Which control law runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// PI, lead and low-pass filterset on the rate error (thesis §3.3).
    Classical = 1,
    /// Observer-based state feedback, gains by pole placement (thesis §3.4).
    PolePlacement = 2,
    /// Observer-based state feedback, gains by LQR (thesis §3.4).
    Lqr = 3,
}

/// Which classical filterset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filterset {
    /// Table 3.1 "gimbal" (the real DSP's): K 5.
    Gimbal = 1,
    /// Table 3.1 "model" (tuned on the model): K 9.
    Model = 2,
    /// The `classical.*` parameters as set.
    Custom = 3,
}

/// Which linear model the state-feedback gains and the observer are designed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DesignModel {
    /// The plant FMU's own linearisation at its default parameters (friction reduced to its
    /// viscous part), u_cmd → omega_meas: states omega, encoder error, omega_meas.
    Plant = 1,
    /// The thesis's published 3-state rate-loop model (§3.4), for reproduction.
    ThesisLinear = 2,
}

/// Which measured rate the loop feeds back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedback {
    /// The encoder's rate `omega_meas`, relative to the base (the thesis's loop).
    Encoder = 1,
    /// The rate gyro on the load, `omega_gyro`: its rate in space, so the loop also holds the
    /// load still against the base's motion.
    Gyro = 2,
}

impl Feedback {
    /// The plant's sensor of this rate.
    pub fn sensor(self) -> RateSensor {
        match self {
            Feedback::Encoder => RateSensor::Encoder,
            Feedback::Gyro => RateSensor::Gyro,
        }
    }

    /// Of the two measured rates (rad/s), the one fed back.
    pub fn select(self, omega_meas: f64, omega_gyro: f64) -> f64 {
        match self {
            Feedback::Encoder => omega_meas,
            Feedback::Gyro => omega_gyro,
        }
    }
}

/// `choices!(Type, [(Variant, "name", "description"), ...], aliases [("alias", Variant), ...])`:
/// a controller choice's one vocabulary. The names and descriptions, in value order from 1, are
/// what the FMU documents; [`Law::parse`] and its kin read every spelling a user types.
macro_rules! choices {
    ($t:ty, [$(($v:ident, $name:literal, $desc:literal)),+ $(,)?], aliases [$(($alias:literal, $av:ident)),* $(,)?]) => {
        impl $t {
            /// Every value's name and description, in value order from 1 (the FMU's Integer
            /// values and their documentation).
            pub const CHOICES: &'static [(&'static str, &'static str)] = &[$(($name, $desc)),+];

            /// From the FMU's Integer value (1-based); `None` if out of range.
            pub fn from_i32(v: i32) -> Option<Self> {
                [$(<$t>::$v),+].into_iter().find(|x| *x as i32 == v)
            }

            /// The one name the project reports it by (the FMU's).
            pub fn name(self) -> &'static str {
                Self::CHOICES[self as usize - 1].0
            }

            /// From what a user types: a name in any case with `-`, `_` or a space between its
            /// words, an alias, or the Integer value.
            pub fn parse(text: &str) -> Option<Self> {
                let key = text.trim().to_ascii_lowercase().replace(['-', ' '], "_");
                if let Ok(v) = key.parse::<i32>() {
                    return Self::from_i32(v);
                }
                let aliases: &[(&str, Self)] = &[$(($alias, <$t>::$av)),*];
                [$(<$t>::$v),+]
                    .into_iter()
                    .find(|x| x.name() == key)
                    .or_else(|| aliases.iter().find(|(a, _)| *a == key).map(|(_, x)| *x))
            }

            /// The spellings [`Self::parse`] reads, for error messages.
            pub fn spellings() -> String {
                spellings(Self::CHOICES)
            }
        }

        impl From<$t> for i32 {
            fn from(value: $t) -> i32 {
                value as i32
            }
        }

        impl TryFrom<i32> for $t {
            /// The number no value stands for.
            type Error = i32;

            fn try_from(value: i32) -> Result<Self, i32> {
                Self::from_i32(value).ok_or(value)
            }
        }

        /// The value as its number; a number no value stands for reads as the first value
        /// (the declaration's check comes first, see [`ControllerParams::set`]).
        impl AsNumber for $t {
            fn to_number(self) -> f64 {
                self as i32 as f64
            }
            fn from_number(value: f64) -> Self {
                Self::from_i32(value.round() as i32).unwrap_or([$(<$t>::$v),+][0])
            }
        }
    };
}
choices!(Law, [
    (Classical, "classical", "PI, lead and low-pass filterset on the rate error (thesis 3.3)"),
    (PolePlacement, "pole_placement", "observer-based state feedback, gains by pole placement (thesis 3.4)"),
    (Lqr, "lqr", "observer-based state feedback, gains by LQR (thesis 3.4)"),
], aliases [("place", PolePlacement), ("poleplacement", PolePlacement), ("pp", PolePlacement)]);
choices!(Filterset, [
    (Gimbal, "gimbal", "Table 3.1 'gimbal' set with K = 5"),
    (Model, "model", "Table 3.1 'model' set with K = 9"),
    (Custom, "custom", "the classical.* parameters"),
], aliases []);
choices!(DesignModel, [
    (Plant, "plant", "the plant FMU's own linearisation at its default parameters"),
    (ThesisLinear, "thesis_linear", "the thesis's published 3-state rate-loop model"),
], aliases [("thesis", ThesisLinear), ("thesislinear", ThesisLinear)]);
choices!(Feedback, [
    (Encoder, "encoder", "the encoder's rate omega_meas, relative to the base"),
    (Gyro, "gyro", "the gyro's rate omega_gyro, the load's rate in space"),
], aliases []);

/// The value (1-based) of the controller choice called `name` (`law`, `feedback`,
/// `classical.filterset`, `design.model`, a plant choice of the design model) that `text`
/// spells, or `None` when `name` is not a choice; an error lists the spellings when `text` is
/// none of them.
pub fn choice_value(name: &str, text: &str) -> Option<Result<i32, String>> {
    fn read<T: Into<i32>>(
        parse: fn(&str) -> Option<T>,
        text: &str,
        all: String,
        name: &str,
    ) -> Result<i32, String> {
        parse(text)
            .map(Into::into)
            .ok_or_else(|| format!("{name} = {text:?} is none of {all}"))
    }
    let Some(param) = ControllerParam::named(name) else {
        return plant_choice_value(name, text);
    };
    Some(match param {
        ControllerParam::Law => read(Law::parse, text, Law::spellings(), name),
        ControllerParam::Feedback => read(Feedback::parse, text, Feedback::spellings(), name),
        ControllerParam::Filterset => read(Filterset::parse, text, Filterset::spellings(), name),
        ControllerParam::DesignModel => {
            read(DesignModel::parse, text, DesignModel::spellings(), name)
        }
        _ => return None,
    })
}

/// The value of the plant parameter's choice called `name` (`amp.mode`, or as the design
/// model mirrors it, `design.plant.amp.mode`) that `text` spells, or `None` when `name` is no
/// plant choice.
fn plant_choice_value(name: &str, text: &str) -> Option<Result<i32, String>> {
    let param = PlantParam::named(name.strip_prefix(DESIGN_PLANT_PREFIX).unwrap_or(name))?;
    let ParamKind::Choice(values) = param.kind() else {
        return None;
    };
    Some(
        param
            .choice_named(text)
            .ok_or_else(|| format!("{name} = {text:?} is none of {}", spellings(values))),
    )
}

/// A choice's values as a user may spell them, for error messages: `voltage (1), current (2)`.
fn spellings(values: &[(&str, &str)]) -> String {
    let all: Vec<String> = values
        .iter()
        .enumerate()
        .map(|(i, (value, _))| format!("{value} ({})", i + 1))
        .collect();
    all.join(", ")
}

/// A discrete model of the sampled plant `g`'s sample time.
fn discrete_like(
    g: &StateSpace,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
) -> StateSpace {
    StateSpace {
        a,
        b,
        c,
        d,
        dt: g.dt,
    }
}

/// The classical law (`filter`, integral gain `ki` per sample, `gain`) on the sampled plant
/// `g`: the loop broken at the plant input, and closed.
fn classical_loop(
    g: &StateSpace,
    filter: &Discrete<MAX_FILTER_ORDER>,
    ki: f64,
    gain: f64,
) -> Result<(StateSpace, StateSpace), String> {
    // States: the filter's, then the integral before this sample's increment.
    let nf = MAX_FILTER_ORDER;
    let mut a = DMatrix::zeros(nf + 1, nf + 1);
    let mut c = DMatrix::zeros(1, nf + 1);
    for j in 0..nf {
        for i in 0..nf {
            a[(i, j)] = filter.a[(i, j)];
        }
        a[(nf, j)] = ki * filter.c[(0, j)];
        c[(0, j)] = gain * (1.0 + ki) * filter.c[(0, j)];
    }
    a[(nf, nf)] = 1.0;
    c[(0, nf)] = gain;
    let mut b = DMatrix::zeros(nf + 1, 1);
    for i in 0..nf {
        b[(i, 0)] = filter.b[i];
    }
    b[(nf, 0)] = ki * filter.d;
    let d = DMatrix::from_element(1, 1, gain * (1.0 + ki) * filter.d);
    let loop_transfer = discrete_like(g, a, b, c, d).series(g);
    let closed_loop = loop_transfer
        .unity_feedback()
        .map_err(|e| format!("closed loop: {e}"))?;
    Ok((loop_transfer, closed_loop))
}

/// The observer-based state feedback (the predictor observer's `Ad − Ld C`, `Bd` and `Ld`; the
/// gain `k`; the reference scaling `n_ref`) on the sampled plant `g`: the loop broken at the
/// plant input, and closed.
fn state_feedback_loop(
    g: &StateSpace,
    (observer, bd, ld): (&SMatrix<f64, NO, NO>, &SVector<f64, NO>, &SVector<f64, NO>),
    k: &SMatrix<f64, 1, NO>,
    n_ref: f64,
) -> (StateSpace, StateSpace) {
    // States: the plant's, then the observer's. The observer hears the controller's own
    // command and the plant's measured rate, as in `sample`.
    let np = g.order();
    let n = np + NO;
    let observer = DMatrix::from_fn(NO, NO, |i, j| observer[(i, j)]);
    let bd = DMatrix::from_fn(NO, 1, |i, _| bd[i]);
    let ld = DMatrix::from_fn(NO, 1, |i, _| ld[i]);
    let k = DMatrix::from_fn(1, NO, |_, j| k[(0, j)]);
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (np, np)).copy_from(&g.a);
    a.view_mut((np, 0), (NO, np)).copy_from(&(&ld * &g.c));
    a.view_mut((np, np), (NO, NO))
        .copy_from(&(&observer - &bd * &k));
    // Broken at the plant input: the test signal drives the plant alone (the observer keeps
    // its own u), and the loop returns K x̂ = −u.
    let mut b_plant = DMatrix::zeros(n, 1);
    b_plant.view_mut((0, 0), (np, 1)).copy_from(&g.b);
    let mut c = DMatrix::zeros(1, n);
    c.view_mut((0, np), (1, NO)).copy_from(&k);
    let loop_transfer = discrete_like(g, a.clone(), b_plant.clone(), c, DMatrix::zeros(1, 1));
    // Closed: u = n r − K x̂ drives the plant and the observer alike.
    let mut a_closed = a;
    a_closed
        .view_mut((0, np), (np, NO))
        .copy_from(&(-(&g.b * &k)));
    let mut b_ref = b_plant;
    b_ref.view_mut((np, 0), (NO, 1)).copy_from(&bd);
    let mut c_closed = DMatrix::zeros(1, n);
    c_closed.view_mut((0, 0), (1, np)).copy_from(&g.c);
    let closed_loop = discrete_like(g, a_closed, b_ref * n_ref, c_closed, DMatrix::zeros(1, 1));
    (loop_transfer, closed_loop)
}

/// The classical filterset: `u = g (f + ω_pi ∫ f)`, `f = lead · LPF1 · LPF2 · e`, `g = K · rate-to-volts`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassicalParams {
    /// Rate-loop gain K (dimensionless).
    pub loop_gain: f64,
    /// PI corner: the integral gain over the proportional gain (Hz).
    pub pi_freq: f64,
    /// Lead zero (Hz).
    pub lead_zero_freq: f64,
    /// High-frequency gain of the lead (dB); its pole sits this much above the zero.
    pub lead_gain_db: f64,
    /// First low-pass cut-off (Hz).
    pub lowpass1_freq: f64,
    /// First low-pass order (0 = none, 1, 2).
    pub lowpass1_order: i32,
    /// Second low-pass cut-off (Hz).
    pub lowpass2_freq: f64,
    /// Second low-pass order (0 = none, 1, 2).
    pub lowpass2_order: i32,
    /// Damping of the 2nd-order low-passes (dimensionless).
    pub lowpass_damping: f64,
}

/// The thesis's filtersets (Table 3.1) with the loop gains of Table 3.3.
pub struct ClassicalPreset;

impl ClassicalPreset {
    /// "gimbal": PI 0.9 Hz, lead zero 4.1 Hz with 6 dB, 1st-order low-pass 3.4 Hz, K = 5.
    pub const GIMBAL: ClassicalParams = ClassicalParams {
        loop_gain: 5.0,
        pi_freq: 0.9,
        lead_zero_freq: 4.1,
        lead_gain_db: 6.0,
        lowpass1_freq: 3.4,
        lowpass1_order: 1,
        lowpass2_freq: 12.0,
        lowpass2_order: 0,
        lowpass_damping: std::f64::consts::FRAC_1_SQRT_2,
    };
    /// "model": PI 1 Hz, lead zero 2.3 Hz with 20 dB, 2nd-order low-passes 6 and 12 Hz, K = 9.
    pub const MODEL: ClassicalParams = ClassicalParams {
        loop_gain: 9.0,
        pi_freq: 1.0,
        lead_zero_freq: 2.3,
        lead_gain_db: 20.0,
        lowpass1_freq: 6.0,
        lowpass1_order: 2,
        lowpass2_freq: 12.0,
        lowpass2_order: 2,
        lowpass_damping: std::f64::consts::FRAC_1_SQRT_2,
    };
}

/// Every parameter of the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// The law that runs.
    pub law: Law,
    /// The measured rate the law feeds back.
    pub feedback: Feedback,
    /// DSP sample period (s).
    pub sample_time: f64,
    /// Output saturation: |u_cmd| ≤ this (V); the DSP's 1.5 V full-scale analog output.
    pub output_limit: f64,
    /// Rate-to-volts scaling of the classical law (V·s/rad): 1.5 V per 2.5 rad/s.
    pub rate_to_volts: f64,
    /// Which filterset the classical law uses.
    pub filterset: Filterset,
    /// The custom filterset (used when `filterset` is `Custom`).
    pub custom: ClassicalParams,
    /// The state-feedback design model.
    pub design_model: DesignModel,
    /// Closed-loop poles for pole placement (Hz, negative real); the first n are used for a
    /// design model of n states.
    pub pp_poles_hz: [f64; N],
    /// Observer poles of the design states (Hz, negative real); the first n are used.
    pub observer_poles_hz: [f64; N],
    /// Observer pole of the disturbance estimate (Hz, negative real).
    pub disturbance_pole_hz: f64,
    /// Estimate a constant input disturbance (friction, bias) and cancel it: integral action
    /// for the state-feedback laws, which the thesis's designs lack.
    pub estimate_disturbance: bool,
    /// Diagonal of the LQR state weight; the first n are used.
    pub lqr_q: [f64; N],
    /// LQR input weight; 0 means ‖Q‖_F (the thesis's choice).
    pub lqr_r: f64,
    /// Plant parameters of the `Plant` design model.
    pub design_plant: DriveParams,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            law: Law::Classical,
            feedback: Feedback::Encoder,
            sample_time: 1e-3,
            output_limit: 1.5,
            rate_to_volts: 1.5 / 2.5,
            filterset: Filterset::Gimbal,
            custom: ClassicalPreset::GIMBAL,
            design_model: DesignModel::Plant,
            pp_poles_hz: [-10.0, -15.0, -20.0, -25.0, -30.0, -35.0],
            observer_poles_hz: [-500.0, -520.0, -530.0, -540.0, -550.0, -560.0],
            disturbance_pole_hz: -20.0,
            estimate_disturbance: true,
            lqr_q: [1.0, 0.1, 0.1, 0.1, 0.1, 0.1],
            lqr_r: 0.0,
            design_plant: DriveParams::default(),
        }
    }
}

impl ControllerParams {
    /// The filterset in force.
    pub fn classical(&self) -> ClassicalParams {
        match self.filterset {
            Filterset::Gimbal => ClassicalPreset::GIMBAL,
            Filterset::Model => ClassicalPreset::MODEL,
            Filterset::Custom => self.custom,
        }
    }

    /// The continuous design model `(A, B, C)` of the state-feedback laws.
    pub fn design_model_matrices(&self) -> Result<StateSpace, String> {
        let (a, b, c) = match self.design_model {
            DesignModel::Plant => {
                let p = &self.design_plant;
                if p.extension.delay > 0.0 {
                    return Err(
                        "design.plant: a pure delay has no finite state-space design model".into(),
                    );
                }
                let rate = LinearDrive::new(p)
                    .map_err(|e| format!("design.plant: {e}"))?
                    .rate_loop(p, self.feedback.sensor());
                (rate.a, rate.b, rate.c)
            }
            DesignModel::ThesisLinear if self.feedback == Feedback::Gyro => {
                return Err(
                    "design.model = 2 (thesis_linear) models the encoder's rate; \
                            with feedback = 2 (gyro) use design.model = 1 (plant)"
                        .into(),
                )
            }
            DesignModel::ThesisLinear => return Ok(thesis_linear()),
        };
        StateSpace::new(a, b, c, DMatrix::zeros(1, 1)).map_err(|e| format!("design model: {e}"))
    }
}

/// The thesis's published linearisation (§3.4, docs/MODEL.md §3), rate loop: the 3-state model
/// A[2..4, 2..4], B[2..4] from `u_cmd` (V) whose output is the rate (rad/s); states: the rate
/// and two "pseudo" states.
pub fn thesis_linear() -> StateSpace {
    let a = DMatrix::from_row_slice(
        3,
        3,
        &[
            -3.36, -457.8, -4.3098e5, -0.0038, -188.5, -1.4212e5, 0.0, 1.0, 0.0,
        ],
    );
    let b = DMatrix::from_column_slice(3, 1, &[844.8, 273.63, 0.0]);
    let c = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
    StateSpace::new(a, b, c, DMatrix::zeros(1, 1)).expect("consistent sizes")
}

/// A discrete single-input single-output system padded to `K` states.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Discrete<const K: usize> {
    a: SMatrix<f64, K, K>,
    b: SVector<f64, K>,
    c: SMatrix<f64, 1, K>,
    d: f64,
}

impl<const K: usize> Discrete<K> {
    fn from_ss(ss: &StateSpace) -> Self {
        let n = ss.order();
        assert!(n <= K, "controller order {n} exceeds {K}");
        let mut out = Self {
            a: SMatrix::zeros(),
            b: SVector::zeros(),
            c: SMatrix::zeros(),
            d: ss.d[(0, 0)],
        };
        for i in 0..n {
            for j in 0..n {
                out.a[(i, j)] = ss.a[(i, j)];
            }
            out.b[i] = ss.b[(i, 0)];
            out.c[i] = ss.c[(0, i)];
        }
        out
    }
}

/// What [`RateController::initialize`] computes and the runtime uses. Kept inline (not boxed)
/// so a controller is one fixed-size, allocation-free value.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
enum Runtime {
    Classical {
        filter: Discrete<MAX_FILTER_ORDER>,
        /// Integral gain per sample: `ω_pi · T`.
        integral_gain: f64,
        /// `K · rate-to-volts` (V·s/rad).
        gain: f64,
    },
    StateFeedback {
        /// `Ad − Ld C` of the predictor observer (design states, then the disturbance).
        observer: SMatrix<f64, NO, NO>,
        bd: SVector<f64, NO>,
        ld: SVector<f64, NO>,
        /// `[K, 1, 0…]` when the disturbance is estimated (it is cancelled), `[K, 0…]` otherwise.
        k: SMatrix<f64, 1, NO>,
        n_ref: f64,
    },
}

/// Gains computed at initialisation, for users to read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Gains {
    /// Number of states of the design model.
    pub order: usize,
    /// State-feedback gain K (continuous design, applied every sample); zeros past `order`.
    pub k: [f64; N],
    /// Discrete observer gain L (poles mapped by z = exp(p T)) in state order: the design
    /// states, then the disturbance estimate (0 when it is not estimated).
    pub l: [f64; NO],
    /// Reference scaling H_k(0)⁻¹.
    pub n_ref: f64,
}

/// The sampled rate controller.
#[derive(Clone, Debug, PartialEq)]
pub struct RateController {
    params: ControllerParams,
    runtime: Option<Runtime>,
    gains: Gains,
    /// Filter or observer state.
    x: SVector<f64, STATE_LEN>,
    /// Integral of the classical law.
    integral: f64,
    /// Output held between samples (V).
    u: f64,
    /// Whether the last sample saturated.
    saturated: bool,
    /// Index of the next sample instant (instants are k · sample_time after the start).
    next_sample: u64,
}

impl Default for RateController {
    fn default() -> Self {
        Self::new(ControllerParams::default())
    }
}

fn hz_to_poles(hz: &[f64], name: &str) -> Result<Vec<Complex<f64>>, String> {
    for (i, f) in hz.iter().enumerate() {
        if !(f.is_finite() && *f < 0.0) {
            return Err(format!(
                "{name}{} = {f} Hz must be a negative (stable) pole",
                i + 1
            ));
        }
    }
    Ok(hz.iter().map(|f| Complex::from(TAU * f)).collect())
}

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} = {v} must be > 0"))
    }
}

fn lowpass(freq: f64, order: i32, damping: f64, name: &str) -> Result<TransferFunction, String> {
    let w = TAU * freq;
    let tf = match order {
        0 => TransferFunction::new(vec![1.0], vec![1.0]),
        1 => TransferFunction::new(vec![w], vec![1.0, w]),
        2 => TransferFunction::new(vec![w * w], vec![1.0, 2.0 * damping * w, w * w]),
        other => return Err(format!("{name}_order = {other} must be 0, 1 or 2")),
    };
    tf.map_err(|e| format!("{name}: {e}"))
}

impl ClassicalParams {
    /// The filters `lead · LPF1 · LPF2` in continuous time; errors name the parameter.
    pub fn filter(&self) -> Result<TransferFunction, String> {
        positive("classical.lead_zero_freq", self.lead_zero_freq)?;
        positive("classical.lowpass_damping", self.lowpass_damping)?;
        if !self.lead_gain_db.is_finite() {
            return Err(format!(
                "classical.lead_gain_db = {} must be finite",
                self.lead_gain_db
            ));
        }
        for (name, f, order) in [
            (
                "classical.lowpass1_freq",
                self.lowpass1_freq,
                self.lowpass1_order,
            ),
            (
                "classical.lowpass2_freq",
                self.lowpass2_freq,
                self.lowpass2_order,
            ),
        ] {
            if order != 0 {
                positive(name, f)?;
            }
        }
        let wz = TAU * self.lead_zero_freq;
        let wp = wz * 10f64.powf(self.lead_gain_db / 20.0);
        let lead = TransferFunction::new(vec![1.0 / wz, 1.0], vec![1.0 / wp, 1.0])
            .map_err(|e| e.to_string())?;
        let d = self.lowpass_damping;
        Ok(lead
            .series(&lowpass(
                self.lowpass1_freq,
                self.lowpass1_order,
                d,
                "classical.lowpass1",
            )?)
            .series(&lowpass(
                self.lowpass2_freq,
                self.lowpass2_order,
                d,
                "classical.lowpass2",
            )?))
    }

    /// The whole continuous controller from rate error (rad/s) to command (V):
    /// `K · rate_to_volts · (s + ω_pi)/s · filter(s)`, the law the DSP runs in discrete time.
    pub fn controller(&self, rate_to_volts: f64) -> Result<TransferFunction, String> {
        let g = self.loop_gain * rate_to_volts;
        let pi = TransferFunction::new(vec![g, g * TAU * self.pi_freq], vec![1.0, 0.0])
            .map_err(|e| e.to_string())?;
        Ok(pi.series(&self.filter()?))
    }
}

/// The filters as a discrete system (Tustin at the sample time).
fn classical_filter(c: &ClassicalParams, ts: f64) -> Result<Discrete<MAX_FILTER_ORDER>, String> {
    let d = c2d(
        &c.filter()?.to_ss(),
        ts,
        Discretization::Tustin { prewarp: None },
    )
    .map_err(|e| format!("sample_time: {e}"))?;
    Ok(Discrete::from_ss(&d))
}

/// The sampled loop of an initialised controller on a linear plant, as discrete models at the
/// controller's sample time (no saturation, the measurement sampled at the instant the command
/// is applied: the DSP's own timing).
#[derive(Clone, Debug, PartialEq)]
pub struct SampledLoop {
    /// The loop transfer broken at the plant input (`u_cmd`, V to V), negative feedback: its
    /// margins are the loop's stability margins. An observer-based law's observer keeps its
    /// own command there, as it does in the DSP: the loop is the controller's, not the ideal
    /// state-feedback loop (whose margins can be far wider).
    pub loop_transfer: StateSpace,
    /// The closed loop from the rate command to the measured rate (rad/s to rad/s).
    pub closed_loop: StateSpace,
}

impl RateController {
    /// The loop this controller closes around `plant`'s linearisation at rest (friction reduced
    /// to its viscous part), with the plant held by a zero-order hold between samples.
    pub fn sampled_loop(&self, plant: &DriveParams) -> Result<SampledLoop, String> {
        let runtime = self
            .runtime
            .as_ref()
            .ok_or("the controller was not initialised after a parameter change")?;
        let g = self.sampled_plant(plant)?;
        let (loop_transfer, closed_loop) = match runtime {
            Runtime::Classical {
                filter,
                integral_gain,
                gain,
            } => classical_loop(&g, filter, *integral_gain, *gain)?,
            Runtime::StateFeedback {
                observer,
                bd,
                ld,
                k,
                n_ref,
            } => state_feedback_loop(&g, (observer, bd, ld), k, *n_ref),
        };
        Ok(SampledLoop {
            loop_transfer,
            closed_loop,
        })
    }

    /// The plant's rate loop from the command to the fed-back rate, sampled with a zero-order
    /// hold at the controller's sample time; an error for a pure delay, which has no finite
    /// linear model here.
    fn sampled_plant(&self, plant: &DriveParams) -> Result<StateSpace, String> {
        if plant.extension.delay > 0.0 {
            return Err(format!(
                "extension.delay = {} s: a pure delay has no finite linear model here, and margins \
                 without it would overstate the loop's",
                plant.extension.delay
            ));
        }
        let rate = LinearDrive::new(plant)
            .map_err(|e| e.to_string())?
            .rate_loop(plant, self.params.feedback.sensor());
        let continuous = StateSpace::new(rate.a, rate.b, rate.c, DMatrix::zeros(1, 1))
            .map_err(|e| format!("plant model: {e}"))?;
        c2d(&continuous, self.params.sample_time, Discretization::Zoh)
            .map_err(|e| format!("sample_time: {e}"))
    }

    /// A controller with these parameters (checked by [`RateController::initialize`]).
    pub fn new(params: ControllerParams) -> Self {
        Self {
            params,
            runtime: None,
            gains: Gains::default(),
            x: SVector::zeros(),
            integral: 0.0,
            u: 0.0,
            saturated: false,
            next_sample: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Change parameters; [`RateController::initialize`] must run again.
    pub fn params_mut(&mut self) -> &mut ControllerParams {
        self.runtime = None;
        &mut self.params
    }

    /// The gains of the last initialisation.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// Output (V) held since the last sample.
    pub fn output(&self) -> f64 {
        self.u
    }

    /// Whether the last sample hit the output limit.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// Check the parameters, design the law and reset the state. Errors name the parameter.
    pub fn initialize(&mut self) -> Result<(), String> {
        let p = self.params;
        positive("sample_time", p.sample_time)?;
        positive("output.limit", p.output_limit)?;
        positive("classical.rate_to_volts", p.rate_to_volts)?;
        let runtime = match p.law {
            Law::Classical => {
                let c = p.classical();
                positive("classical.loop_gain", c.loop_gain)?;
                if !(c.pi_freq.is_finite() && c.pi_freq >= 0.0) {
                    return Err(format!("classical.pi_freq = {} must be >= 0", c.pi_freq));
                }
                self.gains = Gains::default();
                Runtime::Classical {
                    filter: classical_filter(&c, p.sample_time)?,
                    integral_gain: TAU * c.pi_freq * p.sample_time,
                    gain: c.loop_gain * p.rate_to_volts,
                }
            }
            Law::PolePlacement | Law::Lqr => self.design_state_feedback()?,
        };
        self.runtime = Some(runtime);
        self.x = SVector::zeros();
        self.integral = 0.0;
        self.u = 0.0;
        self.saturated = false;
        self.next_sample = 0;
        Ok(())
    }

    fn design_state_feedback(&mut self) -> Result<Runtime, String> {
        let p = self.params;
        let ss = p.design_model_matrices()?;
        let n = ss.order();
        if n > N {
            return Err(format!(
                "design model: {n} states, at most {N} are supported"
            ));
        }
        let k = match p.law {
            Law::PolePlacement => {
                let poles = hz_to_poles(&p.pp_poles_hz[..n], "pole_placement.pole")?;
                place(&ss.a, &ss.b, &poles)
                    .map_err(|e| format!("pole_placement.pole1..{n}: {e}"))?
            }
            _ => {
                let q = DMatrix::from_diagonal(&DVector::from_column_slice(&p.lqr_q[..n]));
                let r = if p.lqr_r == 0.0 { q.norm() } else { p.lqr_r };
                let design = lqr(&ss.a, &ss.b, &q, &DMatrix::from_element(1, 1, r))
                    .map_err(|e| format!("lqr.q1..{n}/lqr.r: {e}"))?;
                design.k
            }
        };
        let n_ref = reference_gain(&ss.a, &ss.b, &ss.c, &ss.d, &k)
            .map_err(|e| format!("reference scaling: {e}"))?;
        let ts = p.sample_time;
        let discrete =
            c2d(&ss, ts, Discretization::Zoh).map_err(|e| format!("sample_time: {e}"))?;
        let mut observer_hz: Vec<f64> = p.observer_poles_hz[..n].to_vec();
        if p.estimate_disturbance {
            observer_hz.push(p.disturbance_pole_hz);
        }
        let n_obs = observer_hz.len();
        let z: Vec<Complex<f64>> = hz_to_poles(&observer_hz, "observer.pole")?
            .iter()
            .map(|s| (s * ts).exp())
            .collect();
        // The observer model: the design states, plus a constant disturbance d entering with the
        // command (x' = A x + B (u + d)) when it is estimated.
        let mut ao = DMatrix::identity(n_obs, n_obs);
        ao.view_mut((0, 0), (n, n)).copy_from(&discrete.a);
        let mut bo = DMatrix::zeros(n_obs, 1);
        bo.view_mut((0, 0), (n, 1)).copy_from(&discrete.b);
        if p.estimate_disturbance {
            ao.view_mut((0, n), (n, 1)).copy_from(&discrete.b);
        }
        let mut co = DMatrix::zeros(1, n_obs);
        co.view_mut((0, 0), (1, n)).copy_from(&discrete.c);
        let ld = observer_gain(&ao, &co, &z).map_err(|e| format!("observer poles: {e}"))?;
        let observer = &ao - &ld * &co;
        let at = |m: &DMatrix<f64>, i: usize, j: usize| {
            if i < m.nrows() && j < m.ncols() {
                m[(i, j)]
            } else {
                0.0
            }
        };
        let cancel = if p.estimate_disturbance { 1.0 } else { 0.0 };
        self.gains = Gains {
            order: n,
            k: std::array::from_fn(|i| at(&k, 0, i)),
            l: std::array::from_fn(|i| at(&ld, i, 0)),
            n_ref,
        };
        Ok(Runtime::StateFeedback {
            observer: SMatrix::from_fn(|i, j| at(&observer, i, j)),
            bd: SVector::from_fn(|i, _| at(&bo, i, 0)),
            ld: SVector::from_fn(|i, _| at(&ld, i, 0)),
            k: SMatrix::from_fn(|_, j| {
                if j < n {
                    k[(0, j)]
                } else if j == n {
                    cancel
                } else {
                    0.0
                }
            }),
            n_ref,
        })
    }

    /// One DSP sample with the rate command `r` (rad/s) and measured rate `y` (rad/s).
    fn sample(&mut self, r: f64, y: f64) {
        let limit = self.params.output_limit;
        match self.runtime.as_ref().expect("initialised") {
            Runtime::Classical {
                filter,
                integral_gain,
                gain,
            } => {
                let e = r - y;
                let xs = self.x.fixed_rows::<MAX_FILTER_ORDER>(0).into_owned();
                let f = (filter.c * xs)[0] + filter.d * e;
                let (gain, integral_gain) = (*gain, *integral_gain);
                let integral = self.integral + integral_gain * f;
                let raw = gain * (f + integral);
                // Anti-windup by clamping: integrate only while that does not drive the output
                // further into saturation.
                let winding_up = raw.abs() > limit && raw * f > 0.0;
                if !winding_up {
                    self.integral = integral;
                }
                let raw = gain * (f + self.integral);
                self.u = raw.clamp(-limit, limit);
                self.saturated = raw.abs() > limit;
                self.x
                    .fixed_rows_mut::<MAX_FILTER_ORDER>(0)
                    .copy_from(&(filter.a * xs + filter.b * e));
            }
            Runtime::StateFeedback {
                observer,
                bd,
                ld,
                k,
                n_ref,
            } => {
                let xh = self.x.fixed_rows::<NO>(0).into_owned();
                let raw = -(k * xh)[0] + *n_ref * r;
                self.u = raw.clamp(-limit, limit);
                self.saturated = raw.abs() > limit;
                // The observer sees the applied (saturated) command: no windup.
                let next = observer * xh + bd * self.u + ld * y;
                self.x.fixed_rows_mut::<NO>(0).copy_from(&next);
            }
        }
    }

    /// Advance from `time` by `step` (s) with the inputs held; every sample instant in
    /// `[time, time + step)` is processed. Relative to the start time `start`. Allocation-free.
    pub fn step(
        &mut self,
        start: f64,
        time: f64,
        step: f64,
        rate_cmd: f64,
        omega_meas: f64,
    ) -> Result<(), String> {
        if self.runtime.is_none() {
            return Err("the controller was not initialised after a parameter change".into());
        }
        let ts = self.params.sample_time;
        let end = time + step;
        let tolerance = 1e-9 * ts;
        if step / ts > MAX_SAMPLES_PER_STEP {
            return Err(format!(
                "a {step} s communication step holds more than {MAX_SAMPLES_PER_STEP:e} samples of {ts} s"
            ));
        }
        self.sample_before(start, end - tolerance, rate_cmd, omega_meas);
        Ok(())
    }

    /// A time event at `time` (s) under an external integrator: every sample instant up to
    /// `time` not yet processed is, with the present inputs. Returns the next sample instant,
    /// the next time event (s). Relative to the start time `start`.
    pub fn sample_at(
        &mut self,
        start: f64,
        time: f64,
        rate_cmd: f64,
        omega_meas: f64,
    ) -> Result<f64, String> {
        if self.runtime.is_none() {
            return Err("the controller was not initialised after a parameter change".into());
        }
        let ts = self.params.sample_time;
        self.sample_before(start, time + 1e-9 * ts, rate_cmd, omega_meas);
        Ok(start + self.next_sample as f64 * ts)
    }

    /// Process every sample instant before `end` (s) not yet processed.
    fn sample_before(&mut self, start: f64, end: f64, rate_cmd: f64, omega_meas: f64) {
        let ts = self.params.sample_time;
        while start + self.next_sample as f64 * ts < end {
            self.sample(rate_cmd, omega_meas);
            self.next_sample += 1;
        }
    }

    /// The internal state for serialisation: filter/observer state, integral, output,
    /// saturation flag and the next sample index.
    pub fn state(&self) -> ([f64; STATE_LEN], f64, f64, bool, u64) {
        (
            self.x.into(),
            self.integral,
            self.u,
            self.saturated,
            self.next_sample,
        )
    }

    /// Restore what [`RateController::state`] returned (after [`RateController::initialize`]).
    pub fn set_state(
        &mut self,
        x: [f64; STATE_LEN],
        integral: f64,
        u: f64,
        saturated: bool,
        next_sample: u64,
    ) {
        self.x = SVector::from(x);
        self.integral = integral;
        self.u = u;
        self.saturated = saturated;
        self.next_sample = next_sample;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use control_design::{margin, poles};

    fn ready(params: ControllerParams) -> RateController {
        let mut c = RateController::new(params);
        c.initialize().unwrap();
        c
    }

    #[test]
    fn classical_dc_behaviour_integrates_the_error() {
        let mut c = ready(ControllerParams::default());
        let mut last = 0.0;
        for k in 0..200 {
            c.step(0.0, k as f64 * 1e-3, 1e-3, 0.1, 0.0).unwrap();
            assert!(
                c.output() >= last - 1e-15,
                "a constant positive error must not lower the output"
            );
            last = c.output();
        }
        assert!(c.output() > 0.0);
    }

    #[test]
    fn output_saturates_and_recovers_without_windup() {
        let mut c = ready(ControllerParams::default());
        for k in 0..5000 {
            c.step(0.0, k as f64 * 1e-3, 1e-3, 10.0, 0.0).unwrap();
        }
        assert!(c.saturated());
        assert_eq!(c.output(), 1.5);
        // Reverse the error: without windup the output leaves saturation quickly.
        let mut left_after = None;
        for k in 0..2000 {
            c.step(0.0, (5000 + k) as f64 * 1e-3, 1e-3, -1.0, 0.0)
                .unwrap();
            if c.output() < 1.5 && left_after.is_none() {
                left_after = Some(k);
            }
        }
        assert!(
            left_after.unwrap() < 300,
            "left saturation after {left_after:?} samples"
        );
    }

    #[test]
    fn samples_are_held_between_instants_for_any_communication_step() {
        let params = ControllerParams {
            sample_time: 1e-3,
            ..Default::default()
        };
        let mut fine = ready(params);
        let mut coarse = ready(params);
        let mut outputs = Vec::new();
        for k in 0..100 {
            fine.step(0.0, k as f64 * 1e-4, 1e-4, 0.3, 0.0).unwrap();
            outputs.push(fine.output());
        }
        for w in outputs.chunks(10) {
            assert!(
                w.iter().all(|v| *v == w[0]),
                "output changed between samples"
            );
        }
        coarse.step(0.0, 0.0, 1e-2, 0.3, 0.0).unwrap();
        assert_eq!(coarse.output(), fine.output());
    }

    #[test]
    fn state_feedback_gains_match_the_design_library() {
        let params = ControllerParams {
            law: Law::PolePlacement,
            design_model: DesignModel::ThesisLinear,
            pp_poles_hz: [-30.0, -35.0, -40.0, -45.0, -50.0, -55.0],
            ..Default::default()
        };
        let c = ready(params);
        let k = c.gains().k;
        for (g, e) in k.iter().zip([4.89891688, -13.41494179, -558.47398664]) {
            assert!((g - e).abs() < 1e-7 * e.abs());
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut c = RateController::new(ControllerParams {
            sample_time: 0.0,
            ..Default::default()
        });
        assert!(c.initialize().unwrap_err().contains("sample_time"));
        let mut c = RateController::new(ControllerParams {
            law: Law::PolePlacement,
            pp_poles_hz: [-1.0, 2.0, -3.0, -4.0, -5.0, -6.0],
            ..Default::default()
        });
        assert!(c.initialize().unwrap_err().contains("pole_placement.pole2"));
        let mut c = RateController::new(ControllerParams {
            law: Law::Lqr,
            lqr_q: [1.0, -1.0, 0.1, 0.1, 0.1, 0.1],
            ..Default::default()
        });
        assert!(c.initialize().unwrap_err().contains("lqr"));
    }

    /// A plant other than the controller's design model: the loop's models must hold for the
    /// plant a study draws, not only for the nominal one.
    fn off_nominal_plant() -> DriveParams {
        let mut plant = DriveParams::default();
        plant.amp_gain *= 1.3;
        plant.inertia *= 0.8;
        plant.resistance *= 1.1;
        plant
    }

    /// Each law, initialised with its default settings.
    fn every_law() -> impl Iterator<Item = (Law, RateController)> {
        [Law::Classical, Law::PolePlacement, Law::Lqr]
            .map(|law| {
                let c = ready(ControllerParams {
                    law,
                    ..Default::default()
                });
                (law, c)
            })
            .into_iter()
    }

    fn discretised(plant: &DriveParams, ts: f64) -> StateSpace {
        let rate = LinearDrive::new(plant)
            .unwrap()
            .rate_loop(plant, RateSensor::Encoder);
        let continuous = StateSpace::new(rate.a, rate.b, rate.c, DMatrix::zeros(1, 1)).unwrap();
        c2d(&continuous, ts, Discretization::Zoh).unwrap()
    }

    /// The sampled loop's closed-loop model against the controller itself stepping on the
    /// discretised plant: a small step keeps the output unsaturated, so both must agree.
    #[test]
    fn sampled_loop_is_the_controller_on_the_linear_plant() {
        for plant in [DriveParams::default(), off_nominal_plant()] {
            for (law, c0) in every_law() {
                let sampled = c0.sampled_loop(&plant).unwrap();
                let ts = c0.params().sample_time;
                let g = discretised(&plant, ts);
                let (r, mut c) = (1e-3, c0.clone());
                let mut x = DVector::zeros(g.order());
                let closed = &sampled.closed_loop;
                let mut xc = DVector::zeros(closed.order());
                for k in 0..400 {
                    let y = (&g.c * &x)[0];
                    let y_model = (&closed.c * &xc)[0];
                    assert!(
                        (y - y_model).abs() <= 1e-9 * r,
                        "{law:?} sample {k}: controller {y}, model {y_model}"
                    );
                    c.step(0.0, k as f64 * ts, ts, r, y).unwrap();
                    assert!(!c.saturated());
                    x = &g.a * &x + &g.b * c.output();
                    xc = &closed.a * &xc + &closed.b * r;
                }
            }
        }
    }

    /// Broken at the plant input, the loop scales with the plant's gain and nothing else: the
    /// controller's observer keeps its own command, whatever the plant does.
    #[test]
    fn loop_transfer_is_linear_in_the_plant_gain() {
        for (law, c) in every_law() {
            let plant = off_nominal_plant();
            let mut doubled = plant;
            doubled.amp_gain *= 2.0;
            let l1 = c.sampled_loop(&plant).unwrap().loop_transfer;
            let l2 = c.sampled_loop(&doubled).unwrap().loop_transfer;
            for w in [0.3, 3.0, 30.0, 300.0, 3000.0] {
                let (a, b) = (l1.freqresp(w) * 2.0, l2.freqresp(w));
                assert!((a - b).norm() <= 1e-9 * a.norm(), "{law:?} at {w} rad/s");
            }
        }
    }

    /// The gain margin is where the loop goes unstable: the closed loop on the plant with its
    /// amplifier gain scaled by the margin, 1 % short of it and 1 % past it, has its largest
    /// pole inside and outside the unit circle.
    #[test]
    fn gain_margin_is_the_plant_gain_that_destabilises_the_loop() {
        for (law, c) in every_law() {
            let plant = off_nominal_plant();
            let gm = margin(&c.sampled_loop(&plant).unwrap().loop_transfer).gain_margin;
            assert!(gm.is_finite() && gm > 1.0, "{law:?}: gain margin {gm}");
            let largest_pole = |scale: f64| {
                let mut p = plant;
                p.amp_gain *= scale;
                let closed = c.sampled_loop(&p).unwrap().closed_loop;
                poles(&closed.a)
                    .iter()
                    .map(|z| z.norm())
                    .fold(0.0, f64::max)
            };
            assert!(
                largest_pole(0.99 * gm) < 1.0,
                "{law:?} below its margin {gm}"
            );
            assert!(
                largest_pole(1.01 * gm) > 1.0,
                "{law:?} past its margin {gm}"
            );
        }
    }
}
