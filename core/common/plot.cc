#include "core/common/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace scn {
namespace {

constexpr int kGlyphW = 5, kGlyphH = 7, kCellW = 6;

struct Glyph {
  char c;
  const char* rows[kGlyphH];
};

// The built-in font, one row string per pixel row ('#' = ink).
constexpr Glyph kFont[] = {
    {' ', {"     ", "     ", "     ", "     ", "     ", "     ", "     "}},
    {'0', {" ### ", "#   #", "#  ##", "# # #", "##  #", "#   #", " ### "}},
    {'1', {"  #  ", " ##  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "}},
    {'2', {" ### ", "#   #", "    #", "   # ", "  #  ", " #   ", "#####"}},
    {'3', {"#####", "   # ", "  #  ", "   # ", "    #", "#   #", " ### "}},
    {'4', {"   # ", "  ## ", " # # ", "#  # ", "#####", "   # ", "   # "}},
    {'5', {"#####", "#    ", "#### ", "    #", "    #", "#   #", " ### "}},
    {'6', {"  ## ", " #   ", "#    ", "#### ", "#   #", "#   #", " ### "}},
    {'7', {"#####", "    #", "   # ", "  #  ", " #   ", " #   ", " #   "}},
    {'8', {" ### ", "#   #", "#   #", " ### ", "#   #", "#   #", " ### "}},
    {'9', {" ### ", "#   #", "#   #", " ####", "    #", "   # ", " ##  "}},
    {'A', {" ### ", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"}},
    {'B', {"#### ", "#   #", "#   #", "#### ", "#   #", "#   #", "#### "}},
    {'C', {" ### ", "#   #", "#    ", "#    ", "#    ", "#   #", " ### "}},
    {'D', {"#### ", "#   #", "#   #", "#   #", "#   #", "#   #", "#### "}},
    {'E', {"#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#####"}},
    {'F', {"#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#    "}},
    {'G', {" ### ", "#   #", "#    ", "# ###", "#   #", "#   #", " ####"}},
    {'H', {"#   #", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"}},
    {'I', {" ### ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "}},
    {'J', {"  ###", "   # ", "   # ", "   # ", "   # ", "#  # ", " ##  "}},
    {'K', {"#   #", "#  # ", "# #  ", "##   ", "# #  ", "#  # ", "#   #"}},
    {'L', {"#    ", "#    ", "#    ", "#    ", "#    ", "#    ", "#####"}},
    {'M', {"#   #", "## ##", "# # #", "# # #", "#   #", "#   #", "#   #"}},
    {'N', {"#   #", "#   #", "##  #", "# # #", "#  ##", "#   #", "#   #"}},
    {'O', {" ### ", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "}},
    {'P', {"#### ", "#   #", "#   #", "#### ", "#    ", "#    ", "#    "}},
    {'Q', {" ### ", "#   #", "#   #", "#   #", "# # #", "#  # ", " ## #"}},
    {'R', {"#### ", "#   #", "#   #", "#### ", "# #  ", "#  # ", "#   #"}},
    {'S', {" ####", "#    ", "#    ", " ### ", "    #", "    #", "#### "}},
    {'T', {"#####", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  "}},
    {'U', {"#   #", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "}},
    {'V', {"#   #", "#   #", "#   #", "#   #", "#   #", " # # ", "  #  "}},
    {'W', {"#   #", "#   #", "#   #", "# # #", "# # #", "# # #", " # # "}},
    {'X', {"#   #", "#   #", " # # ", "  #  ", " # # ", "#   #", "#   #"}},
    {'Y', {"#   #", "#   #", " # # ", "  #  ", "  #  ", "  #  ", "  #  "}},
    {'Z', {"#####", "    #", "   # ", "  #  ", " #   ", "#    ", "#####"}},
    {'a', {"     ", "     ", " ### ", "    #", " ####", "#   #", " ####"}},
    {'b', {"#    ", "#    ", "# ## ", "##  #", "#   #", "#   #", "#### "}},
    {'c', {"     ", "     ", " ### ", "#    ", "#    ", "#   #", " ### "}},
    {'d', {"    #", "    #", " ## #", "#  ##", "#   #", "#   #", " ####"}},
    {'e', {"     ", "     ", " ### ", "#   #", "#####", "#    ", " ### "}},
    {'f', {"  ## ", " #  #", " #   ", "###  ", " #   ", " #   ", " #   "}},
    {'g', {"     ", " ####", "#   #", "#   #", " ####", "    #", " ### "}},
    {'h', {"#    ", "#    ", "# ## ", "##  #", "#   #", "#   #", "#   #"}},
    {'i', {"  #  ", "     ", " ##  ", "  #  ", "  #  ", "  #  ", " ### "}},
    {'j', {"   # ", "     ", "  ## ", "   # ", "   # ", "#  # ", " ##  "}},
    {'k', {"#    ", "#    ", "#  # ", "# #  ", "##   ", "# #  ", "#  # "}},
    {'l', {" ##  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "}},
    {'m', {"     ", "     ", "## # ", "# # #", "# # #", "#   #", "#   #"}},
    {'n', {"     ", "     ", "# ## ", "##  #", "#   #", "#   #", "#   #"}},
    {'o', {"     ", "     ", " ### ", "#   #", "#   #", "#   #", " ### "}},
    {'p', {"     ", "     ", "#### ", "#   #", "#### ", "#    ", "#    "}},
    {'q', {"     ", "     ", " ## #", "#  ##", " ####", "    #", "    #"}},
    {'r', {"     ", "     ", "# ## ", "##  #", "#    ", "#    ", "#    "}},
    {'s', {"     ", "     ", " ####", "#    ", " ### ", "    #", "#### "}},
    {'t', {" #   ", " #   ", "###  ", " #   ", " #   ", " #  #", "  ## "}},
    {'u', {"     ", "     ", "#   #", "#   #", "#   #", "#  ##", " ## #"}},
    {'v', {"     ", "     ", "#   #", "#   #", "#   #", " # # ", "  #  "}},
    {'w', {"     ", "     ", "#   #", "#   #", "# # #", "# # #", " # # "}},
    {'x', {"     ", "     ", "#   #", " # # ", "  #  ", " # # ", "#   #"}},
    {'y', {"     ", "     ", "#   #", "#   #", " ####", "    #", " ### "}},
    {'z', {"     ", "     ", "#####", "   # ", "  #  ", " #   ", "#####"}},
    {'.', {"     ", "     ", "     ", "     ", "     ", " ##  ", " ##  "}},
    {',', {"     ", "     ", "     ", "     ", " ##  ", "  #  ", " #   "}},
    {'-', {"     ", "     ", "     ", "#####", "     ", "     ", "     "}},
    {'+', {"     ", "  #  ", "  #  ", "#####", "  #  ", "  #  ", "     "}},
    {':', {"     ", " ##  ", " ##  ", "     ", " ##  ", " ##  ", "     "}},
    {';', {"     ", " ##  ", " ##  ", "     ", " ##  ", "  #  ", " #   "}},
    {'(', {"   # ", "  #  ", " #   ", " #   ", " #   ", "  #  ", "   # "}},
    {')', {" #   ", "  #  ", "   # ", "   # ", "   # ", "  #  ", " #   "}},
    {'[', {" ### ", " #   ", " #   ", " #   ", " #   ", " #   ", " ### "}},
    {']', {" ### ", "   # ", "   # ", "   # ", "   # ", "   # ", " ### "}},
    {'%', {"##   ", "##  #", "   # ", "  #  ", " #   ", "#  ##", "   ##"}},
    {'/', {"     ", "    #", "   # ", "  #  ", " #   ", "#    ", "     "}},
    {'_', {"     ", "     ", "     ", "     ", "     ", "     ", "#####"}},
    {'=', {"     ", "     ", "#####", "     ", "#####", "     ", "     "}},
    {'#', {" # # ", " # # ", "#####", " # # ", "#####", " # # ", " # # "}},
    {'*', {"     ", "  #  ", "# # #", " ### ", "# # #", "  #  ", "     "}},
    {'<', {"   # ", "  #  ", " #   ", "#    ", " #   ", "  #  ", "   # "}},
    {'>', {" #   ", "  #  ", "   # ", "    #", "   # ", "  #  ", " #   "}},
    {'!', {"  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "     ", "  #  "}},
    {'?', {" ### ", "#   #", "    #", "   # ", "  #  ", "     ", "  #  "}},
    {'\'', {"  #  ", "  #  ", "     ", "     ", "     ", "     ", "     "}},
    {'"', {" # # ", " # # ", "     ", "     ", "     ", "     ", "     "}},
    {'@', {" ### ", "#   #", "# ###", "# # #", "# ###", "#    ", " ### "}},
    {'&', {" ##  ", "#  # ", "# #  ", " #   ", "# # #", "#  # ", " ## #"}},
    {'|', {"  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  "}},
    {'^', {"  #  ", " # # ", "#   #", "     ", "     ", "     ", "     "}},
    {'~', {"     ", "     ", " #   ", "# # #", "   # ", "     ", "     "}},
};

// Glyph bitmaps indexed by character: bit (4 - col) of row r.
struct FontTable {
  uint8_t bits[128][kGlyphH] = {};
  bool known[128] = {};
  FontTable() {
    for (const Glyph& g : kFont) {
      const int c = static_cast<unsigned char>(g.c);
      known[c] = true;
      for (int r = 0; r < kGlyphH; ++r) {
        uint8_t b = 0;
        for (int k = 0; k < kGlyphW; ++k)
          b = static_cast<uint8_t>((b << 1) | (g.rows[r][k] == '#'));
        bits[c][r] = b;
      }
    }
  }
};

const FontTable& Font() {
  static const FontTable table;
  return table;
}

constexpr std::array<uint8_t, 3> kPalette[] = {{31, 119, 180},  {255, 127, 14},  {44, 160, 44},
                                               {214, 39, 40},   {148, 103, 189}, {140, 86, 75},
                                               {227, 119, 194}, {127, 127, 127}};

}  // namespace

std::array<uint8_t, 3> PaletteColor(int index) {
  constexpr int n = sizeof(kPalette) / sizeof(kPalette[0]);
  return kPalette[((index % n) + n) % n];
}

namespace {

struct Rect {
  int x0, y0, x1, y1;  // inclusive-exclusive
  bool Contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

void Put(RgbImage* im, const Rect& clip, int x, int y, std::array<uint8_t, 3> c) {
  if (clip.Contains(x, y)) im->Set(x, y, c[0], c[1], c[2]);
}

void FillRect(RgbImage* im, const Rect& clip, int x0, int y0, int x1, int y1,
              std::array<uint8_t, 3> c) {
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) Put(im, clip, x, y, c);
  }
}

// Bresenham with a square pen of side `thickness`.
void Line(RgbImage* im, const Rect& clip, int x0, int y0, int x1, int y1, int thickness,
          std::array<uint8_t, 3> c) {
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  const int lo = -(thickness - 1) / 2, hi = thickness / 2;
  for (int guard = 0; guard < 100000; ++guard) {
    for (int oy = lo; oy <= hi; ++oy) {
      for (int ox = lo; ox <= hi; ++ox) Put(im, clip, x0 + ox, y0 + oy, c);
    }
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

std::string FormatTick(double v, double step) {
  char buf[32];
  if (std::abs(v) < step * 1e-6) v = 0;
  const double mag = std::max(std::abs(v), step);
  if (mag >= 1e5 || step < 1e-4) {
    std::snprintf(buf, sizeof(buf), "%.2g", v);
  } else {
    const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 6);
    std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  }
  return buf;
}

}  // namespace

int TextWidth(const std::string& text, int scale) {
  return text.empty() ? 0 : (static_cast<int>(text.size()) * kCellW - 1) * scale;
}

int TextHeight(int scale) { return kGlyphH * scale; }

void DrawText(RgbImage* image, int x, int y, const std::string& text, std::array<uint8_t, 3> color,
              int scale) {
  const FontTable& font = Font();
  const Rect clip{0, 0, image->width, image->height};
  for (size_t i = 0; i < text.size(); ++i) {
    int c = static_cast<unsigned char>(text[i]);
    if (c >= 128 || !font.known[c]) c = '?';
    const int gx = x + static_cast<int>(i) * kCellW * scale;
    for (int r = 0; r < kGlyphH; ++r) {
      for (int k = 0; k < kGlyphW; ++k) {
        if (!((font.bits[c][r] >> (kGlyphW - 1 - k)) & 1)) continue;
        FillRect(image, clip, gx + k * scale, y + r * scale, gx + (k + 1) * scale,
                 y + (r + 1) * scale, color);
      }
    }
  }
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi <= lo || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * p;
    if (step >= raw) break;
  }
  const double first = std::ceil(lo / step - 1e-9);
  for (int i = 0; i < 100; ++i) {
    const double v = (first + i) * step;
    if (v > hi + step * 1e-9) break;
    ticks.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  return ticks;
}

void DrawLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& o, RgbImage* image,
                  int x0, int y0) {
  const std::array<uint8_t, 3> black{0, 0, 0}, grey{200, 200, 200}, dark{90, 90, 90},
      white{255, 255, 255};
  const Rect whole{std::max(0, x0), std::max(0, y0), std::min(image->width, x0 + o.width),
                   std::min(image->height, y0 + o.height)};
  FillRect(image, whole, x0, y0, x0 + o.width, y0 + o.height, white);

  // Data ranges.
  double xmin = o.x_min, xmax = o.x_max, ymin = o.y_min, ymax = o.y_max;
  double dxmin = INFINITY, dxmax = -INFINITY, dymin = INFINITY, dymax = -INFINITY;
  for (const auto& s : series) {
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      dxmin = std::min(dxmin, s.x[i]);
      dxmax = std::max(dxmax, s.x[i]);
      dymin = std::min(dymin, s.y[i]);
      dymax = std::max(dymax, s.y[i]);
    }
  }
  if (!std::isfinite(dxmin)) dxmin = 0, dxmax = 1, dymin = 0, dymax = 1;
  if (std::isnan(xmin)) xmin = dxmin;
  if (std::isnan(xmax)) xmax = dxmax;
  const bool auto_y = std::isnan(ymin) || std::isnan(ymax);
  if (std::isnan(ymin)) ymin = dymin;
  if (std::isnan(ymax)) ymax = dymax;
  if (xmax <= xmin) xmin -= 0.5, xmax += 0.5;
  if (ymax <= ymin) {
    const double pad = std::max(std::abs(ymin) * 0.05, 1e-3);
    ymin -= pad, ymax += pad;
  } else if (auto_y) {
    const double pad = 0.05 * (ymax - ymin);
    if (std::isnan(o.y_min)) ymin -= pad;
    if (std::isnan(o.y_max)) ymax += pad;
  }
  const auto xt = NiceTicks(xmin, xmax, 7);
  const auto yt = NiceTicks(ymin, ymax, 6);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : (ymax - ymin);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : (xmax - xmin);

  // Layout.
  int label_w = 0;
  for (double v : yt) label_w = std::max(label_w, TextWidth(FormatTick(v, ystep)));
  const int top = y0 + (o.title.empty() ? 10 : 14 + TextHeight(2)) + (o.y_label.empty() ? 0 : 14);
  const int left = x0 + 12 + label_w;
  const int bottom = y0 + o.height - 16 - TextHeight() - (o.x_label.empty() ? 0 : 14);
  const int right = x0 + o.width - 14;
  if (right - left < 10 || bottom - top < 10) return;
  const Rect plot{left, top, right + 1, bottom + 1};
  auto px = [&](double x) {
    return left + static_cast<int>(std::lround((x - xmin) / (xmax - xmin) * (right - left)));
  };
  auto py = [&](double y) {
    return bottom - static_cast<int>(std::lround((y - ymin) / (ymax - ymin) * (bottom - top)));
  };

  // Grid, ticks, labels.
  for (double v : yt) {
    const int y = py(v);
    if (o.grid) Line(image, plot, left, y, right, y, 1, grey);
    Line(image, whole, left - 4, y, left, y, 1, black);
    const std::string s = FormatTick(v, ystep);
    DrawText(image, left - 7 - TextWidth(s), y - TextHeight() / 2, s, black);
  }
  for (double v : xt) {
    const int x = px(v);
    if (o.grid) Line(image, plot, x, top, x, bottom, 1, grey);
    Line(image, whole, x, bottom, x, bottom + 4, 1, black);
    const std::string s = FormatTick(v, xstep);
    DrawText(image, x - TextWidth(s) / 2, bottom + 8, s, black);
  }
  Line(image, whole, left, top, left, bottom, 1, black);
  Line(image, whole, left, bottom, right, bottom, 1, black);
  Line(image, whole, left, top, right, top, 1, dark);
  Line(image, whole, right, top, right, bottom, 1, dark);
  if (!o.title.empty()) {
    DrawText(image, x0 + (o.width - TextWidth(o.title, 2)) / 2, y0 + 8, o.title, black, 2);
  }
  if (!o.y_label.empty()) DrawText(image, x0 + 8, top - 14, o.y_label, black);
  if (!o.x_label.empty()) {
    DrawText(image, (left + right - TextWidth(o.x_label)) / 2, bottom + 12 + TextHeight() + 4,
             o.x_label, black);
  }

  // Series.
  size_t palette = 0;
  std::vector<std::array<uint8_t, 3>> colors;
  for (const auto& s : series) {
    std::array<uint8_t, 3> c;
    if (s.color[0] < 0) {
      c = kPalette[palette++ % (sizeof(kPalette) / sizeof(kPalette[0]))];
    } else {
      c = {static_cast<uint8_t>(s.color[0]), static_cast<uint8_t>(s.color[1]),
           static_cast<uint8_t>(s.color[2])};
    }
    colors.push_back(c);
    const size_t n = std::min(s.x.size(), s.y.size());
    bool have_prev = false;
    int prev_x = 0, prev_y = 0;
    int finite = 0;
    for (size_t i = 0; i < n; ++i) finite += std::isfinite(s.x[i]) && std::isfinite(s.y[i]);
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        have_prev = false;
        continue;
      }
      const int x = px(s.x[i]), y = py(s.y[i]);
      if (have_prev) Line(image, plot, prev_x, prev_y, x, y, s.thickness, c);
      if (s.markers || finite == 1) FillRect(image, plot, x - 2, y - 2, x + 3, y + 3, c);
      prev_x = x, prev_y = y, have_prev = true;
    }
  }

  // Legend (top right, inside the plot).
  if (o.legend) {
    int entries = 0, name_w = 0;
    for (const auto& s : series) {
      if (s.name.empty()) continue;
      ++entries;
      name_w = std::max(name_w, TextWidth(s.name));
    }
    if (entries > 0) {
      const int w = 34 + name_w, h = 8 + entries * 14;
      const bool at_right = o.legend_position == LegendPosition::kTopRight ||
                            o.legend_position == LegendPosition::kBottomRight;
      const bool at_top = o.legend_position == LegendPosition::kTopRight ||
                          o.legend_position == LegendPosition::kTopLeft;
      const int lx = at_right ? right - 8 - w : left + 8;
      const int ly = at_top ? top + 8 : bottom - 8 - h;
      FillRect(image, plot, lx, ly, lx + w, ly + h, white);
      Line(image, plot, lx, ly, lx + w, ly, 1, dark);
      Line(image, plot, lx, ly + h, lx + w, ly + h, 1, dark);
      Line(image, plot, lx, ly, lx, ly + h, 1, dark);
      Line(image, plot, lx + w, ly, lx + w, ly + h, 1, dark);
      int row = 0;
      for (size_t i = 0; i < series.size(); ++i) {
        if (series[i].name.empty()) continue;
        const int y = ly + 5 + row * 14;
        Line(image, plot, lx + 6, y + 3, lx + 24, y + 3, 2, colors[i]);
        DrawText(image, lx + 29, y, series[i].name, black);
        ++row;
      }
    }
  }
}

RgbImage RenderLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  RgbImage image(std::max(1, options.width), std::max(1, options.height));
  DrawLinePlot(series, options, &image, 0, 0);
  return image;
}

absl::Status WriteLinePlot(const std::string& path, const std::vector<PlotSeries>& series,
                           const PlotOptions& options) {
  return WritePng(path, RenderLinePlot(series, options));
}

}  // namespace scn
