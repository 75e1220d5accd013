// The in-process simulator on the paper's 20 s scenario, one benchmark per law.
// Counter `real_time_factor` = simulated seconds / wall seconds (goal >= 200).
//   build-<name>/bin/bench_math_core --benchmark_filter=Sim

#include <benchmark/benchmark.h>

#include "common/sim/closed_loop.h"

namespace {

using skyarm::control::Law;

void run_paper_scenario(benchmark::State& state, Law law, int substeps = 4) {
  skyarm::sim::Scenario scenario = skyarm::sim::paper_scenario();
  scenario.plant.substeps = substeps;
  skyarm::sim::ClosedLoop loop(scenario, law);
  double simulated = 0.0;
  for (auto _ : state) {
    loop.reset();
    while (!loop.done()) {
      const skyarm::sim::StepRecord record = loop.step();
      benchmark::DoNotOptimize(record.u.data());
    }
    simulated += scenario.duration;
  }
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["steps_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(loop.num_periods() + 1),
      benchmark::Counter::kIsRate);
}

void BM_SimPaperFtsmc(benchmark::State& state) { run_paper_scenario(state, Law::kFtsmc); }
void BM_SimPaperAftsmc(benchmark::State& state) { run_paper_scenario(state, Law::kAftsmc); }
void BM_SimPaperPtAftsmc(benchmark::State& state) { run_paper_scenario(state, Law::kPtAftsmc); }
/// The same with one RK4 step per period instead of four: the plant's share of the cost.
void BM_SimPaperPtAftsmc1Substep(benchmark::State& state) {
  run_paper_scenario(state, Law::kPtAftsmc, 1);
}

}  // namespace

BENCHMARK(BM_SimPaperFtsmc)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SimPaperAftsmc)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SimPaperPtAftsmc)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SimPaperPtAftsmc1Substep)->Unit(benchmark::kMillisecond)->UseRealTime();
