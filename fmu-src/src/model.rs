//! What a model tells the export layer: its identity, its variable table and its behaviour.
//!
//! The variable table is the one source of truth: value references, `fmi2Get*`/`fmi2Set*`
//! dispatch, the modelDescription and the HTML documentation are all derived from it.

use crate::state::{StateError, StateReader, StateWriter};

/// FMI 2.0 causality of a variable: the one enum of the exporter and the importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the user before initialisation; fixed afterwards.
    Parameter,
    /// Computed by the model from parameters during initialisation.
    CalculatedParameter,
    /// Set by the master at every communication point.
    Input,
    /// Computed by the model; read by the master.
    Output,
    /// Internal to the model, readable (also the standard's default when the attribute is
    /// absent).
    Local,
    /// The independent variable (time).
    Independent,
}

impl Causality {
    /// Every causality, in the standard's order.
    pub const ALL: [Causality; 6] = [
        Causality::Parameter,
        Causality::CalculatedParameter,
        Causality::Input,
        Causality::Output,
        Causality::Local,
        Causality::Independent,
    ];

    /// The attribute value used in modelDescription.xml.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }

    /// The causality an attribute value names.
    pub fn parse(text: &str) -> Option<Causality> {
        Causality::ALL.into_iter().find(|c| c.as_str() == text)
    }
}

/// FMI 2.0 variability; follows from the causality in this export layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialisation (parameters and calculated parameters).
    Fixed,
    /// Piecewise constant (integer and boolean inputs/outputs).
    Discrete,
    /// Varies continuously in time (real inputs and outputs).
    Continuous,
}

impl Variability {
    /// The attribute value used in modelDescription.xml.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// The typed accessors of one variable. `set` is `None` for outputs and calculated parameters.
pub enum Accessor<M> {
    /// A Real (f64) variable with its SI unit and optional bounds.
    Real {
        /// Name of the unit in [`crate::units::CATALOGUE`], or `None` for a dimensionless value.
        unit: Option<&'static str>,
        /// Preferred display unit (one of the unit's display units).
        display_unit: Option<&'static str>,
        /// Physical lower bound, if the physics has one.
        min: Option<f64>,
        /// Physical upper bound, if the physics has one.
        max: Option<f64>,
        /// Reads the value.
        get: fn(&M) -> f64,
        /// Writes the value (parameters and inputs only).
        set: Option<fn(&mut M, f64)>,
    },
    /// An Integer (i32) variable, possibly a choice among named values.
    Integer {
        /// Lower bound, if any.
        min: Option<i32>,
        /// Upper bound, if any.
        max: Option<i32>,
        /// For a choice: the values' names and descriptions, value 1 first (empty otherwise).
        /// A choice is an Integer rather than an FMI Enumeration because masters that industry
        /// runs (libcosim, Ecos) ignore Enumeration variables, and a setting they cannot set is
        /// no setting; its values are listed in its description and the FMU's documentation.
        choices: &'static [(&'static str, &'static str)],
        /// Reads the value.
        get: fn(&M) -> i32,
        /// Writes the value (parameters and inputs only).
        set: Option<fn(&mut M, i32)>,
    },
    /// A Boolean variable.
    Boolean {
        /// Reads the value.
        get: fn(&M) -> bool,
        /// Writes the value (parameters and inputs only).
        set: Option<fn(&mut M, bool)>,
    },
}

impl<M> Clone for Accessor<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Accessor<M> {}

/// The FMI base type of a variable, for type checks on `fmi2Get*`/`fmi2Set*`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseType {
    /// fmi2Real
    Real,
    /// fmi2Integer
    Integer,
    /// fmi2Boolean
    Boolean,
    /// fmi2String (no model here has one; kept so the type check can name it)
    String,
}

impl BaseType {
    /// The element name used in modelDescription.xml and in error messages.
    pub fn as_str(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }

