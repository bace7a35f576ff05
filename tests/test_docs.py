"""The documentation site: its examples run, its build is strict, and it renders in a browser.

* Every ``docs/examples/*.py`` runs (tiny budgets, a few seconds each) and is included by a
  page; examples that need ``imitation`` are skipped on the latest stack.
* The diffs shown in the imitation swap-in guide are the real diffs of the example files.
* ``mkdocs build --strict`` passes (no warnings, broken links or missing references), and the
  built site references nothing on the network (offline theme, no Google fonts).
* Headless Chromium loads the home page, the quick start and the SAIL API page from a local
  static server; the rendered DOM has the expected headings and SAIL's signature, and a
  screenshot of each page is saved under ``artifacts/docs/`` (git-ignored).

The mkdocs tests skip where mkdocs is not installed (the compat stack); the browser test skips
where ``/usr/bin/chromium`` is absent.
"""

from __future__ import annotations

import difflib
import functools
import http.server
import importlib.util
import os
import re
import runpy
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import requires_imitation

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
EXAMPLES = sorted((DOCS / "examples").glob("*.py"))
ARTIFACTS = ROOT / "artifacts" / "docs"
CHROMIUM = Path("/usr/bin/chromium")

#: Examples that import ``imitation`` (installed on the compat stack only).
NEEDS_IMITATION = {
    "algo_gaifo",
    "continuous_imitation",
    "demos_imitation",
    "gaifo_imitation",
    "imitation_bc",
    "imitation_gail",
    "imitation_sail",
}
#: Examples that write tensorboard files (``tensorboard`` is not a core dependency).
NEEDS_TENSORBOARD = {"logging_tensorboard"}
#: Examples that need the ``mujoco`` extra.
NEEDS_MUJOCO = {"continuous_mujoco"}

requires_mkdocs = pytest.mark.skipif(
    importlib.util.find_spec("mkdocs") is None
    or importlib.util.find_spec("mkdocstrings") is None
    or importlib.util.find_spec("material") is None,
    reason="needs the 'docs' extra (mkdocs, mkdocs-material, mkdocstrings), installed on the "
    "latest stack only",
)
requires_tensorboard = pytest.mark.skipif(
    importlib.util.find_spec("tensorboard") is None,
    reason="needs the optional 'tensorboard' package for SB3's tensorboard output",
)
requires_mujoco = pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is None,
    reason="needs the optional 'mujoco' package: pip install \"sail-sb3[mujoco]\"",
)
requires_chromium = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason=f"needs headless Chromium at {CHROMIUM} (Debian: apt-get install chromium)",
)


def _example_params() -> list[Any]:
    params: list[Any] = []
    for path in EXAMPLES:
        marks = []
        if path.stem in NEEDS_IMITATION:
            marks.append(requires_imitation)
        if path.stem in NEEDS_TENSORBOARD:
            marks.append(requires_tensorboard)
        if path.stem in NEEDS_MUJOCO:
            marks.append(requires_mujoco)
        params.append(pytest.param(path, marks=marks, id=path.stem))
    return params


def _pages() -> dict[Path, str]:
    return {p: p.read_text(encoding="utf-8") for p in DOCS.rglob("*.md")}


# --------------------------------------------------------------------------------- examples
def test_examples_exist() -> None:
    assert len(EXAMPLES) >= 10, EXAMPLES
    known = NEEDS_IMITATION | NEEDS_TENSORBOARD | NEEDS_MUJOCO
    assert known <= {p.stem for p in EXAMPLES}, known - {p.stem for p in EXAMPLES}


