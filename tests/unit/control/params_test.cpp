// Validation of the observer and controller parameters (docs/algorithm.md §5): every rule throws
// dynamics::ValidationError (a std::invalid_argument) naming the key, the value and the rule;
// parity conditions only warn.

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "common/control/params.h"
#include "common/dynamics/validation_error.h"

namespace skyarm::control {
namespace {

struct Violation {
  std::string name;                                  // test name
  std::function<void(ObserverParams*, ControllerParams*)> mutate;
  std::string expected_message;                      // the whole what() must start with this
};

std::string validation_message(const ObserverParams& o, const ControllerParams& c) {
  try {
    o.validate();
    c.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

class ValidationRule : public ::testing::TestWithParam<Violation> {};

TEST_P(ValidationRule, ViolationThrowsNamingKeyValueAndRule) {
  ObserverParams o;
  ControllerParams c;
  ASSERT_EQ(validation_message(o, c), "") << "defaults (the paper's values) must be valid";
  GetParam().mutate(&o, &c);
  const std::string msg = validation_message(o, c);
  EXPECT_EQ(msg.rfind(GetParam().expected_message, 0), 0u)
      << "got: '" << msg << "', expected prefix: '" << GetParam().expected_message << "'";
}

using O = ObserverParams;
using C = ControllerParams;
const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

INSTANTIATE_TEST_SUITE_P(
    EveryRule, ValidationRule,
    ::testing::Values(
        // Predefined times > 0.
        Violation{"Tc1", [](O* o, C*) { o->Tc1 = 0.0; }, "observer.Tc1 = 0: must be > 0"},
        Violation{"Tc2", [](O*, C* c) { c->Tc2 = -1.0; }, "controller.Tc2 = -1: must be > 0"},
        Violation{"Tc3", [](O*, C* c) { c->Tc3 = -0.5; }, "controller.Tc3 = -0.5: must be > 0"},
        // Exponent ratios.
        Violation{"l_above", [](O* o, C*) { o->p1 = 3.0; o->q1 = 2.0; },
                  "observer.p1/q1 = 1.5: l must be in (0, 1)"},
        Violation{"l_zero", [](O* o, C*) { o->p1 = 0.0; },
                  "observer.p1/q1 = 0: l must be in (0, 1)"},
        Violation{"l_one", [](O* o, C*) { o->p1 = 3.0; },
                  "observer.p1/q1 = 1: l must be in (0, 1)"},
        Violation{"chi", [](O*, C* c) { c->p2 = 4.0; },
                  "controller.p2/q2 = 1.3333333333333333: chi must be in (0, 1)"},
        Violation{"r", [](O*, C* c) { c->m2 = -2.0; },
                  "controller.m2/n2 = -0.6666666666666666: r must be in (0, 1)"},
        Violation{"r0", [](O*, C* c) { c->p = 3.0; },
                  "controller.p/q = 1: r0 must be in (0, 1)"},
        Violation{"r1_low", [](O*, C* c) { c->m = 3.0; },
                  "controller.m/n = 1: r1 must be in (1, 2)"},
        Violation{"r1_high", [](O*, C* c) { c->m = 7.0; },
                  "controller.m/n = 2.3333333333333335: r1 must be in (1, 2)"},
        Violation{"q1_zero", [](O* o, C*) { o->q1 = 0.0; },
                  "observer.p1/q1 = inf: l must be in (0, 1)"},
        // Positive gains.
        Violation{"k", [](O* o, C*) { o->k = 0.0; }, "observer.k = 0: must be > 0"},
        Violation{"mu", [](O* o, C*) { o->mu = -1.0; }, "observer.mu = -1: must be > 0"},
        Violation{"sigma", [](O* o, C*) { o->sigma = 0.0; }, "observer.sigma = 0: must be > 0"},
        Violation{"observer_phi", [](O* o, C*) { o->phi = 0.0; },
                  "observer.phi = 0: must be > 0"},
        Violation{"lambda1", [](O*, C* c) { c->lambda1 = 0.0; },
                  "controller.lambda1 = 0: must be > 0"},
        Violation{"lambda2", [](O*, C* c) { c->lambda2 = -8.0; },
                  "controller.lambda2 = -8: must be > 0"},
        Violation{"c1", [](O*, C* c) { c->c1 = 0.0; }, "controller.c1 = 0: must be > 0"},
        Violation{"c2", [](O*, C* c) { c->c2 = 0.0; }, "controller.c2 = 0: must be > 0"},
        Violation{"c3", [](O*, C* c) { c->c3 = -0.2; }, "controller.c3 = -0.2: must be > 0"},
        Violation{"nu", [](O*, C* c) { c->nu = 0.0; }, "controller.nu = 0: must be > 0"},
        Violation{"controller_phi", [](O*, C* c) { c->phi = -0.1; },
                  "controller.phi = -0.1: must be > 0"},
        Violation{"eps_s", [](O*, C* c) { c->eps_s = 0.0; },
                  "controller.eps_s = 0: must be > 0"},
        Violation{"d", [](O*, C* c) { c->adaptive.d = 0.0; },
                  "controller.adaptive.d = 0: must be > 0"},
        Violation{"k1", [](O*, C* c) { c->adaptive.k1 = -2.0; },
                  "controller.adaptive.k1 = -2: must be > 0"},
        Violation{"k2", [](O*, C* c) { c->adaptive.k2 = 0.0; },
                  "controller.adaptive.k2 = 0: must be > 0"},
        Violation{"epsilon", [](O*, C* c) { c->adaptive.epsilon = 0.0; },
                  "controller.adaptive.epsilon = 0: must be > 0"},
        // 0 < rho_a <= rho0 <= rho_b.
        Violation{"rho_a", [](O*, C* c) { c->adaptive.rho_a = 0.0; },
                  "controller.adaptive.rho_a = 0: must be > 0"},
        Violation{"rho0_above", [](O*, C* c) { c->adaptive.rho0 = 9.0; },
                  "controller.adaptive.rho0 = 9: must satisfy rho_a <= rho0 <= rho_b"},
        Violation{"rho0_below", [](O*, C* c) { c->adaptive.rho0 = 0.25; },
                  "controller.adaptive.rho0 = 0.25: must satisfy rho_a <= rho0 <= rho_b"},
        Violation{"rho_b_below_rho_a", [](O*, C* c) { c->adaptive.rho_b = 0.4; },
                  "controller.adaptive.rho0 = 1: must satisfy rho_a <= rho0 <= rho_b"},
        // Every number finite (one per kind of rule; AllKeysMustBeFinite covers every key).
        Violation{"nan_gain", [](O* o, C*) { o->mu = kNan; }, "observer.mu = nan: must be finite"},
        Violation{"inf_time", [](O*, C* c) { c->Tc2 = kInf; },
                  "controller.Tc2 = inf: must be finite"},
        Violation{"nan_exponent", [](O*, C* c) { c->n2 = kNan; },
                  "controller.n2 = nan: must be finite"},
        Violation{"inf_rho_b", [](O*, C* c) { c->adaptive.rho_b = kInf; },
                  "controller.adaptive.rho_b = inf: must be finite"}),
    [](const ::testing::TestParamInfo<Violation>& info) { return info.param.name; });

TEST(Validation, BoundaryValuesRhoAEqualsRho0EqualsRhoBAreValid) {
  ControllerParams c;
  c.adaptive.rho_a = c.adaptive.rho0 = c.adaptive.rho_b = 2.0;
  EXPECT_NO_THROW(c.validate());
}

TEST(Validation, AllKeysMustBeFinite) {
  using Field = double*;
  ObserverParams o;
  ControllerParams c;
  const std::pair<std::string, Field> keys[] = {
      {"observer.Tc1", &o.Tc1},   {"observer.p1", &o.p1},       {"observer.q1", &o.q1},
      {"observer.mu", &o.mu},     {"observer.sigma", &o.sigma}, {"observer.k", &o.k},
      {"observer.phi", &o.phi},   {"controller.lambda1", &c.lambda1},
      {"controller.lambda2", &c.lambda2}, {"controller.m", &c.m}, {"controller.n", &c.n},
      {"controller.p", &c.p},     {"controller.q", &c.q},       {"controller.c1", &c.c1},
      {"controller.c2", &c.c2},   {"controller.c3", &c.c3},     {"controller.Tc2", &c.Tc2},
      {"controller.Tc3", &c.Tc3}, {"controller.m2", &c.m2},     {"controller.n2", &c.n2},
      {"controller.p2", &c.p2},   {"controller.q2", &c.q2},     {"controller.nu", &c.nu},
      {"controller.phi", &c.phi}, {"controller.eps_s", &c.eps_s},
      {"controller.adaptive.rho0", &c.adaptive.rho0},
      {"controller.adaptive.rho_a", &c.adaptive.rho_a},
      {"controller.adaptive.rho_b", &c.adaptive.rho_b},
      {"controller.adaptive.d", &c.adaptive.d}, {"controller.adaptive.k1", &c.adaptive.k1},
      {"controller.adaptive.k2", &c.adaptive.k2},
      {"controller.adaptive.epsilon", &c.adaptive.epsilon}};
  for (const double bad : {kNan, kInf, -kInf}) {
    for (const auto& [key, field] : keys) {
      const double saved = *field;
      *field = bad;
      const std::string msg = validation_message(o, c);
      *field = saved;
      const std::string expected = key + " = " + (std::isnan(bad) ? "nan" : bad > 0 ? "inf" : "-inf") +
                                   ": must be finite";
      EXPECT_EQ(msg, expected) << key;
    }
  }
}

TEST(Validation, PrefixNamesTheYamlSection) {
  ObserverParams o;
  o.Tc1 = -3.0;
  try {
    o.validate("scenario.observer");
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "scenario.observer.Tc1 = -3: must be > 0");
  }
}

// The key, the value and the rule are fields (a reader reports the key without parsing the text).
TEST(Validation, TheErrorCarriesKeyValueAndRule) {
  ControllerParams c;
  c.adaptive.rho0 = 100.0;
  try {
    c.validate();
    FAIL() << "expected a throw";
  } catch (const dynamics::ValidationError& e) {
    EXPECT_EQ(e.key(), "controller.adaptive.rho0");
    EXPECT_EQ(e.value(), "100");
    EXPECT_EQ(e.rule(), "must satisfy rho_a <= rho0 <= rho_b (rho_a = 0.5, rho_b = 5)");
    EXPECT_EQ(e.label(), "");
    EXPECT_STREQ(e.what(), "controller.adaptive.rho0 = 100: must satisfy rho_a <= rho0 <= rho_b (rho_a = 0.5, rho_b = 5)");
  }
  ObserverParams o;
  o.q1 = 0.0;
  try {
    o.validate();
    FAIL() << "expected a throw";
  } catch (const dynamics::ValidationError& e) {
    EXPECT_EQ(e.key(), "observer.p1/q1");  // a ratio: under the pair of keys
    EXPECT_EQ(e.value(), "inf");
    EXPECT_EQ(e.rule(), "l must be in (0, 1)");
  }
}

TEST(Warnings, ThePapersParametersProduceNone) {
  EXPECT_TRUE(ObserverParams{}.warnings().empty());
  EXPECT_TRUE(ObserverParams{}.warnings("observer", 1.9).empty());
  EXPECT_TRUE(ControllerParams{}.warnings().empty());
}

TEST(Warnings, EveryParityViolationIsReportedAndDoesNotThrow) {
  ObserverParams o;
  o.p1 = 1.0;  // must be even
  o.q1 = 2.0;  // must be odd (l = 0.5 valid)
  EXPECT_NO_THROW(o.validate());
  const auto ow = o.warnings();
  ASSERT_EQ(ow.size(), 2u);
  EXPECT_NE(ow[0].find("observer.p1 = 1: the paper requires an even integer"), std::string::npos);
  EXPECT_NE(ow[1].find("observer.q1 = 2: the paper requires an odd integer"), std::string::npos);

  const std::pair<std::string, std::function<void(ControllerParams*)>> cases[] = {
      {"controller.m = 6: the paper requires an odd", [](ControllerParams* c) { c->m = 6.0; c->n = 4.0; }},
      {"controller.n = 4: the paper requires an odd", [](ControllerParams* c) { c->m = 5.0; c->n = 4.0; }},
      {"controller.p = 2: the paper requires an odd", [](ControllerParams* c) { c->p = 2.0; }},
      {"controller.q = 4: the paper requires an odd", [](ControllerParams* c) { c->q = 4.0; }},
      {"controller.m2 = 1: the paper requires an even", [](ControllerParams* c) { c->m2 = 1.0; }},
      {"controller.n2 = 4: the paper requires an odd", [](ControllerParams* c) { c->n2 = 4.0; }},
      {"controller.p2 = 1: the paper requires an even", [](ControllerParams* c) { c->p2 = 1.0; }},
      {"controller.q2 = 2.5: the paper requires an odd", [](ControllerParams* c) { c->q2 = 2.5; }},
  };
  for (const auto& [expected, mutate] : cases) {
    ControllerParams c;
    mutate(&c);
    EXPECT_NO_THROW(c.validate()) << expected;
    bool found = false;
    for (const auto& w : c.warnings()) found = found || w.rfind(expected, 0) == 0;
    EXPECT_TRUE(found) << expected;
  }
}

TEST(Warnings, SigmaBelowTheKnownDisturbanceRateBound) {
  ObserverParams o;  // sigma = 2
  const auto w = o.warnings("observer", 2.5);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].rfind("observer.sigma = 2: below the disturbance-rate bound", 0), 0u) << w[0];
  EXPECT_TRUE(o.warnings("observer", 2.0).empty());   // sigma >= bound: fine
  EXPECT_TRUE(o.warnings("observer", -1.0).empty());  // bound unknown
}

}  // namespace
}  // namespace skyarm::control
