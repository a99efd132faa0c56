# Reading variant: the hip (21), pelvis-viscera (32) and lumbar (42) links act
# vertically only, not in both directions.
extends: harsha9
name: harsha9_vertical_links
description: harsha9 with links 21, 32, 42 vertical only
remove:
  elements: [21x, 32x, 42x]
