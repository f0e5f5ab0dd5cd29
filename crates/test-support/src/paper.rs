//! The reference values printed in Zuo & Nayfeh (2003), section 4: the Table 2 car's nominal
//! suspension parameters, Table 3 and eq. (39). One set of keys, labels and units for every
//! test: the keys are those of `vehicle_models::Report::row` and of `suspension paper --json`
//! (`designs.<column>.rms.<key>`, `paper.table3.<column>.<key>`), the labels and units those
//! the `suspension paper` table prints.

/// One row of Table 3: the paper's value in each of its three columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table3Row {
    /// Row key (`h2_norm`, `seat_acceleration`, ...).
    pub key: &'static str,
    /// Label as printed by `suspension paper`.
    pub label: &'static str,
    /// Unit of the value, the paper's (and the report's) display unit.
    pub unit: &'static str,
    /// Optimal active (static output feedback) design.
    pub active: f64,
    /// Optimal passive design (eq. 39).
    pub passive: f64,
    /// Nominal passive design (Table 2).
    pub nominal: f64,
}

/// A column of Table 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// Optimal active (static output feedback) design.
    Active,
    /// Optimal passive design (eq. 39).
    Passive,
    /// Nominal passive design (Table 2).
    Nominal,
}

impl Column {
    /// The three columns in the paper's order.
    pub const ALL: [Column; 3] = [Column::Active, Column::Passive, Column::Nominal];

    /// The column's key in `suspension paper --json` (`designs.<key>`, `paper.table3.<key>`).
    pub fn json_key(self) -> &'static str {
        match self {
            Column::Active => "optimal_active",
            Column::Passive => "optimal_passive",
            Column::Nominal => "nominal_passive",
        }
    }
}

impl Table3Row {
    /// The paper's value in column `c`.
    pub fn value(&self, c: Column) -> f64 {
        match c {
            Column::Active => self.active,
            Column::Passive => self.passive,
            Column::Nominal => self.nominal,
        }
    }
}

const fn row(
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    [active, passive, nominal]: [f64; 3],
) -> Table3Row {
    Table3Row {
        key,
        label,
        unit,
        active,
        passive,
        nominal,
    }
}

/// Table 3 of the paper (8-DOF full car of Table 2, 30 m/s, class B road), in its row order.
pub const TABLE3: [Table3Row; 9] = [
    row("h2_norm", "Total H2 norm", "-", [5.853, 6.652, 7.142]),
    row(
        "seat_acceleration",
        "RMS acceleration (ISO-weighted)",
        "m/s^2",
        [0.1976, 0.2275, 0.2296],
    ),
    row(
        "travel_front",
        "RMS suspension travel, front ave.",
        "mm",
        [4.781, 5.083, 6.542],
    ),
    row(
        "travel_rear",
        "RMS suspension travel, rear ave.",
        "mm",
        [3.308, 3.837, 5.186],
    ),
    row(
        "contact_force_front",
        "RMS norm. contact force, front ave.",
        "%",
        [8.764, 8.827, 9.565],
    ),
    row(
        "contact_force_rear",
        "RMS norm. contact force, rear ave.",
        "%",
        [8.708, 11.342, 12.075],
    ),
    row("heave", "RMS heave velocity", "cm/s", [2.282, 3.078, 3.693]),
    row(
        "pitch",
        "RMS pitch rate",
        "1e-2 rad/s",
        [0.450, 1.002, 0.789],
    ),
    row("roll", "RMS roll rate", "1e-2 rad/s", [3.683, 4.468, 5.195]),
];

/// The Table 3 row with key `key`.
///
/// # Panics
/// If there is no such row (a typo in a test).
pub fn table3(key: &str) -> &'static Table3Row {
    TABLE3
        .iter()
        .find(|r| r.key == key)
        .unwrap_or_else(|| panic!("Table 3 has no row `{key}`"))
}

/// A named passive suspension parameter (per wheel, left = right).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Name (`kf`, `cf`, `kr`, `cr`), as in the passive structure and the JSON documents.
    pub name: &'static str,
    /// Value in SI units.
    pub value: f64,
    /// Unit of the value.
    pub unit: &'static str,
}

const fn param(name: &'static str, value: f64, unit: &'static str) -> Parameter {
    Parameter { name, value, unit }
}

/// Eq. (39): the optimal passive parameters at 30 m/s, in the order `kf, cf, kr, cr`.
pub const EQ39: [Parameter; 4] = [
    param("kf", 17358.0, "N/m"),
    param("cf", 2380.0, "N s/m"),
    param("kr", 19181.0, "N/m"),
    param("cr", 2429.0, "N s/m"),
];

/// Table 2: the nominal passive parameters, in the order `kf, cf, kr, cr`.
pub const TABLE2_NOMINAL: [Parameter; 4] = [
    param("kf", 20984.8, "N/m"),
    param("cf", 1306.0, "N s/m"),
    param("kr", 19121.7, "N/m"),
    param("cr", 1470.0, "N s/m"),
];

/// The values of a parameter list, `[kf, cf, kr, cr]`.
pub const fn values(p: &[Parameter; 4]) -> [f64; 4] {
    [p[0].value, p[1].value, p[2].value, p[3].value]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique_and_lookup_finds_them() {
        for (i, r) in TABLE3.iter().enumerate() {
            assert_eq!(table3(r.key), r);
            assert!(TABLE3[..i].iter().all(|o| o.key != r.key));
        }
        assert_eq!(table3("h2_norm").value(Column::Passive), 6.652);
        assert_eq!(values(&EQ39), [17358.0, 2380.0, 19181.0, 2429.0]);
        let names: Vec<_> = TABLE2_NOMINAL.iter().map(|p| p.name).collect();
        assert_eq!(names, EQ39.iter().map(|p| p.name).collect::<Vec<_>>());
    }

    #[test]
    #[should_panic(expected = "no row `pitch_rate`")]
    fn unknown_key_panics_with_its_name() {
        let _ = table3("pitch_rate");
    }
}
