// `skyarm sweep`'s pure parts (tools/skyarm/sweep.h): flag validation, the link -> process
// mapping, reading a run's summary.json and monitor report, the CSV/Markdown tables and the
// latency budget.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "tools/skyarm/sweep.h"

namespace skyarm::tools::sweep {
namespace {

std::string error_of(void (*f)()) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SweepFlags, DelaysParseAndRejectWithTheElementNamed) {
  EXPECT_EQ(parse_delays("0,1,2,5,10,20,50,100"), (std::vector<double>{0, 1, 2, 5, 10, 20, 50, 100}));
  EXPECT_EQ(parse_delays("0.5"), (std::vector<double>{0.5}));
  for (const char* bad : {"", "1,,2", "1,2,", "5ms", "abc", "-1", "5,2", "2,2", "nan", "inf", "2000"}) {
    EXPECT_THROW(parse_delays(bad), std::invalid_argument) << bad;
  }
  try {
    parse_delays("0,1,x");
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--delays"), std::string::npos) << m;
    EXPECT_NE(m.find("element 2 'x'"), std::string::npos) << m;
  }
  EXPECT_NE(error_of([] { parse_delays("5,2"); }).find("increasing"), std::string::npos);
}

TEST(SweepFlags, LinkCompensationDuration) {
  EXPECT_EQ(parse_link("roundtrip"), Link::kRoundtrip);
  EXPECT_EQ(netem_processes(Link::kRoundtrip), (std::vector<std::string>{"plant", "controller"}));
  EXPECT_EQ(netem_processes(Link::kState), (std::vector<std::string>{"plant"}));
  EXPECT_EQ(netem_processes(Link::kEstimate), (std::vector<std::string>{"observer"}));
  EXPECT_EQ(netem_processes(Link::kCommand), (std::vector<std::string>{"controller"}));
  EXPECT_NE(error_of([] { parse_link("sensor"); }).find("--link 'sensor'"), std::string::npos);
  EXPECT_EQ(compensation_runs(parse_compensation("both")), (std::vector<bool>{false, true}));
  EXPECT_EQ(compensation_runs(parse_compensation("on")), (std::vector<bool>{true}));
  EXPECT_NE(error_of([] { parse_compensation("yes"); }).find("--compensation"), std::string::npos);
  EXPECT_NO_THROW(check_duration(std::nullopt));
  EXPECT_NO_THROW(check_duration(4.0));
  EXPECT_THROW(check_duration(0.0), std::invalid_argument);
  EXPECT_THROW(check_duration(-1.0), std::invalid_argument);
  EXPECT_EQ(netem_spec(0), "delay=0ms");
  EXPECT_EQ(netem_spec(2.5), "delay=2.5ms");
}

RunRow held_row(double d, bool comp) {
  RunRow r;
  r.delay_ms = d;
  r.compensation = comp;
  r.have_summary = true;
  r.tracking_verdict = "held";
  r.observer_verdict = "held";
  r.monitor_verdict = "held";
  r.residual = 1e-3;
  r.observer_worst = 1e-3;
  return r;
}

TEST(SweepBudget, LargestDelayOfTheHeldPrefix) {
  std::vector<RunRow> rows;
  for (double d : {0.0, 1.0, 2.0, 5.0, 10.0}) rows.push_back(held_row(d, false));
  rows[3].monitor_verdict = "broken";  // 5 ms broke; 10 ms held by luck: not counted
  rows[1].tracking_verdict = "violated";  // the logger's strict band: a column, not the verdict
  for (double d : {0.0, 1.0, 2.0, 5.0, 10.0}) rows.push_back(held_row(d, true));
  EXPECT_EQ(latency_budget_ms(rows, false), 2.0);
  EXPECT_EQ(latency_budget_ms(rows, true), 10.0);
  rows[0].monitor_verdict = "pending";  // not all checked: not held
  EXPECT_EQ(latency_budget_ms(rows, false), std::nullopt);
  rows[0].monitor_verdict = "held";
  rows[1].exit_code = 1;
  EXPECT_EQ(latency_budget_ms(rows, false), 0.0);
  const std::string y = budget_yaml(2.0, 10.0, "roundtrip", "context line");
  EXPECT_NE(y.find("monitor:\n  latency_budget_s: 0.002\n"), std::string::npos) << y;
  EXPECT_NE(y.find("# compensation on: 10 ms"), std::string::npos) << y;
  EXPECT_NE(y.find("# context line"), std::string::npos) << y;
  const std::string none = budget_yaml(std::nullopt, std::nullopt, "state", "");
  EXPECT_EQ(none.find("latency_budget_s:"), std::string::npos) << none;
}

TEST(SweepTables, CsvAndMarkdown) {
  std::vector<RunRow> rows{held_row(0, false), held_row(20, false)};
  rows[0].settling_s = 2.5;
  rows[0].deadline_misses = 3;
  rows[0].monitor_verdict = "held";
  rows[0].loop_p50_ms = 0.5;
  rows[1].residual = INFINITY;
  rows[1].tracking_verdict = "violated";
  rows[1].monitor_verdict = "n/a";  // no monitor: the logger's verdicts decide
  rows[1].note = "diverged, \"really\"";
  const std::string csv = csv_table(rows, "roundtrip");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "link,delay_ms,compensation,exit_code,settling_s,residual_after_tc23,tracking_verdict,"
            "observer_worst_after_tc1,observer_verdict,deadline_misses,monitor_verdict,loop_p50_ms,all_held,note");
  EXPECT_NE(csv.find("\nroundtrip,0,off,0,2.5000,1.000e-03,held,1.000e-03,held,3,held,0.500,yes,\n"), std::string::npos)
      << csv;
  EXPECT_NE(csv.find("\nroundtrip,20,off,0,,inf,violated,1.000e-03,held,,n/a,,no,\"diverged, \"\"really\"\"\"\n"),
            std::string::npos)
      << csv;
  const std::string md = markdown_table(rows, "roundtrip", "ctx");
  EXPECT_NE(md.find("| 0 | off | 2.500 s | 1.000e-03 | held |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 20 | off | not settled | inf | violated |"), std::string::npos) << md;
  EXPECT_NE(md.find("ctx"), std::string::npos);
}

