// CVODE driver for the slot model.
//
// Method: BDF (orders 1-5) with Newton iteration and a banded direct solver; the band Jacobian
// (upper bandwidth 3, lower 5 with the cloud model, else 2 and 3: the stencil of model.hpp) is built
// by difference quotients, 9 (or 6) RHS per Jacobian, so a step costs O(N). The crest filter's row
// (below) is the one row outside the band:
// dz/dt depends on z and on the crest cell, anywhere in the slot. It is set analytically and the
// linear solver takes its off-band entry exactly (CrestBandSolver: the model block does not
// depend on z, so the band LU solves it, and z follows by one substitution); the Newton matrix is
// the full Jacobian of the integrated system (tests/test_rom_jacobian.cpp checks it against a
// dense finite-difference Jacobian), except with the opt-in perforation stream, whose landing rows
// reach every upstream cell (docs/design.md 2.3.10). Pump-stage boundaries are discontinuities of the forcing: each
// stage is integrated up to its end exactly (CVodeSetStopTime) and the integrator is
// re-initialised there.
// Rootfinding (CVodeRootInit) detects
//   g0 = h_plug - max_i h_i                       the bank reaches the slot top (screen-out)
//   g1 = |h_crest - z| / tau  t_eq / h_eq - tol + 10 max(0, 0.5 - h_crest / h_eq)
//                                                 the crest stops growing (equilibrium)
// with h_crest = max_i h_i and z an extra state, the crest low-pass filtered over tau = 0.1 t_eq
// (dz/dt = (h_crest - z) / tau): (h_crest - z) / tau is the crest's growth rate averaged over
// tau, a function of the state alone, so CVODE can locate its root; it does not see the
// momentary dips of a crest that migrates or sits on an eroding inlet hump. (h_eq, t_eq) is the
// instant estimate of the stage being pumped; the gate keeps g1 > 0 until the crest is at half
// of h_eq. The event is armed at the start of each stage that pumps proppant and builds a bank
// (and recorded at once if the stage starts at equilibrium), disarmed in pad, shut-in and flush
// stages; only decreasing crossings count (CVodeSetRootDirection).
// The state is y = [model state (3N + 2, or 2N + 2 well mixed), z]; z does not enter the mass balance.
// The RHS and Jacobian callbacks return 1 (recoverable: CVODE retries with a smaller step) on a
// non-finite value; every CVODE call and query is checked, a failure is a SolverError naming it.
#include "propdune/rom/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include <fmt/format.h>

#include "propdune/core/error.hpp"

// SUNDIALS 7 replaced CVodeSetErrHandlerFn by SUNContext error handlers and changed
// SUNContext_Create; this driver is written for the 6.x API (cmake/Dependencies.cmake requires it).
#if SUNDIALS_VERSION_MAJOR != 6
#error "propdune's CVODE driver needs SUNDIALS 6.x (6.4 or later, below 7)"
#endif

namespace propdune::rom {
namespace {

// ---- RAII for SUNDIALS handles ---------------------------------------------------------------
struct ContextDeleter { void operator()(SUNContext c) const { SUNContext_Free(&c); } };
struct VectorDeleter { void operator()(N_Vector v) const { N_VDestroy(v); } };
struct MatrixDeleter { void operator()(SUNMatrix m) const { SUNMatDestroy(m); } };
struct SolverDeleter { void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); } };
struct CvodeDeleter { void operator()(void* m) const { CVodeFree(&m); } };
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;
using CvodePtr = std::unique_ptr<void, CvodeDeleter>;


struct UserData {
  const SlotModel* model = nullptr;
  SlotModel::Forcing forcing{};  // of the stage being integrated
  std::vector<double> weights;   // the mass-balance invariant: sum_k weights[k] y[k] = const
  std::vector<double> inc_floor; // smallest difference-quotient increment per component
  std::vector<double> scratch;   // DQ increments for the Jacobian
  double tau = 1.0;              // s, time constant of the crest filter z
  double h_eq = 0, t_eq = 0, tol = 0; // equilibrium event scale (instant estimate) and tolerance
  bool equilibrium_armed = false;
  // The crest filter's row of the last Jacobian: J(z, z) and J(z, h_crest) at column crest_col
  // (outside the band; applied by CrestBandSolver). The row is analytic, so the solver takes its
  // crest column from the latest state CVODE evaluated (crest_now, the Newton iterate), not
  // from the state of the last Jacobian, which is kept for up to 10 steps while a migrating
  // crest moves on. (Measured on the paper slots over rel_tol 0.9e-4 .. 1.1e-4: the step counts
  // of both choices and of the old band without the crest entry agree within their scatter.)
  double jac_zz = 0, jac_zcrest = 0;
  sunindextype crest_col = 0;
  sunindextype crest_now = 0;
  long jacobian_rhs_evals = 0;
  std::string last_message;
};

