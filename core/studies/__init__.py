"""Studies made of many designs and flights.

- ``sweep``            the GPS-period sweep (``mrtrack sweep``)
- ``calibration``      H2 weights whose normalized Table 1 matches a target (``mrtrack calibrate``)
- ``noise_rejection``  what the sensor noise alone does to a design's flight
- ``campaign``         Monte Carlo robustness campaigns on Dask
- ``checks``           the linearization property (Theorem IV.1) and the velocity implementation, checked in flight
"""
