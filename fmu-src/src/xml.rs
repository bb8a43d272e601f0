//! modelDescription.xml generated from a model's variable table (quick-xml).

use std::io;

use quick_xml::Writer;

use crate::instance::{count, rows, Kind};
use crate::model::{Accessor, Causality, FmuModel, Role, Variable};
use crate::units::{self, UnitDef};
use crate::version::FmiVersion;

/// What the `<ModelExchange>` element promises; the export layer implements exactly this.
const ME_CAPABILITIES: &[(&str, &str)] = &[
    ("needsExecutionTool", "false"),
    ("completedIntegratorStepNotNeeded", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    ("canNotUseMemoryManagementFunctions", "true"),
    ("canGetAndSetFMUstate", "true"),
    ("canSerializeFMUstate", "true"),
    ("providesDirectionalDerivative", "true"),
];

/// What the `<CoSimulation>` element promises; the export layer implements exactly this.
const CAPABILITIES: &[(&str, &str)] = &[
    ("needsExecutionTool", "false"),
    ("canHandleVariableCommunicationStepSize", "true"),
    ("canInterpolateInputs", "false"),
    ("maxOutputDerivativeOrder", "0"),
    ("canRunAsynchronuously", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    ("canNotUseMemoryManagementFunctions", "true"),
    ("canGetAndSetFMUstate", "true"),
    ("canSerializeFMUstate", "true"),
    ("providesDirectionalDerivative", "true"),
];

/// Placeholder hashed in place of the GUID when the GUID itself is derived.
pub(crate) const GUID_PLACEHOLDER: &str = "{00000000-0000-0000-0000-000000000000}";

/// Namespace for the name-based (v5) UUIDs of this project's FMUs.
pub(crate) const GUID_NAMESPACE: uuid::Uuid =
    uuid::Uuid::from_u128(0x6a1e_3c2d_8f4b_4e7a_9d51_0c3b_7e2f_a914);

/// The FMU's GUID: a v5 UUID of its modelDescription, so any change to the variable table,
/// units or capabilities gives a new GUID and old states or descriptions are refused.
pub fn guid<M: FmuModel>() -> String {
    derived_token(&render::<M>(GUID_PLACEHOLDER))
}

/// The GUID or instantiation token of a description rendered with the placeholder in its
/// place: a v5 UUID of that text.
pub(crate) fn derived_token(body: &str) -> String {
    format!(
        "{{{}}}",
        uuid::Uuid::new_v5(&GUID_NAMESPACE, body.as_bytes()).hyphenated()
    )
}

/// The complete modelDescription.xml for `M`.
pub fn model_description<M: FmuModel>() -> String {
    render::<M>(&guid::<M>())
}

/// Format a real number so that it reads back to the same f64.
pub fn real_to_string(value: f64) -> String {
    format!("{value:?}")
}

fn render<M: FmuModel>(guid: &str) -> String {
    render_document(guid, write_document::<M>)
}

/// A document written by `write` with `token` (GUID or instantiation token), after the XML
/// declaration.
pub(crate) fn render_document(
    token: &str,
    write: fn(&mut Writer<Vec<u8>>, &str) -> io::Result<()>,
) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    write(&mut w, token).expect("writing to a Vec cannot fail");
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    xml.push_str(std::str::from_utf8(&w.into_inner()).expect("quick-xml writes UTF-8"));
    xml.push('\n');
    xml
}

fn write_document<M: FmuModel>(w: &mut Writer<Vec<u8>>, guid: &str) -> io::Result<()> {
    let info = M::info();
    let generation_tool = concat!("fmu-src ", env!("CARGO_PKG_VERSION"));
    let indicators = count::<M>(Kind::EventIndicator).to_string();
    w.create_element("fmiModelDescription")
        .with_attributes([
            ("fmiVersion", "2.0"),
            ("modelName", info.model_name),
            ("guid", guid),
            ("description", info.description),
            ("author", info.author),
            ("version", info.version),
            ("generationTool", generation_tool),
            ("variableNamingConvention", "structured"),
            ("numberOfEventIndicators", &indicators),
        ])
        .write_inner_content(|w| {
            if info.model_exchange {
                w.create_element("ModelExchange")
                    .with_attribute(("modelIdentifier", info.model_identifier))
                    .with_attributes(ME_CAPABILITIES.iter().copied())
                    .write_empty()?;
            }
            w.create_element("CoSimulation")
                .with_attribute(("modelIdentifier", info.model_identifier))
                .with_attributes(CAPABILITIES.iter().copied())
                .write_empty()?;
            write_units::<M>(w)?;
            write_log_categories(w)?;
            write_default_experiment::<M>(w)?;
            write_variables::<M>(w)?;
            write_structure::<M>(w)
        })?;
    Ok(())
}

/// The units the variable table uses, in order of first use, from the catalogue.
pub(crate) fn used_units<M: FmuModel>() -> Vec<&'static UnitDef> {
    let mut units: Vec<&'static UnitDef> = Vec::new();
    for var in M::variables() {
        if let Accessor::Real {
            unit: Some(name), ..
        } = var.accessor
        {
            let unit = units::lookup(name).unwrap_or_else(|| {
                panic!(
                    "{}: unit {name:?} is not in fmu_src::units::CATALOGUE",
                    var.name
                )
            });
            if !units.iter().any(|u| u.name == name) {
                units.push(unit);
            }
        }
    }
    units
}

