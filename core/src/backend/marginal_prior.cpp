#include "legslam/core/backend/marginal_prior.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "legslam/core/factors/pose_manifold.hpp"
#include "legslam/core/factors/se3_jacobians.hpp"

namespace legslam {

namespace {
int tangentSize(bool is_pose, int size) { return is_pose ? 6 : size; }
}  // namespace

MarginalPriorFactor::MarginalPriorFactor(std::vector<Block> blocks, Eigen::MatrixXd J, Eigen::VectorXd r0)
    : blocks_(std::move(blocks)), J_(std::move(J)), r0_(std::move(r0)) {
  int offset = 0;
  for (const Block& b : blocks_) {
    offsets_.push_back(offset);
    offset += tangentSize(b.is_pose, b.size);
    mutable_parameter_block_sizes()->push_back(b.size);
  }
  set_num_residuals(static_cast<int>(r0_.size()));
}

std::vector<double*> MarginalPriorFactor::parameterPointers() const {
  std::vector<double*> out;
  for (const Block& b : blocks_) out.push_back(b.values);
  return out;
}

std::vector<bool> MarginalPriorFactor::poseMask() const {
  std::vector<bool> out;
  for (const Block& b : blocks_) out.push_back(b.is_pose);
  return out;
}

bool MarginalPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::VectorXd d(J_.cols());
  std::vector<Matrix6d> log_jacobians(blocks_.size());
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const Block& b = blocks_[i];
    if (b.is_pose) {
      const Vector6d e = Pose3::log(poseFromParams(b.x0.data()).inverse() * poseFromParams(parameters[i]));
      d.segment<6>(offsets_[i]) = e;
      log_jacobians[i] = se3RightJacobianInverse(e);
    } else {
      for (int k = 0; k < b.size; ++k) d[offsets_[i] + k] = parameters[i][k] - b.x0[static_cast<size_t>(k)];
    }
  }
  const int m = num_residuals();
  Eigen::Map<Eigen::VectorXd>(residuals, m) = r0_ + J_ * d;
  if (!jacobians) return true;
  for (size_t i = 0; i < blocks_.size(); ++i) {
    if (!jacobians[i]) continue;
    const Block& b = blocks_[i];
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Ji(jacobians[i], m, b.size);
    if (b.is_pose) {
      Ji.leftCols<6>() = J_.middleCols<6>(offsets_[i]) * log_jacobians[i];
      Ji.col(6).setZero();
    } else {
      Ji = J_.middleCols(offsets_[i], b.size);
    }
  }
  return true;
}

namespace {

struct Column {
  double* values;
  bool is_pose;
  int size;
  int offset = 0;
};

/// Applies a robust loss to one residual block the way Ceres' solver sees it (Triggs' correction), so that
/// the folded information matches what the window's solve used.
void applyLoss(const ceres::LossFunction& loss, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
  const double s = r.squaredNorm();
  double rho[3];
  loss.Evaluate(s, rho);
  const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
  double alpha = 0.0;
  if (s > 0.0 && rho[2] > 0.0) alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
  const Eigen::VectorXd r_in = r;
  r = sqrt_rho1 / (1.0 - alpha) * r_in;
  if (s > 0.0 && alpha != 0.0) J -= alpha / s * r_in * (r_in.transpose() * J);
  J *= sqrt_rho1;
}

}  // namespace