    /// The FMI 3.0 type of the same values (`Float64`, `Int32`, `Boolean`, `String`).
    pub fn as_str3(self) -> &'static str {
        match self {
            BaseType::Real => "Float64",
            BaseType::Integer => "Int32",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }
}

/// What a Real row is to an integrator outside the model (Model Exchange); most rows are
/// [`Role::Plain`].
pub enum Role<M> {
    /// A value of the model, no more.
    Plain,
    /// A continuous state: the states are the table's state rows in order, each followed in
    /// order by its [`Role::Derivative`] row.
    State {
        /// Writes the state (fmi2SetContinuousStates), leaving the friction mode and any other
        /// discrete state as they are.
        set: fn(&mut M, f64),
        /// Its physical scale, in the variable's unit: what the integrator's absolute tolerance
        /// is relative to.
        nominal: f64,
    },
    /// The time derivative of the state row named.
    Derivative(&'static str),
    /// An event indicator: positive while the model's discrete state (a friction mode) holds;
    /// the state must change where it crosses zero.
    EventIndicator,
}

impl<M> Clone for Role<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Role<M> {}

/// One row of the variable table. Its value reference is its index in the table.
pub struct Variable<M> {
    /// Structured name (`amp.gain`, `omega_meas`).
    pub name: &'static str,
    /// What the variable is, with its unit in words.
    pub description: &'static str,
    /// Causality; the variability and `initial` attribute follow from it and the type.
    pub causality: Causality,
    /// Typed accessors and bounds.
    pub accessor: Accessor<M>,
    /// For an output: the inputs it depends on directly (no state in between).
    pub direct_inputs: &'static [&'static str],
    /// What the row is to an external integrator.
    pub role: Role<M>,
}

impl<M> Clone for Variable<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Variable<M> {}

impl<M> Variable<M> {
    /// A Real variable with no unit, bounds or setter yet.
    pub const fn real(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        get: fn(&M) -> f64,
    ) -> Self {
        Self {
            name,
            description,
            causality,
            accessor: Accessor::Real {
                unit: None,
                display_unit: None,
                min: None,
                max: None,
                get,
                set: None,
            },
            direct_inputs: &[],
            role: Role::Plain,
        }
    }

    /// An Integer variable with no bounds or setter yet.
    pub const fn integer(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        get: fn(&M) -> i32,
    ) -> Self {
        Self {
            name,
            description,
            causality,
            accessor: Accessor::Integer {
                min: None,
                max: None,
                choices: &[],
                get,
                set: None,
            },
            direct_inputs: &[],
            role: Role::Plain,
        }
    }

    /// An Integer choosing among `choices` (name and description, value 1 first).
    pub const fn choice(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        choices: &'static [(&'static str, &'static str)],
        get: fn(&M) -> i32,
    ) -> Self {
        Self {
            name,
            description,
            causality,
            accessor: Accessor::Integer {
                min: Some(1),
                max: Some(choices.len() as i32),
                choices,
                get,
                set: None,
            },
            direct_inputs: &[],
            role: Role::Plain,
        }
    }

    /// A Boolean variable with no setter yet.
    pub const fn boolean(
        name: &'static str,
        causality: Causality,
        description: &'static str,
        get: fn(&M) -> bool,
    ) -> Self {
        Self {
            name,
            description,
            causality,
            accessor: Accessor::Boolean { get, set: None },
            direct_inputs: &[],
            role: Role::Plain,
        }
    }

    /// Give a Real variable its SI unit and display unit.
    pub const fn unit(mut self, unit: &'static str, display: Option<&'static str>) -> Self {
        if let Accessor::Real {
            unit: ref mut u,
            display_unit: ref mut d,
            ..
        } = self.accessor
        {
            *u = Some(unit);
            *d = display;
        }
        self
    }

    /// Give a Real variable its SI unit and display unit, either possibly absent (a declared
    /// parameter's).
    pub const fn units(
        mut self,
        unit: Option<&'static str>,
        display: Option<&'static str>,
    ) -> Self {
        if let Accessor::Real {
            unit: ref mut u,
            display_unit: ref mut d,
            ..
        } = self.accessor
        {
            *u = unit;
            *d = display;
        }
        self
    }

