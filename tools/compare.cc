#include "tools/compare.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "config/config.h"
#include "eval/csv.h"
#include "eval/json.h"
#include "eval/report.h"
#include "eval/stats.h"

namespace uavmec::tools {
namespace {

namespace ev = uavmec::eval;
using nlohmann::json;

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

// A cell's report.json: the means, and the intervals when `with_ci95` (a baseline).
void ReadEvaluation(const std::string& path, bool with_ci95, CellFiles* cell) {
  const json report = ReadJson(path);
  for (const auto& name : ev::MetricNames()) {
    const json& total = report.at("total").at(name);
    cell->evaluation[name] = total.at("mean").get<double>();
    if (with_ci95) {
      cell->evaluation_ci95[name] = {total.at("ci95")[0].get<double>(),
                                     total.at("ci95")[1].get<double>()};
    }
  }
}

// The figures of a cell's learner_summary.json "floor", if it has one: a missing summary or
// section is an older cell (nothing read); a summary that does not parse is an error naming it.
void ReadFloor(const std::string& path, CellFiles* cell) {
  if (!std::ifstream(path)) return;
  const json summary = ReadJson(path);
  if (!summary.contains("floor")) return;
  for (const char* key : {"flop", "gemm_gflops", "threads", "update_s", "train_wall_s", "floor_s",
                          "update_fraction", "wall_fraction", "cpu_fraction"}) {
    const json& v = summary["floor"].value(key, json());
    if (!v.is_null() && !v.is_number()) {
      throw std::runtime_error(path + ": floor." + key + " is not a number");
    }
    cell->floor[key] = v.is_number() ? v.get<double>() : NAN;
  }
}

// The per-cell floor figures as Cell::figures keys.
constexpr const char* kFloorFigures[][2] = {{"flop", "train_flop"},
                                            {"gemm_gflops", "gemm_gflops"},
                                            {"threads", "learner_threads"},
                                            {"update_s", "train_update_s"},
                                            {"floor_s", "train_floor_s"},
                                            {"update_fraction", "update_floor_fraction"},
                                            {"wall_fraction", "wall_floor_fraction"},
                                            {"cpu_fraction", "cpu_floor_fraction"}};

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : (v[h - 1] + v[h]) / 2;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

// One training curve, averaged into `bins` equal spans of the budget (rows past the budget, the
// last batch's rounding up, count in the last bin).
std::vector<double> BinCurve(const std::vector<double>& episodes, const std::vector<double>& ret,
                             double budget, int bins) {
  std::vector<double> sum(bins, 0.0), n(bins, 0.0);
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const int b =
        std::clamp(static_cast<int>(std::ceil(episodes[i] / budget * bins)) - 1, 0, bins - 1);
    sum[b] += ret[i];
    n[b] += 1;
  }
  std::vector<double> out(bins, NAN);
  for (int b = 0; b < bins; ++b) {
    if (n[b] > 0) out[b] = sum[b] / n[b];
  }
  return out;
}

// Figures of the training curve: train_final, train_mean, train_converge.
void CurveFigures(const std::vector<double>& curve, const std::vector<double>& episodes,
                  const std::vector<double>& ret, double budget, Cell* cell) {
  double sum = 0, n = 0;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    if (episodes[i] > 0.9 * budget) sum += ret[i], n += 1;
  }
  if (n == 0 && !ret.empty()) sum = ret.back(), n = 1;
  const double final_level = sum / n;
  double mean = 0, k = 0, start = NAN;
  for (double v : curve) {
    if (!std::isfinite(v)) continue;
    if (!std::isfinite(start)) start = v;
    mean += v;
    k += 1;
  }
  cell->figures[ev::kTrainFinal] = final_level;
  cell->figures[ev::kTrainMean] = mean / k;
  // The first bin whose mean covers 90% of the way from the first bin to the final level; a
  // curve that never rose converged nowhere, at the budget.
  double converge = budget;
  const int bins = static_cast<int>(curve.size());
  if (final_level > start) {
    for (int b = 0; b < bins; ++b) {
      if (std::isfinite(curve[b]) && curve[b] >= start + 0.9 * (final_level - start)) {
        converge = budget * (b + 1) / bins;
        break;
      }
    }
  }
  cell->figures[ev::kTrainConverge] = converge;
}

Cell CellOf(const CellFiles& files) {
  Cell cell;
  cell.seed = files.seed;
  cell.figures.insert(files.evaluation.begin(), files.evaluation.end());
  cell.figures[ev::kJain] = files.trace.jain;
  cell.figures[ev::kBoundaryExits] = files.trace.boundary_exits;
  return cell;
}

std::vector<double> Values(const std::vector<Cell>& cells, const std::string& figure) {
  std::vector<double> v;
  for (const auto& c : cells) {
    const auto it = c.figures.find(figure);
    if (it != c.figures.end()) v.push_back(it->second);
  }
  return v;
}

