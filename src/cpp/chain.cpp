// ski_pin's compiled kernel, the chain: the closed-loop state and the rigid
// inverse dynamics with every reaction, per sample, on Pinocchio's C++ library.
//
// It computes exactly what the numpy route of ski_pin.engine computes
// (kinematics.solve_state, dynamics.inverse_dynamics, actuation, reactions):
//
//   1. q: Newton on the closures and the end-effector placement, warm-started from
//      the previous sample (the first one is seeded from Python);
//   2. v, a: [J_closures; J_E] x = [0; v_E] and [-drift; a_E - bias], one
//      column-pivoted QR serving both;
//   3. tau: RNEA with the end-effector load (the Terms variant's model and rates);
//   4. [S, J^T][u; lambda] = tau: the minimum-norm lambda from a QR of the
//      passive columns of J (rank(J_p) = rank(J)), the complete orthogonal
//      decomposition of [S, J^T] where that rank test fails;
//   5. every joint's and closure's reaction wrench.
//
// Steps 1 and 2's Newton are here; the rates, the dynamics, the
// multipliers and the reactions (2-5) are in chain_dynamics.cpp, a unit of
// its own (the build's memory). The Python pin.Model is read through
// pin_extract.cpp and copied once.

#include "chain_impl.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include <algorithm>
#include <cmath>

namespace {

Mat3 euler_xyz(double a, double b, double c) {
  return (Eigen::AngleAxisd(a, Vec3::UnitX()) * Eigen::AngleAxisd(b, Vec3::UnitY()) *
          Eigen::AngleAxisd(c, Vec3::UnitZ()))
      .toRotationMatrix();
}


}  // namespace

ChainKernel::Impl::Impl(PyObject *model, PyObject *dyn_model, const ChainSpec &spec)
    : model_(extract_model(model)), dyn_(extract_model(dyn_model)), data_(model_),
      dyn_data_(dyn_), ee_frame_(spec.end_effector_frame), act_v_(spec.actuated_v),
      act_q_(spec.actuated_q), act_names_(spec.actuator_names), lower_(spec.lower),
      upper_(spec.upper), velocity_products_(spec.velocity_products),
      inertia_(spec.inertia), label_(spec.label) {
  const int ee_frame = spec.end_effector_frame;
  const size_t na = act_v_.size();
  if (act_q_.size() != na || act_names_.size() != na || (size_t)lower_.size() != na ||
      (size_t)upper_.size() != na)
    input_error("the actuators' v and q indices, names and bounds differ in number");
  for (size_t i = 0; i < na; ++i)
    if (act_v_[i] < 0 || act_v_[i] >= model_.nv || act_q_[i] < 0 || act_q_[i] >= model_.nq)
      input_error("actuator index out of range: " + act_names_[i]);
  const int nv = model_.nv;
  if (dyn_.nv != nv || dyn_.nq != model_.nq)
    input_error("the dynamics model must be a variant of the kinematics model");
  if (ee_frame < 0 || ee_frame >= (int)model_.nframes)
    input_error("end-effector frame id out of range");
  nc_ = 0;
  for (const auto &c : spec.closures) {
    if (c.parent_frame < 0 || c.parent_frame >= (int)model_.nframes || c.child_frame < 0 ||
        c.child_frame >= (int)model_.nframes)
      input_error("closure frame id out of range");
    Closure k{c.parent_frame, c.child_frame, (int)model_.frames[c.parent_frame].parentJoint,
              (int)model_.frames[c.child_frame].parentJoint, c.rows};
    if (k.rows != 6 && k.rows != 3) input_error("closure rows must be 6 or 3");
    closures_.push_back(k);
    nc_ += k.rows;
  }
  std::vector<bool> is_act(nv, false);
  for (int i : act_v_) is_act.at(i) = true;
  for (int i = 0; i < nv; ++i)
    if (!is_act[i]) pas_v_.push_back(i);
  ee_joint_ = (int)model_.frames[ee_frame_].parentJoint;
  const int nj = model_.njoints;
  // sign[i][k]: +1 when joint i's subtree holds closure k's parent side, -1
  // for its child side (reactions.closure_wrenches: +lambda acts on the
  // child, so a joint carrying the child's side carries -lambda).
  sign_.assign(nj, std::vector<double>(closures_.size(), 0.0));
  for (int i = 1; i < nj; ++i)
    for (size_t k = 0; k < closures_.size(); ++k)
      sign_[i][k] = double(holds(i, closures_[k].parent_joint)) -
                    double(holds(i, closures_[k].child_joint));
  q_ = pin::neutral(model_);
  v_ = Vec::Zero(nv);
  a_ = Vec::Zero(nv);
  tau_ = Vec::Zero(nv);
  zero_ = Vec::Zero(nv);
  A_ = Mat::Zero(nc_ + 6, nv);
  Jnewton_ = Mat::Zero(nc_ + 6, nv);
  F_ = Vec::Zero(nc_ + 6);
  u_ = Vec::Zero(act_v_.size());
  lam_ = Vec::Zero(nc_);
  load_ = Vec6::Zero();
  n_react_ = nj - 1 + (int)closures_.size();
  react_joint_ = RowMat::Zero(n_react_, 6);
  react_world_ = RowMat::Zero(n_react_, 6);
  f0_ = RowMat::Zero(nj - 1, 6);
  placements_ = RowMat::Zero(nj - 1, 16);
  J1_ = Mat6x::Zero(6, nv);
  J2_ = Mat6x::Zero(6, nv);
}

