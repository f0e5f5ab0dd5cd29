"""The reference values printed in Zuo & Nayfeh (2003), section 4, for the Python tests: the
single Python copy of crates/test-support/src/paper.rs (eq. 39, Table 2's nominal suspension,
Table 3's H2 norms). Keep the two in step; the keys are the same."""

# Eq. (39): the optimal passive parameters at 30 m/s (N/m, N s/m).
EQ39 = {"kf": 17358.0, "cf": 2380.0, "kr": 19181.0, "cr": 2429.0}

# Table 2: the nominal passive parameters (N/m, N s/m).
TABLE2_NOMINAL = {"kf": 20984.8, "cf": 1306.0, "kr": 19121.7, "cr": 1470.0}

# Table 3, row `h2_norm`: the total H2 norm of each column.
H2_NORM = {"optimal_active": 5.853, "optimal_passive": 6.652, "nominal_passive": 7.142}
