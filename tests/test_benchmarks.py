"""The benchmark runner and report: the smoke profile end to end, resumability, the grid.

Runs in-process with the smoke profile's tiny budgets on CartPole only; on the compat stack BC
and GAIfO (imitation) are included. About a minute on one core.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from benchmarks import report, run
from benchmarks.harness import Cell, finished_keys, load_records, prepare, run_cells
from benchmarks.records import stale_path
from sail_sb3.common.compat import imitation_available
from tests.conftest import requires_imitation

ALGOS = "sail,bco,bc,gaifo" if imitation_available() else "sail,iupe,bco"


def _lines(path: Path) -> int:
    return len(path.read_text().splitlines())


@pytest.fixture(scope="module")
def smoke(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("grid") / "grid.jsonl"
    argv = ["--profile", "smoke", "--envs", "CartPole-v1", "--algos", ALGOS, "--workers", "1"]
    assert run.main([*argv, "--out", str(out)]) == 0
    return out


def test_smoke_profile_runs_end_to_end(smoke) -> None:
    records = load_records(smoke)
    algos = {r["algo"] for r in records}
    assert algos == set(ALGOS.split(","))
    for r in records:
        assert np.isfinite(r["aer"]) and np.isfinite(r["aer_std"]) and np.isfinite(r["p"])
        assert r["teacher_return"] > r["random_return"]
        assert r["eval_episodes"] == 10 and r["seed"] == 0
        assert "cpu" in r["versions"] and r["train_wall_s"] >= 0
    sail = next(r for r in records if r["algo"] == "sail")
    assert sail["d_accuracy"] is not None and sail["g_loss"] is not None
    assert sail["curve"] and "discriminator_accuracy" in sail["curve"][-1]
    if imitation_available():
        gaifo = {r["variant"]: r for r in records if r["algo"] == "gaifo"}
        assert set(gaifo) == {"equal-budget", "own-budget"}
        assert gaifo["equal-budget"]["env_steps"] >= sail["env_steps"]
        assert gaifo["own-budget"]["env_steps"] > gaifo["equal-budget"]["env_steps"]
        assert next(r for r in records if r["algo"] == "bc")["env_steps"] == 0


def test_rerun_skips_finished_cells(smoke) -> None:
    before = _lines(smoke)
    argv = ["--profile", "smoke", "--envs", "CartPole-v1", "--algos", ALGOS, "--workers", "1"]
    assert run.main([*argv, "--out", str(smoke)]) == 0
    assert _lines(smoke) == before


def _without_commit(src: Path, dst: Path, algo: str) -> dict:
    """Copy the records of ``src`` to ``dst``, the ``algo`` one as an old record (no ``code``)."""
    records = load_records(src)
    old = next(r for r in records if r["algo"] == algo)
    old = {k: v for k, v in old.items() if k != "code"}
    lines = [json.dumps(old if r["key"] == old["key"] else r) + "\n" for r in records]
    dst.write_text("".join(lines))
    return old


def test_a_record_without_a_commit_is_retired_and_its_cell_run_again(smoke, tmp_path) -> None:
    out = tmp_path / "grid.jsonl"
    old = _without_commit(smoke, out, "bco")
    argv = ["--profile", "smoke", "--envs", "CartPole-v1", "--algos", ALGOS, "--workers", "1"]
    assert run.main([*argv, "--out", str(out), "--keep-stale"]) == 0
    kept = next(r for r in load_records(out) if r["key"] == old["key"])
    assert "code" not in kept  # kept, and its cell not run again
    assert not stale_path(out).exists()
    assert run.main([*argv, "--out", str(out)]) == 0
    assert [r["key"] for r in load_records(stale_path(out))] == [old["key"]]
    records = load_records(out)
    assert sorted(r["key"] for r in records) == sorted(r["key"] for r in load_records(smoke))
    rerun = next(r for r in records if r["key"] == old["key"])
    assert rerun["code"]["commit"]  # made again, by this code


def test_dry_run_counts_records_without_a_commit_as_to_run(smoke, tmp_path, capsys) -> None:
    out = tmp_path / "grid.jsonl"
    _without_commit(smoke, out, "bco")
    argv = ["--profile", "smoke", "--envs", "CartPole-v1", "--algos", ALGOS, "--dry-run"]
    capsys.readouterr()
    assert run.main([*argv, "--out", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[-1].endswith("(1 to run)")
    assert run.main([*argv, "--out", str(out), "--keep-stale"]) == 0
    assert capsys.readouterr().out.splitlines()[-1].endswith("(0 to run)")


def test_report_fills_cells_not_yet_rerun_from_the_stale_file(smoke, tmp_path) -> None:
    out = tmp_path / "grid.jsonl"
    old = _without_commit(smoke, out, "bco")
    records = load_records(out)
    stale = stale_path(out)
    stale.write_text(json.dumps(old) + "\n")
    out.write_text("".join(json.dumps(r) + "\n" for r in records if r["key"] != old["key"]))
    assert sorted(r["key"] for r in report.report_records(out)) == sorted(r["key"] for r in records)
    md = tmp_path / "report.md"
    assert report.main(["--results", str(out), "--out", str(md)]) == 0
    text = md.read_text()
    bco = [line for line in text.splitlines() if line.startswith("| BCO |")]
    assert bco and all("†" in line for line in bco)  # reported, marked as other code
    assert "unknown (made before records carried their commit) | 1 |" in text
    # the versions are counted over all runs, with those of other code marked
    python = next(line for line in text.splitlines() if line.startswith("* python: "))
    assert python.endswith(f"({len(records)} runs, 1 †)")
    # a cell both files hold is reported from the main file only
    stale.write_text(json.dumps(old) + "\n" + json.dumps({**old, "p": -9.0}) + "\n")
    out.write_text("".join(json.dumps(r) + "\n" for r in records))
    kept = [r for r in report.report_records(out) if r["key"] == old["key"]]
    assert kept == [next(r for r in records if r["key"] == old["key"])]


def test_a_profile_change_reruns_only_the_cells_it_changes(
    smoke, tmp_path, monkeypatch, capsys
) -> None:
    out = tmp_path / "grid.jsonl"
    out.write_text(smoke.read_text())
    records = load_records(out)
    assert records and not any(run.superseded(r) for r in records)
    # (as if made on a clean checkout: only the settings are in question here)
    clean = [{**r, "code": {**r["code"], "dirty": False}} for r in records]
    assert all(report.made_by(r, r["code"]["commit"]) for r in clean)
    # the profile gives BCO another constructor argument: only BCO's record is superseded
    bco = next(r for r in records if r["algo"] == "bco")
    smoke_profile = run.PROFILES["smoke"]
    kwargs = {
        **smoke_profile.kwargs,
        "bco": {**smoke_profile.kwargs["bco"], "policy_gradient_steps": 21},
    }
    monkeypatch.setitem(run.PROFILES, "smoke", dataclasses.replace(smoke_profile, kwargs=kwargs))
    report._superseded_settings.cache_clear()
    assert [r["key"] for r in records if run.superseded(r)] == [bco["key"]]
    bco_clean = next(r for r in clean if r["key"] == bco["key"])
    assert not report.made_by(bco_clean, bco["code"]["commit"])  # marked † until it runs again
    assert all(report.made_by(r, r["code"]["commit"]) for r in clean if r is not bco_clean)
    # a variant's key is no profile's cell: nothing supersedes it
    assert not run.profile_cells({**bco, "key": bco["key"].replace("|default|", "|other|")})
    argv = ["--profile", "smoke", "--envs", "CartPole-v1", "--algos", ALGOS, "--workers", "1"]
    capsys.readouterr()
    assert run.main([*argv, "--out", str(out), "--dry-run"]) == 0
    assert capsys.readouterr().out.splitlines()[-1].endswith("(1 to run)")
    assert run.main([*argv, "--out", str(out)]) == 0
    assert [r["key"] for r in load_records(stale_path(out))] == [bco["key"]]
    after = {r["key"]: r for r in load_records(out)}
    assert after[bco["key"]]["kwargs"]["policy_gradient_steps"] == 21
    assert after[bco["key"]]["code"]["commit"] == bco["code"]["commit"]
    for r in records:  # every other record kept as it was, not run again
        assert r["key"] == bco["key"] or after[r["key"]] == r
    assert not any(run.superseded(r) for r in after.values())
    report._superseded_settings.cache_clear()


@requires_imitation
def test_a_gaifo_variant_keeps_its_budgets_apart(tmp_path, capsys) -> None:
    argv = ["--profile", "smoke", "--envs", "CartPole-v1", "--algos", "gaifo,bco", "--dry-run"]
    argv += ["--out", str(tmp_path / "grid.jsonl"), "--variant", "x", "--set", '{"k": 1}']
    capsys.readouterr()
    assert run.main(argv) == 0
    lines = capsys.readouterr().out.splitlines()[:-1]
    keys = sorted(line.split()[0].split("|")[1] for line in lines)
    assert keys == ["x", "x-equal-budget", "x-own-budget"]
    assert all('"k": 1' in line for line in lines)
    with pytest.raises(SystemExit, match="own label"):
        run.main([*argv[:-4], "--variant", "own-budget", "--set", '{"k": 1}'])


def _tiny_bco_cell() -> Cell:
    return Cell(
        algo="bco",
        env="CartPole-v1",
        seed=0,
        n_demos=2,
        timesteps=500,
        teacher="scripted",
        kwargs=(("idm_gradient_steps", 5), ("n_random_steps", 500), ("policy_gradient_steps", 5)),
        eval_episodes=2,
    )


def test_run_cells_skips_a_finished_cell(tmp_path) -> None:
    cell = _tiny_bco_cell()
    out = tmp_path / "one.jsonl"
    assert len(run_cells([cell], out)) == 1
    assert finished_keys(out) == {cell.key}
    assert run_cells([cell], out) == []
    assert _lines(out) == 1


def test_a_finished_cell_made_with_other_arguments_is_reported_not_rerun(tmp_path, capsys):
    cell = _tiny_bco_cell()
    out = tmp_path / "one.jsonl"
    assert len(run_cells([cell], out)) == 1
    capsys.readouterr()
    assert run_cells([cell], out) == []  # same arguments: silent
    assert "other constructor arguments" not in capsys.readouterr().err
    changed = dataclasses.replace(cell, kwargs=(*cell.kwargs, ("sample_labels", True)))
    assert changed.key == cell.key
    assert run_cells([changed], out) == []
    err = capsys.readouterr().err
    assert f"1 finished cell(s) in {out} were made with other constructor arguments" in err
    assert cell.key in err
    assert _lines(out) == 1


def test_a_schedule_in_a_cell_is_recorded_as_yaml_and_built_as_a_schedule(tmp_path) -> None:
    from benchmarks.harness import _make_algo
    from sail_sb3.common.zoo import LinearSchedule

    cell = _tiny_bco_cell()
    cell = dataclasses.replace(cell, kwargs=(*cell.kwargs, ("learning_rate", "lin_1e-3")))
    model = _make_algo(cell, None)
    assert isinstance(model.learning_rate, LinearSchedule) and model.learning_rate.start == 1e-3
    out = tmp_path / "one.jsonl"
    (record,) = run_cells([cell], out)
    assert record["kwargs"]["learning_rate"] == "lin_1e-3"
    assert json.loads(out.read_text())["kwargs"]["learning_rate"] == "lin_1e-3"


def test_report_renders_tables_and_plots(smoke, tmp_path) -> None:
    out = tmp_path / "report.md"
    assert report.main(["--results", str(smoke), "--out", str(out)]) == 0
    text = out.read_text()
    for title in ("Table I:", "Table II:", "Table III:", "Where SAIL does not beat", "P (paper)"):
        assert title in text
    assert "| SAIL |" in text
    assert "49.44" in text  # a paper reference number (Table III, CartPole), next to ours
    # every record carries its process's peak memory; in-process runs (--workers 1) show "-"
    assert "## Cost: training time and peak memory" in text
    assert all(r["peak_rss_scope"] == "driver" for r in load_records(smoke))
    pytest.importorskip("matplotlib")
    pngs = sorted(tmp_path.glob("*.png"))
    assert any(p.name.startswith("p_vs_steps_CartPole") for p in pngs)
    assert all(p.stat().st_size > 1000 for p in pngs)


def test_report_keeps_budgets_of_one_variant_apart(smoke) -> None:
    """Runs of one variant at two budgets in one env are two rows, never one pooled mean."""
    sail = [r for r in load_records(smoke) if r["algo"] == "sail"]
    assert sail
    longer = [{**r, "timesteps": 2 * r["timesteps"], "p": r["p"] - 0.5} for r in sail]
    groups = report._groups(sail + longer)
    env, n = report.canonical_env_name(sail[0]["env"]), int(sail[0]["n_demos"])
    short = f"default, {report._steps(sail[0]['timesteps'])} steps"
    assert groups[("sail", "default", env, n)] == longer  # the largest budget keeps the name
    assert groups[("sail", short, env, n)] == sail
    rows, _ = report.table1(sail + longer, n)
    assert any(row.startswith(f"| SAIL ({short}) |") for row in rows)


def test_report_names_runs_per_env_where_a_row_is_filled_unevenly(smoke) -> None:
    """A row with 2 seeds in one env and 1 in another says ``2/1``, not its largest count."""
    sail = [r for r in load_records(smoke) if r["algo"] == "sail"]
    assert len(sail) == 1
    twice = [sail[0], {**sail[0], "seed": 1}]
    other = [{**sail[0], "env": "Acrobot-v1", "env_id": "Acrobot-v1"}]
    n = int(sail[0]["n_demos"])
    rows, _ = report.table1(twice + other, n)
    assert any(row.startswith("| SAIL | 2/1 |") for row in rows), rows
    rows, _ = report.table1(twice + [{**r, "env": "Acrobot-v1"} for r in twice], n)
    assert any(row.startswith("| SAIL | 2 |") for row in rows), rows


def test_paper_grid_shape() -> None:
    profile = run.PROFILES["paper"]
    cells = run.build_cells(
        profile,
        algos=list(run.ALGOS),
        envs=list(run.ENVS),
        seeds=profile.seeds,
        demos=None,
        teacher="trained",
    )
    keys = [c.key for c in cells]
    assert len(keys) == len(set(keys))
    sail = {c.env: c.timesteps for c in cells if c.algo == "sail"}
    for c in cells:
        if c.algo in ("gaifo", "gail"):
            expected = sail[c.env] if c.variant == "equal-budget" else None
            assert c.variant in ("equal-budget", "own-budget", "long-budget")
            assert expected is None or c.timesteps == expected
            if c.variant == "own-budget":
                assert c.timesteps > sail[c.env]
            if c.variant == "long-budget":  # where their curves flatten: >= 500k
                assert c.timesteps >= 500_000
        if c.algo == "bc":
            assert c.timesteps == 0
        assert c.eval_episodes == 100
    assert {c.n_demos for c in cells if c.algo == "sail"} == {1, 25, 50, 75, 100}
    assert {c.n_demos for c in cells if c.algo != "sail"} == {25}


@requires_imitation  # without imitation, benchmarks.run drops the GAIfO cells
def test_budget_option_selects_the_adversarial_budgets(capsys) -> None:
    from benchmarks import run

    def variants(budget: str) -> set[str]:
        run.main(["--profile", "paper", "--algos", "gaifo", "--dry-run", "--budget", budget])
        lines = capsys.readouterr().out.splitlines()[:-1]
        return {line.split("|")[1] for line in lines}

    assert variants("profile") == {"equal-budget", "own-budget"}
    assert variants("long-budget") == {"long-budget"}
    assert variants("equal-budget") == {"equal-budget"}
    assert variants("all") == {"equal-budget", "own-budget", "long-budget"}


def test_lfo_steps_option_sets_sail_and_iupe_budgets(capsys) -> None:
    from benchmarks import run

    run.main(
        [
            "--profile",
            "paper",
            "--algos",
            "sail,iupe,bco",
            "--envs",
            "CartPole-v1",
            "--seeds",
            "1",
            "--demos",
            "25",
            "--dry-run",
            "--lfo-steps",
            "12345",
        ]
    )
    keys = [line.split(" ")[0] for line in capsys.readouterr().out.splitlines()[:-1]]
    steps = {k.split("|")[0]: int(k.split("|")[5]) for k in keys}
    assert steps == {"sail": 12345, "iupe": 12345, "bco": 2 * 5000}  # BCO's phase is its own
    with pytest.raises(SystemExit):
        run.main(["--profile", "paper", "--dry-run", "--lfo-steps", "0"])
    assert "--lfo-steps must be > 0" in capsys.readouterr().err


def test_mujoco_profile_is_hopper_and_halfcheetah_at_a_million_steps() -> None:
    from benchmarks.run import PROFILES

    profile = PROFILES["mujoco"]
    assert profile.envs == ("Hopper", "HalfCheetah")
    assert profile.lfo_budget == {"Hopper": 1_000_000, "HalfCheetah": 1_000_000}
    assert profile.demo_counts("sail") == (4, 25) and profile.demo_counts("bc") == (4, 25)
    assert profile.demo_counts("bco") == (4,)


def test_env_kwargs_go_on_top_of_the_algorithm_kwargs_for_their_env_only() -> None:
    profile = dataclasses.replace(
        run.PROFILES["smoke"],
        kwargs={"sail": {"n_steps": 500, "policy_kwargs": {"net_arch": [8]}}},
        env_kwargs={"sail": {"CartPole-v1": {"policy_kwargs": {"net_arch": [16]}}}},
    )
    cells = run.build_cells(
        profile,
        algos=["sail", "bco"],
        envs=["CartPole-v1", "Acrobot-v1"],
        seeds=1,
        demos=[1],
        teacher="scripted",
    )
    kwargs = {(c.algo, c.env): dict(c.kwargs) for c in cells}
    assert kwargs[("sail", "CartPole-v1")] == {"n_steps": 500, "policy_kwargs": {"net_arch": [16]}}
    assert kwargs[("sail", "Acrobot-v1")] == {"n_steps": 500, "policy_kwargs": {"net_arch": [8]}}
    assert kwargs[("bco", "CartPole-v1")].get("policy_kwargs") is None


@requires_imitation
def test_full_npz_keeps_the_teacher_actions(tmp_path) -> None:
    from benchmarks.harness import load_transitions_with_actions
    from sail_sb3.demos import collect_trajectories
    from sail_sb3.teachers import scripted_teacher

    prepared = prepare("CartPole-v1", 2, "scripted", 2, tmp_path)
    tr = load_transitions_with_actions(prepared["full"])
    trajs = collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 2)
    np.testing.assert_array_equal(tr.acts, np.concatenate([t.acts for t in trajs]))
    np.testing.assert_array_equal(tr.next_obs[: len(trajs[0])], trajs[0].obs[1:])
    assert tr.dones.sum() == sum(t.terminal for t in trajs)
    with np.load(prepared["demos"]) as obs_only:
        assert "acts" not in obs_only
    assert json.loads((tmp_path / "CartPole-v1-scripted-refs-2.json").read_text())["teacher"] > 0


def test_memory_benchmark_records_rss_per_rollout(tmp_path) -> None:
    from benchmarks import memory

    small = dict(
        n_random_steps=500,
        n_steps=250,
        policy_gradient_steps=5,
        idm_gradient_steps=5,
        disc_gradient_steps=1,
        disc_seq_len=8,
    )
    kwargs = json.dumps(small)
    memory.main(
        [
            "--timesteps",
            "1500",
            "--demos",
            "2",
            "--variant",
            "t",
            "--kwargs",
            kwargs,
            "--out-dir",
            str(tmp_path),
            "--cache",
            str(tmp_path / "data"),
        ]
    )
    record = json.loads((tmp_path / "memory-t.json").read_text())
    steps = [s["timesteps"] for s in record["samples"]]
    assert steps == sorted(steps) and steps[-1] >= 1500 and len(steps) >= 4
    assert all(s["rss_mib"] > 0 and s["peak_rss_mib"] >= s["rss_mib"] for s in record["samples"])
    assert record["idm_buffer_bound_mib"] > 0 and record["peak_rss_mib"] >= record["rss_end_mib"]
    assert record["samples"][-1]["idm_buffer"] <= record["idm_buffer_size"]
    table = (tmp_path / "memory-t.md").read_text()
    assert "| env steps | wall s | RSS MiB |" in table and f"{steps[-1]:,}" in table


def test_images_profile_runs_cnn_cells(tmp_path) -> None:
    """The images profile's cells build CNN models end to end (MovingDot, budgets cut)."""
    import dataclasses

    algos = ["sail", "bco", "bc"] if imitation_available() else ["sail", "bco"]
    cells = run.build_cells(
        run.PROFILES["images"],
        algos=algos,
        envs=["MovingDot-v0"],
        seeds=1,
        demos=[25],
        teacher="scripted",
        eval_episodes=3,
    )
    assert all(dict(c.kwargs)["policy"] == "CnnPolicy" for c in cells)
    tiny = {"n_random_steps": 500, "n_steps": 250, "policy_gradient_steps": 5}
    cells = [
        dataclasses.replace(
            c,
            timesteps=0 if c.algo == "bc" else 1000,
            curve_freq=0,
            kwargs=tuple(
                sorted(
                    {**dict(c.kwargs), "n_batches": 5}.items()
                    if c.algo == "bc"
                    else {**dict(c.kwargs), **tiny, "idm_gradient_steps": 5}.items()
                )
            ),
        )
        for c in cells
    ]
    out = tmp_path / "images.jsonl"
    run_cells(cells, out, workers=1)
    records = {r["algo"]: r for r in load_records(out)}
    assert set(records) == set(algos)
    for r in records.values():
        assert np.isfinite(r["p"]) and r["peak_rss_mb"] > 0
        assert r["teacher_return"] > r["random_return"]


