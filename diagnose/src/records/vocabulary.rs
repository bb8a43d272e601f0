//! What a time record can show, as candidates for [`identify::timefit::search`]: plant
//! parameters that are off, and structural effects the baseline lacks, each put into the plant
//! FMU through [`Effect::plant_parameters`] so the fit runs the FMU itself.

use gimbal_physics::{DriveParams, PlantParam, PlantParam as P};
use identify::timefit::{Assignments, Axis, Candidate};

use super::experiment::{Experiment, Loop};
use crate::effects::Effect;
use gimbal_sim::parameters::named;

/// A plant parameter is searched as a factor on its baseline, from 1/4 to 4 (log-uniform): past
/// the 0.3–3 a diagnosis is asked to recover, so the truth is never at the edge.
pub(crate) const FACTOR_RANGE: f64 = 4.0;
/// The current-loop bias is searched within ± this (A).
const BIAS_RANGE: f64 = 0.5;
/// Scan points of an axis: most plant parameters and the modes have smooth costs; latency and
/// backlash in a closed loop and static friction have narrow basins among other dips, so their
/// axes are scanned finely.
const COARSE_SCAN: usize = 7;
const FINE_SCAN: usize = 25;
/// Longest latency searched (s).
const MAX_DELAY: f64 = 10e-3;
/// Widest backlash searched (rad).
const MAX_BACKLASH: f64 = 10e-3;

/// The plant parameters a record can show, what each means, and how finely it is scanned:
/// static friction acts only at the instants the load breaks away, so its cost has a narrow,
/// kinked basin.
const PARAMETERS: &[(PlantParam, &str, usize)] = &[
    (
        P::FrictionStatic,
        "static friction: the torque that breaks the load away",
        FINE_SCAN,
    ),
    (
        P::FrictionCoulomb,
        "Coulomb friction: the sliding torque",
        COARSE_SCAN,
    ),
    (
        P::FrictionViscous,
        "viscous friction: torque growing with the rate",
        COARSE_SCAN,
    ),
    (
        P::FrictionCoulombNeg,
        "Coulomb friction in the negative direction: the sliding torque moving backward",
        COARSE_SCAN,
    ),
    (
        P::FrictionViscousNeg,
        "viscous friction in the negative direction: torque growing with the rate backward",
        COARSE_SCAN,
    ),
    (P::CurrentBias, BIAS_CAUSE, COARSE_SCAN),
    (P::LoadInertia, "the load inertia", COARSE_SCAN),
    (P::AmpGain, "the servo amplifier gain", COARSE_SCAN),
    (
        P::AmpBusVoltage,
        "the bus voltage: where the amplifier saturates",
        COARSE_SCAN,
    ),
];

/// What a current-loop bias means.
pub const BIAS_CAUSE: &str =
    "a current-loop bias: an offset current at standstill (thesis Fig. 2.11)";

/// A structural effect from a candidate's coordinates.
pub type EffectOf = fn(&[f64]) -> Effect;

