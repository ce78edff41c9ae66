// Docstrings of flexctl._core (numpy style), kept apart so that the bindings stay declarative.
#pragma once

namespace flexctl_py::doc {

inline constexpr const char* impulse_shaper = R"doc(
Runtime impulse-train shaper, a sparse FIR on a bounded delay line.

.. math:: y_k = \sum_i A_i \, x(t_k - t_i), \qquad \sum_i A_i = 1

(Jalili & Olgac 1998 [1]_, eq. 7; the designs of :mod:`flexctl.shaping` follow Singhose et al. 1994/1997
and Singhose, Derezinski & Singer 1996).

Parameters
----------
amplitudes, times : array_like
    Impulse amplitudes (normalised by their sum) and times in s (>= 0, ascending), at most 128.
    Or ``ImpulseShaper(shaper, dt, ...)`` with a :class:`flexctl.shaping.Shaper`.
dt : float
    Sample period, s.
rounding : {"split", "nearest"}
    A delay between two samples is split linearly between them ("split": linear interpolation of
    the delayed input) or rounded to the nearest sample.
y_min, y_max : float, default -max, max (sys.float_info.max: no limit)
    Output limits: finite (NaN or inf: NotFinite naming the field), ``y_min < y_max`` (else NotOrdered,
    naming y_min).

Notes
-----
Capacity: 128 impulses, 65535 samples of delay. An input with ``|x| > input_bound`` (NaN and Inf
included) is not stored: the last output is held, ``fault`` is set and ``fault_count`` counts it.
The constructor is ``ImpulseShaper.Config(...)`` followed by ``configure()``; retune in place with
``configure(cfg)`` (when it raises, the old configuration stays in force).

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
)doc";

inline constexpr const char* impulse_shaper_config = R"doc(
ImpulseShaper configuration; same arguments as the ImpulseShaper constructor.

``Config()`` holds the C++ defaults (no impulses, dt = 0). Fields read and write; ``amplitudes`` and
``times`` are float64 arrays of at most 128 entries, ``count`` follows ``amplitudes``. Shapes are
checked on assignment and by validate()/configure(), values by the core only.
)doc";

inline constexpr const char* smcpe = R"doc(
Sliding mode control with perturbation estimation (SMCPE), double precision.

Jalili & Olgac (1998) [1]_, sec. 3, eq. 9-15, after Elmali & Olgac (1992) [2]_. Per step
``u = clip(u_prev + B^-1 [w - xhat^(N)], u_min, u_max)`` with ``w = -P s - k sat(s/eps) + xd^(N) - xi``
(eq. 12 with the estimate of eq. 9/15 substituted, f cancels) and ``xhat^(N)`` the backward difference
of ``x^(N-1)``; with no previous sample the stored estimate is reused (0 after ``reset()``).

Parameters
----------
dt : float
    Sample period, s.
surface : array_like, shape (N-1,) or (M, N-1)
    Coefficients C_0..C_{N-2} of each Hurwitz surface row (C_{N-1} = 1 implied); N <= 4.
P, k, eps : float or array_like, shape (M,)
    Linear reaching gain, switching gain, boundary-layer width.
B : float or array_like, shape (M, M)
    Nominal input matrix (M <= 3), invertible.
u_min, u_max : float or array_like, shape (M,)
    Actuator limits.

Notes
-----
The estimator loop needs every eigenvalue of B_true B^-1 in (0, 2). A step whose input is not finite,
or too large to difference (``|x^(N-1)| > input_bound``), or whose law overflows, holds u and faults.
The constructor is ``Smcpe.Config(...)`` followed by ``configure()``; a Config of another shape
re-instantiates the controller.

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
.. [2] H. Elmali, N. Olgac (1992), "Sliding mode control with perturbation estimation (SMCPE): a new
   approach", International Journal of Control.
)doc";

inline constexpr const char* smcpe_config = R"doc(
Smcpe configuration; same arguments as the Smcpe constructor.

Fields read and write. Scalars broadcast over the M axes (read back as float, arrays as float64
arrays of the shape given). M comes from B, N from surface; per-field shapes are checked on
assignment, their agreement by validate()/configure(), values by the core. ``Config()`` holds the
C++ defaults (M = N = 1, dt = 0).
)doc";

