// sweep-plan trajectory: the whole-body joint trajectory that follows one or several coverage
// paths (docs/formats.md#trajectory).

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "sweep/robot/load.h"
#include "sweep/core/check.h"
#include "sweep/core/status.h"
#include "sweep/planner/formats.h"
#include "sweep/planner/mission.h"
#include "sweep/planner/mission_paths.h"
#include "sweep/planner/trajectory.h"

namespace {

struct Args {
  std::string robot;
  std::string ee;
  std::vector<std::string> paths;
  std::string plan, mission;
  std::string mode = "onestep";
  double dt = 0.0;
  double tool_speed = 0.05;
  bool planar_base = false;
  double mount_height = 0;
  bool ignore_last_joint = false;
  std::vector<double> start;
  double pos_tol = 1e-4;
  double ang_tol = 1.7453292519943295e-3;
  double time_limit = 0.0;
  std::string scene;
  double clearance_margin = 0.03;
  double voxel = 0.02;
  std::string transit_planner = "rrtconnect";
  double transit_budget = 2.0;
  long transit_checks = sweep::motion::CollisionFreeTransitConfig{}.max_checks;
  std::vector<std::string> contact_links;
  bool body_dofs = false;
  double body_pivot = 0.5;
  bool no_reach_map = false;
  bool no_base_planner = false;
  double normal_smoothing = 0.05;
  std::string reach_cache = sweep::motion::ReachabilityMap::DefaultCacheDir();
};

const bool kRegistered = sweep::cli::Register(50, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto args = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "trajectory",
      "Plan the whole-body joint trajectory that follows coverage paths (sweep.path.v1 files) with the "
      "end-effector LINK: its origin at p + standoff n and its +z axis along -n at every waypoint. "
      "onestep: a warm-started damped least-squares IK per waypoint, the base kept still while the arm "
      "reaches and re-placed behind the next stretch of path otherwise; trajopt: the one-step result "
      "refined over all steps at once (smoothness, base-motion penalty, position and velocity limits). "
      "With --scene the robot keeps clear of everything in the scene (docs/formats.md#obstacle-scene): every "
      "point carries its clearance, transfers are collision-free paths (OMPL), and a waypoint that "
      "could only be reached inside the scene is held at the last free configuration and reported. "
      "Without --scene only the robot's own bodies are kept apart (waypoints, transfers, the start). "
      "Prints sweep.trajectory.v1 JSON; exit 3 when a waypoint cannot be reached (the JSON still "
      "lists it with reached=false) or the start configuration is in collision.");
  sub->add_option("--robot", args->robot, "robot URDF file")->required();
  sub->add_option("--ee", args->ee, "end-effector link (default: probe_tip, else the deepest leaf)");
  CLI::Option* path_opt =
      sub->add_option("--path", args->paths, "sweep.path.v1 JSON file; repeat for several surfaces, in order");
  CLI::Option* plan_opt = sub->add_option(
      "--plan", args->plan,
      "instead of --path: a sweep.mission_result.v1 file (sweep-plan mission's output); its surfaces are flown in "
      "its order, each in the path variant and direction it chose (--objective total; a transit plan: from the "
      "end nearer its entry), the paths planned as sweepd's trajectory call plans them");
  CLI::Option* mission_opt =
      sub->add_option("--mission", args->mission, "with --plan: the sweep.mission.v1 instance it was planned from");
  plan_opt->needs(mission_opt)->excludes(path_opt);
  mission_opt->needs(plan_opt);
  sub->add_option("--mode", args->mode, "onestep|trajopt")
      ->check(CLI::IsMember({"onestep", "trajopt"}))
      ->capture_default_str();
  sub->add_option("--dt", args->dt, "seconds between waypoints (0: waypoint spacing / --tool-speed)")
      ->capture_default_str();
  sub->add_option("--tool-speed", args->tool_speed, "tool speed along the path when --dt is 0, m/s")
      ->capture_default_str();
  sub->add_flag("--planar-base", args->planar_base,
                "add base_x, base_y, base_yaw in front of a fixed-base arm URDF");
  sub->add_option("--mount-height", args->mount_height,
                  "with --planar-base: the arm's base this high above the floor, m (an arm on a cart or a "
                  "pedestal; the mount itself has no collision geometry)")
      ->capture_default_str();
  sub->add_flag("--body-dofs", args->body_dofs,
                "a legged base: add base_z, base_pitch, base_roll after the planar base (docs/formats.md#trajectory; "
                "limits +-0.12 m, +-20 deg pitch, +-11 deg roll)");
  sub->add_option("--body-pivot-height", args->body_pivot,
                  "with --body-dofs: height of the body's pivot (trunk centre) above the floor, m")
      ->capture_default_str();
  sub->add_flag("--ignore-last-joint", args->ignore_last_joint,
                "keep the last joint (wrist roll about the tool axis) fixed, as the paper's 5-DoF arm");
  sub->add_option("--start", args->start, "start configuration, one value per joint in URDF order")
      ->expected(1, 64);
  sub->add_option("--pos-tol", args->pos_tol, "reached when the position error is within this, m")
      ->capture_default_str();
  sub->add_option("--ang-tol", args->ang_tol, "and the axis error within this, rad")->capture_default_str();
  sub->add_option("--time-limit", args->time_limit, "seconds (0: none); exit 4 when exceeded")
      ->capture_default_str();
  sub->add_option("--scene", args->scene,
                  "what the robot must not touch, in the world frame: a point cloud (.pcd, .ply) or a "
                  "mesh (.obj, .ply, .stl); the target surfaces may be part of it");
  sub->add_option("--clearance-margin", args->clearance_margin,
                  "with --scene: IK keeps the robot this far from the scene where the task leaves room, m")
      ->capture_default_str();
  sub->add_option("--scene-voxel", args->voxel, "with --scene: node spacing of its distance field, m")
      ->capture_default_str();
  sub->add_option("--transit-planner", args->transit_planner, "OMPL planner for transfers (with --scene against the scene, else against the robot itself)")
      ->check(CLI::IsMember({"rrtconnect", "rrtstar", "bitstar", "prm"}))
      ->capture_default_str();
  sub->add_flag("--no-base-planner", args->no_base_planner,
                "with --scene: plan base moves in the whole joint space like other transfers, not in SE(2) on the "
                "floor with the arm carried");
  sub->add_option("--transit-checks", args->transit_checks,
                  "collision checks per transfer, the budget that binds (0: none), so that the plan "
                  "is the same on a busy machine")
      ->capture_default_str();
  sub->add_option("--transit-budget", args->transit_budget, "seconds per transfer, an outer bound")
      ->capture_default_str();
  sub->add_option("--contact-link", args->contact_links,
                  "with --scene: a link allowed to touch the scene (feet, wheels); repeat. Default: "
                  "the links within 5 cm of the floor at the robot's mid configuration");
  sub->add_option("--normal-smoothing", args->normal_smoothing,
                  "the tool axis follows the path's normals averaged over this much path on either side, m "
                  "(scanned surfaces have noisy normals; 0: the raw normals)")
      ->capture_default_str();
  sub->add_flag("--no-reach-map", args->no_reach_map,
                "re-place the base by the facing heuristic alone, without the arm's reachability map");
  sub->add_option("--reach-cache", args->reach_cache,
                  "folder where the arm's reachability map is cached per robot (\"\": build it every time)")
      ->capture_default_str();
  return sweep::cli::Registered{sub, [args, &g]() -> int {
    (void)g;
    sweep::robot::BodyDofConfig body;
    body.pivot_height_m = args->body_pivot;
    sweep::robot::RobotLoad how;
    how.ee = args->ee;
    how.planar_base = args->planar_base;
    how.mount_height_m = args->mount_height;
    if (args->body_dofs) how.body = body;
    const sweep::robot::RobotModel model = sweep::robot::LoadRobot(args->robot, how);
    std::vector<sweep::planner::PathInput> paths;
    SWEEP_THROW_UNLESS(!args->paths.empty() || !args->plan.empty(),
                       "no paths to follow: give --path FILE (repeat for several surfaces), or --plan RESULT with "
                       "--mission INSTANCE");
    if (!args->plan.empty()) {
      const auto inst = sweep::planner::LoadMissionInstance(args->mission);
      try {
        const auto plan = sweep::planner::MissionResultFromJson(sweep::planner::LoadJsonFile(args->plan));
        auto r = sweep::planner::MissionPaths(inst, plan, sweep::planner::TrajectoryOptions{}.max_waypoints);
        if (!r) throw sweep::Error(r.failure().status, r.failure().message);
        paths = std::move(*r);
      } catch (const sweep::Error& e) {
        throw sweep::Error(e.status(), fmt::format("{}: {}", args->plan, e.what()));
      }
    }
    for (const auto& file : args->paths) {
      try {
        paths.push_back(sweep::planner::PathInputFromJson(sweep::planner::LoadJsonFile(file)));
      } catch (const sweep::Error& e) {
        throw sweep::Error(e.status(), fmt::format("{}: {}", file, e.what()));
      }
      if (paths.back().surface.empty()) paths.back().surface = file;
    }
    sweep::planner::TrajectoryOptions o;
    o.mode = args->mode;
    o.dt = args->dt;
    o.tool_speed = args->tool_speed;
    o.planar_base = args->planar_base;
    o.ee = model.ee_link();
    o.ignore_last_joint = args->ignore_last_joint;
    o.q_start = args->start;
    o.position_tolerance_m = args->pos_tol;
    o.angle_tolerance_rad = args->ang_tol;
    o.reach_map = !args->no_reach_map;
    o.normal_smoothing_m = args->normal_smoothing;
    o.reach_cache_dir = args->reach_cache;
    // Transfers are planned without a scene too (against the robot's own bodies).
    o.transit.planner = args->transit_planner;
    o.transit.time_budget_s = args->transit_budget;
    o.transit.max_checks = args->transit_checks;
    if (!args->scene.empty()) {
      sweep::motion::DistanceFieldConfig fc;
      SWEEP_THROW_UNLESS(args->voxel > 0, "--scene-voxel must be > 0, got {}", args->voxel);
      fc.voxel_m = args->voxel;
      o.scene = sweep::planner::LoadScene(args->scene, fc);
      o.clearance_margin_m = args->clearance_margin;
      o.clearance.contact_links = args->contact_links;
      o.base_planner = !args->no_base_planner;
    }
    SWEEP_THROW_UNLESS(args->time_limit >= 0, "--time-limit must be >= 0, got {}", args->time_limit);
    sweep::StopCondition stop;
    if (args->time_limit > 0) stop.deadline = sweep::Deadline::In(args->time_limit);
    const auto traj = sweep::planner::PlanTrajectory(model, paths, o, stop);
    if (!traj) {
      std::cerr << "sweep-plan: " << sweep::ToString(traj.status()) << ": " << traj.message() << "\n";
      return sweep::ExitCode(traj.status());
    }
    std::cout << sweep::planner::ToJson(*traj).dump() << "\n";
    const int unreached = sweep::planner::CountUnreached(*traj);
    if (unreached > 0) {
      std::cerr << "sweep-plan: unreachable: " << sweep::planner::DescribeUnreached(*traj) << "\n";
      return sweep::ExitCode(sweep::Status::kUnreachable);
    }
    return 0;
  }};
});

}  // namespace
