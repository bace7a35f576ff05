"""The ablation benchmark (``benchmarks.ablation``) and its statistics (``benchmarks.stats``).

The smoke profile runs end to end in-process (CartPole, 2 seeds, tiny budgets, 10 evaluation
episodes: ~30 s on one core); the statistics are checked against hand-computed values and
scipy; the report against synthetic records (aggregates, diagnostics) without training.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from benchmarks import ablation, stats
from benchmarks.harness import RESULTS_DIR, load_records
from benchmarks.run import CONTINUOUS_LFO, N_ACTIONS

pytest.importorskip("rliable")

#: A subset of the default variants that still has every kind of cell: SAIL at both budgets
#: and both trajectory counts, a one-switch ablation, IUPE and BCO.
SMOKE_VARIANTS = "full,no-filter,loop-only,iupe,bco"


def _smoke_argv(out: Path, *extra: str) -> list[str]:
    return ["--profile", "smoke", "--out", str(out), "--workers", "1", *extra]


@pytest.fixture(scope="module")
def smoke(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ablation") / "ablation.jsonl"
    assert ablation.main(_smoke_argv(out, "--variants", SMOKE_VARIANTS)) == 0
    return out


def _smoke_cells() -> list:
    profile = ablation.PROFILES_ABLATION["smoke"]
    return ablation.build_cells(
        profile,
        ablation.parse_variants(SMOKE_VARIANTS),
        ["CartPole-v1"],
        seeds=profile.seeds,
    )


# --------------------------------------------------------------------------- end to end


def test_smoke_profile_writes_one_record_per_cell(smoke) -> None:
    records = load_records(smoke)
    cells = _smoke_cells()
    assert sorted(r["key"] for r in records) == sorted(c.key for c in cells)
    assert len(cells) == 2 * (4 + 1 + 4 + 1 + 1)  # seeds x (full, no-filter, loop, iupe, bco)
    for r in records:
        assert np.isfinite(r["p"]) and r["eval_episodes"] == 10
        assert r["variant"].startswith("ablation-")
        assert r["code"]["commit"]  # the harness stamps the commit; reuse depends on it
    loop = [r for r in records if r["variant"] == "ablation-loop-only"]
    assert {(r["n_demos"], r["timesteps"]) for r in loop} == {
        (5, 2000),
        (1, 2000),
        (5, 3000),
        (1, 3000),
    }
    assert all(
        r["kwargs"]["generator_loss"] is False
        and r["kwargs"]["adversarial_loss"] is False
        and r["kwargs"]["discriminator_filter"] is False
        for r in loop
    )
    bco = [r for r in records if r["algo"] == "bco"]
    assert {r["timesteps"] for r in bco} == {2 * 500}  # |A| x 500 on CartPole
    assert all(r["kwargs"]["n_random_steps"] == r["timesteps"] for r in bco)


def test_rerun_resumes_without_duplicates(smoke) -> None:
    lines = smoke.read_text().splitlines()
    assert ablation.main(_smoke_argv(smoke, "--variants", SMOKE_VARIANTS)) == 0
    assert smoke.read_text().splitlines() == lines  # nothing ran, nothing appended
    # one record lost (an interrupted run): only that cell runs again
    smoke.write_text("\n".join(lines[:-1]) + "\n")
    assert ablation.main(_smoke_argv(smoke, "--variants", SMOKE_VARIANTS)) == 0
    keys = [r["key"] for r in load_records(smoke)]
    assert len(keys) == len(set(keys)) == len(lines)
    assert json.loads(lines[-1])["key"] in keys


def test_records_without_a_code_commit_are_not_reused(smoke, tmp_path) -> None:
    records = load_records(smoke)
    old = next(r for r in records if r["algo"] == "bco" and r["seed"] == 0)
    out = tmp_path / "ablation.jsonl"
    out.write_text(json.dumps({k: v for k, v in old.items() if k != "code"}) + "\n")
    assert ablation.main(_smoke_argv(out, "--variants", "bco", "--seeds", "1")) == 0
    fresh = load_records(out)
    assert [r["key"] for r in fresh] == [old["key"]] and fresh[0]["code"]["commit"]
    stale = load_records(ablation.stale_path(out))
    assert [r["key"] for r in stale] == [old["key"]] and "code" not in stale[0]


def test_a_record_made_with_other_settings_is_run_again(smoke, tmp_path) -> None:
    records = load_records(smoke)
    old = next(r for r in records if r["algo"] == "bco" and r["seed"] == 0)
    out = tmp_path / "ablation.jsonl"
    # the same key, made when the variant had other arguments (a changed ablation table)
    other = {**old, "kwargs": {**old["kwargs"], "policy_gradient_steps": 7}}
    out.write_text(json.dumps(other) + "\n")
    assert ablation.main(_smoke_argv(out, "--variants", "bco", "--seeds", "1")) == 0
    fresh = load_records(out)
    assert [r["key"] for r in fresh] == [old["key"]] and fresh[0]["kwargs"] == old["kwargs"]
    assert load_records(ablation.stale_path(out)) == [other]


def test_report_renders_the_expected_rows(smoke, tmp_path) -> None:
    md = tmp_path / "ablation.md"
    argv = _smoke_argv(smoke, "--report", "--md", str(md), "--reps", "100", "--seeds", "3")
    assert ablation.main(argv) == 0
    text = md.read_text()
    assert "python -m benchmarks.ablation --profile smoke" in text  # the command
    assert "seeds per cell: 2 (target 3" in text
    for heading in (
        "## Paper budget, 5 teacher trajectories",
        "## Paper budget, 1 teacher trajectory",
        "## Converged budget, 5 teacher trajectories",
        "## Converged budget, 1 teacher trajectory",
    ):
        assert heading in text
    paper5 = text.split("## Paper budget, 5")[1].split("## ")[0]
    for label in ("full SAIL", "no D filter", "loop only", "IUPE (hand-written goals)", "BCO"):
        assert f"| CartPole-v1 | {label}" in paper5
    assert "| 2 † |" in text  # fewer seeds than the target are marked
    assert "Intel" in text or "cpu:" in text  # hardware from the records
    assert "Diagnostics per iteration" not in text  # no record has diagnostics
    pytest.importorskip("matplotlib")
    pngs = sorted(p.name for p in tmp_path.glob("ablation_intervals_*.png"))
    assert pngs == [
        "ablation_intervals_converged_1.png",
        "ablation_intervals_converged_5.png",
        "ablation_intervals_paper_1.png",
        "ablation_intervals_paper_5.png",
    ]
    assert all(f"]({name})" in text for name in pngs)


# --------------------------------------------------------------------------- statistics


def test_iqm_is_the_25_percent_trimmed_mean() -> None:
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 100.0])
    assert stats.iqm(x) == pytest.approx(scipy.stats.trim_mean(x, 0.25))
    assert stats.iqm(x) == pytest.approx(np.mean([2, 3, 4, 5, 6, 7]))  # 2 cut at each end
    assert stats.iqm([1.0, 2.0, 3.0, 4.0]) == pytest.approx(2.5)  # the middle two


def test_summary_of_known_scores() -> None:
    x = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    s = stats.summarize(x, reps=500)
    assert s.n == 10
    assert s.mean == pytest.approx(0.55)
    assert s.std == pytest.approx(np.std(x, ddof=1))
    assert s.iqm == pytest.approx(np.mean(x[2:8]))
    for point, (low, high) in ((s.mean, s.mean_ci), (s.iqm, s.iqm_ci)):
        assert 0.1 <= low < point < high <= 1.0
    assert stats.summarize(x, reps=500) == s  # seeded: the same CIs every time
    const = stats.summarize([0.5, 0.5, 0.5], reps=100)
    assert const.mean_ci == const.iqm_ci == (0.5, 0.5) and const.std == 0.0
    one = stats.summarize([0.7], reps=100)
    assert one.mean == 0.7 and np.isnan(one.std)
    with pytest.raises(ValueError):
        stats.summarize([0.1, float("nan")])


def test_probability_of_improvement_against_hand_counts() -> None:
    # pairs (x, y) with x > y: 1>0, 2>0, 3>0, 3>2, 3>2.5; one tie (2, 2) counts half: 5.5 / 9
    poi = stats.improvement([1.0, 2.0, 3.0], [0.0, 2.0, 2.5], reps=300)
    assert poi.p == pytest.approx(5.5 / 9)
    assert 0.0 <= poi.ci[0] <= poi.p <= poi.ci[1] <= 1.0
    assert (poi.n_x, poi.n_y) == (3, 3)
    assert stats.improvement([0.9, 0.8], [0.1, 0.2, 0.3], reps=100).p == 1.0
    assert stats.improvement([0.1, 0.2], [0.9, 0.8], reps=100).p == 0.0
    assert stats.improvement([0.5, 0.5], [0.5, 0.5], reps=100).p == 0.5
    # two tasks: the mean of the per-task probabilities, 4/4 and (one tie, 1 vs 1) 0.5/4
    x = np.array([[1.0, 0.0], [2.0, 1.0]])
    y = np.array([[0.0, 1.0], [0.5, 2.0]])
    assert stats.improvement(x, y, reps=100).p == pytest.approx((1.0 + 0.125) / 2)


def test_aggregate_over_envs_uses_the_common_seeds() -> None:
    scores = {"a": {0: 0.1, 1: 0.2, 2: 0.9}, "b": {0: 0.4, 1: 0.6, 3: 1.0}}
    seeds, matrix = stats.aligned(scores)
    assert seeds == [0, 1]
    np.testing.assert_array_equal(matrix, [[0.1, 0.4], [0.2, 0.6]])
    agg = stats.aggregate(scores, reps=200)
    assert agg.n == 2
    assert agg.mean == pytest.approx(np.mean([0.1, 0.4, 0.2, 0.6]))
    assert agg.iqm == pytest.approx(scipy.stats.trim_mean([0.1, 0.4, 0.2, 0.6], 0.25))
    with pytest.raises(ValueError):
        stats.aggregate({"a": {0: 1.0}, "b": {1: 1.0}})


# --------------------------------------------------------------------------- the grid


def test_variant_table_switches() -> None:
    v = ablation.VARIANTS_BY_NAME
    assert len(v) == len(ablation.VARIANTS)  # names are unique
    assert dict(v["full"].kwargs) == {}
    assert dict(v["loop-only"].kwargs) == {
        "generator_loss": False,
        "adversarial_loss": False,
        "discriminator_filter": False,
    }
    assert dict(v["no-filter"].kwargs) == {"discriminator_filter": False}
    assert dict(v["no-adversarial"].kwargs) == {"adversarial_loss": False}
    assert dict(v["no-generator"].kwargs) == {"generator_loss": False}
    assert (v["iupe"].algo, v["bco"].algo) == ("iupe", "bco")
    assert dict(v["soft-filter"].kwargs) == {"filter_weighting": "soft"}
    assert dict(v["real-d"].kwargs) == {"discriminator_input": "real"}
    assert dict(v["mgail-k5"].kwargs) == {"imagination_horizon": 5}
    assert dict(v["paper"].kwargs) == {"preset": "paper"}
    defaults = [x.name for x in ablation.parse_variants(None)]
    assert defaults == [
        "full",
        "no-filter",
        "no-adversarial",
        "no-generator",
        "loop-only",
        "iupe",
        "bco",
    ]
    assert {x.name for x in ablation.VARIANTS if x.converged} == {"full", "loop-only"}
    assert all(x.one_demo for x in ablation.VARIANTS if x.redesign)
    with pytest.raises(ValueError, match="unknown variant"):
        ablation.parse_variants("full,nope")
    with pytest.raises(dataclasses.FrozenInstanceError):
        v["full"].name = "x"  # type: ignore[misc]


def test_default_grid_shape_and_keys() -> None:
    profile = ablation.PROFILES_ABLATION["paper"]
    cells = ablation.build_cells(
        profile, ablation.parse_variants(None), list(profile.envs), seeds=10, teacher="trained"
    )
    assert len(cells) == 4 * 13 * 10  # 9 paper-budget + 4 converged configurations per env
    keys = {c.key for c in cells}
    assert len(keys) == len(cells)
    results = RESULTS_DIR
    other = {
        r["key"]
        for p in results.glob("*.jsonl")
        if p.name != "ablation.jsonl"
        for r in load_records(p)
        if "key" in r
    }
    assert not keys & other  # never the key of another grid's record
    steps = {(c.variant, c.env, c.n_demos): set() for c in cells}
    for c in cells:
        steps[(c.variant, c.env, c.n_demos)].add(c.timesteps)
    assert steps[("ablation-full", "LunarLander", 1)] == {60_000, 200_000}
    assert steps[("ablation-loop-only", "CartPole-v1", 25)] == {30_000, 100_000}
    assert steps[("ablation-no-filter", "LunarLander", 25)] == {60_000}
    assert steps[("ablation-bco", "Acrobot-v1", 25)] == {N_ACTIONS["Acrobot-v1"] * 5000}
    assert ("ablation-no-filter", "CartPole-v1", 1) not in steps  # 1 trajectory: full/loop only
    assert {c.seed for c in cells} == set(range(10)) and cells[0].seed == 0
    assert {c.eval_episodes for c in cells} == {100}


def test_diagnostics_and_continuous_kwargs() -> None:
    profile = ablation.PROFILES_ABLATION["paper"]
    variants = ablation.parse_variants("full,bco")
    cells = ablation.build_cells(
        profile, variants, ["Pendulum-v1"], seeds=1, teacher="trained", diagnostics=True
    )
    sail = [c for c in cells if c.algo == "sail"]
    bco = [c for c in cells if c.algo == "bco"]
    assert {c.variant for c in sail} == {"ablation-full+diag"}
    assert all(dict(c.kwargs)["diagnostics"] is True for c in sail)
    assert {c.variant for c in bco} == {"ablation-bco"} and "diagnostics" not in dict(bco[0].kwargs)
    for c in cells:
        for k, value in CONTINUOUS_LFO.items():
            assert dict(c.kwargs)[k] == value
    assert {c.timesteps for c in sail} == {100_000, 200_000}
    assert ablation.parse_envs("continuous,CartPole-v1", profile)[-1] == "CartPole-v1"
    assert len(ablation.parse_envs("all", profile)) == 8


def test_dry_run_lists_cells_and_estimates(capsys, tmp_path) -> None:
    out = tmp_path / "ablation.jsonl"
    assert (
        ablation.main(["--dry-run", "--out", str(out), "--workers", "2", "--teacher", "trained"])
        == 0
    )
    text = capsys.readouterr().out
    assert "sail|ablation-full|LunarLander|trained|1|200000|9" in text
    assert f"520 cells -> {out}" in text
    assert "| LunarLander | paper | 90 |" in text and "| LunarLander | converged | 40 |" in text
    assert "core-seconds in all" in text and "on 2 worker(s)" in text
    assert not out.exists()  # nothing ran
    # no matching record: the documented per-step constant
    seconds, source = ablation.estimate(
        ablation.build_cells(
            ablation.PROFILES_ABLATION["smoke"],
            ablation.parse_variants("full"),
            ["CartPole-v1"],
            seeds=1,
        )[0],
        {},
    )
    assert source == "constant" and seconds == pytest.approx(
        2000 * ablation.SECONDS_PER_STEP["sail"]
    )


# --------------------------------------------------------------------------- report, synthetic


def _record(env: str, variant: str, seed: int, p: float, **extra) -> dict:
    algo = {"iupe": "iupe", "bco": "bco"}.get(variant.split("+")[0], "sail")
    steps = {"CartPole-v1": 30_000, "Acrobot-v1": 30_000}[env]
    return {
        "key": f"{algo}|ablation-{variant}|{env}|trained|25|{steps}|{seed}",
        "algo": algo,
        "variant": f"ablation-{variant}",
        "env": env,
        "seed": seed,
        "n_demos": 25,
        "timesteps": steps,
        "p": p,
        "code": {"commit": "abc1234def", "dirty": False},
        "versions": {"cpu": "Test CPU", "torch": "0"},
        **extra,
    }


def test_report_aggregates_and_improvement_from_synthetic_records(tmp_path) -> None:
    records = [
        _record(env, variant, seed, p)
        for env in ("CartPole-v1", "Acrobot-v1")
        for variant, ps in (("full", [0.9, 0.8, 0.7]), ("no-filter", [0.1, 0.2, 0.3]))
        for seed, p in enumerate(ps)
    ]
    md = tmp_path / "ablation.md"
    text = ablation.render_report(
        records, ablation.PROFILES_ABLATION["paper"], md, command="x", reps=100
    )
    row = next(
        line for line in text.splitlines() if line.startswith("| Acrobot-v1 | no D filter |")
    )
    cols = [c.strip() for c in row.split("|")]
    assert cols[4] == "3 †" and cols[5] == "0.200 ± 0.100" and cols[7] == "0.200"
    assert cols[9] == "1.000"  # P(full > no filter): every pair
    agg = next(
        line
        for line in text.splitlines()
        if line.startswith("| no D filter | CartPole-v1, Acrobot-v1")
    )
    assert "| 1.000 |" in agg
    assert "Test CPU" in text and "`abc1234def` (12 records)" in text
    assert "Diagnostics per iteration" not in text


def test_report_diagnostics_section_when_present(tmp_path) -> None:
    def history(kept: float) -> list[dict]:
        return [
            {
                "iteration": i + 1,
                "timesteps": 1000.0 * (i + 1),
                "filter_kept_fraction": kept,
                "disc_heldout_teacher_acc": 0.6,
                "grad_norm_bc": 2.0,
                "grad_norm_generator": 1.0,
                "grad_norm_adversarial": 0.5,
                "g_error_teacher": 0.1,
                "g_error_student": 0.3,
            }
            for i in range(5)
        ]

    records = [
        _record("CartPole-v1", "full+diag", s, 0.9, train_history=history(k))
        for s, k in enumerate([0.2, 0.4])
    ]
    md = tmp_path / "ablation.md"
    text = ablation.render_report(
        records, ablation.PROFILES_ABLATION["paper"], md, command="x", reps=50
    )
    assert "## Diagnostics per iteration" in text
    row = next(
        line
        for line in text.splitlines()
        if line.startswith("| CartPole-v1 | 25 | paper | full SAIL (diagnostics) | 1 | 1,000 |")
    )
    # kept fraction mean 0.3, D acc 0.6, ratios 0.5 and 0.25, G errors 0.1 / 0.3
    assert row.endswith("| 0.300 | 0.600 | 0.500 | 0.250 | 0.100 | 0.300 |")
    pytest.importorskip("matplotlib")
    assert (tmp_path / "ablation_diagnostics_CartPole-v1.png").stat().st_size > 1000
