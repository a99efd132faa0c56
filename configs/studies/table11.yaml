# The study's Table 11 (and Tables 7-10, Figures 3-8), with the paper's published values
# transcribed for comparison. Paper inconsistencies are noted where they bear on a value.
name: table11
description: Headrest effect on optimal seat transmissibility (paper Table 11)

rows:
  - {objective: "0.5*RMS(STH_x) + 0.5*RMS(STH)", w1: 0.5, w2: 0.5, aggregate: rms,
     harsha: harsha9_rms_w0.5, headrest: headrest10_rms_w0.5,
     paper: {harsha: 0.51, headrest: 0.49, improvement_pct: 3.9}}
  - {objective: "0.3*RMS(STH_x) + 0.7*RMS(STH)", w1: 0.3, w2: 0.7, aggregate: rms,
     harsha: harsha9_rms_w0.3, headrest: headrest10_rms_w0.3,
     paper: {harsha: 0.61, headrest: 0.55, improvement_pct: 9.8}}
  - {objective: "max(STH)", w1: 0.0, w2: 1.0, aggregate: max,
     harsha: harsha9_max_w0, headrest: headrest10_max_w0,
     paper: {harsha: 1.00, headrest: 0.50, improvement_pct: 50}}
  - {objective: "RMS(STH_x)", w1: 1.0, w2: 0.0, aggregate: rms,
     harsha: harsha9_rms_w1, headrest: headrest10_rms_w1,
     paper: {harsha: 0.48, headrest: 0.24, improvement_pct: 50}}

# Eq. 8 with 0.5/0.5: Tables 9-10 and Figures 6-8 (not a Table 11 row).
extra_experiments: [harsha9_max_w0.5, headrest10_max_w0.5]

paper_optima:
  - table: "7"
    experiment: harsha9_rms_w0.5
    values: {k1v: 116486, k1h: 15, k2v: 1159330, k2h: 4184, k4v: 54390, k4h: 10543,
             c1v: 396, c1h: 36, c2v: 323, c2h: 123, c4v: 2751, c4h: 1317}
    note: "its nominal column prints k1v=1600 and c4v=324.5, against Table 1's 16000 and 334.5"
  - table: "8"
    experiment: headrest10_rms_w0.5
    values: {k1v: 91190, k1h: 103, k2v: 686639, k2h: 5240, k4v: 14991, k4h: 230, k5v: 2661,
             k5h: 418, c1v: 766, c1h: 89, c2v: 279, c2h: 57, c4v: 2191, c4h: 16, c5v: 2726,
             c5h: 510}
  - table: "9"
    experiment: harsha9_max_w0.5
    values: {k1v: 11701, k1h: 30, k2v: 15412, k2h: 8083, k4v: 1733, k4h: 22970, c1v: 14,
             c1h: 2, c2v: 465, c2h: 4, c4v: 2050, c4h: 1478}
  - table: "10"
    experiment: headrest10_max_w0.5
    values: {k1v: 107013, k1h: 47, k2v: 1057497, k2h: 7729, k4v: 127102, k4h: 240,
             k5v: 2113, k5h: 431, c1v: 436, c1h: 98, c2v: 208, c2h: 91, c4v: 1118, c4h: 17,
             c5v: 2605, c5h: 501}
    note: "the caption says Eq. (7); the text says Tables 9 and 10 are for Eq. (8)"

# Section 3's reported transmissibility at the paper's own optima (weights 0.5/0.5). For
# Eq. 7 the text lists horizontal then vertical, for Eq. 8 vertical then horizontal; the
# mapping follows the text's word order.
paper_reported:
  harsha9_rms_w0.5: {rms_sth_x: 0.64, rms_sth: 1.05, max_sth_x: 1.73, max_sth: 1.93}
  headrest10_rms_w0.5: {rms_sth_x: 0.40, rms_sth: 0.95, max_sth_x: 1.48, max_sth: 1.49}
  harsha9_max_w0.5: {rms_sth: 0.89, rms_sth_x: 0.78, max_sth: 1.79, max_sth_x: 1.20}
  headrest10_max_w0.5: {rms_sth: 0.93, rms_sth_x: 0.37, max_sth: 1.29, max_sth_x: 0.70}

figures:
  - {number: 3, title: "Harsha's model, nominal and optimal, Eq. (7)", experiments: [harsha9_rms_w0.5]}
  - {number: 4, title: "Headrest model, nominal and optimal, Eq. (7)", experiments: [headrest10_rms_w0.5]}
  - {number: 5, title: "Both optima, Eq. (7)", experiments: [harsha9_rms_w0.5, headrest10_rms_w0.5]}
  - {number: 6, title: "Harsha's model, nominal and optimal, Eq. (8)", experiments: [harsha9_max_w0.5]}
  - {number: 7, title: "Headrest model, nominal and optimal, Eq. (8)", experiments: [headrest10_max_w0.5]}
  - {number: 8, title: "Both optima, Eq. (8)", experiments: [harsha9_max_w0.5, headrest10_max_w0.5]}
