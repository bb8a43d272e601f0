//! A time record as an experiment to replay: the recorded command drives the plant FMU (an
//! open-loop record, `u_cmd`) or the closed loop of both FMUs (a closed-loop record,
//! `rate_cmd`), and the simulated signals come back at the record's sample times.

use std::path::{Path, PathBuf};

use identify::diagnose::{central_band, NOISE_RATIO};
use identify::record::TimeRecord;

use crate::cosim::{record, Coupling, Exchange, Fmus, Order, Probe, Rig};
use crate::error::Result;

/// Plant outputs a record may hold.
pub const PLANT_SIGNALS: &[&str] = &["theta", "theta_meas", "omega", "omega_meas", "current"];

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
}

impl Experiment {
    /// Read `path` and work out what it is: a `rate_cmd` column makes it closed loop (its
    /// `u_cmd`, if any, is then a measured signal), else it needs `u_cmd`.
    pub fn read(path: &Path) -> Result<Self> {
        let record = TimeRecord::read(path).map_err(|e| e.to_string())?;
        let (kind, command) = match (record.column("rate_cmd"), record.column("u_cmd")) {
            (Some(r), _) => (Loop::Closed, r.to_vec()),
            (None, Some(u)) => (Loop::Open, u.to_vec()),
            (None, None) => {
                return Err(format!(
                "{}: no input column: an open-loop record needs u_cmd, a closed-loop one rate_cmd",
                path.display()
            )
                .into())
            }
        };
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
        let noise = signals
            .iter()
            .map(|s| noise_variance(record.column(s).expect("listed")))
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            record,
            kind,
            command,
            signals,
            noise,
        })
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
        self.record.time.len() * self.signals.len()
    }

    /// The simulated signals (in the order of [`Experiment::signals`]) with the plant
    /// parameters `plant`, the controller that ran taking `controller`.
    pub fn replay(
        &self,
        fmus: &Fmus,
        controller: &[(String, f64)],
        plant: &[(String, f64)],
    ) -> Result<Vec<Vec<f64>>> {
        let t = &self.record.time;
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
        let recording = record(&mut rig, t, |k| self.command[k], &probes)?;
        let mut columns = recording.columns.into_iter();
        Ok(self
            .signals
            .iter()
            .map(|s| match *s {
                "u_cmd" => recording.u_cmd.clone(),
                _ => columns.next().expect("one column per plant signal"),
            })
            .collect())
    }

    /// Weighted squared error of a replay, Σ over signals of Σ (y − ŷ)² / σ² with σ each
    /// signal's noise: a chi-square, about one per sample for a model that is right.
    pub fn cost(&self, simulated: &[Vec<f64>]) -> f64 {
        self.signals
            .iter()
            .zip(simulated)
            .zip(&self.noise)
            .map(|((name, sim), (_, weight_var))| {
                let y = self.measured(name);
                y.iter().zip(sim).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / weight_var
            })
            .sum()
    }

    /// The cost a perfect model would leave: the measurement noise, in the units of
    /// [`Experiment::cost`] (one per sample, less for a noise-free record).
    pub fn noise_floor(&self) -> f64 {
        self.noise
            .iter()
            .map(|(noise, weight_var)| self.record.time.len() as f64 * noise / weight_var)
            .sum()
    }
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
/// command has none, and no model matches a measurement to its last digit.
pub const PRACTICAL_SPREAD: f64 = 1e-3;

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
            .filter_map(|((name, sim), (variance, _))| {
                let y = self.measured(name);
                let noise = variance
                    .sqrt()
                    .max(PRACTICAL_SPREAD * variance_of(y).sqrt());
                let squares: Vec<f64> = y.iter().zip(sim).map(|(a, b)| (a - b).powi(2)).collect();
                let mean_square = squares.iter().sum::<f64>() / squares.len() as f64;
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
fn noise_variance(y: &[f64]) -> (f64, f64) {
    let mut third: Vec<f64> = y
        .windows(4)
        .map(|w| (w[3] - 3.0 * w[2] + 3.0 * w[1] - w[0]).abs())
        .collect();
    third.sort_by(f64::total_cmp);
    let sigma = 1.4826 * third[third.len() / 2] / 20f64.sqrt();
    let noise = sigma * sigma;
    (
        noise,
        noise
            .max(TRUSTED_SPREAD * TRUSTED_SPREAD * variance_of(y))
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
        let (noise, weight) = noise_variance(&y);
        // Alternating ±σ has |Δ³| = 8σ: the estimate is (1.4826·8/√20)² σ².
        let expected = (1.4826 * 8.0 / 20f64.sqrt() * sigma).powi(2);
        assert!(
            (noise / expected - 1.0).abs() < 1e-9,
            "{noise} vs {expected}"
        );
        assert_eq!(weight, noise);
        let (_, floor) = noise_variance(&(0..100).map(|k| k as f64).collect::<Vec<_>>());
        assert!(floor > 0.0, "a noise-free signal is weighted by a floor");
    }
}
