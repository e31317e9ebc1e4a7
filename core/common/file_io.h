// Whole-file reads and writes with errors that name the path. The project
// read and wrote files in several places, each with its own error codes and
// one rename-into-place that ignored every failure; these are the one copy.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace scn {

// The bytes of the regular file at `path`.
// NotFound ("<path>: no such file") when it does not exist; InvalidArgument
// when it is not a regular file (a directory, say) or cannot be opened or read.
absl::StatusOr<std::string> ReadFile(const std::string& path);

// Writes `bytes` to `path`, replacing what was there (not atomic: a reader
// may see a partial file). Every step is checked: InvalidArgument when the
// file cannot be opened, ResourceExhausted when the disk is full, Internal
// for other write errors.
absl::Status WriteFile(const std::string& path, absl::string_view bytes);

// Writes `bytes` to `path` so that a reader sees either the old file or the
// whole new one, never a part: to a fresh temporary file in the same
// directory (a rename is only atomic within one file system), fsync, rename
// over `path`, then fsync the directory so the rename itself survives a
// crash. Every step is checked; on failure the temporary file is removed and
// `path` is left as it was. PermissionDenied when the temporary file cannot
// be created or renamed, ResourceExhausted when writing or flushing it fails.
// The parent directory must exist.
absl::Status WriteFileAtomic(const std::string& path, absl::string_view bytes);

}  // namespace scn
