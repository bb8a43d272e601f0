//! The azimuth drive in the time domain: amplifier with bus saturation, motor winding with
//! back-EMF, optional compliance pair, stick-slip friction, load inertia, encoder rate filter.
//!
//! # Method
//! Between friction events the drive is linear with inputs held constant over a communication
//! step (the amplifier voltage, saturated once per step, the external torque, the sign of the
//! Coulomb force and the quantised encoder angle). Each sub-step of at most [`MAX_SUBSTEP`] is
//! propagated *exactly* by the matrix exponential of the augmented system `[[A, B], [0, 0]]`
//! (zero-order hold), so any stiffness (an electrical pole at 10 kHz) and any communication
//! step (1 s) stay stable and accurate. Friction mode changes are events located inside the
//! sub-step by binary search on the exact solution (a ladder of propagators over dt/2, dt/4, …):
//! the rate reaching zero while sliding, the applied torque exceeding the breakaway torque while
//! stuck. At standstill the load sticks
//! while |applied torque| ≤ breakaway torque, so there is no chatter around ω = 0.
//!
//! # A moving base
//! The drive stands on a base that may rotate about the azimuth axis (a vehicle, a mount
//! with its own compliance). The rate state ω is the load's rate relative to the base, what
//! the encoder sees and what back-EMF and friction act on; the load's rate in space is
//! ω + ω_base. The base rate is taken as the input ramped over each communication step from
//! the value set for the step before, so the base's acceleration is finite and held over a
//! step: it enters the relative motion as the torque −J·a_base, static friction can hold the
//! load on an accelerating base, and the base rate the drive uses lags the input by one
//! step. The reaction on the base (`tau_base`) is the drive's torque on the load (motor
//! through the drive, less friction) with its sign reversed, so base and load exchange
//! angular momentum and nothing else. A rate gyro on the load measures its inertial rate
//! through a second-order response. These three states (base rate, two gyro states) follow
//! the drive and never feed back into it: their propagators are built around the drive's
//! own, which stay what they were without them, so a base at rest leaves every result of the
//! drive bit for bit as it was.

mod continuous;

pub use continuous::{
    AmplifierRegion, ContinuousState, PlayContact, Relations, AMPLIFIER_HYSTERESIS,
    CONTINUOUS_STATES, EVENT_INDICATORS, N_CONTINUOUS_STATES, N_EVENT_INDICATORS, PLAY_HYSTERESIS,
    RESTICK_HYSTERESIS,
};

use nalgebra::{DMatrix, SMatrix, SVector};

use crate::delay::DelayLine;
use crate::params::{DriveParams, ParamError};

/// Number of states: the drive's, then the base rate and the rate gyro's two states.
pub const N_STATES: usize = N_DRIVE + 3;
/// Number of the drive's own states: current, rate relative to the base, angle, two compliance
/// states, two encoder-filter states, and the measurement-side extension (two mode states, one
/// lag state, one high-pass state). Nothing of the base or the gyro enters them.
const N_DRIVE: usize = 11;
/// Number of held inputs: amplifier voltage, torque on the relative motion (external torque
/// less J·a_base), Coulomb sign, quantised angle, base acceleration.
const N_INPUTS: usize = 5;
/// The drive's own inputs: all but the base acceleration, which reaches it through the torque.
const N_DRIVE_INPUTS: usize = 4;

/// Rungs of the event ladder: propagators over dt/2, dt/4, …, dt/2^LADDER, which locate a
/// friction event to dt/2^LADDER (25 ns for 0.1 ms) with one matrix-vector product per rung.
const LADDER: usize = 12;

/// Length of rung `j` of the ladder for sub-steps of `dt`.
fn ladder_length(dt: f64, j: usize) -> f64 {
    dt * 0.5f64.powi(j as i32 + 1)
}

/// Relative difference of sub-step length within which a cached propagator is reused.
const PROPAGATOR_REUSE: f64 = 1e-9;

/// Most sub-steps a communication step may have to be propagated whole (see [`WholeStep`]).
const MAX_WHOLE_SUBSTEPS: usize = 16;

/// Longest internal sub-step (s): bounds the delay in noticing a friction event or an encoder
/// count and sets the resolution of quantisation effects.
pub const MAX_SUBSTEP: f64 = 1e-4;

/// Sub-steps one call may take (1000 s of simulated time): a longer communication step is
/// refused rather than left to run for hours.
const MAX_SUBSTEPS_PER_STEP: f64 = 1e7;

/// Events located per sub-step before the solver gives up (a stick-slip limit cycle faster
/// than the sub-step would otherwise loop).
const MAX_EVENTS_PER_SUBSTEP: usize = 16;

// State indices.
const I: usize = 0;
const W: usize = 1;
const TH: usize = 2;
const Q1: usize = 3;
const Q2: usize = 4;
const Z1: usize = 5;
const Z2: usize = 6;
const EM1: usize = 7;
const EM2: usize = 8;
const EL: usize = 9;
const EH: usize = 10;
const WB: usize = 11;
const G1: usize = 12;
const G2: usize = 13;
// Input indices.
const U_V: usize = 0;
const U_TAU: usize = 1;
const U_SIGN: usize = 2;
const U_THQ: usize = 3;
const U_ACC: usize = 4;

type State = SVector<f64, N_STATES>;
type Inputs = SVector<f64, N_INPUTS>;
type StateMatrix = SMatrix<f64, N_STATES, N_STATES>;
type InputMatrix = SMatrix<f64, N_STATES, N_INPUTS>;
type Row = nalgebra::SMatrix<f64, 1, N_STATES>;
type InputRow = nalgebra::SMatrix<f64, 1, N_INPUTS>;

/// Whether the load sticks or slides, and which way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// At rest, held by static friction.
    Stuck,
    /// Sliding with ω > 0 (or just broken away forward).
    Forward,
    /// Sliding with ω < 0 (or just broken away backward).
    Reverse,
}

impl Motion {
    fn sign(self) -> f64 {
        match self {
            Motion::Stuck => 0.0,
            Motion::Forward => 1.0,
            Motion::Reverse => -1.0,
        }
    }

    /// Index of the motion's dynamics: stuck, forward, reverse (reverse is forward's unless
    /// friction is asymmetric).
    fn index(self) -> usize {
        match self {
            Motion::Stuck => 0,
            Motion::Forward => 1,
            Motion::Reverse => 2,
        }
    }

    fn toward(torque: f64) -> Motion {
        if torque >= 0.0 {
            Motion::Forward
        } else {
            Motion::Reverse
        }
    }

    /// Code for state serialisation.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Inverse of [`Motion::code`].
    pub fn from_code(code: u8) -> Option<Motion> {
        [Motion::Stuck, Motion::Forward, Motion::Reverse]
            .into_iter()
            .find(|m| *m as u8 == code)
    }
}

/// The linear dynamics of one friction mode: `x' = A x + B u`.
#[derive(Clone, Copy, Debug)]
struct ModeDynamics {
    a: StateMatrix,
    b: InputMatrix,
}

/// `zoh!(a, b, h, NS, NU)`: the zero-order-hold propagator over `h` of the first `NS` states
/// and `NU` inputs of `(a, b)`, as `(Φ, Γ)`, from the exponential of the augmented matrix
/// `[[A h, B h], [0, 0]]` (a macro: nalgebra's `exp` needs concrete sizes).
macro_rules! zoh {
    ($a:expr, $b:expr, $h:expr, $ns:expr, $nu:expr) => {{
        let mut aug = SMatrix::<f64, { $ns + $nu }, { $ns + $nu }>::zeros();
        aug.fixed_view_mut::<$ns, $ns>(0, 0)
            .copy_from(&($a.fixed_view::<$ns, $ns>(0, 0) * $h));
        aug.fixed_view_mut::<$ns, $nu>(0, $ns)
            .copy_from(&($b.fixed_view::<$ns, $nu>(0, 0) * $h));
        let e = aug.exp();
        (
            e.fixed_view::<$ns, $ns>(0, 0).into_owned(),
            e.fixed_view::<$ns, $nu>(0, $ns).into_owned(),
        )
    }};
}

