// Helpers shared by the libFuzzer targets: the input as a string, as a file
// for readers that only take a path, and a check that aborts (so libFuzzer
// records the input) when a parser accepts something it should not.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace scn::fuzz {

inline std::string AsString(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// One file per process (libFuzzer's -jobs/-workers run several processes),
// rewritten for every input; `ext` matters to readers that dispatch on it.
inline std::string WriteInputFile(const uint8_t* data, size_t size, const char* ext) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path = std::string(dir && *dir ? dir : "/tmp") + "/scn_fuzz_" +
                           std::to_string(static_cast<long>(getpid())) + ext;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path;
}

// An accepted result that breaks the reader's documented contract is a bug
// just like a crash: report it and abort.
inline void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz: contract violated: %s\n", what);
    std::abort();
  }
}

}  // namespace scn::fuzz
