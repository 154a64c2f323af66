"""``docs/benchmarks.md`` quotes every benchmark's committed JSON (``benchmarks/report.py``)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(autouse=True)
def benchmarks_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(BENCHMARKS))


def test_every_block_of_the_doc_is_rendered_from_the_committed_json() -> None:
    from _quotes import quoted
    from report import BLOCKS, DOC

    for block in BLOCKS:
        assert quoted(DOC, *block.markers) == block.expected(), (
            f"{DOC.name}'s {block.results} block is stale: run `python benchmarks/report.py`"
        )


def test_every_block_of_the_doc_has_a_renderer() -> None:
    from report import BLOCKS, DOC

    quoted = re.findall(r"<!-- (\S+): begin \((.+?)\) -->", DOC.read_text())
    rendered = {block.results for block in BLOCKS}
    assert {name for name, command in quoted if command == "python benchmarks/report.py"} == (
        rendered
    )


def test_a_stale_block_is_found_and_rewritten(tmp_path: Path) -> None:
    from _quotes import markers, quoted, write_block

    begin, end = markers("x.json", "make")
    doc = tmp_path / "doc.md"
    doc.write_text(f"head\n{begin}\nold 1.2 ms\n{end}\ntail\n")
    assert quoted(doc, begin, end) == "old 1.2 ms"
    assert write_block(doc, begin, end, "new 1.3 ms")
    assert doc.read_text() == f"head\n{begin}\nnew 1.3 ms\n{end}\ntail\n"
    assert not write_block(doc, begin, end, "new 1.3 ms")  # already current
    with pytest.raises(ValueError, match="add both markers"):
        quoted(doc, *markers("y.json", "make"))


def test_a_velocity_row_names_the_commit_of_the_run_that_made_it() -> None:
    from velocity_report import _row_commit

    results = {
        "commit": "ccc",
        "invocations": [
            {"commit": "aaa", "motions": ["UR5-M1", "UR5-M2"]},
            {"commit": "bbb", "motions": ["UR5-M2"]},  # --append of one motion
        ],
    }
    assert _row_commit(results, {"motion": "UR5-M1", "lagbang": {}}) == "aaa"
    assert _row_commit(results, {"motion": "UR5-M2", "lagbang": {}}) == "bbb"
    assert _row_commit(results, {"motion": "UR5-M3", "lagbang": {}}) == "ccc"
    assert _row_commit(results, {"motion": "UR5-M1", "lagbang": {"commit": "ddd"}}) == "ddd"
