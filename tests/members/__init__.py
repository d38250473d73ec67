"""One new member of each registry family, for the test that registers them at run time.

Each is one module, written as a built-in would be; ``tests/test_extending.py``
registers them with one :class:`dffsm.registry.Entry` each and checks that
nothing else needs an edit.
"""
