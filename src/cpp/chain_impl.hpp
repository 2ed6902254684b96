// ski_pin's compiled kernel: the chain kernel's state and workspace, shared
// by its two units (chain.cpp: the closed-loop state and the rigid inverse
// dynamics; compliant.cpp: the compatible split of the elastic members).
// The methods are defined in those units, so each compiles only its own.
#pragma once

#include "kernel.hpp"
#include "pin_model.hpp"

#include <pinocchio/spatial.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>

struct Closure {
  int parent_frame, child_frame, parent_joint, child_joint, rows;
};

// An elastic member (compliance.member_segment): a straight Euler-Bernoulli bar
// along z of its joint's frame, loaded at its known end.
struct Member {
  int joint, loaded_by;  // joint ids: the member's body, and the joint loading its known end
  bool known_start;
  double z_start, z_end, z_known, mass_start, mass_end, density;
  double C[6];  // compliance per length of (N, Vx, Vy, Mx, My, T); shear rigid
  int free_q;   // the q index of the joint giving its free length, or -1
  double free_offset;
};


struct ChainKernel::Impl {
 public:
  Impl(PyObject *model, PyObject *dyn_model, const ChainSpec &spec);

  // --- the state --------------------------------------------------------
  void seed(const Eigen::Ref<const Vec> &q);

  bool seeded() const { return seeded_; }

  void set_load(const Eigen::Ref<const Vec> &w);

  // One sample: q from the pose (Newton), v, a, and the dynamics.
  void step(const double *pose, const double *twist, const double *accel);

  // The state and dynamics at a given closed q (the batch route).
  void at(const double *q, const double *pose, const double *twist, const double *accel);

  // --- the compliant split (compliance.compliant_inverse_dynamics) ----------
  // One row per member: joint id, known-joint id, known end (1 start, 0 end),
  // z_start, z_end [m], EA [N], EI, GJ [N m^2], mass_start, mass_end [m],
  // line density [kg/m], z_known [m], free-length q index (-1: fixed), offset [m].
  void set_members(const std::vector<MemberSpec> &members, int n_stations);

  // The compatible split at the current sample (after step or at): sample 0
  // of a run fixes the null-space dimension, a later sample that differs is
  // a singular configuration.
  void compliant(size_t sample);

  bool has_members() const { return !members_.empty(); }
  int n_members() const { return (int)members_.size(); }
  int n_stations() const { return n_stations_; }
  const Vec &lam_c() const { return lam_c_; }
  const Vec &coef() const { return coef_; }
  const Vec6 &deflection() const { return deflection_; }
  const RowMat &react_joint_c() const { return react_joint_c_; }
  const RowMat &react_world_c() const { return react_world_c_; }
  const RowMat &member_st() const { return member_st_; }
  const RowMat &member_f() const { return member_f_; }
  const RowMat &member_end() const { return member_end_; }

  // --- accessors ----------------------------------------------------------
  const Vec &q() const { return q_; }
  const Vec &v() const { return v_; }
  const Vec &a() const { return a_; }
  const Vec &u() const { return u_; }
  const Vec &lam() const { return lam_; }
  RowMat &react_joint() { return react_joint_; }
  RowMat &react_world() { return react_world_; }
  const RowMat &f0() const { return f0_; }
  const RowMat &placements() const { return placements_; }
  Mat Jc() const { return A_.topRows(nc_); }
  double residual() const { return residual_; }
  double pos_err() const { return pos_err_; }
  double vel_err() const { return (A_.topRows(nc_) * v_).cwiseAbs().maxCoeff(); }
  double acc_err() const { return nc_ ? (A_.topRows(nc_) * a_ + drift_).cwiseAbs().maxCoeff() : 0.0; }
  int newton_iterations() const { return iterations_; }
  bool fallback() const { return fallback_; }
  int n_reactions() const { return n_react_; }
  int nc() const { return nc_; }
  int n_act() const { return (int)act_v_.size(); }
  const std::string &label() const { return label_; }
  const std::vector<std::string> &act_names() const { return act_names_; }

 private:
  bool holds(int i, int j) const;  // is joint j in joint i's subtree?

  // Closure rows of A (and their residual F) at q_; fills data_ with FK and
  // the joint Jacobians. With newton, the Newton Jacobian too.
  void closure_pass(bool jacobian_only, bool fk_done = false);

  // The exact Jacobian of the closure residuals (after closure_pass): only
  // when Newton has to step.
  void closure_newton_rows();

  // Closure and end-effector residuals only (forward kinematics, no Jacobians).
  void residual_pass();

  // The end effector's residual in world axes: [p - p_target; log3(R R_target^T)],
  // whose Jacobian is close to the LOCAL_WORLD_ALIGNED frame Jacobian (the
  // end-effector rows of A): the previous sample's factorisation of A serves as a
  // chord for the next sample's first iterations.
  void ee_residual(const pin::SE3 &oE);

  // Whether the motion is smooth enough at this sample for the predictor:
  // the target moved by about as much as at the last sample.
  bool predictable(const Vec6 &p) const;

  void newton(bool predict = false);

  // The last sample's A solved for a residual: the passive split (closure
  // rows restricted to the independent ones) or the QR of A.
  // (Into the workspace: no allocation on the split's path.)
  void chord(const Vec &F, Vec &dq);

