#pragma once
// The daemon's store. Every Put is durable when it returns (SQLite WAL, synchronous=FULL;
// blobs written to a temporary file, fsynced and renamed before the row is committed), so a
// daemon killed with SIGKILL at any moment restarts with every acknowledged item.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace sweep::store {

/// One stored item. `kind` is one of kKinds; `meta` and `doc` are JSON text.
struct Item {
  std::string kind, id, created;
  std::string meta = "{}";   ///< small summary (listed without loading docs)
  std::string doc;           ///< the full document (e.g. sweep.mission_result.v1), may be empty
  bool has_blob = false;
  std::uint64_t blob_bytes = 0;
};

inline constexpr const char* kKinds[] = {"scan", "scene", "surface", "surface_points", "plan", "trajectory",
                                         "execution"};

class Store {
 public:
  /// Opens (creating) the store in `dir`: dir/sweep.db and dir/blobs/. Removes blobs left
  /// by a crash between write and commit. Throws sweep::Error naming the path on failure.
  explicit Store(const std::string& dir);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Inserts or replaces an item. `blob_file`, if given, is moved into the store (same file
  /// system: renamed; else copied then removed). Throws on an invalid kind or id.
  void Put(const Item& item, const std::string& blob_file = "");
  /// Same, with the blob given as bytes.
  void PutBytes(const Item& item, const std::vector<std::uint8_t>& blob);
  std::optional<Item> Get(const std::string& kind, const std::string& id) const;
  /// Items of a kind, oldest first; docs are left empty unless `with_docs`.
  std::vector<Item> List(const std::string& kind, bool with_docs = false) const;
  std::size_t Count(const std::string& kind) const;
  /// Path of an item's blob file (exists iff the item has one).
  std::string BlobPath(const std::string& kind, const std::string& id) const;
  bool Remove(const std::string& kind, const std::string& id);

  const std::string& dir() const { return dir_; }

 private:
  struct Db;
  void Commit(const Item& item, bool has_blob, std::uint64_t bytes);
  std::string dir_;
  std::unique_ptr<Db> db_;
  mutable std::mutex mu_;
};

}  // namespace sweep::store
