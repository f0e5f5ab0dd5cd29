//! The error type of `lti-core`.

/// Everything that can go wrong in `lti-core`. Each variant carries what was wrong and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LtiError {
    /// A matrix that must be square is not.
    #[error("matrix `{what}` must be square, got {rows}x{cols}")]
    NotSquare {
        /// Which matrix (e.g. "A", "Q").
        what: &'static str,
        /// Its number of rows.
        rows: usize,
        /// Its number of columns.
        cols: usize,
    },
    /// Two matrices that must fit together do not.
    #[error("dimension mismatch in `{what}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which matrix or relation.
        what: &'static str,
        /// The expected shape, as text (e.g. "4x2").
        expected: String,
        /// The shape found.
        got: String,
    },
    /// A matrix contains NaN or an infinity.
    #[error("matrix `{what}` has a non-finite entry {value} at ({row}, {col})")]
    NonFinite {
        /// Which matrix.
        what: &'static str,
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry.
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A matrix has zero rows or columns where that is not allowed.
    #[error("matrix `{what}` is empty")]
    Empty {
        /// Which matrix.
        what: &'static str,
    },
    /// The QR iteration of the real Schur factorization did not converge within its cap.
    #[error("real Schur (Francis QR) did not converge: {iterations} iterations at active row {row} of an {n}x{n} matrix")]
    SchurNoConvergence {
        /// Order of the matrix.
        n: usize,
        /// Iterations spent.
        iterations: usize,
        /// Row at which the deflation stalled.
        row: usize,
    },
    /// The Lyapunov (or Sylvester) equation is singular: two eigenvalues sum to (nearly) zero.
    #[error("singular Lyapunov equation: eigenvalues {lambda_i} and {lambda_j} sum to {sum:e} (relative tolerance {tol:e})")]
    SingularLyapunov {
        /// One eigenvalue (as text, may be complex).
        lambda_i: String,
        /// The other eigenvalue.
        lambda_j: String,
        /// Modulus of their sum.
        sum: f64,
        /// The tolerance it was compared with.
        tol: f64,
    },
    /// A matrix that must be Hurwitz (all eigenvalues in the open left half plane) is not.
    #[error("matrix `{what}` is not stable: spectral abscissa {abscissa:e} >= 0")]
    NotStable {
        /// Which matrix.
        what: &'static str,
        /// Largest real part of its eigenvalues.
        abscissa: f64,
    },
    /// A matrix that must be symmetric positive definite is not.
    #[error("matrix `{what}` must be symmetric positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
    },
    /// An iterative solver (e.g. Newton–Kleinman for the CARE) did not converge.
    #[error("{what} did not converge in {iterations} iterations (last residual {residual:e})")]
    NoConvergence {
        /// Which solver.
        what: &'static str,
        /// Iterations spent.
        iterations: usize,
        /// Last relative residual or step.
        residual: f64,
    },
    /// A matrix that must be symmetric is not (beyond a small relative tolerance).
    #[error("matrix `{what}` must be symmetric: |{what}[({row}, {col})] - {what}[({col}, {row})]| = {diff:e} exceeds {tol:e}")]
    NotSymmetric {
        /// Which matrix.
        what: &'static str,
        /// Row of the worst offending pair.
        row: usize,
        /// Column of the worst offending pair.
        col: usize,
        /// Absolute asymmetry found there.
        diff: f64,
        /// The tolerance it was compared with.
        tol: f64,
    },
    /// The algebraic Riccati equation has no stabilizing solution (e.g. `(A, B)` is not
    /// stabilizable, or the Hamiltonian has eigenvalues on the imaginary axis).
    #[error("Riccati equation has no stabilizing solution: {reason}")]
    NoStabilizingSolution {
        /// What was detected.
        reason: String,
    },
    /// A transfer function was evaluated at a point `s` (for a frequency response, `s = jω`)
    /// that is (numerically) an eigenvalue of `A`, so `(s I − A)` is singular.
    #[error("transfer function is singular at s = {s} (omega = {} rad/s): s is within {distance:e} of the eigenvalue {eigenvalue} of A", .s.im)]
    SingularFrequency {
        /// The evaluation point; `s.im` is the frequency ω in rad/s for a frequency response.
        s: num_complex::Complex64,
        /// The nearest eigenvalue of `A`.
        eigenvalue: num_complex::Complex64,
        /// Distance from `s` to that eigenvalue.
        distance: f64,
    },
    /// An H2 synthesis problem ([`crate::synthesis`]) violates one of the conditions under
    /// which its optimal controller exists and is unique (Zhou, Doyle & Glover, "Robust and
    /// Optimal Control", 1996, ch. 14). `condition` is one of the strings of
    /// [`crate::synthesis::condition`] (e.g. `"D12 full column rank"`), so a caller can match
    /// on it; `reason` gives the numbers found and what would fix the plant.
    #[error("H2 synthesis needs {condition}: {reason}")]
    SynthesisCondition {
        /// The condition that failed (a constant of [`crate::synthesis::condition`]).
        condition: &'static str,
        /// What was found (ranks, singular values, the offending eigenvalue) and the remedy.
        reason: String,
    },
    /// An argument outside its allowed range.
    #[error("invalid argument `{what}`: {reason}")]
    InvalidArgument {
        /// Which argument.
        what: &'static str,
        /// Why it was rejected.
        reason: String,
    },
}

/// `Result` with [`LtiError`].
pub type Result<T, E = LtiError> = std::result::Result<T, E>;
