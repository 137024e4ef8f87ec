#include "results/plot.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/error.h"

namespace hb {

namespace {

constexpr const char* kFont = "DejaVu Sans";
constexpr double kFigureTitlePx = 18;
constexpr double kPanelTitlePx = 14;
constexpr double kAxisLabelPx = 13;
constexpr double kTickPx = 11;
constexpr double kLegendPx = 12;

// A label drawn on the figure, kept for the SVG's text layer.
struct TextItem {
  std::string text;
  double x = 0, y = 0;   // anchor, image pixels (baseline)
  double size_px = 12;
  std::string anchor;    // "start", "middle", "end"
  bool vertical = false; // rotated -90 degrees about the anchor
};

enum class HAlign { kLeft, kCenter, kRight };
enum class VAlign { kBaseline, kMiddle, kTop };

class Painter {
 public:
  Painter(cairo_t* cr, std::vector<TextItem>* texts) : cr_(cr), texts_(texts) {}

  double TextWidth(const std::string& text, double size_px, bool bold = false) {
    SetFont(size_px, bold);
    cairo_text_extents_t ext;
    cairo_text_extents(cr_, text.c_str(), &ext);
    return ext.x_advance;
  }

  // Draws `text` anchored at (x, y); vertical text reads bottom to top.
  void Text(const std::string& text, double x, double y, double size_px, HAlign h, VAlign v,
            bool bold = false, bool vertical = false, Color color = {0.1, 0.1, 0.1}) {
    if (text.empty()) return;
    SetFont(size_px, bold);
    cairo_text_extents_t ext;
    cairo_text_extents(cr_, text.c_str(), &ext);
    double dx = 0;
    if (h == HAlign::kCenter) dx = -ext.x_advance / 2;
    if (h == HAlign::kRight) dx = -ext.x_advance;
    double dy = 0;
    if (v == VAlign::kMiddle) dy = 0.35 * size_px;
    if (v == VAlign::kTop) dy = 0.8 * size_px;
    cairo_save(cr_);
    cairo_set_source_rgb(cr_, color.r, color.g, color.b);
    cairo_translate(cr_, x, y);
    if (vertical) cairo_rotate(cr_, -M_PI / 2);
    cairo_move_to(cr_, dx, dy);
    cairo_show_text(cr_, text.c_str());
    cairo_restore(cr_);
    if (texts_ != nullptr) {
      TextItem item;
      item.text = text;
      item.size_px = size_px;
      item.anchor = h == HAlign::kLeft ? "start" : h == HAlign::kCenter ? "middle" : "end";
      item.vertical = vertical;
      // The SVG text anchor is the baseline point before rotation.
      item.x = vertical ? x + dy : x;
      item.y = vertical ? y : y + dy;
      texts_->push_back(item);
    }
  }

  cairo_t* cr() { return cr_; }

 private:
  void SetFont(double size_px, bool bold) {
    cairo_select_font_face(cr_, kFont, CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size_px);
  }
  cairo_t* cr_;
  std::vector<TextItem>* texts_;
};

// Text widths in the figures' font on a scratch image surface (the layout is
// computed before any drawing surface exists).
class TextMeasure {
 public:
  TextMeasure()
      : surface_(cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1), cairo_surface_destroy),
        cr_(cairo_create(surface_.get()), cairo_destroy),
        painter_(cr_.get(), nullptr) {}
  double Width(const std::string& text, double size_px) {
    return painter_.TextWidth(text, size_px);
  }

