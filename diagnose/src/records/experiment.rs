//! A time record as an experiment to replay: the recorded command drives the plant FMU (an
//! open-loop record, `u_cmd`) or the closed loop of both FMUs (a closed-loop record,
//! `rate_cmd`), and the simulated signals come back at the record's sample times.

use std::path::{Path, PathBuf};

use identify::diagnose::{central_band, NOISE_RATIO};
use identify::record::{Layout, TimeRecord};

use super::data::{self, DataFinding, RowConvention};
use super::shooting::{Replay, Segments};
use gimbal_sim::cosim::{record_read, Coupling, Exchange, Fmus, Order, Probe, Read, Rig};
use gimbal_sim::error::{Error, Result, Setting};
use gimbal_sim::parameters::Assignments;

/// Plant outputs a record may hold.
pub const PLANT_SIGNALS: &[&str] = &["theta", "theta_meas", "omega", "omega_meas", "current"];

/// The signals a record's columns may be: its time, the plant's and the controller's inputs and
/// the measured outputs (what `--columns SIGNAL=COLUMN` accepts).
pub const RECORD_SIGNALS: &[&str] = &[
    "time",
    "u_cmd",
    "rate_cmd",
    "tau_ext",
    "omega_base",
    "theta",
    "theta_meas",
    "omega",
    "omega_meas",
    "current",
];

/// Inputs a record may carry that a replay does not drive yet.
const UNREPLAYED_INPUTS: &[&str] = &["omega_base"];

/// How a record was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Loop {
    /// `u_cmd` drove the plant.
    Open,
    /// `rate_cmd` drove the controller, whose `u_cmd` drove the plant.
    Closed,
}

impl Loop {
    /// "open" or "closed".
    pub fn as_str(self) -> &'static str {
        match self {
            Loop::Open => "open",
            Loop::Closed => "closed",
        }
    }
}

/// The coupling of a replayed closed loop: Gauss-Seidel at every controller sample, the DSP's
/// own timing, whatever the record's sampling.
const REPLAY: Coupling = Coupling {
    order: Order::GaussSeidel,
    exchange: Exchange::AtSamples,
};

/// One record and how to replay it.
pub struct Experiment {
    /// Where it came from.
    pub path: PathBuf,
    /// The samples.
    pub record: TimeRecord,
    /// Open or closed loop.
    pub kind: Loop,
    /// The recorded command (`u_cmd` or `rate_cmd`), applied from each sample on.
    command: Vec<f64>,
    /// Measured signals the simulation is compared on (`u_cmd` too, in closed loop).
    pub signals: Vec<&'static str>,
    /// Each measured signal's noise variance as estimated from the record, and the variance its
    /// errors are divided by (the noise's, or a floor for a noise-free record).
    noise: Vec<(f64, f64)>,
    /// Per signal, the samples the fit uses (a clipped sensor's samples at its limit are not).
    included: Vec<Vec<bool>>,
    /// The first sample after each gap: what the command did in a gap is unknown, so an angle's
    /// error after it carries an unknown constant.
    after_gaps: Vec<usize>,
    /// The times the replay runs through: the record's, and in each gap points at the median
    /// spacing, where the command is the straight line between the gap's ends.
    replay_times: Vec<f64>,
    /// The command at those times, and which of them are the record's samples.
    replay_command: Vec<f64>,
    /// The known external torque on the load at those times (N·m), where the record has it.
    replay_tau_ext: Option<Vec<f64>>,
    recorded: Vec<usize>,
    /// Faults of the data found in the record, compensated.
    pub data_findings: Vec<DataFinding>,
    /// Which outputs a row holds beside its command (open loop), and the signal that told.
    pub row_convention: Option<(RowConvention, &'static str)>,
    /// Where the replay starts again from the measured motion (`None`: one free run).
    segments: Option<Segments>,
}

/// Signals a sensor measures, which may clip (the logged DSP command saturates at its own
/// modelled limit).
const SENSORS: &[&str] = PLANT_SIGNALS;

/// Signals that integrate the rate: an error in them does not die out.
const ANGLES: &[&str] = &["theta", "theta_meas"];

impl Experiment {
    /// Read `path`, its columns named after the signals, and work out what it is.
    pub fn read(path: &Path) -> Result<Self> {
        Self::load(path, Layout::default())
    }

