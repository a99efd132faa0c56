# A 1-DOF rotational oscillator with a lever, for tests: a bar of rotary inertia I
# pivoted at one end; a spring k and a damper c at distance l connect it to the base z0
# (delta = l*theta - z0); a mass mh at height h above the pivot makes it an inverted
# pendulum (potential -1/2*mh*g*h*theta^2). Output: the lever tip's motion l*theta over z0.
#   I th'' + c l^2 th' + (k l^2 - mh g h) th = k l z0 + c l z0'
name: lever1
description: 1-DOF leveraged rotational oscillator with a gravity term
dofs:
  theta: {kind: rotation, direction: pitch, description: "the lever's angle"}
inputs:
  z0: {kind: translation, direction: vertical, description: "the base"}
parameters:
  I: {value: 0.05, kind: inertia}
  l: {value: 0.25, kind: length}
  k: {value: 3000.0, kind: stiffness}
  c: {value: 12.0, kind: damping}
  mh: {value: 4.0, kind: mass}
  g: {value: 9.8, kind: acceleration}
  h: {value: 0.3, kind: length}
inertia:
  I_theta: {coefficient: I, of: {theta: 1}}
elements:
  s: {k: k, c: c, delta: {theta: l, z0: -1}, description: "spring and damper at the lever tip"}
stiffness:
  gravity: {coefficient: -mh*g*h, of: {theta: 1}, description: "inverted pendulum"}
outputs:
  tip: {response: {theta: l}, input: z0, description: "l*theta over z0"}