 private:
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface_;
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> cr_;
  Painter painter_;
};

// Length of the first UTF-8 character of `s` at `pos`.
size_t CharLength(const std::string& s, size_t pos) {
  size_t n = 1;
  while (pos + n < s.size() && (static_cast<unsigned char>(s[pos + n]) & 0xC0) == 0x80) ++n;
  return n;
}

// Breaks a word wider than `max_width_px` between characters: every piece
// but the last is added to `lines`, the last (which fits) is returned.
std::string BreakWord(TextMeasure* measure, std::string word, double size_px, double max_width_px,
                      std::vector<std::string>* lines) {
  while (measure->Width(word, size_px) > max_width_px) {
    size_t cut = CharLength(word, 0);  // at least one character per line
    for (size_t next = cut; next < word.size(); next += CharLength(word, next)) {
      if (measure->Width(word.substr(0, next), size_px) > max_width_px) break;
      cut = next;
    }
    if (cut >= word.size()) break;
    lines->push_back(word.substr(0, cut));
    word = word.substr(cut);
  }
  return word;
}

std::vector<std::string> Wrap(TextMeasure* measure, const std::string& text, double size_px,
                              double max_width_px) {
  std::vector<std::string> lines;
  std::istringstream paragraphs(text);
  for (std::string paragraph; std::getline(paragraphs, paragraph);) {
    std::istringstream words(paragraph);
    std::string line;
    for (std::string word; words >> word;) {
      const std::string longer = line.empty() ? word : line + " " + word;
      if (measure->Width(longer, size_px) <= max_width_px) {
        line = longer;
        continue;
      }
      if (!line.empty()) lines.push_back(line);
      line = BreakWord(measure, word, size_px, max_width_px, &lines);
    }
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

int Rows(const Figure& f) {
  return static_cast<int>((f.panels.size() + f.columns - 1) / f.columns);
}

// Data extent of one axis over the panel's series (bands included for y).
void Extent(const Panel& p, bool y_axis, double* lo, double* hi) {
  *lo = INFINITY;
  *hi = -INFINITY;
  auto take = [&](double v) {
    if (std::isfinite(v)) *lo = std::min(*lo, v), *hi = std::max(*hi, v);
  };
  for (const Series& s : p.series) {
    const std::vector<double>& main = y_axis ? s.y : s.x;
    for (size_t i = 0; i < main.size(); ++i) {
      // Only points that are drawn (both coordinates finite) count.
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      take(main[i]);
      if (y_axis && !s.band_lower.empty()) {
        take(s.band_lower[i]);
        take(s.band_upper[i]);
      }
    }
  }
  if (!p.heat_map.values.empty()) {
    take(y_axis ? p.heat_map.y_min : p.heat_map.x_min);
    take(y_axis ? p.heat_map.y_max : p.heat_map.x_max);
  }
  if (!std::isfinite(*lo)) *lo = 0, *hi = 1;
}

// Range and ticks of one axis.
void AxisRange(const Axis& axis, double data_lo, double data_hi, double* lo, double* hi,
               std::vector<double>* ticks) {
  const double a = axis.min ? *axis.min : data_lo;
  const double b = axis.max ? *axis.max : data_hi;
  if (axis.tick_step && *axis.tick_step > 0) {
    // Multiples of the step inside the range; the range itself as given.
    *lo = a;
    *hi = std::max(a, b) > a ? std::max(a, b) : a + *axis.tick_step;
    ticks->clear();
    const double step = *axis.tick_step;
    for (double k = std::ceil(*lo / step - 1e-9); k * step <= *hi + 1e-9 * step; k += 1) ticks->push_back(k * step);
    return;
  }
  std::vector<double> t = NiceTicks(a, std::max(a, b));
  *lo = axis.min ? *axis.min : t.front();
  *hi = axis.max ? *axis.max : t.back();
  const double eps = 1e-9 * std::max(1.0, std::abs(*hi - *lo));
  ticks->clear();
  for (double v : t) {
    if (v >= *lo - eps && v <= *hi + eps) ticks->push_back(v);
  }
}

// One finite run of a series: indices [begin, end).
std::vector<std::pair<size_t, size_t>> FiniteRuns(const Series& s, bool band) {
  std::vector<std::pair<size_t, size_t>> runs;
  size_t i = 0;
  auto ok = [&](size_t k) {
    if (!std::isfinite(s.x[k])) return false;
    if (band) return std::isfinite(s.band_lower[k]) && std::isfinite(s.band_upper[k]);
    return std::isfinite(s.y[k]);
  };
  while (i < s.x.size()) {
    while (i < s.x.size() && !ok(i)) ++i;
    const size_t b = i;
    while (i < s.x.size() && ok(i)) ++i;
    if (i > b) runs.emplace_back(b, i);
  }
  return runs;
}

// Grid lines, ticks and tick labels.
void DrawGrid(Painter* painter, const PanelLayout& L) {
  cairo_t* cr = painter->cr();
  cairo_set_line_width(cr, 1);
  const double xstep = L.x_ticks.size() > 1 ? L.x_ticks[1] - L.x_ticks[0] : 1;
  const double ystep = L.y_ticks.size() > 1 ? L.y_ticks[1] - L.y_ticks[0] : 1;
  for (double t : L.x_ticks) {
    const double px = std::round(L.PixelX(t)) + 0.5;
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, px, L.top_px);
    cairo_line_to(cr, px, L.bottom_px);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_move_to(cr, px, L.bottom_px);
    cairo_line_to(cr, px, L.bottom_px + 5);
    cairo_stroke(cr);
    painter->Text(TickLabel(t, xstep), px, L.bottom_px + 8, kTickPx, HAlign::kCenter, VAlign::kTop);
  }
  for (double t : L.y_ticks) {
    const double py = std::round(L.PixelY(t)) + 0.5;
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, L.left_px, py);
    cairo_line_to(cr, L.right_px, py);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_move_to(cr, L.left_px - 5, py);
    cairo_line_to(cr, L.left_px, py);
    cairo_stroke(cr);
    painter->Text(TickLabel(t, ystep), L.left_px - 8, py, kTickPx, HAlign::kRight, VAlign::kMiddle);
  }
}

// The heat map's cells (the caller clips to the axes box).
void DrawHeatMap(cairo_t* cr, const HeatMap& h, const PanelLayout& L) {
  if (h.values.empty()) return;
  const double dx = (h.x_max - h.x_min) / (h.nx - 1), dy = (h.y_max - h.y_min) / (h.ny - 1);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) {
      const double v = h.values[static_cast<size_t>(j) * h.nx + i];
      if (!std::isfinite(v)) continue;
      const double x0 = std::max(h.x_min, h.x_min + (i - 0.5) * dx);
      const double x1 = std::min(h.x_max, h.x_min + (i + 0.5) * dx);
      const double y0 = std::max(h.y_min, h.y_min + (j - 0.5) * dy);
      const double y1 = std::min(h.y_max, h.y_min + (j + 0.5) * dy);
      const Color c = ViridisColor((v - h.v_min) / (h.v_max - h.v_min));
      const double px0 = std::round(L.PixelX(x0)), px1 = std::round(L.PixelX(x1));
      const double py0 = std::round(L.PixelY(y1)), py1 = std::round(L.PixelY(y0));
      cairo_rectangle(cr, px0, py0, px1 - px0, py1 - py0);
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      cairo_fill(cr);
    }
}