    /// Read `path` laid out as `layout` says and work out what it is: a `rate_cmd` column makes
    /// it closed loop (its `u_cmd`, if any, is then a measured signal), else it needs `u_cmd`.
    pub fn load(path: &Path, layout: Layout) -> Result<Self> {
        let mut record =
            TimeRecord::load(path, layout, RECORD_SIGNALS).map_err(|e| e.to_string())?;
        if let Some(input) = UNREPLAYED_INPUTS
            .iter()
            .find(|s| record.column(s).is_some())
        {
            return Err(format!(
                "{}: {input} is a disturbance input that the replay does not drive yet: leave it out of the record (frf-estimate takes it)",
                path.display()
            )
            .into());
        }
        let mut data_findings = align(&mut record);
        data_findings.extend(record.gaps().iter().map(|g| DataFinding::Gap {
            signal: "time",
            line: g.line,
            from_s: g.from,
            to_s: g.to,
        }));
        let (kind, command) = Self::input(&record, path)?;
        let signals = Self::compared_signals(&record, kind, path)?;
        let noise = Self::noise_of(&record, &signals, &mut data_findings);
        let included = vec![vec![true; record.time.len()]; signals.len()];
        let after_gaps: Vec<usize> = record
            .gaps()
            .iter()
            .map(|g| record.time.partition_point(|t| *t < g.to))
            .collect();
        let (replay_times, replay_command, recorded) = bridged(&record.time, &command, &after_gaps);
        let replay_tau_ext = record
            .column("tau_ext")
            .map(|tau| bridged(&record.time, tau, &after_gaps).1);
        let row_convention = match kind {
            Loop::Open => data::row_convention(&record),
            Loop::Closed => None,
        };
        Ok(Self {
            path: path.to_path_buf(),
            record,
            kind,
            command,
            signals,
            noise,
            included,
            after_gaps,
            replay_times,
            replay_command,
            replay_tau_ext,
            recorded,
            data_findings,
            row_convention,
            segments: None,
        })
    }

    /// Whether `record` is of a closed loop (it has `rate_cmd`) or an open one (`u_cmd`), and
    /// that command.
    fn input(record: &TimeRecord, path: &Path) -> Result<(Loop, Vec<f64>)> {
        match (record.column("rate_cmd"), record.column("u_cmd")) {
            (Some(r), _) => Ok((Loop::Closed, r.to_vec())),
            (None, Some(u)) => Ok((Loop::Open, u.to_vec())),
            (None, None) => Err(format!(
                "{}: no input column: an open-loop record needs u_cmd, a closed-loop one rate_cmd",
                path.display()
            )
            .into()),
        }
    }

    /// The signals of `record` a replay is compared with: the plant's, and a closed loop's
    /// `u_cmd`; an error when there is none.
    fn compared_signals(record: &TimeRecord, kind: Loop, path: &Path) -> Result<Vec<&'static str>> {
        let mut signals: Vec<&'static str> = PLANT_SIGNALS
            .iter()
            .copied()
            .filter(|s| record.column(s).is_some())
            .collect();
        if kind == Loop::Closed && record.column("u_cmd").is_some() {
            signals.push("u_cmd");
        }
        if signals.is_empty() {
            return Err(format!(
                "{}: no measured signal (one of {}{})",
                path.display(),
                PLANT_SIGNALS.join(", "),
                if kind == Loop::Closed { ", u_cmd" } else { "" }
            )
            .into());
        }
        Ok(signals)
    }

