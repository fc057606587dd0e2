#pragma once
// Tallies over the measuring window (docs/model.md §3): energy dissipation rates and their parts,
// collision frequencies, energy and angle spectra, block averages for the statistical errors,
// and the split by impact duration. Impacts are counted by their start time. Every impact's
// energy counts in E_d and its parts; only real impacts (is_real_impact, core/impact.hpp) count
// in the collision frequencies, the spectra and the per-impact averages, and the others are
// tallied apart (flagged_tc_elastic, flagged_reload).
#include "core/impact.hpp"
#include "core/state_archive.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace millsim {

/// Sum of dissipated energy and count for one class of impacts.
struct EnergyCount {
  double energy_J = 0;
  std::uint64_t count = 0;
  void add(double e) { energy_J += e, ++count; }
  /// The energy always; the count only for a real impact.
  void add(double e, bool real) { energy_J += e, count += real; }
};

struct SpectrumSettings {
  double energy_min_J = 1e-12;   ///< lower edge of the first energy bin [J]
  int energy_decades = 13;       ///< bins span [energy_min, energy_min * 10^decades)
  int bins_per_decade = 4;
  double angle_bin_deg = 5.0;    ///< angle bin width [deg]
};

/// Blocks for the block-average error of E_d: `count` consecutive blocks of `length_s` from the
/// window's start. The vial motion makes the dissipation rate swing with its phase, so blocks
/// shorter than a period, or not whole periods, see that swing as noise and overstate the error:
/// blocks are whole periods where the window holds at least two.
struct BlockPlan {
  int count = 10;
  double length_s = 0;
};
/// Up to max_blocks blocks, each k whole periods (k as small as keeps count <= max_blocks); the
/// window's tail beyond the last whole block counts in E_d but not in its error. Without a
/// period (still vial) or with a window under two periods: max_blocks equal blocks.
BlockPlan block_plan(double window_s, double period_s, int max_blocks = 10);

class Tallies final : public ImpactSink {
 public:
  /// window = [t_start, t_end); short_contact_s splits impacts by duration (docs/model.md §3);
  /// motion_period_s: the vial motion's period, for the error blocks (block_plan); 0: none.
  /// Dissipation is binned by period (or by a thousandth of the window) and grouped into
  /// blocks at the end, so a window cut short (end_window_at) still gets whole-period blocks.
  /// real_impact_speed_m_s: the normal approach speed from which a contact counts as a real
  /// impact (is_real_impact, core/impact.hpp); 0 counts every contact.
  Tallies(double t_start, double t_end, double short_contact_s, double motion_period_s = 0,
          SpectrumSettings spectra = {}, double real_impact_speed_m_s = 0);
  /// The error blocks over the current window.
  BlockPlan blocks() const { return block_plan(window_s(), bin_s_); }
  void consume(std::span<const Impact> impacts) override;
  /// A run stopped early at t: the window ends there (never before it starts), and the error
  /// blocks that do not fit in it are dropped.
  void end_window_at(double t);
  /// Checkpoint: every sum, bin and count, bit for bit. load_state expects a Tallies
  /// built with the same window and settings and refuses bins of another size.
  void save_state(StateWriter& out) const;
  void load_state(StateReader& in);

  double window_s() const { return t_end_ - t_start_; }
  /// The normal approach speed from which a contact counts as a real impact [m/s].
  double real_impact_speed_m_s() const { return real_speed_; }
  /// Energy of every impact in the window; count of the real ones.
  EnergyCount total, head_on, glancing, ball_ball, ball_wall, ball_side, ball_cap, short_contacts, long_contacts;
  EnergyCount real;  ///< real impacts only: energy and count (the per-impact averages)
  EnergyCount below_real_speed;  ///< the contacts that are not real impacts (slower than the real-impact speed)
  /// The contacts each engine flagged as the same contact going on (TC-elastic, soft reload), at any speed
  EnergyCount flagged_tc_elastic, flagged_reload;
  double normal_J = 0, tangential_J = 0;
  std::uint64_t open_at_end = 0;     ///< impacts still open at the end (partial dissipation)
  std::uint64_t before_window = 0;   ///< impacts that started during the warm-up (not counted)

  /// Energy dissipation rate of a class [W].
  double rate_W(const EnergyCount& c) const { return c.energy_J / window_s(); }
  /// Collision frequency of a class [1/s].
  double frequency_per_s(const EnergyCount& c) const { return static_cast<double>(c.count) / window_s(); }
  /// Standard errors from the block averages (NaN with fewer than 2 blocks): of E_d [W], of the
  /// collision frequency [1/s], of the mean energy per real impact [J], of the head-on share of
  /// E_d (blocks without impacts left out of the ratios).
  double rate_stderr_W() const;
  double frequency_stderr_per_s() const;
  double mean_energy_stderr_J() const;
  double head_on_share_stderr() const;

  /// Energy spectrum of the real impacts (Fig. 2): bin edges [J] and the fraction of real
  /// impacts per bin. The first bin, [0, energy_min), holds the impacts that dissipate (almost)
  /// nothing; then log bins. The fractions sum to 1 but for impacts above the last edge
  /// (energy_above_range).
  std::vector<double> energy_edges_J() const;
  std::vector<double> energy_fraction() const;
  /// Fraction of real impacts dissipating at least `energy_J` (exact when energy_J is a bin
  /// edge, e.g. 1e-5 or 1e-2 J; otherwise from the first edge at or above it).
  double fraction_at_or_above(double energy_J) const;
  std::uint64_t energy_above_range() const { return energy_over_; }
  /// Angle spectrum of the real impacts (Fig. 3): bin edges [deg], fraction of their dissipated
  /// energy and of their number per bin.
  std::vector<double> angle_edges_deg() const;
  std::vector<double> angle_energy_fraction() const;
  std::vector<double> angle_count_fraction() const;
  /// Real impacts whose angle lies in [lo_deg, hi_deg] (whole bins; both on bin edges).
  std::uint64_t impacts_at_angles(double lo_deg, double hi_deg) const;

 private:
  double t_start_, t_end_, short_s_, real_speed_;
  SpectrumSettings spec_;
  double bin_s_;
  /// Per time bin (grouped into error blocks): energy of all impacts, of the head-on ones, of
  /// the real ones, and the count of real ones.
  std::vector<double> bin_J_, bin_head_on_J_, bin_real_J_, bin_real_count_;
  /// Sums over the error blocks of a per-bin record; empty when there are fewer than 2 blocks.
  std::vector<double> block_sums(const std::vector<double>& bins) const;
  std::vector<std::uint64_t> energy_counts_;
  std::uint64_t energy_over_ = 0;
  std::vector<double> angle_J_;
  std::vector<std::uint64_t> angle_counts_;
};

}  // namespace millsim
