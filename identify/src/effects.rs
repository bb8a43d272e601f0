//! The vocabulary of effects a measured response can show beyond the model, each a
//! multiplicative factor `H_e(jω)` with unit gain at DC (except `gain`, and `high_pass`, which
//! has unit gain at high frequency).

use std::f64::consts::TAU;

use nalgebra::Complex;

/// The classes of effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Anti-resonance then resonance: drive or structure compliance (two-mass drive).
    ResonancePair,
    /// A lone lightly damped mode or a 2nd-order filter.
    ComplexPole,
    /// A first-order lag (the motor's electrical pole, a filter).
    RealPole,
    /// Pure delay (sampling and computation latency).
    TimeDelay,
    /// A frequency-independent gain error.
    Gain,
    /// A real left-half-plane zero `1 + s/ωz`: a lead (a measurement-side filter, a tachometer mix).
    RealZero,
    /// A real right-half-plane zero `1 − s/ωz`: non-minimum phase (a non-collocated sensor, a
    /// sampled-data artefact).
    RhpZero,
    /// A first-order high-pass `s/(s + ωc)`: a sensor or coupling that loses the low frequencies.
    HighPass,
    /// The model's own mechanical pole moved and its gain scaled: `g (1 + s/ωm)/(1 + s/ω)`,
    /// with ωm the model's pole (a fixed third parameter): a rigid drive whose inertia, friction
    /// or motor constants differ from the model's. Searched only when the residual knows the
    /// model's pole.
    MechanicalPole,
}

/// Every kind, in the order the search tries them.
pub const KINDS: [Kind; 8] = [
    Kind::ResonancePair,
    Kind::ComplexPole,
    Kind::RealPole,
    Kind::TimeDelay,
    Kind::Gain,
    Kind::RealZero,
    Kind::RhpZero,
    Kind::HighPass,
];

impl Kind {
    /// The vocabulary name used in reports and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Kind::ResonancePair => "resonance_pair",
            Kind::ComplexPole => "complex_pole",
            Kind::RealPole => "real_pole",
            Kind::TimeDelay => "time_delay",
            Kind::Gain => "gain",
            Kind::RealZero => "real_zero",
            Kind::RhpZero => "rhp_zero",
            Kind::HighPass => "high_pass",
            Kind::MechanicalPole => "mechanical_pole",
        }
    }

    /// Names of the fitted parameters, in the order of [`Effect::params`] (a mechanical pole's
    /// params carry the model's pole after them, not fitted).
    pub fn param_names(self) -> &'static [&'static str] {
        match self {
            Kind::ResonancePair => &["zero_hz", "zero_zeta", "pole_hz", "pole_zeta"],
            Kind::ComplexPole => &["pole_hz", "pole_zeta"],
            Kind::RealPole => &["pole_hz"],
            Kind::TimeDelay => &["delay_s"],
            Kind::Gain => &["factor"],
            Kind::RealZero | Kind::RhpZero => &["zero_hz"],
            Kind::HighPass => &["corner_hz"],
            Kind::MechanicalPole => &["dc_gain_ratio", "pole_hz"],
        }
    }

    /// Number of fitted parameters.
    pub fn n_params(self) -> usize {
        self.param_names().len()
    }

    /// Whether an explanation may hold both: a drive has one rigid body (one mechanical pole,
    /// whose DC gain already is a gain), and two gains or two delays are one.
    pub fn combines_with(self, other: Kind) -> bool {
        let scales = |k: Kind| matches!(k, Kind::Gain | Kind::MechanicalPole);
        !(scales(self) && scales(other) || self == other && self == Kind::TimeDelay)
    }
}

/// One effect with its physical parameters (Hz, damping ratios, seconds, factor).
#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    /// Its class.
    pub kind: Kind,
    /// Parameters, named by [`Kind::param_names`].
    pub params: Vec<f64>,
}

impl Effect {
    /// The effect's factor at `freq_hz`.
    pub fn response(&self, freq_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, TAU * freq_hz);
        let p = &self.params;
        match self.kind {
            Kind::ResonancePair => {
                let (wz, wp) = (TAU * p[0], TAU * p[2]);
                (s * s + s * (2.0 * p[1] * wz) + wz * wz)
                    / (s * s + s * (2.0 * p[3] * wp) + wp * wp)
                    * (wp * wp / (wz * wz))
            }
            Kind::ComplexPole => {
                let wp = TAU * p[0];
                Complex::from(wp * wp) / (s * s + s * (2.0 * p[1] * wp) + wp * wp)
            }
            Kind::RealPole => Complex::from(1.0) / (s / (TAU * p[0]) + 1.0),
            Kind::TimeDelay => (-s * p[0]).exp(),
            Kind::Gain => Complex::from(p[0]),
            Kind::RealZero => s / (TAU * p[0]) + 1.0,
            Kind::RhpZero => -s / (TAU * p[0]) + 1.0,
            Kind::HighPass => s / (s + TAU * p[0]),
            Kind::MechanicalPole => (s / (TAU * p[2]) + 1.0) / (s / (TAU * p[1]) + 1.0) * p[0],
        }
    }

    /// Log-response `ln H_e` at each frequency with the phase continuous along the list.
    pub fn log_response(&self, freq_hz: &[f64], out: &mut [Complex<f64>]) {
        let mut last = 0.0;
        for (k, (&f, o)) in freq_hz.iter().zip(out.iter_mut()).enumerate() {
            let h = self.response(f);
            let mut phase = h.arg();
            if k > 0 {
                phase += TAU * ((last - phase) / TAU).round();
            }
            last = phase;
            *o = Complex::new(h.norm().ln(), phase);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_dc_gain_and_expected_shapes() {
        let pair = Effect {
            kind: Kind::ResonancePair,
            params: vec![8.0, 0.4, 60.0, 0.25],
        };
        assert!((pair.response(1e-4).norm() - 1.0).abs() < 1e-6);
        assert!((pair.response(1e4).norm() - (60.0f64 / 8.0).powi(2)).abs() < 1.0);
        let lag = Effect {
            kind: Kind::RealPole,
            params: vec![131.0],
        };
        assert!((lag.response(131.0).norm() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        let delay = Effect {
            kind: Kind::TimeDelay,
            params: vec![1e-3],
        };
        let mut log = vec![Complex::from(0.0); 3];
        delay.log_response(&[100.0, 400.0, 900.0], &mut log);
        assert!(
            (log[2].im + TAU * 900.0 * 1e-3).abs() < 1e-9,
            "phase unwrapped past -180 deg"
        );
    }
}
