"""The mesh and measures modules as they were before issue 14's work (commit 0c7f060), kept
verbatim (imports made absolute) so that tests/test_mesh_speed.py can compare every result of
the new code with the old one, and benchmarks/bench_mesh.py --impl old can time both in one
run. Not part of the package; delete once the comparison is no longer wanted."""
