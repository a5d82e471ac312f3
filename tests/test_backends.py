"""The backend registry, the one contract every backend returns, and exactness on the user's
coordinates (issue 12: registry and contract; issue 13 item 2: the cgal backend triangulates
the input itself, not a rounded transform of it)."""

from __future__ import annotations

import dataclasses
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from alphashape3d_plugins import AlphaSpectrum
from alphashape3d_plugins.backends import (
    BACKENDS,
    REGISTRY,
    ContractError,
    SpectrumTables,
    available,
    is_exact,
    kernel_available,
    resolve,
)
from alphashape3d_plugins.backends.scipy import build as scipy_build

ROOT = Path(__file__).resolve().parents[1]
needs_kernel = pytest.mark.skipif(not kernel_available(), reason="compiled kernel not built")


def _tables(n: int = 40, seed: int = 0) -> tuple[SpectrumTables, int]:
    pts = np.random.default_rng(seed).random((n, 3))
    return scipy_build(pts)[0], n


# ---------------------------------------------------------------------- registry
def test_registry_names_and_resolve() -> None:
    assert BACKENDS[0] == "auto" and set(BACKENDS[1:]) == set(REGISTRY)
    assert "scipy" in available()
    assert resolve("scipy").name == "scipy" and not resolve("scipy").exact
    assert resolve("auto").name == available()[0]
    assert is_exact("given") is False
    for bad in ("qhull", "", None, 3, "CGAL"):
        with pytest.raises(ValueError, match="backend must be one of"):
            resolve(bad)  # type: ignore[arg-type]


@needs_kernel
def test_cgal_spec() -> None:
    spec = resolve("cgal")
    assert spec.exact and "locate" in spec.capabilities and is_exact("cgal")
    assert resolve("auto") is spec
    assert spec.memory(10**6) > REGISTRY["cgal"].memory(10**5)


def test_no_backend_name_branches_outside_the_registry() -> None:
    """``backend == "cgal"`` (or ``!= "scipy"``...) is decided in backends/ only."""
    # any comparison with a backend's name: ``backend == "cgal"``, ``getattr(s, "backend",
    # None) == "cgal"``, ``"scipy" != name``...
    pattern = re.compile(r"""[!=]=\s*["'](cgal|scipy)["']|["'](cgal|scipy)["']\s*[!=]=""")
    offenders = []
    for path in (ROOT / "alphashape3d_plugins").rglob("*.py"):
        if "backends" in path.parts or path.name == "cli.py":  # cli: the --backend flag
            continue
        for no, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.name}:{no}: {line.strip()}")
    assert not offenders, offenders


# ---------------------------------------------------------------------- the contract
def test_contract_accepts_both_backends(backend: str) -> None:
    pts = np.random.default_rng(1).random((300, 3))
    tables, info = REGISTRY[backend].build(pts)
    assert isinstance(tables, SpectrumTables) and info["backend"] == backend
    assert set(tables.as_dict()) == {f.name for f in dataclasses.fields(SpectrumTables)}


@pytest.mark.parametrize("field, value, message", [
    ("tetra_rho", lambda t: t.tetra_rho.astype(np.float32), "expected float64"),
    ("tetra_vertices", lambda t: t.tetra_vertices[:, :3], "expected shape"),
    ("triangle_vertices", lambda t: t.triangle_vertices + 1000, "indices outside"),
    ("edge_vertices", lambda t: t.edge_vertices - 1, "indices outside"),
    ("tetra_volume", lambda t: -t.tetra_volume, "negative"),
    ("tetra_neighbors", lambda t: np.full_like(t.tetra_neighbors, -2), "indices outside"),
    ("triangle_rho", lambda t: t.triangle_mu * 2 + 1, "rho <= mu <= Mu"),
    ("edge_Mu", lambda t: t.edge_mu * 0.5 - 1, "rho <= mu <= Mu"),
    ("tetra_rho", lambda t: np.full_like(t.tetra_rho, np.nan), "NaN"),
    ("triangle_rho", lambda t: np.where(np.arange(len(t.triangle_rho)) == 3, np.nan,
                                        t.triangle_rho), "NaN"),
    ("edge_mu", lambda t: np.full_like(t.edge_mu, np.nan), "NaN"),
    ("edge_Mu", lambda t: np.full_like(t.edge_Mu, np.nan), "NaN"),
    ("vertex_on_hull", lambda t: t.vertex_on_hull.astype(np.int64), "expected bool"),
])
def test_contract_refuses_broken_tables(field, value, message) -> None:  # type: ignore[no-untyped-def]
    tables, n = _tables()
    tables.validate(n)
    broken = dataclasses.replace(tables, **{field: value(tables)})
    with pytest.raises(ContractError, match=message):
        broken.validate(n)


