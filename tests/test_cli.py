"""Tests of the ``sail-sb3`` command line (:mod:`sail_sb3.cli`)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sail_sb3.cli import build_parser, known_algorithms, main
from sail_sb3.common.compat import imitation_available
from sail_sb3.demos import load_demonstrations

SUBCOMMANDS = ["teacher", "collect", "evaluate"]


def test_collect_then_load(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "demos.npz"
    code = main(
        ["collect", "--env", "CartPole-v1", "--kind", "scripted", "--n", "3", "--out", str(out)]
    )
    assert code == 0
    assert str(out) in capsys.readouterr().out
    demos = load_demonstrations(out)
    assert demos.n_trajectories == 3 and demos.obs_shape == (4,)
    assert demos.observations[0].dtype.name == "float32"


def test_collect_seed_changes_the_episodes(tmp_path: Path) -> None:
    args = ["collect", "--env", "CartPole-v1", "--kind", "scripted", "--n", "1"]
    assert main([*args, "--out", str(tmp_path / "a.npz"), "--seed", "3"]) == 0
    assert main([*args, "--out", str(tmp_path / "b.npz"), "--seed", "4"]) == 0
    a, b = (load_demonstrations(tmp_path / n).observations[0] for n in ("a.npz", "b.npz"))
    assert (a[0] != b[0]).any()


def test_collect_imitation_format_without_imitation(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    if imitation_available():
        pytest.skip("imitation is installed: the imitation format is available")
    code = main(
        [
            "collect",
            "--env",
            "CartPole-v1",
            "--kind",
            "scripted",
            "--n",
            "1",
            "--out",
            str(tmp_path / "demos"),
        ]
    )
    assert code == 2
    assert "pip install sail-sb3[imitation]" in capsys.readouterr().err


def test_evaluate_teacher_prints_aer_and_p(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "result.json"
    code = main(
        [
            "evaluate",
            "--env",
            "CartPole-v1",
            "--teacher",
            "--kind",
            "scripted",
            "--episodes",
            "5",
            "--json",
            str(out),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "AER:" in printed and "P: 1.000" in printed and "random:" in printed
    payload = json.loads(out.read_text())
    assert payload["performance"] == pytest.approx(1.0)
    assert len(payload["model"]["returns"]) == 5 and payload["env_id"] == "CartPole-v1"


def test_evaluate_saved_model(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from stable_baselines3 import PPO

    path = tmp_path / "ppo_cartpole.zip"
    PPO("MlpPolicy", "CartPole-v1", seed=0, device="cpu").save(path)
    base = ["evaluate", "--env", "CartPole-v1", "--kind", "scripted", "--episodes", "2"]
    assert main([*base, "--model", str(path)]) == 0  # algorithm read from the zip
    printed = capsys.readouterr().out
    assert "(ppo)" in printed and "P:" in printed
    assert main([*base, "--model", str(tmp_path / "ppo_cartpole"), "--algo", "PPO"]) == 0
    assert main([*base, "--model", str(path), "--algo", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown algorithm 'nope'" in err
    for name in known_algorithms():
        assert name in err


def test_known_algorithms() -> None:
    algos = known_algorithms()
    assert {"ppo", "dqn", "a2c"} <= set(algos)
    import sail_sb3

    for name in ("sail", "bco"):
        assert (name in algos) == isinstance(getattr(sail_sb3, name.upper(), None), type)


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_help_explains_every_option(command: str, capsys: pytest.CaptureFixture) -> None:
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices[
        command
    ]  # type: ignore[attr-defined]
    for action in sub._actions:
        for option in action.option_strings:
            assert option in text
        assert action.help, f"{command} {action.option_strings} has no help"


def test_top_level_help(capsys: pytest.CaptureFixture) -> None:
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    for command in SUBCOMMANDS:
        assert command in text


def test_missing_model_path(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    missing = tmp_path / "absent_model.zip"
    code = main(["evaluate", "--env", "CartPole-v1", "--model", str(missing), "--episodes", "2"])
    assert code == 2
    err = capsys.readouterr().err
    assert str(missing) in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["teacher", "--env", "NoSuchEnv-v0", "--kind", "scripted"], "NoSuchEnv-v0"),
        (["evaluate", "--env", "NoSuchEnv-v0", "--teacher"], "NoSuchEnv-v0"),
        (
            [
                "collect",
                "--env",
                "FrozenLake-v1",
                "--kind",
                "scripted",
                "--n",
                "1",
                "--out",
                "x.npz",
            ],
            "no scripted teacher",
        ),
        (["teacher", "--env", "CartPole-v1", "--kind", "scripted", "--train"], "--kind"),
        (
            ["teacher", "--env", "CartPole-v1", "--kind", "trained", "--cache-dir", "{tmp}"],
            "no trained teacher",
        ),
    ],
    ids=["teacher-env", "evaluate-env", "no-scripted", "train-scripted", "no-trained"],
)
def test_user_errors_exit_2(
    argv: list[str],
    needle: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    if "no trained teacher" in needle:
        from sail_sb3.teachers import trained

        if trained.committed_teacher_dir() is not None:
            monkeypatch.setattr(trained, "committed_teacher_dir", lambda: None)
    code = main([a.replace("{tmp}", str(tmp_path / "cache")) for a in argv])
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_usage_errors_exit_2(capsys: pytest.CaptureFixture) -> None:
    assert main(["evaluate", "--env", "CartPole-v1"]) == 2  # neither --model nor --teacher
    assert main(["collect", "--env", "CartPole-v1", "--n", "0", "--out", "x.npz"]) == 2
    assert main([]) == 2
    assert "usage:" in capsys.readouterr().err


def test_console_script_reports_without_traceback(tmp_path: Path) -> None:
    script = Path(sys.executable).with_name("sail-sb3")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "sail_sb3.cli"]
    missing = tmp_path / "missing.zip"
    proc = subprocess.run(
        [*command, "evaluate", "--env", "CartPole-v1", "--model", str(missing)],
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
        timeout=120,
    )
    assert proc.returncode == 2
    assert str(missing) in proc.stderr and "Traceback" not in proc.stderr


def test_algorithm_is_told_from_the_zip(tmp_path: Path) -> None:
    from stable_baselines3 import A2C, DQN, PPO

    from sail_sb3.cli import _infer_algo

    for cls, name in ((PPO, "ppo"), (A2C, "a2c"), (DQN, "dqn")):
        path = tmp_path / f"{name}.zip"
        cls("MlpPolicy", "CartPole-v1", device="cpu").save(path)
        assert _infer_algo(path) == name
    (tmp_path / "junk.zip").write_text("not a zip")
    assert _infer_algo(tmp_path / "junk.zip") is None


def test_teacher_scripted(capsys: pytest.CaptureFixture) -> None:
    code = main(["teacher", "--env", "CartPole-v1", "--kind", "scripted", "--episodes", "3"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "AER: 500.00 ± 0.00 over 3 episodes" in printed and "path: scripted" in printed


@pytest.mark.filterwarnings("ignore:rich is experimental")
def test_teacher_train_saves_to_cache(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    argv = ["teacher", "--env", "CartPole-v1", "--train", "--timesteps", "256", "--cache-dir"]
    assert main([*argv, str(tmp_path), "--episodes", "2"]) == 0
    printed = capsys.readouterr().out
    assert f"path: {tmp_path / 'CartPole-v1.zip'}" in printed and "AER:" in printed
    assert (tmp_path / "CartPole-v1.zip").is_file()
    # The saved teacher is found again without --train.
    assert (
        main(
            [
                "teacher",
                "--env",
                "CartPole-v1",
                "--kind",
                "trained",
                "--cache-dir",
                str(tmp_path),
                "--episodes",
                "2",
            ]
        )
        == 0
    )
    assert f"path: {tmp_path / 'CartPole-v1.zip'}" in capsys.readouterr().out


def test_train_saves_a_model_that_evaluate_loads(tmp_path, capsys):
    demos = tmp_path / "demos.npz"
    assert (
        main(
            [
                "collect",
                "--env",
                "CartPole-v1",
                "--kind",
                "scripted",
                "--n",
                "2",
                "--out",
                str(demos),
            ]
        )
        == 0
    )
    out = tmp_path / "sail_cp"
    assert (
        main(
            [
                "train",
                "--env",
                "CartPole-v1",
                "--demos",
                str(demos),
                "--timesteps",
                "1200",
                "--out",
                str(out),
                "--kwargs",
                '{"n_random_steps": 1000, "idm_gradient_steps": 5, "policy_gradient_steps": 5}',
            ]
        )
        == 0
    )
    assert (tmp_path / "sail_cp.zip").is_file()
    assert (
        main(
            [
                "evaluate",
                "--env",
                "CartPole-v1",
                "--model",
                str(out) + ".zip",  # no --algo: the zip records its algorithm
                "--kind",
                "scripted",
                "--episodes",
                "2",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "P:" in printed and "(sail)" in printed


def test_evaluate_tells_sac_zips(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from stable_baselines3 import SAC

    path = tmp_path / "sac_pendulum.zip"
    SAC("MlpPolicy", "Pendulum-v1", seed=0, device="cpu", buffer_size=100).save(path)
    argv = ["evaluate", "--env", "Pendulum-v1", "--kind", "scripted", "--episodes", "1"]
    assert main([*argv, "--model", str(path)]) == 0
    assert "(sac)" in capsys.readouterr().out


def test_train_rejects_bad_kwargs(tmp_path, capsys):
    demos = tmp_path / "demos.npz"
    main(["collect", "--env", "CartPole-v1", "--kind", "scripted", "--n", "2", "--out", str(demos)])
    code = main(
        [
            "train",
            "--env",
            "CartPole-v1",
            "--demos",
            str(demos),
            "--timesteps",
            "100",
            "--out",
            str(tmp_path / "m"),
            "--kwargs",
            "[1]",
        ]
    )
    assert code == 2 and "--kwargs" in capsys.readouterr().err


def test_unknown_kwargs_key_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    demos = tmp_path / "d.npz"
    assert main(["collect", "--env", "CartPole-v1", "--kind", "scripted", "--n", "1", "--out",
                 str(demos)]) == 0  # fmt: skip
    argv = ["train", "--env", "CartPole-v1", "--demos", str(demos), "--timesteps", "100"]
    code = main([*argv, "--out", str(tmp_path / "m.zip"), "--kwargs", '{"nsteps": 3}'])
    assert code == 2
    err = capsys.readouterr().err
    assert "SAIL() got unexpected keyword argument(s) ['nsteps']" in err
    assert "Traceback" not in err and "LfOAlgorithm" not in err