    /// Each signal's noise variance and weight, at least a quantised sensor's own q²/12 (the
    /// quantisation found is added to `data_findings`).
    fn noise_of(
        record: &TimeRecord,
        signals: &[&'static str],
        data_findings: &mut Vec<DataFinding>,
    ) -> Vec<(f64, f64)> {
        signals
            .iter()
            .map(|s| {
                let y = record.column(s).expect("listed");
                let (noise, weight) = noise_variance(y, &vec![true; y.len()]);
                match data::quantum(y).filter(|_| SENSORS.contains(s)) {
                    Some(step) => {
                        data_findings.push(DataFinding::Quantized {
                            signal: s.to_string(),
                            step,
                        });
                        let q = step * step / 12.0;
                        (noise.max(q), weight.max(q))
                    }
                    None => (noise, weight),
                }
            })
            .collect()
    }

    /// Segments of about `seconds` for this record, each to start from the measured motion
    /// (a measured rate lagging it by `rate_lag_s`); only an open-loop record can be replayed
    /// so (a closed loop's controller has states of its own that the record does not show).
    pub fn segments_of(&self, seconds: f64, rate_lag_s: f64) -> Result<Segments> {
        if self.kind == Loop::Closed {
            return Err(Error::setting(
                Setting::Segments,
                "replays a record whose command drove the plant (u_cmd); a closed-loop record (rate_cmd) runs the controller FMU, whose states no record shows",
            )
            .within(self.path.display().to_string()));
        }
        Segments::of(
            &self.record,
            &self.after_gaps,
            seconds,
            rate_lag_s,
            &self.path.display().to_string(),
        )
    }

    /// Replay this record in segments of about `seconds` from now on (multiple shooting).
    pub fn shoot(&mut self, seconds: f64, rate_lag_s: f64) -> Result<()> {
        self.segments = Some(self.segments_of(seconds, rate_lag_s)?);
        Ok(())
    }

    /// How [`Experiment::replay`] replays this record.
    pub fn replay_kind(&self) -> Replay {
        self.segments
            .as_ref()
            .map_or(Replay::FreeRun, Segments::replay)
    }

    /// Leave out of the fit every sensor signal's samples flat at a limit the baseline model's
    /// replay `baseline` crosses (a clipping sensor; rates, currents and a logged command, not
    /// angles), and report them.
    pub fn exclude_clipping(&mut self, baseline: &[Vec<f64>]) {
        for (i, name) in self.signals.iter().enumerate() {
            // An encoder counts on and never clips: an angle flat at its extreme is the load
            // stopped at a turn, and a baseline that turns elsewhere would call it a clip.
            if !SENSORS.contains(name) || ANGLES.contains(name) {
                continue;
            }
            let y = self.record.column(name).expect("a listed signal");
            // A quantised signal repeats its values by nature: only the model can tell a clip.
            let quantized = self
                .data_findings
                .iter()
                .any(|f| matches!(f, DataFinding::Quantized { signal, .. } if signal == name));
            let noisy = !quantized && self.noise[i].0.sqrt() > 1e-6 * variance_of(y).sqrt();
            if let Some((finding, samples)) = data::clipping(name, y, &baseline[i], noisy) {
                for k in samples {
                    self.included[i][k] = false;
                }
                // The flat stretches would make the signal look quieter than it is.
                self.noise[i] = noise_variance(y, &self.included[i]);
                self.data_findings.push(finding);
            }
        }
    }

    /// The encoder's counts per revolution, when the record's encoder angle sits on a grid of a
    /// whole number of counts.
    pub fn encoder_counts(&self) -> Option<f64> {
        self.data_findings.iter().find_map(|f| match f {
            DataFinding::Quantized { signal, step } if signal == "theta_meas" => {
                let counts = std::f64::consts::TAU / step;
                ((counts - counts.round()).abs() < 1e-6 * counts).then(|| counts.round())
            }
            _ => None,
        })
    }

    /// The samples of signal `i` the fit uses.
    pub fn included(&self, i: usize) -> &[bool] {
        &self.included[i]
    }

    /// The recorded command.
    pub fn command(&self) -> &[f64] {
        &self.command
    }

    /// The measured samples of signal `name`.
    pub fn measured(&self, name: &str) -> &[f64] {
        self.record.column(name).expect("a listed signal")
    }

    /// Number of residuals behind [`Experiment::cost`].
    pub fn residuals(&self) -> usize {
        self.included.iter().flatten().filter(|k| **k).count()
    }

    /// The simulated signals (in the order of [`Experiment::signals`]) with the plant
    /// parameters `plant`, the controller that ran taking `controller`: in the record's
    /// segments where [`Experiment::shoot`] set them, else one free run.
    pub fn replay(
        &self,
        fmus: &Fmus,
        controller: &[(String, f64)],
        plant: &[(String, f64)],
    ) -> Result<Vec<Vec<f64>>> {
        self.replay_as(fmus, controller, plant, self.segments.as_ref())
    }

    /// [`Experiment::replay`] in the segments `segments` (`None`: one free run).
    pub fn replay_as(
        &self,
        fmus: &Fmus,
        controller: &[(String, f64)],
        plant: &[(String, f64)],
        segments: Option<&Segments>,
    ) -> Result<Vec<Vec<f64>>> {
        let t = &self.replay_times;
        // Each run: its first and one-past-last replay point, and the plant it starts.
        let runs: Vec<(usize, usize, Assignments)> = match segments {
            None => vec![(0, t.len(), plant.to_vec())],
            Some(s) => {
                let ends = s.starts.iter().skip(1).map(|&k| self.recorded[k]);
                s.starts
                    .iter()
                    .map(|&k| self.recorded[k])
                    .zip(ends.chain([t.len()]))
                    .zip(&s.initial)
                    .map(|((from, to), &(theta, omega))| {
                        let mut set = plant.to_vec();
                        set.push(("init.theta".into(), theta));
                        set.push(("init.omega".into(), omega));
                        (from, to, set)
                    })
                    .collect()
            }
        };
        let mut u_cmd = Vec::with_capacity(t.len());
        let mut columns: Vec<Vec<f64>> = Vec::new();
        for (from, to, set) in &runs {
            let recording = self.run(fmus, controller, set, *from..*to)?;
            u_cmd.extend_from_slice(&recording.u_cmd);
            columns.resize_with(recording.columns.len(), Vec::new);
            for (all, part) in columns.iter_mut().zip(&recording.columns) {
                all.extend_from_slice(part);
            }
        }
        let at_samples =
            |column: &[f64]| -> Vec<f64> { self.recorded.iter().map(|&k| column[k]).collect() };
        let mut columns = columns.iter();
        Ok(self
            .signals
            .iter()
            .map(|s| match *s {
                "u_cmd" => at_samples(&u_cmd),
                _ => at_samples(columns.next().expect("one column per plant signal")),
            })
            .collect())
    }

    /// One run of the FMUs through the replay's points `points`, from the start of the first.
    fn run(
        &self,
        fmus: &Fmus,
        controller: &[(String, f64)],
        plant: &[(String, f64)],
        points: std::ops::Range<usize>,
    ) -> Result<gimbal_sim::cosim::Recording> {
        let t = &self.replay_times[points.clone()];
        let mut rig = match self.kind {
            Loop::Open => Rig::open_loop(fmus, plant, t[0])?,
            Loop::Closed => Rig::closed_loop(fmus, plant, controller, REPLAY, t[0])?,
        };
        let probes: Vec<Probe> = self
            .signals
            .iter()
            .filter(|s| **s != "u_cmd")
            .map(|s| rig.plant_real(s).map(Probe::Real))
            .collect::<Result<_>>()?;
        let read = match self.row_convention {
            Some((RowConvention::EndOfStep, _)) => Read::BeforeCommand,
            _ => Read::AfterCommand,
        };
        let command = &self.replay_command[points.clone()];
        let tau_ext = self.replay_tau_ext.as_ref().map(|tau| &tau[points]);
        record_read(&mut rig, t, |k| command[k], tau_ext, &probes, read)
    }

    /// The error y − ŷ of signal `i` of a replay whose signal is `simulated`, 0 at the samples
    /// the fit leaves out; an angle's is taken less its mean on every stretch after a gap.
    pub fn error(&self, i: usize, simulated: &[f64]) -> Vec<f64> {
        let name = self.signals[i];
        let included = &self.included[i];
        let mut e: Vec<f64> = self
            .measured(name)
            .iter()
            .zip(simulated)
            .zip(included)
            .map(|((y, s), keep)| if *keep { y - s } else { 0.0 })
            .collect();
        if ANGLES.contains(&name) {
            let ends = self.after_gaps.iter().skip(1).copied().chain([e.len()]);
            for (start, end) in self.after_gaps.iter().copied().zip(ends) {
                let used = included[start..end].iter().filter(|k| **k).count().max(1);
                let offset = e[start..end].iter().sum::<f64>() / used as f64;
                for (v, keep) in e[start..end].iter_mut().zip(&included[start..end]) {
                    if *keep {
                        *v -= offset;
                    }
                }
            }
        }
        e
    }

    /// Number of samples of signal `i` the fit uses.
    pub fn used(&self, i: usize) -> usize {
        self.included[i].iter().filter(|k| **k).count()
    }

    /// Weighted squared error of a replay, Σ over signals of Σ (y − ŷ)² / σ² with σ each
    /// signal's noise: a chi-square, about one per sample for a model that is right.
    pub fn cost(&self, simulated: &[Vec<f64>]) -> f64 {
        simulated
            .iter()
            .zip(&self.noise)
            .enumerate()
            .map(|(i, (sim, (_, weight_var)))| {
                self.error(i, sim).iter().map(|e| e * e).sum::<f64>() / weight_var
            })
            .sum()
    }

    /// The errors of a replay `simulated` over each signal's noise, (y − ŷ)/σ, signal after
    /// signal, on the samples the fit uses: what [`Experiment::cost`] sums the squares of.
    pub fn weighted_residuals(&self, simulated: &[Vec<f64>]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.residuals());
        for (i, (sim, (_, weight_var))) in simulated.iter().zip(&self.noise).enumerate() {
            let sigma = weight_var.sqrt();
            let error = self.error(i, sim);
            out.extend(
                error
                    .iter()
                    .zip(&self.included[i])
                    .filter(|(_, keep)| **keep)
                    .map(|(e, _)| e / sigma),
            );
        }
        out
    }

