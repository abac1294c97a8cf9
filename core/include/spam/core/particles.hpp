#pragma once
// Particle bookkeeping that is not part of the ODE state: permanent ids and group membership.
#include <algorithm>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace spam {

/// Each particle carries a permanent id (its index at creation) and exactly one group, like a
/// LAMMPS atom type. Terms and step operations select particles by group name; "all" selects
/// every particle. Masses are the scene's one mass unless rezoning has split or merged
/// particles: then `mass` holds one per particle.
struct Particles {
  std::vector<std::int64_t> id;
  std::vector<std::uint8_t> group;       ///< index into group_names
  std::vector<std::string> group_names;
  std::vector<double> mass;              ///< empty: every particle has the scene's mass

  std::size_t size() const { return id.size(); }

  /// Index of a group name; throws std::out_of_range if the scene has no such group.
  std::size_t group_index(std::string_view name) const {
    const auto it = std::find(group_names.begin(), group_names.end(), name);
    if (it == group_names.end()) throw std::out_of_range("no group named " + std::string(name));
    return std::size_t(it - group_names.begin());
  }

  /// New particle k is old particle perm[k]. The copies of the old order are kept between calls
  /// (one set per thread), as in State::permute.
  void permute(std::span<const std::size_t> perm) {
    static thread_local decltype(id) old_id;
    static thread_local decltype(group) old_group;
    static thread_local decltype(mass) old_mass;
    old_id.assign(id.begin(), id.end());
    old_group.assign(group.begin(), group.end());
    old_mass.assign(mass.begin(), mass.end());
    for (std::size_t k = 0; k < perm.size(); ++k) {
      id[k] = old_id[perm[k]];
      group[k] = old_group[perm[k]];
      if (!mass.empty()) mass[k] = old_mass[perm[k]];
    }
  }
};

/// A set of groups chosen by name: the particles a term or operation acts on.
class GroupSelector {
 public:
  GroupSelector() = default;  ///< selects every particle
  /// `names` may hold "all"; unknown names throw std::out_of_range.
  GroupSelector(const Particles& p, std::span<const std::string> names) : mask_(p.group_names.size(), false) {
    for (const auto& n : names) {
      if (n == "all") {
        mask_.clear();
        return;
      }
      mask_[p.group_index(n)] = true;
    }
  }
  bool selects_all() const { return mask_.empty(); }
  bool operator()(std::uint8_t g) const { return mask_.empty() || mask_[g]; }

 private:
  std::vector<bool> mask_;  // empty: all groups
};

}  // namespace spam
