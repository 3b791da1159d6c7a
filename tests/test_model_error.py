"""Truth-model parameter errors: the text form, its named errors, the changed parameters."""

from __future__ import annotations

import pytest

from core.errors import InputError
from core.rotorcraft.model_error import ModelError
from core.rotorcraft.params import DEFAULT_PARAMS


def test_parse_apply_and_print():
    e = ModelError.parse("mass=+10%, Ixx=-15%,S_x=+0.02,cg_z=0.01")
    p = e.apply(DEFAULT_PARAMS)
    assert p.m == pytest.approx(8.2 * 1.10)
    assert p.Ixx == pytest.approx(0.18 * 0.85)
    assert p.S_x == pytest.approx(0.12)
    assert (p.h_mr, p.h_tr) == pytest.approx((0.245, 0.09))
    assert (p.Iyy, p.Izz, p.S_y) == (DEFAULT_PARAMS.Iyy, DEFAULT_PARAMS.Izz, DEFAULT_PARAMS.S_y)
    assert str(e) == "mass=+10%,Ixx=-15%,S_x=+0.02,cg_z=+0.01"
    assert ModelError.parse(str(e)) == e
    assert not ModelError.parse("") and ModelError.parse("") .apply(DEFAULT_PARAMS) == DEFAULT_PARAMS


@pytest.mark.parametrize("text, words", [
    ("mas=+10%", ["unknown parameter 'mas'", "did you mean mass?"]),
    ("mass", ["'mass' is not NAME=CHANGE"]),
    ("mass=ten", ["is not NAME=CHANGE"]),
    ("mass=+10%,mass=+5%", ["mass is given twice"]),
    ("cg_z=+5%", ["cg_z takes an absolute change in m"]),
    ("Ixx=-80%", ["Ixx -80% is beyond the +-50% accepted"]),
    ("S_x=-0.5", ["S_x = 0.1 becomes -0.4", "must stay positive"]),
    ("mass=1e999", ["must be finite"]),
])
def test_bad_model_errors_are_named(text, words):
    with pytest.raises(InputError) as exc:
        ModelError.parse(text).apply(DEFAULT_PARAMS)
    for w in words:
        assert w in str(exc.value), str(exc.value)
