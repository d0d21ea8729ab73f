#include "sweep/contracts/execution.h"

#include <fmt/format.h>

#include "sweep/core/check.h"

namespace sweep::contracts {

namespace {

constexpr long long kBig = 9'000'000'000'000'000'000LL;

const Json& Object(const Json& j, std::string_view key, std::string_view where) {
  const Json& o = Member(j, key);
  SWEEP_THROW_UNLESS(o.is_object(), "{}.{} must be an object", where, key);
  return o;
}

}  // namespace

Json ToJson(const BridgeResult::Clamps& c) {
  return {{"position", c.position}, {"velocity", c.velocity}, {"acceleration", c.acceleration}};
}

Json ToJson(const BridgeResult::Stop& s) {
  return {{"tick", s.tick}, {"stamp_ns", s.stamp_ns}, {"start_stamp_ns", s.start_stamp_ns}, {"ticks", s.ticks}};
}

Json ToJson(const BridgeResult::Loop& l) {
  return {{"ticks", l.ticks},
          {"nominal_period_us", l.nominal_period_us},
          {"period_median_us", l.period_median_us},
          {"period_p99_us", l.period_p99_us},
          {"period_max_us", l.period_max_us},
          {"jitter_p99_us", l.jitter_p99_us},
          {"jitter_max_us", l.jitter_max_us},
          {"overruns", l.overruns}};
}

Json ToJson(const BridgeResult& r) {
  Json samples = Json::array();
  for (const auto& s : r.samples) samples.push_back({{"t", s.t}, {"q", s.q}, {"tracking_error", s.tracking_error}});
  return {{"format", "sweep.bridge_result.v1"},
          {"execution", r.execution},
          {"status", r.status},
          {"message", r.message},
          {"backend", r.backend},
          {"joints", r.joints},
          {"duration_s", r.duration_s},
          {"t_reached", r.t_reached},
          {"max_tracking_error", r.max_tracking_error},
          {"final_error", r.final_error},
          {"max_command_velocity_ratio", r.max_command_velocity_ratio},
          {"max_command_acceleration_ratio", r.max_command_acceleration_ratio},
          {"clamps", ToJson(r.clamps)},
          {"stop", ToJson(r.stop)},
          {"loop", ToJson(r.loop)},
          {"samples", std::move(samples)}};
}

BridgeResult BridgeResultFromJson(const Json& j) {
  const std::string w = "bridge result";
  SWEEP_THROW_UNLESS(j.is_object(), "{}: expected a JSON object", w);
  if (j.contains("format")) {
    const std::string f = StringField(j, "format", w);
    SWEEP_THROW_UNLESS(f == "sweep.bridge_result.v1", "{}.format must be sweep.bridge_result.v1, got '{}'", w, f);
  }
  BridgeResult r;
  r.execution = StringField(j, "execution", w);
  r.status = StringField(j, "status", w);
  r.message = StringField(j, "message", w);
  r.backend = StringField(j, "backend", w);
  const Json& joints = Member(j, "joints");
  SWEEP_THROW_UNLESS(joints.is_array(), "{}.joints must be an array", w);
  for (std::size_t i = 0; i < joints.size(); ++i) {
    SWEEP_THROW_UNLESS(joints[i].is_string(), "{}.joints[{}] must be a string", w, i);
    r.joints.push_back(joints[i].get<std::string>());
  }
  r.duration_s = NumberField(j, "duration_s", w);
  r.t_reached = NumberField(j, "t_reached", w, 0.0);
  r.max_tracking_error = NumberField(j, "max_tracking_error", w);
  r.final_error = NumberField(j, "final_error", w);
  r.max_command_velocity_ratio = NumberField(j, "max_command_velocity_ratio", w, 0.0);
  r.max_command_acceleration_ratio = NumberField(j, "max_command_acceleration_ratio", w, 0.0);
  const Json& c = Object(j, "clamps", w);
  r.clamps.position = IntField(c, "position", w + ".clamps", 0, kBig);
  r.clamps.velocity = IntField(c, "velocity", w + ".clamps", 0, kBig);
  r.clamps.acceleration = IntField(c, "acceleration", w + ".clamps", 0, kBig);
  const Json& s = Object(j, "stop", w);
  r.stop.tick = IntField(s, "tick", w + ".stop", -1, kBig);
  r.stop.stamp_ns = IntField(s, "stamp_ns", w + ".stop", 0, kBig);
  r.stop.start_stamp_ns = IntField(s, "start_stamp_ns", w + ".stop", 0, kBig);
  r.stop.ticks = IntField(s, "ticks", w + ".stop", 0, kBig);
  const Json& l = Object(j, "loop", w);
  const std::string lw = w + ".loop";
  r.loop.ticks = IntField(l, "ticks", lw, 0, kBig);
  r.loop.nominal_period_us = NumberField(l, "nominal_period_us", lw);
  r.loop.period_median_us = NumberField(l, "period_median_us", lw);
  r.loop.period_p99_us = NumberField(l, "period_p99_us", lw);
  r.loop.period_max_us = NumberField(l, "period_max_us", lw);
  r.loop.jitter_p99_us = NumberField(l, "jitter_p99_us", lw);
  r.loop.jitter_max_us = NumberField(l, "jitter_max_us", lw);
  r.loop.overruns = IntField(l, "overruns", lw, 0, kBig);
  const Json& samples = Member(j, "samples");
  SWEEP_THROW_UNLESS(samples.is_array(), "{}.samples must be an array", w);
  r.samples.reserve(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const Json& sj = samples[k];
    const std::string sw = fmt::format("{}.samples[{}]", w, k);
    SWEEP_THROW_UNLESS(sj.is_object(), "{} must be an object", sw);
    BridgeResult::Sample smp;
    smp.t = NumberField(sj, "t", sw);
    const Json& q = Member(sj, "q");
    SWEEP_THROW_UNLESS(q.is_array() && q.size() == r.joints.size(), "{}.q must be an array of {} numbers (one per joint)",
                       sw, r.joints.size());
    for (std::size_t i = 0; i < q.size(); ++i) {
      SWEEP_THROW_UNLESS(q[i].is_number(), "{}.q[{}] must be a number", sw, i);
      smp.q.push_back(q[i].get<double>());
    }
    smp.tracking_error = NumberField(sj, "tracking_error", sw, 0.0);
    r.samples.push_back(std::move(smp));
  }
  return r;
}

}  // namespace sweep::contracts
