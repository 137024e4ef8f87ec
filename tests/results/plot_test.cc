#include "results/plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "tests/testing.h"

namespace hb {
namespace {

using ::testing::HasSubstr;

Figure LineFigure() {
  Figure f;
  f.width_px = 640;
  f.height_px = 420;
  f.title = "A & B <test>";
  Panel p;
  p.title = "Panel one";
  p.x_axis.label = "threshold d (px)";
  p.y_axis.label = "GC q(d, 0.5) (fraction)";
  p.y_axis.min = 0;
  p.y_axis.max = 1;
  Series s;
  s.label = "method_a (mean, 95% CI)";
  s.color = {0, 0, 1};
  s.line_width_px = 3;
  for (int i = 0; i <= 30; ++i) {
    s.x.push_back(i);
    s.y.push_back(i / 30.0 * 0.5);
    s.band_lower.push_back(i / 30.0 * 0.5 - 0.1);
    s.band_upper.push_back(i / 30.0 * 0.5 + 0.1);
  }
  p.series.push_back(s);
  p.note = "n = 2 subjects";
  f.panels.push_back(p);
  return f;
}

const unsigned char* Pixel(const std::vector<unsigned char>& rgb, int w, double x, double y) {
  return &rgb[(static_cast<size_t>(std::lround(y)) * w + std::lround(x)) * 3];
}

TEST(NiceTicks, StepsOfOneTwoFive) {
  EXPECT_EQ(NiceTicks(0, 30), (std::vector<double>{0, 5, 10, 15, 20, 25, 30}));
  EXPECT_EQ(NiceTicks(0, 1).size(), 6u);
  EXPECT_EQ(NiceTicks(0, 1)[3], 0.6000000000000001);  // 3 * 0.2, exactly as computed
  const std::vector<double> t = NiceTicks(3.2, 7.9);
  EXPECT_LE(t.front(), 3.2);
  EXPECT_GE(t.back(), 7.9);
  EXPECT_GE(NiceTicks(5, 5).size(), 2u);  // a single value is widened
  EXPECT_EQ(TickLabel(0.6000000000000001, 0.2), "0.6");
  EXPECT_EQ(TickLabel(-1e-17, 0.2), "0.0");
  EXPECT_EQ(TickLabel(25, 5), "25");
}

// A fixed tick step (numbered categories): ticks at its multiples inside
// the fixed range, the range kept as given; a non-positive step is refused.
TEST(Plot, TickStepGivesTicksAtItsMultiples) {
  Figure f = LineFigure();
  f.panels[0].x_axis.min = 0.5;
  f.panels[0].x_axis.max = 3.5;
  f.panels[0].x_axis.tick_step = 1;
  const PanelLayout L = LayoutFigure(f).at(0);
  EXPECT_EQ(L.x_ticks, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(L.x_min, 0.5);
  EXPECT_EQ(L.x_max, 3.5);
  f.panels[0].x_axis.tick_step = 0;
  EXPECT_THROW(f.Check(), Error);
}

TEST(Plot, PngDecodesWithTheCurveWhereItShouldBe) {
  testing::TempDir dir;
  const Figure f = LineFigure();
  const std::vector<std::string> files = WriteFigure(f, dir.File("fig"));
  ASSERT_EQ(files.size(), 2u);
  int w = 0, h = 0;
  const std::vector<unsigned char> rgb = ReadPngRgb(dir.File("fig.png"), &w, &h);
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 420);
  const PanelLayout L = LayoutFigure(f).at(0);
  EXPECT_EQ(L.y_min, 0);
  EXPECT_EQ(L.y_max, 1);
  EXPECT_EQ(L.x_min, 0);
  EXPECT_EQ(L.x_max, 30);
  // On the line (x = 12.5, y = 12.5/60): blue, not white.
  const unsigned char* on = Pixel(rgb, w, L.PixelX(12.5), L.PixelY(12.5 / 60));
  EXPECT_LT(on[0], 80);
  EXPECT_LT(on[1], 80);
  EXPECT_GT(on[2], 150);
  // Inside the band but off the line: light blue tint.
  const unsigned char* band = Pixel(rgb, w, L.PixelX(12.5), L.PixelY(12.5 / 60 + 0.06));
  EXPECT_LT(band[0], 235);
  EXPECT_GT(band[2], band[0]);
  // Far from the curve, between grid lines: white.
  const unsigned char* off = Pixel(rgb, w, L.PixelX(7.5), L.PixelY(0.9));
  EXPECT_EQ(off[0], 255);
  EXPECT_EQ(off[1], 255);
  EXPECT_EQ(off[2], 255);
  // Outside the axes box the band is clipped: the margin left of the box is white.
  const unsigned char* margin = Pixel(rgb, w, L.left_px - 30, L.PixelY(0.5) + 3);
  EXPECT_EQ(margin[2], margin[0]);
}

TEST(Plot, HeatMapPaintsEachNodeWithItsViridisColour) {
  testing::TempDir dir;
  Figure f;
  f.width_px = 400;
  f.height_px = 400;
  Panel p;
  p.x_axis = {"u", 0.0, 10.0, std::nullopt};
  p.y_axis = {"v", 0.0, 4.0, std::nullopt};
  p.legend = "none";
  HeatMap& h = p.heat_map;
  h.nx = 3;
  h.ny = 2;
  h.x_max = 10;
  h.y_max = 4;
  h.values = {0, 1, 2, 3, 4, std::nan("")};  // row 0 at y = 0
  h.v_max = 4;
  f.panels.push_back(p);
  WriteFigure(f, dir.File("heat"));
  int w = 0, hh = 0;
  const std::vector<unsigned char> rgb = ReadPngRgb(dir.File("heat.png"), &w, &hh);
  const PanelLayout L = LayoutFigure(f).at(0);
  auto expect_colour = [&](double x, double y, double v) {
    const Color c = ViridisColor(v / 4);
    const unsigned char* px = Pixel(rgb, w, L.PixelX(x), L.PixelY(y));
    EXPECT_NEAR(px[0], 255 * c.r, 2) << x << "," << y;
    EXPECT_NEAR(px[1], 255 * c.g, 2) << x << "," << y;
    EXPECT_NEAR(px[2], 255 * c.b, 2) << x << "," << y;
  };
  expect_colour(1, 1, 0);    // node (0, 0): dark blue
  expect_colour(5.5, 0.6, 1);
  expect_colour(9, 1, 2);
  expect_colour(1, 3, 3);
  expect_colour(5.5, 3.4, 4);  // yellow
  const unsigned char* nan_cell = Pixel(rgb, w, L.PixelX(8.7), L.PixelY(3.25));
  EXPECT_EQ(nan_cell[0], 255) << "a non-finite value is not painted";
  EXPECT_NEAR(ViridisColor(1).r, 0.993, 1e-9);
  EXPECT_NEAR(ViridisColor(-5).b, ViridisColor(0).b, 1e-12) << "clamped";
  // A wrong number of values is an error naming the panel.
  f.panels[0].heat_map.values.pop_back();
  EXPECT_THAT(testing::ErrorOf([&] { f.Check(); }), HasSubstr("heat map of 3x2 nodes"));
}

TEST(Plot, SvgIsWellFormedAndCarriesTheLabels) {
  testing::TempDir dir;
  WriteFigureSvg(LineFigure(), dir.File("fig.svg"));
  const std::string svg = testing::ReadFile(dir.File("fig.svg"));
  EXPECT_THAT(svg, HasSubstr("<title>A &amp; B &lt;test&gt;</title>"));
  for (const char* label : {">threshold d (px)</text>", ">GC q(d, 0.5) (fraction)</text>", ">Panel one</text>",
                            ">method_a (mean, 95% CI)</text>", ">n = 2 subjects</text>", ">30</text>",
                            ">0.4</text>", "rotate(-90"}) {
    EXPECT_THAT(svg, HasSubstr(label));
  }
  // cairo drew glyph outlines as well (the visible text).
  EXPECT_THAT(svg, HasSubstr("glyph"));
  std::string out;
  if (testing::RunCommand("command -v xmllint", &out) != 0) GTEST_SKIP() << "xmllint not installed";
  EXPECT_EQ(testing::RunCommand("xmllint --noout " + dir.File("fig.svg"), &out), 0) << out;
}

TEST(Plot, GapsBreakLinesAndMultiplePanelsLayOutInAGrid) {
  Figure f;
  f.columns = 2;
  for (int k = 0; k < 3; ++k) {
    Panel p;
    p.title = "p" + std::to_string(k);
    Series s;
    s.x = {0, 1, 2, 3};
    s.y = {0, NAN, 2, 3};
    s.markers = true;
    p.series.push_back(s);
    f.panels.push_back(p);
  }
  const std::vector<PanelLayout> L = LayoutFigure(f);
  ASSERT_EQ(L.size(), 3u);
  EXPECT_LT(L[0].right_px, L[1].left_px);      // side by side
  EXPECT_EQ(L[0].left_px, L[2].left_px);       // next row, same column
  EXPECT_LT(L[0].bottom_px, L[2].top_px);
  testing::TempDir dir;
  WriteFigurePng(f, dir.File("grid.png"));
  int w = 0, h = 0;
  const std::vector<unsigned char> rgb = ReadPngRgb(dir.File("grid.png"), &w, &h);
  // Between x = 0 and x = 2 there is a gap: the mid point of the would-be segment is not drawn.
  const unsigned char* gap = Pixel(rgb, w, L[0].PixelX(0.5), L[0].PixelY(0.5) - 10);
  EXPECT_GT(gap[0], 200);
  const unsigned char* seg = Pixel(rgb, w, L[0].PixelX(2.5), L[0].PixelY(2.5));
  EXPECT_LT(seg[0], 100);
}

TEST(Plot, WrapTextBreaksAtSpacesAndInsideTooLongWords) {
  const double w = TextWidthPx("aaa bbb", kNoteFontPx);
  EXPECT_GT(w, TextWidthPx("aaa", kNoteFontPx));
  EXPECT_EQ(WrapText("aaa bbb ccc", kNoteFontPx, w + 0.5),
            (std::vector<std::string>{"aaa bbb", "ccc"}));
  EXPECT_EQ(WrapText("aaa  bbb\nccc", kNoteFontPx, 1000),
            (std::vector<std::string>{"aaa bbb", "ccc"}));
  // A word wider than the line is broken between characters (UTF-8 kept whole).
  const std::vector<std::string> pieces =
      WrapText("ΔΔΔΔΔΔΔΔΔΔΔΔ", kNoteFontPx, TextWidthPx("ΔΔΔ", kNoteFontPx) + 0.5);
  EXPECT_EQ(pieces, (std::vector<std::string>{"ΔΔΔ", "ΔΔΔ", "ΔΔΔ", "ΔΔΔ"}));
}

TEST(Plot, LongNotesWrapToTheAxesWidthAndMakeTheImageTaller) {
  Figure f = LineFigure();
  EXPECT_EQ(FigureHeightPx(f), 420);  // a short note: one line, the image as asked
  std::string note;
  for (int i = 0; i < 40; ++i)
    note += "method_" + std::to_string(i) + ": 2 subject(s), 4 trial(s); ";
  note += "/a/very/long/path/without/any/space/" + std::string(150, 'x');
  f.panels[0].note = note;
  const PanelLayout L = LayoutFigure(f).at(0);
  const size_t n = L.note_lines.size();
  ASSERT_GE(n, 5u);
  std::string joined, original;
  for (const std::string& line : L.note_lines) {
    EXPECT_LE(TextWidthPx(line, kNoteFontPx), L.right_px - L.left_px) << line;
    for (char ch : line) joined += ch == ' ' ? "" : std::string(1, ch);
  }
  for (char ch : note) original += ch == ' ' ? "" : std::string(1, ch);
  EXPECT_EQ(joined, original);  // every character is drawn, in order
  // The plot keeps its size; the image grows by one line height per extra line.
  EXPECT_EQ(L.bottom_px, LayoutFigure(LineFigure()).at(0).bottom_px);
  const int height = FigureHeightPx(f);
  EXPECT_EQ(height, 420 + static_cast<int>(std::ceil((n - 1) * kNoteLinePx)));
  testing::TempDir dir;
  WriteFigure(f, dir.File("long"));
  int w = 0, h = 0;
  const std::vector<unsigned char> rgb = ReadPngRgb(dir.File("long.png"), &w, &h);
  EXPECT_EQ(w, 640);
  ASSERT_EQ(h, height);
  // Text in every line's band, none right of the axes box (an unwrapped note
  // runs into the right edge) and none below the last line.
  auto ink = [&](double x0, double x1, double y0, double y1) {
    int count = 0;
    for (int y = std::max(0, static_cast<int>(y0)); y < std::min(h, static_cast<int>(y1)); ++y)
      for (int x = std::max(0, static_cast<int>(x0)); x < std::min(w, static_cast<int>(x1)); ++x)
        count += Pixel(rgb, w, x, y)[0] < 200;
    return count;
  };
  for (size_t i = 0; i < n; ++i) {
    const double base = L.bottom_px + 54 + i * kNoteLinePx;
    EXPECT_GT(ink(L.left_px, L.right_px, base - kNoteFontPx, base + 3), 20) << "line " << i;
  }
  EXPECT_EQ(ink(L.right_px + 3, w, L.bottom_px + 40, h), 0);
  EXPECT_EQ(ink(0, w, L.bottom_px + 54 + (n - 1) * kNoteLinePx + 4, h), 0);
  const std::string svg = testing::ReadFile(dir.File("long.svg"));
  EXPECT_THAT(svg, HasSubstr("height=\"" + std::to_string(height)));
  for (const std::string& line : L.note_lines) EXPECT_THAT(svg, HasSubstr(">" + line + "</text>"));
}

TEST(Plot, ALongNoteMovesTheNextRowOfPanelsDown) {
  Figure f;
  f.columns = 2;
  for (int k = 0; k < 4; ++k) {
    Panel p;
    p.title = "p" + std::to_string(k);
    Series s;
    s.x = {0, 1};
    s.y = {0, 1};
    p.series.push_back(s);
    p.note = "short";
    f.panels.push_back(p);
  }
  const std::vector<PanelLayout> before = LayoutFigure(f);
  f.panels[1].note =
      std::string(30, ' ') + "word " + std::string(60, 'w') + " and more words to wrap";
  const std::vector<PanelLayout> after = LayoutFigure(f);
  const size_t n = after[1].note_lines.size();
  ASSERT_GE(n, 2u);
  const double extra = (n - 1) * kNoteLinePx;
  EXPECT_EQ(after[0].top_px, before[0].top_px);
  EXPECT_EQ(after[2].top_px, before[2].top_px + extra);
  EXPECT_EQ(after[3].bottom_px, before[3].bottom_px + extra);
  EXPECT_EQ(FigureHeightPx(f), f.height_px + static_cast<int>(std::ceil(extra)));
}

TEST(Plot, BadFiguresAndPathsGiveClearErrors) {
  Figure f = LineFigure();
  f.panels[0].series[0].y.pop_back();
  try {
    f.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("series 'method_a (mean, 95% CI)': 31 x values but 30 y values"));
  }
  f = LineFigure();
  f.panels[0].legend = "middle";
  EXPECT_THROW(f.Check(), Error);
  f = LineFigure();
  f.panels.clear();
  EXPECT_THROW(f.Check(), Error);
  f = LineFigure();
  try {
    WriteFigurePng(f, "/nonexistent_dir/x.png");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent_dir/x.png"));
  }
  EXPECT_THROW(WriteFigureSvg(f, "/nonexistent_dir/x.svg"), Error);
  int w, h;
  EXPECT_THROW(ReadPngRgb("/nonexistent_dir/x.png", &w, &h), Error);
}

}  // namespace
}  // namespace hb
