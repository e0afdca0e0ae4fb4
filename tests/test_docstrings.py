"""The examples in the docstrings are run, so that they stay true."""
import doctest

import pytest

import demlab.contact
import demlab.scene
import demlab.simulation


@pytest.mark.parametrize("module", [demlab.scene, demlab.contact, demlab.simulation], ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{module.__name__} has no examples"
    assert result.failed == 0