    /// The cost a perfect model would leave: the measurement noise, in the units of
    /// [`Experiment::cost`] (one per sample, less for a noise-free record).
    pub fn noise_floor(&self) -> f64 {
        self.noise
            .iter()
            .zip(&self.included)
            .map(|((noise, weight_var), included)| {
                included.iter().filter(|k| **k).count() as f64 * noise / weight_var
            })
            .sum()
    }
}

/// The replay's times and commands for a record sampled at `time` with `command`, whose gaps
/// end at the samples `after_gaps`: in each gap, points at the median spacing with the command
/// on the straight line between the gap's ends; and the indices of the record's own samples.
fn bridged(
    time: &[f64],
    command: &[f64],
    after_gaps: &[usize],
) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
    let spacing = data::median_spacing(time);
    let (mut times, mut commands, mut recorded) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..time.len() {
        if after_gaps.contains(&k) {
            let (a, b) = (time[k - 1], time[k]);
            let points = ((b - a) / spacing).round() as usize;
            for j in 1..points {
                let x = j as f64 / points as f64;
                times.push(a + x * (b - a));
                commands.push(command[k - 1] + x * (command[k] - command[k - 1]));
            }
        }
        recorded.push(times.len());
        times.push(time[k]);
        commands.push(command[k]);
    }
    (times, commands, recorded)
}