Figure FigureOf(const MethodFiles& files, const std::vector<Cell>& cells,
                const std::string& figure) {
  Figure f;
  if (IsBaseline(files.name)) {
    // A baseline has no training figures of its own (the claims use its evaluation return).
    if (figure.rfind("train_", 0) == 0) return f;
    const auto& ci95 = files.cells.front().evaluation_ci95;
    if (const auto it = ci95.find(figure); it != ci95.end()) {
      f.mean = files.cells.front().evaluation.at(figure);
      f.low = it->second.first;
      f.high = it->second.second;
      f.across_episodes = true;
      return f;
    }
  }
  const auto v = Values(cells, figure);
  if (v.empty()) return f;
  const ev::Summary s = ev::Summarize(v);
  f.mean = s.mean;
  f.low = v.size() > 1 ? s.ci_low : NAN;
  f.high = v.size() > 1 ? s.ci_high : NAN;
  return f;
}

Figure Lookup(const MethodResult& m, const std::string& figure) {
  const auto it = m.figures.find(figure);
  return it == m.figures.end() ? Figure{} : it->second;
}

std::string Cellf(const Figure& f) {
  if (!std::isfinite(f.mean)) return "";
  std::string s = ev::FormatNumber(f.mean);
  if (std::isfinite(f.low)) {
    s += " [" + ev::FormatNumber(f.low) + ", " + ev::FormatNumber(f.high) + "]";
  }
  if (f.across_episodes) s += " &dagger;";
  return s;
}

// The paragraph that opens results.md and claims.md: budget, seeds, config, evaluation, and the
// paper's methods the job did not run.
std::string Headline(const CompareJob& job, const Comparison& c) {
  auto labels = [](const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : ", ") + ev::MethodLabel(s);
    return out.empty() ? std::string("none") : out;
  };
  std::ostringstream head;
  head << ev::FormatNumber(c.budget) << " training episodes x " << job.seeds << " seeds (1.."
       << job.seeds << ") per learned method (" << labels(c.learned) << "), config `"
       << (job.source_config.empty() ? job.config_path : job.source_config) << "`"
       << (job.source_config.empty() ? "" : " (written out in full as `config.pbtxt`)")
       << "; every policy evaluated deterministically on "
       << "the same " << job.eval_episodes << " tasks (`uavmec_eval --episodes "
       << job.eval_episodes << " --seed " << job.eval_seed << "`). Not run: " << labels(c.not_run)
       << ".\n";
  return head.str();
}

// Fig. 3(c)'s method: DPPOIL, else the first learned method, else the first method.
std::size_t ShownMethod(const std::vector<MethodResult>& methods) {
  for (std::size_t k = 0; k < methods.size(); ++k) {
    if (methods[k].name == "dppoil") return k;
  }
  for (std::size_t k = 0; k < methods.size(); ++k) {
    if (!IsBaseline(methods[k].name)) return k;
  }
  return 0;
}

}  // namespace

bool IsBaseline(const std::string& m) { return m == "random" || m == "expert"; }

TraceFigures ReadTrace(const std::string& path, const sim::Layout& layout) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  TraceFigures f;
  const std::size_t sds = layout.sds.size();
  std::map<std::int64_t, std::vector<double>> offloads;  // by episode
  f.first.sd_offloads.assign(sds, 0.0);
  int lineno = 0;
  for (std::string line; std::getline(in, line);) {
    ++lineno;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + e.what());
    }
    const std::string type = j.at("type");
    if (type == "layout") {
      // The figures index SDs by the layout the comparison draws: it must be the trace's.
      const auto& t = j.at("sds");
      bool same = t.size() == sds;
      for (std::size_t m = 0; same && m < sds; ++m) {
        same = std::abs(t[m][0].get<double>() - layout.sds[m][0]) < 1e-6 &&
               std::abs(t[m][1].get<double>() - layout.sds[m][1]) < 1e-6;
      }
      if (!same) throw std::runtime_error(path + ": its SD layout is not the config's");
      continue;
    }
    if (type != "step") continue;
    const std::int64_t e = j.at("episode");
    const int u = j.at("uav"), slot = j.at("slot");
    auto& per_sd = offloads[e];
    if (per_sd.empty()) per_sd.assign(sds, 0.0);
    for (const auto& c : j.at("connected")) {
      if (c.at("served").get<bool>()) per_sd.at(c.at("sd").get<std::size_t>()) += 1;
    }
    const auto& next = j.at("next_pos");
    const auto& b = j.at("sub_area");
    const double x = next[0], y = next[1], tol = 1e-9;
    if (x < b[0].get<double>() - tol || y < b[1].get<double>() - tol ||
        x > b[2].get<double>() + tol || y > b[3].get<double>() + tol) {
      f.boundary_exits += 1;
    }
    if (e == 0) {
      if (static_cast<int>(f.first.paths.size()) <= u) f.first.paths.resize(u + 1);
      auto& p = f.first.paths[u];
      if (slot == 0) p.push_back({j.at("pos")[0].get<double>(), j.at("pos")[1].get<double>()});
      p.push_back({x, y});
    }
  }
  if (offloads.empty()) throw std::runtime_error(path + " has no step lines");
  f.first.sd_offloads = offloads.begin()->second;
  f.first.episode = "evaluation episode " + std::to_string(offloads.begin()->first);
  for (const auto& [e, per_sd] : offloads) f.jain += ev::JainIndex(per_sd);
  f.jain /= static_cast<double>(offloads.size());
  return f;
}

