//! The effects a time record can show, as candidates for [`identify::timefit::search`]: plant
//! parameters that are off, and structural effects the baseline lacks, each mapped onto plant
//! FMU parameters so the fit runs the FMU itself.

use gimbal_physics::DriveParams;
use identify::effects::Kind;
use identify::timefit::{Assignments, Axis, Candidate};
use serde_json::{json, Map, Value};

use crate::replay::{Experiment, Loop};

/// A plant parameter is searched as a factor on its baseline, from 1/4 to 4 (log-uniform): past
/// the 0.3–3 a diagnosis is asked to recover, so the truth is never at the edge.
const FACTOR_RANGE: f64 = 4.0;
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
const PARAMETERS: &[(&str, &str, usize)] = &[
    (
        "friction.static",
        "static friction: the torque that breaks the load away",
        FINE_SCAN,
    ),
    (
        "friction.coulomb",
        "Coulomb friction: the sliding torque",
        COARSE_SCAN,
    ),
    (
        "friction.viscous",
        "viscous friction: torque growing with the rate",
        COARSE_SCAN,
    ),
    (
        "current.bias",
        "a current-loop bias: an offset current at standstill (thesis Fig. 2.11)",
        COARSE_SCAN,
    ),
    ("load.inertia", "the load inertia", COARSE_SCAN),
    ("amp.gain", "the servo amplifier gain", COARSE_SCAN),
    (
        "amp.bus_voltage",
        "the bus voltage: where the amplifier saturates",
        COARSE_SCAN,
    ),
];

/// What a candidate is, for the report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Meaning {
    /// A plant parameter off its baseline.
    Parameter(&'static str, &'static str),
    /// A structural effect of the vocabulary.
    Structural(Structural),
}

/// Structural effects the baseline lacks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Structural {
    /// Latency in the measured rate (`extension.delay`).
    TimeDelay,
    /// Play between load and encoder (`extension.backlash`).
    Backlash,
    /// A lone mode on the measured rate (`extension.mode_*`).
    ComplexPole,
    /// A two-mass drive (`compliance.*`).
    ResonancePair,
}

/// The candidates and their meanings, in the same order.
pub struct Vocabulary<'a> {
    /// For the search.
    pub candidates: Vec<Candidate<'a>>,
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
    }
}

fn log_axis(lo: f64, hi: f64, start: f64) -> Axis {
    Axis {
        lo: lo.ln(),
        hi: hi.ln(),
        start: start.ln(),
        points: COARSE_SCAN,
    }
}

/// The vocabulary for `experiments` around the baseline `base`: structural effects only where
/// a record can show them (the measured rate or angle, or a closed loop that feeds on them;
/// modes and latency need the measured rate), and only when the baseline lacks them.
/// `seeded` names the parameters another analysis has already set in `base` (the breakaway's
/// bias): their candidates refine that value.
pub fn vocabulary(
    base: &DriveParams,
    experiments: &[Experiment],
    seeded: &[&str],
) -> Vocabulary<'static> {
    let mut v = Vocabulary {
        candidates: Vec::new(),
        meanings: Vec::new(),
    };
    for &(name, cause, points) in PARAMETERS {
        let baseline = base.get(name).expect("a plant parameter");
        let (axis, to_value): (Axis, Box<dyn Fn(f64) -> f64 + Sync>) = if name == "current.bias" {
            (
                Axis {
                    lo: -BIAS_RANGE,
                    hi: BIAS_RANGE,
                    start: 0.0,
                    points,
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
                },
                Box::new(move |x| baseline * x.exp()),
            )
        } else {
            continue;
        };
        v.candidates.push(Candidate {
            name: name.to_string(),
            axes: vec![axis],
            assign: Box::new(move |x| vec![(name.to_string(), to_value(x[0]))]),
            refines_seed: seeded.contains(&name),
        });
        v.meanings.push(Meaning::Parameter(name, cause));
    }
    let sees = |signals: &[&str]| {
        experiments
            .iter()
            .any(|e| e.kind == Loop::Closed || e.signals.iter().any(|s| signals.contains(s)))
    };
    let rate = sees(&["omega_meas"]);
    let x = base.extension;
    if rate && x.delay == 0.0 {
        push(
            &mut v,
            Structural::TimeDelay,
            vec![root_axis(MAX_DELAY)],
            |x| vec![("extension.delay".into(), x[0] * x[0])],
        );
    }
    if sees(&["omega_meas", "theta_meas"]) && x.backlash == 0.0 {
        push(
            &mut v,
            Structural::Backlash,
            vec![root_axis(MAX_BACKLASH)],
            |x| vec![("extension.backlash".into(), x[0] * x[0])],
        );
    }
    if rate && !x.mode_enabled {
        push(
            &mut v,
            Structural::ComplexPole,
            vec![log_axis(5.0, 300.0, 60.0), log_axis(0.01, 1.0, 0.1)],
            |x| {
                vec![
                    ("extension.mode_enabled".into(), 1.0),
                    ("extension.mode_freq".into(), x[0].exp()),
                    ("extension.mode_damping".into(), x[1].exp()),
                ]
            },
        );
    }
    if !base.compliance.enabled {
        push(
            &mut v,
            Structural::ResonancePair,
            vec![
                log_axis(2.0, 100.0, 10.0),
                log_axis(1.2, 100.0, 10.0),
                log_axis(0.02, 1.0, 0.2),
                log_axis(0.02, 1.0, 0.2),
            ],
            resonance_assignments,
        );
    }
    v
}

