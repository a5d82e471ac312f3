"""Run every benchmark (``benchmarks/bench_*.py``) once and keep its output.

    python benchmarks/run.py            # small sizes (n = 1e4), `make bench`
    python benchmarks/run.py --full     # each script's own default sizes (long)
    python benchmarks/run.py core open3d --n 2e4

Each script runs in its own interpreter, one after the other (timings are compared as
ratios within one script's run, never across runs). Its stdout and stderr go to
``benchmarks/results/<name>.txt`` and, when the script takes ``--json``, its measurements to
``benchmarks/results/<name>.json``. A script whose optional library (open3d, pymeshlab, ...)
is not installed is reported as skipped. Exit status 1 when a script failed.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"


def scripts() -> dict[str, Path]:
    """name -> path of every ``bench_<name>.py`` (found, not listed: new ones run too)."""
    return {p.stem.removeprefix("bench_"): p for p in sorted(HERE.glob("bench_*.py"))}


def _help(path: Path, env: dict[str, str]) -> str:
    res = subprocess.run([sys.executable, str(path), "--help"], capture_output=True, text=True,
                         env=env, timeout=120)
    return res.stdout


def run_one(name: str, path: Path, *, n: str | None, timeout: float,
            env: dict[str, str]) -> tuple[str, float]:
    usage = _help(path, env)
    argv = [sys.executable, str(path)]
    if n is not None and "--n" in usage:
        argv += ["--n", n]
    if "--json" in usage:
        argv += ["--json", str(RESULTS / f"{name}.json")]
    start = time.perf_counter()
    try:
        res = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=timeout,
                             cwd=ROOT)
    except subprocess.TimeoutExpired:
        return f"timeout after {timeout:g} s", time.perf_counter() - start
    took = time.perf_counter() - start
    (RESULTS / f"{name}.txt").write_text(f"$ {' '.join(argv[1:])}\n{res.stdout}\n"
                                         f"--- stderr\n{res.stderr}", encoding="utf-8")
    if res.returncode == 0:
        return "ok", took
    last = (res.stderr.strip().splitlines() or ["?"])[-1]
    if "ModuleNotFoundError" in res.stderr or "is not installed" in res.stderr:
        return f"skipped ({last})", took
    return f"FAILED (exit {res.returncode}): {last}", took


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("names", nargs="*", help=f"which benchmarks (default all: "
                    f"{', '.join(scripts())})")
    size = ap.add_mutually_exclusive_group()
    size.add_argument("--n", default="1e4", help="points per measurement (default 1e4)")
    size.add_argument("--full", action="store_true", help="the scripts' own default sizes")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per script")
    args = ap.parse_args(argv)
    known = scripts()
    unknown = [x for x in args.names if x not in known]
    if unknown:
        ap.error(f"unknown benchmark(s) {unknown}; known: {sorted(known)}")
    RESULTS.mkdir(exist_ok=True)
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    env = dict(os.environ, PYTHONPATH=path, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    failed = 0
    for name in args.names or list(known):
        status, took = run_one(name, known[name], n=None if args.full else args.n,
                               timeout=args.timeout, env=env)
        failed += status.startswith(("FAILED", "timeout"))
        print(f"{name:10s} {took:8.1f} s  {status}", flush=True)
    print(f"results in {RESULTS.relative_to(ROOT)}/")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
