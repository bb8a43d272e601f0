//! The ModelStructure rules of FMI 2.0 (section 2.2.8), checked on a rendered
//! modelDescription against the model's table: what the generator wrote is read back as a
//! master reads it, so a generator fault or a hand-edited file is caught, not trusted.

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

/// What a modelDescription says of its structure.
#[derive(Debug, Default)]
struct Description {
    model_exchange: bool,
    event_indicators: Option<usize>,
    variables: Vec<Scalar>,
    outputs: Vec<usize>,
    derivatives: Vec<usize>,
    initial_unknowns: Vec<usize>,
}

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
    let mut reader = Reader::from_str(xml);
    let mut d = Description::default();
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
            "{}: the modelDescription breaks the FMI 2.0 ModelStructure rules:\n  {}",
            M::info().model_name,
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
}
