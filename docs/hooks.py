"""mkdocs hooks of the documentation site (registered in ``mkdocs.yml``).

* Benchmark tables: a page line ``<!-- benchmark-tables: GLOB -->`` becomes the content of
  every file matching ``GLOB`` (relative to the repository root, sorted), each under a heading
  named after the file, so the tables the benchmark scripts write are shown verbatim, never
  copied by hand; their own headings are moved below that one (:func:`demote_headings`), so
  the page keeps one title and a whole table of contents. When no file matches (the benchmark
  has not been run in this checkout), a note saying how to produce them is shown instead.
* Benchmark plots: the PNGs of ``benchmarks/results`` are published beside the
  Benchmarks page (see :func:`on_files`).
* Sphinx roles: the package's docstrings are Google style with Sphinx cross-reference roles
  inside (``:class:`X```, ``:func:`~a.b.f```) that Markdown does not know; mkdocstrings renders
  them as ``:class:<code>X</code>``. The role is dropped and, for ``~a.b.f``, only the last
  component kept, the way Sphinx displays it.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

_TABLES = re.compile(r"^<!-- benchmark-tables: (?P<glob>\S+)(?: (?P<how>.*?))? -->$", re.M)
_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const):(?=<code>)")
_TILDE = re.compile(r"<code>~((?:\w+\.)*)(\w+)</code>")


def _tables(match: re.Match[str]) -> str:
    files = sorted(ROOT.glob(match["glob"]))
    if not files:
        how = match["how"] or "run the benchmark"
        return (
            f'!!! note "Not generated in this checkout"\n\n'
            f"    No `{match['glob']}` yet: {how}. This section then shows it verbatim.\n"
        )
    parts = []
    for f in files:
        rel = f.relative_to(ROOT).as_posix()
        parts.append(f"#### `{rel}`\n\n{demote_headings(f.read_text(encoding='utf-8'))}\n")
    return "\n".join(parts)


_HEADING = re.compile(r"^(#{1,6})(\s)")


def demote_headings(text: str, below: int = 4) -> str:
    """``text`` with every Markdown heading (outside code fences) moved below level ``below``,
    so an included file's own ``# Title`` does not become a page title of its own."""
    out, fenced = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
        elif not fenced:
            line = _HEADING.sub(lambda m: "#" * min(6, len(m[1]) + below) + m[2], line)
        out.append(line)
    return "\n".join(out)


def on_page_markdown(markdown: str, **kwargs: Any) -> str:
    """Expand ``benchmark-tables`` markers into snippet includes."""
    return _TABLES.sub(_tables, markdown)


def on_page_content(html: str, **kwargs: Any) -> str:
    """Strip Sphinx roles from the rendered HTML of a page."""
    html = _ROLE.sub("", html)
    return _TILDE.sub(r"<code>\2</code>", html)


def on_files(files: Any, config: Any, **kwargs: Any) -> Any:
    """Publish the benchmark plots next to the Benchmarks page, where the included report's
    relative image links (``![...](p_vs_steps_X.png)``) point."""
    from mkdocs.structure.files import File

    for png in sorted((ROOT / "benchmarks" / "results").glob("*.png")):
        files.append(
            File(png.name, str(png.parent), config["site_dir"], config["use_directory_urls"])
        )
    return files
