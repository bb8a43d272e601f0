//! Diagnosis: the residual `ln(measured / model)`, how wrong the model is and where, and a
//! greedy search that fits effects from the vocabulary to the residual and keeps one only when
//! the Bayesian information criterion says the data support it (ΔBIC < −[`BIC_MARGIN`]).

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{Complex, DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;

use crate::effects::{Effect, Kind, KINDS};
use crate::frf::Frf;

/// Evidence a new effect must bring: a BIC drop of more than this ("very strong" on Kass and
/// Raftery's scale).
pub const BIC_MARGIN: f64 = 10.0;
/// At most this many effects are kept.
pub const MAX_EFFECTS: usize = 4;

const NEPER_TO_DB: f64 = 8.685889638065035;

/// `ln(measured / model)` per frequency, with weights.
#[derive(Clone, Debug)]
pub struct Residual {
    /// Frequencies (Hz).
    pub freq_hz: Vec<f64>,
    /// Log gain ratio (Np) + j phase difference (rad), phase continuous and near 0 at the
    /// lowest frequency.
    pub log: Vec<Complex<f64>>,
    /// Weight per point (from coherence: √(γ²/(1−γ²)), normalised to mean 1; 1 without).
    pub weight: Vec<f64>,
    /// The model's mechanical pole (Hz), when it has a single real one the data can move:
    /// then [`Kind::MechanicalPole`] is searched too.
    pub model_pole_hz: Option<f64>,
    /// The gain the search's gain ranges are centred on: 1, or for a drive far from the model
    /// the rigid body's gain ratio read off the data first ([`Residual::rigid_body_gain`]).
    pub gain_centre: f64,
}

/// A model within this factor of the data's gain is searched around itself; beyond it the
/// gain ranges are centred on the data's ([`Residual::rigid_body_gain`]).
pub const GAIN_RANGE: f64 = 10.0;

/// RMS errors of a residual.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors {
    /// RMS of the gain error (dB).
    pub mag_rms_db: f64,
    /// RMS of the phase error (deg).
    pub phase_rms_deg: f64,
    /// Frequency of the largest gain error (Hz).
    pub worst_hz: f64,
    /// Band holding the central 80 % of the squared error (Hz).
    pub band_hz: (f64, f64),
}

/// The residual is taken for noise while its weighted mean square stays within this many times
/// the noise's: an RMS within 1.5× the noise. A chi-square test on the mean square with a wide
/// margin, since real spectral estimates have errors correlated between neighbouring points.
pub const NOISE_RATIO: f64 = 2.25;
/// No response is trusted closer than this: noise deviations are at least this (Np, rad), about
/// 0.001 dB and 0.006°.
pub const NOISE_FLOOR: f64 = 1e-4;

/// The measurement noise of a response at unit weight: standard deviations of the log gain (Np)
/// and of the phase (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Of ln |H| (Np).
    pub log_gain: f64,
    /// Of arg H (rad).
    pub phase: f64,
}

impl Noise {
    /// The gain noise in dB.
    pub fn mag_db(&self) -> f64 {
        self.log_gain * NEPER_TO_DB
    }

    /// The phase noise in degrees.
    pub fn phase_deg(&self) -> f64 {
        self.phase.to_degrees()
    }
}

/// The standard deviation of Gaussian samples from the RMS of their smallest 80 % in magnitude:
/// robust to a fifth of outliers (the points at a sharp resonance), and with a spread of about 8 %
/// over 200 points where the median absolute value has 10 %.
fn robust_deviation(values: impl Iterator<Item = f64>) -> f64 {
    let mut a: Vec<f64> = values.map(f64::abs).collect();
    a.sort_by(f64::total_cmp);
    let kept = &a[..(a.len() * 4).div_ceil(5)];
    if kept.is_empty() {
        return 0.0;
    }
    (kept.iter().map(|v| v * v).sum::<f64>() / kept.len() as f64).sqrt() / TRIMMED_GAUSSIAN_RMS
}

