"""Closed forms: holonomy, integrals of the momentum constraint, the motor template."""
