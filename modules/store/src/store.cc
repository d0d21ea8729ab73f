#include "sweep/store/store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>

#include "sweep/core/check.h"
#include "sweep/core/ids.h"
#include "sweep/core/log.h"

namespace fs = std::filesystem;

namespace sweep::store {

namespace {
int KindIndex(const std::string& kind) {
  for (std::size_t i = 0; i < std::size(kKinds); ++i)
    if (kind == kKinds[i]) return static_cast<int>(i);
  return -1;
}

void CheckKind(const std::string& kind) {
  if (KindIndex(kind) < 0) SWEEP_THROW(Status::kInvalidArgument, "unknown store kind '{}'", kind);
}

void FsyncPath(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK)
      SWEEP_THROW(Status::kInternal, "sqlite prepare failed: {} ({})", sqlite3_errmsg(db), sql);
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt& Bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Bind(int i, std::int64_t v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  bool Step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    SWEEP_THROW(Status::kInternal, "sqlite step failed: {}", sqlite3_errmsg(db_));
  }
  std::string Text(int c) const {
    const auto* t = sqlite3_column_text(s_, c);
    return t ? std::string(reinterpret_cast<const char*>(t), static_cast<std::size_t>(sqlite3_column_bytes(s_, c)))
             : std::string();
  }
  std::int64_t Int(int c) const { return sqlite3_column_int64(s_, c); }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};
}  // namespace

struct Store::Db {
  sqlite3* db = nullptr;
  ~Db() {
    if (db) sqlite3_close(db);
  }
  void Exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      std::string m = err ? err : "?";
      sqlite3_free(err);
      SWEEP_THROW(Status::kInternal, "sqlite: {} ({})", m, sql);
    }
  }
};

