"""Tests of :mod:`sail_sb3.demos`: containers, loading, saving, collection, bad inputs."""

from __future__ import annotations

import os

# Nothing here may reach the HuggingFace hub: datasets only reads and writes local folders.
os.environ.setdefault("HF_DATASETS_OFFLINE", "1")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

from pathlib import Path  # noqa: E402
from types import SimpleNamespace  # noqa: E402
from typing import Any  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

from sail_sb3.common.compat import imitation_available  # noqa: E402
from sail_sb3.demos import (  # noqa: E402
    DemonstrationError,
    StateDemonstrations,
    Trajectory,
    collect_trajectories,
    imitation_io,
    load_demonstrations,
    observation_only,
    save_demonstrations,
    writers,
)
from sail_sb3.evaluation import EVAL_SEED  # noqa: E402
from tests.conftest import requires_imitation  # noqa: E402

CARTPOLE_BOX = gym.spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float32)


def angular_velocity_teacher(obs: np.ndarray) -> np.ndarray:
    """Push the cart in the direction the pole is falling (sign of its angular velocity)."""
    return (obs[:, 3] > 0).astype(np.int64)


def episodes(lengths: list[int], dim: int = 3, dtype: Any = np.float32) -> list[np.ndarray]:
    """Distinct per-episode observation arrays: episode i holds values i*1000 + t."""
    return [
        (1000.0 * i + np.arange(n, dtype=np.float64)[:, None] + np.zeros(dim)).astype(dtype)
        for i, n in enumerate(lengths)
    ]


@pytest.fixture(scope="module")
def cartpole_trajectories() -> list[Any]:
    return collect_trajectories(angular_velocity_teacher, "CartPole-v1", 3, seed=7)


def assert_same_observations(a: StateDemonstrations, b: StateDemonstrations) -> None:
    assert a.n_trajectories == b.n_trajectories
    assert a.terminal == b.terminal
    for x, y in zip(a.observations, b.observations, strict=True):
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)


# --------------------------------------------------------------------------------------------
# Containers
# --------------------------------------------------------------------------------------------


def test_state_demonstrations_views() -> None:
    demos = load_demonstrations(episodes([3, 5]))
    assert demos.n_trajectories == 2
    assert demos.n_transitions == 2 + 4
    assert demos.obs_shape == (3,)
    assert demos.terminal == (True, True)
    obs, next_obs = demos.transitions()
    assert obs.shape == next_obs.shape == (6, 3)
    # Every pair is one step inside one episode: never across the border of episodes 0 and 1.
    np.testing.assert_array_equal(next_obs - obs, np.ones((6, 3)))


def test_state_demonstrations_validates_on_construction() -> None:
    with pytest.raises(DemonstrationError, match="trajectory 1 has 1 observation"):
        StateDemonstrations(
            observations=(np.zeros((3, 2)), np.zeros((1, 2))), terminal=(True, True)
        )
    demos = StateDemonstrations(observations=[np.zeros((3, 2))], terminal=[True])  # type: ignore[arg-type]
    assert isinstance(demos.observations, tuple) and demos.terminal == (True,)


def test_own_trajectory_validates_lengths() -> None:
    Trajectory(obs=np.zeros((3, 2)), acts=np.zeros(2), infos=None, terminal=True, rews=np.ones(2))
    with pytest.raises(DemonstrationError, match=r"acts .*expected length 2.*got 3"):
        Trajectory(obs=np.zeros((3, 2)), acts=np.zeros(3))
    with pytest.raises(DemonstrationError, match=r"infos .*got 1"):
        Trajectory(obs=np.zeros((3, 2)), infos=np.array([{}]))
    with pytest.raises(DemonstrationError, match="rews"):
        Trajectory(obs=np.zeros((3, 2)), rews=np.ones(2, dtype=np.int64))
    with pytest.raises(DemonstrationError, match="at least 2 observations"):
        Trajectory(obs=np.zeros((1, 2)))
    assert len(Trajectory(obs=np.zeros((4, 2)))) == 3


