//! Parameters of the azimuth drive, in SI units, with the thesis's values as defaults
//! (docs/MODEL.md §2). Names follow the dotted form used throughout the project.

use std::fmt;

/// Torque constant of the Kollmorgen RBE-01811-B00 (N·m/A): 44.5 oz·in/A.
pub const KT_DEFAULT: f64 = 0.31424;
/// Winding resistance (Ω).
pub const RESISTANCE_DEFAULT: f64 = 5.1;
/// Bus voltage of the DZRALTE-012L080 servo amplifier (V).
pub const BUS_VOLTAGE_DEFAULT: f64 = 28.0;
/// Static friction (N·m): 25 % of the maximum current times Kt (thesis eq. 2.2–2.4).
pub const STATIC_FRICTION_DEFAULT: f64 =
    0.25 * KT_DEFAULT * BUS_VOLTAGE_DEFAULT / RESISTANCE_DEFAULT;

/// The thesis's pseudo dynamics (eq. 2.1) as a drive/structure compliance pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compliance {
    /// Whether the pair is in the torque path at all.
    pub enabled: bool,
    /// Anti-resonance (zero pair) frequency (Hz).
    pub zero_freq: f64,
    /// Anti-resonance damping ratio (dimensionless).
    pub zero_damping: f64,
    /// Resonance (pole pair) frequency (Hz).
    pub pole_freq: f64,
    /// Resonance damping ratio (dimensionless).
    pub pole_damping: f64,
}

/// Empirical measurement-side extension found by diagnosis: dynamics between the drive and the
/// encoder rate that the physics lacks (a structural mode the encoder sees, an extra lag, a
/// zero, a high-pass). Applied to the measured rate, in that order, so it multiplies the
/// response exactly and leaves the drive untouched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extension {
    /// Whether the 2nd-order mode is applied.
    pub mode_enabled: bool,
    /// Mode frequency (Hz).
    pub mode_freq: f64,
    /// Mode damping ratio (dimensionless).
    pub mode_damping: f64,
    /// Whether the 1st-order lag is applied.
    pub lag_enabled: bool,
    /// Lag corner frequency (Hz).
    pub lag_freq: f64,
    /// Whether a real zero `1 + s/ωz` (a lead: a measurement-side filter, a tachometer mix) is
    /// applied, or with `zero_rhp` the non-minimum-phase `1 − s/ωz` (a non-collocated sensor, a
    /// sampled-data artefact).
    pub zero_enabled: bool,
    /// Zero frequency (Hz).
    pub zero_freq: f64,
    /// Whether the zero is in the right half-plane.
    pub zero_rhp: bool,
    /// Whether the measured rate is high-passed, `s/(s + ωh)`: an AC-coupled or
    /// washout-filtered rate sensor that loses the low frequencies.
    pub highpass_enabled: bool,
    /// High-pass corner frequency (Hz).
    pub highpass_freq: f64,
    /// Pure delay of the measured rate (s); 0 for none.
    pub delay: f64,
    /// Full width of the play between the load and the encoder (rad); 0 for none. The encoder
    /// shaft stays put until the load has crossed the gap, so the measured angle and rate lag
    /// at every reversal.
    pub backlash: f64,
}

/// `amp.mode` of a voltage amplifier: the winding sees `amp.gain`·u_cmd (V), saturated at the
/// bus voltage; back-EMF and the winding shape the current (the thesis's drive).
pub const VOLTAGE_AMPLIFIER: i32 = 1;
/// `amp.mode` of a current (torque) amplifier, the common case in servo drives: its current
/// loop forces the winding current to `amp.gain`·u_cmd + `current.bias` (A), limited to
/// ±`amp.current_limit`; back-EMF and the winding do not act on it.
pub const CURRENT_AMPLIFIER: i32 = 2;

/// The values of `amp.mode`, [`VOLTAGE_AMPLIFIER`] first: each one's name and meaning.
pub const AMP_MODES: &[(&str, &str)] = &[
    ("voltage", "a voltage amplifier: the winding sees amp.gain * u_cmd (V), saturated at the bus voltage; back-EMF and the winding shape the current (the thesis's drive)"),
    ("current", "a current (torque) amplifier: its current loop forces the winding current to amp.gain * u_cmd + current.bias (A), limited to amp.current_limit; back-EMF and the winding do not act on it"),
];