// The series' bands (the caller clips to the axes box).
void DrawBands(cairo_t* cr, const Panel& panel, const PanelLayout& L) {
  for (const Series& s : panel.series) {
    if (s.band_lower.empty()) continue;
    for (const auto& [b, e] : FiniteRuns(s, true)) {
      cairo_move_to(cr, L.PixelX(s.x[b]), L.PixelY(s.band_upper[b]));
      for (size_t i = b + 1; i < e; ++i) cairo_line_to(cr, L.PixelX(s.x[i]), L.PixelY(s.band_upper[i]));
      for (size_t i = e; i-- > b;) cairo_line_to(cr, L.PixelX(s.x[i]), L.PixelY(s.band_lower[i]));
      cairo_close_path(cr);
      cairo_set_source_rgba(cr, s.color.r, s.color.g, s.color.b, 0.22);
      cairo_fill(cr);
    }
  }
}

// The series' lines and markers (the caller clips to the axes box).
void DrawLines(cairo_t* cr, const Panel& panel, const PanelLayout& L) {
  for (const Series& s : panel.series) {
    cairo_set_source_rgb(cr, s.color.r, s.color.g, s.color.b);
    cairo_set_line_width(cr, s.line_width_px);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    for (const auto& [b, e] : FiniteRuns(s, false)) {
      cairo_move_to(cr, L.PixelX(s.x[b]), L.PixelY(s.y[b]));
      for (size_t i = b + 1; i < e; ++i) cairo_line_to(cr, L.PixelX(s.x[i]), L.PixelY(s.y[i]));
      if (e - b == 1) cairo_line_to(cr, L.PixelX(s.x[b]) + 0.01, L.PixelY(s.y[b]));
      cairo_stroke(cr);
      if (s.markers || e - b == 1) {
        for (size_t i = b; i < e; ++i) {
          cairo_arc(cr, L.PixelX(s.x[i]), L.PixelY(s.y[i]), s.line_width_px + 1.5, 0, 2 * M_PI);
          cairo_fill(cr);
        }
      }
    }
    cairo_set_dash(cr, dash, 0, 0);
  }
}

