//! The integrator the master gives a Model Exchange FMU: Dormand–Prince 5(4) with adaptive steps
//! (error per state scaled by `relative · |x| + absolute`, the absolute tolerance the relative
//! one times the state's nominal, as fmpy's CVode sets it) and event location by bisection on
//! the event indicators, so that a state event is found within `LOCATION` of where an indicator
//! crosses zero. Written here rather than taken from a crate: the FMI calling sequence needs
//! control of each step (stop at the first crossing, the event handled by the FMU, then a
//! restart), which the Rust ODE crates with events (differential-equations, diffsol) run
//! inside their own solve loop. Pure numerics: the FMU is behind [`System`].

/// What the integrator integrates: the derivatives and the event indicators at `(t, x)`.
pub trait System {
    /// Why an evaluation failed.
    type Error;
    /// `dx = f(t, x)`.
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;
    /// `z = g(t, x)`.
    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Self::Error>;
    /// The error when the step at `t` would have to shrink below `h`, what the time resolves
    /// (derivatives that are not finite, or a model far stiffer than an explicit method takes).
    fn step_too_small(&mut self, t: f64, h: f64) -> Self::Error;
}

/// Width (s, relative to `1 + |t|`) to which a zero crossing is located.
pub const LOCATION: f64 = 1e-12;

/// Where an integration over a span stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reached {
    /// The end of the span.
    End,
    /// An indicator crossed zero: the state is just past the crossing, at this time (s).
    Event(f64),
}

// Dormand–Prince 5(4) coefficients (Hairer, Nørsett, Wanner, Table II.5.2).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// The 5th-order weights minus the embedded 4th-order ones.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// The integrator's working memory for states of one size (allocated once, at the start).
pub struct Integrator {
    /// Relative tolerance (1).
    pub relative: f64,
    /// Absolute tolerance per state (in its unit).
    pub absolute: Vec<f64>,
    stages: [Vec<f64>; 7],
    trial: Vec<f64>,
    next: Vec<f64>,
    z_next: Vec<f64>,
    /// The step length to try next (s); 0 before the first.
    h: f64,
}

impl Integrator {
    /// An integrator of `n` states with `indicators` event indicators.
    pub fn new(n: usize, indicators: usize, relative: f64, absolute: Vec<f64>) -> Self {
        Self {
            relative,
            absolute,
            stages: std::array::from_fn(|_| vec![0.0; n]),
            trial: vec![0.0; n],
            next: vec![0.0; n],
            z_next: vec![0.0; indicators],
            h: 0.0,
        }
    }

    /// Forget the step length (after an event: the solution restarts).
    pub fn restart(&mut self) {
        self.h = 0.0;
    }

    /// One Dormand–Prince step of `h` from `(t, x)` into `self.next`; returns the error norm
    /// (at most 1 when the step keeps the tolerances).
    fn attempt<S: System>(
        &mut self,
        sys: &mut S,
        t: f64,
        x: &[f64],
        h: f64,
    ) -> Result<f64, S::Error> {
        sys.derivatives(t, x, &mut self.stages[0])?;
        for s in 1..7 {
            for (i, (trial, x)) in self.trial.iter_mut().zip(x).enumerate() {
                let sum: f64 = (0..s).map(|j| A[s][j] * self.stages[j][i]).sum();
                *trial = x + h * sum;
            }
            sys.derivatives(t + C[s] * h, &self.trial, &mut self.stages[s])?;
        }
        self.next.copy_from_slice(&self.trial);
        let mut norm: f64 = 0.0;
        for (i, (x, next)) in x.iter().zip(&self.next).enumerate() {
            let error: f64 = h * (0..7).map(|s| E[s] * self.stages[s][i]).sum::<f64>();
            let scale = self.absolute[i] + self.relative * x.abs().max(next.abs());
            let e = (error / scale).abs();
            // Unlike f64::max, a NaN (a derivative that is not finite) is kept.
            if e.is_nan() || e > norm {
                norm = e;
            }
        }
        Ok(norm)
    }

    /// Integrate `x` from `t` to `end` (s), stopping just past the first zero crossing of an
    /// indicator; `z` holds the indicators at `(t, x)` and is kept up to date. Returns the
    /// time reached and why it stopped.
    pub fn advance<S: System>(
        &mut self,
        sys: &mut S,
        mut t: f64,
        x: &mut [f64],
        z: &mut [f64],
        end: f64,
    ) -> Result<(f64, Reached), S::Error> {
        if self.h <= 0.0 {
            self.h = (end - t) * 0.1;
        }
        while end - t > LOCATION * (1.0 + t.abs()) {
            let h = self.h.min(end - t);
            let norm = self.attempt(sys, t, x, h)?;
            // A NaN norm (a failed evaluation's) is a rejected step too.
            if norm.is_nan() || norm > 1.0 {
                let shrink = if norm.is_nan() {
                    0.1
                } else {
                    0.9 * norm.powf(-0.2)
                };
                self.h = h * shrink.clamp(0.1, 0.9);
                if self.h <= f64::EPSILON * (1.0 + t.abs()) {
                    return Err(sys.step_too_small(t, self.h));
                }
                continue;
            }
            self.h = h * (0.9 * norm.max(1e-10).powf(-0.2)).clamp(0.2, 5.0);
            sys.indicators(t + h, &self.next, &mut self.z_next)?;
            if crossed(z, &self.z_next) {
                let at = self.locate(sys, t, x, z, h)?;
                x.copy_from_slice(&self.next);
                z.copy_from_slice(&self.z_next);
                return Ok((t + at, Reached::Event(t + at)));
            }
            x.copy_from_slice(&self.next);
            z.copy_from_slice(&self.z_next);
            t += h;
        }
        Ok((end, Reached::End))
    }

