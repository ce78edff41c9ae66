// Explicit instantiations of every controller for float and double, compiled
// with the strict embedded flags so that every member function is checked.
#include "flexctl/impulse_shaper.hpp"

template class flexctl::ImpulseShaper<float, 8, 1024>;
template class flexctl::ImpulseShaper<double, 8, 1024>;

#include "flexctl/smcpe.hpp"

template class flexctl::Smcpe<float, 1, 1>;
template class flexctl::Smcpe<double, 1, 1>;
template class flexctl::Smcpe<float, 1, 4>;
template class flexctl::Smcpe<double, 1, 4>;
template class flexctl::Smcpe<float, 3, 2>;
template class flexctl::Smcpe<double, 3, 2>;
template class flexctl::Smcpe<double, 2, 3>;

#include "flexctl/time_optimal_trajectory.hpp"

template class flexctl::TimeOptimalTrajectory<float>;
template class flexctl::TimeOptimalTrajectory<double>;

#include "flexctl/cnia.hpp"
#include "flexctl/preisach.hpp"

template class flexctl::Preisach<float, 16, 8>;
template class flexctl::Preisach<double, 16, 8>;
template class flexctl::Preisach<double, 128, 64>;
template class flexctl::Cnia<float>;
template class flexctl::Cnia<double>;
// the member templates, on the model they are written for
template float flexctl::Cnia<float>::step(flexctl::Preisach<float, 16, 8>&, float) noexcept;
template double flexctl::Cnia<double>::step(flexctl::Preisach<double, 16, 8>&, double) noexcept;
template void flexctl::Cnia<float>::run(flexctl::Preisach<float, 16, 8>&, const float*, float*, int) noexcept;
template void flexctl::Cnia<double>::run(flexctl::Preisach<double, 16, 8>&, const double*, double*, int) noexcept;

#include "flexctl/mirror_descent_ism.hpp"

template class flexctl::MirrorDescentIsm<float, 1>;
template class flexctl::MirrorDescentIsm<double, 1>;
template class flexctl::MirrorDescentIsm<float, 3>;
template class flexctl::MirrorDescentIsm<double, 3>;
template class flexctl::MirrorDescentIsm<float, 3, flexctl::LossEps>;
template class flexctl::MirrorDescentIsm<double, 2, flexctl::LossL1>;

#include "flexctl/repetitive_learning_smc.hpp"

template class flexctl::RepetitiveLearningSmc<float, 1, 16, 128>;
template class flexctl::RepetitiveLearningSmc<double, 1, 16, 128>;
template class flexctl::RepetitiveLearningSmc<float, 3, 100, 400>;
template class flexctl::RepetitiveLearningSmc<double, 3, 512, 8192>;

#include "flexctl/state_feedback.hpp"

template class flexctl::StateFeedback<float, 4, 1, 1>;
template class flexctl::StateFeedback<double, 4, 1, 1>;
template class flexctl::StateFeedback<float, 3, 2, 2>;
template class flexctl::StateFeedback<double, 8, 2, 2>;

#include "flexctl/command_table.hpp"

template class flexctl::CommandTable<float, 100, 5>;
template class flexctl::CommandTable<double, 100, 5>;
template class flexctl::CommandTable<double, 1, 1>;
