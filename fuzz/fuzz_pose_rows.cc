// Pose and configuration lists (client ParseRows + PosesFromRows) on
// arbitrary text: the first byte picks CSV or JSON. PosesFromRows does not
// validate rotations (the service does), so the accepted poses then go
// through the engine's ValidatePoses as a request would.
#include <cstddef>
#include <cstdint>

#include "client/cloud_io.h"
#include "core/engine/collision_checker.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const bool json = (data[0] & 1) != 0;
  const std::string text = scn::fuzz::AsString(data + 1, size - 1);
  auto rows = scn::client::ParseRows(text, json, "poses");
  if (!rows.ok()) return 0;
  auto poses = scn::client::PosesFromRows(*rows);
  if (!poses.ok()) return 0;
  scn::fuzz::Check(poses->size() == rows->size() * 12, "not 12 floats per pose row");
  const int64_t n = static_cast<int64_t>(rows->size());
  (void)scn::ValidatePoses(poses->data(), n, n);
  return 0;
}
