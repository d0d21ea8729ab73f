#pragma once
// Helpers shared by the fuzz targets (tests/fuzz/README.md). A target hands the fuzzer's bytes
// to a real decoder exactly as sweep-plan or sweepd would: most decoders read files, so the
// bytes are written to a file in a private scratch directory first.
//
// The rule every target enforces: a decoder may refuse an input only with sweep::Error (the
// exit-2 / error-reply path). Any other exception, a crash, a sanitizer report, a hang or an
// allocation beyond the fuzzer's RSS limit is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include <unistd.h>

#include "sweep/core/check.h"
#include "sweep/core/log.h"

namespace sweep::fuzz {

/// The decoders' warnings (dropped normals, skipped points) are expected on fuzzed input and
/// would only slow the run; SWEEP_FUZZ_VERBOSE keeps them.
inline const bool kQuietLogs = [] {
  if (!std::getenv("SWEEP_FUZZ_VERBOSE")) sweep::log::SetLevel(sweep::log::Level::kOff);
  return true;
}();

/// A scratch directory of this process, created on first use and removed at exit.
inline const std::filesystem::path& ScratchDir() {
  struct Dir {
    std::filesystem::path path;
    Dir() {
      const char* tmp = std::getenv("TMPDIR");
      path = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
             ("sweep-fuzz-" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// Writes `data` to ScratchDir()/name and returns the path.
inline std::string WriteScratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path p = ScratchDir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p.string();
}

/// Runs `f`; sweep::Error (a clear refusal) is the accepted way to say no.
template <typename F>
void Accepting(F&& f) {
  try {
    f();
  } catch (const sweep::Error& e) {
    static const bool verbose = std::getenv("SWEEP_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "refused: %s\n", e.what());
  }
}

}  // namespace sweep::fuzz
