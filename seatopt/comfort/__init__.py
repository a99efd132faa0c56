"""Ride comfort as the standards define it.

* :mod:`seatopt.comfort.weighting`: the ISO 2631-1 / ISO 8041 frequency weightings.
* :mod:`seatopt.comfort.spectra`: input spectra as data (white, ISO 8608 roads, tables).
* :mod:`seatopt.comfort.metrics`: weighted RMS acceleration, SEAT, travel, comfort category,
  vectorised over a batch of designs.
* :mod:`seatopt.comfort.ride`: time-domain ride simulation (``seatopt ride``).
"""
