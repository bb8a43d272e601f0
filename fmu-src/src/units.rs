//! SI units for `<UnitDefinitions>`: base-unit exponents and the display units engineers read.
//! A model's modelDescription lists exactly the units its variable table uses, taken from
//! [`CATALOGUE`].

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

/// A display unit: `display = factor * value`, as FMI 2.0 defines it (no offsets here).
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

const fn base(kg: i8, m: i8, s: i8, a: i8, rad: i8) -> BaseUnit {
    BaseUnit { kg, m, s, a, rad }
}

const fn du(name: &'static str, factor: f64) -> DisplayUnit {
    DisplayUnit { name, factor }
}

const DEG_PER_RAD: f64 = 57.29577951308232;
/// 1 N·m in ounce-force inches (1 ozf·in = 0.028349523125 kg · 9.80665 m/s² · 0.0254 m).
const OZ_IN_PER_N_M: f64 = 141.61193266123496;

/// Every unit an FMU of this layer may use.
pub const CATALOGUE: &[UnitDef] = &[
    UnitDef {
        name: "rad",
        base: base(0, 0, 0, 0, 1),
        display: &[du("deg", DEG_PER_RAD)],
    },
    UnitDef {
        name: "rad/s",
        base: base(0, 0, -1, 0, 1),
        display: &[du("deg/s", DEG_PER_RAD), du("rpm", 9.549296585513721)],
    },
    UnitDef {
        name: "rad/s2",
        base: base(0, 0, -2, 0, 1),
        display: &[du("deg/s2", DEG_PER_RAD)],
    },
    UnitDef {
        name: "rad/s3",
        base: base(0, 0, -3, 0, 1),
        display: &[du("deg/s3", DEG_PER_RAD)],
    },
    UnitDef {
        name: "rad.s",
        base: base(0, 0, 1, 0, 1),
        display: &[du("deg.s", DEG_PER_RAD)],
    },
    UnitDef {
        name: "A/s",
        base: base(0, 0, -1, 1, 0),
        display: &[],
    },
    UnitDef {
        name: "N.m.s",
        base: base(1, 2, -1, 0, 0),
        display: &[],
    },
    UnitDef {
        name: "N.m.s2",
        base: base(1, 2, 0, 0, 0),
        display: &[],
    },
    UnitDef {
        name: "V",
        base: base(1, 2, -3, -1, 0),
        display: &[],
    },
    UnitDef {
        name: "A",
        base: base(0, 0, 0, 1, 0),
        display: &[du("mA", 1000.0)],
    },
    UnitDef {
        name: "N.m",
        base: base(1, 2, -2, 0, 0),
        display: &[du("oz.in", OZ_IN_PER_N_M)],
    },
    UnitDef {
        name: "N.m/A",
        base: base(1, 2, -2, -1, 0),
        display: &[du("oz.in/A", OZ_IN_PER_N_M)],
    },
    UnitDef {
        name: "V.s/rad",
        base: base(1, 2, -2, -1, -1),
        display: &[du("V/krpm", 104.71975511965977)],
    },
    UnitDef {
        name: "N.m.s/rad",
        base: base(1, 2, -1, 0, -1),
        display: &[du("oz.in.s/rad", OZ_IN_PER_N_M)],
    },
    UnitDef {
        name: "Ohm",
        base: base(1, 2, -3, -2, 0),
        display: &[],
    },
    UnitDef {
        name: "H",
        base: base(1, 2, -2, -2, 0),
        display: &[du("mH", 1000.0)],
    },
    UnitDef {
        name: "kg.m2",
        base: base(1, 2, 0, 0, 0),
        display: &[
            du("lb.in.s2", 8.850745791327185),
            du("lb.in2", 3417.171898209399),
        ],
    },
    UnitDef {
        name: "Hz",
        base: base(0, 0, -1, 0, 0),
        display: &[],
    },
    UnitDef {
        name: "s",
        base: base(0, 0, 1, 0, 0),
        display: &[du("ms", 1000.0)],
    },
];

/// The catalogue entry called `name`.
pub fn lookup(name: &str) -> Option<&'static UnitDef> {
    CATALOGUE.iter().find(|u| u.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_factors_are_the_textbook_conversions() {
        let oz_in = lookup("N.m").unwrap().display[0].factor;
        assert!(
            (44.5 / oz_in - 0.31424).abs() < 1e-5,
            "44.5 oz.in/A is 0.31424 N.m/A"
        );
        let lb_in_s2 = lookup("kg.m2").unwrap().display[0].factor;
        assert!(
            (5.7 / lb_in_s2 - 0.644).abs() < 1e-3,
            "5.7 lb.in.s2 is 0.644 kg.m2"
        );
    }

    /// Names that occur more than once, wherever they stand in the list.
    fn repeated<'a>(names: &[&'a str]) -> Vec<&'a str> {
        let mut sorted = names.to_vec();
        sorted.sort_unstable();
        let mut out: Vec<&str> = sorted
            .windows(2)
            .filter(|w| w[0] == w[1])
            .map(|w| w[0])
            .collect();
        out.dedup();
        out
    }

    #[test]
    fn unit_names_are_unique() {
        assert_eq!(
            repeated(&["rad", "V", "A", "V"]),
            ["V"],
            "the check sees a non-adjacent repeat"
        );
        let names: Vec<&str> = CATALOGUE.iter().map(|u| u.name).collect();
        assert_eq!(repeated(&names), Vec::<&str>::new());
    }
}
