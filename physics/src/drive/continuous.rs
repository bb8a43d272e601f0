//! The drive in continuous time, for an integrator outside it (FMI Model Exchange): the state
//! derivative of the present friction mode, the switching functions (event indicators) whose
//! zero crossings are breakaway and re-stick, and the mode change an event makes. Between
//! events the drive is the linear system the exact step propagates, so an integrator that
//! locates the indicators' zero crossings meets the step's stick-slip events.
//!
//! What the step handles at its sub-steps (a quantised encoder, the backlash, the measurement
//! delay) has no continuous-time form here: [`Drive::continuous_time_support`] names it.

use super::*;
use crate::params::PlantParam;

/// Number of event indicators: while stuck, the margins to breakaway forward and backward;
/// while sliding, the rate in the sliding direction and a constant.
pub const N_EVENT_INDICATORS: usize = 2;

/// What each event indicator is, for the tables outside the physics.
pub const EVENT_INDICATORS: [(&str, &str); N_EVENT_INDICATORS] = [
    ("indicator.friction[1]", "Stick-slip event indicator 1: while stuck, the margin of the applied torque to breakaway forward; while sliding, the rate in the sliding direction plus a 1e-9 rad/s hysteresis, zero at re-stick (N.m while stuck, rad/s while sliding)"),
    ("indicator.friction[2]", "Stick-slip event indicator 2: while stuck, the margin to breakaway backward (N.m); while sliding, 1 (1)"),
];

/// Rate (rad/s) added to a sliding load's rate indicator, so that the indicator is nonzero
/// when the load has just broken away at zero rate: re-stick is located where the rate has
/// passed this far through zero, a delay of this over the deceleration (1 ns at 1 rad/s²).
pub const RESTICK_HYSTERESIS: f64 = 1e-9;

/// Number of states an external integrator integrates: all but the base rate.
pub const N_CONTINUOUS_STATES: usize = N_STATES - 1;

/// A state an external integrator integrates, named for the tables outside the physics.
pub struct ContinuousState {
    /// Structured name (`state.omega`).
    pub name: &'static str,
    /// What the state is, with its unit in words.
    pub doc: &'static str,
    /// SI unit of the state.
    pub unit: &'static str,
    /// SI unit of its time derivative.
    pub derivative_unit: &'static str,
    /// Its physical scale (in `unit`): what an integrator's absolute tolerance is relative to.
    pub nominal: f64,
}

const fn state(
    name: &'static str,
    doc: &'static str,
    unit: &'static str,
    derivative_unit: &'static str,
    nominal: f64,
) -> ContinuousState {
    ContinuousState {
        name,
        doc,
        unit,
        derivative_unit,
        nominal,
    }
}

/// The states under an external integrator, in order: the drive's, then the gyro's. The base
/// rate is no state there: it follows the base-rate input, which an integrator holds between
/// the master's settings (so the base accelerates only at those instants, see
/// [`Drive::follow_base_rate`]).
pub const CONTINUOUS_STATES: [ContinuousState; N_CONTINUOUS_STATES] = [
    state("state.current", "Winding current; follows the amplifier at once without inductance (A)", "A", "A/s", 1.0),
    state("state.omega", "Load rate relative to the base (rad/s)", "rad/s", "rad/s2", 0.1),
    state("state.theta", "Load angle relative to the base (rad)", "rad", "rad/s", 1.0),
    state("state.compliance[1]", "First state of the compliance pair filtering the motor torque, T/b0 at rest; zero when compliance is off (N.m.s2)", "N.m.s2", "N.m.s", 1e-5),
    state("state.compliance[2]", "Second state of the compliance pair, the first's rate (N.m.s)", "N.m.s", "N.m", 1e-3),
    state("state.encoder_filter.angle", "Encoder angle through the rate filter's 2nd-order low-pass (rad)", "rad", "rad/s", 1.0),
    state("state.encoder_filter.rate", "Its rate: the filtered encoder rate before the extension (rad/s)", "rad/s", "rad/s2", 0.1),
    state("state.extension.mode[1]", "First state of the extension's measurement-side mode; zero when it is off (rad.s)", "rad.s", "rad", 1e-5),
    state("state.extension.mode[2]", "Second state of the extension's mode, the first's rate (rad)", "rad", "rad/s", 1e-3),
    state("state.extension.lag", "State of the extension's first-order lag; zero when it is off (rad/s)", "rad/s", "rad/s2", 0.1),
    state("state.extension.highpass", "State of the extension's high-pass: its low-passed input; zero when it is off (rad/s)", "rad/s", "rad/s2", 0.1),
    state("state.gyro.rate", "Rate gyro's output state: the load's rate in space through its 2nd-order response (rad/s)", "rad/s", "rad/s2", 0.1),
    state("state.gyro.acceleration", "Rate gyro's second state, its output's rate (rad/s2)", "rad/s2", "rad/s3", 1.0),
];

/// The index in the full state of continuous state `k` (the base rate skipped).
const fn full_index(k: usize) -> usize {
    if k < WB {
        k
    } else {
        k + 1
    }
}