    /// Bound a Real variable where bounds are given; an Integer one to the whole numbers
    /// within them (a declared parameter's). An absent bound leaves the row's own (a choice's).
    pub const fn bounds(mut self, lo: Option<f64>, hi: Option<f64>) -> Self {
        match self.accessor {
            Accessor::Real {
                ref mut min,
                ref mut max,
                ..
            } => {
                *min = or(lo, *min);
                *max = or(hi, *max);
            }
            Accessor::Integer {
                ref mut min,
                ref mut max,
                ..
            } => {
                *min = or(whole(lo), *min);
                *max = or(whole(hi), *max);
            }
            Accessor::Boolean { .. } => {}
        }
        self
    }

    /// Bound a Real variable from below.
    pub const fn min(mut self, value: f64) -> Self {
        if let Accessor::Real { ref mut min, .. } = self.accessor {
            *min = Some(value);
        }
        self
    }

    /// Bound a Real variable from above.
    pub const fn max(mut self, value: f64) -> Self {
        if let Accessor::Real { ref mut max, .. } = self.accessor {
            *max = Some(value);
        }
        self
    }

    /// Bound an Integer variable.
    pub const fn int_range(mut self, lo: i32, hi: i32) -> Self {
        if let Accessor::Integer {
            ref mut min,
            ref mut max,
            ..
        } = self.accessor
        {
            *min = Some(lo);
            *max = Some(hi);
        }
        self
    }

    /// Make a Real parameter or input writable.
    pub const fn set_real(mut self, setter: fn(&mut M, f64)) -> Self {
        if let Accessor::Real { ref mut set, .. } = self.accessor {
            *set = Some(setter);
        }
        self
    }

    /// Make an Integer parameter or input writable.
    pub const fn set_integer(mut self, setter: fn(&mut M, i32)) -> Self {
        if let Accessor::Integer { ref mut set, .. } = self.accessor {
            *set = Some(setter);
        }
        self
    }

    /// Make a Boolean parameter or input writable.
    pub const fn set_boolean(mut self, setter: fn(&mut M, bool)) -> Self {
        if let Accessor::Boolean { ref mut set, .. } = self.accessor {
            *set = Some(setter);
        }
        self
    }

    /// Declare the inputs an output depends on directly.
    pub const fn depends_on(mut self, inputs: &'static [&'static str]) -> Self {
        self.direct_inputs = inputs;
        self
    }

    /// Make a local Real row a continuous state of physical scale `nominal`, written by `set`.
    pub const fn state(mut self, nominal: f64, set: fn(&mut M, f64)) -> Self {
        self.role = Role::State { set, nominal };
        self
    }

    /// Make a local Real row the time derivative of the state row `state`.
    pub const fn derivative_of(mut self, state: &'static str) -> Self {
        self.role = Role::Derivative(state);
        self
    }

    /// Make a local Real row an event indicator.
    pub const fn event_indicator(mut self) -> Self {
        self.role = Role::EventIndicator;
        self
    }
}

impl<M> Variable<M> {
    /// The FMI base type.
    pub fn base_type(&self) -> BaseType {
        match self.accessor {
            Accessor::Real { .. } => BaseType::Real,
            Accessor::Integer { .. } => BaseType::Integer,
            Accessor::Boolean { .. } => BaseType::Boolean,
        }
    }

    /// The description as modelDescription.xml and the documentation give it: a choice's
    /// values are listed after it ("Control law: 1 = classical, 2 = ...").
    pub fn full_description(&self) -> String {
        match self.accessor {
            Accessor::Integer { choices, .. } if !choices.is_empty() => {
                let values: Vec<String> = choices
                    .iter()
                    .enumerate()
                    .map(|(k, (name, _))| format!("{} = {name}", k + 1))
                    .collect();
                format!("{}: {}", self.description, values.join(", "))
            }
            _ => self.description.to_string(),
        }
    }