/// √E[z² | |z| below its 80th percentile] for a standard Gaussian z: the trimmed RMS of unit noise.
const TRIMMED_GAUSSIAN_RMS: f64 = 0.661_607_583_771_255_5;

/// First and last index of the stretch holding the central 80 % of `energy` (10 % of the total
/// before it, 10 % after): where an error sits, in frequency or in time.
pub fn central_band(energy: &[f64]) -> (usize, usize) {
    let total: f64 = energy.iter().sum();
    let mut acc = 0.0;
    let (mut lo, mut hi) = (0, energy.len().saturating_sub(1));
    for (k, e) in energy.iter().enumerate() {
        let before = acc;
        acc += e;
        if before < 0.1 * total && acc >= 0.1 * total {
            lo = k;
        }
        if before < 0.9 * total && acc >= 0.9 * total {
            hi = k;
        }
    }
    (lo, hi)
}

impl Residual {
    /// The residual of `measured` against the model's complex response at the same points.
    pub fn new(measured: &Frf, model: &[Complex<f64>]) -> Self {
        let mut log: Vec<Complex<f64>> = measured
            .mag_db
            .iter()
            .zip(&measured.phase_deg)
            .zip(model)
            .map(|((m, p), h)| {
                Complex::new(m / NEPER_TO_DB - h.norm().ln(), p.to_radians() - h.arg())
            })
            .collect();
        let tau = std::f64::consts::TAU;
        for k in 0..log.len() {
            let reference = if k == 0 { 0.0 } else { log[k - 1].im };
            log[k].im += tau * ((reference - log[k].im) / tau).round();
        }
        let weight = match &measured.coherence {
            Some(c) => {
                let raw: Vec<f64> = c.iter().map(|g| (g / (1.0 - g).max(1e-6)).sqrt()).collect();
                let mean = raw.iter().sum::<f64>() / raw.len() as f64;
                raw.iter().map(|w| w / mean).collect()
            }
            None => vec![1.0; log.len()],
        };
        Self {
            freq_hz: measured.freq_hz.clone(),
            log,
            weight,
            model_pole_hz: None,
            gain_centre: 1.0,
        }
    }

    /// The data's gain over the model's, as a robust linear estimate: the weighted median of
    /// the log gain ratio over the band. The rigid body dominates most of a drive's band, and a
    /// median is not moved by the resonances on either side.
    pub fn rigid_body_gain(&self) -> f64 {
        let mut points: Vec<(f64, f64)> = self
            .log
            .iter()
            .zip(&self.weight)
            .map(|(z, w)| (z.re, *w))
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: f64 = points.iter().map(|p| p.1).sum();
        let mut acc = 0.0;
        for (value, w) in &points {
            acc += w;
            if acc >= total / 2.0 {
                return value.exp();
            }
        }
        1.0
    }

    /// The same residual with its gain ranges centred on the data's rigid-body gain when the
    /// model is more than [`GAIN_RANGE`] away from it (a drive nowhere near the model's).
    pub fn centred_on_the_data(mut self) -> Self {
        let g = self.rigid_body_gain();
        if !(1.0 / GAIN_RANGE..=GAIN_RANGE).contains(&g) {
            self.gain_centre = g;
        }
        self
    }

    /// The same residual, with the model's mechanical pole (Hz) known to the search.
    pub fn with_model_pole(mut self, pole_hz: Option<f64>) -> Self {
        self.model_pole_hz = pole_hz;
        self
    }

    /// The kinds the search tries on this residual.
    fn kinds(&self) -> Vec<Kind> {
        let mut kinds = KINDS.to_vec();
        if self.model_pole_hz.is_some() {
            kinds.push(Kind::MechanicalPole);
        }
        kinds
    }

    /// The residual left after removing `effects`.
    pub fn without(&self, effects: &[Effect]) -> Residual {
        let mut out = self.clone();
        let mut buffer = vec![Complex::from(0.0); self.log.len()];
        for e in effects {
            e.log_response(&self.freq_hz, &mut buffer);
            for (r, b) in out.log.iter_mut().zip(&buffer) {
                *r -= b;
            }
        }
        out
    }

