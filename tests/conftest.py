"""Test-session ordering for `make test`'s two pytest-xdist workers (--dist loadfile).

The scheduler hands out whole files in collection order. The landing scenarios
(tests/scenarios/) hold the longest files (the NLOS and lock-in regressions fly tens of
episodes each, 6-7 minutes apiece on one core); collected last, as their directory's
name puts them, they ran at the end while the other worker sat idle for minutes. Here
they go first, longest-first scheduling in its simplest form. The order within a file
is kept (module fixtures, and tests that build on a file's earlier ones).
"""

# Earliest first: the two longest files, then the rest of their directory.
FIRST = ("tests/scenarios/test_nlos_landing.py", "tests/scenarios/test_lockin_landing.py",
         "tests/scenarios/")


def pytest_collection_modifyitems(session, config, items):
    def rank(item):
        path = item.nodeid.split("::", 1)[0]
        return next((i for i, prefix in enumerate(FIRST) if path.startswith(prefix)),
                    len(FIRST))

    order = {id(item): i for i, item in enumerate(items)}
    items.sort(key=lambda item: (rank(item), order[id(item)]))
