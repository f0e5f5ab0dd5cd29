"""Every Python snippet of the documentation runs as written: each ```python block of the
README, crates/python/README.md and docs/*.md is saved as a script and executed with
``python SCRIPT`` from the repository root (so a snippet that needs
``if __name__ == "__main__":``, as a Dask cluster with worker processes does, must have it)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
FILES = [ROOT / "README.md", ROOT / "crates/python/README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def snippets():
    for f in FILES:
        text = f.read_text(encoding="utf-8")
        for m in BLOCK.finditer(text):
            line = text[: m.start()].count("\n") + 1
            yield pytest.param(m.group(1), id=f"{f.relative_to(ROOT)}:{line}")


@pytest.mark.parametrize("code", list(snippets()))
def test_snippet_runs_as_a_script(code, tmp_path):
    pytest.importorskip("pandas")  # several snippets end in to_dataframe()
    script = tmp_path / "snippet.py"
    script.write_text(code, encoding="utf-8")
    r = subprocess.run(
        [sys.executable, str(script)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, f"stdout:\n{r.stdout}\nstderr:\n{r.stderr}"


def test_every_documented_file_has_been_searched():
    ids = [p.id for p in snippets()]
    assert any(i.startswith("README.md") for i in ids)
    assert any(i.startswith("docs/python.md") for i in ids)
    assert len(ids) >= 6, ids
