#include "core/tallies.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace millsim {

BlockPlan block_plan(double window_s, double period_s, int max_blocks) {
  max_blocks = std::max(max_blocks, 1);
  if (!(period_s > 0) || window_s < 2 * period_s) return {max_blocks, window_s / max_blocks};
  const double periods = std::floor(window_s / period_s * (1 + 1e-12));
  const double k = std::ceil(periods / max_blocks);
  return {static_cast<int>(std::floor(periods / k)), k * period_s};
}

namespace {
/// Bin width of the dissipation record: one motion period when the window holds two or more,
/// else a thousandth of the window (grouped by block_plan into ten equal blocks); at most 1e6 bins.
double bin_width(double window_s, double period_s) {
  const double w = period_s > 0 && window_s >= 2 * period_s ? period_s : window_s / 1000;
  return std::fmax(w, window_s / 1e6);
}
}  // namespace

Tallies::Tallies(double t_start, double t_end, double short_contact_s, double motion_period_s, SpectrumSettings spectra,
                 double real_impact_speed_m_s)
    : t_start_(t_start),
      t_end_(t_end),
      short_s_(short_contact_s),
      real_speed_(real_impact_speed_m_s),
      spec_(spectra),
      bin_s_(bin_width(t_end - t_start, motion_period_s)),
      bin_J_(bin_s_ > 0 ? static_cast<std::size_t>(std::ceil((t_end - t_start) / bin_s_)) + 1 : 1, 0.0),
      bin_head_on_J_(bin_J_.size(), 0.0),
      bin_real_J_(bin_J_.size(), 0.0),
      bin_real_count_(bin_J_.size(), 0.0),
      energy_counts_(static_cast<std::size_t>(spectra.energy_decades * spectra.bins_per_decade) + 1, 0),
      angle_J_(static_cast<std::size_t>(std::ceil(90.0 / spectra.angle_bin_deg)), 0.0),
      angle_counts_(angle_J_.size(), 0) {}

void Tallies::consume(std::span<const Impact> impacts) {
  for (const Impact& im : impacts) {
    if (im.t < t_start_ || im.t >= t_end_) {
      before_window += im.t < t_start_;
      continue;
    }
    const double e = im.dissipated_J;
    const bool counts = is_real_impact(im, real_speed_), head = is_head_on(im);
    total.add(e, counts);
    (head ? head_on : glancing).add(e, counts);
    if (im.kind == ImpactKind::ball_ball) {
      ball_ball.add(e, counts);
    } else {
      ball_wall.add(e, counts);
      (im.kind == ImpactKind::ball_side ? ball_side : ball_cap).add(e, counts);
    }
    (im.duration_s <= short_s_ ? short_contacts : long_contacts).add(e, counts);
    normal_J += im.dissipated_normal_J;
    tangential_J += im.dissipated_tangential_J;
    open_at_end += (im.flags & kImpactOpenAtEnd) != 0;
    const std::size_t bin = bin_s_ > 0 ? std::min(static_cast<std::size_t>((im.t - t_start_) / bin_s_), bin_J_.size() - 1) : 0;
    bin_J_[bin] += e;
    if (head) bin_head_on_J_[bin] += e;
    if (im.flags & kImpactTcElastic) flagged_tc_elastic.add(e);
    if (im.flags & kImpactReload) flagged_reload.add(e);
    if (!counts) {
      below_real_speed.add(e);
      continue;
    }
    real.add(e);
    bin_real_J_[bin] += e;
    bin_real_count_[bin] += 1;
    // Energy spectrum: bin 0 is [0, energy_min), then log bins.
    if (e < spec_.energy_min_J) {
      ++energy_counts_[0];
    } else {
      const auto k = 1 + static_cast<std::size_t>(std::floor(std::log10(e / spec_.energy_min_J) * spec_.bins_per_decade));
      if (k < energy_counts_.size()) ++energy_counts_[k];
      else ++energy_over_;
    }
    const auto a = std::min(static_cast<std::size_t>(std::max(im.impact_angle_deg, 0.0) / spec_.angle_bin_deg),
                            angle_J_.size() - 1);
    angle_J_[a] += e;
    ++angle_counts_[a];
  }
}

void Tallies::save_state(StateWriter& out) const {
  out.tag("tallies");
  for (const EnergyCount* c : {&total, &head_on, &glancing, &ball_ball, &ball_wall, &ball_side, &ball_cap, &short_contacts,
                               &long_contacts, &real, &below_real_speed, &flagged_tc_elastic, &flagged_reload})
    out.put(*c);
  for (double x : {normal_J, tangential_J, t_start_, t_end_}) out.put(x);
  for (std::uint64_t x : {open_at_end, before_window, energy_over_}) out.put(x);
  for (const auto* b : {&bin_J_, &bin_head_on_J_, &bin_real_J_, &bin_real_count_}) out.put(*b);
  out.put(energy_counts_);
  out.put(angle_J_);
  out.put(angle_counts_);
}

void Tallies::load_state(StateReader& in) {
  in.tag("tallies");
  for (EnergyCount* c : {&total, &head_on, &glancing, &ball_ball, &ball_wall, &ball_side, &ball_cap, &short_contacts,
                         &long_contacts, &real, &below_real_speed, &flagged_tc_elastic, &flagged_reload})
    in.get(*c);
  for (double* x : {&normal_J, &tangential_J, &t_start_, &t_end_}) in.get(*x);
  for (std::uint64_t* x : {&open_at_end, &before_window, &energy_over_}) in.get(*x);
  for (auto* b : {&bin_J_, &bin_head_on_J_, &bin_real_J_, &bin_real_count_}) in.get_sized(*b, bin_J_.size(), "the time bins");
  in.get_sized(energy_counts_, energy_counts_.size(), "the energy spectrum");
  in.get_sized(angle_J_, angle_J_.size(), "the angle spectrum");
  in.get_sized(angle_counts_, angle_counts_.size(), "the angle counts");
}

