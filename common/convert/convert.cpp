#include "common/convert/convert.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "common/dynamics/validation_error.h"

namespace skyarm::convert {

namespace {
std::string describe(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
constexpr std::size_t kSourceIdBound = 64;
}  // namespace

void to_msg(const VectorN& v, std::vector<double>* out) {
  out->resize(dynamics::kDof);
  for (int i = 0; i < dynamics::kDof; ++i) (*out)[static_cast<std::size_t>(i)] = v[i];
}

bool from_msg(const std::vector<double>& in, const char* field, VectorN* out, std::string* error) {
  if (in.size() != static_cast<std::size_t>(dynamics::kDof)) {
    *error = std::string(field) + " has " + std::to_string(in.size()) + " entries, expected " +
             std::to_string(dynamics::kDof);
    return false;
  }
  for (int i = 0; i < dynamics::kDof; ++i) {
    const double v = in[static_cast<std::size_t>(i)];
    if (!std::isfinite(v)) {
      *error = std::string(field) + "[" + std::to_string(i) + "] is not finite (" + describe(v) + ")";
      return false;
    }
    (*out)[i] = v;
  }
  return true;
}

bool check_finite(const VectorN& v, const char* field, std::string* error) {
  for (int i = 0; i < dynamics::kDof; ++i) {
    if (!std::isfinite(v[i])) {
      *error = std::string(field) + "[" + std::to_string(i) + "] is not finite (" + describe(v[i]) + ")";
      return false;
    }
  }
  return true;
}

void fill_header(const HeaderFields& f, msg::SampleHeader* h) {
  h->seq(f.seq);
  h->epoch(f.epoch);
  h->sim_time(f.sim_time);
  h->source_id(f.source_id.size() > kSourceIdBound ? f.source_id.substr(0, kSourceIdBound) : f.source_id);
  h->state_seq(f.state_seq);
  h->reference_seq(f.reference_seq);
  h->estimate_seq(f.estimate_seq);
  h->command_seq(f.command_seq);
}

bool check_header(const msg::SampleHeader& h, const char* type, std::string* error) {
  if (!std::isfinite(h.sim_time())) {
    *error = std::string(type) + ".header.sim_time is not finite (" + describe(h.sim_time()) + ")";
    return false;
  }
  if (h.source_id().size() > kSourceIdBound) {
    *error = std::string(type) + ".header.source_id is longer than 64 characters";
    return false;
  }
  return true;
}

void to_msg(const PlantStateData& d, msg::PlantState* m) {
  m->header().sim_time(d.t);
  to_msg(d.eta, &m->eta());
  to_msg(d.eta_dot, &m->eta_dot());
  if (d.has_eta_ddot) {
    to_msg(d.eta_ddot, &m->eta_ddot());
  } else {
    m->eta_ddot().clear();
  }
  to_msg(d.u_applied, &m->u_applied());
}

bool from_msg(const msg::PlantState& m, PlantStateData* d, std::string* error) {
  if (!check_header(m.header(), "PlantState", error)) return false;
  d->t = m.header().sim_time();
  if (!from_msg(m.eta(), "PlantState.eta", &d->eta, error)) return false;
  if (!from_msg(m.eta_dot(), "PlantState.eta_dot", &d->eta_dot, error)) return false;
  d->has_eta_ddot = !m.eta_ddot().empty();
  if (d->has_eta_ddot && !from_msg(m.eta_ddot(), "PlantState.eta_ddot", &d->eta_ddot, error)) {
    return false;
  }
  if (!d->has_eta_ddot) d->eta_ddot.setZero();
  return from_msg(m.u_applied(), "PlantState.u_applied", &d->u_applied, error);
}

void to_msg(double t_start, const sim::Signal& signal, msg::ReferenceSegment* m) {
  m->t_start(t_start);
  to_msg(signal.constant_part(), &m->constant());
  m->terms().clear();
  for (int i = 0; i < dynamics::kDof; ++i) {
    for (const sim::SignalTerm& t : signal.terms()[static_cast<std::size_t>(i)]) {
      msg::ReferenceTerm term;
      term.coordinate(static_cast<std::uint16_t>(i));
      term.amplitude(t.amplitude);
      term.omega(t.omega);
      term.phase(t.phase);
      term.decay(t.decay);
      m->terms().push_back(term);
    }
  }
}

bool from_msg(const msg::ReferenceSegment& m, sim::ReferenceSegment* d, std::string* error) {
  if (!check_header(m.header(), "ReferenceSegment", error)) return false;
  if (!(std::isfinite(m.t_start()) && m.t_start() >= 0.0)) {
    *error = "ReferenceSegment.t_start is " + describe(m.t_start()) + ", expected a finite time >= 0";
    return false;
  }
  VectorN constant;
  if (!from_msg(m.constant(), "ReferenceSegment.constant", &constant, error)) return false;
  sim::Signal::Terms terms;
  for (std::size_t j = 0; j < m.terms().size(); ++j) {
    const msg::ReferenceTerm& t = m.terms()[j];
    if (t.coordinate() >= dynamics::kDof) {
      *error = "ReferenceSegment.terms[" + std::to_string(j) + "].coordinate is " + std::to_string(t.coordinate()) +
               ", expected < " + std::to_string(dynamics::kDof);
      return false;
    }
    terms[t.coordinate()].push_back({t.amplitude(), t.omega(), t.phase(), t.decay()});
  }
  sim::Signal signal(constant, std::move(terms));
  try {
    signal.validate("ReferenceSegment.coordinate");  // the scenario's own rules: finite, decay >= 0
  } catch (const dynamics::ValidationError& e) {
    *error = e.what();
    return false;
  }
  d->t_start = m.t_start();
  d->signal = std::move(signal);
  d->seq = m.header().seq();
  return true;
}

void to_msg(const EstimateData& d, msg::DisturbanceEstimate* m) {
  to_msg(d.delta_hat, &m->delta_hat());
  to_msg(d.S, &m->s());
}

bool from_msg(const msg::DisturbanceEstimate& m, EstimateData* d, std::string* error) {
  return check_header(m.header(), "DisturbanceEstimate", error) &&
         from_msg(m.delta_hat(), "DisturbanceEstimate.delta_hat", &d->delta_hat, error) &&
         from_msg(m.s(), "DisturbanceEstimate.s", &d->S, error);
}

void to_msg(const VectorN& u, msg::ControlCommand* m) { to_msg(u, &m->u()); }

bool from_msg(const msg::ControlCommand& m, VectorN* u, std::string* error) {
  return check_header(m.header(), "ControlCommand", error) &&
         from_msg(m.u(), "ControlCommand.u", u, error);
}

void to_msg(const VectorN& delta, msg::PlantTruth* m) { to_msg(delta, &m->delta()); }

bool from_msg(const msg::PlantTruth& m, VectorN* delta, std::string* error) {
  return check_header(m.header(), "PlantTruth", error) &&
         from_msg(m.delta(), "PlantTruth.delta", delta, error);
}

control::ControlInputs control_inputs(const PlantStateData& state, const sim::ReferencePoint& reference,
                                      const EstimateData& estimate) {
  control::ControlInputs in;
  in.eta = state.eta;
  in.eta_dot = state.eta_dot;
  in.eta_d = reference.eta_d;
  in.eta_dot_d = reference.eta_dot_d;
  in.eta_ddot_d = reference.eta_ddot_d;
  in.delta_hat = estimate.delta_hat;
  in.S = estimate.S;
  return in;
}

}  // namespace skyarm::convert
