//! Criterion bench of one cost + gradient evaluation of a ~200-state isolation network (a
//! double-deck bus with 72 seats, a driver's cab and a rear engine on mounts, on four axles)
//! against static-output-feedback plants of the same size.
//!
//! The network is generated in code as a TOML string (seeded, deterministic):
//! - the bus: a rigid body (heave, roll, pitch) on four axles of unsprung point masses; even
//!   axles carry `k | c | b` suspensions (inerters: `D22 ≠ 0`), odd axles a series top mount
//!   `series(kt, k | c)` (a first-order internal node: ratio gains `k / c`, `kt / c`); each
//!   wheel is driven through a `k | c` tyre by the base displacement of its own road
//!   (eight white-velocity excitations);
//! - 18 rows of 4 seats (point masses on `k | c` suspensions, rates tied per row);
//! - a rear engine (6 DOF) on three three-axis mounts and a cab (heave, roll, pitch) on four
//!   `k | c` mounts;
//! - outputs: the cab's ISO 2631-1 Wk-weighted vertical acceleration, three seat
//!   accelerations, the four left suspension deflections, two seat deflections and the force
//!   the mounts transmit to the cab.
//!
//! Sizes (the design plant, bench A): n = 204 states, nw = 8 disturbances, m = nu = 105
//! controls, nz = 11 cost rows, p = ny = 206 measurements, 58 parameters, 185 monomial terms
//! (185 distinct gain entries). The plain network (bench B1: inerters and top mounts removed,
//! every element `k | c`, `D22 = 0`) has n = 200, m = 101, p = 202, 54 parameters. Bench B2 is
//! a seeded random stable plant with exactly the sizes of A, `D22 = 0`, and a `LinearStructure`
//! of 58 free parameters driving the same 185 gain entries.
//!
//! Every bench alternates between two nearby `θ` so that the evaluator's cache (it reuses the
//! factorization at an unchanged `θ`) never short-cuts an evaluation.
//!
//! Run: `cargo bench -p isolation-networks --bench networks`.

use criterion::{criterion_group, criterion_main, Criterion};
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;
use std::hint::black_box;
use structured_h2::{Evaluator, GainStructure, LinearStructure, Transform};

/// Axle positions along the bus (m, front first).
const AXLES: [f64; 4] = [4.5, 1.5, -3.0, -5.5];
/// Rows of four seats.
const SEAT_ROWS: usize = 18;

