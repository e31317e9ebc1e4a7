#include "core/baselines/common.h"

#include <cmath>

namespace scn::baselines {

absl::Status ValidateVolume(const Aabb& volume_M) {
  if (!volume_M.min.allFinite() || !volume_M.max.allFinite() ||
      !(volume_M.min.array() < volume_M.max.array()).all())
    return absl::InvalidArgumentError("volume_M must be finite with min < max on every axis");
  return absl::OkStatus();
}

}  // namespace scn::baselines
