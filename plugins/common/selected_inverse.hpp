// Entries of H⁻¹ on the sparsity pattern of its LDLᵀ factor (Takahashi, Fagan & Chen 1973),
// without forming the dense inverse. The marginal covariance of a pose is a 3×3 block of H⁻¹
// whose entries are all in that pattern (H has them, and L's pattern contains H's), so a
// 1000-unit swarm gets its covariances in about the cost of one factorization instead of 3000
// solves.
//
// Recursion, for A = L D Lᵀ with unit-lower L, column j from last to first, rows i in struct(L:,j):
//   Z(i,j) = -Σ_{k ∈ struct(L:,j)} L(k,j) Z(i,k)
//   Z(j,j) = 1/D(j) - Σ_{k ∈ struct(L:,j)} L(k,j) Z(k,j)
// Every Z(i,k) needed is in the pattern: struct(L:,j) is a clique of the filled graph.
// Column j needs only the columns after it: a caller that wants a few variables' marginals
// orders them last (compute_tail) and pays for those columns alone.
#pragma once

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <utility>
#include <vector>

namespace swarmloc::plugin_common {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
using Ldlt = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>>;
// A factor of a matrix the caller permuted itself (P H Pᵀ), for compute_tail.
using NaturalLdlt = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>>;

class SelectedInverse {
 public:
  // `ldlt` must hold a successful factorization. Returns false if a pivot is not positive
  // (the matrix is not positive definite: a direction of the state is not observed).
  bool compute(const Ldlt& ldlt) {
    const int n = static_cast<int>(ldlt.matrixL().nestedExpression().cols());
    std::vector<int> perm(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
      perm[static_cast<std::size_t>(i)] = ldlt.permutationP().indices()(i);
    return run(ldlt.matrixL().nestedExpression(), ldlt.vectorD(), std::move(perm), 0);
  }

  // `ldlt` factors P H Pᵀ in natural order, perm[i] = P's image of variable i. Computes only
  // the permuted columns from `first` on: at(a, b) is then valid where both a and b are
  // variables P put there. False as compute, for any pivot of the whole factor.
  bool compute_tail(const NaturalLdlt& ldlt, std::vector<int> perm, int first) {
    if (!(ldlt.vectorD().array() > 0.0).all()) return false;
    return run(ldlt.matrixL().nestedExpression(), ldlt.vectorD(), std::move(perm), first);
  }

  // (H⁻¹)(a, b) in the original (unpermuted) numbering; (a, b) must be a nonzero of H.
  [[nodiscard]] double at(int a, int b) const {
    return permuted(perm_[static_cast<std::size_t>(a)], perm_[static_cast<std::size_t>(b)]);
  }

 private:
  bool run(const SparseMatrix& l, const Eigen::VectorXd& d, std::vector<int> perm, int first) {
    const int n = static_cast<int>(l.cols());
    perm_ = std::move(perm);
    outer_.assign(l.outerIndexPtr(), l.outerIndexPtr() + n + 1);
    inner_.assign(l.innerIndexPtr(), l.innerIndexPtr() + outer_.back());
    const double* lx = l.valuePtr();
    lower_.assign(inner_.size(), 0.0);
    diag_.assign(static_cast<std::size_t>(n), 0.0);
    // pos[i] = index of row i within the current column's structure, or -1: a dense scatter
    // map, so each needed Z(i, k) is read by scanning column k once instead of searching.
    std::vector<int> pos(static_cast<std::size_t>(n), -1);
    std::vector<double> sum;
    for (int j = n - 1; j >= first; --j) {
      const double dj = d(j);
      if (!(dj > 0.0)) return false;
      const int begin = outer_[static_cast<std::size_t>(j)];
      const int end = outer_[static_cast<std::size_t>(j) + 1];
      const int m = end - begin;
      if (m == 0) {
        diag_[static_cast<std::size_t>(j)] = 1.0 / dj;
        continue;
      }
      const int last_row = inner_[static_cast<std::size_t>(end - 1)];
      for (int a = 0; a < m; ++a)
        pos[static_cast<std::size_t>(inner_[static_cast<std::size_t>(begin + a)])] = a;
      sum.assign(static_cast<std::size_t>(m), 0.0);
      // s_a = Σ_b L(r_b, j) Z(r_a, r_b) over the rows r of column j.
      for (int b = 0; b < m; ++b) {
        const int rb = inner_[static_cast<std::size_t>(begin + b)];
        const double lb = lx[begin + b];
        sum[static_cast<std::size_t>(b)] += lb * diag_[static_cast<std::size_t>(rb)];
        const int cb = outer_[static_cast<std::size_t>(rb)];
        const int ce = outer_[static_cast<std::size_t>(rb) + 1];
        for (int e = cb; e < ce; ++e) {
          const int i = inner_[static_cast<std::size_t>(e)];
          if (i > last_row) break;
          const int a = pos[static_cast<std::size_t>(i)];
          if (a < 0) continue;
          const double z = lower_[static_cast<std::size_t>(e)];  // Z(i, r_b), i = r_a > r_b
          sum[static_cast<std::size_t>(a)] += lb * z;
          sum[static_cast<std::size_t>(b)] += lx[begin + a] * z;
        }
      }
      double diagonal = 1.0 / dj;
      for (int a = 0; a < m; ++a) {
        lower_[static_cast<std::size_t>(begin + a)] = -sum[static_cast<std::size_t>(a)];
        diagonal += lx[begin + a] * sum[static_cast<std::size_t>(a)];
        pos[static_cast<std::size_t>(inner_[static_cast<std::size_t>(begin + a)])] = -1;
      }
      diag_[static_cast<std::size_t>(j)] = diagonal;
    }
    return true;
  }

  [[nodiscard]] double permuted(int r, int c) const {
    if (r == c) return diag_[static_cast<std::size_t>(r)];
    if (r < c) std::swap(r, c);
    const auto first = inner_.begin() + outer_[static_cast<std::size_t>(c)];
    const auto last = inner_.begin() + outer_[static_cast<std::size_t>(c) + 1];
    const auto it = std::lower_bound(first, last, r);
    if (it == last || *it != r) return 0.0;  // outside the filled pattern: not needed
    return lower_[static_cast<std::size_t>(it - inner_.begin())];
  }

  std::vector<int> perm_;  // original index -> permuted index
  std::vector<int> outer_;
  std::vector<int> inner_;
  std::vector<double> lower_;
  std::vector<double> diag_;
};

}  // namespace swarmloc::plugin_common
