// The force loop of the DEM system: every listed pair and every wall of a grain's mask through
// the Hertz-Mindlin law with tangential and rolling springs (contact_law.hpp, the seed's Eqs
// 12-23 corrected), the per-thread blocks and their cut pairs, rigid groups, the second kick.
// Compiled for a periodic x (pair separations the minimum image) and not (no test per pair).
#include "propdune/dem/system.hpp"
#include "system_internal.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

#include <fmt/format.h>
#include <omp.h>

#include "propdune/core/error.hpp"

namespace propdune::dem {

using detail::clear_spring;
using detail::kMaskedWalls;
using detail::wall_contact;
using detail::wall_face;
using detail::WallFace;

namespace {

// The work of one grain beyond its list entries (its walls and its integration), in list
// entries (an estimate): the thread blocks are cut where this work is split evenly.
constexpr double kGrainWorkInEntries = 2.0;

/// The next wall to test for a grain: the lowest wall left in its mask (taken out of it), else
/// `from` or kMaskedWalls, whichever is larger (walls beyond the mask are all tested).
inline std::size_t next_wall(std::uint64_t& mask, std::size_t from) {
  if (mask == 0) return std::max<std::size_t>(from, kMaskedWalls);
  const auto k = static_cast<std::size_t>(std::countr_zero(mask));
  mask &= mask - 1;
  return k;
}

} // namespace

void System::update_thread_layout() {
  const int nt = settings_.threads;
  const std::size_t n = p_.size();
  if (layout_valid_ && layout_threads_ == nt && block_.size() == static_cast<std::size_t>(nt) + 1 && block_.back() == n)
    return;
  const auto nb = static_cast<std::size_t>(nt);
  // Cut where the work (list entries, plus the walls and integration of each grain, worth about
  // kGrainWorkInEntries entries) is split evenly; the work is monotone in the index, so a binary
  // search finds it.
  block_.assign(nb + 1, n);
  block_[0] = 0;
  const double total = static_cast<double>(list_start_[n]) + kGrainWorkInEntries * static_cast<double>(n);
  for (std::size_t b = 1; b < nb; ++b) {
    const double target = total * static_cast<double>(b) / static_cast<double>(nb);
    std::size_t lo = block_[b - 1], hi = n;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (static_cast<double>(list_start_[mid]) + kGrainWorkInEntries * static_cast<double>(mid) < target) lo = mid + 1;
      else hi = mid;
    }
    block_[b] = lo;
  }
  // Cut pairs: every entry of block b whose partner lies beyond the block gets a slot, in list
  // order (the order in which block b's loop meets them); the receiving blocks read them by grain.
  cross_base_.assign(nb + 1, 0);
  std::vector<std::vector<CrossShare>> in(nb);
  int slot = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    cross_base_[b] = static_cast<std::size_t>(slot);
    for (std::size_t k = list_start_[block_[b]]; k < list_start_[block_[b + 1]]; ++k) {
      const auto j = static_cast<std::size_t>(list_j_[k]);
      if (j < block_[b + 1]) continue;
      const auto owner = static_cast<std::size_t>(std::upper_bound(block_.begin(), block_.end(), j) - block_.begin()) - 1;
      in[owner].push_back({list_j_[k], slot++});
    }
  }
  cross_base_[nb] = static_cast<std::size_t>(slot);
  cross_in_.clear();
  cross_in_start_.assign(nb + 1, 0);
  for (std::size_t b = 0; b < nb; ++b) {
    std::sort(in[b].begin(), in[b].end(),
              [](const CrossShare& l, const CrossShare& r) { return l.j != r.j ? l.j < r.j : l.slot < r.slot; });
    cross_in_.insert(cross_in_.end(), in[b].begin(), in[b].end());
    cross_in_start_[b + 1] = cross_in_.size();
  }
  cross_f_.assign(static_cast<std::size_t>(slot), Vec3::Zero());
  cross_t_.assign(static_cast<std::size_t>(slot), Vec3::Zero());
  buf_wall_.assign(nb * walls_.size(), Vec3::Zero());
  layout_threads_ = nt;
  layout_valid_ = true;
}