/// Every physical parameter of the drive. A linear axis is its rotary equivalent: metres for
/// radians, kg for kg·m², N for N·m (and N/A, V·s/m for the motor constants).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// What the amplifier controls: [`VOLTAGE_AMPLIFIER`] or [`CURRENT_AMPLIFIER`].
    pub amp_mode: i32,
    /// Servo amplifier gain: V/V for a voltage amplifier, A/V for a current amplifier.
    pub amp_gain: f64,
    /// Bus voltage: a voltage amplifier's output saturates at ± this (V).
    pub bus_voltage: f64,
    /// A current amplifier's output limit: the winding current saturates at ± this (A).
    pub current_limit: f64,
    /// Motor torque constant (N·m/A).
    pub kt: f64,
    /// Motor back-EMF constant (V·s/rad).
    pub kb: f64,
    /// Winding resistance (Ω).
    pub resistance: f64,
    /// Winding inductance (H); 0 gives the thesis's static motor.
    pub inductance: f64,
    /// Drive (Roto-Lok) ratio, motor turns per load turn (dimensionless).
    pub drive_ratio: f64,
    /// Load inertia about the azimuth axis (kg·m²).
    pub inertia: f64,
    /// Static (breakaway) friction torque (N·m).
    pub static_friction: f64,
    /// Coulomb (sliding) friction torque (N·m).
    pub coulomb_friction: f64,
    /// Viscous friction coefficient (N·m·s/rad).
    pub viscous_friction: f64,
    /// Whether friction differs with the direction of motion: then `coulomb_friction_neg` and
    /// `viscous_friction_neg` act in the negative direction (static friction stays one value).
    pub friction_asymmetric: bool,
    /// Coulomb friction in the negative direction, with `friction_asymmetric` (N·m).
    pub coulomb_friction_neg: f64,
    /// Viscous friction in the negative direction, with `friction_asymmetric` (N·m·s/rad).
    pub viscous_friction_neg: f64,
    /// Current-loop bias (A): an offset current at standstill (thesis Fig. 2.11).
    pub current_bias: f64,
    /// The pseudo-dynamics compliance pair.
    pub compliance: Compliance,
    /// Encoder counts per revolution; 0 is an ideal (unquantised) encoder.
    pub encoder_counts_per_rev: i32,
    /// Cut-off of the 2nd-order low-pass on the differentiated encoder position (Hz).
    pub encoder_filter_freq: f64,
    /// Damping ratio of that low-pass (dimensionless).
    pub encoder_filter_damping: f64,
    /// Bandwidth of the rate gyro on the load, the natural frequency of its 2nd-order response
    /// to the load's inertial rate (Hz).
    pub gyro_bandwidth: f64,
    /// Damping ratio of the rate gyro's response (dimensionless).
    pub gyro_damping: f64,
    /// The measurement-side extension (off in the physics-based model).
    pub extension: Extension,
    /// The load angle at the start (rad): the initial condition of a run that starts moving,
    /// such as one segment of a measured record.
    pub init_theta: f64,
    /// The load rate relative to the base at the start (rad/s), the encoder filter and the
    /// gyro settled on it; 0 starts the drive at rest.
    pub init_omega: f64,
}

impl Default for DriveParams {
    fn default() -> Self {
        Self {
            amp_mode: VOLTAGE_AMPLIFIER,
            amp_gain: 28.0 / 1.5,
            bus_voltage: BUS_VOLTAGE_DEFAULT,
            current_limit: BUS_VOLTAGE_DEFAULT / RESISTANCE_DEFAULT,
            kt: KT_DEFAULT,
            kb: KT_DEFAULT,
            resistance: RESISTANCE_DEFAULT,
            inductance: 0.0,
            drive_ratio: 1.0,
            inertia: 0.644,
            static_friction: STATIC_FRICTION_DEFAULT,
            coulomb_friction: STATIC_FRICTION_DEFAULT * 2.0 / 3.0,
            viscous_friction: STATIC_FRICTION_DEFAULT,
            friction_asymmetric: false,
            coulomb_friction_neg: STATIC_FRICTION_DEFAULT * 2.0 / 3.0,
            viscous_friction_neg: STATIC_FRICTION_DEFAULT,
            current_bias: 0.0,
            compliance: Compliance {
                enabled: false,
                zero_freq: 8.0,
                zero_damping: 0.4,
                pole_freq: 60.0,
                pole_damping: 0.25,
            },
            encoder_counts_per_rev: 0,
            encoder_filter_freq: 60.0,
            encoder_filter_damping: std::f64::consts::FRAC_1_SQRT_2,
            gyro_bandwidth: 100.0,
            gyro_damping: std::f64::consts::FRAC_1_SQRT_2,
            extension: Extension {
                mode_enabled: false,
                mode_freq: 90.0,
                mode_damping: 0.05,
                lag_enabled: false,
                lag_freq: 100.0,
                zero_enabled: false,
                zero_freq: 20.0,
                zero_rhp: false,
                highpass_enabled: false,
                highpass_freq: 1.0,
                delay: 0.0,
                backlash: 0.0,
            },
            init_theta: 0.0,
            init_omega: 0.0,
        }
    }
}

