"""Bad input, for every algorithm of the LfO family: a clear error that names the problem.

One table per kind of input (demonstrations, env, arguments, files); every row runs against
SAIL, BCO and IUPE and asserts the exception type and the words the message must contain
(the argument, the trajectory index, expected vs got).
"""

from __future__ import annotations

import dataclasses
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium import spaces

from sail_sb3 import BCO, IUPE, SAIL
from sail_sb3.demos import (
    DemonstrationError,
    collect_trajectories,
    load_demonstrations,
    observation_only,
    save_demonstrations,
)
from tests.envs import BoxWalkEnv, WalkEnv, box_walk_teacher, walk_teacher

ALGOS = [SAIL, BCO, IUPE]
FAST: dict[type, dict[str, Any]] = {
    SAIL: dict(disc_seq_len=8, disc_gradient_steps=2),
    BCO: dict(alpha=0.5),
    IUPE: dict(goal_fn=lambda t: bool(t.terminated)),  # the walk's goal: reaching x = 10
}
LOOP = dict(n_random_steps=300, n_steps=64, policy_gradient_steps=10, idm_gradient_steps=10)


def make(cls: type, env: Any = None, demos: Any = None, **kwargs: Any) -> Any:
    env = WalkEnv() if env is None else env
    return cls("MlpPolicy", env, demonstrations=demos, seed=0, **{**LOOP, **FAST[cls], **kwargs})


@pytest.fixture(scope="module")
def demos():
    return collect_trajectories(walk_teacher, WalkEnv(), 4, seed=0)


def walk_obs(*lengths: int, dim: int = 1, dtype: Any = np.float32) -> list[np.ndarray]:
    return [np.arange(n * dim, dtype=dtype).reshape(n, dim) for n in lengths]


def with_value(value: float) -> list[np.ndarray]:
    obs = walk_obs(4, 6)
    obs[1][4, 0] = value
    return obs


# --------------------------------------------------------------------- demonstrations
# (id, make the source from tmp_path, exception, words of the message)
DEMO_CASES: list[tuple[str, Callable[[Path], Any], type, list[str]]] = [
    ("empty", lambda tmp: [], DemonstrationError, ["empty"]),
    (
        "single-observation",
        lambda tmp: [*walk_obs(4), np.zeros((1, 1), np.float32)],
        DemonstrationError,
        ["trajectory 1", "1 observation"],
    ),
    (
        "shape-not-the-env's",
        lambda tmp: walk_obs(4, dim=3),
        DemonstrationError,
        ["observation_space.shape", "(3,)", "(1,)"],
    ),
    (
        "dtype-not-the-env's",
        lambda tmp: [np.array([["a"], ["b"]])],
        DemonstrationError,
        ["trajectory 0", "<U1"],
    ),
    ("nan", lambda tmp: with_value(np.nan), DemonstrationError, ["trajectory 1", "step 4", "nan"]),
    ("inf", lambda tmp: with_value(np.inf), DemonstrationError, ["trajectory 1", "step 4", "inf"]),
    (
        "mixed-shapes",
        lambda tmp: [*walk_obs(4, 4), np.zeros((4, 2), np.float32)],
        DemonstrationError,
        ["trajectory 2", "(2,)", "(1,)"],
    ),
    (
        "missing-path",
        lambda tmp: tmp / "nowhere.npz",
        FileNotFoundError,
        ["nowhere.npz"],
    ),
    (
        "not-a-dataset",
        lambda tmp: _text_file(tmp / "notes.npz"),
        DemonstrationError,
        ["notes.npz"],
    ),
    ("unsupported-type", lambda tmp: 42, TypeError, ["int"]),
    (
        "actions-of-the-wrong-length",
        lambda tmp: _npz(
            tmp, obs=np.zeros((5, 1), np.float32), acts=np.zeros(7), lengths=np.array([5])
        ),
        DemonstrationError,
        ["acts", "4", "7"],
    ),
]


def _text_file(path: Path) -> Path:
    path.write_text("not a dataset\n")
    return path


