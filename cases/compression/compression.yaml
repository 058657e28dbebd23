# The die compression test of the paper (section 4.1, results in 5.1.1) as a case: the 50 mm x 30 mm
# bore of Figure 3, filled by pouring a cloud of granules into it from up to 180 mm, settled, struck off
# flush with the rim, then pressed by a servo punch through 8 compression-decompression cycles between
# 20 kPa and 5 kPa (mean punch pressure). The `compression_cycles` observer analyses the cycles (E of
# the last cycle, irreversible strain, coordination number per cycle) into summary.json `metrics` and
# draws the pressure-strain curves. docs/compression.md gives every choice and its source. The punch
# waits above the cloud during the fill; the press stage sets it on the struck bed (`start_touching`),
# it approaches at 10 mm/s until 1 kPa, then cycles at 2 mm/s. The pour and settle run at 250 N/m
# whatever k is pressed, so that every k of a sweep presses the same packing.
#
# Scale: every value is that of the real granules (200-600 um); the run coarse-grains them x8
# (`scale`: 1.6-4.8 mm, about 5000 in the die; k_sim = 8 k, ke_per_granule_J x 512; src/app/scale.h).
# The stiffness sweep of the paper (Figures 9 and 10; k in N/m of the real granules):
#   tiledem protocol sweep --jobs 2 --out out/sweep
# which is `tiledem sweep cases/compression/compression.yaml --set 'pairs.*.kn_N_m=250,400,...'` followed
# by the E(k) fit, the stiffness bracket for 45.4 MPa and the Z(k) plateau (docs/compression.md).
description: die compression, 8 servo cycles (paper section 4.1), k = 400 N/m, granules coarse-grained x8

materials:
  - name: granule
    density_kg_m3: 1650            # apparent density of spray-dried granules
  - name: steel                    # AISI 304 die and punch

contact:
  normal: linear                   # the paper's linear spring-dashpot
  tangential: spring_coulomb
  rolling: epsd
  cohesion: none                   # dry powder

pairs:
  - materials: [granule, granule]
    kn_N_m: 400                    # real granules (the run: 8 x 400 N/m)
    kt_over_kn: 0.2857142857142857 # 2/7
    restitution: 0.5               # assumed
    friction: 0.5                  # assumed
    rolling_friction: 0.19         # the paper's fit to the 32 deg angle of repose
    rolling_damping_ratio: 0.3
  - materials: [granule, steel]
    kn_N_m: 400
    kt_over_kn: 0.2857142857142857
    restitution: 0.5
    friction_angle_deg: 26         # the paper's AISI 304 wall friction angle
    rolling_friction: 0.19
    rolling_damping_ratio: 0.3

sieve:                             # the typical spray-dried curve without the fines < 200 um (real)
  sizes_m: [0.0002, 0.0003, 0.0004, 0.0005, 0.0006]
  passing_percent: [0, 41.18, 78.82, 95.29, 100]

sources:
  # The protocol's cloud: the bore's cylinder up to 180 mm, at a solid fraction of 0.13 (random
  # placement of the largest granules among the small ones runs out of room much above that), falling at
  # 0.5 m/s. The mass fills the bore at a solid fraction of 0.6 plus 25 % (the overfill that the
  # strike-off removes): pi (25 mm)^2 x 30 mm x 0.6 x 1.25 x 1650 kg/m^3 = 72.9 g.
  - name: feed
    material: granule
    shape: cylinder
    lo_m: [-0.025, -0.025, 0.0005]
    hi_m: [0.025, 0.025, 0.1800]
    mass_kg: 0.0729
    packing_fraction: 0.13
    velocity_m_s: [0, 0, -0.5]

walls:
  # The bore of Figure 3 (50 mm, 30 mm deep), analytic as in the landed sweep: the floor plane and the
  # inside of a cylinder, infinite upwards, so that the overfill stays in the bore's column until the
  # strike-off (granules that bounce out over a 30 mm rim would fall outside the die) and no distance
  # field is needed. The mesh of the same bore is assets/meshes/cylinder_die.stl (a `kind: mesh` wall
  # with voxel_m 0.0004 gives the same contact, with the rim).
  - name: floor
    kind: plane
    material: steel
    point_m: [0, 0, 0]
    normal: [0, 0, 1]
  - name: bore
    kind: cylinder
    material: steel
    center_m: [0, 0, 0]
    axis: [0, 0, 1]
    radius_m: 0.025
  - name: punch                    # covers the bore; waits above the cloud until the press stage
    kind: plane
    material: steel
    point_m: [0, 0, 0.2]
    normal: [0, 0, -1]
    pressure_area_m2: 1.9634954e-3 # the bore, pi (25 mm)^2: the reported pressure is the mean on it
    motion:
      kind: servo
      direction: [0, 0, -1]
      speed_m_s: 0.002             # inertial number ~1e-4 (quasi-static below 1e-3)
      approach_speed_m_s: 0.01     # from touching the highest granule ...
      approach_until_Pa: 1000      # ... until 1 kPa, below every recorded point of the moduli
      target_high_Pa: 20000        # p_max
      target_low_Pa: 5000          # p_min: the granules stay in contact
      cycles: 8                    # the paper's 8

stages:
  - name: pour
    kind: fill
    sources: [feed]
    kn_N_m: 250                    # every pair, poured softly: the same packing for every k of a sweep
    max_duration_s: 0.6
  - name: settle
    kind: settle
    kn_N_m: 250
    ke_per_granule_J: 6.6e-14      # rms speed 2 mm/s for the 335 um mass-mean real granule (3.3e-8 kg)
    max_duration_s: 1.15           # the cloud's fall from 180 mm (0.15 s) plus 1 s, as the landed sweep
  - name: strike_off
    kind: strike_off
    strike_height_m: 0.030         # flush with the rim, as the paper levelled the fill
  - name: relax                    # at the pairs' stiffness from here on
    kind: settle
    ke_per_granule_J: 6.6e-14
    min_duration_s: 0.02           # the overlaps of the soft pour release their energy first (at the struck
                                   # bed's rest the criterion would hold before the new stiffness acts)
    max_duration_s: 1.0
  - name: press
    kind: compress
    walls: [punch]
    start_touching: true           # set the punch on the struck bed
    max_duration_s: 30

observers:
  - kind: compression_cycles
    wall: punch
    floor_z_m: 0                   # the bore floor
    every_steps: 50                # ~2e-5 of strain at 2 mm/s

output:
  dir: out/compression
  vtk_every_s: 0.5
  csv_every_s: 0.005
  checkpoint_every_s: 1.0

time_step:
  safety: 0.1                      # dt = t_c / 10

domain:                            # granules that leave it are removed and counted
  lo_m: [-0.04, -0.04, -0.015]
  hi_m: [0.04, 0.04, 0.22]

scale:
  coarse_grain: 8                  # simulated granules 1.6-4.8 mm

seed: 2024