/// A parameter value the model cannot use.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError<P = PlantParam> {
    /// The parameter.
    pub param: P,
    /// The offending value.
    pub value: f64,
    /// What it must be instead.
    pub requirement: String,
}

impl<P: fmt::Display> fmt::Display for ParamError<P> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter {} = {} must be {}",
            self.param, self.value, self.requirement
        )
    }
}

impl<P: fmt::Display + fmt::Debug> std::error::Error for ParamError<P> {}

/// A name that is no plant parameter's.
#[derive(Clone, Debug, PartialEq)]
pub struct UnknownParameter(pub String);

impl fmt::Display for UnknownParameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let known: Vec<&str> = PlantParam::names().collect();
        write!(
            f,
            "unknown plant parameter {:?} (known: {})",
            self.0,
            known.join(", ")
        )
    }
}

impl std::error::Error for UnknownParameter {}

/// How a parameter's value is held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// A real number, in the declared SI unit.
    Real,
    /// A whole number.
    Integer,
    /// On or off.
    Boolean,
    /// One of named values, numbered from 1: each one's name and meaning.
    Choice(&'static [(&'static str, &'static str)]),
    /// On or off, held as the whole number 0 or 1 (`friction.asymmetric`, first published so).
    Flag,
}

/// The declaration of one parameter of a model (the plant's by default, the controller's with
/// its own ids): what the model interface, its documentation, the parameter files and the
/// command line all say about it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec<P = PlantParam> {
    /// The typed identity.
    pub id: P,
    /// The dotted name (`friction.viscous`), the same everywhere outside the code.
    pub name: &'static str,
    /// How the value is held.
    pub kind: ParamKind,
    /// The SI unit as the model interface writes it (`N.m.s/rad`); `None` for a number
    /// without unit.
    pub unit: Option<&'static str>,
    /// The unit a user reads it in, if another (`oz.in` for `N.m`).
    pub display_unit: Option<&'static str>,
    /// The lowest value the physics allows, in SI.
    pub min: Option<f64>,
    /// The highest value the physics allows, in SI.
    pub max: Option<f64>,
    /// Whether `min` itself is excluded: the value must lie above it (a resistance, a
    /// frequency, a damping that lets a mode settle).
    pub min_excluded: bool,
    /// What it is, with its unit in words.
    pub doc: &'static str,
}

/// One row of a model's declaration table: the [`ParamSpec`] of parameter `id` (the
/// plant's and the controller's declaration macros build their tables with it).
#[doc(hidden)]
#[macro_export]
macro_rules! param_spec {
    ($id:expr, $name:expr, $kind:expr; $unit:expr, $display:expr, $min:expr, $max:expr,
     $min_excluded:expr, $doc:expr) => {
        $crate::ParamSpec {
            id: $id,
            name: $name,
            kind: $kind,
            unit: $unit,
            display_unit: $display,
            min: $min,
            max: $max,
            min_excluded: $min_excluded,
            doc: $doc,
        }
    };
}

impl<P: Copy> ParamSpec<P> {
    /// The id of the parameter called `name` in a model's declaration `table`, if any.
    pub fn find(table: &[ParamSpec<P>], name: &str) -> Option<P> {
        table.iter().find(|s| s.name == name).map(|s| s.id)
    }

    /// Whether `value` is one the model can use: a finite number within the bounds, one of a
    /// choice's values; any switch. The error names the parameter and what it must be.
    pub fn check(&self, value: f64) -> Result<(), ParamError<P>> {
        let ok = match self.kind {
            ParamKind::Boolean | ParamKind::Flag => true,
            ParamKind::Choice(values) => (1..=values.len()).any(|k| k as f64 == value),
            ParamKind::Real | ParamKind::Integer => {
                let above = self.min.is_none_or(|lo| match self.min_excluded {
                    true => value > lo,
                    false => value >= lo,
                });
                value.is_finite() && above && self.max.is_none_or(|hi| value <= hi)
            }
        };
        match ok {
            true => Ok(()),
            false => Err(ParamError {
                param: self.id,
                value,
                requirement: self.requirement(),
            }),
        }
    }