Store::Store(const std::string& dir) : dir_(dir), db_(std::make_unique<Db>()) {
  std::error_code ec;
  fs::create_directories(dir_ + "/blobs", ec);
  SWEEP_THROW_UNLESS(!ec, "cannot create store directory '{}': {}", dir_, ec.message());
  const std::string path = dir_ + "/sweep.db";
  if (sqlite3_open_v2(path.c_str(), &db_->db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    SWEEP_THROW(Status::kInternal, "cannot open store database '{}': {}", path,
                db_->db ? sqlite3_errmsg(db_->db) : "out of memory");
  }
  sqlite3_busy_timeout(db_->db, 5000);
  db_->Exec("PRAGMA journal_mode=WAL");
  db_->Exec("PRAGMA synchronous=FULL");
  db_->Exec(
      "CREATE TABLE IF NOT EXISTS items ("
      " kind TEXT NOT NULL, id TEXT NOT NULL, created TEXT NOT NULL,"
      " meta TEXT NOT NULL, doc TEXT NOT NULL, has_blob INTEGER NOT NULL, blob_bytes INTEGER NOT NULL,"
      " seq INTEGER PRIMARY KEY AUTOINCREMENT, UNIQUE(kind, id))");
  {  // version 2: the pinned column (retention)
    bool has_pinned = false;
    Stmt info(db_->db, "PRAGMA table_info(items)");
    while (info.Step()) has_pinned = has_pinned || info.Text(1) == "pinned";
    if (!has_pinned) db_->Exec("ALTER TABLE items ADD COLUMN pinned INTEGER NOT NULL DEFAULT 0");
  }
  db_->Exec("PRAGMA user_version=2");
  for (const char* k : kKinds) Recount(k);
  // Blobs without a row: a crash between rename and commit, or temporaries. Remove them.
  for (const char* k : kKinds) {
    const std::string bdir = dir_ + "/blobs/" + k;
    fs::create_directories(bdir, ec);
    std::set<std::string> ids;
    Stmt s(db_->db, "SELECT id FROM items WHERE kind = ?1 AND has_blob = 1");
    s.Bind(1, std::string(k));
    while (s.Step()) ids.insert(s.Text(0));
    for (const auto& e : fs::directory_iterator(bdir)) {
      const std::string name = e.path().filename().string();
      if (!ids.count(name)) {
        log::Info("store: removing orphaned blob {}", e.path().string());
        fs::remove_all(e.path(), ec);
      }
    }
  }
}

Store::~Store() = default;

std::string Store::BlobPath(const std::string& kind, const std::string& id) const {
  return dir_ + "/blobs/" + kind + "/" + id;
}

void Store::Commit(const Item& item, bool has_blob, std::uint64_t bytes) {
  Stmt s(db_->db,
         "INSERT INTO items(kind, id, created, meta, doc, has_blob, blob_bytes) VALUES(?1,?2,?3,?4,?5,?6,?7)"
         " ON CONFLICT(kind, id) DO UPDATE SET meta=excluded.meta, doc=excluded.doc,"
         " has_blob=excluded.has_blob, blob_bytes=excluded.blob_bytes");
  s.Bind(1, item.kind).Bind(2, item.id).Bind(3, item.created.empty() ? NowIso8601() : item.created);
  s.Bind(4, item.meta.empty() ? std::string("{}") : item.meta).Bind(5, item.doc);
  s.Bind(6, std::int64_t(has_blob ? 1 : 0)).Bind(7, static_cast<std::int64_t>(bytes));
  s.Step();
}

void Store::Recount(const std::string& kind) noexcept {
  // After a committed change: never throws (the item is stored; a failed count keeps the old
  // figure until the next change or open, and is logged).
  const int i = KindIndex(kind);
  if (i < 0) return;
  try {
    Stmt s(db_->db, "SELECT COUNT(*) FROM items WHERE kind=?1");
    s.Bind(1, kind);
    s.Step();
    counts_[static_cast<std::size_t>(i)].store(static_cast<std::size_t>(s.Int(0)), std::memory_order_relaxed);
  } catch (const std::exception& e) {
    log::Warn("store: counting the {} items failed: {}", kind, e.what());
  }
}

void Store::Put(const Item& item, const std::string& blob_file) {
  CheckKind(item.kind);
  SWEEP_THROW_UNLESS(IsValidId(item.id), "invalid store id '{}'", item.id);
  std::lock_guard<std::mutex> lk(mu_);
  std::uint64_t bytes = 0;
  if (!blob_file.empty()) {
    const std::string dst = BlobPath(item.kind, item.id);
    const std::string tmp = dst + ".tmp";
    std::error_code ec;
    bytes = fs::file_size(blob_file, ec);
    SWEEP_THROW_UNLESS(!ec, "blob file '{}' not readable: {}", blob_file, ec.message());
    fs::rename(blob_file, tmp, ec);
    if (ec) {  // another file system: copy
      fs::copy_file(blob_file, tmp, fs::copy_options::overwrite_existing, ec);
      SWEEP_THROW_UNLESS(!ec, "cannot copy blob '{}' into the store: {}", blob_file, ec.message());
      fs::remove(blob_file, ec);
    }
    FsyncPath(tmp, false);
    fs::rename(tmp, dst, ec);
    SWEEP_THROW_UNLESS(!ec, "cannot place blob '{}': {}", dst, ec.message());
    FsyncPath(fs::path(dst).parent_path().string(), true);
  }
  try {
    Commit(item, !blob_file.empty(), bytes);
  } catch (...) {  // e.g. the disk is full: no blob without its row
    if (!blob_file.empty()) {
      std::error_code ec;
      fs::remove(BlobPath(item.kind, item.id), ec);
    }
    throw;
  }
  Recount(item.kind);
}

void Store::PutBytes(const Item& item, const std::vector<std::uint8_t>& blob) {
  CheckKind(item.kind);
  SWEEP_THROW_UNLESS(IsValidId(item.id), "invalid store id '{}'", item.id);
  const std::string tmp = BlobPath(item.kind, item.id) + ".in";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    o.write(reinterpret_cast<const char*>(blob.data()), static_cast<std::streamsize>(blob.size()));
    o.flush();
    if (!o.good()) {
      const int e = errno;
      o.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      SWEEP_THROW(Status::kInternal, "cannot write blob '{}': {}", tmp, std::strerror(e));
    }
  }
  try {
    Put(item, tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

std::optional<Item> Store::Get(const std::string& kind, const std::string& id) const {
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, "SELECT created, meta, doc, has_blob, blob_bytes, pinned, seq FROM items WHERE kind=?1 AND id=?2");
  s.Bind(1, kind).Bind(2, id);
  if (!s.Step()) return std::nullopt;
  Item it;
  it.kind = kind;
  it.id = id;
  it.created = s.Text(0);
  it.meta = s.Text(1);
  it.doc = s.Text(2);
  it.has_blob = s.Int(3) != 0;
  it.blob_bytes = static_cast<std::uint64_t>(s.Int(4));
  it.pinned = s.Int(5) != 0;
  it.seq = s.Int(6);
  return it;
}

std::vector<Item> Store::List(const std::string& kind, bool with_docs) const {
  CheckKind(kind);
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, with_docs ? "SELECT id, created, meta, has_blob, blob_bytes, pinned, seq, doc FROM items WHERE kind=?1 ORDER BY seq"
                            : "SELECT id, created, meta, has_blob, blob_bytes, pinned, seq FROM items WHERE kind=?1 ORDER BY seq");
  s.Bind(1, kind);
  std::vector<Item> out;
  while (s.Step()) {
    Item it;
    it.kind = kind;
    it.id = s.Text(0);
    it.created = s.Text(1);
    it.meta = s.Text(2);
    it.has_blob = s.Int(3) != 0;
    it.blob_bytes = static_cast<std::uint64_t>(s.Int(4));
    it.pinned = s.Int(5) != 0;
    it.seq = s.Int(6);
    if (with_docs) it.doc = s.Text(7);
    out.push_back(std::move(it));
  }
  return out;
}

std::size_t Store::Count(const std::string& kind) const {
  const int i = KindIndex(kind);
  return i < 0 ? 0 : counts_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
}

bool Store::Remove(const std::string& kind, const std::string& id) {
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, "DELETE FROM items WHERE kind=?1 AND id=?2");
  s.Bind(1, kind).Bind(2, id);
  s.Step();
  const bool removed = sqlite3_changes(db_->db) > 0;
  if (removed) Recount(kind);
  std::error_code ec;
  fs::remove_all(BlobPath(kind, id), ec);
  return removed;
}

