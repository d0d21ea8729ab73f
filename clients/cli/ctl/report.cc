// sweepctl report: a mission's artefacts for people, written to --out DIR: the plan, its newest
// trajectory and execution (JSON), pictures (SVG: tool paths planned vs performed from above
// and from the side, per-waypoint task cost as in the paper's Fig. 8, joint positions over time
// as in Fig. 9), the tool paths as PLY, and summary.md.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "ctl_common.h"
#include "sweep/geometry/mesh_io.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Series {
  std::string name, color;
  std::vector<std::pair<double, double>> xy;
};

/// A line plot as SVG: axes with min/max labels, one polyline per series, a legend.
std::string Plot(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                 const std::vector<Series>& series, bool equal_axes = false) {
  const double W = 760, H = 420, L = 70, R = 20, T = 40, B = 50;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series)
    for (const auto& [x, y] : s.xy) {
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  if (!(x1 > x0)) x0 -= 0.5, x1 += 0.5;
  if (!(y1 > y0)) y0 -= 0.5, y1 += 0.5;
  double sx = (W - L - R) / (x1 - x0), sy = (H - T - B) / (y1 - y0);
  if (equal_axes) sx = sy = std::min(sx, sy);
  auto X = [&](double x) { return L + (x - x0) * sx; };
  auto Y = [&](double y) { return H - B - (y - y0) * sy; };
  std::string o = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"22\" font-size=\"15\">{}</text>\n"
      "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n",
      W, H, L, title, L, H - B, W - R, H - B, L, T, L, H - B);
  o += fmt::format("<text x=\"{}\" y=\"{}\">{:.3g}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3g}</text>\n", L,
                   H - B + 16, x0, W - R, H - B + 16, x1);
  o += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3g}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3g}</text>\n",
                   L - 4, H - B, y0, L - 4, T + 10, y1);
  o += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", (L + W - R) / 2, H - 12, xlabel);
  o += fmt::format("<text x=\"16\" y=\"{}\" transform=\"rotate(-90 16 {})\" text-anchor=\"middle\">{}</text>\n",
                   (T + H - B) / 2, (T + H - B) / 2, ylabel);
  int k = 0;
  for (const auto& s : series) {
    std::string pts;
    for (const auto& [x, y] : s.xy) pts += fmt::format("{:.1f},{:.1f} ", X(x), Y(y));
    o += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.2\" points=\"{}\"/>\n", s.color, pts);
    o += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"3\" fill=\"{}\"/><text x=\"{}\" y=\"{}\">{}</text>\n",
                     W - R - 170, T + 8 + 16 * k, s.color, W - R - 152, T + 13 + 16 * k, s.name);
    ++k;
  }
  return o + "</svg>\n";
}

const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                         "#bcbd22", "#17becf", "#000000", "#aec7e8"};

void Write(const fs::path& p, const std::string& text, std::vector<std::string>& files) {
  std::ofstream(p) << text;
  files.push_back(p.string());
}

