"""The hair fiber as an inextensible elastic (Kirchhoff) rod: parameters and batched statics.

Bertails et al. 2005/2006 (the physics the paper drives): a strand is clamped at the scalp, has a
natural curvature, an elliptic cross-section, a Young's modulus and a density, and hangs under
gravity against the head.  ``solve_statics`` finds the stable rest shape of many strands at once.
"""

from photohair.strand.params import StrandParams
from photohair.strand.obstacles import HullEnvelope, SignedDistanceObstacle, SphereObstacle
from photohair.strand.statics import StaticsResult, helix_points, solve_statics, strand_energies

__all__ = ["StrandParams", "solve_statics", "StaticsResult", "SignedDistanceObstacle",
           "HullEnvelope", "SphereObstacle", "helix_points", "strand_energies"]
