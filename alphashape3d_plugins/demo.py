"""The paper's example: two linked solid tori, with the paper's and R's reference numbers.

Lafarge et al. (J. Stat. Softw. 56(4), 2014, section 4) sample two linked solid tori
(R = 2, r = 0.5; the second centred at (2, 0, 0) and rotated pi/3 about x), take the alpha
shapes at alpha 0.3 (two components) and 0.5 (one), and test 50 points on the line
y = -x, z = 0 (Figure 7). ``alphashape3d demo`` (:mod:`alphashape3d_plugins.cli`) runs this;
the functions here give the data and the comparison table to Python users.

Examples
--------
>>> from alphashape3d_plugins import AlphaSpectrum
>>> from alphashape3d_plugins.demo import sample_tori, PAPER
>>> points, what = sample_tori(500, seed=1)
>>> points.shape
(1000, 3)
>>> PAPER["n_components"][0.3]
2
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .rcompat import rtorus

__all__ = ["PAPER", "R_REFERENCE", "DEMO_ALPHAS", "LINE_X", "LINE_N", "TORI_VOLUME",
           "sample_tori", "membership_line", "comparison_lines"]

#: The paper's example (Lafarge et al. 2014, J. Stat. Softw. 56(4)), as the paper reports it.
PAPER: dict[str, Any] = {"volume": {0.3: 14.76, 0.5: 18.22}, "n_components": {0.3: 2, 0.5: 1},
                         "component_sizes": {0.3: [2000, 2000], 0.5: [4000]}}
#: R alphashape3d 1.3.2 on its own sample of the same model (the project's reference points).
R_REFERENCE: dict[str, Any] = {
    "volume": {0.3: 14.680245377293739, 0.5: 18.221165140752987},
    "volume_by_component": {0.3: [7.43325762008721, 7.246987757206518],
                            0.5: [18.22116514075293]},
    "n_components": {0.3: 2, 0.5: 1},
    "component_sizes": {0.3: [2000, 2000], 0.5: [4000]}}
#: The alphas of the paper's example.
DEMO_ALPHAS = (0.3, 0.5)
#: The paper's Figure 7 line: y = -x, z = 0, 50 points with x from -3.5 to 3.5.
LINE_X = (-3.5, 3.5)
LINE_N = 50
#: Volume of the two solid tori themselves (2 x 2 pi^2 R r^2).
TORI_VOLUME = 2 * (2 * math.pi**2 * 2.0 * 0.5**2)


def sample_tori(n: int = 2000, *, seed: int = 1) -> tuple[NDArray[np.float64], str]:
    """The paper's two linked solid tori, ``n`` points each (seeds ``seed`` and ``seed + 1``).

    Returns
    -------
    points : ndarray of float64, shape (2 n, 3)
    description : str
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    t1 = rtorus(n, 0.5, 2.0, seed=int(seed))
    t2 = rtorus(n, 0.5, 2.0, ct=(2.0, 0.0, 0.0), rotx=math.pi / 3, seed=int(seed) + 1)
    return np.vstack([t1, t2]), (f"two linked solid tori (R = 2, r = 0.5; the second centred "
                                 f"at (2, 0, 0), rotated pi/3 about x), {n} points each, "
                                 f"seeds {seed} and {seed + 1}")


def membership_line() -> NDArray[np.float64]:
    """The paper's Figure 7 query points: ``LINE_N`` points on y = -x, z = 0, shape (50, 3)."""
    x = np.linspace(*LINE_X, LINE_N)
    return np.c_[x, -x, np.zeros(LINE_N)]


def _sizes(sizes: Any, limit: int = 6) -> str:
    s = [str(int(x)) for x in sizes]
    return ", ".join(s[:limit]) + (f", ... ({len(s)} in all)" if len(s) > limit else "")


def _vols(vols: Any, limit: int = 6) -> str:
    s = [f"{float(v):.4f}" for v in vols]
    return ", ".join(s[:limit]) + (", ..." if len(s) > limit else "")


def comparison_lines(what: str, n_points: int, backend: str,
                     results: dict[float, dict[str, Any]]) -> list[str]:
    """The demo's text: our numbers beside the paper's and R's.

    Parameters
    ----------
    what : str
        Where the points come from.
    n_points : int
    backend : str
    results : dict
        Per alpha of :data:`DEMO_ALPHAS`: ``volume``, ``n_components``, ``component_sizes``,
        ``volume_by_component``, ``betti``, ``mesh`` (``n_faces``, ``watertight``) and
        ``line_inside`` (bool array of :func:`membership_line`).
    """
    out = ["The paper's example (Lafarge et al., J. Stat. Softw. 56(4), 2014):",
           f"  {what}; {n_points} points, backend {backend}", "",
           f"  {'':34}{'paper':>10}{'R, R sample*':>16}{'ours':>12}"]

    def row(label: str, paper: Any, r: Any, ours: Any) -> None:
        out.append(f"  {label:34}{paper:>10}{r:>16}{ours:>12}")

    for a in DEMO_ALPHAS:
        row(f"volume, alpha {a:g}", f"{PAPER['volume'][a]:.2f}",
            f"{R_REFERENCE['volume'][a]:.4f}", f"{results[a]['volume']:.4f}")
    for a in DEMO_ALPHAS:
        row(f"components, alpha {a:g}", PAPER["n_components"][a],
            R_REFERENCE["n_components"][a], results[a]["n_components"])
    out.append("")
    for a in DEMO_ALPHAS:
        e = results[a]
        out.append(f"  alpha {a:g}: component sizes {_sizes(e['component_sizes'])} "
                   f"(paper: {_sizes(PAPER['component_sizes'][a])}); volume by component "
                   f"{_vols(e['volume_by_component'])} (R on its sample: "
                   f"{_vols(R_REFERENCE['volume_by_component'][a])})")
        b = e["betti"]
        m = e["mesh"]
        out.append(f"    Betti numbers (b0, b1, b2) = ({b[0]}, {b[1]}, {b[2]}): {b[0]} "
                   f"piece(s), {b[1]} tunnel(s), {b[2]} cavit{'y' if b[2] == 1 else 'ies'}; "
                   f"mesh {m['n_faces']} faces, {'closed' if m['watertight'] else 'open'}")
    out.append("")
    out.append(f"  membership of {LINE_N} points on the line y = -x, z = 0, x from {LINE_X[0]} "
               f"to {LINE_X[1]} (the paper's Figure 7; # inside, . outside):")
    for a in DEMO_ALPHAS:
        ins = np.asarray(results[a]["line_inside"], dtype=bool)
        out.append(f"    alpha {a:g}: {''.join(np.where(ins, '#', '.').tolist())}  "
                   f"{int(ins.sum())} inside")
    out.append("")
    out.append("  * R alphashape3d 1.3.2 on its own sample of the same model; other samples "
               f"differ by about 0.1 in volume. The solid tori themselves hold "
               f"{TORI_VOLUME:.3f}.")
    return out
