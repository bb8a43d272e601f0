//! Naming what a time record shows: a simulation is fitted to measured records by repeated runs,
//! over a vocabulary of candidate effects, each a few bounded coordinates. The search is greedy:
//! every candidate is fitted on top of what is already kept (in parallel, one candidate per
//! core), the best is kept only when the Bayesian information criterion falls by more than
//! [`Settings::bic_margin`] and it removes a real share of the error above the noise, and the
//! kept effects are then refined together. Knows nothing of the model behind the cost.

use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{CostFunction, Executor, State, KV};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// One coordinate of a candidate, in the space it is searched in (for example the log of a factor
/// on a baseline value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Where the search starts (for a parameter the value meaning "as the baseline", for a size
    /// the value meaning "none").
    pub start: f64,
    /// Points of the coarse scan of the axis before the golden-section search: more for an
    /// effect whose cost has a narrow basin among other dips.
    pub points: usize,
    /// Whether the coordinate is the square root of the effect's size (a scan fine near
    /// "none"): a move is then judged on the size itself.
    pub square_root: bool,
}

impl Axis {
    /// The size coordinate `x` stands for: itself, or its square on a square-root axis.
    fn size(&self, x: f64) -> f64 {
        if self.square_root {
            x * x
        } else {
            x
        }
    }

    /// Whether `x` is at least `share` of the axis's range of sizes away from the start.
    pub fn moved(&self, x: f64, share: f64) -> bool {
        (self.size(x) - self.size(self.start)).abs()
            >= share * (self.size(self.hi) - self.size(self.lo)).abs()
    }
}

/// Assignments `(name, value)` applied on top of the baseline.
pub type Assignments = Vec<(String, f64)>;

/// Coordinates to assignments.
pub type AssignFn<'a> = dyn Fn(&[f64]) -> Assignments + Sync + 'a;

/// A candidate effect: its coordinates and the assignments they stand for.
pub struct Candidate<'a> {
    /// Name of the effect (a parameter name or an effect of the vocabulary).
    pub name: String,
    /// The searched coordinates.
    pub axes: Vec<Axis>,
    /// The assignments for coordinates `x` (one per axis).
    pub assign: Box<AssignFn<'a>>,
    /// Whether the coordinates' starts put nothing new into the model (a parameter at its
    /// baseline, a delay of 0): only then must a finding move away from them by
    /// [`Settings::min_shift`]. A refinement of a value another analysis seeded, and an effect
    /// that is present wherever its coordinates are (a mode, a zero), are credited with any move.
    pub start_is_baseline: bool,
}

/// Normalised squared error of the simulation with extra assignments (lower is better).
pub type Cost<'a> = dyn Fn(&[(String, f64)]) -> Result<f64, String> + Sync + 'a;

/// Hears how far the search is: `(done, total, stage)`, the candidates fitted of a round's
/// total, or the joint refinement's iterations of its most.
pub type Progress<'a> = dyn Fn(usize, usize, &str) + Sync + 'a;

/// How hard the search looks and what it demands of a finding.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Evidence a finding must bring: ΔBIC below minus this.
    pub bic_margin: f64,
    /// Share of the error above the noise floor a finding must remove.
    pub min_improvement: f64,
    /// At most this many findings.
    pub max_findings: usize,
    /// Golden-section iterations on the bracket the scan found.
    pub iterations: usize,
    /// Leading candidates of a round that are refined jointly with the kept effects.
    pub joint: usize,
    /// A finding must move at least one coordinate from its start by this fraction of the
    /// axis ([`Axis::moved`]; of the range of sizes on a square-root axis): where stick-slip or
    /// a quantised encoder makes the cost jump, a change too small to mean anything physically
    /// can still buy a large fall of the cost.
    pub min_shift: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            bic_margin: 10.0,
            min_improvement: 0.2,
            max_findings: 4,
            iterations: 10,
            joint: 2,
            min_shift: 0.005,
        }
    }
}

