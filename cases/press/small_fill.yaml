# The small twin of the press fill (docs/press.md): a 30 x 20 mm die cavity, 8 mm deep, filled by a feed
# shoe that waits on the die table beside the cavity with its charge, advances over the cavity, dwells
# and returns; on the return its front wall, sliding 0.2 mm above the die top, strikes the fill off flush.
# The density_map observer coarse-grains the filled cavity into the areal-density map (kg/m^2) that the
# regression test and `tiledem compare` work on.
#
# Geometry (metres, z up): the die block assets/meshes/small_die.stl (pocket x in [-15, 15] mm, y in
# [-10, 10] mm, floor z = 0, die top z = 8 mm); the shoe assets/meshes/small_feed_shoe.stl (a shell of four
# walls, 36 x 26 mm inside, 25 mm high) placed with its centre at x = -35 mm: inside x in [-53, -17] mm,
# 2 mm clear of the cavity edge. Its stroke is 35 mm, which brings it centred over the cavity.
#
# The motion (the shoe's clock starts with the `feed` stage): advance 35 mm in 0.10 s (0.35 m/s), dwell
# 0.01 s, return in 0.10 s. Feed-shoe speeds of die-filling studies lie between 0.02 and 0.5 m/s (Wu,
# Dihoru & Cocks 2003, Powder Technol. 134:24-39, who also found that above a critical shoe speed the
# cavity is no longer filled in one pass). At 0.35 m/s with a short dwell the cavity is just short of
# full (mean areal density 6.10 kg/m^2 against 6.43 at 0.25 m/s with a 0.04 s dwell), so that the fill
# depends on the speed, which is what the regression test checks (docs/press.md). A speed change is a
# change of `walls.1.motion.times_s` and of the feed stage's `duration_s`.
#
# Scale: every value is that of the real granules (200-600 um, the sieve of cases/compression); the run
# coarse-grains them x4 (0.8-2.4 mm, about 5100 granules; src/app/scale.h): about 5 granules across the
# cavity depth. About 35 s of CPU on one core (2-4 minutes on the loaded 2-core machine).
description: small press fill (30 x 20 x 8 mm cavity) by a feed shoe, real granules coarse-grained x4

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
  - name: charge                   # the powder in the shoe: about 1.8 times what the cavity holds
    material: granule
    lo_m: [-0.052, -0.012, 0.0095]
    hi_m: [-0.018, 0.012, 0.0320]
    mass_kg: 0.0070
    packing_fraction: 0.32
    seed: 11

  - name: hopper                   # off unless a fill stage names it: the hopper over the shoe, which keeps
    material: granule              # it full during the stroke. Switch it on with
    lo_m: [-0.052, -0.012, 0.0250] #   --set stages.2.kind=fill --set 'stages.2.sources=[hopper]'
    hi_m: [-0.018, 0.012, 0.0320]  # the top 7 mm of the shoe (at its placed pose; the box follows the shoe):
    mass_kg: 0.030                 # every 10 ms what room it has is filled up to the packing fraction, so the
    packing_fraction: 0.32         # shoe fills to its top and stays full (30 g: more than a stroke takes;
    follows: shoe                  # docs/press.md, "A hopper over the shoe")
    seed: 12

walls:
  - name: die
    kind: mesh
    material: steel
    file: ../../assets/meshes/small_die.stl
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
      times_s: [0, 0.10, 0.11, 0.21]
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
    duration_s: 0.21
  - name: settle
    kind: settle
    duration_s: 0.03

observers:
  - kind: density_map
    lo_m: [-0.015, -0.010, 0]      # the cavity: footprint and floor
    hi_m: [0.015, 0.010, 0.008]    # and the die top
    cell_m: 0.001
    width_m: 0.0015                # about one mass-mean simulated granule diameter (1.3 mm)
    stages: [feed]                 # also the map right after the shoe has returned
  - kind: granule_pictures         # granules_plan_NNNNNN.png, granules_side_y_NNNNNN.png (docs/press.md)
    every_s: 0.05                  # and at every stage end: about 14 frames
    lo_m: [-0.058, -0.016, -0.006] # the shoe's path (x from -54 to 19 mm), its width, the die block to the shoe's top
    hi_m: [0.022, 0.016, 0.035]
  - kind: granule_pictures         # section_side_y_NNNNNN.png: the granules of a 4 mm slice through the middle
    prefix: section
    views: [side_y]
    every_s: 0.05
    lo_m: [-0.058, -0.002, -0.006]
    hi_m: [0.022, 0.002, 0.035]

neighbour:
  skin_m: 0.0005                   # m; a flowing bed: 0.5 mm (0.6 r_min) costs the least CPU per run (one
                                   # thread, 2026-12-25: 0.3 mm 18.6-18.9 s, 0.5 17.8, 0.6 18.0-18.1, 0.8
                                   # 19.3-19.6; the lists 21 %, 15 %, 14 %, 12 % of the loop; docs/press.md)

output:
  dir: out/small_fill
  vtk_every_s: 0.02

time_step:
  safety: 0.1

domain:                            # granules that leave it (over the table's edge) are removed
  lo_m: [-0.065, -0.06, -0.01]
  hi_m: [0.065, 0.06, 0.05]