/// Shift every command column the record shows to be logged late back into place; returns
/// what was found.
fn align(record: &mut TimeRecord) -> Vec<DataFinding> {
    let closed = record.column("rate_cmd").is_some();
    let median_dt = data::median_spacing(&record.time);
    data::late_columns(record, closed)
        .into_iter()
        .map(|(name, samples)| {
            let column = record
                .columns
                .iter_mut()
                .find(|(n, _)| n == name)
                .expect("a column it checked");
            column.1 = data::shifted_back(&column.1, samples);
            DataFinding::Misaligned {
                signal: name.to_string(),
                lag_s: samples as f64 * median_dt,
                samples,
            }
        })
        .collect()
}

/// What a replay leaves of a signal above its noise.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Unexplained {
    /// RMS of what is left (the signal's SI unit).
    pub rms: f64,
    /// The noise it is compared with: the estimated noise, at least [`PRACTICAL_SPREAD`] of the
    /// signal's spread.
    pub noise: f64,
    /// Time of the largest error (s).
    pub worst_time_s: f64,
    /// The window holding the central 80 % of the squared error (s).
    pub window_s: [f64; 2],
}

/// A signal is explained to within this fraction of its spread, whatever its noise: a logged
/// command has none, and a model whose parameters the noisy signals fix to a part in a thousand
/// cannot match it to its last digit.
pub const PRACTICAL_SPREAD: f64 = 1e-2;

impl Experiment {
    /// Each signal's noise deviation as estimated from the record (SI units), by name.
    pub fn noise(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.signals
            .iter()
            .zip(&self.noise)
            .map(|(name, (variance, _))| (*name, variance.sqrt()))
    }