// The axes box, the axis labels, the title and the notes.
void DrawFrameAndLabels(Painter* painter, const Panel& panel, const PanelLayout& L) {
  cairo_t* cr = painter->cr();
  const double bw = L.right_px - L.left_px;
  const double bh = L.bottom_px - L.top_px;
  // Axes box.
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, std::round(L.left_px) + 0.5, std::round(L.top_px) + 0.5, std::round(bw),
                  std::round(bh));
  cairo_stroke(cr);

  // Axis labels and title.
  painter->Text(panel.x_axis.label, (L.left_px + L.right_px) / 2, L.bottom_px + 36, kAxisLabelPx,
                HAlign::kCenter, VAlign::kBaseline);
  painter->Text(panel.y_axis.label, L.left_px - 52, (L.top_px + L.bottom_px) / 2, kAxisLabelPx,
                HAlign::kCenter, VAlign::kBaseline, false, true);
  painter->Text(panel.title, (L.left_px + L.right_px) / 2, L.top_px - 8, kPanelTitlePx,
                HAlign::kCenter, VAlign::kBaseline, true);
  for (size_t i = 0; i < L.note_lines.size(); ++i) {
    painter->Text(L.note_lines[i], L.left_px, L.bottom_px + 54 + i * kNoteLinePx, kNoteFontPx,
                  HAlign::kLeft, VAlign::kBaseline, false, false, {0.4, 0.4, 0.4});
  }
}

// The legend of the labelled series (none with legend "none").
void DrawLegend(Painter* painter, const Panel& panel, const PanelLayout& L) {
  cairo_t* cr = painter->cr();
  std::vector<const Series*> entries;
  for (const Series& s : panel.series) {
    if (!s.label.empty()) entries.push_back(&s);
  }
  if (entries.empty() || panel.legend == "none") return;
  double text_w = 0;
  for (const Series* s : entries) text_w = std::max(text_w, painter->TextWidth(s->label, kLegendPx));
  const double row_h = kLegendPx + 6;
  const double w = 10 + 28 + 6 + text_w + 10;
  const double h = 8 + row_h * entries.size() + 2;
  const bool right = panel.legend.find("right") != std::string::npos;
  const bool upper = panel.legend.find("upper") != std::string::npos;
  const double x0 = right ? L.right_px - 8 - w : L.left_px + 8;
  const double y0 = upper ? L.top_px + 8 : L.bottom_px - 8 - h;
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.7, 0.7, 0.7);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
  for (size_t i = 0; i < entries.size(); ++i) {
    const Series& s = *entries[i];
    const double yc = y0 + 8 + row_h * (i + 0.5);
    if (!s.band_lower.empty()) {
      cairo_rectangle(cr, x0 + 10, yc - 6, 28, 12);
      cairo_set_source_rgba(cr, s.color.r, s.color.g, s.color.b, 0.22);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, s.color.r, s.color.g, s.color.b);
    cairo_set_line_width(cr, s.line_width_px);
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    cairo_move_to(cr, x0 + 10, yc);
    cairo_line_to(cr, x0 + 38, yc);
    cairo_stroke(cr);
    cairo_set_dash(cr, dash, 0, 0);
    painter->Text(s.label, x0 + 44, yc, kLegendPx, HAlign::kLeft, VAlign::kMiddle);
  }
}

