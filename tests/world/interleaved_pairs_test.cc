#include "core/world/interleaved_pairs.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

namespace scn {
namespace {

// A finite source whose pairs carry their source tag and position.
class CountingSource : public PairSource {
 public:
  CountingSource(uint64_t tag, int64_t size) : tag_(tag), size_(size) {}
  absl::StatusOr<PairSample> Next() override {
    if (next_ >= size_) return absl::OutOfRangeError("end");
    PairSample p;
    p.seed = tag_;
    p.pair_index = static_cast<uint64_t>(next_++);
    return p;
  }
  absl::Status Rewind() override {
    next_ = 0;
    return absl::OkStatus();
  }
  int64_t size() const override { return size_; }

 private:
  uint64_t tag_;
  int64_t size_;
  int64_t next_ = 0;
};

std::unique_ptr<InterleavedPairSource> Make(double share, int64_t first_pair = 0) {
  auto s = InterleavedPairSource::Create(std::make_unique<CountingSource>(1, 50),
                                         std::make_unique<CountingSource>(2, 7), share, 99,
                                         first_pair);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *std::move(s) : nullptr;
}

TEST(InterleavedPairSource, DrawsTheSecondSourceAtItsShare) {
  auto source = Make(0.3);
  ASSERT_NE(source, nullptr);
  int second = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    auto p = source->Next();
    ASSERT_TRUE(p.ok()) << p.status();
    second += p->seed == 2;
  }
  EXPECT_NEAR(static_cast<double>(second) / n, 0.3, 0.03);
  EXPECT_EQ(source->size(), -1);
}

TEST(InterleavedPairSource, ARunOpenedAtPairNContinuesTheSameSequence) {
  auto whole = Make(0.4);
  ASSERT_NE(whole, nullptr);
  std::vector<std::pair<uint64_t, uint64_t>> expected;
  for (int i = 0; i < 300; ++i) {
    auto p = whole->Next();
    ASSERT_TRUE(p.ok());
    expected.emplace_back(p->seed, p->pair_index);
  }
  // Both sources wrap (7 and 50 pairs) well before pair 123.
  auto resumed = Make(0.4, 123);
  ASSERT_NE(resumed, nullptr);
  for (int i = 123; i < 300; ++i) {
    auto p = resumed->Next();
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(std::make_pair(p->seed, p->pair_index), expected[i]) << "pair " << i;
  }
  ASSERT_TRUE(resumed->Rewind().ok());
  auto first = resumed->Next();
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(std::make_pair(first->seed, first->pair_index), expected[0]);
}

TEST(InterleavedPairSource, ShareZeroAndOneUseOneSource) {
  for (double share : {0.0, 1.0}) {
    auto source = Make(share);
    ASSERT_NE(source, nullptr);
    for (int i = 0; i < 100; ++i) {
      auto p = source->Next();
      ASSERT_TRUE(p.ok());
      EXPECT_EQ(p->seed, share == 0.0 ? 1u : 2u);
    }
  }
}

TEST(InterleavedPairSource, RefusesBadArguments) {
  auto make = [](std::unique_ptr<PairSource> a, std::unique_ptr<PairSource> b, double share,
                 int64_t first) {
    return InterleavedPairSource::Create(std::move(a), std::move(b), share, 1, first).status();
  };
  EXPECT_TRUE(absl::IsInvalidArgument(make(nullptr, std::make_unique<CountingSource>(2, 3), 0.5, 0)));
  EXPECT_TRUE(absl::IsInvalidArgument(make(std::make_unique<CountingSource>(1, 3),
                                           std::make_unique<CountingSource>(2, 0), 0.5, 0)));
  EXPECT_TRUE(absl::IsInvalidArgument(make(std::make_unique<CountingSource>(1, 3),
                                           std::make_unique<CountingSource>(2, 3), 1.5, 0)));
  EXPECT_TRUE(absl::IsInvalidArgument(make(std::make_unique<CountingSource>(1, 3),
                                           std::make_unique<CountingSource>(2, 3), 0.5, -1)));
}

}  // namespace
}  // namespace scn