/// The network as TOML. `plain`: every suspension `k | c` (no inerter, no series top mount).
fn network_toml(plain: bool) -> String {
    let mut r = ChaCha8Rng::seed_from_u64(200);
    let mut t = String::new();
    let mut points = String::new();
    let mut bodies = String::new();
    let mut bases = String::new();
    let mut elements = String::new();
    let mut mounts = String::new();
    let mut excitations = String::new();
    let mut outputs = String::new();
    let z = "[0.0, 0.0, 1.0]";
    writeln!(t, "[network]\nname = \"bus_200\"\n").unwrap();

    // The bus body and its axles.
    writeln!(
        bodies,
        "[bodies.bus]\nmass = 12000.0\nprincipal = [15000.0, 140000.0, 145000.0]\n\
         cg = [0.0, 0.0, 0.0]\ndofs = [\"z\", \"roll\", \"pitch\"]\n"
    )
    .unwrap();
    for (i, &x) in AXLES.iter().enumerate() {
        for (s, y) in [("l", 1.0), ("r", -1.0)] {
            let w = format!("wheel_{i}_{s}");
            let mass = 450.0 + 100.0 * r.random::<f64>();
            writeln!(
                bodies,
                "[bodies.{w}]\nmass = {mass}\ndirection = {z}\nposition = [{x}, {y}, -0.4]\n"
            )
            .unwrap();
            writeln!(
                points,
                "bus_susp_{i}_{s} = {{ body = \"bus\", at = [{x}, {y}, 0.0] }}"
            )
            .unwrap();
            writeln!(bases, "[bases.road_{i}_{s}]\ndirection = {z}\n").unwrap();
            let k = format!("{{ start = 3.0e5, min = 5.0e4, max = 1.0e6, tie = \"k_ax{i}\" }}");
            let c = format!("{{ start = 2.0e4, min = 1.0e3, max = 1.0e5, tie = \"c_ax{i}\" }}");
            let (law, extra) = if plain {
                ("k | c", String::new())
            } else if i % 2 == 0 {
                (
                    "k | c | b",
                    format!(", b = {{ start = 150.0, tie = \"b_ax{i}\" }}"),
                )
            } else {
                (
                    "series(kt, k | c)",
                    format!(
                        ", kt = {{ start = 2.0e6, min = 5.0e5, max = 5.0e6, tie = \"kt_ax{i}\" }}"
                    ),
                )
            };
            writeln!(
                elements,
                "[[elements]]\nname = \"susp_{i}_{s}\"\nfrom = \"{w}\"\nto = \"bus_susp_{i}_{s}\"\n\
                 direction = {z}\nlaw = \"{law}\"\ncoefficients = {{ k = {k}, c = {c}{extra} }}\n"
            )
            .unwrap();
            writeln!(
                elements,
                "[[elements]]\nname = \"tyre_{i}_{s}\"\nfrom = \"road_{i}_{s}\"\nto = \"{w}\"\n\
                 direction = {z}\nspring = 1.0e6\ndamper = 500.0\n"
            )
            .unwrap();
            writeln!(
                excitations,
                "[[excitations]]\nname = \"road_{i}_{s}\"\nkind = \"base_displacement\"\n\
                 base = \"road_{i}_{s}\"\nspectrum = \"white_velocity\"\nintensity = 2.53e-4\n\
                 cutoff_hz = 0.01\n"
            )
            .unwrap();
        }
    }

    // Seats: rows of four point masses on `k | c`, rates tied per row.
    for row in 0..SEAT_ROWS {
        let x = 4.0 - 9.0 * row as f64 / (SEAT_ROWS - 1) as f64;
        for (col, y) in [-0.9, -0.45, 0.45, 0.9].into_iter().enumerate() {
            let name = format!("seat_{row}_{col}");
            let mass = 70.0 + 30.0 * r.random::<f64>();
            writeln!(
                bodies,
                "[bodies.{name}]\nmass = {mass}\ndirection = {z}\nposition = [{x}, {y}, 0.8]\n"
            )
            .unwrap();
            writeln!(
                points,
                "bus_{name} = {{ body = \"bus\", at = [{x}, {y}, 0.4] }}"
            )
            .unwrap();
            writeln!(
                elements,
                "[[elements]]\nname = \"{name}\"\nfrom = \"bus_{name}\"\nto = \"{name}\"\n\
                 direction = {z}\n\
                 spring = {{ start = 8.0e3, min = 1.0e3, max = 1.0e5, tie = \"k_seat{row}\" }}\n\
                 damper = {{ start = 500.0, min = 10.0, max = 2.0e4, tie = \"c_seat{row}\" }}\n"
            )
            .unwrap();
        }
    }

    // The rear engine on three three-axis mounts (side rates tied).
    writeln!(
        bodies,
        "[bodies.engine]\nmass = 800.0\nprincipal = [60.0, 120.0, 110.0]\ncg = [-5.0, 0.0, 0.3]\n"
    )
    .unwrap();
    for (j, (at, tie)) in [
        ([-4.6, 0.4, 0.1], "side"),
        ([-4.6, -0.4, 0.1], "side"),
        ([-5.6, 0.0, 0.0], "rear"),
    ]
    .into_iter()
    .enumerate()
    {
        let at = format!("[{}, {}, {}]", at[0], at[1], at[2]);
        writeln!(points, "engine_m{j} = {{ body = \"engine\", at = {at} }}").unwrap();
        writeln!(points, "bus_engine_m{j} = {{ body = \"bus\", at = {at} }}").unwrap();
        let k = |axis: &str, start: f64| {
            format!("{{ start = {start:e}, min = 2.0e4, max = 2.0e6, tie = \"k_{tie}_{axis}\" }}")
        };
        writeln!(
            mounts,
            "[[mounts]]\nname = \"engine_m{j}\"\nfrom = \"engine_m{j}\"\nto = \"bus_engine_m{j}\"\n\
             stiffness = [{}, {}, {}]\ndamping = [1500.0, 1500.0, 2000.0]\n",
            k("u", 3.0e5),
            k("v", 2.0e5),
            k("w", 4.0e5)
        )
        .unwrap();
    }

    // The cab (heave, roll, pitch) on four `k | c` mounts.
    writeln!(
        bodies,
        "[bodies.cab]\nmass = 600.0\nprincipal = [300.0, 400.0, 350.0]\ncg = [5.2, 0.0, 1.2]\n\
         dofs = [\"z\", \"roll\", \"pitch\"]\n"
    )
    .unwrap();
    for (j, (x, y)) in [(4.8, 0.7), (4.8, -0.7), (5.6, 0.7), (5.6, -0.7)]
        .into_iter()
        .enumerate()
    {
        writeln!(
            points,
            "cab_m{j} = {{ body = \"cab\", at = [{x}, {y}, 0.9] }}"
        )
        .unwrap();
        writeln!(
            points,
            "bus_cab_m{j} = {{ body = \"bus\", at = [{x}, {y}, 0.9] }}"
        )
        .unwrap();
        let pair = if j < 2 { "front" } else { "rear" };
        writeln!(
            elements,
            "[[elements]]\nname = \"cab_m{j}\"\nfrom = \"bus_cab_m{j}\"\nto = \"cab_m{j}\"\n\
             direction = {z}\n\
             spring = {{ start = 5.0e4, min = 5.0e3, max = 5.0e5, tie = \"k_cab_{pair}\" }}\n\
             damper = {{ start = 2.0e3, min = 1.0e2, max = 2.0e4, tie = \"c_cab_{pair}\" }}\n"
        )
        .unwrap();
    }

    // Outputs.
    let mut out = |name: &str, body: &str| {
        writeln!(outputs, "[[outputs]]\nname = \"{name}\"\n{body}\n").unwrap();
    };
    out(
        "cab_wk",
        &format!("kind = \"acceleration\"\npoint = \"cab\"\ndirection = {z}\nweighting = \"wk\""),
    );
    for row in [0, SEAT_ROWS / 2, SEAT_ROWS - 1] {
        out(
            &format!("seat_{row}_acc"),
            &format!("kind = \"acceleration\"\npoint = \"seat_{row}_1\"\ndirection = {z}"),
        );
    }
    for i in 0..AXLES.len() {
        out(
            &format!("susp_{i}_travel"),
            &format!("kind = \"deflection\"\nelement = \"susp_{i}_l\"\nweight = 1.0e2"),
        );
    }
    for row in [0, SEAT_ROWS - 1] {
        out(
            &format!("seat_{row}_travel"),
            &format!("kind = \"deflection\"\nelement = \"seat_{row}_0\"\nweight = 1.0e2"),
        );
    }
    out(
        "cab_force",
        &format!("kind = \"transmitted_force\"\nbody = \"cab\"\ndirection = {z}\nweight = 1.0e-6"),
    );

    format!("{t}{bodies}[points]\n{points}\n{bases}{elements}{mounts}{excitations}{outputs}")
}

