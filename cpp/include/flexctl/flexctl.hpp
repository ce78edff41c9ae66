// flexctl/flexctl.hpp - every controller of the library, and the one list of them.
//
// Include this for the whole library, or a controller's own header for one. FLEXCTL_CONTROLLERS is the
// registry of the C++ layer: the Python module, its binding declarations, the no-heap and the strict-
// instantiation tests, the bench and the firmware probes all expand it, so a controller added here is
// bound, tested and measured everywhere (CONTRIBUTING.md, "Adding a controller").
#pragma once

#include "flexctl/cnia.hpp"
#include "flexctl/command_table.hpp"
#include "flexctl/impulse_shaper.hpp"
#include "flexctl/mirror_descent_ism.hpp"
#include "flexctl/numeric.hpp"
#include "flexctl/preisach.hpp"
#include "flexctl/repetitive_learning_smc.hpp"
#include "flexctl/smcpe.hpp"
#include "flexctl/state_feedback.hpp"
#include "flexctl/status.hpp"
#include "flexctl/time_optimal_trajectory.hpp"

/// The controllers, one row each: X(stem, Class). The stem names every file of the controller
/// (flexctl/<stem>.hpp, python/bindings/<stem>.cpp, flexctl/reference/<stem>.py, cpp/tests/test_<stem>.cpp,
/// tests/test_<stem>_core.py, tests/test_<stem>_reference.py); Class is its C++ class template in namespace
/// flexctl and its Python class in flexctl._core.
#define FLEXCTL_CONTROLLERS(X)                 \
  X(impulse_shaper, ImpulseShaper)             \
  X(smcpe, Smcpe)                              \
  X(time_optimal_trajectory, TimeOptimalTrajectory) \
  X(mirror_descent_ism, MirrorDescentIsm)      \
  X(repetitive_learning_smc, RepetitiveLearningSmc) \
  X(preisach, Preisach)                        \
  X(cnia, Cnia)                                \
  X(state_feedback, StateFeedback)             \
  X(command_table, CommandTable)
