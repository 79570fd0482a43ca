"""The development environment is the locked one: requirements/dev.lock pins every Python
package that the tests and the lint use, with hashes, inside pyproject.toml's ranges, and
package-lock.json pins three.js; `make` installs exactly those."""

from __future__ import annotations

import json
import os
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

REPOSITORY = Path(__file__).resolve().parents[1]
LOCK = REPOSITORY / "requirements" / "dev.lock"
# `make test-latest` runs the suite on the newest releases inside the ranges, not the lock.
UNLOCKED = bool(os.environ.get("SPECSHADE_UNLOCKED"))


def locked() -> dict[str, tuple[Requirement, list[str]]]:
    """Each entry of the lock: its requirement (``name==version ; marker``) and its hashes."""
    entries: dict[str, tuple[Requirement, list[str]]] = {}
    current = None
    for line in LOCK.read_text(encoding="utf-8").splitlines():
        text = line.strip().rstrip("\\").strip()
        if not text or text.startswith("#"):
            continue
        if text.startswith("--hash="):
            assert current is not None, line
            current[1].append(text.removeprefix("--hash="))
            continue
        requirement = Requirement(text)
        current = (requirement, [])
        key = canonicalize_name(requirement.name)
        if requirement.marker is None or requirement.marker.evaluate():
            entries[key] = current
    return entries


def declared() -> list[Requirement]:
    project = tomllib.loads((REPOSITORY / "pyproject.toml").read_text(encoding="utf-8"))
    names = (
        project["project"]["dependencies"] + project["project"]["optional-dependencies"]["test"]
    )
    return [Requirement(text) for text in names]


def test_every_entry_is_one_exact_version_with_hashes():
    entries = locked()
    assert len(entries) > 40  # the libraries, the test tools and their dependencies
    for name, (requirement, hashes) in entries.items():
        (specifier,) = requirement.specifier
        assert specifier.operator == "==", name
        assert hashes and all(re.fullmatch(r"sha256:[0-9a-f]{64}", h) for h in hashes), name


def test_the_lock_pins_every_declared_requirement_inside_its_range():
    entries = locked()
    for requirement in declared():
        name = canonicalize_name(requirement.name)
        assert name in entries, f"{name} is declared in pyproject.toml but not locked: make lock"
        (pin,) = entries[name][0].specifier
        assert requirement.specifier.contains(pin.version), (name, str(requirement), pin.version)


def _made_by_make() -> bool:
    return Path(sys.prefix).resolve() == (REPOSITORY / ".venv").resolve()


@pytest.mark.skipif(UNLOCKED, reason="make test-latest: the newest releases, not the lock")
def test_the_environment_holds_exactly_the_locked_versions():
    if not (_made_by_make() or os.environ.get("CI")):
        pytest.skip(f"not the locked environment of make ({sys.prefix})")
    differ = {}
    for name, (requirement, _) in locked().items():
        (pin,) = requirement.specifier
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            installed = None
        if installed != pin.version:
            differ[name] = (pin.version, installed)
    assert differ == {}, f"installed versions differ from {LOCK.name} (locked, installed)"


def test_three_is_locked_at_the_version_package_json_names():
    wanted = json.loads((REPOSITORY / "package.json").read_text(encoding="utf-8"))
    lock = json.loads((REPOSITORY / "package-lock.json").read_text(encoding="utf-8"))
    version = wanted["devDependencies"]["three"]
    entry = lock["packages"]["node_modules/three"]
    assert entry["version"] == version
    assert entry["integrity"].startswith("sha512-")
    installed = REPOSITORY / "node_modules" / "three" / "package.json"
    if installed.exists() and not UNLOCKED:
        assert json.loads(installed.read_text(encoding="utf-8"))["version"] == version
