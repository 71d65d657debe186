"""Physical constants shared by the models (SI)."""

#: standard gravity (m/s^2), as defined by the CGPM (1901)
G_EARTH = 9.80665