# --------------------------------------------------------------------------------------------
# Collection
# --------------------------------------------------------------------------------------------


def test_collect_cartpole_shapes_and_seeding(cartpole_trajectories: list[Any]) -> None:
    trajs = cartpole_trajectories
    assert len(trajs) == 3
    if imitation_available():
        from imitation.data.types import TrajectoryWithRew

        assert all(isinstance(t, TrajectoryWithRew) for t in trajs)
    else:
        assert all(isinstance(t, Trajectory) for t in trajs)
    env = gym.make("CartPole-v1")
    for i, t in enumerate(trajs):
        n = len(t.acts)
        assert t.obs.shape == (n + 1, 4) and t.obs.dtype == np.float32
        assert t.acts.shape == (n,) and t.rews.shape == (n,) and len(t.infos) == n
        assert t.terminal == (n < 500)  # CartPole truncates at 500 steps
        first, _ = env.reset(seed=7 + i)  # episode i starts from seed + i
        np.testing.assert_array_equal(t.obs[0], first)
    env.close()
    again = collect_trajectories(angular_velocity_teacher, "CartPole-v1", 3, seed=7)
    for a, b in zip(trajs, again, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
        np.testing.assert_array_equal(a.acts, b.acts)
    other = collect_trajectories(angular_velocity_teacher, "CartPole-v1", 1, seed=8)
    np.testing.assert_array_equal(other[0].obs, trajs[1].obs)
    demos = load_demonstrations(trajs, observation_space=CARTPOLE_BOX)
    assert demos.n_transitions == sum(len(t.acts) for t in trajs)


def test_collect_with_sb3_model_policy_and_env_instance(capsys: pytest.CaptureFixture) -> None:
    from stable_baselines3 import PPO

    env = gym.make("CartPole-v1")
    model = PPO("MlpPolicy", env, seed=0, device="cpu")
    by_model = collect_trajectories(model, env, 2, seed=3, progress_bar=True)
    by_policy = collect_trajectories(model.policy, env, 2, seed=3)
    for a, b in zip(by_model, by_policy, strict=True):
        np.testing.assert_array_equal(a.obs, b.obs)
    env.reset(seed=0)  # the env passed in is left open
    env.close()
    assert "collecting CartPole-v1" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("kwargs", "exc", "needle"),
    [
        (dict(n_trajectories=0), ValueError, "n_trajectories"),
        (dict(n_trajectories=3, seed=EVAL_SEED - 2), ValueError, "EVAL_SEED"),
        (dict(n_trajectories=1, seed=-1), ValueError, "seed"),
        (dict(n_trajectories=1, teacher=object()), TypeError, "object"),
        (dict(n_trajectories=1, env=42), TypeError, "int"),
        (dict(n_trajectories=1, env="FrozenLake-v1"), DemonstrationError, "only Box"),
        (
            dict(n_trajectories=1, teacher=lambda obs: np.zeros((2, 2), dtype=np.int64)),
            ValueError,
            "(2, 2)",
        ),
    ],
    ids=["n0", "eval-seed", "negative-seed", "teacher", "env", "discrete-obs", "action-shape"],
)
def test_collect_rejects_bad_arguments(kwargs: dict[str, Any], exc: type, needle: str) -> None:
    args: dict[str, Any] = dict(teacher=angular_velocity_teacher, env="CartPole-v1")
    args.update(kwargs)
    with pytest.raises(exc) as info:
        collect_trajectories(args.pop("teacher"), args.pop("env"), **args)
    assert needle in str(info.value)


def test_collect_accepts_last_seed_below_eval_seed() -> None:
    (traj,) = collect_trajectories(angular_velocity_teacher, "CartPole-v1", 1, seed=EVAL_SEED - 1)
    assert len(traj.obs) >= 2


# --------------------------------------------------------------------------------------------
# Round trips
# --------------------------------------------------------------------------------------------


