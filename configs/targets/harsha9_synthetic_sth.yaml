# seatopt target: the sidecar of harsha9_synthetic_sth.csv (what the curve is, its unit, its source)
seatopt_target: 1
quantity: transmissibility
unit: '1'
source: synthetic, not a measurement (computed by seatopt target from harsha9 nominal, output sth, c32=3300,
  c43=11000, c54=230, k32=140000, k43=500000, k54=3800; range +-10 % of the modulus)
description: worked example of docs/guide/occupants.md
output: sth
