# The Table 11 row 1 cell (Eq. 7, w1 = w2 = 0.5) on harsha9, with two limits a real seat must
# meet, checked on static solutions K q = f relative to the seat frame (z up, x forward):
#  * the pelvis sinks into the cushion by at most 30 mm under the occupant's weight;
#  * the upper torso moves at most 50 mm fore-aft relative to the frame under a steady
#    0.3 g braking deceleration (the frame accelerating at -0.3 g along x).
# The objective is unchanged, so the unconstrained cell is the comparison (README,
# "Design problems as data").
extends: harsha9_rms_w0.5.yaml
name: harsha9_rms_w0.5_seat
description: "Eq. 7, w1 = w2 = 0.5, with static pelvis sag <= 30 mm and torso-to-frame <= 50 mm at 0.3 g"
outputs:
  pelvis_sag: {response: {z2: 1, z0: -1}, input: z0, description: "cushion deflection under the pelvis [m]"}
  torso_to_frame: {response: {x4: 1, xb: -1}, input: xb, description: "upper torso relative to the frame, fore-aft [m]"}
load_cases:
  gravity: {gravity: 9.81, description: "the occupant's weight (standard gravity)"}
  braking: {frame_acceleration: {horizontal: -2.943}, description: "steady 0.3 g deceleration"}
constraints:
  sag: {output: pelvis_sag, load: gravity, aggregate: abs, max: 0.030}
  torso_braking: {output: torso_to_frame, load: braking, aggregate: abs, max: 0.050}
