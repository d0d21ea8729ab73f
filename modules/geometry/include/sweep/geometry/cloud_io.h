#pragma once
// Point cloud files: PCD (PCL's format, v0.7) and vertex-only PLY.

#include <string>

#include "sweep/geometry/types.h"

namespace sweep::geometry {

/// How LoadCloud treats points with a NaN or infinite coordinate.
struct CloudLoadOptions {
  /// true (default, docs/formats.md#cloud): points with NaN/infinite coordinates are dropped
  /// and counted (organised PCL/Kinect clouds mark missing pixels with NaN); a cloud with no
  /// valid point at all is still an error. false: any such point is an error (sweep::Error
  /// naming the file and the count).
  bool drop_non_finite = true;
  /// When set, receives the number of points dropped as non-finite.
  std::size_t* invalid_points = nullptr;
};

/// Reads a point cloud. `.pcd`: DATA ascii, binary and binary_compressed (LZF); fields x y z,
/// optional normal_x normal_y normal_z, optional rgb (packed float) or rgba (packed uint32);
/// other fields are skipped. `.ply`: format ascii 1.0 or binary_little_endian 1.0, the
/// `vertex` element with x y z, optional nx ny nz and red green blue (uchar); a face element
/// is ignored. Coordinates in the file's units (metres by convention), frame as stored.
/// Throws sweep::Error(kInvalidArgument) naming the file and the problem (missing file, unknown
/// extension or format, missing x/y/z, truncated data, non-finite points unless dropped);
/// a normal of zero length or a non-finite normal drops all normals with a warning.
PointCloud LoadCloud(const std::string& path, const CloudLoadOptions& options = {});

/// Writes a binary little-endian PLY: x y z (float), nx ny nz (float) when the cloud has
/// normals, red green blue (uchar) when it has colours. Throws sweep::Error naming the file
/// when it cannot be written or when normals/colors are present but not one per point.
void SaveCloudPly(const std::string& path, const PointCloud& cloud);

}  // namespace sweep::geometry
