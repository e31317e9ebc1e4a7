// Files of the tests that start processes: a fresh folder per test for logs,
// port files and reports, and reading one back whole. One copy for every
// such test (the service, driver, planner, scale-out and spawner tests).
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <string>
#include <vector>

#include "core/common/file_io.h"

namespace scn::testing {

// A new folder TempDir()/STEM_XXXXXX; TempDir() itself when mkdtemp fails
// (the test then fails on its own files, which name the folder).
inline std::string MakeTempDir(const std::string& stem) {
  std::string tmpl = ::testing::TempDir() + "/" + stem + "_XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const char* d = ::mkdtemp(buf.data());
  return d ? std::string(d) : ::testing::TempDir();
}

// The whole file, or "" when it cannot be read (a log not written yet).
inline std::string ReadFileOrEmpty(const std::string& path) {
  return ReadFile(path).value_or("");
}

}  // namespace scn::testing
