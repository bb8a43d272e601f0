//! Effects the physics lacks or gets wrong, in physical terms: what each means (its cause
//! sentence) and which plant FMU parameters put it into the model. Written once, for the
//! frequency-response and the time-record diagnoses alike.

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use gimbal_physics::{DriveParams, PlantParam, PlantParam as P};
use identify::effects::{Effect as FrfEffect, Kind};

/// An effect with its physical parameters (Hz, damping ratios, s, rad, factor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Effect {
    /// Anti-resonance then resonance: a two-mass drive (`compliance.*`).
    ResonancePair {
        /// Anti-resonance frequency (Hz).
        zero_hz: f64,
        /// Anti-resonance damping ratio (1).
        zero_zeta: f64,
        /// Resonance frequency (Hz).
        pole_hz: f64,
        /// Resonance damping ratio (1).
        pole_zeta: f64,
    },
    /// A lone lightly damped mode or a 2nd-order filter on the measured rate
    /// (`extension.mode_*`).
    ComplexPole {
        /// Frequency (Hz).
        pole_hz: f64,
        /// Damping ratio (1).
        pole_zeta: f64,
    },
    /// A first-order lag: the motor's electrical pole (`motor.inductance`) or a filter on the
    /// measured rate (`extension.lag_*`).
    RealPole {
        /// Corner frequency (Hz).
        pole_hz: f64,
    },
    /// Latency of the measured rate (`extension.delay`).
    TimeDelay {
        /// Delay (s).
        delay_s: f64,
    },
    /// A frequency-independent gain error (`amp.gain`).
    Gain {
        /// Measured over modelled gain (1).
        factor: f64,
    },
    /// Play between load and encoder (`extension.backlash`).
    Backlash {
        /// Full width of the play (rad).
        width_rad: f64,
    },
    /// A lead on the measured rate, `1 + s/ωz` (`extension.zero_*`).
    RealZero {
        /// Zero frequency (Hz).
        zero_hz: f64,
    },
    /// A non-minimum-phase zero on the measured rate, `1 − s/ωz` (`extension.zero_*`).
    RhpZero {
        /// Zero frequency (Hz).
        zero_hz: f64,
    },
    /// A high-pass on the measured rate, `s/(s + ωc)` (`extension.highpass_*`).
    HighPass {
        /// Corner frequency (Hz).
        corner_hz: f64,
    },
    /// The rigid drive's DC gain and mechanical pole differ from the model's: inertia, viscous
    /// friction or the motor's constants, which the response determines only in combination.
    MechanicalPole {
        /// Measured over modelled DC gain (1).
        dc_gain_ratio: f64,
        /// The measured mechanical pole (Hz).
        pole_hz: f64,
        /// The model's (Hz).
        model_pole_hz: f64,
    },
}

/// A combination of plant parameters that a response determines, as measured and as modelled.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Combination {
    /// What it is, with its unit (`dc_gain_rad_s_per_v`).
    pub name: &'static str,
    /// Its value in the data.
    pub measured: f64,
    /// Its value in the model (`None` where the model has none: no winding pole).
    pub model: Option<f64>,
}

/// How far the data pin down the plant parameters behind an effect.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// Whether the effect's own parameters are what the data determine (a mode, a delay); false
    /// when they determine only combinations of plant parameters.
    pub identifiable: bool,
    /// The combinations determined.
    pub combinations: Vec<Combination>,
    /// The plant parameters that could carry them.
    pub carried_by: Vec<PlantParam>,
}

/// Every plant parameter the rigid drive's response depends on.
const RIGID_DRIVE: &[PlantParam] = &[
    P::AmpGain,
    P::MotorKt,
    P::MotorKb,
    P::MotorResistance,
    P::DriveRatio,
    P::FrictionViscous,
    P::LoadInertia,
];