def test_compare_quality_variants_pairs_seeds_and_scores_improvement(tmp_path) -> None:
    import json

    from benchmarks import compare_quality

    path = tmp_path / "grid.jsonl"
    rows = []
    for seed, (loop, full) in enumerate([(0.2, 0.3), (0.5, 0.4), (0.1, 0.6)]):
        for variant, p in (("loop-only", loop), ("default", full)):
            rows.append(
                dict(
                    algo="sail",
                    env="HalfCheetah-v4",
                    variant=variant,
                    n_demos=4,
                    seed=seed,
                    timesteps=200_000,
                    p=p,
                )
            )
    # another algorithm's record and an unpaired seed are left out
    rows.append(
        dict(
            algo="bc",
            env="HalfCheetah-v4",
            variant="default",
            n_demos=4,
            seed=0,
            timesteps=200_000,
            p=9.0,
        )
    )
    rows.append(
        dict(
            algo="sail",
            env="HalfCheetah-v4",
            variant="default",
            n_demos=4,
            seed=7,
            timesteps=200_000,
            p=9.0,
        )
    )
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    table = compare_quality.compare(path, path, variants=("loop-only", "default"), algo="sail")
    assert len(table) == 3  # header, rule, one (env, demos, budget) row
    cells = [c.strip() for c in table[2].strip("|").split("|")]
    assert cells[:4] == ["HalfCheetah", "4", "200000", "3"]
    assert cells[6] == "+0.100, -0.100, +0.500"
    assert cells[7].startswith("+0.167 [")
    # rliable's probability of improvement: 7 of the 9 (full, loop) run pairs favour full
    assert cells[8].startswith("0.78 [")
    with pytest.raises(SystemExit):
        compare_quality.main([str(path), str(path), "--variants", "default"])
    # --envs keeps only the named envs' cells (by canonical name)
    pairs = ("loop-only", "default")
    for envs, rows_left in (({"HalfCheetah"}, table[2:]), ({"Hopper"}, [])):
        only = compare_quality.compare(
            path, path, variants=pairs, algo="sail", envs=frozenset(envs)
        )
        assert only[2:] == rows_left