void ChainKernel::Impl::seed(const Eigen::Ref<const Vec> &q) {
  if (q.size() != model_.nq) input_error("seed: q has the wrong size");
  q_ = q;
  seeded_ = true;
  have_chord_ = false;
  history_ = 0;
}

void ChainKernel::Impl::set_load(const Eigen::Ref<const Vec> &w) {
  if (w.size() != 6 || !w.allFinite())
    input_error("load must be 6 finite numbers: force [N], moment [N m] at E, world");
  load_ = w;
}

void ChainKernel::Impl::step(const double *pose, const double *twist, const double *accel) {
  for (int k = 0; k < 6; ++k)
    if (!std::isfinite(pose[k]) || !std::isfinite(twist[k]) || !std::isfinite(accel[k]))
      input_error("pose, twist and accel must be finite");
  target_ = pin::SE3(euler_xyz(pose[3], pose[4], pose[5]), Vec3(pose[0], pose[1], pose[2]));
  keep_tree_ = false;
  const Vec6 p = Eigen::Map<const Vec6>(pose);
  newton(predictable(p));
  // The history of converged samples, for the next sample's predictor.
  q_older_ = q_old_;
  q_old_ = q_;
  pose_older_ = pose_old_;
  pose_old_ = p;
  history_ = std::min(history_ + 1, 2);
  check_strokes();
  spatial_targets(pose, twist, accel);
  rates();
  dynamics();
}

void ChainKernel::Impl::at(const double *q, const double *pose, const double *twist, const double *accel) {
  for (int i = 0; i < model_.nq; ++i) q_[i] = q[i];
  target_ = pin::SE3(euler_xyz(pose[3], pose[4], pose[5]), Vec3(pose[0], pose[1], pose[2]));
  keep_tree_ = true;
  history_ = 0;
  closure_pass(true);
  spatial_targets(pose, twist, accel);
  rates();
  dynamics();
}

bool ChainKernel::Impl::holds(int i, int j) const {
  while (j > 0) {
    if (j == i) return true;
    j = (int)model_.parents[j];
  }
  return false;
}

