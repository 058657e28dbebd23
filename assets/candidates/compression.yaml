# Candidate effects for `tiledem loop` (docs/loop.md) on a compression case: each is a case-file option
# set that a linear-contact model without it lacks, its nominal strength for the signature run, and the
# parameters to calibrate when it is added (SI, the keys' units: docs/case-file.md).
candidates:
  # Elasto-plastic hysteretic normal contact: loading at k1 = kn_N_m, unloading and reloading at
  # k2 = k2_over_k1 x k1, leaving the plastic overlap (1 - k1/k2) delta_max. Walton & Braun 1986
  # (J. Rheol. 30, 949); Luding 2008 (Granular Matter 10, 235). The compaction of the paper's powder
  # (the paper, §5.1.1: an irreversible strain on every cycle) is what it describes.
  - name: hysteretic
    source: "Walton & Braun 1986, J. Rheol. 30:949; Luding 2008, Granular Matter 10:235"
    set: ['contact.normal=hysteretic']
    nominal: ['pairs.*.k2_over_k1=3']
    params: ['pairs.*.k2_over_k1=[1.05,6]']
  # Cohesion of the simplified JKR type: a force per contact area of cohesion_energy_J_m3 (LIGGGHTS'
  # sjkr), the adhesion of the moist granules (the paper names water as the main adhesion). Johnson,
  # Kendall & Roberts 1971 (Proc. R. Soc. A 324, 301).
  - name: cohesion_sjkr
    source: "Johnson, Kendall & Roberts 1971, Proc. R. Soc. A 324:301 (simplified JKR as in LIGGGHTS sjkr)"
    set: ['contact.cohesion=sjkr']
    nominal: ['pairs.0.cohesion_energy_J_m3=20000']
    params: ['pairs.0.cohesion_energy_J_m3=[0,100000]']
  # Rolling resistance, elastic-plastic spring-dashpot (EPSD): a rolling torque limited to
  # rolling_friction x R x F_n. Ai, Chen, Rotter & Ooi 2011 (Powder Technol. 206, 269), their model C.
  - name: rolling_epsd
    source: "Ai, Chen, Rotter & Ooi 2011, Powder Technol. 206:269 (model C, EPSD)"
    set: ['contact.rolling=epsd']
    nominal: ['pairs.*.rolling_friction=0.3']
    params: ['pairs.*.rolling_friction=[0,0.6]']
  # Pendular liquid bridges (capillary cohesion; the paper, §3.1, names water as the main adhesion of press
  # powders, its tests used dried powder to leave it out): the slot's force, Willett, Adams, Johnson &
  # Seville 2000 (Langmuir 16, 9396), F = 2 pi R gamma cos(theta) / (1 + 2.1 S+ + 10 S+^2), rupture at
  # S_c = (1 + theta/2) V^(1/3) (Lian, Thornton & Adams 1993, J. Colloid Interface Sci. 161, 138).
  # Water: gamma = 0.072 N/m (25 C), kept fixed (a property of the liquid, set with the law).
  # Nominal bridge volume V = 1e-3 of a granule's volume: a 0.7 mm granule (tests/inputs/small_press.yaml,
  # 0.6-0.8 mm) has V_g = 1.80e-10 m^3, so V = 1.8e-13 m^3 (V/R^3 = 4.2e-3, S_c = 56 um = 0.16 R).
  # Reasoning (an assumption, not a measurement of this powder): an industrial press powder holds
  # 5-7 % water (kg per kg dry solid), about 0.09 V_g of water per granule at 6 %; were it all in
  # bridges (about 6 contacts per granule, each bridge shared by two) V would be 0.03 V_g, but most of
  # it sits in the pores of the spray-dried granule, so ~3 % of it at the contacts, 1e-3 V_g. In
  # contact the force does not depend on V (2 pi R gamma cos(theta) = 1.6e-4 N for R = 0.35 mm, 54
  # times the granule's weight, 1.6 % of a contact's force at 20 kPa, 6.5 % at 5 kPa): V sets the
  # range (the rupture distance and the decay with the gap), cos(theta) the strength, so both are
  # calibrated: V over 1e-5 to 1e-2 V_g (V/R^3 from 4e-5 to 0.04: small, pendular bridges),
  # theta over 0-85 degrees (cos 1 to 0.09; 0 = fully wetting water on clay, the nominal). Real
  # values: on a coarse-grained case `scale` (src/app/scale.h) takes gamma x alpha and V x alpha^3,
  # so that the bridge force grows as alpha^2, as the contact forces do.
  - name: capillary
    source: "Willett, Adams, Johnson & Seville 2000, Langmuir 16:9396 (force); Lian, Thornton & Adams 1993, J. Colloid Interface Sci. 161:138 (rupture distance)"
    set: ['contact.cohesion=capillary', 'pairs.*.surface_tension_N_m=0.072']
    nominal: ['pairs.*.liquid_volume_m3=1.8e-13', 'pairs.*.contact_angle_deg=0']
    params: ['pairs.*.liquid_volume_m3=log[1.8e-15,1.8e-12]', 'pairs.*.contact_angle_deg=[0,85]']
  # Hertz's non-linear elastic normal contact instead of the linear spring (Hertz 1882, J. reine angew.
  # Math. 92, 156; Johnson 1985, Contact Mechanics, §4.2): F = 4/3 E* sqrt(R*) delta^(3/2), the contact
  # stiffening with the load. It replaces the linear law, so it replaces the linear stiffness among the
  # calibrated parameters (`replaces`: the declared `pairs.*.kn_N_m` leaves the model, inert under Hertz)
  # and removes the stages' own `kn_N_m` (the soft pour of the compression cases), which the Hertz law
  # refuses. Nominal E: the one that gives the linear law's force at its overlap at 20 kPa on
  # tests/inputs/small_press.yaml (k = 2000 N/m, R = 0.35 mm, F = sigma d^2 = 9.8e-3 N, delta = F/k =
  # 4.9 um; granule-granule E* = E / (2 (1 - nu^2)), nu = 0.25): E = 9.6e7 Pa. Calibrated over two decades
  # around it (log scale).
  - name: hertz
    source: "Hertz 1882, J. reine angew. Math. 92:156; Johnson 1985, Contact Mechanics (Cambridge), section 4.2"
    set: ['contact.normal=hertz', '~stages.*.kn_N_m']
    nominal: ['materials.0.youngs_modulus_Pa=9.6e7']
    params: ['materials.0.youngs_modulus_Pa=log[1e7,1e9]']
    replaces: ['pairs.*.kn_N_m']