inline constexpr const char* smcpe_run_linear_plant = R"doc(
Closed loop of this SMCPE with a discrete LTI plant, the whole run in C++ (for fast parameter sweeps).

SMCPE of Jalili & Olgac (1998) [1]_, sec. 3; the plant is linear, time-invariant and discrete
(for example the ZOH discretisation of a continuous model). Per step k = 0..T-1::

    y   = C x_k                      # reshaped to the (M, N) measured derivatives
    u_k = step(y, XD[k])             # this controller's own step(): state, fault, fault_count
    x_{k+1} = A x_k + B u_k

The same as that loop written in Python with :meth:`step` (``flexctl.sim.run_closed_loop``), up to the
rounding of the matrix products (summed in index order here). The GIL is released for long runs; the
controller's state carries over as with :meth:`run`.

Parameters
----------
A : array_like, shape (nx, nx)
    Discrete state matrix (float64; other real dtypes are converted).
B : array_like, shape (nx, M) (or (nx,) when M = 1)
    Discrete input matrix.
C : array_like, shape (M*N, nx)
    Measurement: row ``j*N + i`` gives derivative i of coordinate j (row-major (M, N) order).
XD : array_like, shape (T, M, N+1) (or (T, N+1) when M = 1)
    Desired derivatives 0..N at each step.
x0 : array_like, shape (nx,), optional
    Initial state (zeros by default).
state_bound : float, default inf
    Divergence bound (>= 0): when some ``|x_{k+1}|`` exceeds it or is not finite, the run stops and
    ``states[k+1:]`` and ``U[k+1:]`` are NaN (``U[k]`` is the input that was applied).

Returns
-------
states : numpy.ndarray, shape (T+1, nx)
    x_0 .. x_T.
U : numpy.ndarray, shape (T, M)
    The applied inputs u_0 .. u_{T-1}.

Raises
------
TypeError
    A parameter that is not real numbers or is missing (A, B, C and XD are required; their None defaults
    only let an object whose ``__init__`` never ran report that first), naming it.
ValueError
    A shape that does not fit (A square, B (nx, M), C (M*N, nx), XD (T, M, N+1), x0 (nx,)) or a negative or
    NaN ``state_bound``, naming the parameter.

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
)doc";

inline constexpr const char* trajectory = R"doc(
Time-optimal rest-to-rest profile of the rigidised plant, optionally jerk-limited, sampled at t = k dt.

