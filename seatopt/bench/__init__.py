"""Benchmarks shipped with the package.

``seatopt bench`` (:mod:`seatopt.bench.frequency`, frequency-response throughput;
``python -m seatopt.bench``) and the time-domain simulator against scipy's ``solve_ivp``
(:mod:`seatopt.bench.timedomain`). They sit beside the studies, above the run machinery:
they time the code, they compute no stored number.
"""
