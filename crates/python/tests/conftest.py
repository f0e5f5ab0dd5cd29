"""Shared fixtures: the repository root, the `suspension` binary, seeded test matrices."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def suspension_bin():
    """The `suspension` executable: $SUSPENSION_BIN (set by `cargo xtask test`), else a built
    one under target/, else built now with cargo."""
    env = os.environ.get("SUSPENSION_BIN")
    if env:
        return env
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "suspension"
        if p.exists():
            return str(p)
    subprocess.run(
        ["cargo", "build", "-p", "suspension-cli", "--bin", "suspension"], cwd=ROOT, check=True
    )
    return str(ROOT / "target" / "debug" / "suspension")


def stable_matrix(rng, n, shift=0.5):
    """A random matrix with every eigenvalue's real part <= -shift."""
    a = rng.standard_normal((n, n))
    alpha = np.max(np.linalg.eigvals(a).real)
    return a - (alpha + shift) * np.eye(n)


def fd_gradient(f, theta, rel=1e-6):
    """Central finite differences of `f` at `theta`, step `rel * max(1, |theta_i|)`."""
    theta = np.asarray(theta, dtype=float)
    g = np.zeros_like(theta)
    for i in range(len(theta)):
        h = rel * max(1.0, abs(theta[i]))
        tp, tm = theta.copy(), theta.copy()
        tp[i] += h
        tm[i] -= h
        g[i] = (f(tp) - f(tm)) / (2 * h)
    return g


@pytest.fixture
def rng():
    return np.random.default_rng(20031234)
