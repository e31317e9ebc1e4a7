// Point-cloud readers on arbitrary bytes: PLY (scn::LoadPointCloudPly) and
// PCD (client LoadPointCloudPcd), chosen by SCN_FUZZ_CLOUD_FORMAT (0 PLY,
// 1 PCD). Both read from a path, so the input goes through a file. A loaded
// cloud must pass the engine's own validation when it is not empty (PCD
// drops non-finite points; PLY refuses them).
#include <cstddef>
#include <cstdint>

#include "client/cloud_io.h"
#include "core/engine/collision_checker.h"
#include "core/geometry/mesh_io.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
#if SCN_FUZZ_CLOUD_FORMAT == 0
  const std::string path = scn::fuzz::WriteInputFile(data, size, ".ply");
  auto cloud = scn::LoadPointCloudPly(path);
#else
  const std::string path = scn::fuzz::WriteInputFile(data, size, ".pcd");
  int64_t dropped = -1;
  auto cloud = scn::client::LoadPointCloudPcd(path, &dropped);
  if (cloud.ok()) scn::fuzz::Check(dropped >= 0, "dropped count not set");
#endif
  if (!cloud.ok() || cloud->rows() == 0) return 0;
  const absl::Status valid = scn::ValidateCloud(cloud->data(), cloud->rows(), cloud->rows(), "fuzz");
  scn::fuzz::Check(valid.ok(), "a loaded cloud with a non-finite point");
  return 0;
}
