# Eq. 7, Table 11 row 1 (and Tables 7-8, Figures 3-5) on headrest10: y = 0.5*RMS(STH_x) + 0.5*RMS(STH).
extends: base/headrest10.yaml
name: headrest10_rms_w0.5
description: "Eq. 7, Table 11 row 1 (and Tables 7-8, Figures 3-5)"
objective: {aggregate: rms, w1: 0.5, w2: 0.5}
