#include "sweep/transport/client.h"

#include <algorithm>
#include <deque>

#include "client_impl.h"
#include "convert.h"
#include "sweep/core/crc32.h"

namespace sweep::transport {

using namespace detail;

namespace {
template <typename Rep>
struct ReplyGuard {
  Rep* r;
  ~ReplyGuard() {
    if (r) dds_sample_free(r, TypeTraits<Rep>::desc(), DDS_FREE_ALL);
  }
};
}  // namespace

ServiceClient::ServiceClient(Participant& participant, const ClientOptions& options)
    : impl_(std::make_unique<Impl>()) {
  SWEEP_THROW_UNLESS(options.timeout_s > 0, "timeout must be > 0 s, got {}", options.timeout_s);
  impl_->options = options;
  if (impl_->options.client_id.empty()) impl_->options.client_id = NewClientId();
  SWEEP_THROW_UNLESS(impl_->options.client_id.size() <= 64, "client id longer than 64 characters");
  impl_->env.participant = participant.handle();
  impl_->env.robot = options.ns.empty() ? options.robot : options.ns;
  impl_->env.client_id = impl_->options.client_id;
}

ServiceClient::~ServiceClient() = default;

const std::string& ServiceClient::client_id() const { return impl_->options.client_id; }
const ClientOptions& ServiceClient::options() const { return impl_->options; }

Expected<StatusInfo> ServiceClient::GetStatus(double timeout_s) {
  Sample<sweep_v1_StatusRequest> req;
  req->nonce = impl_->nonce.fetch_add(0x9E3779B97F4A7C15ull);
  Failure f;
  ReplyGuard<sweep_v1_StatusReply> rep{
      impl_->Call<sweep_v1_StatusRequest, sweep_v1_StatusReply>("Status", *req, timeout_s, &f)};
  if (!rep.r || rep.r->result.code != sweep_v1_STATUS_OK) return f;
  if (rep.r->nonce != req->nonce)
    return Failure{Status::kInternal, "status reply carries another request's nonce (crossed reply)"};
  return FromIdl(*rep.r);
}

Expected<std::vector<PlanSummary>> ServiceClient::ListPlans(double timeout_s) {
  Sample<sweep_v1_ListPlansRequest> req;
  Failure f;
  ReplyGuard<sweep_v1_ListPlansReply> rep{
      impl_->Call<sweep_v1_ListPlansRequest, sweep_v1_ListPlansReply>("ListPlans", *req, timeout_s,
                                                                       &f)};
  if (!rep.r || rep.r->result.code != sweep_v1_STATUS_OK) return f;
  std::vector<PlanSummary> out;
  for (std::uint32_t i = 0; i < rep.r->plans._length; ++i) out.push_back(FromIdl(rep.r->plans._buffer[i]));
  return out;
}

Expected<bool> ServiceClient::Cancel(const std::string& goal_id, double timeout_s) {
  Sample<sweep_v1_CancelRequest> req;
  SWEEP_SET_BOUNDED(req->goal_id, goal_id);
  Failure f;
  ReplyGuard<sweep_v1_CancelReply> rep{
      impl_->Call<sweep_v1_CancelRequest, sweep_v1_CancelReply>("Cancel", *req, timeout_s, &f)};
  if (!rep.r) return f;
  return rep.r->result.code == sweep_v1_STATUS_OK;
}

namespace {
class MemorySource : public BundleSource {
 public:
  explicit MemorySource(const std::vector<std::uint8_t>& b) : b_(b) {}
  std::uint64_t size() const override { return b_.size(); }
  void Read(std::uint64_t offset, std::size_t len, std::uint8_t* dst) const override {
    std::memcpy(dst, b_.data() + offset, len);
  }

