"""The door: points, queries, alpha and small arguments refused with clear ValueErrors
(issue 13, items 6 and "unclear errors")."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from alphashape3d_plugins import AlphaSpectrum
from alphashape3d_plugins._validate import (
    PrecisionWarning,
    as_points,
    as_queries,
    check_alpha,
    check_alphas,
    check_count,
    check_eps,
)

P = np.random.default_rng(0).random((40, 3))

BAD_ARRAYS = {
    "complex": (P + 1j, "must be real"),
    "str": (P.astype(str), "numeric"),
    "object": (P.astype(object), "dtype object"),
    "timedelta": (P.astype("timedelta64[s]"), "numeric"),
    "datetime": (P.astype("datetime64[s]"), "numeric"),
    "masked": (np.ma.masked_array(P, mask=np.zeros_like(P, bool)), "masked array"),
    "ragged": ([[0, 0, 0], [1, 1], [2, 2, 2], [3, 3, 3]], "array of numbers|numeric"),
    "nan": (np.r_[P, [[np.nan, 0, 0]]], "NaN or infinite"),
    "shape": (P[:, :2], "shape \\(n, 3\\)"),
}


@pytest.mark.parametrize("case", sorted(BAD_ARRAYS))
def test_points_refused(case: str) -> None:
    arr, msg = BAD_ARRAYS[case]
    with pytest.raises(ValueError, match=msg):
        as_points(arr)


@pytest.mark.parametrize("case", sorted(BAD_ARRAYS))
def test_queries_refused_like_points(case: str) -> None:
    arr, msg = BAD_ARRAYS[case]
    with pytest.raises(ValueError, match=msg):
        as_queries(arr)


def test_queries_complex_single_point_and_empty() -> None:
    with pytest.raises(ValueError, match="must be real"):
        as_queries(np.array([0.5 + 1j, 0.5, 0.5]))
    with pytest.raises(ValueError, match="numeric"):
        as_queries(["0.5", "0.5", "0.5"])
    assert as_queries([0.5, 0.5, 0.5]).shape == (1, 3)
    assert as_queries(np.empty((0, 3))).shape == (0, 3)
    assert as_queries([]).shape == (0, 3)


def test_contains_refuses_complex_queries(backend: str) -> None:
    shape = AlphaSpectrum(P, backend=backend).at(0.5)
    with pytest.raises(ValueError, match="must be real"):
        shape.contains(np.array([[0.5 + 1j, 0.5, 0.5]]))


def test_large_int64_and_longdouble_warn() -> None:
    big = (np.arange(12).reshape(4, 3) + 2**53 + 1).astype(np.int64)
    with pytest.warns(PrecisionWarning, match="exceed 2\\*\\*53"):
        as_points(big)
    if np.finfo(np.longdouble).eps < np.finfo(np.float64).eps:
        with pytest.warns(PrecisionWarning, match="rounded to float64"):
            as_points(P.astype(np.longdouble))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        as_points(np.arange(12).reshape(4, 3))  # small ints: exact, silent
        as_points(P.astype(np.float32))


@pytest.mark.parametrize("alpha", [10**400, -(10**400), 0, -1.0, math.nan, math.inf, "2",
                                   b"2", True, np.bool_(False), None, [0.3], 1j, np.nan])
def test_check_alpha_refuses(alpha: object) -> None:
    with pytest.raises(ValueError, match="alpha must be a positive (number|finite radius)"):
        check_alpha(alpha)


def test_check_alpha_accepts_numbers() -> None:
    assert check_alpha(2) == 2.0 and check_alpha(np.float32(0.5)) == 0.5
    assert check_alpha(np.array(0.25)) == 0.25 and check_alpha(np.int64(3)) == 3.0


def test_at_overflow_is_a_value_error(backend: str) -> None:
    spec = AlphaSpectrum(P, backend=backend)
    with pytest.raises(ValueError, match="alpha must be"):
        spec.at(10**400)
    with pytest.raises(ValueError, match="alpha"):
        spec.volume([0.3, 10**400])


def test_check_alphas() -> None:
    np.testing.assert_array_equal(check_alphas([1, 2.5]), [1.0, 2.5])
    np.testing.assert_array_equal(check_alphas(np.array([0.5, 1.0])), [0.5, 1.0])
    for bad in ([True, 0.5], ["0.3"], [[0.1, 0.2]], [0.1, -1], [np.nan]):
        with pytest.raises(ValueError):
            check_alphas(bad)


@pytest.mark.parametrize("value", [1.7, "2", math.nan, True, 0, -1, None, 2.0])
def test_optimal_alpha_argument(value: object, backend: str) -> None:
    spec = AlphaSpectrum(P, backend=backend)
    with pytest.raises(ValueError, match="n_components must be an integer >= 1"):
        spec.optimal_alpha(value)  # type: ignore[arg-type]
    assert spec.optimal_alpha(np.int64(1)) == spec.optimal_alpha(1)


def test_check_count() -> None:
    assert check_count(3, "k") == 3
    with pytest.raises(ValueError, match="k must be an integer >= 2"):
        check_count(1, "k", minimum=2)


@pytest.mark.parametrize("eps", [1e300, -1, math.nan, math.inf, 0, "1e-9", True, 0.5])
def test_perturb_checks_eps(eps: object) -> None:
    with pytest.raises(ValueError, match="eps must be"):
        check_eps(eps)
    with pytest.raises(ValueError, match="eps must be"):
        AlphaSpectrum(P, backend="scipy", perturb=True, eps=eps)  # type: ignore[arg-type]


def test_masked_and_timedelta_points_refused_by_the_spectrum(backend: str) -> None:
    for arr in (np.ma.masked_array(P), P.astype("timedelta64[ms]")):
        with pytest.raises(ValueError):
            AlphaSpectrum(arr, backend=backend)