    /// RMS errors and where they sit.
    pub fn errors(&self) -> Errors {
        let n = self.log.len() as f64;
        let db: Vec<f64> = self.log.iter().map(|z| z.re * NEPER_TO_DB).collect();
        let mag_rms_db = (db.iter().map(|d| d * d).sum::<f64>() / n).sqrt();
        let phase_rms_deg = (self
            .log
            .iter()
            .map(|z| z.im.to_degrees().powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let worst = db
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map_or(0, |(k, _)| k);
        let energy: Vec<f64> = self.log.iter().map(|z| z.norm_sqr()).collect();
        let (lo, hi) = central_band(&energy);
        Errors {
            mag_rms_db,
            phase_rms_deg,
            worst_hz: self.freq_hz[worst],
            band_hz: (self.freq_hz[lo], self.freq_hz[hi]),
        }
    }

    /// The measurement noise, from the roughness of the residual along the frequency list: for
    /// white noise of deviation σ the second difference of neighbouring points has deviation
    /// √6 σ, while the smooth part (the model's error, an effect) hardly moves it, and the
    /// trimmed RMS ignores the few points at a sharp resonance. The coherence weights give how
    /// the noise varies along the list; the roughness gives its level.
    pub fn noise(&self) -> Noise {
        let weighted: Vec<Complex<f64>> = self
            .log
            .iter()
            .zip(&self.weight)
            .map(|(z, w)| z * *w)
            .collect();
        let second = |part: fn(&Complex<f64>) -> f64| {
            robust_deviation(
                weighted
                    .windows(3)
                    .map(|w| part(&w[2]) - 2.0 * part(&w[1]) + part(&w[0])),
            ) / 6f64.sqrt()
        };
        Noise {
            log_gain: second(|z| z.re).max(NOISE_FLOOR),
            phase: second(|z| z.im).max(NOISE_FLOOR),
        }
    }

    /// Weighted mean square of the residual in units of `noise`, gain and phase alike: about 1
    /// when what remains is noise.
    pub fn noise_ratio(&self, noise: &Noise) -> f64 {
        let sum: f64 = self
            .log
            .iter()
            .zip(&self.weight)
            .map(|(z, w)| (w * z.re / noise.log_gain).powi(2) + (w * z.im / noise.phase).powi(2))
            .sum();
        sum / (2 * self.log.len()).max(1) as f64
    }

    /// Whether what remains is consistent with `noise` ([`NOISE_RATIO`]).
    pub fn is_noise(&self, noise: &Noise) -> bool {
        self.noise_ratio(noise) <= NOISE_RATIO
    }

    /// The weighted residual as one real vector: log gains, then phases.
    pub fn weighted(&self) -> Vec<f64> {
        let n = self.log.len();
        (0..2 * n)
            .map(|i| {
                let (z, w) = (self.log[i % n], self.weight[i % n]);
                w * if i < n { z.re } else { z.im }
            })
            .collect()
    }

    /// Weighted sum of squares.
    pub fn sse(&self) -> f64 {
        self.log
            .iter()
            .zip(&self.weight)
            .map(|(z, w)| w * w * z.norm_sqr())
            .sum()
    }
}

/// Physical range of each parameter of `kind` for a band `[f0, f1]` Hz: frequencies within a
/// factor 5 of the band, dampings in [0.005, 1] (above 1 a "complex" pole is two real ones), delays
/// up to 5 periods of the top frequency, gains within a factor 20 of `g` (1, or the data's
/// rigid-body gain for a drive far from the model).
fn bounds(kind: Kind, f0: f64, f1: f64, g: f64) -> Vec<(f64, f64)> {
    let freq = (f0 / 5.0, f1 * 5.0);
    let zeta = (0.005, 1.0);
    match kind {
        Kind::ResonancePair => vec![freq, zeta, freq, zeta],
        Kind::ComplexPole => vec![freq, zeta],
        Kind::RealPole | Kind::RealZero | Kind::RhpZero | Kind::HighPass => vec![freq],
        Kind::TimeDelay => vec![(1e-7, 5.0 / f1)],
        Kind::Gain => vec![(g / 20.0, g * 20.0)],
        Kind::MechanicalPole => vec![(g / 20.0, g * 20.0), (f0 / 50.0, f1 * 5.0)],
    }
}

/// `p = lo (hi/lo)^σ(θ)`: an unconstrained coordinate for a bounded positive parameter.
fn from_free(theta: f64, (lo, hi): (f64, f64)) -> f64 {
    lo * (hi / lo).powf(1.0 / (1.0 + (-theta).exp()))
}

/// Inverse of [`from_free`] (values are pulled just inside the range).
fn to_free(p: f64, (lo, hi): (f64, f64)) -> f64 {
    let u = ((p / lo).ln() / (hi / lo).ln()).clamp(1e-6, 1.0 - 1e-6);
    (u / (1.0 - u)).ln()
}

/// Joint fit of several effects to a residual, in bounded coordinates.
struct Fit<'a> {
    residual: &'a Residual,
    kinds: Vec<Kind>,
    ranges: Vec<(f64, f64)>,
    theta: DVector<f64>,
}

impl Fit<'_> {
    fn effects_at(&self, theta: &DVector<f64>) -> Vec<Effect> {
        let mut k = 0;
        self.kinds
            .iter()
            .map(|&kind| {
                let n = kind.n_params();
                let mut params: Vec<f64> = (0..n)
                    .map(|i| from_free(theta[k + i], self.ranges[k + i]))
                    .collect();
                k += n;
                if kind == Kind::MechanicalPole {
                    params.push(self.residual.model_pole_hz.expect("searched only with it"));
                }
                Effect { kind, params }
            })
            .collect()
    }

