// uavmec_compare: the comparison of methods that deploy/reproduce.sh runs. Reads every training
// cell (DIR/cells/M_sS: metrics.csv, report.json, trace.jsonl) and the baselines
// (DIR/baselines/P: report.json, trace.jsonl), and writes into DIR the figures of the paper's
// Fig. 3 (fig3a/b/c.svg), results.md, results.json and claims.md (the claims C1-C9 of
// common/eval/claims.h judged across seeds).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "config/config.h"
#include "eval/claims.h"
#include "eval/csv.h"
#include "eval/json.h"
#include "eval/plot.h"
#include "eval/report.h"
#include "eval/stats.h"
#include "process/cli.h"
#include "rl/checkpoint_io.h"

namespace {

namespace ev = uavmec::eval;
using nlohmann::json;

bool IsBaseline(const std::string& m) { return m == "random" || m == "expert"; }

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

// What the comparison takes from one evaluation trace (README "Trace format").
struct TraceFigures {
  double jain = 0;               // Jain's index of per-SD offloads, mean over episodes
  double boundary_exits = 0;     // step lines whose next_pos lies outside their sub_area
  ev::TrajectoryPlotData first;  // episode 0
};

TraceFigures ReadTrace(const std::string& path, const uavmec::sim::Layout& layout) {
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
      // The figures below index SDs by the layout the comparison draws: it must be the trace's.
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

struct Cell {
  int seed = 0;
  std::map<std::string, double> figures;  // the evaluation's totals and the training figures
  std::vector<double> curve;              // binned training return
  TraceFigures trace;
};

struct Method {
  std::string name;
  std::vector<Cell> cells;  // one per seed; a baseline has one
  json report;              // a baseline's evaluation report (its intervals across episodes)
};

std::vector<double> Values(const Method& m, const std::string& figure) {
  std::vector<double> v;
  for (const auto& c : m.cells) {
    const auto it = c.figures.find(figure);
    if (it != c.figures.end()) v.push_back(it->second);
  }
  return v;
}

// Mean and the interval written beside it: across seeds for a learned method; a baseline's 95%
// interval across its evaluation episodes (it has no seeds).
struct Figure {
  double mean = NAN, low = NAN, high = NAN;
  bool across_episodes = false;
};

Figure FigureOf(const Method& m, const std::string& figure) {
  Figure f;
  if (IsBaseline(m.name)) {
    if (!m.report.is_null() && m.report.at("total").contains(figure)) {
      const auto& t = m.report.at("total").at(figure);
      f.mean = t.at("mean");
      f.low = t.at("ci95")[0];
      f.high = t.at("ci95")[1];
      f.across_episodes = true;
      return f;
    }
  }
  const auto v = Values(m, figure);
  if (v.empty()) return f;
  const ev::Summary s = ev::Summarize(v);
  f.mean = s.mean;
  f.low = v.size() > 1 ? s.ci_low : NAN;
  f.high = v.size() > 1 ? s.ci_high : NAN;
  return f;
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

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

struct Job {
  std::string dir, config_path, source_config;
  std::vector<std::string> methods;
  int seeds = 5;
  std::int64_t episodes = 0, eval_episodes = 20;
  std::uint64_t eval_seed = 2026;
};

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

void ReadEvaluation(const json& report, Cell* cell) {
  for (const auto& name : ev::MetricNames()) {
    cell->figures[name] = report.at("total").at(name).at("mean").get<double>();
  }
}

int Compare(const Job& job) {
  const uavmec::config::RunConfig config = uavmec::config::LoadConfigFile(job.config_path);
  const uavmec::sim::SimParams params = uavmec::config::ToSimParams(config);
  const uavmec::sim::Layout layout = uavmec::sim::Layout::Generate(params);
  const double budget = static_cast<double>(job.episodes);

  // Curves of every learned cell share one grid, so that bins line up across methods.
  int bins = 100;
  std::map<std::string, std::map<int, std::map<std::string, std::vector<double>>>> raw;
  for (const auto& m : job.methods) {
    if (IsBaseline(m)) continue;
    for (int s = 1; s <= job.seeds; ++s) {
      const std::string cell = job.dir + "/cells/" + m + "_s" + std::to_string(s);
      auto cols = ev::ReadCsvColumns(cell + "/metrics.csv", {"episodes", "return", "wall_s"});
      if (cols["episodes"].empty()) throw std::runtime_error(cell + "/metrics.csv has no rows");
      bins = std::min<int>(bins, static_cast<int>(cols["episodes"].size()));
      raw[m][s] = std::move(cols);
    }
  }

  std::vector<Method> methods;
  for (const auto& name : job.methods) {
    Method method;
    method.name = name;
    if (IsBaseline(name)) {
      const std::string base = job.dir + "/baselines/" + name;
      method.report = ReadJson(base + "/report.json");
      Cell cell;
      ReadEvaluation(method.report, &cell);
      // A baseline does not learn: its evaluation return is its level on Fig. 3(a).
      cell.figures[ev::kTrainFinal] = cell.figures[ev::kTrainMean] =
          cell.figures["extrinsic_return"];
      cell.trace = ReadTrace(base + "/trace.jsonl", layout);
      cell.figures[ev::kJain] = cell.trace.jain;
      cell.figures[ev::kBoundaryExits] = cell.trace.boundary_exits;
      method.cells.push_back(std::move(cell));
    } else {
      for (int s = 1; s <= job.seeds; ++s) {
        const std::string dir = job.dir + "/cells/" + name + "_s" + std::to_string(s);
        Cell cell;
        cell.seed = s;
        ReadEvaluation(ReadJson(dir + "/report.json"), &cell);
        auto& cols = raw[name][s];
        cell.curve = BinCurve(cols["episodes"], cols["return"], budget, bins);
        CurveFigures(cell.curve, cols["episodes"], cols["return"], budget, &cell);
        cell.figures["train_wall_s"] = cols["wall_s"].back();
        cell.trace = ReadTrace(dir + "/trace.jsonl", layout);
        cell.figures[ev::kJain] = cell.trace.jain;
        cell.figures[ev::kBoundaryExits] = cell.trace.boundary_exits;
        method.cells.push_back(std::move(cell));
      }
    }
    methods.push_back(std::move(method));
  }
  auto find = [&](const std::string& name) -> const Method* {
    for (const auto& m : methods) {
      if (m.name == name) return &m;
    }
    return nullptr;
  };

  // Fig. 3(a): the mean training curve over seeds with its 95% band.
  std::vector<ev::Band> bands;
  std::vector<ev::ReferenceLine> refs;
  std::map<std::string, std::vector<double>> mean_curves;
  for (std::size_t k = 0; k < methods.size(); ++k) {
    const Method& m = methods[k];
    const std::string colour = ev::MethodColour(m.name, static_cast<int>(k));
    if (IsBaseline(m.name)) {
      refs.push_back({ev::MethodLabel(m.name) + " (evaluation)", colour,
                      m.cells[0].figures.at("extrinsic_return")});
      continue;
    }
    ev::Band band;
    band.label = ev::MethodLabel(m.name);
    band.colour = colour;
    for (int b = 0; b < bins; ++b) {
      std::vector<double> at;
      for (const auto& c : m.cells) {
        if (std::isfinite(c.curve[b])) at.push_back(c.curve[b]);
      }
      const ev::Summary s = ev::Summarize(at);
      band.x.push_back(budget * (b + 0.5) / bins);
      band.mean.push_back(at.empty() ? NAN : s.mean);
      band.low.push_back(at.size() > 1 ? s.ci_low : NAN);
      band.high.push_back(at.size() > 1 ? s.ci_high : NAN);
    }
    mean_curves[m.name] = band.mean;
    bands.push_back(std::move(band));
  }
  char note[512];
  std::snprintf(note, sizeof note,
                "Training extrinsic return per world episode (metrics.csv 'return'), averaged "
                "over %d bins of %.0f episodes;\nlines: mean over %d seeds, bands: 95%% "
                "t-interval across seeds. Dashed: Random and Expert evaluated on %lld tasks "
                "(seed %llu).",
                bins, budget / bins, job.seeds, static_cast<long long>(job.eval_episodes),
                static_cast<unsigned long long>(job.eval_seed));
  ev::WriteBandChart(job.dir + "/fig3a.svg",
                     "Fig. 3(a): learning curves, " + ev::FormatNumber(budget) + " episodes x " +
                         std::to_string(job.seeds) + " seeds",
                     "episodes", "extrinsic return per episode", bands, refs, note, budget);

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
    for (std::size_t k = 0; k < methods.size(); ++k) {
      const Figure f = FigureOf(methods[k], figure);
      ev::Bar bar;
      bar.label = ev::MethodLabel(methods[k].name);
      bar.colour = ev::MethodColour(methods[k].name, static_cast<int>(k));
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

  // Fig. 3(c): DPPOIL's flights on one evaluation episode, from the seed of median return.
  const Method* shown = find("dppoil");
  for (const auto& m : methods) {
    if (!shown && !IsBaseline(m.name)) shown = &m;
  }
  if (!shown) shown = &methods.front();
  std::vector<std::pair<double, const Cell*>> by_return;
  for (const auto& c : shown->cells) {
    by_return.push_back({c.figures.at("extrinsic_return"), &c});
  }
  std::sort(by_return.begin(), by_return.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  const Cell& median = *by_return[(by_return.size() - 1) / 2].second;
  std::string title = "Fig. 3(c): " + ev::MethodLabel(shown->name) + " trajectories";
  if (median.seed > 0) title += ", seed " + std::to_string(median.seed) + " (median return)";
  ev::WriteTrajectoryPlot(job.dir + "/fig3c.svg", params, layout, median.trace.first,
                          title + ", " + median.trace.first.episode);

  // Claims.
  ev::Measurements measured;
  for (const auto& m : methods) {
    for (const auto& c : m.cells) {
      for (const auto& [figure, v] : c.figures) measured[m.name][figure].push_back(v);
    }
  }
  ev::ClaimOptions options;
  options.converge_abs = 0.1 * budget;
  if (mean_curves.count("dppoil") && mean_curves.count("ppo")) {
    int above = 0, both = 0;
    for (int b = 0; b < bins; ++b) {
      const double d = mean_curves["dppoil"][b], p = mean_curves["ppo"][b];
      if (!std::isfinite(d) || !std::isfinite(p)) continue;
      ++both;
      above += d > p;
    }
    options.notes["C2"].push_back("DPPOIL's mean curve above PPO's in " + std::to_string(above) +
                                  " of " + std::to_string(both) + " bins");
  }
  const auto claims = ev::JudgePaperClaims(measured, options);

  std::vector<std::string> learned, not_run;
  for (const auto& m : job.methods) {
    if (!IsBaseline(m)) learned.push_back(m);
  }
  for (const char* paper : {"dppoil", "ppo", "mappo", "ddpg", "maddpg", "random"}) {
    if (!find(paper)) not_run.push_back(paper);
  }
  auto labels = [](const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : ", ") + ev::MethodLabel(s);
    return out.empty() ? std::string("none") : out;
  };
  std::ostringstream head;
  head << ev::FormatNumber(budget) << " training episodes x " << job.seeds << " seeds (1.."
       << job.seeds << ") per learned method (" << labels(learned) << "), config `"
       << (job.source_config.empty() ? job.config_path : job.source_config) << "`"
       << (job.source_config.empty() ? "" : " (written out in full as `config.pbtxt`)")
       << "; every policy evaluated deterministically on "
       << "the same " << job.eval_episodes << " tasks (`uavmec_eval --episodes "
       << job.eval_episodes << " --seed " << job.eval_seed << "`). Not run: " << labels(not_run)
       << ".\n";

  // claims.md
  std::ostringstream md;
  md << "# The paper's claims, judged\n\n" << head.str() << "\n";
  md << ev::ClaimsTable(claims) << "\n";
  md << "How to read it. Each claim is split into comparisons of two methods on one figure. A "
        "learned method contributes one value per seed (its evaluation mean, or a figure of its "
        "training curve); Random and the Expert, which do not learn, one deterministic "
        "evaluation, a constant reference. The test is Welch's t-test (two-sided, 95%); d is "
        "mean(first) - mean(second) with its 95% interval, m the margin under which a "
        "difference is taken as negligible: 1% of the second method's level ("
     << ev::FormatNumber(options.converge_abs)
     << " episodes for convergence, 0.02 for Jain's index, 10% for \"far\" and "
        "\"markedly\"). \"A above B\" is confirmed when the interval of d lies above 0, refuted "
        "when it lies below m (A at most negligibly above B), otherwise inconclusive; \"same "
        "as\" is confirmed when the interval lies within (-m, m). A claim is refuted if any of "
        "its parts is, \"inconclusive: not run\" if a method it needs was not run, and "
        "confirmed only if every part is. Curve figures: the training return (metrics.csv) in "
     << bins << " equal bins of the budget; the final level is the mean over the last 10% of "
     << "the episodes, convergence the first bin that covers 90% of the rise from the first "
        "bin to the final level. Jain's index is over the SDs' offloads of each evaluation "
        "episode, averaged over episodes. The simulator clips every flight to its own "
        "sub-area (docs/model.md section 1), so C9's count is 0 by construction; it checks "
        "the trace.\n";
  WriteText(job.dir + "/claims.md", md.str());

  // results.md (two tables: the evaluation, then the training and the trace) and results.json,
  // a row per method.
  const std::vector<std::string> eval_columns = {"offloads", "violations", "F_total",
                                                 "T_total",  "avg_delay",  "E_total",
                                                 "E_move",   "E_comp",     "extrinsic_return"};
  const std::vector<std::string> run_columns = {ev::kTrainFinal,    ev::kTrainMean,
                                                ev::kTrainConverge, "train_wall_s",
                                                ev::kJain,          ev::kBoundaryExits};
  auto label_of = [](const std::string& c) {
    return c == "train_wall_s" ? std::string("training wall time (s)") : ev::MetricLabel(c);
  };
  auto figure_of = [](const Method& m, const std::string& c) {
    // A baseline has no training figures of its own (the claims use its evaluation return).
    return IsBaseline(m.name) && c.rfind("train_", 0) == 0 ? Figure{} : FigureOf(m, c);
  };
  std::ostringstream rmd;
  rmd << "# Results by method\n\n" << head.str() << "\n";
  rmd << "Learned methods: mean over seeds [95% t-interval across seeds]. &dagger;: Random and "
         "the Expert have no seeds: their one evaluation's mean [95% t-interval across the "
      << job.eval_episodes
      << " evaluation episodes]. Training wall time: metrics.csv's wall_s at the cell's last "
         "row (a resumed cell counts its last session only).\n";
  for (const auto* columns : {&eval_columns, &run_columns}) {
    rmd << "\n"
        << (columns == &eval_columns ? "Evaluation, totals over the UAVs per episode:"
                                     : "Training curve and evaluation trace:")
        << "\n\n| method | seeds |";
    for (const auto& c : *columns) rmd << " " << label_of(c) << " |";
    rmd << "\n|---|---|";
    for (std::size_t i = 0; i < columns->size(); ++i) rmd << "---|";
    rmd << "\n";
    for (const auto& m : methods) {
      rmd << "| " << ev::MethodLabel(m.name) << " | "
          << (IsBaseline(m.name) ? "-" : std::to_string(m.cells.size())) << " |";
      for (const auto& c : *columns) rmd << " " << Cellf(figure_of(m, c)) << " |";
      rmd << "\n";
    }
  }
  ev::Json rj;
  rj.BeginObject().Key("episodes").Int(job.episodes).Key("seeds").Int(job.seeds);
  rj.Key("config").Str(job.source_config.empty() ? job.config_path : job.source_config);
  rj.Key("evaluation").BeginObject().Key("episodes").Int(job.eval_episodes);
  rj.Key("seed").Int(static_cast<long long>(job.eval_seed)).EndObject();
  rj.Key("not_run").BeginArray();
  for (const auto& n : not_run) rj.Str(n);
  rj.EndArray().Key("methods").BeginArray();
  for (const auto& m : methods) {
    const bool base = IsBaseline(m.name);
    rj.BeginObject().Key("method").Str(m.name).Key("label").Str(ev::MethodLabel(m.name));
    rj.Key("kind").Str(base ? "baseline" : "learned");
    rj.Key("interval").Str(base ? "95% t across evaluation episodes" : "95% t across seeds");
    rj.Key("seeds").BeginArray();
    for (const auto& c : m.cells) {
      if (c.seed > 0) rj.Int(c.seed);
    }
    rj.EndArray().Key("figures").BeginObject();
    for (const auto* columns : {&eval_columns, &run_columns}) {
      for (const auto& c : *columns) {
        const Figure f = figure_of(m, c);
        if (!std::isfinite(f.mean)) continue;
        rj.Key(c.c_str()).BeginObject().Key("mean").Number(f.mean);
        rj.Key("ci95").BeginArray().Number(f.low).Number(f.high).EndArray();
        rj.Key("values").BeginArray();
        for (double v : Values(m, c)) rj.Number(v);
        rj.EndArray().EndObject();
      }
    }
    rj.EndObject().EndObject();
  }
  rj.EndArray().Key("claims").BeginArray();
  for (const auto& c : claims) {
    rj.BeginObject().Key("id").Str(c.id).Key("claim").Str(c.statement);
    rj.Key("verdict").Str(c.VerdictText()).EndObject();
  }
  rj.EndArray().EndObject();
  rmd << "\nFigures: `fig3a` (learning curves), `fig3b` (mission figures), `fig3c` ("
      << ev::MethodLabel(shown->name) << "'s trajectories); claims: `claims.md`.\n";
  WriteText(job.dir + "/results.md", rmd.str());
  WriteText(job.dir + "/results.json", rj.str() + "\n");

  for (const auto& c : claims) std::printf("%-3s %s\n", c.id.c_str(), c.VerdictText().c_str());
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{
      "uavmec_compare: figures, results and the verdict on each of the paper's claims from the "
      "cells of deploy/reproduce.sh"};
  Job job;
  std::string methods, checkpoint;
  app.add_option("--checkpoint-episodes", checkpoint,
                 "Print the episodes learned in this checkpoint and exit (reproduce.sh's resume "
                 "check)");
  app.add_option("--dir", job.dir, "Job folder: cells/M_sS/ and baselines/P/ in, figures out");
  app.add_option("--methods", methods, "Comma-separated methods, in the order shown");
  app.add_option("--seeds", job.seeds, "Seeds 1..K of every learned method")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--episodes", job.episodes, "The training budget of every cell")
      ->check(CLI::Range(1, 1000000000));
  app.add_option("--config", job.config_path, "The config every cell ran (its SD layout)");
  app.add_option("--source-config", job.source_config,
                 "The config file the job was started from, as the captions name it");
  app.add_option("--eval-episodes", job.eval_episodes, "Evaluation episodes (for the captions)")
      ->capture_default_str();
  app.add_option("--eval-seed", job.eval_seed, "Evaluation task seed (for the captions)")
      ->capture_default_str();
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  if (checkpoint.empty() &&
      (job.dir.empty() || methods.empty() || job.episodes <= 0 || job.config_path.empty())) {
    throw uavmec::process::ExitError(uavmec::process::kExitError,
                                     "--dir, --methods, --episodes and --config are required "
                                     "(or --checkpoint alone)");
  }
  if (!checkpoint.empty()) {
    const auto ckpt = uavmec::rl::ReadCheckpointFile(checkpoint);
    std::printf("%lld\n", static_cast<long long>(ckpt.counters().episodes()));
    return 0;
  }
  job.methods = SplitList(methods);
  return Compare(job);
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_compare", argc, argv, Run);
}
