"""irs_lib: robust trajectory, power and IRS phase design for an IRS-assisted UAV uplink under jamming.

Reproduction of Ji et al., "Robust Trajectory and Communication Design in IRS-Assisted UAV
Communication under Malicious Jamming". One concept a module; see README.md for the map.
"""

__version__ = "0.1.0"
