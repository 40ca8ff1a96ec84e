"""Stage paper_map: equations numbered as LaTeX numbers them, claims found in docstrings, gaps named."""

from __future__ import annotations

import pytest

from conftest import REPO
from syn2real.errors import DataError
from syn2real.stages import paper_map

TEX = r"""
\begin{equation} a = b \label{equ:one} \end{equation}
% \begin{equation} commented = out \end{equation}
\begin{align} c &= d \notag \\ &= e, \label{equ:two} \\ f &= g \end{align}
\begin{equation*} h = i \end{equation*}
\end{document}
\begin{equation} supplement = ignored \end{equation}
"""
SOURCE = '''
def one():
    """First.

    Paper: Eq. (1), (3)
    """


class Two:
    def method(self):
        """Paper: Eq. (2)"""
'''


def test_equations_are_numbered_as_latex_numbers_them():
    eqs = paper_map.numbered_equations(TEX)
    assert [(e.number, e.label) for e in eqs] == [(1, "equ:one"), (2, "equ:two"), (3, "")]
    assert eqs[1].latex == "c = d = e"  # the \notag line joins the numbered line after it


def test_claims_are_found_with_their_line_and_every_equation_is_checked():
    claims = paper_map.claims_in(SOURCE, "pkg.mod", "pkg/mod.py")
    assert [(c.number, c.name, c.where) for c in claims] == [
        (1, "pkg.mod.one", "pkg/mod.py:2"), (3, "pkg.mod.one", "pkg/mod.py:2"),
        (2, "pkg.mod.Two.method", "pkg/mod.py:10")]
    eqs = paper_map.numbered_equations(TEX)
    paper_map.check(eqs, claims, "t.tex")
    with pytest.raises(DataError, match=r"Eq\. \(2\) equ:two has no implementation"):
        paper_map.check(eqs, claims[:2], "t.tex")
    with pytest.raises(DataError, match=r"claims Eq\. \(9\), which t.tex does not number"):
        paper_map.check(eqs, claims + [paper_map.Claim(9, "x", "x.py:1")], "t.tex")


def test_the_committed_map_covers_every_equation_of_the_paper(tmp_path):
    out = tmp_path / "map.md"
    assert paper_map.main(["--tex", str(REPO / "docs/reference/paper_equations.tex"), "--src",
                           str(REPO / "src/syn2real"), "--out", str(out)]) == 0
    rows = [line for line in out.read_text().splitlines() if line.startswith("| (")]
    assert len(rows) == 16 and all("src/syn2real/" in row for row in rows)
