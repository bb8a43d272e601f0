//! SI unit definitions for `<UnitDefinitions>`: base-unit exponents and display units.

/// Exponents of the SI base units (and rad) that make up a unit, as FMI 2.0 `<BaseUnit>` has them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BaseUnit {
    /// kilogram exponent
    pub kg: i8,
    /// metre exponent
    pub m: i8,
    /// second exponent
    pub s: i8,
    /// ampere exponent
    pub a: i8,
    /// radian exponent
    pub rad: i8,
}

/// A display unit: `display = factor * value + offset`, as FMI 2.0 defines it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayUnit {
    /// Name shown to users (`deg`, `rpm`, `oz.in`).
    pub name: &'static str,
    /// Multiplier from the SI unit to the display unit.
    pub factor: f64,
}

/// One `<Unit>`: an SI unit, its base-unit exponents and its display units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDef {
    /// Unit name as variables refer to it (`rad/s`, `N.m`).
    pub name: &'static str,
    /// Its SI base-unit exponents.
    pub base: BaseUnit,
    /// Units a tool may show instead.
    pub display: &'static [DisplayUnit],
}
