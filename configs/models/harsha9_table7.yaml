# Reading variant: Table 7's printed nominal values k1v = 1600 N/m and c4v = 324.5 N*s/m
# instead of Table 1's 16000 and 334.5 (probably typos in Table 7).
extends: harsha9
name: harsha9_table7
description: harsha9 with Table 7's printed k1v and c4v
parameters:
  k1v: 1600
  c4v: 324.5
