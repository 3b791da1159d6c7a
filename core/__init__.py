"""multirate-tracking core library: periodic systems, periodic H2 synthesis,
the multi-rate regulator structure, gain scheduling, the rotorcraft model,
simulation and reports. No GUI or web imports here, ever."""

__version__ = "0.1.0"
