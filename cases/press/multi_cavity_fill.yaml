# A die with several cavities (docs/press.md, "A die with several cavities"): the small fill of
# cases/press/small_fill.yaml with its die changed for one that has 2 x 2 cavities. The die is a new mesh
# and this a new case file; no code knows about the die. The paper (its introduction) names the uneven
# filling "both inside a given die cavity and across different cavities in the die"; the density_map
# observer's `cavities` key gives the statistics of each cavity and between them.
#
# Geometry (metres, z up): assets/meshes/multi_cavity_die.stl (tiledem-meshgen, multi_cavity_die() in
# geometry/mesh_generate.h): four pockets of 13.5 x 8.5 mm, 8 mm deep, with 3 mm webs between them, in the
# 30 x 20 mm footprint of the small die (x in [-15, 15] mm, y in [-10, 10] mm), floor z = 0, die top z = 8 mm,
# the same 45 mm table around. Names: `near_*` on the charge side (x < 0, where the shoe waits and the
# powder first drops in), `far_*` at x > 0; `_1` at y < 0, `_2` at y > 0. The same shoe, charge and granules
# as the small fill.
#
# The motion: the slower stroke of the small fill's first choice, 0.25 m/s (advance 35 mm in 0.14 s), a
# 0.04 s dwell, return in 0.14 s: at it the small die's single cavity filled completely (docs/press.md),
# so each cavity here should hold a full bed (its mass is then the cavity volume times the poured bed's
# bulk density, the check of tests/app/test_multi_cavity.cpp). Feed-shoe speeds of die-filling studies
# lie between 0.02 and 0.5 m/s (Wu, Dihoru & Cocks 2003, Powder Technol. 134:24-39). A speed change is a
# change of `walls.1.motion.times_s` and of the feed stage's `duration_s`.
#
# Granules and scale: the real spray-dried granules of cases/compression (200-600 um, 1650 kg/m^3),
# coarse-grained x4 (0.8-2.4 mm simulated, about 5100 granules in the charge; src/app/scale.h): about 5
# granules across the cavity depth and 6-10 across a cavity, the least that keeps a cavity a bed rather
# than a few columns of granules, at the cost of the small fill (x2 would be 8 times the granules and
# 2.8 times the steps). The charge (7.0 g) is 2.3 times what the four cavities hold. About 33 s of CPU
# on one core (about 1 minute on the loaded 2-core machine).
description: press fill of a die with 2 x 2 cavities (13.5 x 8.5 x 8 mm each) by a feed shoe, real granules coarse-grained x4

scale:
  coarse_grain: 4

materials:
  - name: granule
    density_kg_m3: 1650            # apparent density of spray-dried granules (cases/compression)
  - name: steel                    # die and shoe

contact:
  normal: linear
  tangential: spring_coulomb
  rolling: epsd
  cohesion: none

pairs:                             # as cases/compression/compression.yaml (real-granule values)
  - materials: [granule, granule]
    kn_N_m: 25
    kt_over_kn: 0.2857142857142857
    restitution: 0.5
    friction: 0.5
    rolling_friction: 0.19
    rolling_damping_ratio: 0.3
  - materials: [granule, steel]
    kn_N_m: 25
    kt_over_kn: 0.2857142857142857
    restitution: 0.5
    friction_angle_deg: 26         # AISI 304 wall friction angle (the paper)
    rolling_friction: 0.19
    rolling_damping_ratio: 0.3

sieve:                             # the typical spray-dried curve without the fines < 200 um (real)
  sizes_m: [0.0002, 0.0003, 0.0004, 0.0005, 0.0006]
  passing_percent: [0, 41.18, 78.82, 95.29, 100]

sources:
  - name: charge                   # the powder in the shoe: about 2.3 times what the cavities hold
    material: granule
    lo_m: [-0.052, -0.012, 0.0095]
    hi_m: [-0.018, 0.012, 0.0320]
    mass_kg: 0.0070
    packing_fraction: 0.32
    seed: 11

walls:
  - name: die
    kind: mesh
    material: steel
    file: ../../assets/meshes/multi_cavity_die.stl
    voxel_m: 0.0004                # r_min of the simulated granules
  - name: shoe
    kind: mesh
    material: steel
    file: ../../assets/meshes/small_feed_shoe.stl
    translation_m: [-0.035, 0, 0.0082]   # 0.2 mm above the die top, beside the cavity
    shell: true
    shell_thickness_m: 0.001
    voxel_m: 0.0004
    motion:
      kind: waypoints
      times_s: [0, 0.14, 0.18, 0.32]
      positions_m: [[0, 0, 0], [0.035, 0, 0], [0.035, 0, 0], [0, 0, 0]]

stages:
  - name: charge
    kind: fill
    sources: [charge]
    max_duration_s: 0.1
  - name: rest                     # the charge comes to rest in the shoe
    kind: settle
    ke_per_granule_J: 6.6e-14      # rms speed 2 mm/s for the 335 um mass-mean real granule
    max_duration_s: 0.2
  - name: feed                     # advance, dwell, return (strike-off by the shoe)
    kind: move
    walls: [shoe]
    duration_s: 0.32
  - name: settle
    kind: settle
    duration_s: 0.03

observers:
  - kind: density_map
    lo_m: [-0.015, -0.010, 0]      # the four cavities' footprint and floor
    hi_m: [0.015, 0.010, 0.008]    # and the die top
    cavities:                      # each cavity's footprint (the die's pockets)
      - {name: near_1, x_m: [-0.015, -0.0015], y_m: [-0.010, -0.0015]}
      - {name: near_2, x_m: [-0.015, -0.0015], y_m: [0.0015, 0.010]}
      - {name: far_1, x_m: [0.0015, 0.015], y_m: [-0.010, -0.0015]}
      - {name: far_2, x_m: [0.0015, 0.015], y_m: [0.0015, 0.010]}
    cell_m: 0.001
    width_m: 0.0015                # about one mass-mean simulated granule diameter (1.3 mm)
    stages: [feed]                 # also the map right after the shoe has returned
  - kind: granule_pictures         # granules_plan_NNNNNN.png, granules_side_y_NNNNNN.png (docs/press.md)
    every_s: 0.05                  # and at every stage end: about 14 frames
    lo_m: [-0.058, -0.016, -0.006] # the shoe's path (x from -54 to 19 mm), its width, the die block to the shoe's top
    hi_m: [0.022, 0.016, 0.035]
  - kind: granule_pictures         # section_side_y_NNNNNN.png: the granules of a 4 mm slice through the
    prefix: section                # middle of the cavities near_1 and far_1 (y from -10 to -1.5 mm)
    views: [side_y]
    every_s: 0.05
    lo_m: [-0.058, -0.00775, -0.006]
    hi_m: [0.022, -0.00375, 0.035]

neighbour:
  skin_m: 0.0003                   # a flowing bed: a skin of 0.3 mm (0.4 r_min) rebuilds the lists less often

output:
  dir: out/multi_cavity_fill
  vtk_every_s: 0.02

time_step:
  safety: 0.1

domain:                            # granules that leave it (over the table's edge) are removed
  lo_m: [-0.065, -0.06, -0.01]
  hi_m: [0.065, 0.06, 0.05]
