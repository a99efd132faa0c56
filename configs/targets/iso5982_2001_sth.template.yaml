# TEMPLATE of the sidecar of configs/targets/iso5982_2001_sth.csv, which is NOT shipped:
# ISO 5982:2001 is copyrighted and its values could not be sourced for this project.
# Copy this file to iso5982_2001_sth.yaml and iso5982_2001_sth.template.csv to
# iso5982_2001_sth.csv, and fill the table from your copy of the standard: one row per
# frequency the standard tabulates, frequency [Hz] strictly increasing, modulus (the
# mean STH, 1), phase [deg] (its mean phase; a lag is negative), lower and upper (its
# range; both or neither). Say in source which table and edition the values are from.
seatopt_target: 1
quantity: sth
unit: "1"
source: "ISO 5982:2001, table of idealised seat-to-head transmissibility values (say which table and edition)"
description: "vertical STH of the seated body, mean and range (user-supplied)"
output: sth
