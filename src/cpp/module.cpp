// ski_pin's compiled kernel: the Python bindings (nanobind). The chain
// kernel (chain.cpp) and the simulation (sim.cpp) do the work; this unit
// passes arrays and turns the kernel's errors into ski_pin's exceptions.

#include "bind.hpp"

#include <nanobind/stl/optional.h>


#include <algorithm>
#include <cmath>
#include <string>
#include <chrono>
#include <sstream>

// Held for the process lifetime (never released: no decref after finalisation).
static nb::handle g_stroke_error, g_convergence_error, g_input_error, g_singular_error,
    g_asarray;
nb::handle g_diverged_error;

[[noreturn]] void type_error(const std::string &msg) { throw nb::type_error(msg.c_str()); }

// A float64 numpy array of ``shape`` that owns its buffer, zeroed unless
// ``filled`` (the caller writes every element: no memset of large batches).
nb::ndarray<double, nb::numpy> new_array(std::initializer_list<size_t> shape, bool filled) {
  size_t total = 1;
  for (size_t x : shape) total *= x;
  double *buf = filled ? new double[total] : new double[total]();
  nb::capsule owner(buf, [](void *p) noexcept { delete[] (double *)p; });
  std::vector<size_t> sh(shape);
  return nb::ndarray<double, nb::numpy>(buf, sh.size(), sh.data(), owner);
}

// Any array-like as a C-contiguous float64 array (no copy when it is one).
In as_in(nb::handle h, const char *what, nb::object &keep) {
  In out;
  if (nb::try_cast<In>(h, out, false)) return out;
  try {
    keep = g_asarray(h, "float64");
  } catch (nb::python_error &e) {
    input_error(std::string(what) + " must be an array of numbers [m, rad ...]");
  }
  if (!nb::try_cast<In>(keep, out, false)) input_error(std::string(what) + " must be numbers");
  return out;
}

// A group of chains solved in one call: one chain, or several (a machine's two legs).
// inverse_dynamics returns the same array object every call (a view of the
// kernel's buffer, overwritten by the next call): no allocation per call.
class RealTime {
 public:
  RealTime(std::vector<ChainKernel *> chains, nb::object seeder, bool squeeze)
      : chains_(chains), seeder_(seeder), squeeze_(squeeze && chains.size() == 1) {
    if (chains_.empty()) input_error("no chains");
    for (auto *c : chains_) {
      if (c->n_act() != chains_[0]->n_act() || c->n_reactions() != chains_[0]->n_reactions() ||
          c->nc() != chains_[0]->nc())
        input_error("the chains of one real-time group must have the same shape");
    }
    const size_t n = chains_.size(), na = chains_[0]->n_act(), nr = chains_[0]->n_reactions(),
                 nc = chains_[0]->nc();
    u_.assign(n * na, 0.0);
    lam_.assign(n * nc, 0.0);
    react_.assign(n * nr * 6, 0.0);
  }

  // pose, twist, accel: (n, 6) or, for one chain, (6,) -> forces (same shape).
  // Any other shape raises, even one with the right number of elements (a
  // (12,) or (3, 4) reshaped silently would be another motion).
  nb::object inverse_dynamics(nb::handle pose_h, nb::handle twist_h, nb::handle accel_h,
                              nb::handle load) {
    nb::object keep[3];
    In pose = rows(pose_h, "pose", "[m, rad]", keep[0]),
       twist = rows(twist_h, "twist", "[m/s, rad/s]", keep[1]),
       accel = rows(accel_h, "accel", "[m/s^2, rad/s^2]", keep[2]);
    if (!load.is_none()) set_loads(load);
    const size_t n = chains_.size();
    for (size_t i = 0; i < n; ++i)
      run(i, pose.data() + 6 * i, twist.data() + 6 * i, accel.data() + 6 * i);
    return forces();
  }