/// A nearby `θ` (relative step 1e-6) so that alternating evaluations refactor every time.
fn nudge(theta: &[f64]) -> Vec<f64> {
    theta.iter().map(|&t| t + 1e-6 * t.abs().max(1.0)).collect()
}

/// A seeded random stable plant with the sizes of `like`, `D22 = 0`, and a linear structure of
/// `n_params` free parameters driving the `entries` of the gain (round robin), with its `θ`.
fn random_sof(
    like: &GeneralizedPlant,
    n_params: usize,
    entries: &[(usize, usize)],
) -> (GeneralizedPlant, LinearStructure, Vec<f64>) {
    let mut r = ChaCha8Rng::seed_from_u64(201);
    let mut randn = |rows: usize, cols: usize, s: f64| {
        DMatrix::from_fn(rows, cols, |_, _| s * r.random_range(-1.0..1.0))
    };
    let (n, nw, nu, nz, ny) = (
        like.n_states(),
        like.n_disturbances(),
        like.n_controls(),
        like.n_costs(),
        like.n_measurements(),
    );
    let m = randn(n, n, 1.0);
    let a = &m - DMatrix::identity(n, n) * (m.norm() + 1.0);
    let plant = GeneralizedPlant::from_eq14(
        a,
        randn(n, nw, 1.0),
        randn(n, nu, 0.1),
        randn(nz, n, 1.0),
        randn(nz, nu, 0.3),
        randn(ny, n, 0.1),
    )
    .unwrap();
    let mut groups = vec![Vec::new(); n_params];
    for (k, &(row, col)) in entries.iter().enumerate() {
        let coeff = if k % 2 == 0 { 1.0 } else { -1.0 };
        groups[k % n_params].push((row, col, coeff));
    }
    let mut s = LinearStructure::new(nu, ny);
    for (j, g) in groups.into_iter().enumerate() {
        s.add(format!("p{j}"), Transform::Free, g).unwrap();
    }
    let theta = (0..n_params).map(|j| 0.5 + 0.05 * j as f64).collect();
    (plant, s, theta)
}

