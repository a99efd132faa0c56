# The study's 10-DOF model: Harsha's model plus a headrest and a head twist theta about
# the neck joint. Default reading of the project's model specification; values from the
# paper's Tables 1-3. Everything not written here is inherited from harsha9.yaml.
extends: harsha9
name: headrest10
description: 10-DOF headrest model; the head's horizontal motion at the headrest is x4 + l*theta

dofs:
  theta: {kind: rotation, direction: pitch, description: "head twist about the neck joint (X10)"}

parameters:
  # Table 2: headrest and neck
  k5v: {value: 15000, kind: stiffness, description: "headrest, shear (vertical)"}
  c5v: {value: 300, kind: damping, description: "headrest, shear (vertical)"}
  k5h: {value: 4000, kind: stiffness, description: "headrest, normal (horizontal)"}
  c5h: {value: 500, kind: damping, description: "headrest, normal (horizontal)"}
  kr: {value: 772.4, kind: rotational_stiffness, description: "neck torsion"}
  cr: {value: 18.9, kind: rotational_damping, description: "neck torsion"}
  # Table 3: head geometry
  I: {value: 0.02497, kind: inertia, description: "head moment of inertia about its centre of mass"}
  l: {value: 0.1727, kind: length, description: "distance from the headrest to the neck joint"}
  g: {value: 9.8, kind: acceleration, description: "gravity"}

inertia:
  m5_x: {coefficient: m5, of: {x4: 1, theta: l}, description: "head mass at the headrest height l"}
  I_theta: {coefficient: I, of: {theta: 1}, description: "head's own rotary inertia"}

elements:
  5h: {k: k5h, c: c5h, delta: {x4: 1, theta: l, xb: -1}, description: "headrest, normal"}
  5v: {k: k5v, c: c5v, delta: {z5: 1, z0: -1}, description: "headrest, shear"}
  r: {k: kr, c: cr, delta: {theta: 1}, description: "neck torsion"}

# Potential energy terms beyond the springs: 1/2 * coefficient * (combination)^2.
stiffness:
  gravity: {coefficient: -m5*g*l, of: {theta: 1}, description: "inverted pendulum of the head on the neck"}

outputs:
  sth_x: {response: {x4: 1, theta: l}, input: xb, description: "horizontal transmissibility (X8 + l*Theta)/Xb (Eq. 5)"}
