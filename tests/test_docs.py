"""Every ```python block of README.md and docs/*.md runs, so the docs stay true.

The blocks of one page run in order in one fresh interpreter (later blocks may use names of
earlier ones), with a temporary working folder. A block that imports an optional library
that is not installed is left out (write such blocks self-contained); a block right after a
``<!-- not-run: why -->`` line is never run (use it only for fragments that cannot run, and
say why). Every ``alphashape3d`` command line in a ```bash / ```console block must parse.
"""

from __future__ import annotations

import importlib.util
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from alphashape3d_plugins import cli

from .helpers import ROOT, subprocess_env

PAGES = [p for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))] if p.exists()]
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```", re.S | re.M)
OPTIONAL = {"open3d": "open3d", "open3d_ext": "open3d", "pymeshlab": "pymeshlab",
            "meshlab_filter": "pymeshlab", "trimesh": "trimesh", "matplotlib": "matplotlib",
            "gudhi": "gudhi", "laspy": "laspy", "pyvista": "pyvista", "dask": "dask",
            "distributed": "distributed"}
IMPORT = re.compile(r"^\s*(?:import|from)\s+([\w]+)", re.M)


NUMPY_SCALAR = re.compile(r"np\.(?:u?int|float|complex|bool|str_)\w*\(")
NOT_RUN = re.compile(r"<!--\s*not-run\b[^>]*-->\s*$")
#: Pages of other issues whose fragments do not run yet: xfail, not silently skipped.
KNOWN_BROKEN: dict[str, str] = {}


def _blocks(page: Path, languages: tuple[str, ...]) -> list[str]:
    text = page.read_text(encoding="utf-8")
    return [m.group(2) for m in FENCE.finditer(text)
            if m.group(1) in languages and not NOT_RUN.search(text[:m.start()])]


def _missing(block: str) -> list[str]:
    needed = {OPTIONAL[m] for m in IMPORT.findall(block) if m in OPTIONAL}
    # plotting functions import matplotlib on use
    if "alphashape3d_plugins.plot" in block or ".plot import" in block:
        needed.add("matplotlib")
    return sorted(m for m in needed if importlib.util.find_spec(m) is None)


@pytest.mark.parametrize("page", [p for p in PAGES if _blocks(p, ("python",))],
                         ids=lambda p: p.name)
def test_python_blocks_run(page: Path, tmp_path: Path) -> None:
    blocks = _blocks(page, ("python",))
    kept = [b for b in blocks if not _missing(b)]
    if not kept:
        pytest.skip(f"{page.name}: every block needs a missing optional library")
    script = "\n\n".join(f"# --- block {i}\n{b}" for i, b in enumerate(kept))
    (tmp_path / "page.py").write_text(script)
    env = subprocess_env(MPLBACKEND="Agg", PYTHONWARNINGS="ignore")
    res = subprocess.run([sys.executable, "page.py"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=240)
    if res.returncode and page.name in KNOWN_BROKEN:
        pytest.xfail(KNOWN_BROKEN[page.name])
    assert res.returncode == 0, f"{page.name}:\n{res.stdout[-2000:]}\n{res.stderr[-4000:]}"
    # what the page prints reads as plain numbers: (2, 2, 0), not (np.int64(2), ...)
    scalars = NUMPY_SCALAR.findall(res.stdout)
    assert not scalars, f"{page.name} prints numpy reprs {scalars[:5]}:\n{res.stdout[-2000:]}"
    if len(kept) < len(blocks):
        pytest.skip(f"{page.name}: ran {len(kept)} of {len(blocks)} blocks (optional "
                    "libraries missing)")


def _command_lines(page: Path) -> list[str]:
    lines = []
    for block in _blocks(page, ("bash", "console", "sh", "shell")):
        for raw in block.replace("\\\n", " ").splitlines():
            line = raw.strip().removeprefix("$ ")
            if line.startswith("alphashape3d "):
                lines.append(line.split(" #")[0].split(" |")[0].split(" >")[0])
    return lines


@pytest.mark.parametrize("page", [p for p in PAGES if _command_lines(p)], ids=lambda p: p.name)
def test_command_lines_parse(page: Path) -> None:
    parser = cli.build_parser()
    for line in _command_lines(page):
        argv = shlex.split(line)[1:]
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:
            if exc.code:
                pytest.fail(f"{page.name}: `{line}` does not parse")
            continue
        assert callable(args.func), line
