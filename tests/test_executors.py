"""Where benchmark cells run: local processes and Ray, retries, resuming, atomic records."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from benchmarks.executors import LocalExecutor, PreparedData, make_executor
from benchmarks.harness import Cell, prepare, run_cells
from benchmarks.records import (
    append_record,
    code_version,
    failures_path,
    load_records,
    repair,
)

ROOT = Path(__file__).resolve().parent.parent
_LFO = dict(n_random_steps=1000, n_steps=500, policy_gradient_steps=20, idm_gradient_steps=20)
_SAIL = tuple(sorted({**_LFO, "disc_gradient_steps": 2}.items()))


def _cells(n: int = 2, timesteps: int = 2000) -> list[Cell]:
    return [
        Cell(
            "sail",
            "CartPole-v1",
            seed,
            3,
            timesteps,
            teacher="scripted",
            kwargs=_SAIL,
            eval_episodes=5,
        )
        for seed in range(n)
    ]


def _by_key(records: list[dict]) -> dict[str, float]:
    return {r["key"]: r["p"] for r in records}


def _children_matching(text: str, parent: int | None = None) -> list[int]:
    """PIDs of processes whose command line contains ``text`` (children of ``parent``)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if text in cmdline and (parent is None or ppid == parent):
            pids.append(int(entry.name))
    return pids


def _kill_first(text: str, parent: int | None, stop: threading.Event, after: float) -> list[int]:
    """In a thread: SIGKILL the first process matching ``text`` once it has run ``after`` s."""
    killed: list[int] = []

    def loop() -> None:
        seen: dict[int, float] = {}
        while not stop.is_set() and not killed:
            now = time.monotonic()
            for pid in _children_matching(text, parent):
                seen.setdefault(pid, now)
                if now - seen[pid] >= after:
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    break
            time.sleep(0.1)

    threading.Thread(target=loop, daemon=True).start()
    return killed


# ------------------------------------------------------------------ records


def test_records_carry_the_commit_and_are_appended_whole(tmp_path: Path) -> None:
    out = tmp_path / "grid.jsonl"
    (record,) = run_cells(_cells(1), out, cache=tmp_path / "data")
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert record["code"]["commit"] == head
    assert isinstance(record["code"]["dirty"], bool)
    assert record["executor"] == "local" and record["attempts"] == 1
    assert load_records(out) == [record]
    assert out.read_text().endswith("\n")


def test_code_version_outside_a_checkout(tmp_path: Path) -> None:
    assert code_version(tmp_path) == {"commit": None, "dirty": None}


def test_a_half_written_line_is_dropped_and_the_grid_resumes(tmp_path: Path) -> None:
    out = tmp_path / "grid.jsonl"
    cells = _cells(2)
    first = run_cells(cells[:1], out, cache=tmp_path / "data")
    with out.open("a") as f:  # a driver killed in the middle of a write
        f.write('{"key": "sail|default|CartPole-v1|scripted|3|2000|1", "p": 0.')
    assert [r["key"] for r in load_records(out)] == [first[0]["key"]]  # readers skip it
    with pytest.warns(UserWarning, match="partial last line"):
        new = run_cells(cells, out, cache=tmp_path / "data")
    assert [r["key"] for r in new] == [cells[1].key]
    lines = out.read_text().splitlines()
    assert [json.loads(line)["key"] for line in lines] == [c.key for c in cells]


