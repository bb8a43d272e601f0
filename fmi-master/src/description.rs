//! What a master needs of a modelDescription.xml: the identity, the co-simulation capabilities,
//! the log categories and the variables, with typed value references resolved by name.

use std::collections::HashMap;

use quick_xml::events::{BytesStart, Event};

use crate::error::Error;
use fmu_src::FmiVersion;

/// The declared type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `<Real>`: fmi2GetReal / fmi2SetReal.
    Real,
    /// `<Integer>`: fmi2GetInteger / fmi2SetInteger.
    Integer,
    /// `<Enumeration>`: an Integer on the C side.
    Enumeration,
    /// `<Boolean>`: fmi2GetBoolean / fmi2SetBoolean.
    Boolean,
    /// `<String>`: fmi2GetString / fmi2SetString.
    String,
}

impl Kind {
    /// The element name in modelDescription.xml.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Enumeration => "Enumeration",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }

    /// The name with its article, for messages ("an Integer").
    pub fn with_article(self) -> &'static str {
        match self {
            Kind::Real => "a Real",
            Kind::Integer => "an Integer",
            Kind::Enumeration => "an Enumeration",
            Kind::Boolean => "a Boolean",
            Kind::String => "a String",
        }
    }

    /// The kind of FMI 2.0's type element `name`.
    fn from_element(name: &str) -> Option<Kind> {
        [
            Kind::Real,
            Kind::Integer,
            Kind::Enumeration,
            Kind::Boolean,
            Kind::String,
        ]
        .into_iter()
        .find(|k| k.as_str() == name)
    }

    /// The kind of FMI 3.0's variable element `name`, for the types this master reads (an
    /// Enumeration is an Int64 on the C side in FMI 3.0, an Integer one an Int32).
    fn from_element3(name: &str) -> Option<Kind> {
        match name {
            "Float64" => Some(Kind::Real),
            "Int32" => Some(Kind::Integer),
            "Enumeration" => Some(Kind::Enumeration),
            "Boolean" => Some(Kind::Boolean),
            "String" => Some(Kind::String),
            _ => None,
        }
    }
}

/// FMI 3.0's variable elements of the types this master does not read.
const UNREAD3: &[&str] = &[
    "Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64", "Binary", "Clock",
];

/// Causality: the export layer's own enum, one for both sides.
pub use fmu_src::Causality;

/// One `<ScalarVariable>` (FMI 2.0) or scalar variable element (FMI 3.0).
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// Its name (`amp.gain`, `omega_meas`).
    pub name: String,
    /// Its value reference.
    pub value_reference: u32,
    /// Its declared type.
    pub kind: Kind,
    /// Its causality (`local` when the attribute is absent, as the standard says).
    pub causality: Causality,
    /// Its description, empty when absent.
    pub description: String,
    /// Its variability as written (`continuous` when absent, as the standard says).
    pub variability: String,
    /// Its `initial` as written, `None` when absent.
    pub initial: Option<String>,
    /// Its type element's `start` value as written, `None` when absent.
    pub start: Option<String>,
    /// For a Real that is a state derivative: the index (from 1) of the state, `derivative`
    /// (FMI 3.0 names the state by value reference: the index is that variable's).
    pub derivative: Option<usize>,
    /// Its other names (FMI 3.0's `<Alias>` elements), each found by [`ModelDescription::variable`].
    pub aliases: Vec<String>,
    /// Its line in modelDescription.xml, for messages.
    pub line: usize,
}

/// A Real variable's value reference, checked to be a Real when it was resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(transparent)]
pub struct RealRef(pub(crate) u32);

/// An Integer or Enumeration variable's value reference, checked when it was resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct IntegerRef {
    pub(crate) vr: u32,
    /// An FMI 3.0 Enumeration: read and written as an Int64.
    pub(crate) int64: bool,
}

/// A Boolean variable's value reference, checked when it was resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(transparent)]
pub struct BooleanRef(pub(crate) u32);

