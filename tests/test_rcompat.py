"""``rcompat``: R alphashape3d's calls port by changing syntax only, and give R's numbers.

Checked against R alphashape3d 1.3.2's complete output on the paper's tori (tests/data), the
JSS paper's script and the examples of R's help pages, each ported by syntax only
(``TRUE`` -> ``True``, ``c(...)`` -> ``[...]``, ``$`` -> ``.``, ``a:b`` -> ``range(a, b + 1)``).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from alphashape3d_plugins import AlphaSpectrum
from alphashape3d_plugins.rcompat import (
    Ashape3d,
    Normals,
    ashape3d,
    components_ashape3d,
    inashape3d,
    plot,
    rtorus,
    surfaceNormals,
    volume_ashape3d,
    write_off,
)

from .helpers import row_index

pi = np.pi
RHO_RTOL = 1e-7  # R's determinant formulas lose digits (README of the reference)


@pytest.fixture(scope="module")
def alphashape3d(rref):  # type: ignore[no-untyped-def]
    """The paper's object, on R's own sample: ``ashape3d(x, alpha = c(0.3, 0.5))``."""
    return ashape3d(rref.points, alpha=[0.3, 0.5])


@pytest.fixture(scope="module")
def small() -> Ashape3d:
    x = np.vstack([rtorus(600, 0.5, 2, seed=1), rtorus(600, 0.5, 2, ct=[2, 0, 0], rotx=pi / 3,
                                                       seed=2)])
    return ashape3d(x, alpha=[0.3, 0.5, 5.0], backend="scipy")


# ----------------------------------------------------------------------------- R's numbers
@pytest.mark.parametrize("table, k", [("tetra", 4), ("triang", 3), ("edge", 2)])
def test_tables_are_rs_matrices(alphashape3d, rref, table, k):  # type: ignore[no-untyped-def]
    ours, theirs = getattr(alphashape3d, table), rref[table]
    cols = rref.meta["columns"][table]
    assert alphashape3d.columns[table] == cols
    assert ours.shape == theirs.shape
    idx = row_index(ours[:, :k], theirs[:, :k])          # both 1-based: R's numbers
    assert (idx >= 0).all() and len(np.unique(idx)) == len(idx)
    mine = ours[idx]
    np.testing.assert_array_equal(np.sort(mine[:, :k], axis=1), np.sort(theirs[:, :k], axis=1))
    for j, name in enumerate(cols):
        if name in ("rhoT", "muT", "MuT"):
            np.testing.assert_allclose(mine[:, j], theirs[:, j], rtol=RHO_RTOL, err_msg=name)
        elif j >= k:
            np.testing.assert_array_equal(mine[:, j], theirs[:, j], err_msg=name)


def test_vertex_table_and_fields(alphashape3d, rref):  # type: ignore[no-untyped-def]
    r = rref["vertex"]
    np.testing.assert_array_equal(alphashape3d.vertex[:, [0, 1, 4, 5]], r[:, [0, 1, 4, 5]])
    np.testing.assert_allclose(alphashape3d.vertex[:, 2:4], r[:, 2:4], rtol=RHO_RTOL)
    np.testing.assert_array_equal(alphashape3d.x, rref["x"])
    assert alphashape3d.alpha.tolist() == [0.3, 0.5] and alphashape3d.xpert is None
    fc = alphashape3d.column("triang", "fc:0.5")
    np.testing.assert_array_equal(np.sort(fc), np.sort(r_col(rref, "triang", "fc:0.5")))
    with pytest.raises(ValueError, match="no column 'fc:0.4'"):
        alphashape3d.column("triang", "fc:0.4")


def r_col(rref, table: str, name: str) -> np.ndarray:  # type: ignore[no-untyped-def]
    return rref[table][:, rref.meta["columns"][table].index(name)]


def test_volume_as_r(alphashape3d, rref):  # type: ignore[no-untyped-def]
    per = rref.meta["per_alpha"]
    assert volume_ashape3d(alphashape3d, indexAlpha=1) == pytest.approx(per[0]["volume"],
                                                                         rel=1e-9)
    assert volume_ashape3d(alphashape3d, False, 2) == pytest.approx(per[1]["volume"], rel=1e-9)
    assert isinstance(volume_ashape3d(alphashape3d), float)
    for k in (1, 2):
        got = volume_ashape3d(alphashape3d, indexAlpha=k, byComponents=True)
        np.testing.assert_allclose(got, rref[f"volume_by_component_{k - 1}"], rtol=1e-9)
        # R's positional order: byComponents before indexAlpha
        np.testing.assert_array_equal(volume_ashape3d(alphashape3d, True, k), got)
    every = volume_ashape3d(alphashape3d, indexAlpha="all")           # R: a vector
    assert isinstance(every, np.ndarray) and every.shape == (2,)
    np.testing.assert_allclose(every, [p["volume"] for p in per], rtol=1e-9)
    np.testing.assert_array_equal(volume_ashape3d(alphashape3d, indexAlpha="ALL"), every)
    np.testing.assert_array_equal(volume_ashape3d(alphashape3d, indexAlpha=[2, 1]), every[::-1])
    lists = volume_ashape3d(alphashape3d, byComponents=True, indexAlpha="all")   # R: a list
    assert isinstance(lists, list) and [len(v) for v in lists] == [2, 1]


def test_components_as_r(alphashape3d, rref):  # type: ignore[no-untyped-def]
    for k in (1, 2):
        np.testing.assert_array_equal(components_ashape3d(alphashape3d, indexAlpha=k),
                                      rref[f"components_{k - 1}"])
    comp = components_ashape3d(alphashape3d, indexAlpha="all")
    assert isinstance(comp, list) and len(comp) == 2
    for k, per in enumerate(rref.meta["per_alpha"]):
        np.testing.assert_array_equal(comp[k], rref[f"components_{k}"])
        labels, counts = np.unique(comp[k][comp[k] > 0], return_counts=True)   # R's table(comp)
        assert labels.tolist() == list(range(1, per["n_components"] + 1))
        assert counts.tolist() == per["component_sizes"]


def test_inashape3d_as_r(alphashape3d, rref):  # type: ignore[no-untyped-def]
    q = rref.queries
    for k in (1, 2):
        want = rref[f"inashape_{k - 1}"]
        np.testing.assert_array_equal(inashape3d(alphashape3d, k, q), want)   # positional
        np.testing.assert_array_equal(inashape3d(alphashape3d, indexAlpha=k, points=q), want)
    both = inashape3d(alphashape3d, indexAlpha="all", points=q)
    assert isinstance(both, list)
    np.testing.assert_array_equal(both[1], rref["inashape_1"])
    np.testing.assert_array_equal(inashape3d(alphashape3d, points=q), rref["inashape_0"])


def test_surface_normals_as_r(alphashape3d, rref):  # type: ignore[no-untyped-def]
    r = rref["triang"]
    for k in (1, 2):
        normv = surfaceNormals(alphashape3d, indexAlpha=k)
        assert isinstance(normv, Normals) and normv.figure is None
        ours_rows = np.flatnonzero(alphashape3d.triang[:, 7 + k] == 2)
        r_rows = np.flatnonzero(r[:, 7 + k] == 2)
        assert len(normv.normals) == len(ours_rows) == len(r_rows)
        idx = row_index(alphashape3d.triang[ours_rows, :3], r[r_rows, :3])
        assert (idx >= 0).all()
        np.testing.assert_allclose(normv.normals[idx], rref[f"normals_{k - 1}"], rtol=1e-9,
                                   atol=1e-12)
        np.testing.assert_allclose(normv.centers[idx], rref[f"centers_{k - 1}"], rtol=1e-12,
                                   atol=1e-12)
    many = surfaceNormals(alphashape3d, indexAlpha="all")
    assert isinstance(many, list) and all(isinstance(m, Normals) for m in many)


# ----------------------------------------------------------------------------- ported scripts
def test_the_papers_script_ports_by_syntax(rref, tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    """The JSS paper's code chunks 12-38, R's sample standing in for ``rbind(T1, T2)``."""
    monkeypatch.chdir(tmp_path)
    n = 4000
    T1 = rtorus(n / 2, 0.5, 2)                                    # noqa: N806 (R's names)
    T2 = rtorus(n / 2, 0.5, 2, ct=[2, 0, 0], rotx=pi / 3)         # noqa: N806
    assert T1.shape == T2.shape == (2000, 3)
    x = rref.points
    alphashape3d = ashape3d(x, alpha=[0.3, 0.5])
    assert alphashape3d.tetra.shape[1] == 7 and alphashape3d.triang.shape[1] == 10
    plot(alphashape3d, col=[4, 4, 4], indexAlpha="all")
    plot(alphashape3d, indexAlpha=1, col=[4] * 3)                 # rep(4, 3)
    comp = components_ashape3d(alphashape3d, indexAlpha="all")
    assert np.unique(comp[0], return_counts=True)[1].tolist() == [2000, 2000]
    assert np.unique(comp[1], return_counts=True)[1].tolist() == [4000]
    plot(alphashape3d, byComponents=True, indexAlpha="all")
    plot(alphashape3d, byComponents=True, indexAlpha=2)
    volt = volume_ashape3d(alphashape3d, indexAlpha=1)
    assert volt == pytest.approx(14.680245377293739, rel=1e-9)
    np.testing.assert_allclose(volume_ashape3d(alphashape3d, indexAlpha=1, byComponents=True),
                               [7.43325762008721, 7.246987757206518], rtol=1e-9)
    one = inashape3d(alphashape3d, indexAlpha="all", points=[-2.5, 2.5, 0])
    assert [v.shape for v in one] == [(1,), (1,)]
    np_ = 50
    x = np.linspace(-2.5, 2.5, np_)                              # seq(-2.5, 2.5, length = np)
    points = np.c_[x, -x, np.repeat(0, np_)]                     # cbind(x, -x, rep(0, np))
    in3d = inashape3d(alphashape3d, indexAlpha=1, points=points)
    assert in3d.dtype == bool and in3d.shape == (50,) and 0 < in3d.sum() < 50
    plot(alphashape3d, col=[4, 4, 4], indexAlpha=1, transparency=0.2)
    normv = surfaceNormals(alphashape3d, indexAlpha=1)
    assert normv.normals.shape == normv.centers.shape == (3302, 3)
    write_off(alphashape3d, "alphashape3d.off", indexAlpha=1)
    head = (tmp_path / "alphashape3d.off").read_text().split()
    assert head[0] == "OFF" and int(head[1]) == 4000


def test_help_page_examples_port_by_syntax(tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    """The Examples of R's help pages for every function of the package."""
    monkeypatch.chdir(tmp_path)
    # ashape3d
    T1 = rtorus(1000, 0.5, 2)                                     # noqa: N806
    T2 = rtorus(1000, 0.5, 2, ct=[2, 0, 0], rotx=pi / 2)          # noqa: N806
    x = np.vstack([T1, T2])                                      # rbind(T1, T2)
    alpha = 0.25
    ashape3d_obj = ashape3d(x, alpha=alpha)
    plot(ashape3d_obj)
    alpha = [0.15, 1]
    ashape3d_obj = ashape3d(ashape3d_obj, alpha=alpha)
    assert ashape3d_obj.alpha.tolist() == [0.25, 0.15, 1.0]
    assert len(plot(ashape3d_obj, indexAlpha=range(2, 4))) == 2    # 2:3
    # components_ashape3d
    alpha = [0.25, 2]
    ashape3d_obj = ashape3d(x, alpha=alpha)
    plot(ashape3d_obj, indexAlpha="all")
    comp = components_ashape3d(ashape3d_obj, indexAlpha="all")
    assert (comp[1] == 1).all()                     # alpha 2: one solid
    assert len(set(comp[0].tolist()) - {-1}) >= 2   # alpha 0.25: the two tori apart
    plot(ashape3d_obj, byComponents=True, indexAlpha="all")
    # inashape3d
    T1 = rtorus(2000, 0.5, 2)                                     # noqa: N806
    T2 = rtorus(2000, 0.5, 2, ct=[2, 0, 0], rotx=pi / 2)          # noqa: N806
    x = np.vstack([T1, T2])
    ashape3d_obj = ashape3d(x, alpha=0.4)
    rng = np.random.default_rng(0)
    points = np.c_[5 * rng.random(5000) - 2.5, 5 * rng.random(5000) - 2.5, np.repeat(0.01, 5000)]
    in3d = inashape3d(ashape3d_obj, points=points)
    assert 0 < in3d.sum() < len(points)
    plot(ashape3d_obj, transparency=0.2)
    # volume_ashape3d
    C1 = rng.random((2000, 3))                                    # noqa: N806
    C2 = rng.random((2000, 3)) + 2                                # noqa: N806
    x = np.vstack([C1, C2])
    ashape3d_obj = ashape3d(x, alpha=0.75)
    plot(ashape3d_obj, byComponents=True)
    vol = volume_ashape3d(ashape3d_obj)
    by = volume_ashape3d(ashape3d_obj, byComponents=True)
    assert len(by) == 2 and by.sum() == pytest.approx(vol, rel=1e-12) and 1.5 < vol <= 2
    # surfaceNormals
    x = rtorus(1000, 0.5, 1)
    alpha = 0.25
    ashape3d_obj = ashape3d(x, alpha=alpha)
    normv = surfaceNormals(ashape3d_obj, display=True, file="normals.png")
    assert normv.figure is not None and (tmp_path / "normals.png").stat().st_size > 0
    # rtorus
    T1 = rtorus(2000, 0.5, 2.5)                                   # noqa: N806
    T2 = rtorus(2000, 0.5, 2.5, ct=[2, 0, 0.5], rotx=pi / 2)      # noqa: N806
    assert T1.shape == T2.shape == (2000, 3)


