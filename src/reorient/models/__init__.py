"""Physics of each system: parameters (frozen dataclasses) and kinematics/dynamics kernels."""