/// Times `cost_and_gradient`, alternating between `theta` and a nudged copy; the cost must be
/// finite (checked once, outside the timed loop).
fn bench_eval(
    c: &mut Criterion,
    name: &str,
    plant: &GeneralizedPlant,
    structure: &dyn GainStructure,
    theta: &[f64],
) {
    let mut ev = Evaluator::new(plant, structure).unwrap();
    let thetas = [theta.to_vec(), nudge(theta)];
    let mut grad = vec![0.0; structure.n_params()];
    for th in &thetas {
        let j = ev.cost_and_gradient(th, &mut grad).unwrap();
        assert!(
            j.is_finite() && j > 0.0,
            "{name}: cost {j} at the bench point"
        );
        assert!(grad.iter().all(|g| g.is_finite()), "{name}: gradient");
    }
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            k ^= 1;
            let j = ev
                .cost_and_gradient(black_box(&thetas[k]), &mut grad)
                .unwrap();
            black_box(j + grad[0])
        })
    });
}

fn benches(c: &mut Criterion) {
    let net = isolation_networks::parse(&network_toml(false), "bus_200").unwrap();
    let np = net.plant().unwrap();
    assert!(!np.plant.d22_is_zero(), "the design network has inerters");
    let plain = isolation_networks::parse(&network_toml(true), "bus_200_plain").unwrap();
    let pp = plain.plant().unwrap();
    assert!(pp.plant.d22_is_zero(), "the plain network has no inerter");

    let mut entries: Vec<(usize, usize)> = np
        .structure
        .terms()
        .iter()
        .map(|t| (t.row, t.col))
        .collect();
    entries.sort_unstable();
    entries.dedup();
    let (rp, rs, rtheta) = random_sof(&np.plant, np.theta0.len(), &entries);

    bench_eval(
        c,
        "A network n~200 (inerters, series mounts) cost+gradient",
        &np.plant,
        &np.structure,
        &np.theta0,
    );
    bench_eval(
        c,
        "B1 plain k|c network n~200 cost+gradient",
        &pp.plant,
        &pp.structure,
        &pp.theta0,
    );
    bench_eval(
        c,
        "B2 random SOF plant same (n, m, p) cost+gradient",
        &rp,
        &rs,
        &rtheta,
    );
}

criterion_group! {
    name = networks;
    config = Criterion::default()
        .sample_size(20)
        .measurement_time(std::time::Duration::from_secs(10));
    targets = benches
}
criterion_main!(networks);
