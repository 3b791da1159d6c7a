"""multirate-tracking core library: periodic systems, periodic H2 synthesis,
the multi-rate regulator structure, gain scheduling, the rotorcraft model,
simulation and reports. No GUI or web imports here, ever.

Importing it changes nothing in the process: the entry points limit the BLAS
threads themselves (core.threads.limit_blas_threads)."""

__version__ = "0.1.0"