std::unique_ptr<MarginalPriorFactor> marginalize(const std::vector<FactorRef>& factors,
                                                 const MarginalPriorFactor* prior,
                                                 const std::vector<double*>& eliminate) {
  std::vector<FactorRef> all = factors;
  if (prior) all.push_back({prior, nullptr, prior->parameterPointers(), prior->poseMask()});

  // Columns: the eliminated blocks first, then the kept ones, in order of appearance.
  std::vector<Column> columns;
  auto find = [&](const double* p) {
    return std::find_if(columns.begin(), columns.end(), [&](const Column& c) { return c.values == p; });
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (const FactorRef& f : all) {
      const auto& sizes = f.cost->parameter_block_sizes();
      for (size_t b = 0; b < f.blocks.size(); ++b) {
        const bool eliminated = std::find(eliminate.begin(), eliminate.end(), f.blocks[b]) != eliminate.end();
        if (eliminated != (pass == 0) || find(f.blocks[b]) != columns.end()) continue;
        columns.push_back({f.blocks[b], f.is_pose[b], sizes[b]});
      }
    }
  }
  int n = 0, n_elim = 0;
  for (Column& c : columns) {
    c.offset = n;
    n += tangentSize(c.is_pose, c.size);
    if (std::find(eliminate.begin(), eliminate.end(), c.values) != eliminate.end()) n_elim = n;
  }
  const int n_keep = n - n_elim;
  if (n_keep == 0) return nullptr;

  // Gauss-Newton normal equations of the folded factors at the current values.
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  for (const FactorRef& f : all) {
    const int m = f.cost->num_residuals();
    const auto& sizes = f.cost->parameter_block_sizes();
    std::vector<const double*> params(f.blocks.begin(), f.blocks.end());
    std::vector<std::vector<double>> jac(f.blocks.size());
    std::vector<double*> jac_ptrs(f.blocks.size());
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      jac[b].assign(static_cast<size_t>(m * sizes[b]), 0.0);
      jac_ptrs[b] = jac[b].data();
    }
    Eigen::VectorXd r(m);
    if (!f.cost->Evaluate(params.data(), r.data(), jac_ptrs.data())) continue;
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      const Column& c = *find(f.blocks[b]);
      const int tangent = tangentSize(c.is_pose, c.size);
      const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Jb(
          jac[b].data(), m, sizes[b]);
      J.middleCols(c.offset, tangent) = Jb.leftCols(tangent);  // pose blocks: the lifted tangent columns
    }
    if (f.loss) applyLoss(*f.loss, r, J);
    H.noalias() += J.transpose() * J;
    g.noalias() += J.transpose() * r;
  }

  // Jacobi scaling first: information spans ten orders of magnitude here (a 2 mrad LiDAR rotation against
  // a 10 m coupling), and without it the Schur complement loses the weak directions to round-off.
  Eigen::VectorXd D = H.diagonal().unaryExpr([](double h) { return h > 0.0 ? 1.0 / std::sqrt(h) : 1.0; });
  H = D.asDiagonal() * H * D.asDiagonal();
  g = D.asDiagonal() * g;

  // Schur complement of the eliminated states (pseudo-inverse: a loose direction must not blow up).
  Eigen::MatrixXd Hk = H.bottomRightCorner(n_keep, n_keep);
  Eigen::VectorXd gk = g.tail(n_keep);
  if (n_elim > 0) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H.topLeftCorner(n_elim, n_elim));
    const Eigen::VectorXd ev = es.eigenvalues();
    const double floor = 1e-12 * std::max(1.0, ev.cwiseAbs().maxCoeff());
    const Eigen::VectorXd inv = ev.unaryExpr([&](double v) { return v > floor ? 1.0 / v : 0.0; });
    const Eigen::MatrixXd Hee_inv = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
    const Eigen::MatrixXd Hke = H.bottomLeftCorner(n_keep, n_elim);
    Hk -= Hke * Hee_inv * Hke.transpose();
    gk -= Hke * Hee_inv * g.head(n_elim);
  }

  // Back to a residual form: H = J^T J with J = S^1/2 V^T D^-1, and r0 with J^T r0 = g.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Hk + Hk.transpose()));
  const Eigen::VectorXd ev = es.eigenvalues();
  const double floor = 1e-12 * std::max(1.0, ev.cwiseAbs().maxCoeff());
  std::vector<int> rows;
  for (int i = 0; i < n_keep; ++i)
    if (ev[i] > floor) rows.push_back(i);
  if (rows.empty()) return nullptr;
  const Eigen::VectorXd D_inv = D.tail(n_keep).cwiseInverse();
  Eigen::MatrixXd J(static_cast<int>(rows.size()), n_keep);
  Eigen::VectorXd r0(static_cast<int>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) {
    const double s = std::sqrt(ev[rows[i]]);
    const Eigen::VectorXd v = es.eigenvectors().col(rows[i]);
    J.row(static_cast<int>(i)) = s * v.cwiseProduct(D_inv).transpose();
    r0[static_cast<int>(i)] = v.dot(gk) / s;
  }

  std::vector<MarginalPriorFactor::Block> blocks;
  for (const Column& c : columns) {
    if (c.offset < n_elim) continue;
    blocks.push_back({c.values, c.is_pose, c.size, std::vector<double>(c.values, c.values + c.size)});
  }
  return std::make_unique<MarginalPriorFactor>(std::move(blocks), std::move(J), std::move(r0));
}

}  // namespace legslam
