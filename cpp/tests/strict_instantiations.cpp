// Explicit instantiations of every controller of the registry (FLEXCTL_CONTROLLERS) for float and double,
// compiled with the strict embedded flags so that every member function is checked. A row of the registry
// without its STRICT_<stem> list below does not compile.
#include "flexctl/flexctl.hpp"

// STRICT_<stem>(S): the instantiations of the controller for Scalar S.
#define STRICT_impulse_shaper(S) template class flexctl::ImpulseShaper<S, 8, 1024>;
#define STRICT_smcpe(S)                  \
  template class flexctl::Smcpe<S, 1, 1>; \
  template class flexctl::Smcpe<S, 1, 4>; \
  template class flexctl::Smcpe<S, 3, 2>; \
  template class flexctl::Smcpe<S, 2, 3>;
#define STRICT_time_optimal_trajectory(S) template class flexctl::TimeOptimalTrajectory<S>;
#define STRICT_mirror_descent_ism(S)                                \
  template class flexctl::MirrorDescentIsm<S, 1>;                   \
  template class flexctl::MirrorDescentIsm<S, 3>;                   \
  template class flexctl::MirrorDescentIsm<S, 3, flexctl::LossEps>; \
  template class flexctl::MirrorDescentIsm<S, 2, flexctl::LossL1>;
#define STRICT_repetitive_learning_smc(S)                         \
  template class flexctl::RepetitiveLearningSmc<S, 1, 16, 128>;   \
  template class flexctl::RepetitiveLearningSmc<S, 3, 100, 400>;  \
  template class flexctl::RepetitiveLearningSmc<S, 3, 512, 8192>;
#define STRICT_preisach(S)                       \
  template class flexctl::Preisach<S, 16, 8>;    \
  template class flexctl::Preisach<S, 128, 64>;
// the member templates, on the model they are written for
#define STRICT_cnia(S)                                                                     \
  template class flexctl::Cnia<S>;                                                         \
  template S flexctl::Cnia<S>::step(flexctl::Preisach<S, 16, 8>&, S) noexcept;             \
  template void flexctl::Cnia<S>::run(flexctl::Preisach<S, 16, 8>&, const S*, S*, int) noexcept;
#define STRICT_state_feedback(S)                     \
  template class flexctl::StateFeedback<S, 4, 1, 1>; \
  template class flexctl::StateFeedback<S, 3, 2, 2>; \
  template class flexctl::StateFeedback<S, 8, 2, 2>;
#define STRICT_command_table(S)                    \
  template class flexctl::CommandTable<S, 100, 5>; \
  template class flexctl::CommandTable<S, 1, 1>;

#define STRICT_ROW(stem, Class) STRICT_##stem(float) STRICT_##stem(double)
FLEXCTL_CONTROLLERS(STRICT_ROW)
