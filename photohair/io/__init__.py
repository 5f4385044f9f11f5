"""photohair.io: project files (versioned JSON) and hair exports (USD, Alembic, .hair, PLY, OBJ).

``project`` holds the :class:`Project` type (what the user drew and chose, issue 4 part 7),
``stroke`` its strokes (the kinds, views and parameters of format version 2, issue 16),
``project_file`` its atomic, validated JSON file, ``schema`` the format's JSON Schema (the one
source of its limits), ``atomic`` whole-or-absent output folders; ``exports`` writes solved strands
for other tools (issue 4 part 9) through one module per format (``usd``, ``alembic``, ``cyhair``,
``polylines``; ``curves`` checks the input and holds the file frame), and ``hairstyle_export``
writes a built Hairstyle in the head mesh file's own frame (issue 13).
See docs/io.md for the file format and the units and axes of each export.
"""

from photohair.io.curves import FileFrame
from photohair.io.exports import (
    HairFileData,
    export_hair,
    read_hair_file,
    write_hair_file,
    write_obj,
    write_alembic,
    write_ply,
    write_usd,
)
from photohair.io.hairstyle_export import export_frame, export_hairstyle
from photohair.io.project import (FORMAT_VERSION, STROKE_KINDS, VIEWS, FaceSphere, PhotoBlock,
                                  Project, Settings, Stroke, new_stroke_id)
from photohair.io.project_file import (
    migrate_v1,
    autosave_path,
    discard_autosave,
    file_fingerprint,
    find_recovery,
    load_project,
    missing_files,
    project_from_dict,
    project_to_dict,
    save_project,
    write_autosave,
)

__all__ = [
    "Project", "Stroke", "FaceSphere", "Settings", "PhotoBlock", "FORMAT_VERSION", "STROKE_KINDS",
    "VIEWS", "migrate_v1",
    "load_project", "save_project", "project_to_dict", "project_from_dict", "missing_files",
    "new_stroke_id", "autosave_path", "write_autosave", "find_recovery", "discard_autosave",
    "file_fingerprint",
    "export_hair", "read_hair_file", "HairFileData", "write_usd", "write_hair_file",
    "write_ply", "write_obj", "write_alembic", "FileFrame", "export_frame", "export_hairstyle",
]
