#include "components/controller/compensation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace skyarm::components {

namespace {
const CompensationConfig& checked(const CompensationConfig& c) {
  if (c.substeps < 1 || c.substeps > 100) {
    throw std::invalid_argument("compensation.substeps = " + std::to_string(c.substeps) + ": must be in [1, 100]");
  }
  if (c.max_horizon < 0 || c.max_horizon > 10000) {
    throw std::invalid_argument("compensation.max_horizon = " + std::to_string(c.max_horizon) +
                                ": must be in [0, 10000]");
  }
  if (c.age_window < 1 || c.age_window > 10000) {
    throw std::invalid_argument("compensation.age_window = " + std::to_string(c.age_window) +
                                ": must be in [1, 10000]");
  }
  return c;
}
}  // namespace

ControllerCompensation::ControllerCompensation(const CompensationConfig& config,
                                               const dynamics::Model& nominal, double h)
    : config_(checked(config)),
      h_(h),
      compensator_(nominal, config.substeps),
      history_(static_cast<std::size_t>(config.max_horizon) + 64),
      ages_(static_cast<std::size_t>(config.age_window), 0.0),
      sorted_(static_cast<std::size_t>(config.age_window), 0.0),
      horizon_counts_(static_cast<std::size_t>(config.max_horizon) + 1, 0) {
  if (config_.enabled) {
    spdlog::info("latency compensation on: predict to the time the command acts (horizon from the "
                 "plant's applied_command_age, median of {}, max {} periods, {} RK4 substep(s))",
                 config_.age_window, config_.max_horizon, config_.substeps);
  }
}

ControllerCompensation::~ControllerCompensation() {
  if (config_.enabled) spdlog::info("{}", summary());
}

void ControllerCompensation::clear() {
  history_.clear();
  age_count_ = age_next_ = 0;
  horizon_ = 0;
  pending_ = false;
}

control::ControlInputs ControllerCompensation::inputs(const convert::PlantStateData& state, std::uint64_t k,
                                                      std::uint32_t epoch, double applied_command_age,
                                                      const sim::ReferencePoint& reference,
                                                      double reference_time,
                                                      const convert::EstimateData& estimate) {
  control::ControlInputs in = convert::control_inputs(state, reference, estimate);
  pending_ = false;
  if (!config_.enabled) return in;
  if (!have_epoch_ || epoch != epoch_ || k < last_k_) clear();
  have_epoch_ = true;
  epoch_ = epoch;
  last_k_ = k;

  if (std::isfinite(applied_command_age) && applied_command_age > 0.0) {
    ages_[age_next_] = applied_command_age;
    age_next_ = (age_next_ + 1) % ages_.size();
    age_count_ = std::min(age_count_ + 1, ages_.size());
  }
  if (age_count_ > 0) {
    std::copy(ages_.begin(), ages_.begin() + static_cast<std::ptrdiff_t>(age_count_), sorted_.begin());
    auto mid = sorted_.begin() + static_cast<std::ptrdiff_t>(age_count_ / 2);
    std::nth_element(sorted_.begin(), mid, sorted_.begin() + static_cast<std::ptrdiff_t>(age_count_));
    const long n = std::lround(*mid / h_) - 1;
    horizon_ = static_cast<int>(std::clamp<long>(n, 0, config_.max_horizon));
  }
  ++horizon_counts_[static_cast<std::size_t>(horizon_)];
  ++predictions_;
  pending_ = true;
  pending_k_ = k;
  pending_n_ = horizon_;
  const double t_act = state.t + horizon_ * h_;
  const double reference_dt = std::isfinite(reference_time) ? t_act - reference_time : 0.0;
  return compensator_.compensate(in, history_, static_cast<std::int64_t>(k), horizon_, h_, reference_dt);
}

void ControllerCompensation::record_sent(const dynamics::VectorN& u) {
  if (!config_.enabled || !pending_) return;
  pending_ = false;
  if (!u.allFinite()) return;  // never published either
  history_.record(static_cast<std::int64_t>(pending_k_) + pending_n_, u);
  pending_ = false;
}

std::string ControllerCompensation::summary() const {
  if (!config_.enabled) return "latency compensation off";
  auto quantile = [&](double q) {
    if (predictions_ == 0) return 0;
    const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(predictions_)));
    std::uint64_t seen = 0;
    for (std::size_t n = 0; n < horizon_counts_.size(); ++n) {
      seen += horizon_counts_[n];
      if (seen >= std::max<std::uint64_t>(target, 1)) return static_cast<int>(n);
    }
    return static_cast<int>(horizon_counts_.size() - 1);
  };
  return "latency compensation on: " + std::to_string(predictions_) + " commands, horizon p50 " +
         std::to_string(quantile(0.5)) + " / p99 " + std::to_string(quantile(0.99)) + " / max " +
         std::to_string(quantile(1.0)) + " periods";
}

}  // namespace skyarm::components