    fn residual_vector(&self, theta: &DVector<f64>) -> DVector<f64> {
        DVector::from_vec(self.residual.without(&self.effects_at(theta)).weighted())
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Fit<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.theta.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.theta.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residual_vector(&self.theta);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        central_jacobian(&self.theta, &|theta| Some(self.residual_vector(theta)))
    }
}

/// The Jacobian of `f` at `theta` by central differences (steps of 1e-6 in the coordinates),
/// or `None` when `f` fails or any entry is not finite.
pub fn central_jacobian(
    theta: &DVector<f64>,
    f: &dyn Fn(&DVector<f64>) -> Option<DVector<f64>>,
) -> Option<DMatrix<f64>> {
    let h = 1e-6;
    let columns = (0..theta.len())
        .map(|c| {
            let (mut up, mut down) = (theta.clone(), theta.clone());
            up[c] += h;
            down[c] -= h;
            Some((f(&up)? - f(&down)?) / (2.0 * h))
        })
        .collect::<Option<Vec<_>>>()?;
    let j = DMatrix::from_columns(&columns);
    j.iter().all(|v| v.is_finite()).then_some(j)
}

/// Starting points for one effect on the current residual: a coarse grid over the band.
fn candidates(kind: Kind, residual: &Residual) -> Vec<Vec<f64>> {
    let freq_hz = &residual.freq_hz;
    let (f0, f1) = (freq_hz[0], *freq_hz.last().expect("non-empty"));
    let grid = |n: usize, lo: f64, hi: f64| -> Vec<f64> {
        (0..n)
            .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
            .collect()
    };
    let freqs = grid(40, f0, f1);
    let dampings = [0.03, 0.1, 0.25, 0.5];
    let mut out = Vec::new();
    match kind {
        Kind::ResonancePair => {
            for &fp in &freqs {
                for ratio in [0.15, 0.3, 0.5, 0.7, 0.85] {
                    for &zz in &dampings {
                        for &zp in &dampings {
                            out.push(vec![fp * ratio, zz, fp, zp]);
                        }
                    }
                }
            }
        }
        Kind::ComplexPole => {
            for &fp in &freqs {
                for &z in &dampings {
                    out.push(vec![fp, z]);
                }
            }
        }
        Kind::RealPole | Kind::RealZero | Kind::RhpZero | Kind::HighPass => {
            out.extend(grid(40, f0 * 0.3, f1 * 3.0).into_iter().map(|f| vec![f]))
        }
        Kind::TimeDelay => out.extend(grid(30, 0.005 / f1, 0.5 / f1).into_iter().map(|d| vec![d])),
        Kind::Gain => out.extend(
            [0.5, 0.8, 1.25, 2.0]
                .into_iter()
                .map(|g| vec![g * residual.gain_centre]),
        ),
        Kind::MechanicalPole => {
            let model = residual.model_pole_hz.expect("searched only with it");
            for f in grid(20, f0 / 20.0, f1) {
                for g in [0.5, 0.8, 1.25, 2.0] {
                    out.push(vec![g * residual.gain_centre, f, model]);
                }
            }
        }
    }
    out
}

