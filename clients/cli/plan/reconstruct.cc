// sweep-plan reconstruct: scan -> TSDF -> filtered cloud -> planes and segments (sweep.scene.v1).
#include <filesystem>
#include <iostream>

#include "command.h"
#include "sweep/core/check.h"
#include "sweep/planner/formats.h"
#include "sweep/planner/perception.h"

namespace {
struct Args {
  sweep::planner::ScanSource source;
  std::string out_ply;
  std::string save_scene;
  std::string config;
  std::string scene_id;
  double voxel = 0;
  std::uint64_t seed = 0;
  bool seed_set = false;
};

const bool kRegistered = sweep::cli::Register(20, [](CLI::App& root, const sweep::cli::GlobalOptions&) {
  auto a = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "reconstruct",
      "Fuse an RGB-D scan into a TSDF volume (1 cm voxels by default), extract the surface cloud\n"
      "with normals, down-sample it, remove radius outliers, find the dominant planes by RANSAC\n"
      "(each split into connected pieces: a wall panel is its own segment) and cluster the rest\n"
      "into objects. Prints sweep.scene.v1 (docs/formats.md#scene); progress goes to stderr.\n"
      "Exactly one input: --tum DIR (TUM RGB-D layout), --rgbd DIR (intrinsics.json + frames.txt),\n"
      "--cloud FILE (.pcd/.ply in world frame).");
  auto* tum = sub->add_option("--tum", a->source.tum_dir, "TUM RGB-D directory");
  auto* rgbd = sub->add_option("--rgbd", a->source.rgbd_dir, "generic RGB-D directory");
  auto* cloud = sub->add_option("--cloud", a->source.cloud_file, "point cloud file (.pcd or .ply)");
  tum->excludes(rgbd)->excludes(cloud);
  rgbd->excludes(cloud);
  sub->add_option("--depth-scale", a->source.depth_scale, "TUM depth units per metre")->capture_default_str();
  sub->add_flag("--drop-nan", a->source.drop_nan,
                "kept for old scripts: NaN/inf points of a --cloud are always dropped and counted (invalid_points)");
  sub->add_option("--out-ply", a->out_ply, "write the processed cloud coloured by segment (binary PLY)");
  sub->add_option("--save-scene", a->save_scene, "write the whole scene (cloud, labels, metadata) for `select`");
  sub->add_option("--config", a->config, "perception config JSON (keys = PerceptionConfig fields)");
  sub->add_option("--scene-id", a->scene_id, "scene id in the output (default: the input's name)");
  sub->add_option("--voxel", a->voxel, "TSDF voxel size (m), also the down-sampling leaf");
  sub->add_option("--seed", a->seed, "RANSAC seed")->each([a](const std::string&) { a->seed_set = true; });
  return sweep::cli::Registered{sub, [a]() -> int {
    sweep::perception::PerceptionConfig cfg;
    if (!a->config.empty()) cfg = sweep::planner::PerceptionConfigFromJson(sweep::planner::LoadJsonFile(a->config), a->config);
    if (a->voxel > 0) {
      cfg.voxel_size_m = a->voxel;
      cfg.downsample_leaf_m = a->voxel;
      cfg.truncation_m = std::max(cfg.truncation_m, 3 * a->voxel);
    }
    if (a->seed_set) cfg.seed = a->seed;
    cfg.Validate();
    const auto& s = a->source;
    const std::string input = !s.tum_dir.empty() ? s.tum_dir : !s.rgbd_dir.empty() ? s.rgbd_dir : s.cloud_file;
    SWEEP_THROW_UNLESS(!input.empty(), "give one of --tum DIR, --rgbd DIR, --cloud FILE");
    std::string id = a->scene_id;
    if (id.empty()) {
      std::filesystem::path p(input);
      if (p.filename().empty()) p = p.parent_path();
      id = p.stem().string();
    }
    int last = -1;
    auto progress = [&last](double f) {
      const int pct = static_cast<int>(f * 100 + 0.5);
      if (pct / 10 != last / 10) {
        std::cerr << "reconstruct: " << pct << "%\n";
        last = pct;
      }
    };
    const sweep::planner::Scene scene = sweep::planner::ReconstructScene(s, cfg, id, progress);
    if (!a->out_ply.empty()) sweep::planner::SaveSceneCloud(scene, a->out_ply);
    if (!a->save_scene.empty()) sweep::planner::SaveScene(scene, a->save_scene);
    std::cout << sweep::planner::ToJson(scene).dump(2) << "\n";
    return 0;
  }};
});
}  // namespace
