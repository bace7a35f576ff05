"""The wheel carries what an installed package needs: every module and the shipped teachers."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from sail_sb3.teachers import SHIPPED_TEACHER_DIR, shipped_trained_teachers

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory: pytest.TempPathFactory) -> set[str]:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation",
         "-q", "-w", str(out)],
        check=True,
        capture_output=True,
    )  # fmt: skip
    (wheel,) = out.glob("sail_sb3-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        return set(archive.namelist())


def test_wheel_ships_the_trained_teachers(wheel_names: set[str]) -> None:
    shipped = shipped_trained_teachers()
    assert {"CartPole-v1", "Acrobot-v1", "LunarLander", "Pendulum-v1"} <= shipped
    for name in shipped:
        assert (SHIPPED_TEACHER_DIR / f"{name}.zip").is_file(), name
        assert f"sail_sb3/data/teachers/{name}.zip" in wheel_names, name
    assert "sail_sb3/data/teachers/results.json" in wheel_names


def test_wheel_has_every_module_and_nothing_else(wheel_names: set[str]) -> None:
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "sail_sb3").rglob("*.py")}
    assert modules <= wheel_names, modules - wheel_names
    assert not any(n.startswith(("tests/", "benchmarks/", "docs/")) for n in wheel_names)
