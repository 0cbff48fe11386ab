"""Shared fixtures of the activeforce package tests."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    """The repository root (data/scenes lives there)."""
    return ROOT
