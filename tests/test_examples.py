"""The example scripts run from the repository root and print the numbers they claim."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


def run_example(name: str, *args: str) -> str:
    result = subprocess.run(
        [sys.executable, f"examples/{name}", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_plan_double_pendulum_prints_the_certified_schedule():
    out = run_example("plan_double_pendulum.py")
    assert "final time: 0.459974 s (certified)" in out


@pytest.mark.slow
def test_certified_minimum_time_rejects_the_chatter_and_finds_the_optimum(tmp_path):
    page = tmp_path / "ur5.html"
    out = run_example("certified_minimum_time.py", "--html", str(page))
    assert "certificate ok: False; on the wrong bound on [" in out
    found = [float(t) for t in re.findall(r"certified, t_f = ([0-9.]+) s \(exact", out)]
    assert len(found) == 2  # from the chattering guess and from no guess
    assert all(abs(t - (1.0 + 2.0 * math.sqrt(1.5))) < 1e-8 for t in found)
    assert "from no guess: certified, t_f = 0.199535 s" in out
    assert "certificate ok: True" in out
    assert page.stat().st_size > 1_000_000  # meshcat's viewer and the UR5 meshes
