"""JSONL result files: which code made a record, atomic appends, reading back.

The driver of a grid is the only process that writes a results file (the executors hand it
each finished record). A record is one line, appended with a single ``write`` and flushed to
disk before the next cell is reported; a line cut short by a crash of the driver (no final
newline) is dropped when the file is next opened for writing, with a warning, so a file never
holds a half record after the driver resumes. Cells that failed are written to a sidecar file
(``<name>.failures.jsonl``): they are not results, and a resumed grid runs them again.
"""

from __future__ import annotations

import ast
import functools
import json
import os
import subprocess
import warnings
from collections import Counter
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parent.parent
#: What counts as "the code" of a record (the results being written do not): a commit that
#: changed only other files (results, docs, tests) makes the same numbers. The modules that
#: only read records (the reports, their statistics, this bookkeeping) are not the code of a
#: record either: changing how a table is rendered does not change a run's P. Nor do the
#: comments and docstrings of the Python files here: :func:`same_code` compares their syntax
#: trees without them.
CODE_PATHS = (
    "sail_sb3",
    "benchmarks",
    "pyproject.toml",
    "requirements",
    ":(exclude)benchmarks/results",
    ":(exclude,glob)**/*.md",
    ":(exclude)benchmarks/records.py",
    ":(exclude)benchmarks/report.py",
    ":(exclude)benchmarks/stats.py",
    ":(exclude)benchmarks/ablation/report.py",
)