 private:
  const std::vector<std::uint8_t>& b_;
};
}  // namespace

Expected<std::string> ServiceClient::Upload(const std::vector<std::uint8_t>& bundle,
                                            const UploadOptions& opt,
                                            const UploadProgressFn& progress, double timeout_s) {
  return Upload(MemorySource(bundle), opt, progress, timeout_s);
}

Expected<std::string> ServiceClient::Upload(const BundleSource& source, const UploadOptions& opt,
                                            const UploadProgressFn& progress, double timeout_s) {
  SWEEP_THROW_UNLESS(source.size() > 0, "nothing to upload: the bundle is empty");
  SWEEP_THROW_UNLESS(opt.chunk_size >= 1024, "chunk size must be >= 1 KiB, got {}", opt.chunk_size);
  SWEEP_THROW_UNLESS(opt.window >= 1, "upload window must be >= 1, got {}", opt.window);
  TopicQos big;
  big.max_samples = 64;
  using Client = RpcClient<sweep_v1_UploadRequest, sweep_v1_UploadReply>;
  Client& c = impl_->Get<sweep_v1_UploadRequest, sweep_v1_UploadReply>("Upload", big, TopicQos{});
  const double patience = timeout_s > 0 ? timeout_s : impl_->options.timeout_s;
  const std::uint64_t total = source.size();
  const std::uint32_t count = static_cast<std::uint32_t>((total + opt.chunk_size - 1) / opt.chunk_size);
  // Buffers of one chunk each, reused: never more than `window` of them (no copy of the bundle).
  std::vector<std::vector<std::uint8_t>> spare;
  auto take = [&](std::size_t len) {
    std::vector<std::uint8_t> b;
    if (!spare.empty()) {
      b = std::move(spare.back());
      spare.pop_back();
    }
    b.resize(len);
    return b;
  };
  std::uint32_t crc = 0;
  {
    std::vector<std::uint8_t> buf = take(static_cast<std::size_t>(std::min<std::uint64_t>(total, opt.chunk_size)));
    for (std::uint64_t off = 0; off < total;) {
      const std::size_t len = static_cast<std::size_t>(std::min<std::uint64_t>(buf.size(), total - off));
      source.Read(off, len, buf.data());
      crc = Crc32(buf.data(), len, crc);
      off += len;
    }
    spare.push_back(std::move(buf));
  }
  auto fail_of = [](const sweep_v1_UploadReply* r) {
    return Failure{static_cast<Status>(r->result.code), Str(r->result.message)};
  };

  // BEGIN (or resume).
  std::vector<std::uint32_t> todo;
  std::string id;
  {
    Deadline d = Deadline::In(patience);
    if (!c.WaitForServer(d)) return impl_->Unavailable("Upload", timeout_s);
    Sample<sweep_v1_UploadRequest> req;
    req->op = sweep_v1_UPLOAD_BEGIN;
    SWEEP_SET_BOUNDED(req->upload_id, opt.resume_id);
    SWEEP_SET_BOUNDED(req->kind, opt.kind);
    req->total_size = total;
    req->chunk_size = opt.chunk_size;
    req->chunk_count = count;
    req->total_crc32 = crc;
    const auto seq = c.Send(*req, d);
    ReplyGuard<sweep_v1_UploadReply> rep{c.Wait(seq, req.get(), d, impl_->options.retry_s)};
    if (!rep.r) return impl_->Unavailable("Upload", timeout_s);
    if (rep.r->result.code != sweep_v1_STATUS_OK) return fail_of(rep.r);
    id = rep.r->upload_id;
    todo.assign(rep.r->missing._buffer, rep.r->missing._buffer + rep.r->missing._length);
  }
  std::uint64_t done_bytes = total;
  for (auto i : todo) done_bytes -= std::min<std::uint64_t>(opt.chunk_size, total - std::uint64_t(i) * opt.chunk_size);
  if (progress) progress(done_bytes, total);

  // CHUNKs, `window` in flight. Each request sample points into its own chunk buffer (the
  // sequence does not own it: _release = false), kept until the chunk's reply.
  struct InFlight {
    std::uint64_t seq;
    std::uint32_t index;
    std::unique_ptr<sweep_v1_UploadRequest> req;
    std::vector<std::uint8_t> buf;
  };
  std::deque<InFlight> flight;
  std::size_t next = 0;
  while (next < todo.size() || !flight.empty()) {
    while (next < todo.size() && static_cast<int>(flight.size()) < opt.window) {
      const std::uint32_t i = todo[next++];
      const std::uint64_t off = std::uint64_t(i) * opt.chunk_size;
      const std::uint32_t len = static_cast<std::uint32_t>(std::min<std::uint64_t>(opt.chunk_size, total - off));
      std::vector<std::uint8_t> buf = take(len);
      try {
        source.Read(off, len, buf.data());
      } catch (...) {
        for (const InFlight& g : flight) c.Forget(g.seq);  // their replies are not kept
        throw;
      }
      auto req = std::make_unique<sweep_v1_UploadRequest>();
      std::memset(req.get(), 0, sizeof(*req));
      req->op = sweep_v1_UPLOAD_CHUNK;
      SWEEP_SET_BOUNDED(req->upload_id, id);
      req->chunk_index = i;
      req->data._buffer = buf.data();
      req->data._length = len;
      req->data._maximum = len;
      req->data._release = false;
      req->chunk_crc32 = Crc32(req->data._buffer, len);
      const auto seq = c.Send(*req, Deadline::In(patience));
      flight.push_back(InFlight{seq, i, std::move(req), std::move(buf)});
    }
    InFlight f = std::move(flight.front());
    flight.pop_front();
    const Deadline d = Deadline::In(patience);
    ReplyGuard<sweep_v1_UploadReply> rep{c.Wait(f.seq, f.req.get(), d, impl_->options.retry_s)};
    if (!rep.r || rep.r->result.code != sweep_v1_STATUS_OK) {
      for (const InFlight& g : flight) c.Forget(g.seq);  // their replies are not kept
    }
    if (!rep.r) return impl_->Unavailable("Upload", timeout_s);
    if (rep.r->result.code != sweep_v1_STATUS_OK) return fail_of(rep.r);
    done_bytes += f.req->data._length;
    if (progress) progress(done_bytes, total);
    spare.push_back(std::move(f.buf));
  }

  // COMMIT.
  Sample<sweep_v1_UploadRequest> req;
  req->op = sweep_v1_UPLOAD_COMMIT;
  SWEEP_SET_BOUNDED(req->upload_id, id);
  req->total_crc32 = crc;
  Failure f;
  const double commit_patience = std::max(patience, 60.0);
  ReplyGuard<sweep_v1_UploadReply> rep{
      impl_->Call<sweep_v1_UploadRequest, sweep_v1_UploadReply>("Upload", *req, commit_patience, &f,
                                                                {}, big, TopicQos{})};
  if (!rep.r || rep.r->result.code != sweep_v1_STATUS_OK) return f;
  return std::string(rep.r->scan);
}

}  // namespace sweep::transport
