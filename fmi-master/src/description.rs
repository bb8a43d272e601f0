//! What a master needs of a modelDescription.xml: the identity, the co-simulation capabilities,
//! the log categories and the variables, with typed value references resolved by name.

use std::collections::HashMap;

use quick_xml::events::{BytesStart, Event};

use crate::error::Error;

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
}

/// FMI 2.0 causality: the export layer's own enum, one for both sides.
pub use fmu_src::Causality;

/// One `<ScalarVariable>`.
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
    /// For a Real that is a state derivative: the index (from 1) of the state, `derivative`.
    pub derivative: Option<usize>,
    /// Its line in modelDescription.xml, for messages.
    pub line: usize,
}

/// A Real variable's value reference, checked to be a Real when it was resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(transparent)]
pub struct RealRef(pub(crate) u32);

/// An Integer or Enumeration variable's value reference, checked when it was resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(transparent)]
pub struct IntegerRef(pub(crate) u32);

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
    /// `modelName`.
    pub model_name: String,
    /// `guid`, passed to fmi2Instantiate.
    pub guid: String,
    /// `<CoSimulation modelIdentifier>`: the shared library's name.
    pub model_identifier: String,
    /// `<ModelExchange>`, when the FMU has that interface too.
    pub model_exchange: Option<ModelExchange>,
    /// `numberOfEventIndicators`.
    pub event_indicators: usize,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUstate`.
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
    /// Whether `fmi2CompletedIntegratorStep` must be called (`completedIntegratorStepNotNeeded`
    /// false or absent).
    pub needs_completed_integrator_step: bool,
}

/// The indices (from 1, into the variables) a `<ModelStructure>` lists, each with its line.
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

/// A model description as far as it is read, with what its checks need at the end.
struct Reading {
    md: ModelDescription,
    version: Option<String>,
    guid: Option<String>,
    co_simulation: bool,
    /// The ScalarVariable whose type element comes next.
    current: Option<ScalarVariable>,
    /// The ModelStructure section whose Unknowns come next.
    section: Option<String>,
}

impl Reading {
    /// Take in the element `e` that starts at line `at`.
    fn start(&mut self, e: &BytesStart, at: usize) -> Result<(), String> {
        let attr = |key: &str| attribute(e, key);
        let flag = |key: &str| attr(key).is_some_and(|v| v == "true");
        let md = &mut self.md;
        let element = e.name().as_ref().to_string();
        match element.as_str() {
            "fmiModelDescription" => {
                self.version = attr("fmiVersion");
                self.guid = attr("guid");
                md.model_name = attr("modelName").unwrap_or_default();
                md.event_indicators = match attr("numberOfEventIndicators") {
                    Some(n) => n.parse().map_err(|_| {
                        format!("line {at}: numberOfEventIndicators=\"{n}\" is not a count")
                    })?,
                    None => 0,
                };
            }
            "ModelExchange" => {
                md.model_exchange = Some(ModelExchange {
                    model_identifier: attr("modelIdentifier")
                        .ok_or("<ModelExchange> has no modelIdentifier")?,
                    needs_completed_integrator_step: !flag("completedIntegratorStepNotNeeded"),
                })
            }
            "CoSimulation" => {
                self.co_simulation = true;
                md.model_identifier =
                    attr("modelIdentifier").ok_or("<CoSimulation> has no modelIdentifier")?;
                md.can_get_and_set_state = flag("canGetAndSetFMUstate");
                md.can_serialize_state = flag("canSerializeFMUstate");
            }
            "Category" => md.log_categories.extend(attr("name")),
            "ScalarVariable" => self.current = Some(scalar_variable(e, at)?),
            "Outputs" | "Derivatives" | "InitialUnknowns" => self.section = Some(element.clone()),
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
                    md.by_name
                        .entry(variable.name.clone())
                        .or_insert(md.variables.len());
                    md.variables.push(variable);
                }
            }
        }
        Ok(())
    }

    /// The description read, if it is one of an FMI 2.0 co-simulation FMU.
    fn finish(self) -> Result<ModelDescription, String> {
        match self.version.as_deref() {
            Some("2.0") => {}
            Some(v) => return Err(format!("fmiVersion {v:?}: only FMI 2.0 is supported")),
            None => return Err("no fmiModelDescription element with an fmiVersion".into()),
        }
        let mut md = self.md;
        md.guid = self.guid.ok_or("fmiModelDescription has no guid")?;
        if !self.co_simulation {
            return Err("no <CoSimulation> element: not a co-simulation FMU".into());
        }
        Ok(md)
    }
}

impl ModelDescription {
    /// Parse a modelDescription.xml; an error says what is wrong and where.
    pub fn parse(xml: &str) -> Result<Self, String> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut reading = Reading {
            md: ModelDescription {
                model_name: String::new(),
                guid: String::new(),
                model_identifier: String::new(),
                model_exchange: None,
                event_indicators: 0,
                can_get_and_set_state: false,
                can_serialize_state: false,
                log_categories: Vec::new(),
                variables: Vec::new(),
                structure: Structure::default(),
                by_name: HashMap::new(),
            },
            version: None,
            guid: None,
            co_simulation: false,
            current: None,
            section: None,
        };
        let lines = LineIndex::new(xml);
        loop {
            let at = lines.line(reader.buffer_position() as usize);
            let event = reader
                .read_event()
                .map_err(|e| format!("byte {}: {e}", reader.buffer_position()))?;
            match event {
                Event::Start(e) | Event::Empty(e) => reading.start(&e, at)?,
                Event::End(e) => {
                    let name = e.name().as_ref().to_string();
                    if reading.section.as_deref() == Some(name.as_str()) {
                        reading.section = None;
                    }
                }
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
        self.typed(name, &[Kind::Integer, Kind::Enumeration], "Integer")
            .map(IntegerRef)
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

/// A `<ScalarVariable>` at line `line`, its type (Real until its type element is read) and
/// what that element says still to come.
fn scalar_variable(e: &BytesStart, line: usize) -> Result<ScalarVariable, String> {
    let attr = |key: &str| attribute(e, key);
    let name = attr("name").ok_or_else(|| format!("line {line}: a ScalarVariable has no name"))?;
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
        variability: attr("variability").unwrap_or_else(|| "continuous".into()),
        initial: attr("initial"),
        start: None,
        derivative: None,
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
    fn other_versions_and_model_exchange_only_fmus_are_refused() {
        let v1 = CONTROLLER.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
        assert!(ModelDescription::parse(&v1).unwrap_err().contains("1.0"));
        let me = CONTROLLER.replace("<CoSimulation", "<ModelExchange");
        assert!(ModelDescription::parse(&me)
            .unwrap_err()
            .contains("co-simulation"));
    }
}
