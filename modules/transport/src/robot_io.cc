#include "sweep/transport/robot_io.h"

#include <mutex>
#include <thread>

#include "convert.h"
#include "rpc.h"
#include "sweep/core/cancel.h"

namespace sweep::transport {

using namespace detail;

namespace {
void JointQos(dds_qos_t* q) {
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
}
void EstopQos(dds_qos_t* q) {
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
}
/// Takes every sample waiting in `reader`, one at a time, and hands the valid ones to `fn`.
template <typename T, typename Fn>
void TakeEach(dds_entity_t reader, Fn&& fn) {
  void* bufs[1] = {nullptr};
  dds_sample_info_t info;
  for (;;) {
    const dds_return_t n = dds_take(reader, bufs, &info, 1, 1);
    if (n <= 0) break;
    if (info.valid_data) fn(*static_cast<const T*>(bufs[0]));
    dds_return_loan(reader, bufs, n);
  }
}
}  // namespace

struct JointStatePublisher::Impl {
  Entity topic, writer;
  std::string robot;
};
JointStatePublisher::JointStatePublisher(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->robot = robot;
  impl_->topic = Entity(CreateTopic<sweep_v1_JointState>(p.handle(), "rt/" + robot + "/joint_states"));
  Qos q;
  JointQos(q.get());
  impl_->writer = Entity(Check(dds_create_writer(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_writer(joint_states)"));
}
JointStatePublisher::~JointStatePublisher() = default;
void JointStatePublisher::Publish(const JointStateInfo& s) {
  Sample<sweep_v1_JointState> m;
  JointStateInfo c = s;
  c.robot = impl_->robot;
  ToIdl(c, *m);
  Check(dds_write(impl_->writer.get(), m.get()), "dds_write(joint_states)");
}

struct JointStateMonitor::Impl {
  Entity topic, reader;
  std::mutex mu;
  std::optional<JointStateInfo> latest;
};
JointStateMonitor::JointStateMonitor(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->topic = Entity(CreateTopic<sweep_v1_JointState>(p.handle(), "rt/" + robot + "/joint_states"));
  Qos q;
  JointQos(q.get());
  impl_->reader = Entity(Check(dds_create_reader(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_reader(joint_states)"));
}
JointStateMonitor::~JointStateMonitor() = default;
std::optional<JointStateInfo> JointStateMonitor::Latest() {
  std::lock_guard<std::mutex> lk(impl_->mu);
  TakeEach<sweep_v1_JointState>(impl_->reader.get(),
                                [&](const sweep_v1_JointState& m) { impl_->latest = FromIdl(m); });
  return impl_->latest;
}

struct EstopPublisher::Impl {
  Entity topic, writer;
  std::string robot;
};
EstopPublisher::EstopPublisher(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->robot = robot;
  impl_->topic = Entity(CreateTopic<sweep_v1_EmergencyStop>(p.handle(), "rt/" + robot + "/estop"));
  Qos q;
  EstopQos(q.get());
  impl_->writer = Entity(Check(dds_create_writer(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_writer(estop)"));
}
EstopPublisher::~EstopPublisher() = default;
void EstopPublisher::Publish(bool engaged, const std::string& source) {
  sweep_v1_EmergencyStop m;
  std::memset(&m, 0, sizeof(m));
  SWEEP_SET_BOUNDED(m.robot, impl_->robot);
  m.engaged = engaged;
  SWEEP_SET_BOUNDED(m.source, source);
  m.stamp_ns = WallNs();
  Check(dds_write(impl_->writer.get(), &m), "dds_write(estop)");
}
bool EstopPublisher::WaitForBridge(double timeout_s) {
  const Deadline d = Deadline::In(timeout_s);
  for (;;) {
    dds_publication_matched_status_t pm;
    Check(dds_get_publication_matched_status(impl_->writer.get(), &pm), "matched status(estop)");
    if (pm.current_count > 0) return true;
    if (d.expired()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

struct EstopMonitor::Impl {
  Entity topic, reader;
  std::mutex mu;
  bool engaged = false;
  std::string source;
};
EstopMonitor::EstopMonitor(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->topic = Entity(CreateTopic<sweep_v1_EmergencyStop>(p.handle(), "rt/" + robot + "/estop"));
  Qos q;
  EstopQos(q.get());
  impl_->reader = Entity(Check(dds_create_reader(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_reader(estop)"));
}
EstopMonitor::~EstopMonitor() = default;
bool EstopMonitor::Engaged(std::string* source) {
  std::lock_guard<std::mutex> lk(impl_->mu);
  TakeEach<sweep_v1_EmergencyStop>(impl_->reader.get(), [&](const sweep_v1_EmergencyStop& m) {
    impl_->engaged = m.engaged;
    impl_->source = m.source;
  });
  if (source) *source = impl_->source;
  return impl_->engaged;
}

}  // namespace sweep::transport