def test_compare_quality_demos_pairs_trajectory_counts_within_a_variant(tmp_path) -> None:
    import json

    from benchmarks import compare_quality

    path = tmp_path / "grid.jsonl"
    rows = [
        dict(algo="sail", env="Hopper-v4", variant=v, n_demos=n, seed=s, timesteps=10, p=p)
        for v, n, s, p in [
            ("select-time", 4, 0, 0.9),
            ("select-time", 25, 0, 0.6),
            ("select-time", 4, 1, 0.2),
            ("select-time", 25, 1, 0.4),
            ("select-time", 25, 2, 0.5),  # no 4-trajectory pair: left out
            ("default", 4, 0, 0.1),  # another variant: its own row
            ("default", 25, 0, 0.3),
        ]
    ]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    table = compare_quality.compare(path, path, demos=(4, 25), algo="sail")
    cells = {
        r.strip("|").split("|")[0].strip(): [c.strip() for c in r.strip("|").split("|")]
        for r in table[2:]
    }
    assert set(cells) == {"Hopper (default)", "Hopper (select-time)"}
    assert cells["Hopper (select-time)"][1:4] == ["4, 25", "10", "2"]
    assert cells["Hopper (select-time)"][6] == "-0.300, +0.200"
    assert cells["Hopper (default)"][6] == "+0.200"
    # with --variants too, one row per env, the variants named on each side
    both = compare_quality.compare(
        path, path, variants=("default", "select-time"), demos=(4, 25), algo="sail"
    )
    assert len(both) == 3 and "P default, 4 traj" in both[0]
    assert [c.strip() for c in both[2].strip("|").split("|")][6] == "+0.500"
    with pytest.raises(SystemExit):
        compare_quality.main([str(path), str(path), "--demos", "4,x"])