template <RollingModel R, bool Periodic> void System::pair_forces(bool kick) {
  const std::size_t nw = walls_.size();
  const int nt = settings_.threads;
  const auto nb = static_cast<std::size_t>(nt);
  const double dt = settings_.dt, h = 0.5 * dt;
  const Vec3 g = settings_.gravity;
  const double px_len = settings_.periodic_x_length, px_half = 0.5 * px_len; // used when Periodic
  // A rolling torque kept per contact: the EPSD spring, and the CDT torque held at rest.
  constexpr bool rolling_history = R != RollingModel::none;
  if constexpr (rolling_history) { // the model may have been switched on after the list was built
    if (hist_r_.size() != hist_t_.size()) hist_r_.assign(hist_t_.size(), Vec3::Zero());
    if (wall_hist_r_.size() != wall_hist_t_.size()) wall_hist_r_.assign(wall_hist_t_.size(), Vec3::Zero());
  }
  std::vector<WallFace> faces;
  faces.reserve(nw);
  for (std::size_t k = 0; k < nw; ++k) faces.push_back(wall_face(walls_[k], time_));
  update_wall_masks();
  update_thread_layout();
  // The hot loop works on raw arrays.
  Vec3 *const f = p_.f.data(), *const t = p_.t.data(), *const v = p_.v.data(), *const w = p_.w.data();
  const Vec3 *const x = p_.x.data(), *const v_end = v_end_.data(), *const w_end = w_end_.data();
  const Vec3* const f_ext = p_.f_ext.data();
  const double *const radius = p_.radius.data(), *const mass = p_.mass.data(), *const inv_mass = p_.inv_mass.data(),
               *const inv_inertia = p_.inv_inertia.data();
  const int* const material = p_.material.data();
  const std::size_t* const start = list_start_.data();
  const int* const list_j = list_j_.data();
  Vec3* const hist_t = hist_t_.data();
  Vec3* const hist_r = rolling_history ? hist_r_.data() : nullptr;
  Vec3* const whist_t = wall_hist_t_.data();
  Vec3* const whist_r = rolling_history ? wall_hist_r_.data() : nullptr;
  const std::uint64_t* const wall_mask = wall_mask_.data();
  const PairCoefficients* const coeff = coeff_.data();
  const int nmat = nmat_;
  double max_ratio = 0; // largest overlap / radius
  std::size_t contacts = 0;
#pragma omp parallel num_threads(nt) reduction(max : max_ratio) reduction(+ : contacts)
  {
    // Blocks are dealt to the threads there are (OpenMP may give fewer than asked for): the
    // result depends on the layout only, never on which thread ran a block.
    const auto team = static_cast<std::size_t>(omp_get_num_threads());
    const auto tid = static_cast<std::size_t>(omp_get_thread_num());
    Vec3 dummy = Vec3::Zero(); // the rolling spring of the models that keep none
    std::vector<Vec3> bw(nw);  // forces on the walls, summed here (buf_wall_ of two blocks share cache lines)
    for (std::size_t b = tid; b < nb; b += team) {
      const std::size_t lo = block_[b], hi = block_[b + 1];
      std::fill(bw.begin(), bw.end(), Vec3::Zero());
      for (std::size_t i = lo; i < hi; ++i) { // the block's grains receive shares only from the block
        f[i] = mass[i] * g + f_ext[i];
        t[i].setZero();
      }
      for (std::size_t e = cross_base_[b]; e < cross_base_[b + 1]; ++e) { // cut pairs not touching: zero
        cross_f_[e].setZero();
        cross_t_[e].setZero();
      }
      std::size_t slot = cross_base_[b]; // of the next cut pair
      for (std::size_t i = lo; i < hi; ++i) {
        Vec3 fi = Vec3::Zero(), ti = Vec3::Zero();
        const Vec3 xi_ = x[i], vi = v[i], wi = w[i], vi_end = v_end[i], wi_end = w_end[i];
        const double ri = radius[i], inv_mi = inv_mass[i], inv_Ii = inv_inertia[i];
        const PairCoefficients* const ci = coeff + material[i] * nmat;
        // The grain's entries in chunks, each in two passes: first sort them into touching or
        // not, without a branch (about a third are not, in no predictable pattern: a branch
        // per entry costs more than the test), then the contacts.
        constexpr std::size_t kChunk = 32;
        for (std::size_t k0 = start[i]; k0 < start[i + 1]; k0 += kChunk) {
          const std::size_t k1 = std::min(k0 + kChunk, start[i + 1]);
          std::size_t touching[kChunk], touching_slot[kChunk], apart[kChunk];
          std::size_t n_touching = 0, n_apart = 0;
          for (std::size_t k = k0; k < k1; ++k) {
            const auto j = static_cast<std::size_t>(list_j[k]);
            const double rs = ri + radius[j];
            const bool touch = detail::separation<Periodic>(xi_, x[j], px_len, px_half).squaredNorm() < rs * rs;
            touching[n_touching] = k;
            touching_slot[n_touching] = slot;
            apart[n_apart] = k;
            n_touching += touch;
            n_apart += !touch;
            slot += j >= hi;
          }
          for (std::size_t e = 0; e < n_apart; ++e) {
            clear_spring(hist_t[apart[e]]);
            if constexpr (rolling_history) clear_spring(hist_r[apart[e]]);
          }
          for (std::size_t e = 0; e < n_touching; ++e) {
            const std::size_t k = touching[e];
            const auto j = static_cast<std::size_t>(list_j[k]);
            const Vec3 d = detail::separation<Periodic>(xi_, x[j], px_len, px_half);
            const double rj = radius[j], rs = ri + rj;
            const double dist = std::sqrt(d.squaredNorm());
            const double inv_mj = inv_mass[j], inv_Ij = inv_inertia[j];
            ContactGeometry geo;
            geo.n = d / dist;
            geo.overlap = rs - dist;
            geo.R_eff = ri * rj / rs;
            geo.m_eff = 1.0 / (inv_mi + inv_mj);
            geo.arm1 = ri - 0.5 * geo.overlap; // the contact point at the middle of the overlap
            geo.arm2 = rj - 0.5 * geo.overlap;
            geo.R_roll = 2.0 * geo.R_eff; // R_r = 2 R* for a pair (contact_law.hpp, Eq. 23)
            geo.inv_I = inv_Ii + inv_Ij;
            if constexpr (R == RollingModel::epsd) // only EPSD's viscous torque uses it (five divisions)
              geo.I_roll = 1.0 / (1.0 / (1.0 / inv_Ii + ri * ri / inv_mi) + 1.0 / (1.0 / inv_Ij + rj * rj / inv_mj));
            else
              geo.I_roll = 0;
            const Vec3 wj = w[j], wj_end = w_end[j];
            const RelativeMotion rel{vi - v[j] - (geo.arm1 * wi + geo.arm2 * wj).cross(geo.n), wi - wj,
                                     vi_end - v_end[j] - (geo.arm1 * wi_end + geo.arm2 * wj_end).cross(geo.n),
                                     wi_end - wj_end};
            const ContactResult c =
                hertz_mindlin<R>(ci[material[j]], geo, rel, dt, hist_t[k], rolling_history ? hist_r[k] : dummy);
            fi += c.force;
            ti += c.torque1;
            if (j < hi) {
              f[j] -= c.force;
              t[j] += c.torque2;
            } else {
              cross_f_[touching_slot[e]] = -c.force;
              cross_t_[touching_slot[e]] = c.torque2;
            }
            const double r_min = std::min(ri, rj);
            if (geo.overlap > max_ratio * r_min) max_ratio = geo.overlap / r_min;
            ++contacts;
          }
        }
        // Walls: those of the grain's mask in increasing order, then any beyond the mask's
        // kMaskedWalls.
        std::uint64_t mask = wall_mask[i];
        for (std::size_t k = next_wall(mask, 0); k < nw; k = next_wall(mask, k + 1)) {
          const WallFace& face = faces[k];
          Vec3& xi_w = whist_t[i * nw + k];
          Vec3& mk_w = rolling_history ? whist_r[i * nw + k] : dummy;
          Vec3 nrm, q;
          double overlap = 0;
          if (!face.pose.active || !wall_contact(face, xi_, ri, nrm, overlap, q)) {
            clear_spring(xi_w);
            if constexpr (rolling_history) clear_spring(mk_w);
            continue;
          }
          ContactGeometry geo;
          geo.n = nrm;
          geo.overlap = overlap;
          geo.R_eff = ri;
          geo.m_eff = 1.0 / inv_mi;
          geo.arm1 = ri - 0.5 * overlap;
          geo.arm2 = 0;
          geo.R_roll = ri;
          geo.inv_I = inv_Ii;
          geo.I_roll = R == RollingModel::epsd ? 1.0 / inv_Ii + ri * ri / inv_mi : 0.0;
          const WallPose& pose = face.pose;
          const Vec3 v_wall = pose.velocity + pose.omega.cross(q - pose.hinge);
          const RelativeMotion rel{vi - (geo.arm1 * wi).cross(nrm) - v_wall, wi - pose.omega,
                                   vi_end - (geo.arm1 * wi_end).cross(nrm) - v_wall, wi_end - pose.omega};
          const ContactResult c = hertz_mindlin<R>(ci[face.wall->material], geo, rel, dt, xi_w, mk_w);
          fi += c.force;
          ti += c.torque1;
          bw[k] -= c.force;
          if (overlap > max_ratio * ri) max_ratio = overlap / ri;
          ++contacts;
        }
        f[i] += fi;
        t[i] += ti;
      }
      std::copy(bw.begin(), bw.end(), buf_wall_.begin() + static_cast<std::ptrdiff_t>(b * nw));
    }
    if (nb > 1) {
#pragma omp barrier
      for (std::size_t b = tid; b < nb; b += team) {
        for (std::size_t e = cross_in_start_[b]; e < cross_in_start_[b + 1]; ++e) { // shares of the cut pairs
          const CrossShare& s = cross_in_[e];
          f[s.j] += cross_f_[static_cast<std::size_t>(s.slot)];
          t[s.j] += cross_t_[static_cast<std::size_t>(s.slot)];
        }
      }
    }
    if (kick) // second half kick of the block's grains, now that their forces are complete
      for (std::size_t b = tid; b < nb; b += team)
        for (std::size_t i = block_[b]; i < block_[b + 1]; ++i) {
          v[i] += (h * inv_mass[i]) * f[i];
          w[i] += (h * inv_inertia[i]) * t[i];
        }
  }
  for (std::size_t k = 0; k < nw; ++k) {
    wall_force_[k].setZero();
    for (std::size_t b = 0; b < nb; ++b) wall_force_[k] += buf_wall_[b * nw + k];
  }
  stats_.contacts = contacts;
  if (max_ratio > settings_.max_overlap_ratio) {
    double rmin = *std::min_element(p_.radius.begin(), p_.radius.end());
    const double tr = rayleigh_time(materials_[p_.material[0]], rmin);
    throw SolverError(fmt::format(
        "DEM: an overlap reached {:.1f} % of a grain radius at t = {:.6g} s (limit {:.0f} %). Likely causes: the "
        "time step ({:.3g} s = {:.0f} % of the Rayleigh time {:.3g} s) is too large for the impact speeds, grains "
        "were inserted overlapping, or the Young's modulus is too low for the load",
        100 * max_ratio, time_, 100 * settings_.max_overlap_ratio, settings_.dt, 100 * settings_.dt / tr, tr));
  }
}

