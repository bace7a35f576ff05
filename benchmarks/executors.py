"""Where the cells of a grid run: this process, a pool of local processes, or a Ray cluster.

Every executor takes the cells to run and yields events as they happen: ``Started(cell,
attempt)`` and ``Finished(cell, record, error, attempts)``. The driver
(:func:`benchmarks.harness.run_cells`) writes the records; executors never touch the results
file. A cell whose worker process dies (killed, out of memory, a lost node) is run again, up to
``max_retries`` times, then reported failed with the reason; an exception raised by the cell's
own code is reported failed at once (a seeded cell would fail the same way again).

* :class:`LocalExecutor` (no extra dependency): ``workers=1`` runs cells in this process
  (simplest tracebacks); ``workers >= 2`` runs each cell in a fresh process (``spawn``), so
  each record's ``peak_rss_mb`` is that cell's own.
* :class:`RayExecutor` (``pip install "sail-sb3[ray]"``): each cell is a Ray task
  (``num_cpus=1`` by default, GPUs for cells with ``device="cuda..."``), run once per worker
  process (``max_calls=1``, so ``peak_rss_mb`` is the cell's own). The teacher data of each
  ``(env, n_demos, teacher, eval_episodes)`` key is computed once, as a task of its own (or read
  from the driver's cache), and reaches the cells through Ray's object store; the
  ``benchmarks`` package travels with the job (``runtime_env`` ``py_modules``), so a worker
  node needs only ``sail-sb3`` installed. Without an address Ray starts on this machine; with
  one (``auto`` or ``HOST:PORT``) it joins that cluster.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import socket
import sys
import tempfile
import traceback
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from benchmarks.harness import Cell

#: The key of a cell's teacher data: ``(env, n_demos, teacher, eval_episodes)``.
DataKey = tuple[str, int, str, int]

BACKENDS = ("local", "ray")


def data_key(cell: Cell) -> DataKey:
    """Which prepared teacher data ``cell`` reads."""
    return (cell.env, cell.n_demos, cell.teacher, cell.eval_episodes)


@dataclasses.dataclass(frozen=True)
class Started:
    """A cell began running (``attempt`` counts from 1)."""

    cell: Cell
    attempt: int


@dataclasses.dataclass(frozen=True)
class Finished:
    """A cell ended: ``record`` on success, else ``error`` (the reason, with a traceback)."""

    cell: Cell
    record: dict[str, Any] | None
    error: str | None
    attempts: int


Event = Started | Finished


@dataclasses.dataclass(frozen=True)
class PreparedData:
    """A key's teacher data as bytes, to ship to a worker that does not share our disk.

    Attributes:
        demos: the observation-only npz file's bytes.
        full: the npz with the teacher's actions (read by BC and GAIL).
        refs: the references (``random``, ``teacher``, ``teacher_std``).
    """

    demos: bytes
    full: bytes
    refs: dict[str, Any]

    @classmethod
    def from_prepared(cls, prepared: dict[str, Any]) -> PreparedData:
        """Read the files of :func:`benchmarks.harness.prepare`'s result."""
        refs = {k: v for k, v in prepared.items() if k not in ("demos", "full")}
        return cls(Path(prepared["demos"]).read_bytes(), Path(prepared["full"]).read_bytes(), refs)

    def materialize(self, directory: Path) -> dict[str, Any]:
        """Write the files into ``directory``; returns a dict like ``prepare``'s."""
        demos, full = directory / "demos.npz", directory / "full.npz"
        demos.write_bytes(self.demos)
        full.write_bytes(self.full)
        return {"demos": str(demos), "full": str(full), **self.refs}


class Executor:
    """Runs cells; subclasses implement :meth:`run`.

    Args:
        max_retries: times a cell is run again after its worker process died.
    """

    name = "base"

    def __init__(self, *, max_retries: int = 2) -> None:
        if max_retries < 0:
            raise ValueError(f"max_retries must be >= 0, got {max_retries}")
        self.max_retries = int(max_retries)

    def run(self, cells: Sequence[Cell], cache: Path) -> Iterator[Event]:
        """Run ``cells`` (teacher data cached under ``cache``); yields events as they happen."""
        raise NotImplementedError


