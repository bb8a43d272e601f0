//! Naming the plant parameters a time record shows off: the plant FMU is fitted to the record
//! by repeated replay, one parameter at a time (golden-section search over a bounded range), and
//! a parameter is kept only when the Bayesian information criterion falls by more than
//! [`BIC_MARGIN`] and the normalised error by [`MIN_IMPROVEMENT`]; the search repeats with what
//! was kept until nothing more is supported.

use gimbal_physics::DriveParams;
use identify::record::TimeRecord;

use crate::master::Fmu;

/// Evidence a finding must bring (ΔBIC below minus this).
const BIC_MARGIN: f64 = 10.0;
/// At most this many parameters are named.
const MAX_FINDINGS: usize = 3;
/// Golden-section iterations: the bracket shrinks to 0.618^13 ≈ 2e-3 of its width.
const ITERATIONS: usize = 13;
/// Practical significance: a finding must also cut the normalised error by this fraction, so a
/// long, quiet record cannot make a 0.1 % tweak "significant".
const MIN_IMPROVEMENT: f64 = 0.2;

/// How a parameter is searched.
#[derive(Clone, Copy)]
enum Range {
    /// A factor on the baseline from 1/3 to 3 (log-uniform).
    Scale,
    /// An offset from the baseline within ± this.
    Offset(f64),
}

/// The plant parameters a record can show, and why each matters.
const CANDIDATES: &[(&str, Range, &str)] = &[
    (
        "friction.static",
        Range::Scale,
        "static friction: the torque that breaks the load away",
    ),
    (
        "friction.coulomb",
        Range::Scale,
        "Coulomb friction: the sliding torque",
    ),
    (
        "friction.viscous",
        Range::Scale,
        "viscous friction: torque growing with the rate",
    ),
    (
        "current.bias",
        Range::Offset(0.5),
        "a current-loop bias: an offset current at standstill (thesis Fig. 2.11)",
    ),
    ("load.inertia", Range::Scale, "the load inertia"),
    ("amp.gain", Range::Scale, "the servo amplifier gain"),
    (
        "amp.bus_voltage",
        Range::Scale,
        "the bus voltage: where the amplifier saturates",
    ),
];

/// One named parameter.
#[derive(Clone, Debug)]
pub struct ParamFinding {
    /// Dotted parameter name.
    pub name: &'static str,
    /// Fitted value (SI).
    pub value: f64,
    /// The baseline's value.
    pub baseline: f64,
    /// Physical meaning.
    pub cause: &'static str,
    /// The BIC change that justified it (negative).
    pub delta_bic: f64,
}

/// Normalised squared error of a replay: Σ over signals of Σ ((y − ŷ)/σ_y)².
pub type Cost<'a> = dyn Fn(&[(String, f64)]) -> Result<f64, String> + 'a;

fn golden(
    f: &mut dyn FnMut(f64) -> Result<f64, String>,
    mut lo: f64,
    mut hi: f64,
) -> Result<(f64, f64), String> {
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    for _ in 0..ITERATIONS {
        if fa < fb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - ratio * (hi - lo);
            fa = f(a)?;
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + ratio * (hi - lo);
            fb = f(b)?;
        }
    }
    Ok(if fa < fb { (a, fa) } else { (b, fb) })
}

/// The greedy search; `cost` replays the record with extra assignments after `base`.
pub fn search(
    base: &[(String, f64)],
    params: &DriveParams,
    samples: usize,
    noise_floor: f64,
    cost: &Cost,
) -> Result<Vec<ParamFinding>, String> {
    let floor = 1e-12 * samples as f64;
    let bic = |c: f64| samples as f64 * c.max(floor).ln();
    let mut assignments = base.to_vec();
    let mut current = cost(&assignments)?;
    let mut findings: Vec<ParamFinding> = Vec::new();
    let mut fitted = *params;
    // Once the error is down to the measurement noise, nothing more can be supported.
    while findings.len() < MAX_FINDINGS && current > 1.5 * noise_floor {
        let mut best: Option<(ParamFinding, f64)> = None;
        for &(name, range, cause) in CANDIDATES {
            if findings.iter().any(|f| f.name == name) {
                continue;
            }
            let baseline = fitted.get(name).expect("candidates are plant parameters");
            let (lo, hi, to_value): (f64, f64, Box<dyn Fn(f64) -> f64>) = match range {
                Range::Scale if baseline > 0.0 => (
                    -(3f64.ln()),
                    3f64.ln(),
                    Box::new(move |x: f64| baseline * x.exp()),
                ),
                Range::Scale => continue,
                Range::Offset(width) => (-width, width, Box::new(move |x: f64| baseline + x)),
            };
            let mut trial = |x: f64| {
                let mut a = assignments.clone();
                a.push((name.to_string(), to_value(x)));
                cost(&a)
            };
            let (x, c) = golden(&mut trial, lo, hi)?;
            let delta = bic(c) + (samples as f64).ln() - bic(current);
            if best.as_ref().is_none_or(|(b, _)| delta < b.delta_bic) {
                best = Some((
                    ParamFinding {
                        name,
                        value: to_value(x),
                        baseline,
                        cause,
                        delta_bic: delta,
                    },
                    c,
                ));
            }
        }
        match best {
            Some((finding, c))
                if finding.delta_bic < -BIC_MARGIN && c < (1.0 - MIN_IMPROVEMENT) * current =>
            {
                assignments.push((finding.name.to_string(), finding.value));
                fitted
                    .set(finding.name, finding.value)
                    .map_err(|e| e.to_string())?;
                current = c;
                findings.push(finding);
            }
            _ => break,
        }
    }
    Ok(findings)
}

/// The cost a perfect model would leave: the white measurement noise, estimated per signal from
/// its sample-to-sample differences (var(Δy)/2), in the units of [`replay_cost`].
pub fn noise_floor(record: &TimeRecord, signals: &[&str]) -> f64 {
    signals
        .iter()
        .map(|name| {
            let y = record.column(name).expect("listed signal");
            let n = y.len() as f64;
            let mean = y.iter().sum::<f64>() / n;
            let var = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).max(1e-300);
            let noise =
                y.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>() / (2.0 * (n - 1.0));
            n * noise / var
        })
        .sum()
}

/// The cost function of a record replayed through the plant FMU.
pub fn replay_cost<'a>(
    fmu: &'a Fmu,
    record: &'a TimeRecord,
    u: &'a [f64],
    signals: &'a [&'a str],
    replay: impl Fn(&Fmu, &[(String, f64)], &TimeRecord, &[f64]) -> Result<Vec<Vec<f64>>, String> + 'a,
) -> impl Fn(&[(String, f64)]) -> Result<f64, String> + 'a {
    move |assignments: &[(String, f64)]| {
        let simulated = replay(fmu, assignments, record, u)?;
        let mut total = 0.0;
        for (name, sim) in signals.iter().zip(&simulated) {
            let y = record.column(name).expect("listed signal");
            let mean = y.iter().sum::<f64>() / y.len() as f64;
            let var =
                (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64).max(1e-300);
            total += y.iter().zip(sim).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / var;
        }
        Ok(total)
    }
}
