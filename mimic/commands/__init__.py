"""The command-line programs; scripts/ holds thin entry points to them.

Each program is a module here whose ``main(argv=None)`` runs it and returns its exit status (``--debug`` and
one-line errors included: :func:`mimic.cli.run_program`); ``python scripts/<name>.py`` and, once installed,
``mimic-<name>`` call it. A program whose result another caller wants (a test, a benchmark) also has a function
that returns that result and raises instead of exiting. :mod:`mimic.commands.arguments` is the ``key=value``
dialect of the programs that play a run.
"""
