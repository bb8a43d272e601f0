//! The one co-simulation engine of the gimbal: the plant FMU alone (driven by `u_cmd`) or in
//! closed loop with the controller FMU (driven by `rate_cmd`), coupled Gauss-Seidel or Jacobi,
//! exchanging values at communication points or at every controller sample, and recording the
//! plant's outputs with the command applied. Every command's simulation, replay, stepped sine
//! and fit runs through it.
//!
//! Conventions, the same for every caller:
//! - [`Rig::set_command`] takes the command from now on; [`Rig::advance_to`] runs to the next
//!   time and returns the `u_cmd` the plant applied from the start of that interval.
//! - A [`record`] row at time t holds the plant's outputs at t and the `u_cmd` applied from t
//!   on. In closed loop the outputs are read before the controller acts at t (what it measures);
//!   open loop, after the command is applied (an output that feeds through shows it).

use std::path::Path;

use fmi_master::{BooleanRef, Fmu, Instance, RealRef};

use crate::error::{Error, Result};

/// File names of the FMUs in an FMU folder.
pub const PLANT_FMU: &str = "GimbalAzimuthPlant.fmu";
/// See [`PLANT_FMU`].
pub const CONTROLLER_FMU: &str = "GimbalRateController.fmu";

/// The gimbal's FMUs, loaded once and instantiated for every run.
pub struct Fmus {
    /// GimbalAzimuthPlant.
    pub plant: Fmu,
    /// GimbalRateController, when closed loops are run.
    pub controller: Option<Fmu>,
}

/// The FMU `name` in `dir`; an error when there is none.
fn existing(dir: &Path, name: &str) -> Result<std::path::PathBuf> {
    let path = dir.join(name);
    if !path.is_file() {
        return Err(Error::Input(format!(
            "{}: no such file (run scripts/build first?)",
            path.display()
        )));
    }
    Ok(path)
}

fn load(dir: &Path, name: &str) -> Result<Fmu> {
    Ok(Fmu::load(&existing(dir, name)?)?)
}

/// The start value of every variable that has one, of both FMUs in `dir` (the plant's first),
/// as numbers (a Boolean as 0 or 1), read from their model descriptions: the nominal values a
/// study varies around.
pub fn start_values(dir: &Path) -> Result<Vec<(String, f64)>> {
    let mut out = Vec::new();
    for name in [PLANT_FMU, CONTROLLER_FMU] {
        let description = fmi_master::read_description(&existing(dir, name)?)?;
        for v in &description.variables {
            let Some(start) = &v.start else { continue };
            let value = match start.as_str() {
                "true" => 1.0,
                "false" => 0.0,
                number => number
                    .parse()
                    .map_err(|_| format!("{name}: {} has the start value {number:?}", v.name))?,
            };
            out.push((v.name.clone(), value));
        }
    }
    Ok(out)
}

impl Fmus {
    /// Load the plant from `dir`, and the controller too when `closed_loop` (on a second
    /// thread: unpacking a binary is most of a short run's start-up).
    pub fn load(dir: &Path, closed_loop: bool) -> Result<Self> {
        std::thread::scope(|scope| {
            let controller = closed_loop.then(|| scope.spawn(|| load(dir, CONTROLLER_FMU)));
            let plant = load(dir, PLANT_FMU);
            let controller = controller
                .map(|c| c.join().expect("loading an FMU does not panic"))
                .transpose();
            Ok(Self {
                plant: plant?,
                controller: controller?,
            })
        })
    }
}

/// The order in which the two FMUs step within an exchange.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Order {
    /// The controller steps first and the plant applies the command computed at the same
    /// instant: the DSP's own timing, no added delay.
    GaussSeidel,
    /// Both step from the values at the start of the step, as parallel masters (fmpy's SSP
    /// master, libcosim, Ecos) do: the plant applies each command one step later.
    Jacobi,
}

/// When the FMUs exchange values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exchange {
    /// At communication points only, as an FMI master does: a step longer than the sample
    /// time runs several controller samples on held measurements.
    AtCommunicationPoints,
    /// Also at every controller sample instant inside a step: the loop as the DSP runs it,
    /// whatever the spacing of the times asked for (replays of records).
    AtSamples,
}

