# The angle of repose of the dry spray-dried powder (paper §4.3, Figure 5; §5.1.3, Figures 12 and 13):
# top glass funnel -> ball valve -> bottom glass funnel -> hatch -> heap on a flat plate, the angle from
# the video by image analysis. The case cases/lab/repose.yaml is that set-up; repose_deg is the mean
# angle of the heap's flanks in side views (docs/calibration.md, "Angle of repose").
name: repose_angle
description: angle of repose, funnel - ball valve - funnel - hatch - heap on a flat plate
source: "paper §5.1.3 (text before Figure 13): angle of repose 32°, determined experimentally"
case: ../../../cases/lab/repose.yaml
observables:
  - metric: repose_deg
    value: 32
    uncertainty: 1.0   # an assumption: the paper gives no scatter (twice the 0.5° to which it writes angles)
    unit: deg
