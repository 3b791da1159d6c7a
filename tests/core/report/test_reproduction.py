"""The reproduction document (docs/reproduction) is generated, and stays what the code computes.

- The committed README.md is exactly what core.report.reproduction.render makes of the committed numbers.json:
  a number typed into the document fails.
- numbers.json is recomputed here (core.report.reproduction.reproduction_numbers, about two minutes) and
  compared with the committed one: a number that drifts with the code fails.
- The figures are redrawn and compared pixel by pixel with the committed ones.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from core.report.reproduction import render, reproduction_numbers
from tests.support.paths import ROOT

DOC = ROOT / "docs" / "reproduction"

#: relative tolerance of every recomputed number: the flights and designs are deterministic (fixed seeds,
#: fixed-step RK4), so what differs is round-off in BLAS's order of sums, amplified at most by the
#: closed loops' conditioning; 1e-6 leaves six decades of margin over the 1e-12 of a rerun here
RTOL = 1e-6
#: numbers that are round-off themselves (residuals, a bit-for-bit difference, the LTI cross-check's
#: 1e-13): each must stay below this bound rather than repeat its value
ROUNDOFF = {"riccati_residual": 1e-14, "lti_relative_difference": 2e-13, "velocity_max_difference_m": 1e-9}
#: the linearization mismatch is a finite-difference quotient (step 1e-6): its digits past the third are
#: the step's truncation and round-off
LOOSE = {"linearization_mismatch": 1e-2}


def _compare(got, want, path: str, errors: list) -> None:
    key = path.rsplit(".", 1)[-1]
    if isinstance(want, dict):
        if set(got) != set(want):
            errors.append(f"{path}: keys {sorted(set(got) ^ set(want))} differ")
        for k in set(got) & set(want):
            _compare(got[k], want[k], f"{path}.{k}", errors)
    elif isinstance(want, list):
        if len(got) != len(want):
            errors.append(f"{path}: {len(got)} entries, committed {len(want)}")
        for i, (g, w) in enumerate(zip(got, want)):
            _compare(g, w, f"{path}[{i}]", errors)
    elif isinstance(want, float) and not isinstance(got, bool):
        if key in ROUNDOFF:
            if not got <= ROUNDOFF[key]:
                errors.append(f"{path} = {got!r} above its bound {ROUNDOFF[key]}")
        elif not math.isclose(got, want, rel_tol=LOOSE.get(key, RTOL), abs_tol=1e-15):
            errors.append(f"{path} = {got!r}, committed {want!r}")
    elif got != want:
        errors.append(f"{path} = {got!r}, committed {want!r}")


def test_the_committed_document_is_the_rendering_of_the_committed_numbers():
    numbers = json.loads((DOC / "numbers.json").read_text())
    assert (DOC / "README.md").read_text() == render(numbers), \
        "docs/reproduction/README.md differs from its numbers: run `mrtrack reproduce --out docs/reproduction`"


def test_the_comparison_fails_on_a_changed_number():
    """The check below is not vacuous: a number moved in its seventh digit is reported."""
    numbers = json.loads((DOC / "numbers.json").read_text())
    changed = json.loads(json.dumps(numbers))
    changed["table1"]["paper-calibrated"]["h2"][2] *= 1 + 1e-5
    changed["noise_rejection"]["paper-helix paper-helix"]["rms_p_E_m"] *= 1 - 1e-5
    errors = []
    _compare(changed, numbers, "numbers", errors)
    assert len(errors) == 2 and "h2[2]" in errors[0] + errors[1]


@pytest.mark.slow  # recomputes every number of the document: about 100 s
def test_the_numbers_are_what_the_code_computes_now():
    committed = json.loads((DOC / "numbers.json").read_text())
    fresh = json.loads(json.dumps(reproduction_numbers()))  # the JSON round trip the file went through
    errors = []
    _compare(fresh, committed, "numbers", errors)
    assert not errors, "the reproduction drifted (regenerate with `mrtrack reproduce --out docs/reproduction` " \
                       "once the change is understood):\n" + "\n".join(errors[:30])


def test_the_figures_are_what_the_code_draws_now(tmp_path):
    import matplotlib.image as mpimg

    from core.report.reproduction import write_reproduction

    committed = json.loads((DOC / "numbers.json").read_text())
    written = write_reproduction(tmp_path, numbers=committed)
    pngs = sorted(p for p in written if p.suffix == ".png")
    assert {p.name for p in pngs} == {p.name for p in (DOC / "figures").glob("*.png")}
    for p in pngs:
        new, old = mpimg.imread(p), mpimg.imread(DOC / "figures" / p.name)
        assert new.shape == old.shape, p.name
        # a changed curve moves thousands of pixels fully; anti-aliasing round-off moves a few slightly
        assert np.abs(new - old).mean() < 1e-3, f"{p.name} differs from the committed figure"
    # the CSV is recomputed (Table 1 designed again): the same rows and columns, the numbers to round-off (the last
    # digit moves with the machine's BLAS kernels)
    new_rows = [r.split(",") for r in (tmp_path / "figures" / "table1.csv").read_text().splitlines()]
    old_rows = [r.split(",") for r in (DOC / "figures" / "table1.csv").read_text().splitlines()]
    assert new_rows[0] == old_rows[0] and len(new_rows) == len(old_rows)
    for a, b in zip(new_rows[1:], old_rows[1:]):
        assert np.allclose(np.array(a, dtype=float), np.array(b, dtype=float), rtol=1e-9, atol=0), (a, b)