def test_npz_round_trip(tmp_path: Path, cartpole_trajectories: list[Any]) -> None:
    path = save_demonstrations(cartpole_trajectories, tmp_path / "sub" / "demos.npz")
    assert path == tmp_path / "sub" / "demos.npz" and path.is_file()
    loaded = load_demonstrations(path)
    assert_same_observations(loaded, load_demonstrations(cartpole_trajectories))
    with np.load(path) as data:
        lengths = [len(t.obs) for t in cartpole_trajectories]
        np.testing.assert_array_equal(data["lengths"], lengths)
        np.testing.assert_array_equal(
            data["acts"], np.concatenate([t.acts for t in cartpole_trajectories])
        )
        np.testing.assert_array_equal(
            data["rews"], np.concatenate([t.rews for t in cartpole_trajectories])
        )
        assert data["terminal"].dtype == np.bool_
    # str paths and StateDemonstrations.save_npz (no acts / rews) work too.
    again = tmp_path / "again.npz"
    loaded.save_npz(str(again))
    assert_same_observations(load_demonstrations(str(again)), loaded)
    with np.load(again) as data:
        assert set(data.files) == {"obs", "lengths", "terminal"}


def test_npz_keeps_truncation_flags(tmp_path: Path) -> None:
    trajs = observation_only(episodes([3, 4, 2]), terminal=[True, False, True])
    loaded = load_demonstrations(save_demonstrations(trajs, tmp_path / "d.npz"))
    assert loaded.terminal == (True, False, True)


def test_npz_of_plain_observation_arrays(tmp_path: Path) -> None:
    eps = episodes([3, 4, 2, 5, 2, 2, 2, 2, 2, 2, 3])  # 11 episodes: arr_10 sorts after arr_9
    np.savez(tmp_path / "arr.npz", *eps)
    np.savez(tmp_path / "obs.npz", **{f"obs_{i}": e for i, e in enumerate(eps)})
    np.savez(tmp_path / "single.npz", obs=eps[1])
    for name in ("arr.npz", "obs.npz"):
        loaded = load_demonstrations(tmp_path / name)
        assert loaded.n_trajectories == 11
        for got, want in zip(loaded.observations, eps, strict=True):
            np.testing.assert_array_equal(got, want)
    single = load_demonstrations(tmp_path / "single.npz")
    assert single.n_trajectories == 1
    np.testing.assert_array_equal(single.observations[0], eps[1])


def test_space_casts_same_kind_only() -> None:
    loaded = load_demonstrations(episodes([3], 4, np.float64), observation_space=CARTPOLE_BOX)
    assert loaded.observations[0].dtype == np.float32
    ints = load_demonstrations(episodes([3], 4, np.int64), observation_space=CARTPOLE_BOX)
    assert ints.observations[0].dtype == np.float32
    # Without a space nothing is cast.
    assert load_demonstrations(episodes([3], 4, np.float64)).observations[0].dtype == np.float64


def test_save_imitation_format_needs_imitation(tmp_path: Path, monkeypatch: Any) -> None:
    for module in (imitation_io, writers):  # the modules that ask whether imitation is there
        monkeypatch.setattr(module, "imitation_available", lambda: False)
    with pytest.raises(ImportError, match=r"pip install sail-sb3\[imitation\]"):
        save_demonstrations(episodes([3]), tmp_path / "dir", format="auto")
    with pytest.raises(ImportError, match=r"pip install sail-sb3\[imitation\]"):
        save_demonstrations(episodes([3]), tmp_path / "x.npz", format="imitation")
    tmp_path.joinpath("dir").mkdir()
    with pytest.raises(ImportError, match=r"pip install sail-sb3\[imitation\]"):
        load_demonstrations(tmp_path / "dir")
    with pytest.raises(ValueError, match="format"):
        save_demonstrations(episodes([3]), tmp_path / "x.npz", format="pickle")  # type: ignore[arg-type]


