"""multirate-tracking core library: periodic systems, periodic H2 synthesis,
the multi-rate regulator structure, gain scheduling, the rotorcraft model,
simulation and reports. No GUI or web imports here, ever."""

import os as _os

# Every matrix here is small (at most a few dozen rows): a threaded BLAS only
# adds hand-off cost, and on a loaded 2-core machine OpenBLAS's spinning
# threads made a design family 5x slower (1.1 s against 0.25 s, measured).
# This takes effect when core is imported before numpy; set the variables
# yourself to override it.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