def _npz(tmp: Path, **arrays: np.ndarray) -> Path:
    path = tmp / "demos.npz"
    np.savez(path, **arrays)  # type: ignore[arg-type]
    return path


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    ("make_source", "exc", "words"),
    [c[1:] for c in DEMO_CASES],
    ids=[c[0] for c in DEMO_CASES],
)
def test_bad_demonstrations(cls, make_source, exc, words, tmp_path):
    source = make_source(tmp_path)
    with pytest.raises(exc) as info:
        make(cls, demos=source)
    for word in words:
        assert word in str(info.value), f"{word!r} not in {info.value}"
    # the same error from set_demonstrations on an existing model, which stays usable
    model = make(cls)
    with pytest.raises(exc):
        model.set_demonstrations(source)
    assert model.demonstrations is None


# --------------------------------------------------------------------- env
class DictObsWalk(WalkEnv):
    def __init__(self) -> None:
        super().__init__()
        self.observation_space = spaces.Dict({"x": self.observation_space})


class MultiDiscreteWalk(WalkEnv):
    def __init__(self) -> None:
        super().__init__()
        self.action_space = spaces.MultiDiscrete([3, 3])


class WideWalk(WalkEnv):
    """Same dynamics, a different observation space."""

    def __init__(self) -> None:
        super().__init__()
        self.observation_space = spaces.Box(-50.0, 50.0, shape=(1,), dtype=np.float32)


class BoxActionsWalk(WalkEnv):
    """The walk with a Box action space of the given bounds and dtype."""

    def __init__(self, low: Any, high: Any, dtype: Any = np.float32) -> None:
        super().__init__()
        self.action_space = spaces.Box(low, high, shape=(1,), dtype=dtype)


ENV_CASES: list[tuple[str, Callable[[], Any], type, list[str]]] = [
    ("dict-observations", DictObsWalk, TypeError, ["Dict", "Box observation"]),
    (
        "multidiscrete-actions",
        MultiDiscreteWalk,
        TypeError,
        ["MultiDiscrete", "Discrete or a Box action"],
    ),
    (
        "multibinary-actions",
        lambda: _with_actions(spaces.MultiBinary(2)),
        TypeError,
        ["MultiBinary", "not supported"],
    ),
    (
        "unbounded-box-actions",
        lambda: BoxActionsWalk(-np.inf, np.inf),
        ValueError,
        ["unbounded", "ClipAction"],
    ),
    (
        "half-bounded-box-actions",
        lambda: BoxActionsWalk(-1.0, np.inf),
        ValueError,
        ["unbounded", "finite bounds"],
    ),
    ("nan-box-bounds", lambda: _nan_low(BoxActionsWalk(-1.0, 1.0)), ValueError, ["NaN bounds"]),
    (
        "integer-box-actions",
        lambda: BoxActionsWalk(-1, 1, dtype=np.int64),
        TypeError,
        ["int64", "floating dtype"],
    ),
]


def _nan_low(env: WalkEnv) -> WalkEnv:
    # gymnasium 1.x refuses NaN bounds in Box(); a space can still get them afterwards.
    env.action_space.low[:] = np.nan  # type: ignore[attr-defined]
    return env


def _with_actions(space: spaces.Space) -> WalkEnv:
    env = WalkEnv()
    env.action_space = space
    return env


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    ("make_env", "exc", "words"), [c[1:] for c in ENV_CASES], ids=[c[0] for c in ENV_CASES]
)
def test_unsupported_env(cls, make_env, exc, words):
    with pytest.raises(exc) as info:
        make(cls, env=make_env())
    for word in words:
        assert word in str(info.value), f"{word!r} not in {info.value}"


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_env_with_other_spaces_on_set_env_and_load(cls, demos, tmp_path):
    model = make(cls, demos=demos).learn(400)
    model.save(tmp_path / "m.zip")
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        model.set_env(WideWalk())
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        cls.load(tmp_path / "m.zip", env=WideWalk())
    # the model is untouched: it still trains on its own env
    model.learn(200, reset_num_timesteps=False)


