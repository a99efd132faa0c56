# The shipped suspension seat (configs/models/suspension_seat.yaml: illustrative suspension
# values, end stops at +-stroke/2 = +-50 mm, friction) designed in the time domain: its
# spring ks, damper cs and friction force ffric for the minimum head VDV (ISO 2631-1 VDV of
# the Wk-weighted vertical head acceleration, m/s^1.75) on a rough input, an ISO 8608 class
# D road at 20 m/s under the Golden Car quarter vehicle (it drives the nominal seat into its
# end stops), with the suspension travel's peak kept inside the stroke (|zs - z0| <= 50 mm:
# no end-stop contact). Every design is simulated by the compiled simulator (20 s evaluated
# after a 5 s warm-up, the road's periodic continuation, at 500 Hz).
#
# Without the stop limit (what the end stops do to the optimum, docs/results/suspension-seat.md):
#   seatopt run suspension_seat_vdv --set constraints.travel.max=1
name: suspension_seat_vdv
description: "suspension seat: spring, damper, friction for minimum head VDV on a class D road, travel inside the stroke"
model: {name: suspension_seat}
variables:
  ks: {lower: 3000, upper: 20000}
  cs: {lower: 100, upper: 2000}
  ffric: {lower: 0, upper: 150}
objective:
  terms:
    head_vdv: {output: sth, aggregate: vdv, weighting: Wk, duration: 20, warmup: 5, fs: 500,
               spectrum: {kind: iso8608, road_class: D, speed: 20, vehicle: golden_car}}
constraints:
  travel: {output: susp_travel, aggregate: peak, max: 0.05, duration: 20, warmup: 5, fs: 500,
           spectrum: {kind: iso8608, road_class: D, speed: 20, vehicle: golden_car}}
# Three variables: a GA of 40 x 40 generations, then an orthogonal pattern search of 800
# evaluations (2,400 evaluations per seed at most).
optimizer:
  population: 40
  max_generations: 40
  stall_generations: 15
  encoding: linear
  polish: {method: orthogonal, budget: 800}
  seeds: [0, 1, 2]
