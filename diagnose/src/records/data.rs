//! Faults of the logging itself, found in a record before any fit: a command column logged
//! late (the response leads it, which no causal system does), a sensor flat at a limit, values on
//! a quantisation grid, holes in the sampling. Each is reported and compensated: a late column is
//! shifted back, clipped samples are left out of the fit, a quantised signal's noise is at least
//! its quantisation's.

use identify::record::TimeRecord;
use serde::Serialize;

/// A fault of the data.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DataFinding {
    /// A command column logged late: the response leads it by `lag_s`; the column is shifted
    /// back by as much before the fit.
    Misaligned {
        /// The late column.
        signal: String,
        /// How late it was logged (s).
        lag_s: f64,
        /// As samples.
        samples: usize,
    },
    /// A measured signal flat at a limit it would have crossed; those samples are left out.
    Clipped {
        /// The signal.
        signal: String,
        /// The limit, when it clips alike both ways (its SI unit).
        #[serde(skip_serializing_if = "Option::is_none")]
        limit: Option<f64>,
        /// The lower and upper limits (`None` on a side that does not clip).
        #[serde(skip_serializing_if = "Option::is_none")]
        limits: Option<[Option<f64>; 2]>,
        /// Samples at a limit.
        samples: usize,
    },
    /// A signal whose values sit on a grid (an encoder's counts, an ADC's steps).
    Quantized {
        /// The signal.
        signal: String,
        /// The grid step (its SI unit).
        step: f64,
    },
    /// A hole in the sampling: what was applied in it is unknown (the replay takes the command on
    /// a straight line across it, and compares angles after it up to a constant).
    Gap {
        /// Always "time".
        signal: &'static str,
        /// File line of the sample after it.
        line: usize,
        /// Time of the sample before (s).
        from_s: f64,
        /// Time of the sample after (s).
        to_s: f64,
    },
}

/// Longest lag a late column is looked for over (samples).
const MAX_LAG: usize = 10;
/// A change of a command is a step when it is this share of the command's largest change and
/// stands this many times above its typical change.
const STEP_SHARE: f64 = 0.3;
const STEP_CONTRAST: f64 = 10.0;
/// A signal has started to move when its change exceeds this many times its typical change
/// before the step, and this share of its largest change about the step.
const ONSET_CONTRAST: f64 = 5.0;
const ONSET_SHARE: f64 = 0.2;

/// The columns `(command, response, lag)` where the response follows the command after `lag`
/// samples and no more, as this project's records are taken (see `cosim`): open loop the
/// current is read with the command applied (it feeds through a static motor at once); closed
/// loop the DSP computes its command from the rate command at the same sample, and the current
/// is read before that command acts, one sample later.
fn immediate_pairs(closed_loop: bool) -> &'static [(&'static str, &'static str, isize)] {
    if closed_loop {
        &[
            ("rate_cmd", "u_cmd", 0),
            ("rate_cmd", "current", 1),
            ("u_cmd", "current", 1),
        ]
    } else {
        &[("u_cmd", "current", 0)]
    }
}

fn differences(y: &[f64]) -> Vec<f64> {
    y.windows(2).map(|w| w[1] - w[0]).collect()
}

/// The median spacing of sample times `time` (s): a record's nominal sample time.
pub fn median_spacing(time: &[f64]) -> f64 {
    median(differences(time))
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The steps of a command: where its changes much larger than its typical one begin (a
/// filtered command rises over several samples: its step is the first of them).
fn steps(dc: &[f64]) -> Vec<usize> {
    let largest = dc.iter().map(|d| d.abs()).fold(0.0, f64::max);
    let typical = median(dc.iter().map(|d| d.abs()).collect());
    let large: Vec<usize> = (0..dc.len())
        .filter(|&k| {
            let d = dc[k].abs();
            d > 0.0 && d >= STEP_SHARE * largest && d >= STEP_CONTRAST * typical
        })
        .collect();
    large
        .iter()
        .enumerate()
        .filter(|&(i, &k)| i == 0 || k > large[i - 1] + MAX_LAG)
        .map(|(_, &k)| k)
        .collect()
}

/// Where a signal whose changes are `d` starts to move about sample `k`: the first change in
/// the window around it that stands out both from the quiet before and from the window's
/// largest change.
fn onset(d: &[f64], k: usize) -> Option<usize> {
    let window = k - MAX_LAG..=k + MAX_LAG;
    let quiet = median(
        d[k - 3 * MAX_LAG..k - MAX_LAG]
            .iter()
            .map(|v| v.abs())
            .collect(),
    );
    let peak = d[window.clone()]
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max);
    let threshold = (ONSET_CONTRAST * quiet).max(ONSET_SHARE * peak);
    window.into_iter().find(|&j| d[j].abs() > threshold)
}

/// How many samples after `command` the `response` starts to move: at each step of the command,
/// where the response starts against where the command does, the median over the steps.
fn response_lag(command: &[f64], response: &[f64]) -> Option<f64> {
    let (dc, dy) = (differences(command), differences(response));
    let lags: Vec<f64> = steps(&dc)
        .into_iter()
        .filter(|&k| k >= 3 * MAX_LAG && k + MAX_LAG < dy.len())
        .filter_map(|k| Some(onset(&dy, k)? as f64 - onset(&dc, k)? as f64))
        .collect();
    (!lags.is_empty()).then(|| median(lags))
}

/// How many samples sooner than `lag` after `command` the `response` starts to move. A command
/// logged late shows its steps after the response has started.
fn lead(command: &[f64], response: &[f64], lag: isize) -> Option<usize> {
    let early = lag as f64 - response_lag(command, response)?;
    (early > 0.0).then_some(early as usize)
}

/// Which output a row of an open-loop record holds beside its command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowConvention {
    /// Row k holds the outputs with row k's command applied (this project's records).
    SameRow,
    /// Row k holds the outputs at the end of the step before, ahead of row k's command (what
    /// fmpy and libcosim record, and most DSP logs).
    EndOfStep,
}

