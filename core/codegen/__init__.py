"""The deployable controller: the Eq. 23 gain-scheduled controller of a design family as portable C99.

- core.codegen.export: the controller's tables from a DesignFamily and a Mission (the arrays the
  compiled flight loop uses), the refusal of what cannot be exported, and the files written:
  ``mrtrack_controller.h`` / ``.c``, ``coefficients.json``, ``README.md`` and the manifest
  ``mrtrack-export.json``, never through a link or into a FIFO, never over a file it did not write;
- core.codegen.folder: reading a folder to be flown, with size and depth limits, regular files only,
  the C files' directives checked and the design hash recomputed from the C tables;
- core.codegen.c_source: the C text, which mirrors the compiled Python step operation by operation;
- core.codegen.build: the system C compiler (strict check, a shared library cached by content hash)
  and :class:`core.codegen.build.CController`, the library loaded for core.flight.simulate.simulate's
  ``controller=`` (the C step in place of the numba one, in the same compiled flight loop).

The user guide is docs/controller.md.

The public names below (``__all__``) are imported from their modules on first use (core.faces):
``import core.codegen`` stays cheap. docs/api.md shows each of them.
"""

from core.faces import lazy_face

#: module (relative to this package) -> the public names it defines
_FROM = {
    "export": ("ControllerTables", "check_exportable", "check_export_folder", "controller_tables", "controller_hash",
               "write_controller", "export_controller", "read_export", "design_config_from_record"),
    "c_tables": ("tables_hash",),
    "build": ("CController",),
}

__all__ = [name for names in _FROM.values() for name in names]
__getattr__, __dir__ = lazy_face(__name__, _FROM)
