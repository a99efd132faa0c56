# Eq. 7, Table 11 row 2 on headrest10: y = 0.3*RMS(STH_x) + 0.7*RMS(STH).
extends: base/headrest10.yaml
name: headrest10_rms_w0.3
description: "Eq. 7, Table 11 row 2"
objective: {aggregate: rms, w1: 0.3, w2: 0.7}
