"""alphashape3d_plugins.choose: relative alpha, spacing, plateaus, suggestions, voxels."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from alphashape3d_plugins import AlphaSpectrum
from alphashape3d_plugins.choose import (
    AlphaRequest,
    alpha_from_diagonal,
    alpha_from_spacing,
    bbox_diagonal,
    median_spacing,
    parse_alpha,
    parse_number,
    plateaus,
    resolve_alpha,
    spectrum_curves,
    spectrum_range,
    suggested_alphas,
    voxel_downsample,
)


def grid(k: int = 5, h: float = 1.0) -> np.ndarray:
    return np.stack(np.meshgrid(*[np.arange(k) * h] * 3), -1).reshape(-1, 3)


# ----------------------------------------------------------------------------- parsing
@settings(max_examples=60, deadline=None)
@given(st.floats(min_value=1e-300, max_value=1e300, allow_nan=False, allow_infinity=False))
def test_parse_alpha_round_trips_every_positive_float(x: float) -> None:
    assert parse_alpha(repr(x)) == AlphaRequest("absolute", x, repr(x))
    assert parse_alpha(f"{x!r}x").kind == "spacing" and parse_alpha(f"{x!r}x").value == x
    assert parse_alpha(f"{x!r}%") == AlphaRequest("percent", x, f"{x!r}%")


@pytest.mark.parametrize("text", ["1_0", "inf", "nan", "-1", "0", "0x", "0%", "-3x", "0x10",
                                  "", "x", "%", "1e400", "1,5", "one", "3 x", "autox"])
def test_parse_alpha_refuses(text: str) -> None:
    with pytest.raises(ValueError, match="alpha must be"):
        parse_alpha(text)


def test_parse_number_names_the_value() -> None:
    with pytest.raises(ValueError, match="voxel size"):
        parse_number("1_0", "voxel size")
    assert parse_alpha(" AUTO ").kind == "auto"


# ----------------------------------------------------------------------------- spacing
@pytest.mark.parametrize("seed", range(4))
def test_median_spacing_is_rigid_invariant_and_scales(seed: int) -> None:
    rng = np.random.default_rng(seed)
    h = float(rng.uniform(0.01, 100))
    g = grid(4, h)
    rot = Rotation.random(random_state=seed).as_matrix()
    moved = g @ rot.T + rng.normal(size=3) * 10
    assert median_spacing(g) == pytest.approx(h, rel=1e-12)
    assert median_spacing(moved) == pytest.approx(h, rel=1e-9)
    assert median_spacing(3 * moved) == pytest.approx(3 * h, rel=1e-9)
    # duplicates are merged: doubling every point does not make the spacing 0
    assert median_spacing(np.vstack([g, g])) == pytest.approx(h, rel=1e-12)


def test_spacing_errors() -> None:
    with pytest.raises(ValueError, match="2 distinct"):
        median_spacing(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="finite"):
        median_spacing([[0, 0, 0], [np.nan, 0, 0]])


def test_diagonal_and_relative_alphas() -> None:
    g = grid(5, 2.0)  # side 8
    assert bbox_diagonal(g) == pytest.approx(8 * math.sqrt(3))
    assert alpha_from_diagonal(g, 1) == pytest.approx(0.08 * math.sqrt(3))
    assert alpha_from_spacing(g, 3) == pytest.approx(6.0)
    a, how = resolve_alpha(parse_alpha("3x"), g)
    assert a == pytest.approx(6.0) and "spacing" in how
    a, how = resolve_alpha(parse_alpha("50%"), g)
    assert a == pytest.approx(4 * math.sqrt(3)) and "diagonal" in how


@pytest.mark.parametrize("text", ["2x", "10%"])
@pytest.mark.parametrize("seed", range(3))
def test_relative_alpha_gives_a_scale_free_shape(text: str, seed: int) -> None:
    """The class behind relative alpha: scaling the cloud scales alpha, same topology."""
    pts = np.random.default_rng(seed).normal(size=(300, 3))
    shapes = []
    for s in (1.0, 1000.0):
        a, _ = resolve_alpha(parse_alpha(text), s * pts)
        shapes.append(AlphaSpectrum(s * pts, backend="scipy").at(a))
    assert shapes[1].alpha == pytest.approx(1000 * shapes[0].alpha, rel=1e-12)
    assert shapes[0].n_components == shapes[1].n_components
    assert shapes[1].volume == pytest.approx(1e9 * shapes[0].volume, rel=1e-9)


def test_auto_is_the_optimal_alpha() -> None:
    pts = np.random.default_rng(1).normal(size=(200, 3))
    spec = AlphaSpectrum(pts, backend="scipy")
    for k in (1, 2):
        a, how = resolve_alpha(parse_alpha("auto"), pts, spectrum=spec, n_components=k)
        assert a == spec.optimal_alpha(k) and "auto" in how
    with pytest.raises(ValueError, match="spectrum"):
        resolve_alpha(parse_alpha("auto"), pts)


# ----------------------------------------------------------------------------- spectrum
@pytest.fixture(scope="module")
def clusters() -> AlphaSpectrum:
    rng = np.random.default_rng(2)
    a = rng.normal(size=(150, 3)) * 0.3
    return AlphaSpectrum(np.vstack([a, a + [20.0, 0, 0]]), backend="scipy")


def test_plateau_of_two_far_clusters(clusters: AlphaSpectrum) -> None:
    curves = spectrum_curves(clusters, samples=300)
    runs = plateaus(curves)
    assert runs and runs[0]["n_components"] == 2
    assert runs[0]["to"] / runs[0]["from"] > 5
    mid = math.sqrt(runs[0]["from"] * runs[0]["to"])
    assert clusters.at(mid).n_components == 2
    assert all(r["log_width"] >= math.log(2) for r in runs)


def test_plateaus_on_hand_made_curves() -> None:
    a = np.geomspace(0.01, 100, 9)
    n = np.array([0, 5, 5, 2, 2, 2, 2, 1, 1])
    runs = plateaus({"alpha": a, "n_components": n})
    assert [r["n_components"] for r in runs] == [2, 5]
    assert plateaus({"alpha": a[:1], "n_components": n[:1]}) == []


def test_range_curves_suggestions(clusters: AlphaSpectrum) -> None:
    lo, hi = spectrum_range(clusters)
    assert 0 < lo < hi
    c = spectrum_curves(clusters, samples=50, alphas=[0.123])
    assert 0.123 in c["alpha"] and len(c["alpha"]) == 51
    assert (np.diff(c["volume"]) >= -1e-12).all() and c["betti"].shape == (51, 3)
    s = suggested_alphas(clusters)
    assert s["optimal_1_component"] == clusters.optimal_alpha(1)
    assert clusters.at(s["convex_hull"] * 1.01).n_components == 1


# ----------------------------------------------------------------------------- voxels
@pytest.mark.parametrize("seed", range(3))
def test_voxel_downsample_one_point_per_voxel(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-3, 7, size=(2000, 3))
    size = float(rng.uniform(0.3, 2.0))
    keep = voxel_downsample(pts, size)
    cells = np.floor((pts - pts.min(0)) / size).astype(np.int64)
    occupied = np.unique(cells, axis=0)
    assert len(keep) == len(occupied)
    assert len(np.unique(cells[keep], axis=0)) == len(keep)  # one per voxel
    # each kept point is the first of its voxel in input order
    _, first = np.unique(cells, axis=0, return_index=True)
    np.testing.assert_array_equal(keep, np.sort(first))
    np.testing.assert_array_equal(voxel_downsample(pts, 1e-9), np.arange(len(pts)))


def test_voxel_errors() -> None:
    for bad in (0, -1, np.nan, np.inf):
        with pytest.raises(ValueError, match="voxel size"):
            voxel_downsample(np.zeros((3, 3)), bad)
    assert len(voxel_downsample(np.empty((0, 3)), 1.0)) == 0