# --------------------------------------------------------------------- arguments
ARGUMENT_CASES: list[tuple[dict[str, Any], str]] = [
    ({"n_steps": 0}, "n_steps must be a positive integer, got 0"),
    ({"n_steps": 2.5}, "n_steps must be a positive integer, got 2.5"),
    ({"batch_size": -1}, "batch_size must be a positive integer, got -1"),
    ({"idm_batch_size": True}, "idm_batch_size must be a positive integer, got True"),
    ({"policy_gradient_steps": 0}, "policy_gradient_steps must be a positive integer"),
    ({"idm_gradient_steps": "10"}, "idm_gradient_steps must be a positive integer, got '10'"),
    ({"n_random_steps": -300}, "n_random_steps must be a positive integer, got -300"),
    ({"idm_buffer_size": 0}, "idm_buffer_size must be a positive integer"),
    ({"replay_buffer_size": 1.5}, "replay_buffer_size must be a positive integer"),
    ({"idm_net_arch": (32, 0)}, "idm_net_arch width must be a positive integer, got 0"),
    ({"idm_learning_rate": 0.0}, "idm_learning_rate must be a finite number > 0, got 0.0"),
    ({"learning_rate": float("nan")}, "learning_rate must be a finite number > 0, got nan"),
    ({"idm_holdout": -1}, "idm_holdout must be a non-negative integer, got -1"),
    ({"idm_input": "sum"}, "idm_input must be 'delta' or 'concat', got 'sum'"),
    ({"bc_loss": "l1"}, "bc_loss must be 'nll', 'mse' or None, got 'l1'"),
    ({"bc_loss": "mse"}, "bc_loss='mse' needs a Box action space"),  # the walk is Discrete
    ({"policy_kwargs": {"squash_output": True}}, "squash_output=True needs a Box action space"),
    ({"policy_obs_norm": "all"}, "policy_obs_norm must be 'teacher', 'teacher+random' or 'none'"),
]
SAIL_ARGUMENT_CASES: list[tuple[dict[str, Any], str]] = [
    ({"filter_threshold": 1.5}, "filter_threshold must be a number in [0, 1], got 1.5"),
    ({"filter_threshold": -0.1}, "filter_threshold must be a number in [0, 1], got -0.1"),
    ({"disc_dropout": 2}, "disc_dropout must be a number in [0, 1], got 2"),
    ({"adversarial_coef": -1.0}, "adversarial_coef must be a finite number >= 0, got -1.0"),
    ({"generator_coef": float("inf")}, "generator_coef must be a finite number >= 0, got inf"),
    ({"disc_seq_len": 0}, "disc_seq_len must be a positive integer, got 0"),
    ({"disc_batch_size": 1.0}, "disc_batch_size must be a positive integer, got 1.0"),
    ({"generator_action": "gumbel"}, "generator_action must be 'straight_through' or 'soft'"),
    ({"generator_action": "mean"}, "generator_action must be 'straight_through' or 'soft' for a"),
]
CASES = [(cls, kw, msg) for cls in ALGOS for kw, msg in ARGUMENT_CASES] + [
    (SAIL, kw, msg) for kw, msg in SAIL_ARGUMENT_CASES
]


@pytest.mark.parametrize(
    ("cls", "kwargs", "message"),
    CASES,
    ids=[f"{c.__name__}-{next(iter(kw))}={next(iter(kw.values()))!r}" for c, kw, _ in CASES],
)
def test_bad_arguments(cls, kwargs, message):
    with pytest.raises(ValueError) as info:
        make(cls, **kwargs)
    assert message in str(info.value)


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("budget", [0, -5, 2.5, "100"])
def test_bad_budget(cls, budget, demos):
    model = make(cls, demos=demos)
    with pytest.raises(
        ValueError, match=f"total_timesteps must be a positive integer, got {budget!r}"
    ):
        model.learn(budget)
    assert model.num_timesteps == 0


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_unknown_policy_name(cls):
    with pytest.raises(
        ValueError, match=r"unknown policy 'CnnLstmPolicy'; known: \['CnnPolicy', 'MlpPolicy'\]"
    ):
        cls("CnnLstmPolicy", WalkEnv())


