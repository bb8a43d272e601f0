//! Frequency responses from records: Welch's averaged cross spectra and the H1 estimate
//! H = Pxy / Pxx with the coherence |Pxy|² / (Pxx Pyy), computed as `scipy.signal.csd`,
//! `welch` and `coherence` compute them (the same window, segments, detrending and density
//! scaling: equal to 1e-9, tested in `tests/test_frf_estimate.py`); whole-period averaging when
//! the input repeats (rectangular frames of one period each, so a periodic excitation has no
//! leakage); and the reduction of the FFT's bins to log-spaced points by summing the spectra
//! over each band.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// A segment's taper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Window {
    /// Hann, periodic (scipy's `get_window('hann', n)`, the default of `scipy.signal.welch`).
    Hann,
    /// Hann, symmetric (MATLAB's `hann(n)`).
    HannSymmetric,
    /// Hamming, periodic (MATLAB's `tfestimate` default is the symmetric one).
    Hamming,
    /// No taper (`boxcar`): for whole periods of a periodic input.
    Rectangular,
}

impl Window {
    /// The window's `n` coefficients.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        let (a0, periodic) = match self {
            Window::Hann => (0.5, true),
            Window::HannSymmetric => (0.5, false),
            Window::Hamming => (0.54, true),
            Window::Rectangular => return vec![1.0; n],
        };
        let m = if periodic {
            n
        } else {
            n.saturating_sub(1).max(1)
        } as f64;
        (0..n)
            .map(|k| a0 - (1.0 - a0) * (2.0 * std::f64::consts::PI * k as f64 / m).cos())
            .collect()
    }

    /// How reports name it.
    pub fn name(self) -> &'static str {
        match self {
            Window::Hann => "hann",
            Window::HannSymmetric => "hann-symmetric",
            Window::Hamming => "hamming",
            Window::Rectangular => "rectangular",
        }
    }
}

/// What is taken out of each segment before its transform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detrend {
    /// Nothing.
    None,
    /// Its mean (scipy's default).
    Constant,
    /// Its least-squares line.
    Linear,
}

/// How Welch's estimate cuts the record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Welch {
    /// The taper.
    pub window: Window,
    /// Samples per segment (the FFT length).
    pub segment: usize,
    /// Samples shared by neighbouring segments.
    pub overlap: usize,
    /// What each segment loses first.
    pub detrend: Detrend,
}

impl Welch {
    /// Hann segments overlapping by half with their means removed: scipy's defaults, with a
    /// segment of `segment` samples.
    pub fn hann(segment: usize) -> Self {
        Self {
            window: Window::Hann,
            segment,
            overlap: segment / 2,
            detrend: Detrend::Constant,
        }
    }

    /// Check the settings against a record of `n` samples.
    pub fn check(&self, n: usize) -> Result<(), String> {
        if self.segment < 4 {
            return Err(format!(
                "a segment of {} samples is too short (at least 4)",
                self.segment
            ));
        }
        if self.segment > n {
            return Err(format!(
                "a segment of {} samples is longer than the record ({n})",
                self.segment
            ));
        }
        if self.overlap >= self.segment {
            return Err(format!(
                "an overlap of {} samples leaves no step between segments of {}",
                self.overlap, self.segment
            ));
        }
        Ok(())
    }
}

/// Averaged one-sided spectra of an input x and an output y at the FFT's bins, density-scaled
/// (units²/Hz), as scipy returns them.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossSpectra {
    /// Bin frequencies (Hz), from 0 to the Nyquist frequency.
    pub freq_hz: Vec<f64>,
    /// Input auto-spectrum.
    pub pxx: Vec<f64>,
    /// Output auto-spectrum.
    pub pyy: Vec<f64>,
    /// Cross spectrum E[conj(X)·Y] (scipy's `csd(x, y)`).
    pub pxy: Vec<Complex<f64>>,
    /// Segments averaged.
    pub segments: usize,
}

