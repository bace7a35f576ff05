"""Hyper-parameter files in rl-baselines3-zoo's style: one YAML file per algorithm.

A file maps environment ids to the constructor arguments of the algorithm on that env, plus
rl-zoo3's ``n_timesteps`` (the training budget)::

    # sail, tuned by: python -m benchmarks.tune --algo sail --env LunarLander --trials 50
    LunarLander:
      n_timesteps: 60000
      learning_rate: 0.00042
      adversarial_coef: 0.08

Environment keys are matched like :func:`~sail_sb3.common.compat.canonical_env_name`: a key
``LunarLander-v2`` serves ``LunarLander``, ``LunarLander-v3`` and ``LunarLander-v2`` alike, on
either stack. A file may instead group several algorithms, ``{algo: {env: {...}}}``; then
``algo`` picks the section.

Values are plain YAML (numbers, strings, booleans, lists, mappings such as
``policy_kwargs: {net_arch: [64, 64]}``); nothing is evaluated as Python. rl-zoo3's
``lin_<value>`` learning rates become a :class:`~sail_sb3.common.zoo.LinearSchedule`, and
strings such as ``1e-4`` (which YAML 1.1 reads as strings) become floats.

``benchmarks/tune.py`` writes these files with :func:`save_hyperparams`; ``sail-sb3 train
--hyperparams FILE`` and ``benchmarks.run --hyperparams FILE`` read them with
:func:`load_hyperparams`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from sail_sb3.common.compat import canonical_env_name, resolve_env_id
from sail_sb3.common.zoo import LinearSchedule

__all__ = [
    "RESERVED_KEYS",
    "load_hyperparams",
    "parse_hyperparams",
    "plain_hyperparams",
    "save_hyperparams",
]

#: Keys of an entry that are not constructor arguments: rl-zoo3's training budget, policy and
#: number of parallel envs (``sail-sb3 train`` maps them to ``--timesteps``, ``--policy`` and
#: ``--n-envs``).
RESERVED_KEYS = ("n_timesteps", "policy", "n_envs")

#: Algorithm names a file may be named after (``<algo>.yml``) or grouped by.
KNOWN_ALGOS = ("sail", "bco", "iupe", "gaifo", "gail", "bc")

_FLOAT = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)$")
_TOP_KEY = re.compile(r"^[^\s#][^:]*:")


def _read(path: Path) -> Any:
    if not path.is_file():
        raise FileNotFoundError(f"hyper-parameter file not found: {path}")
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ValueError(f"{path} is not valid YAML: {' '.join(str(exc).split())}") from None


def _is_env_table(data: Any) -> bool:
    return isinstance(data, dict) and all(isinstance(k, str) for k in data)


def _convert(value: Any) -> Any:
    """Strings YAML left as strings that rl-zoo3 reads as numbers or schedules."""
    if isinstance(value, str):
        if _FLOAT.match(value):
            return float(value)
        if value.startswith("lin_"):
            try:
                return LinearSchedule(float(value[4:]))
            except ValueError:
                return value
    if isinstance(value, dict):
        return {k: _convert(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_convert(v) for v in value]
    return value


def _same_env(key: str, env: str) -> bool:
    """Whether the file key ``key`` names ``env`` (same canonical name or resolved id)."""
    return canonical_env_name(key) == canonical_env_name(env) or resolve_env_id(
        key
    ) == resolve_env_id(env)


def _find_env(table: dict[str, Any], env: str, path: Path) -> str:
    """The key of ``table`` that names ``env`` (exact, then by canonical name / resolved id)."""
    if env in table:
        return env
    matches = [k for k in table if _same_env(k, env)]
    if len(matches) == 1:
        return matches[0]
    if not matches:
        raise ValueError(
            f"{path} has no entry for environment {env!r}; it has: {', '.join(sorted(table))}"
        )
    raise ValueError(f"{path} has several entries for environment {env!r}: {sorted(matches)}")


def load_hyperparams(path: str | Path, *, env: str, algo: str | None = None) -> dict[str, Any]:
    """The hyper-parameters of ``env`` in an rl-zoo3-style YAML file.

    Args:
        path: the YAML file (``benchmarks/hyperparams/<algo>.yml``).
        env: environment id; any version of a versioned env (``LunarLander``,
            ``LunarLander-v2``, ``LunarLander-v3``) finds the same entry.
        algo: the algorithm the values are for (``sail``, ``bco``, ``iupe``, ...). In a file
            grouped by algorithm it picks the section; a file named after another algorithm
            (``bco.yml`` for ``algo="sail"``) is refused. ``None``: no check.

    Returns:
        A new dict: the entry's constructor arguments, with its :data:`RESERVED_KEYS`
        (``n_timesteps``, ...) where the file has them.

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if the file has no entry for ``env`` (the message lists the envs it
            has), is not valid YAML, its top level is not a mapping of env ids
            (or of algorithms to such mappings), the entry is not a mapping, ``algo`` has no
            section in a grouped file, or the file is named after another algorithm.
    """
    path = Path(path)
    data = _read(path)
    if not _is_env_table(data) or not data:
        raise ValueError(
            f"{path}: unknown format: expected a mapping of environment ids to mappings of "
            f"hyper-parameters (rl-zoo3 style), got {type(data).__name__}"
            + (" (empty file)" if data is None or data == {} else "")
        )
    grouped = all(k.lower() in KNOWN_ALGOS and _is_env_table(v) for k, v in data.items())
    if grouped:
        if algo is None:
            raise ValueError(
                f"{path} holds several algorithms ({', '.join(sorted(data))}): pass algo"
            )
        sections = {k.lower(): v for k, v in data.items()}
        if algo.lower() not in sections:
            raise ValueError(
                f"{path} has no section for algorithm {algo!r}; it has: {', '.join(sorted(data))}"
            )
        data = sections[algo.lower()]
    elif algo is not None and path.stem.lower() in KNOWN_ALGOS and path.stem.lower() != algo:
        raise ValueError(f"{path} holds {path.stem.lower()}'s hyper-parameters, not {algo}'s")
    key = _find_env(data, env, path)
    entry = data[key]
    if entry is None:
        entry = {}
    if not isinstance(entry, dict) or not all(isinstance(k, str) for k in entry):
        raise ValueError(
            f"{path}: the entry of {key!r} must be a mapping of argument names to values, got "
            f"{type(entry).__name__}: {entry!r}"
        )
    return parse_hyperparams(entry)


def parse_hyperparams(entry: Mapping[str, Any]) -> dict[str, Any]:
    """Constructor arguments from their YAML form: ``lin_<value>`` becomes a
    :class:`~sail_sb3.common.zoo.LinearSchedule`, ``"1e-4"`` a float (the inverse of
    :func:`plain_hyperparams`).

    Args:
        entry: argument names to values, as a YAML file or a JSON record holds them.

    Returns:
        A new dict of the values the algorithms' constructors take.
    """
    return {k: _convert(v) for k, v in entry.items()}


def plain_hyperparams(entry: Mapping[str, Any]) -> dict[str, Any]:
    """Constructor arguments as plain YAML / JSON values (a schedule as ``lin_<value>``).

    Args:
        entry: argument names to values.

    Returns:
        A new dict that :func:`parse_hyperparams` turns back into ``entry``.

    Raises:
        TypeError: for a value with no plain form (e.g. a lambda schedule).
    """
    return {str(k): _plain(v) for k, v in entry.items()}


def _plain(value: Any) -> Any:
    """``value`` as plain YAML types (numpy scalars, tuples -> Python numbers, lists)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or type(value) in (bool, int, float, str):
        return value
    if hasattr(value, "item"):  # numpy scalar (np.float64 subclasses float)
        return _plain(value.item())
    for kind in (bool, int, float, str):
        if isinstance(value, kind):
            return kind(value)
    if isinstance(value, LinearSchedule):
        return f"lin_{value.start}"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} to a hyper-parameter file")


