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

/// The documentation page shipped inside the FMU.
pub fn index_html<M: FmuModel>() -> String {
    let info = M::info();
    let defaults = M::new();
    let mut html = String::new();
    let title = escape(info.model_name);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{title}</title>\n\
         <style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:2px 6px;text-align:left}}</style>\n\
         </head>\n<body>\n<h1>{title}</h1>\n<p>{}</p>\n{}\n<h2>Variables</h2>\n\
         <p>Values are in SI units; the display unit is what tools may show.</p>\n<table>\n\
         <tr><th>value reference</th><th>name</th><th>causality</th><th>type</th><th>unit</th>\
         <th>display unit</th><th>start</th><th>min</th><th>max</th><th>description</th></tr>\n",
        escape(info.description),
        info.documentation_html
    );
    for (vr, var) in M::variables().iter().enumerate() {
        let attrs = type_attributes(var, &defaults);
        let attr = |key: &str| {
            attrs
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| v.clone())
        };
        let (unit, display, start, min, max) = (
            attr("unit"),
            attr("displayUnit"),
            attr("start"),
            attr("min"),
            attr("max"),
        );
        let _ = writeln!(
            html,
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(var.name),
            var.causality.as_str(),
            var.base_type().as_str(),
            cell(unit),
            cell(display),
            cell(start),
            cell(min),
            cell(max),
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
