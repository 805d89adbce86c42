"""The README's promises: exactly two set-up commands, kept in step with CI."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def setup_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Set up", 1)[1].split("\n## ", 1)[0]
    return [b.strip() for b in re.findall(r"```sh\n(.*?)```", section, flags=re.S)]


def test_exactly_two_single_line_setup_commands() -> None:
    cmds = setup_commands()
    assert len(cmds) == 2
    assert all("\n" not in c for c in cmds)
    main_job, tests = cmds
    assert "pip install . " in main_job and "usvplan " in main_job
    assert tests.endswith("pytest") and "'.[test]'" in tests


def test_ci_runs_the_readme_commands_verbatim() -> None:
    ci = (ROOT / ".ci/run").read_text()
    for cmd in setup_commands():
        assert f'"{cmd}"' in ci


def test_main_job_inputs_are_shipped() -> None:
    main_job = setup_commands()[0]
    words = shlex.split(main_job.split("usvplan ", 1)[1])
    inputs = [w for w in words if w.startswith("sample_data/")]
    assert len(inputs) >= 2
    for w in inputs:
        assert (ROOT / w).is_file(), w
