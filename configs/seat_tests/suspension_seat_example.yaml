# An example seat test of the shipped suspension seat: the ISO 10326-1 procedure (SEAT for a
# light and a heavy test person, a damping test with an inert mass) on the model.
#
# ILLUSTRATIVE, NOT A STANDARD CLASS: the floor spectrum (illustrative_floor_psd.csv, a
# vertical acceleration PSD peaking at 2-3 Hz), the test persons' body masses, the inert mass,
# the sine amplitude and the limits below are chosen for this example. The input spectra,
# test-person masses, tolerances and limits of the application standards (ISO 7096, EN 13490,
# ISO 5007) are not reproduced here: take them from the standard and write them into a spec
# like this one.
name: suspension_seat_example
description: "Example seat test of the shipped suspension seat: illustrative floor spectrum, persons, inert mass and limits (not a standard class)"
model: suspension_seat
input: z0
weighting: Wk            # ISO 2631-1 frequency weighting of the vertical (z) seat axis
seat_surface: {of: {z2: 1}}   # the seat-occupant interface: the pelvis on the cushion
travel: susp             # report the suspension's peak deflection (end stops at +-50 mm)
persons:
  # Each person: the occupant's five segment masses scaled by body_mass / 78.2 kg (the model's
  # body read as a 50th-percentile male, as in harsha9_rms_w0.5_seat_occupants.yaml); the
  # seat's own mass ms is not scaled.
  reference_body_mass: 78.2
  masses: [m1, m2, m3, m4, m5]
  source: "illustrative body masses of this example (not the application standard's)"
  members:
    light: {body_mass: 55, description: "light test person (illustrative mass)"}
    heavy: {body_mass: 98, description: "heavy test person (illustrative mass)"}
seat:
  spectrum: {kind: table, file: illustrative_floor_psd.csv, quantity: acceleration}
  duration: 60
  warmup: 5
  fs: 500
  seed: 0
damping:
  model: suspension_seat_inert_mass
  mass_parameter: minert
  mass: 75                # [kg] illustrative inert mass
  response: {output: seat_pan}
  amplitude: 0.01         # [m] peak platform displacement (illustrative)
  frequencies: {start: 0.5, stop: 3.0, step: 0.05}
  settle: 10
  cycles: 5
  samples_per_cycle: 400
  travel: susp
limits:                   # illustrative acceptance limits
  seat: 1.0
  transmissibility: 2.0
  travel: 0.05
