"""The Compare tab's history: its "changed from the row below" column names what changed, in the GUI's
words, so two rows for different weights read differently."""

from __future__ import annotations

import dataclasses

from app.model.state import Settings
from app.model.weight_sliders import GROUPS, box_text, with_typed
from app.session.compare import settings_changes

SLIDERS = {spec.label: spec for _title, specs in GROUPS for spec in specs}


def _with_weight(s: Settings, label: str, text: str) -> Settings:
    return dataclasses.replace(s, design=dataclasses.replace(
        s.design, weights=with_typed(SLIDERS[label], s.design.weights, text)))


def test_two_rows_for_different_weights_read_differently():
    s = Settings.initial()
    w = s.design.weights
    p_e, theta = "position weight p_e [1/m]", "lateral cyclic theta_1c"
    a, b = _with_weight(s, p_e, "5"), _with_weight(s, theta, "10")
    assert settings_changes(a, s) == f"{p_e} {box_text(SLIDERS[p_e], w)} -> 5"
    assert settings_changes(b, s) == f"{theta} {box_text(SLIDERS[theta], w)} -> 10"
    assert "state" not in settings_changes(a, s) and "input_rate" not in settings_changes(b, s)
    both = _with_weight(a, theta, "10")
    assert settings_changes(both, s) == f"{settings_changes(a, s)}; {settings_changes(b, s)}"
    # a weight no slider sets (the advanced per-channel vectors) by its field
    other = dataclasses.replace(s, design=dataclasses.replace(s.design, weights=dataclasses.replace(w, process_noise=1.0)))
    assert settings_changes(other, s) == "weight process_noise"
