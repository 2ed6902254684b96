// ski_pin's compiled kernel, the compliant split
// (compliance.compliant_inverse_dynamics): the redundant multipliers that make
// the elastic members' deformations compatible, by the minimum of their
// complementary energy over the null space of J^T; the members' internal
// forces, end deformations and the end effector's deflection (unit-load method).

#include "chain_impl.hpp"

#include <pinocchio/algorithm/jacobian.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace {

// 5-point Gauss-Legendre on [-1, 1].
constexpr double kGaussX[5] = {-0.9061798459386639927976269, -0.5384693101056830910363144, 0.0,
                               0.5384693101056830910363144, 0.9061798459386639927976269};
constexpr double kGaussW[5] = {0.2369268850561890875142640, 0.4786286704993664680412915,
                               0.5688888888888888888888889, 0.4786286704993664680412915,
                               0.2369268850561890875142640};

// beams.internal_forces at station s: (N, Vx, Vy, Mx, My, T) for the wrench W
// at the known end (moment about z_known), with the distributed load per kg
// p(z) = L0 + z L1 when load is set.
Vec6 internal_force(const Member &m, const Vec6 &W, double s, bool load, const Vec3 &L0,
                    const Vec3 &L1) {
  Vec3 F = W.head<3>();
  Vec3 M = W.tail<3>();
  const double lz = m.z_known - s;
  M[0] += -lz * F[1];
  M[1] += lz * F[0];
  if (load && m.density > 0.0) {
    double a, b;
    if (m.known_start) {
      a = m.mass_start;
      b = std::min(std::max(s, m.mass_start), m.mass_end);
    } else {
      a = std::min(std::max(s, m.mass_start), m.mass_end);
      b = m.mass_end;
    }
    const double i0 = b - a, i1 = 0.5 * (b * b - a * a), i2 = (b * b * b - a * a * a) / 3.0;
    F += m.density * (i0 * L0 + i1 * L1);
    const Vec3 lever = (i1 - s * i0) * L0 + (i2 - s * i1) * L1;
    M[0] += -m.density * lever[1];
    M[1] += m.density * lever[0];
  }
  const double sign = m.known_start ? 1.0 : -1.0;
  Vec6 out;
  out << -sign * F[2], -F[0], -F[1], -M[0], -M[1], -M[2];
  return out;
}


}  // namespace

void ChainKernel::Impl::set_members(const std::vector<MemberSpec> &members, int n_stations) {
  members_.clear();
  for (const auto &r : members) {
    Member m;
    m.joint = r.joint;
    m.loaded_by = r.loaded_by;
    if (m.joint < 1 || m.joint >= (int)model_.njoints || m.loaded_by < 1 ||
        m.loaded_by >= (int)model_.njoints)
      input_error("member joint id out of range");
    m.known_start = r.known_start;
    m.z_start = r.z_start;
    m.z_end = r.z_end;
    if (!(r.EA > 0.0 && r.EI > 0.0 && r.GJ > 0.0))
      input_error("member stiffnesses must be positive");
    m.C[0] = 1.0 / r.EA;
    m.C[1] = m.C[2] = 0.0;
    m.C[3] = m.C[4] = 1.0 / r.EI;
    m.C[5] = 1.0 / r.GJ;
    m.mass_start = r.mass_start;
    m.mass_end = r.mass_end;
    m.density = r.line_density;
    m.z_known = r.z_known;
    m.free_q = r.free_q;
    m.free_offset = r.free_offset;
    if (m.free_q >= (int)model_.nq) input_error("member free-length index out of range");
    members_.push_back(m);
  }
  if (n_stations < 2) input_error("n_stations must be at least 2");
  n_stations_ = n_stations;
  const size_t nm = members_.size(), S = n_stations_;
  lam_c_ = Vec::Zero(nc_);
  react_joint_c_ = RowMat::Zero(n_react_, 6);
  react_world_c_ = RowMat::Zero(n_react_, 6);
  member_st_ = RowMat::Zero(nm, S);
  member_f_ = RowMat::Zero(nm, S * 6);
  member_end_ = RowMat::Zero(nm, 6);
  k_null_ = -1;
}