void ChainKernel::Impl::closure_pass(bool jacobian_only, bool fk_done) {
  if (fk_done)  // data_ holds forward kinematics at q_ (the last residual pass)
    pin::computeJointJacobians(model_, data_);
  else
    pin::computeJointJacobians(model_, data_, q_);
  int r = 0;
  pos_err_ = 0.0;
  rel_.resize(closures_.size());
  blocks_.resize(closures_.size());
  for (size_t k = 0; k < closures_.size(); ++k) {
    const Closure &c = closures_[k];
    const pin::SE3 &o1 = pin::updateFramePlacement(model_, data_, c.parent_frame);
    const pin::SE3 &o2 = pin::updateFramePlacement(model_, data_, c.child_frame);
    rel_[k] = o1.actInv(o2);
    J1_.setZero();
    J2_.setZero();
    pin::getFrameJacobian(model_, data_, c.parent_frame, pin::LOCAL, J1_);
    pin::getFrameJacobian(model_, data_, c.child_frame, pin::LOCAL, J2_);
    blocks_[k].noalias() = rel_[k].toActionMatrix() * J2_;
    blocks_[k] -= J1_;
    A_.middleRows(r, c.rows) = blocks_[k].topRows(c.rows);
    if (c.rows == 6) {
      const Vec6 e = pin::log6(rel_[k]).toVector();
      pos_err_ = std::max(pos_err_, e.cwiseAbs().maxCoeff());
      if (!jacobian_only) F_.segment<6>(r) = e;
    } else {
      const Vec3 e = rel_[k].translation();
      pos_err_ = std::max(pos_err_, e.cwiseAbs().maxCoeff());
      if (!jacobian_only) F_.segment<3>(r) = e;
    }
    r += c.rows;
  }
  JE_.setZero(6, model_.nv);
  pin::getFrameJacobian(model_, data_, ee_frame_, pin::LOCAL_WORLD_ALIGNED, JE_);
  A_.bottomRows(6) = JE_;
}

void ChainKernel::Impl::closure_newton_rows() {
  int r = 0;
  for (size_t k = 0; k < closures_.size(); ++k) {
    const Closure &c = closures_[k];
    if (c.rows == 6) {
      Eigen::Matrix<double, 6, 6> Jl;
      pin::Jlog6(rel_[k], Jl);
      Jnewton_.middleRows(r, 6) = Jl * rel_[k].toActionMatrixInverse() * blocks_[k];
    } else {
      const Mat6x xi = rel_[k].toActionMatrixInverse() * blocks_[k];
      Jnewton_.middleRows(r, 3) = rel_[k].rotation() * xi.topRows(3);
    }
    r += c.rows;
  }
}

void ChainKernel::Impl::residual_pass() {
  pin::forwardKinematics(model_, data_, q_);
  int r = 0;
  for (const Closure &c : closures_) {
    const pin::SE3 &o1 = pin::updateFramePlacement(model_, data_, c.parent_frame);
    const pin::SE3 &o2 = pin::updateFramePlacement(model_, data_, c.child_frame);
    const pin::SE3 rel = o1.actInv(o2);
    if (c.rows == 6)
      F_.segment<6>(r) = pin::log6(rel).toVector();
    else
      F_.segment<3>(r) = rel.translation();
    r += c.rows;
  }
  ee_residual(pin::updateFramePlacement(model_, data_, ee_frame_));
}

void ChainKernel::Impl::ee_residual(const pin::SE3 &oE) {
  F_.segment<3>(nc_) = oE.translation() - target_.translation();
  const Mat3 E = oE.rotation() * target_.rotation().transpose();
  F_.segment<3>(nc_ + 3) = pin::log3(E);
}

bool ChainKernel::Impl::predictable(const Vec6 &p) const {
  if (history_ < 2 || !have_chord_) return false;
  const Vec6 d1 = p - pose_old_, d0 = pose_old_ - pose_older_;
  return (d1 - d0).cwiseAbs().maxCoeff() <= 0.25 * d1.cwiseAbs().maxCoeff();
}

