//! The Model Exchange half of an instance: time, continuous states, their derivatives, event
//! indicators and events, all through the variable table's state, derivative and
//! event-indicator rows (the state vector is the state rows in table order).

use super::{CallResult, Failure, Instance, Phase};
use crate::model::{Accessor, EventUpdate, FmuModel, Role, Variable};

/// What a row is to an external integrator, without the row's own data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A continuous state.
    State,
    /// A state's time derivative.
    Derivative,
    /// An event indicator.
    EventIndicator,
}

impl Kind {
    fn of<M>(var: &Variable<M>) -> Option<Kind> {
        match var.role {
            Role::Plain => None,
            Role::State { .. } => Some(Kind::State),
            Role::Derivative(_) => Some(Kind::Derivative),
            Role::EventIndicator => Some(Kind::EventIndicator),
        }
    }

    /// How messages name a vector of such rows.
    fn plural(self) -> &'static str {
        match self {
            Kind::State | Kind::Derivative => "continuous states",
            Kind::EventIndicator => "event indicators",
        }
    }
}

/// The rows of `kind`, in table order.
pub fn rows<M: FmuModel>(kind: Kind) -> impl Iterator<Item = &'static Variable<M>> {
    M::variables()
        .iter()
        .filter(move |v| Kind::of(v) == Some(kind))
}

/// How many rows of `kind` the table has.
pub fn count<M: FmuModel>(kind: Kind) -> usize {
    rows::<M>(kind).count()
}

/// The reader of a Real row.
fn getter<M>(var: &Variable<M>) -> fn(&M) -> f64 {
    match var.accessor {
        Accessor::Real { get, .. } => get,
        _ => unreachable!("{}: the table checks hold state rows Real", var.name),
    }
}

impl<M: FmuModel> Instance<M> {
    /// Refuse a vector of `given` elements where the table has another number of `kind` rows.
    fn check_length(&self, kind: Kind, given: usize, function: &str) -> CallResult {
        let has = count::<M>(kind);
        if given == has {
            return Ok(());
        }
        Err(Failure::error(format!(
            "{function}: the vector has {given} elements, this FMU has {has} {}",
            kind.plural()
        )))
    }

    /// Fill `out` with the values of the `kind` rows, outputs brought up to date first.
    fn read_rows(&mut self, kind: Kind, out: &mut [f64], function: &str) -> CallResult {
        self.check_length(kind, out.len(), function)?;
        self.refresh();
        for (value, var) in out.iter_mut().zip(rows::<M>(kind)) {
            *value = getter(var)(&self.model);
        }
        Ok(())
    }

