// flexctl/status.hpp - the status every configure()/validate() returns.
//
// One enum for the whole library so firmware can log a single byte. Each
// value names the Config field at fault (parameter()) so the Python bindings
// can raise a ValueError that names the parameter.
#pragma once

#include <cstdint>

namespace flexctl {

/// Result of validate()/configure(). Ok is zero; everything else rejects the
/// configuration and leaves the controller's previous configuration in place.
enum class Status : std::uint8_t {
  Ok = 0,                 ///< accepted
  InvalidDt,              ///< dt not finite or <= 0
  InvalidCount,           ///< number of impulses < 1 or > the compile-time maximum
  InvalidAmplitudes,      ///< an amplitude is not finite, or they do not sum to a finite non-zero value
  InvalidTimes,           ///< a time is negative, not finite, or the times are not ascending
  TooLong,                ///< the longest delay does not fit the compile-time ring buffer
  InvalidLimits,          ///< limits not ordered (min >= max) or NaN; actuator limits must also be finite
  InvalidSurface,         ///< sliding-surface polynomial not Hurwitz, or not finite
  InvalidGainP,           ///< linear reaching gain P negative or not finite
  InvalidGain,            ///< switching gain k negative or not finite
  InvalidBoundaryLayer,   ///< boundary-layer width <= 0 or not finite
  SingularInputMatrix,    ///< nominal input matrix not invertible (or not finite)
  InvalidTrajectory,      ///< trajectory distance / inertia / limit out of range
  NotConfigured,          ///< reset()/step() before a successful configure()
  InvalidDistance,        ///< trajectory distance not finite
  InvalidInertia,         ///< trajectory inertia not finite or <= 0
  InvalidInputBound,      ///< actuator bound u_max not finite or <= 0
  InvalidGamma,           ///< inertia scaling gamma not finite or < 0
  InvalidJerk,            ///< jerk limit not finite or < 0 (0 = no limit)
};

/// Short human-readable description of a status (static storage, never null).
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::InvalidDt: return "sample period must be finite and > 0";
    case Status::InvalidCount: return "number of impulses out of range";
    case Status::InvalidAmplitudes: return "amplitudes must be finite and sum to a finite non-zero value";
    case Status::InvalidTimes: return "times must be finite, >= 0 and ascending";
    case Status::TooLong: return "longest delay exceeds the delay-line capacity";
    case Status::InvalidLimits: return "limits must be finite-ordered: min < max";
    case Status::InvalidSurface: return "sliding-surface polynomial must be finite and Hurwitz";
    case Status::InvalidGainP: return "P must be finite and >= 0";
    case Status::InvalidGain: return "k must be finite and >= 0";
    case Status::InvalidBoundaryLayer: return "boundary layer must be finite and > 0";
    case Status::SingularInputMatrix: return "input matrix must be finite and invertible";
    case Status::InvalidTrajectory: return "trajectory parameters out of range";
    case Status::NotConfigured: return "not configured";
    case Status::InvalidDistance: return "distance must be finite";
    case Status::InvalidInertia: return "inertia must be finite and > 0";
    case Status::InvalidInputBound: return "u_max must be finite and > 0";
    case Status::InvalidGamma: return "gamma must be finite and >= 0";
    case Status::InvalidJerk: return "jerk limit must be finite and > 0 (0 = none)";
  }
  return "unknown status";
}

/// Name of the configuration parameter a status refers to ("" for Ok).
constexpr const char* parameter(Status s) noexcept {
  switch (s) {
    case Status::Ok: return "";
    case Status::InvalidDt: return "dt";
    case Status::InvalidCount: return "amplitudes";
    case Status::InvalidAmplitudes: return "amplitudes";
    case Status::InvalidTimes: return "times";
    case Status::TooLong: return "times";
    case Status::InvalidLimits: return "limits";
    case Status::InvalidSurface: return "surface";
    case Status::InvalidGainP: return "P";
    case Status::InvalidGain: return "k";
    case Status::InvalidBoundaryLayer: return "eps";
    case Status::SingularInputMatrix: return "B";
    case Status::InvalidTrajectory: return "trajectory";
    case Status::NotConfigured: return "config";
    case Status::InvalidDistance: return "distance";
    case Status::InvalidInertia: return "inertia";
    case Status::InvalidInputBound: return "u_max";
    case Status::InvalidGamma: return "gamma";
    case Status::InvalidJerk: return "jerk_max";
  }
  return "";
}

}  // namespace flexctl