impl CrossSpectra {
    /// H1 = Pxy / Pxx at each bin.
    pub fn h1(&self) -> Vec<Complex<f64>> {
        self.pxy.iter().zip(&self.pxx).map(|(p, x)| p / x).collect()
    }

    /// The magnitude-squared coherence |Pxy|² / (Pxx Pyy) at each bin.
    pub fn coherence(&self) -> Vec<f64> {
        self.pxy
            .iter()
            .zip(self.pxx.iter().zip(&self.pyy))
            .map(|(p, (x, y))| (p.norm_sqr() / (x * y)).min(1.0))
            .collect()
    }
}

/// Remove a segment's trend in place.
fn detrend(seg: &mut [f64], how: Detrend) {
    let n = seg.len() as f64;
    match how {
        Detrend::None => {}
        Detrend::Constant => {
            let mean = seg.iter().sum::<f64>() / n;
            seg.iter_mut().for_each(|v| *v -= mean);
        }
        Detrend::Linear => {
            let tm = (n - 1.0) / 2.0;
            let mean = seg.iter().sum::<f64>() / n;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for (k, v) in seg.iter().enumerate() {
                let t = k as f64 - tm;
                sxy += t * (v - mean);
                sxx += t * t;
            }
            let slope = sxy / sxx;
            for (k, v) in seg.iter_mut().enumerate() {
                *v -= mean + slope * (k as f64 - tm);
            }
        }
    }
}

/// Welch's averaged cross spectra of input `x` and output `y` sampled at `fs` Hz.
pub fn welch(x: &[f64], y: &[f64], fs: f64, settings: &Welch) -> Result<CrossSpectra, String> {
    let n = x.len().min(y.len());
    settings.check(n)?;
    let len = settings.segment;
    let step = len - settings.overlap;
    let window = settings.window.coefficients(len);
    let scale = 1.0 / (fs * window.iter().map(|w| w * w).sum::<f64>());
    let fft = FftPlanner::new().plan_fft_forward(len);
    let bins = len / 2 + 1;
    let (mut pxx, mut pyy) = (vec![0.0; bins], vec![0.0; bins]);
    let mut pxy = vec![Complex::new(0.0, 0.0); bins];
    let mut segments = 0;
    let mut buffers = [vec![0.0; len], vec![0.0; len]];
    let mut spectra = [
        vec![Complex::new(0.0, 0.0); len],
        vec![Complex::new(0.0, 0.0); len],
    ];
    let mut start = 0;
    while start + len <= n {
        for ((buf, spectrum), signal) in buffers.iter_mut().zip(&mut spectra).zip([x, y]) {
            buf.copy_from_slice(&signal[start..start + len]);
            detrend(buf, settings.detrend);
            for ((s, b), w) in spectrum.iter_mut().zip(buf.iter()).zip(&window) {
                *s = Complex::new(b * w, 0.0);
            }
            fft.process(spectrum);
        }
        for k in 0..bins {
            let (a, b) = (spectra[0][k], spectra[1][k]);
            pxx[k] += a.norm_sqr();
            pyy[k] += b.norm_sqr();
            pxy[k] += a.conj() * b;
        }
        segments += 1;
        start += step;
    }
    for k in 0..bins {
        // One-sided: every bin but DC (and Nyquist for an even length) counts twice.
        let two_sided = k == 0 || (len % 2 == 0 && k == bins - 1);
        let s = scale * if two_sided { 1.0 } else { 2.0 } / segments as f64;
        pxx[k] *= s;
        pyy[k] *= s;
        pxy[k] *= s;
    }
    Ok(CrossSpectra {
        freq_hz: (0..bins).map(|k| k as f64 * fs / len as f64).collect(),
        pxx,
        pyy,
        pxy,
        segments,
    })
}

