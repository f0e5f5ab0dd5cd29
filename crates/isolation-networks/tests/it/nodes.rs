//! Internal nodes and forces against hand-derived systems: an inerter to ground in series with
//! a spring is a mass on that spring (the inertial node's fictitious mass cancels exactly), a
//! Maxwell element is a first-order node, and forces carry the tension sign.

use lti_core::nalgebra::dmatrix;
use lti_core::StateSpace;

/// One mass `m` on a spring `k1` to ground, white force `f` (intensity 1), plus `extra`.
fn one_mass(extra: &str, outputs: &str) -> String {
    one_mass_with(extra, outputs, "")
}

/// [`one_mass`] with extra excitation fields (a spectrum).
fn one_mass_with(extra: &str, outputs: &str, spectrum: &str) -> String {
    format!(
        "[network]\n[bodies.m]\nmass = 2.0\ndirection = [0.0, 0.0, 1.0]\n\
         [[elements]]\nname = \"k1\"\nfrom = \"m\"\nto = \"ground\"\nspring = 50.0\ndamper = 0.5\n\
         {extra}\n[[excitations]]\nname = \"f\"\nkind = \"force\"\npoint = \"m\"\n\
         direction = [0.0, 0.0, 1.0]\nintensity = 1.0\n{spectrum}\n{outputs}"
    )
}

const X_OUT: &str = "[[outputs]]\nname = \"x\"\nkind = \"displacement\"\npoint = \"m\"\ndirection = [0.0, 0.0, 1.0]\n";

fn h2(text: &str) -> f64 {
    let np = isolation_networks::parse(text, "t")
        .unwrap()
        .plant()
        .unwrap();
    crate::common::cost(&np, &np.theta0)
}

#[test]
fn inerter_to_ground_in_series_with_a_spring_is_a_mass_on_that_spring() {
    let (k2, b) = (30.0, 0.7);
    // A band-limited force, and the mass's velocity and acceleration as outputs too.
    let lp = "spectrum = \"low_pass\"\ncutoff_hz = 1.5\n";
    let outs = format!(
        "{X_OUT}[[outputs]]\nname = \"a\"\nkind = \"acceleration\"\npoint = \"m\"\n\
         direction = [0.0, 0.0, 1.0]\nweight = 0.01\n[[outputs]]\nname = \"v\"\n\
         kind = \"velocity\"\npoint = \"m\"\ndirection = [0.0, 0.0, 1.0]\n"
    );
    let net = one_mass_with(
        &format!(
            "[[elements]]\nname = \"e\"\nfrom = \"m\"\nto = \"ground\"\nlaw = \"series(k, b)\"\n\
             coefficients = {{ k = {k2}, b = {{ start = {b} }} }}\n"
        ),
        &outs,
        lp,
    );
    let hand = format!(
        "{}[bodies.n]\nmass = {b}\ndirection = [0.0, 0.0, 1.0]\n",
        one_mass_with(
            &format!("[[elements]]\nname = \"e\"\nfrom = \"m\"\nto = \"n\"\nspring = {k2}\n"),
            &outs,
            lp
        )
    );
    let (j1, j2) = (h2(&net), h2(&hand));
    eprintln!(
        "series(k, b) to ground: J {j1} vs mass-on-spring {j2}, rel {:e}",
        (j1 - j2).abs() / j2
    );
    assert!((j1 - j2).abs() < 1e-12 * j2, "{j1} vs {j2}");
}

#[test]
fn maxwell_element_is_a_first_order_node() {
    let (m, k1, c1, k, c) = (2.0, 50.0, 0.5, 40.0, 3.0);
    let net = one_mass(
        &format!(
            "[[elements]]\nname = \"e\"\nfrom = \"m\"\nto = \"ground\"\nlaw = \"series(k, c)\"\n\
             coefficients = {{ k = {k}, c = {{ start = {c}, min = 0.1 }} }}\n"
        ),
        X_OUT,
    );
    // x' = v, m v' = −k1 x − c1 v − k (x − s) + f, s' = (k/c)(x − s).
    let sys = StateSpace::strictly_proper(
        dmatrix![0.0, 1.0, 0.0; -(k1 + k) / m, -c1 / m, k / m; k / c, 0.0, -k / c],
        dmatrix![0.0; 1.0 / m; 0.0],
        dmatrix![1.0, 0.0, 0.0],
    )
    .unwrap();
    let want = lti_core::h2::h2_norm_squared(&sys).unwrap();
    let j = h2(&net);
    eprintln!(
        "Maxwell: J {j} vs hand {want}, rel {:e}",
        (j - want).abs() / want
    );
    assert!((j - want).abs() < 1e-12 * want, "{j} vs {want}");
}