def test_plot_draws_r_classes_and_saves(small, tmp_path):  # type: ignore[no-untyped-def]
    fig = plot(small, indexAlpha=2, walpha=True, file=tmp_path / "one.png")
    assert "alpha = 0.5" in fig.texts[0].get_text()
    assert (tmp_path / "one.png").stat().st_size > 0
    figs = plot(small, byComponents=True, indexAlpha=[1, 2], file=tmp_path / "many.png")
    assert len(figs) == 2
    assert sorted(p.name for p in tmp_path.glob("many_*.png")) == ["many_1.png", "many_2.png"]
    only = plot(small, triangles=False, edges=False, col="red")
    assert len(only.axes[0].collections) == 1           # the vertices alone
    with pytest.raises(ValueError, match="transparency"):
        plot(small, transparency=2)
    with pytest.raises(ValueError, match="col must give 3"):
        plot(small, col=[1, 2])
    with pytest.raises(ValueError, match="clear must be True or False"):
        plot(small, 1)  # type: ignore[arg-type]  (R's second argument is clear)
    with pytest.raises(ValueError, match="byComponents must be True or False"):
        plot(small, byComponents=1)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- arguments
def test_a_bool_or_a_float_is_not_an_index(small):  # type: ignore[no-untyped-def]
    # volume_ashape3d(a, True) is byComponents = TRUE, as in R
    assert isinstance(volume_ashape3d(small, True), np.ndarray)
    with pytest.raises(ValueError, match="byComponents must be True or False, got 1.5"):
        volume_ashape3d(small, 1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="byComponents must be True or False, got 1"):
        volume_ashape3d(small, 1)  # type: ignore[arg-type]
    for fn in (components_ashape3d, volume_ashape3d, surfaceNormals, plot):
        for bad in (True, 1.0, 1.5, np.float64(2), [1, 2.0], "first", None):
            with pytest.raises(ValueError, match="indexAlpha"):
                fn(small, indexAlpha=bad)
    with pytest.raises(ValueError, match="a bool is not an index"):
        components_ashape3d(small, True)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="indexAlpha"):
        inashape3d(small, 0.5, [[0, 0, 0]])  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [0, -1, 4, [1, 5], [0, 2]])