  // A x = b by the passive split (b: closure rows, then the end effector's six;
  // after rates factorised it).
  void split_solve(const Vec &b, Vec &x);

  // q <- q (+) (-dq), through the workspace.
  void step_back(const Vec &dq);

  void check_strokes();

  void spatial_targets(const double *pose, const double *tw, const double *ac);

  // The independent closure rows (structural: chosen once, at the first
  // configuration) and whether the passive split applies: rank = passive
  // count, and as many actuators as end-effector coordinates.
  void choose_rows();

  // v and a. With the passive split (state_solve.PassiveSplit): P = J_sp^-1,
  // K = -P J_sa, (J_Ea + J_Ep K) v_a = v_E, v_p = K v_a; one 9x9 and one 6x6
  // factorisation, and P serves the multipliers. Else a QR of A.
  void rates();

  void dynamics();

  void actuation();

  // The passive split's reduction of the redundant rows (once per sample):
  // Cr = J_rp J_sp^-1 (kr, ns) and the LDLT of I + Cr Cr^T.
  void prepare_redundant();

  // [S, J^T][u; lam] = tau with the minimum-norm lam (actuation.solve_actuation);
  // false when the complete orthogonal decomposition had to serve.
  bool solve_multipliers(const Vec &tau, Vec &u, Vec &lam, double &residual);

  // solve_multipliers for the columns of T at once (one pass through the
  // passive split); a column the split leaves a residual on is redone alone.
  void multipliers_block(const Mat &T, Mat &Lam);

  // Each closure's frame (its parent side, world) at the sample.
  void closure_frames();

  // The closures' wrenches of multipliers lam at the world origin, world axes.
  void closure_world(const Vec &lam, std::vector<Vec6> &w) const;

  // The closures' share of joint i's wrench (joint frame) for world wrenches w.
  Vec6 closure_share(int i, const std::vector<Vec6> &w) const;

  // Every joint's and closure's reaction for multipliers lam: joint frames
  // and world axes (reactions.reactions_from).
  void reactions_for(const Vec &lam, RowMat &joint, RowMat &world);

  void reactions();

  // One member's load cases and fields at the Gauss stations.
  struct Field {
    Vec6 W0, Wu[6];
    std::vector<Vec6> Wn, F0, U[6];
    std::vector<std::vector<Vec6>> D;
    std::vector<double> z, w;
    Vec3 L0, L1;
    double z0 = 0.0, z1 = 0.0;
  };

  pin::Model model_, dyn_;
  pin::Data data_, dyn_data_;
  std::vector<Member> members_;
  std::vector<Field> fields_;
  int n_stations_ = 11, k_null_ = -1;
  bool cr_ready_ = false;
  Mat Cr_;
  Eigen::LDLT<Mat> small_;
  std::vector<Mat3> Rc_;
  std::vector<Vec3> pc_;
  std::vector<Vec6> wbuf_;
  std::vector<std::vector<Vec6>> null_w_;
  std::vector<Vec6> unit_w_[6];
  Mat unit_lam_;
  pin::Force unit_body_[6];
  Mat6x Jw_;
  Vec lam_c_, coef_;
  Vec6 deflection_ = Vec6::Zero();
  RowMat react_joint_c_, react_world_c_, member_st_, member_f_, member_end_;
  std::vector<Closure> closures_;
  int nc_ = 0, ee_frame_, ee_joint_ = 0, n_react_ = 0, iterations_ = 0;
  std::vector<int> act_v_, act_q_, pas_v_;
  std::vector<std::string> act_names_;
  Vec lower_, upper_;
  bool velocity_products_, inertia_, seeded_ = false, fallback_ = false, have_chord_ = false;
  bool rows_chosen_ = false, split_ = false, used_split_ = false, keep_tree_ = true;
  std::vector<int> rows_, red_;
  Mat Js_p_, Js_a_, JE_a_, JE_p_, K_;
  Eigen::PartialPivLU<Mat> lu_p_, lu_pt_, lu_e_;
  // Workspace of the hot path (sized once: no allocation per sample).
  Vec rhs_, ws_s_, ws_y_, ws_p_, ws_r_, ws_x_, ws_dq_, ws_q_, ws_tp_, ws_mu_, ws_z_, ws_k_, ws_k2_,
      ws_res_;
  Mat ws_E_;
  // The last two converged samples of step (the predictor's history).
  Vec q_old_, q_older_;
  Vec6 pose_old_ = Vec6::Zero(), pose_older_ = Vec6::Zero();
  int history_ = 0;
  std::string label_;
  std::vector<std::vector<double>> sign_;
  pin::SE3 target_;
  Vec q_, v_, a_, tau_, F_, u_, lam_, drift_, zero_;
  Vec6 vE_, aE_, load_;
  Mat A_, Jnewton_, JE_, JEl_;
  Mat6x J1_, J2_;
  std::vector<pin::SE3> rel_;
  std::vector<Mat6x> blocks_;
  RowMat react_joint_, react_world_, f0_, placements_;
  std::vector<pin::Force> fext_;  // what rnea takes (aligned_vector is deprecated)
  // A and the Newton Jacobian have full column rank: no pivoting needed.
  Eigen::HouseholderQR<Mat> qr_, qr_newton_;
  Eigen::ColPivHouseholderQR<Mat> qr_p_;
  double residual_ = 0.0, pos_err_ = 0.0;
};
