# The weight of the horizontal direction, w1, from 0 to 1 by 0.1 (w2 = 1 - w1 follows),
# on the RMS objective (paper Eq. 7) of both models: the optimal seat at every weighting
# (docs/results/w1w2-sweep.md: one design from 0.1 to 0.9, so no trade-off). Run it with
# `make sweep` or `seatopt sweep w1w2`; try it small with
# `--set optimizer.max_generations=20 --seeds 2`.
name: w1w2
description: |
  The optimal seat at every weighting of horizontal against vertical: w1 from 0 to 1, w2 = 1 - w1 (Eq. 7).
experiments: [harsha9_rms_w0.5, headrest10_rms_w0.5]
axes:
  objective.w1: {from: 0, to: 1, step: 0.1}
mode: product
seeds: [0, 1, 2, 3, 4]
output: runs/sweeps
