"""The manual page renders cleanly and documents every option of every command."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from usvplan.cli import main

MAN = Path(__file__).resolve().parent.parent / "man/usvplan.1"


@pytest.mark.skipif(shutil.which("groff") is None, reason="groff is not installed")
def test_man_page_renders_without_warnings() -> None:
    proc = subprocess.run(["groff", "-man", "-Tutf8", "-ww", "-z", str(MAN)], capture_output=True, text=True)
    assert proc.returncode == 0
    assert proc.stderr == ""


def _options(command: str, capsys) -> set[str]:  # type: ignore[no-untyped-def]
    assert main([command, "--help"]) == 0
    return set(re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", capsys.readouterr().out))


@pytest.mark.parametrize("command", ["chart", "plan", "compare", "batch"])
def test_every_option_is_in_the_man_page(command: str, capsys) -> None:  # type: ignore[no-untyped-def]
    text = MAN.read_text().replace("\\-", "-")
    opts = _options(command, capsys)
    assert len(opts) > 20
    missing = sorted(o for o in opts if o not in text)
    assert missing == []
