"""The GPS period that is no whole number of base ticks: the dashboard says what the command line says
(one function, core.limits.period_ticks)."""

from __future__ import annotations

import pytest

from app.session.sensors_panel import position_period_of
from core.errors import InputError
from core.rotorcraft.family import DesignConfig


def _refusal(fn, *args, **kwargs) -> str:
    with pytest.raises(InputError) as err:
        fn(*args, **kwargs)
    return str(err.value)


def test_the_gui_and_the_command_line_name_a_period_off_the_tick_alike():
    gui = _refusal(position_period_of, 0.03, 0.02)
    cli = _refusal(DesignConfig, position_period=0.03, base_period=0.02)  # what `mrtrack simulate` prints
    tail = "0.03 s is not an integer multiple of the base tick of 0.02 s (1.5 ticks)"
    assert gui == f"GPS period = {tail}"
    assert cli.endswith(f"position_period = {tail}"), cli
    assert "base ticks of" not in gui  # not the old "is not 1 to 100 base ticks of 0.02 s"


def test_a_period_past_the_slider_names_the_slider_range():
    assert _refusal(position_period_of, 3.0, 0.02) == \
        "GPS period = 3.0 s is outside 0.02 to 2 s: the limit is 1 to 100 base ticks of 0.02 s"
    assert position_period_of(0.06, 0.02) == 0.06 and position_period_of(2.0, 0.02) == 2.0