/// The best grid start for `kind` against `residual`.
fn best_start(kind: Kind, residual: &Residual) -> Effect {
    candidates(kind, residual)
        .into_iter()
        .map(|params| Effect { kind, params })
        .map(|e| {
            let sse = residual.without(std::slice::from_ref(&e)).sse();
            (e, sse)
        })
        .filter(|(_, sse)| sse.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(e, _)| e)
        .expect("at least one finite start")
}

/// Jointly refine `effects` against `residual`; returns the fitted effects and the SSE.
pub fn refine(residual: &Residual, effects: &[Effect]) -> (Vec<Effect>, f64) {
    let (f0, f1) = (
        residual.freq_hz[0],
        *residual.freq_hz.last().expect("non-empty"),
    );
    let ranges: Vec<(f64, f64)> = effects
        .iter()
        .flat_map(|e| bounds(e.kind, f0, f1, residual.gain_centre))
        .collect();
    let values: Vec<f64> = effects
        .iter()
        .flat_map(|e| e.params[..e.kind.n_params()].iter().copied())
        .collect();
    let theta = DVector::from_iterator(
        values.len(),
        values.iter().zip(&ranges).map(|(p, r)| to_free(*p, *r)),
    );
    let problem = Fit {
        residual,
        kinds: effects.iter().map(|e| e.kind).collect(),
        ranges,
        theta,
    };
    let (fitted, _) = LevenbergMarquardt::new()
        .with_patience(200)
        .minimize(problem);
    let effects = fitted.effects_at(&fitted.theta);
    let sse = residual.without(&effects).sse();
    if sse.is_finite() {
        (effects, sse)
    } else {
        (effects, f64::INFINITY)
    }
}

/// Positive values `x0` that minimise the sum of squares of `residuals(x)`, by Levenberg–
/// Marquardt on their logarithms (so they stay positive) with a numerical Jacobian; `x0` itself
/// when no step improves on it. For refitting a model's own parameters to what effects found.
pub fn positive_least_squares(
    residuals: &(dyn Fn(&[f64]) -> Option<Vec<f64>> + Sync),
    x0: &[f64],
) -> Vec<f64> {
    struct Problem<'a> {
        residuals: &'a (dyn Fn(&[f64]) -> Option<Vec<f64>> + Sync),
        theta: DVector<f64>,
    }
    impl Problem<'_> {
        fn at(&self, theta: &DVector<f64>) -> Option<DVector<f64>> {
            let x: Vec<f64> = theta.iter().map(|t| t.exp()).collect();
            let r = (self.residuals)(&x)?;
            r.iter()
                .all(|v| v.is_finite())
                .then(|| DVector::from_vec(r))
        }
    }
    impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
        type ResidualStorage = Owned<f64, Dyn>;
        type JacobianStorage = Owned<f64, Dyn, Dyn>;
        type ParameterStorage = Owned<f64, Dyn>;
        fn set_params(&mut self, x: &DVector<f64>) {
            self.theta.copy_from(x);
        }
        fn params(&self) -> DVector<f64> {
            self.theta.clone()
        }
        fn residuals(&self) -> Option<DVector<f64>> {
            self.at(&self.theta)
        }
        fn jacobian(&self) -> Option<DMatrix<f64>> {
            central_jacobian(&self.theta, &|theta| self.at(theta))
        }
    }
    let theta = DVector::from_iterator(x0.len(), x0.iter().map(|x| x.ln()));
    let sse =
        |theta: &DVector<f64>, p: &Problem| p.at(theta).map_or(f64::INFINITY, |r| r.norm_squared());
    let problem = Problem { residuals, theta };
    let before = sse(&problem.theta, &problem);
    let (fitted, _) = LevenbergMarquardt::new()
        .with_patience(100)
        .minimize(problem);
    if sse(&fitted.theta, &fitted) < before {
        fitted.theta.iter().map(|t| t.exp()).collect()
    } else {
        x0.to_vec()
    }
}

