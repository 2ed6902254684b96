// ski_pin's compiled kernel: what its translation units share.
//
// chain.cpp holds the chain kernel (the closed-loop state, the rigid inverse
// dynamics, the compliant split) on Pinocchio; sim.cpp the forward
// simulation; module.cpp the Python bindings. Only this header, Eigen's
// core and the standard library pass between them, so each unit compiles
// apart from the others' templates (the build's memory).
#pragma once

#include <Eigen/Core>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

struct _object;
typedef _object PyObject;

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Mat6x = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Bad input: throws InputFailure, which the binding raises in Python as
// ski_pin.exceptions.InputError with the message. A C++ exception, so the
// kernel may throw it while the GIL is released (batch calls).
struct InputFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};
[[noreturn]] inline void input_error(const std::string &msg) { throw InputFailure(msg); }
// A Python TypeError with the message (module.cpp).
[[noreturn]] void type_error(const std::string &msg);
// The Pinocchio version the kernel was compiled against (chain.cpp).
const char *pin_version();

// A stroke violation, raised in Python as ski_pin.exceptions.StrokeLimitError.
struct StrokeError : std::runtime_error {
  std::string actuator;
  double value, lower, upper;
  StrokeError(const std::string &a, double v, double lo, double hi)
      : std::runtime_error("stroke"), actuator(a), value(v), lower(lo), upper(hi) {}
};

// Newton did not converge (Python re-seeds from the closed form once).
struct NewtonError : std::runtime_error {
  double residual;
  int iterations;
  NewtonError(double r, int it) : std::runtime_error("newton"), residual(r), iterations(it) {}
};

// A motion passes a configuration where the redundancy changes.
struct SingularError : std::runtime_error {
  int rank, expected;
  SingularError(int r, int e) : std::runtime_error("singular"), rank(r), expected(e) {}
};

// One loop closure: frame ids of its parent (c1) and child (c2) frames, and
// its rows (6: a weld, 3: a point).
struct ClosureSpec {
  int parent_frame = 0, child_frame = 0, rows = 6;
};

// What the kernel needs of a chain besides its Pinocchio models: the typed
// description the Python side fills in (ski_pin.engine.kernel.chain_kernel).
struct ChainSpec {
  std::vector<ClosureSpec> closures;
  int end_effector_frame = 0;              // frame id
  std::vector<int> actuated_v, actuated_q;  // indices in v and q, actuator order
  std::vector<std::string> actuator_names;
  Vec lower, upper;                         // actuator bounds [m, rad]
  bool velocity_products = true, inertia = true;  // the Terms kept
  std::string label;                        // the chain's name in errors
};

// An elastic member as the compliant split reads it
// (ski_pin.engine.compliance.member_segment): a straight bar along z of its
// joint's frame, loaded at its known end.
struct MemberSpec {
  int joint = 0, loaded_by = 0;  // joint ids: the member's body; the joint at its known end
  bool known_start = true;       // the known end is the bar's start (else its end)
  double z_start = 0, z_end = 0, z_known = 0;  // along the bar [m]
  double EA = 0, EI = 0, GJ = 0;               // [N, N m^2, N m^2]
  double mass_start = 0, mass_end = 0, line_density = 0;  // [kg, kg, kg/m]
  int free_q = -1;               // q index of the joint giving its free length, or -1
  double free_offset = 0;        // [m]
};

// The kernel of one closed chain (see chain.cpp). The Python pin.Model
// objects are read through boost.python, the pin wheel's own converters.
class ChainKernel {
 public:
  ChainKernel(PyObject *model, PyObject *dyn_model, const ChainSpec &spec);
  ~ChainKernel();
  void seed(const Eigen::Ref<const Vec> &q);
  bool seeded() const;
  void set_load(const Eigen::Ref<const Vec> &w);
  void step(const double *pose, const double *twist, const double *accel);
  void at(const double *q, const double *pose, const double *twist, const double *accel);
  void set_members(const std::vector<MemberSpec> &members, int n_stations);
  void compliant(size_t sample);
  bool has_members() const;
  int n_members() const;
  int n_stations() const;
  const Vec &lam_c() const;
  const Vec &coef() const;
  const Vec6 &deflection() const;
  const RowMat &react_joint_c() const;
  const RowMat &react_world_c() const;
  const RowMat &member_st() const;
  const RowMat &member_f() const;
  const RowMat &member_end() const;
  const Vec &q() const;
  const Vec &v() const;
  const Vec &a() const;
  const Vec &u() const;
  const Vec &lam() const;
  RowMat &react_joint();
  RowMat &react_world();
  const RowMat &f0() const;
  const RowMat &placements() const;
  Mat Jc() const;
  double residual() const;
  double pos_err() const;
  double vel_err() const;
  double acc_err() const;
  int newton_iterations() const;
  bool fallback() const;
  int n_reactions() const;
  int nc() const;
  int n_act() const;
  const std::string &label() const;
  const std::vector<std::string> &act_names() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> p_;
};
