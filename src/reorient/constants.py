"""Physical constants shared by the models (SI), and the package's numerical thresholds on attitudes."""

#: standard gravity (m/s^2), as defined by the CGPM (1901)
G_EARTH = 9.80665

#: distance |cos(pitch)| below which the ZYX Euler-rate map is treated as singular
EULER_SINGULAR_COS = 1e-9
#: below this |cos(pitch)| a rotation matrix is treated as gimbal-locked by matrix_to_euler
GIMBAL_LOCK_COS = 1e-12
