#include "sweep/store/store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "sweep/core/check.h"
#include "sweep/core/ids.h"
#include "sweep/core/log.h"

namespace fs = std::filesystem;

namespace sweep::store {

namespace {
void CheckKind(const std::string& kind) {
  for (const char* k : kKinds)
    if (kind == k) return;
  SWEEP_THROW(Status::kInvalidArgument, "unknown store kind '{}'", kind);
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
  db_->Exec("PRAGMA user_version=1");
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
  Commit(item, !blob_file.empty(), bytes);
}

void Store::PutBytes(const Item& item, const std::vector<std::uint8_t>& blob) {
  CheckKind(item.kind);
  SWEEP_THROW_UNLESS(IsValidId(item.id), "invalid store id '{}'", item.id);
  const std::string tmp = BlobPath(item.kind, item.id) + ".in";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    o.write(reinterpret_cast<const char*>(blob.data()), static_cast<std::streamsize>(blob.size()));
    SWEEP_THROW_UNLESS(o.good(), "cannot write blob '{}'", tmp);
  }
  Put(item, tmp);
}

std::optional<Item> Store::Get(const std::string& kind, const std::string& id) const {
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, "SELECT created, meta, doc, has_blob, blob_bytes FROM items WHERE kind=?1 AND id=?2");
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
  return it;
}

std::vector<Item> Store::List(const std::string& kind, bool with_docs) const {
  CheckKind(kind);
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, with_docs ? "SELECT id, created, meta, has_blob, blob_bytes, doc FROM items WHERE kind=?1 ORDER BY seq"
                            : "SELECT id, created, meta, has_blob, blob_bytes FROM items WHERE kind=?1 ORDER BY seq");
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
    if (with_docs) it.doc = s.Text(5);
    out.push_back(std::move(it));
  }
  return out;
}

std::size_t Store::Count(const std::string& kind) const {
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, "SELECT COUNT(*) FROM items WHERE kind=?1");
  s.Bind(1, kind);
  s.Step();
  return static_cast<std::size_t>(s.Int(0));
}

bool Store::Remove(const std::string& kind, const std::string& id) {
  std::lock_guard<std::mutex> lk(mu_);
  Stmt s(db_->db, "DELETE FROM items WHERE kind=?1 AND id=?2");
  s.Bind(1, kind).Bind(2, id);
  s.Step();
  const bool removed = sqlite3_changes(db_->db) > 0;
  std::error_code ec;
  fs::remove_all(BlobPath(kind, id), ec);
  return removed;
}

}  // namespace sweep::store