/// A String variable's value reference, checked when it was resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(transparent)]
pub struct StringRef(pub(crate) u32);

/// A value of any type, for a variable whose type is known only at run time (a parameter named
/// on the command line, every output of an FMU).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// For a Real.
    Real(f64),
    /// For an Integer or an Enumeration.
    Integer(i32),
    /// For a Boolean.
    Boolean(bool),
    /// For a String.
    String(String),
}

impl ScalarVariable {
    /// `number` as a value of this variable's type: any number for a Real, a whole number for an
    /// Integer or Enumeration, 0 or 1 for a Boolean.
    pub fn value_of(&self, number: f64) -> Result<Value, Error> {
        let refuse = || Error::BadValue {
            name: self.name.clone(),
            kind: self.kind,
            value: number,
        };
        match self.kind {
            Kind::Real => Ok(Value::Real(number)),
            Kind::Integer | Kind::Enumeration => {
                let whole = number.round();
                if whole != number || whole.abs() > i32::MAX as f64 {
                    return Err(refuse());
                }
                Ok(Value::Integer(whole as i32))
            }
            Kind::Boolean if number == 0.0 || number == 1.0 => Ok(Value::Boolean(number == 1.0)),
            Kind::Boolean | Kind::String => Err(refuse()),
        }
    }
}

/// The parts of a modelDescription.xml a co-simulation master uses.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    /// `fmiVersion`: 2.0 or 3.0.
    pub version: FmiVersion,
    /// `modelName`.
    pub model_name: String,
    /// `guid` (FMI 2.0) or `instantiationToken` (FMI 3.0), passed to the instantiate function.
    pub guid: String,
    /// `<CoSimulation modelIdentifier>`: the shared library's name (`<ModelExchange>`'s for an
    /// FMU with that interface alone).
    pub model_identifier: String,
    /// Whether the FMU has `<CoSimulation>` (without it, only Model Exchange instances run).
    pub co_simulation: bool,
    /// `<ModelExchange>`, when the FMU has that interface too.
    pub model_exchange: Option<ModelExchange>,
    /// `numberOfEventIndicators` (FMI 2.0), the `<EventIndicator>` elements (FMI 3.0).
    pub event_indicators: usize,
    /// `canGetAndSetFMUstate` (`canGetAndSetFMUState` in FMI 3.0).
    pub can_get_and_set_state: bool,
    /// `<CoSimulation needsExecutionTool>`: the FMU needs a tool present on the host (a
    /// pythonfmu FMU: Python's shared library and packages).
    pub needs_execution_tool: bool,
    /// `canSerializeFMUstate` (`canSerializeFMUState`).
    pub can_serialize_state: bool,
    /// The `<LogCategories>` names.
    pub log_categories: Vec<String>,
    /// Every variable, in file order.
    pub variables: Vec<ScalarVariable>,
    /// `<ModelStructure>`: the indices (from 1) listed as outputs, derivatives and initial
    /// unknowns, with their lines.
    pub structure: Structure,
    by_name: HashMap<String, usize>,
}

/// What `<ModelExchange>` says.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelExchange {
    /// `modelIdentifier`: the shared library's name for this interface.
    pub model_identifier: String,
    /// Whether the completed-integrator-step function must be called
    /// (`completedIntegratorStepNotNeeded` false or absent in FMI 2.0,
    /// `needsCompletedIntegratorStep` true in FMI 3.0).
    pub needs_completed_integrator_step: bool,
}

/// The indices (from 1, into the variables) a `<ModelStructure>` lists, each with its line (FMI
/// 3.0 lists value references: these are the indices of their variables).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Structure {
    /// `<Outputs>`.
    pub outputs: Vec<(usize, usize)>,
    /// `<Derivatives>`.
    pub derivatives: Vec<(usize, usize)>,
    /// `<InitialUnknowns>`.
    pub initial_unknowns: Vec<(usize, usize)>,
}

