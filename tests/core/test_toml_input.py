"""core.toml_input: the one reader of every input file (the prologue and the field tables), and that each
file kind's parser goes through it."""

from __future__ import annotations

import ast
import math

import pytest

from core.errors import InputError
from core.toml_input import KINDS, MAX_DEPTH, Field, check_table, parse_toml
from tests.support.paths import ROOT

FIELDS = {"speed": Field("number", True), "gains": Field("numbers"), "grid": Field("number list"),
          "seed": Field("integer"), "name": Field("string"), "noise": Field("bool"), "extra": Field("table"),
          "segment": Field("tables"), "free": Field()}


def test_a_good_table_comes_back_as_it_is():
    table = {"speed": 1.5, "gains": [1, 2.0], "grid": [], "seed": 3, "name": "x", "noise": False, "extra": {},
             "segment": [{}], "free": [[1]]}
    assert check_table(table, FIELDS, "f.toml") is table
    assert check_table({"speed": 1, "gains": 2.0}, FIELDS, "f.toml")["gains"] == 2.0


@pytest.mark.parametrize("table, message", [
    ({"sped": 1.0}, "f.toml: [s] unknown key 'sped': did you mean speed?"),
    ({"speed": 1.0, "zzz": 1}, "f.toml: [s] unknown key 'zzz': valid keys are speed, gains"),
    ({"name": "x"}, "f.toml: [s] lacks 'speed'"),
    ({"speed": "1"}, "f.toml: [s] speed = '1' must be a number"),
    ({"speed": True}, "f.toml: [s] speed = True must be a number"),
    ({"speed": math.nan}, "f.toml: [s] speed = nan must be a finite number"),
    ({"speed": 1.0, "gains": math.inf}, "f.toml: [s] gains = inf must be a finite number"),
    ({"speed": 1.0, "gains": []}, "gains = [] must be a number or an array of numbers"),
    ({"speed": 1.0, "gains": [1, "a"]}, "must be a number or an array of numbers"),
    ({"speed": 1.0, "grid": 1.0}, "grid = 1.0 must be an array of numbers"),
    ({"speed": 1.0, "seed": 1.5}, "seed = 1.5 must be a whole number"),
    ({"speed": 1.0, "seed": False}, "seed = False must be a whole number"),
    ({"speed": 1.0, "name": 3}, "name = 3 must be a string"),
    ({"speed": 1.0, "noise": "yes"}, "noise = 'yes' must be true or false"),
    ({"speed": 1.0, "extra": [1]}, "extra = [1] must be a table"),
    ({"speed": 1.0, "segment": [1]}, "segment = [1] must be an array of tables"),
])
def test_each_bad_entry_is_named_with_the_file_and_the_table(table, message):
    with pytest.raises(InputError) as exc:
        check_table(table, FIELDS, "f.toml", "[s] ")
    assert message in str(exc.value) and str(exc.value).startswith("f.toml: [s] ")


def test_a_value_that_is_not_a_table_and_an_unknown_kind_are_refused():
    with pytest.raises(InputError, match=r"f.toml: \[s\] 3 must be a table"):
        check_table(3, FIELDS, "f.toml", "[s] ")
    with pytest.raises(ValueError, match="not one of"):
        Field("float")
    assert set(KINDS) >= {"number", "numbers", "string", "bool", "table"}


def test_the_prologue_refuses_size_nul_encoding_and_depth():
    with pytest.raises(InputError, match="exceed the limit of 10"):
        parse_toml("a = 1234567890", "f", 10)
    with pytest.raises(InputError, match="NUL"):
        parse_toml("a = 1\x00", "f", 100)
    with pytest.raises(InputError, match="not UTF-8"):
        parse_toml(b"a = '\xff'", "f", 100)
    with pytest.raises(InputError, match=f"nested deeper than the limit of {MAX_DEPTH}"):
        parse_toml("a = " + "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1), "f", 1000)
    with pytest.raises(InputError, match=f"nested deeper than the limit of {MAX_DEPTH}"):
        parse_toml("a = " + "[" * 5000 + "]" * 5000, "f", 100_000)  # tomllib's recursion, caught


@pytest.mark.parametrize("module", ["core/flight/mission.py", "core/multirate/weight_book.py",
                                    "core/studies/campaign/spec.py", "core/studies/calibration.py",
                                    "app/model/session_file.py"])
def test_every_input_file_parser_reads_through_it(module):
    """Each file kind parses with parse_toml or read_toml and checks its tables with check_table; none
    calls tomllib itself to read a file or writes its own unknown-key loop."""
    tree = ast.parse((ROOT / module).read_text())
    called = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    assert "check_table" in called and called & {"parse_toml", "read_toml"}, module
    loads = [n for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.attr in ("load", "loads")
             and isinstance(n.value, ast.Name) and n.value.id == "tomllib"]
    # session_file's settings_dict parses the text it wrote itself, never a file
    assert len(loads) == (1 if module.endswith("session_file.py") else 0), module
    assert "did_you_mean(key," not in (ROOT / module).read_text(), module
