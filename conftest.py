"""pytest-xdist and nbval together (`make test`): the cells of one notebook run in order in one kernel,
so each notebook's cells form one xdist group (``--dist loadgroup``) and stay on one worker, while the
unit tests, ungrouped, go one by one to whichever worker is free."""

import pytest


def pytest_collection_modifyitems(items):
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group(item.path.stem))
