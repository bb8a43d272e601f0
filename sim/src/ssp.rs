//! SSP 1.0 files: parameter-value sets (`.ssv`) and the closed-loop system package (`.ssp`:
//! `SystemStructure.ssd` with both FMUs as resources), for fmpy's `simulate_ssp` or any SSP tool.

use std::io::Write;
use std::path::Path;

use gimbal_physics::{ParamKind, PlantParam};
use quick_xml::Writer;
use zip::write::SimpleFileOptions;

const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// A parameter value of an `.ssv` file.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// ssv:Real
    Real(f64),
    /// ssv:Integer (also for the controller's choices, by value)
    Integer(i32),
    /// ssv:Boolean
    Boolean(bool),
}

impl Value {
    /// A value of the plant parameter `param`, typed as its declaration says (switches as
    /// booleans, choices and counts as integers).
    pub fn of(param: PlantParam, x: f64) -> Value {
        match param.kind() {
            ParamKind::Real => Value::Real(x),
            ParamKind::Boolean => Value::Boolean(x != 0.0),
            ParamKind::Integer | ParamKind::Choice(_) | ParamKind::Flag => {
                Value::Integer(x.round() as i32)
            }
        }
    }
}

fn io(e: std::io::Error) -> String {
    e.to_string()
}

/// The finished XML document with its declaration.
fn document(w: Writer<Vec<u8>>) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{}\n",
        String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8")
    )
}

/// The text of a parameter set `name` with `parameters`.
pub fn parameter_set(name: &str, parameters: &[(String, Value)]) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.create_element("ssv:ParameterSet")
        .with_attributes([
            ("xmlns:ssc", SSC),
            ("xmlns:ssv", SSV),
            ("version", "1.0"),
            ("name", name),
        ])
        .write_inner_content(|w| {
            w.create_element("ssv:Parameters")
                .write_inner_content(|w| {
                    for (pname, value) in parameters {
                        w.create_element("ssv:Parameter")
                            .with_attribute(("name", pname.as_str()))
                            .write_inner_content(|w| {
                                let (tag, text) = match value {
                                    Value::Real(v) => ("ssv:Real", format!("{v:?}")),
                                    Value::Integer(v) => ("ssv:Integer", v.to_string()),
                                    Value::Boolean(v) => ("ssv:Boolean", v.to_string()),
                                };
                                w.create_element(tag)
                                    .with_attribute(("value", text.as_str()))
                                    .write_empty()?;
                                Ok(())
                            })?;
                    }
                    Ok(())
                })?;
            Ok(())
        })
        .expect("writing to a Vec cannot fail");
    document(w)
}

/// Plant parameter values as SSP values, typed as their declaration says.
pub fn plant_values(values: &[(PlantParam, f64)]) -> Vec<(String, Value)> {
    values
        .iter()
        .map(|(p, x)| (p.name().to_string(), Value::of(*p, *x)))
        .collect()
}

/// Write a parameter set to `path`.
pub fn write_ssv(path: &Path, name: &str, parameters: &[(String, Value)]) -> Result<(), String> {
    crate::output::write_file(path, parameter_set(name, parameters))
}

/// A connector of the system or of a component: name, kind.
type Connector = (&'static str, &'static str);

const SYSTEM: &[Connector] = &[
    ("rate_cmd", "input"),
    ("omega", "output"),
    ("omega_meas", "output"),
    ("u_cmd", "output"),
];
const CONTROLLER: &[Connector] = &[
    ("rate_cmd", "input"),
    ("omega_meas", "input"),
    ("omega_gyro", "input"),
    ("theta", "input"),
    ("u_cmd", "output"),
];
const PLANT: &[Connector] = &[
    ("u_cmd", "input"),
    ("theta", "output"),
    ("omega", "output"),
    ("omega_meas", "output"),
    ("omega_gyro", "output"),
];
/// (start element, start connector, end element, end connector); "" is the system itself.
type Connection = (&'static str, &'static str, &'static str, &'static str);

/// The rate loop's connections between its two components.
const CONNECTIONS: &[Connection] = &[
    ("plant", "omega_meas", "controller", "omega_meas"),
    ("plant", "omega_gyro", "controller", "omega_gyro"),
    ("plant", "theta", "controller", "theta"),
    ("controller", "u_cmd", "plant", "u_cmd"),
];
/// The connections to the system's own connectors (the `--system-inputs` variant).
const SYSTEM_CONNECTIONS: &[Connection] = &[
    ("", "rate_cmd", "controller", "rate_cmd"),
    ("plant", "omega", "", "omega"),
    ("plant", "omega_meas", "", "omega_meas"),
    ("controller", "u_cmd", "", "u_cmd"),
];
/// The parameter set bound to the controller, by the name SSP masters that apply a set only
/// when it is named (Ecos) are given.
pub const PARAMETER_SET: &str = "parameters";
/// The controller's parameters as bound to its component: names as the FMU's.
const BOUND_SSV: &str = "resources/controller.ssv";
/// The same parameters named `controller.*`, as fmpy's `simulate_ssp` wants its `parameter_set`.
const PREFIXED_SSV: &str = "resources/parameters.ssv";

