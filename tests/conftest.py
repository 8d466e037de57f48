"""Test wiring for the optional public mission corpus (tests/corpus.py).

A test that takes ``public_mission`` runs once per file of the folder named by
``CARROT_MAV_CONFORMANCE_DIR`` and gets that file's path; a test that takes
``public_corpus`` gets the folder. With the variable unset they skip, saying how to
run them; with it set to a folder that does not exist they error (a typo in CI must not
pass as "nothing to test").
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.corpus import CORPUS_ENV, UNSET_REASON, corpus_dir, corpus_names


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrise ``public_mission`` over the corpus (one placeholder case without one)."""
    if "public_mission" not in metafunc.fixturenames:
        return
    names = corpus_names()
    if names:
        metafunc.parametrize("public_mission", names, ids=names, indirect=True)
    else:
        placeholder = "no-corpus" if corpus_dir() is None else "corpus-folder-missing"
        metafunc.parametrize("public_mission", [placeholder], ids=[placeholder], indirect=True)


@pytest.fixture(scope="session")
def public_corpus() -> Path:
    """The public corpus folder; skips without the variable, errors if it names no folder."""
    root = corpus_dir()
    if root is None:
        pytest.skip(UNSET_REASON)
    if not root.is_dir():
        pytest.fail(f"{CORPUS_ENV}={os.environ[CORPUS_ENV]!r} is not a folder "
                    "(point it at the public corpus, or unset it to leave the corpus out)", pytrace=False)
    return root


@pytest.fixture
def public_mission(request: pytest.FixtureRequest, public_corpus: Path) -> Path:
    """One file of the public corpus."""
    return public_corpus / request.param
