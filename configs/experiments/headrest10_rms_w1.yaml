# Eq. 7 horizontal only, Table 11 row 4 on headrest10: y = 1*RMS(STH_x) + 0*RMS(STH).
extends: base/headrest10.yaml
name: headrest10_rms_w1
description: "Eq. 7 horizontal only, Table 11 row 4"
objective: {aggregate: rms, w1: 1, w2: 0}
