"""The multi-rate regulator and its gain scheduling (paper Sec. II.B, III, IV), plant-independent.

- ``structure``   Schedule, the multi-rate structure, Theorem III.3, the H2 plant and local designs (Eq. 5-22)
- ``scheduling``  gain scheduling of periodic controllers and the Eq. 23 controller (Eq. 23-26)
"""
