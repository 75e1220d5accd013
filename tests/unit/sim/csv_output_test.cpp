/// @file
/// The one CSV writer (common/sim/output.h): the header, the stride, the number of
/// significant digits (12 for the figures, 17 for a CSV that reads back every double exactly),
/// and bad arguments.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "common/sim/output.h"

namespace skyarm::sim {
namespace {

std::vector<StepRecord> records(int n) {
  std::vector<StepRecord> out(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    StepRecord& r = out[static_cast<std::size_t>(k)];
    r.t = 0.001 * k;
    r.eta.setConstant(1.0 / 3.0 + k);
    r.eta_d.setZero();
    r.eta_dot.setZero();
    r.eta_dot_d.setZero();
    r.delta.setZero();
    r.delta_hat.setZero();
    r.S.setZero();
    r.u.setConstant(-2.0 / 7.0);
    r.rho = 0.1;
    r.surface_norm = 0.2;
    r.saturated = (k % 2) == 1;
  }
  return out;
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

class CsvOutput : public ::testing::Test {
 protected:
  std::string path = (std::filesystem::temp_directory_path() /
                      ("skyarm_csv_" + std::to_string(::getpid()) + "_" +
                       ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".csv"))
                         .string();
  void TearDown() override { std::filesystem::remove(path); }
};

TEST_F(CsvOutput, TwelveDigitsByDefaultSeventeenRoundTripEveryDoubleExactly) {
  const auto recs = records(3);
  write_csv(path, recs);
  auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], csv_header());
  auto c = cells(lines[1]);
  ASSERT_EQ(c.size(), cells(csv_header()).size());
  EXPECT_EQ(c[1], "0.333333333333");  // 12 significant digits
  EXPECT_EQ(c.back(), "0");
  EXPECT_EQ(cells(lines[2]).back(), "1");  // saturated

  write_csv(path, recs, 1, kExactCsvDigits);
  lines = lines_of(path);
  ASSERT_EQ(lines.size(), 4u);
  c = cells(lines[2]);
  EXPECT_EQ(std::strtod(c[1].c_str(), nullptr), recs[1].eta[0]);  // bit for bit
  EXPECT_EQ(std::strtod(c[1 + 7 * dynamics::kDof].c_str(), nullptr), recs[1].u[0]);
  EXPECT_EQ(std::strtod(c[0].c_str(), nullptr), recs[1].t);
}

TEST_F(CsvOutput, AStrideKeepsEveryNthRecordAndTheLast) {
  write_csv(path, records(10), 4);
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 1u + 4u);  // k = 0, 4, 8 and the last, 9
  EXPECT_EQ(cells(lines[4])[0], "0.009");
}

TEST_F(CsvOutput, BadStrideDigitsOrPathAreErrorsNamingThem) {
  EXPECT_THROW(write_csv(path, records(1), 0), std::invalid_argument);
  EXPECT_THROW(write_csv(path, records(1), 1, 0), std::invalid_argument);
  EXPECT_THROW(write_csv(path, records(1), 1, 18), std::invalid_argument);
  try {
    write_csv("/nonexistent-dir/x.csv", records(1));
    ADD_FAILURE() << "no error for an unwritable path";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skyarm::sim