void ChainKernel::Impl::compliant(size_t sample) {
  const int nv = model_.nv, nc = nc_, na = (int)act_v_.size();
  // An orthonormal basis of the null space of J^T.
  Mat N;
  if (used_split_) {
    const int kr = (int)red_.size(), ns = (int)rows_.size();
    N.resize(nc, kr);
    if (kr > 0) {
      prepare_redundant();
      Mat B = Mat::Zero(nc, kr);  // lam_r = e_j, lam_s = -Cr^T e_j
      for (int j = 0; j < kr; ++j) {
        B(red_[j], j) = 1.0;
        for (int i = 0; i < ns; ++i) B(rows_[i], j) = -Cr_(j, i);
      }
      Eigen::HouseholderQR<Mat> qr(B);
      N = qr.householderQ() * Mat::Identity(nc, kr);
    }
  } else {
    // range(J) is spanned by the first rank columns of Q in J P = Q R.
    Eigen::ColPivHouseholderQR<Mat> qr(A_.topRows(nc));
    qr.setThreshold(1e-9);
    const int rank = (int)qr.rank();
    const Mat Q = qr.householderQ();
    N = Q.rightCols(nc - rank);
  }
  const int k = (int)N.cols();
  if (sample == 0 || k_null_ < 0) {
    k_null_ = k;
  } else if (k != k_null_) {
    throw SingularError(nc - k, nc - k_null_);
  }
  // The null moves' and the unit end-effector wrenches' closure wrenches (world).
  null_w_.resize(k);
  for (int j = 0; j < k; ++j) closure_world(N.col(j), null_w_[j]);
  const Mat3 Rt = target_.rotation().transpose();
  const pin::SE3 &Xf = model_.frames[ee_frame_].placement;
  const pin::SE3 &oP = data_.oMi[ee_joint_];
  Jw_.setZero(6, nv);
  pin::getJointJacobian(model_, data_, ee_joint_, pin::WORLD, Jw_);
  Mat T(nv, 6);
  for (int m = 0; m < 6; ++m) {
    Vec6 e = Vec6::Zero();
    e[m] = 1.0;
    const pin::Force fl = Xf.act(pin::Force(Rt * e.head<3>(), Rt * e.tail<3>()));
    unit_body_[m] = oP.act(fl);  // on the end effector's body, world origin
    T.col(m).noalias() = -(Jw_.transpose() * unit_body_[m].toVector());
  }
  multipliers_block(T, unit_lam_);
  for (int m = 0; m < 6; ++m) closure_world(unit_lam_.col(m), unit_w_[m]);
  // Per member: the known-end wrench of each case, the fields at the
  // Gauss stations, the energy's Hessian and gradient.
  Mat H = Mat::Zero(k, k);
  Vec g = Vec::Zero(k);
  const Vec3 ez(0.0, 0.0, 1.0);
  fields_.resize(members_.size());
  for (size_t im = 0; im < members_.size(); ++im) {
    const Member &mb = members_[im];
    Field &fd = fields_[im];
    const int kj = mb.known_start ? mb.joint : mb.loaded_by;
    Mat3 Rrel = Mat3::Identity();
    if (!mb.known_start)
      Rrel = data_.oMi[mb.joint].rotation().transpose() * data_.oMi[mb.loaded_by].rotation();
    auto known = [&](const Vec6 &w) -> Vec6 {
      if (mb.known_start) return w;
      Vec6 W;
      W << -(Rrel * w.head<3>()), -(Rrel * w.tail<3>());
      return W;
    };
    fd.W0 = known(react_joint_.row(kj - 1).transpose());
    fd.Wn.resize(k);
    for (int j = 0; j < k; ++j) fd.Wn[j] = known(closure_share(kj, null_w_[j]));
    const bool below = holds(kj, ee_joint_);
    for (int m = 0; m < 6; ++m) {
      Vec6 w = closure_share(kj, unit_w_[m]);
      if (below) w -= data_.oMi[kj].actInv(unit_body_[m]).toVector();
      fd.Wu[m] = known(w);
    }
    // The member's own distributed load (gravity minus d'Alembert), body axes.
    const pin::Motion &vb = dyn_data_.v[mb.joint];
    const pin::Motion &ab = dyn_data_.a_gf[mb.joint];
    const Vec3 om = vb.angular();
    fd.L0 = -(ab.linear() + om.cross(vb.linear()));
    fd.L1 = -(ab.angular().cross(ez) + om.cross(om.cross(ez)));
    // Extent and Gauss stations (cut where the bar's mass starts and ends).
    double z0 = mb.z_start, z1 = mb.z_end;
    if (mb.free_q >= 0) {
      const double free = std::max(q_[mb.free_q] - mb.free_offset, 1e-6);
      if (mb.known_start)
        z1 = z0 + free;
      else
        z0 = z1 - free;
    }
    fd.z0 = z0;
    fd.z1 = z1;
    double edges[4];
    int ne = 0;
    edges[ne++] = z0;
    if (mb.density > 0.0) {
      edges[ne++] = std::min(std::max(mb.mass_start, z0), z1);
      edges[ne++] = std::min(std::max(mb.mass_end, z0), z1);
    }
    edges[ne++] = z1;
    fd.z.clear();
    fd.w.clear();
    for (int p = 0; p + 1 < ne; ++p) {
      const double half = 0.5 * (edges[p + 1] - edges[p]), mid = 0.5 * (edges[p + 1] + edges[p]);
      for (int i = 0; i < 5; ++i) {
        fd.z.push_back(mid + half * kGaussX[i]);
        fd.w.push_back(half * kGaussW[i]);
      }
    }
    const size_t S = fd.z.size();
    fd.F0.resize(S);
    fd.D.resize(k);
    for (auto &d : fd.D) d.resize(S);
    for (int m = 0; m < 6; ++m) fd.U[m].resize(S);
    for (size_t s = 0; s < S; ++s) {
      const double zs = fd.z[s];
      fd.F0[s] = internal_force(mb, fd.W0, zs, true, fd.L0, fd.L1);
      for (int j = 0; j < k; ++j) fd.D[j][s] = internal_force(mb, fd.Wn[j], zs, false, fd.L0, fd.L1);
      for (int m = 0; m < 6; ++m) fd.U[m][s] = internal_force(mb, fd.Wu[m], zs, false, fd.L0, fd.L1);
      Vec6 wc;
      for (int c = 0; c < 6; ++c) wc[c] = fd.w[s] * mb.C[c];
      for (int i = 0; i < k; ++i) {
        const Vec6 di = fd.D[i][s].cwiseProduct(wc);
        g[i] += di.dot(fd.F0[s]);
        for (int j = 0; j < k; ++j) H(i, j) += di.dot(fd.D[j][s]);
      }
    }
  }
  // c = -H^+ g (directions that store no energy keep c = 0).
  coef_ = Vec::Zero(k);
  if (k > 0) {
    // The pseudo-inverse of the symmetric H (numpy's pinv, rcond 1e-12).
    Eigen::SelfAdjointEigenSolver<Mat> eig(H);
    const Vec &ev = eig.eigenvalues();
    const double cut = 1e-12 * ev.cwiseAbs().maxCoeff();
    Vec y = eig.eigenvectors().transpose() * g;
    for (int i = 0; i < k; ++i) y[i] = std::abs(ev[i]) > cut ? y[i] / ev[i] : 0.0;
    coef_ = -(eig.eigenvectors() * y);
  }
  lam_c_ = lam_ + N * coef_;
  deflection_.setZero();
  const size_t S = n_stations_;
  for (size_t im = 0; im < members_.size(); ++im) {
    const Member &mb = members_[im];
    const Field &fd = fields_[im];
    Vec6 end = Vec6::Zero();
    const double far = mb.known_start ? fd.z1 : fd.z0;
    for (size_t s = 0; s < fd.z.size(); ++s) {
      Vec6 tr = fd.F0[s];
      for (int j = 0; j < k; ++j) tr += coef_[j] * fd.D[j][s];
      Vec6 wc;
      for (int c = 0; c < 6; ++c) wc[c] = fd.w[s] * mb.C[c];
      for (int m = 0; m < 6; ++m) deflection_[m] += fd.U[m][s].cwiseProduct(wc).dot(tr);
      const double eps = tr[0] * mb.C[0], kx = tr[3] * mb.C[3], ky = tr[4] * mb.C[4],
                   tw = tr[5] * mb.C[5], w = fd.w[s], lever = far - fd.z[s];
      end[0] += w * eps;
      end[1] += w * ky * lever;
      end[2] -= w * kx * lever;
      end[3] += w * kx;
      end[4] += w * ky;
      end[5] += w * tw;
    }
    member_end_.row(im) = end.transpose();
    Vec6 Wt = fd.W0;
    for (int j = 0; j < k; ++j) Wt += coef_[j] * fd.Wn[j];
    for (size_t s = 0; s < S; ++s) {
      const double zs = s + 1 == S ? fd.z1 : fd.z0 + (fd.z1 - fd.z0) * double(s) / double(S - 1);
      member_st_(im, s) = zs;
      member_f_.block<1, 6>(im, 6 * s) = internal_force(mb, Wt, zs, true, fd.L0, fd.L1).transpose();
    }
  }
  reactions_for(lam_c_, react_joint_c_, react_world_c_);
}