/// How the controller and the plant are coupled in closed loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Coupling {
    /// Stepping order.
    pub order: Order,
    /// Exchange instants.
    pub exchange: Exchange,
}

/// The plant variables the engine uses.
struct PlantPorts {
    u_cmd: RealRef,
    tau_ext: RealRef,
    /// `omega_meas`, `omega_gyro` and `theta`, what the controller reads.
    measured: [RealRef; 3],
    /// `omega_base` and `tau_base`, what a mount exchanges with it.
    base: [RealRef; 2],
}

/// The names of a mount FMU's ports: its Real input `tau` (the drive's reaction torque on the
/// base, N·m) and its Real output `rate` (the base's inertial rate, rad/s).
pub const MOUNT_PORTS: [&str; 2] = ["tau", "rate"];

/// A structural FMU the gimbal's base rests on, from any exporter: an instance stepping beside
/// the plant, given the plant's `tau_base` and giving it `omega_base` at each communication
/// point (Jacobi between the two: both step from the values at the start of the step, as
/// libcosim and Ecos couple).
struct Mount<'f> {
    instance: Instance<'f>,
    /// `tau` and `rate` ([`MOUNT_PORTS`]).
    ports: [RealRef; 2],
}

/// The controller variables the engine uses.
struct ControllerPorts {
    /// `rate_cmd`, `omega_meas`, `omega_gyro`, `theta`.
    inputs: [RealRef; 4],
    u_cmd: RealRef,
}

struct Controller<'f> {
    instance: Instance<'f>,
    ports: ControllerPorts,
    coupling: Coupling,
    /// Sample period (s) and the instant samples are counted from (s).
    sample_time: f64,
    start: f64,
}

/// The plant alone or the closed loop, instantiated, initialised and stepping.
pub struct Rig<'f> {
    plant: Instance<'f>,
    ports: PlantPorts,
    controller: Option<Controller<'f>>,
    mount: Option<Mount<'f>>,
    /// The time reached (s).
    time: f64,
    /// The command from now on: `u_cmd` open loop, `rate_cmd` closed loop.
    command: f64,
}

/// Which of the plant FMU's interfaces runs it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum PlantInterface {
    /// Co-simulation: the FMU's own exact steps.
    #[default]
    CoSimulation,
    /// Model Exchange, integrated by the master (`fmi-master`'s Dormand–Prince 5(4) with event
    /// location) at this relative tolerance, the inputs held over each communication step.
    ModelExchange {
        /// Relative tolerance; each state's absolute one is this times its nominal.
        tolerance: f64,
    },
}

/// Instantiate `fmu` as `name` through `interface` from `start`, with `assignments` set during
/// initialisation.
fn initialised<'f>(
    fmu: &'f Fmu,
    name: &str,
    start: f64,
    assignments: &[(String, f64)],
    interface: PlantInterface,
) -> Result<Instance<'f>> {
    let mut instance = match interface {
        PlantInterface::CoSimulation => fmu.instantiate(name)?,
        PlantInterface::ModelExchange { tolerance } => {
            fmu.instantiate_model_exchange(name, tolerance)?
        }
    };
    instance.setup_experiment(start, None)?;
    instance.enter_initialization_mode()?;
    for (parameter, value) in assignments {
        instance.set_number(parameter, *value)?;
    }
    instance.exit_initialization_mode()?;
    Ok(instance)
}

impl<'f> Rig<'f> {
    /// The plant alone from `start`, with the plant parameters `plant`; the command is `u_cmd`.
    pub fn open_loop(fmus: &'f Fmus, plant: &[(String, f64)], start: f64) -> Result<Self> {
        Self::open_loop_as(fmus, plant, start, PlantInterface::CoSimulation)
    }

    /// [`Rig::open_loop`] with the plant run through `interface`.
    pub fn open_loop_as(
        fmus: &'f Fmus,
        plant: &[(String, f64)],
        start: f64,
        interface: PlantInterface,
    ) -> Result<Self> {
        let md = fmus.plant.description();
        let ports = PlantPorts {
            u_cmd: md.real("u_cmd")?,
            tau_ext: md.real("tau_ext")?,
            measured: [
                md.real("omega_meas")?,
                md.real("omega_gyro")?,
                md.real("theta")?,
            ],
            base: [md.real("omega_base")?, md.real("tau_base")?],
        };
        Ok(Self {
            plant: initialised(&fmus.plant, "plant", start, plant, interface)?,
            ports,
            controller: None,
            mount: None,
            time: start,
            command: 0.0,
        })
    }

