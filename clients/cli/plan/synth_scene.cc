// sweep-plan synth-scene: the built-in synthetic RGB-D scan (docs/formats.md#rgbd).
#include <iostream>

#include "command.h"
#include "sweep/perception/synth.h"
#include "sweep/planner/formats.h"

namespace {
struct Args {
  std::string out;
  std::string scene = "plant";
  double noise = 0.0;
  std::uint64_t seed = 1;
  int width = 320;
  int height = 240;
  int views = 10;
};

const bool kRegistered = sweep::cli::Register(10, [](CLI::App& root, const sweep::cli::GlobalOptions&) {
  auto a = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "synth-scene",
      "Render a made scene (floor, a wall of three panels, a vertical pipe with a valve, a horizontal\n"
      "pipe, a tank with a domed top, a box) from several wrist-camera viewpoints around one base\n"
      "position, by exact ray casting. Writes the --rgbd layout (intrinsics.json, frames.txt,\n"
      "depth/NNN.png uint16 with depth_scale 5000, color/NNN.png) and scene_truth.json with every\n"
      "object's type, pose and dimensions, so `sweep-plan reconstruct --rgbd DIR` can be checked.");
  sub->add_option("--out", a->out, "output directory (created)")->required();
  sub->add_option("--scene", a->scene, "scene layout name")->capture_default_str();
  sub->add_option("--noise", a->noise, "depth noise sigma at 1 m (m); grows with depth^2 like a Kinect")
      ->capture_default_str();
  sub->add_option("--seed", a->seed, "noise seed")->capture_default_str();
  sub->add_option("--width", a->width, "image width (px)")->capture_default_str();
  sub->add_option("--height", a->height, "image height (px)")->capture_default_str();
  sub->add_option("--views", a->views, "number of viewpoints")->capture_default_str();
  return sweep::cli::Registered{sub, [a]() -> int {
    sweep::perception::SynthOptions o;
    o.out_dir = a->out;
    o.name = a->scene;
    o.noise_sigma_m = a->noise;
    o.seed = a->seed;
    o.width = a->width;
    o.height = a->height;
    o.views = a->views;
    const auto r = sweep::perception::SynthScene(o);
    sweep::planner::Json j = {{"format", "sweep.synth_scene.v1"}, {"scene", a->scene}, {"out", a->out},
                              {"frames", r.frames}, {"objects", r.objects.size()}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }};
});
}  // namespace