impl ModeDynamics {
    /// Exact zero-order-hold propagation over `h` seconds. The drive's rows are its own
    /// system's exponential, computed alone: the states that follow it (base, gyro) change
    /// nothing of the drive, not even its rounding.
    fn propagator(&self, h: f64) -> Propagator {
        let (mut phi, mut gamma): (StateMatrix, InputMatrix) =
            zoh!(self.a, self.b, h, N_STATES, N_INPUTS);
        let (drive_phi, drive_gamma): (DriveMatrix, SMatrix<f64, N_DRIVE, N_DRIVE_INPUTS>) =
            zoh!(self.a, self.b, h, N_DRIVE, N_DRIVE_INPUTS);
        phi.fixed_view_mut::<N_DRIVE, N_STATES>(0, 0).fill(0.0);
        phi.fixed_view_mut::<N_DRIVE, N_DRIVE>(0, 0)
            .copy_from(&drive_phi);
        gamma.fixed_view_mut::<N_DRIVE, N_INPUTS>(0, 0).fill(0.0);
        gamma
            .fixed_view_mut::<N_DRIVE, N_DRIVE_INPUTS>(0, 0)
            .copy_from(&drive_gamma);
        Propagator { phi, gamma }
    }
}

/// `x(t + h) = Φ x(t) + Γ u`.
#[derive(Clone, Copy, Debug)]
struct Propagator {
    phi: StateMatrix,
    gamma: InputMatrix,
}

impl Propagator {
    fn apply(&self, x: &State, u: &Inputs) -> State {
        self.phi * x + self.gamma * u
    }
}

/// The event function of one friction mode at a sub-step end, as a row on the state and the
/// inputs at the start of the step: the applied torque (stuck) or the rate (sliding).
#[derive(Clone, Copy, Debug)]
struct EventRow {
    x: Row,
    u: InputRow,
}

impl EventRow {
    /// Whether the row weighs the drive's own states and inputs only (the base and the gyro
    /// never feed back into the drive, so their coefficients come out exactly zero).
    fn on_drive_only(&self) -> bool {
        self.x
            .columns(N_DRIVE, N_STATES - N_DRIVE)
            .iter()
            .all(|c| *c == 0.0)
            && self
                .u
                .columns(N_DRIVE_INPUTS, N_INPUTS - N_DRIVE_INPUTS)
                .iter()
                .all(|c| *c == 0.0)
    }

    /// The event function at state `x` and inputs `u`. On a row of the drive alone, the sums
    /// stop before the zero coefficients: the terms left out are zeros, which change a sum at
    /// most by the sign of a zero, and no event test tells +0 from -0.
    fn value(&self, x: &State, u: &Inputs, drive_only: bool) -> f64 {
        if drive_only {
            (self.x.fixed_columns::<N_DRIVE>(0) * x.fixed_rows::<N_DRIVE>(0))[0]
                + (self.u.fixed_columns::<N_DRIVE_INPUTS>(0) * u.fixed_rows::<N_DRIVE_INPUTS>(0))[0]
        } else {
            (self.x * x)[0] + (self.u * u)[0]
        }
    }
}

/// A communication step of `substeps` equal sub-steps propagated in one product, for a friction
/// mode: when nothing in the drive needs the sub-steps themselves (an ideal encoder, no backlash,
/// no measurement delay) and the event function stays on its side at every sub-step end, the
/// sub-steps compose exactly into one propagator. The event rows give the same sub-step-end
/// checks the sub-step loop makes, so the result is that loop's to rounding.
#[derive(Clone, Copy, Debug)]
struct WholeMode {
    step: Propagator,
    events: [EventRow; MAX_WHOLE_SUBSTEPS],
    /// Whether every event row is on the drive alone ([`EventRow::on_drive_only`]).
    drive_only: bool,
}

/// [`WholeMode`] for each motion (stuck, forward, reverse), for steps of `substeps` sub-steps.
#[derive(Clone, Copy, Debug)]
struct WholeStep {
    substeps: usize,
    modes: [WholeMode; 3],
}

/// Matrices that depend only on the parameters, built once at [`Drive::prepare`].
#[derive(Clone, Copy, Debug)]
struct Prepared {
    /// Sliding forward, and in reverse (the same unless friction is asymmetric).
    sliding: ModeDynamics,
    reverse: ModeDynamics,
    stuck: ModeDynamics,
    /// Torque applied to the load before friction, as `row · x + row_u · u`.
    applied_x: Row,
    applied_u: InputRow,
    /// The undelayed measured rate as rows on the state and the inputs.
    measured_row: Row,
    measured_input: InputRow,
    /// Sub-step length the cached propagators are for (s); 0 before the first step.
    cached_h: f64,
    sliding_step: Propagator,
    reverse_step: Propagator,
    stuck_step: Propagator,
    /// The whole-step propagation for the cached sub-step, if a step of that many sub-steps
    /// was asked for.
    whole: Option<WholeStep>,
}

/// Signals the drive reports at a communication point (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveOutputs {
    /// Load angle (rad).
    pub theta: f64,
    /// The encoder's angle reading (rad): the load angle after the `extension.backlash` play
    /// and the quantisation to counts (not delayed: `extension.delay` is the rate path's).
    pub theta_meas: f64,
    /// True load rate (rad/s).
    pub omega: f64,
    /// Encoder rate after differentiation and the low-pass (rad/s).
    pub omega_meas: f64,
    /// Load angular acceleration (rad/s²).
    pub alpha: f64,
    /// Winding current (A).
    pub current: f64,
    /// Voltage across the winding after bus saturation (V).
    pub v_motor: f64,
    /// Whether the amplifier is at its bus-voltage limit.
    pub saturated: bool,
    /// Motor shaft torque Kt·i (N·m).
    pub motor_torque: f64,
    /// Friction torque opposing the load (N·m); while stuck, the torque that holds it.
    pub friction_torque: f64,
    /// Whether the load is stuck.
    pub stuck: bool,
    /// The load's rate in space: its rate relative to the base plus the base's (rad/s).
    pub omega_inertial: f64,
    /// The rate gyro's reading of the load's inertial rate (rad/s).
    pub omega_gyro: f64,
    /// Reaction torque of the drive on the base: the motor's torque through the drive and the
    /// friction, as the base feels them (N·m).
    pub tau_base: f64,
}

/// The drive: parameters, state and the solver's prepared matrices.
#[derive(Clone, Debug)]
pub struct Drive {
    params: DriveParams,
    x: State,
    motion: Motion,
    prepared: Option<Prepared>,
    /// Time simulated since the start (s), for the measurement delay.
    elapsed: f64,
    /// Past measured rates, for `extension.delay`.
    delay: DelayLine,
    /// Angle of the encoder shaft (rad): the load angle, or behind it by up to half the
    /// `extension.backlash` play.
    encoder_angle: f64,
    /// Propagators over fractions of the sub-step, for locating friction events.
    ladder: Box<Ladder>,
    /// The base's angular acceleration over the last step (rad/s²): the base-rate input's
    /// change over the step's length.
    base_accel: f64,
    /// Under an external integrator, the amplifier's region and the play's contact as the
    /// last event set them ([`Drive::freeze_relations`]); `None` while the drive steps itself
    /// and evaluates them from its inputs and state at once.
    frozen: Option<Relations>,
}

