"""Shared fixtures: the R reference case, the backends, the slow marker.

Helpers (``row_index``, ``fibonacci_sphere``, ...) live in :mod:`tests.helpers`; the names
re-exported below keep ``from .conftest import ...`` working while test modules move over.
"""

from __future__ import annotations

import os
import warnings

import pytest
from hypothesis import settings

from alphashape3d_plugins import backends

from .helpers import REFERENCE, ROOT, TORI, RReference, row_index  # noqa: F401  (re-exported)

#: Child interpreters started by tests write no ``__pycache__`` into the tree.
os.environ.setdefault("PYTHONDONTWRITEBYTECODE", "1")

#: Backends to run the backend-agnostic tests on.
BACKENDS = ["scipy"] + (["cgal"] if backends.kernel_available() else [])

warnings.filterwarnings("ignore", message="alphashape3d_plugins: the compiled CGAL kernel")

#: Property tests draw the same examples in every run (``make test`` must not turn red on a
#: rare example met by chance; the ones found that way are pinned as regression tests).
#: ``ASH3D_EXPLORE=1`` draws new examples each run, to look for more. Test modules build
#: their ``settings(...)`` after this import, so they inherit the profile.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("explore" if os.environ.get("ASH3D_EXPLORE") else "repeatable")


def pytest_collection_modifyitems(config, items):  # type: ignore[no-untyped-def]
    if os.environ.get("ASH3D_SLOW"):
        return
    skip = pytest.mark.skip(reason="slow sweep: set ASH3D_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="module")
def client():  # type: ignore[no-untyped-def]
    """A LocalCluster of 2 worker processes (2 GB each) for the tiled tests, per module."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", memory_limit="2GB")
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="session")
def rref() -> RReference:
    if not (TORI / "r_output.npz").exists():
        pytest.fail(f"R reference data not found at {TORI} (tests/data/tori4000 is part of "
                    "the repository; ASH3D_REFERENCE, when set, must name a folder holding "
                    "tori4000/)")
    return RReference()


@pytest.fixture(params=BACKENDS)
def backend(request: pytest.FixtureRequest) -> str:
    return request.param