impl ModelDescription {
    /// What breaks the standard's rules, as fmpy's `validate_model_description` checks them
    /// (unique names, one start value per alias set, causality/variability/initial,
    /// start values, ModelStructure against the variables); empty when valid.
    pub fn problems(&self) -> Vec<String> {
        crate::validate::problems(self)
    }
}

pub use fmu_src::structure::attribute;

/// The state flags' attribute names in FMI 2.0 (get and set, serialize).
const STATE_FLAGS_2: [&str; 2] = ["canGetAndSetFMUstate", "canSerializeFMUstate"];
/// FMI 3.0's spelling of them.
const STATE_FLAGS_3: [&str; 2] = ["canGetAndSetFMUState", "canSerializeFMUState"];

/// A model description as far as it is read, with what its checks need at the end.
struct Reading {
    md: ModelDescription,
    version: Option<String>,
    guid: Option<String>,
    /// `<ModelExchange>`'s capability flags (`canGetAndSetFMUstate`, `canSerializeFMUstate`,
    /// `needsExecutionTool`), the FMU's when it has no `<CoSimulation>`.
    model_exchange_flags: [bool; 3],
    /// The ScalarVariable whose type element comes next (FMI 2.0).
    current: Option<ScalarVariable>,
    /// The ModelStructure section whose Unknowns come next (FMI 2.0).
    section: Option<String>,
    /// Inside `<ModelVariables>`.
    in_variables: bool,
    /// FMI 3.0's ModelStructure entries (element, value reference, line) and its derivatives'
    /// `derivative` value references, resolved to indices once every variable is read.
    by_reference: Vec<(String, u32, usize)>,
}

impl Reading {
    /// Take in the element `e` that starts at line `at`.
    fn start(&mut self, e: &BytesStart, at: usize) -> Result<(), String> {
        let element = e.name().as_ref().to_string();
        if element == "fmiModelDescription" {
            self.version = attribute(e, "fmiVersion");
        }
        match self.version.as_deref() {
            Some("3.0") => self.start3(e, &element, at),
            _ => self.start2(e, &element, at),
        }
    }

    /// [`Reading::start`] for FMI 2.0.
    /// `<ModelExchange>` or `<CoSimulation>` (`element`), alike in both versions but for the
    /// spelling of the state flags (`state_flags`: get-and-set, serialize) and how the
    /// completed-integrator-step flag is put (`needs_completed_integrator_step`, read by the
    /// caller).
    fn interface(
        &mut self,
        e: &BytesStart,
        element: &str,
        state_flags: [&str; 2],
        needs_completed_integrator_step: bool,
    ) -> Result<(), String> {
        let flag = |key: &str| attribute(e, key).is_some_and(|v| v == "true");
        let model_identifier = attribute(e, "modelIdentifier")
            .ok_or_else(|| format!("<{element}> has no modelIdentifier"))?;
        let flags = [
            flag(state_flags[0]),
            flag(state_flags[1]),
            flag("needsExecutionTool"),
        ];
        let md = &mut self.md;
        if element == "ModelExchange" {
            md.model_exchange = Some(ModelExchange {
                model_identifier,
                needs_completed_integrator_step,
            });
            self.model_exchange_flags = flags;
        } else {
            md.co_simulation = true;
            md.model_identifier = model_identifier;
            [
                md.can_get_and_set_state,
                md.can_serialize_state,
                md.needs_execution_tool,
            ] = flags;
        }
        Ok(())
    }