bool Store::SetPinned(const std::string& kind, const std::string& id, bool pinned) {
  CheckKind(kind);
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, "UPDATE items SET pinned=?3 WHERE kind=?1 AND id=?2");
  s.Bind(1, kind).Bind(2, id).Bind(3, std::int64_t(pinned ? 1 : 0));
  s.Step();
  return sqlite3_changes(db_->db) > 0;
}

Usage Store::GetUsage() const {
  Usage u;
  {
    std::lock_guard<std::mutex> lk(mu_);
    Stmt s(db_->db,
           "SELECT kind, COUNT(*), SUM(pinned), SUM(blob_bytes + LENGTH(doc) + LENGTH(meta)) FROM items GROUP BY kind");
    while (s.Step()) {
      KindUsage& k = u.kinds[s.Text(0)];
      k.count = static_cast<std::size_t>(s.Int(1));
      k.pinned = static_cast<std::size_t>(s.Int(2));
      k.bytes = static_cast<std::uint64_t>(s.Int(3));
      u.item_bytes += k.bytes;
    }
  }
  for (const char* k : kKinds) u.kinds.try_emplace(k);
  std::error_code ec;
  for (const char* f : {"/sweep.db", "/sweep.db-wal"}) {
    const auto n = fs::file_size(dir_ + f, ec);
    if (!ec) u.db_bytes += n;
  }
  const auto sp = fs::space(dir_, ec);
  if (!ec) u.free_bytes = sp.available;
  return u;
}