    /// The step length within `(0, h]` just past the first crossing from `(t, x, z)`, by
    /// bisection; leaves the state and indicators there in `self.next` and `self.z_next`.
    fn locate<S: System>(
        &mut self,
        sys: &mut S,
        t: f64,
        x: &[f64],
        z: &[f64],
        h: f64,
    ) -> Result<f64, S::Error> {
        let (mut lo, mut hi) = (0.0, h);
        let width = LOCATION * (1.0 + t.abs());
        while hi - lo > width {
            let mid = 0.5 * (lo + hi);
            self.attempt(sys, t, x, mid)?;
            sys.indicators(t + mid, &self.next, &mut self.z_next)?;
            if crossed(z, &self.z_next) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.attempt(sys, t, x, hi)?;
        sys.indicators(t + hi, &self.next, &mut self.z_next)?;
        Ok(hi)
    }
}

/// Whether an indicator changed sign from `before` to `after` (to or through zero), as fmpy
/// and the standard's examples test it.
pub fn crossed(before: &[f64], after: &[f64]) -> bool {
    before
        .iter()
        .zip(after)
        .any(|(&b, &a)| (b > 0.0 && a <= 0.0) || (b < 0.0 && a >= 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ball falling from 1 m under 9.81 m/s²: x = [height, velocity], z = height.
    struct Falling;

    impl System for Falling {
        type Error = ();
        fn derivatives(&mut self, _: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = x[1];
            dx[1] = -9.81;
            Ok(())
        }
        fn indicators(&mut self, _: f64, x: &[f64], z: &mut [f64]) -> Result<(), ()> {
            z[0] = x[0];
            Ok(())
        }
        fn step_too_small(&mut self, _: f64, _: f64) {}
    }

    /// x' = -x.
    struct Decay;

    impl System for Decay {
        type Error = ();
        fn derivatives(&mut self, _: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = -x[0];
            Ok(())
        }
        fn indicators(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> Result<(), ()> {
            Ok(())
        }
        fn step_too_small(&mut self, _: f64, _: f64) {}
    }

    /// Derivatives that are never finite.
    struct Broken;

    impl System for Broken {
        type Error = f64;
        fn derivatives(&mut self, _: f64, _: &[f64], dx: &mut [f64]) -> Result<(), f64> {
            dx[0] = f64::NAN;
            Ok(())
        }
        fn indicators(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> Result<(), f64> {
            Ok(())
        }
        fn step_too_small(&mut self, t: f64, _: f64) -> f64 {
            t
        }
    }

    #[test]
    fn derivatives_that_are_not_finite_end_in_an_error_not_a_loop() {
        let mut integrator = Integrator::new(1, 0, 1e-6, vec![1e-6]);
        let outcome = integrator.advance(&mut Broken, 0.5, &mut [1.0], &mut [], 1.0);
        assert_eq!(outcome, Err(0.5));
    }

    #[test]
    fn the_impact_is_located_where_the_height_reaches_zero() {
        let mut integrator = Integrator::new(2, 1, 1e-8, vec![1e-10; 2]);
        let (mut x, mut z) = ([1.0, 0.0], [1.0]);
        let (t, reached) = integrator
            .advance(&mut Falling, 0.0, &mut x, &mut z, 1.0)
            .unwrap();
        let exact = (2.0 / 9.81f64).sqrt();
        assert_eq!(reached, Reached::Event(t));
        assert!((t - exact).abs() < 1e-9, "{t} vs {exact}");
        assert!(
            x[0] <= 0.0 && x[0] > -1e-9,
            "just past the crossing: {}",
            x[0]
        );
    }

    #[test]
    fn a_smooth_solution_keeps_the_tolerance() {
        let mut integrator = Integrator::new(1, 0, 1e-9, vec![1e-12]);
        let mut x = [1.0];
        let (t, reached) = integrator
            .advance(&mut Decay, 0.0, &mut x, &mut [], 5.0)
            .unwrap();
        assert_eq!((t, reached), (5.0, Reached::End));
        assert!((x[0] - (-5.0f64).exp()).abs() < 1e-9, "{}", x[0]);
    }
}