def test_selection_rank_counts_pairs_within_a_configuration(tmp_path) -> None:
    import json

    from benchmarks import selection_rank

    def row(env: str, variant: str, seed: int, score: float | None, p: float) -> dict:
        stats = {} if score is None else {"selected_score": score}
        return dict(
            algo="sail", env=env, variant=variant, n_demos=4, seed=seed, timesteps=10**6,
            p=p, final_stats=stats,
        )  # fmt: skip

    rows = [
        row("Hopper-v4", "select-time", 0, 0.1, 0.9),
        row("Hopper-v4", "select-time", 1, 0.3, 0.2),
        row("Hopper-v4", "select-time", 2, 0.2, 0.5),
        row("Hopper-v4", "select-time", 3, 0.5, 0.4),  # 0.5 > 0.3 but 0.4 > 0.2: wrong
        row("Hopper-v4", "default", 0, None, 0.3),  # no kept score: not a run of this
        # another env: its scores are never compared with Hopper's
        row("HalfCheetah-v4", "select-time", 0, 0.9, 0.8),
        row("HalfCheetah-v4", "select-time", 1, 0.8, 0.8),  # tied P: no pair
        row("HalfCheetah-v4", "select-time", 2, 0.7, 0.1),
    ]
    path = tmp_path / "grid.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    found = selection_rank.groups(selection_rank.load_records(path), min_runs=3)
    assert [(g.env, g.variant, g.seeds) for g in found] == [
        ("HalfCheetah", "select-time", (0, 1, 2)),
        ("Hopper", "select-time", (0, 1, 2, 3)),
    ]
    cheetah, hopper = found
    assert selection_rank.ordered_pairs(hopper.scores, hopper.p) == (5, 1)
    assert selection_rank.ordered_pairs(cheetah.scores, cheetah.p) == (0, 2)
    # a score that orders every pair right beats almost every shuffle; one that orders none
    # right is matched or beaten by every shuffle
    rng = np.random.default_rng(0)
    perfect = selection_rank.Group("X", "sail", "v", 4, 10, (0, 1, 2, 3, 4), (1, 2, 3, 4, 5),
                                   (5, 4, 3, 2, 1))  # fmt: skip
    assert selection_rank.permutation_p([perfect], rng=rng, resamples=2000) < 0.02
    assert selection_rank.permutation_p([cheetah], rng=rng, resamples=200) == 1.0
    table = selection_rank.table(found, rng=rng, resamples=200)
    assert "5 of 6" in table[-2] and "+0.67" in table[-2]
    assert "| 0.500 | 0.900 |" in table[-2]  # mean P; P of the run with the lowest score
    assert "5 of 8" in table[-1] and "+0.25" in table[-1]
    with pytest.raises(ValueError, match="seed 0"):
        selection_rank.groups(selection_rank.load_records(path) * 2)
    with pytest.raises(SystemExit):
        selection_rank.main([str(path), "--min-runs", "5"])  # no configuration has 5 runs


