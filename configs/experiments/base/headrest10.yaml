# Shared settings of the study's cells on the 10-DOF headrest model: the 16 seat
# variables and their bounds (paper Table 4); everything else as for harsha9.
extends: harsha9.yaml
name: headrest10_base
model: {name: headrest10}
variables:
  k5v: {lower: 1500, upper: 150000}
  k5h: {lower: 400, upper: 40000}
  c5v: {lower: 30, upper: 3000}
  c5h: {lower: 50, upper: 5000}
