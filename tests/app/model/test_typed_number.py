"""The dashboard's number boxes without a browser: what a typed text says (app.model.typed_number,
app.model.weight_sliders.with_typed) and when it is taken (TypingPause: once the typing pauses, the
newest text winning)."""

from __future__ import annotations

import dataclasses
import threading
import time

import pytest

from app.model.typed_number import MAX_CHARS, PAUSE_S, TypingPause, number_text, parse_number, unit_of
from app.model.weight_sliders import GROUPS, box_text, changed_groups, with_typed
from core.errors import InputError
from core.rotorcraft.presets import load_weights

SLIDERS = {spec.label: spec for _title, specs in GROUPS for spec in specs}
P_E = SLIDERS["position weight p_e [1/m]"]


def _refusal(fn, *args, **kwargs) -> str:
    with pytest.raises(InputError) as err:
        fn(*args, **kwargs)
    return str(err.value)


def test_1e9_typed_in_a_weight_box_is_refused_naming_it_and_the_range_in_the_unit():
    w = load_weights("paper-calibrated")
    lo, hi = P_E.value_range
    text = _refusal(with_typed, P_E, w, "1e9")
    assert text == f"p_e weight [1/m] = 1e9 is above the slider's range: give a value in [{lo:g}, {hi:g}] 1/m"
    assert "19" not in text  # what viser's number box made of it
    assert with_typed(P_E, w, " 3.5 ").vector("state", 12)[6] == 3.5  # read as it shows
    assert with_typed(P_E, w, "5e-1").vector("state", 12)[6] == 0.5
    integrator = SLIDERS["integrator weight"]
    assert with_typed(integrator, w, "0").vector("integrator", 4).tolist() == [0.0] * 4  # 0 = off
    assert _refusal(with_typed, integrator, w, "5e-5").endswith("give 0 (off) or a value in [0.0001, 100] 1/rad")
    for bad, words in (("abc", "p_e weight [1/m] = 'abc' is not a number"), ("", "the box is empty"),
                       ("inf", "= inf is not a finite number"), ("nan", "= nan is not a finite number"),
                       ("1" * (MAX_CHARS + 1), f"characters are no number (at most {MAX_CHARS})"),
                       ("-2", "p_e weight [1/m] = -2 is negative")):
        assert words in _refusal(with_typed, P_E, w, bad), bad


def test_a_box_text_is_read_in_the_labels_unit_and_written_back_as_shown():
    assert unit_of("design noise omega [deg/s]") == "deg/s" and unit_of("seed") == ""
    assert parse_number("duration [s]", "1e2", 0.1, 600) == 100.0
    assert _refusal(parse_number, "duration [s]", "1e9", 0.1, 600) == \
        "duration [s] = 1e9 is outside the allowed range [0.1, 600] s"
    assert _refusal(parse_number, "flight-path angle gamma [deg]", "55", -50, 50, range_name="the designed range") \
        == "flight-path angle gamma [deg] = 55 is outside the designed range [-50, 50] deg"
    assert parse_number("seed", "12", 0, 100, whole=True) == 12
    assert _refusal(parse_number, "seed", "-5", 0, 2**31 - 1, whole=True) == \
        f"seed = -5 is outside the allowed range [0, {2**31 - 1}]"  # a whole bound in full, not 2.14748e+09
    assert "is not a whole number" in _refusal(parse_number, "seed", "1.5", 0, 100, whole=True)
    assert [number_text(x) for x in (2.291453, 1e-5, 1000.0, -0.0, 0.1 + 0.2)] == \
        ["2.29145", "0.00001", "1000", "0", "0.3"]
    assert number_text(14.9, digits=None) == "14.9" and number_text(2**31 - 1, whole=True) == "2147483647"
    w = load_weights("paper-calibrated")
    for spec in SLIDERS.values():  # every box's text reads back as the weight it shows
        assert box_text(spec, with_typed(spec, w, box_text(spec, w))) == box_text(spec, w)


class Taken:
    """What a TypingPause took, with the time."""

    def __init__(self) -> None:
        self.items: list[tuple[float, object]] = []
        self.event = threading.Event()

    def __call__(self, text) -> None:
        self.items.append((time.monotonic(), text))
        self.event.set()

    @property
    def texts(self) -> list:
        return [t for _, t in self.items]


def test_3_5_typed_key_by_key_within_the_pause_is_taken_once_as_3_5():
    pause = TypingPause(0.3)
    taken = Taken()
    t0 = time.monotonic()
    for text in ("3", "3.", "3.5"):  # the browser's keystrokes, 50 ms apart
        pause.typed("p_e", text, taken)
        assert pause.pending("p_e")
        time.sleep(0.05)
    assert taken.event.wait(5.0)
    time.sleep(0.5)  # deliberate: long past the pause, nothing else may come
    assert taken.texts == ["3.5"] and not pause.pending("p_e")
    assert taken.items[0][0] - t0 >= 0.1 + 0.3  # after the last keystroke and a whole pause


def test_texts_a_pause_apart_are_each_taken_and_boxes_wait_apart():
    pause = TypingPause(0.2)
    a, b = Taken(), Taken()
    pause.typed("a", "1", a)
    pause.typed("b", "x", b)
    assert a.event.wait(5.0) and b.event.wait(5.0)
    a.event.clear()
    pause.typed("a", "2", a)
    assert a.event.wait(5.0)
    assert a.texts == ["1", "2"] and b.texts == ["x"]
    many = Taken()
    for k in range(200):  # a flood of keystrokes: one waiting thread per box, one take
        pause.typed("c", str(k), many)
    assert many.event.wait(5.0)
    time.sleep(0.4)
    assert many.texts == ["199"]
    pause.typed("d", "9", many)
    pause.close()  # a closed session: what was pending is dropped, nothing new is taken
    pause.typed("d", "10", many)
    time.sleep(0.5)
    assert many.texts == ["199"]


def test_the_default_pause_is_short_and_a_weight_typed_in_it_is_one_design():
    """The weight box as the Design tab wires it (TypingPause then with_typed): "3", "3.", "3.5" typed
    within PAUSE_S are one set of weights, with p_e 3.5."""
    assert 0.3 <= PAUSE_S <= 1.5
    w = load_weights("paper-calibrated")
    designs: list = []
    done = threading.Event()
    pause = TypingPause()

    def take(text) -> None:
        designs.append(with_typed(P_E, w, text))
        done.set()

    for text in ("3", "3.", "3.5"):
        pause.typed(P_E.label, text, take)
        time.sleep(0.02)
    assert done.wait(PAUSE_S + 5.0)
    time.sleep(PAUSE_S)  # deliberate: past another pause, nothing more
    assert len(designs) == 1 and designs[0].vector("state", 12)[6] == 3.5


def test_the_history_names_the_weight_that_changed():
    w = load_weights("paper-calibrated")
    v_e = SLIDERS["velocity weight v_e [s/m]"]
    a, b = with_typed(P_E, w, "5"), with_typed(v_e, w, "5")
    assert changed_groups(a, w) == [f"position weight p_e [1/m] {box_text(P_E, w)} -> 5"]
    assert changed_groups(b, w) == [f"velocity weight v_e [s/m] {box_text(v_e, w)} -> 5"]
    assert changed_groups(w, w) == []
    every = dataclasses.replace(w, input_rate=tuple(2.0 * w.vector("input_rate", 4)))  # a whole group: its title
    assert changed_groups(every, w) == ["Input-increment weight per actuator [1/rad]"]
