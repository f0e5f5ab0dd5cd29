//! Caller-owned scratch of the allocation-free solvers.

use nalgebra::DMatrix;

/// Scratch memory for the allocation-free `*_into` solvers. Create once per size and reuse;
/// a workspace of the wrong size is resized (allocating) on first use.
#[derive(Debug, Clone, Default)]
pub struct LyapunovWorkspace {
    n: usize,
    pub(super) w: DMatrix<f64>,
    pub(super) y: DMatrix<f64>,
    pub(super) tf: Vec<f64>,
    /// Scratch for the basis changes of rectangular matrices (grows on first use only).
    pub(super) scratch: Vec<f64>,
}

impl LyapunovWorkspace {
    /// A workspace for equations of order `n`.
    pub fn new(n: usize) -> Self {
        Self::with_scratch(n, Vec::new())
    }

    /// The order this workspace is sized for.
    pub fn n(&self) -> usize {
        self.n
    }

    /// A workspace of order `n` whose `tf` reuses the allocation `tf` (any length; resized,
    /// which only allocates when it is shorter than needed).
    pub(super) fn with_scratch(n: usize, mut tf: Vec<f64>) -> Self {
        tf.resize(n * n, 0.0);
        Self {
            n,
            w: DMatrix::zeros(n, n),
            y: DMatrix::zeros(n, n),
            tf,
            scratch: Vec::new(),
        }
    }

    pub(super) fn ensure(&mut self, n: usize) {
        if self.n != n || self.tf.len() != n * n {
            *self = Self::new(n);
        }
    }
}
