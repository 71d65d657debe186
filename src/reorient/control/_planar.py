"""Indices into the planar state ``[theta, q, theta_dot, q_dot]`` (reorient.models.planar)."""

THETA, Q, THETA_DOT, Q_DOT = range(4)