void ChainKernel::Impl::multipliers_block(const Mat &T, Mat &Lam) {
  const int np = (int)pas_v_.size(), na = (int)act_v_.size(), m = (int)T.cols();
  Lam.resize(nc_, m);
  std::vector<bool> done(m, false);
  if (used_split_) {
    const int ns = (int)rows_.size(), kr = (int)red_.size();
    Mat Tp(np, m);
    for (int k = 0; k < np; ++k) Tp.row(k) = T.row(pas_v_[k]);
    const Mat Mu = lu_pt_.solve(Tp);
    Mat Z = Mu;
    if (kr > 0) {
      prepare_redundant();
      Z -= Cr_.transpose() * small_.solve(Cr_ * Mu);
      const Mat Zr = Cr_ * Z;
      for (int i = 0; i < kr; ++i) Lam.row(red_[i]) = Zr.row(i);
    }
    for (int i = 0; i < ns; ++i) Lam.row(rows_[i]) = Z.row(i);
    // The whole system's residual, S u + J^T Lam - T, with u = T_a - J_sa^T Mu.
    Mat R = T;
    R.noalias() -= A_.topRows(nc_).transpose() * Lam;
    for (int k = 0; k < na; ++k) R.row(act_v_[k]) -= T.row(act_v_[k]) - Js_a_.col(k).transpose() * Mu;
    for (int j = 0; j < m; ++j)
      done[j] = R.col(j).norm() <= 1e-9 * (1.0 + T.col(j).cwiseAbs().maxCoeff());
  }
  Vec u(na), lam(nc_);
  double res;
  for (int j = 0; j < m; ++j) {
    if (done[j]) continue;
    solve_multipliers(T.col(j), u, lam, res);
    Lam.col(j) = lam;
  }
}
