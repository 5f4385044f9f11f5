"""photohair.photo: annotating a photograph (paper Section 4; issue 6).

Loading (:mod:`.load`), registration with the side view (:mod:`.registration`), orientation
fields (:mod:`.orientation`), snapping traced strokes to the hair (:mod:`.snap`), the hair
mask (:mod:`.hairmask`) and colour (:mod:`.colour`).  Photo pixels follow OpenCV (x right, y down, pixel centres
at integer coordinates); side-view points are metres, see docs/conventions.md.
"""

from photohair.photo.colour import HairColour, extract_hair_colour, hair_coloured, manual_colour
from photohair.photo.hairmask import hair_mask
from photohair.photo.load import Photo, load_photo, photo_from_array
from photohair.photo.orientation import OrientationField, orientation_field
from photohair.photo.registration import (LandmarkFit, Registration, guess_from_profile_face, register_head_landmarks,
                                         register_landmarks)
from photohair.photo.snap import snap_stroke

__all__ = ["Photo", "load_photo", "photo_from_array", "Registration", "LandmarkFit", "register_landmarks",
           "register_head_landmarks", "guess_from_profile_face", "OrientationField", "orientation_field", "snap_stroke", "hair_mask", "hair_coloured",
           "HairColour", "extract_hair_colour", "manual_colour"]
