"""Every ``docs/theory.md §n`` cited in the repository names a section that exists."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
THEORY = ROOT / "docs" / "theory.md"
# `docs/theory.md §5`, `docs/theory.md` §5, §1–4, §1-3, "§1, §5"
_CITATION = re.compile(r"docs/theory\.md`?\s*((?:§\s*\d+(?:\s*[–-]\s*\d+)?[,\s]*)+)")
_SECTION = re.compile(r"(\d+)(?:\s*[–-]\s*(\d+))?")


def _cited_sections() -> dict[int, list[str]]:
    cited: dict[int, list[str]] = {}
    files = [ROOT / "README.md"]
    for folder in ("src", "tests", "benchmarks", "docs", "configs"):
        files += [p for p in (ROOT / folder).rglob("*") if p.suffix in {".py", ".md", ".yaml"}]
    for path in (p for p in files if p != Path(__file__).resolve()):
        for line_no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for match in _CITATION.finditer(line):
                for lo, hi in _SECTION.findall(match.group(1)):
                    for n in range(int(lo), int(hi or lo) + 1):
                        cited.setdefault(n, []).append(f"{path.relative_to(ROOT)}:{line_no}")
    return cited


def test_every_cited_section_exists() -> None:
    headings = {
        int(m.group(1)) for m in re.finditer(r"^## (\d+)\. ", THEORY.read_text("utf-8"), re.M)
    }
    assert headings == set(range(1, 11))
    cited = _cited_sections()
    assert len(cited) >= 5  # the pattern finds the citations at all
    missing = {n: where for n, where in cited.items() if n not in headings}
    assert not missing, missing