/// The input repeats itself this closely at most for a period to be found: the mismatch
/// Σ (x[k+P] − x[k])² over Σ x², once the mean is removed.
pub const PERIOD_MISMATCH: f64 = 0.01;

/// The shortest period (samples) after which `x` repeats itself (its mismatch under
/// [`PERIOD_MISMATCH`]), with at least two whole periods in the record; `None` for an input
/// that does not repeat (noise, a single sweep, steps). Computed for every lag at once from
/// the autocorrelation by FFT.
pub fn period(x: &[f64]) -> Option<usize> {
    let n = x.len();
    if n < 32 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let energy: f64 = centred.iter().map(|v| v * v).sum();
    if energy == 0.0 {
        return None;
    }
    let lagged = autocorrelation(&centred);
    // Σ_{k<n−P} x[k]² and Σ_{k≥P} x[k]² from running sums.
    let mut head = vec![0.0; n + 1];
    for k in 0..n {
        head[k + 1] = head[k] + centred[k] * centred[k];
    }
    let mismatch = |p: usize| {
        let r = lagged[p];
        let (early, late) = (head[n - p], head[n] - head[p]);
        (early + late - 2.0 * r) / (early + late).max(f64::MIN_POSITIVE)
    };
    // A smooth signal barely changes over a few samples: a period only counts once the signal
    // has decorrelated from itself; of the lags under the threshold after that, the best.
    let decorrelated = (1..=n / 2).find(|&p| mismatch(p) > 0.5)?;
    let first = (decorrelated..=n / 2).find(|&p| mismatch(p) < PERIOD_MISMATCH)?;
    (first..=n / 2)
        .take_while(|&p| mismatch(p) < PERIOD_MISMATCH)
        .min_by(|&a, &b| mismatch(a).total_cmp(&mismatch(b)))
}

/// Spectra averaged over whole periods of `period` samples: rectangular frames, one period
/// each, without overlap or detrending, skipping the first `skip` periods (the transient).
pub fn period_average(
    x: &[f64],
    y: &[f64],
    fs: f64,
    period: usize,
    skip: usize,
) -> Result<CrossSpectra, String> {
    let start = skip * period;
    let n = x.len().min(y.len());
    if n < start + period {
        return Err(format!(
            "{n} samples hold no whole period of {period} after skipping {skip}"
        ));
    }
    welch(
        &x[start..n],
        &y[start..n],
        fs,
        &Welch {
            window: Window::Rectangular,
            segment: period,
            overlap: 0,
            detrend: Detrend::None,
        },
    )
}

/// The bins an estimate keeps: those whose input power is at least this fraction of the
/// strongest bin's (a periodic input's unexcited lines hold only noise).
pub const EXCITED: f64 = 1e-3;

/// Spectra summed over log-spaced bands: `points` bands from `from_hz` to `to_hz`; a band
/// holding no bin is left out, a band of one bin is that bin. Only bins where `keep` is true
/// count. Each band's frequency is the mean of its bins'.
pub fn log_bands(
    s: &CrossSpectra,
    from_hz: f64,
    to_hz: f64,
    points: usize,
    keep: &[bool],
) -> CrossSpectra {
    let ratio = (to_hz / from_hz).ln();
    let band_of = |f: f64| {
        let b = ((f / from_hz).ln() / ratio * points as f64).floor();
        (b.max(0.0) as usize).min(points - 1)
    };
    let mut out = CrossSpectra {
        freq_hz: Vec::new(),
        pxx: Vec::new(),
        pyy: Vec::new(),
        pxy: Vec::new(),
        segments: s.segments,
    };
    let mut current: Option<(usize, f64, usize)> = None;
    for (k, (&f, &kept)) in s.freq_hz.iter().zip(keep).enumerate() {
        if !kept || f < from_hz || f > to_hz || f <= 0.0 {
            continue;
        }
        let band = band_of(f);
        match current {
            Some((b, ref mut sum_f, ref mut count)) if b == band => {
                *sum_f += f;
                *count += 1;
                let last = out.pxx.len() - 1;
                out.pxx[last] += s.pxx[k];
                out.pyy[last] += s.pyy[k];
                out.pxy[last] += s.pxy[k];
            }
            _ => {
                if let Some((_, sum_f, count)) = current {
                    out.freq_hz.push(sum_f / count as f64);
                }
                current = Some((band, f, 1));
                out.pxx.push(s.pxx[k]);
                out.pyy.push(s.pyy[k]);
                out.pxy.push(s.pxy[k]);
            }
        }
    }
    if let Some((_, sum_f, count)) = current {
        out.freq_hz.push(sum_f / count as f64);
    }
    out
}

