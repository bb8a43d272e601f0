//! Multiple shooting: a record replayed in segments, each started again from the motion
//! measured at its start (the plant FMU's `init.theta` and `init.omega`). A drive held by a
//! position or rate loop whose command is logged is an integrator when replayed open loop: a
//! free run drifts away whatever the parameters, and its error then measures the drift, not the
//! model. Restarted from the measurement, a segment's error is what the model does wrong within
//! the segment: it does not accumulate.
//!
//! The initial rate is the record's true rate where it has one, else the measured (encoder)
//! rate read where it shows the start's motion (later by the encoder filter's lag, 2ζ/ωc), else
//! the angle differentiated; the initial angle the load's angle, else the encoder's.
//! Both are taken through the zero-phase low-pass of the inverse dynamics (a twentieth of the
//! sample rate), so one sample's noise does not set a segment's start. A segment starts at
//! every gap's end too: what the command did in the gap is unknown.

use identify::inverse_dynamics::{central_difference, zero_phase_lowpass};
use identify::record::TimeRecord;
use serde::Serialize;

use super::data::median_spacing;
use gimbal_sim::error::{Error, Result, Setting};

/// Fewest samples a segment may have.
const MIN_SAMPLES: usize = 10;

/// Where the replay of a record starts again, and from what.
#[derive(Clone, Debug, PartialEq)]
pub struct Segments {
    /// The segments' nominal length (s).
    pub seconds: f64,
    /// The record samples where segments start (the first is 0).
    pub starts: Vec<usize>,
    /// The measured angle (rad) and rate (rad/s) at each start.
    pub initial: Vec<(f64, f64)>,
}

/// How a record was replayed, for the report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Replay {
    /// One run through the whole record from the plant at rest.
    FreeRun,
    /// Segments of about `seconds`, each from the measured motion at its start.
    Segments {
        /// Nominal length (s).
        seconds: f64,
        /// How many.
        count: usize,
    },
}

impl Replay {
    /// In words, for the text report.
    pub fn describe(&self) -> String {
        match self {
            Replay::FreeRun => "free run".into(),
            Replay::Segments { seconds, count } => {
                format!("{count} segments of {seconds} s from the measured motion")
            }
        }
    }
}

impl Segments {
    /// Segments of about `seconds` for `record`, whose gaps end at `after_gaps`; a measured
    /// rate lags the motion by `rate_lag_s` (s).
    pub fn of(
        record: &TimeRecord,
        after_gaps: &[usize],
        seconds: f64,
        rate_lag_s: f64,
        path: &str,
    ) -> Result<Self> {
        let time = &record.time;
        let n = time.len();
        if !(seconds.is_finite() && seconds > 0.0) {
            return Err(Error::setting(
                Setting::Segments,
                format!("{seconds}: a segment length must be > 0 s"),
            ));
        }
        let spacing = median_spacing(time);
        let every = (seconds / spacing).round() as usize;
        if every < MIN_SAMPLES {
            return Err(Error::setting(
                Setting::Segments,
                format!(
                    "{seconds}: a segment needs at least {MIN_SAMPLES} samples ({} s at this record's {spacing} s spacing)",
                    MIN_SAMPLES as f64 * spacing
                ),
            )
            .within(path));
        }
        let (angle, rate, lagging) = measured_motion(record).ok_or_else(|| {
            Error::setting(Setting::Segments, "needs the measured motion to start each segment from: a rate (omega, omega_meas) or an angle (theta, theta_meas)").within(path)
        })?;
        let fs = 1.0 / spacing;
        let smooth = |x: &[f64]| zero_phase_lowpass(x, fs / 20.0, fs);
        let (angle, rate) = (angle.map(|a| smooth(&a)), smooth(&rate));
        let mut starts: Vec<usize> = (0..n).step_by(every).collect();
        starts.extend_from_slice(after_gaps);
        starts.sort_unstable();
        starts.dedup();
        // A last segment too short to say anything joins the one before.
        if starts.len() > 1 && n - starts[starts.len() - 1] < MIN_SAMPLES {
            starts.pop();
        }
        let lag = if lagging {
            (rate_lag_s / spacing).round() as usize
        } else {
            0
        };
        let initial = starts
            .iter()
            .map(|&k| {
                let theta = angle.as_ref().map_or(0.0, |a| a[k]);
                (theta, rate[(k + lag).min(n - 1)])
            })
            .collect();
        Ok(Self {
            seconds,
            starts,
            initial,
        })
    }

    /// The replay these segments make.
    pub fn replay(&self) -> Replay {
        Replay::Segments {
            seconds: self.seconds,
            count: self.starts.len(),
        }
    }
}

/// The record's angle (if any) and rate, and whether that rate is the encoder's filtered one:
/// the true rate, else the measured one, else the angle differentiated.
fn measured_motion(record: &TimeRecord) -> Option<(Option<Vec<f64>>, Vec<f64>, bool)> {
    let angle = ["theta", "theta_meas"]
        .into_iter()
        .find_map(|s| record.column(s))
        .map(<[f64]>::to_vec);
    if let Some(omega) = record.column("omega") {
        return Some((angle, omega.to_vec(), false));
    }
    if let Some(measured) = record.column("omega_meas") {
        return Some((angle, measured.to_vec(), true));
    }
    let rate = central_difference(&record.time, angle.as_ref()?);
    Some((angle, rate, false))
}
