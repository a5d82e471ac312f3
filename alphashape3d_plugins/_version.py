"""The one version string: the package, its CLI, the files it writes and pyproject.toml
(through scikit-build-core's regex metadata provider) all read it here."""

__version__ = "0.1.0"