/// The Bayesian information criterion of a fit leaving `sse` over `n` residuals with `k`
/// parameters; no fit is credited below the [`NOISE_FLOOR`], so that on noise-free data an
/// effect cannot be bought by rounding.
fn bic(sse: f64, n: usize, k: usize) -> f64 {
    let mean_square = (sse / n as f64).max(NOISE_FLOOR * NOISE_FLOOR);
    n as f64 * mean_square.ln() + k as f64 * (n as f64).ln()
}

/// One step of the search: what was tried and what was kept.
#[derive(Clone, Debug)]
pub struct Finding {
    /// The effect, as fitted jointly with the earlier findings.
    pub effect: Effect,
    /// The residual's errors after removing every finding up to this one.
    pub after: Errors,
    /// The BIC improvement that justified keeping it (negative).
    pub delta_bic: f64,
}

/// A candidate explanation: effects fitted jointly, with their SSE and BIC.
#[derive(Clone, Debug)]
struct Candidate {
    effects: Vec<Effect>,
    bic: f64,
}

/// Whether a fitted parameter sits on the edge of its range: the class is then likely wrong
/// (a "complex" pole pinned at ζ = 1 is two real poles), so the candidate is not used.
fn at_bound(effects: &[Effect], f0: f64, f1: f64, g: f64) -> bool {
    effects.iter().any(|e| {
        e.params
            .iter()
            .zip(bounds(e.kind, f0, f1, g))
            .any(|(p, (lo, hi))| (p / lo).ln().abs() < 1e-3 || (p / hi).ln().abs() < 1e-3)
    })
}

/// Fit the kinds in `kinds` jointly, starting each from the best grid point on what the ones
/// before it leave.
fn fit_set(residual: &Residual, base: &[Effect], kinds: &[Kind]) -> Option<Candidate> {
    let (f0, f1) = (
        residual.freq_hz[0],
        *residual.freq_hz.last().expect("non-empty"),
    );
    let mut start = base.to_vec();
    for &kind in kinds {
        let left = residual.without(&start);
        start.push(best_start(kind, &left));
    }
    let (effects, sse) = refine(residual, &start);
    if !sse.is_finite() || at_bound(&effects, f0, f1, residual.gain_centre) {
        return None;
    }
    let k = effects.iter().map(|e| e.kind.n_params()).sum();
    Some(Candidate {
        bic: bic(sse, 2 * residual.log.len(), k),
        effects,
    })
}

