#include "sieve.h"

#include <cmath>

#include "contact_model.h"

namespace tiledem {

SieveSampler::SieveSampler(const SieveCurve& c, const std::string& where) {
  auto bad = [&](const std::string& s) { throw ConfigError(where + ": " + s); };
  if (c.size_m.size() < 1 || c.size_m.size() != c.passing.size())
    bad("sieve needs sizes_m and passing_percent of the same length (at least one point)");
  for (std::size_t k = 0; k < c.size_m.size(); ++k) {
    if (!(c.size_m[k] > 0)) bad("sieve size " + std::to_string(k) + " must be > 0");
    if (k > 0 && !(c.size_m[k] > c.size_m[k - 1])) bad("sieve sizes must increase (entry " + std::to_string(k) + ")");
    if (!(c.passing[k] >= 0 && c.passing[k] <= 1)) bad("sieve passing must be within 0..100 %");
    if (k > 0 && c.passing[k] < c.passing[k - 1]) bad("sieve passing must not decrease (entry " + std::to_string(k) + ")");
  }
  if (std::fabs(c.passing.back() - 1.0) > 1e-9) bad("sieve passing must end at 100 %");
  // Intervals with their mass fraction
  if (c.passing[0] > 0) {
    lo_.push_back(0.5 * c.size_m[0]);
    hi_.push_back(c.size_m[0]);
    mass_.push_back(c.passing[0]);
  }
  if (c.size_m.size() == 1) {  // a single size: monodisperse
    lo_.assign(1, c.size_m[0]);
    hi_.assign(1, c.size_m[0] * (1 + 1e-12));
    mass_.assign(1, 1.0);
  }
  for (std::size_t k = 1; k < c.size_m.size(); ++k) {
    double dm = c.passing[k] - c.passing[k - 1];
    if (dm <= 0) continue;
    lo_.push_back(c.size_m[k - 1]);
    hi_.push_back(c.size_m[k]);
    mass_.push_back(dm);
  }
  // Number fraction per interval: mass density dm/dd uniform, number density ~ (dm/dd) / d^3:
  // N_k ~ dm_k / (d1 - d0) * (d0^-2 - d1^-2) / 2.
  std::vector<double> num(lo_.size());
  double tot = 0;
  for (std::size_t k = 0; k < lo_.size(); ++k) {
    double a = lo_[k], b = hi_[k];
    num[k] = mass_[k] / (b - a) * 0.5 * (1 / (a * a) - 1 / (b * b));
    tot += num[k];
  }
  double acc = 0;
  for (std::size_t k = 0; k < lo_.size(); ++k) {
    acc += num[k] / tot;
    cum_number_.push_back(acc);
  }
  cum_number_.back() = 1.0;
}

double SieveSampler::d_mass_mean() const {
  double s = 0;
  for (std::size_t k = 0; k < lo_.size(); ++k) s += mass_[k] * 0.5 * (lo_[k] + hi_[k]);
  return s;
}

}  // namespace tiledem
