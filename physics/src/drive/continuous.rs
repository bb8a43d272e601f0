//! The drive in continuous time, for an integrator outside it (FMI Model Exchange): the state
//! derivative of the present modes, the switching functions (event indicators) whose zero
//! crossings are breakaway and re-stick, the amplifier reaching or leaving its limit and the
//! load taking up or leaving the play to the encoder, and the mode change an event makes.
//! Between events the drive is the linear system the exact step propagates, so an integrator
//! that locates the indicators' zero crossings meets the step's stick-slip events.
//!
//! The modes are relations frozen between events ([`Relations`]): the friction mode, the
//! amplifier's region (linear, or at either limit) and the play's contact (free, or pushed
//! either way). The derivatives and the indicators use the frozen ones; only an event changes
//! them, as the standard's Continuous-Time Mode asks.
//!
//! The play in continuous time: while free, the encoder shaft stays where the load left it;
//! pushed, it is half the play behind the load. The step follows the same shaft at its
//! sub-steps and holds its angle over each, so the two agree to that hold (see
//! docs/model-exchange.md for the measured bound).
//!
//! What the step handles at its sub-steps alone (a quantised encoder, the measurement delay)
//! has no continuous-time form here: [`Drive::continuous_time_support`] names it.

use super::*;
use crate::params::PlantParam;

/// Number of event indicators: two for the friction mode, two for the amplifier's region, two
/// for the play's contact.
pub const N_EVENT_INDICATORS: usize = 6;

/// What each event indicator is, for the tables outside the physics.
pub const EVENT_INDICATORS: [(&str, &str); N_EVENT_INDICATORS] = [
    ("indicator.friction[1]", "Stick-slip event indicator 1: while stuck, the margin of the applied torque to breakaway forward; while sliding, the rate in the sliding direction plus a 1e-9 rad/s hysteresis, zero at re-stick (N.m while stuck, rad/s while sliding)"),
    ("indicator.friction[2]", "Stick-slip event indicator 2: while stuck, the margin to breakaway backward (N.m); while sliding, 1 (1)"),
    ("indicator.amplifier[1]", "Amplifier event indicator 1: while linear, the margin of the demand to the upper limit; at a limit, how far the demand is past it plus a 1e-9 hysteresis, zero where it leaves (V, or A for a current amplifier)"),
    ("indicator.amplifier[2]", "Amplifier event indicator 2: while linear, the margin of the demand to the lower limit (V, or A); at a limit, 1 (1)"),
    ("indicator.play[1]", "Backlash event indicator 1: while free in the play, the margin to taking it up forward plus a 1e-9 rad hysteresis (rad); while pushing, the load's rate in the pushing direction plus 1e-9 rad/s, zero where the load turns back (rad/s); without play, 1 (1)"),
    ("indicator.play[2]", "Backlash event indicator 2: while free, the margin to taking up the play backward plus 1e-9 rad (rad); while pushing or without play, 1 (1)"),
];

/// Rate (rad/s) added to a sliding load's rate indicator, so that the indicator is nonzero
/// when the load has just broken away at zero rate: re-stick is located where the rate has
/// passed this far through zero, a delay of this over the deceleration (1 ns at 1 rad/s²).
pub const RESTICK_HYSTERESIS: f64 = 1e-9;

/// Demand (V, or A for a current amplifier) past a limit at which the amplifier leaves it,
/// so that its indicator is nonzero once an event has put it at the limit.
pub const AMPLIFIER_HYSTERESIS: f64 = 1e-9;

/// Angle (rad) past the edge of the play at which the load takes it up, so that the free
/// indicator is nonzero once the load has just left a flank: far below any encoder's count
/// and far above the rounding of an angle of many turns.
pub const PLAY_HYSTERESIS: f64 = 1e-9;

/// Where the amplifier works, a relation frozen between events under an external integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AmplifierRegion {
    /// Below its limit: its output is the demand.
    #[default]
    Linear,
    /// At its upper limit.
    High,
    /// At its lower limit.
    Low,
}

