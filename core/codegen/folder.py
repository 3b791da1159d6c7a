"""Reading a controller folder that someone else may have prepared (``simulate --controller DIR``).

Every file is read through :func:`read_file`: a regular file only (opened without following a
symbolic link and without blocking on a FIFO), its size checked with ``os.fstat`` on the opened
file against a limit before reading, and at most limit + 1 bytes read. JSON is parsed by
:func:`parse_json` after its bracket depth is checked against :data:`MAX_JSON_DEPTH`.

:func:`read_sources` reads the two C files the simulator compiles and checks them:

- the header must be the one export-controller writes (the template of core.codegen.c_source with
  its fields filled: sizes, periods, version, hash), so its sizes and its MRTRACK_DESIGN_HASH are
  read from it as the compiler reads them;
- the source's preprocessing directives may include only ``"mrtrack_controller.h"`` and the C99
  standard headers, and may not redefine the tables' names (:func:`check_directives`);
- the design hash is recomputed from the source's tables (core.codegen.export.tables_hash) and must
  equal the header's: an edited coefficient is refused, naming both hashes.

core.codegen.build compiles the very bytes read here, copied into a private folder.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.codegen import c_source
from core.codegen.c_tables import array, flag, num, tables_hash
from core.errors import InputError

__all__ = ["MAX_HEADER_BYTES", "MAX_SOURCE_BYTES", "MAX_JSON_BYTES", "MAX_MISSION_BYTES", "MAX_JSON_DEPTH",
           "STANDARD_HEADERS", "Sources", "read_file", "parse_json", "check_directives", "is_verbatim", "read_sources"]

#: mrtrack_controller.h is about 8 KB
MAX_HEADER_BYTES = 1 << 20
#: mrtrack_controller.c is 1.9 MB for the paper's schedule (h = 20), about 9.4 MB at the 100-tick limit
MAX_SOURCE_BYTES = 32 << 20
#: coefficients.json is 2.1 MB for the paper's schedule, about 10.6 MB at the 100-tick limit
MAX_JSON_BYTES = 64 << 20
#: a mission TOML file named by the export (core.flight.mission's own limit is the same order)
MAX_MISSION_BYTES = 1 << 20
#: the export's coefficients.json nests 6 deep
MAX_JSON_DEPTH = 64
#: the C99 standard headers: the only ones an exported source may include besides its own header
STANDARD_HEADERS = frozenset(f"{n}.h" for n in (
    "assert", "complex", "ctype", "errno", "fenv", "float", "inttypes", "iso646", "limits", "locale", "math",
    "setjmp", "signal", "stdarg", "stdbool", "stddef", "stdint", "stdio", "stdlib", "string", "tgmath", "time",
    "wchar", "wctype"))
HEADER, SOURCE = "mrtrack_controller.h", "mrtrack_controller.c"


def read_file(folder: str | Path, name: str, limit: int) -> bytes:
    """The bytes of ``folder/name``: a regular file of at most ``limit`` bytes (InputError naming the
    file, its size and the limit otherwise; a symbolic link, FIFO or device is refused unopened or
    unread)."""
    path = Path(folder) / name
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError(f"{path} is missing: export the controller with mrtrack export-controller") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise InputError(f"{path} is a symbolic link: only regular files are read") from None
        raise InputError(f"{path} cannot be opened ({exc.strerror or exc})") from None
    with os.fdopen(fd, "rb") as f:
        info = os.fstat(f.fileno())
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"{path} is not a regular file (a FIFO, device or folder): only regular files are read")
        if info.st_size > limit:
            raise InputError(f"{path} has {info.st_size} bytes, over the limit of {limit} bytes")
        data = f.read(limit + 1)
    if len(data) > limit:
        raise InputError(f"{path} grew past the limit of {limit} bytes while it was read")
    return data


_JSON_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.S)


def json_depth(data: bytes, chunk: int = 1 << 22) -> int:
    """The deepest nesting of [ and { in the JSON text ``data`` (brackets inside strings not counted),
    counted chunk by chunk so that memory stays a few times ``chunk``."""
    text = _JSON_STRING.sub(b"", data)
    deepest, depth = 0, 0
    for start in range(0, len(text), chunk):
        part = np.frombuffer(text, dtype=np.uint8, count=min(chunk, len(text) - start), offset=start)
        step = (np.isin(part, _OPEN).astype(np.int32) - np.isin(part, _CLOSE)).cumsum(dtype=np.int64) + depth
        deepest, depth = max(deepest, int(step.max())), int(step[-1])
    return deepest


_OPEN, _CLOSE = np.array([ord("["), ord("{")], dtype=np.uint8), np.array([ord("]"), ord("}")], dtype=np.uint8)


def parse_json(data: bytes, where: str, limit: int = MAX_JSON_DEPTH):
    """``data`` parsed as JSON, refused (InputError) when it nests deeper than ``limit`` or is not JSON."""
    depth = json_depth(data)
    if depth > limit:
        raise InputError(f"{where} nests {depth} levels deep, over the limit of {limit}")
    try:
        return json.loads(data)
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{where} is not JSON ({str(exc)[:200]})") from None


# -- the C files ------------------------------------------------------------------------------------------
_COMMENT_OR_LITERAL = re.compile(r"//[^\n]*|/\*.*?\*/|\"(?:[^\"\\\n]|\\.)*\"|'(?:[^'\\\n]|\\.)*'", re.S)
_TRIGRAPH = re.compile(r"\?\?[=/'()!<>\-]")
_DIRECTIVE = re.compile(r"^[ \t]*(?:#|%:)[ \t]*(\w*)(.*)$", re.M)
_ALLOWED_DIRECTIVES = {"define", "if", "ifdef", "ifndef", "elif", "else", "endif", "include", "pragma", "error",
                       "line", ""}


def strip_comments(text: str) -> str:
    """``text`` with each comment replaced by one space, as translation phase 3 does (literals kept)."""
    return _COMMENT_OR_LITERAL.sub(lambda m: " " if m.group(0)[0] == "/" else m.group(0), text)


def _text_of(name: str, data: bytes) -> str:
    """``data`` as ASCII text with none of the constructs that hide a directive (InputError otherwise)."""
    bad = re.search(rb"[^\x20-\x7e\n\t]", data)
    if bad:
        line = data[:bad.start()].count(b"\n") + 1
        raise InputError(f"{name} line {line}: byte {bad.group(0)!r} is not allowed (printable ASCII, tab and "
                         "newline only)")
    text = data.decode("ascii")
    for pattern, what in ((_TRIGRAPH, "a trigraph"), (re.compile(r"\\\n"), "a line continuation")):
        m = pattern.search(text)
        if m:
            line = text[:m.start()].count("\n") + 1
            raise InputError(f"{name} line {line}: {what} ({m.group(0)!r}) is not allowed")
    return text


def check_directives(name: str, data: bytes) -> str:
    """The comment-stripped text of the C file ``name``, after refusing (InputError naming the line)
    any ``#include`` other than ``"mrtrack_controller.h"`` or a C99 standard header, any other
    directive that reads a file (``#include_next``, ``#import``, ``#embed``, ``#pragma ... dependency``,
    ``__has_include``, ``_Pragma``), ``#undef``, and a macro named like the tables (``mrtrack_...``)."""
    text = strip_comments(_text_of(name, data))
    for word in ("_Pragma", "__has_include"):
        m = re.search(rf"\b{word}\b", text)
        if m:
            raise InputError(f"{name} line {text[:m.start()].count(chr(10)) + 1}: {word} is refused in an "
                             "exported controller")
    for m in _DIRECTIVE.finditer(text):
        line = text[:m.start()].count("\n") + 1
        directive, rest = m.group(1), m.group(2).strip()
        _check_directive(name, line, directive, rest)
    return text


def _check_directive(name: str, line: int, directive: str, rest: str) -> None:
    where = f"{name} line {line}: #{directive} {rest}".rstrip()
    if directive not in _ALLOWED_DIRECTIVES:
        raise InputError(f"{where}: the directive #{directive} is not allowed in an exported controller")
    if directive == "include":
        if rest == f'"{HEADER}"' or (rest.startswith("<") and rest.endswith(">") and rest[1:-1] in STANDARD_HEADERS):
            return
        raise InputError(f"{where}: refused; an exported controller includes only \"{HEADER}\" and the C99 "
                         "standard headers (<math.h>, ...)")
    if directive == "pragma" and re.search(r"\bdependency\b", rest):
        raise InputError(f"{where}: refused; #pragma dependency reads another file")
    if directive == "define" and re.match(r"mrtrack_", rest):
        raise InputError(f"{where}: refused; a macro may not rename the controller's tables or functions "
                         "(mrtrack_...)")


def _template_pattern(template: str, fields: dict[str, str]) -> re.Pattern:
    """A regex matching ``template`` with each ``@NAME@`` field a group of the pattern ``fields[NAME]``."""
    parts, pos, seen = [], 0, set()
    for m in re.finditer(r"@([A-Z_]+)@", template):
        parts.append(re.escape(template[pos:m.start()]))
        key = m.group(1)
        parts.append(f"(?P={key})" if key in seen else f"(?P<{key}>{fields[key]})")
        seen.add(key)
        pos = m.end()
    parts.append(re.escape(template[pos:]))
    return re.compile("".join(parts) + r"\Z")


_INT, _REAL = r"[0-9]{1,4}", r"-?[0-9][0-9.e+\-]{0,30}"
_HEADER_PATTERN = _template_pattern(c_source.HEADER, {
    "VERSION": r"[0-9A-Za-z.+\-]{1,40}", "FORMAT": _INT, "DESIGN_HASH": r"[0-9a-f]{64}",
    "DESIGN_TEXT": r"(?:(?!\*/)[\x20-\x7e]){0,1000}", "NK": _INT, "NYM": _INT, "NE": _INT, "NU": _INT, "H": _INT,
    "NSEG": _INT, "BASE_PERIOD": _REAL, "POSITION_PERIOD": _REAL})


_TABLE = r"[\s{},0-9.e+\-]*"
_SOURCE_PATTERN = _template_pattern(c_source.SOURCE, {
    "VERSION": r"[0-9A-Za-z.+\-]{1,40}", "DESIGN_HASH": r"[0-9a-f]{64}", "ALPHA_LO": _REAL, "ALPHA_HI": _REAL,
    **{k: _TABLE for k in ("U_LO", "U_HI", "C_ER", "GZ", "G", "GM", "OM", "OMEGA", "COEFF", "U_TRIM")},
    "SEGMENTS": r"[\s{},.=A-Za-z_0-9+\-]*"})


def is_verbatim(source: bytes) -> bool:
    """Whether the C source is the template export-controller fills, unchanged outside its tables."""
    try:
        return _SOURCE_PATTERN.match(source.decode("ascii")) is not None
    except UnicodeDecodeError:
        return False


@dataclass(frozen=True)
class Sources:
    """The two C files of an export as read (their exact bytes, compiled as they are), with the sizes
    (nK, nYM, nE, nU, h) and the design hash the header declares, which the tables were checked to give;
    ``verbatim``: the source's code outside the tables is the template's (:func:`is_verbatim`)."""

    header: bytes
    source: bytes
    sizes: tuple[int, int, int, int, int]
    format: int
    design_hash: str
    verbatim: bool


def read_sources(folder: str | Path) -> Sources:
    """The checked C files of the export in ``folder`` (module docstring); InputError naming what is wrong."""
    p = Path(folder)
    if not p.is_dir():
        raise InputError(f"{p} is not a folder holding an exported controller")
    header = read_file(p, HEADER, MAX_HEADER_BYTES)
    source = read_file(p, SOURCE, MAX_SOURCE_BYTES)
    check_directives(HEADER, header)
    m = _HEADER_PATTERN.match(_text_of(HEADER, header))
    if m is None:
        raise InputError(f"{p / HEADER} is not the header export-controller writes (edited, or of another "
                         "version): export again")
    nK, nym, ne, nu, h = (int(m.group(k)) for k in ("NK", "NYM", "NE", "NU", "H"))
    sizes = (nK, nym, ne, nu, h)
    stated = m.group("DESIGN_HASH")
    text = check_directives(SOURCE, source)
    derived = _tables_hash(text, sizes)
    if derived != stated:
        raise InputError(f"{p / SOURCE}: its tables hash to {derived}, but {HEADER} states MRTRACK_DESIGN_HASH "
                         f"{stated}: the C files were edited; export again")
    return Sources(header=header, source=source, sizes=sizes, format=int(m.group("FORMAT")), design_hash=stated,
                   verbatim=is_verbatim(source))


#: the tables of the hash: (the template field, its C element type, its shape from the sizes)
def _table_shapes(sizes: tuple[int, int, int, int, int]) -> dict[str, tuple[str, tuple[int, ...]]]:
    nK, nym, ne, nu, h = sizes
    nz, ny, nout = nK + nym + ne, nym + ne, nK + nu
    return {"ALPHA_LO": ("d", ()), "ALPHA_HI": ("d", ()), "U_LO": ("d", (nu,)), "U_HI": ("d", (nu,)),
            "C_ER": ("d", (ne, nym)), "GZ": ("d", (h, nz)), "G": ("b", (h, ny)), "GM": ("b", (h, nym)),
            "OM": ("b", (h, nu)), "OMEGA": ("d", (h, nu)), "COEFF": ("d", (h, nz, 3 * nout))}


def _declaration(field: str) -> str:
    """The declaration of the table ``field`` in the source template, up to its initializer."""
    m = re.search(rf"^(static const [^\n=]*= )@{field}@;$", c_source.SOURCE, re.M)
    assert m, field
    return m.group(1)


_NUMBER_BODY = re.compile(r"[\s{},0-9.e+\-]*")


def _table(text: str, field: str, kind: str, shape: tuple[int, ...]) -> np.ndarray:
    """The table ``field`` of the comment-stripped source, refused unless it is written as the export
    writes it (one declaration, every number Python's shortest repr, the array's own braces)."""
    decl = _declaration(field)
    found = [m.start() for m in re.finditer(re.escape(decl), text)]
    name = decl.split("[")[0].split()[-1].split("=")[0].strip()
    if len(found) != 1:
        raise InputError(f"{SOURCE}: {len(found)} declarations of the table {name}, not 1: export again")
    start = found[0] + len(decl)
    end = text.find(";", start)
    body = text[start:end]
    if end < 0 or not _NUMBER_BODY.fullmatch(body):
        raise InputError(f"{SOURCE}: the table {name} holds more than numbers: export again")
    tokens = re.findall(r"[^\s{},]+", body)
    want = int(np.prod(shape)) if shape else 1
    if len(tokens) != want:
        raise InputError(f"{SOURCE}: the table {name} holds {len(tokens)} numbers, not {want}: export again")
    if not all((_FLAG if kind == "b" else _DECIMAL).fullmatch(t) for t in tokens):
        raise InputError(f"{SOURCE}: the table {name} holds a number that is not a decimal C and Python read "
                         f"alike ({'0 or 1' if kind == 'b' else 'digits, a point, an exponent; no octal'}): export again")
    values = np.array([float(t) for t in tokens], dtype=np.float64)
    arr = values.reshape(shape) if shape else values[0]
    canonical = array(arr, num if kind == "d" else flag) if shape else num(float(arr))
    if _braces(canonical) != _braces(body):
        raise InputError(f"{SOURCE}: the table {name} is not laid out as export-controller writes it (one brace "
                         "per row): export again")
    return arr


#: a decimal constant that C and Python read as the same double: no octal (leading 0 of an integer), an
#: integer short enough to be exact
_DECIMAL = re.compile(r"-?(?:(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:e[+\-]?[0-9]{1,4})?|[0-9]+e[+\-]?[0-9]{1,4}|0|[1-9][0-9]{0,14})")
_FLAG = re.compile(r"[01]")


def _braces(body: str) -> str:
    """An initializer's structure: every number written 0, whitespace dropped."""
    return re.sub(r"[^{},]+", "0", re.sub(r"\s+", "", body))


def _tables_hash(text: str, sizes: tuple[int, int, int, int, int]) -> str:
    """The design hash of the tables in the comment-stripped source ``text`` (export.tables_hash)."""
    t = {field: _table(text, field, kind, shape) for field, (kind, shape) in _table_shapes(sizes).items()}
    return tables_hash(sizes, stacked=t["COEFF"], gz=t["GZ"], omega=t["OMEGA"], u_lo=t["U_LO"], u_hi=t["U_HI"],
                       alpha=(float(t["ALPHA_LO"]), float(t["ALPHA_HI"])), C_er=t["C_ER"], g=t["G"], gm=t["GM"],
                       om=t["OM"])
