"""paper_values.py is the Python copy of crates/test-support/src/paper.rs: the two must agree."""

import re

import paper_values


def rust_paper(root):
    return (root / "crates" / "test-support" / "src" / "paper.rs").read_text()


def rust_params(text, const):
    block = text.split(f"pub const {const}: [Parameter; 4] = [", 1)[1].split("];", 1)[0]
    return {k: float(v) for k, v in re.findall(r'param\("(\w+)", ([0-9.eE+-]+),', block)}


def test_parameters_match_paper_rs(root):
    text = rust_paper(root)
    assert rust_params(text, "EQ39") == paper_values.EQ39
    assert rust_params(text, "TABLE2_NOMINAL") == paper_values.TABLE2_NOMINAL


def test_h2_norms_match_paper_rs(root):
    text = rust_paper(root)
    m = re.search(r'row\("h2_norm", "[^"]*", "[^"]*", \[([^\]]*)\]\)', text)
    active, passive, nominal = (float(v) for v in m.group(1).split(","))
    assert paper_values.H2_NORM == {
        "optimal_active": active,
        "optimal_passive": passive,
        "nominal_passive": nominal,
    }
