# The wall friction angle of the dry spray-dried powder on float glass (paper §4.2, §5.1.2: "the shear
# cell with a glass plate"): the case of wall_friction_steel with the plate's material set to float
# glass (cases/lab/wall_friction.yaml's header: `walls.1.material=float_glass`).
name: wall_friction_glass
description: wall friction angle, shear cell on a float glass plate
source: "paper §5.1.2 (text after Figure 11): wall friction angle on float glass 25°"
case: ../../../cases/lab/wall_friction.yaml
set: ['walls.1.material=float_glass']
observables:
  - metric: phi_w_deg
    value: 25
    uncertainty: 1.0   # an assumption, as for the steel plate (the paper gives no scatter)
    unit: deg