/// The bins from `from_hz` to `to_hz` (above 0) where `keep` is true, each as it is.
pub fn bins(s: &CrossSpectra, from_hz: f64, to_hz: f64, keep: &[bool]) -> CrossSpectra {
    let chosen: Vec<usize> = (0..s.freq_hz.len())
        .filter(|&k| {
            keep[k] && s.freq_hz[k] > 0.0 && s.freq_hz[k] >= from_hz && s.freq_hz[k] <= to_hz
        })
        .collect();
    CrossSpectra {
        freq_hz: chosen.iter().map(|&k| s.freq_hz[k]).collect(),
        pxx: chosen.iter().map(|&k| s.pxx[k]).collect(),
        pyy: chosen.iter().map(|&k| s.pyy[k]).collect(),
        pxy: chosen.iter().map(|&k| s.pxy[k]).collect(),
        segments: s.segments,
    }
}

/// Σ_k x[k]·x[k+p] for every lag p of `x` (zero-padded, so not circular), from one FFT.
fn autocorrelation(x: &[f64]) -> Vec<f64> {
    let m = (2 * x.len()).next_power_of_two();
    let mut planner = FftPlanner::new();
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .map(|v| Complex::new(*v, 0.0))
        .chain(std::iter::repeat(Complex::new(0.0, 0.0)))
        .take(m)
        .collect();
    planner.plan_fft_forward(m).process(&mut buf);
    buf.iter_mut()
        .for_each(|z| *z = Complex::new(z.norm_sqr(), 0.0));
    planner.plan_fft_inverse(m).process(&mut buf);
    buf.iter().take(x.len()).map(|z| z.re / m as f64).collect()
}

