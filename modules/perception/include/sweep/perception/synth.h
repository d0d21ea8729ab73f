#pragma once
// A made scene rendered into RGB-D frames with exact poses: the project's built-in test scan.

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::perception {

struct SynthOptions {
  std::string out_dir;           ///< created if missing
  std::string name = "plant";    ///< scene name ("plant" is the only layout so far)
  double noise_sigma_m = 0.0;    ///< Gaussian depth noise (m), times (depth/1m)^2 like a Kinect
  std::uint64_t seed = 1;
  int width = 320;
  int height = 240;
  int views = 10;                ///< viewpoints around the base position
  bool color = true;             ///< write colour PNGs too
};

/// One made object of the scene (also written to scene_truth.json).
struct SynthObject {
  std::string name;              ///< "floor", "wall", "panel-0", "pipe_vertical", ...
  std::string type;              ///< "plane", "box", "cylinder", "sphere"
  geometry::Iso3 X_WO = geometry::Iso3::Identity();  ///< object frame (cylinder axis = z)
  geometry::Vec3 dimensions = geometry::Vec3::Zero();  ///< box: full sizes; cylinder: r, r, length
  std::string group;             ///< the scene part it belongs to ("pipe_vertical" for its valve)
};

struct SynthResult {
  std::vector<SynthObject> objects;
  int frames = 0;
};

/// Ray-casts the scene (analytic ray-primitive intersections) from `views` camera poses and
/// writes, in the `--rgbd` layout of docs/formats.md#rgbd: intrinsics.json, frames.txt,
/// depth/NNN.png (uint16, depth_scale 5000), color/NNN.png, and scene_truth.json.
/// Throws sweep::Error naming the option when it is out of range or the directory cannot be
/// written.
SynthResult SynthScene(const SynthOptions& options);

/// The objects of the named scene without rendering (throws on an unknown name).
std::vector<SynthObject> SynthSceneObjects(const std::string& name);

}  // namespace sweep::perception
