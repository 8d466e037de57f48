"""Test wiring for the optional public mission corpus (tests/corpus.py).

A test that takes ``public_mission`` runs once per file of the folder named by
``CARROT_MAV_CONFORMANCE_DIR`` and gets that file's path; a test that takes
``public_corpus`` gets the folder. With the variable unset they skip, saying how to
run them; with it set to a folder that does not exist they error (a typo in CI must not
pass as "nothing to test").

``px4_demo_flight``: one `carrot-mav fly` flight of the PX4 demo (tests/vs_auto.py), flown
once per session for the tests that assert different things about it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from tests.corpus import CORPUS_ENV, UNSET_REASON, corpus_dir, corpus_names

if TYPE_CHECKING:
    from tests.vs_auto import FlyRun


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


@pytest.fixture(scope="session")
def px4_demo_flight(tmp_path_factory: pytest.TempPathFactory) -> FlyRun:
    """The PX4 demo flown once by `carrot-mav fly` on the px4 personality (its files in a folder of its own)."""
    from tests.vs_auto import fly_px4_demo  # imported here: it loads pymavlink (and sets MAVLINK20) for its users only

    return fly_px4_demo(tmp_path_factory.mktemp("px4-demo-flight"))
