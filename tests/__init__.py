"""The test suite, a package: helper modules are imported as ``tests.<module>`` (``tests.helpers``,
``tests.foreign_scenes``, ``tests.foreign_pile_cluster``); fixtures live in ``tests/conftest.py`` and are
requested by name, never imported."""
