//! One test per validation error: each names the field (or the object) at fault.

use isolation_networks::{parse, NetworkError};

/// A valid two-mass network; tests break one thing at a time.
const BASE: &str = r#"
[network]
name = "base"

[bodies.m1]
mass = 10.0
direction = [0.0, 0.0, 1.0]

[bodies.m2]
mass = 1.0
direction = [0.0, 0.0, 1.0]

[[elements]]
name = "e1"
from = "m1"
to = "ground"
spring = 1000.0
damper = { start = 10.0 }

[[elements]]
name = "e2"
from = "m2"
to = "m1"
spring = { start = 100.0 }
damper = 1.0

[[excitations]]
name = "f"
kind = "force"
point = "m1"
direction = [0.0, 0.0, 1.0]
intensity = 1.0

[[outputs]]
name = "x1"
kind = "displacement"
point = "m1"
direction = [0.0, 0.0, 1.0]
"#;

fn err(text: &str) -> NetworkError {
    match parse(text, "test") {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(e) => e,
    }
}

fn field_of(e: &NetworkError) -> String {
    match e {
        NetworkError::InvalidField { field, .. }
        | NetworkError::UnknownName { field, .. }
        | NetworkError::SelfConnection { field, .. }
        | NetworkError::UnsupportedNode { field, .. }
        | NetworkError::InertExcitation { field, .. }
        | NetworkError::EmptyOutput { field, .. } => field.clone(),
        other => panic!("no field in {other}"),
    }
}