/// A resonance within this factor of its anti-resonance cannot be told from a notch at one
/// frequency: such a pair gets no two-mass reading (it would be a motor side of more than 96 % of
/// the inertia on a spring the data cannot resolve).
const MIN_TWO_MASS_SEPARATION: f64 = 1.02;

/// The two-mass readings of a compliance pair, which one response cannot tell apart: the
/// drive's own compliance (thesis eq. 2.1), a motor-side and a load-side inertia on a torsional
/// spring whose total is the drive's inertia; or the base the drive stands on, on a compliant
/// mount (the drive a torque source between base and load: the resonance is the base alone on
/// its mount, the anti-resonance base and load turning together).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TwoMass {
    /// Motor-side inertia (kg·m²).
    pub inertia_motor_kgm2: f64,
    /// Load-side inertia (kg·m²).
    pub inertia_load_kgm2: f64,
    /// Torsional stiffness between them (N·m/rad).
    pub stiffness_nm_per_rad: f64,
    /// The base's inertia in the compliant-mount reading (kg·m²).
    pub base_inertia_kgm2: f64,
    /// The mount's torsional stiffness to the ground in that reading (N·m/rad).
    pub mount_stiffness_nm_per_rad: f64,
}

impl Effect {
    /// The effect a frequency-response fit found.
    pub fn from_frf(e: &FrfEffect) -> Self {
        let p = &e.params;
        match e.kind {
            Kind::ResonancePair => Effect::ResonancePair {
                zero_hz: p[0],
                zero_zeta: p[1],
                pole_hz: p[2],
                pole_zeta: p[3],
            },
            Kind::ComplexPole => Effect::ComplexPole {
                pole_hz: p[0],
                pole_zeta: p[1],
            },
            Kind::RealPole => Effect::RealPole { pole_hz: p[0] },
            Kind::TimeDelay => Effect::TimeDelay { delay_s: p[0] },
            Kind::Gain => Effect::Gain { factor: p[0] },
            Kind::RealZero => Effect::RealZero { zero_hz: p[0] },
            Kind::RhpZero => Effect::RhpZero { zero_hz: p[0] },
            Kind::HighPass => Effect::HighPass { corner_hz: p[0] },
            Kind::MechanicalPole => Effect::MechanicalPole {
                dc_gain_ratio: p[0],
                pole_hz: p[1],
                model_pole_hz: p[2],
            },
        }
    }

