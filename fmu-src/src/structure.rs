//! The ModelStructure rules of FMI 2.0 (section 2.2.8) and FMI 3.0 (section 2.4.8), checked on
//! a rendered modelDescription against the model's table: what the generator wrote is read back
//! as a master reads it, so a generator fault or a hand-edited file is caught, not trusted. Both
//! versions are read into one [`Description`] (FMI 3.0's value references turned into the
//! positions FMI 2.0 counts by), so one set of rules checks both.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use crate::instance::{count, rows, Kind};
use crate::model::{Accessor, Causality, FmuModel, Role};

/// One `<ScalarVariable>` as the checks need it.
#[derive(Debug, Default)]
struct Scalar {
    name: String,
    causality: String,
    variability: String,
    initial: Option<String>,
    real: bool,
    /// 1-based index of the state this is the derivative of.
    derivative: Option<usize>,
}

impl Scalar {
    /// Whether `initial` is approx or calculated (the standard's default for outputs and
    /// locals when the attribute is absent).
    fn computed(&self) -> bool {
        match self.initial.as_deref() {
            Some(initial) => initial == "approx" || initial == "calculated",
            None => matches!(self.causality.as_str(), "output" | "local"),
        }
    }

    fn continuous_real(&self) -> bool {
        self.real && self.variability == "continuous"
    }
}

/// What a modelDescription says of its structure; variables by their 1-based position.
#[derive(Debug, Default)]
struct Description {
    version: String,
    model_exchange: bool,
    /// FMI 2.0's `numberOfEventIndicators`; FMI 3.0's number of `<EventIndicator>`s.
    event_indicators: Option<usize>,
    variables: Vec<Scalar>,
    outputs: Vec<usize>,
    derivatives: Vec<usize>,
    initial_unknowns: Vec<usize>,
    /// FMI 3.0's `<EventIndicator>` list (FMI 2.0 has none).
    indicators: Option<Vec<usize>>,
}

/// The FMI 3.0 variable elements (each carries its attributes itself).
const FMI3_TYPES: &[&str] = &[
    "Float32",
    "Float64",
    "Int8",
    "UInt8",
    "Int16",
    "UInt16",
    "Int32",
    "UInt32",
    "Int64",
    "UInt64",
    "Boolean",
    "String",
    "Binary",
    "Enumeration",
    "Clock",
];

/// The value of attribute `name` of an element, unescaped (the exporter's checks and the
/// importer read attributes alike).
pub fn attribute(e: &BytesStart<'_>, name: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == name)
        .and_then(|a| {
            a.normalized_value(quick_xml::XmlVersion::default())
                .ok()
                .map(|v| v.into_owned())
        })
}

fn number(e: &BytesStart<'_>, name: &str) -> Result<Option<usize>, String> {
    attribute(e, name)
        .map(|v| {
            v.parse()
                .map_err(|_| format!("{name}=\"{v}\" is not a count"))
        })
        .transpose()
}