  // The world force [N] and moment [N m] at E per chain, in one of two
  // layouts: rows (n, 6) = [force, moment] (for one chain also (6,)), or the
  // pair (force, moment), each (n, 3) (for one chain also (3,)), which numpy
  // reads as (2, n, 3) (or (2, 3)). Any other shape raises.
  void set_loads(nb::handle load) {
    nb::object keep;
    In w = as_in(load, "load", keep);
    const size_t n = chains_.size();
    const bool pair = (w.ndim() == 3 && w.shape(0) == 2 && w.shape(1) == n && w.shape(2) == 3) ||
                      (n == 1 && w.ndim() == 2 && w.shape(0) == 2 && w.shape(1) == 3);
    if (!pair && !is_rows(w)) {
      std::ostringstream msg;
      msg << "load must be " << layout() << " rows [Fx, Fy, Fz, Mx, My, Mz] or a pair (force, "
          << "moment) of " << (n == 1 ? "(3,) or (1, 3)" : "(" + std::to_string(n) + ", 3)")
          << " arrays, world axes at E [N, N m]; got shape " << shape_text(w)
          << " (set_load(force, moment) takes the pair too)";
      input_error(msg.str());
    }
    check_finite(w, "load");
    for (size_t i = 0; i < n; ++i) {
      Vec wi(6);
      for (int k = 0; k < 6; ++k)
        wi[k] = pair ? w.data()[(k < 3 ? 0 : 3 * n) + 3 * i + k % 3] : w.data()[6 * i + k];
      chains_[i]->set_load(wi);
    }
  }

  nb::object forces() { return row_view(forces_, u_, chains_[0]->n_act()); }
  nb::object multipliers() { return row_view(lam_obj_, lam_, chains_[0]->nc()); }
  nb::object reactions() {
    if (!react_obj_.is_valid()) {
      const size_t n = chains_.size(), nr = chains_[0]->n_reactions();
      if (squeeze_) {
        react_obj_ = nb::cast(Arr2(react_.data(), {nr, 6}, nb::find(this)));
      } else {
        size_t shape[3] = {n, nr, 6};
        react_obj_ = nb::cast(
            nb::ndarray<double, nb::numpy, nb::ndim<3>>(react_.data(), 3, shape, nb::find(this)));
      }
    }
    return react_obj_;
  }
  size_t size() const { return chains_.size(); }

 private:
  // (n, 6), or (6,) and (1, 6) for one chain.
  bool is_rows(const In &a) const {
    const size_t n = chains_.size();
    return (a.ndim() == 2 && a.shape(0) == n && a.shape(1) == 6) ||
           (n == 1 && a.ndim() == 1 && a.shape(0) == 6);
  }
  std::string layout() const {
    const size_t n = chains_.size();
    return n == 1 ? "(6,) or (1, 6)" : "(" + std::to_string(n) + ", 6)";
  }
  static std::string shape_text(const In &a) {
    std::ostringstream s;
    s << "(";
    for (size_t d = 0; d < a.ndim(); ++d) s << (d ? ", " : "") << a.shape(d);
    s << (a.ndim() == 1 ? ",)" : ")");
    return s.str();
  }
  static void check_finite(const In &a, const char *what) {
    for (size_t k = 0; k < a.size(); ++k)
      if (!std::isfinite(a.data()[k])) {
        std::ostringstream msg;
        msg << what << " element " << k << " is " << a.data()[k] << ": every number must be finite";
        input_error(msg.str());
      }
  }
  // One of pose, twist, accel as checked rows (see inverse_dynamics).
  In rows(nb::handle h, const char *what, const char *units, nb::object &keep) {
    In a = as_in(h, what, keep);
    if (!is_rows(a)) {
      std::ostringstream msg;
      msg << what << " must be " << layout() << " rows, one per chain, of x, y, z, alpha, beta, "
          << "gamma " << units << "; got shape " << shape_text(a);
      input_error(msg.str());
    }
    check_finite(a, what);
    return a;
  }

