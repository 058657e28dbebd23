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