void DrawPanel(Painter* painter, const Panel& panel, const PanelLayout& L) {
  cairo_t* cr = painter->cr();
  DrawGrid(painter, L);
  // Heat map, bands, then lines, clipped to the axes box.
  cairo_save(cr);
  cairo_rectangle(cr, L.left_px, L.top_px, L.right_px - L.left_px, L.bottom_px - L.top_px);
  cairo_clip(cr);
  DrawHeatMap(cr, panel.heat_map, L);
  DrawBands(cr, panel, L);
  DrawLines(cr, panel, L);
  cairo_restore(cr);
  DrawFrameAndLabels(painter, panel, L);
  DrawLegend(painter, panel, L);
}

void Draw(cairo_t* cr, const Figure& figure, std::vector<TextItem>* texts) {
  const std::vector<PanelLayout> layouts = LayoutFigure(figure);
  Painter painter(cr, texts);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  painter.Text(figure.title, figure.width_px / 2.0, 8 + kFigureTitlePx, kFigureTitlePx,
               HAlign::kCenter, VAlign::kBaseline, true);
  for (size_t i = 0; i < figure.panels.size(); ++i) DrawPanel(&painter, figure.panels[i], layouts[i]);
}

std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

void CheckStatus(cairo_status_t status, const std::string& path, const char* what) {
  if (status != CAIRO_STATUS_SUCCESS) {
    HB_THROW(path, ": cannot ", what, ": ", cairo_status_to_string(status));
  }
}

}  // namespace

Color PaletteColor(int index) {
  static const Color kColors[] = {
      {0.000, 0.447, 0.698},  // blue
      {0.835, 0.369, 0.000},  // vermillion
      {0.000, 0.620, 0.451},  // bluish green
      {0.800, 0.475, 0.655},  // reddish purple
      {0.902, 0.624, 0.000},  // orange
      {0.337, 0.706, 0.914},  // sky blue
      {0.941, 0.894, 0.259},  // yellow
      {0.000, 0.000, 0.000},  // black
  };
  const int n = static_cast<int>(sizeof kColors / sizeof kColors[0]);
  return kColors[((index % n) + n) % n];
}

Color ViridisColor(double t) {
  // matplotlib's viridis at 0, 1/8, ..., 1, linearly interpolated.
  static const double kStops[9][3] = {
      {0.267, 0.005, 0.329}, {0.283, 0.141, 0.458}, {0.254, 0.265, 0.530},
      {0.207, 0.372, 0.553}, {0.164, 0.471, 0.558}, {0.128, 0.567, 0.551},
      {0.135, 0.659, 0.518}, {0.478, 0.821, 0.318}, {0.993, 0.906, 0.144}};
  if (!std::isfinite(t)) t = 0;
  t = std::clamp(t, 0.0, 1.0) * 8;
  const int k = std::min(7, static_cast<int>(t));
  const double f = t - k;
  return {kStops[k][0] + f * (kStops[k + 1][0] - kStops[k][0]),
          kStops[k][1] + f * (kStops[k + 1][1] - kStops[k][1]),
          kStops[k][2] + f * (kStops[k + 1][2] - kStops[k][2])};
}

