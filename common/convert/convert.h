#pragma once
/// @file
/// Messages <-> Eigen: the only code that knows both the IDL types (idl/skyarm.idl) and the math
/// core's types. Encoding cannot fail. Decoding checks what a network sample may get wrong and
/// returns false with an error string naming the field and the problem instead of throwing:
///
///   - vector sizes: every vector must have exactly dynamics::kDof entries (an optional one,
///     PlantState.eta_ddot, may also be empty = "not measured");
///   - finiteness: no NaN or infinity anywhere the math would read.
///
/// e.g. "ControlCommand.u has 7 entries, expected 8", "PlantState.eta[3] is not finite (nan)".
/// Decoding into preallocated fixed-size Eigen vectors never allocates on success.

#include <cstdint>
#include <string>
#include <vector>

#include "common/control/controllers.h"
#include "common/dynamics/types.h"
#include "common/sim/reference_track.h"
#include "idl/skyarm.h"

namespace skyarm::convert {

using dynamics::VectorN;

// ---- vectors ---------------------------------------------------------------------------

/// Writes the kDof entries of `v` into `out` (resized; reuses capacity).
void to_msg(const VectorN& v, std::vector<double>* out);

/// Reads exactly kDof finite entries. `field` names it in the error ("PlantState.eta").
[[nodiscard]] bool from_msg(const std::vector<double>& in, const char* field, VectorN* out,
                            std::string* error);

/// True if every entry is finite; else the error names the first bad index.
[[nodiscard]] bool check_finite(const VectorN& v, const char* field, std::string* error);

// ---- header ----------------------------------------------------------------------------

/// The identity of a sample: who made it, in which epoch, for which step.
struct HeaderFields {
  std::uint64_t seq = 0;
  std::uint32_t epoch = 0;
  double sim_time = 0.0;
  std::string source_id;
  std::uint64_t state_seq = msg::kNoInput;
  std::uint64_t reference_seq = msg::kNoInput;
  std::uint64_t estimate_seq = msg::kNoInput;
  std::uint64_t command_seq = msg::kNoInput;
};

/// Fills every header field except publish_time_ns (runtime::Writer stamps it at write()).
/// `source_id` longer than the IDL bound (64) is truncated.
void fill_header(const HeaderFields& fields, msg::SampleHeader* header);

/// sim_time finite; source_id within bounds (always true for a deserialized sample).
[[nodiscard]] bool check_header(const msg::SampleHeader& header, const char* type, std::string* error);

// ---- per message -----------------------------------------------------------------------

/// The plant's report at t_k (docs/algorithm.md §6 step 1).
struct PlantStateData {
  double t = 0.0;
  VectorN eta = VectorN::Zero();
  VectorN eta_dot = VectorN::Zero();
  bool has_eta_ddot = false;              ///< the state carries a measured acceleration
  VectorN eta_ddot = VectorN::Zero();
  VectorN u_applied = VectorN::Zero();    ///< u_(k-1), applied over [t_(k-1), t_k]
};
void to_msg(const PlantStateData& d, msg::PlantState* m);
[[nodiscard]] bool from_msg(const msg::PlantState& m, PlantStateData* d, std::string* error);

/// A trajectory segment: t_start and the closed form (constant and terms, coordinate by
/// coordinate in term order). Decoding also checks what sim::Signal requires (every number
/// finite, decay >= 0, t_start >= 0, coordinate < kDof, constant of kDof entries) and allocates
/// (a segment arrives when the plan changes, not every period).
void to_msg(double t_start, const sim::Signal& signal, msg::ReferenceSegment* m);
[[nodiscard]] bool from_msg(const msg::ReferenceSegment& m, sim::ReferenceSegment* d, std::string* error);

struct EstimateData {
  VectorN delta_hat = VectorN::Zero();
  VectorN S = VectorN::Zero();
};
void to_msg(const EstimateData& d, msg::DisturbanceEstimate* m);
[[nodiscard]] bool from_msg(const msg::DisturbanceEstimate& m, EstimateData* d, std::string* error);

/// u only; controller_id and law are strings the plant records.
void to_msg(const VectorN& u, msg::ControlCommand* m);
[[nodiscard]] bool from_msg(const msg::ControlCommand& m, VectorN* u, std::string* error);

void to_msg(const VectorN& delta, msg::PlantTruth* m);
[[nodiscard]] bool from_msg(const msg::PlantTruth& m, VectorN* delta, std::string* error);

/// The controller's inputs assembled from the three decoded samples (docs/algorithm.md §6 step 3).
control::ControlInputs control_inputs(const PlantStateData& state, const sim::ReferencePoint& reference,
                                      const EstimateData& estimate);

}  // namespace skyarm::convert