def test_repair_and_append_on_a_clean_file(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    append_record(path, {"key": "a"})
    append_record(path, {"key": "b"})
    assert repair(path) == 0
    assert [r["key"] for r in load_records(path)] == ["a", "b"]


def test_a_failing_cell_is_recorded_as_failed_and_the_grid_goes_on(tmp_path: Path) -> None:
    out = tmp_path / "grid.jsonl"
    good = _cells(1)[0]
    bad = Cell(
        "sail",
        "CartPole-v1",
        1,
        3,
        2000,
        teacher="scripted",
        kwargs=(*_SAIL, ("no_such_argument", 1)),
        eval_episodes=5,
    )
    with pytest.raises(RuntimeError, match="1 cell\\(s\\) failed") as info:
        run_cells([bad, good], out, cache=tmp_path / "data")
    assert bad.key in str(info.value)
    assert [r["key"] for r in load_records(out)] == [good.key]
    (failure,) = load_records(failures_path(out))
    assert failure["key"] == bad.key and "no_such_argument" in failure["error"]
    assert failure["attempts"] == 1  # the cell's own error: not retried


def test_prepare_runs_once_per_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import benchmarks.harness as harness

    calls: list[tuple] = []
    real = harness.prepare

    def counting(*args: object) -> dict:
        calls.append(args[:4])
        return real(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(harness, "prepare", counting)
    cells = _cells(3, timesteps=1500)
    run_cells(cells, tmp_path / "g.jsonl", cache=tmp_path / "data")
    assert calls == [("CartPole-v1", 3, "scripted", 5)]


def test_prepared_data_round_trip(tmp_path: Path) -> None:
    prepared = prepare("CartPole-v1", 2, "scripted", 2, tmp_path / "a")
    data = PreparedData.from_prepared(prepared)
    out = data.materialize(tmp_path)
    assert Path(out["demos"]).read_bytes() == Path(prepared["demos"]).read_bytes()
    assert Path(out["full"]).read_bytes() == Path(prepared["full"]).read_bytes()
    assert {k: out[k] for k in ("random", "teacher")} == {
        k: prepared[k] for k in ("random", "teacher")
    }


# ------------------------------------------------------------ local processes


def test_process_pool_gives_the_in_process_records(tmp_path: Path) -> None:
    cells = _cells(2)
    inline = run_cells(cells, tmp_path / "a.jsonl", cache=tmp_path / "data")
    pool = run_cells(
        cells, tmp_path / "b.jsonl", executor=LocalExecutor(workers=2), cache=tmp_path / "data"
    )
    assert _by_key(pool) == _by_key(inline)
    assert {r["peak_rss_scope"] for r in pool} == {"cell"}


def test_a_killed_local_worker_is_retried(tmp_path: Path) -> None:
    cells = _cells(2, timesteps=20_000)
    stop = threading.Event()
    killed = _kill_first("multiprocessing.spawn", os.getpid(), stop, after=3.0)
    try:
        records = run_cells(
            cells, tmp_path / "g.jsonl", executor=LocalExecutor(workers=2), cache=tmp_path / "d"
        )
    finally:
        stop.set()
    assert killed, "no worker was killed: the cells ended too soon"
    assert sorted(r["key"] for r in records) == sorted(c.key for c in cells)
    assert sorted(r["attempts"] for r in records) == [1, 2]
    assert len(load_records(tmp_path / "g.jsonl")) == 2  # each cell once
    assert not failures_path(tmp_path / "g.jsonl").exists()


def test_a_worker_that_keeps_dying_is_recorded_failed(tmp_path: Path) -> None:
    cell = _cells(1, timesteps=20_000)[0]
    stop = threading.Event()
    out = tmp_path / "g.jsonl"
    kills: list[int] = []

    def loop() -> None:  # kill every attempt
        seen: dict[int, float] = {}
        while not stop.is_set():
            for pid in _children_matching("multiprocessing.spawn", os.getpid()):
                if time.monotonic() - seen.setdefault(pid, time.monotonic()) >= 2.0:
                    os.kill(pid, signal.SIGKILL)
                    kills.append(pid)
            time.sleep(0.1)

    threading.Thread(target=loop, daemon=True).start()
    try:
        with pytest.raises(RuntimeError, match="1 cell"):
            run_cells([cell], out, executor=LocalExecutor(workers=2, max_retries=1), cache=tmp_path)
    finally:
        stop.set()
    assert len(kills) == 2
    (failure,) = load_records(failures_path(out))
    assert "SIGKILL" in failure["error"] and failure["attempts"] == 2
    assert load_records(out) == []


def _smoke_grid_command(out: Path, *, algos: str, seeds: int, workers: int) -> list[str]:
    """``python -m benchmarks.run`` on the smoke profile's CartPole cells."""
    return [
        sys.executable,
        *("-m", "benchmarks.run", "--profile", "smoke", "--envs", "CartPole-v1"),
        *("--algos", algos, "--seeds", str(seeds), "--workers", str(workers), "--out", str(out)),
    ]


def test_an_interrupted_driver_resumes_without_duplicates(tmp_path: Path) -> None:
    out = tmp_path / "grid.jsonl"
    argv = _smoke_grid_command(out, algos="sail,iupe,bco", seeds=2, workers=1)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while len(load_records(out)) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)  # the driver dies mid-grid
    proc.wait()
    before = load_records(out)
    assert 1 <= len(before) < 6, "the driver finished before it could be interrupted"
    subprocess.run(argv, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
    keys = [r["key"] for r in load_records(out)]
    assert len(keys) == 6 and len(set(keys)) == 6
    assert keys[: len(before)] == [r["key"] for r in before]


def test_a_killed_driver_leaves_no_cell_running(tmp_path: Path) -> None:
    argv = _smoke_grid_command(tmp_path / "grid.jsonl", algos="sail,iupe", seeds=1, workers=2)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    driver = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    children: list[int] = []
    while not children and time.monotonic() < deadline and driver.poll() is None:
        children = _children_matching("multiprocessing.spawn", driver.pid)
        time.sleep(0.1)
    assert children, "the driver started no worker process"
    driver.send_signal(signal.SIGKILL)  # no handler, no finally: only the kernel can clean up
    driver.wait()
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{pid}").exists() for pid in children) and time.monotonic() < deadline:
        time.sleep(0.1)
    alive = [pid for pid in children if Path(f"/proc/{pid}").exists()]
    for pid in alive:  # do not leave them behind if the assertion fails
        os.kill(pid, signal.SIGKILL)
    assert not alive, "worker processes outlived their driver"


def test_executor_options() -> None:
    import argparse

    from benchmarks.executors import executor_from_args

    args = argparse.Namespace(backend="local", address="auto", workers=1, max_retries=2)
    with pytest.raises(SystemExit, match="--backend ray"):
        executor_from_args(args)
    with pytest.raises(ValueError, match="unknown backend"):
        make_executor("dask")
    with pytest.raises(ValueError, match="workers"):
        LocalExecutor(workers=0)


# -------------------------------------------------------------------- Ray


@pytest.fixture
def ray():
    """Ray, or the test skips (the 'ray' extra is installed on one CI stack, compat)."""
    module = pytest.importorskip("ray", reason="the Ray executor needs the 'ray' extra")
    yield module
    if module.is_initialized():
        module.shutdown()


def test_ray_runs_the_smoke_grid_with_the_local_records(tmp_path: Path, ray) -> None:
    from benchmarks.run import main
    from sail_sb3.common.compat import imitation_available

    algos = "sail,iupe,bco" + (",bc,gaifo" if imitation_available() else "")
    argv = ["--profile", "smoke", "--envs", "CartPole-v1", "--algos", algos, "--workers", "2"]
    assert main([*argv, "--out", str(tmp_path / "local.jsonl")]) == 0
    # the teacher data is computed once per key by a Ray task, and cached by the driver
    (tmp_path / "data").rename(tmp_path / "local-data")
    assert main([*argv, "--backend", "ray", "--out", str(tmp_path / "ray.jsonl")]) == 0
    local, remote = load_records(tmp_path / "local.jsonl"), load_records(tmp_path / "ray.jsonl")
    assert len(local) == len(remote) >= 4
    assert _by_key(remote) == _by_key(local)
    assert all(r["executor"] == "ray" and r["ray_node_id"] for r in remote)
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == sorted(
        p.name for p in (tmp_path / "local-data").iterdir()
    )
    assert not ray.is_initialized()  # the executor shut down the instance it started


def test_a_killed_ray_worker_is_retried(tmp_path: Path, ray) -> None:
    cells = _cells(2, timesteps=20_000)
    stop = threading.Event()
    killed = _kill_first("ray::_ray_cell", None, stop, after=3.0)
    try:
        records = run_cells(
            cells, tmp_path / "g.jsonl", executor=make_executor("ray", workers=2), cache=tmp_path
        )
    finally:
        stop.set()
    assert killed, "no Ray worker was killed: the cells ended too soon"
    assert sorted(r["key"] for r in records) == sorted(c.key for c in cells)
    assert sorted(r["attempts"] for r in records) == [1, 2]
    assert len(load_records(tmp_path / "g.jsonl")) == 2


def _ray_node(*args: str, log: Path) -> subprocess.Popen:
    ray_bin = Path(sys.executable).with_name("ray")
    cmd = [str(ray_bin), "start", "--block", "--disable-usage-stats", "--num-cpus=1", *args]
    return subprocess.Popen(cmd, stdout=log.open("w"), stderr=subprocess.STDOUT)


def test_a_two_node_cluster_runs_cells_on_both_nodes(tmp_path: Path, ray) -> None:
    port = 6400 + os.getpid() % 500
    address = f"127.0.0.1:{port}"
    head = _ray_node(
        "--head",
        "--node-ip-address=127.0.0.1",
        f"--port={port}",
        "--include-dashboard=false",
        log=tmp_path / "head.log",
    )
    nodes = [head]
    try:
        time.sleep(5)
        nodes.append(
            _ray_node(f"--address={address}", "--node-ip-address=127.0.0.1", log=tmp_path / "n.log")
        )
        deadline = time.monotonic() + 60
        ray.init(address=address, log_to_driver=False)
        while len([n for n in ray.nodes() if n["Alive"]]) < 2 and time.monotonic() < deadline:
            time.sleep(0.5)
        assert len([n for n in ray.nodes() if n["Alive"]]) == 2
        ray.shutdown()
        cells = _cells(2, timesteps=4000)
        records = run_cells(
            cells,
            tmp_path / "g.jsonl",
            executor=make_executor("ray", address=address),
            cache=tmp_path / "data",
        )
        assert len(records) == 2
        assert len({r["ray_node_id"] for r in records}) == 2  # one cell per 1-CPU node
    finally:
        for node in reversed(nodes):
            node.terminate()
            node.wait(timeout=60)


def test_only_changes_to_the_code_that_runs_cells_make_other_code(tmp_path) -> None:
    from benchmarks.records import same_code

    def git(*args: str) -> str:
        cmd = ["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@t", *args]
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()

    def commit(path: str, text: str) -> str:
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text(text)
        git("add", "-A")
        git("commit", "-q", "-m", path)
        return git("rev-parse", "HEAD")

    git("init", "-q")
    files = ("sail_sb3/sail.py", "benchmarks/harness.py", "benchmarks/report.py")
    for path in files + ("benchmarks/records.py", "benchmarks/results/grid.jsonl"):
        base = commit(path, "v1\n")
    # reading and rendering records, the records themselves and docs make the same numbers
    renders = [
        commit(p, "v2\n")
        for p in (
            "benchmarks/report.py",
            "benchmarks/records.py",
            "benchmarks/stats.py",
            "benchmarks/ablation/report.py",
            "benchmarks/results/grid.jsonl",
            "benchmarks/README.md",
        )
    ]
    assert all(same_code(base, c, repo=tmp_path) for c in renders)
    # the library, the harness and the package metadata do not
    for path in ("benchmarks/harness.py", "sail_sb3/sail.py", "pyproject.toml"):
        later = commit(path, "v3\n")
        assert not same_code(renders[-1], later, repo=tmp_path), path
        renders[-1] = later


def test_comments_and_docstrings_are_not_other_code(tmp_path) -> None:
    from benchmarks.records import code_tree, same_code

    def git(*args: str) -> str:
        cmd = ["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@t", *args]
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()

    def commit(text: str) -> str:
        (tmp_path / "sail_sb3").mkdir(exist_ok=True)
        (tmp_path / "sail_sb3" / "lfo.py").write_text(text)
        git("add", "-A")
        git("commit", "-q", "-m", "x")
        return git("rev-parse", "HEAD")

    git("init", "-q")
    base = commit('"""Module."""\n\n\ndef f(x):\n    """Doc."""\n    return x + 1  # one\n')
    # a reworded comment, docstring, a removed docstring, another layout: the same numbers
    reworded = commit(
        '"""The module."""\n\ndef f(x):\n    """Other doc."""\n    return (x +\n  1)\n'
    )
    undocumented = commit("def f(x):\n    return x + 1\n")
    assert same_code(base, reworded, repo=tmp_path)
    assert same_code(base, undocumented, repo=tmp_path)
    # code that runs is other code, a string constant included, and so is a broken file
    for text in (
        "def f(x):\n    return x + 2\n",
        'def f(x):\n    s = "doc"\n    return x + 1\n',
        "def f(x):\n    return x +\n",
    ):
        assert not same_code(base, commit(text), repo=tmp_path), text
    assert code_tree("def f(:\n") is None
    # an added or removed Python file is other code
    (tmp_path / "sail_sb3" / "new.py").write_text('"""Only a docstring."""\n')
    git("add", "-A")
    git("commit", "-q", "-m", "new")
    assert not same_code(undocumented, git("rev-parse", "HEAD"), repo=tmp_path)


def _repo_committer(root: Path) -> Any:
    """A new git repository at ``root``, and a function committing ``{path: text}`` files to
    it that returns the new commit."""

    def git(*args: str) -> str:
        cmd = ["git", "-C", str(root), "-c", "user.name=t", "-c", "user.email=t@t", *args]
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()

    def commit(files: dict[str, str]) -> str:
        for path, text in files.items():
            (root / path).parent.mkdir(parents=True, exist_ok=True)
            (root / path).write_text(text)
        git("add", "-A")
        git("commit", "-q", "-m", "x")
        return git("rev-parse", "HEAD")

    git("init", "-q")
    return commit


def test_a_benchmark_module_no_grid_imports_is_not_other_code(tmp_path) -> None:
    from benchmarks.records import benchmark_imports, same_code

    commit = _repo_committer(tmp_path)
    base = commit(
        {
            "benchmarks/__init__.py": "",
            "benchmarks/harness.py": "def run():\n    from benchmarks.util import f\n",
            "benchmarks/util.py": "def f():\n    return 1\n",
            "benchmarks/probe.py": "from benchmarks import harness\n",
            "sail_sb3/unused.py": "X = 1\n",
        }
    )
    # a probe script: no cell of a grid runs it, at either commit
    probe = commit({"benchmarks/probe.py": "from benchmarks import harness\nY = 2\n"})
    assert same_code(base, probe, repo=tmp_path)
    # what the harness imports (inside a function too) is the code of every cell
    util = commit({"benchmarks/util.py": "def f():\n    return 2\n"})
    assert not same_code(probe, util, repo=tmp_path)
    # a module the harness starts to import is other code, and so is the library, used or not
    uses_probe = commit({"benchmarks/harness.py": "import benchmarks.probe\n"})
    assert not same_code(util, uses_probe, repo=tmp_path)
    assert not same_code(uses_probe, commit({"sail_sb3/unused.py": "X = 2\n"}), repo=tmp_path)

    files = {
        "benchmarks/run.py": "from benchmarks.ablation.grid import cells\n",
        "benchmarks/ablation/__init__.py": "",
        "benchmarks/ablation/grid.py": "from benchmarks import stats, nothing\n",
        "benchmarks/stats.py": "",
    }
    assert benchmark_imports(["benchmarks/run.py"], files.get) == set(files)


def test_the_grid_builder_is_not_the_code_of_a_record(tmp_path) -> None:
    from benchmarks.records import same_code

    commit = _repo_committer(tmp_path)
    base = commit(
        {
            "benchmarks/__init__.py": "",
            "benchmarks/harness.py": "def run_cell(cell):\n    return cell\n",
            "benchmarks/run.py": "from benchmarks.harness import run_cell\nBC = {'n': 3000}\n",
        }
    )
    # a profile's change: the cells it builds are in their records (benchmarks.run.superseded)
    profile = commit(
        {"benchmarks/run.py": "from benchmarks.harness import run_cell\nBC = {'n': 20000}\n"}
    )
    assert same_code(base, profile, repo=tmp_path)
    harness = commit({"benchmarks/harness.py": "X = 1\n"})
    assert not same_code(profile, harness, repo=tmp_path)
    # nor is the ablation's table of variants, which also only builds cells
    ablation = commit({"benchmarks/ablation/grid.py": "from benchmarks.run import BC\n"})
    assert same_code(harness, ablation, repo=tmp_path)
    # were the code that runs cells to import it, the builder would be the code of every cell
    imports = commit(
        {"benchmarks/harness.py": "def run_cell(cell):\n    from benchmarks import run\n"}
    )
    assert not same_code(imports, commit({"benchmarks/run.py": "BC = {}\n"}), repo=tmp_path)


def test_another_algorithms_package_is_not_other_code_while_nothing_else_imports_it(
    tmp_path,
) -> None:
    from benchmarks.records import same_code

    commit = _repo_committer(tmp_path)
    base = commit(
        {
            "benchmarks/__init__.py": "",
            "benchmarks/harness.py": "def gail():\n    from sail_sb3.gaifo import GAIfO\n",
            "sail_sb3/__init__.py": "from sail_sb3.gaifo import GAIFO\n",
            "sail_sb3/common/lfo.py": "X = 1\n",
            "sail_sb3/gaifo/gaifo.py": "R = 'gail'\n",
            "sail_sb3/sail/sail.py": "from sail_sb3.common import lfo\n",
        }
    )
    gaifo = commit({"sail_sb3/gaifo/gaifo.py": "R = 'log-d'\n"})
    # the records of the algorithms that do not run GAIfO's package keep their code
    for algo in ("sail", "bco", "iupe", "bc"):
        assert same_code(base, gaifo, repo=tmp_path, algo=algo), algo
    # GAIfO's and GAIL's (and a record that does not say) do not
    for algo in ("gaifo", "gail", None):
        assert not same_code(base, gaifo, repo=tmp_path, algo=algo), algo
    # SAIL's own package is other code for SAIL only; the shared code for every algorithm
    sail = commit({"sail_sb3/sail/sail.py": "from sail_sb3.common import lfo\nY = 2\n"})
    assert same_code(gaifo, sail, repo=tmp_path, algo="gaifo")
    assert not same_code(gaifo, sail, repo=tmp_path, algo="sail")
    shared = commit({"sail_sb3/common/lfo.py": "X = 2\n"})
    assert not same_code(sail, shared, repo=tmp_path, algo="gaifo")
    # once other code imports GAIfO's package (the library anywhere, a cell module at its top
    # level, a module that does not parse), a change to it is everyone's
    for importer in (
        {"sail_sb3/common/lfo.py": "X = 2\nfrom sail_sb3.gaifo.gaifo import R\n"},
        {"sail_sb3/common/lfo.py": "def f():\n    from sail_sb3 import GAIFO\n"},
        {"benchmarks/harness.py": "import sail_sb3.gaifo\n"},
        {"sail_sb3/common/lfo.py": "def f(:\n"},
    ):
        importing = commit(importer)
        changed = commit({"sail_sb3/gaifo/gaifo.py": f"R = {importing[:6]!r}\n"})
        assert not same_code(importing, changed, repo=tmp_path, algo="sail"), importer
        commit({"sail_sb3/common/lfo.py": "X = 2\n", "benchmarks/harness.py": "\n"})


def test_each_algorithms_cells_load_only_its_own_package(tmp_path: Path) -> None:
    """What :data:`benchmarks.records.ALGORITHM_PACKAGES` claims, on today's code: a smoke
    cell of each algorithm (its own process) imports the algorithm sub-packages it lists for
    it, and no other."""
    from benchmarks.records import ALGORITHM_PACKAGES
    from sail_sb3.common.compat import imitation_available

    algos = ["sail", "bco", "iupe"] + (["gaifo", "gail", "bc"] if imitation_available() else [])
    script = (
        "import json, sys\n"
        "from benchmarks import run\n"
        "assert run.main(sys.argv[1:]) == 0\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('sail_sb3.'))))\n"
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    procs = {}
    for algo in algos:
        argv = _smoke_grid_command(tmp_path / f"{algo}.jsonl", algos=algo, seeds=1, workers=1)
        argv = [sys.executable, "-c", script, *argv[3:]]
        procs[algo] = subprocess.Popen(
            argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
        )
        if len(procs) % 2 == 0:  # two at a time, on two cores
            for proc in procs.values():
                proc.wait(timeout=600)
    for algo, proc in procs.items():
        out, _ = proc.communicate(timeout=600)
        assert proc.returncode == 0, algo
        loaded = set(json.loads(out.strip().splitlines()[-1]))
        assert load_records(tmp_path / f"{algo}.jsonl"), algo
        for package, runs in ALGORITHM_PACKAGES.items():
            module = package.rstrip("/").replace("/", ".")
            assert (module in loaded) == (algo in runs), (algo, module)


def test_the_report_marks_runs_made_by_other_code() -> None:
    from benchmarks.records import same_code
    from benchmarks.report import made_by, provenance

    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert same_code(head, head) and not same_code(None, head)
    assert not same_code("0" * 40, head)  # git cannot tell: not the same code
    clean = {"code": {"commit": head, "dirty": False}}
    dirty = {"code": {"commit": head, "dirty": True}}
    old: dict = {}  # a record from before records carried their commit
    assert made_by(clean, head) and not made_by(dirty, head) and not made_by(old, head)
    text = "\n".join(provenance([clean, dirty, old], head))
    assert "2 of 3 runs were made by other code" in text
    assert "uncommitted changes" in text and "unknown" in text


def test_ray_executor_options(ray) -> None:
    import argparse

    from benchmarks.executors import RayExecutor, add_executor_args, executor_from_args

    parser = argparse.ArgumentParser()
    add_executor_args(parser)
    args = parser.parse_args(
        ["--backend", "ray", "--address", "auto", "--cpus-per-cell", "2", "--gpus-per-cell", "0.5"]
    )
    executor = executor_from_args(args)
    assert isinstance(executor, RayExecutor)
    assert (executor.address, executor.num_cpus, executor.num_gpus) == ("auto", 2, 0.5)
    assert not ray.is_initialized()  # nothing starts before run()
