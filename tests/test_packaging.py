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
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``python -m build``: an sdist and a wheel of this checkout."""
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(ROOT)],
        check=True,
        capture_output=True,
    )
    return out


@pytest.fixture(scope="module")
def wheel_names(dist: Path) -> set[str]:
    (wheel,) = dist.glob("sail_sb3-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        return set(archive.namelist())


def test_twine_check_passes(dist: Path) -> None:
    files = sorted(str(p) for p in dist.iterdir())
    assert any(f.endswith(".tar.gz") for f in files) and any(f.endswith(".whl") for f in files)
    proc = subprocess.run(
        [sys.executable, "-m", "twine", "check", "--strict", *files],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_metadata_has_an_spdx_license(wheel_names: set[str], dist: Path) -> None:
    (wheel,) = dist.glob("sail_sb3-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        (meta,) = [n for n in archive.namelist() if n.endswith(".dist-info/METADATA")]
        metadata = archive.read(meta).decode()
    assert "License-Expression: MIT" in metadata
    assert any(n.endswith("licenses/LICENSE") for n in wheel_names)


def test_sdist_carries_the_teachers(dist: Path) -> None:
    import tarfile

    (sdist,) = dist.glob("sail_sb3-*.tar.gz")
    with tarfile.open(sdist) as archive:
        names = archive.getnames()
    assert any(n.endswith("sail_sb3/data/teachers/CartPole-v1.zip") for n in names)
    assert any(n.endswith("/LICENSE") for n in names)


def test_wheel_ships_the_trained_teachers(wheel_names: set[str]) -> None:
    shipped = shipped_trained_teachers()
    assert {"CartPole-v1", "Acrobot-v1", "LunarLander", "Pendulum-v1"} <= shipped
    for name in shipped:
        assert (SHIPPED_TEACHER_DIR / f"{name}.zip").is_file(), name
        assert f"sail_sb3/data/teachers/{name}.zip" in wheel_names, name
    assert "sail_sb3/data/teachers/results.json" in wheel_names
    # a teacher trained on normalised observations acts only with its statistics
    for stats in SHIPPED_TEACHER_DIR.glob("*.obs_norm.json"):
        assert (SHIPPED_TEACHER_DIR / stats.name.replace(".obs_norm.json", ".zip")).is_file()
        assert f"sail_sb3/data/teachers/{stats.name}" in wheel_names, stats.name


def test_wheel_has_every_module_and_nothing_else(wheel_names: set[str]) -> None:
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "sail_sb3").rglob("*.py")}
    assert modules <= wheel_names, modules - wheel_names
    assert not any(n.startswith(("tests/", "benchmarks/", "docs/")) for n in wheel_names)