/// Propagators over dt/2, dt/4, … for each motion (stuck, forward, reverse), for sub-steps of
/// `h`.
#[derive(Clone, Debug)]
struct Ladder {
    /// The sub-step they are for (s); 0 before the first event.
    h: f64,
    steps: [[Propagator; LADDER]; 3],
}

impl Default for Drive {
    fn default() -> Self {
        Self::new(DriveParams::default())
    }
}

impl Drive {
    /// A drive at rest with the given parameters (checked by [`Drive::prepare`]).
    pub fn new(params: DriveParams) -> Self {
        Self {
            params,
            x: State::zeros(),
            motion: Motion::Stuck,
            prepared: None,
            elapsed: 0.0,
            delay: DelayLine::default(),
            encoder_angle: 0.0,
            base_accel: 0.0,
            frozen: None,
            ladder: Box::new(Ladder {
                h: 0.0,
                steps: [[Propagator {
                    phi: StateMatrix::identity(),
                    gamma: InputMatrix::zeros(),
                }; LADDER]; 3],
            }),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &DriveParams {
        &self.params
    }

    /// Change parameters; the drive must be prepared again before stepping.
    pub fn params_mut(&mut self) -> &mut DriveParams {
        self.prepared = None;
        &mut self.params
    }

    /// The state vector (current, relative rate, angle, compliance, encoder filter, extension,
    /// base rate, gyro), the friction mode and the base acceleration of the last step (rad/s²).
    pub fn state(&self) -> ([f64; N_STATES], Motion, f64) {
        (self.x.into(), self.motion, self.base_accel)
    }

    /// Restore a state written by [`Drive::state`].
    pub fn set_state(&mut self, x: [f64; N_STATES], motion: Motion, base_accel: f64) {
        self.x = State::from(x);
        self.motion = motion;
        self.base_accel = base_accel;
        self.encoder_angle = self.x[TH];
    }

    /// Start the drive as `init.theta` and `init.omega` say: the load at that angle (rad) and
    /// rate (rad/s), sliding in the rate's direction, with the measurement chain (encoder
    /// filter, extension filters, gyro) settled on that steady motion; the winding current,
    /// the compliance pair and the measurement delay start at rest. The initial condition of
    /// one segment of a measured record, for a fit whose replays start again from the
    /// measured motion (multiple shooting). Both 0 (the default) is the drive at rest.
    pub fn start_moving(&mut self) {
        let (theta, omega) = (self.params.init_theta, self.params.init_omega);
        let mut x = State::zeros();
        x[TH] = theta;
        x[W] = omega;
        let wc = std::f64::consts::TAU * self.params.encoder_filter_freq;
        // On a ramp the 2nd-order filter's angle lags by 2ζω/ωc and its rate is the ramp's.
        x[Z1] = theta - 2.0 * self.params.encoder_filter_damping * omega / wc;
        x[Z2] = omega;
        let (sliding, ..) = build_dynamics(&self.params);
        let followers: Vec<usize> = [EM1, EM2, EL, EH, G1, G2]
            .into_iter()
            .filter(|&r| sliding.a.row(r).iter().any(|v| *v != 0.0))
            .collect();
        let m = followers.len();
        let a = DMatrix::from_fn(m, m, |i, j| sliding.a[(followers[i], followers[j])]);
        let drive = DMatrix::from_fn(m, 1, |i, _| -(sliding.a.row(followers[i]) * x)[0]);
        if let Some(settled) = a.lu().solve(&drive) {
            for (i, &r) in followers.iter().enumerate() {
                x[r] = settled[i];
            }
        }
        self.x = x;
        self.motion = match omega {
            w if w > 0.0 => Motion::Forward,
            w if w < 0.0 => Motion::Reverse,
            _ => Motion::Stuck,
        };
        self.encoder_angle = theta;
        self.base_accel = 0.0;
    }

    /// Put the drive on a base turning steadily at `omega_base` (rad/s), the load turning with
    /// it at its present relative rate and the gyro settled: the initial condition of a run on
    /// a moving base.
    pub fn set_base_rate(&mut self, omega_base: f64) {
        self.x[WB] = omega_base;
        self.x[G1] = self.x[W] + omega_base;
        self.x[G2] = 0.0;
        self.base_accel = 0.0;
    }

    /// What the measurement remembers beyond the state vector, for saving the state: the time
    /// simulated, the encoder shaft angle (rad) and the history of the measurement delay.
    pub fn measurement_memory(&self) -> (f64, f64, Vec<(f64, f64)>) {
        (
            self.elapsed,
            self.encoder_angle,
            self.delay.samples().collect(),
        )
    }

    /// Restore what [`Drive::measurement_memory`] returned (after [`Drive::set_state`]).
    pub fn set_measurement_memory(
        &mut self,
        elapsed: f64,
        encoder_angle: f64,
        samples: &[(f64, f64)],
    ) {
        self.elapsed = elapsed;
        self.encoder_angle = encoder_angle;
        self.delay.set_samples(samples.iter().copied());
    }

    /// Validate the parameters and build the solver's matrices.
    pub fn prepare(&mut self) -> Result<(), ParamError> {
        self.params.validate()?;
        let (sliding, stuck, applied_x, applied_u) = build_dynamics(&self.params);
        let reverse = reverse_dynamics(&self.params, &sliding);
        let (measured_row, measured_input) = measured_rows(&self.params, &sliding);
        let unset = Propagator {
            phi: StateMatrix::identity(),
            gamma: InputMatrix::zeros(),
        };
        self.prepared = Some(Prepared {
            sliding,
            reverse,
            stuck,
            applied_x,
            applied_u,
            cached_h: 0.0,
            sliding_step: unset,
            reverse_step: unset,
            stuck_step: unset,
            whole: None,
            measured_row,
            measured_input,
        });
        self.delay = DelayLine::new(self.params.extension.delay, MAX_SUBSTEP / 2.0);
        self.ladder.h = 0.0;
        self.encoder_angle = self.x[TH];
        Ok(())
    }

    /// The amplifier's output for the command `u_cmd` (V): the winding voltage after the
    /// current-loop bias and bus saturation (V), or for a current amplifier the winding current
    /// after its bias and limit (A).
    ///
    /// Under an external integrator, the region the last event froze instead of the limit
    /// itself.
    pub fn amplifier_output(&self, u_cmd: f64) -> f64 {
        let (demand, limit) = (self.amplifier_demand(u_cmd), self.amplifier_limit());
        match self.frozen.map(|r| r.amplifier) {
            None => demand.clamp(-limit, limit),
            Some(AmplifierRegion::Linear) => demand,
            Some(AmplifierRegion::High) => limit,
            Some(AmplifierRegion::Low) => -limit,
        }
    }

    /// What the command asks of the amplifier before its limit: the winding voltage (V) or,
    /// for a current amplifier, the winding current (A), the current-loop bias included.
    fn amplifier_demand(&self, u_cmd: f64) -> f64 {
        let p = &self.params;
        if p.current_amplifier() {
            p.amp_gain * u_cmd + p.current_bias
        } else {
            p.amp_gain * u_cmd + p.resistance * p.current_bias
        }
    }

    /// The limit of the amplifier's output: the bus voltage (V) or the current limit (A).
    fn amplifier_limit(&self) -> f64 {
        let p = &self.params;
        if p.current_amplifier() {
            p.current_limit
        } else {
            p.bus_voltage
        }
    }

    /// Where the encoder shaft is once the load is at the current angle: it follows the load
    /// only when the load pushes it across the play.
    fn followed_encoder_angle(&self) -> f64 {
        let half = 0.5 * self.params.extension.backlash;
        self.encoder_angle
            .clamp(self.x[TH] - half, self.x[TH] + half)
    }

    /// The encoder shaft's angle (rad). While the drive steps itself, where the load has pushed
    /// it across the play; under an external integrator, where the frozen contact puts it: held
    /// while free, half the play behind the load while pushed.
    fn shaft_angle(&self) -> f64 {
        let half = 0.5 * self.params.extension.backlash;
        match self.frozen.map(|r| r.play) {
            None => self.followed_encoder_angle(),
            Some(PlayContact::Free) if half > 0.0 => self.encoder_angle,
            Some(PlayContact::Free) => self.x[TH],
            Some(PlayContact::Forward) => self.x[TH] - half,
            Some(PlayContact::Backward) => self.x[TH] + half,
        }
    }

    /// The encoder's reading (rad): the shaft angle after the play, quantised to counts.
    fn quantised_angle(&self) -> f64 {
        let angle = self.shaft_angle();
        let counts = self.params.encoder_counts_per_rev;
        if counts == 0 {
            return angle;
        }
        let quantum = std::f64::consts::TAU / counts as f64;
        (angle / quantum).floor() * quantum
    }

    /// The held inputs for a torque `tau` on the relative motion (N·m) in `motion`.
    fn inputs(&self, v: f64, tau: f64, motion: Motion) -> Inputs {
        Inputs::from([
            v,
            tau,
            motion.sign(),
            self.quantised_angle(),
            self.base_accel,
        ])
    }

    /// The torque on the relative motion (N·m): the external torque less the load's inertia
    /// times the base acceleration of the step.
    fn relative_torque(&self, tau_ext: f64) -> f64 {
        tau_ext - self.params.inertia * self.base_accel
    }

    /// Advance by `h` seconds with `u_cmd` (V) and `tau_ext` (N·m) held, the base keeping its
    /// rate. Allocation-free.
    pub fn step(&mut self, u_cmd: f64, tau_ext: f64, h: f64) -> Result<(), StepError> {
        self.step_on_base(u_cmd, tau_ext, self.x[WB], h)
    }

    /// Advance by `h` seconds with `u_cmd` (V) and `tau_ext` (N·m) held while the base's rate
    /// goes to `omega_base` (rad/s) at a constant acceleration. Allocation-free.
    pub fn step_on_base(
        &mut self,
        u_cmd: f64,
        tau_ext: f64,
        omega_base: f64,
        h: f64,
    ) -> Result<(), StepError> {
        self.check_step(u_cmd, tau_ext, omega_base, h)?;
        self.base_accel = (omega_base - self.x[WB]) / h;
        let tau = self.relative_torque(tau_ext);
        self.advance(u_cmd, tau, h, false)?;
        // The ramp ends on the input exactly, not on its propagated rounding.
        self.x[WB] = omega_base;
        Ok(())
    }

    /// [`Drive::step_on_base`], but stopping right after the first stick or slip that falls
    /// inside the step (not at its start: that one the inputs set), with the load's new friction
    /// mode in force: what a co-simulation step that returns early at its events does. Returns
    /// the time advanced (s), `h` when no switch fell inside; the base's rate is then where its
    /// ramp to `omega_base` has brought it. Allocation-free.
    pub fn step_on_base_to_switch(
        &mut self,
        u_cmd: f64,
        tau_ext: f64,
        omega_base: f64,
        h: f64,
    ) -> Result<f64, StepError> {
        self.check_step(u_cmd, tau_ext, omega_base, h)?;
        self.base_accel = (omega_base - self.x[WB]) / h;
        let tau = self.relative_torque(tau_ext);
        let reached = self.advance(u_cmd, tau, h, true)?;
        if reached == h {
            self.x[WB] = omega_base;
        }
        Ok(reached)
    }

    /// Why a step of `h` seconds with these inputs cannot be taken, if it cannot.
    fn check_step(
        &self,
        u_cmd: f64,
        tau_ext: f64,
        omega_base: f64,
        h: f64,
    ) -> Result<(), StepError> {
        if self.prepared.is_none() {
            return Err(StepError::NotPrepared);
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::BadStep(h));
        }
        if !(u_cmd.is_finite() && tau_ext.is_finite() && omega_base.is_finite()) {
            return Err(StepError::BadInput);
        }
        Ok(())
    }

    /// [`Drive::step_on_base`] once the base acceleration is set: `tau` on the relative motion;
    /// with `stop_at_switch`, only up to the first stick or slip inside the step. Returns the
    /// time advanced (s).
    fn advance(
        &mut self,
        u_cmd: f64,
        tau_ext: f64,
        h: f64,
        stop_at_switch: bool,
    ) -> Result<f64, StepError> {
        // A step of 1 ms give or take a rounding is ten sub-steps, not eleven: the cached
        // propagators then serve every such step.
        let substeps = (h / MAX_SUBSTEP * (1.0 - 1e-9)).ceil().max(1.0);
        if substeps > MAX_SUBSTEPS_PER_STEP {
            return Err(StepError::TooLong(h));
        }
        let dt = h / substeps;
        self.cache_propagators(dt, substeps as usize);
        let v = self.amplifier_output(u_cmd);
        if self.whole_step(v, tau_ext, substeps as usize, dt) {
            return self.finite().map(|_| h);
        }
        for k in 0..substeps as u64 {
            self.encoder_angle = self.followed_encoder_angle();
            let switched = self.substep(v, tau_ext, dt, stop_at_switch);
            self.elapsed += switched.unwrap_or(dt);
            if self.delay.delay() > 0.0 {
                let p = self.prepared.as_ref().expect("checked by step");
                let u = self.inputs(v, tau_ext, self.motion);
                let measured = (p.measured_row * self.x)[0] + (p.measured_input * u)[0];
                self.delay.record(self.elapsed, measured);
            }
            if let Some(part) = switched {
                self.settle_mode(v, tau_ext);
                return self.finite().map(|_| k as f64 * dt + part);
            }
        }
        self.finite().map(|_| h)
    }

    fn finite(&self) -> Result<(), StepError> {
        if self.x.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(StepError::Diverged)
        }
    }