    /// Its name in the vocabulary (reports, JSON).
    pub fn name(&self) -> &'static str {
        match self {
            Effect::ResonancePair { .. } => Kind::ResonancePair.name(),
            Effect::ComplexPole { .. } => Kind::ComplexPole.name(),
            Effect::RealPole { .. } => Kind::RealPole.name(),
            Effect::TimeDelay { .. } => Kind::TimeDelay.name(),
            Effect::Gain { .. } => Kind::Gain.name(),
            Effect::Backlash { .. } => "backlash",
            Effect::RealZero { .. } => Kind::RealZero.name(),
            Effect::RhpZero { .. } => Kind::RhpZero.name(),
            Effect::HighPass { .. } => Kind::HighPass.name(),
            Effect::MechanicalPole { .. } => Kind::MechanicalPole.name(),
        }
    }

    /// Its parameters by name.
    pub fn params(&self) -> BTreeMap<&'static str, f64> {
        let named: Vec<(&'static str, f64)> = match *self {
            Effect::ResonancePair {
                zero_hz,
                zero_zeta,
                pole_hz,
                pole_zeta,
            } => vec![
                ("zero_hz", zero_hz),
                ("zero_zeta", zero_zeta),
                ("pole_hz", pole_hz),
                ("pole_zeta", pole_zeta),
            ],
            Effect::ComplexPole { pole_hz, pole_zeta } => {
                vec![("pole_hz", pole_hz), ("pole_zeta", pole_zeta)]
            }
            Effect::RealPole { pole_hz } => vec![("pole_hz", pole_hz)],
            Effect::TimeDelay { delay_s } => vec![("delay_s", delay_s)],
            Effect::Gain { factor } => vec![("factor", factor)],
            Effect::Backlash { width_rad } => vec![("width_rad", width_rad)],
            Effect::RealZero { zero_hz } | Effect::RhpZero { zero_hz } => {
                vec![("zero_hz", zero_hz)]
            }
            Effect::HighPass { corner_hz } => vec![("corner_hz", corner_hz)],
            Effect::MechanicalPole {
                dc_gain_ratio,
                pole_hz,
                ..
            } => vec![("dc_gain_ratio", dc_gain_ratio), ("pole_hz", pole_hz)],
        };
        named.into_iter().collect()
    }

    /// Whether the effect is no effect at all: no delay, no play, a unit gain.
    pub fn is_nil(&self) -> bool {
        match *self {
            Effect::TimeDelay { delay_s } => delay_s == 0.0,
            Effect::Backlash { width_rad } => width_rad == 0.0,
            Effect::Gain { factor } => factor == 1.0,
            _ => false,
        }
    }

    /// The frequencies that characterise the effect (Hz); none for a delay, a gain or backlash.
    pub fn frequencies(&self) -> Vec<f64> {
        match *self {
            Effect::ResonancePair {
                zero_hz, pole_hz, ..
            } => vec![zero_hz, pole_hz],
            Effect::ComplexPole { pole_hz, .. } | Effect::RealPole { pole_hz } => vec![pole_hz],
            Effect::RealZero { zero_hz } | Effect::RhpZero { zero_hz } => vec![zero_hz],
            Effect::HighPass { corner_hz } => vec![corner_hz],
            Effect::MechanicalPole { pole_hz, .. } => vec![pole_hz],
            Effect::TimeDelay { .. } | Effect::Gain { .. } | Effect::Backlash { .. } => Vec::new(),
        }
    }

    /// Whether the data's band `[lo, hi]` (Hz) holds every frequency of the effect: only then is
    /// it identified; outside, the data bound it without determining it.
    pub fn within_band(&self, (lo, hi): (f64, f64)) -> bool {
        self.frequencies().iter().all(|f| (lo..=hi).contains(f))
    }

    /// The two-mass reading of a resonance pair, when there is a physical one: the
    /// anti-resonance clearly below the resonance ([`MIN_TWO_MASS_SEPARATION`]), so that both
    /// inertias and the stiffness are positive.
    pub fn two_mass(&self, base: &DriveParams) -> Option<TwoMass> {
        let Effect::ResonancePair {
            zero_hz, pole_hz, ..
        } = *self
        else {
            return None;
        };
        if !(zero_hz > 0.0 && pole_hz > MIN_TWO_MASS_SEPARATION * zero_hz) {
            return None;
        }
        let ratio = (pole_hz / zero_hz).powi(2);
        let motor = base.inertia / ratio;
        let load = base.inertia - motor;
        let base_inertia = base.inertia / (ratio - 1.0);
        Some(TwoMass {
            inertia_motor_kgm2: motor,
            inertia_load_kgm2: load,
            stiffness_nm_per_rad: (TAU * zero_hz).powi(2) * load,
            base_inertia_kgm2: base_inertia,
            mount_stiffness_nm_per_rad: (TAU * pole_hz).powi(2) * base_inertia,
        })
    }

    /// Whether a first-order lag at `pole_hz` reads as the motor's electrical pole: the
    /// baseline has no winding inductance and the corner is where a winding's would be.
    fn is_electrical_pole(pole_hz: f64, base: &DriveParams) -> bool {
        base.inductance == 0.0 && !base.current_amplifier() && (20.0..5000.0).contains(&pole_hz)
    }

    /// The plant FMU parameters that put the effect into the model on top of `base`, or `None`
    /// when `base` already uses that part of the plant (the effect then stays a factor on the
    /// response, outside the FMU).
    pub fn plant_parameters(&self, base: &DriveParams) -> Option<Vec<(PlantParam, f64)>> {
        let x = &base.extension;
        match *self {
            Effect::ResonancePair {
                zero_hz,
                zero_zeta,
                pole_hz,
                pole_zeta,
            } => (!base.compliance.enabled).then(|| {
                vec![
                    (P::ComplianceEnabled, 1.0),
                    (P::ComplianceZeroFreq, zero_hz),
                    (P::ComplianceZeroDamping, zero_zeta),
                    (P::CompliancePoleFreq, pole_hz),
                    (P::CompliancePoleDamping, pole_zeta),
                ]
            }),
            Effect::RealPole { pole_hz } if Self::is_electrical_pole(pole_hz, base) => {
                Some(vec![(
                    P::MotorInductance,
                    base.resistance / (TAU * pole_hz),
                )])
            }
            Effect::RealPole { pole_hz } => (!x.lag_enabled).then(|| {
                vec![
                    (P::ExtensionLagEnabled, 1.0),
                    (P::ExtensionLagFreq, pole_hz),
                ]
            }),
            Effect::ComplexPole { pole_hz, pole_zeta } => (!x.mode_enabled).then(|| {
                vec![
                    (P::ExtensionModeEnabled, 1.0),
                    (P::ExtensionModeFreq, pole_hz),
                    (P::ExtensionModeDamping, pole_zeta),
                ]
            }),
            Effect::TimeDelay { delay_s } => {
                (x.delay == 0.0).then(|| vec![(P::ExtensionDelay, delay_s)])
            }
            Effect::Gain { factor } => Some(vec![(P::AmpGain, base.amp_gain * factor)]),
            Effect::Backlash { width_rad } => {
                (x.backlash == 0.0).then(|| vec![(P::ExtensionBacklash, width_rad)])
            }
            Effect::RealZero { zero_hz } | Effect::RhpZero { zero_hz } => {
                (!x.zero_enabled).then(|| {
                    let rhp = matches!(self, Effect::RhpZero { .. });
                    vec![
                        (P::ExtensionZeroEnabled, 1.0),
                        (P::ExtensionZeroFreq, zero_hz),
                        (P::ExtensionZeroRhp, rhp as u8 as f64),
                    ]
                })
            }
            Effect::HighPass { corner_hz } => (!x.highpass_enabled).then(|| {
                vec![
                    (P::ExtensionHighpassEnabled, 1.0),
                    (P::ExtensionHighpassFreq, corner_hz),
                ]
            }),
            Effect::MechanicalPole {
                dc_gain_ratio,
                pole_hz,
                ..
            } => Some(rigid_drive_calibration(base, dc_gain_ratio, pole_hz)),
        }
    }

    /// How far the data pin down the plant parameters behind the effect, for data over `band`
    /// (Hz): a gain, the rigid drive's dynamics and a winding's pole are combinations of plant
    /// parameters; every other effect is determined in its own parameters.
    pub fn reading(&self, base: &DriveParams, band: (f64, f64)) -> Reading {
        let combination = |name, measured, model| Combination {
            name,
            measured,
            model: Some(model),
        };
        let (combinations, carried_by): (Vec<Combination>, &[PlantParam]) = match *self {
            Effect::Gain { factor } => {
                let mut found = vec![combination(
                    "acceleration_gain_rad_s2_per_v",
                    factor * base.acceleration_gain(),
                    base.acceleration_gain(),
                )];
                if base.mechanical_pole_hz() >= band.0 {
                    found.push(combination(
                        "dc_gain_rad_s_per_v",
                        factor * base.dc_gain(),
                        base.dc_gain(),
                    ));
                }
                (
                    found,
                    &[
                        P::AmpGain,
                        P::MotorKt,
                        P::DriveRatio,
                        P::MotorResistance,
                        P::LoadInertia,
                    ],
                )
            }
            Effect::MechanicalPole {
                dc_gain_ratio,
                pole_hz,
                model_pole_hz,
            } => {
                // Above both poles the factor tends to g ω/ωm: the acceleration gain's ratio.
                let mut found = vec![combination(
                    "acceleration_gain_rad_s2_per_v",
                    dc_gain_ratio * pole_hz / model_pole_hz * base.acceleration_gain(),
                    base.acceleration_gain(),
                )];
                if self.within_band(band) {
                    let dc = dc_gain_ratio * base.dc_gain();
                    found.push(combination("dc_gain_rad_s_per_v", dc, base.dc_gain()));
                    found.push(combination("mechanical_pole_hz", pole_hz, model_pole_hz));
                }
                (found, RIGID_DRIVE)
            }
            Effect::RealPole { pole_hz } if Self::is_electrical_pole(pole_hz, base) => (
                vec![Combination {
                    name: "electrical_pole_hz",
                    measured: pole_hz,
                    model: None,
                }],
                &[P::MotorInductance, P::MotorResistance],
            ),
            _ => (Vec::new(), &[]),
        };
        Reading {
            identifiable: combinations.is_empty(),
            combinations,
            carried_by: carried_by.to_vec(),
        }
    }

    /// [`Effect::cause`] as data over `band` (Hz) support it: said as bounded, not identified,
    /// when the effect's frequencies lie outside the band.
    pub fn cause_within(&self, base: &DriveParams, band: (f64, f64)) -> String {
        let cause = self.cause(base);
        if self.within_band(band) {
            cause
        } else {
            format!(
                "outside the measured band ({:.3} to {:.1} Hz), so bounded, not identified: {cause}",
                band.0, band.1
            )
        }
    }

    /// What the effect means physically, for a drive whose baseline is `base`.
    pub fn cause(&self, base: &DriveParams) -> String {
        match *self {
            Effect::ResonancePair {
                zero_hz, pole_hz, ..
            } => match self.two_mass(base) {
                Some(m) => format!(
                    "drive or structure compliance: a two-mass drive with total/motor-side inertia ratio {:.1} \
                     ({:.4} + {:.4} kg.m2) and torsional stiffness {:.0} N.m/rad; or, with the same response, \
                     the base on a compliant mount: {:.4} kg.m2 on {:.0} N.m/rad (the base's own motion tells \
                     them apart)",
                    (pole_hz / zero_hz).powi(2),
                    m.inertia_motor_kgm2,
                    m.inertia_load_kgm2,
                    m.stiffness_nm_per_rad,
                    m.base_inertia_kgm2,
                    m.mount_stiffness_nm_per_rad
                ),
                None => format!(
                    "a notch: the anti-resonance at {zero_hz:.1} Hz is not clearly below the resonance at {pole_hz:.1} Hz, \
                     as a two-mass drive's is; a notch filter, or a sensor-side or non-collocated mode"
                ),
            },
            Effect::RealPole { pole_hz } if Self::is_electrical_pole(pole_hz, base) => format!(
                "the motor's electrical pole R/(2 pi L) at {pole_hz:.1} Hz: winding inductance {:.3} mH",
                base.resistance / (TAU * pole_hz) * 1e3
            ),
            Effect::RealPole { pole_hz } => format!(
                "an unmodelled first-order lag at {pole_hz:.1} Hz (a filter or the current loop)"
            ),
            Effect::ComplexPole { pole_hz, pole_zeta } => format!(
                "a lone lightly damped mode or a 2nd-order filter at {pole_hz:.1} Hz, damping {pole_zeta:.3}"
            ),
            Effect::TimeDelay { delay_s } => format!(
                "sampling and computation latency of {:.3} ms in the measured rate",
                delay_s * 1e3
            ),
            Effect::Gain { factor } => format!(
                "a gain error: the drive's Ka*Kt/J is {factor:.3} times the model's (amplifier gain, torque constant or inertia)"
            ),
            Effect::Backlash { width_rad } => format!(
                "backlash: {:.3} mrad ({:.4} deg) of play between load and encoder, crossed at every reversal",
                width_rad * 1e3,
                width_rad.to_degrees()
            ),
            Effect::RealZero { zero_hz } => format!(
                "a lead at {zero_hz:.2} Hz in the measured rate: a measurement-side filter or a tachometer mix"
            ),
            Effect::RhpZero { zero_hz } => format!(
                "a non-minimum-phase zero at {zero_hz:.2} Hz in the measured rate: a non-collocated sensor or a sampled-data artefact"
            ),
            Effect::HighPass { corner_hz } => format!(
                "a sensor or coupling that loses the rate below {corner_hz:.3} Hz: an AC-coupled or washout-filtered rate sensor"
            ),
            Effect::MechanicalPole {
                dc_gain_ratio,
                pole_hz,
                model_pole_hz,
            } => format!(
                "the rigid drive differs from the model: a DC gain {dc_gain_ratio:.3} times the model's and the \
                 mechanical pole at {pole_hz:.3} Hz (model {model_pole_hz:.3} Hz); inertia, viscous friction and \
                 the motor's and amplifier's constants are determined only in these combinations"
            ),
        }
    }
}

