"""The paper's results as payloads, figures and a document (what the command line writes).

- ``progress``       a progress bar on stderr for long designs
- ``lti_check``      the single-rate Table 1 point as a standard LTI problem (python-control), a cross-check
- ``payloads``       Table 1, run summaries, the Theorem III.3 / linearization checks and certificates as JSON
- ``figures``        the Fig. 6-8 and Table 1 figures of given runs (matplotlib Figures)
- ``paper_figures``  designs and flies the paper's missions and writes the figure files and Table 1 CSV
- ``reproduction``   the reproduction document (``mrtrack reproduce``)
"""
