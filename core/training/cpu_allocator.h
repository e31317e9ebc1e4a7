// A caching CPU allocator for libtorch. Large tensor buffers are freshly
// mmapped by glibc on every allocation, and first touch on this class of
// virtual machine costs about 3 ms per MB, which dominated a training step.
// Blocks of 1 MiB and more are kept in size-class free lists and reused;
// they are backed by transparent huge pages where the kernel allows.
#pragma once

#include <cstddef>
#include <cstdint>

namespace scn::internal {

// Installs the allocator as libtorch's CPU allocator (idempotent, thread-safe).
// Set SCN_TORCH_PLAIN_ALLOCATOR=1 to keep libtorch's default allocator.
void InstallCachingCpuAllocator();

struct CpuAllocatorStats {
  int64_t cached_bytes = 0;   // held in free lists
  int64_t in_use_bytes = 0;   // handed out (large blocks only)
  int64_t fresh_blocks = 0;   // blocks obtained from the OS
  int64_t reused_blocks = 0;  // allocations served from a free list
};
CpuAllocatorStats GetCpuAllocatorStats();

}  // namespace scn::internal