def test_index_out_of_bound_as_r(small, bad):  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=r"indexAlpha out of bound : valid range = 1:3"):
        volume_ashape3d(small, indexAlpha=bad)


def test_numpy_integers_and_ranges_are_indices(small):  # type: ignore[no-untyped-def]
    a = volume_ashape3d(small, indexAlpha=np.int64(3))
    b = volume_ashape3d(small, indexAlpha=range(1, 4))
    c = volume_ashape3d(small, indexAlpha=np.array([1, 2, 3]))
    assert a == b[2] == c[2] == small.spectrum.at(5.0).volume
    assert small.shape(2).alpha == 0.5 and small.shape().alpha == 0.3
    assert volume_ashape3d(small, indexAlpha=[3]) == a        # one index: R's scalar


def test_inashape3d_in_r_order(small):  # type: ignore[no-untyped-def]
    pts = np.array([[-2.0, 0, 0], [10, 10, 10]])
    assert inashape3d(small, 1, pts).tolist() == [True, False]
    with pytest.raises(ValueError, match="R's order"):
        inashape3d(small, pts)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="needs points"):
        inashape3d(small, 1)
    assert [bool(v[0]) for v in inashape3d(small, "all", [0.0, 0.0, 1.0])] == [False, False,
                                                                               True]