namespace {
// Seconds since an item's creation stamp (NowIso8601: YYYY-MM-DDTHH:MM:SSZ); unknown: old.
double AgeSeconds(const std::string& created) {
  std::tm tm{};
  if (std::sscanf(created.c_str(), "%d-%d-%dT%d:%d:%d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec) != 6)
    return 1e18;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return std::difftime(std::time(nullptr), ::timegm(&tm));
}
}  // namespace

Collection Store::Collect(const Retention& r, const RefsFn& refs, bool dry_run) {
  // A snapshot of every item (no lock held while `refs` runs: it may read documents).
  std::vector<Item> items;
  for (const char* k : kKinds) {
    auto l = List(k);
    items.insert(items.end(), std::make_move_iterator(l.begin()), std::make_move_iterator(l.end()));
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.seq < b.seq; });
  using Key = std::pair<std::string, std::string>;
  std::map<Key, std::size_t> index;
  for (std::size_t i = 0; i < items.size(); ++i) index[{items[i].kind, items[i].id}] = i;
  std::vector<std::vector<std::size_t>> out_refs(items.size());
  std::vector<int> referred(items.size(), 0);
  std::vector<std::uint64_t> bytes(items.size());
  std::map<std::string, std::size_t> count;
  std::uint64_t total = 0;
  {
    std::lock_guard<std::mutex> lk(mu_);
    Stmt s(db_->db, "SELECT kind, id, blob_bytes + LENGTH(doc) + LENGTH(meta) FROM items");
    while (s.Step()) {
      auto it = index.find({s.Text(0), s.Text(1)});
      if (it != index.end()) bytes[it->second] = static_cast<std::uint64_t>(s.Int(2));
    }
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    total += bytes[i];
    ++count[items[i].kind];
    for (const auto& ref : refs ? refs(items[i]) : std::vector<Key>{}) {
      auto it = index.find(ref);
      if (it == index.end() || it->second == i) continue;
      out_refs[i].push_back(it->second);
      ++referred[it->second];
    }
  }
  auto over_kind = [&](const std::string& k) {
    auto m = r.max_count.find(k);
    return m != r.max_count.end() && m->second > 0 && count[k] > m->second;
  };
  auto over_total = [&] { return r.max_bytes > 0 && total > r.max_bytes; };
  Collection c;
  std::vector<bool> gone(items.size(), false);
  for (bool progress = true; progress;) {
    progress = false;
    for (std::size_t i = 0; i < items.size(); ++i) {
      const Item& it = items[i];
      if (gone[i] || it.pinned || referred[i] > 0 || AgeSeconds(it.created) < r.min_age_s) continue;
      if (!over_kind(it.kind) && !over_total()) continue;
      if (!dry_run) Remove(it.kind, it.id);
      gone[i] = true;
      c.removed.emplace_back(it.kind, it.id);
      c.freed_bytes += bytes[i];
      total -= bytes[i];
      --count[it.kind];
      for (std::size_t j : out_refs[i]) --referred[j];
      progress = true;
      break;  // what it referred to may be free now, and it is older: start again
    }
  }
  auto kept_why = [&](const std::string& kind) {
    std::size_t pinned = 0, refd = 0, young = 0;
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (gone[i] || (!kind.empty() && items[i].kind != kind)) continue;
      if (items[i].pinned) ++pinned;
      else if (referred[i] > 0) ++refd;
      else if (AgeSeconds(items[i].created) < r.min_age_s) ++young;
    }
    return fmt::format("{} pinned, {} referred to by items that stay, {} younger than {:.0f} s", pinned, refd,
                       young, r.min_age_s);
  };
  for (const auto& [k, n] : r.max_count)
    if (over_kind(k)) c.unmet.push_back(fmt::format("{} {}s kept (limit {}): {}", count[k], k, n, kept_why(k)));
  if (over_total())
    c.unmet.push_back(fmt::format("{} bytes kept (limit {}): {}", total, r.max_bytes, kept_why("")));
  return c;
}

std::string Store::IntegrityCheck() const {
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, "PRAGMA integrity_check");
  std::string out;
  while (s.Step()) out += (out.empty() ? "" : "; ") + s.Text(0);
  return out;
}

}  // namespace sweep::store