    /// The closed loop from `start`: the controller with `controller` settings drives the plant
    /// with parameters `plant`; the command is `rate_cmd`.
    pub fn closed_loop(
        fmus: &'f Fmus,
        plant: &[(String, f64)],
        controller: &[(String, f64)],
        coupling: Coupling,
        start: f64,
    ) -> Result<Self> {
        let co_simulation = PlantInterface::CoSimulation;
        Self::closed_loop_as(fmus, plant, controller, coupling, start, co_simulation)
    }

    /// [`Rig::closed_loop`] with the plant run through `interface` (the controller, a sampled
    /// system, as co-simulation).
    pub fn closed_loop_as(
        fmus: &'f Fmus,
        plant: &[(String, f64)],
        controller: &[(String, f64)],
        coupling: Coupling,
        start: f64,
        interface: PlantInterface,
    ) -> Result<Self> {
        let fmu = fmus
            .controller
            .as_ref()
            .ok_or("a closed loop needs the controller FMU")?;
        let md = fmu.description();
        let ports = ControllerPorts {
            inputs: [
                md.real("rate_cmd")?,
                md.real("omega_meas")?,
                md.real("omega_gyro")?,
                md.real("theta")?,
            ],
            u_cmd: md.real("u_cmd")?,
        };
        let co_simulation = PlantInterface::CoSimulation;
        let instance = initialised(fmu, "controller", start, controller, co_simulation)?;
        let sample_time =
            instance.get_real(md.real(gimbal_controller::ControllerParam::SampleTime.name())?)?;
        let mut rig = Self::open_loop_as(fmus, plant, start, interface)?;
        rig.controller = Some(Controller {
            instance,
            ports,
            coupling,
            sample_time,
            start,
        });
        Ok(rig)
    }

    /// The rig with its base on the mount `fmu` (set up with `settings` during its
    /// initialisation) from `start`: the plant's `omega_base` is the mount's `rate` from now on.
    pub fn mounted(mut self, fmu: &'f Fmu, settings: &[(String, f64)], start: f64) -> Result<Self> {
        let md = fmu.description();
        let ports = MOUNT_PORTS.map(|name| md.real(name));
        let [Ok(tau), Ok(rate)] = ports else {
            return Err(Error::Input(format!(
                "{}: a mount needs a Real input `tau` (the drive's reaction torque on the base, N.m) and a Real output `rate` (the base's inertial rate, rad/s)",
                fmu.path().display()
            )));
        };
        let instance = initialised(fmu, "mount", start, settings, PlantInterface::CoSimulation)?;
        let rate_now = instance.get_real(rate)?;
        self.plant.set_real(self.ports.base[0], rate_now)?;
        self.mount = Some(Mount {
            instance,
            ports: [tau, rate],
        });
        Ok(self)
    }

    /// The mount's `rate` now (rad/s), with a mount.
    pub fn base_rate(&self) -> Result<Option<f64>> {
        self.mount
            .as_ref()
            .map(|m| m.instance.get_real(m.ports[1]))
            .transpose()
            .map_err(Into::into)
    }

    /// The controller's sample time (s), in closed loop.
    pub fn sample_time(&self) -> Option<f64> {
        self.controller.as_ref().map(|c| c.sample_time)
    }

