# Harsha's 9-DOF seated-occupant model with a rigid seat frame (pan + backrest).
# Default reading of the project's model specification; values from the paper's
# Tables 1 and 3. Paper indices: X1..X9 = z1 x1 z2 x2 z3 x3 z4 x4 z5.
name: harsha9
description: 9-DOF base model (Harsha); the head moves horizontally with the upper torso

dofs:
  z1: {kind: translation, direction: vertical, description: "upper legs m1 (X1)"}
  x1: {kind: translation, direction: horizontal, description: "upper legs m1 (X2)"}
  z2: {kind: translation, direction: vertical, description: "pelvis m2 (X3)"}
  x2: {kind: translation, direction: horizontal, description: "pelvis m2 (X4)"}
  z3: {kind: translation, direction: vertical, description: "viscera m3 (X5)"}
  x3: {kind: translation, direction: horizontal, description: "viscera m3 (X6)"}
  z4: {kind: translation, direction: vertical, description: "upper torso m4 (X7)"}
  x4: {kind: translation, direction: horizontal, description: "upper torso m4, the back (X8)"}
  z5: {kind: translation, direction: vertical, description: "head and neck m5 (X9)"}

inputs:
  z0: {kind: translation, direction: vertical, description: "seat frame vertical motion (X0)"}
  xb: {kind: translation, direction: horizontal, description: "seat frame horizontal motion (Xb)"}

parameters:
  # Table 3: masses
  m1: {value: 15.13, kind: mass, description: "upper legs (left + right)"}
  m2: {value: 8.95, kind: mass, description: "pelvis"}
  m3: {value: 12.92, kind: mass, description: "viscera"}
  m4: {value: 20, kind: mass, description: "upper torso including arms"}
  m5: {value: 6.04, kind: mass, description: "head and neck"}
  # Table 1: seat (cushion and backrest)
  k1v: {value: 16000, kind: stiffness, description: "cushion under the upper legs, vertical"}
  c1v: {value: 104.35, kind: damping, description: "cushion under the upper legs, vertical"}
  k1h: {value: 15, kind: stiffness, description: "cushion under the upper legs, shear"}
  c1h: {value: 14, kind: damping, description: "cushion under the upper legs, shear"}
  k2v: {value: 151625, kind: stiffness, description: "cushion under the pelvis, vertical"}
  c2v: {value: 47, kind: damping, description: "cushion under the pelvis, vertical"}
  k2h: {value: 905, kind: stiffness, description: "cushion under the pelvis, shear"}
  c2h: {value: 15, kind: damping, description: "cushion under the pelvis, shear"}
  k4v: {value: 17200, kind: stiffness, description: "backrest, shear (vertical)"}
  c4v: {value: 334.5, kind: damping, description: "backrest, shear (vertical)"}
  k4h: {value: 2300, kind: stiffness, description: "backrest, normal (horizontal)"}
  c4h: {value: 154, kind: damping, description: "backrest, normal (horizontal)"}
  # Table 1: body
  k21: {value: 2300, kind: stiffness, description: "hip"}
  c21: {value: 61, kind: damping, description: "hip"}
  k32: {value: 177934, kind: stiffness, description: "pelvis-viscera"}
  c32: {value: 4464.47, kind: damping, description: "pelvis-viscera"}
  k42: {value: 7628.02, kind: stiffness, description: "lumbar spine"}
  c42: {value: 832.77, kind: damping, description: "lumbar spine"}
  k43: {value: 748895, kind: stiffness, description: "viscera-torso (vertical)"}
  c43: {value: 14440.2, kind: damping, description: "viscera-torso (vertical)"}
  k54: {value: 5123.28, kind: stiffness, description: "neck, vertical"}
  c54: {value: 137.6, kind: damping, description: "neck, vertical"}
  k34: {value: 25000, kind: stiffness, description: "viscera-torso (horizontal)"}
  c34: {value: 266, kind: damping, description: "viscera-torso (horizontal)"}

# Kinetic energy: T = 1/2 * coefficient * (sum of the listed velocities)^2 per term.
inertia:
  m1_z: {coefficient: m1, of: {z1: 1}}
  m1_x: {coefficient: m1, of: {x1: 1}}
  m2_z: {coefficient: m2, of: {z2: 1}}
  m2_x: {coefficient: m2, of: {x2: 1}}
  m3_z: {coefficient: m3, of: {z3: 1}}
  m3_x: {coefficient: m3, of: {x3: 1}}
  m4_z: {coefficient: m4, of: {z4: 1}}
  m4_x: {coefficient: m4, of: {x4: 1}}
  m5_z: {coefficient: m5, of: {z5: 1}}
  m5_x: {coefficient: m5, of: {x4: 1}, description: "the head moves horizontally with the torso"}

# Spring k and damper c in parallel on delta = sum(coefficient * coordinate).
elements:
  1v: {k: k1v, c: c1v, delta: {z1: 1, z0: -1}, description: "cushion under the upper legs"}
  1h: {k: k1h, c: c1h, delta: {x1: 1, xb: -1}, description: "same, shear"}
  2v: {k: k2v, c: c2v, delta: {z2: 1, z0: -1}, description: "cushion under the pelvis"}
  2h: {k: k2h, c: c2h, delta: {x2: 1, xb: -1}, description: "same, shear"}
  4h: {k: k4h, c: c4h, delta: {x4: 1, xb: -1}, description: "backrest, normal"}
  4v: {k: k4v, c: c4v, delta: {z4: 1, z0: -1}, description: "backrest, shear"}
  21z: {k: k21, c: c21, delta: {z2: 1, z1: -1}, description: "hip, vertical"}
  21x: {k: k21, c: c21, delta: {x2: 1, x1: -1}, description: "hip, horizontal"}
  32z: {k: k32, c: c32, delta: {z3: 1, z2: -1}, description: "pelvis-viscera, vertical"}
  32x: {k: k32, c: c32, delta: {x3: 1, x2: -1}, description: "pelvis-viscera, horizontal"}
  42z: {k: k42, c: c42, delta: {z4: 1, z2: -1}, description: "lumbar spine, vertical"}
  42x: {k: k42, c: c42, delta: {x4: 1, x2: -1}, description: "lumbar spine, horizontal"}
  "43": {k: k43, c: c43, delta: {z4: 1, z3: -1}, description: "viscera-torso, vertical"}
  "34": {k: k34, c: c34, delta: {x3: 1, x4: -1}, description: "viscera-torso, horizontal"}
  "54": {k: k54, c: c54, delta: {z5: 1, z4: -1}, description: "neck, vertical"}

outputs:
  sth: {response: {z5: 1}, input: z0, description: "vertical seat-to-head transmissibility (Eq. 4)"}
  sth_x: {response: {x4: 1}, input: xb, description: "horizontal transmissibility X8/Xb (Eq. 5)"}