    /// What a value must be, in words: `> 0`, `in [0, 0.1] rad`, `finite`, `1 (voltage) or 2
    /// (current)`.
    fn requirement(&self) -> String {
        if let ParamKind::Choice(values) = self.kind {
            let each: Vec<String> = values
                .iter()
                .enumerate()
                .map(|(k, (name, _))| format!("{} ({name})", k + 1))
                .collect();
            return each.join(" or ");
        }
        let open = if self.min_excluded { "(" } else { "[" };
        let unit = self.unit.map_or(String::new(), |u| format!(" {u}"));
        match (self.min, self.max) {
            (Some(lo), Some(hi)) => format!("in {open}{lo}, {hi}]{unit}"),
            (Some(lo), None) if self.min_excluded => format!("> {lo}"),
            (Some(lo), None) => format!(">= {lo}"),
            (None, Some(hi)) => format!("<= {hi}"),
            (None, None) => "finite".to_string(),
        }
    }
}

/// A parameter value seen as a number: switches as 0 or 1, whole numbers rounded on the way in
/// (a choice's value as its number, checked against its declaration before it is read).
pub trait AsNumber: Copy {
    /// The value as a number.
    fn to_number(self) -> f64;
    /// The value a number stands for.
    fn from_number(value: f64) -> Self;
}

impl AsNumber for f64 {
    fn to_number(self) -> f64 {
        self
    }
    fn from_number(value: f64) -> Self {
        value
    }
}

impl AsNumber for i32 {
    fn to_number(self) -> f64 {
        self as f64
    }
    fn from_number(value: f64) -> Self {
        value.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
    }
}

impl AsNumber for bool {
    fn to_number(self) -> f64 {
        self as u8 as f64
    }
    fn from_number(value: f64) -> Self {
        value != 0.0
    }
}