/// Index of the crest cell: the first cell of the highest bank.
int crest_cell(const SlotModel& m, std::span<const double> y) {
  int k = 0;
  for (int i = 1; i < m.cells(); ++i)
    if (y[m.height_index(i)] > y[m.height_index(k)]) k = i;
  return k;
}

double crest_height(const SlotModel& m, std::span<const double> y) { return y[m.height_index(crest_cell(m, y))]; }

/// The model's RHS plus the crest filter dz/dt = (h_crest - z) / tau (last component).
void full_rhs(const UserData& ud, std::span<const double> y, std::span<double> ydot) {
  const auto nm = static_cast<std::size_t>(ud.model->state_size());
  ud.model->rhs(ud.forcing, y.first(nm), ydot.first(nm));
  ydot[nm] = (crest_height(*ud.model, y) - y[nm]) / ud.tau;
}

int rhs_callback(sunrealtype /*t*/, N_Vector y, N_Vector ydot, void* data) {
  auto* ud = static_cast<UserData*>(data);
  const auto n = static_cast<std::size_t>(N_VGetLength(y));
  std::span<const double> ys(N_VGetArrayPointer(y), n);
  std::span<double> yd(N_VGetArrayPointer(ydot), n);
  full_rhs(*ud, ys, yd);
  ud->crest_now = ud->model->height_index(crest_cell(*ud->model, ys));
  for (double v : yd)
    if (!std::isfinite(v)) return 1; // recoverable: CVODE retries with a smaller step
  return 0;
}

/// The equilibrium root function g1 (header comment) at state y.
double equilibrium_function(const UserData& ud, std::span<const double> y) {
  const double h_crest = crest_height(*ud.model, y);
  const double z = y[static_cast<std::size_t>(ud.model->state_size())];
  const double rate = std::abs(h_crest - z) / ud.tau * ud.t_eq / ud.h_eq;
  return rate - ud.tol + 10.0 * std::max(0.0, 0.5 - h_crest / ud.h_eq);
}

int root_callback(sunrealtype /*t*/, N_Vector y, sunrealtype* g, void* data) {
  auto* ud = static_cast<UserData*>(data);
  const std::span<const double> ys(N_VGetArrayPointer(y), static_cast<std::size_t>(N_VGetLength(y)));
  g[0] = ud->model->plug_height() - crest_height(*ud->model, ys);
  g[1] = ud->equilibrium_armed ? equilibrium_function(*ud, ys) : 1.0;
  return 0;
}

