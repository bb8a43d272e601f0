//! Effects the physics lacks or gets wrong, in physical terms: what each means (its cause
//! sentence) and which plant FMU parameters put it into the model. Written once, for the
//! frequency-response and the time-record diagnoses alike.

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use gimbal_physics::DriveParams;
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
        };
        named.into_iter().collect()
    }

    /// Whether a first-order lag at `pole_hz` reads as the motor's electrical pole: the
    /// baseline has no winding inductance and the corner is where a winding's would be.
    fn is_electrical_pole(pole_hz: f64, base: &DriveParams) -> bool {
        base.inductance == 0.0 && (20.0..5000.0).contains(&pole_hz)
    }

    /// The plant FMU parameters that put the effect into the model on top of `base`, or `None`
    /// when `base` already uses that part of the plant (the effect then stays a factor on the
    /// response, outside the FMU).
    pub fn plant_parameters(&self, base: &DriveParams) -> Option<Vec<(&'static str, f64)>> {
        let x = &base.extension;
        match *self {
            Effect::ResonancePair {
                zero_hz,
                zero_zeta,
                pole_hz,
                pole_zeta,
            } => (!base.compliance.enabled).then(|| {
                vec![
                    ("compliance.enabled", 1.0),
                    ("compliance.zero_freq", zero_hz),
                    ("compliance.zero_damping", zero_zeta),
                    ("compliance.pole_freq", pole_hz),
                    ("compliance.pole_damping", pole_zeta),
                ]
            }),
            Effect::RealPole { pole_hz } if Self::is_electrical_pole(pole_hz, base) => {
                Some(vec![(
                    "motor.inductance",
                    base.resistance / (TAU * pole_hz),
                )])
            }
            Effect::RealPole { pole_hz } => (!x.lag_enabled).then(|| {
                vec![
                    ("extension.lag_enabled", 1.0),
                    ("extension.lag_freq", pole_hz),
                ]
            }),
            Effect::ComplexPole { pole_hz, pole_zeta } => (!x.mode_enabled).then(|| {
                vec![
                    ("extension.mode_enabled", 1.0),
                    ("extension.mode_freq", pole_hz),
                    ("extension.mode_damping", pole_zeta),
                ]
            }),
            Effect::TimeDelay { delay_s } => {
                (x.delay == 0.0).then(|| vec![("extension.delay", delay_s)])
            }
            Effect::Gain { factor } => Some(vec![("amp.gain", base.amp_gain * factor)]),
            Effect::Backlash { width_rad } => {
                (x.backlash == 0.0).then(|| vec![("extension.backlash", width_rad)])
            }
        }
    }

    /// What the effect means physically, for a drive whose baseline is `base`.
    pub fn cause(&self, base: &DriveParams) -> String {
        match *self {
            Effect::ResonancePair {
                zero_hz, pole_hz, ..
            } => {
                let ratio = (pole_hz / zero_hz).powi(2);
                let j_motor = base.inertia / ratio;
                let j_load = base.inertia - j_motor;
                let stiffness = (TAU * zero_hz).powi(2) * j_load;
                format!(
                    "drive or structure compliance: a two-mass drive with total/motor-side inertia ratio {ratio:.1} \
                     ({j_motor:.4} + {j_load:.4} kg.m2) and torsional stiffness {stiffness:.0} N.m/rad"
                )
            }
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
        }
    }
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
            lag[0].0, "extension.lag_enabled",
            "a second lag is a filter"
        );
    }
}