/// The plant parameters that carry a rigid drive's measured DC gain (`dc_gain_ratio` times the
/// model's) and mechanical pole (Hz): the viscous friction carries the DC gain and the inertia
/// the time constant; when the DC gain is above what the back-EMF alone allows, so that no
/// friction could give it, the amplifier gain carries it with the friction at nil.
fn rigid_drive_calibration(
    base: &DriveParams,
    dc_gain_ratio: f64,
    pole_hz: f64,
) -> Vec<(PlantParam, f64)> {
    let p = base;
    let dc = dc_gain_ratio * p.dc_gain();
    if p.current_amplifier() {
        // No back-EMF: DC gain Ka·Kt·N / b, pole b / (2π J).
        let viscous = p.amp_gain * p.kt * p.drive_ratio / dc;
        return with_viscous(p, viscous, viscous / (TAU * pole_hz));
    }
    let (n, kt, kb, r) = (p.drive_ratio, p.kt, p.kb, p.resistance);
    let back_emf = n * n * kt * kb;
    let viscous = (p.amp_gain * kt * n / dc - back_emf) / r;
    let inertia = |viscous: f64| (r * viscous + back_emf) / (r * TAU * pole_hz);
    if viscous >= 0.0 {
        with_viscous(p, viscous, inertia(viscous))
    } else {
        let mut out = vec![(P::AmpGain, dc * n * kb)];
        out.extend(with_viscous(p, 0.0, inertia(0.0)));
        out
    }
}