    fn start2(&mut self, e: &BytesStart, element: &str, at: usize) -> Result<(), String> {
        let attr = |key: &str| attribute(e, key);
        let flag = |key: &str| attr(key).is_some_and(|v| v == "true");
        let md = &mut self.md;
        match element {
            "fmiModelDescription" => {
                self.guid = attr("guid");
                md.model_name = attr("modelName").unwrap_or_default();
                md.event_indicators = match attr("numberOfEventIndicators") {
                    Some(n) => n.parse().map_err(|_| {
                        format!("line {at}: numberOfEventIndicators=\"{n}\" is not a count")
                    })?,
                    None => 0,
                };
            }
            "ModelExchange" | "CoSimulation" => self.interface(
                e,
                element,
                STATE_FLAGS_2,
                !flag("completedIntegratorStepNotNeeded"),
            )?,
            "Category" => md.log_categories.extend(attr("name")),
            "ScalarVariable" => self.current = Some(variable(e, at, "continuous")?),
            "Outputs" | "Derivatives" | "InitialUnknowns" => {
                self.section = Some(element.to_string())
            }
            "Unknown" => {
                let index = attr("index")
                    .and_then(|i| i.parse().ok())
                    .ok_or_else(|| format!("line {at}: an Unknown without a valid index"))?;
                match self.section.as_deref() {
                    Some("Outputs") => md.structure.outputs.push((index, at)),
                    Some("Derivatives") => md.structure.derivatives.push((index, at)),
                    Some("InitialUnknowns") => md.structure.initial_unknowns.push((index, at)),
                    _ => {}
                }
            }
            kind => {
                if let (Some(kind), Some(mut variable)) =
                    (Kind::from_element(kind), self.current.take())
                {
                    variable.kind = kind;
                    variable.start = attr("start");
                    variable.derivative = attr("derivative").and_then(|d| d.parse().ok());
                    md.add(variable);
                }
            }
        }
        Ok(())
    }

    /// [`Reading::start`] for FMI 3.0: typed variable elements, String start values as
    /// `<Start>` children, a ModelStructure by value reference.
    fn start3(&mut self, e: &BytesStart, element: &str, at: usize) -> Result<(), String> {
        let attr = |key: &str| attribute(e, key);
        let flag = |key: &str| attr(key).is_some_and(|v| v == "true");
        let md = &mut self.md;
        match element {
            "fmiModelDescription" => {
                self.guid = attr("instantiationToken");
                md.model_name = attr("modelName").unwrap_or_default();
            }
            "ModelExchange" | "CoSimulation" => self.interface(
                e,
                element,
                STATE_FLAGS_3,
                flag("needsCompletedIntegratorStep"),
            )?,
            "Category" => md.log_categories.extend(attr("name")),
            "ModelVariables" => self.in_variables = true,
            "Output" | "ContinuousStateDerivative" | "InitialUnknown" | "EventIndicator" => {
                let vr = attr("valueReference")
                    .and_then(|v| v.parse().ok())
                    .ok_or_else(|| {
                        format!("line {at}: <{element}> without a valid valueReference")
                    })?;
                self.by_reference.push((element.to_string(), vr, at));
            }
            _ if !self.in_variables => {}
            "Dimension" => {
                let name = md.variables.last().map_or("", |v| v.name.as_str());
                return Err(format!(
                    "line {at}: variable {name:?} is an array: this master reads scalar variables"
                ));
            }
            "Start" => {
                if let Some(v) = md.variables.last_mut() {
                    v.start = attr("value");
                }
            }
            "Alias" => {
                let name =
                    attr("name").ok_or_else(|| format!("line {at}: an Alias has no name"))?;
                let index = md
                    .variables
                    .len()
                    .checked_sub(1)
                    .ok_or_else(|| format!("line {at}: an Alias outside a variable"))?;
                md.by_name.entry(name.clone()).or_insert(index);
                md.variables[index].aliases.push(name);
            }
            kind => {
                if let Some(kind) = Kind::from_element3(kind) {
                    let continuous = if kind == Kind::Real {
                        "continuous"
                    } else {
                        "discrete"
                    };
                    let mut variable = variable(e, at, continuous)?;
                    variable.kind = kind;
                    variable.start = attr("start");
                    if let Some(state) = attr("derivative") {
                        let vr = state.parse().map_err(|_| {
                            format!("line {at}: derivative=\"{state}\" is not a value reference")
                        })?;
                        self.by_reference.push(("derivative".into(), vr, at));
                        variable.derivative = Some(0);
                    }
                    md.add(variable);
                } else if UNREAD3.contains(&kind) {
                    let name = attr("name").unwrap_or_default();
                    return Err(format!(
                        "line {at}: variable {name:?} is a{} {kind}: this master reads Float64, Int32, Enumeration, Boolean and String variables",
                        if kind.starts_with(['I', 'U']) { "n" } else { "" }
                    ));
                }
            }
        }
        Ok(())
    }

