#pragma once
// Chunked uploads into a spool directory: each chunk CRC-checked and written at its offset,
// resumable by id while the daemon runs, discarded when idle too long or aborted. Nothing
// reaches the store until COMMIT has verified that every chunk is there and the whole CRC.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sweep/transport/host.h"

namespace sweep::transport::detail {

class UploadSpool {
 public:
  struct BeginArgs {
    std::string upload_id;  ///< "" new, else resume
    std::string kind;
    std::uint64_t total_size = 0;
    std::uint32_t chunk_size = 0, chunk_count = 0, total_crc32 = 0;
    std::string client;  ///< the requesting client's id (per-client cap)
  };

  /// `max_bytes`: the largest upload, and the most all uploads in progress may reserve
  /// together. `max_per_client`: uploads one client may have in progress at once.
  UploadSpool(std::string dir, double idle_timeout_s, std::uint64_t max_bytes, int max_per_client = 4);
  ~UploadSpool();

  /// Returns the id and the chunks still missing. Throws sweep::Error on bad arguments.
  std::pair<std::string, std::vector<std::uint32_t>> Begin(const BeginArgs& a);
  void Chunk(const std::string& id, std::uint32_t index, std::uint32_t crc, const std::uint8_t* data,
             std::size_t size);
  /// Verifies and hands the file to `commit`; returns its scan id. Throws with the missing
  /// chunks named when incomplete, kInvalidArgument on a CRC mismatch (upload discarded).
  std::string Commit(const std::string& id, std::uint32_t total_crc32, const UploadCommitFn& commit,
                     std::vector<std::uint32_t>* missing);
  void Abort(const std::string& id);
  /// Discards sessions idle for longer than the timeout. Returns how many.
  int Expire();
  std::size_t size() const;

 private:
  struct Session;
  std::shared_ptr<Session> Find(const std::string& id);
  void Remove(const std::string& id);

  std::string dir_;
  double idle_timeout_s_;
  std::uint64_t max_bytes_;
  int max_per_client_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
};

}  // namespace sweep::transport::detail
