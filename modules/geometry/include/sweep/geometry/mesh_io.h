#pragma once
// Readers and writers for triangle meshes and point clouds (the only file access of the
// geometry module). Units are whatever the file uses (metres by project convention).

#include <string>

#include "sweep/geometry/types.h"

namespace sweep::geometry {

/// Loads a triangle mesh from `.obj`, `.ply` (ascii or binary little endian, with a face
/// element) or `.stl` (ascii or binary), chosen by extension (case-insensitive). Polygons are
/// fan-triangulated; STL's unshared corners are welded when bit-identical.
/// Throws sweep::Error (kInvalidArgument) naming the file and the line or element for a
/// missing/unreadable file, a truncated file, an out-of-range or negative face index, a
/// non-finite coordinate, or a mesh without vertices or faces.
TriangleMesh LoadMesh(const std::string& path);

/// Loads a point cloud from `.ply` (vertex element; normals `nx ny nz` and colours
/// `red green blue` when present; faces, if any, are ignored) or `.pcd` (ascii or binary,
/// fields x y z [normal_x normal_y normal_z] [rgb]). Throws sweep::Error naming the file.
PointCloud LoadPointCloud(const std::string& path);

/// True if a `.ply` file declares a face element with at least one face (reads the header only).
bool PlyHasFaces(const std::string& path);

/// Checks a mesh: at least one vertex and one face, indices in range, finite coordinates,
/// vertex_normals empty or one per vertex. `what` names the mesh in the message.
void ValidateMesh(const TriangleMesh& mesh, const std::string& what);

/// Writes a mesh as PLY (binary little endian by default), with vertex normals if present.
void SaveMeshPly(const std::string& path, const TriangleMesh& mesh, bool binary = true);

/// Writes a point cloud as PLY, with normals and colours when present (one per point).
void SavePointsPly(const std::string& path, const PointCloud& cloud, bool binary = true);

}  // namespace sweep::geometry
