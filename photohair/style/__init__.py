"""photohair.style: the full head of hair from a sketch (paper Section 3).

* :mod:`~photohair.style.examples`    example strokes -> rooted, solved example strands
* :mod:`~photohair.style.interpolate` Section 3.4, example parameters over the guides
* :mod:`~photohair.style.volume`      Section 3.5, layered-hull volume and cutting
* :mod:`~photohair.style.strands`     render strands interpolated from the guides
* :mod:`~photohair.style.directions`  clamp directions: root tilt, direction strokes (issue 16)
* :mod:`~photohair.style.partings`    partings: tilt away, no blend across, a line of scalp
* :mod:`~photohair.style.hairstyle`   ``build_hairstyle(project) -> Hairstyle``
"""

from photohair.style.directions import check_stroke
from photohair.style.examples import ExampleStrand, locate_root, solve_example
from photohair.style.hairstyle import Hairstyle, build_hairstyle, hair_colour
from photohair.style.interpolate import blend_params, interpolate_params, interpolation_weights

__all__ = ["Hairstyle", "build_hairstyle", "solve_example", "ExampleStrand", "locate_root",
           "interpolate_params", "interpolation_weights", "blend_params", "hair_colour",
           "check_stroke"]