fn parse(xml: &str) -> Result<Description, String> {
    if xml.contains("fmiVersion=\"3.0\"") {
        return parse3(xml);
    }
    let mut reader = Reader::from_str(xml);
    let mut d = Description {
        version: "2.0".into(),
        ..Description::default()
    };
    let mut list: Option<&'static str> = None;
    loop {
        let event = reader
            .read_event()
            .map_err(|e| format!("modelDescription at byte {}: {e}", reader.error_position()))?;
        match event {
            Event::Eof => return Ok(d),
            Event::Start(ref e) | Event::Empty(ref e) => match e.name().as_ref() {
                "fmiModelDescription" => d.event_indicators = number(e, "numberOfEventIndicators")?,
                "ModelExchange" => d.model_exchange = true,
                "ScalarVariable" => d.variables.push(Scalar {
                    name: attribute(e, "name").unwrap_or_default(),
                    causality: attribute(e, "causality").unwrap_or_else(|| "local".into()),
                    variability: attribute(e, "variability").unwrap_or_else(|| "continuous".into()),
                    initial: attribute(e, "initial"),
                    ..Scalar::default()
                }),
                "Real" | "Integer" | "Boolean" | "String" | "Enumeration" => {
                    if let Some(var) = d.variables.last_mut() {
                        var.real = e.name().as_ref() == "Real";
                        var.derivative = number(e, "derivative")?;
                    }
                }
                "Outputs" => list = Some("Outputs"),
                "Derivatives" => list = Some("Derivatives"),
                "InitialUnknowns" => list = Some("InitialUnknowns"),
                "Unknown" => {
                    let index = number(e, "index")?.ok_or("an <Unknown> has no index")?;
                    match list {
                        Some("Outputs") => d.outputs.push(index),
                        Some("Derivatives") => d.derivatives.push(index),
                        Some(_) => d.initial_unknowns.push(index),
                        None => return Err("an <Unknown> outside ModelStructure's lists".into()),
                    }
                }
                _ => {}
            },
            _ => {}
        }
    }
}

