# The worked calibration example that runs (docs/guide/occupants.md): harsha9_fit_iso5982's
# fit, with the same variables and bounds, to a SYNTHETIC target,
# configs/targets/harsha9_synthetic_sth.csv: harsha9's own STH with six body parameters
# changed to known values (stated in its sidecar), with a +-10 % range. It shows a
# calibration at work; it is not a measurement nor a standard's curve. Regenerate the
# target with
#
#   seatopt target harsha9 sth --set k54=3800 --set c54=230 --set k43=500000 \
#     --set c43=11000 --set k32=140000 --set c32=3300 --envelope 0.1 \
#     --fmin 0.5 --fmax 20 --df 0.25 --out configs/targets/harsha9_synthetic_sth.csv \
#     --source "synthetic, not a measurement" \
#     --description "worked example of docs/guide/occupants.md"
extends: harsha9_fit_iso5982.yaml
name: harsha9_fit_synthetic
description: "harsha9's neck, viscera-torso and pelvis-viscera links fitted to a synthetic STH (worked example)"
objective:
  terms:
    sth_fit: {output: sth, aggregate: fit, target: ../targets/harsha9_synthetic_sth.csv}
