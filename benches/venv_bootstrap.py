"""Shared by the scipy benchmark scripts: re-run the calling script inside benches/.venv
(created on first use, with numpy and scipy from PyPI), single-threaded like the Rust benches."""
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
VENV = os.path.join(HERE, ".venv")
_MARK = "SCIPY_BENCH_IN_VENV"


def ensure_venv(script):
    """Re-executes `script` (its __file__) with the venv's Python unless already inside it."""
    if sys.prefix == VENV or os.environ.get(_MARK) == "1":
        return
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([py, "-m", "pip", "install", "--quiet", "numpy", "scipy"])
    env = dict(os.environ, **{_MARK: "1"})
    # One thread, like the Rust benches (set before numpy loads OpenBLAS).
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    os.execve(py, [py, os.path.abspath(script)] + sys.argv[1:], env)
