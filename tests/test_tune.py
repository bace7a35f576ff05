"""Hyper-parameter search (``benchmarks/tune.py``), its search spaces and the YAML files it
writes, read back by :func:`sail_sb3.common.hyperparams.load_hyperparams` and ``sail-sb3 train
--hyperparams``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from benchmarks.harness import CURVE_SEED
from benchmarks.search_spaces import (
    SEARCH_SPACES,
    Param,
    default_point,
    ray_param_space,
    search_space,
)
from sail_sb3.cli import main as cli_main
from sail_sb3.common.hyperparams import load_hyperparams, save_hyperparams
from sail_sb3.common.zoo import LinearSchedule
from sail_sb3.seeds import EVAL_SEED, TUNE_SEED

# --------------------------------------------------------------------------------------------
# hyper-parameter files
# --------------------------------------------------------------------------------------------


def test_tune_seed_range_is_disjoint_from_the_others() -> None:
    # demonstrations and model seeds are small; evaluation and curves each get 500k episodes
    assert EVAL_SEED < CURVE_SEED < TUNE_SEED
    assert CURVE_SEED - EVAL_SEED >= 500_000 and TUNE_SEED - CURVE_SEED >= 500_000


def test_round_trip_keeps_other_envs_and_their_comments(tmp_path: Path) -> None:
    path = tmp_path / "hp" / "sail.yml"
    lunar = {
        "n_timesteps": 60_000,
        "learning_rate": np.float64(3.2e-5),  # numpy scalars are written as plain numbers
        "batch_size": np.int64(64),
        "adversarial_loss": False,
        "policy_kwargs": {"net_arch": (64, 64)},
    }
    save_hyperparams(path, "LunarLander-v3", lunar, comment="lunar run\nbest P 0.9", header="hdr")
    save_hyperparams(path, "CartPole-v1", {"n_timesteps": 300, "n_steps": 100}, comment="cart")
    text = path.read_text()
    assert text.startswith("# hdr\n")
    assert "# lunar run\n# best P 0.9\nLunarLander:\n" in text  # the canonical name is the key
    expected = {
        "n_timesteps": 60_000,
        "learning_rate": 3.2e-5,
        "batch_size": 64,
        "adversarial_loss": False,
        "policy_kwargs": {"net_arch": [64, 64]},
    }
    for env in ("LunarLander", "LunarLander-v2", "LunarLander-v3"):  # any version finds it
        loaded = load_hyperparams(path, env=env, algo="sail")
        assert loaded == expected
        assert type(loaded["learning_rate"]) is float and type(loaded["batch_size"]) is int
    assert load_hyperparams(path, env="CartPole-v1") == {"n_timesteps": 300, "n_steps": 100}

    # replacing one env's entry (under another version of its id) keeps the other one's
    save_hyperparams(path, "LunarLander-v2", {"n_timesteps": 5}, comment="again")
    text = path.read_text()
    assert "lunar run" not in text and "# again\nLunarLander:\n" in text
    assert "# cart\nCartPole-v1:\n" in text and text.startswith("# hdr\n")
    assert text.count("LunarLander") == 1
    assert load_hyperparams(path, env="LunarLander") == {"n_timesteps": 5}
    assert load_hyperparams(path, env="CartPole-v1") == {"n_timesteps": 300, "n_steps": 100}


def test_rl_zoo_conventions(tmp_path: Path) -> None:
    path = tmp_path / "iupe.yml"
    path.write_text(
        "CartPole-v1:\n  learning_rate: lin_1e-3\n  idm_learning_rate: 5e-3\n  policy: MlpPolicy\n"
    )
    loaded = load_hyperparams(path, env="CartPole-v1", algo="iupe")
    assert isinstance(loaded["learning_rate"], LinearSchedule)
    assert loaded["learning_rate"](0.5) == pytest.approx(5e-4)
    assert loaded["idm_learning_rate"] == 5e-3  # YAML 1.1 reads "5e-3" as a string
    assert loaded["policy"] == "MlpPolicy"
    grouped = tmp_path / "all.yml"
    grouped.write_text("sail:\n  CartPole-v1: {n_steps: 1}\nbco:\n  CartPole-v1: {n_steps: 2}\n")
    assert load_hyperparams(grouped, env="CartPole-v1", algo="bco") == {"n_steps": 2}
    with pytest.raises(ValueError, match="several algorithms"):
        load_hyperparams(grouped, env="CartPole-v1")
    with pytest.raises(ValueError, match="no section for algorithm 'iupe'"):
        load_hyperparams(grouped, env="CartPole-v1", algo="iupe")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("- 1\n- 2\n", "unknown format.*list"),
        ("", "unknown format.*empty"),
        ("just a string\n", "unknown format"),
        ("CartPole-v1: 3\n", "entry of 'CartPole-v1' must be a mapping.*int"),
        ("CartPole-v1: [1, 2]\n", "must be a mapping"),
        ("CartPole-v1: {a: 1\n", "not valid YAML"),
        ("Acrobot-v1: {}\nLunarLander: {}\n", "no entry for environment 'CartPole-v1'.*"),
    ],
)
def test_load_errors(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "hp.yml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_hyperparams(path, env="CartPole-v1")


def test_load_error_messages(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="hyper-parameter file not found"):
        load_hyperparams(tmp_path / "nope.yml", env="CartPole-v1")
    path = tmp_path / "bco.yml"
    save_hyperparams(path, "Acrobot-v1", {"n_steps": 1})
    save_hyperparams(path, "LunarLander", {"n_steps": 2})
    with pytest.raises(ValueError, match="it has: Acrobot-v1, LunarLander"):
        load_hyperparams(path, env="CartPole-v1")
    with pytest.raises(ValueError, match="holds bco's hyper-parameters, not sail's"):
        load_hyperparams(path, env="Acrobot-v1", algo="sail")
    with pytest.raises(TypeError, match="cannot write"):
        save_hyperparams(path, "Acrobot-v1", {"n_steps": object()})
    assert load_hyperparams(path, env="Acrobot-v1") == {"n_steps": 1}  # left untouched


def test_library_imports_neither_ray_nor_optuna() -> None:
    code = (
        "import sys, sail_sb3, sail_sb3.cli, sail_sb3.common.hyperparams\n"
        "bad = sorted(m for m in ('ray', 'optuna') if m in sys.modules)\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# --------------------------------------------------------------------------------------------
# sail-sb3 train --hyperparams
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cartpole_demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("demos") / "demos.npz"
    args = ["collect", "--env", "CartPole-v1", "--kind", "scripted", "--n", "2"]
    assert cli_main([*args, "--out", str(out)]) == 0
    return out


TINY_SAIL = {
    "n_timesteps": 300,
    "n_random_steps": 200,
    "n_steps": 100,
    "policy_gradient_steps": 3,
    "idm_gradient_steps": 3,
    "disc_gradient_steps": 2,
    "learning_rate": 0.00123,
    "adversarial_coef": 0.25,
    "batch_size": 16,
}


def _train(demos: Path, out: Path, *extra: str) -> int:
    args = ["train", "--env", "CartPole-v1", "--demos", str(demos), "--out", str(out), *extra]
    return cli_main(args)


def test_cli_train_reads_the_hyperparams_file(cartpole_demos: Path, tmp_path: Path) -> None:
    from sail_sb3 import SAIL

    hp = save_hyperparams(tmp_path / "sail.yml", "CartPole-v1", TINY_SAIL)
    out = tmp_path / "model"
    kw = '{"adversarial_coef": 0.5}'  # the command line wins over the file
    assert _train(cartpole_demos, out, "--hyperparams", str(hp), "--kwargs", kw) == 0
    model = SAIL.load(out.with_suffix(".zip"), device="cpu")
    assert model.num_timesteps == 300  # n_timesteps is the default --timesteps
    assert model.learning_rate == 0.00123
    assert model.adversarial_coef == 0.5
    for name in ("n_random_steps", "n_steps", "policy_gradient_steps", "batch_size"):
        assert getattr(model, name) == TINY_SAIL[name], name
    assert model.disc_gradient_steps == 2

    # an explicit --timesteps wins over n_timesteps
    assert _train(cartpole_demos, out, "--hyperparams", str(hp), "--timesteps", "250") == 0
    model = SAIL.load(out.with_suffix(".zip"), device="cpu")
    assert model.num_timesteps == 250 and model.adversarial_coef == 0.25


def test_cli_train_hyperparams_errors(
    cartpole_demos: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "model"
    hp = save_hyperparams(tmp_path / "sail.yml", "Acrobot-v1", TINY_SAIL)
    assert _train(cartpole_demos, out, "--hyperparams", str(hp)) == 2
    err = capsys.readouterr().err
    assert "no entry for environment 'CartPole-v1'" in err and "it has: Acrobot-v1" in err
    no_budget = {k: v for k, v in TINY_SAIL.items() if k != "n_timesteps"}
    hp = save_hyperparams(tmp_path / "sail.yml", "CartPole-v1", no_budget)
    assert _train(cartpole_demos, out, "--hyperparams", str(hp)) == 2
    assert "--timesteps is required" in capsys.readouterr().err
    hp = save_hyperparams(tmp_path / "sail.yml", "CartPole-v1", {**TINY_SAIL, "nonsense": 1})
    assert _train(cartpole_demos, out, "--hyperparams", str(hp)) == 2
    assert "nonsense" in capsys.readouterr().err
    assert _train(cartpole_demos, out, "--hyperparams", str(tmp_path / "x.yml")) == 2
    assert "not found" in capsys.readouterr().err
    assert _train(cartpole_demos, out, "--hyperparams", str(hp), "--algo", "bco") == 2
    assert "holds sail's hyper-parameters, not bco's" in capsys.readouterr().err
    assert not out.with_suffix(".zip").exists()


# --------------------------------------------------------------------------------------------
# search spaces
# --------------------------------------------------------------------------------------------


def _optuna_distribution(param: Param) -> Any:
    import optuna

    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    trial = study.ask()
    param.suggest(trial)
    return trial.distributions[param.name]


def test_search_spaces_cover_the_algorithms() -> None:
    assert {"sail", "iupe", "bco"} <= set(SEARCH_SPACES)
    sail = search_space("sail")
    for name in ("learning_rate", "idm_learning_rate", "batch_size", "n_steps"):
        assert name in sail
    for name in ("adversarial_coef", "generator_coef", "disc_gradient_steps", "filter_threshold"):
        assert name in sail and name not in search_space("iupe")
    for space in SEARCH_SPACES.values():
        for param in space.values():
            assert param.doc and param.contains(param.default), param.name
    with pytest.raises(ValueError, match="no search space for algorithm 'gail'"):
        search_space("gail")
    with pytest.raises(ValueError, match="outside the space"):
        Param("x", "int", "doc", low=1, high=3, default=4)


@pytest.mark.parametrize("algo", sorted(SEARCH_SPACES))
def test_space_defaults_are_the_constructors(algo: str) -> None:
    import inspect

    from sail_sb3 import BCO, IUPE, SAIL

    cls = {"sail": SAIL, "iupe": IUPE, "bco": BCO}[algo]
    signature: dict[str, Any] = {}
    for klass in cls.__mro__:  # the leaf's defaults win over the shared loop's
        for name, p in inspect.signature(klass.__init__).parameters.items():
            signature.setdefault(name, p.default)
    for name, param in search_space(algo).items():
        assert signature[name] == param.default, (name, signature[name], param.default)
    # the search's starting point: the profile's values over the constructors' defaults
    point = default_point(algo, {"batch_size": 64, "policy": "MlpPolicy"}, {"n_steps"})
    assert point == {
        n: (64 if n == "batch_size" else p.default)
        for n, p in search_space(algo).items()
        if n != "n_steps"
    }
    with pytest.raises(ValueError, match="batch_size = 100 .* outside its search space"):
        default_point(algo, {"batch_size": 100})


@pytest.mark.parametrize("algo", sorted(SEARCH_SPACES))
def test_optuna_draws_lie_in_the_space(algo: str) -> None:
    import optuna

    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    for _ in range(200):
        trial = study.ask()
        for param in search_space(algo).values():
            value = param.suggest(trial)
            assert param.contains(value), (param.name, value)
    for param in search_space(algo).values():
        dist = _optuna_distribution(param)
        if param.kind == "choice":
            assert tuple(dist.choices) == param.choices
        else:
            assert (dist.low, dist.high) == (param.low, param.high), param.name
            assert dist.log == param.kind.startswith("log")


@pytest.mark.parametrize("algo", sorted(SEARCH_SPACES))
def test_ray_domains_match_optuna(algo: str) -> None:
    pytest.importorskip("ray", reason="Ray is optional: pip install 'sail-sb3[ray]'")
    from ray.tune.search.optuna import OptunaSearch

    space = search_space(algo)
    domains = ray_param_space(algo)
    rng = np.random.default_rng(0)
    for name, domain in domains.items():
        values = domain.sample(size=300, random_state=rng)
        for value in values:
            plain = value.item() if hasattr(value, "item") else value
            assert space[name].contains(plain), (name, value)
        if space[name].kind in ("int", "logint"):  # Ray's upper bound is exclusive: reached
            assert max(values) == space[name].high and min(values) == space[name].low
    # OptunaSearch turns the Ray domains back into exactly the Optuna distributions
    converted = dict(OptunaSearch.convert_search_space(domains))
    for name, param in space.items():
        assert converted[name] == _optuna_distribution(param), name
    assert "learning_rate" not in ray_param_space(algo, fixed={"learning_rate"})


# --------------------------------------------------------------------------------------------
# benchmarks.tune, end to end
# --------------------------------------------------------------------------------------------

FIXED = {"n_random_steps": 100, "n_steps": 100, "policy_gradient_steps": 5, "idm_gradient_steps": 5}
EPISODES = 3


@pytest.fixture(scope="module")
def tune_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("tune_cache")


def _tune(tmp_path: Path, cache: Path, *extra: str) -> tuple[int, Path, Path]:
    from benchmarks.tune import main as tune_main

    out, jsonl = tmp_path / "hp" / "sail.yml", tmp_path / "trials.jsonl"
    args = [
        "--algo",
        "sail",
        "--env",
        "CartPole-v1",
        "--trials",
        "2",
        "--timesteps",
        "300",
        "--seeds",
        "2",
        "--episodes",
        str(EPISODES),
        "--report-every",
        "100",
        "--demos",
        "2",
        "--kwargs",
        json.dumps(FIXED),
        "--out",
        str(out),
        "--jsonl",
        str(jsonl),
        "--cache",
        str(cache),
        *extra,
    ]
    return tune_main(args), out, jsonl


def _check_outputs(out: Path, jsonl: Path, backend: str) -> None:
    records = [json.loads(line) for line in jsonl.read_text().splitlines()]
    assert len(records) == 2 and {r["backend"] for r in records} == {backend}
    assert {r["state"] for r in records} <= {"complete", "pruned"}
    tune_range = range(TUNE_SEED, TUNE_SEED + EPISODES)
    for r in records:
        # every trial was scored on TUNE_SEED episodes only, never on held-out ones
        assert r["eval_seeds"] and set(r["eval_seeds"]) <= set(tune_range), r["eval_seeds"]
        assert not any(EVAL_SEED <= s < TUNE_SEED for s in r["eval_seeds"])
        assert r["reference_seeds"] == [TUNE_SEED, TUNE_SEED + EPISODES - 1]
        assert r["seeds"] == [0, 1] and r["reports"]
    complete = [r for r in records if r["state"] == "complete"]
    assert complete
    for r in complete:
        assert len(r["p_per_seed"]) == 2
        assert r["score"] == pytest.approx(float(np.mean(r["p_per_seed"])))
        assert r["reports"][-1] == {"env_steps": 600, "p": r["score"]}
    best = max(complete, key=lambda r: r["score"])

    loaded = load_hyperparams(out, env="CartPole-v1", algo="sail")
    assert loaded.pop("n_timesteps") == 300
    assert loaded == best["kwargs"]
    space = search_space("sail")
    for name, value in loaded.items():
        if name in FIXED:
            assert value == FIXED[name]
        else:
            assert space[name].contains(value), (name, value)
    assert set(space) - set(FIXED) <= set(loaded)
    text = out.read_text()
    assert "python -m benchmarks.tune --algo sail" in text and f"{backend} backend" in text
    assert f"best score: mean P {best['score']:.3f} over training seeds 0..1" in text
    assert load_hyperparams(out, env="Acrobot-v1") == {"n_steps": 7}  # kept


def _check_default_trial(out: Path, jsonl: Path) -> None:
    records = [json.loads(line) for line in jsonl.read_text().splitlines()]
    defaults = [r for r in records if r["default"]]
    assert len(defaults) == 1
    # the searched arguments at the constructors' defaults (the paper profile sets none)
    expected = {n: p.default for n, p in search_space("sail").items() if n not in FIXED}
    assert defaults[0]["params"] == expected
    assert f"the default configuration (trial {defaults[0]['trial']}): " in out.read_text()


def test_tune_local_backend(tmp_path: Path, tune_cache: Path) -> None:
    save_hyperparams(tmp_path / "hp" / "sail.yml", "Acrobot-v1", {"n_steps": 7}, comment="mine")
    rc, out, jsonl = _tune(tmp_path, tune_cache, "--backend", "local", "--enqueue-default")
    assert rc == 0
    _check_outputs(out, jsonl, "local")
    _check_default_trial(out, jsonl)
    assert json.loads(jsonl.read_text().splitlines()[0])["default"]  # Optuna runs it first
    assert "# mine\nAcrobot-v1:" in out.read_text()


def test_tune_ray_backend(tmp_path: Path, tune_cache: Path) -> None:
    ray = pytest.importorskip("ray", reason="Ray is optional: pip install 'sail-sb3[ray]'")
    save_hyperparams(tmp_path / "hp" / "sail.yml", "Acrobot-v1", {"n_steps": 7})
    storage = tmp_path / "ray"
    extra = ["--backend", "ray", "--workers", "1", "--storage", str(storage), "--enqueue-default"]
    rc, out, jsonl = _tune(tmp_path, tune_cache, *extra)
    assert rc == 0
    _check_outputs(out, jsonl, "ray")
    _check_default_trial(out, jsonl)
    assert not ray.is_initialized()  # shut down: this process started it
    assert any(storage.iterdir())  # the Tuner's storage_path


def test_tune_rejects_bad_options(tmp_path: Path, tune_cache: Path) -> None:
    from benchmarks.tune import main as tune_main

    base = ["--algo", "sail", "--env", "CartPole-v1"]
    for extra in (
        ["--trials", "0"],
        ["--kwargs", "[1]"],
        ["--address", "auto"],
        ["--kwargs", json.dumps({n: 1 for n in search_space("sail")})],
    ):
        with pytest.raises(SystemExit):
            tune_main([*base, *extra])
