// uavmec_eval: evaluates a policy on whole in-process worlds and writes the report, the trace and
// the trajectory plot.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "config/config.h"
#include "eval/evaluator.h"
#include "eval/plot.h"
#include "eval/report.h"
#include "eval/trace.h"
#include "process/cli.h"
#include "rl/checkpoint_io.h"
#include "rl/learner_core.h"
#include "rl/rollout.h"

namespace {

// The streams its run's learner recorded as contested (learner_summary.json beside the
// checkpoint), comma-separated; "" when none, or when there is no readable summary (a checkpoint
// copied elsewhere says nothing either way).
std::string ContestedWhileTrained(const std::string& checkpoint_path) {
  const auto summary =
      std::filesystem::path(checkpoint_path).parent_path() / "learner_summary.json";
  std::ifstream in(summary);
  if (!in) return "";
  const auto j = nlohmann::json::parse(in, nullptr, false);
  std::string streams;
  if (j.is_discarded() || !j.contains("contested") || !j["contested"].is_array()) return "";
  for (const auto& c : j["contested"]) {
    if (c.contains("stream") && c["stream"].is_string()) {
      streams += (streams.empty() ? "" : ", ") + c["stream"].get<std::string>();
    }
  }
  return streams;
}

int Run(int argc, char** argv) {
  CLI::App app{"uavmec_eval: evaluate a policy on the UAV-assisted MEC scenario"};
  std::string policy = "expert", config_path, checkpoint_path, out_path, trace_path, plot_path;
  std::int64_t episodes = 20;
  std::uint64_t seed = 2026;
  int replicas = 16;
  bool print_config = false;
  app.add_option("--policy", policy, "Policy to evaluate: random or expert")
      ->check(CLI::IsMember({"random", "expert"}))
      ->capture_default_str();
  app.add_option("--checkpoint", checkpoint_path,
                 "Evaluate the learned policy of this checkpoint (deterministic: Gaussian mean, "
                 "Dirichlet mean); its config is used");
  app.add_option("--config", config_path,
                 "Run config (protobuf text format); defaults to docs/model.md's");
  app.add_option("--episodes", episodes, "Episodes to evaluate")
      ->check(CLI::Range(1, 1000000000))
      ->capture_default_str();
  app.add_option("--seed", seed, "Task seed: episode e sees the same tasks under every policy")
      ->capture_default_str();
  app.add_option("--replicas", replicas, "Episodes stepped together (does not change results)")
      ->check(CLI::Range(1, 1000000000))
      ->capture_default_str();
  app.add_option("--out", out_path, "Write the JSON report here");
  app.add_option("--trace", trace_path, "Write the JSON-lines trace of every slot here");
  app.add_option("--plot", plot_path,
                 "Write the trajectory plot (SVG, the paper's Fig. 3(c)) here");
  app.add_flag("--print-config", print_config, "Print the effective config and exit");
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  if (!checkpoint_path.empty() && (app.count("--config") || app.count("--policy"))) {
    throw uavmec::process::ExitError(uavmec::process::kExitError,
                                     "--checkpoint excludes --config and --policy: the checkpoint "
                                     "holds both");
  }

  uavmec::config::RunConfig config;
  uavmec::eval::PolicyFactory make_policy;
  if (!checkpoint_path.empty()) {
    // Every UAV's actor comes out of one restored learner core, which checks the shapes.
    const auto ckpt = uavmec::rl::ReadCheckpointFile(checkpoint_path);
    config = ckpt.config();
    config = uavmec::rl::WithAlgorithm(config, ckpt.algo());
    auto core = std::make_shared<uavmec::rl::LearnerCore>(config, 1);
    core->Restore(ckpt);
    policy = std::string(ckpt.algo()) + " v" + std::to_string(ckpt.version());
    make_policy =
        [core,
         config](const uavmec::sim::SubAreaBatch& sub) -> std::unique_ptr<uavmec::sim::Policy> {
      auto actor = core->NewActor(sub.uav());
      return std::make_unique<uavmec::rl::LearnedPolicy>(std::move(actor));
    };
  } else {
    config = config_path.empty() ? uavmec::config::DefaultConfig()
                                 : uavmec::config::LoadConfigFile(config_path);
  }
  if (print_config) {
    std::cout << uavmec::config::ConfigToText(config);
    return 0;
  }
  const uavmec::sim::SimParams params = uavmec::config::ToSimParams(config);
  if (!make_policy) make_policy = uavmec::eval::HeuristicPolicyFactory(policy, params);

  uavmec::eval::EvalOptions options;
  options.seed = seed;
  options.episodes = episodes;
  options.replicas = replicas;
  std::unique_ptr<uavmec::eval::TraceWriter> trace;
  if (!trace_path.empty()) trace = std::make_unique<uavmec::eval::TraceWriter>(trace_path);
  const auto result = uavmec::eval::Evaluate(config, make_policy, options, trace.get());

  uavmec::eval::ReportMeta meta;
  meta.policy = policy;
  meta.checkpoint = checkpoint_path;
  meta.seed = seed;
  meta.config_hash = uavmec::config::ConfigHash(config);
  if (!checkpoint_path.empty()) meta.contested = ContestedWhileTrained(checkpoint_path);
  std::cout << uavmec::eval::ReportTable(result, meta);
  if (!out_path.empty()) {
    std::ofstream out(out_path);
    out << uavmec::eval::ReportJson(result, meta);
    if (!out) throw std::runtime_error("cannot write report " + out_path);
  }
  if (!plot_path.empty()) {
    uavmec::eval::WriteTrajectoryPlot(plot_path, params, uavmec::sim::Layout::Generate(params),
                                      result, "UAV trajectories, policy " + policy);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_eval", argc, argv, Run);
}