class TempFiles : public ::testing::Test {
 protected:
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("skyarm-sweep-test-" + std::to_string(::getpid()));
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir / name).string();
    std::ofstream(p) << text;
    return p;
  }
};

TEST_F(TempFiles, ReadsSummaryAndMonitorReport) {
  const std::string summary = write("summary.json", R"({"runs": {"pt-aftsmc": {
      "overall": {"tracking_settling_time": 2.29, "final_tracking_error": 1e-7},
      "guarantees": [
        {"name": "observer", "verdict": "held", "worst_after_deadline": 0.0012},
        {"name": "pt-aftsmc", "verdict": "violated", "worst_after_deadline": 0.04}]}}})");
  const std::string report = write("monitor.json", R"({"all_held": false,
      "deadline_misses": {"skyarm/plant/state": {"total": 2, "by_writer": {}},
                          "skyarm/controller/command": {"total": 5, "by_writer": {}}},
      "latency": {"plant_loop": {"count": 3, "p50_ms": 0.8, "p99_ms": 2, "max_ms": 3}},
      "promises": [{"subject": "controller/pt-aftsmc", "verdict": "broken", "cause": "latency"}]})");
  RunRow row;
  read_run_outputs(summary, report, &row);
  EXPECT_TRUE(row.have_summary);
  EXPECT_EQ(row.settling_s, 2.29);
  EXPECT_EQ(row.residual, 0.04);
  EXPECT_EQ(row.tracking_verdict, "violated");
  EXPECT_EQ(row.observer_verdict, "held");
  EXPECT_EQ(row.deadline_misses, 7);
  EXPECT_EQ(row.monitor_verdict, "broken");
  EXPECT_EQ(row.loop_p50_ms, 0.8);
  EXPECT_NE(row.note.find("cause latency"), std::string::npos) << row.note;
  EXPECT_FALSE(row.all_held());

  // Diverged (NaN written as null) and a short run (not evaluated); no monitor report.
  const std::string nan_summary = write("nan.json", R"({"runs": {"pt-aftsmc": {
      "overall": {"tracking_settling_time": null, "final_tracking_error": null},
      "guarantees": [{"name": "observer", "verdict": "not evaluated", "worst_after_deadline": null},
                     {"name": "pt-aftsmc", "verdict": "held", "worst_after_deadline": null}]}}})");
  RunRow diverged;
  read_run_outputs(nan_summary, (dir / "absent.json").string(), &diverged);
  ASSERT_TRUE(diverged.residual.has_value());
  EXPECT_TRUE(std::isinf(*diverged.residual));
  EXPECT_EQ(diverged.tracking_verdict, "violated") << "a NaN 'held' is the metric's NaN comparison, not a hold";
  EXPECT_EQ(diverged.observer_worst, std::nullopt);
  EXPECT_EQ(diverged.monitor_verdict, "n/a");

  RunRow missing;
  read_run_outputs((dir / "none.json").string(), "", &missing);
  EXPECT_FALSE(missing.have_summary);
  EXPECT_NE(missing.note.find("no "), std::string::npos);
  RunRow malformed;
  read_run_outputs(write("bad.json", "{not json"), "", &malformed);
  EXPECT_FALSE(malformed.have_summary);
  EXPECT_FALSE(malformed.note.empty());
}

}  // namespace
}  // namespace skyarm::tools::sweep
