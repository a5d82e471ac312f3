"""Helpers every layer may use (the package's ``_shared``, public because the front ends
``open3d_ext`` and ``meshlab_filter`` use them too).

optional   ``require``: import an optional host library, or say which extra installs it
files      ``atomic_write``: write a file so that readers never see half of it
arrays     ``readonly``, ``unique_rows``, ``as_int64``, ``pair_key``, ``flat_index``: small array
           idioms used in several modules (the key helpers widen int32 indices first)
"""