@requires_imitation
def test_gaifo_reward_probe_replaces_the_generator_reward_the_env_returns() -> None:
    """Each reward is the function of the discriminator's logit it names, on the transitions
    the generator's env steps (imitation's reward wrapper): ``gail`` and ``log-d`` as GAIfO's
    ``reward=`` option, the controls replacing imitation's reward."""
    from benchmarks import gaifo_reward_probe as probe
    from benchmarks.harness import Cell
    from sail_sb3.demos import collect_trajectories
    from sail_sb3.teachers import scripted_teacher

    assert probe.OPTIONS == ("gail", "log-d")
    demos = collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 2)
    kwargs = dict(
        n_envs=2, demo_batch_size=64, n_disc_updates_per_round=2,
        gen_kwargs={"batch_size": 64, "n_steps": 32},
    )  # fmt: skip
    cell = Cell(
        algo="gaifo", env="CartPole-v1", seed=0, n_demos=2, timesteps=64, teacher="scripted",
        variant="equal-budget", kwargs=tuple(sorted(kwargs.items())),
    )  # fmt: skip
    rewards = {}
    for name in probe.REWARDS:  # one step each, from CartPole's start: no episode ends
        model = probe.make_model(cell, demos, {}, name)
        model.learn(64)  # the discriminator off its initial weights
        venv = model.trainer.venv_wrapped
        model.trainer.venv_buffering.pop_trajectories()  # imitation refuses a reset before
        obs = venv.reset()
        acts = np.array([0, 1])
        next_obs, rew, done, _ = venv.step(acts)
        assert not done.any()
        logit = model.reward_net.predict_processed(obs, acts, next_obs, np.zeros(2, bool))
        rewards[name] = (np.asarray(rew, dtype=np.float64), np.asarray(logit, np.float64))
    rew, logit = rewards["gail"]
    np.testing.assert_allclose(rew, np.logaddexp(0, logit), rtol=1e-5)
    assert (rew > 0).all()
    rew, logit = rewards["log-d"]
    np.testing.assert_allclose(rew, -np.logaddexp(0, -logit), rtol=1e-5)
    assert (rew < 0).all()
    np.testing.assert_allclose(rewards["logit"][0], rewards["logit"][1], rtol=1e-5)
    assert (rewards["plus-one"][0] == 1).all() and (rewards["minus-one"][0] == -1).all()
    with pytest.raises(SystemExit):
        probe.main(["--rewards", "gail,survival"])


def test_gaifo_reward_probe_pairs_each_reward_with_gail_on_common_seeds() -> None:
    from benchmarks.gaifo_reward_probe import paired_table

    def runs(reward: str, ps: dict[int, float]) -> list[dict]:
        return [{"seed": k, "p": v, "reward": reward} for k, v in ps.items()]

    groups = {
        ("Acrobot", "gail"): runs("gail", {0: 0.0, 1: 0.2, 2: 0.4}),
        ("Acrobot", "log-d"): runs("log-d", {0: 1.0, 1: 0.9, 3: 0.5}),  # seed 3: no gail run
        ("Dot", "logit"): runs("logit", {0: 1.0}),  # no gail at all: no row
    }
    rows = paired_table(groups)
    assert len(rows) == 3 and rows[2].startswith("| Acrobot | `log-d` | 2 | +0.850 [")
    low, high = (float(x) for x in rows[2].split("[")[1].split("]")[0].split(","))
    assert 0.7 <= low <= 0.85 <= high <= 1.0


def test_idm_labels_refuses_an_env_without_box_actions() -> None:
    from benchmarks import idm_labels

    with pytest.raises(SystemExit, match="CartPole-v1 has Discrete"):
        idm_labels.measure("CartPole-v1", seed=0, n_demos=1, episodes=1)


def test_idm_labels_lunar_lander_engine_map_matches_the_env() -> None:
    """Two actions the map sets alike make the same transition; set apart, different ones."""
    import gymnasium as gym

    from benchmarks import idm_labels
    from sail_sb3.common.compat import resolve_env_id

    def next_obs(action: list[float]) -> np.ndarray:
        env = gym.make(resolve_env_id("LunarLanderContinuous"))
        env.reset(seed=3)
        return env.step(np.array(action, dtype=np.float32))[0]

    pairs = [  # (a, b, same effect)
        ([-0.3, 0.2], [-0.9, -0.45], True),  # both engines off either way
        ([0.5, 0.1], [0.5, -0.3], True),  # side engine in its dead zone
        ([0.5, 0.0], [0.6, 0.0], False),
        ([0.0, 0.0], [0.01, 0.0], False),  # the main engine starts at half power
        ([-1.0, 0.6], [-1.0, -0.6], False),
    ]
    for a, b, same in pairs:
        effect = idm_labels.EFFECTS["LunarLanderContinuous"](np.array([a, b]))
        assert bool(np.allclose(effect[0], effect[1])) == same, (a, b, effect)
        assert bool(np.allclose(next_obs(a), next_obs(b))) == same, (a, b)
    agreement = idm_labels.effect_agreement(
        "LunarLanderContinuous-v2", np.array([[-0.5, 0.2], [0.3, 0.9]]), np.array([[0.2, 0.1]] * 2)
    )
    assert agreement["effect_agree_0"] == 0.5 and agreement["effect_agree_1"] == 0.5
    assert agreement["effect_on_0"] == 1.0 and agreement["effect_on_1"] == 0.0
    assert idm_labels.effect_agreement("InvertedPendulum", np.zeros((2, 1)), np.zeros((2, 1))) == {}


def test_loop_probe_refuses_an_env_without_box_actions(tmp_path) -> None:
    from benchmarks import loop_probe

    with pytest.raises(SystemExit, match="CartPole-v1 has Discrete"):
        loop_probe.main(["--env", "CartPole-v1", "--seeds", "0", "--out", str(tmp_path / "x")])


