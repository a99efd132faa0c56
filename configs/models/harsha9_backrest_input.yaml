# Reading variant: the horizontal input enters at the backrest (and headrest) only; the
# seat pan does not move horizontally, so the cushion shear elements act on the body's
# absolute horizontal motion. As f -> 0, STH_x no longer tends to 1.
extends: harsha9
name: harsha9_backrest_input
description: harsha9 with the horizontal input at the backrest/headrest only
elements:
  1h: {k: k1h, c: c1h, delta: {x1: 1}, description: "cushion under the upper legs, shear; pan fixed"}
  2h: {k: k2h, c: c2h, delta: {x2: 1}, description: "cushion under the pelvis, shear; pan fixed"}