/// What a candidate is, for the report.
#[derive(Clone, Copy, Debug)]
pub enum Meaning {
    /// A plant parameter off its baseline: its name and what it is.
    Parameter(PlantParam, &'static str),
    /// A structural effect, from the candidate's coordinates.
    Structural(EffectOf),
}

/// The candidates and their meanings, in the same order.
pub struct Vocabulary {
    /// For the search.
    pub candidates: Vec<Candidate<'static>>,
    /// For the report.
    pub meanings: Vec<Meaning>,
}

/// An axis on the square root of a size from 0 to `max`: as fine at small sizes as it needs to be
/// (0.5 ms of latency to a few percent) while 0, no effect, stays in range.
fn root_axis(max: f64) -> Axis {
    Axis {
        lo: 0.0,
        hi: max.sqrt(),
        start: 0.0,
        points: FINE_SCAN,
        square_root: true,
    }
}

fn log_axis(lo: f64, hi: f64, start: f64) -> Axis {
    Axis {
        lo: lo.ln(),
        hi: hi.ln(),
        start: start.ln(),
        points: COARSE_SCAN,
        square_root: false,
    }
}

/// The vocabulary for `experiments` around the baseline `base`: structural effects only where
/// a record can show them (the measured rate or angle, or a closed loop that feeds on them;
/// modes, latency, zeros and the high-pass need the measured rate), and only when the baseline
/// lacks them.
/// `seeded` names the parameters another analysis has already set in `base` (the breakaway's
/// bias): their candidates refine that value.
pub fn vocabulary(
    base: &DriveParams,
    experiments: &[Experiment],
    seeded: &[PlantParam],
) -> Vocabulary {
    let mut v = Vocabulary {
        candidates: Vec::new(),
        meanings: Vec::new(),
    };
    v.offer_parameters(base, seeded);
    v.offer_structural(base, experiments);
    v
}

impl Vocabulary {
    /// The plant parameters of [`PARAMETERS`] the baseline `base` has, each searched around its
    /// value (`seeded` ones refine the value they were seeded with).
    fn offer_parameters(&mut self, base: &DriveParams, seeded: &[PlantParam]) {
        for &(param, cause, points) in PARAMETERS {
            // The negative direction's friction is its own parameter only on an asymmetric baseline.
            let negative = matches!(param, P::FrictionCoulombNeg | P::FrictionViscousNeg);
            if negative && !base.friction_asymmetric {
                continue;
            }
            let baseline = base.get(param);
            let (axis, to_value): (Axis, Box<dyn Fn(f64) -> f64 + Sync>) =
                if param == P::CurrentBias {
                    (
                        Axis {
                            lo: -BIAS_RANGE,
                            hi: BIAS_RANGE,
                            start: 0.0,
                            points,
                            square_root: false,
                        },
                        Box::new(move |x| baseline + x),
                    )
                } else if baseline > 0.0 {
                    (
                        Axis {
                            lo: -FACTOR_RANGE.ln(),
                            hi: FACTOR_RANGE.ln(),
                            start: 0.0,
                            points,
                            square_root: false,
                        },
                        Box::new(move |x| baseline * x.exp()),
                    )
                } else {
                    continue;
                };
            self.candidates.push(Candidate {
                name: param.name().to_string(),
                axes: vec![axis],
                assign: Box::new(move |x| named(&[(param, to_value(x[0]))])),
                start_is_baseline: !seeded.contains(&param),
            });
            self.meanings.push(Meaning::Parameter(param, cause));
        }
    }

