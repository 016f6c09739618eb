#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace uavmec::eval {
namespace {

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"};
// Served-count bins, light to dark (sequential, colour-blind safe).
const char* const kHeat[] = {"#ffffff", "#c6dbef", "#6baed6", "#2171b5", "#08306b"};

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(v) >= 1e4 && std::abs(v) < 1e7 ? "%.0f" : "%.4g", v);
  return buf;
}

std::string Esc(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

bool AllIntegral(const std::vector<double>& v) {
  for (double x : v) {
    if (x != std::floor(x)) return false;
  }
  return true;
}

// Round axis ticks: a step of 1, 2 or 5 times a power of ten giving about `target` intervals.
double NiceStep(double span, int target) {
  const double raw = span / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {1.0, 2.0, 5.0, 10.0}) {
    if (f * mag >= raw) return f * mag;
  }
  return 10 * mag;
}

void Save(const std::string& path, const std::string& svg) {
  std::ofstream out(path);
  out << svg;
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace

void WriteTrajectoryPlot(const std::string& path, const sim::SimParams& p,
                         const sim::Layout& layout, const EvalResult& result,
                         const std::string& title) {
  TrajectoryPlotData data;
  data.paths = result.paths;
  data.sd_offloads = result.sd_serves_first;
  data.episode = "episode 0";
  WriteTrajectoryPlot(path, p, layout, data, title);
}

void WriteTrajectoryPlot(const std::string& path, const sim::SimParams& p,
                         const sim::Layout& layout, const TrajectoryPlotData& data,
                         const std::string& title) {
  const double size = 600, margin = 50, legend_w = 220;
  const double scale = size / p.area_m;
  auto X = [&](double x) { return margin + x * scale; };
  auto Y = [&](double y) { return margin + size - y * scale; };  // y up, as in the paper
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << size + 2 * margin + legend_w
    << "' height='" << size + 2 * margin << "' font-family='sans-serif' font-size='12'>\n";
  s << "<rect width='100%' height='100%' fill='white'/>\n";
  s << "<text x='" << margin << "' y='30' font-size='15'>" << Esc(title) << "</text>\n";
  s << "<rect x='" << margin << "' y='" << margin << "' width='" << size << "' height='" << size
    << "' fill='none' stroke='black'/>\n";
  for (int c = 1; c < p.grid_cols; ++c) {
    const double x = X(c * p.SubAreaWidth());
    s << "<line x1='" << x << "' y1='" << margin << "' x2='" << x << "' y2='" << margin + size
      << "' stroke='#888' stroke-dasharray='6,4'/>\n";
  }
  for (int r = 1; r < p.grid_rows; ++r) {
    const double y = Y(r * p.SubAreaHeight());
    s << "<line x1='" << margin << "' y1='" << y << "' x2='" << margin + size << "' y2='" << y
      << "' stroke='#888' stroke-dasharray='6,4'/>\n";
  }
  s << "<text x='" << margin + size / 2 << "' y='" << margin + size + 35
    << "' text-anchor='middle'>x (m)</text>\n";
  s << "<text x='15' y='" << margin + size / 2 << "' transform='rotate(-90 15 " << margin + size / 2
    << ")' text-anchor='middle'>y (m)</text>\n";
  for (int i = 0; i <= 4; ++i) {
    const double v = p.area_m * i / 4;
    s << "<text x='" << X(v) << "' y='" << margin + size + 16 << "' text-anchor='middle'>" << Fmt(v)
      << "</text>\n";
    s << "<text x='" << margin - 6 << "' y='" << Y(v) + 4 << "' text-anchor='end'>" << Fmt(v)
      << "</text>\n";
  }

  // SDs coloured by their offloads in the drawn episode, in bins up to the busiest SD.
  double busiest = 0;
  for (double v : data.sd_offloads) busiest = std::max(busiest, v);
  const bool integral = AllIntegral(data.sd_offloads);
  const int bins = 5;
  auto bin_of = [&](double v) {
    if (v <= 0) return 0;
    if (busiest <= 0) return 0;
    return std::min(bins - 1, 1 + static_cast<int>((bins - 1) * v / busiest * 0.9999));
  };
  for (std::size_t m = 0; m < layout.sds.size(); ++m) {
    const double v = m < data.sd_offloads.size() ? data.sd_offloads[m] : 0;
    s << "<rect x='" << X(layout.sds[m][0]) - 4 << "' y='" << Y(layout.sds[m][1]) - 4
      << "' width='8' height='8' fill='" << kHeat[bin_of(v)]
      << "' stroke='#333' stroke-width='0.8'><title>SD " << m << ": " << Fmt(v)
      << " offloads</title></rect>\n";
  }

  for (std::size_t u = 0; u < data.paths.size(); ++u) {
    const auto& path_u = data.paths[u];
    if (path_u.empty()) continue;
    const char* colour = kPalette[u % 10];
    s << "<polyline fill='none' stroke='" << colour << "' stroke-width='2' points='";
    for (const auto& pt : path_u) s << X(pt[0]) << "," << Y(pt[1]) << " ";
    s << "'/>\n";
    for (const auto& pt : path_u) {
      s << "<circle cx='" << X(pt[0]) << "' cy='" << Y(pt[1]) << "' r='2' fill='" << colour
        << "'/>\n";
    }
    s << "<circle cx='" << X(path_u.front()[0]) << "' cy='" << Y(path_u.front()[1])
      << "' r='7' fill='white' stroke='" << colour << "' stroke-width='3'/>\n";
    s << "<rect x='" << X(path_u.back()[0]) - 6 << "' y='" << Y(path_u.back()[1]) - 6
      << "' width='12' height='12' fill='" << colour << "' stroke='black'/>\n";
  }

  // Legend.
  double ly = margin + 10;
  const double lx = margin + size + 20;
  for (std::size_t u = 0; u < data.paths.size(); ++u, ly += 20) {
    s << "<line x1='" << lx << "' y1='" << ly << "' x2='" << lx + 25 << "' y2='" << ly
      << "' stroke='" << kPalette[u % 10] << "' stroke-width='3'/><text x='" << lx + 32 << "' y='"
      << ly + 4 << "'>UAV " << u << "</text>\n";
  }
  ly += 10;
  s << "<circle cx='" << lx + 12 << "' cy='" << ly << "' r='6' fill='white' stroke='black' "
    << "stroke-width='2'/><text x='" << lx + 32 << "' y='" << ly + 4 << "'>start</text>\n";
  ly += 20;
  s << "<rect x='" << lx + 6 << "' y='" << ly - 6 << "' width='12' height='12' fill='#555'/>"
    << "<text x='" << lx + 32 << "' y='" << ly + 4 << "'>end</text>\n";
  ly += 30;
  s << "<text x='" << lx << "' y='" << ly << "'>SD offloads, " << Esc(data.episode) << "</text>\n";
  ly += 16;
  for (int b = 0; b < bins; ++b, ly += 18) {
    std::string label;
    const double lo = busiest * (b - 1) / (bins - 1), hi = busiest * b / (bins - 1);
    if (b == 0) {
      label = "0";
    } else if (integral) {
      // Counts of one episode are whole: name the counts a bin holds, not its real edges.
      const double first = std::floor(lo) + 1, last = std::floor(hi);
      if (first > last) {  // no whole count falls in this bin
        ly -= 18;
        continue;
      }
      label = first == last ? Fmt(first) : Fmt(first) + "-" + Fmt(last);
    } else {
      label = "(" + Fmt(lo) + ", " + Fmt(hi) + "]";
    }
    s << "<rect x='" << lx + 6 << "' y='" << ly - 9 << "' width='12' height='12' fill='" << kHeat[b]
      << "' stroke='#333'/><text x='" << lx + 32 << "' y='" << ly + 2 << "'>" << label
      << "</text>\n";
  }
  s << "<text x='" << lx << "' y='" << ly + 10
    << "' font-size='10'>paths and SD colours: " << Esc(data.episode) << "</text>\n";
  s << "</svg>\n";
  Save(path, s.str());
}

void WriteLineChart(const std::string& path, const std::string& title, const std::string& x_label,
                    const std::vector<std::pair<std::string, std::vector<Series>>>& panels) {
  const double w = 720, h = 260, margin_l = 100, margin_t = 50, gap = 60, legend_w = 170;
  std::ostringstream s;
  const double total_h = margin_t + panels.size() * (h + gap) + 10;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w + margin_l + legend_w + 20
    << "' height='" << total_h << "' font-family='sans-serif' font-size='12'>\n";
  s << "<rect width='100%' height='100%' fill='white'/>\n";
  s << "<text x='" << margin_l << "' y='28' font-size='15'>" << title << "</text>\n";
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const auto& [y_label, series] = panels[pi];
    const double top = margin_t + pi * (h + gap);
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (const auto& se : series) {
      for (double v : se.x) x0 = std::min(x0, v), x1 = std::max(x1, v);
      for (double v : se.y) {
        if (std::isfinite(v)) y0 = std::min(y0, v), y1 = std::max(y1, v);
      }
    }
    if (!(x1 > x0)) x1 = x0 + 1;
    if (!(y1 > y0)) y1 = y0 + 1;
    const double pad = 0.05 * (y1 - y0);
    y0 -= pad;
    y1 += pad;
    auto X = [&](double v) { return margin_l + (v - x0) / (x1 - x0) * w; };
    auto Y = [&](double v) { return top + h - (v - y0) / (y1 - y0) * h; };
    s << "<rect x='" << margin_l << "' y='" << top << "' width='" << w << "' height='" << h
      << "' fill='none' stroke='black'/>\n";
    for (int i = 0; i <= 4; ++i) {
      const double xv = x0 + (x1 - x0) * i / 4, yv = y0 + (y1 - y0) * i / 4;
      s << "<text x='" << X(xv) << "' y='" << top + h + 16 << "' text-anchor='middle'>" << Fmt(xv)
        << "</text>\n";
      s << "<text x='" << margin_l - 6 << "' y='" << Y(yv) + 4 << "' text-anchor='end'>" << Fmt(yv)
        << "</text>\n";
      s << "<line x1='" << margin_l << "' y1='" << Y(yv) << "' x2='" << margin_l + w << "' y2='"
        << Y(yv) << "' stroke='#eee'/>\n";
    }
    s << "<text x='" << margin_l + w / 2 << "' y='" << top + h + 34 << "' text-anchor='middle'>"
      << x_label << "</text>\n";
    s << "<text x='20' y='" << top + h / 2 << "' transform='rotate(-90 20 " << top + h / 2
      << ")' text-anchor='middle'>" << y_label << "</text>\n";
    for (std::size_t k = 0; k < series.size(); ++k) {
      const auto& se = series[k];
      s << "<polyline fill='none' stroke='" << kPalette[k % 10] << "' stroke-width='1.8' points='";
      for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
        if (std::isfinite(se.y[i])) s << X(se.x[i]) << "," << Y(se.y[i]) << " ";
      }
      s << "'/>\n";
      s << "<line x1='" << margin_l + w + 15 << "' y1='" << top + 15 + 18 * k << "' x2='"
        << margin_l + w + 40 << "' y2='" << top + 15 + 18 * k << "' stroke='" << kPalette[k % 10]
        << "' stroke-width='3'/><text x='" << margin_l + w + 46 << "' y='" << top + 19 + 18 * k
        << "'>" << se.label << "</text>\n";
    }
  }
  s << "</svg>\n";
  Save(path, s.str());
}