/// A kept effect.
#[derive(Clone, Debug)]
pub struct Finding {
    /// Index into the candidate list.
    pub candidate: usize,
    /// Fitted coordinates.
    pub x: Vec<f64>,
    /// The assignments they stand for.
    pub assignments: Assignments,
    /// The BIC change when it was kept (negative).
    pub delta_bic: f64,
}

/// The outcome of [`search`].
#[derive(Clone, Debug)]
pub struct Fit {
    /// Kept effects, in the order found, with their jointly refined values.
    pub findings: Vec<Finding>,
    /// Cost of the baseline.
    pub baseline_cost: f64,
    /// Cost with every finding applied.
    pub cost: f64,
}

impl Fit {
    /// Every finding's assignments, in order.
    pub fn assignments(&self) -> Assignments {
        findings_assignments(&self.findings)
    }
}

/// Minimum of `f` on `[lo, hi]`: golden-section search.
fn golden(
    f: &mut dyn FnMut(f64) -> Result<f64, String>,
    mut lo: f64,
    mut hi: f64,
    iterations: usize,
) -> Result<(f64, f64), String> {
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    for _ in 0..iterations {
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

/// Minimum of `f` on the axis: a coarse scan of its points (so a cost with several dips is
/// not trapped in the wrong one), then golden section between the best point's neighbours.
fn scan_then_golden(
    f: &mut dyn FnMut(f64) -> Result<f64, String>,
    &Axis { lo, hi, points, .. }: &Axis,
    settings: &Settings,
    (start, at_start): (f64, f64),
) -> Result<(f64, f64), String> {
    // The start (usually "as the baseline") competes with the scan: a small effect whose
    // optimum lies between the start and the nearest grid point is searched around the start.
    let n = points.max(3);
    let step = (hi - lo) / (n - 1) as f64;
    let mut best = (start, at_start, ((start - lo) / step).round() as usize);
    for k in 0..n {
        let x = lo + step * k as f64;
        let c = f(x)?;
        if c < best.1 {
            best = (x, c, k);
        }
    }
    let a = lo + step * best.2.saturating_sub(1) as f64;
    let b = (lo + step * (best.2 + 1) as f64).min(hi);
    let (x, c) = golden(f, a, b, settings.iterations)?;
    Ok(if c < best.1 { (x, c) } else { (best.0, best.1) })
}

/// Coordinate-wise minimisation of one candidate on top of `kept`, from its axes' starts, each
/// axis scanned whole and then searched by golden section; two passes when there is more than
/// one axis.
fn minimise(
    candidate: &Candidate,
    kept: &[(String, f64)],
    cost: &Cost,
    settings: &Settings,
) -> Result<(Vec<f64>, f64), String> {
    let with = |x: &[f64]| {
        let mut a = kept.to_vec();
        a.extend((candidate.assign)(x));
        cost(&a)
    };
    let mut x: Vec<f64> = candidate.axes.iter().map(|a| a.start).collect();
    let mut best = with(&x)?;
    let passes = if candidate.axes.len() > 1 { 2 } else { 1 };
    for _ in 0..passes {
        for (j, axis) in candidate.axes.iter().enumerate() {
            let mut along = |v: f64| {
                let mut trial = x.clone();
                trial[j] = v;
                with(&trial)
            };
            let (v, c) = scan_then_golden(&mut along, axis, settings, (x[j], best))?;
            x[j] = v;
            best = c;
        }
    }
    Ok((x, best))
}

/// The greedy search over `candidates`; `samples` is the number of residuals behind the cost,
/// `noise_floor` the cost a perfect model would leave (measurement noise alone); `progress`
/// hears of every candidate fitted and of each refinement.
pub fn search(
    candidates: &[Candidate],
    cost: &Cost,
    samples: usize,
    noise_floor: f64,
    settings: &Settings,
    progress: &Progress,
) -> Result<Fit, String> {
    let n = samples.max(1) as f64;
    let floor = 1e-12 * n;
    let bic = |c: f64| n * c.max(floor).ln();
    let baseline_cost = cost(&[])?;
    let mut current = baseline_cost;
    let mut findings: Vec<Finding> = Vec::new();
    let excess = |c: f64| (c - noise_floor).max(0.0);
    while findings.len() < settings.max_findings && current > NOISE_MARGIN * noise_floor {
        let scored = fit_open(candidates, &findings, cost, settings, progress)?;
        let best = best_jointly(candidates, &findings, scored, cost, settings, progress)?;
        let Some((mut tentative, c)) = best else {
            break;
        };
        let k = tentative.len() - 1;
        // The joint refinement may have moved the kept effects to a better point that they
        // reach without the candidate too: that fall is theirs, not its.
        let alone = cost(&findings_assignments(&tentative[..k]))?;
        if alone < current {
            findings = tentative[..k].to_vec();
            current = alone;
        }
        let candidate = &candidates[tentative[k].candidate];
        let delta = bic(c) + candidate.axes.len() as f64 * n.ln() - bic(current);
        let moved = !candidate.start_is_baseline
            || candidate
                .axes
                .iter()
                .zip(&tentative[k].x)
                .any(|(a, x)| a.moved(*x, settings.min_shift));
        let earns = delta < -settings.bic_margin
            && excess(c) < (1.0 - settings.min_improvement) * excess(current);
        if !(earns && moved) {
            break;
        }
        tentative[k].delta_bic = delta;
        // Converge what is kept, so the next candidate is credited only with what it adds,
        // not with what the kept ones still had to move.
        findings = tentative;
        current = refine(candidates, &mut findings, cost, progress)?;
    }
    Ok(Fit {
        cost: cost(&findings_assignments(&findings))?,
        findings,
        baseline_cost,
    })
}

/// Each candidate not yet among `findings` fitted alone beside them (in parallel), best first:
/// its index, its coordinates and its cost.
fn fit_open(
    candidates: &[Candidate],
    findings: &[Finding],
    cost: &Cost,
    settings: &Settings,
    progress: &Progress,
) -> Result<Vec<(usize, Vec<f64>, f64)>, String> {
    let kept = findings_assignments(findings);
    let open: Vec<usize> = (0..candidates.len())
        .filter(|i| !findings.iter().any(|f| f.candidate == *i))
        .collect();
    let stage = format!(
        "effect {} of at most {}",
        findings.len() + 1,
        settings.max_findings
    );
    let done = AtomicUsize::new(0);
    progress(0, open.len(), &stage);
    let mut scored: Vec<(usize, Vec<f64>, f64)> = open
        .par_iter()
        .map(|&i| {
            let fitted = minimise(&candidates[i], &kept, cost, settings);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, open.len(), &stage);
            fitted.map(|(x, v)| (i, x, v))
        })
        .collect::<Result<_, String>>()?;
    scored.sort_by(|a, b| a.2.total_cmp(&b.2));
    Ok(scored)
}

/// The leading candidates of `scored`, each refined jointly with `findings` (effects that
/// trade off against one kept earlier only show once the kept ones may move too): the best of
/// them as the findings it would make, with its cost; `None` when there is none.
fn best_jointly(
    candidates: &[Candidate],
    findings: &[Finding],
    scored: Vec<(usize, Vec<f64>, f64)>,
    cost: &Cost,
    settings: &Settings,
    progress: &Progress,
) -> Result<Option<(Vec<Finding>, f64)>, String> {
    let leaders = if findings.is_empty() {
        1
    } else {
        settings.joint
    };
    let tried: Vec<(Vec<Finding>, f64)> = scored
        .into_iter()
        .take(leaders)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(i, x, _)| {
            let mut tentative = findings.to_vec();
            tentative.push(Finding {
                candidate: i,
                assignments: (candidates[i].assign)(&x),
                x,
                delta_bic: 0.0,
            });
            let refined = refine(candidates, &mut tentative, cost, progress)?;
            Ok((tentative, refined))
        })
        .collect::<Result<_, String>>()?;
    Ok(tried.into_iter().min_by(|a, b| a.1.total_cmp(&b.1)))
}

