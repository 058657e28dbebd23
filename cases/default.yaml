# The default case: pour spray-dried granules into the small cylindrical compression die, let them
# settle, and strike the fill off flush with the die top. About 7000 granules; about two minutes on
# 2 cores. It ends with a picture: <out>/granules_section.png, a vertical cut through the die axis with
# the granules coloured by diameter (the run prints its path), plus plots of the kinetic energy, the
# coordination number and the wall forces, and ParaView series granules.pvd and walls.pvd.
#
#   build/src/tiledem run cases/default.yaml --out out/default
#
# Every value below is a REAL-granule value (cases/README.md, "Real granules and the scale law"); the
# run simulates granules 5 times larger (`scale: {coarse_grain: 5}`), with the contact parameters of
# the scale law (src/app/scale.h): diameters x 5, k_n x 5 (400 -> 2000 N/m), ke_per_granule_J x 125.
# Simplifications made to keep it small, stated plainly:
# - The sieve curve is the typical one of spray-dried porcelain-tile powder (literature values, an
#   assumed shape, not a measurement: the paper's own curve, its Figure 2, is not in its text):
#   100 um 2 %, 200 um 15 %, 300 um 50 %, 400 um 82 %, 500 um 96 %, 600 um 100 % passing, with the
#   granules finer than 200 um (15 % of the mass) left out: they would triple the granule count and
#   shrink the time step three-fold. The rest keeps its relative mass fractions (0, 35, 67, 81, 85 of 85 %).
# - The fill depth is 8 mm, set by a lower punch (an analytic plane) at z = 22 mm inside the 30 mm
#   deep bore, as the lower punch sets the fill depth in a press; the die is the mesh
#   assets/meshes/cylinder_die.stl (bore 50 mm, rim at z = 30 mm), used as is.
# - The die's distance field uses 0.25 mm voxels (r_min / 2 of the simulated granules). The default,
#   r_min / 4, would need about 8 times the voxels (~50 M) for this die; granules touch only its
#   flat-faceted bore and the rim here, where the field is exact to float precision (docs/walls.md).
# - Contact parameters: the paper's linear spring of 400 N/m (its value kept for the coordination
#   number; 2000 N/m simulated, which costs sqrt(5) = 2.2 times the time steps of 400 N/m simulated),
#   rolling resistance 0.19 (its fit to the 32 deg repose angle) and the AISI 304 steel wall friction
#   angle of 26 deg; restitution 0.5 and granule friction 0.5 are assumed (not in the paper).
description: pour, settle and strike off spray-dried granules (real values, coarse-grained x5) in the small cylindrical die

materials:
  - name: granule
    density_kg_m3: 1650          # apparent density of spray-dried granules (1.6-1.7 g/cm3)
  - name: steel                  # AISI 304: die and lower punch

contact:
  normal: linear
  tangential: spring_coulomb
  rolling: epsd
  cohesion: none

pairs:
  - materials: [granule, granule]
    kn_N_m: 400
    restitution: 0.5
    friction: 0.5
    rolling_friction: 0.19
    rolling_damping_ratio: 0.3
  - materials: [granule, steel]
    kn_N_m: 400
    restitution: 0.5
    friction_angle_deg: 26
    rolling_friction: 0.19
    rolling_damping_ratio: 0.3

sieve:                           # real granule diameters, cumulative mass passing
  sizes_m: [0.0002, 0.0003, 0.0004, 0.0005, 0.0006]
  passing_percent: [0, 41.18, 78.82, 95.29, 100]

scale:
  coarse_grain: 5                # simulated granules 1-3 mm

neighbour:
  skin_m: 0.0003                 # m (simulated); a pour: 0.3 mm. The default, 0.1 x the smallest diameter
                                 # (0.1 mm), rebuilt the lists every 19 steps of the pour and spent 17.6-18.3 %
                                 # of the loop on them; 0.3 mm 7.2-7.9 %, and 5 % less CPU (one thread,
                                 # 2026-12-25: 31.2-32.0 s against 32.9-33.6; 0.2 mm 34.9 s, 0.5 mm 32.3 s)

sources:
  - name: feed
    material: granule
    lo_m: [-0.015, -0.015, 0.032]  # a box above the bore (radius 25 mm), 2 mm above the rim
    hi_m: [0.015, 0.015, 0.052]
    mass_kg: 0.0195              # 8 mm of fill at a solid fraction of 0.6, plus 25 % heaped above the rim
    packing_fraction: 0.3
    velocity_m_s: [0, 0, -0.3]

walls:
  - name: die
    kind: mesh
    material: steel
    file: ../assets/meshes/cylinder_die.stl   # metres; bore floor z = 0, rim z = 0.030
    voxel_m: 0.00025
  - name: lower_punch
    kind: plane
    material: steel
    point_m: [0, 0, 0.022]
    normal: [0, 0, 1]

stages:
  - name: pour
    kind: fill
    sources: [feed]
    duration_s: 0.15
  - name: settle
    kind: settle
    ke_per_granule_J: 8.0e-13    # per real granule: about 1 cm/s for a 0.3 mm granule (1e-10 J simulated)
    max_duration_s: 0.4
  - name: strike_off
    kind: strike_off
    strike_height_m: 0.030       # flush with the die top, as the paper levelled its fill
    duration_s: 0.01             # let the struck surface relax

output:
  dir: out/default
  vtk_every_s: 0.02
  csv_every_s: 0.002
  checkpoint_every_s: 0.1

time_step:
  safety: 0.1                    # dt = t_c / 10 of the simulated contact: 6x below the stability limit of the damped spring

domain:                          # granules that leave it are removed and counted
  lo_m: [-0.04, -0.04, 0.015]
  hi_m: [0.04, 0.04, 0.06]

seed: 2024