def code_version(repo: Path = REPO_ROOT) -> dict[str, Any]:
    """The git commit of ``repo`` and whether its tracked files differ from it.

    Returns ``{"commit": <sha or None>, "dirty": <bool or None>}``; ``None`` where ``repo`` is
    not a git checkout or git is missing (an installed package, a worker node). Only changes to
    :data:`CODE_PATHS` count as dirty (not the records being written, docs or tests).
    """

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(
                ["git", "-C", str(repo), *args],
                capture_output=True,
                text=True,
                timeout=30,
                check=True,
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip()

    commit = git("rev-parse", "HEAD")
    if commit is None:
        return {"commit": None, "dirty": None}
    status = git("status", "--porcelain", "--untracked-files=no", "--", *CODE_PATHS)
    return {"commit": commit, "dirty": None if status is None else bool(status)}


def same_code(
    commit: str | None, other: str | None, repo: Path = REPO_ROOT, *, algo: str | None = None
) -> bool:
    """Whether ``commit`` and ``other`` hold the same :data:`CODE_PATHS` (``False`` where
    either is unknown or git cannot tell).

    Python files that differ only in comments, docstrings or layout count as the same (their
    syntax trees without docstrings are equal): such a change cannot move a record's numbers.
    So does a change to a ``benchmarks`` module that the modules running the grids' cells
    (:data:`CELL_MODULES`) do not import at either commit (a probe script, the tuner, the
    grid builders ``benchmarks/run.py`` and ``benchmarks.ablation``, whose settings each record
    holds): it runs none of their cells. With ``algo`` (a record's algorithm, as ``benchmarks.run``
    names it), so does a change to the sub-package of another algorithm
    (:data:`ALGORITHM_PACKAGES`), where at both commits nothing else imports that package
    (:func:`isolated_package`). Any other difference, in a Python file or not, makes other
    code (every other file of the library ``sail_sb3`` included, imported or not).
    """
    if not commit or not other:
        return False
    if commit == other:
        return True
    return _same_code(commit, other, str(repo), algo)


def _git(repo: str, *args: str) -> subprocess.CompletedProcess[str] | None:
    try:
        return subprocess.run(
            ["git", "-C", repo, *args], capture_output=True, text=True, timeout=30
        )
    except (OSError, subprocess.SubprocessError):
        return None


@functools.lru_cache(maxsize=256)
def _same_code(commit: str, other: str, repo: str, algo: str | None = None) -> bool:
    diff = _git(repo, "diff", "--name-only", "-z", commit, other, "--", *CODE_PATHS)
    if diff is None or diff.returncode != 0:
        return False
    imported: set[str] | None = None
    for path in filter(None, diff.stdout.split("\0")):
        if not path.endswith(".py"):
            return False
        package = _algorithm_package(path)
        if (
            algo is not None
            and package is not None
            and algo not in ALGORITHM_PACKAGES[package]
            and isolated_package(package, commit, repo)
            and isolated_package(package, other, repo)
        ):
            continue  # another algorithm's own code: no cell of ``algo`` runs it
        if path.startswith("benchmarks/"):
            if imported is None:
                imported = _cell_modules(commit, repo) | _cell_modules(other, repo)
            if path not in imported:
                continue
        trees = []
        for rev in (commit, other):
            blob = _git(repo, "show", f"{rev}:{path}")
            if blob is None or blob.returncode != 0:  # added or removed
                return False
            trees.append(code_tree(blob.stdout))
        if trees[0] is None or trees[0] != trees[1]:
            return False
    return True


#: The modules that run the cells of ``benchmarks.run`` and ``benchmarks.ablation``; with what
#: they import from ``benchmarks`` (:func:`benchmark_imports`), the benchmark code of a record.
#: The grid builders are not among them: ``benchmarks/run.py`` (the profiles) and the
#: ``benchmarks.ablation`` package (its variants) only build cells and hand them to the
#: harness, which records every field of the cell it ran, so what a builder decides about a
#: cell is in its record, and a record stands for a cell when its recorded cell is that cell
#: (``benchmarks.run.superseded``; both drivers re-run a cell whose record differs,
#: ``benchmarks.run.retire_superseded``). A change to a profile then makes only the cells it
#: changes run again, not the whole grid. (Were these modules to import a builder, it would be
#: code of every record again.)
CELL_MODULES = (
    "benchmarks/harness.py",
    "benchmarks/executors.py",
)


#: The library's algorithm sub-packages and the algorithms of ``benchmarks.run`` whose cells
#: run each (the harness builds an algorithm by its name, ``sail_sb3.<ALGO>``, and imitation's
#: GAIL with actions on GAIfO's class; BC is imitation's alone). A record of any other algorithm
#: runs none of a package's code, as long as nothing else imports it
#: (:func:`isolated_package`); ``tests/test_executors.py`` checks which packages each
#: algorithm's cells load.
ALGORITHM_PACKAGES: dict[str, tuple[str, ...]] = {
    "sail_sb3/sail/": ("sail",),
    "sail_sb3/bco/": ("bco",),
    "sail_sb3/iupe/": ("iupe",),
    "sail_sb3/gaifo/": ("gaifo", "gail"),
}


def _algorithm_package(path: str) -> str | None:
    return next((p for p in ALGORITHM_PACKAGES if path.startswith(p)), None)


def package_importers(package: str, files: Mapping[str, str]) -> list[str]:
    """The files among ``files`` (path -> Python source) that import the algorithm sub-package
    ``package`` (a key of :data:`ALGORITHM_PACKAGES`), other than its own files.

    Counted: in ``sail_sb3``, any ``import``/``from ... import`` of the package, a module in it,
    or its class through the package root (``from sail_sb3 import GAIFO``), anywhere in a file,
    except in ``sail_sb3/__init__.py`` (whose lazy table is how the harness builds an algorithm
    by name); in ``benchmarks``, the same at the top level of a module only (the harness imports
    GAIfO's class inside the function that builds GAIL's cells, which run it). A file that does
    not parse counts as an importer.
    """
    dotted = package.rstrip("/").replace("/", ".")
    found = []
    for path, text in sorted(files.items()):
        if path.startswith(package) or path == "sail_sb3/__init__.py":
            continue
        try:
            tree = ast.parse(text)
        except (SyntaxError, ValueError):
            found.append(path)
            continue
        nodes = tree.body if path.startswith("benchmarks/") else ast.walk(tree)
        names = [n.lower() for n in _imported_names(nodes)]
        if any(n == dotted or n.startswith(dotted + ".") for n in names):
            found.append(path)
    return found


@functools.lru_cache(maxsize=64)
def isolated_package(package: str, rev: str, repo: str) -> bool:
    """Whether at ``rev`` no file of ``sail_sb3`` and no module running the grids' cells
    (:func:`benchmark_imports` of :data:`CELL_MODULES`) imports ``package``
    (:func:`package_importers`); ``False`` where git cannot tell."""
    listing = _git(repo, "ls-tree", "-r", "-z", "--name-only", rev, "--", "sail_sb3")
    if listing is None or listing.returncode != 0:
        return False
    paths = [p for p in listing.stdout.split("\0") if p.endswith(".py")]
    paths += sorted(_cell_modules(rev, repo))
    files: dict[str, str] = {}
    for path in paths:
        blob = _git(repo, "show", f"{rev}:{path}")
        if blob is None or blob.returncode != 0:
            return False
        files[path] = blob.stdout
    return not package_importers(package, files)


@functools.lru_cache(maxsize=64)
def _cell_modules(rev: str, repo: str) -> frozenset[str]:
    def read(path: str) -> str | None:
        blob = _git(repo, "show", f"{rev}:{path}")
        return None if blob is None or blob.returncode != 0 else blob.stdout

    return frozenset(benchmark_imports(CELL_MODULES, read))


def benchmark_imports(
    entries: Iterable[str], read: Callable[[str], str | None], package: str = "benchmarks"
) -> set[str]:
    """The files of ``package`` that ``entries`` (paths of Python files) import, directly or
    through each other, the entries included (those that exist).

    Every ``import``/``from ... import`` anywhere in a file counts (inside functions too),
    each module's parent packages with it, and ``from package.mod import name`` also the
    submodule ``package/mod/name.py`` where there is one. ``read(path)`` gives a file's text
    (``None``: no such file). A module imported by a string (``importlib``) is not seen.
    """
    found: set[str] = set()
    todo = list(entries)
    while todo:
        path = todo.pop()
        if path in found:
            continue
        text = read(path)
        if text is None:
            continue
        found.add(path)
        try:
            tree = ast.parse(text)
        except (SyntaxError, ValueError):
            continue
        for name in _imported_names(ast.walk(tree)):
            parts = name.split(".")
            if parts[0] != package:
                continue
            for i in range(1, len(parts) + 1):
                stem = "/".join(parts[:i])
                todo += [f"{stem}.py", f"{stem}/__init__.py"]
    return found


def _imported_names(nodes: Iterable[ast.AST]) -> list[str]:
    """The dotted names ``nodes`` import: ``import a.b`` gives ``a.b``; ``from a import b``
    gives ``a`` and ``a.b`` (``b`` may be a submodule); relative imports are left out."""
    names: list[str] = []
    for node in nodes:
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
            names += [f"{node.module}.{a.name}" for a in node.names]
    return names


def code_tree(source: str) -> str | None:
    """The syntax tree of Python ``source`` without its docstrings, as a string (comments and
    layout are not in it); ``None`` where it does not parse."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return None
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree)


def version_counts(records: Iterable[Mapping[str, Any]]) -> dict[str, Counter[str]]:
    """Per entry of the records' ``versions`` (python, torch, cpu, ...), how many records had
    each value, in the order the entries first appear."""
    counts: dict[str, Counter[str]] = {}
    for r in records:
        for k, v in (r.get("versions") or {}).items():
            counts.setdefault(k, Counter())[str(v)] += 1
    return counts


def failures_path(out: Path) -> Path:
    """The sidecar file of the cells of ``out`` that failed."""
    return out.with_name(f"{out.stem}.failures.jsonl")


def repair(path: Path) -> int:
    """Drop a trailing partial line (a write cut short by a crash); returns the bytes dropped."""
    if not path.exists() or path.stat().st_size == 0:
        return 0
    with path.open("rb+") as f:
        f.seek(-1, os.SEEK_END)
        if f.read(1) == b"\n":
            return 0
        f.seek(0)
        data = f.read()
        keep = data.rfind(b"\n") + 1
        f.truncate(keep)
    dropped = len(data) - keep
    warnings.warn(
        f"{path}: dropped a partial last line of {dropped} bytes (a write cut short)",
        stacklevel=2,
    )
    return dropped


def append_record(path: Path, record: dict[str, Any]) -> None:
    """Append ``record`` to ``path`` as one JSON line: one ``write`` call, then ``fsync``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = (json.dumps(record) + "\n").encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        view = memoryview(data)
        while view:  # a regular file takes it whole; loop in case a write is ever short
            view = view[os.write(fd, view) :]
        os.fsync(fd)
    finally:
        os.close(fd)


def load_records(path: Path) -> list[dict[str, Any]]:
    """All complete records of a JSONL results file (a trailing partial line is skipped)."""
    if not path.exists():
        return []
    records = []
    with path.open() as f:
        for line in f:
            if not line.endswith("\n"):
                break  # cut short by a crash; repaired on the next write
            if line.strip():
                records.append(json.loads(line))
    return records


def finished_keys(path: Path) -> set[str]:
    """Keys of the cells already recorded in ``path``."""
    return {r["key"] for r in load_records(path)}


def reusable(record: Mapping[str, Any]) -> bool:
    """Whether a record may stand for its cell: it carries the commit of the code that made
    it (older records do not reproduce on current code)."""
    code = record.get("code")
    return isinstance(code, Mapping) and bool(code.get("commit"))


def stale_path(out: Path) -> Path:
    """Where :func:`retire_stale` moves the records of ``out`` that may not be reused."""
    return out.with_name(f"{out.stem}.stale.jsonl")


def retire_stale(out: Path) -> int:
    """Move the records of ``out`` without a code commit to :func:`stale_path`, so that their
    cells run again; returns how many. ``out`` is rewritten whole (temporary file, then
    rename); call it before any cell runs."""
    return retire(out, lambda r: not reusable(r))


def retire(out: Path, stale: Callable[[Mapping[str, Any]], bool]) -> int:
    """Move the records of ``out`` for which ``stale(record)`` holds to :func:`stale_path`
    (appended), so that their cells run again; returns how many. ``out`` is rewritten whole
    (temporary file, then rename); call it before any cell runs."""
    records = load_records(out)
    moved = [r for r in records if stale(r)]
    if not moved:
        return 0
    with stale_path(out).open("a") as f:
        f.writelines(json.dumps(r) + "\n" for r in moved)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text("".join(json.dumps(r) + "\n" for r in records if not stale(r)))
    os.replace(tmp, out)
    return len(moved)