@requires_imitation
def test_imitation_format_round_trip(tmp_path: Path, cartpole_trajectories: list[Any]) -> None:
    from imitation.data import serialize

    path = save_demonstrations(cartpole_trajectories, tmp_path / "demos")  # auto: a directory
    assert path.is_dir()
    loaded = load_demonstrations(path)
    assert_same_observations(loaded, load_demonstrations(cartpole_trajectories))
    assert loaded.observations[0].dtype == np.float32  # restored from the dataset's features
    back = serialize.load(path)
    np.testing.assert_array_equal(back[1].acts, cartpole_trajectories[1].acts)
    np.testing.assert_allclose(back[1].rews, cartpole_trajectories[1].rews)
    # Saved directly with imitation, read by path and as the loaded sequence.
    serialize.save(tmp_path / "direct", cartpole_trajectories)
    assert_same_observations(load_demonstrations(str(tmp_path / "direct")), loaded)
    assert_same_observations(load_demonstrations(back), load_demonstrations(back))


@requires_imitation
def test_imitation_format_observation_only(tmp_path: Path) -> None:
    trajs = observation_only(episodes([3, 4]), terminal=[False, True])
    path = save_demonstrations(trajs, tmp_path / "obs_only", format="imitation")
    loaded = load_demonstrations(path)
    assert loaded.terminal == (False, True)
    np.testing.assert_array_equal(loaded.observations[1], episodes([3, 4])[1])
    # Plain arrays (no trajectory objects) are saved with NaN actions as well.
    arrays_path = save_demonstrations(episodes([3]), tmp_path / "arrays", format="imitation")
    assert load_demonstrations(arrays_path).n_transitions == 2


