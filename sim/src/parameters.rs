//! Parameter assignments `NAME = VALUE`: read from SSP parameter-value files, checked against
//! the plant's physics, and split between the plant and the controller.

use std::path::Path;

use gimbal_physics::{DriveParams, PlantParam};

use crate::error::{Error, Result, Setting};

/// Parameter assignments by name, applied in order (a later one wins): what a user, a
/// parameter file or a model interface names.
pub type Assignments = Vec<(String, f64)>;

/// Plant parameter values by their typed ids, applied in order (a later one wins): what the
/// diagnoses find and calibrate.
pub type PlantValues = Vec<(PlantParam, f64)>;

/// `values` as named assignments, for a model interface or a parameter file.
pub fn named(values: &[(PlantParam, f64)]) -> Assignments {
    values
        .iter()
        .map(|(p, v)| (p.name().to_string(), *v))
        .collect()
}

/// Parameters from an optional `.ssv` file followed by the `set` overrides.
pub fn with_file(file: Option<&Path>, set: &[(String, f64)]) -> Result<Assignments> {
    let mut all = match file {
        Some(path) => crate::ssp::read_ssv(path)?,
        None => Vec::new(),
    };
    all.extend(set.iter().cloned());
    Ok(all)
}

/// The value the last assignment of `name` in `set` gives, if any.
pub fn last_value<K: PartialEq<N>, N: ?Sized>(set: &[(K, f64)], name: &N) -> Option<f64> {
    set.iter().rev().find(|(n, _)| n == name).map(|(_, v)| *v)
}

/// The plant's parameters with `overrides` applied and checked.
pub fn plant_params(overrides: &[(String, f64)]) -> Result<DriveParams> {
    let mut params = DriveParams::default();
    for (name, value) in overrides {
        params.set(plant_param(name)?, *value);
    }
    params
        .validate()
        .map_err(|e| Error::setting(Setting::Set, format!(": {e}")))?;
    Ok(params)
}

/// The plant parameter a user calls `name`; an error names the closest ones.
pub fn plant_param(name: &str) -> Result<PlantParam> {
    name.parse().map_err(|e| {
        let near = fmi_master::closest(name, PlantParam::names());
        let message = match near.is_empty() {
            true => format!(": {e}"),
            false => format!(
                ": {name:?} is no plant parameter; did you mean {}?",
                near.join(", ")
            ),
        };
        Error::setting(Setting::Set, message)
    })
}

/// Plant assignments by their typed ids; an error names a name that is no plant parameter's.
pub fn typed(assignments: &[(String, f64)]) -> Result<PlantValues> {
    assignments
        .iter()
        .map(|(name, value)| Ok((plant_param(name)?, *value)))
        .collect()
}

/// Plant parameters, and the rest: parameters of the controller (its FMU refuses, by name,
/// what it does not have).
pub fn split_plant_controller(all: &[(String, f64)]) -> (Assignments, Assignments) {
    all.iter()
        .cloned()
        .partition(|(name, _)| PlantParam::named(name).is_some())
}

/// Assignments with each name once, at its first place, with its last value (a refined
/// finding replaces the value it was seeded with).
pub fn last_wins<K: PartialEq>(assignments: Vec<(K, f64)>) -> Vec<(K, f64)> {
    let mut out = Vec::with_capacity(assignments.len());
    for (name, value) in assignments {
        match out.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = value,
            None => out.push((name, value)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_misspelt_plant_parameter_gets_the_closest_names() {
        let e = plant_params(&[("load.inertai".into(), 1.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean load.inertia"), "{e}");
        let e = plant_params(&[("zzz".into(), 1.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("known: amp.gain"), "{e}");
    }

    #[test]
    fn the_last_value_of_a_name_wins_at_its_first_place() {
        let a: Assignments = vec![("a".into(), 1.0), ("b".into(), 2.0), ("a".into(), 3.0)];
        assert_eq!(last_wins(a), vec![("a".into(), 3.0), ("b".into(), 2.0)]);
    }

    #[test]
    fn plant_and_controller_parameters_are_told_apart() {
        let all = vec![("load.inertia".into(), 1.0), ("sample_time".into(), 1e-3)];
        let (plant, controller) = split_plant_controller(&all);
        assert_eq!(plant, vec![("load.inertia".to_string(), 1.0)]);
        assert_eq!(controller, vec![("sample_time".to_string(), 1e-3)]);
        let e = plant_params(&[("motor.resistance".into(), -1.0)]).unwrap_err();
        assert!(e.to_string().contains("motor.resistance"), "{e}");
    }
}