    /// fmi2SetTime: the time of the next evaluation (s).
    pub fn set_time(&mut self, time: f64) -> CallResult {
        if !time.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetTime: time {time} is not finite"
            )));
        }
        self.time = time;
        self.outputs_stale = true;
        Ok(())
    }

    /// fmi2SetContinuousStates: every state at once, each a finite number.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> CallResult {
        const F: &str = "fmi2SetContinuousStates";
        self.check_length(Kind::State, x.len(), F)?;
        if let Some((k, value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            let name = rows::<M>(Kind::State).nth(k).map_or("?", |v| v.name);
            return Err(Failure::error(format!(
                "{F}: state {k} ({name}) = {value} is not a finite number"
            )));
        }
        for (value, var) in x.iter().zip(rows::<M>(Kind::State)) {
            if let Role::State { set, .. } = var.role {
                set(&mut self.model, *value);
            }
        }
        self.outputs_stale = true;
        Ok(())
    }

    /// fmi2GetContinuousStates.
    pub fn continuous_states(&mut self, x: &mut [f64]) -> CallResult {
        self.read_rows(Kind::State, x, "fmi2GetContinuousStates")
    }

    /// fmi2GetDerivatives: the states' time derivatives at the present time, states and inputs.
    pub fn derivatives(&mut self, dx: &mut [f64]) -> CallResult {
        self.read_rows(Kind::Derivative, dx, "fmi2GetDerivatives")
    }

    /// fmi2GetEventIndicators.
    pub fn event_indicators(&mut self, z: &mut [f64]) -> CallResult {
        self.read_rows(Kind::EventIndicator, z, "fmi2GetEventIndicators")
    }

    /// fmi2GetNominalsOfContinuousStates: the states' physical scales, from the table.
    pub fn nominals(&self, out: &mut [f64]) -> CallResult {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        self.check_length(Kind::State, out.len(), F)?;
        for (value, var) in out.iter_mut().zip(rows::<M>(Kind::State)) {
            if let Role::State { nominal, .. } = var.role {
                *value = nominal;
            }
        }
        Ok(())
    }

    /// fmi2EnterEventMode.
    pub fn enter_event_mode(&mut self) {
        self.phase = Phase::EventMode;
    }

    /// fmi2NewDiscreteStates: the model's event at the present time. One call settles it (the
    /// models here need no event iteration). In an FMI 3.0 co-simulation instance's Event Mode
    /// nothing is left to do: the step that stopped at the event has switched the model there,
    /// and inputs changed at the event act from the next step's start.
    pub fn new_discrete_states(&mut self) -> CallResult<EventUpdate> {
        if self.interface == super::Interface::CoSimulation {
            return Ok(EventUpdate::default());
        }
        self.outputs_stale = true;
        let time = self.time;
        self.model
            .event_update(time)
            .map_err(|e| Failure::error(format!("fmi2NewDiscreteStates at t = {time}: {e}")))
    }

    /// fmi2CompletedIntegratorStep: whether an event is due although no indicator crossed zero
    /// within the step (an indicator is positive while the model's discrete state holds; one
    /// that is not at a step's end was crossed where the integrator could not see it, by an
    /// input the master changed between steps).
    pub fn completed_integrator_step(&mut self) -> bool {
        self.refresh();
        rows::<M>(Kind::EventIndicator).any(|v| getter(v)(&self.model) <= 0.0)
    }

    /// fmi3EnterStepMode: from a co-simulation instance's Event Mode back to stepping.
    pub fn enter_step_mode(&mut self) {
        self.phase = Phase::StepComplete;
    }

    /// fmi2EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) {
        self.phase = Phase::ContinuousTimeMode;
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Call, Interface};
    use super::*;
    use crate::testing::Doubler;

    fn instance(interface: Interface) -> Instance<Doubler> {
        // SAFETY: an all-NULL callback struct is valid (no logger: nothing is logged).
        let callbacks: fmi_sys::fmi2::fmi2CallbackFunctions = unsafe { std::mem::zeroed() };
        let mut inst = Instance::for_interface(interface, c"t".into(), "{g}", &callbacks, false);
        inst.enter_initialization();
        inst.exit_initialization().unwrap();
        inst
    }

    #[test]
    fn a_model_exchange_instance_runs_through_its_phases_on_the_table_rows() {
        let mut inst = instance(Interface::ModelExchange);
        assert_eq!(
            inst.phase(),
            Phase::EventMode,
            "initialisation ends in Event Mode"
        );
        assert_eq!(inst.new_discrete_states().unwrap(), EventUpdate::default());
        inst.enter_continuous_time_mode();
        assert!(inst.check_phase(Call::DoStep, "fmi2DoStep").is_err());
        inst.set_real(0, 3.0).unwrap();
        inst.set_time(0.25).unwrap();
        inst.set_continuous_states(&[0.75]).unwrap();
        let (mut x, mut dx, mut z, mut nominal) = ([0.0], [0.0], [0.0], [0.0]);
        inst.continuous_states(&mut x).unwrap();
        inst.derivatives(&mut dx).unwrap();
        inst.event_indicators(&mut z).unwrap();
        inst.nominals(&mut nominal).unwrap();
        assert_eq!((x, dx, z, nominal), ([0.75], [3.0], [0.25], [1.0]));
        let mut jacobian = [0.0];
        inst.directional_derivative(&[4], &[0], &[1.0], &mut jacobian)
            .unwrap();
        assert!(
            (jacobian[0] - 1.0).abs() < 1e-9,
            "d der(s) / dx = {jacobian:?}"
        );
        let e = inst.derivatives(&mut [0.0; 2]).unwrap_err();
        assert!(
            e.message.contains("has 1 continuous states"),
            "{}",
            e.message
        );
        let e = inst.set_continuous_states(&[f64::NAN]).unwrap_err();
        assert!(e.message.contains("state 0 (s)"), "{}", e.message);
        assert!(!inst.completed_integrator_step());
        inst.set_continuous_states(&[1.0]).unwrap();
        assert!(
            inst.completed_integrator_step(),
            "an indicator at zero calls for an event"
        );
        inst.enter_event_mode();
        assert!(inst.check_phase(Call::SetContinuousStates, "f").is_err());
        let e = inst
            .check_phase(Call::GetStatus, "fmi2GetStatus")
            .unwrap_err();
        assert!(
            e.message.contains("is a co-simulation function"),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_co_simulation_instance_never_reaches_the_model_exchange_phases() {
        let inst = instance(Interface::CoSimulation);
        for call in [
            Call::EnterEventMode,
            Call::NewDiscreteStates,
            Call::EnterContinuousTimeMode,
            Call::CompletedIntegratorStep,
            Call::SetTime,
            Call::SetContinuousStates,
        ] {
            let e = inst.check_phase(call, "f").unwrap_err();
            assert!(
                e.message.contains(
                    "is a Model Exchange function; this instance was made for co-simulation"
                ),
                "{call:?}: {}",
                e.message
            );
        }
    }
}
