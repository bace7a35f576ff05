"""The known-broken dependency stack is refused at import with what to install instead."""

from __future__ import annotations

import pytest

from sail_sb3.stack import BrokenStackError, check_installed_stack, check_stack


@pytest.mark.parametrize(
    ("gymnasium", "numpy"),
    [("0.29.1", "1.26.4"), ("1.2.0", "2.4.0"), ("1.0.0", "1.26.4"), (None, "2.4.0")],
)
def test_working_stacks_pass(gymnasium, numpy):
    check_stack(gymnasium, numpy)


def test_gymnasium_029_with_numpy_2_is_refused_with_the_fix():
    with pytest.raises(BrokenStackError) as info:
        check_stack("0.29.1", "2.4.0")
    message = str(info.value)
    for words in ("gymnasium 0.29.1", "numpy 2.4.0", "np.float_", '"numpy<2"', "gymnasium>=1"):
        assert words in message, words
    assert isinstance(info.value, ImportError)


def test_this_stack_is_a_working_one():
    check_installed_stack()  # the suite runs on both supported stacks