/// Band Jacobian by difference quotients (9 or 6 column groups, as CVODE's own band DQ), with each
/// column then made exactly mass-conserving: the DQ round-off (~sqrt(eps)) leaves
/// sum_i w_i J_ij = O(1e-8) where the exact Jacobian has 0, and stiff Newton iterations amplify
/// that into a visible mass-balance error (~1e-5 at rtol 1e-4, measured). Subtracting the column
/// sum from the diagonal restores w^T J = 0 to rounding, so BDF keeps the linear invariant.
/// Only the model's columns are perturbed, and only the model's rows are read from the quotients:
/// the crest filter's row dz/dt = (h_crest - z) / tau is set analytically, J(z, z) = -1/tau in the
/// band and J(z, h_crest) = 1/tau in ud (outside the band, for CrestBandSolver). (A quotient of
/// that row would be wrong twice over: its crest column lies outside the band, and a perturbed
/// crest cell sharing a column group with z or M_in is read as a derivative of those.)
/// Returns 1 (recoverable) when an entry is not finite.
int jacobian_callback(sunrealtype /*t*/, N_Vector y, N_Vector fy, SUNMatrix J, void* data, N_Vector tmp1,
                      N_Vector tmp2, N_Vector /*tmp3*/) {
  auto* ud = static_cast<UserData*>(data);
  const auto n = N_VGetLength(y);
  const auto nm = static_cast<sunindextype>(ud->model->state_size()); // model columns; z is column nm
  const sunindextype kUpper = ud->model->upper_bandwidth(), kLower = ud->model->lower_bandwidth();
  const sunindextype width = kUpper + kLower + 1;
  double* yv = N_VGetArrayPointer(y);
  const double* f0 = N_VGetArrayPointer(fy);
  double* yp = N_VGetArrayPointer(tmp1);
  double* f1 = N_VGetArrayPointer(tmp2);
  const std::span<const double> ys(yp, static_cast<std::size_t>(n));
  const std::span<double> fs(f1, static_cast<std::size_t>(n));
  SUNMatZero(J);
  std::copy(yv, yv + n, yp);
  const double srur = std::sqrt(std::numeric_limits<double>::epsilon());
  std::vector<double>& inc = ud->scratch;
  bool finite = true;
  // The last rhs call was CVODE's f(y) = fy: its memo entries are the base of every group below.
  struct HeldBase {
    const rom::SlotModel& model;
    explicit HeldBase(const rom::SlotModel& m) : model(m) { model.hold_memo_base(); }
    HeldBase(const HeldBase&) = delete;
    HeldBase& operator=(const HeldBase&) = delete;
    ~HeldBase() { model.release_memo_base(); }
  } held(*ud->model);
  for (sunindextype g = 0; g < width && g < nm; ++g) {
    for (sunindextype j = g; j < nm; j += width) {
      inc[j] = std::max(srur * std::abs(yv[j]), ud->inc_floor[j]);
      yp[j] = yv[j] + inc[j];
    }
    full_rhs(*ud, ys, fs);
    ++ud->jacobian_rhs_evals;
    for (sunindextype j = g; j < nm; j += width) {
      yp[j] = yv[j];
      double* col = SUNBandMatrix_Column(J, j);
      const sunindextype i0 = std::max<sunindextype>(0, j - kUpper), i1 = std::min<sunindextype>(nm - 1, j + kLower);
      double wsum = 0.0;
      for (sunindextype i = i0; i <= i1; ++i) {
        const double v = (f1[i] - f0[i]) / inc[j];
        SM_COLUMN_ELEMENT_B(col, i, j) = v;
        wsum += ud->weights[i] * v;
      }
      if (ud->weights[j] != 0.0) SM_COLUMN_ELEMENT_B(col, j, j) -= wsum / ud->weights[j];
      // A non-finite column sum means a non-finite entry (inf or NaN propagates into it).
      if (!std::isfinite(wsum)) finite = false;
    }
  }
  // Recoverable: CVODE retries the step with a smaller size instead of factoring inf/NaN.
  if (!finite) return 1;
  // The crest filter's row, exact.
  const std::span<const double> yvs(yv, static_cast<std::size_t>(n));
  ud->jac_zz = -1.0 / ud->tau;
  ud->jac_zcrest = 1.0 / ud->tau;
  ud->crest_col = ud->model->height_index(crest_cell(*ud->model, yvs));
  SM_ELEMENT_B(J, nm, nm) = ud->jac_zz;
  return 0;
}

// ---- The linear solver: band LU plus the crest filter's row ------------------------------------
// CVODE hands the solver M = I - gamma J in the band. M's last row (z) lacks its off-band entry
// M(z, c) = -gamma J(z, c) at the crest column c (UserData::crest_now). No model row depends on
// z, so the band solve returns the model block of x exactly and x_z = b_z / M(z, z); the full
// row then gives x_z = (b_z - M(z, c) x_c) / M(z, z), one substitution. gamma is read off the
// band's diagonal, M(z, z) - 1 = -gamma J(z, z), at setup (before the LU overwrites it).
struct CrestSolverContent {
  SUNLinearSolver band = nullptr;
  const UserData* ud = nullptr;
  sunindextype z = 0; // row and column of z
  double m_zz = 1, m_zc = 0;
};

CrestSolverContent* crest_content(SUNLinearSolver S) { return static_cast<CrestSolverContent*>(S->content); }

SUNLinearSolver_Type crest_gettype(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID crest_getid(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int crest_initialize(SUNLinearSolver S) { return SUNLinSolInitialize(crest_content(S)->band); }
int crest_setup(SUNLinearSolver S, SUNMatrix A) {
  CrestSolverContent& k = *crest_content(S);
  k.z = SUNBandMatrix_Columns(A) - 1;
  k.m_zz = SM_ELEMENT_B(A, k.z, k.z);
  k.m_zc = k.ud->jac_zz != 0.0 ? (k.m_zz - 1.0) * k.ud->jac_zcrest / k.ud->jac_zz : 0.0;
  return SUNLinSolSetup(k.band, A);
}
int crest_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol) {
  CrestSolverContent& k = *crest_content(S);
  const int flag = SUNLinSolSolve(k.band, A, x, b, tol);
  if (flag != 0) return flag;
  double* xv = N_VGetArrayPointer(x);
  xv[k.z] -= k.m_zc * xv[k.ud->crest_now] / k.m_zz;
  return 0;
}
sunindextype crest_lastflag(SUNLinearSolver S) { return SUNLinSolLastFlag(crest_content(S)->band); }
int crest_free(SUNLinearSolver S) {
  if (!S) return 0;
  if (S->content) {
    SUNLinSolFree(crest_content(S)->band);
    delete crest_content(S);
    S->content = nullptr;
  }
  SUNLinSolFreeEmpty(S);
  return 0;
}

/// The band solver for y (size n) and A wrapped with the crest row; reads the row from ud.
SUNLinearSolver crest_band_solver(N_Vector y, SUNMatrix A, const UserData* ud, SUNContext ctx) {
  SUNLinearSolver band = SUNLinSol_Band(y, A, ctx);
  if (!band) return nullptr;
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) {
    SUNLinSolFree(band);
    return nullptr;
  }
  S->ops->gettype = crest_gettype;
  S->ops->getid = crest_getid;
  S->ops->initialize = crest_initialize;
  S->ops->setup = crest_setup;
  S->ops->solve = crest_solve;
  S->ops->lastflag = crest_lastflag;
  S->ops->free = crest_free;
  S->content = new CrestSolverContent{band, ud};
  return S;
}