    /// The structural effects the baseline lacks, where a record of `experiments` shows them.
    fn offer_structural(&mut self, base: &DriveParams, experiments: &[Experiment]) {
        let sees = |signals: &[&str]| {
            experiments
                .iter()
                .any(|e| e.kind == Loop::Closed || e.signals.iter().any(|s| signals.contains(s)))
        };
        let rate = sees(&["omega_meas"]);
        let structural: [(bool, Vec<Axis>, EffectOf); 7] = [
            (rate, vec![root_axis(MAX_DELAY)], |x| Effect::TimeDelay {
                delay_s: x[0] * x[0],
            }),
            (
                sees(&["omega_meas", "theta_meas"]),
                vec![root_axis(MAX_BACKLASH)],
                |x| Effect::Backlash {
                    width_rad: x[0] * x[0],
                },
            ),
            (
                rate,
                vec![log_axis(5.0, 300.0, 60.0), log_axis(0.01, 1.0, 0.1)],
                |x| Effect::ComplexPole {
                    pole_hz: x[0].exp(),
                    pole_zeta: x[1].exp(),
                },
            ),
            (
                true,
                vec![
                    log_axis(2.0, 100.0, 10.0),
                    log_axis(1.2, 100.0, 10.0),
                    log_axis(0.02, 1.0, 0.2),
                    log_axis(0.02, 1.0, 0.2),
                ],
                two_mass_drive,
            ),
            (rate, vec![log_axis(1.0, 300.0, 20.0)], |x| {
                Effect::RealZero {
                    zero_hz: x[0].exp(),
                }
            }),
            (rate, vec![log_axis(1.0, 300.0, 20.0)], |x| {
                Effect::RhpZero {
                    zero_hz: x[0].exp(),
                }
            }),
            (rate, vec![log_axis(0.02, 20.0, 0.5)], |x| {
                Effect::HighPass {
                    corner_hz: x[0].exp(),
                }
            }),
        ];
        for (visible, axes, effect) in structural {
            let base = *base;
            // Offered only where the record shows it and the baseline lacks it.
            let at_start = effect(&axes.iter().map(|a| a.start).collect::<Vec<_>>());
            if !(visible && at_start.plant_parameters(&base).is_some()) {
                continue;
            }
            // A latency or a backlash starts at none; a mode or a zero is there wherever it is.
            let start_is_baseline = at_start.is_nil();
            self.candidates.push(Candidate {
                name: effect(&[0.0; 4]).name().to_string(),
                axes,
                assign: Box::new(move |x| assignments(effect(x), &base)),
                start_is_baseline,
            });
            self.meanings.push(Meaning::Structural(effect));
        }
    }
}

/// A two-mass drive (the thesis's pseudo dynamics, eq. 2.1) from its coordinates: the
/// anti-resonance frequency, the inertia ratio total/motor side (the resonance is at
/// f_zero·√ratio) and the two dampings.
fn two_mass_drive(x: &[f64]) -> Effect {
    let (zero, ratio) = (x[0].exp(), x[1].exp());
    Effect::ResonancePair {
        zero_hz: zero,
        zero_zeta: x[2].exp(),
        pole_hz: zero * ratio.sqrt(),
        pole_zeta: x[3].exp(),
    }
}

/// The plant assignments of a structural effect the baseline lacks.
pub fn assignments(effect: Effect, base: &DriveParams) -> Assignments {
    named(
        &effect
            .plant_parameters(base)
            .expect("offered only when the baseline lacks it"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn experiment(dir: &std::path::Path, header: &str) -> Experiment {
        let path = dir.join(format!("{}.csv", header.replace(',', "_")));
        let rows: String = (0..60)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let cells = header.split(',').count() - 1;
                format!(
                    "{t}{}\n",
                    format!(",{}", (k as f64 * 0.37).sin()).repeat(cells)
                )
            })
            .collect();
        std::fs::write(&path, format!("{header}\n{rows}")).unwrap();
        Experiment::read(&path).unwrap()
    }

    fn names(v: &Vocabulary) -> Vec<String> {
        v.candidates.iter().map(|c| c.name.clone()).collect()
    }

    #[test]
    fn structural_effects_are_offered_only_where_a_record_shows_them() {
        let dir = tempfile::tempdir().unwrap();
        let base = DriveParams::default();
        let angle_only = [experiment(dir.path(), "time,u_cmd,theta,current")];
        let v = vocabulary(&base, &angle_only, &[]);
        let offered = names(&v);
        assert!(
            offered.iter().any(|n| n == "friction.coulomb")
                && offered.iter().any(|n| n == "resonance_pair")
        );
        for hidden in ["time_delay", "backlash", "complex_pole"] {
            assert!(
                !offered.iter().any(|n| n == hidden),
                "{hidden} needs the encoder's signals"
            );
        }
        let closed = [experiment(dir.path(), "time,rate_cmd,omega_meas")];
        let offered = names(&vocabulary(&base, &closed, &[]));
        for shown in ["time_delay", "backlash", "complex_pole", "resonance_pair"] {
            assert!(offered.iter().any(|n| n == shown), "{shown}");
        }
        let mut compliant = base;
        compliant.compliance.enabled = true;
        let offered = names(&vocabulary(&compliant, &closed, &[]));
        assert!(
            !offered.iter().any(|n| n == "resonance_pair"),
            "the baseline has it already"
        );
    }

    #[test]
    fn a_structural_candidate_assigns_the_plant_parameters_of_its_effect() {
        let dir = tempfile::tempdir().unwrap();
        let closed = [experiment(dir.path(), "time,rate_cmd,omega_meas")];
        let base = DriveParams::default();
        let v = vocabulary(&base, &closed, &[]);
        let i = v
            .candidates
            .iter()
            .position(|c| c.name == "time_delay")
            .unwrap();
        let x = [1.5e-3f64.sqrt()];
        let assigned = (v.candidates[i].assign)(&x);
        assert_eq!(assigned, vec![("extension.delay".to_string(), 1.5e-3)]);
        let Meaning::Structural(effect) = v.meanings[i] else {
            panic!("a structural meaning")
        };
        assert_eq!(effect(&x), Effect::TimeDelay { delay_s: 1.5e-3 });
    }
}
