#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "sweep/core/check.h"
#include "sweep/store/store.h"

namespace fs = std::filesystem;

namespace sweep::store {
namespace {

std::string TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("sweep_store_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

TEST(Store, PutGetListCountRemove) {
  const auto dir = TempDir("basic");
  Store s(dir);
  Item a{"plan", "pl-1", "", R"({"cost":1})", R"({"format":"x"})"};
  s.Put(a);
  s.PutBytes(Item{"scan", "sc-1", "", "{}", ""}, {1, 2, 3});
  auto got = s.Get("plan", "pl-1");
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->meta, R"({"cost":1})");
  EXPECT_EQ(got->doc, R"({"format":"x"})");
  EXPECT_FALSE(got->created.empty());
  auto scan = s.Get("scan", "sc-1");
  ASSERT_TRUE(scan && scan->has_blob);
  EXPECT_EQ(scan->blob_bytes, 3u);
  EXPECT_EQ(fs::file_size(s.BlobPath("scan", "sc-1")), 3u);
  EXPECT_EQ(s.Count("plan"), 1u);
  EXPECT_EQ(s.List("plan").size(), 1u);
  EXPECT_TRUE(s.List("plan")[0].doc.empty());
  EXPECT_EQ(s.List("plan", true)[0].doc, R"({"format":"x"})");
  EXPECT_FALSE(s.Get("plan", "nope").has_value());
  EXPECT_TRUE(s.Remove("scan", "sc-1"));
  EXPECT_FALSE(fs::exists(s.BlobPath("scan", "sc-1")));
  fs::remove_all(dir);
}

TEST(Store, CountsKeptInMemoryAgreeWithTheDatabase) {
  const auto dir = TempDir("counts");
  {
    Store s(dir);
    for (int i = 0; i < 5; ++i) s.Put(Item{"plan", "pl-" + std::to_string(i), "", "{}", "{}"});
    s.Put(Item{"plan", "pl-2", "", "{}", R"({"replaced":true})"});  // a replacement is not a new item
    s.PutBytes(Item{"scan", "sc-1", "", "{}", ""}, {1, 2, 3});
    EXPECT_EQ(s.Count("plan"), 5u);
    EXPECT_EQ(s.Count("scan"), 1u);
    EXPECT_TRUE(s.Remove("plan", "pl-0"));
    EXPECT_FALSE(s.Remove("plan", "pl-0"));
    EXPECT_EQ(s.Count("plan"), 4u);
    EXPECT_EQ(s.Count("no-such-kind"), 0u);
    for (const char* k : kKinds) EXPECT_EQ(s.Count(k), s.List(k).size()) << k;
  }
  Store again(dir);  // read back from the database at open
  EXPECT_EQ(again.Count("plan"), 4u);
  EXPECT_EQ(again.Count("scan"), 1u);
  EXPECT_EQ(again.Count("trajectory"), 0u);
  fs::remove_all(dir);
}

TEST(Store, RejectsBadKindAndId) {
  const auto dir = TempDir("bad");
  Store s(dir);
  EXPECT_THROW(s.Put(Item{"bogus", "x"}), Error);
  EXPECT_THROW(s.Put(Item{"plan", "../escape"}), Error);
  EXPECT_THROW(s.Put(Item{"plan", ""}), Error);
  fs::remove_all(dir);
}

TEST(Store, ReopenKeepsItemsAndRemovesOrphans) {
  const auto dir = TempDir("reopen");
  {
    Store s(dir);
    s.PutBytes(Item{"scan", "sc-keep"}, std::vector<std::uint8_t>(1000, 7));
  }
  // A blob without a row (as after a crash between rename and commit).
  {
    std::ofstream o(dir + "/blobs/scan/sc-orphan");
    o << "x";
  }
  Store s(dir);
  EXPECT_TRUE(s.Get("scan", "sc-keep").has_value());
  EXPECT_TRUE(fs::exists(s.BlobPath("scan", "sc-keep")));
  EXPECT_FALSE(fs::exists(dir + "/blobs/scan/sc-orphan"));
  fs::remove_all(dir);
}

TEST(Store, AcknowledgedPutsSurviveSigkill) {
  const auto dir = TempDir("kill");
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(pipefd[0]);
    Store s(dir);
    for (int i = 0;; ++i) {
      s.PutBytes(Item{"plan", "pl-" + std::to_string(i), "", "{}", "{\"i\":" + std::to_string(i) + "}"},
                 std::vector<std::uint8_t>(4096, static_cast<std::uint8_t>(i)));
      // Acknowledge only after Put returned.
      if (::write(pipefd[1], &i, sizeof(i)) != sizeof(i)) ::_exit(1);
    }
  }
  ::close(pipefd[1]);
  int last = -1, v = 0;
  while (last < 40 && ::read(pipefd[0], &v, sizeof(v)) == sizeof(v)) last = v;
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  while (::read(pipefd[0], &v, sizeof(v)) == sizeof(v)) last = v;
  ::close(pipefd[0]);
  ASSERT_GE(last, 40);
  Store s(dir);
  for (int i = 0; i <= last; ++i) {
    auto it = s.Get("plan", "pl-" + std::to_string(i));
    ASSERT_TRUE(it.has_value()) << "acknowledged item " << i << " lost";
    EXPECT_EQ(it->doc, "{\"i\":" + std::to_string(i) + "}");
    EXPECT_EQ(fs::file_size(s.BlobPath("plan", it->id)), 4096u);
  }
  fs::remove_all(dir);
}

TEST(Store, RetentionRemovesTheOldestItemsNothingKeeps) {
  // scan <- scene <- surface <- plan <- trajectory: a chain that keeps its ancestors; a pinned
  // scan and a young one are kept too.
  const auto dir = TempDir("retention");
  Store s(dir);
  const std::string old = "2026-01-01T00:00:00Z";
  for (int i = 0; i < 5; ++i) {
    Item scan{"scan", "sc-" + std::to_string(i), old, "{}", ""};
    s.PutBytes(scan, std::vector<std::uint8_t>(1000, 1));
  }
  s.Put(Item{"scene", "scene-1", old, R"({"scan":"sc-1"})", ""});
  s.Put(Item{"surface", "surf-1", old, R"({"scene":"scene-1"})", ""});
  s.Put(Item{"plan", "plan-1", old, "{}", R"({"surfaces":["surf-1"]})"});
  s.PutBytes(Item{"scan", "sc-young", "", "{}", ""}, std::vector<std::uint8_t>(1000, 1));  // created now
  ASSERT_TRUE(s.SetPinned("scan", "sc-3", true));
  EXPECT_FALSE(s.SetPinned("scan", "sc-none", true));
  const RefsFn refs = [&](const Item& it) {
    std::vector<std::pair<std::string, std::string>> r;
    if (it.kind == "scene") r.emplace_back("scan", it.meta.substr(9, 4));
    if (it.kind == "surface") r.emplace_back("scene", "scene-1");
    if (it.kind == "plan") {
      const auto full = s.Get("plan", it.id);  // references in the document
      if (full && full->doc.find("surf-1") != std::string::npos) r.emplace_back("surface", "surf-1");
    }
    return r;
  };
  Retention r;
  r.max_count["scan"] = 2;
  // Dry run first: it tells and removes nothing.
  const Collection dry = s.Collect(r, refs, true);
  EXPECT_EQ(s.Count("scan"), 6u);
  ASSERT_EQ(dry.removed.size(), 3u);
  const Collection c = s.Collect(r, refs);
  EXPECT_EQ(c.removed, dry.removed);
  // Removed: the oldest free scans (0, 2, 4); kept: sc-1 (its scene), sc-3 (pinned), the young one.
  EXPECT_EQ(c.removed, (std::vector<std::pair<std::string, std::string>>{{"scan", "sc-0"}, {"scan", "sc-2"},
                                                                          {"scan", "sc-4"}}));
  EXPECT_GE(c.freed_bytes, 3000u);
  EXPECT_FALSE(fs::exists(s.BlobPath("scan", "sc-0")));
  ASSERT_EQ(c.unmet.size(), 1u);
  EXPECT_NE(c.unmet[0].find("3 scans kept (limit 2): 1 pinned, 1 referred to by items that stay, 1 younger"),
            std::string::npos) << c.unmet[0];
  // Without the plan the chain frees itself in one collection: surface, scene, then sc-1.
  Retention all;
  all.max_bytes = 1500;  // less than the two scans that must stay
  ASSERT_TRUE(s.Remove("plan", "plan-1"));
  const Collection c2 = s.Collect(all, refs);
  EXPECT_EQ(c2.removed, (std::vector<std::pair<std::string, std::string>>{{"surface", "surf-1"},
                                                                           {"scene", "scene-1"},
                                                                           {"scan", "sc-1"}}));
  ASSERT_EQ(c2.unmet.size(), 1u);
  EXPECT_NE(c2.unmet[0].find("bytes kept (limit 1500): 1 pinned, 0 referred to by items that stay, 1 younger"),
            std::string::npos) << c2.unmet[0];
  EXPECT_FALSE(s.Get("scan", "sc-1").has_value());
  EXPECT_FALSE(s.Get("surface", "surf-1").has_value());
  EXPECT_TRUE(s.Get("scan", "sc-3").has_value());     // pinned
  EXPECT_TRUE(s.Get("scan", "sc-young").has_value());  // young
  const Usage u = s.GetUsage();
  EXPECT_EQ(u.kinds.at("scan").count, 2u);
  EXPECT_EQ(u.kinds.at("scan").pinned, 1u);
  EXPECT_GE(u.kinds.at("scan").bytes, 2000u);
  EXPECT_EQ(u.kinds.at("plan").count, 0u);
  EXPECT_GT(u.db_bytes, 0u);
  EXPECT_GT(u.free_bytes, 0u);
  EXPECT_EQ(s.IntegrityCheck(), "ok");
}

TEST(Store, PinningSurvivesReopening) {
  const auto dir = TempDir("migrate");
  {
    Store s(dir);
    s.Put(Item{"plan", "pl-1", "", "{}", "{}"});
  }
  {
    Store s(dir);  // reopening keeps the items and the column
    ASSERT_TRUE(s.Get("plan", "pl-1").has_value());
    EXPECT_FALSE(s.Get("plan", "pl-1")->pinned);
    EXPECT_TRUE(s.SetPinned("plan", "pl-1", true));
  }
  Store s(dir);
  EXPECT_TRUE(s.Get("plan", "pl-1")->pinned);
}

}  // namespace
}  // namespace sweep::store
