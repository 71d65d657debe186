"""Compiled (numba) kernels that numpy-level modules must not carry.

A module a user imports for its numpy API (``reorient.control.quintic``,
``reorient.control.motor_limits``, ``reorient.models.stops``, ``reorient.rotations``) never
imports numba: the compiled twin of a formula it needs inside a loop lives here and is imported
by the kernels that call it (or lazily, on first call, by the numpy function that forwards to
it). Every module here is one of :data:`reorient._numba.KERNEL_MODULES`, the list that keys the
disk cache.
"""
