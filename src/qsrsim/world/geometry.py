"""The names of the former geometry module, kept for the code that imports them here.

The geometry of the world lives in four modules by role:
:mod:`qsrsim.world.rotations` (matrices, quaternions, Euler angles),
:mod:`qsrsim.world.meshes` (mesh files, trimesh meshes, boxes),
:mod:`qsrsim.world.markers` (surface markers and their face labels) and
:mod:`qsrsim.world.surfaces` (object2's surface, xy relations with
shapely); :mod:`qsrsim.world.library_logs` quiets the model-file
libraries.  New code imports from those modules; this one only
re-exports their names.
"""

from __future__ import annotations

from qsrsim.world.library_logs import LIBRARY_LOGGERS, quiet_libraries
from qsrsim.world.markers import FACE_NORMALS, FACES, Markers, hull_vertices, object1_markers
from qsrsim.world.meshes import Tol, TriangleMesh, all_boxes, body_mesh, read_mesh, shape_mesh
from qsrsim.world.rotations import (
                                    euler_to_matrix,
                                    euler_to_quat,
                                    matrices_to_euler,
                                    matrix_to_euler,
                                    quat_to_matrices,
                                    quat_to_matrix,
)
from qsrsim.world.surfaces import (
                                    FLOOR_BAND,
                                    FLOOR_COS,
                                    GeometryError,
                                    Surface,
                                    container_interior,
                                    object2_surface,
                                    xy_relations,
)

__all__ = ["FACES", "FACE_NORMALS", "FLOOR_BAND", "FLOOR_COS", "LIBRARY_LOGGERS",
           "GeometryError", "Markers", "Surface", "Tol", "TriangleMesh", "all_boxes",
           "body_mesh", "container_interior", "euler_to_matrix", "euler_to_quat",
           "hull_vertices", "matrices_to_euler", "matrix_to_euler", "object1_markers",
           "object2_surface", "quat_to_matrices", "quat_to_matrix", "quiet_libraries",
           "read_mesh", "shape_mesh", "xy_relations"]