@pytest.mark.parametrize("path", _example_params())
def test_example_runs(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each example runs to completion in a scratch directory (it writes files there)."""
    text = path.read_text(encoding="utf-8")
    if path.stem not in NEEDS_IMITATION:
        assert "imitation" not in re.findall(r"^(?:from|import) (\w+)", text, re.M), (
            f"{path.name} imports imitation: add it to NEEDS_IMITATION"
        )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [str(path)])
    runpy.run_path(str(path), run_name="__main__")


def test_every_example_is_included_by_a_page() -> None:
    included: set[str] = set()
    for text in _pages().values():
        included |= set(re.findall(r'--8<-- "docs/examples/([\w.]+\.py)"', text))
    assert {p.name for p in EXAMPLES} <= included, {p.name for p in EXAMPLES} - included
    missing = {name for name in included if not (DOCS / "examples" / name).is_file()}
    assert not missing, f"pages include examples that do not exist: {missing}"


def test_examples_state_their_real_budgets() -> None:
    """Examples run with tiny budgets; each says what a real run uses."""
    for path in EXAMPLES:
        text = path.read_text(encoding="utf-8")
        if re.search(r"\b(SAIL|BCO|IUPE|GAIFO|GAIL|bc\.BC)\(", text):
            assert re.search(r"\b[Rr]eal\b", text), path.name


def test_imitation_guide_diffs_match_the_examples() -> None:
    """The ```diff blocks of the swap-in guide are the diffs of the example files."""
    page = (DOCS / "guide" / "imitation.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```diff\n(.*?)\n```", page, re.S)
    assert len(blocks) == 2, "expected a BC -> SAIL and a GAIL -> SAIL diff"
    for block in blocks:
        old, new = re.findall(r"^(?:---|\+\+\+) (\S+)$", block, re.M)
        a = (DOCS / "examples" / old).read_text(encoding="utf-8").splitlines()
        b = (DOCS / "examples" / new).read_text(encoding="utf-8").splitlines()
        expected = "\n".join(difflib.unified_diff(a, b, old, new, n=0, lineterm=""))
        assert block == expected, f"the {old} -> {new} diff in guide/imitation.md is stale"


# ------------------------------------------------------------------------------------ hooks
def _hooks() -> object:
    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_benchmark_tables_hook(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    hooks = _hooks()
    monkeypatch.setattr(hooks, "ROOT", tmp_path)
    marker = "<!-- benchmark-tables: results/*.md run the benchmark -->"
    assert "Not generated" in hooks.on_page_markdown(marker)  # type: ignore[attr-defined]
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "b.md").write_text("| x |\n|---|\n| 1 |\n")
    (tmp_path / "results" / "a.md").write_text("| y |\n|---|\n| 2 |\n")
    (tmp_path / "results" / "c.md").write_text("# Title\n\n## Part\n\n```bash\n# comment\n```\n")
    out = hooks.on_page_markdown(marker)  # type: ignore[attr-defined]
    assert out.index("#### `results/a.md`") < out.index("#### `results/b.md`")
    assert "| 2 |" in out and "| 1 |" in out  # the tables themselves, verbatim
    # an included file's headings go below the file's own heading; code stays as it is
    assert "\n##### Title\n" in out and "\n###### Part\n" in out and "\n# comment\n" in out


def test_sphinx_roles_hook() -> None:
    hooks = _hooks()
    html = "see :class:<code>Trajectory</code> and :func:<code>~a.b.resolve</code>"
    out = hooks.on_page_content(html)  # type: ignore[attr-defined]
    assert out == "see <code>Trajectory</code> and <code>resolve</code>"


# -------------------------------------------------------------------------------- the build
@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site built with ``mkdocs build --strict``."""
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log
    warnings = [line for line in log.splitlines() if re.match(r"\s*(WARNING|ERROR)\b", line)]
    assert not warnings, "\n".join(warnings)
    return out


@requires_mkdocs
def test_mkdocs_build_strict(site: Path) -> None:
    for page in [
        "index.html",
        "installation/index.html",
        "quickstart/index.html",
        "guide/imitation/index.html",
        "algorithms/sail/index.html",
        "benchmarks/index.html",
        "safe-loading/index.html",
        "api/sail/index.html",
    ]:
        assert (site / page).is_file(), page
    assert not (site / "examples").exists(), "examples are included, not published"


@requires_mkdocs
def test_api_reference_documents_every_public_object(site: Path) -> None:
    expected = {
        "api/sail": ["sail_sb3.sail.sail.SAIL", "sail_sb3.sail.sail.SAIL.learn"],
        "api/bco": ["sail_sb3.bco.bco.BCO"],
        "api/iupe": ["sail_sb3.iupe.iupe.IUPE", "sail_sb3.iupe.goals.goal_for"],
        "api/lfo": ["sail_sb3.common.lfo.LfOAlgorithm", "sail_sb3.common.lfo.LfOAlgorithm.load"],
        "api/policies": [
            "sail_sb3.common.policies.LfOPolicy",
            "sail_sb3.common.policies.LfOCnnPolicy",
        ],
        "api/networks": [
            "sail_sb3.common.networks.InverseDynamicsModel",
            "sail_sb3.common.networks.ForwardModel",
            "sail_sb3.common.networks.SequenceDiscriminator",
            "sail_sb3.common.networks.GatedResidualLinear",
        ],
        "api/demos": [
            "sail_sb3.demos.load_demonstrations",
            "sail_sb3.demos.save_demonstrations",
            "sail_sb3.demos.collect_trajectories",
            "sail_sb3.demos.observation_only",
            "sail_sb3.demos.StateDemonstrations",
            "sail_sb3.demos.read_video",
            "sail_sb3.demos.video_demonstrations",
        ],
        "api/teachers": [
            "sail_sb3.teachers.load_teacher",
            "sail_sb3.teachers.scripted.ScriptedTeacher",
            "sail_sb3.teachers.recipes.TeacherConfig",
            "sail_sb3.teachers.trained.ObsNormalizedTeacher",
            "sail_sb3.teachers.trained.load_sb3_teacher",
        ],
        "api/gaifo": [
            "sail_sb3.gaifo.gaifo.GAIfO",
            "sail_sb3.gaifo.rewards.gail_trainer_class",
            "sail_sb3.gaifo.rewards.log_d_reward_net",
        ],
        "api/evaluation": [
            "sail_sb3.evaluation.evaluate",
            "sail_sb3.evaluation.evaluate_performance",
            "sail_sb3.evaluation.performance",
        ],
        "api/compat": ["sail_sb3.common.compat.resolve_env_id"],
        "api/actions": [
            "sail_sb3.common.actions.ActionHead",
            "sail_sb3.common.actions.CategoricalHead",
            "sail_sb3.common.actions.GaussianHead",
            "sail_sb3.common.actions.make_action_head",
        ],
        "api/envs": [
            "sail_sb3.envs.pixels.FrameProcessing",
            "sail_sb3.envs.pixels.PixelObservation",
            "sail_sb3.envs.pixels.StateTeacher",
            "sail_sb3.envs.dot.MovingDotEnv",
            "sail_sb3.envs.minigrid.minigrid_teacher",
            "sail_sb3.common.images.load_for_space",
        ],
    }
    for page, ids in expected.items():
        html = (site / page / "index.html").read_text(encoding="utf-8")
        for ident in ids:
            assert f'id="{ident}"' in html, f"{ident} missing from {page}"
        assert ":class:" not in html and ":func:" not in html, f"Sphinx role left in {page}"


@requires_mkdocs
def test_site_fetches_nothing_from_the_network(site: Path) -> None:
    """Offline theme: no Google fonts, no external scripts or stylesheets."""
    external = re.compile(r"""<(?:script|link|img)\b[^>]*\b(?:src|href)=["']?(?:https?:)?//""")
    for page in site.rglob("*.html"):
        html = page.read_text(encoding="utf-8")
        assert "fonts.googleapis" not in html and "fonts.gstatic" not in html, page
        bad = [m.group(0) for m in external.finditer(html)]
        assert not bad, f"{page}: {bad}"


@requires_mkdocs
def test_pages_include_their_code(site: Path) -> None:
    html = (site / "quickstart" / "index.html").read_text(encoding="utf-8")
    assert "collect_trajectories" in html and "--8&lt;--" not in html and "--8<--" not in html
    html = (site / "guide" / "imitation" / "index.html").read_text(encoding="utf-8")
    assert "bc.BC" in html and "GAIL" in html and "SAIL" in html


# ------------------------------------------------------------------------------ the browser
@pytest.fixture(scope="module")
def server(site: Path) -> Iterator[str]:
    """A static HTTP server on 127.0.0.1 (free port) serving the built site, in a thread."""
    handler = functools.partial(_QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=10)


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002
        pass


def _chromium(url: str, profile: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    args = [
        str(CHROMIUM),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        *extra,
        url,
    ]
    return subprocess.run(args, capture_output=True, text=True, timeout=120, check=False)


PAGES = {
    "home": ("/", ["sail_sb3"], "The SAIL loop"),
    "quickstart": ("/quickstart/", ["Quick start", "What happens", "Command line"], "SAIL.load"),
    "api-sail": ("/api/sail/", ["SAIL"], "generator_on_interactions"),
    "algo-sail": ("/algorithms/sail/", ["SAIL", "Can I use?"], "Multiprocessing"),
}


@requires_mkdocs
@requires_chromium
@pytest.mark.parametrize("name", sorted(PAGES))
def test_browser_renders_page(name: str, server: str, tmp_path: Path) -> None:
    path, headings, marker = PAGES[name]
    url = server + path
    proc = _chromium(url, tmp_path / "dom-profile", "--dump-dom")
    dom = proc.stdout
    assert proc.returncode == 0 and "</html>" in dom, proc.stderr[-2000:]
    rendered = [
        re.sub(r"<[^>]+>|¶", "", h).strip()
        for h in re.findall(r"<h[1-4]\b[^>]*>(.*?)</h[1-4]>", dom, re.S)
    ]
    for heading in headings:
        assert any(heading in h for h in rendered), (heading, rendered)
    text = re.sub(r"<[^>]+>", "", dom)
    assert marker in text
    if name == "algo-sail":  # the support marks are drawn (SVG), not empty emoji boxes
        table = dom[dom.index('id="can-i-use') :]
        table = table[: table.index("</table>")]
        assert table.count("<svg") >= 10 and "❌" not in table, table[:2000]
    if name == "api-sail":
        signature = text
        for part in ["SAIL(", "policy:", "demonstrations:", "generator_action:"]:
            assert part in signature, part
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / f"{name}.png"
    shot.unlink(missing_ok=True)
    proc = _chromium(
        url, tmp_path / "shot-profile", f"--screenshot={shot}", "--window-size=1280,1600"
    )
    assert proc.returncode == 0 and shot.is_file() and shot.stat().st_size > 10_000, proc.stderr[
        -2000:
    ]


@requires_mkdocs
def test_can_i_use_tables_draw_their_marks(site: Path) -> None:
    """The support marks are inline SVG icons: the theme loads no emoji font (font: false), so
    a Unicode ❌ / ✔️ would render as an empty box, and a CDN image would need the network."""
    for name in ("sail", "bco", "iupe", "gaifo"):
        html = (site / "algorithms" / name / "index.html").read_text(encoding="utf-8")
        table = html[html.index('id="can-i-use') :]
        table = table[: table.index("</table>")]
        assert "❌" not in table and "✔" not in table and "✅" not in table, name
        assert table.count("<svg") >= 10, name  # one mark per (space, observation/action)
        assert "cdn.jsdelivr" not in html, name


@requires_mkdocs
def test_benchmarks_page_has_one_title_and_a_whole_table_of_contents(site: Path) -> None:
    html = (site / "benchmarks" / "index.html").read_text(encoding="utf-8")
    assert html.count("<h1") == 1
    for section in ("#teachers", "#results", "#how-to-replicate", "#hardware-and-versions"):
        assert f'href="{section}"' in html, section


@requires_mkdocs
def test_command_line_page_lists_every_command(site: Path) -> None:
    html = (site / "api" / "cli" / "index.html").read_text(encoding="utf-8")
    assert "Commands::" not in html  # an rST literal-block marker, not Markdown
    for command in ("teacher", "collect", "train", "evaluate", "--version"):
        assert f"sail-sb3 {command}" in html, command
