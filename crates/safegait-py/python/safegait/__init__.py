"""placeholder"""
from ._core import *  # noqa