# --------------------------------------------------------------------- files
def _truncated(tmp: Path, saved: Path) -> Path:
    out = tmp / "truncated.zip"
    out.write_bytes(saved.read_bytes()[: saved.stat().st_size // 2])
    return out


def _zip_without_model(tmp: Path, saved: Path) -> Path:
    out = tmp / "other.zip"
    with zipfile.ZipFile(out, "w") as archive:
        archive.writestr("readme.txt", "hello")
    return out


def _text(tmp: Path, saved: Path) -> Path:
    out = tmp / "model.zip"
    out.write_text("not a zip")
    return out


FILE_CASES: list[tuple[str, Callable[[Path, Path], Path], type, list[str]]] = [
    ("missing", lambda tmp, saved: tmp / "absent.zip", FileNotFoundError, ["absent.zip"]),
    ("truncated", _truncated, ValueError, ["truncated.zip", "truncated"]),
    ("not-a-zip", _text, ValueError, ["model.zip", "not a model zip"]),
    ("zip-but-no-model", _zip_without_model, ValueError, ["other.zip", "not a saved model"]),
]


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    ("make_file", "exc", "words"), [c[1:] for c in FILE_CASES], ids=[c[0] for c in FILE_CASES]
)
def test_bad_model_files(cls, make_file, exc, words, demos, tmp_path):
    saved = tmp_path / "good.zip"
    make(cls, demos=demos).save(saved)
    with pytest.raises(exc) as info:
        cls.load(make_file(tmp_path, saved))
    for word in words:
        assert word in str(info.value), f"{word!r} not in {info.value}"


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_model_of_another_algorithm(cls, demos, tmp_path):
    other = next(c for c in ALGOS if c is not cls)
    make(other, demos=demos).save(tmp_path / "other.zip")
    with pytest.raises(ValueError) as info:
        cls.load(tmp_path / "other.zip")
    assert f"holds a {other.__name__} model, not {cls.__name__}" in str(info.value)
    assert f"sail_sb3.{other.__name__}.load" in str(info.value)


# --------------------------------------------------------------------- actions, when asked for
def _walk_trajectories(tmp: Path, change: Callable[[list[Any]], None] | None = None) -> list[Any]:
    trajs = collect_trajectories(walk_teacher, WalkEnv(), 3, seed=0)
    trajs = [dataclasses.replace(t) for t in trajs]
    if change is not None:
        change(trajs)
    return trajs


def _set_acts(index: int, make_acts: Callable[[int], np.ndarray]) -> Callable[[list[Any]], None]:
    def change(trajs: list[Any]) -> None:
        t = trajs[index]
        trajs[index] = dataclasses.replace(t, acts=make_acts(len(t.obs) - 1))

    return change


def _with_action(value: float) -> Callable[[int], np.ndarray]:
    def make_acts(n: int) -> np.ndarray:
        acts = np.full(n, 2.0)
        acts[2] = value
        return acts

    return make_acts


ACTION_CASES: list[tuple[str, Callable[[Path], Any], list[str]]] = [
    (
        "wrong-shape",
        lambda tmp: _walk_trajectories(tmp, _set_acts(1, lambda n: np.zeros((n, 2), np.int64))),
        ["trajectory 1", "actions of shape", ", 2)", "expected"],
    ),
    (
        "out-of-range",
        lambda tmp: _walk_trajectories(tmp, _set_acts(2, _with_action(5))),
        ["trajectory 2, step 2", "5", "Discrete(3)"],
    ),
    (
        "fractional",
        lambda tmp: _walk_trajectories(tmp, _set_acts(0, _with_action(1.5))),
        ["trajectory 0, step 2", "1.5"],
    ),
    (
        "nan-placeholders",
        lambda tmp: observation_only([t.obs for t in _walk_trajectories(tmp)]),
        ["trajectory 0", "NaN placeholder"],
    ),
    ("no-actions", lambda tmp: walk_obs(4, 5), ["trajectory 0 has no actions"]),
    (
        "npz-out-of-range",
        lambda tmp: _npz(
            tmp,
            obs=np.zeros((7, 1), np.float32),
            acts=np.array([0, 1, 2, 0, 3]),
            lengths=np.array([3, 4]),
        ),
        ["trajectory 1, step 2", "3"],
    ),
    (
        "state-demonstrations",
        lambda tmp: load_demonstrations(walk_obs(4)),
        ["StateDemonstrations", "carries no actions"],
    ),
]


@pytest.mark.parametrize(
    ("make_source", "words"), [c[1:] for c in ACTION_CASES], ids=[c[0] for c in ACTION_CASES]
)
def test_actions_are_checked_when_asked_for(make_source, words, tmp_path):
    source = make_source(tmp_path)
    load_demonstrations(source)  # observation-only use ignores the actions
    with pytest.raises(DemonstrationError) as info:
        load_demonstrations(source, action_space=spaces.Discrete(3))
    for word in words:
        assert word in str(info.value), f"{word!r} not in {info.value}"


def test_good_actions_pass_the_check(tmp_path):
    trajs = _walk_trajectories(tmp_path)
    demos = load_demonstrations(trajs, action_space=spaces.Discrete(3))
    assert demos.n_trajectories == 3
    save_demonstrations(trajs, tmp_path / "walk.npz")
    assert (
        load_demonstrations(tmp_path / "walk.npz", action_space=spaces.Discrete(3)).n_trajectories
        == 3
    )


# --------------------------------------------------------------------- Box actions
def _box_trajectories(change: Callable[[np.ndarray], np.ndarray] | None = None) -> list[Any]:
    trajs = collect_trajectories(box_walk_teacher, BoxWalkEnv(), 3, seed=0)
    if change is not None:
        trajs[1] = dataclasses.replace(trajs[1], acts=change(np.array(trajs[1].acts)))
    return trajs


def _set_box(step: int, value: Any) -> Callable[[np.ndarray], np.ndarray]:
    def change(acts: np.ndarray) -> np.ndarray:
        acts[step] = value
        return acts

    return change


BOX_SPACE = spaces.Box(np.array([-1.0, -3.0]), np.array([1.0, 1.0]), dtype=np.float32)
BOX_ACTION_CASES: list[tuple[str, Callable[[], Any], list[str]]] = [
    (
        "flat-actions",
        lambda: _box_trajectories(lambda a: a[:, 0]),
        ["trajectory 1", "actions of shape", "expected", "(2,)"],
    ),
    (
        "outside-the-bounds",
        lambda: _box_trajectories(_set_box(3, [0.0, 2.0])),
        ["trajectory 1, step 3", "not in action_space"],
    ),
    (
        "nan-action",
        lambda: _box_trajectories(_set_box(0, [np.nan, 0.0])),
        ["trajectory 1, step 0", "nan"],
    ),
]


@pytest.mark.parametrize(
    ("make_source", "words"),
    [c[1:] for c in BOX_ACTION_CASES],
    ids=[c[0] for c in BOX_ACTION_CASES],
)
def test_box_actions_are_checked_when_asked_for(make_source, words):
    source = make_source()
    with pytest.raises(DemonstrationError) as info:
        load_demonstrations(source, action_space=BOX_SPACE)
    for word in words:
        assert word in str(info.value), f"{word!r} not in {info.value}"


def test_good_box_actions_pass_the_check():
    assert load_demonstrations(_box_trajectories(), action_space=BOX_SPACE).n_trajectories == 3


# --------------------------------------------------------------------- imitation habits
HABIT_CASES: list[tuple[dict[str, Any], list[str]]] = [
    ({"rng": np.random.default_rng(0)}, ["['rng']", "seed=<int>"]),
    ({"venv": None}, ["['venv']", "as env=", '("MlpPolicy", venv, ...)']),
    (
        {"observation_space": spaces.Box(-1, 1), "action_space": spaces.Discrete(3)},
        ["['action_space', 'observation_space']", "read from the environment"],
    ),
    ({"demo_batch_size": 64}, ["['demo_batch_size']", "GAIL argument"]),
    ({"nsteps": 3}, ["['nsteps']", "help(sail_sb3."]),
]


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    ("kwargs", "words"), HABIT_CASES, ids=[next(iter(kw)) for kw, _ in HABIT_CASES]
)
def test_unknown_arguments_name_the_class_and_the_fix(cls, kwargs, words):
    with pytest.raises(TypeError) as info:
        make(cls, **kwargs)
    message = str(info.value)
    assert message.startswith(f"{cls.__name__}() got unexpected keyword argument(s)"), message
    assert "LfOAlgorithm" not in message
    for word in words:
        assert word in message, f"{word!r} not in {message}"


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_train_says_learn(cls):
    with pytest.raises(TypeError, match=r"learn\(total_timesteps\)"):
        make(cls).train(n_epochs=1)