def test_not_an_ashape3d_object():  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="expected an Ashape3d"):
        volume_ashape3d(np.zeros((5, 3)))  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- ashape3d
@pytest.mark.parametrize("alphas", [[0.3, 0.3000001], [0.3, 0.1 + 0.2],
                                    [1e-20, 1.0000000000000002e-20]])
def test_no_two_columns_alike(alphas):  # type: ignore[no-untyped-def]
    x = rtorus(300, 0.5, 2, seed=3)
    as3d = ashape3d(x, alphas, backend="scipy")
    for table, cols in as3d.columns.items():
        assert len(set(cols)) == len(cols), (table, cols)
        assert len(cols) == getattr(as3d, table).shape[1]
    fc = as3d.columns["tetra"][-2:]
    assert [float(c[3:]) for c in fc] == alphas         # each name reads back as its alpha


def test_column_names_as_r_and_reuse_warns():  # type: ignore[no-untyped-def]
    x = rtorus(300, 0.5, 2, seed=3)
    a = ashape3d(x, [0.25, 1, 1e-3, 123456.5], backend="scipy")
    assert a.columns["edge"][-4:] == ["fc:0.25", "fc:1", "fc:0.001", "fc:123456.5"]
    with pytest.warns(UserWarning, match="already been computed"):
        b = ashape3d(a, [1, 2])
    assert b.alpha.tolist() == [0.25, 1, 1e-3, 123456.5, 2] and b.spectrum is a.spectrum
    with pytest.warns(UserWarning, match="repeated values"):
        c = ashape3d(x, [0.5, 0.5], backend="scipy")
    assert c.alpha.tolist() == [0.5]
    with pytest.raises(ValueError, match="pert must be True or False"):
        ashape3d(x, 0.5, 1e-9)  # type: ignore[arg-type]


