// The comparison of methods behind uavmec_compare and deploy/reproduce.sh, in three steps that
// meet only in plain structs: Read* loads the job folder (DIR/cells/M_sS: metrics.csv,
// report.json, trace.jsonl, learner_summary.json; DIR/baselines/P: report.json, trace.jsonl),
// Aggregate turns it into per-method statistics and the verdicts on the claims C1-C9 of
// common/eval/claims.h, and Write* draws the paper's Fig. 3 (fig3a/b/c.svg) and writes results.md,
// results.json and claims.md. Aggregate touches no file, so the statistics can be tested on figures
// made up in memory.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "eval/claims.h"
#include "eval/plot.h"
#include "sim/layout.h"
#include "sim/params.h"

namespace uavmec::tools {

// What reproduce.sh tells uavmec_compare about the job.
struct CompareJob {
  std::string dir, config_path, source_config;
  std::vector<std::string> methods;  // in the order the tables and figures show them
  int seeds = 5;
  std::int64_t episodes = 0, eval_episodes = 20;
  std::uint64_t eval_seed = 2026;
  // The job's training wall time (reproduce.sh's training phase, summed over the sessions that
  // trained cells) and the machine's cores, for the job's floor fraction; 0 where not known.
  double train_wall_s = 0;
  int cores = 0;
};

// Random and the Expert: one deterministic evaluation each, no seeds, no training.
bool IsBaseline(const std::string& method);

// ---- Read: the job folder as it is on disk.

// What the comparison takes from one evaluation trace (README "Trace format").
struct TraceFigures {
  double jain = 0;                 // Jain's index of per-SD offloads, mean over episodes
  double boundary_exits = 0;       // step lines whose next_pos lies outside their sub_area
  eval::TrajectoryPlotData first;  // the first episode of the trace
};

// Throws std::runtime_error naming the file and line of what cannot be read, and when the
// trace's SD layout is not `layout` (the figures index SDs by it).
TraceFigures ReadTrace(const std::string& path, const sim::Layout& layout);

// One training cell (a learned method's seed) or a baseline's evaluation.
struct CellFiles {
  int seed = 0;  // 1..K; 0 for a baseline
  // report.json's totals over the UAVs: the mean of each of eval::MetricNames(), and for a
  // baseline also its 95% interval across the evaluation episodes (a learned method's interval is
  // the one across seeds, so its cells' are not read).
  std::map<std::string, double> evaluation;
  std::map<std::string, std::pair<double, double>> evaluation_ci95;
  // metrics.csv's episodes, return and wall_s columns (at least one row); empty for a baseline.
  std::map<std::string, std::vector<double>> metrics;
  TraceFigures trace;  // trace.jsonl
  // learner_summary.json's "floor" (learner/floor_report.h): flop, gemm_gflops, threads,
  // update_s, train_wall_s, floor_s, update_fraction, wall_fraction, cpu_fraction. Empty for a
  // cell trained before runs reported it, or without a summary.
  std::map<std::string, double> floor;
};

struct MethodFiles {
  std::string name;
  std::vector<CellFiles> cells;  // seeds 1..K; a baseline has one
};

struct JobFiles {
  sim::SimParams params;  // of job.config_path, the config every cell ran
  sim::Layout layout;
  std::vector<MethodFiles> methods;  // in job.methods order
};

// DIR/cells/M_s1 .. M_sK of learned method `method`. Each throws std::runtime_error naming a file
// that is missing or cannot be read.
MethodFiles ReadCells(const CompareJob& job, const std::string& method, const sim::Layout& layout);
// DIR/baselines/P of baseline `method`.
MethodFiles ReadBaseline(const CompareJob& job, const std::string& method,
                         const sim::Layout& layout);
// The config, then every method of the job, each by ReadCells or ReadBaseline.
JobFiles ReadJob(const CompareJob& job);

// ---- Aggregate: the statistics, in memory.

// Mean and the interval written beside it: across seeds for a learned method; a baseline's 95%
// interval across its evaluation episodes (it has no seeds). NaN where there is none.
struct Figure {
  double mean = NAN, low = NAN, high = NAN;
  bool across_episodes = false;
};

struct Cell {
  int seed = 0;
  std::map<std::string, double> figures;  // the evaluation's totals and the training figures
  std::vector<double> curve;              // binned training return (empty for a baseline)
};

// A mean training curve over seeds with its 95% t-interval, one point per bin.
struct Curve {
  std::vector<double> x, mean, low, high;
};

struct MethodResult {
  std::string name;
  std::vector<Cell> cells;  // one per seed; a baseline has one
  // Every column of EvaluationColumns() and RunColumns() that has a finite mean: the figure and
  // the per-seed values behind it (a baseline's training columns are left out: it does not
  // learn, and the claims use its evaluation return instead).
  std::map<std::string, Figure> figures;
  std::map<std::string, std::vector<double>> values;
  Curve curve;  // learned methods only
};

// The whole job against its floor: the cells' FLOP over the cells' median GEMM rate times the
// cores, against the job's training wall time. NaN where a figure is not known (a cell without
// floor figures, no wall time or cores from reproduce.sh).
struct JobFloor {
  double flop = 0, gemm_gflops = NAN, floor_s = NAN, train_wall_s = 0, fraction = NAN;
  int cores = 0, cells = 0, cells_without = 0;
};

struct Comparison {
  double budget = 0;  // training episodes per cell
  int bins = 0;       // of every curve: the fewest metrics.csv rows of any cell, at most 100
  std::vector<MethodResult> methods;  // in job.methods order
  // Fig. 3(c): DPPOIL (else the first learned method, else the first method) and its cell of
  // median evaluation return.
  std::size_t shown = 0, shown_cell = 0;
  eval::ClaimOptions options;
  eval::Measurements measured;  // what the claims were judged on (also the sensitivity table's)
  std::vector<eval::ClaimResult> claims;
  std::vector<std::string> learned;  // the learned methods of the job, in its order
  std::vector<std::string> not_run;  // the paper's methods the job left out
  JobFloor floor;
};

// The columns of results.md's two tables and of results.json's figures.
const std::vector<std::string>& EvaluationColumns();
const std::vector<std::string>& RunColumns();

// Throws std::invalid_argument when `files` holds no method (there would be nothing to show).
Comparison Aggregate(const CompareJob& job, const JobFiles& files);

// An earlier job's results.json (what WriteResults wrote) read back into the Comparison the
// claims and the tables need, the claims judged again by today's rules: how docs/paper's tables
// are regenerated when the rules change but the runs' cells are gone. Fills job's seeds, episodes,
// evaluation and (unless set) source_config from the file; `notes` are added by claim id (the
// curves behind C2's bin count are not in results.json). Throws std::runtime_error naming what
// the file lacks.
Comparison ComparisonFromResults(const std::string& results_json,
                                 const std::map<std::string, std::vector<std::string>>& notes,
                                 CompareJob* job);

// ---- Write: figures and text into job.dir.

// fig3a.svg (learning curves), fig3b.svg (mission figures), fig3c.svg (trajectories).
void WriteFigures(const CompareJob& job, const JobFiles& files, const Comparison& comparison);
void WriteClaims(const CompareJob& job, const Comparison& comparison);   // claims.md
void WriteResults(const CompareJob& job, const Comparison& comparison);  // results.md, .json

// Read, Aggregate and every Write, in that order; returns the claims.
std::vector<eval::ClaimResult> Compare(const CompareJob& job);

}  // namespace uavmec::tools