MethodFiles ReadCells(const CompareJob& job, const std::string& method, const sim::Layout& layout) {
  MethodFiles m;
  m.name = method;
  for (int s = 1; s <= job.seeds; ++s) {
    const std::string dir = job.dir + "/cells/" + method + "_s" + std::to_string(s);
    CellFiles cell;
    cell.seed = s;
    cell.metrics = ev::ReadCsvColumns(dir + "/metrics.csv", {"episodes", "return", "wall_s"});
    if (cell.metrics["episodes"].empty())
      throw std::runtime_error(dir + "/metrics.csv has no rows");
    ReadEvaluation(dir + "/report.json", false, &cell);
    cell.trace = ReadTrace(dir + "/trace.jsonl", layout);
    ReadFloor(dir + "/learner_summary.json", &cell);
    m.cells.push_back(std::move(cell));
  }
  return m;
}

MethodFiles ReadBaseline(const CompareJob& job, const std::string& method,
                         const sim::Layout& layout) {
  const std::string dir = job.dir + "/baselines/" + method;
  MethodFiles m;
  m.name = method;
  CellFiles cell;
  ReadEvaluation(dir + "/report.json", true, &cell);
  cell.trace = ReadTrace(dir + "/trace.jsonl", layout);
  m.cells.push_back(std::move(cell));
  return m;
}

JobFiles ReadJob(const CompareJob& job) {
  const config::RunConfig config = config::LoadConfigFile(job.config_path);
  JobFiles files;
  files.params = config::ToSimParams(config);
  files.layout = sim::Layout::Generate(files.params);
  for (const auto& name : job.methods) {
    files.methods.push_back(IsBaseline(name) ? ReadBaseline(job, name, files.layout)
                                             : ReadCells(job, name, files.layout));
  }
  return files;
}

const std::vector<std::string>& EvaluationColumns() {
  static const std::vector<std::string> kColumns = {"offloads", "violations", "F_total",
                                                    "T_total",  "avg_delay",  "E_total",
                                                    "E_move",   "E_comp",     "extrinsic_return"};
  return kColumns;
}

const std::vector<std::string>& RunColumns() {
  static const std::vector<std::string> kColumns = {ev::kTrainFinal,    ev::kTrainMean,
                                                    ev::kTrainConverge, "train_wall_s",
                                                    ev::kJain,          ev::kBoundaryExits};
  return kColumns;
}