    /// The plant instance, for reading its variables.
    pub fn plant(&self) -> &Instance<'f> {
        &self.plant
    }

    /// The plant's Real variable `name`.
    pub fn plant_real(&self, name: &str) -> Result<RealRef> {
        Ok(self.plant.fmu().description().real(name)?)
    }

    /// The plant's Boolean variable `name`.
    pub fn plant_boolean(&self, name: &str) -> Result<BooleanRef> {
        Ok(self.plant.fmu().description().boolean(name)?)
    }

    /// The time reached (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The command from now on: `u_cmd` (V), applied to the plant at once, open loop; `rate_cmd`
    /// (rad/s), which the controller reads at its next step, closed loop.
    pub fn set_command(&mut self, value: f64) -> Result<()> {
        self.command = value;
        if self.controller.is_none() {
            self.plant.set_real(self.ports.u_cmd, value)?;
        }
        Ok(())
    }

    /// The external torque on the load from now on (N·m): a known disturbance a record shows.
    pub fn set_tau_ext(&mut self, value: f64) -> Result<()> {
        Ok(self.plant.set_real(self.ports.tau_ext, value)?)
    }

    /// Run to `end`; returns the `u_cmd` the plant applied from the start of the interval.
    pub fn advance_to(&mut self, end: f64) -> Result<f64> {
        let start = self.time;
        let applied = match &mut self.controller {
            None => {
                step_plant(
                    &mut self.plant,
                    &self.ports,
                    self.mount.as_mut(),
                    start,
                    end,
                )?;
                self.command
            }
            Some(controller) => {
                let mut a = start;
                let mut first = None;
                // A sample instant within this fraction of the sample time of the end is the end.
                let tiny = 1e-9 * controller.sample_time;
                while a < end - tiny {
                    let b = match controller.coupling.exchange {
                        Exchange::AtCommunicationPoints => end,
                        Exchange::AtSamples => controller.next_sample(a).min(end),
                    };
                    let u = exchange(
                        controller,
                        &mut self.plant,
                        &self.ports,
                        self.mount.as_mut(),
                        self.command,
                        a,
                        b,
                    )?;
                    first.get_or_insert(u);
                    a = b;
                }
                match first {
                    Some(u) => u,
                    None => controller.instance.get_real(controller.ports.u_cmd)?,
                }
            }
        };
        self.time = end;
        Ok(applied)
    }

    /// The `u_cmd` the plant would apply from now on: open loop the command; closed loop what
    /// the controller computes from the present measurements (Gauss-Seidel: one more controller
    /// step of `step`, the plant staying where it is) or already holds (Jacobi).
    pub fn next_command(&mut self, step: f64) -> Result<f64> {
        let Some(controller) = &mut self.controller else {
            return Ok(self.command);
        };
        if controller.coupling.order == Order::Jacobi {
            return Ok(controller.instance.get_real(controller.ports.u_cmd)?);
        }
        controller.take_measurements(&self.plant, &self.ports, self.command)?;
        controller.instance.do_step(self.time, step)?;
        Ok(controller.instance.get_real(controller.ports.u_cmd)?)
    }

    /// The plant's Real outputs `refs` now, into `values`.
    pub fn read(&self, refs: &[RealRef], values: &mut [f64]) -> Result<()> {
        Ok(self.plant.get_reals(refs, values)?)
    }
}

impl Controller<'_> {
    /// The first sample instant after `t`.
    fn next_sample(&self, t: f64) -> f64 {
        let k = ((t - self.start) / self.sample_time + 1e-9).floor() + 1.0;
        self.start + k * self.sample_time
    }

    /// Set the controller's inputs: the rate command and the plant's measurements now.
    fn take_measurements(&mut self, plant: &Instance, ports: &PlantPorts, rate: f64) -> Result<()> {
        let mut values = [rate, 0.0, 0.0, 0.0];
        plant.get_reals(&ports.measured, &mut values[1..])?;
        self.instance.set_reals(&self.ports.inputs, &values)?;
        Ok(())
    }
}

/// One exchange over `[a, b)`: both FMUs step once, in the coupling's order. Returns the
/// `u_cmd` the plant applies over it.
fn exchange(
    controller: &mut Controller,
    plant: &mut Instance,
    ports: &PlantPorts,
    mount: Option<&mut Mount>,
    rate: f64,
    a: f64,
    b: f64,
) -> Result<f64> {
    let u = match controller.coupling.order {
        Order::GaussSeidel => {
            controller.take_measurements(plant, ports, rate)?;
            controller.instance.do_step(a, b - a)?;
            controller.instance.get_real(controller.ports.u_cmd)?
        }
        Order::Jacobi => {
            let u = controller.instance.get_real(controller.ports.u_cmd)?;
            controller.take_measurements(plant, ports, rate)?;
            controller.instance.do_step(a, b - a)?;
            u
        }
    };
    plant.set_real(ports.u_cmd, u)?;
    step_plant(plant, ports, mount, a, b)?;
    Ok(u)
}