    fn cache_propagators(&mut self, dt: f64, substeps: usize) {
        let p = self.prepared.as_mut().expect("checked by step");
        // Record times carry rounding (0.004 vs 0.0040000000000001): a propagator within a part
        // in 1e9 of the step is reused, so the time simulated is off by at most that fraction.
        if (p.cached_h - dt).abs() > PROPAGATOR_REUSE * dt {
            p.sliding_step = p.sliding.propagator(dt);
            p.reverse_step = if self.params.friction_asymmetric {
                p.reverse.propagator(dt)
            } else {
                p.sliding_step
            };
            p.stuck_step = p.stuck.propagator(dt);
            p.cached_h = dt;
            p.whole = None;
        }
        if substeps <= MAX_WHOLE_SUBSTEPS && p.whole.as_ref().is_none_or(|w| w.substeps != substeps)
        {
            let rate = |x: &StateMatrix, u: &InputMatrix| EventRow {
                x: x.row(W).into_owned(),
                u: u.row(W).into_owned(),
            };
            let forward = whole_mode(&p.sliding_step, substeps, rate);
            p.whole = Some(WholeStep {
                substeps,
                modes: [
                    whole_mode(&p.stuck_step, substeps, |x, u| EventRow {
                        x: p.applied_x * x,
                        u: p.applied_x * u + p.applied_u,
                    }),
                    forward,
                    if self.params.friction_asymmetric {
                        whole_mode(&p.reverse_step, substeps, rate)
                    } else {
                        forward
                    },
                ],
            });
        }
    }

