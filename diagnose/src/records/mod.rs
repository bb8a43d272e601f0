//! Diagnosis from time records: replay the recorded input through the FMUs, measure what the
//! simulation gets wrong per signal (NRMSE, fit %, where in time), analyse a breakaway ramp the
//! thesis's way (Fig. 2.11, eq. 2.2–2.3), name the effects by fitting the FMU to the records,
//! and measure the gain in-sample and on a record the fit never saw.

pub mod data;
pub mod experiment;
pub mod rigid_body;
pub mod shooting;
pub mod uncertainty;
pub mod vocabulary;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use gimbal_physics::{DriveParams, PlantParam};
use identify::record::{breakaway, nrmse, Breakaway};
pub use identify::record::{ColumnMap, Layout};
use identify::timefit::{self, Settings};
use serde::Serialize;

use crate::effects::TwoMass;
use data::DataFinding;
pub use experiment::RECORD_SIGNALS;
use experiment::{where_in_time, Experiment, Loop, Unexplained};
use gimbal_sim::cosim::Fmus;
use gimbal_sim::error::Result;
use gimbal_sim::parameters::{last_wins, named, plant_params, typed, Assignments, PlantValues};
use shooting::{Replay, Segments};
use vocabulary::{vocabulary, Meaning, Vocabulary, BIAS_CAUSE};

/// A breakaway ramp changes the command slowly: at most this (V/s), 1.2 A/s of commanded current.
const MAX_RAMP_RATE: f64 = 0.33;
/// Angle a breakaway must exceed to count as motion (rad): about 20 counts of a 2^16 encoder.
const MOTION_THRESHOLD: f64 = 2e-3;

/// What to diagnose.
pub struct RecordJob<'a> {
    /// The records the fit calibrates on.
    pub records: &'a [PathBuf],
    /// A record held out of the fit, to measure the gain on.
    pub validate: Option<&'a Path>,
    /// Baseline plant parameters.
    pub plant: &'a [(String, f64)],
    /// The controller that ran the closed-loop records: law, filterset, parameters.
    pub controller: &'a [(String, f64)],
    /// Folder with the FMUs.
    pub fmu_dir: &'a Path,
    /// Where the signals are in the files (the same for every record).
    pub layout: Layout<'a>,
    /// Hears how far the fit is (see [`timefit::Progress`]).
    pub progress: &'a timefit::Progress<'a>,
    /// Replay every record in segments of this length (s), each from the measured motion
    /// (multiple shooting), instead of one free run: for a drive held by a loop.
    pub segments: Option<f64>,
}

/// How well a replay fits one measured signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SignalFit {
    /// Normalised RMS error (1).
    pub nrmse: f64,
    /// Matlab `compare`'s fit, 100 (1 − NRMSE) (%).
    pub fit_percent: f64,
    /// Time of the largest error (s).
    pub worst_time_s: f64,
    /// The window holding the central 80 % of the squared error (s).
    pub error_window_s: [f64; 2],
}

/// A hole in a record.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GapReport {
    /// File line of the sample after it.
    pub line: usize,
    /// Time of the sample before (s).
    pub from_s: f64,
    /// Time of the sample after (s).
    pub to_s: f64,
}

/// The breakaway currents of a ramp (thesis eq. 2.2–2.3), commanded current.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BreakawayCurrents {
    /// Current at which motion starts forward (A).
    pub current_positive_a: f64,
    /// Current at which motion starts backward (A).
    pub current_negative_a: f64,
    /// I_c = |I_pos − I_neg| / 2 (A).
    pub breakaway_current_a: f64,
    /// The current-loop bias: minus the midpoint of the two (A).
    pub bias_a: f64,
    /// Static friction torque Kt·I_c (N·m).
    pub static_torque_n_m: f64,
}

/// The breakaway analysis of a slow open-loop ramp, measured and modelled.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BreakawayReport {
    /// The angle signal analysed.
    pub signal: &'static str,
    /// From the record.
    pub measured: BreakawayCurrents,
    /// From the baseline model's replay (`None` when it never moves).
    pub model: Option<BreakawayCurrents>,
}

