"""Arrays of the wrong shape, dtype or order, and bad values: ValueError naming the argument;
any memory order gives the same result."""

import numpy as np
import pytest

from structured_h2 import h2, lti
from conftest import stable_matrix


def test_fortran_and_strided_orders_give_identical_results(rng):
    a = stable_matrix(rng, 6)
    g = rng.standard_normal((6, 6))
    q = g @ g.T
    ref = lti.lyap(np.ascontiguousarray(a), np.ascontiguousarray(q))
    assert ref.flags["C_CONTIGUOUS"] and ref.dtype == np.float64
    np.testing.assert_array_equal(lti.lyap(np.asfortranarray(a), np.asfortranarray(q)), ref)
    # non-contiguous views (every other row/column of a bigger array)
    big_a = np.zeros((12, 12))
    big_a[::2, ::2] = a
    big_q = np.zeros((12, 12))
    big_q[::2, ::2] = q
    view_a, view_q = big_a[::2, ::2], big_q[::2, ::2]
    assert not view_a.flags["C_CONTIGUOUS"] and not view_a.flags["F_CONTIGUOUS"]
    np.testing.assert_array_equal(lti.lyap(view_a, view_q), ref)
    # a transposed (F-ordered) view of a.T is a itself
    np.testing.assert_array_equal(lti.lyap(np.ascontiguousarray(a.T).T, q), ref)
    # nested lists
    np.testing.assert_array_equal(lti.lyap(a.tolist(), q.tolist()), ref)


def unaligned(x):
    """A copy of `x` in a float64 array at an odd byte offset (numpy's `aligned` flag off),
    as arrays unpickled from out-of-band buffers (Dask) can be."""
    x = np.asarray(x, dtype=np.float64)
    raw = bytearray(x.nbytes + 1)
    u = np.frombuffer(memoryview(raw)[1:], dtype=np.float64).reshape(x.shape)
    u[...] = x
    assert not u.flags.aligned
    return u


def test_unaligned_arrays_give_identical_results(rng):
    # the Rust views need aligned elements: an unaligned array is copied (it panicked before
    # the copy), for matrices, vectors and the evaluator's `theta` and `out`
    a = stable_matrix(rng, 5)
    q = np.eye(5)
    np.testing.assert_array_equal(lti.lyap(unaligned(a), unaligned(q)), lti.lyap(a, q))
    plant = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]], C2=[[1.0]])
    s = h2.LinearStructure(1, 1)
    s.add("k", [(0, 0, -1.0)], transform="square")
    ev = h2.Evaluator(plant, s)
    j, g = ev.cost_and_gradient([2.0])
    out = unaligned([0.0])
    j2, g2 = ev.cost_and_gradient(unaligned([2.0]), out=out)
    assert j2 == j and g2 is out and out[0] == g[0]
    ro = unaligned([0.0])
    ro.flags.writeable = False
    with pytest.raises(ValueError, match=r"`out` must be a writeable array"):
        ev.cost_and_gradient([2.0], out=ro)


@pytest.mark.parametrize("dtype", [np.int64, np.float32, np.complex128])
def test_wrong_dtype_is_valueerror_naming_argument(dtype):
    a = np.array([[-1, 0], [0, -2]], dtype=dtype)
    with pytest.raises(ValueError, match=r"`A` must be a float64 array, got dtype"):
        lti.lyap(a, np.eye(2))
    with pytest.raises(ValueError, match=r"`Q` must be a float64 array"):
        lti.lyap(np.eye(2) * -1.0, np.eye(2, dtype=dtype))


def test_wrong_ndim_is_valueerror_naming_argument():
    with pytest.raises(ValueError, match=r"`A` must be a 2-D array, got shape \(3,\)"):
        lti.lyap(np.ones(3), np.eye(3))
    with pytest.raises(ValueError, match=r"`Q` must be a 2-D array, got shape \(2, 2, 1\)"):
        lti.lyap(-np.eye(2), np.ones((2, 2, 1)))


def test_wrong_shapes_are_valueerror_naming_matrix():
    with pytest.raises(ValueError, match=r"`A`.*square"):
        lti.lyap(np.ones((2, 3)), np.eye(2))
    with pytest.raises(ValueError, match=r"Q"):
        lti.lyap(-np.eye(3), np.eye(2))
    with pytest.raises(ValueError, match=r"B"):
        lti.h2_norm(-np.eye(3), np.ones((2, 1)), np.ones((1, 3)))


def test_non_finite_entries_are_valueerror_naming_matrix():
    a = -np.eye(3)
    a[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"`A`.*non-finite.*\(1, 2\)"):
        lti.lyap(a, np.eye(3))


def test_not_an_array_is_valueerror():
    with pytest.raises(ValueError, match="`A`"):
        lti.lyap("abc", np.eye(2))
    with pytest.raises(ValueError, match="`A`"):
        lti.lyap([[1.0, 2.0], [3.0]], np.eye(2))


def test_plant_block_shapes_name_the_block():
    ok = dict(a=-np.eye(2), b1=np.ones((2, 1)), b2=np.ones((2, 1)), c1=np.ones((1, 2)),
              d12=np.ones((1, 1)), c2=np.ones((1, 2)))
    h2.Plant(*ok.values())
    for name, bad in [("B2", np.ones((3, 1))), ("D12", np.ones((2, 1))), ("C2", np.ones((1, 3)))]:
        args = dict(ok)
        args[name.lower()] = bad
        with pytest.raises(ValueError, match=name):
            h2.Plant(*args.values())


def test_theta_length_and_values(rng):
    p = h2.Plant([[-1.0]], [[1.0]], [[1.0]], [[1.0]], [[0.0]], [[1.0]])
    s = h2.LinearStructure(1, 1)
    s.add("k", [(0, 0, -1.0)])
    with pytest.raises(ValueError, match="theta"):
        h2.cost_and_gradient(p, s, [1.0, 2.0])
    with pytest.raises(ValueError, match="`theta` must be a 1-D array"):
        h2.cost_and_gradient(p, s, np.ones((1, 1)))
    with pytest.raises(ValueError, match="(?i)k"):
        h2.cost_and_gradient(p, s, [np.inf])