/// Absolute tolerances of the integrated state (model state + z), from the scales of the case: the
/// bank from 1e-3 H or 1 % of the mean bank the whole job could build, whichever is smaller (a
/// lightly loaded job must not sit below atol); the suspension likewise from the largest injected
/// concentration.
std::vector<double> absolute_tolerances(const SlotModel& model, const Case& c) {
  const int N = model.cells();
  const double H = model.height(), L = c.slot.length, rtol = c.numerics.rel_tol;
  double volume = 0.0, c_max = 0.0;
  for (const auto& s : c.schedule) {
    volume += s.rate * s.concentration * s.duration;
    c_max = std::max(c_max, s.concentration);
  }
  const double h_job = volume / (c.slot.aperture * L * model.packing());
  const double h_scale = std::max(std::min(1e-3 * H, 1e-2 * h_job), 1e-30);
  const double m_scale = std::max(std::min(1e-4 * H, 1e-2 * c_max * H), 1e-30);
  std::vector<double> ap(static_cast<std::size_t>(model.state_size() + 1));
  for (int i = 0; i < N; ++i) {
    ap[model.height_index(i)] = rtol * h_scale;           // bank height
    ap[model.suspension_index(i)] = rtol * m_scale;       // suspended volume per area, ~ c (H - h)
    if (model.per_cell() > 2) ap[model.moment_index(i)] = 0.5 * rtol * m_scale; // its moment n = m zeta, ~ m / 2
  }
  ap[model.injected_index()] = ap[model.outflow_index()] = rtol * h_scale * L;
  ap[model.state_size()] = rtol * h_scale; // crest filter
  return ap;
}

/// The stage-independent part of the user data: the model, the mass-balance weights, the
/// difference-quotient increment floors (from atol).
void init_user_data(UserData& ud, const SlotModel& model, const Case& c, const std::vector<double>& atol) {
  const int N = model.cells();
  const std::size_t n = atol.size();
  ud.model = &model;
  ud.scratch.resize(n);
  ud.tol = c.numerics.equilibrium_tolerance;
  ud.weights.assign(n, 0.0);
  ud.inc_floor.assign(n, 0.0);
  for (int i = 0; i < N; ++i) {
    ud.weights[model.height_index(i)] = model.packing() * model.dx();
    ud.weights[model.suspension_index(i)] = model.dx(); // (the cloud model's n carries no mass: weight 0)
  }
  ud.weights[model.injected_index()] = -1.0; // M_in
  ud.weights[model.outflow_index()] = 1.0;   // M_out
  for (std::size_t k = 0; k < n; ++k)
    ud.inc_floor[k] = std::sqrt(std::numeric_limits<double>::epsilon()) * atol[k] / c.numerics.rel_tol;
}

/// Stage k's forcing and the crest filter's time constant (0.1 t_eq of the stage's instant
/// estimate, or 1e-3 of the stage's remaining time where there is no estimate).
EquilibriumEstimate set_stage(UserData& ud, const SlotModel& model, const Case& c, int k, double t_from) {
  ud.forcing = model.stage_forcing(k);
  const EquilibriumEstimate est = estimate_equilibrium(model, c, k);
  ud.h_eq = est.height;
  ud.t_eq = est.time_to_equilibrium;
  const double t_stage = model.stage_ends()[static_cast<std::size_t>(k)];
  ud.tau = ud.t_eq > 0 ? 0.1 * ud.t_eq : std::max(1e-3 * (t_stage - t_from), 1e-9);
  return est;
}

