"""Trajectories and controllers: callables u = controller(t, x)."""