std::string MethodColour(const std::string& method, int index) {
  static const std::map<std::string, std::string> kColours = {
      {"dppoil", "#d62728"}, {"ppo", "#1f77b4"},    {"mappo", "#2ca02c"}, {"ddpg", "#ff7f0e"},
      {"maddpg", "#9467bd"}, {"random", "#7f7f7f"}, {"expert", "#222222"}};
  const auto it = kColours.find(method);
  if (it != kColours.end()) return it->second;
  return kPalette[(index % 10 + 10) % 10];
}

namespace {

// Tick values of [lo, hi] on round steps.
std::vector<double> Ticks(double lo, double hi, int target) {
  std::vector<double> out;
  if (!(hi > lo)) return {lo};
  const double step = NiceStep(hi - lo, target);
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
    out.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return out;
}

// The note's lines ('\n'-separated) from y on, 15 px apart.
void Note(std::ostringstream& s, double x, double y, const std::string& note) {
  std::stringstream lines(note);
  for (std::string line; std::getline(lines, line); y += 15) {
    s << "<text x='" << x << "' y='" << y << "' font-size='11' fill='#333'>" << Esc(line)
      << "</text>\n";
  }
}

int Lines(const std::string& note) {
  return note.empty() ? 0 : 1 + static_cast<int>(std::count(note.begin(), note.end(), '\n'));
}

}  // namespace