impl Drive {
    /// Continuous state `k` of [`CONTINUOUS_STATES`].
    pub fn continuous_state(&self, k: usize) -> f64 {
        self.x[full_index(k)]
    }

    /// Set continuous state `k` of [`CONTINUOUS_STATES`] (an integrator's step); the friction
    /// mode stays.
    pub fn set_continuous_state(&mut self, k: usize, value: f64) {
        self.x[full_index(k)] = value;
        self.encoder_angle = self.x[TH];
    }

    /// The time derivative of continuous state `k` with `u_cmd` (V) and `tau_ext` (N·m)
    /// applied, in the present friction mode; NaN before the drive is prepared.
    pub fn continuous_derivative(&self, k: usize, u_cmd: f64, tau_ext: f64) -> f64 {
        self.derivatives(u_cmd, tau_ext)
            .map_or(f64::NAN, |dx| dx[full_index(k)])
    }

    /// Under an external integrator: the base turns at `omega_base` (rad/s) as the master last
    /// set it, its acceleration between settings zero (the reaction −J·α_base on the relative
    /// motion is left out: couple a base whose acceleration matters through co-simulation).
    pub fn follow_base_rate(&mut self, omega_base: f64) {
        self.x[WB] = omega_base;
        self.base_accel = 0.0;
    }

    /// Whether the drive can run under an external integrator; the parameter that keeps it
    /// discrete otherwise (a quantised encoder, backlash, a measurement delay).
    pub fn continuous_time_support(&self) -> Result<(), PlantParam> {
        let p = &self.params;
        if p.encoder_counts_per_rev != 0 {
            return Err(PlantParam::EncoderCountsPerRev);
        }
        if p.extension.backlash != 0.0 {
            return Err(PlantParam::ExtensionBacklash);
        }
        if p.extension.delay != 0.0 {
            return Err(PlantParam::ExtensionDelay);
        }
        Ok(())
    }

    /// The continuous state (the vector of [`Drive::state`]).
    pub fn continuous_states(&self) -> [f64; N_STATES] {
        self.x.into()
    }

    /// Set the continuous state (an integrator's step); the friction mode stays.
    pub fn set_continuous_states(&mut self, x: &[f64; N_STATES]) {
        self.x = State::from(*x);
        self.encoder_angle = self.x[TH];
    }

    /// The held inputs and the present mode's dynamics for `u_cmd` (V) and `tau_ext` (N·m).
    fn held(&self, u_cmd: f64, tau_ext: f64) -> Result<(Inputs, &ModeDynamics), StepError> {
        let p = self.prepared.as_ref().ok_or(StepError::NotPrepared)?;
        let v = self.amplifier_output(u_cmd);
        let u = self.inputs(v, self.relative_torque(tau_ext), self.motion);
        let dynamics = match self.motion {
            Motion::Stuck => &p.stuck,
            Motion::Forward => &p.sliding,
            Motion::Reverse => &p.reverse,
        };
        Ok((u, dynamics))
    }

    /// The state's time derivative with `u_cmd` (V) and `tau_ext` (N·m) applied, in the
    /// present friction mode (the base accelerating as over the last step).
    pub fn derivatives(&self, u_cmd: f64, tau_ext: f64) -> Result<[f64; N_STATES], StepError> {
        let (u, dynamics) = self.held(u_cmd, tau_ext)?;
        Ok((dynamics.a * self.x + dynamics.b * u).into())
    }

    /// The event indicators: positive while the friction mode holds, crossing zero where it
    /// must change (stuck: the applied torque reaching the breakaway torque either way;
    /// sliding: the rate reaching zero, less [`RESTICK_HYSTERESIS`]). Constant without friction.
    pub fn event_indicators(
        &self,
        u_cmd: f64,
        tau_ext: f64,
    ) -> Result<[f64; N_EVENT_INDICATORS], StepError> {
        let (u, _) = self.held(u_cmd, tau_ext)?;
        if self.frictionless() {
            return Ok([1.0, 1.0]);
        }
        Ok(match self.motion {
            Motion::Stuck => {
                let torque = self.applied_torque(&self.x, &u);
                [
                    self.params.breakaway_toward(1.0) - torque,
                    self.params.breakaway_toward(-1.0) + torque,
                ]
            }
            sliding => [sliding.sign() * self.x[W] + RESTICK_HYSTERESIS, 1.0],
        })
    }