/// A two-mass drive (the thesis's pseudo dynamics, eq. 2.1): anti-resonance frequency, inertia
/// ratio total/motor side (the resonance is at f_zero·√ratio) and the two dampings.
fn resonance_assignments(x: &[f64]) -> Assignments {
    let (zero, ratio) = (x[0].exp(), x[1].exp());
    vec![
        ("compliance.enabled".into(), 1.0),
        ("compliance.zero_freq".into(), zero),
        ("compliance.zero_damping".into(), x[2].exp()),
        ("compliance.pole_freq".into(), zero * ratio.sqrt()),
        ("compliance.pole_damping".into(), x[3].exp()),
    ]
}

fn push(v: &mut Vocabulary, kind: Structural, axes: Vec<Axis>, assign: fn(&[f64]) -> Assignments) {
    v.candidates.push(Candidate {
        name: structural_name(kind).to_string(),
        axes,
        assign: Box::new(assign),
        refines_seed: false,
    });
    v.meanings.push(Meaning::Structural(kind));
}

fn structural_name(kind: Structural) -> &'static str {
    match kind {
        Structural::TimeDelay => Kind::TimeDelay.name(),
        Structural::Backlash => "backlash",
        Structural::ComplexPole => Kind::ComplexPole.name(),
        Structural::ResonancePair => Kind::ResonancePair.name(),
    }
}

fn value_of(assignments: &[(String, f64)], name: &str) -> f64 {
    assignments
        .iter()
        .find(|(n, _)| n == name)
        .map_or(f64::NAN, |(_, v)| *v)
}

/// The JSON of a finding: `{"effect":"parameter","name",...}` for a parameter, the frequency
/// vocabulary's shape (`params`, `plant_parameters`) for a structural effect.
pub fn finding_json(
    meaning: Meaning,
    assignments: &[(String, f64)],
    base: &DriveParams,
    delta_bic: f64,
) -> Value {
    let plant: Map<String, Value> = assignments
        .iter()
        .map(|(n, v)| (n.clone(), json!(v)))
        .collect();
    match meaning {
        Meaning::Parameter(name, cause) => json!({
            "effect": "parameter", "name": name, "value": value_of(assignments, name),
            "baseline": base.get(name), "cause": cause, "delta_bic": delta_bic,
        }),
        Meaning::Structural(kind) => {
            let a = |n: &str| value_of(assignments, n);
            let (params, cause) = match kind {
                Structural::TimeDelay => (
                    json!({"delay_s": a("extension.delay")}),
                    format!(
                        "sampling and computation latency of {:.3} ms in the measured rate",
                        a("extension.delay") * 1e3
                    ),
                ),
                Structural::Backlash => (
                    json!({"width_rad": a("extension.backlash")}),
                    format!(
                        "backlash: {:.3} mrad ({:.4} deg) of play between load and encoder, crossed at every reversal",
                        a("extension.backlash") * 1e3,
                        a("extension.backlash").to_degrees()
                    ),
                ),
                Structural::ComplexPole => (
                    json!({"pole_hz": a("extension.mode_freq"), "pole_zeta": a("extension.mode_damping")}),
                    format!(
                        "a lone lightly damped mode or a 2nd-order filter at {:.1} Hz, damping {:.3}, in the measured rate",
                        a("extension.mode_freq"),
                        a("extension.mode_damping")
                    ),
                ),
                Structural::ResonancePair => {
                    let ratio = (a("compliance.pole_freq") / a("compliance.zero_freq")).powi(2);
                    (
                        json!({"zero_hz": a("compliance.zero_freq"), "zero_zeta": a("compliance.zero_damping"),
                               "pole_hz": a("compliance.pole_freq"), "pole_zeta": a("compliance.pole_damping")}),
                        format!(
                            "drive or structure compliance: a two-mass drive, anti-resonance {:.1} Hz, resonance {:.1} Hz, \
                             total/motor-side inertia ratio {ratio:.1}",
                            a("compliance.zero_freq"),
                            a("compliance.pole_freq")
                        ),
                    )
                }
            };
            json!({"effect": structural_name(kind), "params": params, "plant_parameters": plant,
                   "cause": cause, "delta_bic": delta_bic})
        }
    }
}