fn replaced(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

#[test]
fn the_base_network_is_valid() {
    parse(BASE, "test").unwrap();
}

#[test]
fn zero_negative_or_non_finite_mass() {
    for m in ["0.0", "-1.0", "nan", "inf"] {
        let e = err(&replaced("mass = 10.0", &format!("mass = {m}")));
        assert_eq!(field_of(&e), "bodies.m1.mass", "{e}");
    }
}

#[test]
fn inertia_not_symmetric_positive_definite() {
    let rigid = |inertia: &str| {
        BASE.replacen(
            "[bodies.m2]\nmass = 1.0\ndirection = [0.0, 0.0, 1.0]",
            &format!("[bodies.m2]\nmass = 1.0\ninertia = {inertia}"),
            1,
        )
    };
    let e = err(&rigid(
        "[[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
    ));
    assert_eq!(field_of(&e), "bodies.m2.inertia");
    assert!(e.to_string().contains("symmetric"), "{e}");
    let e = err(&rigid(
        "[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
    ));
    assert_eq!(field_of(&e), "bodies.m2.inertia");
    assert!(e.to_string().contains("positive definite"), "{e}");
}

#[test]
fn element_from_a_point_to_itself() {
    let e = err(&replaced("to = \"m1\"", "to = \"m2\""));
    assert!(matches!(e, NetworkError::SelfConnection { .. }), "{e}");
    assert_eq!(field_of(&e), "elements[1]");
}

#[test]
fn unknown_point_body_and_base_names() {
    let e = err(&replaced("to = \"ground\"", "to = \"grund\""));
    assert!(matches!(e, NetworkError::UnknownName { .. }), "{e}");
    assert_eq!(field_of(&e), "elements[0].to");
    let e = err(&format!("{BASE}\n[points]\np = {{ body = \"m3\" }}\n"));
    assert_eq!(field_of(&e), "points.p.body");
    let e = err(&format!(
        "{BASE}\n[[excitations]]\nname = \"r\"\nkind = \"base_displacement\"\nbase = \"road\"\nintensity = 1.0\n"
    ));
    assert_eq!(field_of(&e), "excitations[1].base");
}

#[test]
fn zero_length_direction() {
    let e = err(&replaced(
        "direction = [0.0, 0.0, 1.0]",
        "direction = [0.0, 0.0, 0.0]",
    ));
    assert_eq!(field_of(&e), "bodies.m1.direction", "{e}");
    let e = err(&replaced(
        "to = \"ground\"",
        "to = \"ground\"\ndirection = [0.0, 0.0, 0.0]",
    ));
    assert_eq!(field_of(&e), "elements[0].direction", "{e}");
}

#[test]
fn free_rigid_body_mode_names_the_dof() {
    // m2 on nothing but a damper: no static path to ground.
    let e = err(&replaced("spring = { start = 100.0 }\n", ""));
    match e {
        NetworkError::FreeMode { dof } => assert_eq!(dof, "m2"),
        other => panic!("{other}"),
    }
    // A rigid body on one vertical spring: its horizontal DOFs are free.
    let text = format!(
        "{BASE}\n[bodies.r]\nmass = 5.0\nprincipal = [1.0, 1.0, 1.0]\ndofs = [\"z\", \"yaw\"]\n\
         [[elements]]\nname = \"e3\"\nfrom = \"r\"\nto = \"ground\"\ndirection = [0.0, 0.0, 1.0]\nspring = 10.0\n"
    );
    match err(&text) {
        NetworkError::FreeMode { dof } => assert_eq!(dof, "r.yaw"),
        other => panic!("{other}"),
    }
}

#[test]
fn singular_mass_matrix_of_an_inerter_network() {
    // An internal node between a spring and an inerter of zero start inertance has no mass.
    let e = err(&replaced(
        "spring = { start = 100.0 }\ndamper = 1.0",
        "law = \"k | series(k2, b)\"\ncoefficients = { k = 100.0, k2 = 50.0, b = { start = 0.0 } }",
    ));
    assert!(matches!(e, NetworkError::SingularMassMatrix { .. }), "{e}");
}

#[test]
fn unsupported_internal_nodes() {
    for law in ["series(k, k2)", "series(c, c2) | k"] {
        let coefs = if law.starts_with("series(k") {
            "{ k = 100.0, k2 = 50.0 }"
        } else {
            "{ c = 1.0, c2 = 2.0, k = 100.0 }"
        };
        let e = err(&replaced(
            "spring = { start = 100.0 }\ndamper = 1.0",
            &format!("law = \"{law}\"\ncoefficients = {coefs}"),
        ));
        assert!(
            matches!(e, NetworkError::UnsupportedNode { .. }),
            "{law}: {e}"
        );
        assert_eq!(field_of(&e), "elements[1]");
    }
}

#[test]
fn first_order_damper_must_be_positive() {
    let e = err(&replaced(
        "spring = { start = 100.0 }\ndamper = 1.0",
        "law = \"series(k, c)\"\ncoefficients = { k = 100.0, c = { start = 1.0 } }",
    ));
    assert_eq!(field_of(&e), "elements[1]", "{e}");
    assert!(e.to_string().contains("min > 0"), "{e}");
}

#[test]
fn excitation_acting_on_nothing() {
    let e = err(&replaced(
        "point = \"m1\"\ndirection = [0.0, 0.0, 1.0]\nintensity",
        "point = \"m1\"\ndirection = [1.0, 0.0, 0.0]\nintensity",
    ));
    assert!(matches!(e, NetworkError::InertExcitation { .. }), "{e}");
    assert_eq!(field_of(&e), "excitations[0]");
}

#[test]
fn output_of_nothing() {
    let e = err(&format!(
        "{BASE}\n[[outputs]]\nname = \"x_side\"\nkind = \"displacement\"\npoint = \"m1\"\ndirection = [0.0, 1.0, 0.0]\n"
    ));
    assert!(matches!(e, NetworkError::EmptyOutput { .. }), "{e}");
    assert_eq!(field_of(&e), "outputs[1]");
}

#[test]
fn white_noise_feedthrough_names_the_output() {
    let e = err(&format!(
        "{BASE}\n[[outputs]]\nname = \"a1\"\nkind = \"acceleration\"\npoint = \"m1\"\ndirection = [0.0, 0.0, 1.0]\n"
    ));
    match e {
        NetworkError::WhiteNoiseFeedthrough { name, .. } => assert_eq!(name, "a1"),
        other => panic!("{other}"),
    }
}

#[test]
fn unknown_fields_and_bad_laws() {
    let e = err(&replaced("spring = 1000.0", "sprng = 1000.0"));
    assert!(matches!(e, NetworkError::Parse { .. }), "{e}");
    let e = err(&replaced(
        "spring = { start = 100.0 }\ndamper = 1.0",
        "law = \"k | series(c\"\ncoefficients = { k = 1.0, c = 1.0 }",
    ));
    assert_eq!(field_of(&e), "elements[1].law", "{e}");
    let e = err(&replaced(
        "spring = { start = 100.0 }\ndamper = 1.0",
        "law = \"k | c\"\ncoefficients = { k = 1.0 }",
    ));
    assert_eq!(field_of(&e), "elements[1].coefficients.c", "{e}");
    let e = err(&replaced("spring = 1000.0", "spring = -1000.0"));
    assert_eq!(field_of(&e), "elements[0].spring", "{e}");
}

#[test]
fn is_network_file_detects_the_table() {
    assert!(isolation_networks::is_network_file(BASE));
    assert!(!isolation_networks::is_network_file(
        "[vehicle]\nname = \"x\"\n"
    ));
    assert!(!isolation_networks::is_network_file("not toml ["));
}
