// ski_pin's compiled kernel, the chain (continued from chain.cpp): the
// rates (2), the rigid inverse dynamics (3), the minimum-norm multipliers
// (4) and every joint's and closure's reaction (5), per sample.

#include "chain_impl.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <algorithm>
#include <cmath>

void ChainKernel::Impl::choose_rows() {
  rows_.clear();
  split_ = false;
  if (nc_ == 0) return;
  Eigen::ColPivHouseholderQR<Mat> qr(A_.topRows(nc_).transpose());
  qr.setThreshold(1e-9);
  const int rank = (int)qr.rank();
  for (int k = 0; k < rank; ++k) rows_.push_back((int)qr.colsPermutation().indices()[k]);
  std::sort(rows_.begin(), rows_.end());
  std::vector<bool> is_row(nc_, false);
  for (int r : rows_) is_row[r] = true;
  red_.clear();
  for (int r = 0; r < nc_; ++r)
    if (!is_row[r]) red_.push_back(r);
  split_ = rank == (int)pas_v_.size() && act_v_.size() == 6;
}

void ChainKernel::Impl::rates() {
  const int nv = model_.nv, np = (int)pas_v_.size(), na = (int)act_v_.size();
  if (!rows_chosen_) {
    choose_rows();
    rows_chosen_ = true;
  }
  used_split_ = false;
  cr_ready_ = false;
  Vec &rhs = rhs_;
  rhs.setZero(nc_ + 6);
  rhs.tail<6>() = vE_;
  if (split_) {
    const int ns = (int)rows_.size();
    Js_p_.resize(ns, np);
    Js_a_.resize(ns, na);
    JE_a_.resize(6, na);
    JE_p_.resize(6, np);
    for (int i = 0; i < ns; ++i) {
      for (int k = 0; k < np; ++k) Js_p_(i, k) = A_(rows_[i], pas_v_[k]);
      for (int k = 0; k < na; ++k) Js_a_(i, k) = A_(rows_[i], act_v_[k]);
    }
    for (int k = 0; k < np; ++k) JE_p_.col(k) = A_.col(pas_v_[k]).tail(6);
    for (int k = 0; k < na; ++k) JE_a_.col(k) = A_.col(act_v_[k]).tail(6);
    lu_p_.compute(Js_p_);
    // Its own LU for J_sp^T: lu_p_'s transposed solve left a larger residual
    // (1.4e-8 against the tests' 1e-8) at a near-singular pose of the
    // stroke-box sweep.
    lu_pt_.compute(Js_p_.transpose());
    K_ = lu_p_.solve(Js_a_);
    K_ *= -1.0;
    ws_E_ = JE_a_;
    ws_E_.noalias() += JE_p_ * K_;
    lu_e_.compute(ws_E_);
    split_solve(rhs, v_);
    ws_r_.noalias() = A_ * v_;
    ws_r_ -= rhs;
    used_split_ = ws_r_.cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + vE_.cwiseAbs().maxCoeff());
  }
  if (!used_split_) {
    qr_.compute(A_);
    v_ = qr_.solve(rhs);
  }
  pin::forwardKinematics(model_, data_, q_, v_, zero_);
  drift_.resize(nc_);
  int r = 0;
  for (const Closure &c : closures_) {
    const pin::SE3 &o1 = pin::updateFramePlacement(model_, data_, c.parent_frame);
    const pin::SE3 &o2 = pin::updateFramePlacement(model_, data_, c.child_frame);
    const pin::Motion v1 = pin::getFrameVelocity(model_, data_, c.parent_frame, pin::LOCAL);
    const pin::Motion v2 = pin::getFrameVelocity(model_, data_, c.child_frame, pin::LOCAL);
    const pin::Motion a1 = pin::getFrameAcceleration(model_, data_, c.parent_frame, pin::LOCAL);
    const pin::Motion a2 = pin::getFrameAcceleration(model_, data_, c.child_frame, pin::LOCAL);
    const pin::SE3 rel = o1.actInv(o2);
    const pin::Motion term = a2 - rel.actInv(v1).cross(v2);
    Vec6 d = (rel.act(term) - a1).toVector();
    if (c.rows == 3) {
      const Vec6 vr = (rel.act(v2) - v1).toVector();
      drift_.segment<3>(r) = d.head<3>() + vr.tail<3>().cross(vr.head<3>());
    } else {
      drift_.segment<6>(r) = d;
    }
    r += c.rows;
  }
  const pin::Motion bias =
      pin::getFrameClassicalAcceleration(model_, data_, ee_frame_, pin::LOCAL_WORLD_ALIGNED);
  rhs.head(nc_) = -drift_;
  rhs.tail<6>() = aE_ - bias.toVector();
  bool ok = false;
  if (used_split_) {
    split_solve(rhs, a_);
    ws_r_.noalias() = A_ * a_;
    ws_r_ -= rhs;
    ok = ws_r_.cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + rhs.cwiseAbs().maxCoeff());
  }
  if (!ok) {
    if (used_split_) {
      qr_.compute(A_);
      used_split_ = false;
    }
    a_ = qr_.solve(rhs);
  }
  have_chord_ = true;
}

