"""H2 weight presets as TOML files, for any vehicle: the file format, its checks, and a vehicle's shipped book.

A preset is a flat TOML table whose keys are the fields of :class:`core.multirate.structure.H2Weights`; each
value is a number (the same on every channel) or an array with one entry per channel (:data:`CHANNELS`: the
12 error states [v_e, omega_e, p_e, lambda_e], 4 inputs, 4 regulated errors [p_e, psi_e], the plants every
vehicle here designs). A :class:`WeightBook` is one vehicle's: its shipped presets (``weight_presets/NAME.toml``
beside its package) and the range of every channel of each field, in its units (a rotor speed's increment is
not a blade pitch's). A file is untrusted input: an unknown key (with the closest valid one), a value of the
wrong type, length or range is an InputError naming the file, the key and the limit.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path

from core.errors import InputError
from core.multirate.structure import H2Weights
from core.toml_input import Field, check_table, parse_toml

__all__ = ["CHANNELS", "MAX_PRESET_BYTES", "WeightBook", "weights_to_toml"]

#: channel count of every H2Weights field
CHANNELS = {
    "state": 12,
    "integrator": 4,
    "input_rate": 4,
    "process_noise": 12,
    "measurement_noise_std": 12,
    "regulated_noise_std": 4,
    "integrator_noise": 4,
    "increment_noise_std": 12,
}
#: the field table of a weights file (core.toml_input.check_table): each field a number or an array
FIELDS = {key: Field("numbers") for key in CHANNELS}
#: the largest preset file read [bytes]: a preset is a few hundred bytes
MAX_PRESET_BYTES = 64 * 1024


@dataclass(frozen=True)
class WeightBook:
    """One vehicle's presets: the package whose ``weight_presets`` folder ships them and the (lower, upper)
    range of every channel of each field (``ranges``: field -> (lo, hi))."""

    package: str
    ranges: tuple[tuple[str, tuple[float, float]], ...]

    @property
    def range_of(self) -> dict[str, tuple[float, float]]:
        return dict(self.ranges)

    def _folder(self):
        return resources.files(self.package) / "weight_presets"

    def names(self) -> tuple[str, ...]:
        """The shipped presets' names, sorted ("default" first)."""
        names = sorted(p.name[: -len(".toml")] for p in self._folder().iterdir() if p.name.endswith(".toml"))
        return tuple(sorted(names, key=lambda n: (n != "default", n)))

    def check(self, weights: H2Weights) -> H2Weights:
        """``weights`` when every channel of every field lies in its range; an InputError naming the field, the
        channel, the value and the range otherwise."""
        for name, (lo, hi) in self.ranges:
            for c, v in enumerate(weights.vector(name, CHANNELS[name])):
                if not lo <= v <= hi:
                    where = name if len(getattr(weights, name)) == 1 else f"{name}[{c}]"
                    raise InputError(f"{where} = {float(v):.6g} is outside the allowed range [{lo:g}, {hi:g}]")
        return weights

    def from_toml(self, text: str, source: str = "<string>") -> H2Weights:
        """Parse a preset (module docstring)."""
        what = f"weights file {source}"
        data = check_table(parse_toml(text, what, MAX_PRESET_BYTES), FIELDS, what)
        values = {}
        for key, value in data.items():
            items = value if isinstance(value, list) else [value]
            if isinstance(value, list) and len(value) not in (1, CHANNELS[key]):
                raise InputError(f"weights file {source}: {key} has {len(value)} entries; it needs {CHANNELS[key]} "
                                 "(one per channel) or 1")
            values[key] = tuple(float(v) for v in items) if isinstance(value, list) else float(value)
        try:
            weights = H2Weights(**values)
            self.check(weights)
        except InputError as exc:
            raise InputError(f"weights file {source}: {exc}") from exc
        return weights

    def load(self, name_or_path: str) -> H2Weights:
        """A shipped preset by name (:meth:`names`), or a preset TOML file by path."""
        if name_or_path in self.names():
            return self.from_toml((self._folder() / f"{name_or_path}.toml").read_text(), source=name_or_path)
        path = Path(name_or_path)
        if path.suffix != ".toml" or not path.is_file():
            raise InputError(f"weights {name_or_path!r} is neither a preset ({', '.join(self.names())}) nor a "
                             "readable .toml file")
        if path.stat().st_size > MAX_PRESET_BYTES:
            raise InputError(f"weights file {path}: {path.stat().st_size} bytes, the limit is {MAX_PRESET_BYTES}")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"weights file {path}: cannot be read as text ({exc})") from exc
        return self.from_toml(text, source=str(path))

    def matching(self, weights: H2Weights) -> str | None:
        """The name of the shipped preset whose weights are ``weights``, or None (read once, then cached)."""
        return next((name for name, w in _shipped(self) if w == weights), None)


@functools.cache
def _shipped(book: WeightBook) -> tuple[tuple[str, H2Weights], ...]:
    return tuple((name, book.load(name)) for name in book.names())


def weights_to_toml(weights: H2Weights, comment: str = "") -> str:
    """The preset file of ``weights``, headed by ``comment`` (each line as a TOML comment); a book's
    :meth:`WeightBook.from_toml` reads it back to the same weights."""
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    if lines:
        lines.append("")
    for f in fields(H2Weights):
        v = getattr(weights, f.name)
        lines.append(f"{f.name} = {v[0]!r}" if len(v) == 1 else f"{f.name} = [{', '.join(repr(x) for x in v)}]")
    return "\n".join(lines) + "\n"