    /// At an event: the friction mode the state and the inputs now call for (a sliding load
    /// whose rate has come to zero sticks, or slides on the other way; a stuck load whose
    /// torque exceeds the breakaway torque slides). Returns whether the continuous state
    /// changed (a re-stick sets the rate to zero).
    pub fn update_mode(&mut self, u_cmd: f64, tau_ext: f64) -> Result<bool, StepError> {
        self.held(u_cmd, tau_ext)?;
        let before = self.x[W];
        if self.motion != Motion::Stuck && self.motion.sign() * self.x[W] <= 0.0 {
            self.x[W] = 0.0;
            self.motion = Motion::Stuck;
        }
        let v = self.amplifier_output(u_cmd);
        self.settle_mode(v, self.relative_torque(tau_ext));
        Ok(self.x[W].to_bits() != before.to_bits())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The held command of millisecond `k`: a slow sine about a small bias, which sticks
    /// and breaks away again at its reversals.
    fn command(k: usize) -> f64 {
        0.6 * (k as f64 * 2e-3).sin() + 0.05
    }

    fn prepared() -> Drive {
        let mut d = Drive::new(DriveParams::default());
        d.prepare().unwrap();
        d
    }

    /// Classical RK4 over `h` on the present mode with the command `u` held.
    fn rk4(d: &Drive, u: f64, h: f64) -> [f64; N_STATES] {
        let x0 = State::from(d.continuous_states());
        let mut probe = d.clone();
        let mut slope = |x: &State| {
            probe.set_continuous_states(&(*x).into());
            State::from(probe.derivatives(u, 0.0).unwrap())
        };
        let k1 = slope(&x0);
        let k2 = slope(&(x0 + k1 * (h / 2.0)));
        let k3 = slope(&(x0 + k2 * (h / 2.0)));
        let k4 = slope(&(x0 + k3 * h));
        (x0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)).into()
    }

    /// Integrate a millisecond with the command `u` held as an ME master would: RK4 steps of
    /// 50 µs, each event located by bisection to 1e-13 s, then the mode updated. Returns the
    /// number of events.
    fn integrate_ms(d: &mut Drive, u: f64) -> usize {
        let (mut t, mut events) = (0.0, 0);
        while t < 1e-3 - 1e-15 {
            let h = (5e-5f64).min(1e-3 - t);
            let mut trial = d.clone();
            trial.set_continuous_states(&rk4(d, u, h));
            let crossed = |s: &Drive| {
                s.event_indicators(u, 0.0)
                    .unwrap()
                    .iter()
                    .any(|z| *z <= 0.0)
            };
            if !crossed(&trial) {
                *d = trial;
                t += h;
                continue;
            }
            let (mut lo, mut hi) = (0.0, h);
            while hi - lo > 1e-13 {
                let mid = 0.5 * (lo + hi);
                let mut probe = d.clone();
                probe.set_continuous_states(&rk4(d, u, mid));
                if crossed(&probe) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            d.set_continuous_states(&rk4(d, u, hi));
            d.update_mode(u, 0.0).unwrap();
            events += 1;
            t += hi;
        }
        events
    }

    #[test]
    fn an_integrator_locating_the_indicators_meets_the_exact_steps_stick_slip() {
        let (mut exact, mut integrated) = (prepared(), prepared());
        let (mut switches_exact, mut switches_integrated, mut events) = (0, 0, 0);
        let mut stuck = (true, true);
        let mut worst: f64 = 0.0;
        for k in 0..4000 {
            let u = command(k);
            exact.step(u, 0.0, 1e-3).unwrap();
            events += integrate_ms(&mut integrated, u);
            let (a, b) = (exact.outputs(u, 0.0), integrated.outputs(u, 0.0));
            worst = worst.max((a.omega - b.omega).abs());
            switches_exact += (a.stuck != stuck.0) as usize;
            switches_integrated += (b.stuck != stuck.1) as usize;
            stuck = (a.stuck, b.stuck);
            assert_eq!(a.stuck, b.stuck, "millisecond {k}");
        }
        assert!(
            switches_exact >= 4,
            "the sine sticks and slips: {switches_exact}"
        );
        assert_eq!(switches_integrated, switches_exact);
        assert!(
            events >= switches_exact && events <= 2 * switches_exact,
            "no chattering: {events}"
        );
        // Measured: 2e-14 rad/s (RK4's error on the slow mechanical pole, the events located
        // to 1e-13 s); the step locates its own events to 1e-4 s / 2^12.
        assert!(
            worst < 1e-9,
            "rates within 1e-9 rad/s of the exact step: {worst}"
        );
    }

    #[test]
    fn the_indicators_are_nonzero_once_the_mode_is_updated() {
        let mut d = prepared();
        d.update_mode(1.0, 0.0).unwrap();
        assert_eq!(
            d.state().1,
            Motion::Forward,
            "1 V breaks the load away at rest"
        );
        let z = d.event_indicators(1.0, 0.0).unwrap();
        assert!(z.iter().all(|z| *z > 0.0), "{z:?}");
        let mut at_rest = prepared();
        assert!(!at_rest.update_mode(0.0, 0.0).unwrap());
        assert!(at_rest
            .event_indicators(0.0, 0.0)
            .unwrap()
            .iter()
            .all(|z| *z > 0.0));
    }

    #[test]
    fn what_stays_discrete_is_named() {
        let quantised = DriveParams {
            encoder_counts_per_rev: 4096,
            ..DriveParams::default()
        };
        assert_eq!(
            Drive::new(quantised).continuous_time_support(),
            Err(PlantParam::EncoderCountsPerRev)
        );
        assert_eq!(prepared().continuous_time_support(), Ok(()));
        assert_eq!(
            Drive::new(DriveParams::default()).derivatives(0.0, 0.0),
            Err(StepError::NotPrepared)
        );
    }
}