void ChainKernel::Impl::dynamics() {
  const int nj = model_.njoints;
  const Vec &vd = (velocity_products_ && inertia_) ? v_ : zero_;
  const Vec &ad = inertia_ ? a_ : zero_;
  if ((int)fext_.size() != nj) fext_.assign(nj, pin::Force::Zero());
  if (!load_.isZero(0.0)) {
    const Mat3 Rt = target_.rotation().transpose();
    const pin::Force fE(Rt * load_.head<3>(), Rt * load_.tail<3>());
    fext_[ee_joint_] = model_.frames[ee_frame_].placement.act(fE);
  } else {
    fext_[ee_joint_].setZero();
  }
  tau_ = pin::rnea(dyn_, dyn_data_, q_, vd, ad, fext_);
  if (keep_tree_) {  // the batch route's tree wrenches and placements
    for (int i = 1; i < nj; ++i) {
      f0_.row(i - 1) = dyn_data_.f[i].toVector().transpose();
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(placements_.row(i - 1).data()) =
          data_.oMi[i].toHomogeneousMatrix();
    }
  }
  actuation();
  reactions();
}

void ChainKernel::Impl::actuation() {
  fallback_ = !solve_multipliers(tau_, u_, lam_, residual_);
}

void ChainKernel::Impl::prepare_redundant() {
  if (cr_ready_) return;
  const int np = (int)pas_v_.size(), kr = (int)red_.size();
  Mat Jr_p(kr, np);
  for (int i = 0; i < kr; ++i)
    for (int k = 0; k < np; ++k) Jr_p(i, k) = A_(red_[i], pas_v_[k]);
  const Mat JrpT = Jr_p.transpose();
  const Mat CrT = lu_pt_.solve(JrpT);
  Cr_ = CrT.transpose();
  small_.compute(Mat::Identity(kr, kr) + Cr_ * Cr_.transpose());
  cr_ready_ = true;
}

bool ChainKernel::Impl::solve_multipliers(const Vec &tau, Vec &u, Vec &lam, double &residual) {
  const int np = (int)pas_v_.size(), na = (int)act_v_.size(), nv = model_.nv;
  bool ok = false;
  if (used_split_) {
    // actuation._min_norm_multipliers with the passive inverse.
    const int ns = (int)rows_.size(), kr = (int)red_.size();
    Vec &tau_p = ws_tp_, &mu = ws_mu_, &z = ws_z_;
    tau_p.resize(np);
    for (int k = 0; k < np; ++k) tau_p[k] = tau[pas_v_[k]];
    mu = lu_pt_.solve(tau_p);
    for (int k = 0; k < na; ++k) u[k] = tau[act_v_[k]] - Js_a_.col(k).dot(mu);
    z = mu;
    if (kr > 0) {
      prepare_redundant();
      ws_k_.noalias() = Cr_ * mu;
      ws_k2_ = small_.solve(ws_k_);
      z.noalias() -= Cr_.transpose() * ws_k2_;
      ws_k_.noalias() = Cr_ * z;
      for (int i = 0; i < kr; ++i) lam[red_[i]] = ws_k_[i];
    }
    for (int i = 0; i < ns; ++i) lam[rows_[i]] = z[i];
    ok = true;
  } else if (nc_ >= np && np > 0) {
    Mat Jp(nc_, np);
    for (int k = 0; k < np; ++k) Jp.col(k) = A_.col(pas_v_[k]).head(nc_);
    Vec tau_p(np);
    for (int k = 0; k < np; ++k) tau_p[k] = tau[pas_v_[k]];
    qr_p_.compute(Jp);
    const auto &R = qr_p_.matrixR();
    const double r0 = std::abs(R(0, 0));
    ok = true;
    for (int k = 0; k < np; ++k)
      if (!(std::abs(R(k, k)) > 1e-10 * r0)) ok = false;
    if (ok) {
      // Jp P = Q R: Jp^T lam = tau_p -> R^T (Q^T lam) = P^T tau_p.
      const Vec pt = qr_p_.colsPermutation().transpose() * tau_p;
      const Vec y = R.topLeftCorner(np, np).transpose().triangularView<Eigen::Lower>().solve(pt);
      Vec zz = Vec::Zero(nc_);
      zz.head(np) = y;
      lam = qr_p_.householderQ() * zz;
      for (int k = 0; k < na; ++k) u[k] = tau[act_v_[k]] - A_.col(act_v_[k]).head(nc_).dot(lam);
    }
  }
  if (ok) {  // the whole system's residual: ||S u + J^T lam - tau||
    Vec &res = ws_res_;
    res = tau;
    for (int k = 0; k < na; ++k) res[act_v_[k]] -= u[k];
    res.noalias() -= A_.topRows(nc_).transpose() * lam;
    residual = res.norm();
    ok = residual <= 1e-9 * (1.0 + tau.cwiseAbs().maxCoeff());
  }
  if (!ok) {  // near-singular sample: the minimum-norm solution of the whole system
    Mat M = Mat::Zero(nv, na + nc_);
    for (int k = 0; k < na; ++k) M(act_v_[k], k) = 1.0;
    M.rightCols(nc_) = A_.topRows(nc_).transpose();
    Eigen::CompleteOrthogonalDecomposition<Mat> cod(M);
    cod.setThreshold(1e-10);
    const Vec x = cod.solve(tau);
    u = x.head(na);
    lam = x.tail(nc_);
    residual = (M * x - tau).norm();
  }
  return ok;
}