def test_a_tuned_schedule_enters_the_cells_in_its_yaml_form(tmp_path, capsys) -> None:
    hp = tmp_path / "sail.yml"
    hp.write_text("CartPole-v1:\n  learning_rate: lin_1e-3\n")
    argv = ["--profile", "paper", "--algos", "sail", "--envs", "CartPole-v1", "--seeds", "1"]
    assert run.main([*argv, "--demos", "25", "--dry-run", "--hyperparams", str(hp)]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    key, kwargs = line.split(" ", 1)
    assert key.startswith("sail|tuned|CartPole-v1|")
    assert json.loads(kwargs) == {"learning_rate": "lin_0.001"}  # JSON-able, read back by lin_


def test_selection_probe_scores_every_iterate_and_picks_each_criterions_lowest(tmp_path) -> None:
    from benchmarks import selection_probe

    out = tmp_path / "probe.jsonl"
    argv = ["--env", "Pendulum-v1", "--seeds", "0", "--timesteps", "4500", "--episodes", "1"]
    argv += ["--final-episodes", "2", "--ref-episodes", "2", "--cache", str(tmp_path / "data")]
    argv += ["--mode-episodes", "2"]
    fast = {"n_random_steps": 1000, "n_steps": 1000}
    argv += ["--set", json.dumps({**fast, "policy_gradient_steps": 20, "idm_gradient_steps": 20})]
    selection_probe.main([*argv, "--out", str(out)])
    (record,) = [json.loads(line) for line in out.read_text().splitlines()]
    rows = record["rows"]
    # a 1000-step random phase, then 1000-step rollouts: 3 rolled-out iterates, and a last one
    # that is never rolled out
    assert [r["iteration"] for r in rows] == list(range(1, len(rows) + 1)) and len(rows) >= 3
    assert all(np.isfinite(r["p"]) and 0.0 <= r["mean_t"] < 200 for r in rows)
    # two whole episodes of each iterate's mode (Pendulum's are 200 steps), scored as well
    assert all(r["mode_steps"] == 400 for r in rows)
    for name in [*selection_probe.CRITERIA, "energy_time_mode1", "energy_time_mode2"]:
        scores = [r["scores"][name] for r in rows]
        assert record["picks"][name]["iteration"] == rows[int(np.argmin(scores))]["iteration"]
        assert np.isfinite(record["picks"][name]["p"])
    assert record["oracle_p_curve"] == max(r["p"] for r in rows)
    summary = out.with_suffix(".md").read_text()
    assert "energy_time (vs energy)" in summary
    assert "| Pendulum-v1 | profile | 0 | 4,500 |" in summary
    assert "energy_time_mode2 (vs last)" in summary
    # resumable: a second call finds the record and trains nothing
    selection_probe.main([*argv, "--out", str(out)])
    assert len(out.read_text().splitlines()) == 1


def test_filter_probe_groups_transitions_by_leg_contact_and_no_op() -> None:
    from benchmarks import filter_probe

    states = np.zeros((4, 8), dtype=np.float32)
    states[1, 6] = 1.0  # leg 1 on the ground
    states[2, 7] = 1.0  # leg 2
    g = filter_probe.groups(states, np.array([0, 2, 0, 3]))
    assert g["contact"].tolist() == [False, True, True, False]
    assert (g["free"] == ~g["contact"]).all() and g["all"].all()
    assert g["noop"].tolist() == [True, False, True, False]


def test_filter_probe_refuses_an_env_without_leg_contacts(tmp_path) -> None:
    from benchmarks import filter_probe

    with pytest.raises(SystemExit, match="LunarLander's leg-contact flags, not CartPole-v1"):
        filter_probe.main(["--env", "CartPole-v1", "--seeds", "0", "--out", str(tmp_path / "x")])


def test_filter_probe_records_each_iteration_of_a_lunar_lander_run(tmp_path) -> None:
    from benchmarks import filter_probe

    out = tmp_path / "probe.jsonl"
    fast = {"n_random_steps": 4000, "n_steps": 1000, "disc_seq_len": 5}
    fast |= {"policy_gradient_steps": 20, "idm_gradient_steps": 20}
    argv = ["--seeds", "0", "--timesteps", "7000", "--episodes", "1", "--demos", "2"]
    argv += ["--ref-episodes", "1", "--cache", str(tmp_path / "data"), "--set", json.dumps(fast)]
    filter_probe.main([*argv, "--out", str(out)])
    (record,) = [json.loads(line) for line in out.read_text().splitlines()]
    rows = record["rows"]
    # a 4000-step random phase, 1000-step rollouts: iterations 1..4, the last not rolled out
    assert [r["iteration"] for r in rows] == [1, 2, 3, 4]
    for row in rows:
        assert row["teacher_share_contact"] + row["teacher_share_free"] == pytest.approx(1.0)
        for key in ("m_label_acc_all", "m_mode_acc_all", "pi_acc_all"):
            assert 0.0 <= row[key] <= 1.0
    filtered = [r for r in rows if "kept_all" in r]
    assert filtered and "kept_all" not in rows[-1]
    for row in filtered:
        # the groups split the filter's verdict: contact and free make up every transition
        parts = [(row[f"student_share_{g}"], row.get(f"kept_{g}")) for g in ("contact", "free")]
        whole = sum(share * kept for share, kept in parts if kept is not None)
        assert whole == pytest.approx(row["kept_all"])
    summary = out.with_suffix(".md").read_text()
    assert "| full | 0 |" in summary and out.with_suffix(".png").stat().st_size > 0
    # without the filter every student transition reaches I^s, and D scores none
    argv[argv.index("--set") + 1] = json.dumps({**fast, "discriminator_filter": False})
    filter_probe.main([*argv, "--variant", "no-filter", "--out", str(out)])
    record = json.loads(out.read_text().splitlines()[1])
    assert record["variant"] == "no-filter"
    unfiltered = [r for r in record["rows"] if "kept_all" in r]
    assert unfiltered and all(r["kept_all"] == 1.0 for r in unfiltered)
    assert not any(k.startswith("teacher_prob") for r in record["rows"] for k in r)
    summary = out.with_suffix(".md").read_text()
    assert "| full | 0 |" in summary and "| no-filter | 0 |" in summary
    # --keep-top: line 12 keeps the most teacher-like quarter by D's rank (whole windows of 5)
    argv[argv.index("--set") + 1] = json.dumps(fast)
    filter_probe.main([*argv, "--variant", "top-quarter", "--keep-top", "0.25", "--out", str(out)])
    record = json.loads(out.read_text().splitlines()[2])
    assert record["variant"] == "top-quarter" and record["keep_top"] == 0.25
    ranked = [r for r in record["rows"] if "kept_all" in r]
    assert ranked and all(0.25 <= r["kept_all"] <= 0.3 for r in ranked)
    with pytest.raises(SystemExit, match=r"--keep-top must be in \(0, 1\], got 0.0"):
        filter_probe.main([*argv, "--keep-top", "0", "--out", str(tmp_path / "y.jsonl")])
    # a variant with several seeds gets a row of their means
    first, second = (json.loads(line) for line in out.read_text().splitlines()[:2])
    table = "\n".join(filter_probe._table([first, {**second, "variant": "full", "seed": 1}]))
    mean_p = (first["final_p"] + second["final_p"]) / 2
    assert f"| **full** | **mean** | 2 | {mean_p:.3f} |" in table
    # a resumed key made with other settings is refused, not taken for this run
    argv[argv.index("--demos") + 1] = "3"
    with pytest.raises(SystemExit, match=re.escape("LunarLander|full|0 with n_demos=2, not 3")):
        filter_probe.main([*argv, "--out", str(out)])


def test_probe_summaries_name_each_set_of_versions_their_records_come_from(tmp_path) -> None:
    from benchmarks.probes import write_summary

    out = tmp_path / "probe.jsonl"
    records = [
        {"key": "a|full|0", "versions": {"cpu": "Intel"}},
        {"key": "a|full|1", "versions": {"cpu": "AMD"}},
        {"key": "a|full|2", "versions": {"cpu": "Intel"}},
    ]
    out.write_text("".join(json.dumps(r) + "\n" for r in records))
    write_summary(out, ["table"], [], "x", "d.")
    summary = out.with_suffix(".md").read_text()
    assert "Versions (2 sets over the records):" in summary
    assert '- `{"cpu": "Intel"}`: a|full|0, a|full|2' in summary
    assert '- `{"cpu": "AMD"}`: a|full|1' in summary
    out.write_text(json.dumps(records[0]) + "\n")
    write_summary(out, ["table"], [], "x", "d.")
    assert 'Versions: {"cpu": "Intel"}' in out.with_suffix(".md").read_text()


def test_bc_loss_records_its_evaluation_and_refuses_to_resume_with_another(tmp_path) -> None:
    from benchmarks import bc_loss

    out = tmp_path / "bc.jsonl"
    argv = ["--envs", "MountainCarContinuous-v0", "--seeds", "1", "--skip-sail"]
    bc_loss.main([*argv, "--episodes", "2", "--out", str(out)])
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["variant"] for r in records] == list(bc_loss.LOSSES)
    assert all(r["eval_episodes"] == 2 and r["n_demos"] == 4 for r in records)
    summary = out.with_suffix(".md").read_text()
    row = "| labelled | mse | MountainCarContinuous-v0 | scripted | 32x32 | ReLU | teacher "
    assert row + "| torch default | 4 | 2 | - | 1 |" in summary
    with pytest.raises(SystemExit, match="evaluated on 2 episodes, not --episodes 3"):
        bc_loss.main([*argv, "--episodes", "3", "--out", str(out)])
    # another activation is another record, with its own key and row
    bc_loss.main([*argv, "--episodes", "2", "--activation", "Tanh", "--out", str(out)])
    tanh = [json.loads(line) for line in out.read_text().splitlines()][2:]
    assert [r["activation"] for r in tanh] == ["Tanh", "Tanh"]
    assert all(r["key"].endswith("|Tanh") for r in tanh)
    assert (
        "| 32x32 | Tanh | teacher | torch default | 4 | 2 | - | 1 |"
        in out.with_suffix(".md").read_text()
    )


