# The wall friction angle of the dry spray-dried powder on AISI 304 steel (paper §4.2, §5.1.2: "the shear
# cell with a steel plate", its Figure 4 right). The case cases/lab/wall_friction.yaml is the shear cell
# on a plate of the wall material (docs/calibration.md, "Wall friction"); phi_w_deg, the angle of the
# wall yield locus through the origin, is the wall friction angle.
name: wall_friction_steel
description: wall friction angle, shear cell on an AISI 304 steel plate
source: "paper §5.1.2 (text after Figure 11): wall friction angle on AISI 304 steel 26°"
case: ../../../cases/lab/wall_friction.yaml
observables:
  - metric: phi_w_deg
    value: 26
    # The paper gives no scatter. 1° is an assumption (as for the internal angle): twice the 0.5° to
    # which it writes angles; a measured repeatability replaces it when one is known.
    uncertainty: 1.0
    unit: deg