def _blocks(text: str) -> tuple[list[str], list[tuple[str, list[str]]]]:
    """A file's header comment and its top-level entries, each with the comments above it."""
    lines = text.splitlines()
    header: list[str] = []
    blocks: list[tuple[str, list[str]]] = []
    pending: list[str] = []
    i = 0
    # the file header: leading comment lines up to the first blank line
    while i < len(lines) and lines[i].startswith("#"):
        header.append(lines[i])
        i += 1
    if i < len(lines) and lines[i].strip():  # no blank line: the comment belongs to an entry
        pending, header = header, []
    for line in lines[i:]:
        if _TOP_KEY.match(line):
            key = yaml.safe_load(line.split(":", 1)[0] + ": null")
            blocks.append((str(next(iter(key))), [*pending, line]))
            pending = []
        elif line.startswith("#"):
            pending.append(line)
        elif not line.strip():
            if pending:
                pending.append(line)
            elif blocks:
                blocks[-1][1].append(line)
        elif blocks:
            blocks[-1][1].append(line)
        else:
            raise ValueError("not a block-style mapping")
    return header, blocks


def save_hyperparams(
    path: str | Path,
    env: str,
    hyperparams: Mapping[str, Any],
    *,
    comment: str = "",
    header: str = "",
) -> Path:
    """Write (or replace) the entry of ``env`` in an rl-zoo3-style file, keeping the others.

    Entries of other environments, and the comments above them, are kept as they are; the
    entry of ``env`` (any version of it, see :func:`load_hyperparams`) is replaced in place, or
    added at the end. The file is written atomically.

    Args:
        path: the YAML file; its directory is created.
        env: environment id; the key written is its
            :func:`~sail_sb3.common.compat.canonical_env_name` (``LunarLander``), so one entry
            serves both stacks.
        hyperparams: the entry: constructor arguments and :data:`RESERVED_KEYS`; plain values
            (numbers, strings, booleans, lists, mappings; numpy scalars are converted).
        comment: lines written as ``# ...`` comments right above the entry (how it was made).
        header: lines written as the file's header comment when the file is new.

    Returns:
        ``path``.

    Raises:
        ValueError: if an existing file is not a plain mapping of environments.
        TypeError: if a value cannot be written as plain YAML.
    """
    path = Path(path)
    key = canonical_env_name(env)
    entry = {key: {str(k): _plain(v) for k, v in hyperparams.items()}}
    body = yaml.safe_dump(entry, sort_keys=False, default_flow_style=False).splitlines()
    new_block = [f"# {line}".rstrip() for line in comment.splitlines()] + body
    head = [f"# {line}".rstrip() for line in header.splitlines()]
    blocks: list[tuple[str, list[str]]] = []
    expected: dict[str, Any] = {}
    if path.exists():
        existing = _read(path)
        if existing is not None and not _is_env_table(existing):
            raise ValueError(f"{path}: unknown format: not a mapping of environment ids")
        expected = dict(existing or {})
        try:
            head, blocks = _blocks(path.read_text(encoding="utf-8"))
        except ValueError:  # flow style or other hand-written layout: rewrite it plainly
            head, blocks = (
                head,
                [
                    (k, yaml.safe_dump({k: v}, sort_keys=False).splitlines())
                    for k, v in expected.items()
                ],
            )
    same = [i for i, (k, _) in enumerate(blocks) if _same_env(k, env)]
    for i in reversed(same[1:]):
        del blocks[i]
    for k in [k for k in expected if _same_env(k, env)]:
        del expected[k]
    if same:
        blocks[same[0]] = (key, [*new_block, ""])
    else:
        if blocks and blocks[-1][1] and blocks[-1][1][-1].strip():
            blocks[-1][1].append("")
        blocks.append((key, [*new_block, ""]))
    expected[key] = entry[key]
    lines = [*head, ""] if head else []
    for _, block in blocks:
        lines.extend(block)
    text = "\n".join(lines).rstrip("\n") + "\n"
    if yaml.safe_load(text) != expected:  # the block split misread the file: rewrite plainly
        plain = [
            (yaml.safe_dump({k: v}, sort_keys=False) if k != key else "\n".join(new_block))
            for k, v in expected.items()
        ]
        text = "\n".join([*head, ""] if head else []) + "\n" + "\n".join(plain) + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
