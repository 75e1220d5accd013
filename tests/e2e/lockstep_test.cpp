// GIVEN the paper scenario WHEN plant, observer, reference, a PT-AFTSMC controller and the
// logger run as separate processes over Fast DDS in lockstep mode THEN the logger's record of
// the run equals the in-process simulator's trajectory (sim::simulate) to 1e-9 in every
// column of every step over 20 s, and every process exits 0.

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "common/config/scenario_loader.h"
#include "common/sim/closed_loop.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/process_group.h"

namespace skyarm {
namespace {

std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }

/// A domain no other running test holds (tests/common/test_domain.h).
int e2e_domain() { return testing::acquire_test_domain(); }

std::vector<std::vector<double>> read_csv(const std::string& path, std::string* header) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  if (!std::getline(in, *header)) return rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<double> flatten(const sim::StepRecord& r) {
  std::vector<double> v{r.t};
  for (const auto* x : {&r.eta, &r.eta_d, &r.eta_dot, &r.eta_dot_d, &r.delta, &r.delta_hat, &r.S, &r.u}) {
    for (int i = 0; i < dynamics::kDof; ++i) v.push_back((*x)[i]);
  }
  v.push_back(r.rho);
  v.push_back(r.surface_norm);
  v.push_back(r.saturated ? 1.0 : 0.0);
  return v;
}

TEST(LockstepDistributedRun, ReproducesTheInProcessSimulatorTo1e9Over20Seconds) {
  const std::string scenario_path = std::string(SKYARM_SOURCE_DIR) + "/deploy/scenarios/paper.yaml";
  const std::string profiles = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";
  testing::TempDir tmp;
  // The plant waits for all four state readers, so no one joins late.
  const std::string plant_cfg = tmp.path() + "/plant.yaml";
  std::ofstream(plant_cfg) << "plant:\n  min_state_readers: 3\nlockstep:\n  command_timeout: 60\n";
  const std::string exact = tmp.path() + "/exact.csv";
  const std::string domain = std::to_string(e2e_domain());
  const std::vector<std::string> common{"--mode",     "lockstep", "--domain",          domain,
                                        "--profiles", profiles,   "--scenario",        scenario_path,
                                        "--startup-timeout", "60", "--log-level", "info"};
  auto args = [&](const char* name, std::vector<std::string> extra) {
    std::vector<std::string> a{bin(name)};
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };

  testing::ProcessGroup group;
  group.start("logger", args("logger", {"--out", tmp.path() + "/out", "--no-plots", "--exact-csv", exact}),
              tmp.path() + "/logger.log");
  group.start("observer", args("observer", {}), tmp.path() + "/observer.log");
  group.start("reference", args("reference", {}), tmp.path() + "/reference.log");
  group.start("controller", args("controller", {"--law", "pt-aftsmc"}), tmp.path() + "/controller.log");
  group.start("plant", args("plant", {"--config", plant_cfg, "--duration", "20"}), tmp.path() + "/plant.log");

  ASSERT_TRUE(group.wait_all(std::chrono::seconds(600))) << "timed out\n" << group.report();
  for (const auto& p : group.processes()) {
    EXPECT_EQ(p.status, 0) << p.name << " failed\n" << group.report();
  }

  const sim::Scenario scenario = config::load_scenario(scenario_path);
  const sim::RunResult expected = sim::simulate(scenario, control::Law::kPtAftsmc);
  std::string header;
  const auto rows = read_csv(exact, &header);
  ASSERT_EQ(rows.size(), expected.records.size()) << group.report();
  double worst = 0.0;
  std::size_t worst_row = 0, worst_col = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::vector<double> want = flatten(expected.records[k]);
    ASSERT_EQ(rows[k].size(), want.size()) << "row " << k;
    for (std::size_t c = 0; c < want.size(); ++c) {
      const double d = std::abs(rows[k][c] - want[c]);
      if (!(d <= worst)) {  // also catches NaN
        worst = std::isnan(d) ? INFINITY : d;
        worst_row = k;
        worst_col = c;
      }
    }
  }
  std::string column;
  {
    std::stringstream ss(header);
    for (std::size_t c = 0; c <= worst_col && std::getline(ss, column, ',');) ++c;
  }
  EXPECT_LE(worst, 1e-9) << "max |distributed - in-process| = " << worst << " at t = "
                         << expected.records[worst_row].t << " s, column " << column;
  // The logger's regular outputs exist too.
  EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/out/pt-aftsmc.csv"));
  EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/out/summary.json"));
}

}  // namespace
}  // namespace skyarm
