# headrest10_pareto_rms with the two seat limits of headrest10_rms_w0.5_seat: static
# pelvis sag under gravity <= 30 mm, torso-to-frame under a 0.3 g braking deceleration
# <= 50 mm (static solutions K q = f relative to the seat frame).
extends: headrest10_pareto_rms.yaml
name: headrest10_pareto_rms_seat
description: "RMS STH_x against RMS STH with the seat limits, NSGA-II"
outputs:
  pelvis_sag: {response: {z2: 1, z0: -1}, input: z0, description: "cushion deflection under the pelvis [m]"}
  torso_to_frame: {response: {x4: 1, xb: -1}, input: xb, description: "upper torso relative to the frame, fore-aft [m]"}
load_cases:
  gravity: {gravity: 9.81, description: "the occupant's weight (standard gravity)"}
  braking: {frame_acceleration: {horizontal: -2.943}, description: "steady 0.3 g deceleration"}
constraints:
  sag: {output: pelvis_sag, load: gravity, aggregate: abs, max: 0.030}
  torso_braking: {output: torso_to_frame, load: braking, aggregate: abs, max: 0.050}