void Figure::Check() const {
  if (width_px < 100 || height_px < 100) {
    HB_THROW("Figure '", title, "': size ", width_px, "x", height_px, " px; both must be >= 100");
  }
  if (columns < 1) HB_THROW("Figure '", title, "': columns = ", columns, "; must be >= 1");
  if (panels.empty()) HB_THROW("Figure '", title, "' has no panels");
  for (size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    const std::string where = StrCat("Figure '", title, "' panel ", p, " '", panel.title, "'");
    static const char* kLegends[] = {"upper right", "upper left", "lower right", "lower left",
                                     "none"};
    if (std::find(std::begin(kLegends), std::end(kLegends), panel.legend) == std::end(kLegends)) {
      HB_THROW(where, ": legend = '", panel.legend,
               "'; known: upper right, upper left, lower right, lower left, none");
    }
    for (const Axis* a : {&panel.x_axis, &panel.y_axis}) {
      if (a->min && a->max && !(*a->min < *a->max)) {
        HB_THROW(where, ": axis '", a->label, "' has min ", *a->min, " >= max ", *a->max);
      }
      if (a->tick_step && !(*a->tick_step > 0 && std::isfinite(*a->tick_step))) {
        HB_THROW(where, ": axis '", a->label, "' has tick_step ", *a->tick_step, "; must be > 0");
      }
    }
    if (const HeatMap& h = panel.heat_map; !h.values.empty()) {
      if (h.nx < 2 || h.ny < 2 || h.values.size() != static_cast<size_t>(h.nx) * h.ny)
        HB_THROW(where, ": heat map of ", h.nx, "x", h.ny, " nodes (each >= 2) has ",
                 h.values.size(), " values");
      if (!(h.x_min < h.x_max && h.y_min < h.y_max && h.v_min < h.v_max))
        HB_THROW(where, ": heat map spans and value range must have min < max");
    }
    for (const Series& s : panel.series) {
      if (s.x.size() != s.y.size()) {
        HB_THROW(where, " series '", s.label, "': ", s.x.size(), " x values but ", s.y.size(),
                 " y values");
      }
      if (s.band_lower.size() != s.band_upper.size() ||
          (!s.band_lower.empty() && s.band_lower.size() != s.x.size())) {
        HB_THROW(where, " series '", s.label, "': band sizes ", s.band_lower.size(), " and ",
                 s.band_upper.size(), " must both be 0 or ", s.x.size());
      }
    }
  }
}

double PanelLayout::PixelX(double x) const {
  return left_px + (x - x_min) / (x_max - x_min) * (right_px - left_px);
}
double PanelLayout::PixelY(double y) const {
  return bottom_px - (y - y_min) / (y_max - y_min) * (bottom_px - top_px);
}

