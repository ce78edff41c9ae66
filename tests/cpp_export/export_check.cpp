// export_check.cpp - runs controllers configured from headers written by flexctl.export.cpp (tests/test_export.py).
//
//   export_check <block> <steps>   (inputs on stdin: the step arguments, flattened row-major, as %a / decimal)
//
// One block per contract-registry row, written by tests/_export_cases.py into blocks.inc next to the headers: a
// static instance configured once from its exported config() (kConfig when the Config is a literal type; its model
// first, when it has one), then drive()n here. The program prints the bits of every output (as a double) of every
// step, one hex word per line, so the test can compare them with _core's bit for bit. Exit status 2: the exported
// Config was rejected; 3: bad arguments or input; 4: the realised taps differ from the header's.
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <tuple>
#include <type_traits>

#include <Eigen/Core>

#include "flexctl/status.hpp"

namespace {

bool read(double& v) { return std::scanf("%lf", &v) == 1; }

template <class S>
bool read_arg(S& s) {
  double v;
  if (!read(v)) return false;
  s = static_cast<S>(v);
  return true;
}
template <class S, int R, int C>  // an Eigen matrix or vector, row-major order of the Python array
bool read_arg(Eigen::Matrix<S, R, C>& m) {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      if (!read_arg(m(i, j))) return false;
  return true;
}

void put(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  std::printf("%016" PRIx64 "\n", b);
}
template <class M>  // a scalar, or every entry of an Eigen vector
void put_all(const M& m) {
  if constexpr (std::is_arithmetic_v<M>)
    put(static_cast<double>(m));
  else
    for (int i = 0; i < m.size(); ++i) put(static_cast<double>(m(i)));
}

template <class Ctl, class Cfg>
bool configure(Ctl& c, const Cfg& cfg) {
  const flexctl::Result r = c.configure(cfg);
  if (!r.ok()) std::printf("rejected field=%s status=%s\n", flexctl::field_name<Ctl>(r), flexctl::to_string(r.status));
  return r.ok();
}

/// The taps the header states are the ones this core realised; their weights are printed (the first outputs).
template <class Ctl, int N>
bool taps_match(const Ctl& c, int count, const int (&delays)[N]) {
  if (c.tap_count() != count) return false;
  for (int j = 0; j < count; ++j)
    if (c.tap_delay(j) != delays[j]) return false;
  for (int j = 0; j < count; ++j) put(static_cast<double>(c.tap_weight(j)));
  return true;
}

/// A step() argument of shape (R, C) (a vector (R,): C = 1); Arg<0, 0>: a scalar.
template <int R, int C>
struct Arg {};
template <class S, class A>
struct value_of;
template <class S>
struct value_of<S, Arg<0, 0>> {
  using type = S;
};
template <class S, int R, int C>
struct value_of<S, Arg<R, C>> {
  using type = Eigen::Matrix<S, R, C>;
};

/// `steps` steps of c, each on the arguments A... read from stdin (after *model, when c inverts one).
template <class S, class... A, class Ctl, class Model>
int drive(Ctl& c, Model model, long steps) {  // Model: a pointer, or std::nullptr_t
  static std::tuple<typename value_of<S, A>::type...> args;
  for (long k = 0; k < steps; ++k) {
    const bool ok = std::apply([](auto&... a) { return (read_arg(a) && ... && true); }, args);
    if (!ok) return 3;
    std::apply([&](const auto&... a) {
      if constexpr (std::is_same_v<Model, std::nullptr_t>)
        put_all(c.step(a...));
      else
        put_all(c.step(*model, a...));
    }, args);
  }
  return 0;
}

struct Block {
  const char* name;
  int (*run)(long);
};

}  // namespace

#include "blocks.inc"

int main(int argc, char** argv) {
  if (argc != 3) return 3;
  const long steps = std::strtol(argv[2], nullptr, 10);
  for (const Block& b : kBlocks)
    if (std::strcmp(argv[1], b.name) == 0) {
      const int rc = b.run(steps);
      std::fflush(stdout);
      return rc;
    }
  return 3;
}
