// sweepctl scan upload: chunked upload of a scan, then reconstruction and segmentation on the
// daemon; prints sweep.scene.v1 with the stored scene's id.
#include <fmt/format.h>
#include <unistd.h>

#include "ctl_common.h"
#include "table.h"

namespace {
struct Args {
  std::string tum, rgbd, cloud, options = "{}";
};
const bool kRegistered = sweep::cli::Register(20, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto a = std::make_shared<Args>();
  CLI::App* scan = root.add_subcommand("scan", "Scans: upload and process (see `scan upload --help`).");
  scan->require_subcommand(1);
  CLI::App* up = scan->add_subcommand(
      "upload",
      "Upload a scan to the daemon in CRC-checked 1 MiB chunks, then reconstruct it (TSDF),\n"
      "filter and segment it there. Prints the scene (sweep.scene.v1) with its stored id in\n"
      "`scene`; `sweepctl select --scene ID` picks surfaces from it. Exactly one source:");
  auto* t = up->add_option("--tum", a->tum, "TUM RGB-D directory (associations*.txt, groundtruth.txt, ...)");
  auto* r = up->add_option("--rgbd", a->rgbd, "Generic RGB-D directory (intrinsics.json, frames.txt)");
  auto* c = up->add_option("--cloud", a->cloud, "Point cloud file (.pcd/.ply) in the world frame");
  t->excludes(r)->excludes(c);
  r->excludes(c);
  up->add_option("--options", a->options, "Perception options as a JSON object (PerceptionConfig field names)")
      ->capture_default_str();
  return sweep::cli::Registered{scan, [&g, a]() -> int {
    const int given = !a->tum.empty() + !a->rgbd.empty() + !a->cloud.empty();
    SWEEP_THROW_UNLESS(given == 1, "scan upload needs exactly one of --tum DIR, --rgbd DIR, --cloud FILE");
    const std::string kind = !a->tum.empty() ? "tum" : !a->rgbd.empty() ? "rgbd" : "cloud";
    const std::string path = !a->tum.empty() ? a->tum : !a->rgbd.empty() ? a->rgbd : a->cloud;
    auto client = sweep::cli::MakeClient(g);
    const bool tty = ::isatty(2) == 1;
    auto scan_id = client->UploadScan(kind, path, [tty](std::uint64_t done, std::uint64_t total) {
      if (tty) fmt::print(stderr, "\rupload: {:.1f} / {:.1f} MB", done / 1e6, total / 1e6);
    });
    if (tty) fmt::print(stderr, "\n");
    if (!scan_id) return sweep::cli::Fail(scan_id.failure());
    auto o = sweep::cli::JobOptionsWithProgress(g, "processing scan " + *scan_id, std::max(g.timeout_s, 600.0));
    const auto doc = client->raw().ProcessScan({*scan_id, a->options}, o);
    return sweep::cli::PrintDocument(g, doc, [](const nlohmann::json& j) {
      fmt::print("scene {}: {} frames, {} points, {} planes\n", j.value("scene", ""), j.value("frames", 0),
                 j.value("points", 0), j["planes"].size());
      sweep::cli::Table tb({"segment", "kind", "points", "area m2", "centroid"});
      for (const auto& s : j["segments"]) {
        const auto& c = s["centroid"];
        tb.Add({std::to_string(s.value("id", -1)), s.value("kind", ""), std::to_string(s.value("points", 0)),
                fmt::format("{:.3f}", s.value("area", 0.0)),
                fmt::format("({:.2f}, {:.2f}, {:.2f})", c[0].get<double>(), c[1].get<double>(), c[2].get<double>())});
      }
      tb.Print();
    });
  }};
});
}  // namespace
