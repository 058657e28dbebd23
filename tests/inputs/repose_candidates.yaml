# Candidate effects for `tiledem loop` on the short repose pour (tests/inputs/repose_pour.yaml, 1.6-2.4 mm
# granules, not coarse-grained), used by tools/loop/repose_capillary.sh. The lab case's own candidates
# would carry the real granules' values; these are for the 2 mm granules of the test.
candidates:
  # Pendular liquid bridges (Willett et al. 2000 force, Lian et al. 1993 rupture distance). The liquid
  # volume is taken as known (a moisture content is measured: 1e-3 of a 2 mm granule's 4.2e-9 m^3,
  # 4.2e-12 m^3); the wetting angle is calibrated: it sets the strength, 2 pi R gamma cos(theta) in
  # contact = 4.5e-4 N cos(theta) for R = 1 mm, against the granule's weight 6.8e-5 N (so cos(theta)
  # near 0.15 is a bridge about the weight). Nominal 70 deg (cos 0.34).
  - name: capillary
    source: "Willett, Adams, Johnson & Seville 2000, Langmuir 16:9396; Lian, Thornton & Adams 1993, J. Colloid Interface Sci. 161:138"
    set: ['contact.cohesion=capillary', 'pairs.*.surface_tension_N_m=0.072', 'pairs.*.liquid_volume_m3=4.2e-12']
    nominal: ['pairs.*.contact_angle_deg=70']
    params: ['pairs.*.contact_angle_deg=[50,89]']
  # Simplified JKR cohesion (a force per contact area). Nominal 1e5 J/m^3: its cohesive stiffness
  # k_c pi R* = 1e5 x pi x 0.5 mm = 157 N/m, a third of the 500 N/m contact (3e5 J/m^3 made the pour
  # unstable: the net stiffness near zero).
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
  # Drag and buoyancy of the interstitial air (src/engine/fluid.h): Schiller-Naumann drag on each
  # granule, F = C 3 pi mu d (u - v) (1 + 0.15 Re^0.687), and buoyancy; air at 20 C (1.81e-5 Pa s,
  # 1.20 kg/m^3, at rest). Nominal C = 1: an isolated sphere. A 2 mm granule (1650 kg/m^3) falls at
  # 9.0 m/s terminal; at the pour's ~0.8 m/s impact the drag is 1.9 % of its weight, so on this heap the
  # signature is small (the effect is for fine granules: a 0.1 mm one's terminal velocity is 0.39 m/s,
  # and at 0.5 m/s the drag is 1.35 times its weight).
  # Calibrated: C over log[0.5, 8], the factor on the isolated-sphere drag for what the law leaves out:
  # the shape (spray-dried granules are near spheres: of the order of 1.1-1.5, Haider & Levenspiel 1989, Powder Technol.
  # 58, 63, at sphericity 0.9 and Re 1-100) times the voidage of the stream (Di Felice 1994, Int. J.
  # Multiphase Flow 20, 153: eps^-3.7 at low Re, 1.5 at eps = 0.9, 6.6 at 0.6: not computed by the
  # engine); below 1, air entrained by the stream, moving with it, halves the slip at C = 0.5.
  - name: air_drag
    source: "Schiller & Naumann 1933, Z. Ver. Dtsch. Ing. 77:318 (drag); Di Felice 1994, Int. J. Multiphase Flow 20:153 (the voidage the factor stands for)"
    set: ['air.drag=schiller_naumann', 'air.viscosity_Pa_s=1.81e-5', 'air.density_kg_m3=1.2']
    nominal: ['air.drag_correction=1']
    params: ['air.drag_correction=log[0.5,8]']