void Tallies::end_window_at(double t) { t_end_ = std::fmax(t_start_, std::fmin(t_end_, t)); }

std::vector<double> Tallies::block_sums(const std::vector<double>& bins) const {
  const BlockPlan plan = blocks();
  if (plan.count < 2 || !(bin_s_ > 0)) return {};
  const auto k = static_cast<std::size_t>(std::llround(plan.length_s / bin_s_));
  if (k == 0) return {};  // a window cut below two bins: too short for an error estimate
  std::vector<double> sums(static_cast<std::size_t>(plan.count));
  for (std::size_t blk = 0; blk < sums.size(); ++blk)
    sums[blk] = std::accumulate(bins.begin() + static_cast<long>(blk * k), bins.begin() + static_cast<long>((blk + 1) * k), 0.0);
  return sums;
}

namespace {
/// Standard error of the mean of per-block values (NaN with fewer than 2).
double stderr_of(const std::vector<double>& v) {
  if (v.size() < 2) return NAN;
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double var = 0;
  for (double x : v) var += (x - mean) * (x - mean);
  var /= static_cast<double>(v.size() - 1);
  return std::sqrt(var / static_cast<double>(v.size()));
}
/// Per-block ratios num / den, blocks with den = 0 left out.
std::vector<double> ratios(const std::vector<double>& num, const std::vector<double>& den) {
  std::vector<double> r;
  for (std::size_t k = 0; k < num.size() && k < den.size(); ++k)
    if (den[k] > 0) r.push_back(num[k] / den[k]);
  return r;
}
}  // namespace

double Tallies::rate_stderr_W() const {
  std::vector<double> rate = block_sums(bin_J_);
  for (double& r : rate) r /= blocks().length_s;
  return stderr_of(rate);
}
double Tallies::frequency_stderr_per_s() const {
  std::vector<double> f = block_sums(bin_real_count_);
  for (double& x : f) x /= blocks().length_s;
  return stderr_of(f);
}
double Tallies::mean_energy_stderr_J() const { return stderr_of(ratios(block_sums(bin_real_J_), block_sums(bin_real_count_))); }
double Tallies::head_on_share_stderr() const { return stderr_of(ratios(block_sums(bin_head_on_J_), block_sums(bin_J_))); }

std::vector<double> Tallies::energy_edges_J() const {
  std::vector<double> e(energy_counts_.size() + 1);
  e[0] = 0;
  for (std::size_t k = 1; k < e.size(); ++k)
    e[k] = spec_.energy_min_J * std::pow(10.0, static_cast<double>(k - 1) / spec_.bins_per_decade);
  return e;
}
std::vector<double> Tallies::energy_fraction() const {
  std::vector<double> f(energy_counts_.size(), 0.0);
  if (real.count == 0) return f;
  for (std::size_t k = 0; k < f.size(); ++k) f[k] = static_cast<double>(energy_counts_[k]) / static_cast<double>(real.count);
  return f;
}
double Tallies::fraction_at_or_above(double energy_J) const {
  if (real.count == 0) return NAN;
  const auto edges = energy_edges_J();
  std::uint64_t n = energy_over_;
  for (std::size_t k = 0; k < energy_counts_.size(); ++k)
    if (edges[k] >= energy_J * (1 - 1e-12)) n += energy_counts_[k];
  return static_cast<double>(n) / static_cast<double>(real.count);
}

std::vector<double> Tallies::angle_edges_deg() const {
  std::vector<double> e(angle_J_.size() + 1);
  for (std::size_t k = 0; k < e.size(); ++k) e[k] = std::min(90.0, spec_.angle_bin_deg * static_cast<double>(k));
  return e;
}
std::vector<double> Tallies::angle_energy_fraction() const {
  std::vector<double> f(angle_J_.size(), 0.0);
  const double sum = std::accumulate(angle_J_.begin(), angle_J_.end(), 0.0);
  if (sum <= 0) return f;
  for (std::size_t k = 0; k < f.size(); ++k) f[k] = angle_J_[k] / sum;
  return f;
}
std::vector<double> Tallies::angle_count_fraction() const {
  std::vector<double> f(angle_counts_.size(), 0.0);
  if (real.count == 0) return f;
  for (std::size_t k = 0; k < f.size(); ++k) f[k] = static_cast<double>(angle_counts_[k]) / static_cast<double>(real.count);
  return f;
}

std::uint64_t Tallies::impacts_at_angles(double lo_deg, double hi_deg) const {
  std::uint64_t n = 0;
  for (std::size_t k = 0; k < angle_counts_.size(); ++k) {
    const double a = static_cast<double>(k) * spec_.angle_bin_deg;
    // The last bin also holds 90 deg exactly (and anything rounded past it).
    const bool top = k + 1 == angle_counts_.size() && hi_deg >= 90.0 - 1e-9;
    if (a >= lo_deg - 1e-9 && (a + spec_.angle_bin_deg <= hi_deg + 1e-9 || top)) n += angle_counts_[k];
  }
  return n;
}

}  // namespace millsim