/// Every plant parameter, declared once, in the order of the plant FMU's value references (a
/// parameter added later goes at the end): `IDENT = "dotted.name": KIND, field of DriveParams;
/// unit, display unit, bounds, whether the design model mirrors it, documentation`.
///
/// The declaration is handed to `callback`, a macro of the caller's: this crate generates
/// [`PlantParam`], [`PARAMETERS`] and [`DriveParams::get`]/[`DriveParams::set`] from it, the
/// FMUs their variable rows (the plant's own, the controller's `design.plant.*` mirror).
#[macro_export]
macro_rules! drive_parameters {
    ($callback:ident) => {
        $callback! {
            AmpGain = "amp.gain": Real, amp_gain;
                unit: None, display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Servo amplifier gain: V/V for a voltage amplifier (28 V / 1.5 V), A/V for a current amplifier (amp.mode = 2) (1)";
            AmpBusVoltage = "amp.bus_voltage": Real, bus_voltage;
                unit: Some("V"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: false,
                doc: "Bus voltage: a voltage amplifier's output saturates at plus or minus this (V)";
            MotorKt = "motor.kt": Real, kt;
                unit: Some("N.m/A"), display: Some("oz.in/A"), min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Motor torque constant, 44.5 oz.in/A (N.m/A)";
            MotorKb = "motor.kb": Real, kb;
                unit: Some("V.s/rad"), display: Some("V/krpm"), min: Some(0.0), max: None,
                min_excluded: false, design: true,
                doc: "Motor back-EMF constant; equals Kt in SI (V.s/rad)";
            MotorResistance = "motor.resistance": Real, resistance;
                unit: Some("Ohm"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Winding resistance (Ohm)";
            MotorInductance = "motor.inductance": Real, inductance;
                unit: Some("H"), display: Some("mH"), min: Some(0.0), max: None,
                min_excluded: false, design: true,
                doc: "Winding inductance; 0 is the thesis's static motor, 6.197 mH puts the electrical pole at 823 rad/s (H)";
            DriveRatio = "drive.ratio": Real, drive_ratio;
                unit: None, display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Drive (Roto-Lok) ratio, motor turns per load turn (1)";
            LoadInertia = "load.inertia": Real, inertia;
                unit: Some("kg.m2"), display: Some("lb.in.s2"), min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Load inertia about the azimuth axis, 5.7 lb.in.s2 (kg.m2)";
            FrictionStatic = "friction.static": Real, static_friction;
                unit: Some("N.m"), display: Some("oz.in"), min: Some(0.0), max: None,
                min_excluded: false, design: false,
                doc: "Static (breakaway) friction torque, 25 % of Kt*Imax (N.m)";
            FrictionCoulomb = "friction.coulomb": Real, coulomb_friction;
                unit: Some("N.m"), display: Some("oz.in"), min: Some(0.0), max: None,
                min_excluded: false, design: false,
                doc: "Coulomb (sliding) friction torque, 2/3 of static (N.m)";
            FrictionViscous = "friction.viscous": Real, viscous_friction;
                unit: Some("N.m.s/rad"), display: None, min: Some(0.0), max: None,
                min_excluded: false, design: true,
                doc: "Viscous friction coefficient, numerically equal to static friction (N.m.s/rad)";
            CurrentBias = "current.bias": Real, current_bias;
                unit: Some("A"), display: Some("mA"), min: None, max: None,
                min_excluded: false, design: false,
                doc: "Current-loop bias: offset current at standstill, entered as R*bias at a voltage amplifier's output, added to a current amplifier's (A)";
            ComplianceEnabled = "compliance.enabled": Boolean, compliance.enabled;
                unit: None, display: None, min: None, max: None,
                min_excluded: false, design: true,
                doc: "Put the pseudo-dynamics compliance pair (thesis eq. 2.1) in the torque path";
            ComplianceZeroFreq = "compliance.zero_freq": Real, compliance.zero_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Anti-resonance (zero pair) frequency of the compliance (Hz)";
            ComplianceZeroDamping = "compliance.zero_damping": Real, compliance.zero_damping;
                unit: None, display: None, min: Some(0.0), max: None,
                min_excluded: false, design: true,
                doc: "Anti-resonance damping ratio (1)";
            CompliancePoleFreq = "compliance.pole_freq": Real, compliance.pole_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Resonance (pole pair) frequency of the compliance (Hz)";
            CompliancePoleDamping = "compliance.pole_damping": Real, compliance.pole_damping;
                unit: None, display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Resonance damping ratio (1)";
            EncoderCountsPerRev = "encoder.counts_per_rev": Integer, encoder_counts_per_rev;
                unit: None, display: None, min: Some(0.0), max: Some(i32::MAX as f64),
                min_excluded: false, design: false,
                doc: "Encoder counts per revolution; 0 is an ideal, unquantised encoder";
            EncoderFilterFreq = "encoder.filter_freq": Real, encoder_filter_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Cut-off of the 2nd-order low-pass on the differentiated encoder angle (Hz)";
            EncoderFilterDamping = "encoder.filter_damping": Real, encoder_filter_damping;
                unit: None, display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Damping ratio of the encoder low-pass; 0.7071 is Butterworth (1)";
            GyroBandwidth = "gyro.bandwidth": Real, gyro_bandwidth;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Natural frequency of the rate gyro's 2nd-order response (Hz)";
            GyroDamping = "gyro.damping": Real, gyro_damping;
                unit: None, display: None, min: Some(0.0), max: None,
                min_excluded: true, design: true,
                doc: "Damping ratio of the rate gyro's response; 0.7071 is Butterworth (1)";
            ExtensionModeEnabled = "extension.mode_enabled": Boolean, extension.mode_enabled;
                unit: None, display: None, min: None, max: None,
                min_excluded: false, design: false,
                doc: "Apply a 2nd-order mode to the measured rate: a structural mode the encoder sees (found by gimbal diagnose)";
            ExtensionModeFreq = "extension.mode_freq": Real, extension.mode_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: false,
                doc: "Frequency of the measurement-side mode (Hz)";
            ExtensionModeDamping = "extension.mode_damping": Real, extension.mode_damping;
                unit: None, display: None, min: Some(0.0), max: None,
                min_excluded: true, design: false,
                doc: "Damping ratio of the measurement-side mode (1)";
            ExtensionLagEnabled = "extension.lag_enabled": Boolean, extension.lag_enabled;
                unit: None, display: None, min: None, max: None,
                min_excluded: false, design: false,
                doc: "Apply a 1st-order lag to the measured rate (found by gimbal diagnose)";
            ExtensionLagFreq = "extension.lag_freq": Real, extension.lag_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: false,
                doc: "Corner frequency of the measurement-side lag (Hz)";
            ExtensionZeroEnabled = "extension.zero_enabled": Boolean, extension.zero_enabled;
                unit: None, display: None, min: None, max: None,
                min_excluded: false, design: false,
                doc: "Apply a real zero to the measured rate, 1 + s/wz (a lead: a measurement-side filter or a tachometer mix), or 1 - s/wz with extension.zero_rhp (found by gimbal diagnose)";
            ExtensionZeroFreq = "extension.zero_freq": Real, extension.zero_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: false,
                doc: "Frequency of the measurement-side zero (Hz)";
            ExtensionZeroRhp = "extension.zero_rhp": Boolean, extension.zero_rhp;
                unit: None, display: None, min: None, max: None,
                min_excluded: false, design: false,
                doc: "Put the measurement-side zero in the right half-plane, 1 - s/wz: a non-minimum-phase zero (a non-collocated sensor, a sampled-data artefact)";
            ExtensionHighpassEnabled = "extension.highpass_enabled": Boolean, extension.highpass_enabled;
                unit: None, display: None, min: None, max: None,
                min_excluded: false, design: false,
                doc: "High-pass the measured rate, s/(s + wh): an AC-coupled or washout-filtered rate sensor that loses the low frequencies (found by gimbal diagnose)";
            ExtensionHighpassFreq = "extension.highpass_freq": Real, extension.highpass_freq;
                unit: Some("Hz"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: false,
                doc: "Corner frequency of the measurement-side high-pass (Hz)";
            ExtensionDelay = "extension.delay": Real, extension.delay;
                unit: Some("s"), display: Some("ms"), min: Some(0.0), max: Some(1.0),
                min_excluded: false, design: false,
                doc: "Pure delay of the measured rate: sampling and computation latency; 0 for none (s)";
            ExtensionBacklash = "extension.backlash": Real, extension.backlash;
                unit: Some("rad"), display: Some("deg"), min: Some(0.0), max: Some(0.1),
                min_excluded: false, design: false,
                doc: "Full width of the play between load and encoder; the encoder lags the load at each reversal; 0 for none (rad)";
            AmpMode = "amp.mode": Choice($crate::params::AMP_MODES), amp_mode;
                unit: None, display: None, min: None, max: None,
                min_excluded: false, design: true,
                doc: "What the amplifier controls";
            AmpCurrentLimit = "amp.current_limit": Real, current_limit;
                unit: Some("A"), display: None, min: Some(0.0), max: None,
                min_excluded: true, design: false,
                doc: "Current amplifier (amp.mode = 2): the winding current saturates at plus or minus this (A)";
            FrictionAsymmetric = "friction.asymmetric": Flag, friction_asymmetric;
                unit: None, display: None, min: Some(0.0), max: Some(1.0),
                min_excluded: false, design: true,
                doc: "Friction that differs with the direction of motion: 0 = the same both ways, 1 = friction.coulomb_neg and friction.viscous_neg act in the negative direction (static friction stays one value)";
            FrictionCoulombNeg = "friction.coulomb_neg": Real, coulomb_friction_neg;
                unit: Some("N.m"), display: Some("oz.in"), min: Some(0.0), max: None,
                min_excluded: false, design: false,
                doc: "Coulomb friction in the negative direction, with friction.asymmetric = 1 (N.m)";
            FrictionViscousNeg = "friction.viscous_neg": Real, viscous_friction_neg;
                unit: Some("N.m.s/rad"), display: None, min: Some(0.0), max: None,
                min_excluded: false, design: true,
                doc: "Viscous friction in the negative direction, with friction.asymmetric = 1 (N.m.s/rad)";
            InitTheta = "init.theta": Real, init_theta;
                unit: Some("rad"), display: Some("deg"), min: None, max: None,
                min_excluded: false, design: false,
                doc: "Load angle at the start, the initial condition of a run that starts moving, such as one segment of a measured record (rad)";
            InitOmega = "init.omega": Real, init_omega;
                unit: Some("rad/s"), display: Some("deg/s"), min: None, max: None,
                min_excluded: false, design: false,
                doc: "Load rate relative to the base at the start, sliding that way with the encoder filter and the gyro settled on it; 0 starts the drive at rest (rad/s)";
        }
    };
}

macro_rules! declare_parameters {
    ($( $id:ident = $name:literal : $kind:ident $(($choices:expr))?, $($field:ident).+;
        unit: $unit:expr, display: $display:expr, min: $min:expr, max: $max:expr,
        min_excluded: $min_excluded:literal, design: $design:literal, doc: $doc:literal; )*) => {
        /// A plant parameter: the typed identity of one row of [`PARAMETERS`]. Ordered by
        /// name, as reports and parameter files list them.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum PlantParam {
            $( #[doc = $doc] $id, )*
        }

        impl PlantParam {
            /// Every parameter, in declaration order.
            pub const ALL: [PlantParam; [$($name),*].len()] = [$(PlantParam::$id),*];

            /// Whether the control design's plant model uses it (the linearisation depends on
            /// it): the controller's design model has a parameter for each of these.
            pub const fn in_design_model(self) -> bool {
                match self {
                    $( PlantParam::$id => $design, )*
                }
            }
        }

        /// Every parameter's declaration, in the order of [`PlantParam::ALL`].
        pub static PARAMETERS: [ParamSpec; PlantParam::ALL.len()] = [$(
            $crate::param_spec!(PlantParam::$id, $name, ParamKind::$kind $(($choices))?;
                $unit, $display, $min, $max, $min_excluded, $doc),
        )*];

        impl DriveParams {
            /// The value of `param` as a number (switches as 0 or 1).
            pub fn get(&self, param: PlantParam) -> f64 {
                match param {
                    $( PlantParam::$id => self.$($field).+.to_number(), )*
                }
            }

            /// Set `param` from a number (switches: non-zero is on; whole numbers are rounded).
            pub fn set(&mut self, param: PlantParam, value: f64) {
                match param {
                    $( PlantParam::$id => self.$($field).+ = AsNumber::from_number(value), )*
                }
            }
        }
    };
}

drive_parameters!(declare_parameters);

impl PlantParam {
    /// Its declaration.
    pub fn spec(self) -> &'static ParamSpec {
        &PARAMETERS[self as usize]
    }

    /// The dotted name (`friction.viscous`).
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// How its value is held.
    pub fn kind(self) -> ParamKind {
        self.spec().kind
    }

    /// Whether it takes any real number (not a switch, a choice or a count).
    pub fn is_real(self) -> bool {
        self.kind() == ParamKind::Real
    }

    /// Whether it belongs to the measurement-side extension (`extension.*`), which shapes the
    /// measured rate alone and leaves the drive untouched.
    pub fn is_measurement_extension(self) -> bool {
        self.name().starts_with("extension.")
    }

    /// The parameter called `name`, if any.
    pub fn named(name: &str) -> Option<PlantParam> {
        ParamSpec::find(&PARAMETERS, name)
    }

    /// Every dotted name, in declaration order.
    pub fn names() -> impl Iterator<Item = &'static str> {
        PARAMETERS.iter().map(|s| s.name)
    }

    /// The number a user's word for one of a choice's values stands for: its name in any case
    /// or its number (`amp.mode`: `voltage` or 1, `current`, `torque` or 2); `None` for a
    /// parameter that is no choice or a word that names none of its values.
    pub fn choice_named(self, text: &str) -> Option<i32> {
        let ParamKind::Choice(values) = self.kind() else {
            return None;
        };
        let word = text.trim().to_ascii_lowercase();
        let word = match (self, word.as_str()) {
            (PlantParam::AmpMode, "torque") => "current",
            _ => word.as_str(),
        };
        let position = values.iter().position(|(name, _)| *name == word);
        let number = position.map(|k| k as i32 + 1).or_else(|| word.parse().ok());
        number.filter(|n| (1..=values.len() as i32).contains(n))
    }
}

impl PartialOrd for PlantParam {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for PlantParam {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.name().cmp(other.name())
    }
}

impl fmt::Display for PlantParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for PlantParam {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl std::str::FromStr for PlantParam {
    type Err = UnknownParameter;

    fn from_str(name: &str) -> Result<Self, UnknownParameter> {
        PlantParam::named(name).ok_or_else(|| UnknownParameter(name.to_string()))
    }
}

impl DriveParams {
    /// Whether the amplifier forces the current ([`CURRENT_AMPLIFIER`]).
    pub fn current_amplifier(&self) -> bool {
        self.amp_mode == CURRENT_AMPLIFIER
    }

    /// Whether the encoder's rate filter reads the load angle itself: an encoder without counts
    /// and without play between it and the load. Otherwise it reads the encoder shaft's angle
    /// after the play, quantised, as the drive holds it over each sub-step.
    pub fn encoder_reads_the_load(&self) -> bool {
        self.encoder_counts_per_rev == 0 && self.extension.backlash == 0.0
    }

    /// Whether the winding current is a state: a voltage amplifier driving a winding with
    /// inductance (a current amplifier's loop forces the current).
    pub fn winding_state(&self) -> bool {
        self.inductance > 0.0 && !self.current_amplifier()
    }

    /// Coulomb friction when moving in the direction of `sign` (N·m).
    pub fn coulomb_toward(&self, sign: f64) -> f64 {
        if self.friction_asymmetric && sign < 0.0 {
            self.coulomb_friction_neg
        } else {
            self.coulomb_friction
        }
    }

    /// Viscous friction when moving in the direction of `sign` (N·m·s/rad).
    pub fn viscous_toward(&self, sign: f64) -> f64 {
        if self.friction_asymmetric && sign < 0.0 {
            self.viscous_friction_neg
        } else {
            self.viscous_friction
        }
    }

    /// The torque that must be exceeded to leave standstill toward `sign` (N·m).
    pub fn breakaway_toward(&self, sign: f64) -> f64 {
        self.static_friction.max(self.coulomb_toward(sign))
    }

    /// The viscous friction a linearisation at rest takes: the mean of both directions' (one
    /// value without asymmetry) (N·m·s/rad).
    pub fn viscous_at_rest(&self) -> f64 {
        if self.friction_asymmetric {
            0.5 * (self.viscous_friction + self.viscous_friction_neg)
        } else {
            self.viscous_friction
        }
    }

    /// Maximum winding current (A): at full bus voltage and standstill for a voltage amplifier
    /// (thesis eq. 2.4), the current limit for a current amplifier.
    pub fn max_current(&self) -> f64 {
        if self.current_amplifier() {
            self.current_limit
        } else {
            self.bus_voltage / self.resistance
        }
    }

    /// The force that must be exceeded to leave standstill (N·m): the larger of static and
    /// Coulomb friction, so the model cannot chatter when Coulomb exceeds static (the larger
    /// of both directions' with asymmetric friction).
    pub fn breakaway_torque(&self) -> f64 {
        self.breakaway_toward(1.0).max(self.breakaway_toward(-1.0))
    }

    /// Acceleration at full bus voltage from standstill, friction ignored (rad/s²), as the
    /// thesis computes it (§2.3.3: 2.7 rad/s²).
    pub fn max_acceleration(&self) -> f64 {
        self.drive_ratio * self.kt * self.max_current() / self.inertia
    }

    /// Steady rate forward at full output, limited by back-EMF and Coulomb plus viscous
    /// friction (rad/s); thesis Fig. 2.13. For a current amplifier, by friction alone.
    pub fn max_rate(&self) -> f64 {
        let n_kt = self.drive_ratio * self.kt;
        let rate = if self.current_amplifier() {
            (n_kt * self.current_limit - self.coulomb_friction) / self.viscous_friction
        } else {
            (self.bus_voltage - self.resistance * self.coulomb_friction / n_kt)
                / (self.kb * self.drive_ratio + self.resistance * self.viscous_friction / n_kt)
        };
        rate.max(0.0)
    }

    /// The rigid drive's DC gain from the amplifier command to the rate with friction reduced
    /// to its viscous part (rad/s per V): Ka·Kt·N / (R·b + N²·Kt·Kb) for a voltage amplifier,
    /// Ka·Kt·N / b for a current amplifier.
    pub fn dc_gain(&self) -> f64 {
        self.amp_gain * self.kt * self.drive_ratio / self.rate_damping()
    }

    /// The rigid drive's acceleration per volt of command at rest (rad/s² per V), Ka·Kt·N/(R·J)
    /// (Ka·Kt·N/J for a current amplifier): what a response above the mechanical pole
    /// determines.
    pub fn acceleration_gain(&self) -> f64 {
        self.amp_gain * self.kt * self.drive_ratio / (self.winding_resistance() * self.inertia)
    }

    /// The static-motor drive's mechanical pole (Hz): (R·b + N²·Kt·Kb) / (2π R J), or b / (2π J)
    /// for a current amplifier.
    pub fn mechanical_pole_hz(&self) -> f64 {
        self.rate_damping() / (std::f64::consts::TAU * self.winding_resistance() * self.inertia)
    }

    /// R·b + N²·Kt·Kb: how the viscous friction and the back-EMF brake the rate (N·m·Ω·s/rad);
    /// b alone for a current amplifier, whose loop cancels the back-EMF.
    fn rate_damping(&self) -> f64 {
        if self.current_amplifier() {
            self.viscous_at_rest()
        } else {
            self.resistance * self.viscous_at_rest()
                + self.drive_ratio * self.drive_ratio * self.kt * self.kb
        }
    }

    /// The winding current the amplifier asks for at rest for a command of `u_cmd` volts (A):
    /// Ka·u/R, or Ka·u for a current amplifier (bias and limits aside).
    pub fn commanded_current(&self, u_cmd: f64) -> f64 {
        u_cmd * self.amp_gain / self.winding_resistance()
    }

    /// The resistance that turns the command's voltage into current (Ω): the winding's, or 1 for
    /// a current amplifier, whose command already is a current.
    fn winding_resistance(&self) -> f64 {
        if self.current_amplifier() {
            1.0
        } else {
            self.resistance
        }
    }

    /// Check every value against its declared bounds; the error names the parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        PARAMETERS
            .iter()
            .try_for_each(|spec| spec.check(self.get(spec.id)))
    }
}
