"""Unit conversions of the Python side: the same numbers as src/units.rs (tests/python/test_units.py
checks that they agree, and agree with the mmHg factor in the generated modelDescription XML)."""

MMHG = 133.322387415  # 1 mmHg in Pa
ML = 1e-6  # 1 ml in m^3
DYN_PER_CM = 1e-3  # 1 dyn/cm in N/m