fn findings_assignments(findings: &[Finding]) -> Assignments {
    findings
        .iter()
        .flat_map(|f| f.assignments.iter().cloned())
        .collect()
}

/// Refit every kept effect together (Nelder-Mead over all their coordinates, from where the
/// greedy search left them, kept inside the bounds): an effect kept early is corrected for the
/// ones found after it, and effects that trade off against each other move along their ridge.
fn refine(
    candidates: &[Candidate],
    findings: &mut [Finding],
    cost: &Cost,
    progress: &Progress,
) -> Result<f64, String> {
    let current = cost(&findings_assignments(findings))?;
    if findings.is_empty() {
        return Ok(current);
    }
    let axes: Vec<Axis> = findings
        .iter()
        .flat_map(|f| candidates[f.candidate].axes.iter().copied())
        .collect();
    let x0: Vec<f64> = findings.iter().flat_map(|f| f.x.iter().copied()).collect();
    let max_iterations = REFINE_ITERATIONS_PER_AXIS * axes.len();
    let iterations = Arc::new(AtomicUsize::new(0));
    let joint = Joint {
        candidates,
        findings,
        axes: &axes,
        cost,
        progress,
        iterations: Arc::clone(&iterations),
        max_iterations,
    };
    let mut simplex = vec![x0.clone()];
    for (j, a) in axes.iter().enumerate() {
        let mut x = x0.clone();
        let step = (a.hi - a.lo) / (a.points.max(3) - 1) as f64 / 2.0;
        x[j] = if x[j] + step <= a.hi {
            x[j] + step
        } else {
            x[j] - step
        };
        simplex.push(x);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-5 * current.max(1e-300))
        .map_err(|e| e.to_string())?;
    let result = Executor::new(joint, solver)
        .configure(|state| state.max_iters(max_iterations as u64))
        .add_observer(IterationCounter(iterations), ObserverMode::Always)
        .run()
        .map_err(|e| e.to_string())?;
    let state = result.state();
    let (Some(x), value) = (state.get_best_param(), state.get_best_cost()) else {
        return Ok(current);
    };
    if value >= current {
        return Ok(current);
    }
    let x = clamp_to(&axes, x);
    let mut offset = 0;
    for f in findings.iter_mut() {
        let k = candidates[f.candidate].axes.len();
        f.x = x[offset..offset + k].to_vec();
        f.assignments = (candidates[f.candidate].assign)(&f.x);
        offset += k;
    }
    Ok(value)
}