/// The row convention of an open-loop record, from a signal that answers its command at once
/// (the current of a static motor or a current amplifier): a current that moves in the row of
/// its command's step was read after the command, one that moves a row later before it.
/// Returns the convention and the signal that told, or `None` when no signal can tell.
pub fn row_convention(record: &TimeRecord) -> Option<(RowConvention, &'static str)> {
    let (command, current) = (record.column("u_cmd")?, record.column("current")?);
    let lag = response_lag(command, current)?;
    Some((
        if lag >= 0.5 {
            RowConvention::EndOfStep
        } else {
            RowConvention::SameRow
        },
        "current",
    ))
}

/// The late command columns of `record` and by how many samples.
pub fn late_columns(record: &TimeRecord, closed_loop: bool) -> Vec<(&'static str, usize)> {
    let mut late: Vec<(&'static str, usize)> = Vec::new();
    for &(command, response, natural) in immediate_pairs(closed_loop) {
        let (Some(c), Some(y)) = (record.column(command), record.column(response)) else {
            continue;
        };
        if let Some(lag) = lead(c, y, natural) {
            match late.iter_mut().find(|(name, _)| *name == command) {
                Some(entry) => entry.1 = entry.1.max(lag),
                None => late.push((command, lag)),
            }
        }
    }
    late
}

/// `y` moved `lag` samples earlier, its last value held.
pub fn shifted_back(y: &[f64], lag: usize) -> Vec<f64> {
    let last = *y.last().expect("a record has samples");
    (0..y.len())
        .map(|k| y.get(k + lag).copied().unwrap_or(last))
        .collect()
}

/// The grid step of `y`, when its values sit on one: every value a whole number of steps from
/// the first, the step being the smallest change between samples or a fraction of it (a moving
/// encoder may never change by a single count), and the changes of more than one size.
pub fn quantum(y: &[f64]) -> Option<f64> {
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    // Steps at the rounding of the values themselves are arithmetic, not a sensor's grid.
    let rounding = 1e-9 * (hi - lo).max(lo.abs()).max(hi.abs());
    let smallest = differences(y)
        .into_iter()
        .map(f64::abs)
        .filter(|d| *d > rounding)
        .fold(f64::INFINITY, f64::min);
    if !smallest.is_finite() {
        return None;
    }
    let whole = |x: f64| (x - x.round()).abs() < 1e-3;
    // On the grid, and changing by different numbers of steps (a steady ramp is not a grid).
    let on_grid = |step: f64| {
        let changes: std::collections::BTreeSet<i64> = differences(y)
            .iter()
            .map(|d| (d.abs() / step).round() as i64)
            .collect();
        changes.len() >= 2 && y.iter().all(|v| whole((*v - y[0]) / step))
    };
    (1..=10)
        .map(|divisor| smallest / divisor as f64)
        .find(|&step| on_grid(step))
}

/// Samples of `y` at its extreme `limit`, when they are a sensor clipping what the drive did:
/// at least three of them, and either the signal is noisy (noise never repeats a value exactly
/// three times) or the model's `simulated` goes beyond the limit at most of them (a drive at rest
/// is flat too, but then so is the model).
fn clipped_at(
    y: &[f64],
    simulated: &[f64],
    noisy: bool,
    limit: f64,
    beyond: fn(f64, f64) -> bool,
) -> Vec<usize> {
    let at: Vec<usize> = (0..y.len()).filter(|&k| y[k] == limit).collect();
    let crossing = at.iter().filter(|&&k| beyond(simulated[k], limit)).count();
    if at.len() >= 3 && (noisy || crossing * 2 >= at.len()) {
        at
    } else {
        Vec::new()
    }
}

/// A sensor signal `y` (`noisy` when its estimated noise is not nil) clipped, judged against
/// the baseline model's replay `simulated`: the finding and the samples to leave out.
pub fn clipping(
    name: &str,
    y: &[f64],
    simulated: &[f64],
    noisy: bool,
) -> Option<(DataFinding, Vec<usize>)> {
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let low = clipped_at(y, simulated, noisy, lo, |s, l| s < l);
    let high = clipped_at(y, simulated, noisy, hi, |s, l| s > l);
    if low.is_empty() && high.is_empty() {
        return None;
    }
    let symmetric = !low.is_empty() && !high.is_empty() && (lo + hi).abs() <= 0.01 * (hi - lo);
    let finding = DataFinding::Clipped {
        signal: name.to_string(),
        limit: symmetric.then_some(hi),
        limits: (!symmetric).then_some([
            (!low.is_empty()).then_some(lo),
            (!high.is_empty()).then_some(hi),
        ]),
        samples: low.len() + high.len(),
    };
    Some((finding, low.into_iter().chain(high).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(columns: Vec<(&str, Vec<f64>)>) -> TimeRecord {
        let n = columns[0].1.len();
        TimeRecord {
            time: (0..n).map(|k| k as f64 * 1e-3).collect(),
            columns: columns
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
            lines: (2..n + 2).collect(),
            unit: identify::record::RowUnit::Line,
            sources: Vec::new(),
        }
    }

    /// A command with steps, and a current that follows it at once, plus noise.
    fn stepped(lag: usize) -> TimeRecord {
        let n = 2000;
        let u: Vec<f64> = (0..n)
            .map(|k| [0.0, 0.4, -0.3, 0.8][(k / 300) % 4])
            .collect();
        let noise = |k: usize| 2e-3 * ((k as f64 * 12.9898).sin() * 43758.5453).fract();
        let current: Vec<f64> = (0..n).map(|k| 3.6 * u[k] + noise(k)).collect();
        // Logged late: the column holds at k what was applied at k - lag.
        let logged: Vec<f64> = (0..n).map(|k| u[k.saturating_sub(lag)]).collect();
        record(vec![("u_cmd", logged), ("current", current)])
    }

    #[test]
    fn a_command_logged_late_is_found_with_its_lag_and_an_aligned_one_is_not() {
        for lag in 1..=5 {
            assert_eq!(
                late_columns(&stepped(lag), false),
                vec![("u_cmd", lag)],
                "lag {lag}"
            );
        }
        assert!(late_columns(&stepped(0), false).is_empty());
        let fixed = shifted_back(stepped(3).column("u_cmd").unwrap(), 3);
        assert_eq!(fixed[..1990], stepped(0).column("u_cmd").unwrap()[..1990]);
    }

    #[test]
    fn a_smooth_ramp_shows_no_lead() {
        let n = 3000;
        let u: Vec<f64> = (0..n).map(|k| k as f64 * 1e-4).collect();
        let i: Vec<f64> = (0..n)
            .map(|k| 3.6 * u[k] + 1e-3 * (k as f64 * 0.77).sin())
            .collect();
        assert!(late_columns(&record(vec![("u_cmd", u), ("current", i)]), false).is_empty());
    }

    #[test]
    fn clipping_needs_the_model_beyond_the_flat_level() {
        let truth: Vec<f64> = (0..500).map(|k| 5.0 * (k as f64 * 0.02).sin()).collect();
        let sensor: Vec<f64> = truth.iter().map(|v| v.clamp(-3.0, 3.0)).collect();
        let (finding, samples) = clipping("current", &sensor, &truth, false).expect("clipped");
        assert_eq!(
            finding,
            DataFinding::Clipped {
                signal: "current".into(),
                limit: Some(3.0),
                limits: None,
                samples: samples.len()
            }
        );
        assert!(samples.iter().all(|&k| sensor[k].abs() == 3.0));
        // At rest, flat with the model: not clipping.
        let rest: Vec<f64> = (0..500)
            .map(|k| if k > 200 { 0.0 } else { 1.0 - k as f64 / 200.0 })
            .collect();
        assert!(clipping("omega", &rest, &rest, false).is_none());
        // Noisy and flat at its extreme: a clip whatever the model says.
        let noisy: Vec<f64> = sensor
            .iter()
            .enumerate()
            .map(|(k, v)| {
                if v.abs() == 3.0 {
                    *v
                } else {
                    v + 1e-3 * (k as f64 * 1.7).sin()
                }
            })
            .collect();
        assert!(clipping("current", &noisy, &rest, true).is_some());
    }

    #[test]
    fn an_encoder_grid_is_found_and_noise_is_not_a_grid() {
        let q = std::f64::consts::TAU / 65536.0;
        let counts: Vec<f64> = (0..1000)
            .map(|k| ((k as f64 * 0.013).sin() * 300.0).floor() * q)
            .collect();
        let step = quantum(&counts).expect("on a grid");
        assert!((step / q - 1.0).abs() < 1e-9, "{step}");
        let noisy: Vec<f64> = (0..1000)
            .map(|k| (k as f64 * 0.013).sin() + 1e-4 * (k as f64 * 7.1).cos())
            .collect();
        assert_eq!(quantum(&noisy), None);
    }
}
