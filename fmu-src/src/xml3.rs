//! The FMI 3.0 modelDescription.xml, generated from the same variable table as the FMI 2.0 one
//! (units, log categories and the default experiment are written by the same code): typed
//! variable elements, value references in the model structure, the independent variable time
//! at [`time_reference`], and an instantiation token derived from the description itself.

use std::io;

use quick_xml::Writer;

use crate::instance::{rows, Kind};
use crate::model::{time_reference, Causality, FmuModel, Role, Variable};
use crate::version::FmiVersion;
use crate::xml::{
    derived_token, is_initial_unknown, render_document, type_attributes, variable_attributes,
    write_default_experiment, write_log_categories, write_units, GUID_PLACEHOLDER,
};

/// What both interface elements promise; the export layer implements exactly this.
const COMMON_CAPABILITIES: &[(&str, &str)] = &[
    ("needsExecutionTool", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    ("canGetAndSetFMUState", "true"),
    ("canSerializeFMUState", "true"),
    ("providesDirectionalDerivatives", "true"),
    ("providesAdjointDerivatives", "true"),
    ("providesPerElementDependencies", "false"),
];

/// What `<ModelExchange>` promises beside [`COMMON_CAPABILITIES`].
const ME_CAPABILITIES: &[(&str, &str)] = &[
    ("providesEvaluateDiscreteStates", "true"),
    ("needsCompletedIntegratorStep", "true"),
];

/// What `<CoSimulation>` promises beside [`COMMON_CAPABILITIES`] and `mightReturnEarlyFromDoStep` (the
/// model's [`crate::ModelInfo::early_return`]): steps of any length, event mode for a master that
/// asks for it, no intermediate update (so no early return after one).
const CS_CAPABILITIES: &[(&str, &str)] = &[
    ("maxOutputDerivativeOrder", "0"),
    ("providesIntermediateUpdate", "false"),
    ("canReturnEarlyAfterIntermediateUpdate", "false"),
    ("hasEventMode", "true"),
    ("providesEvaluateDiscreteStates", "false"),
    ("canHandleVariableCommunicationStepSize", "true"),
];

/// The FMU's instantiation token: a v5 UUID of its FMI 3.0 modelDescription (see
/// [`crate::xml::guid`]).
pub fn instantiation_token<M: FmuModel>() -> String {
    derived_token(&render_document(GUID_PLACEHOLDER, write_document::<M>))
}

/// The complete FMI 3.0 modelDescription.xml for `M`.
pub fn model_description<M: FmuModel>() -> String {
    render_document(&instantiation_token::<M>(), write_document::<M>)
}

/// The knowns an unknown depends on, as the model structure declares them: an output on its
/// direct inputs and (under Model Exchange) on every continuous state; `None` for every other
/// variable, which is declared to depend on all knowns.
pub fn dependencies<M: FmuModel>(var: &Variable<M>) -> Option<Vec<u32>> {
    if var.causality != Causality::Output {
        return None;
    }
    let mut knowns: Vec<u32> = var
        .direct_inputs
        .iter()
        .map(|name| reference_of::<M>(name))
        .collect();
    if M::info().model_exchange {
        knowns.extend(rows::<M>(Kind::State).map(|state| reference_of::<M>(state.name)));
    }
    Some(knowns)
}

/// Every known of the model: its inputs and, under Model Exchange, its continuous states.
pub fn all_knowns<M: FmuModel>() -> Vec<u32> {
    let vars = M::variables();
    (0..vars.len() as u32)
        .filter(|&vr| {
            let var = &vars[vr as usize];
            var.causality == Causality::Input
                || (M::info().model_exchange && matches!(var.role, Role::State { .. }))
        })
        .collect()
}

/// The value reference of the row called `name`.
fn reference_of<M: FmuModel>(name: &str) -> u32 {
    crate::xml::index_of::<M>(name) as u32 - 1
}

fn write_document<M: FmuModel>(w: &mut Writer<Vec<u8>>, token: &str) -> io::Result<()> {
    let info = M::info();
    let generation_tool = concat!("fmu-src ", env!("CARGO_PKG_VERSION"));
    w.create_element("fmiModelDescription")
        .with_attributes([
            ("fmiVersion", FmiVersion::V3.as_str()),
            ("modelName", info.model_name),
            ("instantiationToken", token),
            ("description", info.description),
            ("author", info.author),
            ("version", info.version),
            ("generationTool", generation_tool),
            ("variableNamingConvention", "structured"),
        ])
        .write_inner_content(|w| {
            if info.model_exchange {
                w.create_element("ModelExchange")
                    .with_attribute(("modelIdentifier", info.model_identifier))
                    .with_attributes(COMMON_CAPABILITIES.iter().copied())
                    .with_attributes(ME_CAPABILITIES.iter().copied())
                    .write_empty()?;
            }
            w.create_element("CoSimulation")
                .with_attribute(("modelIdentifier", info.model_identifier))
                .with_attributes(COMMON_CAPABILITIES.iter().copied())
                .with_attributes(CS_CAPABILITIES.iter().copied())
                .with_attribute(("mightReturnEarlyFromDoStep", bool_text(info.early_return)))
                .write_empty()?;
            write_units::<M>(w)?;
            write_log_categories(w)?;
            write_default_experiment::<M>(w)?;
            write_variables::<M>(w)?;
            write_structure::<M>(w)
        })?;
    Ok(())
}

/// An `xs:boolean` attribute value.
fn bool_text(value: bool) -> &'static str {
    if value {
        "true"
    } else {
        "false"
    }
}