/// The integrated autocorrelation time of `x` in samples, 1 + 2 Σ ρ_k, summed over the lags
/// while the autocorrelation stays positive (the initial positive sequence): how many samples
/// of a coloured series carry one sample's worth of information. A least-squares variance
/// from such residuals is this many times what independent residuals would give. The
/// autocorrelation comes from one FFT.
pub fn integrated_autocorrelation(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 3 {
        return 1.0;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let lagged = autocorrelation(&centred);
    let zero = lagged[0];
    if zero <= 0.0 {
        return 1.0;
    }
    let tau = 1.0
        + 2.0
            * (1..n / 2)
                .map(|k| lagged[k] / zero)
                .take_while(|rho| *rho > 0.0)
                .sum::<f64>();
    tau.max(1.0)
}

/// The factor that turns a response to the first difference (y[k+1] − y[k]) / T of an output
/// into the response to its derivative: jωT / (e^{jωT} − 1), exactly, at `freq_hz`.
pub fn difference_to_derivative(freq_hz: f64, dt: f64) -> Complex<f64> {
    let w = 2.0 * std::f64::consts::PI * freq_hz * dt;
    if w == 0.0 {
        return Complex::new(1.0, 0.0);
    }
    Complex::new(0.0, w) / (Complex::new(0.0, w).exp() - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order lag filtered noise: the estimate must find the lag's response.
    #[test]
    fn h1_of_a_known_filter_and_unit_coherence_without_noise() {
        let fs = 1000.0;
        let mut seed = 12345u64;
        let x: Vec<f64> = (0..20000)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        // y[k] = a y[k-1] + (1 - a) x[k]: H(z) = (1 - a) / (1 - a z^-1).
        let a = 0.9;
        let mut y = vec![0.0; x.len()];
        for k in 1..x.len() {
            y[k] = a * y[k - 1] + (1.0 - a) * x[k];
        }
        let s = welch(&x, &y, fs, &Welch::hann(512)).unwrap();
        let h = s.h1();
        let c = s.coherence();
        for k in [5, 50, 200] {
            let z = Complex::new(0.0, 2.0 * std::f64::consts::PI * s.freq_hz[k] / fs).exp();
            let truth = (1.0 - a) / (1.0 - a / z);
            assert!(
                (h[k] - truth).norm() / truth.norm() < 0.02,
                "bin {k}: {} vs {truth}",
                h[k]
            );
            assert!(c[k] > 0.99, "bin {k}: coherence {}", c[k]);
        }
        assert_eq!(s.segments, (20000 - 512) / 256 + 1);
    }

    #[test]
    fn finds_the_period_of_a_repeated_sweep_and_none_in_noise() {
        let p = 250;
        let sweep: Vec<f64> = (0..p).map(|k| (0.002 * (k * k) as f64).sin()).collect();
        let x: Vec<f64> = sweep.iter().cycle().take(4 * p + 17).copied().collect();
        assert_eq!(period(&x), Some(p));
        let mut seed = 7u64;
        let noise: Vec<f64> = (0..2000)
            .map(|_| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                (seed >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        assert_eq!(period(&noise), None);
    }

    #[test]
    fn log_bands_sum_the_spectra_of_their_bins() {
        let s = CrossSpectra {
            freq_hz: (0..101).map(|k| k as f64).collect(),
            pxx: vec![1.0; 101],
            pyy: vec![2.0; 101],
            pxy: vec![Complex::new(1.0, 1.0); 101],
            segments: 3,
        };
        let b = log_bands(&s, 1.0, 100.0, 10, &[true; 101]);
        assert!(b.freq_hz.windows(2).all(|w| w[1] > w[0]));
        let total: f64 = b.pxx.iter().sum();
        assert_eq!(total, 100.0);
        assert_eq!(b.h1()[3], Complex::new(1.0, 1.0));
    }

    #[test]
    fn integrated_autocorrelation_of_white_and_ar1_noise() {
        let mut seed = 3u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let white: Vec<f64> = (0..100_000).map(|_| next()).collect();
        assert!(integrated_autocorrelation(&white) < 1.1);
        // AR(1) with a = 0.9: 1 + 2 a / (1 - a) = 19.
        let mut y = 0.0;
        let ar: Vec<f64> = (0..200_000)
            .map(|_| {
                y = 0.9 * y + next();
                y
            })
            .collect();
        let tau = integrated_autocorrelation(&ar);
        assert!((tau / 19.0 - 1.0).abs() < 0.15, "{tau}");
    }

    #[test]
    fn windows_match_their_definitions() {
        let h = Window::Hann.coefficients(4);
        assert!((h[1] - 0.5).abs() < 1e-15 && h[0] == 0.0);
        let s = Window::HannSymmetric.coefficients(5);
        assert!((s[4]).abs() < 1e-15 && (s[2] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn the_difference_correction_is_one_at_low_frequency() {
        let c = difference_to_derivative(1e-6, 1e-3);
        assert!((c - Complex::new(1.0, 0.0)).norm() < 1e-6);
        // At a quarter of the sample rate: j(π/2) / (j − 1).
        let c = difference_to_derivative(250.0, 1e-3);
        let truth = Complex::new(0.0, std::f64::consts::FRAC_PI_2) / Complex::new(-1.0, 1.0);
        assert!((c - truth).norm() < 1e-12);
    }
}
