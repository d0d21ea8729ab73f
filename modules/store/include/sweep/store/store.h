#pragma once
// The daemon's store. Every Put is durable when it returns (SQLite WAL, synchronous=FULL;
// blobs written to a temporary file, fsynced and renamed before the row is committed), so a
// daemon killed with SIGKILL at any moment restarts with every acknowledged item.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <array>
#include <atomic>
#include <iterator>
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
  bool pinned = false;       ///< kept by retention whatever the limits
  std::int64_t seq = 0;      ///< insertion order (oldest first)
};

/// What the store holds, per kind and in all.
struct KindUsage {
  std::size_t count = 0, pinned = 0;
  std::uint64_t bytes = 0;  ///< blobs + documents + summaries
};
struct Usage {
  std::map<std::string, KindUsage> kinds;
  std::uint64_t item_bytes = 0;  ///< sum over the kinds
  std::uint64_t db_bytes = 0;    ///< sweep.db with its WAL
  std::uint64_t free_bytes = 0;  ///< left on the store's file system
};

/// Bounds that Collect() restores. 0 = no bound.
struct Retention {
  std::uint64_t max_bytes = 0;                   ///< all items together
  std::map<std::string, std::size_t> max_count;  ///< per kind
  double min_age_s = 600;  ///< younger items are never removed (a pipeline may be using them)
};

/// The items an item refers to (kind, id): a scene its scan, a plan its surfaces, ... Items
/// referred to by an item that stays are never removed. The item comes without its document
/// (Get it when the references are only there).
using RefsFn = std::function<std::vector<std::pair<std::string, std::string>>(const Item&)>;

struct Collection {
  std::vector<std::pair<std::string, std::string>> removed;  ///< oldest first
  std::uint64_t freed_bytes = 0;
  std::vector<std::string> unmet;  ///< bounds still exceeded, and why (pinned, referred to, young)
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
  /// Items of a kind, from counters kept in memory beside the database (no SQLite query and no
  /// lock: a Status call never waits for a Put's fsync). 0 for an unknown kind.
  std::size_t Count(const std::string& kind) const;
  /// Path of an item's blob file (exists iff the item has one).
  std::string BlobPath(const std::string& kind, const std::string& id) const;
  bool Remove(const std::string& kind, const std::string& id);

  /// Pins or unpins an item. Returns false when there is no such item.
  bool SetPinned(const std::string& kind, const std::string& id, bool pinned);
  Usage GetUsage() const;
  /// Removes the oldest items that nothing keeps (not pinned, not referred to by an item that
  /// stays, not younger than min_age_s) until every bound of `r` holds; removing an item may
  /// free what it referred to. `dry_run`: reports what would go and removes nothing.
  Collection Collect(const Retention& r, const RefsFn& refs, bool dry_run = false);
  /// SQLite's integrity check of the database: "ok", or the problems it lists.
  std::string IntegrityCheck() const;

  const std::string& dir() const { return dir_; }

 private:
  struct Db;
  void Commit(const Item& item, bool has_blob, std::uint64_t bytes);
  /// Re-reads a kind's count from the database into counts_ (mu_ held).
  void Recount(const std::string& kind) noexcept;
  std::string dir_;
  std::unique_ptr<Db> db_;
  mutable std::mutex mu_;
  std::array<std::atomic<std::size_t>, std::size(kKinds)> counts_{};
};

}  // namespace sweep::store