void ChainKernel::Impl::newton(bool predict) {
  if (!seeded_) throw NewtonError(INFINITY, 0);
  const double tol = 1e-12;
  iterations_ = 0;
  bool fk_done = false;
  if (have_chord_) {  // chord iterations: cheap passes on the last factorisation
    // On a smooth motion the last two samples' configurations extrapolate
    // to the next to second order: one chord step fewer.
    if (predict) q_ = pin::integrate(model_, q_old_, pin::difference(model_, q_older_, q_old_));
    double prev = INFINITY;
    for (int it = 0; it < 20; ++it, ++iterations_) {
      residual_pass();
      const double res = F_.cwiseAbs().maxCoeff();
      if (res < tol) {
        fk_done = true;
        break;
      }
      if (!std::isfinite(res) || res > 0.5 * prev) break;
      prev = res;
      chord(F_, ws_x_);
      step_back(ws_x_);
    }
  }
  for (int it = 0; it < 30; ++it, ++iterations_) {
    closure_pass(false, fk_done);
    fk_done = false;
    const pin::SE3 &oE = data_.oMf[ee_frame_];
    ee_residual(oE);
    const double res = F_.cwiseAbs().maxCoeff();
    if (!std::isfinite(res)) break;
    if (res < tol) return;  // data_ holds the converged pass
    closure_newton_rows();
    // The exact Jacobian of the world-axes end-effector residual.
    const Mat3 E = oE.rotation() * target_.rotation().transpose();
    Mat3 Jl;
    pin::Jlog3(E, Jl);
    Jnewton_.middleRows(nc_, 3) = JE_.topRows(3);
    Jnewton_.bottomRows(3) = Jl * E.transpose() * JE_.bottomRows(3);
    qr_newton_.compute(Jnewton_);
    q_ = pin::integrate(model_, q_, Vec(-qr_newton_.solve(F_)));
  }
  seeded_ = false;  // the next call re-seeds
  have_chord_ = false;
  history_ = 0;
  throw NewtonError(F_.cwiseAbs().maxCoeff(), iterations_);
}

void ChainKernel::Impl::chord(const Vec &F, Vec &dq) {
  if (used_split_)
    split_solve(F, dq);
  else
    dq = qr_.solve(F);
}

void ChainKernel::Impl::split_solve(const Vec &b, Vec &x) {
  const int ns = (int)rows_.size(), np = (int)pas_v_.size(), na = (int)act_v_.size();
  ws_s_.resize(ns);
  for (int i = 0; i < ns; ++i) ws_s_[i] = b[rows_[i]];
  ws_y_ = lu_p_.solve(ws_s_);  // y = P b_s
  Vec6 r6 = b.tail<6>();
  r6.noalias() -= JE_p_ * ws_y_;
  const Vec6 xa = lu_e_.solve(r6);  // (J_Ea + J_Ep K) x_a = b_E - J_Ep y
  ws_p_ = ws_y_;
  ws_p_.noalias() += K_ * xa;  // x_p = K x_a + y
  x.resize(model_.nv);
  for (int k = 0; k < na; ++k) x[act_v_[k]] = xa[k];
  for (int k = 0; k < np; ++k) x[pas_v_[k]] = ws_p_[k];
}

void ChainKernel::Impl::step_back(const Vec &dq) {
  ws_dq_ = -dq;
  ws_q_.resize(model_.nq);
  pin::integrate(model_, q_, ws_dq_, ws_q_);
  q_.swap(ws_q_);
}

void ChainKernel::Impl::check_strokes() {
  for (size_t k = 0; k < act_q_.size(); ++k) {
    const double x = q_[act_q_[k]];
    if (!(x >= lower_[k] && x <= upper_[k])) {
      seeded_ = false;
      throw StrokeError(act_names_[k], x, lower_[k], upper_[k]);
    }
  }
}

