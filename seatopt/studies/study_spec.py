"""Study files (``configs/studies/``), read by :func:`load_study`.

A study names the Table 11 cells to run and the paper's values to compare them with.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field

from seatopt.config import paths
from seatopt.config.base import Strict, validate
from seatopt.config.yamlio import load_yaml


class PaperValues(Strict):
    """A row of the paper's Table 11."""

    harsha: float
    headrest: float
    improvement_pct: float


class StudyRow(Strict):
    """One Table 11 objective: the two experiments (one per model) and the paper's values."""

    objective: str
    w1: float
    w2: float
    aggregate: Literal["rms", "max"]
    harsha: str
    headrest: str
    paper: PaperValues


class PaperOptimum(Strict):
    """A table of published optimal seat parameters, and the experiment it belongs to."""

    table: str
    experiment: str
    values: dict[str, float]
    note: str = ""


class Figure(Strict):
    """A figure of the study: nominal vs optimal curves of one or two experiments."""

    number: int
    title: str
    experiments: list[str] = Field(min_length=1, max_length=2)


class Study(Strict):
    """A study file (``configs/studies/``): the cells to run and what to compare them with."""

    name: str
    description: str = ""
    rows: list[StudyRow] = Field(min_length=1)
    extra_experiments: list[str] = Field(default_factory=list)
    paper_optima: list[PaperOptimum] = Field(default_factory=list)
    paper_reported: dict[str, dict[str, float]] = Field(
        default_factory=dict, description="experiment -> metrics the paper reports at its optimum")
    figures: list[Figure] = Field(default_factory=list)

    def experiments(self) -> list[str]:
        """Return every experiment the study runs, each once, in order of appearance."""
        names = [n for r in self.rows for n in (r.harsha, r.headrest)] + self.extra_experiments
        names += [n for f in self.figures for n in f.experiments]
        return list(dict.fromkeys(names))


def load_study(name_or_path: str | Path) -> tuple[Study, Path]:
    """Read and validate a study file (name in ``configs/studies`` or a path)."""
    path = paths.resolve(name_or_path, "studies")
    data, lines = load_yaml(path)
    return validate(Study, data, file=path, lines=lines), path


def load_best_known(study_file: Path) -> dict[str, dict]:
    """Read the best-known objective values (``best_known.yaml`` beside the study file).

    They are written by ``benchmarks/best_known.py`` with an independent optimiser and a
    large budget.
    """
    path = study_file.parent / "best_known.yaml"
    if not path.is_file():
        return {}
    data, _ = load_yaml(path)
    return data or {}
