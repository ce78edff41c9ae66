// The binding of flexctl::Preisach<double, 128, 64> (never included by the core): its Python Config and
// class, declared here for preisach.cpp, which binds them, and cnia.cpp, whose Cnia takes one as its model.
#pragma once

#include <algorithm>
#include <array>
#include <tuple>

#include "common.hpp"
#include "declare.hpp"
#include "fields.hpp"
#include "flexctl/preisach.hpp"
#include "sized.hpp"

namespace flexctl_py {
namespace preisach {

inline constexpr int kMaxGrid = 128;
inline constexpr int kMaxMemory = 64;
using Core = flexctl::Preisach<double, kMaxGrid, kMaxMemory>;

/// The Everett table, E(u_i, u_j) at everett[i * MaxGrid + j] for a G x G grid: a (G, G) field.
template <class A, class G>
struct Square {
  using FieldProxy = void;
  A& e;  // std::array<double, kMaxGrid * kMaxGrid>, const when read back
  G& grid;
  static constexpr const char* kCppLayout = "square:grid";  // flexctl.export, with MaxGrid = G

  void put_from(const Value& x, const Field&, const char*) const {
    grid = static_cast<G>(x.rows());
    e.fill(0.0);
    for (int i = 0; i < grid; ++i) std::copy_n(x.v.data() + i * grid, grid, &e[static_cast<std::size_t>(i * kMaxGrid)]);
  }
  Value value(const Field&) const {
    Value r;
    r.nd = 2, r.shape[0] = r.shape[1] = grid;
    r.v.resize(static_cast<std::size_t>(grid) * static_cast<std::size_t>(grid));
    for (int i = 0; i < grid; ++i) std::copy_n(&e[static_cast<std::size_t>(i * kMaxGrid)], grid, r.v.data() + i * grid);
    return r;
  }
};
template <class A, class G>
Square<A, G> square(A& e, G& grid) {
  return {e, grid};
}
inline bool square_ok(int nd, py::ssize_t r, py::ssize_t c) { return nd == 2 && r == c; }

struct Spec {
  static constexpr const char* kName = "Preisach.Config";
  static constexpr const char* kSizeFrom = "G from everett";
  using Core = preisach::Core;
  using Default = Core::Config;
  static constexpr std::array<Field, 4> kFields{{
      Field::array("everett", "a square (G, G) array", square_ok).as_matrix().at_most(kMaxGrid, rule_of<Core>("everett")),
      Field::real("u_min", "Lower end of the input range."),
      Field::real("u_max", "Upper end of the input range."),
      Field::count("max_memory", "Stored extrema before merging (None: MaxMemory).", 0).none_is(kMaxMemory),
  }};
  template <class C>
  static auto members(C& c) {
    return std::tuple_cat(std::make_tuple(square(c.everett, c.grid)), std::tie(c.u_min, c.u_max, c.max_memory));
  }
};
using Config = Mirror<Spec>;

class Preisach : public Tuned<Sized<Core>, Spec, Core> {  // 128 KiB of table: on the heap
 public:
  static constexpr const char* kName = "Preisach";
  double apply(py::handle u) { return core().apply(real(u, "u")); }
  double trial(py::handle u) const { return core().trial(real(u, "u")); }
  py::array run(py::handle u) { return batch_1d(*this, u, "u", [this](double v) { return core().apply(v); }); }
  void reset(py::handle u0) { u0.is_none() ? core().reset() : core().reset(real(u0, "u0")); }
  py::array memory() const {
    py::array a = new_f64(core().memory_length());
    for (int k = 0; k < core().memory_length(); ++k) data_of(a)[k] = core().memory(k);
    return a;
  }
};

}  // namespace preisach
}  // namespace flexctl_py