    /// The variability implied by causality and type.
    pub fn variability(&self) -> Variability {
        match (self.causality, self.base_type()) {
            (Causality::Parameter | Causality::CalculatedParameter, _) => Variability::Fixed,
            (Causality::Independent, _) => Variability::Continuous,
            (_, BaseType::Real) => Variability::Continuous,
            _ => Variability::Discrete,
        }
    }
}

/// `given` if there is one, else `otherwise`.
const fn or<T: Copy>(given: Option<T>, otherwise: Option<T>) -> Option<T> {
    match given {
        Some(_) => given,
        None => otherwise,
    }
}

/// A bound as a whole number (one beyond the range of `i32` saturates).
const fn whole(bound: Option<f64>) -> Option<i32> {
    match bound {
        Some(x) => Some(x as i32),
        None => None,
    }
}

/// One parameter row of a variable table from a parameter declared elsewhere, by its kind:
/// `Real`, `Integer`, `Boolean`, `Choice(VALUES)` (an Integer numbering `VALUES` from 1, the
/// field any type with `Into<i32>` and `TryFrom<i32>`) or
/// `Flag` (an on/off field published as an Integer 0 or 1). The row reads the field through
/// `get` and writes it through `set`, both given as the field's place.
#[macro_export]
macro_rules! parameter_variable {
    ($kind:ident $(($values:expr))?, $name:expr, $doc:expr, unit: $unit:expr, display: $display:expr,
     min: $min:expr, max: $max:expr, get: |$m:ident: &$model:ty| $place:expr, set: |$n:ident| $place_mut:expr) => {
        $crate::parameter_variable!(@$kind $(($values))?, $name, $doc, |$m: &$model| $place, |$n: &mut $model| $place_mut)
            .units($unit, $display)
            .bounds($min, $max)
    };
    (@Real, $name:expr, $doc:expr, |$m:ident: &$model:ty| $place:expr, |$n:ident: &mut $model2:ty| $place_mut:expr) => {
        $crate::Variable::real($name, $crate::Causality::Parameter, $doc, |$m: &$model| $place)
            .set_real(|$n: &mut $model2, v| $place_mut = v)
    };
    (@Integer, $name:expr, $doc:expr, |$m:ident: &$model:ty| $place:expr, |$n:ident: &mut $model2:ty| $place_mut:expr) => {
        $crate::Variable::integer($name, $crate::Causality::Parameter, $doc, |$m: &$model| $place)
            .set_integer(|$n: &mut $model2, v| $place_mut = v)
    };
    (@Boolean, $name:expr, $doc:expr, |$m:ident: &$model:ty| $place:expr, |$n:ident: &mut $model2:ty| $place_mut:expr) => {
        $crate::Variable::boolean($name, $crate::Causality::Parameter, $doc, |$m: &$model| $place)
            .set_boolean(|$n: &mut $model2, v| $place_mut = v)
    };
    (@Choice($values:expr), $name:expr, $doc:expr, |$m:ident: &$model:ty| $place:expr, |$n:ident: &mut $model2:ty| $place_mut:expr) => {
        $crate::Variable::choice($name, $crate::Causality::Parameter, $doc, $values, |$m: &$model| $place.into())
            .set_integer(|$n: &mut $model2, v| $place_mut = v.try_into().expect("range checked"))
    };
    (@Flag, $name:expr, $doc:expr, |$m:ident: &$model:ty| $place:expr, |$n:ident: &mut $model2:ty| $place_mut:expr) => {
        $crate::Variable::integer($name, $crate::Causality::Parameter, $doc, |$m: &$model| $place as i32)
            .int_range(0, 1)
            .set_integer(|$n: &mut $model2, v| $place_mut = v != 0)
    };
}

