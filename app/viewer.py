"""`mandelbulb viewer`: placeholder until its issue lands (see `issues`)."""

from .cli import UserError


def add_arguments(parser):
    pass


def run(args) -> int:
    raise UserError("`viewer` is not built yet")
