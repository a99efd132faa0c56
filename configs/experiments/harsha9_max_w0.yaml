# Eq. 8 vertical only, Table 11 row 3 on harsha9: y = 0*MAX(STH_x) + 1*MAX(STH).
extends: base/harsha9.yaml
name: harsha9_max_w0
description: "Eq. 8 vertical only, Table 11 row 3"
objective: {aggregate: max, w1: 0, w2: 1}