/// A variable table of `N` rows from its parts in order, at compile time (a part may be rows
/// generated from a declaration elsewhere); fails to compile when the parts hold other than `N`.
pub const fn table<M, const N: usize>(parts: &[&[Variable<M>]]) -> [Variable<M>; N] {
    let mut first = 0;
    while parts[first].is_empty() {
        first += 1;
    }
    let mut out = [parts[first][0]; N];
    let (mut part, mut k) = (0, 0);
    while part < parts.len() {
        let mut i = 0;
        while i < parts[part].len() {
            out[k] = parts[part][i];
            (i, k) = (i + 1, k + 1);
        }
        part += 1;
    }
    assert!(
        k == N,
        "the parts hold another number of rows than the table"
    );
    out
}

/// The rows present among `rows` (a declaration's rows of which a model has only some), in
/// order; `N` must be their number (see [`count_present`]).
pub const fn present<M, const N: usize>(rows: &[Option<Variable<M>>]) -> [Variable<M>; N] {
    let mut first = 0;
    while rows[first].is_none() {
        first += 1;
    }
    let Some(placeholder) = rows[first] else {
        unreachable!()
    };
    let mut out = [placeholder; N];
    let (mut i, mut k) = (0, 0);
    while i < rows.len() {
        if let Some(row) = rows[i] {
            out[k] = row;
            k += 1;
        }
        i += 1;
    }
    assert!(k == N, "another number of rows present than the table");
    out
}

/// How many of `rows` are present.
pub const fn count_present<M>(rows: &[Option<Variable<M>>]) -> usize {
    let (mut i, mut k) = (0, 0);
    while i < rows.len() {
        k += rows[i].is_some() as usize;
        i += 1;
    }
    k
}

/// Fixed facts about a model, used for the modelDescription and the documentation.
pub struct ModelInfo {
    /// `modelName` and title of the documentation.
    pub model_name: &'static str,
    /// `modelIdentifier`: the name of the shared library inside the FMU.
    pub model_identifier: &'static str,
    /// One-paragraph description.
    pub description: &'static str,
    /// Model version string.
    pub version: &'static str,
    /// Author or organisation.
    pub author: &'static str,
    /// `DefaultExperiment`: start time, stop time, tolerance and step size (s).
    pub default_experiment: DefaultExperiment,
    /// Longer HTML fragment describing the physics and limits, for documentation/index.html.
    pub documentation_html: &'static str,
    /// Version of the model's serialized state (what [`FmuModel::write_state`] and the
    /// settable variables write); bump it when that changes shape, and an older state is
    /// refused by name instead of misread.
    pub state_version: u16,
    /// Whether the model also runs under an external integrator (FMI Model Exchange): its
    /// state, derivative and event-indicator rows and [`FmuModel::event_update`] define it.
    pub model_exchange: bool,
    /// Whether a co-simulation step can stop at the model's first event inside it
    /// ([`FmuModel::step_to_event`]): FMI 3.0's early return (`mightReturnEarlyFromDoStep`).
    pub early_return: bool,
}

/// What an event (fmi2NewDiscreteStates) did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// Whether a continuous state was reinitialised (the integrator must restart).
    pub states_changed: bool,
    /// The next instant at which the model must be given an event, if any (s).
    pub next_event_time: Option<f64>,
}

/// The `DefaultExperiment` element.
#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    /// Start time (s).
    pub start_time: f64,
    /// Stop time (s).
    pub stop_time: f64,
    /// Relative tolerance (dimensionless).
    pub tolerance: f64,
    /// Suggested communication step size (s).
    pub step_size: f64,
}