def _died(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        import signal

        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"worker process died ({name})"
    return (
        f"worker process died (exit code {exitcode}) without a result (its stderr is above; "
        "a script that runs cells on local processes needs an `if __name__ == '__main__':` guard)"
    )


def _die_with_parent(parent: int) -> None:
    """Have the kernel kill this process when the driver dies (Linux ``PR_SET_PDEATHSIG``),
    so a driver killed outright leaves no cell running on; elsewhere a no-op."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the driver died before the request took effect
        os._exit(1)


def _child(conn: Any, parent: int, cell: Cell, prepared: dict[str, Any]) -> None:
    """A local worker process: one cell, its record (or the traceback) sent back."""
    _die_with_parent(parent)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from benchmarks.harness import run_cell

    try:
        record = run_cell(cell, prepared)
        conn.send(("ok", {**record, "peak_rss_scope": "cell", "host": socket.gethostname()}))
    except Exception:
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


class LocalExecutor(Executor):
    """Cells on this machine: in this process (``workers=1``) or one fresh process per cell.

    Args:
        workers: cells at a time; 1 runs them in this process (a cell that kills the process
            cannot be retried there).
        max_retries: see :class:`Executor`.
    """

    name = "local"

    def __init__(self, *, workers: int = 1, max_retries: int = 2) -> None:
        super().__init__(max_retries=max_retries)
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)

    def _prepare_all(self, cells: Sequence[Cell], cache: Path) -> dict[DataKey, dict[str, Any]]:
        from benchmarks.harness import prepare

        out: dict[DataKey, dict[str, Any]] = {}
        for cell in cells:
            key = data_key(cell)
            if key not in out:  # once per key, not per cell
                out[key] = prepare(*key, cache)
        return out

    def run(self, cells: Sequence[Cell], cache: Path) -> Iterator[Event]:
        from benchmarks.harness import run_cell

        prepared = self._prepare_all(cells, cache)
        if self.workers == 1:
            for cell in cells:
                yield Started(cell, 1)
                try:
                    record = run_cell(cell, prepared[data_key(cell)])
                except Exception:  # one failed cell must not stop a long grid
                    yield Finished(cell, None, traceback.format_exc(), 1)
                    continue
                # the driver's peak so far, not this cell's own
                scope = {"peak_rss_scope": "driver", "host": socket.gethostname()}
                yield Finished(cell, {**record, **scope}, None, 1)
            return
        yield from self._run_processes(cells, prepared)

    def _run_processes(
        self, cells: Sequence[Cell], prepared: dict[DataKey, dict[str, Any]]
    ) -> Iterator[Event]:
        import multiprocessing as mp
        from multiprocessing.connection import wait

        ctx = mp.get_context("spawn")  # no inherited threads or torch state
        pending = [(cell, 1) for cell in reversed(cells)]  # pop() from the end: grid order
        running: dict[Any, tuple[Any, Any, Cell, int]] = {}  # sentinel -> (proc, conn, ...)
        try:
            while pending or running:
                while pending and len(running) < self.workers:
                    cell, attempt = pending.pop()
                    parent, child = ctx.Pipe(duplex=False)
                    proc = ctx.Process(
                        target=_child,
                        args=(child, os.getpid(), cell, prepared[data_key(cell)]),
                        daemon=True,
                    )
                    proc.start()
                    child.close()
                    running[proc.sentinel] = (proc, parent, cell, attempt)
                    yield Started(cell, attempt)
                conns = {entry[1]: sentinel for sentinel, entry in running.items()}
                ready = wait([*running, *conns])
                for obj in ready:
                    sentinel = conns.get(obj, obj)
                    if sentinel not in running:
                        continue  # both the pipe and the sentinel were ready
                    proc, conn, cell, attempt = running.pop(sentinel)
                    message = None
                    try:
                        if conn.poll():
                            message = conn.recv()
                    except (EOFError, OSError):
                        message = None
                    proc.join()
                    conn.close()
                    if message is None:
                        reason = _died(proc.exitcode)
                        if attempt <= self.max_retries:
                            print(f"{cell.key}: {reason}; retrying", flush=True)
                            pending.append((cell, attempt + 1))
                        else:
                            yield Finished(cell, None, f"{reason}, {attempt} attempt(s)", attempt)
                    elif message[0] == "ok":
                        yield Finished(cell, message[1], None, attempt)
                    else:
                        yield Finished(cell, None, message[1], attempt)
        finally:  # interrupted: no orphans; the driver resumes from the records later
            for proc, conn, _, _ in running.values():
                proc.kill()
                proc.join()
                conn.close()


def _ray_cell(cell: Cell, data: PreparedData) -> dict[str, Any]:
    """A Ray task: one cell on the teacher data shipped to it."""
    import ray

    from benchmarks.harness import run_cell

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    with tempfile.TemporaryDirectory(prefix="sail_sb3_cell_") as tmp:
        record = run_cell(cell, data.materialize(Path(tmp)))
    return {
        **record,
        "peak_rss_scope": "cell",  # max_calls=1: a fresh worker process per cell
        "host": socket.gethostname(),
        "ray_node_id": ray.get_runtime_context().get_node_id(),
    }


def _ray_prepare(key: DataKey) -> PreparedData:
    """A Ray task: a key's teacher data, computed on whichever node runs it."""
    from benchmarks.harness import prepare

    with tempfile.TemporaryDirectory(prefix="sail_sb3_prepare_") as tmp:
        return PreparedData.from_prepared(prepare(*key, Path(tmp)))


class RayExecutor(Executor):
    """Cells as Ray tasks, on this machine or a cluster.

    Args:
        address: ``None`` starts Ray on this machine (``workers`` CPUs); ``"auto"`` or
            ``"HOST:PORT"`` joins a running cluster (``ray start --head`` there).
        workers: CPUs of a local Ray instance (``None``: all of them); ignored with an address.
        num_cpus: CPUs per cell task.
        num_gpus: GPUs per cell task whose kwargs say ``device="cuda..."`` (others get none).
        max_retries: see :class:`Executor`.
    """

    name = "ray"

    def __init__(
        self,
        *,
        address: str | None = None,
        workers: int | None = None,
        num_cpus: float = 1,
        num_gpus: float = 1,
        max_retries: int = 2,
    ) -> None:
        super().__init__(max_retries=max_retries)
        try:
            import ray  # noqa: F401
        except ImportError as exc:
            raise ImportError("the Ray executor needs Ray: pip install 'sail-sb3[ray]'") from exc
        self.address = address
        self.workers = workers
        self.num_cpus = num_cpus
        self.num_gpus = num_gpus

    def _init(self) -> bool:
        """Connect (or start) Ray; returns whether this call started it."""
        import ray

        if ray.is_initialized():
            return False
        package = Path(__file__).resolve().parent
        runtime_env = {
            "py_modules": [str(package)],  # the benchmarks package travels with the job
            "excludes": ["results/", "teachers/", "__pycache__/"],
            "env_vars": {"OMP_NUM_THREADS": "1"},
        }
        kwargs: dict[str, Any] = {
            "runtime_env": runtime_env,
            "include_dashboard": False,
            "log_to_driver": False,
        }
        if self.address is None:  # "local": a new instance, never a cluster found on the side
            kwargs["num_cpus"] = self.workers or os.cpu_count() or 1
        ray.init(address=self.address or "local", **kwargs)
        return True

    def run(self, cells: Sequence[Cell], cache: Path) -> Iterator[Event]:
        import ray
        from ray.exceptions import RayError, RayTaskError

        from benchmarks.harness import prepare_paths

        started = self._init()
        try:
            prepare_task = ray.remote(num_cpus=1, max_retries=self.max_retries)(_ray_prepare)
            cell_task = ray.remote(max_calls=1, max_retries=0)(_ray_cell)  # retries: below
            data: dict[DataKey, Any] = {}
            computing: dict[Any, DataKey] = {}  # prepare refs whose data the driver caches
            for cell in cells:
                key = data_key(cell)
                if key in data:
                    continue
                cached = prepare_paths(*key, cache)
                if all(Path(cached[k]).exists() for k in ("demos", "full", "refs")):
                    from benchmarks.harness import prepare

                    data[key] = ray.put(PreparedData.from_prepared(prepare(*key, cache)))
                else:
                    data[key] = prepare_task.remote(key)
                    computing[data[key]] = key

            def submit(cell: Cell) -> Any:
                gpu = str(dict(cell.kwargs).get("device", "cpu")).startswith("cuda")
                return cell_task.options(
                    num_cpus=self.num_cpus, num_gpus=self.num_gpus if gpu else 0
                ).remote(cell, data[data_key(cell)])

            running: dict[Any, tuple[Cell, int]] = {}
            for cell in cells:
                running[submit(cell)] = (cell, 1)
                yield Started(cell, 1)
            while running or computing:
                ready, _ = ray.wait([*running, *computing], num_returns=1)
                ref = ready[0]
                if ref in computing:  # fill the driver's cache for the next run
                    key = computing.pop(ref)
                    try:
                        _write_cache(ray.get(ref), prepare_paths(*key, cache))
                    except RayError:
                        pass  # its cells report the error
                    continue
                cell, attempt = running.pop(ref)
                try:
                    record = ray.get(ref)
                except RayTaskError:  # the cell's own code raised (or its data failed)
                    yield Finished(cell, None, traceback.format_exc(), attempt)
                    continue
                except RayError as exc:  # the worker or its node died
                    reason = f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
                    if attempt <= self.max_retries:
                        print(f"{cell.key}: {reason}; retrying", flush=True)
                        running[submit(cell)] = (cell, attempt + 1)
                        yield Started(cell, attempt + 1)
                    else:
                        yield Finished(cell, None, f"{reason}, {attempt} attempt(s)", attempt)
                    continue
                yield Finished(cell, record, None, attempt)
        finally:
            if started:
                ray.shutdown()


def _write_cache(data: PreparedData, paths: dict[str, str]) -> None:
    import json

    Path(paths["demos"]).parent.mkdir(parents=True, exist_ok=True)
    for name, blob in (("demos", data.demos), ("full", data.full)):
        if not Path(paths[name]).exists():
            Path(paths[name]).write_bytes(blob)
    if not Path(paths["refs"]).exists():
        Path(paths["refs"]).write_text(json.dumps(data.refs))


def add_executor_args(parser: argparse.ArgumentParser) -> None:
    """``--backend``, ``--workers``, ``--address``, ``--cpus-per-cell``, ``--gpus-per-cell``,
    ``--max-retries`` on a benchmark's CLI."""
    group = parser.add_argument_group("where the cells run")
    group.add_argument(
        "--backend",
        default="local",
        choices=BACKENDS,
        help="local (default): this process or a pool of processes; ray: Ray tasks "
        "(pip install 'sail-sb3[ray]')",
    )
    group.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="cells at a time on this machine (local, or a Ray instance started here)",
    )
    group.add_argument(
        "--address",
        default=None,
        help="Ray cluster to join (auto or HOST:PORT); default: start Ray on this machine",
    )
    group.add_argument(
        "--cpus-per-cell",
        type=float,
        default=1,
        help="Ray: CPUs each cell task asks for (default 1)",
    )
    group.add_argument(
        "--gpus-per-cell",
        type=float,
        default=1,
        help="Ray: GPUs a cell whose kwargs say device='cuda...' asks for (default 1; other "
        "cells ask for none)",
    )
    group.add_argument(
        "--max-retries",
        type=int,
        default=2,
        help="times a cell is re-run after its worker process died (default 2)",
    )


def executor_from_args(args: argparse.Namespace) -> Executor:
    """The executor a benchmark's :func:`add_executor_args` options describe."""
    if args.backend == "ray":
        return RayExecutor(
            address=args.address,
            workers=args.workers,
            num_cpus=getattr(args, "cpus_per_cell", 1),
            num_gpus=getattr(args, "gpus_per_cell", 1),
            max_retries=args.max_retries,
        )
    if args.address:
        raise SystemExit("--address needs --backend ray")
    return LocalExecutor(workers=args.workers, max_retries=args.max_retries)


def make_executor(
    backend: str = "local", *, workers: int = 1, address: str | None = None, max_retries: int = 2
) -> Executor:
    """An executor by name (``"local"`` or ``"ray"``)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; known: {list(BACKENDS)}")
    if backend == "ray":
        return RayExecutor(address=address, workers=workers, max_retries=max_retries)
    return LocalExecutor(workers=workers, max_retries=max_retries)
