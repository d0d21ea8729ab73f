#include "sweep/transport/robot_io.h"

#include <algorithm>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <thread>

#include "convert.h"
#include "rpc.h"
#include "sweep/core/cancel.h"
#include "sweep/core/log.h"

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
  Entity topic, writer, ack_topic, ack_reader;
  std::string robot;
};
EstopPublisher::EstopPublisher(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->robot = robot;
  impl_->topic = Entity(CreateTopic<sweep_v1_EmergencyStop>(p.handle(), "rt/" + robot + "/estop"));
  impl_->ack_topic = Entity(CreateTopic<sweep_v1_EstopAck>(p.handle(), "rt/" + robot + "/estop_ack"));
  Qos q;
  EstopQos(q.get());
  impl_->writer = Entity(Check(dds_create_writer(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_writer(estop)"));
  Qos aq;
  EstopQos(aq.get());
  dds_qset_history(aq.get(), DDS_HISTORY_KEEP_LAST, 8);
  impl_->ack_reader = Entity(Check(dds_create_reader(p.handle(), impl_->ack_topic.get(), aq.get(), nullptr),
                                   "dds_create_reader(estop_ack)"));
}
EstopPublisher::~EstopPublisher() = default;
std::int64_t EstopPublisher::Publish(bool engaged, const std::string& source) {
  Sample<sweep_v1_EmergencyStop> m;
  const EstopCommand c{engaged, source, WallNs()};
  ToIdl(c, impl_->robot, *m);
  Check(dds_write(impl_->writer.get(), m.get()), "dds_write(estop)");
  return c.stamp_ns;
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
std::optional<EstopAckInfo> EstopPublisher::WaitForAck(std::int64_t command_stamp_ns, double timeout_s) {
  const Deadline d = Deadline::In(timeout_s);
  for (;;) {
    std::optional<EstopAckInfo> found;
    TakeEach<sweep_v1_EstopAck>(impl_->ack_reader.get(), [&](const sweep_v1_EstopAck& m) {
      if (m.command_stamp_ns == command_stamp_ns) found = FromIdl(m);
    });
    if (found) return found;
    if (d.expired()) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

struct EstopMonitor::Impl {
  Entity topic, reader;
  std::mutex mu;
};
EstopMonitor::EstopMonitor(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->topic = Entity(CreateTopic<sweep_v1_EmergencyStop>(p.handle(), "rt/" + robot + "/estop"));
  Qos q;
  EstopQos(q.get());
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 16);  // several senders: see each command
  impl_->reader = Entity(Check(dds_create_reader(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_reader(estop)"));
}
EstopMonitor::~EstopMonitor() = default;
std::vector<EstopCommand> EstopMonitor::Take() {
  std::lock_guard<std::mutex> lk(impl_->mu);
  std::vector<EstopCommand> out;
  TakeEach<sweep_v1_EmergencyStop>(impl_->reader.get(),
                                   [&](const sweep_v1_EmergencyStop& m) { out.push_back(FromIdl(m)); });
  std::sort(out.begin(), out.end(), [](const EstopCommand& a, const EstopCommand& b) { return a.stamp_ns < b.stamp_ns; });
  return out;
}

struct EstopAckPublisher::Impl {
  Entity topic, writer;
  std::string robot;
};
EstopAckPublisher::EstopAckPublisher(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->robot = robot;
  impl_->topic = Entity(CreateTopic<sweep_v1_EstopAck>(p.handle(), "rt/" + robot + "/estop_ack"));
  Qos q;
  EstopQos(q.get());
  impl_->writer = Entity(Check(dds_create_writer(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_writer(estop_ack)"));
}
EstopAckPublisher::~EstopAckPublisher() = default;
void EstopAckPublisher::Publish(const EstopAckInfo& a) {
  EstopAckInfo stamped = a;
  stamped.stamp_ns = WallNs();
  Sample<sweep_v1_EstopAck> m;
  ToIdl(stamped, impl_->robot, *m);
  Check(dds_write(impl_->writer.get(), m.get()), "dds_write(estop_ack)");
}

namespace {
void HeartbeatQos(dds_qos_t* q) {
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
}
}  // namespace

struct HeartbeatPublisher::Impl {
  Entity topic, writer;
  std::string robot;
  std::mutex mu;
  std::condition_variable cv;
  bool stop = false;
  std::string execution;  // "" = not beating
  std::uint64_t seq = 0;
  CancelToken cancel;                                   // of the execution beaten for
  std::chrono::steady_clock::duration grace{};          // beats go on this long after a cancel
  std::chrono::steady_clock::time_point cancel_seen{};  // when the beat loop first saw it
  std::chrono::steady_clock::duration period{};
  std::thread thread;

  void Beat() {  // mu held
    sweep_v1_Heartbeat m;
    std::memset(&m, 0, sizeof(m));
    SWEEP_SET_BOUNDED(m.robot, robot);
    SWEEP_SET_BOUNDED(m.execution, execution);
    m.seq = seq++;
    m.stamp_ns = WallNs();
    const dds_return_t rc = dds_write(writer.get(), &m);
    if (rc < 0) log::Warn("heartbeat of {}: dds_write failed: {}", execution, dds_strretcode(rc));
  }
};
HeartbeatPublisher::HeartbeatPublisher(Participant& p, const std::string& robot, double period_s)
    : impl_(std::make_unique<Impl>()) {
  SWEEP_THROW_UNLESS(period_s > 0 && period_s <= 0.05, "heartbeat period must be in (0, 0.05] s (>= 20 Hz), got {}",
                     period_s);
  impl_->robot = robot;
  impl_->topic = Entity(CreateTopic<sweep_v1_Heartbeat>(p.handle(), "rt/" + robot + "/bridge/heartbeat"));
  Qos q;
  HeartbeatQos(q.get());
  impl_->writer = Entity(Check(dds_create_writer(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_writer(heartbeat)"));
  impl_->period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(period_s));
  Impl* im = impl_.get();
  im->thread = std::thread([im] {
    std::unique_lock<std::mutex> lk(im->mu);
    auto next = std::chrono::steady_clock::now();
    while (!im->stop) {
      if (im->execution.empty()) {
        im->cv.wait(lk, [im] { return im->stop || !im->execution.empty(); });
        next = std::chrono::steady_clock::now() + im->period;
        continue;
      }
      const auto now = std::chrono::steady_clock::now();
      if (im->cancel.cancelled()) {
        if (im->cancel_seen == std::chrono::steady_clock::time_point{}) im->cancel_seen = now;
        if (now - im->cancel_seen >= im->grace) {
          im->execution.clear();
          continue;
        }
      }
      if (now >= next) {
        im->Beat();
        next += im->period;
        if (next < std::chrono::steady_clock::now()) next = std::chrono::steady_clock::now() + im->period;
      }
      im->cv.wait_until(lk, next, [im] { return im->stop || im->execution.empty(); });
    }
  });
}
void HeartbeatPublisher::Begin(const std::string& execution, CancelToken cancel, double cancel_grace_s) {
  SWEEP_THROW_UNLESS(!execution.empty(), "heartbeat needs an execution id");
  SWEEP_THROW_UNLESS(cancel_grace_s >= 0, "heartbeat cancel grace must be >= 0 s, got {}", cancel_grace_s);
  std::lock_guard<std::mutex> lk(impl_->mu);
  impl_->execution = execution;
  impl_->seq = 0;
  impl_->cancel = std::move(cancel);
  impl_->grace = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(cancel_grace_s));
  impl_->cancel_seen = {};
  impl_->Beat();
  impl_->cv.notify_all();
}
void HeartbeatPublisher::End() {
  std::lock_guard<std::mutex> lk(impl_->mu);
  impl_->execution.clear();
  impl_->cv.notify_all();
}
HeartbeatPublisher::~HeartbeatPublisher() {
  {
    std::lock_guard<std::mutex> lk(impl_->mu);
    impl_->stop = true;
  }
  impl_->cv.notify_all();
  if (impl_->thread.joinable()) impl_->thread.join();
}

struct HeartbeatMonitor::Impl {
  Entity topic, reader;
  std::mutex mu;
  std::string execution;           // the newest execution seen
  std::int64_t last_ns = 0;        // steady clock of its newest heartbeat
};
HeartbeatMonitor::HeartbeatMonitor(Participant& p, const std::string& robot) : impl_(std::make_unique<Impl>()) {
  impl_->topic = Entity(CreateTopic<sweep_v1_Heartbeat>(p.handle(), "rt/" + robot + "/bridge/heartbeat"));
  Qos q;
  HeartbeatQos(q.get());
  impl_->reader = Entity(Check(dds_create_reader(p.handle(), impl_->topic.get(), q.get(), nullptr),
                               "dds_create_reader(heartbeat)"));
  impl_->execution.reserve(128);
}
HeartbeatMonitor::~HeartbeatMonitor() = default;
double HeartbeatMonitor::Age(const std::string& execution) {
  std::lock_guard<std::mutex> lk(impl_->mu);
  TakeEach<sweep_v1_Heartbeat>(impl_->reader.get(), [&](const sweep_v1_Heartbeat& m) {
    if (impl_->execution != m.execution) impl_->execution.assign(m.execution);
    impl_->last_ns = SteadyNowNs();
  });
  if (impl_->last_ns == 0 || impl_->execution != execution) return std::numeric_limits<double>::infinity();
  return static_cast<double>(SteadyNowNs() - impl_->last_ns) * 1e-9;
}

}  // namespace sweep::transport