Bang-bang (Jalili & Olgac 1998 [1]_, eq. 23-25): theta'' = u / (gamma I), |u| <= u_max, duration
``2 sqrt(gamma I |D| / u_max)``; gamma = 0 is the raw step. With ``jerk_max`` the time-optimal profile
under |x''| <= u_max / (gamma I) and |x'''| <= jerk_max. Same profile as
:class:`flexctl.trajectory.TimeOptimal`.

Parameters
----------
distance : float
    Move D (negative moves backwards).
inertia : float
    Rigid-body inertia I (> 0).
u_max : float
    Actuator bound (> 0).
gamma : float, default 1.0
    Inertia scaling of eq. 24 (>= 0).
dt : float, default 1e-3
    Sample period, s.
jerk_max : float or None, default None
    Jerk bound (> 0); None: no jerk limit.

Notes
-----
Rows are derivatives 0..4 (position, velocity, acceleration, jerk, snap; impulses are omitted, so the
bang-bang jerk and every snap are 0), right-continuous at phase boundaries; t = k dt from an integer
counter. The constructor is ``TimeOptimalTrajectory.Config(...)`` followed by ``configure()``.

References
----------
.. [1] N. Jalili, N. Olgac (1998), "Time-optimal/sliding mode control implementation for robust
   tracking of uncertain flexible structures", Mechatronics 8, 121-142.
)doc";

inline constexpr const char* trajectory_config = R"doc(
TimeOptimalTrajectory configuration; same arguments as the constructor.

Fields read and write as floats; ``jerk_max`` is None for no jerk limit (0 in the C++ Config, so an
explicit 0 is refused). ``Config()`` holds the C++ defaults (inertia = u_max = dt = 0: not valid).
)doc";

inline constexpr const char* preisach = R"doc(
Classical Preisach hysteresis operator from a tabulated Everett function, double precision.

.. math:: y = 2 P - E_T, \quad P = \sum_{k} [E(M_k, m_{k-1}) - E(M_k, m_k)] + \text{(last term)}

(Mayergoyz 1991 [1]_, the Everett representation over the memory of alternating dominant extrema; the
hysteresis H of the PZT actuator model of Xu & Meckl [2]_, Fig. 1). Classical +/-1 relays: outputs span
``[-span, span]``, ``span = E_T = E(u_max, u_min)``; a new model and ``reset()`` start in negative
saturation (the state after applying u_min); ``y(alpha) - y(alpha, beta) = 2 E(alpha, beta)`` on
first-order reversal curves.

Parameters
----------
everett : array_like, shape (G, G)
    ``everett[i, j] = E(u_i, u_j)``, the density's mass over ``u_j <= beta <= alpha <= u_i`` on the
    uniform grid ``u_i = u_min + i (u_max - u_min) / (G - 1)``, for ``i >= j``; entries above the
    diagonal are ignored, the diagonal must be 0, every cell mass >= 0 (to 64 eps E_T). 2 <= G <= 128.
u_min, u_max : float
    Input range; inputs are clamped into it (not a fault).
max_memory : int or None
    Stored extrema (2..64, default 64). When full, a reversal first merges away the innermost loop
    (``merges`` counts it).

Notes
-----
Between nodes E is bilinear on the square grid cells and linear on the diagonal half-cells; on the
nodes the model is exact. ``apply(u)`` (alias ``step``) costs one evaluation of E along a branch,
two at a reversal, plus the wiped-out extrema. A non-finite input holds the output and sets
``fault``. ``trial(u)`` gives apply's output without committing (what :class:`Cnia` searches with).

References
----------
.. [1] I. D. Mayergoyz (1991), "Mathematical Models of Hysteresis", Springer.
.. [2] Y. Xu, P. H. Meckl, robust time-optimal command shaping of piezoelectric actuators for STM
   scanning, with the continuous numerical inversion algorithm (CNIA), eq. 1-2, Table I.
)doc";

inline constexpr const char* preisach_config = R"doc(
Preisach configuration; same arguments as the Preisach constructor.

``everett`` reads back as a (G, G) float64 array (shape checked on assignment: square, G <= 128);
``max_memory`` None means the capacity, 64. Values are checked by validate()/configure() only.
)doc";

inline constexpr const char* cnia = R"doc(
Continuous numerical inversion (CNIA) of a :class:`Preisach` model.

Finds ``u`` in ``[u_min, u_max]`` with ``|Gamma(u) - f_d| <= tol`` (Xu & Meckl [1]_, eq. 2) from the
model's current memory, by Illinois regula falsi (bisection when the secant point leaves the bracket)
on the monotone reversal branch ``[u0, u_max]`` (``f_d`` above the output) or ``[u_min, u0]``, at most
``max_iterations`` model evaluations; then commits ``u`` to the model (``model.output`` follows).

Parameters
----------
model : Preisach
    The model inverted; kept alive and written by every step.
eps : float, optional
    Absolute tolerance in output units (> 0).
rel_eps : float, optional
    Tolerance as a fraction of the output span ``2 E_T`` (default 0.002, the 0.2 % of the paper).
    Give ``eps`` or ``rel_eps``, not both.
max_iterations : int
    Cap on model evaluations per step, 1..200.

Notes
-----
A desired output beyond the reachable range returns u_max or u_min with ``saturated`` set. A
non-finite ``f_d`` commits nothing, returns ``model.input`` and sets ``fault``. With a full memory the
next reversal merges an inner loop, so the branch may jump at u0 and miss ``f_d``: the search then ends
at the cap with ``converged`` False. ``reset(u0)`` resets the model too.

References
----------
.. [1] Y. Xu, P. H. Meckl, robust time-optimal command shaping of piezoelectric actuators for STM
   scanning, with the continuous numerical inversion algorithm (CNIA), eq. 2.
)doc";

inline constexpr const char* cnia_config = R"doc(
Cnia configuration: ``Config(eps=None, rel_eps=None, max_iterations=60)`` as the constructor.

Fields read and write: ``eps`` (0: use ``rel_eps``), ``rel_eps``, ``max_iterations``.
)doc";

inline constexpr const char* mirror_descent_ism = R"doc(
Mirror-descent (average subgradient) integral sliding mode control, double precision.

Nazin, Alazki & Poznyak (2023) [1]_, eq. 8-24, for ``x1' = x2``, ``x2' = f + u`` with
``||f|| <= c0 + c1 ||x1|| + c2 ||x2||`` (eq. 4). Per step (``t = k dt``, ``d1 = x1 - x1_ref``,
``d2 = x2 - x2_ref``, ``w = eta - zeta``):

.. math::

   s = (t + \theta) d_2 + d_1 - P(w), \qquad
   u = -\frac{2 d_2}{t + \theta} + \dot x_2^{ref} - \frac{H(w)\, a(d_1)}{t + \theta} - k_t \,\mathrm{Sign}(s)

(sec. 4.1, eq. 17), ``k_t = c0 + c1 ||x1|| + c2 ||x2|| + rho`` (sec. 4.2), then ``zeta += dt a(d1)`` (eq. 11).
``P`` projects onto the ball ``||d1|| <= radius`` and ``H`` is its Jacobian (eq. 20, 23).
``eta = theta d2 + d1`` is fixed by the first good step after ``reset()``; with ``||eta|| <= radius``
(eq. 19) ``s`` starts at exactly 0 and stays near it (``s' = (t + theta)(f - k_t Sign(s))``), so there
is no reaching phase; otherwise the controller still runs and ``initial_status`` is
``Status.OutOfRange`` (field ``radius``). Signs: they are not legible in the paper (eq. 11, 14, 17); this is the reading
with ``w = eta - zeta`` and ``zeta' = +a`` under which ``s(0) = 0`` and the loss descends.

Parameters
----------
dt : float
    Sample period, s.
radius : float
    Radius r of the admissible ball (> 0).
theta : float
    Regulariser (> 0). Small theta tightens Theorem 2's bound but makes the first ``|u|`` of order 1/theta.
c0, c1, c2, rho : float
    Bound on ``f`` (eq. 4) and the margin rho (>= 0).
loss : {"l1", "eps"}
    ``sum |d1_i|`` (subgradient ``sign(d1)``, ``sign(0) = 0``) or the eps-insensitive
    ``sum max(|d1_i| - eps, 0)`` of eq. 8 (subgradient 0 for ``|d1_i| <= eps``).
eps : float, default 0.0
    Dead zone of the eps loss (>= 0).
boundary : float, default 0.0
    0: exact ``Sign`` (``sign(0) = 0``); > 0: ``clip(s / boundary, -1, 1)``.
u_min, u_max : float, default -max, max (sys.float_info.max: no limit)
    Actuator limits, every axis: finite (NaN or inf: NotFinite naming the field), ``u_min < u_max``
    (else NotOrdered, naming u_min).
n : int, default 3
    Number of coordinates, 1..3.

Notes
-----
``step(x1, x2, x1_ref, x2_ref, x2_ref_dot)`` takes (n,) arrays; ``run`` takes (T, n) arrays.
A step with a NaN/Inf component, or one above ``input_bound`` in magnitude
(``min(P2(sqrt(MAX) / (4 n (1 + theta))), P2(MAX / (2 (4/theta + 1 + n (c1 + c2)))))``, P2 the largest power
of two below), or whose ``s`` or unclamped ``u`` would not be finite, holds the last output, sets
``fault`` and advances nothing (k, zeta, eta, s); the next good step resumes.

References
----------
.. [1] A. Nazin, H. Alazki, A. Poznyak (2023), "Robust tracking as constrained optimization by uncertain
   dynamic plant: mirror descent method and ASG-version of integral sliding mode control",
   Mathematics 11(19), 4112.
)doc";

inline constexpr const char* mirror_descent_ism_config = R"doc(
MirrorDescentIsm configuration; same arguments as the constructor.

``Config()`` holds the C++ defaults (dt = 0: not valid; radius = theta = 1; gains 0; u limits the
largest doubles). Fields read and write; ``loss`` is 'l1' or 'eps', ``n`` 1..3. Types and ``loss``/``n``
are checked on assignment, values by the core only (validate/configure).
)doc";

inline constexpr const char* repetitive_learning_smc = R"doc(
Sliding-mode repetitive learning control with a trapezoidal kernel transform, double precision.

Per axis, with ``e = q - q_d`` and the step counter ``k`` (phase ``i = k mod P``, ``P = period / dt``):

.. math::
   s = \dot e + \Lambda e + \Gamma z, \quad z = \mathrm{clip}(z + e\,dt, \pm L_z) \qquad \text{(eq. 46)}

   u = \mathrm{clip}\big(\hat w - Q s / (|s| + \delta) - K s,\ u_{min}, u_{max}\big) \qquad \text{(eq. 36)}

   \hat w(t) = h \sum_j K(t, \tau_j) \hat I(\tau_j), \quad \tau_j = j h, \ h = \alpha\,dt \qquad \text{(eq. 43)}

with the periodic triangular kernel ``K = max(0, 1 - m |tau - t|)`` of span ``2/m`` (eq. 40-42) and
``I_hat`` on ``n_shapes`` periodic hat functions (eq. 44). Every ``alpha`` steps the two coefficients
active at ``t`` learn, ``C_n -= K_L Phi_n(t) s alpha dt`` (eq. 45, ``K(t, t) = 1``), after ``u`` used the
old ones. With ``e = q - q_d`` the minus sign is the one that learns (flipped, the error grows).

Parameters
----------
dt : float
    Sample period, s.
period : float
    Period T of the reference, s; ``T / dt`` must be a whole number P of steps.
n_shapes : int
    Number N of hat shape functions (nodes at ``n T / N``), 2..512.
alpha : int
    Learning every ``alpha`` steps; must divide P, and ``P / alpha <= 8192`` grid points.
kernel_slope : float
    Slope m of the kernel (> 0), span ``2 / m <= period``.
Lambda, Gamma, Q, K, K_L : float or array_like, shape (Axes,)
    Gains (>= 0) of eq. 46, 36 and 45. Axes (1..3) is the longest per-axis parameter; scalars broadcast.
delta : float or array_like
    Smoothing of ``sgn(s)`` (> 0).
u_min, u_max : float or array_like
    Actuator limits, ``u_min < u_max``.
integral_limit : float or array_like, default max (sys.float_info.max: no bound)
    Anti-windup bound on ``|z|`` (finite, > 0).

Notes
-----
The trapezoid visits only the learning-grid points with ``K_j > 0`` (exact), and ``I_hat`` is cached on
the grid (two coefficients change per learning step). Every index is an integer, so the phase at which
the learning writes never drifts. An input with ``|e|`` or ``|e_dot|`` above ``input_bound`` (NaN and Inf
included) faults: ``u`` is held, ``fault`` set, nothing is learned, but ``k`` advances, so the learning
stays locked to the periodic reference. ``input_bound`` is the largest power of two ``X`` with
``2 S X <= max``, ``S = (1 + Lambda + Gamma)(1 + Q + K + K_L alpha) + period + 1``; ``|z|`` and ``|C|``
saturate at ``X``, so every accepted step is finite. Retune with ``configure(cfg)``.

References
----------
.. [1] "A Repetitive Learning Method Based on Sliding Mode for Robot Control" (a direct-drive R-theta-Z
   robot), ASME J. Dynamic Systems, Measurement, and Control 122(1), p. 40 (March 2000), sec. 2.2,
   eq. 36-46.
)doc";

inline constexpr const char* repetitive_learning_smc_config = R"doc(
RepetitiveLearningSmc configuration; same arguments as the constructor.

``Config()`` holds the C++ defaults (dt = period = 0: not valid). Fields read and write; the per-axis
fields are floats or 1-D arrays of 1..3 entries (their lengths are checked against each other by
validate()/configure(), values by the core only); ``n_shapes`` and ``alpha`` are integers.
)doc";

inline constexpr const char* state_feedback = R"doc(
Discrete state feedback with a prediction observer: the feedback block of the PZT scanner's closed loop
(Xu & Meckl, robust time-optimal command shaping for STM scanning, Fig. 8 [1]_), observer after Franklin,
Powell & Workman [2]_.

Observer form (``step``): ``u = clamp(u_ff - K (x_hat - x_ref), u_min, u_max)``, then
``x_hat = A x_hat + B u + L (y - C x_hat)`` with the clamped u (the observer sees what was applied).
Measured-state form (``step_state``): ``u = clamp(u_ff - K (x - x_ref))``, ``x_hat = x``.
Same definition as :class:`flexctl.reference.StateFeedback`.

Parameters
----------
A : array_like, (nx, nx)
    Discrete model x(k+1) = A x(k) + B u(k), y = C x; 1 <= nx <= 8.
B : array_like, (nx, nu) or (nx,)
    Input matrix; 1 <= nu <= 2 (a 1-D B is one input).
C : array_like, (ny, nx) or (nx,)
    Output matrix; 1 <= ny <= 2 (a 1-D C is one output).
K : array_like, (nu, nx) or (nx,)
    State-feedback gain (e.g. ``scipy.signal.place_poles(A, B, poles).gain_matrix``).
L : array_like, (nx, ny) or (nx,)
    Observer gain (e.g. ``place_poles(A.T, C.T, poles).gain_matrix.T``).
u_min, u_max : float, default -max, max (sys.float_info.max: no limit)
    Limits of every input: finite (NaN or inf: NotFinite naming the field), u_min < u_max (else NotOrdered,
    naming u_min).

Notes
-----
Every matrix entry, input and state component must be finite with magnitude <= ``bound`` =
sqrt(max) / 64. A step whose inputs (or, observer form, whose next estimate) break that faults: u is
held (clamp(0, u_min, u_max) before the first good step), x_hat and k do not change, ``fault`` is set
and ``fault_count`` counts it; the next good step resumes. Products are index-order sums.

References
----------
.. [1] Xu & Meckl, robust time-optimal and time-energy-optimal command shaping of piezoelectric
   actuators for scanning tunneling microscopy (Fig. 8: closed loop with the shaped command).
.. [2] G. F. Franklin, J. D. Powell, M. L. Workman, "Digital Control of Dynamic Systems" (prediction
   estimator).
)doc";

inline constexpr const char* state_feedback_config = R"doc(
StateFeedback configuration; same arguments as the constructor.

The sizes nx, nu, ny are taken from A, B and C when the Config is made; a matrix assigned later must
keep its shape. ``Config()`` is the 1-state zero model (valid, but inert).
)doc";

inline constexpr const char* command_table = R"doc(
A fixed table of command rows played one per sample: the shaped feedforward u_ff(k) and the nominal
reference (x_ref(k), y_d(k)) of the closed loop of Xu & Meckl (Fig. 8), designed offline
(:mod:`flexctl.shaping`). No run-time input.

Parameters
----------
table : array_like, (T, W) or (T,)
    1 <= T <= 65536 rows of 1 <= W <= 8 finite values (a 1-D table is one column).
dt : float
    Sample period, s (> 0; only for ``t = k dt``).
end : {'hold', 'repeat'}, default 'hold'
    After the last row: hold it (index = min(k, T - 1)) or start again (index = k mod T).

Notes
-----
``step()`` returns row ``index`` then k += 1; ``run(n)`` is n steps, shape (n, W). ``done`` is
``end == 'hold' and k >= T``. Same definition as :class:`flexctl.reference.CommandTable`.
)doc";

inline constexpr const char* command_table_config = R"doc(
CommandTable configuration; same arguments as the constructor. ``table`` reads back as (T, W).
)doc";

}  // namespace flexctl_py::doc
