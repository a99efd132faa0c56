"""The model file format: extends/remove, strict keys, safe coefficients, name checks and
the errors a user gets (a SeatoptError/ModelError, a ValueError, naming file and field)."""

from __future__ import annotations

import builtins
import textwrap
from pathlib import Path

import numpy as np
import pytest

from seatopt import ConfigError, ModelError, SeatoptError, load_model
from seatopt.config.expr import parse_coefficient

BASE = """\
name: chain2
description: two masses in a vertical chain on a moving base
dofs:
  z1: {kind: translation, direction: vertical}
  z2: {kind: translation, direction: vertical}
inputs:
  z0: {kind: translation, direction: vertical}
parameters:
  m1: {value: 3.0, kind: mass}
  m2: {value: 2.0, kind: mass}
  ka: {value: 1000.0, kind: stiffness}
  ca: {value: 10.0, kind: damping}
  kb: {value: 500.0, kind: stiffness}
  cb: {value: 4.0, kind: damping}
  kc: {value: 200.0, kind: stiffness}
inertia:
  m1_z: {coefficient: m1, of: {z1: 1}}
  m2_z: {coefficient: m2, of: {z2: 1}}
elements:
  a: {k: ka, c: ca, delta: {z1: 1, z0: -1}}
  b: {k: kb, c: cb, delta: {z2: 1, z1: -1}}
  c: {k: kc, delta: {z2: 1, z0: -1}}
outputs:
  top: {response: {z2: 1}, input: z0}
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def child(tmp_path: Path, body: str, name: str = "child.yaml") -> Path:
    """A model extending chain2.yaml (written alongside) with ``body`` added."""
    write(tmp_path, "chain2.yaml", BASE)
    return write(tmp_path, name, "extends: chain2.yaml\nname: child\n" + textwrap.dedent(body))


def load_error(path: Path) -> ModelError:
    with pytest.raises(ModelError) as info:
        load_model(path)
    err = info.value
    assert isinstance(err, SeatoptError) and isinstance(err, ValueError)
    assert path.name in str(err)
    return err


# --------------------------------------------------------------------------- extends / remove

def test_base_model_assembles_as_written(tmp_path):
    mats = load_model(write(tmp_path, "chain2.yaml", BASE)).assemble()
    np.testing.assert_array_equal(mats.M[0], np.diag([3.0, 2.0]))
    np.testing.assert_array_equal(mats.K[0], [[1500.0, -500.0], [-500.0, 700.0]])
    np.testing.assert_array_equal(mats.C[0], [[14.0, -4.0], [-4.0, 4.0]])
    np.testing.assert_array_equal(mats.Kb[0], [[1000.0], [200.0]])
    np.testing.assert_array_equal(mats.Cb[0], [[10.0], [0.0]])


def test_extends_remove_add_and_override(tmp_path):
    path = child(tmp_path, """\
        parameters:
          m2: 5.0                                  # a bare number overrides the value only
          kd: {value: 50.0, kind: stiffness}
        elements:
          d: {k: kd, delta: {z2: 1}}               # to the ground, not the base
          b: {k: kb, c: cb, delta: {z2: 2, z1: -1}}  # replaced
        remove:
          elements: [c]
        """)
    model = load_model(path)
    assert model.name == "child"
    assert model.dofs == ["z1", "z2"]
    assert model.kinds[model.param_index["m2"]].value == "mass"
    mats = model.assemble()
    np.testing.assert_array_equal(mats.M[0], np.diag([3.0, 5.0]))
    # a: 1000 on z1 - z0; b: 500 on 2 z2 - z1; d: 50 on z2.
    np.testing.assert_array_equal(mats.K[0], [[1500.0, -1000.0], [-1000.0, 2050.0]])
    np.testing.assert_array_equal(mats.C[0], [[14.0, -8.0], [-8.0, 16.0]])
    np.testing.assert_array_equal(mats.Kb[0], [[1000.0], [0.0]])
    assert "c" not in model.spec.elements and "kd" in model.param_names


def test_extends_a_shipped_model_by_name(tmp_path):
    path = write(tmp_path, "no_neck.yaml", """\
        extends: harsha9
        name: harsha9_no_neck_damper
        elements:
          "54": {k: k54, delta: {z5: 1, z4: -1}}
        remove:
          elements: ["4v"]
        """)
    model, base = load_model(path), load_model("harsha9")
    assert model.dofs == base.dofs
    a, b = model.assemble(), base.assemble()
    p = dict(zip(base.param_names, base.nominal, strict=True))
    z4, z5 = base.dofs.index("z4"), base.dofs.index("z5")
    d_c = a.C[0] - b.C[0]
    expected = np.zeros_like(d_c)
    expected[np.ix_([z4, z5], [z4, z5])] = -p["c54"] * np.array([[1, -1], [-1, 1]])
    expected[z4, z4] -= p["c4v"]
    np.testing.assert_allclose(d_c, expected, rtol=1e-12, atol=1e-9)
    d_k = a.K[0] - b.K[0]
    assert np.count_nonzero(d_k) == 1 and d_k[z4, z4] == pytest.approx(-p["k4v"], rel=1e-12)
    assert a.Kb[0, z4, 0] == 0 and b.Kb[0, z4, 0] == p["k4v"]


def test_extends_cycle_rejected(tmp_path):
    write(tmp_path, "a.yaml", "extends: b.yaml\nname: a\n")
    write(tmp_path, "b.yaml", "extends: a.yaml\nname: b\n")
    err = load_error(tmp_path / "a.yaml")
    assert err.field == "extends" and "cycle" in str(err)


def test_remove_of_a_missing_entry_rejected(tmp_path):
    err = load_error(child(tmp_path, "remove:\n  elements: [a, nothere]\n"))
    assert err.field == "remove.elements.1"
    assert "nothere" in str(err) and err.line == 4


def test_remove_without_extends_rejected(tmp_path):
    err = load_error(write(tmp_path, "m.yaml", BASE + "remove: {elements: [c]}\n"))
    assert err.field == "remove"


def test_extends_unknown_model_rejected(tmp_path):
    with pytest.raises(SeatoptError, match="no_such_model"):
        load_model(write(tmp_path, "m.yaml", "extends: no_such_model\nname: m\n"))


def test_extends_unknown_model_error_names_file_and_field(tmp_path):
    err = load_error(write(tmp_path, "m.yaml", "extends: no_such_model\nname: m\n"))
    assert err.field == "extends" and err.line == 1 and "no_such_model" in str(err)


# --------------------------------------------------------------------------- unknown keys

@pytest.mark.parametrize("body,field,line", [
    ("colour: red\n", "colour", 3),
    ("elements:\n  a: {k: ka, c: ca, delta: {z1: 1, z0: -1}, colour: red}\n", "elements.a.colour", 4),
    ("parameters:\n  ka: {value: 1.0, kind: stiffness, unit: N/m}\n", "parameters.ka.unit", 4),
    ("dofs:\n  z1: {kind: translation, direction: vertical, mass: 3}\n", "dofs.z1.mass", 4),
    ("outputs:\n  top: {response: {z2: 1}, input: z0, over: z0}\n", "outputs.top.over", 4),
])
def test_unknown_keys_rejected(tmp_path, body, field, line):
    err = load_error(child(tmp_path, body))
    assert err.field == field
    assert field in str(err) and "unknown key" in str(err)
    assert err.file is not None and err.file.endswith("child.yaml")
    assert err.line == line


def test_unknown_key_in_a_standalone_file(tmp_path):
    text = BASE.replace("  kc: {value: 200.0, kind: stiffness}",
                        "  kc: {value: 200.0, kind: stiffness, minimum: 0}")
    err = load_error(write(tmp_path, "m.yaml", text))
    assert err.field == "parameters.kc.minimum" and err.line == 15


def test_duplicate_keys_rejected(tmp_path):
    path = write(tmp_path, "m.yaml", BASE + "name: again\n")
    with pytest.raises(SeatoptError, match="duplicate key 'name'"):
        load_model(path)


def test_python_yaml_tags_not_constructed(tmp_path):
    marker = tmp_path / "marker"
    path = write(tmp_path, "m.yaml", BASE.replace(
        "description: two masses", f"description: !!python/object/apply:os.system ['touch {marker}']"
        " # two masses"))
    with pytest.raises(ConfigError):
        load_model(path)
    assert not marker.exists()


# --------------------------------------------------------------------------- coefficients

def test_coefficient_products_parsed():
    m = parse_coefficient("m5*g*l")
    assert m.const == 1.0 and m.powers == {"m5": 1, "g": 1, "l": 1}
    assert m.value({"m5": 6.04, "g": 9.8, "l": 0.1727}) == pytest.approx(6.04 * 9.8 * 0.1727, rel=1e-15)
    m = parse_coefficient("-0.5*k/m")
    assert m.const == -0.5 and m.powers == {"k": 1, "m": -1}
    assert parse_coefficient(" - - l").powers == {"l": 1} and parse_coefficient("- - l").const == 1.0
    assert parse_coefficient(2).const == 2.0 and parse_coefficient(2).powers == {}
    assert parse_coefficient("l/l").powers == {}


def test_coefficient_product_in_a_model(tmp_path):
    path = child(tmp_path, """\
        parameters:
          g: {value: 9.8, kind: acceleration}
          h: {value: 0.4, kind: length}
        stiffness:
          pend: {coefficient: -m2*g*h/2, of: {z2: 1}}
        """)
    K = load_model(path).assemble().K[0]
    assert K[1, 1] == pytest.approx(700.0 - 2.0 * 9.8 * 0.4 / 2, rel=1e-14)
    assert K[0, 0] == 1500.0


# (l+1, l^2, (l) are expressions now: tests/config/test_coefficient_expressions.py)
BAD_COEFFICIENTS = ["__import__('os')", "l+", "l-", "os.system('ls')", "eval('1')", "l**2", "l^k",
                    "(l", "2/0", "l*", "*l", "", "l l", "lambda: 1", "[l]"]


@pytest.mark.parametrize("text", BAD_COEFFICIENTS)
def test_bad_coefficients_rejected(text):
    with pytest.raises(ValueError):
        parse_coefficient(text)


@pytest.mark.parametrize("value", [True, None, [1], {"a": 1}, float("inf"), float("nan")])
def test_non_numbers_rejected(value):
    with pytest.raises(ValueError):
        parse_coefficient(value)


@pytest.mark.parametrize("text", ["__import__('os')", "l+"])
def test_bad_coefficient_in_a_model_names_the_field(tmp_path, text):
    err = load_error(child(tmp_path, f"elements:\n  b: {{k: \"{text}\", delta: {{z2: 1, z1: -1}}}}\n"))
    assert err.field == "elements.b.k" and err.line == 4
    assert text in str(err)


def test_coefficients_are_never_evaluated(tmp_path, monkeypatch):
    marker = tmp_path / "evaluated"
    payload = f"__import__('pathlib').Path('{marker}').touch()"

    def refuse(*args, **kwargs):
        raise AssertionError("eval/exec called")

    monkeypatch.setattr(builtins, "eval", refuse)
    monkeypatch.setattr(builtins, "exec", refuse)
    with pytest.raises(ValueError):
        parse_coefficient(payload)
    err = load_error(child(tmp_path, f"inertia:\n  m1_z: {{coefficient: \"{payload}\", of: {{z1: 1}}}}\n"))
    assert err.field == "inertia.m1_z.coefficient"
    assert not marker.exists()


def test_overflowing_number_in_a_coefficient_rejected(tmp_path):
    with pytest.raises(ValueError):
        parse_coefficient("1e999*k")
    load_error(child(tmp_path, "elements:\n  b: {k: \"1e999*kb\", delta: {z2: 1, z1: -1}}\n"))


# --------------------------------------------------------------------------- undefined names

@pytest.mark.parametrize("body,named", [
    ("elements:\n  b: {k: kb, delta: {z9: 1, z1: -1}}\n", "z9"),  # undefined DOF
    ("elements:\n  b: {k: kb, delta: {z2: 1, u9: -1}}\n", "u9"),  # undefined input
    ("elements:\n  b: {k: kb, delta: {z2: kz, z1: -1}}\n", "kz"),  # undefined parameter in delta
    ("elements:\n  b: {k: k9, delta: {z2: 1, z1: -1}}\n", "k9"),  # undefined parameter as k
    ("elements:\n  b: {c: c9, delta: {z2: 1, z1: -1}}\n", "c9"),  # undefined parameter as c
    ("inertia:\n  m2_z: {coefficient: m9, of: {z2: 1}}\n", "m9"),
    ("inertia:\n  m2_z: {coefficient: m2, of: {z9: 1}}\n", "z9"),
    ("inertia:\n  m2_z: {coefficient: m2, of: {z0: 1}}\n", "z0"),  # an input has no inertia
    ("stiffness:\n  s: {coefficient: ka, of: {z7: 1}}\n", "z7"),
    ("outputs:\n  top: {response: {z9: 1}, input: z0}\n", "z9"),
    ("outputs:\n  top: {response: {z2: 1}, input: u9}\n", "u9"),
    ("outputs:\n  top: {response: {z2: l9}, input: z0}\n", "l9"),
    ("elements:\n  b: {k: kb, delta: {z0: 1}}\n", "moves no DOF"),
    ("elements:\n  b: {delta: {z2: 1, z1: -1}}\n", "'k'"),  # neither spring nor damper
    ("parameters:\n  z1: {value: 1.0, kind: length}\n", "z1"),  # a name used twice
    ("dofs:\n  2z: {kind: translation, direction: vertical}\n", "2z"),  # not a name
])
def test_undefined_names_rejected(tmp_path, body, named):
    err = load_error(child(tmp_path, body))
    assert named in str(err)


def test_undefined_name_error_points_at_its_line(tmp_path):
    err = load_error(child(tmp_path, "elements:\n  b: {k: kb, delta: {z9: 1, z1: -1}}\n"))
    assert err.field is not None and err.field.startswith("elements.b")
    assert err.line == 4
    assert "'dofs'" not in str(err)


# --------------------------------------------------------------------------- mass matrix

def test_dof_without_inertia_rejected(tmp_path):
    err = load_error(child(tmp_path, """\
        dofs:
          y: {kind: translation, direction: vertical}
        elements:
          e: {k: kb, delta: {y: 1, z2: -1}}
        """))
    assert "singular mass matrix" in str(err) and "'y'" in str(err)
    assert err.field == "inertia"


def test_indefinite_mass_matrix_rejected(tmp_path):
    # M = [[3, 0], [0, 2]] + 5 m2 (z1 + z2)^2 - 4 m2 z1^2 = [[5, 10], [10, 12]]: positive
    # diagonal, negative determinant.
    err = load_error(child(tmp_path, """\
        inertia:
          pair: {coefficient: 5*m2, of: {z1: 1, z2: 1}}
          neg: {coefficient: -4*m2, of: {z1: 1}}
        """))
    assert "positive definite" in str(err)


def test_bad_parameter_values_rejected(tmp_path):
    err = load_error(child(tmp_path, "parameters:\n  m2: -1\n"))
    assert err.field == "parameters.m2"
    err = load_error(child(tmp_path, "parameters:\n  ka: {value: -5.0, kind: stiffness}\n"))
    assert err.field == "parameters.ka"
    err = load_error(child(tmp_path, "parameters:\n  ka: {value: 5.0, kind: springiness}\n"))
    assert err.field == "parameters.ka.kind"


# --------------------------------------------------------------------------- overrides

def test_unknown_parameter_in_transmissibility_rejected():
    model = load_model("headrest10")
    with pytest.raises(ModelError, match="k9h"):
        model.frequency_response([1.0], params={"k9h": 100.0}).to_pandas()
    with pytest.raises(ModelError, match="k5h"):
        load_model("harsha9").frequency_response([1.0], params={"k5h": 100.0}).to_pandas()


@pytest.mark.parametrize("value", [-1.0, float("nan"), float("inf")])
def test_inadmissible_override_rejected(value):
    with pytest.raises(ModelError, match="k1v"):
        load_model("harsha9").frequency_response([1.0], params={"k1v": value}).to_pandas()


def test_unknown_output_rejected():
    with pytest.raises(ModelError, match="sth_y"):
        load_model("harsha9").frequency_response([1.0], outputs=["sth_y"])


def test_override_applies():
    model = load_model("harsha9")
    a = model.frequency_response([1.0, 4.5], params={"k1v": 32000.0}).to_pandas()
    b = model.frequency_response([1.0, 4.5]).to_pandas()
    assert not np.allclose(a.sth, b.sth, rtol=1e-6)
    np.testing.assert_array_equal(a.sth_x, b.sth_x)