def test_activation_probe_runs_the_profile_cell_with_the_named_activation(tmp_path) -> None:
    import torch.nn as nn

    from benchmarks import activation_probe
    from benchmarks.harness import Cell, _make_algo, prepare
    from sail_sb3.demos import load_demonstrations

    cell = Cell(
        algo="sail",
        env="MountainCarContinuous-v0",
        seed=0,
        n_demos=1,
        timesteps=600,
        teacher="scripted",
        kwargs=(("n_random_steps", 200), ("n_steps", 200), ("policy_kwargs", {"net_arch": [8, 8]})),
        eval_episodes=1,
    )
    tanh = activation_probe.with_activation(cell, "Tanh")
    assert tanh.variant == "act-Tanh" and tanh.key.startswith("sail|act-Tanh|")
    assert dict(tanh.kwargs)["policy_kwargs"] == {"net_arch": [8, 8], "activation_fn": "Tanh"}
    assert dict(tanh.kwargs)["n_steps"] == 200
    with pytest.raises(ValueError, match="activation must be one of"):
        activation_probe.with_activation(cell, "tanh")
    prepared = prepare(cell.env, 1, "scripted", 1, tmp_path)
    demos = load_demonstrations(prepared["demos"])
    model = _make_algo(activation_probe._constructor_cell(tanh), demos, prepared)
    assert model.policy.activation_fn is nn.Tanh
    assert any(isinstance(m, nn.Tanh) for m in model.policy.modules())
    record = activation_probe._run(tanh, prepared)
    assert record["kwargs"] == dict(tanh.kwargs)  # the name, so the record is JSON
    assert json.loads(json.dumps(record))["variant"] == "act-Tanh"


def test_activation_probe_builds_the_grids_cells(tmp_path, monkeypatch) -> None:
    from benchmarks import activation_probe

    seen: list[Cell] = []
    grid = [
        run._bco_kwargs(c)
        for c in run.build_cells(
            run.PROFILES["continuous"],
            algos=["sail", "bco"],
            envs=["Pendulum-v1"],
            seeds=3,
            demos=[4],
            teacher="auto",
        )
    ]
    # the probe's cells are the grid's, the activation aside (BCO's random phase included)
    monkeypatch.setattr(
        activation_probe, "_run_all", lambda cells, out, workers: seen.extend(cells)
    )
    activation_probe.main(
        [
            "--envs",
            "Pendulum-v1",
            "--algos",
            "sail,bco",
            "--seeds",
            "3",
            "--first-seed",
            "1",
            "--demos",
            "4",
            "--out",
            str(tmp_path / "a.jsonl"),
        ]
    )
    expected = [activation_probe.with_activation(c, "Tanh") for c in grid if c.seed >= 1]
    assert seen == expected
    bco = [c for c in seen if c.algo == "bco"]
    assert bco and all(dict(c.kwargs)["n_random_steps"] == c.timesteps for c in bco)


def test_pixel_probe_crops_the_render_and_keeps_the_state_teacher() -> None:
    from benchmarks import pixel_probe

    env = pixel_probe.make_env({"crop": [160, 320], "size": [40, 150], "frame_skip": 4})
    assert env.observation_space.shape == (40, 150, 4)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (40, 150, 4) and obs.dtype == np.uint8
    # the cart's dark pixels are in the crop (the pole and cart span rows 167-315 of 400)
    assert obs[..., -1].min() < 64
    env.close()
    pairs = pixel_probe.teacher_pairs({"crop": [160, 320], "size": [40, 150]}, 1, seed=0)
    # the privileged teacher still reads the hidden state: 500 steps = 250 decisions
    assert pairs["obs"].shape == (250, 4, 40, 150) and set(pairs["acts"]) == {0, 1}
    assert pairs["states"].shape == (250, 4) and np.abs(pairs["states"][:, 2]).max() < 0.21
    with pytest.raises(ValueError, match="unknown settings with crop: \\['colour'\\]"):
        pixel_probe.make_env({"crop": [160, 320], "colour": True})