    /// The signals a replay leaves above their noise: each one whose error's mean square exceeds
    /// [`NOISE_RATIO`] times the noise's (an RMS over 1.5× the noise), the noise taken at least
    /// [`PRACTICAL_SPREAD`] of the signal's spread.
    pub fn unexplained(&self, simulated: &[Vec<f64>]) -> Vec<(&'static str, Unexplained)> {
        self.signals
            .iter()
            .zip(simulated)
            .zip(&self.noise)
            .enumerate()
            .filter_map(|(i, ((name, sim), (variance, _)))| {
                let y = self.measured(name);
                let noise = variance
                    .sqrt()
                    .max(PRACTICAL_SPREAD * variance_of(y).sqrt());
                let squares: Vec<f64> = self.error(i, sim).iter().map(|e| e * e).collect();
                let mean_square = squares.iter().sum::<f64>() / self.used(i).max(1) as f64;
                if mean_square <= NOISE_RATIO * noise * noise {
                    return None;
                }
                let (worst, window) = where_in_time(&self.record.time, &squares);
                Some((
                    *name,
                    Unexplained {
                        rms: mean_square.sqrt(),
                        noise,
                        worst_time_s: worst,
                        window_s: window,
                    },
                ))
            })
            .collect()
    }
}

/// Time of the largest of `squares` and the window holding their central 80 %.
pub fn where_in_time(time: &[f64], squares: &[f64]) -> (f64, [f64; 2]) {
    let worst = squares
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(k, _)| k);
    let (lo, hi) = central_band(squares);
    (time[worst], [time[lo], time[hi]])
}

/// White-noise variance of a sampled signal, from the median absolute third difference (for
/// noise of deviation σ, Δ³y has deviation √20·σ; a smooth signal's third difference is
/// negligible and the median ignores steps and kinks), and the variance to weight its errors by:
/// the same, but at least [`TRUSTED_SPREAD`]² of the signal's own variance. A noise-free signal
/// (a logged controller command, a synthetic record) would otherwise weigh without bound and
/// make the cost too sharp to search.
fn noise_variance(y: &[f64], included: &[bool]) -> (f64, f64) {
    let mut third: Vec<f64> = y
        .windows(4)
        .zip(included.windows(4))
        .filter(|(_, keep)| keep.iter().all(|k| *k))
        .map(|(w, _)| (w[3] - 3.0 * w[2] + 3.0 * w[1] - w[0]).abs())
        .collect();
    if third.is_empty() {
        return (0.0, 1e-300);
    }
    third.sort_by(f64::total_cmp);
    let sigma = 1.4826 * third[third.len() / 2] / 20f64.sqrt();
    let noise = sigma * sigma;
    let kept: Vec<f64> = y
        .iter()
        .zip(included)
        .filter(|(_, keep)| **keep)
        .map(|(v, _)| *v)
        .collect();
    (
        noise,
        noise
            .max(TRUSTED_SPREAD * TRUSTED_SPREAD * variance_of(&kept))
            .max(1e-300),
    )
}

/// No signal is trusted closer than this fraction of its standard deviation.
const TRUSTED_SPREAD: f64 = 1e-4;

fn variance_of(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).max(1e-300)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_of_a_signal_is_estimated_from_its_roughness_alone() {
        // A smooth ramp plus alternating ±σ: the third difference sees only the noise.
        let sigma = 0.01;
        let y: Vec<f64> = (0..2000)
            .map(|k| 0.5 * k as f64 * 1e-3 + if k % 2 == 0 { sigma } else { -sigma })
            .collect();
        let (noise, weight) = noise_variance(&y, &vec![true; y.len()]);
        // Alternating ±σ has |Δ³| = 8σ: the estimate is (1.4826·8/√20)² σ².
        let expected = (1.4826 * 8.0 / 20f64.sqrt() * sigma).powi(2);
        assert!(
            (noise / expected - 1.0).abs() < 1e-9,
            "{noise} vs {expected}"
        );
        assert_eq!(weight, noise);
        let ramp: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let (_, floor) = noise_variance(&ramp, &[true; 100]);
        assert!(floor > 0.0, "a noise-free signal is weighted by a floor");
    }
}