/// One record: what it is, and how the baseline and the extended model fit it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecordReport {
    /// The file.
    pub file: String,
    /// Open or closed loop.
    #[serde(rename = "loop")]
    pub kind: Loop,
    /// Samples.
    pub points: usize,
    /// Time from the first to the last sample (s).
    pub duration_s: f64,
    /// Holes in the sampling.
    pub gaps: Vec<GapReport>,
    /// Fit of the baseline model per signal.
    pub signals: BTreeMap<String, SignalFit>,
    /// Fit of the extended model per signal.
    pub extended: BTreeMap<String, SignalFit>,
    /// Each signal's measurement noise as estimated from the record (its SI unit).
    pub noise: BTreeMap<String, f64>,
    /// The signals the extended model leaves above their noise (`None` when it leaves noise).
    pub unexplained: Option<BTreeMap<String, Unexplained>>,
    /// Faults of the data itself, found before the fit and compensated (empty when clean).
    pub data_findings: Vec<DataFinding>,
    /// The breakaway analysis, for a slow ramp both ways.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breakaway: Option<BreakawayReport>,
    /// Which outputs a row holds beside its command, and why that was read (open-loop records
    /// with a signal that answers its command at once).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub row_convention: Option<RowConventionReport>,
    /// How the fits above were replayed: one free run, or segments from the measured motion.
    pub replay: Replay,
    /// The same two models replayed the other way, so that a drift can be told from a model
    /// error: the free run beside a fit in segments; segments beside a free run (open-loop
    /// records with a measured motion).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beside: Option<Beside>,
}

/// The fits of the baseline and the extended model replayed as `replay` says.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Beside {
    /// How.
    pub replay: Replay,
    /// Fit of the baseline model per signal.
    pub signals: BTreeMap<String, SignalFit>,
    /// Fit of the extended model per signal.
    pub extended: BTreeMap<String, SignalFit>,
}

/// The row convention a record was replayed with.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RowConventionReport {
    /// `same_row` or `end_of_step`.
    pub convention: data::RowConvention,
    /// The signal that told.
    pub signal: &'static str,
    /// Why, in words.
    pub why: String,
}

/// A named effect.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RecordFinding {
    /// A plant parameter off its baseline.
    Parameter(ParameterFinding),
    /// A structural effect the baseline lacks.
    Structural(StructuralFinding),
}

/// A plant parameter that is off.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterFinding {
    /// Always "parameter".
    pub effect: &'static str,
    /// The parameter.
    pub name: PlantParam,
    /// Its value as found (SI).
    pub value: f64,
    /// Its baseline value (SI).
    pub baseline: f64,
    /// What it means.
    pub cause: &'static str,
    /// Always true: a parameter has no frequency to fall outside the records' band.
    pub within_band: bool,
    /// The BIC change when it was kept (absent for an analysis that is not a fit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta_bic: Option<f64>,
    /// "fit", or the analysis that found it.
    pub source: &'static str,
}

/// A structural effect, in the frequency vocabulary's shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StructuralFinding {
    /// Its name in the vocabulary.
    pub effect: &'static str,
    /// Its parameters.
    pub params: BTreeMap<&'static str, f64>,
    /// The plant FMU parameters that model it.
    pub plant_parameters: BTreeMap<String, f64>,
    /// What it means (for an effect outside the records' band: what they bound).
    pub cause: String,
    /// Whether its frequencies lie inside the records' band (from the longest record's
    /// duration to the finest sampling's Nyquist frequency).
    pub within_band: bool,
    /// The two-mass reading of a compliance pair, when it has a physical one.
    pub physical: Option<TwoMass>,
    /// The BIC change when it was kept.
    pub delta_bic: f64,
    /// Always "fit".
    pub source: &'static str,
}

/// Mean fit before and after the extension.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Gain {
    /// Mean fit % of the baseline model over the records' signals.
    pub baseline_fit_percent: f64,
    /// Mean fit % of the extended model.
    pub extended_fit_percent: f64,
    /// The difference (points).
    pub gain_points: f64,
}

/// The gain in-sample and, with a held-out record, on it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Gains {
    /// On the records the fit saw.
    pub in_sample: Gain,
    /// On the held-out record.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_out: Option<Gain>,
}

/// Chi-square costs of the fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Costs {
    /// Of the baseline (with a seeded bias).
    pub baseline: f64,
    /// With every finding.
    pub extended: f64,
}

