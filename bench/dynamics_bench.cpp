/// Google Benchmark for the plant model and integrator (registrations only; the
/// bench_math_core executable links benchmark_main).
///
///   build-<name>/bin/bench_math_core --benchmark_filter='BM_Model|BM_Plant'
///
/// Budget: the in-process simulator's 200x real time leaves ~5 us per 1 ms period for
/// 16 true-model evaluations (RK4 x 4 substeps; the measured acceleration shares the first
/// stage's) plus one nominal evaluation (shared by the true disturbance, the observer and the
/// controller), the solves and the control laws.
///
/// CPU time on this shared machine is noisy; instruction counts are repeatable:
///   valgrind --tool=callgrind build-<name>/bin/bench_math_core
///       --benchmark_filter=BM_ModelEvaluate$ --benchmark_min_time=0.01   (one command line)

#include <benchmark/benchmark.h>

#include <random>

#include "common/dynamics/model.h"
#include "common/dynamics/plant.h"

namespace {

using skyarm::dynamics::DynamicsTerms;
using skyarm::dynamics::kDof;
using skyarm::dynamics::MassSolver;
using skyarm::dynamics::MatrixN;
using skyarm::dynamics::Model;
using skyarm::dynamics::ModelParams;
using skyarm::dynamics::Plant;
using skyarm::dynamics::PlantOptions;
using skyarm::dynamics::PlantState;
using skyarm::dynamics::VectorN;

/// A fixed, generic state (no zero angles, so no trig shortcut flatters the figure).
void bench_state(VectorN* eta, VectorN* eta_dot) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), rate(-1.0, 1.0);
  for (int i = 0; i < kDof; ++i) {
    (*eta)(i) = angle(rng);
    (*eta_dot)(i) = rate(rng);
  }
}

void BM_ModelEvaluate(benchmark::State& state) {
  const Model model{ModelParams{}};
  VectorN eta, eta_dot;
  bench_state(&eta, &eta_dot);
  DynamicsTerms terms;
  for (auto _ : state) {
    model.evaluate(eta, eta_dot, &terms);
    benchmark::DoNotOptimize(terms);
    eta(4) += 1e-9;  // defeat hoisting without changing the work
  }
}
BENCHMARK(BM_ModelEvaluate);

void BM_ModelMassMatrix(benchmark::State& state) {
  const Model model{ModelParams{}};
  VectorN eta, eta_dot;
  bench_state(&eta, &eta_dot);
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.mass_matrix(eta));
    eta(4) += 1e-9;
  }
}
BENCHMARK(BM_ModelMassMatrix);

void BM_ModelEvaluateAndSolve(benchmark::State& state) {
  const Model model{ModelParams{}};
  VectorN eta, eta_dot;
  bench_state(&eta, &eta_dot);
  const VectorN u = VectorN::Constant(0.3);
  DynamicsTerms terms;
  for (auto _ : state) {
    model.evaluate(eta, eta_dot, &terms);
    benchmark::DoNotOptimize(terms.acceleration(u));
    eta(4) += 1e-9;
  }
}
BENCHMARK(BM_ModelEvaluateAndSolve);

void BM_MassSolverCompute(benchmark::State& state) {
  const Model model{ModelParams{}};
  VectorN eta, eta_dot;
  bench_state(&eta, &eta_dot);
  MatrixN M = model.mass_matrix(eta);
  MassSolver solver;
  for (auto _ : state) {
    solver.compute(M);
    benchmark::DoNotOptimize(solver);
    M(3, 3) += 1e-12;
  }
}
BENCHMARK(BM_MassSolverCompute);

void BM_MassSolverSolve(benchmark::State& state) {
  const Model model{ModelParams{}};
  VectorN eta, eta_dot;
  bench_state(&eta, &eta_dot);
  MassSolver solver;
  solver.compute(model.mass_matrix(eta));
  VectorN b = VectorN::Constant(0.3);
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.solve(b));
    b(0) += 1e-12;
  }
}
BENCHMARK(BM_MassSolverSolve);

void BM_ModelCoriolisMatrix(benchmark::State& state) {
  const Model model{ModelParams{}};
  VectorN eta, eta_dot;
  bench_state(&eta, &eta_dot);
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.coriolis_matrix(eta, eta_dot));
    eta(4) += 1e-9;
  }
}
BENCHMARK(BM_ModelCoriolisMatrix);

/// One 1 ms control period with `substeps` RK4 substeps (4 accelerations each).
void plant_period(benchmark::State& state, int substeps) {
  const Model model{ModelParams{}};
  PlantOptions options;
  options.substeps = substeps;
  Plant plant(model, options, nullptr, nullptr);
  PlantState s;
  bench_state(&s.eta, &s.eta_dot);
  plant.reset(s);
  const VectorN u = model.gravity_vector(s.eta);
  for (auto _ : state) {
    benchmark::DoNotOptimize(plant.step(u, 1e-3));
  }
}
void BM_PlantStep1ms4Substeps(benchmark::State& state) { plant_period(state, 4); }
void BM_PlantStep1ms1Substep(benchmark::State& state) { plant_period(state, 1); }
BENCHMARK(BM_PlantStep1ms4Substeps);
BENCHMARK(BM_PlantStep1ms1Substep);

}  // namespace