void ChainKernel::Impl::spatial_targets(const double *pose, const double *tw, const double *ac) {
  const double sa = std::sin(pose[3]), ca = std::cos(pose[3]);
  const double sb = std::sin(pose[4]), cb = std::cos(pose[4]);
  Mat3 E = Mat3::Zero(), Ed = Mat3::Zero();
  E(0, 0) = 1.0;
  E(1, 1) = ca;
  E(2, 1) = sa;
  E(0, 2) = sb;
  E(1, 2) = -sa * cb;
  E(2, 2) = ca * cb;
  const double ad = tw[3], bd = tw[4];
  Ed(1, 1) = -sa * ad;
  Ed(2, 1) = ca * ad;
  Ed(0, 2) = cb * bd;
  Ed(1, 2) = -ca * cb * ad + sa * sb * bd;
  Ed(2, 2) = -sa * cb * ad - ca * sb * bd;
  const Vec3 rate(tw[3], tw[4], tw[5]), racc(ac[3], ac[4], ac[5]);
  vE_ << tw[0], tw[1], tw[2], E * rate;
  aE_ << ac[0], ac[1], ac[2], E * racc + Ed * rate;
}

ChainKernel::ChainKernel(PyObject *model, PyObject *dyn_model, const ChainSpec &spec)
    : p_(new Impl(model, dyn_model, spec)) {}
ChainKernel::~ChainKernel() = default;
const char *pin_version() { return PINOCCHIO_VERSION; }
void ChainKernel::seed(const Eigen::Ref<const Vec> &q) { return p_->seed(q); }
bool ChainKernel::seeded() const { return p_->seeded(); }
void ChainKernel::set_load(const Eigen::Ref<const Vec> &w) { return p_->set_load(w); }
void ChainKernel::step(const double *pose, const double *twist, const double *accel) { return p_->step(pose, twist, accel); }
void ChainKernel::at(const double *q, const double *pose, const double *twist, const double *accel) { return p_->at(q, pose, twist, accel); }
void ChainKernel::set_members(const std::vector<MemberSpec> &members, int n_stations) { return p_->set_members(members, n_stations); }
void ChainKernel::compliant(size_t sample) { return p_->compliant(sample); }
bool ChainKernel::has_members() const { return p_->has_members(); }
int ChainKernel::n_members() const { return p_->n_members(); }
int ChainKernel::n_stations() const { return p_->n_stations(); }
const Vec &ChainKernel::lam_c() const { return p_->lam_c(); }
const Vec &ChainKernel::coef() const { return p_->coef(); }
const Vec6 &ChainKernel::deflection() const { return p_->deflection(); }
const RowMat &ChainKernel::react_joint_c() const { return p_->react_joint_c(); }
const RowMat &ChainKernel::react_world_c() const { return p_->react_world_c(); }
const RowMat &ChainKernel::member_st() const { return p_->member_st(); }
const RowMat &ChainKernel::member_f() const { return p_->member_f(); }
const RowMat &ChainKernel::member_end() const { return p_->member_end(); }
const Vec &ChainKernel::q() const { return p_->q(); }
const Vec &ChainKernel::v() const { return p_->v(); }
const Vec &ChainKernel::a() const { return p_->a(); }
const Vec &ChainKernel::u() const { return p_->u(); }
const Vec &ChainKernel::lam() const { return p_->lam(); }
RowMat &ChainKernel::react_joint() { return p_->react_joint(); }
RowMat &ChainKernel::react_world() { return p_->react_world(); }
const RowMat &ChainKernel::f0() const { return p_->f0(); }
const RowMat &ChainKernel::placements() const { return p_->placements(); }
Mat ChainKernel::Jc() const { return p_->Jc(); }
double ChainKernel::residual() const { return p_->residual(); }
double ChainKernel::pos_err() const { return p_->pos_err(); }
double ChainKernel::vel_err() const { return p_->vel_err(); }
double ChainKernel::acc_err() const { return p_->acc_err(); }
int ChainKernel::newton_iterations() const { return p_->newton_iterations(); }
bool ChainKernel::fallback() const { return p_->fallback(); }
int ChainKernel::n_reactions() const { return p_->n_reactions(); }
int ChainKernel::nc() const { return p_->nc(); }
int ChainKernel::n_act() const { return p_->n_act(); }
const std::string &ChainKernel::label() const { return p_->label(); }
const std::vector<std::string> &ChainKernel::act_names() const { return p_->act_names(); }
