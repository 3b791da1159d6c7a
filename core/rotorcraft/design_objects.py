"""The helicopter's design family as systems for other tools (core.multirate.design_objects, on its linearization
core.rotorcraft.design.linearize): each grid point's design plant and controller as periodic systems, as
python-control objects, and as a MATLAB ``.mat`` (or ``.npz``) file; the fields in docs/design-export.md.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from core.multirate import design_objects as _objects
from core.multirate.design_objects import DESIGN_SUFFIXES
from core.rotorcraft.design import linearize
from core.rotorcraft.family import DesignFamily

__all__ = ["design_systems", "design_arrays", "write_design", "read_design", "DESIGN_SUFFIXES"]


def design_systems(family: DesignFamily) -> tuple[_objects.GridPointSystems, ...]:
    """Every grid point's systems (core.multirate.design_objects.design_systems): the design plant rebuilt
    from the family's trims, the controller as designed."""
    return _objects.design_systems(family, linearize)


def design_arrays(family: DesignFamily) -> dict[str, Any]:
    """The design file's fields (core.multirate.design_objects.design_arrays)."""
    return _objects.design_arrays(family, linearize)


def write_design(family: DesignFamily, path: str | os.PathLike) -> Path:
    """Write the design file (core.multirate.design_objects.write_design: ``.mat`` or ``.npz``)."""
    return _objects.write_design(family, path, linearize)


def read_design(path: str | os.PathLike) -> dict[str, Any]:
    """A design file read back (core.multirate.design_objects.read_design); never unpickles."""
    return _objects.read_design(path)
