#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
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

void Save(const std::string& path, const std::string& svg) {
  std::ofstream out(path);
  out << svg;
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace

void WriteTrajectoryPlot(const std::string& path, const sim::SimParams& p,
                         const sim::Layout& layout, const EvalResult& result,
                         const std::string& title) {
  const double size = 600, margin = 50, legend_w = 190;
  const double scale = size / p.area_m;
  auto X = [&](double x) { return margin + x * scale; };
  auto Y = [&](double y) { return margin + size - y * scale; };  // y up, as in the paper
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << size + 2 * margin + legend_w
    << "' height='" << size + 2 * margin << "' font-family='sans-serif' font-size='12'>\n";
  s << "<rect width='100%' height='100%' fill='white'/>\n";
  s << "<text x='" << margin << "' y='30' font-size='15'>" << title << "</text>\n";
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

  // SDs coloured by offloads per episode, in bins up to the busiest SD.
  const double episodes = std::max<double>(1.0, static_cast<double>(result.episodes.size()));
  double busiest = 0;
  for (double v : result.sd_serves) busiest = std::max(busiest, v / episodes);
  const int bins = 5;
  auto bin_of = [&](double per_episode) {
    if (per_episode <= 0) return 0;
    if (busiest <= 0) return 0;
    return std::min(bins - 1, 1 + static_cast<int>((bins - 1) * per_episode / busiest * 0.9999));
  };
  for (std::size_t m = 0; m < layout.sds.size(); ++m) {
    const double per_episode = m < result.sd_serves.size() ? result.sd_serves[m] / episodes : 0;
    s << "<rect x='" << X(layout.sds[m][0]) - 4 << "' y='" << Y(layout.sds[m][1]) - 4
      << "' width='8' height='8' fill='" << kHeat[bin_of(per_episode)]
      << "' stroke='#333' stroke-width='0.8'><title>SD " << m << ": " << Fmt(per_episode)
      << " offloads/episode</title></rect>\n";
  }

  // Paths of episode 0.
  for (std::size_t u = 0; u < result.paths.size(); ++u) {
    const auto& path_u = result.paths[u];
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
  for (std::size_t u = 0; u < result.paths.size(); ++u, ly += 20) {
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
  s << "<text x='" << lx << "' y='" << ly << "'>SD offloads per episode</text>\n";
  ly += 16;
  for (int b = 0; b < bins; ++b, ly += 18) {
    std::string label;
    if (b == 0) {
      label = "0";
    } else {
      const double lo = busiest * (b - 1) / (bins - 1), hi = busiest * b / (bins - 1);
      label = "(" + Fmt(lo) + ", " + Fmt(hi) + "]";
    }
    s << "<rect x='" << lx + 6 << "' y='" << ly - 9 << "' width='12' height='12' fill='" << kHeat[b]
      << "' stroke='#333'/><text x='" << lx + 32 << "' y='" << ly + 2 << "'>" << label
      << "</text>\n";
  }
  s << "<text x='" << lx << "' y='" << ly + 10 << "' font-size='10'>paths: episode 0</text>\n";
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

}  // namespace uavmec::eval