def test_contract_from_mapping_names_missing_keys() -> None:
    tables, _ = _tables()
    d = tables.as_dict()
    del d["edge_mu"]
    d["extra"] = np.zeros(1)
    with pytest.raises(ContractError, match="missing \\['edge_mu'\\].*unexpected \\['extra'\\]"):
        SpectrumTables.from_mapping(d)


# ---------------------------------------------------------------------- exactness (cgal)
def _gudhi_tets(points: np.ndarray) -> set[tuple[int, ...]]:
    gudhi = pytest.importorskip("gudhi")
    st = gudhi.AlphaComplex(points=points, precision="exact").create_simplex_tree()
    return {tuple(sorted(s)) for s, _ in st.get_simplices() if len(s) == 4}


def _ours(spec: AlphaSpectrum) -> set[tuple[int, ...]]:
    return {tuple(sorted(t)) for t in spec.tetrahedra.vertices.tolist()}


@needs_kernel
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cgal_triangulates_the_input_on_the_sphere(seed: int) -> None:
    rng = np.random.default_rng(seed)
    s = rng.normal(size=(300, 3))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    exact = _gudhi_tets(s)
    if seed == 0:
        assert len(exact) == 887  # the case (centred points gave 913)
    assert _ours(AlphaSpectrum(s, backend="cgal")) == exact


@needs_kernel
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_cgal_triangulates_rotated_grids_exactly(seed: int) -> None:
    from scipy.spatial.transform import Rotation

    g = np.stack(np.meshgrid(*[np.arange(5.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pts = g @ Rotation.random(random_state=seed).as_matrix().T + [0.0, 3.0, -7.5][seed % 3]
    assert _ours(AlphaSpectrum(pts, backend="cgal")) == _gudhi_tets(pts)


def _exact_volume(points: np.ndarray, tets: list[tuple[int, ...]]) -> Fraction:
    p = [[Fraction(float(x)) for x in row] for row in points]
    total = Fraction(0)
    for t in tets:
        a, b, c, d = (p[i] for i in t)
        u, v, w = ([x - y for x, y in zip(q, a, strict=True)] for q in (b, c, d))
        det = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
               + u[2] * (v[0] * w[1] - v[1] * w[0]))
        total += abs(det) / 6
    return total


@needs_kernel
@pytest.mark.parametrize("far", [1e8, 1e12, -3e11])
def test_cgal_far_point_keeps_the_unit_cloud_exact(far: float) -> None:
    gudhi = pytest.importorskip("gudhi")
    rng = np.random.default_rng(int(abs(far)) % 7)
    pts = np.vstack([rng.random((80, 3)), [[far, far / 3, 0.5]]])
    spec = AlphaSpectrum(pts, backend="cgal")
    st = gudhi.AlphaComplex(points=pts, precision="exact").create_simplex_tree()
    for alpha in (0.3, 0.6):
        exact = [tuple(s) for s, f in st.get_simplices() if len(s) == 4 and f < alpha**2]
        ref = _exact_volume(pts, exact)
        assert ref > 0
        assert abs(spec.at(alpha).volume - float(ref)) <= 1e-12 * float(ref)