def test_tables_index_the_points_from_one():  # type: ignore[no-untyped-def]
    x = rtorus(400, 0.5, 2, seed=4)
    as3d = ashape3d(x, 0.5, backend="scipy")
    spec = AlphaSpectrum(x, backend="scipy")
    tri = as3d.triang[:, :3].astype(np.int64)
    assert tri.min() == 1 and tri.max() == len(x)
    idx = row_index(spec.triangles.vertices, tri - 1)
    assert (idx >= 0).all()
    np.testing.assert_array_equal(as3d.vertex[:, 0], np.arange(1, len(x) + 1))
    # the OFF export of the paper: the rows R's script selects
    sel = as3d.triang[np.isin(as3d.triang[:, 8], [2, 3])][:, :3]
    assert len(sel) == int(np.isin(as3d.column("triang", "fc:0.5"), [2, 3]).sum())


# ----------------------------------------------------------------------------- rtorus
@pytest.mark.parametrize("args, match", [
    ((10, 0.5, math.inf), "R must be finite"),
    ((10, 0.5, math.nan), "R must be finite"),
    ((10, math.nan, 2), "r must be finite"),
    ((10.5, 0.5, 2), "n must be an integer >= 1"),
    ((0, 0.5, 2), "n must be an integer >= 1"),
    ((-3, 0.5, 2), "n must be an integer >= 1"),
    ((True, 0.5, 2), "n must be an integer >= 1"),
    ((math.inf, 0.5, 2), "n must be an integer >= 1"),
    (("10", 0.5, 2), "n must be an integer >= 1"),
    ((10, 2, 2), "0 < r < R"),
    ((10, 3, 2), "0 < r < R"),
    ((10, 0, 2), "0 < r < R"),
    ((10, -0.5, 2), "0 < r < R"),
    ((10, "0.5", 2), "r must be a finite number"),
    ((10, 0.5, 2, [0, 0, math.inf]), "ct must be 3 finite numbers"),
    ((10, 0.5, 2, [0, 0]), "ct must be 3 finite numbers"),
    ((10, 0.5, 2, "abc"), "ct must be 3 finite numbers"),
    ((10, 0.5, 2, [0, 0, 0], math.inf), "rotx must be finite"),
    ((10, 0.5, 2, [0, 0, 0], "pi"), "rotx must be a finite number"),
])
def test_rtorus_refuses_bad_arguments(args, match):  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=match):
        rtorus(*args)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("r, R", [(0.5, 2.0), (0.1, 0.11), (1.0, 1.5), (1e-3, 1e3)])
