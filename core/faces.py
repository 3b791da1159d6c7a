"""The public face of a sub-package of core: its names, imported from their modules on first use (PEP 562).

A sub-package's ``__init__`` lists, per module, the names it offers::

    from core.faces import lazy_face

    _FROM = {"mission": ("Mission", "load_mission"), "simulate": ("SimSettings", "simulate")}
    __all__ = [name for names in _FROM.values() for name in names]
    __getattr__, __dir__ = lazy_face(__name__, _FROM)

``import core.flight`` then imports none of those modules (nor numpy, nor numba): ``core.flight.simulate``
imports ``core.flight.simulate`` (the module) the first time it is asked for, and keeps the function.

A name may be that of its own module (``simulate`` in ``core.flight.simulate``): the face's name is the
function or class, always, also after the module is imported (which would otherwise set the package's
attribute to the module). The module itself stays where Python keeps it, ``sys.modules``, and
``from core.flight.simulate import CHUNK_TICKS`` reads it as before.

This module imports nothing of core's layers (tests/project/test_layout.py).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any, Callable, Mapping, Sequence


class _Face(types.ModuleType):
    """A package whose exported names are not overwritten by its submodules of the same name."""

    def __setattr__(self, name: str, value: Any) -> None:
        if (isinstance(value, types.ModuleType) and value.__name__ == f"{self.__name__}.{name}"
                and name in self.__dict__.get("_FACE_NAMES", ())):
            return  # the import system binding a submodule over the face's name: keep the name
        super().__setattr__(name, value)


def lazy_face(package: str, exports: Mapping[str, Sequence[str]]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package`` offering ``exports`` (module, relative to the
    package -> the names it defines): a name is imported from its module when first asked for, then kept
    in the package."""
    where = {name: f"{package}.{module}" for module, names in exports.items() for name in names}
    pkg = sys.modules[package]
    vars(pkg)["_FACE_NAMES"] = frozenset(where)
    pkg.__class__ = _Face

    def __getattr__(name: str) -> Any:
        """The exported ``name``, imported from its module; AttributeError for any other name (so that
        ``from package import submodule`` still finds the submodule)."""
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(where[name]), name)
        pkg.__dict__[name] = value
        return value

    def __dir__() -> list[str]:
        """The package's own names and every exported one."""
        return sorted(set(pkg.__dict__) | set(where))

    return __getattr__, __dir__

