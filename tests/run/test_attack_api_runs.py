"""Issue 25 #7, the API's run entry point: nonsense is refused, not run, before any folder
is made (``run_experiment(seeds=[0.5])`` ran seed 0; ``workers=0`` or ``-3`` ran serially;
``workers`` above the limit ``SEATOPT_MAX_WORKERS`` of ``--workers`` ran)."""

from __future__ import annotations

import pytest
from helpers.attack import tiny_sweep

import seatopt
from seatopt.errors import ConfigError
from seatopt.studies.sweep import run_sweep

TINY = {"optimizer.max_generations": 2, "optimizer.population": 4, "optimizer.polish.budget": 0}


@pytest.mark.parametrize("kwargs, field, found", [
    ({"seeds": [0.5]}, "optimizer.seeds", "0.5"),
    ({"seeds": [True]}, "optimizer.seeds", "True"),
    ({"seeds": ["1"]}, "optimizer.seeds", "'1'"),
    ({"seeds": [0], "workers": 0}, "workers", "0"),
    ({"seeds": [0], "workers": -3}, "workers", "-3"),
    ({"seeds": [0], "workers": 1.5}, "workers", "1.5"),
])
def test_run_experiment_refuses_non_integer_seeds_and_workers(kwargs, field, found, tmp_path):
    with pytest.raises(ConfigError) as err:
        seatopt.run_experiment("harsha9_rms_w0.5", out=tmp_path, progress=None, overrides=TINY,
                               **kwargs)
    assert isinstance(err.value, ValueError) and err.value.field == field
    assert found in str(err.value)
    assert list(tmp_path.iterdir()) == []  # no run folder made


def test_whole_seeds_and_workers_still_run(tmp_path):
    import numpy as np

    r = seatopt.run_experiment("harsha9_rms_w0.5", out=tmp_path, progress=None, overrides=TINY,
                               seeds=[np.int64(1)], workers=1)
    assert r.optima["seed"].tolist() == [1]


@pytest.mark.parametrize("api", ["run_experiment", "run_sweep"])
@pytest.mark.parametrize("workers, limit", [(10**6, None), (3, "2")])
def test_the_api_refuses_more_workers_than_the_limit(api, workers, limit, tmp_path, monkeypatch):
    """``--workers`` is bounded by SEATOPT_MAX_WORKERS; the API took any number (a run of
    one seed runs one process, so the old code ran these)."""
    if limit:
        monkeypatch.setenv("SEATOPT_MAX_WORKERS", limit)
    with pytest.raises(ConfigError) as err:
        if api == "run_experiment":
            seatopt.run_experiment("harsha9_rms_w0.5", out=tmp_path / "out", progress=None,
                                   overrides=TINY, seeds=[0], workers=workers)
        else:
            run_sweep(tiny_sweep(tmp_path, output=tmp_path / "out"), progress=None, workers=workers)
    assert err.value.field == "workers" and "SEATOPT_MAX_WORKERS" in str(err.value)
    assert f"{workers} worker processes exceeds the limit {limit or 1024}" in str(err.value)
    assert not (tmp_path / "out").exists()  # no run folder made
