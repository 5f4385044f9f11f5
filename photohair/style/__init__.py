"""photohair.style: the full head of hair from a sketch (paper Section 3).

* :mod:`~photohair.style.examples`    example strokes -> rooted, solved example strands
* :mod:`~photohair.style.clamps`      drawn root directions, curl sides and head frames at the roots
* :mod:`~photohair.style.interpolate` Section 3.4, example parameters over the guides
* :mod:`~photohair.style.volume`      Section 3.5, layered-hull volume and cutting
* :mod:`~photohair.style.shape_model` the shape model's guides: blended drawn shapes held
* :mod:`~photohair.style.strands`     render strands interpolated from the guides
* :mod:`~photohair.style.directions`  clamp directions: root tilt, direction strokes (issue 16)
* :mod:`~photohair.style.partings`    partings: tilt away, no blend across, a line of scalp
* :mod:`~photohair.style.project_head` the project's head, scalp and colour, cached
* :mod:`~photohair.style.hairstyle`   the Hairstyle and the plain build of the paper
* :mod:`~photohair.style.updo`        ties, tails and braids (issue 16: ``ponytail``, ``tail``,
  ``braid``)
* :mod:`~photohair.style.stroke_checks` a stroke checked on the head when it is drawn
* :mod:`~photohair.style.build`       ``build_hairstyle(project) -> Hairstyle``: the plain build
  or the tied one
"""

from photohair.style.build import build_hairstyle
from photohair.style.examples import ExampleStrand, locate_root, solve_example
from photohair.style.hairstyle import Hairstyle, hair_colour
from photohair.style.interpolate import blend_params, interpolate_params, interpolation_weights
from photohair.style.stroke_checks import check_stroke

__all__ = ["Hairstyle", "build_hairstyle", "solve_example", "ExampleStrand", "locate_root",
           "interpolate_params", "interpolation_weights", "blend_params", "hair_colour",
           "check_stroke"]
