# A 1-DOF base-excited oscillator, for tests: mass m on a spring k and a damper c
# to the moving base z0. |z/z0| = sqrt((k^2 + (c w)^2) / ((k - m w^2)^2 + (c w)^2)).
name: oscillator1
description: 1-DOF base-excited mass-spring-damper
dofs:
  z: {kind: translation, direction: vertical, description: "the mass"}
inputs:
  z0: {kind: translation, direction: vertical, description: "the base"}
parameters:
  m: {value: 2.0, kind: mass}
  k: {value: 800.0, kind: stiffness}
  c: {value: 5.0, kind: damping}
inertia:
  m_z: {coefficient: m, of: {z: 1}}
elements:
  s: {k: k, c: c, delta: {z: 1, z0: -1}, description: "spring and damper to the base"}
outputs:
  t: {response: {z: 1}, input: z0, description: "z over z0"}
