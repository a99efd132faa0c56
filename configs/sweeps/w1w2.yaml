# The weight of the horizontal direction, w1, from 0 to 1 by 0.1 (w2 = 1 - w1 follows),
# on the RMS objective (paper Eq. 7) of both models: the trade-off between horizontal
# and vertical transmissibility at the optimum. Run it with `make sweep` or
# `seatopt sweep w1w2`; try it small with `--set optimizer.max_generations=20 --seeds 2`.
name: w1w2
description: |
  Trade-off of the optimal seat between horizontal and vertical comfort: w1 from 0 to 1 (Eq. 7).
experiments: [harsha9_rms_w0.5, headrest10_rms_w0.5]
axes:
  objective.w1: {from: 0, to: 1, step: 0.1}
mode: product
seeds: [0, 1, 2, 3, 4]
output: runs/sweeps
