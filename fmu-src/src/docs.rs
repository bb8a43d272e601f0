//! documentation/index.html generated from the variable table and the model's own text.

use std::fmt::Write;

use crate::model::{Accessor, FmuModel};
use crate::xml::type_attributes;

/// Escape text for HTML element content and attribute values.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn cell(value: Option<String>) -> String {
    value.map(|v| escape(&v)).unwrap_or_default()
}

/// `value` to six significant digits, without trailing zeros.
fn rounded(value: f64) -> String {
    if value == 0.0 || !value.is_finite() {
        return value.to_string();
    }
    let decimals = 5 - value.abs().log10().floor() as i32;
    if (0..=12).contains(&decimals) {
        let text = format!("{value:.*}", decimals as usize);
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        };
        if text == "-0" {
            "0".into()
        } else {
            text
        }
    } else {
        format!("{value:.5e}")
    }
}

/// A variable's value for the page: the start value, or for a calculated parameter its value
/// at the default parameters once initialised; Reals rounded with their unit and, when they
/// have one, in their display unit too; a choice with its name.
fn value_cell<M>(var: &crate::model::Variable<M>, model: &M) -> String {
    match &var.accessor {
        Accessor::Real {
            unit,
            display_unit,
            get,
            ..
        } => {
            let value = get(model);
            let si = match unit {
                Some(u) => format!("{} {u}", rounded(value)),
                None => rounded(value),
            };
            let shown = unit.and_then(crate::units::lookup).and_then(|u| {
                let name = (*display_unit)?;
                u.display.iter().find(|d| d.name == name)
            });
            match shown {
                Some(d) => format!("{si} ({} {})", rounded(d.factor * value), d.name),
                None => si,
            }
        }
        Accessor::Integer { choices, get, .. } => {
            let value = get(model);
            match usize::try_from(value - 1).ok().and_then(|i| choices.get(i)) {
                Some((name, _)) => format!("{value} ({name})"),
                None => value.to_string(),
            }
        }
        Accessor::Boolean { get, .. } => get(model).to_string(),
    }
}

/// The documentation page shipped inside the FMU.
pub fn index_html<M: FmuModel>() -> String {
    let info = M::info();
    let defaults = M::new();
    let mut initialised = M::new();
    let calculated = initialised.initialize().is_ok();
    let mut html = String::new();
    let title = escape(info.model_name);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{title}</title>\n\
         <style>body{{font-family:sans-serif;margin:1.5em 2em;line-height:1.4}}\
         p,ul,h1,h2,h3{{max-width:60em}}pre{{background:#f4f4f4;padding:.5em;overflow-x:auto}}\
         table{{border-collapse:collapse;width:100%;font-size:90%}}\
         td,th{{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}}\
         th{{background:#eee;position:sticky;top:0}}td.name{{white-space:nowrap}}\
         td.value{{white-space:nowrap}}td.desc{{min-width:24em;overflow-wrap:anywhere}}</style>\n\
         </head>\n<body>\n<h1>{title}</h1>\n<p>{}</p>\n{}\n<h2>Variables</h2>\n\
         <p>Values are in SI units, followed in brackets by the display unit a tool may show. The \
         value column holds each variable's start value; for a calculated parameter, its value \
         at the default parameters once initialised.</p>\n<table>\n\
         <tr><th>value reference</th><th>name</th><th>causality</th><th>type</th>\
         <th>start or value</th><th>min</th><th>max</th><th>description</th></tr>\n",
        escape(info.description),
        info.documentation_html
    );
    for (vr, var) in M::variables().iter().enumerate() {
        let attrs = type_attributes(var, &defaults, crate::FmiVersion::V2);
        let attr = |key: &str| {
            attrs
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| v.clone())
        };
        let value = if attr("start").is_some() {
            value_cell(var, &defaults)
        } else if var.causality == crate::Causality::CalculatedParameter && calculated {
            value_cell(var, &initialised)
        } else {
            String::new()
        };
        let _ = writeln!(
            html,
            "<tr><td>{vr}</td><td class=\"name\"><code>{}</code></td><td>{}</td><td>{}</td>\
             <td class=\"value\">{}</td><td>{}</td><td>{}</td><td class=\"desc\">{}</td></tr>",
            escape(var.name),
            var.causality.as_str(),
            var.base_type().as_str(),
            escape(&value),
            cell(attr("min")),
            cell(attr("max")),
            escape(&var.full_description())
        );
    }
    html.push_str("</table>\n");
    write_choices::<M>(&mut html);
    html.push_str("<h2>Log categories</h2>\n<ul>\n");
    for (name, description) in crate::instance::LOG_CATEGORIES {
        let _ = writeln!(
            html,
            "<li><code>{}</code>: {}</li>",
            escape(name),
            escape(description)
        );
    }
    html.push_str("</ul>\n</body>\n</html>\n");
    html
}

/// What each value of each choice means (the modelDescription names them only).
fn write_choices<M: FmuModel>(html: &mut String) {
    let choices = M::variables().iter().filter_map(|var| match var.accessor {
        Accessor::Integer { choices, .. } if !choices.is_empty() => Some((var.name, choices)),
        _ => None,
    });
    for (k, (name, choices)) in choices.enumerate() {
        if k == 0 {
            html.push_str(
                "<h2>Choices</h2>\n<p>Integer parameters whose values are named (set the number; \
                 masters such as libcosim and Ecos ignore FMI Enumerations).</p>\n",
            );
        }
        let _ = writeln!(html, "<h3><code>{}</code></h3>\n<ul>", escape(name));
        for (value, (item, description)) in choices.iter().enumerate() {
            let _ = writeln!(
                html,
                "<li>{} = <code>{}</code>: {}</li>",
                value + 1,
                escape(item),
                escape(description)
            );
        }
        html.push_str("</ul>\n");
    }
}

#[cfg(test)]
mod tests {
    use super::rounded;

    #[test]
    fn values_are_rounded_to_six_significant_digits() {
        assert_eq!(rounded(0.31424), "0.31424");
        assert_eq!(rounded(18.666666666666668), "18.6667");
        assert_eq!(rounded(57.29577951308232), "57.2958");
        assert_eq!(rounded(-1e-4), "-0.0001");
        assert_eq!(rounded(1e-9), "1.00000e-9");
        assert_eq!(rounded(28.0), "28");
        assert_eq!(rounded(0.0), "0");
    }
}