void WriteBandChart(const std::string& path, const std::string& title, const std::string& x_label,
                    const std::string& y_label, const std::vector<Band>& bands,
                    const std::vector<ReferenceLine>& references, const std::string& note,
                    double x_max) {
  const double w = 720, h = 400, left = 90, top = 50, legend_w = 200;
  const double total_h = top + h + 50 + 15 * Lines(note) + 10;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  auto grow_y = [&](double v) {
    if (std::isfinite(v)) y0 = std::min(y0, v), y1 = std::max(y1, v);
  };
  for (const auto& b : bands) {
    for (double v : b.x) x0 = std::min(x0, v), x1 = std::max(x1, v);
    for (double v : b.low) grow_y(v);
    for (double v : b.high) grow_y(v);
    for (double v : b.mean) grow_y(v);
  }
  for (const auto& r : references) grow_y(r.y);
  if (!std::isfinite(x0)) x0 = 0, x1 = 1;
  x0 = std::min(x0, 0.0);
  x1 = std::max(x1, x_max);
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!std::isfinite(y0)) y0 = 0, y1 = 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  auto X = [&](double v) { return left + (v - x0) / (x1 - x0) * w; };
  auto Y = [&](double v) { return top + h - (v - y0) / (y1 - y0) * h; };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << left + w + legend_w + 20 << "' height='"
    << total_h << "' font-family='sans-serif' font-size='12'>\n";
  s << "<rect width='100%' height='100%' fill='white'/>\n";
  s << "<text x='" << left << "' y='28' font-size='15'>" << Esc(title) << "</text>\n";
  for (double v : Ticks(y0, y1, 6)) {
    s << "<line x1='" << left << "' y1='" << Y(v) << "' x2='" << left + w << "' y2='" << Y(v)
      << "' stroke='#eee'/><text x='" << left - 6 << "' y='" << Y(v) + 4 << "' text-anchor='end'>"
      << Fmt(v) << "</text>\n";
  }
  for (double v : Ticks(x0, x1, 8)) {
    s << "<text x='" << X(v) << "' y='" << top + h + 16 << "' text-anchor='middle'>" << Fmt(v)
      << "</text>\n";
  }
  s << "<text x='" << left + w / 2 << "' y='" << top + h + 36 << "' text-anchor='middle'>"
    << Esc(x_label) << "</text>\n";
  s << "<text x='20' y='" << top + h / 2 << "' transform='rotate(-90 20 " << top + h / 2
    << ")' text-anchor='middle'>" << Esc(y_label) << "</text>\n";
  for (const auto& b : bands) {
    std::ostringstream area, line;
    std::vector<std::size_t> ok;
    for (std::size_t i = 0; i < b.x.size() && i < b.mean.size(); ++i) {
      if (std::isfinite(b.mean[i])) ok.push_back(i);
    }
    bool has_band = b.low.size() == b.x.size() && b.high.size() == b.x.size();
    for (std::size_t i : ok) {
      line << X(b.x[i]) << "," << Y(b.mean[i]) << " ";
      has_band = has_band && std::isfinite(b.low[i]) && std::isfinite(b.high[i]);
    }
    if (has_band && !ok.empty()) {
      for (std::size_t i : ok) area << X(b.x[i]) << "," << Y(b.high[i]) << " ";
      for (auto it = ok.rbegin(); it != ok.rend(); ++it) {
        area << X(b.x[*it]) << "," << Y(b.low[*it]) << " ";
      }
      s << "<polygon points='" << area.str() << "' fill='" << b.colour
        << "' fill-opacity='0.18' stroke='none'/>\n";
    }
    s << "<polyline fill='none' stroke='" << b.colour << "' stroke-width='1.8' points='"
      << line.str() << "'/>\n";
  }
  for (const auto& r : references) {
    s << "<line x1='" << left << "' y1='" << Y(r.y) << "' x2='" << left + w << "' y2='" << Y(r.y)
      << "' stroke='" << r.colour << "' stroke-width='1.5' stroke-dasharray='7,5'/>\n";
  }
  s << "<rect x='" << left << "' y='" << top << "' width='" << w << "' height='" << h
    << "' fill='none' stroke='black'/>\n";
  double ly = top + 15;
  const double lx = left + w + 15;
  for (const auto& b : bands) {
    s << "<rect x='" << lx << "' y='" << ly - 7 << "' width='25' height='12' fill='" << b.colour
      << "' fill-opacity='0.18'/><line x1='" << lx << "' y1='" << ly - 1 << "' x2='" << lx + 25
      << "' y2='" << ly - 1 << "' stroke='" << b.colour << "' stroke-width='2.5'/><text x='"
      << lx + 32 << "' y='" << ly + 3 << "'>" << Esc(b.label) << "</text>\n";
    ly += 20;
  }
  for (const auto& r : references) {
    s << "<line x1='" << lx << "' y1='" << ly - 1 << "' x2='" << lx + 25 << "' y2='" << ly - 1
      << "' stroke='" << r.colour << "' stroke-width='2' stroke-dasharray='7,5'/><text x='"
      << lx + 32 << "' y='" << ly + 3 << "'>" << Esc(r.label) << "</text>\n";
    ly += 20;
  }
  Note(s, left, top + h + 58, note);
  s << "</svg>\n";
  Save(path, s.str());
}