#[test]
fn transmitted_and_element_forces_match_the_closed_form() {
    // x'' m + c x' + k x = f, f white of intensity 1: σx² = 1/(2ck), σv² = 1/(2cm); the force on
    // the ground k x + c v has variance k/(2c) + c/(2m).
    let (m, k, c) = (2.0, 50.0, 0.5);
    let outs = "[[outputs]]\nname = \"fg\"\nkind = \"transmitted_force\"\nbody = \"ground\"\n\
                direction = [0.0, 0.0, 1.0]\n\
                [[outputs]]\nname = \"fe\"\nkind = \"element_force\"\nelement = \"k1\"\n";
    let np = isolation_networks::parse(&one_mass("", outs), "t")
        .unwrap()
        .plant()
        .unwrap();
    let cov = crate::common::cost_covariance(&np, &np.theta0);
    let want = k / (2.0 * c) + c / (2.0 * m);
    for i in 0..2 {
        assert!(
            (cov[(i, i)] - want).abs() < 1e-12 * want,
            "{}: {} vs {want}",
            i,
            cov[(i, i)]
        );
    }
    // From `m` to the ground along +z: a mass moving by +x gives the extension δ = −x, the
    // tension T = −(k x + c v), and the force on the ground −T e = +(k x + c v) e.
    assert!((cov[(0, 1)] + want).abs() < 1e-12 * want, "{}", cov[(0, 1)]);
}

/// A rigid body rolling on two vertical mounts at `y = ±a` under a white roll torque: the
/// vertical displacement of the point `(0, a, 0)` is `a φ`, `I φ'' + 2 c a² φ' + 2 k a² φ = τ`,
/// so its variance is `a² q / (2 (2 c a²)(2 k a²))` (point Jacobian `φ × r` and torque input).
#[test]
fn rigid_body_roll_on_two_mounts() {
    let (a, k, c, q) = (0.4, 3.0e4, 120.0, 2.5);
    let text = format!(
        "[network]\n[bodies.r]\nmass = 40.0\nprincipal = [2.0, 3.0, 4.0]\ndofs = [\"z\", \"roll\"]\n\
         [points]\nl = {{ body = \"r\", at = [0.0, {a}, 0.0] }}\nrt = {{ body = \"r\", at = [0.0, -{a}, 0.0] }}\n\
         [[elements]]\nname = \"ml\"\nfrom = \"l\"\nto = \"ground\"\ndirection = [0.0, 0.0, 1.0]\nspring = {k}\ndamper = {c}\n\
         [[elements]]\nname = \"mr\"\nfrom = \"rt\"\nto = \"ground\"\ndirection = [0.0, 0.0, 1.0]\nspring = {k}\ndamper = {c}\n\
         [[excitations]]\nname = \"t\"\nkind = \"torque\"\npoint = \"r\"\ndirection = [1.0, 0.0, 0.0]\nintensity = {q}\n\
         [[outputs]]\nname = \"zl\"\nkind = \"displacement\"\npoint = \"l\"\ndirection = [0.0, 0.0, 1.0]\n"
    );
    let j = h2(&text);
    let want = a * a * q / (2.0 * (2.0 * c * a * a) * (2.0 * k * a * a));
    assert!((j - want).abs() < 1e-10 * want, "{j} vs {want}");
}

/// A Kanai–Tajimi ground acceleration and a Wd-weighted output build a stable plant whose
/// absolute acceleration stays finite.
#[test]
fn kanai_tajimi_ground_and_wd_weighting() {
    let text = "[network]\n[bodies.m]\nmass = 1000.0\ndirection = [1.0, 0.0, 0.0]\n\
        [[elements]]\nname = \"iso\"\nfrom = \"m\"\nto = \"ground\"\nspring = 4.0e5\ndamper = { start = 4.0e3 }\n\
        [[excitations]]\nname = \"quake\"\nkind = \"ground_acceleration\"\ndirection = [1.0, 0.0, 0.0]\n\
        spectrum = \"kanai_tajimi\"\nfrequency_hz = 2.5\ndamping_ratio = 0.6\nintensity = 0.05\n\
        [[outputs]]\nname = \"a\"\nkind = \"acceleration\"\npoint = \"m\"\ndirection = [1.0, 0.0, 0.0]\n\
        [[outputs]]\nname = \"a_wd\"\nkind = \"acceleration\"\npoint = \"m\"\ndirection = [1.0, 0.0, 0.0]\nweighting = \"wd\"\n";
    let np = isolation_networks::parse(text, "kt")
        .unwrap()
        .plant()
        .unwrap();
    let cov = crate::common::cost_covariance(&np, &np.theta0);
    assert!(cov[(0, 0)].is_finite() && cov[(0, 0)] > 0.0);
    assert!(cov[(1, 1)] > 0.0 && cov[(1, 1)] < cov[(0, 0)], "{cov}");
    assert_eq!(np.plant.n_states(), 2 + 2 + 6);
}