namespace {

// The panel layouts and the height the wrapped notes add to the image.
std::vector<PanelLayout> Layout(const Figure& figure, double* extra_height_px) {
  figure.Check();
  const int rows = Rows(figure);
  const double title_h = figure.title.empty() ? 6 : 8 + kFigureTitlePx + 10;
  const double cell_w = static_cast<double>(figure.width_px) / figure.columns;
  const double cell_h = (figure.height_px - title_h) / rows;
  std::vector<PanelLayout> out(figure.panels.size());
  // Notes first: a row of panels is as much taller as its longest note needs.
  TextMeasure measure;
  std::vector<double> row_extra(rows, 0);
  for (size_t i = 0; i < figure.panels.size(); ++i) {
    PanelLayout& L = out[i];
    const double x0 = (static_cast<int>(i) % figure.columns) * cell_w;
    L.left_px = x0 + 74;
    L.right_px = x0 + cell_w - 18;
    if (figure.panels[i].note.empty() || L.right_px - L.left_px < 20) continue;
    L.note_lines = Wrap(&measure, figure.panels[i].note, kNoteFontPx, L.right_px - L.left_px);
    double& extra = row_extra[static_cast<int>(i) / figure.columns];
    extra = std::max(extra, (static_cast<double>(L.note_lines.size()) - 1) * kNoteLinePx);
  }
  std::vector<double> row_top(rows, title_h);
  for (int r = 1; r < rows; ++r) row_top[r] = row_top[r - 1] + cell_h + row_extra[r - 1];
  *extra_height_px = 0;
  for (double e : row_extra) *extra_height_px += e;
  for (size_t i = 0; i < figure.panels.size(); ++i) {
    const Panel& p = figure.panels[i];
    PanelLayout& L = out[i];
    const double y0 = row_top[static_cast<int>(i) / figure.columns];
    L.top_px = y0 + (p.title.empty() ? 10 : 12 + kPanelTitlePx + 6);
    L.bottom_px = y0 + cell_h - (p.note.empty() ? 46 : 62);
    if (L.right_px - L.left_px < 20 || L.bottom_px - L.top_px < 20) {
      HB_THROW("Figure '", figure.title, "': ", figure.width_px, "x", figure.height_px,
               " px is too small for ", figure.panels.size(), " panels in ", figure.columns,
               " columns");
    }
    double lo, hi;
    Extent(p, false, &lo, &hi);
    AxisRange(p.x_axis, lo, hi, &L.x_min, &L.x_max, &L.x_ticks);
    Extent(p, true, &lo, &hi);
    AxisRange(p.y_axis, lo, hi, &L.y_min, &L.y_max, &L.y_ticks);
  }
  return out;
}

}  // namespace

std::vector<PanelLayout> LayoutFigure(const Figure& figure) {
  double extra = 0;
  return Layout(figure, &extra);
}

int FigureHeightPx(const Figure& figure) {
  double extra = 0;
  Layout(figure, &extra);
  return figure.height_px + static_cast<int>(std::ceil(extra));
}

double TextWidthPx(const std::string& text, double size_px) {
  TextMeasure measure;
  return measure.Width(text, size_px);
}

std::vector<std::string> WrapText(const std::string& text, double size_px, double max_width_px) {
  TextMeasure measure;
  return Wrap(&measure, text, size_px, max_width_px);
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  HB_CHECK(std::isfinite(lo) && std::isfinite(hi) && lo <= hi && target >= 2);
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(lo))) {
    const double pad = lo == 0 ? 1 : std::abs(lo) * 0.1;
    lo -= pad;
    hi += pad;
  }
  const double raw = (hi - lo) / (target - 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double step = (norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10) * mag;
  const double first = std::floor(lo / step + 1e-9);
  const double last = std::ceil(hi / step - 1e-9);
  std::vector<double> ticks;
  for (double k = first; k <= last + 0.5; k += 1) {
    double v = k * step;
    if (std::abs(v) < step * 1e-9) v = 0;
    ticks.push_back(v);
  }
  if (ticks.size() < 2) ticks.push_back(ticks.back() + step);
  return ticks;
}

std::string TickLabel(double v, double step) {
  int decimals = 0;
  if (step > 0 && std::isfinite(step)) {
    decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  }
  decimals = std::min(decimals, 12);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

void DrawFigure(void* cairo_context, const Figure& figure) {
  Draw(static_cast<cairo_t*>(cairo_context), figure, nullptr);
}

void WriteFigurePng(const Figure& figure, const std::string& path) {
  figure.Check();
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, figure.width_px, FigureHeightPx(figure)),
      cairo_surface_destroy);
  CheckStatus(cairo_surface_status(surface.get()), path, "create an image surface");
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> cr(cairo_create(surface.get()), cairo_destroy);
  Draw(cr.get(), figure, nullptr);
  CheckStatus(cairo_status(cr.get()), path, "draw the figure");
  cairo_surface_flush(surface.get());
  CheckStatus(cairo_surface_write_to_png(surface.get(), path.c_str()), path, "write PNG");
}

