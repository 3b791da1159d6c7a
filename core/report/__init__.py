"""The paper's results as payloads, figures and a document (what the command line writes).

- ``progress``       a progress bar on stderr for long designs
- ``lti_check``      the single-rate Table 1 point as a standard LTI problem (python-control), a cross-check
- ``payloads``       Table 1, run summaries, the Theorem III.3 / linearization checks and certificates as JSON
- ``figures``        the Fig. 6-8 and Table 1 figures of given runs (matplotlib Figures)
- ``paper_figures``  designs and flies the paper's missions and writes the figure files and Table 1 CSV
- ``reproduction``   the reproduction document (``mrtrack reproduce``)

The public names below (``__all__``) are imported from their modules on first use (core.faces):
``import core.report`` stays cheap. docs/api.md shows each of them.
"""

from core.faces import lazy_face

#: module (relative to this package) -> the public names it defines
_FROM = {
    "reproduction": ("reproduction_numbers", "write_reproduction"),
    "payloads": ("table1_payload", "run_summary"),
    "figures": ("run_figure", "table1_figure", "sweep_figure"),
    "lti_check": ("lti_h2_norm",),
    "progress": ("terminal_progress",),
}

__all__ = [name for names in _FROM.values() for name in names]
__getattr__, __dir__ = lazy_face(__name__, _FROM)
