# The damping-test rig of the shipped suspension seat (configs/models/suspension_seat.yaml):
# the same suspension (mass ms, spring ks, damper cs, end stops at +-stroke/2, friction; all
# its values inherited, illustrative) loaded by an inert mass minert rigidly on the suspended
# part instead of the occupant. `seatopt seat-test` sets minert to the mass its spec gives
# (the application standard's; the value below is only a placeholder) and passes a design's
# suspension parameters by name.
extends: suspension_seat
name: suspension_seat_inert_mass
description: the suspension seat's suspension under an inert mass (damping-test rig; illustrative suspension values)

remove:
  dofs: [z1, x1, z2, x2, z3, x3, z4, x4, z5]
  inputs: [xb]
  inertia: [m1_z, m1_x, m2_z, m2_x, m3_z, m3_x, m4_z, m4_x, m5_z, m5_x]
  elements: [1v, 1h, 2v, 2h, 4h, 4v, 21z, 21x, 32z, 32x, 42z, 42x, "43", "34", "54"]
  outputs: [sth, sth_x, cushion_travel]

parameters:
  minert: {value: 75, kind: mass, description: "inert mass on the seat (placeholder: the seat-test spec sets it)"}

inertia:
  minert_z: {coefficient: minert, of: {zs: 1}}
