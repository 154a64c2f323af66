"""The README's first command prints what the README says it prints."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def _normalised(text: str) -> list[str]:
    """``text``'s lines without what differs between machines and directories: the robot's
    path, the wall time and round-off below 1e-9."""
    text = re.sub(r"^(robot: \S+) \(.*\)$", r"\1 (PATH)", text, flags=re.M)
    text = re.sub(r"iterations, [0-9.]+ s,", "iterations, WALL s,", text)
    text = re.sub(r"\b\d\.\d+e-(?:09|[1-9]\d)\b", "ROUND-OFF", text)
    return text.strip().splitlines()


def test_the_first_command_prints_what_the_readme_shows(tmp_path: Path) -> None:
    readme = README.read_text()
    command = re.search(r"```bash\npip install \. && (lagbang plan [^\n]+)\n```", readme)
    assert command, "README's first command is not `pip install . && lagbang plan ...`"
    shown = re.search(r"The first command prints[^\n]*\n[^`]*```\n(.*?)```", readme, re.S)
    assert shown, "README does not show what the first command prints"
    args = command.group(1).split()[1:]
    args = [str(ROOT / arg) if arg.startswith("robots/") else arg for arg in args]
    result = subprocess.run(
        [sys.executable, "-m", "lagbang", *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert _normalised(result.stdout) == _normalised(shown.group(1))
    for name in ("plan.json", "plan.html", "plan.png"):
        assert (tmp_path / name).stat().st_size > 0, name
