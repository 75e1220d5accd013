// "Constant model, mutable workspace": the periodic steps of the observer and of every control
// law do not allocate (docs/architecture.md, "Layers of `common/`"). Counted by replacing global operator new in
// this test binary only.

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "common/control/controllers.h"
#include "common/control/observer.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace skyarm::control {
namespace {

using dynamics::kDof;
using dynamics::Model;
using dynamics::ModelParams;

TEST(NoAllocation, ObserverStepInBothModes) {
  const Model model{ModelParams{}};
  for (const ObserverMode mode : {ObserverMode::kMeasuredAcceleration, ObserverMode::kDifferentiation}) {
    ObserverParams p;
    p.mode = mode;
    Observer observer(model, p);
    observer.reset(0.0, VectorN::Zero(), VectorN::Constant(1.0));
    VectorN eta = VectorN::Constant(0.1), eta_dot = VectorN::Constant(0.2);
    const VectorN acc = VectorN::Constant(-0.3), u = VectorN::Constant(1.0);
    const long before = g_allocations.load();
    double sink = 0.0;
    for (int k = 0; k < 100; ++k) {
      eta[0] += 1e-3;
      const ObserverOutput out = observer.step(eta, eta_dot, acc, u, 1e-3);
      sink += out.S[0] + out.delta_hat[1];
    }
    EXPECT_EQ(g_allocations.load() - before, 0);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(NoAllocation, EveryControllerStep) {
  const Model model{ModelParams{}};
  for (const Law law : {Law::kFtsmc, Law::kAftsmc, Law::kPtAftsmc}) {
    auto controller = make_controller(law, model, ControllerParams{});
    ControlInputs in;
    in.eta_d = VectorN::LinSpaced(-1.0, 1.0);
    in.eta[3] = 1e-4;  // one coordinate inside the continuation radius
    const long before = g_allocations.load();
    double sink = 0.0;
    for (int k = 0; k < 100; ++k) {
      in.eta[0] += 1e-3;
      sink += controller->step(in, 1e-3).u[0];
    }
    controller->reset(1.0);
    EXPECT_EQ(g_allocations.load() - before, 0) << to_string(law);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
}  // namespace skyarm::control