Comparison Aggregate(const CompareJob& job, const JobFiles& files) {
  // Fig. 3(c) and the tables need a method to show.
  if (files.methods.empty()) throw std::invalid_argument("no method to compare");
  Comparison c;
  c.budget = static_cast<double>(job.episodes);
  // Curves of every learned cell share one grid, so that bins line up across methods.
  c.bins = 100;
  for (const auto& m : files.methods) {
    if (IsBaseline(m.name)) continue;
    for (const auto& cell : m.cells) {
      c.bins = std::min<int>(c.bins, static_cast<int>(cell.metrics.at("episodes").size()));
    }
  }

  std::map<std::string, std::vector<double>> mean_curves;
  for (const auto& files_of : files.methods) {
    MethodResult m;
    m.name = files_of.name;
    for (const auto& cell_files : files_of.cells) {
      Cell cell = CellOf(cell_files);
      if (IsBaseline(m.name)) {
        // A baseline does not learn: its evaluation return is its level on Fig. 3(a).
        cell.figures[ev::kTrainFinal] = cell.figures[ev::kTrainMean] =
            cell.figures["extrinsic_return"];
      } else {
        const auto& episodes = cell_files.metrics.at("episodes");
        const auto& ret = cell_files.metrics.at("return");
        cell.curve = BinCurve(episodes, ret, c.budget, c.bins);
        CurveFigures(cell.curve, episodes, ret, c.budget, &cell);
        cell.figures["train_wall_s"] = cell_files.metrics.at("wall_s").back();
        ++c.floor.cells;
        if (cell_files.floor.empty()) ++c.floor.cells_without;
        for (const auto& [key, figure] : kFloorFigures) {
          if (const auto it = cell_files.floor.find(key); it != cell_files.floor.end()) {
            cell.figures[figure] = it->second;
          }
        }
      }
      m.cells.push_back(std::move(cell));
    }
    for (const auto* columns : {&EvaluationColumns(), &RunColumns()}) {
      for (const auto& column : *columns) {
        const Figure f = FigureOf(files_of, m.cells, column);
        if (!std::isfinite(f.mean)) continue;
        m.figures[column] = f;
        m.values[column] = Values(m.cells, column);
      }
    }
    if (!IsBaseline(m.name)) {
      // The mean training curve over seeds with its 95% band.
      for (int b = 0; b < c.bins; ++b) {
        std::vector<double> at;
        for (const auto& cell : m.cells) {
          if (std::isfinite(cell.curve[b])) at.push_back(cell.curve[b]);
        }
        const ev::Summary s = ev::Summarize(at);
        m.curve.x.push_back(c.budget * (b + 0.5) / c.bins);
        m.curve.mean.push_back(at.empty() ? NAN : s.mean);
        m.curve.low.push_back(at.size() > 1 ? s.ci_low : NAN);
        m.curve.high.push_back(at.size() > 1 ? s.ci_high : NAN);
      }
      mean_curves[m.name] = m.curve.mean;
    }
    c.methods.push_back(std::move(m));
  }

  // The job's floor: every cell's FLOP over the median of their rates times the cores.
  std::vector<double> rates;
  for (const auto& m : c.methods) {
    for (const auto& cell : m.cells) {
      if (const auto it = cell.figures.find("train_flop"); it != cell.figures.end()) {
        c.floor.flop += it->second;
        rates.push_back(cell.figures.at("gemm_gflops"));
      }
    }
  }
  c.floor.gemm_gflops = Median(rates);
  c.floor.cores = job.cores;
  c.floor.train_wall_s = job.train_wall_s;
  if (c.floor.cells > 0 && c.floor.cells_without == 0 && job.cores > 0) {
    c.floor.floor_s = c.floor.flop / (c.floor.gemm_gflops * 1e9 * job.cores);
    if (job.train_wall_s > 0) c.floor.fraction = c.floor.floor_s / job.train_wall_s;
  }

  // Fig. 3(c) shows DPPOIL's flights, from the seed of median return.
  auto index_of = [&](const std::string& name) {
    for (std::size_t k = 0; k < c.methods.size(); ++k) {
      if (c.methods[k].name == name) return k;
    }
    return c.methods.size();
  };
  c.shown = ShownMethod(c.methods);
  std::vector<std::pair<double, std::size_t>> by_return;
  const auto& shown_cells = c.methods[c.shown].cells;
  for (std::size_t k = 0; k < shown_cells.size(); ++k) {
    by_return.push_back({shown_cells[k].figures.at("extrinsic_return"), k});
  }
  std::sort(by_return.begin(), by_return.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  c.shown_cell = by_return[(by_return.size() - 1) / 2].second;

  // Claims.
  ev::Measurements measured;
  for (const auto& m : c.methods) {
    for (const auto& cell : m.cells) {
      for (const auto& [figure, v] : cell.figures) measured[m.name][figure].push_back(v);
    }
  }
  c.measured = measured;
  c.options.converge_abs = 0.1 * c.budget;
  if (mean_curves.count("dppoil") && mean_curves.count("ppo")) {
    int above = 0, both = 0;
    for (int b = 0; b < c.bins; ++b) {
      const double d = mean_curves["dppoil"][b], p = mean_curves["ppo"][b];
      if (!std::isfinite(d) || !std::isfinite(p)) continue;
      ++both;
      above += d > p;
    }
    c.options.notes["C2"].push_back("DPPOIL's mean curve above PPO's in " + std::to_string(above) +
                                    " of " + std::to_string(both) + " bins");
  }
  c.claims = ev::JudgePaperClaims(measured, c.options);

  for (const auto& m : job.methods) {
    if (!IsBaseline(m)) c.learned.push_back(m);
  }
  for (const char* paper : {"dppoil", "ppo", "mappo", "ddpg", "maddpg", "random"}) {
    if (index_of(paper) == c.methods.size()) c.not_run.push_back(paper);
  }
  return c;
}

void WriteFigures(const CompareJob& job, const JobFiles& files, const Comparison& c) {
  // Fig. 3(a): the mean training curve over seeds with its 95% band.
  std::vector<ev::Band> bands;
  std::vector<ev::ReferenceLine> refs;
  for (std::size_t k = 0; k < c.methods.size(); ++k) {
    const MethodResult& m = c.methods[k];
    const std::string colour = ev::MethodColour(m.name, static_cast<int>(k));
    if (IsBaseline(m.name)) {
      refs.push_back({ev::MethodLabel(m.name) + " (evaluation)", colour,
                      m.cells[0].figures.at("extrinsic_return")});
      continue;
    }
    bands.push_back(
        {ev::MethodLabel(m.name), colour, m.curve.x, m.curve.mean, m.curve.low, m.curve.high});
  }
  char note[512];
  std::snprintf(note, sizeof note,
                "Training extrinsic return per world episode (metrics.csv 'return'), averaged "
                "over %d bins of %.0f episodes;\nlines: mean over %d seeds, bands: 95%% "
                "t-interval across seeds. Dashed: Random and Expert evaluated on %lld tasks "
                "(seed %llu).",
                c.bins, c.budget / c.bins, job.seeds, static_cast<long long>(job.eval_episodes),
                static_cast<unsigned long long>(job.eval_seed));
  ev::WriteBandChart(job.dir + "/fig3a.svg",
                     "Fig. 3(a): learning curves, " + ev::FormatNumber(c.budget) + " episodes x " +
                         std::to_string(job.seeds) + " seeds",
                     "episodes", "extrinsic return per episode", bands, refs, note, c.budget);

  // Fig. 3(b): the evaluation's figures, one panel each.
  const std::vector<std::pair<std::string, std::string>> panels_of = {
      {"offloads", "offloads per episode"},
      {"T_total", "total delay T_total (s)"},
      {"avg_delay", "average delay (s)"},
      {"E_total", "energy E_total (kJ)"}};
  std::vector<ev::BarPanel> panels;
  for (const auto& [figure, title] : panels_of) {
    ev::BarPanel panel;
    panel.title = title;
    const double scale = figure == "E_total" ? 1e-3 : 1.0;
    for (std::size_t k = 0; k < c.methods.size(); ++k) {
      const Figure f = Lookup(c.methods[k], figure);
      ev::Bar bar;
      bar.label = ev::MethodLabel(c.methods[k].name);
      bar.colour = ev::MethodColour(c.methods[k].name, static_cast<int>(k));
      bar.value = f.mean * scale;
      bar.low = std::isfinite(f.low) ? f.low * scale : bar.value;
      bar.high = std::isfinite(f.high) ? f.high * scale : bar.value;
      bar.hatched = f.across_episodes;
      panel.bars.push_back(bar);
    }
    panels.push_back(std::move(panel));
  }
  std::snprintf(note, sizeof note,
                "Deterministic evaluation on the same %lld tasks (seed %llu), totals over the "
                "UAVs per episode. Learned methods: mean over %d seeds,\nerror bars the 95%% "
                "t-interval across seeds. Hatched (Random, Expert: no seeds): the 95%% interval "
                "across the evaluation episodes.",
                static_cast<long long>(job.eval_episodes),
                static_cast<unsigned long long>(job.eval_seed), job.seeds);
  ev::WriteBarPanels(job.dir + "/fig3b.svg", "Fig. 3(b): mission figures by method", panels, note);

  // Fig. 3(c): the trace of the shown method's median cell.
  const MethodResult& shown = c.methods[c.shown];
  const Cell& median = shown.cells[c.shown_cell];
  const ev::TrajectoryPlotData& flights = files.methods[c.shown].cells[c.shown_cell].trace.first;
  std::string title = "Fig. 3(c): " + ev::MethodLabel(shown.name) + " trajectories";
  if (median.seed > 0) title += ", seed " + std::to_string(median.seed) + " (median return)";
  ev::WriteTrajectoryPlot(job.dir + "/fig3c.svg", files.params, files.layout, flights,
                          title + ", " + flights.episode);
}

void WriteClaims(const CompareJob& job, const Comparison& c) {
  std::ostringstream md;
  md << "# The paper's claims, judged\n\n" << Headline(job, c) << "\n";
  md << ev::ClaimsTable(c.claims) << "\n";
  md << "How to read it. Each claim is split into comparisons of two methods on one figure. A "
        "learned method contributes one value per seed (its evaluation mean, or a figure of its "
        "training curve); Random and the Expert, which do not learn, one deterministic "
        "evaluation, a constant reference. The test is Welch's t-test (two-sided, 95%); d is "
        "mean(first) - mean(second) with its 95% interval, m the margin under which a "
        "difference is taken as negligible: 1% of the second method's level ("
     << ev::FormatNumber(c.options.converge_abs)
     << " episodes for convergence, 0.02 for Jain's index, 10% for \"far\" and "
        "\"markedly\"). Three verdicts: **confirmed** when the interval of d says what the "
        "claim says (\"A above B\": it lies above 0; \"same as\": within (-m, m)); "
        "**contradicted** when it says the opposite, significantly (\"A above B\": it lies "
        "below 0); **not reproduced** otherwise, either inside the noise (the interval holds "
        "both) or inside the margin (\"A above B\": it lies below m, so A is at most "
        "negligibly above B, but not significantly below). A claim is contradicted if any of "
        "its parts is, \"not tested\" if a method it needs was not run, and confirmed only "
        "if every part is. Curve figures: the training return (metrics.csv) in "
     << c.bins << " equal bins of the budget; the final level is the mean over the last 10% of "
     << "the episodes, convergence the first bin that covers 90% of the rise from the first "
        "bin to the final level. Jain's index is over the SDs' offloads of each evaluation "
        "episode, averaged over episodes. The simulator clips every flight to its own "
        "sub-area (docs/model.md section 1), so C9's count is 0 by construction; it checks "
        "the trace.\n\n";
  md << "## Sensitivity to the reading\n\n"
        "Each claim's verdict when \"far\" and \"markedly\" mean more than "
     << ev::FormatNumber(100 * c.options.far_rel)
     << "% (as above) or are read plainly as \"below\" (plain), under level margins m of "
        "0, 0.5% and 1% of the second method's level (the table above is the column far = "
     << ev::FormatNumber(100 * c.options.far_rel)
     << "%, m = " << ev::FormatNumber(100 * c.options.same_rel) << "%). The convergence margin ("
     << ev::FormatNumber(c.options.converge_abs)
     << " episodes) and Jain's index margin (0.02) are the same in every column.\n\n"
     << ev::SensitivityTable(c.measured, c.options);
  const std::string seeds = ev::SeedsToDecideTable(c.claims);
  if (!seeds.empty()) {
    md << "\n## Seeds to decide\n\n"
          "Each comparison of two learned methods above that is not reproduced inside the noise: "
          "the verdict its interval tends to as it narrows around the measured d (confirmed or "
          "contradicted; \"inside the margin\" when d lies where neither can be reached), and "
          "the seeds per method (as many on both sides) at which d and the measured spread "
          "would reach it: the distance from d to the edge the interval must clear (0, or the "
          "margin m) over se(n) at least t_0.975 (p < 0.05 if a new sample measured exactly "
          "this d and spread), or t_0.975 + t_0.8 (80% power if this d is the true one); "
          "Welch's df.\n\n"
       << seeds;
  }
  WriteText(job.dir + "/claims.md", md.str());
}

namespace {

std::string Fixed(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// results.md's floor section: a row per learned cell, then the job.
void WriteFloorSection(const Comparison& c, std::ostringstream* out) {
  if (c.floor.cells == 0) return;
  std::ostringstream& md = *out;
  md << "\nFloor fraction (learner_summary.json's `floor`): a cell's floor is its update FLOP "
        "(the FLOP model of every update round, with the epochs target-KL early stopping ran) "
        "over the 64x64 * 64x120 float GEMM rate its learner measured when it started, times "
        "the learner's threads; the fractions are that floor over the time the updates took and "
        "over the training wall time, and one core's floor over the learner's CPU time in "
        "training (the figure a machine shared with other work moves least; a resumed cell "
        "counts its last session only).\n\n"
        "| method | seed | TFLOP | GEMM GFLOP/s | threads | update (s) | training wall (s) | "
        "floor (s) | floor / update | floor / wall | floor / CPU |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& m : c.methods) {
    if (IsBaseline(m.name)) continue;
    for (const auto& cell : m.cells) {
      auto get = [&cell](const char* figure) {
        const auto it = cell.figures.find(figure);
        return it == cell.figures.end() ? NAN : it->second;
      };
      md << "| " << ev::MethodLabel(m.name) << " | " << cell.seed << " | "
         << Fixed(get("train_flop") * 1e-12, "%.3f") << " | " << Fixed(get("gemm_gflops"), "%.1f")
         << " | " << Fixed(get("learner_threads"), "%.0f") << " | "
         << Fixed(get("train_update_s"), "%.1f") << " | " << Fixed(get("train_wall_s"), "%.1f")
         << " | " << Fixed(get("train_floor_s"), "%.1f") << " | "
         << Fixed(get("update_floor_fraction"), "%.3f") << " | "
         << Fixed(get("wall_floor_fraction"), "%.3f") << " | "
         << Fixed(get("cpu_floor_fraction"), "%.3f") << " |\n";
    }
  }
  const JobFloor& f = c.floor;
  md << "\nThe job: ";
  if (f.cells_without > 0) {
    md << f.cells_without << " of " << f.cells
       << " cells have no floor figures (trained before the learner reported them), so the "
          "job's floor is not known.\n";
  } else if (!std::isfinite(f.floor_s)) {
    md << Fixed(f.flop * 1e-12, "%.3f")
       << " TFLOP; the cores were not given (`uavmec_compare --cores`), so the job's floor is "
          "not known.\n";
  } else {
    md << Fixed(f.flop * 1e-12, "%.3f") << " TFLOP over the cells' median GEMM rate, "
       << Fixed(f.gemm_gflops, "%.1f") << " GFLOP/s, times " << f.cores << " cores: a floor of "
       << Fixed(f.floor_s, "%.3g") << " s";
    if (std::isfinite(f.fraction)) {
      md << ", against " << Fixed(f.train_wall_s, "%.0f")
         << " s of training wall time (reproduce.sh's training phase, each learner's start and "
            "each cell's evaluation included): **"
         << Fixed(f.fraction, "%.3f") << " of the floor**.\n";
    } else {
      md << "; the job's training wall time was not given (`uavmec_compare --train-wall-s`).\n";
    }
  }
}

void WriteFloorJson(const Comparison& c, ev::Json* j) {
  const JobFloor& f = c.floor;
  j->Key("floor").BeginObject().Key("flop").Number(f.flop);
  j->Key("gemm_gflops").Number(f.gemm_gflops).Key("cores").Int(f.cores);
  j->Key("floor_s").Number(f.floor_s).Key("train_wall_s").Number(f.train_wall_s);
  j->Key("fraction").Number(f.fraction).Key("cells").Int(f.cells);
  j->Key("cells_without").Int(f.cells_without).Key("per_cell").BeginArray();
  for (const auto& m : c.methods) {
    if (IsBaseline(m.name)) continue;
    for (const auto& cell : m.cells) {
      j->BeginObject().Key("method").Str(m.name).Key("seed").Int(cell.seed);
      for (const auto& [key, figure] : kFloorFigures) {
        const auto it = cell.figures.find(figure);
        j->Key(key).Number(it == cell.figures.end() ? NAN : it->second);
      }
      // A comparison read back from results.json has no cells' wall times.
      const auto wall = cell.figures.find("train_wall_s");
      j->Key("train_wall_s").Number(wall == cell.figures.end() ? NAN : wall->second).EndObject();
    }
  }
  j->EndArray().EndObject();
}

}  // namespace

void WriteResults(const CompareJob& job, const Comparison& c) {
  // results.md: two tables (the evaluation, then the training and the trace), a row per method.
  auto label_of = [](const std::string& column) {
    return column == "train_wall_s" ? std::string("training wall time (s)")
                                    : ev::MetricLabel(column);
  };
  std::ostringstream rmd;
  rmd << "# Results by method\n\n" << Headline(job, c) << "\n";
  rmd << "Learned methods: mean over seeds [95% t-interval across seeds]. &dagger;: Random and "
         "the Expert have no seeds: their one evaluation's mean [95% t-interval across the "
      << job.eval_episodes
      << " evaluation episodes]. Training wall time: metrics.csv's wall_s at the cell's last "
         "row (a resumed cell counts its last session only).\n";
  for (const auto* columns : {&EvaluationColumns(), &RunColumns()}) {
    rmd << "\n"
        << (columns == &EvaluationColumns() ? "Evaluation, totals over the UAVs per episode:"
                                            : "Training curve and evaluation trace:")
        << "\n\n| method | seeds |";
    for (const auto& column : *columns) rmd << " " << label_of(column) << " |";
    rmd << "\n|---|---|";
    for (std::size_t i = 0; i < columns->size(); ++i) rmd << "---|";
    rmd << "\n";
    for (const auto& m : c.methods) {
      rmd << "| " << ev::MethodLabel(m.name) << " | "
          << (IsBaseline(m.name) ? "-" : std::to_string(m.cells.size())) << " |";
      for (const auto& column : *columns) rmd << " " << Cellf(Lookup(m, column)) << " |";
      rmd << "\n";
    }
  }
  WriteFloorSection(c, &rmd);
  rmd << "\nFigures: `fig3a` (learning curves), `fig3b` (mission figures), `fig3c` ("
      << ev::MethodLabel(c.methods[c.shown].name) << "'s trajectories); claims: `claims.md`.\n";

  // results.json: the same figures with the values behind them, and the verdicts.
  ev::Json rj;
  rj.BeginObject().Key("episodes").Int(job.episodes).Key("seeds").Int(job.seeds);
  rj.Key("bins").Int(c.bins);
  rj.Key("config").Str(job.source_config.empty() ? job.config_path : job.source_config);
  rj.Key("evaluation").BeginObject().Key("episodes").Int(job.eval_episodes);
  rj.Key("seed").Int(static_cast<long long>(job.eval_seed)).EndObject();
  rj.Key("not_run").BeginArray();
  for (const auto& n : c.not_run) rj.Str(n);
  rj.EndArray().Key("methods").BeginArray();
  for (const auto& m : c.methods) {
    const bool base = IsBaseline(m.name);
    rj.BeginObject().Key("method").Str(m.name).Key("label").Str(ev::MethodLabel(m.name));
    rj.Key("kind").Str(base ? "baseline" : "learned");
    rj.Key("interval").Str(base ? "95% t across evaluation episodes" : "95% t across seeds");
    rj.Key("seeds").BeginArray();
    for (const auto& cell : m.cells) {
      if (cell.seed > 0) rj.Int(cell.seed);
    }
    rj.EndArray().Key("figures").BeginObject();
    for (const auto* columns : {&EvaluationColumns(), &RunColumns()}) {
      for (const auto& column : *columns) {
        const auto it = m.figures.find(column);
        if (it == m.figures.end()) continue;
        const Figure& f = it->second;
        rj.Key(column.c_str()).BeginObject().Key("mean").Number(f.mean);
        rj.Key("ci95").BeginArray().Number(f.low).Number(f.high).EndArray();
        rj.Key("values").BeginArray();
        for (double v : m.values.at(column)) rj.Number(v);
        rj.EndArray().EndObject();
      }
    }
    rj.EndObject().EndObject();
  }
  rj.EndArray();
  WriteFloorJson(c, &rj);
  rj.Key("claims").BeginArray();
  for (const auto& claim : c.claims) {
    rj.BeginObject().Key("id").Str(claim.id).Key("claim").Str(claim.statement);
    rj.Key("verdict").Str(claim.VerdictText()).EndObject();
  }
  rj.EndArray().EndObject();
  WriteText(job.dir + "/results.md", rmd.str());
  WriteText(job.dir + "/results.json", rj.str() + "\n");
}

Comparison ComparisonFromResults(const std::string& path,
                                 const std::map<std::string, std::vector<std::string>>& notes,
                                 CompareJob* job) {
  const json r = ReadJson(path);
  Comparison c;
  try {
    job->episodes = r.at("episodes").get<std::int64_t>();
    job->seeds = r.at("seeds").get<int>();
    job->eval_episodes = r.at("evaluation").at("episodes").get<std::int64_t>();
    job->eval_seed = r.at("evaluation").at("seed").get<std::uint64_t>();
    if (job->source_config.empty()) job->source_config = r.at("config").get<std::string>();
    // Before results.json carried its bins, every job had the 100 of a budget of 100 rows or more.
    c.bins = r.contains("bins") ? r.at("bins").get<int>() : 100;
    c.budget = static_cast<double>(job->episodes);
    for (const auto& n : r.at("not_run")) c.not_run.push_back(n.get<std::string>());
    job->methods.clear();
    for (const auto& jm : r.at("methods")) {
      MethodResult m;
      m.name = jm.at("method").get<std::string>();
      job->methods.push_back(m.name);
      if (!IsBaseline(m.name)) c.learned.push_back(m.name);
      const bool base = IsBaseline(m.name);
      std::size_t cells = 0;
      for (const auto& [figure, jf] : jm.at("figures").items()) {
        Figure f;
        f.mean = jf.at("mean").is_number() ? jf.at("mean").get<double>() : NAN;
        const auto& ci = jf.at("ci95");
        f.low = ci[0].is_number() ? ci[0].get<double>() : NAN;
        f.high = ci[1].is_number() ? ci[1].get<double>() : NAN;
        f.across_episodes = base && std::isfinite(f.low);
        m.figures[figure] = f;
        auto& v = m.values[figure];
        for (const auto& x : jf.at("values")) v.push_back(x.get<double>());
        cells = std::max(cells, v.size());
        for (double x : v) c.measured[m.name][figure].push_back(x);
      }
      if (base) {
        // As Aggregate has it: a baseline's level on the curves is its evaluation return.
        const auto& ret = m.values.at("extrinsic_return");
        c.measured[m.name][ev::kTrainFinal] = c.measured[m.name][ev::kTrainMean] = ret;
      }
      m.cells.resize(cells);
      for (std::size_t k = 0; k < cells; ++k) m.cells[k].seed = base ? 0 : static_cast<int>(k) + 1;
      c.methods.push_back(std::move(m));
    }
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (c.methods.empty()) throw std::runtime_error(path + " holds no method");
  c.shown = ShownMethod(c.methods);
  c.options.converge_abs = 0.1 * c.budget;
  c.options.notes = notes;
  c.claims = ev::JudgePaperClaims(c.measured, c.options);
  return c;
}

std::vector<eval::ClaimResult> Compare(const CompareJob& job) {
  const JobFiles files = ReadJob(job);
  const Comparison comparison = Aggregate(job, files);
  WriteFigures(job, files, comparison);
  WriteClaims(job, comparison);
  WriteResults(job, comparison);
  return comparison.claims;
}

}  // namespace uavmec::tools
