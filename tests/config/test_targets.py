"""Target files (``seatopt.config.targets``): CSV and Parquet round trips, and every bad
table or sidecar as one ``seatopt: error:`` line naming the file, the column and the CSV
line, exit status 2 (through ``seatopt curves --target``)."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import assert_error_line

from seatopt.cli import main
from seatopt.config.targets import load_target, write_target
from seatopt.errors import ConfigError

SIDECAR = 'seatopt_target: 1\nquantity: sth\nunit: "1"\nsource: "a test"\n'
GOOD = "frequency,modulus,phase,lower,upper\n1.0,1.1,-3,1.0,1.2\n2.0,1.5,-20,1.3,1.7\n4.0,2.0,-60,1.8,2.2\n"


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_target_reads_back_what_was_written(tmp_path, suffix):
    f = np.array([0.5, 1.0, 2.5])
    m = np.array([1.0, 1.2345678901234567, 0.3])
    t = write_target(tmp_path / f"t{suffix}", f, m, phase_deg=[-1.0, -10.0, -170.0], lower=m * 0.9,
                     upper=m * 1.1, quantity="apparent_mass", unit="kg", source="synthetic, a test",
                     output="am")
    back = load_target(tmp_path / f"t{suffix}")
    for a, b in ((back.frequency, f), (back.modulus, m), (back.lower, m * 0.9), (t.upper, m * 1.1)):
        np.testing.assert_array_equal(a, b)
    assert (back.quantity, back.unit, back.kind) == ("apparent_mass", "kg", "apparent_mass")
    assert back.output == "am"
    assert back.digest() == t.digest()
    if suffix == ".parquet":
        schema = pq.read_schema(tmp_path / "t.parquet")
        assert schema.field("frequency").metadata == {b"unit": b"Hz"}
        assert schema.field("phase").metadata == {b"unit": b"deg"}
        assert schema.field("modulus").metadata == {b"unit": b"kg"}
    other = write_target(tmp_path / "u.csv", f, m * 1.001, quantity="apparent_mass", unit="kg", source="x")
    assert other.digest() != t.digest()


def test_a_sidecar_is_checked_before_anything_is_written(tmp_path):
    with pytest.raises(ConfigError, match="quantity 'apparent_mass' is in 'kg'"):
        write_target(tmp_path / "t.csv", [1.0], [1.0], quantity="apparent_mass", unit="1", source="x")
    assert not any(tmp_path.iterdir())


# (table text or None for GOOD, sidecar text or None for SIDECAR, words of the line, line)
BAD = {
    "nan": (GOOD.replace("1.5,-20", "nan,-20"), None, ("t.csv", "modulus", "empty or NaN"), 3),
    "empty-cell": (GOOD.replace("1.5,-20", ",-20"), None, ("modulus", "empty or NaN"), 3),
    "text": (GOOD.replace("-20", "abc"), None, ("phase", "not a number", "'abc'"), 3),
    "not-increasing": (GOOD.replace("4.0,2.0", "2.0,2.0"), None,
                       ("frequency", "strictly increasing", "2 before"), 4),
    "negative-frequency": (GOOD.replace("1.0,1.1", "-1.0,1.1"), None, ("frequency", "negative"), 2),
    "zero-modulus": (GOOD.replace("1.1,-3,1.0", "0,-3,0"), None, ("modulus", "not > 0"), 2),
    "envelope": (GOOD.replace("1.3,1.7", "1.6,1.7"), None, ("lower", "does not hold the modulus"), 3),
    "unknown-column": (GOOD.replace("phase", "phse"), None, ("t.csv", "unknown column 'phse'"), None),
    "no-modulus": ("frequency,phase\n1,2\n", None, ("column 'modulus' is missing",), None),
    "half-envelope": ("frequency,modulus,lower\n1,2,1\n", None, ("'lower' needs 'upper'",), None),
    "no-rows": ("frequency,modulus\n", None, ("no rows",), None),
    "unit-of-quantity": (None, SIDECAR.replace("sth", "apparent_mass"),
                         ("t.yaml", "unit", "quantity 'apparent_mass' is in 'kg'"), 3),
    "no-source": (None, SIDECAR.replace('source: "a test"\n', ""), ("t.yaml", "source"), None),
    "unknown-quantity": (None, SIDECAR.replace("sth", "stiffness"), ("t.yaml", "quantity"), 2),
    "unknown-key": (None, SIDECAR + "units: kg\n", ("t.yaml", "units", "unknown key"), 5),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_target_is_one_line_naming_file_column_and_line(tmp_path, capsys, case):
    table, sidecar, words, line = BAD[case]
    (tmp_path / "t.csv").write_text(GOOD if table is None else table)
    (tmp_path / "t.yaml").write_text(SIDECAR if sidecar is None else sidecar)
    rc = main(["curves", "harsha9", "--target", str(tmp_path / "t.csv"), "--out", str(tmp_path / "c.csv")])
    out, err = capsys.readouterr()
    msg = assert_error_line(rc, err, *words, out=out)
    if line is not None:
        assert f":{line}:" in msg, msg
    assert not (tmp_path / "c.csv").exists()


@pytest.mark.parametrize("name, says", [("t.txt", "is .csv or .parquet"), ("missing.csv", "does not exist")])
def test_a_target_that_is_no_table_is_one_line(tmp_path, capsys, name, says):
    (tmp_path / "t.txt").write_text(GOOD)
    rc = main(["curves", "harsha9", "--target", str(tmp_path / name)])
    out, err = capsys.readouterr()
    assert_error_line(rc, err, name, says, out=out)


def test_a_missing_sidecar_is_one_line(tmp_path, capsys):
    (tmp_path / "t.csv").write_text(GOOD)
    rc = main(["curves", "harsha9", "--target", str(tmp_path / "t.csv")])
    out, err = capsys.readouterr()
    assert_error_line(rc, err, "t.yaml", "sidecar", out=out)
