// export_check.cpp - runs controllers configured from headers written by flexctl.export.cpp (tests/test_export.py).
//
//   export_check <block> <steps>   (inputs on stdin: the step arguments, flattened row-major, as %a / decimal)
//
// Each block is a static instance configured once from its exported config(); the program prints the bits of
// every output (as a double) of every step, one hex word per line, so the test can compare them with _core's
// bit for bit. Exit status 2: the exported Config was rejected; 3: bad arguments or input.
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "x_cnia.hpp"
#include "x_mirror.hpp"
#include "x_preisach.hpp"
#include "x_rlsmc.hpp"
#include "x_shaper.hpp"
#include "x_smcpe.hpp"
#include "x_state_feedback.hpp"
#include "x_state_feedback_clamped.hpp"
#include "x_table.hpp"
#include "x_table_repeat.hpp"
#include "x_trajectory.hpp"

namespace {

bool read(double& v) { return std::scanf("%lf", &v) == 1; }

template <class S>
bool read_scalar(S& s) {
  double v;
  if (!read(v)) return false;
  s = static_cast<S>(v);
  return true;
}

template <class M>  // an Eigen matrix or vector, row-major order of the Python array
bool read_matrix(M& m) {
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j)
      if (!read_scalar(m(i, j))) return false;
  return true;
}

void put(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  std::printf("%016" PRIx64 "\n", b);
}
template <class M>
void put_all(const M& m) {
  for (int i = 0; i < m.size(); ++i) put(static_cast<double>(m(i)));
}

template <class Ctl, class Cfg>
bool configure(Ctl& c, const Cfg& cfg) {
  const flexctl::Result r = c.configure(cfg);
  if (!r.ok()) std::printf("rejected field=%s status=%s\n", flexctl::field_name<Ctl>(r), flexctl::to_string(r.status));
  return r.ok();
}

int shaper(long steps) {
  static x_shaper::Controller c;
  static_assert(x_shaper::kConfig.count == x_shaper::config().count, "kConfig is config()");
  if (!configure(c, x_shaper::kConfig)) return 2;
  if (c.tap_count() != x_shaper::kTapCount) return 4;
  for (int j = 0; j < c.tap_count(); ++j) {  // the taps the header states are the ones this core realised
    if (c.tap_delay(j) != x_shaper::kTapDelays[j]) return 4;
    put(static_cast<double>(c.tap_weight(j)));
  }
  for (long k = 0; k < steps; ++k) {
    x_shaper::Scalar x;
    if (!read_scalar(x)) return 3;
    put(static_cast<double>(c.step(x)));
  }
  return 0;
}

int smcpe(long steps) {
  using C = x_smcpe::Controller;
  static C c;
  if (!configure(c, x_smcpe::config())) return 2;
  static C::Measured x;
  static C::Desired xd;
  for (long k = 0; k < steps; ++k) {
    if (!read_matrix(x) || !read_matrix(xd)) return 3;
    put_all(c.step(x, xd));
  }
  return 0;
}

int trajectory(long steps) {
  static x_trajectory::Controller c;
  if (!configure(c, x_trajectory::kConfig)) return 2;
  for (long k = 0; k < steps; ++k) put_all(c.step());
  return 0;
}

int mirror(long steps) {
  using C = x_mirror::Controller;
  static C c;
  if (!configure(c, x_mirror::kConfig)) return 2;
  static typename C::Vector v[5];
  for (long k = 0; k < steps; ++k) {
    for (auto& a : v)
      if (!read_matrix(a)) return 3;
    put_all(c.step(v[0], v[1], v[2], v[3], v[4]));
  }
  return 0;
}

int rlsmc(long steps) {
  using C = x_rlsmc::Controller;
  static C c;
  if (!configure(c, x_rlsmc::config())) return 2;
  static typename C::Vector e, e_dot;
  for (long k = 0; k < steps; ++k) {
    if (!read_matrix(e) || !read_matrix(e_dot)) return 3;
    put_all(c.step(e, e_dot));
  }
  return 0;
}

int preisach(long steps) {
  static x_preisach::Controller c;
  if (!configure(c, x_preisach::kConfig)) return 2;
  for (long k = 0; k < steps; ++k) {
    x_preisach::Scalar u;
    if (!read_scalar(u)) return 3;
    put(static_cast<double>(c.step(u)));
  }
  return 0;
}

int cnia(long steps) {
  static x_cnia::Model model;
  static x_cnia::Controller c;
  if (!configure(model, x_cnia::kModelConfig) || !configure(c, x_cnia::kConfig)) return 2;
  for (long k = 0; k < steps; ++k) {
    x_cnia::Scalar f;
    if (!read_scalar(f)) return 3;
    put(static_cast<double>(c.step(model, f)));
  }
  return 0;
}

template <class C>  // observer form: y, x_ref, u_ff per step
int run_observer(C& c, const typename C::Config& cfg, long steps) {
  if (!configure(c, cfg)) return 2;
  static typename C::Output y;
  static typename C::State x_ref;
  static typename C::Input u_ff;
  for (long k = 0; k < steps; ++k) {
    if (!read_matrix(y) || !read_matrix(x_ref) || !read_matrix(u_ff)) return 3;
    put_all(c.step(y, x_ref, u_ff));
  }
  return 0;
}
int state_feedback(long steps) {
  static x_state_feedback::Controller c;
  return run_observer(c, x_state_feedback::config(), steps);
}
int state_feedback_clamped(long steps) {
  static x_state_feedback_clamped::Controller c;
  return run_observer(c, x_state_feedback_clamped::config(), steps);
}

template <class C>
int play(C& c, const typename C::Config& cfg, long steps) {
  if (!configure(c, cfg)) return 2;
  for (long k = 0; k < steps; ++k) put_all(c.step());
  return 0;
}
int table(long steps) {
  static x_table::Controller c;
  static_assert(x_table::kConfig.rows == 300 && x_table::Controller::width() == 5, "MaxRows x Width = the table");
  return play(c, x_table::kConfig, steps);
}
int table_repeat(long steps) {
  static x_table_repeat::Controller c;
  static_assert(x_table_repeat::kConfig.end == flexctl::End::Repeat, "the enum is exported");
  return play(c, x_table_repeat::kConfig, steps);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) return 3;
  const long steps = std::strtol(argv[2], nullptr, 10);
  struct Block {
    const char* name;
    int (*run)(long);
  };
  static constexpr Block kBlocks[] = {{"shaper", shaper},   {"smcpe", smcpe},       {"trajectory", trajectory},
                                      {"mirror", mirror},   {"rlsmc", rlsmc},       {"preisach", preisach},
                                      {"cnia", cnia},       {"state_feedback", state_feedback},
                                      {"state_feedback_clamped", state_feedback_clamped},
                                      {"table", table},     {"table_repeat", table_repeat}};
  for (const Block& b : kBlocks)
    if (std::strcmp(argv[1], b.name) == 0) {
      const int rc = b.run(steps);
      std::fflush(stdout);
      return rc;
    }
  return 3;
}
