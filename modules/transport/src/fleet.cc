#include "sweep/transport/fleet.h"

#include <map>
#include <thread>

#include "convert.h"
#include "rpc.h"
#include "sweep/core/cancel.h"

namespace sweep::transport {

using namespace detail;

namespace {
constexpr const char* kTopic = "rt/fleet/robot_status";

void FleetQos(dds_qos_t* q, double lease_s) {
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_SECS(lease_s));
}
}  // namespace

struct StatusPublisher::Impl {
  Entity publisher, topic, writer;
  std::string robot, component;
};

StatusPublisher::StatusPublisher(Participant& participant, const std::string& robot,
                                 const std::string& component, double lease_s)
    : impl_(std::make_unique<Impl>()) {
  SWEEP_THROW_UNLESS(lease_s > 0.1, "liveliness lease must be > 0.1 s, got {}", lease_s);
  impl_->robot = robot;
  impl_->component = component;
  Qos pq;
  const std::string part = "fleet/" + robot;
  dds_qset_partition1(pq.get(), part.c_str());
  impl_->publisher = Entity(Check(dds_create_publisher(participant.handle(), pq.get(), nullptr),
                                  "dds_create_publisher(fleet)"));
  impl_->topic = Entity(CreateTopic<sweep_v1_RobotStatus>(participant.handle(), kTopic));
  Qos wq;
  FleetQos(wq.get(), lease_s);
  impl_->writer = Entity(Check(dds_create_writer(impl_->publisher.get(), impl_->topic.get(), wq.get(), nullptr),
                               "dds_create_writer(robot_status)"));
}

StatusPublisher::~StatusPublisher() = default;

void StatusPublisher::Publish(const RobotStatusInfo& status) {
  Sample<sweep_v1_RobotStatus> s;
  RobotStatusInfo st = status;
  st.robot = impl_->robot;
  st.component = impl_->component;
  if (st.stamp_ns == 0) st.stamp_ns = WallNs();
  ToIdl(st, *s);
  Check(dds_write(impl_->writer.get(), s.get()), "dds_write(robot_status)");
}

struct FleetMonitor::Impl {
  Entity subscriber, topic, reader;
};

FleetMonitor::FleetMonitor(Participant& participant, const std::string& partition)
    : impl_(std::make_unique<Impl>()) {
  Qos sq;
  dds_qset_partition1(sq.get(), partition.c_str());
  impl_->subscriber = Entity(Check(dds_create_subscriber(participant.handle(), sq.get(), nullptr),
                                   "dds_create_subscriber(fleet)"));
  impl_->topic = Entity(CreateTopic<sweep_v1_RobotStatus>(participant.handle(), kTopic));
  Qos rq;
  FleetQos(rq.get(), 3600);  // the reader accepts any offered lease
  impl_->reader = Entity(Check(dds_create_reader(impl_->subscriber.get(), impl_->topic.get(), rq.get(), nullptr),
                               "dds_create_reader(robot_status)"));
}

FleetMonitor::~FleetMonitor() = default;

std::vector<RobotStatusInfo> FleetMonitor::Snapshot(double settle_s) {
  // Wait until the set of matched writers stops growing, at most settle_s.
  const Deadline d = Deadline::In(settle_s);
  int last = -1;
  auto stable_since = std::chrono::steady_clock::now();
  while (!d.expired()) {
    dds_subscription_matched_status_t sm;
    Check(dds_get_subscription_matched_status(impl_->reader.get(), &sm), "matched status");
    if (static_cast<int>(sm.current_count) != last) {
      last = static_cast<int>(sm.current_count);
      stable_since = std::chrono::steady_clock::now();
    } else if (last > 0 && std::chrono::steady_clock::now() - stable_since > std::chrono::milliseconds(300)) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::map<std::pair<std::string, std::string>, RobotStatusInfo> out;
  constexpr int kBatch = 64;
  void* bufs[kBatch] = {nullptr};
  dds_sample_info_t infos[kBatch];
  const dds_return_t n = dds_read(impl_->reader.get(), bufs, infos, kBatch, kBatch);
  Check(n, "dds_read(robot_status)");
  for (dds_return_t i = 0; i < n; ++i) {
    if (!infos[i].valid_data) continue;
    auto st = FromIdl(*static_cast<sweep_v1_RobotStatus*>(bufs[i]));
    st.alive = infos[i].instance_state == DDS_ALIVE_INSTANCE_STATE;
    out[{st.robot, st.component}] = st;
  }
  if (n > 0) dds_return_loan(impl_->reader.get(), bufs, n);
  std::vector<RobotStatusInfo> v;
  for (auto& [k, s] : out) v.push_back(s);
  return v;
}

}  // namespace sweep::transport
