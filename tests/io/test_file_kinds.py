"""The one file-kind classifier (``seatopt.io.file_problem``): every kind of path a reader or
writer refuses is named by its own phrase, without the path being opened (a FIFO would block
the test), and the writers' checks let through only what they may replace.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest

from seatopt.errors import OutputError
from seatopt.io import FILE_KINDS, check_output_file, check_output_path, file_problem


def _bind(p: Path) -> None:
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(p))


def _file_on_the_path(p: Path) -> None:
    p.parent.rmdir()
    p.parent.write_text("x")


KINDS = {  # kind -> (how to make it at the path <tmp>/d/x, the words its phrase must hold)
    "missing": (lambda p: None, "does not exist"),
    "file on the path": (_file_on_the_path, "does not exist"),
    "dangling symlink": (lambda p: p.symlink_to(p.parent / "nowhere"), "dangling symlink"),
    "symlink loop": (lambda p: p.symlink_to(p), "symlink loop"),
    "directory": (lambda p: p.mkdir(), "directory"),
    "FIFO": (os.mkfifo, "FIFO"),
    "socket": (_bind, "socket"),
    "device": (lambda p: p.symlink_to("/dev/null"), "device"),
}


def _made(kind: str, tmp: Path) -> Path:
    (tmp / "d").mkdir()
    KINDS[kind][0](tmp / "d" / "x")
    return tmp / "d" / "x"


@pytest.mark.parametrize("kind", list(KINDS))
def test_each_kind_is_named_by_its_phrase(kind, tmp_path):
    problem = file_problem(_made(kind, tmp_path))
    words = KINDS[kind][1]
    assert problem is not None and words in problem, problem
    assert problem in FILE_KINDS.values()
    if kind not in ("missing", "file on the path"):
        assert problem.endswith(", not a regular file"), problem


def test_a_readable_regular_file_is_no_problem_and_a_symlink_is_one_only_unfollowed(tmp_path):
    (tmp_path / "t.csv").write_text("frequency,modulus\n1,1\n")
    (tmp_path / "link.csv").symlink_to(tmp_path / "t.csv")
    assert file_problem(tmp_path / "t.csv") is None
    assert file_problem(tmp_path / "link.csv") is None
    assert file_problem(tmp_path / "link.csv", follow=False) == "is a symlink, not a regular file"
    assert file_problem(tmp_path / "none.csv", allow=("missing",)) is None


def test_an_open_descriptor_is_classified_by_what_it_is(tmp_path):
    fd = os.open(_made("FIFO", tmp_path), os.O_RDWR | os.O_NONBLOCK)
    try:
        assert file_problem(fd) == "is a FIFO, not a regular file"
    finally:
        os.close(fd)


@pytest.mark.parametrize("name, says", [("a\0b.csv", "NUL"), ("x" * 300 + ".csv", "too long")])
def test_a_name_no_file_system_takes_is_a_problem_with_its_reason(name, says, tmp_path):
    problem = file_problem(tmp_path / name)
    assert problem is not None and problem.startswith("cannot be examined") and says in problem, problem


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads every file")
def test_an_unreadable_file_is_named_so(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("x")
    p.chmod(0)
    assert file_problem(p) == "is not readable"


def test_an_output_may_replace_a_file_or_a_dangling_link_but_not_a_fifo(tmp_path):
    check_output_path(tmp_path / "new.csv")
    link = tmp_path / "l"
    link.symlink_to(tmp_path / "nowhere")
    check_output_path(link)  # the atomic rename replaces the link
    with pytest.raises(OutputError, match="the output is a dangling symlink") as e:
        check_output_file(link)  # an output file named by a user: refused
    assert e.value.file == str(link)
    with pytest.raises(OutputError, match="the output is a FIFO, not a regular file"):
        check_output_path(_made("FIFO", tmp_path))