const bool kRegistered = sweep::cli::Register(45, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto plan = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* sub = root.add_subcommand(
      "report",
      "Write a mission's artefacts for people to --out DIR: plan, newest trajectory and\n"
      "execution (JSON), tool paths planned vs performed (SVG top and side views, PLY), per-\n"
      "waypoint task cost (paper Fig. 8), joint positions over time (Fig. 9), summary.md.");
  sub->add_option("--plan", *plan, "Plan id")->required();
  sub->add_option("--out", *out, "Output directory (created)")->required();
  return sweep::cli::Registered{sub, [&g, plan, out]() -> int {
    auto c = sweep::cli::MakeClient(g);
    const auto p = c->raw().GetDocument({"plan", *plan});
    if (!p) return sweep::cli::Fail(p.failure());
    const auto t = c->raw().GetDocument({"traj-of-plan", *plan});
    const auto e = c->raw().GetDocument({"exec-of-plan", *plan});
    fs::create_directories(*out);
    std::vector<std::string> files;
    const fs::path dir(*out);
    const json pj = json::parse(p->json);
    Write(dir / "plan.json", pj.dump(2), files);
    std::string md = fmt::format("# Mission report: plan {}\n\n| | |\n|---|---|\n| status | {} ({}) |\n| cost | {:.4f} m |\n"
                                 "| lower bound | {:.4f} m |\n| surfaces | {} |\n",
                                 *plan, pj.value("status", ""), pj.value("solver", ""), pj.value("cost", 0.0),
                                 pj.value("lower_bound", 0.0), pj["sequence"].size());
    if (t) {
      const json tj = json::parse(t->json);
      Write(dir / "trajectory.json", tj.dump(), files);
      Series pos{"position error (mm)", kColors[0], {}}, ang{"axis error (deg)", kColors[1], {}};
      std::vector<Series> joints;
      const auto names = tj["joints"];
      for (std::size_t j = 0; j < names.size(); ++j) joints.push_back({names[j].get<std::string>(), kColors[j % 12], {}});
      int w = 0, reached = 0;
      for (const auto& pt : tj["points"]) {
        const double time = pt.value("t", 0.0);
        for (std::size_t j = 0; j < names.size(); ++j) joints[j].xy.emplace_back(time, pt["q"][j].get<double>());
        if (pt.value("waypoint", -1) < 0) continue;
        pos.xy.emplace_back(w, 1000 * pt.value("pos_err", 0.0));
        ang.xy.emplace_back(w, pt.value("ang_err", 0.0) * 180 / M_PI);
        reached += pt.value("reached", false) ? 1 : 0;
        ++w;
      }
      Write(dir / "task_cost.svg", Plot("Per-waypoint task error (cf. paper Fig. 8)", "waypoint", "error", {pos, ang}), files);
      Write(dir / "joints.svg", Plot("Joint positions (cf. paper Fig. 9)", "t (s)", "rad or m", joints), files);
      md += fmt::format("| trajectory | {} ({}), {} points, {}/{} waypoints reached |\n", t->id, tj.value("mode", ""),
                        tj["points"].size(), reached, w);
    } else {
      md += "| trajectory | none stored for this plan |\n";
    }
    if (e) {
      const json ej = json::parse(e->json);
      Write(dir / "execution.json", ej.dump(2), files);
      auto series = [&](const char* key, const char* name, const char* color, int a, int b) {
        Series s{name, color, {}};
        for (const auto& x : ej.value(key, json::array())) s.xy.emplace_back(x[a].get<double>(), x[b].get<double>());
        return s;
      };
      Write(dir / "paths_top.svg",
            Plot("Tool path from above", "x (m)", "y (m)",
                 {series("planned_path", "planned", kColors[0], 0, 1), series("performed_path", "performed", kColors[1], 0, 1)}, true),
            files);
      Write(dir / "paths_side.svg",
            Plot("Tool path from the side", "x (m)", "z (m)",
                 {series("planned_path", "planned", kColors[0], 0, 2), series("performed_path", "performed", kColors[1], 0, 2)}, true),
            files);
      for (const char* key : {"planned_path", "performed_path"}) {
        sweep::geometry::PointCloud cloud;
        for (const auto& x : ej.value(key, json::array()))
          cloud.points.emplace_back(x[0].get<double>(), x[1].get<double>(), x[2].get<double>());
        if (cloud.points.empty()) continue;
        const auto f = dir / (std::string(key) + ".ply");
        sweep::geometry::SavePointsPly(f.string(), cloud);
        files.push_back(f.string());
      }
      md += fmt::format("| execution | {}: {} |\n\n| surface | planned coverage | performed coverage |\n|---|---|---|\n", e->id,
                        ej.value("status", ""));
      for (const auto& s : ej["coverage"])
        md += fmt::format("| {} | {:.2f} % | {:.2f} % |\n", s.value("surface", ""), 100 * s.value("planned", 0.0),
                          100 * s.value("performed", 0.0));
    } else {
      md += "| execution | none stored for this plan |\n";
    }
    Write(dir / "summary.md", md, files);
    if (g.json) {
      std::cout << json{{"plan", *plan}, {"files", files}}.dump() << "\n";
    } else {
      for (const auto& f : files) std::cout << f << "\n";
    }
    return 0;
  }};
});
}  // namespace