void ChainKernel::Impl::closure_frames() {
  Rc_.resize(closures_.size());
  pc_.resize(closures_.size());
  for (size_t k = 0; k < closures_.size(); ++k) {
    const Closure &c = closures_[k];
    const pin::SE3 oc1 = data_.oMi[c.parent_joint] * model_.frames[c.parent_frame].placement;
    Rc_[k] = oc1.rotation();
    pc_[k] = oc1.translation();
  }
}

void ChainKernel::Impl::closure_world(const Vec &lam, std::vector<Vec6> &w) const {
  w.resize(closures_.size());
  int r = 0;
  for (size_t k = 0; k < closures_.size(); ++k) {
    const int rows = closures_[k].rows;
    Vec6 l = Vec6::Zero();
    l.head(rows) = lam.segment(r, rows);
    const Vec3 fw = Rc_[k] * l.head<3>();
    w[k] << fw, Rc_[k] * l.tail<3>() + pc_[k].cross(fw);
    r += rows;
  }
}

Vec6 ChainKernel::Impl::closure_share(int i, const std::vector<Vec6> &w) const {
  Vec6 dw = Vec6::Zero();
  for (size_t k = 0; k < closures_.size(); ++k) dw += sign_[i][k] * w[k];
  const Mat3 &R = data_.oMi[i].rotation();
  const Vec3 &p = data_.oMi[i].translation();
  Vec6 loc;
  loc << R.transpose() * dw.head<3>(), R.transpose() * (dw.tail<3>() - p.cross(dw.head<3>()));
  return loc;
}

void ChainKernel::Impl::reactions_for(const Vec &lam, RowMat &joint, RowMat &world) {
  const int nj = model_.njoints;
  closure_world(lam, wbuf_);
  int r = 0;
  for (size_t k = 0; k < closures_.size(); ++k) {
    const int rows = closures_[k].rows;
    Vec6 l = Vec6::Zero();
    l.head(rows) = lam.segment(r, rows);
    const int row = nj - 1 + (int)k;
    joint.row(row) = l.transpose();
    world.row(row) << (Rc_[k] * l.head<3>()).transpose(), (Rc_[k] * l.tail<3>()).transpose();
    r += rows;
  }
  for (int i = 1; i < nj; ++i) {
    const Vec6 loc = closure_share(i, wbuf_) + dyn_data_.f[i].toVector();
    const Mat3 &R = data_.oMi[i].rotation();
    joint.row(i - 1) = loc.transpose();
    world.row(i - 1) << (R * loc.head<3>()).transpose(), (R * loc.tail<3>()).transpose();
  }
}

void ChainKernel::Impl::reactions() {
  closure_frames();
  reactions_for(lam_, react_joint_, react_world_);
}

