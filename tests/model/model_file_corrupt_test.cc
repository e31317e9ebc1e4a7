// Model files the fuzz target (fuzz/fuzz_model_file.cc) turned up; their
// inputs are also in fuzz/corpus/fuzz_model_file/.
#include <gtest/gtest.h>

#include "core/model/model_file.h"

namespace scn {
namespace {

// A zero-size tensor is well-formed for the container (the config check
// refuses it later). Reading it copied zero bytes into an empty vector's null
// data(), which UBSan reports: this test catches it under scripts/sanitize.sh.
TEST(ModelFileCorruptTest, ZeroSizeTensorReadsBack) {
  ModelFile file;
  file.metadata_json = "{}";
  file.tensors.push_back({"empty", {0, 3}, {}});
  file.tensors.push_back({"one", {1}, {2.5f}});
  auto back = ParseModelFile(SerializeModelFile(file), "test");
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->tensors.size(), 2u);
  EXPECT_EQ(back->tensors[0].shape, (std::vector<int64_t>{0, 3}));
  EXPECT_TRUE(back->tensors[0].data.empty());
  EXPECT_EQ(back->tensors[1].data, std::vector<float>{2.5f});
}

}  // namespace
}  // namespace scn