/// The plant's step over `[a, b)`, its inputs set; with a mount, the mount's too: the plant
/// takes the mount's rate at `a`, the mount the plant's reaction torque at `a` (with the
/// command just set), and both step.
fn step_plant(
    plant: &mut Instance,
    ports: &PlantPorts,
    mount: Option<&mut Mount>,
    a: f64,
    b: f64,
) -> Result<()> {
    if let Some(mount) = mount {
        let [tau, rate] = mount.ports;
        let [omega_base, tau_base] = ports.base;
        plant.set_real(omega_base, mount.instance.get_real(rate)?)?;
        mount.instance.set_real(tau, plant.get_real(tau_base)?)?;
        mount.instance.do_step(a, b - a)?;
    }
    plant.do_step(a, b - a)?;
    Ok(())
}

/// A plant output to record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Probe {
    /// A Real output.
    Real(RealRef),
    /// A Boolean output, recorded as 0 or 1.
    Boolean(BooleanRef),
    /// The base's inertial rate (rad/s): the mount's `rate`, or without a mount the plant's
    /// `omega_base`.
    BaseRate,
}

/// What [`record`] collected: a column per probe and the `u_cmd` applied from each time on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// `columns[i][k]`: probe `i` at time `k`.
    pub columns: Vec<Vec<f64>>,
    /// The `u_cmd` applied from time `k` on (V).
    pub u_cmd: Vec<f64>,
}

/// Drive `rig` with `command(k)` from `times[k]` on, and record `probes` at every time. The
/// last row's `u_cmd` is [`Rig::next_command`]'s, one interval like the one before it on.
pub fn record(
    rig: &mut Rig,
    times: &[f64],
    command: impl Fn(usize) -> f64,
    probes: &[Probe],
) -> Result<Recording> {
    record_read(rig, times, command, None, probes, Read::AfterCommand)
}

/// When a row's outputs are read against its command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Read {
    /// Once the row's command is set: an output that feeds through shows it at once.
    AfterCommand,
    /// Before the row's command is set: the end of the step before, as fmpy's and libcosim's
    /// loops and most DSP logs record (open loop; a closed loop reads before its controller
    /// acts either way).
    BeforeCommand,
}

/// [`record`], reading each row's outputs as `read` says, with the external torque `tau_ext[k]`
/// (N·m) on the load from `times[k]` on where it is given.
pub fn record_read(
    rig: &mut Rig,
    times: &[f64],
    command: impl Fn(usize) -> f64,
    tau_ext: Option<&[f64]>,
    probes: &[Probe],
    read: Read,
) -> Result<Recording> {
    let n = times.len();
    let reals: Vec<RealRef> = probes
        .iter()
        .filter_map(|p| match p {
            Probe::Real(r) => Some(*r),
            Probe::Boolean(_) | Probe::BaseRate => None,
        })
        .collect();
    let mut values = vec![0.0; reals.len()];
    let mut recording = Recording {
        columns: vec![Vec::with_capacity(n); probes.len()],
        u_cmd: Vec::with_capacity(n),
    };
    for k in 0..n {
        if let Some(tau) = tau_ext {
            rig.set_tau_ext(tau[k])?;
        }
        if read == Read::AfterCommand {
            rig.set_command(command(k))?;
        }
        rig.read(&reals, &mut values)?;
        let mut real = values.iter();
        for (column, probe) in recording.columns.iter_mut().zip(probes) {
            column.push(match probe {
                Probe::Real(_) => *real.next().expect("one value per Real probe"),
                Probe::Boolean(b) => rig.plant.get_boolean(*b)? as u8 as f64,
                Probe::BaseRate => match rig.base_rate()? {
                    Some(rate) => rate,
                    None => rig.plant.get_real(rig.ports.base[0])?,
                },
            });
        }
        if read == Read::BeforeCommand {
            rig.set_command(command(k))?;
        }
        let u = match times.get(k + 1) {
            Some(&next) => rig.advance_to(next)?,
            None => {
                let step = match k {
                    0 => rig.sample_time().unwrap_or(1.0),
                    _ => times[k] - times[k - 1],
                };
                rig.next_command(step)?
            }
        };
        recording.u_cmd.push(u);
    }
    Ok(recording)
}