void System::apply_groups() {
  if (groups_.empty()) return;
  std::vector<Vec3> force(groups_.size(), Vec3::Zero());
  std::vector<double> mass(groups_.size(), 0.0);
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    mass[g] = groups_[g].extra_mass;
    force[g] = groups_[g].extra_mass * settings_.gravity;
  }
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (p_.group[i] >= 0) {
      force[static_cast<std::size_t>(p_.group[i])] += p_.f[i];
      mass[static_cast<std::size_t>(p_.group[i])] += p_.mass[i];
    }
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (p_.group[i] >= 0) {
      const auto g = static_cast<std::size_t>(p_.group[i]);
      p_.t[i].setZero(); // the clump translates only
      if (groups_[g].fixed) {
        p_.f[i].setZero();
        p_.v[i].setZero();
        p_.w[i].setZero();
      } else {
        p_.f[i] = p_.mass[i] * force[g] / mass[g]; // common acceleration
      }
    }
}

void System::compute_forces(bool kick) {
  // With groups the forces are complete only after apply_groups: kick afterwards.
  const bool kick_in_loop = kick && groups_.empty();
  if (p_.size() == 0) {
    for (auto& wf : wall_force_) wf.setZero();
    stats_.contacts = 0;
    return;
  }
  const bool periodic = settings_.periodic_x_length > 0;
  switch (settings_.rolling) {
  case RollingModel::none:
    periodic ? pair_forces<RollingModel::none, true>(kick_in_loop) : pair_forces<RollingModel::none, false>(kick_in_loop);
    break;
  case RollingModel::constant_torque:
    periodic ? pair_forces<RollingModel::constant_torque, true>(kick_in_loop)
             : pair_forces<RollingModel::constant_torque, false>(kick_in_loop);
    break;
  case RollingModel::epsd:
    periodic ? pair_forces<RollingModel::epsd, true>(kick_in_loop) : pair_forces<RollingModel::epsd, false>(kick_in_loop);
    break;
  }
  apply_groups();
  if (kick && !kick_in_loop) {
    const double h = 0.5 * settings_.dt;
    const std::size_t n = p_.size();
#pragma omp parallel for num_threads(settings_.threads) schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      p_.v[i] += (h * p_.inv_mass[i]) * p_.f[i];
      p_.w[i] += (h * p_.inv_inertia[i]) * p_.t[i];
    }
  }
}

} // namespace propdune::dem