    /// An element ended.
    fn end(&mut self, name: &str) {
        if self.section.as_deref() == Some(name) {
            self.section = None;
        }
        if name == "ModelVariables" {
            self.in_variables = false;
        }
    }

    /// The description read, if it is one of an FMI 2.0 or 3.0 FMU with an interface to run.
    fn finish(mut self) -> Result<ModelDescription, String> {
        self.md.version = match self.version.as_deref() {
            Some("2.0") => FmiVersion::V2,
            Some("3.0") => FmiVersion::V3,
            Some(v) => return Err(format!("fmiVersion {v:?}: only FMI 2.0 and 3.0 are read")),
            None => return Err("no fmiModelDescription element with an fmiVersion".into()),
        };
        let token = match self.md.version {
            FmiVersion::V2 => "guid",
            FmiVersion::V3 => "instantiationToken",
        };
        self.md.guid = self
            .guid
            .take()
            .ok_or_else(|| format!("fmiModelDescription has no {token}"))?;
        if !self.md.co_simulation {
            let Some(me) = &self.md.model_exchange else {
                return Err(
                    "neither <CoSimulation> nor <ModelExchange>: no interface to run".into(),
                );
            };
            self.md.model_identifier = me.model_identifier.clone();
            [
                self.md.can_get_and_set_state,
                self.md.can_serialize_state,
                self.md.needs_execution_tool,
            ] = self.model_exchange_flags;
        }
        self.resolve_references()?;
        Ok(self.md)
    }

    /// FMI 3.0's value references in the ModelStructure and in `derivative` as indices.
    fn resolve_references(&mut self) -> Result<(), String> {
        let md = &mut self.md;
        let index_of: HashMap<u32, usize> = md
            .variables
            .iter()
            .enumerate()
            .rev()
            .map(|(i, v)| (v.value_reference, i + 1))
            .collect();
        let mut derivatives = md.variables.iter_mut().filter(|v| v.derivative.is_some());
        for (element, vr, line) in &self.by_reference {
            let index = *index_of.get(vr).ok_or_else(|| {
                format!("line {line}: {element} names value reference {vr}, which no variable has")
            })?;
            let entry = (index, *line);
            match element.as_str() {
                "Output" => md.structure.outputs.push(entry),
                "ContinuousStateDerivative" => md.structure.derivatives.push(entry),
                "InitialUnknown" => md.structure.initial_unknowns.push(entry),
                "EventIndicator" => md.event_indicators += 1,
                _ => {
                    if let Some(v) = derivatives.next() {
                        v.derivative = Some(index);
                    }
                }
            }
        }
        Ok(())
    }
}

impl ModelDescription {
    /// Add `variable`, found by its name from now on.
    fn add(&mut self, variable: ScalarVariable) {
        self.by_name
            .entry(variable.name.clone())
            .or_insert(self.variables.len());
        self.variables.push(variable);
    }