    /// Whether the sub-steps matter in themselves: a quantised encoder samples the angle, the
    /// backlash is followed and the delay line records at every sub-step.
    fn needs_substeps(&self) -> bool {
        let p = &self.params;
        p.encoder_counts_per_rev != 0 || p.extension.backlash != 0.0 || p.extension.delay != 0.0
    }

    /// Propagate a step of `substeps` sub-steps of `dt` in one product when the sub-steps do not
    /// matter and no friction event falls at a sub-step end ([`WholeStep`]); `false` (nothing
    /// changed but the mode a breakaway sets) when the sub-step loop must run instead.
    fn whole_step(&mut self, v: f64, tau_ext: f64, substeps: usize, dt: f64) -> bool {
        let cached = self
            .prepared
            .as_ref()
            .is_some_and(|p| p.whole.as_ref().is_some_and(|w| w.substeps == substeps));
        if self.needs_substeps() || !cached {
            return false;
        }
        self.settle_mode(v, tau_ext);
        let motion = self.motion;
        let u = self.inputs(v, tau_ext, motion);
        let whole = self.prepared.as_ref().and_then(|p| p.whole.as_ref());
        let mode = &whole.expect("checked above").modes[motion.index()];
        if !self.frictionless() {
            let (forward, backward) = (
                self.params.breakaway_toward(1.0),
                self.params.breakaway_toward(-1.0),
            );
            for row in &mode.events[..substeps] {
                let e = row.value(&self.x, &u, mode.drive_only);
                let event = match motion {
                    Motion::Stuck => e >= forward || -e >= backward,
                    sliding => -sliding.sign() * e >= 0.0,
                };
                if event {
                    return false;
                }
            }
        }
        let next = mode.step.apply(&self.x, &u);
        self.x = next;
        if motion == Motion::Stuck {
            self.x[W] = 0.0;
        }
        for _ in 0..substeps {
            self.elapsed += dt;
        }
        self.encoder_angle = self.x[TH];
        true
    }

    fn frictionless(&self) -> bool {
        let p = &self.params;
        p.static_friction == 0.0 && p.coulomb_toward(1.0) == 0.0 && p.coulomb_toward(-1.0) == 0.0
    }

    fn applied_torque(&self, x: &State, u: &Inputs) -> f64 {
        let p = self.prepared.as_ref().expect("prepared");
        (p.applied_x * x + p.applied_u * u)[0]
    }

    /// Leave standstill if the applied torque exceeds the breakaway torque; stick if sliding
    /// has just brought the rate to exactly zero and the torque cannot move the load.
    fn settle_mode(&mut self, v: f64, tau_ext: f64) {
        if self.frictionless() {
            self.motion = Motion::toward(self.x[W]);
            return;
        }
        let at_rest = self.motion == Motion::Stuck || self.x[W] == 0.0;
        if !at_rest {
            return;
        }
        let u = self.inputs(v, tau_ext, Motion::Stuck);
        let torque = self.applied_torque(&self.x, &u);
        self.motion = if torque.abs() > self.params.breakaway_toward(torque) {
            Motion::toward(torque)
        } else {
            self.x[W] = 0.0;
            Motion::Stuck
        };
    }

    /// Event function: positive once the mode must change.
    fn event_value(&self, motion: Motion, x: &State, u: &Inputs, torque_sign: f64) -> f64 {
        match motion {
            Motion::Stuck => {
                torque_sign * self.applied_torque(x, u) - self.params.breakaway_toward(torque_sign)
            }
            sliding => -sliding.sign() * x[W],
        }
    }

    /// One sub-step of `dt`, its friction events located inside it; with `stop_at_switch`, only
    /// up to the first one after its start, and then the time into the sub-step it fell at.
    fn substep(&mut self, v: f64, tau_ext: f64, dt: f64, stop_at_switch: bool) -> Option<f64> {
        let mut remaining = dt;
        for _ in 0..MAX_EVENTS_PER_SUBSTEP {
            self.settle_mode(v, tau_ext);
            let motion = self.motion;
            let u = self.inputs(v, tau_ext, motion);
            let p = self.prepared.as_ref().expect("prepared");
            let end = if remaining == dt {
                let step = match motion {
                    Motion::Stuck => &p.stuck_step,
                    Motion::Forward => &p.sliding_step,
                    Motion::Reverse => &p.reverse_step,
                };
                step.apply(&self.x, &u)
            } else {
                self.propagate_part(motion, &u, dt, remaining)
            };
            if self.frictionless() {
                self.x = end;
                return None;
            }
            let torque_sign = self.applied_torque(&end, &u).signum();
            if self.event_value(motion, &end, &u, torque_sign) <= 0.0 {
                self.x = end;
                return None;
            }
            let (t_event, x_event) = self.locate(motion, &u, torque_sign, dt, remaining, &end);
            self.x = x_event;
            if motion == Motion::Stuck {
                self.motion = Motion::toward(torque_sign);
            } else {
                self.x[W] = 0.0;
            }
            remaining -= t_event;
            if stop_at_switch && remaining < dt {
                return Some(dt - remaining);
            }
            if remaining <= dt * 1e-12 {
                return None;
            }
        }
        None
    }

    /// Build the event ladder for sub-steps of `dt`, unless it is already built for them.
    fn ensure_ladder(&mut self, dt: f64) {
        let p = self.prepared.as_ref().expect("prepared");
        let l = &mut self.ladder;
        if (l.h - dt).abs() > PROPAGATOR_REUSE * dt {
            for (mode, dynamics) in [&p.stuck, &p.sliding].into_iter().enumerate() {
                for (j, step) in l.steps[mode].iter_mut().enumerate() {
                    *step = dynamics.propagator(ladder_length(dt, j));
                }
            }
            l.steps[2] = if self.params.friction_asymmetric {
                std::array::from_fn(|j| p.reverse.propagator(ladder_length(dt, j)))
            } else {
                l.steps[1]
            };
            l.h = dt;
        }
    }

    /// The ladder of `motion`'s dynamics (after [`Drive::ensure_ladder`]).
    fn ladder(&self, motion: Motion) -> &[Propagator; LADDER] {
        &self.ladder.steps[motion.index()]
    }

    /// The state `h` (< `dt`) seconds on in `motion`'s dynamics: the ladder's steps for the
    /// binary digits of `h / dt`, then exactly what is left below the last rung.
    fn propagate_part(&mut self, motion: Motion, u: &Inputs, dt: f64, h: f64) -> State {
        self.ensure_ladder(dt);
        let mut x = self.x;
        let mut left = h;
        for (j, step) in self.ladder(motion).iter().enumerate() {
            let length = ladder_length(dt, j);
            if length <= left {
                x = step.apply(&x, u);
                left -= length;
            }
        }
        if left > 1e-12 * dt {
            let p = self.prepared.as_ref().expect("prepared");
            let dynamics = match motion {
                Motion::Stuck => &p.stuck,
                Motion::Forward => &p.sliding,
                Motion::Reverse => &p.reverse,
            };
            x = dynamics.propagator(left).apply(&x, u);
        }
        x
    }

