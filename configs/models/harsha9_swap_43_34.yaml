# Reading variant: element 43 acts horizontally and 34 vertically (the default has
# 43 vertical and 34 horizontal).
extends: harsha9
name: harsha9_swap_43_34
description: harsha9 with 43 horizontal and 34 vertical
elements:
  "43": {k: k43, c: c43, delta: {x4: 1, x3: -1}, description: "viscera-torso, horizontal"}
  "34": {k: k34, c: c34, delta: {z3: 1, z4: -1}, description: "viscera-torso, vertical"}
