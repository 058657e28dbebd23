#include "scale.h"

#include <cmath>
#include <stdexcept>

namespace tiledem {

CaseConfig apply_scale(const CaseConfig& real) {
  if (real.scaled) throw std::invalid_argument("apply_scale: the case is already coarse-grained (the transform is applied once)");
  const double a = real.coarse_grain;
  if (!(std::isfinite(a) && a >= 1.0))
    throw std::invalid_argument("scale.coarse_grain must be a number >= 1 (got " + std::to_string(a) + ")");
  CaseConfig sim = real;
  sim.scaled = true;
  for (double& d : sim.sieve.size_m) d *= a;
  for (PairConfig& p : sim.pairs) {
    p.kn_n_m *= a;                                  // F = k delta: alpha^2 at the same delta / d
    if (p.damping_ns_m) *p.damping_ns_m *= a * a;   // eta ~ sqrt(m k) ~ sqrt(alpha^3 alpha)
    // Liquid bridge: F = 2 pi R gamma cos(theta) f(s sqrt(R / V)), rupture ~ V^(1/3): gamma x alpha
    // gives alpha^2, V x alpha^3 keeps the relative gap and the rupture distance per diameter
    p.surface_tension_n_m *= a;
    p.liquid_volume_m3 *= a * a * a;
  }
  // A stop criterion per granule: a simulated granule is alpha^3 real ones (the same speed)
  // and a stage's own stiffness scales as the pairs' do
  for (StageConfig& st : sim.stages) {
    st.ke_per_granule_j *= a * a * a;
    if (st.kn_n_m) *st.kn_n_m *= a;
  }
  // Drag by the gas: a simulated granule is alpha^3 real ones of diameter d_sim / alpha, each dragged
  // at the same slip (the CFD-DEM parcel rule): the engine takes the real diameter from alpha
  sim.air.coarse_grain = a;
  for (SourceConfig& s : sim.sources)
    if (s.count > 0) s.count = std::max<std::int64_t>(1, std::llround(static_cast<double>(s.count) / (a * a * a)));
  return sim;
}

void add_scale_metrics(const CaseConfig& cfg, std::map<std::string, double>& metrics) {
  metrics["coarse_grain"] = cfg.coarse_grain;
  for (const PairConfig& p : cfg.pairs) {
    const std::string pair = p.a + "-" + p.b;
    metrics["kn_sim_N_m." + pair] = p.kn_n_m;
    if (p.damping_ns_m) metrics["damping_sim_Ns_m." + pair] = *p.damping_ns_m;
  }
}

}  // namespace tiledem