    /// Time in `(0, h]` at which the event function first turns positive, and the state then:
    /// binary search on the exact solution, one ladder rung per digit (one matrix-vector
    /// product each), to `dt / 2^LADDER`; `end` is the state at `h`, where it is positive.
    fn locate(
        &mut self,
        motion: Motion,
        u: &Inputs,
        torque_sign: f64,
        dt: f64,
        h: f64,
        end: &State,
    ) -> (f64, State) {
        if self.event_value(motion, &self.x, u, torque_sign) > 0.0 {
            return (0.0, self.x);
        }
        self.ensure_ladder(dt);
        let ladder = self.ladder(motion);
        let (mut lo, mut x_lo) = (0.0, self.x);
        for (j, step) in ladder.iter().enumerate() {
            let length = ladder_length(dt, j);
            if lo + length > h {
                continue;
            }
            let x = step.apply(&x_lo, u);
            if self.event_value(motion, &x, u, torque_sign) <= 0.0 {
                lo += length;
                x_lo = x;
            }
        }
        let last = ladder_length(dt, LADDER - 1);
        if lo + last <= h {
            (lo + last, ladder[LADDER - 1].apply(&x_lo, u))
        } else {
            (h, *end)
        }
    }

    /// The drive's signals for the inputs now applied.
    pub fn outputs(&self, u_cmd: f64, tau_ext: f64) -> DriveOutputs {
        let p = &self.params;
        let v = self.amplifier_output(u_cmd);
        let tau = self.relative_torque(tau_ext);
        let x = &self.x;
        let current = if p.current_amplifier() {
            v
        } else if p.winding_state() {
            x[I]
        } else {
            (v - p.kb * p.drive_ratio * x[W]) / p.resistance
        };
        // A current amplifier drives the winding with what its current and the back-EMF ask.
        let v_motor = if p.current_amplifier() {
            p.resistance * current + p.kb * p.drive_ratio * x[W]
        } else {
            v
        };
        // The prepared rows, or the same rows built from the parameters before preparation.
        let u = self.inputs(v, tau, self.motion);
        let (applied, measured) = match &self.prepared {
            Some(pr) => (
                (pr.applied_x * x)[0] + (pr.applied_u * held_torque(v, tau))[0],
                (pr.measured_row * x)[0] + (pr.measured_input * u)[0],
            ),
            None => {
                let (row, input) = measured_rate_rows(p);
                (
                    applied_torque_of(p, x, v, tau),
                    (row * x)[0] + (input * u)[0],
                )
            }
        };
        let stuck = self.motion == Motion::Stuck && !self.frictionless();
        let sign = self.motion.sign();
        let friction = if stuck {
            applied.clamp(-p.breakaway_toward(-1.0), p.breakaway_toward(1.0))
        } else {
            sign * p.coulomb_toward(sign) + p.viscous_toward(sign) * x[W]
        };
        let alpha = if stuck && applied.abs() <= p.breakaway_toward(applied) {
            0.0
        } else {
            (applied - friction) / p.inertia
        };
        DriveOutputs {
            theta: x[TH],
            theta_meas: self.quantised_angle(),
            omega: x[W],
            omega_meas: self.delay.value(self.elapsed, measured),
            alpha,
            current,
            v_motor,
            saturated: v.abs() >= self.amplifier_limit(),
            motor_torque: p.kt * current,
            friction_torque: friction,
            stuck,
            omega_inertial: x[W] + x[WB],
            omega_gyro: x[G1],
            tau_base: -(applied - tau - friction),
        }
    }
}

/// The inputs that carry torque: the winding voltage `v` (V) and the torque `tau` on the
/// relative motion (N·m).
fn held_torque(v: f64, tau: f64) -> Inputs {
    Inputs::from([v, tau, 0.0, 0.0, 0.0])
}

/// The whole-step propagation of `substeps` applications of `sub`, with the event function
/// `event(Φ_j, Γ_j)` of the state after each sub-step j (x_j = Φ_j x + Γ_j u).
fn whole_mode(
    sub: &Propagator,
    substeps: usize,
    event: impl Fn(&StateMatrix, &InputMatrix) -> EventRow,
) -> WholeMode {
    let mut acc = Propagator {
        phi: StateMatrix::identity(),
        gamma: InputMatrix::zeros(),
    };
    let mut events = [EventRow {
        x: Row::zeros(),
        u: InputRow::zeros(),
    }; MAX_WHOLE_SUBSTEPS];
    for row in events.iter_mut().take(substeps) {
        acc = Propagator {
            phi: sub.phi * acc.phi,
            gamma: sub.phi * acc.gamma + sub.gamma,
        };
        *row = event(&acc.phi, &acc.gamma);
    }
    let drive_only = events.iter().all(EventRow::on_drive_only);
    WholeMode {
        step: acc,
        events,
        drive_only,
    }
}

/// Why a step was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// `prepare` was not called after the parameters changed.
    NotPrepared,
    /// The step size is not a finite positive number.
    BadStep(f64),
    /// An input is NaN or infinite.
    BadInput,
    /// The step needs more sub-steps than one call may take.
    TooLong(f64),
    /// The state became non-finite.
    Diverged,
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::NotPrepared => {
                write!(f, "the drive was not prepared after a parameter change")
            }
            StepError::BadStep(h) => write!(f, "step size {h} s is not a finite positive number"),
            StepError::BadInput => write!(f, "an input is NaN or infinite"),
            StepError::TooLong(h) => write!(
                f,
                "a {h} s communication step needs more than {MAX_SUBSTEPS_PER_STEP:e} sub-steps of at most {MAX_SUBSTEP} s; use steps of at most 1000 s"
            ),
            StepError::Diverged => write!(f, "the state became non-finite"),
        }
    }
}

impl std::error::Error for StepError {}

/// The encoder rate after the extension's mode (the filtered rate itself without it).
fn mode_output_row(p: &DriveParams) -> Row {
    let mut row = Row::zeros();
    if p.extension.mode_enabled {
        row[EM1] = (std::f64::consts::TAU * p.extension.mode_freq).powi(2);
    } else {
        row[Z2] = 1.0;
    }
    row
}

/// Makes `state` follow the output `input` through a first-order lag with its corner at
/// `corner_hz` (Hz): x' = ω (input·x − x).
fn first_order_follower(a: &mut StateMatrix, state: usize, corner_hz: f64, input: &Row) {
    let w = std::f64::consts::TAU * corner_hz;
    for j in 0..N_STATES {
        a[(state, j)] = w * input[j];
    }
    a[(state, state)] -= w;
}

/// The encoder rate after the extension's mode and lag: what its high-pass and zero act on.
fn filtered_rate_row(p: &DriveParams) -> Row {
    if p.extension.lag_enabled {
        let mut row = Row::zeros();
        row[EL] = 1.0;
        row
    } else {
        mode_output_row(p)
    }
}

/// The measured rate `omega_meas` before its delay, as rows on the state and on the inputs: the
/// encoder rate after the whole extension. The high-pass subtracts its state; the zero adds
/// ±ẏ/ωz, which is a row too since ẏ = r (A x + B u) and the measurement chain's rows of A are
/// the same stuck or sliding (they never read the rate itself).
fn measured_rows(p: &DriveParams, dynamics: &ModeDynamics) -> (Row, InputRow) {
    let x = &p.extension;
    let mut row = filtered_rate_row(p);
    if x.highpass_enabled {
        row[EH] -= 1.0;
    }
    let mut input = InputRow::zeros();
    if x.zero_enabled {
        let sign = if x.zero_rhp { -1.0 } else { 1.0 };
        let c = sign / (std::f64::consts::TAU * x.zero_freq);
        input = c * row * dynamics.b;
        row += c * row * dynamics.a;
    }
    (row, input)
}

