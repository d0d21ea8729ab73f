#include "sweep/contracts/json.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "sweep/core/check.h"

namespace sweep::contracts {

Json LoadJsonFile(const std::string& path) {
  std::ifstream in(path);
  SWEEP_THROW_UNLESS(in.good(), "cannot open '{}'", path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseJson(ss.str(), path);
}

Json ParseJson(std::string_view text, std::string_view what) {
  try {
    return Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {  // parse_error, and out_of_range for numbers such as 1e999
    SWEEP_THROW(Status::kInvalidArgument, "{}: not valid JSON: {}", what, e.what());
  }
}

Json ToJson(const geometry::Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

geometry::Vec3 Vec3FromJson(const Json& j, std::string_view field) {
  SWEEP_THROW_UNLESS(j.is_array() && j.size() == 3, "{} must be an array of 3 numbers, got {}",
                     field, j.dump());
  geometry::Vec3 v;
  for (int k = 0; k < 3; ++k) {
    SWEEP_THROW_UNLESS(j[k].is_number(), "{}[{}] must be a number, got {}", field, k,
                       j[k].dump());
    v[k] = j[k].get<double>();
    SWEEP_THROW_UNLESS(std::isfinite(v[k]), "{}[{}] must be finite, got {}", field, k, v[k]);
  }
  return v;
}

double NumberField(const Json& obj, std::string_view key, std::string_view where) {
  SWEEP_THROW_UNLESS(obj.is_object(), "{} must be an object", where);
  auto it = obj.find(std::string(key));
  SWEEP_THROW_UNLESS(it != obj.end(), "{}.{} is missing", where, key);
  SWEEP_THROW_UNLESS(it->is_number(), "{}.{} must be a number, got {}", where, key, it->dump());
  const double v = it->get<double>();
  SWEEP_THROW_UNLESS(std::isfinite(v), "{}.{} must be finite, got {}", where, key, v);
  return v;
}

double NumberField(const Json& obj, std::string_view key, std::string_view where, double dflt) {
  if (!obj.is_object() || !obj.contains(std::string(key))) return dflt;
  return NumberField(obj, key, where);
}

long long IntField(const Json& obj, std::string_view key, std::string_view where, long long lo, long long hi) {
  // An integer in the text is compared as one: through a double, stamps in ns above 2^53
  // (CLOCK_MONOTONIC after 104 days) would be rounded.
  const Json& m = Member(obj, key);
  if (m.is_number_integer()) {
    const bool in_range = m.is_number_unsigned() ? m.get<unsigned long long>() <= static_cast<unsigned long long>(std::max(hi, 0LL)) &&
                                                       static_cast<long long>(m.get<unsigned long long>()) >= lo
                                                 : m.get<long long>() >= lo && m.get<long long>() <= hi;
    SWEEP_THROW_UNLESS(in_range, "{}.{} must be an integer in [{}, {}], got {}", where, key, lo, hi, m.dump());
    return m.is_number_unsigned() ? static_cast<long long>(m.get<unsigned long long>()) : m.get<long long>();
  }
  const double v = NumberField(obj, key, where);
  SWEEP_THROW_UNLESS(v == std::floor(v) && v >= static_cast<double>(lo) && v <= static_cast<double>(hi),
                     "{}.{} must be an integer in [{}, {}], got {}", where, key, lo, hi, v);
  return static_cast<long long>(v);
}

long long IntField(const Json& obj, std::string_view key, std::string_view where, long long lo, long long hi,
                   long long dflt) {
  if (!obj.is_object() || !obj.contains(std::string(key))) return dflt;
  return IntField(obj, key, where, lo, hi);
}

std::vector<std::size_t> LiftsFromJson(const Json& path, std::size_t waypoints, std::string_view where) {
  std::vector<std::size_t> out;
  const Json& l = Member(path, "lifts");
  if (l.is_null()) return out;
  SWEEP_THROW_UNLESS(l.is_array(), "{}.lifts must be an array of waypoint indices", where);
  for (std::size_t i = 0; i < l.size(); ++i) {
    const Json& v = l[i];
    const double x = v.is_number() ? v.get<double>() : -1;
    SWEEP_THROW_UNLESS(x == std::floor(x) && x >= 1 && x < static_cast<double>(waypoints),
                       "{}.lifts[{}] must be a waypoint index in [1, {}), got {}", where, i, waypoints, v.dump());
    SWEEP_THROW_UNLESS(out.empty() || static_cast<std::size_t>(x) > out.back(),
                       "{}.lifts[{}] = {} is not above the one before ({}): lifts are increasing", where, i, x,
                       out.back());
    out.push_back(static_cast<std::size_t>(x));
  }
  return out;
}

const Json& Member(const Json& obj, std::string_view key) {
  static const Json kNull;
  if (!obj.is_object()) return kNull;
  auto it = obj.find(std::string(key));
  return it == obj.end() ? kNull : *it;
}

bool HasFormat(const Json& obj, std::string_view format) {
  const Json& f = Member(obj, "format");
  return f.is_string() && f.get_ref<const std::string&>() == format;
}

std::string StringField(const Json& obj, std::string_view key, std::string_view where) {
  SWEEP_THROW_UNLESS(obj.is_object(), "{} must be an object", where);
  auto it = obj.find(std::string(key));
  SWEEP_THROW_UNLESS(it != obj.end(), "{}.{} is missing", where, key);
  SWEEP_THROW_UNLESS(it->is_string(), "{}.{} must be a string, got {}", where, key, it->dump());
  return it->get<std::string>();
}

std::string Dump(const Json& j, bool pretty) { return pretty ? j.dump(2) : j.dump(); }

}  // namespace sweep::contracts
