"""Test configuration: hypothesis runs derandomized so that `make test` gives the same result every time,
and every test's results go to its own temporary folder, never into the checkout's results/."""

import pytest
from hypothesis import settings

settings.register_profile("peg", derandomize=True, print_blob=True)
settings.load_profile("peg")


@pytest.fixture(autouse=True)
def _results_in_a_temporary_folder(tmp_path_factory, monkeypatch):
    """A test that writes results without choosing where writes them here (a test that needs the
    default location unsets PEG_RESULTS_DIR itself and writes nothing)."""
    monkeypatch.setenv("PEG_RESULTS_DIR", str(tmp_path_factory.mktemp("results")))
    monkeypatch.delenv("PEG_RESULTS_VARIANT", raising=False)
    for name in ("PEG_BUDGET", "PEG_JOBS"):  # `make test` sets them for the notebooks it runs beside the tests
        monkeypatch.delenv(name, raising=False)