@requires_imitation
def test_not_an_imitation_directory(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(DemonstrationError) as info:
        load_demonstrations(tmp_path / "empty")
    assert str(tmp_path / "empty") in str(info.value) and ".npz" in str(info.value)


# --------------------------------------------------------------------------------------------
# observation_only
# --------------------------------------------------------------------------------------------


def test_observation_only_has_nan_actions() -> None:
    trajs = observation_only(episodes([3, 5]))
    if imitation_available():
        from imitation.data.types import Trajectory as ImitationTrajectory

        assert all(type(t) is ImitationTrajectory for t in trajs)
    else:
        assert all(type(t) is Trajectory for t in trajs)
    for t, n in zip(trajs, (2, 4), strict=True):
        assert t.acts.shape == (n,) and np.isnan(t.acts).all()
        assert t.terminal is True and t.infos is None
    demos = load_demonstrations(trajs)
    assert demos.n_transitions == 6
    with pytest.raises(DemonstrationError, match="expected 2, got 3"):
        observation_only(episodes([3, 5]), terminal=[True, True, False])
    with pytest.raises(TypeError, match="ndarray"):
        observation_only(np.zeros((3, 2)))


# --------------------------------------------------------------------------------------------
# Transitions (imitation)
# --------------------------------------------------------------------------------------------


@requires_imitation
def test_transitions_are_split_at_dones() -> None:
    from imitation.data.rollout import flatten_trajectories

    trajs = observation_only(episodes([3, 4, 2]), terminal=[True, True, False])
    loaded = load_demonstrations(flatten_trajectories(trajs))
    assert_same_observations(loaded, load_demonstrations(trajs))
    assert loaded.terminal == (True, True, False)


@requires_imitation
def test_transitions_out_of_order() -> None:
    from imitation.data.rollout import flatten_trajectories
    from imitation.data.types import Transitions

    flat = flatten_trajectories(observation_only(episodes([4, 3])))
    order = np.array([0, 2, 1, 3, 4])  # swap transitions 1 and 2 of the first episode
    shuffled = Transitions(
        obs=flat.obs[order],
        acts=flat.acts[order],
        infos=flat.infos[order],
        next_obs=flat.next_obs[order],
        dones=flat.dones[order],
    )
    with pytest.raises(DemonstrationError) as info:
        load_demonstrations(shuffled)
    message = str(info.value)
    assert "not in trajectory order" in message and "next_obs[0] != obs[1]" in message
    # A truncated episode followed by another cannot be told from disorder: same error.
    truncated = flatten_trajectories(observation_only(episodes([4, 3]), terminal=False))
    with pytest.raises(DemonstrationError, match=r"next_obs\[2\] != obs\[3\]"):
        load_demonstrations(truncated)


@requires_imitation
def test_transitions_minimal_is_refused() -> None:
    from imitation.data.types import TransitionsMinimal

    minimal = TransitionsMinimal(obs=np.zeros((3, 2)), acts=np.zeros(3), infos=np.array([{}] * 3))
    with pytest.raises(TypeError, match="TransitionsMinimal has no next_obs"):
        load_demonstrations(minimal)


# --------------------------------------------------------------------------------------------
# Bad inputs
# --------------------------------------------------------------------------------------------


def _write_text(tmp: Path) -> Path:
    path = tmp / "notes.txt"
    path.write_text("not demonstrations")
    return path


def _write_npz(tmp: Path, **arrays: np.ndarray) -> Path:
    path = tmp / "bad.npz"
    np.savez(path, **arrays)  # type: ignore[arg-type]
    return path


def _with(values: list[np.ndarray], index: int, value: np.ndarray) -> list[np.ndarray]:
    values[index] = value
    return values


def _nan_at(value: float) -> list[np.ndarray]:
    eps = episodes([4, 5])
    eps[1][3, 1] = value
    return eps


BAD_INPUTS: list[tuple[str, Any, dict[str, Any], type, list[str]]] = [
    ("empty-list", lambda tmp: [], {}, DemonstrationError, ["empty"]),
    ("empty-tuple", lambda tmp: (), {}, DemonstrationError, ["empty"]),
    (
        "one-observation",
        lambda tmp: _with(episodes([3, 3]), 1, np.zeros((1, 3))),
        {},
        DemonstrationError,
        ["trajectory 1", "1 observation"],
    ),
    (
        "zero-length",
        lambda tmp: _with(episodes([3, 3, 3]), 2, np.zeros((0, 3))),
        {},
        DemonstrationError,
        ["trajectory 2", "0 observation"],
    ),
    (
        "zero-d",
        lambda tmp: [np.float32(1.0)],
        {},
        DemonstrationError,
        ["trajectory 0", "0-d"],
    ),
    (
        "empty-observation",
        lambda tmp: [np.zeros((3, 0))],
        {},
        DemonstrationError,
        ["trajectory 0", "(0,)"],
    ),
    ("nan", lambda tmp: _nan_at(np.nan), {}, DemonstrationError, ["trajectory 1", "step 3", "nan"]),
    ("inf", lambda tmp: _nan_at(np.inf), {}, DemonstrationError, ["trajectory 1", "step 3", "inf"]),
    (
        "overflow-on-cast",
        lambda tmp: [np.array([[0.0] * 4, [1e300] * 4])],
        {"observation_space": CARTPOLE_BOX},
        DemonstrationError,
        ["trajectory 0", "step 1", "float32"],
    ),
    (
        "mixed-shapes",
        lambda tmp: _with(episodes([3, 3, 3]), 2, np.zeros((3, 5), np.float32)),
        {},
        DemonstrationError,
        ["trajectory 2", "(5,)", "(3,)"],
    ),
    (
        "mixed-dtypes",
        lambda tmp: _with(episodes([3, 3]), 1, np.zeros((3, 3), np.float64)),
        {},
        DemonstrationError,
        ["trajectory 1", "float64", "float32"],
    ),
    (
        "ragged",
        lambda tmp: [[[0.0, 1.0], [2.0]]],
        {},
        DemonstrationError,
        ["trajectory 0"],
    ),
    (
        "space-shape",
        lambda tmp: episodes([3], dim=5),
        {"observation_space": CARTPOLE_BOX},
        DemonstrationError,
        ["observation_space.shape", "(5,)", "(4,)"],
    ),
    (
        "space-dtype",
        lambda tmp: episodes([3], dim=2, dtype=np.float64),
        {"observation_space": gym.spaces.Box(0, 255, shape=(2,), dtype=np.uint8)},
        DemonstrationError,
        ["trajectory 0", "float64", "uint8"],
    ),
    ("bool", lambda tmp: [np.zeros((3, 2), bool)], {}, DemonstrationError, ["bool"]),
    (
        "object",
        lambda tmp: [np.array([[{}], [{}]], dtype=object)],
        {},
        DemonstrationError,
        ["trajectory 0", "object"],
    ),
    ("str", lambda tmp: [np.array([["a"], ["b"]])], {}, DemonstrationError, ["<U1"]),
    ("complex", lambda tmp: [np.zeros((3, 2), complex)], {}, DemonstrationError, ["complex"]),
    (
        "dict-observations",
        lambda tmp: [SimpleNamespace(obs={"a": np.zeros((3, 2))}, terminal=True)],
        {},
        DemonstrationError,
        ["trajectory 0", "only Box"],
    ),
    (
        "non-box-space",
        lambda tmp: episodes([3]),
        {"observation_space": gym.spaces.Discrete(3)},
        DemonstrationError,
        ["Discrete", "only Box"],
    ),
    (
        "space-not-a-space",
        lambda tmp: episodes([3]),
        {"observation_space": (3,)},
        TypeError,
        ["observation_space", "tuple"],
    ),
    (
        "missing-path",
        lambda tmp: tmp / "nowhere.npz",
        {},
        FileNotFoundError,
        ["nowhere.npz"],
    ),
    (
        "text-file",
        _write_text,
        {},
        DemonstrationError,
        ["notes.txt", ".npz", "imitation.data.serialize.save"],
    ),
    (
        "npy-file",
        lambda tmp: (np.save(tmp / "one.npy", np.zeros((3, 2))), tmp / "one.npy")[1],
        {},
        DemonstrationError,
        ["one.npy", ".npz"],
    ),
    (
        "npz-without-obs",
        lambda tmp: _write_npz(tmp, observations=np.zeros((3, 2))),
        {},
        DemonstrationError,
        ["bad.npz", "no 'obs'", "'observations'"],
    ),
    (
        "npz-bad-lengths",
        lambda tmp: _write_npz(tmp, obs=np.zeros((5, 2)), lengths=np.array([2, 2])),
        {},
        DemonstrationError,
        ["bad.npz", "'lengths' sums to 4", "5 rows"],
    ),
    (
        "npz-bad-terminal",
        lambda tmp: _write_npz(
            tmp, obs=np.zeros((4, 2)), lengths=np.array([2, 2]), terminal=np.array([1, 0])
        ),
        {},
        DemonstrationError,
        ["bad.npz", "terminal", "int64"],
    ),
    (
        "npz-bad-acts",
        lambda tmp: _write_npz(
            tmp, obs=np.zeros((4, 2)), lengths=np.array([2, 2]), acts=np.zeros(3)
        ),
        {},
        DemonstrationError,
        ["bad.npz", "'acts' has 3 rows", "expected 2"],
    ),
    (
        "npz-one-observation",
        lambda tmp: _write_npz(tmp, obs=np.zeros((4, 2)), lengths=np.array([3, 1])),
        {},
        DemonstrationError,
        ["trajectory 1", "1 observation"],
    ),
    ("int", lambda tmp: 3, {}, TypeError, ["int", "StateDemonstrations", "Transitions"]),
    ("dict", lambda tmp: {"obs": np.zeros((3, 2))}, {}, TypeError, ["dict"]),
    ("none", lambda tmp: None, {}, TypeError, ["NoneType"]),
    ("bare-array", lambda tmp: np.zeros((3, 2)), {}, TypeError, ["np.ndarray", "[obs]"]),
    ("generator", lambda tmp: (e for e in episodes([3])), {}, TypeError, ["generator"]),
]


@pytest.mark.parametrize(
    ("make_source", "kwargs", "exc", "needles"),
    [case[1:] for case in BAD_INPUTS],
    ids=[case[0] for case in BAD_INPUTS],
)
def test_bad_inputs_are_named(
    tmp_path: Path, make_source: Any, kwargs: dict[str, Any], exc: type, needles: list[str]
) -> None:
    source = make_source(tmp_path)
    with pytest.raises(exc) as info:
        load_demonstrations(source, **kwargs)
    assert type(info.value) is exc
    for needle in needles:
        assert needle in str(info.value), f"{needle!r} not in {str(info.value)!r}"


def test_saving_checks_trajectories(tmp_path: Path) -> None:
    with_acts = Trajectory(obs=np.zeros((3, 2), np.float32), acts=np.zeros(2))
    without = Trajectory(obs=np.zeros((3, 2), np.float32))
    with pytest.raises(DemonstrationError, match="trajectory 1 lacks acts"):
        save_demonstrations([with_acts, without], tmp_path / "d.npz")
    nan_traj = Trajectory(obs=np.full((3, 2), np.nan))
    with pytest.raises(DemonstrationError, match="trajectory 0 contains a non-finite"):
        save_demonstrations([nan_traj], tmp_path / "d.npz")
    assert not (tmp_path / "d.npz").exists()


# --------------------------------------------------------------------------------------------
# Property test
# --------------------------------------------------------------------------------------------

_array = hnp.arrays(
    dtype=st.one_of(
        hnp.floating_dtypes(sizes=(32, 64)),
        hnp.integer_dtypes(),
        hnp.unsigned_integer_dtypes(),
        hnp.boolean_dtypes(),
        hnp.complex_number_dtypes(sizes=64),
        hnp.unicode_string_dtypes(max_len=2),
        hnp.datetime64_dtypes(),
    ),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
)
_element = st.one_of(
    _array,
    _array,
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
    st.lists(st.lists(st.integers(-5, 5), max_size=3), max_size=4),
    st.none(),
    st.integers(),
    st.text(max_size=3),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
)
# Same shape and dtype in every episode, so that valid demonstrations come up often too.
_consistent = st.tuples(
    hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=3),
    st.sampled_from([np.float32, np.float64, np.int64, np.uint8]),
    st.lists(st.integers(0, 4), max_size=3),
).flatmap(lambda a: st.tuples(*[hnp.arrays(a[1], (n, *a[0])) for n in a[2]]).map(list))
_source = st.one_of(
    _consistent,
    _consistent,
    st.lists(_element, max_size=4),
    st.lists(_element, max_size=3).map(tuple),
    _array,
    st.integers(),
    st.none(),
    st.dictionaries(st.text(max_size=2), _array, max_size=2),
)
_space = st.one_of(
    st.none(),
    hnp.array_shapes(min_dims=1, max_dims=2, min_side=1, max_side=4).map(
        lambda shape: gym.spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float32)
    ),
    hnp.array_shapes(min_dims=1, max_dims=2, min_side=1, max_side=4).map(
        lambda shape: gym.spaces.Box(0, 255, shape=shape, dtype=np.uint8)
    ),
    st.just(gym.spaces.Discrete(3)),
)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(source=_source, space=_space)
def test_property_valid_demonstrations_or_named_error(source: Any, space: Any) -> None:
    try:
        demos = load_demonstrations(source, observation_space=space)
    except (DemonstrationError, TypeError):
        return
    assert isinstance(demos, StateDemonstrations)
    assert demos.n_trajectories == len(demos.terminal) >= 1
    shape = demos.obs_shape
    for obs in demos.observations:
        assert obs.ndim >= 1 and len(obs) >= 2 and obs.shape[1:] == shape
        assert np.isfinite(obs).all()
        if space is not None:
            assert obs.shape[1:] == space.shape and obs.dtype == space.dtype
    obs, next_obs = demos.transitions()
    assert len(obs) == len(next_obs) == demos.n_transitions


@settings(max_examples=30, deadline=None)
@given(
    lengths=st.lists(st.integers(2, 6), min_size=1, max_size=4),
    dim=st.integers(1, 3),
    terminal=st.booleans(),
)
def test_property_npz_round_trip(lengths: list[int], dim: int, terminal: bool) -> None:
    import tempfile

    eps = [np.random.default_rng(n).normal(size=(n, dim)).astype(np.float32) for n in lengths]
    demos = load_demonstrations(observation_only(eps, terminal=terminal))
    with tempfile.TemporaryDirectory() as tmp:
        again = load_demonstrations(demos.save_npz(Path(tmp) / "d.npz"))
    assert_same_observations(again, demos)
