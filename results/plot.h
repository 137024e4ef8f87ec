#pragma once

// Line plots for reports (paper Fig. 4 and 5, the noise sweep; docs/reports.md),
// drawn once with cairo and written as PNG and SVG from the same drawing
// code: DrawFigure paints onto any cairo surface, WriteFigurePng and
// WriteFigureSvg only choose the surface.
//
// A Figure is a grid of panels; a panel has a title, two labelled axes (put
// the unit in the label: "threshold d (px)"), "nice" ticks (1, 2, 5 x 10^k),
// line series with optional shaded bands (e.g. a 95% confidence interval) and
// a legend. Pixel coordinates: (0, 0) is the top-left corner of the image,
// x right, y down, in image pixels (cairo's user space at scale 1).
//
// Text: cairo's toy text API (font "DejaVu Sans" via fontconfig). cairo's SVG
// surface draws glyphs as outlines, so WriteFigureSvg also adds every label
// as an invisible <text> element at its position (and the figure title as the
// SVG <title>): the file stays searchable and accessible, and looks the same.

#include <optional>
#include <string>
#include <vector>

namespace hb {

// An RGB colour, components in [0, 1].
struct Color {
  double r = 0;
  double g = 0;
  double b = 0;
};
// A colour-blind-safe qualitative palette (Okabe & Ito 2008), cycled.
Color PaletteColor(int index);

// One line (and optional band) in a panel. Points with a non-finite x or y
// break the line (no segment is drawn across them); band points with a
// non-finite end are left out of the band the same way.
struct Series {
  std::string label;          // legend entry; "" = not in the legend
  std::vector<double> x;      // data units of the panel's x axis
  std::vector<double> y;      // same size as x
  std::vector<double> band_lower;  // empty, or same size as x: shaded from lower to upper
  std::vector<double> band_upper;
  Color color;
  double line_width_px = 2;
  bool dashed = false;
  bool markers = false;       // a dot at every finite point
};

// An axis: its label (with the unit) and an optional fixed range; without
// one the range covers the data (bands included) with a 4% margin, widened
// to the enclosing ticks.
struct Axis {
  std::string label;
  std::optional<double> min;
  std::optional<double> max;
  // Tick step: ticks at the multiples of it inside the range, instead of the
  // "nice" ones (e.g. 1 for numbered categories); unset = NiceTicks.
  std::optional<double> tick_step;
};

// A heat map under a panel's series: nx x ny values at the nodes of a grid
// spanning [x_min, x_max] x [y_min, y_max] (data units), row-major, row 0 at
// y_min; node (i, j) is painted as the cell centred on it (cells at the edges
// are clipped to the span). Colours: viridis from v_min (dark blue) to v_max
// (yellow), clamped; non-finite values are not painted.
struct HeatMap {
  int nx = 0;
  int ny = 0;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  std::vector<double> values;  // empty = no heat map
  double v_min = 0;
  double v_max = 1;
};
// The heat map's colour of t in [0, 1] (viridis, clamped).
Color ViridisColor(double t);

struct Panel {
  std::string title;
  Axis x_axis;
  Axis y_axis;
  HeatMap heat_map;
  std::vector<Series> series;
  // Legend corner: "upper right", "upper left", "lower right", "lower left",
  // or "none".
  std::string legend = "upper right";
  // Small grey text under the axes box (e.g. "n = 2 subjects"), "" = none.
  // Wrapped at spaces to the width of the axes box (PanelLayout::note_lines);
  // every line after the first makes the image taller (FigureHeightPx).
  std::string note;
};

struct Figure {
  // Image size, pixels (PNG) / points (SVG). The height is that with
  // one-line notes: wrapped notes add to it (FigureHeightPx).
  int width_px = 900;
  int height_px = 560;
  std::string title;    // over all panels, "" = none
  int columns = 1;      // panels are laid out row by row, `columns` per row
  std::vector<Panel> panels;
  // Throws hb::Error naming the panel and series for a size mismatch,
  // an empty figure, a non-positive size or columns, a bad legend corner,
  // or an axis whose fixed min >= max.
  void Check() const;
};

// Where a panel's axes box lies in the image and which data range it shows.
struct PanelLayout {
  double left_px = 0;    // axes box, image pixels
  double top_px = 0;
  double right_px = 0;
  double bottom_px = 0;
  double x_min = 0;      // data range shown, axis units
  double x_max = 1;
  double y_min = 0;
  double y_max = 1;
  std::vector<double> x_ticks;  // tick positions, axis units
  std::vector<double> y_ticks;
  // The panel's note wrapped to the axes box width: each line fits in
  // [left_px, right_px] (a word wider than that is broken between
  // characters). Empty without a note.
  std::vector<std::string> note_lines;
  // Data -> image pixels (y grows downwards in the image).
  double PixelX(double x) const;
  double PixelY(double y) const;
};

// The layout DrawFigure uses, one per panel (after Check()).
std::vector<PanelLayout> LayoutFigure(const Figure& figure);

// The image height: height_px plus one note line height for every line a
// panel's wrapped note has beyond the first (the tallest note of each row of
// panels counts), so that long notes are never cut off.
int FigureHeightPx(const Figure& figure);

// The advance width of `text` at `size_px` in the figures' font, pixels
// (cairo_text_extents), and `text` broken at spaces into lines no wider than
// `max_width_px` (a word wider than that is broken between characters).
double TextWidthPx(const std::string& text, double size_px);
std::vector<std::string> WrapText(const std::string& text, double size_px, double max_width_px);
// The font size and line spacing of panel notes, pixels.
constexpr double kNoteFontPx = 11;
constexpr double kNoteLinePx = 15;

// "Nice" tick positions covering [lo, hi]: steps of 1, 2 or 5 x 10^k, about
// `target` ticks; the first tick <= lo, the last >= hi. lo == hi is widened.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);
// A tick label for value v on a grid of spacing `step`: as many decimals as
// the step needs, no "-0".
std::string TickLabel(double v, double step);

// Paints the figure onto `cairo_context` (a cairo_t*, typed void* so that
// this header does not need cairo's) at scale 1, white background.
void DrawFigure(void* cairo_context, const Figure& figure);

// Write the figure. Throw hb::Error naming the path when it cannot be written.
void WriteFigurePng(const Figure& figure, const std::string& path);
void WriteFigureSvg(const Figure& figure, const std::string& path);
// Both: `path_stem` + ".png" and + ".svg"; returns the two paths.
std::vector<std::string> WriteFigure(const Figure& figure, const std::string& path_stem);

// Decodes a PNG (cairo/libpng) into 8-bit RGB rows (3 bytes per pixel, row
// major); sets *width and *height. Throws hb::Error naming the path when it
// is missing or not a PNG. For tests and checks of written figures.
std::vector<unsigned char> ReadPngRgb(const std::string& path, int* width, int* height);

}  // namespace hb
