// Fuzz target `upload`: the daemon's upload assembler (transport's UploadSpool) driven by a
// client that says anything: the input is a script of BEGIN / CHUNK / COMMIT / ABORT / EXPIRE
// operations with arbitrary sizes, indices, CRCs (each chunk's CRC is right half of the time,
// so that assembly gets deep), ids (new, resumed, or unknown) and three clients. The spool's
// byte limit is 1 MiB, four uploads per client. Whatever the order, the spool must refuse with sweep::Error only and never hand an
// upload to COMMIT unless it holds exactly the declared bytes with the declared CRC.
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "sweep/core/crc32.h"
#include "upload.h"

namespace {
struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  bool empty() const { return n == 0; }
  std::uint32_t U32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4 && n; ++i, ++p, --n) v |= std::uint32_t(*p) << (8 * i);
    return v;
  }
  std::uint8_t U8() { return n ? (--n, *p++) : 0; }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using sweep::transport::detail::UploadSpool;
  const auto dir = (sweep::fuzz::ScratchDir() / "spool").string();
  UploadSpool spool(dir, 3600.0, 1 << 20);
  std::vector<std::string> ids{"", "unknown-id"};
  Reader r{data, size};
  for (int op = 0; op < 64 && !r.empty(); ++op) {
    const std::uint8_t code = r.U8();
    const std::string id = ids[r.U8() % ids.size()];
    sweep::fuzz::Accepting([&] {
      switch (code % 5) {
        case 0: {
          UploadSpool::BeginArgs a;
          a.upload_id = id;
          a.kind = (r.U8() & 1) ? "cloud" : "tum";
          a.total_size = r.U32() % (2u << 20);
          a.chunk_size = r.U32() % 70000;
          a.chunk_count = r.U32() % 70;
          a.total_crc32 = r.U32();
          a.client = std::string(1, static_cast<char>('a' + r.U8() % 3));
          ids.push_back(spool.Begin(a).first);
          break;
        }
        case 1: {
          const std::uint32_t index = r.U8();
          const std::size_t len = std::min<std::size_t>(r.U32() % 70000, r.n);
          const std::uint8_t* bytes = r.p;
          r.p += len;
          r.n -= len;
          const std::uint32_t crc = (r.U8() & 1) ? sweep::Crc32(bytes, len) : r.U32();
          spool.Chunk(id, index, crc, bytes, len);
          break;
        }
        case 2: {
          std::vector<std::uint32_t> missing;
          const std::uint32_t crc = r.U32();
          (void)spool.Commit(id, crc, [&](const std::string& file, const std::string&) {
            std::ifstream in(file, std::ios::binary);
            const std::vector<char> got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            if (sweep::Crc32(got.data(), got.size()) != crc) __builtin_trap();  // handed over damaged
            return std::string("scan-1");
          }, &missing);
          break;
        }
        case 3:
          spool.Abort(id);
          break;
        default:
          (void)spool.Expire();
          (void)spool.size();
      }
    });
  }
  return 0;
}