/// An FMI 3.0 modelDescription, its value references turned into positions.
fn parse3(xml: &str) -> Result<Description, String> {
    let mut reader = Reader::from_str(xml);
    let mut d = Description {
        version: "3.0".into(),
        indicators: Some(Vec::new()),
        ..Description::default()
    };
    let (mut references, mut derivative_refs) = (Vec::new(), Vec::new());
    let mut structure: Vec<(String, usize)> = Vec::new();
    let mut in_variables = false;
    loop {
        let event = reader
            .read_event()
            .map_err(|e| format!("modelDescription at byte {}: {e}", reader.error_position()))?;
        match event {
            Event::Eof => break,
            Event::Start(ref e) if e.name().as_ref() == "ModelVariables" => in_variables = true,
            Event::End(ref e) if e.name().as_ref() == "ModelVariables" => in_variables = false,
            Event::Start(ref e) | Event::Empty(ref e) => {
                let element = e.name().as_ref().to_string();
                let reference = number(e, "valueReference")?;
                match element.as_str() {
                    "ModelExchange" => d.model_exchange = true,
                    name if in_variables && FMI3_TYPES.contains(&name) => {
                        let real = name.starts_with("Float");
                        let default_variability = if real { "continuous" } else { "discrete" };
                        d.variables.push(Scalar {
                            name: attribute(e, "name").unwrap_or_default(),
                            causality: attribute(e, "causality").unwrap_or_else(|| "local".into()),
                            variability: attribute(e, "variability")
                                .unwrap_or_else(|| default_variability.into()),
                            initial: attribute(e, "initial"),
                            real,
                            derivative: None,
                        });
                        references.push(reference.ok_or("a variable has no valueReference")?);
                        derivative_refs.push(number(e, "derivative")?);
                    }
                    "Output"
                    | "ContinuousStateDerivative"
                    | "InitialUnknown"
                    | "EventIndicator" => {
                        let reference = reference
                            .ok_or_else(|| format!("an <{element}> has no valueReference"))?;
                        structure.push((element, reference));
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    let position = |vr: usize| references.iter().position(|&r| r == vr).map(|i| i + 1);
    for (var, derivative) in d.variables.iter_mut().zip(derivative_refs) {
        // A reference to no variable stays visible as position 0, which the rules report.
        var.derivative = derivative.map(|vr| position(vr).unwrap_or(0));
    }
    for (element, vr) in structure {
        let at = position(vr)
            .ok_or_else(|| format!("<{element} valueReference=\"{vr}\"> is no variable"))?;
        match element.as_str() {
            "Output" => d.outputs.push(at),
            "ContinuousStateDerivative" => d.derivatives.push(at),
            "InitialUnknown" => d.initial_unknowns.push(at),
            _ => d.indicators.get_or_insert_with(Vec::new).push(at),
        }
    }
    d.event_indicators = d.indicators.as_ref().map(Vec::len);
    Ok(d)
}

/// Check the ModelStructure of `xml`, the modelDescription of `M`: every rule broken is named.
pub fn check<M: FmuModel>(xml: &str) -> Result<(), String> {
    let d = parse(xml)?;
    let mut broken = Vec::new();
    check_table::<M>(&mut broken);
    check_event_indicators::<M>(&d, &mut broken);
    check_lists(&d, &mut broken);
    check_states::<M>(&d, &mut broken);
    if broken.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{}: the modelDescription breaks the FMI {} ModelStructure rules:\n  {}",
            M::info().model_name,
            d.version,
            broken.join("\n  ")
        ))
    }
}

/// The count and the variables of the event indicators.
fn check_event_indicators<M: FmuModel>(d: &Description, broken: &mut Vec<String>) {
    let declared = count::<M>(Kind::EventIndicator);
    match d.event_indicators {
        None if d.model_exchange => broken.push(format!(
            "numberOfEventIndicators is missing; the table has {declared} event indicators"
        )),
        Some(n) if n != declared => broken.push(format!(
            "numberOfEventIndicators=\"{n}\", but the table has {declared} event indicators"
        )),
        _ => {}
    }
    if let Some(listed) = &d.indicators {
        let named: Vec<&str> = listed
            .iter()
            .map(|&i| d.variables[i - 1].name.as_str())
            .collect();
        let table: Vec<&str> = rows::<M>(Kind::EventIndicator).map(|v| v.name).collect();
        if named != table {
            broken.push(format!(
                "ModelStructure/EventIndicator lists {named:?}; the table's event indicators are {table:?}"
            ));
        }
    }
    for row in rows::<M>(Kind::EventIndicator) {
        match d.variables.iter().find(|v| v.name == row.name) {
            Some(v) if v.continuous_real() => {}
            Some(v) => broken.push(format!(
                "event indicator {} is a {} {} variable; an event indicator must be a continuous Real",
                v.name,
                v.variability,
                if v.real { "Real" } else { "non-Real" }
            )),
            None => broken.push(format!("event indicator {} is not a variable", row.name)),
        }
    }
}

/// Outputs, Derivatives and InitialUnknowns: exactly the variables the rules name, in order.
fn check_lists(d: &Description, broken: &mut Vec<String>) {
    let indices = |pick: &dyn Fn(&Scalar) -> bool| -> Vec<usize> {
        (1..=d.variables.len())
            .filter(|&i| pick(&d.variables[i - 1]))
            .collect()
    };
    let states: Vec<usize> = d.variables.iter().filter_map(|v| v.derivative).collect();
    let expected = [
        ("Outputs", &d.outputs, indices(&|v| v.causality == "output")),
        (
            "Derivatives",
            &d.derivatives,
            indices(&|v| v.derivative.is_some()),
        ),
        (
            "InitialUnknowns",
            &d.initial_unknowns,
            (1..=d.variables.len())
                .filter(|i| {
                    let v = &d.variables[i - 1];
                    match v.causality.as_str() {
                        "output" => v.computed(),
                        "calculatedParameter" => true,
                        _ => (states.contains(i) || v.derivative.is_some()) && v.computed(),
                    }
                })
                .collect(),
        ),
    ];
    for (list, found, wanted) in expected {
        if *found != wanted {
            broken.push(format!(
                "ModelStructure/{list} lists indices {found:?}; the variables call for {wanted:?}"
            ));
        }
    }
}

/// Each derivative of a continuous Real state, each of the table's states with its derivative.
fn check_states<M: FmuModel>(d: &Description, broken: &mut Vec<String>) {
    for (i, v) in d.variables.iter().enumerate() {
        let Some(k) = v.derivative else { continue };
        match d.variables.get(k.wrapping_sub(1)) {
            Some(state) if state.continuous_real() && v.continuous_real() => {}
            Some(state) => broken.push(format!(
                "{} (index {}) is the derivative of {}, but both must be continuous Reals",
                v.name,
                i + 1,
                state.name
            )),
            None => broken.push(format!(
                "{} (index {}) has derivative=\"{k}\", which is no variable",
                v.name,
                i + 1
            )),
        }
    }
    if !d.model_exchange {
        return;
    }
    for row in rows::<M>(Kind::State) {
        let index = d.variables.iter().position(|v| v.name == row.name);
        let has = index.is_some_and(|s| d.variables.iter().any(|v| v.derivative == Some(s + 1)));
        if !has {
            broken.push(format!(
                "state {} has no variable whose derivative attribute names it",
                row.name
            ));
        }
    }
}

/// The table's own rules: the k-th derivative row is the derivative of the k-th state row (the
/// state vector's order), and every such row is a Real output or local.
fn check_table<M: FmuModel>(broken: &mut Vec<String>) {
    let (states, derivatives) = (count::<M>(Kind::State), count::<M>(Kind::Derivative));
    if states != derivatives {
        broken.push(format!(
            "the table has {states} state rows but {derivatives} derivative rows"
        ));
    }
    for (k, (state, derivative)) in rows::<M>(Kind::State)
        .zip(rows::<M>(Kind::Derivative))
        .enumerate()
    {
        if let Role::Derivative(of) = derivative.role {
            if of != state.name {
                broken.push(format!(
                    "derivative row {k} ({}) is of {of}, but state row {k} is {}",
                    derivative.name, state.name
                ));
            }
        }
    }
    for kind in [Kind::State, Kind::Derivative, Kind::EventIndicator] {
        for row in rows::<M>(kind) {
            let real = matches!(row.accessor, Accessor::Real { .. });
            if !real || !matches!(row.causality, Causality::Output | Causality::Local) {
                broken.push(format!(
                    "{} is a {kind:?} row, so it must be a Real output or local",
                    row.name
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Doubler;

    fn broken(xml: &str) -> String {
        check::<Doubler>(xml).expect_err("a broken rule is caught")
    }

    fn generated() -> String {
        crate::xml::model_description::<Doubler>()
    }

    /// `xml` with `from` replaced by `to`, which must occur in it.
    fn edited(from: &str, to: &str) -> String {
        let xml = generated();
        assert!(xml.contains(from), "{from:?} is in the generated XML");
        xml.replacen(from, to, 1)
    }

    #[test]
    fn the_generated_description_keeps_every_rule() {
        check::<Doubler>(&generated()).unwrap();
    }

    #[test]
    fn a_missing_number_of_event_indicators_is_caught() {
        let e = broken(&edited(" numberOfEventIndicators=\"1\"", ""));
        assert!(e.contains("numberOfEventIndicators is missing"), "{e}");
        let e = broken(&edited(
            "numberOfEventIndicators=\"1\"",
            "numberOfEventIndicators=\"0\"",
        ));
        assert!(e.contains("the table has 1 event indicators"), "{e}");
    }

    #[test]
    fn a_wrong_initial_unknowns_set_is_caught() {
        let xml = generated();
        let list = &xml[xml.find("<InitialUnknowns>").unwrap()..];
        let first = &list[list.find("<Unknown").unwrap()..];
        let first = &first[..first.find("/>").unwrap() + 2];
        let e = broken(&xml.replacen(first, "", 1));
        assert!(e.contains("ModelStructure/InitialUnknowns lists"), "{e}");
        let extra = xml.replacen(
            "<InitialUnknowns>",
            "<InitialUnknowns>\n      <Unknown index=\"1\"/>",
            1,
        );
        assert!(
            broken(&extra).contains("InitialUnknowns"),
            "an input is no initial unknown"
        );
    }

    #[test]
    fn a_missing_derivative_is_caught() {
        let e = broken(&edited(" derivative=\"4\"", ""));
        assert!(
            e.contains("state s has no variable whose derivative"),
            "{e}"
        );
        assert!(e.contains("ModelStructure/Derivatives lists"), "{e}");
    }

    #[test]
    fn an_event_indicator_on_a_discrete_variable_is_caught() {
        let xml = generated();
        let at = xml.find("name=\"one_less_s\"").unwrap();
        let (head, tail) = xml.split_at(at);
        let tail = tail.replacen("variability=\"continuous\"", "variability=\"discrete\"", 1);
        let e = broken(&format!("{head}{tail}"));
        assert!(
            e.contains("event indicator one_less_s is a discrete Real variable"),
            "{e}"
        );
    }

    #[test]
    fn a_derivative_of_a_non_state_is_caught() {
        let e = broken(&edited(" derivative=\"4\"", " derivative=\"1\""));
        assert!(e.contains("state s has no variable"), "{e}");
        let e = broken(&edited(" derivative=\"4\"", " derivative=\"99\""));
        assert!(e.contains("which is no variable"), "{e}");
    }

    fn generated3() -> String {
        crate::xml3::model_description::<Doubler>()
    }

    /// The FMI 3.0 description with `from` replaced by `to`, which must occur in it.
    fn edited3(from: &str, to: &str) -> String {
        let xml = generated3();
        assert!(
            xml.contains(from),
            "{from:?} is in the generated FMI 3.0 XML"
        );
        xml.replacen(from, to, 1)
    }

    #[test]
    fn the_generated_fmi3_description_keeps_every_rule() {
        check::<Doubler>(&generated3()).unwrap();
    }

    #[test]
    fn fmi3_a_missing_or_extra_event_indicator_is_caught() {
        let e = broken(&edited3("<EventIndicator valueReference=\"5\"/>", ""));
        assert!(e.contains("FMI 3.0 ModelStructure rules"), "{e}");
        assert!(e.contains("ModelStructure/EventIndicator lists []"), "{e}");
        let e = broken(&edited3(
            "<EventIndicator valueReference=\"5\"/>",
            "<EventIndicator valueReference=\"5\"/><EventIndicator valueReference=\"3\"/>",
        ));
        assert!(
            e.contains("the table's event indicators are [\"one_less_s\"]"),
            "{e}"
        );
    }

    #[test]
    fn fmi3_a_wrong_initial_unknowns_set_is_caught() {
        let e = broken(&edited3("<InitialUnknown valueReference=\"1\"/>", ""));
        assert!(e.contains("ModelStructure/InitialUnknowns lists"), "{e}");
        let e = broken(&edited3(
            "<InitialUnknown valueReference=\"1\"/>",
            "<InitialUnknown valueReference=\"1\"/><InitialUnknown valueReference=\"0\"/>",
        ));
        assert!(
            e.contains("InitialUnknowns"),
            "an input is no initial unknown: {e}"
        );
    }

    #[test]
    fn fmi3_a_missing_or_wrong_derivative_is_caught() {
        let e = broken(&edited3(" derivative=\"3\"", ""));
        assert!(
            e.contains("state s has no variable whose derivative"),
            "{e}"
        );
        assert!(e.contains("ModelStructure/Derivatives lists"), "{e}");
        let e = broken(&edited3(" derivative=\"3\"", " derivative=\"99\""));
        assert!(e.contains("which is no variable"), "{e}");
    }

    #[test]
    fn fmi3_an_event_indicator_on_a_discrete_variable_is_caught() {
        let xml = generated3();
        let at = xml.find("name=\"one_less_s\"").unwrap();
        let (head, tail) = xml.split_at(at);
        let tail = tail.replacen("variability=\"continuous\"", "variability=\"discrete\"", 1);
        let e = broken(&format!("{head}{tail}"));
        assert!(
            e.contains("event indicator one_less_s is a discrete Real variable"),
            "{e}"
        );
    }
}
