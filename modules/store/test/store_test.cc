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

}  // namespace
}  // namespace sweep::store
