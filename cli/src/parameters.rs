//! Both FMUs' parameters as their models declare them: the vocabulary the Python package
//! names parameters by (`gimbal_fmi.PlantParam.FRICTION_VISCOUS`), so that no Python source
//! spells a parameter's name.

use gimbal_physics::{ParamKind, ParamSpec};

/// One parameter of either FMU, as its model's declaration has it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DeclaredParameter {
    /// The FMU that has it: GimbalAzimuthPlant or GimbalRateController.
    pub model: &'static str,
    /// Its typed id in the code (`FrictionViscous`).
    pub id: String,
    /// Its dotted name, the FMU's variable (`friction.viscous`).
    pub name: &'static str,
    /// `real`, `integer`, `boolean` (a flag too) or `choice`.
    pub kind: &'static str,
    /// A choice's value names, value 1 first (empty otherwise).
    pub choices: Vec<&'static str>,
    /// The SI unit, if any.
    pub unit: Option<&'static str>,
    /// The unit a user reads it in, if another.
    pub display_unit: Option<&'static str>,
    /// The lowest value the physics allows (SI).
    pub min: Option<f64>,
    /// The highest value the physics allows (SI).
    pub max: Option<f64>,
    /// What it is.
    pub doc: &'static str,
}

/// The declaration `table` of `model`'s parameters, one entry per row.
fn declared<P: Copy + std::fmt::Debug>(
    model: &'static str,
    table: &'static [ParamSpec<P>],
) -> impl Iterator<Item = DeclaredParameter> {
    table.iter().map(move |spec| {
        let (kind, choices) = match spec.kind {
            ParamKind::Real => ("real", Vec::new()),
            ParamKind::Integer => ("integer", Vec::new()),
            ParamKind::Boolean | ParamKind::Flag => ("boolean", Vec::new()),
            ParamKind::Choice(values) => ("choice", values.iter().map(|(name, _)| *name).collect()),
        };
        DeclaredParameter {
            model,
            id: format!("{:?}", spec.id),
            name: spec.name,
            kind,
            choices,
            unit: spec.unit,
            display_unit: spec.display_unit,
            min: spec.min,
            max: spec.max,
            doc: spec.doc,
        }
    })
}

/// Every parameter of the plant FMU, then of the controller FMU, in declaration order.
pub fn declared_parameters() -> Vec<DeclaredParameter> {
    declared("GimbalAzimuthPlant", &gimbal_physics::params::PARAMETERS)
        .chain(declared(
            "GimbalRateController",
            &gimbal_controller::CONTROLLER_PARAMETERS,
        ))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use gimbal_physics::PlantParam;

    #[test]
    fn each_parameter_is_listed_once_under_its_id() {
        let all = declared_parameters();
        let viscous = all.iter().find(|p| p.id == "FrictionViscous").unwrap();
        assert_eq!(viscous.name, PlantParam::FrictionViscous.name());
        assert_eq!(viscous.model, "GimbalAzimuthPlant");
        let law = all.iter().find(|p| p.id == "Law").unwrap();
        assert_eq!((law.kind, law.choices[0]), ("choice", "classical"));
        let mut names: Vec<_> = all.iter().map(|p| (p.model, p.name)).collect();
        names.dedup();
        assert_eq!(names.len(), all.len());
    }
}