  void run(size_t i, const double *pose, const double *twist, const double *accel) {
    ChainKernel &c = *chains_[i];
    for (int attempt = 0; attempt < 2; ++attempt) {
      try {
        if (!c.seeded()) {
          Vec p = Eigen::Map<const Vec>(pose, 6);
          nb::object q = seeder_(i, nb::cast(p));  // the closed form, once
          c.seed(nb::cast<Vec>(q));
        }
        c.step(pose, twist, accel);
        break;
      } catch (const NewtonError &e) {
        if (attempt == 1) {
          nb::object err = g_convergence_error(
              (c.label().empty() ? std::string("") : c.label() + " ") +
                  "loop closure (compiled kernel)",
              e.iterations, e.residual, 1e-12);
          PyErr_SetObject(g_convergence_error.ptr(), err.ptr());
          throw nb::python_error();
        }
      } catch (const StrokeError &e) {
        nb::object err = g_stroke_error(e.actuator, 0, nb::none(), e.value, e.lower, e.upper,
                                        c.label().empty() ? nb::none() : nb::cast(c.label()));
        PyErr_SetObject(g_stroke_error.ptr(), err.ptr());
        throw nb::python_error();
      }
    }
    const size_t na = c.n_act(), nc = c.nc(), nr = c.n_reactions();
    std::copy(c.u().data(), c.u().data() + na, u_.data() + i * na);
    std::copy(c.lam().data(), c.lam().data() + nc, lam_.data() + i * nc);
    std::copy(c.react_world().data(), c.react_world().data() + nr * 6, react_.data() + i * nr * 6);
  }

  // A view of buf, (width,) for one chain or (n, width), made once.
  nb::object row_view(nb::object &cache, std::vector<double> &buf, size_t width) {
    if (!cache.is_valid()) {
      if (squeeze_)
        cache = nb::cast(Arr1(buf.data(), {width}, nb::find(this)));
      else
        cache = nb::cast(Arr2(buf.data(), {chains_.size(), width}, nb::find(this)));
    }
    return cache;
  }

  std::vector<ChainKernel *> chains_;
  nb::object seeder_;
  bool squeeze_;
  std::vector<double> u_, lam_, react_;
  nb::object forces_, lam_obj_, react_obj_;
};

// What a batch call returns: every output the numpy route makes, one row
// per sample; the compliant fields only with ``compliant`` (else None).
using Out = nb::ndarray<double, nb::numpy>;
struct BatchResult {
  Out v, a, u, lam, reactions_joint, reactions_world, f0, placements, closure_jacobians, residual,
      closure_position_error, closure_velocity_error, closure_acceleration_error;
  std::optional<Out> lam_c, reactions_joint_c, reactions_world_c, deflection, coefficients,
      member_stations, member_forces, member_end;
};

