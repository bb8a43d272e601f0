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

/// The `amp.mode` a user names: `voltage` or `current` in any case, or the value 1 or 2.
pub fn amp_mode_named(text: &str) -> Option<i32> {
    match text.trim().to_ascii_lowercase().as_str() {
        "voltage" | "1" => Some(VOLTAGE_AMPLIFIER),
        "current" | "torque" | "2" => Some(CURRENT_AMPLIFIER),
        _ => None,
    }
}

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

/// A parameter value the physics cannot use.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Dotted parameter name (`motor.resistance`).
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// What it must be instead.
    pub requirement: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter {} = {} must be {}",
            self.name, self.value, self.requirement
        )
    }
}

impl std::error::Error for ParamError {}

fn require(
    name: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), ParamError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            requirement,
        })
    }
}

/// A name that is not one of [`DriveParams::NAMES`].
#[derive(Clone, Debug, PartialEq)]
pub struct UnknownParameter(pub String);

impl fmt::Display for UnknownParameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown plant parameter {:?} (known: {})",
            self.0,
            DriveParams::NAMES.join(", ")
        )
    }
}

impl std::error::Error for UnknownParameter {}

impl DriveParams {
    /// The dotted names of every parameter, as the plant FMU names them.
    pub const NAMES: &'static [&'static str] = &[
        "amp.gain",
        "amp.bus_voltage",
        "motor.kt",
        "motor.kb",
        "motor.resistance",
        "motor.inductance",
        "drive.ratio",
        "load.inertia",
        "friction.static",
        "friction.coulomb",
        "friction.viscous",
        "current.bias",
        "compliance.enabled",
        "compliance.zero_freq",
        "compliance.zero_damping",
        "compliance.pole_freq",
        "compliance.pole_damping",
        "encoder.counts_per_rev",
        "encoder.filter_freq",
        "encoder.filter_damping",
        "gyro.bandwidth",
        "gyro.damping",
        "extension.mode_enabled",
        "extension.mode_freq",
        "extension.mode_damping",
        "extension.lag_enabled",
        "extension.lag_freq",
        "extension.zero_enabled",
        "extension.zero_freq",
        "extension.zero_rhp",
        "extension.highpass_enabled",
        "extension.highpass_freq",
        "extension.delay",
        "extension.backlash",
        "amp.mode",
        "amp.current_limit",
        "friction.asymmetric",
        "friction.coulomb_neg",
        "friction.viscous_neg",
        "init.theta",
        "init.omega",
    ];

    /// The real-valued parameter called `name`.
    fn real_field(&mut self, name: &str) -> Option<&mut f64> {
        let c = &mut self.compliance;
        Some(match name {
            "amp.gain" => &mut self.amp_gain,
            "amp.bus_voltage" => &mut self.bus_voltage,
            "amp.current_limit" => &mut self.current_limit,
            "motor.kt" => &mut self.kt,
            "motor.kb" => &mut self.kb,
            "motor.resistance" => &mut self.resistance,
            "motor.inductance" => &mut self.inductance,
            "drive.ratio" => &mut self.drive_ratio,
            "load.inertia" => &mut self.inertia,
            "friction.static" => &mut self.static_friction,
            "friction.coulomb" => &mut self.coulomb_friction,
            "friction.viscous" => &mut self.viscous_friction,
            "friction.coulomb_neg" => &mut self.coulomb_friction_neg,
            "friction.viscous_neg" => &mut self.viscous_friction_neg,
            "current.bias" => &mut self.current_bias,
            "compliance.zero_freq" => &mut c.zero_freq,
            "compliance.zero_damping" => &mut c.zero_damping,
            "compliance.pole_freq" => &mut c.pole_freq,
            "compliance.pole_damping" => &mut c.pole_damping,
            "encoder.filter_freq" => &mut self.encoder_filter_freq,
            "encoder.filter_damping" => &mut self.encoder_filter_damping,
            "gyro.bandwidth" => &mut self.gyro_bandwidth,
            "gyro.damping" => &mut self.gyro_damping,
            "extension.mode_freq" => &mut self.extension.mode_freq,
            "extension.mode_damping" => &mut self.extension.mode_damping,
            "extension.lag_freq" => &mut self.extension.lag_freq,
            "extension.zero_freq" => &mut self.extension.zero_freq,
            "extension.highpass_freq" => &mut self.extension.highpass_freq,
            "extension.delay" => &mut self.extension.delay,
            "extension.backlash" => &mut self.extension.backlash,
            "init.theta" => &mut self.init_theta,
            "init.omega" => &mut self.init_omega,
            _ => return None,
        })
    }

    /// The on/off parameter called `name`.
    fn switch(&mut self, name: &str) -> Option<&mut bool> {
        let x = &mut self.extension;
        Some(match name {
            "compliance.enabled" => &mut self.compliance.enabled,
            "extension.mode_enabled" => &mut x.mode_enabled,
            "extension.lag_enabled" => &mut x.lag_enabled,
            "extension.zero_enabled" => &mut x.zero_enabled,
            "extension.zero_rhp" => &mut x.zero_rhp,
            "extension.highpass_enabled" => &mut x.highpass_enabled,
            _ => return None,
        })
    }

    /// Whether the parameter called `name` is on/off (a Boolean of the plant FMU).
    pub fn is_switch(name: &str) -> bool {
        DriveParams::default().switch(name).is_some()
    }

    /// The whole-number parameter called `name` (an Integer of the plant FMU).
    fn integer(&mut self, name: &str) -> Option<&mut i32> {
        Some(match name {
            "amp.mode" => &mut self.amp_mode,
            "encoder.counts_per_rev" => &mut self.encoder_counts_per_rev,
            _ => return None,
        })
    }

    /// Whether the parameter called `name` is a whole number (an Integer of the plant FMU).
    pub fn is_integer(name: &str) -> bool {
        name == "friction.asymmetric" || DriveParams::default().integer(name).is_some()
    }

    /// Set a parameter by its dotted name (switches: non-zero is on; whole numbers are rounded).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), UnknownParameter> {
        if let Some(switch) = self.switch(name) {
            *switch = value != 0.0;
        } else if name == "friction.asymmetric" {
            self.friction_asymmetric = value != 0.0;
        } else if let Some(integer) = self.integer(name) {
            *integer = value.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
        } else {
            *self
                .real_field(name)
                .ok_or_else(|| UnknownParameter(name.to_string()))? = value
        }
        Ok(())
    }

    /// A parameter by its dotted name (switches as 0 or 1); `None` for an unknown name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut copy = *self;
        if let Some(switch) = copy.switch(name) {
            return Some(*switch as u8 as f64);
        }
        if name == "friction.asymmetric" {
            return Some(self.friction_asymmetric as u8 as f64);
        }
        if let Some(integer) = copy.integer(name) {
            return Some(*integer as f64);
        }
        copy.real_field(name).map(|v| *v)
    }

    /// Whether the amplifier forces the current ([`CURRENT_AMPLIFIER`]).
    pub fn current_amplifier(&self) -> bool {
        self.amp_mode == CURRENT_AMPLIFIER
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

    /// Check every value against its physical bounds; the error names the parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        let c = &self.compliance;
        require(
            "amp.mode",
            self.amp_mode as f64,
            matches!(self.amp_mode, VOLTAGE_AMPLIFIER | CURRENT_AMPLIFIER),
            "1 (voltage amplifier) or 2 (current amplifier)",
        )?;
        require("amp.gain", self.amp_gain, self.amp_gain > 0.0, "> 0")?;
        require(
            "amp.current_limit",
            self.current_limit,
            self.current_limit > 0.0,
            "> 0",
        )?;
        require(
            "amp.bus_voltage",
            self.bus_voltage,
            self.bus_voltage > 0.0,
            "> 0",
        )?;
        require("motor.kt", self.kt, self.kt > 0.0, "> 0")?;
        require("motor.kb", self.kb, self.kb >= 0.0, ">= 0")?;
        require(
            "motor.resistance",
            self.resistance,
            self.resistance > 0.0,
            "> 0",
        )?;
        require(
            "motor.inductance",
            self.inductance,
            self.inductance >= 0.0,
            ">= 0 (0 = static motor)",
        )?;
        require(
            "drive.ratio",
            self.drive_ratio,
            self.drive_ratio > 0.0,
            "> 0",
        )?;
        require("load.inertia", self.inertia, self.inertia > 0.0, "> 0")?;
        require(
            "friction.static",
            self.static_friction,
            self.static_friction >= 0.0,
            ">= 0",
        )?;
        require(
            "friction.coulomb",
            self.coulomb_friction,
            self.coulomb_friction >= 0.0,
            ">= 0",
        )?;
        require(
            "friction.viscous",
            self.viscous_friction,
            self.viscous_friction >= 0.0,
            ">= 0",
        )?;
        require(
            "friction.coulomb_neg",
            self.coulomb_friction_neg,
            self.coulomb_friction_neg >= 0.0,
            ">= 0",
        )?;
        require(
            "friction.viscous_neg",
            self.viscous_friction_neg,
            self.viscous_friction_neg >= 0.0,
            ">= 0",
        )?;
        require("current.bias", self.current_bias, true, "finite")?;
        require("init.theta", self.init_theta, true, "finite")?;
        require("init.omega", self.init_omega, true, "finite")?;
        require(
            "compliance.zero_freq",
            c.zero_freq,
            c.zero_freq > 0.0,
            "> 0",
        )?;
        require(
            "compliance.zero_damping",
            c.zero_damping,
            c.zero_damping >= 0.0,
            ">= 0",
        )?;
        require(
            "compliance.pole_freq",
            c.pole_freq,
            c.pole_freq > 0.0,
            "> 0",
        )?;
        require(
            "compliance.pole_damping",
            c.pole_damping,
            c.pole_damping > 0.0,
            "> 0 (an undamped mode never settles)",
        )?;
        let counts = self.encoder_counts_per_rev as f64;
        require(
            "encoder.counts_per_rev",
            counts,
            counts >= 0.0,
            ">= 0 (0 = ideal)",
        )?;
        require(
            "encoder.filter_freq",
            self.encoder_filter_freq,
            self.encoder_filter_freq > 0.0,
            "> 0",
        )?;
        require(
            "encoder.filter_damping",
            self.encoder_filter_damping,
            self.encoder_filter_damping > 0.0,
            "> 0",
        )?;
        require(
            "gyro.bandwidth",
            self.gyro_bandwidth,
            self.gyro_bandwidth > 0.0,
            "> 0",
        )?;
        require(
            "gyro.damping",
            self.gyro_damping,
            self.gyro_damping > 0.0,
            "> 0",
        )?;
        let x = &self.extension;
        require("extension.mode_freq", x.mode_freq, x.mode_freq > 0.0, "> 0")?;
        require(
            "extension.mode_damping",
            x.mode_damping,
            x.mode_damping > 0.0,
            "> 0",
        )?;
        require("extension.lag_freq", x.lag_freq, x.lag_freq > 0.0, "> 0")?;
        require("extension.zero_freq", x.zero_freq, x.zero_freq > 0.0, "> 0")?;
        require(
            "extension.highpass_freq",
            x.highpass_freq,
            x.highpass_freq > 0.0,
            "> 0",
        )?;
        require(
            "extension.delay",
            x.delay,
            (0.0..=1.0).contains(&x.delay),
            "in [0, 1] s",
        )?;
        require(
            "extension.backlash",
            x.backlash,
            (0.0..=0.1).contains(&x.backlash),
            "in [0, 0.1] rad",
        )?;
        Ok(())
    }
}
