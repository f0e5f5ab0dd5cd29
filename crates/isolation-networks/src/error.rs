//! The one error type of the crate: every variant names the field or the object at fault.

use thiserror::Error;

/// What went wrong while reading a network or building its plant.
#[derive(Debug, Error)]
pub enum NetworkError {
    /// The text is not valid TOML for a network file (syntax, unknown field, wrong type).
    #[error("cannot parse network file {source_name}: {message}")]
    Parse {
        /// Where the text came from (a path or `"<stdin>"`).
        source_name: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A field has an invalid value.
    #[error("invalid `{field}`: {reason}")]
    InvalidField {
        /// The field, e.g. `bodies.engine.inertia` or `elements[2].spring`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A name refers to nothing.
    #[error("`{field}`: unknown {kind} `{name}`{hint}")]
    UnknownName {
        /// The field holding the name.
        field: String,
        /// What it should name (point, body, base, element).
        kind: &'static str,
        /// The name.
        name: String,
        /// The valid names, as text.
        hint: String,
    },
    /// An element, mount or actuator connects a point to itself.
    #[error("`{field}`: connects `{point}` to itself")]
    SelfConnection {
        /// The element's field, e.g. `elements[1]`.
        field: String,
        /// The point.
        point: String,
    },
    /// A series arrangement whose internal node this formulation cannot represent.
    #[error("`{field}` ({element}): unsupported internal node: {reason}")]
    UnsupportedNode {
        /// The element's field.
        field: String,
        /// The element's name.
        element: String,
        /// Which arrangement and why.
        reason: String,
    },
    /// A body or DOF has no static path to ground at the start design.
    #[error(
        "free rigid-body mode: {dof} has no static path to ground at the start design (a zero \
         eigenvalue of the static stiffness); add a spring or a mount"
    )]
    FreeMode {
        /// The DOF, e.g. `engine.yaw` or `tmd.z`.
        dof: String,
    },
    /// The total mass matrix (bodies + inerters) is singular at the start design.
    #[error(
        "the mass matrix (bodies and inerters) is singular at the start design{detail}: an \
         inerter network with a massless direction"
    )]
    SingularMassMatrix {
        /// Where the null direction lies, as text.
        detail: String,
    },
    /// An excitation that moves nothing.
    #[error("`{field}` ({name}): the excitation acts on nothing: {reason}")]
    InertExcitation {
        /// The excitation's field.
        field: String,
        /// Its name.
        name: String,
        /// Why.
        reason: String,
    },
    /// An output that depends on nothing.
    #[error("`{field}` ({name}): the output is identically zero: {reason}")]
    EmptyOutput {
        /// The output's field.
        field: String,
        /// Its name.
        name: String,
        /// Why.
        reason: String,
    },
    /// An output with white-noise feedthrough: its RMS is infinite for every design.
    #[error(
        "output `{name}` has a direct feedthrough of white noise at the start design (infinite \
         RMS value): {reason}"
    )]
    WhiteNoiseFeedthrough {
        /// The output's name.
        name: String,
        /// The excitation(s) feeding it, as text.
        reason: String,
    },
    /// An error of the linear-systems layer.
    #[error(transparent)]
    Lti(#[from] lti_core::LtiError),
    /// An error of the optimization layer (structure building).
    #[error(transparent)]
    H2(#[from] structured_h2::H2Error),
    /// An error of the shaping filters.
    #[error(transparent)]
    Filter(#[from] shaping_filters::FilterError),
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, NetworkError>;

/// An [`NetworkError::InvalidField`].
pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> NetworkError {
    NetworkError::InvalidField {
        field: field.into(),
        reason: reason.into(),
    }
}
