# Eq. 8 vertical only, Table 11 row 3 on headrest10: y = 0*MAX(STH_x) + 1*MAX(STH).
extends: base/headrest10.yaml
name: headrest10_max_w0
description: "Eq. 8 vertical only, Table 11 row 3"
objective: {aggregate: max, w1: 0, w2: 1}
