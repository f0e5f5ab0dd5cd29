//! # isolation-networks
//!
//! Linear mechanical networks — point masses and rigid bodies joined by springs, dampers,
//! inerters, their series and parallel combinations, three-axis mounts and structured active
//! mounts — described in TOML and turned into the generalized plant of structured H2
//! optimization, so that [`structured_h2::optimize`] designs their coefficients.
//!
//! ## Formulation
//! - Generalized coordinates `q`: the DOFs of the bodies (a point mass: 1 DOF along its unit
//!   direction; a rigid body: a subset of `x, y, z, roll, pitch, yaw` at its centre of gravity,
//!   small rotations, the displacement of an attached point `P` is `u_P = x_cg + φ × (P − cg)`)
//!   and the inertial internal nodes of series elements. States
//!   `x = [q; q̇; s; filter states]`, `s` the first-order internal nodes.
//! - The open-loop plant holds only inertia: `M0 q̈ = Σ element forces + excitation forces`.
//!   Every spring, damper and inerter, fixed or designed, is a feedback channel `u = F y`.
//! - **Sign convention.** An element between terminals `P` (`from`) and `Q` (`to`) along the
//!   unit axis `e` measures its *extension* `δ = e·(u_Q − u_P)`, `δ̇`, and `δ̈` when it contains
//!   an inerter; its channel `u_e` is its *tension*, the force pulling the terminals toward each
//!   other (`+u_e e` on `P`, `−u_e e` on `Q`). So `F[u_e, δ] = k`, `F[u_e, δ̇] = c`,
//!   `F[u_e, δ̈] = b`: positive coefficients are positive gains. Element forces, deflections and
//!   transmitted forces are reported with this sign.
//! - Inerters make `δ̈` depend on the forces through `M0⁻¹`: `D22 ≠ 0`, and the loop is
//!   `u = (I − F D22)⁻¹ F y`, ill posed exactly where the true mass matrix is singular.
//! - Internal nodes of series combinations (1 DOF along the element axis): a node touched by an
//!   inerter is *inertial*: a fictitious mass `m̄` (the sum of the start inertances touching it)
//!   in `M0` and a fixed channel `+m̄ · (absolute acceleration of the node)` cancel exactly. A
//!   node touched by no inerter and exactly one damper `c` (to node `a`) is *first order*: its
//!   displacement `s` is a state, `ṡ = v_a + Σ_j (k_j / c)(x_j − s)` (the ratio gains are the
//!   feedback of a node channel, a [`structured_h2::MonomialStructure`]), and the forces of its
//!   springs act on `a` through the damper. Any other node (springs only, or two dampers and no
//!   inerter) is rejected with [`NetworkError::UnsupportedNode`].
//!
//! ## The file
//! A top-level `[network]` table marks a network study ([`is_network_file`]). Units are SI
//! (kg, m, N/m, N s/m, kg for inertance, Hz for filter frequencies, rad for angles).
//!
//! - `[bodies.<name>]`: `mass` and either `direction` (a point mass, `position` optional) or
//!   `inertia` (3x3 about the cg) / `principal` + `axes`, with `cg` and `dofs`.
//! - `[points]`: `name = { body = "engine", at = [x, y, z] }`. A terminal is a point, a body
//!   (its cg), `"ground"` or a base.
//! - `[bases.<name>]`: `direction`; a moving support driven by a `base_displacement`
//!   excitation.
//! - `[[elements]]`: `name`, `from`, `to`, `direction` and either `spring` / `damper` /
//!   `inerter` (in parallel) or a `law` over symbols defined in `coefficients`. A law is one line:
//!   `|` is parallel, `series(a, b, …)` is series, parentheses group; a symbol's first letter
//!   says what it is (`k…` spring, `c…` damper, `b…` inerter). Smith & Wang's layouts:
//!   `"k | c"`, `"k | c | b"`, `"k | series(c, b)"`, `"k | series(c | b)"` … and a Maxwell
//!   element `"series(k, c)"`.
//! - `[[mounts]]`: `stiffness = [ku, kv, kw]`, `damping`, local `axes` (rows) or `euler`.
//! - `[[actuators]]`: `from`, `to`, `direction` and `[[actuators.feedback]]` terms
//!   `{ measure = "velocity" | "deflection" | "deflection_rate", point, direction, element,
//!   gain }`; a gain without bounds is free in sign.
//! - A coefficient is a number (fixed) or `{ start, min, max, tie }`: an element coefficient
//!   without bounds is nonnegative (`θ²`), with `min` only at least `min`, with both the interval
//!   map (eq. 36); a `tie` names one parameter shared by every coefficient with that tie.
//! - `[[excitations]]` (`kind`): `force` (at `point` along `direction`), `torque` (on a body
//!   `point`, about `direction`), `ground_acceleration` (along `direction`), and
//!   `base_displacement` (of `base`).
//! - `[[outputs]]` (`kind`): `displacement`, `velocity`, `acceleration` (of `point` along
//!   `direction`; `weighting = "wk" | "wd"` for ISO 2631-1), `deflection` and `element_force`
//!   (of `element`), `transmitted_force` (to `body`, `"ground"` or a body, along `direction`);
//!   `weight` on the variance (default 1).
//!
//! ## Excitation intensities
//! Every excitation is an independent unit white noise `w_i` (`E[w(t) w(t+τ)] = δ(τ)`). A
//! white excitation of intensity `q` is `√q w`: `E[f(t) f(t+τ)] = q δ(τ)`, two-sided PSD
//! `q / 2π` per rad/s. `low_pass`: `√q w` through `ω_c / (s + ω_c)`. `tone` (engine order):
//! `2ζω s / (s² + 2ζω s + ω²)` driven by `√q w`, whose variance is `q ζ ω`; `rms` sets
//! `q = rms² / (ζ ω)`. `kanai_tajimi`: `(2ζω s + ω²) / (s² + 2ζω s + ω²)` driven by `√q w`.
//! Base displacement: `white_velocity` is `ṙ = −ω_c r + √q w` (a leaky integrator, `cutoff_hz`
//! default 0.01 Hz, as the ISO 8608 road filter); `band_limited_velocity` low-passes that
//! velocity at `frequency_hz`. Under ground acceleration every coordinate is relative to the
//! moving ground and the inertial forcing is `−M0 T a_g`; accelerations are absolute.
//!
//! ## Example
//! ```
//! let text = r#"
//! [network]
//! name = "one mass"
//! [bodies.m]
//! mass = 1.0
//! direction = [0.0, 0.0, 1.0]
//! [[elements]]
//! name = "mount"
//! from = "m"
//! to = "ground"
//! spring = 1.0
//! damper = { start = 0.2 }
//! [[excitations]]
//! name = "f"
//! kind = "force"
//! point = "m"
//! direction = [0.0, 0.0, 1.0]
//! intensity = 1.0
//! [[outputs]]
//! name = "x"
//! kind = "displacement"
//! point = "m"
//! direction = [0.0, 0.0, 1.0]
//! "#;
//! let net = isolation_networks::parse(text, "example")?;
//! let np = net.plant()?;
//! let f = structured_h2::GainStructure::gain(&np.structure, &np.theta0)?;
//! let j = lti_core::h2::h2_norm_squared(&np.plant.close_static(&f)?)?;
//! // x'' + c x' + k x = w: variance 1 / (2 c k).
//! assert!((j - 1.0 / (2.0 * 0.2)).abs() < 1e-10);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod assembly;
mod build;
mod checks;
mod elements;
pub mod error;
mod excite;
pub mod file;
mod law;
mod model;
mod network;
mod outputs;
pub mod plant;
mod wiring;

pub use error::{NetworkError, Result};
pub use file::NetworkFile;
pub use network::{is_network_file, parse, Network};
pub use plant::{NetworkPlant, OutputInfo};