def test_rtorus_points_are_in_the_torus(seed, r, R):  # noqa: N803
    n = 3000
    x = rtorus(n, r, R, seed=seed)
    assert x.shape == (n, 3) and x.dtype == np.float64
    d = (np.hypot(x[:, 0], x[:, 1]) - R) ** 2 + x[:, 2] ** 2
    assert (d <= r * r * (1 + 1e-12)).all()
    # uniform in volume: the tube's cross-section radius**2 is uniform on [0, r**2]
    u = np.sort(d / r**2)
    assert np.abs(u - (np.arange(n) + 0.5) / n).max() < 0.05
    # more points on the outer half (distance from the axis above R), as volume demands
    assert (np.hypot(x[:, 0], x[:, 1]) > R).mean() > 0.5
    np.testing.assert_array_equal(x, rtorus(n, r, R, seed=seed))


def test_rtorus_moves_then_rotates_as_r():  # type: ignore[no-untyped-def]
    base = rtorus(500, 0.5, 2.5, seed=7)
    moved = rtorus(500, 0.5, 2.5, ct=[2, 0, 0.5], rotx=pi / 2, seed=7)
    p = base + [2, 0, 0.5]
    want = np.c_[p[:, 0], -p[:, 2], p[:, 1]]   # (y, z) -> (-z, y): a quarter turn about x
    np.testing.assert_allclose(moved, want, atol=1e-12)
    assert rtorus(2000.0, 0.5, 2, seed=1).shape == (2000, 3)   # R's n / 2 is a double
    assert rtorus(np.int64(5), 0.5, 2, seed=1).shape == (5, 3)


def test_rtorus_thin_torus_ends_quickly():  # type: ignore[no-untyped-def]
    # acceptance (R - r) / (R + r) is small but positive: the loop ends
    x = rtorus(1000, 0.999, 1.0, seed=0)
    assert len(x) == 1000


def test_module_keeps_no_old_names():  # type: ignore[no-untyped-def]
    import alphashape3d_plugins.rcompat as rc

    assert not hasattr(rc, "surface_normals")  # R's name is surfaceNormals
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert set(rc.__all__) <= set(dir(rc))
