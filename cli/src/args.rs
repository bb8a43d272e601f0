//! Argument parsing shared by the commands.

/// Parse `NAME=VALUE` (for `--set`); `true` and `false` are 1 and 0.
pub fn parse_assignment(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("--set {text:?}: expected NAME=VALUE"))?;
    let value = match value.trim() {
        "true" => 1.0,
        "false" => 0.0,
        v => v
            .parse::<f64>()
            .map_err(|_| format!("--set {name}: {v:?} is not a number"))?,
    };
    Ok((name.trim().to_string(), value))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_parse_numbers_and_booleans_and_name_what_is_wrong() {
        assert_eq!(parse_assignment("a.b = 2.5"), Ok(("a.b".into(), 2.5)));
        assert_eq!(parse_assignment("x=true"), Ok(("x".into(), 1.0)));
        assert!(parse_assignment("x").unwrap_err().contains("NAME=VALUE"));
        assert!(parse_assignment("x=y").unwrap_err().contains("x"));
    }
}
