#include "core/training/cpu_allocator.h"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>
#include <sys/mman.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace scn::internal {
namespace {

constexpr size_t kMinCachedBytes = size_t{1} << 20;  // smaller: plain malloc
constexpr size_t kMaxCachedBytes = size_t{6} << 30;  // free-list cap
constexpr size_t kAlignment = 64;

// Size classes: multiples of 1/8 of the enclosing power of two (>= 1 MiB), so
// waste is below 12.5% and shapes that vary a little still hit the cache.
size_t SizeClass(size_t n) {
  size_t p = kMinCachedBytes;
  while (p < n) p <<= 1;
  const size_t step = p >> 3;
  return (n + step - 1) / step * step;
}

class CachingCpuAllocator final : public c10::Allocator {
 public:
  c10::DataPtr allocate(size_t nbytes) const override {
    void* p = Allocate(nbytes);
    return {p, p, &Delete, c10::Device(c10::DeviceType::CPU)};
  }
  c10::DeleterFnPtr raw_deleter() const override { return &Delete; }

  static CachingCpuAllocator& Get() {
    static CachingCpuAllocator* instance = new CachingCpuAllocator();  // never destroyed
    return *instance;
  }

  CpuAllocatorStats Stats() {
    std::lock_guard<std::mutex> lock(mu_);
    return stats_;
  }

 private:
  void* Allocate(size_t nbytes) const {
    auto* self = const_cast<CachingCpuAllocator*>(this);
    if (nbytes < kMinCachedBytes) {
      void* p = nullptr;
      if (posix_memalign(&p, kAlignment, nbytes == 0 ? kAlignment : nbytes) != 0) {
        throw std::bad_alloc();
      }
      return p;
    }
    const size_t size = SizeClass(nbytes);
    {
      std::lock_guard<std::mutex> lock(self->mu_);
      auto it = self->free_.find(size);
      if (it != self->free_.end() && !it->second.empty()) {
        void* p = it->second.back();
        it->second.pop_back();
        self->stats_.cached_bytes -= size;
        self->stats_.in_use_bytes += size;
        self->stats_.reused_blocks++;
        self->large_[p] = size;
        return p;
      }
    }
    void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    madvise(p, size, MADV_HUGEPAGE);
    std::lock_guard<std::mutex> lock(self->mu_);
    self->large_[p] = size;
    self->stats_.in_use_bytes += size;
    self->stats_.fresh_blocks++;
    return p;
  }

  static void Delete(void* p) {
    if (p == nullptr) return;
    CachingCpuAllocator& self = Get();
    size_t size = 0;
    {
      std::lock_guard<std::mutex> lock(self.mu_);
      auto it = self.large_.find(p);
      if (it != self.large_.end()) {
        size = it->second;
        self.large_.erase(it);
        self.stats_.in_use_bytes -= size;
        if (self.stats_.cached_bytes + static_cast<int64_t>(size) <=
            static_cast<int64_t>(kMaxCachedBytes)) {
          self.free_[size].push_back(p);
          self.stats_.cached_bytes += size;
          return;
        }
      }
    }
    if (size > 0) {
      munmap(p, size);
    } else {
      std::free(p);
    }
  }

  std::mutex mu_;
  std::unordered_map<void*, size_t> large_;    // live large blocks
  std::map<size_t, std::vector<void*>> free_;  // size class -> blocks
  CpuAllocatorStats stats_;
};

}  // namespace

void InstallCachingCpuAllocator() {
  static std::once_flag once;
  std::call_once(once, [] {
    const char* plain = std::getenv("SCN_TORCH_PLAIN_ALLOCATOR");
    if (plain != nullptr && plain[0] == '1') return;
    // Priority above the default (0) so libtorch keeps ours.
    c10::SetCPUAllocator(&CachingCpuAllocator::Get(), /*priority=*/10);
  });
}

CpuAllocatorStats GetCpuAllocatorStats() { return CachingCpuAllocator::Get().Stats(); }

}  // namespace scn::internal