fn connectors(w: &mut Writer<Vec<u8>>, list: &[Connector]) -> std::io::Result<()> {
    w.create_element("ssd:Connectors")
        .write_inner_content(|w| {
            for (name, kind) in list {
                w.create_element("ssd:Connector")
                    .with_attributes([("name", *name), ("kind", *kind)])
                    .write_inner_content(|w| {
                        w.create_element("ssc:Real").write_empty()?;
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
}

/// `ssd:Connection` elements, leaving out the element attribute on the system's side.
fn connections(w: &mut Writer<Vec<u8>>, list: &[Connection]) -> std::io::Result<()> {
    for (se, sc, ee, ec) in list {
        let mut attrs = Vec::new();
        if !se.is_empty() {
            attrs.push(("startElement", *se));
        }
        attrs.push(("startConnector", *sc));
        if !ee.is_empty() {
            attrs.push(("endElement", *ee));
        }
        attrs.push(("endConnector", *ec));
        w.create_element("ssd:Connection")
            .with_attributes(attrs)
            .write_empty()?;
    }
    Ok(())
}

/// `SystemStructure.ssd` of the rate loop, the controller's parameters bound to its component.
/// With `system_inputs`, the system has connectors (`rate_cmd` in; `omega`, `omega_meas`,
/// `u_cmd` out), for masters that drive inputs only through them (fmpy's `simulate_ssp`);
/// without, every connection joins two components, since libcosim and Ecos reject one without
/// `startElement`/`endElement`, and `rate_cmd` is set on the controller's variable.
pub fn system_structure(system_inputs: bool) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.create_element("ssd:SystemStructureDescription")
        .with_attributes([
            ("xmlns:ssc", SSC),
            ("xmlns:ssd", SSD),
            ("version", "1.0"),
            ("name", "GimbalRateLoop"),
        ])
        .write_inner_content(|w| {
            w.create_element("ssd:System")
                .with_attribute(("name", "RateLoop"))
                .write_inner_content(|w| {
                    if system_inputs {
                        connectors(w, SYSTEM)?;
                    }
                    w.create_element("ssd:Elements").write_inner_content(|w| {
                        component(
                            w,
                            "controller",
                            "resources/GimbalRateController.fmu",
                            CONTROLLER,
                            Some(BOUND_SSV),
                        )?;
                        component(w, "plant", "resources/GimbalAzimuthPlant.fmu", PLANT, None)
                    })?;
                    w.create_element("ssd:Connections")
                        .write_inner_content(|w| {
                            connections(w, CONNECTIONS)?;
                            if system_inputs {
                                connections(w, SYSTEM_CONNECTIONS)?;
                            }
                            Ok(())
                        })?;
                    Ok(())
                })?;
            Ok(())
        })
        .expect("writing to a Vec cannot fail");
    document(w)
}

/// One FMU component with its connectors and, if given, the parameter file bound to it.
fn component(
    w: &mut Writer<Vec<u8>>,
    name: &str,
    fmu: &str,
    list: &[Connector],
    bound: Option<&str>,
) -> std::io::Result<()> {
    w.create_element("ssd:Component")
        .with_attributes([
            ("name", name),
            ("type", "application/x-fmu-sharedlibrary"),
            ("source", fmu),
        ])
        .write_inner_content(|w| {
            connectors(w, list)?;
            if let Some(source) = bound {
                w.create_element("ssd:ParameterBindings")
                    .write_inner_content(|w| {
                        w.create_element("ssd:ParameterBinding")
                            .with_attribute(("source", source))
                            .write_empty()?;
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
}

/// Write the `.ssp` package: the system structure, both FMUs, and the controller's parameters,
/// bound to its component (`resources/controller.ssv`, set [`PARAMETER_SET`]) and, named
/// `controller.*`, as `resources/parameters.ssv` for fmpy's `simulate_ssp`, which applies no
/// binding.
pub fn write_ssp(
    out: &Path,
    fmu_dir: &Path,
    parameters: &[(String, Value)],
    system_inputs: bool,
) -> Result<(), String> {
    crate::output::write_atomically(out, |partial| {
        write_package(partial, out, fmu_dir, parameters, system_inputs)
    })
}

/// [`write_ssp`] into the file `partial`, errors naming `out`.
fn write_package(
    partial: &Path,
    out: &Path,
    fmu_dir: &Path,
    parameters: &[(String, Value)],
    system_inputs: bool,
) -> Result<(), String> {
    let err = |e: String| format!("{}: {e}", out.display());
    let file = std::fs::File::create(partial).map_err(|e| err(e.to_string()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let prefixed: Vec<(String, Value)> = parameters
        .iter()
        .map(|(n, v)| (format!("controller.{n}"), v.clone()))
        .collect();
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "SystemStructure.ssd".into(),
            system_structure(system_inputs).into_bytes(),
        ),
        (
            BOUND_SSV.into(),
            parameter_set(PARAMETER_SET, parameters).into_bytes(),
        ),
        (
            PREFIXED_SSV.into(),
            parameter_set(PARAMETER_SET, &prefixed).into_bytes(),
        ),
    ];
    for fmu in ["GimbalRateController.fmu", "GimbalAzimuthPlant.fmu"] {
        let path = fmu_dir.join(fmu);
        let bytes = std::fs::read(&path)
            .map_err(|e| format!("{}: {e} (run scripts/build first)", path.display()))?;
        entries.push((format!("resources/{fmu}"), bytes));
    }
    for (name, bytes) in entries {
        zip.start_file(name, options)
            .map_err(|e| err(e.to_string()))?;
        zip.write_all(&bytes).map_err(|e| err(io(e)))?;
    }
    zip.finish().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Read the parameters of an `.ssv` file: names and values (booleans as 0/1).
pub fn read_ssv(path: &Path) -> Result<Vec<(String, f64)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut out = Vec::new();
    let mut name: Option<String> = None;
    loop {
        let event = reader
            .read_event()
            .map_err(|e| format!("{}: byte {}: {e}", path.display(), reader.buffer_position()))?;
        match event {
            quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                let attr = |key: &str| fmi_master::attribute(&e, key);
                match e.name().as_ref() {
                    "ssv:Parameter" => name = attr("name"),
                    kind @ ("ssv:Real" | "ssv:Integer" | "ssv:Boolean" | "ssv:Enumeration"
                    | "ssv:String") => {
                        let (Some(n), Some(v)) = (name.take(), attr("value")) else {
                            continue;
                        };
                        let choice = gimbal_controller::choice_value(
                            n.strip_prefix("controller.").unwrap_or(&n),
                            &v,
                        );
                        let value = match (kind, v.as_str(), choice) {
                            ("ssv:Boolean", "true", _) => 1.0,
                            ("ssv:Boolean", "false", _) => 0.0,
                            (_, _, Some(choice)) => choice
                                .map_err(|e| format!("{}: parameter {e}", path.display()))?
                                as f64,
                            (_, v, None) => v.parse::<f64>().map_err(|_| {
                                format!("{}: parameter {n}: {v:?} is not a number", path.display())
                            })?,
                        };
                        out.push((n, value));
                    }
                    _ => {}
                }
            }
            quick_xml::events::Event::Eof => break,
            _ => {}
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_ssv_file_names_the_controller_choices_in_any_spelling() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.ssv");
        let parameter = |name: &str, kind: &str, value: &str| {
            format!(r#"<ssv:Parameter name="{name}"><ssv:{kind} value="{value}"/></ssv:Parameter>"#)
        };
        let body = [
            parameter("law", "Enumeration", "pole-placement"),
            parameter("controller.feedback", "String", "gyro"),
            parameter("classical.filterset", "Integer", "2"),
            parameter("load.inertia", "Real", "1.2"),
            parameter("compliance.enabled", "Boolean", "true"),
        ]
        .concat();
        std::fs::write(
            &path,
            format!(r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p"><ssv:Parameters>{body}</ssv:Parameters></ssv:ParameterSet>"#),
        )
        .unwrap();
        let read = read_ssv(&path).unwrap();
        let names: Vec<(&str, f64)> = read.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        assert_eq!(
            names,
            [
                ("law", 2.0),
                ("controller.feedback", 2.0),
                ("classical.filterset", 2.0),
                ("load.inertia", 1.2),
                ("compliance.enabled", 1.0)
            ]
        );
        std::fs::write(
            &path,
            parameter("law", "String", "pid")
                .replace("<ssv:Parameter ", "<ssv:Parameters><ssv:Parameter "),
        )
        .unwrap();
        let wrong = read_ssv(&path).unwrap_err();
        assert!(
            wrong.contains("p.ssv") && wrong.contains("law") && wrong.contains("lqr (3)"),
            "{wrong}"
        );
    }
}
