"""Where the tests find the checkout: its root, whatever folder of tests/ a test file lives in (the tree of
tests/ mirrors core/ and app/, docs/development.md), and the files of tests/ that are not tests."""

from __future__ import annotations

from pathlib import Path

#: the repository's root (the folder holding core/, app/, docs/ and tests/)
ROOT = Path(__file__).resolve().parents[2]
#: the tests' own tree
TESTS = ROOT / "tests"
#: the C harness that steps an exported controller (core.codegen's tests, benchmarks/bench_controller.py)
C_HARNESS = TESTS / "c_harness" / "mrtrack_harness.c"