/// The search stops once the cost is within this factor of the noise floor.
const NOISE_MARGIN: f64 = 1.1;

/// Nelder-Mead iterations allowed per refined coordinate.
const REFINE_ITERATIONS_PER_AXIS: usize = 40;

fn clamp_to(axes: &[Axis], x: &[f64]) -> Vec<f64> {
    x.iter()
        .zip(axes)
        .map(|(v, a)| v.clamp(a.lo, a.hi))
        .collect()
}

/// The kept effects' joint cost, as argmin sees it.
/// Counts the solver's iterations where the cost, which reports progress, can read them.
struct IterationCounter(Arc<AtomicUsize>);

impl<I: State> Observe<I> for IterationCounter {
    fn observe_iter(&mut self, state: &I, _: &KV) -> Result<(), argmin::core::Error> {
        self.0.store(state.get_iter() as usize, Ordering::Relaxed);
        Ok(())
    }
}

struct Joint<'a, 'b> {
    candidates: &'a [Candidate<'b>],
    findings: &'a [Finding],
    axes: &'a [Axis],
    cost: &'a Cost<'b>,
    /// Hears of each run: iterations done of at most `max_iterations`.
    progress: &'a Progress<'b>,
    iterations: Arc<AtomicUsize>,
    max_iterations: usize,
}