/// A model the export layer can wrap as an FMI 2.0 co-simulation slave.
///
/// Implementors hold only plain data; the export layer clones them for `fmi2GetFMUstate`
/// and serialises them through [`FmuModel::write_state`].
pub trait FmuModel: Clone + Send + 'static {
    /// Identity and documentation.
    fn info() -> &'static ModelInfo;

    /// The variable table; a variable's value reference is its index.
    fn variables() -> &'static [Variable<Self>];

    /// A model with every parameter and input at its start value.
    fn new() -> Self;

    /// Called at `fmi2ExitInitializationMode`: check parameters and prepare for stepping.
    /// An error names the offending parameter and value.
    fn initialize(&mut self) -> Result<(), String>;

    /// Advance the model from `time` by `step` seconds (`step` > 0, inputs held constant).
    /// Must not allocate.
    fn do_step(&mut self, time: f64, step: f64) -> Result<(), String>;

    /// Advance as [`FmuModel::do_step`], but stop right after the first event inside the step
    /// (an FMI 3.0 co-simulation step that may return early); returns the time advanced (s),
    /// `step` when no event fell inside. Only called when [`ModelInfo::early_return`] says so;
    /// the default never stops early. Must not allocate.
    fn step_to_event(&mut self, time: f64, step: f64) -> Result<f64, String> {
        self.do_step(time, step).map(|_| step)
    }

    /// Bring what the getters read up to date with the inputs, parameters and state (the
    /// Reference FMUs' `calculateValues`). The export layer calls it before the first read after
    /// anything changed (a dirty flag), so a master reading many outputs evaluates the model
    /// once. The default does nothing, for models whose getters read stored values.
    fn update_outputs(&mut self) {}

    /// Called at `fmi2ExitInitializationMode` of a Model Exchange instance, after
    /// [`FmuModel::initialize`]: refuse what has no continuous-time form (the error names the
    /// parameter) and prepare for an external integrator.
    fn start_continuous_time(&mut self) -> Result<(), String> {
        Ok(())
    }

    /// An event at `time` (s), of an external integrator (fmi2NewDiscreteStates): change the
    /// discrete state (the friction mode, a sample) as the state and inputs now call for.
    fn event_update(&mut self, _time: f64) -> Result<EventUpdate, String> {
        Ok(EventUpdate::default())
    }

    /// Write the internal state needed to restore this model exactly. Parameters and inputs
    /// are written by the export layer through the variable table before this is called.
    fn write_state(&self, out: &mut StateWriter);

    /// Restore what [`FmuModel::write_state`] wrote (parameters and inputs are already set).
    fn read_state(&mut self, input: &mut StateReader<'_>) -> Result<(), StateError>;
}

/// The value reference of the independent variable, time (s), in the FMI 3.0 modelDescription,
/// which must declare one: the reference after the table's last row (FMI 2.0 declares none).
pub fn time_reference<M: FmuModel>() -> u32 {
    M::variables().len() as u32
}

/// Set the parameter or input `name` of `model` through the variable table, as a master's
/// `fmi2SetReal`/`fmi2SetInteger`/`fmi2SetBoolean` would (an Integer takes a whole number, a
/// Boolean 0 or 1), for importers that run the model's code in-process; bounds are left to
/// the model's `initialize`. Errors name the variable.
pub fn set_by_name<M: FmuModel>(model: &mut M, name: &str, value: f64) -> Result<(), String> {
    let var = M::variables()
        .iter()
        .find(|v| v.name == name)
        .ok_or_else(|| format!("{}: no variable {name:?}", M::info().model_name))?;
    let whole = |what: &str| {
        (value.fract() == 0.0 && value.abs() <= i32::MAX as f64)
            .then_some(value as i32)
            .ok_or_else(|| format!("{name} = {value}: {what}"))
    };
    match &var.accessor {
        Accessor::Real { set: Some(set), .. } if value.is_finite() => set(model, value),
        Accessor::Integer { set: Some(set), .. } => set(model, whole("not an Integer")?),
        Accessor::Boolean { set: Some(set), .. } if value == 0.0 || value == 1.0 => {
            set(model, value == 1.0)
        }
        Accessor::Real { set: Some(_), .. } => {
            return Err(format!("{name} = {value} is not a finite number"))
        }
        Accessor::Boolean { set: Some(_), .. } => {
            return Err(format!("{name} = {value}: a Boolean is 0 or 1"))
        }
        _ => return Err(format!("{name} is not a parameter or an input")),
    }
    Ok(())
}
