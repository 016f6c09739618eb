// uavmec_monitor: watch a uavmec run over DDS, as any other participant of its domain.
//   uavmec_monitor list   [--run R] [--domain D] [--wait S] [--json]   who is there, and how
//   uavmec_monitor status [--run R] [--domain D] [--plain]      a live table, once a second
//   uavmec_monitor echo TOPIC [--run R] [--domain D] [--json]   samples as JSON
// It only reads (docs/operations.md, "Watching a run"); its readers of the bulky topics are
// best-effort, so a slow monitor never holds a run back.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "base/clock.h"
#include "monitor/discovery.h"
#include "monitor/sample_json.h"
#include "monitor/status_board.h"
#include "monitor/take.h"
#include "process/cli.h"
#include "transport/endpoint.h"
#include "transport/run_member.h"

namespace {

namespace monitor = uavmec::monitor;
namespace transport = uavmec::transport;
namespace process = uavmec::process;

struct Options {
  std::string run, topic;
  int domain = 0;
  double wait_s = 2, duration_s = 0, interval_s = 1;
  bool plain = false, json = false;
  long long count = 0;
};

std::unique_ptr<transport::Subscriber> SubscriberFor(const transport::Participant& p,
                                                     const std::string& run) {
  if (run.empty()) return std::make_unique<transport::Subscriber>(p, transport::AllRuns{});
  // The run's own partition and its stream partitions (a world's UavState, a UAV's weights).
  return std::make_unique<transport::Subscriber>(p, transport::RunAndStreams{run});
}

int List(const Options& o) {
  const transport::Participant participant(o.domain);
  const auto all = monitor::Discover(participant.handle(), o.wait_s);
  const auto shown = monitor::OfRun(all, o.run);
  const auto mismatches = monitor::FindMismatches(all);
  std::cout << (o.json ? monitor::ListingJson(shown, mismatches)
                       : monitor::FormatListing(shown, mismatches));
  return process::kExitOk;
}

// An invalid sample whose instance is no longer alive means its writer lost liveliness (killed,
// or cut off past the lease).
template <typename T, typename OnSample, typename OnGone>
void TakeWithStates(dds_entity_t reader, OnSample&& on_sample, OnGone&& on_gone) {
  monitor::TakeEach<T>(reader, [&](const T* sample, const dds_sample_info_t& info) {
    if (sample) on_sample(*sample, info);
    if (info.instance_state != DDS_IST_ALIVE) on_gone(info.instance_handle);
  });
}

// Takes what arrived on one status topic: which process each instance is, its sample on the
// board, and LOST once the instance is no longer alive.
template <typename T>
void TakeStatus(const transport::Reader<T>& reader,
                void (monitor::StatusBoard::*on_sample)(const T&, double),
                monitor::StatusBoard& board,
                std::map<dds_instance_handle_t, std::string>& process_of) {
  TakeWithStates<T>(
      reader.handle(),
      [&](const T& s, const dds_sample_info_t& info) {
        process_of[info.instance_handle] = s.process_id;
        (board.*on_sample)(s, uavmec::MonotonicS());
      },
      [&](dds_instance_handle_t h) {
        const auto it = process_of.find(h);
        if (it != process_of.end()) board.OnLost(it->second);
      });
}

int Status(const Options& o) {
  const transport::Participant participant(o.domain);
  const auto subscriber = SubscriberFor(participant, o.run);
  transport::Reader<uavmec_LearnerStatus> learners(*subscriber);
  transport::Reader<uavmec_WorkerStatus> workers(*subscriber);
  transport::Reader<uavmec_ExpertStatus> experts(*subscriber);
  monitor::StatusBoard board;
  std::map<dds_instance_handle_t, std::string> process_of;
  const bool tty = !o.plain && isatty(STDOUT_FILENO);
  const double start = uavmec::MonotonicS();
  double next_render = start;
  while (o.duration_s <= 0 || uavmec::MonotonicS() - start < o.duration_s) {
    process::ThrowIfStopped();
    TakeStatus(learners, &monitor::StatusBoard::OnLearner, board, process_of);
    TakeStatus(workers, &monitor::StatusBoard::OnWorker, board, process_of);
    TakeStatus(experts, &monitor::StatusBoard::OnExpert, board, process_of);
    const double now = uavmec::MonotonicS();
    if (now >= next_render) {
      const std::string table = board.Render(now);
      if (tty) {
        std::cout << "\x1b[H\x1b[2J";  // home and clear: the table redraws in place
      } else {
        std::printf("--- %.1f s\n", now - start);
      }
      std::cout << (o.run.empty() ? "all runs" : "run " + o.run) << ", domain " << o.domain << "\n"
                << table << std::flush;
      next_render = now + o.interval_s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return process::kExitOk;
}

// The QoS an echo reader uses: the topic's own for RunInfo, the weights and the status topics
// (late joiners get RunInfo and the latest weights; keep-last readers never push back), and
// best-effort keep-last for the bulky streams, so the monitor cannot slow the run.
template <typename T>
transport::Qos EchoQos(bool bulky) {
  if (!bulky) return transport::TopicTraits<T>::ReaderQos();
  transport::Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 4);
  return q;
}

template <typename T, typename ToJsonFn>
int Echo(const Options& o, bool bulky, ToJsonFn&& to_json) {
  const transport::Participant participant(o.domain);
  const auto subscriber = SubscriberFor(participant, o.run);
  transport::Reader<T> reader(*subscriber, EchoQos<T>(bulky));
  const double start = uavmec::MonotonicS();
  long long printed = 0;
  while ((o.duration_s <= 0 || uavmec::MonotonicS() - start < o.duration_s) &&
         (o.count <= 0 || printed < o.count)) {
    process::ThrowIfStopped();
    reader.WaitForData(DDS_MSECS(200));
    reader.Take([&](const T& s, const dds_sample_info_t&) {
      if (o.count > 0 && printed >= o.count) return;
      const nlohmann::ordered_json j = to_json(s);
      std::cout << (o.json ? j.dump() : j.dump(2)) << "\n";
      ++printed;
    });
    std::cout << std::flush;
  }
  return process::kExitOk;
}

int EchoTopic(const Options& o) {
  const std::string& t = o.topic;
  auto whole = [](const auto& s) { return monitor::ToJson(s); };
  auto summary = [](const auto& s) { return monitor::Summary(s); };
  if (t == "RunInfo") return Echo<uavmec_RunInfo>(o, false, whole);
  if (t == "LearnerStatus") return Echo<uavmec_LearnerStatus>(o, false, whole);
  if (t == "WorkerStatus") return Echo<uavmec_WorkerStatus>(o, false, whole);
  if (t == "ExpertStatus") return Echo<uavmec_ExpertStatus>(o, false, whole);
  if (t == "PolicyWeights") return Echo<uavmec_PolicyWeights>(o, false, summary);
  if (t == "UavState") return Echo<uavmec_UavState>(o, true, whole);
  if (t == "Trajectory") return Echo<uavmec_Trajectory>(o, true, summary);
  if (t == "ExpertSamples") return Echo<uavmec_ExpertSamples>(o, true, summary);
  throw process::ExitError(process::kExitError, "unknown topic '" + t + "'");
}

int Run(int argc, char** argv) {
  CLI::App app{
      "uavmec_monitor: the participants, status and samples of uavmec runs on a DDS domain "
      "(docs/operations.md, \"Watching a run\")"};
  app.require_subcommand(1);
  Options o;
  std::string log_level = "warn";
  auto common = [&](CLI::App* sub) {
    sub->add_option("--run", o.run, "Only this run (its DDS partition); default: every run");
    sub->add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
    process::AddLogLevelOption(*sub, &log_level);
  };
  CLI::App* list = app.add_subcommand("list",
                                      "Every participant: host, process, pid, role, "
                                      "readers and writers with their QoS; mismatches");
  common(list);
  list->add_option("--wait", o.wait_s, "Seconds of discovery before listing")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  list->add_flag("--json", o.json, "The listing as one JSON object");
  CLI::App* status = app.add_subcommand(
      "status",
      "Live table of the learners, workers and experts, refreshed every --interval seconds");
  common(status);
  status->add_flag("--plain", o.plain,
                   "Print each table below the last (default when stdout "
                   "is not a terminal)");
  status->add_option("--interval", o.interval_s, "Seconds between tables")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  status->add_option("--duration", o.duration_s, "Stop after this many seconds (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  CLI::App* echo = app.add_subcommand("echo", "Print the samples of one topic as JSON");
  common(echo);
  echo->add_option("topic", o.topic,
                   "RunInfo, LearnerStatus, WorkerStatus, ExpertStatus, PolicyWeights, "
                   "Trajectory, ExpertSamples or UavState")
      ->required()
      ->check(CLI::IsMember({"RunInfo", "LearnerStatus", "WorkerStatus", "ExpertStatus",
                             "PolicyWeights", "Trajectory", "ExpertSamples", "UavState"}));
  echo->add_flag("--json", o.json, "One JSON object per line (default: indented)");
  echo->add_option("--count", o.count, "Stop after this many samples (0: no limit)")
      ->check(CLI::Range(0LL, 1000000000LL));
  echo->add_option("--duration", o.duration_s, "Stop after this many seconds (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e9));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  process::SetLogLevel(log_level);
  if (*list) return List(o);
  if (*status) return Status(o);
  return EchoTopic(o);
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_monitor", argc, argv, Run);
}
