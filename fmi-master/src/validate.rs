//! The rules of FMI 2.0 a model description is checked against when an FMU is loaded, as fmpy's
//! `validate_model_description` checks them: an FMU that breaks one is refused at once, naming
//! the rule, the variable and its line, instead of failing later at a call.

use std::collections::{BTreeSet, HashMap};

use crate::description::{Causality, Kind, ModelDescription, ScalarVariable};

/// The combinations of causality, variability and initial the standard allows (FMI 2.0.2,
/// p. 49, with `initial` defaulted as the standard says; inputs take `exact` as fmpy does).
const LEGAL: &[(Causality, &str, Option<&str>)] = &[
    (Causality::Parameter, "fixed", Some("exact")),
    (Causality::Parameter, "tunable", Some("exact")),
    (Causality::CalculatedParameter, "fixed", Some("calculated")),
    (Causality::CalculatedParameter, "fixed", Some("approx")),
    (
        Causality::CalculatedParameter,
        "tunable",
        Some("calculated"),
    ),
    (Causality::CalculatedParameter, "tunable", Some("approx")),
    (Causality::Input, "discrete", Some("exact")),
    (Causality::Input, "continuous", Some("exact")),
    (Causality::Output, "constant", Some("exact")),
    (Causality::Output, "discrete", Some("calculated")),
    (Causality::Output, "discrete", Some("exact")),
    (Causality::Output, "discrete", Some("approx")),
    (Causality::Output, "continuous", Some("calculated")),
    (Causality::Output, "continuous", Some("exact")),
    (Causality::Output, "continuous", Some("approx")),
    (Causality::Local, "constant", Some("exact")),
    (Causality::Local, "fixed", Some("calculated")),
    (Causality::Local, "fixed", Some("approx")),
    (Causality::Local, "tunable", Some("calculated")),
    (Causality::Local, "tunable", Some("approx")),
    (Causality::Local, "discrete", Some("calculated")),
    (Causality::Local, "discrete", Some("exact")),
    (Causality::Local, "discrete", Some("approx")),
    (Causality::Local, "continuous", Some("calculated")),
    (Causality::Local, "continuous", Some("exact")),
    (Causality::Local, "continuous", Some("approx")),
    (Causality::Independent, "continuous", None),
];

/// `initial` as written, or the standard's default for the variable's causality and
/// variability (`None` where it has none).
fn initial(v: &ScalarVariable) -> Option<&str> {
    if let Some(i) = &v.initial {
        return Some(i);
    }
    use Causality::*;
    match (v.causality, v.variability.as_str()) {
        (Output | Local, "constant") => Some("exact"),
        (Parameter, "fixed" | "tunable") => Some("exact"),
        (CalculatedParameter | Local, "fixed" | "tunable") => Some("calculated"),
        (Input, "discrete" | "continuous") => Some("exact"),
        (Output | Local, "discrete" | "continuous") => Some("calculated"),
        _ => None,
    }
}

fn at(v: &ScalarVariable) -> String {
    format!("variable {:?} (line {})", v.name, v.line)
}

/// Every problem of `md`, in file order of the rules below.
pub(crate) fn problems(md: &ModelDescription) -> Vec<String> {
    let mut out = Vec::new();
    names_and_aliases(md, &mut out);
    for v in &md.variables {
        variable(v, &mut out);
    }
    structure(md, &mut out);
    out
}