// Batch over samples at given closed q. The outputs are allocated first and
// the samples run with the GIL released (only C++ inside: errors are C++
// exceptions, raised in Python once the GIL is back), so threads, each with
// its own kernel (one chain data per thread), run in parallel.
BatchResult batch(ChainKernel &k, In2 q, In2 pose, In2 twist, In2 accel, In2 load,
                  bool compliant) {
  const size_t n = q.shape(0);
  if (pose.shape(0) != n || twist.shape(0) != n || accel.shape(0) != n ||
      (load.shape(0) != n && load.shape(0) != 0))
    input_error("batch: every input needs one row per sample");
  if ((size_t)q.shape(1) != k.q().size() || pose.shape(1) != 6 || twist.shape(1) != 6 ||
      accel.shape(1) != 6 || (load.shape(0) && load.shape(1) != 6))
    input_error("batch: q needs nq columns; pose, twist, accel and load six");
  if (compliant && !k.has_members()) input_error("batch: the kernel has no elastic members");
  const size_t nv = k.v().size(), na = k.n_act(), nc = k.nc(), nr = k.n_reactions(),
               nj = k.f0().rows();
  auto V = new_array({n, nv}, true), Aa = new_array({n, nv}, true), U = new_array({n, na}, true),
       L = new_array({n, nc}, true), RJ = new_array({n, nr, 6}, true),
       RW = new_array({n, nr, 6}, true), F0 = new_array({n, nj, 6}, true),
       PL = new_array({n, nj, 4, 4}, true), JC = new_array({n, nc, nv}, true),
       RES = new_array({n}, true), PE = new_array({n}, true), VE = new_array({n}, true),
       AE = new_array({n}, true);
  const size_t nm = compliant ? k.n_members() : 0, S = compliant ? k.n_stations() : 0;
  const size_t nc_c = compliant ? nc : 0, nr_c = compliant ? nr : 0, n_c = compliant ? n : 0;
  auto LC = new_array({n_c, nc_c}, true), RJC = new_array({n_c, nr_c, 6}, true),
       RWC = new_array({n_c, nr_c, 6}, true), DEF = new_array({n_c, 6}, true),
       MST = new_array({n_c, nm, S}, true), MF = new_array({n_c, nm, S, 6}, true),
       MEND = new_array({n_c, nm, 6}, true);
  std::vector<double> coef;  // (n, kn): kn is known after the first sample
  size_t kn = 0, failed_at = 0;
  bool singular = false;
  SingularError why(0, 0);
  {
    // Every element of every output is written below (filled: no memset).
    nb::gil_scoped_release release;
    try {
      for (size_t i = 0; i < n; ++i) {
        failed_at = i;
        if (load.shape(0) == n) k.set_load(Eigen::Map<const Vec>(load.data() + 6 * i, 6));
        k.at(q.data() + i * q.shape(1), pose.data() + 6 * i, twist.data() + 6 * i,
             accel.data() + 6 * i);
        std::copy(k.v().data(), k.v().data() + nv, V.data() + i * nv);
        std::copy(k.a().data(), k.a().data() + nv, Aa.data() + i * nv);
        std::copy(k.u().data(), k.u().data() + na, U.data() + i * na);
        std::copy(k.lam().data(), k.lam().data() + nc, L.data() + i * nc);
        std::copy(k.react_joint().data(), k.react_joint().data() + nr * 6, RJ.data() + i * nr * 6);
        std::copy(k.react_world().data(), k.react_world().data() + nr * 6, RW.data() + i * nr * 6);
        std::copy(k.f0().data(), k.f0().data() + nj * 6, F0.data() + i * nj * 6);
        std::copy(k.placements().data(), k.placements().data() + nj * 16,
                  PL.data() + i * nj * 16);
        Eigen::Map<RowMat>(JC.data() + i * nc * nv, nc, nv) = k.Jc();
        RES.data()[i] = k.residual();
        PE.data()[i] = k.pos_err();
        VE.data()[i] = k.vel_err();
        AE.data()[i] = k.acc_err();
        if (!compliant) continue;
        k.compliant(i);
        if (i == 0) {
          kn = k.coef().size();
          coef.resize(n * kn);
        }
        std::copy(k.lam_c().data(), k.lam_c().data() + nc, LC.data() + i * nc);
        std::copy(k.react_joint_c().data(), k.react_joint_c().data() + nr * 6,
                  RJC.data() + i * nr * 6);
        std::copy(k.react_world_c().data(), k.react_world_c().data() + nr * 6,
                  RWC.data() + i * nr * 6);
        std::copy(k.deflection().data(), k.deflection().data() + 6, DEF.data() + i * 6);
        std::copy(k.coef().data(), k.coef().data() + kn, coef.data() + i * kn);
        std::copy(k.member_st().data(), k.member_st().data() + nm * S, MST.data() + i * nm * S);
        std::copy(k.member_f().data(), k.member_f().data() + nm * S * 6,
                  MF.data() + i * nm * S * 6);
        std::copy(k.member_end().data(), k.member_end().data() + nm * 6,
                  MEND.data() + i * nm * 6);
      }
    } catch (const SingularError &e) {
      singular = true;
      why = e;
    } catch (...) {
      if (load.shape(0) == n) k.set_load(Vec::Zero(6));
      throw;
    }
    if (load.shape(0) == n) k.set_load(Vec::Zero(6));
  }
  if (singular) {
    std::ostringstream msg;
    msg << "closure Jacobian rank " << why.rank << " at sample " << failed_at << " differs from "
        << why.expected << " at sample 0: the motion passes a singular configuration";
    PyErr_SetString(g_singular_error.ptr(), msg.str().c_str());
    throw nb::python_error();
  }
  BatchResult out{V, Aa, U, L, RJ, RW, F0, PL, JC, RES, PE, VE, AE};
  if (compliant) {
    out.lam_c = LC; out.reactions_joint_c = RJC; out.reactions_world_c = RWC;
    out.deflection = DEF;
    if (n) {
      auto COEF = new_array({n, kn}, true);
      std::copy(coef.begin(), coef.end(), COEF.data());
      out.coefficients = COEF;
    }
    out.member_stations = MST; out.member_forces = MF; out.member_end = MEND;
  }
  return out;
}