/// [`measured_rows`] from the parameters alone.
fn measured_rate_rows(p: &DriveParams) -> (Row, InputRow) {
    let (sliding, ..) = build_dynamics(p);
    measured_rows(p, &sliding)
}

/// Coefficients of the compliance pair normalised to unit DC gain:
/// `k (s² + a1 s + a0) / (s² + b1 s + b0)` with `k = b0 / a0`.
fn compliance_coefficients(p: &DriveParams) -> (f64, f64, f64, f64, f64) {
    let c = &p.compliance;
    let wz = std::f64::consts::TAU * c.zero_freq;
    let wp = std::f64::consts::TAU * c.pole_freq;
    let (a1, a0) = (2.0 * c.zero_damping * wz, wz * wz);
    let (b1, b0) = (2.0 * c.pole_damping * wp, wp * wp);
    (b0 / a0, a1, a0, b1, b0)
}

/// Motor torque Kt·i as a linear function of state and inputs.
fn motor_torque_rows(p: &DriveParams) -> (Row, InputRow) {
    let mut rx = Row::zeros();
    let mut ru = InputRow::zeros();
    if p.current_amplifier() {
        ru[U_V] = p.kt;
    } else if p.winding_state() {
        rx[I] = p.kt;
    } else {
        rx[W] = -p.kt * p.kb * p.drive_ratio / p.resistance;
        ru[U_V] = p.kt / p.resistance;
    }
    (rx, ru)
}

/// Torque delivered through the drive to the load, plus the external torque (N·m).
fn applied_torque_rows(p: &DriveParams) -> (Row, InputRow) {
    let (mut rx, mut ru) = motor_torque_rows(p);
    if p.compliance.enabled {
        let (k, a1, a0, b1, b0) = compliance_coefficients(p);
        rx *= k;
        ru *= k;
        rx[Q1] += k * (a0 - b0);
        rx[Q2] += k * (a1 - b1);
    }
    rx *= p.drive_ratio;
    ru *= p.drive_ratio;
    ru[U_TAU] = 1.0;
    (rx, ru)
}

fn applied_torque_of(p: &DriveParams, x: &State, v: f64, tau: f64) -> f64 {
    let (rx, ru) = applied_torque_rows(p);
    (rx * x)[0] + (ru * held_torque(v, tau))[0]
}

/// The sliding and stuck dynamics and the applied-torque rows.
fn build_dynamics(p: &DriveParams) -> (ModeDynamics, ModeDynamics, Row, InputRow) {
    let mut a = StateMatrix::zeros();
    let mut b = InputMatrix::zeros();
    if p.winding_state() {
        a[(I, I)] = -p.resistance / p.inductance;
        a[(I, W)] = -p.kb * p.drive_ratio / p.inductance;
        b[(I, U_V)] = 1.0 / p.inductance;
    }
    let (applied_x, applied_u) = applied_torque_rows(p);
    for j in 0..N_STATES {
        a[(W, j)] = applied_x[j] / p.inertia;
    }
    a[(W, W)] -= p.viscous_friction / p.inertia;
    b[(W, U_V)] = applied_u[U_V] / p.inertia;
    b[(W, U_TAU)] = 1.0 / p.inertia;
    b[(W, U_SIGN)] = -p.coulomb_friction / p.inertia;
    a[(TH, W)] = 1.0;
    if p.compliance.enabled {
        let (_, _, _, b1, b0) = compliance_coefficients(p);
        let (mx, mu) = motor_torque_rows(p);
        a[(Q1, Q2)] = 1.0;
        a[(Q2, Q1)] = -b0;
        a[(Q2, Q2)] = -b1;
        for j in 0..N_STATES {
            a[(Q2, j)] += mx[j];
        }
        b[(Q2, U_V)] = mu[U_V];
    }
    let wc = std::f64::consts::TAU * p.encoder_filter_freq;
    a[(Z1, Z2)] = 1.0;
    a[(Z2, Z1)] = -wc * wc;
    a[(Z2, Z2)] = -2.0 * p.encoder_filter_damping * wc;
    if p.encoder_reads_the_load() {
        a[(Z2, TH)] = wc * wc;
    } else {
        b[(Z2, U_THQ)] = wc * wc;
    }
    let x = &p.extension;
    if x.mode_enabled {
        let wm = std::f64::consts::TAU * x.mode_freq;
        a[(EM1, EM2)] = 1.0;
        a[(EM2, EM1)] = -wm * wm;
        a[(EM2, EM2)] = -2.0 * x.mode_damping * wm;
        a[(EM2, Z2)] = 1.0;
    }
    if x.lag_enabled {
        first_order_follower(&mut a, EL, x.lag_freq, &mode_output_row(p));
    }
    if x.highpass_enabled {
        // The high-passed rate is y − x_h.
        first_order_follower(&mut a, EH, x.highpass_freq, &filtered_rate_row(p));
    }
    b[(WB, U_ACC)] = 1.0;
    let wg = std::f64::consts::TAU * p.gyro_bandwidth;
    a[(G1, G2)] = 1.0;
    a[(G2, G1)] = -wg * wg;
    a[(G2, G2)] = -2.0 * p.gyro_damping * wg;
    a[(G2, W)] = wg * wg;
    a[(G2, WB)] = wg * wg;
    let sliding = ModeDynamics { a, b };
    let mut stuck = sliding;
    stuck.a.row_mut(W).fill(0.0);
    stuck.b.row_mut(W).fill(0.0);
    (sliding, stuck, applied_x, applied_u)
}

/// The dynamics of sliding in reverse: `sliding`'s, with the negative direction's Coulomb and
/// viscous friction when friction is asymmetric.
fn reverse_dynamics(p: &DriveParams, sliding: &ModeDynamics) -> ModeDynamics {
    let mut reverse = *sliding;
    if p.friction_asymmetric {
        reverse.a[(W, W)] += (p.viscous_friction - p.viscous_friction_neg) / p.inertia;
        reverse.b[(W, U_SIGN)] = -p.coulomb_friction_neg / p.inertia;
    }
    reverse
}

/// The rate loop's design model: `x' = A x + B u_cmd`, `omega_meas = C x`.
#[derive(Clone, Debug, PartialEq)]
pub struct RateLoopModel {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix for `u_cmd` (V).
    pub b: DMatrix<f64>,
    /// Output row for `omega_meas` (rad/s).
    pub c: DMatrix<f64>,
    /// What each state is.
    pub states: Vec<&'static str>,
}

/// The rate a loop feeds back.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RateSensor {
    /// The encoder's angle, differentiated and filtered: `omega_meas`, the rate relative to
    /// the base.
    #[default]
    Encoder,
    /// The rate gyro on the load: `omega_gyro`, the load's rate in space.
    Gyro,
}

/// The drive's own state matrix, without the base and the gyro.
type DriveMatrix = SMatrix<f64, N_DRIVE, N_DRIVE>;

/// The drive linearised at rest on a base at rest, with friction reduced to its viscous part
/// and an ideal encoder: `x' = A x + B [u_cmd, tau_ext]`, outputs `C x + D u` for
/// `[theta, omega, omega_meas, current]`. States as in [`Drive::state`], the drive's own only.
pub struct LinearDrive {
    /// State matrix.
    pub a: DriveMatrix,
    /// Input matrix for `[u_cmd (V), tau_ext (N·m)]`.
    pub b: SMatrix<f64, N_DRIVE, 2>,
    /// Output matrix for `[theta, omega, omega_meas, current]`.
    pub c: SMatrix<f64, 4, N_DRIVE>,
    /// Feedthrough.
    pub d: SMatrix<f64, 4, 2>,
    /// Pure delay of the measured rate (s), `extension.delay`.
    pub measurement_delay: f64,
}