/// The viscous friction (at rest: both directions' mean) and the inertia as plant parameters;
/// an asymmetric drive keeps the difference between its directions, which a linear response
/// cannot see.
fn with_viscous(p: &DriveParams, viscous: f64, inertia: f64) -> Vec<(PlantParam, f64)> {
    if !p.friction_asymmetric {
        return vec![(P::FrictionViscous, viscous), (P::LoadInertia, inertia)];
    }
    let shift = viscous - p.viscous_at_rest();
    vec![
        (P::FrictionViscous, (p.viscous_friction + shift).max(0.0)),
        (
            P::FrictionViscousNeg,
            (p.viscous_friction_neg + shift).max(0.0),
        ),
        (P::LoadInertia, inertia),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_frf_effect_maps_onto_the_plant_of_a_plain_baseline() {
        let base = DriveParams::default();
        for (kind, params) in [
            (Kind::ResonancePair, vec![8.0, 0.4, 60.0, 0.25]),
            (Kind::ComplexPole, vec![90.0, 0.03]),
            (Kind::RealPole, vec![131.0]),
            (Kind::RealPole, vec![5.0]),
            (Kind::TimeDelay, vec![1.5e-3]),
            (Kind::Gain, vec![1.2]),
            (Kind::RealZero, vec![15.0]),
            (Kind::RhpZero, vec![40.0]),
            (Kind::HighPass, vec![0.8]),
        ] {
            let frf = FrfEffect {
                kind,
                params: params.clone(),
            };
            let e = Effect::from_frf(&frf);
            assert_eq!(e.name(), kind.name());
            let named: Vec<f64> = kind.param_names().iter().map(|n| e.params()[n]).collect();
            assert_eq!(
                named, params,
                "{kind:?}: parameters in the FRF vocabulary's order"
            );
            assert!(e.plant_parameters(&base).is_some(), "{kind:?}");
            assert!(!e.cause(&base).is_empty());
        }
    }

    #[test]
    fn only_a_physical_pair_is_read_as_a_two_mass_drive() {
        let base = DriveParams::default();
        let pair = |zero_hz, pole_hz| Effect::ResonancePair {
            zero_hz,
            zero_zeta: 0.1,
            pole_hz,
            pole_zeta: 0.1,
        };
        let m = pair(8.0, 60.0).two_mass(&base).unwrap();
        assert!(
            m.inertia_motor_kgm2 > 0.0 && m.inertia_load_kgm2 > 0.0 && m.stiffness_nm_per_rad > 0.0
        );
        assert!((m.inertia_motor_kgm2 + m.inertia_load_kgm2 - base.inertia).abs() < 1e-12);
        // The mount reading: the base alone resonates, base and load together anti-resonate.
        let (wp, wz) = (TAU * 60.0, TAU * 8.0);
        let (jb, k) = (m.base_inertia_kgm2, m.mount_stiffness_nm_per_rad);
        assert!((k / jb - wp * wp).abs() < 1e-9 * wp * wp);
        assert!((k / (jb + base.inertia) - wz * wz).abs() < 1e-9 * wz * wz);
        for notch in [pair(25.0, 25.0), pair(25.0, 25.0004), pair(30.0, 20.0)] {
            assert_eq!(notch.two_mass(&base), None);
            let cause = notch.cause(&base);
            assert!(
                cause.contains("notch") && !cause.contains("kg.m2"),
                "{cause}"
            );
            let negative = cause
                .as_bytes()
                .windows(2)
                .any(|w| w[0] == b'-' && w[1].is_ascii_digit());
            assert!(!negative, "no negative value: {cause}");
        }
        assert!(pair(8.0, 60.0).within_band((0.5, 150.0)));
        assert!(!pair(126.0, 181.0).within_band((0.5, 150.0)));
        assert!(Effect::TimeDelay { delay_s: 4e-3 }.within_band((0.5, 150.0)));
    }

    #[test]
    fn an_effect_whose_part_of_the_plant_is_taken_stays_outside() {
        let mut base = DriveParams::default();
        base.compliance.enabled = true;
        base.extension.delay = 1e-3;
        let pair = Effect::ResonancePair {
            zero_hz: 8.0,
            zero_zeta: 0.4,
            pole_hz: 60.0,
            pole_zeta: 0.25,
        };
        assert_eq!(pair.plant_parameters(&base), None);
        assert_eq!(
            Effect::TimeDelay { delay_s: 1e-3 }.plant_parameters(&base),
            None
        );
        let winding = Effect::RealPole { pole_hz: 131.0 }.plant_parameters(&DriveParams::default());
        let inductance = winding.unwrap()[0].1;
        let r = DriveParams::default().resistance;
        assert!(
            (inductance - r / (TAU * 131.0)).abs() < 1e-12,
            "{inductance}"
        );
        base.inductance = 6e-3;
        let lag = Effect::RealPole { pole_hz: 131.0 }
            .plant_parameters(&base)
            .unwrap();
        assert_eq!(
            lag[0].0,
            PlantParam::ExtensionLagEnabled,
            "a second lag is a filter"
        );
    }
}