/// The search: every single effect and every pair (both orders of start), then greedy additions
/// to the best explanation. A larger explanation is kept only when it lowers the BIC by more than
/// [`BIC_MARGIN`] against the best smaller one.
pub fn search(residual: &Residual) -> Vec<Finding> {
    let n = 2 * residual.log.len();
    let none = Candidate {
        effects: Vec::new(),
        bic: bic(residual.sse(), n, 0),
    };
    let best_of = |cands: Vec<Option<Candidate>>| {
        cands
            .into_iter()
            .flatten()
            .min_by(|a, b| a.bic.total_cmp(&b.bic))
    };
    let kinds = residual.kinds();
    let singles = best_of(
        kinds
            .par_iter()
            .map(|&k| fit_set(residual, &[], &[k]))
            .collect(),
    );
    let mut orders = Vec::new();
    for (i, &a) in kinds.iter().enumerate() {
        for &b in kinds[i..].iter().filter(|&&b| a.combines_with(b)) {
            orders.push([a, b]);
            if a != b {
                orders.push([b, a]);
            }
        }
    }
    let pairs = best_of(
        orders
            .par_iter()
            .map(|pair| fit_set(residual, &[], pair))
            .collect(),
    );
    let mut best = none;
    for cand in [singles, pairs].into_iter().flatten() {
        if cand.bic < best.bic - BIC_MARGIN {
            best = cand;
        }
    }
    while best.effects.len() >= 2 && best.effects.len() < MAX_EFFECTS {
        let more = best_of(
            kinds
                .par_iter()
                .filter(|&&k| best.effects.iter().all(|e| e.kind.combines_with(k)))
                .map(|&k| fit_set(residual, &best.effects, &[k]))
                .collect(),
        );
        match more {
            Some(c) if c.bic < best.bic - BIC_MARGIN => best = c,
            _ => break,
        }
    }
    // Report each finding with the errors left after it and the ones before it, and the evidence
    // for it: the BIC rise when it alone is left out of the final explanation.
    let k_all: usize = best.effects.iter().map(|e| e.kind.n_params()).sum();
    (0..best.effects.len())
        .map(|i| {
            let others: Vec<Effect> = best
                .effects
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, e)| e.clone())
                .collect();
            let sse_without = residual.without(&others).sse();
            let k_without = k_all - best.effects[i].kind.n_params();
            Finding {
                effect: best.effects[i].clone(),
                after: residual.without(&best.effects[..=i]).errors(),
                delta_bic: best.bic - bic(sse_without, n, k_without),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf::log_space;

    /// A measured response: `model × effects × noise` (deterministic pseudo-noise).
    fn measured(effects: &[Effect], noise_db: f64) -> (Frf, Vec<Complex<f64>>) {
        let f = log_space(0.5, 200.0, 150);
        let model: Vec<Complex<f64>> = f
            .iter()
            .map(|&f| Complex::new(1.0, 0.0) / Complex::new(1.0, f))
            .collect();
        let mut seed = 12345u64;
        let mut rand = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let h: Vec<Complex<f64>> = f
            .iter()
            .zip(&model)
            .map(|(&f, m)| {
                let e: Complex<f64> = effects.iter().map(|e| e.response(f)).product();
                let noise = Complex::new(
                    noise_db * rand() / NEPER_TO_DB,
                    (noise_db * rand()).to_radians() * 6.6,
                );
                m * e * noise.exp()
            })
            .collect();
        (Frf::from_complex(f, &h, "u_cmd", "omega_meas"), model)
    }

    #[test]
    fn the_noise_is_read_from_the_roughness_and_a_smooth_error_is_not_noise() {
        // Uniform pseudo-noise in ±a has deviation a/√3.
        let (data, model) = measured(&[], 0.1);
        let residual = Residual::new(&data, &model);
        let noise = residual.noise();
        let (db, deg) = (0.1 / 3f64.sqrt(), 0.66 / 3f64.sqrt());
        assert!(
            (noise.mag_db() / db - 1.0).abs() < 0.2,
            "{} dB",
            noise.mag_db()
        );
        assert!(
            (noise.phase_deg() / deg - 1.0).abs() < 0.2,
            "{} deg",
            noise.phase_deg()
        );
        assert!(residual.is_noise(&noise));
        // A washout at 0.8 Hz, s/(s + w), outside the vocabulary: smooth, so the noise estimate
        // stays, and far above it.
        let (washed, model) = measured(&[], 0.1);
        let h: Vec<Complex<f64>> = washed
            .complex()
            .iter()
            .zip(&washed.freq_hz)
            .map(|(h, &f)| {
                let s = Complex::new(0.0, f / 0.8);
                h * s / (s + 1.0)
            })
            .collect();
        let washed = Frf::from_complex(washed.freq_hz.clone(), &h, "u_cmd", "omega_meas");
        let residual = Residual::new(&washed, &model);
        let noise = residual.noise();
        assert!(
            (noise.mag_db() / db - 1.0).abs() < 0.3,
            "{} dB",
            noise.mag_db()
        );
        assert!(
            !residual.is_noise(&noise),
            "ratio {}",
            residual.noise_ratio(&noise)
        );
    }

    #[test]
    fn finds_nothing_in_noise() {
        let (data, model) = measured(&[], 0.1);
        assert!(search(&Residual::new(&data, &model)).is_empty());
    }

    #[test]
    fn recovers_the_thesis_pseudo_dynamics() {
        let truth = Effect {
            kind: Kind::ResonancePair,
            params: vec![8.0, 0.4, 60.0, 0.25],
        };
        let (data, model) = measured(std::slice::from_ref(&truth), 0.1);
        let found = search(&Residual::new(&data, &model));
        assert_eq!(found.len(), 1, "{found:?}");
        let p = &found[0].effect.params;
        assert_eq!(found[0].effect.kind, Kind::ResonancePair);
        for (got, want, tol) in [
            (p[0], 8.0, 0.03),
            (p[1], 0.4, 0.25),
            (p[2], 60.0, 0.03),
            (p[3], 0.25, 0.25),
        ] {
            assert!((got / want - 1.0).abs() < tol, "{p:?}");
        }
        assert!(found[0].after.mag_rms_db < 0.2);
    }

    #[test]
    fn low_coherence_points_do_not_mislead_the_fit() {
        let truth = Effect {
            kind: Kind::ComplexPole,
            params: vec![30.0, 0.1],
        };
        let (mut data, model) = measured(std::slice::from_ref(&truth), 0.05);
        let mut coherence = vec![0.999; data.freq_hz.len()];
        // Ten points wrecked by a disturbance, which the analyser flags with a low coherence.
        for k in (20..120).step_by(10) {
            data.mag_db[k] += 6.0;
            data.phase_deg[k] -= 30.0;
            coherence[k] = 0.02;
        }
        data.coherence = Some(coherence);
        let found = search(&Residual::new(&data, &model));
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].effect.kind, Kind::ComplexPole);
        assert!(
            (found[0].effect.params[0] / 30.0 - 1.0).abs() < 0.01,
            "{found:?}"
        );
        assert!(
            (found[0].effect.params[1] / 0.1 - 1.0).abs() < 0.1,
            "{found:?}"
        );
    }

    #[test]
    fn noise_free_data_gets_one_finding_per_effect() {
        // Exact data: below the noise floor no effect is credited, and a drive has one rigid body.
        for (truth, model_pole) in [
            (
                Effect {
                    kind: Kind::MechanicalPole,
                    params: vec![0.09, 5.5, 1.0],
                },
                Some(1.0),
            ),
            (
                Effect {
                    kind: Kind::ComplexPole,
                    params: vec![30.0, 0.1],
                },
                None,
            ),
        ] {
            let (data, model) = measured(std::slice::from_ref(&truth), 0.0);
            let found = search(&Residual::new(&data, &model).with_model_pole(model_pole));
            assert_eq!(found.len(), 1, "{found:?}");
            assert_eq!(found[0].effect.kind, truth.kind, "{found:?}");
            for (got, want) in found[0].effect.params.iter().zip(&truth.params) {
                assert!((got / want - 1.0).abs() < 1e-3, "{found:?}");
            }
        }
    }

    #[test]
    fn finds_two_effects_at_once() {
        let truth = [
            Effect {
                kind: Kind::RealPole,
                params: vec![40.0],
            },
            Effect {
                kind: Kind::TimeDelay,
                params: vec![2e-3],
            },
        ];
        let (data, model) = measured(&truth, 0.05);
        let found = search(&Residual::new(&data, &model));
        let mut kinds: Vec<&str> = found.iter().map(|f| f.effect.kind.name()).collect();
        kinds.sort();
        assert_eq!(kinds, ["real_pole", "time_delay"], "{found:?}");
    }
}
