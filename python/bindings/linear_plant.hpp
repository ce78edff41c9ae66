// A discrete LTI plant closed around a bound controller, the loop run in C++ (never included by the core):
// x_{k+1} = A x_k + B u_k, y_k = C x_k, u_k = controller(y_k, r_k). Smcpe.run_linear_plant() is its
// user; flexctl.sim.run_closed_loop runs the same loop in Python, bit for bit.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "common.hpp"

namespace flexctl_py {

/// A, B, C row-major (checked against the controller's nu inputs and ny measured values) and x0 (zeros by
/// default), all copied before any later argument is converted; the divergence bound.
struct LinearPlant {
  std::vector<double> a, b, c;
  std::vector<double> x0;
  double bound = std::numeric_limits<double>::infinity();
  py::ssize_t nx = 0;

  /// ny_rule says how C's rows are ordered (part of the error message).
  static LinearPlant make(int nu, int ny, const char* ny_rule, py::handle A, py::handle B, py::handle C, py::handle x0,
                          py::handle bound) {
    LinearPlant p;
    RealArray abc[3];
    real_arrays({A, B, C}, {"A", "B", "C"}, abc);
    const RealArray &a = abc[0], &b = abc[1], &c = abc[2];
    if (!(a.ndim == 2 && a.shape[0] == a.shape[1] && a.shape[0] >= 1))
      raise_value("A", "expected a square (nx, nx) array with nx >= 1, got shape " + shape_str(a.ndim, a.shape));
    p.nx = a.shape[0];
    const std::string nx = std::to_string(p.nx), m = std::to_string(nu);
    if (!(b.is(p.nx, nu) || (nu == 1 && b.is(p.nx))))
      raise_value("B", "expected shape (" + nx + ", " + m + ")" + (nu == 1 ? " or (" + nx + ",)" : "") +
                           " (nx from A), got " + shape_str(b.ndim, b.shape));
    if (!c.is(ny, p.nx))
      raise_value("C", "expected shape (" + std::to_string(ny) + ", " + nx + ") (" + ny_rule + ", nx from A), got " +
                           shape_str(c.ndim, c.shape));
    p.a.assign(a.data, a.data + a.size), p.b.assign(b.data, b.data + b.size), p.c.assign(c.data, c.data + c.size);
    p.x0.assign(static_cast<std::size_t>(p.nx), 0.0);
    if (!x0.is_none()) {
      const RealArray v = real_array(x0, "x0");
      if (!v.is(p.nx)) raise_value("x0", "expected shape (" + nx + ",) (nx from A), got " + shape_str(v.ndim, v.shape));
      std::copy(v.data, v.data + p.nx, p.x0.begin());
    }
    p.bound = real(bound, "state_bound");
    if (!(p.bound >= 0.0))
      raise_value("state_bound", "expected >= 0 (inf: no bound), got " + py::repr(bound).cast<std::string>());
    return p;
  }

  /// (states (T+1, nx), inputs (T, NU)) of T steps; step(y, k, u) writes u_k from y_k = C x_k. A state
  /// that is not finite or beyond the bound ends the run: the rest is NaN.
  template <int NU, int NY, class Step>
  py::tuple run(Bound& owner, py::ssize_t T, Step&& step) const {
    py::array states = new_f64(T + 1, nx), inputs = new_f64(T, NU);
    double* xs = data_of(states);
    double* us = data_of(inputs);
    std::copy(x0.begin(), x0.end(), xs);
    batch(owner, T * nx * (nx + NU + NY), [&] {
      double y[NY];
      py::ssize_t k = 0;
      for (; k < T; ++k) {
        const double* x = xs + k * nx;
        double* u = us + k * NU;
        double* xn = xs + (k + 1) * nx;
        for (int r = 0; r < NY; ++r) y[r] = dot(c.data() + r * nx, x, nx);
        step(y, k, u);
        bool ok = true;
        for (py::ssize_t r = 0; r < nx; ++r) {
          xn[r] = dot(a.data() + r * nx, x, nx) + dot(b.data() + r * NU, u, NU);
          ok &= std::isfinite(xn[r]) && std::abs(xn[r]) <= bound;
        }
        if (!ok) break;
      }
      if (k < T) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        std::fill(xs + (k + 1) * nx, xs + (T + 1) * nx, nan);
        std::fill(us + (k + 1) * NU, us + T * NU, nan);
      }
    });
    return py::make_tuple(std::move(states), std::move(inputs));
  }

  /// a_0 b_0 + a_1 b_1 + ... in index order, n >= 1: rounded as flexctl.sim.run_closed_loop's Python loop
  /// rounds them (bitwise the same run).
  static double dot(const double* a, const double* b, py::ssize_t n) noexcept {
    double s = a[0] * b[0];
    for (py::ssize_t j = 1; j < n; ++j) s += a[j] * b[j];
    return s;
  }
};

}  // namespace flexctl_py
