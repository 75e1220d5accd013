// Benchmarks of the observer and the control laws (docs/algorithm.md §3-§6): one periodic step
// each. Target: observer step + controller step <= 1% of the 1 ms control period (10 us).
// Each step includes its own evaluation of the nominal model (M0, C0 eta_dot + G0, LLT).

#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "common/control/controllers.h"
#include "common/control/observer.h"

namespace {

using skyarm::control::ControlInputs;
using skyarm::control::ControllerParams;
using skyarm::control::Law;
using skyarm::control::Observer;
using skyarm::control::ObserverMode;
using skyarm::control::ObserverParams;
using skyarm::dynamics::kDof;
using skyarm::dynamics::Model;
using skyarm::dynamics::ModelParams;
using skyarm::dynamics::VectorN;

/// A smooth, non-trivial sequence of states, precomputed so the timed loop only steps.
struct Sample {
  VectorN eta, eta_dot, acc, u;
};
constexpr int kSamples = 1024;

std::vector<Sample> make_samples() {
  std::vector<Sample> samples(kSamples);
  for (int k = 0; k < kSamples; ++k) {
    const double t = 1e-3 * k;
    for (int i = 0; i < kDof; ++i) {
      samples[k].eta[i] = 0.3 * std::sin(t + i);
      samples[k].eta_dot[i] = 0.3 * std::cos(t + i);
      samples[k].acc[i] = -0.3 * std::sin(t + i);
      samples[k].u[i] = std::cos(2.0 * t - i);
    }
  }
  return samples;
}

void observer_step(benchmark::State& state, ObserverMode mode) {
  const Model model{ModelParams{}};
  ObserverParams params;
  params.mode = mode;
  Observer observer(model, params);
  observer.reset(0.0, VectorN::Zero(), VectorN::Zero());
  const std::vector<Sample> samples = make_samples();
  int k = 0;
  for (auto _ : state) {
    const Sample& x = samples[k++ & (kSamples - 1)];
    auto out = observer.step(x.eta, x.eta_dot, x.acc, x.u, 1e-3);
    benchmark::DoNotOptimize(out);
  }
}

void BM_ObserverStepMeasured(benchmark::State& state) {
  observer_step(state, ObserverMode::kMeasuredAcceleration);
}
void BM_ObserverStepDifference(benchmark::State& state) {
  observer_step(state, ObserverMode::kDifferentiation);
}

void controller_step(benchmark::State& state, Law law) {
  const Model model{ModelParams{}};
  auto controller = skyarm::control::make_controller(law, model, ControllerParams{});
  ControlInputs in;
  for (int i = 0; i < kDof; ++i) {
    in.eta_d[i] = 0.5 + 0.1 * i;
    in.eta_dot_d[i] = 0.2;
    in.eta_ddot_d[i] = -0.1;
    in.delta_hat[i] = 0.05 * i;
    in.S[i] = 0.01;
  }
  const std::vector<Sample> samples = make_samples();
  int k = 0;
  for (auto _ : state) {
    const Sample& x = samples[k++ & (kSamples - 1)];
    in.eta = x.eta;
    in.eta_dot = x.eta_dot;
    auto out = controller->step(in, 1e-3);
    benchmark::DoNotOptimize(out);
  }
}

void BM_FtsmcStep(benchmark::State& state) { controller_step(state, Law::kFtsmc); }
void BM_AftsmcStep(benchmark::State& state) { controller_step(state, Law::kAftsmc); }
void BM_PtAftsmcStep(benchmark::State& state) { controller_step(state, Law::kPtAftsmc); }

}  // namespace

BENCHMARK(BM_ObserverStepMeasured);
BENCHMARK(BM_ObserverStepDifference);
BENCHMARK(BM_FtsmcStep);
BENCHMARK(BM_AftsmcStep);
BENCHMARK(BM_PtAftsmcStep);