NB_MODULE(_kernel, m) {
  m.doc() = "ski_pin's compiled kernel on Pinocchio (see ski_pin.engine.kernel).";
  m.attr("PIN_VERSION") = pin_version();
  // The kernels live as long as their mechanisms' caches, some until exit.
  nb::set_leak_warnings(false);
  nb::module_ exc = nb::module_::import_("ski_pin.exceptions");
  g_stroke_error = nb::object(exc.attr("StrokeLimitError")).release();
  g_convergence_error = nb::object(exc.attr("ConvergenceError")).release();
  g_input_error = nb::object(exc.attr("InputError")).release();
  g_diverged_error = nb::object(exc.attr("SimulationDivergedError")).release();
  g_singular_error = nb::object(exc.attr("SingularConfigurationError")).release();
  g_asarray = nb::object(nb::module_::import_("numpy").attr("ascontiguousarray")).release();
  nb::register_exception_translator([](const std::exception_ptr &p, void *) {
    try {
      std::rethrow_exception(p);
    } catch (const InputFailure &e) {
      PyErr_SetString(g_input_error.ptr(), e.what());
    }
  });

  nb::class_<ClosureSpec>(m, "ClosureSpec", "One loop closure: frame ids and rows (6 or 3).")
      .def(nb::init<>())
      .def("__init__",
           [](ClosureSpec *self, int parent_frame, int child_frame, int rows) {
             new (self) ClosureSpec{parent_frame, child_frame, rows};
           },
           nb::arg("parent_frame"), nb::arg("child_frame"), nb::arg("rows") = 6)
      .def_rw("parent_frame", &ClosureSpec::parent_frame)
      .def_rw("child_frame", &ClosureSpec::child_frame)
      .def_rw("rows", &ClosureSpec::rows);
  nb::class_<ChainSpec>(m, "ChainSpec",
                        "What the kernel needs of a chain besides its Pinocchio models.")
      .def(nb::init<>())
      .def_rw("closures", &ChainSpec::closures)
      .def_rw("end_effector_frame", &ChainSpec::end_effector_frame)
      .def_rw("actuated_v", &ChainSpec::actuated_v)
      .def_rw("actuated_q", &ChainSpec::actuated_q)
      .def_rw("actuator_names", &ChainSpec::actuator_names)
      .def_rw("lower", &ChainSpec::lower)
      .def_rw("upper", &ChainSpec::upper)
      .def_rw("velocity_products", &ChainSpec::velocity_products)
      .def_rw("inertia", &ChainSpec::inertia)
      .def_rw("label", &ChainSpec::label);
  nb::class_<MemberSpec>(m, "MemberSpec", "An elastic member of the compliant split.")
      .def(nb::init<>())
      .def_rw("joint", &MemberSpec::joint)
      .def_rw("loaded_by", &MemberSpec::loaded_by)
      .def_rw("known_start", &MemberSpec::known_start)
      .def_rw("z_start", &MemberSpec::z_start)
      .def_rw("z_end", &MemberSpec::z_end)
      .def_rw("z_known", &MemberSpec::z_known)
      .def_rw("EA", &MemberSpec::EA)
      .def_rw("EI", &MemberSpec::EI)
      .def_rw("GJ", &MemberSpec::GJ)
      .def_rw("mass_start", &MemberSpec::mass_start)
      .def_rw("mass_end", &MemberSpec::mass_end)
      .def_rw("line_density", &MemberSpec::line_density)
      .def_rw("free_q", &MemberSpec::free_q)
      .def_rw("free_offset", &MemberSpec::free_offset);
  nb::class_<BatchResult>(m, "BatchResult", "Every output of a batch call, one row a sample.")
      .def_prop_ro("v", [](const BatchResult &r) { return r.v; }, nb::rv_policy::automatic)
      .def_prop_ro("a", [](const BatchResult &r) { return r.a; }, nb::rv_policy::automatic)
      .def_prop_ro("u", [](const BatchResult &r) { return r.u; }, nb::rv_policy::automatic)
      .def_prop_ro("lam", [](const BatchResult &r) { return r.lam; }, nb::rv_policy::automatic)
      .def_prop_ro("reactions_joint", [](const BatchResult &r) { return r.reactions_joint; }, nb::rv_policy::automatic)
      .def_prop_ro("reactions_world", [](const BatchResult &r) { return r.reactions_world; }, nb::rv_policy::automatic)
      .def_prop_ro("f0", [](const BatchResult &r) { return r.f0; }, nb::rv_policy::automatic)
      .def_prop_ro("placements", [](const BatchResult &r) { return r.placements; }, nb::rv_policy::automatic)
      .def_prop_ro("closure_jacobians", [](const BatchResult &r) { return r.closure_jacobians; }, nb::rv_policy::automatic)
      .def_prop_ro("residual", [](const BatchResult &r) { return r.residual; }, nb::rv_policy::automatic)
      .def_prop_ro("closure_position_error", [](const BatchResult &r) { return r.closure_position_error; }, nb::rv_policy::automatic)
      .def_prop_ro("closure_velocity_error", [](const BatchResult &r) { return r.closure_velocity_error; }, nb::rv_policy::automatic)
      .def_prop_ro("closure_acceleration_error", [](const BatchResult &r) { return r.closure_acceleration_error; }, nb::rv_policy::automatic)
      .def_prop_ro("lam_c", [](const BatchResult &r) { return r.lam_c; }, nb::rv_policy::automatic)
      .def_prop_ro("reactions_joint_c", [](const BatchResult &r) { return r.reactions_joint_c; }, nb::rv_policy::automatic)
      .def_prop_ro("reactions_world_c", [](const BatchResult &r) { return r.reactions_world_c; }, nb::rv_policy::automatic)
      .def_prop_ro("deflection", [](const BatchResult &r) { return r.deflection; }, nb::rv_policy::automatic)
      .def_prop_ro("coefficients", [](const BatchResult &r) { return r.coefficients; }, nb::rv_policy::automatic)
      .def_prop_ro("member_stations", [](const BatchResult &r) { return r.member_stations; }, nb::rv_policy::automatic)
      .def_prop_ro("member_forces", [](const BatchResult &r) { return r.member_forces; }, nb::rv_policy::automatic)
      .def_prop_ro("member_end", [](const BatchResult &r) { return r.member_end; }, nb::rv_policy::automatic);

  nb::class_<ChainKernel>(m, "ChainKernel")
      .def("__init__",
           [](ChainKernel *self, nb::handle model, nb::handle dyn_model, const ChainSpec &spec) {
             new (self) ChainKernel(model.ptr(), dyn_model.ptr(), spec);
           },
           nb::arg("model"), nb::arg("dynamics_model"), nb::arg("spec"))
      .def("seed", &ChainKernel::seed, nb::arg("q"))
      .def("set_load", &ChainKernel::set_load, nb::arg("wrench"))
      .def("set_members", &ChainKernel::set_members, nb::arg("members"), nb::arg("n_stations"))
      .def_prop_ro("has_members", &ChainKernel::has_members)
      .def_prop_ro("n_stations", &ChainKernel::n_stations)
      .def_prop_ro("seeded", &ChainKernel::seeded)
      .def_prop_ro("q", &ChainKernel::q)
      .def_prop_ro("newton_iterations", &ChainKernel::newton_iterations)
      .def_prop_ro("fallback", &ChainKernel::fallback);

  nb::class_<RealTime>(m, "RealTime")
      .def(nb::init<std::vector<ChainKernel *>, nb::object, bool>(), nb::arg("chains"),
           nb::arg("seeder"), nb::arg("squeeze"), nb::keep_alive<1, 2>())
      .def("inverse_dynamics", &RealTime::inverse_dynamics, nb::arg("pose"), nb::arg("twist"),
           nb::arg("accel"), nb::arg("load") = nb::none())
      .def("_set_loads", &RealTime::set_loads, nb::arg("load"))
      .def_prop_ro("forces", &RealTime::forces)
      .def_prop_ro("multipliers", &RealTime::multipliers)
      .def_prop_ro("reactions", &RealTime::reactions)
      .def("__len__", &RealTime::size);

  m.def("batch", &batch, nb::arg("kernel"), nb::arg("q"), nb::arg("pose"), nb::arg("twist"),
        nb::arg("accel"), nb::arg("load"), nb::arg("compliant") = false);
  bind_simulator(m);
  // Seconds per step of the kernel alone (no Python in the loop): the
  // benchmark's measure of what the binding costs on top.
  m.def("_time_steps", [](ChainKernel &k, In2 pose, In2 twist, In2 accel, int repeat) {
    const size_t n = pose.shape(0);
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeat; ++r)
      for (size_t i = 0; i < n; ++i)
        k.step(pose.data() + 6 * i, twist.data() + 6 * i, accel.data() + 6 * i);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return dt / double(n * repeat);
  });
}