/// The FMI 3.0 element of a variable's type.
pub fn element_of<M>(var: &Variable<M>) -> &'static str {
    var.base_type().as_str3()
}

fn write_variables<M: FmuModel>(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    let defaults = M::new();
    let time = time_reference::<M>().to_string();
    w.create_element("ModelVariables")
        .write_inner_content(|w| {
            w.create_element("Float64")
                .with_attributes([
                    ("name", "time"),
                    ("valueReference", time.as_str()),
                    ("description", "Simulation time (s)"),
                    ("causality", "independent"),
                    ("variability", "continuous"),
                ])
                .write_empty()?;
            for (vr, var) in M::variables().iter().enumerate() {
                let mut attrs = variable_attributes(vr, var);
                attrs.extend(type_attributes(var, &defaults, FmiVersion::V3));
                if let Role::State { nominal, .. } = var.role {
                    attrs.push(("nominal", crate::xml::real_to_string(nominal)));
                }
                w.create_element(element_of(var))
                    .with_attributes(attrs.iter().map(|(n, v)| (*n, v.as_str())))
                    .write_empty()?;
            }
            Ok(())
        })?;
    Ok(())
}

/// One `<Output>`, `<ContinuousStateDerivative>`, `<InitialUnknown>` or `<EventIndicator>`.
fn write_unknown(
    w: &mut Writer<Vec<u8>>,
    element: &str,
    vr: usize,
    dependencies: Option<Vec<u32>>,
) -> io::Result<()> {
    let reference = vr.to_string();
    let mut unknown = w
        .create_element(element)
        .with_attribute(("valueReference", reference.as_str()));
    let listed = dependencies.map(|knowns| {
        knowns
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(" ")
    });
    if let Some(listed) = &listed {
        unknown = unknown.with_attribute(("dependencies", listed.as_str()));
    }
    unknown.write_empty()?;
    Ok(())
}

fn write_structure<M: FmuModel>(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    let vars = M::variables();
    let me = M::info().model_exchange;
    w.create_element("ModelStructure")
        .write_inner_content(|w| {
            for (vr, var) in vars.iter().enumerate() {
                if var.causality == Causality::Output {
                    write_unknown(w, "Output", vr, dependencies::<M>(var))?;
                }
            }
            for (vr, var) in vars.iter().enumerate() {
                if me && matches!(var.role, Role::Derivative(_)) {
                    write_unknown(w, "ContinuousStateDerivative", vr, None)?;
                }
            }
            for (vr, var) in vars.iter().enumerate() {
                if is_initial_unknown(var) {
                    write_unknown(w, "InitialUnknown", vr, None)?;
                }
            }
            for (vr, var) in vars.iter().enumerate() {
                if me && matches!(var.role, Role::EventIndicator) {
                    write_unknown(w, "EventIndicator", vr, None)?;
                }
            }
            Ok(())
        })?;
    Ok(())
}

/// Whether the committed FMI 3.0 modelDescription at `path` keeps the ModelStructure rules and
/// is what the code generates (see [`crate::xml::check_committed`]).
pub fn check_committed<M: FmuModel>(path: &std::path::Path) -> Result<(), String> {
    crate::xml::committed_is::<M>(path, &model_description::<M>())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Doubler;

    #[test]
    fn the_fmi3_description_declares_time_and_refers_by_value_reference() {
        let xml = model_description::<Doubler>();
        let time = format!(
            "<Float64 name=\"time\" valueReference=\"{}\"",
            time_reference::<Doubler>()
        );
        assert!(xml.contains(&time), "{xml}");
        assert!(xml.contains("fmiVersion=\"3.0\""), "{xml}");
        assert!(xml.contains(&format!(
            "instantiationToken=\"{}\"",
            instantiation_token::<Doubler>()
        )));
        assert!(
            xml.contains("derivative=\"3\""),
            "der(s) names state s by its value reference 3: {xml}"
        );
        assert_ne!(
            instantiation_token::<Doubler>(),
            crate::xml::guid::<Doubler>()
        );
    }
}
