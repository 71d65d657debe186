"""Named parameter sets taken from the source documents (README, "Sources"), with where each
number comes from."""

from __future__ import annotations

from reorient.models.planar import PlanarTwoBody


def machairas_quadruped(appendage_mass: float = 1.5, appendage_length: float = 0.4,
                        hinge_offset: float = 0.4, body_inertia: float = 2.0) -> PlanarTwoBody:
    """The planar tail paper, sec. 5 base case: m0 = 30 kg, I0 = 2 kg m², point-mass tail m1 = 1.5 kg,
    I1 = 0, l = r = 0.4 m (captions of Figs. 1-5). Keywords vary one parameter as the
    studies do."""
    return PlanarTwoBody.point_mass_tail(30.0, body_inertia, appendage_mass, hinge_offset,
                                         appendage_length)
