# Candidate effects for `tiledem loop` on the fine-powder repose pour of tools/loop/repose_air_drag.sh:
# tests/inputs/repose_pour.yaml run as real granules of 0.10-0.15 mm coarse-grained x16 (the simulated
# granules are the pour's 1.6-2.4 mm; the case's values are the real granules', src/app/scale.h).
# The capillary candidate of repose_candidates.yaml is left out: its 2 mm granules' bridge volume
# would be x4096 here, larger than a simulated granule.
candidates:
  # Drag and buoyancy of the interstitial air (src/engine/fluid.h), Schiller-Naumann, air at 20 C at
  # rest. A real 0.125 mm granule (1650 kg/m^3) falls at 0.55 m/s terminal (0.39-0.71 m/s over the
  # sieve), below the pour's 0.8 m/s impact without air; sliding down the heap at 0.1 m/s its drag
  # is 0.15 of its weight.
  # Nominal C = 1 (an isolated sphere); calibrated over log[0.5, 8] (the factor for the shape and the
  # voidage of the stream, Di Felice 1994: the reasons in repose_candidates.yaml).
  - name: air_drag
    source: "Schiller & Naumann 1933, Z. Ver. Dtsch. Ing. 77:318 (drag); Di Felice 1994, Int. J. Multiphase Flow 20:153 (the voidage the factor stands for)"
    set: ['air.drag=schiller_naumann', 'air.viscosity_Pa_s=1.81e-5', 'air.density_kg_m3=1.2']
    nominal: ['air.drag_correction=1']
    params: ['air.drag_correction=log[0.5,8]']
  # Simplified JKR cohesion, as in repose_candidates.yaml (k_c is not scaled: the pull-off force then
  # grows as d^2, Thakur et al. 2016): nominal 1e5 J/m^3, a cohesive stiffness a third of the contact's.
  - name: cohesion_sjkr
    source: "Johnson, Kendall & Roberts 1971, Proc. R. Soc. A 324:301 (simplified JKR as in LIGGGHTS sjkr)"
    set: ['contact.cohesion=sjkr']
    nominal: ['pairs.0.cohesion_energy_J_m3=100000']
    params: ['pairs.0.cohesion_energy_J_m3=[0,300000]']
  # Elasto-plastic hysteretic normal contact (Walton & Braun 1986; Luding 2008): dissipates on unloading.
  - name: hysteretic
    source: "Walton & Braun 1986, J. Rheol. 30:949; Luding 2008, Granular Matter 10:235"
    set: ['contact.normal=hysteretic']
    nominal: ['pairs.*.k2_over_k1=3']
    params: ['pairs.*.k2_over_k1=[1.05,6]']
