"""`mandelbulb stress`: placeholder until its issue lands (see `issues`)."""

from .cli import UserError


def add_arguments(parser):
    pass


def run(args) -> int:
    raise UserError("`stress` is not built yet")
