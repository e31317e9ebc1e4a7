// Tests of core/common/plot.h (kept with the model tests, its main user).
#include "core/common/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace scn {
namespace {

int CountColor(const RgbImage& im, uint8_t r, uint8_t g, uint8_t b) {
  int n = 0;
  for (size_t i = 0; i < im.rgb.size(); i += 3) {
    n += im.rgb[i] == r && im.rgb[i + 1] == g && im.rgb[i + 2] == b;
  }
  return n;
}

TEST(PlotTest, NiceTicks) {
  const auto unit = NiceTicks(0, 1, 5);
  ASSERT_EQ(unit.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(unit[i], 0.2 * i, 1e-12);
  const auto t = NiceTicks(0.13, 0.87, 6);
  ASSERT_FALSE(t.empty());
  EXPECT_GE(t.front(), 0.13);
  EXPECT_LE(t.back(), 0.87 + 1e-12);
  EXPECT_NEAR(t[1] - t[0], 0.2, 1e-12);  // raw step 0.123 rounds up to 0.2
  const auto big = NiceTicks(0, 950, 5);
  EXPECT_NEAR(big[1] - big[0], 200, 1e-9);
  EXPECT_TRUE(NiceTicks(1, 1, 5).empty());
  EXPECT_TRUE(NiceTicks(NAN, 1, 5).empty());
}

TEST(PlotTest, TextUsesTheBuiltInFont) {
  RgbImage im(60, 12);
  DrawText(&im, 1, 1, "Ab1", {0, 0, 0});
  const int ink = CountColor(im, 0, 0, 0);
  EXPECT_GT(ink, 20);
  EXPECT_EQ(TextWidth("Ab1"), 17);
  // Unknown characters render as '?', not as nothing.
  RgbImage q(10, 10), u(10, 10);
  DrawText(&q, 0, 0, "?", {0, 0, 0});
  DrawText(&u, 0, 0, "\x01", {0, 0, 0});
  EXPECT_EQ(q.rgb, u.rgb);
}

TEST(PlotTest, SeriesLegendAndFile) {
  PlotSeries a, b;
  a.name = "loss";
  b.name = "AP";
  for (int i = 0; i < 20; ++i) {
    a.x.push_back(i);
    a.y.push_back(std::exp(-0.2 * i));
    b.x.push_back(i);
    b.y.push_back(i == 10 ? NAN : 1 - std::exp(-0.3 * i));
  }
  a.color = {255, 0, 0};
  b.color = {0, 0, 255};
  PlotOptions o;
  o.title = "Training";
  o.x_label = "epoch";
  o.y_label = "value";
  const RgbImage im = RenderLinePlot({a, b}, o);
  EXPECT_EQ(im.width, 800);
  EXPECT_EQ(im.height, 500);
  EXPECT_GT(CountColor(im, 255, 0, 0), 500);  // the red line and its legend swatch
  EXPECT_GT(CountColor(im, 0, 0, 255), 500);
  EXPECT_GT(CountColor(im, 0, 0, 0), 1000);  // axes, ticks, text
  const std::string path = (std::filesystem::temp_directory_path() / "scn_plot_test.png").string();
  ASSERT_TRUE(WriteLinePlot(path, {a, b}, o).ok());
  EXPECT_GT(std::filesystem::file_size(path), 1000u);
  // Degenerate input draws without crashing.
  PlotSeries one;
  one.x = {1};
  one.y = {1};
  const RgbImage single = RenderLinePlot({one}, o);
  EXPECT_GT(CountColor(single, 31, 119, 180), 10);  // a marker in the first palette colour
  RenderLinePlot({}, o);
}

}  // namespace
}  // namespace scn
