//! Replaying a time record through the FMUs: the recorded command drives the plant FMU (an
//! open-loop record, `u_cmd`) or the plant and controller FMUs in closed loop (a closed-loop
//! record, `rate_cmd`), and the simulated signals come back at the record's sample times.

use std::path::{Path, PathBuf};

use identify::record::TimeRecord;

use crate::master::{Fmu, Slave};

/// Plant outputs a record may hold.
pub const PLANT_SIGNALS: &[&str] = &["theta", "theta_meas", "omega", "omega_meas", "current"];

/// How the record was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loop {
    /// `u_cmd` drove the plant.
    Open,
    /// `rate_cmd` drove the controller, whose `u_cmd` drove the plant.
    Closed,
}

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

/// The FMUs a replay uses and the controller that ran.
pub struct Rig<'a> {
    /// The plant FMU.
    pub plant: &'a Fmu,
    /// The controller FMU (closed-loop records only).
    pub controller: Option<&'a Fmu>,
    /// The controller's settings: law, filterset and other parameters.
    pub controller_settings: &'a [(String, f64)],
}

impl Experiment {
    /// Read `path` and work out what it is: a `rate_cmd` column makes it closed loop (its
    /// `u_cmd`, if any, is then a measured signal), else it needs `u_cmd`.
    pub fn read(path: &Path) -> Result<Self, String> {
        let record = TimeRecord::read(path).map_err(|e| e.to_string())?;
        let (kind, command) = match (record.column("rate_cmd"), record.column("u_cmd")) {
            (Some(r), _) => (Loop::Closed, r.to_vec()),
            (None, Some(u)) => (Loop::Open, u.to_vec()),
            (None, None) => {
                return Err(format!(
                "{}: no input column: an open-loop record needs u_cmd, a closed-loop one rate_cmd",
                path.display()
            ))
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
            ));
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
    /// parameters `plant_assignments`.
    pub fn replay(
        &self,
        rig: &Rig,
        plant_assignments: &[(String, f64)],
    ) -> Result<Vec<Vec<f64>>, String> {
        let t = &self.record.time;
        let mut plant = Slave::new(rig.plant, "replay")?;
        plant.enter_initialization(t[0])?;
        for (name, value) in plant_assignments {
            plant.set(name, *value)?;
        }
        plant.exit_initialization()?;
        let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(t.len()); self.signals.len()];
        match self.kind {
            Loop::Open => {
                // The command at a sample is applied from that sample on, and an output that
                // feeds through (the current) is read with it applied.
                for k in 0..t.len() {
                    plant.set("u_cmd", self.command[k])?;
                    self.sample(&mut out, &plant, None)?;
                    if let Some(&next) = t.get(k + 1) {
                        plant.do_step(t[k], next - t[k])?;
                    }
                }
            }
            Loop::Closed => self.replay_closed(rig, &mut plant, &mut out)?,
        }
        Ok(out)
    }

    /// Closed loop, Gauss-Seidel as `gimbal simulate`: at every controller sample instant and
    /// every record time the controller steps first, then the plant with its new command. The
    /// simulated `u_cmd` at a sample time is the command the controller computed there.
    fn replay_closed(
        &self,
        rig: &Rig,
        plant: &mut Slave,
        out: &mut [Vec<f64>],
    ) -> Result<(), String> {
        let fmu = rig.controller.ok_or_else(|| {
            format!(
                "{}: a closed-loop record needs the controller FMU",
                self.path.display()
            )
        })?;
        let t = &self.record.time;
        let mut ctl = Slave::new(fmu, "replayed controller")?;
        ctl.enter_initialization(t[0])?;
        for (name, value) in rig.controller_settings {
            ctl.set(name, *value)?;
        }
        ctl.exit_initialization()?;
        let sample_time = ctl.get("sample_time")?;
        let u_index = self.signals.iter().position(|s| *s == "u_cmd");
        let tiny = 1e-9 * sample_time;
        for k in 0..t.len() {
            self.sample(out, plant, u_index)?;
            ctl.set("rate_cmd", self.command[k])?;
            ctl.set("omega_meas", plant.get("omega_meas")?)?;
            let Some(&end) = t.get(k + 1) else {
                // The last sample's command: one more controller step, the plant stays.
                ctl.do_step(t[k], t[k] - t[k - 1])?;
                if let Some(i) = u_index {
                    out[i].push(ctl.get("u_cmd")?);
                }
                break;
            };
            let mut a = t[k];
            let mut first = true;
            while a < end - tiny {
                let next_sample =
                    t[0] + (((a - t[0]) / sample_time + 1e-9).floor() + 1.0) * sample_time;
                let b = next_sample.min(end);
                if !first {
                    ctl.set("omega_meas", plant.get("omega_meas")?)?;
                }
                ctl.do_step(a, b - a)?;
                let u = ctl.get("u_cmd")?;
                if first {
                    if let Some(i) = u_index {
                        out[i].push(u);
                    }
                    first = false;
                }
                plant.set("u_cmd", u)?;
                plant.do_step(a, b - a)?;
                a = b;
            }
        }
        Ok(())
    }

    /// Push the plant's signals now (all but `skip`, the controller's command).
    fn sample(
        &self,
        out: &mut [Vec<f64>],
        plant: &Slave,
        skip: Option<usize>,
    ) -> Result<(), String> {
        for (i, (series, name)) in out.iter_mut().zip(&self.signals).enumerate() {
            if Some(i) != skip {
                series.push(plant.get(name)?);
            }
        }
        Ok(())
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
            .max(TRUSTED_SPREAD * TRUSTED_SPREAD * variance(y))
            .max(1e-300),
    )
}

/// No signal is trusted closer than this fraction of its standard deviation.
const TRUSTED_SPREAD: f64 = 1e-4;

fn variance(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).max(1e-300)
}