void error_handler(int code, const char* module, const char* function, char* msg, void* data) {
  auto* ud = static_cast<UserData*>(data);
  ud->last_message = fmt::format("{} {} (code {}): {}", module, function, code, msg);
}

void check(int flag, const char* call) {
  if (flag < 0) throw SolverError(fmt::format("CVODE setup failed in {} (flag {})", call, flag));
}

/// The return of a CVODE getter (statistics, root information): any failure is an error.
void check_get(int flag, const char* call) {
  if (flag != CV_SUCCESS) throw SolverError(fmt::format("CVODE query {} failed (flag {})", call, flag));
}

Snapshot take_snapshot(const SlotModel& m, const Case& c, std::span<const double> x, const double* y, double t,
                       int stage) {
  Snapshot s;
  s.t = t;
  s.stage = stage;
  const int N = m.cells();
  s.h.resize(N);
  s.c.resize(N);
  const std::span<const double> ys(y, static_cast<std::size_t>(m.state_size()));
  for (int i = 0; i < N; ++i) {
    s.h[i] = std::max(y[m.height_index(i)], 0.0);
    s.c[i] = m.concentration(ys, i);
  }
  s.metrics = dune_metrics(x, s.h, m.height(), m.packing(), m.aperture(), c.proppant.density);
  return s;
}

} // namespace

