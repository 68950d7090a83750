#pragma once
// `pamctl track --rig joint` (track_joint.cpp), called by `pamctl track` (cmd_track.cpp).
#include <cstdint>
#include <string>
#include <vector>

namespace pamctl::tool {

/// What `track` was given, for the joint.
struct JointTrackRequest {
  std::string controller, estimator, reference, out, format;
  double load_n = 0.0;
  bool load_given = false;
  std::uint64_t seed = 1;
  double rate_hz = 100.0;
  double duration_s = 30.0;
  double min_deg = -30.0;
  double max_deg = 30.0;
  double co_contraction_kpa = 150.0;
  /// The single-muscle options given (refused with --rig joint).
  std::vector<std::string> single_muscle_options_given;
};

/// Runs the joint's loop and writes its log; UsageError for options that do not fit.
void run_track_joint(const JointTrackRequest& request);

}  // namespace pamctl::tool