    /// Parse a modelDescription.xml; an error says what is wrong and where.
    pub fn parse(xml: &str) -> Result<Self, String> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut reading = Reading {
            md: ModelDescription {
                version: FmiVersion::V2,
                model_name: String::new(),
                guid: String::new(),
                model_identifier: String::new(),
                co_simulation: false,
                model_exchange: None,
                event_indicators: 0,
                can_get_and_set_state: false,
                can_serialize_state: false,
                needs_execution_tool: false,
                log_categories: Vec::new(),
                variables: Vec::new(),
                structure: Structure::default(),
                by_name: HashMap::new(),
            },
            version: None,
            guid: None,
            model_exchange_flags: [false; 3],
            current: None,
            section: None,
            in_variables: false,
            by_reference: Vec::new(),
        };
        let lines = LineIndex::new(xml);
        loop {
            let at = lines.line(reader.buffer_position() as usize);
            let event = reader
                .read_event()
                .map_err(|e| format!("byte {}: {e}", reader.buffer_position()))?;
            match event {
                Event::Start(e) | Event::Empty(e) => reading.start(&e, at)?,
                Event::End(e) => reading.end(e.name().as_ref()),
                Event::Eof => break,
                _ => {}
            }
        }
        reading.finish()
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Result<&ScalarVariable, Error> {
        self.by_name
            .get(name)
            .map(|&i| &self.variables[i])
            .ok_or_else(|| Error::UnknownVariable {
                model: self.model_name.clone(),
                name: name.to_string(),
                closest: self.closest(name),
            })
    }

    /// Up to three variable names close to `name` (a misspelling, another separator, a missing
    /// prefix), best first.
    pub fn closest(&self, name: &str) -> Vec<String> {
        closest(name, self.variables.iter().map(|v| v.name.as_str()))
    }

    /// Whether there is a variable called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.by_name.contains_key(name)
    }

    fn typed(&self, name: &str, accepted: &[Kind], expected: &'static str) -> Result<u32, Error> {
        let v = self.variable(name)?;
        if accepted.contains(&v.kind) {
            Ok(v.value_reference)
        } else {
            Err(Error::WrongType {
                model: self.model_name.clone(),
                name: name.to_string(),
                expected,
                found: v.kind,
            })
        }
    }

    /// The Real variable called `name`.
    pub fn real(&self, name: &str) -> Result<RealRef, Error> {
        self.typed(name, &[Kind::Real], "Real").map(RealRef)
    }

    /// The Integer or Enumeration variable called `name`.
    pub fn integer(&self, name: &str) -> Result<IntegerRef, Error> {
        let vr = self.typed(name, &[Kind::Integer, Kind::Enumeration], "Integer")?;
        Ok(IntegerRef {
            vr,
            int64: self.version == FmiVersion::V3
                && self.variables[self.by_name[name]].kind == Kind::Enumeration,
        })
    }

    /// The Boolean variable called `name`.
    pub fn boolean(&self, name: &str) -> Result<BooleanRef, Error> {
        self.typed(name, &[Kind::Boolean], "Boolean")
            .map(BooleanRef)
    }

    /// The String variable called `name`.
    pub fn string(&self, name: &str) -> Result<StringRef, Error> {
        self.typed(name, &[Kind::String], "String").map(StringRef)
    }
}

/// The variable element `e` at line `line` (FMI 2.0's `<ScalarVariable>`, FMI 3.0's typed
/// element), its variability `variability` when the attribute is absent; its type Real and no
/// start value until the caller knows them.
fn variable(e: &BytesStart, line: usize, variability: &str) -> Result<ScalarVariable, String> {
    let attr = |key: &str| attribute(e, key);
    let name = attr("name").ok_or_else(|| format!("line {line}: a variable has no name"))?;
    let value_reference = attr("valueReference")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| format!("line {line}: variable {name:?} has no valid valueReference"))?;
    let causality = match attr("causality") {
        None => Causality::Local,
        Some(c) => Causality::parse(&c)
            .ok_or_else(|| format!("line {line}: variable {name:?}: unknown causality {c:?}"))?,
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        kind: Kind::Real,
        causality,
        description: attr("description").unwrap_or_default(),
        variability: attr("variability").unwrap_or_else(|| variability.into()),
        initial: attr("initial"),
        start: None,
        derivative: None,
        aliases: Vec::new(),
        line,
    })
}

/// Line numbers (from 1) of byte offsets in a text.
struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    fn new(text: &str) -> Self {
        let starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Self { starts }
    }

    /// The line holding `offset` (the reader stands at an element's `<` before reading it).
    fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset)
    }
}

