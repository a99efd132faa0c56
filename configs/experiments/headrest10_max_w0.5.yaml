# Eq. 8 (Tables 9-10, Figures 6-8) on headrest10: y = 0.5*MAX(STH_x) + 0.5*MAX(STH).
extends: base/headrest10.yaml
name: headrest10_max_w0.5
description: "Eq. 8 (Tables 9-10, Figures 6-8)"
objective: {aggregate: max, w1: 0.5, w2: 0.5}