pub(crate) fn write_units<M: FmuModel>(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    w.create_element("UnitDefinitions")
        .write_inner_content(|w| {
            for unit in used_units::<M>() {
                w.create_element("Unit")
                    .with_attribute(("name", unit.name))
                    .write_inner_content(|w| {
                        let b = unit.base;
                        let exps = [
                            ("kg", b.kg),
                            ("m", b.m),
                            ("s", b.s),
                            ("A", b.a),
                            ("rad", b.rad),
                        ];
                        let attrs: Vec<(&str, String)> = exps
                            .iter()
                            .filter(|(_, e)| *e != 0)
                            .map(|(n, e)| (*n, e.to_string()))
                            .collect();
                        w.create_element("BaseUnit")
                            .with_attributes(attrs.iter().map(|(n, v)| (*n, v.as_str())))
                            .write_empty()?;
                        for d in unit.display {
                            w.create_element("DisplayUnit")
                                .with_attribute(("name", d.name))
                                .with_attribute(("factor", real_to_string(d.factor).as_str()))
                                .write_empty()?;
                        }
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
}

pub(crate) fn write_log_categories(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    w.create_element("LogCategories").write_inner_content(|w| {
        for (name, description) in crate::instance::LOG_CATEGORIES {
            w.create_element("Category")
                .with_attributes([("name", *name), ("description", *description)])
                .write_empty()?;
        }
        Ok(())
    })?;
    Ok(())
}

pub(crate) fn write_default_experiment<M: FmuModel>(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    let e = M::info().default_experiment;
    let values = [
        ("startTime", e.start_time),
        ("stopTime", e.stop_time),
        ("tolerance", e.tolerance),
        ("stepSize", e.step_size),
    ]
    .map(|(n, v)| (n, real_to_string(v)));
    w.create_element("DefaultExperiment")
        .with_attributes(values.iter().map(|(n, v)| (*n, v.as_str())))
        .write_empty()?;
    Ok(())
}

/// The `initial` attribute implied by causality (FMI 2.0 table of legal combinations).
pub(crate) fn initial_of(causality: Causality) -> Option<&'static str> {
    match causality {
        Causality::Parameter => Some("exact"),
        Causality::CalculatedParameter | Causality::Output | Causality::Local => Some("calculated"),
        Causality::Input | Causality::Independent => None,
    }
}

/// Whether the variable carries a start value.
pub(crate) fn has_start(causality: Causality) -> bool {
    matches!(causality, Causality::Parameter | Causality::Input)
}

/// The attributes of a variable's type element (`unit`, `displayUnit`, `min`, `max`, `start`).
pub(crate) fn type_attributes<M: FmuModel>(
    var: &Variable<M>,
    defaults: &M,
    version: FmiVersion,
) -> Vec<(&'static str, String)> {
    let start = has_start(var.causality);
    let mut attrs = Vec::new();
    match &var.accessor {
        Accessor::Real {
            unit,
            display_unit,
            min,
            max,
            get,
            ..
        } => {
            attrs.extend(unit.map(|u| ("unit", u.to_string())));
            attrs.extend(display_unit.map(|u| ("displayUnit", u.to_string())));
            attrs.extend(min.map(|v| ("min", real_to_string(v))));
            attrs.extend(max.map(|v| ("max", real_to_string(v))));
            if let Role::Derivative(state) = var.role {
                // FMI 2.0 refers to the state by its 1-based index, FMI 3.0 by value reference.
                let reference = match version {
                    FmiVersion::V2 => index_of::<M>(state),
                    FmiVersion::V3 => index_of::<M>(state) - 1,
                };
                attrs.push(("derivative", reference.to_string()));
            }
            if start {
                attrs.push(("start", real_to_string(get(defaults))));
            }
        }
        Accessor::Integer { min, max, get, .. } => {
            attrs.extend(min.map(|v| ("min", v.to_string())));
            attrs.extend(max.map(|v| ("max", v.to_string())));
            if start {
                attrs.push(("start", get(defaults).to_string()));
            }
        }
        Accessor::Boolean { get, .. } => {
            if start {
                attrs.push(("start", get(defaults).to_string()));
            }
        }
    }
    attrs
}

/// The attributes both versions give a variable itself: name, value reference, description,
/// causality, variability and `initial`.
pub(crate) fn variable_attributes<M>(vr: usize, var: &Variable<M>) -> Vec<(&'static str, String)> {
    let mut attrs = vec![
        ("name", var.name.to_string()),
        ("valueReference", vr.to_string()),
        ("description", var.full_description()),
        ("causality", var.causality.as_str().to_string()),
        ("variability", var.variability().as_str().to_string()),
    ];
    attrs.extend(initial_of(var.causality).map(|i| ("initial", i.to_string())));
    attrs
}

fn write_variables<M: FmuModel>(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    let defaults = M::new();
    w.create_element("ModelVariables")
        .write_inner_content(|w| {
            for (vr, var) in M::variables().iter().enumerate() {
                let attrs = variable_attributes(vr, var);
                let type_attrs = type_attributes(var, &defaults, FmiVersion::V2);
                w.create_element("ScalarVariable")
                    .with_attributes(attrs.iter().map(|(n, v)| (*n, v.as_str())))
                    .write_inner_content(|w| {
                        w.create_element(var.base_type().as_str())
                            .with_attributes(type_attrs.iter().map(|(n, v)| (*n, v.as_str())))
                            .write_empty()?;
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
}

/// 1-based index of the variable called `name` (ModelStructure refers to variables by it).
pub(crate) fn index_of<M: FmuModel>(name: &str) -> usize {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("variable table names unknown variable {name:?}"))
        + 1
}

/// Whether the variable is an initial unknown (FMI 2.0 section 2.2.8): an output or a local
/// state or derivative computed at initialisation, or a calculated parameter.
pub(crate) fn is_initial_unknown<M>(var: &Variable<M>) -> bool {
    let calculated = initial_of(var.causality) == Some("calculated");
    match var.causality {
        Causality::Output | Causality::CalculatedParameter => calculated,
        _ => calculated && matches!(var.role, Role::State { .. } | Role::Derivative(_)),
    }
}

fn write_structure<M: FmuModel>(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    let vars = M::variables();
    w.create_element("ModelStructure")
        .write_inner_content(|w| {
            w.create_element("Outputs").write_inner_content(|w| {
                for (i, var) in vars.iter().enumerate() {
                    if var.causality != Causality::Output {
                        continue;
                    }
                    let deps: Vec<String> = var
                        .direct_inputs
                        .iter()
                        .map(|n| index_of::<M>(n).to_string())
                        .collect();
                    w.create_element("Unknown")
                        .with_attribute(("index", (i + 1).to_string().as_str()))
                        .with_attribute(("dependencies", deps.join(" ").as_str()))
                        .write_empty()?;
                }
                Ok(())
            })?;
            // The schema wants at least one <Unknown> in a <Derivatives>.
            if M::info().model_exchange && count::<M>(Kind::Derivative) > 0 {
                w.create_element("Derivatives").write_inner_content(|w| {
                    for var in rows::<M>(Kind::Derivative) {
                        w.create_element("Unknown")
                            .with_attribute(("index", index_of::<M>(var.name).to_string().as_str()))
                            .write_empty()?;
                    }
                    Ok(())
                })?;
            }
            w.create_element("InitialUnknowns")
                .write_inner_content(|w| {
                    for (i, var) in vars.iter().enumerate() {
                        if is_initial_unknown(var) {
                            w.create_element("Unknown")
                                .with_attribute(("index", (i + 1).to_string().as_str()))
                                .write_empty()?;
                        }
                    }
                    Ok(())
                })?;
            Ok(())
        })?;
    Ok(())
}

/// Whether the committed modelDescription at `path` keeps the ModelStructure rules and is what
/// the code generates (a test of each FMU crate calls this, so a stale committed file fails the
/// build's tests).
pub fn check_committed<M: FmuModel>(path: &std::path::Path) -> Result<(), String> {
    committed_is::<M>(path, &model_description::<M>())
}

/// Whether the committed description at `path` keeps the ModelStructure rules and is
/// `generated`.
pub(crate) fn committed_is<M: FmuModel>(
    path: &std::path::Path,
    generated: &str,
) -> Result<(), String> {
    let committed =
        std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    crate::structure::check::<M>(&committed)?;
    if committed == generated {
        Ok(())
    } else {
        Err(format!(
            "{} is stale: run scripts/describe and commit the result",
            path.display()
        ))
    }
}
