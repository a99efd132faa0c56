"""Studies built from runs: Table 11 and its report, regression against stored results."""
