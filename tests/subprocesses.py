"""Child processes of the tests that are sent Ctrl-C."""

import signal


def sigint_as_from_a_terminal() -> None:
    """``preexec_fn`` for a child that the test sends SIGINT: a suite started in the background (``pytest &``,
    nohup, some CI runners) hands its children SIGINT ignored, and Python then installs no KeyboardInterrupt
    handler in them; a terminal's child has the default."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
