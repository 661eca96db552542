#pragma once
/// Lossless JSON of what a shard of the multi-start ground truth computes and of the options
/// that determine it (`lyapac gap --shard i/M`, `lyapac gap-merge`; reports/gap_merge.h writes
/// and reads the files). Every double of a solve is a C99 hex float ("%a"), so that a merge
/// reads back the bits the shard computed and concludes exactly what the unsharded run does.

#include <nlohmann/json.hpp>
#include <string>

#include "verify/multi_start.h"
#include "verify/optimality_gap.h"

namespace lyapac::verify {

/// A double as a C99 hex float ("%a", e.g. "0x1.8p+1"): exact for every finite value, signed
/// zero and subnormals included; "inf", "-inf", "nan", "-nan" for the others.
std::string HexDouble(double v);
/// Inverse of HexDouble (any full strtod spelling). Throws std::invalid_argument "<field>:
/// expected a hex float, got '<text>'".
double DoubleFromHex(const std::string& text, const std::string& field);

/// A solved start: index, outcome (name, status, converged, cost, start_cost, iterations,
/// solve_time_s, failure) and the summary's backend, status, message, cost, iterations,
/// solve_time_s, constraint_violation, kkt_residual, reduced_gradient and solution (q, u; one
/// string of six hex floats per step). Not stored: the co-states, multipliers and log, which
/// nothing the gap concludes reads.
nlohmann::json ToJson(const SolvedStart& s);
/// Inverse of ToJson (the clustering index `optimum` is −1). Throws std::invalid_argument
/// naming the field that is missing or malformed.
SolvedStart SolvedStartFromJson(const nlohmann::json& j);

/// Every field of GapOptions that determines the result (all but multi_start.threads, which
/// does not): horizon, controllers, bounds, initial guess, multi-start options, seed, backend,
/// the Ipopt and Riccati options, the checks. Doubles as JSON numbers (nlohmann writes the
/// shortest spelling that reads back to the same double).
nlohmann::json ToJson(const GapOptions& o);
/// Inverse of ToJson (multi_start.threads left at its default). Throws std::invalid_argument
/// naming the field that is missing or malformed.
GapOptions GapOptionsFromJson(const nlohmann::json& j);

}  // namespace lyapac::verify
