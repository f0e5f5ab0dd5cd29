//! Small interconnections of state-space systems used to assemble the filters (series
//! connection). Kept private: `lti-core` owns the general ones.

use lti_core::StateSpace;
use nalgebra::DMatrix;

use crate::error::Result;

/// Series connection `second ∘ first` (the output of `first` drives `second`). States are
/// stacked `[x_first; x_second]`.
pub(crate) fn series(first: &StateSpace, second: &StateSpace) -> Result<StateSpace> {
    let (n1, n2) = (first.n_states(), second.n_states());
    let m = first.n_inputs();
    let p = second.n_outputs();
    let n = n1 + n2;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (n1, n1)).copy_from(first.a());
    a.view_mut((n1, n1), (n2, n2)).copy_from(second.a());
    a.view_mut((n1, 0), (n2, n1))
        .copy_from(&(second.b() * first.c()));
    let mut b = DMatrix::zeros(n, m);
    b.view_mut((0, 0), (n1, m)).copy_from(first.b());
    b.view_mut((n1, 0), (n2, m))
        .copy_from(&(second.b() * first.d()));
    let mut c = DMatrix::zeros(p, n);
    c.view_mut((0, 0), (p, n1))
        .copy_from(&(second.d() * first.c()));
    c.view_mut((0, n1), (p, n2)).copy_from(second.c());
    let d = second.d() * first.d();
    Ok(StateSpace::new(a, b, c, d)?)
}

/// Series connection of a chain, applied first to last.
pub(crate) fn cascade(sections: &[StateSpace]) -> Result<StateSpace> {
    let mut iter = sections.iter();
    let mut acc = match iter.next() {
        Some(first) => first.clone(),
        None => return Ok(StateSpace::gain(DMatrix::identity(1, 1))?),
    };
    for s in iter {
        acc = series(&acc, s)?;
    }
    Ok(acc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::eval;
    use lti_core::Complex64;
    use nalgebra::dmatrix;

    #[test]
    fn series_multiplies_transfer_functions() {
        // 1/(s+1) then (s+3)/(s+2) = 1 + 1/(s+2).
        let g1 = StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0]).unwrap();
        let g2 =
            StateSpace::new(dmatrix![-2.0], dmatrix![1.0], dmatrix![1.0], dmatrix![1.0]).unwrap();
        let g = series(&g1, &g2).unwrap();
        for w in [0.0, 0.3, 1.0, 7.0] {
            let s = Complex64::new(0.0, w);
            let expect = (s + 3.0) / ((s + 1.0) * (s + 2.0));
            assert!((eval(&g, s)[(0, 0)] - expect).norm() < 1e-14);
        }
    }
}
