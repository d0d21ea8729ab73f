#pragma once
// RGB-D scans on disk (docs/formats.md#scan-input): the TUM layout and the generic layout.

#include <string>
#include <vector>

#include "sweep/geometry/image.h"
#include "sweep/geometry/types.h"

namespace sweep::perception {

/// Pinhole intrinsics of the depth camera (pixels); the colour image is registered to it.
struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// One depth (+ colour) frame with its camera-to-world pose X_WC (camera frame: x right,
/// y down, z along the optical axis).
struct ScanFrame {
  std::string depth_path;
  std::string color_path;  ///< empty: no colour
  double stamp = 0;        ///< seconds (TUM) or the frame index (generic layout)
  geometry::Iso3 X_WC = geometry::Iso3::Identity();
  geometry::DepthImage depth;
  geometry::ColorImage color;  ///< empty (width 0) when there is no colour
};

struct Scan {
  CameraIntrinsics intrinsics;
  double depth_scale = 5000.0;  ///< depth units per metre
  std::vector<ScanFrame> frames;
};

/// Largest deviation of |q| from 1 accepted in a pose file; the quaternion is then normalised.
inline constexpr double kQuaternionNormTolerance = 1e-3;

/// Reads the TUM RGB-D layout from `dir`: `associations*.txt` (the first in name order, lines
/// `ts_rgb rgb/x.png ts_depth depth/x.png`), `groundtruth.txt` (`t tx ty tz qx qy qz qw`,
/// camera-to-world, interpolated to each depth stamp: linear in position, slerp in rotation),
/// `camera_intrinsics.txt` (`fx V` ... lines). `depth_scale`: depth units per metre.
/// Throws sweep::Error(kInvalidArgument) naming the file and line or field for: missing files,
/// malformed lines, a depth stamp outside the ground truth, NaN or non-unit quaternions,
/// non-positive intrinsics, PNGs of the wrong size or bit depth, frames without valid depth.
Scan LoadTumScan(const std::string& dir, double depth_scale = 5000.0);

/// Reads the generic layout: `intrinsics.json` {width, height, fx, fy, cx, cy, depth_scale}
/// and `frames.txt` (`DEPTH_PNG COLOR_PNG_OR_- tx ty tz qx qy qz qw`, `#` comments). Same
/// errors as LoadTumScan.
Scan LoadRgbdScan(const std::string& dir);

/// Pose from a translation and a quaternion (x y z w order as in the files); `where` names the
/// source in errors. Throws when a value is not finite or |q| deviates from 1 by more than
/// kQuaternionNormTolerance.
geometry::Iso3 PoseFromTxyzQxyzw(const double v[7], const std::string& where);

}  // namespace sweep::perception