def test_pixel_probe_records_idm_and_bc_probes_and_resumes(tmp_path) -> None:
    from benchmarks import pixel_probe

    out = tmp_path / "probe.jsonl"
    argv = ["--lrs", "1e-3", "--steps", "20", "--random", "300", "--trajectories", "1"]
    argv += ["--episodes", "1", "--designs", "siamese,early,diff,kp-std"]
    argv += ["--bc-designs", "nature-cnn,diff,kp-std,state", "--out", str(out)]
    pixel_probe.main(argv)
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [(r["probe"], r["design"]) for r in records] == [
        ("idm", "siamese"),
        ("idm", "early"),
        ("idm", "diff"),
        ("idm", "kp-std"),
        ("bc", "nature-cnn"),
        ("bc", "diff"),
        ("bc", "kp-std"),
        ("bc", "state"),
    ]
    for r in records:
        assert 0.0 <= r["test_acc"] <= 1.0 and r["versions"]["torch"]
    assert records[0]["n_train"] == 300 and records[0]["n_test"] == 60
    assert records[4]["n_train"] == 250 and records[4]["return_mean"] > 0
    table = out.with_suffix(".md").read_text()
    assert table.count("| idm |") == 4 and table.count("| bc |") == 4
    pixel_probe.main(argv)  # every probe is recorded: nothing runs again
    assert len(out.read_text().splitlines()) == 8


def test_pixel_probe_keypoints_are_the_soft_argmax_of_each_map() -> None:
    import torch as th

    from benchmarks import pixel_probe

    maps = th.zeros(2, 3, 5, 9)
    maps[0, 0, 0, 0] = maps[0, 1, 4, 8] = maps[0, 2, 2, 4] = 50.0  # one sharp peak per map
    maps[1, :, 1, 6] = 50.0
    points = pixel_probe.spatial_soft_argmax(maps)
    assert points.shape == (2, 3, 2)
    expected = [[[-1.0, -1.0], [1.0, 1.0], [0.0, 0.0]], [[0.5, -0.5]] * 3]  # (x, y)
    np.testing.assert_allclose(points.numpy(), expected, atol=1e-6)
    # a flat map's expectation is the centre; the encoder keeps frames apart (4 x 8 x 2)
    flat = pixel_probe.spatial_soft_argmax(th.zeros(1, 1, 4, 4))
    np.testing.assert_allclose(flat.numpy(), 0.0, atol=1e-6)
    th.manual_seed(0)
    frames = th.full((2, 4, 64, 64), 255, dtype=th.uint8)  # white, as CartPole's render
    frames[0, :, 30:36, 8:14] = frames[1, :, 30:36, 50:56] = 0  # a dark square, left / right
    for standardise in (False, True):
        encoder = pixel_probe.SpatialSoftmaxEncoder(4, standardise=standardise)
        out = encoder(frames)
        assert out.shape == (2, encoder.features_dim) == (2, 4 * pixel_probe.KEYPOINTS * 2)
        assert float(out.abs().max()) <= 1.0
    # standardised, a fresh encoder's keypoints follow the square (raw, they barely move)
    assert float((out[1] - out[0]).abs().max()) > 0.1


class _Forward:
    """A policy that always walks forward (MiniGrid action 2 of PixelMiniGrid's three)."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.array([2]), state


def test_minigrid_probe_teacher_data_are_the_harness_demonstrations() -> None:
    from benchmarks import minigrid_probe
    from sail_sb3.demos import collect_trajectories
    from sail_sb3.teachers import load_teacher

    env_id = minigrid_probe.ENV_ID
    data = minigrid_probe.teacher_data(env_id, 5)
    trajectories = collect_trajectories(load_teacher(env_id, kind="scripted"), env_id, 5, seed=0)
    actions = np.concatenate([np.asarray(t.acts).reshape(-1) for t in trajectories])
    np.testing.assert_array_equal(data["actions"], actions)
    np.testing.assert_array_equal(data["obs"][0], trajectories[0].obs[0])
    # Empty-6x6: a 4x4 interior less the goal's cell, 4 directions each
    assert data["free_states"] == 60 and 0 < len(set(data["states"])) <= 60


def test_minigrid_probe_finds_a_policy_stuck_against_a_wall(tmp_path) -> None:
    from benchmarks import minigrid_probe

    episodes = minigrid_probe.trace_episodes(_Forward(), minigrid_probe.ENV_ID, 6)
    failed = [e for e in episodes if e["return"] <= 0.0]
    assert failed and all(e["stuck"] and e["policy_action"] == 2 for e in failed)
    # facing a wall, the shortest-path teacher turns: it never walks into it
    assert all(e["teacher_action"] in (0, 1) for e in failed)
    assert all(e["return"] > 0 and not e["stuck"] for e in episodes if e not in failed)

    out = tmp_path / "probe.jsonl"
    argv = ["--seeds", "0,1", "--demos", "3", "--episodes", "4", "--out", str(out)]
    calls = []

    def train(algo, env_id, seed, n_demos, timesteps, kwargs):
        calls.append(seed)
        return _Forward()

    minigrid_probe.main(argv, train=train)
    minigrid_probe.main(argv, train=train)  # resumable: both seeds are recorded
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert calls == [0, 1] and [r["seed"] for r in records] == [0, 1]
    analysis = records[0]["analysis"]
    assert analysis["label_accuracy"] is None  # no inverse model
    assert (
        analysis["failed"]
        == analysis["stuck"]
        == sum(s["episodes"] for s in analysis["stuck_states"])
    )
    assert (
        "| PixelMiniGrid-Empty-6x6-v0 | sail | default | 0 | 50000 |"
        in out.with_suffix(".md").read_text()
    )


def test_bc_budget_cells_are_the_profiles_bc_cells_with_another_n_batches() -> None:
    from benchmarks.bc_budget import bc_cells

    base = run.build_cells(
        run.PROFILES["continuous"],
        algos=["bc"],
        envs=["Pendulum-v1"],
        seeds=2,
        demos=None,
        teacher="auto",
    )
    cells = bc_cells("continuous", n_batches=3000, envs=["Pendulum-v1"], seeds=2, demos=None)
    assert len(cells) == len(base) == 4  # 4 and 25 trajectories, 2 seeds
    for c, b in zip(cells, base, strict=True):
        assert c.variant == "3k-batches" and c.key != b.key
        assert dict(c.kwargs) == {**dict(b.kwargs), "n_batches": 3000}
        assert (c.env, c.seed, c.n_demos, c.teacher, c.eval_episodes) == (
            b.env,
            b.seed,
            b.n_demos,
            b.teacher,
            b.eval_episodes,
        )
    assert dict(base[0].kwargs)["n_batches"] != 3000
    with pytest.raises(ValueError, match="n_batches must be > 0"):
        bc_cells("continuous", n_batches=0, envs=None, seeds=1, demos=None)