SimulationResult simulate(const SlotModel& model, const Case& c, const SimulateOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  const int N = model.cells();
  const auto n = static_cast<sunindextype>(model.state_size() + 1); // + the crest filter z
  const double t_end = c.total_duration();

  SUNContext raw_ctx = nullptr;
  if (SUNContext_Create(nullptr, &raw_ctx) != 0) throw SolverError("SUNContext_Create failed");
  ContextPtr ctx(raw_ctx);
  VectorPtr y(N_VNew_Serial(n, ctx.get()));
  VectorPtr atol(N_VNew_Serial(n, ctx.get()));
  if (!y || !atol) throw SolverError("N_VNew_Serial failed");
  double* yp = N_VGetArrayPointer(y.get());
  double* ap = N_VGetArrayPointer(atol.get());
  const double rtol = c.numerics.rel_tol;
  const std::vector<double> atol_v = absolute_tolerances(model, c);
  std::copy(atol_v.begin(), atol_v.end(), ap);
  std::fill(yp, yp + n, 0.0); // empty slot, counters and crest filter at 0

  UserData ud;
  init_user_data(ud, model, c, atol_v);

  CvodePtr mem(CVodeCreate(CV_BDF, ctx.get()));
  if (!mem) throw SolverError("CVodeCreate failed");
  void* cv = mem.get();
  check(CVodeInit(cv, rhs_callback, 0.0, y.get()), "CVodeInit");
  check(CVodeSetErrHandlerFn(cv, error_handler, &ud), "CVodeSetErrHandlerFn");
  check(CVodeSVtolerances(cv, rtol, atol.get()), "CVodeSVtolerances");
  check(CVodeSetUserData(cv, &ud), "CVodeSetUserData");
  MatrixPtr A(SUNBandMatrix(n, model.upper_bandwidth(), model.lower_bandwidth(), ctx.get()));
  SolverPtr LS(crest_band_solver(y.get(), A.get(), &ud, ctx.get()));
  if (!A || !LS) throw SolverError("band matrix / solver allocation failed");
  check(CVodeSetLinearSolver(cv, LS.get(), A.get()), "CVodeSetLinearSolver");
  check(CVodeSetJacFn(cv, jacobian_callback), "CVodeSetJacFn");
  check(CVodeSetMaxNumSteps(cv, c.numerics.max_steps), "CVodeSetMaxNumSteps");
  check(CVodeRootInit(cv, 2, root_callback), "CVodeRootInit");
  int directions[2] = {-1, -1}; // screen-out: the gap closing; equilibrium: growth falling
  check(CVodeSetRootDirection(cv, directions), "CVodeSetRootDirection");
  // Upwind advection puts eigenvalues near the imaginary axis, where BDF orders 3-5 are not
  // stable; CVODE's stability-limit detection lowers the order there (measured: 40 % fewer
  // steps on the field example than without it).
  check(CVodeSetStabLimDet(cv, SUNTRUE), "CVodeSetStabLimDet");
  // The avalanche and threshold switches make Newton's job harder than CVODE's defaults assume
  // (3 iterations, Jacobian kept 50 steps): measured on the paper slot, 6 iterations and a
  // fresh Jacobian every 10 steps halve the steps (1208 -> 574) and the wall time.
  check(CVodeSetMaxNonlinIters(cv, 6), "CVodeSetMaxNonlinIters");
  check(CVodeSetJacEvalFrequency(cv, 10), "CVodeSetJacEvalFrequency");

  SimulationResult res;
  res.x.resize(N);
  for (int i = 0; i < N; ++i) res.x[i] = model.x_center(i);
  res.status = "completed";

  // Output times: the interval grid, the stage ends and any extra times, sorted and unique.
  std::vector<double> outs;
  for (double t = c.numerics.output_interval; t < t_end * (1 - 1e-12); t += c.numerics.output_interval)
    outs.push_back(t);
  for (double t : model.stage_ends()) outs.push_back(t);
  for (double t : options.extra_output_times)
    if (t > 0 && t <= t_end) outs.push_back(t);
  std::sort(outs.begin(), outs.end());
  outs.erase(std::unique(outs.begin(), outs.end(), [&](double a, double b) { return b - a < 1e-12 * t_end; }),
             outs.end());

  res.snapshots.push_back(take_snapshot(model, c, res.x, yp, 0.0, 0));
  SolverStats acc;
  auto add_stats = [&] {
    const auto counter = [&](int (*getter)(void*, long*), const char* name) {
      long v = 0;
      check_get(getter(cv, &v), name);
      return v;
    };
    acc.steps += counter(CVodeGetNumSteps, "CVodeGetNumSteps");
    acc.rhs_evals += counter(CVodeGetNumRhsEvals, "CVodeGetNumRhsEvals");
    acc.jacobian_evals += counter(CVodeGetNumJacEvals, "CVodeGetNumJacEvals");
    acc.linear_setups += counter(CVodeGetNumLinSolvSetups, "CVodeGetNumLinSolvSetups");
    acc.error_test_failures += counter(CVodeGetNumErrTestFails, "CVodeGetNumErrTestFails");
    acc.nonlinear_iterations += counter(CVodeGetNumNonlinSolvIters, "CVodeGetNumNonlinSolvIters");
    acc.nonlinear_failures += counter(CVodeGetNumNonlinSolvConvFails, "CVodeGetNumNonlinSolvConvFails");
    acc.root_evals += counter(CVodeGetNumGEvals, "CVodeGetNumGEvals");
    check_get(CVodeGetLastStep(cv, &acc.last_step), "CVodeGetLastStep");
  };
  auto fail = [&](int flag, double t) {
    // Name the cell whose local error dominates the failed step.
    VectorPtr ele(N_VNew_Serial(n, ctx.get())), w(N_VNew_Serial(n, ctx.get()));
    std::string where = "";
    if (CVodeGetEstLocalErrors(cv, ele.get()) == CV_SUCCESS && CVodeGetErrWeights(cv, w.get()) == CV_SUCCESS) {
      const double* e = N_VGetArrayPointer(ele.get());
      const double* wt = N_VGetArrayPointer(w.get());
      sunindextype worst = 0;
      for (sunindextype k = 1; k < n; ++k)
        if (std::abs(e[k] * wt[k]) > std::abs(e[worst] * wt[worst])) worst = k;
      const int per = model.per_cell();
      constexpr const char* kVariable[3] = {"bank height", "suspension", "suspension's mean height"};
      if (worst < per * N)
        where = fmt::format(", worst in cell {} of {} (x = {:.4g} m, variable {})", worst / per + 1, N,
                            model.x_center(static_cast<int>(worst / per)), kVariable[worst % per]);
      else
        where = ", worst in the mass-balance counters";
    }
    throw SolverError(fmt::format("CVODE failed at t = {:.6g} s (flag {}{}): {}", t, flag, where,
                                  ud.last_message.empty() ? "no message" : ud.last_message));
  };

  auto last_progress = wall0;
  double t = 0.0;
  bool stop = false;
  std::size_t next_out = 0;
  const std::span<const double> ends = model.stage_ends();
  for (std::size_t k = 0; k < ends.size() && !stop; ++k) {
    const double t_stage = ends[k];
    // Arm the equilibrium event with this stage's instant estimate, if it pumps proppant.
    const EquilibriumEstimate est = set_stage(ud, model, c, static_cast<int>(k), t);
    ud.equilibrium_armed = ud.forcing.Q * ud.forcing.c_in > 0 && est.regime == EquilibriumRegime::bank &&
                           est.time_to_equilibrium > 0;
    if (k > 0 && ud.equilibrium_armed &&
        equilibrium_function(ud, std::span<const double>(yp, static_cast<std::size_t>(n))) < 0) {
      // The stage starts at its equilibrium already: no crossing will come; record it now.
      ud.equilibrium_armed = false;
      if (!res.equilibrium_time) res.equilibrium_time = t;
      res.events.push_back({t, "equilibrium", fmt::format("stage {} starts at equilibrium (h_eq = {:.4g} m)", k + 1,
                                                          ud.h_eq)});
    }
    if (k > 0) {
      add_stats();
      check(CVodeReInit(cv, t, y.get()), "CVodeReInit");
      acc.reinits++;
      res.events.push_back({t, "stage", fmt::format("stage {} '{}' begins", k + 1, c.schedule[k].name)});
    }
    check(CVodeSetStopTime(cv, t_stage), "CVodeSetStopTime");
    while (next_out < outs.size() && outs[next_out] <= t_stage * (1 + 1e-12) && !stop) {
      const double tout = std::min(outs[next_out], t_stage);
      // Integrate in chunks so progress can be shown on long runs.
      const double chunk = std::max((tout - t) / 20.0, 1e-300);
      while (t < tout * (1 - 1e-14) && !stop) {
        const double target = std::min(tout, t + chunk * (1 + 1e-9));
        double tret = t;
        const int flag = CVode(cv, target, y.get(), &tret, CV_NORMAL);
        if (flag < 0) fail(flag, tret);
        t = tret;
        if (flag == CV_ROOT_RETURN) {
          int found[2] = {0, 0};
          check_get(CVodeGetRootInfo(cv, found), "CVodeGetRootInfo");
          if (found[0]) {
            res.events.push_back({t, "screen-out", fmt::format("the bank reached {:.4g} m (slot top minus two "
                                                                "grains): the slot is plugged", model.plug_height())});
            res.status = "screen-out";
            res.snapshots.push_back(take_snapshot(model, c, res.x, yp, t, static_cast<int>(k)));
            stop = true;
          } else if (found[1] && ud.equilibrium_armed) {
            ud.equilibrium_armed = false;
            if (!res.equilibrium_time) res.equilibrium_time = t;
            res.events.push_back({t, "equilibrium", fmt::format("stage {}: crest growth below {:g} of h_eq / t_eq "
                                                                "(h_eq = {:.4g} m)",
                                                                k + 1, c.numerics.equilibrium_tolerance, ud.h_eq)});
            res.snapshots.push_back(take_snapshot(model, c, res.x, yp, t, static_cast<int>(k)));
            if (c.numerics.stop_at_equilibrium) {
              res.status = "equilibrium";
              stop = true;
            }
          }
        }
        const auto now = std::chrono::steady_clock::now();
        if (options.progress && now - wall0 > std::chrono::seconds(1) &&
            now - last_progress > std::chrono::milliseconds(500)) {
          long steps = 0;
          check_get(CVodeGetNumSteps(cv, &steps), "CVodeGetNumSteps");
          options.progress(t, t_end, acc.steps + steps);
          last_progress = now;
        }
      }
      if (!stop) res.snapshots.push_back(take_snapshot(model, c, res.x, yp, t, static_cast<int>(k)));
      ++next_out;
    }
  }
  add_stats();
  acc.rhs_evals_jacobian = ud.jacobian_rhs_evals;
  res.stats = acc;
  res.end_time = t;

  const double scale = c.slot.aperture * c.proppant.density; // m^2 per aperture -> kg
  std::span<const double> ys(yp, static_cast<std::size_t>(n));
  res.balance.injected = yp[model.injected_index()] * scale;
  res.balance.flowed_out = yp[model.outflow_index()] * scale;
  res.balance.bed = model.bed_volume(ys) * scale;
  res.balance.suspended = model.suspended_volume(ys) * scale;
  const double resid = res.balance.injected - res.balance.bed - res.balance.suspended - res.balance.flowed_out;
  res.balance.relative_error = std::abs(resid) / std::max(res.balance.injected, 1e-300);
  if (res.balance.injected <= 0) res.balance.relative_error = 0.0;
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

} // namespace propdune::rom

