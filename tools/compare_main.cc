// uavmec_compare: the comparison of methods that deploy/reproduce.sh runs (tools/compare.h): reads
// every training cell (DIR/cells/M_sS: metrics.csv, report.json, trace.jsonl and the floor
// figures of learner_summary.json) and the baselines (DIR/baselines/P: report.json,
// trace.jsonl), and writes into DIR the figures of the paper's Fig. 3 (fig3a/b/c.svg),
// results.md, results.json and claims.md (the claims C1-C9 of common/eval/claims.h judged across
// seeds).
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "process/cli.h"
#include "rl/checkpoint_io.h"
#include "tools/compare.h"

namespace {

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

int Run(int argc, char** argv) {
  CLI::App app{
      "uavmec_compare: figures, results and the verdict on each of the paper's claims from the "
      "cells of deploy/reproduce.sh"};
  uavmec::tools::CompareJob job;
  std::string methods, checkpoint, from_results;
  std::vector<std::string> notes;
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
  app.add_option("--train-wall-s", job.train_wall_s,
                 "The job's training wall time in seconds, for its floor fraction (reproduce.sh's)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--cores", job.cores, "The machine's cores, for the job's floor fraction")
      ->check(CLI::Range(0, 100000));
  app.add_option("--from-results", from_results,
                 "Judge the claims again from an earlier job's results.json and write "
                 "results.md, results.json and claims.md into --dir (no cells, no figures)");
  app.add_option("--note", notes,
                 "With --from-results: ID=TEXT, a note beside claim ID (repeatable), for what "
                 "results.json does not hold (C2's bin count)");
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  if (!from_results.empty()) {
    if (job.dir.empty()) {
      throw uavmec::process::ExitError(uavmec::process::kExitError,
                                       "--from-results needs --dir (where the tables go)");
    }
    std::map<std::string, std::vector<std::string>> by_claim;
    for (const auto& n : notes) {
      const auto eq = n.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == n.size()) {
        throw uavmec::process::ExitError(uavmec::process::kExitError,
                                         "--note '" + n + "' is not ID=TEXT");
      }
      by_claim[n.substr(0, eq)].push_back(n.substr(eq + 1));
    }
    const auto c = uavmec::tools::ComparisonFromResults(from_results, by_claim, &job);
    uavmec::tools::WriteClaims(job, c);
    uavmec::tools::WriteResults(job, c);
    for (const auto& claim : c.claims) {
      std::printf("%-3s %s\n", claim.id.c_str(), claim.VerdictText().c_str());
    }
    return 0;
  }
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
  if (job.methods.empty()) {
    throw uavmec::process::ExitError(uavmec::process::kExitError, "--methods names no method");
  }
  for (const auto& c : uavmec::tools::Compare(job)) {
    std::printf("%-3s %s\n", c.id.c_str(), c.VerdictText().c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_compare", argc, argv, Run);
}