/// The diagnosis of time records, as `gimbal diagnose --json` prints it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecordDiagnosis {
    /// Every record the fit saw.
    pub records: Vec<RecordReport>,
    /// The effects named.
    pub findings: Vec<RecordFinding>,
    /// The plant parameters of the extended model.
    pub calibrated_parameters: BTreeMap<PlantParam, f64>,
    /// The gain.
    pub gain: Gains,
    /// The held-out record.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation: Option<RecordReport>,
    /// The rigid body by inverse dynamics, with its uncertainty (records that show a command
    /// and a rate).
    pub rigid_body: Option<rigid_body::RigidBody>,
    /// Every value the output-error fit calibrated, with its uncertainty.
    pub uncertainty: Option<uncertainty::Uncertainty>,
    /// The cost a perfect model would leave.
    pub noise_floor_cost: f64,
    /// Replays the fit ran.
    pub fit_replays: usize,
    /// The costs.
    pub cost: Costs,
}

/// A record with its baseline and extended replays, for plots.
pub struct Replayed {
    /// The record.
    pub experiment: Experiment,
    /// The baseline model's signals.
    pub baseline: Vec<Vec<f64>>,
    /// The extended model's signals.
    pub extended: Vec<Vec<f64>>,
    /// Whether the fit never saw it.
    pub held_out: bool,
}

/// The diagnosis, the replays behind it and the calibrated plant.
pub struct RecordOutcome {
    /// The report.
    pub diagnosis: RecordDiagnosis,
    /// Every record, the held-out one last.
    pub replayed: Vec<Replayed>,
    /// The plant parameters of the extended model, in the order found.
    pub calibrated: PlantValues,
}

/// Per-signal fit of a replay, on the samples the fit uses.
fn signal_fits(e: &Experiment, simulated: &[Vec<f64>]) -> BTreeMap<String, SignalFit> {
    e.signals
        .iter()
        .zip(simulated)
        .enumerate()
        .map(|(i, (name, sim))| {
            let error = e.error(i, sim);
            let kept: Vec<(f64, f64, f64)> = e
                .measured(name)
                .iter()
                .zip(&error)
                .zip(&e.record.time)
                .zip(e.included(i))
                .filter(|(_, keep)| **keep)
                .map(|(((y, err), t), _)| (*y, *err, *t))
                .collect();
            let measured: Vec<f64> = kept.iter().map(|k| k.0).collect();
            let fitted: Vec<f64> = kept.iter().map(|k| k.0 - k.1).collect();
            let (nrmse, fit_percent) = nrmse(&measured, &fitted);
            let squares: Vec<f64> = kept.iter().map(|k| k.1 * k.1).collect();
            let time: Vec<f64> = kept.iter().map(|k| k.2).collect();
            let (worst_time_s, error_window_s) = where_in_time(&time, &squares);
            let fit = SignalFit {
                nrmse,
                fit_percent,
                worst_time_s,
                error_window_s,
            };
            (name.to_string(), fit)
        })
        .collect()
}

/// Mean fit % over signals.
fn mean_fit(signals: &BTreeMap<String, SignalFit>) -> f64 {
    signals.values().map(|s| s.fit_percent).sum::<f64>() / signals.len().max(1) as f64
}

/// The thesis's breakaway analysis of an open-loop ramp, on the commanded current (u_cmd·Ka/R):
/// a current-loop bias shifts the command at which the load moves, both ways alike.
fn breakaway_report(
    e: &Experiment,
    simulated: &[Vec<f64>],
    params: &DriveParams,
) -> Option<BreakawayReport> {
    let u = e.command();
    let both_ways = u.iter().any(|v| *v > 0.0) && u.iter().any(|v| *v < 0.0);
    let slope = e
        .record
        .time
        .windows(2)
        .zip(u.windows(2))
        .map(|(t, v)| ((v[1] - v[0]) / (t[1] - t[0])).abs())
        .fold(0.0, f64::max);
    let signal = ["theta", "theta_meas"]
        .into_iter()
        .find(|s| e.signals.contains(s))?;
    if e.kind != Loop::Open || !both_ways || slope >= MAX_RAMP_RATE {
        return None;
    }
    let commanded: Vec<f64> = u.iter().map(|v| params.commanded_current(*v)).collect();
    let analyse = |th: &[f64]| {
        breakaway(th, &commanded, MOTION_THRESHOLD).map(|b: Breakaway| BreakawayCurrents {
            current_positive_a: b.current_positive,
            current_negative_a: b.current_negative,
            breakaway_current_a: b.current,
            bias_a: -b.offset,
            static_torque_n_m: params.kt * b.current,
        })
    };
    let index = e.signals.iter().position(|s| *s == signal)?;
    Some(BreakawayReport {
        signal,
        measured: analyse(e.measured(signal))?,
        model: analyse(&simulated[index]),
    })
}

