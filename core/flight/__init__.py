"""Flying a design (paper Sec. V.E): missions, turbulence, the compiled closed loop, simulation, metrics.

- ``mission``     missions: trimming-trajectory segments as one reference
- ``turbulence``  Dryden gusts
- ``loop``        the closed loop's ticks, compiled (sensors, the Eq. 23 controller, the truth model)
- ``simulate``    closed-loop nonlinear simulation with multi-rate sensors (SimSettings, SimResult)
- ``metrics``     tracking metrics of a flown run
"""
