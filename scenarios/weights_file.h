#pragma once
/// Reading and writing the trained correction of ac-certified (controller/trained_correction.h),
/// the file `lyapac train` writes and `--weights FILE` (scenario key ac_certified.weights) loads:
///
///     {"format": "lyapac-weights", "version": 1, "controller": "ac-certified",
///      "features": "...", "gate_m": [e_lo, e_hi],
///      "phase": {"rate_rad_s": ω, "offset_rad": φ},
///      "A": [[55 numbers], ... 6 rows],
///      "provenance": {"model", "sample_time_s", "scenario_name", "scenario_hash", "seed",
///                     "git_revision", "optimum_cost", "optimum_horizon_s",
///                     "prior": {"feedback_gain_1_s", "nullspace_sigma_gain",
///                               "prior_speed_fraction"},
///                     "Q", "R", "feedforward", "reference", "settings"},
///      "training": {...}}
///
/// Numbers are written with 17 significant digits, so reading a file gives the same doubles.

#include <string>

#include "controller/spec.h"
#include "controller/trained_correction.h"

namespace lyapac::scenarios {

/// Parses weights JSON text. Throws std::invalid_argument "weights (<source>): <field>: expected
/// X, got Y" naming the field on a malformed file (wrong format or version, A not 6 × 55,
/// non-finite numbers, a bad gate).
controller::TrainedCorrection ParseWeightsJson(const std::string& text, const std::string& source);

/// Reads and parses the file at `path` (source = path). Throws std::invalid_argument when the
/// file cannot be read or is invalid.
controller::TrainedCorrection LoadWeightsFile(const std::string& path);

/// The correction as weights JSON; `training` (JSON object text, may be empty) is stored under
/// "training" as it is.
std::string WeightsToJson(const controller::TrainedCorrection& c, const std::string& training);

/// Throws std::invalid_argument "ac_certified.weights (<source>): trained for …, the run has …"
/// when the weights were trained for another robot model, sample time or reference phase than
/// the run's (their features would not mean what they were fitted to), on top of another prior
/// (ac_certified's feedback gain, null-space gain, speed fraction), or on another problem (cost
/// Q or R, feed-forward rule, reference), naming what differs. The start q(0) may differ.
void CheckWeightsMatch(const controller::TrainedCorrection& c, const controller::RunSpec& run);

/// FNV-1a 64 of text, as 16 hex digits (the provenance's scenario hash).
std::string Fnv1a64Hex(const std::string& text);

}  // namespace lyapac::scenarios