/// Unique names; of the variables sharing a type and a value reference (aliases), at most one
/// with a start value.
fn names_and_aliases(md: &ModelDescription, out: &mut Vec<String>) {
    let mut seen: HashMap<&str, &ScalarVariable> = HashMap::new();
    let mut started: HashMap<(&'static str, u32), &ScalarVariable> = HashMap::new();
    for v in &md.variables {
        if let Some(first) = seen.insert(&v.name, v) {
            out.push(format!(
                "unique names: {} has the name of the variable at line {}",
                at(v),
                first.line
            ));
        }
        let base = match v.kind {
            Kind::Enumeration => Kind::Integer.as_str(),
            k => k.as_str(),
        };
        if v.start.is_some() {
            if let Some(first) = started.insert((base, v.value_reference), v) {
                out.push(format!(
                    "one start value per alias set: {} and {} share {} value reference {} and both have a start value",
                    at(first),
                    at(v),
                    base,
                    v.value_reference
                ));
            }
        }
    }
}

/// Causality, variability and initial; the type a variability allows; start values.
fn variable(v: &ScalarVariable, out: &mut Vec<String>) {
    let initial = initial(v);
    if !LEGAL.contains(&(v.causality, v.variability.as_str(), initial)) {
        out.push(format!(
            "causality/variability/initial: {} has causality=\"{}\", variability=\"{}\" and initial {}, which the standard does not allow",
            at(v),
            v.causality.as_str(),
            v.variability,
            initial.map_or("absent".to_string(), |i| format!("\"{i}\""))
        ));
    }
    if v.kind != Kind::Real && v.variability == "continuous" {
        out.push(format!(
            "continuous variables are Real: {} is {} with variability=\"continuous\"",
            at(v),
            v.kind.with_article()
        ));
    }
    let needs_start =
        matches!(initial, Some("exact" | "approx")) || v.causality == Causality::Input;
    if needs_start && v.start.is_none() {
        out.push(format!("start values: {} has no start value", at(v)));
    }
    if initial == Some("calculated") && v.start.is_some() {
        out.push(format!(
            "start values: {} has initial=\"calculated\" and a start value",
            at(v)
        ));
    }
    if v.causality == Causality::Independent && v.start.is_some() {
        out.push(format!(
            "start values: {} is the independent variable and has a start value",
            at(v)
        ));
    }
}

/// ModelStructure: one output entry per output, derivatives that are derivatives, and the
/// initial unknowns the variables call for.
fn structure(md: &ModelDescription, out: &mut Vec<String>) {
    let variable = |index: usize| index.checked_sub(1).and_then(|i| md.variables.get(i));
    let listed = |entries: &[(usize, usize)], what: &str, out: &mut Vec<String>| {
        let mut set = BTreeSet::new();
        for &(index, line) in entries {
            match variable(index) {
                Some(_) => {
                    set.insert(index);
                }
                None => out.push(format!(
                    "ModelStructure: the {what} entry at line {line} has index {index}, and there are {} variables",
                    md.variables.len()
                )),
            }
        }
        set
    };
    let outputs = listed(&md.structure.outputs, "Outputs", out);
    let expected: BTreeSet<usize> = (1..=md.variables.len())
        .filter(|&i| md.variables[i - 1].causality == Causality::Output)
        .collect();
    for i in expected.symmetric_difference(&outputs) {
        let v = &md.variables[i - 1];
        out.push(if expected.contains(i) {
            format!(
                "ModelStructure/Outputs: {} is an output and is not listed",
                at(v)
            )
        } else {
            format!(
                "ModelStructure/Outputs: {} is listed and is not an output",
                at(v)
            )
        });
    }
    let derivatives = listed(&md.structure.derivatives, "Derivatives", out);
    let mut expected_initial: BTreeSet<usize> = (1..=md.variables.len())
        .filter(|&i| {
            let v = &md.variables[i - 1];
            (v.causality == Causality::Output
                && matches!(initial(v), Some("approx" | "calculated")))
                || v.causality == Causality::CalculatedParameter
        })
        .collect();
    for &i in &derivatives {
        let v = &md.variables[i - 1];
        let Some(state) = v.derivative else {
            out.push(format!(
                "ModelStructure/Derivatives: {} is listed as a derivative and has no derivative attribute",
                at(v)
            ));
            continue;
        };
        for k in [state, i] {
            if variable(k).is_some_and(|w| matches!(initial(w), Some("approx" | "calculated"))) {
                expected_initial.insert(k);
            }
        }
    }
    let initial_unknowns = listed(&md.structure.initial_unknowns, "InitialUnknowns", out);
    for i in expected_initial.symmetric_difference(&initial_unknowns) {
        let v = &md.variables[i - 1];
        out.push(if expected_initial.contains(i) {
            format!("ModelStructure/InitialUnknowns: {} must be listed (an output or calculated parameter computed at initialisation, or a state or derivative so computed) and is not", at(v))
        } else {
            format!("ModelStructure/InitialUnknowns: {} is listed and is not an initial unknown", at(v))
        });
    }
}

#[cfg(test)]
mod tests {
    use crate::ModelDescription;

    const CONTROLLER: &str = include_str!("../../modelDescription/GimbalRateController.xml");
    const PLANT: &str = include_str!("../../modelDescription/GimbalAzimuthPlant.xml");

    fn md(variables: &str, structure: &str) -> ModelDescription {
        ModelDescription::parse(&format!(
            r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
{variables}
  </ModelVariables>
  <ModelStructure>{structure}</ModelStructure>
</fmiModelDescription>"#
        ))
        .unwrap()
    }

    const OK: &str = r#"    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>"#;
    const OK_STRUCTURE: &str = r#"<Outputs><Unknown index="2"/></Outputs><InitialUnknowns><Unknown index="2"/></InitialUnknowns>"#;

    #[test]
    fn the_projects_own_descriptions_and_a_valid_one_pass() {
        for xml in [CONTROLLER, PLANT] {
            assert_eq!(
                ModelDescription::parse(xml).unwrap().problems(),
                Vec::<String>::new()
            );
        }
        assert_eq!(md(OK, OK_STRUCTURE).problems(), Vec::<String>::new());
    }

    fn one_problem(variables: &str, structure: &str, rule: &str, name: &str) {
        let problems = md(variables, structure).problems();
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert!(
            problems[0].starts_with(rule) && problems[0].contains(name),
            "{problems:?}"
        );
    }

    #[test]
    fn each_rule_is_named_with_the_variable_and_its_line() {
        let twice = OK.replace(r#"name="k""#, r#"name="u""#);
        one_problem(&twice, OK_STRUCTURE, "unique names", "\"u\" (line 7)");
        let continuous_parameter = OK.replace(r#" variability="fixed""#, "");
        one_problem(
            &continuous_parameter,
            OK_STRUCTURE,
            "causality/variability/initial",
            "\"k\"",
        );
        let no_start = OK.replace(r#"<Real start="1"/>"#, "<Real/>");
        one_problem(&no_start, OK_STRUCTURE, "start values", "\"k\"");
        let integer = OK.replace(
            r#"causality="output"><Real/>"#,
            r#"causality="output"><Integer/>"#,
        );
        one_problem(
            &integer,
            OK_STRUCTURE,
            "continuous variables are Real",
            "\"y\"",
        );
        one_problem(
            OK,
            "<InitialUnknowns><Unknown index=\"2\"/></InitialUnknowns>",
            "ModelStructure/Outputs",
            "\"y\"",
        );
        one_problem(
            OK,
            "<Outputs><Unknown index=\"2\"/></Outputs>",
            "ModelStructure/InitialUnknowns",
            "\"y\"",
        );
        let alias = OK.replace(r#"valueReference="2""#, r#"valueReference="0""#);
        one_problem(
            &alias,
            OK_STRUCTURE,
            "one start value per alias set",
            "\"k\"",
        );
        let derivative = format!("{OK}\n    <ScalarVariable name=\"der_y\" valueReference=\"3\"><Real/></ScalarVariable>");
        let listed = format!("{OK_STRUCTURE}<Derivatives><Unknown index=\"4\"/></Derivatives>");
        one_problem(
            &derivative,
            &listed,
            "ModelStructure/Derivatives",
            "\"der_y\"",
        );
    }
}
