//! The text report of the paper's main job, beside Table 3 and eq. (39).

use std::fmt::Write;
use suspension_study::paper::{PaperRun, EQ39, TABLE3};

fn rel(ours: f64, paper: f64) -> f64 {
    100.0 * (ours - paper) / paper
}

/// The report printed by `suspension` / `suspension paper`.
pub fn render(run: &PaperRun) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Zuo & Nayfeh (2003), section 4: 8-DOF full car of Table 2 at V = 30 m/s on a class B road"
    );
    let _ = writeln!(s, "(Gr = 16e-7 m^2/(cycle/m), cutoff 0.005 cycle/m, [4/4] Pade wheelbase delay, ISO filter of eq. 13,");
    let _ = writeln!(
        s,
        " paper weights; 28 states, y = 8 deflections and rates, z = 12 weighted outputs)"
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "Table 3. Performance: this implementation (ours) beside the paper, relative difference in %");
    let _ = writeln!(
        s,
        "{:<37} {:<11}| {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7}",
        "", "", "active", "", "", "passive", "", "", "nominal", "", ""
    );
    let _ = writeln!(
        s,
        "{:<37} {:<11}| {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7}",
        "row", "unit", "ours", "paper", "diff%", "ours", "paper", "diff%", "ours", "paper", "diff%"
    );
    let _ = writeln!(s, "{}", "-".repeat(37 + 1 + 11 + 3 * 28));
    for (key, label, unit, pa, pp, pn) in TABLE3 {
        let a = run.active.reports[0].row(key).unwrap_or(f64::NAN);
        let p = run.passive.reports[0].row(key).unwrap_or(f64::NAN);
        let n = run.nominal.reports[0].row(key).unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "{:<37} {:<11}| {:>8.4} {:>8.4} {:>+7.2} | {:>8.4} {:>8.4} {:>+7.2} | {:>8.4} {:>8.4} {:>+7.2}",
            label, unit, a, pa, rel(a, pa), p, pp, rel(p, pp), n, pn, rel(n, pn)
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Eq. (39). Optimal passive parameters at 30 m/s (per wheel, left = right)"
    );
    let _ = writeln!(
        s,
        "{:<6} {:>12} {:>12} {:>8}  unit",
        "", "ours", "paper", "diff%"
    );
    for (name, paper, unit) in EQ39 {
        let i = run.passive.names.iter().position(|n| n == name);
        let ours = i.map_or(f64::NAN, |i| run.passive.values[i]);
        let _ = writeln!(
            s,
            "{:<6} {:>12.1} {:>12.1} {:>+8.3}  {}",
            name,
            ours,
            paper,
            rel(ours, paper),
            unit
        );
    }
    let _ = writeln!(s);
    for d in [&run.passive, &run.active] {
        if let Some(o) = &d.outcome {
            let _ = writeln!(
                s,
                "{}: {:?}, {} iterations, {} evaluations, max |dJ/dθ| = {:.2e}",
                d.name,
                o.termination,
                o.iterations,
                o.evaluations,
                o.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()))
            );
        }
    }
    let h2p = run.passive.reports[0].h2_norm;
    let h2a = run.active.reports[0].h2_norm;
    let _ = writeln!(
        s,
        "The active static output feedback lowers the H2 norm by {:.1} % against the optimal passive design (paper: 12.0 % by its Table 3, \"approximately 10 %\" in its text).",
        100.0 * (h2p - h2a) / h2p
    );
    s
}