/// A clear bias in a breakaway (thesis eq. 2.2) seeds the fit, which then looks for what else is
/// off; returns the seeded bias (A).
fn seeded_bias(breakaway: &BreakawayReport, params: &DriveParams) -> Option<f64> {
    let model = breakaway.model?;
    let bias = breakaway.measured.bias_a - model.bias_a;
    let i_c = breakaway.measured.breakaway_current_a;
    (bias.abs() > 0.02 && bias.abs() > 0.05 * i_c).then_some(params.current_bias + bias)
}

/// The band records see (Hz): from one over the longest record to the Nyquist frequency of the
/// finest median sampling.
fn band(experiments: &[Experiment]) -> (f64, f64) {
    let longest = experiments
        .iter()
        .map(|e| e.record.time[e.record.time.len() - 1] - e.record.time[0])
        .fold(0.0, f64::max);
    let finest = experiments
        .iter()
        .map(|e| data::median_spacing(&e.record.time))
        .fold(f64::INFINITY, f64::min);
    (1.0 / longest, 0.5 / finest)
}

/// Replays of every experiment with `assignments`.
fn replay_all(
    experiments: &[Experiment],
    fmus: &Fmus,
    controller: &[(String, f64)],
    assignments: &[(String, f64)],
) -> Result<Vec<Vec<Vec<f64>>>> {
    experiments
        .iter()
        .map(|e| e.replay(fmus, controller, assignments))
        .collect()
}

/// How long the encoder's 2nd-order rate filter of `p` delays a measured rate (s): 2ζ/ωc.
fn encoder_lag(p: &DriveParams) -> f64 {
    2.0 * p.encoder_filter_damping / (std::f64::consts::TAU * p.encoder_filter_freq)
}

/// The segments a free run's drift is measured over: a second, or a tenth of a shorter record.
const DRIFT_SEGMENT_S: f64 = 1.0;

fn record_report(e: &Experiment, baseline: &[Vec<f64>], extended: &[Vec<f64>]) -> RecordReport {
    let t = &e.record.time;
    RecordReport {
        replay: e.replay_kind(),
        beside: None,
        file: e.path.display().to_string(),
        kind: e.kind,
        points: t.len(),
        duration_s: t[t.len() - 1] - t[0],
        gaps: e
            .record
            .gaps()
            .iter()
            .map(|g| GapReport {
                line: g.line,
                from_s: g.from,
                to_s: g.to,
            })
            .collect(),
        signals: signal_fits(e, baseline),
        extended: signal_fits(e, extended),
        noise: e.noise().map(|(n, v)| (n.to_string(), v)).collect(),
        unexplained: Some(e.unexplained(extended))
            .filter(|u| !u.is_empty())
            .map(|u| u.into_iter().map(|(n, v)| (n.to_string(), v)).collect()),
        data_findings: e.data_findings.clone(),
        breakaway: None,
        row_convention: e.row_convention.map(|(convention, signal)| RowConventionReport {
            convention,
            signal,
            why: match convention {
                data::RowConvention::SameRow => format!(
                    "{signal} moves in the row of each step of u_cmd: a row holds the outputs with its command applied"
                ),
                data::RowConvention::EndOfStep => format!(
                    "{signal} moves one row after each step of u_cmd: a row holds the outputs at the end of the step before, ahead of its command (as fmpy and libcosim record, and most DSP logs); replayed so"
                ),
            },
        }),
    }
}

/// Mean fit % over the records' signals, baseline and extended, and the difference.
fn gain(records: &[&RecordReport]) -> Gain {
    let mean = |of: &dyn Fn(&RecordReport) -> f64| {
        records.iter().map(|r| of(r)).sum::<f64>() / records.len().max(1) as f64
    };
    let before = mean(&|r| mean_fit(&r.signals));
    let after = mean(&|r| mean_fit(&r.extended));
    Gain {
        baseline_fit_percent: before,
        extended_fit_percent: after,
        gain_points: after - before,
    }
}

