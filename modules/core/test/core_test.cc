#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <thread>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/core/check.h"
#include "sweep/core/crc32.h"
#include "sweep/core/expected.h"
#include "sweep/core/ids.h"
#include "sweep/core/status.h"

namespace sweep {
namespace {

TEST(Status, NamesRoundTrip) {
  for (int i = 0; i <= static_cast<int>(Status::kInternal); ++i) {
    const auto s = static_cast<Status>(i);
    EXPECT_EQ(StatusFromString(ToString(s)), s) << i;
  }
  EXPECT_EQ(StatusFromString("no_such_status"), Status::kInternal);
}

TEST(Status, ExitCodesFollowContract) {
  EXPECT_EQ(ExitCode(Status::kOk), 0);
  EXPECT_EQ(ExitCode(Status::kInvalidArgument), 2);
  EXPECT_EQ(ExitCode(Status::kInfeasible), 3);
  EXPECT_EQ(ExitCode(Status::kUnreachable), 3);
  EXPECT_EQ(ExitCode(Status::kTimeLimit), 4);
  EXPECT_EQ(ExitCode(Status::kCancelled), 4);
  EXPECT_EQ(ExitCode(Status::kUnavailable), 5);
  EXPECT_EQ(ExitCode(Status::kDeadlineExceeded), 5);
  EXPECT_EQ(ExitCode(Status::kInternal), 1);
}

TEST(Expected, HoldsValueOrFailure) {
  Expected<int> a = 3;
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(*a, 3);
  Expected<int> b(Status::kInfeasible, "no tour");
  EXPECT_FALSE(b.ok());
  EXPECT_EQ(b.status(), Status::kInfeasible);
  EXPECT_EQ(b.message(), "no tour");
}

TEST(Check, ThrowUnlessNamesTheValue) {
  const double width = -0.5;
  try {
    SWEEP_THROW_UNLESS(width > 0, "sensor width must be > 0, got {}", width);
    FAIL() << "did not throw";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("-0.5"), std::string::npos);
  }
}

TEST(Check, AbortsOnBrokenInvariant) {
  EXPECT_DEATH(SWEEP_CHECK(1 + 1 == 3), "internal check failed");
}

TEST(Crc32, MatchesKnownVector) {
  const char* s = "123456789";
  EXPECT_EQ(Crc32(s, std::strlen(s)), 0xCBF43926u);
  // Incremental equals one-shot.
  const std::uint32_t part = Crc32(s, 4);
  EXPECT_EQ(Crc32(s + 4, 5, part), 0xCBF43926u);
}

TEST(Crc32, SlicedEqualsTheBitwiseDefinitionAtEveryLengthAndAlignment) {
  // The definition, one bit at a time, against the table-sliced implementation.
  auto bitwise = [](const unsigned char* p, std::size_t n, std::uint32_t crc) {
    crc = ~crc;
    for (std::size_t i = 0; i < n; ++i) {
      crc ^= p[i];
      for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? 0xEDB88320u ^ (crc >> 1) : (crc >> 1);
    }
    return ~crc;
  };
  std::vector<unsigned char> buf(4096 + 16);
  std::uint32_t x = 12345;
  for (auto& b : buf) {
    x = x * 1103515245u + 12345u;
    b = static_cast<unsigned char>(x >> 16);
  }
  for (std::size_t off = 0; off < 8; ++off) {
    for (std::size_t n : {0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 1000, 4096}) {
      EXPECT_EQ(Crc32(buf.data() + off, n), bitwise(buf.data() + off, n, 0)) << off << " " << n;
      // Continued from a partial CRC at an odd split.
      const std::size_t cut = n / 3;
      EXPECT_EQ(Crc32(buf.data() + off + cut, n - cut, Crc32(buf.data() + off, cut)), bitwise(buf.data() + off, n, 0));
    }
  }
}

TEST(Ids, UniqueAndValid) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) {
    auto id = NewId("pl");
    EXPECT_TRUE(IsValidId(id)) << id;
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 1000u);
  EXPECT_FALSE(IsValidId(""));
  EXPECT_FALSE(IsValidId("../etc"));
  EXPECT_FALSE(IsValidId("a b"));
}

TEST(Deadline, ExpiresAndCancelIsShared) {
  auto d = Deadline::In(0.01);
  EXPECT_FALSE(d.expired());
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(d.expired());
  EXPECT_FALSE(Deadline::Never().expired());
  CancelToken t;
  CancelToken copy = t;
  copy.Cancel();
  EXPECT_TRUE(t.cancelled());
}

TEST(StopCondition, TheReasonIsCancelledWhenCancelledEvenPastTheDeadline) {
  StopCondition s;
  EXPECT_FALSE(s.should_stop());
  s.deadline = Deadline::In(-1);
  EXPECT_TRUE(s.should_stop());
  EXPECT_EQ(s.reason(), Status::kTimeLimit);
  s.cancel.Cancel();
  EXPECT_EQ(s.reason(), Status::kCancelled);
  StopCondition only_cancelled;
  only_cancelled.cancel.Cancel();
  EXPECT_EQ(only_cancelled.reason(), Status::kCancelled);
}

}  // namespace
}  // namespace sweep