impl LinearDrive {
    /// Linearise `params` (validated) about standstill, below saturation.
    pub fn new(params: &DriveParams) -> Result<Self, ParamError> {
        params.validate()?;
        let mut p = *params;
        p.encoder_counts_per_rev = 0;
        p.extension.backlash = 0.0;
        // At rest friction has no direction: an asymmetric drive is linearised on the mean.
        p.viscous_friction = p.viscous_at_rest();
        p.friction_asymmetric = false;
        let (sliding, _, _, _) = build_dynamics(&p);
        let mut b = SMatrix::<f64, N_DRIVE, 2>::zeros();
        let drive_b = sliding.b.fixed_rows::<N_DRIVE>(0);
        b.column_mut(0)
            .copy_from(&(drive_b.column(U_V) * p.amp_gain));
        b.column_mut(1).copy_from(&drive_b.column(U_TAU));
        let mut c = SMatrix::<f64, 4, N_DRIVE>::zeros();
        let mut d = SMatrix::<f64, 4, 2>::zeros();
        c[(0, TH)] = 1.0;
        c[(1, W)] = 1.0;
        c.set_row(2, &measured_rate_rows(&p).0.fixed_columns::<N_DRIVE>(0));
        if p.current_amplifier() {
            d[(3, 0)] = p.amp_gain;
        } else if p.winding_state() {
            c[(3, I)] = 1.0;
        } else {
            c[(3, W)] = -p.kb * p.drive_ratio / p.resistance;
            d[(3, 0)] = p.amp_gain / p.resistance;
        }
        Ok(Self {
            a: sliding.a.fixed_view::<N_DRIVE, N_DRIVE>(0, 0).into_owned(),
            b,
            c,
            d,
            measurement_delay: p.extension.delay,
        })
    }

    /// The minimal model of the rate loop from `u_cmd` (V) to the rate `sensor` measures
    /// (rad/s), on a base at rest. With the encoder the angle is replaced by the encoder-filter
    /// error `e = z1 − θ`, so the differentiator's pole-zero cancellation at s = 0 disappears;
    /// with the gyro its two states take the encoder's place (the encoder's chain is then
    /// unobservable and left out). The current is a state only with inductance, the
    /// compliance states only when it is enabled.
    pub fn rate_loop(&self, params: &DriveParams, sensor: RateSensor) -> RateLoopModel {
        let (states, drive) = Self::rate_loop_states(params, sensor);
        let n = states.len();
        let local = |full: usize| states.iter().position(|&(s, _)| s == full);
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        for (r, &(row, _)) in states.iter().enumerate() {
            if row == Z1 || row >= N_DRIVE {
                continue;
            }
            for (col, value) in self.a.row(row).iter().enumerate() {
                if *value != 0.0 && col != TH && col != Z1 {
                    a[(
                        r,
                        local(col).expect("rows of kept states refer to kept states"),
                    )] = *value;
                }
            }
            b[(r, 0)] = self.b[(row, 0)];
        }
        let w = local(W).expect("omega is always a state");
        let mut c = DMatrix::zeros(1, n);
        let (first, second) = (drive, drive + 1);
        match sensor {
            RateSensor::Encoder => {
                // e' = z2 − ω and z2' = −ωc² e − 2ζωc z2: the angle drops out.
                let wc2 = -self.a[(Z2, Z1)];
                a[(first, second)] = 1.0;
                a[(first, w)] = -1.0;
                a[(second, first)] = -wc2;
                // A zero's derivative of the encoder rate reads ωc² (θ − z1): that is −ωc² e,
                // so the angle's entry is the encoder error's, negated, and drops out with it.
                for (col, value) in self.c.row(2).iter().enumerate() {
                    if *value != 0.0 && col != TH {
                        c[(0, local(col).expect("the output reads kept states"))] += *value;
                    }
                }
            }
            RateSensor::Gyro => {
                let wg = std::f64::consts::TAU * params.gyro_bandwidth;
                a[(first, second)] = 1.0;
                a[(second, first)] = -wg * wg;
                a[(second, second)] = -2.0 * params.gyro_damping * wg;
                a[(second, w)] = wg * wg;
                c[(0, first)] = 1.0;
            }
        }
        RateLoopModel {
            a,
            b,
            c,
            states: states.iter().map(|&(_, name)| name).collect(),
        }
    }

    /// The states of [`Self::rate_loop`] (their indices in the full model and names) in its
    /// local order, the drive's then the sensor's, and how many are the drive's.
    fn rate_loop_states(
        params: &DriveParams,
        sensor: RateSensor,
    ) -> (Vec<(usize, &'static str)>, usize) {
        let mut states: Vec<(usize, &'static str)> = Vec::new();
        if params.winding_state() {
            states.push((I, "current"));
        }
        states.push((W, "omega"));
        if params.compliance.enabled {
            states.push((Q1, "compliance.q1"));
            states.push((Q2, "compliance.q2"));
        }
        let drive = states.len();
        match sensor {
            RateSensor::Encoder => {
                states.push((Z1, "encoder.error"));
                states.push((Z2, "encoder.rate"));
                if params.extension.mode_enabled {
                    states.push((EM1, "extension.mode.1"));
                    states.push((EM2, "extension.mode.2"));
                }
                if params.extension.lag_enabled {
                    states.push((EL, "extension.lag"));
                }
                if params.extension.highpass_enabled {
                    states.push((EH, "extension.highpass"));
                }
            }
            RateSensor::Gyro => {
                states.push((G1, "gyro.rate"));
                states.push((G2, "gyro.acceleration"));
            }
        }
        (states, drive)
    }

    /// Complex frequency response `C (jωI − A)⁻¹ B + D` at `freq_hz` for output `output`
    /// (0 theta, 1 omega, 2 omega_meas, 3 current) and input `input` (0 u_cmd, 1 tau_ext).
    pub fn frequency_response(
        &self,
        freq_hz: f64,
        output: usize,
        input: usize,
    ) -> nalgebra::Complex<f64> {
        use nalgebra::Complex;
        let jw = Complex::new(0.0, std::f64::consts::TAU * freq_hz);
        let m =
            SMatrix::<Complex<f64>, N_DRIVE, N_DRIVE>::identity() * jw - self.a.map(Complex::from);
        let rhs = self.b.column(input).map(Complex::from);
        let x = m
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| SVector::from_element(Complex::new(f64::NAN, f64::NAN)));
        let y: Complex<f64> = (0..N_DRIVE)
            .map(|j| Complex::from(self.c[(output, j)]) * x[j])
            .sum();
        let y = y + Complex::from(self.d[(output, input)]);
        if output == 2 {
            y * (-jw * self.measurement_delay).exp()
        } else {
            y
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_whole_steps_event_rows_weigh_the_drive_alone() {
        let mut p = DriveParams::default();
        for extended in [false, true] {
            p.compliance.enabled = extended;
            p.extension.mode_enabled = extended;
            p.friction_asymmetric = extended;
            let mut d = Drive::new(p);
            d.prepare().unwrap();
            d.step(0.1, 0.0, 1e-3).unwrap();
            let whole = d.prepared.as_ref().and_then(|p| p.whole.as_ref()).unwrap();
            assert!(
                whole.modes.iter().all(|m| m.drive_only),
                "extended: {extended}"
            );
        }
    }
}