/// Read the records; gaps are reported on stderr as they are found.
fn read_all(
    paths: impl Iterator<Item = impl AsRef<Path>>,
    layout: Layout,
) -> Result<Vec<Experiment>> {
    paths
        .map(|p| {
            let e = Experiment::load(p.as_ref(), layout)?;
            for g in e.record.gaps() {
                eprintln!(
                    "{}: {} {}: no samples from {} s to {} s; the replay takes the command on a straight line across the gap",
                    e.path.display(),
                    e.record.unit.word(),
                    g.line,
                    g.from,
                    g.to
                );
            }
            Ok(e)
        })
        .collect()
}

/// The baseline plant `plant` replayed with the records' own encoder: when an encoder angle sits
/// on a grid of whole counts and the baseline has an ideal encoder, with that many counts.
fn with_the_records_encoder<'a>(
    plant: &[(String, f64)],
    mut experiments: impl Iterator<Item = &'a Experiment>,
) -> Result<Assignments> {
    let mut plant = plant.to_vec();
    if plant_params(&plant)?.encoder_counts_per_rev == 0 {
        if let Some(counts) = experiments.find_map(Experiment::encoder_counts) {
            plant.extend(named(&[(PlantParam::EncoderCountsPerRev, counts)]));
        }
    }
    Ok(plant)
}

/// How many times the search may start again from parameters it took to the end of their range.
const MAX_WIDENINGS: usize = 4;

/// The parameters `fit` found at an end of the range `vocabulary` searched them in, with their
/// values: the data ask for more than the range allowed.
fn at_the_edge(
    fit: &timefit::Fit,
    vocabulary: &Vocabulary,
) -> Vec<(PlantParam, f64, &'static str)> {
    fit.findings
        .iter()
        .filter_map(|f| {
            let Meaning::Parameter(param, cause) = vocabulary.meanings[f.candidate] else {
                return None;
            };
            let axis = &vocabulary.candidates[f.candidate].axes[0];
            let margin = 0.02 * (axis.hi - axis.lo);
            let at_end = f.x[0] <= axis.lo + margin || f.x[0] >= axis.hi - margin;
            at_end.then_some((param, found_value(f, param)?, cause))
        })
        .collect()
}

/// The value a fitted candidate gives `param`, if it sets it.
fn found_value(f: &timefit::Finding, param: PlantParam) -> Option<f64> {
    f.assignments
        .iter()
        .find(|(n, _)| n == param.name())
        .map(|(_, v)| *v)
}

/// The finding of a fitted candidate.
fn finding(
    meaning: Meaning,
    f: &timefit::Finding,
    base: &DriveParams,
    band: (f64, f64),
) -> RecordFinding {
    match meaning {
        Meaning::Parameter(param, cause) => RecordFinding::Parameter(ParameterFinding {
            effect: "parameter",
            name: param,
            value: found_value(f, param).unwrap_or(f64::NAN),
            baseline: base.get(param),
            cause,
            within_band: true,
            delta_bic: Some(f.delta_bic),
            source: "fit",
        }),
        Meaning::Structural(effect) => {
            let e = effect(&f.x);
            RecordFinding::Structural(StructuralFinding {
                effect: e.name(),
                params: e.params(),
                plant_parameters: f.assignments.iter().cloned().collect(),
                cause: e.cause_within(base, band),
                within_band: e.within_band(band),
                physical: e.two_mass(base),
                delta_bic: f.delta_bic,
                source: "fit",
            })
        }
    }
}