namespace propdune::rom::detail {
namespace {

/// The pieces simulate() builds for stage k, for the hooks below.
struct Harness {
  ContextPtr ctx;
  UserData ud;
  sunindextype n;
  Harness(const SlotModel& model, const Case& c, int stage) {
    SUNContext raw = nullptr;
    if (SUNContext_Create(nullptr, &raw) != 0) throw SolverError("SUNContext_Create failed");
    ctx.reset(raw);
    n = static_cast<sunindextype>(model.state_size() + 1);
    if (stage < 0 || stage >= static_cast<int>(c.schedule.size()))
      throw InputError(fmt::format("stage {} does not exist (1 .. {})", stage + 1, c.schedule.size()));
    init_user_data(ud, model, c, absolute_tolerances(model, c));
    const double t_from = stage > 0 ? model.stage_ends()[static_cast<std::size_t>(stage - 1)] : 0.0;
    set_stage(ud, model, c, stage, t_from);
  }
  VectorPtr vector(std::span<const double> v = {}) {
    VectorPtr p(N_VNew_Serial(n, ctx.get()));
    if (!p) throw SolverError("N_VNew_Serial failed");
    double* d = N_VGetArrayPointer(p.get());
    std::fill(d, d + n, 0.0);
    if (!v.empty()) {
      if (static_cast<sunindextype>(v.size()) != n)
        throw std::invalid_argument(fmt::format("a vector of {} values where the system has {}", v.size(), n));
      std::copy(v.begin(), v.end(), d);
    }
    return p;
  }
  /// The band Jacobian at y as the solver's callback builds it (and the callback's flag).
  MatrixPtr jacobian(std::span<const double> y, int* flag = nullptr) {
    VectorPtr yv = vector(y), f = vector(), t1 = vector(), t2 = vector(), t3 = vector();
    full_rhs(ud, y, std::span<double>(N_VGetArrayPointer(f.get()), static_cast<std::size_t>(n)));
    MatrixPtr J(SUNBandMatrix(n, ud.model->upper_bandwidth(), ud.model->lower_bandwidth(), ctx.get()));
    if (!J) throw SolverError("SUNBandMatrix failed");
    const int r = jacobian_callback(0.0, yv.get(), f.get(), J.get(), &ud, t1.get(), t2.get(), t3.get());
    if (flag) *flag = r;
    return J;
  }
};

} // namespace

std::size_t integrated_size(const SlotModel& model) { return static_cast<std::size_t>(model.state_size() + 1); }

void integrated_rhs(const SlotModel& model, const Case& c, int stage, std::span<const double> y,
                    std::span<double> ydot) {
  Harness h(model, c, stage);
  if (y.size() != integrated_size(model) || ydot.size() != y.size())
    throw std::invalid_argument("integrated_rhs: y and ydot need state_size() + 1 values");
  full_rhs(h.ud, y, ydot);
}

int rhs_flag(const SlotModel& model, const Case& c, int stage, std::span<const double> y) {
  Harness h(model, c, stage);
  VectorPtr yv = h.vector(y), f = h.vector();
  return rhs_callback(0.0, yv.get(), f.get(), &h.ud);
}

int jacobian_flag(const SlotModel& model, const Case& c, int stage, std::span<const double> y) {
  Harness h(model, c, stage);
  int flag = 0;
  h.jacobian(y, &flag);
  return flag;
}

std::vector<double> newton_jacobian(const SlotModel& model, const Case& c, int stage, std::span<const double> y) {
  Harness h(model, c, stage);
  const MatrixPtr J = h.jacobian(y);
  const auto n = h.n;
  std::vector<double> dense(static_cast<std::size_t>(n * n), 0.0);
  for (sunindextype j = 0; j < n; ++j)
    for (sunindextype i = std::max<sunindextype>(0, j - model.upper_bandwidth());
         i <= std::min<sunindextype>(n - 1, j + model.lower_bandwidth()); ++i)
      dense[static_cast<std::size_t>(i * n + j)] = SM_ELEMENT_B(J.get(), i, j);
  dense[static_cast<std::size_t>((n - 1) * n + h.ud.crest_col)] += h.ud.jac_zcrest;
  return dense;
}

std::vector<double> newton_solve(const SlotModel& model, const Case& c, int stage, std::span<const double> y,
                                 double gamma, std::span<const double> b) {
  Harness h(model, c, stage);
  const MatrixPtr M = h.jacobian(y);
  h.ud.crest_now = h.ud.crest_col; // the Newton iterate is y
  VectorPtr x = h.vector(), bv = h.vector(b);
  if (SUNMatScaleAddI(-gamma, M.get()) != 0) throw SolverError("SUNMatScaleAddI failed");
  SolverPtr LS(crest_band_solver(x.get(), M.get(), &h.ud, h.ctx.get()));
  if (!LS) throw SolverError("linear solver allocation failed");
  if (SUNLinSolInitialize(LS.get()) != 0 || SUNLinSolSetup(LS.get(), M.get()) != 0 ||
      SUNLinSolSolve(LS.get(), M.get(), x.get(), bv.get(), 0.0) != 0)
    throw SolverError("newton_solve: the band solver failed (singular matrix)");
  const double* xv = N_VGetArrayPointer(x.get());
  return {xv, xv + h.n};
}

} // namespace propdune::rom::detail
