# As harsha9_comfort_roadC, on the 10-DOF headrest model: the headrest's vertical (shear)
# spring and damper join the variables (bounds as in the paper's Table 4).
extends: harsha9_comfort_roadC.yaml
name: headrest10_comfort_roadC
description: "headrest10: head a_w (Wk), ISO 8608 class C at 20 m/s via the Golden Car, RMS cushion travel <= 2 mm"
model: {name: headrest10}
variables:
  k5v: {lower: 1500, upper: 150000}
  c5v: {lower: 30, upper: 3000}
