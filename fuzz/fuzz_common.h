// fuzz/fuzz_common.h: what every fuzz target shares.
//
// The bytes are read through a std::istream over libFuzzer's buffer (no copy here; read_mesh makes
// its one std::string of them). Only meshsal::Error is caught: anything else that escapes
// (std::bad_alloc, std::length_error, ...) aborts, and libFuzzer reports it as a crash, as it does
// segfaults, sanitizer reports, hangs (-timeout) and memory blow-ups (-rss_limit_mb).
#pragma once

#include "mesh_check.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/mesh.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <istream>
#include <streambuf>

namespace meshsal::fuzz {

/// A read-only, seekable stream buffer over bytes it does not own.
class ByteBuffer : public std::streambuf {
public:
  ByteBuffer(const std::uint8_t* data, std::size_t size) {
    // only read through the get area; the cast is for std::streambuf's interface
    char* p = const_cast<char*>(reinterpret_cast<const char*>(data));
    setg(p, p, p + size);
  }

protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    char* base = eback();
    char* from = dir == std::ios_base::beg ? base : dir == std::ios_base::cur ? gptr() : egptr();
    const off_type at = (from - base) + off;
    if (at < 0 || at > egptr() - base) return pos_type(off_type(-1));
    setg(base, base + at, egptr());
    return pos_type(at);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode mode) override {
    return seekoff(off_type(pos), std::ios_base::beg, mode);
  }
};

/// Reads the bytes as `format`; false when read_mesh refused them with a meshsal::Error.
inline bool read(const std::uint8_t* data, std::size_t size, const char* format, Mesh& mesh) {
  ByteBuffer buffer(data, size);
  std::istream in(&buffer);
  try {
    read_mesh(in, format, mesh);
    return true;
  } catch (const Error&) {
    return false;
  }
}

}  // namespace meshsal::fuzz

// Library warnings (degenerate faces dropped, ...) would flood the fuzzer's output.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (!std::getenv("MESHSAL_FUZZ_VERBOSE")) meshsal::set_log_level(meshsal::LogLevel::Quiet);
  return 0;
}