void WriteBarPanels(const std::string& path, const std::string& title,
                    const std::vector<BarPanel>& panels, const std::string& note) {
  const double pw = 240, ph = 280, left = 70, gap = 80, top = 60, label_h = 80;
  const double width = left + panels.size() * (pw + gap);
  const double total_h = top + ph + label_h + 15 * Lines(note) + 20;
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << total_h
    << "' font-family='sans-serif' font-size='12'>\n";
  s << "<defs><pattern id='hatch' width='6' height='6' patternUnits='userSpaceOnUse' "
    << "patternTransform='rotate(45)'><line x1='0' y1='0' x2='0' y2='6' stroke='white' "
    << "stroke-width='2'/></pattern></defs>\n";
  s << "<rect width='100%' height='100%' fill='white'/>\n";
  s << "<text x='" << left << "' y='28' font-size='15'>" << Esc(title) << "</text>\n";
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const BarPanel& panel = panels[pi];
    const double x_left = left + pi * (pw + gap);
    double y1 = 0;
    for (const auto& b : panel.bars) {
      for (double v : {b.value, b.high}) {
        if (std::isfinite(v)) y1 = std::max(y1, v);
      }
    }
    if (!(y1 > 0)) y1 = 1;
    const std::vector<double> ticks = Ticks(0, y1 * 1.08, 5);
    y1 = std::max(y1 * 1.08, ticks.back());
    auto Y = [&](double v) { return top + ph - v / y1 * ph; };
    s << "<text x='" << x_left + pw / 2 << "' y='" << top - 12
      << "' text-anchor='middle' font-size='13'>" << Esc(panel.title) << "</text>\n";
    for (double v : ticks) {
      s << "<line x1='" << x_left << "' y1='" << Y(v) << "' x2='" << x_left + pw << "' y2='" << Y(v)
        << "' stroke='#eee'/><text x='" << x_left - 5 << "' y='" << Y(v) + 4
        << "' text-anchor='end'>" << Fmt(v) << "</text>\n";
    }
    const double slot = pw / std::max<std::size_t>(1, panel.bars.size());
    for (std::size_t k = 0; k < panel.bars.size(); ++k) {
      const Bar& b = panel.bars[k];
      const double bx = x_left + k * slot + 0.15 * slot, bw = 0.7 * slot;
      if (std::isfinite(b.value)) {
        s << "<rect x='" << bx << "' y='" << Y(b.value) << "' width='" << bw << "' height='"
          << Y(0) - Y(b.value) << "' fill='" << b.colour << "'><title>" << Esc(b.label) << ": "
          << Fmt(b.value) << " [" << Fmt(b.low) << ", " << Fmt(b.high) << "]</title></rect>\n";
        if (b.hatched) {
          s << "<rect x='" << bx << "' y='" << Y(b.value) << "' width='" << bw << "' height='"
            << Y(0) - Y(b.value) << "' fill='url(#hatch)'/>\n";
        }
      }
      if (std::isfinite(b.low) && std::isfinite(b.high) && b.high > b.low) {
        const double cx = bx + bw / 2;
        s << "<path d='M" << cx << "," << Y(b.low) << " V" << Y(b.high) << " M" << cx - bw / 4
          << "," << Y(b.low) << " H" << cx + bw / 4 << " M" << cx - bw / 4 << "," << Y(b.high)
          << " H" << cx + bw / 4 << "' stroke='black' stroke-width='1.3' fill='none'/>\n";
      }
      const double tx = bx + bw / 2, ty = top + ph + 12;
      s << "<text x='" << tx << "' y='" << ty << "' transform='rotate(-40 " << tx << " " << ty
        << ")' text-anchor='end'>" << Esc(b.label) << "</text>\n";
    }
    s << "<rect x='" << x_left << "' y='" << top << "' width='" << pw << "' height='" << ph
      << "' fill='none' stroke='black'/>\n";
  }
  Note(s, left, top + ph + label_h, note);
  s << "</svg>\n";
  Save(path, s.str());
}

}  // namespace uavmec::eval