/// The baseline the fit starts from and what it searched again: the rigid body's estimate
/// where the records put the baseline beyond the fit's reach, the bias the breakaway analysis
/// reads, and the parameters the fit took to the end of their range.
struct Seeded {
    /// The baseline's assignments with the seeds after them.
    base: Assignments,
    /// The plant with the seeds.
    params: DriveParams,
    /// The rigid body's start.
    started: PlantValues,
    /// The breakaway analysis's bias.
    bias: Option<f64>,
    /// Every seeded parameter (the vocabulary leaves them as they are).
    seeds: Vec<PlantParam>,
    /// Parameters searched again from the end of their range: parameter, value, cause.
    widened: Vec<(PlantParam, f64, &'static str)>,
}

impl Seeded {
    fn new(
        plant: &Assignments,
        params: &DriveParams,
        rigid: Option<&rigid_body::RigidBody>,
        breakaways: &[Option<BreakawayReport>],
    ) -> Result<Self> {
        let started: PlantValues = match rigid {
            Some(r) if r.fit_starts_here => r.start(params),
            _ => Vec::new(),
        };
        if !started.is_empty() {
            eprintln!(
                "the baseline is beyond the fit's reach of the records (inverse dynamics gives {}): the fit starts from that estimate",
                started
                    .iter()
                    .map(|(n, v)| format!("{n} = {v:.4e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        let mut seeded = Self {
            base: plant.clone(),
            params: *params,
            started: started.clone(),
            bias: None,
            seeds: Vec::new(),
            widened: Vec::new(),
        };
        for &(param, value) in &started {
            seeded.seed(param, value);
        }
        seeded.bias = breakaways
            .iter()
            .flatten()
            .find_map(|b| seeded_bias(b, params));
        if let Some(bias) = seeded.bias {
            seeded.seed(PlantParam::CurrentBias, bias);
        }
        Ok(seeded)
    }

    /// `param` starts the search at `value`.
    fn seed(&mut self, param: PlantParam, value: f64) {
        self.base.extend(named(&[(param, value)]));
        self.params.set(param, value);
        self.seeds.push(param);
    }

    /// Every value calibrated: the rigid body's start, the values searched again from the end
    /// of their range, and the fit's findings (real values only: switches and integers are set,
    /// not calibrated).
    fn fitted(&self, fit: &timefit::Fit) -> Result<PlantValues> {
        let mut found: PlantValues = self
            .started
            .iter()
            .copied()
            .chain(self.widened.iter().map(|&(p, v, _)| (p, v)))
            .collect();
        found.extend(typed(&fit.assignments())?);
        Ok(last_wins(found)
            .into_iter()
            .filter(|(p, _)| p.is_real())
            .collect())
    }

    /// The findings: the seeds the fit did not refine, the last value each widened parameter
    /// was searched from (unless refined since), then the fit's own.
    fn findings(
        &self,
        fit: &timefit::Fit,
        vocabulary: &Vocabulary,
        params: &DriveParams,
        band: (f64, f64),
    ) -> Vec<RecordFinding> {
        let refined = |param: PlantParam| fit.assignments().iter().any(|(n, _)| n == param.name());
        let seeded = |param: PlantParam, value: f64, cause: &'static str, source: &'static str| {
            RecordFinding::Parameter(ParameterFinding {
                effect: "parameter",
                name: param,
                value,
                baseline: params.get(param),
                cause,
                within_band: true,
                delta_bic: None,
                source,
            })
        };
        let mut findings = Vec::new();
        if let (Some(bias), false) = (self.bias, refined(PlantParam::CurrentBias)) {
            findings.push(seeded(
                PlantParam::CurrentBias,
                bias,
                BIAS_CAUSE,
                "breakaway analysis (thesis eq. 2.2)",
            ));
        }
        for &(param, value) in self.started.iter().filter(|(p, _)| !refined(*p)) {
            findings.push(seeded(
                param,
                value,
                rigid_body::cause(param),
                "inverse dynamics",
            ));
        }
        let mut kept_widened: Vec<(PlantParam, f64, &str)> = Vec::new();
        for &(param, value, cause) in self.widened.iter().rev() {
            if !refined(param) && !kept_widened.iter().any(|(p, ..)| *p == param) {
                kept_widened.push((param, value, cause));
            }
        }
        for (param, value, cause) in kept_widened {
            let source = "fit, searched again from the end of its first range";
            findings.push(seeded(param, value, cause, source));
        }
        findings.extend(
            fit.findings
                .iter()
                .map(|f| finding(vocabulary.meanings[f.candidate], f, params, band)),
        );
        findings
    }
}

/// The output-error fit of `experiments` from `seeded`, searched again from any parameter it
/// took to the end of its range (up to [`MAX_WIDENINGS`] times, saying so); counts its replays.
fn fit_widening(
    experiments: &[Experiment],
    fmus: &Fmus,
    controller: &[(String, f64)],
    seeded: &mut Seeded,
    replays: &AtomicUsize,
    progress: &timefit::Progress,
) -> Result<(timefit::Fit, Vocabulary)> {
    let samples: usize = experiments.iter().map(Experiment::residuals).sum();
    let noise: f64 = experiments.iter().map(Experiment::noise_floor).sum();
    let mut widenings = 0;
    loop {
        let vocabulary = vocabulary(&seeded.params, experiments, &seeded.seeds);
        let base = &seeded.base;
        let cost = |extra: &[(String, f64)]| -> std::result::Result<f64, String> {
            replays.fetch_add(1, Ordering::Relaxed);
            let mut a = base.clone();
            a.extend_from_slice(extra);
            experiments
                .iter()
                .map(|e| {
                    e.replay(fmus, controller, &a)
                        .map(|sim| e.cost(&sim))
                        .map_err(|e| e.to_string())
                })
                .sum()
        };
        eprintln!(
            "fitting the plant FMU to {} record(s): {} candidate effects, repeated replays on {} threads...",
            experiments.len(),
            vocabulary.candidates.len(),
            rayon::current_num_threads()
        );
        let fit = timefit::search(
            &vocabulary.candidates,
            &cost,
            samples,
            noise,
            &Settings::default(),
            progress,
        )?;
        let at_edge = at_the_edge(&fit, &vocabulary);
        if at_edge.is_empty() || widenings == MAX_WIDENINGS {
            return Ok((fit, vocabulary));
        }
        widenings += 1;
        for (param, value, cause) in at_edge {
            eprintln!(
                "{param} = {value:.4e} is at the end of the range searched around {:.4e}: searched again from there",
                seeded.params.get(param)
            );
            seeded.seed(param, value);
            seeded.widened.push((param, value, cause));
        }
    }
}

/// What the records are replayed with for their reports: the FMUs, the controller that ran, the
/// baseline plant and the calibrated one, and the encoder's lag (for segments).
struct Models<'a> {
    fmus: &'a Fmus,
    controller: &'a [(String, f64)],
    plant: &'a Assignments,
    calibrated: &'a Assignments,
    rate_lag: f64,
}

impl Models<'_> {
    /// The report of each record the fit saw.
    fn reports(
        &self,
        experiments: &[Experiment],
        baseline: &[Vec<Vec<f64>>],
        extended: &[Vec<Vec<f64>>],
        breakaways: &[Option<BreakawayReport>],
    ) -> Result<Vec<RecordReport>> {
        experiments
            .iter()
            .zip(baseline)
            .zip(extended)
            .zip(breakaways)
            .map(|(((e, b), x), brk)| {
                Ok(RecordReport {
                    breakaway: *brk,
                    beside: self.beside(e)?,
                    ..record_report(e, b, x)
                })
            })
            .collect()
    }

    /// The baseline and the calibrated plant replayed on `e` the other way than the fit
    /// replays it (see [`RecordReport::beside`]); `None` where there is no other way.
    fn beside(&self, e: &Experiment) -> Result<Option<Beside>> {
        let t = &e.record.time;
        let other = match e.replay_kind() {
            Replay::Segments { .. } => None,
            Replay::FreeRun => {
                let seconds = DRIFT_SEGMENT_S.min((t[t.len() - 1] - t[0]) / 10.0);
                match e.segments_of(seconds, self.rate_lag) {
                    Ok(segments) => Some(segments),
                    Err(_) => return Ok(None),
                }
            }
        };
        let replay = other.as_ref().map_or(Replay::FreeRun, Segments::replay);
        let baseline = e.replay_as(self.fmus, self.controller, self.plant, other.as_ref())?;
        let extended = e.replay_as(self.fmus, self.controller, self.calibrated, other.as_ref())?;
        Ok(Some(Beside {
            replay,
            signals: signal_fits(e, &baseline),
            extended: signal_fits(e, &extended),
        }))
    }

    /// The held-out record replayed by the baseline and the calibrated plant, and its report.
    fn held_out(&self, mut experiment: Experiment) -> Result<(RecordReport, Replayed)> {
        let baseline = experiment.replay(self.fmus, self.controller, self.plant)?;
        experiment.exclude_clipping(&baseline);
        let extended = experiment.replay(self.fmus, self.controller, self.calibrated)?;
        let mut report = record_report(&experiment, &baseline, &extended);
        report.beside = self.beside(&experiment)?;
        let replayed = Replayed {
            experiment,
            baseline,
            extended,
            held_out: true,
        };
        Ok((report, replayed))
    }
}

impl Replayed {
    /// Each of `experiments` with its `baseline` and `extended` replays, then the `held_out`
    /// record's.
    fn all(
        experiments: Vec<Experiment>,
        baseline: Vec<Vec<Vec<f64>>>,
        extended: Vec<Vec<Vec<f64>>>,
        held_out: Option<Replayed>,
    ) -> Vec<Replayed> {
        experiments
            .into_iter()
            .zip(baseline)
            .zip(extended)
            .map(|((experiment, baseline), extended)| Replayed {
                experiment,
                baseline,
                extended,
                held_out: false,
            })
            .chain(held_out)
            .collect()
    }
}

/// The records of `job` read (in segments, if asked) and the held-out one, with the encoder's
/// rate lag of the baseline plant.
fn read_job(job: &RecordJob) -> Result<(Vec<Experiment>, Option<Experiment>, f64)> {
    let mut experiments = read_all(job.records.iter(), job.layout)?;
    let mut held_out = read_all(job.validate.into_iter(), job.layout)?.pop();
    let rate_lag = encoder_lag(&plant_params(job.plant)?);
    if let Some(seconds) = job.segments {
        for e in experiments.iter_mut().chain(held_out.iter_mut()) {
            e.shoot(seconds, rate_lag)?;
        }
    }
    Ok((experiments, held_out, rate_lag))
}

/// Diagnose time records.
pub fn diagnose_records(job: &RecordJob) -> Result<RecordOutcome> {
    let (mut experiments, held_out, rate_lag) = read_job(job)?;
    let plant = with_the_records_encoder(job.plant, experiments.iter().chain(held_out.iter()))?;
    let params = plant_params(&plant)?;
    let closed = experiments
        .iter()
        .chain(held_out.iter())
        .any(|e| e.kind == Loop::Closed);
    let fmus = Fmus::load(job.fmu_dir, closed)?;
    let controller = job.controller;
    let baseline = replay_all(&experiments, &fmus, controller, &plant)?;
    for (e, sim) in experiments.iter_mut().zip(&baseline) {
        e.exclude_clipping(sim);
    }
    let breakaways: Vec<Option<BreakawayReport>> = experiments
        .iter()
        .zip(&baseline)
        .map(|(e, sim)| breakaway_report(e, sim, &params))
        .collect();
    let rigid = rigid_body::estimate(&experiments, &params);
    let mut seeded = Seeded::new(&plant, &params, rigid.as_ref(), &breakaways)?;
    let replays = AtomicUsize::new(0);
    let (fit, vocabulary) = fit_widening(
        &experiments,
        &fmus,
        controller,
        &mut seeded,
        &replays,
        job.progress,
    )?;
    let mut extended_assignments = seeded.base.clone();
    extended_assignments.extend(fit.assignments());
    let calibrated = last_wins(extended_assignments);
    let extended = replay_all(&experiments, &fmus, controller, &calibrated)?;
    let fitted = seeded.fitted(&fit)?;
    let uncertainty =
        uncertainty::of_the_fit(&experiments, &fmus, controller, &calibrated, &fitted)?;
    let findings = seeded.findings(&fit, &vocabulary, &params, band(&experiments));
    let models = Models {
        fmus: &fmus,
        controller,
        plant: &plant,
        calibrated: &calibrated,
        rate_lag,
    };
    let records = models.reports(&experiments, &baseline, &extended, &breakaways)?;
    let in_sample = gain(&records.iter().collect::<Vec<_>>());
    let noise = experiments.iter().map(Experiment::noise_floor).sum();
    let held_out = held_out.map(|e| models.held_out(e)).transpose()?;
    let (validation, held_out) = held_out.unzip();
    let replayed = Replayed::all(experiments, baseline, extended, held_out);
    let diagnosis = RecordDiagnosis {
        records,
        findings,
        calibrated_parameters: typed(&calibrated)?.into_iter().collect(),
        gain: Gains {
            in_sample,
            held_out: validation.as_ref().map(|v| gain(&[v])),
        },
        validation,
        rigid_body: rigid,
        uncertainty,
        noise_floor_cost: noise,
        fit_replays: replays.load(Ordering::Relaxed),
        cost: Costs {
            baseline: fit.baseline_cost,
            extended: fit.cost,
        },
    };
    Ok(RecordOutcome {
        diagnosis,
        replayed,
        calibrated: typed(&calibrated)?,
    })
}