void WriteFigureSvg(const Figure& figure, const std::string& path) {
  figure.Check();
  std::vector<TextItem> texts;
  {
    std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
        cairo_svg_surface_create(path.c_str(), figure.width_px, FigureHeightPx(figure)),
        cairo_surface_destroy);
    CheckStatus(cairo_surface_status(surface.get()), path, "create an SVG surface");
    std::unique_ptr<cairo_t, void (*)(cairo_t*)> cr(cairo_create(surface.get()), cairo_destroy);
    Draw(cr.get(), figure, &texts);
    CheckStatus(cairo_status(cr.get()), path, "draw the figure");
    cr.reset();
    cairo_surface_finish(surface.get());
    CheckStatus(cairo_surface_status(surface.get()), path, "write SVG");
  }
  // cairo draws glyphs as outlines: add the labels as invisible text and the
  // title as the document's <title>, so that the SVG is searchable.
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string svg = buffer.str();
  const size_t open = svg.find("<svg");
  const size_t open_end = open == std::string::npos ? open : svg.find('>', open);
  const size_t close = svg.rfind("</svg>");
  if (open_end == std::string::npos || close == std::string::npos || close < open_end) {
    HB_THROW(path, ": cairo's SVG output has no <svg> element");
  }
  std::string layer = "<g id=\"text-layer\" style=\"fill:none;stroke:none\" font-family=\"";
  layer += kFont;
  layer += "\">\n";
  for (const TextItem& t : texts) {
    layer += "<text x=\"" + Num(t.x) + "\" y=\"" + Num(t.y) + "\" font-size=\"" + Num(t.size_px) +
             "\" text-anchor=\"" + t.anchor + "\"";
    if (t.vertical) layer += " transform=\"rotate(-90 " + Num(t.x) + " " + Num(t.y) + ")\"";
    layer += ">" + XmlEscape(t.text) + "</text>\n";
  }
  layer += "</g>\n";
  const std::string title =
      figure.title.empty() ? "" : "\n<title>" + XmlEscape(figure.title) + "</title>";
  svg = svg.substr(0, open_end + 1) + title + svg.substr(open_end + 1, close - open_end - 1) +
        layer + svg.substr(close);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << svg;
  out.close();
  if (!out) HB_THROW(path, ": cannot write SVG");
}

std::vector<std::string> WriteFigure(const Figure& figure, const std::string& path_stem) {
  WriteFigurePng(figure, path_stem + ".png");
  WriteFigureSvg(figure, path_stem + ".svg");
  return {path_stem + ".png", path_stem + ".svg"};
}

std::vector<unsigned char> ReadPngRgb(const std::string& path, int* width, int* height) {
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
      cairo_image_surface_create_from_png(path.c_str()), cairo_surface_destroy);
  const cairo_status_t status = cairo_surface_status(surface.get());
  if (status != CAIRO_STATUS_SUCCESS) {
    HB_THROW(path, ": cannot read as PNG: ", cairo_status_to_string(status));
  }
  const cairo_format_t format = cairo_image_surface_get_format(surface.get());
  if (format != CAIRO_FORMAT_RGB24 && format != CAIRO_FORMAT_ARGB32) {
    HB_THROW(path, ": unsupported PNG pixel format (cairo format ", static_cast<int>(format), ")");
  }
  cairo_surface_flush(surface.get());
  const int w = cairo_image_surface_get_width(surface.get());
  const int h = cairo_image_surface_get_height(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  const unsigned char* data = cairo_image_surface_get_data(surface.get());
  std::vector<unsigned char> rgb(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // cairo stores native-endian 32-bit 0xAARRGGBB.
      uint32_t px;
      std::memcpy(&px, data + static_cast<size_t>(y) * stride + 4 * x, 4);
      unsigned char* o = &rgb[(static_cast<size_t>(y) * w + x) * 3];
      o[0] = (px >> 16) & 0xff;
      o[1] = (px >> 8) & 0xff;
      o[2] = px & 0xff;
    }
  }
  *width = w;
  *height = h;
  return rgb;
}

}  // namespace hb