/// Up to three of `names` close to `name` (a misspelling, another separator, a missing prefix),
/// best first: what an error about an unknown name suggests.
pub fn closest<'a>(name: &str, names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut scored: Vec<(f64, &str)> = names
        .into_iter()
        .map(|n| (strsim::jaro_winkler(name, n), n))
        .filter(|(score, _)| *score > 0.8)
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let best = scored.first().map_or(0.0, |s| s.0);
    scored
        .into_iter()
        .take_while(|(score, _)| *score > best - 0.03)
        .take(3)
        .map(|(_, n)| n.to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const CONTROLLER: &str = include_str!("../../modelDescription/GimbalRateController.xml");
    const PLANT: &str = include_str!("../../modelDescription/GimbalAzimuthPlant.xml");
    const PLANT3: &str = include_str!("../../modelDescription/fmi3/GimbalAzimuthPlant.xml");
    const CONTROLLER3: &str = include_str!("../../modelDescription/fmi3/GimbalRateController.xml");

    /// An FMI 3.0 description with `variables` in its ModelVariables.
    fn fmi3(variables: &str) -> String {
        format!(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="t">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
{variables}
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
        )
    }

    #[test]
    fn parses_the_committed_model_descriptions_with_their_types() {
        let md = ModelDescription::parse(CONTROLLER).unwrap();
        assert!(md.guid.starts_with('{'));
        assert_eq!(md.model_identifier, "GimbalRateController");
        // The controller's choices are Integers (an Enumeration is tested on the foreign FMU).
        assert_eq!(md.variable("law").unwrap().kind, Kind::Integer);
        assert!(md.integer("law").is_ok());
        assert_eq!(md.variable("u_cmd").unwrap().causality, Causality::Output);
        assert!(md.log_categories.iter().any(|c| c == "logStatusError"));
        let plant = ModelDescription::parse(PLANT).unwrap();
        assert!(plant.can_get_and_set_state && plant.can_serialize_state);
        assert!(plant.boolean("saturated").is_ok());
        assert_eq!(
            plant.variable("theta").unwrap().value_reference,
            plant.real("theta").unwrap().0
        );
    }

    #[test]
    fn resolving_a_variable_as_the_wrong_type_names_both() {
        let md = ModelDescription::parse(CONTROLLER).unwrap();
        let e = md.real("law").unwrap_err().to_string();
        assert!(
            e.contains("law") && e.contains("Integer") && e.contains("Real"),
            "{e}"
        );
        let e = md.real("no.such").unwrap_err().to_string();
        assert!(
            e.contains("no.such") && e.contains("GimbalRateController"),
            "{e}"
        );
    }

    #[test]
    fn numbers_become_values_of_the_variables_type_or_are_refused() {
        let md = ModelDescription::parse(PLANT).unwrap();
        let counts = md.variable("encoder.counts_per_rev").unwrap();
        assert_eq!(counts.value_of(4096.0).unwrap(), Value::Integer(4096));
        assert!(counts
            .value_of(1.5)
            .unwrap_err()
            .to_string()
            .contains("1.5"));
        let enabled = md.variable("compliance.enabled").unwrap();
        assert_eq!(enabled.value_of(1.0).unwrap(), Value::Boolean(true));
        assert!(enabled.value_of(2.0).is_err());
    }

    #[test]
    fn other_versions_and_fmus_without_an_interface_are_refused() {
        let v1 = CONTROLLER.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
        assert!(ModelDescription::parse(&v1).unwrap_err().contains("1.0"));
        let none = PLANT
            .replace("<CoSimulation", "<Other")
            .replace("<ModelExchange", "<Other");
        assert!(ModelDescription::parse(&none)
            .unwrap_err()
            .contains("no interface"));
    }

    #[test]
    fn a_model_exchange_only_fmu_takes_its_identifier_and_flags_from_that_interface() {
        for xml in [PLANT, PLANT3] {
            let start = xml.find("<CoSimulation").unwrap();
            let end = start + xml[start..].find("/>").unwrap() + 2;
            let md = ModelDescription::parse(&format!("{}{}", &xml[..start], &xml[end..])).unwrap();
            assert!(!md.co_simulation && md.model_exchange.is_some());
            assert_eq!(md.model_identifier, "GimbalAzimuthPlant");
            assert!(md.can_get_and_set_state && md.can_serialize_state);
        }
    }

    #[test]
    fn fmi3_descriptions_read_as_the_fmi2_ones_of_the_same_table() {
        for (two, three) in [(PLANT, PLANT3), (CONTROLLER, CONTROLLER3)] {
            let (two, three) = (
                ModelDescription::parse(two).unwrap(),
                ModelDescription::parse(three).unwrap(),
            );
            assert_eq!(three.version, FmiVersion::V3);
            assert!(three.problems().is_empty(), "{:?}", three.problems());
            assert_eq!(three.model_identifier, two.model_identifier);
            assert_eq!(three.event_indicators, two.event_indicators);
            assert_eq!(
                three.structure.derivatives.len(),
                two.structure.derivatives.len()
            );
            assert_eq!(three.structure.outputs.len(), two.structure.outputs.len());
            assert_eq!(three.can_get_and_set_state, two.can_get_and_set_state);
            assert_eq!(three.model_exchange.is_some(), two.model_exchange.is_some());
            for v in &two.variables {
                let w = three.variable(&v.name).unwrap();
                assert_eq!(
                    (w.kind, w.causality, &w.start),
                    (v.kind, v.causality, &v.start),
                    "{}",
                    v.name
                );
            }
        }
        let plant = ModelDescription::parse(PLANT3).unwrap();
        assert_eq!(plant.event_indicators, 6);
        for &(index, _) in &plant.structure.derivatives {
            let derivative = &plant.variables[index - 1];
            let state = &plant.variables[derivative.derivative.unwrap() - 1];
            assert_eq!(derivative.name, format!("der({})", state.name));
        }
    }

    #[test]
    fn fmi3_enumerations_are_int64_and_strings_take_their_start_element() {
        let md = ModelDescription::parse(&fmi3(
            r#"    <Enumeration name="mode" valueReference="1" causality="parameter" variability="tunable" declaredType="Mode" start="2"/>
    <Int32 name="count" valueReference="2" causality="parameter" variability="fixed" start="3"/>
    <String name="label" valueReference="3" causality="parameter" variability="fixed"><Start value="hi"/></String>
    <Float64 name="x" valueReference="4" causality="output"><Alias name="y"/></Float64>"#,
        ))
        .unwrap();
        assert!(md.integer("mode").unwrap().int64);
        assert!(!md.integer("count").unwrap().int64);
        assert_eq!(md.variable("count").unwrap().variability, "fixed");
        assert_eq!(md.variable("label").unwrap().start.as_deref(), Some("hi"));
        assert_eq!(md.real("y").unwrap(), md.real("x").unwrap());
    }

    #[test]
    fn fmi3_types_and_arrays_the_master_does_not_read_are_refused_by_name_and_line() {
        let e = ModelDescription::parse(&fmi3(
            r#"    <Float32 name="f" valueReference="1" causality="output"/>"#,
        ))
        .unwrap_err();
        assert!(
            e.contains("line 5") && e.contains("\"f\"") && e.contains("Float32"),
            "{e}"
        );
        let e = ModelDescription::parse(&fmi3(
            r#"    <Float64 name="v" valueReference="1" causality="output"><Dimension start="2"/></Float64>"#,
        ))
        .unwrap_err();
        assert!(e.contains("\"v\"") && e.contains("array"), "{e}");
        let e = ModelDescription::parse(&fmi3("").replace(
            "<ModelStructure/>",
            "<ModelStructure><Output valueReference=\"9\"/></ModelStructure>",
        ))
        .unwrap_err();
        assert!(e.contains("value reference 9"), "{e}");
    }
}
