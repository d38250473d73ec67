"""The module paths before the subpackage layout still import, as the same modules."""

import importlib
import sys
import warnings

import pytest

from dffsm import _compat


@pytest.mark.parametrize("old", sorted(_compat.MOVED))
def test_old_module_path_is_the_new_module_and_warns(old):
    new = importlib.import_module(_compat.MOVED[old])
    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    assert module is new
    assert any(
        issubclass(w.category, DeprecationWarning) and _compat.MOVED[old] in str(w.message)
        for w in caught
    )