impl CostFunction for Joint<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let inside = clamp_to(self.axes, x);
        // Outside the bounds the cost grows with the distance, so the simplex turns back.
        let outside: f64 = x.iter().zip(&inside).map(|(a, b)| (a - b).abs()).sum();
        let mut offset = 0;
        let mut assignments = Assignments::new();
        for f in self.findings {
            let k = self.candidates[f.candidate].axes.len();
            assignments.extend((self.candidates[f.candidate].assign)(
                &inside[offset..offset + k],
            ));
            offset += k;
        }
        (self.progress)(
            self.iterations.load(Ordering::Relaxed),
            self.max_iterations,
            "refining the kept effects together (iterations, at most)",
        );
        let c = (self.cost)(&assignments).map_err(argmin::core::Error::msg)?;
        Ok(c * (1.0 + outside))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy "simulation": y = a·t + b·t² + noise-free, a and b to be found.
    fn toy(truth: (f64, f64)) -> impl Fn(&[(String, f64)]) -> Result<f64, String> + Sync {
        move |extra: &[(String, f64)]| {
            let (mut a, mut b) = (1.0, 0.0);
            for (name, v) in extra {
                match name.as_str() {
                    "a" => a = *v,
                    "b" => b = *v,
                    _ => return Err(format!("unknown {name}")),
                }
            }
            Ok((0..200)
                .map(|k| {
                    let t = k as f64 * 0.01;
                    let e = (a - truth.0) * t + (b - truth.1) * t * t;
                    e * e
                })
                .sum::<f64>()
                + 1e-3)
        }
    }

    fn candidates() -> Vec<Candidate<'static>> {
        vec![
            Candidate {
                name: "a".into(),
                axes: vec![Axis {
                    lo: 0.0,
                    hi: 3.0,
                    start: 1.0,
                    points: 7,
                    square_root: false,
                }],
                assign: Box::new(|x| vec![("a".into(), x[0])]),
                start_is_baseline: true,
            },
            Candidate {
                name: "b".into(),
                axes: vec![Axis {
                    lo: -2.0,
                    hi: 2.0,
                    start: 0.0,
                    points: 7,
                    square_root: false,
                }],
                assign: Box::new(|x| vec![("b".into(), x[0])]),
                start_is_baseline: true,
            },
        ]
    }

    /// The search over the toy candidates with default settings and no progress.
    fn fit_to(cost: &Cost) -> Fit {
        search(
            &candidates(),
            cost,
            200,
            1e-3,
            &Settings::default(),
            &|_, _, _| {},
        )
        .unwrap()
    }

    #[test]
    fn finds_one_effect_and_nothing_more() {
        let cost = toy((1.7, 0.0));
        let fit = fit_to(&cost);
        assert_eq!(fit.findings.len(), 1, "{fit:?}");
        assert_eq!(fit.findings[0].candidate, 0);
        assert!((fit.findings[0].x[0] - 1.7).abs() < 1e-3, "{fit:?}");
    }

    #[test]
    fn finds_two_effects_and_refines_the_first() {
        let cost = toy((1.4, 0.8));
        let fit = fit_to(&cost);
        assert_eq!(fit.findings.len(), 2, "{fit:?}");
        let value = |name: &str| {
            fit.assignments()
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| *v)
                .unwrap()
        };
        assert!((value("a") - 1.4).abs() < 0.02, "{fit:?}");
        assert!((value("b") - 0.8).abs() < 0.02, "{fit:?}");
    }

    #[test]
    fn the_baseline_itself_gives_nothing() {
        let cost = toy((1.0, 0.0));
        let fit = fit_to(&cost);
        assert!(fit.findings.is_empty(), "{fit:?}");
    }
}