/// Where the load is in the play to the encoder, a relation frozen between events under an
/// external integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlayContact {
    /// Inside the play: the encoder shaft stays put.
    #[default]
    Free,
    /// Pushing the shaft forward, half the play ahead of it.
    Forward,
    /// Pushing the shaft backward, half the play behind it.
    Backward,
}

/// The relations an external integrator must not see switch inside its step, beside the
/// friction mode: each changes only at an event ([`Drive::update_mode`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Relations {
    /// The amplifier's region.
    pub amplifier: AmplifierRegion,
    /// The play's contact.
    pub play: PlayContact,
}

impl Relations {
    /// Code for state serialisation: the region's index times three plus the contact's.
    pub fn code(self) -> u8 {
        self.amplifier as u8 * 3 + self.play as u8
    }

    /// Inverse of [`Relations::code`].
    pub fn from_code(code: u8) -> Option<Relations> {
        let amplifier = [
            AmplifierRegion::Linear,
            AmplifierRegion::High,
            AmplifierRegion::Low,
        ];
        let play = [
            PlayContact::Free,
            PlayContact::Forward,
            PlayContact::Backward,
        ];
        Some(Relations {
            amplifier: *amplifier.get(usize::from(code / 3))?,
            play: play[usize::from(code % 3)],
        })
    }
}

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

    /// Set continuous state `k` of [`CONTINUOUS_STATES`] (an integrator's step); the modes
    /// stay.
    pub fn set_continuous_state(&mut self, k: usize, value: f64) {
        self.x[full_index(k)] = value;
    }

    /// Hand the drive to an external integrator: from now on the amplifier's region and the
    /// play's contact are frozen between events, set as the command `u_cmd` (V) and the state
    /// call for them now. The drive must not step itself afterwards.
    pub fn freeze_relations(&mut self, u_cmd: f64) {
        self.frozen = Some(self.relations_now(u_cmd));
    }

    /// The frozen relations, `None` while the drive steps itself (for saving the state).
    pub fn relations(&self) -> Option<Relations> {
        self.frozen
    }

    /// Restore what [`Drive::relations`] returned.
    pub fn set_relations(&mut self, relations: Option<Relations>) {
        self.frozen = relations;
    }

    /// The time derivative of continuous state `k` with `u_cmd` (V) and `tau_ext` (N·m)
    /// applied, in the present modes (friction, amplifier region, play contact); NaN before
    /// the drive is prepared.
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
    /// discrete otherwise (a quantised encoder, a measurement delay).
    pub fn continuous_time_support(&self) -> Result<(), PlantParam> {
        let p = &self.params;
        if p.encoder_counts_per_rev != 0 {
            return Err(PlantParam::EncoderCountsPerRev);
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

    /// Set the continuous state (an integrator's step); the modes stay.
    pub fn set_continuous_states(&mut self, x: &[f64; N_STATES]) {
        self.x = State::from(*x);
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
    /// present modes (the base accelerating as over the last step).
    pub fn derivatives(&self, u_cmd: f64, tau_ext: f64) -> Result<[f64; N_STATES], StepError> {
        let (u, dynamics) = self.held(u_cmd, tau_ext)?;
        Ok((dynamics.a * self.x + dynamics.b * u).into())
    }

    /// The event indicators ([`EVENT_INDICATORS`]): positive while the modes hold, crossing
    /// zero where one must change. Friction: stuck, the applied torque reaching the breakaway
    /// torque either way; sliding, the rate reaching zero, less [`RESTICK_HYSTERESIS`];
    /// constant without friction. The amplifier: linear, the demand reaching either limit; at
    /// a limit, the demand back inside it by [`AMPLIFIER_HYSTERESIS`]. The play: free, the load
    /// [`PLAY_HYSTERESIS`] past either flank; pushing, the load's rate turning back; constant
    /// without play.
    pub fn event_indicators(
        &self,
        u_cmd: f64,
        tau_ext: f64,
    ) -> Result<[f64; N_EVENT_INDICATORS], StepError> {
        let (u, _) = self.held(u_cmd, tau_ext)?;
        let [f1, f2] = self.friction_indicators(&u);
        let relations = self.relations_now(u_cmd);
        let [a1, a2] = self.amplifier_indicators(relations.amplifier, u_cmd);
        let [p1, p2] = self.play_indicators(relations.play);
        Ok([f1, f2, a1, a2, p1, p2])
    }

    fn friction_indicators(&self, u: &Inputs) -> [f64; 2] {
        let p = &self.params;
        if self.frictionless() {
            // Without dry friction the direction matters only to an asymmetric viscous term.
            if p.viscous_toward(1.0) == p.viscous_toward(-1.0) {
                return [1.0, 1.0];
            }
            return [self.motion.sign() * self.x[W] + RESTICK_HYSTERESIS, 1.0];
        }
        match self.motion {
            Motion::Stuck => {
                let torque = self.applied_torque(&self.x, u);
                [
                    p.breakaway_toward(1.0) - torque,
                    p.breakaway_toward(-1.0) + torque,
                ]
            }
            sliding => [sliding.sign() * self.x[W] + RESTICK_HYSTERESIS, 1.0],
        }
    }

    fn amplifier_indicators(&self, region: AmplifierRegion, u_cmd: f64) -> [f64; 2] {
        let (demand, limit) = (self.amplifier_demand(u_cmd), self.amplifier_limit());
        match region {
            AmplifierRegion::Linear => [limit - demand, limit + demand],
            AmplifierRegion::High => [demand - limit + AMPLIFIER_HYSTERESIS, 1.0],
            AmplifierRegion::Low => [-limit - demand + AMPLIFIER_HYSTERESIS, 1.0],
        }
    }

    fn play_indicators(&self, contact: PlayContact) -> [f64; 2] {
        let half = 0.5 * self.params.extension.backlash;
        if half == 0.0 {
            return [1.0, 1.0];
        }
        let ahead = self.x[TH] - self.encoder_angle;
        match contact {
            PlayContact::Free => [
                half + PLAY_HYSTERESIS - ahead,
                half + PLAY_HYSTERESIS + ahead,
            ],
            PlayContact::Forward => [self.x[W] + RESTICK_HYSTERESIS, 1.0],
            PlayContact::Backward => [-self.x[W] + RESTICK_HYSTERESIS, 1.0],
        }
    }

    /// The relations the derivatives use: the frozen ones, or those the command `u_cmd` (V)
    /// and the state call for now if the drive was not handed to an integrator.
    fn relations_now(&self, u_cmd: f64) -> Relations {
        self.frozen.unwrap_or_else(|| Relations {
            amplifier: self.region_from(AmplifierRegion::Linear, u_cmd),
            play: self.contact_from(PlayContact::Free).0,
        })
    }

    /// At an event: the modes the state and the inputs now call for. The amplifier takes the
    /// region its demand is in; a sliding load whose rate has come to zero sticks, or slides
    /// on the other way; a stuck load whose torque exceeds the breakaway torque slides; a load
    /// past a flank of the play pushes the encoder shaft, and one that turns back leaves it
    /// there. Returns whether the continuous state changed (a re-stick sets the rate to zero).
    pub fn update_mode(&mut self, u_cmd: f64, tau_ext: f64) -> Result<bool, StepError> {
        self.held(u_cmd, tau_ext)?;
        let mut relations = self.relations_now(u_cmd);
        relations.amplifier = self.region_from(relations.amplifier, u_cmd);
        self.frozen = Some(relations);
        let before = self.x[W];
        let sliding = self.motion != Motion::Stuck && !self.frictionless();
        if sliding && self.motion.sign() * self.x[W] <= 0.0 {
            self.x[W] = 0.0;
            self.motion = Motion::Stuck;
        }
        let v = self.amplifier_output(u_cmd);
        self.settle_mode(v, self.relative_torque(tau_ext));
        (relations.play, self.encoder_angle) = self.contact_from(relations.play);
        self.frozen = Some(relations);
        Ok(self.x[W].to_bits() != before.to_bits())
    }

    /// The amplifier's region for the command `u_cmd` (V), coming from `region`: a limit is
    /// reached at the limit and left [`AMPLIFIER_HYSTERESIS`] inside it.
    fn region_from(&self, region: AmplifierRegion, u_cmd: f64) -> AmplifierRegion {
        let (demand, limit) = (self.amplifier_demand(u_cmd), self.amplifier_limit());
        let stays = match region {
            AmplifierRegion::Linear => false,
            AmplifierRegion::High => demand > limit - AMPLIFIER_HYSTERESIS,
            AmplifierRegion::Low => demand < -limit + AMPLIFIER_HYSTERESIS,
        };
        if stays {
            region
        } else if demand >= limit {
            AmplifierRegion::High
        } else if demand <= -limit {
            AmplifierRegion::Low
        } else {
            AmplifierRegion::Linear
        }
    }

    /// The play's contact coming from `contact`, with the encoder shaft's angle (rad) it
    /// leaves: a pushing load that turns back leaves the shaft half the play behind where it
    /// turned; a free load [`PLAY_HYSTERESIS`] past a flank pushes.
    fn contact_from(&self, contact: PlayContact) -> (PlayContact, f64) {
        let half = 0.5 * self.params.extension.backlash;
        let mut shaft = self.encoder_angle;
        if half == 0.0 {
            return (PlayContact::Free, shaft);
        }
        let pushing = match contact {
            PlayContact::Free => 0.0,
            PlayContact::Forward => 1.0,
            PlayContact::Backward => -1.0,
        };
        if pushing != 0.0 {
            if pushing * self.x[W] + RESTICK_HYSTERESIS > 0.0 {
                return (contact, shaft);
            }
            shaft = self.x[TH] - pushing * half;
        }
        let ahead = self.x[TH] - shaft;
        let contact = if ahead >= half + PLAY_HYSTERESIS {
            PlayContact::Forward
        } else if ahead <= -half - PLAY_HYSTERESIS {
            PlayContact::Backward
        } else {
            PlayContact::Free
        };
        (contact, shaft)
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
        prepared_with(DriveParams::default())
    }

    fn prepared_with(params: DriveParams) -> Drive {
        let mut d = Drive::new(params);
        d.prepare().unwrap();
        d
    }

    /// A drive handed to an integrator at rest, after the first event (initialisation's).
    fn integrated(params: DriveParams) -> Drive {
        let mut d = prepared_with(params);
        d.freeze_relations(0.0);
        d.update_mode(0.0, 0.0).unwrap();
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

    /// Integrate a millisecond with the command `u` held as an ME master would: an input event
    /// first if the new command crossed an indicator, then RK4 steps of 50 µs, each event
    /// located by bisection to 1e-13 s, then the mode updated. Returns the number of events.
    fn integrate_ms(d: &mut Drive, u: f64) -> usize {
        let (mut t, mut events) = (0.0, 0);
        let crossed = |s: &Drive| {
            s.event_indicators(u, 0.0)
                .unwrap()
                .iter()
                .any(|z| *z <= 0.0)
        };
        if crossed(d) {
            d.update_mode(u, 0.0).unwrap();
            events += 1;
        }
        while t < 1e-3 - 1e-15 {
            let h = (5e-5f64).min(1e-3 - t);
            let mut trial = d.clone();
            trial.set_continuous_states(&rk4(d, u, h));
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
        let (mut exact, mut integrated) = (prepared(), integrated(DriveParams::default()));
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

    /// The largest differences between the exact step, taken in `per_ms` steps a millisecond,
    /// and the integrator over `ms` milliseconds of `command`: of the rate, the measured angle
    /// and the measured rate; with the number of the integrator's events and of the
    /// milliseconds at whose end the play's contact had changed. The contact is the same at
    /// every millisecond: the step's read from where its shaft is.
    fn against_the_step(
        params: DriveParams,
        command: impl Fn(usize) -> f64,
        ms: usize,
        per_ms: usize,
    ) -> ([f64; 3], usize, usize) {
        let (mut exact, mut integrated) = (prepared_with(params), integrated(params));
        let (mut worst, mut events, mut contacts) = ([0.0f64; 3], 0, 0);
        for k in 0..ms {
            let u = command(k);
            for _ in 0..per_ms {
                exact.step(u, 0.0, 1e-3 / per_ms as f64).unwrap();
            }
            let contact = integrated.relations().map(|r| r.play);
            events += integrate_ms(&mut integrated, u);
            contacts += usize::from(integrated.relations().map(|r| r.play) != contact);
            let half = 0.5 * params.extension.backlash;
            if half > 0.0 {
                let ahead = exact.outputs(u, 0.0).theta - exact.outputs(u, 0.0).theta_meas;
                let pushing = match ahead {
                    a if a >= half - 1e-12 => PlayContact::Forward,
                    a if a <= -half + 1e-12 => PlayContact::Backward,
                    _ => PlayContact::Free,
                };
                assert_eq!(
                    integrated.relations().map(|r| r.play),
                    Some(pushing),
                    "millisecond {k}"
                );
            }
            let (a, b) = (exact.outputs(u, 0.0), integrated.outputs(u, 0.0));
            assert_eq!(a.stuck, b.stuck, "millisecond {k}");
            assert_eq!(a.saturated, b.saturated, "millisecond {k}");
            let gaps = [
                a.omega - b.omega,
                a.theta_meas - b.theta_meas,
                a.omega_meas - b.omega_meas,
            ];
            for (w, g) in worst.iter_mut().zip(gaps) {
                *w = w.max(g.abs());
            }
        }
        (worst, events, contacts)
    }

    #[test]
    fn the_amplifiers_limits_are_events_at_the_commands_that_cross_them() {
        // A sine of twice the command that saturates the 28 V bus.
        let command = |k: usize| 3.0 * (k as f64 * 4e-3).sin();
        // Without dry friction, whose breakaways the step locates to 25 ns only.
        let params = DriveParams {
            static_friction: 0.0,
            coulomb_friction: 0.0,
            ..DriveParams::default()
        };
        let ([omega, ..], events, _) = against_the_step(params, command, 3000, 1);
        let crossings = (1..3000)
            .filter(|&k| (command(k).abs() >= 1.5) != (command(k - 1).abs() >= 1.5))
            .count();
        assert!(crossings >= 6, "{crossings}");
        assert_eq!(events, crossings, "each limit an event");
        // Measured 3e-14 rad/s: the frozen region is the limit the step applies.
        assert!(
            omega < 1e-9,
            "rates within 1e-9 rad/s of the exact step: {omega}"
        );
    }

    #[test]
    fn the_play_under_an_integrator_is_the_limit_of_the_steps_held_shaft() {
        let mut params = DriveParams::default();
        params.extension.backlash = 4e-3;
        let ms = 4000;
        let (coarse, events, contacts) = against_the_step(params, command, ms, 1);
        let (fine, ..) = against_the_step(params, command, ms, 100);
        // The load starts in the middle of the play, takes it up, then leaves it and takes it up
        // on the other flank at its two reversals.
        assert_eq!(contacts, 5, "the play's contact changes");
        assert!(events <= 2 * contacts, "no chattering: {events} events");
        // The step holds the shaft's angle over each 0.1 ms sub-step, the integrator follows
        // it: the measured angle agrees where both read it (measured: coarse[1]), the measured
        // rate to the hold (coarse[2]) and ten times closer with sub-steps of 10 µs.
        assert!(coarse[0] < 1e-9, "{coarse:?}");
        assert!(coarse[1] < 1e-9, "{coarse:?}");
        assert!(coarse[2] < 1e-3, "{coarse:?}");
        assert!(fine[2] < coarse[2] / 5.0, "{fine:?} against {coarse:?}");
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
